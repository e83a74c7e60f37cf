/* The assimp reader (src/scene/assimp.c): the two OBJ+MTL scenes of
 * ../shared/scenes/obj with counts worked out independently from the files,
 * a generated glTF read through assimp for node transforms, cameras,
 * embedded images and texture transforms, limits, and broken input. */
#include "harness.h"

#include "scene/scene.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* ------------------------------------------------------------------ helpers */

static texres_context *make_ctx(const texres_limits *limits)
{
    texres_context_options o = {0};
    if (limits)
        o.limits = *limits;
    texres_context *ctx = NULL;
    if (texres_context_create(&o, &ctx) != TEXRES_OK)
        return NULL;
    return ctx;
}

static void path_in(char *out, size_t n, const char *dir, const char *name) { snprintf(out, n, "%s/%s", dir, name); }

static bool write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return false;
    bool ok = fputs(text, f) >= 0;
    return (fclose(f) == 0) && ok;
}

static bool write_bytes(const char *path, const void *data, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return false;
    bool ok = fwrite(data, 1, n, f) == n;
    return (fclose(f) == 0) && ok;
}

static bool file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

static bool ends_with(const char *s, const char *suffix)
{
    size_t n = s ? strlen(s) : 0, m = strlen(suffix);
    return n >= m && strcmp(s + n - m, suffix) == 0;
}

static texres_result load_via_assimp(texres_context *ctx, const char *path, texres_scene **out)
{
    texres_scene *s = NULL;
    texres_result r = texres_scene_create(ctx, &s);
    if (r != TEXRES_OK)
        return r;
    r = texres__assimp_load(s, path, NULL);
    if (r != TEXRES_OK) {
        texres_scene_release(s);
        return r;
    }
    *out = s;
    return TEXRES_OK;
}

static const texres__mesh *mesh_named(const texres_scene *s, const char *name)
{
    for (size_t i = 0; i < s->mesh_count; i++)
        if (s->meshes[i].name && strcmp(s->meshes[i].name, name) == 0)
            return &s->meshes[i];
    return NULL;
}

static const texres__material *material_named(const texres_scene *s, const char *name)
{
    for (size_t i = 0; i < s->material_count; i++)
        if (s->materials[i].name && strcmp(s->materials[i].name, name) == 0)
            return &s->materials[i];
    return NULL;
}

/* The texture in the material's slot of that kind, or NULL. */
static const texres__texture *slot_texture(const texres_scene *s, const texres__material *m, texres_kind kind)
{
    for (int i = 0; m && i < m->desc.slot_count; i++)
        if (m->desc.slots[i].kind == kind && m->desc.slots[i].texture >= 0)
            return &s->textures[m->desc.slots[i].texture];
    return NULL;
}

static int slots_of_kind(const texres__material *m, texres_kind kind)
{
    int n = 0;
    for (int i = 0; m && i < m->desc.slot_count; i++)
        n += m->desc.slots[i].kind == kind;
    return n;
}

/* ------------------------------------------------------------------ OBJ scenes */

/* DamagedHelmet.obj, counted with `grep -c '^f '` and by hand from the .mtl:
 * one group (g mesh_helmet_LP_13930damagedHelmet), 15452 faces, all
 * triangles already (so Triangulate adds none); the .mtl defines 2 materials
 * (Material_MR, $Material_1) and assimp's OBJ importer adds its
 * "DefaultMaterial": 3; 2 distinct image files (map_Kd Default_albedo.jpg,
 * bump/map_bump Default_normal.jpg), both 2048x2048 JPEGs of 3 channels. */
