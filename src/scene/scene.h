/* Private scene model: what every loader fills and every later stage reads.
 * Invariant: every index stored here is in range (mesh material ids, slot
 * texture ids, instance mesh ids, triangle vertex indices), checked when the
 * element is added, so the pre-pass never bounds-checks; and every instance
 * transform, camera and light is one Embree can trace (finite, invertible,
 * in range: texres__transform_problem, texres__camera_problem). */
#ifndef TEXRES_SCENE_H
#define TEXRES_SCENE_H

#include "../core/core.h"

#include <math.h>

/* An alpha mask the pre-pass decoded from a texture (prepass/alpha.c), kept
 * with the scene so that later estimates at the same reduction need not
 * decode it again: a texture never changes once added. */
typedef struct texres__mask_cache {
    bool kept;                    /* holds the decode at `shift` (alpha NULL: opaque) */
    int shift, width, height, stride;
    uint8_t *alpha;
} texres__mask_cache;

typedef struct texres__texture {
    texres_texture_desc desc;     /* strings point into the owned copies below */
    char *name, *uri, *command;
    char *generator;              /* built-in generator (desc.generator), or NULL */
    texres_param *params;         /* desc.params: keys and values point into param_text */
    char *param_text;
    int file_index;               /* index in the source file (glTF image), or -1 */
    /* Where the encoded pixels are, for stages that decode them (alpha
     * masks, bake): a resolved file path, or a copy of embedded bytes (data
     * URI, GLB bufferView). Both NULL: desc.uri is the path. */
    char *path;
    uint8_t *encoded;
    size_t encoded_size;
    texres__mask_cache mask;
} texres__texture;

typedef struct texres__material {
    texres_material_desc desc;    /* desc.name points to name */
    char *name;
    /* 2x2 linear part of each slot's UV transform, row-major:
     * [du'/du du'/dv; dv'/du dv'/dv]. Derived from desc.slots on add. */
    float slot_linear[TEXRES_MAX_SLOTS][4];
    uint32_t uv_set_mask;         /* bit per UV set some slot uses */
} texres__material;

typedef struct texres__mesh {
    char *name;
    uint32_t vertex_count;
    uint32_t triangle_count;
    float *positions;             /* 3 per vertex */
    float *normals;               /* 3 per vertex or NULL */
    float *uvs[TEXRES_MAX_UV_SETS]; /* 2 per vertex or NULL */
    uint32_t *indices;            /* 3 per triangle, all < vertex_count */
    int material;                 /* -1: default material (no textures) */
    float bounds_min[3], bounds_max[3]; /* object space, over all vertices */
} texres__mesh;

typedef struct texres__instance {
    int mesh;
    float transform[16];          /* column-major, object to world (at rest) */
    int node;                     /* the file's node that places it (anim_nodes), or -1 */
} texres__instance;

typedef struct texres__camera {
    texres_camera_desc desc;
    char *name;
    int node;                     /* the file's node that carries it (anim_nodes), or -1 */
} texres__camera;

/* Animation (glTF): every node of the file with its parent and rest
 * transform, and the channels that move them; a camera keeps its node, so
 * it can be placed at any time (anim.c). Empty without animations. */
enum { TEXRES__ANIM_TRANSLATION = 0, TEXRES__ANIM_ROTATION, TEXRES__ANIM_SCALE };
enum { TEXRES__INTERP_LINEAR = 0, TEXRES__INTERP_STEP, TEXRES__INTERP_CUBIC };

typedef struct texres__anim_node {
    int parent;                   /* -1: a root */
    bool has_matrix;              /* rest transform given as a matrix (glTF: then never animated) */
    float matrix[16];             /* with has_matrix */
    float t[3], r[4], s[3];       /* rest TRS, r a unit quaternion x,y,z,w */
} texres__anim_node;

typedef struct texres__anim_channel {
    int node, path, interp;
    uint32_t count;               /* keyframes, >= 1, times strictly increasing */
    float *times;                 /* count */
    float *values;                /* count * ncomp, or 3 * count * ncomp for CUBICSPLINE (in, value, out) */
} texres__anim_channel;

struct texres_scene {
    texres_context *ctx;
    uint64_t geometry_reserved;   /* from the context's memory budget, for the meshes */
    char *path;                   /* loaded from, or NULL */
    texres__texture *textures;
    size_t texture_count, texture_cap;
    texres__material *materials;
    size_t material_count, material_cap;
    texres__mesh *meshes;
    size_t mesh_count, mesh_cap;
    texres__instance *instances;
    size_t instance_count, instance_cap;
    texres__camera *cameras;
    size_t camera_count, camera_cap;
    texres_light_desc *lights;    /* world space, defaults resolved */
    size_t light_count, light_cap;
    texres__anim_node *anim_nodes;
    size_t anim_node_count;
    texres__anim_channel *anim_channels;
    size_t anim_channel_count;
    double anim_start, anim_end;  /* seconds: the clip over every channel (0, 0 without) */
};

/* texres_scene_add_mesh without the copies, for loaders: on success the
 * scene takes desc's positions, normals, uvs and indices, which must come
 * from the scene's context with one zeroed element past the end of each
 * (Embree's 16-byte vertex loads); on failure the caller keeps them. */
texres_result texres__scene_add_mesh_adopt(texres_scene *s, const texres_mesh_desc *desc, int *out_id);
/* Sets the path the scene came from (copied). */
texres_result texres__scene_set_path(texres_scene *scene, const char *path);
/* Adds a texture and records where it came from in the source file. */
texres_result texres__scene_add_texture_indexed(texres_scene *scene, const texres_texture_desc *desc, int file_index,
                                                int *out_id);

