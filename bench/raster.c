/* Raster against ray-traced pre-pass (bench/README.md, "Raster pre-pass").
 *
 *   raster_bench SHARED density   per-texture densities of both methods on
 *                                 every scene of SHARED/scenes, two views
 *                                 each, as a Markdown table
 *   raster_bench SHARED time [N]  pre-pass time of both at 480x270,
 *                                 960x540 and 1920x1080 (render 1920x1080,
 *                                 pre-pass scale 0.25, 0.5, 1): one warm-up,
 *                                 then the median of N runs (default 5)
 *
 * Densities are the geometric mode's (the pre-pass's own answer, before
 * content-aware sizing). View 1 is the scene's camera 0 (framed when it has
 * none), view 2 its camera 1 or a close view from the front-right. Public
 * API only. */
#include "texres/texres.h"

#include "bench.h"

#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

static const char *const scenes[] = {
    "DamagedHelmet/glTF/DamagedHelmet.gltf",
    "FlightHelmet512/glTF/FlightHelmet.gltf",
    "GlassBrokenWindow/glTF/GlassBrokenWindow.gltf",
    "GlassHurricaneCandleHolder/glTF/GlassHurricaneCandleHolder.gltf",
    "GlassVaseFlowers/glTF/GlassVaseFlowers.gltf",
    "SheenChair/glTF/SheenChair.gltf",
    "StainedGlassLamp/glTF/StainedGlassLamp.gltf",
    "ToyCar/glTF/ToyCar.gltf",
    "Showroom/Showroom.gltf",
    "obj/DamagedHelmet/DamagedHelmet.obj",
    "obj/StainedGlassLamp/StainedGlassLamp.obj",
};

static texres_view make_view(const texres_scene *scene, int which, int w, int h)
{
    texres_scene_stats st;
    texres_scene_get_stats(scene, &st);
    texres_view v = {.width = w, .height = h};
    if (which == 0) {
        v.kind = TEXRES_VIEW_AUTO;
        return v;
    }
    if (st.cameras > 1) {
        v.kind = TEXRES_VIEW_CAMERA;
        v.camera = 1;
        return v;
    }
    float c[3], ext = 0;
    for (int k = 0; k < 3; k++) {
        c[k] = 0.5f * (st.bounds_min[k] + st.bounds_max[k]);
        ext = fmaxf(ext, st.bounds_max[k] - st.bounds_min[k]);
    }
    float d = 0.8f * ext;
    v.kind = TEXRES_VIEW_LOOKAT;
    v.lookat = (texres_camera_desc){.position = {c[0] + 0.7f * d, c[1] + 0.25f * d, c[2] + 0.7f * d},
                                    .target = {c[0], c[1], c[2]},
                                    .yfov = 0.6911f};
    return v;
}

static void fmt_density(char *out, size_t n, const texres_texture_result *r)
{
    if (r->seen && r->density[0] > 0)
        snprintf(out, n, "%.0f x %.0f", r->density[0], r->density[1]);
    else
        snprintf(out, n, r->seen ? "seen, no density" : "unseen");
}

/* b's density over a's, the axis farthest from 1; NAN where either has none. */
static double density_ratio(const texres_texture_result *a, const texres_texture_result *b)
{
    if (!(a->density[0] > 0 && b->density[0] > 0))
        return NAN;
    double r0 = b->density[0] / a->density[0], r1 = b->density[1] / a->density[1];
    return fabs(log(r0)) > fabs(log(r1)) ? r0 : r1;
}

