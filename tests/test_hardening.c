/* Hostile inputs (docs/hardening.md), one case per class the fuzzers and
 * the hardening issue found: each makes its input here, runs the library
 * and the CLI (estimate, bake, render) on it, and checks the exact one-line
 * message, exit status 1, that no output is left behind, and that the run
 * stays small: CLI runs are made under `ulimit -v` 4 GiB (not under
 * AddressSanitizer, whose shadow memory needs more address space) and a
 * CPU-time limit. */
#include "harness.h"

#include "image/decode.h"
#include "image/image.h"
#include "scene/scene.h"

#include <dirent.h>
#include <signal.h>
#include <stdarg.h>
#include <stdint.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#if defined(__SANITIZE_ADDRESS__)
#define LIMITS "ulimit -t 60"
#else
#define LIMITS "ulimit -v 4194304; ulimit -t 20"
#endif

/* ------------------------------------------------------------------ helpers */


static char *read_text(const char *path)
{
    static char buf[8192];
    buf[0] = 0;
    FILE *f = fopen(path, "rb");
    if (f) {
        size_t k = fread(buf, 1, sizeof buf - 1, f);
        buf[k] = 0;
        fclose(f);
    }
    return buf;
}

static bool exists(const char *p)
{
    struct stat s;
    return stat(p, &s) == 0;
}

static const char *path_in(const char *name)
{
    static char buf[8][600];
    static int next;
    char *p = buf[next++ % 8];
    snprintf(p, 600, "%s/%s", test_tmpdir(), name);
    return p;
}

/* Runs `texres <args>` in the test folder under LIMITS; *err gets stderr. */
static int run_cli(const char *args, char **err, double *seconds)
{
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "cd '%s' && (" LIMITS "; CI=true exec '%s' %s) >/dev/null 2>'%s/err.txt'", test_tmpdir(),
             TEXRES_CLI, args, test_tmpdir());
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    int st = system(cmd);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    if (seconds)
        *seconds = (double)(t1.tv_sec - t0.tv_sec) + (double)(t1.tv_nsec - t0.tv_nsec) * 1e-9;
    *err = read_text(path_in("err.txt"));
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* The file names in dir, but err.txt, joined by spaces (for "nothing left"). */
static const char *listing(const char *dir)
{
    static char buf[4096];
    buf[0] = 0;
    DIR *d = opendir(dir);
    if (!d)
        return buf;
    struct dirent *e;
    while ((e = readdir(d)))
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..") && strcmp(e->d_name, "err.txt")) {
            strncat(buf, e->d_name, sizeof buf - strlen(buf) - 2);
            strcat(buf, " ");
        }
    closedir(d);
    return buf;
}

#define CHECK_STR(a, b)                                                                                                \
    do {                                                                                                               \
        const char *a_ = (a), *b_ = (b);                                                                               \
        if (strcmp(a_, b_) != 0) {                                                                                     \
            fprintf(stderr, "%s:%d: got\n  [%s]\nexpected\n  [%s]\n", __FILE__, __LINE__, a_, b_);                      \
            test_failures++;                                                                                           \
        }                                                                                                              \
    } while (0)

/* Runs estimate, bake and render on scene (in the test folder); each must
 * print exactly `expect` (with %s standing for the scene's name) on stderr,
 * exit 1, leave no output and finish within 10 s. */
/* Runs texres with args: exactly want on stderr, exit 1, no output left
 * behind; returns the seconds it took. */
static double check_failure(const char *args, const char *want)
{
    char kept[4096];
    snprintf(kept, sizeof kept, "%s", listing(test_tmpdir()));
    char *err;
    double s;
    int code = run_cli(args, &err, &s);
    if (code != 1 || strcmp(err, want) != 0)
        fprintf(stderr, "texres %s\n", args);
    CHECK_EQ_INT(code, 1);
    CHECK_STR(err, want);
    CHECK_STR(listing(test_tmpdir()), kept);
    return s;
}

static void expect_cli_failure(const char *scene, const char *expect)
{
    static const char *const cmds[3] = {"estimate '%s' --quiet --json out.json --heatmap out.png",
                                        "bake '%s' -o baked --quiet", "render '%s' -o out.png --spp 1"};
    char want[2048], args[1024];
    snprintf(want, sizeof want, expect, scene, scene);
    for (int c = 0; c < 3; c++) {
        snprintf(args, sizeof args, cmds[c], scene);
        CHECK(check_failure(args, want) < 10);
    }
}

/* A quad at z = -3 facing +Z with UVs, in name.gltf + name.bin. nodes is
 * the JSON of the "nodes" array's entries after the quad's node, which gets
 * node0 (a JSON fragment, e.g. "\"scale\":[0,0,0]"); image: a file name for
 * a baseColor texture, or NULL. */
static const char *make_scene(const char *name, const char *node0, const char *more_nodes, const char *cameras,
                              const char *image, const char *position_accessor)
{
    float pos[12] = {-1, -1, -3, 1, -1, -3, 1, 1, -3, -1, 1, -3};
    float uv[8] = {0, 1, 1, 1, 1, 0, 0, 0};
    uint16_t idx[6] = {0, 1, 2, 0, 2, 3};
    uint8_t bin[92];
    memcpy(bin, pos, 48);
    memcpy(bin + 48, uv, 32);
    memcpy(bin + 80, idx, 12);
    char binname[256], gltfname[256], json[8192];
    snprintf(binname, sizeof binname, "%s.bin", name);
    snprintf(gltfname, sizeof gltfname, "%s.gltf", name);
    if (!test_write_file(path_in(binname), bin, sizeof bin))
        return NULL;
    char material[512] = "";
    if (image)
        snprintf(material, sizeof material,
                 "\"images\":[{\"uri\":\"%s\"}],\"textures\":[{\"source\":0}],"
                 "\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0}}}],",
                 image);
    int n_more = 0;
    for (const char *p = more_nodes; p && *p; p++)
        n_more += *p == '{' && (p == more_nodes || p[-1] == ',' || p[-1] == '[');
    char scene_nodes[128] = "0";
    for (int k = 1; k <= n_more; k++)
        snprintf(scene_nodes + strlen(scene_nodes), sizeof scene_nodes - strlen(scene_nodes), ",%d", k);
    snprintf(json, sizeof json,
             "{\"asset\":{\"version\":\"2.0\"},"
             "\"buffers\":[{\"byteLength\":92,\"uri\":\"%s\"}],"
             "\"bufferViews\":[{\"buffer\":0,\"byteLength\":48},{\"buffer\":0,\"byteOffset\":48,\"byteLength\":32},"
             "{\"buffer\":0,\"byteOffset\":80,\"byteLength\":12}],"
             "\"accessors\":[%s,"
             "{\"bufferView\":1,\"componentType\":5126,\"count\":4,\"type\":\"VEC2\"},"
             "{\"bufferView\":2,\"componentType\":5123,\"count\":6,\"type\":\"SCALAR\"}],"
             "%s\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":1},\"indices\":2%s}]}],"
             "%s\"nodes\":[{\"mesh\":0%s%s}%s%s],\"scenes\":[{\"nodes\":[%s]}],\"scene\":0}",
             binname,
             position_accessor ? position_accessor
                               : "{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\","
                                 "\"min\":[-1,-1,-3],\"max\":[1,1,-3]}",
             material, image ? ",\"material\":0" : "", cameras ? cameras : "", node0 ? "," : "", node0 ? node0 : "",
             more_nodes ? "," : "", more_nodes ? more_nodes : "", scene_nodes);
    if (!test_write_file(path_in(gltfname), json, strlen(json)))
        return NULL;
    static char out[256];
    snprintf(out, sizeof out, "%s", gltfname);
    return out;
}


