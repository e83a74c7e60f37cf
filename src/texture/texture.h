/* Private texture sources: making a texture's pixels at a chosen size.
 * Image textures are decoded and resized by the bake (src/image); procedural
 * (callback) and command textures are synthesized here, and the built-in
 * generators (noise, marble, wood, cellular, checker, bricks, quilting) are
 * registered here. */
#ifndef TEXRES_TEXTURE_H
#define TEXRES_TEXTURE_H

#include "../scene/scene.h"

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

#endif
