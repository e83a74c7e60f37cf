/* The ray-traced pre-pass on Embree 3: one BLAS per mesh, one instance per
 * scene instance; camera rays in tiles, ray differentials for a one-final-
 * pixel step transferred analytically to each hit's plane. Samples are kept
 * per tile and joined in tile order, so the output does not depend on the
 * thread count. */
#include "prepass.h"

#include <embree3/rtcore.h>
#include <math.h>
#include <stdatomic.h>
#include <stdio.h>
#include <string.h>

typedef struct rt_state {
    texres_scene *scene;
    RTCDevice device;
    RTCScene top;
    RTCScene *mesh_scenes; /* NULL for meshes without triangles */
    size_t mesh_count;
} rt_state;

static void device_error(void *user, enum RTCError code, const char *str)
{
    texres_context *ctx = user;
    texres__log(ctx, TEXRES_LOG_ERROR, "embree: error %d: %s", (int)code, str ? str : "");
}

static void rt_release(void *state)
{
    rt_state *st = state;
    if (!st)
        return;
    texres_context *ctx = st->scene->ctx;
    if (st->top)
        rtcReleaseScene(st->top);
    for (size_t i = 0; i < st->mesh_count; i++)
        if (st->mesh_scenes[i])
            rtcReleaseScene(st->mesh_scenes[i]);
    texres__free(ctx, st->mesh_scenes);
    if (st->device)
        rtcReleaseDevice(st->device);
    texres__free(ctx, st);
}

static texres_result embree_failed(texres_context *ctx, RTCDevice device, const char *what)
{
    enum RTCError e = device ? rtcGetDeviceError(device) : rtcGetDeviceError(NULL);
    return texres__error(ctx, e == RTC_ERROR_OUT_OF_MEMORY ? TEXRES_ERROR_OUT_OF_MEMORY : TEXRES_ERROR_BACKEND,
                         "raytrace: embree failed to %s (error %d)", what, (int)e);
}

static texres_result rt_create(texres_scene *scene, void **out_state)
{
    texres_context *ctx = scene->ctx;
    rt_state *st = texres__calloc(ctx, 1, sizeof *st);
    if (!st)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "raytrace: out of memory");
    st->scene = scene;
    texres_result r = TEXRES_OK;
    char config[64];
    snprintf(config, sizeof config, "threads=%d", ctx->threads);
    st->device = rtcNewDevice(config);
    if (!st->device) {
        r = embree_failed(ctx, NULL, "create a device");
        goto fail;
    }
    rtcSetDeviceErrorFunction(st->device, device_error, ctx);
    st->mesh_count = scene->mesh_count;
    st->mesh_scenes = texres__calloc(ctx, st->mesh_count + 1, sizeof *st->mesh_scenes);
    if (!st->mesh_scenes) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "raytrace: out of memory");
        goto fail;
    }
    for (size_t i = 0; i < scene->mesh_count; i++) {
        texres__mesh *m = &scene->meshes[i];
        if (!m->triangle_count)
            continue;
        RTCScene s = rtcNewScene(st->device);
        RTCGeometry g = rtcNewGeometry(st->device, RTC_GEOMETRY_TYPE_TRIANGLE);
        if (!s || !g) {
            if (s)
                rtcReleaseScene(s);
            r = embree_failed(ctx, st->device, "create a mesh");
            goto fail;
        }
        /* The model's position arrays carry one float of padding, which
         * Embree's 16-byte vertex loads need. */
        rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, m->positions, 0,
                                   3 * sizeof(float), m->vertex_count);
        rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, m->indices, 0,
                                   3 * sizeof(uint32_t), m->triangle_count);
        rtcCommitGeometry(g);
        rtcAttachGeometryByID(s, g, 0);
        rtcReleaseGeometry(g);
        rtcCommitScene(s);
        st->mesh_scenes[i] = s;
    }
    st->top = rtcNewScene(st->device);
    if (!st->top) {
        r = embree_failed(ctx, st->device, "create the scene");
        goto fail;
    }
    for (size_t i = 0; i < scene->instance_count; i++) {
        texres__instance *in = &scene->instances[i];
        RTCScene ms = st->mesh_scenes[in->mesh];
        if (!ms)
            continue;
        RTCGeometry g = rtcNewGeometry(st->device, RTC_GEOMETRY_TYPE_INSTANCE);
        if (!g) {
            r = embree_failed(ctx, st->device, "create an instance");
            goto fail;
        }
        rtcSetGeometryInstancedScene(g, ms);
        rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR, in->transform);
        rtcCommitGeometry(g);
        rtcAttachGeometryByID(st->top, g, (unsigned)i);
        rtcReleaseGeometry(g);
    }
    rtcCommitScene(st->top);
    if (rtcGetDeviceError(st->device) != RTC_ERROR_NONE) {
        r = embree_failed(ctx, st->device, "build the BVH");
        goto fail;
    }
    *out_state = st;
    return TEXRES_OK;
