/* PNG (libpng) and JPEG (libjpeg) decoding and encoding in memory.
 * Invariants: each library's setjmp lives in a small function whose caller
 * owns every resource, so an error frees everything; no pixel memory is
 * allocated before the header's size passed ctx->limits. */
#include "decode.h"

#include <png.h>
#include <zlib.h>
/* jpeglib.h needs FILE and size_t declared first */
#include <stdio.h>
#include <jpeglib.h>
#include <jerror.h>

#include <limits.h>
#include <math.h>
#include <setjmp.h>
#include <stdlib.h>
#include <string.h>

#define PNG_ZLIB_LEVEL 3
/* libpng's cap on one chunk's allocation (text, iCCP, unknown chunks and
 * their decompressed forms) and on the number of ancillary chunks kept */
#define PNG_CHUNK_MAX ((png_alloc_size_t)16 << 20)
#define PNG_CHUNK_COUNT_MAX 1000
/* Most pixel data an encoded byte can stand for: deflate expands at most
 * 1032:1; Huffman-coded JPEG needs at least one bit per 8x8 block of a
 * full-resolution component (512 pixels a byte); arithmetic coding less. */
#define PNG_RATIO_MAX 1040
#define JPEG_PIXELS_PER_BYTE 1024
#define JPEG_ARITH_PIXELS_PER_BYTE 65536

static bool size_ok(const texres_context *ctx, uint64_t w, uint64_t h)
{
    return w >= 1 && h >= 1 && w <= ctx->limits.max_image_side && h <= ctx->limits.max_image_side &&
           w * h <= ctx->limits.max_image_texels && w <= 0x7fffffff && h <= 0x7fffffff;
}

static texres_result limit_error(texres_context *ctx, const char *name, uint64_t w, uint64_t h)
{
    return texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: image size %llux%llu is over the limits (side %u, %llu texels)",
                         name, (unsigned long long)w, (unsigned long long)h, ctx->limits.max_image_side,
                         (unsigned long long)ctx->limits.max_image_texels);
}

texres_result texres__pixels_alloc(texres_context *ctx, texres__pixels *px, const char *name)
{
    if (px->channels < 1 || px->channels > 4 ||
        !(px->bytes_per_channel == 1 || px->bytes_per_channel == 2 || px->bytes_per_channel == 4))
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: bad pixel layout (%d channels of %d bytes)", name,
                             px->channels, px->bytes_per_channel);
    if (!size_ok(ctx, (uint64_t)(px->width > 0 ? px->width : 0), (uint64_t)(px->height > 0 ? px->height : 0)))
        return limit_error(ctx, name, (uint64_t)(px->width > 0 ? px->width : 0),
                           (uint64_t)(px->height > 0 ? px->height : 0));
    size_t n;
    if (!texres__mul_ok((size_t)px->width, (size_t)px->height, &n) ||
        !texres__mul_ok(n, (size_t)px->channels * (size_t)px->bytes_per_channel, &n))
        return limit_error(ctx, name, (uint64_t)px->width, (uint64_t)px->height);
    px->data = texres__alloc(ctx, n ? n : 1);
    if (!px->data)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory for %dx%d pixels", name, px->width,
                             px->height);
    texres__advise_huge_pages(px->data, n); /* its writer fills it once through */
    return TEXRES_OK;
}

void texres__pixels_free(texres_context *ctx, texres__pixels *px)
{
    if (!px)
        return;
    texres__free(ctx, px->data);
    memset(px, 0, sizeof *px);
}

/* A growable output buffer for the encoders. */
typedef struct membuf {
    texres_context *ctx;
    uint8_t *data;
    size_t size, cap;
    bool failed;
} membuf;

static bool membuf_reserve(membuf *m, size_t extra)
{
    if (m->failed)
        return false;
    if (extra > SIZE_MAX - m->size) {
        m->failed = true;
        return false;
    }
    if (m->size + extra <= m->cap)
        return true;
    size_t cap = m->cap ? m->cap : 65536;
    while (cap < m->size + extra)
        cap = cap > SIZE_MAX / 2 ? m->size + extra : cap * 2;
    uint8_t *p = texres__realloc(m->ctx, m->data, cap);
    if (!p) {
        m->failed = true;
        return false;
    }
    m->data = p;
    m->cap = cap;
    return true;
}

/* ------------------------------------------------------------------ PNG */

typedef struct png_job {
    texres_context *ctx;
    const char *name;
    png_structp png;
    png_infop info;
    const uint8_t *src;
    size_t src_size, src_pos;
    membuf out;
    texres__pixels px;
    png_bytep *rows;
    uint32_t chunk_length; /* of the last chunk header read */
    bool out_of_memory, over_limit, truncated;
    char message[256];
} png_job;

static void png_on_error(png_structp png, png_const_charp msg)
{
    png_job *j = png_get_error_ptr(png);
    snprintf(j->message, sizeof j->message, "%s", msg ? msg : "libpng error");
    png_longjmp(png, 1);
}

static void png_on_warning(png_structp png, png_const_charp msg)
{
    png_job *j = png_get_error_ptr(png);
    /* libpng reports a chunk over png_set_chunk_malloc_max as a benign
     * error and then allocates it anyway: a chunk longer than what is left
     * of the file is truncation, an error before that allocation */
    if (msg && strstr(msg, "chunk data is too large") && j->chunk_length > j->src_size - j->src_pos) {
        snprintf(j->message, sizeof j->message, "chunk of %u bytes runs past the end of the file (truncated?)",
                 j->chunk_length);
        png_longjmp(png, 1);
    }
    texres__log(j->ctx, TEXRES_LOG_DEBUG, "%s: libpng: %s", j->name, msg ? msg : "");
}

static png_voidp png_on_malloc(png_structp png, png_alloc_size_t size)
{
    png_job *j = png_get_mem_ptr(png);
    void *p = texres__alloc(j->ctx, size);
    if (!p)
        j->out_of_memory = true;
    return p;
}

