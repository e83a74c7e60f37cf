/* texres bake as a user meets it (the built CLI) and texres_bake through the
 * library: outputs pass the Khronos glTF validator (node + npm
 * gltf-validator; a missing validator fails the test, it never skips),
 * written image sizes equal report.json's chosen sizes, kept images are
 * byte-for-byte copies, inputs are unchanged (hashes before and after),
 * failures (corrupt image, full disk) leave no output folder, URIs that
 * climb out of the scene folder are written inside the output, GLB in ->
 * GLB out, shared images written once, and the Toksvig fold. */
#include "harness.h"

#include "image/decode.h"
#include "image/resize.h"
#include "texres/texres.h"

#include <cjson/cJSON.h>
#if TEXRES_TEST_WITH_WEBP
#include <webp/encode.h>
#endif
#include <dirent.h>
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

/* Paths here live in fixed buffers far larger than the temporary folder
 * names they hold; GCC cannot see that. */
#if defined(__GNUC__) && !defined(__clang__) /* clang has no such warning */
#pragma GCC diagnostic ignored "-Wformat-truncation"
#endif

static char tmpdir[256];

static void remove_tmp(void)
{
    char cmd[512];
    snprintf(cmd, sizeof cmd, "chmod -R u+w '%s' 2>/dev/null; rm -rf '%s'", tmpdir, tmpdir);
    if (system(cmd) != 0)
        fprintf(stderr, "could not remove %s\n", tmpdir);
}

static const char *tmp(void)
{
    if (!tmpdir[0]) {
        snprintf(tmpdir, sizeof tmpdir, "/tmp/texres-bake-XXXXXX");
        if (!mkdtemp(tmpdir))
            abort();
        atexit(remove_tmp);
    }
    return tmpdir;
}

static bool exists(const char *p)
{
    struct stat s;
    return lstat(p, &s) == 0;
}

static int sh(const char *cmd)
{
    int st = system(cmd);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* Runs the CLI with args (through sh, so args may hold redirections). */
static int run_cli(const char *args)
{
    char cmd[8192];
    snprintf(cmd, sizeof cmd, "CI=true '%s' %s", TEXRES_CLI, args);
    return sh(cmd);
}


/* FNV-1a over every regular file under dir (names and contents, sorted by
 * name), so any change to the folder changes it. */
static uint64_t hash_tree(const char *dir)
{
    char cmd[1024], list[512];
    snprintf(list, sizeof list, "%s/hash-list.txt", tmp());
    snprintf(cmd, sizeof cmd, "cd '%s' && find . -type f | LC_ALL=C sort > '%s'", dir, list);
    if (sh(cmd) != 0)
        return 0;
    size_t n;
    char *names = (char *)test_read_file(list, &n);
    uint64_t h = 1469598103934665603ull;
    for (char *line = strtok(names, "\n"); line; line = strtok(NULL, "\n")) {
        char path[2048];
        snprintf(path, sizeof path, "%s/%s", dir, line);
        size_t m = 0;
        uint8_t *d = test_read_file(path, &m);
        for (const char *p = line; *p; p++)
            h = (h ^ (uint8_t)*p) * 1099511628211ull;
        for (size_t i = 0; d && i < m; i++)
            h = (h ^ d[i]) * 1099511628211ull;
        free(d);
    }
    free(names);
    return h;
}

static const char *validator_dir(void)
{
    const char *e = getenv("TEXRES_GLTF_VALIDATOR");
    return e && *e ? e : TEXRES_SOURCE_DIR "/build-tools/node_modules/gltf-validator";
}

/* 0 errors from the Khronos validator; fails loudly when it cannot run. */
static int validate(const char *file)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "node '%s/tests/gltf_validate.js' '%s' '%s'", TEXRES_SOURCE_DIR, validator_dir(), file);
    int rc = sh(cmd);
    if (rc == 2 || rc == 127 || rc < 0)
        fprintf(stderr, "the glTF validator could not run (node + npm gltf-validator; `make deps` installs it)\n");
    return rc;
}

static cJSON *read_json(const char *path)
{
    size_t n;
    char *d = (char *)test_read_file(path, &n);
    cJSON *j = d ? cJSON_ParseWithLength(d, n) : NULL;
    free(d);
    return j;
}

/* The JSON chunk of a GLB, checking the container on the way. */
static cJSON *read_glb_json(const char *path, size_t *bin_len)
{
    size_t n;
    uint8_t *d = test_read_file(path, &n);
    if (!d || n < 28)
        return free(d), NULL;
#define LE32(p) ((uint32_t)(p)[0] | (uint32_t)(p)[1] << 8 | (uint32_t)(p)[2] << 16 | (uint32_t)(p)[3] << 24)
    CHECK_EQ_INT(LE32(d), 0x46546C67u);
    CHECK_EQ_INT(LE32(d + 8), n);
    uint32_t jl = LE32(d + 12);
    CHECK_EQ_INT(jl % 4, 0);
    cJSON *j = cJSON_ParseWithLength((const char *)d + 20, jl);
    *bin_len = 0;
    if (20 + (size_t)jl + 8 <= n) {
        *bin_len = LE32(d + 20 + jl);
        CHECK_EQ_INT(*bin_len % 4, 0);
        CHECK_EQ_INT(20 + (size_t)jl + 8 + *bin_len, n);
    }
    free(d);
    return j;
}

/* Every image of the baked glTF at OUT/NAME has the report's chosen size. */
static void check_sizes_match_report(const char *out, const char *name)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/%s", out, name);
    cJSON *g = read_json(p);
    snprintf(p, sizeof p, "%s/report.json", out);
    cJSON *rep = read_json(p);
    REQUIRE(g && rep);
    cJSON *images = cJSON_GetObjectItem(g, "images"), *t;
    int checked = 0;
    cJSON_ArrayForEach(t, cJSON_GetObjectItem(rep, "textures"))
    {
        int id = cJSON_GetObjectItem(t, "id")->valueint;
        cJSON *chosen = cJSON_GetObjectItem(t, "chosen");
        cJSON *img = cJSON_GetArrayItem(images, id);
        REQUIRE(img);
        const char *uri = cJSON_GetStringValue(cJSON_GetObjectItem(img, "uri"));
        REQUIRE(uri);
        CHECK(strchr(uri, '/') == NULL && uri[0] != '.');
        char ip[1024];
        snprintf(ip, sizeof ip, "%s/", out);
        for (const char *c = uri; *c; c++) { /* percent-decoded */
            unsigned v;
            size_t l = strlen(ip);
            if (c[0] == '%' && sscanf(c + 1, "%2x", &v) == 1)
                ip[l] = (char)v, c += 2;
            else
                ip[l] = *c;
            ip[l + 1] = 0;
        }
        size_t n;
        uint8_t *d = test_read_file(ip, &n);
        REQUIRE(d);
        texres_context *ctx;
        texres_context_create(NULL, &ctx);
        texres__image_info info;
        REQUIRE(texres__image_probe(ctx, d, n, uri, &info) == TEXRES_OK);
        CHECK_EQ_INT(info.width, cJSON_GetArrayItem(chosen, 0)->valueint);
        CHECK_EQ_INT(info.height, cJSON_GetArrayItem(chosen, 1)->valueint);
        texres_context_release(ctx);
        free(d);
        checked++;
    }
    CHECK(checked > 0);
    cJSON_Delete(g);
    cJSON_Delete(rep);
}

