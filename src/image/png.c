/* PNG through libpng: the public 8-bit writer and the private decoder.
 * Invariants: libpng's errors never escape as longjmps past this file (each
 * setjmp lives in a small function whose caller owns every resource); a
 * failed save leaves nothing at the target path nor a temporary beside it. */
#include "png.h"

#include <png.h>

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

/* Fast deflate: these are big images, written once and read by renderers;
 * level 3 is close to level 6's size at a fraction of its time. */
#define PNG_ZLIB_LEVEL 3

/* Per-call state shared with libpng's callbacks. It lives in the frame of the
 * function that calls the setjmp helper, so its fields keep their values
 * after a longjmp. */
typedef struct png_job {
    texres_context *ctx;
    const char *path;
    FILE *file;
    png_structp png;
    png_infop info;
    uint8_t *pixels;
    png_bytep *rows;
    bool out_of_memory;
    bool over_limit;
    char message[256];
} png_job;

static void on_error(png_structp png, png_const_charp msg)
{
    png_job *j = png_get_error_ptr(png);
    snprintf(j->message, sizeof j->message, "%s", msg ? msg : "libpng error");
    png_longjmp(png, 1);
}

static void on_warning(png_structp png, png_const_charp msg)
{
    png_job *j = png_get_error_ptr(png);
    texres__log(j->ctx, TEXRES_LOG_DEBUG, "%s: libpng: %s", j->path, msg ? msg : "");
}

static png_voidp on_malloc(png_structp png, png_alloc_size_t size)
{
    png_job *j = png_get_mem_ptr(png);
    void *p = texres__alloc(j->ctx, size);
    if (!p)
        j->out_of_memory = true;
    return p;
}

static void on_free(png_structp png, png_voidp ptr)
{
    png_job *j = png_get_mem_ptr(png);
    texres__free(j->ctx, ptr);
}

static bool size_ok(const texres_context *ctx, uint64_t w, uint64_t h)
{
    return w >= 1 && h >= 1 && w <= ctx->limits.max_image_side && h <= ctx->limits.max_image_side &&
           w * h <= ctx->limits.max_image_texels && w <= PNG_UINT_31_MAX && h <= PNG_UINT_31_MAX;
}

/* ------------------------------------------------------------------ save */

/* 0 on success, -1 after a libpng error (message in j->message). */
static int write_png(png_job *j, const texres_image *img)
{
    if (setjmp(png_jmpbuf(j->png)))
        return -1;
    static const int color_types[5] = {0, PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA, PNG_COLOR_TYPE_RGB,
                                       PNG_COLOR_TYPE_RGB_ALPHA};
    png_init_io(j->png, j->file);
    /* Our limits, not libpng's default 1e6 cap, decide what is too large. */
    png_set_user_limits(j->png, PNG_UINT_31_MAX, PNG_UINT_31_MAX);
    png_set_compression_level(j->png, PNG_ZLIB_LEVEL);
    png_set_IHDR(j->png, j->info, (png_uint_32)img->width, (png_uint_32)img->height, 8, color_types[img->channels],
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(j->png, j->info);
    size_t stride = (size_t)img->width * (size_t)img->channels;
    for (int y = 0; y < img->height; y++)
        png_write_row(j->png, img->pixels + (size_t)y * stride);
    png_write_end(j->png, NULL);
    return 0;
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
    if (!size_ok(ctx, (uint64_t)img->width, (uint64_t)img->height))
        return texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: image size %dx%d is over the limits", path, img->width,
                             img->height);
    size_t row;
    if (!texres__mul_ok((size_t)img->width, (size_t)img->channels, &row) || row > PNG_UINT_31_MAX)
        return texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: rows of %dx%d bytes are too long", path, img->width,
                             img->channels);

    size_t n = strlen(path) + 32;
    char *tmp = texres__alloc(ctx, n);
    if (!tmp)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", path);
    snprintf(tmp, n, "%s.tmp.%ld", path, (long)getpid());

    texres_result r = TEXRES_OK;
    png_job j = {.ctx = ctx, .path = path};
    j.file = fopen(tmp, "wb");
    if (!j.file) {
        r = texres__error(ctx, TEXRES_ERROR_IO, "%s: %s", path, strerror(errno));
        goto fail;
    }
    j.png = png_create_write_struct_2(PNG_LIBPNG_VER_STRING, &j, on_error, on_warning, &j, on_malloc, on_free);
    if (j.png)
        j.info = png_create_info_struct(j.png);
    if (!j.png || !j.info) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", path);
        goto fail;
    }
    if (write_png(&j, img) != 0) {
        r = j.out_of_memory ? texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", path)
                            : texres__error(ctx, TEXRES_ERROR_IO, "%s: writing PNG failed: %s", path, j.message);
        goto fail;
    }
    png_destroy_write_struct(&j.png, &j.info);
    int bad = fflush(j.file) != 0 || ferror(j.file);
    int err = errno;
    bad |= fclose(j.file) != 0;
    j.file = NULL;
    if (bad) {
        r = texres__error(ctx, TEXRES_ERROR_IO, "%s: write failed: %s", path, strerror(err ? err : errno));
        goto fail;
    }
    if (rename(tmp, path) != 0) {
        r = texres__error(ctx, TEXRES_ERROR_IO, "%s: rename failed: %s", path, strerror(errno));
        goto fail;
    }
    texres__free(ctx, tmp);
    return TEXRES_OK;

