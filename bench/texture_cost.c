/* What one texture's size costs the picture, measured (bench/README.md,
 * "Seventh pass"): the content-aware estimate of a view under texres
 * render's model (as tradeoff.c), then the view rendered in texres render
 * with the chosen sizes and with one texture at a time set to another size,
 * each against the original textures (same seed, converged from two sample
 * counts), beside the estimate's prediction for that texture at both sizes.
 *
 *   texture_cost_bench SCENE WIDTH HEIGHT SPP_LO SPP_HI CAMERA TARGET ID[=WxH]...
 *
 * ID alone: the texture at its original size. TEXTURE_COST_ALONE=1: the
 * other way round, every texture at its original size but ID, at its chosen
 * size (or WxH): what that texture alone costs, against its prediction.
 * QUALITY_FILTER=2 renders with trilinear lookups instead of anisotropic
 * ones. Public API only. */
#include "quality.h"

#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv)
{
    if (argc < 9) {
        fprintf(stderr, "usage: texture_cost_bench SCENE WIDTH HEIGHT SPP_LO SPP_HI CAMERA TARGET ID[=WxH]...\n");
        return 2;
    }
    quality_run q;
    int code = quality_open(7, argv, "texture_cost_bench", &q);
    if (code)
        return code;
    texres_estimate_options o = {.target_mse = atof(argv[7])};
    quality_render_model(&o);
    quality_estimate e;
    if (!quality_estimate_measure(&q, &o, "texture_cost", &e))
        return 1;
    texres_estimate *est = e.est;
    int(*sizes)[2] = e.sizes, n = e.n;
    printf("chosen sizes: predicted %.4f, measured %.4f (%.4f at %d spp, %.4f at %d)\n", e.st.predicted_mse, e.mse,
           e.m[0], q.spp[0], e.m[1], q.spp[1]);
    bool alone = getenv("TEXTURE_COST_ALONE") && atoi(getenv("TEXTURE_COST_ALONE"));
    int(*orig)[2] = calloc((size_t)n + 1, sizeof *orig); /* every texture as loaded */
    for (int i = 8; i < argc; i++) {
        int t = atoi(argv[i]), w = 0, h = 0;
        sscanf(argv[i], "%*d=%dx%d", &w, &h);
        if (t < 0 || t >= n) {
            fprintf(stderr, "texture_cost: no texture %d\n", t);
            return 2;
        }
        texres_texture_result r;
        texres_estimate_get(est, t, &r);
        int keep[2] = {sizes[t][0], sizes[t][1]};
        /* from -> to: the sizes compared (alone: the original against the
         * chosen size or WxH, the others original) */
        int from[2] = {keep[0], keep[1]}, to[2] = {w ? w : r.original[0], h ? h : r.original[1]};
        if (alone) {
            from[0] = r.original[0], from[1] = r.original[1];
            to[0] = w ? w : keep[0], to[1] = h ? h : keep[1];
        }
        double p0 = 0, p1 = 0;
        texres_estimate_predict(est, t, from[0], from[1], &p0);
        texres_estimate_predict(est, t, to[0], to[1], &p1);
        int(*set)[2] = alone ? orig : sizes;
        set[t][0] = alone ? to[0] : w; /* 0: as loaded */
        set[t][1] = alone ? to[1] : h;
        double m[2], a = quality_mse(&q, (const int(*)[2])set, n, m);
        if (a < 0) {
            fprintf(stderr, "texture_cost: %s\n", texres_context_error(q.ctx));
            return 1;
        }
        printf("%d %s: %dx%d -> %dx%d: measured %.4f (%.4f, %.4f); predicted for it %.4f -> %.4f\n", t,
               r.name ? r.name : "?", from[0], from[1], to[0], to[1], a, m[0], m[1], p0, p1);
        fflush(stdout);
        if (alone)
            orig[t][0] = orig[t][1] = 0;
        sizes[t][0] = keep[0];
        sizes[t][1] = keep[1];
    }
    free(orig);
    quality_estimate_free(&e);
    quality_close(&q);
    return 0;
}
