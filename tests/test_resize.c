/* Image codecs and resizing (src/image/decode.c, resize.c): PNG 8/16-bit and
 * JPEG round trips, limits checked before allocation, malformed data;
 * resize against closed forms (constants stay constant, a linear ramp stays
 * linear, sRGB averaging happens in linear light, premultiplied alpha keeps
 * colour out of transparent texels, normals stay unit length), the
 * Toksvig fold, power-of-two reductions as mip chains, and the same bytes
 * for any thread count. */
#include "harness.h"

#include "image/decode.h"
#include "image/resize.h"

#include <stdint.h>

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

static double sample(const texres__pixels *px, int x, int y, int c)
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
    texres_context *ctx = test_context(1);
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
    texres_context *ctx = test_context(1);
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
    texres_context *ctx = test_context(1);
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
    texres_context *big = test_context(1);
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
    texres_context *ctx = test_context(1);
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

/* ------------------------------------------------------------------ resize */

static uint32_t rng_next(uint32_t *s)
{
    *s = *s * 1664525u + 1013904223u;
    return *s >> 8;
}

static void resize_constant_stays_constant(void)
{
    texres_context *ctx = test_context(2);
    static const texres__resize_kind kinds[3] = {TEXRES__RESIZE_COLOR, TEXRES__RESIZE_DATA, TEXRES__RESIZE_NORMAL};
    for (int k = 0; k < 3; k++) {
        texres__pixels px = make_pixels(ctx, 200, 120, 4, 1);
        static const uint8_t v[4] = {200, 90, 230, 180};
        for (size_t i = 0; i < sample_count(&px); i++)
            ((uint8_t *)px.data)[i] = v[i % 4];
        static const int sizes[][2] = {{100, 60}, {37, 13}, {1, 1}, {200, 30}, {7, 120}};
        for (int s = 0; s < 5; s++) {
            texres__resize_options o = {.kind = kinds[k]};
            texres__pixels out = {0};
            REQUIRE(texres__resize(ctx, &px, sizes[s][0], sizes[s][1], &o, "c", &out) == TEXRES_OK);
            CHECK_EQ_INT(out.width, sizes[s][0]);
            CHECK_EQ_INT(out.height, sizes[s][1]);
            double worst = 0;
            double ref[4];
            for (int c = 0; c < 4; c++)
                ref[c] = v[c];
            if (kinds[k] == TEXRES__RESIZE_NORMAL) { /* the constant normal, renormalized */
                double n[3], len = 0;
                for (int c = 0; c < 3; c++)
                    n[c] = v[c] / 255.0 * 2 - 1, len += n[c] * n[c];
                for (int c = 0; c < 3; c++)
                    ref[c] = (n[c] / sqrt(len) * 0.5 + 0.5) * 255;
            }
            for (int y = 0; y < out.height; y++)
                for (int x = 0; x < out.width; x++)
                    for (int c = 0; c < 4; c++)
                        worst = fmax(worst, fabs(sample(&out, x, y, c) - ref[c]));
            CHECK(worst <= 1.0);
            texres__pixels_free(ctx, &out);
        }
        texres__pixels_free(ctx, &px);
    }
    texres_context_release(ctx);
}

static void resize_colour_in_linear_light(void)
{
    texres_context *ctx = test_context(2);
    texres__pixels px = make_pixels(ctx, 64, 64, 3, 1);
    for (int y = 0; y < 64; y++)
        for (int x = 0; x < 64; x++)
            for (int c = 0; c < 3; c++)
                ((uint8_t *)px.data)[(y * 64 + x) * 3 + c] = ((x + y) & 1) ? 255 : 0;
    texres__resize_options o = {.kind = TEXRES__RESIZE_COLOR};
    texres__pixels out = {0};
    REQUIRE(texres__resize(ctx, &px, 16, 16, &o, "checker", &out) == TEXRES_OK);
    /* half white, half black in linear light is 0.5 linear = sRGB 187.5 */
    double expect = texres__linear_to_srgb(0.5f) * 255.0;
    for (int y = 2; y < 14; y++)
        for (int x = 2; x < 14; x++)
            CHECK_NEAR(sample(&out, x, y, 0), expect, 1.0);
    texres__pixels_free(ctx, &out);
    o.kind = TEXRES__RESIZE_DATA; /* as stored: the plain mean */
    REQUIRE(texres__resize(ctx, &px, 16, 16, &o, "checker", &out) == TEXRES_OK);
    CHECK_NEAR(sample(&out, 8, 8, 1), 127.5, 1.0);
    texres__pixels_free(ctx, &out);
    texres__pixels_free(ctx, &px);
    texres_context_release(ctx);
}

