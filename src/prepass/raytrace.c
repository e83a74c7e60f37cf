/* The ray-traced pre-pass on Embree 3: one BLAS per mesh, one instance per
 * scene instance; camera rays in tiles, ray differentials for a one-final-
 * pixel step transferred analytically to each hit's plane and carried
 * through mirrors and glass. Samples go straight to the estimate's sink;
 * which samples are made does not depend on the thread count. */
#include "differentials.h"
#include "prepass.h"
#include "rtscene.h"

#include <math.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

typedef struct rt_state {
    texres_scene *scene;
    texres__rt_scene rt;
    texres__alpha_map *alpha; /* per texture, for MASK materials; made by the first run */
    int alpha_side;           /* the pre-pass side the masks were reduced for */
    struct rt_filter *filters; /* per mesh: what the alpha-mask filter needs */
} rt_state;

typedef struct rt_filter {
    const rt_state *st;
    const texres__mesh *mesh;
    const texres__material *material;
} rt_filter;

static bool masked_out(const rt_state *st, const texres__mesh *m, const texres__material *mat, const uint32_t *tri,
                       float bu, float bv);

/* Embree intersection filter of alphaMode MASK meshes: a hit where the base
 * colour alpha is under the cutoff is no hit, and traversal goes on. */
static void mask_filter(const struct RTCFilterFunctionNArguments *args)
{
    const rt_filter *f = args->geometryUserPtr;
    for (unsigned i = 0; i < args->N; i++) {
        if (args->valid[i] != -1)
            continue;
        /* RTCHitN is a structure of arrays of N: Ng_x, Ng_y, Ng_z, u, v,
         * primID, ... (its accessors are C++ only) */
        const float *h = (const float *)args->hit;
        const unsigned *hu = (const unsigned *)args->hit;
        unsigned prim = hu[5 * args->N + i];
        const uint32_t *tri = f->mesh->indices + 3 * (size_t)prim;
        if (masked_out(f->st, f->mesh, f->material, tri, h[3 * args->N + i], h[4 * args->N + i]))
            args->valid[i] = 0;
    }
}

static void rt_release(void *state)
{
    rt_state *st = state;
    if (!st)
        return;
    texres_context *ctx = st->scene->ctx;
    texres__rt_scene_release(ctx, &st->rt);
    texres__free(ctx, st->filters);
    texres__alpha_maps_release(st->scene, st->alpha);
    texres__free(ctx, st);
}

/* Meshes of alphaMode MASK skip their cut-outs inside the traversal: no ray
 * restarts. */
static void prepare_mesh(void *user, RTCGeometry g, size_t mesh)
{
    rt_state *st = user;
    const texres__mesh *m = &st->scene->meshes[mesh];
    if (m->material < 0 || st->scene->materials[m->material].desc.alpha_mode != TEXRES_ALPHA_MASK)
        return;
    st->filters[mesh] = (rt_filter){.st = st, .mesh = m, .material = &st->scene->materials[m->material]};
    rtcSetGeometryUserData(g, &st->filters[mesh]);
    rtcSetGeometryIntersectFilterFunction(g, mask_filter);
}

/* A pre-pass traces a few rays per triangle, so the BVH build is a large part
 * of its cost: Embree's LOW quality (a Morton build) builds several times
 * faster than its default SAH build and traces these rays nearly as fast,
 * and a compact BVH (indices, not vertex copies: Showroom 31 -> ~18 MB)
 * saves more in page faults than it costs in traversal (bench/README.md). */
#ifndef TEXRES__PREPASS_BUILD_QUALITY
#define TEXRES__PREPASS_BUILD_QUALITY RTC_BUILD_QUALITY_LOW
#endif

static texres_result rt_create(texres_scene *scene, void **out_state)
{
    texres_context *ctx = scene->ctx;
    rt_state *st = texres__calloc(ctx, 1, sizeof *st);
    if (!st)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "raytrace: out of memory");
    st->scene = scene;
    texres_result r = TEXRES_OK;
    if (!(st->filters = texres__calloc(ctx, scene->mesh_count + 1, sizeof *st->filters)))
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "raytrace: out of memory");
    if (r == TEXRES_OK)
        r = texres__rt_scene_build(scene, "raytrace", TEXRES__PREPASS_BUILD_QUALITY, RTC_SCENE_FLAG_COMPACT,
                                   prepare_mesh, st, &st->rt);
    if (r != TEXRES_OK) {
        rt_release(st);
        return r;
    }
    *out_state = st;
    return TEXRES_OK;
}

enum { MAX_TILE_RAYS = 32 * 32 }; /* ~80 KiB of rays on a worker's stack */

/* Largest magnification a specular path may show (see shade_hit). */
#define TEXRES__MAX_MAGNIFICATION 8.0f

typedef struct rt_tile {
    texres__prepass_stats stats;
} rt_tile;

/* What a hit on a mesh asks for, from its material: decided once per run,
 * not per hit. */
enum {
    RT_HIT_RECORD = 1,   /* textured: a sample */
    RT_HIT_PASS = 2,     /* seen through (BLEND, thin glass): the ray goes on */
    RT_HIT_THIN = 4,     /* thin glass: passing makes the path specular */
    RT_HIT_SPECULAR = 8, /* a mirror or thick glass, not seen through: a bounce */
    RT_HIT_THICK = 16,   /* thick glass: refracted */
};

