/* Noise primitives for the implicit generators: gradient (Perlin) noise,
 * simplex noise and Worley (cellular) distances. Lattice values come from a
 * hash of the lattice point and the seed, never from a table or a thread,
 * so any texel can be evaluated alone and the result is the same everywhere. */
#include "generators.h"

#include <math.h>

/* 16 unit gradients, evenly spaced: no direction is preferred. */
static const double grad16[16][2] = {
    {1.0, 0.0},           {0.92387953, 0.38268343},  {0.70710678, 0.70710678},  {0.38268343, 0.92387953},
    {0.0, 1.0},           {-0.38268343, 0.92387953}, {-0.70710678, 0.70710678}, {-0.92387953, 0.38268343},
    {-1.0, 0.0},          {-0.92387953, -0.38268343}, {-0.70710678, -0.70710678}, {-0.38268343, -0.92387953},
    {0.0, -1.0},          {0.38268343, -0.92387953}, {0.70710678, -0.70710678},  {0.92387953, -0.38268343},
};

static inline int wrap(long long i, int period)
{
    if (period <= 0)
        return (int)(uint32_t)(int64_t)i;
    long long m = i % period;
    return (int)(m < 0 ? m + period : m);
}

static inline double grad_dot(int ix, int iy, uint32_t seed, double dx, double dy)
{
    const double *g = grad16[texres__hash3((uint32_t)ix, (uint32_t)iy, seed) & 15u];
    return g[0] * dx + g[1] * dy;
}

static inline double fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }

double texres__perlin2(double x, double y, int period_x, int period_y, uint32_t seed)
{
    double fx0 = floor(x), fy0 = floor(y);
    double dx = x - fx0, dy = y - fy0;
    long long ix = (long long)fx0, iy = (long long)fy0;
    int x0 = wrap(ix, period_x), x1 = wrap(ix + 1, period_x);
    int y0 = wrap(iy, period_y), y1 = wrap(iy + 1, period_y);
    double n00 = grad_dot(x0, y0, seed, dx, dy);
    double n10 = grad_dot(x1, y0, seed, dx - 1.0, dy);
    double n01 = grad_dot(x0, y1, seed, dx, dy - 1.0);
    double n11 = grad_dot(x1, y1, seed, dx - 1.0, dy - 1.0);
    double u = fade(dx), v = fade(dy);
    double a = n00 + u * (n10 - n00), b = n01 + u * (n11 - n01);
    /* 2-D gradient noise with unit gradients peaks near sqrt(1/2). */
    return 1.41421356 * (a + v * (b - a));
}

double texres__simplex2(double x, double y, uint32_t seed)
{
    const double F2 = 0.36602540378443865; /* (sqrt(3) - 1) / 2 */
    const double G2 = 0.21132486540518713; /* (3 - sqrt(3)) / 6 */
    double s = (x + y) * F2;
    double fi = floor(x + s), fj = floor(y + s);
    double t = (fi + fj) * G2;
    double x0 = x - (fi - t), y0 = y - (fj - t);
    int i1 = x0 > y0, j1 = !i1;
    double x1 = x0 - i1 + G2, y1 = y0 - j1 + G2;
    double x2 = x0 - 1.0 + 2.0 * G2, y2 = y0 - 1.0 + 2.0 * G2;
    int i = (int)(long long)fi, j = (int)(long long)fj;
    double n = 0;
    double t0 = 0.5 - x0 * x0 - y0 * y0;
    if (t0 > 0)
        t0 *= t0, n += t0 * t0 * grad_dot(i, j, seed, x0, y0);
    double t1 = 0.5 - x1 * x1 - y1 * y1;
    if (t1 > 0)
        t1 *= t1, n += t1 * t1 * grad_dot(i + i1, j + j1, seed, x1, y1);
    double t2 = 0.5 - x2 * x2 - y2 * y2;
    if (t2 > 0)
        t2 *= t2, n += t2 * t2 * grad_dot(i + 1, j + 1, seed, x2, y2);
    /* The sum of three kernels with unit gradients peaks near 1/99. */
    return 99.0 * n;
}

void texres__worley2(double x, double y, int period_x, int period_y, double jitter, uint32_t seed, double *f1,
                     double *f2)
{
    double fx0 = floor(x), fy0 = floor(y);
    long long ix = (long long)fx0, iy = (long long)fy0;
    double px = x - fx0, py = y - fy0;
    double d1 = 1e30, d2 = 1e30;
    for (int oy = -1; oy <= 1; oy++)
        for (int ox = -1; ox <= 1; ox++) {
            int cx = wrap(ix + ox, period_x), cy = wrap(iy + oy, period_y);
            uint32_t h = texres__hash3((uint32_t)cx, (uint32_t)cy, seed ^ 0x5BD1E995u);
            double jx = 0.5 + jitter * (texres__hash_unit(h) - 0.5);
            double jy = 0.5 + jitter * (texres__hash_unit(texres__hash3(h, 1u, seed)) - 0.5);
            double dx = ox + jx - px, dy = oy + jy - py;
            double d = dx * dx + dy * dy;
            if (d < d1)
                d2 = d1, d1 = d;
            else if (d < d2)
                d2 = d;
        }
    *f1 = sqrt(d1);
    *f2 = sqrt(d2);
}
