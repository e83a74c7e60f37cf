/* Many views: animated cameras against hand-computed node transforms (all
 * three interpolations, a parent chain), frame times, orbits that cover the
 * bounds, and the merge of reports: two halves of a camera path merged
 * equal the estimate over the whole path, bit for bit. */
#include "harness.h"
#include "texres/texres.h"

#include <sys/stat.h>

/* ---- a small animated glTF, written here */

static void put_f(uint8_t *buf, size_t *at, const float *v, int n)
{
    memcpy(buf + *at, v, (size_t)n * sizeof(float));
    *at += (size_t)n * sizeof(float);
}

/* root (translation LINEAR, scale STEP) -> arm (rotation LINEAR, translation
 * CUBICSPLINE) -> camera node (rest translation 0,1,0); a triangle beside. */
static bool write_animated(const char *dir, char *path, size_t n, const char *interp_rot)
{
    uint8_t bin[512];
    size_t at = 0;
    const float s45 = (float)sin(M_PI / 4), c45 = (float)cos(M_PI / 4);
    float times2[] = {0, 2}, tr[] = {0, 0, 0, 4, 0, 0}, times_step[] = {0, 1}, sc[] = {1, 1, 1, 2, 2, 2};
    float rot[] = {0, 0, 0, 1, 0, s45, 0, c45};
    float cub[] = {0, 0, 0, 0, 0, 1, 1, 0, 0, /* key 0: in, value, out */ 0, 0, 0, 0, 2, 1, 0, 0, 0};
    float tri[] = {-1, -1, -5, 1, -1, -5, 0, 1, -5};
    size_t off[7];
    off[0] = at, put_f(bin, &at, times2, 2);
    off[1] = at, put_f(bin, &at, tr, 6);
    off[2] = at, put_f(bin, &at, times_step, 2);
    off[3] = at, put_f(bin, &at, sc, 6);
    off[4] = at, put_f(bin, &at, rot, 8);
    off[5] = at, put_f(bin, &at, cub, 18);
    off[6] = at, put_f(bin, &at, tri, 9);
    char p[512];
    snprintf(p, sizeof p, "%s/anim.bin", dir);
    if (!test_write_file(p, bin, at))
        return false;
    char json[4096];
    snprintf(json, sizeof json,
             "{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[0,3]}],"
             "\"nodes\":[{\"children\":[1]},{\"children\":[2]},{\"camera\":0,\"translation\":[0,1,0]},{\"mesh\":0}],"
             "\"cameras\":[{\"type\":\"perspective\",\"perspective\":{\"yfov\":0.8,\"znear\":0.1}}],"
             "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":6}}]}],"
             "\"buffers\":[{\"uri\":\"anim.bin\",\"byteLength\":%zu}],"
             "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":8},{\"buffer\":0,\"byteOffset\":%zu,"
             "\"byteLength\":24},{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":8},{\"buffer\":0,\"byteOffset\":%zu,"
             "\"byteLength\":24},{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":32},{\"buffer\":0,\"byteOffset\":%zu,"
             "\"byteLength\":72},{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":36}],"
             "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\",\"min\":[0],"
             "\"max\":[2]},{\"bufferView\":1,\"componentType\":5126,\"count\":2,\"type\":\"VEC3\"},"
             "{\"bufferView\":2,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\",\"min\":[0],\"max\":[1]},"
             "{\"bufferView\":3,\"componentType\":5126,\"count\":2,\"type\":\"VEC3\"},"
             "{\"bufferView\":4,\"componentType\":5126,\"count\":2,\"type\":\"VEC4\"},"
             "{\"bufferView\":5,\"componentType\":5126,\"count\":6,\"type\":\"VEC3\"},"
             "{\"bufferView\":6,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\",\"min\":[-1,-1,-5],"
             "\"max\":[1,1,-5]}],"
             "\"animations\":[{\"samplers\":[{\"input\":0,\"output\":1},{\"input\":2,\"output\":3,"
             "\"interpolation\":\"STEP\"},{\"input\":0,\"output\":4,\"interpolation\":\"%s\"},{\"input\":0,\"output\":5,"
             "\"interpolation\":\"CUBICSPLINE\"}],\"channels\":[{\"sampler\":0,\"target\":{\"node\":0,\"path\":"
             "\"translation\"}},{\"sampler\":1,\"target\":{\"node\":0,\"path\":\"scale\"}},{\"sampler\":2,\"target\":"
             "{\"node\":1,\"path\":\"rotation\"}},{\"sampler\":3,\"target\":{\"node\":1,\"path\":\"translation\"}}]}]}",
             at, off[0], off[1], off[2], off[3], off[4], off[5], off[6], interp_rot);
    snprintf(path, n, "%s/anim.gltf", dir);
    return test_write_file(path, json, strlen(json));
}

