/* The verification path tracer (texres_render_run) on Embree 3: glTF
 * metallic-roughness materials (GGX specular, Lambert diffuse, normal maps,
 * emission, thin transmission, alpha), punctual lights and an environment
 * map with multiple importance sampling, and texture lookups filtered by
 * ray differentials (the pre-pass's own helpers) so that texture
 * resolution shows in the picture. Invariant: every random number is a
 * hash of (seed, pixel, sample, dimension) and every tile writes only its
 * own pixels, so the image is the same bytes for any thread count. */
#include "render.h"
#include "../prepass/prepass.h"
#include "../prepass/rtscene.h"

#include <math.h>
#include <stdatomic.h>
#include <stdio.h>
#include <string.h>

#define PI_F 3.14159265358979f
#define MAX_LAYERS 16      /* pass-throughs (cut-outs, BLEND, thin glass) per path */
#define MIN_ROUGHNESS 0.03f
#define ROUGH_SPREAD 0.2f     /* lobes from this roughness on widen a ray's differentials to their cone */
#define PASS_DIMS 0x40000000u /* rough glass's random dimensions, apart from the events' */

typedef struct pt_state {
    texres_scene *scene;
    texres__rt_scene rt;
    texres__texcache tex;
    texres__envmap env;
    texres__view_setup view;
    texres_render_options opts;
    float *image;                 /* linear RGB per pixel */
    int tiles_x, tiles_y;
    uint64_t *tile_rays;
} pt_state;

/* ------------------------------------------------------------------ random numbers */

