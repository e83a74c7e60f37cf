/* Image header probing: real PNG/JPEG/EXR files from ../shared against their
 * known sizes, generated PNG/JPEG/WebP/EXR/KTX2 headers, and hostile headers
 * (every prefix of every generated header must fail cleanly). */
#include "harness.h"
#include "image/decode.h"
#include "image/image.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static texres_context *make_ctx(void)
{
    texres_context *ctx = NULL;
    texres_context_create(NULL, &ctx);
    return ctx;
}

/* ---- byte builder */
typedef struct bytes {
    uint8_t d[4096];
    size_t n;
} bytes;

static void put(bytes *b, const void *p, size_t n)
{
    memcpy(b->d + b->n, p, n);
    b->n += n;
}
static void put8(bytes *b, unsigned v) { b->d[b->n++] = (uint8_t)v; }
static void put_be16(bytes *b, unsigned v) { put8(b, v >> 8), put8(b, v); }
static void put_be32(bytes *b, uint32_t v) { put_be16(b, v >> 16), put_be16(b, v & 0xffff); }
static void put_le16(bytes *b, unsigned v) { put8(b, v), put8(b, v >> 8); }
static void put_le32(bytes *b, uint32_t v) { put_le16(b, v & 0xffff), put_le16(b, v >> 16); }
static void put_str(bytes *b, const char *s) { put(b, s, strlen(s) + 1); }


static void png_chunk(bytes *b, const char *type, const uint8_t *data, uint32_t len)
{
    put_be32(b, len);
    size_t start = b->n;
    put(b, type, 4);
    if (len)
        put(b, data, len);
    put_be32(b, test_crc32(b->d + start, len + 4));
}

/* Signature, IHDR, optional tRNS, IEND: a valid PNG header (no pixels). */
static bytes make_png(uint32_t w, uint32_t h, int depth, int colour, bool trns)
{
    bytes b = {0};
    static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    put(&b, sig, 8);
    uint8_t ihdr[13] = {(uint8_t)(w >> 24), (uint8_t)(w >> 16), (uint8_t)(w >> 8), (uint8_t)w,
                        (uint8_t)(h >> 24), (uint8_t)(h >> 16), (uint8_t)(h >> 8), (uint8_t)h,
                        (uint8_t)depth,     (uint8_t)colour,    0,                 0,
                        0};
    png_chunk(&b, "IHDR", ihdr, 13);
    if (colour == 3) {
        uint8_t plte[6] = {0, 0, 0, 255, 255, 255};
        png_chunk(&b, "PLTE", plte, 6);
    }
    if (trns) {
        uint8_t t[2] = {0, 255};
        png_chunk(&b, "tRNS", t, 2);
    }
    png_chunk(&b, "IEND", NULL, 0);
    return b;
}

static bytes make_jpeg(int sof, int w, int h, int precision, int comps)
{
    bytes b = {0};
    put_be16(&b, 0xffd8);
    put_be16(&b, 0xffe0); /* APP0 JFIF */
    put_be16(&b, 16);
    put(&b, "JFIF\0\1\1\0\0\1\0\1\0\0", 14);
    put_be16(&b, 0xffc4); /* a DHT (C4) must not be taken for a frame header */
    put_be16(&b, 2 + 17);
    for (int i = 0; i < 17; i++)
        put8(&b, 0);
    put_be16(&b, 0xff00 | (unsigned)sof);
    put_be16(&b, (unsigned)(8 + 3 * comps));
    put8(&b, (unsigned)precision);
    put_be16(&b, (unsigned)h);
    put_be16(&b, (unsigned)w);
    put8(&b, (unsigned)comps);
    for (int i = 0; i < comps; i++)
        put8(&b, (unsigned)i + 1), put8(&b, 0x11), put8(&b, 0);
    put_be16(&b, 0xffd9);
    return b;
}

