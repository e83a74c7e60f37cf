/* texres_estimate_run and its pieces: resolve options and views, run the
 * pre-pass backend into a sink that reduces every sample as it comes (max
 * or weighted percentile over every sample and every use, per worker, then
 * merged), then choose sizes. Every reduction is order-independent, so the
 * result is the same for any thread count. */
#include "estimate.h"
#include "../texture/texture.h"
#include "cover.h"

#include <math.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

float texres_estimate_default_bias(texres_kind kind)
{
    /* Normal maps carry lighting detail that shows at a texel per pixel and
     * is lost by filtering (the paper gives them a higher resolution than
     * base colour): one mip level finer. */
    switch (kind) {
    case TEXRES_KIND_NORMAL:
    case TEXRES_KIND_CLEARCOAT_NORMAL:
        return 1.0f;
    default:
        return 0.0f;
    }
}

const char *texres_size_mode_name(texres_size_mode mode)
{
    switch (mode) {
    case TEXRES_SIZE_GEOMETRIC: return "geometric";
    case TEXRES_SIZE_DEFAULT:
    case TEXRES_SIZE_TARGET_MSE: return "target";
    case TEXRES_SIZE_BUDGET: return "budget";
    case TEXRES_SIZE_CAP: return "cap";
    }
    return "";
}

int texres_method_available(texres_method method)
{
    switch (method) {
    case TEXRES_METHOD_DEFAULT:
    case TEXRES_METHOD_RAYTRACE: return 1;
#ifdef TEXRES_HAVE_RASTER
    case TEXRES_METHOD_RASTER: return 1;
#else
    case TEXRES_METHOD_RASTER: return 0;
#endif
    }
    return false;
}

texres_result texres__estimate_options_resolve(texres_context *ctx, const texres_estimate_options *in,
                                               texres_estimate_options *o)
{
    texres_estimate_options z = {0};
    *o = in ? *in : z;
    /* 0 stays: each view's own default (texres__view_resolve) */
    if (!(o->prepass_scale >= 0 && o->prepass_scale <= 1))
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: prepass scale %g is not in (0, 1] (0: the default)",
                             (double)o->prepass_scale);
    if (o->method == TEXRES_METHOD_DEFAULT)
        o->method = TEXRES_METHOD_RAYTRACE;
    if (o->method != TEXRES_METHOD_RAYTRACE && o->method != TEXRES_METHOD_RASTER)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: unknown method %d", (int)o->method);
    if (!texres_method_available(o->method))
        return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED,
                             "estimate: this texres was built without the raster pre-pass (no libepoxy/EGL at "
                             "build time); use --method raytrace");
    if (o->raster_mirrors == TEXRES_RASTER_MIRRORS_DEFAULT)
        o->raster_mirrors = TEXRES_RASTER_MIRRORS_FOOTPRINT;
    if (o->raster_mirrors < TEXRES_RASTER_MIRRORS_FOOTPRINT || o->raster_mirrors > TEXRES_RASTER_MIRRORS_OFF)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: unknown raster mirror heuristic %d",
                             (int)o->raster_mirrors);
    if (o->filter == TEXRES_FILTER_DEFAULT)
        o->filter = TEXRES_FILTER_ANISOTROPIC;
    if (o->filter != TEXRES_FILTER_ANISOTROPIC && o->filter != TEXRES_FILTER_ISOTROPIC)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: unknown filter %d", (int)o->filter);
    if (o->size_mode == TEXRES_SIZE_DEFAULT)
        o->size_mode = TEXRES_SIZE_TARGET_MSE;
    if (o->size_mode < TEXRES_SIZE_GEOMETRIC || o->size_mode > TEXRES_SIZE_CAP)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: unknown size mode %d", (int)o->size_mode);
    bool geometric = o->size_mode == TEXRES_SIZE_GEOMETRIC;
    for (int k = 0; k < TEXRES_KIND_COUNT; k++) {
        /* The default bias is the geometric estimate's guard for normal
         * maps; the error model weighs them by their sensitivity instead. */
        if (!(o->bias_set & (1u << k)))
            o->bias[k] = geometric ? texres_estimate_default_bias((texres_kind)k) : 0.0f;
        if (!(o->bias[k] >= -16 && o->bias[k] <= 16))
            return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: bias %g for %s is out of [-16, 16]",
                                 (double)o->bias[k], texres_kind_name((texres_kind)k));
    }
    o->bias_set = (1u << TEXRES_KIND_COUNT) - 1;
    if (o->texel_scale == 0)
        o->texel_scale = 1;
    if (!(o->texel_scale > 0 && o->texel_scale <= 64))
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: texel scale %g is not in (0, 64]",
                             (double)o->texel_scale);
    if (o->min_size == 0)
        o->min_size = 32;
    if (o->max_size == 0)
        o->max_size = 16384;
    if (o->min_size < 1 || o->max_size < 1 || o->min_size > o->max_size || o->max_size > 65536)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: min size %d / max size %d are out of range",
                             o->min_size, o->max_size);
    if (o->round == TEXRES_ROUND_DEFAULT)
        o->round = TEXRES_ROUND_MIP;
    if (o->round < TEXRES_ROUND_MIP || o->round > TEXRES_ROUND_EXACT)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: unknown rounding %d", (int)o->round);
    if (o->percentile == 0)
        o->percentile = 100;
    if (!(o->percentile > 0 && o->percentile <= 100))
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: percentile %g is not in (0, 100]",
                             (double)o->percentile);
    if (o->unseen == TEXRES_UNSEEN_DEFAULT)
        o->unseen = geometric ? TEXRES_UNSEEN_KEEP : TEXRES_UNSEEN_CAP;
    if (o->unseen < TEXRES_UNSEEN_KEEP || o->unseen > TEXRES_UNSEEN_CAP)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: unknown unseen policy %d", (int)o->unseen);
    if (o->unseen_size == 0)
        o->unseen_size = 128;
    if (o->cap == 0)
        o->cap = 1024;
    if (o->unseen_size < 1 || o->unseen_size > 65536 || o->cap < 1 || o->cap > 65536)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: unseen size %d / cap %d are out of range",
                             o->unseen_size, o->cap);
    o->no_albedo_pass = o->no_albedo_pass != 0; /* a flag: the merge data keep 0 or 1 */
    if (o->target_mse == 0)
        o->target_mse = 0.4; /* docs/estimate.md, "The default target" */
    if (!(o->target_mse > 0 && o->target_mse < 65025))
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: target MSE %g is not in (0, 65025)",
                             o->target_mse);
    if (o->size_mode == TEXRES_SIZE_BUDGET && o->budget_bytes == 0)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: a budget of 0 bytes");
    if (o->renderer == TEXRES_RENDERER_DEFAULT)
        o->renderer = TEXRES_RENDERER_POINT;
    if (o->renderer != TEXRES_RENDERER_MIPMAP && o->renderer != TEXRES_RENDERER_POINT)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: unknown renderer profile %d",
                             (int)o->renderer);
    /* a mip-mapped renderer re-filters a size between two levels into
     * levels its pyramid does not have (docs/estimate.md, "Half steps") */
    if (o->size_steps == 0)
        o->size_steps = o->renderer == TEXRES_RENDERER_MIPMAP ? 1 : 2;
    if (o->size_steps != 1 && o->size_steps != 2)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: size steps %d is not 1 or 2",
                             o->size_steps);
    for (int k = 0; k < TEXRES_KIND_COUNT; k++) {
        if (!(o->sensitivity_set & (1u << k)))
            o->sensitivity[k] = texres_estimate_default_sensitivity((texres_kind)k);
        if (!(o->sensitivity[k] >= 0 && o->sensitivity[k] <= 1000))
            return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: sensitivity %g for %s is out of [0, 1000]",
                                 (double)o->sensitivity[k], texres_kind_name((texres_kind)k));
    }
    o->sensitivity_set = (1u << TEXRES_KIND_COUNT) - 1;
    if (o->max_layers == 0)
        o->max_layers = 8;
    if (o->max_layers < 1 || o->max_layers > 64)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: max layers %d is not in [1, 64]",
                             o->max_layers);
    if (o->specular_depth == 0)
        o->specular_depth = 4;
    if (o->specular_depth != TEXRES_SPECULAR_OFF && (o->specular_depth < 0 || o->specular_depth > 64))
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: specular depth %d is not in [0, 64]",
                             o->specular_depth);
    if (o->mirror_roughness == 0)
        o->mirror_roughness = 0.02f;
    if (o->glossy_roughness == 0)
        o->glossy_roughness = 0.1f;
    if (!(o->mirror_roughness >= 0 && o->mirror_roughness <= 1 && o->glossy_roughness >= 0 &&
          o->glossy_roughness <= 1))
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: roughness thresholds must be in [0, 1]");
    if (o->glossy_roughness < o->mirror_roughness)
        o->glossy_roughness = o->mirror_roughness;
    if (o->levels_texture < 0)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: levels texture %d", o->levels_texture - 1);
    if (o->tile_size == 0)
        o->tile_size = 32;
    if (o->tile_size < 4 || o->tile_size > 32)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: tile size %d is not in [4, 32]",
                             o->tile_size);
    return TEXRES_OK;
}

/* The sample's UV Jacobian through the slot's UV transform (chain rule:
 * u' = L0 u + L1 v, v' = L2 u + L3 v): out = du'/dx, du'/dy, dv'/dx, dv'/dy. */
static inline void slot_jacobian(const float jac[4], const float L[4], double out[4])
{
    out[0] = (double)L[0] * jac[0] + (double)L[1] * jac[2];
    out[1] = (double)L[0] * jac[1] + (double)L[1] * jac[3];
    out[2] = (double)L[2] * jac[0] + (double)L[3] * jac[2];
    out[3] = (double)L[2] * jac[1] + (double)L[3] * jac[3];
}

bool texres__sample_density(const float jac[4], const float L[4], texres_filter filter, const double ref[2],
                            double out[2])
{
    double J[4];
    slot_jacobian(jac, L, J);
    double ux = J[0], uy = J[1], vx = J[2], vy = J[3];
    if (filter == TEXRES_FILTER_ISOTROPIC) {
        /* OpenGL 4.6 §8.14: rho = max(|d(texel)/dx|, |d(texel)/dy|) against
         * the reference size; needed = ref / rho along both axes. */
        double rx = sqrt(ref[0] * ux * ref[0] * ux + ref[1] * vx * ref[1] * vx);
        double ry = sqrt(ref[0] * uy * ref[0] * uy + ref[1] * vy * ref[1] * vy);
        double rho = rx > ry ? rx : ry;
        out[0] = rho > 0 ? ref[0] / rho : TEXRES__DENSITY_CAP;
        out[1] = rho > 0 ? ref[1] / rho : TEXRES__DENSITY_CAP;
    } else {
        /* Per texture axis: one texel per pixel step along that axis. */
        double lu = sqrt(ux * ux + uy * uy), lv = sqrt(vx * vx + vy * vy);
        out[0] = lu > 0 ? 1.0 / lu : TEXRES__DENSITY_CAP;
        out[1] = lv > 0 ? 1.0 / lv : TEXRES__DENSITY_CAP;
    }
    for (int a = 0; a < 2; a++) {
        if (!(out[a] >= 0))
            return false;
        if (out[a] > TEXRES__DENSITY_CAP)
            out[a] = TEXRES__DENSITY_CAP;
    }
    return true;
}

bool texres__sample_resolved_density(const float jac[4], const float L[4], double out[2])
{
    double J[4];
    slot_jacobian(jac, L, J);
    double a = J[0], b = J[1], c = J[2], d = J[3]; /* du/dx, du/dy, dv/dx, dv/dy */
    /* J = [a b; c d] maps a pixel step to a UV step. Its singular values
     * s1 >= s2 are the footprint's major and minor axes; an anisotropic
     * filter resolves the minor one, up to TEXRES__MAX_ANISO times finer
     * than the major. Pixels per UV unit along u is |J^-1 e_u| with s2
     * clamped so: sqrt((U_u1 / s1)^2 + (U_u2 / s2)^2), U = J J^T's
     * eigenvectors. */
    double p = a * a + b * b, q = a * c + b * d, r = c * c + d * d; /* J J^T */
    double tr = p + r, det = p * r - q * q, disc = sqrt(fmax(tr * tr / 4 - det, 0));
    double l1 = tr / 2 + disc, l2 = tr / 2 - disc;
    if (!(l1 > 0) || !isfinite(l1))
        return false;
    /* s2 at least s1 / TEXRES__MAX_ANISO, squared */
    double l2c = l1 / ((double)TEXRES__MAX_ANISO * TEXRES__MAX_ANISO);
    if (!(l2 > l2c))
        l2 = l2c;
    /* eigenvector of l1: (q, l1 - p), or (l1 - r, q); the other is its normal */
    double ex = q, ey = l1 - p;
    if (fabs(ex) + fabs(ey) < 1e-30 * (fabs(p) + fabs(r))) {
        ex = l1 - r;
        ey = q;
    }
    double n2 = ex * ex + ey * ey;
    if (!(n2 > 0)) {
        ex = 1;
        ey = 0;
        n2 = 1;
    }
    /* u components of the two axes: ex (major) and -ey (minor); v: ey and
     * ex; unnormalized, over n2 (two square roots and one division where
     * the normalized form took five and six: 10% of an estimate's time) */
    double inv = 1 / (n2 * l1 * l2);
    out[0] = sqrt((ex * ex * l2 + ey * ey * l1) * inv);
    out[1] = sqrt((ey * ey * l2 + ex * ex * l1) * inv);
    for (int k = 0; k < 2; k++)
        if (!(out[k] <= TEXRES__DENSITY_CAP))
            out[k] = TEXRES__DENSITY_CAP;
    return true;
}

