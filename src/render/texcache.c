/* The renderer's texture cache: every texture a material uses, decoded once
 * at its own resolution into RGBA8 with a full mip pyramid, and filtered
 * lookups (nearest, trilinear, anisotropic) for a ray-differential
 * footprint. Read-only once built, so tiles share it without locks. */
#include "render.h"
#include "../texture/texture.h"
#include "../image/decode.h"
#include "../image/resize.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

int texres_render_reads_kind(texres_kind k)
{
    return k == TEXRES_KIND_BASE_COLOR || k == TEXRES_KIND_METALLIC_ROUGHNESS || k == TEXRES_KIND_NORMAL ||
           k == TEXRES_KIND_EMISSIVE || k == TEXRES_KIND_TRANSMISSION;
}

typedef struct load_job {
    texres_scene *scene;
    const texres_render_options *opts;
    bool *normal;                 /* used as a normal map */
    texres__texcache *cache;
    bool *wanted;
    texres_result *results;
    char (*errors)[256];
} load_job;

static float srgb_to_linear(float v)
{
    return v <= 0.04045f ? v / 12.92f : powf((v + 0.055f) / 1.055f, 2.4f);
}

/* RGBA8 level from decoded pixels of any layout. */
static bool to_rgba8(texres_context *ctx, const texres__pixels *px, texres__mip *out)
{
    out->texels = texres__pixels_to_rgba8(ctx, px);
    out->width = px->width;
    out->height = px->height;
    return out->texels != NULL;
}

/* The next level of the pyramid: *px halved (replaced by the half) with
 * the bake's own resize (texres__resize: Lanczos3, colour in linear light,
 * normals renormalized), as the bake's power-of-two cuts are made. So a
 * texture the bake cut to a quarter of its size is exactly the original's
 * level 2, the levels below it are the original's too, and the experiment
 * measures the cost of the chosen sizes, not a difference between two
 * downsampling filters. */
static bool make_level(texres_context *ctx, texres__pixels *px, const texres__resize_options *ro, const char *name,
                       texres__mip *out)
{
    int w = px->width >> 1, h = px->height >> 1;
    texres__pixels small = {0};
    if (texres__resize(ctx, px, w > 0 ? w : 1, h > 0 ? h : 1, ro, name, &small) != TEXRES_OK)
        return false;
    texres__pixels_free(ctx, px);
    *px = small;
    return to_rgba8(ctx, px, out);
}

static texres_result decode_one(texres_context *ctx, const texres__texture *t, texres__pixels *px)
{
    const uint8_t *data = NULL;
    size_t size = 0;
    uint8_t *owned = NULL;
    texres_result r = TEXRES_OK;
    if (t->desc.source == TEXRES_SOURCE_IMAGE)
        r = texres__texture_read(ctx, t, &data, &size, &owned);
    if (r == TEXRES_OK)
        r = texres__texture_pixels(ctx, t, data, size, px);
    texres__free(ctx, owned);
    return r;
}

