/* Private: the Embree scene every ray tracer of texres uses (the pre-pass
 * and the verification renderer): one BLAS per mesh on the model's own
 * buffers, one instance per scene instance (geometry id = instance index),
 * and each instance's normal matrix. */
#ifndef TEXRES_PREPASS_RTSCENE_H
#define TEXRES_PREPASS_RTSCENE_H

#include "../scene/scene.h"

#include <embree3/rtcore.h>

typedef struct texres__rt_scene {
    RTCDevice device;
    RTCScene top;
    RTCScene *mesh_scenes;        /* per mesh; NULL for a mesh without triangles */
    size_t mesh_count;
    float *normal_matrices;       /* per instance: inverse transpose of the 3x3 part, row-major */
    float *transforms;            /* per instance: where it is placed now (16 floats, column-major) */
    size_t instance_count;
    /* Embree's own memory (the BVHs), in the context's budget through the
     * device's memory monitor: what it holds, and the first request refused */
    texres_context *ctx;
    _Atomic uint64_t held, refused;
    uint64_t refused_held, refused_used; /* at the refusal: what it held, what the budget had reserved */
} texres__rt_scene;

/* Called for each mesh's triangle geometry before it is committed, to set
 * user data or filter functions. */
typedef void (*texres__rt_geometry_fn)(void *user, RTCGeometry geometry, size_t mesh);

/* Builds out for scene on the context's threads (Embree's allocations held
 * to the context's memory budget): the meshes' BVHs side by
 * side (prepare is called on worker threads, once per mesh, and may be
 * NULL), then the instances'. quality and flags: Embree's build quality
 * and scene flags for the meshes (LOW with RTC_SCENE_FLAG_COMPACT: a fast
 * Morton build holding indices rather than vertex copies, for a few rays
 * per triangle; MEDIUM and no flags: Embree's defaults, for many rays).
 * who names the caller in error messages
 * ("raytrace", "render"). On failure out holds what was made: release it
 * either way. */
texres_result texres__rt_scene_build(texres_scene *scene, const char *who, enum RTCBuildQuality quality,
                                     enum RTCSceneFlags flags, texres__rt_geometry_fn prepare, void *user,
                                     texres__rt_scene *out);
void texres__rt_scene_release(texres_context *ctx, texres__rt_scene *rs);
/* Places every instance at transforms[16 i] (NULL: the scene's own, at
 * rest) and commits the top-level scene again; only instances that moved are
 * touched. Not while rays are traced. */
texres_result texres__rt_scene_pose(texres_context *ctx, texres__rt_scene *rs, const texres_scene *scene,
                                    const float *transforms);

#endif