static bytes make_webp(const char *kind, uint32_t w, uint32_t h, bool alpha)
{
    bytes b = {0};
    put(&b, "RIFF", 4);
    put_le32(&b, 4 + 8 + 10);
    put(&b, "WEBP", 4);
    put(&b, kind, 4);
    put_le32(&b, 10);
    if (strcmp(kind, "VP8 ") == 0) {
        put8(&b, 0x10), put8(&b, 0), put8(&b, 0); /* key frame tag */
        put8(&b, 0x9d), put8(&b, 0x01), put8(&b, 0x2a);
        put_le16(&b, w), put_le16(&b, h);
    } else if (strcmp(kind, "VP8L") == 0) {
        put8(&b, 0x2f);
        put_le32(&b, (w - 1) | (h - 1) << 14 | (uint32_t)alpha << 28);
        for (int i = 0; i < 5; i++)
            put8(&b, 0);
    } else {
        put8(&b, alpha ? 0x10 : 0), put8(&b, 0), put8(&b, 0), put8(&b, 0);
        put8(&b, (w - 1) & 0xff), put8(&b, ((w - 1) >> 8) & 0xff), put8(&b, (w - 1) >> 16);
        put8(&b, (h - 1) & 0xff), put8(&b, ((h - 1) >> 8) & 0xff), put8(&b, (h - 1) >> 16);
    }
    return b;
}

/* An EXR header with the given channel pixel types (0 uint, 1 half, 2 float). */
static bytes make_exr(int32_t x0, int32_t y0, int32_t x1, int32_t y1, const int *types, int nch, bool window)
{
    bytes b = {0};
    put8(&b, 0x76), put8(&b, 0x2f), put8(&b, 0x31), put8(&b, 0x01);
    put_le32(&b, 2);
    put_str(&b, "compression");
    put_str(&b, "compression");
    put_le32(&b, 1);
    put8(&b, 0);
    if (nch >= 0) {
        put_str(&b, "channels");
        put_str(&b, "chlist");
        put_le32(&b, (uint32_t)(nch * 18 + 1));
        for (int i = 0; i < nch; i++) {
            char name[2] = {(char)('A' + i), 0};
            put_str(&b, name);
            put_le32(&b, (uint32_t)types[i]);
            put8(&b, 0), put8(&b, 0), put8(&b, 0), put8(&b, 0);
            put_le32(&b, 1), put_le32(&b, 1);
        }
        put8(&b, 0);
    }
    if (window) {
        put_str(&b, "dataWindow");
        put_str(&b, "box2i");
        put_le32(&b, 16);
        put_le32(&b, (uint32_t)x0), put_le32(&b, (uint32_t)y0), put_le32(&b, (uint32_t)x1), put_le32(&b, (uint32_t)y1);
    }
    put8(&b, 0);
    put_le32(&b, 0); /* an offset table entry, as a real file would have */
    return b;
}

static bytes make_ktx2(uint32_t w, uint32_t h)
{
    bytes b = {0};
    static const uint8_t id[12] = {0xab, 'K', 'T', 'X', ' ', '2', '0', 0xbb, '\r', '\n', 0x1a, '\n'};
    put(&b, id, 12);
    put_le32(&b, 37); /* vkFormat R8G8B8A8_UNORM */
    put_le32(&b, 1);
    put_le32(&b, w);
    put_le32(&b, h);
    for (int i = 0; i < 5; i++)
        put_le32(&b, i == 2 || i == 1 ? 1 : 0);
    return b;
}

static texres_result probe(texres_context *ctx, const bytes *b, texres__image_info *info)
{
    memset(info, 0, sizeof *info);
    return texres__image_probe(ctx, b->d, b->n, "mem", info);
}

/* Every proper prefix of a header must fail, with the name first in the message. */
static void check_prefixes(texres_context *ctx, const bytes *b, size_t need)
{
    for (size_t n = 0; n < need && n < b->n; n++) {
        texres__image_info info;
        texres_result r = texres__image_probe(ctx, b->d, n, "cut", &info);
        if (r == TEXRES_OK) {
            fprintf(stderr, "prefix of %zu bytes accepted\n", n);
            CHECK(r != TEXRES_OK);
        }
        CHECK(strncmp(texres_context_error(ctx), "cut: ", 5) == 0);
    }
}

