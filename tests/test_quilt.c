/* Tests for Image Quilting (src/texture/quilt.c): no visible seams (the
 * error across the boundary cuts is bounded by the exemplar's own
 * neighbouring-pixel difference), the exemplar's colour statistics kept
 * (histogram distance), determinism across thread counts and seeds, an
 * exemplar from a PNG, and the reference-size scaling. */
#include "harness.h"

#include "image/png.h"
#include "texture/generators.h"

#include <stdint.h>
#include <unistd.h>

/* A stochastic exemplar with structure at several scales: stones (Worley
 * borders) with mottled surfaces, 3 channels. */
static float *make_exemplar(texres_context *ctx, int s)
{
    float *a = malloc((size_t)s * s * 3 * sizeof *a), *b = malloc((size_t)s * s * sizeof *b);
    texres_param cells[] = {{"scale", "6"}, {"mode", "edges"}, {"width", "0.06"}, {"color0", "0.2,0.18,0.15"},
                            {"color1", "0.8,0.7,0.55"}, {"seed", "3"}};
    texres_param mottle[] = {{"scale", "16"}, {"octaves", "3"}, {"seed", "5"}};
    if (texres_synth_run(ctx, "cellular", cells, 6, s, s, 3, a) != TEXRES_OK ||
        texres_synth_run(ctx, "noise", mottle, 3, s, s, 1, b) != TEXRES_OK)
        abort();
    for (int i = 0; i < s * s; i++)
        for (int k = 0; k < 3; k++)
            a[i * 3 + k] = fminf(1.0f, a[i * 3 + k] * (0.6f + 0.8f * b[i]));
    free(b);
    return a;
}

/* Mean squared RGB difference (8-bit scale) between horizontally and
 * vertically neighbouring pixels; with ids, only pairs from different
 * patches (the pairs that straddle a cut). */
static double neighbour_mse(const float *px, const int *ids, int w, int h, int c, long *out_pairs)
{
    double s = 0;
    long n = 0;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++)
            for (int d = 0; d < 2; d++) {
                int x2 = x + (d == 0), y2 = y + (d == 1);
                if (x2 >= w || y2 >= h)
                    continue;
                size_t i = (size_t)y * w + x, j = (size_t)y2 * w + x2;
                if (ids && ids[i] == ids[j])
                    continue;
                double e = 0;
                for (int k = 0; k < c; k++) {
                    double dd = 255.0 * ((double)px[i * c + k] - px[j * c + k]);
                    e += dd * dd;
                }
                s += e / c;
                n++;
            }
    if (out_pairs)
        *out_pairs = n;
    return n ? s / n : 0;
}

/* Total-variation distance between 32-bin per-channel histograms, averaged
 * over channels: 0 identical, 1 disjoint. */
static double histogram_distance(const float *a, size_t na, const float *b, size_t nb, int c)
{
    double total = 0;
    for (int k = 0; k < c; k++) {
        double ha[32] = {0}, hb[32] = {0};
        for (size_t i = 0; i < na; i++)
            ha[(int)fminf(31.0f, fmaxf(0.0f, a[i * c + k] * 32.0f))] += 1.0 / na;
        for (size_t i = 0; i < nb; i++)
            hb[(int)fminf(31.0f, fmaxf(0.0f, b[i * c + k] * 32.0f))] += 1.0 / nb;
        double d = 0;
        for (int i = 0; i < 32; i++)
            d += fabs(ha[i] - hb[i]);
        total += 0.5 * d;
    }
    return total / c;
}

#define EX 128
#define OUT 256

/* Seams: across the minimum-error cuts, neighbouring pixels differ by at
 * most 1.5x as much as neighbouring pixels of the exemplar do (mean
 * squared, 8-bit scale). The bound: a pair across a cut is an old pixel
 * next to a new one where the two patches agreed best, so it should differ
 * about as much as natural neighbours; 1.5x leaves room for the patches'
 * residual mismatch. Without cuts (overlap pasted over) the seams are worse,
 * and random patches with no search are far worse: the test can fail. */
