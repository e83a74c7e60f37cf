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

#include "estimate.h"

/* At most this many rows and texels marked per texel of the texture: past
 * it the texture counts as covered whole (its triangles span many UV
 * periods, or overlap many times over). */
#define TEXRES__COVER_WORK 64

/* Every texture's digest of what decides its coverage (the UVs, indices
 * and UV transforms of the meshes that read it; 0 where no mesh does)
 * into *out (scene->texture_count entries, freed with texres__free), in one
 * pass over the meshes, each mesh's UV set hashed once. */
texres_result texres__cover_digests(texres_context *ctx, const texres_scene *scene, uint64_t **out);

/* The coverages of a set of textures, made once for every texture whose
 * UVs and size are the same (an ORM, a normal and a base colour map of one
 * material) and shared between the workers that analyze them: the first
 * to ask makes it, the others read it (or, while it is being made, make
 * their own); it is freed when the last texture that may use it is done. */
typedef struct texres__cover_set texres__cover_set;

/* The set for the textures wanted[] marks, at their plans' sizes, with
 * their digests (texres__cover_digests). */
texres_result texres__cover_set_make(texres_context *ctx, const texres_scene *scene, const bool *wanted,
                                     const texres__curve_plan *plans, const uint64_t *digests, texres__cover_set **out);
/* Texture t's coverage (NULL: every texel counts): shared, or made for the
 * caller into *owned (to free). */
texres_result texres__cover_set_get(texres__cover_set *set, int t, const uint8_t **out, uint8_t **owned);
/* Texture t will not ask again. */
void texres__cover_set_done(texres__cover_set *set, int t);
void texres__cover_set_release(texres__cover_set *set);

#endif