static void png_on_free(png_structp png, png_voidp ptr)
{
    png_job *j = png_get_mem_ptr(png);
    texres__free(j->ctx, ptr);
}

static void png_on_read(png_structp png, png_bytep out, size_t n)
{
    png_job *j = png_get_io_ptr(png);
    if (n > j->src_size - j->src_pos) {
        j->truncated = true;
        png_error(png, "truncated PNG data");
    }
    memcpy(out, j->src + j->src_pos, n);
    j->src_pos += n;
    if (n == 8) /* a chunk header: length, type */
        j->chunk_length = (uint32_t)out[0] << 24 | (uint32_t)out[1] << 16 | (uint32_t)out[2] << 8 | out[3];
}

static void png_on_write(png_structp png, png_bytep data, size_t n)
{
    png_job *j = png_get_io_ptr(png);
    if (!membuf_reserve(&j->out, n)) {
        j->out_of_memory = true;
        png_error(png, "out of memory");
    }
    memcpy(j->out.data + j->out.size, data, n);
    j->out.size += n;
}

static void png_on_flush(png_structp png) { (void)png; }

static bool little_endian(void)
{
    const uint16_t one = 1;
    return *(const uint8_t *)&one == 1;
}

/* 0 on success, -1 after a libpng error or a refused size. */
static int png_read(png_job *j)
{
    if (setjmp(png_jmpbuf(j->png))) {
        /* cut short after its pixels were allocated: the rows it has, the rest black */
        if (j->truncated && j->ctx->allow_truncated && j->px.data && j->rows) {
            texres__log(j->ctx, TEXRES_LOG_WARNING, "%s: truncated PNG: the missing pixels are black", j->name);
            return 0;
        }
        return -1;
    }
    png_set_read_fn(j->png, j, png_on_read);
    png_set_user_limits(j->png, PNG_UINT_31_MAX, PNG_UINT_31_MAX);
    png_set_chunk_malloc_max(j->png, PNG_CHUNK_MAX);
    png_set_chunk_cache_max(j->png, PNG_CHUNK_COUNT_MAX);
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
    /* the filtered rows as stored, which the file's bytes must inflate to */
    uint64_t raw = ((uint64_t)w * png_get_channels(j->png, j->info) * (uint64_t)depth + 7) / 8 + 1;
    if (raw * h / PNG_RATIO_MAX > j->src_size) {
        snprintf(j->message, sizeof j->message, "%lux%lu pixels cannot come from %zu bytes (truncated?)",
                 (unsigned long)w, (unsigned long)h, j->src_size);
        return -1;
    }
    png_set_expand(j->png); /* palette -> RGB, gray < 8 bits -> 8, tRNS -> alpha */
    if (depth == 16 && little_endian())
        png_set_swap(j->png);
    png_set_interlace_handling(j->png);
    png_read_update_info(j->png, j->info);
    int channels = png_get_channels(j->png, j->info);
    int bits = png_get_bit_depth(j->png, j->info);
    size_t rowbytes = png_get_rowbytes(j->png, j->info);
    if (channels < 1 || channels > 4 || !(bits == 8 || bits == 16) ||
        rowbytes != (size_t)w * (size_t)channels * (size_t)(bits / 8)) {
        snprintf(j->message, sizeof j->message, "unexpected layout after conversion (%d channels of %d bits)",
                 channels, bits);
        return -1;
    }
    j->px.width = (int)w;
    j->px.height = (int)h;
    j->px.channels = channels;
    j->px.bytes_per_channel = bits / 8;
    j->px.format = TEXRES__IMAGE_PNG;
    size_t total;
    if (!texres__mul_ok(rowbytes, h, &total)) {
        j->over_limit = true;
        snprintf(j->message, sizeof j->message, "image too large");
        return -1;
    }
    j->px.data = j->ctx->allow_truncated ? texres__calloc(j->ctx, 1, total) : texres__alloc(j->ctx, total);
    j->rows = texres__calloc(j->ctx, h, sizeof *j->rows);
    if (!j->px.data || !j->rows) {
        j->out_of_memory = true;
        return -1;
    }
    texres__advise_huge_pages(j->px.data, total); /* the decoder fills it once through */
    for (png_uint_32 y = 0; y < h; y++)
        j->rows[y] = (png_bytep)j->px.data + (size_t)y * rowbytes;
    png_read_image(j->png, j->rows);
    png_read_end(j->png, NULL);
    return 0;
}

static texres_result decode_png(texres_context *ctx, const uint8_t *data, size_t size, const char *name,
                                texres__pixels *out)
{
    texres_result r = TEXRES_OK;
    png_job j = {.ctx = ctx, .name = name, .src = data, .src_size = size};
    j.png = png_create_read_struct_2(PNG_LIBPNG_VER_STRING, &j, png_on_error, png_on_warning, &j, png_on_malloc,
                                     png_on_free);
    if (j.png)
        j.info = png_create_info_struct(j.png);
    if (!j.png || !j.info) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", name);
        goto done;
    }
    if (png_read(&j) != 0) {
        if (j.out_of_memory)
            r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", name);
        else if (j.over_limit)
            r = limit_error(ctx, name, (uint64_t)png_get_image_width(j.png, j.info),
                            (uint64_t)png_get_image_height(j.png, j.info));
        else
            r = texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: bad PNG: %s", name, j.message);
        goto done;
    }
    *out = j.px;
    j.px.data = NULL;
done:
    if (j.png)
        png_destroy_read_struct(&j.png, j.info ? &j.info : NULL, NULL);
    texres__free(ctx, j.px.data);
    texres__free(ctx, j.rows);
    return r;
}

