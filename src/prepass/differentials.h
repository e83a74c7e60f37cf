/* Private: the ray-differential arithmetic of differentials.c as inline
 * functions, for the per-hit loop of raytrace.c, where a call per step and
 * the vectors passed through memory cost more than the arithmetic. Each does
 * the operations of its namesake in prepass.h in the same order and
 * precision (C11 contracts no multiply-add), so the two give the same bits;
 * differentials.c's functions are these. */
#ifndef TEXRES_PREPASS_DIFFERENTIALS_H
#define TEXRES_PREPASS_DIFFERENTIALS_H

#include "prepass.h"

#include <math.h>

/* texres__transfer, given n.d as a double (shared by a ray's two offsets). */
static inline bool texres__transfer_nd(texres__v3 d, float t, texres__v3 n, double nd, float nn, texres__v3 dorg,
                                       texres__v3 ddir, texres__v3 *out_dp)
{
    /* t' = n.(p - o') / n.d' with p = o + t d; then
     * dp = o' + t' d' - p = dorg + t' ddir - ((n.dorg + t n.ddir) / n.d') d. */
    double ndd = texres__v3_dot(n, ddir), ndo = texres__v3_dot(n, dorg);
    double nd1 = nd + ndd;
    /* |n.d'| > 1e-9 |n| |d'|, squared: no square roots on the per-hit path */
    texres__v3 d1 = texres__v3_add(d, ddir);
    double scale2 = (double)nn * (double)texres__v3_dot(d1, d1);
    if (!(nd1 * nd1 > 1e-18 * scale2))
        return false;
    double t1 = ((double)t * nd - ndo) / nd1;
    double k = (ndo + (double)t * ndd) / nd1;
    texres__v3 dp = texres__v3_make((float)(dorg.x + t1 * ddir.x - k * d.x), (float)(dorg.y + t1 * ddir.y - k * d.y),
                                    (float)(dorg.z + t1 * ddir.z - k * d.z));
    if (!(t1 > 0) || !isfinite(dp.x) || !isfinite(dp.y) || !isfinite(dp.z))
        return false;
    *out_dp = dp;
    return true;
}

/* Both of a ray's differentials, as texres__transfer(0) &&
 * texres__transfer(1): out_dp[1] is not written when the first fails. */
static inline bool texres__transfer_pair(texres__v3 d, float t, texres__v3 n, const texres__v3 dorg[2],
                                         const texres__v3 ddir[2], texres__v3 out_dp[2])
{
    double nd = texres__v3_dot(n, d);
    float nn = texres__v3_dot(n, n);
    return texres__transfer_nd(d, t, n, nd, nn, dorg[0], ddir[0], &out_dp[0]) &&
           texres__transfer_nd(d, t, n, nd, nn, dorg[1], ddir[1], &out_dp[1]);
}

/* texres__plane_deltas from the triangle's edges e1 = p1 - p0, e2 = p2 - p0. */
static inline bool texres__plane_deltas_edges(texres__v3 e1, texres__v3 e2, texres__v3 dpdx, texres__v3 dpdy,
                                              float out_ab[4])
{
    double d00 = texres__v3_dot(e1, e1), d01 = texres__v3_dot(e1, e2), d11 = texres__v3_dot(e2, e2);
    double det = d00 * d11 - d01 * d01;
    if (!(det > 1e-12 * d00 * d11) || !(det > 0))
        return false;
    double inv = 1.0 / det;
    double w1 = texres__v3_dot(dpdx, e1), w2 = texres__v3_dot(dpdx, e2);
    out_ab[0] = (float)((d11 * w1 - d01 * w2) * inv);
    out_ab[1] = (float)((d00 * w2 - d01 * w1) * inv);
    w1 = texres__v3_dot(dpdy, e1), w2 = texres__v3_dot(dpdy, e2);
    out_ab[2] = (float)((d11 * w1 - d01 * w2) * inv);
    out_ab[3] = (float)((d00 * w2 - d01 * w1) * inv);
    return true;
}