/* ------------------------------------------------------------------ shared files */

static void check_file(texres_context *ctx, const char *rel, texres__image_format format, int w, int h, int ch, int bpc)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", test_shared_dir(), rel);
    texres__image_info info = {0};
    texres_result r = texres__image_probe_file(ctx, path, &info);
    if (r != TEXRES_OK)
        fprintf(stderr, "%s\n", texres_context_error(ctx));
    CHECK_EQ_INT(r, TEXRES_OK);
    CHECK_EQ_INT(info.format, format);
    CHECK_EQ_INT(info.width, w);
    CHECK_EQ_INT(info.height, h);
    CHECK_EQ_INT(info.channels, ch);
    CHECK_EQ_INT(info.bytes_per_channel, bpc);
}

static void shared_png(void)
{
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    /* sizes as `file` and python's struct read them from the IHDR */
    check_file(ctx, "scenes/FlightHelmet512/glTF/FlightHelmet_Materials_LensesMat_Normal.png", TEXRES__IMAGE_PNG, 32,
               32, 3, 1);
    check_file(ctx, "scenes/FlightHelmet512/glTF/FlightHelmet_Materials_LensesMat_BaseColor.png", TEXRES__IMAGE_PNG,
               512, 512, 4, 1);
    check_file(ctx, "scenes/SheenChair/glTF/chair_label.png", TEXRES__IMAGE_PNG, 1024, 512, 3, 1);
    check_file(ctx, "scenes/ToyCar/glTF/ToyCar_clearcoat.png", TEXRES__IMAGE_PNG, 1024, 1024, 1, 1);
    check_file(ctx, "scenes/StainedGlassLamp/glTF/StainedGlassLamp_glass_basecolor-alpha.png", TEXRES__IMAGE_PNG, 2048,
               1024, 4, 1);
    texres_context_release(ctx);
}

static void shared_jpeg(void)
{
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    check_file(ctx, "scenes/DamagedHelmet/glTF/Default_albedo.jpg", TEXRES__IMAGE_JPEG, 2048, 2048, 3, 1);
    /* progressive (SOF2) */
    check_file(ctx, "scenes/DamagedHelmet/glTF/Default_metalRoughness.jpg", TEXRES__IMAGE_JPEG, 2048, 2048, 3, 1);
    /* Exif: the frame header is 14 KB in */
    check_file(ctx, "scenes/GlassBrokenWindow/glTF/WindowClasp_Occlusion.jpg", TEXRES__IMAGE_JPEG, 256, 256, 3, 1);
    check_file(ctx, "scenes/GlassVaseFlowers/glTF/glass_vase_thickness_1k.jpg", TEXRES__IMAGE_JPEG, 1024, 1024, 3, 1);
    texres_context_release(ctx);
}

static void shared_exr(void)
{
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    /* city.exr: dataWindow (0,0)-(1023,511), channels B,G,R of pixel type FLOAT */
    check_file(ctx, "hdri/city.exr", TEXRES__IMAGE_EXR, 1024, 512, 3, 4);
    check_file(ctx, "hdri/studio.exr", TEXRES__IMAGE_EXR, 1024, 512, 3, 4);
    texres_context_release(ctx);
}

/* ------------------------------------------------------------------ generated */