static void be32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24), p[1] = (uint8_t)(v >> 16), p[2] = (uint8_t)(v >> 8), p[3] = (uint8_t)v;
}

static void le32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v, p[1] = (uint8_t)(v >> 8), p[2] = (uint8_t)(v >> 16), p[3] = (uint8_t)(v >> 24);
}

/* 41 bytes: signature, IHDR of side x side RGB, and a tEXt chunk claiming
 * 2 GiB - 16 bytes that the file does not have. */
static size_t make_png_huge_chunk(uint8_t out[41], uint32_t side)
{
    static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    memcpy(out, sig, 8);
    be32(out + 8, 13);
    memcpy(out + 12, "IHDR", 4);
    be32(out + 16, side);
    be32(out + 20, side);
    out[24] = 8, out[25] = 2, out[26] = 0, out[27] = 0, out[28] = 0;
    be32(out + 29, test_crc32(out + 12, 17));
    be32(out + 33, 0x7ffffff0u);
    memcpy(out + 37, "tEXt", 4);
    return 41;
}

static texres_context *make_ctx(void)
{
    texres_context *ctx = NULL;
    texres_context_options o = {.threads = 1, .log_level = TEXRES_LOG_ERROR};
    return texres_context_create(&o, &ctx) == TEXRES_OK ? ctx : NULL;
}

/* A gray JPEG of w x h noise. */
static uint8_t *make_jpeg(texres_context *ctx, int w, int h, size_t *n)
{
    texres__pixels px = {.width = w, .height = h, .channels = 1, .bytes_per_channel = 1};
    if (texres__pixels_alloc(ctx, &px, "j") != TEXRES_OK)
        return NULL;
    uint32_t s = 1;
    for (size_t i = 0; i < (size_t)w * h; i++)
        ((uint8_t *)px.data)[i] = (uint8_t)((s = s * 1664525u + 1013904223u) >> 24);
    uint8_t *d = NULL;
    texres_result r = texres__image_encode_jpeg(ctx, &px, 90, false, "j", &d, n);
    texres__pixels_free(ctx, &px);
    return r == TEXRES_OK ? d : NULL;
}

/* The first 301 bytes of a 64x64 JPEG whose frame header says 32768x32768. */
static size_t make_jpeg_truncated_big(texres_context *ctx, uint8_t out[301])
{
    size_t n = 0;
    uint8_t *d = make_jpeg(ctx, 64, 64, &n);
    if (!d || n < 301)
        return 0;
    for (size_t i = 2; i + 8 < n; i++)
        if (d[i] == 0xff && d[i + 1] == 0xc0) { /* SOF0: length, precision, height, width */
            d[i + 5] = 0x80, d[i + 6] = 0;
            d[i + 7] = 0x80, d[i + 8] = 0;
            break;
        }
    memcpy(out, d, 301);
    texres__free(ctx, d);
    return 301;
}

/* An EXR of w x h float RGBA (value i at pixel i). */
static uint8_t *make_exr(texres_context *ctx, int w, int h, size_t *n)
{
    texres__pixels px = {.width = w, .height = h, .channels = 4, .bytes_per_channel = 4};
    if (texres__pixels_alloc(ctx, &px, "e") != TEXRES_OK)
        return NULL;
    for (size_t i = 0; i < (size_t)w * h * 4; i++)
        ((float *)px.data)[i] = (float)(i % 64) / 8.0f;
    uint8_t *d = NULL;
    texres_result r = texres__image_encode_exr(ctx, &px, "e.exr", &d, n);
    texres__pixels_free(ctx, &px);
    return r == TEXRES_OK ? d : NULL;
}

/* Byte offset of attribute `name`'s value in an EXR header, or 0. */
static size_t exr_attr(const uint8_t *d, size_t n, const char *name)
{
    size_t p = 8;
    while (p < n && d[p]) {
        const char *an = (const char *)d + p;
        size_t q = p + strlen(an) + 1;
        q += strlen((const char *)d + q) + 1;
        uint32_t len = (uint32_t)d[q] | (uint32_t)d[q + 1] << 8 | (uint32_t)d[q + 2] << 16 | (uint32_t)d[q + 3] << 24;
        if (!strcmp(an, name))
            return q + 4;
        p = q + 4 + len;
    }
    return 0;
}

static size_t exr_header_end(const uint8_t *d, size_t n)
{
    size_t p = 8;
    while (p < n && d[p]) {
        size_t q = p + strlen((const char *)d + p) + 1;
        q += strlen((const char *)d + q) + 1;
        uint32_t len = (uint32_t)d[q] | (uint32_t)d[q + 1] << 8 | (uint32_t)d[q + 2] << 16 | (uint32_t)d[q + 3] << 24;
        p = q + 4 + len;
    }
    return p + 1;
}

/* A scan-line EXR of 8x8 whose data window starts at (x0, y0), chunks
 * renumbered to match, so it is valid and decodes. */
static uint8_t *make_exr_offset(texres_context *ctx, int32_t x0, int32_t y0, size_t *n)
{
    uint8_t *d = make_exr(ctx, 8, 8, n);
    if (!d)
        return NULL;
    size_t dw = exr_attr(d, *n, "dataWindow"), end = exr_header_end(d, *n);
    if (!dw || end + 8 > *n)
        return NULL;
    le32(d + dw, (uint32_t)x0);
    le32(d + dw + 4, (uint32_t)y0);
    le32(d + dw + 8, (uint32_t)(x0 + 7));
    le32(d + dw + 12, (uint32_t)(y0 + 7));
    /* one chunk (ZIP: 16 lines); its first int is its first scan line */
    uint64_t off = 0;
    for (int k = 7; k >= 0; k--)
        off = off << 8 | d[end + (size_t)k];
    if (off + 4 > *n)
        return NULL;
    le32(d + off, (uint32_t)y0);
    return d;
}

/* EXR header pieces: an attribute's name, type and length at *p; a box2i
 * window of w x h from the origin. */
static void exr_put_attr(uint8_t **p, const char *name, const char *type, uint32_t len)
{
    memcpy(*p, name, strlen(name) + 1), *p += strlen(name) + 1;
    memcpy(*p, type, strlen(type) + 1), *p += strlen(type) + 1;
    le32(*p, len), *p += 4;
}

static void exr_window(uint8_t **p, const char *name, uint32_t w, uint32_t h)
{
    exr_put_attr(p, name, "box2i", 16);
    le32(*p, 0), le32(*p + 4, 0), le32(*p + 8, w - 1), le32(*p + 12, h - 1), *p += 16;
}

/* One HALF channel R; a compression. */
static void exr_channels(uint8_t **p)
{
    exr_put_attr(p, "channels", "chlist", 19);
    memcpy(*p, "R", 2), *p += 2;
    le32(*p, 1), *p += 4; /* HALF */
    *p += 4;              /* pLinear, reserved */
    le32(*p, 1), *p += 4;
    le32(*p, 1), *p += 4;
    *(*p)++ = 0;
}

static void exr_compression(uint8_t **p, uint8_t compression)
{
    exr_put_attr(p, "compression", "compression", 1);
    *(*p)++ = compression;
}

/* The magic, the version's flags, the channels and a compression: where
 * the next attribute goes. */
static uint8_t *exr_start(uint8_t *out, uint32_t flags, uint8_t compression)
{
    uint8_t *p = out;
    le32(p, 20000630), p += 4;
    le32(p, 2 | flags), p += 4;
    exr_channels(&p);
    exr_compression(&p, compression);
    return p;
}

