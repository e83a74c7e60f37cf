/* bench/specular: what following mirrors and glass changes, and what it
 * costs. For each glass scene, framed at 1920x1080 with the default
 * pre-pass (480x270): every texture whose visibility or density changes
 * between --specular-depth 0 (off) and the default (4), and the pre-pass
 * rays per second both ways (median of N runs after a warm-up).
 *
 *     specular_bench SHARED_DIR [--runs N] */
#include "texres/texres.h"

#include "bench.h"

#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct run_result {
    texres_estimate *est;
    double mrays, trace_ms;
    uint64_t rays, specular_rays;
} run_result;

static int run(texres_scene *scene, int depth, int runs, run_result *out)
{
    texres_view view = {.width = 1920, .height = 1080, .kind = TEXRES_VIEW_FRAME};
    texres_estimate_options o = {.specular_depth = depth};
    double mr[64], tr[64];
    out->est = NULL;
    for (int r = -1; r < runs; r++) {
        texres_estimate *est;
        if (texres_estimate_run(scene, &view, 1, &o, &est) != TEXRES_OK)
            return -1;
        texres_estimate_stats st;
        texres_estimate_get_stats(est, &st);
        if (r >= 0) {
            tr[r] = st.prepass_ms - st.build_ms;
            mr[r] = (double)st.rays / (tr[r] * 1e3);
            out->rays = st.rays;
            out->specular_rays = st.specular_rays;
        }
        if (r == runs - 1)
            out->est = est;
        else
            texres_estimate_release(est);
    }
    out->mrays = bench_median(mr, runs);
    out->trace_ms = bench_median(tr, runs);
    return 0;
}

static const char *base_name(const char *s)
{
    const char *b = s ? strrchr(s, '/') : NULL;
    return b ? b + 1 : s ? s : "?";
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: specular_bench SHARED_DIR [--runs N]\n");
        return 2;
    }
    int runs = 7;
    if (argc >= 4 && !strcmp(argv[2], "--runs"))
        runs = atoi(argv[3]);
    if (runs < 1 || runs > 64)
        runs = 7;
    static const char *const files[] = {"StainedGlassLamp/glTF/StainedGlassLamp.gltf",
                                        "GlassHurricaneCandleHolder/glTF/GlassHurricaneCandleHolder.gltf",
                                        "GlassVaseFlowers/glTF/GlassVaseFlowers.gltf",
                                        "GlassBrokenWindow/glTF/GlassBrokenWindow.gltf"};
    texres_context *ctx;
    texres_context_create(NULL, &ctx);
    printf("# texres specular benchmark: %d threads, framed view 1920x1080, pre-pass 480x270, median of %d runs\n\n",
           texres_context_threads(ctx), runs);
    printf("## Cost\n\n| scene | specular | rays | of them specular | trace ms | Mrays/s |\n|---|---|---:|---:|---:|---:|\n");
    char changes[1 << 16];
    size_t used = 0;
    changes[0] = 0;
    for (size_t s = 0; s < sizeof files / sizeof files[0]; s++) {
        char path[4096];
        snprintf(path, sizeof path, "%s/scenes/%s", argv[1], files[s]);
        texres_scene *scene;
        if (texres_scene_load(ctx, path, NULL, &scene) != TEXRES_OK) {
            fprintf(stderr, "texres: %s\n", texres_context_error(ctx));
            return 1;
        }
        run_result off, on;
        if (run(scene, TEXRES_SPECULAR_OFF, runs, &off) != 0 || run(scene, 0, runs, &on) != 0) {
            fprintf(stderr, "texres: %s\n", texres_context_error(ctx));
            return 1;
        }
        const char *name = base_name(files[s]);
        printf("| %s | off | %llu | 0 | %.1f | %.2f |\n", name, (unsigned long long)off.rays, off.trace_ms, off.mrays);
        printf("| %s | depth 4 | %llu | %llu | %.1f | %.2f |\n", name, (unsigned long long)on.rays,
               (unsigned long long)on.specular_rays, on.trace_ms, on.mrays);
        for (int t = 0; t < texres_estimate_texture_count(on.est); t++) {
            texres_texture_result a, b;
            texres_estimate_get(off.est, t, &a);
            texres_estimate_get(on.est, t, &b);
            bool changed = a.seen != b.seen || fabs(a.density[0] - b.density[0]) > 1e-3 * (a.density[0] + 1) ||
                           fabs(a.density[1] - b.density[1]) > 1e-3 * (a.density[1] + 1);
            if (!changed || used > sizeof changes - 512)
                continue;
            used += (size_t)snprintf(changes + used, sizeof changes - used,
                                     "| %s | %s | %s | %.0f x %.0f | %s | %.0f x %.0f | %llu of %llu | %dx%d -> %dx%d |\n",
                                     name, base_name(b.name), a.seen ? "seen" : "unseen", a.density[0], a.density[1],
                                     b.seen ? "seen" : "unseen", b.density[0], b.density[1],
                                     (unsigned long long)b.specular_samples, (unsigned long long)b.samples,
                                     a.chosen[0], a.chosen[1], b.chosen[0], b.chosen[1]);
        }
        texres_estimate_release(off.est);
        texres_estimate_release(on.est);
        texres_scene_release(scene);
    }
    printf("\n## Textures that change\n\n| scene | texture | off | density off | depth 4 | density on | specular "
           "samples | chosen off -> on |\n|---|---|---|---:|---|---:|---:|---|\n%s",
           changes);
    texres_context_release(ctx);
    return 0;
}