static void png_layouts(void)
{
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    static const struct {
        int depth, colour;
        bool trns;
        int channels, bpc;
    } cases[] = {
        {8, 0, false, 1, 1},  {16, 0, false, 1, 2}, {1, 0, false, 1, 1}, {8, 2, false, 3, 1},
        {16, 2, false, 3, 2}, {8, 3, false, 3, 1},  {4, 3, true, 4, 1},  {8, 4, false, 2, 1},
        {16, 4, false, 2, 2}, {8, 6, false, 4, 1},  {16, 6, false, 4, 2},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        bytes b = make_png(300, 200, cases[i].depth, cases[i].colour, cases[i].trns);
        texres__image_info info;
        CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_OK);
        CHECK_EQ_INT(info.format, TEXRES__IMAGE_PNG);
        CHECK_EQ_INT(info.width, 300);
        CHECK_EQ_INT(info.height, 200);
        CHECK_EQ_INT(info.channels, cases[i].channels);
        CHECK_EQ_INT(info.bytes_per_channel, cases[i].bpc);
    }
    texres_context_release(ctx);
}

static void png_hostile(void)
{
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    texres__image_info info;
    bytes b = make_png(100000, 100000, 8, 2, false);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_LIMIT);
    CHECK(strncmp(texres_context_error(ctx), "mem: ", 5) == 0);
    b = make_png(60000, 60000, 8, 2, false); /* sides fine, texels over 2^30 */
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_LIMIT);
    b = make_png(0, 0, 8, 2, false);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_png(16, 0, 8, 2, false);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_png(0x80000000u, 16, 8, 2, false);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_png(16, 16, 8, 5, false); /* no colour type 5 */
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_png(16, 16, 16, 3, false); /* 16-bit palette */
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_png(16, 16, 8, 2, false);
    b.d[11] = 12; /* IHDR length */
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_png(16, 16, 8, 2, false);
    memcpy(b.d + 12, "IDAT", 4);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_png(16, 16, 8, 2, false);
    check_prefixes(ctx, &b, 33);
    /* limits from the context */
    texres_context_options o = {.limits = {.max_image_side = 100}};
    texres_context *small = NULL;
    REQUIRE(texres_context_create(&o, &small) == TEXRES_OK);
    b = make_png(101, 50, 8, 2, false);
    CHECK_EQ_INT(probe(small, &b, &info), TEXRES_ERROR_LIMIT);
    b = make_png(100, 100, 8, 2, false);
    CHECK_EQ_INT(probe(small, &b, &info), TEXRES_OK);
    texres_context_release(small);
    texres_context_release(ctx);
}

static void jpeg_generated(void)
{
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    texres__image_info info;
    bytes b = make_jpeg(0xc0, 640, 480, 8, 3);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_OK);
    CHECK_EQ_INT(info.format, TEXRES__IMAGE_JPEG);
    CHECK_EQ_INT(info.width, 640);
    CHECK_EQ_INT(info.height, 480);
    CHECK_EQ_INT(info.channels, 3);
    CHECK_EQ_INT(info.bytes_per_channel, 1);
    b = make_jpeg(0xc2, 33, 17, 8, 1);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_OK);
    CHECK_EQ_INT(info.width, 33);
    CHECK_EQ_INT(info.channels, 1);
    b = make_jpeg(0xc1, 100, 50, 12, 3);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_OK);
    CHECK_EQ_INT(info.bytes_per_channel, 2);
    b = make_jpeg(0xcf, 8, 8, 8, 4);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_OK);
    CHECK_EQ_INT(info.channels, 4);
    texres_context_release(ctx);
}

static void jpeg_hostile(void)
{
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    texres__image_info info;
    bytes b = make_jpeg(0xc0, 0, 480, 8, 3);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_jpeg(0xc0, 640, 480, 8, 0);
    CHECK(probe(ctx, &b, &info) != TEXRES_OK);
    b = make_jpeg(0xc0, 640, 480, 8, 3);
    b.d[44] = 7; /* SOF length (bytes 43-44, after SOI, APP0 and DHT) below its minimum */
    CHECK(probe(ctx, &b, &info) != TEXRES_OK);
    b = make_jpeg(0xc0, 640, 480, 8, 3);
    b.d[5] = 1; /* APP0 length 1 */
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_jpeg(0xc0, 640, 480, 8, 3);
    b.d[4] = 0xff, b.d[5] = 0xff; /* APP0 length runs far past the data */
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_jpeg(0xc0, 640, 480, 8, 3);
    b.d[20] = 0x12; /* not a marker where the DHT should start */
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_jpeg(0xc0, 640, 480, 8, 3);
    b.d[3] = 0xda; /* scan before frame */
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_jpeg(0xc0, 640, 480, 8, 3);
    check_prefixes(ctx, &b, b.n - 2);
    texres_context_release(ctx);
}

