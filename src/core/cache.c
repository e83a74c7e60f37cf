/* The on-disk cache's files (cache.h): keyed names, exact-size reads through
 * mmap, whole-file writes through a unique temporary name and rename(), and
 * the index of file digests by identity. Invariant: a file is used only
 * when its size is exactly the one the caller expects, and written only
 * whole. */
#define _GNU_SOURCE /* st_mtim, st_ctim */
#include "cache.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

uint64_t texres__hash64(const void *data, size_t size, uint64_t seed)
{
    /* 64-bit multiply-xorshift over 8-byte words (a splitmix finalizer per
     * word), then the tail and the length. */
    const uint8_t *p = data;
    uint64_t h = seed ^ 0x9e3779b97f4a7c15ull;
    size_t i = 0;
    for (; i + 8 <= size; i += 8) {
        uint64_t w;
        memcpy(&w, p + i, 8);
        w *= 0xbf58476d1ce4e5b9ull;
        w ^= w >> 31;
        h = (h ^ w) * 0x94d049bb133111ebull;
        h ^= h >> 29;
    }
    uint64_t t = 0;
    for (size_t k = 0; i + k < size; k++)
        t |= (uint64_t)p[i + k] << (8 * k);
    h = (h ^ t ^ ((uint64_t)size << 1)) * 0xbf58476d1ce4e5b9ull;
    h ^= h >> 31;
    h *= 0x94d049bb133111ebull;
    return h ^ (h >> 32);
}

uint64_t texres__checksum64(const void *data, size_t size, uint64_t seed)
{
    /* four independent lanes of texres__hash64's word mix over 32-byte
     * blocks (the multiplies of one lane do not wait for another's), then
     * the lanes and the tail folded by texres__hash64 */
    const uint8_t *p = data;
    uint64_t h[4] = {seed ^ 0x9e3779b97f4a7c15ull, seed ^ 0xc2b2ae3d27d4eb4full, seed ^ 0x165667b19e3779f9ull,
                     seed ^ 0x27d4eb2f165667c5ull};
    size_t i = 0;
    for (; i + 32 <= size; i += 32)
        for (int l = 0; l < 4; l++) {
            uint64_t w;
            memcpy(&w, p + i + 8 * (size_t)l, 8);
            w *= 0xbf58476d1ce4e5b9ull;
            w ^= w >> 31;
            h[l] = (h[l] ^ w) * 0x94d049bb133111ebull;
            h[l] ^= h[l] >> 29;
        }
    return texres__hash64(p + i, size - i, texres__hash64(h, sizeof h, (uint64_t)size));
}

static bool cache_path(const char *dir, const char *prefix, uint64_t key, char *out, size_t n)
{
    int k = snprintf(out, n, "%s/%s-%016llx.bin", dir, prefix, (unsigned long long)key);
    return k > 0 && (size_t)k < n;
}

bool texres__cache_open(const char *dir, const char *prefix, uint64_t key, size_t size, texres__cache_map *out)
{
    memset(out, 0, sizeof *out);
    char path[4096];
    if (!dir || size == 0 || !cache_path(dir, prefix, key, path, sizeof path))
        return false;
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return false;
    struct stat st;
    void *p = MAP_FAILED;
    if (fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && (uint64_t)st.st_size == (uint64_t)size)
        p = mmap(NULL, size, PROT_READ, MAP_PRIVATE, fd, 0);
    close(fd);
    if (p == MAP_FAILED)
        return false;
    out->data = p;
    out->size = size;
    return true;
}

void texres__cache_close(texres__cache_map *m)
{
    if (m && m->data)
        munmap((void *)m->data, m->size);
    if (m)
        memset(m, 0, sizeof *m);
}

/* mkdir -p, for the cache folder only. */
static bool make_dirs(const char *dir)
{
    char p[4096];
    size_t n = strlen(dir);
    if (n == 0 || n >= sizeof p)
        return false;
    memcpy(p, dir, n + 1);
    for (size_t i = 1; i <= n; i++)
        if (p[i] == '/' || p[i] == 0) {
            char c = p[i];
            p[i] = 0;
            if (mkdir(p, 0755) != 0 && errno != EEXIST)
                return false;
            p[i] = c;
        }
    return true;
}

static bool write_all(int fd, const void *data, size_t size)
{
    const uint8_t *p = data;
    while (size > 0) {
        ssize_t k = write(fd, p, size);
        if (k < 0 && errno == EINTR)
            continue;
        if (k <= 0)
            return false;
        p += k;
        size -= (size_t)k;
    }
    return true;
}