/* Number of texels along one axis under the rounding mode. orig 0 = no cap
 * from an original (procedural): the cap is max_size. */
static int round_axis(double want, int orig, const texres_estimate_options *o, int *out_k)
{
    int hi = orig > 0 ? orig : o->max_size;
    int lo = o->min_size < hi ? o->min_size : hi;
    if (!(want >= lo))
        want = lo;
    if (want > hi)
        want = hi;
    /* The slack only where a step doubles the size (mip, pow2). */
    double w = o->round == TEXRES_ROUND_MIP || o->round == TEXRES_ROUND_POW2 ? want / TEXRES__ROUND_SLACK : want;
    *out_k = 0;
    texres_round mode = o->round;
    if (mode == TEXRES_ROUND_MIP && orig <= 0)
        mode = TEXRES_ROUND_POW2; /* without an original, mip levels are powers of two */
    switch (mode) {
    case TEXRES_ROUND_MIP: {
        int k = 0;
        while ((orig >> (k + 1)) >= 1 && (double)(orig >> (k + 1)) >= w && (orig >> (k + 1)) >= lo)
            k++;
        *out_k = k;
        return orig >> k;
    }
    case TEXRES_ROUND_POW2: {
        long p = 1;
        while ((double)p < w && p < hi)
            p *= 2;
        return p > hi ? hi : (int)p;
    }
    case TEXRES_ROUND_MULT4: {
        long m = 4 * (long)ceil(w / 4);
        if (m < 4)
            m = 4;
        return m > hi ? hi : (int)m;
    }
    default: {
        long e = (long)ceil(w);
        if (e < 1)
            e = 1;
        return e > hi ? hi : (int)e;
    }
    }
}

int texres__cap_level(const int orig[2], int cap, int min_size)
{
    int k = 0;
    while (((orig[0] >> k) > cap || (orig[1] >> k) > cap) && (orig[0] >> (k + 1)) >= 1 && (orig[1] >> (k + 1)) >= 1 &&
           (orig[0] >> (k + 1)) >= (min_size < orig[0] ? min_size : orig[0]) &&
           (orig[1] >> (k + 1)) >= (min_size < orig[1] ? min_size : orig[1]))
        k++;
    return k;
}

void texres__choose_size(const texres_texture_desc *tex, const double density[2], texres__demand demand, float bias,
                         const texres_estimate_options *o, int out[2])
{
    int orig[2] = {tex->width, tex->height};
    bool image = tex->source == TEXRES_SOURCE_IMAGE && orig[0] > 0 && orig[1] > 0;
    int k[2];
    if (demand == TEXRES__DEMAND_UNSEEN && o->unseen == TEXRES_UNSEEN_CAP && orig[0] > 0 && orig[1] > 0) {
        /* images and procedural textures of a known reference size alike */
        int kk = texres__cap_level(orig, o->unseen_size, o->min_size);
        out[0] = orig[0] >> kk;
        out[1] = orig[1] >> kk;
        return;
    }
    if (demand != TEXRES__DEMAND_MEASURED) {
        bool keep = demand == TEXRES__DEMAND_UNKNOWN || o->unseen != TEXRES_UNSEEN_MIN;
        for (int a = 0; a < 2; a++) {
            if (keep && orig[a] > 0)
                out[a] = orig[a];
            else
                out[a] = round_axis(0, image ? orig[a] : 0, o, &k[a]);
        }
        return;
    }
    double gain = pow(2.0, bias) * o->texel_scale;
    for (int a = 0; a < 2; a++)
        out[a] = round_axis(density[a] * gain, image ? orig[a] : 0, o, &k[a]);
    if (image && o->round == TEXRES_ROUND_MIP && o->filter == TEXRES_FILTER_ISOTROPIC && k[0] != k[1]) {
        /* The isotropic estimate keeps the aspect: one mip level for both axes. */
        int kk = k[0] < k[1] ? k[0] : k[1];
        out[0] = orig[0] >> kk;
        out[1] = orig[1] >> kk;
    }
}

/* Per material, its textures with the slots that use each (a texture may
 * fill several slots, e.g. occlusion and metallic-roughness). */
typedef struct tex_group {
    int texture;
    int slot_count;
    uint8_t slots[TEXRES_MAX_SLOTS];
} tex_group;

typedef struct mat_groups {
    int count;
    tex_group groups[TEXRES_MAX_SLOTS];
    /* per slot, the first slot with the same UV set and transform: their
     * anisotropic demand is the same, so a sample computes it once */
    uint8_t same_as[TEXRES_MAX_SLOTS];
    /* per group, the first group whose demand by tile is the same step for
     * step (every slot with one UV set, transform and offset, the same for both;
     * the same plan):
     * a sample computes its steps once (link_groups); itself when none */
    uint8_t like[TEXRES_MAX_SLOTS];
    /* per group, the demand class its steps add to (demand_class) */
    uint32_t cls[TEXRES_MAX_SLOTS];
    /* bit g: group g is a normal map whose demand delta lights weigh
     * (texres__light_sensitivity); such a group follows none and leads none */
    uint32_t lit;
} mat_groups;

/* The demand by tile of groups that add the same steps (mat_groups.like)
 * is gathered once per worker, into a class's words, and added to each
 * member texture's after the pre-pass. Class t below the texture count is
 * texture t's own (its groups that share steps with none); then one class
 * per group of a material that others follow, its members that group's
 * texture and its followers'. Members share a plan. */
typedef struct demand_class {
    int count;
    int members[TEXRES_MAX_SLOTS];
} demand_class;

/* A worker's words of one class: the demand by tile over every view (made
 * by the first sample that needs it, so a worker holds the tiles of only
 * the classes it saw) and the view's sums over tiles (bsum), emptied into
 * the members' view records at the end of each view. */
typedef struct class_accum {
    uint64_t *bw, *bsum;
} class_accum;

/* Per-sample memo by slot (see same_as) of what depends on the slot's UV set
 * and transform alone: the anisotropic demand (d) and the density the
 * renderer resolves (r, texres__sample_resolved_density). */
typedef struct demand_memo {
    uint32_t done, ok;            /* bit per slot */
    uint32_t rdone, rok;
    double d[TEXRES_MAX_SLOTS][2];
    double r[TEXRES_MAX_SLOTS][2];
} demand_memo;

static void build_groups(const texres_scene *scene, mat_groups *out)
{
    for (size_t m = 0; m < scene->material_count; m++) {
        const texres_material_desc *d = &scene->materials[m].desc;
        mat_groups *mg = &out[m];
        mg->count = 0;
        for (int s = 0; s < d->slot_count; s++) {
            int t = d->slots[s].texture;
            if (t < 0)
                continue;
            int g = 0;
            while (g < mg->count && mg->groups[g].texture != t)
                g++;
            if (g == mg->count) {
                mg->groups[g].texture = t;
                mg->groups[g].slot_count = 0;
                mg->count++;
            }
            mg->groups[g].slots[mg->groups[g].slot_count++] = (uint8_t)s;
        }
        const float(*L)[4] = scene->materials[m].slot_linear;
        for (int s = 0; s < d->slot_count; s++) {
            int first = s;
            for (int k = 0; k < s; k++)
                if (d->slots[k].uv_set == d->slots[s].uv_set && !memcmp(L[k], L[s], sizeof L[s])) {
                    first = k;
                    break;
                }
            mg->same_as[s] = (uint8_t)first;
        }
    }
}

static void texture_ref(const texres__texture *t, texres_filter filter, double ref[2])
{
    (void)filter;
    ref[0] = t->desc.width > 0 ? t->desc.width : 1;
    ref[1] = t->desc.height > 0 ? t->desc.height : 1;
}

/* Max density over the slots of group g that this sample can measure; false
 * when none can. */
static inline bool group_density(const texres_scene *scene, const texres__sample *s, const mat_groups *mg, const tex_group *g,
                          texres_filter filter, demand_memo *memo, double out[2])
{
    const texres__material *mat = &scene->materials[s->material];
    double ref[2] = {1, 1};
    if (filter == TEXRES_FILTER_ISOTROPIC)
        texture_ref(&scene->textures[g->texture], filter, ref);
    bool any = false;
    for (int i = 0; i < g->slot_count; i++) {
        int slot = g->slots[i];
        const texres_texture_slot *sl = &mat->desc.slots[slot];
        if (!(s->uv_mask & (1u << sl->uv_set)))
            continue;
        double d[2];
        if (filter == TEXRES_FILTER_ANISOTROPIC && memo) {
            /* anisotropic demand does not depend on the texture: share it */
            int k = mg->same_as[slot];
            if (!(memo->done & (1u << k))) {
                memo->done |= 1u << k;
                if (texres__sample_density(s->jac[sl->uv_set], mat->slot_linear[k], filter, ref, memo->d[k]))
                    memo->ok |= 1u << k;
            }
            if (!(memo->ok & (1u << k)))
                continue;
            d[0] = memo->d[k][0];
            d[1] = memo->d[k][1];
        } else if (!texres__sample_density(s->jac[sl->uv_set], mat->slot_linear[slot], filter, ref, d)) {
            continue;
        }
        if (!any) {
            out[0] = d[0];
            out[1] = d[1];
        } else {
            out[0] = d[0] > out[0] ? d[0] : out[0];
            out[1] = d[1] > out[1] ? d[1] : out[1];
        }
        any = true;
    }
    return any;
}

static int hist_bin(double d)
{
    double b = (log2(d) - TEXRES__HIST_MIN_LOG2) * TEXRES__HIST_PER_OCTAVE;
    if (!(b >= 0))
        return 0;
    if (b >= TEXRES__HIST_BINS)
        return TEXRES__HIST_BINS - 1;
    return (int)b;
}

/* Whether every slot of group g reads the texture through the same UV set,
 * transform and offset (an ORM texture's occlusion and metallic-roughness
 * slots, mostly): then the group's steps are its first slot's. */
static bool group_uniform(const texres__material *mat, const tex_group *g)
{
    const texres_texture_slot *s0 = &mat->desc.slots[g->slots[0]];
    for (int i = 1; i < g->slot_count; i++) {
        const texres_texture_slot *si = &mat->desc.slots[g->slots[i]];
        if (si->uv_set != s0->uv_set || si->offset[0] != s0->offset[0] || si->offset[1] != s0->offset[1] ||
            memcmp(mat->slot_linear[g->slots[i]], mat->slot_linear[g->slots[0]], sizeof(float[4])))
            return false;
    }
    return true;
}

/* Groups of a material whose demand by tile a sample adds identically
 * (mat_groups.like), and the classes they gather into (classes: room for
 * texture_count + material_count * TEXRES_MAX_SLOTS); returns the number
 * of classes. */
