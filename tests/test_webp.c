/* WebP (src/image/webp.c): images made here with libwebp's own simple
 * encoder decode exactly (lossless) or within 35 dB PSNR (lossy, quality
 * 90, a smooth picture); texres's encoder round-trips exactly when
 * lossless and keeps lossy lossy; sizes over the context's limits are
 * refused before pixels are allocated; every prefix of a file and flipped
 * bytes in its body fail cleanly (or decode to the probed size). */
#include "harness.h"

#include "image/decode.h"

#include <webp/decode.h>
#include <webp/encode.h>

static texres_context *make_ctx(uint32_t max_side)
{
    texres_context_options o = {0};
    o.limits.max_image_side = max_side;
    texres_context *ctx = NULL;
    if (texres_context_create(&o, &ctx) != TEXRES_OK)
        return NULL;
    return ctx;
}

/* A smooth gradient with a soft alpha ramp (c = 3 or 4 channels). */
static uint8_t *picture(int w, int h, int c)
{
    uint8_t *px = malloc((size_t)w * h * c);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            uint8_t *p = px + ((size_t)y * w + x) * c;
            p[0] = (uint8_t)(x * 255 / (w - 1));
            p[1] = (uint8_t)(y * 255 / (h - 1));
            p[2] = (uint8_t)(128 + 60 * sin(x * 0.05) * cos(y * 0.07));
            if (c == 4)
                p[3] = (uint8_t)(40 + (x + y) * 200 / (w + h - 2));
        }
    return px;
}

static double psnr(const uint8_t *a, const uint8_t *b, size_t n)
{
    double s = 0;
    for (size_t i = 0; i < n; i++)
        s += ((double)a[i] - b[i]) * ((double)a[i] - b[i]);
    return s == 0 ? INFINITY : 10 * log10(255.0 * 255.0 * (double)n / s);
}

static void decode_lossless_exact(void)
{
    texres_context *ctx = make_ctx(0);
    REQUIRE(ctx);
    for (int c = 3; c <= 4; c++) {
        int w = 97, h = 61; /* odd sizes: no row padding hides */
        uint8_t *px = picture(w, h, c), *enc = NULL;
        size_t n = c == 4 ? WebPEncodeLosslessRGBA(px, w, h, w * 4, &enc) : WebPEncodeLosslessRGB(px, w, h, w * 3, &enc);
        REQUIRE(n > 0);
        texres__pixels out = {0};
        REQUIRE(texres__image_decode(ctx, enc, n, "l.webp", &out) == TEXRES_OK);
        CHECK_EQ_INT(out.width, w);
        CHECK_EQ_INT(out.height, h);
        CHECK_EQ_INT(out.channels, c);
        CHECK_EQ_INT(out.bytes_per_channel, 1);
        CHECK_EQ_INT(out.format, TEXRES__IMAGE_WEBP);
        CHECK(memcmp(out.data, px, (size_t)w * h * c) == 0);
        CHECK(texres__webp_is_lossless(enc, n));
        texres__pixels_free(ctx, &out);
        WebPFree(enc);
        free(px);
    }
    texres_context_release(ctx);
}

static void decode_lossy(void)
{
    texres_context *ctx = make_ctx(0);
    REQUIRE(ctx);
    int w = 128, h = 96;
    uint8_t *px = picture(w, h, 3), *enc = NULL;
    size_t n = WebPEncodeRGB(px, w, h, w * 3, 90, &enc);
    REQUIRE(n > 0);
    CHECK(!texres__webp_is_lossless(enc, n));
    texres__pixels out = {0};
    REQUIRE(texres__image_decode(ctx, enc, n, "y.webp", &out) == TEXRES_OK);
    CHECK_EQ_INT(out.channels, 3);
    double p = psnr(out.data, px, (size_t)w * h * 3);
    fprintf(stderr, "lossy q90 decode: %.1f dB\n", p);
    CHECK(p > 35);
    texres__pixels_free(ctx, &out);
    WebPFree(enc);
    free(px);
    texres_context_release(ctx);
}

/* texres's encoder: lossless RGBA exact (alpha 0 texels keep their colour:
 * exact mode), lossy within 35 dB at quality 90 and a VP8 stream; gray
 * expands to RGB. */
