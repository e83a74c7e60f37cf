/* A minimal test harness: each test program holds several cases, runs the one
 * named on its command line (ctest registers each as module::case), or all of
 * them with no argument. Checks print file:line and the values, then the
 * case goes on so one run shows every failure. */
#ifndef TEXRES_TEST_HARNESS_H
#define TEXRES_TEST_HARNESS_H

#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "texres/texres.h"

typedef struct test_case {
    const char *name;
    void (*fn)(void);
} test_case;

static int test_failures;

#define CHECK(cond)                                                                                                    \
    do {                                                                                                               \
        if (!(cond)) {                                                                                                 \
            fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond);                                   \
            test_failures++;                                                                                           \
        }                                                                                                              \
    } while (0)

/* |a - b| <= tol */
#define CHECK_NEAR(a, b, tol)                                                                                          \
    do {                                                                                                               \
        double a_ = (double)(a), b_ = (double)(b), t_ = (double)(tol);                                                 \
        if (!(fabs(a_ - b_) <= t_)) {                                                                                  \
            fprintf(stderr, "%s:%d: %s = %.6g, expected %s = %.6g within %.3g\n", __FILE__, __LINE__, #a, a_, #b, b_,  \
                    t_);                                                                                               \
            test_failures++;                                                                                           \
        }                                                                                                              \
    } while (0)

/* |a - b| <= rel * |b| */
#define CHECK_REL(a, b, rel) CHECK_NEAR(a, b, fabs((double)(b)) * (double)(rel))

#define CHECK_EQ_INT(a, b)                                                                                             \
    do {                                                                                                               \
        long long a_ = (long long)(a), b_ = (long long)(b);                                                            \
        if (a_ != b_) {                                                                                                \
            fprintf(stderr, "%s:%d: %s = %lld, expected %s = %lld\n", __FILE__, __LINE__, #a, a_, #b, b_);             \
            test_failures++;                                                                                           \
        }                                                                                                              \
    } while (0)

/* Stops the case when a precondition fails (later checks would be noise). */
#define REQUIRE(cond)                                                                                                  \
    do {                                                                                                               \
        if (!(cond)) {                                                                                                 \
            fprintf(stderr, "%s:%d: requirement failed: %s\n", __FILE__, __LINE__, #cond);                             \
            test_failures++;                                                                                           \
            return;                                                                                                    \
        }                                                                                                              \
    } while (0)

static int test_skipped;

/* Ends the case as skipped when this build lacks what it needs (an
 * optional dependency: the TEXRES_TEST_WITH_* macros), saying why; ctest
 * shows it as skipped (exit 77, SKIP_RETURN_CODE in tests/CMakeLists.txt). */
#define SKIP_UNLESS(cond, why)                                                                                         \
    do {                                                                                                               \
        if (!(cond)) {                                                                                                 \
            fprintf(stderr, "skipped: %s\n", why);                                                                     \
            test_skipped++;                                                                                            \
            return;                                                                                                    \
        }                                                                                                              \
    } while (0)

static inline int test_run(int argc, char **argv, const test_case *cases, int n)
{
    int ran = 0, skipped = 0;
    for (int i = 0; i < n; i++) {
        if (argc > 1 && strcmp(argv[1], cases[i].name) != 0)
            continue;
        int before = test_failures, before_skip = test_skipped;
        cases[i].fn();
        bool skip = test_skipped != before_skip && test_failures == before;
        fprintf(stderr, "%s %s\n", skip ? "skip" : test_failures == before ? "ok  " : "FAIL", cases[i].name);
        ran++;
        skipped += skip;
    }
    if (!ran) {
        fprintf(stderr, "no test case named %s\n", argc > 1 ? argv[1] : "(any)");
        return 2;
    }
    return test_failures ? 1 : skipped == ran ? 77 : 0;
}

#define TEST_MAIN(...)                                                                                                 \
    int main(int argc, char **argv)                                                                                    \
    {                                                                                                                  \
        static const test_case cases_[] = {__VA_ARGS__};                                                               \
        return test_run(argc, argv, cases_, (int)(sizeof cases_ / sizeof cases_[0]));                                  \
    }
#define TEST_CASE(fn) {#fn, fn}

/* A context with that many worker threads (0: one per core); aborts when
 * none can be made. */
static inline texres_context *test_context(int threads)
{
    texres_context_options o = {.threads = threads};
    texres_context *ctx = NULL;
    if (texres_context_create(&o, &ctx) != TEXRES_OK)
        abort();
    return ctx;
}

/* Where ../shared is: $TEXRES_SHARED, else ../shared from the source tree. */
static inline const char *test_shared_dir(void)
{
    const char *s = getenv("TEXRES_SHARED");
    return s && *s ? s : TEXRES_SOURCE_DIR "/../shared";
}

/* Removes a folder and everything in it. */
static inline void test_remove_tree(const char *dir)
{
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", dir);
}

/* A fresh temporary folder (the last 8 stay valid); NULL on failure. The
 * caller removes it. */
static inline char *test_make_tmpdir(void)
{
    static char buf[8][64];
    static int next;
    char *d = buf[next++ % 8];
    snprintf(d, 64, "/tmp/texres-test-XXXXXX");
    return mkdtemp(d);
}

/* A temporary folder for this test program, made on first use and removed
 * (with what is in it) at exit. */
static char test_tmpdir_path[256];

static void test_tmpdir_remove(void) { test_remove_tree(test_tmpdir_path); }

static inline const char *test_tmpdir(void)
{
    if (!test_tmpdir_path[0]) {
        snprintf(test_tmpdir_path, sizeof test_tmpdir_path, "/tmp/texres-test-XXXXXX");
        if (!mkdtemp(test_tmpdir_path))
            abort();
        atexit(test_tmpdir_remove);
    }
    return test_tmpdir_path;
}

/* Writes n bytes to path; false on any failure. */
/* The whole file at path, malloc'ed with a NUL after its n bytes (text reads
 * as a string); NULL (and *n 0) when it cannot be read. */
static inline uint8_t *test_read_file(const char *path, size_t *n)
{
    *n = 0;
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    fseek(f, 0, SEEK_SET);
    uint8_t *d = len >= 0 ? malloc((size_t)len + 1) : NULL;
    if (d && fread(d, 1, (size_t)len, f) != (size_t)len) {
        free(d);
        d = NULL;
    }
    fclose(f);
    if (d) {
        d[len] = 0;
        *n = (size_t)len;
    }
    return d;
}

static inline bool test_write_file(const char *path, const void *d, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return false;
    bool ok = fwrite(d, 1, n, f) == n;
    return fclose(f) == 0 && ok;
}

/* CRC-32 of PNG chunks and GLB checks: zlib's. */
static inline uint32_t test_crc32(const uint8_t *d, size_t n) { return (uint32_t)crc32(0L, d, (uInt)n); }

#endif
