/* bench/synth: the paper's Table 3 shape: synthesis time at an artist's
 * reference size against the size the estimate picks, for every built-in
 * generator. Implicit generators: 2048^2 against 512^2 and 256^2 (same
 * parameters, UV units). Quilting (the built-in 128^2 exemplar, or the PNG
 * given): the paper's 600^2 against 256^2, once with the exemplar scaled by
 * 256/600 (texres's default for a texture with a reference size: the same
 * look) and once at the exemplar's own scale (the paper's setting).
 * Input: defaults of each generator. Warm-up: one run. Reported: the median
 * of REPS runs (default 5), on 1 thread and on all threads.
 *
 *     synth_bench [REPS] [EXEMPLAR.png]
 */
#include "texres/texres.h"

#include "bench.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static float *buffer;

static double median_ms(texres_context *ctx, const char *gen, const texres_param *p, int n, int size, int reps)
{
    double t[64];
    if (reps > 64)
        reps = 64;
    for (int i = -1; i < reps; i++) {
        double t0 = bench_now_ms();
        if (texres_synth_run(ctx, gen, p, n, size, size, 3, buffer) != TEXRES_OK) {
            fprintf(stderr, "synth_bench: %s\n", texres_context_error(ctx));
            exit(1);
        }
        if (i >= 0)
            t[i] = bench_now_ms() - t0;
    }
    return bench_median(t, reps);
}

int main(int argc, char **argv)
{
    int reps = argc > 1 ? atoi(argv[1]) : 5;
    const char *exemplar = argc > 2 ? argv[2] : "";
    if (reps < 1)
        reps = 1;
    buffer = malloc((size_t)2048 * 2048 * 3 * sizeof *buffer);
    if (!buffer)
        return 1;
    texres_context *one, *all;
    texres_context_options o1 = {.threads = 1}, oa = {0};
    if (texres_context_create(&o1, &one) != TEXRES_OK || texres_context_create(&oa, &all) != TEXRES_OK)
        return 1;
    printf("median of %d runs (after 1 warm-up), ms; %d threads for 'all'\n\n", reps, texres_context_threads(all));
    printf("| generator | reference | estimated | time ref (1 thr) | time est (1 thr) | speed-up | time ref (all) | "
           "time est (all) | speed-up |\n|---|---|---|---|---|---|---|---|---|\n");
    for (int i = 0; i < texres_generator_count(); i++) {
        texres_generator_info g;
        texres_generator_get(i, &g);
        if (!strcmp(g.name, "quilt"))
            continue;
        int est[2] = {512, 256};
        double r1 = median_ms(one, g.name, NULL, 0, 2048, reps), ra = median_ms(all, g.name, NULL, 0, 2048, reps);
        for (int k = 0; k < 2; k++) {
            double e1 = median_ms(one, g.name, NULL, 0, est[k], reps);
            double ea = median_ms(all, g.name, NULL, 0, est[k], reps);
            printf("| %s | 2048² | %d² | %.1f | %.2f | %.1f× | %.1f | %.2f | %.1f× |\n", g.name, est[k], r1, e1,
                   r1 / e1, ra, ea, ra / ea);
        }
    }
    texres_param scaled[] = {{"exemplar", exemplar}, {"ref_width", "600"}};
    texres_param plain[] = {{"exemplar", exemplar}};
    double r1 = median_ms(one, "quilt", plain, 1, 600, reps), ra = median_ms(all, "quilt", plain, 1, 600, reps);
    double s1 = median_ms(one, "quilt", scaled, 2, 256, reps), sa = median_ms(all, "quilt", scaled, 2, 256, reps);
    double p1 = median_ms(one, "quilt", plain, 1, 256, reps), pa = median_ms(all, "quilt", plain, 1, 256, reps);
    printf("| quilt, exemplar scaled 256/600 | 600² | 256² | %.1f | %.1f | %.1f× | %.1f | %.1f | %.1f× |\n", r1, s1,
           r1 / s1, ra, sa, ra / sa);
    printf("| quilt, exemplar at its own scale | 600² | 256² | %.1f | %.1f | %.1f× | %.1f | %.1f | %.1f× |\n", r1, p1,
           r1 / p1, ra, pa, ra / pa);
    texres_context_release(one);
    texres_context_release(all);
    free(buffer);
    return 0;
}
