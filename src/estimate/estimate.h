/* Private estimate stage: per-sample texel demand (docs/estimate.md), the
 * per-texture reduction (maximum or weighted percentile), and the choice of
 * a size (bias, texel scale, clamping, rounding). The pure functions here
 * are what the tests check against closed-form answers. */
#ifndef TEXRES_ESTIMATE_H
#define TEXRES_ESTIMATE_H

#include "../prepass/prepass.h"
#include "content.h"

#include <math.h>

/* Demand above this (texels per UV unit) is treated as this: it only comes
 * from UV derivatives that vanish, and no texture is that large. */
#define TEXRES__DENSITY_CAP 16777216.0

/* Histogram of log2(density) for percentiles: 64 bins an octave (1.1%
 * steps) from 2^-8 to 2^24. */
#define TEXRES__HIST_PER_OCTAVE 64
#define TEXRES__HIST_MIN_LOG2 (-8)
#define TEXRES__HIST_BINS (32 * TEXRES__HIST_PER_OCTAVE)

/* A density this little above a candidate size still takes it, so float
 * noise on an exact answer does not double the memory. */
#define TEXRES__ROUND_SLACK 1.005

/* Weights are summed as integers of 1/256 pixel, so the sums, and the
 * percentiles read from them, do not depend on the order samples arrive in
 * from the workers. */
#define TEXRES__WEIGHT_QUANTUM 256.0

typedef struct texres__accum {
    uint64_t samples;             /* samples that see the texture */
    uint64_t specular_samples;    /* of them, through mirrors or glass */
    uint64_t dense_samples;       /* of them, with a usable density */
    uint64_t weight;              /* final pixels of the dense samples, in quanta */
    double max[2];
    uint64_t *hist;               /* 2 * TEXRES__HIST_BINS weights in quanta, or NULL */
    /* Where the demand falls (content-aware sizing), or NULL: per axis,
     * band k, variant and tile, the final pixels (quanta) that lose band k
     * when the texture is served coarser than level k, split by how they
     * see it (texres__band_share): variant 0 as stored, variant 1 as a pixel
     * of one level-k texel shows it. [tile][axis][band][variant]
     * (texres__bandw_index): a sample adds to one tile's words. */
    uint64_t *bandw;
} texres__accum;

/* Per texture, what its demand and error curve are measured against. */
typedef struct texres__curve_plan {
    bool active;                  /* demand is gathered for it */
    int ref[2];                   /* level 0: the original, or the procedural reference size */
    int tiles[2], bands;          /* texres__content_layout(ref) */
    double gain;                  /* 2^bias * texel_scale: need = density * gain */
} texres__curve_plan;

static inline size_t texres__bandw_count(const texres__curve_plan *p)
{
    return 4 * (size_t)p->bands * (size_t)p->tiles[0] * (size_t)p->tiles[1];
}

/* Word of tile (tile index tv * tiles[0] + tu), axis a, band k, variant var. */
static inline size_t texres__bandw_index(const texres__curve_plan *p, size_t tile, int a, int k, int var)
{
    return tile * 4 * (size_t)p->bands + ((size_t)a * (size_t)p->bands + (size_t)k) * 2 + (size_t)var;
}

/* A texture's predicted MSE of the final picture when served at level l
 * along each axis: e[0][lu] + e[1][lv] (bands along u and v add, being
 * nearly orthogonal), plus dc[max(lu, lv)], the square of the mean's shift
 * under the point profile (texres__content's bias), plus round[max(lu,
 * lv)], what rounding the picture to 8 bits adds to the MSE of so small a
 * change (texres__level_sums). e[a][0] = dc[0] = round[0] = 0. */
typedef struct texres__curve {
    bool valid;
    int bands;
    int ref[2];                   /* level 0 */
    double e[2][TEXRES__CONTENT_MAX_BANDS + 1];
    double dc[TEXRES__CONTENT_MAX_BANDS + 1];
    double round[TEXRES__CONTENT_MAX_BANDS + 1];
} texres__curve;

/* v at fractional level f in [0, n]: linear between the two whole levels
 * (a band's loss taken as spread evenly over its octave). */
static inline double texres__level_lerp(const double *v, int n, double f)
{
    int l = (int)f;
    return l >= n ? v[n] : v[l] + (f - l) * (v[l + 1] - v[l]);
}