static inline uint64_t mix64(uint64_t z)
{
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* Uniform in [0, 1) for one dimension of one sample of one pixel. */
static inline float rnd(uint64_t key, uint32_t dim)
{
    return (float)(mix64(key ^ ((uint64_t)dim * 0xD1B54A32D192ED03ull)) >> 40) * (1.0f / 16777216.0f);
}

static void state_release(pt_state *st)
{
    texres_context *ctx = st->scene->ctx;
    texres__rt_scene_release(ctx, &st->rt);
    texres__free(ctx, st->image);
    texres__free(ctx, st->tile_rays);
    texres__texcache_release(ctx, &st->tex);
    texres__envmap_release(ctx, &st->env);
}

/* ------------------------------------------------------------------ surfaces and materials */

typedef struct pt_hit {
    const texres__instance *in;
    const texres__mesh *m;
    const texres__material *mat; /* NULL: the glTF default material */
    const uint32_t *tri;
    texres__v3 p, ng, ns;         /* ng, ns unit; not yet faced to the ray */
    texres__v3 p0, p1, p2;
    float b1, b2;                 /* barycentrics of p1, p2 */
    texres__v3 dp[2];             /* position differentials */
    bool diff_ok;
    float uv[TEXRES_MAX_UV_SETS][2];
    float jac[TEXRES_MAX_UV_SETS][4];
    uint8_t uv_ok;                /* bit per set with a Jacobian */
} pt_hit;

typedef struct pt_material {
    texres__v3 base;
    float alpha;
    float metallic, roughness, transmission, ior;
    texres__v3 emissive;
    texres__v3 n;                 /* shading normal, normal map applied, unit */
} pt_material;

static texres__v3 load3(const float *a, uint32_t i) { return texres__v3_make(a[i * 3], a[i * 3 + 1], a[i * 3 + 2]); }

static void surface(const pt_state *st, const struct RTCRayHit *rh, const texres__v3 dorg[2], const texres__v3 ddir[2],
                    pt_hit *h)
{
    const texres_scene *scene = st->scene;
    h->in = &scene->instances[rh->hit.instID[0]];
    h->m = &scene->meshes[h->in->mesh];
    h->mat = h->m->material >= 0 ? &scene->materials[h->m->material] : NULL;
    h->tri = h->m->indices + 3 * (size_t)rh->hit.primID;
    const uint32_t *tri = h->tri;
    h->p0 = texres__m4_point(h->in->transform, load3(h->m->positions, tri[0]));
    h->p1 = texres__m4_point(h->in->transform, load3(h->m->positions, tri[1]));
    h->p2 = texres__m4_point(h->in->transform, load3(h->m->positions, tri[2]));
    h->b1 = rh->hit.u;
    h->b2 = rh->hit.v;
    float b0 = 1 - h->b1 - h->b2;
    texres__v3 e1 = texres__v3_sub(h->p1, h->p0), e2 = texres__v3_sub(h->p2, h->p0);
    texres__v3 ng = texres__v3_cross(e1, e2);
    h->p = texres__v3_add(h->p0, texres__v3_add(texres__v3_scale(e1, h->b1), texres__v3_scale(e2, h->b2)));
    h->ng = texres__v3_normalize(ng);
    h->ns = h->ng;
    if (h->m->normals) {
        const float *nm = st->rt.normal_matrices + 9 * (size_t)rh->hit.instID[0];
        texres__v3 n0 = texres__m3_apply(nm, load3(h->m->normals, tri[0]));
        texres__v3 n1 = texres__m3_apply(nm, load3(h->m->normals, tri[1]));
        texres__v3 n2 = texres__m3_apply(nm, load3(h->m->normals, tri[2]));
        texres__v3 n = texres__v3_add(texres__v3_scale(n0, b0),
                                      texres__v3_add(texres__v3_scale(n1, h->b1), texres__v3_scale(n2, h->b2)));
        if (texres__v3_length(n) > 0)
            h->ns = texres__v3_normalize(n);
    }
    texres__v3 d = texres__v3_make(rh->ray.dir_x, rh->ray.dir_y, rh->ray.dir_z);
    float ab[4];
    h->diff_ok = texres__transfer(d, rh->ray.tfar, ng, dorg[0], ddir[0], &h->dp[0]) &&
                 texres__transfer(d, rh->ray.tfar, ng, dorg[1], ddir[1], &h->dp[1]) &&
                 texres__plane_deltas(h->p0, h->p1, h->p2, h->dp[0], h->dp[1], ab);
    if (!h->diff_ok)
        h->dp[0] = h->dp[1] = texres__v3_make(0, 0, 0);
    h->uv_ok = 0;
    for (int k = 0; k < TEXRES_MAX_UV_SETS; k++) {
        const float *T = h->m->uvs[k];
        if (!T) {
            h->uv[k][0] = h->uv[k][1] = 0;
            continue;
        }
        for (int c = 0; c < 2; c++)
            h->uv[k][c] = b0 * T[tri[0] * 2 + c] + h->b1 * T[tri[1] * 2 + c] + h->b2 * T[tri[2] * 2 + c];
        if (h->diff_ok && texres__uv_from_deltas(ab, T + tri[0] * 2, T + tri[1] * 2, T + tri[2] * 2, h->jac[k]))
            h->uv_ok |= (uint8_t)(1u << k);
        else
            memset(h->jac[k], 0, sizeof h->jac[k]);
    }
}

/* A slot's lookup: its UV set through its KHR_texture_transform. */
static void lookup(const pt_state *st, const pt_hit *h, int slot, float out[4])
{
    const texres__material *mat = h->mat;
    const texres_texture_slot *sl = &mat->desc.slots[slot];
    const float *L = mat->slot_linear[slot];
    int k = sl->uv_set;
    float u = h->uv[k][0], v = h->uv[k][1];
    float tu = sl->offset[0] + L[0] * u + L[1] * v, tv = sl->offset[1] + L[2] * u + L[3] * v;
    const float *J = h->jac[k];
    float jac[4] = {L[0] * J[0] + L[1] * J[2], L[0] * J[1] + L[1] * J[3], L[2] * J[0] + L[3] * J[2],
                    L[2] * J[1] + L[3] * J[3]};
    texres__tex_sample(&st->tex, sl->texture, tu, tv, jac, st->opts.filter, out);
}

/* Tangent frame of the normal map's (transformed) UVs on the triangle:
 * T along +u, B along -v (glTF's v runs down the image, its normal maps'
 * green axis up, as MikkTSpace on the flipped coordinates gives). */
static texres__v3 apply_normal_map(const pt_hit *h, int slot, const float texel[4], texres__v3 n)
{
    const texres__material *mat = h->mat;
    const texres_texture_slot *sl = &mat->desc.slots[slot];
    const float *T = h->m->uvs[sl->uv_set];
    const float *L = mat->slot_linear[slot];
    if (!T)
        return n;
    const uint32_t *tri = h->tri;
    float du1r = T[tri[1] * 2] - T[tri[0] * 2], dv1r = T[tri[1] * 2 + 1] - T[tri[0] * 2 + 1];
    float du2r = T[tri[2] * 2] - T[tri[0] * 2], dv2r = T[tri[2] * 2 + 1] - T[tri[0] * 2 + 1];
    float du1 = L[0] * du1r + L[1] * dv1r, dv1 = L[2] * du1r + L[3] * dv1r;
    float du2 = L[0] * du2r + L[1] * dv2r, dv2 = L[2] * du2r + L[3] * dv2r;
    float det = du1 * dv2 - du2 * dv1;
    if (!(fabsf(det) > 1e-20f))
        return n;
    texres__v3 e1 = texres__v3_sub(h->p1, h->p0), e2 = texres__v3_sub(h->p2, h->p0);
    texres__v3 dpdu = texres__v3_scale(texres__v3_sub(texres__v3_scale(e1, dv2), texres__v3_scale(e2, dv1)), 1 / det);
    texres__v3 dpdv = texres__v3_scale(texres__v3_sub(texres__v3_scale(e2, du1), texres__v3_scale(e1, du2)), 1 / det);
    texres__v3 t = texres__v3_sub(dpdu, texres__v3_scale(n, texres__v3_dot(n, dpdu)));
    if (!(texres__v3_length(t) > 0))
        return n;
    t = texres__v3_normalize(t);
    texres__v3 b = texres__v3_cross(n, t);
    if (texres__v3_dot(b, dpdv) > 0)
        b = texres__v3_scale(b, -1);
    /* glTF: X and Y times the slot's scale, then normalized (a scale past
     * 1000 tilts as far, and its squares stay finite) */
    float st = fminf(fmaxf(texres_slot_strength(sl), -1000.0f), 1000.0f);
    float x = (texel[0] * 2 - 1) * st, y = (texel[1] * 2 - 1) * st, z = texel[2] * 2 - 1;
    texres__v3 r = texres__v3_add(texres__v3_scale(t, x), texres__v3_add(texres__v3_scale(b, y), texres__v3_scale(n, z)));
    return texres__v3_length(r) > 0 ? texres__v3_normalize(r) : n;
}

/* Material at the hit; ns is the (ray-faced) interpolated normal. */
static void eval_material(const pt_state *st, const pt_hit *h, texres__v3 ns, bool want_normal, pt_material *out)
{
    const texres__material *mat = h->mat;
    if (!mat) { /* glTF's default material */
        *out = (pt_material){.base = texres__v3_make(1, 1, 1), .alpha = 1, .metallic = 1, .roughness = 1, .ior = 1.5f,
                             .n = ns};
        return;
    }
    const texres_material_desc *d = &mat->desc;
    out->base = texres__v3_make(d->base_color[0], d->base_color[1], d->base_color[2]);
    out->alpha = d->base_color[3];
    out->metallic = d->metallic;
    out->roughness = d->roughness;
    out->transmission = d->transmission;
    out->ior = d->ior > 0 ? d->ior : 1.5f;
    out->emissive = texres__v3_make(d->emissive[0], d->emissive[1], d->emissive[2]);
    out->n = ns;
    for (int s = 0; s < d->slot_count; s++) {
        const texres_texture_slot *sl = &d->slots[s];
        if (sl->texture < 0 || !h->m->uvs[sl->uv_set])
            continue;
        float t[4];
        switch (sl->kind) {
        case TEXRES_KIND_BASE_COLOR:
            lookup(st, h, s, t);
            out->base = texres__v3_make(out->base.x * t[0], out->base.y * t[1], out->base.z * t[2]);
            out->alpha *= t[3];
            break;
        case TEXRES_KIND_METALLIC_ROUGHNESS:
            lookup(st, h, s, t);
            out->roughness *= t[1];
            out->metallic *= t[2];
            break;
        case TEXRES_KIND_EMISSIVE:
            if (out->emissive.x > 0 || out->emissive.y > 0 || out->emissive.z > 0) {
                lookup(st, h, s, t);
                out->emissive = texres__v3_make(out->emissive.x * t[0], out->emissive.y * t[1], out->emissive.z * t[2]);
            }
            break;
        case TEXRES_KIND_TRANSMISSION:
            if (out->transmission > 0) {
                lookup(st, h, s, t);
                out->transmission *= t[0];
            }
            break;
        case TEXRES_KIND_NORMAL:
            if (want_normal) {
                lookup(st, h, s, t);
                out->n = apply_normal_map(h, s, t, ns);
            }
            break;
        default:
            break;
        }
    }
    out->roughness = out->roughness < MIN_ROUGHNESS ? MIN_ROUGHNESS : out->roughness > 1 ? 1 : out->roughness;
}

/* ------------------------------------------------------------------ BSDF */

static float luminance(texres__v3 c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }

static texres__v3 lerp3(texres__v3 a, texres__v3 b, float t)
{
    return texres__v3_add(texres__v3_scale(a, 1 - t), texres__v3_scale(b, t));
}

static texres__v3 mul3(texres__v3 a, texres__v3 b) { return texres__v3_make(a.x * b.x, a.y * b.y, a.z * b.z); }

static texres__v3 schlick(texres__v3 f0, float c)
{
    float m = 1 - (c < 0 ? 0 : c > 1 ? 1 : c), m5 = m * m * m * m * m;
    return texres__v3_add(f0, texres__v3_scale(texres__v3_sub(texres__v3_make(1, 1, 1), f0), m5));
}

typedef struct pt_bsdf {
    texres__v3 n, t, b;           /* shading frame */
    texres__v3 wo;                /* toward the viewer, unit */
    float nwo;
    float a2, a;                  /* GGX alpha^2, alpha */
    texres__v3 f0;
    texres__v3 diffuse;           /* Lambert albedo after the specular layer's share */
    float p_spec;                 /* probability of sampling the specular lobe */
    float scale;                  /* 1 / (1 - pass-through probability) */
} pt_bsdf;

static void frame(texres__v3 n, texres__v3 *t, texres__v3 *b)
{
    /* Duff et al. 2017 */
    float s = n.z >= 0 ? 1.0f : -1.0f, a = -1.0f / (s + n.z), c = n.x * n.y * a;
    *t = texres__v3_make(1 + s * n.x * n.x * a, s * c, -s * n.x);
    *b = texres__v3_make(c, s + n.y * n.y * a, -n.y);
}

static float f0_dielectric(float ior)
{
    float r = (ior - 1) / (ior + 1);
    return r * r;
}

/* b's GGX lobe: the shading frame at n (unit, facing wo) and alpha. */
static void bsdf_lobe(texres__v3 n, texres__v3 wo, float roughness, pt_bsdf *b)
{
    b->n = n;
    frame(b->n, &b->t, &b->b);
    b->wo = wo;
    b->nwo = fmaxf(texres__v3_dot(b->n, wo), 1e-4f);
    b->a = roughness * roughness;
    b->a2 = b->a * b->a;
}

static void bsdf_setup(const pt_material *m, texres__v3 wo, float pass_prob, pt_bsdf *b)
{
    bsdf_lobe(m->n, wo, m->roughness, b);
    float fd = f0_dielectric(m->ior);
    b->f0 = lerp3(texres__v3_make(fd, fd, fd), m->base, m->metallic);
    float fview = luminance(schlick(texres__v3_make(fd, fd, fd), b->nwo));
    b->diffuse = texres__v3_scale(m->base, (1 - m->metallic) * (1 - m->transmission) * (1 - fview));
    float ws = luminance(schlick(b->f0, b->nwo)), wd = luminance(b->diffuse);
    b->p_spec = ws + wd > 0 ? ws / (ws + wd) : 1;
    if (wd > 0)
        b->p_spec = fminf(fmaxf(b->p_spec, 0.1f), 0.9f);
    b->scale = pass_prob < 1 ? 1 / (1 - pass_prob) : 1;
}

static float ggx_d(const pt_bsdf *b, float nh)
{
    float c = nh * nh * (b->a2 - 1) + 1;
    return b->a2 / (PI_F * c * c);
}

static float smith_g1(const pt_bsdf *b, float nv)
{
    return 2 * nv / (nv + sqrtf(b->a2 + (1 - b->a2) * nv * nv));
}

/* f * cos(wi) and the pdf with which bsdf_sample picks wi. */
static texres__v3 bsdf_eval(const pt_bsdf *b, texres__v3 wi, float *out_pdf)
{
    float nwi = texres__v3_dot(b->n, wi);
    *out_pdf = 0;
    if (nwi <= 0)
        return texres__v3_make(0, 0, 0);
    texres__v3 h = texres__v3_add(b->wo, wi);
    float hl = texres__v3_length(h);
    if (!(hl > 0))
        return texres__v3_make(0, 0, 0);
    h = texres__v3_scale(h, 1 / hl);
    float nh = fmaxf(texres__v3_dot(b->n, h), 0), vh = fmaxf(texres__v3_dot(b->wo, h), 0);
    float D = ggx_d(b, nh), g1o = smith_g1(b, b->nwo), g1i = smith_g1(b, nwi);
    texres__v3 F = schlick(b->f0, vh);
    texres__v3 spec = texres__v3_scale(F, D * g1o * g1i / (4 * b->nwo));
    texres__v3 diff = texres__v3_scale(b->diffuse, nwi / PI_F);
    float pdf_spec = g1o * D / (4 * b->nwo), pdf_diff = nwi / PI_F;
    *out_pdf = b->p_spec * pdf_spec + (1 - b->p_spec) * pdf_diff;
    return texres__v3_scale(texres__v3_add(spec, diff), b->scale);
}

static texres__v3 to_world(const pt_bsdf *b, texres__v3 l)
{
    return texres__v3_add(texres__v3_scale(b->t, l.x), texres__v3_add(texres__v3_scale(b->b, l.y), texres__v3_scale(b->n, l.z)));
}

/* A microfacet normal seen from wo, in the world (visible-normal sampling
 * of GGX, Heitz 2018). */
static texres__v3 ggx_sample_h(const pt_bsdf *b, float u1, float u2)
{
    texres__v3 v = texres__v3_make(texres__v3_dot(b->wo, b->t), texres__v3_dot(b->wo, b->b), b->nwo);
    texres__v3 vh = texres__v3_normalize(texres__v3_make(b->a * v.x, b->a * v.y, v.z));
    float lensq = vh.x * vh.x + vh.y * vh.y;
    texres__v3 t1 = lensq > 0 ? texres__v3_scale(texres__v3_make(-vh.y, vh.x, 0), 1 / sqrtf(lensq))
                              : texres__v3_make(1, 0, 0);
    texres__v3 t2 = texres__v3_cross(vh, t1);
    float r = sqrtf(u1), phi = 2 * PI_F * u2;
    float p1 = r * cosf(phi), p2 = r * sinf(phi), s = 0.5f * (1 + vh.z);
    p2 = (1 - s) * sqrtf(fmaxf(0, 1 - p1 * p1)) + s * p2;
    texres__v3 nh = texres__v3_add(
        texres__v3_scale(t1, p1),
        texres__v3_add(texres__v3_scale(t2, p2), texres__v3_scale(vh, sqrtf(fmaxf(0, 1 - p1 * p1 - p2 * p2)))));
    return to_world(b, texres__v3_normalize(texres__v3_make(b->a * nh.x, b->a * nh.y, fmaxf(1e-6f, nh.z))));
}

/* Picks wi (GGX's visible normals, or a cosine hemisphere); false when the
 * sample leaves below the surface. */
static bool bsdf_sample(const pt_bsdf *b, float u0, float u1, float u2, texres__v3 *out_wi, bool *out_spec)
{
    texres__v3 wi;
    if (u0 < b->p_spec) {
        texres__v3 h = ggx_sample_h(b, u1, u2);
        wi = texres__v3_sub(texres__v3_scale(h, 2 * texres__v3_dot(b->wo, h)), b->wo);
        *out_spec = true;
    } else {
        float r = sqrtf(u1), phi = 2 * PI_F * u2;
        wi = to_world(b, texres__v3_make(r * cosf(phi), r * sinf(phi), sqrtf(fmaxf(0, 1 - u1))));
        *out_spec = false;
    }
    *out_wi = wi;
    return texres__v3_dot(wi, b->n) > 0;
}

/* Thin glass rougher than the floor: the ray leaves along GGX's reflection
 * of wo mirrored through the surface, the thin-walled BTDF of
 * KHR_materials_transmission (the specular lobe on the far side, centred
 * on the straight line whatever the normal); *out_g: the lobe's masking of
 * it (Smith G1). false when the sample does not reach the far side (the
 * ray then goes on straight). m->n and ng face wo. */
static bool rough_pass(const pt_material *m, texres__v3 wo, texres__v3 ng, float u1, float u2, texres__v3 *out_d,
                       float *out_g)
{
    pt_bsdf b;
    bsdf_lobe(m->n, wo, m->roughness, &b);
    texres__v3 h = ggx_sample_h(&b, u1, u2);
    texres__v3 r = texres__v3_sub(texres__v3_scale(h, 2 * texres__v3_dot(wo, h)), wo);
    float rn = texres__v3_dot(r, b.n);
    if (!(rn > 0))
        return false;
    texres__v3 t = texres__v3_sub(r, texres__v3_scale(b.n, 2 * rn));
    if (!(texres__v3_dot(t, ng) < 0))
        return false;
    *out_d = t;
    *out_g = smith_g1(&b, rn);
    return true;
}

/* Spreads a ray's direction differentials to a cone of about a lobe's
 * width around d (unit), as after a rough bounce. */
static void cone_differentials(texres__v3 d, float spread, texres__v3 ddir[2])
{
    texres__v3 t, bb;
    frame(d, &t, &bb);
    ddir[0] = texres__v3_scale(t, spread);
    ddir[1] = texres__v3_scale(bb, spread);
}

/* ------------------------------------------------------------------ transport */

typedef struct pt_tile_ctx {
    const pt_state *st;
    uint64_t rays;
} pt_tile_ctx;

static void init_ray(struct RTCRayHit *rh, texres__v3 o, texres__v3 d, float tnear, float tfar)
{
    memset(rh, 0, sizeof *rh);
    rh->ray.org_x = o.x, rh->ray.org_y = o.y, rh->ray.org_z = o.z;
    rh->ray.dir_x = d.x, rh->ray.dir_y = d.y, rh->ray.dir_z = d.z;
    rh->ray.tnear = tnear;
    rh->ray.tfar = tfar;
    rh->ray.mask = 0xFFFFFFFFu;
    rh->hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh->hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

static void intersect(pt_tile_ctx *tc, struct RTCRayHit *rh)
{
    struct RTCIntersectContext ictx;
    rtcInitIntersectContext(&ictx);
    rtcIntersect1(tc->st->rt.top, &ictx, rh);
    tc->rays++;
}

static float offset_scale(texres__v3 p)
{
    return 1e-4f * fmaxf(fmaxf(fabsf(p.x), fabsf(p.y)), fmaxf(fabsf(p.z), 1.0f));
}

/* Probability that a ray passes straight through: thin-walled glass (the
 * part of the light the dielectric layer lets through, tinted by the base
 * colour). Alpha is handled before. */
static float pass_probability(const pt_material *m, float cos_view)
{
    if (!(m->transmission > 0))
        return 0;
    float fd = f0_dielectric(m->ior);
    float F = luminance(schlick(texres__v3_make(fd, fd, fd), fabsf(cos_view)));
    return (1 - m->metallic) * m->transmission * (1 - F);
}

/* Fraction of light a surface lets through to a shadow ray without a
 * random choice: cut-outs and BLEND by alpha, thin glass by its
 * transmission. Zero for opaque surfaces. */
static texres__v3 surface_transmittance(const pt_state *st, const pt_hit *h, texres__v3 d)
{
    pt_material m;
    eval_material(st, h, h->ns, false, &m);
    float t = 1;
    if (h->mat && h->mat->desc.alpha_mode == TEXRES_ALPHA_MASK) {
        if (m.alpha < h->mat->desc.alpha_cutoff)
            return texres__v3_make(1, 1, 1);
    } else if (h->mat && h->mat->desc.alpha_mode == TEXRES_ALPHA_BLEND) {
        t = 1 - m.alpha;
        if (!(t < 1))
            return texres__v3_make(1, 1, 1);
    } else {
        t = 0;
    }
    /* the opaque share (alpha) may still be glass */
    float pass = pass_probability(&m, texres__v3_dot(d, h->ng));
    texres__v3 glass = texres__v3_scale(m.base, (1 - t) * pass);
    return texres__v3_add(texres__v3_make(t, t, t), glass);
}

/* Transmittance from o along unit d up to tmax, through pass-through surfaces. */
static texres__v3 shadow(pt_tile_ctx *tc, texres__v3 o, texres__v3 d, float tmax)
{
    texres__v3 T = texres__v3_make(1, 1, 1);
    float tnear = 0;
    static const texres__v3 zero_d[2] = {{0, 0, 0}, {0, 0, 0}};
    for (int layer = 0; layer < MAX_LAYERS; layer++) {
        struct RTCRayHit rh;
        init_ray(&rh, o, d, tnear, tmax);
        intersect(tc, &rh);
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID)
            return T;
        pt_hit h;
        surface(tc->st, &rh, zero_d, zero_d, &h);
        T = mul3(T, surface_transmittance(tc->st, &h, d));
        if (!(luminance(T) > 1e-4f))
            return texres__v3_make(0, 0, 0);
        float t = rh.ray.tfar;
        tnear = t + 1e-4f * (t > 1 ? t : 1);
    }
    return texres__v3_make(0, 0, 0);
}

static float power_heuristic(float a, float b)
{
    float a2 = a * a, b2 = b * b;
    return a2 + b2 > 0 ? a2 / (a2 + b2) : 0;
}

/* Direct light at a surface point from the punctual lights and one
 * environment sample (MIS with the BSDF). */
static texres__v3 direct_light(pt_tile_ctx *tc, const pt_bsdf *b, texres__v3 p, texres__v3 ng, uint64_t key,
                               uint32_t dim)
{
    const pt_state *st = tc->st;
    texres__v3 sum = texres__v3_make(0, 0, 0);
    texres__v3 po = texres__v3_add(p, texres__v3_scale(ng, offset_scale(p)));
    for (size_t i = 0; i < st->scene->light_count; i++) {
        const texres_light_desc *L = &st->scene->lights[i];
        texres__v3 wi;
        float dist, fall;
        if (!texres__light_towards(L, po, &wi, &dist, &fall) || texres__v3_dot(wi, ng) <= 0)
            continue;
        float pdf;
        texres__v3 f = bsdf_eval(b, wi, &pdf);
        if (!(luminance(f) > 0))
            continue;
        texres__v3 T = shadow(tc, po, wi, isfinite(dist) ? dist * (1 - 1e-4f) : INFINITY);
        texres__v3 Li = texres__v3_scale(texres__v3_make(L->color[0], L->color[1], L->color[2]), L->intensity * fall);
        sum = texres__v3_add(sum, mul3(mul3(f, T), Li));
    }
    texres__v3 Le;
    float pdf_env;
    texres__v3 wi = texres__envmap_sample(&st->env, rnd(key, dim), rnd(key, dim + 1), &Le, &pdf_env);
    if (pdf_env > 0 && texres__v3_dot(wi, ng) > 0) {
        float pdf_bsdf;
        texres__v3 f = bsdf_eval(b, wi, &pdf_bsdf);
        if (luminance(f) > 0) {
            texres__v3 T = shadow(tc, po, wi, INFINITY);
            float w = power_heuristic(pdf_env, pdf_bsdf);
            sum = texres__v3_add(sum, texres__v3_scale(mul3(mul3(f, T), Le), w / pdf_env));
        }
    }
    return sum;
}

enum { DIMS_PER_EVENT = 8 };

static texres__v3 clamp_sample(texres__v3 c, float limit)
{
    float m = fmaxf(c.x, fmaxf(c.y, c.z));
    return limit > 0 && m > limit ? texres__v3_scale(c, limit / m) : c;
}

/* Radiance along one camera sample. */
static texres__v3 trace(pt_tile_ctx *tc, texres__v3 o, texres__v3 d, const texres__v3 dorg0[2],
                        const texres__v3 ddir0[2], uint64_t key)
{
    const pt_state *st = tc->st;
    const texres_render_options *opts = &st->opts;
    texres__v3 L = texres__v3_make(0, 0, 0), beta = texres__v3_make(1, 1, 1);
    texres__v3 dorg[2] = {dorg0[0], dorg0[1]}, ddir[2] = {ddir0[0], ddir0[1]};
    float last_pdf = 0;           /* 0: the last scattering was the camera or specular-only */
    int depth = 0, layers = 0;
    uint32_t event = 1;           /* dims 0..7: the camera */
    float tnear = 0;
    for (;;) {
        struct RTCRayHit rh;
        init_ray(&rh, o, d, tnear, INFINITY);
        intersect(tc, &rh);
        uint32_t dim = event * DIMS_PER_EVENT;
        event++;
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
            texres__v3 Le = texres__envmap_eval(&st->env, texres__v3_normalize(d));
            float w = last_pdf > 0 ? power_heuristic(last_pdf, texres__envmap_pdf(&st->env, texres__v3_normalize(d))) : 1;
            texres__v3 c = texres__v3_scale(mul3(beta, Le), w);
            L = texres__v3_add(L, depth > 0 ? clamp_sample(c, opts->clamp_indirect) : c);
            break;
        }
        pt_hit h;
        surface(st, &rh, dorg, ddir, &h);
        texres__v3 dn = texres__v3_normalize(d), wo = texres__v3_scale(dn, -1);
        texres__v3 ng = h.ng, ns = h.ns;
        if (texres__v3_dot(ng, wo) < 0) { /* every surface is two-sided */
            ng = texres__v3_scale(ng, -1);
        }
        if (texres__v3_dot(ns, ng) < 0)
            ns = texres__v3_scale(ns, -1);
        pt_material m;
        eval_material(st, &h, ns, true, &m);
        /* the shading normal must face the viewer */
        if (texres__v3_dot(m.n, wo) < 1e-3f) {
            m.n = texres__v3_normalize(texres__v3_add(m.n, texres__v3_scale(wo, 1e-3f - texres__v3_dot(m.n, wo))));
        }
        /* Pass-throughs: cut-outs, BLEND by alpha, thin glass. The path goes
         * on along the same line (rough glass: around it); the MIS state is
         * kept. */
        bool pass = false, glass = false;
        float pass_glass = 0;
        if (h.mat && h.mat->desc.alpha_mode == TEXRES_ALPHA_MASK && m.alpha < h.mat->desc.alpha_cutoff)
            pass = true;
        else if (h.mat && h.mat->desc.alpha_mode == TEXRES_ALPHA_BLEND && rnd(key, dim) >= m.alpha)
            pass = true;
        if (!pass) {
            pass_glass = pass_probability(&m, texres__v3_dot(wo, ng));
            if (pass_glass > 0 && rnd(key, dim + 1) < pass_glass) {
                pass = glass = true;
                beta = mul3(beta, m.base);
            }
        }
        if (pass) {
            if (++layers >= MAX_LAYERS)
                break;
            dorg[0] = h.dp[0];
            dorg[1] = h.dp[1];
            texres__v3 td;
            float g;
            /* rough glass blurs what is behind it (its own dimensions, one
             * pair per layer: the surface behind keeps the path's) */
            if (glass && m.roughness > MIN_ROUGHNESS &&
                rough_pass(&m, wo, ng, rnd(key, PASS_DIMS + 2 * (uint32_t)layers),
                           rnd(key, PASS_DIMS + 2 * (uint32_t)layers + 1), &td, &g)) {
                beta = texres__v3_scale(beta, g);
                if (m.roughness >= ROUGH_SPREAD)
                    cone_differentials(td, fmaxf(0.05f, m.roughness * m.roughness), ddir);
                d = td;
                o = texres__v3_sub(h.p, texres__v3_scale(ng, offset_scale(h.p)));
                tnear = 0;
            } else {
                o = h.p;
                tnear = offset_scale(h.p) * 2 / fmaxf(texres__v3_length(d), 1e-20f);
            }
            event--; /* a pass-through keeps the path's dimensions for the surface behind */
            continue;
        }
        tnear = 0;
        texres__v3 Le = m.emissive;
        if (Le.x > 0 || Le.y > 0 || Le.z > 0) {
            texres__v3 c = mul3(beta, Le);
            L = texres__v3_add(L, depth > 0 ? clamp_sample(c, opts->clamp_indirect) : c);
        }
        if (depth >= opts->max_depth)
            break;
        pt_bsdf b;
        bsdf_setup(&m, wo, pass_glass, &b);
        texres__v3 direct = mul3(beta, direct_light(tc, &b, h.p, ng, key, dim + 2));
        L = texres__v3_add(L, depth > 0 ? clamp_sample(direct, opts->clamp_indirect) : direct);
        texres__v3 wi;
        bool spec;
        if (!bsdf_sample(&b, rnd(key, dim + 4), rnd(key, dim + 5), rnd(key, dim + 6), &wi, &spec) ||
            texres__v3_dot(wi, ng) <= 0)
            break;
        float pdf;
        texres__v3 f = bsdf_eval(&b, wi, &pdf);
        if (!(pdf > 0) || !(luminance(f) > 0))
            break;
        beta = texres__v3_scale(mul3(beta, f), 1 / pdf);
        last_pdf = pdf;
        /* Differentials: near-mirror reflections carry them (Igehy); rougher
         * bounces widen them to a cone of about the lobe's width. */
        if (spec && m.roughness < ROUGH_SPREAD && h.diff_ok) {
            texres__v3 dd[2], dr[2], zero[2] = {{0, 0, 0}, {0, 0, 0}};
            float dl = texres__v3_length(d);
            for (int k = 0; k < 2; k++)
                dd[k] = texres__v3_scale(texres__v3_sub(ddir[k], texres__v3_scale(dn, texres__v3_dot(dn, ddir[k]))), 1 / dl);
            texres__v3 r;
            texres__reflect(dn, dd, m.n, zero, &r, dr);
            ddir[0] = dr[0];
            ddir[1] = dr[1];
        } else {
            cone_differentials(wi, fmaxf(0.05f, spec ? b.a : 0.5f), ddir);
        }
        dorg[0] = h.dp[0];
        dorg[1] = h.dp[1];
        o = texres__v3_add(h.p, texres__v3_scale(ng, offset_scale(h.p)));
        d = wi;
        depth++;
    }
    return L;
}

