/* Private parts of the verification renderer (texres_render_run): the
 * texture cache with mip pyramids and filtered lookups driven by ray
 * differentials, and the environment map with importance sampling. The
 * path tracer itself is pathtrace.c. Invariant: everything here is built
 * once before rendering and read-only while tiles run on many threads. */
#ifndef TEXRES_RENDER_H
#define TEXRES_RENDER_H

#include "../scene/scene.h"

#define TEXRES__MAX_MIPS 24

typedef struct texres__mip {
    int width, height;
    uint8_t *texels;              /* RGBA8, top row first */
} texres__mip;

/* One texture decoded at the resolution its file has, with its pyramid
 * (box-filtered 2x2 in linear light for colour, as stored for data). */
typedef struct texres__rtex {
    int levels;                   /* 0: no pixels (missing or unreadable): lookups give 1,1,1,1 */
    bool srgb;                    /* colour: texels are sRGB-encoded, lookups return linear */
    texres__mip mip[TEXRES__MAX_MIPS];
} texres__rtex;

typedef struct texres__texcache {
    texres__rtex *tex;            /* one per scene texture */
    size_t count;
    uint64_t bytes;
    uint64_t reserved;            /* from the memory budget, for the pyramids */
    float srgb_lut[256];          /* sRGB byte -> linear */
} texres__texcache;

/* Decodes every texture that some material slot uses (in parallel, one
 * texture per task) and builds the pyramids. Textures that cannot be
 * decoded (formats the decoder lacks, missing files, built-in generators)
 * are left empty with a warning. opts->texture_sizes resizes them first. */
texres_result texres__texcache_create(texres_scene *scene, const texres_render_options *opts, texres__texcache *out);
void texres__texcache_release(texres_context *ctx, texres__texcache *c);

/* Zero fields of o to their defaults (texres_render_run, texres_option_get);
 * o has been checked. */
void texres__render_options_resolve(texres_render_options *o);

/* Filtered lookup of texture id at (u, v) (repeating) for a footprint of
 * jac = du/dx, du/dy, dv/dx, dv/dy (UV units per footprint step); out gets
 * RGBA, linear for colour textures. */
void texres__tex_sample(const texres__texcache *c, int id, float u, float v, const float jac[4],
                        texres_render_filter filter, float out[4]);

/* A lat-long environment: row 0 is straight up (+Y); u = 0.5 at -Z (the
 * glTF camera's default forward), growing toward +X. */
typedef struct texres__envmap {
    int width, height;
    float *rgb;                   /* linear, 3 per texel */
    float *cdf_rows;              /* height + 1: marginal over rows */
    float *cdf_cols;              /* height * (width + 1): conditional per row */
    float *func_rows;             /* height: row sums (unnormalized) */
    double total;                 /* integral of the sampling function over [0,1]^2 */
    uint64_t reserved;            /* of the memory budget, until released */
} texres__envmap;

/* Reads a lat-long .exr (OpenEXR's RGBA interface: any compression,
 * scanline or tiled) or .hdr (stb_image); errors name path. */
texres_result texres__envmap_load(texres_context *ctx, const char *path, texres__envmap *out);
/* The built-in sky: a blue zenith, a bright horizon, a grey ground. */
texres_result texres__envmap_sky(texres_context *ctx, texres__envmap *out);
/* Builds the sampling tables (luminance times sin(theta)) and scales the
 * radiance by intensity. */
texres_result texres__envmap_prepare(texres_context *ctx, texres__envmap *env, float intensity);
void texres__envmap_release(texres_context *ctx, texres__envmap *env);
/* Radiance seen along unit direction d (bilinear). */
texres__v3 texres__envmap_eval(const texres__envmap *env, texres__v3 d);
/* Solid-angle density with which envmap_sample picks d. */
float texres__envmap_pdf(const texres__envmap *env, texres__v3 d);
/* A direction by importance, from two uniform numbers; its radiance and pdf. */
texres__v3 texres__envmap_sample(const texres__envmap *env, float u1, float u2, texres__v3 *out_radiance,
                                 float *out_pdf);

#endif