typedef struct rt_mesh_info {
    uint8_t what;    /* RT_*; 0: an opaque, untextured stop */
    uint8_t uv_sets; /* the UV sets its material's slots use that the mesh has */
    float ior;
} rt_mesh_info;

typedef struct rt_job {
    rt_state *st;
    float pixel_angle;            /* one final pixel, in radians, at the image centre (pinhole) */
    float pixel_width;            /* one final pixel on the image plane (orthographic) */
    const texres__view_setup *view;
    const texres__prepass_options *opts;
    const texres__sample_sink *sink;
    int tiles_x, tiles_y;
    rt_tile *tiles;
    const struct rt_mesh_info *mesh_info; /* per mesh */
    const float *normal_columns;          /* per instance: its normal matrix's columns, 4 floats each (the 4th 0) */
    atomic_int failed;
} rt_job;

/* The state a ray carries besides Embree's origin and direction: its
 * differentials (offsets of the origin and the direction for one final
 * pixel in x and y) and how it got here. */
typedef struct rt_path {
    uint32_t pixel;
    uint8_t layer;                /* surfaces passed so far */
    uint8_t depth;                /* specular bounces so far */
    uint8_t specular;             /* came through a mirror or glass */
    float length;                 /* distance travelled before this ray's origin */
    texres__v3 dorg[2], ddir[2];
} rt_path;

typedef enum rt_next {
    RT_STOP = 0,
    RT_PASS,                      /* go on along the same ray */
    RT_BOUNCE,                    /* a new ray from the hit (reflection/refraction) */
} rt_next;

/* Whether the base colour alpha at the hit is under the material's cutoff. */
static bool masked_out(const rt_state *st, const texres__mesh *m, const texres__material *mat, const uint32_t *tri,
                       float bu, float bv)
{
    float alpha = mat->desc.base_color[3];
    for (int i = 0; i < mat->desc.slot_count; i++) {
        const texres_texture_slot *sl = &mat->desc.slots[i];
        if (sl->kind != TEXRES_KIND_BASE_COLOR || sl->texture < 0 || !m->uvs[sl->uv_set])
            continue;
        const float *T = m->uvs[sl->uv_set];
        float w0 = 1 - bu - bv;
        float u = w0 * T[tri[0] * 2] + bu * T[tri[1] * 2] + bv * T[tri[2] * 2];
        float v = w0 * T[tri[0] * 2 + 1] + bu * T[tri[1] * 2 + 1] + bv * T[tri[2] * 2 + 1];
        const float *L = mat->slot_linear[i];
        float tu = sl->offset[0] + L[0] * u + L[1] * v, tv = sl->offset[1] + L[2] * u + L[3] * v;
        alpha *= texres__alpha_at(&st->alpha[sl->texture], tu, tv);
        break;
    }
    return alpha < mat->desc.alpha_cutoff;
}

/* Hits are shaded in runs of RT_BATCH rays: first the differentials of
 * every hit of the run that needs them, four at a time in structure-of-
 * arrays form (differentials.h's texres__transfer4, texres__plane_deltas4:
 * the scalar functions' bits), then each hit in ray order. */
enum { RT_BATCH = 64 };

typedef struct rt_batch {
    /* in: the triangle's edges in world space, the ray, its offsets */
    float e1[3][RT_BATCH], e2[3][RT_BATCH], d[3][RT_BATCH], t[RT_BATCH];
    float dorg[2][3][RT_BATCH], ddir[2][3][RT_BATCH];
    /* out: the geometric normal (unnormalized), the offsets' hits minus the
     * hit (dp), barycentric steps (ab) and whether they are valid */
    float ng[3][RT_BATCH], dp[2][3][RT_BATCH], ab[4][RT_BATCH];
    int32_t ok[RT_BATCH];
    uint16_t ray[RT_BATCH];  /* the run's ray of each entry */
    uint8_t entry[RT_BATCH]; /* per ray of the run: its entry, or 0xff: none */
} rt_batch;

/* The bounces of a run of rays, shaded four at a time after the run
 * (batch_bounce): what shade_hit found for each, and where its new ray
 * goes. */
typedef struct rt_bounce {
    float d[3][RT_BATCH], dl[RT_BATCH], t[RT_BATCH], org[3][RT_BATCH]; /* the ray, |d| */
    float ng[3][RT_BATCH], ab[4][RT_BATCH], ddir[2][3][RT_BATCH];
    /* the interpolated shading normal N (unnormalized), |N| and the normals'
     * edges; with no normals N = ng, ne1 = ne2 = 0 and smooth = 0 */
    float N[3][RT_BATCH], nl[RT_BATCH], ne1[3][RT_BATCH], ne2[3][RT_BATCH];
    int32_t smooth[RT_BATCH], back[RT_BATCH], thick[RT_BATCH];
    float eta[RT_BATCH];
    uint16_t dst[RT_BATCH]; /* the new ray's place in the tile's rays */
    int count;
} rt_bounce;

