/* texres — view-dependent texture resolution for renderers.
 *
 * The only header a user includes. A context owns the allocator, the logger,
 * the thread count and the last error message; every other object comes from
 * a context and must be released before it. Unless said otherwise, functions
 * taking the same context must not be called from several threads at once;
 * objects from different contexts are independent.
 *
 * Every fallible call returns texres_result (TEXRES_OK = 0) and writes its
 * outputs through trailing out_ pointers; on failure the outputs are left
 * untouched and texres_context_error() holds a one-line message of the form
 * "<file or object>: <what went wrong>". Zeroed option structs give the
 * documented defaults; the resolved values are reported back.
 */
#ifndef TEXRES_H
#define TEXRES_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define TEXRES_VERSION_MAJOR 0
#define TEXRES_VERSION_MINOR 1
#define TEXRES_VERSION_PATCH 0

/* Every public function is TEXRES_API: exported from the shared library,
 * where everything else is hidden. */
#if defined(__GNUC__) || defined(__clang__)
#define TEXRES_API __attribute__((visibility("default")))
#else
#define TEXRES_API
#endif

/* The version of the library the program runs with, "MAJOR.MINOR.PATCH"
 * (the macros above give the one it was compiled against). Static; never
 * NULL; thread-safe. */
TEXRES_API const char *texres_version(void);

/* ------------------------------------------------------------------ results */

typedef enum texres_result {
    TEXRES_OK = 0,
    TEXRES_ERROR_INVALID_ARGUMENT, /* caller passed something unusable */
    TEXRES_ERROR_OUT_OF_MEMORY,
    TEXRES_ERROR_IO,               /* a file could not be read or written */
    TEXRES_ERROR_INVALID_DATA,     /* a file is malformed */
    TEXRES_ERROR_UNSUPPORTED,      /* valid, but not something texres handles */
    TEXRES_ERROR_LIMIT,            /* exceeds a size limit (see texres_limits) */
    TEXRES_ERROR_BACKEND,          /* a pre-pass backend failed to start or run */
    TEXRES_ERROR_CANCELLED,        /* the progress callback asked to stop */
} texres_result;

/* Static name of a result code ("ok", "invalid data", ...). Never NULL. */
TEXRES_API const char *texres_result_string(texres_result r);

/* ------------------------------------------------------------------ context */

typedef struct texres_context texres_context;

typedef enum texres_log_level {
    TEXRES_LOG_ERROR = 0,
    TEXRES_LOG_WARNING,
    TEXRES_LOG_INFO,
    TEXRES_LOG_DEBUG,
} texres_log_level;

/* Called from the thread that made the call being logged. */
typedef void (*texres_log_fn)(void *user, texres_log_level level, const char *message);

/* Progress of a long stage: done of total units. Return non-zero to cancel;
 * the running call then returns TEXRES_ERROR_CANCELLED. Called from the
 * thread that made the call, never from workers. */
typedef int (*texres_progress_fn)(void *user, const char *stage, uint64_t done, uint64_t total);

/* The functions may be called from several threads at once (pre-pass
 * workers allocate), so they must be thread-safe, as malloc is. */
typedef struct texres_allocator {
    void *(*alloc)(void *user, size_t size);             /* NULL: malloc */
    void *(*realloc)(void *user, void *ptr, size_t size);
    void (*free)(void *user, void *ptr);
    void *user;
} texres_allocator;

/* Hard limits on outside data, checked before anything is allocated for it.
 * 0 means the default given. */
typedef struct texres_limits {
    uint64_t max_file_bytes;     /* default 4 GiB: largest scene/buffer file read */
    uint32_t max_image_side;     /* default 65536 texels */
    uint64_t max_image_texels;   /* default 2^30 texels (w*h) */
    uint64_t max_triangles;      /* default 2^28 */
    uint32_t max_node_depth;     /* default 1024 */
    /* The run-wide memory budget: the decoded pixels and the geometry the
     * context's objects hold at once, reserved from header sizes before
     * anything is decoded or allocated (docs/hardening.md). Default: half of
     * the physical memory, and of RLIMIT_AS / RLIMIT_DATA when they are set,
     * at least 256 MiB and at most 64 GiB. A file that would go over it is
     * TEXRES_ERROR_LIMIT, "<file>: <what> needs N MiB, over the --max-memory
     * budget of M MiB". */
    uint64_t max_memory;
} texres_limits;

/* Called when the library is about to create a temporary file or folder
 * (created = 1; a folder when is_folder) and when it is gone or renamed into
 * place (created = 0), so a program can remove the temporaries it has if it is
 * killed (the CLI does on SIGINT, SIGTERM and SIGHUP). A temporary lives
 * beside its output as "<output>.tmp.<random>", made with O_EXCL, and is
 * announced before it exists. path is valid during the call only; may be
 * called from any thread. */
typedef void (*texres_temp_fn)(void *user, const char *path, int is_folder, int created);

typedef struct texres_context_options {
    texres_allocator allocator;
    texres_log_fn log;            /* NULL: warnings and errors to stderr */
    void *log_user;
    /* Most verbose level passed on. 0 is TEXRES_LOG_ERROR; set TEXRES_LOG_WARNING
     * or above to see warnings (the CLI does). */
    texres_log_level log_level;
    texres_progress_fn progress;  /* NULL: no progress reports */
    void *progress_user;
    int threads;                  /* 0: all cores */
    texres_limits limits;
    /* Non-zero: an image whose file ends before its pixels do (PNG, JPEG,
     * WebP, OpenEXR) decodes with a warning naming it, the missing pixels
     * black (libjpeg's grey for JPEG); 0: it is an error (TEXRES_ERROR_INVALID_DATA). */
    int allow_truncated;
    texres_temp_fn temp;          /* NULL: not told */
    void *temp_user;
} texres_context_options;

/* opts may be NULL (all defaults). */
TEXRES_API texres_result texres_context_create(const texres_context_options *opts, texres_context **out_ctx);
/* NULL does nothing. Every object made from the context must be released first. */
TEXRES_API void texres_context_release(texres_context *ctx);
/* The last error message for this context; "" when none. Valid until the next call. */
TEXRES_API const char *texres_context_error(const texres_context *ctx);
/* Resolved worker thread count. */
TEXRES_API int texres_context_threads(const texres_context *ctx);
/* The resolved memory budget (limits.max_memory) and the most of it that was
 * reserved at once so far, in bytes; either pointer may be NULL. Thread-safe. */
TEXRES_API void texres_context_get_memory(const texres_context *ctx, uint64_t *out_budget, uint64_t *out_peak);

/* ------------------------------------------------------------------ scene */

typedef struct texres_scene texres_scene;

#define TEXRES_MAX_UV_SETS 4

/* What a texture is used for in a material. The per-kind bias of the
 * estimate is chosen by this. */