/* The curve's error at fractional levels fu, fv (in [0, bands]). */
static inline double texres__curve_error(const texres__curve *c, double fu, double fv)
{
    double f = fu > fv ? fu : fv;
    return texres__level_lerp(c->e[0], c->bands, fu) + texres__level_lerp(c->e[1], c->bands, fv) +
           texres__level_lerp(c->dc, c->bands, f) + texres__level_lerp(c->round, c->bands, f);
}

/* Whether a renderer of this profile thresholds a MASK material's alpha at
 * its cutoff, as glTF says (rasterizers: mipmap), or takes the alpha as
 * stochastic coverage, as a blend (path tracers: point; pbrt-v4, and Cycles
 * through Blender 3.4's glTF importer, which sets only EEVEE's alpha clip). */
static inline bool texres__mask_thresholded(texres_renderer_profile renderer)
{
    return renderer == TEXRES_RENDERER_MIPMAP;
}

/* Weight of each RGBA channel of a texture's bands in the shaded pixel's
 * MSE: the sum over its kinds of sensitivity x the kind's channel share
 * (alpha of a base colour counts where masked or blended). content (per
 * texture, may be NULL; entries with no d are skipped) gives the means of
 * the other maps of its materials: a normal map weighs by its material's
 * roughness, a metallic channel by the base colour under it. */
void texres__channel_weights(const texres_scene *scene, const texres__content *content, int texture,
                             const texres_estimate_options *o, float out[4]);
/* Whether every use of a texture is of a kind no sensitivity weighs
 * (occlusion and thickness by default: texres__channel_weights gives it
 * zero whatever its content), so that its error is 0 at any size and it
 * needs no analysis. Base colour, metallic-roughness and transmission maps
 * never are: their alpha, diffuse-colour pass and products weigh them
 * apart from their kind's sensitivity. */
bool texres__weightless(const texres_scene *scene, int texture, const texres_estimate_options *o);
/* A normal-mapped material under delta lights (error.c): *out_weight is
 * the light term's gain, *out_s_env the normal map's sensitivity under
 * environment light (the table's, by the material's mean roughness), which
 * the term is weighed against. false when the scene has no delta light or
 * the normal sensitivity is 0. content may be NULL. */
bool texres__light_material(const texres_scene *scene, const texres__content *content, int material,
                            const texres_estimate_options *o, float *out_weight, float *out_s_env);
/* A surface as delta lights shade it: GGX alpha, the Fresnel reflectance at
 * normal incidence and the diffuse colour (linear, mean over RGB), from the
 * material's factors times its maps' values: mr (RGBA / 255 as read; NULL:
 * none) and base_linear, the base colour map's mean over RGB decoded to
 * linear (1: none). */
typedef struct texres__light_surface {
    float alpha, f0, diffuse;
} texres__light_surface;
void texres__light_surface_make(const texres_material_desc *d, const float *mr, float base_linear,
                                texres__light_surface *out);
/* The extra sensitivity of a normal map at a surface point p with unit
 * normal n seen from unit direction wo, from the scene's delta lights (no
 * shadows), times weight; 0 where none lights it. */
double texres__light_sensitivity(const texres_scene *scene, const texres__light_surface *ls, double weight,
                                 const float p[3], const float n[3], const float wo[3]);

/* texres__content's lobe_share and roughness_lobe for a texture: a normal
 * map's, and a metallic-roughness map's under delta lights, under the point
 * profile, else 0. */
void texres__lobe_share(const texres_scene *scene, const texres__content *content, int texture,
                        texres_renderer_profile profile, float *out_normal, float *out_roughness);

/* texres__content's depth_gain, depth_need and depth_levels for a texture of kinds
 * (texres_texture_result's: a bit per kind it is read as), whose plan is p
 * and whose demand has the densities density (texres_texture_result's:
 * texels per UV unit along u and v; the need is density times p's gain). */
void texres__depth_gain(uint32_t kinds, texres_renderer_profile profile, const texres__curve_plan *p,
                        const double density[2], float *out_gain, float out_need[2], float *out_levels);

/* The curve from each band's weighted detail, band[a][k][var] in weight
 * quanta (texres__level_totals' band), over pixels final pixels. */
