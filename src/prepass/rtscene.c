/* The shared Embree scene (rtscene.h). Invariant: the model's position
 * arrays carry one float of padding past the last vertex, which Embree's
 * 16-byte vertex loads need, so its buffers are shared, not copied. */
#include "rtscene.h"

#include <stdio.h>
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

texres_result texres__rt_scene_build(texres_scene *scene, const char *who, texres__rt_geometry_fn prepare, void *user,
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
    if (!out->mesh_scenes || !out->normal_matrices)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", who);
    for (size_t i = 0; i < scene->mesh_count; i++) {
        texres__mesh *m = &scene->meshes[i];
        if (!m->triangle_count)
            continue;
        RTCScene s = rtcNewScene(out->device);
        RTCGeometry g = rtcNewGeometry(out->device, RTC_GEOMETRY_TYPE_TRIANGLE);
        if (!s || !g) {
            if (s)
                rtcReleaseScene(s);
            if (g)
                rtcReleaseGeometry(g);
            return failed(ctx, out->device, who, "create a mesh");
        }
        rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, m->positions, 0,
                                   3 * sizeof(float), m->vertex_count);
        rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, m->indices, 0,
                                   3 * sizeof(uint32_t), m->triangle_count);
        if (prepare)
            prepare(user, g, i);
        rtcCommitGeometry(g);
        rtcAttachGeometryByID(s, g, 0);
        rtcReleaseGeometry(g);
        rtcCommitScene(s);
        out->mesh_scenes[i] = s;
    }
    out->top = rtcNewScene(out->device);
    if (!out->top)
        return failed(ctx, out->device, who, "create the scene");
    for (size_t i = 0; i < scene->instance_count; i++) {
        texres__instance *in = &scene->instances[i];
        texres__m4_normal_matrix(in->transform, out->normal_matrices + 9 * i);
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
    if (rs->device)
        rtcReleaseDevice(rs->device);
    memset(rs, 0, sizeof *rs);
}
