/* The vector paths of resize.c and content.c against their scalar code
 * (simd_ref.c): the same bytes from every resize (kinds, channels, sample
 * types, shrinking, one-axis halvings, box prefilter, enlarging, serial and
 * threaded, into a reused resizer) and the same floats from the content
 * analysis. Tolerance: none, bit for bit. */
#include "harness.h"

#include "simd_ref.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

static uint32_t rng_next(uint32_t *s)
{
    *s = *s * 1664525u + 1013904223u;
    return *s >> 8;
}

static size_t pixel_bytes(const texres__pixels *px)
{
    return (size_t)px->width * (size_t)px->height * (size_t)px->channels * (size_t)px->bytes_per_channel;
}

/* Random texels, with runs of extremes (0, full scale) and, for floats,
 * values outside [0, 1], exact zeros and zero vectors (the normal
 * fallback). smooth: a gradient under the noise. */
static texres__pixels make_image(texres_context *ctx, int w, int h, int ch, int bpc, uint32_t seed)
{
    texres__pixels px = {.width = w, .height = h, .channels = ch, .bytes_per_channel = bpc};
    if (texres__pixels_alloc(ctx, &px, "t") != TEXRES_OK)
        abort();
    size_t n = (size_t)w * (size_t)h * (size_t)ch;
    for (size_t i = 0; i < n; i++) {
        uint32_t r = rng_next(&seed), kind = r % 16;
        double v = (double)(rng_next(&seed) % 10000) / 9999.0;
        if (kind == 0)
            v = 0;
        else if (kind == 1)
            v = 1;
        else if (kind < 8)
            v = 0.5 + 0.4 * sin((double)(i / (size_t)ch) * 0.05) + 0.1 * (v - 0.5);
        switch (bpc) {
        case 1:
            ((uint8_t *)px.data)[i] = (uint8_t)lrint(v * 255);
            break;
        case 2:
            ((uint16_t *)px.data)[i] = (uint16_t)lrint(v * 65535);
            break;
        default:
            ((float *)px.data)[i] = kind == 2 ? (float)(v * 3 - 1) : kind == 3 ? 0.0f : (float)(v * 2 - 1);
            break;
        }
    }
    return px;
}

static void resize_matches_scalar(void)
{
    static const int sizes[][4] = {{37, 23, 18, 23}, {37, 23, 37, 11}, {18, 23, 9, 11}, {37, 23, 5, 3},
                                   {96, 64, 7, 5},   {13, 7, 29, 15},  {5, 1, 2, 1},    {1, 6, 1, 3},
                                   {64, 64, 32, 64}, {64, 64, 64, 32}, {3, 3, 1, 1},    {2, 2, 2, 2}};
    static const int bpcs[] = {1, 2, 4};
    int cases = 0;
    for (int threads = 1; threads <= 2; threads++) {
        texres_context *ctx = test_context(threads);
        for (int kind = 0; kind < 3; kind++)
            for (int ch = 1; ch <= 4; ch++)
                for (int b = 0; b < 3; b++)
                    for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++) {
                        const int *z = sizes[s];
                        texres__pixels px = make_image(ctx, z[0], z[1], ch, bpcs[b], (uint32_t)(s * 131 + ch * 7 + b));
                        float len_a[64 * 64], len_b[64 * 64];
                        texres__resize_options o = {.kind = (texres__resize_kind)kind, .serial = threads == 1};
                        texres__pixels a = {0}, r = {0};
                        if (kind == TEXRES__RESIZE_NORMAL)
                            o.out_normal_length = len_a;
                        REQUIRE(texres__resize(ctx, &px, z[2], z[3], &o, "t", &a) == TEXRES_OK);
                        if (kind == TEXRES__RESIZE_NORMAL)
                            o.out_normal_length = len_b;
                        REQUIRE(ref_resize(ctx, &px, z[2], z[3], &o, "t", &r) == TEXRES_OK);
                        CHECK(memcmp(a.data, r.data, pixel_bytes(&a)) == 0);
                        if (kind == TEXRES__RESIZE_NORMAL && ch >= 3)
                            CHECK(memcmp(len_a, len_b, (size_t)z[2] * (size_t)z[3] * sizeof(float)) == 0);
                        texres__pixels_free(ctx, &a);
                        texres__pixels_free(ctx, &r);
                        texres__pixels_free(ctx, &px);
                        cases++;
                    }
        texres_context_release(ctx);
    }
    CHECK_EQ_INT(cases, 2 * 3 * 4 * 3 * 12);
}

/* One resizer for a pyramid of sizes, large then small then large again
 * (its scratch grown and reused), into the caller's pixels. */
