/* Image header probing: size, channels and sample width of PNG, JPEG, WebP,
 * OpenEXR and KTX2 images, read from the first bytes of the encoding without
 * decoding pixels. Invariant: every read is bounds-checked against the bytes
 * given, and a size is only reported after it passed ctx->limits. */
#include "image.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

/* What a format parser says besides the result: when the header runs past
 * the bytes given, *need is set to a byte count that would let the parse go
 * on (at least size + 1), so the file reader can read more and retry. */
typedef struct probe_state {
    texres_context *ctx;
    const uint8_t *d;
    size_t size;
    const char *name;
    size_t need; /* 0: the header was complete, or the error was not truncation */
} probe_state;

static uint32_t rd_be16(const uint8_t *p) { return (uint32_t)p[0] << 8 | p[1]; }
static uint32_t rd_be32(const uint8_t *p) { return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3]; }
static uint32_t rd_le16(const uint8_t *p) { return (uint32_t)p[1] << 8 | p[0]; }
static uint32_t rd_le24(const uint8_t *p) { return (uint32_t)p[2] << 16 | (uint32_t)p[1] << 8 | p[0]; }
static uint32_t rd_le32(const uint8_t *p) { return (uint32_t)p[3] << 24 | (uint32_t)p[2] << 16 | (uint32_t)p[1] << 8 | p[0]; }

static texres_result truncated(probe_state *ps, const char *format, size_t need)
{
    ps->need = need > ps->size ? need : ps->size + 1;
    return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: truncated %s header", ps->name, format);
}

/* Checks the size against the limits and fills out. */
static texres_result finish(probe_state *ps, texres__image_format format, uint64_t w, uint64_t h, int channels,
                            int bpc, texres__image_info *out)
{
    texres_context *ctx = ps->ctx;
    if (w == 0 || h == 0)
        return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: image size %llux%llu is empty", ps->name,
                             (unsigned long long)w, (unsigned long long)h);
    if (w > ctx->limits.max_image_side || h > ctx->limits.max_image_side || w * h > ctx->limits.max_image_texels)
        return texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: image size %llux%llu is over the limit (side %u, %llu texels)",
                             ps->name, (unsigned long long)w, (unsigned long long)h, ctx->limits.max_image_side,
                             (unsigned long long)ctx->limits.max_image_texels);
    if (channels < 1 || channels > 4 || !(bpc == 1 || bpc == 2 || bpc == 4))
        return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: bad channel layout", ps->name);
    out->format = format;
    out->width = (int)w;
    out->height = (int)h;
    out->channels = channels;
    out->bytes_per_channel = bpc;
    out->orientation = 1;
    return TEXRES_OK;
}

int texres__exif_orientation(const uint8_t *seg, size_t n)
{
    /* "Exif\0\0", then a TIFF header: byte order, 42, IFD0's offset; IFD0's
     * entries are 12 bytes: tag, type, count, value (a SHORT in its first
     * two bytes). Everything is bounds-checked against the segment. */
    if (n < 6 + 8 || memcmp(seg, "Exif\0\0", 6) != 0)
        return 1;
    const uint8_t *t = seg + 6;
    size_t tn = n - 6;
    bool le = t[0] == 'I' && t[1] == 'I';
    if (!le && !(t[0] == 'M' && t[1] == 'M'))
        return 1;
#define EX16(p) (le ? rd_le16(p) : rd_be16(p))
#define EX32(p) (le ? (rd_le16(p) | rd_le16((p) + 2) << 16) : rd_be32(p))
    if (EX16(t + 2) != 42)
        return 1;
    uint32_t ifd = EX32(t + 4);
    if (ifd > tn || tn - ifd < 2)
        return 1;
    uint32_t count = EX16(t + ifd);
    for (uint32_t i = 0; i < count; i++) {
        size_t e = (size_t)ifd + 2 + (size_t)i * 12;
        if (e + 12 > tn)
            return 1;
        if (EX16(t + e) == 0x0112) {
            uint32_t v = EX16(t + e + 8);
            return EX16(t + e + 2) == 3 && EX32(t + e + 4) == 1 && v >= 1 && v <= 8 ? (int)v : 1;
        }
    }
#undef EX16
#undef EX32
    return 1;
}

/* ------------------------------------------------------------------ PNG */

static const uint8_t png_sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

