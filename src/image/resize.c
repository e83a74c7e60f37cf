/* Separable resizing: source rows are converted to float (linear light and
 * premultiplied for colour, unit vectors for normals), optionally box-summed
 * by an integer factor that divides the size exactly, filtered horizontally
 * into intermediate rows (of output width, kept in a small ring, never a
 * whole image), then vertically into the output, where values are converted
 * back and quantized. An axis left at its size skips its pass.
 * Invariant: every output value depends only on the input and the sizes —
 * output rows are split into chunks that never share an accumulator, and an
 * intermediate row is the same whichever chunk makes it, so any thread
 * count gives the same bytes. */
#include "resize.h"

#include <math.h>
#include <stdatomic.h>
#include <string.h>
#if defined(__SSE__) || defined(_M_X64)
#include <xmmintrin.h>
#endif
#if (defined(__SSE2__) || defined(_M_X64)) && !defined(TEXRES_RESIZE_SCALAR) /* tests/simd_ref.c: the scalar code */
#include <emmintrin.h>
/* Four values (or four texels) at a time: each lane does the operations of
 * the scalar code in the same order, and SSE's add, mul, div, sqrt, min/max
 * and conversions round as the scalar ones do, so the bits are the same. */
#define RESIZE_SSE2 1
#endif

/* Box prefilter: only when the ratio is at least this, and leaving at least
 * BOX_RESIDUAL for the windowed sinc, so that the box's passband droop
 * (sinc(1/(2*residual)), 2.6% at the output's Nyquist frequency for 4) stays
 * small. */
#define BOX_MIN_RATIO 8.0
#define BOX_RESIDUAL 4.0
#define BAND_ROWS 16

/* ------------------------------------------------------------------ transfer functions */

float texres__srgb_to_linear(float v)
{
    if (v <= 0.04045f)
        return v / 12.92f;
    return powf((v + 0.055f) / 1.055f, 2.4f);
}

float texres__linear_to_srgb(float v)
{
    if (v <= 0.0031308f)
        return v * 12.92f;
    return 1.055f * powf(v, 1.0f / 2.4f) - 0.055f;
}

float texres__toksvig_roughness(float roughness, float len)
{
    if (!(len > 1e-4f))
        len = 1e-4f;
    if (len > 1)
        len = 1;
    float a = roughness * roughness;
    float a2 = a * a + 2.0f * (1.0f - len) / len;
    if (a2 > 1)
        a2 = 1;
    return sqrtf(sqrtf(a2));
}

/* Linear -> sRGB for 8-bit output: a table over [0, 1] in 4096 steps,
 * interpolated (error under 0.01 of a code value). */
#define L2S_STEPS 4096
typedef struct tables {
    float s2l_8[256];
    float unorm_8[256], snorm_8[256]; /* v / 255 and 2 v / 255 - 1, as load() and convert_row compute them */
    float l2s[L2S_STEPS + 2];
    float *s2l_16; /* 65536 entries, only for 16-bit colour */
} tables;

static void tables_init(tables *t)
{
    for (int i = 0; i < 256; i++) {
        t->s2l_8[i] = texres__srgb_to_linear((float)i / 255.0f);
        t->unorm_8[i] = (float)i * (1.0f / 255.0f);
        t->snorm_8[i] = 2.0f * t->unorm_8[i] - 1.0f;
    }
    for (int i = 0; i <= L2S_STEPS; i++)
        t->l2s[i] = texres__linear_to_srgb((float)i / L2S_STEPS);
    t->l2s[L2S_STEPS + 1] = t->l2s[L2S_STEPS];
}

static inline float l2s_fast(const tables *t, float v)
{
    if (!(v > 0))
        return 0;
    if (v >= 1)
        return 1;
    float f = v * L2S_STEPS;
    int i = (int)f;
    float w = f - (float)i;
    return t->l2s[i] + (t->l2s[i + 1] - t->l2s[i]) * w;
}

#ifdef RESIZE_SSE2
/* l2s_fast of four values (the table reads one at a time: SSE2 has no
 * gather); lanes out of (0, 1) read entry 0 and are replaced after. */
static inline __m128 l2s_fast4(const tables *t, __m128 v)
{
    const __m128 one = _mm_set1_ps(1);
    __m128 pos = _mm_cmpgt_ps(v, _mm_setzero_ps()), big = _mm_cmpge_ps(v, one);
    __m128 f = _mm_mul_ps(_mm_and_ps(v, _mm_andnot_ps(big, pos)), _mm_set1_ps((float)L2S_STEPS));
    __m128i fi = _mm_cvttps_epi32(f);
    __m128 w = _mm_sub_ps(f, _mm_cvtepi32_ps(fi));
    int i[4];
    _mm_storeu_si128((__m128i *)i, fi);
    const float *l = t->l2s;
    __m128 t0 = _mm_setr_ps(l[i[0]], l[i[1]], l[i[2]], l[i[3]]);
    __m128 t1 = _mm_setr_ps(l[i[0] + 1], l[i[1] + 1], l[i[2] + 1], l[i[3] + 1]);
    __m128 r = _mm_and_ps(pos, _mm_add_ps(t0, _mm_mul_ps(_mm_sub_ps(t1, t0), w)));
    return _mm_or_ps(_mm_andnot_ps(big, r), _mm_and_ps(big, one));
}

/* quantize8 of four values as 32-bit integers: clamp01 as min(1, v) then
 * max(0, v), which keep a NaN and -0 as the comparisons of clamp01 do. */
static inline __m128i quantize8_4(__m128 v)
{
    __m128 c = _mm_max_ps(_mm_setzero_ps(), _mm_min_ps(_mm_set1_ps(1), v));
    return _mm_cvtps_epi32(_mm_mul_ps(c, _mm_set1_ps(255.0f)));
}

/* Four quantized values to four bytes (0..255 stay, the 0x80000000 of a
 * NaN saturates to 0, as the scalar cast truncates it to 0). */
