/* The context: allocator, logger, progress, thread count, limits and the last
 * error message. Invariant: every allocation of the library goes through
 * texres__alloc/realloc/free of the context it belongs to. */
#include "core.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

static void *default_alloc(void *user, size_t size)
{
    (void)user;
    return malloc(size ? size : 1);
}

static void *default_realloc(void *user, void *ptr, size_t size)
{
    (void)user;
    return realloc(ptr, size ? size : 1);
}

static void default_free(void *user, void *ptr)
{
    (void)user;
    free(ptr);
}

static void default_log(void *user, texres_log_level level, const char *message)
{
    (void)user;
    fprintf(stderr, "texres: %s%s\n", level == TEXRES_LOG_WARNING ? "warning: " : "", message);
}

#define TEXRES__STR2(x) #x
#define TEXRES__STR(x) TEXRES__STR2(x)
const char *texres_version(void)
{
    return TEXRES__STR(TEXRES_VERSION_MAJOR) "." TEXRES__STR(TEXRES_VERSION_MINOR) "." TEXRES__STR(TEXRES_VERSION_PATCH);
}

const char *texres_result_string(texres_result r)
{
    switch (r) {
    case TEXRES_OK: return "ok";
    case TEXRES_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case TEXRES_ERROR_OUT_OF_MEMORY: return "out of memory";
    case TEXRES_ERROR_IO: return "i/o error";
    case TEXRES_ERROR_INVALID_DATA: return "invalid data";
    case TEXRES_ERROR_UNSUPPORTED: return "unsupported";
    case TEXRES_ERROR_LIMIT: return "limit exceeded";
    case TEXRES_ERROR_BACKEND: return "backend failure";
    case TEXRES_ERROR_CANCELLED: return "cancelled";
    }
    return "unknown error";
}

texres_result texres_context_create(const texres_context_options *opts, texres_context **out_ctx)
{
    texres_context_options o = {0};
    if (opts)
        o = *opts;
    if (!out_ctx)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    if (!o.allocator.alloc || !o.allocator.realloc || !o.allocator.free) {
        o.allocator.alloc = default_alloc;
        o.allocator.realloc = default_realloc;
        o.allocator.free = default_free;
        o.allocator.user = NULL;
    }
    texres_context *ctx = o.allocator.alloc(o.allocator.user, sizeof *ctx);
    if (!ctx)
        return TEXRES_ERROR_OUT_OF_MEMORY;
    memset(ctx, 0, sizeof *ctx);
    ctx->allocator = o.allocator;
    ctx->log = o.log ? o.log : default_log;
    ctx->log_user = o.log_user;
    ctx->log_level = o.log ? o.log_level : (o.log_level ? o.log_level : TEXRES_LOG_WARNING);
    ctx->progress = o.progress;
    ctx->progress_user = o.progress_user;
    ctx->threads = o.threads;
    if (ctx->threads <= 0) {
        long n = sysconf(_SC_NPROCESSORS_ONLN);
        ctx->threads = n > 0 ? (int)n : 1;
    }
    if (ctx->threads > 256)
        ctx->threads = 256;
    ctx->limits = o.limits;
    texres__limits_resolve(&ctx->limits);
    *out_ctx = ctx;
    return TEXRES_OK;
}

void texres__limits_resolve(texres_limits *l)
{
    if (!l->max_file_bytes)
        l->max_file_bytes = (uint64_t)4 << 30;
    if (!l->max_image_side)
        l->max_image_side = 65536;
    if (!l->max_image_texels)
        l->max_image_texels = (uint64_t)1 << 30;
    if (!l->max_triangles)
        l->max_triangles = (uint64_t)1 << 28;
    if (!l->max_node_depth)
        l->max_node_depth = 1024;
}

void texres_context_release(texres_context *ctx)
{
    if (!ctx)
        return;
    ctx->allocator.free(ctx->allocator.user, ctx);
}

const char *texres_context_error(const texres_context *ctx) { return ctx ? ctx->error : ""; }

int texres_context_threads(const texres_context *ctx) { return ctx ? ctx->threads : 1; }

texres_result texres__error(texres_context *ctx, texres_result code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(ctx->error, sizeof ctx->error, fmt, ap);
    va_end(ap);
    return code;
}

