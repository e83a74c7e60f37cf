/* Private core: the context's internals, errors, checked allocation, growable
 * arrays, threads and small math shared by every stage. Nothing here keeps
 * process-wide state; all of it hangs off a texres_context. */
#ifndef TEXRES_CORE_H
#define TEXRES_CORE_H

#include "texres/texres.h"

#include <math.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define TEXRES__ERROR_MAX 1024

/* Defaults that more than one file resolves a zero to. Every default a
 * zeroed option field resolves to is reported by texres_option_get
 * (src/core/defaults.c), which the CLI's --help and the docs read. */
#define TEXRES__DEFAULT_WIDTH 1920
#define TEXRES__DEFAULT_HEIGHT 1080
#define TEXRES__DEFAULT_YFOV 0.6911f /* 39.6 degrees, glTF exporters' default */
#define TEXRES__DEFAULT_ORBIT_COUNT 8
#define TEXRES__DEFAULT_FPS 24
#define TEXRES__DEFAULT_JPEG_QUALITY 95
/* Maps that are not colour (metallic-roughness, normals, occlusion, ...):
 * JPEG's perceptual quantization is for colour (docs/bake.md). */
#define TEXRES__DEFAULT_JPEG_DATA_QUALITY 100
#define TEXRES__DEFAULT_WEBP_QUALITY 90
#define TEXRES__DEFAULT_DIFF_SCALE 8

/* The run-wide memory budget (limits.max_memory): bytes reserved now and at
 * most so far. One per context made by texres_context_create; a copy of a
 * context (a worker's, for its own error message) shares its original's. */
typedef struct texres__budget {
    uint64_t limit;
    _Atomic uint64_t used, peak;
} texres__budget;

struct texres_context {
    texres_allocator allocator;
    texres_log_fn log;
    void *log_user;
    texres_log_level log_level;
    texres_progress_fn progress;
    void *progress_user;
    int threads;
    texres_limits limits;
    bool allow_truncated;
    texres_temp_fn temp;
    void *temp_user;
    texres__budget *budget; /* &budget_own of the context this one was copied from */
    texres__budget budget_own;
    char error[TEXRES__ERROR_MAX];
};

#if defined(__GNUC__)
#define TEXRES__PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define TEXRES__PRINTF(a, b)
#endif

/* In a function with `texres_result r` and a `fail:` label (one exit):
 * runs x, jumps to fail unless it returned TEXRES_OK. */
#define TEXRES__TRY(x)                                                                                                 \
    do {                                                                                                               \
        r = (x);                                                                                                       \
        if (r != TEXRES_OK)                                                                                            \
            goto fail;                                                                                                 \
    } while (0)

/* Sets the context's message ("<fmt>") and returns code, so a failing path
 * can `return texres__error(ctx, TEXRES_ERROR_..., "%s: ...", file)`. */
texres_result texres__error(texres_context *ctx, texres_result code, const char *fmt, ...) TEXRES__PRINTF(3, 4);
void texres__log(texres_context *ctx, texres_log_level level, const char *fmt, ...) TEXRES__PRINTF(3, 4);
/* Non-zero when the user asked to cancel. Call from the calling thread only. */
int texres__progress(texres_context *ctx, const char *stage, uint64_t done, uint64_t total);

/* Zero fields of limits to their defaults (texres_context_create). */
void texres__limits_resolve(texres_limits *limits);

/* Allocation through the context. NULL on failure (the caller reports it). */
void *texres__alloc(texres_context *ctx, size_t size);
void *texres__calloc(texres_context *ctx, size_t count, size_t size); /* overflow-checked */
/* A hint that the n bytes at p (from texres__alloc), written once through
 * soon after, be backed by huge pages where the kernel gives them on
 * request: in 4 KiB pages that is one fault per page (on a VM about as dear
 * as the writing), in huge pages one per 2 MiB. Only for buffers that can
 * hold one; the bytes are the same. */
