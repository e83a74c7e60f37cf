/* glTF reader: the shared Khronos scenes against numbers computed
 * independently (python over the JSON), generated scenes covering each
 * feature, and malformed files, each of which must fail with a message that
 * starts with the file's path (and, under the sanitizer build, without a
 * leak or a bad read). Generated files live in a mkdtemp folder. */
#include "harness.h"
#include "scene/jtext.h"
#include "scene/scene.h"

#include <dirent.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* ------------------------------------------------------------------ helpers */

static char g_dir[64];

static void dir_open(void)
{
    snprintf(g_dir, sizeof g_dir, "/tmp/texres-gltf-XXXXXX");
    if (!mkdtemp(g_dir)) {
        perror("mkdtemp");
        exit(1);
    }
}

static void dir_close(void)
{
    DIR *d = opendir(g_dir);
    if (d) {
        struct dirent *e;
        char p[512];
        while ((e = readdir(d)))
            if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) {
                snprintf(p, sizeof p, "%s/%s", g_dir, e->d_name);
                unlink(p);
            }
        closedir(d);
    }
    rmdir(g_dir);
}

/* Full path of a file in the temp folder (a few rotating buffers). */
static const char *in_dir(const char *name)
{
    static char bufs[8][512];
    static int k;
    char *b = bufs[k++ % 8];
    snprintf(b, 512, "%s/%s", g_dir, name);
    return b;
}

static void write_bytes(const char *name, const void *data, size_t n)
{
    FILE *f = fopen(in_dir(name), "wb");
    if (!f || fwrite(data, 1, n, f) != n) {
        perror(name);
        exit(1);
    }
    fclose(f);
}

static void write_text(const char *name, const char *s) { write_bytes(name, s, strlen(s)); }

static char *xstrdup(const char *s)
{
    char *d = malloc(strlen(s) + 1);
    strcpy(d, s);
    return d;
}

static char *xprintf(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    char *s = malloc((size_t)n + 1);
    va_start(ap, fmt);
    vsnprintf(s, (size_t)n + 1, fmt, ap);
    va_end(ap);
    return s;
}

/* A copy of s with the first `old` replaced; a missing `old` is a bug in the test. */
static char *replaced(const char *s, const char *old, const char *rep)
{
    const char *at = strstr(s, old);
    if (!at) {
        fprintf(stderr, "test bug: '%s' not found\n", old);
        exit(1);
    }
    size_t a = (size_t)(at - s), o = strlen(old), r = strlen(rep), n = strlen(s);
    char *d = malloc(n - o + r + 1);
    memcpy(d, s, a);
    memcpy(d + a, rep, r);
    memcpy(d + a + r, at + o, n - a - o + 1);
    return d;
}

static char *base64(const uint8_t *d, size_t n)
{
    static const char t[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    char *s = malloc((n + 2) / 3 * 4 + 1), *o = s;
    for (size_t i = 0; i < n; i += 3) {
        uint32_t v = (uint32_t)d[i] << 16 | (i + 1 < n ? (uint32_t)d[i + 1] << 8 : 0) | (i + 2 < n ? d[i + 2] : 0);
        *o++ = t[v >> 18 & 63];
        *o++ = t[v >> 12 & 63];
        *o++ = i + 1 < n ? t[v >> 6 & 63] : '=';
        *o++ = i + 2 < n ? t[v & 63] : '=';
    }
    *o = 0;
    return s;
}


static void be32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24), p[1] = (uint8_t)(v >> 16), p[2] = (uint8_t)(v >> 8), p[3] = (uint8_t)v;
}

/* Signature + IHDR + IEND (45 bytes): enough for the header probe. */
static size_t make_png(uint8_t out[45], uint32_t w, uint32_t h)
{
    static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    memcpy(out, sig, 8);
    be32(out + 8, 13);
    memcpy(out + 12, "IHDR", 4);
    be32(out + 16, w);
    be32(out + 20, h);
    out[24] = 8, out[25] = 2, out[26] = out[27] = out[28] = 0;
    be32(out + 29, test_crc32(out + 12, 17));
    be32(out + 33, 0);
    memcpy(out + 37, "IEND", 4);
    be32(out + 41, test_crc32(out + 37, 4));
    return 45;
}

static void write_png(const char *name, uint32_t w, uint32_t h)
{
    uint8_t png[45];
    write_bytes(name, png, make_png(png, w, h));
}

static texres_context *make_ctx(void)
{
    texres_context *ctx = NULL;
    texres_context_create(NULL, &ctx);
    return ctx;
}

static int g_warnings;
static void count_log(void *user, texres_log_level level, const char *msg)
{
    (void)user;
    if (level == TEXRES_LOG_WARNING)
        g_warnings++;
    fprintf(stderr, "  log %d: %s\n", (int)level, msg);
}

static texres_context *make_ctx_logged(void)
{
    texres_context_options o = {.log = count_log, .log_level = TEXRES_LOG_INFO};
    texres_context *ctx = NULL;
    texres_context_create(&o, &ctx);
    g_warnings = 0;
    return ctx;
}

static texres_scene *load_ok(texres_context *ctx, const char *path, const texres_load_options *o)
{
    texres_scene *s = NULL;
    texres_result r = texres_scene_load(ctx, path, o, &s);
    if (r != TEXRES_OK)
        fprintf(stderr, "load %s: %s: %s\n", path, texres_result_string(r), texres_context_error(ctx));
    return s;
}

/* Loads path, which must fail (with `expect` unless it is -1) with a
 * message "<path>: ...". */
static void expect_fail_at(int line, const char *path, int expect)
{
    texres_context *ctx = make_ctx();
    texres_scene *s = NULL;
    texres_result r = texres_scene_load(ctx, path, NULL, &s);
    const char *msg = texres_context_error(ctx);
    size_t n = strlen(path);
    bool named = strncmp(msg, path, n) == 0 && msg[n] == ':';
    if (r == TEXRES_OK || (expect >= 0 && (int)r != expect) || s || !named) {
        fprintf(stderr, "test_gltf.c:%d: expected failure %d, got %s: %s\n", line, expect, texres_result_string(r),
                msg);
        test_failures++;
    } else {
        fprintf(stderr, "  line %d: %s: %s\n", line, texres_result_string(r), msg);
    }
    texres_scene_release(s);
    texres_context_release(ctx);
}
#define EXPECT_FAIL(path, code) expect_fail_at(__LINE__, path, code)

/* Writes text as bad.gltf and expects it to fail. */
static void expect_fail_json_at(int line, const char *json, int expect)
{
    write_text("bad.gltf", json);
    expect_fail_at(line, in_dir("bad.gltf"), expect);
}
#define EXPECT_FAIL_JSON(json, code) expect_fail_json_at(__LINE__, json, code)

/* Same after replacing old by rep in base (freed here). */
#define EXPECT_FAIL_REP(base, old, rep, code)                                                                          \
    do {                                                                                                               \
        char *j_ = replaced(base, old, rep);                                                                           \
        expect_fail_json_at(__LINE__, j_, code);                                                                       \
        free(j_);                                                                                                      \
    } while (0)

/* ---- a glTF builder: binary data, bufferViews and accessors */

typedef struct gb {
    uint8_t bin[1 << 16];
    size_t n;
    char views[1 << 14], accs[1 << 14];
    int nviews, naccs;
} gb;

static gb *gb_new(void) { return calloc(1, sizeof(gb)); }

static int gb_view(gb *b, const void *data, size_t n, int stride)
{
    b->n = (b->n + 3) & ~(size_t)3;
    memcpy(b->bin + b->n, data, n);
    size_t l = strlen(b->views);
    char st[32] = "";
    if (stride)
        snprintf(st, sizeof st, ",\"byteStride\":%d", stride);
    snprintf(b->views + l, sizeof b->views - l, "%s{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu%s}",
             b->nviews ? "," : "", b->n, n, st);
    b->n += n;
    return b->nviews++;
}

static int gb_acc(gb *b, int view, size_t offset, int ctype, int count, const char *type, bool normalized)
{
    size_t l = strlen(b->accs);
    snprintf(b->accs + l, sizeof b->accs - l,
             "%s{\"bufferView\":%d,\"byteOffset\":%zu,\"componentType\":%d,\"count\":%d,\"type\":\"%s\"%s}",
             b->naccs ? "," : "", view, offset, ctype, count, type, normalized ? ",\"normalized\":true" : "");
    return b->naccs++;
}

static int gb_data(gb *b, const void *data, size_t n, int ctype, int count, const char *type, bool normalized)
{
    return gb_acc(b, gb_view(b, data, n, 0), 0, ctype, count, type, normalized);
}

/* The whole JSON. uri NULL: the data as a data URI; "": no uri (GLB); else that uri. */
static char *gb_json(const gb *b, const char *uri, const char *body)
{
    char *b64 = NULL, *u;
    if (!uri) {
        b64 = base64(b->bin, b->n);
        u = xprintf(",\"uri\":\"data:application/octet-stream;base64,%s\"", b64);
    } else if (!*uri) {
        u = xstrdup("");
    } else {
        u = xprintf(",\"uri\":\"%s\"", uri);
    }
    char *j = xprintf("{\"asset\":{\"version\":\"2.0\"},%s,\"accessors\":[%s],\"bufferViews\":[%s],"
                      "\"buffers\":[{\"byteLength\":%zu%s}]}",
                      body, b->accs, b->views, b->n, u);
    free(b64);
    free(u);
    return j;
}

/* GLB container of json and bin (bin may be NULL). */
static uint8_t *make_glb(const char *json, const uint8_t *bin, size_t bin_n, size_t *out_n)
{
    size_t jn = strlen(json), jp = (jn + 3) & ~(size_t)3, bp = (bin_n + 3) & ~(size_t)3;
    size_t total = 12 + 8 + jp + (bin ? 8 + bp : 0);
    uint8_t *d = calloc(1, total);
    uint32_t h[5] = {0x46546C67u, 2, (uint32_t)total, (uint32_t)jp, 0x4E4F534Au};
    memcpy(d, h, sizeof h); /* little-endian host, as everywhere texres builds */
    memcpy(d + 20, json, jn);
    memset(d + 20 + jn, ' ', jp - jn);
    if (bin) {
        uint32_t c[2] = {(uint32_t)bp, 0x004E4942u};
        memcpy(d + 20 + jp, c, 8);
        memcpy(d + 28 + jp, bin, bin_n);
    }
    *out_n = total;
    return d;
}

/* The unit quad in z = 0: positions, UVs and u16 indices (92 bytes). */
static const float quad_pos[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
static const float quad_uv[8] = {0, 0, 1, 0, 1, 1, 0, 1};
static const uint16_t quad_idx[6] = {0, 1, 2, 0, 2, 3};

static void gb_quad(gb *b, const uint16_t *idx)
{
    gb_data(b, quad_pos, sizeof quad_pos, 5126, 4, "VEC3", false);
    gb_data(b, quad_uv, sizeof quad_uv, 5126, 4, "VEC2", false);
    gb_data(b, idx ? idx : quad_idx, sizeof quad_idx, 5123, 6, "SCALAR", false);
}

#define QUAD_BODY                                                                                                      \
    "\"scene\":0,\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0,\"name\":\"quad\"}],"                             \
    "\"meshes\":[{\"name\":\"quad\",\"primitives\":[{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":1},"                \
    "\"indices\":2,\"material\":0}]}],"                                                                                \
    "\"materials\":[{\"name\":\"mat\",\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0}}}],"                \
    "\"textures\":[{\"source\":0,\"sampler\":0}],\"samplers\":[{}],\"images\":[{\"uri\":\"tex.png\"}]"

/* The quad as JSON with a data-URI buffer, and tex.png (640x480) beside it. */
static char *quad_json(void)
{
    gb *b = gb_new();
    gb_quad(b, NULL);
    char *j = gb_json(b, NULL, QUAD_BODY);
    free(b);
    write_png("tex.png", 640, 480);
    return j;
}

