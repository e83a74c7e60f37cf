/* Memory against quality (docs/estimate.md, bench/README.md "content-aware
 * sizes"): for one scene and view, texres's content-aware sizes at several
 * target MSEs, the geometric sizes, and a uniform cap of every texture at
 * 1024 ... 128 (gltf-transform's resize), each rendered with texres render
 * (textures resized in memory by the bake's resizer) against the original
 * textures, same seed, at two sample counts; the converged MSE is
 * extrapolated from MSE(N) = A + B/N.
 *
 *   tradeoff_bench SCENE WIDTH HEIGHT SPP_LO SPP_HI [CAMERA]
 *
 * One line per configuration: bytes, memory ratio, predicted MSE, MSE at
 * both sample counts, converged MSE. Uses the public API only. */
#include "texres/texres.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(int argc, char **argv)
{
    if (argc < 6) {
        fprintf(stderr, "usage: tradeoff_bench SCENE WIDTH HEIGHT SPP_LO SPP_HI [CAMERA]\n");
        return 2;
    }
    texres_context *ctx = NULL;
    texres_scene *scene = NULL;
    if (texres_context_create(NULL, &ctx) != TEXRES_OK || texres_scene_load(ctx, argv[1], NULL, &scene) != TEXRES_OK) {
        fprintf(stderr, "tradeoff: %s\n", ctx ? texres_context_error(ctx) : "no context");
        return 1;
    }
    texres_view v = {.width = atoi(argv[2]), .height = atoi(argv[3])};
    if (argc > 6) {
        v.kind = TEXRES_VIEW_CAMERA;
        v.camera = atoi(argv[6]);
    }
    int spp[2] = {atoi(argv[4]), atoi(argv[5])};
    texres_image ref[2] = {{0}, {0}};
    for (int s = 0; s < 2; s++) {
        texres_render_options ro = {.spp = spp[s], .seed = 11};
        if (texres_render_run(scene, &v, &ro, &ref[s], NULL) != TEXRES_OK) {
            fprintf(stderr, "tradeoff: %s\n", texres_context_error(ctx));
            return 1;
        }
    }
    typedef struct config {
        const char *label;
        texres_estimate_options o;
    } config;
    config cfgs[] = {
        {"target 0.1", {.target_mse = 0.1}},
        {"target 0.25", {.target_mse = 0.25}},
        {"target 0.5", {.target_mse = 0.5}},
        {"target 1", {.target_mse = 1}},
        {"geometric", {.size_mode = TEXRES_SIZE_GEOMETRIC}},
        {"cap 1024", {.size_mode = TEXRES_SIZE_CAP, .cap = 1024}},
        {"cap 512", {.size_mode = TEXRES_SIZE_CAP, .cap = 512}},
        {"cap 256", {.size_mode = TEXRES_SIZE_CAP, .cap = 256}},
        {"cap 128", {.size_mode = TEXRES_SIZE_CAP, .cap = 128}},
    };
    const char *name = strrchr(argv[1], '/');
    name = name ? name + 1 : argv[1];
    printf("%-26s %-6s %-12s %12s %8s %9s %9s %9s %9s\n", "scene", "camera", "config", "bytes", "ratio", "predicted",
           "mse_lo", "mse_hi", "converged");
    for (size_t c = 0; c < sizeof cfgs / sizeof cfgs[0]; c++) {
        texres_estimate *est = NULL;
        if (texres_estimate_run(scene, &v, 1, &cfgs[c].o, &est) != TEXRES_OK) {
            fprintf(stderr, "tradeoff: %s\n", texres_context_error(ctx));
            return 1;
        }
        int n = texres_estimate_texture_count(est);
        int(*sizes)[2] = calloc((size_t)n + 1, sizeof *sizes);
        for (int t = 0; t < n; t++) {
            texres_texture_result r;
            texres_estimate_get(est, t, &r);
            if (r.source == TEXRES_SOURCE_IMAGE && r.original[0] > 0) {
                sizes[t][0] = r.chosen[0];
                sizes[t][1] = r.chosen[1];
            }
        }
        texres_estimate_stats st;
        texres_estimate_get_stats(est, &st);
        double m[2];
        for (int s = 0; s < 2; s++) {
            texres_render_options ro = {.spp = spp[s], .seed = 11, .texture_sizes = (const int(*)[2])sizes,
                                        .texture_size_count = n};
            texres_image img = {0};
            texres_compare_result cr;
            if (texres_render_run(scene, &v, &ro, &img, NULL) != TEXRES_OK ||
                texres_image_compare(ctx, &ref[s], &img, 0, &cr, NULL) != TEXRES_OK) {
                fprintf(stderr, "tradeoff: %s\n", texres_context_error(ctx));
                return 1;
            }
            m[s] = cr.mse;
            texres_image_free(ctx, &img);
        }
        double a = (spp[1] * m[1] - spp[0] * m[0]) / (spp[1] - spp[0]);
        printf("%-26s %-6s %-12s %12llu %8.2f %9.4f %9.4f %9.4f %9.4f\n", name, argc > 6 ? argv[6] : "-",
               cfgs[c].label, (unsigned long long)st.bytes_chosen,
               st.bytes_chosen ? (double)st.bytes_original / (double)st.bytes_chosen : 0.0,
               st.analyzed ? st.predicted_mse : NAN, m[0], m[1], a < 0 ? 0 : a);
        fflush(stdout);
        free(sizes);
        texres_estimate_release(est);
    }
    for (int s = 0; s < 2; s++)
        texres_image_free(ctx, &ref[s]);
    texres_scene_release(scene);
    texres_context_release(ctx);
    return 0;
}