typedef enum texres_kind {
    TEXRES_KIND_BASE_COLOR = 0,
    TEXRES_KIND_METALLIC_ROUGHNESS,
    TEXRES_KIND_NORMAL,
    TEXRES_KIND_OCCLUSION,
    TEXRES_KIND_EMISSIVE,
    TEXRES_KIND_TRANSMISSION,
    TEXRES_KIND_THICKNESS,
    TEXRES_KIND_CLEARCOAT,
    TEXRES_KIND_CLEARCOAT_ROUGHNESS,
    TEXRES_KIND_CLEARCOAT_NORMAL,
    TEXRES_KIND_SHEEN_COLOR,
    TEXRES_KIND_SHEEN_ROUGHNESS,
    TEXRES_KIND_SPECULAR,
    TEXRES_KIND_SPECULAR_COLOR,
    TEXRES_KIND_IRIDESCENCE,
    TEXRES_KIND_IRIDESCENCE_THICKNESS,
    TEXRES_KIND_ANISOTROPY,
    TEXRES_KIND_DIFFUSE_TRANSMISSION,
    TEXRES_KIND_DIFFUSE_TRANSMISSION_COLOR,
    TEXRES_KIND_COUNT
} texres_kind;

/* glTF-style name of a kind ("baseColor", "normal", ...); NULL when out of range. */
TEXRES_API const char *texres_kind_name(texres_kind kind);
/* Inverse of texres_kind_name; returns -1 for an unknown name. */
TEXRES_API int texres_kind_from_name(const char *name);

typedef enum texres_texture_source {
    TEXRES_SOURCE_IMAGE = 0,      /* pixels come from an image file or memory */
    TEXRES_SOURCE_PROCEDURAL,     /* pixels come from a callback */
    TEXRES_SOURCE_COMMAND,        /* pixels come from an external command */
} texres_texture_source;

/* Makes width x height pixels of `channels` floats each, row-major, top row
 * first, into out_pixels. May be called from any thread; must be
 * deterministic. Return 0 on success. */
typedef int (*texres_synthesize_fn)(void *user, int width, int height, int channels, float *out_pixels);

/* A generator parameter as text: numbers ("8", "0.5"), colours ("r,g,b",
 * sRGB in [0,1]), names ("simplex") or paths. */
typedef struct texres_param {
    const char *key;
    const char *value;
} texres_param;

typedef struct texres_texture_desc {
    texres_texture_source source;
    const char *name;             /* for reports (uri or a label); copied */
    const char *uri;              /* image file or preview; copied; may be NULL */
    /* Size of the image, or the reference size of a procedural texture (the
     * size the naive approach would make). 0 x 0: unknown. */
    int width, height;
    int channels;                 /* 1..4; 0: 4 */
    int bytes_per_channel;        /* 1, 2 or 4; 0: 1 */
    texres_synthesize_fn synthesize;  /* TEXRES_SOURCE_PROCEDURAL */
    void *user;                   /* kept, not owned: must outlive the scene */
    /* TEXRES_SOURCE_COMMAND: an argv template, copied, e.g.
     * "gen --size {w}x{h} -o {out}". Split into words at blanks ('...' and
     * "..." group, no shell), then {w} {h} {channels} {out} are replaced in
     * each word; the command must write a PNG of exactly w x h to {out}. */
    const char *command;
    /* TEXRES_SOURCE_PROCEDURAL with synthesize NULL: a built-in generator by
     * name (texres_generator_get) and its parameters (missing ones take their
     * defaults); all copied, checked when the texture is added. */
    const char *generator;
    const texres_param *params;
    int param_count;
} texres_texture_desc;

typedef enum texres_alpha_mode {
    TEXRES_ALPHA_OPAQUE = 0,
    TEXRES_ALPHA_MASK,
    TEXRES_ALPHA_BLEND,
} texres_alpha_mode;

/* One texture use in a material (a glTF textureInfo). */
typedef struct texres_texture_slot {
    int texture;                  /* texture id, or -1 for an empty slot */
    texres_kind kind;
    int uv_set;                   /* 0..TEXRES_MAX_UV_SETS-1 */
    /* KHR_texture_transform: uv' = offset + R(rotation) * S(scale) * uv.
     * scale 0,0 means 1,1 (zero is default). */
    float offset[2];
    float rotation;               /* radians, as the glTF extension defines it */
    float scale[2];
    /* glTF's normalTexture.scale (and clearcoatNormalTexture's): the map's
     * X and Y are multiplied by it before the normal is normalized; its
     * occlusionTexture.strength. 0 means 1 (a scale of 0 is kept as a tiny
     * one), so that a zeroed slot reads as glTF's default. */
    float strength;
} texres_texture_slot;

/* A slot's strength as glTF reads it (0: 1). */
static inline float texres_slot_strength(const texres_texture_slot *slot)
{
    return slot->strength != 0 ? slot->strength : 1.0f;
}

#define TEXRES_MAX_SLOTS 24

typedef struct texres_material_desc {
    const char *name;             /* copied; may be NULL */
    texres_alpha_mode alpha_mode;
    float alpha_cutoff;           /* 0: 0.5 */
    float base_color[4];          /* all 0: 1,1,1,1 */
    float metallic, roughness;    /* factors, as glTF (defaults 1, 1 are the caller's to set) */
    float transmission;           /* KHR_materials_transmission factor */
    float ior;                    /* 0: 1.5 */
    float thickness;              /* KHR_materials_volume thicknessFactor; 0: thin-walled */
    int double_sided;
    int slot_count;
    texres_texture_slot slots[TEXRES_MAX_SLOTS];
    /* emissiveFactor times KHR_materials_emissive_strength (linear; all 0:
     * not emissive, as glTF's default). Only the renderer reads it. */
    float emissive[3];
} texres_material_desc;

/* Triangle mesh. Arrays are copied. Indices are triangles (3 per face). */
typedef struct texres_mesh_desc {
    const char *name;             /* copied; may be NULL */
    uint32_t vertex_count;
    const float *positions;       /* 3 floats per vertex */
    const float *normals;         /* 3 floats per vertex, or NULL */
    const float *uvs[TEXRES_MAX_UV_SETS]; /* 2 floats per vertex each, or NULL */
    uint32_t index_count;         /* multiple of 3 */
    const uint32_t *indices;
    int material;                 /* material id, or -1 for the default material */
} texres_mesh_desc;

/* A camera looking from position at target: a pinhole (yfov), or, with
 * ymag > 0, orthographic (parallel rays from the plane through position
 * facing target, as glTF's orthographic camera). */
typedef struct texres_camera_desc {
    const char *name;
    float position[3];
    float target[3];              /* looked-at point */
    float up[3];                  /* all 0: 0,1,0 */
    float yfov;                   /* radians; 0: 0.6911 (39.6 degrees, glTF exporters' default) */
    /* Orthographic: half the view's height (ymag) and width (xmag) in world
     * units, as glTF's xmag/ymag. ymag 0: a pinhole camera. xmag 0 with
     * ymag > 0: ymag times the render's aspect (square pixels). */
    float xmag, ymag;
} texres_camera_desc;

