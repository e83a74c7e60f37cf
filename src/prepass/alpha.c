/* Alpha masks for the pre-pass: the base colour alpha of every alphaMode
 * MASK material, so a ray can go on through the cut-out parts (leaves,
 * grilles). Each mask is decoded once, alpha only and box-reduced while it
 * is read, to the finest size the pre-pass can tell apart (see
 * texres__alpha_shift), and kept in the disk cache beside the content
 * analysis, keyed by the image bytes' digest and the reduction: a later
 * process reads the very bytes the decode gave. The reduction never depends
 * on the thread count. */
#include "prepass.h"
#include "../core/cache.h"
#include "../image/decode.h"
#include "../texture/texture.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static bool texture_masked(const texres_scene *scene, int t)
{
    for (size_t m = 0; m < scene->material_count; m++) {
        const texres_material_desc *d = &scene->materials[m].desc;
        if (d->alpha_mode != TEXRES_ALPHA_MASK)
            continue;
        for (int s = 0; s < d->slot_count; s++)
            if (d->slots[s].texture == t && d->slots[s].kind == TEXRES_KIND_BASE_COLOR)
                return true;
    }
    return false;
}

#define MASK_MAGIC 0x4d525854u /* "TXRM" */
#define MASK_VERSION 2u

/* A cached mask: this header, then stride * rows alpha bytes (none when
 * opaque). Every field is checked against what the decode would give. */
typedef struct mask_header {
    uint32_t magic, version;
    uint64_t key;
    int32_t width, height, shift, stride, rows, opaque;
    uint64_t sum;                 /* texres__checksum64 of the alpha bytes, seeded by key */
} mask_header;

static uint64_t mask_key(uint64_t digest, int shift)
{
    return texres__hash64(&digest, sizeof digest, 0x6d61736bull + (uint64_t)shift) | 1;
}

/* The cached decode of a width x height mask at shift, or false. */
static bool mask_cache_read(texres_context *ctx, const char *dir, uint64_t key, int width, int height, int shift,
                            texres__alpha_pixels *out)
{
    int stride = ((width - 1) >> shift) + 1, rows = ((height - 1) >> shift) + 1;
    size_t bytes = (size_t)stride * (size_t)rows;
    texres__cache_map m;
    bool opaque = false;
    if (!texres__cache_open(dir, "mask", key, sizeof(mask_header) + bytes, &m)) {
        if (!texres__cache_open(dir, "mask", key, sizeof(mask_header), &m))
            return false;
        opaque = true;
    }
    mask_header h;
    memcpy(&h, m.data, sizeof h);
    bool ok = h.magic == MASK_MAGIC && h.version == MASK_VERSION && h.key == key && h.width == width &&
              h.height == height && h.shift == shift && h.stride == stride && h.rows == rows && h.opaque == opaque;
    ok = ok && h.sum == (opaque ? key : texres__checksum64(m.data + sizeof h, bytes, key)); /* a damaged entry: decode */
    uint8_t *alpha = NULL;
    if (ok && !opaque && (alpha = texres__alloc(ctx, bytes)) != NULL)
        memcpy(alpha, m.data + sizeof h, bytes);
    texres__cache_close(&m);
    if (!ok || (!opaque && !alpha))
        return false;
    *out = (texres__alpha_pixels){.width = stride, .height = rows, .src_width = width, .src_height = height,
                                  .alpha = alpha};
    return true;
}

static void mask_cache_write(texres_context *ctx, const char *dir, uint64_t key, int shift,
                             const texres__alpha_pixels *ap)
{
    if (ap->src_width <= 0 || ap->src_height <= 0)
        return;
    int stride = ((ap->src_width - 1) >> shift) + 1, rows = ((ap->src_height - 1) >> shift) + 1;
    if (ap->alpha && (ap->width != stride || ap->height != rows))
        return; /* not the layout a reader expects: keep nothing */
    mask_header h = {.magic = MASK_MAGIC, .version = MASK_VERSION, .key = key, .width = ap->src_width,
                     .height = ap->src_height, .shift = shift, .stride = stride, .rows = rows,
                     .opaque = ap->alpha == NULL};
    size_t bytes = ap->alpha ? (size_t)stride * (size_t)rows : 0;
    h.sum = ap->alpha ? texres__checksum64(ap->alpha, bytes, key) : key;
    if (texres__cache_put(ctx, dir, "mask", key, &h, sizeof h, ap->alpha, bytes) != TEXRES_OK)
        texres__log(ctx, TEXRES_LOG_INFO, "mask cache: %s", ctx->error); /* an optimization: no warning */
}

