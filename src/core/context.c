/* The context: allocator, logger, progress, thread count, limits, the memory
 * budget, temporary files and the last error message. Invariants: every
 * allocation of the library goes through texres__alloc/realloc/free of the
 * context it belongs to; the budget's count never goes over its limit. */
#include "core.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/random.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#define MIB ((uint64_t)1 << 20)

/* Half of the physical memory, and of the address-space and data limits
 * when set (under `ulimit -v 4G` the budget is 2 GiB), in [256 MiB, 64 GiB]. */
static uint64_t default_budget(void)
{
    long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
    uint64_t b = pages > 0 && page > 0 ? (uint64_t)pages * (uint64_t)page / 2 : (uint64_t)4 << 30;
    static const int which[2] = {RLIMIT_AS, RLIMIT_DATA};
    for (int i = 0; i < 2; i++) {
        struct rlimit rl;
        if (getrlimit(which[i], &rl) == 0 && rl.rlim_cur != RLIM_INFINITY && (uint64_t)rl.rlim_cur / 2 < b)
            b = (uint64_t)rl.rlim_cur / 2;
    }
    if (b > (uint64_t)64 << 30)
        b = (uint64_t)64 << 30;
    return b < 256 * MIB ? 256 * MIB : b;
}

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
    ctx->budget = &ctx->budget_own;
    ctx->budget_own.limit = ctx->limits.max_memory;
    atomic_init(&ctx->budget_own.used, 0);
    atomic_init(&ctx->budget_own.peak, 0);
    ctx->allow_truncated = o.allow_truncated != 0;
    ctx->temp = o.temp;
    ctx->temp_user = o.temp_user;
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
    if (!l->max_memory)
        l->max_memory = default_budget();
}

void texres_context_release(texres_context *ctx)
{
    if (!ctx)
        return;
    ctx->allocator.free(ctx->allocator.user, ctx);
}

const char *texres_context_error(const texres_context *ctx) { return ctx ? ctx->error : ""; }

int texres_context_threads(const texres_context *ctx) { return ctx ? ctx->threads : 1; }

void texres_context_get_memory(const texres_context *ctx, uint64_t *out_budget, uint64_t *out_peak)
{
    if (out_budget)
        *out_budget = ctx ? ctx->budget->limit : 0;
    if (out_peak)
        *out_peak = ctx ? atomic_load(&ctx->budget->peak) : 0;
}

uint64_t texres__pixel_bytes(uint64_t w, uint64_t h, uint64_t c, uint64_t b)
{
    uint64_t f[4] = {w, h, c, b}, n = 1;
    for (int i = 0; i < 4; i++) {
        if (f[i] && n > UINT64_MAX / f[i])
            return UINT64_MAX;
        n *= f[i];
    }
    return n;
}

/* bytes in MiB: whole when it is, else to a tenth (up: round > 0, down: < 0) */
static const char *mib(char buf[32], uint64_t bytes, int round)
{
    if (bytes % MIB == 0 || bytes >= 100 * MIB) {
        uint64_t m = bytes / MIB + (round > 0 && bytes % MIB != 0);
        snprintf(buf, 32, "%llu", (unsigned long long)m);
    } else {
        uint64_t tenth = MIB / 10, t = bytes / tenth + (round > 0 && bytes % tenth != 0);
        snprintf(buf, 32, "%llu.%llu", (unsigned long long)(t / 10), (unsigned long long)(t % 10));
    }
    return buf;
}

static texres_result over_budget(texres_context *ctx, uint64_t bytes, uint64_t used, const char *file,
                                 const char *fmt, va_list ap)
{
    char what[256], a[32], b[32], c[32], held[64] = "";
    vsnprintf(what, sizeof what, fmt, ap);
    if (used && bytes <= ctx->budget->limit) /* what tips it over: say what is held */
        snprintf(held, sizeof held, " (%s MiB of it reserved already)", mib(c, used, 1));
    return texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: %s needs %s MiB, over the --max-memory budget of %s MiB%s",
                         file ? file : "input", what, mib(a, bytes, 1), mib(b, ctx->budget->limit, -1), held);
}