/* The camera by hand: world = T(root) S(root) T(arm) R(arm) T(0,1,0). */
static void expected_camera(double t, bool step_rot, double pos[3], double fwd[3])
{
    double tc = t < 0 ? 0 : t > 2 ? 2 : t;
    double x0 = 2 * tc;                       /* LINEAR 0 -> 4 over [0, 2] */
    double s0 = t < 1 ? 1 : 2;                /* STEP: key 0 until t = 1 */
    double th = step_rot ? (t < 2 ? 0 : M_PI / 2) : M_PI / 2 * tc / 2; /* slerp about Y: the angle is linear */
    double s = tc / 2, td = 2, s2 = s * s, s3 = s2 * s;
    double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2;
    /* v0 (0,0,1), out-tangent b0 (1,0,0), v1 (0,2,1), in-tangent a1 0 */
    double arm[3] = {h10 * td * 1, h01 * 2, h00 * 1 + h01 * 1};
    /* R_y(th) leaves (0,1,0) alone */
    pos[0] = x0 + s0 * arm[0];
    pos[1] = s0 * (arm[1] + 1);
    pos[2] = s0 * arm[2];
    fwd[0] = -sin(th);
    fwd[1] = 0;
    fwd[2] = -cos(th);
}

static void check_camera_at(texres_scene *scene, double t, bool step_rot)
{
    texres_camera_desc c;
    REQUIRE(texres_scene_get_camera_at(scene, 0, t, &c) == TEXRES_OK);
    double pos[3], fwd[3], d[3], dl = 0;
    expected_camera(t, step_rot, pos, fwd);
    for (int a = 0; a < 3; a++) {
        CHECK_NEAR(c.position[a], pos[a], 1e-5);
        d[a] = (double)c.target[a] - c.position[a];
        dl += d[a] * d[a];
    }
    for (int a = 0; a < 3; a++)
        CHECK_NEAR(d[a] / sqrt(dl), fwd[a], 1e-5);
    CHECK_NEAR(c.up[0], 0, 1e-5);
    CHECK_NEAR(c.up[1], 1, 1e-5);
    CHECK_NEAR(c.up[2], 0, 1e-5);
    CHECK_NEAR(c.yfov, 0.8, 1e-6);
}