static void check_quad_scene(texres_scene *s)
{
    texres_scene_stats st;
    texres_scene_get_stats(s, &st);
    CHECK_EQ_INT(st.meshes, 1);
    CHECK_EQ_INT(st.instances, 1);
    CHECK_EQ_INT(st.materials, 1);
    CHECK_EQ_INT(st.textures, 1);
    CHECK_EQ_INT(st.triangles, 2);
    CHECK_NEAR(st.bounds_min[0], 0, 0); CHECK_NEAR(st.bounds_max[0], 1, 0);
    CHECK_NEAR(st.bounds_min[1], 0, 0); CHECK_NEAR(st.bounds_max[1], 1, 0);
    CHECK_NEAR(st.bounds_min[2], 0, 0); CHECK_NEAR(st.bounds_max[2], 0, 0);
    REQUIRE(s->mesh_count == 1 && s->material_count == 1 && s->texture_count == 1);
    CHECK(strcmp(s->meshes[0].name, "quad/0") == 0);
    CHECK_EQ_INT(s->meshes[0].material, 0);
    CHECK_EQ_INT(s->meshes[0].vertex_count, 4);
    REQUIRE(s->meshes[0].uvs[0]);
    for (int i = 0; i < 8; i++)
        CHECK_NEAR(s->meshes[0].uvs[0][i], quad_uv[i], 0);
    for (int i = 0; i < 6; i++)
        CHECK_EQ_INT(s->meshes[0].indices[i], quad_idx[i]);
    CHECK(s->meshes[0].normals == NULL);
    const texres__material *m = &s->materials[0];
    CHECK(strcmp(m->desc.name, "mat") == 0);
    REQUIRE(m->desc.slot_count == 1);
    CHECK_EQ_INT(m->desc.slots[0].texture, 0);
    CHECK_EQ_INT(m->desc.slots[0].kind, TEXRES_KIND_BASE_COLOR);
    CHECK_EQ_INT(m->desc.slots[0].uv_set, 0);
    CHECK_NEAR(m->desc.metallic, 1, 0);
    CHECK_NEAR(m->desc.roughness, 1, 0);
    texres_texture_desc td;
    REQUIRE(texres_scene_get_texture(s, 0, &td) == TEXRES_OK);
    CHECK_EQ_INT(td.width, 640);
    CHECK_EQ_INT(td.height, 480);
    CHECK_EQ_INT(td.channels, 3);
    CHECK_EQ_INT(td.bytes_per_channel, 1);
    CHECK(td.name && strcmp(td.name, "tex.png") == 0);
    CHECK(td.uri && strcmp(td.uri, "tex.png") == 0);
    CHECK_EQ_INT(s->textures[0].file_index, 0);
}

/* ------------------------------------------------------------------ shared scenes */

typedef struct shared_scene {
    const char *file;
    int images, materials, meshes, instances, cameras;
    uint64_t triangles;
    int sizes[19][3]; /* width, height, channels per image */
} shared_scene;

#define S2K3 {2048, 2048, 3}
#define S1K3 {1024, 1024, 3}
#define S1K4 {1024, 1024, 4}
#define S512 {512, 512, 3}

/* Counts and totals from python over the JSON (images, materials,
 * primitives, instances over the default scene's node tree, sum of index
 * counts / 3); sizes from each image's own header. */
static const shared_scene shared_scenes[] = {
    {"DamagedHelmet/glTF/DamagedHelmet.gltf", 5, 1, 1, 1, 0, 15452, {S2K3, S2K3, S2K3, S2K3, S2K3}},
    {"FlightHelmet512/glTF/FlightHelmet.gltf", 15, 6, 6, 6, 0, 94722,
     {S512, S512, S512, S512, S512, S512, S512, S512, S512, S512, S512, S512, {32, 32, 3}, S512, {512, 512, 4}}},
    {"GlassBrokenWindow/glTF/GlassBrokenWindow.gltf", 5, 3, 3, 3, 0, 987, {S1K3, S1K4, S1K3, S1K3, {256, 256, 3}}},
    {"GlassHurricaneCandleHolder/glTF/GlassHurricaneCandleHolder.gltf", 3, 2, 2, 2, 0, 4126, {S2K3, S2K3, S2K3}},
    {"GlassVaseFlowers/glTF/GlassVaseFlowers.gltf", 4, 3, 3, 4, 0, 14036, {S1K3, S1K4, S1K3, S1K3}},
    /* 6 materials in the file, and one for the primitive whose KHR_materials_variants add textures */
    {"SheenChair/glTF/SheenChair.gltf", 7, 7, 4, 4, 0, 39936, {S1K3, S512, S512, S512, S512, {1024, 512, 3}, S512}},
    {"StainedGlassLamp/glTF/StainedGlassLamp.gltf", 19, 13, 8, 8, 0, 35132,
     {S2K3, S2K3, S2K3, {2048, 2048, 4}, {256, 256, 3}, S2K3, S2K3, S2K3, S2K3, S2K3, S2K3, S2K3, S2K3, S512,
      {2048, 1024, 3}, {2048, 1024, 3}, {2048, 1024, 3}, {2048, 1024, 4}, {2048, 1024, 3}}},
    {"ToyCar/glTF/ToyCar.gltf", 8, 3, 3, 3, 8, 108936,
     {S1K4, S1K3, S1K4, S1K3, S512, S1K3, S512, {1024, 1024, 1}}},
};

static texres_scene *load_shared(texres_context *ctx, const char *rel)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/scenes/%s", test_shared_dir(), rel);
    return load_ok(ctx, path, NULL);
}

static void check_shared(int k)
{
    const shared_scene *e = &shared_scenes[k];
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    texres_scene *s = load_shared(ctx, e->file);
    CHECK(s != NULL);
    if (s) {
        texres_scene_stats st;
        texres_scene_get_stats(s, &st);
        CHECK_EQ_INT(st.textures, e->images);
        CHECK_EQ_INT(st.materials, e->materials);
        CHECK_EQ_INT(st.meshes, e->meshes);
        CHECK_EQ_INT(st.instances, e->instances);
        CHECK_EQ_INT(st.cameras, e->cameras);
        CHECK_EQ_INT(st.triangles, e->triangles);
        for (int a = 0; a < 3; a++) {
            CHECK(isfinite(st.bounds_min[a]) && isfinite(st.bounds_max[a]));
            CHECK(st.bounds_min[a] < st.bounds_max[a]);
        }
        for (int i = 0; i < e->images && i < (int)s->texture_count; i++) {
            const texres__texture *t = &s->textures[i];
            CHECK_EQ_INT(t->file_index, i);
            CHECK_EQ_INT(t->desc.width, e->sizes[i][0]);
            CHECK_EQ_INT(t->desc.height, e->sizes[i][1]);
            CHECK_EQ_INT(t->desc.channels, e->sizes[i][2]);
            CHECK_EQ_INT(t->desc.bytes_per_channel, 1);
            CHECK(t->desc.uri && t->desc.name && strcmp(t->desc.uri, t->desc.name) == 0);
        }
        for (size_t i = 0; i < s->mesh_count; i++) {
            CHECK(s->meshes[i].uvs[0] != NULL);
            CHECK(s->meshes[i].normals != NULL);
            CHECK(s->meshes[i].material >= 0 && s->meshes[i].material < (int)s->material_count);
        }
    }
    texres_scene_release(s);
    texres_context_release(ctx);
}

static void shared_damaged_helmet(void) { check_shared(0); }
static void shared_flight_helmet(void) { check_shared(1); }
static void shared_glass_broken_window(void) { check_shared(2); }
static void shared_glass_hurricane(void) { check_shared(3); }
static void shared_glass_vase_flowers(void) { check_shared(4); }
static void shared_sheen_chair(void) { check_shared(5); }
static void shared_stained_glass_lamp(void) { check_shared(6); }
static void shared_toy_car(void) { check_shared(7); }

static const texres_texture_slot *find_slot(const texres__material *m, texres_kind kind)
{
    for (int i = 0; i < m->desc.slot_count; i++)
        if (m->desc.slots[i].kind == kind)
            return &m->desc.slots[i];
    return NULL;
}

#define CHECK_SLOT(m, kind, tex, uv, ox, oy, rot, sx, sy)                                                              \
    do {                                                                                                               \
        const texres_texture_slot *sl_ = find_slot(m, kind);                                                           \
        CHECK(sl_ != NULL);                                                                                            \
        if (sl_) {                                                                                                     \
            CHECK_EQ_INT(sl_->texture, tex);                                                                           \
            CHECK_EQ_INT(sl_->uv_set, uv);                                                                             \
            CHECK_NEAR(sl_->offset[0], ox, 1e-6);                                                                      \
            CHECK_NEAR(sl_->offset[1], oy, 1e-6);                                                                      \
            CHECK_NEAR(sl_->rotation, rot, 1e-7);                                                                      \
            CHECK_NEAR(sl_->scale[0], sx, 1e-6);                                                                       \
            CHECK_NEAR(sl_->scale[1], sy, 1e-6);                                                                       \
        }                                                                                                              \
    } while (0)

/* Values as SheenChair.gltf writes them (materials 0 and 1). */
static void sheen_chair_slots(void)
{
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    texres_scene *s = load_shared(ctx, "SheenChair/glTF/SheenChair.gltf");
    REQUIRE(s && s->material_count == 7);
    const texres__material *m0 = &s->materials[0], *m1 = &s->materials[1];
    /* the variants' material: its default's slots first, then the variants' own */
    const texres__material *mv = &s->materials[6];
    CHECK(mv->desc.slot_count > 3);
    bool variant_mr = false;
    for (int k = 0; k < mv->desc.slot_count; k++)
        variant_mr |= mv->desc.slots[k].texture == 6 && mv->desc.slots[k].kind == TEXRES_KIND_METALLIC_ROUGHNESS;
    CHECK(variant_mr);
    CHECK(strcmp(m0->desc.name, "fabric Mystere Mango Velvet") == 0);
    CHECK_EQ_INT(m0->desc.slot_count, 3);
    CHECK_SLOT(m0, TEXRES_KIND_BASE_COLOR, 2, 0, -3.0, 3.0, 0.0, 7.0, 7.0);
    CHECK_SLOT(m0, TEXRES_KIND_NORMAL, 0, 0, -0.5, 0.5, 0.0, 2.0, 2.0);
    CHECK_SLOT(m0, TEXRES_KIND_OCCLUSION, 1, 1, 0, 0, 0, 1, 1); /* texCoord 1 */
    CHECK_NEAR(m0->desc.base_color[0], 0.883, 1e-6);
    CHECK_NEAR(m0->desc.metallic, 0.0, 0);
    CHECK_NEAR(m0->desc.roughness, 0.8, 1e-6);
    CHECK_EQ_INT(m1->desc.slot_count, 3);
    CHECK_SLOT(m1, TEXRES_KIND_BASE_COLOR, 3, 0, -0.8635584, 1.12502563, 0.08726647, 3, 3);
    CHECK_SLOT(m1, TEXRES_KIND_METALLIC_ROUGHNESS, 4, 0, -0.8635584, 1.12502563, 0.08726647, 3, 3);
    CHECK_SLOT(m1, TEXRES_KIND_OCCLUSION, 1, 1, 0, 0, 0, 1, 1);
    CHECK(m0->uv_set_mask == 3u);
    /* the meshes carry the second UV set the occlusion needs */
    for (size_t i = 0; i < s->mesh_count; i++)
        CHECK(s->meshes[i].uvs[1] != NULL);
    texres_scene_release(s);
    texres_context_release(ctx);
}

static void toy_car_cameras_slots(void)
{
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    texres_scene *s = load_shared(ctx, "ToyCar/glTF/ToyCar.gltf");
    REQUIRE(s && s->material_count == 3 && s->camera_count == 8);
    const texres__material *car = &s->materials[0], *fabric = &s->materials[1], *glass = &s->materials[2];
    CHECK_SLOT(fabric, TEXRES_KIND_BASE_COLOR, 6, 0, 0, 0, 0, 3, 3);
    CHECK_SLOT(fabric, TEXRES_KIND_NORMAL, 4, 0, 0, 0, 0, 3, 3);
    CHECK_SLOT(fabric, TEXRES_KIND_OCCLUSION, 5, 0, 0, 0, 0, 1, 1);
    CHECK_SLOT(car, TEXRES_KIND_CLEARCOAT, 7, 0, 0, 0, 0, 1, 1);
    CHECK_SLOT(car, TEXRES_KIND_EMISSIVE, 1, 0, 0, 0, 0, 1, 1);
    CHECK_EQ_INT(car->desc.slot_count, 6);
    CHECK(car->desc.double_sided);
    CHECK_NEAR(glass->desc.transmission, 1, 0);
    CHECK_NEAR(glass->desc.roughness, 0, 0);
    static const float yfov[8] = {0.9f, 0.41f, 0.68f, 0.63f, 0.96f, 0.96f, 0.96f, 0.96f};
    for (int i = 0; i < 8; i++) {
        texres_camera_desc c;
        REQUIRE(texres_scene_get_camera(s, i, &c) == TEXRES_OK);
        char name[16];
        snprintf(name, sizeof name, "Camera%03d", i + 1);
        CHECK(c.name && strcmp(c.name, name) == 0);
        CHECK_NEAR(c.yfov, yfov[i], 1e-6);
        texres__v3 d = texres__v3_sub(texres__v3_make(c.target[0], c.target[1], c.target[2]),
                                      texres__v3_make(c.position[0], c.position[1], c.position[2]));
        CHECK_NEAR(texres__v3_length(d), 1, 1e-5);
        texres__v3 up = texres__v3_make(c.up[0], c.up[1], c.up[2]);
        CHECK_NEAR(texres__v3_dot(d, up), 0, 1e-5);
    }
    texres_camera_desc c0;
    texres_scene_get_camera(s, 0, &c0);
    CHECK_NEAR(c0.position[0], -0.0169006381, 1e-7);
    CHECK_NEAR(c0.position[1], 0.0253599286, 1e-7);
    CHECK_NEAR(c0.position[2], 0.0302319955, 1e-7);
    texres_scene_release(s);
    texres_context_release(ctx);
}