static void obj_damaged_helmet(void)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/scenes/obj/DamagedHelmet/DamagedHelmet.obj", test_shared_dir());
    texres_context *ctx = make_ctx(NULL);
    REQUIRE(ctx);
    texres_scene *s = NULL;
    texres_result r = texres_scene_load(ctx, path, NULL, &s);
    if (r != TEXRES_OK)
        fprintf(stderr, "%s\n", texres_context_error(ctx));
    REQUIRE(r == TEXRES_OK);
    texres_scene_stats st;
    texres_scene_get_stats(s, &st);
    CHECK_EQ_INT(st.meshes, 1);
    CHECK_EQ_INT(st.instances, 1);
    CHECK_EQ_INT(st.materials, 3);
    CHECK_EQ_INT(st.textures, 2);
    CHECK_EQ_INT(st.cameras, 0);
    CHECK_EQ_INT(st.triangles, 15452);
    /* The helmet is about 2 units across, centred near the origin. */
    CHECK(st.bounds_min[0] < -0.9f && st.bounds_max[0] > 0.9f);

    const texres__mesh *m = mesh_named(s, "mesh_helmet_LP_13930damagedHelmet");
    REQUIRE(m);
    CHECK_EQ_INT(m->triangle_count, 15452);
    CHECK(m->normals != NULL);
    CHECK(m->uvs[0] != NULL);
    CHECK(m->uvs[1] == NULL);
    REQUIRE(m->material >= 0);
    const texres__material *mat = &s->materials[m->material];
    CHECK(mat->name && strcmp(mat->name, "Material_MR") == 0);
    CHECK_EQ_INT(mat->desc.slot_count, 2);
    CHECK_EQ_INT(slots_of_kind(mat, TEXRES_KIND_BASE_COLOR), 1);
    CHECK_EQ_INT(slots_of_kind(mat, TEXRES_KIND_NORMAL), 1); /* bump and map_bump name the same file */
    const texres__texture *albedo = slot_texture(s, mat, TEXRES_KIND_BASE_COLOR);
    const texres__texture *normal = slot_texture(s, mat, TEXRES_KIND_NORMAL);
    REQUIRE(albedo && normal);
    CHECK(ends_with(albedo->desc.uri, "/DamagedHelmet/Default_albedo.jpg"));
    CHECK(ends_with(normal->desc.uri, "/DamagedHelmet/Default_normal.jpg"));
    CHECK(strcmp(albedo->desc.name, "Default_albedo.jpg") == 0);
    CHECK(file_exists(albedo->desc.uri));
    CHECK_EQ_INT(albedo->desc.width, 2048);
    CHECK_EQ_INT(albedo->desc.height, 2048);
    CHECK_EQ_INT(albedo->desc.channels, 3);
    CHECK_EQ_INT(albedo->desc.bytes_per_channel, 1);
    CHECK_EQ_INT(normal->desc.width, 2048);
    CHECK_EQ_INT(normal->desc.height, 2048);
    CHECK_EQ_INT(albedo->desc.source, TEXRES_SOURCE_IMAGE);
    for (int i = 0; i < mat->desc.slot_count; i++)
        CHECK_EQ_INT(mat->desc.slots[i].uv_set, 0);
    CHECK_EQ_INT(mat->desc.alpha_mode, TEXRES_ALPHA_OPAQUE);
    texres_scene_release(s);
    texres_context_release(ctx);
}

/* StainedGlassLamp.obj, counted with a few lines of Python over the file
 * ('f' lines per 'g' group; every face has 3 corners): 8 groups, one
 * material each (usemtl = group name), 35132 triangles. The .mtl has 9
 * newmtl, plus assimp's DefaultMaterial: 10. grill, hardware, base and
 * stainedglass carry map_Kd + bump (8 distinct PNGs: the two glass ones are
 * 2048x1024, the others 2048x2048); steel, amberbeads, redgems and bulbs
 * have no texture. */