static void resize_premultiplied_alpha(void)
{
    texres_context *ctx = test_context(2);
    texres__pixels px = make_pixels(ctx, 64, 64, 4, 1);
    for (int y = 0; y < 64; y++)
        for (int x = 0; x < 64; x++) {
            uint8_t *p = (uint8_t *)px.data + (y * 64 + x) * 4;
            bool red = (x + y) & 1;
            p[0] = red ? 255 : 0, p[1] = red ? 0 : 255, p[2] = 0, p[3] = red ? 255 : 0;
        }
    texres__resize_options o = {.kind = TEXRES__RESIZE_COLOR};
    texres__pixels out = {0};
    REQUIRE(texres__resize(ctx, &px, 16, 16, &o, "alpha", &out) == TEXRES_OK);
    for (int y = 2; y < 14; y++)
        for (int x = 2; x < 14; x++) {
            CHECK_NEAR(sample(&out, x, y, 0), 255, 1.0); /* the visible texels' colour */
            CHECK_NEAR(sample(&out, x, y, 1), 0, 1.0);   /* no green from invisible texels */
            CHECK_NEAR(sample(&out, x, y, 3), 127.5, 1.0);
        }
    texres__pixels_free(ctx, &out);
    texres__pixels_free(ctx, &px);
    texres_context_release(ctx);
}

static void resize_linear_ramp_data(void)
{
    texres_context *ctx = test_context(2);
    texres__pixels px = make_pixels(ctx, 512, 40, 1, 4);
    for (int y = 0; y < 40; y++)
        for (int x = 0; x < 512; x++)
            ((float *)px.data)[y * 512 + x] = ((float)x + 0.5f) / 512.0f;
    for (int f = 0; f < 2; f++) {
        static const int widths[3] = {128, 100, 17};
        for (int wi = 0; wi < 3; wi++) {
            int w = widths[wi];
            texres__resize_options o = {.kind = TEXRES__RESIZE_DATA, .filter = (texres__resize_filter)f};
            texres__pixels out = {0};
            REQUIRE(texres__resize(ctx, &px, w, 10, &o, "ramp", &out) == TEXRES_OK);
            /* away from the edges a symmetric, normalized kernel reproduces a linear function */
            int margin = (int)ceil(4.0 * w / 512.0 * 512.0 / w) + 1;
            for (int x = margin; x < w - margin; x++)
                CHECK_NEAR(sample(&out, x, 5, 0), ((double)x + 0.5) / w, 2e-5);
            texres__pixels_free(ctx, &out);
        }
    }
    texres__pixels_free(ctx, &px);
    texres_context_release(ctx);
}

