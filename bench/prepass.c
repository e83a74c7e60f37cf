/* bench/prepass: pre-pass rays per second and estimate time against
 * pre-pass resolution and triangle count, and the end-to-end time of
 * `texres estimate` on StainedGlassLamp at 1920x1080.
 *
 *     prepass_bench SHARED_DIR [TEXRES_CLI] [--runs N]
 *
 * Input: the shared glTF scenes; the triangle sweep instances a scene on an
 * n x n grid (n = 1, 2, 4, 8, 16). View: framing the bounds, 1920x1080.
 * Each configuration: one warm-up run, then N timed runs (default 7); the
 * median is reported. Rays per second count camera and continuation rays
 * over the tracing time (pre-pass time less the BVH build). */
#include "texres/texres.h"

#include "bench.h"
#include "bench_scene.h"

#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef struct result {
    double estimate_ms, trace_ms, build_ms, mrays;
    uint64_t rays, hits, triangles;
} result;

static int measure(texres_scene *scene, bool close, float scale, int runs, result *out)
{
    texres_view view = {.width = 1920, .height = 1080, .kind = TEXRES_VIEW_FRAME};
    if (close) {
        texres_scene_stats ss;
        texres_scene_get_stats(scene, &ss);
        view = bench_close_view(ss.bounds_min, ss.bounds_max, 1920, 1080);
    }
    texres_estimate_options o = {.prepass_scale = scale};
    double est_ms[64], trace[64], build[64], mr[64];
    texres_estimate_stats st = {0};
    for (int r = -1; r < runs; r++) {
        texres_estimate *est;
        double t0 = bench_now_ms();
        if (texres_estimate_run(scene, &view, 1, &o, &est) != TEXRES_OK)
            return -1;
        double t = bench_now_ms() - t0;
        texres_estimate_get_stats(est, &st);
        texres_estimate_release(est);
        if (r < 0)
            continue; /* warm-up */
        est_ms[r] = t;
        trace[r] = st.prepass_ms - st.build_ms;
        build[r] = st.build_ms;
        mr[r] = (double)st.rays / (trace[r] * 1e3);
    }
    texres_scene_stats ss;
    texres_scene_get_stats(scene, &ss);
    out->estimate_ms = bench_median(est_ms, runs);
    out->trace_ms = bench_median(trace, runs);
    out->build_ms = bench_median(build, runs);
    out->mrays = bench_median(mr, runs);
    out->rays = st.rays;
    out->hits = st.hits;
    out->triangles = ss.triangles;
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: prepass_bench SHARED_DIR [TEXRES_CLI] [--runs N]\n");
        return 2;
    }
    const char *shared = argv[1], *cli = NULL;
    int runs = 7;
    for (int i = 2; i < argc; i++) {
        if (!strcmp(argv[i], "--runs") && i + 1 < argc)
            runs = atoi(argv[++i]);
        else
            cli = argv[i];
    }
    if (runs < 1 || runs > 64)
        runs = 7;
    texres_context *ctx;
    texres_context_create(NULL, &ctx);
    printf("# texres prepass benchmark: %d threads, median of %d runs after 1 warm-up, 1920x1080 final\n\n",
           texres_context_threads(ctx), runs);

    static const char *const names[] = {"StainedGlassLamp", "DamagedHelmet", "FlightHelmet512"};
    static const char *const files[] = {"StainedGlassLamp/glTF/StainedGlassLamp.gltf",
                                        "DamagedHelmet/glTF/DamagedHelmet.gltf", "FlightHelmet512/glTF/FlightHelmet.gltf"};
    static const float scales[] = {0.125f, 0.25f, 0.5f, 1.0f};
    printf("## Pre-pass resolution (scene as is; framed = the whole scene in view, close = it fills the frame)\n\n");
    printf("| scene | view | triangles | pre-pass | rays | hit %% | set-up ms | trace ms | Mrays/s | estimate ms |\n");
    printf("|---|---|---:|---|---:|---:|---:|---:|---:|---:|\n");
    for (int s = 0; s < 3; s++) {
        char path[4096];
        snprintf(path, sizeof path, "%s/scenes/%s", shared, files[s]);
        texres_scene *scene;
        if (texres_scene_load(ctx, path, NULL, &scene) != TEXRES_OK) {
            fprintf(stderr, "texres: %s\n", texres_context_error(ctx));
            return 1;
        }
        for (int k = 0; k < 8; k++) {
            result r;
            if (measure(scene, k >= 4, scales[k % 4], runs, &r) != 0)
                return fprintf(stderr, "texres: %s\n", texres_context_error(ctx)), 1;
            printf("| %s | %s | %llu | %dx%d | %llu | %.0f | %.1f | %.1f | %.2f | %.1f |\n", names[s], k >= 4 ? "close" : "framed",
                   (unsigned long long)r.triangles, (int)lround(1920 * scales[k % 4]), (int)lround(1080 * scales[k % 4]),
                   (unsigned long long)r.rays, 100.0 * r.hits / r.rays, r.build_ms, r.trace_ms, r.mrays, r.estimate_ms);
        }
        texres_scene_release(scene);
    }

    printf("\n## Triangle count (StainedGlassLamp instanced n x n, close view, pre-pass 480x270 and 960x540)\n\n");
    printf("| n x n | triangles | pre-pass | rays | hit %% | set-up ms | trace ms | Mrays/s | estimate ms |\n");
    printf("|---|---:|---|---:|---:|---:|---:|---:|---:|\n");
    for (int n = 1; n <= 16; n *= 2) {
        char path[4096];
        snprintf(path, sizeof path, "%s/scenes/%s", shared, files[0]);
        texres_scene *scene;
        if (texres_scene_load(ctx, path, NULL, &scene) != TEXRES_OK || bench_instance_grid(scene, n) != 0) {
            fprintf(stderr, "texres: %s\n", texres_context_error(ctx));
            return 1;
        }
        for (int k = 1; k <= 2; k++) {
            result r;
            if (measure(scene, true, scales[k], runs, &r) != 0)
                return fprintf(stderr, "texres: %s\n", texres_context_error(ctx)), 1;
            printf("| %dx%d | %llu | %dx%d | %llu | %.0f | %.1f | %.1f | %.2f | %.1f |\n", n, n,
                   (unsigned long long)r.triangles, (int)lround(1920 * scales[k]), (int)lround(1080 * scales[k]),
                   (unsigned long long)r.rays, 100.0 * r.hits / r.rays, r.build_ms, r.trace_ms, r.mrays, r.estimate_ms);
        }
        texres_scene_release(scene);
    }

    if (cli) {
        char path[4096];
        snprintf(path, sizeof path, "%s/scenes/%s", shared, files[0]);
        double t[64];
        for (int r = -1; r < runs; r++) {
            double ms = bench_run_cli(cli, path);
            if (ms < 0)
                return fprintf(stderr, "texres: %s estimate failed\n", cli), 1;
            if (r >= 0)
                t[r] = ms;
        }
        double lo = t[0], hi = t[0];
        for (int r = 0; r < runs; r++)
            lo = fmin(lo, t[r]), hi = fmax(hi, t[r]);
        printf("\n## End to end\n\n`texres estimate StainedGlassLamp.gltf --width 1920 --height 1080` (process start to "
               "exit, default pre-pass 480x270): median %.0f ms (min %.0f, max %.0f)\n",
               bench_median(t, runs), lo, hi);
    }
    texres_context_release(ctx);
    return 0;
}