/* ------------------------------------------------------------------ generated scenes */

static void quad_data_uri(void)
{
    dir_open();
    char *j = quad_json();
    write_text("quad.gltf", j);
    texres_context *ctx = make_ctx();
    texres_scene *s = load_ok(ctx, in_dir("quad.gltf"), NULL);
    CHECK(s != NULL);
    if (s)
        check_quad_scene(s);
    texres_scene_release(s);
    /* the same with the buffer in a file whose name needs percent-encoding */
    gb *b = gb_new();
    gb_quad(b, NULL);
    write_bytes("quad data.bin", b->bin, b->n);
    char *j2 = gb_json(b, "quad%20data.bin", QUAD_BODY);
    write_text("quad2.gltf", j2);
    s = load_ok(ctx, in_dir("quad2.gltf"), NULL);
    CHECK(s != NULL);
    if (s)
        check_quad_scene(s);
    texres_scene_release(s);
    /* application/gltf-buffer is the other buffer mime type */
    char *j3 = replaced(j, "application/octet-stream", "application/gltf-buffer");
    write_text("quad3.gltf", j3);
    s = load_ok(ctx, in_dir("quad3.gltf"), NULL);
    CHECK(s != NULL);
    texres_scene_release(s);
    texres_context_release(ctx);
    free(j);
    free(j2);
    free(j3);
    free(b);
    dir_close();
}

static void quad_glb(void)
{
    dir_open();
    write_png("tex.png", 640, 480);
    gb *b = gb_new();
    gb_quad(b, NULL);
    char *j = gb_json(b, "", QUAD_BODY);
    size_t n;
    uint8_t *glb = make_glb(j, b->bin, b->n, &n);
    write_bytes("quad.glb", glb, n);
    texres_context *ctx = make_ctx();
    texres_scene *s = load_ok(ctx, in_dir("quad.glb"), NULL);
    CHECK(s != NULL);
    if (s)
        check_quad_scene(s);
    texres_scene_release(s);
    texres_context_release(ctx);
    free(glb);
    free(j);
    free(b);
    dir_close();
}

/* Images held in the GLB's BIN chunk and in a data URI. */
static void glb_embedded_images(void)
{
    dir_open();
    gb *b = gb_new();
    gb_quad(b, NULL);
    uint8_t png[45], png2[45];
    make_png(png, 300, 200);
    int view = gb_view(b, png, sizeof png, 0);
    char *png2_64 = base64(png2, make_png(png2, 64, 32));
    char *body = xprintf("\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],"
                         "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":1},"
                         "\"indices\":2,\"material\":0}]}],"
                         "\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0}},"
                         "\"emissiveTexture\":{\"index\":1}}],"
                         "\"textures\":[{\"source\":0},{\"source\":1}],"
                         "\"images\":[{\"bufferView\":%d,\"mimeType\":\"image/png\",\"name\":\"embedded\"},"
                         "{\"uri\":\"data:image/png;base64,%s\"}]",
                         view, png2_64);
    char *j = gb_json(b, "", body);
    size_t n;
    uint8_t *glb = make_glb(j, b->bin, b->n, &n);
    write_bytes("emb.glb", glb, n);
    texres_context *ctx = make_ctx();
    texres_scene *s = load_ok(ctx, in_dir("emb.glb"), NULL);
    REQUIRE(s != NULL);
    CHECK_EQ_INT(s->texture_count, 2);
    texres_texture_desc t0, t1;
    texres_scene_get_texture(s, 0, &t0);
    texres_scene_get_texture(s, 1, &t1);
    CHECK(strcmp(t0.name, "embedded") == 0 && t0.uri == NULL);
    CHECK_EQ_INT(t0.width, 300);
    CHECK_EQ_INT(t0.height, 200);
    CHECK(strcmp(t1.name, "image 1") == 0 && t1.uri == NULL);
    CHECK_EQ_INT(t1.width, 64);
    CHECK_EQ_INT(t1.height, 32);
    CHECK(strcmp(s->meshes[0].name, "mesh 0/0") == 0);
    texres_scene_release(s);
    texres_context_release(ctx);
    free(glb);
    free(j);
    free(body);
    free(png2_64);
    free(b);
    dir_close();
}

/* Mode 5 and 6 on five vertices: three triangles each, the spec's vertex
 * order, and one consistent winding for the strip. */
static void strip_and_fan(void)
{
    dir_open();
    gb *b = gb_new();
    const float pos[15] = {0, 0, 0, 0, 1, 0, 1, 0, 0, 1, 1, 0, 2, 0, 0};
    gb_data(b, pos, sizeof pos, 5126, 5, "VEC3", false);
    const uint8_t idx[5] = {0, 1, 2, 3, 4};
    gb_data(b, idx, sizeof idx, 5121, 5, "SCALAR", false);
    char *j = gb_json(b, NULL,
                      "\"nodes\":[{\"mesh\":0},{\"mesh\":1}],"
                      "\"meshes\":[{\"name\":\"strip\",\"primitives\":[{\"attributes\":{\"POSITION\":0},\"mode\":5}]},"
                      "{\"name\":\"fan\",\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1,\"mode\":6}]}]");
    write_text("sf.gltf", j);
    texres_context *ctx = make_ctx();
    texres_scene *s = load_ok(ctx, in_dir("sf.gltf"), NULL);
    REQUIRE(s != NULL);
    REQUIRE(s->mesh_count == 2);
    texres_scene_stats st;
    texres_scene_get_stats(s, &st);
    CHECK_EQ_INT(st.triangles, 6);
    CHECK_EQ_INT(st.instances, 2); /* no "scenes": every root node */
    const uint32_t strip[9] = {0, 1, 2, 1, 3, 2, 2, 3, 4}, fan[9] = {1, 2, 0, 2, 3, 0, 3, 4, 0};
    REQUIRE(s->meshes[0].triangle_count == 3 && s->meshes[1].triangle_count == 3);
    for (int i = 0; i < 9; i++) {
        CHECK_EQ_INT(s->meshes[0].indices[i], strip[i]);
        CHECK_EQ_INT(s->meshes[1].indices[i], fan[i]);
    }
    for (int t = 0; t < 3; t++) { /* every strip triangle faces the same way */
        const uint32_t *k = s->meshes[0].indices + t * 3;
        const float *a = pos + k[0] * 3, *bb = pos + k[1] * 3, *c = pos + k[2] * 3;
        float z = (bb[0] - a[0]) * (c[1] - a[1]) - (bb[1] - a[1]) * (c[0] - a[0]);
        CHECK(z < 0);
    }
    texres_scene_release(s);
    texres_context_release(ctx);
    free(j);
    free(b);
    dir_close();
}

/* Positions and UVs interleaved in one bufferView with byteStride 20. */
static void interleaved_stride(void)
{
    dir_open();
    gb *b = gb_new();
    float inter[20];
    for (int v = 0; v < 4; v++) {
        memcpy(inter + v * 5, quad_pos + v * 3, 12);
        inter[v * 5 + 3] = quad_uv[v * 2] * 0.5f + 0.25f;
        inter[v * 5 + 4] = quad_uv[v * 2 + 1] * 2.0f;
    }
    int view = gb_view(b, inter, sizeof inter, 20);
    gb_acc(b, view, 0, 5126, 4, "VEC3", false);
    gb_acc(b, view, 12, 5126, 4, "VEC2", false);
    const uint8_t idx[6] = {0, 1, 2, 0, 2, 3};
    gb_data(b, idx, sizeof idx, 5121, 6, "SCALAR", false);
    char *j = gb_json(b, NULL,
                      "\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],"
                      "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":1},\"indices\":2}]}]");
    write_text("il.gltf", j);
    texres_context *ctx = make_ctx();
    texres_scene *s = load_ok(ctx, in_dir("il.gltf"), NULL);
    REQUIRE(s != NULL && s->mesh_count == 1);
    const texres__mesh *m = &s->meshes[0];
    for (int i = 0; i < 12; i++)
        CHECK_NEAR(m->positions[i], quad_pos[i], 0);
    REQUIRE(m->uvs[0]);
    for (int v = 0; v < 4; v++) {
        CHECK_NEAR(m->uvs[0][v * 2], quad_uv[v * 2] * 0.5 + 0.25, 0);
        CHECK_NEAR(m->uvs[0][v * 2 + 1], quad_uv[v * 2 + 1] * 2.0, 0);
    }
    for (int i = 0; i < 6; i++)
        CHECK_EQ_INT(m->indices[i], idx[i]);
    CHECK_EQ_INT(m->material, -1);
    texres_scene_release(s);
    texres_context_release(ctx);
    free(j);
    free(b);
    dir_close();
}

/* Primitives sharing one vertex accessor keep only the vertices they use.
 * (Draco primitives: meshcomp::, whose data is real Draco.) */
static void shared_vertices(void)
{
    dir_open();
    gb *b = gb_new();
    gb_quad(b, NULL);
    const uint16_t ia[3] = {0, 1, 2}, ib[3] = {2, 3, 0};
    gb_data(b, ia, sizeof ia, 5123, 3, "SCALAR", false);
    gb_data(b, ib, sizeof ib, 5123, 3, "SCALAR", false);
    char *j = gb_json(b, NULL,
                      "\"nodes\":[{\"mesh\":0}],\"meshes\":[{\"name\":\"m\",\"primitives\":["
                      "{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":1},\"indices\":3},"
                      "{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":1},\"indices\":4}]}]");
    write_text("sv.gltf", j);
    texres_context *ctx = make_ctx_logged();
    texres_scene *s = load_ok(ctx, in_dir("sv.gltf"), NULL);
    REQUIRE(s != NULL && s->mesh_count == 2);
    CHECK_EQ_INT(g_warnings, 0);
    CHECK_EQ_INT(s->instance_count, 2);
    const texres__mesh *m0 = &s->meshes[0], *m1 = &s->meshes[1];
    CHECK_EQ_INT(m0->vertex_count, 3);
    CHECK_EQ_INT(m1->vertex_count, 3);
    /* each triangle still has the corners it had in the file */
    const uint16_t *src[2] = {ia, ib};
    const texres__mesh *ms[2] = {m0, m1};
    for (int k = 0; k < 2; k++)
        for (int c = 0; c < 3; c++) {
            uint32_t v = ms[k]->indices[c];
            REQUIRE(v < ms[k]->vertex_count);
            for (int a = 0; a < 3; a++)
                CHECK_NEAR(ms[k]->positions[v * 3 + a], quad_pos[src[k][c] * 3 + a], 0);
            for (int a = 0; a < 2; a++)
                CHECK_NEAR(ms[k]->uvs[0][v * 2 + a], quad_uv[src[k][c] * 2 + a], 0);
        }
    texres_scene_release(s);
    texres_context_release(ctx);
    free(j);
    free(b);
    dir_close();
}

/* Normalized unsigned byte/short UVs, KHR_mesh_quantization plain integer
 * UVs, normalized signed bytes, and u32 indices. */
static void quantized_uvs(void)
{
    dir_open();
    gb *b = gb_new();
    gb_data(b, quad_pos, sizeof quad_pos, 5126, 4, "VEC3", false);
    const uint8_t u8[16] = {0, 0, 0, 0, 255, 0, 0, 0, 255, 128, 0, 0, 0, 255, 0, 0};
    const uint16_t u16[8] = {0, 0, 65535, 0, 65535, 32768, 0, 65535};
    const uint16_t plain[8] = {0, 0, 3, 0, 3, 7, 0, 7};
    const int8_t s8[16] = {-128, -127, 0, 0, 127, 0, 0, 0, 64, 0, 0, 0, 0, 127, 0, 0};
    gb_acc(b, gb_view(b, u8, sizeof u8, 4), 0, 5121, 4, "VEC2", true);
    gb_data(b, u16, sizeof u16, 5123, 4, "VEC2", true);
    gb_data(b, plain, sizeof plain, 5123, 4, "VEC2", false);
    gb_acc(b, gb_view(b, s8, sizeof s8, 4), 0, 5120, 4, "VEC2", true);
    const uint32_t idx[6] = {0, 1, 2, 0, 2, 3};
    gb_data(b, idx, sizeof idx, 5125, 6, "SCALAR", false);
    char *j = gb_json(b, NULL,
                      "\"extensionsUsed\":[\"KHR_mesh_quantization\"],\"extensionsRequired\":[\"KHR_mesh_quantization\"],"
                      "\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],"
                      "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":1,"
                      "\"TEXCOORD_1\":2,\"TEXCOORD_2\":3,\"TEXCOORD_3\":4},\"indices\":5}]}]");
    write_text("q.gltf", j);
    texres_context *ctx = make_ctx();
    texres_scene *s = load_ok(ctx, in_dir("q.gltf"), NULL);
    REQUIRE(s != NULL && s->mesh_count == 1);
    const texres__mesh *m = &s->meshes[0];
    REQUIRE(m->uvs[0] && m->uvs[1] && m->uvs[2] && m->uvs[3]);
    const float e0[8] = {0, 0, 1, 0, 1, 128 / 255.0f, 0, 1};
    const float e1[8] = {0, 0, 1, 0, 1, 32768 / 65535.0f, 0, 1};
    const float e2[8] = {0, 0, 3, 0, 3, 7, 0, 7};
    const float e3[8] = {-1, -1, 1, 0, 64 / 127.0f, 0, 0, 1};
    for (int i = 0; i < 8; i++) {
        CHECK_NEAR(m->uvs[0][i], e0[i], 1e-6);
        CHECK_NEAR(m->uvs[1][i], e1[i], 1e-6);
        CHECK_NEAR(m->uvs[2][i], e2[i], 0);
        CHECK_NEAR(m->uvs[3][i], e3[i], 1e-6);
    }
    for (int i = 0; i < 6; i++)
        CHECK_EQ_INT(m->indices[i], idx[i]);
    texres_scene_release(s);
    texres_context_release(ctx);
    free(j);
    free(b);
    dir_close();
}

