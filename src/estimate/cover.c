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

/* Marks the texels triangle p (texel coordinates) overlaps, row by row: the
 * x extent of the triangle within the row's band [y, y + 1] (its vertices
 * there and its edges' crossings of the band's two lines: the extent of a
 * convex slice) gives the row's texels exactly (conservative
 * rasterization); a degenerate triangle marks the texels its segment
 * crosses. */
static void raster_triangle(cover_raster *r, const double p[3][2])
{
    double lo = fmin(p[0][1], fmin(p[1][1], p[2][1])), hi = fmax(p[0][1], fmax(p[1][1], p[2][1]));
    for (int k = 0; k < 3; k++)
        for (int a = 0; a < 2; a++) {
            if (!isfinite(p[k][a]))
                return; /* no sample lands on a triangle without UVs */
            if (fabs(p[k][a]) > 1e15) {
                r->whole = true;
                return;
            }
        }
    int64_t y0 = (int64_t)floor(lo), y1 = (int64_t)floor(hi);
    double rows = (double)(y1 - y0) + 1; /* a triangle over many periods: past the budget */
    if (rows * 2 > (double)(r->budget - r->work)) {
        r->whole = true;
        return;
    }
    for (int64_t y = y0; y <= y1; y++) {
        double b0 = (double)y, b1 = b0 + 1, xmin = INFINITY, xmax = -INFINITY;
        for (int e = 0; e < 3; e++) {
            const double *a = p[e], *b = p[(e + 1) % 3];
            if (a[1] >= b0 && a[1] <= b1)
                xmin = fmin(xmin, a[0]), xmax = fmax(xmax, a[0]);
            if (a[1] == b[1])
                continue;
            for (int side = 0; side < 2; side++) {
                double yb = side ? b1 : b0, t = (yb - a[1]) / (b[1] - a[1]);
                if (t >= 0 && t <= 1) {
                    double x = a[0] + t * (b[0] - a[0]);
                    xmin = fmin(xmin, x), xmax = fmax(xmax, x);
                }
            }
        }
        if (!(xmin <= xmax))
            continue;
        int64_t x0 = (int64_t)floor(xmin), x1 = (int64_t)floor(xmax);
        r->work += 1 + (size_t)(x1 - x0 < r->w ? x1 - x0 + 1 : r->w);
        mark_span(r->mask + wrap64(y, r->h) * (size_t)r->w, r->w, x0, x1);
    }
    if (r->work > r->budget)
        r->whole = true;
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