static void load_texture(void *user, int index, int worker)
{
    (void)worker;
    load_job *job = user;
    if (!job->wanted[index])
        return;
    texres_context *ctx = job->scene->ctx;
    const texres__texture *t = &job->scene->textures[index];
    texres__rtex *rt = &job->cache->tex[index];
    texres__pixels px = {0};
    /* The context's message is shared between workers; keep a copy now. */
    texres_result r = decode_one(ctx, t, &px);
    if (r != TEXRES_OK) {
        job->results[index] = r;
        snprintf(job->errors[index], sizeof job->errors[index], "%s", t->name ? t->name : "texture");
        return;
    }
    const texres_render_options *o = job->opts;
    texres__resize_options ro = {.kind = rt->srgb           ? TEXRES__RESIZE_COLOR
                                         : job->normal[index] ? TEXRES__RESIZE_NORMAL
                                                              : TEXRES__RESIZE_DATA,
                                 .serial = 1};
    if (index < o->texture_size_count && o->texture_sizes[index][0] > 0 && o->texture_sizes[index][1] > 0 &&
        (o->texture_sizes[index][0] != px.width || o->texture_sizes[index][1] != px.height)) {
        texres__pixels small = {0};
        r = texres__resize(ctx, &px, o->texture_sizes[index][0], o->texture_sizes[index][1], &ro,
                           t->name ? t->name : "texture", &small);
        texres__pixels_free(ctx, &px);
        if (r != TEXRES_OK) {
            job->results[index] = r;
            snprintf(job->errors[index], sizeof job->errors[index], "%s", t->name ? t->name : "texture");
            return;
        }
        px = small;
    }
    bool ok = to_rgba8(ctx, &px, &rt->mip[0]);
    int levels = ok ? 1 : 0;
    while (ok && levels < TEXRES__MAX_MIPS && (rt->mip[levels - 1].width > 1 || rt->mip[levels - 1].height > 1)) {
        ok = make_level(ctx, &px, &ro, t->name ? t->name : "texture", &rt->mip[levels]);
        levels += ok;
    }
    texres__pixels_free(ctx, &px);
    if (!ok) {
        for (int l = 0; l < levels; l++)
            texres__free(ctx, rt->mip[l].texels);
        memset(rt->mip, 0, sizeof rt->mip);
        job->results[index] = TEXRES_ERROR_OUT_OF_MEMORY;
        return;
    }
    rt->levels = levels;
}

texres_result texres__texcache_create(texres_scene *scene, const texres_render_options *opts, texres__texcache *out)
{
    texres_context *ctx = scene->ctx;
    texres__texcache c = {.count = scene->texture_count};
    for (int i = 0; i < 256; i++)
        c.srgb_lut[i] = srgb_to_linear(i / 255.0f);
    c.tex = texres__calloc(ctx, c.count + 1, sizeof *c.tex);
    bool *wanted = texres__calloc(ctx, c.count + 1, sizeof *wanted);
    bool *normal = texres__calloc(ctx, c.count + 1, sizeof *normal);
    texres_result *results = texres__calloc(ctx, c.count + 1, sizeof *results);
    char(*errors)[256] = texres__calloc(ctx, c.count + 1, sizeof *errors);
    texres_result r = TEXRES_OK;
    if (!c.tex || !wanted || !normal || !results || !errors) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "render: out of memory for textures");
        goto done;
    }
    for (size_t m = 0; m < scene->material_count; m++) {
        const texres_material_desc *d = &scene->materials[m].desc;
        for (int s = 0; s < d->slot_count; s++) {
            const texres_texture_slot *sl = &d->slots[s];
            if (sl->texture < 0 || !texres_render_reads_kind(sl->kind))
                continue;
            wanted[sl->texture] = true;
            if (texres__kind_is_color(sl->kind))
                c.tex[sl->texture].srgb = true;
            if (sl->kind == TEXRES_KIND_NORMAL)
                normal[sl->texture] = true;
        }
    }
    /* the memory budget: every pyramid (RGBA8, 4/3 of its base) for the whole
     * render, in texture order, then the decodes as many side by side as fit */
    texres__budget_item *items = texres__calloc(ctx, c.count + 1, sizeof *items);
    if (!items) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "render: out of memory for textures");
        goto done;
    }
    int n_items = 0, workers = ctx->threads;
    for (size_t i = 0; i < c.count && r == TEXRES_OK; i++) {
        if (!wanted[i])
            continue;
        const texres__texture *t = &scene->textures[i];
        texres__texture_budget_item(t, &items[n_items]);
        int w = t->desc.width > 0 ? t->desc.width : 1, h = t->desc.height > 0 ? t->desc.height : 1;
        if (i < (size_t)opts->texture_size_count && opts->texture_sizes[i][0] > 0 && opts->texture_sizes[i][1] > 0)
            w = opts->texture_sizes[i][0], h = opts->texture_sizes[i][1];
        uint64_t pyramid = texres__pixel_bytes((uint64_t)w, (uint64_t)h, 4, 1) / 3 * 4 + 64;
        r = texres__budget_reserve(ctx, pyramid, items[n_items].file, "its %dx%d mip pyramid", w, h);
        if (r == TEXRES_OK)
            c.reserved += pyramid;
        n_items++;
    }
    uint64_t transient = 0;
    if (r == TEXRES_OK)
        r = texres__budget_reserve_items(ctx, items, n_items, &workers, &transient);
    texres__free(ctx, items);
    if (r != TEXRES_OK)
        goto done;
    load_job job = {.scene = scene, .opts = opts, .normal = normal, .cache = &c, .wanted = wanted,
                    .results = results, .errors = errors};
    texres__parallel_for_n(ctx, (int)c.count, workers, load_texture, &job, "textures");
    texres__budget_release(ctx, transient);
    for (size_t i = 0; i < c.count; i++) {
        if (results[i] == TEXRES_ERROR_OUT_OF_MEMORY) {
            r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "render: out of memory for texture %zu", i);
            goto done;
        }
        if (results[i] == TEXRES_ERROR_INVALID_DATA || results[i] == TEXRES_ERROR_LIMIT ||
            results[i] == TEXRES_ERROR_IO) {
            /* a broken, truncated or oversized image is an error, as in the
             * bake; the workers shared the context's message, so decode it
             * again alone for its own */
            texres__pixels px = {0};
            r = decode_one(ctx, &scene->textures[i], &px);
            texres__pixels_free(ctx, &px);
            if (r == TEXRES_OK)
                r = texres__error(ctx, results[i], "render: %s: cannot be decoded", errors[i]);
            goto done;
        }
        if (results[i] != TEXRES_OK) /* a format the renderer does not decode (WebP, KTX2) */
            texres__log(ctx, TEXRES_LOG_WARNING, "render: %s: cannot be decoded (%s); rendered without it",
                        errors[i], texres_result_string(results[i]));
        for (int l = 0; l < c.tex[i].levels; l++)
            c.bytes += (uint64_t)c.tex[i].mip[l].width * (uint64_t)c.tex[i].mip[l].height * 4;
    }
