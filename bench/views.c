/* Many views (issue 14): per-view and all-view memory on ToyCar (its 8
 * cameras) and Showroom (its 2 cameras plus an orbit of 8 inside the room);
 * an animated camera flying through Showroom (bench/showroom_flythrough.py
 * writes the glTF into the build folder) at 24 frames: time per frame and
 * memory against the per-frame maximum; 100 frames at 1920x1080 with the
 * default pre-pass; the merge of 100 one-frame reports. Every time is the
 * median of `reps` runs after one warm-up (the content cache warm).
 *
 * usage: views_bench SHARED_DIR FLYTHROUGH.gltf WORK_DIR [reps] */
#include "bench.h"
#include "texres/texres.h"

#include <stdbool.h>
#include <math.h>
#include <sys/resource.h>
#include <stdio.h>
#include <string.h>

/* CPU time of the process (all threads), ms: on a loaded machine the wall
 * clock counts other people's work too. */
static double cpu_ms(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return (double)(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) * 1e3 +
           (double)(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) * 1e-3;
}

static double mib(uint64_t b) { return (double)b / 1048576.0; }

static texres_scene *load(texres_context *ctx, const char *path)
{
    texres_scene *s = NULL;
    if (texres_scene_load(ctx, path, NULL, &s) != TEXRES_OK)
        fprintf(stderr, "views_bench: %s\n", texres_context_error(ctx));
    return s;
}

/* One estimate over views, timed (median of reps after a warm-up); est kept. */
static double last_cpu_ms; /* median CPU time of the last timed() */

static texres_estimate *timed(texres_scene *scene, const texres_view *v, int n, const texres_estimate_options *o,
                              int reps, double *out_ms)
{
    double t[16], c[16];
    texres_estimate *est = NULL;
    for (int r = -1; r < reps; r++) {
        texres_estimate_release(est);
        est = NULL;
        double t0 = bench_now_ms(), c0 = cpu_ms();
        if (texres_estimate_run(scene, v, n, o, &est) != TEXRES_OK)
            return NULL;
        if (r >= 0) {
            t[r] = bench_now_ms() - t0;
            c[r] = cpu_ms() - c0;
        }
    }
    *out_ms = bench_median(t, reps);
    last_cpu_ms = bench_median(c, reps);
    return est;
}

static void per_view(const char *name, texres_estimate *est, double ms)
{
    texres_estimate_stats st;
    texres_estimate_get_stats(est, &st);
    uint64_t most = 0, most_g = 0;
    printf("%s: %d views, %.0f ms wall, %.0f ms CPU (medians)\n", name, st.views, ms, last_cpu_ms);
    printf("  %-5s %-7s %12s %12s\n", "view", "camera", "alone MiB", "geom. MiB");
    for (int v = 0; v < texres_estimate_view_count(est); v++) {
        texres_view_result r;
        texres_estimate_get_view(est, v, &r);
        most = r.bytes_chosen > most ? r.bytes_chosen : most;
        most_g = r.bytes_geometric > most_g ? r.bytes_geometric : most_g;
        char cam[16] = "-";
        if (r.camera >= 0)
            snprintf(cam, sizeof cam, "%d", r.camera);
        printf("  %-5d %-7s %12.2f %12.2f\n", v, cam, mib(r.bytes_chosen), mib(r.bytes_geometric));
    }
    printf("  all views: %.2f MiB chosen (target), largest view alone %.2f MiB; geometric: largest view alone %.2f MiB; "
           "original %.2f MiB\n",
           mib(st.bytes_chosen), mib(most), mib(most_g), mib(st.bytes_original));
}

static uint64_t geometric_all(texres_scene *scene, const texres_view *v, int n)
{
    texres_estimate_options g = {.size_mode = TEXRES_SIZE_GEOMETRIC};
    texres_estimate *est;
    if (texres_estimate_run(scene, v, n, &g, &est) != TEXRES_OK)
        return 0;
    texres_estimate_stats st;
    texres_estimate_get_stats(est, &st);
    texres_estimate_release(est);
    return st.bytes_chosen;
}