/* Kept images are the input's bytes. */
static int count_byte_copies(const char *scene_dir, const char *out, const char *name)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/%s", out, name);
    cJSON *g = read_json(p);
    snprintf(p, sizeof p, "%s/report.json", out);
    cJSON *rep = read_json(p);
    int copies = 0;
    cJSON *t;
    cJSON_ArrayForEach(t, cJSON_GetObjectItem(rep, "textures"))
    {
        cJSON *o = cJSON_GetObjectItem(t, "original"), *c = cJSON_GetObjectItem(t, "chosen");
        const char *src_uri = cJSON_GetStringValue(cJSON_GetObjectItem(t, "uri"));
        if (!cJSON_IsArray(o) || !src_uri || cJSON_GetArrayItem(o, 0)->valueint != cJSON_GetArrayItem(c, 0)->valueint ||
            cJSON_GetArrayItem(o, 1)->valueint != cJSON_GetArrayItem(c, 1)->valueint)
            continue;
        int id = cJSON_GetObjectItem(t, "id")->valueint;
        const char *uri = cJSON_GetStringValue(cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(g, "images"), id), "uri"));
        char a[1024], b[1024];
        snprintf(a, sizeof a, "%s/%s", scene_dir, src_uri);
        snprintf(b, sizeof b, "%s/%s", out, uri);
        size_t na, nb;
        uint8_t *da = test_read_file(a, &na), *db = test_read_file(b, &nb);
        CHECK(da && db && na == nb && memcmp(da, db, na) == 0);
        free(da);
        free(db);
        copies++;
    }
    cJSON_Delete(g);
    cJSON_Delete(rep);
    return copies;
}

/* Bakes a shared scene through the CLI and checks everything checkable. */
static void bake_shared(const char *scene, const char *file, const char *view)
{
    char dir[1024], out[1024], args[4096];
    snprintf(dir, sizeof dir, "%s/scenes/%s/glTF", test_shared_dir(), scene);
    snprintf(out, sizeof out, "%s/out-%s", tmp(), scene);
    uint64_t before = hash_tree(dir);
    snprintf(args, sizeof args, "bake '%s/%s' -o '%s' %s --quiet", dir, file, out, view);
    REQUIRE(run_cli(args) == 0);
    CHECK(hash_tree(dir) == before);
    char p[1200];
    snprintf(p, sizeof p, "%s/%s", out, file);
    CHECK(validate(p) == 0);
    check_sizes_match_report(out, file);
    fprintf(stderr, "%s: %d images copied byte for byte\n", scene, count_byte_copies(dir, out, file));
    snprintf(p, sizeof p, "%s.tmp.*", out);
    char cmd[1400];
    snprintf(cmd, sizeof cmd, "ls -d %s >/dev/null 2>&1", p);
    CHECK(sh(cmd) != 0); /* no temporary left */
}

static void shared_scenes_validate(void)
{
    bake_shared("DamagedHelmet", "DamagedHelmet.gltf", "--width 640 --height 360");
    bake_shared("FlightHelmet512", "FlightHelmet.gltf", "--width 800 --height 600");
    bake_shared("ToyCar", "ToyCar.gltf", "--width 960 --height 540 --camera 2");
    bake_shared("GlassVaseFlowers", "GlassVaseFlowers.gltf", "--width 480 --height 270");
    bake_shared("SheenChair", "SheenChair.gltf", "--width 640 --height 480 --fold-normal-variance");
}

static void stained_glass_lamp(void)
{
    bake_shared("StainedGlassLamp", "StainedGlassLamp.gltf", "");
}

/* ------------------------------------------------------------------ made scenes */

/* A 1x1 quad in z=0 facing +z with UV [0,1]^2, and a camera at z=2 looking
 * at it: at a render of S x S pixels it covers about 0.7 S pixels, so a
 * 256^2 texture shrinks for small S. */
static void quad_geometry(uint8_t out[92])
{
    float pos[12] = {-0.5f, -0.5f, 0, 0.5f, -0.5f, 0, 0.5f, 0.5f, 0, -0.5f, 0.5f, 0};
    float uv[8] = {0, 1, 1, 1, 1, 0, 0, 0};
    uint16_t idx[6] = {0, 1, 2, 0, 2, 3};
    memcpy(out, pos, 48);
    memcpy(out + 48, uv, 32);
    memcpy(out + 80, idx, 12);
}

typedef struct made_image {
    const char *uri;  /* NULL: in a bufferView (GLB) */
    int bump;         /* 0: smooth colour; 1: a bumpy normal map; 2: constant roughness;
                         3: procedural (extras.texres noise, reference 256^2, uri a preview never written) */
} made_image;

static bool make_png(const char *path, int kind, int size, uint8_t **out, size_t *out_n)
{
    texres_context *ctx;
    texres_context_create(NULL, &ctx);
    uint8_t *px = malloc((size_t)size * size * 3);
    for (int y = 0; y < size; y++)
        for (int x = 0; x < size; x++) {
            uint8_t *p = px + ((size_t)y * size + x) * 3;
            if (kind == 1) { /* normals tilted 0.5 rad in alternating directions: averaging loses length */
                double a = ((x ^ y) & 1) ? 0.5 : -0.5;
                p[0] = (uint8_t)lrint((sin(a) * 0.5 + 0.5) * 255), p[1] = 128, p[2] = (uint8_t)lrint((cos(a) * 0.5 + 0.5) * 255);
            } else if (kind == 2) {
                p[0] = 255, p[1] = 51, p[2] = 0; /* occlusion 1, roughness 0.2, metal 0 */
            } else {
                p[0] = (uint8_t)(x * 255 / size), p[1] = (uint8_t)(y * 255 / size), p[2] = 90;
            }
        }
    texres_image img = {.width = size, .height = size, .channels = 3, .pixels = px};
    bool ok = texres_image_save_png(ctx, path, &img) == TEXRES_OK;
    free(px);
    texres_context_release(ctx);
    if (ok && out)
        *out = test_read_file(path, out_n);
    return ok;
}

/* Writes DIR/NAME (.gltf with quad.bin, or .glb) with one material using
 * images[0] as baseColor, images[1] (if any) as normal, images[2] (if any)
 * as metallicRoughness, and one more material that reuses images[0]. */
