/* UV coverage (cover.h): every triangle that reads a texture, rasterized
 * conservatively into a byte per texel, UVs repeating. */
#include "cover.h"

#include "../core/cache.h"

#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

/* Whether slot s is the first of its material's slots of its texture to
 * read it through these UVs (a use counts once per UV set and transform). */
static bool first_use(const texres_texture_slot *slots, int s)
{
    for (int e = 0; e < s; e++)
        if (slots[e].texture == slots[s].texture && texres__slot_same_uv(&slots[e], &slots[s]))
            return false;
    return true;
}

/* Calls fn for every (mesh, slot) of the scene that reads texture t (t < 0:
 * any texture) through UVs the mesh has, once per mesh and distinct UV
 * transform, in mesh order; false when fn stops. */
typedef bool (*cover_use_fn)(void *user, const texres__mesh *m, const texres__material *mat, int slot);

static bool for_each_use(const texres_scene *scene, int t, cover_use_fn fn, void *user)
{
    for (size_t i = 0; i < scene->mesh_count; i++) {
        const texres__mesh *m = &scene->meshes[i];
        if (m->material < 0)
            continue;
        const texres__material *mat = &scene->materials[m->material];
        const texres_texture_slot *slots = mat->desc.slots;
        for (int s = 0; s < mat->desc.slot_count; s++) {
            bool reads = t < 0 ? slots[s].texture >= 0 : slots[s].texture == t;
            if (reads && m->uvs[slots[s].uv_set] && first_use(slots, s) && !fn(user, m, mat, s))
                return false;
        }
    }
    return true;
}

/* texres__cover_digests' walk: per texture its digest so far, and the
 * current mesh's UVs and indices per set (0: not hashed yet). */
typedef struct digest_walk {
    uint64_t *h;
    const texres__mesh *mesh;
    uint64_t set_sum[TEXRES_MAX_UV_SETS];
} digest_walk;

static bool digest_use(void *user, const texres__mesh *m, const texres__material *mat, int slot)
{
    digest_walk *dw = user;
    const texres_texture_slot *sl = &mat->desc.slots[slot];
    int k = sl->uv_set;
    if (dw->mesh != m) {
        dw->mesh = m;
        memset(dw->set_sum, 0, sizeof dw->set_sum);
    }
    if (!dw->set_sum[k])
        dw->set_sum[k] = texres__checksum64(m->indices, (size_t)m->triangle_count * 3 * sizeof(uint32_t),
                                            texres__checksum64(m->uvs[k], (size_t)m->vertex_count * 2 * sizeof(float),
                                                               0x636f766572ull)) | /* "cover" */
                         1;
    const float *L = mat->slot_linear[slot];
    const float tf[6] = {sl->offset[0], sl->offset[1], L[0], L[1], L[2], L[3]};
    uint8_t use[sizeof dw->set_sum[k] + sizeof tf]; /* this use: the mesh's set and the transform */
    memcpy(use, &dw->set_sum[k], sizeof dw->set_sum[k]);
    memcpy(use + sizeof dw->set_sum[k], tf, sizeof tf);
    dw->h[sl->texture] = texres__hash64(use, sizeof use, dw->h[sl->texture]) | 1;
    return true;
}

texres_result texres__cover_digests(texres_context *ctx, const texres_scene *scene, uint64_t **out)
{
    digest_walk dw = {.h = texres__calloc(ctx, scene->texture_count + 1, sizeof *dw.h)};
    *out = dw.h;
    if (!dw.h)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory");
    for_each_use(scene, -1, digest_use, &dw);
    return TEXRES_OK;
}

typedef struct cover_raster {
    uint8_t *mask;
    int w, h;
    size_t work, budget; /* rows and texels marked, and the most allowed */
    bool whole;          /* the budget ran out, or UVs beyond 1e15 */
} cover_raster;

static inline size_t wrap64(int64_t i, int n)
{
    int64_t r = i % n;
    return (size_t)(r < 0 ? r + n : r);
}

/* Marks texels [x0, x1] of row (wrapping; x1 >= x0). */
static void mark_span(uint8_t *row, int w, int64_t x0, int64_t x1)
{
    if (x1 - x0 + 1 >= w) {
        memset(row, 1, (size_t)w);
        return;
    }
    size_t a = wrap64(x0, w), n = (size_t)(x1 - x0 + 1);
    if (a + n <= (size_t)w) {
        memset(row + a, 1, n);
    } else {
        memset(row + a, 1, (size_t)w - a);
        memset(row, 1, a + n - (size_t)w);
    }
}