static inline bool texres__uv_jacobian(const float ab[4], const float *t0, const float *t1, const float *t2,
                                       float out[4])
{
    float du1 = t1[0] - t0[0], dv1 = t1[1] - t0[1];
    float du2 = t2[0] - t0[0], dv2 = t2[1] - t0[1];
    /* A triangle with (nearly) no area in UV maps the texture onto a line or
     * a point: its derivatives say nothing about the resolution needed. */
    double det = (double)du1 * dv2 - (double)du2 * dv1;
    double scale = (fabs(du1) + fabs(du2)) * (fabs(dv1) + fabs(dv2));
    if (!(fabs(det) > 1e-6 * scale) || !(scale > 0))
        return false;
    out[0] = ab[0] * du1 + ab[1] * du2; /* du/dx */
    out[1] = ab[2] * du1 + ab[3] * du2; /* du/dy */
    out[2] = ab[0] * dv1 + ab[1] * dv2; /* dv/dx */
    out[3] = ab[2] * dv1 + ab[3] * dv2; /* dv/dy */
    return isfinite(out[0]) && isfinite(out[1]) && isfinite(out[2]) && isfinite(out[3]);
}

static inline void texres__reflect_inline(texres__v3 d, const texres__v3 dd[2], texres__v3 n, const texres__v3 dn[2],
                                          texres__v3 *out_r, texres__v3 out_dr[2])
{
    /* r = d - 2(d.n)n;  dr = dd - 2[(d.n) dn + (dd.n + d.dn) n] */
    float dn0 = texres__v3_dot(d, n);
    *out_r = texres__v3_sub(d, texres__v3_scale(n, 2 * dn0));
    for (int k = 0; k < 2; k++) {
        float ddn = texres__v3_dot(dd[k], n) + texres__v3_dot(d, dn[k]);
        out_dr[k] = texres__v3_sub(
            dd[k], texres__v3_scale(texres__v3_add(texres__v3_scale(dn[k], dn0), texres__v3_scale(n, ddn)), 2));
    }
}

static inline bool texres__refract_inline(texres__v3 d, const texres__v3 dd[2], texres__v3 n, const texres__v3 dn[2],
                                          float eta, texres__v3 *out_t, texres__v3 out_dt[2])
{
    /* t = eta d + mu n, mu = eta cos_i - cos_t, cos_i = -d.n;
     * dmu = (eta - eta^2 cos_i / cos_t) dcos_i;  dt = eta dd + mu dn + dmu n */
    float cos_i = -texres__v3_dot(d, n);
    float sin2_t = eta * eta * (1 - cos_i * cos_i);
    if (sin2_t >= 1)
        return false;
    float cos_t = sqrtf(1 - sin2_t);
    float mu = eta * cos_i - cos_t;
    *out_t = texres__v3_add(texres__v3_scale(d, eta), texres__v3_scale(n, mu));
    float g = eta - eta * eta * cos_i / cos_t; /* the same for both offsets */
    for (int k = 0; k < 2; k++) {
        float dcos_i = -(texres__v3_dot(dd[k], n) + texres__v3_dot(d, dn[k]));
        float dmu = g * dcos_i;
        out_dt[k] = texres__v3_add(texres__v3_scale(dd[k], eta),
                                   texres__v3_add(texres__v3_scale(dn[k], mu), texres__v3_scale(n, dmu)));
    }
    return true;
}

/* ---- four rays at a time: the same arithmetic lane by lane (a vector
 * operation rounds each lane as the scalar one does), for the pre-pass's
 * hits in structure-of-arrays form. GCC/Clang vector extensions. Four
 * doubles are wider than SSE's registers: GCC splits them in two, and warns
 * (at the end of each file that includes this one, so the warning is off
 * for the rest of it) that passing them between functions built with and
 * without AVX would differ. They are passed only between these static
 * functions, inlined, in one file. */
#if defined(__clang__)
#if __has_warning("-Wpsabi") /* clang warns at each use */
#pragma clang diagnostic ignored "-Wpsabi"
#endif
#elif defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif
typedef float texres__f4 __attribute__((vector_size(16)));
typedef int32_t texres__i4 __attribute__((vector_size(16)));
typedef double texres__d4 __attribute__((vector_size(32)));
typedef int64_t texres__l4 __attribute__((vector_size(32)));

typedef struct texres__v3x4 {
    texres__f4 x, y, z;
} texres__v3x4;