/* The whole file, or errno set and false (no context: digest_put runs on
 * workers that share one). */
static bool put_file(const char *dir, const char *prefix, uint64_t key, const void *head, size_t head_size,
                     const void *body, size_t body_size, const char **out_what)
{
    char path[4096], tmp[4096 + 16];
    *out_what = "cache folder name too long";
    if (!cache_path(dir, prefix, key, path, sizeof path))
        return false;
    *out_what = "cannot make the cache folder";
    if (!make_dirs(dir))
        return false;
    /* mkstemp: a name no other writer (thread or process) has */
    snprintf(tmp, sizeof tmp, "%s.XXXXXX", path);
    *out_what = "cannot write";
    int fd = mkstemp(tmp);
    if (fd < 0)
        return false;
    bool ok = fchmod(fd, 0644) == 0 && write_all(fd, head, head_size) && (!body_size || write_all(fd, body, body_size));
    int e = errno;
    ok &= close(fd) == 0;
    if (!ok || rename(tmp, path) != 0) {
        e = ok ? errno : e;
        unlink(tmp);
        errno = e;
        return false;
    }
    return true;
}

texres_result texres__cache_put(texres_context *ctx, const char *dir, const char *prefix, uint64_t key,
                                const void *head, size_t head_size, const void *body, size_t body_size)
{
    const char *what;
    if (!put_file(dir, prefix, key, head, head_size, body, body_size, &what))
        return texres__error(ctx, TEXRES_ERROR_IO, "%s: %s: %s", dir, what, strerror(errno));
    return TEXRES_OK;
}

/* ---- file digests by identity */

#define DIGEST_MAGIC 0x44525854u /* "TXRD" */
#define DIGEST_VERSION 1u

static bool identity(const char *path, texres__file_id *e, uint64_t *key)
{
    struct stat st;
    memset(e, 0, sizeof *e);
    if (stat(path, &st) != 0 || !S_ISREG(st.st_mode))
        return false;
    e->magic = DIGEST_MAGIC;
    e->version = DIGEST_VERSION;
    e->dev = (uint64_t)st.st_dev;
    e->ino = (uint64_t)st.st_ino;
    e->size = (uint64_t)st.st_size;
    e->mtime_s = (int64_t)st.st_mtim.tv_sec;
    e->mtime_ns = (int64_t)st.st_mtim.tv_nsec;
    e->ctime_s = (int64_t)st.st_ctim.tv_sec;
    e->ctime_ns = (int64_t)st.st_ctim.tv_nsec;
    e->path_len = strlen(path);
    /* the name covers everything but the digest */
    *key = texres__hash64(path, (size_t)e->path_len, texres__hash64(e, offsetof(texres__file_id, digest), 0x1de));
    return true;
}

bool texres__cache_digest_get(const char *dir, const char *path, uint64_t *out_digest, texres__file_id *out_id)
{
    texres__file_id want, got;
    uint64_t key;
    bool known = identity(path, &want, &key);
    *out_id = want;
    if (!dir || !known)
        return false;
    texres__cache_map m;
    if (!texres__cache_open(dir, "file", key, sizeof want + (size_t)want.path_len, &m))
        return false;
    memcpy(&got, m.data, sizeof got);
    bool same = memcmp(&got, &want, offsetof(texres__file_id, digest)) == 0 && got.path_len == want.path_len &&
                memcmp(m.data + sizeof got, path, (size_t)want.path_len) == 0;
    texres__cache_close(&m);
    if (same)
        *out_digest = got.digest;
    return same;
}

void texres__cache_digest_put(const char *dir, const char *path, const texres__file_id *before, uint64_t digest)
{
    texres__file_id e;
    uint64_t key;
    /* the file as it was before it was read, and still: else the digest
     * may be of other bytes than the identity names */
    if (!dir || !identity(path, &e, &key) || before->magic != DIGEST_MAGIC ||
        memcmp(&e, before, offsetof(texres__file_id, digest)) != 0)
        return;
    struct timespec now;
    clock_gettime(CLOCK_REALTIME, &now);
    int64_t changed = e.mtime_s > e.ctime_s ? e.mtime_s : e.ctime_s;
    if ((int64_t)now.tv_sec - changed < 2)
        return;
    e.digest = digest;
    const char *what;
    (void)put_file(dir, "file", key, &e, sizeof e, path, (size_t)e.path_len, &what);
}