/* x at height y on the edge from a to b (a[1] < b[1], y between them) */
static inline double edge_x(const double *a, const double *b, double y)
{
    return a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
}

/* Marks the texels triangle p (texel coordinates) overlaps, row by row: the
 * slice of the triangle in the row's band [y, y + 1] is convex, so its x
 * extent is that of its corners, the edges' points at the band's clipped
 * top and bottom and the middle vertex where it lies inside; the texels
 * under that extent are marked (conservative rasterization, exact). A
 * degenerate triangle marks the texels its segment crosses. */
static void raster_triangle(cover_raster *r, const double p[3][2])
{
    for (int k = 0; k < 3; k++)
        for (int a = 0; a < 2; a++) {
            if (!isfinite(p[k][a]))
                return; /* no sample lands on a triangle without UVs */
            if (fabs(p[k][a]) > 1e15) {
                r->whole = true;
                return;
            }
        }
    /* sorted by y: a (top), b, c (bottom) */
    const double *a = p[0], *b = p[1], *c = p[2], *t;
    if (b[1] < a[1])
        t = a, a = b, b = t;
    if (c[1] < b[1])
        t = b, b = c, c = t;
    if (b[1] < a[1])
        t = a, a = b, b = t;
    int64_t y0 = (int64_t)floor(a[1]), y1 = (int64_t)floor(c[1]);
    double rows = (double)(y1 - y0) + 1; /* a triangle over many periods: past the budget */
    if (rows > (double)(r->budget - r->work)) {
        r->whole = true;
        return;
    }
    for (int64_t y = y0; y <= y1; y++) {
        double lo = (double)y > a[1] ? (double)y : a[1], hi = (double)y + 1 < c[1] ? (double)y + 1 : c[1];
        double xs[5];
        int n = 0;
        if (c[1] > a[1]) {
            for (int e = 0; e < 2; e++) {
                double yy = e ? hi : lo;
                xs[n++] = edge_x(a, c, yy);
                xs[n++] = yy < b[1] ? edge_x(a, b, yy) : c[1] > b[1] ? edge_x(b, c, yy) : b[0];
            }
            if (b[1] >= lo && b[1] <= hi)
                xs[n++] = b[0];
        } else { /* flat: one row */
            xs[n++] = a[0], xs[n++] = b[0], xs[n++] = c[0];
        }
        double xmin = xs[0], xmax = xs[0];
        for (int i = 1; i < n; i++) {
            xmin = xs[i] < xmin ? xs[i] : xmin;
            xmax = xs[i] > xmax ? xs[i] : xmax;
        }
        int64_t x0 = (int64_t)floor(xmin), x1 = (int64_t)floor(xmax);
        r->work += 1 + (size_t)(x1 - x0 < r->w ? x1 - x0 + 1 : r->w);
        if (r->work > r->budget) { /* a row at most past it */
            r->whole = true;
            return;
        }
        mark_span(r->mask + wrap64(y, r->h) * (size_t)r->w, r->w, x0, x1);
    }
}

static bool raster_use(void *user, const texres__mesh *m, const texres__material *mat, int slot)
{
    cover_raster *r = user;
    const texres_texture_slot *sl = &mat->desc.slots[slot];
    const float *L = mat->slot_linear[slot], *uv = m->uvs[sl->uv_set];
    for (uint32_t i = 0; i < m->triangle_count && !r->whole; i++) {
        double p[3][2];
        for (int k = 0; k < 3; k++) {
            const float *q = uv + 2 * (size_t)m->indices[3 * (size_t)i + (size_t)k];
            /* the sink's tile of a UV: (u', v') = offset + L uv, times the size */
            p[k][0] = ((double)sl->offset[0] + (double)L[0] * q[0] + (double)L[1] * q[1]) * r->w;
            p[k][1] = ((double)sl->offset[1] + (double)L[2] * q[0] + (double)L[3] * q[1]) * r->h;
        }
        raster_triangle(r, p);
    }
    return !r->whole;
}

/* Texture t's coverage at w x h texels into *out (w * h bytes, 1 where
 * covered), or *out NULL where every texel counts: the meshes cover it
 * whole, or the work bound was reached. */
