/* OpenEXR decode and encode for the bake (EXR -> EXR) and the renderer's
 * environment maps, through OpenEXR's C RGBA interface (ImfCRgbaFile.h:
 * every compression, DWA included). That interface reads and writes files
 * only, so in-memory images go through an anonymous memory file (memfd,
 * opened by OpenEXR as /proc/self/fd/N): nothing another process can find,
 * nothing left behind if the process is killed, and no message names it.
 * Before OpenEXR sees a file, its header is held to the context's limits and
 * to what the file's length can hold (texres__exr_check), so a small hostile file
 * cannot make OpenEXR allocate or read gigabytes. Pixels are float RGBA,
 * linear, as EXR stores them; written back as half RGBA, ZIP-compressed. */
#include "decode.h"

#include <OpenEXR/ImfCRgbaFile.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

/* Most decoded bytes one encoded byte may stand for (zlib inflates at most
 * 1032:1; RLE, PIZ, PXR24 and B44 less); DWAA/DWAB are not held to it. */
#define EXR_RATIO_MAX 2048
/* Largest tile OpenEXR may be asked to buffer, in texels. */
#define EXR_TILE_TEXELS_MAX ((uint64_t)1 << 24)

static uint32_t rd32(const uint8_t *p) { return (uint32_t)p[3] << 24 | (uint32_t)p[2] << 16 | (uint32_t)p[1] << 8 | p[0]; }

/* Scan lines per chunk for each compression (OpenEXR's table). */
static int exr_lines_per_chunk(int compression)
{
    static const int lines[10] = {1, 1, 1, 16, 32, 16, 32, 32, 32, 256};
    return compression >= 0 && compression < 10 ? lines[compression] : 0;
}

/* The header walk of header.c's probe, for what OpenEXR will allocate from:
 * the data window, tiles, compression and chunk count. The file must be
 * able to hold its chunk offset table and a header per chunk, and (but for
 * DWA) its pixels at EXR_RATIO_MAX. */
texres_result texres__exr_check(texres_context *ctx, const uint8_t *d, size_t size, const char *name)
{
    texres__image_info info;
    texres_result r = texres__image_probe(ctx, d, size, name, &info);
    if (r != TEXRES_OK)
        return r;
    uint32_t version = rd32(d + 4);
    if (version & 0x1800) /* multi-part or deep: more than the RGBA interface reads */
        return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED, "%s: multi-part or deep OpenEXR is not supported", name);
    bool tiled = (version & 0x200) != 0, have_tiles = false;
    int64_t x0 = 0, y0 = 0, x1 = -1, y1 = -1;
    uint32_t tw = 0, th = 0;
    int compression = 0, mode = 0;
    size_t p = 8;
    while (p < size && d[p]) {
        const char *aname = (const char *)(d + p);
        size_t q = p + strnlen(aname, size - p) + 1;
        if (q >= size)
            break;
        const char *atype = (const char *)(d + q);
        q += strnlen(atype, size - q) + 1;
        if (q + 4 > size)
            break;
        uint32_t alen = rd32(d + q);
        q += 4;
        if (alen > size - q)
            break;
        const uint8_t *v = d + q;
        if (!strcmp(aname, "dataWindow") && alen == 16) {
            x0 = (int32_t)rd32(v), y0 = (int32_t)rd32(v + 4), x1 = (int32_t)rd32(v + 8), y1 = (int32_t)rd32(v + 12);
        } else if (!strcmp(aname, "compression") && alen >= 1) {
            compression = v[0];
        } else if (!strcmp(aname, "tiles") && !strcmp(atype, "tiledesc") && alen >= 9) {
            tw = rd32(v), th = rd32(v + 4), mode = v[8] & 0x0f;
            have_tiles = true;
        }
        p = q + alen;
    }
    /* the probe checked the window, which the header holds once, against
     * the limits */
    uint64_t w = (uint64_t)(x1 - x0 + 1), h = (uint64_t)(y1 - y0 + 1);
    if (exr_lines_per_chunk(compression) == 0)
        return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: OpenEXR compression %d is unknown", name,
                             compression);
    uint64_t chunks;
    if (tiled) {
        if (!have_tiles || tw < 1 || th < 1 || tw > ctx->limits.max_image_side || th > ctx->limits.max_image_side ||
            (uint64_t)tw * th > EXR_TILE_TEXELS_MAX || mode > 2)
            return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: OpenEXR tiles %ux%u (mode %d) are out of range",
                                 name, tw, th, mode);
        chunks = ((w + tw - 1) / tw) * ((h + th - 1) / th); /* level 0; mip and rip levels add more */
    } else {
        chunks = (h + (uint64_t)exr_lines_per_chunk(compression) - 1) / (uint64_t)exr_lines_per_chunk(compression);
    }
    /* an 8-byte offset and a chunk header of at least 8 bytes per chunk */
    if (chunks > (size - p) / 16)
        return texres__error(ctx, TEXRES_ERROR_INVALID_DATA,
                             "%s: OpenEXR of %llux%llu needs %llu chunks, more than %zu bytes hold (truncated?)", name,
                             (unsigned long long)w, (unsigned long long)h, (unsigned long long)chunks, size);
    uint64_t raw = w * h * (uint64_t)info.channels * (uint64_t)info.bytes_per_channel;
    if (compression != 8 && compression != 9 && raw / EXR_RATIO_MAX > size)
        return texres__error(ctx, TEXRES_ERROR_INVALID_DATA,
                             "%s: OpenEXR of %llux%llu pixels cannot come from %zu bytes (truncated?)", name,
                             (unsigned long long)w, (unsigned long long)h, size);
    return TEXRES_OK;
}

