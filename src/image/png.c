/* The public 8-bit PNG writer and the private 8-bit loader, as thin layers
 * over the codecs of decode.c (the one place that talks to libpng).
 * Invariant: a failed save leaves nothing at the target path nor a temporary
 * beside it (texres__write_file_atomic). */
#include "png.h"
#include "decode.h"

#include <string.h>

static bool size_ok(const texres_context *ctx, int w, int h)
{
    return w >= 1 && h >= 1 && (uint32_t)w <= ctx->limits.max_image_side &&
           (uint32_t)h <= ctx->limits.max_image_side && (uint64_t)w * (uint64_t)h <= ctx->limits.max_image_texels;
}

texres_result texres_image_save_png(texres_context *ctx, const char *path, const texres_image *img)
{
    if (!ctx)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    if (!path || !*path)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "texres_image_save_png: no path");
    if (!img || !img->pixels)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: no image to write", path);
    if (img->channels < 1 || img->channels > 4)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: %d channels (PNG takes 1 to 4)", path,
                             img->channels);
    if (img->width < 1 || img->height < 1)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: image size %dx%d is empty", path, img->width,
                             img->height);
    if (!size_ok(ctx, img->width, img->height))
        return texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: image size %dx%d is over the limits", path, img->width,
                             img->height);
    texres__pixels px = {.width = img->width,
                         .height = img->height,
                         .channels = img->channels,
                         .bytes_per_channel = 1,
                         .data = img->pixels};
    uint8_t *data = NULL;
    size_t size = 0;
    texres_result r = texres__image_encode_png(ctx, &px, path, &data, &size);
    if (r == TEXRES_OK)
        r = texres__write_file_atomic(ctx, path, data, size);
    texres__free(ctx, data);
    return r;
}

texres_result texres__png_load(texres_context *ctx, const char *path, texres_image *out)
{
    if (!ctx)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    if (!path || !out)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "texres__png_load: NULL argument");
    texres__pixels px = {0};
    texres_result r = texres__image_decode_file(ctx, path, &px);
    if (r == TEXRES_ERROR_UNSUPPORTED) /* some other format, or none: for a PNG reader, a bad PNG */
        return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: not a PNG file", path);
    if (r != TEXRES_OK)
        return r;
    if (px.format != TEXRES__IMAGE_PNG) {
        texres__pixels_free(ctx, &px);
        return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: not a PNG file", path);
    }
    size_t n = (size_t)px.width * (size_t)px.height * (size_t)px.channels;
    if (px.bytes_per_channel == 2) {
        /* 16-bit to 8-bit with rounding, in place (the first half of the buffer) */
        const uint16_t *s = px.data;
        uint8_t *d = px.data;
        for (size_t i = 0; i < n; i++)
            d[i] = (uint8_t)((s[i] * 255u + 32767u) / 65535u);
    }
    *out = (texres_image){.width = px.width, .height = px.height, .channels = px.channels, .pixels = px.data};
    return TEXRES_OK;
}