static size_t link_groups(const texres_scene *scene, const texres__curve_plan *plans, mat_groups *groups,
                          demand_class *classes)
{
    size_t nc = scene->texture_count;
    for (size_t t = 0; t < nc; t++)
        classes[t] = (demand_class){.count = 1, .members = {(int)t}};
    for (size_t m = 0; m < scene->material_count; m++) {
        const texres__material *mat = &scene->materials[m];
        mat_groups *mg = &groups[m];
        for (int g = 0; g < mg->count; g++) {
            mg->like[g] = (uint8_t)g;
            const tex_group *a = &mg->groups[g];
            const texres__curve_plan *pa = &plans[a->texture];
            if (!pa->active || !group_uniform(mat, a) || ((mg->lit >> g) & 1))
                continue;
            const texres_texture_slot *sa = &mat->desc.slots[a->slots[0]];
            for (int h = 0; h < g; h++) {
                const tex_group *b = &mg->groups[h];
                const texres__curve_plan *pb = &plans[b->texture];
                const texres_texture_slot *sb = &mat->desc.slots[b->slots[0]];
                if (pb->active && !((mg->lit >> h) & 1) && group_uniform(mat, b) && sa->uv_set == sb->uv_set &&
                    !memcmp(mat->slot_linear[a->slots[0]], mat->slot_linear[b->slots[0]], sizeof(float[4])) &&
                    sa->offset[0] == sb->offset[0] && sa->offset[1] == sb->offset[1] && pa->ref[0] == pb->ref[0] &&
                    pa->ref[1] == pb->ref[1] && pa->tiles[0] == pb->tiles[0] && pa->tiles[1] == pb->tiles[1] &&
                    pa->bands == pb->bands && pa->gain == pb->gain && /* and group_density's isotropic reference: */
                    scene->textures[a->texture].desc.width == scene->textures[b->texture].desc.width &&
                    scene->textures[a->texture].desc.height == scene->textures[b->texture].desc.height) {
                    mg->like[g] = (uint8_t)h; /* the first match leads: its own like is itself */
                    break;
                }
            }
        }
        for (int g = 0; g < mg->count; g++) {
            mg->cls[g] = (uint32_t)mg->groups[g].texture;
            if (mg->like[g] != g) {
                int h = mg->like[g];
                if (mg->cls[h] < scene->texture_count) { /* h's first follower: a class of its own */
                    classes[nc] = (demand_class){.count = 1, .members = {mg->groups[h].texture}};
                    mg->cls[h] = (uint32_t)nc++;
                }
                demand_class *c = &classes[mg->cls[h]];
                c->members[c->count++] = mg->groups[g].texture;
                mg->cls[g] = mg->cls[h];
            }
        }
    }
    return nc;
}

/* The workers write their accumulators at every sample: what two workers
 * write never shares a cache line (or the pair of lines Intel's adjacent-line
 * prefetcher fetches together), or each write waits for the line to come
 * back from the other core. A worker's accumulators are TEXRES__WORKER_STRIDE
 * elements apart (padding of at least 128 bytes), and its own arrays end
 * in 128 bytes that nothing writes. */
#define TEXRES__WORKER_PAD 128
#define TEXRES__WORKER_STRIDE(n, type) ((n) + (TEXRES__WORKER_PAD + sizeof(type) - 1) / sizeof(type))

static uint64_t *worker_calloc(texres_context *ctx, size_t n)
{
    return texres__calloc(ctx, n + TEXRES__WORKER_PAD / sizeof(uint64_t), sizeof(uint64_t));
}

/* The most a delta light multiplies a sample's normal-map demand by. */
#define TEXRES__LIGHT_MAX_WEIGHT 4096.0

/* A material whose normal maps delta lights weigh (mat_groups.lit): the
 * light term's weight and s_env (texres__light_material), and the groups
 * of its analyzed metallic-roughness and base colour maps (-1: none),
 * whose tiles' means give the surface at a sample; the base colour's per
 * tile as texres__light_surface_make reads it (base_linear, below). */
typedef struct light_material {
    float weight, s_env;
    int mr_group, base_group;
    const float *base_linear;
} light_material;

typedef struct reducer {
    const texres_scene *scene;
    const mat_groups *groups;
    const texres__curve_plan *plans; /* per texture */
    texres_renderer_profile profile;
    texres_filter filter;
    size_t stride;                /* a worker's accumulators: TEXRES__WORKER_STRIDE(texture count) */
    texres__accum *acc;           /* [worker * stride + texture] */
    texres__view_accum *vacc;     /* the view being traced: [worker * stride + texture] */
    texres__sample_block *kept;   /* [worker], or NULL */
    size_t class_stride;          /* TEXRES__WORKER_STRIDE(class count) */
    class_accum *cacc;            /* [worker * class_stride + class] */
    const light_material *light;  /* per material, for its lit groups (mat_groups.lit) */
    const texres__content *light_content; /* per texture: the maps light[]'s groups read */
} reducer;

/* Texture coordinates of group g at the sample, after its first slot's
 * transform that has them; false when none has. */
static bool group_uv(const texres_scene *scene, const texres__sample *s, const tex_group *g, float out[2])
{
    const texres__material *mat = &scene->materials[s->material];
    for (int i = 0; i < g->slot_count; i++) {
        const texres_texture_slot *sl = &mat->desc.slots[g->slots[i]];
        if (!(s->uv_at_mask & (1u << sl->uv_set)))
            continue;
        const float *L = mat->slot_linear[g->slots[i]], *uv = s->uv[sl->uv_set];
        out[0] = sl->offset[0] + L[0] * uv[0] + L[1] * uv[1];
        out[1] = sl->offset[1] + L[2] * uv[0] + L[3] * uv[1];
        return true;
    }
    return false;
}

/* How much finer than its minor axis a mip-mapped anisotropic lookup reads a
 * footprint, in levels: EXT_texture_filter_anisotropic (and texres render,
 * src/render/texcache.c) take N = min(ceil(Pmax / Pmin), TEXRES__MAX_ANISO)
 * taps at lod = log2(Pmax / N), Pmax and Pmin the lengths of one pixel step
 * along x and y in texels, so the level read is up to one finer than
 * log2(Pmin) (N = 2 when Pmax is a little above Pmin). In [0, 1). */
static double aniso_lod_gain(const float jac[4], const float L[4], const int ref[2])
{
    double J[4];
    slot_jacobian(jac, L, J);
    /* in texels */
    double a = J[0] * ref[0], b = J[1] * ref[0], c = J[2] * ref[1], d = J[3] * ref[1];
    double lx = sqrt(a * a + c * c), ly = sqrt(b * b + d * d);
    double major = fmax(lx, ly), minor = fmax(fmin(lx, ly), major / TEXRES__MAX_ANISO);
    if (!(minor > 0) || !isfinite(major))
        return 0;
    double n = ceil(major / minor - 1e-3);
    n = n < 1 ? 1 : n > TEXRES__MAX_ANISO ? TEXRES__MAX_ANISO : n;
    double g = log2(minor * n / major);
    return g > 0 ? (g < 1 ? g : 1) : 0;
}

/* What the renderer resolves of group g at the sample (the finest over its
 * slots), texres__sample_resolved_density, in pixels per UV unit; under the
 * mip-mapped profile also how much finer its lookup reads (aniso_lod_gain,
 * the largest over the slots) in *gain, 0 otherwise. false when no slot can
 * say. */
static bool group_resolved(const texres_scene *scene, const texres__sample *s, const mat_groups *mg, const tex_group *g,
                           const int ref[2], texres_renderer_profile profile, demand_memo *memo, double out[2],
                           double *gain)
{
    const texres__material *mat = &scene->materials[s->material];
    bool any = false;
    *gain = 0;
    for (int i = 0; i < g->slot_count; i++) {
        const texres_texture_slot *sl = &mat->desc.slots[g->slots[i]];
        const float *L = mat->slot_linear[g->slots[i]];
        if (!(s->uv_mask & (1u << sl->uv_set)))
            continue;
        int k = mg->same_as[g->slots[i]];
        if (!(memo->rdone & (1u << k))) {
            memo->rdone |= 1u << k;
            if (texres__sample_resolved_density(s->jac[sl->uv_set], L, memo->r[k]))
                memo->rok |= 1u << k;
        }
        if (!(memo->rok & (1u << k)))
            continue;
        const double *d = memo->r[k];
        if (profile == TEXRES_RENDERER_MIPMAP) {
            double lg = aniso_lod_gain(s->jac[sl->uv_set], L, ref);
            *gain = lg > *gain ? lg : *gain;
        }
        out[0] = any && out[0] > d[0] ? out[0] : d[0];
        out[1] = any && out[1] > d[1] ? out[1] : d[1];
        any = true;
    }
    return any;
}

/* A worker's demand by tile is in difference form along the bands for
 * variant 0: word (tile, axis, band k, variant 0) holds the value of band k
 * minus that of band k-1, so a sample that loses every band from k on whole
 * (most of them, at a far sample) adds once, at k, instead of to each band,
 * and a share of band k alone adds at k and subtracts at k+1. demand_fold
 * turns the words into the values (running sums over k) before anything
 * reads them. The sums are of integers modulo 2^64, so the result is
 * exactly what adding to every band gives. The view's sums over tiles
 * (bsum) have the same form. */
static void demand_fold(const texres__curve_plan *p, uint64_t *bw)
{
    size_t ntiles = (size_t)p->tiles[0] * (size_t)p->tiles[1];
    for (size_t i = 0; i < ntiles; i++)
        for (int a = 0; a < 2; a++) {
            uint64_t *w = bw + texres__bandw_index(p, i, a, 0, 0);
            for (int k = 1; k < p->bands; k++)
                w[2 * k] += w[2 * (k - 1)];
        }
}

static void bsum_fold(const texres__curve_plan *p, uint64_t *bsum)
{
    for (int a = 0; a < 2; a++)
        for (int k = 1; k < p->bands; k++)
            bsum[((size_t)a * (size_t)p->bands + (size_t)k) * 2] += bsum[((size_t)a * (size_t)p->bands + (size_t)k - 1) * 2];
}

/* llround(x) for x in [0, 2^52), without the libm call: there the fraction
 * x - trunc(x) is exact and half rounds up, as llround rounds it (away from
 * zero). */
static inline uint64_t round_small(double x)
{
    /* signed conversions: one instruction each, unsigned take several */
    int64_t t = (int64_t)x;
    return (uint64_t)t + (x - (double)t >= 0.5);
}

/* llround(x): a sample's weight in quanta. */
static inline uint64_t round_quanta(double x) { return x >= 0 && x < 0x1p52 ? round_small(x) : (uint64_t)llround(x); }

/* llround(w * f) for f in (0, 1). */
static inline uint64_t round_share(uint64_t w, double f)
{
    if (w < (uint64_t)1 << 52)
        return round_small((double)(int64_t)w * f); /* the product is below 2^52 */
    return (uint64_t)llround((double)w * f);
}

/* q (modulo 2^64) at word `at` of a tile's demand (bw) and of the view's sums
 * over tiles (bsum). */
static inline void demand_put(uint64_t *bw, uint64_t *bsum, size_t at, uint64_t q)
{
    bw[at] += q;
    bsum[at] += q;
}

/* The tile of plan p that UVs uv fall in (UVs repeat: glTF's default
 * sampler), tv * tiles[0] + tu. */
static inline size_t uv_tile(const texres__curve_plan *p, const float uv[2])
{
    int tile[2];
    for (int a = 0; a < 2; a++) {
        double f = (double)uv[a] - floor((double)uv[a]);
        int t = (int)(f * p->tiles[a]);
        tile[a] = t >= 0 && t < p->tiles[a] ? t : t >= p->tiles[a] ? p->tiles[a] - 1 : 0;
    }
    return (size_t)tile[1] * (size_t)p->tiles[0] + (size_t)tile[0];
}

/* Adds a sample's demand to its tile's band weights in ca (in the difference
 * form of demand_fold). UVs repeat (glTF's default sampler). The shares are
 * estimate.h's band share's, its cases taken once per range of bands: finer
 * than the pixel (x <= 1) only variant 1 is lost, then one band in part (1 <
 * x < 2), then every band after it whole. gain: how many levels finer than
 * the sample's need a mip-mapped lookup reads (aniso_lod_gain). The pixel
 * filter's share finer than the pixel, pt, is stepped along (x one more, pt
 * four times): exp2 at each band was once the reduction's largest cost. */
static void demand_add(class_accum *ca, const texres__curve_plan *p, const float uv[2], const double d[2], uint64_t w,
                       texres_renderer_profile profile, double gain)
{
    uint64_t *bw = ca->bw + texres__bandw_index(p, uv_tile(p, uv), 0, 0, 0);
    uint64_t *bsum = ca->bsum;
    for (int a = 0; a < 2; a++) {
        double r = d[a] * p->gain / (double)p->ref[a], n = -log2(r);
        int k = texres__band_first(profile, n);
        size_t at = (size_t)a * (size_t)p->bands * 2 + (size_t)k * 2;
        /* exp2(2 (k - n)) = r^2 4^k */
        double pt = TEXRES__POINT_FILTER_GAIN * r * r * (double)((uint64_t)1 << (2 * k));
        if (profile == TEXRES_RENDERER_POINT) {
            for (; k < p->bands && (double)k + 1 - n <= 1; k++, at += 2, pt *= 4) {
                double x = (double)k + 1 - n;
                double f1 = x <= -TEXRES__POINT_TAIL_LEVELS ? 0 : pt < 1 ? pt : 1;
                if (f1 > 0)
                    demand_put(bw, bsum, at + 1, f1 >= 1 ? w : round_share(w, f1));
            }
        } else {
            for (; k < p->bands && (double)k + 1 - n <= 1; k++, at += 2, pt *= 4) {
                double x = (double)k + 1 - n, amp = x + gain;
                double f1 = (amp < 1 ? amp : 1) * (pt < 1 ? pt : 1);
                if (f1 > 0)
                    demand_put(bw, bsum, at + 1, f1 >= 1 ? w : round_share(w, f1));
            }
        }
        if (k >= p->bands)
            continue;
        double x = (double)k + 1 - n;
        if (x < 2) { /* band k lost in part */
            double f0 = x - 1, f1 = 1 - f0;
            uint64_t q = f0 >= 1 ? w : round_share(w, f0);
            demand_put(bw, bsum, at, q);
            if (k + 1 < p->bands)
                demand_put(bw, bsum, at + 2, (uint64_t)0 - q); /* band k alone */
            if (f1 > 0)
                demand_put(bw, bsum, at + 1, f1 >= 1 ? w : round_share(w, f1));
            if (++k >= p->bands)
                continue;
            at += 2;
        }
        /* this band and every one after it lost whole (the share only
         * grows with k): once, for all of them */
        demand_put(bw, bsum, at, w);
    }
}