/* 261 bytes: a tiled EXR header of 65536x16384 in 1x1 tiles (2^30 chunks)
 * and no data. */
static size_t make_exr_tiled_huge(uint8_t out[261])
{
    memset(out, 0, 261);
    uint8_t *p = exr_start(out, 0x200, 0);
    exr_window(&p, "dataWindow", 65536, 16384);
    exr_window(&p, "displayWindow", 65536, 16384);
    exr_put_attr(&p, "lineOrder", "lineOrder", 1);
    *p++ = 0;
    exr_put_attr(&p, "tiles", "tiledesc", 9);
    le32(p, 1), le32(p + 4, 1), p[8] = 0, p += 9;
    *p++ = 0; /* end of header; the rest is zeros (offsets of nothing) */
    return (size_t)(p - out) <= 261 ? 261 : 0;
}

/* An EXR whose header gives one of the attributes OpenEXR sizes its
 * buffers from twice. "dataWindow" is a fuzz finding's shape, 16776712x6
 * and then 8x1: the probe took the last copy, a small image, while
 * OpenEXR allocated its compressor's line buffer from the other (2 GiB)
 * before finding them apart. */
static size_t make_exr_repeated(uint8_t out[256], const char *attr)
{
    memset(out, 0, 256);
    bool tiled = !strcmp(attr, "tiles");
    uint8_t *p = exr_start(out, tiled ? 0x200 : 0, 3); /* ZIP, 16 lines a chunk */
    bool window = !strcmp(attr, "dataWindow");
    exr_window(&p, "dataWindow", window ? 16776712 : 8, window ? 6 : 1);
    exr_window(&p, "displayWindow", 8, 1);
    exr_put_attr(&p, "lineOrder", "lineOrder", 1);
    *p++ = 0;
    for (int copy = 0; tiled && copy < 2; copy++) {
        exr_put_attr(&p, "tiles", "tiledesc", 9);
        le32(p, 8), le32(p + 4, 1), p[8] = 0, p += 9;
    }
    if (window)
        exr_window(&p, "dataWindow", 8, 1);
    else if (!strcmp(attr, "channels"))
        exr_channels(&p);
    else if (!strcmp(attr, "compression"))
        exr_compression(&p, 0);
    *p++ = 0; /* end of header; the rest is zeros */
    return (size_t)(p - out) <= 256 ? 256 : 0;
}

/* ------------------------------------------------------------------ scene */

static void zero_scale_node(void)
{
    const char *s = make_scene("zero", "\"scale\":[0,0,0]", NULL, NULL, NULL, NULL);
    REQUIRE(s);
    expect_cli_failure(s, "texres: warning: %s: node 0: transform has a zero or vanishing scale; skipped\n"
                          "texres: %s: scene is empty, nothing to frame\n");
    /* beside a good node: skipped with the warning, the run goes on */
    s = make_scene("zero2", "\"scale\":[1,1,1e-9]", "{\"mesh\":0}", NULL, NULL, NULL);
    REQUIRE(s);
    char *err, args[512];
    snprintf(args, sizeof args, "estimate '%s' --quiet", s);
    CHECK_EQ_INT(run_cli(args, &err, NULL), 0);
    CHECK_STR(err, "texres: warning: zero2.gltf: node 0: transform has a zero or vanishing scale; skipped\n");
    snprintf(args, sizeof args, "render '%s' -o zero2.png --spp 1 --width 32 --height 32", s);
    CHECK_EQ_INT(run_cli(args, &err, NULL), 0);
    CHECK(exists(path_in("zero2.png")));
    remove(path_in("zero2.png"));
}

static void singular_matrix(void)
{
    /* columns 0 and 1 parallel: a plane squashed to a line */
    const char *s = make_scene("singular", "\"matrix\":[1,0,0,0, 2,0,0,0, 0,0,1,0, 0,0,0,1]", NULL, NULL, NULL, NULL);
    REQUIRE(s);
    expect_cli_failure(s, "texres: warning: %s: node 0: transform is singular; skipped\n"
                          "texres: %s: scene is empty, nothing to frame\n");
    /* far out: instance-space rays would leave Embree's range */
    s = make_scene("far", "\"translation\":[1e20,0,0]", NULL, NULL, NULL, NULL);
    REQUIRE(s);
    expect_cli_failure(s, "texres: warning: %s: node 0: transform places the mesh out of range (more than 1e10 from "
                          "the origin); skipped\n"
                          "texres: %s: scene is empty, nothing to frame\n");
}

static void camera_far(void)
{
    static const char cams[] = "\"cameras\":[{\"type\":\"perspective\",\"perspective\":{\"yfov\":0.7,\"znear\":0.01}}],";
    const char *s = make_scene("cam", NULL, "{\"camera\":0,\"translation\":[1e20,0,0]}", cams, NULL, NULL);
    REQUIRE(s);
    expect_cli_failure(s, "texres: %s: node 1: camera: position or target is out of range (more than 1e10 from the "
                          "origin)\n");
    /* far but in range: its direction survives (the target is put far enough) */
    s = make_scene("cam2", NULL, "{\"camera\":0,\"translation\":[0,0,1e7]}", cams, NULL, NULL);
    REQUIRE(s);
    char *err, args[512];
    snprintf(args, sizeof args, "estimate '%s' --quiet", s);
    CHECK_EQ_INT(run_cli(args, &err, NULL), 0);
    CHECK_STR(err, "");
    /* a look-at from the command line: a usage error, never Embree's abort */
    snprintf(args, sizeof args, "estimate '%s' --quiet --lookat 1e20,0,0,0,0,0", s);
    CHECK_EQ_INT(run_cli(args, &err, NULL), 2);
    CHECK_STR(err, "texres: estimate: view: camera position or target is out of range (more than 1e10 from the "
                   "origin) (try 'texres estimate --help')\n");
}