static void resizer_reuse_matches_resize(void)
{
    texres_context *ctx = test_context(1);
    texres__resizer *rz = NULL;
    REQUIRE(texres__resizer_create(ctx, &rz) == TEXRES_OK);
    static const int sizes[][4] = {{80, 40, 40, 40}, {40, 40, 40, 20}, {9, 5, 4, 5}, {80, 40, 80, 20}, {7, 9, 3, 2}};
    for (int kind = 0; kind < 3; kind++)
        for (int ch = 3; ch <= 4; ch++)
            for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++) {
                const int *z = sizes[s];
                texres__pixels px = make_image(ctx, z[0], z[1], ch, 1, (uint32_t)(s + 17 * ch));
                texres__resize_options o = {.kind = (texres__resize_kind)kind, .serial = 1, .one_step = 1};
                texres__pixels a = {0}, b = {.width = z[2], .height = z[3], .channels = ch, .bytes_per_channel = 1};
                REQUIRE(texres__pixels_alloc(ctx, &b, "t") == TEXRES_OK);
                REQUIRE(texres__resize(ctx, &px, z[2], z[3], &o, "t", &a) == TEXRES_OK);
                REQUIRE(texres__resizer_run(rz, &px, &b, &o, "t") == TEXRES_OK);
                CHECK(memcmp(a.data, b.data, pixel_bytes(&a)) == 0);
                texres__pixels_free(ctx, &a);
                texres__pixels_free(ctx, &b);
                texres__pixels_free(ctx, &px);
            }
    texres__pixels bad = {.width = 4, .height = 4, .channels = 2, .bytes_per_channel = 1};
    texres__pixels src = make_image(ctx, 8, 8, 3, 1, 5);
    REQUIRE(texres__pixels_alloc(ctx, &bad, "t") == TEXRES_OK);
    CHECK(texres__resizer_run(rz, &src, &bad, NULL, "t") == TEXRES_ERROR_INVALID_ARGUMENT);
    texres__pixels_free(ctx, &bad);
    texres__pixels_free(ctx, &src);
    texres__resizer_release(rz);
    texres__resizer_release(NULL);
    texres_context_release(ctx);
}

static void content_matches_scalar(void)
{
    texres_context *ctx = test_context(1);
    static const int sizes[][2] = {{64, 64}, {70, 33}, {33, 70}, {1, 40}, {40, 1}, {2, 2}, {1, 1}, {3, 2}, {128, 16}};
    static const int layouts[][2] = {{3, 1}, {4, 1}, {1, 1}, {2, 1}, {4, 2}, {3, 4}};
    for (int kind = 0; kind < 3; kind++)
        for (size_t l = 0; l < sizeof layouts / sizeof layouts[0]; l++)
            for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++)
                for (int cov = 0; cov < 3; cov++) {
                    const int *z = sizes[s];
                    texres__pixels px = make_image(ctx, z[0], z[1], layouts[l][0], layouts[l][1],
                                                   (uint32_t)(s * 31 + l * 5 + kind));
                    texres__content a = {0}, r = {0};
                    float coverage = cov == 1 ? 0.5f : 0;
                    /* cov 2: a UV coverage, a disc and a stripe */
                    uint8_t *cover = NULL;
                    if (cov == 2) {
                        REQUIRE((cover = malloc((size_t)z[0] * (size_t)z[1])) != NULL);
                        for (int y = 0; y < z[1]; y++)
                            for (int x = 0; x < z[0]; x++) {
                                double dx = (x + 0.5) / z[0] - 0.4, dy = (y + 0.5) / z[1] - 0.5;
                                cover[(size_t)y * (size_t)z[0] + (size_t)x] = dx * dx + dy * dy < 0.06 || x % 37 == 3;
                            }
                    }
                    REQUIRE(texres__content_analyze(ctx, &px, (texres__resize_kind)kind, 1, coverage, cover, "t", &a) ==
                            TEXRES_OK);
                    REQUIRE(ref_content_analyze(ctx, &px, (texres__resize_kind)kind, 1, coverage, cover, "t", &r) ==
                            TEXRES_OK);
                    free(cover);
                    size_t tiles = (size_t)a.tiles[0] * (size_t)a.tiles[1];
                    size_t n = (size_t)a.bands * 16 * tiles + ((size_t)a.bands + 1) * tiles * 4 + 4;
                    CHECK(a.bands == r.bands && a.tiles[0] == r.tiles[0] && a.tiles[1] == r.tiles[1]);
                    CHECK(memcmp(a.d, r.d, n * sizeof(float)) == 0);
                    CHECK(memcmp(a.mean, r.mean, sizeof a.mean) == 0);
                    texres__content_free(ctx, &a);
                    ref_content_free(ctx, &r);
                    texres__pixels_free(ctx, &px);
                }
    texres_context_release(ctx);
}

TEST_MAIN(TEST_CASE(resize_matches_scalar), TEST_CASE(resizer_reuse_matches_resize), TEST_CASE(content_matches_scalar))
