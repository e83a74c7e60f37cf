/* bench/embree_bare: texres's pre-pass against bare Embree on the same
 * scene, view and ray count, in one run, with the ratio.
 *
 *     embree_bare_bench SHARED_DIR [--runs N] [--only NAME] [--grid] [--apis] [--cli TEXRES] [--hash]
 *
 * Bare Embree: the meshes of the scene as texres loads them, one BLAS per
 * mesh and one instance per scene instance in a top-level BVH (what a
 * renderer builds; for a scene of single-use meshes it is one BVH), built
 * on the same device settings texres uses (threads = the context's), then
 * one rtcIntersect1 camera ray through the centre of every pre-pass pixel
 * in 32x32 tiles on the same thread pool, nothing else: no differentials,
 * no shading, no alpha, no continuation rays.
 *
 * Bare replay: the same bare BVH, built again, tracing exactly the rays
 * texres traced (logged from the backend's warm-up run: camera rays, then
 * each round's continuations through alpha cut-outs, BLEND layers, mirrors
 * and glass), batch by batch with the same rtcIntersect1M flags: the
 * issue's "same ray count", where the camera rays alone leave out the
 * specular paths that glass scenes are made of. Its ratio is texres's
 * pre-pass over bare build + replay: what texres adds to Embree's own work
 * on its own rays.
 *
 * texres: the raytrace backend alone (create + run into a sink that only
 * counts), to split its BVH build, alpha-mask decoding and tracing; and
 * texres_estimate_run with pre-pass scale 1 on the same view, cold (the
 * scene's kept alpha masks dropped first, as in a fresh process: they are
 * read from the default disk cache, filled by the warm-up) and warm (run
 * again on the same scene: masks kept, BVH built again). The backend alone
 * reads its masks from the same cache. The time
 * ratios are estimate pre-pass ms (set-up included) over bare build +
 * trace; the Mrays/s ratio is bare over the warm estimate's rays per
 * second of pre-pass less BVH build (the reduction is in it).
 *
 * Inputs: every shared glTF scene (Showroom included) with its default view
 * (camera 0, or the bounds framed), 960x540 and 1920x1080; with --grid also
 * StainedGlassLamp instanced n x n (n = 8, 16: 2.2 M and 9 M triangles),
 * seen close, at 960x540. Each configuration: one warm-up round, then N
 * rounds (default 7) of bare, backend and estimate interleaved so they share
 * the machine's noise; medians are printed, and the ratios of medians.
 *
 * With --apis: bare Embree's ray APIs against each other (rtcIntersect1 per
 * ray, rtcIntersect1M per tile as texres does, rtcIntersect16 per 4x4
 * pixels), trace only, 1920x1080, instead of the main table.
 *
 * With --hash: no timings; a hash of every sample the raytrace backend
 * makes (its fields bit for bit, summed over samples so the workers' order
 * does not count) per scene and view (the default view and a close one, at
 * both sizes), to check that a change to the pre-pass leaves its samples
 * exactly as they were.
 *
 * With --cli: `TEXRES estimate Showroom.gltf --width 1920 --height 1080
 * --quiet` (default settings), process start to exit, one warm-up (so the
 * file cache is warm) and then 4N runs, median, min and max. */
#include "texres/texres.h"

#include "../src/estimate/estimate.h"
#include "../src/prepass/prepass.h"

#include "bench.h"
#include "bench_scene.h"

#include <embree3/rtcore.h>
#include <math.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- bare Embree */

typedef struct bare {
    RTCDevice device;
    RTCScene top;
    RTCScene *blas;
    size_t count;
} bare;

static void bare_release(bare *b)
{
    if (b->top)
        rtcReleaseScene(b->top);
    for (size_t i = 0; b->blas && i < b->count; i++)
        if (b->blas[i])
            rtcReleaseScene(b->blas[i]);
    free(b->blas);
    if (b->device)
        rtcReleaseDevice(b->device);
    memset(b, 0, sizeof *b);
}