static bool make_scene(const char *dir, const char *name, const made_image *imgs, int n_img, bool glb)
{
    char p[1024];
    uint8_t geo[92];
    quad_geometry(geo);
    uint8_t *bin = malloc(1 << 22);
    size_t bin_n = 92;
    memcpy(bin, geo, 92);
    cJSON *root = cJSON_CreateObject();
    cJSON *asset = cJSON_AddObjectToObject(root, "asset");
    cJSON_AddStringToObject(asset, "version", "2.0");
    cJSON_AddStringToObject(asset, "generator", "texres test_bake");
    cJSON *extras = cJSON_AddObjectToObject(root, "extras");
    cJSON_AddStringToObject(extras, "kept", "as it was");
    cJSON *views = cJSON_AddArrayToObject(root, "bufferViews");
    static const int vo[3] = {0, 48, 80}, vl[3] = {48, 32, 12};
    for (int i = 0; i < 3; i++) {
        cJSON *v = cJSON_CreateObject();
        cJSON_AddNumberToObject(v, "buffer", 0);
        cJSON_AddNumberToObject(v, "byteOffset", vo[i]);
        cJSON_AddNumberToObject(v, "byteLength", vl[i]);
        cJSON_AddNumberToObject(v, "target", i < 2 ? 34962 : 34963);
        cJSON_AddItemToArray(views, v);
    }
    cJSON *images = cJSON_AddArrayToObject(root, "images");
    for (int i = 0; i < n_img; i++) {
        cJSON *im = cJSON_CreateObject();
        uint8_t *png = NULL;
        size_t png_n = 0;
        if (imgs[i].bump == 3) {
            cJSON_AddStringToObject(im, "uri", imgs[i].uri);
            cJSON *tx = cJSON_AddObjectToObject(cJSON_AddObjectToObject(im, "extras"), "texres");
            cJSON_AddStringToObject(tx, "procedural", "noise");
            int size[2] = {256, 256};
            cJSON_AddItemToObject(tx, "size", cJSON_CreateIntArray(size, 2));
        } else if (imgs[i].uri) {
            char dec[1024];
            /* the test URIs use %20 for spaces only */
            size_t o = 0;
            for (const char *s = imgs[i].uri; *s && o < sizeof dec - 1; s++) {
                if (!strncmp(s, "%20", 3)) {
                    dec[o++] = ' ';
                    s += 2;
                } else {
                    dec[o++] = *s;
                }
            }
            dec[o] = 0;
            if (dec[0] == '/')
                snprintf(p, sizeof p, "%s", dec);
            else
                snprintf(p, sizeof p, "%s/%s", dir, dec);
            char mk[1200];
            snprintf(mk, sizeof mk, "mkdir -p \"$(dirname '%s')\"", p);
            if (sh(mk) != 0 || !make_png(p, imgs[i].bump, 256, NULL, NULL))
                return false;
            cJSON_AddStringToObject(im, "uri", imgs[i].uri);
        } else {
            snprintf(p, sizeof p, "%s/tmp-%d.png", tmp(), i);
            if (!make_png(p, imgs[i].bump, 256, &png, &png_n))
                return false;
            bin_n = (bin_n + 3) & ~(size_t)3;
            memcpy(bin + bin_n, png, png_n);
            cJSON *v = cJSON_CreateObject();
            cJSON_AddNumberToObject(v, "buffer", 0);
            cJSON_AddNumberToObject(v, "byteOffset", (double)bin_n);
            cJSON_AddNumberToObject(v, "byteLength", (double)png_n);
            cJSON_AddItemToArray(views, v);
            cJSON_AddNumberToObject(im, "bufferView", cJSON_GetArraySize(views) - 1);
            cJSON_AddStringToObject(im, "mimeType", "image/png");
            bin_n += png_n;
            free(png);
        }
        cJSON_AddItemToArray(images, im);
    }
    bin_n = (bin_n + 3) & ~(size_t)3;
    cJSON *buffers = cJSON_AddArrayToObject(root, "buffers");
    cJSON *b0 = cJSON_CreateObject();
    cJSON_AddNumberToObject(b0, "byteLength", (double)bin_n);
    if (!glb)
        cJSON_AddStringToObject(b0, "uri", "quad.bin");
    cJSON_AddItemToArray(buffers, b0);
    cJSON *samplers = cJSON_AddArrayToObject(root, "samplers");
    cJSON *smp = cJSON_CreateObject();
    cJSON_AddNumberToObject(smp, "magFilter", 9729);
    cJSON_AddItemToArray(samplers, smp);
    cJSON *textures = cJSON_AddArrayToObject(root, "textures");
    for (int i = 0; i < n_img; i++) {
        cJSON *t = cJSON_CreateObject();
        cJSON_AddNumberToObject(t, "source", i);
        cJSON_AddNumberToObject(t, "sampler", 0);
        cJSON_AddItemToArray(textures, t);
    }
    cJSON *mats = cJSON_AddArrayToObject(root, "materials");
    for (int m = 0; m < 2; m++) {
        cJSON *mat = cJSON_CreateObject();
        cJSON *pbr = cJSON_AddObjectToObject(mat, "pbrMetallicRoughness");
        cJSON *bc = cJSON_AddObjectToObject(pbr, "baseColorTexture");
        cJSON_AddNumberToObject(bc, "index", 0);
        if (m == 0 && n_img > 2) {
            cJSON *mr = cJSON_AddObjectToObject(pbr, "metallicRoughnessTexture");
            cJSON_AddNumberToObject(mr, "index", 2);
        }
        if (m == 0 && n_img > 1) {
            cJSON *nt = cJSON_AddObjectToObject(mat, "normalTexture");
            cJSON_AddNumberToObject(nt, "index", 1);
        }
        cJSON_AddStringToObject(mat, "name", m ? "reuses image 0" : "main");
        cJSON_AddItemToArray(mats, mat);
    }
    cJSON *meshes = cJSON_AddArrayToObject(root, "meshes");
    for (int m = 0; m < 2; m++) {
        cJSON *mesh = cJSON_CreateObject(), *prims = cJSON_AddArrayToObject(mesh, "primitives");
        cJSON *prim = cJSON_CreateObject(), *attr = cJSON_AddObjectToObject(prim, "attributes");
        cJSON_AddNumberToObject(attr, "POSITION", 0);
        cJSON_AddNumberToObject(attr, "TEXCOORD_0", 1);
        cJSON_AddNumberToObject(prim, "indices", 2);
        cJSON_AddNumberToObject(prim, "material", m);
        cJSON_AddItemToArray(prims, prim);
        cJSON_AddItemToArray(meshes, mesh);
    }
    cJSON *accs = cJSON_AddArrayToObject(root, "accessors");
    static const char *types[3] = {"VEC3", "VEC2", "SCALAR"};
    for (int i = 0; i < 3; i++) {
        cJSON *a = cJSON_CreateObject();
        cJSON_AddNumberToObject(a, "bufferView", i);
        cJSON_AddNumberToObject(a, "componentType", i < 2 ? 5126 : 5123);
        cJSON_AddNumberToObject(a, "count", i < 2 ? 4 : 6);
        cJSON_AddStringToObject(a, "type", types[i]);
        if (i == 0) {
            double mn[3] = {-0.5, -0.5, 0}, mx[3] = {0.5, 0.5, 0};
            cJSON_AddItemToObject(a, "min", cJSON_CreateDoubleArray(mn, 3));
            cJSON_AddItemToObject(a, "max", cJSON_CreateDoubleArray(mx, 3));
        }
        cJSON_AddItemToArray(accs, a);
    }
    cJSON *nodes = cJSON_AddArrayToObject(root, "nodes");
    cJSON *n0 = cJSON_CreateObject();
    cJSON_AddNumberToObject(n0, "mesh", 0);
    cJSON_AddItemToArray(nodes, n0);
    cJSON *n1 = cJSON_CreateObject();
    cJSON_AddNumberToObject(n1, "mesh", 1);
    double t1[3] = {0, 0, -3}; /* behind the first quad: the second material is unseen */
    cJSON_AddItemToObject(n1, "translation", cJSON_CreateDoubleArray(t1, 3));
    cJSON_AddItemToArray(nodes, n1);
    cJSON *n2 = cJSON_CreateObject();
    cJSON_AddNumberToObject(n2, "camera", 0);
    double t2[3] = {0, 0, 2};
    cJSON_AddItemToObject(n2, "translation", cJSON_CreateDoubleArray(t2, 3));
    cJSON_AddItemToArray(nodes, n2);
    cJSON *cams = cJSON_AddArrayToObject(root, "cameras");
    cJSON *cam = cJSON_CreateObject(), *persp = cJSON_AddObjectToObject(cam, "perspective");
    cJSON_AddStringToObject(cam, "type", "perspective");
    cJSON_AddNumberToObject(persp, "yfov", 0.7);
    cJSON_AddNumberToObject(persp, "znear", 0.01);
    cJSON_AddItemToArray(cams, cam);
    cJSON *scenes = cJSON_AddArrayToObject(root, "scenes");
    cJSON *sc = cJSON_CreateObject();
    int roots[3] = {0, 1, 2};
    cJSON_AddItemToObject(sc, "nodes", cJSON_CreateIntArray(roots, 3));
    cJSON_AddItemToArray(scenes, sc);
    cJSON_AddNumberToObject(root, "scene", 0);
    char *json = cJSON_PrintUnformatted(root);
    cJSON_Delete(root);
    bool ok;
    snprintf(p, sizeof p, "%s/%s", dir, name);
    if (glb) {
        size_t jn = strlen(json), jp = (jn + 3) & ~(size_t)3, total = 12 + 8 + jp + 8 + bin_n;
        uint8_t *g = calloc(1, total);
        uint32_t h[5] = {0x46546C67u, 2, (uint32_t)total, (uint32_t)jp, 0x4E4F534Au};
        memcpy(g, h, 20);
        memcpy(g + 20, json, jn);
        memset(g + 20 + jn, ' ', jp - jn);
        uint32_t bh[2] = {(uint32_t)bin_n, 0x004E4942u};
        memcpy(g + 20 + jp, bh, 8);
        memcpy(g + 28 + jp, bin, bin_n);
        ok = test_write_file(p, g, total);
        free(g);
    } else {
        char bp[1024];
        snprintf(bp, sizeof bp, "%s/quad.bin", dir);
        ok = test_write_file(p, json, strlen(json)) && test_write_file(bp, bin, bin_n);
    }
    free(json);
    free(bin);
    return ok;
}

