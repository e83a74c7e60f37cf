/* Private image codecs: decoding PNG (8/16-bit) and JPEG into interleaved
 * sample buffers, and encoding them back (PNG 8/16-bit, JPEG) into memory.
 * Invariant: sizes are checked against ctx->limits from the header, before
 * any pixel memory is allocated; libpng/libjpeg errors never escape as
 * longjmps past decode.c. */
#ifndef TEXRES_IMAGE_DECODE_H
#define TEXRES_IMAGE_DECODE_H

#include "image.h"

/* Decoded pixels: width*height*channels samples, interleaved (gray, gray+alpha,
 * RGB, RGBA), rows tightly packed, top row first. Sample type by
 * bytes_per_channel: 1 = uint8_t, 2 = uint16_t (host byte order), 4 = float.
 * data is allocated through the context; free it with texres__pixels_free. */
typedef struct texres__pixels {
    int width, height;
    int channels;            /* 1..4 */
    int bytes_per_channel;   /* 1, 2 or 4 */
    texres__image_format format; /* what it was decoded from (UNKNOWN when made in memory) */
    void *data;
} texres__pixels;

/* Allocates px->data for px's width/height/channels/bytes_per_channel
 * (checked against the limits). name is for the error message. */
texres_result texres__pixels_alloc(texres_context *ctx, texres__pixels *px, const char *name);
/* Frees px->data and zeroes px; NULL or empty does nothing. */
void texres__pixels_free(texres_context *ctx, texres__pixels *px);

/* Decodes an encoded PNG, JPEG, WebP or EXR image held in memory. PNG: palette and tRNS
 * expanded to RGB(A), gray below 8 bits expanded to 8, 16-bit kept as 16-bit.
 * JPEG: gray stays 1 channel, YCbCr becomes RGB; CMYK is unsupported; the
 * pixels are turned upright by the EXIF orientation (APP1, 1-8), so the
 * size is the probe's (swapped for orientations 5-8).
 * Colour values are returned as stored (sRGB-encoded or data), with no
 * gamma or ICC conversion. On failure *out is untouched and the context's
 * error reads "<name>: <why>": TEXRES_ERROR_INVALID_DATA for a malformed
 * image, TEXRES_ERROR_UNSUPPORTED for another format (KTX2),
 * TEXRES_ERROR_LIMIT when the size breaks ctx->limits,
 * TEXRES_ERROR_OUT_OF_MEMORY. Thread-safe for distinct contexts; with one
 * context only the error message is shared. */
texres_result texres__image_decode(texres_context *ctx, const uint8_t *data, size_t size, const char *name,
                                   texres__pixels *out);
/* Same for a file (at most limits.max_file_bytes); TEXRES_ERROR_IO when it
 * cannot be read. */
texres_result texres__image_decode_file(texres_context *ctx, const char *path, texres__pixels *out);

/* Encoders into a buffer allocated through ctx (*out_data, free with
 * texres__free). PNG takes 8- or 16-bit pixels; zlib level 3 (a fast level:
 * these images are written once, read by renderers). */
texres_result texres__image_encode_png(texres_context *ctx, const texres__pixels *px, const char *name,
                                       uint8_t **out_data, size_t *out_size);
/* JPEG takes 8-bit gray or RGB (an alpha channel is refused); quality 1..100;
 * full_chroma: 4:4:4 (for normal and data maps, where chroma subsampling
 * mixes unrelated channels), else libjpeg's 4:2:0. */
texres_result texres__image_encode_jpeg(texres_context *ctx, const texres__pixels *px, int quality, bool full_chroma,
                                        const char *name, uint8_t **out_data, size_t *out_size);

/* px as RGBA8, what a renderer's 8-bit texture holds: gray becomes R=G=B,
 * a missing alpha is 255, 16-bit and float samples are scaled and clamped
 * to [0, 1]. Allocated through ctx; NULL when out of memory. */
uint8_t *texres__pixels_to_rgba8(texres_context *ctx, const texres__pixels *px);

/* The alpha channel of an image alone, box-averaged over blocks of
 * 2^shift x 2^shift texels (edge blocks average what they hold), for alpha
 * masks: width/height are the reduced size (ceil(W/2^shift) x
 * ceil(H/2^shift)), alpha is width*height bytes, top row first, allocated
 * through ctx (free with texres__free). Non-interlaced PNG is read row by
 * row (no full-size buffer); JPEG and PNG without an alpha channel or tRNS
 * give alpha == NULL (opaque) without decoding a pixel; anything else is
 * decoded whole first. 16-bit alpha keeps its high byte, float alpha is
 * clamped to [0, 1]. Failures as texres__image_decode. */
typedef struct texres__alpha_pixels {
    int width, height;       /* reduced */
    int src_width, src_height; /* the image's own */
    uint8_t *alpha;          /* NULL: opaque everywhere */
} texres__alpha_pixels;

texres_result texres__image_decode_alpha(texres_context *ctx, const uint8_t *data, size_t size, const char *name,
                                         int shift, texres__alpha_pixels *out);

/* WebP (webp.c): a still image decoded to 8-bit RGB or RGBA (animations
 * are unsupported); encoded from 8-bit pixels (gray expanded to RGB),
 * lossless (exact: colour under alpha 0 kept) or lossy at quality 1..100
 * with lossless alpha. is_lossless: the bitstream is VP8L. */
texres_result texres__webp_decode(texres_context *ctx, const uint8_t *data, size_t size, const char *name,
                                  texres__pixels *out);
bool texres__webp_is_lossless(const uint8_t *data, size_t size);
texres_result texres__image_encode_webp(texres_context *ctx, const texres__pixels *px, bool lossless, int quality,
                                        const char *name, uint8_t **out_data, size_t *out_size);

/* OpenEXR (exr.c): decoded to float RGBA (linear, as stored); encoded from
 * float pixels as half RGBA (or RGB), ZIP-compressed. texres__exr_check is
 * the decode's first step alone: the header held to the limits and to what
 * the file's length can hold, nothing allocated. */
texres_result texres__exr_check(texres_context *ctx, const uint8_t *data, size_t size, const char *name);
texres_result texres__exr_decode(texres_context *ctx, const uint8_t *data, size_t size, const char *name,
                                 texres__pixels *out);
texres_result texres__image_encode_exr(texres_context *ctx, const texres__pixels *px, const char *name,
                                       uint8_t **out_data, size_t *out_size);

#endif