static void load_bounds(const char *nodes_and_scenes, float mn[3], float mx[3], int *instances)
{
    gb *b = gb_new();
    gb_quad(b, NULL);
    char *body = xprintf("%s,\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":2}]}]",
                         nodes_and_scenes);
    char *j = gb_json(b, NULL, body);
    write_text("h.gltf", j);
    texres_context *ctx = make_ctx();
    texres_scene *s = load_ok(ctx, in_dir("h.gltf"), NULL);
    CHECK(s != NULL);
    texres_scene_stats st;
    texres_scene_get_stats(s, &st);
    memcpy(mn, st.bounds_min, sizeof st.bounds_min);
    memcpy(mx, st.bounds_max, sizeof st.bounds_max);
    *instances = st.instances;
    texres_scene_release(s);
    texres_context_release(ctx);
    free(j);
    free(body);
    free(b);
}

#define CHECK_BOUNDS(mn, mx, x0, y0, z0, x1, y1, z1)                                                                   \
    do {                                                                                                               \
        CHECK_NEAR(mn[0], x0, 1e-5); CHECK_NEAR(mn[1], y0, 1e-5); CHECK_NEAR(mn[2], z0, 1e-5);                         \
        CHECK_NEAR(mx[0], x1, 1e-5); CHECK_NEAR(mx[1], y1, 1e-5); CHECK_NEAR(mx[2], z1, 1e-5);                         \
    } while (0)

/* Parent translation (10,0,0); child rotated 90 degrees about +Z and scaled
 * by 2: the unit quad goes to x in [8,10], y in [0,2]. */
static void hierarchy_trs(void)
{
    dir_open();
    float mn[3], mx[3];
    int n;
    load_bounds("\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"translation\":[10,0,0],\"children\":[1]},"
                "{\"mesh\":0,\"rotation\":[0,0,0.70710678,0.70710678],\"scale\":[2,2,2]}]",
                mn, mx, &n);
    CHECK_EQ_INT(n, 1);
    CHECK_BOUNDS(mn, mx, 8, 0, 0, 10, 2, 0);
    /* three levels, the mesh on the middle and last node */
    load_bounds("\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"translation\":[0,0,-5],\"children\":[1]},"
                "{\"mesh\":0,\"scale\":[1,1,1],\"children\":[2]},{\"mesh\":0,\"translation\":[0,3,0]}]",
                mn, mx, &n);
    CHECK_EQ_INT(n, 2);
    CHECK_BOUNDS(mn, mx, 0, 0, -5, 1, 4, -5);
    dir_close();
}

/* Column-major matrices: parent translation (0,5,0); child scale 3 then
 * translation (1,0,0): x in [1,4], y in [5,8]. A rotation matrix about +Z
 * maps (u,v) to (-v,u). */
static void hierarchy_matrix(void)
{
    dir_open();
    float mn[3], mx[3];
    int n;
    load_bounds("\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"matrix\":[1,0,0,0,0,1,0,0,0,0,1,0,0,5,0,1],"
                "\"children\":[1]},{\"mesh\":0,\"matrix\":[3,0,0,0,0,3,0,0,0,0,3,0,1,0,0,1]}]",
                mn, mx, &n);
    CHECK_EQ_INT(n, 1);
    CHECK_BOUNDS(mn, mx, 1, 5, 0, 4, 8, 0);
    load_bounds("\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0,\"matrix\":[0,1,0,0,-1,0,0,0,0,0,1,0,0,0,0,1]}]",
                mn, mx, &n);
    CHECK_BOUNDS(mn, mx, -1, 0, 0, 0, 1, 0);
    dir_close();
}

/* Deep but legal chains load (no recursion); deeper than the limit fail. */
static void hierarchy_deep(void)
{
    dir_open();
    for (int pass = 0; pass < 2; pass++) {
        int depth = pass == 0 ? 1000 : 1100;
        size_t cap = (size_t)depth * 64 + 64;
        char *nodes = malloc(cap);
        size_t l = (size_t)snprintf(nodes, cap, "\"nodes\":[");
        for (int i = 0; i < depth - 1; i++)
            l += (size_t)snprintf(nodes + l, cap - l, "{\"children\":[%d],\"translation\":[0,0,1]},", i + 1);
        snprintf(nodes + l, cap - l, "{\"mesh\":0}]");
        gb *b = gb_new();
        gb_quad(b, NULL);
        char *body = xprintf("\"scenes\":[{\"nodes\":[0]}],%s,\"meshes\":[{\"primitives\":[{\"attributes\":"
                             "{\"POSITION\":0},\"indices\":2}]}]",
                             nodes);
        char *j = gb_json(b, NULL, body);
        if (pass == 0) {
            write_text("deep.gltf", j);
            texres_context *ctx = make_ctx();
            texres_scene *s = load_ok(ctx, in_dir("deep.gltf"), NULL);
            CHECK(s != NULL);
            texres_scene_stats st;
            texres_scene_get_stats(s, &st);
            CHECK_EQ_INT(st.instances, 1);
            CHECK_NEAR(st.bounds_min[2], depth - 1, 1e-3);
            texres_scene_release(s);
            texres_context_release(ctx);
        } else {
            EXPECT_FAIL_JSON(j, TEXRES_ERROR_INVALID_DATA);
        }
        free(j);
        free(body);
        free(b);
        free(nodes);
    }
    /* JSON nested 100000 deep: cJSON's nesting limit, not a stack overflow */
    size_t n = 200000;
    char *deep = malloc(n * 2 + 64);
    size_t l = (size_t)sprintf(deep, "{\"asset\":{\"version\":\"2.0\"},\"extras\":");
    for (size_t i = 0; i < n / 2; i++)
        deep[l++] = '[';
    for (size_t i = 0; i < n / 2; i++)
        deep[l++] = ']';
    strcpy(deep + l, "}");
    EXPECT_FAIL_JSON(deep, TEXRES_ERROR_INVALID_DATA);
    free(deep);
    dir_close();
}

static void texture_transform(void)
{
    dir_open();
    char *base = quad_json();
    char *j = replaced(base, "\"baseColorTexture\":{\"index\":0}",
                       "\"baseColorTexture\":{\"index\":0,\"texCoord\":0,\"extensions\":{\"KHR_texture_transform\":"
                       "{\"offset\":[0.5,0.25],\"rotation\":0.3,\"scale\":[2,4],\"texCoord\":1}}},"
                       "\"metallicRoughnessTexture\":{\"index\":0,\"texCoord\":2,\"extensions\":"
                       "{\"KHR_texture_transform\":{\"scale\":[8,8]}}}");
    write_text("tt.gltf", j);
    texres_context *ctx = make_ctx();
    texres_scene *s = load_ok(ctx, in_dir("tt.gltf"), NULL);
    REQUIRE(s != NULL && s->material_count == 1);
    const texres__material *m = &s->materials[0];
    CHECK_EQ_INT(m->desc.slot_count, 2);
    CHECK_SLOT(m, TEXRES_KIND_BASE_COLOR, 0, 1, 0.5, 0.25, 0.3, 2, 4);
    CHECK_SLOT(m, TEXRES_KIND_METALLIC_ROUGHNESS, 0, 2, 0, 0, 0, 8, 8);
    CHECK_NEAR(m->slot_linear[0][0], cos(0.3) * 2, 1e-6);
    CHECK_NEAR(m->slot_linear[0][1], -sin(0.3) * 4, 1e-6);
    CHECK_EQ_INT(m->uv_set_mask, 6);
    texres_scene_release(s);
    texres_context_release(ctx);
    free(j);
    free(base);
    dir_close();
}

static void material_factors(void)
{
    dir_open();
    char *base = quad_json();
    static const char *ti = "{\"index\":0}";
    char *mat = xprintf(
        "\"materials\":[{\"name\":\"all\",\"alphaMode\":\"MASK\",\"alphaCutoff\":0.3,\"doubleSided\":true,"
        "\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.1,0.2,0.3,0.4],\"metallicFactor\":0.25,"
        "\"baseColorTexture\":%s,\"metallicRoughnessTexture\":%s},"
        "\"normalTexture\":%s,\"occlusionTexture\":%s,\"emissiveTexture\":%s,\"extensions\":{"
        "\"KHR_materials_transmission\":{\"transmissionFactor\":0.7,\"transmissionTexture\":%s},"
        "\"KHR_materials_volume\":{\"thicknessFactor\":0.125,\"thicknessTexture\":%s},"
        "\"KHR_materials_ior\":{\"ior\":1.33},"
        "\"KHR_materials_clearcoat\":{\"clearcoatTexture\":%s,\"clearcoatRoughnessTexture\":%s,"
        "\"clearcoatNormalTexture\":%s},"
        "\"KHR_materials_sheen\":{\"sheenColorTexture\":%s,\"sheenRoughnessTexture\":%s},"
        "\"KHR_materials_specular\":{\"specularTexture\":%s,\"specularColorTexture\":%s},"
        "\"KHR_materials_iridescence\":{\"iridescenceTexture\":%s,\"iridescenceThicknessTexture\":%s},"
        "\"KHR_materials_anisotropy\":{\"anisotropyTexture\":%s},"
        "\"KHR_materials_diffuse_transmission\":{\"diffuseTransmissionTexture\":%s,"
        "\"diffuseTransmissionColorTexture\":%s}}},"
        "{\"name\":\"blend\",\"alphaMode\":\"BLEND\"},{\"name\":\"variant only\"}],"
        "\"extensions\":{\"KHR_materials_variants\":{\"variants\":[{\"name\":\"a\"}]}}",
        ti, ti, "{\"index\":0,\"scale\":0.25}", "{\"index\":0,\"strength\":0.5}", ti, ti, ti, ti, ti,
        "{\"index\":0,\"scale\":0}", ti, ti, ti, ti, ti, ti, ti, ti, ti);
    char *j1 = replaced(base, "\"materials\":[{\"name\":\"mat\",\"pbrMetallicRoughness\":{\"baseColorTexture\":"
                              "{\"index\":0}}}]",
                        mat);
    char *j = replaced(j1, "\"material\":0}", "\"material\":1,\"extensions\":{\"KHR_materials_variants\":"
                                              "{\"mappings\":[{\"material\":2,\"variants\":[0]}]}}}");
    write_text("mf.gltf", j);
    texres_context *ctx = make_ctx();
    texres_scene *s = load_ok(ctx, in_dir("mf.gltf"), NULL);
    REQUIRE(s != NULL && s->material_count == 3);
    const texres__material *m = &s->materials[0];
    REQUIRE(m->desc.slot_count == 19);
    for (int k = 0; k < 19; k++) {
        CHECK_EQ_INT(m->desc.slots[k].kind, k); /* every kind, in texres_kind order */
        CHECK_EQ_INT(m->desc.slots[k].texture, 0);
        /* a normal map's scale and an occlusion map's strength; 1 elsewhere;
         * a scale of 0 kept as a tiny one (0 would read as 1) */
        float st = texres_slot_strength(&m->desc.slots[k]);
        if (k == TEXRES_KIND_NORMAL)
            CHECK_NEAR(st, 0.25, 0);
        else if (k == TEXRES_KIND_OCCLUSION)
            CHECK_NEAR(st, 0.5, 0);
        else if (k == TEXRES_KIND_CLEARCOAT_NORMAL)
            CHECK(st > 0 && st < 1e-5);
        else
            CHECK_NEAR(st, 1, 0);
    }
    CHECK_EQ_INT(m->desc.alpha_mode, TEXRES_ALPHA_MASK);
    CHECK_NEAR(m->desc.alpha_cutoff, 0.3, 1e-7);
    CHECK(m->desc.double_sided);
    CHECK_NEAR(m->desc.base_color[0], 0.1, 1e-7);
    CHECK_NEAR(m->desc.base_color[3], 0.4, 1e-7);
    CHECK_NEAR(m->desc.metallic, 0.25, 0);
    CHECK_NEAR(m->desc.roughness, 1, 0);
    CHECK_NEAR(m->desc.transmission, 0.7, 1e-7);
    CHECK_NEAR(m->desc.ior, 1.33, 1e-6);
    CHECK_NEAR(m->desc.thickness, 0.125, 0);
    CHECK_EQ_INT(s->materials[1].desc.alpha_mode, TEXRES_ALPHA_BLEND);
    CHECK_NEAR(s->materials[1].desc.ior, 1.5, 0);
    CHECK(!s->materials[1].desc.double_sided);
    CHECK(strcmp(s->materials[2].desc.name, "variant only") == 0);
    CHECK_EQ_INT(s->meshes[0].material, 1); /* the default material, not the variant */
    texres_scene_release(s);
    texres_context_release(ctx);
    free(j);
    free(j1);
    free(mat);
    free(base);
    dir_close();
}

