/* Private on-disk cache (content analysis, alpha masks): files in one
 * folder, each named by a prefix and a 64-bit key, written whole under a
 * unique temporary name and renamed, so a reader finds an old file, a new
 * one or none, never half of one. A reader trusts a file no further than its
 * exact size: the caller says how many bytes the entry must have and
 * checks the header itself; anything else is a miss. Nothing here is
 * process-wide: every call takes the folder. */
#ifndef TEXRES_CORE_CACHE_H
#define TEXRES_CORE_CACHE_H

#include "core.h"

/* 64-bit hash of bytes (not cryptographic: a cache key beside the size). */
uint64_t texres__hash64(const void *data, size_t size, uint64_t seed);

/* A checksum of bytes (cache payloads): as strong as texres__hash64 per
 * word, about four times faster (independent lanes), other values. */
uint64_t texres__checksum64(const void *data, size_t size, uint64_t seed);

/* A cache file mapped read-only (the page cache's pages, no copy). */
typedef struct texres__cache_map {
    const uint8_t *data;
    size_t size;
} texres__cache_map;

/* Maps "<dir>/<prefix>-<key>.bin" when it is a regular file of exactly
 * `size` bytes (> 0): true and *out filled; false (a miss) otherwise. */
bool texres__cache_open(const char *dir, const char *prefix, uint64_t key, size_t size, texres__cache_map *out);
void texres__cache_close(texres__cache_map *m);

/* Writes head then body as "<dir>/<prefix>-<key>.bin" (the folder is made
 * if missing) through a unique temporary file and rename(). Failures set
 * the context's error and are returned; callers only log them (a cache is
 * an optimization). Thread-safe: concurrent writers of one key each rename
 * a whole file. */
texres_result texres__cache_put(texres_context *ctx, const char *dir, const char *prefix, uint64_t key,
                                const void *head, size_t head_size, const void *body, size_t body_size);

/* The digest of a file's bytes (texres__hash64 with seed 0) as remembered
 * in dir under the file's identity: path, device, inode, size and the
 * modification and status-change times to the nanosecond, so a later
 * process knows it without reading the file (as make, git's index and
 * ccache's direct mode trust a file's stat). Any change to the file
 * (rewritten, replaced, touched) changes its identity: a miss. */
typedef struct texres__file_id {
    uint32_t magic, version;
    uint64_t dev, ino, size;
    int64_t mtime_s, mtime_ns, ctime_s, ctime_ns;
    uint64_t digest;
    uint64_t path_len;            /* in the index file, the path's bytes follow */
} texres__file_id;
/* *out_id: the file's identity now (for digest_put after reading it; zero
 * when it cannot be stat'ed), also on a miss. */
bool texres__cache_digest_get(const char *dir, const char *path, uint64_t *out_digest, texres__file_id *out_id);
/* Remembers digest for path, read while its identity was *before: not when
 * the identity has changed since (the bytes hashed may not be the ones it
 * names now), nor when the file changed within the last two seconds (a
 * change in the same timestamp tick would go unseen). Best effort:
 * failures are ignored. */
void texres__cache_digest_put(const char *dir, const char *path, const texres__file_id *before, uint64_t digest);

#endif