typedef struct texres_scene_stats {
    int meshes, instances, materials, textures, cameras;
    uint64_t triangles;           /* over all instances */
    float bounds_min[3], bounds_max[3];
} texres_scene_stats;

typedef struct texres_load_options {
    int scene;                    /* 1 + glTF scene index; 0: the file's default scene */
} texres_load_options;

TEXRES_API texres_result texres_scene_create(texres_context *ctx, texres_scene **out_scene);
/* Reads .gltf/.glb with texres's own reader, other formats (OBJ, FBX, ...)
 * through assimp. Image sizes come from the file headers; pixels are not
 * decoded. opts may be NULL. Errors name the file. */
TEXRES_API texres_result texres_scene_load(texres_context *ctx, const char *path, const texres_load_options *opts,
                                texres_scene **out_scene);

/* Where a scene loaded from memory gets the bytes of its external URIs (a
 * buffer's or an image's uri that is not a data: URI; percent-decoded,
 * relative to wherever the caller keeps the document). read returns
 * TEXRES_OK and the bytes in *out_data / *out_size, or an error code (the
 * load then fails with a message naming the URI and the code). The bytes
 * are copied before release (may be NULL) is called with what read gave.
 * Called from the thread that called texres_scene_load_memory, never after
 * it returns. */
typedef struct texres_resolver {
    texres_result (*read)(void *user, const char *uri, const uint8_t **out_data, size_t *out_size);
    void (*release)(void *user, const char *uri, const uint8_t *data, size_t size);
    void *user;
} texres_resolver;

/* Reads a glTF document held in memory: size bytes of .gltf JSON or .glb
 * (told apart by the GLB magic), with the same reader and checks as
 * texres_scene_load. External URIs go through resolver; with resolver NULL
 * a document that has any is refused (TEXRES_ERROR_UNSUPPORTED). name (may
 * be NULL: "memory") names the document in messages only; the scene has no
 * path (texres_scene_path gives NULL) and a bake writes it as a scene made
 * through the API. data is only read during the call. opts may be NULL. */
TEXRES_API texres_result texres_scene_load_memory(texres_context *ctx, const void *data, size_t size, const char *name,
                                       const texres_resolver *resolver, const texres_load_options *opts,
                                       texres_scene **out_scene);
TEXRES_API void texres_scene_release(texres_scene *scene);

TEXRES_API texres_result texres_scene_add_texture(texres_scene *scene, const texres_texture_desc *desc, int *out_id);
TEXRES_API texres_result texres_scene_add_material(texres_scene *scene, const texres_material_desc *desc, int *out_id);
TEXRES_API texres_result texres_scene_add_mesh(texres_scene *scene, const texres_mesh_desc *desc, int *out_id);
/* Places a mesh in the world. transform: column-major 4x4, NULL for identity.
 * TEXRES_ERROR_INVALID_DATA (and *out_id -1) for a transform that is not
 * finite, singular, shrinks a direction below 1e-6 or places the mesh beyond
 * 1e10 from the origin (docs/hardening.md); loaders skip such nodes with a
 * warning instead. */
TEXRES_API texres_result texres_scene_add_instance(texres_scene *scene, int mesh, const float transform[16], int *out_id);
/* TEXRES_ERROR_INVALID_DATA for a position or target that is not finite or
 * beyond 1e10, or a target within float rounding of the position. */
TEXRES_API texres_result texres_scene_add_camera(texres_scene *scene, const texres_camera_desc *desc, int *out_id);

/* A KHR_lights_punctual light, in world space. Only the renderer reads lights. */
typedef enum texres_light_type {
    TEXRES_LIGHT_POINT = 0,
    TEXRES_LIGHT_SPOT,
    TEXRES_LIGHT_DIRECTIONAL,
} texres_light_type;

typedef struct texres_light_desc {
    texres_light_type type;
    float color[3];               /* linear RGB; all 0: 1,1,1 */
    float intensity;              /* as glTF: candela (point, spot), lux (directional) */
    float position[3];            /* point, spot */
    float direction[3];           /* spot, directional: where the light points; all 0: 0,0,-1 */
    float range;                  /* 0: infinite */
    float inner_cone, outer_cone; /* spot, radians; outer 0: pi/4 */
} texres_light_desc;

TEXRES_API texres_result texres_scene_add_light(texres_scene *scene, const texres_light_desc *desc, int *out_id);

TEXRES_API void texres_scene_get_stats(const texres_scene *scene, texres_scene_stats *out_stats);
/* Read back what was added or loaded. Pointers stay valid while the scene lives. */
TEXRES_API texres_result texres_scene_get_texture(const texres_scene *scene, int id, texres_texture_desc *out_desc);
TEXRES_API texres_result texres_scene_get_camera(const texres_scene *scene, int id, texres_camera_desc *out_desc);
/* The mesh and column-major transform of instance id. */
TEXRES_API texres_result texres_scene_get_instance(const texres_scene *scene, int id, int *out_mesh, float out_transform[16]);
/* Path the scene was loaded from; NULL for a scene built through the API. */
TEXRES_API const char *texres_scene_path(const texres_scene *scene);

/* ------------------------------------------------------------------ scene save */

typedef struct texres_scene_save_options {
    /* Per texture id, the URI to write for its image (relative to the saved
     * file, not encoded yet), e.g. where a bake put it; a NULL entry (or ids
     * past image_uri_count): the texture's own file, referenced relative to
     * the saved file's folder; embedded bytes go into the buffer. */
    const char *const *image_uris;
    int image_uri_count;
} texres_scene_save_options;

/* Writes scene as glTF 2.0 that the Khronos validator accepts: path ending
 * ".glb" one GLB, else a .gltf with "<stem>.bin" beside it. One glTF mesh
 * per scene mesh (POSITION with min/max, unit NORMAL, TEXCOORD_n, uint32
 * indices), one node per instance (matrix), one per camera (perspective,
 * looking along -Z), materials with their factors and every slot as a
 * textureInfo (KHR_texture_transform, KHR_materials_* where the kind
 * lives), images by URI; a procedural texture with a built-in generator is
 * an image whose extras.texres holds the generator, parameters and
 * reference size (its preview uri, or a 1x1 PNG in the buffer), so loading
 * the file makes it again. Files are written through a temporary name and
 * renamed. opts may be NULL. TEXRES_ERROR_IO, _OUT_OF_MEMORY, _LIMIT. */
TEXRES_API texres_result texres_scene_save(texres_scene *scene, const char *path, const texres_scene_save_options *opts);

/* ------------------------------------------------------------------ estimate */