static void animated_camera_matches_hand(void)
{
    texres_context *ctx;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    char path[512];
    REQUIRE(write_animated(test_tmpdir(), path, sizeof path, "LINEAR"));
    texres_scene *scene;
    REQUIRE(texres_scene_load(ctx, path, NULL, &scene) == TEXRES_OK);
    double a, b;
    texres_scene_get_animation_range(scene, &a, &b);
    CHECK_NEAR(a, 0, 0);
    CHECK_NEAR(b, 2, 0);
    /* before the clip, inside (both sides of the step), on a key, after */
    const double times[] = {-1, 0, 0.25, 0.5, 0.999, 1.0, 1.3, 1.75, 2, 3};
    for (size_t i = 0; i < sizeof times / sizeof times[0]; i++)
        check_camera_at(scene, times[i], false);
    /* the loaded camera is the rest pose: no animation applied */
    texres_camera_desc rest;
    REQUIRE(texres_scene_get_camera(scene, 0, &rest) == TEXRES_OK);
    CHECK_NEAR(rest.position[1], 1, 1e-6);
    CHECK_NEAR(rest.position[2], 0, 1e-6);
    /* views of the camera at frame times */
    texres_frames_options fo = {.frames = 5};
    double ft[5];
    int n;
    REQUIRE(texres_scene_frame_times(scene, &fo, ft, 5, &n) == TEXRES_OK);
    CHECK_EQ_INT(n, 5);
    for (int i = 0; i < 5; i++)
        CHECK_NEAR(ft[i], 0.5 * i, 1e-12);
    texres_view v[5];
    REQUIRE(texres_view_animation(scene, 0, ft, 5, 64, 32, v) == TEXRES_OK);
    for (int i = 0; i < 5; i++) {
        double pos[3], fwd[3];
        expected_camera(ft[i], false, pos, fwd);
        CHECK_EQ_INT(v[i].kind, TEXRES_VIEW_LOOKAT);
        CHECK_EQ_INT(v[i].width, 64);
        CHECK_NEAR(v[i].lookat.position[0], pos[0], 1e-5);
        CHECK_NEAR(v[i].lookat.position[2], pos[2], 1e-5);
    }
    texres_frames_options fps = {.fps = 4, .start = 0.5, .end = 1.5};
    REQUIRE(texres_scene_frame_times(scene, &fps, NULL, 0, &n) == TEXRES_OK);
    CHECK_EQ_INT(n, 5); /* 0.5, 0.75, 1, 1.25, 1.5 */
    texres_frames_options backwards = {.start = 2, .end = 1};
    CHECK(texres_scene_frame_times(scene, &backwards, NULL, 0, &n) == TEXRES_ERROR_INVALID_ARGUMENT);
    texres_scene_release(scene);

    /* STEP on the rotation: held at key 0 until the clip's end */
    REQUIRE(write_animated(test_tmpdir(), path, sizeof path, "STEP"));
    REQUIRE(texres_scene_load(ctx, path, NULL, &scene) == TEXRES_OK);
    check_camera_at(scene, 1.5, true);
    check_camera_at(scene, 2.5, true);
    texres_scene_release(scene);
    texres_context_release(ctx);
}

/* A sampler's output count must match its input: refused with the path. */
static void animation_checked(void)
{
    texres_context *ctx;
    texres_context_options co = {.log_level = TEXRES_LOG_ERROR};
    REQUIRE(texres_context_create(&co, &ctx) == TEXRES_OK);
    char path[512];
    REQUIRE(write_animated(test_tmpdir(), path, sizeof path, "CUBICSPLINE")); /* 2 rotations, CUBICSPLINE needs 6 */
    texres_scene *scene = NULL;
    CHECK(texres_scene_load(ctx, path, NULL, &scene) == TEXRES_ERROR_INVALID_DATA);
    CHECK(strstr(texres_context_error(ctx), "anim.gltf") != NULL);
    CHECK(strstr(texres_context_error(ctx), "output accessor 4") != NULL);
    texres_scene_release(scene);
    REQUIRE(write_animated(test_tmpdir(), path, sizeof path, "SMOOTH"));
    CHECK(texres_scene_load(ctx, path, NULL, &scene) == TEXRES_ERROR_INVALID_DATA);
    texres_context_release(ctx);
}

/* A textured 2 x 2 quad whose node moves from z = -8 (t = 0) to z = -4
 * (t = 1), rest at z = -6, and a camera at the origin looking down -Z. */