static void obj_stained_glass_lamp(void)
{
    static const struct {
        const char *name;
        uint32_t triangles;
        bool textured;
        int width, height, channels; /* base colour */
    } groups[] = {
        {"grill", 960, true, 2048, 2048, 4},      {"steel", 5346, false, 0, 0, 0},
        {"amberbeads", 9940, false, 0, 0, 0},     {"redgems", 864, false, 0, 0, 0},
        {"hardware", 8728, true, 2048, 2048, 3},  {"base", 4918, true, 2048, 2048, 3},
        {"bulbs", 344, false, 0, 0, 0},           {"stainedglass", 4032, true, 2048, 1024, 4},
    };
    char path[1024];
    snprintf(path, sizeof path, "%s/scenes/obj/StainedGlassLamp/StainedGlassLamp.obj", test_shared_dir());
    texres_context *ctx = make_ctx(NULL);
    REQUIRE(ctx);
    texres_scene *s = NULL;
    texres_result r = texres_scene_load(ctx, path, NULL, &s);
    if (r != TEXRES_OK)
        fprintf(stderr, "%s\n", texres_context_error(ctx));
    REQUIRE(r == TEXRES_OK);
    texres_scene_stats st;
    texres_scene_get_stats(s, &st);
    CHECK_EQ_INT(st.meshes, 8);
    CHECK_EQ_INT(st.instances, 8);
    CHECK_EQ_INT(st.materials, 10);
    CHECK_EQ_INT(st.textures, 8);
    CHECK_EQ_INT(st.triangles, 35132);
    for (size_t g = 0; g < sizeof groups / sizeof groups[0]; g++) {
        const texres__mesh *m = mesh_named(s, groups[g].name);
        if (!m) {
            fprintf(stderr, "no mesh %s\n", groups[g].name);
            CHECK(m);
            continue;
        }
        CHECK_EQ_INT(m->triangle_count, groups[g].triangles);
        REQUIRE(m->material >= 0);
        const texres__material *mat = &s->materials[m->material];
        CHECK(mat == material_named(s, groups[g].name));
        CHECK(m->uvs[0] != NULL);
        if (!groups[g].textured) {
            CHECK_EQ_INT(mat->desc.slot_count, 0);
            continue;
        }
        CHECK_EQ_INT(mat->desc.slot_count, 2);
        const texres__texture *bc = slot_texture(s, mat, TEXRES_KIND_BASE_COLOR);
        const texres__texture *nm = slot_texture(s, mat, TEXRES_KIND_NORMAL);
        REQUIRE(bc && nm);
        char want[128];
        snprintf(want, sizeof want, "StainedGlassLamp_%s_basecolor%s.png",
                 strcmp(groups[g].name, "stainedglass") == 0 ? "glass" : groups[g].name,
                 groups[g].channels == 4 ? "-alpha" : "");
        CHECK(strcmp(bc->desc.name, want) == 0);
        CHECK(ends_with(nm->desc.name, "_normal.png"));
        CHECK_EQ_INT(bc->desc.width, groups[g].width);
        CHECK_EQ_INT(bc->desc.height, groups[g].height);
        CHECK_EQ_INT(bc->desc.channels, groups[g].channels);
        CHECK_EQ_INT(nm->desc.width, groups[g].width);
        CHECK_EQ_INT(nm->desc.height, groups[g].height);
    }
    /* Ns and Ni come through as roughness and IOR. */
    const texres__material *beads = material_named(s, "amberbeads");
    REQUIRE(beads);
    CHECK_NEAR(beads->desc.ior, 1.4, 1e-5);
    CHECK(beads->desc.roughness > 0 && beads->desc.roughness < 0.1f);
    CHECK_NEAR(beads->desc.base_color[1], 0.6, 1e-5);
    texres_scene_release(s);
    texres_context_release(ctx);
}

/* ------------------------------------------------------------------ errors */

static void missing_file(void)
{
    texres_context *ctx = make_ctx(NULL);
    REQUIRE(ctx);
    const char *path = "/nonexistent-texres-dir/nothing.obj";
    texres_scene *s = NULL;
    texres_result r = texres_scene_load(ctx, path, NULL, &s);
    CHECK_EQ_INT(r, TEXRES_ERROR_IO);
    CHECK(s == NULL);
    CHECK(strstr(texres_context_error(ctx), path) != NULL);
    texres_context_release(ctx);
}

static void garbage_file(void)
{
    char *dir = test_make_tmpdir();
    REQUIRE(dir);
    texres_context *ctx = make_ctx(NULL);
    REQUIRE(ctx);
    /* Deterministic binary junk under names of formats assimp reads, and
     * under one it has no reader for. */
    uint8_t junk[4096];
    uint32_t x = 12345;
    for (size_t i = 0; i < sizeof junk; i++) {
        x = x * 1664525u + 1013904223u;
        junk[i] = (uint8_t)(x >> 24);
    }
    static const char *const names[] = {"garbage.obj", "garbage.fbx", "garbage.dae", "garbage.3ds", "garbage.xyz"};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        char path[256];
        path_in(path, sizeof path, dir, names[i]);
        REQUIRE(write_bytes(path, junk, sizeof junk));
        texres_scene *s = NULL;
        texres_result r = texres_scene_load(ctx, path, NULL, &s);
        if (r == TEXRES_OK) {
            fprintf(stderr, "%s loaded\n", path);
            texres_scene_release(s);
        }
        CHECK(r != TEXRES_OK);
        CHECK(s == NULL);
        CHECK(strstr(texres_context_error(ctx), path) != NULL);
    }
    /* An empty file. */
    char path[256];
    path_in(path, sizeof path, dir, "empty.obj");
    REQUIRE(write_bytes(path, "", 0));
    texres_scene *s = NULL;
    CHECK(texres_scene_load(ctx, path, NULL, &s) != TEXRES_OK);
    CHECK(strstr(texres_context_error(ctx), path) != NULL);
    texres_context_release(ctx);
    test_remove_tree(dir);
}

