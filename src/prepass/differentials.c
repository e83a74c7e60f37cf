/* Ray differentials (Igehy 1999): transfer of offset rays to the hit's
 * tangent plane and the UV Jacobian that follows. Pure functions, shared by
 * every backend that traces rays. */
#include "prepass.h"

#include <math.h>

bool texres__transfer(texres__v3 d, float t, texres__v3 n, texres__v3 dorg, texres__v3 ddir, texres__v3 *out_dp)
{
    /* t' = n.(p - o') / n.d' with p = o + t d; then
     * dp = o' + t' d' - p = dorg + t' ddir - ((n.dorg + t n.ddir) / n.d') d. */
    double nd = texres__v3_dot(n, d), ndd = texres__v3_dot(n, ddir), ndo = texres__v3_dot(n, dorg);
    double nd1 = nd + ndd;
    /* |n.d'| > 1e-9 |n| |d'|, squared: no square roots on the per-hit path */
    texres__v3 d1 = texres__v3_add(d, ddir);
    double scale2 = (double)texres__v3_dot(n, n) * (double)texres__v3_dot(d1, d1);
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

bool texres__plane_deltas(texres__v3 p0, texres__v3 p1, texres__v3 p2, texres__v3 dpdx, texres__v3 dpdy,
                          float out_ab[4])
{
    texres__v3 e1 = texres__v3_sub(p1, p0), e2 = texres__v3_sub(p2, p0);
    double d00 = texres__v3_dot(e1, e1), d01 = texres__v3_dot(e1, e2), d11 = texres__v3_dot(e2, e2);
    double det = d00 * d11 - d01 * d01;
    if (!(det > 1e-12 * d00 * d11) || !(det > 0))
        return false;
    double inv = 1.0 / det;
    texres__v3 w[2] = {dpdx, dpdy};
    for (int k = 0; k < 2; k++) {
        double w1 = texres__v3_dot(w[k], e1), w2 = texres__v3_dot(w[k], e2);
        out_ab[k * 2 + 0] = (float)((d11 * w1 - d01 * w2) * inv);
        out_ab[k * 2 + 1] = (float)((d00 * w2 - d01 * w1) * inv);
    }
    return true;
}

bool texres__uv_from_deltas(const float ab[4], const float *t0, const float *t1, const float *t2, float out[4])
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

void texres__reflect(texres__v3 d, const texres__v3 dd[2], texres__v3 n, const texres__v3 dn[2], texres__v3 *out_r,
                     texres__v3 out_dr[2])
{
    /* r = d - 2(d.n)n;  dr = dd - 2[(d.n) dn + (dd.n + d.dn) n] */
    float dn0 = texres__v3_dot(d, n);
    *out_r = texres__v3_sub(d, texres__v3_scale(n, 2 * dn0));
    for (int k = 0; k < 2; k++) {
        float ddn = texres__v3_dot(dd[k], n) + texres__v3_dot(d, dn[k]);
        out_dr[k] = texres__v3_sub(dd[k], texres__v3_scale(texres__v3_add(texres__v3_scale(dn[k], dn0),
                                                                          texres__v3_scale(n, ddn)),
                                                           2));
    }
}

bool texres__refract(texres__v3 d, const texres__v3 dd[2], texres__v3 n, const texres__v3 dn[2], float eta,
                     texres__v3 *out_t, texres__v3 out_dt[2])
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
    for (int k = 0; k < 2; k++) {
        float dcos_i = -(texres__v3_dot(dd[k], n) + texres__v3_dot(d, dn[k]));
        float dmu = (eta - eta * eta * cos_i / cos_t) * dcos_i;
        out_dt[k] = texres__v3_add(texres__v3_scale(dd[k], eta),
                                   texres__v3_add(texres__v3_scale(dn[k], mu), texres__v3_scale(n, dmu)));
    }
    return true;
}