/* The mask of t at shift: from the cache (dir, may be NULL) when it holds
 * it, else decoded (and then kept there). */
static texres_result decode_texture(texres_context *ctx, const texres__texture *t, const char *dir, int shift,
                                    texres__alpha_pixels *out, bool *out_cached)
{
    *out_cached = false;
    const char *name = t->name ? t->name : t->path ? t->path : t->uri ? t->uri : "image";
    if (!t->encoded && !t->path && !t->uri)
        return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED, "%s: no pixels to read the alpha mask from", name);
    const uint8_t *data = NULL;
    size_t size = 0;
    uint8_t *owned = NULL;
    uint64_t key = 0, digest;
    texres_result r;
    if (dir) {
        r = texres__texture_digest(ctx, t, dir, &digest, &data, &size, &owned);
        if (r != TEXRES_OK)
            return r;
        key = mask_key(digest, shift);
        if (t->desc.width > 0 && t->desc.height > 0 &&
            mask_cache_read(ctx, dir, key, t->desc.width, t->desc.height, shift, out)) {
            texres__free(ctx, owned);
            *out_cached = true;
            return TEXRES_OK;
        }
    }
    if (!data && (r = texres__texture_read(ctx, t, &data, &size, &owned)) != TEXRES_OK)
        return r;
    r = texres__image_decode_alpha(ctx, data, size, t->encoded ? name : t->path ? t->path : t->uri, shift, out);
    texres__free(ctx, owned);
    if (r == TEXRES_OK && key)
        mask_cache_write(ctx, dir, key, shift, out);
    return r;
}

int texres__alpha_shift(int width, int height, int side)
{
    int big = width > height ? width : height, k = 0;
    while (k < 16 && (big >> (k + 1)) >= side && (big >> (k + 1)) > 0)
        k++;
    return k;
}

typedef struct mask_job {
    texres_scene *scene;
    texres__alpha_map *maps;
    int side;                     /* the pre-pass's longest side */
    const char *cache;            /* the disk cache's folder, or NULL */
    int *textures;                /* the masked textures to decode */
    texres_result *results;
    bool *cached;                 /* read from the disk cache */
    char (*errors)[TEXRES__ERROR_MAX];
} mask_job;

static texres__alpha_map map_of(const texres__mask_cache *c)
{
    return (texres__alpha_map){.width = c->width, .height = c->height, .shift = c->shift, .stride = c->stride,
                               .alpha = c->alpha};
}

/* Decodes one mask. Runs on a worker: it uses a context of its own so that
 * error messages of concurrent decodes do not mix. */
static void decode_mask(void *user, int index, int worker)
{
    (void)worker;
    mask_job *job = user;
    texres_context *parent = job->scene->ctx, *ctx;
    texres_context_options o = {.allocator = parent->allocator, .log = parent->log, .log_user = parent->log_user,
                                .log_level = parent->log_level, .threads = 1, .limits = parent->limits};
    texres_result r = texres_context_create(&o, &ctx);
    if (r != TEXRES_OK) {
        job->results[index] = r;
        snprintf(job->errors[index], TEXRES__ERROR_MAX, "alpha mask: out of memory");
        return;
    }
    int t = job->textures[index];
    texres__texture *tex = &job->scene->textures[t];
    int shift = texres__alpha_shift(tex->desc.width, tex->desc.height, job->side);
    texres__alpha_pixels ap = {0};
    r = decode_texture(ctx, tex, job->cache, shift, &ap, &job->cached[index]);
    if (r == TEXRES_OK) {
        /* workers write distinct textures' caches */
        texres__free(ctx, tex->mask.alpha);
        tex->mask = (texres__mask_cache){.kept = true, .shift = shift, .width = ap.src_width,
                                         .height = ap.src_height, .stride = ap.width, .alpha = ap.alpha};
        job->maps[t] = map_of(&tex->mask);
    } else {
        snprintf(job->errors[index], TEXRES__ERROR_MAX, "%s", ctx->error);
    }
    job->results[index] = r;
    texres_context_release(ctx);
}