/* OpenEXR's last message with the temporary file's path replaced by name. */
static void exr_message(const char *path, const char *name, char *out, size_t n)
{
    const char *m = ImfErrorMessage();
    size_t o = 0, pl = strlen(path);
    out[0] = 0;
    while (m && *m && o + 1 < n) {
        if (pl && strncmp(m, path, pl) == 0) {
            o += (size_t)snprintf(out + o, n - o, "%s", name);
            if (o >= n)
                break;
            m += pl;
        } else {
            out[o++] = *m++;
            out[o] = 0;
        }
    }
}

/* A file for OpenEXR holding data (when data is non-NULL): a memfd named
 * /proc/self/fd/N in path[] (at least 256 bytes), *out_fd its descriptor
 * (close it when done; *out_named false). Where memfds or /proc are missing,
 * a file in a private mkdtemp folder (mode 0700) instead, *out_named true:
 * unlink path and remove the folder (texres__exr_temp_remove). */
static texres_result temp_file(texres_context *ctx, const char *name, const uint8_t *data, size_t size, char *path,
                               int *out_fd, bool *out_named)
{
    *out_named = false;
    int fd = -1;
#ifdef SYS_memfd_create
    fd = (int)syscall(SYS_memfd_create, "texres-exr", 1u /* MFD_CLOEXEC */);
    if (fd >= 0) {
        snprintf(path, 256, "/proc/self/fd/%d", fd);
        if (access(path, R_OK | W_OK) != 0) {
            close(fd);
            fd = -1;
        }
    }
#endif
    if (fd < 0) {
        const char *dir = getenv("TMPDIR");
        snprintf(path, 256, "%.200s/texres-XXXXXX", dir && *dir ? dir : "/tmp");
        if (!mkdtemp(path))
            return texres__error(ctx, TEXRES_ERROR_IO, "%s: cannot make a temporary folder for OpenEXR", name);
        size_t n = strlen(path);
        snprintf(path + n, 256 - n, "/i.exr");
        fd = open(path, O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
        if (fd < 0) {
            path[n] = 0;
            rmdir(path);
            return texres__error(ctx, TEXRES_ERROR_IO, "%s: cannot make a temporary file for OpenEXR", name);
        }
        *out_named = true;
    }
    size_t done = 0;
    while (data && done < size) {
        ssize_t w = write(fd, data + done, size - done);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0) {
            close(fd);
            if (*out_named) {
                unlink(path);
                *strrchr(path, '/') = 0;
                rmdir(path);
            }
            return texres__error(ctx, TEXRES_ERROR_IO, "%s: cannot write a temporary file for OpenEXR", name);
        }
        done += (size_t)w;
    }
    *out_fd = fd;
    return TEXRES_OK;
}

static void temp_remove(char *path, int fd, bool named)
{
    if (fd >= 0)
        close(fd);
    if (named) {
        unlink(path);
        *strrchr(path, '/') = 0;
        rmdir(path);
    }
}