static void webp_headers(void)
{
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    texres__image_info info;
    bytes b = make_webp("VP8 ", 1000, 700, false);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_OK);
    CHECK_EQ_INT(info.format, TEXRES__IMAGE_WEBP);
    CHECK_EQ_INT(info.width, 1000);
    CHECK_EQ_INT(info.height, 700);
    CHECK_EQ_INT(info.channels, 3);
    b = make_webp("VP8L", 16384, 3, true);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_OK);
    CHECK_EQ_INT(info.width, 16384);
    CHECK_EQ_INT(info.height, 3);
    CHECK_EQ_INT(info.channels, 4);
    b = make_webp("VP8X", 20000, 1, true);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_OK);
    CHECK_EQ_INT(info.width, 20000);
    CHECK_EQ_INT(info.height, 1);
    CHECK_EQ_INT(info.channels, 4);
    CHECK_EQ_INT(info.bytes_per_channel, 1);
    b = make_webp("VP8X", 70000, 10, false); /* side over 65536 */
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_LIMIT);
    /* hostile */
    b = make_webp("VP8 ", 0, 700, false);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_webp("VP8 ", 10, 10, false);
    b.d[23] = 0; /* start code */
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_webp("VP8L", 10, 10, false);
    b.d[20] = 0x2e;
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_webp("VP8X", 10, 10, false);
    b.d[16] = 200; /* chunk longer than the RIFF */
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_webp("ALPH", 10, 10, false);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_UNSUPPORTED);
    b = make_webp("VP8 ", 10, 10, false);
    check_prefixes(ctx, &b, b.n);
    b = make_webp("VP8L", 10, 10, false);
    check_prefixes(ctx, &b, 25);
    b = make_webp("VP8X", 10, 10, false);
    check_prefixes(ctx, &b, b.n);
    texres_context_release(ctx);
}

static void exr_headers(void)
{
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    texres__image_info info;
    int half4[4] = {1, 1, 1, 1}, mixed[6] = {1, 2, 1, 0, 1, 1};
    bytes b = make_exr(-10, 5, 245, 104, half4, 4, true);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_OK);
    CHECK_EQ_INT(info.format, TEXRES__IMAGE_EXR);
    CHECK_EQ_INT(info.width, 256);
    CHECK_EQ_INT(info.height, 100);
    CHECK_EQ_INT(info.channels, 4);
    CHECK_EQ_INT(info.bytes_per_channel, 2);
    b = make_exr(0, 0, 9, 9, mixed, 6, true); /* six channels: at most RGBA; widest type wins */
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_OK);
    CHECK_EQ_INT(info.channels, 4);
    CHECK_EQ_INT(info.bytes_per_channel, 4);
    b = make_exr(0, 0, 9, 9, half4, 1, true);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_OK);
    CHECK_EQ_INT(info.channels, 1);
    /* hostile */
    b = make_exr(0, 0, 9, 9, half4, 4, false);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_exr(0, 0, 9, 9, half4, -1, true);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_exr(0, 0, 9, 9, half4, 0, true);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_exr(10, 0, 9, 9, half4, 4, true);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_exr(INT32_MIN, 0, INT32_MAX, 9, half4, 4, true);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_LIMIT);
    int bad_type[1] = {7};
    b = make_exr(0, 0, 9, 9, bad_type, 1, true);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_exr(0, 0, 9, 9, half4, 4, true);
    b.d[8 + 12 + 12] = 0xff, b.d[8 + 12 + 12 + 3] = 0x7f; /* compression attribute size: 2 GiB */
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_exr(0, 0, 9, 9, half4, 4, true);
    check_prefixes(ctx, &b, b.n - 4);
    texres_context_release(ctx);
}