static int bare_build(texres_scene *scene, bare *b)
{
    char config[64];
    snprintf(config, sizeof config, "threads=%d", texres_context_threads(scene->ctx));
    memset(b, 0, sizeof *b);
    b->device = rtcNewDevice(config);
    b->count = scene->mesh_count;
    b->blas = calloc(b->count + 1, sizeof *b->blas);
    if (!b->device || !b->blas)
        return -1;
    for (size_t i = 0; i < scene->mesh_count; i++) {
        const texres__mesh *m = &scene->meshes[i];
        if (!m->triangle_count)
            continue;
        RTCScene s = rtcNewScene(b->device);
        RTCGeometry g = rtcNewGeometry(b->device, RTC_GEOMETRY_TYPE_TRIANGLE);
        rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, m->positions, 0,
                                   3 * sizeof(float), m->vertex_count);
        rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, m->indices, 0, 3 * sizeof(uint32_t),
                                   m->triangle_count);
        rtcCommitGeometry(g);
        rtcAttachGeometry(s, g);
        rtcReleaseGeometry(g);
        rtcCommitScene(s);
        b->blas[i] = s;
    }
    b->top = rtcNewScene(b->device);
    for (size_t i = 0; i < scene->instance_count; i++) {
        const texres__instance *in = &scene->instances[i];
        if (!b->blas[in->mesh])
            continue;
        RTCGeometry g = rtcNewGeometry(b->device, RTC_GEOMETRY_TYPE_INSTANCE);
        rtcSetGeometryInstancedScene(g, b->blas[in->mesh]);
        rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR, in->transform);
        rtcCommitGeometry(g);
        rtcAttachGeometry(b->top, g);
        rtcReleaseGeometry(g);
    }
    rtcCommitScene(b->top);
    return rtcGetDeviceError(b->device) == RTC_ERROR_NONE ? 0 : -1;
}

typedef struct bare_job {
    const bare *b;
    const texres__view_setup *v;
    int tiles_x;
    int api;                      /* 0: rtcIntersect1 per ray; 1: rtcIntersect1M per tile; 16: rtcIntersect16 */
    atomic_uint_fast64_t hits;
} bare_job;