typedef enum texres_method {
    TEXRES_METHOD_DEFAULT = 0,    /* raytrace */
    TEXRES_METHOD_RAYTRACE,
    TEXRES_METHOD_RASTER,         /* OpenGL through headless EGL (docs/raster.md) */
} texres_method;

/* Whether this build of the library holds the pre-pass backend (the raster
 * one is left out when built without libepoxy/EGL). Built is not yet
 * runnable: the raster backend also needs an EGL display at run time, and
 * texres_estimate_run fails with TEXRES_ERROR_BACKEND when there is none.
 * Thread-safe. */
TEXRES_API int texres_method_available(texres_method method); /* non-zero: built in */

/* The raster pre-pass cannot follow reflections: what a visible mirror
 * (the ray tracer's criterion: metallic >= 0.9, roughness below
 * glossy_roughness, specular_depth > 0) implies for the surfaces it may
 * show, which are all the scene's textured surfaces (the paper's
 * heuristics, docs/raster.md). The ray tracer follows the exact chains and
 * ignores this. */
typedef enum texres_raster_mirrors {
    TEXRES_RASTER_MIRRORS_DEFAULT = 0, /* footprint */
    /* No finer than the mirror's own finest footprint on screen: a flat
     * mirror shows what lies farther than itself. */
    TEXRES_RASTER_MIRRORS_FOOTPRINT,
    /* At most as large as the screen: a UV unit over max(width, height) final pixels. */
    TEXRES_RASTER_MIRRORS_CAP,
    TEXRES_RASTER_MIRRORS_OFF,    /* nothing: what only mirrors show is unseen */
} texres_raster_mirrors;

typedef enum texres_filter {
    TEXRES_FILTER_DEFAULT = 0,    /* anisotropic */
    TEXRES_FILTER_ANISOTROPIC,
    TEXRES_FILTER_ISOTROPIC,
} texres_filter;

typedef enum texres_round {
    TEXRES_ROUND_DEFAULT = 0,     /* mip */
    TEXRES_ROUND_MIP,             /* original / 2^k, per axis */
    TEXRES_ROUND_POW2,            /* next power of two */
    TEXRES_ROUND_MULT4,           /* next multiple of 4 */
    TEXRES_ROUND_EXACT,           /* ceil */
} texres_round;

typedef enum texres_unseen {
    TEXRES_UNSEEN_DEFAULT = 0,    /* geometric sizing: keep; the others: cap */
    TEXRES_UNSEEN_KEEP,           /* unseen textures keep their original size */
    TEXRES_UNSEEN_MIN,            /* unseen textures shrink to min_size */
    /* unseen textures are cut to the largest mip level not over unseen_size
     * on either side: they only show in indirect light and glossy
     * reflections rougher than glossy_roughness, which blur them (see
     * docs/estimate.md) */
    TEXRES_UNSEEN_CAP,
} texres_unseen;

/* How sizes are chosen from the pre-pass. */
typedef enum texres_size_mode {
    TEXRES_SIZE_DEFAULT = 0,      /* target_mse */
    /* The paper's: the largest need over the samples (or a percentile),
     * whatever the texture holds there. */
    TEXRES_SIZE_GEOMETRIC,
    /* Content-aware: the least memory whose predicted MSE of the final
     * picture stays under target_mse. */
    TEXRES_SIZE_TARGET_MSE,
    /* Content-aware: the least predicted MSE within budget_bytes. */
    TEXRES_SIZE_BUDGET,
    /* Every texture cut to the largest mip level not over `cap` texels on
     * either side, whatever the view (gltf-transform's resize), with its
     * predicted MSE: the blind baseline. */
    TEXRES_SIZE_CAP,
} texres_size_mode;

/* "geometric", "target", "budget", "cap" (the CLI's --mode names; the
 * default resolves to "target"); "" for an unknown value. */
TEXRES_API const char *texres_size_mode_name(texres_size_mode mode);

/* How the renderer that will use the textures reconstructs them: it
 * decides how much detail finer than a pixel still shows. */
typedef enum texres_renderer_profile {
    TEXRES_RENDERER_DEFAULT = 0,  /* point: the safe side for both kinds */
    /* Filtered lookups at the pixel's footprint (texres render, GPU
     * trilinear/anisotropic, OIIO/Arnold/RenderMan texture systems). */
    TEXRES_RENDERER_MIPMAP,
    /* Point sampling under a pixel filter, no mip maps (Blender Cycles
     * before 5.2): part of the detail above a pixel's need still shows. */
    TEXRES_RENDERER_POINT,
} texres_renderer_profile;

/* Where a view looks from. */
typedef enum texres_view_kind {
    TEXRES_VIEW_AUTO = 0,         /* the scene's first camera, else FRAME */
    TEXRES_VIEW_CAMERA,           /* scene camera `camera` */
    TEXRES_VIEW_LOOKAT,           /* the camera in `lookat` */
    TEXRES_VIEW_FRAME,            /* frame the scene's bounds (yfov from lookat.yfov, 0: default) */
} texres_view_kind;

/* A view: the final render's size and a camera. */
typedef struct texres_view {
    int width, height;            /* final render; 0: 1920 x 1080 */
    texres_view_kind kind;
    int camera;                   /* scene camera id with TEXRES_VIEW_CAMERA */
    texres_camera_desc lookat;    /* with TEXRES_VIEW_LOOKAT (and yfov with FRAME) */
    /* timed non-zero: meshes are placed where the scene's animations put
     * their nodes at `time` seconds (node translation, rotation and scale;
     * skins and morph targets as their bind pose); 0: at rest. The
     * estimate reads it; the renderer places meshes at rest. */
    int timed;
    double time;
} texres_view;

/* ---- many views: animation, orbits (a shot is many frames, often several
 * cameras; every function here fills caller-owned texres_view arrays that
 * texres_estimate_run takes as they are) */

/* The time range of the scene's animations in seconds, over every channel
 * of every glTF animation; 0, 0 when it has none. */
TEXRES_API void texres_scene_get_animation_range(const texres_scene *scene, double *out_start, double *out_end);

/* Scene camera id where its glTF node (with every ancestor's translation,
 * rotation and scale channels) puts it at time seconds: LINEAR (slerp for
 * rotations), STEP and CUBICSPLINE as glTF 2.0 defines them, each channel
 * held at its first and last key outside its range. A camera not read from
 * an animated file is returned as it is. */
TEXRES_API texres_result texres_scene_get_camera_at(const texres_scene *scene, int id, double time,
                                                    texres_camera_desc *out_desc);

typedef struct texres_frames_options {
    /* frames > 0: that many times, start + (end - start) * i / (frames - 1)
     * (one frame: start); 0: every 1/fps from start while not past end. */
    int frames;
    double fps;                   /* 0: 24 */
    /* Seconds; start == end == 0: the scene's clip (texres_scene_get_animation_range). */
    double start, end;
} texres_frames_options;