static void ktx2_headers(void)
{
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    texres__image_info info;
    bytes b = make_ktx2(2048, 512);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_OK);
    CHECK_EQ_INT(info.format, TEXRES__IMAGE_KTX2);
    CHECK_EQ_INT(info.width, 2048);
    CHECK_EQ_INT(info.height, 512);
    CHECK_EQ_INT(info.channels, 4);
    CHECK_EQ_INT(info.bytes_per_channel, 1);
    b = make_ktx2(0, 512);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_INVALID_DATA);
    b = make_ktx2(0xffffffffu, 0xffffffffu);
    CHECK_EQ_INT(probe(ctx, &b, &info), TEXRES_ERROR_LIMIT);
    b = make_ktx2(16, 16);
    check_prefixes(ctx, &b, 32);
    texres_context_release(ctx);
}

static void unknown_format(void)
{
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    texres__image_info info = {0};
    const uint8_t gif[] = "GIF89a\x10\0\x10\0";
    CHECK_EQ_INT(texres__image_probe(ctx, gif, sizeof gif, "x.gif", &info), TEXRES_ERROR_UNSUPPORTED);
    CHECK(strncmp(texres_context_error(ctx), "x.gif: ", 7) == 0);
    CHECK_EQ_INT(texres__image_probe(ctx, gif, 0, "x.gif", &info), TEXRES_ERROR_INVALID_DATA);
    const uint8_t riff[] = "RIFF\0\0\0\0WAVEfmt ";
    CHECK_EQ_INT(texres__image_probe(ctx, riff, sizeof riff, "x.wav", &info), TEXRES_ERROR_UNSUPPORTED);
    CHECK_EQ_INT(info.width, 0); /* untouched on failure */
    texres_context_release(ctx);
}

/* ------------------------------------------------------------------ files */

static void probe_file_errors(void)
{
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    texres__image_info info = {0};
    CHECK_EQ_INT(texres__image_probe_file(ctx, "/nonexistent/x.png", &info), TEXRES_ERROR_IO);
    CHECK(strcmp(texres_context_error(ctx), "/nonexistent/x.png: No such file or directory") == 0);
    CHECK(texres__image_probe_file(ctx, "/tmp", &info) != TEXRES_OK);
    CHECK(strncmp(texres_context_error(ctx), "/tmp: ", 6) == 0);
    texres_context_release(ctx);
}

/* A JPEG whose frame header sits behind 3 MiB of APP1 segments: the file
 * reader has to read past its first 1 MiB. Also a truncated file. */
static void probe_file_large_exif(void)
{
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    char dir[] = "/tmp/texres-image-XXXXXX";
    REQUIRE(mkdtemp(dir));
    char path[256], cut[256];
    snprintf(path, sizeof path, "%s/big.jpg", dir);
    snprintf(cut, sizeof cut, "%s/cut.jpg", dir);
    bytes tail = make_jpeg(0xc0, 4000, 3000, 8, 3);
    FILE *f = fopen(path, "wb");
    FILE *g = fopen(cut, "wb");
    REQUIRE(f && g);
    static uint8_t seg[65535 + 2];
    seg[0] = 0xff, seg[1] = 0xe1, seg[2] = 0xff, seg[3] = 0xff;
    fwrite(tail.d, 1, 2, f); /* SOI */
    fwrite(tail.d, 1, 2, g);
    for (int i = 0; i < 48; i++) { /* 48 * 64 KiB = 3 MiB */
        fwrite(seg, 1, sizeof seg, f);
        fwrite(seg, 1, sizeof seg, g);
    }
    fwrite(tail.d + 2, 1, tail.n - 2, f);
    fwrite(seg, 1, 1000, g); /* ends inside a segment */
    fclose(f);
    fclose(g);
    texres__image_info info = {0};
    CHECK_EQ_INT(texres__image_probe_file(ctx, path, &info), TEXRES_OK);
    CHECK_EQ_INT(info.width, 4000);
    CHECK_EQ_INT(info.height, 3000);
    CHECK_EQ_INT(texres__image_probe_file(ctx, cut, &info), TEXRES_ERROR_INVALID_DATA);
    CHECK(strncmp(texres_context_error(ctx), cut, strlen(cut)) == 0);
    fprintf(stderr, "message: %s\n", texres_context_error(ctx));
    unlink(path);
    unlink(cut);
    rmdir(dir);
    texres_context_release(ctx);
}

