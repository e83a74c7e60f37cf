/* Ray differentials (Igehy 1999): transfer of offset rays to the hit's
 * tangent plane and the UV Jacobian that follows. Pure functions, shared by
 * every backend that traces rays; the arithmetic is differentials.h's, so
 * these and the pre-pass's inlined steps give the same bits. */
#include "differentials.h"

bool texres__transfer(texres__v3 d, float t, texres__v3 n, texres__v3 dorg, texres__v3 ddir, texres__v3 *out_dp)
{
    return texres__transfer_nd(d, t, n, texres__v3_dot(n, d), texres__v3_dot(n, n), dorg, ddir, out_dp);
}

bool texres__plane_deltas(texres__v3 p0, texres__v3 p1, texres__v3 p2, texres__v3 dpdx, texres__v3 dpdy,
                          float out_ab[4])
{
    return texres__plane_deltas_edges(texres__v3_sub(p1, p0), texres__v3_sub(p2, p0), dpdx, dpdy, out_ab);
}

bool texres__uv_from_deltas(const float ab[4], const float *t0, const float *t1, const float *t2, float out[4])
{
    return texres__uv_jacobian(ab, t0, t1, t2, out);
}

void texres__reflect(texres__v3 d, const texres__v3 dd[2], texres__v3 n, const texres__v3 dn[2], texres__v3 *out_r,
                     texres__v3 out_dr[2])
{
    texres__reflect_inline(d, dd, n, dn, out_r, out_dr);
}

bool texres__refract(texres__v3 d, const texres__v3 dd[2], texres__v3 n, const texres__v3 dn[2], float eta,
                     texres__v3 *out_t, texres__v3 out_dt[2])
{
    return texres__refract_inline(d, dd, n, dn, eta, out_t, out_dt);
}