static texres_result probe_png(probe_state *ps, texres__image_info *out)
{
    const uint8_t *d = ps->d;
    size_t size = ps->size;
    /* signature, IHDR length+type, 13 bytes of IHDR, CRC */
    if (size < 33)
        return truncated(ps, "PNG", 33);
    if (rd_be32(d + 8) != 13 || memcmp(d + 12, "IHDR", 4) != 0)
        return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: PNG does not start with a 13-byte IHDR", ps->name);
    uint32_t w = rd_be32(d + 16), h = rd_be32(d + 20);
    int depth = d[24], colour = d[25];
    if (w > 0x7fffffffu || h > 0x7fffffffu)
        return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: PNG size %ux%u is out of range", ps->name, w, h);
    int channels;
    bool depth_ok;
    switch (colour) {
    case 0:
        channels = 1;
        depth_ok = depth == 1 || depth == 2 || depth == 4 || depth == 8 || depth == 16;
        break;
    case 2:
        channels = 3;
        depth_ok = depth == 8 || depth == 16;
        break;
    case 3:
        channels = 3;
        depth_ok = depth == 1 || depth == 2 || depth == 4 || depth == 8;
        break;
    case 4:
        channels = 2;
        depth_ok = depth == 8 || depth == 16;
        break;
    case 6:
        channels = 4;
        depth_ok = depth == 8 || depth == 16;
        break;
    default:
        return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: PNG colour type %d is invalid", ps->name, colour);
    }
    if (!depth_ok)
        return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: PNG bit depth %d is invalid for colour type %d",
                             ps->name, depth, colour);
    if (colour == 3) {
        /* A palette image with a tRNS chunk before IDAT decodes to RGBA. Walk
         * the chunks we have; running out of bytes just ends the walk. */
        size_t p = 33;
        while (p + 8 <= size) {
            uint32_t len = rd_be32(d + p);
            const uint8_t *type = d + p + 4;
            if (memcmp(type, "tRNS", 4) == 0) {
                channels = 4;
                break;
            }
            if (memcmp(type, "IDAT", 4) == 0 || memcmp(type, "IEND", 4) == 0 || len > 0x7fffffffu)
                break;
            if ((uint64_t)len + 12 > size - p)
                break;
            p += (size_t)len + 12;
        }
    }
    return finish(ps, TEXRES__IMAGE_PNG, w, h, channels, depth == 16 ? 2 : 1, out);
}

/* ------------------------------------------------------------------ JPEG */

static texres_result probe_jpeg(probe_state *ps, texres__image_info *out)
{
    const uint8_t *d = ps->d;
    size_t size = ps->size;
    size_t p = 2; /* after SOI */
    int orientation = 1; /* the first APP1 Exif segment's */
    bool exif_seen = false;
    for (;;) {
        if (p >= size)
            return truncated(ps, "JPEG", p + 1);
        if (d[p] != 0xff)
            return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: JPEG marker expected at byte %zu", ps->name, p);
        while (p < size && d[p] == 0xff) /* fill bytes */
            p++;
        if (p >= size)
            return truncated(ps, "JPEG", p + 1);
        uint8_t m = d[p++];
        if (m == 0x01 || (m >= 0xd0 && m <= 0xd7))
            continue; /* TEM, RSTn: no length */
        if (m == 0xd8 || m == 0xd9 || m == 0xda || m == 0x00)
            return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: JPEG marker %02X before the frame header",
                                 ps->name, m);
        if (p + 2 > size)
            return truncated(ps, "JPEG", p + 2);
        uint32_t len = rd_be16(d + p);
        if (len < 2)
            return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: JPEG marker %02X has length %u", ps->name, m,
                                 len);
        bool sof = m >= 0xc0 && m <= 0xcf && m != 0xc4 && m != 0xc8 && m != 0xcc;
        if (sof) {
            if (len < 8)
                return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: JPEG frame header of %u bytes", ps->name,
                                     len);
            if (p + len > size)
                return truncated(ps, "JPEG", p + len);
            int precision = d[p + 2];
            uint32_t h = rd_be16(d + p + 3), w = rd_be16(d + p + 5);
            int nc = d[p + 7];
            if (len < 8 + 3 * (uint32_t)nc)
                return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA,
                                     "%s: JPEG frame header of %u bytes for %d components", ps->name, len, nc);
            if (nc < 1 || nc > 4)
                return texres__error(ps->ctx, TEXRES_ERROR_UNSUPPORTED, "%s: JPEG with %d components", ps->name, nc);
            if (precision != 8 && precision != 12 && precision != 16)
                return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: JPEG precision %d", ps->name, precision);
            /* the size as shown: orientations 5-8 turn the picture a quarter */
            bool turn = orientation >= 5;
            texres_result r = finish(ps, TEXRES__IMAGE_JPEG, turn ? h : w, turn ? w : h, nc, precision == 8 ? 1 : 2, out);
            if (r == TEXRES_OK)
                out->orientation = orientation;
            return r;
        }
        if (m == 0xe1 && !exif_seen) { /* a file probe reads on until the whole segment is in */
            if (p + 8 > size)
                return truncated(ps, "JPEG", p + 8);
            if (len >= 8 && memcmp(d + p + 2, "Exif\0\0", 6) == 0) {
                if (p + len > size)
                    return truncated(ps, "JPEG", p + len);
                exif_seen = true;
                orientation = texres__exif_orientation(d + p + 2, len - 2);
            }
        }
        p += len;
    }
}

