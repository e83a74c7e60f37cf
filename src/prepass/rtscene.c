/* The shared Embree scene (rtscene.h). Invariant: the model's position
 * arrays carry one float of padding past the last vertex, which Embree's
 * 16-byte vertex loads need, so its buffers are shared, not copied. */
#include "rtscene.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void device_error(void *user, enum RTCError code, const char *str)
{
    texres__log(user, TEXRES_LOG_ERROR, "embree: error %d: %s", (int)code, str ? str : "");
}

static texres_result failed(texres_context *ctx, RTCDevice device, const char *who, const char *what)
{
    enum RTCError e = rtcGetDeviceError(device);
    return texres__error(ctx, e == RTC_ERROR_OUT_OF_MEMORY ? TEXRES_ERROR_OUT_OF_MEMORY : TEXRES_ERROR_BACKEND,
                         "%s: embree failed to %s (error %d)", who, what, (int)e);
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
    rtcSetDeviceErrorFunction(out->device, device_error, ctx);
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
