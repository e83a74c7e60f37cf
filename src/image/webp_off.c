/* WebP when texres is built without libwebp (-DTEXRES_WITH_WEBP=OFF):
 * EXT_texture_webp images are refused by name when they must be decoded or
 * written; the header probe (header.c) still reads their sizes, so
 * estimates size them by geometry. */
#include "decode.h"

texres_result texres__webp_decode(texres_context *ctx, const uint8_t *data, size_t size, const char *name,
                                  texres__pixels *out)
{
    (void)data, (void)size, (void)out;
    return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED, "%s: built without libwebp (TEXRES_WITH_WEBP=OFF)", name);
}

bool texres__webp_is_lossless(const uint8_t *data, size_t size)
{
    (void)data, (void)size;
    return false;
}

texres_result texres__image_encode_webp(texres_context *ctx, const texres__pixels *px, bool lossless, int quality,
                                        const char *name, uint8_t **out_data, size_t *out_size)
{
    (void)px, (void)lossless, (void)quality, (void)out_data, (void)out_size;
    return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED, "%s: built without libwebp (TEXRES_WITH_WEBP=OFF)", name);
}