bool texres__budget_take(texres_context *ctx, uint64_t bytes)
{
    texres__budget *b = ctx->budget;
    uint64_t used = atomic_load(&b->used);
    do {
        if (bytes > b->limit || used > b->limit - bytes)
            return false;
    } while (!atomic_compare_exchange_weak(&b->used, &used, used + bytes));
    uint64_t now = used + bytes, peak = atomic_load(&b->peak);
    while (now > peak && !atomic_compare_exchange_weak(&b->peak, &peak, now))
        ;
    return true;
}

texres_result texres__budget_refused(texres_context *ctx, uint64_t bytes, uint64_t used, const char *file,
                                     const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    texres_result r = over_budget(ctx, bytes, used, file, fmt, ap);
    va_end(ap);
    return r;
}

texres_result texres__budget_reserve(texres_context *ctx, uint64_t bytes, const char *file, const char *fmt, ...)
{
    if (texres__budget_take(ctx, bytes))
        return TEXRES_OK;
    va_list ap;
    va_start(ap, fmt);
    texres_result r = over_budget(ctx, bytes, atomic_load(&ctx->budget->used), file, fmt, ap);
    va_end(ap);
    return r;
}

texres_result texres__budget_check(texres_context *ctx, uint64_t bytes, const char *file, const char *fmt, ...)
{
    texres__budget *b = ctx->budget;
    uint64_t used = atomic_load(&b->used);
    if (bytes <= b->limit && used <= b->limit - bytes)
        return TEXRES_OK;
    va_list ap;
    va_start(ap, fmt);
    texres_result r = over_budget(ctx, bytes, used, file, fmt, ap);
    va_end(ap);
    return r;
}

void texres__budget_release(texres_context *ctx, uint64_t bytes)
{
    if (bytes)
        atomic_fetch_sub(&ctx->budget->used, bytes);
}

texres_result texres__budget_reserve_items(texres_context *ctx, const texres__budget_item *items, int count,
                                           int *workers, uint64_t *out_reserved)
{
    *out_reserved = 0;
    if (count <= 0)
        return TEXRES_OK;
    texres__budget *b = ctx->budget;
    uint64_t used = atomic_load(&b->used), room = used < b->limit ? b->limit - used : 0;
    int largest = 0;
    for (int i = 0; i < count; i++) {
        if (items[i].bytes > room) /* the first that cannot run even alone */
            return texres__budget_reserve(ctx, items[i].bytes, items[i].file, "%s", items[i].what);
        if (items[i].bytes > items[largest].bytes)
            largest = i;
    }
    /* the k largest, k = *workers down to 1 (a selection: counts are small) */
    int k = *workers < count ? *workers : count;
    if (k < 1)
        k = 1;
    uint64_t big[256] = {0};
    if (k > 256)
        k = 256;
    for (int i = 0; i < count; i++) {
        uint64_t v = items[i].bytes;
        for (int j = 0; j < k; j++)
            if (v > big[j]) {
                uint64_t t = big[j];
                big[j] = v;
                v = t;
            }
    }
    for (; k >= 1; k--) {
        uint64_t sum = 0;
        for (int j = 0; j < k; j++)
            sum = sum + big[j] < sum ? UINT64_MAX : sum + big[j];
        if (sum <= room)
            break;
    }
    uint64_t sum = 0;
    for (int j = 0; j < k; j++)
        sum += big[j];
    /* fails only when another thread took the room since: named by the largest */
    texres_result r = texres__budget_reserve(ctx, sum, items[largest].file, "%s", items[largest].what);
    if (r == TEXRES_OK) {
        *workers = k;
        *out_reserved = sum;
    }
    return r;
}

/* 12 letters and digits from getrandom (the clock and pid mixed in where it fails). */
static void random_name(char out[13])
{
    static const char abc[] = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
    uint8_t r[12];
    if (getrandom(r, sizeof r, GRND_NONBLOCK) != (ssize_t)sizeof r) {
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        uint64_t x = (uint64_t)ts.tv_nsec * 0x9E3779B97F4A7C15ull ^ (uint64_t)ts.tv_sec ^ (uint64_t)getpid() << 32;
        for (int i = 0; i < 12; i++) {
            x ^= x << 13, x ^= x >> 7, x ^= x << 17;
            r[i] = (uint8_t)x;
        }
    }
    for (int i = 0; i < 12; i++)
        out[i] = abc[r[i] % (sizeof abc - 1)];
    out[12] = 0;
}