/* A texture reaching its image through EXT_texture_webp; a texture with no
 * image (warning, slot skipped); an image format the probe does not know
 * (warning, size unknown). */
static void texture_sources(void)
{
    dir_open();
    char *base = quad_json();
    uint8_t webp[30] = {'R', 'I', 'F', 'F', 22, 0, 0, 0, 'W', 'E', 'B', 'P', 'V', 'P', '8', 'L', 10, 0, 0, 0, 0x2f};
    uint32_t bits = (100 - 1) | (50 - 1) << 14;
    memcpy(webp + 21, &bits, 4);
    write_bytes("tex.webp", webp, sizeof webp);
    write_text("tex.dds", "DDS |not really a dds");
    char *j1 = replaced(base, "\"textures\":[{\"source\":0,\"sampler\":0}]",
                        "\"textures\":[{\"sampler\":0,\"extensions\":{\"EXT_texture_webp\":{\"source\":1}}},"
                        "{\"sampler\":0},{\"source\":0,\"extensions\":{\"EXT_texture_webp\":{\"source\":1}}},"
                        "{\"extensions\":{\"MSFT_texture_dds\":{\"source\":2}}}]");
    char *j2 = replaced(j1, "\"images\":[{\"uri\":\"tex.png\"}]",
                        "\"images\":[{\"uri\":\"tex.png\"},{\"uri\":\"tex.webp\"},{\"uri\":\"tex.dds\"}]");
    char *j = replaced(j2, "\"baseColorTexture\":{\"index\":0}}",
                       "\"baseColorTexture\":{\"index\":0}},\"normalTexture\":{\"index\":1},"
                       "\"occlusionTexture\":{\"index\":2},\"emissiveTexture\":{\"index\":3}");
    write_text("ts.gltf", j);
    texres_context *ctx = make_ctx_logged();
    texres_scene *s = load_ok(ctx, in_dir("ts.gltf"), NULL);
    REQUIRE(s != NULL && s->texture_count == 3);
    CHECK_EQ_INT(g_warnings, 2);
    CHECK_EQ_INT(s->textures[1].desc.width, 100);
    CHECK_EQ_INT(s->textures[1].desc.height, 50);
    CHECK_EQ_INT(s->textures[2].desc.width, 0); /* unknown */
    const texres__material *m = &s->materials[0];
    CHECK_EQ_INT(m->desc.slot_count, 3);
    CHECK_SLOT(m, TEXRES_KIND_BASE_COLOR, 1, 0, 0, 0, 0, 1, 1);
    CHECK(find_slot(m, TEXRES_KIND_NORMAL) == NULL);
    CHECK_SLOT(m, TEXRES_KIND_OCCLUSION, 0, 0, 0, 0, 0, 1, 1); /* "source" wins over the extension */
    CHECK_SLOT(m, TEXRES_KIND_EMISSIVE, 2, 0, 0, 0, 0, 1, 1);
    texres_scene_release(s);
    texres_context_release(ctx);
    free(j);
    free(j1);
    free(j2);
    free(base);
    dir_close();
}

/* Points and lines are skipped; the triangle primitive keeps its index in the name. */
static void points_lines_skipped(void)
{
    dir_open();
    char *base = quad_json();
    char *j = replaced(base, "\"primitives\":[{",
                       "\"primitives\":[{\"attributes\":{\"POSITION\":0},\"mode\":0},"
                       "{\"attributes\":{\"POSITION\":0},\"mode\":1,\"indices\":2},{");
    write_text("pl.gltf", j);
    texres_context *ctx = make_ctx_logged();
    texres_scene *s = load_ok(ctx, in_dir("pl.gltf"), NULL);
    REQUIRE(s != NULL);
    CHECK_EQ_INT(s->mesh_count, 1);
    CHECK_EQ_INT(s->instance_count, 1);
    CHECK(strcmp(s->meshes[0].name, "quad/2") == 0);
    CHECK_EQ_INT(g_warnings, 2); /* each skipped primitive says so */
    texres_scene_release(s);
    texres_context_release(ctx);
    free(j);
    free(base);
    dir_close();
}

/* Sparse accessors: on zeros (no bufferView) and on top of a bufferView. */
static void sparse_accessor(void)
{
    dir_open();
    gb *b = gb_new();
    gb_quad(b, NULL);
    const uint8_t sidx[4] = {1, 2, 3, 0};
    const float sval[9] = {2, 0, 0, 2, 2, 0, 0, 2, 0};
    int iv = gb_view(b, sidx, 3, 0), vv = gb_view(b, sval, sizeof sval, 0);
    const uint16_t sidx2[1] = {2};
    const float sval2[3] = {5, 5, 5};
    int iv2 = gb_view(b, sidx2, sizeof sidx2, 0), vv2 = gb_view(b, sval2, sizeof sval2, 0);
    char *acc = xprintf(",{\"componentType\":5126,\"count\":4,\"type\":\"VEC3\",\"sparse\":{\"count\":3,"
                        "\"indices\":{\"bufferView\":%d,\"componentType\":5121},\"values\":{\"bufferView\":%d}}}"
                        ",{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\",\"sparse\":{\"count\":1,"
                        "\"indices\":{\"bufferView\":%d,\"componentType\":5123},\"values\":{\"bufferView\":%d}}}",
                        iv, vv, iv2, vv2);
    strcat(b->accs, acc);
    char *j = gb_json(b, NULL,
                      "\"nodes\":[{\"mesh\":0},{\"mesh\":1}],\"meshes\":[{\"primitives\":[{\"attributes\":"
                      "{\"POSITION\":3},\"indices\":2}]},{\"primitives\":[{\"attributes\":{\"POSITION\":4},"
                      "\"indices\":2}]}]");
    write_text("sp.gltf", j);
    texres_context *ctx = make_ctx();
    texres_scene *s = load_ok(ctx, in_dir("sp.gltf"), NULL);
    REQUIRE(s != NULL && s->mesh_count == 2);
    const float e0[12] = {0, 0, 0, 2, 0, 0, 2, 2, 0, 0, 2, 0};
    const float e1[12] = {0, 0, 0, 1, 0, 0, 5, 5, 5, 0, 1, 0};
    for (int i = 0; i < 12; i++) {
        CHECK_NEAR(s->meshes[0].positions[i], e0[i], 0);
        CHECK_NEAR(s->meshes[1].positions[i], e1[i], 0);
    }
    texres_scene_release(s);
    texres_context_release(ctx);
    /* sparse indices out of order or past the count */
    char *bad = replaced(j, "\"count\":1,", "\"count\":2,");
    EXPECT_FAIL_JSON(bad, TEXRES_ERROR_INVALID_DATA); /* two u16 indices need 4 bytes: view has 2 */
    free(bad);
    free(j);
    free(acc);
    free(b);
    b = gb_new();
    gb_quad(b, NULL);
    const uint8_t dec[3] = {2, 1, 3};
    iv = gb_view(b, dec, 3, 0);
    vv = gb_view(b, sval, sizeof sval, 0);
    acc = xprintf(",{\"componentType\":5126,\"count\":4,\"type\":\"VEC3\",\"sparse\":{\"count\":3,"
                  "\"indices\":{\"bufferView\":%d,\"componentType\":5121},\"values\":{\"bufferView\":%d}}}",
                  iv, vv);
    strcat(b->accs, acc);
    j = gb_json(b, NULL, "\"nodes\":[{\"mesh\":0}],\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":3}}]}]");
    EXPECT_FAIL_JSON(j, TEXRES_ERROR_INVALID_DATA);
    free(j);
    free(acc);
    free(b);
    dir_close();
}

/* opts->scene picks a scene (1-based); 0 takes the file's "scene". */
static void scene_choice(void)
{
    dir_open();
    gb *b = gb_new();
    gb_quad(b, NULL);
    const char *rest = "\"nodes\":[{\"mesh\":0},{\"mesh\":0,\"translation\":[5,0,0]},{\"mesh\":0,\"translation\":"
                       "[0,7,0]}],\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":2}]}]";
    char *body = xprintf("\"scene\":1,\"scenes\":[{\"nodes\":[0]},{\"nodes\":[1,2]}],%s", rest);
    char *j = gb_json(b, NULL, body);
    write_text("sc.gltf", j);
    texres_context *ctx = make_ctx();
    static const int want[3] = {2, 1, 2};
    for (int k = 0; k < 3; k++) {
        texres_load_options o = {.scene = k};
        texres_scene *s = load_ok(ctx, in_dir("sc.gltf"), &o);
        REQUIRE(s != NULL);
        CHECK_EQ_INT(s->instance_count, want[k]);
        texres_scene_release(s);
    }
    texres_load_options o = {.scene = 3};
    texres_scene *s = NULL;
    CHECK_EQ_INT(texres_scene_load(ctx, in_dir("sc.gltf"), &o, &s), TEXRES_ERROR_INVALID_ARGUMENT);
    CHECK(strncmp(texres_context_error(ctx), in_dir("sc.gltf"), strlen(in_dir("sc.gltf"))) == 0);
    CHECK(s == NULL);
    /* no "scenes": every node that is no other node's child */
    char *body2 = xprintf("\"nodes\":[{\"mesh\":0,\"children\":[2]},{\"mesh\":0,\"translation\":[5,0,0]},"
                          "{\"mesh\":0,\"translation\":[0,7,0]}],\"meshes\":[{\"primitives\":[{\"attributes\":"
                          "{\"POSITION\":0},\"indices\":2}]}]");
    char *j2 = gb_json(b, NULL, body2);
    write_text("sc2.gltf", j2);
    s = load_ok(ctx, in_dir("sc2.gltf"), NULL);
    REQUIRE(s != NULL);
    CHECK_EQ_INT(s->instance_count, 3);
    texres_scene_stats st;
    texres_scene_get_stats(s, &st);
    CHECK_BOUNDS(st.bounds_min, st.bounds_max, 0, 0, 0, 6, 8, 0);
    texres_scene_release(s);
    texres_context_release(ctx);
    free(j);
    free(j2);
    free(body);
    free(body2);
    free(b);
    dir_close();
}

/* Cameras in traversal order: position, -Z forward, +Y up, yfov, names;
 * an orthographic one with its xmag/ymag (magnitudes) and no yfov. */
static void cameras(void)
{
    dir_open();
    gb *b = gb_new();
    gb_quad(b, NULL);
    char *j = gb_json(b, NULL,
                      "\"scenes\":[{\"nodes\":[0,1,2]}],\"nodes\":["
                      "{\"camera\":0,\"translation\":[0,0,5],\"children\":[3]},"
                      "{\"camera\":1,\"rotation\":[0,0.70710678,0,0.70710678]},"
                      "{\"camera\":2},{\"camera\":0,\"translation\":[1,0,0],\"mesh\":0}],"
                      "\"cameras\":[{\"name\":\"front\",\"type\":\"perspective\",\"perspective\":{\"yfov\":0.5,"
                      "\"znear\":0.1}},{\"type\":\"perspective\",\"perspective\":{\"yfov\":1.2,\"znear\":0.1}},"
                      "{\"type\":\"orthographic\",\"orthographic\":{\"xmag\":2.5,\"ymag\":-1.5,\"znear\":0,\"zfar\":1}}],"
                      "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":2}]}]");
    write_text("cam.gltf", j);
    texres_context *ctx = make_ctx_logged();
    texres_scene *s = load_ok(ctx, in_dir("cam.gltf"), NULL);
    REQUIRE(s != NULL);
    CHECK_EQ_INT(g_warnings, 0);
    REQUIRE(s->camera_count == 4);
    texres_camera_desc c;
    texres_scene_get_camera(s, 0, &c);
    CHECK(strcmp(c.name, "front") == 0);
    CHECK_NEAR(c.yfov, 0.5, 0);
    CHECK_BOUNDS(c.position, c.target, 0, 0, 5, 0, 0, 4);
    CHECK_NEAR(c.up[1], 1, 1e-6);
    texres_scene_get_camera(s, 1, &c); /* node 3, the child of node 0 */
    CHECK(strcmp(c.name, "front") == 0);
    CHECK_BOUNDS(c.position, c.target, 1, 0, 5, 1, 0, 4);
    texres_scene_get_camera(s, 2, &c); /* node 1: turned +90 degrees about Y, looks along -X */
    CHECK(strcmp(c.name, "camera 1") == 0);
    CHECK_NEAR(c.yfov, 1.2, 1e-6);
    CHECK_BOUNDS(c.position, c.target, 0, 0, 0, -1, 0, 0);
    CHECK_NEAR(c.up[0], 0, 1e-6); CHECK_NEAR(c.up[1], 1, 1e-6); CHECK_NEAR(c.up[2], 0, 1e-6);
    CHECK_NEAR(c.xmag, 0, 0); CHECK_NEAR(c.ymag, 0, 0);
    texres_scene_get_camera(s, 3, &c); /* node 2: orthographic at the origin */
    CHECK_NEAR(c.xmag, 2.5, 0); CHECK_NEAR(c.ymag, 1.5, 0);
    CHECK_BOUNDS(c.position, c.target, 0, 0, 0, 0, 0, -1);
    texres_scene_release(s);
    texres_context_release(ctx);
    free(j);
    free(b);
    dir_close();
}