/* The tile of group g's texture (light_setup analyzed it) where sample s
 * lands on it; -1 for none (g < 0). */
static ptrdiff_t light_tile(const reducer *rd, const texres__sample *s, const mat_groups *mg, int g)
{
    float uv[2];
    if (g < 0 || !group_uv(rd->scene, s, &mg->groups[g], uv))
        return -1;
    return (ptrdiff_t)uv_tile(&rd->plans[mg->groups[g].texture], uv);
}

static bool reduce_sample(void *user, int worker, const texres__sample *s)
{
    reducer *rd = user;
    texres__accum *acc = rd->acc + (size_t)worker * rd->stride;
    const mat_groups *mg = &rd->groups[s->material];
    uint64_t w = round_quanta(s->weight * TEXRES__WEIGHT_QUANTUM);
    demand_memo memo;
    memo.done = memo.ok = memo.rdone = memo.rok = 0;
    texres__view_accum *vacc = rd->vacc + (size_t)worker * rd->stride;
    /* per group, its density (dok: bit g when it has one): a group that
     * follows another (mat_groups.like: one UV set, transform and texture
     * size for both) has its leader's */
    double dg[TEXRES_MAX_SLOTS][2];
    uint32_t dok = 0;
    /* a lit group's weight (mat_groups.lit): made on its first use */
    uint64_t wl = w;
    bool wl_made = false;
    for (int g = 0; g < mg->count; g++) {
        texres__accum *a = &acc[mg->groups[g].texture];
        texres__view_accum *va = &vacc[mg->groups[g].texture];
        a->samples++;
        va->samples++;
        a->specular_samples += (s->flags & TEXRES__SAMPLE_SPECULAR) != 0;
        double *d = dg[g];
        int h = mg->like[g];
        if (h != g) {
            if (!(dok & (1u << h)))
                continue;
            d[0] = dg[h][0];
            d[1] = dg[h][1];
        } else if (!group_density(rd->scene, s, mg, &mg->groups[g], rd->filter, &memo, d)) {
            continue;
        }
        dok |= 1u << g;
        a->dense_samples++;
        va->dense_samples++;
        a->weight += w;
        float uv[2];
        double rd2[2], gain;
        const texres__curve_plan *plan = &rd->plans[mg->groups[g].texture];
        /* a group that follows another (mat_groups.like) has its steps added
         * by its leader, into their class */
        if (mg->like[g] == g && plan->active && group_uv(rd->scene, s, &mg->groups[g], uv) &&
            group_resolved(rd->scene, s, mg, &mg->groups[g], plan->ref, rd->profile, &memo, rd2, &gain)) {
            class_accum *ca = &rd->cacc[(size_t)worker * rd->class_stride + mg->cls[g]];
            if (!ca->bw && !(ca->bw = worker_calloc(rd->scene->ctx, texres__bandw_count(plan))))
                return false;
            uint64_t wd = w;
            if ((mg->lit >> g) & 1) {
                if (!wl_made && (s->flags & TEXRES__SAMPLE_SHADED)) {
                    const light_material *lm = &rd->light[s->material];
                    texres__light_surface ls;
                    ptrdiff_t mt = light_tile(rd, s, mg, lm->mr_group), bt = light_tile(rd, s, mg, lm->base_group);
                    texres__light_surface_make(
                        &rd->scene->materials[s->material].desc,
                        mt < 0 ? NULL : rd->light_content[mg->groups[lm->mr_group].texture].tile_mean + mt * 4,
                        bt < 0 ? 1 : lm->base_linear[bt], &ls);
                    double f = 1 + texres__light_sensitivity(rd->scene, &ls, lm->weight, s->p, s->n, s->wo) / lm->s_env;
                    wl = round_quanta((double)w * (f < TEXRES__LIGHT_MAX_WEIGHT ? f : TEXRES__LIGHT_MAX_WEIGHT));
                }
                wl_made = true;
                wd = wl;
            }
            demand_add(ca, plan, uv, rd2, wd, rd->profile, gain);
        }
        for (int ax = 0; ax < 2; ax++) {
            if (d[ax] > va->max[ax])
                va->max[ax] = d[ax];
            if (d[ax] > a->max[ax])
                a->max[ax] = d[ax];
            if (a->hist)
                a->hist[ax * TEXRES__HIST_BINS + hist_bin(d[ax])] += w;
        }
    }
    if (rd->kept) {
        texres__sample_block *b = &rd->kept[worker];
        if (!texres__grow(rd->scene->ctx, (void **)&b->data, &b->cap, b->count + 1, sizeof *b->data))
            return false;
        b->data[b->count++] = *s;
    }
    return true;
}

/* Adds worker accumulator src into dst. */
static void accum_merge(texres__accum *dst, const texres__accum *src)
{
    dst->samples += src->samples;
    dst->specular_samples += src->specular_samples;
    dst->dense_samples += src->dense_samples;
    dst->weight += src->weight;
    for (int ax = 0; ax < 2; ax++)
        if (src->max[ax] > dst->max[ax])
            dst->max[ax] = src->max[ax];
    if (dst->hist && src->hist)
        for (int b = 0; b < 2 * TEXRES__HIST_BINS; b++)
            dst->hist[b] += src->hist[b];
}

/* The density below which `percentile` of the pixels' demand lies. */
static double accum_density(const texres__accum *a, int axis, double percentile)
{
    if (!a->hist || percentile >= 100)
        return a->max[axis];
    const uint64_t *h = a->hist + axis * TEXRES__HIST_BINS;
    double target = (double)a->weight * percentile / 100.0;
    uint64_t cum = 0;
    for (int b = 0; b < TEXRES__HIST_BINS; b++) {
        cum += h[b];
        if ((double)cum >= target && h[b] > 0) {
            double edge = exp2(TEXRES__HIST_MIN_LOG2 + (double)(b + 1) / TEXRES__HIST_PER_OCTAVE);
            return edge < a->max[axis] ? edge : a->max[axis];
        }
    }
    return a->max[axis];
}

#define texture_bytes texres__texture_bytes

/* Per pre-pass pixel of the first view: log2 of how much finer the chosen
 * size is than this pixel needs, minimum over what the pixel shows. */
static void compute_levels(texres_estimate *est, const mat_groups *groups, const texres__sample_block *kept,
                           int workers, size_t count)
{
    for (size_t i = 0; i < count; i++)
        est->levels[i] = NAN;
    const texres_scene *scene = est->scene;
    /* a minimum per pixel: the order of the samples does not matter */
    for (int b = 0; b < workers; b++)
    for (size_t i = 0; i < kept[b].count; i++) {
        const texres__sample *s = &kept[b].data[i];
        const mat_groups *mg = &groups[s->material];
        for (int g = 0; g < mg->count; g++) {
            double d[2];
            if (est->opts.levels_texture > 0 && mg->groups[g].texture != est->opts.levels_texture - 1)
                continue;
            if (!group_density(scene, s, mg, &mg->groups[g], est->opts.filter, NULL, d))
                continue;
            const texres_texture_result *r = &est->results[mg->groups[g].texture];
            double q = fmin((double)r->chosen[0] / d[0], (double)r->chosen[1] / d[1]);
            float *p = &est->levels[s->pixel];
            if (isnan(*p) || q < *p)
                *p = (float)q; /* a ratio here; log2 once per pixel below */
        }
    }
    for (size_t i = 0; i < count; i++)
        if (!isnan(est->levels[i]))
            est->levels[i] = log2f(est->levels[i]);
}

static void free_reduction(texres_context *ctx, texres__accum *acc, size_t nacc, texres__sample_block *kept, int workers)
{
    if (acc)
        for (size_t t = 0; t < nacc; t++) {
            texres__free(ctx, acc[t].hist);
            texres__free(ctx, acc[t].bandw);
        }
    texres__free(ctx, acc);
    if (kept)
        for (int w = 0; w < workers; w++)
            texres__free(ctx, kept[w].data);
    texres__free(ctx, kept);
}

static void free_classes(texres_context *ctx, class_accum *cacc, size_t n)
{
    if (cacc)
        for (size_t i = 0; i < n; i++) {
            texres__free(ctx, cacc[i].bw);
            texres__free(ctx, cacc[i].bsum);
        }
    texres__free(ctx, cacc);
}

/* ---- content-aware sizing: plans, analysis, choice */

static uint32_t texture_kinds(const texres_scene *scene, int t)
{
    uint32_t kinds = 0;
    for (size_t m = 0; m < scene->material_count; m++)
        for (int s = 0; s < scene->materials[m].desc.slot_count; s++)
            if (scene->materials[m].desc.slots[s].texture == t)
                kinds |= 1u << scene->materials[m].desc.slots[s].kind;
    return kinds;
}

/* The largest bias of a texture's kinds (0 for none). */
static float kinds_bias(uint32_t kinds, const texres_estimate_options *o)
{
    float bias = -INFINITY;
    for (int k = 0; k < TEXRES_KIND_COUNT; k++)
        if ((kinds & (1u << k)) && o->bias[k] > bias)
            bias = o->bias[k];
    return isfinite(bias) ? bias : 0;
}

/* Which textures gather demand by tile: images of known size and
 * procedural textures (at their reference size), when sizes are not
 * geometric. */
static void make_plans(const texres_scene *scene, const texres_estimate_options *o, texres__curve_plan *plans)
{
    for (size_t t = 0; t < scene->texture_count; t++) {
        const texres_texture_desc *d = &scene->textures[t].desc;
        texres__curve_plan *p = &plans[t];
        memset(p, 0, sizeof *p);
        if (o->size_mode == TEXRES_SIZE_GEOMETRIC)
            continue;
        if (d->source == TEXRES_SOURCE_IMAGE) {
            if (d->width <= 0 || d->height <= 0)
                continue;
            p->ref[0] = d->width;
            p->ref[1] = d->height;
        } else {
            p->ref[0] = d->width > 0 ? d->width : TEXRES__DEFAULT_REFERENCE;
            p->ref[1] = d->height > 0 ? d->height : TEXRES__DEFAULT_REFERENCE;
        }
        uint32_t kinds = texture_kinds(scene, (int)t);
        if (!kinds)
            continue;
        texres__content_layout(p->ref[0], p->ref[1], p->tiles, &p->bands);
        p->gain = pow(2.0, kinds_bias(kinds, o)) * o->texel_scale;
        p->active = p->bands > 0;
    }
}

const char *texres__cache_folder(const texres_estimate_options *o, char *buf, size_t n)
{
    if (o->no_cache)
        return NULL;
    if (o->cache_dir && *o->cache_dir)
        return o->cache_dir;
    const char *x = getenv("XDG_CACHE_HOME"), *home = getenv("HOME");
    if (x && *x)
        snprintf(buf, n, "%s/texres", x);
    else if (home && *home)
        snprintf(buf, n, "%s/.cache/texres", home);
    else
        return NULL;
    return buf;
}

