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

#endif