/* Whether a hit needs its differentials: for its sample, or for a bounce. */
static inline bool wants_diff(rt_mesh_info mi, const rt_path *path, const texres__prepass_options *po)
{
    return (mi.what & RT_HIT_RECORD) || ((mi.what & RT_HIT_SPECULAR) && path->depth < po->specular_depth);
}

static inline texres__f4 load4(const float *a)
{
    texres__f4 v;
    memcpy(&v, a, sizeof v);
    return v;
}

static inline void store4(float *a, texres__f4 v) { memcpy(a, &v, sizeof v); }

static inline texres__v3x4 load3x4(float a[3][RT_BATCH], int j)
{
    return (texres__v3x4){load4(&a[0][j]), load4(&a[1][j]), load4(&a[2][j])};
}

static inline void store3x4(float a[3][RT_BATCH], int j, texres__v3x4 v)
{
    store4(&a[0][j], v.x), store4(&a[1][j], v.y), store4(&a[2][j], v.z);
}

static inline texres__v3 get3(float a[3][RT_BATCH], int j) { return texres__v3_make(a[0][j], a[1][j], a[2][j]); }

static inline void put3(float a[3][RT_BATCH], int j, texres__v3 v) { a[0][j] = v.x, a[1][j] = v.y, a[2][j] = v.z; }

/* The differentials of rays [r0, r1)'s hits that need them, into b. */
static void batch_diff(const rt_job *job, const struct RTCRayHit *rays, const rt_path *paths, unsigned r0, unsigned r1,
                       rt_batch *b)
{
    const rt_state *st = job->st;
    const texres_scene *scene = st->scene;
    int nb = 0;
    for (unsigned i = r0; i < r1; i++) {
        const struct RTCRayHit *rh = &rays[i];
        b->entry[i - r0] = 0xff;
        if (rh->hit.geomID == RTC_INVALID_GEOMETRY_ID)
            continue;
        const unsigned inst = rh->hit.instID[0];
        const uint32_t mesh = scene->instances[inst].mesh;
        if (!wants_diff(job->mesh_info[mesh], &paths[i], job->opts))
            continue;
        const texres__mesh *m = &scene->meshes[mesh];
        const uint32_t *tri = m->indices + 3 * (size_t)rh->hit.primID;
        const float *xf = st->rt.transforms + 16 * (size_t)inst; /* where the view placed it */
        /* texres__m4_point's sums, the matrix's columns in the lanes */
        texres__f4 c0 = load4(xf), c1 = load4(xf + 4), c2 = load4(xf + 8), c3 = load4(xf + 12);
        texres__f4 p[3];
        for (int v = 0; v < 3; v++) {
            const float *a = m->positions + 3 * (size_t)tri[v];
            p[v] = c0 * a[0] + c1 * a[1] + c2 * a[2] + c3;
        }
        texres__f4 e1 = p[1] - p[0], e2 = p[2] - p[0];
        for (int c = 0; c < 3; c++)
            b->e1[c][nb] = e1[c], b->e2[c][nb] = e2[c];
        put3(b->d, nb, texres__v3_make(rh->ray.dir_x, rh->ray.dir_y, rh->ray.dir_z));
        b->t[nb] = rh->ray.tfar;
        for (int k = 0; k < 2; k++) {
            put3(b->dorg[k], nb, paths[i].dorg[k]);
            put3(b->ddir[k], nb, paths[i].ddir[k]);
        }
        b->ray[nb] = (uint16_t)i;
        b->entry[i - r0] = (uint8_t)nb++;
    }
    if (!nb)
        return;
    for (int j = nb; j % 4; j++) { /* the last vector's spare lanes: zeros, whatever they give is unused */
        texres__v3 z = texres__v3_make(0, 0, 0);
        put3(b->e1, j, z), put3(b->e2, j, z), put3(b->d, j, z);
        b->t[j] = 0;
        for (int k = 0; k < 2; k++)
            put3(b->dorg[k], j, z), put3(b->ddir[k], j, z);
    }
    for (int j = 0; j < nb; j += 4) {
        texres__v3x4 ng, dp[2];
        texres__v3x4 dorg[2] = {load3x4(b->dorg[0], j), load3x4(b->dorg[1], j)};
        texres__v3x4 ddir[2] = {load3x4(b->ddir[0], j), load3x4(b->ddir[1], j)};
        texres__i4 ok = texres__transfer_pair4(load3x4(b->e1, j), load3x4(b->e2, j), load3x4(b->d, j), load4(&b->t[j]),
                                               dorg, ddir, &ng, dp);
        store3x4(b->ng, j, ng);
        store3x4(b->dp[0], j, dp[0]);
        store3x4(b->dp[1], j, dp[1]);
        memcpy(&b->ok[j], &ok, sizeof ok);
    }
    for (int j = 0; j < nb; j++) {
        const rt_path *path = &paths[b->ray[j]];
        if (!b->ok[j] || !path->specular)
            continue;
        /* First-order differentials collapse at caustics (focal points of
         * curved glass and mirrors), where they would ask for unbounded
         * resolution: a footprint may shrink at most TEXRES__MAX_MAGNIFICATION
         * times below a direct view at the same path length. */
        float dl = texres__v3_length(get3(b->d, j));
        float floor_len = (job->pixel_width + job->pixel_angle * (path->length + b->t[j] * dl)) /
                          TEXRES__MAX_MAGNIFICATION;
        for (int k = 0; k < 2; k++) {
            texres__v3 dp = get3(b->dp[k], j);
            float l = texres__v3_length(dp);
            if (l < floor_len && l > 0)
                put3(b->dp[k], j, texres__v3_scale(dp, floor_len / l));
        }
    }
    for (int j = 0; j < nb; j += 4) {
        texres__f4 ab[4];
        texres__i4 ok;
        memcpy(&ok, &b->ok[j], sizeof ok);
        ok &= texres__plane_deltas4(load3x4(b->e1, j), load3x4(b->e2, j), load3x4(b->dp[0], j), load3x4(b->dp[1], j),
                                    ab);
        for (int c = 0; c < 4; c++)
            store4(&b->ab[c][j], ab[c]);
        memcpy(&b->ok[j], &ok, sizeof ok);
    }
}