/* Records where texture id's encoded pixels are (copies path and bytes). */
texres_result texres__scene_texture_set_source(texres_scene *scene, int id, const char *path, const uint8_t *bytes,
                                               size_t size);

/* Format readers, called by texres_scene_load on a created, empty scene.
 * They report errors as "<path>: <what>" and may leave the scene partly
 * filled (the caller releases it). */
texres_result texres__gltf_load(texres_scene *scene, const char *path, const texres_load_options *opts);
/* The same reader on size bytes in memory named name (texres_scene_load_memory). */
texres_result texres__gltf_load_memory(texres_scene *scene, const char *name, const void *data, size_t size,
                                       const texres_resolver *resolver, const texres_load_options *opts);
texres_result texres__assimp_load(texres_scene *scene, const char *path, const texres_load_options *opts);

/* Largest |coordinate| of a camera, a light or a placed mesh's box, and the
 * largest factor by which an instance transform may shrink a direction
 * (its inverse's norm). Together they keep every ray Embree sees, in world
 * and in instance space, far inside its valid range (|x| < 1.8e18). */
#define TEXRES__WORLD_MAX 1e10
#define TEXRES__SHRINK_MAX 1e6

/* NULL when transform (column-major, object to world) can place a mesh with
 * object-space box [lo, hi] (NULL: no box); else why not. */
const char *texres__transform_problem(const float transform[16], const float lo[3], const float hi[3]);
/* NULL when a camera's vectors are finite, in range and its target far
 * enough from its position for float precision; else why not. */
const char *texres__camera_problem(const texres_camera_desc *camera);

/* Whether two slots read their texture through the same UVs (set and
 * KHR_texture_transform), so that their texels line up. */
static inline bool texres__slot_same_uv(const texres_texture_slot *a, const texres_texture_slot *b)
{
    return a->uv_set == b->uv_set && a->offset[0] == b->offset[0] && a->offset[1] == b->offset[1] &&
           a->rotation == b->rotation && a->scale[0] == b->scale[0] && a->scale[1] == b->scale[1];
}

/* How far from a camera at p a loader puts its target: 1, or 1e-3 of p's
 * distance from the origin when that is more, so that a far camera's view
 * direction survives float rounding (texres__camera_problem). */
static inline float texres__far_reach(texres__v3 p)
{
    float m = fabsf(p.x) > fabsf(p.y) ? fabsf(p.x) : fabsf(p.y);
    m = m > fabsf(p.z) ? m : fabsf(p.z);
    return m * 1e-3f > 1.0f ? m * 1e-3f : 1.0f;
}

/* Adds an instance read from a file's node (node: "node 3"): a transform
 * that texres__transform_problem refuses is skipped with the warning
 * "<scene path>: <node>: <problem>; skipped" and *out_id (if given) is -1.
 * Other errors are returned as by texres_scene_add_instance. */
texres_result texres__scene_add_node_instance(texres_scene *scene, int mesh, const float transform[16],
                                              const char *node, int *out_id);
/* Adds a light read from a file's node; a light whose node transform
 * cannot place it (position out of range, a vanishing direction for spot
 * and directional lights) is skipped with a warning naming the node. */
texres_result texres__scene_add_node_light(texres_scene *scene, const texres_light_desc *desc, const char *node,
                                           int *out_id);

/* World-space bounds over all instances (each instance's object-space box
 * transformed, so a rotated instance counts with its box's corners); false
 * for an empty scene. */
bool texres__scene_bounds(const texres_scene *scene, float out_min[3], float out_max[3]);

/* Column-major matrix of translation t, unit quaternion q (x,y,z,w), scale s. */
void texres__trs_matrix(const float t[3], const float q[4], const float s[3], float m[16]);
/* The world transform of anim node `node` at time t (seconds): channels
 * sampled as glTF says (LINEAR with slerp for rotations, STEP,
 * CUBICSPLINE), clamped to each channel's first and last key, composed up
 * the parent chain. */
void texres__anim_world(const texres_scene *scene, int node, double t, float out[16]);
/* Every instance's transform at time t (16 floats each, into out): the
 * world transform of its node with the animation applied, or its rest
 * transform when its node does not move. false when nothing moves at all
 * (out untouched); an instance whose animated transform cannot place it
 * (texres__transform_problem) keeps its rest transform, with a warning. */
bool texres__anim_instances(const texres_scene *scene, double t, float *out);
/* A camera as a node's world transform places it: at the origin, looking
 * along -Z with +Y up (the glTF reader's and the sampler's one rule);
 * false for a transform that collapses either direction. */
bool texres__camera_from_world(const float world[16], float yfov, const char *name, texres_camera_desc *out);
/* Camera id placed by its node at time t, as the glTF reader places it at
 * rest; a camera without a node is returned as it is. */
texres_result texres__anim_camera(const texres_scene *scene, int camera, double t, texres_camera_desc *out);

/* Where light L reaches point p from, as texres render shades it: the
 * unit direction towards it (wi), its distance (INFINITY for a directional
 * light) and its fall-off (1 / distance^2, glTF's range window, a spot's
 * cone; 1 for a directional light); false where nothing reaches p. */
bool texres__light_towards(const texres_light_desc *L, texres__v3 p, texres__v3 *wi, float *dist, float *fall);

#endif
