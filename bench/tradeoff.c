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
 * TRADEOFF_CONFIGS (environment), e.g. "target 0.25,target 1,cap 256",
 * runs only the configurations named, in that order; "target E" may name
 * any target, listed below or not. Every estimate but "default" uses
 * texres render's model: the mipmap profile, and sensitivity 0 for the
 * kinds texres render does not read (thickness, clearcoat, sheen, ...);
 * "default" is the estimate with no option (`texres bake` as a user runs
 * it: the point profile, target 0.4), judged in texres render.
 *
 * One line per configuration: bytes, memory ratio, predicted MSE, MSE at
 * both sample counts, converged MSE. Uses the public API only. */
#include "quality.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(int argc, char **argv)
{
    typedef struct config {
        const char *label;
        texres_estimate_options o;
        int as_is;                /* the options as they are, not texres render's model */
    } config;
    config cfgs[] = {
        {"default", {0}, 1},
        {"target 0.1", {.target_mse = 0.1}},
        {"target 0.25", {.target_mse = 0.25}},
        {"target 0.5", {.target_mse = 0.5}},
        {"target 1", {.target_mse = 1}},
        {"target 5", {.target_mse = 5}}, /* the caps' MSE at 256 and 128 on the single objects */
        {"target 20", {.target_mse = 20}},
        {"geometric", {.size_mode = TEXRES_SIZE_GEOMETRIC}},
        {"cap 1024", {.size_mode = TEXRES_SIZE_CAP, .cap = 1024}},
        {"cap 512", {.size_mode = TEXRES_SIZE_CAP, .cap = 512}},
        {"cap 256", {.size_mode = TEXRES_SIZE_CAP, .cap = 256}},
        {"cap 128", {.size_mode = TEXRES_SIZE_CAP, .cap = 128}},
    };
    size_t ncfg = sizeof cfgs / sizeof cfgs[0];
    /* the configurations run: every one, or those TRADEOFF_CONFIGS names */
    config run[64];
    char labels[64][32];
    size_t nrun = 0;
    const char *only = getenv("TRADEOFF_CONFIGS");
    for (const char *p = only; p && *p && nrun < 64; p = strchr(p, ',') ? strchr(p, ',') + 1 : NULL) {
        size_t n = strcspn(p, ",");
        snprintf(labels[nrun], sizeof labels[nrun], "%.*s", (int)(n < 31 ? n : 31), p);
        size_t c = 0;
        while (c < ncfg && strcmp(cfgs[c].label, labels[nrun]))
            c++;
        double e;
        if (c < ncfg)
            run[nrun] = cfgs[c];
        else if (sscanf(labels[nrun], "target %lf", &e) == 1 && e > 0)
            run[nrun] = (config){labels[nrun], {.target_mse = e}, 0};
        else {
            fprintf(stderr, "tradeoff_bench: no configuration '%s'\n", labels[nrun]);
            return 2;
        }
        nrun++;
    }
    for (size_t c = 0; !only && c < ncfg; c++)
        run[nrun++] = cfgs[c];
    quality_run q;
    int code = quality_open(argc, argv, "tradeoff_bench", &q);
    if (code)
        return code;
    const char *name = strrchr(argv[1], '/');
    name = name ? name + 1 : argv[1];
    printf("%-26s %-6s %-12s %12s %8s %9s %9s %9s %9s\n", "scene", "camera", "config", "bytes", "ratio", "predicted",
           "mse_lo", "mse_hi", "converged");
    for (size_t c = 0; c < nrun; c++) {
        if (!run[c].as_is)
            quality_render_model(&run[c].o);
        quality_estimate e;
        if (!quality_estimate_measure(&q, &run[c].o, "tradeoff", &e))
            return 1;
        const texres_estimate_stats *st = &e.st;
        printf("%-26s %-6s %-12s %12llu %8.2f %9.4f %9.4f %9.4f %9.4f\n", name, argc > 6 ? argv[6] : "-", run[c].label,
               (unsigned long long)st->bytes_chosen,
               st->bytes_chosen ? (double)st->bytes_original / (double)st->bytes_chosen : 0.0,
               st->analyzed ? st->predicted_mse : NAN, e.m[0], e.m[1], e.mse);
        fflush(stdout);
        quality_estimate_free(&e);
    }
    quality_close(&q);
    return 0;
}