typedef struct pt_job {
    pt_state *st;
} pt_job;

static void render_tile(void *user, int index, int worker)
{
    (void)worker;
    pt_state *st = user;
    const texres__view_setup *v = &st->view;
    int ts = st->opts.tile_size;
    int x0 = (index % st->tiles_x) * ts, y0 = (index / st->tiles_x) * ts;
    int x1 = x0 + ts < v->render_width ? x0 + ts : v->render_width;
    int y1 = y0 + ts < v->render_height ? y0 + ts : v->render_height;
    pt_tile_ctx tc = {.st = st};
    int spp = st->opts.spp;
    float fp = st->opts.footprint;
    /* the camera's differentials, widened by the footprint: directions for
     * a pinhole, origins for an orthographic view */
    texres__v3 ddir[2] = {texres__v3_scale(v->dx, fp), texres__v3_scale(v->dy, fp)};
    texres__v3 dorg[2] = {texres__v3_scale(v->odx, fp), texres__v3_scale(v->ody, fp)};
    for (int y = y0; y < y1; y++)
        for (int x = x0; x < x1; x++) {
            uint64_t pixel = (uint64_t)y * (uint64_t)v->render_width + (uint64_t)x;
            uint64_t pkey = mix64(((uint64_t)st->opts.seed << 40) ^ pixel);
            /* pixel jitter: a Cranley-Patterson shifted R2 sequence per pixel */
            float sx = rnd(pkey, 0), sy = rnd(pkey, 1);
            double acc[3] = {0, 0, 0};
            for (int s = 0; s < spp; s++) {
                uint64_t key = mix64(pkey + (uint64_t)s * 0x632BE59BD9B4E019ull);
                float jx = (float)fmod(sx + s * 0.7548776662466927, 1.0);
                float jy = (float)fmod(sy + s * 0.5698402909980532, 1.0);
                texres__v3 d = texres__v3_add(
                    v->dir00, texres__v3_add(texres__v3_scale(v->dx, (float)x + jx), texres__v3_scale(v->dy, (float)y + jy)));
                texres__v3 o = texres__v3_add(v->eye, texres__v3_add(texres__v3_scale(v->odx, (float)x + jx),
                                                                     texres__v3_scale(v->ody, (float)y + jy)));
                texres__v3 c = trace(&tc, o, d, dorg, ddir, key);
                if (!isfinite(c.x) || !isfinite(c.y) || !isfinite(c.z))
                    continue; /* a numerical accident counts as black */
                acc[0] += c.x, acc[1] += c.y, acc[2] += c.z;
            }
            float *o = st->image + pixel * 3;
            for (int c = 0; c < 3; c++)
                o[c] = (float)(acc[c] / spp);
        }
    st->tile_rays[index] = tc.rays;
}