static void glb_in_glb_out(void)
{
    char dir[512], out[600], args[2048], p[700];
    snprintf(dir, sizeof dir, "%s/glbscene", tmp());
    mkdir(dir, 0777);
    made_image imgs[3] = {{NULL, 0}, {NULL, 1}, {"outside%20dir/rough.png", 2}};
    REQUIRE(make_scene(dir, "quad.glb", imgs, 3, true));
    snprintf(p, sizeof p, "%s/quad.glb", dir);
    CHECK(validate(p) == 0);
    uint64_t before = hash_tree(dir);
    snprintf(out, sizeof out, "%s/glb-out", tmp());
    snprintf(args, sizeof args, "bake '%s/quad.glb' -o '%s' --width 64 --height 64 --quiet", dir, out);
    REQUIRE(run_cli(args) == 0);
    CHECK(hash_tree(dir) == before);
    snprintf(p, sizeof p, "%s/quad.glb", out);
    CHECK(validate(p) == 0);
    size_t bin_len = 0;
    cJSON *g = read_glb_json(p, &bin_len);
    REQUIRE(g);
    CHECK(bin_len > 0);
    /* the BIN chunk is the buffer padded to 4 bytes (glTF 2.0, 4.4.3.3) */
    CHECK_EQ_INT(
        (cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(g, "buffers"), 0), "byteLength")->valueint + 3) & ~3,
        bin_len);
    cJSON *im;
    int k = 0;
    cJSON_ArrayForEach(im, cJSON_GetObjectItem(g, "images"))
    {
        if (k++ < 2) { /* images in the BIN chunk stay there */
            CHECK(cJSON_GetObjectItem(im, "uri") == NULL);
            CHECK(cJSON_IsNumber(cJSON_GetObjectItem(im, "bufferView")));
        } else { /* the one outside stays a file, under its own name */
            CHECK(!strcmp(cJSON_GetStringValue(cJSON_GetObjectItem(im, "uri")), "rough.png"));
        }
    }
    cJSON *extras = cJSON_GetObjectItem(g, "extras");
    CHECK(extras && !strcmp(cJSON_GetStringValue(cJSON_GetObjectItem(extras, "kept")), "as it was"));
    cJSON_Delete(g);
    /* the baked GLB loads, with the chosen sizes */
    texres_context *ctx;
    texres_context_create(NULL, &ctx);
    texres_scene *sc = NULL;
    REQUIRE(texres_scene_load(ctx, p, NULL, &sc) == TEXRES_OK);
    snprintf(p, sizeof p, "%s/report.json", out);
    cJSON *rep = read_json(p);
    REQUIRE(rep);
    cJSON *t;
    int i = 0, shrunk = 0;
    cJSON_ArrayForEach(t, cJSON_GetObjectItem(rep, "textures"))
    {
        texres_texture_desc d;
        REQUIRE(texres_scene_get_texture(sc, i++, &d) == TEXRES_OK);
        cJSON *c = cJSON_GetObjectItem(t, "chosen");
        CHECK_EQ_INT(d.width, cJSON_GetArrayItem(c, 0)->valueint);
        CHECK_EQ_INT(d.height, cJSON_GetArrayItem(c, 1)->valueint);
        shrunk += d.width < 256;
    }
    CHECK(shrunk >= 2);
    cJSON_Delete(rep);
    texres_scene_release(sc);
    texres_context_release(ctx);
}

static void uris_stay_inside(void)
{
    char dir[512], out[600], args[2048], p[1024];
    snprintf(dir, sizeof dir, "%s/evil/scene", tmp());
    REQUIRE(sh("true") == 0);
    snprintf(p, sizeof p, "mkdir -p '%s'", dir);
    REQUIRE(sh(p) == 0);
    char abs_uri[600];
    snprintf(abs_uri, sizeof abs_uri, "%s/evil/abs%%20olute.png", tmp());
    made_image imgs[3] = {{"../up%20one/..colour.png", 0}, {"sub/../../.hidden.png", 1}, {abs_uri, 2}};
    REQUIRE(make_scene(dir, "evil.gltf", imgs, 3, false));
    snprintf(p, sizeof p, "%s/evil", tmp());
    uint64_t before = hash_tree(p);
    snprintf(out, sizeof out, "%s/evil-out", tmp());
    snprintf(args, sizeof args, "bake '%s/evil.gltf' -o '%s' --width 64 --height 64 --quiet", dir, out);
    REQUIRE(run_cli(args) == 0);
    /* nothing changed where the URIs point (the scene folder and above it) */
    CHECK(hash_tree(p) == before);
    /* every file is a plain file right inside OUTDIR, and the uris name them */
    DIR *d = opendir(out);
    REQUIRE(d);
    struct dirent *e;
    int files = 0;
    while ((e = readdir(d))) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
            continue;
        char fp[1200];
        snprintf(fp, sizeof fp, "%s/%s", out, e->d_name);
        struct stat st;
        CHECK(lstat(fp, &st) == 0 && S_ISREG(st.st_mode));
        CHECK(e->d_name[0] != '.');
        files++;
    }
    closedir(d);
    CHECK_EQ_INT(files, 6); /* evil.gltf, quad.bin, report.json, 3 images */
    snprintf(p, sizeof p, "%s/evil.gltf", out);
    CHECK(validate(p) == 0);
    check_sizes_match_report(out, "evil.gltf");
}

static void failures_leave_nothing(void)
{
    char dir[512], out[600], args[2048], p[1024], cmd[2048];
    snprintf(dir, sizeof dir, "%s/fail", tmp());
    mkdir(dir, 0777);
    made_image imgs[2] = {{"colour.png", 0}, {"normal.png", 1}};
    REQUIRE(make_scene(dir, "quad.gltf", imgs, 2, false));
    snprintf(out, sizeof out, "%s/fail-out", tmp());
    /* a full disk: files may not grow past 512 bytes (ulimit -f; SIGXFSZ ignored, so writes fail with EFBIG) */
    snprintf(args, sizeof args, "sh -c \"trap '' XFSZ; ulimit -f 1; exec '%s' bake '%s/quad.gltf' -o '%s' --quiet\" 2>/dev/null",
             TEXRES_CLI, dir, out);
    CHECK(sh(args) == 1);
    CHECK(!exists(out));
    snprintf(cmd, sizeof cmd, "ls -d '%s'.* >/dev/null 2>&1", out);
    CHECK(sh(cmd) != 0);
    /* a read-only parent (only meaningful when not root: root writes anyway) */
    if (geteuid() != 0) {
        char ro[700];
        snprintf(ro, sizeof ro, "%s/ro", tmp());
        mkdir(ro, 0555);
        snprintf(args, sizeof args, "bake '%s/quad.gltf' -o '%s/out' --quiet 2>/dev/null", dir, ro);
        CHECK(run_cli(args) == 1);
        snprintf(p, sizeof p, "%s/out", ro);
        CHECK(!exists(p));
    }
    /* an image whose header is fine but whose data is not: found while decoding */
    snprintf(p, sizeof p, "%s/colour.png", dir);
    size_t n;
    uint8_t *d = test_read_file(p, &n);
    REQUIRE(d && n > 200);
    REQUIRE(test_write_file(p, d, 120)); /* the header survives, the pixels do not */
    free(d);
    snprintf(args, sizeof args, "bake '%s/quad.gltf' -o '%s' --width 64 --height 64 --quiet 2>'%s/err.txt'", dir, out,
             tmp());
    CHECK(run_cli(args) == 1);
    CHECK(!exists(out));
    CHECK(sh(cmd) != 0);
    snprintf(p, sizeof p, "%s/err.txt", tmp());
    char *err = (char *)test_read_file(p, &n);
    CHECK(err && strncmp(err, "texres: ", 8) == 0 && strstr(err, "colour.png"));
    free(err);
}

