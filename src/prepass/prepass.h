/* Pre-pass backends: from a scene and a view to surface samples, each holding
 * the Jacobian of every UV set per *final* pixel. Backends sit behind a
 * small table of function pointers (raytrace now; raster and specular paths
 * fit the same table), and the estimate stage only ever sees samples. */
#ifndef TEXRES_PREPASS_H
#define TEXRES_PREPASS_H

#include "../scene/scene.h"

/* A resolved view. A ray through final-render pixel position (fx, fy)
 * (continuous, 0..width) has origin eye + fx*odx + fy*ody and direction
 * dir00 + fx*dx + fy*dy. A pinhole has odx = ody = 0 (one origin); an
 * orthographic view has dx = dy = 0 (parallel rays, eye the image plane's
 * top-left corner). Each step is exactly one final pixel, so (odx, dx) and
 * (ody, dy) are also the rays' origin and direction differentials. */
typedef struct texres__view_setup {
    int render_width, render_height;
    int prepass_width, prepass_height;
    texres__v3 eye, dir00, dx, dy;
    texres__v3 odx, ody;          /* orthographic: one final pixel on the image plane; else 0 */
    float xmag, ymag;             /* orthographic half-extents; 0 for a pinhole */
    texres__v3 position;          /* the camera's (the pinhole, or the image plane's centre) */
    texres__v3 forward;           /* unit */
    float yfov;
    float weight;                 /* final pixels per pre-pass sample */
} texres__view_setup;

enum {
    TEXRES__SAMPLE_DIFF_OK = 1,  /* the differentials transferred (not grazing) */
    TEXRES__SAMPLE_SPECULAR = 2, /* reached through a mirror or glass (reflection, refraction, thin transmission) */
    TEXRES__SAMPLE_SHADED = 4,   /* p, n and wo are set (texres__prepass_options.shade); else not even zeroed */
};

/* One surface hit seen from the camera. */
typedef struct texres__sample {
    uint32_t pixel;               /* y * prepass_width + x */
    int32_t material;             /* -1: default material */
    float weight;                 /* final pixels it stands for */
    uint8_t uv_mask;              /* bit k: jac[k] is valid */
    uint8_t uv_at_mask;           /* bit k: uv[k] is valid (set even where jac[k] is not) */
    uint8_t layer;                /* surfaces passed before this one (BLEND, thin glass, masked out, specular) */
    uint8_t flags;                /* TEXRES__SAMPLE_* */
    float jac[TEXRES_MAX_UV_SETS][4]; /* du/dx, du/dy, dv/dx, dv/dy per final pixel */
    float uv[TEXRES_MAX_UV_SETS][2];  /* texture coordinates at the hit, before the slot's transform */
    /* with TEXRES__SAMPLE_SHADED, in world space: the hit, its unit shading
     * normal (the mesh's interpolated normals, else the face's) on the side
     * the ray came from, and the unit direction back along the ray */
    float p[3], n[3], wo[3];
} texres__sample;

/* Where a backend delivers its samples: emit is called on worker threads,
 * with the worker's index in [0, texres_context_threads()), in no fixed
 * order, so whatever the sink computes must not depend on the order (max,
 * min, integer sums). Returns false to stop the pass (out of memory). The
 * pre-pass keeps no samples itself: memory stays independent of the
 * pre-pass resolution. */
typedef struct texres__sample_sink {
    bool (*emit)(void *user, int worker, const texres__sample *s);
    void *user;
} texres__sample_sink;

/* A growable run of samples, for sinks that keep some. */
typedef struct texres__sample_block {
    texres__sample *data;
    size_t count, cap;
} texres__sample_block;