void texres__advise_huge_pages(void *p, size_t n);
void *texres__realloc(texres_context *ctx, void *ptr, size_t size);
void texres__free(texres_context *ctx, void *ptr);
char *texres__strdup(texres_context *ctx, const char *s); /* NULL in, NULL out */

/* a*b into *out; false on overflow. */
static inline bool texres__mul_ok(size_t a, size_t b, size_t *out)
{
    if (a != 0 && b > SIZE_MAX / a)
        return false;
    *out = a * b;
    return true;
}

/* Grows *data (of *cap elements of elem bytes) to hold at least need
 * elements, doubling. false when out of memory or overflow; *data unchanged. */
bool texres__grow(texres_context *ctx, void **data, size_t *cap, size_t need, size_t elem);

/* Runs fn(user, index, worker) for index in [0, count) on the context's
 * threads; worker is in [0, texres_context_threads()). The calling thread
 * takes part and reports progress under `stage` (NULL: none). Returns
 * non-zero when progress asked to cancel (remaining items are skipped). */
typedef void (*texres__task_fn)(void *user, int index, int worker);
int texres__parallel_for(texres_context *ctx, int count, texres__task_fn fn, void *user, const char *stage);
/* The same on at most threads threads (1..texres_context_threads; others: all),
 * for stages the memory budget lets run fewer images at a time. */
int texres__parallel_for_n(texres_context *ctx, int count, int threads, texres__task_fn fn, void *user,
                           const char *stage);

/* ---- the memory budget (docs/hardening.md). Reservations are made from
 * header sizes before anything is decoded or allocated, on the calling thread
 * of a stage so that which file goes over it never depends on the threads.
 * Reserves bytes, or fails (TEXRES_ERROR_LIMIT) with "<file>: <what> needs N
 * MiB, over the --max-memory budget of M MiB", what formatted from fmt. */
texres_result texres__budget_reserve(texres_context *ctx, uint64_t bytes, const char *file, const char *fmt, ...)
    TEXRES__PRINTF(4, 5);
/* Reserves bytes when they fit, silently (false: they do not); safe from
 * any thread (Embree's memory monitor). */
bool texres__budget_take(texres_context *ctx, uint64_t bytes);
/* The budget's error for a request of bytes refused while used were
 * reserved (for a refusal found on another thread, reported later). */
texres_result texres__budget_refused(texres_context *ctx, uint64_t bytes, uint64_t used, const char *file,
                                     const char *fmt, ...) TEXRES__PRINTF(5, 6);
/* The same check without reserving (for memory held only briefly). */
texres_result texres__budget_check(texres_context *ctx, uint64_t bytes, const char *file, const char *fmt, ...)
    TEXRES__PRINTF(4, 5);
void texres__budget_release(texres_context *ctx, uint64_t bytes);
/* Bytes of w x h pixels of c channels of b bytes, saturating (no overflow). */
uint64_t texres__pixel_bytes(uint64_t w, uint64_t h, uint64_t c, uint64_t b);

/* What one item of a stage that decodes items side by side holds at once. */
typedef struct texres__budget_item {
    uint64_t bytes;
    const char *file;
    char what[96];
} texres__budget_item;
/* Reserves what count items run *workers at a time can hold at once (the sum
 * of the *workers largest), lowering *workers until that fits; fails, naming
 * the first item in order that does not fit alone, when none can run. The
 * amount reserved goes to *out_reserved (release it after the stage). */
texres_result texres__budget_reserve_items(texres_context *ctx, const texres__budget_item *items, int count,
                                           int *workers, uint64_t *out_reserved);

/* ---- temporary files: "<path>.tmp.<12 random letters>", beside the output,
 * created with O_EXCL (never in a shared /tmp under a guessable name),
 * announced to the context's temp callback before they exist. */
/* Creates a temporary file for path: its name into *out_tmp (free with
 * texres__free), an fd open for writing into *out_fd. */