int main(int argc, char **argv)
{
    if (argc < 4) {
        fprintf(stderr, "usage: views_bench SHARED_DIR FLYTHROUGH.gltf WORK_DIR [reps]\n");
        return 2;
    }
    int reps = argc > 4 ? atoi(argv[4]) : 3;
    if (reps < 1 || reps > 16)
        reps = 3;
    texres_context *ctx;
    texres_context_create(NULL, &ctx);
    char path[1024];
    texres_estimate_options o = {0};
    double ms;

    /* ToyCar, its 8 cameras */
    snprintf(path, sizeof path, "%s/scenes/ToyCar/glTF/ToyCar.gltf", argv[1]);
    texres_scene *toy = load(ctx, path);
    if (!toy)
        return 1;
    texres_view v8[8];
    for (int i = 0; i < 8; i++)
        v8[i] = (texres_view){.kind = TEXRES_VIEW_CAMERA, .camera = i};
    texres_estimate *est = timed(toy, v8, 8, &o, reps, &ms);
    if (!est)
        return 1;
    per_view("ToyCar, 8 cameras, 1920x1080", est, ms);
    printf("  geometric all views: %.2f MiB\n", mib(geometric_all(toy, v8, 8)));
    texres_estimate_release(est);
    texres_scene_release(toy);

    /* Showroom: 2 cameras and an orbit of 8 inside the room */
    snprintf(path, sizeof path, "%s/scenes/Showroom/Showroom.gltf", argv[1]);
    texres_scene *room = load(ctx, path);
    if (!room)
        return 1;
    texres_view v10[10] = {{.kind = TEXRES_VIEW_CAMERA, .camera = 0}, {.kind = TEXRES_VIEW_CAMERA, .camera = 1}};
    texres_orbit_options orb = {.count = 8, .elevation_min = 10, .elevation_max = 35, .distance = 3};
    if (texres_view_orbit(room, &orb, v10 + 2) != TEXRES_OK)
        return 1;
    est = timed(room, v10, 10, &o, reps, &ms);
    if (!est)
        return 1;
    per_view("Showroom, cameras 0 and 1 + orbit of 8 (distance 3 m, elevation 10..35), 1920x1080", est, ms);
    printf("  geometric all views: %.2f MiB\n", mib(geometric_all(room, v10, 10)));
    texres_estimate_release(est);
    texres_scene_release(room);

    /* the flythrough */
    texres_scene *fly = load(ctx, argv[2]);
    if (!fly)
        return 1;
    static texres_view vf[100];
    double tf[100];
    int n24 = 0, n100 = 0;
    texres_frames_options f24 = {.frames = 24}, f100 = {.frames = 100};
    if (texres_scene_frame_times(fly, &f24, tf, 100, &n24) != TEXRES_OK ||
        texres_view_animation(fly, 0, tf, n24, 0, 0, vf) != TEXRES_OK)
        return 1;
    est = timed(fly, vf, n24, &o, reps, &ms);
    if (!est)
        return 1;
    per_view("Showroom flythrough, 24 frames over 4 s, 1920x1080", est, ms);
    printf("  time per frame: %.1f ms\n", ms / n24);
    texres_estimate_stats st;
    texres_estimate_get_stats(est, &st);
    /* each frame alone, exactly (a separate estimate per frame) */
    uint64_t most = 0, most_g = 0;
    double worst = 0, sum_err = 0;
    texres_estimate_options g = {.size_mode = TEXRES_SIZE_GEOMETRIC};
    for (int i = 0; i < n24; i++) {
        texres_estimate *one;
        texres_estimate_stats s1;
        if (texres_estimate_run(fly, vf + i, 1, &o, &one) != TEXRES_OK)
            return 1;
        texres_estimate_get_stats(one, &s1);
        most = s1.bytes_chosen > most ? s1.bytes_chosen : most;
        texres_view_result vr;
        texres_estimate_get_view(est, i, &vr);
        double err = ((double)vr.bytes_chosen - (double)s1.bytes_chosen) / (double)s1.bytes_chosen;
        printf("  frame %2d alone: %8.2f MiB exact (its own estimate), %8.2f MiB from the 24-frame estimate (%+.0f%%)\n",
               i, mib(s1.bytes_chosen), mib(vr.bytes_chosen), 100 * err);
        worst = fabs(err) > worst ? fabs(err) : worst;
        sum_err += fabs(err);
        texres_estimate_release(one);
        if (texres_estimate_run(fly, vf + i, 1, &g, &one) != TEXRES_OK)
            return 1;
        texres_estimate_get_stats(one, &s1);
        most_g = s1.bytes_chosen > most_g ? s1.bytes_chosen : most_g;
        texres_estimate_release(one);
    }
    printf("  per-frame memory from the 24-frame estimate against each frame's own estimate: mean |error| %.0f%%, "
           "worst %.0f%%\n", 100 * sum_err / n24, 100 * worst);
    printf("  frames estimated one by one: largest frame %.2f MiB (target), %.2f MiB (geometric); all frames: %.2f MiB "
           "(target), %.2f MiB (geometric)\n",
           mib(most), mib(most_g), mib(st.bytes_chosen), mib(geometric_all(fly, vf, n24)));
    texres_estimate_release(est);

    /* 100 frames */
    if (texres_scene_frame_times(fly, &f100, tf, 100, &n100) != TEXRES_OK ||
        texres_view_animation(fly, 0, tf, n100, 0, 0, vf) != TEXRES_OK)
        return 1;
    texres_estimate *whole = timed(fly, vf, n100, &o, reps, &ms);
    if (!whole)
        return 1;
    texres_estimate_get_stats(whole, &st);
    printf("Showroom flythrough, 100 frames at 1920x1080 (pre-pass 480x270): %.0f ms wall, %.0f ms CPU (medians of %d; "
           "last run: pre-pass %.0f ms, sizes %.0f ms), %.1f ms a frame, %.2f MiB\n",
           ms, last_cpu_ms, reps, st.prepass_ms, st.estimate_ms, ms / n100, mib(st.bytes_chosen));

    /* 100 one-frame reports, merged */
    static char names[100][600];
    const char *paths[100];
    for (int i = 0; i < n100; i++) {
        texres_estimate *one;
        snprintf(names[i], sizeof names[i], "%s/frame%03d.json", argv[3], i);
        paths[i] = names[i];
        if (texres_estimate_run(fly, vf + i, 1, &o, &one) != TEXRES_OK ||
            texres_estimate_save_report(one, names[i], NULL) != TEXRES_OK)
            return 1;
        texres_estimate_release(one);
    }
    FILE *f = fopen(names[0], "rb");
    long size = 0;
    if (f) {
        fseek(f, 0, SEEK_END);
        size = ftell(f);
        fclose(f);
    }
    double t[16], c[16];
    texres_estimate *merged = NULL;
    for (int r = -1; r < reps; r++) {
        texres_estimate_release(merged);
        double t0 = bench_now_ms(), c0 = cpu_ms();
        if (texres_estimate_merge(fly, paths, n100, NULL, &merged) != TEXRES_OK) {
            fprintf(stderr, "views_bench: %s\n", texres_context_error(ctx));
            return 1;
        }
        if (r >= 0) {
            t[r] = bench_now_ms() - t0;
            c[r] = cpu_ms() - c0;
        }
    }
    texres_estimate_stats sm;
    texres_estimate_get_stats(merged, &sm);
    bool same = sm.bytes_chosen == st.bytes_chosen && sm.predicted_mse == st.predicted_mse;
    for (int i = 0; i < texres_estimate_texture_count(whole); i++) {
        texres_texture_result a, b;
        texres_estimate_get(whole, i, &a);
        texres_estimate_get(merged, i, &b);
        same = same && a.chosen[0] == b.chosen[0] && a.chosen[1] == b.chosen[1] && a.predicted_mse == b.predicted_mse;
    }
    double tm = bench_median(t, reps);
    printf("merge of %d one-frame reports (%.0f KiB each): %.0f ms wall, %.0f ms CPU (medians of %d; last run: reading and "
           "adding %.0f ms, sizes %.0f ms); equal to the 100-frame estimate: %s\n",
           n100, size / 1024.0, tm, bench_median(c, reps), reps, sm.prepass_ms, sm.estimate_ms, same ? "yes" : "NO");
    texres_estimate_release(merged);
    texres_estimate_release(whole);
    texres_scene_release(fly);
    texres_context_release(ctx);
    return same ? 0 : 1;
}