static int png_write(png_job *j, const texres__pixels *px)
{
    if (setjmp(png_jmpbuf(j->png)))
        return -1;
    static const int color_types[5] = {0, PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA, PNG_COLOR_TYPE_RGB,
                                       PNG_COLOR_TYPE_RGB_ALPHA};
    png_set_write_fn(j->png, j, png_on_write, png_on_flush);
    png_set_user_limits(j->png, PNG_UINT_31_MAX, PNG_UINT_31_MAX);
    png_set_compression_level(j->png, PNG_ZLIB_LEVEL);
    png_set_IHDR(j->png, j->info, (png_uint_32)px->width, (png_uint_32)px->height, px->bytes_per_channel * 8,
                 color_types[px->channels], PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(j->png, j->info);
    if (px->bytes_per_channel == 2 && little_endian())
        png_set_swap(j->png);
    size_t stride = (size_t)px->width * (size_t)px->channels * (size_t)px->bytes_per_channel;
    for (int y = 0; y < px->height; y++)
        png_write_row(j->png, (png_const_bytep)px->data + (size_t)y * stride);
    png_write_end(j->png, NULL);
    return 0;
}

texres_result texres__image_encode_png(texres_context *ctx, const texres__pixels *px, const char *name,
                                       uint8_t **out_data, size_t *out_size)
{
    if (!px || !px->data || px->channels < 1 || px->channels > 4 ||
        !(px->bytes_per_channel == 1 || px->bytes_per_channel == 2))
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: PNG takes 1 to 4 channels of 8 or 16 bits",
                             name);
    if (!size_ok(ctx, (uint64_t)(px->width > 0 ? px->width : 0), (uint64_t)(px->height > 0 ? px->height : 0)))
        return limit_error(ctx, name, (uint64_t)(px->width > 0 ? px->width : 0),
                           (uint64_t)(px->height > 0 ? px->height : 0));
    texres_result r = TEXRES_OK;
    png_job j = {.ctx = ctx, .name = name, .out = {.ctx = ctx}};
    j.png = png_create_write_struct_2(PNG_LIBPNG_VER_STRING, &j, png_on_error, png_on_warning, &j, png_on_malloc,
                                      png_on_free);
    if (j.png)
        j.info = png_create_info_struct(j.png);
    if (!j.png || !j.info) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", name);
        goto done;
    }
    if (png_write(&j, px) != 0) {
        r = j.out_of_memory ? texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", name)
                            : texres__error(ctx, TEXRES_ERROR_IO, "%s: encoding PNG failed: %s", name, j.message);
        goto done;
    }
    *out_data = j.out.data;
    *out_size = j.out.size;
    j.out.data = NULL;
done:
    if (j.png)
        png_destroy_write_struct(&j.png, j.info ? &j.info : NULL);
    texres__free(ctx, j.out.data);
    return r;
}

/* ------------------------------------------------------------------ JPEG */

typedef struct jpeg_job {
    struct jpeg_error_mgr err; /* first: libjpeg hands back this pointer */
    jmp_buf jump;
    texres_context *ctx;
    const char *name;
    struct jpeg_decompress_struct d;
    struct jpeg_compress_struct c;
    struct jpeg_destination_mgr dest;
    membuf out;
    texres__pixels px;
    bool over_limit, unsupported, out_of_memory, truncated_said;
    char message[JMSG_LENGTH_MAX + 64];
} jpeg_job;

static void jpeg_on_error(j_common_ptr cinfo)
{
    jpeg_job *j = (jpeg_job *)cinfo->err;
    char buf[JMSG_LENGTH_MAX];
    (*cinfo->err->format_message)(cinfo, buf);
    snprintf(j->message, sizeof j->message, "%s", buf);
    longjmp(j->jump, 1);
}

static void jpeg_on_message(j_common_ptr cinfo, int level)
{
    jpeg_job *j = (jpeg_job *)cinfo->err;
    if (level < 0 && cinfo->err->msg_code == JWRN_JPEG_EOF) { /* truncated: an error, not a warning */
        if (j->ctx->allow_truncated) {
            if (!j->truncated_said)
                texres__log(j->ctx, TEXRES_LOG_WARNING, "%s: truncated JPEG: the missing part is grey", j->name);
            j->truncated_said = true;
            cinfo->err->num_warnings++; /* the corrupt-data warnings that follow are this one */
            return; /* libjpeg goes on as if the data ended there */
        }
        snprintf(j->message, sizeof j->message, "premature end of JPEG data (truncated)");
        longjmp(j->jump, 1);
    }
    if (level < 0 && cinfo->err->num_warnings++ == 0) { /* a corrupt-data warning: say it once */
        char buf[JMSG_LENGTH_MAX];
        (*cinfo->err->format_message)(cinfo, buf);
        texres__log(j->ctx, TEXRES_LOG_WARNING, "%s: libjpeg: %s", j->name, buf);
    }
}

