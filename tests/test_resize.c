/* Image codecs and resizing (src/image/decode.c, resize.c): PNG 8/16-bit and
 * JPEG round trips, limits checked before allocation, malformed data;
 * resize against closed forms (constants stay constant, a linear ramp stays
 * linear, sRGB averaging happens in linear light, premultiplied alpha keeps
 * colour out of transparent texels, normals stay unit length), the
 * Toksvig fold, and the same bytes for any thread count. */
#include "harness.h"

#include "image/decode.h"
/* resize.h: see the resize cases */

#include <stdint.h>

static texres_context *make_ctx(int threads)
{
    texres_context *ctx = NULL;
    texres_context_options o = {.threads = threads};
    if (texres_context_create(&o, &ctx) != TEXRES_OK)
        abort();
    return ctx;
}

static texres__pixels make_pixels(texres_context *ctx, int w, int h, int ch, int bpc)
{
    texres__pixels px = {.width = w, .height = h, .channels = ch, .bytes_per_channel = bpc};
    if (texres__pixels_alloc(ctx, &px, "test") != TEXRES_OK)
        abort();
    return px;
}

static size_t sample_count(const texres__pixels *px)
{
    return (size_t)px->width * (size_t)px->height * (size_t)px->channels;
}

static inline double sample(const texres__pixels *px, int x, int y, int c)
{
    size_t i = ((size_t)y * (size_t)px->width + (size_t)x) * (size_t)px->channels + (size_t)c;
    switch (px->bytes_per_channel) {
    case 1:
        return ((const uint8_t *)px->data)[i];
    case 2:
        return ((const uint16_t *)px->data)[i];
    default:
        return ((const float *)px->data)[i];
    }
}

/* ------------------------------------------------------------------ codecs */

static void decode_png_roundtrip_8_and_16(void)
{
    texres_context *ctx = make_ctx(1);
    for (int bpc = 1; bpc <= 2; bpc++) {
        for (int ch = 1; ch <= 4; ch++) {
            texres__pixels px = make_pixels(ctx, 37, 11, ch, bpc);
            for (size_t i = 0; i < sample_count(&px); i++) {
                if (bpc == 1)
                    ((uint8_t *)px.data)[i] = (uint8_t)(i * 7 + 3);
                else
                    ((uint16_t *)px.data)[i] = (uint16_t)(i * 2971 + 5);
            }
            uint8_t *enc = NULL;
            size_t n = 0;
            REQUIRE(texres__image_encode_png(ctx, &px, "t.png", &enc, &n) == TEXRES_OK);
            texres__pixels back = {0};
            REQUIRE(texres__image_decode(ctx, enc, n, "t.png", &back) == TEXRES_OK);
            CHECK_EQ_INT(back.width, 37);
            CHECK_EQ_INT(back.height, 11);
            CHECK_EQ_INT(back.channels, ch);
            CHECK_EQ_INT(back.bytes_per_channel, bpc);
            CHECK_EQ_INT(back.format, TEXRES__IMAGE_PNG);
            CHECK(memcmp(back.data, px.data, sample_count(&px) * (size_t)bpc) == 0);
            texres__free(ctx, enc);
            texres__pixels_free(ctx, &back);
            texres__pixels_free(ctx, &px);
        }
    }
    texres_context_release(ctx);
}

static void decode_jpeg_roundtrip(void)
{
    texres_context *ctx = make_ctx(1);
    for (int ch = 1; ch <= 3; ch += 2) {
        texres__pixels px = make_pixels(ctx, 64, 48, ch, 1);
        for (int y = 0; y < 48; y++)
            for (int x = 0; x < 64; x++)
                for (int c = 0; c < ch; c++)
                    ((uint8_t *)px.data)[(y * 64 + x) * ch + c] = (uint8_t)(x * 2 + y + c * 20);
        uint8_t *enc = NULL;
        size_t n = 0;
        REQUIRE(texres__image_encode_jpeg(ctx, &px, 95, true, "t.jpg", &enc, &n) == TEXRES_OK);
        texres__pixels back = {0};
        REQUIRE(texres__image_decode(ctx, enc, n, "t.jpg", &back) == TEXRES_OK);
        CHECK_EQ_INT(back.channels, ch);
        CHECK_EQ_INT(back.format, TEXRES__IMAGE_JPEG);
        double err = 0;
        for (size_t i = 0; i < sample_count(&px); i++)
            err = fmax(err, fabs((double)((uint8_t *)back.data)[i] - ((uint8_t *)px.data)[i]));
        CHECK(err <= 6); /* a smooth ramp at quality 95 */
        texres__free(ctx, enc);
        texres__pixels_free(ctx, &back);
        texres__pixels_free(ctx, &px);
    }
    texres__pixels rgba = make_pixels(ctx, 4, 4, 4, 1);
    uint8_t *enc = NULL;
    size_t n = 0;
    CHECK(texres__image_encode_jpeg(ctx, &rgba, 95, false, "a.jpg", &enc, &n) == TEXRES_ERROR_INVALID_ARGUMENT);
    texres__pixels_free(ctx, &rgba);
    texres_context_release(ctx);
}