static texres_result cover_make(texres_context *ctx, const texres_scene *scene, int t, int w, int h, uint8_t **out)
{
    *out = NULL;
    if (w <= 0 || h <= 0)
        return TEXRES_OK;
    size_t n = (size_t)w * (size_t)h;
    cover_raster r = {.w = w, .h = h, .budget = n * TEXRES__COVER_WORK};
    if (!(r.mask = texres__calloc(ctx, n, 1)))
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory for its UV coverage",
                             scene->textures[t].name ? scene->textures[t].name : "texture");
    for_each_use(scene, t, raster_use, &r);
    if (r.whole || !memchr(r.mask, 0, n)) { /* every texel counts */
        texres__free(ctx, r.mask);
        return TEXRES_OK;
    }
    *out = r.mask;
    return TEXRES_OK;
}

enum { SLOT_EMPTY, SLOT_MAKING, SLOT_READY };

typedef struct cover_slot {
    uint64_t digest;
    int w, h;
    atomic_int state, users;
    uint8_t *mask;
} cover_slot;

struct texres__cover_set {
    texres_context *ctx;
    const texres_scene *scene;
    int *slot_of; /* per texture, -1: none */
    cover_slot *slots;
    int slot_count;
};

texres_result texres__cover_set_make(texres_context *ctx, const texres_scene *scene, const bool *wanted,
                                     const texres__curve_plan *plans, const uint64_t *digests, texres__cover_set **out)
{
    size_t nt = scene->texture_count;
    texres__cover_set *set = texres__calloc(ctx, 1, sizeof *set);
    *out = NULL;
    if (set)
        set->ctx = ctx;
    if (!set || !(set->slot_of = texres__calloc(ctx, nt + 1, sizeof *set->slot_of)) ||
        !(set->slots = texres__calloc(ctx, nt + 1, sizeof *set->slots))) {
        texres__cover_set_release(set);
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory");
    }
    set->scene = scene;
    for (size_t t = 0; t < nt; t++) {
        set->slot_of[t] = -1;
        if (!wanted[t] || !digests[t])
            continue;
        int w = plans[t].ref[0], h = plans[t].ref[1], s = 0;
        while (s < set->slot_count &&
               !(set->slots[s].digest == digests[t] && set->slots[s].w == w && set->slots[s].h == h))
            s++;
        cover_slot *sl = &set->slots[s];
        if (s == set->slot_count) {
            set->slot_count++;
            sl->digest = digests[t];
            sl->w = w, sl->h = h;
            atomic_init(&sl->state, SLOT_EMPTY);
            atomic_init(&sl->users, 0);
        }
        atomic_fetch_add_explicit(&sl->users, 1, memory_order_relaxed);
        set->slot_of[t] = s;
    }
    *out = set;
    return TEXRES_OK;
}

texres_result texres__cover_set_get(texres__cover_set *set, int t, const uint8_t **out, uint8_t **owned)
{
    *out = NULL;
    *owned = NULL;
    int s = set ? set->slot_of[t] : -1;
    if (s < 0)
        return TEXRES_OK;
    cover_slot *sl = &set->slots[s];
    int expect = SLOT_EMPTY;
    if (atomic_compare_exchange_strong_explicit(&sl->state, &expect, SLOT_MAKING, memory_order_acq_rel,
                                                memory_order_acquire)) {
        texres_result r = cover_make(set->ctx, set->scene, t, sl->w, sl->h, &sl->mask);
        atomic_store_explicit(&sl->state, SLOT_READY, memory_order_release);
        *out = sl->mask;
        return r;
    }
    if (expect == SLOT_READY) {
        *out = sl->mask;
        return TEXRES_OK;
    }
    /* being made by another worker: one of its own rather than a wait */
    texres_result r = cover_make(set->ctx, set->scene, t, sl->w, sl->h, owned);
    *out = *owned;
    return r;
}

void texres__cover_set_done(texres__cover_set *set, int t)
{
    int s = set ? set->slot_of[t] : -1;
    if (s < 0)
        return;
    cover_slot *sl = &set->slots[s];
    /* the last user: every get has returned, so the state is settled */
    if (atomic_fetch_sub_explicit(&sl->users, 1, memory_order_acq_rel) == 1) {
        texres__free(set->ctx, sl->mask);
        sl->mask = NULL;
    }
}

void texres__cover_set_release(texres__cover_set *set)
{
    if (!set)
        return;
    texres_context *ctx = set->ctx;
    for (int s = 0; set->slots && s < set->slot_count; s++)
        texres__free(ctx, set->slots[s].mask);
    texres__free(ctx, set->slots);
    texres__free(ctx, set->slot_of);
    texres__free(ctx, set);
}