void texres__log(texres_context *ctx, texres_log_level level, const char *fmt, ...)
{
    if (level > ctx->log_level)
        return;
    char buf[TEXRES__ERROR_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    ctx->log(ctx->log_user, level, buf);
}

int texres__progress(texres_context *ctx, const char *stage, uint64_t done, uint64_t total)
{
    if (!ctx->progress || !stage)
        return 0;
    return ctx->progress(ctx->progress_user, stage, done, total);
}

void *texres__alloc(texres_context *ctx, size_t size) { return ctx->allocator.alloc(ctx->allocator.user, size); }

void *texres__calloc(texres_context *ctx, size_t count, size_t size)
{
    size_t total;
    if (!texres__mul_ok(count, size, &total))
        return NULL;
    /* malloc's own calloc knows which pages are fresh from the kernel (zero
     * already): large arrays of which only a few pages are ever written
     * (the demand by tile) then cost neither a memset nor page faults */
    if (ctx->allocator.alloc == default_alloc)
        return calloc(total ? total : 1, 1);
    void *p = texres__alloc(ctx, total);
    if (p)
        memset(p, 0, total);
    return p;
}

void *texres__realloc(texres_context *ctx, void *ptr, size_t size)
{
    return ctx->allocator.realloc(ctx->allocator.user, ptr, size);
}

void texres__free(texres_context *ctx, void *ptr)
{
    if (ptr)
        ctx->allocator.free(ctx->allocator.user, ptr);
}

char *texres__strdup(texres_context *ctx, const char *s)
{
    if (!s)
        return NULL;
    size_t n = strlen(s) + 1;
    char *d = texres__alloc(ctx, n);
    if (d)
        memcpy(d, s, n);
    return d;
}

bool texres__grow(texres_context *ctx, void **data, size_t *cap, size_t need, size_t elem)
{
    if (need <= *cap)
        return true;
    size_t ncap = *cap ? *cap : 8;
    while (ncap < need) {
        if (ncap > SIZE_MAX / 2)
            return false;
        ncap *= 2;
    }
    size_t bytes;
    if (!texres__mul_ok(ncap, elem, &bytes))
        return false;
    void *p = texres__realloc(ctx, *data, bytes);
    if (!p)
        return false;
    *data = p;
    *cap = ncap;
    return true;
}

texres_result texres__read_file(texres_context *ctx, const char *path, uint8_t **out_data, size_t *out_size)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return texres__error(ctx, TEXRES_ERROR_IO, "%s: %s", path, strerror(errno));
    struct stat st;
    if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) {
        fclose(f);
        return texres__error(ctx, TEXRES_ERROR_IO, "%s: not a regular file", path);
    }
    if ((uint64_t)st.st_size > ctx->limits.max_file_bytes) {
        fclose(f);
        return texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: file of %lld bytes is over the %llu-byte limit", path,
                             (long long)st.st_size, (unsigned long long)ctx->limits.max_file_bytes);
    }
    size_t size = (size_t)st.st_size;
    uint8_t *data = texres__alloc(ctx, size + 1);
    if (!data) {
        fclose(f);
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory reading %zu bytes", path, size);
    }
    size_t got = fread(data, 1, size, f);
    int err = ferror(f);
    fclose(f);
    if (err || got != size) {
        texres__free(ctx, data);
        return texres__error(ctx, TEXRES_ERROR_IO, "%s: read failed", path);
    }
    data[size] = 0; /* lets text parsers treat it as a C string */
    *out_data = data;
    *out_size = size;
    return TEXRES_OK;
}

texres_result texres__map_file(texres_context *ctx, const char *path, const uint8_t **out_data, size_t *out_size)
{
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return texres__error(ctx, TEXRES_ERROR_IO, "%s: %s", path, strerror(errno));
    struct stat st;
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode) || st.st_size <= 0) {
        close(fd);
        return texres__error(ctx, TEXRES_ERROR_IO, "%s: not a regular file with bytes to map", path);
    }
    if ((uint64_t)st.st_size > ctx->limits.max_file_bytes || (uint64_t)st.st_size > SIZE_MAX) {
        close(fd);
        return texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: file of %lld bytes is over the %llu-byte limit", path,
                             (long long)st.st_size, (unsigned long long)ctx->limits.max_file_bytes);
    }
    void *p = mmap(NULL, (size_t)st.st_size, PROT_READ, MAP_PRIVATE, fd, 0);
    int e = errno;
    close(fd);
    if (p == MAP_FAILED)
        return texres__error(ctx, TEXRES_ERROR_IO, "%s: cannot map: %s", path, strerror(e));
    *out_data = p;
    *out_size = (size_t)st.st_size;
    return TEXRES_OK;
}