static inline void store4_u8(uint8_t *o, __m128i q)
{
    q = _mm_packs_epi32(q, q);
    q = _mm_packus_epi16(q, q);
    int32_t b = _mm_cvtsi128_si32(q);
    memcpy(o, &b, 4);
}
#endif

/* ------------------------------------------------------------------ kernels */

static double sinc(double x)
{
    if (fabs(x) < 1e-9)
        return 1;
    x *= M_PI;
    return sin(x) / x;
}

static double bessel_i0(double x)
{
    double sum = 1, term = 1, q = x * x / 4;
    for (int k = 1; k < 50; k++) {
        term *= q / ((double)k * (double)k);
        sum += term;
        if (term < sum * 1e-17)
            break;
    }
    return sum;
}

static double kernel_radius(texres__resize_filter f) { return f == TEXRES__FILTER_KAISER ? 4.0 : 3.0; }

static double kernel(texres__resize_filter f, double x)
{
    double r = kernel_radius(f);
    if (fabs(x) >= r)
        return 0;
    if (f == TEXRES__FILTER_KAISER) {
        const double beta = 6.0;
        double t = x / r;
        return sinc(x) * bessel_i0(beta * sqrt(1 - t * t)) / bessel_i0(beta);
    }
    return sinc(x) * sinc(x / r);
}

/* Filter taps along one axis: output i reads `count[i]` inputs from
 * `start[i]` with weights from weights + offset[i]. */
typedef struct axis {
    int out_size;
    int *start, *count;
    size_t *offset;
    float *weights;
} axis;

static void axis_free(texres_context *ctx, axis *a)
{
    texres__free(ctx, a->start);
    texres__free(ctx, a->count);
    texres__free(ctx, a->offset);
    texres__free(ctx, a->weights);
}

/* in_size inputs (after any box of factor box) to out_size outputs; the
 * geometry is that of the original axis: output i's centre maps to
 * (i + 0.5) * in_size / out_size. */
static bool axis_make(texres_context *ctx, axis *a, int in_size, int out_size, texres__resize_filter f)
{
    double scale = (double)in_size / (double)out_size; /* > 1: shrinking */
    double support = kernel_radius(f) * (scale > 1 ? scale : 1);
    double kscale = scale > 1 ? 1 / scale : 1;
    int max_taps = (int)ceil(2 * support) + 2;
    size_t total;
    memset(a, 0, sizeof *a);
    a->out_size = out_size;
    if (!texres__mul_ok((size_t)out_size, (size_t)max_taps, &total))
        return false;
    a->start = texres__calloc(ctx, (size_t)out_size, sizeof *a->start);
    a->count = texres__calloc(ctx, (size_t)out_size, sizeof *a->count);
    a->offset = texres__calloc(ctx, (size_t)out_size, sizeof *a->offset);
    a->weights = texres__calloc(ctx, total, sizeof *a->weights);
    double *tmp = texres__calloc(ctx, (size_t)max_taps, sizeof *tmp);
    if (!a->start || !a->count || !a->offset || !a->weights || !tmp) {
        texres__free(ctx, tmp);
        axis_free(ctx, a);
        return false;
    }
    size_t off = 0;
    for (int i = 0; i < out_size; i++) {
        double centre = ((double)i + 0.5) * scale; /* in input pixel units */
        int lo = (int)floor(centre - support), hi = (int)ceil(centre + support);
        if (lo < 0)
            lo = 0;
        if (hi > in_size - 1)
            hi = in_size - 1;
        int n = 0;
        double sum = 0;
        for (int k = lo; k <= hi && n < max_taps; k++) {
            double w = kernel(f, ((double)k + 0.5 - centre) * kscale);
            tmp[n++] = w;
            sum += w;
        }
        /* trim zero taps at both ends (same-size axes become one tap) */
        int s = 0, e = n;
        while (s < e && fabs(tmp[s]) < 1e-12)
            s++;
        while (e > s && fabs(tmp[e - 1]) < 1e-12)
            e--;
        if (e == s || !(fabs(sum) > 1e-12)) { /* cannot happen with these kernels; nearest as a fallback */
            int k = (int)centre;
            a->start[i] = k < in_size ? k : in_size - 1;
            a->count[i] = 1;
            a->offset[i] = off;
            a->weights[off++] = 1;
            continue;
        }
        a->start[i] = lo + s;
        a->count[i] = e - s;
        a->offset[i] = off;
        for (int k = s; k < e; k++)
            a->weights[off++] = (float)(tmp[k] / sum);
    }
    texres__free(ctx, tmp);
    return true;
}

/* ------------------------------------------------------------------ job */

typedef struct job {
    texres_context *ctx;
    const texres__pixels *src;
    texres__pixels *dst;
    const texres__resize_options *o;
    const tables *t;
    int C;              /* channels */
    int alpha;          /* alpha channel index, or -1 */
    int bx, by;         /* box factors */
    int mid_w, mid_h;   /* after the box */
    axis ax, ay;
    bool same_x, same_y; /* an axis left as it is: its pass is skipped */
    int chunk_rows;      /* output rows per task */
    int ring_rows;       /* intermediate rows a task keeps: the most taps of an output row */
    float *scratch;      /* serial: the resizer's scratch for the one task (row, acc, ring, sum); else NULL */
    atomic_int failed;
} job;

/* Source value of sample i as float in [0,1] (float images as stored). */
static inline float load(const texres__pixels *px, size_t i)
{
    switch (px->bytes_per_channel) {
    case 1:
        return (float)((const uint8_t *)px->data)[i] * (1.0f / 255.0f);
    case 2:
        return (float)((const uint16_t *)px->data)[i] * (1.0f / 65535.0f);
    default:
        return ((const float *)px->data)[i];
    }
}

/* Converts source row y into out (src width x C floats), in the filtering
 * domain of the kind. */