/* Triangle tri's vertex normals in the world (unnormalized): texres__m3_apply's
 * sums, instance inst's normal matrix's columns in the lanes. */
static inline void vertex_normals(const rt_job *job, const texres__mesh *m, const uint32_t *tri, unsigned inst,
                                  texres__f4 nv[3])
{
    const float *nc = job->normal_columns + 12 * (size_t)inst;
    texres__f4 c0 = load4(nc), c1 = load4(nc + 4), c2 = load4(nc + 8);
    for (int v = 0; v < 3; v++) {
        const float *a = m->normals + 3 * (size_t)tri[v];
        nv[v] = c0 * a[0] + c1 * a[1] + c2 * a[2];
    }
}

/* The sample's shading frame (texres__sample's p, n, wo): the shading
 * normal as batch_bounce starts from it, turned to the side of the ray. */
static void sample_frame(const rt_job *job, const struct RTCRayHit *rh, const texres__mesh *m, const uint32_t *tri,
                         unsigned inst, texres__v3 ng, texres__v3 d, float t, texres__sample *s)
{
    texres__v3 N = ng;
    if (m->normals) {
        texres__f4 nv[3];
        vertex_normals(job, m, tri, inst, nv);
        texres__f4 n4 = nv[0] + ((nv[1] - nv[0]) * rh->hit.u + (nv[2] - nv[0]) * rh->hit.v);
        N = texres__v3_make(n4[0], n4[1], n4[2]);
    }
    float nl = texres__v3_length(N), dl = texres__v3_length(d);
    if (!(nl > 0) || !(dl > 0))
        return;
    N = texres__v3_scale(N, (texres__v3_dot(N, d) > 0 ? -1 : 1) / nl);
    texres__v3 o = texres__v3_make(rh->ray.org_x, rh->ray.org_y, rh->ray.org_z),
               p = texres__v3_add(o, texres__v3_scale(d, t)), wo = texres__v3_scale(d, -1 / dl);
    s->p[0] = p.x, s->p[1] = p.y, s->p[2] = p.z;
    s->n[0] = N.x, s->n[1] = N.y, s->n[2] = N.z;
    s->wo[0] = wo.x, s->wo[1] = wo.y, s->wo[2] = wo.z;
    s->flags |= TEXRES__SAMPLE_SHADED;
}

/* Handles the hit at the front of rh: records a sample for a textured
 * surface, and decides whether and how the path goes on. j: its entry in
 * b (batch_diff), or 0xff when it needs no differentials. On RT_BOUNCE,
 * path is the new ray's but for its direction's differentials, and the
 * bounce is added to bb: batch_bounce makes the new ray's direction, origin
 * and differentials once it knows where it goes. false when out of
 * memory. */