static int jpeg_read(jpeg_job *j, const uint8_t *data, size_t size)
{
    if (setjmp(j->jump))
        return -1;
    jpeg_create_decompress(&j->d);
    /* libjpeg-turbo's jpeg_mem_src takes an unsigned long size */
    jpeg_mem_src(&j->d, (const unsigned char *)data, (unsigned long)size);
    jpeg_read_header(&j->d, TRUE);
    if (!size_ok(j->ctx, j->d.image_width, j->d.image_height)) {
        j->over_limit = true;
        return -1;
    }
    uint64_t pixels = (uint64_t)j->d.image_width * j->d.image_height;
    uint64_t per_byte = j->d.arith_code ? JPEG_ARITH_PIXELS_PER_BYTE : JPEG_PIXELS_PER_BYTE;
    if (pixels / per_byte > size) {
        snprintf(j->message, sizeof j->message, "%ux%u pixels cannot come from %zu bytes (truncated?)",
                 (unsigned)j->d.image_width, (unsigned)j->d.image_height, size);
        return -1;
    }
    /* libjpeg's own working memory (a progressive image's coefficients:
     * at most 6 bytes a pixel), past which it fails instead of allocating */
    uint64_t work = pixels * 8 + ((uint64_t)64 << 20);
    j->d.mem->max_memory_to_use = work > (uint64_t)LONG_MAX ? LONG_MAX : (long)work;
    switch (j->d.jpeg_color_space) {
    case JCS_GRAYSCALE:
        j->d.out_color_space = JCS_GRAYSCALE;
        break;
    case JCS_YCbCr:
    case JCS_RGB:
        j->d.out_color_space = JCS_RGB;
        break;
    default:
        j->unsupported = true;
        snprintf(j->message, sizeof j->message, "JPEG colour space %d (CMYK/YCCK) is not supported",
                 (int)j->d.jpeg_color_space);
        return -1;
    }
    j->d.dct_method = JDCT_ISLOW;
    jpeg_start_decompress(&j->d);
    int ch = j->d.output_components;
    if (ch != 1 && ch != 3) {
        snprintf(j->message, sizeof j->message, "unexpected %d output components", ch);
        return -1;
    }
    j->px.width = (int)j->d.output_width;
    j->px.height = (int)j->d.output_height;
    j->px.channels = ch;
    j->px.bytes_per_channel = 1;
    j->px.format = TEXRES__IMAGE_JPEG;
    size_t total;
    if (!texres__mul_ok((size_t)j->px.width * (size_t)ch, (size_t)j->px.height, &total)) {
        j->over_limit = true;
        return -1;
    }
    j->px.data = texres__alloc(j->ctx, total);
    if (!j->px.data) {
        j->out_of_memory = true;
        return -1;
    }
    texres__advise_huge_pages(j->px.data, total); /* the decoder fills it once through */
    size_t stride = (size_t)j->px.width * (size_t)ch;
    while (j->d.output_scanline < j->d.output_height) {
        JSAMPROW row = (JSAMPROW)j->px.data + (size_t)j->d.output_scanline * stride;
        jpeg_read_scanlines(&j->d, &row, 1);
    }
    jpeg_finish_decompress(&j->d);
    return 0;
}

/* The stored pixels turned upright by EXIF orientation o (2-8): pixel
 * (x, y) of the picture as shown comes from stored (sx, sy). */
static texres_result orient(texres_context *ctx, texres__pixels *px, int o, const char *name)
{
    int W = px->width, H = px->height, c = px->channels;
    texres__pixels up = *px;
    if (o >= 5)
        up.width = H, up.height = W;
    up.data = NULL;
    texres_result r = texres__pixels_alloc(ctx, &up, name);
    if (r != TEXRES_OK)
        return r;
    const uint8_t *s = px->data;
    uint8_t *d = up.data;
    for (int y = 0; y < up.height; y++)
        for (int x = 0; x < up.width; x++) {
            int sx, sy;
            switch (o) {
            case 2: sx = W - 1 - x, sy = y; break;
            case 3: sx = W - 1 - x, sy = H - 1 - y; break;
            case 4: sx = x, sy = H - 1 - y; break;
            case 5: sx = y, sy = x; break;
            case 6: sx = y, sy = H - 1 - x; break;
            case 7: sx = W - 1 - y, sy = H - 1 - x; break;
            default: sx = W - 1 - y, sy = x; break; /* 8 */
            }
            memcpy(d + ((size_t)y * up.width + x) * c, s + ((size_t)sy * W + sx) * c, (size_t)c);
        }
    texres__free(ctx, px->data);
    *px = up;
    return TEXRES_OK;
}

static texres_result decode_jpeg(texres_context *ctx, const uint8_t *data, size_t size, const char *name,
                                 int orientation, texres__pixels *out)
{
    if (size > (size_t)0xffffffffu)
        return texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: JPEG of %zu bytes is too large", name, size);
    jpeg_job *j = texres__calloc(ctx, 1, sizeof *j); /* the jmp_buf and libjpeg state are large */
    if (!j)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", name);
    j->ctx = ctx;
    j->name = name;
    j->d.err = jpeg_std_error(&j->err);
    j->err.error_exit = jpeg_on_error;
    j->err.emit_message = jpeg_on_message;
    texres_result r = TEXRES_OK;
    if (jpeg_read(j, data, size) != 0) {
        if (j->over_limit)
            r = limit_error(ctx, name, j->d.image_width, j->d.image_height);
        else if (j->out_of_memory)
            r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", name);
        else if (j->unsupported)
            r = texres__error(ctx, TEXRES_ERROR_UNSUPPORTED, "%s: %s", name, j->message);
        else
            r = texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: bad JPEG: %s", name, j->message);
    } else if (orientation > 1 && orientation <= 8 && (r = orient(ctx, &j->px, orientation, name)) != TEXRES_OK) {
        /* the message is set */
    } else {
        *out = j->px;
        j->px.data = NULL;
    }
    jpeg_destroy_decompress(&j->d);
    texres__free(ctx, j->px.data);
    texres__free(ctx, j);
    return r;
}

#define JPEG_CHUNK 65536

static void jdest_init(j_compress_ptr c)
{
    jpeg_job *j = (jpeg_job *)c->err;
    if (!membuf_reserve(&j->out, JPEG_CHUNK)) {
        j->out_of_memory = true;
        longjmp(j->jump, 1);
    }
    c->dest->next_output_byte = j->out.data;
    c->dest->free_in_buffer = j->out.cap;
}

static boolean jdest_empty(j_compress_ptr c)
{
    jpeg_job *j = (jpeg_job *)c->err;
    j->out.size = j->out.cap; /* the whole buffer is full */
    if (!membuf_reserve(&j->out, JPEG_CHUNK)) {
        j->out_of_memory = true;
        longjmp(j->jump, 1);
    }
    c->dest->next_output_byte = j->out.data + j->out.size;
    c->dest->free_in_buffer = j->out.cap - j->out.size;
    return TRUE;
}