static void convert_row(const job *j, int y, float *out)
{
    const texres__pixels *s = j->src;
    int C = j->C, W = s->width;
    size_t base = (size_t)y * (size_t)W * (size_t)C;
    texres__resize_kind kind = j->o->kind;
    if (kind == TEXRES__RESIZE_NORMAL && C < 3)
        kind = TEXRES__RESIZE_DATA;
    if (s->bytes_per_channel == 1 && kind != TEXRES__RESIZE_NORMAL) {
        /* 8-bit, the common case: the same values through tables, without
         * a branch per value */
        const uint8_t *p = (const uint8_t *)s->data + base;
        size_t n = (size_t)W * (size_t)C;
        const float *lut = kind == TEXRES__RESIZE_COLOR ? j->t->s2l_8 : j->t->unorm_8;
        if (kind == TEXRES__RESIZE_DATA || j->alpha < 0) {
            for (size_t i = 0; i < n; i++)
                out[i] = lut[p[i]];
            return;
        }
        int A = j->alpha;
#ifdef RESIZE_SSE2
        if (C == 4) {
            /* a texel per vector: alpha as 1 x alpha, itself */
            for (int x = 0; x < W; x++, p += 4, out += 4)
                _mm_storeu_ps(out, _mm_mul_ps(_mm_setr_ps(lut[p[0]], lut[p[1]], lut[p[2]], 1.0f),
                                              _mm_set1_ps(j->t->unorm_8[p[3]])));
            return;
        }
#endif
        for (int x = 0; x < W; x++, p += C, out += C) {
            float a = j->t->unorm_8[p[A]];
            for (int c = 0; c < C; c++)
                out[c] = c == A ? a : lut[p[c]] * a;
        }
        return;
    }
    if (kind == TEXRES__RESIZE_DATA || (kind == TEXRES__RESIZE_COLOR && s->bytes_per_channel == 4 && j->alpha < 0)) {
        for (size_t i = 0; i < (size_t)W * (size_t)C; i++)
            out[i] = load(s, base + i);
        return;
    }
    if (kind == TEXRES__RESIZE_COLOR) {
        const float *lut = s->bytes_per_channel == 1 ? j->t->s2l_8 : j->t->s2l_16;
        for (int x = 0; x < W; x++) {
            size_t i = base + (size_t)x * (size_t)C;
            float *o = out + (size_t)x * (size_t)C;
            for (int c = 0; c < C; c++) {
                if (c == j->alpha)
                    o[c] = load(s, i + (size_t)c);
                else if (s->bytes_per_channel == 1)
                    o[c] = lut[((const uint8_t *)s->data)[i + (size_t)c]];
                else if (s->bytes_per_channel == 2)
                    o[c] = lut[((const uint16_t *)s->data)[i + (size_t)c]];
                else
                    o[c] = load(s, i + (size_t)c);
            }
            if (j->alpha >= 0) {
                float a = o[j->alpha];
                for (int c = 0; c < C; c++)
                    if (c != j->alpha)
                        o[c] *= a;
            }
        }
        return;
    }
    /* normals */
    int x0 = 0;
#ifdef RESIZE_SSE2
    if (s->bytes_per_channel == 1) {
        const uint8_t *p = (const uint8_t *)s->data + base;
        const float *sn = j->t->snorm_8, *un = j->t->unorm_8;
        const __m128 eps = _mm_set1_ps(1e-6f), one = _mm_set1_ps(1);
        size_t c1 = (size_t)C, c2 = 2 * c1, c3 = 3 * c1;
        for (; x0 + 4 <= W; x0 += 4, p += 4 * c1) {
            __m128 v0 = _mm_setr_ps(sn[p[0]], sn[p[c1]], sn[p[c2]], sn[p[c3]]);
            __m128 v1 = _mm_setr_ps(sn[p[1]], sn[p[c1 + 1]], sn[p[c2 + 1]], sn[p[c3 + 1]]);
            __m128 v2 = _mm_setr_ps(sn[p[2]], sn[p[c1 + 2]], sn[p[c2 + 2]], sn[p[c3 + 2]]);
            __m128 len = _mm_sqrt_ps(
                _mm_add_ps(_mm_add_ps(_mm_mul_ps(v0, v0), _mm_mul_ps(v1, v1)), _mm_mul_ps(v2, v2)));
            __m128 ok = _mm_cmpgt_ps(len, eps);
            float o0[4], o1[4], o2[4];
            _mm_storeu_ps(o0, _mm_and_ps(ok, _mm_div_ps(v0, len)));
            _mm_storeu_ps(o1, _mm_and_ps(ok, _mm_div_ps(v1, len)));
            _mm_storeu_ps(o2, _mm_or_ps(_mm_and_ps(ok, _mm_div_ps(v2, len)), _mm_andnot_ps(ok, one)));
            float *o = out + (size_t)x0 * c1;
            for (int k = 0; k < 4; k++, o += C) {
                o[0] = o0[k], o[1] = o1[k], o[2] = o2[k];
                if (C == 4)
                    o[3] = un[p[(size_t)k * c1 + 3]];
            }
        }
    }
#endif
    for (int x = x0; x < W; x++) {
        size_t i = base + (size_t)x * (size_t)C;
        float *o = out + (size_t)x * (size_t)C;
        float v[3];
        if (s->bytes_per_channel == 1)
            for (int c = 0; c < 3; c++)
                v[c] = j->t->snorm_8[((const uint8_t *)s->data)[i + (size_t)c]];
        else
            for (int c = 0; c < 3; c++)
                v[c] = s->bytes_per_channel == 4 ? load(s, i + (size_t)c) : 2.0f * load(s, i + (size_t)c) - 1.0f;
        float len = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        if (len > 1e-6f) {
            for (int c = 0; c < 3; c++)
                o[c] = v[c] / len;
        } else {
            o[0] = o[1] = 0, o[2] = 1;
        }
        for (int c = 3; c < C; c++)
            o[c] = load(s, i + (size_t)c);
    }
}

