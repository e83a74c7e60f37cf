/* A main() for the fuzz targets without libFuzzer, so that any compiler
 * (and the ctest suite, under AddressSanitizer in `make test-asan`) can run
 * each target over a corpus:
 *     replay_<target> [--ext .a,.b] [--max-bytes N] [--max-seconds S] [--mutations K]
 *                     [--dump-mutants DIR] FILE|DIR...
 * Folders are walked recursively; files whose names do not end in one of
 * --ext, or larger than --max-bytes, are skipped. A target that defines
 * fuzz_run_file gets real files by path when --ext names their format (a
 * glTF keeps its .bin and images beside it); other targets, and inputs
 * given without --ext (seeds, findings), get the bytes. With --mutations, each input is
 * also run as K deterministic mutants (bytes overwritten, a cut, a number
 * made hostile, a 32-bit word made huge), a small fuzzer without libFuzzer,
 * so that mutated scenes reach the pre-pass and mutated images the decoders
 * in every ctest run (inputs up to 256 KiB). Fails when no input ran, or one took longer than
 * --max-seconds (default 10). */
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
static int ran, too_slow, mutations;
static const char *dump_dir;
/* larger inputs are replayed, not mutated: their mutants cost too much time */
#define MUTATE_MAX_BYTES (256 << 10)

static uint64_t rng_next(uint64_t *s)
{
    *s ^= *s << 13, *s ^= *s >> 7, *s ^= *s << 17;
    return *s;
}

/* Mutant k of d[0..n) into out (room for n + 32 bytes); returns its size. */
static size_t mutate(const uint8_t *d, size_t n, const char *path, int k, uint8_t *out)
{
    uint64_t s = 1469598103934665603ull;
    for (const char *p = path; *p; p++)
        s = (s ^ (uint8_t)*p) * 1099511628211ull;
    s ^= (uint64_t)(k + 1) * 0x9e3779b97f4a7c15ull;
    if (!s)
        s = 1;
    memcpy(out, d, n);
    if (!n)
        return 0;
    switch (k % 4) {
    case 0: /* a few bytes overwritten */
        for (int i = 0, m = 1 + (int)(rng_next(&s) % 4); i < m; i++)
            out[rng_next(&s) % n] = (uint8_t)rng_next(&s);
        return n;
    case 1: /* cut short */
        return (size_t)(rng_next(&s) % n);
    case 2: { /* a number made hostile (text formats) */
        static const char *const nums[] = {"0", "-1", "1e20", "4294967295", "300000000", "-0.0", "1e-30", "65536"};
        size_t at = (size_t)(rng_next(&s) % n), i = at;
        while (i < n && !(out[i] >= '0' && out[i] <= '9'))
            i++;
        if (i == n)
            return n;
        size_t j = i;
        while (j < n && ((out[j] >= '0' && out[j] <= '9') || out[j] == '.'))
            j++;
        const char *v = nums[rng_next(&s) % 8];
        size_t vl = strlen(v);
        if (vl > j - i + 32)
            return n;
        memmove(out + i + vl, d + j, n - j);
        memcpy(out + i, v, vl);
        return n - (j - i) + vl;
    }
    default: { /* a 32-bit word made huge (binary lengths, sizes, counts) */
        static const uint32_t words[] = {0xffffffffu, 0x7fffffffu, 0x80000000u, 0x40000000u, 0x00010000u};
        if (n < 4)
            return n;
        size_t at = (size_t)(rng_next(&s) % (n - 3));
        uint32_t w = words[rng_next(&s) % 5];
        bool be = rng_next(&s) & 1;
        for (int b = 0; b < 4; b++)
            out[at + (size_t)b] = (uint8_t)(w >> (be ? 24 - 8 * b : 8 * b));
        return n;
    }
    }
}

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
    uint8_t *d = NULL, *m = NULL;
    size_t n = (size_t)st->st_size;
    if (!fuzz_run_file || mutations > 0 || !exts) {
        FILE *f = fopen(path, "rb");
        if (!f)
            return;
        d = malloc(n + 1);
        m = malloc(n + 33);
        if (!d || !m || fread(d, 1, n, f) != n) {
            free(d);
            free(m);
            fclose(f);
            return;
        }
        fclose(f);
    }
    if (fuzz_run_file && exts) /* a real file of the format, by path */
        fuzz_run_file(path);
    else if (fuzz_run_file && !d) /* no --ext: by path too */
        fuzz_run_file(path);
    else
        LLVMFuzzerTestOneInput(d, n);
    for (int k = 0; k < mutations && n <= MUTATE_MAX_BYTES; k++) {
        size_t mn = mutate(d, n, path, k, m);
        if (dump_dir) { /* to reproduce a mutant alone: written before it runs */
            char p[4096];
            const char *base = strrchr(path, '/');
            snprintf(p, sizeof p, "%s/%s.mutant%d", dump_dir, base ? base + 1 : path, k);
            FILE *f = fopen(p, "wb");
            if (f) {
                fwrite(m, 1, mn, f);
                fclose(f);
            }
        }
        LLVMFuzzerTestOneInput(m, mn);
    }
    free(d);
    free(m);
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
        else if (!strcmp(argv[i], "--mutations") && i + 1 < argc)
            mutations = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--dump-mutants") && i + 1 < argc)
            dump_dir = argv[++i];
        else {
            walk(argv[i], 0);
            inputs++;
        }
    }
    fprintf(stderr, "replay: %d inputs (%d mutants each) from %d paths; slowest %.2f s (%s)\n", ran, mutations,
            inputs, slowest,
            slowest_name[0] ? slowest_name : "-");
    if (!ran) {
        fprintf(stderr, "replay: no input ran\n");
        return 1;
    }
    return too_slow ? 1 : 0;
}