void texres__unmap_file(const uint8_t *data, size_t size)
{
    if (data && size)
        munmap((void *)data, size);
}

texres_result texres__write_file_atomic(texres_context *ctx, const char *path, const void *data, size_t size)
{
    size_t n = strlen(path) + 32;
    char *tmp = texres__alloc(ctx, n);
    if (!tmp)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", path);
    snprintf(tmp, n, "%s.tmp.%ld", path, (long)getpid());
    FILE *f = fopen(tmp, "wb");
    if (!f) {
        texres_result r = texres__error(ctx, TEXRES_ERROR_IO, "%s: %s", path, strerror(errno));
        texres__free(ctx, tmp);
        return r;
    }
    size_t put = fwrite(data, 1, size, f);
    int bad = put != size || fflush(f) != 0;
    bad |= fclose(f) != 0;
    if (bad || rename(tmp, path) != 0) {
        int e = errno;
        remove(tmp);
        texres__free(ctx, tmp);
        return texres__error(ctx, TEXRES_ERROR_IO, "%s: write failed: %s", path, strerror(e));
    }
    texres__free(ctx, tmp);
    return TEXRES_OK;
}

double texres__now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

float texres__v3_length(texres__v3 a) { return sqrtf(texres__v3_dot(a, a)); }

texres__v3 texres__v3_normalize(texres__v3 a)
{
    float l = texres__v3_length(a);
    return l > 0 ? texres__v3_scale(a, 1.0f / l) : a;
}

void texres__m4_identity(float m[16])
{
    memset(m, 0, 16 * sizeof(float));
    m[0] = m[5] = m[10] = m[15] = 1.0f;
}

void texres__m4_mul(const float a[16], const float b[16], float out[16])
{
    float r[16];
    for (int c = 0; c < 4; c++)
        for (int row = 0; row < 4; row++) {
            float s = 0;
            for (int k = 0; k < 4; k++)
                s += a[k * 4 + row] * b[c * 4 + k];
            r[c * 4 + row] = s;
        }
    memcpy(out, r, sizeof r);
}

texres__v3 texres__m4_point(const float m[16], texres__v3 p)
{
    return texres__v3_make(m[0] * p.x + m[4] * p.y + m[8] * p.z + m[12], m[1] * p.x + m[5] * p.y + m[9] * p.z + m[13],
                           m[2] * p.x + m[6] * p.y + m[10] * p.z + m[14]);
}

texres__v3 texres__m4_vector(const float m[16], texres__v3 v)
{
    return texres__v3_make(m[0] * v.x + m[4] * v.y + m[8] * v.z, m[1] * v.x + m[5] * v.y + m[9] * v.z,
                           m[2] * v.x + m[6] * v.y + m[10] * v.z);
}

double texres__m4_cofactors(const float m[16], double a[3][3], double cof[3][3])
{
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            a[r][c] = m[c * 4 + r];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            int r1 = (r + 1) % 3, r2 = (r + 2) % 3, c1 = (c + 1) % 3, c2 = (c + 2) % 3;
            cof[r][c] = a[r1][c1] * a[r2][c2] - a[r1][c2] * a[r2][c1];
        }
    return a[0][0] * cof[0][0] + a[0][1] * cof[0][1] + a[0][2] * cof[0][2];
}

void texres__m4_normal_matrix(const float m[16], float out[9])
{
    /* out = (A^-1)^T = cofactor(A) / det(A) */
    double a[3][3], cof[3][3];
    double det = texres__m4_cofactors(m, a, cof);
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            out[r * 3 + c] = fabs(det) > 1e-30 ? (float)(cof[r][c] / det) : (float)a[r][c];
}