done:
    texres__free(ctx, wanted);
    texres__free(ctx, normal);
    texres__free(ctx, results);
    texres__free(ctx, errors);
    if (r != TEXRES_OK) {
        texres__texcache_release(ctx, &c);
        return r;
    }
    *out = c;
    return TEXRES_OK;
}

void texres__texcache_release(texres_context *ctx, texres__texcache *c)
{
    if (!c)
        return;
    texres__budget_release(ctx, c->reserved);
    c->reserved = 0;
    if (!c->tex)
        return;
    for (size_t i = 0; i < c->count; i++)
        for (int l = 0; l < c->tex[i].levels; l++)
            texres__free(ctx, c->tex[i].mip[l].texels);
    texres__free(ctx, c->tex);
    memset(c, 0, sizeof *c);
}

static inline int wrap(int i, int n)
{
    int r = i % n;
    return r < 0 ? r + n : r;
}

static void texel(const texres__texcache *c, const texres__rtex *t, const texres__mip *m, int x, int y, float out[4])
{
    const uint8_t *p = m->texels + ((size_t)wrap(y, m->height) * (size_t)m->width + (size_t)wrap(x, m->width)) * 4;
    if (t->srgb) {
        out[0] = c->srgb_lut[p[0]];
        out[1] = c->srgb_lut[p[1]];
        out[2] = c->srgb_lut[p[2]];
    } else {
        out[0] = p[0] * (1.0f / 255);
        out[1] = p[1] * (1.0f / 255);
        out[2] = p[2] * (1.0f / 255);
    }
    out[3] = p[3] * (1.0f / 255);
}