static void seams(void)
{
    texres_context *ctx = test_context(0);
    float *ex = make_exemplar(ctx, EX);
    double ex_mse = neighbour_mse(ex, NULL, EX, EX, 3, NULL);
    float *out = malloc((size_t)OUT * OUT * 3 * sizeof *out);
    int *ids = malloc((size_t)OUT * OUT * sizeof *ids);
    texres__quilt_options o = {.patch = 32, .overlap = 8, .tolerance = 0.1, .seed = 1};
    REQUIRE(texres__quilt(ctx, ex, EX, EX, 3, &o, OUT, OUT, out, ids) == TEXRES_OK);
    long pairs;
    double seam = neighbour_mse(out, ids, OUT, OUT, 3, &pairs);
    texres__quilt_options nc = o, rnd = o;
    nc.no_cut = 1;
    rnd.no_search = 1;
    REQUIRE(texres__quilt(ctx, ex, EX, EX, 3, &nc, OUT, OUT, out, ids) == TEXRES_OK);
    double seam_nocut = neighbour_mse(out, ids, OUT, OUT, 3, NULL);
    REQUIRE(texres__quilt(ctx, ex, EX, EX, 3, &rnd, OUT, OUT, out, ids) == TEXRES_OK);
    double seam_random = neighbour_mse(out, ids, OUT, OUT, 3, NULL);
    fprintf(stderr,
            "  neighbour MSE: exemplar %.1f; across cuts %.1f (%ld pairs, %.2fx); no cut %.1f; random patches %.1f\n",
            ex_mse, seam, pairs, seam / ex_mse, seam_nocut, seam_random);
    CHECK(pairs > OUT * 4);
    CHECK(seam <= 1.5 * ex_mse);
    CHECK(seam < seam_nocut);
    CHECK(seam_random > 3.0 * ex_mse);
    free(out), free(ids), free(ex);
    texres_context_release(ctx);
}

/* Statistics: the output's colour histogram is within 0.1 (total variation)
 * of the exemplar's; as a scale, a different texture (the same stones
 * re-coloured darker) is far off. */
static void histogram(void)
{
    texres_context *ctx = test_context(0);
    float *ex = make_exemplar(ctx, EX);
    float *out = malloc((size_t)OUT * OUT * 3 * sizeof *out);
    texres__quilt_options o = {.patch = 32, .overlap = 8, .tolerance = 0.1, .seed = 2};
    REQUIRE(texres__quilt(ctx, ex, EX, EX, 3, &o, OUT, OUT, out, NULL) == TEXRES_OK);
    double d = histogram_distance(out, (size_t)OUT * OUT, ex, (size_t)EX * EX, 3);
    float *dark = malloc((size_t)EX * EX * 3 * sizeof *dark);
    for (int i = 0; i < EX * EX * 3; i++)
        dark[i] = ex[i] * 0.8f;
    double d_dark = histogram_distance(dark, (size_t)EX * EX, ex, (size_t)EX * EX, 3);
    fprintf(stderr, "  histogram distance: quilted %.3f, exemplar darkened 20%% %.3f\n", d, d_dark);
    CHECK(d <= 0.1);
    CHECK(d_dark > 2 * d);
    free(out), free(ex), free(dark);
    texres_context_release(ctx);
}

/* The same bytes for 1, 2 and 5 threads; another seed, another texture. */
static void deterministic(void)
{
    float *first = NULL;
    int counts[] = {1, 2, 5};
    size_t n = (size_t)160 * 96 * 3;
    for (int t = 0; t < 3; t++) {
        texres_context *ctx = test_context(counts[t]);
        float *ex = make_exemplar(ctx, 64);
        float *out = malloc(n * sizeof *out);
        texres__quilt_options o = {.patch = 20, .overlap = 5, .tolerance = 0.2, .seed = 9};
        REQUIRE(texres__quilt(ctx, ex, 64, 64, 3, &o, 160, 96, out, NULL) == TEXRES_OK);
        if (!first) {
            first = out;
            o.seed = 10;
            float *other = malloc(n * sizeof *other);
            REQUIRE(texres__quilt(ctx, ex, 64, 64, 3, &o, 160, 96, other, NULL) == TEXRES_OK);
            CHECK(memcmp(first, other, n * sizeof *other) != 0);
            free(other);
        } else {
            CHECK(memcmp(first, out, n * sizeof *out) == 0);
            free(out);
        }
        free(ex);
        texres_context_release(ctx);
    }
    free(first);
}

