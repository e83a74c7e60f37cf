/* Analytic scenes for estimate tests, built through the C API: a camera at
 * the origin looking down -Z, vertical field of view 40 degrees, final
 * render 1920x1080. One final pixel at depth z spans q*z world units,
 * q = 2*tan(20 deg)/1080. */
#ifndef TEXRES_TEST_FIXTURE_H
#define TEXRES_TEST_FIXTURE_H

#include "harness.h"

#include "estimate/estimate.h"

#define W 1920
#define H 1080
#define YFOV (40.0 * M_PI / 180.0)

static inline double pixel_q(void) { return 2.0 * tan(YFOV / 2) / H; }

typedef struct fixture {
    texres_context *ctx;
    texres_scene *scene;
} fixture;

static inline fixture fixture_make(int threads)
{
    fixture f = {0};
    texres_context_options o = {.threads = threads};
    if (texres_context_create(&o, &f.ctx) != TEXRES_OK || texres_scene_create(f.ctx, &f.scene) != TEXRES_OK)
        f.scene = NULL;
    return f;
}

static inline void fixture_free(fixture *f)
{
    texres_scene_release(f->scene);
    texres_context_release(f->ctx);
}

static inline int add_texture(fixture *f, const char *name, int w, int h)
{
    texres_texture_desc d = {.source = TEXRES_SOURCE_IMAGE, .name = name, .width = w, .height = h};
    int id = -1;
    CHECK(texres_scene_add_texture(f->scene, &d, &id) == TEXRES_OK);
    return id;
}

static inline int add_material(fixture *f, int texture, texres_kind kind, const float scale[2], float rotation,
                        texres_alpha_mode alpha)
{
    texres_material_desc m = {.alpha_mode = alpha, .metallic = 0, .roughness = 1, .slot_count = 1};
    m.slots[0] = (texres_texture_slot){.texture = texture, .kind = kind, .rotation = rotation};
    if (scale) {
        m.slots[0].scale[0] = scale[0];
        m.slots[0].scale[1] = scale[1];
    }
    int id = -1;
    CHECK(texres_scene_add_material(f->scene, &m, &id) == TEXRES_OK);
    return id;
}

/* A quad with corners c[0..3] (counter-clockwise seen from its front) and
 * UVs uv[0..3], and optional vertex normals nrm[0..3], placed once with an
 * identity transform. */
static inline void add_quad_normals(fixture *f, const float c[4][3], const float uv[4][2], const float nrm[4][3],
                                    int material)
{
    float pos[12], tex[8], nn[12];
    memcpy(pos, c, sizeof pos);
    memcpy(tex, uv, sizeof tex);
    if (nrm)
        memcpy(nn, nrm, sizeof nn);
    uint32_t idx[6] = {0, 1, 2, 0, 2, 3};
    texres_mesh_desc m = {.vertex_count = 4,
                          .positions = pos,
                          .normals = nrm ? nn : NULL,
                          .uvs = {tex},
                          .index_count = 6,
                          .indices = idx,
                          .material = material};
    int mesh = -1;
    CHECK(texres_scene_add_mesh(f->scene, &m, &mesh) == TEXRES_OK);
    CHECK(texres_scene_add_instance(f->scene, mesh, NULL, NULL) == TEXRES_OK);
}

static inline void add_quad(fixture *f, const float c[4][3], const float uv[4][2], int material)
{
    add_quad_normals(f, c, uv, NULL, material);
}

/* A fronto-parallel quad at depth z covering p x p final pixels, centred at
 * screen offset (ox, oy) final pixels, with u in [0, umax], v in [0, vmax]. */
static inline void add_screen_quad(fixture *f, double z, double p, double ox, double oy, float umax, float vmax,
                            int material)
{
    double s = p * pixel_q() * z / 2, cx = ox * pixel_q() * z, cy = oy * pixel_q() * z;
    float c[4][3] = {{(float)(cx - s), (float)(cy - s), (float)-z},
                     {(float)(cx + s), (float)(cy - s), (float)-z},
                     {(float)(cx + s), (float)(cy + s), (float)-z},
                     {(float)(cx - s), (float)(cy + s), (float)-z}};
    float uv[4][2] = {{0, vmax}, {umax, vmax}, {umax, 0}, {0, 0}};
    add_quad(f, c, uv, material);
}

static inline texres_view camera_view(void)
{
    texres_view v = {.width = W, .height = H, .kind = TEXRES_VIEW_LOOKAT};
    v.lookat = (texres_camera_desc){.position = {0, 0, 0}, .target = {0, 0, -1}, .up = {0, 1, 0}, .yfov = (float)YFOV};
    return v;
}

/* The exit status ctest reads as "skipped" (SKIP_RETURN_CODE). */
#define TEST_SKIPPED 77

/* TEXRES_TEST_METHOD=raster runs the same cases on the raster pre-pass
 * (tests/cases_estimate.cmake); where no EGL display can be had they are
 * skipped, saying why. */
static inline bool run(fixture *f, texres_estimate_options *o, texres_estimate **est)
{
    texres_view v = camera_view();
    const char *method = getenv("TEXRES_TEST_METHOD");
    if (method && !strcmp(method, "raster") && o->method == TEXRES_METHOD_DEFAULT)
        o->method = TEXRES_METHOD_RASTER;
    texres_result r = texres_estimate_run(f->scene, &v, 1, o, est);
    if (r == TEXRES_ERROR_BACKEND && o->method == TEXRES_METHOD_RASTER &&
        strstr(texres_context_error(f->ctx), "no EGL display")) {
        fprintf(stderr, "SKIP: %s\n", texres_context_error(f->ctx));
        exit(TEST_SKIPPED);
    }
    if (r != TEXRES_OK)
        fprintf(stderr, "estimate failed: %s\n", texres_context_error(f->ctx));
    return r == TEXRES_OK;
}

static inline texres_texture_result result_of(texres_estimate *est, int id)
{
    texres_texture_result r = {0};
    CHECK(texres_estimate_get(est, id, &r) == TEXRES_OK);
    return r;
}


#endif