static void finish_row(const job *j, int y, float *v);

/* Intermediate row my: bx*by source texels box-averaged, then filtered
 * horizontally into out (dst width x C floats), and with same_y finished
 * as output row my. row and acc: scratch of W*C floats. */
static void horizontal_row(const job *j, int my, float *row, float *acc, float *out)
{
    int C = j->C, W = j->src->width;
    size_t n = (size_t)W * (size_t)C;
    int w = j->dst->width;
    if (j->same_x) {
        /* one tap of weight 1 gives each value back (a -0 aside, which the
         * vertical pass's sum from +0 makes +0 as before); never with same_y */
        convert_row(j, my, out);
        return;
    }
    const float *in;
    if (j->by == 1 && j->bx == 1) {
        convert_row(j, my, row);
        in = row;
    } else {
        memset(acc, 0, n * sizeof *acc);
        for (int k = 0; k < j->by; k++) {
            convert_row(j, my * j->by + k, row);
            for (size_t i = 0; i < n; i++)
                acc[i] += row[i];
        }
        /* box across x into the front of acc */
        float norm = 1.0f / (float)(j->bx * j->by);
        for (int x = 0; x < j->mid_w; x++)
            for (int c = 0; c < C; c++) {
                float s = 0;
                for (int k = 0; k < j->bx; k++)
                    s += acc[((size_t)x * (size_t)j->bx + (size_t)k) * (size_t)C + (size_t)c];
                acc[(size_t)x * (size_t)C + (size_t)c] = s * norm;
            }
        in = acc;
    }
    const axis *a = &j->ax;
    for (int x = 0; x < w; x++) {
#ifdef RESIZE_SSE2
        if (C >= 3 && x + 4 <= w && a->count[x] == a->count[x + 1] && a->count[x] == a->count[x + 2] &&
            a->count[x] == a->count[x + 3]) {
            /* four outputs of as many taps at once: four independent sums
             * (one alone waits on its adds), each in its own order */
            const float *w0 = a->weights + a->offset[x], *w1 = a->weights + a->offset[x + 1],
                        *w2 = a->weights + a->offset[x + 2], *w3 = a->weights + a->offset[x + 3];
            const float *p0 = in + (size_t)a->start[x] * (size_t)C, *p1 = in + (size_t)a->start[x + 1] * (size_t)C,
                        *p2 = in + (size_t)a->start[x + 2] * (size_t)C, *p3 = in + (size_t)a->start[x + 3] * (size_t)C;
            __m128 s0 = _mm_setzero_ps(), s1 = s0, s2 = s0, s3 = s0;
            for (int k = 0, cnt = a->count[x]; k < cnt; k++) {
                size_t o = (size_t)k * (size_t)C;
                s0 = _mm_add_ps(s0, _mm_mul_ps(_mm_loadu_ps(p0 + o), _mm_set1_ps(w0[k])));
                s1 = _mm_add_ps(s1, _mm_mul_ps(_mm_loadu_ps(p1 + o), _mm_set1_ps(w1[k])));
                s2 = _mm_add_ps(s2, _mm_mul_ps(_mm_loadu_ps(p2 + o), _mm_set1_ps(w2[k])));
                s3 = _mm_add_ps(s3, _mm_mul_ps(_mm_loadu_ps(p3 + o), _mm_set1_ps(w3[k])));
            }
            float r[16];
            _mm_storeu_ps(r, s0);
            _mm_storeu_ps(r + 4, s1);
            _mm_storeu_ps(r + 8, s2);
            _mm_storeu_ps(r + 12, s3);
            float *ox = out + (size_t)x * (size_t)C;
            for (int i = 0; i < 4; i++, ox += C)
                for (int c = 0; c < C; c++)
                    ox[c] = r[4 * i + c];
            x += 3;
            continue;
        }
#endif
        const float *wt = a->weights + a->offset[x];
        const float *p = in + (size_t)a->start[x] * (size_t)C;
        int cnt = a->count[x];
        float s[4] = {0, 0, 0, 0};
#ifdef RESIZE_SSE2
        if (C >= 3) {
            /* a texel per vector; with C = 3 the fourth lane reads the next
             * texel (or the row's padding) and is dropped */
            __m128 s4 = _mm_setzero_ps();
            for (int k = 0; k < cnt; k++, p += C)
                s4 = _mm_add_ps(s4, _mm_mul_ps(_mm_loadu_ps(p), _mm_set1_ps(wt[k])));
            _mm_storeu_ps(s, s4);
            cnt = 0;
        }
#endif
        switch (C) {
        case 4:
            for (int k = 0; k < cnt; k++, p += 4) {
                s[0] += p[0] * wt[k], s[1] += p[1] * wt[k];
                s[2] += p[2] * wt[k], s[3] += p[3] * wt[k];
            }
            break;
        case 3:
            for (int k = 0; k < cnt; k++, p += 3)
                s[0] += p[0] * wt[k], s[1] += p[1] * wt[k], s[2] += p[2] * wt[k];
            break;
        case 2:
            for (int k = 0; k < cnt; k++, p += 2)
                s[0] += p[0] * wt[k], s[1] += p[1] * wt[k];
            break;
        default:
            for (int k = 0; k < cnt; k++, p += 1)
                s[0] += p[0] * wt[k];
            break;
        }
        for (int c = 0; c < C; c++)
            out[(size_t)x * (size_t)C + (size_t)c] = s[c];
    }
    if (j->same_y) /* one tap of weight 1 on a sum from +0 is that sum, exactly */
        finish_row(j, my, out);
}

static inline float clamp01(float v) { return v < 0 ? 0 : v > 1 ? 1 : v; }

/* lrintf(clamp01(v) * 255), inlined: glibc's lrintf is a call, and SSE's
 * conversion rounds the same way (to nearest even, the default mode). */