/* ------------------------------------------------------------------ malformed */

static void bad_json_text(void)
{
    dir_open();
    char *j = quad_json();
    size_t n = strlen(j);
    j[n / 2] = 0;
    EXPECT_FAIL_JSON(j, TEXRES_ERROR_INVALID_DATA); /* truncated */
    EXPECT_FAIL_JSON("", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_JSON("[1,2,3]", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_JSON("{\"asset\":{\"version\":\"2.0\"}} trailing", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_JSON("{\"scenes\":[]}", TEXRES_ERROR_INVALID_DATA);                  /* no asset */
    EXPECT_FAIL_JSON("{\"asset\":{\"version\":\"1.0\"}}", TEXRES_ERROR_UNSUPPORTED); /* glTF 1 */
    EXPECT_FAIL_JSON("{\"asset\":{\"version\":2}}", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_JSON("{\"asset\":{\"version\":\"2.0\"},\"extensionsRequired\":[\"FAKE_mesh_teleportation\"]}",
                     TEXRES_ERROR_UNSUPPORTED);
    EXPECT_FAIL_JSON("{\"asset\":{\"version\":\"2.0\"},\"extensionsRequired\":[7]}", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL(in_dir("does-not-exist.gltf"), TEXRES_ERROR_IO);
    /* every prefix of a valid file fails cleanly */
    free(j);
    j = quad_json();
    n = strlen(j);
    for (size_t k = 0; k < n; k += 7) {
        char c = j[k];
        j[k] = 0;
        write_text("cut.gltf", j);
        j[k] = c;
        texres_context *ctx = make_ctx();
        texres_scene *s = NULL;
        texres_result r = texres_scene_load(ctx, in_dir("cut.gltf"), NULL, &s);
        CHECK(r != TEXRES_OK);
        CHECK(strncmp(texres_context_error(ctx), in_dir("cut.gltf"), strlen(in_dir("cut.gltf"))) == 0);
        texres_scene_release(s);
        texres_context_release(ctx);
    }
    free(j);
    dir_close();
}

static void bad_glb(void)
{
    dir_open();
    write_png("tex.png", 640, 480);
    gb *b = gb_new();
    gb_quad(b, NULL);
    char *j = gb_json(b, "", QUAD_BODY);
    size_t n;
    uint8_t *glb = make_glb(j, b->bin, b->n, &n);
    const char *p = in_dir("bad.glb");
    uint8_t *d = malloc(n + 16);
    size_t jp = (strlen(j) + 3) & ~(size_t)3;
    /* truncated at every length */
    for (size_t k = 0; k < n; k++) {
        write_bytes("bad.glb", glb, k);
        texres_context *ctx = make_ctx();
        texres_scene *s = NULL;
        texres_result r = texres_scene_load(ctx, p, NULL, &s);
        if (r == TEXRES_OK || strncmp(texres_context_error(ctx), p, strlen(p)) != 0) {
            fprintf(stderr, "prefix %zu: %s\n", k, texres_context_error(ctx));
            test_failures++;
        }
        texres_scene_release(s);
        texres_context_release(ctx);
    }
    EXPECT_FAIL(p, TEXRES_ERROR_INVALID_DATA);
    uint32_t v;
#define MUTATE(off, val)                                                                                               \
    do {                                                                                                               \
        memcpy(d, glb, n);                                                                                             \
        v = (uint32_t)(val);                                                                                           \
        memcpy(d + (off), &v, 4);                                                                                      \
        write_bytes("bad.glb", d, n);                                                                                  \
    } while (0)
    MUTATE(8, n + 4); /* header length past the file */
    EXPECT_FAIL(p, TEXRES_ERROR_INVALID_DATA);
    MUTATE(4, 1); /* version */
    EXPECT_FAIL(p, TEXRES_ERROR_UNSUPPORTED);
    MUTATE(12, n); /* JSON chunk length past the end */
    EXPECT_FAIL(p, TEXRES_ERROR_INVALID_DATA);
    MUTATE(12, 0xffffffffu);
    EXPECT_FAIL(p, TEXRES_ERROR_INVALID_DATA);
    MUTATE(12, jp - 4); /* JSON chunk shorter: the JSON is cut and the rest is garbage */
    EXPECT_FAIL(p, TEXRES_ERROR_INVALID_DATA);
    MUTATE(16, 0x004E4942u); /* first chunk BIN */
    EXPECT_FAIL(p, TEXRES_ERROR_INVALID_DATA);
    MUTATE(20 + jp, b->n + 8); /* BIN chunk length past the end */
    EXPECT_FAIL(p, TEXRES_ERROR_INVALID_DATA);
    MUTATE(20 + jp, 0x7fffffffu);
    EXPECT_FAIL(p, TEXRES_ERROR_INVALID_DATA);
    MUTATE(20 + jp, 40); /* BIN shorter than the buffer's byteLength */
    EXPECT_FAIL(p, TEXRES_ERROR_INVALID_DATA);
    MUTATE(8, n - 4); /* length cuts the BIN chunk */
    EXPECT_FAIL(p, TEXRES_ERROR_INVALID_DATA);
    /* buffer 0 without uri and no BIN chunk */
    free(glb);
    glb = make_glb(j, NULL, 0, &n);
    write_bytes("bad.glb", glb, n);
    EXPECT_FAIL(p, TEXRES_ERROR_INVALID_DATA);
    /* a .glb extension holding JSON works, a .gltf holding GLB too */
    free(glb);
    glb = make_glb(j, b->bin, b->n, &n);
    write_bytes("really-glb.gltf", glb, n);
    texres_context *ctx = make_ctx();
    texres_scene *s = load_ok(ctx, in_dir("really-glb.gltf"), NULL);
    CHECK(s != NULL);
    texres_scene_release(s);
    texres_context_release(ctx);
#undef MUTATE
    free(d);
    free(glb);
    free(j);
    free(b);
    dir_close();
}

static void bad_buffers(void)
{
    dir_open();
    char *base = quad_json();
    /* accessor past its bufferView, bufferView past its buffer, buffer shorter than its byteLength */
    EXPECT_FAIL_REP(base, "\"count\":4,\"type\":\"VEC3\"", "\"count\":5,\"type\":\"VEC3\"", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"byteOffset\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC2\"",
                    "\"byteOffset\":4,\"componentType\":5126,\"count\":4,\"type\":\"VEC2\"", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"byteLength\":12}", "\"byteLength\":16}", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"byteOffset\":80,", "\"byteOffset\":9007199254740992,", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"byteLength\":92", "\"byteLength\":200", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"byteLength\":48}", "\"byteLength\":48,\"byteStride\":6}", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"byteLength\":48}", "\"byteLength\":48,\"byteStride\":256}", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"byteLength\":48}", "\"byteLength\":48,\"byteStride\":8}", TEXRES_ERROR_INVALID_DATA);
    /* broken data URIs: the quad's data starts with 0.0f = "AAAA" */
    EXPECT_FAIL_REP(base, "base64,AAAA", "base64,AA*A", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "base64,AAAA", "base64,AAA", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "base64,AAAA", "base64,AA=A", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, ";base64,", ",", TEXRES_ERROR_UNSUPPORTED);
    EXPECT_FAIL_REP(base, "application/octet-stream", "text/plain", TEXRES_ERROR_UNSUPPORTED);
    /* buffer files */
    gb *b = gb_new();
    gb_quad(b, NULL);
    char *j = gb_json(b, "missing.bin", QUAD_BODY);
    EXPECT_FAIL_JSON(j, TEXRES_ERROR_IO);
    free(j);
    j = gb_json(b, "bad%zzname.bin", QUAD_BODY);
    EXPECT_FAIL_JSON(j, TEXRES_ERROR_INVALID_DATA);
    free(j);
    j = gb_json(b, "http://example.com/x.bin", QUAD_BODY);
    EXPECT_FAIL_JSON(j, TEXRES_ERROR_UNSUPPORTED);
    free(j);
    write_bytes("short.bin", b->bin, 50);
    j = gb_json(b, "short.bin", QUAD_BODY);
    EXPECT_FAIL_JSON(j, TEXRES_ERROR_INVALID_DATA);
    free(j);
    free(b);
    /* an index past the vertex count; a NaN position */
    b = gb_new();
    const uint16_t idx[6] = {0, 1, 2, 0, 2, 4};
    gb_quad(b, idx);
    j = gb_json(b, NULL, QUAD_BODY);
    EXPECT_FAIL_JSON(j, TEXRES_ERROR_INVALID_DATA);
    free(j);
    uint32_t nan = 0x7fc00000u;
    memcpy(b->bin + 4, &nan, 4);
    j = gb_json(b, NULL, QUAD_BODY);
    EXPECT_FAIL_JSON(j, TEXRES_ERROR_INVALID_DATA);
    free(j);
    free(b);
    free(base);
    dir_close();
}

static void bad_images(void)
{
    dir_open();
    char *base = quad_json();
    write_png("tex.png", 100000, 100000);
    EXPECT_FAIL_JSON(base, TEXRES_ERROR_LIMIT);
    write_png("tex.png", 0, 0);
    EXPECT_FAIL_JSON(base, TEXRES_ERROR_INVALID_DATA);
    const uint8_t jpeg[] = {0xff, 0xd8, 0xff, 0xe0, 0x00, 0x10, 0x4a, 0x46}; /* ends inside APP0 */
    write_bytes("tex.jpg", jpeg, sizeof jpeg);
    EXPECT_FAIL_REP(base, "tex.png", "tex.jpg", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "tex.png", "missing.png", TEXRES_ERROR_IO);
    EXPECT_FAIL_REP(base, "{\"uri\":\"tex.png\"}", "{\"name\":\"nothing\"}", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "{\"uri\":\"tex.png\"}", "{\"uri\":\"data:image/png;base64,iVBO\"}",
                    TEXRES_ERROR_INVALID_DATA);
    free(base);
    dir_close();
}

static void bad_nodes(void)
{
    dir_open();
    char *base = quad_json();
    static const char *nodes = "\"nodes\":[{\"mesh\":0,\"name\":\"quad\"}]";
    EXPECT_FAIL_REP(base, nodes, "\"nodes\":[{\"mesh\":0,\"children\":[1]},{\"children\":[0]}]",
                    TEXRES_ERROR_INVALID_DATA); /* 0 -> 1 -> 0 */
    EXPECT_FAIL_REP(base, nodes, "\"nodes\":[{\"mesh\":0,\"children\":[0]}]", TEXRES_ERROR_INVALID_DATA); /* self */
    EXPECT_FAIL_REP(base, nodes,
                    "\"nodes\":[{\"mesh\":0,\"children\":[1]},{\"children\":[2]},{\"children\":[1]}]",
                    TEXRES_ERROR_INVALID_DATA); /* cycle hanging below a root */
    EXPECT_FAIL_REP(base, nodes, "\"nodes\":[{\"children\":[2]},{\"children\":[2]},{\"mesh\":0}]",
                    TEXRES_ERROR_INVALID_DATA); /* two parents */
    EXPECT_FAIL_REP(base, nodes, "\"nodes\":[{\"children\":[1,1]},{\"mesh\":0}]", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, nodes, "\"nodes\":[{\"mesh\":0,\"children\":[7]}]", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, nodes, "\"nodes\":[{\"mesh\":0,\"children\":[-1]}]", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, nodes, "\"nodes\":[{\"mesh\":0,\"children\":0}]", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, nodes, "\"nodes\":[{\"mesh\":0,\"children\":[0.5]}]", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, nodes, "\"nodes\":[{\"mesh\":0,\"translation\":[1,2]}]", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, nodes, "\"nodes\":[{\"mesh\":0,\"translation\":[1e999,0,0]}]", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, nodes, "\"nodes\":[{\"mesh\":0,\"rotation\":[0,0,0,0]}]", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, nodes, "\"nodes\":[{\"mesh\":0,\"scale\":[1,\"2\",1]}]", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, nodes, "\"nodes\":[{\"mesh\":0,\"matrix\":[1,0,0,0,0,1,0,0,0,0,1,0,0,0,0]}]",
                    TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, nodes, "\"nodes\":[{\"mesh\":0,\"matrix\":[1e30,0,0,0,0,1e30,0,0,0,0,1,0,0,0,0,1],"
                                 "\"children\":[1]},{\"mesh\":0,\"scale\":[1e30,1e30,1]}]",
                    TEXRES_ERROR_INVALID_DATA); /* the world transform overflows */
    EXPECT_FAIL_REP(base, nodes, "\"nodes\":[{\"mesh\":\"0\"}]", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, nodes, "\"nodes\":[{\"mesh\":3}]", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, nodes, "\"nodes\":[{\"mesh\":0,\"camera\":0}]", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, nodes, "\"nodes\":[{\"mesh\":0,\"skin\":0}]", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, nodes, "\"nodes\":[7]", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"scenes\":[{\"nodes\":[0]}]", "\"scenes\":[{\"nodes\":[5]}]", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"scenes\":[{\"nodes\":[0]}]", "\"scenes\":[{\"nodes\":[0,0]}]", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"scene\":0", "\"scene\":4", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"scene\":0", "\"scene\":null", TEXRES_ERROR_INVALID_DATA);
    char *j = replaced(base, nodes, "\"nodes\":[{\"children\":[1]},{\"mesh\":0}]");
    EXPECT_FAIL_REP(j, "\"scenes\":[{\"nodes\":[0]}]", "\"scenes\":[{\"nodes\":[1]}]",
                    TEXRES_ERROR_INVALID_DATA); /* a scene root that has a parent */
    free(j);
    /* cameras */
    static const char *cam_node = "\"nodes\":[{\"mesh\":0,\"name\":\"quad\",\"camera\":0}]";
    j = replaced(base, nodes, cam_node);
    EXPECT_FAIL_REP(j, "\"samplers\"", "\"cameras\":[{\"type\":\"perspective\"}],\"samplers\"",
                    TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(j, "\"samplers\"", "\"cameras\":[{\"type\":\"fisheye\"}],\"samplers\"", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(j, "\"samplers\"",
                    "\"cameras\":[{\"type\":\"perspective\",\"perspective\":{\"yfov\":0}}],\"samplers\"",
                    TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(j, "\"samplers\"",
                    "\"cameras\":[{\"type\":\"perspective\",\"perspective\":{\"yfov\":1e300}}],\"samplers\"",
                    TEXRES_ERROR_INVALID_DATA);
    free(j);
    free(base);
    dir_close();
}

static void bad_meshes(void)
{
    dir_open();
    char *base = quad_json();
    EXPECT_FAIL_REP(base, "\"material\":0}", "\"material\":5}", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"material\":0}", "\"material\":-1}", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"POSITION\":0", "\"POSITION\":9", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"POSITION\":0", "\"POSITION\":1", TEXRES_ERROR_INVALID_DATA); /* a VEC2 */
    EXPECT_FAIL_REP(base, "\"TEXCOORD_0\":1", "\"TEXCOORD_0\":0", TEXRES_ERROR_INVALID_DATA); /* a VEC3 */
    EXPECT_FAIL_REP(base, "\"TEXCOORD_0\":1", "\"TEXCOORD_0\":1,\"NORMAL\":2", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"TEXCOORD_0\":1", "\"TEXCOORD_0\":1,\"COLOR_0\":\"x\"", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"indices\":2", "\"indices\":0", TEXRES_ERROR_INVALID_DATA); /* float indices */
    EXPECT_FAIL_REP(base, "\"indices\":2", "\"indices\":2,\"mode\":9", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"indices\":2", "\"indices\":2,\"mode\":\"4\"", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"primitives\":[{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":1},\"indices\":2,"
                          "\"material\":0}]",
                    "\"primitives\":[]", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":1},", "{", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"primitives\":[{", "\"primitives\":[7,{", TEXRES_ERROR_INVALID_DATA);
    /* degenerate counts: 4 triangle-list indices, a 2-vertex strip */
    EXPECT_FAIL_REP(base, "\"count\":6", "\"count\":4", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"count\":6", "\"count\":2", TEXRES_ERROR_INVALID_DATA);
    /* accessors */
    EXPECT_FAIL_REP(base, "\"count\":4,\"type\":\"VEC3\"", "\"count\":\"4\",\"type\":\"VEC3\"",
                    TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"count\":4,\"type\":\"VEC3\"", "\"count\":0,\"type\":\"VEC3\"", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"componentType\":5126,\"count\":4,\"type\":\"VEC3\"",
                    "\"componentType\":5126.5,\"count\":4,\"type\":\"VEC3\"", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"componentType\":5126,\"count\":4,\"type\":\"VEC3\"",
                    "\"componentType\":5124,\"count\":4,\"type\":\"VEC3\"", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"type\":\"VEC3\"", "\"type\":\"VEC5\"", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"type\":\"VEC3\"", "\"type\":\"VEC3\",\"normalized\":true", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "{\"bufferView\":0,", "{\"bufferView\":9,", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "{\"bufferView\":0,", "{\"bufferView\":null,", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "{\"buffer\":0,", "{\"buffer\":1,", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"byteLength\":48}", "\"byteLength\":-48}", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"accessors\":[", "\"accessors\":7,\"x\":[", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"meshes\":[", "\"meshes\":[3,", TEXRES_ERROR_INVALID_DATA);
    /* a huge zero-filled accessor (no bufferView) is refused before allocating */
    EXPECT_FAIL_REP(base, "{\"bufferView\":0,\"byteOffset\":0,\"componentType\":5126,\"count\":4,",
                    "{\"componentType\":5126,\"count\":4000000000,", TEXRES_ERROR_LIMIT);
    free(base);
    dir_close();
}

static void bad_materials(void)
{
    dir_open();
    char *base = quad_json();
    EXPECT_FAIL_REP(base, "\"baseColorTexture\":{\"index\":0}", "\"baseColorTexture\":{\"index\":3}",
                    TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"baseColorTexture\":{\"index\":0}", "\"baseColorTexture\":{}", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"baseColorTexture\":{\"index\":0}", "\"baseColorTexture\":[0]", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"baseColorTexture\":{\"index\":0}", "\"baseColorTexture\":{\"index\":0,\"texCoord\":5}",
                    TEXRES_ERROR_UNSUPPORTED);
    EXPECT_FAIL_REP(base, "\"baseColorTexture\":{\"index\":0}",
                    "\"baseColorTexture\":{\"index\":0,\"extensions\":{\"KHR_texture_transform\":{\"texCoord\":4}}}",
                    TEXRES_ERROR_UNSUPPORTED);
    EXPECT_FAIL_REP(base, "\"baseColorTexture\":{\"index\":0}",
                    "\"baseColorTexture\":{\"index\":0,\"extensions\":{\"KHR_texture_transform\":{\"scale\":[1]}}}",
                    TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"baseColorTexture\":{\"index\":0}",
                    "\"baseColorTexture\":{\"index\":0,\"extensions\":{\"KHR_texture_transform\":{\"rotation\":1e999}}}",
                    TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"name\":\"mat\"", "\"name\":\"mat\",\"occlusionTexture\":{\"index\":0,\"strength\":1.5}",
                    TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"name\":\"mat\"", "\"name\":\"mat\",\"normalTexture\":{\"index\":0,\"scale\":\"x\"}",
                    TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"name\":\"mat\"", "\"name\":5", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"name\":\"mat\"", "\"alphaMode\":\"FOO\"", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"name\":\"mat\"", "\"doubleSided\":\"yes\"", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"name\":\"mat\"", "\"alphaCutoff\":-1", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"pbrMetallicRoughness\":{", "\"pbrMetallicRoughness\":{\"baseColorFactor\":[1,1,1],",
                    TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"pbrMetallicRoughness\":{", "\"pbrMetallicRoughness\":{\"metallicFactor\":7,",
                    TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"name\":\"mat\"", "\"extensions\":{\"KHR_materials_ior\":{\"ior\":\"glass\"}}",
                    TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"name\":\"mat\"", "\"extensions\":[]", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"source\":0,", "\"source\":4,", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"sampler\":0", "\"sampler\":2", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"samplers\":[{}]", "\"samplers\":{}", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"images\":[{\"uri\":\"tex.png\"}]", "\"images\":[{\"uri\":7}]", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"textures\":[", "\"textures\":[[],", TEXRES_ERROR_INVALID_DATA);
    free(base);
    dir_close();
}

/* Random byte changes of a GLB and a .gltf: every result is OK or an error
 * naming the file; the sanitizer build checks the reads and frees. */
static void mutations(void)
{
    dir_open();
    write_png("tex.png", 64, 64);
    gb *b = gb_new();
    gb_quad(b, NULL);
    char *j = gb_json(b, "", QUAD_BODY);
    size_t n;
    uint8_t *glb = make_glb(j, b->bin, b->n, &n);
    char *text = gb_json(b, NULL, QUAD_BODY);
    size_t tn = strlen(text);
    uint8_t *d = malloc(n > tn ? n : tn);
    uint32_t state = 2024;
    int ok = 0, failed = 0;
    static const char glyphs[] = "0123456789-.e[]{}\",:9";
    for (int it = 0; it < 1500; it++) {
        bool use_glb = it % 2 == 0;
        size_t size = use_glb ? n : tn;
        memcpy(d, use_glb ? glb : (const uint8_t *)text, size);
        int flips = 1 + it % 3;
        for (int k = 0; k < flips; k++) {
            state = state * 1664525u + 1013904223u;
            size_t at = (state >> 8) % size;
            state = state * 1664525u + 1013904223u;
            d[at] = use_glb ? (uint8_t)(state >> 24) : (uint8_t)glyphs[(state >> 24) % (sizeof glyphs - 1)];
        }
        const char *name = use_glb ? "m.glb" : "m.gltf";
        write_bytes(name, d, size);
        const char *p = in_dir(name);
        texres_context *ctx = make_ctx();
        texres_scene *s = NULL;
        texres_result r = texres_scene_load(ctx, p, NULL, &s);
        if (r == TEXRES_OK) {
            ok++;
        } else {
            failed++;
            if (strncmp(texres_context_error(ctx), p, strlen(p)) != 0) {
                fprintf(stderr, "unnamed error: %s\n", texres_context_error(ctx));
                test_failures++;
            }
        }
        texres_scene_release(s);
        texres_context_release(ctx);
    }
    fprintf(stderr, "mutations: %d loaded, %d rejected\n", ok, failed);
    free(d);
    free(text);
    free(glb);
    free(j);
    free(b);
    dir_close();
}

/* KHR_materials_pbrSpecularGlossiness: its diffuse and specular-glossiness
 * textures are uses with colour kinds (the Asset Generator's models). */
static void specular_glossiness(void)
{
    texres_context *ctx = make_ctx_logged();
    char p[1024];
    snprintf(p, sizeof p, "%s/conformance/asset-generator/Positive/Material_SpecularGlossiness/"
             "Material_SpecularGlossiness_04.gltf", test_shared_dir());
    texres_scene *s = load_ok(ctx, p, NULL);
    REQUIRE(s != NULL);
    bool spec = false;
    for (size_t m = 0; m < s->material_count; m++)
        for (int k = 0; k < s->materials[m].desc.slot_count; k++)
            spec |= s->materials[m].desc.slots[k].kind == TEXRES_KIND_SPECULAR_COLOR &&
                    s->materials[m].desc.slots[k].texture == 1;
    CHECK(spec);
    texres_scene_release(s);
    texres_context_release(ctx);
}

/* A scene of points and lines only: each warned about, then one clear
 * error (INVALID_DATA, so the CLI exits 1), not an empty scene. */
static void no_triangles(void)
{
    dir_open();
    char *base = quad_json();
    EXPECT_FAIL_REP(base, "\"indices\":2", "\"indices\":2,\"mode\":1", TEXRES_ERROR_INVALID_DATA);
    EXPECT_FAIL_REP(base, "\"indices\":2", "\"mode\":0", TEXRES_ERROR_INVALID_DATA);
    free(base);
    dir_close();
}

/* The span tokenizer under the bake's faithful round trip: spans, member
 * lookups, object rewrites that keep other members byte for byte, edits
 * spliced in order, malformed text refused. */
static void json_spans(void)
{
    texres_context *ctx = NULL;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    const char *t = "{ \"a\" : [1.0000000000000002, -0e5, \"x\\\"y\"],\n \"b\":{\"k\":true,\"n\":null}, \"c\":3 }";
    texres__jtext jt;
    REQUIRE(texres__jtext_parse(ctx, t, strlen(t), "t", &jt) == TEXRES_OK);
    int a = texres__jtext_member(&jt, 0, "a"), b = texres__jtext_member(&jt, 0, "b");
    REQUIRE(a > 0 && b > 0);
    CHECK_EQ_INT(jt.nodes[a].count, 3);
    int e0 = texres__jtext_at(&jt, a, 0), e2 = texres__jtext_at(&jt, a, 2);
    CHECK(strncmp(t + jt.nodes[e0].start, "1.0000000000000002", jt.nodes[e0].end - jt.nodes[e0].start) == 0);
    CHECK(jt.nodes[e2].type == TEXRES__J_STRING && jt.nodes[e2].end - jt.nodes[e2].start == 6);
    CHECK(texres__jtext_member(&jt, 0, "zz") < 0 && texres__jtext_at(&jt, a, 3) < 0);
    /* rewrite b: k removed, n replaced, m added */
    texres__jset set[3] = {{"k", NULL}, {"n", "7"}, {"m", "\"q\""}};
    char *nb = texres__jtext_object_with(ctx, &jt, b, set, 3);
    REQUIRE(nb);
    CHECK(strcmp(nb, "{\"n\":7,\"m\":\"q\"}") == 0);
    texres__jedits ed = {0};
    CHECK(texres__jedits_add(ctx, &ed, jt.nodes[b].start, jt.nodes[b].end, nb) == TEXRES_OK);
    int c = texres__jtext_member(&jt, 0, "c");
    CHECK(texres__jedits_add(ctx, &ed, jt.nodes[c].start, jt.nodes[c].end, "4") == TEXRES_OK);
    char *out = NULL;
    size_t n = 0;
    REQUIRE(texres__jedits_apply(ctx, &ed, t, strlen(t), &out, &n) == TEXRES_OK);
    CHECK(strcmp(out, "{ \"a\" : [1.0000000000000002, -0e5, \"x\\\"y\"],\n \"b\":{\"n\":7,\"m\":\"q\"}, \"c\":4 }") == 0);
    texres__free(ctx, out);
    /* overlapping edits are refused */
    CHECK(texres__jedits_add(ctx, &ed, jt.nodes[b].start + 1, jt.nodes[b].start + 2, "") == TEXRES_OK);
    CHECK(texres__jedits_apply(ctx, &ed, t, strlen(t), &out, &n) != TEXRES_OK);
    texres__jedits_free(ctx, &ed);
    texres__free(ctx, nb);
    texres__jtext_free(ctx, &jt);
    char *q = texres__json_quote(ctx, "a\"b\\c\n");
    CHECK(q && strcmp(q, "\"a\\\"b\\\\c\\u000a\"") == 0);
    texres__free(ctx, q);
    static const char *const bad[] = {"", "{", "{\"a\":}", "[1,]", "{\"a\" 1}", "01", "1.", "-", "\"\\x\"", "\"a",
                                      "tru", "[1] 2", "{\"a\":1,}", "\"\x01\""};
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        CHECK(texres__jtext_parse(ctx, bad[i], strlen(bad[i]), "bad", &jt) == TEXRES_ERROR_INVALID_DATA);
        CHECK(jt.nodes == NULL);
    }
    char deep[600];
    memset(deep, '[', 300);
    memset(deep + 300, ']', 300);
    CHECK(texres__jtext_parse(ctx, deep, 600, "deep", &jt) == TEXRES_ERROR_INVALID_DATA);
    texres_context_release(ctx);
}

/* ------------------------------------------------------------------ texres_scene_load_memory */

/* The two scenes are the same: counts, bounds, transforms, cameras, every
 * texture's description, and the estimate of one view (default sizing, so
 * the memory scene's pixels are decoded too) texture by texture. */
static void check_same_scene(texres_scene *a, texres_scene *b)
{
    texres_scene_stats sa, sb;
    texres_scene_get_stats(a, &sa);
    texres_scene_get_stats(b, &sb);
    CHECK_EQ_INT(sb.meshes, sa.meshes);
    CHECK_EQ_INT(sb.instances, sa.instances);
    CHECK_EQ_INT(sb.materials, sa.materials);
    CHECK_EQ_INT(sb.textures, sa.textures);
    CHECK_EQ_INT(sb.cameras, sa.cameras);
    CHECK(sa.textures >= 1 && sa.triangles >= 12); /* the models compared have both */
    CHECK(sb.triangles == sa.triangles);
    CHECK(memcmp(sa.bounds_min, sb.bounds_min, sizeof sa.bounds_min) == 0);
    CHECK(memcmp(sa.bounds_max, sb.bounds_max, sizeof sa.bounds_max) == 0);
    for (int i = 0; i < sa.instances && i < sb.instances; i++) {
        int ma, mb;
        float ta[16], tb[16];
        REQUIRE(texres_scene_get_instance(a, i, &ma, ta) == TEXRES_OK);
        REQUIRE(texres_scene_get_instance(b, i, &mb, tb) == TEXRES_OK);
        CHECK(ma == mb && memcmp(ta, tb, sizeof ta) == 0);
    }
    for (int i = 0; i < sa.textures && i < sb.textures; i++) {
        texres_texture_desc da, db;
        REQUIRE(texres_scene_get_texture(a, i, &da) == TEXRES_OK);
        REQUIRE(texres_scene_get_texture(b, i, &db) == TEXRES_OK);
        CHECK(da.source == db.source && da.width == db.width && da.height == db.height);
        CHECK(da.channels == db.channels && da.bytes_per_channel == db.bytes_per_channel);
        CHECK(da.name && db.name && strcmp(da.name, db.name) == 0);
    }
    texres_view view = {.width = 320, .height = 240, .kind = TEXRES_VIEW_FRAME};
    texres_estimate *ea = NULL, *eb = NULL;
    REQUIRE(texres_estimate_run(a, &view, 1, NULL, &ea) == TEXRES_OK);
    REQUIRE(texres_estimate_run(b, &view, 1, NULL, &eb) == TEXRES_OK);
    REQUIRE(texres_estimate_texture_count(ea) == texres_estimate_texture_count(eb));
    int seen = 0;
    for (int i = 0; i < texres_estimate_texture_count(ea); i++) {
        texres_texture_result ra, rb;
        REQUIRE(texres_estimate_get(ea, i, &ra) == TEXRES_OK);
        REQUIRE(texres_estimate_get(eb, i, &rb) == TEXRES_OK);
        CHECK(ra.seen == rb.seen && ra.density[0] == rb.density[0] && ra.density[1] == rb.density[1]);
        CHECK_EQ_INT(rb.chosen[0], ra.chosen[0]);
        CHECK_EQ_INT(rb.chosen[1], ra.chosen[1]);
        seen += ra.seen && ra.chosen[0] > 0;
    }
    CHECK(seen >= 1);
    texres_estimate_release(ea);
    texres_estimate_release(eb);
}

/* A resolver over a folder: reads DIR/uri, counts the calls and releases,
 * remembers the last URI; fail_on makes that URI fail. */
typedef struct folder_resolver {
    const char *dir, *fail_on;
    int reads, releases;
    char last[256];
} folder_resolver;

static texres_result folder_read(void *user, const char *uri, const uint8_t **out, size_t *out_size)
{
    folder_resolver *fr = user;
    fr->reads++;
    snprintf(fr->last, sizeof fr->last, "%s", uri);
    if (fr->fail_on && strcmp(uri, fr->fail_on) == 0)
        return TEXRES_ERROR_IO;
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", fr->dir, uri);
    uint8_t *d = test_read_file(path, out_size);
    if (!d)
        return TEXRES_ERROR_IO;
    *out = d;
    return TEXRES_OK;
}

static void folder_release(void *user, const char *uri, const uint8_t *data, size_t size)
{
    (void)uri, (void)size;
    ((folder_resolver *)user)->releases++;
    free((void *)data);
}

static void memory_glb(void)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/conformance/samples/BoxTextured/glTF-Binary/BoxTextured.glb", test_shared_dir());
    size_t n;
    uint8_t *bytes = test_read_file(path, &n);
    REQUIRE(bytes);
    texres_context *ctx;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    texres_scene *from_path = NULL, *from_memory = NULL;
    REQUIRE(texres_scene_load(ctx, path, NULL, &from_path) == TEXRES_OK);
    REQUIRE(texres_scene_load_memory(ctx, bytes, n, "box.glb", NULL, NULL, &from_memory) == TEXRES_OK);
    CHECK(texres_scene_path(from_memory) == NULL);
    check_same_scene(from_path, from_memory);
    texres_scene_release(from_memory);
    /* a truncated GLB fails naming the document, as from a file */
    texres_scene *bad = NULL;
    CHECK(texres_scene_load_memory(ctx, bytes, 40, "box.glb", NULL, NULL, &bad) == TEXRES_ERROR_INVALID_DATA);
    CHECK(bad == NULL && strncmp(texres_context_error(ctx), "box.glb: ", 9) == 0);
    CHECK(texres_scene_load_memory(ctx, NULL, 10, "x", NULL, NULL, &bad) == TEXRES_ERROR_INVALID_ARGUMENT);
    texres_scene_release(from_path);
    texres_context_release(ctx);
    free(bytes);
}

static void memory_resolver(void)
{
    /* external .bin and .png, names with spaces (percent-encoded URIs) */
    static const char *const models[][2] = {{"BoxTextured", "BoxTextured.gltf"},
                                            {"Box With Spaces", "Box With Spaces.gltf"}};
    texres_context *ctx;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    for (int m = 0; m < 2; m++) {
        char dir[1024], path[1200];
        snprintf(dir, sizeof dir, "%s/conformance/samples/%s/glTF", test_shared_dir(), models[m][0]);
        snprintf(path, sizeof path, "%s/%s", dir, models[m][1]);
        size_t n;
        uint8_t *json = test_read_file(path, &n);
        REQUIRE(json);
        texres_scene *from_path = NULL, *from_memory = NULL;
        REQUIRE(texres_scene_load(ctx, path, NULL, &from_path) == TEXRES_OK);
        folder_resolver fr = {.dir = dir};
        texres_resolver res = {.read = folder_read, .release = folder_release, .user = &fr};
        REQUIRE(texres_scene_load_memory(ctx, json, n, models[m][1], &res, NULL, &from_memory) == TEXRES_OK);
        texres_scene_stats st;
        texres_scene_get_stats(from_path, &st);
        CHECK(fr.reads >= 1 + st.textures); /* the buffer and every image */
        CHECK_EQ_INT(fr.releases, fr.reads);
        check_same_scene(from_path, from_memory);
        texres_scene_release(from_memory);
        from_memory = NULL;

        /* no resolver: refused, naming the URI */
        CHECK(texres_scene_load_memory(ctx, json, n, "doc", NULL, NULL, &from_memory) == TEXRES_ERROR_UNSUPPORTED);
        CHECK(from_memory == NULL && strncmp(texres_context_error(ctx), "doc: ", 5) == 0);
        CHECK(strstr(texres_context_error(ctx), "no resolver") != NULL);
        /* a resolver that fails on the last URI it was asked for: its code, the URI named */
        folder_resolver bad = {.dir = dir};
        char last[256];
        snprintf(last, sizeof last, "%s", fr.last);
        bad.fail_on = last;
        res.user = &bad;
        CHECK(texres_scene_load_memory(ctx, json, n, "doc", &res, NULL, &from_memory) == TEXRES_ERROR_IO);
        CHECK(from_memory == NULL && strstr(texres_context_error(ctx), last) != NULL);
        CHECK_EQ_INT(bad.releases, bad.reads - 1);
        texres_scene_release(from_path);
        free(json);
    }
    texres_context_release(ctx);
}

TEST_MAIN(TEST_CASE(shared_damaged_helmet), TEST_CASE(shared_flight_helmet), TEST_CASE(shared_glass_broken_window),
          TEST_CASE(shared_glass_hurricane), TEST_CASE(shared_glass_vase_flowers), TEST_CASE(shared_sheen_chair),
          TEST_CASE(shared_stained_glass_lamp), TEST_CASE(shared_toy_car), TEST_CASE(sheen_chair_slots),
          TEST_CASE(toy_car_cameras_slots), TEST_CASE(quad_data_uri), TEST_CASE(quad_glb),
          TEST_CASE(glb_embedded_images), TEST_CASE(strip_and_fan), TEST_CASE(interleaved_stride), TEST_CASE(shared_vertices),
          TEST_CASE(quantized_uvs), TEST_CASE(hierarchy_trs), TEST_CASE(hierarchy_matrix), TEST_CASE(hierarchy_deep),
          TEST_CASE(texture_transform), TEST_CASE(material_factors), TEST_CASE(texture_sources),
          TEST_CASE(points_lines_skipped), TEST_CASE(sparse_accessor), TEST_CASE(scene_choice), TEST_CASE(cameras),
          TEST_CASE(bad_json_text), TEST_CASE(bad_glb), TEST_CASE(bad_buffers), TEST_CASE(bad_images),
          TEST_CASE(bad_nodes), TEST_CASE(bad_meshes), TEST_CASE(bad_materials), TEST_CASE(mutations),
          TEST_CASE(no_triangles), TEST_CASE(json_spans),
          TEST_CASE(specular_glossiness), TEST_CASE(memory_glb), TEST_CASE(memory_resolver))