texres_result texres__exr_decode(texres_context *ctx, const uint8_t *data, size_t size, const char *name,
                                 texres__pixels *out)
{
    texres_result r = texres__exr_check(ctx, data, size, name);
    if (r != TEXRES_OK)
        return r;
    char path[256], msg[512];
    int fd = -1;
    bool named = false;
    r = temp_file(ctx, name, data, size, path, &fd, &named);
    if (r != TEXRES_OK)
        return r;
    ImfInputFile *in = ImfOpenInputFile(path);
    ImfRgba *buf = NULL;
    texres__pixels px = {0};
    if (!in) {
        exr_message(path, name, msg, sizeof msg);
        r = texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: OpenEXR: %s", name, msg);
        goto done;
    }
    int x0, y0, x1, y1;
    ImfHeaderDataWindow(ImfInputHeader(in), &x0, &y0, &x1, &y1);
    long long w = (long long)x1 - x0 + 1, h = (long long)y1 - y0 + 1;
    /* the size every other stage took from the probe (a header with two
     * readings, such as a repeated attribute, is refused; found by fuzz_image) */
    texres__image_info probed;
    if (texres__image_probe(ctx, data, size, name, &probed) != TEXRES_OK || probed.width != w || probed.height != h) {
        r = texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: OpenEXR reads a %lldx%lld data window where its header says %dx%d",
                          name, w, h, probed.width, probed.height);
        goto done;
    }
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
    /* OpenEXR addresses the frame buffer by absolute pixel coordinates, so
     * its origin sits at the data window's (x0, y0): computed on integers,
     * as the address may lie far outside buf (offsets near 2^31) */
    ImfRgba *base = (ImfRgba *)((uintptr_t)buf - ((uintptr_t)(intptr_t)x0 + (uintptr_t)(intptr_t)y0 * (uintptr_t)w) *
                                                     (uintptr_t)sizeof *buf);
    if (!ImfInputSetFrameBuffer(in, base, 1, (size_t)w) || !ImfInputReadPixels(in, y0, y1)) {
        exr_message(path, name, msg, sizeof msg);
        if (!ctx->allow_truncated || !strstr(msg, "end of file")) {
            r = texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: OpenEXR: %s", name, msg);
            goto done;
        }
        /* cut short: opened again (a failed read leaves its line buffers
         * failing), then line by line, keeping the lines there are (buf is
         * zeroed: the rest black) */
        ImfCloseInputFile(in);
        in = ImfOpenInputFile(path);
        long long got = 0;
        if (in && ImfInputSetFrameBuffer(in, base, 1, (size_t)w))
            for (long long y = y0; y <= y1; y++)
                got += ImfInputReadPixels(in, (int)y, (int)y) != 0;
        texres__log(ctx, TEXRES_LOG_WARNING, "%s: truncated OpenEXR: %lld of %lld lines, the rest black", name, got, h);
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
    temp_remove(path, fd, named);
    return r;
}

/* What OpenEXR wrote through another descriptor of the same file. */
static texres_result read_back(texres_context *ctx, int fd, const char *name, uint8_t **out_data, size_t *out_size)
{
    struct stat st;
    if (fstat(fd, &st) != 0 || st.st_size < 0 || (uint64_t)st.st_size > ctx->limits.max_file_bytes ||
        lseek(fd, 0, SEEK_SET) != 0)
        return texres__error(ctx, TEXRES_ERROR_IO, "%s: cannot read back the OpenEXR encoding", name);
    size_t n = (size_t)st.st_size, got = 0;
    uint8_t *data = texres__alloc(ctx, n + 1);
    if (!data)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", name);
    while (got < n) {
        ssize_t k = read(fd, data + got, n - got);
        if (k < 0 && errno == EINTR)
            continue;
        if (k <= 0) {
            texres__free(ctx, data);
            return texres__error(ctx, TEXRES_ERROR_IO, "%s: cannot read back the OpenEXR encoding", name);
        }
        got += (size_t)k;
    }
    *out_data = data;
    *out_size = n;
    return TEXRES_OK;
}

texres_result texres__image_encode_exr(texres_context *ctx, const texres__pixels *px, const char *name,
                                       uint8_t **out_data, size_t *out_size)
{
    if (px->bytes_per_channel != 4 || px->channels < 1 || px->channels > 4)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: OpenEXR output takes float pixels", name);
    char path[256], msg[512];
    int fd = -1;
    bool named = false;
    texres_result r = temp_file(ctx, name, NULL, 0, path, &fd, &named);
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
        exr_message(path, name, msg, sizeof msg);
        r = texres__error(ctx, TEXRES_ERROR_IO, "%s: OpenEXR: %s", name, msg);
        goto done;
    }
    if (!ImfCloseOutputFile(o)) {
        o = NULL;
        exr_message(path, name, msg, sizeof msg);
        r = texres__error(ctx, TEXRES_ERROR_IO, "%s: OpenEXR: %s", name, msg);
        goto done;
    }
    o = NULL;
    r = read_back(ctx, fd, name, out_data, out_size);
done:
    if (o)
        ImfCloseOutputFile(o);
    if (hdr)
        ImfDeleteHeader(hdr);
    texres__free(ctx, buf);
    temp_remove(path, fd, named);
    return r;
}