void texres__curve_from_bands(const texres__curve_plan *plan, const double band[2][TEXRES__CONTENT_MAX_BANDS][2],
                              double pixels, texres__curve *out);
/* The final pixels (quanta) of a tile's demand words w ([axis][band][variant],
 * one tile's, or a view's summed over the tiles) that see the texture at
 * all, as the mean's shift costs them: the coarsest band's weight, which
 * every sample finer than the whole texture adds to, the larger axis's. */
static inline uint64_t texres__seen_weight(const texres__curve_plan *p, const uint64_t *w)
{
    uint64_t q = 0;
    for (int a = 0; p->bands > 0 && a < 2; a++) {
        const uint64_t *b = w + ((size_t)a * (size_t)p->bands + (size_t)p->bands - 1) * 2;
        q = b[0] + b[1] > q ? b[0] + b[1] : q;
    }
    return q;
}

/* A texture's demand (bandw) against its content, summed over the tiles
 * in weight quanta (texres__level_sums). band[a][k][var]: band k of axis a,
 * variant var (0 magnified, 1 seen), each tile's band weight times its
 * detail weighed by channel (wt); count: those weights. Per level l (l =
 * 1..bands; [0] = 0), with each tile's texres__seen_weight: dc, under the
 * point profile, the mean's shift of level l (texres__content's bias)
 * against level 0, squared and weighed by channel, plus the diffuse
 * colour's shift (its product) squared and weighed as the diffuse-colour
 * pass is, plus the lobes (lobe_share times the normal detail of bands
 * 0..l-1 weighed by wt, roughness_lobe times their roughness); round, what
 * rounding the final picture to 8 bits adds to its MSE (error.c,
 * rounding_excess) for the tile's mean error per pixel, its bands below l
 * along both axes plus its dc terms. seen: the tiles' seen weights. */
typedef struct texres__level_totals {
    double band[2][TEXRES__CONTENT_MAX_BANDS][2], count[2][TEXRES__CONTENT_MAX_BANDS][2];
    double dc[TEXRES__CONTENT_MAX_BANDS + 1], round[TEXRES__CONTENT_MAX_BANDS + 1];
    double seen;
} texres__level_totals;
void texres__level_sums(const texres__curve_plan *plan, const uint64_t *bandw, const texres__content *c,
                        const float wt[4], texres_renderer_profile profile, texres__level_totals *out);
/* The maps that multiply (product.c): the distinct products of a scene's
 * materials (each a base colour map and a metallic or transmission map),
 * planned from the textures in has (per texture: it is, or is to be,
 * analyzed); *out is released with texres__products_release. */
typedef struct texres__products texres__products;
texres_result texres__products_plan(const texres_scene *scene, const bool *has, texres__products **out);
int texres__products_count(const texres__products *p);
/* Product i's maps per side (base colour, metallic, transmission; -1: none). */
void texres__products_maps(const texres__products *p, int i, int out[3]);
/* What measuring product i holds in memory. */
void texres__products_budget(const texres__products *p, int i, const texres_scene *scene,
                             const texres__curve_plan *plans, texres__budget_item *out);
/* Measures product i: from the cache under its maps' content keys (per
 * side; 0: not cached), or from px (per side its map decoded, or empty:
 * decoded here); frees px. The result, and the error where it failed,
 * stay in p (thread-safe across distinct i). */
void texres__products_measure(texres__products *p, int i, const texres_scene *scene, const texres__curve_plan *plans,
                              const char *cache, const uint64_t key[3], texres__pixels px[3]);
void texres__products_release(texres_context *ctx, texres__products *p);
/* Whether product i is measured (texres__products_measure, or adopted). */
bool texres__products_measured(const texres__products *p, int i);
/* Takes over from `from` the measures of the products p also plans. */
void texres__products_adopt(texres__products *p, texres__products *from);
/* Under the point profile, each analyzed texture's product shifts
 * (texres__content's product) from the maps its materials multiply it
 * with into their diffuse colour, from the products measured with the
 * analysis (measured; one that is not, or whose maps were not all
 * analyzed, is left out); share (per texture) how much of its shift the
 * diffuse-colour pass shows (texres__content's product_share). A product
 * whose measure failed is left out with a warning; only running out of
 * memory fails. */