static void out_dir_rules(void)
{
    char dir[512], out[600], args[2048], p[1024];
    snprintf(dir, sizeof dir, "%s/rules", tmp());
    mkdir(dir, 0777);
    made_image imgs[1] = {{"c.png", 0}};
    REQUIRE(make_scene(dir, "q.gltf", imgs, 1, false));
    snprintf(out, sizeof out, "%s/rules-out", tmp());
    mkdir(out, 0777);
    snprintf(p, sizeof p, "%s/keep.txt", out);
    REQUIRE(test_write_file(p, "mine", 4));
    snprintf(args, sizeof args, "bake '%s/q.gltf' -o '%s' --quiet 2>/dev/null", dir, out);
    CHECK(run_cli(args) == 1); /* not empty: refused before any work, as an I/O condition (exit 1) */
    CHECK(exists(p));
    snprintf(args, sizeof args, "bake '%s/q.gltf' -o '%s' --force --quiet", dir, out);
    CHECK(run_cli(args) == 0);
    CHECK(!exists(p));
    snprintf(p, sizeof p, "%s/q.gltf", out);
    CHECK(exists(p));
    /* an empty folder is fine */
    snprintf(out, sizeof out, "%s/rules-empty", tmp());
    mkdir(out, 0777);
    snprintf(args, sizeof args, "bake '%s/q.gltf' -o '%s' --quiet", dir, out);
    CHECK(run_cli(args) == 0);
    snprintf(p, sizeof p, "%s/report.json", out);
    CHECK(exists(p));
}

static void shared_image_written_once(void)
{
    char dir[512], out[600], p[1024], cmd[1024];
    /* through the library: same image used by two materials -> one file */
    snprintf(dir, sizeof dir, "%s/dupe2", tmp());
    mkdir(dir, 0777);
    made_image one[1] = {{"only.png", 0}};
    REQUIRE(make_scene(dir, "o.gltf", one, 1, false)); /* both materials use image 0 */
    texres_context *ctx;
    texres_context_create(NULL, &ctx);
    texres_scene *sc;
    snprintf(p, sizeof p, "%s/o.gltf", dir);
    REQUIRE(texres_scene_load(ctx, p, NULL, &sc) == TEXRES_OK);
    texres_view v = {.width = 64, .height = 64};
    texres_estimate *est;
    REQUIRE(texres_estimate_run(sc, &v, 1, NULL, &est) == TEXRES_OK);
    snprintf(out, sizeof out, "%s/dupe2-out", tmp());
    texres_bake_options bo = {.out_dir = out};
    texres_bake_stats st;
    REQUIRE(texres_bake(est, &bo, &st) == TEXRES_OK);
    CHECK_EQ_INT(st.images_resized + st.images_copied, 1);
    snprintf(cmd, sizeof cmd, "test $(ls '%s' | grep -c png) -eq 1", out);
    CHECK(sh(cmd) == 0);
    texres_estimate_release(est);
    texres_scene_release(sc);
    texres_context_release(ctx);
}

static double mean_channel(const char *path, int c)
{
    texres_context *ctx;
    texres_context_create(NULL, &ctx);
    texres__pixels px = {0};
    double s = 0;
    if (texres__image_decode_file(ctx, path, &px) == TEXRES_OK) {
        size_t n = (size_t)px.width * px.height;
        for (size_t i = 0; i < n; i++)
            s += ((uint8_t *)px.data)[i * px.channels + c];
        s /= (double)n;
    }
    texres__pixels_free(ctx, &px);
    texres_context_release(ctx);
    return s;
}

static void fold_normal_variance(void)
{
    char dir[512], out[600], args[2048], p[1200];
    snprintf(dir, sizeof dir, "%s/fold", tmp());
    mkdir(dir, 0777);
    made_image imgs[3] = {{"c.png", 0}, {"n.png", 1}, {"mr.png", 2}};
    REQUIRE(make_scene(dir, "f.gltf", imgs, 3, false));
    /* the same scene with the normal map at scale 0.5 (s.gltf) */
    snprintf(p, sizeof p, "%s/f.gltf", dir);
    cJSON *sg = read_json(p);
    REQUIRE(sg);
    cJSON *nt = cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(sg, "materials"), 0), "normalTexture");
    REQUIRE(nt);
    cJSON_AddNumberToObject(nt, "scale", 0.5);
    char *text = cJSON_PrintUnformatted(sg);
    cJSON_Delete(sg);
    snprintf(p, sizeof p, "%s/s.gltf", dir);
    REQUIRE(text && test_write_file(p, text, strlen(text)));
    free(text);
    for (int fold = 0; fold < 3; fold++) {
        const char *name = fold == 2 ? "s.gltf" : "f.gltf";
        snprintf(out, sizeof out, "%s/fold-out-%d", tmp(), fold);
        /* the mipmap profile: the normal map must shrink at 64x64 for there to be a fold */
        snprintf(args, sizeof args, "bake '%s/%s' -o '%s' --width 64 --height 64 --renderer mipmap --quiet %s", dir,
                 name, out, fold ? "--fold-normal-variance" : "");
        REQUIRE(run_cli(args) == 0);
        snprintf(p, sizeof p, "%s/%s", out, name);
        CHECK(validate(p) == 0);
        cJSON *g = read_json(p);
        REQUIRE(g);
        const char *mr = cJSON_GetStringValue(
            cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(g, "images"), 2), "uri"));
        snprintf(p, sizeof p, "%s/%s", out, mr);
        double rough = mean_channel(p, 1) / 255.0;
        /* normals +-0.5 rad averaged: length cos(0.5) = 0.8776, s2 = 0.1395,
         * alpha'^2 = 0.2^4 + 0.279, roughness' = 0.728; at scale 0.5 the
         * variance a quarter: 0.523 */
        double var = 2 * (1 - cos(0.5)) / cos(0.5) * (fold == 2 ? 0.25 : 1);
        double expect = fold ? pow(pow(0.2, 4) + var, 0.25) : 0.2;
        CHECK_NEAR(rough, expect, 0.02);
        cJSON_Delete(g);
    }
}

static void procedural_synthesized(void)
{
    char dir[512], out[600], args[2048], p[1200];
    snprintf(dir, sizeof dir, "%s/proc", tmp());
    mkdir(dir, 0777);
    made_image imgs[1] = {{"noise-preview.png", 3}};
    REQUIRE(make_scene(dir, "p.gltf", imgs, 1, false));
    snprintf(out, sizeof out, "%s/proc-out", tmp());
    snprintf(args, sizeof args, "bake '%s/p.gltf' -o '%s' --width 64 --height 64 --quiet", dir, out);
    REQUIRE(run_cli(args) == 0);
    snprintf(p, sizeof p, "%s/p.gltf", out);
    CHECK(validate(p) == 0);
    check_sizes_match_report(out, "p.gltf");
    cJSON *g = read_json(p);
    REQUIRE(g);
    cJSON *im = cJSON_GetArrayItem(cJSON_GetObjectItem(g, "images"), 0);
    /* made now: its extras.texres goes (a reload must not synthesize it
     * again over the baked image); other extras would stay */
    cJSON *ex = cJSON_GetObjectItem(im, "extras");
    CHECK(!ex || !cJSON_GetObjectItem(ex, "texres"));
    snprintf(p, sizeof p, "%s/%s", out, cJSON_GetStringValue(cJSON_GetObjectItem(im, "uri")));
    double m = mean_channel(p, 0);
    CHECK(m > 20 && m < 235); /* noise, not a blank image */
    cJSON_Delete(g);
}

/* Every model under ../shared/conformance and ../shared/scenes: bakes (or is
 * refused as tests/gltf_roundtrip.js lists, negative models with one clear
 * line), and every bake validates with no new error, keeps the JSON outside
 * the image entries (numbers to the bit, key order), the accessor bytes,
 * embedded images embedded, file names and PNG colour chunks, and loads back
 * with the sizes the report gives. Two bakes at a time; under the
 * sanitizers every 7th model. */