fail:
    rt_release(st);
    return r;
}

enum { MAX_TILE_RAYS = 32 * 32 }; /* ~80 KiB of rays on a worker's stack */

typedef struct rt_tile {
    texres__sample_block samples;
    texres__prepass_stats stats;
} rt_tile;

typedef struct rt_job {
    rt_state *st;
    const texres__view_setup *view;
    const texres__prepass_options *opts;
    int tiles_x, tiles_y;
    rt_tile *tiles;
    atomic_int failed;
} rt_job;

/* Records the hit of ray (o, d) at the front of rh as a sample. */
static bool record_hit(rt_job *job, texres__sample_block *out, const struct RTCRayHit *rh, uint32_t pixel, int layer)
{
    const texres_scene *scene = job->st->scene;
    const texres__view_setup *v = job->view;
    const texres__instance *in = &scene->instances[rh->hit.instID[0]];
    const texres__mesh *m = &scene->meshes[in->mesh];
    if (m->material < 0)
        return true;
    const texres__material *mat = &scene->materials[m->material];
    if (!mat->uv_set_mask)
        return true;
    /* a tile's first hit reserves one sample per pixel: most tiles need no more */
    size_t need = out->count + 1 < MAX_TILE_RAYS ? MAX_TILE_RAYS : out->count + 1;
    if (out->count + 1 > out->cap && !texres__grow(scene->ctx, (void **)&out->data, &out->cap, need, sizeof *out->data))
        return false;
    texres__sample *s = &out->data[out->count++];
    memset(s, 0, sizeof *s);
    s->pixel = pixel;
    s->material = m->material;
    s->weight = v->weight;
    s->layer = (uint8_t)layer;

    const uint32_t *tri = m->indices + 3 * (size_t)rh->hit.primID;
    const float *P = m->positions;
    texres__v3 p0 = texres__m4_point(in->transform, texres__v3_make(P[tri[0] * 3], P[tri[0] * 3 + 1], P[tri[0] * 3 + 2]));
    texres__v3 p1 = texres__m4_point(in->transform, texres__v3_make(P[tri[1] * 3], P[tri[1] * 3 + 1], P[tri[1] * 3 + 2]));
    texres__v3 p2 = texres__m4_point(in->transform, texres__v3_make(P[tri[2] * 3], P[tri[2] * 3 + 1], P[tri[2] * 3 + 2]));
    texres__v3 e1 = texres__v3_sub(p1, p0), e2 = texres__v3_sub(p2, p0);
    texres__v3 n = texres__v3_cross(e1, e2);
    texres__v3 d = texres__v3_make(rh->ray.dir_x, rh->ray.dir_y, rh->ray.dir_z);
    texres__v3 zero = texres__v3_make(0, 0, 0), dpdx, dpdy;
    float ab[4];
    /* Pinhole camera: the offset rays share the origin. */
    if (!texres__transfer(d, rh->ray.tfar, n, zero, v->dx, &dpdx) ||
        !texres__transfer(d, rh->ray.tfar, n, zero, v->dy, &dpdy) ||
        !texres__plane_deltas(p0, p1, p2, dpdx, dpdy, ab))
        return true; /* grazing or degenerate: seen, but no density */
    s->flags |= TEXRES__SAMPLE_DIFF_OK;
    for (int k = 0; k < TEXRES_MAX_UV_SETS; k++) {
        if (!(mat->uv_set_mask & (1u << k)) || !m->uvs[k])
            continue;
        const float *T = m->uvs[k];
        if (texres__uv_from_deltas(ab, T + tri[0] * 2, T + tri[1] * 2, T + tri[2] * 2, s->jac[k]))
            s->uv_mask |= (uint8_t)(1u << k);
    }
    return true;
}