texres_result texres__estimate_cache_set(texres_estimate *est)
{
    char buf[4096];
    const char *dir = texres__cache_folder(&est->opts, buf, sizeof buf);
    texres__free(est->ctx, est->cache);
    est->cache = NULL;
    if (dir && !(est->cache = texres__strdup(est->ctx, dir)))
        return texres__error(est->ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory");
    return TEXRES_OK;
}

typedef struct analysis_job {
    texres_scene *scene;
    texres_renderer_profile renderer;
    const texres__curve_plan *plans;
    const char *cache;            /* folder or NULL */
    texres__content *content;     /* per texture */
    texres_result *results;
    char (*errors)[TEXRES__ERROR_MAX];
    uint8_t *hit;                 /* read from the cache */
    uint64_t *keys;               /* per texture: its content key, 0 for none */
    /* Products are measured from the pixels their maps' analyses decoded:
     * each wanted map's analysis keeps them for the first product that
     * reads it (its owner), and the last of a product's maps to finish
     * measures it. The units of work, in order: each product's maps, a
     * product none of whose maps is analyzed here, the other textures. */
    texres__products *products;
    int *owner;           /* per texture: the product it keeps its pixels for, -1: none */
    texres__pixels *kept; /* per texture */
    atomic_int *pending;  /* per product: its maps still being analyzed */
    int *units;           /* a texture, or -1 - i: product i alone */
    int n_units;
    const uint64_t *uv_digests; /* per texture (texres__cover_digests) */
    texres__cover_set *covers;  /* the wanted textures' UV coverages, shared */
} analysis_job;

/* Whether texture t is only ever a base colour of materials that mask or
 * blend, and from which alpha its colour is seen whole
 * (texres__content_analyze's coverage): 1 where a material blends, and
 * where it masks under the point profile (path tracers take alpha as
 * stochastic coverage: texres__mask_thresholded); its alpha cutoff where
 * it masks under mipmap; the smallest over its materials; 0 when some use
 * sees the colour whatever the alpha. */
static float texture_coverage(const texres_scene *scene, texres_renderer_profile renderer, int t)
{
    float coverage = 0;
    for (size_t m = 0; m < scene->material_count; m++) {
        const texres_material_desc *d = &scene->materials[m].desc;
        for (int s = 0; s < d->slot_count; s++) {
            if (d->slots[s].texture != t)
                continue;
            if (d->slots[s].kind != TEXRES_KIND_BASE_COLOR || d->alpha_mode == TEXRES_ALPHA_OPAQUE)
                return 0;
            /* the scene defaults the cutoff */
            float from = d->alpha_mode == TEXRES_ALPHA_MASK && texres__mask_thresholded(renderer) ? d->alpha_cutoff : 1;
            coverage = coverage > 0 ? fminf(coverage, from) : from;
        }
    }
    return coverage > 0 ? fminf(coverage, 1) : 0;
}

/* The cache key of texture t made as kind with coverage and the UV
 * coverage whose digest is uv (texres__cover_digest): its bytes' digest
 * (images), its generator, parameters and size (built-in procedural), its
 * command; 0 for a callback, which cannot be named. */
static uint64_t content_key(const texres__texture *t, uint64_t digest, texres__resize_kind kind, float coverage,
                            uint64_t uv, const int ref[2])
{
    uint32_t cov;
    memcpy(&cov, &coverage, sizeof cov);
    uint64_t seed = (uint64_t)kind * 0x100000001b3ull + (uint64_t)ref[0] * 65537u + (uint64_t)ref[1] +
                    ((uint64_t)cov << 20) + uv * 0x9e3779b97f4a7c15ull;
    if (t->desc.source == TEXRES_SOURCE_IMAGE)
        return texres__hash64(&digest, sizeof digest, seed) | 1;
    if (t->desc.source == TEXRES_SOURCE_COMMAND && t->command)
        return texres__hash64(t->command, strlen(t->command), seed ^ 0xc0ffee) | 1;
    if (t->desc.synthesize || !t->generator)
        return 0;
    uint64_t h = texres__hash64(t->generator, strlen(t->generator), seed ^ 0x9e4e);
    for (int i = 0; i < t->desc.param_count; i++) {
        h = texres__hash64(t->desc.params[i].key, strlen(t->desc.params[i].key), h);
        h = texres__hash64(t->desc.params[i].value, strlen(t->desc.params[i].value), h);
    }
    return h | 1;
}

/* Decodes (or synthesizes) texture index of scene and analyzes it into out,
 * over the texels its meshes' UVs reach (covers); the pixels go to *keep
 * where the caller wants them (NULL: freed). */
static texres_result measure_texture(texres_context *ctx, const texres_scene *scene, texres__cover_set *covers,
                                     int index, const texres__curve_plan *p, texres__resize_kind kind, float coverage,
                                     const uint8_t *bytes, size_t size, texres__content *out, texres__pixels *keep)
{
    const texres__texture *t = &scene->textures[index];
    const char *name = t->name ? t->name : "texture";
    texres__pixels px = {0};
    const uint8_t *cover = NULL;
    uint8_t *owned = NULL;
    texres_result r = texres__texture_pixels(ctx, t, bytes, size, &px);
    if (r != TEXRES_OK)
        return r;
    if (px.bytes_per_channel == 4) /* float (HDR) values have no 8-bit scale until a tone map says one */
        r = texres__error(ctx, TEXRES_ERROR_UNSUPPORTED, "%s: a float image has no 8-bit scale to measure", name);
    else if (px.width != p->ref[0] || px.height != p->ref[1])
        r = texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: decodes to %dx%d, its header says %dx%d", name,
                          px.width, px.height, p->ref[0], p->ref[1]);
    else if ((r = texres__cover_set_get(covers, index, &cover, &owned)) == TEXRES_OK)
        r = texres__content_analyze(ctx, &px, kind, 1, coverage, cover, name, out);
    texres__free(ctx, owned);
    if (r == TEXRES_OK && keep)
        *keep = px;
    else
        texres__pixels_free(ctx, &px);
    return r;
}

/* Texture index's content key as made with kind and coverage: 0 without
 * a cache (or for a callback, which cannot be named). With a cache an
 * unchanged file's digest is known without reading it; where it was read,
 * its bytes go to *bytes (*owned: to free). */
static texres_result texture_key(const analysis_job *job, int index, texres__resize_kind kind, float coverage,
                                 uint64_t *key, const uint8_t **bytes, size_t *size, uint8_t **owned)
{
    const texres__texture *t = &job->scene->textures[index];
    uint64_t digest = 0;
    *key = 0;
    if (!job->cache)
        return TEXRES_OK;
    if (t->desc.source == TEXRES_SOURCE_IMAGE) {
        texres_result r = texres__texture_digest(job->scene->ctx, t, job->cache, &digest, bytes, size, owned);
        if (r != TEXRES_OK)
            return r;
    }
    *key = content_key(t, digest, kind, coverage, job->uv_digests[index], job->plans[index].ref);
    return TEXRES_OK;
}

/* Texture index's content key (with a cache), read from the cache or
 * measured into job->content[index]; its pixels into *keep where it was
 * decoded and keep is not NULL. */
static void analyze_one(analysis_job *job, int index, texres__pixels *keep)
{
    texres_context *ctx = job->scene->ctx;
    const texres__texture *t = &job->scene->textures[index];
    const texres__curve_plan *p = &job->plans[index];
    texres__resize_kind kind = texres__resize_kind_of(texture_kinds(job->scene, index));
    float coverage = texture_coverage(job->scene, job->renderer, index);
    const uint8_t *bytes = NULL;
    size_t size = 0;
    uint8_t *owned = NULL;
    uint64_t key = 0;
    texres_result r = texture_key(job, index, kind, coverage, &key, &bytes, &size, &owned);
    job->keys[index] = key;
    if (key && texres__content_cache_load(ctx, job->cache, key, p->ref[0], p->ref[1], &job->content[index]) == TEXRES_OK) {
        job->hit[index] = 1; /* nothing to decode */
    } else if (r == TEXRES_OK && t->desc.source == TEXRES_SOURCE_IMAGE && !bytes) {
        r = texres__texture_read(ctx, t, &bytes, &size, &owned); /* no cache, or the digest known, the analysis not */
    }
    if (r == TEXRES_OK && !job->hit[index] &&
        (r = measure_texture(ctx, job->scene, job->covers, index, p, kind, coverage, bytes, size, &job->content[index],
                             keep)) == TEXRES_OK &&
        key && texres__content_cache_save(ctx, job->cache, key, &job->content[index]) != TEXRES_OK) {
        snprintf(job->errors[index], sizeof job->errors[index], "%s", ctx->error); /* logged, not failed */
    }
    if (r != TEXRES_OK)
        snprintf(job->errors[index], sizeof job->errors[index], "%s", ctx->error);
    job->results[index] = r;
    texres__cover_set_done(job->covers, index);
    texres__free(ctx, owned);
}

/* Measures product i from the pixels its maps' analyses kept (the others
 * decoded there). */
static void measure_product(analysis_job *job, int i)
{
    int tex[3];
    texres__pixels px[3] = {{0}};
    uint64_t key[3] = {0, 0, 0};
    texres__products_maps(job->products, i, tex);
    for (int side = 0; side < 3; side++) {
        int t = tex[side];
        if (t < 0)
            continue;
        if (job->owner[t] == i) {
            px[side] = job->kept[t];
            memset(&job->kept[t], 0, sizeof job->kept[t]);
            key[side] = job->keys[t];
        } else { /* another product's map, or analyzed before */
            const uint8_t *bytes = NULL;
            size_t size = 0;
            uint8_t *owned = NULL;
            (void)texture_key(job, t, texres__resize_kind_of(texture_kinds(job->scene, t)),
                              texture_coverage(job->scene, job->renderer, t), &key[side], &bytes, &size, &owned);
            texres__free(job->scene->ctx, owned);
        }
    }
    texres__products_measure(job->products, i, job->scene, job->plans, job->cache, key, px);
}

static void analyze_unit(void *user, int index, int worker)
{
    (void)worker;
    analysis_job *job = user;
    int u = job->units[index];
    if (u < 0) {
        measure_product(job, -1 - u);
        return;
    }
    int i = job->owner[u];
    analyze_one(job, u, i >= 0 ? &job->kept[u] : NULL);
    /* the last map in: what the others wrote before their decrement is seen */
    if (i >= 0 && atomic_fetch_sub_explicit(&job->pending[i], 1, memory_order_acq_rel) == 1)
        measure_product(job, i);
}

/* Measures the content of every texture in wanted (in parallel, one
 * texture per worker), into content[]; with products, also those
 * products' measures (the maps they read decoded once for both). A
 * texture that cannot be analyzed is left empty, with a warning: geometry
 * sizes it. */
static texres_result analyze_textures(texres_estimate *est, const texres__curve_plan *plans, const bool *wanted,
                                      texres__content *content, uint64_t *keys, texres__products *products)
{
    texres_context *ctx = est->ctx;
    size_t nt = est->scene->texture_count;
    int np = texres__products_count(products);
    analysis_job job = {.scene = est->scene,
                        .renderer = est->opts.renderer,
                        .plans = plans,
                        .cache = est->cache,
                        .content = content,
                        .keys = keys,
                        .products = products};
    job.results = texres__calloc(ctx, nt + 1, sizeof *job.results);
    job.errors = texres__calloc(ctx, nt + 1, sizeof *job.errors);
    job.hit = texres__calloc(ctx, nt + 1, 1);
    job.owner = texres__calloc(ctx, nt + 1, sizeof *job.owner);
    job.kept = texres__calloc(ctx, nt + 1, sizeof *job.kept);
    job.pending = texres__calloc(ctx, (size_t)np + 1, sizeof *job.pending);
    job.units = texres__calloc(ctx, nt + (size_t)np + 1, sizeof *job.units);
    /* the memory budget: as many units side by side as it holds */
    texres__budget_item *items = texres__calloc(ctx, nt + (size_t)np + 1, sizeof *items);
    texres_result r = TEXRES_OK;
    if (!job.results || !job.errors || !job.hit || !job.owner || !job.kept || !job.pending || !job.units || !items) {
        texres__free(ctx, items);
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory");
        goto done;
    }
    for (size_t t = 0; t < nt; t++)
        job.owner[t] = -1;
    /* the UVs' digests once per estimate (the light term's analysis and the
     * main one share them) */
    if (!est->uv_digests)
        r = texres__cover_digests(ctx, est->scene, &est->uv_digests);
    if (r == TEXRES_OK)
        r = texres__cover_set_make(ctx, est->scene, wanted, plans, est->uv_digests, &job.covers);
    job.uv_digests = est->uv_digests;
    if (r != TEXRES_OK) {
        texres__free(ctx, items);
        goto done;
    }
    int workers = ctx->threads;
    for (int i = 0; i < np; i++) {
        int tex[3], n = 0;
        texres__budget_item pb;
        if (texres__products_measured(products, i))
            continue; /* adopted from an earlier analysis */
        texres__products_maps(products, i, tex);
        /* a map that measures its product holds what the product holds:
         * its maps decoded, then its grid */
        texres__products_budget(products, i, est->scene, plans, &pb);
        for (int side = 0; side < 3; side++)
            if (tex[side] >= 0 && wanted[tex[side]] && job.owner[tex[side]] < 0) {
                job.owner[tex[side]] = i;
                items[job.n_units] = pb;
                job.units[job.n_units++] = tex[side];
                n++;
            }
        atomic_init(&job.pending[i], n);
        if (!n) {
            items[job.n_units] = pb;
            job.units[job.n_units++] = -1 - i;
        }
    }
    for (size_t t = 0; t < nt; t++)
        if (wanted[t] && job.owner[t] < 0) {
            texres__texture_budget_item(&est->scene->textures[t], &items[job.n_units]);
            job.units[job.n_units++] = (int)t;
        }
    uint64_t reserved = 0;
    r = texres__budget_reserve_items(ctx, items, job.n_units, &workers, &reserved);
    texres__free(ctx, items);
    if (r != TEXRES_OK)
        goto done;
    int cancelled = texres__parallel_for_n(ctx, job.n_units, workers, analyze_unit, &job, "analysis");
    texres__budget_release(ctx, reserved);
    if (cancelled) {
        r = texres__error(ctx, TEXRES_ERROR_CANCELLED, "estimate: cancelled");
        goto done;
    }
    for (size_t t = 0; t < nt; t++) {
        /* A broken, unreadable or oversized image fails the estimate as it
         * fails bake and render; a format texres cannot decode (WebP, KTX2,
         * float) is sized by geometry with a warning. */
        texres_result rt = job.results[t];
        if (rt != TEXRES_OK && rt != TEXRES_ERROR_UNSUPPORTED) {
            r = texres__error(ctx, rt, "%s", job.errors[t]);
            goto done;
        }
        if (rt != TEXRES_OK)
            texres__log(ctx, TEXRES_LOG_WARNING, "%s; sized by geometry alone", job.errors[t]);
        else if (job.errors[t][0]) /* a cache is an optimization: a folder it cannot write is no warning */
            texres__log(ctx, TEXRES_LOG_INFO, "content cache: %s", job.errors[t]);
        est->stats.cache_hits += job.hit[t];
    }
done:
    texres__free(ctx, job.results);
    texres__free(ctx, job.errors);
    texres__free(ctx, job.hit);
    for (size_t t = 0; job.kept && t < nt; t++) /* a cancel's */
        texres__pixels_free(ctx, &job.kept[t]);
    texres__free(ctx, job.owner);
    texres__free(ctx, job.kept);
    texres__free(ctx, (void *)job.pending);
    texres__free(ctx, job.units);
    texres__cover_set_release(job.covers);
    return r;
}