static bool shade_hit(rt_job *job, int worker, struct RTCRayHit *rh, rt_path *path, rt_batch *b, int j, rt_bounce *bb,
                      rt_next *next)
{
    const rt_state *st = job->st;
    const texres_scene *scene = st->scene;
    const texres__prepass_options *po = job->opts;
    const unsigned inst = rh->hit.instID[0];
    const uint32_t mesh = scene->instances[inst].mesh;
    const rt_mesh_info mi = job->mesh_info[mesh];
    *next = RT_STOP;
    if (j == 0xff) {
        /* untextured, and seen through or a stop: no differentials needed */
        if ((mi.what & RT_HIT_PASS) && path->layer + 1 < po->max_layers) {
            path->layer++;
            path->specular |= (mi.what & RT_HIT_THIN) != 0;
            *next = RT_PASS;
        }
        return true;
    }
    bool specular = (mi.what & RT_HIT_SPECULAR) && path->depth < po->specular_depth;
    const texres__mesh *m = &scene->meshes[mesh];
    const uint32_t *tri = m->indices + 3 * (size_t)rh->hit.primID;
    texres__v3 ng = get3(b->ng, j);
    texres__v3 d = texres__v3_make(rh->ray.dir_x, rh->ray.dir_y, rh->ray.dir_z);
    float t = rh->ray.tfar;
    texres__v3 dp[2] = {get3(b->dp[0], j), get3(b->dp[1], j)};
    const float ab[4] = {b->ab[0][j], b->ab[1][j], b->ab[2][j], b->ab[3][j]};
    bool diff_ok = b->ok[j] != 0;

    if (mi.what & RT_HIT_RECORD) {
        texres__sample sample, *s = &sample;
        memset(s, 0, offsetof(texres__sample, p)); /* p, n, wo: sample_frame's */
        s->pixel = path->pixel;
        s->material = m->material;
        s->weight = job->view->weight;
        s->layer = path->layer;
        s->uv_at_mask = mi.uv_sets;
        if (path->specular)
            s->flags |= TEXRES__SAMPLE_SPECULAR;
        /* where on the texture: the content analysis weighs its tiles by this */
        float bu = rh->hit.u, bv = rh->hit.v, bw = 1 - bu - bv;
        for (unsigned sets = mi.uv_sets; sets; sets &= sets - 1) {
            int k = __builtin_ctz(sets);
            const float *T = m->uvs[k];
            const float *t0 = T + tri[0] * 2, *t1 = T + tri[1] * 2, *t2 = T + tri[2] * 2;
            for (int c = 0; c < 2; c++)
                s->uv[k][c] = bw * t0[c] + bu * t1[c] + bv * t2[c];
            if (diff_ok && texres__uv_jacobian(ab, t0, t1, t2, s->jac[k]))
                s->uv_mask |= (uint8_t)(1u << k);
        }
        if (diff_ok)
            s->flags |= TEXRES__SAMPLE_DIFF_OK;
        if (po->shade && m->material >= 0 && po->shade[m->material])
            sample_frame(job, rh, m, tri, inst, ng, d, t, s);
        if (!job->sink->emit(job->sink->user, worker, s))
            return false;
    }

    if (mi.what & RT_HIT_PASS) {
        /* Seen through: the same ray goes on. A thin-walled glass sheet bends
         * a ray in and out by the same angle, so it goes on straight too. */
        if (path->layer + 1 < po->max_layers) {
            path->layer++;
            path->specular |= (mi.what & RT_HIT_THIN) != 0;
            *next = RT_PASS;
        }
        return true;
    }
    if (!specular || !diff_ok)
        return true;

    /* Specular: a new ray from the hit, made by batch_bounce once the run is
     * shaded; here what it needs, and whether there is one. */
    int e = bb->count;
    if (m->normals) {
        texres__f4 nv[3];
        vertex_normals(job, m, tri, inst, nv);
        texres__f4 ne1 = nv[1] - nv[0], ne2 = nv[2] - nv[0];
        texres__f4 N = nv[0] + (ne1 * rh->hit.u + ne2 * rh->hit.v);
        float nl = sqrtf(N[0] * N[0] + N[1] * N[1] + N[2] * N[2]);
        if (!(nl > 0))
            return true;
        for (int c = 0; c < 3; c++)
            bb->N[c][e] = N[c], bb->ne1[c][e] = ne1[c], bb->ne2[c][e] = ne2[c];
        bb->nl[e] = nl;
        bb->smooth[e] = -1;
    } else {
        texres__v3 z = texres__v3_make(0, 0, 0);
        put3(bb->N, e, ng), put3(bb->ne1, e, z), put3(bb->ne2, e, z);
        bb->nl[e] = 1;
        bb->smooth[e] = 0;
    }
    bool back = texres__v3_dot(d, ng) > 0;
    bb->back[e] = back ? -1 : 0;
    bb->thick[e] = (mi.what & RT_HIT_THICK) ? -1 : 0;
    /* Entering through a front face, leaving through a back face. */
    bb->eta[e] = back ? mi.ior : 1.0f / mi.ior;
    float dl = texres__v3_length(d);
    put3(bb->d, e, d);
    bb->dl[e] = dl;
    bb->t[e] = t;
    put3(bb->org, e, texres__v3_make(rh->ray.org_x, rh->ray.org_y, rh->ray.org_z));
    put3(bb->ng, e, ng);
    for (int c = 0; c < 4; c++)
        bb->ab[c][e] = ab[c];
    put3(bb->ddir[0], e, path->ddir[0]);
    put3(bb->ddir[1], e, path->ddir[1]);
    bb->count++;
    path->dorg[0] = dp[0];
    path->dorg[1] = dp[1];
    path->length += t * dl;
    path->depth++;
    path->specular = 1;
    *next = RT_BOUNCE;
    return true;
}

/* fmaxf per lane: of a and b the larger, the other where one is a NaN */
static inline texres__f4 fmax4(texres__f4 a, texres__f4 b)
{
    texres__f4 r = texres__select4(b > a, b, a);
    return texres__select4(a != a, b, r);
}

static inline texres__f4 fabs4(texres__f4 a)
{
    return (texres__f4)((texres__i4)a & (texres__i4){0x7fffffff, 0x7fffffff, 0x7fffffff, 0x7fffffff});
}

/* The new rays of the bounces in bb (shade_hit's scalar arithmetic, four at
 * a time): the reflection or refraction of each with its differentials,
 * into rays[dst] and paths[dst]. */