/* A JPEG whose picture is four flat quadrants (TL red, TR green, BL blue,
 * BR white), with an APP1 Exif segment (built here, big- and little-endian
 * TIFF) of orientation 1-8: the probe's size is the picture as shown (32x16,
 * 16x32 for 5-8) and the decoded pixels are upright, each corner the stored
 * corner the EXIF table says (within 40 of 255: JPEG at 95, 4:4:4). A
 * malformed Exif segment (IFD past its end) reads as orientation 1. */
static void jpeg_exif_orientation(void)
{
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    const int W = 32, H = 16;
    static const uint8_t col[4][3] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {255, 255, 255}}; /* TL TR BL BR */
    uint8_t px[32 * 16 * 3];
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            memcpy(px + (y * W + x) * 3, col[(y >= H / 2) * 2 + (x >= W / 2)], 3);
    texres__pixels in = {.width = W, .height = H, .channels = 3, .bytes_per_channel = 1, .data = px};
    uint8_t *jpg = NULL;
    size_t jn = 0;
    REQUIRE(texres__image_encode_jpeg(ctx, &in, 95, true, "q.jpg", &jpg, &jn) == TEXRES_OK);
    /* which stored corner (0 TL, 1 TR, 2 BL, 3 BR) shows at TL, TR, BL, BR */
    static const int shown[9][4] = {{0}, {0, 1, 2, 3}, {1, 0, 3, 2}, {3, 2, 1, 0}, {2, 3, 0, 1},
                                    {0, 2, 1, 3}, {2, 0, 3, 1}, {3, 1, 2, 0}, {1, 3, 0, 2}};
    for (int o = 0; o <= 8; o++) { /* 0: a malformed segment */
        bool le = o % 2 == 1;
        uint8_t app[64];
        size_t n = 0;
        const uint8_t hdr[4] = {0xff, 0xe1, 0, 0};
        memcpy(app, hdr, 4), n = 4;
        memcpy(app + n, "Exif\0\0", 6), n += 6;
        memcpy(app + n, le ? "II\x2a\0\x08\0\0\0" : "MM\0\x2a\0\0\0\x08", 8), n += 8;
        if (o == 0) /* IFD0's offset past the segment */
            app[n - (le ? 4 : 1)] = 0x70;
        uint8_t ifd[18] = {0};
        ifd[le ? 0 : 1] = 1;                                     /* one entry */
        ifd[2] = le ? 0x12 : 0x01, ifd[3] = le ? 0x01 : 0x12;   /* tag 0x0112 */
        ifd[le ? 4 : 5] = 3;                                     /* SHORT */
        ifd[le ? 6 : 9] = 1;                                     /* count 1 */
        ifd[le ? 10 : 11] = (uint8_t)(o ? o : 6);
        memcpy(app + n, ifd, sizeof ifd), n += sizeof ifd;
        app[2] = (uint8_t)((n - 2) >> 8), app[3] = (uint8_t)(n - 2);
        size_t fn = jn + n;
        uint8_t *f = malloc(fn);
        memcpy(f, jpg, 2);
        memcpy(f + 2, app, n);
        memcpy(f + 2 + n, jpg + 2, jn - 2);
        int eo = o ? o : 1;
        texres__image_info info;
        REQUIRE(texres__image_probe(ctx, f, fn, "o.jpg", &info) == TEXRES_OK);
        CHECK_EQ_INT(info.orientation, eo);
        int sw = eo >= 5 ? H : W, shh = eo >= 5 ? W : H;
        CHECK_EQ_INT(info.width, sw);
        CHECK_EQ_INT(info.height, shh);
        texres__pixels out = {0};
        REQUIRE(texres__image_decode(ctx, f, fn, "o.jpg", &out) == TEXRES_OK);
        CHECK_EQ_INT(out.width, sw);
        CHECK_EQ_INT(out.height, shh);
        const int at[4][2] = {{2, 2}, {sw - 3, 2}, {2, shh - 3}, {sw - 3, shh - 3}};
        for (int k = 0; k < 4; k++)
            for (int c = 0; c < 3; c++) {
                int v = ((uint8_t *)out.data)[((size_t)at[k][1] * sw + at[k][0]) * 3 + c];
                if (abs(v - col[shown[eo][k]][c]) > 40) {
                    fprintf(stderr, "orientation %d corner %d channel %d: %d, expected %d\n", o, k, c, v,
                            col[shown[eo][k]][c]);
                    test_failures++;
                }
            }
        texres__pixels_free(ctx, &out);
        free(f);
    }
    texres__free(ctx, jpg);
    texres_context_release(ctx);
}