static void conformance(void)
{
#if defined(__SANITIZE_ADDRESS__)
    const int stride = 7; /* every run costs seconds under the sanitizers: a spread of the models */
#else
    const int stride = 1;
#endif
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "sh '%s/tests/bake_conformance.sh' '%s' '%s' '%s' '%s/conformance' 2 %d",
             TEXRES_SOURCE_DIR, TEXRES_CLI, validator_dir(), test_shared_dir(), tmp(), stride);
    CHECK_EQ_INT(sh(cmd), 0);
}

/* A scene read through assimp (OBJ) is baked into a new .gltf
 * (texres_scene_save) beside its resized images: it validates, its images
 * have the sizes report.json gives, and it loads back with them. */
static void obj_bakes_to_gltf(void)
{
    SKIP_UNLESS(TEXRES_TEST_WITH_ASSIMP, "built without assimp (TEXRES_WITH_ASSIMP=OFF)");
    char args[2048], p[1024];
    snprintf(p, sizeof p, "%s/scenes/obj/DamagedHelmet/DamagedHelmet.obj", test_shared_dir());
    REQUIRE(exists(p));
    char out[600];
    snprintf(out, sizeof out, "%s/obj-out", tmp());
    snprintf(args, sizeof args, "bake '%s' -o '%s' --width 128 --height 128 --quiet", p, out);
    REQUIRE(run_cli(args) == 0);
    snprintf(p, sizeof p, "%s/DamagedHelmet.gltf", out);
    CHECK(validate(p) == 0);
    check_sizes_match_report(out, "DamagedHelmet.gltf");
    texres_context *ctx;
    texres_context_create(NULL, &ctx);
    texres_scene *sc = NULL;
    REQUIRE(texres_scene_load(ctx, p, NULL, &sc) == TEXRES_OK);
    texres_scene *obj = NULL;
    snprintf(p, sizeof p, "%s/scenes/obj/DamagedHelmet/DamagedHelmet.obj", test_shared_dir());
    REQUIRE(texres_scene_load(ctx, p, NULL, &obj) == TEXRES_OK);
    texres_scene_stats st, so;
    texres_scene_get_stats(sc, &st);
    texres_scene_get_stats(obj, &so);
    CHECK_EQ_INT(st.textures, 2);
    CHECK(st.triangles == so.triangles && st.triangles > 1000);
    CHECK_EQ_INT(st.meshes, so.meshes);
    for (int k = 0; k < 3; k++)
        CHECK(st.bounds_min[k] == so.bounds_min[k] && st.bounds_max[k] == so.bounds_max[k]);
    texres_scene_release(obj);
    texres_scene_release(sc);
    texres_context_release(ctx);
}

/* An image texres cannot decode (a KTX2 header here) is kept byte for
 * byte, and report.json says so: chosen = original, action "kept" with the
 * reason; no size is claimed that was not written. */
static void undecodable_kept(void)
{
    char dir[512], out[600], args[2048], p[800];
    snprintf(dir, sizeof dir, "%s/ktx2", tmp());
    mkdir(dir, 0777);
    made_image imgs[1] = {{"c.png", 0}};
    REQUIRE(make_scene(dir, "w.gltf", imgs, 1, false));
    /* a KTX2 header of a 256x256 image (texres reads its size, cannot
     * transcode it) under a .png name */
    uint8_t webp[32] = {0xAB, 'K', 'T', 'X', ' ', '2', '0', 0xBB, '\r', '\n', 0x1A, '\n', 0, 0, 0, 0,
                        1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0};
    snprintf(p, sizeof p, "%s/c.png", dir);
    FILE *f = fopen(p, "wb");
    REQUIRE(f);
    CHECK(fwrite(webp, 1, sizeof webp, f) == sizeof webp);
    fclose(f);
    snprintf(out, sizeof out, "%s/ktx2-out", tmp()); /* its own: the WebP case bakes into webp-out */
    snprintf(args, sizeof args, "bake '%s/w.gltf' -o '%s' --width 64 --height 64 --quiet 2>/dev/null", dir, out);
    REQUIRE(run_cli(args) == 0);
    snprintf(p, sizeof p, "%s/report.json", out);
    cJSON *rep = read_json(p);
    REQUIRE(rep);
    cJSON *t = cJSON_GetArrayItem(cJSON_GetObjectItem(rep, "textures"), 0);
    REQUIRE(t);
    cJSON *chosen = cJSON_GetObjectItem(t, "chosen"), *orig = cJSON_GetObjectItem(t, "original");
    CHECK_EQ_INT(cJSON_GetArrayItem(chosen, 0)->valueint, 256);
    CHECK_EQ_INT(cJSON_GetArrayItem(chosen, 1)->valueint, cJSON_GetArrayItem(orig, 1)->valueint);
    CHECK(cJSON_GetObjectItem(t, "bytes_chosen")->valuedouble == cJSON_GetObjectItem(t, "bytes_original")->valuedouble);
    cJSON *bk = cJSON_GetObjectItem(t, "bake");
    CHECK(bk && !strcmp(cJSON_GetStringValue(cJSON_GetObjectItem(bk, "action")), "kept"));
    CHECK(strstr(cJSON_GetStringValue(cJSON_GetObjectItem(bk, "reason")), "KTX2") != NULL);
    CHECK(!strcmp(cJSON_GetStringValue(cJSON_GetObjectItem(bk, "file")), "c.png"));
    cJSON *mem = cJSON_GetObjectItem(rep, "memory");
    CHECK(cJSON_GetObjectItem(mem, "chosen_bytes")->valuedouble == cJSON_GetObjectItem(mem, "original_bytes")->valuedouble);
    cJSON_Delete(rep);
    snprintf(p, sizeof p, "%s/c.png", out);
    size_t n;
    uint8_t *d = test_read_file(p, &n);
    CHECK(d && n == sizeof webp && !memcmp(d, webp, n));
    free(d);
}

#if TEXRES_TEST_WITH_WEBP
/* A 256x256 picture as WebP, made with libwebp's simple encoder: kind 0
 * a colour gradient with an alpha ramp (lossless), kind 1 the bumpy normal
 * map of make_png (lossy, quality 90). */
static bool make_webp(const char *path, int kind)
{
    int s = 256, c = kind == 0 ? 4 : 3; /* 0: lossless colour with alpha, 1: lossy normal map, 2: lossy colour */
    uint8_t *px = malloc((size_t)s * s * 4), *enc = NULL;
    for (int y = 0; y < s; y++)
        for (int x = 0; x < s; x++) {
            uint8_t *p = px + ((size_t)y * s + x) * c;
            if (kind == 1) {
                double a = ((x ^ y) & 1) ? 0.5 : -0.5;
                p[0] = (uint8_t)lrint((sin(a) * 0.5 + 0.5) * 255), p[1] = 128, p[2] = (uint8_t)lrint((cos(a) * 0.5 + 0.5) * 255);
            } else {
                p[0] = (uint8_t)x, p[1] = (uint8_t)y, p[2] = 90;
                if (c == 4)
                    p[3] = (uint8_t)(255 - x / 2);
            }
        }
    size_t n = kind == 0 ? WebPEncodeLosslessRGBA(px, s, s, s * 4, &enc) : WebPEncodeRGB(px, s, s, s * 3, 90, &enc);
    bool ok = n > 0 && test_write_file(path, enc, n);
    WebPFree(enc);
    free(px);
    return ok;
}

/* EXT_texture_webp: a lossless colour map and a lossy normal map, both
 * WebP only (no fallback), are analyzed (no "cannot decode" warning),
 * resized to the chosen size and written as WebP under their names,
 * lossless still lossless, the lossy normal map lossless (a data map), and
 * the colour map made lossy is written lossy; the colour map's mean
 * (R, alpha) stays within 2 of the source's (a resize keeps the mean); the
 * bake validates. */