static void batch_bounce(rt_bounce *bb, struct RTCRayHit *rays, rt_path *paths)
{
    int nb = bb->count;
    if (!nb)
        return;
    for (int j = nb; j % 4; j++) { /* spare lanes: copies of the first, unused */
        for (int c = 0; c < 3; c++) {
            bb->d[c][j] = bb->d[c][0], bb->org[c][j] = bb->org[c][0], bb->ng[c][j] = bb->ng[c][0];
            bb->N[c][j] = bb->N[c][0], bb->ne1[c][j] = bb->ne1[c][0], bb->ne2[c][j] = bb->ne2[c][0];
            bb->ddir[0][c][j] = bb->ddir[0][c][0], bb->ddir[1][c][j] = bb->ddir[1][c][0];
        }
        for (int c = 0; c < 4; c++)
            bb->ab[c][j] = bb->ab[c][0];
        bb->dl[j] = bb->dl[0], bb->t[j] = bb->t[0], bb->nl[j] = bb->nl[0], bb->eta[j] = bb->eta[0];
        bb->smooth[j] = bb->smooth[0], bb->back[j] = bb->back[0], bb->thick[j] = bb->thick[0];
    }
    for (int j = 0; j < nb; j += 4) {
        texres__v3x4 d = load3x4(bb->d, j), ng = load3x4(bb->ng, j);
        texres__f4 dl = load4(&bb->dl[j]), inv_dl = 1 / dl;
        texres__i4 smooth, back, thick;
        memcpy(&smooth, &bb->smooth[j], sizeof smooth);
        memcpy(&back, &bb->back[j], sizeof back);
        memcpy(&thick, &bb->thick[j], sizeof thick);
        /* Directions and their differentials are normalized first (the
         * camera's are not). */
        texres__v3x4 dn_dir = texres__scale3x4(d, inv_dl), ddn[2];
        for (int k = 0; k < 2; k++) {
            texres__v3x4 dd = load3x4(bb->ddir[k], j);
            ddn[k] = texres__scale3x4(texres__sub3x4(dd, texres__scale3x4(dn_dir, texres__dot4(dn_dir, dd))), inv_dl);
        }
        /* Shading normal and its derivatives from the barycentric steps. */
        texres__v3x4 ngu = texres__normalize3x4(ng);
        texres__f4 inv_nl = 1 / load4(&bb->nl[j]);
        texres__v3x4 n = texres__select3x4(smooth, texres__scale3x4(load3x4(bb->N, j), inv_nl), ngu), dnrm[2];
        texres__v3x4 ne1 = load3x4(bb->ne1, j), ne2 = load3x4(bb->ne2, j);
        texres__v3x4 zero = {{0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 0}};
        for (int k = 0; k < 2; k++) {
            texres__v3x4 dN = texres__add3x4(texres__scale3x4(ne1, load4(&bb->ab[2 * k][j])),
                                             texres__scale3x4(ne2, load4(&bb->ab[2 * k + 1][j])));
            dnrm[k] = texres__select3x4(
                smooth, texres__scale3x4(texres__sub3x4(dN, texres__scale3x4(n, texres__dot4(n, dN))), inv_nl), zero);
        }
        /* face the incoming ray */
        texres__f4 minus1 = {-1, -1, -1, -1};
        n = texres__select3x4(back, texres__scale3x4(n, minus1), n);
        for (int k = 0; k < 2; k++)
            dnrm[k] = texres__select3x4(back, texres__scale3x4(dnrm[k], minus1), dnrm[k]);
        /* shading normal turned away: treat as geometric */
        texres__i4 away = texres__dot4(dn_dir, n) >= 0;
        texres__v3x4 ngeo = texres__select3x4(back, texres__normalize3x4(texres__scale3x4(ng, minus1)), ngu);
        n = texres__select3x4(away, ngeo, n);

        texres__v3x4 rt, drt[2], rr, drr[2];
        texres__i4 refracted = thick & texres__refract4(dn_dir, ddn, n, dnrm, load4(&bb->eta[j]), &rt, drt);
        /* mirror, or total internal reflection */
        texres__reflect4(dn_dir, ddn, n, dnrm, &rr, drr);
        texres__v3x4 r = texres__select3x4(refracted, rt, rr);
        texres__v3x4 dr[2] = {texres__select3x4(refracted, drt[0], drr[0]),
                              texres__select3x4(refracted, drt[1], drr[1])};

        texres__v3x4 p = texres__add3x4(load3x4(bb->org, j), texres__scale3x4(d, load4(&bb->t[j])));
        /* Start the new ray just off the surface on its outgoing side. */
        texres__f4 side = texres__select4(texres__dot4(r, ngu) > 0, (texres__f4){1, 1, 1, 1}, minus1);
        texres__f4 scale = fmax4(fmax4(fabs4(p.x), fabs4(p.y)), fmax4(fabs4(p.z), (texres__f4){1, 1, 1, 1}));
        p = texres__add3x4(p, texres__scale3x4(ngu, side * 1e-4f * scale));
        for (int l = 0; l < 4 && j + l < nb; l++) {
            struct RTCRayHit *rh = &rays[bb->dst[j + l]];
            rt_path *path = &paths[bb->dst[j + l]];
            rh->ray.org_x = p.x[l], rh->ray.org_y = p.y[l], rh->ray.org_z = p.z[l];
            rh->ray.dir_x = r.x[l], rh->ray.dir_y = r.y[l], rh->ray.dir_z = r.z[l];
            rh->ray.tnear = 0;
            for (int k = 0; k < 2; k++)
                path->ddir[k] = texres__v3_make(dr[k].x[l], dr[k].y[l], dr[k].z[l]);
        }
    }
    bb->count = 0;
}