texres_result texres__alpha_maps_create(texres_scene *scene, int side, const char *cache_dir,
                                        texres__alpha_map **out_maps, int counts[2])
{
    texres_context *ctx = scene->ctx;
    size_t nt = scene->texture_count;
    texres__alpha_map *maps = texres__calloc(ctx, nt + 1, sizeof *maps);
    mask_job job = {.scene = scene, .maps = maps, .side = side, .cache = cache_dir};
    job.textures = texres__calloc(ctx, nt + 1, sizeof *job.textures);
    job.results = texres__calloc(ctx, nt + 1, sizeof *job.results);
    job.errors = texres__calloc(ctx, nt + 1, sizeof *job.errors);
    job.cached = texres__calloc(ctx, nt + 1, sizeof *job.cached);
    if (!maps || !job.textures || !job.results || !job.errors || !job.cached) {
        texres__free(ctx, job.cached);
        texres__free(ctx, job.textures);
        texres__free(ctx, job.results);
        texres__free(ctx, job.errors);
        texres__free(ctx, maps);
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "alpha masks: out of memory");
    }
    int count = 0;
    for (size_t t = 0; t < nt; t++) {
        const texres__texture *tex = &scene->textures[t];
        if (tex->desc.source != TEXRES_SOURCE_IMAGE || !texture_masked(scene, (int)t))
            continue;
        /* kept from an earlier estimate at the same reduction: the same bytes */
        if (tex->mask.kept && tex->mask.shift == texres__alpha_shift(tex->desc.width, tex->desc.height, side))
            maps[t] = map_of(&tex->mask);
        else
            job.textures[count++] = (int)t;
    }
    /* Masks are independent images: decode them side by side. */
    texres__parallel_for(ctx, count, decode_mask, &job, NULL);
    texres_result r = TEXRES_OK;
    for (int i = 0; i < count; i++) {
        if (job.results[i] == TEXRES_ERROR_OUT_OF_MEMORY) {
            r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s", job.errors[i]);
        } else if (job.results[i] != TEXRES_OK) {
            /* A mask that cannot be read makes the surface opaque, as a
             * renderer without the image would: say so, and go on. */
            texres__log(ctx, TEXRES_LOG_WARNING, "%s; its surfaces are treated as opaque", job.errors[i]);
        }
        if (counts && job.results[i] == TEXRES_OK)
            counts[job.cached[i] ? 1 : 0]++;
    }
    texres__free(ctx, job.cached);
    texres__free(ctx, job.textures);
    texres__free(ctx, job.results);
    texres__free(ctx, job.errors);
    if (r != TEXRES_OK) {
        texres__alpha_maps_release(scene, maps);
        return r;
    }
    *out_maps = maps;
    return TEXRES_OK;
}

void texres__alpha_maps_release(texres_scene *scene, texres__alpha_map *maps)
{
    texres__free(scene->ctx, maps); /* the pixels belong to the scene's cache */
}

void texres__alpha_cache_clear(texres_scene *scene)
{
    for (size_t t = 0; t < scene->texture_count; t++) {
        texres__free(scene->ctx, scene->textures[t].mask.alpha);
        memset(&scene->textures[t].mask, 0, sizeof scene->textures[t].mask);
    }
}

float texres__alpha_at(const texres__alpha_map *m, float u, float v)
{
    if (!m->alpha)
        return 1;
    /* the texel of the original (width x height) image, then its block */
    float fu = u - floorf(u), fv = v - floorf(v);
    int x = (int)(fu * (float)m->width), y = (int)(fv * (float)m->height);
    x = x < 0 ? 0 : x >= m->width ? m->width - 1 : x;
    y = y < 0 ? 0 : y >= m->height ? m->height - 1 : y;
    return m->alpha[(size_t)(y >> m->shift) * (size_t)m->stride + (size_t)(x >> m->shift)] * (1.0f / 255.0f);
}

texres_result texres__alpha_maps_ensure(texres_scene *scene, int side, const char *cache_dir, texres__alpha_map **maps,
                                        int *side_kept, int counts[2])
{
    if (*maps) {
        bool finer = false;
        for (size_t t = 0; t < scene->texture_count && !finer; t++) {
            const texres__alpha_map *m = &(*maps)[t];
            finer = m->alpha && texres__alpha_shift(m->width, m->height, side) < m->shift;
        }
        if (!finer) {
            *side_kept = side > *side_kept ? side : *side_kept;
            return TEXRES_OK;
        }
    }
    int want = side > *side_kept ? side : *side_kept;
    texres__alpha_map *made;
    texres_result r = texres__alpha_maps_create(scene, want, cache_dir, &made, counts);
    if (r != TEXRES_OK)
        return r;
    texres__alpha_maps_release(scene, *maps);
    *maps = made;
    *side_kept = want;
    return TEXRES_OK;
}