static const char tri_obj[] = "mtllib t.mtl\n"
                              "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                              "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                              "usemtl m\n"
                              "f 1/1 2/2 3/3 4/4\n"; /* a quad: two triangles once triangulated */

static void missing_texture(void)
{
    char *dir = test_make_tmpdir();
    REQUIRE(dir);
    char obj[256], mtl[256];
    path_in(obj, sizeof obj, dir, "t.obj");
    path_in(mtl, sizeof mtl, dir, "t.mtl");
    REQUIRE(write_text(obj, tri_obj));
    REQUIRE(write_text(mtl, "newmtl m\nKd 1 1 1\nmap_Kd no_such_texture.png\n"));
    texres_context *ctx = make_ctx(NULL);
    REQUIRE(ctx);
    texres_scene *s = NULL;
    texres_result r = texres_scene_load(ctx, obj, NULL, &s);
    CHECK_EQ_INT(r, TEXRES_ERROR_IO);
    CHECK(s == NULL);
    CHECK(strstr(texres_context_error(ctx), "no_such_texture.png") != NULL);
    CHECK(strstr(texres_context_error(ctx), obj) != NULL);

    /* With the texture present (a PNG we write), the same file loads: the
     * quad is triangulated and the map has the PNG's size; the opacity d 0.5
     * makes the material blended. Backslashes in the path are slashes. */
    char sub[256], png[256];
    path_in(sub, sizeof sub, dir, "tex");
    REQUIRE(mkdir(sub, 0777) == 0);
    path_in(png, sizeof png, dir, "tex/t.png");
    uint8_t px[24 * 10 * 3] = {0};
    texres_image img = {24, 10, 3, px};
    REQUIRE(texres_image_save_png(ctx, png, &img) == TEXRES_OK);
    REQUIRE(write_text(mtl, "newmtl m\nKd 1 1 1\nd 0.5\nmap_Kd tex\\t.png\nmap_d tex/t.png\n"));
    r = texres_scene_load(ctx, obj, NULL, &s);
    if (r != TEXRES_OK)
        fprintf(stderr, "%s\n", texres_context_error(ctx));
    REQUIRE(r == TEXRES_OK);
    texres_scene_stats st;
    texres_scene_get_stats(s, &st);
    CHECK_EQ_INT(st.triangles, 2);
    CHECK_EQ_INT(st.textures, 1); /* map_Kd and map_d name the same file */
    texres_texture_desc td;
    REQUIRE(texres_scene_get_texture(s, 0, &td) == TEXRES_OK);
    CHECK_EQ_INT(td.width, 24);
    CHECK_EQ_INT(td.height, 10);
    CHECK(strcmp(td.name, "tex/t.png") == 0);
    CHECK(ends_with(td.uri, "/tex/t.png"));
    const texres__material *m = material_named(s, "m");
    REQUIRE(m);
    CHECK_EQ_INT(m->desc.alpha_mode, TEXRES_ALPHA_BLEND);
    CHECK_NEAR(m->desc.base_color[3], 0.5, 1e-6);
    CHECK_EQ_INT(m->desc.slot_count, 1); /* both uses are base colour: one slot */
    texres_scene_release(s);
    texres_context_release(ctx);
    test_remove_tree(dir);
}

/* ------------------------------------------------------------------ glTF through assimp */

/* Writes dir/t.gltf + dir/t.bin + dir/ext.png: a root node (translation
 * 1,2,3, scale 2) with a quad child (translation 0,0,-1) and a camera child
 * turned 90 degrees about +Y; the base colour image is embedded in the
 * buffer (16x8 RGBA PNG), the emissive one is the file ext.png (32x24 gray)
 * with KHR_texture_transform scale 2,3 and rotation 0.5. */
