/* OpenEXR when texres is built without it (-DTEXRES_WITH_OPENEXR=OFF): EXR
 * images and environment maps are refused by name; the header probe
 * (header.c) still reads their sizes, so estimates are unchanged. */
#include "decode.h"

texres_result texres__exr_decode(texres_context *ctx, const uint8_t *data, size_t size, const char *name,
                                 texres__pixels *out)
{
    (void)data, (void)size, (void)out;
    return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED,
                         "%s: built without OpenEXR (TEXRES_WITH_OPENEXR=OFF)", name);
}

texres_result texres__exr_check(texres_context *ctx, const uint8_t *data, size_t size, const char *name)
{
    (void)data, (void)size;
    return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED,
                         "%s: built without OpenEXR (TEXRES_WITH_OPENEXR=OFF)", name);
}

texres_result texres__image_encode_exr(texres_context *ctx, const texres__pixels *px, const char *name,
                                       uint8_t **out_data, size_t *out_size)
{
    (void)px, (void)out_data, (void)out_size;
    return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED,
                         "%s: built without OpenEXR (TEXRES_WITH_OPENEXR=OFF)", name);
}