static void encode_roundtrip(void)
{
    texres_context *ctx = make_ctx(0);
    REQUIRE(ctx);
    int w = 80, h = 50;
    uint8_t *px = picture(w, h, 4);
    for (int i = 0; i < 40; i++)
        px[i * 4 + 3] = 0; /* transparent, with colour */
    texres__pixels in = {.width = w, .height = h, .channels = 4, .bytes_per_channel = 1, .data = px};
    uint8_t *enc = NULL;
    size_t n = 0;
    REQUIRE(texres__image_encode_webp(ctx, &in, true, 90, "e.webp", &enc, &n) == TEXRES_OK);
    CHECK(texres__webp_is_lossless(enc, n));
    texres__pixels out = {0};
    REQUIRE(texres__image_decode(ctx, enc, n, "e.webp", &out) == TEXRES_OK);
    CHECK(out.channels == 4 && memcmp(out.data, px, (size_t)w * h * 4) == 0);
    texres__pixels_free(ctx, &out);
    texres__free(ctx, enc);
    in.channels = 3;
    uint8_t *rgb = picture(w, h, 3);
    in.data = rgb;
    REQUIRE(texres__image_encode_webp(ctx, &in, false, 90, "e.webp", &enc, &n) == TEXRES_OK);
    CHECK(!texres__webp_is_lossless(enc, n));
    REQUIRE(texres__image_decode(ctx, enc, n, "e.webp", &out) == TEXRES_OK);
    CHECK(out.channels == 3 && psnr(out.data, rgb, (size_t)w * h * 3) > 35);
    texres__pixels_free(ctx, &out);
    texres__free(ctx, enc);
    uint8_t gray[6] = {0, 50, 100, 150, 200, 250};
    texres__pixels g = {.width = 3, .height = 2, .channels = 1, .bytes_per_channel = 1, .data = gray};
    REQUIRE(texres__image_encode_webp(ctx, &g, true, 90, "g.webp", &enc, &n) == TEXRES_OK);
    REQUIRE(texres__image_decode(ctx, enc, n, "g.webp", &out) == TEXRES_OK);
    CHECK_EQ_INT(out.channels, 3);
    for (int i = 0; i < 6; i++)
        CHECK(((uint8_t *)out.data)[i * 3] == gray[i] && ((uint8_t *)out.data)[i * 3 + 2] == gray[i]);
    texres__pixels_free(ctx, &out);
    texres__free(ctx, enc);
    CHECK(texres__image_encode_webp(ctx, &g, false, 0, "g.webp", &enc, &n) == TEXRES_ERROR_INVALID_ARGUMENT);
    uint16_t deep[4] = {0};
    texres__pixels d16 = {.width = 2, .height = 2, .channels = 1, .bytes_per_channel = 2, .data = deep};
    CHECK(texres__image_encode_webp(ctx, &d16, true, 90, "d.webp", &enc, &n) == TEXRES_ERROR_INVALID_ARGUMENT);
    free(px);
    free(rgb);
    texres_context_release(ctx);
}

/* A 300x200 image under a 256-texel side limit: refused from the header. */
static void limits_and_hostile(void)
{
    int w = 300, h = 200;
    uint8_t *px = picture(w, h, 3), *enc = NULL;
    size_t n = WebPEncodeLosslessRGB(px, w, h, w * 3, &enc);
    REQUIRE(n > 0);
    texres_context *small = make_ctx(256), *ctx = make_ctx(0);
    REQUIRE(small && ctx);
    texres__pixels out = {0};
    CHECK_EQ_INT(texres__image_decode(small, enc, n, "big.webp", &out), TEXRES_ERROR_LIMIT);
    CHECK(out.data == NULL);
    /* every prefix fails with a clean error */
    for (size_t k = 0; k < n; k += k < 64 ? 1 : 97) {
        texres_result r = texres__image_decode(ctx, enc, k, "cut.webp", &out);
        CHECK(r == TEXRES_ERROR_INVALID_DATA || r == TEXRES_ERROR_UNSUPPORTED);
        CHECK(out.data == NULL);
    }
    /* flipped bytes in the body: an error, or pixels of the probed size */
    uint8_t *m = malloc(n);
    for (size_t k = 30; k < n; k += 13) {
        memcpy(m, enc, n);
        m[k] ^= 0x5a;
        texres_result r = texres__image_decode(ctx, m, n, "flip.webp", &out);
        if (r == TEXRES_OK) {
            CHECK(out.width == w && out.height == h);
            texres__pixels_free(ctx, &out);
        } else {
            CHECK(r == TEXRES_ERROR_INVALID_DATA || r == TEXRES_ERROR_UNSUPPORTED);
        }
    }
    free(m);
    WebPFree(enc);
    free(px);
    texres_context_release(small);
    texres_context_release(ctx);
}

TEST_MAIN(TEST_CASE(decode_lossless_exact), TEST_CASE(decode_lossy), TEST_CASE(encode_roundtrip),
          TEST_CASE(limits_and_hostile))