static bool write_moving_quad(const char *dir, char *path, size_t n)
{
    uint8_t px[16 * 16 * 3];
    memset(px, 128, sizeof px);
    texres_context *ctx;
    if (texres_context_create(NULL, &ctx) != TEXRES_OK)
        return false;
    char p[512];
    snprintf(p, sizeof p, "%s/quad.png", dir);
    texres_image img = {.width = 16, .height = 16, .channels = 3, .pixels = px};
    bool ok = texres_image_save_png(ctx, p, &img) == TEXRES_OK;
    texres_context_release(ctx);
    uint8_t bin[256];
    size_t at = 0;
    float pos[] = {-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0}, uv[] = {0, 1, 1, 1, 1, 0, 0, 0};
    uint32_t idx[] = {0, 1, 2, 0, 2, 3};
    float times[] = {0, 1}, tr[] = {0, 0, -8, 0, 0, -4};
    put_f(bin, &at, pos, 12);
    put_f(bin, &at, uv, 8);
    memcpy(bin + at, idx, sizeof idx);
    at += sizeof idx;
    put_f(bin, &at, times, 2);
    put_f(bin, &at, tr, 6);
    snprintf(p, sizeof p, "%s/quad.bin", dir);
    ok = ok && test_write_file(p, bin, at);
    const char *json =
        "{\"asset\":{\"version\":\"2.0\"},\"scenes\":[{\"nodes\":[0,1]}],"
        "\"nodes\":[{\"camera\":0},{\"mesh\":0,\"translation\":[0,0,-6]}],"
        "\"cameras\":[{\"type\":\"perspective\",\"perspective\":{\"yfov\":0.8,\"znear\":0.1}}],"
        "\"images\":[{\"uri\":\"quad.png\"}],\"textures\":[{\"source\":0}],"
        "\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0}}}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":1},\"indices\":2,\"material\":0}]}],"
        "\"buffers\":[{\"uri\":\"quad.bin\",\"byteLength\":136}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":48},{\"buffer\":0,\"byteOffset\":48,"
        "\"byteLength\":32},{\"buffer\":0,\"byteOffset\":80,\"byteLength\":24},{\"buffer\":0,\"byteOffset\":104,"
        "\"byteLength\":8},{\"buffer\":0,\"byteOffset\":112,\"byteLength\":24}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\",\"min\":[-1,-1,0],"
        "\"max\":[1,1,0]},{\"bufferView\":1,\"componentType\":5126,\"count\":4,\"type\":\"VEC2\"},"
        "{\"bufferView\":2,\"componentType\":5125,\"count\":6,\"type\":\"SCALAR\"},"
        "{\"bufferView\":3,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\",\"min\":[0],\"max\":[1]},"
        "{\"bufferView\":4,\"componentType\":5126,\"count\":2,\"type\":\"VEC3\"}],"
        "\"animations\":[{\"samplers\":[{\"input\":3,\"output\":4}],"
        "\"channels\":[{\"sampler\":0,\"target\":{\"node\":1,\"path\":\"translation\"}}]}]}";
    if (at != 136)
        return false;
    snprintf(path, n, "%s/quad.gltf", dir);
    return ok && test_write_file(path, json, strlen(json));
}

/* A mesh on an animated node is where its node is at the view's time. */
static void animated_mesh_moves(void)
{
    texres_context *ctx;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    char path[512];
    REQUIRE(write_moving_quad(test_tmpdir(), path, sizeof path));
    texres_scene *scene;
    REQUIRE(texres_scene_load(ctx, path, NULL, &scene) == TEXRES_OK);
    double times[3] = {0, 1, 0.5};
    texres_view v[4];
    REQUIRE(texres_view_animation(scene, 0, times, 3, 320, 180, v) == TEXRES_OK);
    v[3] = (texres_view){.width = 320, .height = 180}; /* untimed: the rest pose, z = -6 */
    const double dist[4] = {8, 4, 6, 6};
    texres_estimate_options eo = {.size_mode = TEXRES_SIZE_GEOMETRIC, .prepass_scale = 1};
    for (int i = 0; i < 4; i++) {
        texres_estimate *est;
        REQUIRE(texres_estimate_run(scene, v + i, 1, &eo, &est) == TEXRES_OK);
        texres_texture_result r;
        texres_estimate_get(est, 0, &r);
        /* a fronto-parallel quad of side 2 at distance d: 180 / (d tan(0.4)) texels per UV unit */
        double want = 180 / (dist[i] * tan(0.4));
        CHECK_REL(r.density[0], want, 0.02);
        CHECK_REL(r.density[1], want, 0.02);
        texres_estimate_release(est);
    }
    /* all four in one run, in an order that moves the quad back and forth:
     * the union is the nearest, and each view's own demand is its own */
    texres_estimate *est;
    REQUIRE(texres_estimate_run(scene, v, 4, &eo, &est) == TEXRES_OK);
    texres_texture_result r;
    texres_estimate_get(est, 0, &r);
    CHECK_REL(r.density[0], 180 / (4 * tan(0.4)), 0.02);
    CHECK_EQ_INT(texres_estimate_decided_by(est, 0), 1);
    texres_view_result vr;
    REQUIRE(texres_estimate_get_view(est, 0, &vr) == TEXRES_OK);
    CHECK_EQ_INT(vr.timed, 1);
    texres_estimate_release(est);
    texres_scene_release(scene);
    texres_context_release(ctx);
}