static void resize_normals_unit_length(void)
{
    texres_context *ctx = test_context(2);
    texres__pixels px = make_pixels(ctx, 128, 128, 3, 1);
    uint32_t seed = 7;
    for (int y = 0; y < 128; y++)
        for (int x = 0; x < 128; x++) {
            double a = (rng_next(&seed) % 1000) / 1000.0 * 2 * M_PI, tilt = (x < 64) ? 0.0 : 0.6;
            double n[3] = {sin(tilt) * cos(a), sin(tilt) * sin(a), cos(tilt)};
            for (int c = 0; c < 3; c++)
                ((uint8_t *)px.data)[(y * 128 + x) * 3 + c] = (uint8_t)lrint((n[c] * 0.5 + 0.5) * 255);
        }
    float *len = calloc(32 * 32, sizeof *len);
    texres__resize_options o = {.kind = TEXRES__RESIZE_NORMAL, .out_normal_length = len};
    texres__pixels out = {0};
    REQUIRE(texres__resize(ctx, &px, 32, 32, &o, "normals", &out) == TEXRES_OK);
    for (int y = 0; y < 32; y++)
        for (int x = 0; x < 32; x++) {
            double l2 = 0;
            for (int c = 0; c < 3; c++) {
                double v = sample(&out, x, y, c) / 255.0 * 2 - 1;
                l2 += v * v;
            }
            CHECK_NEAR(sqrt(l2), 1.0, 0.01);
        }
    /* the flat half keeps its length; the jittered half loses about 1 - cos(0.6) */
    CHECK_NEAR(len[8 * 32 + 4], 1.0, 0.003);
    CHECK(len[8 * 32 + 28] < 0.9f && len[8 * 32 + 28] > 0.75f);
    free(len);
    texres__pixels_free(ctx, &out);
    texres__pixels_free(ctx, &px);
    texres_context_release(ctx);
}

static void resize_same_bytes_any_threads(void)
{
    texres__pixels ref = {0};
    texres_context *c1 = test_context(1);
    texres__pixels px = make_pixels(c1, 301, 257, 4, 1);
    uint32_t seed = 3;
    for (size_t i = 0; i < sample_count(&px); i++)
        ((uint8_t *)px.data)[i] = (uint8_t)rng_next(&seed);
    texres__resize_options o = {.kind = TEXRES__RESIZE_COLOR};
    REQUIRE(texres__resize(c1, &px, 75, 64, &o, "t", &ref) == TEXRES_OK);
    for (int threads = 2; threads <= 5; threads += 3) {
        texres_context *cn = test_context(threads);
        texres__pixels out = {0};
        REQUIRE(texres__resize(cn, &px, 75, 64, &o, "t", &out) == TEXRES_OK);
        CHECK(memcmp(out.data, ref.data, sample_count(&ref)) == 0);
        texres__pixels_free(cn, &out);
        texres_context_release(cn);
    }
    o.serial = 1;
    texres__pixels out = {0};
    REQUIRE(texres__resize(c1, &px, 75, 64, &o, "t", &out) == TEXRES_OK);
    CHECK(memcmp(out.data, ref.data, sample_count(&ref)) == 0);
    texres__pixels_free(c1, &out);
    texres__pixels_free(c1, &ref);
    texres__pixels_free(c1, &px);
    texres_context_release(c1);
}

static void resize_box_prefilter_close_to_exact(void)
{
    texres_context *ctx = test_context(2);
    int W = 1024;
    texres__pixels px = make_pixels(ctx, W, W, 1, 4);
    for (int y = 0; y < W; y++)
        for (int x = 0; x < W; x++) /* band-limited content below the output's Nyquist, plus fine detail */
            ((float *)px.data)[(size_t)y * W + x] = 0.5f + 0.25f * sinf(x * 0.02f) * cosf(y * 0.03f) +
                                                  0.2f * sinf(x * 1.3f + y * 0.7f);
    texres__resize_options box = {.kind = TEXRES__RESIZE_DATA, .one_step = 1},
                           exact = {.kind = TEXRES__RESIZE_DATA, .no_box = 1, .one_step = 1};
    texres__pixels a = {0}, b = {0};
    REQUIRE(texres__resize(ctx, &px, 64, 64, &box, "box", &a) == TEXRES_OK);
    REQUIRE(texres__resize(ctx, &px, 64, 64, &exact, "exact", &b) == TEXRES_OK);
    double se = 0;
    for (int i = 0; i < 64 * 64; i++) {
        double d = ((float *)a.data)[i] - ((float *)b.data)[i];
        se += d * d;
    }
    double psnr = 10 * log10(1.0 / (se / (64 * 64) + 1e-20));
    fprintf(stderr, "box prefilter vs exact at 16:1: PSNR %.1f dB\n", psnr);
    CHECK(psnr > 45);
    texres__pixels_free(ctx, &a);
    texres__pixels_free(ctx, &b);
    texres__pixels_free(ctx, &px);
    texres_context_release(ctx);
}