typedef struct texres__prepass_options {
    int max_layers;               /* >= 1: straight pass-throughs (BLEND, thin glass, alpha cut-outs) */
    int tile_size;                /* >= 4 */
    int specular_depth;           /* >= 0: reflections/refractions followed */
    float mirror_roughness;       /* metallic surfaces below: perfect mirrors */
    float glossy_roughness;       /* metallic surfaces below: followed in the mirror direction */
    texres_raster_mirrors raster_mirrors; /* raster: what visible mirrors imply (resolved, not DEFAULT) */
    const char *cache_dir;        /* disk cache for the alpha masks (alpha.c), or NULL: decode every time */
    /* per material, nonzero: give its samples their shading frame
     * (TEXRES__SAMPLE_SHADED) where the backend can; NULL: none */
    const uint8_t *shade;
    /* bench/embree_bare's replay of the very rays traced (raytrace only):
     * each batch as it is handed to Embree, n struct RTCRayHit (round 0:
     * camera rays), on worker threads; NULL: none. */
    void (*ray_log)(void *user, int worker, int round, const void *rays, unsigned n);
    void *ray_log_user;
} texres__prepass_options;

typedef struct texres__prepass_stats {
    uint64_t primary_rays, rays, hits;
    uint64_t specular_rays;       /* rays spawned by reflection or refraction */
    double setup_ms;              /* set-up done inside run (alpha masks sized for the view) */
    int masks_decoded, masks_cached; /* alpha masks made by run: decoded, read from the disk cache */
    char device[96];              /* what ran it: "embree" or the GL renderer */
} texres__prepass_stats;

/* Specular transport of a ray and its differentials (Igehy 1999; pbrt-v4's
 * SurfaceInteraction::SpawnRay). d and its differentials dd[2] must be
 * normalized-direction derivatives; n is the unit shading normal facing the
 * incoming ray (d.n < 0) and dn[2] its derivatives. reflect: r and dr.
 * refract: eta = n_incident / n_transmitted; returns false on total
 * internal reflection (then reflect). */
void texres__reflect(texres__v3 d, const texres__v3 dd[2], texres__v3 n, const texres__v3 dn[2], texres__v3 *out_r,
                     texres__v3 out_dr[2]);
bool texres__refract(texres__v3 d, const texres__v3 dd[2], texres__v3 n, const texres__v3 dn[2], float eta,
                     texres__v3 *out_t, texres__v3 out_dt[2]);

typedef struct texres__prepass_backend {
    const char *name;
    /* Builds what the backend needs for the scene (BVH, buffers); the scene
     * must outlive the state. */
    texres_result (*create)(texres_scene *scene, void **out_state);
    /* Traces the view and hands every sample to sink; adds to stats. */
    texres_result (*run)(void *state, const texres__view_setup *view, const texres__prepass_options *opts,
                         const texres__sample_sink *sink, texres__prepass_stats *stats);
    void (*release)(void *state);
    /* Places every instance at transforms (16 floats each; NULL: at rest)
     * for the views that follow (animated meshes). */
    texres_result (*pose)(void *state, const float *transforms);
} texres__prepass_backend;

extern const texres__prepass_backend texres__prepass_raytrace;
#ifdef TEXRES_HAVE_RASTER
/* OpenGL through headless EGL (raster.c); create fails with
 * TEXRES_ERROR_BACKEND and one line when no EGL display can be had. */
extern const texres__prepass_backend texres__prepass_raster;
#endif

/* Alpha of MASK materials' base colour textures (alpha.c), decoded once
 * per view size: box-reduced by 2^shift per axis (texres__alpha_shift), so
 * a cut-out contour moves by less than one block (docs/estimate.md gives
 * the bound in pixels). maps[t] has alpha == NULL (opaque) for textures no
 * MASK material uses as base colour and for images without alpha. */
typedef struct texres__alpha_map {
    int width, height;            /* the original image's */
    int shift;                    /* blocks of 2^shift x 2^shift texels */
    int stride;                   /* blocks per row */
    uint8_t *alpha;               /* stride * ceil(height / 2^shift), top row first */
} texres__alpha_map;

/* side: the pre-pass's longest side in pixels. The pixels live in the
 * scene's per-texture cache (texres__mask_cache), so a later estimate at
 * the same reduction decodes nothing; a mask needed at another reduction is
 * decoded again and replaces the kept one. cache_dir (NULL: none): the disk
 * cache (core/cache.h) they are read from, byte for byte what the decode
 * gives, or written to after a decode, so a later process decodes nothing
 * either. The maps stay valid until the next create or the scene's
 * release; release frees only the array. counts (may be NULL): adds the
 * masks decoded to [0], those read from the disk cache to [1]. */