static inline uint8_t quantize8(float v)
{
#if defined(__SSE__) || defined(_M_X64)
    return (uint8_t)_mm_cvt_ss2si(_mm_set_ss(clamp01(v) * 255.0f));
#else
    return (uint8_t)lrintf(clamp01(v) * 255.0f);
#endif
}

static inline void store(texres__pixels *px, size_t i, float v)
{
    switch (px->bytes_per_channel) {
    case 1:
        ((uint8_t *)px->data)[i] = quantize8(v);
        break;
    case 2:
        ((uint16_t *)px->data)[i] = (uint16_t)lrintf(clamp01(v) * 65535.0f);
        break;
    default:
        ((float *)px->data)[i] = v;
        break;
    }
}

/* Filtered values back to the stored encoding. */
static void finish_row(const job *j, int y, float *v)
{
    texres__pixels *d = j->dst;
    int C = j->C, w = d->width;
    size_t base = (size_t)y * (size_t)w * (size_t)C;
    texres__resize_kind kind = j->o->kind;
    if (kind == TEXRES__RESIZE_NORMAL && C < 3)
        kind = TEXRES__RESIZE_DATA;
    if (kind == TEXRES__RESIZE_NORMAL) {
        int x0 = 0;
#ifdef RESIZE_SSE2
        if (d->bytes_per_channel == 1) {
            uint8_t *o = (uint8_t *)d->data + base;
            float *nl = j->o->out_normal_length ? j->o->out_normal_length + (size_t)y * (size_t)w : NULL;
            const __m128 eps = _mm_set1_ps(1e-6f), one = _mm_set1_ps(1), h = _mm_set1_ps(0.5f);
            size_t c1 = (size_t)C, c2 = 2 * c1, c3 = 3 * c1;
            for (; x0 + 4 <= w; x0 += 4) {
                const float *p = v + (size_t)x0 * c1;
                __m128 p0 = _mm_setr_ps(p[0], p[c1], p[c2], p[c3]);
                __m128 p1 = _mm_setr_ps(p[1], p[c1 + 1], p[c2 + 1], p[c3 + 1]);
                __m128 p2 = _mm_setr_ps(p[2], p[c1 + 2], p[c2 + 2], p[c3 + 2]);
                __m128 len = _mm_sqrt_ps(
                    _mm_add_ps(_mm_add_ps(_mm_mul_ps(p0, p0), _mm_mul_ps(p1, p1)), _mm_mul_ps(p2, p2)));
                if (nl)
                    _mm_storeu_ps(nl + x0, _mm_min_ps(one, len)); /* len > 1 ? 1 : len */
                __m128 ok = _mm_cmpgt_ps(len, eps);
                __m128 q0 = _mm_and_ps(ok, _mm_div_ps(p0, len)), q1 = _mm_and_ps(ok, _mm_div_ps(p1, len));
                __m128 q2 = _mm_or_ps(_mm_and_ps(ok, _mm_div_ps(p2, len)), _mm_andnot_ps(ok, one));
                int b0[4], b1[4], b2[4];
                _mm_storeu_si128((__m128i *)b0, quantize8_4(_mm_add_ps(_mm_mul_ps(q0, h), h)));
                _mm_storeu_si128((__m128i *)b1, quantize8_4(_mm_add_ps(_mm_mul_ps(q1, h), h)));
                _mm_storeu_si128((__m128i *)b2, quantize8_4(_mm_add_ps(_mm_mul_ps(q2, h), h)));
                uint8_t *ox = o + (size_t)x0 * c1;
                for (int k = 0; k < 4; k++, ox += C) {
                    ox[0] = (uint8_t)b0[k], ox[1] = (uint8_t)b1[k], ox[2] = (uint8_t)b2[k];
                    if (C == 4)
                        ox[3] = quantize8(p[(size_t)k * c1 + 3]);
                }
            }
        }
#endif
        for (int x = x0; x < w; x++) {
            float *p = v + (size_t)x * (size_t)C;
            float len = sqrtf(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
            if (j->o->out_normal_length)
                j->o->out_normal_length[(size_t)y * (size_t)w + (size_t)x] = len > 1 ? 1 : len;
            if (len > 1e-6f) {
                for (int c = 0; c < 3; c++)
                    p[c] /= len;
            } else {
                p[0] = p[1] = 0, p[2] = 1;
            }
            for (int c = 0; c < 3; c++)
                store(d, base + (size_t)x * (size_t)C + (size_t)c,
                      d->bytes_per_channel == 4 ? p[c] : p[c] * 0.5f + 0.5f);
            for (int c = 3; c < C; c++)
                store(d, base + (size_t)x * (size_t)C + (size_t)c, p[c]);
        }
        return;
    }
    bool srgb = kind == TEXRES__RESIZE_COLOR && d->bytes_per_channel != 4;
    if (d->bytes_per_channel == 1 && (kind == TEXRES__RESIZE_DATA || (srgb && j->alpha < 0))) {
        /* 8-bit without alpha: the loop below without its branches */
        uint8_t *o = (uint8_t *)d->data + base;
        size_t n = (size_t)w * (size_t)C, i = 0;
#ifdef RESIZE_SSE2
        if (srgb)
            for (; i + 4 <= n; i += 4)
                store4_u8(o + i, quantize8_4(l2s_fast4(j->t, _mm_loadu_ps(v + i))));
        else
            for (; i + 4 <= n; i += 4)
                store4_u8(o + i, quantize8_4(_mm_loadu_ps(v + i)));
#endif
        if (srgb)
            for (; i < n; i++)
                o[i] = quantize8(l2s_fast(j->t, v[i]));
        else
            for (; i < n; i++)
                o[i] = quantize8(v[i]);
        return;
    }
    int x0 = 0;
#ifdef RESIZE_SSE2
    if (d->bytes_per_channel == 1 && srgb && C == 4 && j->alpha == 3) {
        /* 8-bit RGBA colour, a texel per vector: unpremultiplied (alpha
         * times 1, itself), RGB encoded, alpha as it is */
        uint8_t *o = (uint8_t *)d->data + base;
        const __m128 amask = _mm_castsi128_ps(_mm_setr_epi32(0, 0, 0, -1));
        for (; x0 < w; x0++) {
            const float *p = v + (size_t)x0 * 4;
            float a = p[3];
            float inv = a > 1.0f / 65536.0f ? 1.0f / a : 0.0f;
            __m128 m = _mm_mul_ps(_mm_loadu_ps(p), _mm_setr_ps(inv, inv, inv, 1.0f));
            __m128 e = _mm_or_ps(_mm_andnot_ps(amask, l2s_fast4(j->t, m)), _mm_and_ps(amask, _mm_loadu_ps(p)));
            store4_u8(o + (size_t)x0 * 4, quantize8_4(e));
        }
    }
#endif
    for (int x = x0; x < w; x++) {
        float *p = v + (size_t)x * (size_t)C;
        if (kind == TEXRES__RESIZE_COLOR && j->alpha >= 0) {
            float a = p[j->alpha];
            float inv = a > 1.0f / 65536.0f ? 1.0f / a : 0.0f;
            for (int c = 0; c < C; c++)
                if (c != j->alpha)
                    p[c] *= inv;
        }
        for (int c = 0; c < C; c++) {
            float val = p[c];
            if (srgb && c != j->alpha)
                val = d->bytes_per_channel == 1 ? l2s_fast(j->t, val) : texres__linear_to_srgb(clamp01(val));
            store(d, base + (size_t)x * (size_t)C + (size_t)c, val);
        }
    }
}

/* acc[i] += r[i] * wk, four at a time where SSE is there: the same
 * product and sum per value, so the same bits (-O2 leaves it scalar). */
static void add_scaled(float *restrict acc, const float *restrict r, float wk, size_t n)
{
    size_t i = 0;
#if defined(__SSE__) || defined(_M_X64)
    __m128 w4 = _mm_set1_ps(wk);
    for (; i + 4 <= n; i += 4)
        _mm_storeu_ps(acc + i, _mm_add_ps(_mm_loadu_ps(acc + i), _mm_mul_ps(_mm_loadu_ps(r + i), w4)));
#endif
    for (; i < n; i++)
        acc[i] += r[i] * wk;
}

#ifdef RESIZE_SSE2
#define VERTICAL_MAX_TAPS 64
/* sum[i] = 0 + rows[0][i] * wt[0] + rows[1][i] * wt[1] + ..., in that
 * order (add_scaled's sums, tap by tap), sixteen values at a time in
 * registers instead of through sum once per tap. */
static void vertical_sum(float *restrict sum, const float *const *rows, const float *wt, int cnt, size_t n)
{
    size_t i = 0;
    for (; i + 16 <= n; i += 16) {
        __m128 s0 = _mm_setzero_ps(), s1 = s0, s2 = s0, s3 = s0;
        for (int k = 0; k < cnt; k++) {
            const float *r = rows[k] + i;
            __m128 w4 = _mm_set1_ps(wt[k]);
            s0 = _mm_add_ps(s0, _mm_mul_ps(_mm_loadu_ps(r), w4));
            s1 = _mm_add_ps(s1, _mm_mul_ps(_mm_loadu_ps(r + 4), w4));
            s2 = _mm_add_ps(s2, _mm_mul_ps(_mm_loadu_ps(r + 8), w4));
            s3 = _mm_add_ps(s3, _mm_mul_ps(_mm_loadu_ps(r + 12), w4));
        }
        _mm_storeu_ps(sum + i, s0);
        _mm_storeu_ps(sum + i + 4, s1);
        _mm_storeu_ps(sum + i + 8, s2);
        _mm_storeu_ps(sum + i + 12, s3);
    }
    for (; i < n; i++) {
        float v = 0;
        for (int k = 0; k < cnt; k++)
            v += rows[k][i] * wt[k];
        sum[i] = v;
    }
}
#endif

/* Output rows [chunk * chunk_rows, +chunk_rows): each intermediate row is
 * made when the first output row needs it and kept in a ring of ring_rows
 * until none does (the rows a 16-row band of the whole intermediate image
 * would give, without that image); a chunk's first rows repeat the few its
 * neighbour made. With same_y the rows go straight out. */
static void resize_chunk(void *user, int chunk, int worker)
{
    (void)worker;
    job *j = user;
    int C = j->C, w = j->dst->width, H = j->dst->height;
    size_t n = (size_t)w * (size_t)C, sn = (size_t)j->src->width * (size_t)C;
    int y0 = chunk * j->chunk_rows, y1 = y0 + j->chunk_rows < H ? y0 + j->chunk_rows : H;
    int cap = j->same_y ? 1 : j->ring_rows;
    /* row and acc get a texel of zeros after the end, which the horizontal
     * pass's vector loads of the last texel read (and drop) */
    bool own = !j->scratch;
    float *row, *acc, *ring, *sum;
    if (own) {
        row = texres__alloc(j->ctx, (sn + 4) * sizeof *row), acc = texres__alloc(j->ctx, (sn + 4) * sizeof *acc);
        ring = texres__alloc(j->ctx, (size_t)cap * n * sizeof *ring), sum = texres__alloc(j->ctx, n * sizeof *sum);
    } else {
        row = j->scratch, acc = row + sn + 4, ring = acc + sn + 4, sum = ring + (size_t)cap * n;
    }
    if (!row || !acc || !ring || !sum) {
        atomic_store(&j->failed, 1);
        goto done;
    }
    memset(row + sn, 0, 4 * sizeof *row);
    memset(acc + sn, 0, 4 * sizeof *acc);
    if (j->same_y) {
        for (int y = y0; y < y1; y++)
            horizontal_row(j, y, row, acc, ring);
        goto done;
    }
    const axis *a = &j->ay;
    int lo = 0, hi = 0; /* the ring holds intermediate rows [lo, hi), row r in slot r % cap */
    for (int y = y0; y < y1; y++) {
        int s = a->start[y], e = s + a->count[y];
        if (y == y0 || s < lo || hi - s > cap || e - s > cap)
            lo = hi = s;
        else
            lo = s;
        for (; hi < e; hi++)
            horizontal_row(j, hi, row, acc, ring + (size_t)(hi % cap) * n);
        const float *wt = a->weights + a->offset[y];
#ifdef RESIZE_SSE2
        if (a->count[y] <= VERTICAL_MAX_TAPS) {
            const float *rows[VERTICAL_MAX_TAPS];
            for (int k = 0; k < a->count[y]; k++)
                rows[k] = ring + (size_t)((s + k) % cap) * n;
            vertical_sum(sum, rows, wt, a->count[y], n);
            finish_row(j, y, sum);
            continue;
        }
#endif
        memset(sum, 0, n * sizeof *sum);
        for (int k = 0; k < a->count[y]; k++)
            add_scaled(sum, ring + (size_t)((s + k) % cap) * n, wt[k], n);
        finish_row(j, y, sum);
    }
done:
    if (own) {
        texres__free(j->ctx, row);
        texres__free(j->ctx, acc);
        texres__free(j->ctx, ring);
        texres__free(j->ctx, sum);
    }
}

static void run(job *j, int count, texres__task_fn fn, const char *stage)
{
    if (j->o->serial) {
        for (int i = 0; i < count; i++)
            fn(j, i, 0);
    } else {
        texres__parallel_for(j->ctx, count, fn, j, stage);
    }
}

/* Whether a keeps every input as it is (same size, no box: one tap of
 * weight 1 per output), so that its pass can be skipped. */
static bool axis_identity(const axis *a, int in_size)
{
    if (a->out_size != in_size)
        return false;
    for (int i = 0; i < in_size; i++)
        if (a->count[i] != 1 || a->start[i] != i || a->weights[a->offset[i]] != 1.0f)
            return false;
    return true;
}

/* Largest factor k <= kmax that divides n. */
static int box_factor(int n, double ratio, int no_box)
{
    if (no_box || ratio < BOX_MIN_RATIO)
        return 1;
    int kmax = (int)floor(ratio / BOX_RESIDUAL);
    for (int k = kmax; k > 1; k--)
        if (n % k == 0)
            return k;
    return 1;
}

struct texres__resizer {
    texres_context *ctx;
    tables t;       /* s2l_16 made on the first 16-bit colour image */
    float *scratch; /* serial runs: row, acc, ring and sum of the one task, grown as needed */
    size_t scratch_n;
};

texres_result texres__resizer_create(texres_context *ctx, texres__resizer **out)
{
    *out = NULL;
    texres__resizer *rz = texres__calloc(ctx, 1, sizeof *rz);
    if (!rz)
        return TEXRES_ERROR_OUT_OF_MEMORY;
    rz->ctx = ctx;
    tables_init(&rz->t);
    rz->t.s2l_16 = NULL;
    *out = rz;
    return TEXRES_OK;
}

void texres__resizer_release(texres__resizer *rz)
{
    if (!rz)
        return;
    texres__free(rz->ctx, rz->t.s2l_16);
    texres__free(rz->ctx, rz->scratch);
    texres__free(rz->ctx, rz);
}

/* The resize of src into dst (allocated, of src's layout); false when out
 * of memory. */
static bool resize_run(texres__resizer *rz, const texres__pixels *src, texres__pixels *dst,
                       const texres__resize_options *o)
{
    texres_context *ctx = rz->ctx;
    int width = dst->width, height = dst->height;
    job j = {.ctx = ctx, .src = src, .dst = dst, .o = o, .t = &rz->t, .C = src->channels};
    bool ok = false;
    atomic_init(&j.failed, 0);
    j.alpha = o->kind == TEXRES__RESIZE_COLOR && (j.C == 2 || j.C == 4) ? j.C - 1 : -1;
    if (o->kind == TEXRES__RESIZE_COLOR && src->bytes_per_channel == 2 && !rz->t.s2l_16) {
        float *s2l = texres__alloc(ctx, 65536 * sizeof *s2l);
        if (!s2l)
            return false;
        for (int i = 0; i < 65536; i++)
            s2l[i] = texres__srgb_to_linear((float)i / 65535.0f);
        rz->t.s2l_16 = s2l;
    }
    j.bx = box_factor(src->width, (double)src->width / width, o->no_box);
    j.by = box_factor(src->height, (double)src->height / height, o->no_box);
    j.mid_w = src->width / j.bx;
    j.mid_h = src->height / j.by;
    if (!axis_make(ctx, &j.ax, j.mid_w, width, o->filter) || !axis_make(ctx, &j.ay, j.mid_h, height, o->filter))
        goto done;
    /* An axis the resize leaves alone (the analysis's one-axis halvings)
     * costs neither a pass nor, vertically, the intermediate image. */
    j.same_y = j.by == 1 && axis_identity(&j.ay, j.mid_h);
    j.same_x = !j.same_y && j.bx == 1 && j.by == 1 && axis_identity(&j.ax, j.mid_w); /* not under a vertical box */
    size_t ring_n;
    j.ring_rows = 1;
    for (int y = 0; y < height; y++)
        if (j.ay.count[y] > j.ring_rows)
            j.ring_rows = j.ay.count[y];
    if (!texres__mul_ok((size_t)j.ring_rows, (size_t)width * (size_t)j.C, &ring_n) ||
        !texres__mul_ok(ring_n, sizeof(float), &ring_n))
        goto done;
    /* serial: one task, each intermediate row made once, in the resizer's
     * scratch; else a few tasks per thread, whose first rows are made twice */
    int tasks = o->serial ? 1 : 4 * texres_context_threads(ctx);
    int bands = (height + BAND_ROWS - 1) / BAND_ROWS;
    if (tasks > bands)
        tasks = bands;
    if (tasks < 1)
        tasks = 1;
    if (o->serial) {
        /* row and acc (source width + 4 each), the ring, sum (as resize_chunk lays them out) */
        size_t sn = (size_t)src->width * (size_t)j.C, n = (size_t)width * (size_t)j.C;
        size_t cap = j.same_y ? 1 : (size_t)j.ring_rows, need = 2 * (sn + 4) + cap * n + n;
        if (need > rz->scratch_n) {
            float *sc = texres__calloc(ctx, need, sizeof *sc);
            if (!sc)
                goto done;
            texres__free(ctx, rz->scratch);
            rz->scratch = sc;
            rz->scratch_n = need;
        }
        j.scratch = rz->scratch;
    }
    j.chunk_rows = (height + tasks - 1) / tasks;
    run(&j, (height + j.chunk_rows - 1) / j.chunk_rows, resize_chunk, "resize");
    ok = !atomic_load(&j.failed);
done:
    axis_free(ctx, &j.ax);
    axis_free(ctx, &j.ay);
    return ok;
}

texres_result texres__resizer_run(texres__resizer *rz, const texres__pixels *src, texres__pixels *dst,
                                  const texres__resize_options *opts, const char *name)
{
    static const texres__resize_options defaults = {0};
    if (!name)
        name = "image";
    if (!rz || !src || !src->data || !dst || !dst->data || src->width < 1 || src->height < 1 || src->channels < 1 ||
        src->channels > 4 || dst->width < 1 || dst->height < 1 || dst->channels != src->channels ||
        dst->bytes_per_channel != src->bytes_per_channel)
        return rz ? texres__error(rz->ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: nothing to resize", name)
                  : TEXRES_ERROR_INVALID_ARGUMENT;
    if (!resize_run(rz, src, dst, opts ? opts : &defaults))
        return texres__error(rz->ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory resizing to %dx%d", name,
                             dst->width, dst->height);
    return TEXRES_OK;
}

/* The levels a along u and b along v that reduce n_u x n_v to w x h, each
 * level halving an axis (max(n >> 1, 1)); false when w x h is no such
 * reduction (or src's own size). */
static bool mip_levels(int nu, int nv, int w, int h, int *a, int *b)
{
    *a = *b = 0;
    while (nu > w && nu > 1)
        nu >>= 1, ++*a;
    while (nv > h && nv > 1)
        nv >>= 1, ++*b;
    return nu == w && nv == h && *a + *b > 0;
}

bool texres__resize_chains(int src_width, int src_height, int width, int height)
{
    int a, b;
    return mip_levels(src_width, src_height, width, height, &a, &b);
}

/* One step of the chain: cur halved along u (0) or v (1) into *next (allocated). */
static bool chain_step(texres_context *ctx, texres__resizer *rz, const texres__pixels *cur, int along,
                       const texres__resize_options *o, const char *name, texres__pixels *next)
{
    *next = (texres__pixels){.width = along == 0 ? (cur->width > 1 ? cur->width >> 1 : 1) : cur->width,
                             .height = along == 1 ? (cur->height > 1 ? cur->height >> 1 : 1) : cur->height,
                             .channels = cur->channels,
                             .bytes_per_channel = cur->bytes_per_channel,
                             .format = cur->format};
    if (texres__pixels_alloc(ctx, next, name) != TEXRES_OK)
        return false;
    if (resize_run(rz, cur, next, o))
        return true;
    texres__pixels_free(ctx, next);
    return false;
}

/* src reduced by a levels along u and b along v as a mip chain makes them:
 * per level, u halved then v, each from the one before. */
static bool chain_run(texres_context *ctx, texres__resizer *rz, const texres__pixels *src, int a, int b,
                      const texres__resize_options *o, const char *name, texres__pixels *out)
{
    texres__pixels cur = *src, next;
    bool owned = false;
    while (a > 0 || b > 0) {
        for (int along = 0; along < 2; along++) {
            int *left = along == 0 ? &a : &b;
            if (*left == 0)
                continue;
            bool ok = chain_step(ctx, rz, &cur, along, o, name, &next);
            if (owned)
                texres__pixels_free(ctx, &cur);
            if (!ok)
                return false;
            cur = next;
            owned = true;
            --*left;
        }
    }
    *out = cur;
    return true;
}

texres_result texres__resize(texres_context *ctx, const texres__pixels *src, int width, int height,
                             const texres__resize_options *opts, const char *name, texres__pixels *out)
{
    if (!ctx)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    if (!name)
        name = "image";
    static const texres__resize_options defaults = {0};
    const texres__resize_options *o = opts ? opts : &defaults;
    if (!src || !src->data || !out || src->width < 1 || src->height < 1 || src->channels < 1 || src->channels > 4)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: nothing to resize", name);
    texres__pixels dst = {.width = width,
                          .height = height,
                          .channels = src->channels,
                          .bytes_per_channel = src->bytes_per_channel,
                          .format = src->format};
    if (width < 1 || height < 1)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: target size %dx%d is empty", name, width, height);
    int a, b; /* a chain allocates its own steps, each under src's size */
    bool chain = !o->one_step && !o->out_normal_length && mip_levels(src->width, src->height, width, height, &a, &b);
    texres_result r = chain ? TEXRES_OK : texres__pixels_alloc(ctx, &dst, name);
    if (r != TEXRES_OK)
        return r;
    texres__resizer *rz = NULL;
    if (texres__resizer_create(ctx, &rz) != TEXRES_OK ||
        !(chain ? chain_run(ctx, rz, src, a, b, o, name, &dst) : resize_run(rz, src, &dst, o))) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory resizing to %dx%d", name, width, height);
        texres__pixels_free(ctx, &dst); /* a failed chain left it empty */
    } else {
        *out = dst;
    }
    texres__resizer_release(rz);
    return r;
}
