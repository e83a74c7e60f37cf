/* Compressed meshes: KHR_draco_mesh_compression (the shared Box and Duck
 * Draco samples against their uncompressed versions: same triangles,
 * bounds within Draco's quantization, the median texel density within 5%;
 * corrupt Draco data refused with a clear error) and EXT_meshopt_compression
 * (a grid encoded here with meshoptimizer's own encoder, attributes,
 * octahedral normals and triangle indices, read back exactly; corrupt or
 * oversized streams refused; the bake copies the compressed buffer byte for
 * byte, also from a GLB whose BIN holds an image next to the compressed
 * streams). */
#include "harness.h"

#include "scene/scene.h"
#include "texres/texres.h"

#include <cjson/cJSON.h>
#include <sys/stat.h>
#include <sys/wait.h>
#ifdef TEXRES_TEST_MESHOPT
#include <meshoptimizer.h>
#endif

#if defined(__GNUC__) && !defined(__clang__) /* clang has no such warning */
#pragma GCC diagnostic ignored "-Wformat-truncation"
#endif

static texres_context *make_ctx(void)
{
    texres_context *ctx = NULL;
    texres_context_create(NULL, &ctx);
    return ctx;
}

static int sh(const char *cmd)
{
    int st = system(cmd);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* ------------------------------------------------------------------ Draco */

static void sample_paths(const char *model, const char *variant, char *out, size_t n)
{
    snprintf(out, n, "%s/conformance/samples/%s/%s/%s.gltf", test_shared_dir(), model, variant, model);
}

static void estimate_median(texres_scene *s, float out[2])
{
    texres_view v = {.width = 256, .height = 256};
    texres_estimate_options o = {.percentile = 50};
    texres_estimate *est = NULL;
    out[0] = out[1] = -1;
    if (texres_estimate_run(s, &v, 1, &o, &est) != TEXRES_OK)
        return;
    texres_texture_result r;
    if (texres_estimate_texture_count(est) > 0 && texres_estimate_get(est, 0, &r) == TEXRES_OK)
        out[0] = r.density[0], out[1] = r.density[1];
    texres_estimate_release(est);
}

static void draco_matches_uncompressed(void)
{
    const char *models[2] = {"Box", "Duck"};
    for (int m = 0; m < 2; m++) {
        char pd[1024], pu[1024];
        sample_paths(models[m], "glTF-Draco", pd, sizeof pd);
        sample_paths(models[m], "glTF", pu, sizeof pu);
        texres_context *ctx = make_ctx();
        texres_scene *sd = NULL, *su = NULL;
        texres_result rd = texres_scene_load(ctx, pd, NULL, &sd);
        if (rd != TEXRES_OK)
            fprintf(stderr, "%s\n", texres_context_error(ctx));
        REQUIRE(rd == TEXRES_OK);
        REQUIRE(texres_scene_load(ctx, pu, NULL, &su) == TEXRES_OK);
        texres_scene_stats a, b;
        texres_scene_get_stats(sd, &a);
        texres_scene_get_stats(su, &b);
        CHECK_EQ_INT(a.triangles, b.triangles);
        CHECK(a.triangles > 0);
        CHECK_EQ_INT(a.meshes, b.meshes);
        double ext = 0;
        for (int k = 0; k < 3; k++)
            ext = fmax(ext, b.bounds_max[k] - b.bounds_min[k]);
        for (int k = 0; k < 3; k++) { /* 11 to 14 quantization bits: within 1/1000 of the extent */
            CHECK_NEAR(a.bounds_min[k], b.bounds_min[k], ext * 1e-3);
            CHECK_NEAR(a.bounds_max[k], b.bounds_max[k], ext * 1e-3);
        }
        if (m == 1) { /* the Duck is textured: its UVs survive too */
            float da[2], db[2];
            estimate_median(sd, da);
            estimate_median(su, db);
            fprintf(stderr, "Duck median density: Draco %.1f x %.1f, uncompressed %.1f x %.1f\n", da[0], da[1], db[0],
                    db[1]);
            CHECK_REL(da[0], db[0], 0.05);
            CHECK_REL(da[1], db[1], 0.05);
        }
        texres_scene_release(sd);
        texres_scene_release(su);
        texres_context_release(ctx);
    }
}

/* The Box's Draco bytes zeroed (a copy in a temporary folder): one error
 * naming the file and the primitive, exit 1 from the CLI. */
static void draco_corrupt(void)
{
    const char *dir = test_tmpdir();
    char src[1024], cmd[4096], p[1024];
    snprintf(src, sizeof src, "%s/conformance/samples/Box/glTF-Draco", test_shared_dir());
    snprintf(cmd, sizeof cmd, "cp '%s/Box.gltf' '%s/Box.bin' '%s/'", src, src, dir);
    REQUIRE(sh(cmd) == 0);
    snprintf(p, sizeof p, "%s/Box.bin", dir);
    size_t n;
    uint8_t *d = test_read_file(p, &n);
    REQUIRE(d && n > 16);
    memset(d, 0, n);
    REQUIRE(test_write_file(p, d, n));
    free(d);
    snprintf(p, sizeof p, "%s/Box.gltf", dir);
    texres_context *ctx = make_ctx();
    texres_scene *s = NULL;
    CHECK_EQ_INT(texres_scene_load(ctx, p, NULL, &s), TEXRES_ERROR_INVALID_DATA);
    const char *msg = texres_context_error(ctx);
    fprintf(stderr, "%s\n", msg);
    CHECK(strstr(msg, "Box.gltf") && strstr(msg, "primitive") && strstr(msg, "Draco"));
    texres_context_release(ctx);
    snprintf(cmd, sizeof cmd, "'%s' estimate '%s' 2>'%s/err.txt' >/dev/null", TEXRES_CLI, p, dir);
    CHECK_EQ_INT(sh(cmd), 1);
}

/* ------------------------------------------------------------------ meshopt */

#ifdef TEXRES_TEST_MESHOPT
#define GN 9                     /* grid of GN x GN vertices */
#define NV (GN * GN)
#define NI ((GN - 1) * (GN - 1) * 6)

typedef struct grid {
    float pos_uv[NV][5];         /* interleaved: stride 20 */
    float normal[NV][4];
    uint32_t idx[NI];
    uint8_t comp[3][8192];       /* the compressed streams */
    size_t comp_n[3];
    int8_t oct[NV][4];
} grid;

static void grid_make(grid *g)
{
    for (int y = 0; y < GN; y++)
        for (int x = 0; x < GN; x++) {
            float *v = g->pos_uv[y * GN + x];
            v[0] = x * 0.25f - 1, v[1] = y * 0.25f - 1, v[2] = 0.1f * sinf((float)x) * cosf((float)y);
            v[3] = x / (float)(GN - 1), v[4] = 1 - y / (float)(GN - 1);
            float nx = 0.3f * cosf((float)x), ny = 0.2f * sinf((float)y), nz = 1;
            float l = sqrtf(nx * nx + ny * ny + nz * nz);
            float *nn = g->normal[y * GN + x];
            nn[0] = nx / l, nn[1] = ny / l, nn[2] = nz / l, nn[3] = 0;
        }
    int k = 0;
    for (int y = 0; y + 1 < GN; y++)
        for (int x = 0; x + 1 < GN; x++) {
            uint32_t a = (uint32_t)(y * GN + x), b = a + 1, c = a + GN, d = c + 1;
            uint32_t t[6] = {a, b, d, a, d, c};
            memcpy(g->idx + k, t, sizeof t);
            k += 6;
        }
    meshopt_encodeFilterOct(g->oct, NV, 4, 8, &g->normal[0][0]);
    g->comp_n[0] = meshopt_encodeVertexBuffer(g->comp[0], sizeof g->comp[0], g->pos_uv, NV, 20);
    g->comp_n[1] = meshopt_encodeVertexBuffer(g->comp[1], sizeof g->comp[1], g->oct, NV, 4);
    g->comp_n[2] = meshopt_encodeIndexBuffer(g->comp[2], sizeof g->comp[2], g->idx, NI);
}

/* Writes DIR/NAME: buffer 0 the compressed streams (c.bin, or the GLB's BIN
 * with the image t.png after them when glb), buffer 1 the fallback with no
 * data; a base colour texture t.png (256^2) when textured. */
static bool grid_write(const grid *g, const char *dir, const char *name, bool glb, bool textured,
                       size_t *out_comp_size)
{
    uint8_t bin[65536 + 300000];
    size_t off[4], n = 0;
    for (int s = 0; s < 3; s++) {
        off[s] = n;
        memcpy(bin + n, g->comp[s], g->comp_n[s]);
        n = (n + g->comp_n[s] + 3) & ~(size_t)3;
    }
    *out_comp_size = n;
    size_t png_n = 0;
    char p[1024];
    if (textured) {
        uint8_t *px = malloc(256 * 256 * 3);
        for (int i = 0; i < 256 * 256; i++)
            px[i * 3] = (uint8_t)i, px[i * 3 + 1] = (uint8_t)(i >> 8), px[i * 3 + 2] = 77;
        texres_context *ctx = make_ctx();
        texres_image img = {.width = 256, .height = 256, .channels = 3, .pixels = px};
        snprintf(p, sizeof p, "%s/t.png", dir);
        bool ok = texres_image_save_png(ctx, p, &img) == TEXRES_OK;
        texres_context_release(ctx);
        free(px);
        if (!ok)
            return false;
        if (glb) {
            uint8_t *d = test_read_file(p, &png_n);
            if (!d || png_n > 300000)
                return false;
            off[3] = n;
            memcpy(bin + n, d, png_n);
            n = (n + png_n + 3) & ~(size_t)3;
            free(d);
            unlink(p);
        }
    }
    char j[8192];
    int len = snprintf(j, sizeof j,
        "{\"asset\":{\"version\":\"2.0\"},"
        "\"extensionsUsed\":[\"EXT_meshopt_compression\",\"KHR_mesh_quantization\"],"
        "\"extensionsRequired\":[\"EXT_meshopt_compression\",\"KHR_mesh_quantization\"],"
        "\"buffers\":[{%s\"byteLength\":%zu},"
        "{\"byteLength\":%d,\"extensions\":{\"EXT_meshopt_compression\":{\"fallback\":true}}}],"
        "\"bufferViews\":["
        "{\"buffer\":1,\"byteOffset\":0,\"byteLength\":%d,\"byteStride\":20,\"target\":34962,"
        "\"extensions\":{\"EXT_meshopt_compression\":{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu,"
        "\"byteStride\":20,\"count\":%d,\"mode\":\"ATTRIBUTES\"}}},"
        "{\"buffer\":1,\"byteOffset\":%d,\"byteLength\":%d,\"byteStride\":4,\"target\":34962,"
        "\"extensions\":{\"EXT_meshopt_compression\":{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu,"
        "\"byteStride\":4,\"count\":%d,\"mode\":\"ATTRIBUTES\",\"filter\":\"OCTAHEDRAL\"}}},"
        "{\"buffer\":1,\"byteOffset\":%d,\"byteLength\":%d,\"target\":34963,"
        "\"extensions\":{\"EXT_meshopt_compression\":{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu,"
        "\"byteStride\":4,\"count\":%d,\"mode\":\"TRIANGLES\"}}}%s],"
        "\"accessors\":["
        "{\"bufferView\":0,\"componentType\":5126,\"count\":%d,\"type\":\"VEC3\",\"min\":[-1,-1,-0.1],\"max\":[1,1,0.1]},"
        "{\"bufferView\":0,\"byteOffset\":12,\"componentType\":5126,\"count\":%d,\"type\":\"VEC2\"},"
        "{\"bufferView\":1,\"componentType\":5120,\"normalized\":true,\"count\":%d,\"type\":\"VEC3\"},"
        "{\"bufferView\":2,\"componentType\":5125,\"count\":%d,\"type\":\"SCALAR\"}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":1,\"NORMAL\":2},"
        "\"indices\":3%s}]}],"
        "%s"
        "\"nodes\":[{\"mesh\":0},{\"camera\":0,\"translation\":[0,0,3]}],"
        "\"cameras\":[{\"type\":\"perspective\",\"perspective\":{\"yfov\":0.8,\"znear\":0.01}}],"
        "\"scenes\":[{\"nodes\":[0,1]}],\"scene\":0}",
        glb ? "" : "\"uri\":\"c.bin\",", n, NV * 20 + NV * 4 + NI * 4, NV * 20, off[0], g->comp_n[0], NV,
        NV * 20, NV * 4, off[1], g->comp_n[1], NV, NV * 24, NI * 4, off[2], g->comp_n[2], NI,
        glb && textured ? "" : "", NV, NV, NV, NI, textured ? ",\"material\":0" : "",
        !textured ? ""
        : glb ? "\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0}}}],"
                "\"textures\":[{\"source\":0}],\"images\":[{\"bufferView\":3,\"mimeType\":\"image/png\"}],"
              : "\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0}}}],"
                "\"textures\":[{\"source\":0}],\"images\":[{\"uri\":\"t.png\"}],");
    if (len <= 0 || (size_t)len >= sizeof j)
        return false;
    if (glb && textured) { /* the image's view, on buffer 0 */
        char view[160], *at = strstr(j, "}}}],\"accessors\"");
        if (!at)
            return false;
        snprintf(view, sizeof view, ",{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu}", off[3], png_n);
        at += 3;
        memmove(at + strlen(view), at, strlen(at) + 1);
        memcpy(at, view, strlen(view));
    }
    snprintf(p, sizeof p, "%s/%s", dir, name);
    if (!glb) {
        char bp[1024];
        snprintf(bp, sizeof bp, "%s/c.bin", dir);
        return test_write_file(p, j, strlen(j)) && test_write_file(bp, bin, n);
    }
    size_t jn = strlen(j), jp = (jn + 3) & ~(size_t)3, total = 12 + 8 + jp + 8 + n;
    uint8_t *f = calloc(1, total);
    uint32_t h[5] = {0x46546C67u, 2, (uint32_t)total, (uint32_t)jp, 0x4E4F534Au};
    memcpy(f, h, 20);
    memcpy(f + 20, j, jn);
    memset(f + 20 + jn, ' ', jp - jn);
    uint32_t bh[2] = {(uint32_t)n, 0x004E4942u};
    memcpy(f + 20 + jp, bh, 8);
    memcpy(f + 28 + jp, bin, n);
    bool ok = test_write_file(p, f, total);
    free(f);
    return ok;
}

static void meshopt_exact(void)
{
    static grid g;
    grid_make(&g);
    REQUIRE(g.comp_n[0] && g.comp_n[1] && g.comp_n[2]);
    const char *dir = test_tmpdir();
    size_t cn;
    REQUIRE(grid_write(&g, dir, "m.gltf", false, false, &cn));
    char p[1024];
    snprintf(p, sizeof p, "%s/m.gltf", dir);
    texres_context *ctx = make_ctx();
    texres_scene *s = NULL;
    texres_result r = texres_scene_load(ctx, p, NULL, &s);
    if (r != TEXRES_OK)
        fprintf(stderr, "%s\n", texres_context_error(ctx));
    REQUIRE(r == TEXRES_OK);
    REQUIRE(s->mesh_count == 1);
    const texres__mesh *m = &s->meshes[0];
    CHECK_EQ_INT(m->vertex_count, NV);
    CHECK_EQ_INT(m->triangle_count, NI / 3);
    REQUIRE(m->normals && m->uvs[0]);
    /* meshoptimizer's index codec keeps the triangles' order and winding
     * but may rotate each one's corners: find the rotation, then every
     * corner's position and UV must be the original's exactly */
    double nerr = 0;
    int unmatched = 0;
    for (int t = 0; t < NI / 3; t++) {
        int rot = -1;
        for (int ro = 0; ro < 3 && rot < 0; ro++) {
            bool same = true;
            for (int c = 0; c < 3; c++) {
                uint32_t a = m->indices[t * 3 + (c + ro) % 3], b = g.idx[t * 3 + c];
                for (int k = 0; k < 3; k++)
                    same = same && m->positions[a * 3 + k] == g.pos_uv[b][k];
                for (int k = 0; k < 2; k++)
                    same = same && m->uvs[0][a * 2 + k] == g.pos_uv[b][3 + k];
            }
            if (same)
                rot = ro;
        }
        if (rot < 0) {
            unmatched++;
            continue;
        }
        for (int c = 0; c < 3; c++) {
            uint32_t a = m->indices[t * 3 + (c + rot) % 3], b = g.idx[t * 3 + c];
            for (int k = 0; k < 3; k++)
                nerr = fmax(nerr, fabs(m->normals[a * 3 + k] - g.normal[b][k]));
        }
    }
    CHECK_EQ_INT(unmatched, 0);
    fprintf(stderr, "meshopt octahedral normals (8 bits): largest error %.4f\n", nerr);
    CHECK(nerr < 0.02); /* 8-bit octahedral: about 1/127 per component */
    texres_scene_release(s);
    texres_context_release(ctx);
}

/* A corrupt stream, a stream past its buffer and a decoded size the
 * compressed bytes cannot pay for: each one clear error, nothing read. */
static void meshopt_hostile(void)
{
    static grid g;
    grid_make(&g);
    const char *dir = test_tmpdir();
    char p[1024];
    snprintf(p, sizeof p, "%s/h.gltf", dir);
    size_t cn, n;
    for (int c = 0; c < 3; c++) {
        REQUIRE(grid_write(&g, dir, "h.gltf", false, false, &cn));
        if (c == 0) { /* the index stream's header byte (0xe1) broken */
            char bp[1024];
            snprintf(bp, sizeof bp, "%s/c.bin", dir);
            uint8_t *d = test_read_file(bp, &n);
            REQUIRE(d);
            size_t at = ((g.comp_n[0] + 3) & ~(size_t)3) + ((g.comp_n[1] + 3) & ~(size_t)3);
            d[at] = 0x00;
            REQUIRE(test_write_file(bp, d, n));
            free(d);
        } else {
            char *j = (char *)test_read_file(p, &n);
            REQUIRE(j);
            cJSON *root = cJSON_ParseWithLength(j, n);
            REQUIRE(root);
            if (c == 1) { /* the normals' compressed bytes run past buffer 0 */
                cJSON *v1 = cJSON_GetArrayItem(cJSON_GetObjectItem(root, "bufferViews"), 1);
                cJSON *mo = cJSON_GetObjectItem(cJSON_GetObjectItem(v1, "extensions"), "EXT_meshopt_compression");
                cJSON_ReplaceItemInObject(mo, "byteLength", cJSON_CreateNumber(999999));
            } else { /* the fallback claims 2^40 bytes, the view as much */
                cJSON *b1 = cJSON_GetArrayItem(cJSON_GetObjectItem(root, "buffers"), 1);
                cJSON_ReplaceItemInObject(b1, "byteLength", cJSON_CreateNumber(1099511627776.0 + NV * 4 + NI * 4));
                cJSON *v0 = cJSON_GetArrayItem(cJSON_GetObjectItem(root, "bufferViews"), 0);
                cJSON_ReplaceItemInObject(v0, "byteLength", cJSON_CreateNumber(1099511627760.0));
                cJSON *mo = cJSON_GetObjectItem(cJSON_GetObjectItem(v0, "extensions"), "EXT_meshopt_compression");
                cJSON_ReplaceItemInObject(mo, "count", cJSON_CreateNumber(1099511627760.0 / 20));
            }
            free(j);
            j = cJSON_PrintUnformatted(root);
            cJSON_Delete(root);
            REQUIRE(test_write_file(p, j, strlen(j)));
            free(j);
        }
        texres_context *ctx = make_ctx();
        texres_scene *s = NULL;
        texres_result r = texres_scene_load(ctx, p, NULL, &s);
        const char *msg = texres_context_error(ctx);
        fprintf(stderr, "case %d: %s\n", c, msg);
        CHECK(r == (c == 2 ? TEXRES_ERROR_LIMIT : TEXRES_ERROR_INVALID_DATA));
        CHECK(strstr(msg, "h.gltf") && strstr(msg, c == 0 ? "does not decode" : c == 1 ? "past buffer" : "limit"));
        CHECK(s == NULL);
        texres_context_release(ctx);
    }
}

/* The bake changes only images: the compressed streams are copied as they
 * are (a .gltf's c.bin byte for byte; a GLB's BIN rebuilt around the new
 * image with the streams' bytes identical and the extension's offsets moved
 * with them), and the bake reads back with the same triangles. */
static void meshopt_bake_keeps_streams(void)
{
    static grid g;
    grid_make(&g);
    for (int glb = 0; glb < 2; glb++) {
        char dir[600], out[700], cmd[4096], p[1024];
        snprintf(dir, sizeof dir, "%s/bk%d", test_tmpdir(), glb);
        mkdir(dir, 0777);
        size_t cn;
        const char *name = glb ? "m.glb" : "m.gltf";
        REQUIRE(grid_write(&g, dir, name, glb, true, &cn));
        snprintf(out, sizeof out, "%s/out", dir);
        snprintf(cmd, sizeof cmd, "'%s' bake '%s/%s' -o '%s' --width 48 --height 48 --quiet", TEXRES_CLI, dir, name,
                 out);
        REQUIRE(sh(cmd) == 0);
        snprintf(p, sizeof p, "%s/%s", out, name);
        texres_context *ctx = make_ctx();
        texres_scene *s = NULL;
        texres_result r = texres_scene_load(ctx, p, NULL, &s);
        if (r != TEXRES_OK)
            fprintf(stderr, "%s\n", texres_context_error(ctx));
        REQUIRE(r == TEXRES_OK);
        texres_scene_stats st;
        texres_scene_get_stats(s, &st);
        CHECK_EQ_INT(st.triangles, NI / 3);
        texres_texture_desc td;
        REQUIRE(texres_scene_get_texture(s, 0, &td) == TEXRES_OK);
        CHECK(td.width < 256); /* the image did shrink */
        CHECK(s->mesh_count == 1);
        /* the streams, where the (edited) extension says they are now */
        size_t n;
        uint8_t *d = test_read_file(p, &n);
        REQUIRE(d);
        const uint8_t *bin = d;
        const char *json = (const char *)d;
        size_t jn = n;
        if (glb) {
            uint32_t jl;
            memcpy(&jl, d + 12, 4);
            json = (const char *)d + 20, jn = jl, bin = d + 28 + jl;
        } else {
            char bp[1024];
            snprintf(bp, sizeof bp, "%s/c.bin", out);
            bin = test_read_file(bp, &n);
            REQUIRE(bin);
        }
        cJSON *root = cJSON_ParseWithLength(json, jn);
        REQUIRE(root);
        for (int v = 0; v < 3; v++) {
            cJSON *mo = cJSON_GetObjectItem(cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(root, "bufferViews"), v),
                                                                "extensions"),
                                            "EXT_meshopt_compression");
            REQUIRE(mo);
            cJSON *bo = cJSON_GetObjectItem(mo, "byteOffset");
            size_t o = bo ? (size_t)bo->valuedouble : 0, l = (size_t)cJSON_GetObjectItem(mo, "byteLength")->valuedouble;
            CHECK_EQ_INT(l, g.comp_n[v]);
            CHECK(memcmp(bin + o, g.comp[v], l) == 0);
        }
        cJSON_Delete(root);
        if (!glb)
            free((void *)bin);
        free(d);
        texres_scene_release(s);
        texres_context_release(ctx);
    }
}
#endif

TEST_MAIN(TEST_CASE(draco_matches_uncompressed), TEST_CASE(draco_corrupt)
#ifdef TEXRES_TEST_MESHOPT
          , TEST_CASE(meshopt_exact), TEST_CASE(meshopt_hostile), TEST_CASE(meshopt_bake_keeps_streams)
#endif
)