#define TEXRES_MAX_VIEWS 100000

/* The sample times the options name, into out_times (capacity entries;
 * NULL to count only); *out_count gets the count, at most
 * TEXRES_MAX_VIEWS (TEXRES_ERROR_LIMIT above). opts NULL: defaults.
 * INVALID_ARGUMENT for end < start, a negative frame count or fps, or a
 * capacity too small. */
TEXRES_API texres_result texres_scene_frame_times(const texres_scene *scene, const texres_frames_options *opts,
                                                  double *out_times, int capacity, int *out_count);

/* count views of scene camera `camera` placed at times[i]
 * (texres_scene_get_camera_at) as TEXRES_VIEW_LOOKAT views of width x
 * height (0: 1920 x 1080), timed at times[i] (animated meshes move with
 * them), into out_views. */
TEXRES_API texres_result texres_view_animation(const texres_scene *scene, int camera, const double *times, int count,
                                               int width, int height, texres_view *out_views);

typedef struct texres_orbit_options {
    int count;                    /* views; 0: 8 */
    /* Degrees above the horizontal plane (+Y up), from the bounds' centre:
     * the views climb from elevation_min to elevation_max while turning by
     * the golden angle (a spiral over the band); equal (both 0: a ring at
     * the centre's height): evenly around. In [-89, 89]. */
    float elevation_min, elevation_max;
    float yfov;                   /* radians; 0: 0.6911 */
    /* From the centre; 0: the nearest at which the bounding sphere of the
     * scene's bounds is inside the view, plus 5%. */
    float distance;
    int width, height;            /* 0: 1920 x 1080 */
} texres_orbit_options;

/* opts->count (default 8) views looking at the centre of the scene's
 * bounds from a sphere around them (a product viewer's orbit), into
 * out_views (opts->count entries). INVALID_DATA for an empty scene. */
TEXRES_API texres_result texres_view_orbit(const texres_scene *scene, const texres_orbit_options *opts,
                                           texres_view *out_views);

typedef struct texres_estimate_options {
    /* Pre-pass = final x scale, per axis: by default a quarter, but never
     * so few pixels that a small object gets only a handful of samples
     * (per view: 480 x 270 of 1920 x 1080, all of 320 x 180). Scale
     * in (0, 1]; 0: 0.25, at least 480x270 pixels or the final size */
    float prepass_scale;
    texres_method method;
    texres_filter filter;
    /* Per-kind bias in mip levels, positive = finer (each +1 doubles the
     * texels). Used for kinds whose bit (1u << kind) is set in bias_set;
     * the others get the defaults (texres_estimate_default_bias). */
    float bias[TEXRES_KIND_COUNT];
    uint32_t bias_set;
    float texel_scale;            /* texels per final pixel; 0: 1 */
    int min_size;                 /* 0: 32; never above the original */
    int max_size;                 /* procedural textures' cap; 0: 16384 */
    texres_round round;
    float percentile;             /* of sample demand, weighted by pixels, in (0, 100]; 0: 100 = max */
    texres_unseen unseen;
    int max_layers;               /* surfaces a ray may pass through (BLEND); 0: 8 */
    int tile_size;                /* pre-pass tile side in pixels; 0: 32 */
    int keep_levels;              /* non-zero: keep the first view's per-pixel levels (texres_estimate_get_levels) */
    int levels_texture;           /* with keep_levels: 0 every texture, else only texture id levels_texture - 1 */
    /* Specular chains: reflections off mirrors and refractions through thick
     * glass followed per path; 0: 4; TEXRES_SPECULAR_OFF: none. */
    int specular_depth;
    /* Metallic (>= 0.9) surfaces with roughness factor below mirror_roughness
     * are perfect mirrors (0: 0.02); below glossy_roughness (0: 0.1, at least
     * mirror_roughness) they are near-specular and followed in the mirror
     * direction too, as LuxCore does, with the mirror's footprint. */
    float mirror_roughness, glossy_roughness;
    texres_raster_mirrors raster_mirrors; /* --method raster only */

    /* Content-aware sizing (docs/estimate.md, "Error model"). */
    texres_size_mode size_mode;
    double target_mse;            /* whole picture, 8-bit scale; 0: 0.4 (docs/estimate.md) */
    uint64_t budget_bytes;        /* TEXRES_SIZE_BUDGET: texture bytes as the report counts them */
    int cap;                      /* TEXRES_SIZE_CAP: texels per side; 0: 1024 */
    int unseen_size;              /* TEXRES_UNSEEN_CAP: texels per side; 0: 128 */
    texres_renderer_profile renderer;
    /* Per-kind sensitivity: MSE of the shaded pixel per unit of MSE in the
     * map (8-bit scale), for kinds whose bit is set in sensitivity_set; the
     * others get texres_estimate_default_sensitivity (measured). */
    float sensitivity[TEXRES_KIND_COUNT];
    uint32_t sensitivity_set;
    /* Non-zero: only the full render's error counts. By default a quarter
     * of the diffuse-colour (albedo) pass's, the guide that denoisers read,
     * counts beside it (docs/estimate.md, "The diffuse-colour pass"):
     * metallic edges and the maps that multiply into the diffuse colour
     * show there far more than in the full render. For a renderer whose
     * output no denoiser guided by that pass touches. */
    int no_albedo_pass;
    /* Folder of the content-analysis cache: NULL: $XDG_CACHE_HOME/texres,
     * else ~/.cache/texres; no_cache: neither read nor written. */
    const char *cache_dir;
    int no_cache;
    /* Steps of the content-aware sizes (target, budget) per octave: 1, mip
     * levels of the original (side / 2^k); 2, also the sizes halfway (the
     * finer side / sqrt(2), a multiple of 4 from 8 texels up: half the
     * texels of the level above). 0: 2, or 1 under TEXRES_RENDERER_MIPMAP
     * (whose mip chain re-filters a size between two levels into levels
     * the original's pyramid does not have). */
    int size_steps;
} texres_estimate_options;

#define TEXRES_SPECULAR_OFF (-1)

/* Default bias for a kind: +1 for normal maps (clearcoat normal too), 0 otherwise. */
TEXRES_API float texres_estimate_default_bias(texres_kind kind);
/* The measured sensitivity of a kind (docs/estimate.md): how much a unit of
 * MSE in the map moves the MSE of the shaded pixel. */
TEXRES_API float texres_estimate_default_sensitivity(texres_kind kind);

typedef struct texres_estimate texres_estimate;

