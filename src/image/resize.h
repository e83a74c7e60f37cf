/* Private image resizing for the bake: separable windowed-sinc filtering
 * (Lanczos3 or Kaiser-windowed sinc), a box prefilter for large ratios, and
 * per-kind handling of the values (sRGB colour in linear light with
 * premultiplied alpha, data as stored, normal maps as unit vectors), plus
 * the Toksvig roughness fold for shrunk normal maps. */
#ifndef TEXRES_IMAGE_RESIZE_H
#define TEXRES_IMAGE_RESIZE_H

#include "decode.h"

typedef enum texres__resize_kind {
    /* sRGB-encoded colour (8/16-bit; float images are taken as linear):
     * decoded to linear light, premultiplied by alpha (the last channel of
     * 2 or 4) while filtering, re-encoded to sRGB. */
    TEXRES__RESIZE_COLOR = 0,
    /* Values filtered as they are stored (metallic-roughness, occlusion,
     * transmission, thickness, masks). */
    TEXRES__RESIZE_DATA,
    /* Tangent-space normals in RGB (n = 2c - 1): each texel normalized,
     * vectors filtered, the mean renormalized; alpha, if any, as data.
     * Images of fewer than 3 channels are filtered as DATA. */
    TEXRES__RESIZE_NORMAL,
} texres__resize_kind;

typedef enum texres__resize_filter {
    TEXRES__FILTER_LANCZOS3 = 0, /* sinc windowed by sinc, radius 3 */
    TEXRES__FILTER_KAISER,       /* sinc windowed by Kaiser (beta 6), radius 4 */
} texres__resize_filter;

typedef struct texres__resize_options {
    texres__resize_kind kind;
    texres__resize_filter filter;
    /* Non-zero: no box prefilter, whatever the ratio (for reference runs). */
    int no_box;
    /* Non-zero: texres__resize makes a power-of-two reduction in one step
     * too (see there), as it makes every other size. */
    int one_step;
    /* Non-zero: run on the calling thread only (a caller that already runs
     * one image per worker); otherwise row bands on the context's threads. */
    int serial;
    /* NORMAL only, may be NULL: width*height floats receiving the length of
     * the filtered mean normal before renormalization (1 = no variance lost,
     * smaller = the texel stands for a spread of normals). */
    float *out_normal_length;
} texres__resize_options;

/* Resizes src to width x height (any ratio; upscaling interpolates) into
 * out, which gets src's channels, sample type and format and is allocated
 * through ctx (free with texres__pixels_free). A reduction by a power of
 * two per axis (each level max(n >> 1, 1)) is made as a mip chain is:
 * per level u halved, then v, each from the one before and stored as the
 * output is. So a cut is bit for bit the content analysis's level, and a
 * renderer that builds its mips by halving reads, below the cut, the levels
 * it would have made from the original (with opts->out_normal_length or
 * opts->one_step: one step, as other sizes). Edges: the filter's weights
 * are renormalized over the texels inside the image. The result is the same
 * bytes for any thread count. Errors name `name`: TEXRES_ERROR_LIMIT for a
 * size over the limits, TEXRES_ERROR_OUT_OF_MEMORY. May be called from
 * several threads at once with opts->serial set. */
texres_result texres__resize(texres_context *ctx, const texres__pixels *src, int width, int height,
                             const texres__resize_options *opts, const char *name, texres__pixels *out);

/* Whether width x height is src_width x src_height reduced by a power of
 * two per axis, which texres__resize makes as a chain of halvings (unless
 * opts->one_step or opts->out_normal_length): a caller budgeting memory
 * counts the chain's first step, at most half of src's bytes, beside src
 * and the result. */
bool texres__resize_chains(int src_width, int src_height, int width, int height);

/* A resizer: the conversion tables made once, and with opts->serial the
 * scratch rows kept, for many resizes into pixels the caller owns (the
 * content analysis's pyramid). One thread at a time; release(NULL) does
 * nothing. create fails only for TEXRES_ERROR_OUT_OF_MEMORY. */
typedef struct texres__resizer texres__resizer;
texres_result texres__resizer_create(texres_context *ctx, texres__resizer **out);
void texres__resizer_release(texres__resizer *rz);

/* Resizes src to dst->width x dst->height into dst->data, which the caller
 * allocated for that size in src's channels and sample type (dst->format is
 * left as it is), in one step: the same bytes texres__resize gives with
 * opts->one_step (or for a halving of one axis). Errors name `name`:
 * TEXRES_ERROR_INVALID_ARGUMENT for mismatched pixels, or
 * TEXRES_ERROR_OUT_OF_MEMORY. */
texres_result texres__resizer_run(texres__resizer *rz, const texres__pixels *src, texres__pixels *dst,
                                  const texres__resize_options *opts, const char *name);

/* Toksvig (2005): a filtered mean normal of length len in (0, 1] stands for
 * a normal spread of variance s2 = (1 - len) / len; that slope variance is
 * added to the GGX alpha^2 of the surface: alpha'^2 = alpha^2 + 2 s2
 * (alpha = roughness^2, glTF's perceptual roughness), clamped to 1.
 * Returns the widened perceptual roughness. */
float texres__toksvig_roughness(float roughness, float len);

/* sRGB transfer functions on [0, 1] (exact formulas, IEC 61966-2-1). */
float texres__srgb_to_linear(float v);
float texres__linear_to_srgb(float v);

#endif
