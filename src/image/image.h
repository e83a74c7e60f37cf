/* Private image layer: reading sizes and formats from file headers without
 * decoding pixels (what the estimate needs), and writing PNG. */
#ifndef TEXRES_IMAGE_H
#define TEXRES_IMAGE_H

#include "../core/core.h"

typedef enum texres__image_format {
    TEXRES__IMAGE_UNKNOWN = 0,
    TEXRES__IMAGE_PNG,
    TEXRES__IMAGE_JPEG,
    TEXRES__IMAGE_WEBP,
    TEXRES__IMAGE_EXR,
    TEXRES__IMAGE_KTX2,
} texres__image_format;

typedef struct texres__image_info {
    texres__image_format format;
    int width, height;
    int channels;          /* as stored: 1..4 */
    int bytes_per_channel; /* 1 (8-bit), 2 (16-bit or half), 4 (float) */
    /* JPEG: the EXIF orientation (1-8, 1 without one); width and height are
     * the picture as shown, after it (swapped for 5-8). Else 1. */
    int orientation;
} texres__image_info;

/* The orientation in an APP1 segment's payload (from "Exif\0\0"): 1-8, or
 * 1 when there is none or the segment is malformed. Reads only seg[0..n). */
int texres__exif_orientation(const uint8_t *seg, size_t n);

/* Reads the header of an encoded image held in memory. name is used in
 * error messages ("<name>: <what>"). Fails with TEXRES_ERROR_INVALID_DATA on
 * a truncated or inconsistent header, TEXRES_ERROR_UNSUPPORTED on an unknown
 * format, TEXRES_ERROR_LIMIT when the size breaks ctx->limits. */
texres_result texres__image_probe(texres_context *ctx, const uint8_t *data, size_t size, const char *name,
                                  texres__image_info *out);
/* Same for a file; reads only as much of it as the header needs. */
texres_result texres__image_probe_file(texres_context *ctx, const char *path, texres__image_info *out);

#endif