static void jdest_term(j_compress_ptr c)
{
    jpeg_job *j = (jpeg_job *)c->err;
    j->out.size = (size_t)(c->dest->next_output_byte - j->out.data);
}

static int jpeg_write(jpeg_job *j, const texres__pixels *px, int quality, bool full_chroma)
{
    if (setjmp(j->jump))
        return -1;
    jpeg_create_compress(&j->c);
    j->dest.init_destination = jdest_init;
    j->dest.empty_output_buffer = jdest_empty;
    j->dest.term_destination = jdest_term;
    j->c.dest = &j->dest;
    j->c.image_width = (JDIMENSION)px->width;
    j->c.image_height = (JDIMENSION)px->height;
    j->c.input_components = px->channels;
    j->c.in_color_space = px->channels == 1 ? JCS_GRAYSCALE : JCS_RGB;
    jpeg_set_defaults(&j->c);
    jpeg_set_quality(&j->c, quality, TRUE);
    j->c.dct_method = JDCT_ISLOW;
    j->c.optimize_coding = TRUE;
    if (full_chroma && px->channels == 3)
        for (int k = 0; k < 3; k++)
            j->c.comp_info[k].h_samp_factor = j->c.comp_info[k].v_samp_factor = 1;
    jpeg_start_compress(&j->c, TRUE);
    size_t stride = (size_t)px->width * (size_t)px->channels;
    while (j->c.next_scanline < j->c.image_height) {
        JSAMPROW row = (JSAMPROW)px->data + (size_t)j->c.next_scanline * stride;
        jpeg_write_scanlines(&j->c, &row, 1);
    }
    jpeg_finish_compress(&j->c);
    return 0;
}

texres_result texres__image_encode_jpeg(texres_context *ctx, const texres__pixels *px, int quality, bool full_chroma,
                                        const char *name, uint8_t **out_data, size_t *out_size)
{
    if (!px || !px->data || !(px->channels == 1 || px->channels == 3) || px->bytes_per_channel != 1)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: JPEG takes 8-bit gray or RGB", name);
    if (!size_ok(ctx, (uint64_t)(px->width > 0 ? px->width : 0), (uint64_t)(px->height > 0 ? px->height : 0)) ||
        px->width > 65500 || px->height > 65500)
        return limit_error(ctx, name, (uint64_t)(px->width > 0 ? px->width : 0),
                           (uint64_t)(px->height > 0 ? px->height : 0));
    if (quality < 1 || quality > 100)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: JPEG quality %d is not in 1..100", name,
                             quality);
    jpeg_job *j = texres__calloc(ctx, 1, sizeof *j);
    if (!j)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", name);
    j->ctx = ctx;
    j->name = name;
    j->out.ctx = ctx;
    j->c.err = jpeg_std_error(&j->err);
    j->err.error_exit = jpeg_on_error;
    j->err.emit_message = jpeg_on_message;
    texres_result r = TEXRES_OK;
    if (jpeg_write(j, px, quality, full_chroma) != 0) {
        r = j->out_of_memory ? texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", name)
                             : texres__error(ctx, TEXRES_ERROR_IO, "%s: encoding JPEG failed: %s", name, j->message);
    } else {
        *out_data = j->out.data;
        *out_size = j->out.size;
        j->out.data = NULL;
    }
    jpeg_destroy_compress(&j->c);
    texres__free(ctx, j->out.data);
    texres__free(ctx, j);
    return r;
}

/* ------------------------------------------------------------------ alpha only */

/* Box reduction of one alpha channel by 2^shift per axis, fed row by row:
 * sums per output column, written out when a block row is complete. Edge
 * blocks average the texels they hold. */
typedef struct alpha_reducer {
    int width, height, shift;     /* source size */
    int out_width, out_height;
    uint32_t *sums;               /* out_width */
    uint8_t *out;                 /* out_width * out_height */
} alpha_reducer;

static void alpha_reduce_row(alpha_reducer *a, int y, const uint8_t *row, int stride, int offset)
{
    int f = 1 << a->shift;
    if (!a->shift) {
        uint8_t *o = a->out + (size_t)y * (size_t)a->width;
        if (stride == 1)
            memcpy(o, row + offset, (size_t)a->width);
        else
            for (int x = 0; x < a->width; x++)
                o[x] = row[(size_t)x * (size_t)stride + (size_t)offset];
        return;
    }
    if (stride == 1) { /* a block row's bytes are contiguous: sum them per block */
        const uint8_t *r = row + offset;
        int full = a->width >> a->shift;
        for (int ox = 0; ox < full; ox++, r += f) {
            uint32_t sum = 0;
            for (int k = 0; k < f; k++)
                sum += r[k];
            a->sums[ox] += sum;
        }
        for (int x = full << a->shift; x < a->width; x++)
            a->sums[full] += row[x + offset];
    } else {
        for (int x = 0; x < a->width; x++)
            a->sums[x >> a->shift] += row[(size_t)x * (size_t)stride + (size_t)offset];
    }
    if ((y & (f - 1)) != f - 1 && y != a->height - 1)
        return;
    int oy = y >> a->shift, bh = y - (oy << a->shift) + 1;
    uint8_t *o = a->out + (size_t)oy * (size_t)a->out_width;
    for (int ox = 0; ox < a->out_width; ox++) {
        int bw = a->width - (ox << a->shift);
        bw = bw < f ? bw : f;
        uint32_t n = (uint32_t)(bw * bh);
        o[ox] = (uint8_t)((a->sums[ox] + n / 2) / n);
        a->sums[ox] = 0;
    }
}