/* ---- orbits */

static void orbit_covers_bounds(void)
{
    texres_context *ctx;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    texres_scene *scene;
    REQUIRE(texres_scene_create(ctx, &scene) == TEXRES_OK);
    /* a long thin box, off the origin */
    float lo[3] = {2, -1, 5}, hi[3] = {12, 0.5f, 6};
    float pos[8 * 3];
    for (int k = 0; k < 8; k++)
        for (int a = 0; a < 3; a++)
            pos[3 * k + a] = k >> a & 1 ? hi[a] : lo[a];
    uint32_t idx[] = {0, 1, 3, 0, 3, 2, 4, 6, 7, 4, 7, 5, 0, 4, 5, 0, 5, 1, 2, 3, 7, 2, 7, 6, 0, 2, 6, 0, 6, 4, 1, 5, 7, 1, 7, 3};
    texres_mesh_desc md = {.vertex_count = 8, .positions = pos, .index_count = 36, .indices = idx, .material = -1};
    int mesh;
    REQUIRE(texres_scene_add_mesh(scene, &md, &mesh) == TEXRES_OK);
    REQUIRE(texres_scene_add_instance(scene, mesh, NULL, NULL) == TEXRES_OK);
    const float bands[][2] = {{0, 0}, {-30, 60}, {10, 10}};
    for (int b = 0; b < 3; b++) {
        texres_orbit_options o = {.count = 12, .elevation_min = bands[b][0], .elevation_max = bands[b][1],
                                  .width = 400, .height = 100};
        texres_view v[12];
        REQUIRE(texres_view_orbit(scene, &o, v) == TEXRES_OK);
        for (int i = 0; i < 12; i++) {
            const texres_camera_desc *c = &v[i].lookat;
            CHECK_EQ_INT(v[i].kind, TEXRES_VIEW_LOOKAT);
            double f[3], r[3], u[3], fl = 0;
            for (int a = 0; a < 3; a++) {
                f[a] = (double)c->target[a] - c->position[a];
                fl += f[a] * f[a];
                CHECK_NEAR(c->target[a], 0.5 * (lo[a] + hi[a]), 1e-5); /* looks at the centre */
            }
            fl = sqrt(fl);
            for (int a = 0; a < 3; a++)
                f[a] /= fl;
            double el = asin(-f[1]) * 180 / M_PI; /* the eye's elevation above the centre */
            CHECK(el >= bands[b][0] - 1e-3 && el <= bands[b][1] + 1e-3);
            /* right = f x up, up' = right x f */
            r[0] = -f[2], r[1] = 0, r[2] = f[0];
            double rl = sqrt(r[0] * r[0] + r[2] * r[2]);
            r[0] /= rl, r[2] /= rl;
            u[0] = r[1] * f[2] - r[2] * f[1], u[1] = r[2] * f[0] - r[0] * f[2], u[2] = r[0] * f[1] - r[1] * f[0];
            double ty = tan(0.6911 / 2), tx = ty * 400 / 100;
            for (int k = 0; k < 8; k++) {
                double p[3], z = 0, x = 0, y = 0;
                for (int a = 0; a < 3; a++) {
                    p[a] = (k >> a & 1 ? hi[a] : lo[a]) - c->position[a];
                    z += p[a] * f[a];
                    x += p[a] * r[a];
                    y += p[a] * u[a];
                }
                CHECK(z > 0);
                CHECK(fabs(x / z) <= tx);
                CHECK(fabs(y / z) <= ty);
            }
        }
    }
    /* the views run: every one sees the box */
    texres_orbit_options o = {.count = 4, .elevation_min = 20, .elevation_max = 20, .width = 64, .height = 36};
    texres_view v[4];
    REQUIRE(texres_view_orbit(scene, &o, v) == TEXRES_OK);
    texres_estimate *est;
    texres_estimate_options eo = {.size_mode = TEXRES_SIZE_GEOMETRIC, .prepass_scale = 1};
    REQUIRE(texres_estimate_run(scene, v, 4, &eo, &est) == TEXRES_OK);
    CHECK_EQ_INT(texres_estimate_view_count(est), 4);
    texres_estimate_stats st;
    texres_estimate_get_stats(est, &st);
    CHECK(st.hits > 4 * 64 * 36 / 20);
    texres_estimate_release(est);
    texres_orbit_options bad = {.count = 3, .elevation_min = 50, .elevation_max = 10};
    CHECK(texres_view_orbit(scene, &bad, v) == TEXRES_ERROR_INVALID_ARGUMENT);
    texres_scene_release(scene);
    texres_context_release(ctx);
}