texres_result texres__temp_file(texres_context *ctx, const char *path, char **out_tmp, int *out_fd);
/* Creates a temporary folder for path (trailing slashes dropped). */
texres_result texres__temp_folder(texres_context *ctx, const char *path, char **out_tmp);
/* Tells the callback a temporary is gone (removed or renamed into place). */
void texres__temp_gone(texres_context *ctx, const char *tmp, bool is_folder);

/* Reads a whole file (at most limits.max_file_bytes). On failure sets the
 * context's error "<path>: <reason>" and returns its code. */
texres_result texres__read_file(texres_context *ctx, const char *path, uint8_t **out_data, size_t *out_size);
/* Maps a whole regular file read-only (1 to limits.max_file_bytes bytes):
 * the page cache's pages, nothing copied, faulted in as they are read.
 * Unmap with texres__unmap_file. Errors as texres__read_file (an empty
 * file is TEXRES_ERROR_IO: read it instead). The file must not be truncated
 * while mapped (it is an input the caller only reads). */
texres_result texres__map_file(texres_context *ctx, const char *path, const uint8_t **out_data, size_t *out_size);
void texres__unmap_file(const uint8_t *data, size_t size);
/* Writes data to path through a temporary beside it (texres__temp_file) and rename(). */
texres_result texres__write_file_atomic(texres_context *ctx, const char *path, const void *data, size_t size);

/* Monotonic clock in milliseconds. */
double texres__now_ms(void);

/* ---- small vector math */
typedef struct texres__v3 {
    float x, y, z;
} texres__v3;

static inline texres__v3 texres__v3_make(float x, float y, float z)
{
    texres__v3 r = {x, y, z};
    return r;
}
static inline texres__v3 texres__v3_add(texres__v3 a, texres__v3 b) { return texres__v3_make(a.x + b.x, a.y + b.y, a.z + b.z); }
static inline texres__v3 texres__v3_sub(texres__v3 a, texres__v3 b) { return texres__v3_make(a.x - b.x, a.y - b.y, a.z - b.z); }
static inline texres__v3 texres__v3_scale(texres__v3 a, float s) { return texres__v3_make(a.x * s, a.y * s, a.z * s); }
static inline float texres__v3_dot(texres__v3 a, texres__v3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline texres__v3 texres__v3_cross(texres__v3 a, texres__v3 b)
{
    return texres__v3_make(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
/* inline: the pre-pass takes several per hit */
static inline float texres__v3_length(texres__v3 a) { return sqrtf(texres__v3_dot(a, a)); }
static inline texres__v3 texres__v3_normalize(texres__v3 a)
{
    float l = texres__v3_length(a);
    return l > 0 ? texres__v3_scale(a, 1.0f / l) : a;
}

/* Column-major 4x4 (glTF): m[col*4+row]. */
void texres__m4_identity(float m[16]);
void texres__m4_mul(const float a[16], const float b[16], float out[16]); /* out = a*b; out may alias */
texres__v3 texres__m4_point(const float m[16], texres__v3 p);
texres__v3 texres__m4_vector(const float m[16], texres__v3 v);
/* The 3x3 part of m as a[r][c] = m[c*4+r], its cofactors; returns its
 * determinant. */
double texres__m4_cofactors(const float m[16], double a[3][3], double cof[3][3]);
/* Inverse transpose of m's 3x3 part (row-major 3x3 out), for normals; a
 * singular m gives its plain 3x3 part. */
void texres__m4_normal_matrix(const float m[16], float out[9]);
static inline texres__v3 texres__m3_apply(const float a[9], texres__v3 v)
{
    return texres__v3_make(a[0] * v.x + a[1] * v.y + a[2] * v.z, a[3] * v.x + a[4] * v.y + a[5] * v.z,
                           a[6] * v.x + a[7] * v.y + a[8] * v.z);
}

#endif