static texres_result alpha_reducer_init(texres_context *ctx, alpha_reducer *a, int w, int h, int shift,
                                        const char *name)
{
    if (shift < 0 || shift > 16)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: bad alpha reduction %d", name, shift);
    a->width = w;
    a->height = h;
    a->shift = shift;
    a->out_width = (int)(((int64_t)w + (1 << shift) - 1) >> shift);
    a->out_height = (int)(((int64_t)h + (1 << shift) - 1) >> shift);
    a->sums = texres__calloc(ctx, (size_t)a->out_width + 1, sizeof *a->sums);
    a->out = texres__alloc(ctx, (size_t)a->out_width * (size_t)a->out_height);
    if (!a->sums || !a->out) {
        texres__free(ctx, a->sums);
        texres__free(ctx, a->out);
        a->sums = NULL;
        a->out = NULL;
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory for the alpha", name);
    }
    return TEXRES_OK;
}

typedef struct png_alpha_job {
    png_job base;                 /* first: the libpng callbacks take it */
    alpha_reducer red;
    png_bytep row;
    int shift;
    bool opaque, interlaced;
} png_alpha_job;

static int png_read_alpha(png_alpha_job *a)
{
    png_job *j = &a->base;
    if (setjmp(png_jmpbuf(j->png)))
        return -1;
    png_set_read_fn(j->png, j, png_on_read);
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
    j->px.width = (int)w;
    j->px.height = (int)h;
    if (!(color & PNG_COLOR_MASK_ALPHA) && !png_get_valid(j->png, j->info, PNG_INFO_tRNS)) {
        a->opaque = true;         /* no alpha anywhere: nothing to decode */
        return 0;
    }
    if (interlace != PNG_INTERLACE_NONE) {
        a->interlaced = true;     /* rows come in passes: the caller decodes it whole */
        return 0;
    }
    png_set_expand(j->png);
    png_set_strip_16(j->png);     /* the high byte, as the full decode's alpha */
    png_read_update_info(j->png, j->info);
    int channels = png_get_channels(j->png, j->info);
    size_t rowbytes = png_get_rowbytes(j->png, j->info);
    if (!(channels == 2 || channels == 4) || png_get_bit_depth(j->png, j->info) != 8 ||
        rowbytes != (size_t)w * (size_t)channels) {
        snprintf(j->message, sizeof j->message, "unexpected layout after conversion (%d channels)", channels);
        return -1;
    }
    a->row = texres__alloc(j->ctx, rowbytes);
    if (!a->row || alpha_reducer_init(j->ctx, &a->red, (int)w, (int)h, a->shift, j->name) != TEXRES_OK) {
        j->out_of_memory = true;
        return -1;
    }
    for (png_uint_32 y = 0; y < h; y++) {
        png_read_row(j->png, a->row, NULL);
        alpha_reduce_row(&a->red, (int)y, a->row, channels, channels - 1);
    }
    png_read_end(j->png, NULL);
    return 0;
}

/* Reduces the alpha of fully decoded pixels (interlaced PNG, EXR). */
static texres_result alpha_from_pixels(texres_context *ctx, const texres__pixels *px, int shift, const char *name,
                                       alpha_reducer *red)
{
    texres_result r = alpha_reducer_init(ctx, red, px->width, px->height, shift, name);
    if (r != TEXRES_OK)
        return r;
    uint8_t *row = texres__alloc(ctx, (size_t)px->width + 1);
    if (!row)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory for the alpha", name);
    int ch = px->channels;
    for (int y = 0; y < px->height; y++) {
        size_t base = (size_t)y * (size_t)px->width * (size_t)ch;
        for (int x = 0; x < px->width; x++) {
            size_t k = base + (size_t)x * (size_t)ch + (size_t)ch - 1;
            if (px->bytes_per_channel == 1)
                row[x] = ((const uint8_t *)px->data)[k];
            else if (px->bytes_per_channel == 2)
                row[x] = (uint8_t)(((const uint16_t *)px->data)[k] >> 8);
            else
                row[x] = (uint8_t)lrintf(fminf(fmaxf(((const float *)px->data)[k], 0), 1) * 255);
        }
        alpha_reduce_row(red, y, row, 1, 0);
    }
    texres__free(ctx, row);
    return TEXRES_OK;
}

static uint32_t be32(const uint8_t *p) { return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3]; }

/* zlib's allocations through the context */
static voidpf z_on_alloc(voidpf user, uInt items, uInt size)
{
    size_t n;
    return texres__mul_ok(items, size, &n) ? texres__alloc(user, n) : NULL;
}
static void z_on_free(voidpf user, voidpf p) { texres__free(user, p); }

/* The alpha of a non-interlaced 8- or 16-bit RGBA or gray+alpha PNG, read
 * without libpng: PNG's filters work on each byte of a pixel apart from the
 * others (left, up and up-left are the same byte of the neighbouring
 * pixels, sums mod 256), so the alpha byte (for 16-bit, its high byte) can
 * be unfiltered alone, skipping three quarters of the unfiltering and every
 * row copy. The stream is still inflated whole. Checksums (chunk CRCs,
 * zlib's Adler-32) are not verified: a mask only steers pre-pass rays, and
 * the bake decodes the same file in full with every check; a malformed
 * stream still fails. Returns 1 when the image is not of this kind (the
 * caller takes libpng's path), 0 on success, -1 on a malformed stream. */
