/* UV coverage (cover.h): every triangle that reads a texture, rasterized
 * conservatively into a byte per texel, UVs repeating. */
#include "cover.h"

#include "../core/cache.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Calls fn for every (mesh, slot) of the scene that reads texture t through
 * UVs the mesh has, once per mesh and distinct UV transform; false when fn
 * stops. */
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
            if (slots[s].texture != t || !m->uvs[slots[s].uv_set])
                continue;
            bool seen = false; /* the same UVs as an earlier slot of this texture */
            for (int e = 0; e < s && !seen; e++)
                seen = slots[e].texture == t && texres__slot_same_uv(&slots[e], &slots[s]);
            if (!seen && !fn(user, m, mat, s))
                return false;
        }
    }
    return true;
}

static bool digest_use(void *user, const texres__mesh *m, const texres__material *mat, int slot)
{
    uint64_t *h = user;
    const texres_texture_slot *sl = &mat->desc.slots[slot];
    const float tf[6] = {sl->offset[0],
                         sl->offset[1],
                         mat->slot_linear[slot][0],
                         mat->slot_linear[slot][1],
                         mat->slot_linear[slot][2],
                         mat->slot_linear[slot][3]};
    *h = texres__checksum64(m->uvs[sl->uv_set], (size_t)m->vertex_count * 2 * sizeof(float), *h);
    *h = texres__checksum64(m->indices, (size_t)m->triangle_count * 3 * sizeof(uint32_t), *h);
    *h = texres__hash64(tf, sizeof tf, *h);
    return true;
}

uint64_t texres__cover_digest(const texres_scene *scene, int t)
{
    uint64_t h = 0x636f766572ull; /* "cover" */
    uint64_t start = h;
    for_each_use(scene, t, digest_use, &h);
    return h == start ? 0 : h | 1;
}

typedef struct cover_raster {
    uint8_t *mask;
    int w, h;
    size_t work, budget; /* texel tests made, and the most allowed */
    bool whole;          /* the budget ran out (or UVs beyond any period) */
} cover_raster;

static inline size_t wrap64(int64_t i, int n)
{
    int64_t r = i % n;
    return (size_t)(r < 0 ? r + n : r);
}

/* Marks the texels triangle p (texel coordinates) overlaps: a texel's square
 * against each edge's half-plane, pushed out by the square's half-width
 * along the edge's normal (conservative rasterization); a degenerate
 * triangle marks its bounding box. */
static void raster_triangle(cover_raster *r, const double p[3][2])
{
    double lo[2], hi[2];
    for (int a = 0; a < 2; a++) {
        lo[a] = fmin(p[0][a], fmin(p[1][a], p[2][a]));
        hi[a] = fmax(p[0][a], fmax(p[1][a], p[2][a]));
        if (!isfinite(lo[a]) || !isfinite(hi[a]))
            return; /* no sample lands on a triangle without UVs */
        if (fabs(lo[a]) > 1e15 || fabs(hi[a]) > 1e15) {
            r->whole = true;
            return;
        }
    }
    int64_t x0 = (int64_t)floor(lo[0]), x1 = (int64_t)floor(hi[0]);
    int64_t y0 = (int64_t)floor(lo[1]), y1 = (int64_t)floor(hi[1]);
    double tests = ((double)(x1 - x0) + 1) *
                   ((double)(y1 - y0) + 1); /* a triangle over many periods: past the budget */
    if (tests > (double)(r->budget - r->work)) {
        r->whole = true;
        return;
    }
    r->work += (size_t)tests;
    double area = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
    double sg = area > 0 ? 1 : -1;
    double ex[3], ey[3], ec[3], push[3];
    for (int e = 0; e < 3; e++) {
        const double *a = p[e], *b = p[(e + 1) % 3];
        /* inside: sg * ((b - a) x (q - a)) >= 0 */
        ex[e] = -sg * (b[1] - a[1]);
        ey[e] = sg * (b[0] - a[0]);
        ec[e] = -(ex[e] * a[0] + ey[e] * a[1]);
        push[e] = 0.5 * (fabs(ex[e]) + fabs(ey[e]));
    }
    bool flat = !(fabs(area) > 1e-12);
    for (int64_t y = y0; y <= y1; y++) {
        uint8_t *row = r->mask + wrap64(y, r->h) * (size_t)r->w;
        double cy = (double)y + 0.5;
        for (int64_t x = x0; x <= x1; x++) {
            double cx = (double)x + 0.5;
            bool in = flat;
            if (!in) {
                in = true;
                for (int e = 0; e < 3 && in; e++)
                    in = ex[e] * cx + ey[e] * cy + ec[e] + push[e] >= 0;
            }
            if (in)
                row[wrap64(x, r->w)] = 1;
        }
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

texres_result texres__cover_make(texres_context *ctx, const texres_scene *scene, int t, int w, int h, uint8_t **out)
{
    *out = NULL;
    if (w <= 0 || h <= 0 || !texres__cover_digest(scene, t))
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
