/* The shared Embree scene (rtscene.h). Invariant: the model's position
 * arrays carry one float of padding past the last vertex, which Embree's
 * 16-byte vertex loads need, so its buffers are shared, not copied. */
#include "rtscene.h"

#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void device_error(void *user, enum RTCError code, const char *str)
{
    const texres__rt_scene *rs = user;
    if (code == RTC_ERROR_OUT_OF_MEMORY && atomic_load(&rs->refused))
        return; /* our budget's refusal: reported once, by over_budget */
    texres__log(rs->ctx, TEXRES_LOG_ERROR, "embree: error %d: %s", (int)code, str ? str : "");
}

/* Embree's memory monitor: allocations (bytes > 0, asked before they are
 * made) are reserved in the budget or refused, which fails the call that
 * made them with RTC_ERROR_OUT_OF_MEMORY; frees (and allocations undone)
 * give back. Called from Embree's threads. */
static bool device_memory(void *user, ssize_t bytes, bool post)
{
    (void)post;
    texres__rt_scene *rs = user;
    if (bytes >= 0) {
        if (!texres__budget_take(rs->ctx, (uint64_t)bytes)) {
            uint64_t none = 0;
            if (atomic_compare_exchange_strong(&rs->refused, &none, (uint64_t)bytes)) { /* the first refusal */
                rs->refused_held = atomic_load(&rs->held);
                rs->refused_used = atomic_load(&rs->ctx->budget->used);
            }
            return false;
        }
        atomic_fetch_add(&rs->held, (uint64_t)bytes);
        return true;
    }
    uint64_t give = (uint64_t)-(bytes + 1) + 1, held = atomic_load(&rs->held);
    do
        if (give > held)
            give = held;
    while (!atomic_compare_exchange_weak(&rs->held, &held, held - give));
    texres__budget_release(rs->ctx, give);
    return true;
}

static texres_result failed(texres_context *ctx, RTCDevice device, const char *who, const char *what)
{
    enum RTCError e = rtcGetDeviceError(device);
    return texres__error(ctx, e == RTC_ERROR_OUT_OF_MEMORY ? TEXRES_ERROR_OUT_OF_MEMORY : TEXRES_ERROR_BACKEND,
                         "%s: embree failed to %s (error %d)", who, what, (int)e);
}

/* The build stopped at a request of Embree's over the budget: the standard
 * message, with the numbers of the first refusal. */
static texres_result over_budget(texres_context *ctx, const texres_scene *scene, const texres__rt_scene *rs,
                                 const char *who)
{
    uint64_t triangles = 0;
    for (size_t i = 0; i < scene->mesh_count; i++)
        triangles += scene->meshes[i].triangle_count;
    char held[32];
    snprintf(held, sizeof held, "%.1f", (double)rs->refused_held / (1 << 20));
    return texres__budget_refused(ctx, atomic_load(&rs->refused), rs->refused_used, scene->path ? scene->path : who,
                                  "its BVH (%llu triangles, %s MiB built)", (unsigned long long)triangles, held);
}

typedef struct blas_job {
    texres_scene *scene;
    texres__rt_scene *out;
    texres__rt_geometry_fn prepare;
    void *user;
    enum RTCBuildQuality quality;
    enum RTCSceneFlags flags;
    int *order;                   /* meshes with triangles, largest first */
    int *failed;                  /* per mesh: 1 when Embree could not make it */
} blas_job;

/* Builds one mesh's BVH. Meshes are independent: they are built side by side
 * (Embree's API allows commits of distinct scenes from several threads), and
 * each commit may still spread over Embree's own workers. */
static void build_blas(void *user, int index, int worker)
{
    (void)worker;
    blas_job *job = user;
    int i = job->order[index];
    texres__mesh *m = &job->scene->meshes[i];
    RTCDevice device = job->out->device;
    RTCScene s = rtcNewScene(device);
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    if (!s || !g) {
        if (s)
            rtcReleaseScene(s);
        if (g)
            rtcReleaseGeometry(g);
        job->failed[i] = 1;
        return;
    }
    rtcSetSceneBuildQuality(s, job->quality);
    rtcSetSceneFlags(s, job->flags);
    rtcSetGeometryBuildQuality(g, job->quality);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, m->positions, 0, 3 * sizeof(float),
                               m->vertex_count);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, m->indices, 0, 3 * sizeof(uint32_t),
                               m->triangle_count);
    if (job->prepare)
        job->prepare(job->user, g, (size_t)i);
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(s, g, 0);
    rtcReleaseGeometry(g);
    rtcCommitScene(s);
    job->out->mesh_scenes[i] = s;
}

/* Sort key: triangles in the high 32 bits (descending via complement), mesh in the low. */
static int by_key(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return (x > y) - (x < y);
}