static int png_alpha_direct(texres_context *ctx, const uint8_t *data, size_t size, const char *name, int shift,
                            alpha_reducer *red, char *message, size_t message_size)
{
    if (size < 8 + 25 || memcmp(data + 12, "IHDR", 4) != 0 || be32(data + 8) != 13)
        return 1;
    const uint8_t *ih = data + 16;
    uint32_t w = be32(ih), h = be32(ih + 4);
    int depth = ih[8], color = ih[9], interlace = ih[12];
    if (!(color == 4 || color == 6) || !(depth == 8 || depth == 16) || interlace != 0 || ih[10] != 0 || ih[11] != 0 ||
        !size_ok(ctx, w, h))
        return 1;
    int bpp = (color == 6 ? 4 : 2) * (depth / 8), aoff = (color == 6 ? 3 : 1) * (depth / 8);
    size_t rowbytes = (size_t)w * (size_t)bpp + 1;
    uint8_t *row = texres__alloc(ctx, rowbytes);
    uint8_t *alpha = texres__alloc(ctx, 2 * (size_t)w);
    if (!row || !alpha || alpha_reducer_init(ctx, red, (int)w, (int)h, shift, name) != TEXRES_OK) {
        texres__free(ctx, row);
        texres__free(ctx, alpha);
        snprintf(message, message_size, "out of memory");
        return -2;
    }
    uint8_t *prev = alpha, *cur = alpha + w;
    memset(prev, 0, w);
    z_stream z;
    memset(&z, 0, sizeof z);
    z.zalloc = z_on_alloc;
    z.zfree = z_on_free;
    z.opaque = ctx;
    int rc = -1;
    if (inflateInit(&z) != Z_OK) {
        snprintf(message, message_size, "zlib would not start");
        goto done;
    }
    inflateValidate(&z, 0);
    size_t pos = 8;
    bool ended = false;
    for (uint32_t y = 0; y < h; y++) {
        z.next_out = row;
        z.avail_out = (uInt)rowbytes;
        while (z.avail_out > 0) {
            while (z.avail_in == 0) { /* the next IDAT's payload */
                if (ended || pos + 12 > size) {
                    snprintf(message, message_size, "image data ends early");
                    goto fail;
                }
                uint32_t len = be32(data + pos);
                const uint8_t *type = data + pos + 4;
                if (len > size - pos - 12) {
                    snprintf(message, message_size, "chunk past the end of the file");
                    goto fail;
                }
                if (!memcmp(type, "IDAT", 4)) {
                    z.next_in = (Bytef *)(data + pos + 8);
                    z.avail_in = len;
                } else if (!memcmp(type, "IEND", 4)) {
                    ended = true;
                }
                pos += 12 + (size_t)len;
            }
            int zr = inflate(&z, Z_NO_FLUSH);
            if (zr == Z_STREAM_END && z.avail_out > 0) {
                snprintf(message, message_size, "image data ends early");
                goto fail;
            }
            if (zr != Z_OK && zr != Z_STREAM_END) {
                snprintf(message, message_size, "bad image data (%s)", z.msg ? z.msg : "zlib");
                goto fail;
            }
        }
        int filter = row[0];
        const uint8_t *raw = row + 1 + aoff;
        switch (filter) {
        case 0:
            for (uint32_t x = 0; x < w; x++)
                cur[x] = raw[(size_t)x * bpp];
            break;
        case 1:
            cur[0] = raw[0];
            for (uint32_t x = 1; x < w; x++)
                cur[x] = (uint8_t)(raw[(size_t)x * bpp] + cur[x - 1]);
            break;
        case 2:
            for (uint32_t x = 0; x < w; x++)
                cur[x] = (uint8_t)(raw[(size_t)x * bpp] + prev[x]);
            break;
        case 3:
            cur[0] = (uint8_t)(raw[0] + (prev[0] >> 1));
            for (uint32_t x = 1; x < w; x++)
                cur[x] = (uint8_t)(raw[(size_t)x * bpp] + ((cur[x - 1] + prev[x]) >> 1));
            break;
        case 4:
            cur[0] = (uint8_t)(raw[0] + prev[0]); /* Paeth with a = c = 0 picks b */
            for (uint32_t x = 1; x < w; x++) {
                int a = cur[x - 1], b = prev[x], c = prev[x - 1];
                int pa = abs(b - c), pb = abs(a - c), pc = abs(a + b - 2 * c);
                int pr = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
                cur[x] = (uint8_t)(raw[(size_t)x * bpp] + pr);
            }
            break;
        default:
            snprintf(message, message_size, "bad filter type %d", filter);
            goto fail;
        }
        alpha_reduce_row(red, (int)y, cur, 1, 0);
        uint8_t *t = prev;
        prev = cur;
        cur = t;
    }
    rc = 0;
fail:
    inflateEnd(&z);
done:
    texres__free(ctx, row);
    texres__free(ctx, alpha);
    if (rc != 0) {
        texres__free(ctx, red->sums);
        texres__free(ctx, red->out);
        red->sums = NULL;
        red->out = NULL;
    }
    return rc;
}

/* The checks both decoders start with: arguments, then the header
 * (sizes against the limits). *name defaults to "image". */
static texres_result probe_input(texres_context *ctx, const uint8_t *data, size_t size, const char **name,
                                 bool have_out, texres__image_info *info)
{
    if (!ctx)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    if (!*name)
        *name = "image";
    if (!data || !have_out)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: no data to decode", *name);
    return texres__image_probe(ctx, data, size, *name, info);
}