static void webp_resized(void)
{
    char dir[512], out[600], args[2048], p[800];
    snprintf(dir, sizeof dir, "%s/webp", tmp());
    mkdir(dir, 0777);
    made_image imgs[2] = {{"c.webp", 0}, {"n.webp", 1}};
    REQUIRE(make_scene(dir, "w.gltf", imgs, 2, false));
    snprintf(p, sizeof p, "%s/w.gltf", dir);
    cJSON *g = read_json(p);
    REQUIRE(g);
    cJSON *t;
    cJSON_ArrayForEach(t, cJSON_GetObjectItem(g, "textures"))
    {
        cJSON *src = cJSON_DetachItemFromObject(t, "source");
        cJSON_AddItemToObject(cJSON_AddObjectToObject(cJSON_AddObjectToObject(t, "extensions"), "EXT_texture_webp"),
                              "source", src);
    }
    const char *ext[1] = {"EXT_texture_webp"};
    cJSON_AddItemToObject(g, "extensionsUsed", cJSON_CreateStringArray(ext, 1));
    cJSON_AddItemToObject(g, "extensionsRequired", cJSON_CreateStringArray(ext, 1));
    char *js = cJSON_PrintUnformatted(g);
    cJSON_Delete(g);
    REQUIRE(test_write_file(p, js, strlen(js)));
    free(js);
    char cp[800], np[800];
    snprintf(cp, sizeof cp, "%s/c.webp", dir);
    snprintf(np, sizeof np, "%s/n.webp", dir);
    REQUIRE(make_webp(cp, 0) && make_webp(np, 1));
    snprintf(out, sizeof out, "%s/webp-out", tmp());
    /* the mipmap profile: both maps must shrink at 64x64 to be re-encoded */
    snprintf(args, sizeof args, "bake '%s/w.gltf' -o '%s' --width 64 --height 64 --renderer mipmap --quiet 2>'%s/webp.err'", dir, out,
             tmp());
    REQUIRE(run_cli(args) == 0);
    snprintf(p, sizeof p, "%s/webp.err", tmp());
    size_t n;
    char *err = (char *)test_read_file(p, &n);
    CHECK(err && !strstr(err, "decode") && !strstr(err, "WebP"));
    if (err && *err)
        fprintf(stderr, "bake said: %s", err);
    free(err);
    check_sizes_match_report(out, "w.gltf");
    snprintf(p, sizeof p, "%s/report.json", out);
    cJSON *rep = read_json(p);
    REQUIRE(rep);
    int resized = 0;
    cJSON_ArrayForEach(t, cJSON_GetObjectItem(rep, "textures"))
    {
        cJSON *bk = cJSON_GetObjectItem(t, "bake");
        REQUIRE(bk);
        resized += !strcmp(cJSON_GetStringValue(cJSON_GetObjectItem(bk, "action")), "resized");
        CHECK(cJSON_GetArrayItem(cJSON_GetObjectItem(t, "chosen"), 0)->valueint < 256);
    }
    CHECK_EQ_INT(resized, 2);
    cJSON_Delete(rep);
    texres_context *ctx;
    texres_context_create(NULL, &ctx);
    for (int k = 0; k < 2; k++) {
        snprintf(p, sizeof p, "%s/%s", out, k ? "n.webp" : "c.webp");
        size_t an, bn;
        uint8_t *a = test_read_file(k ? np : cp, &an), *b = test_read_file(p, &bn);
        REQUIRE(a && b);
        CHECK(texres__webp_is_lossless(b, bn)); /* c lossless as it was; n a normal map, written lossless */
        texres__pixels pa = {0}, pb = {0};
        REQUIRE(texres__image_decode(ctx, a, an, "in", &pa) == TEXRES_OK);
        REQUIRE(texres__image_decode(ctx, b, bn, "out", &pb) == TEXRES_OK);
        CHECK_EQ_INT(pb.channels, pa.channels);
        if (k == 0) {
            for (int c = 0; c < 4; c += 3) {
                double ma = 0, mb = 0;
                for (int i = 0; i < pa.width * pa.height; i++)
                    ma += ((uint8_t *)pa.data)[i * 4 + c];
                for (int i = 0; i < pb.width * pb.height; i++)
                    mb += ((uint8_t *)pb.data)[i * 4 + c];
                CHECK_NEAR(mb / (pb.width * pb.height), ma / (pa.width * pa.height), 2);
            }
        }
        texres__pixels_free(ctx, &pa);
        texres__pixels_free(ctx, &pb);
        free(a);
        free(b);
    }
    texres_context_release(ctx);
    snprintf(p, sizeof p, "%s/w.gltf", out);
    CHECK(validate(p) == 0);
    REQUIRE(make_webp(cp, 2));
    snprintf(out, sizeof out, "%s/webp-out-lossy", tmp());
    snprintf(args, sizeof args, "bake '%s/w.gltf' -o '%s' --width 64 --height 64 --renderer mipmap --quiet", dir, out);
    REQUIRE(run_cli(args) == 0);
    snprintf(p, sizeof p, "%s/c.webp", out);
    size_t cn;
    uint8_t *cb = test_read_file(p, &cn);
    REQUIRE(cb);
    CHECK(!texres__webp_is_lossless(cb, cn));
    free(cb);
}
#endif

/* The MSE of the JPEG file a bake wrote (at out/name) against the bake's
 * own resize of the source image (dir/name) to the written size, per
 * channel (RGB). */
static void written_jpeg_mse(texres_context *ctx, const char *dir, const char *out, const char *name,
                             texres__resize_kind kind, double mse[3])
{
    char p[1200];
    texres__pixels src = {0}, got = {0}, want = {0};
    snprintf(p, sizeof p, "%s/%s", dir, name);
    REQUIRE(texres__image_decode_file(ctx, p, &src) == TEXRES_OK);
    snprintf(p, sizeof p, "%s/%s", out, name);
    REQUIRE(texres__image_decode_file(ctx, p, &got) == TEXRES_OK);
    texres__resize_options ro = {.kind = kind};
    REQUIRE(texres__resize(ctx, &src, got.width, got.height, &ro, name, &want) == TEXRES_OK);
    REQUIRE(got.channels == 3 && want.channels == 3 && got.bytes_per_channel == 1);
    size_t n = (size_t)got.width * (size_t)got.height;
    for (int c = 0; c < 3; c++) {
        double s = 0;
        for (size_t i = 0; i < n; i++) {
            double d = (double)((uint8_t *)got.data)[i * 3 + c] - ((uint8_t *)want.data)[i * 3 + c];
            s += d * d;
        }
        mse[c] = s / (double)n;
    }
    texres__pixels_free(ctx, &src);
    texres__pixels_free(ctx, &got);
    texres__pixels_free(ctx, &want);
}

/* Maps that are not colour are written at JPEG quality 100 (perceptual
 * quantization put MSE 11 on DamagedHelmet's metallic channel at 724
 * squared, more than its resize loses: docs/bake.md), colour maps at 95;
 * --jpeg-data-quality sets the first. Measured against the bake's own
 * resize of each source at the written size (cap 256: every map is
 * resized). */
static void jpeg_data_quality(void)
{
    char dir[1024], out[2][1100], args[4096];
    snprintf(dir, sizeof dir, "%s/scenes/DamagedHelmet/glTF", test_shared_dir());
    const char *opt[2] = {"", "--jpeg-data-quality 95"};
    texres_context *ctx;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    double mr[2][3], albedo[3];
    for (int k = 0; k < 2; k++) {
        snprintf(out[k], sizeof out[k], "%s/jpegq-%d", tmp(), k);
        snprintf(args, sizeof args, "bake '%s/DamagedHelmet.gltf' -o '%s' --width 320 --height 180 --mode cap --cap 256 %s --quiet",
                 dir, out[k], opt[k]);
        REQUIRE(run_cli(args) == 0);
        written_jpeg_mse(ctx, dir, out[k], "Default_metalRoughness.jpg", TEXRES__RESIZE_DATA, mr[k]);
    }
    written_jpeg_mse(ctx, dir, out[0], "Default_albedo.jpg", TEXRES__RESIZE_COLOR, albedo);
    fprintf(stderr, "metallic-roughness G, B MSE: %.2f %.2f at 100, %.2f %.2f at 95; base colour RGB %.2f %.2f %.2f at 95\n",
            mr[0][1], mr[0][2], mr[1][1], mr[1][2], albedo[0], albedo[1], albedo[2]);
    for (int c = 1; c < 3; c++) {
        CHECK(mr[0][c] < 1.5);          /* libjpeg at 100, 4:4:4: about 0.3-0.8 */
        CHECK(mr[1][c] > 3 * mr[0][c]); /* and 95 costs far more */
    }
    CHECK(albedo[1] > 3 * mr[0][1]); /* colour stays at 95 */
    texres_context_release(ctx);
}