texres_result texres__rt_scene_build(texres_scene *scene, const char *who, enum RTCBuildQuality quality,
                                     enum RTCSceneFlags flags, texres__rt_geometry_fn prepare, void *user,
                                     texres__rt_scene *out)
{
    texres_context *ctx = scene->ctx;
    memset(out, 0, sizeof *out);
    char config[64];
    snprintf(config, sizeof config, "threads=%d", ctx->threads);
    out->device = rtcNewDevice(config);
    if (!out->device)
        return failed(ctx, NULL, who, "create a device");
    out->ctx = ctx;
    rtcSetDeviceErrorFunction(out->device, device_error, out);
    rtcSetDeviceMemoryMonitorFunction(out->device, device_memory, out);
    out->mesh_count = scene->mesh_count;
    out->mesh_scenes = texres__calloc(ctx, scene->mesh_count + 1, sizeof *out->mesh_scenes);
    out->normal_matrices = texres__calloc(ctx, 9 * scene->instance_count + 1, sizeof(float));
    out->transforms = texres__calloc(ctx, 16 * scene->instance_count + 1, sizeof(float));
    out->instance_count = scene->instance_count;
    blas_job job = {.scene = scene, .out = out, .prepare = prepare, .user = user, .quality = quality, .flags = flags};
    job.order = texres__calloc(ctx, scene->mesh_count + 1, sizeof *job.order);
    job.failed = texres__calloc(ctx, scene->mesh_count + 1, sizeof *job.failed);
    if (!out->mesh_scenes || !out->normal_matrices || !out->transforms || !job.order || !job.failed) {
        texres__free(ctx, job.order);
        texres__free(ctx, job.failed);
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", who);
    }
    int count = 0;
    uint64_t *keys = texres__calloc(ctx, scene->mesh_count + 1, sizeof *keys);
    if (!keys) {
        texres__free(ctx, job.order);
        texres__free(ctx, job.failed);
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", who);
    }
    for (size_t i = 0; i < scene->mesh_count; i++)
        if (scene->meshes[i].triangle_count)
            keys[count++] = (uint64_t)(UINT32_MAX - scene->meshes[i].triangle_count) << 32 | (uint64_t)i;
    /* largest first, so the last builds to start are the short ones */
    qsort(keys, (size_t)count, sizeof *keys, by_key);
    for (int k = 0; k < count; k++)
        job.order[k] = (int)(keys[k] & UINT32_MAX);
    texres__free(ctx, keys);
    texres__parallel_for(ctx, count, build_blas, &job, NULL);
    bool mesh_failed = false;
    for (int k = 0; k < count; k++)
        mesh_failed |= job.failed[job.order[k]] != 0;
    texres__free(ctx, job.order);
    texres__free(ctx, job.failed);
    if (atomic_load(&out->refused)) /* (a mesh's commit fails on its worker's thread, where its error stays) */
        return over_budget(ctx, scene, out, who);
    if (mesh_failed)
        return failed(ctx, out->device, who, "create a mesh");
    out->top = rtcNewScene(out->device);
    if (!out->top)
        return failed(ctx, out->device, who, "create the scene");
    for (size_t i = 0; i < scene->instance_count; i++) {
        texres__instance *in = &scene->instances[i];
        texres__m4_normal_matrix(in->transform, out->normal_matrices + 9 * i);
        memcpy(out->transforms + 16 * i, in->transform, 16 * sizeof(float));
        RTCScene ms = out->mesh_scenes[in->mesh];
        if (!ms)
            continue;
        RTCGeometry g = rtcNewGeometry(out->device, RTC_GEOMETRY_TYPE_INSTANCE);
        if (!g)
            return failed(ctx, out->device, who, "create an instance");
        rtcSetGeometryInstancedScene(g, ms);
        rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR, in->transform);
        rtcCommitGeometry(g);
        rtcAttachGeometryByID(out->top, g, (unsigned)i);
        rtcReleaseGeometry(g);
    }
    rtcCommitScene(out->top);
    if (atomic_load(&out->refused))
        return over_budget(ctx, scene, out, who);
    if (rtcGetDeviceError(out->device) != RTC_ERROR_NONE)
        return failed(ctx, out->device, who, "build the BVH");
    return TEXRES_OK;
}

void texres__rt_scene_release(texres_context *ctx, texres__rt_scene *rs)
{
    if (rs->top)
        rtcReleaseScene(rs->top);
    for (size_t i = 0; rs->mesh_scenes && i < rs->mesh_count; i++)
        if (rs->mesh_scenes[i])
            rtcReleaseScene(rs->mesh_scenes[i]);
    texres__free(ctx, rs->mesh_scenes);
    texres__free(ctx, rs->normal_matrices);
    texres__free(ctx, rs->transforms);
    if (rs->device)
        rtcReleaseDevice(rs->device);
    if (rs->ctx) /* what the monitor was not told back */
        texres__budget_release(rs->ctx, atomic_load(&rs->held));
    memset(rs, 0, sizeof *rs);
}

texres_result texres__rt_scene_pose(texres_context *ctx, texres__rt_scene *rs, const texres_scene *scene,
                                    const float *transforms)
{
    bool moved = false;
    for (size_t i = 0; i < rs->instance_count; i++) {
        const float *m = transforms ? transforms + 16 * i : scene->instances[i].transform;
        float *cur = rs->transforms + 16 * i;
        if (!memcmp(cur, m, 16 * sizeof *m))
            continue;
        memcpy(cur, m, 16 * sizeof *m);
        texres__m4_normal_matrix(m, rs->normal_matrices + 9 * i);
        if (!rs->mesh_scenes[scene->instances[i].mesh])
            continue;
        RTCGeometry g = rtcGetGeometry(rs->top, (unsigned)i);
        rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR, m);
        rtcCommitGeometry(g);
        moved = true;
    }
    if (moved)
        rtcCommitScene(rs->top);
    if (rtcGetDeviceError(rs->device) != RTC_ERROR_NONE)
        return failed(ctx, rs->device, "raytrace", "move the instances");
    return TEXRES_OK;
}