static int density(const char *shared)
{
    texres_context *ctx;
    if (texres_context_create(NULL, &ctx) != TEXRES_OK)
        return 1;
    printf("| scene | view | texture | ray-traced | raster | raster/rt | rt specular share | rt, no chains | "
           "raster/(rt, no chains) | raster, mirrors off |\n");
    printf("|---|---|---|---|---|---|---|---|---|---|\n");
    int rows = 0, within = 0, within_direct = 0, seen_diff = 0;
    for (size_t s = 0; s < sizeof scenes / sizeof scenes[0]; s++) {
        char path[1024];
        snprintf(path, sizeof path, "%s/scenes/%s", shared, scenes[s]);
        texres_scene *scene;
        if (texres_scene_load(ctx, path, NULL, &scene) != TEXRES_OK) {
            fprintf(stderr, "raster_bench: %s\n", texres_context_error(ctx));
            continue;
        }
        const char *name = scenes[s];
        int name_len = (int)(strchr(name + 4 * !strncmp(name, "obj/", 4), '/') - name);
        for (int view = 0; view < 2; view++) {
            texres_view v = make_view(scene, view, 1920, 1080);
            /* ray-traced, ray-traced without specular chains, raster, raster without the mirror heuristic */
            texres_estimate *est[4] = {NULL, NULL, NULL, NULL};
            bool ok = true;
            for (int m = 0; m < 4 && ok; m++) {
                texres_estimate_options o = {.size_mode = TEXRES_SIZE_GEOMETRIC};
                o.method = m >= 2 ? TEXRES_METHOD_RASTER : TEXRES_METHOD_RAYTRACE;
                if (m == 1)
                    o.specular_depth = TEXRES_SPECULAR_OFF;
                if (m == 3)
                    o.raster_mirrors = TEXRES_RASTER_MIRRORS_OFF;
                if (texres_estimate_run(scene, &v, 1, &o, &est[m]) != TEXRES_OK) {
                    fprintf(stderr, "raster_bench: %s: %s\n", name, texres_context_error(ctx));
                    ok = false;
                }
            }
            for (int t = 0; ok && t < texres_estimate_texture_count(est[0]); t++) {
                texres_texture_result r[4];
                for (int m = 0; m < 4; m++)
                    texres_estimate_get(est[m], t, &r[m]);
                if (!r[0].seen && !r[2].seen)
                    continue;
                double ratio = density_ratio(&r[0], &r[2]), ratio_direct = density_ratio(&r[1], &r[2]);
                rows++;
                bool agree = isfinite(ratio) && fabs(ratio - 1) <= 0.10;
                within += agree;
                within_direct += agree || (isfinite(ratio_direct) && fabs(ratio_direct - 1) <= 0.10);
                seen_diff += r[0].seen != r[2].seen;
                char d[4][64];
                for (int m = 0; m < 4; m++)
                    fmt_density(d[m], sizeof d[m], &r[m]);
                printf("| %.*s | %d | %s | %s | %s | %s%.3f%s | %.0f%% | %s | %.3f | %s |\n", name_len, name, view + 1,
                       r[0].name ? r[0].name : "?", d[0], d[2], agree ? "" : "**", ratio, agree ? "" : "**",
                       r[0].samples ? 100.0 * (double)r[0].specular_samples / (double)r[0].samples : 0.0, d[1],
                       ratio_direct, d[3]);
            }
            for (int m = 0; m < 4; m++)
                texres_estimate_release(est[m]);
        }
        texres_scene_release(scene);
    }
    printf("\n%d texture-views: %d within 10%% of the ray tracer, %d within 10%% of it or of the ray tracer "
           "without specular chains; %d seen by one method only. ratio: raster over ray-traced density, the axis "
           "farthest from 1.\n",
           rows, within, within_direct, seen_diff);
    texres_context_release(ctx);
    return 0;
}

static int timing(const char *shared, int runs)
{
    texres_context *ctx;
    if (texres_context_create(NULL, &ctx) != TEXRES_OK)
        return 1;
    static const char *const timed[] = {"DamagedHelmet/glTF/DamagedHelmet.gltf", "Showroom/Showroom.gltf"};
    static const float scales[] = {0.25f, 0.5f, 1.0f};
    printf("| scene | pre-pass | ray-traced ms (build) | raster ms (set-up) | device |\n|---|---|---|---|---|\n");
    for (size_t s = 0; s < sizeof timed / sizeof timed[0]; s++) {
        char path[1024];
        snprintf(path, sizeof path, "%s/scenes/%s", shared, timed[s]);
        texres_scene *scene;
        if (texres_scene_load(ctx, path, NULL, &scene) != TEXRES_OK) {
            fprintf(stderr, "raster_bench: %s\n", texres_context_error(ctx));
            continue;
        }
        for (size_t k = 0; k < sizeof scales / sizeof scales[0]; k++) {
            texres_view v = make_view(scene, 0, 1920, 1080);
            double med[2], build[2];
            char device[96] = "";
            for (int m = 0; m < 2; m++) {
                double t[64], b[64];
                texres_estimate_options o = {.size_mode = TEXRES_SIZE_GEOMETRIC, .prepass_scale = scales[k],
                                             .method = m ? TEXRES_METHOD_RASTER : TEXRES_METHOD_RAYTRACE};
                for (int r = -1; r < runs; r++) {
                    texres_estimate *est;
                    if (texres_estimate_run(scene, &v, 1, &o, &est) != TEXRES_OK) {
                        fprintf(stderr, "raster_bench: %s\n", texres_context_error(ctx));
                        return 1;
                    }
                    texres_estimate_stats st;
                    texres_estimate_get_stats(est, &st);
                    if (r >= 0) {
                        t[r] = st.prepass_ms;
                        b[r] = st.build_ms;
                    }
                    if (m)
                        snprintf(device, sizeof device, "%s", st.device);
                    texres_estimate_release(est);
                }
                med[m] = bench_median(t, runs);
                build[m] = bench_median(b, runs);
            }
            printf("| %.*s | %dx%d | %.1f (%.1f) | %.1f (%.1f) | %s |\n", (int)(strchr(timed[s], '/') - timed[s]),
                   timed[s], (int)lroundf(1920 * scales[k]), (int)lroundf(1080 * scales[k]), med[0], build[0], med[1],
                   build[1], device);
            fflush(stdout);
        }
        texres_scene_release(scene);
    }
    texres_context_release(ctx);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 3 || (strcmp(argv[2], "density") && strcmp(argv[2], "time"))) {
        fprintf(stderr, "usage: raster_bench SHARED density | time [RUNS]\n");
        return 2;
    }
    if (!texres_method_available(TEXRES_METHOD_RASTER)) {
        fprintf(stderr, "raster_bench: this texres was built without the raster pre-pass\n");
        return 1;
    }
    if (!strcmp(argv[2], "density"))
        return density(argv[1]);
    int runs = argc > 3 ? atoi(argv[3]) : 5;
    return timing(argv[1], runs < 1 ? 1 : runs > 64 ? 64 : runs);
}