static void resize_same_size_is_identity(void)
{
    texres_context *ctx = test_context(2);
    texres__pixels px = make_pixels(ctx, 33, 20, 3, 2);
    uint32_t seed = 11;
    for (size_t i = 0; i < sample_count(&px); i++)
        ((uint16_t *)px.data)[i] = (uint16_t)rng_next(&seed);
    texres__resize_options o = {.kind = TEXRES__RESIZE_DATA};
    texres__pixels out = {0};
    REQUIRE(texres__resize(ctx, &px, 33, 20, &o, "same", &out) == TEXRES_OK);
    CHECK_EQ_INT(out.bytes_per_channel, 2);
    CHECK(memcmp(out.data, px.data, sample_count(&px) * 2) == 0);
    texres__pixels_free(ctx, &out);
    texres__pixels_free(ctx, &px);
    texres_context_release(ctx);
}

/* A resize along one axis only (its other axis skips its pass) gives the
 * transpose of the same resize along the other axis, to the bit, with and
 * without the box prefilter: the same sums in the same order either way. */
static void resize_one_axis_is_transpose(void)
{
    texres_context *ctx = test_context(2);
    static const int sizes[2][2] = {{512, 32}, {64, 24}}; /* 16x with the box, 2.67x without */
    for (int si = 0; si < 2; si++) {
        int n = sizes[si][0], m = sizes[si][1];
        texres__pixels tall = make_pixels(ctx, 8, n, 2, 1), wide = make_pixels(ctx, n, 8, 2, 1);
        uint32_t seed = 5;
        for (int y = 0; y < n; y++)
            for (int x = 0; x < 8; x++)
                for (int c = 0; c < 2; c++) {
                    uint8_t v = (uint8_t)rng_next(&seed);
                    ((uint8_t *)tall.data)[((size_t)y * 8 + (size_t)x) * 2 + (size_t)c] = v;
                    ((uint8_t *)wide.data)[((size_t)x * (size_t)n + (size_t)y) * 2 + (size_t)c] = v;
                }
        for (int kind = 0; kind < 2; kind++) {
            texres__resize_options o = {.kind = kind ? TEXRES__RESIZE_DATA : TEXRES__RESIZE_COLOR, .one_step = 1};
            texres__pixels a = {0}, b = {0};
            REQUIRE(texres__resize(ctx, &tall, 8, m, &o, "tall", &a) == TEXRES_OK);
            REQUIRE(texres__resize(ctx, &wide, m, 8, &o, "wide", &b) == TEXRES_OK);
            int same = 1;
            for (int y = 0; y < m; y++)
                for (int x = 0; x < 8; x++)
                    for (int c = 0; c < 2; c++)
                        same &= ((uint8_t *)a.data)[((size_t)y * 8 + (size_t)x) * 2 + (size_t)c] ==
                                ((uint8_t *)b.data)[((size_t)x * (size_t)m + (size_t)y) * 2 + (size_t)c];
            CHECK(same);
            texres__pixels_free(ctx, &a);
            texres__pixels_free(ctx, &b);
        }
        texres__pixels_free(ctx, &tall);
        texres__pixels_free(ctx, &wide);
    }
    texres_context_release(ctx);
}

/* A reduction by a power of two per axis is the mip chain: per level u
 * halved, then v, each from the one before (the content analysis's
 * levels), to the bit; and that is not what one step gives. */