texres_result texres__alpha_maps_create(texres_scene *scene, int side, const char *cache_dir,
                                        texres__alpha_map **out_maps, int counts[2]);
void texres__alpha_maps_release(texres_scene *scene, texres__alpha_map *maps);
/* The masks a run at pre-pass side `side` needs, in *maps (made on the
 * first call; *side_kept the side they were reduced for): decoded again
 * only when this view needs a finer block than the kept ones, never
 * coarser, so the maps are the finest any earlier view needed. */
texres_result texres__alpha_maps_ensure(texres_scene *scene, int side, const char *cache_dir, texres__alpha_map **maps,
                                        int *side_kept, int counts[2]);
/* Drops the scene's kept masks (benchmarks: a cold scene). */
void texres__alpha_cache_clear(texres_scene *scene);
/* The reduction for a width x height mask seen by a pre-pass of longest
 * side `side`: the largest k with max(width, height) / 2^k >= side (0 when
 * the image is no larger than the pre-pass). */
int texres__alpha_shift(int width, int height, int side);
/* Alpha in [0, 1] at (u, v), nearest block, repeating. */
float texres__alpha_at(const texres__alpha_map *m, float u, float v);

/* The default pre-pass (prepass_scale 0): a quarter of the final size per
 * axis, raised to at least TEXRES__PREPASS_MIN_PIXELS (the final size when
 * that is smaller). A quarter leaves a small object a handful of samples:
 * at 320 x 180, Showroom's Suzanne (20 pixels wide) got 13, none on its
 * eyes, so the content analysis saw no demand where its detail is. */
#define TEXRES__PREPASS_SCALE 0.25
#define TEXRES__PREPASS_MIN_WIDTH 480
#define TEXRES__PREPASS_MIN_HEIGHT 270
#define TEXRES__PREPASS_MIN_PIXELS ((double)TEXRES__PREPASS_MIN_WIDTH * TEXRES__PREPASS_MIN_HEIGHT)

/* Fills setup from a public view: camera choice, framing, pre-pass size
 * (prepass_scale 0: the default above). */
texres_result texres__view_resolve(const texres_scene *scene, const texres_view *view, float prepass_scale,
                                   texres__view_setup *out);

/* Ray-differential helpers shared by backends (differentials.c).
 * plane_deltas: dp/dx and dp/dy, which lie on the plane of triangle
 * (p0, p1, p2), as barycentric steps: dp = a*(p1-p0) + b*(p2-p0); out_ab =
 * {a_x, b_x, a_y, b_y}. This is the least-squares solution of pbrt's
 * dp = dpdu*du + dpdv*dv, done once for all UV sets. false when the triangle
 * has no area. */
bool texres__plane_deltas(texres__v3 p0, texres__v3 p1, texres__v3 p2, texres__v3 dpdx, texres__v3 dpdy,
                          float out_ab[4]);
/* UV Jacobian from the barycentric steps and the corners' texture
 * coordinates (2 floats each): out = du/dx, du/dy, dv/dx, dv/dy. false when
 * the triangle is degenerate in UV (no meaningful density there). */
bool texres__uv_from_deltas(const float ab[4], const float *t0, const float *t1, const float *t2, float out[4]);
/* Transfers a differential ray to the hit's tangent plane (Igehy 1999).
 * The main ray o + t*d hits a surface of normal n at p = o + t*d; the
 * offset ray has origin o + dorg and direction d + ddir. Writes the offset
 * hit minus p to *out_dp, computed from the differences alone so that large
 * world coordinates do not cancel. false when the offset ray runs parallel
 * to the plane. */
bool texres__transfer(texres__v3 d, float t, texres__v3 n, texres__v3 dorg, texres__v3 ddir, texres__v3 *out_dp);

#endif