static uint8_t encode_srgb8(float v)
{
    v = v < 0 ? 0 : v > 1 ? 1 : v;
    float s = v <= 0.0031308f ? v * 12.92f : 1.055f * powf(v, 1 / 2.4f) - 0.055f;
    return (uint8_t)lrintf(s * 255.0f);
}

void texres__render_options_resolve(texres_render_options *o)
{
    o->spp = o->spp ? o->spp : 16;
    o->max_depth = o->max_depth ? o->max_depth : 6;
    o->env_intensity = o->env_intensity > 0 ? o->env_intensity : 1;
    o->exposure = o->exposure > 0 ? o->exposure : 1;
    o->clamp_indirect = o->clamp_indirect == 0 ? 10 : o->clamp_indirect;
    o->footprint = o->footprint > 0 ? o->footprint : 1;
    o->tile_size = o->tile_size ? (o->tile_size < 4 ? 4 : o->tile_size) : 16;
    if (o->filter == TEXRES_RENDER_FILTER_DEFAULT)
        o->filter = TEXRES_RENDER_FILTER_ANISOTROPIC;
}

texres_result texres_render_run(texres_scene *scene, const texres_view *view, const texres_render_options *opts,
                                texres_image *out_image, texres_render_stats *out_stats)
{
    if (!scene)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    texres_context *ctx = scene->ctx;
    if (!view || !out_image)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "render: NULL view or image");
    double t0 = texres__now_ms();
    pt_state st = {.scene = scene};
    texres_render_options o = opts ? *opts : (texres_render_options){0};
    if (o.spp < 0 || o.spp > 1 << 20 || o.max_depth < 0 || o.max_depth > 1000 || !(o.footprint >= 0) ||
        o.tile_size < 0 || !(o.env_intensity >= 0) || !(o.exposure >= 0) || !isfinite(o.clamp_indirect) ||
        (unsigned)o.filter > TEXRES_RENDER_FILTER_NEAREST || o.texture_size_count < 0 ||
        (o.texture_size_count > 0 && !o.texture_sizes))
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "render: options out of range");
    texres__render_options_resolve(&o);
    st.opts = o;
    texres_result r = texres__view_resolve(scene, view, 1.0f, &st.view);
    if (r != TEXRES_OK)
        return r;
    int w = st.view.render_width, h = st.view.render_height;
    size_t npix = (size_t)w * (size_t)h;
    uint8_t *px = NULL;
    if ((r = texres__rt_scene_build(scene, "render", RTC_BUILD_QUALITY_MEDIUM, RTC_SCENE_FLAG_NONE, NULL, NULL,
                                    &st.rt)) != TEXRES_OK)
        goto fail;
    if ((r = texres__texcache_create(scene, &st.opts, &st.tex)) != TEXRES_OK)
        goto fail;
    r = o.env_map ? texres__envmap_load(ctx, o.env_map, &st.env) : texres__envmap_sky(ctx, &st.env);
    if (r != TEXRES_OK || (r = texres__envmap_prepare(ctx, &st.env, o.env_intensity)) != TEXRES_OK)
        goto fail;
    st.tiles_x = (w + o.tile_size - 1) / o.tile_size;
    st.tiles_y = (h + o.tile_size - 1) / o.tile_size;
    st.image = texres__calloc(ctx, npix, 3 * sizeof(float));
    st.tile_rays = texres__calloc(ctx, (size_t)st.tiles_x * (size_t)st.tiles_y, sizeof(uint64_t));
    px = texres__calloc(ctx, npix, 3);
    if (!st.image || !st.tile_rays || !px) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "render: out of memory for a %dx%d image", w, h);
        goto fail;
    }
    double t1 = texres__now_ms();
    if (texres__parallel_for(ctx, st.tiles_x * st.tiles_y, render_tile, &st, "render")) {
        r = texres__error(ctx, TEXRES_ERROR_CANCELLED, "render: cancelled");
        goto fail;
    }
    double t2 = texres__now_ms();
    for (size_t i = 0; i < npix * 3; i++)
        px[i] = encode_srgb8(st.image[i] * o.exposure);
    if (out_stats) {
        *out_stats = (texres_render_stats){.width = w, .height = h, .spp = o.spp, .texture_bytes = st.tex.bytes,
                                           .load_ms = t1 - t0, .render_ms = t2 - t1};
        for (int i = 0; i < st.tiles_x * st.tiles_y; i++)
            out_stats->rays += st.tile_rays[i];
    }
    *out_image = (texres_image){.width = w, .height = h, .channels = 3, .pixels = px};
    state_release(&st);
    return TEXRES_OK;
fail:
    texres__free(ctx, px);
    state_release(&st);
    return r;
}