typedef struct texres_texture_result {
    int id;
    const char *name;             /* the texture's name / uri */
    texres_texture_source source;
    uint32_t kinds;               /* bit (1u << texres_kind) per use */
    int seen;                     /* some pre-pass sample uses it */
    uint64_t samples;             /* pre-pass samples that use it */
    uint64_t specular_samples;    /* of them, reached through mirrors or glass */
    double density[2];            /* texels per UV unit along u, v (0,0 when unseen) */
    int original[2];              /* 0,0 when unknown */
    int chosen[2];
    float bias;                   /* the bias applied (max over its kinds) */
    uint64_t bytes_original;      /* w*h*4*bytes_per_channel */
    uint64_t bytes_chosen;
    /* The paper's geometric size (maximum need, bias, clamping, rounding),
     * whatever the sizing mode; under_need: the need is above the original
     * (the texture cannot give what the view resolves). */
    int geometric[2];
    int under_need;
    /* Content-aware sizing: analyzed is non-zero when the texture's content
     * was measured (decoded, or read from the cache); predicted_mse is the
     * predicted MSE of the final picture its chosen size costs (8-bit
     * scale), negative when it cannot be predicted (not analyzed). */
    int analyzed;
    double predicted_mse;
} texres_texture_result;

typedef struct texres_estimate_stats {
    int render_width, render_height;
    int prepass_width, prepass_height;
    texres_method method;
    texres_filter filter;
    char device[96];              /* what ran the pre-pass: "embree", or the GL renderer (e.g. "llvmpipe ...") */
    int views;
    uint64_t primary_rays;        /* camera rays */
    uint64_t rays;                /* all rays traced (continuations included) */
    uint64_t hits;                /* surface samples recorded */
    uint64_t specular_rays;       /* rays spawned by reflection or refraction */
    int masks;                    /* alpha masks made for the pre-pass (none when the scene kept them) */
    int masks_cached;             /* of them, read from the disk cache (--cache) instead of decoded */
    double build_ms;              /* of prepass_ms: the backend's set-up (BVH build; alpha masks are
                                   * decoded by the first view's run, in prepass_ms but not here) */
    double prepass_ms, estimate_ms;
    double analysis_ms;           /* of estimate_ms: content analysis (decodes, or cache reads) */
    int analyzed, cache_hits;     /* textures analyzed; of them, read from the cache */
    int under_need;               /* textures whose need is above their original */
    double predicted_mse;         /* sum over the textures (those analyzed) */
    /* The first view as resolved: the scene camera (-1 when looked at or
     * framed), the eye, the unit forward direction, the vertical field of
     * view in radians. */
    int view_camera;
    float view_eye[3], view_forward[3], view_yfov;
    float view_xmag, view_ymag;   /* orthographic: the half-extents used; 0 for a pinhole */
    uint64_t bytes_original, bytes_chosen;
    texres_estimate_options options;  /* with every default resolved */
} texres_estimate_stats;

/* Runs the pre-pass for each view and reduces the samples to a size per
 * texture. The result holds copies of what it needs from the scene except
 * the scene itself, which must outlive it. opts may be NULL. */
TEXRES_API texres_result texres_estimate_run(texres_scene *scene, const texres_view *views, int view_count,
                                  const texres_estimate_options *opts, texres_estimate **out_est);
TEXRES_API void texres_estimate_release(texres_estimate *est);

TEXRES_API int texres_estimate_texture_count(const texres_estimate *est);
TEXRES_API texres_result texres_estimate_get(const texres_estimate *est, int texture_id, texres_texture_result *out_result);
TEXRES_API void texres_estimate_get_stats(const texres_estimate *est, texres_estimate_stats *out_stats);

/* Per pre-pass pixel, the mip level the pixel could use relative to the
 * chosen size of the most demanding texture it shows: 0 = the chosen size is
 * just enough there, 1 = half would do, ...; NAN where no texture is seen.
 * Only the first view, and only when the estimate ran with keep_levels.
 * out_levels: prepass_width*prepass_height floats, row-major. */
/* Predicted MSE of the final picture (8-bit scale) if texture id were made
 * at width x height (mip levels of its original along each axis; other
 * sizes take the next finer level), from the content analysis and the
 * demand the pre-pass saw. TEXRES_ERROR_UNSUPPORTED when the texture was
 * not analyzed (geometric mode, undecodable, unseen). */
TEXRES_API texres_result texres_estimate_predict(const texres_estimate *est, int id, int width, int height, double *out_mse);
TEXRES_API texres_result texres_estimate_get_levels(const texres_estimate *est, float *out_levels, size_t count);

/* Writes the JSON report (docs/report.md) to path (through a temporary file that
 * is renamed, so a failure leaves nothing). timing: load/total times the
 * library does not see, in ms, or NULL. */
typedef struct texres_report_timing {
    double load_ms, total_ms;
} texres_report_timing;
TEXRES_API texres_result texres_estimate_save_report(const texres_estimate *est, const char *path,
                                          const texres_report_timing *timing);

/* ---- merging reports (a shot's frames estimated as separate jobs) */

typedef struct texres_merge_options {
    const char *cache_dir;        /* the content-analysis cache, as in texres_estimate_options */
    int no_cache;
} texres_merge_options;

/* Adds up the reports at paths[0..count) (texres_estimate_save_report
 * writes what this needs into "merge": per texture the sample counts,
 * maxima, percentile histograms and band weights by UV tile, per view the
 * same without tiles, and a fingerprint of the scene's geometry and
 * materials, its image contents and the resolved options) into one
 * estimate of scene, then chooses sizes as texres_estimate_run does: the
 * result is the estimate of all their views in the order given, bit for
 * bit (sizes, predicted MSE, per-view memory), without a pre-pass. The
 * content analysis runs again (from the cache when it has it). count 1
 * re-creates a report's estimate, e.g. to bake it (texres_bake). Fails with
 * INVALID_ARGUMENT naming the report when fingerprints differ (another
 * scene, other image contents or other options, against each other or
 * against scene), INVALID_DATA for a report without merge data or with
 * malformed data, IO when one cannot be read. opts may be NULL. Levels
 * (keep_levels) are not kept. */
TEXRES_API texres_result texres_estimate_merge(texres_scene *scene, const char *const *report_paths, int count,
                                               const texres_merge_options *opts, texres_estimate **out_est);

/* Per-view results of an estimate (views in the order estimated or merged). */
typedef struct texres_view_result {
    int camera;                   /* scene camera, or -1 (look-at, orbit, animated, framed) */
    float eye[3], forward[3], yfov;
    int width, height;            /* final render */
    int timed;                    /* as the view was given: meshes placed at `time` */
    double time;
    /* The texture memory this view alone would need: with the estimate's
     * sizing mode (content-aware: its band weights summed over UV tiles,
     * each band's detail averaged over tiles by where all views' demand
     * falls; exact for a lone view), and under the geometric rule (its own
     * maximum demand). */
    uint64_t bytes_chosen, bytes_geometric;
} texres_view_result;

TEXRES_API int texres_estimate_view_count(const texres_estimate *est);
TEXRES_API texres_result texres_estimate_get_view(const texres_estimate *est, int view, texres_view_result *out_result);
/* The view whose own size for texture id is the largest (ties: the larger
 * demand, then the first): the view that decided it; -1 when no view sees it. */
