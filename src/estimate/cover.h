/* Private UV coverage (docs/estimate.md, "Where the UVs reach"): which
 * texels of a texture the scene's meshes map, so that the content analysis
 * weighs a tile's detail over the texels a sample can land on, not over an
 * atlas's empty background or another island's edge next to them.
 * Invariant: a texel is marked when any triangle that reads the texture
 * (through its slot's UV set and KHR_texture_transform, UVs repeating)
 * overlaps it; no mask (NULL) means every texel counts, which is always
 * safe (the analysis then is the unmasked one). */
#ifndef TEXRES_ESTIMATE_COVER_H
#define TEXRES_ESTIMATE_COVER_H

#include "../scene/scene.h"

/* At most this many rows and texels marked per texel of the texture: past
 * it the texture counts as covered whole (its triangles span many UV
 * periods, or overlap many times over). */
#define TEXRES__COVER_WORK 64

/* A digest of what decides texture t's coverage: the UVs, indices and UV
 * transforms of every mesh that reads it; 0 when no mesh does (no mask). */
uint64_t texres__cover_digest(const texres_scene *scene, int t);

/* Texture t's coverage at w x h texels into *out (w * h bytes, 1 where
 * covered; the caller frees it with texres__free), or *out NULL where
 * every texel counts: no mesh reads it, the meshes cover it whole, or the
 * work bound was reached. */
texres_result texres__cover_make(texres_context *ctx, const texres_scene *scene, int t, int w, int h, uint8_t **out);

#endif