/* How much of a texture's product shift (product.c: the shift of a
 * tile's mean diffuse colour) the diffuse-colour pass shows: on its
 * samples' camera rays' own hits (the pass shows the first hit only),
 * times (texels per pixel / texels per tile)^(2/3) within 1. A pixel that
 * covers a tile averages its metal and dielectric in linear light before
 * the encoding, as the tile's mean shift assumes; one that resolves them
 * encodes each apart, and the shift shows at their edges only. Fitted in
 * Cycles (320x180) on StainedGlassLamp, where five maps cut one level
 * alone show 1/7.5 to 1/1.9 of the tile's shift, at 6 and 10 texels a
 * pixel in tiles of 64 and 45 (the model: 0.21 and 0.37), and on
 * Showroom's second camera, whose far lamp (32 texels a pixel) showed it
 * near whole. */
static float product_share(const texres__curve_plan *p, const texres__accum *a, const double density[2])
{
    if (!a->samples || p->tiles[0] < 1 || p->tiles[1] < 1)
        return 1;
    double texels = 1, tile = sqrt((double)p->ref[0] / p->tiles[0] * ((double)p->ref[1] / p->tiles[1]));
    for (int ax = 0; ax < 2; ax++)
        texels *= p->ref[ax] / fmax(density[ax] * p->gain, 1);
    double f = pow(sqrt(texels) / tile, 2.0 / 3);
    return (float)((1 - (double)a->specular_samples / (double)a->samples) * (f < 1 ? f : 1));
}

/* Whether the error model weighs the maps that multiply (product.c): the
 * point profile's diffuse-colour pass. */
static bool multiplies(const texres_estimate_options *o)
{
    return o->renderer == TEXRES_RENDERER_POINT && o->size_mode != TEXRES_SIZE_CAP && !o->no_albedo_pass;
}

/* Sizes by the error model: curves from the demand and content, then the
 * knapsack (or the uniform cap). Textures with no curve keep the size the
 * geometric rules gave them. */
static texres_result choose_content(texres_estimate *est, const texres__curve_plan *plans, const texres__accum *acc,
                                    double pixels)
{
    texres_context *ctx = est->ctx;
    const texres_scene *scene = est->scene;
    const texres_estimate_options *o = &est->opts;
    size_t nt = scene->texture_count;
    /* cap mode's sizes are mip levels, as gltf-transform's resize makes them */
    int steps = o->size_mode == TEXRES_SIZE_CAP ? 1 : o->size_steps;
    double t0 = texres__now_ms();
    /* what light_setup analyzed before the pre-pass is taken over */
    bool pre = est->pre_content != NULL;
    texres__content *content = pre ? est->pre_content : texres__calloc(ctx, nt + 1, sizeof *content);
    uint64_t *keys = pre ? est->pre_keys : texres__calloc(ctx, nt + 1, sizeof *keys);
    bool *tried = est->pre_tried;
    est->pre_content = NULL;
    est->pre_keys = NULL;
    est->pre_tried = NULL;
    bool *wanted = texres__calloc(ctx, nt + 1, sizeof *wanted), *todo = texres__calloc(ctx, nt + 1, sizeof *todo),
         *weightless = texres__calloc(ctx, nt + 1, sizeof *weightless), *has = texres__calloc(ctx, nt + 1, sizeof *has);
    texres__products *products = NULL;
    texres__choice *items = texres__calloc(ctx, nt + 1, sizeof *items);
    float *share = texres__calloc(ctx, nt + 1, sizeof *share);
    est->curves = texres__calloc(ctx, nt + 1, sizeof *est->curves);
    texres_result r = TEXRES_OK;
    if (!content || !wanted || !todo || !weightless || !has || !items || !keys || !share || !est->curves) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory");
        goto done;
    }
    for (size_t t = 0; t < nt; t++) {
        bool seen = plans[t].active && acc[t].samples > 0;
        weightless[t] = seen && texres__weightless(scene, (int)t, o); /* nothing to decode */
        /* a weightless map costs nothing at any size, whether or not its
         * samples had a density (seen only where rays carry none) */
        wanted[t] = seen && (acc[t].dense_samples > 0 || weightless[t]);
        todo[t] = wanted[t] && !weightless[t] && !(tried && tried[t]); /* warned once */
    }
    /* the maps that multiply are measured with their analyses, from the
     * same decodes (those of maps light_setup analyzed: there) */
    bool multiply = multiplies(o);
    if (multiply) {
        for (size_t t = 0; t < nt; t++)
            has[t] = todo[t] || content[t].d;
        TEXRES__TRY(texres__products_plan(scene, has, &products));
        texres__products_adopt(products, est->pre_products);
    }
    texres__products_release(ctx, est->pre_products);
    est->pre_products = NULL;
    TEXRES__TRY(analyze_textures(est, plans, todo, content, keys, products));
    if (multiply) {
        for (size_t t = 0; t < nt; t++)
            share[t] = product_share(&plans[t], &acc[t], est->results[t].density);
        TEXRES__TRY(texres__product_shifts(est, plans, share, content, products));
    }
    for (size_t t = 0; t < nt; t++) {
        texres_texture_result *res = &est->results[t];
        texres__choice *it = &items[t];
        const texres_texture_desc *d = &scene->textures[t].desc;
        it->bytes_per_texel = 4 * (d->bytes_per_channel ? d->bytes_per_channel : 1);
        if (wanted[t] && (content[t].d || weightless[t])) {
            if (weightless[t]) { /* an error of 0 at every size */
                static const double zero[2][TEXRES__CONTENT_MAX_BANDS][2];
                texres__curve_from_bands(&plans[t], zero, pixels, &est->curves[t]);
                if (est->means)
                    est->means[t] = (texres__band_means){.valid = true};
            } else {
                float wt[4];
                texres__channel_weights(scene, content, (int)t, o, wt);
                texres__lobe_share(scene, content, (int)t, o->renderer, &content[t].lobe_share,
                                   &content[t].roughness_lobe);
                texres__depth_gain(res->kinds, o->renderer, &plans[t], res->density, &content[t].depth_gain,
                                   content[t].depth_need, &content[t].depth_levels);
                texres__level_totals lt; /* once, for the curve and the views' band means */
                texres__level_sums(&plans[t], acc[t].bandw, &content[t], wt, o->renderer, &lt);
                texres__curve_make(&plans[t], &lt, pixels, &est->curves[t]);
                if (est->means)
                    texres__band_means_make(&plans[t], &lt, &est->means[t]);
                res->analyzed = 1;
                est->stats.analyzed++;
            }
            it->curve = &est->curves[t];
            it->ref[0] = plans[t].ref[0];
            it->ref[1] = plans[t].ref[1];
            /* the coarsest level with no side under min(min_size, side) */
            it->max_level = texres__cap_level(it->ref, 1, o->min_size) * steps;
            if (o->size_mode == TEXRES_SIZE_CAP) {
                it->level = texres__cap_level(it->ref, o->cap, o->min_size) * steps;
                it->curve = NULL; /* fixed */
            }
        } else {
            /* fixed at what the geometric rules chose */
            it->ref[0] = res->chosen[0];
            it->ref[1] = res->chosen[1];
            if (o->size_mode == TEXRES_SIZE_CAP && d->source == TEXRES_SOURCE_IMAGE && res->original[0] > 0) {
                int k = texres__cap_level(res->original, o->cap, o->min_size);
                it->ref[0] = res->original[0] >> k;
                it->ref[1] = res->original[1] >> k;
            }
        }
    }
    if (o->size_mode != TEXRES_SIZE_CAP &&
        !texres__choose_levels(items, nt, steps, o->size_mode, o->target_mse, o->budget_bytes))
        texres__log(ctx, TEXRES_LOG_WARNING, "estimate: the budget of %llu bytes cannot be met; every texture is at its smallest",
                    (unsigned long long)o->budget_bytes);
    for (size_t t = 0; t < nt; t++) {
        texres_texture_result *res = &est->results[t];
        const texres__choice *it = &items[t];
        const texres_texture_desc *d = &scene->textures[t].desc;
        res->chosen[0] = texres__step_side(it->ref[0], it->level, steps);
        res->chosen[1] = texres__step_side(it->ref[1], it->level, steps);
        res->bytes_chosen = texture_bytes(d, res->chosen[0], res->chosen[1]);
        res->predicted_mse = -1;
        if (est->curves[t].valid) {
            res->predicted_mse = texres__curve_error(&est->curves[t], (double)it->level / steps, (double)it->level / steps);
            est->stats.predicted_mse += res->predicted_mse;
        }
        texres__content_free(ctx, &content[t]);
    }
done:
fail:
    if (content)
        for (size_t t = 0; t < nt; t++)
            texres__content_free(ctx, &content[t]);
    texres__free(ctx, content);
    texres__free(ctx, wanted);
    texres__free(ctx, todo);
    texres__free(ctx, weightless);
    texres__free(ctx, has);
    texres__products_release(ctx, products);
    texres__free(ctx, tried);
    texres__free(ctx, items);
    texres__free(ctx, keys);
    texres__free(ctx, share);
    est->stats.analysis_ms += texres__now_ms() - t0;
    return r;
}

/* What group g of material d is to the light term: 1 a normal map, 2 the
 * base colour, 3 the metallic-roughness map (their tiles' means give the
 * surface at a sample), 0 nothing (nor is a group whose plan is inactive). */
static int light_role(const texres_material_desc *d, const tex_group *g, const texres__curve_plan *plans)
{
    int role = 0;
    for (int i = 0; plans[g->texture].active && i < g->slot_count; i++) {
        texres_kind k = d->slots[g->slots[i]].kind;
        if (k == TEXRES_KIND_NORMAL)
            return 1;
        if (k == TEXRES_KIND_BASE_COLOR || k == TEXRES_KIND_METALLIC_ROUGHNESS)
            role = k == TEXRES_KIND_BASE_COLOR ? 2 : 3;
    }
    return role;
}

/* Where the scene has delta lights and sizes are predicted (by error, or
 * the cap's, whose report predicts by the same model): each
 * material's normal-map groups into groups[m].lit, and for such a material
 * light[m] and shade[m] = 1 (its samples' shading frame wanted; *any_lit
 * then true). The maps whose tiles' means give the surface are analyzed
 * here, before the pre-pass, into est->pre_content for choose_content to
 * take over; base_linear (per texture, the caller frees) gets the base
 * colours' tiles decoded once, not per sample. */
