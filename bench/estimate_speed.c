/* bench/estimate_speed: issue 9's speed goal. For every shared scene, fresh
 * `texres estimate` processes (default view, 1920x1080, default settings)
 * in four settings, interleaved run by run so they share the machine's
 * noise:
 *   geometric  --mode geometric --no-cache (the paper's estimate, nothing cached)
 *   geo+cache  --mode geometric with a warm cache (alpha masks read, not decoded)
 *   warm       the default content-aware estimate, warm cache
 *   cold       the same with --cache on a fresh empty folder each run
 * Wall time, CPU time (user + sys) and peak RSS of each process (wait4),
 * medians over --runs (default 7) after one warm-up of each. Then the
 * bake's own decodes, in this process: the default estimate and texres_bake
 * of the scene, whose decode + resize time (summed over its threads) is set
 * against the cold analysis's CPU time (cold CPU - warm CPU).
 *
 *   build/bench/estimate_speed_bench SHARED --cli build/texres [--runs N] [--scene NAME] [--width W --height H]
 *
 * Prints one Markdown table; say the machine and its load beside it. */
#include "texres/texres.h"

#include "bench.h"

#include <cjson/cJSON.h>
#include <dirent.h>
#include <fcntl.h>
#include <spawn.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wformat-truncation"
#endif

extern char **environ;

enum { GEOMETRIC, GEO_CACHE, WARM, COLD, NMODES, MAX_RUNS = 64 };
static const char *const mode_names[NMODES] = {"geometric", "geo+cache", "warm", "cold"};

typedef struct sample {
    double wall, cpu, rss_mib, analysis;
} sample;

static int sh(const char *cmd) { return system(cmd); }

