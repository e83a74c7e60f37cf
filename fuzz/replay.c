/* A main() for the fuzz targets without libFuzzer, so that any compiler
 * (and the ctest suite, under AddressSanitizer in `make test-asan`) can run
 * each target over a corpus:
 *     replay_<target> [--ext .a,.b] [--max-bytes N] [--max-seconds S] FILE|DIR...
 * Folders are walked recursively; files whose names do not end in one of
 * --ext, or larger than --max-bytes, are skipped. A target that defines
 * fuzz_run_file gets real files by path (a glTF keeps its .bin and images
 * beside it); other targets get the bytes. Fails when no input ran, or one
 * took longer than --max-seconds (default 10). */
#include "fuzz.h"

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <time.h>

__attribute__((weak)) int fuzz_run_file(const char *path);

static const char *exts = NULL;
static long long max_bytes = 4 << 20;
static double max_seconds = 10, slowest = 0;
static char slowest_name[1024];
static int ran, too_slow;

static bool wanted(const char *name)
{
    if (!exts)
        return true;
    size_t n = strlen(name);
    const char *e = exts;
    while (*e) {
        size_t k = strcspn(e, ",");
        if (k && k <= n && strncasecmp(name + n - k, e, k) == 0)
            return true;
        e += k + (e[k] == ',');
    }
    return false;
}

static void run_one(const char *path, const struct stat *st)
{
    if (st->st_size > max_bytes || !wanted(path))
        return;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    if (fuzz_run_file) {
        fuzz_run_file(path);
    } else {
        FILE *f = fopen(path, "rb");
        if (!f)
            return;
        size_t n = (size_t)st->st_size;
        uint8_t *d = malloc(n + 1);
        if (!d || fread(d, 1, n, f) != n) {
            free(d);
            fclose(f);
            return;
        }
        fclose(f);
        LLVMFuzzerTestOneInput(d, n);
        free(d);
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double s = (double)(t1.tv_sec - t0.tv_sec) + (double)(t1.tv_nsec - t0.tv_nsec) * 1e-9;
    if (s > slowest) {
        slowest = s;
        snprintf(slowest_name, sizeof slowest_name, "%s", path);
    }
    if (s > max_seconds) {
        fprintf(stderr, "replay: %s took %.1f s (over %.0f s)\n", path, s, max_seconds);
        too_slow++;
    }
    ran++;
}

static void walk(const char *path, int depth)
{
    struct stat st;
    if (stat(path, &st) != 0 || depth > 16)
        return;
    if (!S_ISDIR(st.st_mode)) {
        if (S_ISREG(st.st_mode))
            run_one(path, &st);
        return;
    }
    DIR *d = opendir(path);
    if (!d)
        return;
    /* sorted, so runs are repeatable */
    char **names = NULL;
    size_t n = 0, cap = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        if (e->d_name[0] == '.')
            continue;
        if (n == cap) {
            cap = cap ? cap * 2 : 64;
            char **nn = realloc(names, cap * sizeof *names);
            if (!nn)
                break;
            names = nn;
        }
        names[n++] = strdup(e->d_name);
    }
    closedir(d);
    for (size_t i = 1; i < n; i++)
        for (size_t j = i; j > 0 && strcmp(names[j - 1], names[j]) > 0; j--) {
            char *t = names[j];
            names[j] = names[j - 1];
            names[j - 1] = t;
        }
    for (size_t i = 0; i < n; i++) {
        char p[4096];
        if (names[i])
            snprintf(p, sizeof p, "%s/%s", path, names[i]);
        if (names[i])
            walk(p, depth + 1);
        free(names[i]);
    }
    free(names);
}

int main(int argc, char **argv)
{
    int inputs = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--ext") && i + 1 < argc)
            exts = argv[++i];
        else if (!strcmp(argv[i], "--max-bytes") && i + 1 < argc)
            max_bytes = atoll(argv[++i]);
        else if (!strcmp(argv[i], "--max-seconds") && i + 1 < argc)
            max_seconds = atof(argv[++i]);
        else {
            walk(argv[i], 0);
            inputs++;
        }
    }
    fprintf(stderr, "replay: %d inputs from %d paths; slowest %.2f s (%s)\n", ran, inputs, slowest,
            slowest_name[0] ? slowest_name : "-");
    if (!ran) {
        fprintf(stderr, "replay: no input ran\n");
        return 1;
    }
    return too_slow ? 1 : 0;
}