static texres_result light_setup(texres_estimate *est, mat_groups *groups, light_material *light, uint8_t *shade,
                                 float **base_linear, bool *any_lit)
{
    texres_context *ctx = est->ctx;
    const texres_scene *scene = est->scene;
    const texres__curve_plan *plans = est->plans;
    size_t nt = scene->texture_count;
    if (!scene->light_count || est->opts.size_mode == TEXRES_SIZE_GEOMETRIC)
        return TEXRES_OK;
    double t0 = texres__now_ms();
    bool *wanted = est->pre_tried = texres__calloc(ctx, nt + 1, sizeof *wanted);
    est->pre_content = texres__calloc(ctx, nt + 1, sizeof *est->pre_content);
    est->pre_keys = texres__calloc(ctx, nt + 1, sizeof *est->pre_keys);
    if (!wanted || !est->pre_content || !est->pre_keys)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory");
    bool any = false;
    for (size_t m = 0; m < scene->material_count; m++) {
        const texres_material_desc *d = &scene->materials[m].desc;
        mat_groups *mg = &groups[m];
        for (int g = 0; g < mg->count; g++)
            mg->lit |= (uint32_t)(light_role(d, &mg->groups[g], plans) == 1) << g;
        for (int g = 0; mg->lit && g < mg->count; g++)
            if (light_role(d, &mg->groups[g], plans) > 1)
                any = wanted[mg->groups[g].texture] = true;
    }
    /* the products among those maps, measured from their decodes */
    texres_result r = any && multiplies(&est->opts) ? texres__products_plan(scene, wanted, &est->pre_products)
                                                    : TEXRES_OK;
    if (any && r == TEXRES_OK)
        r = analyze_textures(est, plans, wanted, est->pre_content, est->pre_keys, est->pre_products);
    for (size_t m = 0; r == TEXRES_OK && m < scene->material_count; m++) {
        const texres_material_desc *d = &scene->materials[m].desc;
        mat_groups *mg = &groups[m];
        light_material *lm = &light[m];
        if (!mg->lit || !texres__light_material(scene, est->pre_content, (int)m, &est->opts, &lm->weight, &lm->s_env)) {
            mg->lit = 0;
            continue;
        }
        lm->mr_group = lm->base_group = -1;
        for (int g = 0; g < mg->count; g++) {
            int role = light_role(d, &mg->groups[g], plans);
            if (role > 1 && est->pre_content[mg->groups[g].texture].d)
                *(role == 2 ? &lm->base_group : &lm->mr_group) = g;
        }
        if (lm->base_group >= 0) {
            int t = mg->groups[lm->base_group].texture;
            const texres__content *c = &est->pre_content[t];
            size_t n = (size_t)c->tiles[0] * (size_t)c->tiles[1];
            if (!base_linear[t] && (base_linear[t] = texres__calloc(ctx, n, sizeof **base_linear)))
                for (size_t i = 0; i < n; i++) {
                    const float *tm = c->tile_mean + i * 4;
                    base_linear[t][i] = texres__srgb_to_linear((tm[0] + tm[1] + tm[2]) / 3);
                }
            if (!(lm->base_linear = base_linear[t]))
                return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory");
        }
        shade[m] = 1;
        *any_lit = true;
    }
    est->stats.analysis_ms += texres__now_ms() - t0;
    return r;
}

/* Adds worker w's accumulators of the view just traced into its record
 * and clears them for the next view. */
static void view_merge(texres__view_accum *dst, texres__view_accum *src)
{
    dst->samples += src->samples;
    dst->dense_samples += src->dense_samples;
    for (int a = 0; a < 2; a++)
        if (src->max[a] > dst->max[a])
            dst->max[a] = src->max[a];
    src->samples = src->dense_samples = 0;
    src->max[0] = src->max[1] = 0;
}

/* Empties a worker's view sums of class c into its members' records of
 * the view (dst: the view's records by texture). */
static void view_sums_merge(texres__view_accum *dst, class_accum *ca, const demand_class *c, const texres__curve_plan *plans)
{
    if (!ca->bsum)
        return;
    const texres__curve_plan *p = &plans[c->members[0]];
    bsum_fold(p, ca->bsum);
    for (int j = 0; j < c->count; j++)
        if (dst[c->members[j]].bsum)
            for (size_t i = 0; i < 4 * (size_t)p->bands; i++)
                dst[c->members[j]].bsum[i] += ca->bsum[i];
    memset(ca->bsum, 0, 4 * (size_t)p->bands * sizeof *ca->bsum);
}

/* Allocates the per-view records and accumulators of est (view_count views). */
static texres_result views_alloc(texres_estimate *est, size_t view_count)
{
    texres_context *ctx = est->ctx;
    size_t nt = est->scene->texture_count;
    est->view_count = view_count;
    est->views = texres__calloc(ctx, view_count + 1, sizeof *est->views);
    est->vacc = texres__calloc(ctx, view_count * nt + 1, sizeof *est->vacc);
    if (!est->views || !est->vacc)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory for %zu views", view_count);
    for (size_t v = 0; v < view_count; v++)
        for (size_t t = 0; t < nt; t++)
            if (est->plans[t].active &&
                !(est->vacc[v * nt + t].bsum = texres__calloc(ctx, 4 * (size_t)est->plans[t].bands, sizeof(uint64_t))))
                return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory for %zu views", view_count);
    return TEXRES_OK;
}

texres_result texres__estimate_reduction_create(texres_estimate *est, size_t view_count, bool lazy_demand)
{
    texres_context *ctx = est->ctx;
    texres_scene *scene = est->scene;
    size_t nt = scene->texture_count;
    est->acc = texres__calloc(ctx, nt + 1, sizeof *est->acc);
    est->plans = texres__calloc(ctx, nt + 1, sizeof *est->plans);
    est->results = texres__calloc(ctx, nt + 1, sizeof *est->results);
    if (!est->acc || !est->plans || !est->results)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory");
    make_plans(scene, &est->opts, est->plans);
    for (size_t t = 0; t < nt; t++) {
        if (est->opts.percentile < 100 && !(est->acc[t].hist = texres__calloc(ctx, 2 * TEXRES__HIST_BINS, sizeof(uint64_t))))
            return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory");
        if (est->plans[t].active && !lazy_demand &&
            !(est->acc[t].bandw = texres__calloc(ctx, texres__bandw_count(&est->plans[t]), sizeof(uint64_t))))
            return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory for the demand by tile");
    }
    return views_alloc(est, view_count);
}

void texres__reduction_free(texres_estimate *est)
{
    texres_context *ctx = est->ctx;
    size_t nt = est->scene ? est->scene->texture_count : 0;
    if (est->acc)
        for (size_t t = 0; t < nt; t++) {
            texres__free(ctx, est->acc[t].hist);
            texres__free(ctx, est->acc[t].bandw);
        }
    if (est->vacc)
        for (size_t i = 0; i < est->view_count * nt; i++)
            texres__free(ctx, est->vacc[i].bsum);
    texres__free(ctx, est->acc);
    texres__free(ctx, est->plans);
    texres__free(ctx, est->views);
    texres__free(ctx, est->vacc);
    texres__free(ctx, est->decided);
    texres__free(ctx, est->means);
    est->acc = NULL;
    est->plans = NULL;
    est->views = NULL;
    est->vacc = NULL;
    est->decided = NULL;
    est->means = NULL;
}

texres_result texres__estimate_finish(texres_estimate *est)
{
    texres_context *ctx = est->ctx;
    texres_scene *scene = est->scene;
    size_t nt = scene->texture_count;
    texres__accum *acc = est->acc;
    texres_result r = TEXRES_OK;
    uint64_t total_orig = 0, total_chosen = 0;
    est->stats.under_need = 0;
    for (size_t t = 0; t < nt; t++) {
        const texres__texture *tex = &scene->textures[t];
        texres_texture_result *res = &est->results[t];
        memset(res, 0, sizeof *res);
        res->id = (int)t;
        res->name = tex->name;
        res->source = tex->desc.source;
        res->kinds = texture_kinds(scene, (int)t);
        res->bias = kinds_bias(res->kinds, &est->opts);
        res->samples = acc[t].samples;
        res->specular_samples = acc[t].specular_samples;
        res->seen = acc[t].samples > 0;
        bool dense = acc[t].dense_samples > 0;
        if (dense) {
            res->density[0] = accum_density(&acc[t], 0, est->opts.percentile);
            res->density[1] = accum_density(&acc[t], 1, est->opts.percentile);
        }
        res->original[0] = tex->desc.width;
        res->original[1] = tex->desc.height;
        texres__demand demand = dense       ? TEXRES__DEMAND_MEASURED
                                : res->seen ? TEXRES__DEMAND_UNKNOWN
                                            : TEXRES__DEMAND_UNSEEN;
        texres__choose_size(&tex->desc, res->density, demand, res->bias, &est->opts, res->chosen);
        res->geometric[0] = res->chosen[0];
        res->geometric[1] = res->chosen[1];
        double gain = pow(2.0, res->bias) * est->opts.texel_scale;
        for (int a = 0; a < 2 && dense && res->original[a] > 0; a++)
            res->under_need |= res->density[a] * gain > res->original[a] * TEXRES__ROUND_SLACK;
        est->stats.under_need += res->under_need;
        res->predicted_mse = -1;
        res->bytes_original = texture_bytes(&tex->desc, tex->desc.width, tex->desc.height);
        res->bytes_chosen = texture_bytes(&tex->desc, res->chosen[0], res->chosen[1]);
    }
    est->result_count = nt;
    if (est->opts.size_mode != TEXRES_SIZE_GEOMETRIC) {
        if (est->view_count > 1 && !(est->means = texres__calloc(ctx, nt + 1, sizeof *est->means)))
            return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory");
        TEXRES__TRY(choose_content(est, est->plans, acc, est->pixels));
    }
    for (size_t t = 0; t < nt; t++) {
        total_orig += est->results[t].bytes_original;
        total_chosen += est->results[t].bytes_chosen;
    }
    est->stats.bytes_original = total_orig;
    est->stats.bytes_chosen = total_chosen;
    est->stats.views = (int)est->view_count;
    r = texres__views_finish(est);
fail:
    return r;
}

static void free_base_linear(texres_context *ctx, float **base_linear, size_t nt)
{
    for (size_t t = 0; base_linear && t < nt; t++)
        texres__free(ctx, base_linear[t]);
    texres__free(ctx, base_linear);
}

