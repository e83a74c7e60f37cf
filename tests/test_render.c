/* The verification renderer (texres_render_run, texres render): the same
 * bytes for any thread count and the same seed; a renderer that sees
 * texture resolution (a texture cut 8x costs more MSE than one cut 2x);
 * environment maps (.hdr radiance lands in the background exactly; the
 * shared .exr maps load); KHR_lights_punctual lights from a glTF file give
 * the radiance of a Lambert + GGX plane (within 3 of 255); the CLI and
 * texres experiment. Tiny
 * images, few samples: the whole module runs in seconds. */
#include "harness.h"

#include "texres/texres.h"

#include <stdint.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

/* Stripes of 7 to 41 cycles per texture: under the picture's Nyquist
 * limit (48 cycles over 96 pixels) and a half-size texture's (64), above an
 * eighth's (16). Plus a little per-texel noise. */
static int stripes_texture(void *user, int w, int h, int channels, float *out)
{
    (void)user;
    uint32_t s = 12345;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            s = s * 1664525u + 1013904223u;
            double u = (x + 0.5) / w, v = (y + 0.5) / h, n = ((s >> 8) & 255) / 255.0 - 0.5;
            double g = 0.5 + 0.18 * sin(2 * M_PI * 23 * u) + 0.18 * sin(2 * M_PI * 41 * v) +
                       0.1 * sin(2 * M_PI * 7 * (u + v)) + 0.04 * n;
            for (int c = 0; c < channels; c++)
                out[((size_t)y * w + x) * channels + c] = c == 3 ? 1.0f : (float)(g * (0.7 + 0.15 * c));
        }
    return 0;
}

/* A 2x2 quad at z facing +z, of material mat, in scene. */
static void add_quad_at(texres_scene *scene, int mat, float z)
{
    float pos[12] = {-1, -1, z, 1, -1, z, 1, 1, z, -1, 1, z}, nrm[12] = {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1};
    float uv[8] = {0, 1, 1, 1, 1, 0, 0, 0};
    uint32_t idx[6] = {0, 1, 2, 0, 2, 3};
    texres_mesh_desc m = {.vertex_count = 4,
                          .positions = pos,
                          .normals = nrm,
                          .uvs = {uv},
                          .index_count = 6,
                          .indices = idx,
                          .material = mat};
    int mesh = -1;
    CHECK(texres_scene_add_mesh(scene, &m, &mesh) == TEXRES_OK);
    CHECK(texres_scene_add_instance(scene, mesh, NULL, NULL) == TEXRES_OK);
}

/* The quad at z = -1: seen from the origin with a 90 degree field of view
 * it fills the picture. */
static void add_quad(texres_scene *scene, int mat) { add_quad_at(scene, mat, -1); }

/* The quad with a 256x256 striped base colour. */
static texres_scene *stripes_quad_scene(texres_context *ctx)
{
    texres_scene *scene = NULL;
    if (texres_scene_create(ctx, &scene) != TEXRES_OK)
        return NULL;
    texres_texture_desc td = {.source = TEXRES_SOURCE_PROCEDURAL, .name = "stripes", .width = 256, .height = 256,
                              .synthesize = stripes_texture};
    int tex = -1, mat = -1;
    CHECK(texres_scene_add_texture(scene, &td, &tex) == TEXRES_OK);
    texres_material_desc md = {.metallic = 0, .roughness = 0.8f, .slot_count = 1};
    md.slots[0] = (texres_texture_slot){.texture = tex, .kind = TEXRES_KIND_BASE_COLOR};
    CHECK(texres_scene_add_material(scene, &md, &mat) == TEXRES_OK);
    add_quad(scene, mat);
    return scene;
}

static texres_view quad_view(int w, int h)
{
    texres_view v = {.width = w, .height = h, .kind = TEXRES_VIEW_LOOKAT};
    v.lookat = (texres_camera_desc){.position = {0, 0, 0}, .target = {0, 0, -1}, .yfov = (float)(M_PI / 2)};
    return v;
}

static double mse(const texres_image *a, const texres_image *b)
{
    double s = 0;
    size_t n = (size_t)a->width * a->height * 3;
    for (size_t i = 0; i < n; i++) {
        double d = (double)a->pixels[i] - b->pixels[i];
        s += d * d;
    }
    return s / (double)n;
}