static bool write_test_gltf(texres_context *ctx, const char *dir, char *out_path, size_t n)
{
    char emb[256], ext[256], bin[256];
    path_in(emb, sizeof emb, dir, "emb.png");
    path_in(ext, sizeof ext, dir, "ext.png");
    path_in(bin, sizeof bin, dir, "t.bin");
    path_in(out_path, n, dir, "t.gltf");
    uint8_t px[32 * 24 * 4];
    for (size_t i = 0; i < sizeof px; i++)
        px[i] = (uint8_t)(i * 7);
    texres_image a = {16, 8, 4, px}, b = {32, 24, 1, px};
    if (texres_image_save_png(ctx, emb, &a) != TEXRES_OK || texres_image_save_png(ctx, ext, &b) != TEXRES_OK)
        return false;
    FILE *f = fopen(emb, "rb");
    if (!f)
        return false;
    static uint8_t buf[92 + 8192];
    const float pos[12] = {-0.5f, -0.5f, 0, 0.5f, -0.5f, 0, 0.5f, 0.5f, 0, -0.5f, 0.5f, 0};
    const float uv[8] = {0, 1, 1, 1, 1, 0, 0, 0};
    const uint16_t idx[6] = {0, 1, 2, 0, 2, 3};
    memcpy(buf, pos, 48);
    memcpy(buf + 48, uv, 32);
    memcpy(buf + 80, idx, 12);
    size_t png_len = fread(buf + 92, 1, sizeof buf - 92, f);
    fclose(f);
    remove(emb);
    if (png_len == 0 || png_len == sizeof buf - 92 || !write_bytes(bin, buf, 92 + png_len))
        return false;
    char json[4096];
    snprintf(json, sizeof json,
             "{\"asset\":{\"version\":\"2.0\"},\"extensionsUsed\":[\"KHR_texture_transform\"],"
             "\"scene\":0,\"scenes\":[{\"nodes\":[0]}],"
             "\"nodes\":[{\"name\":\"root\",\"translation\":[1,2,3],\"scale\":[2,2,2],\"children\":[1,2]},"
             "{\"name\":\"quad\",\"mesh\":0,\"translation\":[0,0,-1]},"
             "{\"name\":\"cam\",\"camera\":0,\"rotation\":[0,0.70710678,0,0.70710678]}],"
             "\"cameras\":[{\"name\":\"cam\",\"type\":\"perspective\",\"perspective\":{\"yfov\":0.7,\"znear\":0.1}}],"
             "\"meshes\":[{\"name\":\"quad\",\"primitives\":[{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":1},"
             "\"indices\":2,\"material\":0}]}],"
             "\"materials\":[{\"name\":\"m\",\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0}},"
             "\"emissiveTexture\":{\"index\":1,\"extensions\":{\"KHR_texture_transform\":"
             "{\"scale\":[2,3],\"rotation\":0.5}}}}],"
             "\"textures\":[{\"source\":0},{\"source\":1}],"
             "\"images\":[{\"bufferView\":3,\"mimeType\":\"image/png\"},{\"uri\":\"ext.png\"}],"
             "\"buffers\":[{\"uri\":\"t.bin\",\"byteLength\":%zu}],"
             "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":48},"
             "{\"buffer\":0,\"byteOffset\":48,\"byteLength\":32},{\"buffer\":0,\"byteOffset\":80,\"byteLength\":12},"
             "{\"buffer\":0,\"byteOffset\":92,\"byteLength\":%zu}],"
             "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\","
             "\"min\":[-0.5,-0.5,0],\"max\":[0.5,0.5,0]},"
             "{\"bufferView\":1,\"componentType\":5126,\"count\":4,\"type\":\"VEC2\"},"
             "{\"bufferView\":2,\"componentType\":5123,\"count\":6,\"type\":\"SCALAR\"}]}\n",
             92 + png_len, png_len);
    return write_text(out_path, json);
}