static void bilinear(const texres__texcache *c, const texres__rtex *t, int level, float u, float v, float out[4])
{
    const texres__mip *m = &t->mip[level];
    float x = u * (float)m->width - 0.5f, y = v * (float)m->height - 0.5f;
    float fx = floorf(x), fy = floorf(y);
    float ax = x - fx, ay = y - fy;
    int ix = (int)fmodf(fx, (float)m->width), iy = (int)fmodf(fy, (float)m->height);
    float a[4], b[4], d[4], e[4];
    texel(c, t, m, ix, iy, a);
    texel(c, t, m, ix + 1, iy, b);
    texel(c, t, m, ix, iy + 1, d);
    texel(c, t, m, ix + 1, iy + 1, e);
    for (int k = 0; k < 4; k++)
        out[k] = (a[k] * (1 - ax) + b[k] * ax) * (1 - ay) + (d[k] * (1 - ax) + e[k] * ax) * ay;
}

static void trilinear(const texres__texcache *c, const texres__rtex *t, float lod, float u, float v, float out[4])
{
    float maxl = (float)(t->levels - 1);
    lod = lod < 0 ? 0 : lod > maxl ? maxl : lod;
    int l0 = (int)lod;
    float f = lod - (float)l0;
    bilinear(c, t, l0, u, v, out);
    if (f > 0 && l0 + 1 < t->levels) {
        float o2[4];
        bilinear(c, t, l0 + 1, u, v, o2);
        for (int k = 0; k < 4; k++)
            out[k] = out[k] * (1 - f) + o2[k] * f;
    }
}

#define MAX_ANISO 16

void texres__tex_sample(const texres__texcache *c, int id, float u, float v, const float jac[4],
                        texres_render_filter filter, float out[4])
{
    const texres__rtex *t = (id >= 0 && (size_t)id < c->count) ? &c->tex[id] : NULL;
    if (!t || !t->levels || !isfinite(u) || !isfinite(v)) {
        out[0] = out[1] = out[2] = out[3] = 1;
        return;
    }
    /* keep coordinates small so float steps stay fine on tiled UVs */
    u -= floorf(u);
    v -= floorf(v);
    const texres__mip *m0 = &t->mip[0];
    if (filter == TEXRES_RENDER_FILTER_NEAREST) {
        int x = (int)(u * (float)m0->width), y = (int)(v * (float)m0->height);
        texel(c, t, m0, x, y, out);
        return;
    }
    /* footprint axes in level-0 texels */
    float W = (float)m0->width, H = (float)m0->height;
    float ax = jac[0] * W, ay = jac[2] * H; /* one step in x */
    float bx = jac[1] * W, by = jac[3] * H; /* one step in y */
    float la = sqrtf(ax * ax + ay * ay), lb = sqrtf(bx * bx + by * by);
    if (!isfinite(la) || !isfinite(lb)) {
        la = lb = 0;
    }
    float major = fmaxf(la, lb), minor = fminf(la, lb);
    if (filter == TEXRES_RENDER_FILTER_TRILINEAR || !(major > 0)) {
        trilinear(c, t, major > 0 ? log2f(major) : 0, u, v, out);
        return;
    }
    int n = minor > 0 ? (int)ceilf(major / minor - 1e-3f) : MAX_ANISO;
    n = n < 1 ? 1 : n > MAX_ANISO ? MAX_ANISO : n;
    float lod = log2f(major / (float)n);
    if (n == 1) {
        trilinear(c, t, lod, u, v, out);
        return;
    }
    /* taps spread over the major axis (in UV), the length of one footprint step */
    float du = la >= lb ? jac[0] : jac[1], dv = la >= lb ? jac[2] : jac[3];
    float acc[4] = {0, 0, 0, 0};
    for (int i = 0; i < n; i++) {
        float s = ((float)i + 0.5f) / (float)n - 0.5f, o[4];
        trilinear(c, t, lod, u + s * du, v + s * dv, o);
        for (int k = 0; k < 4; k++)
            acc[k] += o[k];
    }
    for (int k = 0; k < 4; k++)
        out[k] = acc[k] / (float)n;
}
