/* Private PNG decoding, for tests and the stages that need pixels (resize,
 * metrics). Encoding is public: texres_image_save_png in texres.h. */
#ifndef TEXRES_IMAGE_PNG_H
#define TEXRES_IMAGE_PNG_H

#include "../core/core.h"

/* Decodes the PNG at path into 8-bit interleaved pixels: palette images
 * become RGB(A), gray below 8 bits is expanded, tRNS becomes an alpha
 * channel, 16-bit samples are scaled to 8 bits. out->channels is 1 (gray),
 * 2 (gray+alpha), 3 (RGB) or 4 (RGBA); rows are tightly packed, top row
 * first. out->pixels is allocated through ctx; free it with texres__free.
 * The size is checked against ctx->limits before anything is allocated.
 * On failure *out is untouched and the context's error reads "<path>: <why>":
 * TEXRES_ERROR_IO when the file cannot be read, TEXRES_ERROR_INVALID_DATA
 * for a malformed file, TEXRES_ERROR_LIMIT when too large. */
texres_result texres__png_load(texres_context *ctx, const char *path, texres_image *out);

#endif