/* ------------------------------------------------------------------ WebP */

static texres_result probe_webp(probe_state *ps, texres__image_info *out)
{
    const uint8_t *d = ps->d;
    size_t size = ps->size;
    if (size < 20)
        return truncated(ps, "WebP", 20);
    uint32_t riff = rd_le32(d + 4);
    uint32_t clen = rd_le32(d + 16);
    const uint8_t *c = d + 20;
    if (riff < 12 || clen > riff - 12)
        return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: WebP chunk of %u bytes in a RIFF of %u", ps->name,
                             clen, riff);
    if (memcmp(d + 12, "VP8 ", 4) == 0) {
        if (clen < 10)
            return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: WebP VP8 chunk of %u bytes", ps->name, clen);
        if (size < 30)
            return truncated(ps, "WebP", 30);
        if ((c[0] & 1) != 0 || c[3] != 0x9d || c[4] != 0x01 || c[5] != 0x2a)
            return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: WebP VP8 data is not a key frame", ps->name);
        uint32_t w = rd_le16(c + 6) & 0x3fff, h = rd_le16(c + 8) & 0x3fff;
        return finish(ps, TEXRES__IMAGE_WEBP, w, h, 3, 1, out);
    }
    if (memcmp(d + 12, "VP8L", 4) == 0) {
        if (clen < 5)
            return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: WebP VP8L chunk of %u bytes", ps->name, clen);
        if (size < 25)
            return truncated(ps, "WebP", 25);
        if (c[0] != 0x2f)
            return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: WebP VP8L signature missing", ps->name);
        uint32_t bits = rd_le32(c + 1);
        if (bits >> 29 != 0)
            return texres__error(ps->ctx, TEXRES_ERROR_UNSUPPORTED, "%s: WebP VP8L version %u", ps->name, bits >> 29);
        uint32_t w = (bits & 0x3fff) + 1, h = ((bits >> 14) & 0x3fff) + 1;
        return finish(ps, TEXRES__IMAGE_WEBP, w, h, (bits >> 28) & 1 ? 4 : 3, 1, out);
    }
    if (memcmp(d + 12, "VP8X", 4) == 0) {
        if (clen < 10)
            return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: WebP VP8X chunk of %u bytes", ps->name, clen);
        if (size < 30)
            return truncated(ps, "WebP", 30);
        uint32_t w = rd_le24(c + 4) + 1, h = rd_le24(c + 7) + 1;
        return finish(ps, TEXRES__IMAGE_WEBP, w, h, c[0] & 0x10 ? 4 : 3, 1, out);
    }
    return texres__error(ps->ctx, TEXRES_ERROR_UNSUPPORTED, "%s: WebP with a first chunk '%.4s'", ps->name,
                         (const char *)(d + 12));
}

/* ------------------------------------------------------------------ OpenEXR */

/* Length of the NUL-terminated string at p (at most max bytes before the
 * NUL); -1 when no NUL in range, -2 when the data ends first. */
static long exr_strlen(const uint8_t *p, size_t avail, size_t max)
{
    for (size_t i = 0; i < avail; i++) {
        if (p[i] == 0)
            return (long)i;
        if (i >= max)
            return -1;
    }
    return -2;
}