/* Random byte flips of each generated header: never a crash, and a
 * consistent answer (ASan and UBSan watch the reads). */
static void mutations(void)
{
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    int types[3] = {1, 2, 1};
    bytes seeds[] = {make_png(64, 64, 8, 3, true),   make_jpeg(0xc0, 64, 64, 8, 3), make_webp("VP8 ", 64, 64, false),
                     make_webp("VP8L", 64, 64, true), make_webp("VP8X", 64, 64, true), make_exr(0, 0, 63, 63, types, 3, true),
                     make_ktx2(64, 64)};
    uint32_t state = 12345;
    int ok = 0, failed = 0;
    for (size_t s = 0; s < sizeof seeds / sizeof seeds[0]; s++)
        for (int it = 0; it < 3000; it++) {
            bytes b = seeds[s];
            int flips = 1 + it % 4;
            for (int k = 0; k < flips; k++) {
                state = state * 1664525u + 1013904223u;
                size_t at = (state >> 8) % b.n;
                state = state * 1664525u + 1013904223u;
                b.d[at] = (uint8_t)(state >> 24);
            }
            state = state * 1664525u + 1013904223u;
            size_t n = it % 3 == 0 ? (state >> 8) % (b.n + 1) : b.n;
            texres__image_info info = {0};
            texres_result r = texres__image_probe(ctx, b.d, n, "fuzz", &info);
            if (r == TEXRES_OK) {
                ok++;
                CHECK(info.width > 0 && info.height > 0 && info.width <= 65536 && info.height <= 65536);
                CHECK(info.channels >= 1 && info.channels <= 4);
            } else {
                failed++;
                CHECK(strncmp(texres_context_error(ctx), "fuzz: ", 6) == 0);
            }
        }
    fprintf(stderr, "mutations: %d accepted, %d rejected\n", ok, failed);
    texres_context_release(ctx);
}

TEST_MAIN(TEST_CASE(jpeg_exif_orientation), TEST_CASE(shared_png), TEST_CASE(shared_jpeg), TEST_CASE(shared_exr), TEST_CASE(png_layouts),
          TEST_CASE(png_hostile), TEST_CASE(jpeg_generated), TEST_CASE(jpeg_hostile), TEST_CASE(webp_headers),
          TEST_CASE(exr_headers), TEST_CASE(ktx2_headers), TEST_CASE(unknown_format), TEST_CASE(probe_file_errors),
          TEST_CASE(probe_file_large_exif), TEST_CASE(mutations))