static void gltf_nodes_camera_embedded(void)
{
    char *dir = test_make_tmpdir();
    REQUIRE(dir);
    texres_context *ctx = make_ctx(NULL);
    REQUIRE(ctx);
    char path[256];
    REQUIRE(write_test_gltf(ctx, dir, path, sizeof path));
    texres_scene *s = NULL;
    texres_result r = load_via_assimp(ctx, path, &s);
    if (r != TEXRES_OK)
        fprintf(stderr, "%s\n", texres_context_error(ctx));
    REQUIRE(r == TEXRES_OK);
    texres_scene_stats st;
    texres_scene_get_stats(s, &st);
    CHECK_EQ_INT(st.meshes, 1);
    CHECK_EQ_INT(st.instances, 1);
    CHECK_EQ_INT(st.triangles, 2);
    CHECK_EQ_INT(st.textures, 2);
    CHECK_EQ_INT(st.cameras, 1);
    /* Quad corners (+-0.5, +-0.5, 0) through T(0,0,-1) then T(1,2,3) S(2). */
    CHECK_NEAR(st.bounds_min[0], 0, 1e-5);
    CHECK_NEAR(st.bounds_max[0], 2, 1e-5);
    CHECK_NEAR(st.bounds_min[1], 1, 1e-5);
    CHECK_NEAR(st.bounds_max[1], 3, 1e-5);
    CHECK_NEAR(st.bounds_min[2], 1, 1e-5);
    CHECK_NEAR(st.bounds_max[2], 1, 1e-5);

    /* The camera sits at the root's origin (1,2,3) and looks along -Z turned
     * 90 degrees about +Y, i.e. -X; no aspectRatio, so yfov comes back as is. */
    texres_camera_desc cam;
    REQUIRE(texres_scene_get_camera(s, 0, &cam) == TEXRES_OK);
    CHECK_NEAR(cam.position[0], 1, 1e-5);
    CHECK_NEAR(cam.position[1], 2, 1e-5);
    CHECK_NEAR(cam.position[2], 3, 1e-5);
    CHECK_NEAR(cam.target[0] - cam.position[0], -1, 1e-5);
    CHECK_NEAR(cam.target[1] - cam.position[1], 0, 1e-5);
    CHECK_NEAR(cam.target[2] - cam.position[2], 0, 1e-5);
    CHECK_NEAR(cam.up[0], 0, 1e-5);
    CHECK_NEAR(cam.up[1], 1, 1e-5);
    CHECK_NEAR(cam.up[2], 0, 1e-5);
    CHECK_NEAR(cam.yfov, 0.7, 1e-5);

    const texres__material *m = material_named(s, "m");
    REQUIRE(m);
    const texres__texture *bc = slot_texture(s, m, TEXRES_KIND_BASE_COLOR);
    const texres__texture *em = slot_texture(s, m, TEXRES_KIND_EMISSIVE);
    REQUIRE(bc && em);
    /* Embedded: probed from the bytes in the buffer; no file to open. */
    CHECK(bc->desc.uri == NULL);
    CHECK_EQ_INT(bc->desc.width, 16);
    CHECK_EQ_INT(bc->desc.height, 8);
    CHECK_EQ_INT(bc->desc.channels, 4);
    CHECK(ends_with(em->desc.uri, "/ext.png"));
    CHECK_EQ_INT(em->desc.width, 32);
    CHECK_EQ_INT(em->desc.height, 24);
    CHECK_EQ_INT(em->desc.channels, 1);
    for (int i = 0; i < m->desc.slot_count; i++) {
        const texres_texture_slot *sl = &m->desc.slots[i];
        if (sl->kind != TEXRES_KIND_EMISSIVE)
            continue;
        CHECK_NEAR(sl->scale[0], 2, 1e-5);
        CHECK_NEAR(sl->scale[1], 3, 1e-5);
        CHECK_NEAR(sl->rotation, 0.5, 1e-5);
    }
    texres_scene_release(s);

    /* A node tree deeper than the limit is refused (root = depth 1). */
    texres_limits lim = {.max_node_depth = 1};
    texres_context *small = make_ctx(&lim);
    REQUIRE(small);
    s = NULL;
    CHECK_EQ_INT(load_via_assimp(small, path, &s), TEXRES_ERROR_LIMIT);
    CHECK(s == NULL);
    CHECK(strstr(texres_context_error(small), path) != NULL);
    texres_context_release(small);
    texres_context_release(ctx);
    test_remove_tree(dir);
}