texres_result texres_estimate_run(texres_scene *scene, const texres_view *views, int view_count,
                                  const texres_estimate_options *opts, texres_estimate **out_est)
{
    if (!scene || !out_est)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    texres_context *ctx = scene->ctx;
    texres_view one = {0};
    if (!views || view_count <= 0) {
        views = &one;
        view_count = 1;
    }
    double t0 = texres__now_ms();
    texres_estimate *est = texres__calloc(ctx, 1, sizeof *est);
    if (!est)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory");
    est->ctx = ctx;
    est->scene = scene;
    texres__accum *acc = NULL;
    texres__view_accum *vacc = NULL;
    size_t nacc = 0;                   /* workers * stride */
    texres__sample_block *kept = NULL;
    float *pose = NULL;                /* per instance, for timed views */
    int workers = texres_context_threads(ctx);
    mat_groups *groups = NULL;
    light_material *light = NULL;                /* per material */
    float **base_linear = NULL;                  /* per texture: light_setup's */
    uint8_t *shade = NULL;                       /* per material: its samples' shading frame wanted */
    demand_class *classes = NULL;
    class_accum *cacc = NULL;          /* per worker and class */
    size_t ncacc = 0;                  /* workers * class stride */
    void *backend_state = NULL;
    const texres__prepass_backend *backend = &texres__prepass_raytrace;
    texres_result r = texres__estimate_options_resolve(ctx, opts, &est->opts);
    if (r == TEXRES_OK)
        r = texres__estimate_cache_set(est);
    if (r != TEXRES_OK)
        goto fail;
#ifdef TEXRES_HAVE_RASTER
    if (est->opts.method == TEXRES_METHOD_RASTER)
        backend = &texres__prepass_raster;
#endif
    if ((size_t)est->opts.levels_texture > scene->texture_count) {
        r = texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "estimate: no texture %d (the scene has %zu)",
                          est->opts.levels_texture - 1, scene->texture_count);
        goto fail;
    }
    if (view_count > TEXRES_MAX_VIEWS) {
        r = texres__error(ctx, TEXRES_ERROR_LIMIT, "estimate: %d views, more than %d", view_count, TEXRES_MAX_VIEWS);
        goto fail;
    }
    TEXRES__TRY(texres__estimate_reduction_create(est, (size_t)view_count, true));

    size_t nt = scene->texture_count;
    const texres__curve_plan *plans = est->plans;
    /* accumulators: one set per worker, then merged into est->acc */
    size_t stride = TEXRES__WORKER_STRIDE(nt, texres__accum);
    if (stride < TEXRES__WORKER_STRIDE(nt, texres__view_accum))
        stride = TEXRES__WORKER_STRIDE(nt, texres__view_accum);
    nacc = (size_t)workers * stride;
    acc = texres__calloc(ctx, nacc, sizeof *acc);
    vacc = texres__calloc(ctx, nacc, sizeof *vacc);
    if (est->opts.keep_levels)
        kept = texres__calloc(ctx, (size_t)workers, sizeof *kept);
    groups = texres__calloc(ctx, scene->material_count + 1, sizeof *groups);
    classes = texres__calloc(ctx, nt + scene->material_count * TEXRES_MAX_SLOTS + 1, sizeof *classes);
    if (!acc || !vacc || !groups || !classes || (est->opts.keep_levels && !kept)) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory");
        goto fail;
    }
    build_groups(scene, groups);
    light = texres__calloc(ctx, scene->material_count + 1, sizeof *light);
    shade = texres__calloc(ctx, scene->material_count + 1, 1);
    base_linear = texres__calloc(ctx, nt + 1, sizeof *base_linear);
    if (!light || !shade || !base_linear) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory");
        goto fail;
    }
    bool shade_any = false;
    double t_light = texres__now_ms();
    TEXRES__TRY(light_setup(est, groups, light, shade, base_linear, &shade_any));
    t_light = texres__now_ms() - t_light; /* the analysis's, not the pre-pass's */
    size_t nclass = link_groups(scene, plans, groups, classes);
    size_t class_stride = TEXRES__WORKER_STRIDE(nclass, class_accum);
    ncacc = (size_t)workers * class_stride;
    if (!(cacc = texres__calloc(ctx, ncacc, sizeof *cacc))) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory");
        goto fail;
    }
    for (int w = 0; w < workers; w++) {
        for (size_t t = 0; t < nt && est->opts.percentile < 100; t++)
            if (!(acc[(size_t)w * stride + t].hist = worker_calloc(ctx, 2 * TEXRES__HIST_BINS)))
                goto oom_tiles;
        for (size_t c = 0; c < nclass; c++) {
            const texres__curve_plan *p = &plans[classes[c].members[0]];
            if (p->active && !(cacc[(size_t)w * class_stride + c].bsum = worker_calloc(ctx, 4 * (size_t)p->bands)))
                goto oom_tiles;
        }
    }

    double t_build = texres__now_ms();
    r = backend->create(scene, &backend_state);
    if (r != TEXRES_OK)
        goto fail;
    t_build = texres__now_ms() - t_build;
    texres__prepass_options po = {.max_layers = est->opts.max_layers,
                                  .tile_size = est->opts.tile_size,
                                  .specular_depth = est->opts.specular_depth < 0 ? 0 : est->opts.specular_depth,
                                  .mirror_roughness = est->opts.mirror_roughness,
                                  .glossy_roughness = est->opts.glossy_roughness,
                                  .raster_mirrors = est->opts.raster_mirrors,
                                  .cache_dir = est->cache, /* masks share the folder */
                                  .shade = shade_any ? shade : NULL};
    texres__prepass_stats ps = {0};
    texres__view_setup first_view = {0};
    reducer rd = {.scene = scene, .groups = groups, .plans = plans, .profile = est->opts.renderer,
                  .filter = est->opts.filter, .stride = stride, .acc = acc, .vacc = vacc,
                  .class_stride = class_stride, .cacc = cacc};
    rd.light = light;
    rd.light_content = est->pre_content;
    double pixels = 0; /* final pixels over all views */
    texres__sample_sink sink = {.emit = reduce_sample, .user = &rd};
    bool posed = false; /* instances away from their rest transforms */
    for (int v = 0; v < view_count; v++) {
        texres__view_setup vs;
        r = texres__view_resolve(scene, &views[v], est->opts.prepass_scale, &vs);
        if (r != TEXRES_OK)
            goto fail;
        /* animated meshes: placed at the view's time (docs/estimate.md) */
        if (views[v].timed && scene->anim_channel_count) {
            if (!pose && !(pose = texres__calloc(ctx, 16 * scene->instance_count + 1, sizeof(float)))) {
                r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory");
                goto fail;
            }
            bool moves = texres__anim_instances(scene, views[v].time, pose);
            if (moves && !backend->pose) {
                r = texres__error(ctx, TEXRES_ERROR_UNSUPPORTED,
                                  "estimate: the %s pre-pass cannot place animated meshes (use --method raytrace)",
                                  backend->name);
                goto fail;
            }
            if (moves || posed)
                TEXRES__TRY(backend->pose(backend_state, moves ? pose : NULL));
            posed = moves;
        } else if (posed) {
            TEXRES__TRY(backend->pose(backend_state, NULL));
            posed = false;
        }
        if (v == 0)
            first_view = vs;
        pixels += (double)vs.render_width * (double)vs.render_height;
        rd.kept = v == 0 ? kept : NULL; /* levels: the first view only */
        r = backend->run(backend_state, &vs, &po, &sink, &ps);
        if (r != TEXRES_OK)
            goto fail;
        texres__view_record *rec = &est->views[v];
        rec->camera = views[v].kind == TEXRES_VIEW_CAMERA                            ? views[v].camera
                      : views[v].kind == TEXRES_VIEW_AUTO && scene->camera_count > 0 ? 0
                                                                                     : -1;
        rec->eye[0] = vs.position.x, rec->eye[1] = vs.position.y, rec->eye[2] = vs.position.z;
        rec->forward[0] = vs.forward.x, rec->forward[1] = vs.forward.y, rec->forward[2] = vs.forward.z;
        rec->yfov = vs.yfov;
        rec->timed = views[v].timed != 0;
        rec->time = views[v].time;
        rec->render_width = vs.render_width;
        rec->render_height = vs.render_height;
        rec->prepass_width = vs.prepass_width;
        rec->prepass_height = vs.prepass_height;
        for (int w = 0; w < workers; w++)
            for (size_t t = 0; t < nt; t++)
                view_merge(&est->vacc[(size_t)v * nt + t], &vacc[(size_t)w * stride + t]);
        for (int w = 0; w < workers; w++)
            for (size_t c = 0; c < nclass; c++)
                view_sums_merge(&est->vacc[(size_t)v * nt], &cacc[(size_t)w * class_stride + c], &classes[c], plans);
    }
    for (int w = 0; w < workers; w++)
        for (size_t t = 0; t < nt; t++)
            accum_merge(&est->acc[t], &acc[(size_t)w * stride + t]);
    for (int w = 0; w < workers; w++)
        for (size_t ci = 0; ci < nclass; ci++) {
            const demand_class *c = &classes[ci];
            uint64_t **src = &cacc[(size_t)w * class_stride + ci].bw;
            if (!*src)
                continue;
            size_t n = texres__bandw_count(&plans[c->members[0]]);
            demand_fold(&plans[c->members[0]], *src);
            for (int j = 0; j < c->count; j++) {
                uint64_t **dst = &est->acc[c->members[j]].bandw;
                if (*dst) {
                    for (size_t k = 0; k < n; k++)
                        (*dst)[k] += (*src)[k];
                } else if (j == c->count - 1) { /* the last needs no copy: the worker's words become the sum */
                    *dst = *src;
                    *src = NULL;
                } else if ((*dst = texres__alloc(ctx, n * sizeof **dst))) {
                    memcpy(*dst, *src, n * sizeof **dst);
                } else {
                    goto oom_tiles;
                }
            }
            texres__free(ctx, *src);
            *src = NULL;
        }
    /* a texture seen without demand by tile has all-zero tiles (those no
     * sample saw stay NULL: nothing reads them but the merge state, which
     * writes zeros) */
    for (size_t t = 0; t < nt; t++)
        if (plans[t].active && !est->acc[t].bandw && est->acc[t].dense_samples > 0 &&
            !(est->acc[t].bandw = texres__calloc(ctx, texres__bandw_count(&plans[t]), sizeof(uint64_t)))) {
            r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory for the demand by tile");
            goto fail;
        }
    est->pixels = pixels;
    double t_prepass_end = texres__now_ms();

    texres_estimate_stats *st = &est->stats;
    st->primary_rays = ps.primary_rays;
    st->rays = ps.rays;
    st->hits = ps.hits;
    st->specular_rays = ps.specular_rays;
    st->masks = ps.masks_decoded + ps.masks_cached;
    st->masks_cached = ps.masks_cached;
    TEXRES__TRY(texres__estimate_finish(est));

    if (est->opts.keep_levels) {
        size_t npix = (size_t)first_view.prepass_width * (size_t)first_view.prepass_height;
        est->levels = texres__calloc(ctx, npix + 1, sizeof(float));
        if (!est->levels) {
            r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory");
            goto fail;
        }
        compute_levels(est, groups, kept, workers, npix);
    }

    st->view_camera = est->views[0].camera;
    st->view_eye[0] = first_view.position.x, st->view_eye[1] = first_view.position.y;
    st->view_eye[2] = first_view.position.z;
    st->view_forward[0] = first_view.forward.x, st->view_forward[1] = first_view.forward.y;
    st->view_forward[2] = first_view.forward.z;
    st->view_yfov = first_view.yfov;
    st->view_xmag = first_view.xmag;
    st->view_ymag = first_view.ymag;
    st->render_width = first_view.render_width;
    st->render_height = first_view.render_height;
    st->prepass_width = first_view.prepass_width;
    st->prepass_height = first_view.prepass_height;
    st->method = est->opts.method;
    snprintf(st->device, sizeof st->device, "%s", ps.device);
    st->filter = est->opts.filter;
    st->options = est->opts;
    double t_end = texres__now_ms();
    st->build_ms = t_build;
    /* the per-sample reduction runs inside the pre-pass (the sink) */
    st->prepass_ms = t_prepass_end - t0 - t_light;
    st->estimate_ms = t_end - t_prepass_end;

    backend->release(backend_state);
    free_reduction(ctx, acc, nacc, kept, workers);
    free_classes(ctx, cacc, ncacc);
    texres__free(ctx, vacc);
    texres__free(ctx, groups);
    texres__free(ctx, light);
    texres__free(ctx, shade);
    free_base_linear(ctx, base_linear, scene->texture_count);
    texres__free(ctx, classes);
    texres__free(ctx, pose);
    *out_est = est;
    return TEXRES_OK;

oom_tiles:
    r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory for the demand by tile");

fail:
    if (backend_state)
        backend->release(backend_state);
    free_reduction(ctx, acc, nacc, kept, workers);
    free_classes(ctx, cacc, ncacc);
    texres__free(ctx, vacc);
    texres__free(ctx, groups);
    texres__free(ctx, light);
    texres__free(ctx, shade);
    free_base_linear(ctx, base_linear, scene->texture_count);
    texres__free(ctx, classes);
    texres__free(ctx, pose);
    texres_estimate_release(est);
    return r;
}

void texres_estimate_release(texres_estimate *est)
{
    if (!est)
        return;
    texres_context *ctx = est->ctx;
    texres__reduction_free(est);
    if (est->pre_content)
        for (size_t t = 0; t < est->scene->texture_count; t++)
            texres__content_free(ctx, &est->pre_content[t]);
    texres__free(ctx, est->pre_content);
    texres__free(ctx, est->pre_keys);
    texres__free(ctx, est->pre_tried);
    texres__free(ctx, est->uv_digests);
    texres__products_release(ctx, est->pre_products);
    texres__free(ctx, est->results);
    texres__free(ctx, est->levels);
    texres__free(ctx, est->curves);
    texres__free(ctx, est->cache);
    texres__free(ctx, est);
}

int texres_estimate_texture_count(const texres_estimate *est) { return est ? (int)est->result_count : 0; }

texres_result texres_estimate_get(const texres_estimate *est, int id, texres_texture_result *out)
{
    if (!est || !out || id < 0 || (size_t)id >= est->result_count)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    *out = est->results[id];
    return TEXRES_OK;
}

void texres_estimate_get_stats(const texres_estimate *est, texres_estimate_stats *out)
{
    if (!est || !out)
        return;
    *out = est->stats;
}

texres_result texres_estimate_predict(const texres_estimate *est, int id, int width, int height, double *out_mse)
{
    if (!est || !out_mse || id < 0 || (size_t)id >= est->result_count || width < 1 || height < 1)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    const texres__curve *c = est->curves ? &est->curves[id] : NULL;
    if (!c || !c->valid)
        return texres__error(est->ctx, TEXRES_ERROR_UNSUPPORTED, "predict: texture %d was not analyzed", id);
    /* the size's level, fractional between two mip levels */
    const int want[2] = {width, height};
    double f[2];
    for (int a = 0; a < 2; a++)
        f[a] = want[a] >= c->ref[a] ? 0 : fmin(log2((double)c->ref[a] / want[a]), c->bands);
    *out_mse = texres__curve_error(c, f[0], f[1]);
    return TEXRES_OK;
}

texres_result texres_estimate_get_levels(const texres_estimate *est, float *out, size_t count)
{
    if (!est || !out)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    if (!est->levels)
        return texres__error(est->ctx, TEXRES_ERROR_INVALID_ARGUMENT, "levels: the estimate ran without keep_levels");
    size_t n = (size_t)est->stats.prepass_width * (size_t)est->stats.prepass_height;
    if (count < n)
        return texres__error(est->ctx, TEXRES_ERROR_INVALID_ARGUMENT, "levels: buffer of %zu floats, need %zu", count,
                             n);
    memcpy(out, est->levels, n * sizeof(float));
    return TEXRES_OK;
}