texres_result texres__image_decode_alpha(texres_context *ctx, const uint8_t *data, size_t size, const char *name,
                                         int shift, texres__alpha_pixels *out)
{
    texres__image_info info;
    texres_result r = probe_input(ctx, data, size, &name, out != NULL, &info);
    if (r != TEXRES_OK)
        return r;
    if (info.format == TEXRES__IMAGE_JPEG) {
        /* JPEG has no alpha: opaque, without decoding a pixel */
        *out = (texres__alpha_pixels){.src_width = (int)info.width, .src_height = (int)info.height};
        return TEXRES_OK;
    }
    alpha_reducer red = {0};
    if (info.format == TEXRES__IMAGE_PNG) {
        char message[128] = "";
        int d = png_alpha_direct(ctx, data, size, name, shift, &red, message, sizeof message);
        if (d == -2)
            return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", name);
        if (d == -1 && !ctx->allow_truncated)
            return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: bad PNG: %s", name, message);
        if (d == 0)
            goto done;
        if (d == -1) /* with --allow-truncated: the full decode, which keeps the rows a cut file has */
            goto whole;
    }
    if (info.format == TEXRES__IMAGE_PNG) {
        png_alpha_job a = {.base = {.ctx = ctx, .name = name, .src = data, .src_size = size}, .shift = shift};
        png_job *j = &a.base;
        j->png = png_create_read_struct_2(PNG_LIBPNG_VER_STRING, j, png_on_error, png_on_warning, j, png_on_malloc,
                                          png_on_free);
        if (j->png)
            j->info = png_create_info_struct(j->png);
        if (!j->png || !j->info)
            r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", name);
        else if (png_read_alpha(&a) != 0) {
            if (j->out_of_memory)
                r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", name);
            else if (j->over_limit)
                r = limit_error(ctx, name, (uint64_t)png_get_image_width(j->png, j->info),
                                (uint64_t)png_get_image_height(j->png, j->info));
            else
                r = texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: bad PNG: %s", name, j->message);
        }
        int w = j->px.width, h = j->px.height;
        bool interlaced = a.interlaced, opaque = a.opaque;
        if (j->png)
            png_destroy_read_struct(&j->png, j->info ? &j->info : NULL, NULL);
        texres__free(ctx, a.row);
        red = a.red;
        if (r == TEXRES_OK && opaque) {
            *out = (texres__alpha_pixels){.src_width = w, .src_height = h};
            return TEXRES_OK;
        }
        if (r != TEXRES_OK || !interlaced)
            goto done;
    }
    /* Everything else (interlaced PNG, EXR): the full decode, then the alpha. */
whole:;
    texres__pixels px = {0};
    r = texres__image_decode(ctx, data, size, name, &px);
    if (r == TEXRES_OK && !(px.channels == 2 || px.channels == 4)) {
        *out = (texres__alpha_pixels){.src_width = px.width, .src_height = px.height};
        texres__pixels_free(ctx, &px);
        return TEXRES_OK;
    }
    if (r == TEXRES_OK)
        r = alpha_from_pixels(ctx, &px, shift, name, &red);
    texres__pixels_free(ctx, &px);
done:
    texres__free(ctx, red.sums);
    if (r != TEXRES_OK) {
        texres__free(ctx, red.out);
        return r;
    }
    *out = (texres__alpha_pixels){.width = red.out_width, .height = red.out_height, .src_width = red.width,
                                  .src_height = red.height, .alpha = red.out};
    return TEXRES_OK;
}

/* ------------------------------------------------------------------ entry */

texres_result texres__image_decode(texres_context *ctx, const uint8_t *data, size_t size, const char *name,
                                   texres__pixels *out)
{
    texres__image_info info;
    texres_result r = probe_input(ctx, data, size, &name, out != NULL, &info);
    if (r != TEXRES_OK)
        return r;
    switch (info.format) {
    case TEXRES__IMAGE_PNG:
        return decode_png(ctx, data, size, name, out);
    case TEXRES__IMAGE_JPEG:
        return decode_jpeg(ctx, data, size, name, info.orientation, out);
    case TEXRES__IMAGE_WEBP:
        return texres__webp_decode(ctx, data, size, name, out);
    case TEXRES__IMAGE_EXR:
        return texres__exr_decode(ctx, data, size, name, out);
    case TEXRES__IMAGE_KTX2:
        return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED, "%s: decoding KTX2 is not supported", name);
    default:
        return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED, "%s: unknown image format", name);
    }
}

texres_result texres__image_decode_file(texres_context *ctx, const char *path, texres__pixels *out)
{
    if (!ctx)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    if (!path)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "texres__image_decode_file: no path");
    uint8_t *data;
    size_t size;
    texres_result r = texres__read_file(ctx, path, &data, &size);
    if (r != TEXRES_OK)
        return r;
    r = texres__image_decode(ctx, data, size, path, out);
    texres__free(ctx, data);
    return r;
}

uint8_t *texres__pixels_to_rgba8(texres_context *ctx, const texres__pixels *px)
{
    size_t n, bytes;
    if (!texres__mul_ok((size_t)px->width, (size_t)px->height, &n) || !texres__mul_ok(n, 4, &bytes))
        return NULL;
    uint8_t *t = texres__alloc(ctx, bytes ? bytes : 1);
    if (!t)
        return NULL;
    int ch = px->channels;
    if (px->bytes_per_channel == 1) {
        /* the common case, without float round trips */
        const uint8_t *s = px->data;
        for (size_t i = 0; i < n; i++, s += ch) {
            uint8_t *o = t + i * 4;
            if (ch <= 2) {
                o[0] = o[1] = o[2] = s[0];
                o[3] = ch == 2 ? s[1] : 255;
            } else {
                o[0] = s[0], o[1] = s[1], o[2] = s[2], o[3] = ch == 4 ? s[3] : 255;
            }
        }
        return t;
    }
    for (size_t i = 0; i < n; i++) {
        float v[4] = {0, 0, 0, 1};
        for (int c = 0; c < ch; c++) {
            size_t k = i * (size_t)ch + (size_t)c;
            if (px->bytes_per_channel == 1)
                v[c] = ((const uint8_t *)px->data)[k] / 255.0f;
            else if (px->bytes_per_channel == 2)
                v[c] = ((const uint16_t *)px->data)[k] / 65535.0f;
            else
                v[c] = ((const float *)px->data)[k];
        }
        float rgba[4];
        if (ch <= 2) { /* gray (+ alpha) */
            rgba[0] = rgba[1] = rgba[2] = v[0];
            rgba[3] = ch == 2 ? v[1] : 1;
        } else {
            rgba[0] = v[0], rgba[1] = v[1], rgba[2] = v[2], rgba[3] = ch == 4 ? v[3] : 1;
        }
        for (int c = 0; c < 4; c++)
            t[i * 4 + (size_t)c] = (uint8_t)lrintf(fminf(fmaxf(rgba[c], 0), 1) * 255.0f);
    }
    return t;
}
