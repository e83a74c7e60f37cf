/* Calibration of the error model's per-kind sensitivities against texres
 * render (docs/estimate.md, "Sensitivities").
 *
 *   calibrate_bench SCENE WIDTH HEIGHT SPP_LO SPP_HI [CAMERA]
 *
 * For every texture kind the renderer models, the scene's textures of that
 * kind alone (beside kinds it does not read, at sensitivity 0: an
 * occlusion-roughness-metallic map counts) are cut 1 and 2 mip levels (the
 * others kept), the scene is
 * rendered with them and with the originals at two sample counts with the
 * same seed, and the converged MSE is extrapolated from MSE(N) = A + B/N.
 * The error model's prediction for the same sizes with sensitivity 1 gives
 * sensitivity = A / prediction. Prints one line per (kind, levels); for
 * base colour also the part of the prediction that is its alpha (the
 * material masks or blends: ALPHA_SENSITIVITY in src/estimate/error.c,
 * which the kind's sensitivity does not scale). Environment:
 * CALIBRATE_FROM=0 adds the cut to the geometric size itself;
 * CALIBRATE_PREDICT=1 prints the predictions alone (no render);
 * CALIBRATE_KIND=NAME (a kind's name, as texres_kind_name gives it) cuts
 * that kind alone. Uses the public API only. */
#include "quality.h"

#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(int argc, char **argv)
{
    quality_run q;
    int code = quality_open(argc, argv, "calibrate_bench", &q);
    if (code)
        return code;
    texres_estimate *est = NULL;
    texres_estimate_options eo = {.sensitivity_set = (1u << TEXRES_KIND_COUNT) - 1,
                                  .renderer = TEXRES_RENDERER_MIPMAP}; /* texres render's */
    uint32_t readable = 0; /* the kinds texres render reads: sensitivity 1, the others 0 */
    for (int k = 0; k < TEXRES_KIND_COUNT; k++)
        if (texres_render_reads_kind((texres_kind)k)) {
            eo.sensitivity[k] = 1;
            readable |= 1u << k;
        }
    /* the same with base colour's sensitivity 0: what is left of its
     * prediction is the alpha's */
    texres_estimate *est_alpha = NULL;
    texres_estimate_options ao = eo;
    ao.sensitivity[TEXRES_KIND_BASE_COLOR] = 0;
    if (texres_estimate_run(q.scene, &q.view, 1, &eo, &est) != TEXRES_OK ||
        texres_estimate_run(q.scene, &q.view, 1, &ao, &est_alpha) != TEXRES_OK) {
        fprintf(stderr, "calibrate: %s\n", texres_context_error(q.ctx));
        return 1;
    }
    int n = texres_estimate_texture_count(est);
    int(*sizes)[2] = calloc((size_t)n + 1, sizeof *sizes);
    static const texres_kind kinds[] = {TEXRES_KIND_BASE_COLOR, TEXRES_KIND_METALLIC_ROUGHNESS, TEXRES_KIND_NORMAL,
                                        TEXRES_KIND_EMISSIVE, TEXRES_KIND_TRANSMISSION};
    printf("%-28s %-18s %6s %4s %11s %11s %11s %11s %8s %11s\n", "scene", "kind", "tex", "lvl", "pred(s=1)", "mse_lo",
           "mse_hi", "converged", "sens", "of it alpha");
    /* CALIBRATE_FROM=0: also at the geometric size itself (what the lookup
     * reads finer than the footprint); CALIBRATE_PREDICT=1: the predictions
     * alone, no render (a changed model against renders already measured) */
    int from = getenv("CALIBRATE_FROM") ? atoi(getenv("CALIBRATE_FROM")) : 1;
    bool predict_only = getenv("CALIBRATE_PREDICT") && atoi(getenv("CALIBRATE_PREDICT"));
    const char *only = getenv("CALIBRATE_KIND");
    for (size_t ki = 0; ki < sizeof kinds / sizeof kinds[0]; ki++)
        for (int lv = from < 0 ? 0 : from; lv <= 2 && (!only || !strcmp(only, texres_kind_name(kinds[ki]))); lv++) {
            double pred = 0, pred_alpha = 0;
            int count = 0;
            memset(sizes, 0, (size_t)n * sizeof *sizes);
            for (int t = 0; t < n; t++) {
                texres_texture_result r;
                texres_estimate_get(est, t, &r);
                /* textures of this kind alone (a shared texture would mix
                 * kinds), besides kinds texres render does not read (an
                 * occlusion-roughness-metallic map is its MR map) */
                if ((r.kinds & readable) != (1u << kinds[ki]) || !r.analyzed || r.source != TEXRES_SOURCE_IMAGE)
                    continue;
                /* below what the view resolves, where the model predicts a
                 * loss: lv levels below the finer axis's need, on both axes,
                 * as the content-aware sizes cut (a texture of non-square
                 * texels costs a mip-mapped renderer more than its detail:
                 * its lookups take the level of the footprint's longer axis
                 * in texels; bench/README.md, "Twentieth pass") */
                int k = 0;
                while ((r.original[0] >> (k + 1)) >= r.geometric[0] && (r.original[1] >> (k + 1)) >= r.geometric[1])
                    k++;
                int w = r.original[0] >> (k + lv), h = r.original[1] >> (k + lv);
                double p;
                if (w < 1 || h < 1 || texres_estimate_predict(est, t, w, h, &p) != TEXRES_OK)
                    continue;
                sizes[t][0] = w;
                sizes[t][1] = h;
                pred += p;
                if (kinds[ki] == TEXRES_KIND_BASE_COLOR && texres_estimate_predict(est_alpha, t, w, h, &p) == TEXRES_OK)
                    pred_alpha += p;
                count++;
            }
            if (!count)
                continue;
            double m[2] = {0, 0}, a = predict_only ? 0 : quality_mse(&q, (const int(*)[2])sizes, n, m);
            const char *name = strrchr(argv[1], '/');
            printf("%-28s %-18s %6d %4d %11.4f %11.4f %11.4f %11.4f %8.3f %11.4f\n", name ? name + 1 : argv[1],
                   texres_kind_name(kinds[ki]), count, lv, pred, m[0], m[1], a, pred > 0 ? a / pred : 0.0, pred_alpha);
            fflush(stdout);
        }
    free(sizes);
    texres_estimate_release(est);
    texres_estimate_release(est_alpha);
    quality_close(&q);
    return 0;
}
