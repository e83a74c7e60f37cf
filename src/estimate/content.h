/* Private content analysis (docs/estimate.md, the error model): for one texture, the detail each mip
 * band adds, per UV tile, per channel and per axis, measured on the 8-bit
 * values a renderer reads; and its cache on disk, keyed by a hash of the
 * source's bytes, so that estimating a scene again decodes nothing.
 * Invariant: band k along an axis is level k against level k+1 halved along
 * that axis only and read back bilinearly at level k's size, made with the
 * bake's own resize (texres__resize), so the error it predicts is the error
 * of the bake's own output. */
#ifndef TEXRES_ESTIMATE_CONTENT_H
#define TEXRES_ESTIMATE_CONTENT_H

#include "../core/cache.h"
#include "../image/resize.h"

/* At least this many top-level texels per tile side, and at most this many
 * tiles per axis. */
#define TEXRES__CONTENT_TILE 32
#define TEXRES__CONTENT_MAX_TILES 32
#define TEXRES__CONTENT_MAX_BANDS 16

typedef struct texres__content {
    int width, height;            /* level 0 */
    int bands;                    /* band k (k < bands): level k against level k+1 */
    int tiles[2];                 /* tile grid over one UV period: along u, along v */
    /* mean squared 8-bit difference, [band][axis][variant][tile v][tile u][channel
     * RGBA]: variant 0 as a magnified texture shows it (the mean square of
     * its bilinear surface), variant 1 as a pixel of one texel of that level
     * shows it (box x bilinear); zero along an axis that is one texel
     * wide at that level. */
    float *d;
    /* sRGB colour only (zero otherwise): [level 0..bands][tile v][tile u][channel
     * RGBA], the shift of the tile's mean, on the 8-bit sRGB scale, that a
     * renderer interpolating level l's 8-bit sRGB texels as stored and
     * decoding after (Blender Cycles) makes: interpolation before the
     * convex decode darkens, the more the more neighbours differ, so a
     * smaller texture renders darker on average although its linear mean is
     * the original's. Points into d's storage. */
    float *bias;
    /* [tile v][tile u][channel RGBA]: each tile's mean over level 0, 8-bit
     * value / 255 as the renderer reads it (what delta lights' highlights
     * need of a material's roughness and colour where a sample lands).
     * Points into d's storage. */
    float *tile_mean;
    /* Where the material multiplies this map with another into its diffuse
     * colour (texres__product_shifts; NULL otherwise): [level][tile v][tile
     * u][channel RGBA], laid out as bias, the shift of the tile's mean
     * diffuse colour on the 8-bit sRGB scale when this map alone is served
     * at level l. Owned (made per estimate, never cached). */
    float *product;
    float product_share;          /* how much of the product's shift the diffuse-colour pass shows (estimate.c) */
    /* A normal map under the point profile (0 otherwise): how much of the
     * normal detail a level drops shows however fine it is (error.c,
     * NORMAL_LOBE_SHARE): set per estimate, never cached. */
    float lobe_share;
    /* The same for a metallic-roughness map's roughness channel (G) under
     * delta lights (ROUGHNESS_LOBE_SHARE). */
    float roughness_lobe;
    /* A metallic-roughness or normal map under the mipmap profile (1
     * otherwise): each band's weight grows by depth_gain per level that its
     * coarser end lies past depth_need[a] + 1 (the view's geometric need
     * along axis a, in levels below level 0), at most depth_levels levels
     * (error.c, texres__depth_gain): set per estimate, never cached. */
    float depth_gain;
    float depth_need[2];
    float depth_levels;
    /* each channel's mean over the texture, 8-bit value / 255 as the renderer
     * reads it (colour sRGB-encoded: the mean of its linear light, encoded),
     * from the pyramid's coarsest level: what the error model needs of other
     * maps (a normal map's highlights widen with its material's roughness) */
    float mean[4];
    texres__cache_map map;        /* read from the cache: d points into it (read-only) */
} texres__content;

/* Tile grid and band count for a texture of w x h (both > 0): what the
 * analysis will have, so demand can be gathered before it is made. */
void texres__content_layout(int w, int h, int out_tiles[2], int *out_bands);

static inline int texres__wrap(int i, int n)
{
    i %= n;
    return i < 0 ? i + n : i;
}

/* Where texel i of n reads an axis of hn texels back (UVs repeating):
 * between texels p and q (wrapped) at fraction f, as bilinear
 * magnification does. */
typedef struct texres__tap {
    int p, q;
    float f;
} texres__tap;
void texres__make_taps(texres__tap *t, int n, int hn);

/* Texels [*lo, *hi) of n that tile t of tiles covers (at least one: at a
 * level coarser than the grid, the texel under the tile). */
static inline void texres__tile_range(int t, int tiles, int n, int *lo, int *hi)
{
    *lo = (int)((int64_t)t * n / tiles);
    *hi = (int)((int64_t)(t + 1) * n / tiles);
    if (*hi <= *lo)
        *hi = *lo + 1;
}

static inline size_t texres__content_bias_index(const texres__content *c, int level, int tu, int tv)
{
    return (((size_t)level * (size_t)c->tiles[1] + (size_t)tv) * (size_t)c->tiles[0] + (size_t)tu) * 4;
}

static inline size_t texres__content_index(const texres__content *c, int band, int axis, int variant, int tu, int tv)
{
    return (((((size_t)band * 2 + (size_t)axis) * 2 + (size_t)variant) * (size_t)c->tiles[1] + (size_t)tv) *
                (size_t)c->tiles[0] +
            (size_t)tu) * 4;
}

/* Measures px (any layout) as resize kind `kind`. serial: resize on the
 * calling thread only (for callers that run one texture per worker).
 * coverage > 0: the colour is seen only where the alpha covers (a base
 * colour of masked or blended materials alone), whole from alpha =
 * coverage up: the RGB detail of each texel is weighed by min(1, alpha /
 * coverage) squared — 1 for a blend (the error of the colour premultiplied),
 * the alpha cutoff for a mask (a texel at the cutoff is seen whole once the
 * renderer thresholds) — so that what the alpha cuts away costs nothing.
 * cover (px's size, NULL: every texel): the texels the scene's UVs reach
 * (cover.h); each level's tiles are measured over the texels a lookup near
 * them reads (the coverage carried down the pyramid, dilated by one
 * texel), so that an atlas's background and the edges next to an island
 * cost what the samples that land there see. */
texres_result texres__content_analyze(texres_context *ctx, const texres__pixels *px, texres__resize_kind kind,
                                      int serial, float coverage, const uint8_t *cover, const char *name,
                                      texres__content *out);
void texres__content_free(texres_context *ctx, texres__content *c);

/* Cache file for a key in dir: TEXRES_OK and *out filled (d read-only,
 * mapped), or TEXRES_ERROR_IO when absent or unreadable (then *out is
 * empty). A file whose size, header (key, w x h, layout) or checksum does
 * not match is ignored. */
texres_result texres__content_cache_load(texres_context *ctx, const char *dir, uint64_t key, int w, int h,
                                         texres__content *out);
/* Writes c under key (the folder is made if missing); failures are
 * returned, and callers only warn (a cache is an optimization). */
texres_result texres__content_cache_save(texres_context *ctx, const char *dir, uint64_t key, const texres__content *c);

#endif