static void resize_power_of_two_is_chain(void)
{
    texres_context *ctx = test_context(2);
    texres__resizer *rz = NULL;
    REQUIRE(texres__resizer_create(ctx, &rz) == TEXRES_OK);
    /* source size, target size, and the axes halved in order (0 u, 1 v) */
    static const struct {
        int w, h, tw, th, steps;
        const char *order;
    } cases[] = {
        {64, 40, 16, 10, 4, "0101"}, {64, 40, 16, 20, 3, "010"}, {1, 64, 1, 16, 2, "11"}, {48, 8, 6, 1, 6, "010101"}};
    for (size_t ci = 0; ci < sizeof cases / sizeof cases[0]; ci++)
        for (int kind = 0; kind < 3; kind++) {
            texres__pixels px = make_pixels(ctx, cases[ci].w, cases[ci].h, 3, 1);
            uint32_t seed = 3 + (uint32_t)ci;
            for (size_t i = 0; i < sample_count(&px); i++)
                ((uint8_t *)px.data)[i] = (uint8_t)rng_next(&seed);
            texres__resize_options o = {.kind = (texres__resize_kind)kind};
            texres__pixels got = {0}, one = {0}, cur = px;
            REQUIRE(texres__resize(ctx, &px, cases[ci].tw, cases[ci].th, &o, "t", &got) == TEXRES_OK);
            for (int k = 0; k < cases[ci].steps; k++) {
                bool u = cases[ci].order[k] == '0';
                texres__pixels next = make_pixels(ctx, u ? cur.width / 2 : cur.width, u ? cur.height : cur.height / 2,
                                                  3, 1);
                REQUIRE(texres__resizer_run(rz, &cur, &next, &o, "t") == TEXRES_OK);
                if (k > 0)
                    texres__pixels_free(ctx, &cur);
                cur = next;
            }
            CHECK(texres__resize_chains(cases[ci].w, cases[ci].h, cases[ci].tw, cases[ci].th));
            CHECK_EQ_INT(got.width, cur.width);
            CHECK_EQ_INT(got.height, cur.height);
            CHECK(memcmp(got.data, cur.data, sample_count(&cur)) == 0);
            o.one_step = 1;
            REQUIRE(texres__resize(ctx, &px, cases[ci].tw, cases[ci].th, &o, "t", &one) == TEXRES_OK);
            CHECK(memcmp(one.data, cur.data, sample_count(&cur)) != 0);
            texres__pixels_free(ctx, &cur);
            texres__pixels_free(ctx, &got);
            texres__pixels_free(ctx, &one);
            texres__pixels_free(ctx, &px);
        }
    /* not a chain: another size, the same size, an enlargement */
    CHECK(!texres__resize_chains(64, 40, 24, 10));
    CHECK(!texres__resize_chains(64, 40, 64, 40));
    CHECK(!texres__resize_chains(64, 40, 128, 20));
    texres__resizer_release(rz);
    texres_context_release(ctx);
}

static void toksvig_roughness(void)
{
    CHECK_NEAR(texres__toksvig_roughness(0.5f, 1.0f), 0.5, 1e-6);
    CHECK(texres__toksvig_roughness(0.5f, 0.95f) > 0.5f);
    CHECK(texres__toksvig_roughness(0.2f, 0.9f) > texres__toksvig_roughness(0.2f, 0.95f));
    CHECK_NEAR(texres__toksvig_roughness(0.9f, 0.1f), 1.0, 1e-6); /* clamped */
    /* alpha'^2 = alpha^2 + 2 (1 - len) / len */
    double a2 = pow(0.3, 4) + 2 * (1 - 0.99) / 0.99;
    CHECK_NEAR(texres__toksvig_roughness(0.3f, 0.99f), pow(a2, 0.25), 1e-5);
    CHECK_NEAR(texres__srgb_to_linear(texres__linear_to_srgb(0.3f)), 0.3, 1e-6);
}

TEST_MAIN(TEST_CASE(decode_png_roundtrip_8_and_16), TEST_CASE(decode_jpeg_roundtrip), TEST_CASE(decode_shared_textures),
          TEST_CASE(decode_limits_before_allocation), TEST_CASE(decode_malformed),
          TEST_CASE(resize_constant_stays_constant), TEST_CASE(resize_colour_in_linear_light),
          TEST_CASE(resize_premultiplied_alpha), TEST_CASE(resize_linear_ramp_data),
          TEST_CASE(resize_normals_unit_length), TEST_CASE(resize_same_bytes_any_threads),
          TEST_CASE(resize_box_prefilter_close_to_exact), TEST_CASE(resize_same_size_is_identity),
          TEST_CASE(resize_one_axis_is_transpose), TEST_CASE(resize_power_of_two_is_chain),
          TEST_CASE(toksvig_roughness))