/* ---- merge */

static void check_same(texres_estimate *a, texres_estimate *b)
{
    REQUIRE(texres_estimate_texture_count(a) == texres_estimate_texture_count(b));
    for (int t = 0; t < texres_estimate_texture_count(a); t++) {
        texres_texture_result x, y;
        texres_estimate_get(a, t, &x);
        texres_estimate_get(b, t, &y);
        CHECK_EQ_INT(x.chosen[0], y.chosen[0]);
        CHECK_EQ_INT(x.chosen[1], y.chosen[1]);
        CHECK_EQ_INT(x.geometric[0], y.geometric[0]);
        CHECK_EQ_INT(x.geometric[1], y.geometric[1]);
        CHECK_EQ_INT(x.samples, y.samples);
        CHECK_EQ_INT(x.analyzed, y.analyzed);
        CHECK(memcmp(&x.density, &y.density, sizeof x.density) == 0);           /* bit for bit */
        CHECK(memcmp(&x.predicted_mse, &y.predicted_mse, sizeof(double)) == 0); /* bit for bit */
        CHECK_EQ_INT(texres_estimate_decided_by(a, t), texres_estimate_decided_by(b, t));
    }
    texres_estimate_stats sa, sb;
    texres_estimate_get_stats(a, &sa);
    texres_estimate_get_stats(b, &sb);
    CHECK_EQ_INT(sa.bytes_chosen, sb.bytes_chosen);
    CHECK(memcmp(&sa.predicted_mse, &sb.predicted_mse, sizeof(double)) == 0);
    CHECK_EQ_INT(sa.rays, sb.rays);
    CHECK_EQ_INT(sa.views, sb.views);
    REQUIRE(texres_estimate_view_count(a) == texres_estimate_view_count(b));
    for (int v = 0; v < texres_estimate_view_count(a); v++) {
        texres_view_result x, y;
        texres_estimate_get_view(a, v, &x);
        texres_estimate_get_view(b, v, &y);
        CHECK_EQ_INT(x.bytes_chosen, y.bytes_chosen);
        CHECK_EQ_INT(x.bytes_geometric, y.bytes_geometric);
        CHECK(memcmp(x.eye, y.eye, sizeof x.eye) == 0);
    }
}

/* A camera path over ToyCar (an orbit that climbs), split in two halves,
 * each estimated alone and saved; the merge of the two reports is the
 * estimate of the whole path. */