static void same_bytes_any_threads(void)
{
    texres_image ref = {0};
    texres_context *c1 = test_context(1);
    texres_scene *s1 = stripes_quad_scene(c1);
    REQUIRE(s1);
    texres_view v = quad_view(40, 30);
    texres_render_options o = {.spp = 3, .seed = 7};
    REQUIRE(texres_render_run(s1, &v, &o, &ref, NULL) == TEXRES_OK);
    CHECK_EQ_INT(ref.width, 40);
    CHECK_EQ_INT(ref.height, 30);
    CHECK_EQ_INT(ref.channels, 3);
    for (int threads = 2; threads <= 3; threads++) {
        texres_context *cn = test_context(threads);
        texres_scene *sn = stripes_quad_scene(cn);
        texres_image img = {0};
        texres_render_options on = o;
        on.tile_size = threads == 3 ? 5 : 0; /* tiling does not matter either */
        REQUIRE(texres_render_run(sn, &v, &on, &img, NULL) == TEXRES_OK);
        CHECK(memcmp(img.pixels, ref.pixels, 40 * 30 * 3) == 0);
        texres_image_free(cn, &img);
        texres_scene_release(sn);
        texres_context_release(cn);
    }
    texres_image other = {0};
    o.seed = 8;
    REQUIRE(texres_render_run(s1, &v, &o, &other, NULL) == TEXRES_OK);
    CHECK(memcmp(other.pixels, ref.pixels, 40 * 30 * 3) != 0);
    texres_image_free(c1, &other);
    texres_image_free(c1, &ref);
    texres_scene_release(s1);
    texres_context_release(c1);
}

static void sees_texture_resolution(void)
{
    texres_context *ctx = test_context(2);
    texres_scene *scene = stripes_quad_scene(ctx);
    REQUIRE(scene);
    texres_view v = quad_view(96, 96); /* 256 texels over 96 pixels */
    texres_render_options o = {.spp = 2, .seed = 1};
    texres_image ref = {0}, half = {0}, eighth = {0};
    REQUIRE(texres_render_run(scene, &v, &o, &ref, NULL) == TEXRES_OK);
    int sizes2[1][2] = {{128, 128}}, sizes8[1][2] = {{32, 32}};
    o.texture_sizes = (const int(*)[2])sizes2;
    o.texture_size_count = 1;
    REQUIRE(texres_render_run(scene, &v, &o, &half, NULL) == TEXRES_OK);
    o.texture_sizes = (const int(*)[2])sizes8;
    REQUIRE(texres_render_run(scene, &v, &o, &eighth, NULL) == TEXRES_OK);
    double m2 = mse(&ref, &half), m8 = mse(&ref, &eighth);
    fprintf(stderr, "MSE texture cut 2x: %.3f, cut 8x: %.3f\n", m2, m8);
    CHECK(m8 > 10 * m2);
    CHECK(m8 > 20);
    /* without mip maps the picture aliases: far from the filtered one */
    texres_image nearest = {0};
    o.texture_sizes = NULL;
    o.texture_size_count = 0;
    o.filter = TEXRES_RENDER_FILTER_NEAREST;
    REQUIRE(texres_render_run(scene, &v, &o, &nearest, NULL) == TEXRES_OK);
    CHECK(mse(&ref, &nearest) > m2);
    texres_image_free(ctx, &nearest);
    texres_image_free(ctx, &ref);
    texres_image_free(ctx, &half);
    texres_image_free(ctx, &eighth);
    texres_scene_release(scene);
    texres_context_release(ctx);
}

/* A w x h Radiance file of one colour (flat scanlines: w < 8). */
static void write_hdr(const char *path, int w, int h, uint8_t m, uint8_t e)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        abort();
    fprintf(f, "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y %d +X %d\n", h, w);
    for (int i = 0; i < w * h; i++) {
        uint8_t px[4] = {m, m, m, e};
        fwrite(px, 1, 4, f);
    }
    fclose(f);
}