/* The generator: exemplar from a PNG, any channel count asked, and at a
 * reference size twice the output the exemplar is halved first (the same
 * look at half the resolution): its histogram still matches. The default
 * (built-in) exemplar works with no parameters. */
static void generator(void)
{
    texres_context *ctx = test_context(0);
    char dir[] = "/tmp/texres-quilt-XXXXXX", path[64];
    REQUIRE(mkdtemp(dir));
    snprintf(path, sizeof path, "%s/ex.png", dir);
    float *ex = make_exemplar(ctx, EX);
    uint8_t *b = malloc(EX * EX * 3);
    for (int i = 0; i < EX * EX * 3; i++)
        b[i] = (uint8_t)lrintf(ex[i] * 255.0f);
    texres_image img = {EX, EX, 3, b};
    REQUIRE(texres_image_save_png(ctx, path, &img) == TEXRES_OK);
    texres_param p[] = {{"exemplar", path}, {"patch", "32"}, {"overlap", "8"}, {"seed", "4"}, {"ref_width", "256"}};
    float *out = malloc((size_t)256 * 256 * 4 * sizeof *out);
    CHECK(texres_synth_run(ctx, "quilt", p, 4, 256, 256, 3, out) == TEXRES_OK);
    double d = histogram_distance(out, (size_t)256 * 256, ex, (size_t)EX * EX, 3);
    CHECK(d <= 0.1);
    CHECK(texres_synth_run(ctx, "quilt", p, 5, 128, 128, 3, out) == TEXRES_OK);
    double d_half = histogram_distance(out, (size_t)128 * 128, ex, (size_t)EX * EX, 3);
    fprintf(stderr, "  histogram distance: at the reference size %.3f, at half of it %.3f\n", d, d_half);
    CHECK(d_half <= 0.15);
    CHECK(texres_synth_run(ctx, "quilt", p, 4, 64, 48, 1, out) == TEXRES_OK);
    CHECK(texres_synth_run(ctx, "quilt", p, 4, 64, 48, 4, out) == TEXRES_OK);
    CHECK(out[3] == 1.0f);
    CHECK(texres_synth_run(ctx, "quilt", NULL, 0, 100, 60, 3, out) == TEXRES_OK);
    unlink(path);
    rmdir(dir);
    free(out), free(b), free(ex);
    texres_context_release(ctx);
}

/* Degenerate sizes: an output smaller than a patch, a patch larger than
 * the exemplar, an overlap over half the patch: all clamped, not errors. */
static void small_sizes(void)
{
    texres_context *ctx = test_context(0);
    float *ex = make_exemplar(ctx, 24);
    float out[5 * 3 * 3];
    texres__quilt_options o = {.patch = 64, .overlap = 40, .tolerance = 0.1};
    CHECK(texres__quilt(ctx, ex, 24, 24, 3, &o, 5, 3, out, NULL) == TEXRES_OK);
    float *big = malloc((size_t)100 * 7 * 3 * sizeof *big);
    CHECK(texres__quilt(ctx, ex, 24, 24, 3, &o, 100, 7, big, NULL) == TEXRES_OK);
    CHECK(texres__quilt(ctx, ex, 1, 24, 3, &o, 10, 10, big, NULL) == TEXRES_ERROR_INVALID_ARGUMENT);
    free(big), free(ex);
    texres_context_release(ctx);
}

TEST_MAIN(TEST_CASE(seams), TEST_CASE(histogram), TEST_CASE(deterministic), TEST_CASE(generator),
          TEST_CASE(small_sizes))
