/* OpenEXR decode and encode for the bake (EXR -> EXR), through OpenEXR's C
 * RGBA interface (ImfCRgbaFile.h: every compression, DWA included). That
 * interface reads and writes files only, so in-memory images go through a
 * private temporary file, removed on every path. Pixels are float RGBA,
 * linear, as EXR stores them; written back as half RGBA, ZIP-compressed. */
#include "decode.h"

#include <OpenEXR/ImfCRgbaFile.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* A temporary file holding data (when data is non-NULL); the path goes in
 * path[] (at least 64 bytes). */
static texres_result temp_file(texres_context *ctx, const char *name, const uint8_t *data, size_t size, char *path)
{
    const char *dir = getenv("TMPDIR");
    snprintf(path, 256, "%s/texres-exr-XXXXXX", dir && *dir ? dir : "/tmp");
    int fd = mkstemp(path);
    if (fd < 0)
        return texres__error(ctx, TEXRES_ERROR_IO, "%s: cannot make a temporary file for OpenEXR", name);
    size_t done = 0;
    while (data && done < size) {
        ssize_t w = write(fd, data + done, size - done);
        if (w <= 0) {
            close(fd);
            unlink(path);
            return texres__error(ctx, TEXRES_ERROR_IO, "%s: cannot write a temporary file for OpenEXR", name);
        }
        done += (size_t)w;
    }
    close(fd);
    return TEXRES_OK;
}

texres_result texres__exr_decode(texres_context *ctx, const uint8_t *data, size_t size, const char *name,
                                 texres__pixels *out)
{
    char path[256];
    texres_result r = temp_file(ctx, name, data, size, path);
    if (r != TEXRES_OK)
        return r;
    ImfInputFile *in = ImfOpenInputFile(path);
    ImfRgba *buf = NULL;
    texres__pixels px = {0};
    if (!in) {
        r = texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: OpenEXR: %s", name, ImfErrorMessage());
        goto done;
    }
    int x0, y0, x1, y1;
    ImfHeaderDataWindow(ImfInputHeader(in), &x0, &y0, &x1, &y1);
    long long w = (long long)x1 - x0 + 1, h = (long long)y1 - y0 + 1;
    if (w < 1 || h < 1 || w > ctx->limits.max_image_side || h > ctx->limits.max_image_side ||
        (uint64_t)(w * h) > ctx->limits.max_image_texels) {
        r = texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: %lldx%lld is over the image limits", name, w, h);
        goto done;
    }
    px = (texres__pixels){.width = (int)w, .height = (int)h, .channels = 4, .bytes_per_channel = 4,
                          .format = TEXRES__IMAGE_EXR};
    buf = texres__calloc(ctx, (size_t)(w * h), sizeof *buf);
    if (!buf || texres__pixels_alloc(ctx, &px, name) != TEXRES_OK) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", name);
        goto done;
    }
    /* the frame buffer's origin sits at the data window's (x0, y0) */
    ImfRgba *base = buf - ((ptrdiff_t)x0 + (ptrdiff_t)y0 * (ptrdiff_t)w);
    if (!ImfInputSetFrameBuffer(in, base, 1, (size_t)w) || !ImfInputReadPixels(in, y0, y1)) {
        r = texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: OpenEXR: %s", name, ImfErrorMessage());
        goto done;
    }
    float *f = px.data;
    for (size_t i = 0; i < (size_t)(w * h); i++) {
        f[i * 4 + 0] = ImfHalfToFloat(buf[i].r);
        f[i * 4 + 1] = ImfHalfToFloat(buf[i].g);
        f[i * 4 + 2] = ImfHalfToFloat(buf[i].b);
        f[i * 4 + 3] = ImfHalfToFloat(buf[i].a);
    }
    *out = px;
    px.data = NULL;
done:
    texres__pixels_free(ctx, &px);
    texres__free(ctx, buf);
    if (in)
        ImfCloseInputFile(in);
    unlink(path);
    return r;
}

texres_result texres__image_encode_exr(texres_context *ctx, const texres__pixels *px, const char *name,
                                       uint8_t **out_data, size_t *out_size)
{
    if (px->bytes_per_channel != 4 || px->channels < 1 || px->channels > 4)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: OpenEXR output takes float pixels", name);
    char path[256];
    texres_result r = temp_file(ctx, name, NULL, 0, path);
    if (r != TEXRES_OK)
        return r;
    size_t n = (size_t)px->width * (size_t)px->height;
    ImfRgba *buf = texres__calloc(ctx, n + 1, sizeof *buf);
    ImfHeader *hdr = ImfNewHeader();
    ImfOutputFile *o = NULL;
    if (!buf || !hdr) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", name);
        goto done;
    }
    const float *f = px->data;
    int c = px->channels;
    for (size_t i = 0; i < n; i++) {
        /* gray is replicated; an alpha channel is the last of 2 or 4 */
        float r0 = f[i * c], g0 = c >= 3 ? f[i * c + 1] : r0, b0 = c >= 3 ? f[i * c + 2] : r0;
        float a0 = c == 2 || c == 4 ? f[i * c + c - 1] : 1.0f;
        ImfFloatToHalf(r0, &buf[i].r);
        ImfFloatToHalf(g0, &buf[i].g);
        ImfFloatToHalf(b0, &buf[i].b);
        ImfFloatToHalf(a0, &buf[i].a);
    }
    ImfHeaderSetDataWindow(hdr, 0, 0, px->width - 1, px->height - 1);
    ImfHeaderSetDisplayWindow(hdr, 0, 0, px->width - 1, px->height - 1);
    ImfHeaderSetCompression(hdr, IMF_ZIP_COMPRESSION);
    o = ImfOpenOutputFile(path, hdr, c == 2 || c == 4 ? IMF_WRITE_RGBA : IMF_WRITE_RGB);
    if (!o || !ImfOutputSetFrameBuffer(o, buf, 1, (size_t)px->width) || !ImfOutputWritePixels(o, px->height)) {
        r = texres__error(ctx, TEXRES_ERROR_IO, "%s: OpenEXR: %s", name, ImfErrorMessage());
        goto done;
    }
    if (!ImfCloseOutputFile(o)) {
        o = NULL;
        r = texres__error(ctx, TEXRES_ERROR_IO, "%s: OpenEXR: %s", name, ImfErrorMessage());
        goto done;
    }
    o = NULL;
    r = texres__read_file(ctx, path, out_data, out_size);
done:
    if (o)
        ImfCloseOutputFile(o);
    if (hdr)
        ImfDeleteHeader(hdr);
    texres__free(ctx, buf);
    unlink(path);
    return r;
}