/* Limits on triangles and file bytes are checked before the scene is built. */
static void limits(void)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/scenes/obj/DamagedHelmet/DamagedHelmet.obj", test_shared_dir());
    texres_limits tri = {.max_triangles = 15451};
    texres_context *ctx = make_ctx(&tri);
    REQUIRE(ctx);
    texres_scene *s = NULL;
    CHECK_EQ_INT(texres_scene_load(ctx, path, NULL, &s), TEXRES_ERROR_LIMIT);
    CHECK(s == NULL);
    CHECK(strstr(texres_context_error(ctx), path) != NULL);
    texres_context_release(ctx);

    texres_limits bytes = {.max_file_bytes = 1000};
    ctx = make_ctx(&bytes);
    REQUIRE(ctx);
    CHECK_EQ_INT(texres_scene_load(ctx, path, NULL, &s), TEXRES_ERROR_LIMIT);
    CHECK(s == NULL);
    texres_context_release(ctx);

    /* Textures bigger than the image limits are refused with the file named. */
    texres_limits side = {.max_image_side = 1024};
    ctx = make_ctx(&side);
    REQUIRE(ctx);
    CHECK_EQ_INT(texres_scene_load(ctx, path, NULL, &s), TEXRES_ERROR_LIMIT);
    CHECK(strstr(texres_context_error(ctx), "Default_albedo.jpg") != NULL);
    texres_context_release(ctx);
}

/* ------------------------------------------------------------------ demo scene */

/* `texres demo-scene` read back through assimp (an independent glTF reader):
 * 6 objects (ground, near quad, two boxes, wall, a box behind the camera),
 * 2+2+12+12+2+12 = 42 triangles, 7 images (one is the box's normal map),
 * 6 materials plus the default material assimp's glTF importer appends, one
 * camera. Needs the CLI dispatcher in tools/texres/main.c. */
static void demo_scene_via_assimp(void)
{
    char *dir = test_make_tmpdir();
    REQUIRE(dir);
    char out[256], cmd[1024];
    path_in(out, sizeof out, dir, "demo");
    snprintf(cmd, sizeof cmd, "'%s' demo-scene '%s' --texture-size 64 > '%s/log.txt' 2>&1", TEXRES_CLI, out, dir);
    int rc = system(cmd);
    CHECK_EQ_INT(rc, 0);
    char path[512];
    path_in(path, sizeof path, out, "demo.gltf");
    REQUIRE(file_exists(path));
    texres_context *ctx = make_ctx(NULL);
    REQUIRE(ctx);
    texres_scene *s = NULL;
    texres_result r = load_via_assimp(ctx, path, &s);
    if (r != TEXRES_OK)
        fprintf(stderr, "%s\n", texres_context_error(ctx));
    REQUIRE(r == TEXRES_OK);
    texres_scene_stats st;
    texres_scene_get_stats(s, &st);
    CHECK_EQ_INT(st.meshes, 6);
    CHECK_EQ_INT(st.instances, 6);
    CHECK_EQ_INT(st.triangles, 42);
    CHECK_EQ_INT(st.textures, 7);
    CHECK_EQ_INT(st.materials, 7);
    CHECK_EQ_INT(st.cameras, 1);
    for (int i = 0; i < st.textures; i++) {
        texres_texture_desc td;
        REQUIRE(texres_scene_get_texture(s, i, &td) == TEXRES_OK);
        CHECK_EQ_INT(td.width, 64);
        CHECK_EQ_INT(td.height, 64);
        CHECK(file_exists(td.uri));
    }
    const texres__material *box = material_named(s, "box_5m");
    REQUIRE(box);
    CHECK(slot_texture(s, box, TEXRES_KIND_NORMAL) != NULL);
    CHECK(slot_texture(s, box, TEXRES_KIND_BASE_COLOR) != NULL);
    /* Ground 40 m deep from z = 0.5, wall 30 m high at z = -40, hidden box at z = 6. */
    CHECK_NEAR(st.bounds_min[2], -40, 1e-4);
    CHECK_NEAR(st.bounds_max[2], 6.5, 1e-4);
    CHECK_NEAR(st.bounds_max[1], 30, 1e-4);
    texres_scene_release(s);
    texres_context_release(ctx);
    test_remove_tree(dir);
}

TEST_MAIN(TEST_CASE(obj_damaged_helmet), TEST_CASE(obj_stained_glass_lamp), TEST_CASE(missing_file),
          TEST_CASE(garbage_file), TEST_CASE(missing_texture), TEST_CASE(gltf_nodes_camera_embedded),
          TEST_CASE(limits), TEST_CASE(demo_scene_via_assimp))