/* Whether an attribute's declared size is the size OpenEXR reads for its
 * type. OpenEXR reads a known type by its content, not by the size the
 * header declares: a channel list up to its terminator, a preview by its
 * width and height, the fixed types by their size. Where the two differ it
 * reads the rest of the header from another offset than this walk, and can
 * see another dataWindow than the one checked (a fuzzed header made it
 * allocate 2 GB for its compressor). Types it does not know, strings and
 * vectors are read by the declared size. */
static bool exr_attr_size_ok(const char *atype, const uint8_t *v, uint32_t alen)
{
    static const struct {
        const char *type;
        uint32_t size;
    } fixed[] = {{"box2i", 16}, {"box2f", 16}, {"compression", 1}, {"lineOrder", 1}, {"envmap", 1},
                 {"deepImageState", 1}, {"int", 4}, {"float", 4}, {"double", 8}, {"v2i", 8}, {"v2f", 8},
                 {"v2d", 16}, {"v3i", 12}, {"v3f", 12}, {"v3d", 24}, {"m33f", 36}, {"m33d", 72}, {"m44f", 64},
                 {"m44d", 128}, {"rational", 8}, {"timecode", 8}, {"keycode", 28}, {"chromaticities", 32},
                 {"tiledesc", 9}};
    for (size_t i = 0; i < sizeof fixed / sizeof fixed[0]; i++)
        if (strcmp(atype, fixed[i].type) == 0)
            return alen == fixed[i].size;
    if (strcmp(atype, "preview") == 0)
        return alen >= 8 && (uint64_t)rd_le32(v) * rd_le32(v + 4) * 4 == (uint64_t)alen - 8;
    if (strcmp(atype, "chlist") == 0) { /* entries of a name, its NUL and 16 bytes, then a NUL: the last byte */
        size_t r = 0;
        while (r < alen && v[r] != 0) {
            long cl = exr_strlen(v + r, alen - r, 255);
            if (cl < 0)
                return false;
            r += (size_t)cl + 1 + 16;
        }
        return r + 1 == alen;
    }
    return true;
}