static void environment_maps(void)
{
    texres_context *ctx = test_context(2);
    texres_scene *scene = NULL;
    REQUIRE(texres_scene_create(ctx, &scene) == TEXRES_OK);
    char hdr[512];
    snprintf(hdr, sizeof hdr, "%s/half.hdr", test_tmpdir());
    write_hdr(hdr, 4, 2, 128, 128); /* 128 * 2^(128-136) = 0.5 */
    texres_view v = quad_view(8, 6);
    texres_render_options o = {.spp = 1, .env_map = hdr};
    texres_image img = {0};
    REQUIRE(texres_render_run(scene, &v, &o, &img, NULL) == TEXRES_OK);
    for (int i = 0; i < 8 * 6 * 3; i++) /* sRGB(0.5) = 187.5 */
        CHECK(img.pixels[i] == 187 || img.pixels[i] == 188);
    texres_image_free(ctx, &img);
    o.env_intensity = 0.25f;
    o.exposure = 2;
    REQUIRE(texres_render_run(scene, &v, &o, &img, NULL) == TEXRES_OK);
    CHECK_NEAR(img.pixels[0], 255 * (1.055 * pow(0.25, 1 / 2.4) - 0.055), 1.0);
    texres_image_free(ctx, &img);
    char exr[512];
    snprintf(exr, sizeof exr, "%s/hdri/studio.exr", test_shared_dir());
    if (access(exr, R_OK) == 0) {
        o = (texres_render_options){.spp = 1, .env_map = exr};
        texres_result r = texres_render_run(scene, &v, &o, &img, NULL);
        if (TEXRES_TEST_WITH_OPENEXR) {
            REQUIRE(r == TEXRES_OK);
        } else { /* refused by name, saying what the build lacks */
            CHECK(r == TEXRES_ERROR_UNSUPPORTED);
            CHECK(strstr(texres_context_error(ctx), "studio.exr: built without OpenEXR") != NULL);
        }
        texres_image_free(ctx, &img);
    } else {
        fprintf(stderr, "skipped: %s not found\n", exr);
    }
    o = (texres_render_options){.spp = 1, .env_map = "/nonexistent.exr"};
    CHECK(texres_render_run(scene, &v, &o, &img, NULL) != TEXRES_OK);
    CHECK(strstr(texres_context_error(ctx), "/nonexistent.exr") != NULL);
    texres_scene_release(scene);
    texres_context_release(ctx);
}