texres_result texres__product_shifts(texres_estimate *est, const texres__curve_plan *plans, const float *share,
                                     texres__content *content, texres__products *measured);
/* Fills curve from the level totals of the demand (merged) against the
 * content (texres__level_sums): the sum over tiles and bands below l of
 * weight x detail, per final pixel of all views (pixels); and the totals'
 * DC terms and 8-bit rounding. */
void texres__curve_make(const texres__curve_plan *plan, const texres__level_totals *t, double pixels,
                        texres__curve *out);

/* How a sample needing level n (fractional, per axis) sees band k when it
 * is lost, x = k + 1 - n (band k holds the detail between level k and k+1):
 * variant 0, the share of the band's stored energy, is 0 up to x = 1, x - 1
 * up to x = 2, then 1; variant 1, the share of its energy as a one-texel
 * pixel shows it, is 2 - x between 1 and 2 (1 - variant 0), 0 from x = 2,
 * and below x = 1 the profile's. A pixel needing level n = k (one level-k
 * texel, x = 1) sees the band through its own footprint (box x bilinear:
 * the "seen" energy); one needing a level finer than k - 1 (x >= 2) sees it
 * magnified, linear between. Finer than the pixel (x < 1), both profiles
 * keep what the pixel filter does not average out, p(x) = min(1,
 * TEXRES__POINT_FILTER_GAIN * exp2(2 (x - 1))). Point sampling reads every
 * level, so that is its share (nothing from x = -TEXRES__POINT_TAIL_LEVELS).
 * A mip-mapped lookup reads the level its footprint asks for, g levels
 * finer where an anisotropic lookup takes taps at a finer level (g in [0,
 * 1): estimate.c's aniso_lod_gain) and trilinearly: the finest band it
 * reads is weighed by its trilinear weight, min(1, x + g) from x = -g, so
 * its share is min(1, x + g) p(x). (Fitted with bench/calibrate.c: that
 * weight taken linearly, as the trilinear blend weighs amplitudes, keeps the
 * sensitivities that cuts one and two levels below the geometric size gave
 * and makes a cut to the geometric size itself agree with them; squared, or
 * with texres render's box filter gain 1 for p, the shape fits as well but
 * every sensitivity is 1.2-1.5x higher.) The reduction's demand_add
 * (estimate.c) applies it per sample, texture and band.
 * texres__band_first: the first band such a sample can lose any of (bands
 * below it are all zero). */
/* Point sampling under a pixel filter (Cycles: no mip maps, a Blackman-Harris
 * filter 1.5 pixels wide, whose equivalent width is about 0.75 pixel):
 * detail finer than the pixel is only averaged by the filter, so a band
 * whose texels are s pixels wide keeps about (s / 0.75)^2 of its energy (the
 * variance of a mean over the filter's texels), s = 2^(x - 1). */
#define TEXRES__POINT_FILTER_GAIN (1 / (0.75 * 0.75))
/* Bands finer than this many levels below the pixel are taken as gone
 * (under the point profile they keep less than 0.2% of their energy). */
#define TEXRES__POINT_TAIL_LEVELS 4

static inline int texres__band_first(texres_renderer_profile profile, double n)
{
    /* the share is zero while k + 1 - n <= -tail (mip-mapped: -g > -1) */
    double tail = profile == TEXRES_RENDERER_POINT ? TEXRES__POINT_TAIL_LEVELS : 1;
    double k = floor(n - 1 - tail) + 1;
    return k < 0 ? 0 : k > TEXRES__CONTENT_MAX_BANDS ? TEXRES__CONTENT_MAX_BANDS : (int)k;
}

/* A texture's sides at `level` steps of 1 / steps octave below ref (steps
 * 1 or 2): ref >> l at a whole level l; between two (steps 2, an odd level),
 * the finer side times 1/sqrt(2), in multiples of 4 from 8 texels up (the
 * block size of GPU texture compression). Never under 1. */
static inline int texres__step_side(int ref, int level, int steps)
{
    int s = ref >> (level / steps);
    if (steps == 2 && (level & 1)) {
        double v = s * 0.70710678118654752;
        s = v >= 8 ? 4 * (int)lround(v / 4) : (int)lround(v);
    }
    return s > 0 ? s : 1;
}