static void merge_halves(texres_estimate_options eo)
{
    texres_context *ctx;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    char path[1024], ra[600], rb[600], rc[600];
    snprintf(path, sizeof path, "%s/scenes/ToyCar/glTF/ToyCar.gltf", test_shared_dir());
    texres_scene *scene;
    REQUIRE(texres_scene_load(ctx, path, NULL, &scene) == TEXRES_OK);
    texres_orbit_options o = {.count = 6, .elevation_min = 5, .elevation_max = 50, .width = 320, .height = 180,
                              .distance = 0.25f};
    texres_view v[6];
    REQUIRE(texres_view_orbit(scene, &o, v) == TEXRES_OK);
    texres_estimate *whole, *half, *merged;
    REQUIRE(texres_estimate_run(scene, v, 6, &eo, &whole) == TEXRES_OK);
    snprintf(ra, sizeof ra, "%s/a.json", test_tmpdir());
    snprintf(rb, sizeof rb, "%s/b.json", test_tmpdir());
    snprintf(rc, sizeof rc, "%s/c.json", test_tmpdir());
    REQUIRE(texres_estimate_run(scene, v, 3, &eo, &half) == TEXRES_OK);
    REQUIRE(texres_estimate_save_report(half, ra, NULL) == TEXRES_OK);
    texres_estimate_release(half);
    REQUIRE(texres_estimate_run(scene, v + 3, 3, &eo, &half) == TEXRES_OK);
    REQUIRE(texres_estimate_save_report(half, rb, NULL) == TEXRES_OK);
    texres_estimate_release(half);
    const char *paths[] = {ra, rb};
    REQUIRE(texres_estimate_merge(scene, paths, 2, NULL, &merged) == TEXRES_OK);
    check_same(whole, merged);
    /* the merged report merges again (with itself as the only part): the same */
    REQUIRE(texres_estimate_save_report(merged, rc, NULL) == TEXRES_OK);
    texres_estimate_release(merged);
    const char *again[] = {rc};
    REQUIRE(texres_estimate_merge(scene, again, 1, NULL, &merged) == TEXRES_OK);
    check_same(whole, merged);
    texres_estimate_release(merged);

    /* other options: refused, naming the report */
    texres_estimate_options other = eo;
    other.min_size = eo.min_size ? eo.min_size * 2 : 64;
    REQUIRE(texres_estimate_run(scene, v, 1, &other, &half) == TEXRES_OK);
    REQUIRE(texres_estimate_save_report(half, rc, NULL) == TEXRES_OK);
    texres_estimate_release(half);
    const char *mixed[] = {ra, rc};
    CHECK(texres_estimate_merge(scene, mixed, 2, NULL, &merged) == TEXRES_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(texres_context_error(ctx), "c.json: made with other options") != NULL);
    texres_estimate_release(whole);
    texres_scene_release(scene);
    texres_context_release(ctx);
}

static void merge_halves_content(void) { merge_halves((texres_estimate_options){0}); }

static void merge_halves_percentile(void)
{
    merge_halves((texres_estimate_options){.size_mode = TEXRES_SIZE_GEOMETRIC, .percentile = 90});
}

/* Another scene's report, or one whose images changed, is refused. */
static void merge_refuses_other_scene(void)
{
    texres_context *ctx;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    char path[1024], cp[512], ra[600], rb[600], cmd[4096];
    snprintf(path, sizeof path, "%s/scenes/ToyCar/glTF", test_shared_dir());
    snprintf(cp, sizeof cp, "%s/toycar", test_tmpdir());
    snprintf(cmd, sizeof cmd, "cp -r '%s' '%s' && printf x >> '%s/Fabric_occlusion.png'", path, cp, cp);
    REQUIRE(system(cmd) == 0);
    texres_estimate_options eo = {.size_mode = TEXRES_SIZE_GEOMETRIC};
    texres_view v = {.width = 160, .height = 90};
    texres_scene *orig, *changed;
    texres_estimate *est;
    snprintf(path, sizeof path, "%s/scenes/ToyCar/glTF/ToyCar.gltf", test_shared_dir());
    REQUIRE(texres_scene_load(ctx, path, NULL, &orig) == TEXRES_OK);
    snprintf(path, sizeof path, "%s/ToyCar.gltf", cp);
    REQUIRE(texres_scene_load(ctx, path, NULL, &changed) == TEXRES_OK);
    snprintf(ra, sizeof ra, "%s/orig.json", test_tmpdir());
    snprintf(rb, sizeof rb, "%s/changed.json", test_tmpdir());
    REQUIRE(texres_estimate_run(orig, &v, 1, &eo, &est) == TEXRES_OK);
    REQUIRE(texres_estimate_save_report(est, ra, NULL) == TEXRES_OK);
    texres_estimate_release(est);
    REQUIRE(texres_estimate_run(changed, &v, 1, &eo, &est) == TEXRES_OK);
    REQUIRE(texres_estimate_save_report(est, rb, NULL) == TEXRES_OK);
    texres_estimate_release(est);
    const char *both[] = {ra, rb};
    CHECK(texres_estimate_merge(orig, both, 2, NULL, &est) == TEXRES_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(texres_context_error(ctx), "changed.json: made with other image contents") != NULL);
    /* a report against a scene whose images are not the ones it was made of */
    const char *one[] = {ra};
    CHECK(texres_estimate_merge(changed, one, 1, NULL, &est) == TEXRES_ERROR_INVALID_ARGUMENT);
    /* a report of another scene */
    texres_scene *other;
    snprintf(path, sizeof path, "%s/anim_other.gltf", test_tmpdir());
    char gl[512];
    REQUIRE(write_animated(test_tmpdir(), gl, sizeof gl, "LINEAR"));
    REQUIRE(texres_scene_load(ctx, gl, NULL, &other) == TEXRES_OK);
    CHECK(texres_estimate_merge(other, one, 1, NULL, &est) != TEXRES_OK);
    texres_scene_release(other);
    /* not a report, or a truncated one */
    snprintf(rb, sizeof rb, "%s/junk.json", test_tmpdir());
    REQUIRE(test_write_file(rb, "{\"merge\":{\"version\":1,\"data\":\"", 30));
    const char *junk[] = {rb};
    CHECK(texres_estimate_merge(orig, junk, 1, NULL, &est) == TEXRES_ERROR_INVALID_DATA);
    CHECK(strstr(texres_context_error(ctx), "junk.json") != NULL);
    texres_scene_release(orig);
    texres_scene_release(changed);
    texres_context_release(ctx);
}