static void api_transforms(void)
{
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    texres_scene *sc = NULL;
    REQUIRE(texres_scene_create(ctx, &sc) == TEXRES_OK);
    float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    uint32_t idx[3] = {0, 1, 2};
    texres_mesh_desc m = {.vertex_count = 3, .positions = pos, .index_count = 3, .indices = idx, .material = -1};
    int mesh = -1, id = 5;
    REQUIRE(texres_scene_add_mesh(sc, &m, &mesh) == TEXRES_OK);
    float t[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    CHECK_EQ_INT(texres_scene_add_instance(sc, mesh, t, &id), TEXRES_OK);
    CHECK_EQ_INT(id, 0);
    /* uniformly tiny but well-shaped is fine; vanishing, singular, NaN are not */
    float small[16] = {1e-4f, 0, 0, 0, 0, 1e-4f, 0, 0, 0, 0, 1e-4f, 0, 0, 0, 0, 1};
    CHECK_EQ_INT(texres_scene_add_instance(sc, mesh, small, NULL), TEXRES_OK);
    float bad[4][16];
    for (int k = 0; k < 4; k++)
        memcpy(bad[k], t, sizeof t);
    bad[0][10] = 0;          /* zero scale on z */
    bad[1][4] = 1, bad[1][5] = 0; /* column 1 = column 0 */
    bad[2][0] = NAN;
    bad[3][0] = bad[3][5] = bad[3][10] = 1e-7f;
    static const char *const why[4] = {"instance: transform has a zero or vanishing scale",
                                       "instance: transform is singular", "instance: transform is not finite",
                                       "instance: transform has a zero or vanishing scale"};
    for (int k = 0; k < 4; k++) {
        CHECK_EQ_INT(texres_scene_add_instance(sc, mesh, bad[k], &id), TEXRES_ERROR_INVALID_DATA);
        CHECK_STR(texres_context_error(ctx), why[k]);
        CHECK_EQ_INT(id, -1);
    }
    /* from a file's node: skipped (OK, id -1) */
    CHECK_EQ_INT(texres__scene_add_node_instance(sc, mesh, bad[0], "node 7", &id), TEXRES_OK);
    CHECK_EQ_INT(id, -1);
    texres_scene_stats st;
    texres_scene_get_stats(sc, &st);
    CHECK_EQ_INT(st.instances, 2);
    /* cameras and lights */
    texres_camera_desc cam = {.position = {1e20f, 0, 0}, .target = {0, 0, 0}};
    CHECK_EQ_INT(texres_scene_add_camera(sc, &cam, NULL), TEXRES_ERROR_INVALID_DATA);
    cam = (texres_camera_desc){.position = {1e9f, 0, 0}, .target = {1e9f + 64, 0, 0}};
    CHECK_EQ_INT(texres_scene_add_camera(sc, &cam, NULL), TEXRES_ERROR_INVALID_DATA);
    CHECK_STR(texres_context_error(ctx), "camera: target is too close to its position");
    cam = (texres_camera_desc){.position = {1e9f, 0, 0}, .target = {0, 0, 0}};
    CHECK_EQ_INT(texres_scene_add_camera(sc, &cam, NULL), TEXRES_OK);
    texres_light_desc l = {.type = TEXRES_LIGHT_POINT, .position = {0, 3e10f, 0}, .intensity = 1};
    CHECK_EQ_INT(texres_scene_add_light(sc, &l, NULL), TEXRES_ERROR_INVALID_DATA);
    CHECK_EQ_INT(texres__scene_add_node_light(sc, &l, "node 2", &id), TEXRES_OK);
    CHECK_EQ_INT(id, -1);
    l = (texres_light_desc){.type = TEXRES_LIGHT_SPOT, .direction = {0, 1e-9f, 0}, .intensity = 1};
    CHECK_EQ_INT(texres__scene_add_node_light(sc, &l, "node 3", &id), TEXRES_OK);
    CHECK_EQ_INT(id, -1);
    texres_scene_release(sc);
    texres_context_release(ctx);
}

/* ------------------------------------------------------------------ glTF */

static void huge_accessor(void)
{
    const char *s = make_scene("acc", NULL, NULL, NULL, NULL,
                               "{\"componentType\":5126,\"count\":300000000,\"type\":\"VEC3\","
                               "\"min\":[-1,-1,-3],\"max\":[1,1,-3]}");
    REQUIRE(s);
    expect_cli_failure(s, "texres: %s: accessor 0: 300000000 elements without a bufferView is over the limit\n");
}

/* ------------------------------------------------------------------ assimp */

/* Writes the OBJ o and the MTL m (sizes given: NULs inside) and expects
 * the CLI's line for o: m's statement `bad` before its first newmtl. */
static void expect_obj_failure(const char *o, const char *obj, size_t no, const char *m, const char *mtl, size_t nm,
                               const char *bad)
{
    char want[256];
    REQUIRE(test_write_file(path_in(o), obj, no));
    REQUIRE(test_write_file(path_in(m), mtl, nm));
    snprintf(want, sizeof want, "texres: %%s: MTL %s: '%s' before the first newmtl\n", m, bad);
    expect_cli_failure(o, want);
}

static void obj_mtl_map_before_newmtl(void)
{
    SKIP_UNLESS(TEXRES_TEST_WITH_ASSIMP, "built without assimp (TEXRES_WITH_ASSIMP=OFF)");
    /* found by fuzz_obj: assimp 5.2 writes through a NULL material here */
    static const char obj[] = "mtllib bad.mtl\nv 1 -1 -3\nv 1 1 -3\nv -1 1 -3\nusemtl m\nf 1 2 3\n";
    static const char mtl[] = "# made by hand\nmap_Kd tex.png\nnewmtl m\n";
    expect_obj_failure("bad.obj", obj, sizeof obj - 1, "bad.mtl", mtl, sizeof mtl - 1, "map_Kd tex.png");
    /* the same statement after newmtl is fine */
    static const char good[] = "newmtl m\nKd 1 1 1\n";
    REQUIRE(test_write_file(path_in("bad.mtl"), good, sizeof good - 1));
    char *err;
    CHECK_EQ_INT(run_cli("estimate bad.obj --quiet", &err, NULL), 0);
    /* found by fuzz_obj: a NUL ends a statement for assimp, so the mtllib
     * after one is read (a missing name falls back to the OBJ's own .mtl),
     * and assimp crashed on that MTL's map_d with no name */
    static const char nul_obj[] = "v 1 -1 -3\n/\0mtllib 4942155\n", nul_mtl[] = "map_d\ng\n";
    expect_obj_failure("nul.obj", nul_obj, sizeof nul_obj - 1, "nul.mtl", nul_mtl, sizeof nul_mtl - 1, "map_d");
    /* the name as assimp reads it: blanks around it and a CR dropped (another
     * name than the OBJ's, so that the fallback cannot find it) */
    static const char crlf_obj[] = "v 1 -1 -3\r\n  mtllib \t lib.mtl \t\r\n";
    expect_obj_failure("crlf.obj", crlf_obj, sizeof crlf_obj - 1, "lib.mtl", nul_mtl, sizeof nul_mtl - 1, "map_d");
    static const char *const made[] = {"bad.obj", "bad.mtl", "nul.obj", "nul.mtl", "crlf.obj", "lib.mtl"};
    for (size_t i = 0; i < sizeof made / sizeof made[0]; i++)
        remove(path_in(made[i]));
}

/* ------------------------------------------------------------------ images */

/* decode through the library: the code, and that it took under a second */
static texres_result decode(texres_context *ctx, const uint8_t *d, size_t n, const char *name)
{
    texres__pixels px = {0};
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    texres_result r = texres__image_decode(ctx, d, n, name, &px);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    CHECK((double)(t1.tv_sec - t0.tv_sec) + (double)(t1.tv_nsec - t0.tv_nsec) * 1e-9 < 1.0);
    texres__pixels_free(ctx, &px);
    return r;
}

static void png_huge_chunk(void)
{
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    uint8_t png[41];
    REQUIRE(make_png_huge_chunk(png, 16) == 41);
    CHECK_EQ_INT(decode(ctx, png, 41, "huge.png"), TEXRES_ERROR_INVALID_DATA);
    CHECK_STR(texres_context_error(ctx),
              "huge.png: bad PNG: chunk of 2147483632 bytes runs past the end of the file (truncated?)");
    /* large enough that the bake resizes it, so decodes it */
    REQUIRE(make_png_huge_chunk(png, 4096) == 41);
    REQUIRE(test_write_file(path_in("huge.png"), png, 41));
    texres_context_release(ctx);
    const char *s = make_scene("png", NULL, NULL, NULL, "huge.png", NULL);
    REQUIRE(s);
    /* the geometric estimate reads headers only (fine here); the
     * content-aware one (the default), bake and render decode */
    char *err, args[512];
    snprintf(args, sizeof args, "estimate '%s' --quiet --mode geometric", s);
    CHECK_EQ_INT(run_cli(args, &err, NULL), 0);
    snprintf(args, sizeof args, "estimate '%s' --quiet", s);
    CHECK_EQ_INT(run_cli(args, &err, NULL), 1);
    CHECK_STR(err, "texres: huge.png: bad PNG: chunk of 2147483632 bytes runs past the end of the file (truncated?)\n");
    snprintf(args, sizeof args, "bake '%s' -o baked --quiet", s);
    CHECK_EQ_INT(run_cli(args, &err, NULL), 1);
    CHECK_STR(err, "texres: huge.png: bad PNG: chunk of 2147483632 bytes runs past the end of the file (truncated?)\n");
    CHECK(!exists(path_in("baked")));
    snprintf(args, sizeof args, "render '%s' -o out.png --spp 1 --width 32 --height 32", s);
    CHECK_EQ_INT(run_cli(args, &err, NULL), 1);
    CHECK_STR(err, "texres: huge.png: bad PNG: chunk of 2147483632 bytes runs past the end of the file (truncated?)\n");
    CHECK(!exists(path_in("out.png")));
}

static void png_chunk_limit(void)
{
    /* a real 16x16 PNG with a 40 MiB zero tEXt before IDAT: over libpng's
     * chunk limit, it is dropped with a warning (benign), the image decodes */
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    texres__pixels px = {.width = 16, .height = 16, .channels = 3, .bytes_per_channel = 1};
    REQUIRE(texres__pixels_alloc(ctx, &px, "p") == TEXRES_OK);
    memset(px.data, 7, 16 * 16 * 3);
    uint8_t *enc = NULL;
    size_t n = 0;
    REQUIRE(texres__image_encode_png(ctx, &px, "p", &enc, &n) == TEXRES_OK);
    size_t big = (size_t)40 << 20;
    uint8_t *d = malloc(n + big + 12);
    REQUIRE(d);
    memcpy(d, enc, 33);
    be32(d + 33, (uint32_t)big);
    memcpy(d + 37, "tEXt", 4);
    memset(d + 41, 0, big);
    d[41] = 'k';
    be32(d + 41 + big, test_crc32(d + 37, big + 4));
    memcpy(d + 45 + big, enc + 33, n - 33);
    texres__pixels back = {0};
    CHECK_EQ_INT(texres__image_decode(ctx, d, n + big + 12, "big-text.png", &back), TEXRES_OK);
    CHECK_EQ_INT(back.width, 16);
    texres__pixels_free(ctx, &back);
    free(d);
    texres__free(ctx, enc);
    texres__pixels_free(ctx, &px);
    texres_context_release(ctx);
}

static void jpeg_truncated_big(void)
{
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    uint8_t jpg[301];
    REQUIRE(make_jpeg_truncated_big(ctx, jpg) == 301);
    CHECK_EQ_INT(decode(ctx, jpg, 301, "big.jpg"), TEXRES_ERROR_INVALID_DATA);
    CHECK_STR(texres_context_error(ctx),
              "big.jpg: bad JPEG: 32768x32768 pixels cannot come from 301 bytes (truncated?)");
    /* a plausible size cut short: "premature end" is an error, not a warning */
    size_t n = 0;
    uint8_t *d = make_jpeg(ctx, 512, 512, &n);
    REQUIRE(d);
    CHECK_EQ_INT(decode(ctx, d, n / 2, "half.jpg"), TEXRES_ERROR_INVALID_DATA);
    CHECK_STR(texres_context_error(ctx), "half.jpg: bad JPEG: premature end of JPEG data (truncated)");
    CHECK_EQ_INT(decode(ctx, d, n, "whole.jpg"), TEXRES_OK);
    texres__free(ctx, d);
    REQUIRE(test_write_file(path_in("big.jpg"), jpg, 301));
    texres_context_release(ctx);
    const char *s = make_scene("jpg", NULL, NULL, NULL, "big.jpg", NULL);
    REQUIRE(s);
    char *err, args[512];
    double secs;
    /* the run's memory budget stops it first (the default under ulimit -v 4 GiB is 2 GiB) */
    snprintf(args, sizeof args, "bake '%s' -o baked --quiet --max-memory 2G", s);
    CHECK_EQ_INT(run_cli(args, &err, &secs), 1);
    CHECK_STR(err, "texres: big.jpg: decoding its 32768x32768 pixels needs 4096 MiB, over the --max-memory budget of "
                   "2048 MiB\n");
    CHECK(!exists(path_in("baked")));
    /* past a budget that would hold it, the decoder's check of the header against the file */
    snprintf(args, sizeof args, "bake '%s' -o baked --quiet --max-memory 8G", s);
    CHECK_EQ_INT(run_cli(args, &err, &secs), 1);
    CHECK_STR(err, "texres: big.jpg: bad JPEG: 32768x32768 pixels cannot come from 301 bytes (truncated?)\n");
    CHECK(secs < 10);
    CHECK(!exists(path_in("baked")));
    snprintf(args, sizeof args, "render '%s' -o out.png --spp 1 --width 32 --height 32 --max-memory 24G", s);
    CHECK_EQ_INT(run_cli(args, &err, &secs), 1);
    CHECK(strstr(err, "big.jpg: bad JPEG: 32768x32768 pixels cannot come from 301 bytes (truncated?)") != NULL);
    CHECK(!exists(path_in("out.png")));
}

static void exr_offset_overflow(void)
{
    SKIP_UNLESS(TEXRES_TEST_WITH_OPENEXR, "built without OpenEXR (TEXRES_WITH_OPENEXR=OFF)");
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    /* OpenEXR takes windows inside (-2^30, 2^30 - 1) */
    static const int32_t offs[5][2] = {{(1 << 30) - 9, (1 << 30) - 9}, {-(1 << 30) + 2, -(1 << 30) + 2},
                                       {(1 << 30) - 9, -(1 << 30) + 2}, {INT32_MAX - 7, INT32_MAX - 7},
                                       {INT32_MIN, 5}};
    for (int k = 0; k < 5; k++) {
        size_t n = 0;
        uint8_t *d = make_exr_offset(ctx, offs[k][0], offs[k][1], &n);
        REQUIRE(d);
        texres__pixels px = {0};
        texres_result r = texres__image_decode(ctx, d, n, "offset.exr", &px);
        if (k < 3) {
            CHECK_EQ_INT(r, TEXRES_OK);
            CHECK_EQ_INT(px.width, 8);
            CHECK_EQ_INT(px.height, 8);
            if (px.data)
                CHECK_NEAR(((float *)px.data)[4 * 9 + 1], (float)((4 * 9 + 1) % 64) / 8.0f, 1e-3);
        } else { /* out of OpenEXR's range: refused cleanly, naming the file */
            CHECK_EQ_INT(r, TEXRES_ERROR_INVALID_DATA);
            CHECK_STR(texres_context_error(ctx),
                      "offset.exr: OpenEXR: Cannot read image file \"offset.exr\". Invalid data window in image header.");
        }
        texres__pixels_free(ctx, &px);
        texres__free(ctx, d);
    }
    texres_context_release(ctx);
}

static void exr_tiled_huge(void)
{
    SKIP_UNLESS(TEXRES_TEST_WITH_OPENEXR, "built without OpenEXR (TEXRES_WITH_OPENEXR=OFF)");
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    uint8_t exr[261];
    REQUIRE(make_exr_tiled_huge(exr) == 261);
    CHECK_EQ_INT(decode(ctx, exr, 261, "tiled.exr"), TEXRES_ERROR_INVALID_DATA);
    CHECK_STR(texres_context_error(ctx), "tiled.exr: OpenEXR of 65536x16384 needs 1073741824 chunks, more than 261 "
                                         "bytes hold (truncated?)");
    REQUIRE(test_write_file(path_in("tiled.exr"), exr, 261));
    texres_context_release(ctx);
    /* as an environment map */
    const char *s = make_scene("env", NULL, NULL, NULL, NULL, NULL);
    REQUIRE(s);
    char *err, args[512];
    snprintf(args, sizeof args, "render '%s' -o out.png --spp 1 --width 32 --height 32 --env tiled.exr", s);
    CHECK_EQ_INT(run_cli(args, &err, NULL), 1);
    CHECK_STR(err, "texres: tiled.exr: OpenEXR of 65536x16384 needs 1073741824 chunks, more than 261 bytes hold "
                   "(truncated?)\n");
    CHECK(!exists(path_in("out.png")));
}

/* Each attribute OpenEXR sizes its buffers from, given twice: refused
 * by name before OpenEXR reads the header. */
static void exr_repeated_window(void)
{
    SKIP_UNLESS(TEXRES_TEST_WITH_OPENEXR, "built without OpenEXR (TEXRES_WITH_OPENEXR=OFF)");
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    static const char *const attrs[4] = {"dataWindow", "channels", "compression", "tiles"};
    for (int i = 0; i < 4; i++) {
        uint8_t exr[256];
        REQUIRE(make_exr_repeated(exr, attrs[i]) == 256);
        CHECK_EQ_INT(decode(ctx, exr, 256, "repeat.exr"), TEXRES_ERROR_INVALID_DATA);
        char want[96];
        snprintf(want, sizeof want, "repeat.exr: OpenEXR header repeats its %s", attrs[i]);
        CHECK_STR(texres_context_error(ctx), want);
    }
    texres_context_release(ctx);
}

/* An attribute whose declared size is not what OpenEXR reads for its type
 * is refused: OpenEXR reads a channel list to its terminator, and would
 * read the rest of the header from another offset than the checks did (a
 * fuzzed env map, fuzz/seeds/envmap/chlist-size.exr, made it allocate 2 GB).
 * A valid file's channel list declared one byte longer, and a box2i one
 * byte shorter. */
static void exr_attribute_sizes(void)
{
    SKIP_UNLESS(TEXRES_TEST_WITH_OPENEXR, "built without OpenEXR (TEXRES_WITH_OPENEXR=OFF)");
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    static const char *const attrs[2] = {"channels", "displayWindow"};
    for (int i = 0; i < 2; i++) {
        size_t n = 0;
        uint8_t *d = make_exr(ctx, 16, 16, &n);
        REQUIRE(d);
        CHECK_EQ_INT(decode(ctx, d, n, "good.exr"), TEXRES_OK);
        size_t k = strlen(attrs[i]) + 1, at = 8;
        while (at + k <= n && memcmp(d + at, attrs[i], k) != 0)
            at++;
        REQUIRE(at + k <= n);
        uint8_t *a = d + at;
        uint8_t *len = a + strlen(attrs[i]) + 1;
        len += strlen((const char *)len) + 1; /* the type */
        len[0] = (uint8_t)(len[0] + (i == 0 ? 1 : -1));
        CHECK_EQ_INT(decode(ctx, d, n, "sized.exr"), TEXRES_ERROR_INVALID_DATA);
        CHECK(strstr(texres_context_error(ctx), "not its type's size") != NULL);
        texres__free(ctx, d);
    }
    texres_context_release(ctx);
}

/* No temporary file is made where others can see it, none is left, and no
 * message names one. */
static void exr_no_temp_files(void)
{
    SKIP_UNLESS(TEXRES_TEST_WITH_OPENEXR, "built without OpenEXR (TEXRES_WITH_OPENEXR=OFF)");
    char tmp[600];
    snprintf(tmp, sizeof tmp, "%s/tmpdir", test_tmpdir());
    REQUIRE(mkdir(tmp, 0700) == 0);
    const char *old = getenv("TMPDIR");
    char saved[600] = "";
    if (old)
        snprintf(saved, sizeof saved, "%s", old);
    setenv("TMPDIR", tmp, 1);
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    size_t n = 0;
    uint8_t *d = make_exr(ctx, 16, 16, &n);
    REQUIRE(d);
    CHECK_EQ_INT(decode(ctx, d, n, "good.exr"), TEXRES_OK);
    d[n - 40] ^= 0xff, d[n - 30] ^= 0xff; /* corrupt the pixel data */
    texres_result r = decode(ctx, d, n, "bad.exr");
    if (r != TEXRES_OK) {
        CHECK(strstr(texres_context_error(ctx), "/proc/") == NULL);
        CHECK(strstr(texres_context_error(ctx), tmp) == NULL);
        CHECK(strncmp(texres_context_error(ctx), "bad.exr: ", 9) == 0);
    }
    CHECK_STR(listing(tmp), "");
    texres__free(ctx, d);
    texres_context_release(ctx);
    if (saved[0])
        setenv("TMPDIR", saved, 1);
    else
        unsetenv("TMPDIR");
    rmdir(tmp);
}

static void hdr_env_bounded(void)
{
    /* a Radiance header claiming 60000x16000 over 40 bytes */
    static const char hdr[] = "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 16000 +X 60000\n\x02\x02";
    REQUIRE(test_write_file(path_in("big.hdr"), hdr, sizeof hdr - 1));
    const char *s = make_scene("envh", NULL, NULL, NULL, NULL, NULL);
    REQUIRE(s);
    char *err, args[512];
    snprintf(args, sizeof args, "render '%s' -o out.png --spp 1 --width 32 --height 32 --env big.hdr", s);
    CHECK_EQ_INT(run_cli(args, &err, NULL), 1);
    CHECK_STR(err, "texres: big.hdr: 60000x16000 pixels cannot come from 55 bytes (truncated?)\n");
    CHECK(!exists(path_in("out.png")));
}

/* ------------------------------------------------------------------ the memory budget */

/* A w x h PNG of one colour (a few KiB however large) at name. */
static bool write_flat_png(const char *name, int w, int h, size_t cut)
{
    texres_context *ctx = make_ctx();
    if (!ctx)
        return false;
    texres__pixels px = {.width = w, .height = h, .channels = 3, .bytes_per_channel = 1};
    bool ok = texres__pixels_alloc(ctx, &px, "p") == TEXRES_OK;
    uint8_t *d = NULL;
    size_t n = 0;
    if (ok) {
        for (size_t i = 0; i < (size_t)w * h * 3; i++)
            ((uint8_t *)px.data)[i] = (uint8_t)(i % 3 == 0 ? 200 : 60);
        ok = texres__image_encode_png(ctx, &px, "p", &d, &n) == TEXRES_OK;
    }
    if (ok)
        ok = test_write_file(path_in(name), d, cut && cut < n ? cut : n);
    texres__free(ctx, d);
    texres__pixels_free(ctx, &px);
    texres_context_release(ctx);
    return ok;
}

/* Runs one command on scene: exactly `expect` on stderr (%s: the scene),
 * exit 1, no output left, within 10 s. */
static void expect_one_failure(const char *fmt, const char *scene, const char *expect)
{
    char args[1024], want[2048];
    snprintf(args, sizeof args, fmt, scene);
    snprintf(want, sizeof want, expect, scene);
    double s = check_failure(args, want);
#if !defined(__SANITIZE_ADDRESS__) /* the 10 s promise is the normal build's */
    CHECK(s < 10);
#else
    (void)s;
#endif
}

static void memory_budget(void)
{
    REQUIRE(write_flat_png("big.png", 2048, 2048, 0));
    const char *s = make_scene("budget", NULL, NULL, NULL, "big.png", NULL);
    REQUIRE(s);
    char scene_name[256];
    snprintf(scene_name, sizeof scene_name, "%s", s);
    s = scene_name;
    /* the estimate's content analysis: 4 bytes a pixel, from the header */
    expect_one_failure("estimate '%s' --quiet --json out.json --max-memory 8M", s,
                       "texres: big.png: decoding its 2048x2048 pixels needs 16 MiB, over the --max-memory budget of "
                       "8 MiB\n");
    expect_one_failure("bake '%s' -o baked --quiet --max-memory 8M", s,
                       "texres: big.png: decoding its 2048x2048 pixels needs 16 MiB, over the --max-memory budget of "
                       "8 MiB\n");
    /* past the estimate, the bake's own: the decoded image (32 MiB at up to 16 bits in 4 channels), its
     * resized copy (32x32) and the first halving of the chain that makes it (16 MiB) */
    expect_one_failure("bake '%s' -o baked --quiet --width 64 --height 64 --max-memory 24M", s,
                       "texres: big.png: baking 2048x2048 into 32x32 needs 48.1 MiB, over the --max-memory budget of "
                       "24 MiB\n");
    /* a size no chain makes (rounded to a multiple of 4) is resized in one step: 32 MiB and its
     * 96x100 copy (75 KiB), no halving counted */
    expect_one_failure("bake '%s' -o baked --quiet --mode geometric --round mult4 --width 100 --height 100 "
                       "--max-memory 24M",
                       s,
                       "texres: big.png: baking 2048x2048 into 96x100 needs 32.1 MiB, over the --max-memory budget of "
                       "24 MiB\n");
    /* the render keeps every mip pyramid (RGBA8, 4/3) */
    expect_one_failure("render '%s' -o out.png --spp 1 --width 32 --height 32 --max-memory 16M", s,
                       "texres: big.png: its 2048x2048 mip pyramid needs 21.4 MiB, over the --max-memory budget of "
                       "16 MiB\n");
    /* an environment map: 32 bytes a texel from its header, before decoding */
    {
        FILE *f = fopen(path_in("env.hdr"), "wb");
        REQUIRE(f);
        fprintf(f, "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 512 +X 1024\n");
        static const uint8_t px[4] = {128, 128, 128, 129};
        for (int i = 0; i < 1024 * 512; i++)
            fwrite(px, 1, 4, f);
        fclose(f);
    }
    const char *plain = make_scene("budget_env", NULL, NULL, NULL, NULL, NULL);
    REQUIRE(plain);
    expect_one_failure("render '%s' -o out.png --spp 1 --width 16 --height 16 --env env.hdr --max-memory 8M", plain,
                       "texres: env.hdr: the 1024x512 environment map needs 16 MiB, over the --max-memory budget of "
                       "8 MiB\n");
    /* and within the budget, the same runs work */
    char *err, args[512];
    snprintf(args, sizeof args, "bake '%s' -o baked --quiet --max-memory 100M", s);
    CHECK_EQ_INT(run_cli(args, &err, NULL), 0);
    CHECK(exists(path_in("baked")));
    snprintf(args, sizeof args, "estimate '%s' --max-memory 1K", s);
    CHECK_EQ_INT(run_cli(args, &err, NULL), 2);
    CHECK_STR(err, "texres: estimate: --max-memory '1K' is not a size of at least 1M (BYTES, or with K, M or G) (try "
                   "'texres estimate --help')\n");

    /* geometry: an accessor without a bufferView, and the meshes a scene keeps */
    texres_context *ctx = NULL;
    texres_context_options o = {.threads = 1, .limits = {.max_memory = 40000}};
    REQUIRE(texres_context_create(&o, &ctx) == TEXRES_OK);
    uint64_t budget = 0, peak = 1;
    texres_context_get_memory(ctx, &budget, &peak);
    CHECK(budget == 40000 && peak == 0);
    const char *acc = make_scene("budget_acc", NULL, NULL, NULL, NULL,
                                 "{\"componentType\":5126,\"count\":5000,\"type\":\"VEC3\"}");
    REQUIRE(acc);
    texres_scene *scene = NULL;
    CHECK_EQ_INT(texres_scene_load(ctx, path_in(acc), NULL, &scene), TEXRES_ERROR_LIMIT);
    char expect[1024];
    snprintf(expect, sizeof expect,
             "%s: accessor 0 (5000 elements without a bufferView) needs 0.1 MiB, over the --max-memory budget of "
             "0.0 MiB",
             path_in(acc));
    CHECK_STR(texres_context_error(ctx), expect);
    texres_context_release(ctx);
    o.limits.max_memory = 0; /* the default: half the machine or of ulimit -v */
    REQUIRE(texres_context_create(&o, &ctx) == TEXRES_OK);
    texres_context_get_memory(ctx, &budget, NULL);
    CHECK(budget >= ((uint64_t)256 << 20) && budget <= ((uint64_t)64 << 30));
    REQUIRE(texres_scene_load(ctx, path_in(s), NULL, &scene) == TEXRES_OK);
    texres_context_get_memory(ctx, NULL, &peak);
    CHECK(peak > 0 && peak < 4096); /* the quad's arrays */
    texres_scene_release(scene);
    texres_context_release(ctx);

    /* Embree's BVH, through its memory monitor: a budget the mesh's arrays
     * fit (6 MiB for a grid of 400 x 400 vertices) and its BVH does not
     * fails the build in one line; with room for it, the BVH is counted */
    enum { GV = 400 };
    float *pos = malloc((size_t)GV * GV * 3 * sizeof *pos);
    uint32_t *idx = malloc((size_t)(GV - 1) * (GV - 1) * 6 * sizeof *idx);
    REQUIRE(pos && idx);
    size_t ni = 0;
    for (int y = 0; y < GV; y++)
        for (int x = 0; x < GV; x++) {
            float *p = pos + ((size_t)y * GV + (size_t)x) * 3;
            p[0] = (float)x / GV - 0.5f, p[1] = (float)y / GV - 0.5f, p[2] = 0.001f * (float)((x * 7 + y * 3) % 5);
            if (x + 1 < GV && y + 1 < GV) {
                uint32_t a = (uint32_t)(y * GV + x), b = a + 1, c = a + GV, d = c + 1;
                uint32_t t[6] = {a, b, d, a, d, c};
                memcpy(idx + ni, t, sizeof t);
                ni += 6;
            }
        }
    texres_mesh_desc md = {.name = "grid", .vertex_count = GV * GV, .positions = pos, .index_count = (uint32_t)ni,
                           .indices = idx, .material = -1};
    texres_estimate_options eo = {.size_mode = TEXRES_SIZE_GEOMETRIC};
    for (int room = 0; room < 2; room++) {
        o.limits.max_memory = room ? (uint64_t)256 << 20 : (uint64_t)8 << 20;
        REQUIRE(texres_context_create(&o, &ctx) == TEXRES_OK);
        REQUIRE(texres_scene_create(ctx, &scene) == TEXRES_OK);
        int mesh = -1;
        REQUIRE(texres_scene_add_mesh(scene, &md, &mesh) == TEXRES_OK);
        REQUIRE(texres_scene_add_instance(scene, mesh, NULL, NULL) == TEXRES_OK);
        texres_estimate *est = NULL;
        texres_result r = texres_estimate_run(scene, NULL, 0, &eo, &est);
        texres_context_get_memory(ctx, NULL, &peak);
        if (!room) {
            CHECK_EQ_INT(r, TEXRES_ERROR_LIMIT);
            const char *e = texres_context_error(ctx);
            CHECK(strncmp(e, "raytrace: its BVH (318402 triangles, ", 37) == 0 && strstr(e, " MiB built) needs ") &&
                  strstr(e, " MiB, over the --max-memory budget of 8 MiB ("));
        } else {
            CHECK_EQ_INT(r, TEXRES_OK);
            CHECK(peak > ((uint64_t)12 << 20)); /* the arrays and the BVH */
        }
        texres_estimate_release(est);
        texres_scene_release(scene);
        texres_context_release(ctx);
    }
    free(pos);
    free(idx);
}

/* ------------------------------------------------------------------ truncated images */

static void truncated_images(void)
{
    REQUIRE(write_flat_png("whole.png", 256, 256, 0));
    texres_context *ctx = make_ctx();
    REQUIRE(ctx);
    size_t n = 0;
    uint8_t *d = make_jpeg(ctx, 256, 256, &n);
    REQUIRE(d);
    REQUIRE(test_write_file(path_in("cut.jpg"), d, n / 2));
    texres__free(ctx, d);
    texres_context_release(ctx);
    /* noise, so that half the file is half the rows */
    {
        texres_context *c2 = make_ctx();
        REQUIRE(c2);
        texres__pixels px = {.width = 256, .height = 256, .channels = 3, .bytes_per_channel = 1};
        REQUIRE(texres__pixels_alloc(c2, &px, "p") == TEXRES_OK);
        uint32_t r = 7;
        for (size_t i = 0; i < 256 * 256 * 3; i++)
            ((uint8_t *)px.data)[i] = (uint8_t)((r = r * 1664525u + 1013904223u) >> 24);
        uint8_t *p = NULL;
        REQUIRE(texres__image_encode_png(c2, &px, "p", &p, &n) == TEXRES_OK);
        REQUIRE(test_write_file(path_in("cut.png"), p, n / 2));
        texres__free(c2, p);
        texres__pixels_free(c2, &px);
        texres_context_release(c2);
    }
    static const char *const images[2] = {"cut.png", "cut.jpg"};
    static const char *const errors[2] = {"texres: cut.png: bad PNG: truncated PNG data\n",
                                          "texres: cut.jpg: bad JPEG: premature end of JPEG data (truncated)\n"};
    static const char *const warnings[2] = {"texres: warning: cut.png: truncated PNG: the missing pixels are black\n",
                                            "texres: warning: cut.jpg: truncated JPEG: the missing part is grey\n"};
    for (int k = 0; k < 2; k++) {
        char name[32];
        snprintf(name, sizeof name, "trunc%d", k);
        const char *s = make_scene(name, NULL, NULL, NULL, images[k], NULL);
        REQUIRE(s);
        /* an error by default, for every command that decodes */
        expect_one_failure("estimate '%s' --quiet --json out.json --no-cache", s, errors[k]);
        expect_one_failure("bake '%s' -o baked --quiet --no-cache --width 64 --height 64", s, errors[k]);
        expect_one_failure("render '%s' -o out.png --spp 1 --width 32 --height 32", s, errors[k]);
        /* accepted with a warning naming it under --allow-truncated */
        char *err, args[512];
        snprintf(args, sizeof args, "estimate '%s' --quiet --json out.json --no-cache --allow-truncated", s);
        CHECK_EQ_INT(run_cli(args, &err, NULL), 0);
        CHECK_STR(err, warnings[k]);
        CHECK(exists(path_in("out.json")));
        snprintf(args, sizeof args, "bake '%s' -o baked --quiet --no-cache --width 64 --height 64 --allow-truncated", s);
        CHECK_EQ_INT(run_cli(args, &err, NULL), 0);
        CHECK(strstr(err, warnings[k] + 8) != NULL);
        CHECK(exists(path_in("baked")));
        snprintf(args, sizeof args, "render '%s' -o out.png --spp 1 --width 32 --height 32 --allow-truncated", s);
        CHECK_EQ_INT(run_cli(args, &err, NULL), 0);
        CHECK(strstr(err, warnings[k] + 8) != NULL);
        CHECK(exists(path_in("out.png")));
        remove(path_in("out.json"));
        remove(path_in("out.png"));
        test_remove_tree(path_in("baked"));
    }
}

/* ------------------------------------------------------------------ signals */

/* Starts `texres <args>` in the test folder, sends sig once the folder holds
 * a name with ".tmp." (or after `after` seconds), and returns its wait status. */
static int run_and_signal(const char *args, int sig, double after)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "cd '%s' && CI=true exec '%s' %s >/dev/null 2>err.txt", test_tmpdir(), TEXRES_CLI, args);
    pid_t pid = fork();
    if (pid == 0) {
        execl("/bin/sh", "sh", "-c", cmd, (char *)NULL);
        _exit(127);
    }
    if (pid < 0)
        return -1;
    struct timespec t0, t;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (;;) {
        clock_gettime(CLOCK_MONOTONIC, &t);
        double s = (double)(t.tv_sec - t0.tv_sec) + (double)(t.tv_nsec - t0.tv_nsec) * 1e-9;
        if ((after > 0 && s >= after) || (after <= 0 && strstr(listing(test_tmpdir()), ".tmp.")) || s > 60)
            break;
        int st;
        if (waitpid(pid, &st, WNOHANG) == pid)
            return st; /* finished first */
        struct timespec nap = {0, 2000000};
        nanosleep(&nap, NULL);
    }
    kill(pid, sig);
    int st = 0;
    waitpid(pid, &st, 0);
    return st;
}