static texres_result probe_exr(probe_state *ps, texres__image_info *out)
{
    const uint8_t *d = ps->d;
    size_t size = ps->size;
    if (size < 8)
        return truncated(ps, "OpenEXR", 8);
    uint32_t version = rd_le32(d + 4);
    if ((version & 0xff) != 2)
        return texres__error(ps->ctx, TEXRES_ERROR_UNSUPPORTED, "%s: OpenEXR version %u", ps->name, version & 0xff);
    size_t max_name = (version & 0x400) ? 255 : 31;
    bool have_window = false;
    int64_t x0 = 0, y0 = 0, x1 = -1, y1 = -1;
    int channels = 0, bpc = 0;
    unsigned seen = 0;
    size_t p = 8;
    for (;;) {
        if (p >= size)
            return truncated(ps, "OpenEXR", p + 1);
        if (d[p] == 0) /* end of the (first part's) header */
            break;
        long nlen = exr_strlen(d + p, size - p, max_name);
        if (nlen == -2)
            return truncated(ps, "OpenEXR", size + 256);
        if (nlen < 0)
            return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: OpenEXR attribute name too long", ps->name);
        const char *aname = (const char *)(d + p);
        size_t q = p + (size_t)nlen + 1;
        long tlen = q < size ? exr_strlen(d + q, size - q, max_name) : -2;
        if (tlen == -2)
            return truncated(ps, "OpenEXR", size + 256);
        if (tlen < 0)
            return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: OpenEXR attribute type too long", ps->name);
        const char *atype = (const char *)(d + q);
        q += (size_t)tlen + 1;
        if (q + 4 > size)
            return truncated(ps, "OpenEXR", q + 4);
        uint32_t alen = rd_le32(d + q);
        q += 4;
        if (alen > 0x7fffffffu)
            return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: OpenEXR attribute '%s' of %u bytes", ps->name,
                                 aname, alen);
        if (alen > size - q)
            return truncated(ps, "OpenEXR", q + alen);
        const uint8_t *v = d + q;
        if (!exr_attr_size_ok(atype, v, alen))
            return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA,
                                 "%s: OpenEXR attribute '%s' (%s) of %u bytes, not its type's size", ps->name, aname,
                                 atype, alen);
        /* What OpenEXR sizes its buffers from, once: it takes an
         * attribute's last copy, so a repeat could show it another image
         * than the one checked here (and in texres__exr_check). */
        static const char *const once[4] = {"dataWindow", "channels", "compression", "tiles"};
        for (unsigned i = 0; i < 4; i++)
            if (strcmp(aname, once[i]) == 0) {
                if (seen & (1u << i))
                    return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: OpenEXR header repeats its %s",
                                         ps->name, once[i]);
                seen |= 1u << i;
            }
        if (strcmp(aname, "dataWindow") == 0) {
            if (strcmp(atype, "box2i") != 0 || alen != 16)
                return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: OpenEXR dataWindow is not a box2i",
                                     ps->name);
            x0 = (int32_t)rd_le32(v);
            y0 = (int32_t)rd_le32(v + 4);
            x1 = (int32_t)rd_le32(v + 8);
            y1 = (int32_t)rd_le32(v + 12);
            have_window = true;
        } else if (strcmp(aname, "channels") == 0) {
            if (strcmp(atype, "chlist") != 0)
                return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: OpenEXR channels is not a chlist",
                                     ps->name);
            size_t r = 0;
            channels = 0;
            for (;;) {
                if (r >= alen)
                    return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: OpenEXR channel list not terminated",
                                         ps->name);
                if (v[r] == 0)
                    break;
                long cl = exr_strlen(v + r, alen - r, 255);
                if (cl < 0)
                    return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: OpenEXR channel name is broken",
                                         ps->name);
                r += (size_t)cl + 1;
                if (alen - r < 16)
                    return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: OpenEXR channel entry is short",
                                         ps->name);
                uint32_t type = rd_le32(v + r);
                int b;
                if (type == 1)
                    b = 2; /* HALF */
                else if (type == 0 || type == 2)
                    b = 4; /* UINT, FLOAT */
                else
                    return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: OpenEXR pixel type %u", ps->name,
                                         type);
                if (b > bpc)
                    bpc = b;
                channels++;
                r += 16;
            }
        }
        p = q + alen;
    }
    if (!have_window)
        return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: OpenEXR header has no dataWindow", ps->name);
    if (channels == 0)
        return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: OpenEXR header has no channels", ps->name);
    if (x1 < x0 || y1 < y0)
        return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: OpenEXR dataWindow is empty", ps->name);
    /* More than four channels (layers, AOVs) still become at most RGBA. */
    return finish(ps, TEXRES__IMAGE_EXR, (uint64_t)(x1 - x0 + 1), (uint64_t)(y1 - y0 + 1), channels > 4 ? 4 : channels,
                  bpc, out);
}

/* ------------------------------------------------------------------ KTX2 */

static const uint8_t ktx2_id[12] = {0xab, 'K', 'T', 'X', ' ', '2', '0', 0xbb, '\r', '\n', 0x1a, '\n'};

static texres_result probe_ktx2(probe_state *ps, texres__image_info *out)
{
    if (ps->size < 32)
        return truncated(ps, "KTX2", 32);
    uint32_t w = rd_le32(ps->d + 20), h = rd_le32(ps->d + 24);
    /* Block-compressed or not, the GPU holds the transcoded result as RGBA8. */
    return finish(ps, TEXRES__IMAGE_KTX2, w, h, 4, 1, out);
}

/* ------------------------------------------------------------------ dispatch */

static bool prefix_of(const uint8_t *d, size_t size, const uint8_t *sig, size_t n)
{
    size_t k = size < n ? size : n;
    return memcmp(d, sig, k) == 0;
}