static void camera_ray(const texres__view_setup *v, int x, int y, double sx, double sy, struct RTCRayHit *rh)
{
    float fx = (float)((x + 0.5) * sx), fy = (float)((y + 0.5) * sy);
    memset(rh, 0, sizeof *rh);
    rh->ray.org_x = v->eye.x, rh->ray.org_y = v->eye.y, rh->ray.org_z = v->eye.z;
    rh->ray.dir_x = v->dir00.x + fx * v->dx.x + fy * v->dy.x;
    rh->ray.dir_y = v->dir00.y + fx * v->dx.y + fy * v->dy.y;
    rh->ray.dir_z = v->dir00.z + fx * v->dx.z + fy * v->dy.z;
    rh->ray.tfar = INFINITY;
    rh->ray.mask = 0xFFFFFFFFu;
    rh->hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh->hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

/* The other ray APIs on the same tile: a stream of the tile's rays, or
 * packets of 16 (4x4 pixels). */
static uint64_t bare_tile_batched(const bare_job *job, int x0, int y0, int x1, int y1, double sx, double sy)
{
    const texres__view_setup *v = job->v;
    struct RTCIntersectContext ictx;
    rtcInitIntersectContext(&ictx);
    ictx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    uint64_t hits = 0;
    if (job->api == 1) {
        static _Thread_local struct RTCRayHit rays[32 * 32];
        unsigned n = 0;
        for (int y = y0; y < y1; y++)
            for (int x = x0; x < x1; x++)
                camera_ray(v, x, y, sx, sy, &rays[n++]);
        rtcIntersect1M(job->b->top, &ictx, rays, n, sizeof *rays);
        for (unsigned i = 0; i < n; i++)
            hits += rays[i].hit.geomID != RTC_INVALID_GEOMETRY_ID;
        return hits;
    }
    for (int py = y0; py < y1; py += 4)
        for (int px = x0; px < x1; px += 4) {
            struct RTCRayHit16 p;
            _Alignas(64) int valid[16]; /* Embree wants the mask aligned like the packet */
            for (int k = 0; k < 16; k++) {
                int x = px + (k & 3), y = py + (k >> 2);
                struct RTCRayHit rh;
                camera_ray(v, x < x1 ? x : x1 - 1, y < y1 ? y : y1 - 1, sx, sy, &rh);
                valid[k] = x < x1 && y < y1 ? -1 : 0;
                p.ray.org_x[k] = rh.ray.org_x, p.ray.org_y[k] = rh.ray.org_y, p.ray.org_z[k] = rh.ray.org_z;
                p.ray.dir_x[k] = rh.ray.dir_x, p.ray.dir_y[k] = rh.ray.dir_y, p.ray.dir_z[k] = rh.ray.dir_z;
                p.ray.tnear[k] = 0, p.ray.tfar[k] = INFINITY, p.ray.time[k] = 0;
                p.ray.mask[k] = 0xFFFFFFFFu, p.ray.id[k] = 0, p.ray.flags[k] = 0;
                p.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID, p.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
            }
            rtcIntersect16(valid, job->b->top, &ictx, &p);
            for (int k = 0; k < 16; k++)
                hits += valid[k] && p.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
        }
    return hits;
}

static void bare_tile(void *user, int index, int worker)
{
    (void)worker;
    bare_job *job = user;
    const texres__view_setup *v = job->v;
    int x0 = (index % job->tiles_x) * 32, y0 = (index / job->tiles_x) * 32;
    int x1 = x0 + 32 < v->prepass_width ? x0 + 32 : v->prepass_width;
    int y1 = y0 + 32 < v->prepass_height ? y0 + 32 : v->prepass_height;
    double sx = (double)v->render_width / v->prepass_width, sy = (double)v->render_height / v->prepass_height;
    if (job->api) {
        atomic_fetch_add(&job->hits, bare_tile_batched(job, x0, y0, x1, y1, sx, sy));
        return;
    }
    struct RTCIntersectContext ictx;
    rtcInitIntersectContext(&ictx);
    uint64_t hits = 0;
    for (int y = y0; y < y1; y++)
        for (int x = x0; x < x1; x++) {
            float fx = (float)((x + 0.5) * sx), fy = (float)((y + 0.5) * sy);
            struct RTCRayHit rh;
            memset(&rh, 0, sizeof rh);
            rh.ray.org_x = v->eye.x, rh.ray.org_y = v->eye.y, rh.ray.org_z = v->eye.z;
            rh.ray.dir_x = v->dir00.x + fx * v->dx.x + fy * v->dy.x;
            rh.ray.dir_y = v->dir00.y + fx * v->dx.y + fy * v->dy.y;
            rh.ray.dir_z = v->dir00.z + fx * v->dx.z + fy * v->dy.z;
            rh.ray.tfar = INFINITY;
            rh.ray.mask = 0xFFFFFFFFu;
            rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
            rtcIntersect1(job->b->top, &ictx, &rh);
            hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
        }
    atomic_fetch_add(&job->hits, hits);
}

typedef struct timing {
    double setup_ms, trace_ms, total_ms;
    double masks_ms;              /* of setup_ms: alpha masks (texres backend) */
    uint64_t rays, hits;
} timing;

static int bare_run(texres_scene *scene, const texres__view_setup *v, int api, timing *out)
{
    bare b;
    double t0 = bench_now_ms();
    int rc = bare_build(scene, &b);
    double t1 = bench_now_ms();
    bare_job job = {.b = &b, .v = v, .tiles_x = (v->prepass_width + 31) / 32, .api = api};
    atomic_init(&job.hits, 0);
    if (rc == 0)
        texres__parallel_for(scene->ctx, job.tiles_x * ((v->prepass_height + 31) / 32), bare_tile, &job, NULL);
    double t2 = bench_now_ms();
    bare_release(&b);
    *out = (timing){.setup_ms = t1 - t0, .trace_ms = t2 - t1, .total_ms = t2 - t0,
                    .rays = (uint64_t)v->prepass_width * (uint64_t)v->prepass_height, .hits = atomic_load(&job.hits)};
    return rc;
}

/* ---- bare Embree on texres's own rays: every batch the backend handed to
 * Embree (camera rays, then each round's continuations: alpha cut-outs,
 * BLEND layers, reflections and refractions), logged once, then traced
 * again on the bare BVH with the same flags, nothing else */

typedef struct ray_batch {
    size_t off;
    unsigned n;
    int round;
} ray_batch;

typedef struct ray_log {
    struct RTCRayHit *rays;
    size_t n, cap;
    ray_batch *batch;
    size_t batches, batch_cap;
} ray_log;

#define LOG_WORKERS 64

static void log_rays(void *user, int worker, int round, const void *rays, unsigned n)
{
    ray_log *l = &((ray_log *)user)[worker % LOG_WORKERS];
    if (l->n + n > l->cap) {
        size_t cap = (l->n + n) * 2;
        struct RTCRayHit *p = realloc(l->rays, cap * sizeof *p);
        if (!p)
            return; /* a short log: the replay says so (its ray count) */
        l->rays = p, l->cap = cap;
    }
    if (l->batches == l->batch_cap) {
        size_t cap = l->batch_cap ? l->batch_cap * 2 : 256;
        ray_batch *b = realloc(l->batch, cap * sizeof *b);
        if (!b)
            return;
        l->batch = b, l->batch_cap = cap;
    }
    memcpy(l->rays + l->n, rays, n * sizeof *l->rays);
    l->batch[l->batches++] = (ray_batch){.off = l->n, .n = n, .round = round};
    l->n += n;
}

static void log_free(ray_log *logs)
{
    for (int w = 0; w < LOG_WORKERS; w++) {
        free(logs[w].rays);
        free(logs[w].batch);
    }
    memset(logs, 0, LOG_WORKERS * sizeof *logs);
}

typedef struct replay_job {
    const bare *b;
    const ray_log *logs;
    const int *first;             /* per worker log, its first batch's index over all logs */
    atomic_uint_fast64_t hits;
} replay_job;

static void replay_batch(void *user, int index, int worker)
{
    (void)worker;
    replay_job *job = user;
    int w = 0;
    while (w + 1 < LOG_WORKERS && job->first[w + 1] <= index)
        w++;
    const ray_log *l = &job->logs[w];
    const ray_batch *bt = &l->batch[index - job->first[w]];
    static _Thread_local struct RTCRayHit rays[32 * 32];
    unsigned n = bt->n < 32 * 32 ? bt->n : 32 * 32;
    memcpy(rays, l->rays + bt->off, n * sizeof *rays);
    struct RTCIntersectContext ictx;
    rtcInitIntersectContext(&ictx);
    ictx.flags = bt->round == 0 ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
    rtcIntersect1M(job->b->top, &ictx, rays, n, sizeof *rays);
    uint64_t hits = 0;
    for (unsigned i = 0; i < n; i++)
        hits += rays[i].hit.geomID != RTC_INVALID_GEOMETRY_ID;
    atomic_fetch_add(&job->hits, hits);
}

static int replay_run(texres_scene *scene, const ray_log *logs, timing *out)
{
    int first[LOG_WORKERS], total = 0;
    uint64_t rays = 0;
    for (int w = 0; w < LOG_WORKERS; w++) {
        first[w] = total;
        total += (int)logs[w].batches;
        rays += logs[w].n;
    }
    bare b;
    double t0 = bench_now_ms();
    int rc = bare_build(scene, &b);
    double t1 = bench_now_ms();
    replay_job job = {.b = &b, .logs = logs, .first = first};
    atomic_init(&job.hits, 0);
    if (rc == 0)
        texres__parallel_for(scene->ctx, total, replay_batch, &job, NULL);
    double t2 = bench_now_ms();
    bare_release(&b);
    *out = (timing){.setup_ms = t1 - t0, .trace_ms = t2 - t1, .total_ms = t2 - t0, .rays = rays,
                    .hits = atomic_load(&job.hits)};
    return rc;
}

/* ---- texres: the raytrace backend alone, into a sink that only counts */

static bool count_sample(void *user, int worker, const texres__sample *s)
{
    (void)s;
    ((uint64_t *)user)[worker * 8]++; /* a cache line per worker */
    return true;
}

/* --hash: every sample the backend makes, hashed field by field (only the
 * fields its masks say are valid) and summed over samples, so the sum does
 * not depend on the order the workers emit them in. Two builds that make
 * the same samples, bit for bit, print the same sums. */
typedef struct sample_hash {
    uint64_t sum, count;
    uint64_t pad[6]; /* a cache line per worker */
} sample_hash;

static uint64_t hash_bytes(uint64_t h, const void *p, size_t n)
{
    const unsigned char *b = p;
    for (size_t i = 0; i < n; i++)
        h = (h ^ b[i]) * 0x100000001b3ull; /* FNV-1a */
    return h;
}

static bool hash_sample(void *user, int worker, const texres__sample *s)
{
    uint64_t h = 0xcbf29ce484222325ull;
    h = hash_bytes(h, &s->pixel, sizeof s->pixel);
    h = hash_bytes(h, &s->material, sizeof s->material);
    h = hash_bytes(h, &s->weight, sizeof s->weight);
    h = hash_bytes(h, &s->uv_mask, 1);
    h = hash_bytes(h, &s->uv_at_mask, 1);
    h = hash_bytes(h, &s->layer, 1);
    h = hash_bytes(h, &s->flags, 1);
    for (int k = 0; k < TEXRES_MAX_UV_SETS; k++) {
        if (s->uv_mask & (1u << k))
            h = hash_bytes(h, s->jac[k], sizeof s->jac[k]);
        if (s->uv_at_mask & (1u << k))
            h = hash_bytes(h, s->uv[k], sizeof s->uv[k]);
    }
    sample_hash *sh = &((sample_hash *)user)[worker];
    sh->sum += h ^ (h >> 29);
    sh->count++;
    return true;
}

/* The pre-pass options texres_estimate_run uses by default. */
static int default_prepass_options(texres_scene *scene, texres__prepass_options *out)
{
    texres_estimate_options eo = {.prepass_scale = 0.125f};
    texres_estimate *est;
    if (texres_estimate_run(scene, NULL, 0, &eo, &est) != TEXRES_OK)
        return -1;
    texres_estimate_stats es;
    texres_estimate_get_stats(est, &es);
    texres_estimate_release(est);
    static char cache[4096]; /* the default disk cache, as the estimate's masks use it */
    *out = (texres__prepass_options){.max_layers = es.options.max_layers,
                                     .tile_size = es.options.tile_size,
                                     .specular_depth = es.options.specular_depth,
                                     .mirror_roughness = es.options.mirror_roughness,
                                     .glossy_roughness = es.options.glossy_roughness,
                                     .cache_dir = texres__cache_folder(&es.options, cache, sizeof cache)};
    return 0;
}

static int backend_run(texres_scene *scene, const texres__view_setup *v, const texres__prepass_options *popts,
                       ray_log *logs, timing *out)
{
    const texres__prepass_backend *be = &texres__prepass_raytrace;
    uint64_t counts[64 * 8] = {0};
    texres__sample_sink sink = {.emit = count_sample, .user = counts};
    texres__prepass_options po = *popts;
    if (logs) {
        po.ray_log = log_rays;
        po.ray_log_user = logs;
    }
    texres__prepass_stats ps = {0};
    void *state = NULL;
    double t0 = bench_now_ms();
    texres_result r = be->create(scene, &state);
    double t1 = bench_now_ms();
    if (r == TEXRES_OK)
        r = be->run(state, v, &po, &sink, &ps);
    double t2 = bench_now_ms();
    be->release(state);
    *out = (timing){.setup_ms = t1 - t0 + ps.setup_ms, .trace_ms = t2 - t1 - ps.setup_ms, .total_ms = t2 - t0,
                    .masks_ms = ps.setup_ms, .rays = ps.rays, .hits = ps.hits};
    return r == TEXRES_OK ? 0 : -1;
}

/* --hash: the backend's samples of one view, hashed (hash_sample). */
static int hash_run(const char *name, texres_scene *scene, const texres_view *view)
{
    texres__view_setup vs;
    texres__prepass_options po;
    if (texres__view_resolve(scene, view, 1.0f, &vs) != TEXRES_OK || default_prepass_options(scene, &po) != 0)
        return -1;
    const texres__prepass_backend *be = &texres__prepass_raytrace;
    static sample_hash sums[64];
    memset(sums, 0, sizeof sums);
    texres__sample_sink sink = {.emit = hash_sample, .user = sums};
    texres__prepass_stats ps = {0};
    void *state = NULL;
    texres_result r = be->create(scene, &state);
    if (r == TEXRES_OK)
        r = be->run(state, &vs, &po, &sink, &ps);
    be->release(state);
    if (r != TEXRES_OK)
        return -1;
    uint64_t sum = 0, count = 0;
    for (int w = 0; w < 64; w++)
        sum += sums[w].sum, count += sums[w].count;
    printf("%s %dx%d samples %llu rays %llu hits %llu specular %llu hash %016llx\n", name, vs.prepass_width,
           vs.prepass_height, (unsigned long long)count, (unsigned long long)ps.rays, (unsigned long long)ps.hits,
           (unsigned long long)ps.specular_rays, (unsigned long long)sum);
    fflush(stdout);
    return 0;
}

static int estimate_run(texres_scene *scene, const texres_view *view, timing *out)
{
    texres_estimate_options o = {.prepass_scale = 1};
    texres_estimate *est;
    double t0 = bench_now_ms();
    if (texres_estimate_run(scene, view, 1, &o, &est) != TEXRES_OK)
        return -1;
    double t1 = bench_now_ms();
    texres_estimate_stats st;
    texres_estimate_get_stats(est, &st);
    texres_estimate_release(est);
    *out = (timing){.setup_ms = st.build_ms, .trace_ms = st.prepass_ms - st.build_ms, .total_ms = st.prepass_ms,
                    .rays = st.rays, .hits = st.hits};
    (void)t0, (void)t1;
    return 0;
}

/* ---- the command line, end to end */

/* ---- the table */

static double med(double *v, int n) { return bench_median(v, n); }

static int measure(const char *name, texres_scene *scene, const texres_view *view, int runs)
{
    texres__view_setup vs;
    texres__prepass_options po;
    if (texres__view_resolve(scene, view, 1.0f, &vs) != TEXRES_OK || default_prepass_options(scene, &po) != 0)
        return -1;
    enum { BS, BT, BTOT, BM, RTOT, XS, XM, XT, ECOLD, EWARM, EBUILD, NCOL };
    double col[NCOL][64];
    timing b = {0}, bm = {0}, rp = {0}, x = {0}, e = {0}, w = {0};
    static ray_log logs[LOG_WORKERS];
    int rc = 0;
    for (int r = -1; r < runs && rc == 0; r++) {
        /* cold: the scene's kept alpha masks dropped first, as in a fresh
         * process; the warm-up's backend run logs the rays to replay */
        texres__alpha_cache_clear(scene);
        if (bare_run(scene, &vs, 0, &b) != 0 || bare_run(scene, &vs, 1, &bm) != 0 ||
            backend_run(scene, &vs, &po, r < 0 ? logs : NULL, &x) != 0 || replay_run(scene, logs, &rp) != 0)
            rc = -1;
        if (rc != 0)
            break;
        texres__alpha_cache_clear(scene);
        if (estimate_run(scene, view, &e) != 0 || estimate_run(scene, view, &w) != 0)
            rc = -1;
        if (r < 0 || rc != 0)
            continue;
        col[BS][r] = b.setup_ms, col[BT][r] = b.trace_ms, col[BTOT][r] = b.total_ms, col[BM][r] = bm.trace_ms;
        col[RTOT][r] = rp.total_ms;
        col[XS][r] = x.setup_ms - x.masks_ms, col[XM][r] = x.masks_ms, col[XT][r] = x.trace_ms;
        col[ECOLD][r] = e.total_ms, col[EWARM][r] = w.total_ms, col[EBUILD][r] = w.setup_ms;
    }
    log_free(logs);
    if (rc != 0)
        return rc;
    double m[NCOL];
    for (int c = 0; c < NCOL; c++)
        m[c] = med(col[c], runs);
    texres_scene_stats ss;
    texres_scene_get_stats(scene, &ss);
    double bare_mrays = (double)b.rays / (m[BT] * 1e3), bare_m_mrays = (double)b.rays / (m[BM] * 1e3);
    /* the estimate's trace: a warm pre-pass less its BVH build (the masks
     * are kept), so the reduction into the estimate's sink is in it */
    double e_mrays = (double)e.rays / ((m[EWARM] - m[EBUILD]) * 1e3);
    printf("| %s | %dx%d | %llu | %llu / %llu | %.1f + %.1f = %.1f | %.1f + %.1f + %.1f | %.1f | %.1f | **%.2f** | "
           "**%.2f** | %.1f / %.1f / %.1f | **%.2f** | %.2f | %llu: %.1f | **%.2f** / **%.2f** |\n",
           name, vs.prepass_width, vs.prepass_height, (unsigned long long)ss.triangles, (unsigned long long)b.rays,
           (unsigned long long)e.rays, m[BS], m[BT], m[BTOT], m[XS], m[XM], m[XT], m[ECOLD], m[EWARM],
           m[ECOLD] / m[BTOT], m[EWARM] / m[BTOT], bare_mrays, bare_m_mrays, e_mrays, bare_mrays / e_mrays,
           bare_m_mrays / e_mrays, (unsigned long long)rp.rays, m[RTOT], m[ECOLD] / m[RTOT], m[EWARM] / m[RTOT]);
    fflush(stdout);
    return 0;
}

/* Bare Embree's ray APIs against each other on one scene and view: trace ms
 * (build excluded) for rtcIntersect1 per ray, rtcIntersect1M per 32x32 tile
 * (what texres uses) and rtcIntersect16 per 4x4 pixels. */
static int measure_apis(const char *name, texres_scene *scene, const texres_view *view, int runs)
{
    texres__view_setup vs;
    if (texres__view_resolve(scene, view, 1.0f, &vs) != TEXRES_OK)
        return -1;
    static const int apis[3] = {0, 1, 16};
    double t[3][64];
    uint64_t hits[3] = {0};
    for (int r = -1; r < runs; r++)
        for (int a = 0; a < 3; a++) {
            timing b;
            if (bare_run(scene, &vs, apis[a], &b) != 0)
                return -1;
            hits[a] = b.hits;
            if (r >= 0)
                t[a][r] = b.trace_ms;
        }
    double m[3];
    for (int a = 0; a < 3; a++)
        m[a] = med(t[a], runs);
    printf("| %s | %dx%d | %.1f | %.1f | %.1f | %s |\n", name, vs.prepass_width, vs.prepass_height, m[0], m[1], m[2],
           hits[0] == hits[1] && hits[1] == hits[2] ? "same" : "DIFFER");
    fflush(stdout);
    return 0;
}

/* Scene files[f] of shared, unless only names another: its name (the
 * folder) into name, the scene into *out; false when skipped or failed
 * (a failure is printed). */
static bool open_scene(texres_context *ctx, const char *shared, const char *file, const char *only, char name[256],
                       texres_scene **out)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/scenes/%s", shared, file);
    snprintf(name, 256, "%s", file);
    *strchr(name, '/') = 0;
    if (only && strcmp(only, name))
        return false;
    if (texres_scene_load(ctx, path, NULL, out) != TEXRES_OK) {
        fprintf(stderr, "texres: %s\n", texres_context_error(ctx));
        return false;
    }
    return true;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: embree_bare_bench SHARED_DIR [--runs N] [--only NAME] [--grid] [--apis] [--cli TEXRES] "
                        "[--hash]\n");
        return 2;
    }
    const char *shared = argv[1], *only = NULL, *cli = NULL;
    bool apis = false, hash = false;
    int runs = 7;
    bool grid = false;
    for (int i = 2; i < argc; i++) {
        if (!strcmp(argv[i], "--runs") && i + 1 < argc)
            runs = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--only") && i + 1 < argc)
            only = argv[++i];
        else if (!strcmp(argv[i], "--grid"))
            grid = true;
        else if (!strcmp(argv[i], "--cli") && i + 1 < argc)
            cli = argv[++i];
        else if (!strcmp(argv[i], "--apis"))
            apis = true;
        else if (!strcmp(argv[i], "--hash"))
            hash = true;
    }
    if (runs < 1 || runs > 64)
        runs = 7;
    static const char *const files[] = {
        "DamagedHelmet/glTF/DamagedHelmet.gltf",
        "FlightHelmet512/glTF/FlightHelmet.gltf",
        "StainedGlassLamp/glTF/StainedGlassLamp.gltf",
        "ToyCar/glTF/ToyCar.gltf",
        "GlassVaseFlowers/glTF/GlassVaseFlowers.gltf",
        "GlassHurricaneCandleHolder/glTF/GlassHurricaneCandleHolder.gltf",
        "GlassBrokenWindow/glTF/GlassBrokenWindow.gltf",
        "SheenChair/glTF/SheenChair.gltf",
        "Showroom/Showroom.gltf",
    };
    static const int sizes[2][2] = {{960, 540}, {1920, 1080}};
    texres_context *ctx;
    if (texres_context_create(NULL, &ctx) != TEXRES_OK)
        return 1;
    if (hash) {
        /* each scene's default view and, to reach the close-up paths, the
         * same scene from a third of the distance */
        for (size_t f = 0; f < sizeof files / sizeof *files; f++) {
            char name[256];
            texres_scene *scene;
            if (!open_scene(ctx, shared, files[f], only, name, &scene))
                continue;
            texres_scene_stats st;
            texres_scene_get_stats(scene, &st);
            for (int s = 0; s < 2; s++) {
                texres_view view = {.width = sizes[s][0], .height = sizes[s][1]};
                texres_view close = bench_close_view(st.bounds_min, st.bounds_max, sizes[s][0], sizes[s][1]);
                char cname[300];
                snprintf(cname, sizeof cname, "%s-close", name);
                if (hash_run(name, scene, &view) != 0 || hash_run(cname, scene, &close) != 0)
                    fprintf(stderr, "texres: %s: %s\n", name, texres_context_error(ctx));
            }
            texres_scene_release(scene);
        }
        texres_context_release(ctx);
        return 0;
    }
    printf("# bare Embree against the texres pre-pass: %d threads, pre-pass scale 1, median of %d runs after 1 "
           "warm-up\n\n",
           texres_context_threads(ctx), runs);
    printf("| scene | pre-pass | triangles | rays bare / texres | bare build + trace ms | texres BVH + masks + "
           "trace ms | texres pre-pass ms cold | warm | ratio cold | ratio warm | Mrays/s bare 1 / bare 1M / "
           "texres | Mrays/s ratio (bare 1) | (bare 1M) | texres's rays replayed: build + trace ms | ratio "
           "cold / warm (replay) |\n");
    printf("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (size_t f = 0; f < sizeof files / sizeof *files && !apis; f++) {
        char name[256];
        texres_scene *scene;
        if (!open_scene(ctx, shared, files[f], only, name, &scene))
            continue;
        for (int s = 0; s < 2; s++) {
            texres_view view = {.width = sizes[s][0], .height = sizes[s][1]};
            if (measure(name, scene, &view, runs) != 0)
                fprintf(stderr, "texres: %s: %s\n", name, texres_context_error(ctx));
        }
        texres_scene_release(scene);
    }
    if (grid)
        for (int n = 8; n <= 16; n *= 2) {
            char path[4096], name[64];
            snprintf(path, sizeof path, "%s/scenes/%s", shared, files[2]);
            texres_scene *scene;
            if (texres_scene_load(ctx, path, NULL, &scene) != TEXRES_OK)
                return fprintf(stderr, "texres: %s\n", texres_context_error(ctx)), 1;
            texres_scene_stats st;
            texres_scene_get_stats(scene, &st);
            if (bench_instance_grid(scene, n) != 0)
                return fprintf(stderr, "texres: %s\n", texres_context_error(ctx)), 1;
            snprintf(name, sizeof name, "StainedGlassLamp %dx%d close", n, n);
            for (int s = 0; s < 2; s++) {
                texres_view view = bench_close_view(st.bounds_min, st.bounds_max, sizes[s][0], sizes[s][1]);
                if (measure(name, scene, &view, runs) != 0)
                    fprintf(stderr, "texres: %s: %s\n", name, texres_context_error(ctx));
            }
            texres_scene_release(scene);
        }
    if (apis) {
        printf("\n| scene | pre-pass | rtcIntersect1 ms | rtcIntersect1M ms | rtcIntersect16 ms | hits |\n");
        printf("|---|---|---:|---:|---:|---|\n");
        for (size_t f = 0; f < sizeof files / sizeof *files; f++) {
            char name[256];
            texres_scene *scene;
            if (!open_scene(ctx, shared, files[f], only, name, &scene))
                continue;
            texres_view view = {.width = 1920, .height = 1080};
            if (measure_apis(name, scene, &view, runs) != 0)
                fprintf(stderr, "texres: %s: %s\n", name, texres_context_error(ctx));
            texres_scene_release(scene);
        }
    }
    if (cli) {
        char path[4096];
        snprintf(path, sizeof path, "%s/scenes/Showroom/Showroom.gltf", shared);
        double t[256];
        int n = 4 * runs;
        for (int r = -1; r < n; r++) {
            double ms = bench_run_cli(cli, path);
            if (ms < 0)
                return fprintf(stderr, "texres: %s estimate failed\n", cli), 1;
            if (r >= 0)
                t[r] = ms;
        }
        double lo = t[0], hi = t[0];
        for (int r = 0; r < n; r++)
            lo = fmin(lo, t[r]), hi = fmax(hi, t[r]);
        printf("\n`texres estimate Showroom.gltf --width 1920 --height 1080` (default settings, process start to exit, "
               "warm file cache): median %.0f ms of %d (min %.0f, max %.0f)\n",
               bench_median(t, n), n, lo, hi);
    }
    texres_context_release(ctx);
    return 0;
}