static void decode_shared_textures(void)
{
    texres_context *ctx = make_ctx(1);
    char path[1024];
    snprintf(path, sizeof path, "%s/scenes/DamagedHelmet/glTF/Default_albedo.jpg", test_shared_dir());
    texres__pixels px = {0};
    REQUIRE(texres__image_decode_file(ctx, path, &px) == TEXRES_OK);
    CHECK_EQ_INT(px.width, 2048);
    CHECK_EQ_INT(px.height, 2048);
    CHECK_EQ_INT(px.channels, 3);
    texres__pixels_free(ctx, &px);
    snprintf(path, sizeof path, "%s/scenes/StainedGlassLamp/glTF/StainedGlassLamp_glass_basecolor-alpha.png",
             test_shared_dir());
    REQUIRE(texres__image_decode_file(ctx, path, &px) == TEXRES_OK);
    CHECK_EQ_INT(px.channels, 4);
    CHECK(px.width > 0 && px.height > 0);
    texres__pixels_free(ctx, &px);
    texres_context_release(ctx);
}

static void decode_limits_before_allocation(void)
{
    texres_context *ctx = NULL;
    texres_context_options o = {.threads = 1, .limits = {.max_image_side = 16}};
    REQUIRE(texres_context_create(&o, &ctx) == TEXRES_OK);
    texres_context *big = make_ctx(1);
    texres__pixels px = make_pixels(big, 32, 8, 3, 1);
    memset(px.data, 100, sample_count(&px));
    uint8_t *enc = NULL;
    size_t n = 0;
    REQUIRE(texres__image_encode_png(big, &px, "t.png", &enc, &n) == TEXRES_OK);
    texres__pixels back = {0};
    CHECK(texres__image_decode(ctx, enc, n, "t.png", &back) == TEXRES_ERROR_LIMIT);
    CHECK(back.data == NULL);
    CHECK(strstr(texres_context_error(ctx), "t.png") != NULL);
    texres__free(big, enc);
    REQUIRE(texres__image_encode_jpeg(big, &px, 90, false, "t.jpg", &enc, &n) == TEXRES_OK);
    CHECK(texres__image_decode(ctx, enc, n, "t.jpg", &back) == TEXRES_ERROR_LIMIT);
    texres__free(big, enc);
    texres__pixels_free(big, &px);
    texres_context_release(big);
    texres_context_release(ctx);
}

static void decode_malformed(void)
{
    texres_context *ctx = make_ctx(1);
    texres__pixels px = make_pixels(ctx, 40, 40, 3, 1);
    for (size_t i = 0; i < sample_count(&px); i++)
        ((uint8_t *)px.data)[i] = (uint8_t)(i * 31);
    const char *names[2] = {"t.png", "t.jpg"};
    for (int f = 0; f < 2; f++) {
        uint8_t *enc = NULL;
        size_t n = 0;
        REQUIRE((f == 0 ? texres__image_encode_png(ctx, &px, names[f], &enc, &n)
                        : texres__image_encode_jpeg(ctx, &px, 90, false, names[f], &enc, &n)) == TEXRES_OK);
        texres__pixels back = {0};
        /* truncated: every prefix either fails cleanly or (JPEG) decodes with a warning */
        for (size_t cut = 1; cut < n; cut += n / 13 + 1) {
            texres_result r = texres__image_decode(ctx, enc, cut, names[f], &back);
            CHECK(r == TEXRES_OK || r == TEXRES_ERROR_INVALID_DATA || r == TEXRES_ERROR_UNSUPPORTED);
            texres__pixels_free(ctx, &back);
        }
        /* corrupted body */
        for (size_t i = n / 3; i < n; i += 17)
            enc[i] ^= 0x5a;
        texres_result r = texres__image_decode(ctx, enc, n, names[f], &back);
        CHECK(r == TEXRES_OK || r == TEXRES_ERROR_INVALID_DATA);
        texres__pixels_free(ctx, &back);
        texres__free(ctx, enc);
    }
    static const uint8_t junk[] = "GIF89a not an image texres reads";
    texres__pixels back = {0};
    CHECK(texres__image_decode(ctx, junk, sizeof junk, "x.gif", &back) == TEXRES_ERROR_UNSUPPORTED);
    texres__pixels_free(ctx, &px);
    texres_context_release(ctx);
}

TEST_MAIN(TEST_CASE(decode_png_roundtrip_8_and_16), TEST_CASE(decode_jpeg_roundtrip), TEST_CASE(decode_shared_textures),
          TEST_CASE(decode_limits_before_allocation), TEST_CASE(decode_malformed))