static texres_result probe(probe_state *ps, texres__image_info *out)
{
    const uint8_t *d = ps->d;
    size_t size = ps->size;
    static const uint8_t jpeg_sig[3] = {0xff, 0xd8, 0xff};
    static const uint8_t exr_sig[4] = {0x76, 0x2f, 0x31, 0x01};
    ps->need = 0;
    if (size == 0)
        return texres__error(ps->ctx, TEXRES_ERROR_INVALID_DATA, "%s: empty image", ps->name);
    if (size >= 8 && memcmp(d, png_sig, 8) == 0)
        return probe_png(ps, out);
    if (size >= 3 && memcmp(d, jpeg_sig, 3) == 0)
        return probe_jpeg(ps, out);
    if (size >= 12 && memcmp(d, "RIFF", 4) == 0 && memcmp(d + 8, "WEBP", 4) == 0)
        return probe_webp(ps, out);
    if (size >= 4 && memcmp(d, exr_sig, 4) == 0)
        return probe_exr(ps, out);
    if (size >= 12 && memcmp(d, ktx2_id, 12) == 0)
        return probe_ktx2(ps, out);
    /* A prefix of a known signature is a truncated header, not an unknown format. */
    if (prefix_of(d, size, png_sig, 8) || prefix_of(d, size, jpeg_sig, 3) || prefix_of(d, size, exr_sig, 4) ||
        prefix_of(d, size, ktx2_id, 12) ||
        (prefix_of(d, size, (const uint8_t *)"RIFF", 4) && (size <= 8 || prefix_of(d + 8, size - 8, (const uint8_t *)"WEBP", 4))))
        return truncated(ps, "image", 32);
    return texres__error(ps->ctx, TEXRES_ERROR_UNSUPPORTED, "%s: unknown image format", ps->name);
}

texres_result texres__image_probe(texres_context *ctx, const uint8_t *data, size_t size, const char *name,
                                  texres__image_info *out)
{
    if (!ctx || !out || (!data && size))
        return ctx ? texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "image probe: NULL argument")
                   : TEXRES_ERROR_INVALID_ARGUMENT;
    probe_state ps = {.ctx = ctx, .d = data, .size = size, .name = name ? name : "image"};
    texres__image_info info = {0};
    texres_result r = probe(&ps, &info);
    if (r == TEXRES_OK)
        *out = info;
    return r;
}

/* Headers are small (PNG's IHDR is in the first 33 bytes; a JPEG's SOF
 * follows its EXIF/XMP segments, mostly within a few KiB): the first read
 * is 64 KiB, and the loop below reads more only when a parser says its
 * header runs past what it was given. (1 MiB before: a scene of 68 images
 * read 50 MB to find their sizes.) */
#define PROBE_FIRST_READ ((size_t)1 << 16)

texres_result texres__image_probe_file(texres_context *ctx, const char *path, texres__image_info *out)
{
    if (!ctx || !path || !out)
        return ctx ? texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "image probe: NULL argument")
                   : TEXRES_ERROR_INVALID_ARGUMENT;
    FILE *f = fopen(path, "rb");
    if (!f)
        return texres__error(ctx, TEXRES_ERROR_IO, "%s: %s", path, strerror(errno));
    texres_result r;
    uint8_t *buf = NULL;
    struct stat st;
    if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) {
        r = texres__error(ctx, TEXRES_ERROR_IO, "%s: not a regular file", path);
        goto fail;
    }
    uint64_t file_size = (uint64_t)st.st_size;
    if (file_size > ctx->limits.max_file_bytes)
        file_size = ctx->limits.max_file_bytes; /* a header past the limit is not read */
    if (file_size > SIZE_MAX - 1)
        file_size = SIZE_MAX - 1;
    size_t want = file_size < PROBE_FIRST_READ ? (size_t)file_size : PROBE_FIRST_READ;
    size_t have = 0;
    for (;;) {
        /* Grow the buffer to `want` and read the bytes not read yet. */
        uint8_t *nb = texres__realloc(ctx, buf, want + 1);
        if (!nb) {
            r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory reading %zu bytes", path, want);
            goto fail;
        }
        buf = nb;
        if (want > have) {
            size_t got = fread(buf + have, 1, want - have, f);
            if (ferror(f)) {
                r = texres__error(ctx, TEXRES_ERROR_IO, "%s: read failed", path);
                goto fail;
            }
            have += got;
        }
        probe_state ps = {.ctx = ctx, .d = buf, .size = have, .name = path};
        texres__image_info info = {0};
        r = probe(&ps, &info);
        if (r == TEXRES_OK) {
            *out = info;
            break;
        }
        /* A header cut off by our read, not by the file: read more. */
        if (ps.need == 0 || have < want || (uint64_t)have >= file_size)
            break;
        size_t next = have > SIZE_MAX / 4 ? SIZE_MAX : have * 4;
        if (next < ps.need)
            next = ps.need;
        want = (uint64_t)next < file_size ? next : (size_t)file_size;
    }
fail:
    texres__free(ctx, buf);
    fclose(f);
    return r;
}