static void trace_tile(void *user, int index, int worker)
{
    (void)worker;
    rt_job *job = user;
    if (atomic_load(&job->failed))
        return;
    const texres__view_setup *v = job->view;
    const texres_scene *scene = job->st->scene;
    rt_tile *tile = &job->tiles[index];
    int ts = job->opts->tile_size;
    int x0 = (index % job->tiles_x) * ts, y0 = (index / job->tiles_x) * ts;
    int x1 = x0 + ts < v->prepass_width ? x0 + ts : v->prepass_width;
    int y1 = y0 + ts < v->prepass_height ? y0 + ts : v->prepass_height;
    struct RTCRayHit rays[MAX_TILE_RAYS];
    uint32_t pixels[MAX_TILE_RAYS];
    double sx = (double)v->render_width / v->prepass_width, sy = (double)v->render_height / v->prepass_height;
    unsigned n = 0;
    for (int y = y0; y < y1; y++)
        for (int x = x0; x < x1; x++) {
            /* the pre-pass pixel's centre, in final-render pixels */
            float fx = (float)((x + 0.5) * sx), fy = (float)((y + 0.5) * sy);
            texres__v3 d = texres__v3_add(v->dir00, texres__v3_add(texres__v3_scale(v->dx, fx), texres__v3_scale(v->dy, fy)));
            struct RTCRayHit *rh = &rays[n];
            memset(rh, 0, sizeof *rh);
            rh->ray.org_x = v->eye.x;
            rh->ray.org_y = v->eye.y;
            rh->ray.org_z = v->eye.z;
            rh->ray.dir_x = d.x;
            rh->ray.dir_y = d.y;
            rh->ray.dir_z = d.z;
            rh->ray.tnear = 0;
            rh->ray.tfar = INFINITY;
            rh->ray.mask = 0xFFFFFFFFu;
            rh->hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rh->hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
            pixels[n] = (uint32_t)y * (uint32_t)v->prepass_width + (uint32_t)x;
            n++;
        }
    tile->stats.primary_rays += n;
    struct RTCIntersectContext ictx;
    for (int layer = 0; n > 0 && layer < job->opts->max_layers; layer++) {
        rtcInitIntersectContext(&ictx);
        ictx.flags = layer == 0 ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
        rtcIntersect1M(job->st->top, &ictx, rays, n, sizeof(struct RTCRayHit));
        tile->stats.rays += n;
        unsigned next = 0;
        for (unsigned i = 0; i < n; i++) {
            struct RTCRayHit *rh = &rays[i];
            if (rh->hit.geomID == RTC_INVALID_GEOMETRY_ID)
                continue;
            tile->stats.hits++;
            if (!record_hit(job, &tile->samples, rh, pixels[i], layer)) {
                atomic_store(&job->failed, 1);
                return;
            }
            /* A BLEND surface lets the ray go on to what lies behind it. */
            const texres__mesh *m = &scene->meshes[scene->instances[rh->hit.instID[0]].mesh];
            if (m->material < 0 || scene->materials[m->material].desc.alpha_mode != TEXRES_ALPHA_BLEND)
                continue;
            float t = rh->ray.tfar;
            struct RTCRayHit *cont = &rays[next];
            if (cont != rh)
                *cont = *rh;
            cont->ray.tnear = t + 1e-5f * (t > 1 ? t : 1);
            cont->ray.tfar = INFINITY;
            cont->hit.geomID = RTC_INVALID_GEOMETRY_ID;
            cont->hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
            pixels[next] = pixels[i];
            next++;
        }
        n = next;
    }
}

static texres_result rt_run(void *state, const texres__view_setup *view, const texres__prepass_options *opts,
                            texres__samples *out, texres__prepass_stats *stats)
{
    rt_state *st = state;
    texres_context *ctx = st->scene->ctx;
    int ts = opts->tile_size < 4 ? 4 : opts->tile_size > 32 ? 32 : opts->tile_size;
    texres__prepass_options o = *opts;
    o.tile_size = ts;
    rt_job job = {.st = st, .view = view, .opts = &o};
    job.tiles_x = (view->prepass_width + ts - 1) / ts;
    job.tiles_y = (view->prepass_height + ts - 1) / ts;
    int count = job.tiles_x * job.tiles_y;
    atomic_init(&job.failed, 0);
    job.tiles = texres__calloc(ctx, (size_t)count, sizeof *job.tiles);
    if (!job.tiles)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "raytrace: out of memory");
    int cancelled = texres__parallel_for(ctx, count, trace_tile, &job, "prepass");
    texres_result r = TEXRES_OK;
    if (cancelled)
        r = texres__error(ctx, TEXRES_ERROR_CANCELLED, "prepass: cancelled");
    else if (atomic_load(&job.failed))
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "prepass: out of memory for samples");
    size_t nonempty = 0;
    for (int i = 0; i < count; i++)
        nonempty += job.tiles[i].samples.count > 0;
    if (r == TEXRES_OK &&
        !texres__grow(ctx, (void **)&out->blocks, &out->cap, out->count + nonempty, sizeof *out->blocks))
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "prepass: out of memory for samples");
    for (int i = 0; i < count; i++) {
        rt_tile *t = &job.tiles[i];
        if (r == TEXRES_OK && t->samples.count) {
            out->blocks[out->count++] = t->samples; /* ownership moves, in tile order */
            out->total += t->samples.count;
        } else {
            texres__free(ctx, t->samples.data);
        }
        stats->primary_rays += t->stats.primary_rays;
        stats->rays += t->stats.rays;
        stats->hits += t->stats.hits;
    }
    texres__free(ctx, job.tiles);
    return r;
}

const texres__prepass_backend texres__prepass_raytrace = {
    .name = "raytrace",
    .create = rt_create,
    .run = rt_run,
    .release = rt_release,
};