static inline texres__f4 texres__dot4(texres__v3x4 a, texres__v3x4 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline texres__d4 texres__wide4(texres__f4 a) { return __builtin_convertvector(a, texres__d4); }
static inline texres__f4 texres__narrow4(texres__d4 a) { return __builtin_convertvector(a, texres__f4); }
static inline texres__i4 texres__mask4(texres__l4 m) { return __builtin_convertvector(m, texres__i4); }
/* x - x is 0 for a finite x, NaN for an infinite one or a NaN */
static inline texres__i4 texres__finite4(texres__f4 a) { return (a - a) == 0; }

/* Lane by lane: m ? a : b (m's lanes all ones or zeros). */
static inline texres__f4 texres__select4(texres__i4 m, texres__f4 a, texres__f4 b)
{
    return (texres__f4)((m & (texres__i4)a) | (~m & (texres__i4)b));
}
static inline texres__v3x4 texres__select3x4(texres__i4 m, texres__v3x4 a, texres__v3x4 b)
{
    return (texres__v3x4){texres__select4(m, a.x, b.x), texres__select4(m, a.y, b.y), texres__select4(m, a.z, b.z)};
}
static inline texres__v3x4 texres__add3x4(texres__v3x4 a, texres__v3x4 b)
{
    return (texres__v3x4){a.x + b.x, a.y + b.y, a.z + b.z};
}
static inline texres__v3x4 texres__sub3x4(texres__v3x4 a, texres__v3x4 b)
{
    return (texres__v3x4){a.x - b.x, a.y - b.y, a.z - b.z};
}
static inline texres__v3x4 texres__scale3x4(texres__v3x4 a, texres__f4 s)
{
    return (texres__v3x4){a.x * s, a.y * s, a.z * s};
}
/* sqrtf per lane: the scalar square root's bits (and no vector intrinsic) */
static inline texres__f4 texres__sqrt4(texres__f4 a)
{
    return (texres__f4){sqrtf(a[0]), sqrtf(a[1]), sqrtf(a[2]), sqrtf(a[3])};
}
/* texres__v3_normalize */
static inline texres__v3x4 texres__normalize3x4(texres__v3x4 a)
{
    texres__f4 l = texres__sqrt4(texres__dot4(a, a));
    return texres__select3x4(l > 0, texres__scale3x4(a, 1.0f / l), a);
}

/* texres__reflect_inline of four rays. */
static inline void texres__reflect4(texres__v3x4 d, const texres__v3x4 dd[2], texres__v3x4 n, const texres__v3x4 dn[2],
                                    texres__v3x4 *out_r, texres__v3x4 out_dr[2])
{
    texres__f4 dn0 = texres__dot4(d, n);
    *out_r = texres__sub3x4(d, texres__scale3x4(n, 2 * dn0));
    for (int k = 0; k < 2; k++) {
        texres__f4 ddn = texres__dot4(dd[k], n) + texres__dot4(d, dn[k]);
        out_dr[k] = texres__sub3x4(
            dd[k], texres__scale3x4(texres__add3x4(texres__scale3x4(dn[k], dn0), texres__scale3x4(n, ddn)),
                                    (texres__f4){2, 2, 2, 2}));
    }
}

/* texres__refract_inline of four rays: lanes of total internal reflection
 * are 0 in the mask returned (their out_t, out_dt are not meaningful). */
static inline texres__i4 texres__refract4(texres__v3x4 d, const texres__v3x4 dd[2], texres__v3x4 n,
                                          const texres__v3x4 dn[2], texres__f4 eta, texres__v3x4 *out_t,
                                          texres__v3x4 out_dt[2])
{
    texres__f4 cos_i = -texres__dot4(d, n);
    texres__f4 sin2_t = eta * eta * (1 - cos_i * cos_i);
    texres__i4 ok = ~(sin2_t >= 1);
    texres__f4 cos_t = texres__sqrt4(1 - sin2_t);
    texres__f4 mu = eta * cos_i - cos_t;
    *out_t = texres__add3x4(texres__scale3x4(d, eta), texres__scale3x4(n, mu));
    texres__f4 g = eta - eta * eta * cos_i / cos_t;
    for (int k = 0; k < 2; k++) {
        texres__f4 dcos_i = -(texres__dot4(dd[k], n) + texres__dot4(d, dn[k]));
        texres__f4 dmu = g * dcos_i;
        out_dt[k] = texres__add3x4(texres__scale3x4(dd[k], eta),
                                   texres__add3x4(texres__scale3x4(dn[k], mu), texres__scale3x4(n, dmu)));
    }
    return ok;
}

/* texres__transfer of four rays' offsets (dorg, ddir) to their hits; lanes
 * where it fails are 0 in the mask returned (their dp is not meaningful). */
static inline texres__i4 texres__transfer4(texres__v3x4 d, texres__f4 t, texres__v3x4 n, texres__d4 nd, texres__f4 nn,
                                           texres__v3x4 dorg, texres__v3x4 ddir, texres__v3x4 *out_dp)
{
    texres__d4 ndd = texres__wide4(texres__dot4(n, ddir)), ndo = texres__wide4(texres__dot4(n, dorg));
    texres__d4 nd1 = nd + ndd;
    texres__v3x4 d1 = {d.x + ddir.x, d.y + ddir.y, d.z + ddir.z};
    texres__d4 scale2 = texres__wide4(nn) * texres__wide4(texres__dot4(d1, d1));
    texres__i4 ok = texres__mask4(nd1 * nd1 > 1e-18 * scale2);
    texres__d4 td = texres__wide4(t);
    texres__d4 t1 = (td * nd - ndo) / nd1;
    texres__d4 k = (ndo + td * ndd) / nd1;
    out_dp->x = texres__narrow4(texres__wide4(dorg.x) + t1 * texres__wide4(ddir.x) - k * texres__wide4(d.x));
    out_dp->y = texres__narrow4(texres__wide4(dorg.y) + t1 * texres__wide4(ddir.y) - k * texres__wide4(d.y));
    out_dp->z = texres__narrow4(texres__wide4(dorg.z) + t1 * texres__wide4(ddir.z) - k * texres__wide4(d.z));
    ok &= texres__mask4(t1 > 0);
    ok &= texres__finite4(out_dp->x) & texres__finite4(out_dp->y) & texres__finite4(out_dp->z);
    return ok;
}

/* texres__plane_deltas_edges of four triangles; out_ab[i] lane l is
 * out_ab[i] of hit l. */
static inline texres__i4 texres__plane_deltas4(texres__v3x4 e1, texres__v3x4 e2, texres__v3x4 dpdx, texres__v3x4 dpdy,
                                               texres__f4 out_ab[4])
{
    texres__d4 d00 = texres__wide4(texres__dot4(e1, e1)), d01 = texres__wide4(texres__dot4(e1, e2)),
               d11 = texres__wide4(texres__dot4(e2, e2));
    texres__d4 det = d00 * d11 - d01 * d01;
    texres__i4 ok = texres__mask4(det > 1e-12 * d00 * d11) & texres__mask4(det > 0);
    texres__d4 inv = 1.0 / det;
    texres__d4 w1 = texres__wide4(texres__dot4(dpdx, e1)), w2 = texres__wide4(texres__dot4(dpdx, e2));
    out_ab[0] = texres__narrow4((d11 * w1 - d01 * w2) * inv);
    out_ab[1] = texres__narrow4((d00 * w2 - d01 * w1) * inv);
    w1 = texres__wide4(texres__dot4(dpdy, e1)), w2 = texres__wide4(texres__dot4(dpdy, e2));
    out_ab[2] = texres__narrow4((d11 * w1 - d01 * w2) * inv);
    out_ab[3] = texres__narrow4((d00 * w2 - d01 * w1) * inv);
    return ok;
}

/* Both differentials of four hits (texres__transfer_pair) on triangles of
 * edges e1, e2: their normals e1 x e2 (texres__v3_cross) in *out_ng. */
static inline texres__i4 texres__transfer_pair4(texres__v3x4 e1, texres__v3x4 e2, texres__v3x4 d, texres__f4 t,
                                                const texres__v3x4 dorg[2], const texres__v3x4 ddir[2],
                                                texres__v3x4 *out_ng, texres__v3x4 out_dp[2])
{
    texres__v3x4 ng = {e1.y * e2.z - e1.z * e2.y, e1.z * e2.x - e1.x * e2.z, e1.x * e2.y - e1.y * e2.x};
    *out_ng = ng;
    texres__d4 nd = texres__wide4(texres__dot4(ng, d));
    texres__f4 nn = texres__dot4(ng, ng);
    texres__i4 ok = texres__transfer4(d, t, ng, nd, nn, dorg[0], ddir[0], &out_dp[0]);
    return ok & texres__transfer4(d, t, ng, nd, nn, dorg[1], ddir[1], &out_dp[1]);
}

#endif
