/* Every image probe (PNG, JPEG, WebP, OpenEXR, KTX2) and decoder (PNG,
 * JPEG, WebP, OpenEXR), on bytes in memory as the bake and the renderer hand
 * them, with truncated images refused or accepted. */
#include "fuzz.h"
#include "image/decode.h"
#include "image/image.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    /* the last byte's low bit: images cut short accepted (--allow-truncated) or refused */
    texres_context *ctx = fuzz_context_truncated(size && (data[size - 1] & 1));
    if (!ctx)
        return 0;
    texres__image_info info;
    if (texres__image_probe(ctx, data, size, "fuzz", &info) == TEXRES_OK) {
        texres__pixels px = {0};
        if (texres__image_decode(ctx, data, size, "fuzz", &px) == TEXRES_OK &&
            (px.width != info.width || px.height != info.height))
            __builtin_trap(); /* the decoder disagrees with the probe */
        texres__pixels_free(ctx, &px);
    }
    texres_context_release(ctx);
    return 0;
}