static void signal_cleanup(void)
{
    REQUIRE(write_flat_png("large.png", 4096, 4096, 0));
    const char *s = make_scene("sig", NULL, NULL, NULL, "large.png", NULL);
    REQUIRE(s);
    char kept[4096];
    snprintf(kept, sizeof kept, "%s", listing(test_tmpdir()));
    static const int sigs[3] = {SIGTERM, SIGINT, SIGHUP};
    char args[512];
    snprintf(args, sizeof args, "bake '%s' -o baked --quiet --width 256 --height 256", s);
    for (int k = 0; k < 3; k++) {
        /* caught with its temporary folder half written */
        int st = run_and_signal(args, sigs[k], 0);
        CHECK(WIFSIGNALED(st) && WTERMSIG(st) == sigs[k]);
        CHECK_STR(listing(test_tmpdir()), kept);
    }
    /* estimate --json: whenever it is killed, no temporary is left and it
     * dies of the signal (or had finished) */
    snprintf(args, sizeof args, "estimate '%s' --quiet --json out.json --width 256 --height 256", s);
    for (int k = 0; k < 6; k++) {
        int st = run_and_signal(args, SIGTERM, 0.05 + 0.1 * k);
        CHECK((WIFSIGNALED(st) && WTERMSIG(st) == SIGTERM) || (WIFEXITED(st) && WEXITSTATUS(st) == 0));
        CHECK(strstr(listing(test_tmpdir()), ".tmp.") == NULL);
        /* a report is there whole (renamed into place) or not at all: killed
         * after the rename, the run still leaves the finished file */
        size_t n = 0;
        uint8_t *j = test_read_file(path_in("out.json"), &n);
        if (j) {
            while (n && (j[n - 1] == '\n' || j[n - 1] == ' '))
                n--;
            CHECK(j[0] == '{' && n && j[n - 1] == '}');
            free(j);
        }
        remove(path_in("out.json"));
    }
}

TEST_MAIN(TEST_CASE(zero_scale_node), TEST_CASE(singular_matrix), TEST_CASE(camera_far), TEST_CASE(api_transforms),
          TEST_CASE(huge_accessor), TEST_CASE(obj_mtl_map_before_newmtl), TEST_CASE(png_huge_chunk), TEST_CASE(png_chunk_limit),
          TEST_CASE(jpeg_truncated_big), TEST_CASE(exr_offset_overflow), TEST_CASE(exr_tiled_huge), TEST_CASE(exr_repeated_window),
          TEST_CASE(exr_attribute_sizes), TEST_CASE(exr_no_temp_files), TEST_CASE(hdr_env_bounded),
          TEST_CASE(memory_budget), TEST_CASE(truncated_images), TEST_CASE(signal_cleanup))