/* texres_scene_save on a scene built through the API: .gltf (with .bin)
 * and .glb both validate, and read back with the same meshes, triangles,
 * bounds, instance transform, camera, texture slots (UV set, transform,
 * extension kinds, a normal map's scale) and procedural recipe. */
static void scene_save_validates(void)
{
    char dir[512], p[700];
    snprintf(dir, sizeof dir, "%s/save", tmp());
    mkdir(dir, 0777);
    texres_context *ctx;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    texres_scene *sc = NULL;
    REQUIRE(texres_scene_create(ctx, &sc) == TEXRES_OK);
    uint8_t px[16 * 16 * 3];
    for (int i = 0; i < 16 * 16 * 3; i++)
        px[i] = (uint8_t)(i * 7);
    texres_image img = {.width = 16, .height = 16, .channels = 3, .pixels = px};
    snprintf(p, sizeof p, "%s/img/wall a.png", tmp());
    char cmd[800];
    snprintf(cmd, sizeof cmd, "mkdir -p '%s/img'", tmp());
    REQUIRE(sh(cmd) == 0);
    REQUIRE(texres_image_save_png(ctx, p, &img) == TEXRES_OK);
    int t0 = -1, t1 = -1;
    texres_texture_desc td = {.name = "wall", .uri = p, .width = 16, .height = 16};
    REQUIRE(texres_scene_add_texture(sc, &td, &t0) == TEXRES_OK);
    texres_param prm[1] = {{"scale", "6"}};
    texres_texture_desc pd = {.source = TEXRES_SOURCE_PROCEDURAL, .name = "noise", .width = 128, .height = 64,
                              .generator = "noise", .params = prm, .param_count = 1};
    REQUIRE(texres_scene_add_texture(sc, &pd, &t1) == TEXRES_OK);
    texres_material_desc md = {.name = "m", .base_color = {1, 0.5f, 0.25f, 1}, .metallic = 0, .roughness = 0.5f,
                               .emissive = {4, 2, 0}, .slot_count = 3};
    md.slots[0] = (texres_texture_slot){.texture = t0, .kind = TEXRES_KIND_BASE_COLOR, .uv_set = 1,
                                        .offset = {0.25f, 0}, .rotation = 0.5f, .scale = {2, 3}};
    md.slots[1] = (texres_texture_slot){.texture = t1, .kind = TEXRES_KIND_CLEARCOAT_ROUGHNESS};
    md.slots[2] = (texres_texture_slot){.texture = t1, .kind = TEXRES_KIND_NORMAL, .strength = 0.5f};
    int m = -1;
    REQUIRE(texres_scene_add_material(sc, &md, &m) == TEXRES_OK);
    const float pos[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}, nrm[12] = {0, 0, 2, 0, 0, 2, 0, 0, 2, 0, 0, 2};
    const float uv[8] = {0, 0, 1, 0, 1, 1, 0, 1};
    const uint32_t idx[6] = {0, 1, 2, 0, 2, 3};
    texres_mesh_desc mesh = {.name = "quad", .vertex_count = 4, .positions = pos, .normals = nrm,
                             .uvs = {NULL, uv}, .index_count = 6, .indices = idx, .material = m};
    int mi = -1;
    REQUIRE(texres_scene_add_mesh(sc, &mesh, &mi) == TEXRES_OK);
    const float xf[16] = {2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 1, 2, 3, 1};
    REQUIRE(texres_scene_add_instance(sc, mi, xf, NULL) == TEXRES_OK);
    texres_camera_desc cd = {.name = "cam", .position = {1, 2, 8}, .target = {1, 2, 0}, .yfov = 0.8f};
    REQUIRE(texres_scene_add_camera(sc, &cd, NULL) == TEXRES_OK);
    texres_camera_desc co = {.name = "ortho", .position = {0, 9, 0}, .target = {0, 0, 0}, .up = {0, 0, -1},
                             .xmag = 3, .ymag = 2};
    REQUIRE(texres_scene_add_camera(sc, &co, NULL) == TEXRES_OK);
    const char *files[2] = {"s.gltf", "s.glb"};
    for (int f = 0; f < 2; f++) {
        snprintf(p, sizeof p, "%s/%s", dir, files[f]);
        REQUIRE(texres_scene_save(sc, p, NULL) == TEXRES_OK);
        CHECK(validate(p) == 0);
        texres_scene *back = NULL;
        REQUIRE(texres_scene_load(ctx, p, NULL, &back) == TEXRES_OK);
        texres_scene_stats a, b;
        texres_scene_get_stats(sc, &a);
        texres_scene_get_stats(back, &b);
        CHECK_EQ_INT(b.meshes, 1);
        CHECK_EQ_INT(b.textures, 2);
        CHECK_EQ_INT(b.cameras, 2);
        CHECK(a.triangles == b.triangles);
        for (int k = 0; k < 3; k++)
            CHECK(fabsf(a.bounds_min[k] - b.bounds_min[k]) < 1e-6f && fabsf(a.bounds_max[k] - b.bounds_max[k]) < 1e-6f);
        texres_camera_desc cb;
        REQUIRE(texres_scene_get_camera(back, 0, &cb) == TEXRES_OK);
        CHECK(fabsf(cb.position[2] - 8) < 1e-5f && fabsf(cb.yfov - 0.8f) < 1e-6f && cb.ymag == 0);
        REQUIRE(texres_scene_get_camera(back, 1, &cb) == TEXRES_OK); /* orthographic, looking down -Y */
        CHECK(cb.xmag == 3 && cb.ymag == 2 && fabsf(cb.position[1] - 9) < 1e-5f && cb.target[1] < cb.position[1]);
        CHECK(fabsf(cb.up[2] + 1) < 1e-5f);
        texres_texture_desc tb;
        REQUIRE(texres_scene_get_texture(back, 1, &tb) == TEXRES_OK);
        CHECK(tb.source == TEXRES_SOURCE_PROCEDURAL && tb.generator && !strcmp(tb.generator, "noise"));
        CHECK(tb.width == 128 && tb.height == 64);
        REQUIRE(texres_scene_get_texture(back, 0, &tb) == TEXRES_OK);
        CHECK(tb.source == TEXRES_SOURCE_IMAGE && tb.width == 16);
        if (f == 0) { /* the normal map's scale written */
            cJSON *g = read_json(p);
            REQUIRE(g);
            const cJSON *nt = cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(g, "materials"), 0),
                                                  "normalTexture");
            CHECK(nt && cJSON_GetNumberValue(cJSON_GetObjectItem(nt, "scale")) == 0.5);
            cJSON_Delete(g);
        }
        texres_scene_release(back);
    }
    texres_scene_release(sc);
    texres_context_release(ctx);
}

#if TEXRES_TEST_WITH_WEBP
#define WEBP_CASES TEST_CASE(webp_resized),
#else
#define WEBP_CASES
#endif

TEST_MAIN(WEBP_CASES TEST_CASE(shared_scenes_validate), TEST_CASE(stained_glass_lamp), TEST_CASE(glb_in_glb_out),
          TEST_CASE(uris_stay_inside), TEST_CASE(failures_leave_nothing), TEST_CASE(out_dir_rules),
          TEST_CASE(shared_image_written_once), TEST_CASE(fold_normal_variance),
          TEST_CASE(procedural_synthesized), TEST_CASE(conformance), TEST_CASE(obj_bakes_to_gltf),
          TEST_CASE(scene_save_validates), TEST_CASE(undecodable_kept), TEST_CASE(jpeg_data_quality))