/* Item of the content-aware choice: a texture with a curve, the coarsest
 * level it may take, its bytes per texel; out: the chosen level. Levels
 * are in steps of 1 / steps octave (texres__step_side), of both axes at once: a renderer's mip maps halve both, so a texture
 * cut along one axis only is blurred along the other at every coarser
 * level it reads (docs/estimate.md). */
typedef struct texres__choice {
    const texres__curve *curve;   /* NULL: fixed at `level` (bytes count, no error) */
    int ref[2];
    int max_level;
    int bytes_per_texel;
    int level;                    /* in: start; out: chosen */
    bool blocked;                 /* scratch: its next step overshot the target */
} texres__choice;

/* The knapsack over the curves (greedy on error per byte saved, one level
 * at a time): TARGET_MSE takes the least bytes whose total error is at most
 * target; BUDGET the least error within budget (false: the budget cannot be
 * met even at the coarsest levels; they are taken). Deterministic: ties go
 * to the lower index. */
bool texres__choose_levels(texres__choice *items, size_t n, int steps, texres_size_mode mode, double target,
                           uint64_t budget);


/* One view's own share of the reduction, per texture (views.c): enough for
 * the sizes that view alone gives, and cheap for many views: no tile data,
 * only the band weights summed over tiles. */
typedef struct texres__view_accum {
    uint64_t samples, dense_samples;
    double max[2];
    uint64_t *bsum;               /* 4 * bands: [axis][band][variant], summed over tiles; NULL when not planned */
} texres__view_accum;

/* A view as the report names it, with its own result. */
typedef struct texres__view_record {
    int camera;                   /* scene camera, or -1 */
    int timed;                    /* the view's time placed animated meshes */
    double time;
    float eye[3], forward[3], yfov;
    int render_width, render_height, prepass_width, prepass_height;
    uint64_t bytes_chosen;        /* the sizes this view alone gives (sizing mode of the estimate) */
    uint64_t bytes_geometric;     /* ... under the geometric rule */
} texres__view_record;

/* Per texture, the mean detail of each band over the tiles, weighted by
 * where all views' demand falls: [axis][band][variant] (views.c). */
typedef struct texres__band_means {
    bool valid;
    double d[2][TEXRES__CONTENT_MAX_BANDS][2];
    double dc[TEXRES__CONTENT_MAX_BANDS + 1];    /* texres__level_totals' per unit of seen weight */
    double round[TEXRES__CONTENT_MAX_BANDS + 1]; /* the same */
} texres__band_means;

struct texres_estimate {
    texres_context *ctx;
    texres_scene *scene;
    texres_estimate_options opts; /* resolved */
    texres_estimate_stats stats;
    texres_texture_result *results;
    size_t result_count;
    float *levels;                /* first view, prepass_width*prepass_height */
    texres__curve *curves;        /* per texture, or NULL (geometric sizing) */
    /* The reduction itself, kept for the report and the merge: integer sums
     * and maxima, so reductions of parts add up to the whole exactly. */
    texres__accum *acc;           /* per texture, merged over workers and views */
    texres__curve_plan *plans;    /* per texture */
    double pixels;                /* final pixels over all views */
    size_t view_count;
    texres__view_record *views;   /* per view */
    texres__view_accum *vacc;     /* [view * texture_count + texture] */
    int *decided;                 /* per texture: the view whose own demand is the largest, -1 unseen */
    texres__band_means *means;    /* per texture (content-aware sizing), or NULL */
    char *cache;                  /* the disk cache folder of the run (owned; NULL: none) */
    /* Where delta lights shade normal-mapped materials (light_setup): the
     * content of the maps their surfaces need, analyzed before the pre-pass,
     * its keys, and which textures were tried; choose_content takes them
     * over. NULL otherwise. */
    texres__content *pre_content;
    uint64_t *pre_keys;
    bool *pre_tried;
    texres__products *pre_products; /* the maps that multiply among them, measured there */
    uint64_t *uv_digests;           /* per texture, texres__cover_digests (made by the first analysis) */
};

/* The disk cache folder the options name (--cache, else the XDG cache
 * folder), in buf or the options' string; NULL with no_cache or no home. */
