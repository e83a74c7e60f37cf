/* Private texture sources: making a texture's pixels at a chosen size.
 * Image textures are decoded and resized by the bake (src/image); procedural
 * (callback) and command textures are synthesized here, and the built-in
 * generators (noise, marble, wood, cellular, checker, bricks, quilting) are
 * registered here. */
#ifndef TEXRES_TEXTURE_H
#define TEXRES_TEXTURE_H

#include "../scene/scene.h"
#include "../image/resize.h"

/* Side of a procedural texture with no reference size, wherever one is made
 * at "its reference size" (renderer, content analysis). */
#define TEXRES__DEFAULT_REFERENCE 512

/* Makes texture t (TEXRES_SOURCE_PROCEDURAL or TEXRES_SOURCE_COMMAND) at
 * width x height: out holds width*height*channels floats, row-major, top row
 * first, values as the generator defines them (colour maps: sRGB-encoded
 * [0,1], like an 8-bit image divided by 255). Errors name the texture. */
texres_result texres__texture_synthesize(texres_context *ctx, const texres__texture *t, int width, int height,
                                         int channels, float *out);

/* Checks what a texture's source needs before it is added: a procedural
 * texture has a callback or a known generator whose parameters parse
 * (files named by them are not opened yet); a command texture has a
 * template. Sets the context's error "<name>: <why>". */
texres_result texres__texture_check(texres_context *ctx, const texres_texture_desc *desc);
/* Copies desc's generator and parameters into t (owned, one block of text)
 * and points t->desc at the copies. */
texres_result texres__texture_copy_params(texres_context *ctx, texres__texture *t, const texres_texture_desc *desc);
void texres__texture_free_params(texres_context *ctx, texres__texture *t);

/* The encoded bytes of image texture t: its embedded copy, or its file read
 * whole (*out_owned, free with texres__free; NULL when embedded). */
/* What decoding t holds at most, for the memory budget, from its header's
 * size: 4 channels of 1 byte (8-bit images) or of 4 (16-bit and float: an
 * OpenEXR decodes to float RGBA); procedural textures at their reference
 * size, as float RGBA. The file its decode errors name, and a description. */
void texres__texture_budget_item(const texres__texture *t, texres__budget_item *out);

texres_result texres__texture_read(texres_context *ctx, const texres__texture *t, const uint8_t **out_data,
                                   size_t *out_size, uint8_t **out_owned);
/* The digest of image texture t's encoded bytes (texres__hash64, seed 0),
 * by which the disk cache keys what it keeps of them. With a cache folder
 * (dir not NULL) a file's digest comes from the folder's index when the
 * file is unchanged (nothing read: *out_data NULL); otherwise the bytes are
 * read as texres__texture_read gives them (the caller frees *out_owned),
 * hashed, and remembered in the index. */
texres_result texres__texture_digest(texres_context *ctx, const texres__texture *t, const char *dir,
                                     uint64_t *out_digest, const uint8_t **out_data, size_t *out_size,
                                     uint8_t **out_owned);
/* t's pixels at its own size: an image decoded from data/size (its bytes,
 * texres__texture_read), a procedural or command texture synthesized at its
 * reference size (TEXRES__DEFAULT_REFERENCE when unknown; data unused) as
 * 16-bit sRGB-encoded samples, the way an image holds them. */
texres_result texres__texture_pixels(texres_context *ctx, const texres__texture *t, const uint8_t *data, size_t size,
                                     texres__pixels *px);
/* Kinds whose texels are sRGB-encoded colour (the others are data). */
bool texres__kind_is_color(texres_kind k);
/* How a texture used as kinds (bit per texres_kind) is resized: normal maps
 * as unit vectors, else colour in linear light if any use is colour, else
 * data. The bake, and the content analysis that predicts its error, agree. */
texres__resize_kind texres__resize_kind_of(uint32_t kinds);

#endif