TEXRES_API int texres_estimate_decided_by(const texres_estimate *est, int texture_id);

/* ------------------------------------------------------------------ synthesis */

typedef struct texres_generator_param_info {
    const char *name;
    const char *default_value;    /* as text; never NULL */
    const char *help;             /* one line: meaning, unit, range */
} texres_generator_param_info;

/* A built-in generator. Implicit ones (noise, marble, ...) take their
 * parameters in UV units, so one parameter set gives the same picture at
 * any size, sampled finer; octaves and edges finer than about two texels of
 * the requested size are faded out rather than aliased. Every generator
 * takes `seed`. Static data: valid for the life of the process. */
typedef struct texres_generator_info {
    const char *name;             /* "noise", "marble", ..., "quilt" */
    const char *summary;
    int param_count;
    const texres_generator_param_info *params;
} texres_generator_info;

/* Number of built-in generators; texres_generator_get(0..count-1) lists them.
 * No context needed; thread-safe. */
TEXRES_API int texres_generator_count(void);
/* TEXRES_ERROR_INVALID_ARGUMENT when index is out of range. */
TEXRES_API texres_result texres_generator_get(int index, texres_generator_info *out_info);

/* Runs built-in generator `name` at width x height: out_pixels holds
 * width*height*channels floats (caller-owned), row-major, top row first,
 * texel (x, y) centred on uv ((x+0.5)/width, (y+0.5)/height); colour in
 * sRGB-encoded [0,1] (channels 1: luma, 2: luma+alpha, 3: RGB, 4: RGBA).
 * params may be NULL (count 0). Tiled over the context's threads; the
 * result is identical for any thread count. Fails with INVALID_ARGUMENT for
 * an unknown generator, key or bad value, LIMIT for a size over the
 * context's limits, IO/INVALID_DATA for an exemplar that cannot be read. */
TEXRES_API texres_result texres_synth_run(texres_context *ctx, const char *name, const texres_param *params, int param_count,
                               int width, int height, int channels, float *out_pixels);

/* ------------------------------------------------------------------ defaults */

/* What a zeroed field of an options struct resolves to, as the library
 * resolves it (the generators' parameters carry theirs in
 * texres_generator_param_info, the same way): the one source the CLI's
 * --help and the docs take defaults from; a run's resolved values are in
 * its report (texres_estimate_stats.options). */
typedef struct texres_option_info {
    /* "<struct>.<field>": "context" texres_context_options, "limits",
     * "view" texres_view, "camera" texres_camera_desc, "frames", "orbit",
     * "estimate" texres_estimate_options, "geometric" the estimate's
     * fields that resolve otherwise with size_mode TEXRES_SIZE_GEOMETRIC,
     * "render", "bake", "compare" (texres_image_compare's diff_scale);
     * per-kind fields add the kind: "estimate.sensitivity.normal". */
    const char *name;
    const char *help;             /* one line: unit or meaning */
    /* Numbers as "%g" prints them ("0.25", "1920"), enum values by their
     * CLI names ("raytrace", "target"), lists as "0,1,0". */
    char default_value[64];
} texres_option_info;

/* Number of entries; texres_option_get(0..count-1) lists them. No context
 * needed; thread-safe. */
TEXRES_API int texres_option_count(void);
/* TEXRES_ERROR_INVALID_ARGUMENT when index is out of range. */
TEXRES_API texres_result texres_option_get(int index, texres_option_info *out_info);
/* The entry called name; TEXRES_ERROR_INVALID_ARGUMENT when there is none. */
TEXRES_API texres_result texres_option_find(const char *name, texres_option_info *out_info);

/* ------------------------------------------------------------------ images */

/* A plain image in memory: 8-bit sRGB or linear data, interleaved. */
typedef struct texres_image {
    int width, height, channels;
    uint8_t *pixels;
} texres_image;

/* Writes an 8-bit PNG through a temporary file and rename. */
TEXRES_API texres_result texres_image_save_png(texres_context *ctx, const char *path, const texres_image *img);
/* Reads a PNG as 8-bit (1..4 channels; 16-bit scaled down). out->pixels is
 * allocated through the context: free with texres_image_free. */
TEXRES_API texres_result texres_image_load_png(texres_context *ctx, const char *path, texres_image *out);
/* Frees pixels from texres_image_load_png, texres_render_run or
 * texres_image_compare and zeroes img; NULL or empty does nothing. */
TEXRES_API void texres_image_free(texres_context *ctx, texres_image *img);

/* Differences between two images of the same size, on their RGB channels
 * (gray is taken as R=G=B, alpha ignored), on the 8-bit scale: MSE averaged
 * over pixels and channels (the paper's measure), PSNR = 10 log10(255^2 /
 * MSE) (INFINITY for identical images), SSIM as Wang et al. 2004 (11x11
 * Gaussian window, sigma 1.5, K1 0.01, K2 0.03, L 255, per channel, mean
 * over the positions where the whole window fits, then over channels). */
typedef struct texres_compare_result {
    int width, height;
    double mse, psnr, ssim;
    double mse_channel[3];
    int max_abs;                  /* largest |a - b| of any channel */
    double differing;             /* fraction of pixels where some channel differs */
} texres_compare_result;

/* out_diff, if not NULL, receives an RGB picture of |a - b| per channel
 * times diff_scale (0: 8), free with texres_image_free. Fails with
 * INVALID_ARGUMENT when the sizes differ. Thread-safe for distinct contexts. */
TEXRES_API texres_result texres_image_compare(texres_context *ctx, const texres_image *a, const texres_image *b, float diff_scale,
                                   texres_compare_result *out, texres_image *out_diff);

/* ------------------------------------------------------------------ render */

typedef enum texres_render_filter {
    TEXRES_RENDER_FILTER_DEFAULT = 0, /* anisotropic */
    TEXRES_RENDER_FILTER_ANISOTROPIC, /* up to 16 trilinear taps along the footprint's long axis */
    TEXRES_RENDER_FILTER_TRILINEAR,   /* isotropic: the level of the footprint's long axis */
    TEXRES_RENDER_FILTER_NEAREST,     /* level 0, nearest texel (no mip maps; for tests) */
} texres_render_filter;