const char *texres__cache_folder(const texres_estimate_options *o, char *buf, size_t n);
/* Sets est->cache from est->opts (resolved): a copy, so that the report
 * written later does not depend on the caller's string. */
texres_result texres__estimate_cache_set(texres_estimate *est);

/* Sizes, memory and predicted MSE from est->acc, est->plans and est->pixels
 * (texres_estimate_run after its pre-pass, the merge after adding reports
 * up): the geometric sizes, the content-aware choice, then each view's own
 * sizes (views.c). */
texres_result texres__estimate_finish(texres_estimate *est);

/* Allocates est's results and reduction (zeroed accumulators, plans from
 * est->opts, view_count view records); est->opts must be resolved.
 * lazy_demand: leave every acc[t].bandw NULL for the caller to fill (the
 * pre-pass makes only those of the textures its workers saw). */
texres_result texres__estimate_reduction_create(texres_estimate *est, size_t view_count, bool lazy_demand);

/* Frees the reduction of an estimate (acc, plans, views). */
void texres__reduction_free(texres_estimate *est);

/* Fills m from the level totals of the all-view band weights against the
 * content, the same as texres__curve_make's (views.c). */
void texres__band_means_make(const texres__curve_plan *plan, const texres__level_totals *t, texres__band_means *out);

/* Every view's own sizes and memory, and the view that decided each
 * texture (views.c); after the all-view sizes are chosen. */
texres_result texres__views_finish(texres_estimate *est);

/* Bytes a texture of desc takes at w x h (4 channels). */
static inline uint64_t texres__texture_bytes(const texres_texture_desc *d, int w, int h)
{
    return (uint64_t)w * (uint64_t)h * 4u * (uint64_t)(d->bytes_per_channel ? d->bytes_per_channel : 1);
}

/* Fills every zero field with its default and clamps the rest. */
texres_result texres__estimate_options_resolve(texres_context *ctx, const texres_estimate_options *in,
                                               texres_estimate_options *out);

/* Texels per UV unit needed along u and v by one sample with UV Jacobian
 * jac = (du/dx, du/dy, dv/dx, dv/dy) per final pixel, after the slot's
 * 2x2 UV transform `linear` (row-major). ref = the texture's reference size
 * (isotropic only; 1,1 when unknown). false when the Jacobian is unusable. */
bool texres__sample_density(const float jac[4], const float linear[4], texres_filter filter, const double ref[2],
                            double out[2]);

/* Largest anisotropy of the filters the error model stands for (GPU
 * anisotropic filtering, texres render): 16. */
#define TEXRES__MAX_ANISO 16.0

/* Texels per UV unit along u and v that a renderer filtering the footprint
 * anisotropically resolves (the content model's need): one texel per pixel
 * along the footprint's minor axis, whatever its direction in UV, so a
 * footprint stretched along a UV diagonal needs more along both axes than
 * texres__sample_density's per-axis lengths say. false when unusable. */
bool texres__sample_resolved_density(const float jac[4], const float linear[4], double out[2]);

/* What the pre-pass learned about a texture's demand. */
typedef enum texres__demand {
    TEXRES__DEMAND_UNSEEN = 0,    /* no sample: opts->unseen decides */
    TEXRES__DEMAND_UNKNOWN,       /* seen, but only where no density could be measured
                                     (edge-on, UV-degenerate): nothing says it can shrink */
    TEXRES__DEMAND_MEASURED,      /* density holds it */
} texres__demand;

/* The mip level of an orig[0] x orig[1] image that is the largest with
 * neither side over cap, but no side under min(min_size, that side). */
int texres__cap_level(const int orig[2], int cap, int min_size);

/* Size for one texture from its density and what it is. */
void texres__choose_size(const texres_texture_desc *tex, const double density[2], texres__demand demand, float bias,
                         const texres_estimate_options *opts, int out_size[2]);

/* The report of texres_estimate_save_report as a cJSON tree (owned by the
 * caller, NULL when out of memory): the bake adds what it wrote. */
struct cJSON *texres__report_build(const texres_estimate *est, const texres_report_timing *timing);

/* Adds the "merge" section (merge.c) to a report: the fingerprint, the
 * exact options and every sum of the reduction. false when out of memory. */
bool texres__report_add_merge(const texres_estimate *est, struct cJSON *root);

#endif