/* A lone view's own memory is the estimate's; with many views the most any
 * view needs alone is at most what serves them all (geometric rule: each
 * texture's all-view size is the largest of the views'). */
static void per_view_memory(void)
{
    texres_context *ctx;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    char path[1024];
    snprintf(path, sizeof path, "%s/scenes/ToyCar/glTF/ToyCar.gltf", test_shared_dir());
    texres_scene *scene;
    REQUIRE(texres_scene_load(ctx, path, NULL, &scene) == TEXRES_OK);
    texres_view v[8];
    for (int i = 0; i < 8; i++)
        v[i] = (texres_view){.width = 320, .height = 180, .kind = TEXRES_VIEW_CAMERA, .camera = i};
    texres_estimate_options eo = {.size_mode = TEXRES_SIZE_GEOMETRIC};
    texres_estimate *all, *one;
    REQUIRE(texres_estimate_run(scene, v, 8, &eo, &all) == TEXRES_OK);
    texres_estimate_stats st;
    texres_estimate_get_stats(all, &st);
    for (int i = 0; i < 8; i++) {
        texres_view_result vr, lone;
        REQUIRE(texres_estimate_get_view(all, i, &vr) == TEXRES_OK);
        CHECK(vr.bytes_geometric <= st.bytes_chosen);
        CHECK_EQ_INT(vr.camera, i);
        REQUIRE(texres_estimate_run(scene, v + i, 1, &eo, &one) == TEXRES_OK);
        texres_estimate_get_view(one, 0, &lone);
        CHECK_EQ_INT(vr.bytes_geometric, lone.bytes_chosen);
        /* the view that decided a texture gives it its all-view size alone */
        for (int t = 0; t < texres_estimate_texture_count(all); t++) {
            texres_texture_result x, y;
            texres_estimate_get(all, t, &x);
            texres_estimate_get(one, t, &y);
            if (texres_estimate_decided_by(all, t) == i) {
                CHECK_EQ_INT(x.chosen[0], y.chosen[0]);
                CHECK_EQ_INT(x.chosen[1], y.chosen[1]);
            }
            CHECK((uint64_t)y.chosen[0] * y.chosen[1] <= (uint64_t)x.chosen[0] * x.chosen[1]);
        }
        texres_estimate_release(one);
    }
    texres_estimate_release(all);
    texres_scene_release(scene);
    texres_context_release(ctx);
}

TEST_MAIN(TEST_CASE(animated_camera_matches_hand), TEST_CASE(animation_checked), TEST_CASE(animated_mesh_moves), TEST_CASE(orbit_covers_bounds),
          TEST_CASE(merge_halves_content), TEST_CASE(merge_halves_percentile), TEST_CASE(merge_refuses_other_scene),
          TEST_CASE(per_view_memory))
