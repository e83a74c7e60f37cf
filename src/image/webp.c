/* WebP (EXT_texture_webp) through Debian's libwebp: decoding a still image
 * into 8-bit RGB(A), and encoding one back, lossless or lossy as the source
 * was. Invariant: the size is checked against ctx->limits (the header probe,
 * then libwebp's own features) before pixel memory is allocated, and the
 * pixels are decoded into that buffer, never into one libwebp sizes. */
#include "decode.h"

#include <string.h>
#include <webp/decode.h>
#include <webp/encode.h>

texres_result texres__webp_decode(texres_context *ctx, const uint8_t *data, size_t size, const char *name,
                                  texres__pixels *out)
{
    WebPBitstreamFeatures f;
    VP8StatusCode st = WebPGetFeatures(data, size, &f);
    if (st == VP8_STATUS_UNSUPPORTED_FEATURE)
        return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED, "%s: WebP feature libwebp does not support", name);
    if (st != VP8_STATUS_OK)
        return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: bad WebP (libwebp status %d)", name, (int)st);
    if (f.has_animation)
        return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED, "%s: animated WebP is not a texture", name);
    texres__pixels px = {.width = f.width, .height = f.height, .channels = f.has_alpha ? 4 : 3,
                         .bytes_per_channel = 1, .format = TEXRES__IMAGE_WEBP};
    texres_result r = texres__pixels_alloc(ctx, &px, name); /* checks the limits first */
    if (r != TEXRES_OK)
        return r;
    size_t stride = (size_t)px.width * (size_t)px.channels, total = stride * (size_t)px.height;
    uint8_t *ok = f.has_alpha ? WebPDecodeRGBAInto(data, size, px.data, total, (int)stride)
                              : WebPDecodeRGBInto(data, size, px.data, total, (int)stride);
    if (!ok && ctx->allow_truncated) {
        /* the incremental decoder keeps the rows a file cut short has, and
         * says whether it ran out of data (SUSPENDED) or found it bad */
        memset(px.data, 0, total);
        WebPDecoderConfig cfg;
        if (WebPInitDecoderConfig(&cfg)) {
            cfg.output.colorspace = f.has_alpha ? MODE_RGBA : MODE_RGB;
            cfg.output.is_external_memory = 1;
            cfg.output.u.RGBA.rgba = px.data;
            cfg.output.u.RGBA.stride = (int)stride;
            cfg.output.u.RGBA.size = total;
            WebPIDecoder *dec = WebPIDecode(NULL, 0, &cfg);
            VP8StatusCode ist = dec ? WebPIUpdate(dec, data, size) : VP8_STATUS_OUT_OF_MEMORY;
            int rows = 0;
            if (ist == VP8_STATUS_SUSPENDED && !WebPIDecGetRGB(dec, &rows, NULL, NULL, NULL))
                rows = 0;
            WebPIDelete(dec);
            if (ist == VP8_STATUS_SUSPENDED) {
                texres__log(ctx, TEXRES_LOG_WARNING, "%s: truncated WebP: %d of %d rows, the rest black", name, rows,
                            px.height);
                ok = px.data;
            }
        }
    }
    if (!ok) {
        texres__pixels_free(ctx, &px);
        return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: bad WebP: its pixel data does not decode", name);
    }
    *out = px;
    return TEXRES_OK;
}

bool texres__webp_is_lossless(const uint8_t *data, size_t size)
{
    WebPBitstreamFeatures f;
    return WebPGetFeatures(data, size, &f) == VP8_STATUS_OK && f.format == 2;
}

texres_result texres__image_encode_webp(texres_context *ctx, const texres__pixels *px, bool lossless, int quality,
                                        const char *name, uint8_t **out_data, size_t *out_size)
{
    if (px->bytes_per_channel != 1 || px->channels < 1 || px->channels > 4)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: WebP holds 8-bit pixels only", name);
    if (px->width < 1 || px->height < 1 || px->width > WEBP_MAX_DIMENSION || px->height > WEBP_MAX_DIMENSION)
        return texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: %dx%d is over WebP's %d per side", name, px->width,
                             px->height, WEBP_MAX_DIMENSION);
    if (quality < 1 || quality > 100)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: WebP quality %d is not in 1..100", name, quality);
    bool alpha = px->channels == 2 || px->channels == 4;
    int oc = alpha ? 4 : 3;
    size_t n = (size_t)px->width * (size_t)px->height;
    uint8_t *rgb = NULL; /* gray expands to RGB: WebP has no gray */
    const uint8_t *src = px->data;
    if (px->channels < 3) {
        rgb = texres__alloc(ctx, n * (size_t)oc);
        if (!rgb)
            return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", name);
        for (size_t i = 0; i < n; i++) {
            const uint8_t *s = src + i * (size_t)px->channels;
            uint8_t *d = rgb + i * (size_t)oc;
            d[0] = d[1] = d[2] = s[0];
            if (alpha)
                d[3] = s[1];
        }
        src = rgb;
    }
    texres_result r = TEXRES_OK;
    WebPConfig config;
    WebPPicture pic;
    WebPMemoryWriter wr;
    WebPMemoryWriterInit(&wr);
    if (!WebPConfigInit(&config) || !WebPPictureInit(&pic)) {
        texres__free(ctx, rgb);
        return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED, "%s: libwebp version mismatch", name);
    }
    /* Lossless: effort 75 at method 4 (libwebp's middle; 6 is several times
     * slower for a few percent); exact keeps the colour under alpha 0, which
     * data and normal maps need. Lossy: the given quality, alpha lossless. */
    config.lossless = lossless;
    config.quality = lossless ? 75 : (float)quality;
    config.method = 4;
    config.exact = 1;
    config.alpha_quality = 100;
    config.thread_level = 0; /* the bake runs images on its own threads */
    pic.use_argb = lossless;
    pic.width = px->width;
    pic.height = px->height;
    pic.writer = WebPMemoryWrite;
    pic.custom_ptr = &wr;
    int stride = px->width * oc;
    int imported = alpha ? WebPPictureImportRGBA(&pic, src, stride) : WebPPictureImportRGB(&pic, src, stride);
    if (!imported) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", name);
    } else if (!WebPEncode(&config, &pic)) {
        r = pic.error_code == VP8_ENC_ERROR_OUT_OF_MEMORY
                ? texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", name)
                : texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: WebP encoding failed (libwebp error %d)", name,
                                (int)pic.error_code);
    } else {
        uint8_t *o = texres__alloc(ctx, wr.size ? wr.size : 1);
        if (!o) {
            r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", name);
        } else {
            memcpy(o, wr.mem, wr.size);
            *out_data = o;
            *out_size = wr.size;
        }
    }
    WebPPictureFree(&pic);
    WebPMemoryWriterClear(&wr);
    texres__free(ctx, rgb);
    return r;
}