static void init_ray(struct RTCRayHit *rh, texres__v3 o, texres__v3 d)
{
    memset(rh, 0, sizeof *rh);
    rh->ray.org_x = o.x;
    rh->ray.org_y = o.y;
    rh->ray.org_z = o.z;
    rh->ray.dir_x = d.x;
    rh->ray.dir_y = d.y;
    rh->ray.dir_z = d.z;
    rh->ray.tnear = 0;
    rh->ray.tfar = INFINITY;
    rh->ray.mask = 0xFFFFFFFFu;
    rh->hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh->hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

static void trace_tile(void *user, int index, int worker)
{
    rt_job *job = user;
    if (atomic_load(&job->failed))
        return;
    const texres__view_setup *v = job->view;
    rt_tile *tile = &job->tiles[index];
    int ts = job->opts->tile_size;
    int x0 = (index % job->tiles_x) * ts, y0 = (index / job->tiles_x) * ts;
    int x1 = x0 + ts < v->prepass_width ? x0 + ts : v->prepass_width;
    int y1 = y0 + ts < v->prepass_height ? y0 + ts : v->prepass_height;
    struct RTCRayHit rays[MAX_TILE_RAYS];
    rt_path paths[MAX_TILE_RAYS];
    rt_batch batch;
    rt_bounce bounce;
    bounce.count = 0;
    double sx = (double)v->render_width / v->prepass_width, sy = (double)v->render_height / v->prepass_height;
    unsigned n = 0;
    for (int y = y0; y < y1; y++)
        for (int x = x0; x < x1; x++) {
            /* the pre-pass pixel's centre, in final-render pixels */
            float fx = (float)((x + 0.5) * sx), fy = (float)((y + 0.5) * sy);
            texres__v3 d = texres__v3_add(v->dir00, texres__v3_add(texres__v3_scale(v->dx, fx), texres__v3_scale(v->dy, fy)));
            texres__v3 o = texres__v3_add(v->eye, texres__v3_add(texres__v3_scale(v->odx, fx), texres__v3_scale(v->ody, fy)));
            init_ray(&rays[n], o, d);
            rt_path *p = &paths[n];
            memset(p, 0, sizeof *p);
            p->pixel = (uint32_t)y * (uint32_t)v->prepass_width + (uint32_t)x;
            /* offset rays one final pixel away: a pinhole's share the origin
             * and turn (dx, dy), an orthographic camera's are parallel and
             * shifted on the image plane (odx, ody) */
            p->dorg[0] = v->odx;
            p->dorg[1] = v->ody;
            p->ddir[0] = v->dx;
            p->ddir[1] = v->dy;
            n++;
        }
    tile->stats.primary_rays += n;
    struct RTCIntersectContext ictx;
    int max_rounds = job->opts->max_layers + job->opts->specular_depth;
    for (int round = 0; n > 0 && round < max_rounds; round++) {
        rtcInitIntersectContext(&ictx);
        ictx.flags = round == 0 ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
        if (job->opts->ray_log)
            job->opts->ray_log(job->opts->ray_log_user, worker, round, rays, n);
        rtcIntersect1M(job->st->rt.top, &ictx, rays, n, sizeof(struct RTCRayHit));
        tile->stats.rays += n;
        unsigned kept = 0;
        for (unsigned i = 0; i < n; i++) {
            if (i % RT_BATCH == 0) {
                batch_bounce(&bounce, rays, paths); /* the last run's */
                batch_diff(job, rays, paths, i, i + RT_BATCH < n ? i + RT_BATCH : n, &batch);
            }
            struct RTCRayHit *rh = &rays[i];
            if (rh->hit.geomID == RTC_INVALID_GEOMETRY_ID)
                continue;
            tile->stats.hits++;
            rt_next next;
            float t = rh->ray.tfar;
            if (!shade_hit(job, worker, rh, &paths[i], &batch, batch.entry[i % RT_BATCH], &bounce, &next)) {
                atomic_store(&job->failed, 1);
                return;
            }
            if (next == RT_STOP)
                continue;
            if (next == RT_PASS) {
                rh->ray.tnear = t + 1e-5f * (t > 1 ? t : 1);
            } else {
                tile->stats.specular_rays++;
                bounce.dst[bounce.count - 1] = (uint16_t)kept;
            }
            rh->ray.tfar = INFINITY;
            rh->hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rh->hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
            if (kept != i) {
                rays[kept] = *rh;
                paths[kept] = paths[i];
            }
            kept++;
        }
        batch_bounce(&bounce, rays, paths);
        n = kept;
    }
}

static void mesh_info(const texres_scene *scene, const texres__prepass_options *po, rt_mesh_info *out)
{
    for (size_t i = 0; i < scene->mesh_count; i++) {
        const texres__mesh *m = &scene->meshes[i];
        rt_mesh_info *mi = &out[i];
        if (m->material < 0)
            continue; /* the default material: untextured, opaque */
        const texres__material *mat = &scene->materials[m->material];
        const texres_material_desc *md = &mat->desc;
        bool thick = md->transmission > 0 && md->thickness > 0;
        bool thin_glass = md->transmission > 0 && !thick;
        bool mirror = !(md->transmission > 0) && md->metallic >= 0.9f && md->roughness < po->glossy_roughness;
        bool pass = md->alpha_mode == TEXRES_ALPHA_BLEND || thin_glass;
        mi->what = (uint8_t)((mat->uv_set_mask ? RT_HIT_RECORD : 0) | (pass ? RT_HIT_PASS : 0) |
                             (thin_glass ? RT_HIT_THIN : 0) | (!pass && (thick || mirror) ? RT_HIT_SPECULAR : 0) |
                             (thick ? RT_HIT_THICK : 0));
        for (int k = 0; k < TEXRES_MAX_UV_SETS; k++)
            if ((mat->uv_set_mask & (1u << k)) && m->uvs[k])
                mi->uv_sets |= (uint8_t)(1u << k);
        mi->ior = md->ior;
    }
}

/* Alpha masks are reduced to what the pre-pass can resolve, which takes
 * the view (texres__alpha_maps_ensure). */
static texres_result ensure_masks(rt_state *st, int side, const char *cache_dir, texres__prepass_stats *stats)
{
    int counts[2] = {0, 0};
    texres_result r = texres__alpha_maps_ensure(st->scene, side, cache_dir, &st->alpha, &st->alpha_side, counts);
    stats->masks_decoded += counts[0];
    stats->masks_cached += counts[1];
    return r;
}

static texres_result rt_run(void *state, const texres__view_setup *view, const texres__prepass_options *opts,
                            const texres__sample_sink *sink, texres__prepass_stats *stats)
{
    rt_state *st = state;
    texres_context *ctx = st->scene->ctx;
    double t_masks = texres__now_ms();
    texres_result mr = ensure_masks(
        st, view->prepass_width > view->prepass_height ? view->prepass_width : view->prepass_height, opts->cache_dir,
        stats);
    if (mr != TEXRES_OK)
        return mr;
    stats->setup_ms += texres__now_ms() - t_masks;
    snprintf(stats->device, sizeof stats->device, "embree");
    int ts = opts->tile_size < 4 ? 4 : opts->tile_size > 32 ? 32 : opts->tile_size;
    texres__prepass_options o = *opts;
    o.tile_size = ts;
    rt_job job = {.st = st, .view = view, .opts = &o, .sink = sink, .pixel_angle = texres__v3_length(view->dx),
                  .pixel_width = texres__v3_length(view->odx)};
    rt_mesh_info *info = texres__calloc(ctx, st->scene->mesh_count + 1, sizeof *info);
    if (!info)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "raytrace: out of memory");
    mesh_info(st->scene, opts, info);
    job.mesh_info = info;
    size_t ni = st->rt.instance_count;
    float *cols = texres__calloc(ctx, 12 * ni + 1, sizeof *cols);
    if (!cols) {
        texres__free(ctx, info);
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "raytrace: out of memory");
    }
    for (size_t i = 0; i < ni; i++)
        for (int c = 0; c < 3; c++)
            for (int r = 0; r < 3; r++)
                cols[12 * i + 4 * c + r] = st->rt.normal_matrices[9 * i + 3 * r + c]; /* row-major */
    job.normal_columns = cols;
    job.tiles_x = (view->prepass_width + ts - 1) / ts;
    job.tiles_y = (view->prepass_height + ts - 1) / ts;
    int count = job.tiles_x * job.tiles_y;
    atomic_init(&job.failed, 0);
    job.tiles = texres__calloc(ctx, (size_t)count, sizeof *job.tiles);
    if (!job.tiles) {
        texres__free(ctx, info);
        texres__free(ctx, cols);
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "raytrace: out of memory");
    }
    int cancelled = texres__parallel_for(ctx, count, trace_tile, &job, "prepass");
    texres_result r = TEXRES_OK;
    if (cancelled)
        r = texres__error(ctx, TEXRES_ERROR_CANCELLED, "prepass: cancelled");
    else if (atomic_load(&job.failed))
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "prepass: out of memory for samples");
    for (int i = 0; i < count; i++) {
        const rt_tile *t = &job.tiles[i];
        stats->primary_rays += t->stats.primary_rays;
        stats->rays += t->stats.rays;
        stats->hits += t->stats.hits;
        stats->specular_rays += t->stats.specular_rays;
    }
    texres__free(ctx, job.tiles);
    texres__free(ctx, info);
    texres__free(ctx, cols);
    return r;
}

static texres_result rt_pose(void *state, const float *transforms)
{
    rt_state *st = state;
    return texres__rt_scene_pose(st->scene->ctx, &st->rt, st->scene, transforms);
}

const texres__prepass_backend texres__prepass_raytrace = {
    .name = "raytrace",
    .create = rt_create,
    .run = rt_run,
    .pose = rt_pose,
    .release = rt_release,
};