/* "<path>.tmp.<random>" (trailing slashes of path dropped), or NULL. */
static char *temp_name(texres_context *ctx, const char *path)
{
    size_t len = strlen(path);
    while (len > 1 && path[len - 1] == '/') /* "out/" -> "out.tmp.X", not "out/.tmp.X" */
        len--;
    char *tmp = texres__alloc(ctx, len + 32);
    if (!tmp)
        return NULL;
    char rnd[13];
    random_name(rnd);
    snprintf(tmp, len + 32, "%.*s.tmp.%s", (int)len, path, rnd);
    return tmp;
}

static texres_result temp_make(texres_context *ctx, const char *path, bool folder, char **out_tmp, int *out_fd)
{
    for (int tries = 0; tries < 16; tries++) {
        char *tmp = temp_name(ctx, path);
        if (!tmp)
            return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", path);
        if (ctx->temp) /* announced first: a signal between the two leaves nothing behind */
            ctx->temp(ctx->temp_user, tmp, folder, 1);
        int fd = folder ? mkdir(tmp, 0777) : open(tmp, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (fd >= 0) {
            *out_tmp = tmp;
            if (out_fd)
                *out_fd = fd;
            return TEXRES_OK;
        }
        int e = errno;
        if (ctx->temp)
            ctx->temp(ctx->temp_user, tmp, folder, 0);
        texres__free(ctx, tmp);
        if (e != EEXIST)
            return texres__error(ctx, TEXRES_ERROR_IO, folder ? "%s: cannot create a temporary folder beside it: %s"
                                                                : "%s: %s",
                                 path, strerror(e));
    }
    return texres__error(ctx, TEXRES_ERROR_IO, "%s: no free temporary name beside it", path);
}

texres_result texres__temp_file(texres_context *ctx, const char *path, char **out_tmp, int *out_fd)
{
    return temp_make(ctx, path, false, out_tmp, out_fd);
}

texres_result texres__temp_folder(texres_context *ctx, const char *path, char **out_tmp)
{
    return temp_make(ctx, path, true, out_tmp, NULL);
}

void texres__temp_gone(texres_context *ctx, const char *tmp, bool is_folder)
{
    if (ctx->temp && tmp)
        ctx->temp(ctx->temp_user, tmp, is_folder, 0);
}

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

void texres__advise_huge_pages(void *p, size_t n)
{
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    long page = sysconf(_SC_PAGESIZE);
    if (!p || page <= 0 || n < ((size_t)2 << 20))
        return;
    uintptr_t a = ((uintptr_t)p + (uintptr_t)page - 1) & ~((uintptr_t)page - 1),
              e = ((uintptr_t)p + n) & ~((uintptr_t)page - 1);
    if (e > a)
        (void)madvise((void *)a, e - a, MADV_HUGEPAGE);
#else
    (void)p, (void)n;
#endif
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
    char *tmp;
    int fd;
    texres_result r = texres__temp_file(ctx, path, &tmp, &fd);
    if (r != TEXRES_OK)
        return r;
    FILE *f = fdopen(fd, "wb");
    if (!f) {
        int e = errno;
        close(fd);
        remove(tmp);
        texres__temp_gone(ctx, tmp, false);
        texres__free(ctx, tmp);
        return texres__error(ctx, TEXRES_ERROR_IO, "%s: %s", path, strerror(e));
    }
    size_t put = fwrite(data, 1, size, f);
    int bad = put != size || fflush(f) != 0;
    bad |= fclose(f) != 0;
    if (bad || rename(tmp, path) != 0) {
        int e = errno;
        remove(tmp);
        texres__temp_gone(ctx, tmp, false);
        texres__free(ctx, tmp);
        return texres__error(ctx, TEXRES_ERROR_IO, "%s: write failed: %s", path, strerror(e));
    }
    texres__temp_gone(ctx, tmp, false);
    texres__free(ctx, tmp);
    return TEXRES_OK;
}

double texres__now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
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