fail:
    if (j.png)
        png_destroy_write_struct(&j.png, j.info ? &j.info : NULL);
    if (j.file) {
        fclose(j.file);
    }
    remove(tmp); /* harmless when it was never created */
    texres__free(ctx, tmp);
    return r;
}

/* ------------------------------------------------------------------ load */

/* 0 on success, -1 after a libpng error or a refused size. Allocations go to
 * j->pixels / j->rows so the caller frees them on either path. */
static int read_png(png_job *j, texres_image *out)
{
    if (setjmp(png_jmpbuf(j->png)))
        return -1;
    png_init_io(j->png, j->file);
    png_set_sig_bytes(j->png, 8);
    png_set_user_limits(j->png, PNG_UINT_31_MAX, PNG_UINT_31_MAX);
    png_read_info(j->png, j->info);
    png_uint_32 w = 0, h = 0;
    int depth = 0, color = 0, interlace = 0;
    png_get_IHDR(j->png, j->info, &w, &h, &depth, &color, &interlace, NULL, NULL);
    if (!size_ok(j->ctx, w, h)) {
        j->over_limit = true;
        snprintf(j->message, sizeof j->message, "image size %lux%lu is over the limits", (unsigned long)w,
                 (unsigned long)h);
        return -1;
    }
    png_set_expand(j->png); /* palette -> RGB, gray < 8 bits -> 8, tRNS -> alpha */
    png_set_scale_16(j->png);
    png_set_interlace_handling(j->png);
    png_read_update_info(j->png, j->info);
    int channels = png_get_channels(j->png, j->info);
    size_t rowbytes = png_get_rowbytes(j->png, j->info);
    if (channels < 1 || channels > 4 || png_get_bit_depth(j->png, j->info) != 8 || rowbytes != (size_t)w * channels) {
        snprintf(j->message, sizeof j->message, "unexpected layout after conversion (%d channels, %zu bytes a row)",
                 channels, rowbytes);
        return -1;
    }
    size_t total;
    if (!texres__mul_ok(rowbytes, h, &total)) {
        j->over_limit = true;
        snprintf(j->message, sizeof j->message, "image too large");
        return -1;
    }
    j->pixels = texres__alloc(j->ctx, total);
    j->rows = texres__calloc(j->ctx, h, sizeof *j->rows);
    if (!j->pixels || !j->rows) {
        j->out_of_memory = true;
        return -1;
    }
    for (png_uint_32 y = 0; y < h; y++)
        j->rows[y] = j->pixels + (size_t)y * rowbytes;
    png_read_image(j->png, j->rows);
    png_read_end(j->png, NULL);
    out->width = (int)w;
    out->height = (int)h;
    out->channels = channels;
    return 0;
}

texres_result texres__png_load(texres_context *ctx, const char *path, texres_image *out)
{
    if (!ctx)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    if (!path || !out)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "texres__png_load: NULL argument");
    texres_result r = TEXRES_OK;
    texres_image img = {0};
    png_job j = {.ctx = ctx, .path = path};
    j.file = fopen(path, "rb");
    if (!j.file)
        return texres__error(ctx, TEXRES_ERROR_IO, "%s: %s", path, strerror(errno));
    uint8_t sig[8];
    size_t got = fread(sig, 1, sizeof sig, j.file);
    if (got != sizeof sig || png_sig_cmp(sig, 0, sizeof sig) != 0) {
        r = ferror(j.file) ? texres__error(ctx, TEXRES_ERROR_IO, "%s: read failed", path)
                           : texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: not a PNG file", path);
        goto done;
    }
    j.png = png_create_read_struct_2(PNG_LIBPNG_VER_STRING, &j, on_error, on_warning, &j, on_malloc, on_free);
    if (j.png)
        j.info = png_create_info_struct(j.png);
    if (!j.png || !j.info) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", path);
        goto done;
    }
    if (read_png(&j, &img) != 0) {
        if (j.out_of_memory)
            r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", path);
        else if (j.over_limit)
            r = texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: %s", path, j.message);
        else
            r = texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: bad PNG: %s", path, j.message);
        goto done;
    }
    img.pixels = j.pixels;
    j.pixels = NULL;
    *out = img;
done:
    if (j.png)
        png_destroy_read_struct(&j.png, j.info ? &j.info : NULL, NULL);
    texres__free(ctx, j.pixels);
    texres__free(ctx, j.rows);
    fclose(j.file);
    return r;
}