static void b64(const uint8_t *in, size_t n, char *out)
{
    static const char t[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    size_t o = 0;
    for (size_t i = 0; i < n; i += 3) {
        uint32_t v = (uint32_t)in[i] << 16 | (i + 1 < n ? (uint32_t)in[i + 1] << 8 : 0) | (i + 2 < n ? in[i + 2] : 0);
        out[o++] = t[v >> 18 & 63];
        out[o++] = t[v >> 12 & 63];
        out[o++] = i + 1 < n ? t[v >> 6 & 63] : '=';
        out[o++] = i + 2 < n ? t[v & 63] : '=';
    }
    out[o] = 0;
}

/* A white rough plane (y = 0, 10 x 10) seen straight down from (0, 2, 0),
 * lit by one KHR_lights_punctual light at (0, 1, 0) pointing down. */
static void write_light_gltf(const char *path, const char *light_json)
{
    float pos[12] = {-5, 0, -5, 5, 0, -5, 5, 0, 5, -5, 0, 5};
    float nrm[12] = {0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0};
    uint16_t idx[6] = {0, 2, 1, 0, 3, 2};
    uint8_t buf[108];
    memcpy(buf, pos, 48);
    memcpy(buf + 48, nrm, 48);
    memcpy(buf + 96, idx, 12);
    char enc[200];
    b64(buf, sizeof buf, enc);
    FILE *f = fopen(path, "w");
    if (!f)
        abort();
    fprintf(f,
            "{\"asset\":{\"version\":\"2.0\"},\"extensionsUsed\":[\"KHR_lights_punctual\"],"
            "\"extensions\":{\"KHR_lights_punctual\":{\"lights\":[%s]}},"
            "\"buffers\":[{\"byteLength\":108,\"uri\":\"data:application/octet-stream;base64,%s\"}],"
            "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":48},{\"buffer\":0,\"byteOffset\":48,"
            "\"byteLength\":48},{\"buffer\":0,\"byteOffset\":96,\"byteLength\":12}],"
            "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\","
            "\"min\":[-5,0,-5],\"max\":[5,0,5]},{\"bufferView\":1,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\"},"
            "{\"bufferView\":2,\"componentType\":5123,\"count\":6,\"type\":\"SCALAR\"}],"
            "\"materials\":[{\"pbrMetallicRoughness\":{\"metallicFactor\":0,\"roughnessFactor\":1}}],"
            "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"NORMAL\":1},\"indices\":2,\"material\":0}]}],"
            "\"cameras\":[{\"type\":\"perspective\",\"perspective\":{\"yfov\":0.5,\"znear\":0.01}}],"
            "\"nodes\":[{\"mesh\":0},{\"camera\":0,\"translation\":[0,2,0],\"rotation\":[-0.70710678,0,0,0.70710678]},"
            "{\"translation\":[0,1,0],\"rotation\":[-0.70710678,0,0,0.70710678],"
            "\"extensions\":{\"KHR_lights_punctual\":{\"light\":0}}}],"
            "\"scenes\":[{\"nodes\":[0,1,2]}],\"scene\":0}\n",
            light_json, enc);
    fclose(f);
}

static void punctual_lights(void)
{
    /* Lambert (0.96 of white after the 4% dielectric layer) plus GGX at
     * roughness 1 (F 0.04, D 1/pi, G 1) head-on: 0.96/pi + 0.04/(4 pi) =
     * 0.3088 for unit irradiance, sRGB 150.8. A point light of 1 cd at
     * 1 m and a directional light of 1 lux give the same. */
    static const char *const lights[] = {"{\"type\":\"point\",\"intensity\":1}",
                                         "{\"type\":\"directional\",\"intensity\":1}",
                                         "{\"type\":\"spot\",\"intensity\":1,\"spot\":{\"innerConeAngle\":0.2,\"outerConeAngle\":0.3}}"};
    for (int k = 0; k < 3; k++) {
        char path[512];
        snprintf(path, sizeof path, "%s/light%d.gltf", test_tmpdir(), k);
        write_light_gltf(path, lights[k]);
        texres_context *ctx = test_context(2);
        texres_scene *scene = NULL;
        REQUIRE(texres_scene_load(ctx, path, NULL, &scene) == TEXRES_OK);
        texres_view v = {.width = 16, .height = 16};
        texres_render_options o = {.spp = 4, .env_intensity = 1e-6f};
        texres_image img = {0};
        REQUIRE(texres_render_run(scene, &v, &o, &img, NULL) == TEXRES_OK);
        int centre = img.pixels[(8 * 16 + 8) * 3 + 1], corner = img.pixels[1];
        fprintf(stderr, "%s: centre %d, corner %d\n", lights[k], centre, corner);
        CHECK_NEAR(centre, 151, 3);
        if (k == 0)
            CHECK(corner < centre); /* falls off with distance and angle */
        if (k == 1)
            CHECK_NEAR(corner, 151, 3); /* the sun is the same everywhere */
        if (k == 2)
            CHECK(corner < 20); /* outside the cone: dark */
        texres_image_free(ctx, &img);
        texres_scene_release(scene);
        texres_context_release(ctx);
    }
}

/* A normal map of one tilt towards +u, *user radians: (sin, 0, cos) encoded. */
static int tilted_normal(void *user, int w, int h, int channels, float *out)
{
    double t = *(const double *)user;
    for (size_t i = 0; i < (size_t)w * (size_t)h; i++)
        for (int c = 0; c < channels; c++)
            out[i * (size_t)channels + (size_t)c] = (float)(c == 0   ? 0.5 + 0.5 * sin(t)
                                                            : c == 2 ? 0.5 + 0.5 * cos(t)
                                                            : c == 3 ? 1
                                                                     : 0.5);
    return 0;
}

/* glTF's normalTexture.scale multiplies the map's X and Y before the
 * normal is normalized: on a quad lit head-on by a sun, a map tilted 60
 * degrees at scale 0.5 shades as one tilted atan(0.5 tan 60) = 40.9
 * degrees at scale 1 (within 2 of 255: the maps' 8-bit steps), darker than
 * the flat quad and lighter than the 60 degrees at scale 1; at a scale of
 * nearly 0, as the quad without a map (within 1). */
static void normal_scale(void)
{
    const float strength[5] = {0, 1, 0.5f, 1, 1e-6f}; /* [0]: no normal map */
    const double tilt[5] = {0, M_PI / 3, M_PI / 3, 0.71372437, M_PI / 3};
    int g[5];
    for (int i = 0; i < 5; i++) {
        texres_context *ctx = test_context(2);
        texres_scene *scene = NULL;
        REQUIRE(texres_scene_create(ctx, &scene) == TEXRES_OK);
        texres_texture_desc td = {.source = TEXRES_SOURCE_PROCEDURAL,
                                  .name = "tilt",
                                  .width = 16,
                                  .height = 16,
                                  .synthesize = tilted_normal,
                                  .user = (void *)&tilt[i]};
        int tex = -1, mat = -1;
        REQUIRE(texres_scene_add_texture(scene, &td, &tex) == TEXRES_OK);
        texres_material_desc md = {.metallic = 0, .roughness = 1, .slot_count = i > 0};
        md.slots[0] = (texres_texture_slot){.texture = tex, .kind = TEXRES_KIND_NORMAL, .strength = strength[i]};
        REQUIRE(texres_scene_add_material(scene, &md, &mat) == TEXRES_OK);
        add_quad(scene, mat);
        texres_light_desc L = {.type = TEXRES_LIGHT_DIRECTIONAL, .intensity = 1}; /* along -z: head-on */
        REQUIRE(texres_scene_add_light(scene, &L, NULL) == TEXRES_OK);
        texres_view v = quad_view(8, 8);
        texres_render_options o = {.spp = 4, .env_intensity = 1e-6f, .max_depth = 1};
        texres_image img = {0};
        REQUIRE(texres_render_run(scene, &v, &o, &img, NULL) == TEXRES_OK);
        g[i] = img.pixels[(4 * 8 + 4) * 3 + 1];
        fprintf(stderr, "normal tilt %.3f at scale %g: centre %d\n", tilt[i], strength[i], g[i]);
        texres_image_free(ctx, &img);
        texres_scene_release(scene);
        texres_context_release(ctx);
    }
    CHECK(g[0] > 100);
    CHECK(g[1] < g[2] - 10 && g[2] < g[0] - 10);
    CHECK_NEAR(g[2], g[3], 2);
    CHECK_NEAR(g[4], g[0], 1);
}

/* The striped quad seen through a pane of thin glass half-way to it: a
 * smooth pane shows the stripes as they are, a rough one (roughness 0.5,
 * GGX alpha 0.25: a lobe about 16 texels wide on the quad, the stripes'
 * period 11) blurs them. The stripes along x are measured in the picture's
 * column means (64 rows average the noise out), from one column to the
 * next (the stripes' period is under 3 pixels; the pane's reflection of
 * the sky, brighter at a slant, varies slowly). */
static void rough_glass_blurs(void)
{
    const float roughness[3] = {-1, 0, 0.5f}; /* [0]: no pane */
    double contrast[3];
    for (int i = 0; i < 3; i++) {
        texres_context *ctx = test_context(2);
        texres_scene *scene = stripes_quad_scene(ctx);
        REQUIRE(scene);
        if (roughness[i] >= 0) {
            texres_material_desc md = {
                .base_color = {1, 1, 1, 1}, .metallic = 0, .roughness = roughness[i], .transmission = 1, .ior = 1.5f};
            int mat = -1;
            REQUIRE(texres_scene_add_material(scene, &md, &mat) == TEXRES_OK);
            add_quad_at(scene, mat, -0.5f);
        }
        texres_view v = quad_view(64, 64);
        texres_render_options o = {.spp = 16, .seed = 5};
        texres_image img = {0};
        REQUIRE(texres_render_run(scene, &v, &o, &img, NULL) == TEXRES_OK);
        double col[64], var = 0;
        for (int x = 0; x < 64; x++) {
            col[x] = 0;
            for (int y = 0; y < 64; y++)
                col[x] += img.pixels[((size_t)y * 64 + x) * 3 + 1] / 64.0;
        }
        for (int x = 0; x + 1 < 64; x++)
            var += (col[x + 1] - col[x]) * (col[x + 1] - col[x]) / 63;
        contrast[i] = sqrt(var);
        fprintf(stderr, "pane roughness %g: column contrast %.2f\n", roughness[i], contrast[i]);
        texres_image_free(ctx, &img);
        texres_scene_release(scene);
        texres_context_release(ctx);
    }
    CHECK(contrast[0] > 8);
    CHECK(contrast[1] > 0.7 * contrast[0]); /* a smooth pane shows the stripes */
    CHECK(contrast[2] < 0.4 * contrast[1]); /* a rough one blurs them */
}

static int run_cmd(const char *cmd)
{
    int st = system(cmd);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static void render_cli(void)
{
    char scene[512], out[512], cmd[2048];
    snprintf(scene, sizeof scene, "%s/cli.gltf", test_tmpdir());
    snprintf(out, sizeof out, "%s/cli.png", test_tmpdir());
    write_light_gltf(scene, "{\"type\":\"point\",\"intensity\":1}");
    snprintf(cmd, sizeof cmd, "CI=1 '%s' render '%s' -o '%s' --width 12 --height 10 --spp 1 --seed 3 2>/dev/null",
             TEXRES_CLI, scene, out);
    CHECK_EQ_INT(run_cmd(cmd), 0);
    texres_context *ctx = test_context(1);
    texres_image img = {0};
    CHECK(texres_image_load_png(ctx, out, &img) == TEXRES_OK);
    CHECK_EQ_INT(img.width, 12);
    CHECK_EQ_INT(img.height, 10);
    texres_image_free(ctx, &img);
    texres_context_release(ctx);
    snprintf(cmd, sizeof cmd, "'%s' render '%s' 2>/dev/null", TEXRES_CLI, scene);
    CHECK_EQ_INT(run_cmd(cmd), 2); /* no -o */
    snprintf(cmd, sizeof cmd, "'%s' render '%s' -o '%s' --spp 0 2>/dev/null", TEXRES_CLI, scene, out);
    CHECK_EQ_INT(run_cmd(cmd), 2);
    snprintf(cmd, sizeof cmd, "'%s' render /nonexistent.gltf -o '%s' 2>/dev/null", TEXRES_CLI, out);
    CHECK_EQ_INT(run_cmd(cmd), 1);
}

/* texres experiment on a shared scene at a tiny size: tables, pictures and
 * JSON are written, memory shrinks, and the baked render stays close. */
static void experiment_cli(void)
{
    char scene[512], dir[512], cmd[2048], path[600];
    snprintf(scene, sizeof scene, "%s/scenes/DamagedHelmet/glTF/DamagedHelmet.gltf", test_shared_dir());
    if (access(scene, R_OK) != 0) {
        fprintf(stderr, "skipped: %s not found\n", scene);
        return;
    }
    snprintf(dir, sizeof dir, "%s/exp", test_tmpdir());
    snprintf(cmd, sizeof cmd,
             "CI=1 '%s' experiment '%s' -o '%s' --width 64 --height 36 --spp 2 --scales 1,2 >'%s/out.txt' 2>/dev/null",
             TEXRES_CLI, scene, dir, test_tmpdir());
    CHECK_EQ_INT(run_cmd(cmd), 0);
    static const char *const files[] = {"reference-64x36.png", "baked-64x36.png", "diff-64x36.png",
                                        "reference-128x72.png", "tables.md", "experiment.json"};
    for (int i = 0; i < 6; i++) {
        snprintf(path, sizeof path, "%s/%s", dir, files[i]);
        CHECK(access(path, R_OK) == 0);
    }
    snprintf(path, sizeof path, "%s/experiment.json", dir);
    FILE *f = fopen(path, "r");
    REQUIRE(f);
    char buf[8192];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    buf[n] = 0;
    fclose(f);
    const char *ratio = strstr(buf, "\"ratio\":"), *mse = strstr(buf, "\"mse\":");
    REQUIRE(ratio && mse);
    double r = atof(ratio + 8), m = atof(mse + 6);
    fprintf(stderr, "64x36: memory ratio %.2f, MSE %.3f\n", r, m);
    CHECK(r > 2);
    CHECK(m < 20); /* 640x less memory at this size: close, not identical */
    /* the difference picture: false colour scaled to its largest difference
     * (some pixel has the ramp's top, red 230,30,30, when the pictures
     * differ at all), a legend strip of 10 rows under the 36 */
    texres_context *ctx;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    texres_image d = {0}, ra = {0}, rb = {0};
    snprintf(path, sizeof path, "%s/diff-64x36.png", dir);
    REQUIRE(texres_image_load_png(ctx, path, &d) == TEXRES_OK);
    CHECK_EQ_INT(d.width, 64);
    CHECK_EQ_INT(d.height, 36 + 10);
    snprintf(path, sizeof path, "%s/reference-64x36.png", dir);
    REQUIRE(texres_image_load_png(ctx, path, &ra) == TEXRES_OK);
    snprintf(path, sizeof path, "%s/baked-64x36.png", dir);
    REQUIRE(texres_image_load_png(ctx, path, &rb) == TEXRES_OK);
    int maxd = 0, hottest = 0;
    for (int i = 0; i < 64 * 36; i++) {
        for (int c = 0; c < 3; c++) {
            int e = abs(ra.pixels[i * ra.channels + c] - rb.pixels[i * rb.channels + c]);
            maxd = e > maxd ? e : maxd;
        }
        const uint8_t *p = d.pixels + (size_t)i * d.channels;
        hottest += p[0] == 230 && p[1] == 30 && p[2] == 30;
    }
    CHECK(maxd > 0);
    CHECK(hottest >= 1);
    texres_image_free(ctx, &d);
    texres_image_free(ctx, &ra);
    texres_image_free(ctx, &rb);
    texres_context_release(ctx);
    snprintf(cmd, sizeof cmd, "'%s' experiment '%s' 2>/dev/null", TEXRES_CLI, scene);
    CHECK_EQ_INT(run_cmd(cmd), 2); /* no -o */
}

/* An orthographic camera of ymag = xmag = 1 sees the 2x2 quad as the 90
 * degree pinhole at distance 1 does, pixel for pixel (the same points, the
 * same footprints), from any distance; a pinhole from the orthographic
 * camera's place sees it small. With the same seed only the view-dependent
 * GGX term differs (roughness 0.8): measured MSE 15 on the 8-bit scale,
 * where the view shifted by half a pixel gives 241 and the far pinhole
 * 10440; the bounds are 40 and 1000. */
static void orthographic_view(void)
{
    texres_context *ctx = test_context(2);
    texres_scene *scene = stripes_quad_scene(ctx);
    REQUIRE(scene);
    texres_view pin = quad_view(48, 48);
    texres_view ortho = {.width = 48, .height = 48, .kind = TEXRES_VIEW_LOOKAT};
    ortho.lookat = (texres_camera_desc){.position = {0, 0, 4}, .target = {0, 0, 3}, .xmag = 1, .ymag = 1};
    texres_view far = quad_view(48, 48);
    far.lookat.position[2] = 4;
    far.lookat.target[2] = 3;
    texres_render_options o = {.spp = 4, .seed = 3};
    texres_image a = {0}, b = {0}, c = {0};
    REQUIRE(texres_render_run(scene, &pin, &o, &a, NULL) == TEXRES_OK);
    REQUIRE(texres_render_run(scene, &ortho, &o, &b, NULL) == TEXRES_OK);
    REQUIRE(texres_render_run(scene, &far, &o, &c, NULL) == TEXRES_OK);
    double m_ortho = mse(&a, &b), m_far = mse(&a, &c);
    fprintf(stderr, "MSE orthographic from 5 vs pinhole from 1: %.3f; pinhole from 5: %.3f\n", m_ortho, m_far);
    CHECK(m_ortho < 40);
    CHECK(m_far > 1000);
    texres_image_free(ctx, &a);
    texres_image_free(ctx, &b);
    texres_image_free(ctx, &c);
    texres_scene_release(scene);
    texres_context_release(ctx);
}

TEST_MAIN(TEST_CASE(same_bytes_any_threads), TEST_CASE(sees_texture_resolution), TEST_CASE(environment_maps),
          TEST_CASE(punctual_lights), TEST_CASE(normal_scale), TEST_CASE(render_cli), TEST_CASE(experiment_cli),
          TEST_CASE(orthographic_view), TEST_CASE(rough_glass_blurs))