typedef struct texres_render_options {
    int spp;                      /* samples per pixel; 0: 16 */
    uint32_t seed;                /* same scene, view, options and seed: same bytes, any thread count */
    int max_depth;                /* surface bounces; 0: 6 */
    const char *env_map;          /* lat-long .exr or .hdr; NULL: the built-in sky */
    float env_intensity;          /* 0: 1 */
    float exposure;               /* linear multiplier before sRGB encoding; 0: 1 */
    float clamp_indirect;         /* largest indirect sample value; 0: 10 (as Cycles); < 0: none */
    texres_render_filter filter;
    /* Texture footprint: ray differentials for `footprint` final pixels;
     * 0: 1 (a texture at one texel per pixel is enough, as the estimate
     * assumes). pbrt-v4 uses max(1/8, 1/sqrt(spp)). */
    float footprint;
    int tile_size;                /* 0: 16 */
    /* Renders as if texture t had been resized to texture_sizes[t] = {w, h}
     * ({0, 0}: as loaded) by the bake's resizer (colour in linear light,
     * normal maps renormalized, data as stored), for t < texture_size_count.
     * NULL: every texture as loaded. */
    const int (*texture_sizes)[2];
    int texture_size_count;
} texres_render_options;

typedef struct texres_render_stats {
    int width, height, spp;
    uint64_t rays;
    uint64_t texture_bytes;       /* decoded textures with their mip maps */
    double load_ms, render_ms;
} texres_render_stats;

/* Path-traces the scene from the view (the view's size is the image's)
 * into out_image (8-bit sRGB RGB, free with texres_image_free). Materials
 * are glTF metallic-roughness (GGX and Lambert, normal maps, emission,
 * thin transmission, alpha), lights are the scene's punctual lights and the
 * environment; textures are decoded from their files and mip-mapped.
 * opts may be NULL; out_stats may be NULL. Tiled over the context's
 * threads with per-pixel random numbers, so the result does not depend on
 * the thread count. Reports progress under "render". */
TEXRES_API texres_result texres_render_run(texres_scene *scene, const texres_view *view, const texres_render_options *opts,
                                texres_image *out_image, texres_render_stats *out_stats);
/* Non-zero when texres_render_run reads textures of this kind (base colour,
 * metallic-roughness, normal, emissive, transmission): the cut of any other
 * kind's texture cannot show in its pictures. */
TEXRES_API int texres_render_reads_kind(texres_kind kind);

/* ------------------------------------------------------------------ bake */

typedef enum texres_bake_filter {
    TEXRES_BAKE_FILTER_DEFAULT = 0, /* lanczos3 */
    TEXRES_BAKE_FILTER_LANCZOS3,    /* sinc windowed by sinc, radius 3 */
    TEXRES_BAKE_FILTER_KAISER,      /* sinc windowed by Kaiser (beta 6), radius 4 */
} texres_bake_filter;

typedef struct texres_bake_options {
    const char *out_dir;          /* required: the folder to create */
    int force;                    /* non-zero: replace out_dir even when it is not empty */
    int jpeg_quality;             /* colour maps (base colour, emissive, ...): 1..100; 0: 95 */
    int jpeg_data_quality;        /* the other maps (metallic-roughness, normal, occlusion, ...): 1..100; 0: 100 */
    texres_bake_filter filter;
    /* Non-zero: the normal length a shrunk normal map loses (a spread of
     * normals averaged away) widens the roughness of the metallic-roughness
     * texture of the same material (Toksvig), so shrunk normal maps do not
     * make surfaces look smoother. Materials whose two maps use different
     * UVs are left alone (with a warning). */
    int fold_normal_variance;
    const texres_report_timing *timing; /* load/total times for report.json; may be NULL */
    /* Non-zero: ignore the chosen sizes and make every texture at its
     * original (image) or reference (procedural) size, as the scene would be
     * without texres: the baseline for memory, time and quality comparisons. */
    int reference_sizes;
    /* Non-zero: images embedded in the scene (data URIs) are written as
     * files beside it instead of embedded again. */
    int external_images;
    /* lossy WebP colour maps, 1..100; 0: 90 (lossless ones stay lossless,
     * lossy data maps become lossless) */
    int webp_quality;
} texres_bake_options;

typedef struct texres_bake_stats {
    int images_resized;           /* decoded, resized (or folded) and re-encoded */
    int images_copied;            /* chosen size = original: copied byte for byte */
    int images_synthesized;       /* procedural / command textures made at their size */
    int images_shared;            /* images whose output another image's file holds */
    int images_kept;              /* of the copied: a format texres cannot decode, kept at its size */
    int roughness_folded;         /* roughness textures widened by --fold-normal-variance */
    uint64_t bytes_original, bytes_chosen; /* GPU bytes, as the estimate counts them */
    uint64_t file_bytes_out;      /* encoded image bytes written */
    double decode_ms, resize_ms, encode_ms; /* summed over worker threads */
    double synth_ms;              /* synthesis of procedural/command textures, summed over threads */
    double total_ms;
} texres_bake_stats;

/* Writes est's scene into opts->out_dir with every texture at its chosen
 * size (texres_estimate_get), plus report.json (texres_estimate_save_report):
 *  - the scene file again (.gltf or .glb) as the input's JSON text with
 *    only its image entries edited (and, where an embedded image changed,
 *    the offsets of its buffer's views): every other byte is kept. Images
 *    stay where they were: files (under their own names), data URIs, buffer
 *    views (their buffer rebuilt, nothing orphaned). External buffers are
 *    copied. A scene read from another format is written as a new .gltf
 *    (texres_scene_save) beside its images; scenes built through the API
 *    get the texture files and the report only.
 *  - images are decoded, resized for their kind (colour maps in linear
 *    light with premultiplied alpha; data maps as stored; normal maps as
 *    renormalized vectors) with Lanczos3 (or Kaiser-sinc), and re-encoded in
 *    their format (PNG -> PNG at their bit depth, JPEG -> JPEG at
 *    jpeg_quality for colour maps and jpeg_data_quality for the others,
 *    WebP -> WebP lossless or lossy as it was, lossy at webp_quality, but a
 *    lossy data map lossless); an image whose chosen size is its original is copied
 *    byte for byte; procedural textures are synthesized at their size.
 *  - output file names are the images' own base names (a suffix only on a
 *    collision), so whatever the URIs say every file lands inside out_dir.
 *  - an image texres cannot decode (KTX2) is kept at its size, and
 *    est's result for it says so (chosen = original): report.json and the
 *    results never state a size that was not written.
 *  - out_dir must not exist or be empty (force: replaced). Everything is
 *    written into "<out_dir>.tmp.<pid>" beside it and renamed at the end; on
 *    failure nothing is left at either. The input is only read.
 * Work runs on the context's threads; the output is the same for any thread
 * count. out_stats may be NULL. Reports progress under "bake". Errors name
 * the file: TEXRES_ERROR_IO (unreadable input, unwritable output),
 * TEXRES_ERROR_INVALID_DATA, TEXRES_ERROR_INVALID_ARGUMENT (a non-empty
 * out_dir without force), TEXRES_ERROR_UNSUPPORTED (an image URI that is
 * not a file). */
TEXRES_API texres_result texres_bake(texres_estimate *est, const texres_bake_options *opts, texres_bake_stats *out_stats);

#ifdef __cplusplus
}
#endif
#endif