/* One process: argv, stdout and stderr to /dev/null; its wall, CPU, RSS. */
static bool spawn_measured(char **argv, sample *out)
{
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
    pid_t pid;
    double t0 = bench_now_ms();
    int e = posix_spawn(&pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (e != 0)
        return false;
    int status;
    struct rusage ru;
    if (wait4(pid, &status, 0, &ru) != pid)
        return false;
    out->wall = bench_now_ms() - t0;
    out->cpu = (double)ru.ru_utime.tv_sec * 1e3 + (double)ru.ru_utime.tv_usec * 1e-3 + (double)ru.ru_stime.tv_sec * 1e3 +
               (double)ru.ru_stime.tv_usec * 1e-3;
    out->rss_mib = (double)ru.ru_maxrss / 1024.0;
    return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

static double json_analysis(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return -1;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = malloc((size_t)n + 1);
    size_t got = s ? fread(s, 1, (size_t)n, f) : 0;
    fclose(f);
    if (!s)
        return -1;
    s[got] = 0;
    cJSON *j = cJSON_Parse(s);
    free(s);
    const cJSON *t = cJSON_GetObjectItemCaseSensitive(cJSON_GetObjectItemCaseSensitive(j, "timing_ms"), "analysis");
    double v = cJSON_IsNumber(t) ? t->valuedouble : -1;
    cJSON_Delete(j);
    return v;
}

typedef struct bench {
    const char *cli;
    int width, height, runs;
    char tmp[64];
} bench;

static bool run_mode(bench *b, const char *scene, int mode, int run, sample *out)
{
    char w[16], h[16], cache[128], json[128];
    snprintf(w, sizeof w, "%d", b->width);
    snprintf(h, sizeof h, "%d", b->height);
    snprintf(json, sizeof json, "%s/out.json", b->tmp);
    if (mode == COLD) {
        snprintf(cache, sizeof cache, "%s/cold%d", b->tmp, run);
        char cmd[256];
        snprintf(cmd, sizeof cmd, "rm -rf '%s'", cache);
        if (sh(cmd) != 0)
            return false;
    } else {
        snprintf(cache, sizeof cache, "%s/warm", b->tmp);
    }
    char *argv[16];
    int n = 0;
    argv[n++] = (char *)b->cli;
    argv[n++] = "estimate";
    argv[n++] = (char *)scene;
    argv[n++] = "--width";
    argv[n++] = w;
    argv[n++] = "--height";
    argv[n++] = h;
    argv[n++] = "--json";
    argv[n++] = json;
    if (mode == GEOMETRIC || mode == GEO_CACHE) {
        argv[n++] = "--mode";
        argv[n++] = "geometric";
    }
    if (mode == GEOMETRIC) {
        argv[n++] = "--no-cache";
    } else {
        argv[n++] = "--cache";
        argv[n++] = cache;
    }
    argv[n] = NULL;
    if (!spawn_measured(argv, out))
        return false;
    out->analysis = json_analysis(json);
    return true;
}

/* The default estimate and bake of the scene (warm cache), in a child
 * process (so this one stays small: a spawned process's peak RSS counts
 * its parent's until it execs): the bake's decode + resize, summed over its
 * threads, and what it resized. */
static bool bake_in_process(bench *b, const char *scene, double *out_ms, int *out_resized);

static bool bake_decodes(bench *b, const char *scene, double *out_ms, int *out_resized)
{
    int fd[2];
    if (pipe(fd) != 0)
        return false;
    fflush(stdout);
    pid_t pid = fork();
    if (pid < 0)
        return false;
    if (pid == 0) {
        close(fd[0]);
        struct {
            double ms;
            int resized, ok;
        } res = {0};
        res.ok = bake_in_process(b, scene, &res.ms, &res.resized);
        _exit(write(fd[1], &res, sizeof res) == (ssize_t)sizeof res ? 0 : 1);
    }
    close(fd[1]);
    struct {
        double ms;
        int resized, ok;
    } res = {0};
    bool got = read(fd[0], &res, sizeof res) == (ssize_t)sizeof res;
    close(fd[0]);
    int status;
    waitpid(pid, &status, 0);
    *out_ms = res.ms;
    *out_resized = res.resized;
    return got && res.ok;
}

static bool bake_in_process(bench *b, const char *scene, double *out_ms, int *out_resized)
{
    texres_context *ctx = NULL;
    texres_scene *sc = NULL;
    texres_estimate *est = NULL;
    bool ok = false;
    char cache[128], out_dir[128];
    snprintf(cache, sizeof cache, "%s/warm", b->tmp);
    snprintf(out_dir, sizeof out_dir, "%s/bake", b->tmp);
    texres_view v = {.width = b->width, .height = b->height};
    texres_estimate_options eo = {.cache_dir = cache};
    texres_bake_options bo = {.out_dir = out_dir, .force = 1};
    texres_bake_stats bs = {0};
    if (texres_context_create(NULL, &ctx) == TEXRES_OK && texres_scene_load(ctx, scene, NULL, &sc) == TEXRES_OK &&
        texres_estimate_run(sc, &v, 1, &eo, &est) == TEXRES_OK && texres_bake(est, &bo, &bs) == TEXRES_OK) {
        *out_ms = bs.decode_ms + bs.resize_ms;
        *out_resized = bs.images_resized;
        ok = true;
    } else if (ctx) {
        fprintf(stderr, "bake of %s: %s\n", scene, texres_context_error(ctx));
    }
    texres_estimate_release(est);
    texres_scene_release(sc);
    texres_context_release(ctx);
    char cmd[256];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", out_dir);
    if (sh(cmd) != 0)
        ok = false;
    return ok;
}

static void bench_scene(bench *b, const char *path, const char *name)
{
    sample s[NMODES][MAX_RUNS];
    char cmd[256];
    snprintf(cmd, sizeof cmd, "rm -rf '%s/warm'", b->tmp);
    if (sh(cmd) != 0)
        return;
    for (int m = 0; m < NMODES; m++) /* warm-up: fills the warm cache and the file cache */
        if (!run_mode(b, path, m, 0, &s[m][0])) {
            fprintf(stderr, "%s: %s failed\n", name, mode_names[m]);
            return;
        }
    for (int r = 0; r < b->runs; r++)
        for (int m = 0; m < NMODES; m++)
            if (!run_mode(b, path, m, r, &s[m][r]))
                return;
    double med[NMODES][4];
    for (int m = 0; m < NMODES; m++) {
        double v[4][MAX_RUNS];
        for (int r = 0; r < b->runs; r++) {
            v[0][r] = s[m][r].wall;
            v[1][r] = s[m][r].cpu;
            v[2][r] = s[m][r].rss_mib;
            v[3][r] = s[m][r].analysis;
        }
        for (int k = 0; k < 4; k++)
            med[m][k] = bench_median(v[k], b->runs);
    }
    double bake_ms = 0;
    int resized = 0;
    bool baked = bake_decodes(b, path, &bake_ms, &resized);
    printf("| %s | %.0f / %.0f | %.0f / %.0f | %.0f / %.0f | %.0f / %.0f | **%.2f** (%.2f) | %.0f | %.0f | ", name,
           med[GEOMETRIC][0], med[GEOMETRIC][1], med[GEO_CACHE][0], med[GEO_CACHE][1], med[WARM][0], med[WARM][1],
           med[COLD][0], med[COLD][1], med[WARM][0] / med[GEOMETRIC][0], med[WARM][1] / med[GEOMETRIC][1],
           med[COLD][3], med[COLD][1] - med[WARM][1]);
    if (baked)
        printf("%.0f (%d) | ", bake_ms, resized);
    else
        printf("- | ");
    printf("%.0f / %.0f / %.0f / %.0f |\n", med[GEOMETRIC][2], med[GEO_CACHE][2], med[WARM][2], med[COLD][2]);
    fflush(stdout);
}

/* The first .gltf file in dir (by name). */
static bool find_gltf(const char *dir, char *out, size_t n)
{
    DIR *d = opendir(dir);
    if (!d)
        return false;
    struct dirent *e;
    char best[256] = "";
    while ((e = readdir(d))) {
        size_t k = strlen(e->d_name);
        if (k > 5 && k < sizeof best && !strcmp(e->d_name + k - 5, ".gltf") && (!best[0] || strcmp(e->d_name, best) < 0))
            snprintf(best, sizeof best, "%s", e->d_name);
    }
    closedir(d);
    if (best[0])
        snprintf(out, n, "%s/%s", dir, best);
    return best[0] != 0;
}

int main(int argc, char **argv)
{
    bench b = {.width = 1920, .height = 1080, .runs = 7};
    const char *shared = NULL, *only = NULL;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--cli") && i + 1 < argc)
            b.cli = argv[++i];
        else if (!strcmp(argv[i], "--runs") && i + 1 < argc)
            b.runs = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--scene") && i + 1 < argc)
            only = argv[++i];
        else if (!strcmp(argv[i], "--width") && i + 1 < argc)
            b.width = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--height") && i + 1 < argc)
            b.height = atoi(argv[++i]);
        else
            shared = argv[i];
    }
    if (!shared || !b.cli || b.runs < 1 || b.runs > MAX_RUNS || b.width < 1 || b.height < 1) {
        fprintf(stderr, "usage: estimate_speed_bench SHARED --cli build/texres [--runs N] [--scene NAME] "
                        "[--width W --height H]\n");
        return 2;
    }
    snprintf(b.tmp, sizeof b.tmp, "/tmp/texres-speed-XXXXXX");
    if (!mkdtemp(b.tmp))
        return 1;
    printf("Fresh processes, %dx%d, default view; medians of %d runs after a warm-up. ms wall / ms CPU (user+sys).\n\n",
           b.width, b.height, b.runs);
    printf("| scene | geometric (no cache) | geometric (cache) | content, warm | content, cold | warm / geometric "
           "wall (CPU) | cold analysis ms (wall) | cold analysis CPU ms (cold - warm) | bake decode + resize ms "
           "(images) | peak RSS MiB geo / geo+cache / warm / cold |\n");
    printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    char dir[1024];
    snprintf(dir, sizeof dir, "%s/scenes", shared);
    DIR *d = opendir(dir);
    if (!d) {
        fprintf(stderr, "%s: no scenes folder\n", dir);
        return 1;
    }
    char names[64][256];
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)) && n < 64)
        if (e->d_name[0] != '.' && strcmp(e->d_name, "obj") != 0 && (!only || !strcmp(e->d_name, only)))
            snprintf(names[n++], sizeof names[0], "%s", e->d_name);
    closedir(d);
    qsort(names, (size_t)n, sizeof names[0], (int (*)(const void *, const void *))strcmp);
    for (int i = 0; i < n; i++) {
        char path[1536], sub[1300];
        snprintf(sub, sizeof sub, "%s/%s", dir, names[i]);
        if (!find_gltf(sub, path, sizeof path)) {
            snprintf(sub, sizeof sub, "%s/%s/glTF", dir, names[i]);
            if (!find_gltf(sub, path, sizeof path))
                continue;
        }
        bench_scene(&b, path, names[i]);
    }
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", b.tmp);
    return sh(cmd) == 0 ? 0 : 1;
}
