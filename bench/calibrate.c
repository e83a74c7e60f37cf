/* Calibration of the error model's per-kind sensitivities against texres
 * render (docs/estimate.md, "Sensitivities").
 *
 *   calibrate_bench SCENE WIDTH HEIGHT SPP_LO SPP_HI [CAMERA]
 *
 * For every texture kind the renderer models, the scene's textures of that
 * kind alone are cut 1 and 2 mip levels (the others kept), the scene is
 * rendered with them and with the originals at two sample counts with the
 * same seed, and the converged MSE is extrapolated from MSE(N) = A + B/N.
 * The error model's prediction for the same sizes with sensitivity 1 gives
 * sensitivity = A / prediction. Prints one line per (kind, levels). Uses the
 * public API only. */
#include "texres/texres.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static double render_mse(texres_scene *scene, const texres_view *v, const texres_image *ref, int spp,
                         const int (*sizes)[2], int n, texres_context *ctx)
{
    texres_render_options ro = {.spp = spp, .seed = 7, .texture_sizes = sizes, .texture_size_count = n};
    texres_image img = {0};
    if (texres_render_run(scene, v, &ro, &img, NULL) != TEXRES_OK)
        return -1;
    texres_compare_result c;
    double mse = texres_image_compare(ctx, ref, &img, 0, &c, NULL) == TEXRES_OK ? c.mse : -1;
    texres_image_free(ctx, &img);
    return mse;
}

int main(int argc, char **argv)
{
    if (argc < 6) {
        fprintf(stderr, "usage: calibrate_bench SCENE WIDTH HEIGHT SPP_LO SPP_HI [CAMERA]\n");
        return 2;
    }
    texres_context *ctx = NULL;
    texres_scene *scene = NULL;
    texres_estimate *est = NULL;
    if (texres_context_create(NULL, &ctx) != TEXRES_OK || texres_scene_load(ctx, argv[1], NULL, &scene) != TEXRES_OK) {
        fprintf(stderr, "calibrate: %s\n", ctx ? texres_context_error(ctx) : "no context");
        return 1;
    }
    texres_view v = {.width = atoi(argv[2]), .height = atoi(argv[3])};
    if (argc > 6) {
        v.kind = TEXRES_VIEW_CAMERA;
        v.camera = atoi(argv[6]);
    }
    int spp[2] = {atoi(argv[4]), atoi(argv[5])};
    texres_estimate_options eo = {.sensitivity_set = (1u << TEXRES_KIND_COUNT) - 1, .no_cache = 0};
    for (int k = 0; k < TEXRES_KIND_COUNT; k++)
        eo.sensitivity[k] = 1;
    if (texres_estimate_run(scene, &v, 1, &eo, &est) != TEXRES_OK) {
        fprintf(stderr, "calibrate: %s\n", texres_context_error(ctx));
        return 1;
    }
    int n = texres_estimate_texture_count(est);
    int(*sizes)[2] = calloc((size_t)n + 1, sizeof *sizes);
    texres_image ref[2] = {{0}, {0}};
    for (int s = 0; s < 2 && !getenv("PRED_ONLY"); s++) {
        texres_render_options ro = {.spp = spp[s], .seed = 7};
        if (texres_render_run(scene, &v, &ro, &ref[s], NULL) != TEXRES_OK) {
            fprintf(stderr, "calibrate: %s\n", texres_context_error(ctx));
            return 1;
        }
    }
    static const texres_kind kinds[] = {TEXRES_KIND_BASE_COLOR, TEXRES_KIND_METALLIC_ROUGHNESS, TEXRES_KIND_NORMAL,
                                        TEXRES_KIND_EMISSIVE, TEXRES_KIND_TRANSMISSION};
    printf("%-28s %-18s %6s %4s %11s %11s %11s %11s %8s\n", "scene", "kind", "tex", "lvl", "pred(s=1)", "mse_lo",
           "mse_hi", "converged", "sens");
    for (size_t ki = 0; ki < sizeof kinds / sizeof kinds[0]; ki++)
        for (int lv = 1; lv <= 2; lv++) {
            double pred = 0;
            int count = 0;
            memset(sizes, 0, (size_t)n * sizeof *sizes);
            for (int t = 0; t < n; t++) {
                texres_texture_result r;
                texres_estimate_get(est, t, &r);
                /* textures of this kind alone (a shared texture would mix kinds) */
                if (r.kinds != (1u << kinds[ki]) || !r.analyzed || r.source != TEXRES_SOURCE_IMAGE)
                    continue;
                /* below what the view resolves, where the model predicts a loss */
                int w = r.geometric[0] >> lv, h = r.geometric[1] >> lv;
                if (w < 1 || h < 1)
                    continue;
                double p;
                if (texres_estimate_predict(est, t, w, h, &p) != TEXRES_OK)
                    continue;
                sizes[t][0] = w;
                sizes[t][1] = h;
                pred += p;
                count++;
            }
            if (!count)
                continue;
            double m[2] = {0, 0};
            for (int s = 0; s < 2 && !getenv("PRED_ONLY"); s++)
                m[s] = render_mse(scene, &v, &ref[s], spp[s], (const int(*)[2])sizes, n, ctx);
            /* MSE(N) = A + B/N through the two points */
            double a = (spp[1] * m[1] - spp[0] * m[0]) / (spp[1] - spp[0]);
            const char *name = strrchr(argv[1], '/');
            printf("%-28s %-18s %6d %4d %11.4f %11.4f %11.4f %11.4f %8.3f\n", name ? name + 1 : argv[1],
                   texres_kind_name(kinds[ki]), count, lv, pred, m[0], m[1], a, pred > 0 ? a / pred : 0.0);
            fflush(stdout);
        }
    for (int s = 0; s < 2; s++)
        texres_image_free(ctx, &ref[s]);
    free(sizes);
    texres_estimate_release(est);
    texres_scene_release(scene);
    texres_context_release(ctx);
    return 0;
}
