/* glTF 2.0 reader (.gltf and .glb) on the document layer (gltfdoc.h): fills a texres scene with
 * one texture per glTF image (same index), every material (same index), one
 * mesh per triangle primitive, instances and perspective cameras of the chosen
 * scene. Invariant: nothing from the file is trusted — every index, length,
 * count and number is checked against what it refers to before it is used or
 * anything is allocated for it, and every error message starts with the path.
 *
 * Texture uri is the image's uri as written in the file (relative to the
 * glTF's folder, still percent-encoded); data-URI and bufferView images have
 * uri NULL and are named by the image's name or "image N". */
#include "scene.h"
#include "draco.h"
#include "gltfdoc.h"

#ifdef TEXRES_HAVE_MESHOPT
#include <meshoptimizer.h>
#endif
#include "uri.h"
#include "../image/image.h"
#include "../texture/generators.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

/* Most instances a file may make (each costs ~70 bytes); a few hundred bytes of
 * JSON can otherwise ask for billions through nodes x primitives. */
#define GLTF_MAX_INSTANCES ((size_t)1 << 22)
/* Bound on numbers that are positions, transforms and UV transforms. */
#define GLTF_BIG 1e30


typedef struct gl_buffer {
    uint64_t byte_length;
    const char *uri; /* NULL: the GLB BIN chunk */
    const uint8_t *data; /* NULL until loaded */
    uint8_t *owned;
    size_t mapped;   /* bytes of data mapped from its file (0: not mapped) */
} gl_buffer;

typedef struct gl_view {
    int buffer;
    uint64_t offset, length;
    uint32_t stride; /* 0: tightly packed */
    /* EXT_meshopt_compression: the compressed bytes (buffer, offset,
     * length), what they decode to (count elements of mo_stride bytes =
     * length), and the decoded bytes once read */
    bool meshopt;
    int mo_buffer, mo_mode, mo_filter;
    uint64_t mo_offset, mo_length, mo_count, mo_stride;
    uint8_t *decoded;
} gl_view;

typedef struct gl_accessor {
    int view; /* -1: zeros (plus sparse values) */
    uint64_t offset;
    int ctype, csize, ncomp;
    bool normalized;
    uint32_t count;
    uint64_t elem_size, stride;
    uint32_t sparse_count; /* 0: not sparse */
    int sparse_index_view, sparse_index_ctype;
    uint64_t sparse_index_offset;
    int sparse_value_view;
    uint64_t sparse_value_offset;
} gl_accessor;

typedef struct gl_node {
    const cJSON *json;
    int parent, mesh, camera;
    uint32_t depth;
    float local[16], world[16];
    bool has_matrix;
    float t[3], q[4], s[3]; /* rest TRS (without a matrix) */
} gl_node;

typedef struct gl_camera {
    bool perspective;
    float yfov;
    float xmag, ymag;             /* orthographic */
    const char *name;
} gl_camera;

typedef struct gltf {
    texres_context *ctx;
    texres_scene *scene;
    const char *path;
    texres__gltf_doc doc; /* the file: container, JSON, buffers */
    const char *dir;      /* doc.dir: the glTF's folder with a trailing '/', or "" */
    cJSON *root;          /* doc.root */
    cJSON **j_buffers, **j_views, **j_accessors, **j_images, **j_textures, **j_materials, **j_meshes, **j_nodes,
        **j_cameras, **j_scenes;
    int n_buffers, n_views, n_accessors, n_images, n_textures, n_materials, n_meshes, n_nodes, n_cameras, n_scenes,
        n_samplers, n_skins;
    gl_buffer *buffers;
    gl_view *views;
    gl_accessor *accessors;
    int *texture_image; /* per glTF texture: image index or -1 */
    int *prim_start;    /* per glTF mesh: first entry in prim_mesh */
    int *prim_mesh;     /* per primitive: scene mesh id, or -1 when skipped */
    int n_prims;
    gl_node *nodes;
    gl_camera *cameras;
    uint64_t total_triangles, total_vertices;
    int skipped_prims;  /* points, lines, no POSITION */
} gltf;

/* "<path>: <formatted>" */
static texres_result gerr(gltf *g, texres_result code, const char *fmt, ...) TEXRES__PRINTF(3, 4);
static texres_result gerr(gltf *g, texres_result code, const char *fmt, ...)
{
    char buf[TEXRES__ERROR_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    return texres__error(g->ctx, code, "%s: %s", g->path, buf);
}

/* "<path>: <what>: <the message a callee left>" */
static texres_result gwrap(gltf *g, texres_result code, const char *what)
{
    char inner[TEXRES__ERROR_MAX];
    snprintf(inner, sizeof inner, "%s", g->ctx->error);
    return texres__error(g->ctx, code, "%s: %s: %s", g->path, what, inner);
}

static texres_result oom(gltf *g) { return gerr(g, TEXRES_ERROR_OUT_OF_MEMORY, "out of memory"); }

/* ------------------------------------------------------------------ JSON access */

static const cJSON *jget(const cJSON *obj, const char *key) { return cJSON_GetObjectItemCaseSensitive(obj, key); }

static bool is_integer(const cJSON *v, double lo, double hi)
{
    if (!cJSON_IsNumber(v))
        return false;
    double d = v->valuedouble;
    return isfinite(d) && d == floor(d) && d >= lo && d <= hi;
}

/* Integer member in [lo, hi]; def when absent (an error when required). */
static texres_result j_int(gltf *g, const cJSON *obj, const char *key, const char *what, bool required, int64_t def,
                           int64_t lo, int64_t hi, int64_t *out)
{
    const cJSON *v = jget(obj, key);
    if (!v) {
        if (required)
            return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: %s is missing", what, key);
        *out = def;
        return TEXRES_OK;
    }
    if (!is_integer(v, (double)lo, (double)hi))
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: %s must be an integer in [%lld, %lld]", what, key,
                    (long long)lo, (long long)hi);
    *out = (int64_t)v->valuedouble;
    return TEXRES_OK;
}

static texres_result j_index_value(gltf *g, const cJSON *v, const char *key, const char *what, int count,
                                   const char *target, int *out);

/* Index member into an array of count elements named target; -1 when absent. */
static texres_result j_index(gltf *g, const cJSON *obj, const char *key, const char *what, bool required, int count,
                             const char *target, int *out)
{
    const cJSON *v = jget(obj, key);
    if (!v) {
        if (required)
            return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: %s is missing", what, key);
        *out = -1;
        return TEXRES_OK;
    }
    return j_index_value(g, v, key, what, count, target, out);
}

static texres_result j_index_value(gltf *g, const cJSON *v, const char *key, const char *what, int count,
                                   const char *target, int *out)
{
    if (!is_integer(v, -1e18, 1e18))
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: %s must be an integer index", what, key);
    if (v->valuedouble < 0 || v->valuedouble >= count)
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: %s %lld is out of range (%d %s)", what, key,
                    (long long)v->valuedouble, count, target);
    *out = (int)v->valuedouble;
    return TEXRES_OK;
}

static texres_result j_num(gltf *g, const cJSON *obj, const char *key, const char *what, double def, double lo,
                           double hi, float *out)
{
    const cJSON *v = jget(obj, key);
    if (!v) {
        *out = (float)def;
        return TEXRES_OK;
    }
    if (!cJSON_IsNumber(v) || !isfinite(v->valuedouble) || v->valuedouble < lo || v->valuedouble > hi)
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: %s must be a number in [%g, %g]", what, key, lo, hi);
    *out = (float)v->valuedouble;
    return TEXRES_OK;
}

/* Array member of exactly n numbers in [lo, hi]; out untouched when absent. */
static texres_result j_nums(gltf *g, const cJSON *obj, const char *key, const char *what, int n, double lo, double hi,
                            float *out)
{
    const cJSON *v = jget(obj, key);
    if (!v)
        return TEXRES_OK;
    if (!cJSON_IsArray(v) || cJSON_GetArraySize(v) != n)
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: %s must be an array of %d numbers", what, key, n);
    int i = 0;
    const cJSON *e;
    cJSON_ArrayForEach(e, v)
    {
        if (!cJSON_IsNumber(e) || !isfinite(e->valuedouble) || e->valuedouble < lo || e->valuedouble > hi)
            return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: %s[%d] must be a number in [%g, %g]", what, key, i, lo, hi);
        out[i++] = (float)e->valuedouble;
    }
    return TEXRES_OK;
}

static texres_result j_bool(gltf *g, const cJSON *obj, const char *key, const char *what, bool def, bool *out)
{
    const cJSON *v = jget(obj, key);
    if (!v) {
        *out = def;
        return TEXRES_OK;
    }
    if (!cJSON_IsBool(v))
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: %s must be true or false", what, key);
    *out = cJSON_IsTrue(v);
    return TEXRES_OK;
}

static texres_result j_str(gltf *g, const cJSON *obj, const char *key, const char *what, bool required,
                           const char **out)
{
    const cJSON *v = jget(obj, key);
    *out = NULL;
    if (!v) {
        if (required)
            return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: %s is missing", what, key);
        return TEXRES_OK;
    }
    if (!cJSON_IsString(v) || !v->valuestring)
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: %s must be a string", what, key);
    *out = v->valuestring;
    return TEXRES_OK;
}

/* Object member; NULL when absent. */
static texres_result j_obj(gltf *g, const cJSON *obj, const char *key, const char *what, const cJSON **out)
{
    const cJSON *v = obj ? jget(obj, key) : NULL;
    *out = NULL;
    if (!v)
        return TEXRES_OK;
    if (!cJSON_IsObject(v))
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: %s must be an object", what, key);
    *out = v;
    return TEXRES_OK;
}

static texres_result j_arr(gltf *g, const cJSON *obj, const char *key, const char *what, const cJSON **out)
{
    const cJSON *v = jget(obj, key);
    *out = NULL;
    if (!v)
        return TEXRES_OK;
    if (!cJSON_IsArray(v))
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: %s must be an array", what, key);
    *out = v;
    return TEXRES_OK;
}

/* A top-level array of objects as a table (cJSON arrays are lists: indexing
 * them one by one would be quadratic). */
static texres_result j_table(gltf *g, const char *key, cJSON ***out_items, int *out_count)
{
    const cJSON *arr;
    texres_result r = j_arr(g, g->root, key, "glTF", &arr);
    if (r != TEXRES_OK)
        return r;
    *out_items = NULL;
    *out_count = 0;
    if (!arr)
        return TEXRES_OK;
    int n = cJSON_GetArraySize(arr);
    if (n < 0 || n >= INT32_MAX)
        return gerr(g, TEXRES_ERROR_LIMIT, "%s: too many elements", key);
    cJSON **items = texres__calloc(g->ctx, (size_t)n + 1, sizeof *items);
    if (!items)
        return oom(g);
    int i = 0;
    cJSON *e;
    cJSON_ArrayForEach(e, arr)
    {
        if (!cJSON_IsObject(e)) {
            texres__free(g->ctx, items);
            return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s[%d] must be an object", key, i);
        }
        items[i++] = e;
    }
    *out_items = items;
    *out_count = n;
    return TEXRES_OK;
}

/* ------------------------------------------------------------------ asset */

static uint32_t rd_le32(const uint8_t *p)
{
    return (uint32_t)p[3] << 24 | (uint32_t)p[2] << 16 | (uint32_t)p[1] << 8 | p[0];
}

static bool extension_supported(const char *name)
{
    static const char *const known[] = {
        "KHR_texture_transform", "KHR_mesh_quantization", "KHR_texture_basisu", "EXT_texture_webp",
        "MSFT_texture_dds",      "KHR_lights_punctual",   "KHR_xmp_json_ld",    "KHR_animation_pointer",
    };
    if (strncmp(name, "KHR_materials_", 14) == 0)
        return true; /* only textures and factors are read; any shading model is fine */
#ifdef TEXRES_HAVE_DRACO
    if (strcmp(name, "KHR_draco_mesh_compression") == 0)
        return true;
#endif
#ifdef TEXRES_HAVE_MESHOPT
    if (strcmp(name, "EXT_meshopt_compression") == 0)
        return true;
#endif
    for (size_t i = 0; i < sizeof known / sizeof known[0]; i++)
        if (strcmp(name, known[i]) == 0)
            return true;
    return false;
}

static texres_result check_asset(gltf *g)
{
    texres_result r;
    const cJSON *asset, *req;
    const char *version, *min_version;
    TEXRES__TRY(j_obj(g, g->root, "asset", "glTF", &asset));
    if (!asset)
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "asset is missing (not a glTF file?)");
    TEXRES__TRY(j_str(g, asset, "version", "asset", true, &version));
    TEXRES__TRY(j_str(g, asset, "minVersion", "asset", false, &min_version));
    if (strncmp(version, "2.", 2) != 0)
        return gerr(g, TEXRES_ERROR_UNSUPPORTED, "glTF version %s (only 2.x is supported)", version);
    if (min_version && strcmp(min_version, "2.0") != 0)
        return gerr(g, TEXRES_ERROR_UNSUPPORTED, "glTF minVersion %s (only 2.0 is supported)", min_version);
    TEXRES__TRY(j_arr(g, g->root, "extensionsRequired", "glTF", &req));
    if (req) {
        const cJSON *e;
        cJSON_ArrayForEach(e, req)
        {
            if (!cJSON_IsString(e) || !e->valuestring)
                return gerr(g, TEXRES_ERROR_INVALID_DATA, "extensionsRequired must hold strings");
            if (!extension_supported(e->valuestring))
                return gerr(g, TEXRES_ERROR_UNSUPPORTED, "required extension %s is not supported", e->valuestring);
        }
    }
fail:
    return r;
}

/* ------------------------------------------------------------------ URIs and buffers */

/* Decodes "data:<mime>;base64,<data>". buffer: only the glTF buffer types. */
static texres_result decode_data_uri(gltf *g, const char *uri, const char *what, bool buffer, uint8_t **out,
                                     size_t *out_size)
{
    const char *mime;
    size_t mlen;
    texres_result r = texres__data_uri_decode(g->ctx, uri, out, out_size, &mime, &mlen);
    if (r != TEXRES_OK)
        return gwrap(g, r, what);
    if (buffer && !(mlen == 0 || (mlen == 24 && memcmp(mime, "application/octet-stream", 24) == 0) ||
                    (mlen == 23 && memcmp(mime, "application/gltf-buffer", 23) == 0))) {
        texres__free(g->ctx, *out);
        *out = NULL;
        return gerr(g, TEXRES_ERROR_UNSUPPORTED, "%s: data URI of type '%.*s' is not a buffer", what,
                    (int)(mlen > 64 ? 64 : mlen), mime);
    }
    return TEXRES_OK;
}

/* File path of a relative (or absolute-path) URI: percent-decoded, against the glTF's folder. */
static texres_result resolve_uri(gltf *g, const char *uri, const char *what, char **out_path)
{
    texres_result r = texres__uri_resolve(g->ctx, g->dir, uri, out_path);
    return r == TEXRES_OK ? r : gwrap(g, r, what);
}

static texres_result load_buffer(gltf *g, int bi)
{
    gl_buffer *b = &g->buffers[bi];
    if (b->data)
        return TEXRES_OK;
    char what[64];
    snprintf(what, sizeof what, "buffer %d", bi);
    const uint8_t *data;
    size_t size;
    texres_result r = TEXRES_ERROR_IO;
    /* an external file is mapped, not read: the accessors are copied out
     * of the page cache's pages directly (a scene's .bin is most of its
     * bytes); anything that cannot be mapped is read as before */
    if (b->uri && strncmp(b->uri, "data:", 5) != 0 && !g->doc.memory && b->byte_length > 0) {
        char *file = NULL;
        if (texres__uri_resolve(g->ctx, g->doc.dir, b->uri, &file) == TEXRES_OK &&
            texres__map_file(g->ctx, file, &data, &size) == TEXRES_OK) {
            b->mapped = size;
            r = TEXRES_OK;
        }
        texres__free(g->ctx, file);
    }
    if (r != TEXRES_OK && (r = texres__gltf_doc_buffer(&g->doc, bi, b->uri, what, &b->owned, &data, &size)) != TEXRES_OK)
        return r;
    if (size < b->byte_length)
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s holds %zu bytes, byteLength says %llu", what, size,
                    (unsigned long long)b->byte_length);
    b->data = data;
    return TEXRES_OK;
}

#ifdef TEXRES_HAVE_MESHOPT
/* EXT_meshopt_compression on a view: where the compressed bytes are and
 * what they decode to. The decoded size is the view's byteLength; it may be
 * at most 256 times the compressed bytes (meshoptimizer's codecs spend at
 * least 2 bits per 16 bytes) plus 64 KiB, so a file cannot ask for memory
 * its data does not pay for. */
static texres_result parse_meshopt(gltf *g, const cJSON *mo, const char *what, gl_view *v)
{
    static const char *const modes[] = {"ATTRIBUTES", "TRIANGLES", "INDICES"};
    static const char *const filters[] = {"NONE", "OCTAHEDRAL", "QUATERNION", "EXPONENTIAL"};
    texres_result r = TEXRES_OK;
    int64_t off, len, stride, count;
    const char *mode, *filter;
    TEXRES__TRY(j_index(g, mo, "buffer", what, true, g->n_buffers, "buffers", &v->mo_buffer));
    TEXRES__TRY(j_int(g, mo, "byteOffset", what, false, 0, 0, (int64_t)1 << 53, &off));
    TEXRES__TRY(j_int(g, mo, "byteLength", what, true, 0, 1, (int64_t)1 << 53, &len));
    TEXRES__TRY(j_int(g, mo, "byteStride", what, true, 0, 1, 256, &stride));
    TEXRES__TRY(j_int(g, mo, "count", what, true, 0, 1, (int64_t)1 << 53, &count));
    TEXRES__TRY(j_str(g, mo, "mode", what, true, &mode));
    TEXRES__TRY(j_str(g, mo, "filter", what, false, &filter));
    v->mo_mode = v->mo_filter = -1;
    for (int k = 0; k < 3; k++)
        if (strcmp(mode, modes[k]) == 0)
            v->mo_mode = k;
    for (int k = 0; k < 4; k++)
        if (!filter || strcmp(filter, filters[k]) == 0)
            v->mo_filter = filter ? k : 0;
    if (v->mo_mode < 0 || v->mo_filter < 0)
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: EXT_meshopt_compression mode '%.32s' filter '%.32s'", what,
                    mode, filter ? filter : "NONE");
    bool ok = v->mo_mode == 0 ? stride % 4 == 0 : (stride == 2 || stride == 4) && (v->mo_mode != 1 || count % 3 == 0);
    ok = ok && (v->mo_filter == 0 || v->mo_mode == 0) &&
         (v->mo_filter != 1 || stride == 4 || stride == 8) && (v->mo_filter != 2 || stride == 8);
    if (!ok)
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: EXT_meshopt_compression byteStride %lld, count %lld do not fit "
                    "mode %s", what, (long long)stride, (long long)count, mode);
    if ((uint64_t)count > v->length / (uint64_t)stride || (uint64_t)count * (uint64_t)stride != v->length)
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: EXT_meshopt_compression decodes to %lld x %lld bytes, "
                    "byteLength is %llu", what, (long long)count, (long long)stride, (unsigned long long)v->length);
    uint64_t blen = g->buffers[v->mo_buffer].byte_length;
    if ((uint64_t)off > blen || (uint64_t)len > blen - (uint64_t)off)
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: EXT_meshopt_compression bytes are past buffer %d", what,
                    v->mo_buffer);
    if (v->length > 256 * (uint64_t)len + 65536 || v->length > g->ctx->limits.max_file_bytes)
        return gerr(g, TEXRES_ERROR_LIMIT, "%s: %llu bytes from %lld compressed is over the limit", what,
                    (unsigned long long)v->length, (long long)len);
    v->meshopt = true;
    v->mo_offset = (uint64_t)off, v->mo_length = (uint64_t)len;
    v->mo_count = (uint64_t)count, v->mo_stride = (uint64_t)stride;
fail:
    return r;
}

static texres_result meshopt_decode(gltf *g, int vi)
{
    gl_view *v = &g->views[vi];
    texres_result r = load_buffer(g, v->mo_buffer);
    if (r != TEXRES_OK)
        return r;
    const uint8_t *src = g->buffers[v->mo_buffer].data + v->mo_offset;
    uint8_t *d = texres__alloc(g->ctx, (size_t)v->length + 1);
    if (!d)
        return oom(g);
    size_t n = (size_t)v->mo_count, s = (size_t)v->mo_stride, len = (size_t)v->mo_length;
    int rc = v->mo_mode == 0 ? meshopt_decodeVertexBuffer(d, n, s, src, len)
             : v->mo_mode == 1 ? meshopt_decodeIndexBuffer(d, n, s, src, len)
                               : meshopt_decodeIndexSequence(d, n, s, src, len);
    if (rc != 0) {
        texres__free(g->ctx, d);
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "bufferView %d: EXT_meshopt_compression data does not decode (%d)",
                    vi, rc);
    }
    if (v->mo_filter == 1)
        meshopt_decodeFilterOct(d, n, s);
    else if (v->mo_filter == 2)
        meshopt_decodeFilterQuat(d, n, s);
    else if (v->mo_filter == 3)
        meshopt_decodeFilterExp(d, n, s);
    v->decoded = d;
    return TEXRES_OK;
}
#endif

static texres_result parse_buffers(gltf *g)
{
    texres_result r = TEXRES_OK;
    g->buffers = texres__calloc(g->ctx, (size_t)g->n_buffers + 1, sizeof *g->buffers);
    g->views = texres__calloc(g->ctx, (size_t)g->n_views + 1, sizeof *g->views);
    if (!g->buffers || !g->views)
        return oom(g);
    char what[64];
    for (int i = 0; i < g->n_buffers; i++) {
        snprintf(what, sizeof what, "buffer %d", i);
        int64_t len = 0; /* set by j_int on success; initialized for -O3's maybe-uninitialized */
        TEXRES__TRY(j_int(g, g->j_buffers[i], "byteLength", what, true, 0, 1, (int64_t)1 << 53, &len));
        TEXRES__TRY(j_str(g, g->j_buffers[i], "uri", what, false, &g->buffers[i].uri));
        g->buffers[i].byte_length = (uint64_t)len;
    }
    for (int i = 0; i < g->n_views; i++) {
        snprintf(what, sizeof what, "bufferView %d", i);
        const cJSON *j = g->j_views[i];
        gl_view *v = &g->views[i];
        int64_t off, len, stride;
        TEXRES__TRY(j_index(g, j, "buffer", what, true, g->n_buffers, "buffers", &v->buffer));
        TEXRES__TRY(j_int(g, j, "byteOffset", what, false, 0, 0, (int64_t)1 << 53, &off));
        TEXRES__TRY(j_int(g, j, "byteLength", what, true, 0, 1, (int64_t)1 << 53, &len));
        TEXRES__TRY(j_int(g, j, "byteStride", what, false, 0, 4, 252, &stride));
        if (stride % 4 != 0)
            return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: byteStride %lld is not a multiple of 4", what,
                        (long long)stride);
        uint64_t blen = g->buffers[v->buffer].byte_length;
        if ((uint64_t)off > blen || (uint64_t)len > blen - (uint64_t)off)
            return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: bytes %lld..%lld are past buffer %d's %llu bytes", what,
                        (long long)off, (long long)(off + len), v->buffer, (unsigned long long)blen);
        v->offset = (uint64_t)off;
        v->length = (uint64_t)len;
        v->stride = (uint32_t)stride;
#ifdef TEXRES_HAVE_MESHOPT
        const cJSON *ext, *mo;
        TEXRES__TRY(j_obj(g, j, "extensions", what, &ext));
        TEXRES__TRY(j_obj(g, ext, "EXT_meshopt_compression", what, &mo));
        if (mo)
            TEXRES__TRY(parse_meshopt(g, mo, what, v));
#endif
    }
fail:
    return r;
}

/* The bytes of a buffer view (loads its buffer). */
static texres_result view_bytes(gltf *g, int vi, const uint8_t **out)
{
    const gl_view *v = &g->views[vi];
#ifdef TEXRES_HAVE_MESHOPT
    if (v->meshopt) { /* the fallback buffer may hold nothing: never read it */
        if (!v->decoded) {
            texres_result mr = meshopt_decode(g, vi);
            if (mr != TEXRES_OK)
                return mr;
        }
        *out = v->decoded;
        return TEXRES_OK;
    }
#endif
    texres_result r = load_buffer(g, v->buffer);
    if (r != TEXRES_OK)
        return r;
    *out = g->buffers[v->buffer].data + v->offset;
    return TEXRES_OK;
}

/* ------------------------------------------------------------------ accessors */

static int component_size(int ctype)
{
    switch (ctype) {
    case 5120:
    case 5121:
        return 1;
    case 5122:
    case 5123:
        return 2;
    case 5125:
    case 5126:
        return 4;
    default:
        return 0;
    }
}

static texres_result parse_accessors(gltf *g)
{
    static const struct {
        const char *name;
        int ncomp, columns;
    } types[] = {{"SCALAR", 1, 0}, {"VEC2", 2, 0}, {"VEC3", 3, 0}, {"VEC4", 4, 0},
                 {"MAT2", 4, 2},   {"MAT3", 9, 3}, {"MAT4", 16, 4}};
    texres_result r = TEXRES_OK;
    g->accessors = texres__calloc(g->ctx, (size_t)g->n_accessors + 1, sizeof *g->accessors);
    if (!g->accessors)
        return oom(g);
    /* An accessor without a bufferView is zeros the file does not pay for:
     * its bytes are held to a multiple of the data the file does carry. */
    uint64_t view_bytes = 0;
    for (int k = 0; k < g->n_views && view_bytes < ((uint64_t)1 << 50); k++)
        view_bytes += g->views[k].length; /* each at most 2^53 */
    char what[64];
    for (int i = 0; i < g->n_accessors; i++) {
        snprintf(what, sizeof what, "accessor %d", i);
        const cJSON *j = g->j_accessors[i];
        gl_accessor *a = &g->accessors[i];
        int64_t off, ctype, count;
        const char *type;
        TEXRES__TRY(j_index(g, j, "bufferView", what, false, g->n_views, "bufferViews", &a->view));
        TEXRES__TRY(j_int(g, j, "byteOffset", what, false, 0, 0, (int64_t)1 << 53, &off));
        TEXRES__TRY(j_int(g, j, "componentType", what, true, 0, 5120, 5126, &ctype));
        TEXRES__TRY(j_int(g, j, "count", what, true, 0, 1, UINT32_MAX, &count));
        TEXRES__TRY(j_bool(g, j, "normalized", what, false, &a->normalized));
        TEXRES__TRY(j_str(g, j, "type", what, true, &type));
        a->ctype = (int)ctype;
        a->csize = component_size(a->ctype);
        if (!a->csize)
            return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: componentType %d is not a glTF component type", what,
                        a->ctype);
        if (a->normalized && (a->ctype == 5125 || a->ctype == 5126))
            return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: normalized is not allowed for componentType %d", what,
                        a->ctype);
        int t = -1;
        for (int k = 0; k < (int)(sizeof types / sizeof types[0]); k++)
            if (strcmp(type, types[k].name) == 0)
                t = k;
        if (t < 0)
            return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: type '%.32s' is not a glTF accessor type", what, type);
        a->ncomp = types[t].ncomp;
        if (types[t].columns) { /* matrix columns start on 4-byte boundaries */
            uint64_t col = (uint64_t)types[t].columns * (uint64_t)a->csize;
            col = (col + 3) & ~(uint64_t)3;
            a->elem_size = col * (uint64_t)types[t].columns;
        } else {
            a->elem_size = (uint64_t)a->ncomp * (uint64_t)a->csize;
        }
        a->offset = (uint64_t)off;
        a->count = (uint32_t)count;
        if (a->view >= 0) {
            const gl_view *v = &g->views[a->view];
            a->stride = v->stride ? v->stride : a->elem_size;
            if (a->stride < a->elem_size)
                return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: byteStride %u is less than the element size %llu", what,
                            v->stride, (unsigned long long)a->elem_size);
            /* count <= 2^32, stride <= 252 and offset <= 2^53: no overflow */
            uint64_t end = a->offset + a->stride * (a->count - 1ull) + a->elem_size;
            if (end > v->length)
                return gerr(g, TEXRES_ERROR_INVALID_DATA,
                            "%s: %u elements from byte %llu need %llu bytes, bufferView %d has %llu", what, a->count,
                            (unsigned long long)a->offset, (unsigned long long)end, a->view,
                            (unsigned long long)v->length);
        } else {
            a->stride = a->elem_size;
            /* No data bounds it: zeros would be allocated for count elements. */
            if ((uint64_t)a->count * a->elem_size > g->ctx->limits.max_file_bytes ||
                (uint64_t)a->count * a->elem_size > 64 * view_bytes + 65536 ||
                (uint64_t)a->count > 3 * g->ctx->limits.max_triangles)
                return gerr(g, TEXRES_ERROR_LIMIT, "%s: %u elements without a bufferView is over the limit", what,
                            a->count);
            /* and what reading it would take (floats) to the memory budget */
            TEXRES__TRY(texres__budget_check(g->ctx, (uint64_t)a->count * (uint64_t)a->ncomp * 4, g->path,
                                             "%s (%u elements without a bufferView)", what, a->count));
        }
        const cJSON *sp;
        TEXRES__TRY(j_obj(g, j, "sparse", what, &sp));
        if (sp) {
            const cJSON *si, *sv;
            int64_t scount, ioff, voff, ictype;
            TEXRES__TRY(j_int(g, sp, "count", what, true, 0, 1, a->count, &scount));
            TEXRES__TRY(j_obj(g, sp, "indices", what, &si));
            TEXRES__TRY(j_obj(g, sp, "values", what, &sv));
            if (!si || !sv)
                return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: sparse needs indices and values", what);
            TEXRES__TRY(j_index(g, si, "bufferView", what, true, g->n_views, "bufferViews", &a->sparse_index_view));
            TEXRES__TRY(j_int(g, si, "byteOffset", what, false, 0, 0, (int64_t)1 << 53, &ioff));
            TEXRES__TRY(j_int(g, si, "componentType", what, true, 0, 5121, 5125, &ictype));
            TEXRES__TRY(j_index(g, sv, "bufferView", what, true, g->n_views, "bufferViews", &a->sparse_value_view));
            TEXRES__TRY(j_int(g, sv, "byteOffset", what, false, 0, 0, (int64_t)1 << 53, &voff));
            if (ictype != 5121 && ictype != 5123 && ictype != 5125)
                return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: sparse index componentType %lld", what,
                            (long long)ictype);
            a->sparse_count = (uint32_t)scount;
            a->sparse_index_ctype = (int)ictype;
            a->sparse_index_offset = (uint64_t)ioff;
            a->sparse_value_offset = (uint64_t)voff;
            uint64_t iend = a->sparse_index_offset + (uint64_t)scount * (uint64_t)component_size((int)ictype);
            uint64_t vend = a->sparse_value_offset + (uint64_t)scount * a->elem_size;
            if (iend > g->views[a->sparse_index_view].length || vend > g->views[a->sparse_value_view].length)
                return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: sparse data runs past its bufferView", what);
        }
    }
fail:
    return r;
}

static double read_component(const uint8_t *p, int ctype, bool normalized)
{
    switch (ctype) {
    case 5120: {
        double v = (int8_t)p[0];
        return normalized ? fmax(v / 127.0, -1.0) : v;
    }
    case 5121:
        return normalized ? p[0] / 255.0 : p[0];
    case 5122: {
        double v = (int16_t)(uint16_t)(p[0] | p[1] << 8);
        return normalized ? fmax(v / 32767.0, -1.0) : v;
    }
    case 5123: {
        double v = (uint16_t)(p[0] | p[1] << 8);
        return normalized ? v / 65535.0 : v;
    }
    case 5125:
        return rd_le32(p);
    default: {
        uint32_t u = rd_le32(p);
        float f;
        memcpy(&f, &u, sizeof f);
        return f;
    }
    }
}

/* Reads the first ncomp components of every element of an accessor, into
 * floats (outf) or unsigned integers (outu), count*ncomp of them. */
static texres_result read_accessor(gltf *g, int ai, int ncomp, float *outf, uint32_t *outu)
{
    const gl_accessor *a = &g->accessors[ai];
    texres_result r;
    size_t n = (size_t)a->count * (size_t)ncomp;
    if (a->view < 0) {
        if (outf)
            memset(outf, 0, n * sizeof *outf);
        else
            memset(outu, 0, n * sizeof *outu);
    }
    const uint16_t one = 1;
    bool little = *(const uint8_t *)&one == 1;
    if (a->view >= 0 && little && ((outf && a->ctype == 5126) || (outu && a->ctype == 5125))) {
        /* the common case, 32-bit floats or indices as stored: copies */
        const uint8_t *base;
        if ((r = view_bytes(g, a->view, &base)) != TEXRES_OK)
            return r;
        base += a->offset;
        uint8_t *out = outf ? (uint8_t *)outf : (uint8_t *)outu;
        size_t row = (size_t)ncomp * 4;
        if (a->stride == row)
            memcpy(out, base, n * 4);
        else
            for (uint32_t i = 0; i < a->count; i++)
                memcpy(out + (size_t)i * row, base + (size_t)i * a->stride, row);
    } else if (a->view >= 0 && outu && a->ctype == 5123) {
        const uint8_t *base;
        if ((r = view_bytes(g, a->view, &base)) != TEXRES_OK)
            return r;
        base += a->offset;
        for (uint32_t i = 0; i < a->count; i++) {
            const uint8_t *e = base + (size_t)i * a->stride;
            for (int c = 0; c < ncomp; c++)
                outu[(size_t)i * ncomp + c] = (uint32_t)(e[2 * c] | e[2 * c + 1] << 8);
        }
    } else if (a->view >= 0) {
        const uint8_t *base;
        if ((r = view_bytes(g, a->view, &base)) != TEXRES_OK)
            return r;
        base += a->offset;
        for (uint32_t i = 0; i < a->count; i++) {
            const uint8_t *e = base + (size_t)i * a->stride;
            for (int c = 0; c < ncomp; c++) {
                double v = read_component(e + (size_t)c * (size_t)a->csize, a->ctype, a->normalized);
                if (outf)
                    outf[(size_t)i * ncomp + c] = (float)v;
                else
                    outu[(size_t)i * ncomp + c] = (uint32_t)v;
            }
        }
    }
    if (a->sparse_count) {
        const uint8_t *idx, *val;
        if ((r = view_bytes(g, a->sparse_index_view, &idx)) != TEXRES_OK ||
            (r = view_bytes(g, a->sparse_value_view, &val)) != TEXRES_OK)
            return r;
        idx += a->sparse_index_offset;
        val += a->sparse_value_offset;
        int isize = component_size(a->sparse_index_ctype);
        uint64_t prev = 0;
        for (uint32_t k = 0; k < a->sparse_count; k++) {
            uint64_t at = (uint64_t)read_component(idx + (size_t)k * isize, a->sparse_index_ctype, false);
            if (at >= a->count || (k > 0 && at <= prev))
                return gerr(g, TEXRES_ERROR_INVALID_DATA,
                            "accessor %d: sparse index %llu is out of range or not increasing", ai,
                            (unsigned long long)at);
            prev = at;
            const uint8_t *e = val + (size_t)k * a->elem_size;
            for (int c = 0; c < ncomp; c++) {
                double v = read_component(e + (size_t)c * (size_t)a->csize, a->ctype, a->normalized);
                if (outf)
                    outf[at * ncomp + c] = (float)v;
                else
                    outu[at * ncomp + c] = (uint32_t)v;
            }
        }
    }
    if (outf)
        for (size_t i = 0; i < n; i++)
            if (!isfinite(outf[i]) || fabsf(outf[i]) > (float)GLTF_BIG)
                return gerr(g, TEXRES_ERROR_INVALID_DATA, "accessor %d: element %zu is not a finite number", ai,
                            i / (size_t)ncomp);
    return TEXRES_OK;
}

/* A float attribute: the accessor must have type VECn with n == ncomp and count elements. */
static texres_result read_attribute(gltf *g, int ai, int ncomp, uint32_t count, const char *what, const char *attr,
                                    float **out)
{
    const gl_accessor *a = &g->accessors[ai];
    if (a->ncomp != ncomp || a->elem_size > (uint64_t)ncomp * 4)
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: %s accessor %d must be a VEC%d", what, attr, ai, ncomp);
    if (a->count != count)
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: %s accessor %d has %u elements, POSITION has %u", what, attr, ai,
                    a->count, count);
    /* read_accessor writes every element: only the padding float needs zeroing */
    size_t nf = (size_t)count * (size_t)ncomp;
    texres_result rb = texres__budget_check(g->ctx, ((uint64_t)nf + 1) * 4, g->path, "%s: %s accessor %d (%u elements)",
                                            what, attr, ai, count);
    if (rb != TEXRES_OK)
        return rb;
    float *f = texres__alloc(g->ctx, (nf + 1) * sizeof *f);
    if (!f)
        return oom(g);
    f[nf] = 0;
    texres_result r = read_accessor(g, ai, ncomp, f, NULL);
    if (r != TEXRES_OK) {
        texres__free(g->ctx, f);
        return r;
    }
    *out = f;
    return TEXRES_OK;
}

#ifdef TEXRES_HAVE_DRACO
/* KHR_draco_mesh_compression: the primitive's bufferView decoded once; its
 * point count must be the POSITION accessor's count (the spec's rule, and
 * what bounds the arrays here). */
static texres_result draco_open(gltf *g, const cJSON *ext, const char *what, uint32_t nv, texres__draco_mesh **out,
                                uint32_t *out_faces)
{
    texres_result r = TEXRES_OK;
    int view;
    const cJSON *attrs;
    TEXRES__TRY(j_index(g, ext, "bufferView", what, true, g->n_views, "bufferViews", &view));
    TEXRES__TRY(j_obj(g, ext, "attributes", what, &attrs));
    if (!attrs)
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: KHR_draco_mesh_compression has no attributes", what);
    const uint8_t *data;
    TEXRES__TRY(view_bytes(g, view, &data));
    uint32_t points = 0, faces = 0;
    const char *why = texres__draco_decode(data, (size_t)g->views[view].length, out, &points, &faces);
    if (why)
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: bufferView %d: %s", what, view, why);
    if (points != nv) {
        texres__draco_release(*out);
        *out = NULL;
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: the Draco data has %u points, the POSITION accessor %u", what,
                    points, nv);
    }
    if ((uint64_t)faces > g->ctx->limits.max_triangles) {
        texres__draco_release(*out);
        *out = NULL;
        return gerr(g, TEXRES_ERROR_LIMIT, "%s: %u Draco faces are over the limit", what, faces);
    }
    *out_faces = faces;
fail:
    return r;
}

/* One attribute of a Draco primitive, by the id the extension maps attr to. */
static texres_result draco_attribute(gltf *g, const texres__draco_mesh *m, const cJSON *ext, const char *attr,
                                     int ncomp, uint32_t count, const char *what, float **out)
{
    texres_result r = TEXRES_OK;
    int64_t id = 0; /* set by j_int (required); gcc -O3 cannot see it */
    TEXRES__TRY(j_int(g, jget(ext, "attributes"), attr, what, true, 0, 0, UINT32_MAX, &id));
    size_t nf = (size_t)count * (size_t)ncomp;
    float *f = texres__alloc(g->ctx, (nf + 1) * sizeof *f);
    if (!f)
        return oom(g);
    f[nf] = 0;
    const char *why = texres__draco_attribute(m, (uint32_t)id, ncomp, f);
    if (why) {
        texres__free(g->ctx, f);
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: Draco %s (id %lld): %s", what, attr, (long long)id, why);
    }
    *out = f;
fail:
    return r;
}
#endif

/* ------------------------------------------------------------------ extras.texres */

static bool is_absolute(const char *p) { return p[0] == '/'; }

/* Adds the procedural texture that a glTF image's extras.texres describes,
 * {"procedural": NAME, "params": {KEY: number | string | [numbers]},
 * "size": [W, H]}: the built-in generator NAME, its parameters (paths made
 * relative to dir, the glTF's folder), reference size W x H (0 x 0 when
 * absent). preview_uri (may be NULL) is kept as the texture's uri but never
 * opened. Errors are "extras.texres...: <why>" for the caller to prefix.
 * The reader owns this (texture/ only makes pixels; it never calls back
 * into the scene). */
static texres_result add_procedural(texres_scene *scene, const cJSON *jt, const char *dir, const char *preview_uri,
                                    const char *name, int file_index)
{
    texres_context *ctx = scene->ctx;
    texres_result r = TEXRES_OK;
    texres_param params[TEXRES__MAX_PARAMS];
    char *texts[TEXRES__MAX_PARAMS] = {0};
    int n = 0;
    const cJSON *jg = cJSON_GetObjectItemCaseSensitive(jt, "procedural");
    if (!cJSON_IsObject(jt) || !cJSON_IsString(jg))
        return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "extras.texres: expected {\"procedural\": NAME, ...}");
    const texres__generator *g = texres__generator_find(jg->valuestring);
    if (!g)
        return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "extras.texres: no generator named '%.64s'",
                             jg->valuestring);
    int size[2] = {0, 0};
    const cJSON *js = cJSON_GetObjectItemCaseSensitive(jt, "size");
    if (js) {
        if (!cJSON_IsArray(js) || cJSON_GetArraySize(js) != 2)
            return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "extras.texres.size: expected [W, H]");
        for (int k = 0; k < 2; k++) {
            const cJSON *e = cJSON_GetArrayItem(js, k);
            if (!cJSON_IsNumber(e) || !(e->valuedouble >= 1) || e->valuedouble > ctx->limits.max_image_side ||
                e->valuedouble != floor(e->valuedouble))
                return texres__error(ctx, TEXRES_ERROR_INVALID_DATA,
                                     "extras.texres.size: expected two whole numbers in 1..%u",
                                     (unsigned)ctx->limits.max_image_side);
            size[k] = (int)e->valuedouble;
        }
    }
    const cJSON *jp = cJSON_GetObjectItemCaseSensitive(jt, "params");
    if (jp && !cJSON_IsObject(jp))
        return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "extras.texres.params: expected an object");
    const cJSON *e;
    cJSON_ArrayForEach(e, jp)
    {
        if (n == TEXRES__MAX_PARAMS) {
            r = texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "extras.texres.params: too many parameters");
            goto fail;
        }
        const texres__pspec *spec = NULL;
        for (int i = 0; i < g->param_count; i++)
            if (e->string && strcmp(g->params[i].info.name, e->string) == 0)
                spec = &g->params[i];
        char buf[256];
        buf[0] = 0;
        if (cJSON_IsNumber(e)) {
            snprintf(buf, sizeof buf, "%.17g", e->valuedouble);
        } else if (cJSON_IsBool(e)) {
            snprintf(buf, sizeof buf, "%d", cJSON_IsTrue(e) ? 1 : 0);
        } else if (cJSON_IsArray(e) && cJSON_GetArraySize(e) <= 4) {
            const cJSON *c;
            size_t o = 0;
            cJSON_ArrayForEach(c, e)
            {
                if (!cJSON_IsNumber(c)) {
                    buf[0] = 0, o = 0;
                    break;
                }
                o += (size_t)snprintf(buf + o, sizeof buf - o, "%s%.9g", o ? "," : "", c->valuedouble);
            }
            if (!o) {
                r = texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "extras.texres.params.%.64s: expected numbers",
                                  e->string ? e->string : "");
                goto fail;
            }
        } else if (!cJSON_IsString(e)) {
            r = texres__error(ctx, TEXRES_ERROR_INVALID_DATA,
                              "extras.texres.params.%.64s: expected a number, a string or an array of numbers",
                              e->string ? e->string : "");
            goto fail;
        }
        const char *value = cJSON_IsString(e) ? e->valuestring : buf;
        /* Paths are relative to the glTF file, as its uris are. */
        bool rel = spec && spec->type == TEXRES__P_PATH && *value && !is_absolute(value) && dir && *dir;
        size_t len = strlen(value) + (rel ? strlen(dir) : 0);
        texts[n] = texres__alloc(ctx, len + 1);
        if (!texts[n]) {
            r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "out of memory");
            goto fail;
        }
        snprintf(texts[n], len + 1, "%s%s", rel ? dir : "", value);
        params[n].key = e->string ? e->string : "";
        params[n].value = texts[n];
        n++;
    }
    texres_texture_desc desc = {
        .source = TEXRES_SOURCE_PROCEDURAL,
        .name = name,
        .uri = preview_uri,
        .width = size[0],
        .height = size[1],
        .channels = 4,
        .bytes_per_channel = 1,
        .generator = g->name,
        .params = params,
        .param_count = n,
    };
    r = texres__scene_add_texture_indexed(scene, &desc, file_index, NULL);
fail:
    for (int i = 0; i < n + 1 && i < TEXRES__MAX_PARAMS; i++)
        texres__free(ctx, texts[i]);
    return r;
}

/* ------------------------------------------------------------------ images, textures */

static texres_result load_images(gltf *g)
{
    texres_result r = TEXRES_OK;
    char what[64], label[64];
    char *file = NULL;
    uint8_t *bytes = NULL;
    for (int i = 0; i < g->n_images; i++) {
        const cJSON *j = g->j_images[i];
        snprintf(what, sizeof what, "image %d", i);
        snprintf(label, sizeof label, "image %d", i);
        const char *uri, *name, *mime;
        int view;
        TEXRES__TRY(j_str(g, j, "uri", what, false, &uri));
        TEXRES__TRY(j_str(g, j, "name", what, false, &name));
        TEXRES__TRY(j_str(g, j, "mimeType", what, false, &mime));
        TEXRES__TRY(j_index(g, j, "bufferView", what, false, g->n_views, "bufferViews", &view));
        /* extras.texres: a procedural texture made by a built-in generator at
         * the size the estimate picks; a uri is only a preview, not opened. */
        const cJSON *jx = jget(j, "extras");
        const cJSON *jt = cJSON_IsObject(jx) ? jget(jx, "texres") : NULL;
        if (jt) {
            const char *preview = uri && strncmp(uri, "data:", 5) != 0 ? uri : NULL;
            r = add_procedural(g->scene, jt, g->dir, preview, preview ? preview : name ? name : label,
                                              i);
            if (r != TEXRES_OK) {
                r = gwrap(g, r, what);
                goto fail;
            }
            continue;
        }
        texres_texture_desc desc = {.source = TEXRES_SOURCE_IMAGE};
        texres__image_info info = {0};
        texres_result pr;
        const uint8_t *src_bytes = NULL, *src_view = NULL; /* encoded pixels kept for decoding stages */
        size_t src_size = 0;
        if (uri && strncmp(uri, "data:", 5) == 0) {
            size_t size;
            TEXRES__TRY(decode_data_uri(g, uri, what, false, &bytes, &size));
            pr = texres__image_probe(g->ctx, bytes, size, "data URI", &info);
            src_bytes = bytes;
            src_size = size;
            desc.name = name ? name : label;
        } else if (uri && g->doc.memory) {
            /* the resolver's bytes, kept as the texture's source (there is no file) */
            size_t size;
            TEXRES__TRY(texres__gltf_doc_external(&g->doc, uri, what, &bytes, &size));
            pr = texres__image_probe(g->ctx, bytes, size, uri, &info);
            src_bytes = bytes;
            src_size = size;
            desc.name = uri;
            desc.uri = uri;
        } else if (uri) {
            TEXRES__TRY(resolve_uri(g, uri, what, &file));
            pr = texres__image_probe_file(g->ctx, file, &info);
            desc.name = uri;
            desc.uri = uri;
        } else if (view >= 0) {
            const uint8_t *data;
            TEXRES__TRY(view_bytes(g, view, &data));
            char vname[32];
            snprintf(vname, sizeof vname, "bufferView %d", view);
            pr = texres__image_probe(g->ctx, data, (size_t)g->views[view].length, vname, &info);
            src_view = data;
            src_size = (size_t)g->views[view].length;
            desc.name = name ? name : label;
        } else {
            r = gerr(g, TEXRES_ERROR_INVALID_DATA, "%s has neither uri nor bufferView", what);
            goto fail;
        }
        if (pr == TEXRES_ERROR_UNSUPPORTED) {
            /* A format we cannot size (DDS, AVIF, ...): the estimate treats it as unknown. */
            texres__log(g->ctx, TEXRES_LOG_WARNING, "%s: %s: %s; its size is unknown", g->path, what, g->ctx->error);
        } else if (pr != TEXRES_OK) {
            r = gwrap(g, pr, what);
            goto fail;
        } else {
            desc.width = info.width;
            desc.height = info.height;
            desc.channels = info.channels;
            desc.bytes_per_channel = info.bytes_per_channel;
        }
        int id;
        r = texres__scene_add_texture_indexed(g->scene, &desc, i, &id);
        if (r == TEXRES_OK)
            r = texres__scene_texture_set_source(g->scene, id, file, src_bytes ? src_bytes : src_view, src_size);
        if (r != TEXRES_OK) {
            r = gwrap(g, r, what);
            goto fail;
        }
        texres__free(g->ctx, file);
        texres__free(g->ctx, bytes);
        file = NULL;
        bytes = NULL;
    }
fail:
    texres__free(g->ctx, file);
    texres__free(g->ctx, bytes);
    return r;
}

static texres_result parse_textures(gltf *g)
{
    static const char *const image_exts[] = {"EXT_texture_webp", "KHR_texture_basisu", "MSFT_texture_dds"};
    texres_result r = TEXRES_OK;
    g->texture_image = texres__calloc(g->ctx, (size_t)g->n_textures + 1, sizeof *g->texture_image);
    if (!g->texture_image)
        return oom(g);
    char what[64];
    for (int i = 0; i < g->n_textures; i++) {
        const cJSON *j = g->j_textures[i], *ext;
        snprintf(what, sizeof what, "texture %d", i);
        int source, sampler;
        TEXRES__TRY(j_index(g, j, "source", what, false, g->n_images, "images", &source));
        TEXRES__TRY(j_index(g, j, "sampler", what, false, g->n_samplers, "samplers", &sampler));
        TEXRES__TRY(j_obj(g, j, "extensions", what, &ext));
        for (size_t k = 0; k < sizeof image_exts / sizeof image_exts[0]; k++) {
            const cJSON *e;
            int s;
            TEXRES__TRY(j_obj(g, ext, image_exts[k], what, &e));
            if (!e)
                continue;
            TEXRES__TRY(j_index(g, e, "source", what, false, g->n_images, "images", &s));
            if (source < 0)
                source = s;
        }
        g->texture_image[i] = source;
    }
fail:
    return r;
}

/* ------------------------------------------------------------------ materials */

/* Where a textureInfo lives: parent NULL is the material itself, a name
 * starting with "KHR_" is material.extensions.<name>, else material.<name>. */
static const struct {
    const char *parent, *key;
    texres_kind kind;
} slot_table[] = {
    {"pbrMetallicRoughness", "baseColorTexture", TEXRES_KIND_BASE_COLOR},
    {"pbrMetallicRoughness", "metallicRoughnessTexture", TEXRES_KIND_METALLIC_ROUGHNESS},
    {NULL, "normalTexture", TEXRES_KIND_NORMAL},
    {NULL, "occlusionTexture", TEXRES_KIND_OCCLUSION},
    {NULL, "emissiveTexture", TEXRES_KIND_EMISSIVE},
    {"KHR_materials_transmission", "transmissionTexture", TEXRES_KIND_TRANSMISSION},
    {"KHR_materials_volume", "thicknessTexture", TEXRES_KIND_THICKNESS},
    {"KHR_materials_clearcoat", "clearcoatTexture", TEXRES_KIND_CLEARCOAT},
    {"KHR_materials_clearcoat", "clearcoatRoughnessTexture", TEXRES_KIND_CLEARCOAT_ROUGHNESS},
    {"KHR_materials_clearcoat", "clearcoatNormalTexture", TEXRES_KIND_CLEARCOAT_NORMAL},
    {"KHR_materials_sheen", "sheenColorTexture", TEXRES_KIND_SHEEN_COLOR},
    {"KHR_materials_sheen", "sheenRoughnessTexture", TEXRES_KIND_SHEEN_ROUGHNESS},
    {"KHR_materials_specular", "specularTexture", TEXRES_KIND_SPECULAR},
    {"KHR_materials_specular", "specularColorTexture", TEXRES_KIND_SPECULAR_COLOR},
    {"KHR_materials_iridescence", "iridescenceTexture", TEXRES_KIND_IRIDESCENCE},
    {"KHR_materials_iridescence", "iridescenceThicknessTexture", TEXRES_KIND_IRIDESCENCE_THICKNESS},
    {"KHR_materials_anisotropy", "anisotropyTexture", TEXRES_KIND_ANISOTROPY},
    {"KHR_materials_diffuse_transmission", "diffuseTransmissionTexture", TEXRES_KIND_DIFFUSE_TRANSMISSION},
    {"KHR_materials_diffuse_transmission", "diffuseTransmissionColorTexture",
     TEXRES_KIND_DIFFUSE_TRANSMISSION_COLOR},
    /* the specular-glossiness workflow: diffuse is base colour, specular (RGB, sRGB) the specular colour */
    {"KHR_materials_pbrSpecularGlossiness", "diffuseTexture", TEXRES_KIND_BASE_COLOR},
    {"KHR_materials_pbrSpecularGlossiness", "specularGlossinessTexture", TEXRES_KIND_SPECULAR_COLOR},
};

static texres_result material_slot(gltf *g, int mi, const char *mname, const cJSON *parent, const char *key,
                                   texres_kind kind, texres_material_desc *md)
{
    texres_result r;
    const cJSON *info, *ext, *tt;
    char what[96];
    snprintf(what, sizeof what, "material %d", mi);
    TEXRES__TRY(j_obj(g, parent, key, what, &info));
    snprintf(what, sizeof what, "material %d %s", mi, key);
    if (!info)
        return TEXRES_OK;
    int tex;
    int64_t texcoord;
    TEXRES__TRY(j_index(g, info, "index", what, true, g->n_textures, "textures", &tex));
    TEXRES__TRY(j_int(g, info, "texCoord", what, false, 0, 0, INT32_MAX, &texcoord));
    texres_texture_slot sl = {.texture = -1, .kind = kind, .scale = {1, 1}, .strength = 1};
    if (kind == TEXRES_KIND_NORMAL || kind == TEXRES_KIND_CLEARCOAT_NORMAL)
        TEXRES__TRY(j_num(g, info, "scale", what, 1, -GLTF_BIG, GLTF_BIG, &sl.strength));
    else if (kind == TEXRES_KIND_OCCLUSION)
        TEXRES__TRY(j_num(g, info, "strength", what, 1, 0, 1, &sl.strength));
    if (sl.strength == 0)
        sl.strength = 1e-6f; /* 0 would read as the default, 1 */
    TEXRES__TRY(j_obj(g, info, "extensions", what, &ext));
    TEXRES__TRY(j_obj(g, ext, "KHR_texture_transform", what, &tt));
    if (tt) {
        TEXRES__TRY(j_nums(g, tt, "offset", what, 2, -GLTF_BIG, GLTF_BIG, sl.offset));
        TEXRES__TRY(j_num(g, tt, "rotation", what, 0, -GLTF_BIG, GLTF_BIG, &sl.rotation));
        TEXRES__TRY(j_nums(g, tt, "scale", what, 2, -GLTF_BIG, GLTF_BIG, sl.scale));
        TEXRES__TRY(j_int(g, tt, "texCoord", what, false, texcoord, 0, INT32_MAX, &texcoord));
    }
    if (texcoord >= TEXRES_MAX_UV_SETS)
        return gerr(g, TEXRES_ERROR_UNSUPPORTED, "material %d (%s): %s uses TEXCOORD_%lld (at most %d sets)", mi,
                    mname, key, (long long)texcoord, TEXRES_MAX_UV_SETS);
    int image = g->texture_image[tex];
    if (image < 0) {
        texres__log(g->ctx, TEXRES_LOG_WARNING, "%s: material %d (%s): %s: texture %d has no image; slot skipped",
                    g->path, mi, mname, key, tex);
        return TEXRES_OK;
    }
    if (md->slot_count >= TEXRES_MAX_SLOTS)
        return gerr(g, TEXRES_ERROR_UNSUPPORTED, "material %d (%s): more than %d texture slots", mi, mname,
                    TEXRES_MAX_SLOTS);
    sl.texture = image; /* scene texture id == glTF image index */
    sl.uv_set = (int)texcoord;
    md->slots[md->slot_count++] = sl;
fail:
    return r;
}

static texres_result load_materials(gltf *g)
{
    texres_result r = TEXRES_OK;
    char what[64];
    for (int mi = 0; mi < g->n_materials; mi++) {
        const cJSON *j = g->j_materials[mi], *pbr, *ext, *e;
        snprintf(what, sizeof what, "material %d", mi);
        texres_material_desc md = {0};
        const char *name, *alpha;
        bool double_sided = false; /* as len in parse_buffers */
        TEXRES__TRY(j_str(g, j, "name", what, false, &name));
        const char *mname = name ? name : "unnamed";
        md.name = name;
        TEXRES__TRY(j_obj(g, j, "pbrMetallicRoughness", what, &pbr));
        TEXRES__TRY(j_obj(g, j, "extensions", what, &ext));
        md.base_color[0] = md.base_color[1] = md.base_color[2] = md.base_color[3] = 1;
        TEXRES__TRY(j_nums(g, pbr, "baseColorFactor", what, 4, 0, 1, md.base_color));
        TEXRES__TRY(j_num(g, pbr, "metallicFactor", what, 1, 0, 1, &md.metallic));
        TEXRES__TRY(j_num(g, pbr, "roughnessFactor", what, 1, 0, 1, &md.roughness));
        TEXRES__TRY(j_str(g, j, "alphaMode", what, false, &alpha));
        if (!alpha || strcmp(alpha, "OPAQUE") == 0)
            md.alpha_mode = TEXRES_ALPHA_OPAQUE;
        else if (strcmp(alpha, "MASK") == 0)
            md.alpha_mode = TEXRES_ALPHA_MASK;
        else if (strcmp(alpha, "BLEND") == 0)
            md.alpha_mode = TEXRES_ALPHA_BLEND;
        else
            return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: alphaMode '%.32s' is not OPAQUE, MASK or BLEND", what,
                        alpha);
        TEXRES__TRY(j_num(g, j, "alphaCutoff", what, 0.5, 0, GLTF_BIG, &md.alpha_cutoff));
        TEXRES__TRY(j_bool(g, j, "doubleSided", what, false, &double_sided));
        md.double_sided = double_sided;
        TEXRES__TRY(j_obj(g, ext, "KHR_materials_transmission", what, &e));
        TEXRES__TRY(j_num(g, e, "transmissionFactor", what, 0, 0, 1, &md.transmission));
        TEXRES__TRY(j_obj(g, ext, "KHR_materials_ior", what, &e));
        TEXRES__TRY(j_num(g, e, "ior", what, 1.5, 0, 1000, &md.ior));
        TEXRES__TRY(j_obj(g, ext, "KHR_materials_volume", what, &e));
        TEXRES__TRY(j_num(g, e, "thicknessFactor", what, 0, 0, GLTF_BIG, &md.thickness));
        float emissive_strength = 1;
        TEXRES__TRY(j_nums(g, j, "emissiveFactor", what, 3, 0, GLTF_BIG, md.emissive));
        TEXRES__TRY(j_obj(g, ext, "KHR_materials_emissive_strength", what, &e));
        TEXRES__TRY(j_num(g, e, "emissiveStrength", what, 1, 0, GLTF_BIG, &emissive_strength));
        for (int c = 0; c < 3; c++)
            md.emissive[c] *= emissive_strength;
        for (size_t k = 0; k < sizeof slot_table / sizeof slot_table[0]; k++) {
            const cJSON *parent = j;
            if (slot_table[k].parent && strncmp(slot_table[k].parent, "KHR_", 4) == 0)
                TEXRES__TRY(j_obj(g, ext, slot_table[k].parent, what, &parent));
            else if (slot_table[k].parent)
                parent = pbr;
            if (!parent)
                continue;
            TEXRES__TRY(material_slot(g, mi, mname, parent, slot_table[k].key, slot_table[k].kind, &md));
        }
        r = texres_scene_add_material(g->scene, &md, NULL);
        if (r != TEXRES_OK)
            return gwrap(g, r, what);
    }
fail:
    return r;
}

/* ------------------------------------------------------------------ meshes */

typedef struct prim_data {
    float *positions, *normals, *uvs[TEXRES_MAX_UV_SETS];
    uint32_t *source_indices, *indices, *remap;
    char *name;
} prim_data;

static void prim_free(gltf *g, prim_data *p)
{
    texres__free(g->ctx, p->positions);
    texres__free(g->ctx, p->normals);
    for (int k = 0; k < TEXRES_MAX_UV_SETS; k++)
        texres__free(g->ctx, p->uvs[k]);
    texres__free(g->ctx, p->source_indices);
    texres__free(g->ctx, p->remap);
    texres__free(g->ctx, p->indices);
    texres__free(g->ctx, p->name);
    memset(p, 0, sizeof *p);
}

static bool same_slot(const texres_texture_slot *a, const texres_texture_slot *b)
{
    return a->texture == b->texture && a->kind == b->kind && a->uv_set == b->uv_set && a->offset[0] == b->offset[0] &&
           a->offset[1] == b->offset[1] && a->rotation == b->rotation && a->scale[0] == b->scale[0] &&
           a->scale[1] == b->scale[1];
}

/* KHR_materials_variants: every variant's material may be shown on the
 * primitive, so each of their textures is used where it is. The primitive
 * gets a material of its own: its default material's slots first (what the
 * renderer shows), then the slots of every mapped material not there yet. */
static texres_result variant_material(gltf *g, const cJSON *prim, const char *what, int material, int *out)
{
    texres_result r = TEXRES_OK;
    const cJSON *ext, *var, *maps, *mp;
    *out = material;
    TEXRES__TRY(j_obj(g, prim, "extensions", what, &ext));
    TEXRES__TRY(j_obj(g, ext, "KHR_materials_variants", what, &var));
    TEXRES__TRY(j_arr(g, var, "mappings", what, &maps));
    if (!maps)
        return TEXRES_OK;
    texres_material_desc md = {0};
    if (material >= 0)
        md = g->scene->materials[material].desc;
    else
        md.base_color[0] = md.base_color[1] = md.base_color[2] = md.base_color[3] = 1, md.metallic = 1,
        md.roughness = 1;
    bool added = false;
    cJSON_ArrayForEach(mp, maps)
    {
        int vm;
        TEXRES__TRY(j_index(g, mp, "material", what, true, g->n_materials, "materials", &vm));
        const texres_material_desc *vd = &g->scene->materials[vm].desc;
        for (int k = 0; k < vd->slot_count; k++) {
            bool have = false;
            for (int q = 0; q < md.slot_count && !have; q++)
                have = same_slot(&md.slots[q], &vd->slots[k]);
            if (have)
                continue;
            if (md.slot_count >= TEXRES_MAX_SLOTS) {
                texres__log(g->ctx, TEXRES_LOG_WARNING,
                            "%s: %s: more than %d texture slots over its variants; the rest are not counted", g->path,
                            what, TEXRES_MAX_SLOTS);
                break;
            }
            md.slots[md.slot_count++] = vd->slots[k];
            added = true;
        }
    }
    if (!added)
        return TEXRES_OK;
    r = texres_scene_add_material(g->scene, &md, out);
    if (r != TEXRES_OK)
        return gwrap(g, r, what);
fail:
    return r;
}

/* Adds one primitive as a scene mesh; *out_mesh = -1 when it is skipped. */
/* The largest value of an index type: primitive restart in graphics APIs,
 * which glTF forbids in index data. */
static uint32_t restart_value(int ctype) { return ctype == 5121 ? 0xffu : ctype == 5123 ? 0xffffu : 0xffffffffu; }

/* Refuses index data of points and lines (which are skipped, not read)
 * holding the restart value. */
static texres_result check_restart(gltf *g, int ai, const char *what)
{
    const gl_accessor *ia = &g->accessors[ai];
    if (ia->ncomp != 1 || !(ia->ctype == 5121 || ia->ctype == 5123 || ia->ctype == 5125))
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: indices accessor %d must be unsigned byte/short/int SCALAR",
                    what, ai);
    if ((uint64_t)ia->count > 3 * g->ctx->limits.max_triangles)
        return gerr(g, TEXRES_ERROR_LIMIT, "%s: indices accessor %d is over the limit", what, ai);
    uint32_t *v = texres__calloc(g->ctx, (size_t)ia->count + 1, sizeof *v);
    if (!v)
        return oom(g);
    texres_result r = read_accessor(g, ai, 1, NULL, v);
    uint32_t restart = restart_value(ia->ctype);
    for (uint32_t i = 0; r == TEXRES_OK && i < ia->count; i++)
        if (v[i] == restart)
            r = gerr(g, TEXRES_ERROR_INVALID_DATA,
                     "%s: indices accessor %d: index %u is %u, the primitive restart value glTF forbids", what, ai, i,
                     restart);
    texres__free(g->ctx, v);
    return r;
}

static texres_result load_primitive(gltf *g, int mi, int pi, const char *mesh_name, const cJSON *j, int *out_mesh)
{
    texres_result r = TEXRES_OK;
    prim_data p = {0};
#ifdef TEXRES_HAVE_DRACO
    texres__draco_mesh *dm = NULL;
#endif
    char what[96];
    snprintf(what, sizeof what, "mesh %d primitive %d", mi, pi);
    *out_mesh = -1;
    const cJSON *attrs;
    int64_t mode;
    int index_acc, material;
    TEXRES__TRY(j_obj(g, j, "attributes", what, &attrs));
    if (!attrs) {
        r = gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: attributes is missing", what);
        goto fail;
    }
    TEXRES__TRY(j_int(g, j, "mode", what, false, 4, 0, 6, &mode));
    TEXRES__TRY(j_index(g, j, "indices", what, false, g->n_accessors, "accessors", &index_acc));
    TEXRES__TRY(j_index(g, j, "material", what, false, g->n_materials, "materials", &material));
    int pos = -1, nrm = -1, uv[TEXRES_MAX_UV_SETS] = {-1, -1, -1, -1};
    const cJSON *a;
    cJSON_ArrayForEach(a, attrs)
    {
        int idx;
        const char *key = a->string ? a->string : "";
        TEXRES__TRY(j_index_value(g, a, key, what, g->n_accessors, "accessors", &idx));
        if (strcmp(key, "POSITION") == 0)
            pos = idx;
        else if (strcmp(key, "NORMAL") == 0)
            nrm = idx;
        else if (strncmp(key, "TEXCOORD_", 9) == 0 && key[9] >= '0' && key[9] < '0' + TEXRES_MAX_UV_SETS &&
                 key[10] == 0)
            uv[key[9] - '0'] = idx;
    }
    if (mode < 4) {
        if (index_acc >= 0)
            TEXRES__TRY(check_restart(g, index_acc, what));
        texres__log(g->ctx, TEXRES_LOG_WARNING, "%s: %s: %s (mode %lld) skipped: texres estimates triangles",
                    g->path, what, mode == 0 ? "points" : "lines", (long long)mode);
        g->skipped_prims++;
        goto fail;
    }
    if (pos < 0) {
        texres__log(g->ctx, TEXRES_LOG_WARNING, "%s: %s: no POSITION; skipped", g->path, what);
        g->skipped_prims++;
        goto fail;
    }
    const cJSON *pext, *dext = NULL;
    TEXRES__TRY(j_obj(g, j, "extensions", what, &pext));
    TEXRES__TRY(j_obj(g, pext, "KHR_draco_mesh_compression", what, &dext));
#ifndef TEXRES_HAVE_DRACO
    if (dext && g->accessors[pos].view < 0 && !g->accessors[pos].sparse_count) {
        texres__log(g->ctx, TEXRES_LOG_WARNING, "%s: %s: Draco-compressed without a fallback; skipped", g->path,
                    what);
        goto fail;
    }
    dext = NULL; /* the fallback data */
#endif
    uint32_t nv = g->accessors[pos].count;
    if ((uint64_t)nv + g->total_vertices > 3 * g->ctx->limits.max_triangles) {
        r = gerr(g, TEXRES_ERROR_LIMIT, "%s: the file's vertex count is over the limit", what);
        goto fail;
    }
    uint32_t draco_faces = 0;
    if (dext) {
#ifdef TEXRES_HAVE_DRACO
        /* the decoded mesh, not the fallback: the data the file is about */
        TEXRES__TRY(draco_open(g, dext, what, nv, &dm, &draco_faces));
        TEXRES__TRY(draco_attribute(g, dm, dext, "POSITION", 3, nv, what, &p.positions));
        if (nrm >= 0)
            TEXRES__TRY(draco_attribute(g, dm, dext, "NORMAL", 3, nv, what, &p.normals));
        for (int k = 0; k < TEXRES_MAX_UV_SETS; k++)
            if (uv[k] >= 0) {
                char attr[16];
                snprintf(attr, sizeof attr, "TEXCOORD_%d", k);
                TEXRES__TRY(draco_attribute(g, dm, dext, attr, 2, nv, what, &p.uvs[k]));
            }
        mode = 4; /* Draco decodes to a triangle list */
#endif
    } else {
        TEXRES__TRY(read_attribute(g, pos, 3, nv, what, "POSITION", &p.positions));
        if (nrm >= 0)
            TEXRES__TRY(read_attribute(g, nrm, 3, nv, what, "NORMAL", &p.normals));
        for (int k = 0; k < TEXRES_MAX_UV_SETS; k++)
            if (uv[k] >= 0) {
                char attr[16];
                snprintf(attr, sizeof attr, "TEXCOORD_%d", k);
                TEXRES__TRY(read_attribute(g, uv[k], 2, nv, what, attr, &p.uvs[k]));
            }
    }
    uint32_t ni = nv;
    if (dext) {
        ni = draco_faces * 3;
    } else if (index_acc >= 0) {
        const gl_accessor *ia = &g->accessors[index_acc];
        if (ia->ncomp != 1 || ia->normalized || !(ia->ctype == 5121 || ia->ctype == 5123 || ia->ctype == 5125)) {
            r = gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: indices accessor %d must be unsigned byte/short/int SCALAR",
                     what, index_acc);
            goto fail;
        }
        ni = ia->count;
    }
    uint64_t tris = mode == 4 ? ni / 3 : (ni >= 2 ? ni - 2 : 0);
    if ((mode == 4 && ni % 3 != 0) || ni < 3) {
        r = gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: %u indices do not make %s", what, ni,
                 mode == 4 ? "whole triangles" : "a triangle");
        goto fail;
    }
    if (tris + g->total_triangles > g->ctx->limits.max_triangles || tris > UINT32_MAX / 3) {
        r = gerr(g, TEXRES_ERROR_LIMIT, "%s: the file's triangle count is over the limit (%llu)", what,
                 (unsigned long long)g->ctx->limits.max_triangles);
        goto fail;
    }
    /* every element is written below; the padding one is zeroed */
    TEXRES__TRY(texres__budget_check(g->ctx, ((uint64_t)ni + 1 + (uint64_t)tris * 3 + 1) * 4, g->path,
                                     "%s (%u indices)", what, ni));
    p.source_indices = texres__alloc(g->ctx, ((size_t)ni + 1) * sizeof *p.source_indices);
    p.indices = texres__alloc(g->ctx, ((size_t)tris * 3 + 1) * sizeof *p.indices);
    if (p.source_indices)
        p.source_indices[ni] = 0;
    if (p.indices)
        p.indices[tris * 3] = 0;
    if (!p.source_indices || !p.indices) {
        r = oom(g);
        goto fail;
    }
    if (dext) {
#ifdef TEXRES_HAVE_DRACO
        texres__draco_faces(dm, p.source_indices);
        for (uint32_t i = 0; i < ni; i++)
            if (p.source_indices[i] >= nv) {
                r = gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: Draco index %u = %u is past the %u points", what, i,
                         p.source_indices[i], nv);
                goto fail;
            }
#endif
    } else if (index_acc >= 0) {
        TEXRES__TRY(read_accessor(g, index_acc, 1, NULL, p.source_indices));
        uint32_t restart = restart_value(g->accessors[index_acc].ctype);
        for (uint32_t i = 0; i < ni; i++)
            if (p.source_indices[i] == restart) {
                r = gerr(g, TEXRES_ERROR_INVALID_DATA,
                         "%s: indices accessor %d: index %u is %u, the primitive restart value glTF forbids", what,
                         index_acc, i, restart);
                goto fail;
            } else if (p.source_indices[i] >= nv) {
                r = gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: index %u = %u is past the %u vertices", what, i,
                         p.source_indices[i], nv);
                goto fail;
            }
    } else {
        for (uint32_t i = 0; i < ni; i++)
            p.source_indices[i] = i;
    }
    /* Keep only the vertices this primitive uses: primitives often share one
     * vertex accessor, and a mesh per primitive would copy all of it each time. */
    uint32_t nu = nv;
    if (index_acc >= 0 || dext) {
        p.remap = texres__alloc(g->ctx, ((size_t)nv + 1) * sizeof *p.remap);
        if (!p.remap) {
            r = oom(g);
            goto fail;
        }
        memset(p.remap, 0xff, (size_t)nv * sizeof *p.remap);
        nu = 0;
        for (uint32_t i = 0; i < ni; i++)
            if (p.remap[p.source_indices[i]] == UINT32_MAX)
                p.remap[p.source_indices[i]] = nu++;
    }
    if (nu < nv) {
        float **arrays[2 + TEXRES_MAX_UV_SETS] = {&p.positions, &p.normals};
        int comps[2 + TEXRES_MAX_UV_SETS] = {3, 3};
        for (int k = 0; k < TEXRES_MAX_UV_SETS; k++)
            arrays[2 + k] = &p.uvs[k], comps[2 + k] = 2;
        for (int k = 0; k < 2 + TEXRES_MAX_UV_SETS; k++) {
            if (!*arrays[k])
                continue;
            float *c = texres__alloc(g->ctx, ((size_t)nu * (size_t)comps[k] + 1) * sizeof *c);
            if (!c) {
                r = oom(g);
                goto fail;
            }
            c[(size_t)nu * (size_t)comps[k]] = 0; /* the padding the scene's arrays carry */
            for (uint32_t v = 0; v < nv; v++)
                if (p.remap[v] != UINT32_MAX)
                    memcpy(c + (size_t)p.remap[v] * comps[k], *arrays[k] + (size_t)v * comps[k],
                           (size_t)comps[k] * sizeof *c);
            texres__free(g->ctx, *arrays[k]);
            *arrays[k] = c;
        }
        for (uint32_t i = 0; i < ni; i++)
            p.source_indices[i] = p.remap[p.source_indices[i]];
    }
    const uint32_t *s = p.source_indices;
    for (uint64_t t = 0; t < tris; t++) {
        uint32_t *o = p.indices + t * 3;
        if (mode == 4) {
            o[0] = s[t * 3], o[1] = s[t * 3 + 1], o[2] = s[t * 3 + 2];
        } else if (mode == 5) { /* every other triangle flips, so all keep one winding */
            o[0] = s[t], o[1] = s[t + 1 + t % 2], o[2] = s[t + 2 - t % 2];
        } else {
            o[0] = s[t + 1], o[1] = s[t + 2], o[2] = s[0];
        }
    }
    size_t nlen = strlen(mesh_name) + 16;
    p.name = texres__alloc(g->ctx, nlen);
    if (!p.name) {
        r = oom(g);
        goto fail;
    }
    snprintf(p.name, nlen, "%s/%d", mesh_name, pi);
    texres_mesh_desc md = {
        .name = p.name,
        .vertex_count = nu,
        .positions = p.positions,
        .normals = p.normals,
        .index_count = (uint32_t)(tris * 3),
        .indices = p.indices,
        .material = material,
    };
    for (int k = 0; k < TEXRES_MAX_UV_SETS; k++)
        md.uvs[k] = p.uvs[k];
    TEXRES__TRY(variant_material(g, j, what, material, &md.material));
    r = texres__scene_add_mesh_adopt(g->scene, &md, out_mesh);
    if (r != TEXRES_OK) {
        r = gwrap(g, r, what);
        goto fail;
    }
    /* the scene owns the arrays now */
    p.positions = p.normals = NULL;
    for (int k = 0; k < TEXRES_MAX_UV_SETS; k++)
        p.uvs[k] = NULL;
    p.indices = NULL;
    g->total_triangles += tris;
    g->total_vertices += nv; /* what was read: bounds the work, not only the memory */
fail:
#ifdef TEXRES_HAVE_DRACO
    texres__draco_release(dm);
#endif
    prim_free(g, &p);
    return r;
}

static texres_result load_meshes(gltf *g)
{
    texres_result r = TEXRES_OK;
    char what[64];
    g->prim_start = texres__calloc(g->ctx, (size_t)g->n_meshes + 1, sizeof *g->prim_start);
    if (!g->prim_start)
        return oom(g);
    size_t total = 0;
    for (int mi = 0; mi < g->n_meshes; mi++) {
        const cJSON *prims;
        snprintf(what, sizeof what, "mesh %d", mi);
        TEXRES__TRY(j_arr(g, g->j_meshes[mi], "primitives", what, &prims));
        if (!prims || cJSON_GetArraySize(prims) < 1)
            return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: primitives must be a non-empty array", what);
        g->prim_start[mi] = (int)total;
        total += (size_t)cJSON_GetArraySize(prims);
        if (total >= INT32_MAX)
            return gerr(g, TEXRES_ERROR_LIMIT, "too many primitives");
    }
    g->prim_start[g->n_meshes] = (int)total;
    g->n_prims = (int)total;
    g->prim_mesh = texres__calloc(g->ctx, total + 1, sizeof *g->prim_mesh);
    if (!g->prim_mesh)
        return oom(g);
    for (int mi = 0; mi < g->n_meshes; mi++) {
        const cJSON *prims = jget(g->j_meshes[mi], "primitives"), *pj;
        const char *name;
        snprintf(what, sizeof what, "mesh %d", mi);
        TEXRES__TRY(j_str(g, g->j_meshes[mi], "name", what, false, &name));
        int pi = 0;
        cJSON_ArrayForEach(pj, prims)
        {
            if (!cJSON_IsObject(pj))
                return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: primitive %d must be an object", what, pi);
            TEXRES__TRY(load_primitive(g, mi, pi, name ? name : what, pj, &g->prim_mesh[g->prim_start[mi] + pi]));
            pi++;
        }
    }
    if (g->total_triangles == 0 && g->skipped_prims > 0)
        return gerr(g, TEXRES_ERROR_INVALID_DATA,
                    "no triangles: its %d primitive%s (points, lines or without POSITION) %s skipped, and texres "
                    "estimates textures on triangles",
                    g->skipped_prims, g->skipped_prims == 1 ? "" : "s", g->skipped_prims == 1 ? "is" : "are");
fail:
    return r;
}

/* ------------------------------------------------------------------ nodes, cameras */

static texres_result parse_cameras(gltf *g)
{
    texres_result r = TEXRES_OK;
    char what[64];
    g->cameras = texres__calloc(g->ctx, (size_t)g->n_cameras + 1, sizeof *g->cameras);
    if (!g->cameras)
        return oom(g);
    for (int i = 0; i < g->n_cameras; i++) {
        const cJSON *j = g->j_cameras[i], *persp, *ortho;
        const char *type;
        snprintf(what, sizeof what, "camera %d", i);
        TEXRES__TRY(j_str(g, j, "type", what, true, &type));
        TEXRES__TRY(j_str(g, j, "name", what, false, &g->cameras[i].name));
        TEXRES__TRY(j_obj(g, j, "perspective", what, &persp));
        TEXRES__TRY(j_obj(g, j, "orthographic", what, &ortho));
        if (strcmp(type, "perspective") == 0) {
            if (!persp)
                return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: perspective is missing", what);
            if (!jget(persp, "yfov"))
                return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: yfov is missing", what);
            TEXRES__TRY(j_num(g, persp, "yfov", what, 0, 1e-4, 3.1, &g->cameras[i].yfov));
            g->cameras[i].perspective = true;
        } else if (strcmp(type, "orthographic") == 0) {
            if (!ortho)
                return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: orthographic is missing", what);
            if (!jget(ortho, "xmag") || !jget(ortho, "ymag"))
                return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: xmag or ymag is missing", what);
            TEXRES__TRY(j_num(g, ortho, "xmag", what, 0, -GLTF_BIG, GLTF_BIG, &g->cameras[i].xmag));
            TEXRES__TRY(j_num(g, ortho, "ymag", what, 0, -GLTF_BIG, GLTF_BIG, &g->cameras[i].ymag));
            /* the spec forbids zero and advises against negative values (a
             * mirrored image, the same texels): the magnitude is the view */
            g->cameras[i].xmag = fabsf(g->cameras[i].xmag);
            g->cameras[i].ymag = fabsf(g->cameras[i].ymag);
            if (!(g->cameras[i].xmag > 0) || !(g->cameras[i].ymag > 0))
                return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: xmag and ymag must not be zero", what);
        } else {
            return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: type '%.32s' is not perspective or orthographic", what,
                        type);
        }
    }
fail:
    return r;
}

static bool matrix_finite(const float m[16])
{
    for (int i = 0; i < 16; i++)
        if (!isfinite(m[i]) || fabsf(m[i]) > (float)GLTF_BIG)
            return false;
    return true;
}

/* Reads every node and checks that the hierarchy is a forest no deeper than
 * the limit; world matrices are computed on the way (iteratively). */
static texres_result parse_nodes(gltf *g)
{
    texres_result r = TEXRES_OK;
    char what[64];
    int n = g->n_nodes;
    g->nodes = texres__calloc(g->ctx, (size_t)n + 1, sizeof *g->nodes);
    int *stack = texres__calloc(g->ctx, (size_t)n + 1, sizeof *stack);
    bool *seen = (bool *)texres__calloc(g->ctx, (size_t)n + 1, sizeof(bool));
    if (!g->nodes || !stack || !seen) {
        r = oom(g);
        goto fail;
    }
    for (int i = 0; i < n; i++)
        g->nodes[i].parent = -1;
    for (int i = 0; i < n; i++) {
        gl_node *nd = &g->nodes[i];
        const cJSON *j = g->j_nodes[i], *children, *c;
        int skin;
        snprintf(what, sizeof what, "node %d", i);
        nd->json = j;
        TEXRES__TRY(j_index(g, j, "mesh", what, false, g->n_meshes, "meshes", &nd->mesh));
        TEXRES__TRY(j_index(g, j, "camera", what, false, g->n_cameras, "cameras", &nd->camera));
        TEXRES__TRY(j_index(g, j, "skin", what, false, g->n_skins, "skins", &skin));
        TEXRES__TRY(j_arr(g, j, "children", what, &children));
        if (jget(j, "matrix")) {
            TEXRES__TRY(j_nums(g, j, "matrix", what, 16, -GLTF_BIG, GLTF_BIG, nd->local));
            nd->has_matrix = true;
        } else {
            float t[3] = {0, 0, 0}, q[4] = {0, 0, 0, 1}, s[3] = {1, 1, 1};
            TEXRES__TRY(j_nums(g, j, "translation", what, 3, -GLTF_BIG, GLTF_BIG, t));
            TEXRES__TRY(j_nums(g, j, "rotation", what, 4, -2, 2, q));
            TEXRES__TRY(j_nums(g, j, "scale", what, 3, -GLTF_BIG, GLTF_BIG, s));
            float ql = sqrtf(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
            if (!(ql > 1e-6f)) {
                r = gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: rotation is not a unit quaternion", what);
                goto fail;
            }
            for (int k = 0; k < 4; k++)
                q[k] /= ql;
            texres__trs_matrix(t, q, s, nd->local);
            memcpy(nd->t, t, sizeof nd->t);
            memcpy(nd->q, q, sizeof nd->q);
            memcpy(nd->s, s, sizeof nd->s);
        }
        if (!children)
            continue;
        int ci = 0;
        cJSON_ArrayForEach(c, children)
        {
            if (!is_integer(c, 0, n - 1)) {
                r = gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: children[%d] is not a node index (%d nodes)", what, ci, n);
                goto fail;
            }
            int child = (int)c->valuedouble;
            if (child == i) {
                r = gerr(g, TEXRES_ERROR_INVALID_DATA, "%s is its own child", what);
                goto fail;
            }
            if (g->nodes[child].parent == i) {
                r = gerr(g, TEXRES_ERROR_INVALID_DATA, "%s lists child %d twice", what, child);
                goto fail;
            }
            if (g->nodes[child].parent >= 0) {
                r = gerr(g, TEXRES_ERROR_INVALID_DATA, "node %d is a child of nodes %d and %d", child,
                         g->nodes[child].parent, i);
                goto fail;
            }
            g->nodes[child].parent = i;
            ci++;
        }
    }
    /* Each node has at most one parent now, so walking down from the roots
     * visits each node once; a node never reached sits on a cycle. */
    int top = 0;
    for (int i = 0; i < n; i++)
        if (g->nodes[i].parent < 0) {
            stack[top++] = i;
            memcpy(g->nodes[i].world, g->nodes[i].local, sizeof g->nodes[i].world);
            g->nodes[i].depth = 1;
            seen[i] = true;
        }
    while (top > 0) {
        int i = stack[--top];
        gl_node *nd = &g->nodes[i];
        if (nd->depth > g->ctx->limits.max_node_depth) {
            r = gerr(g, TEXRES_ERROR_INVALID_DATA, "node %d is deeper than %u levels", i, g->ctx->limits.max_node_depth);
            goto fail;
        }
        if (!matrix_finite(nd->world)) {
            r = gerr(g, TEXRES_ERROR_INVALID_DATA, "node %d: world transform is not finite", i);
            goto fail;
        }
        const cJSON *c, *children = jget(nd->json, "children");
        cJSON_ArrayForEach(c, children)
        {
            int child = (int)c->valuedouble;
            gl_node *cn = &g->nodes[child];
            texres__m4_mul(nd->world, cn->local, cn->world);
            cn->depth = nd->depth + 1;
            seen[child] = true;
            stack[top++] = child;
        }
    }
    for (int i = 0; i < n; i++)
        if (!seen[i]) {
            r = gerr(g, TEXRES_ERROR_INVALID_DATA, "node %d is part of a cycle", i);
            goto fail;
        }
fail:
    texres__free(g->ctx, stack);
    texres__free(g->ctx, seen);
    return r;
}

/* The node's KHR_lights_punctual light, if any, placed at the node: it
 * shines along the node's -Z. */
static texres_result emit_light(gltf *g, int i)
{
    texres_result r = TEXRES_OK;
    const gl_node *nd = &g->nodes[i];
    const cJSON *ext, *lp, *root_ext, *root_lp, *lights, *j, *spot;
    char what[64];
    snprintf(what, sizeof what, "node %d", i);
    TEXRES__TRY(j_obj(g, nd->json, "extensions", what, &ext));
    TEXRES__TRY(j_obj(g, ext, "KHR_lights_punctual", what, &lp));
    if (!lp)
        return TEXRES_OK;
    TEXRES__TRY(j_obj(g, g->root, "extensions", "glTF", &root_ext));
    TEXRES__TRY(j_obj(g, root_ext, "KHR_lights_punctual", "glTF", &root_lp));
    TEXRES__TRY(j_arr(g, root_lp, "lights", "KHR_lights_punctual", &lights));
    int n = lights ? cJSON_GetArraySize(lights) : 0, li;
    TEXRES__TRY(j_index(g, lp, "light", what, true, n, "KHR_lights_punctual lights", &li));
    j = cJSON_GetArrayItem(lights, li);
    snprintf(what, sizeof what, "KHR_lights_punctual light %d", li);
    const char *type;
    texres_light_desc d = {.color = {1, 1, 1}, .intensity = 1};
    TEXRES__TRY(j_str(g, j, "type", what, true, &type));
    if (strcmp(type, "point") == 0)
        d.type = TEXRES_LIGHT_POINT;
    else if (strcmp(type, "spot") == 0)
        d.type = TEXRES_LIGHT_SPOT;
    else if (strcmp(type, "directional") == 0)
        d.type = TEXRES_LIGHT_DIRECTIONAL;
    else
        return gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: type '%.32s' is not point, spot or directional", what, type);
    TEXRES__TRY(j_nums(g, j, "color", what, 3, 0, GLTF_BIG, d.color));
    TEXRES__TRY(j_num(g, j, "intensity", what, 1, 0, GLTF_BIG, &d.intensity));
    TEXRES__TRY(j_num(g, j, "range", what, 0, 0, GLTF_BIG, &d.range));
    TEXRES__TRY(j_obj(g, j, "spot", what, &spot));
    TEXRES__TRY(j_num(g, spot, "innerConeAngle", what, 0, 0, 1.5707964, &d.inner_cone));
    TEXRES__TRY(j_num(g, spot, "outerConeAngle", what, 0.7853982, 0, 1.5707964, &d.outer_cone));
    texres__v3 pos = texres__m4_point(nd->world, texres__v3_make(0, 0, 0));
    texres__v3 dir = texres__m4_vector(nd->world, texres__v3_make(0, 0, -1));
    d.position[0] = pos.x, d.position[1] = pos.y, d.position[2] = pos.z;
    d.direction[0] = dir.x, d.direction[1] = dir.y, d.direction[2] = dir.z;
    char node[32];
    snprintf(node, sizeof node, "node %d", i);
    r = texres__scene_add_node_light(g->scene, &d, node, NULL);
    if (r != TEXRES_OK)
        return gwrap(g, r, what);
fail:
    return r;
}

static texres_result emit_node(gltf *g, int i)
{
    const gl_node *nd = &g->nodes[i];
    texres_result r;
    if (nd->mesh >= 0) {
        for (int k = g->prim_start[nd->mesh]; k < g->prim_start[nd->mesh + 1]; k++) {
            if (g->prim_mesh[k] < 0)
                continue;
            if (g->scene->instance_count >= GLTF_MAX_INSTANCES ||
                g->scene->instance_count >= g->ctx->limits.max_triangles)
                return gerr(g, TEXRES_ERROR_LIMIT, "more than %zu instances", g->scene->instance_count);
            char what[32];
            snprintf(what, sizeof what, "node %d", i);
            int id = -1;
            r = texres__scene_add_node_instance(g->scene, g->prim_mesh[k], nd->world, what, &id);
            if (r != TEXRES_OK)
                return gwrap(g, r, what);
            if (id >= 0)
                g->scene->instances[id].node = i; /* anim_nodes are the file's nodes */
        }
    }
    if (nd->camera >= 0) {
        const gl_camera *cam = &g->cameras[nd->camera];
        char label[32];
        snprintf(label, sizeof label, "camera %d", nd->camera);
        texres_camera_desc cd;
        if (!texres__camera_from_world(nd->world, cam->perspective ? cam->yfov : 0, cam->name ? cam->name : label,
                                       &cd)) {
            texres__log(g->ctx, TEXRES_LOG_WARNING, "%s: node %d: camera with a zero scale skipped", g->path, i);
            return TEXRES_OK;
        }
        cd.xmag = cam->perspective ? 0 : cam->xmag;
        cd.ymag = cam->perspective ? 0 : cam->ymag;
        int id;
        r = texres_scene_add_camera(g->scene, &cd, &id);
        if (r != TEXRES_OK) {
            char what[32];
            snprintf(what, sizeof what, "node %d", i);
            return gwrap(g, r, what);
        }
        g->scene->cameras[id].node = i; /* anim_nodes are the file's nodes */
    }
    return TEXRES_OK;
}

/* Instances and cameras of the chosen scene, depth first in file order. */
static texres_result load_scene(gltf *g, const texres_load_options *opts)
{
    texres_result r = TEXRES_OK;
    int n = g->n_nodes;
    int *stack = texres__calloc(g->ctx, (size_t)n + 1, sizeof *stack);
    bool *root_used = (bool *)texres__calloc(g->ctx, (size_t)n + 1, sizeof(bool));
    if (!stack || !root_used) {
        r = oom(g);
        goto fail;
    }
    char what[64];
    for (int si = 0; si < g->n_scenes; si++) { /* range-check every scene, use one */
        const cJSON *nodes, *e;
        snprintf(what, sizeof what, "scene %d", si);
        TEXRES__TRY(j_arr(g, g->j_scenes[si], "nodes", what, &nodes));
        int k = 0;
        cJSON_ArrayForEach(e, nodes)
        {
            if (!is_integer(e, 0, n - 1)) {
                r = gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: nodes[%d] is not a node index (%d nodes)", what, k, n);
                goto fail;
            }
            k++;
        }
    }
    int64_t file_scene;
    TEXRES__TRY(j_int(g, g->root, "scene", "glTF", false, -1, 0, g->n_scenes - 1, &file_scene));
    int want = opts && opts->scene > 0 ? opts->scene - 1 : -1;
    if (want >= g->n_scenes) {
        r = gerr(g, TEXRES_ERROR_INVALID_ARGUMENT, "scene %d was asked for, the file has %d", want + 1, g->n_scenes);
        goto fail;
    }
    if (want < 0)
        want = file_scene >= 0 ? (int)file_scene : (g->n_scenes > 0 ? 0 : -1);
    const cJSON *roots = want >= 0 ? jget(g->j_scenes[want], "nodes") : NULL;
    int next_root = 0; /* without scenes: every parentless node in order */
    const cJSON *root_it = roots ? roots->child : NULL;
    for (;;) {
        int root = -1;
        if (want >= 0) {
            if (!root_it)
                break;
            root = (int)root_it->valuedouble;
            root_it = root_it->next;
            if (g->nodes[root].parent >= 0) {
                r = gerr(g, TEXRES_ERROR_INVALID_DATA, "scene %d: node %d is not a root node", want, root);
                goto fail;
            }
            if (root_used[root]) {
                r = gerr(g, TEXRES_ERROR_INVALID_DATA, "scene %d: node %d is listed twice", want, root);
                goto fail;
            }
            root_used[root] = true;
        } else {
            while (next_root < n && g->nodes[next_root].parent >= 0)
                next_root++;
            if (next_root >= n)
                break;
            root = next_root++;
        }
        int top = 0;
        stack[top++] = root;
        while (top > 0) {
            int i = stack[--top];
            TEXRES__TRY(emit_node(g, i));
            TEXRES__TRY(emit_light(g, i));
            /* children pushed in reverse so that they pop in file order */
            int base = top;
            const cJSON *c, *children = jget(g->nodes[i].json, "children");
            cJSON_ArrayForEach(c, children) stack[top++] = (int)c->valuedouble;
            for (int a = base, b = top - 1; a < b; a++, b--) {
                int t = stack[a];
                stack[a] = stack[b];
                stack[b] = t;
            }
        }
    }
fail:
    texres__free(g->ctx, stack);
    texres__free(g->ctx, root_used);
    return r;
}

/* ------------------------------------------------------------------ animations */

/* Node TRS channels of every animation (weights, that is morph targets,
 * and pointer channels are left out: meshes keep their bind pose), with the
 * file's nodes as anim nodes so cameras can be placed at any time. Every
 * sampler is checked: accessor types and counts, strictly increasing
 * finite times, finite values. */
static texres_result parse_animations(gltf *g)
{
    texres_result r = TEXRES_OK;
    cJSON **anims = NULL;
    int na = 0;
    char what[96];
    TEXRES__TRY(j_table(g, "animations", &anims, &na));
    if (na == 0)
        goto fail;
    texres_scene *sc = g->scene;
    size_t total = 0;
    for (int a = 0; a < na; a++) {
        const cJSON *ch;
        snprintf(what, sizeof what, "animation %d", a);
        TEXRES__TRY(j_arr(g, anims[a], "channels", what, &ch));
        total += ch ? (size_t)cJSON_GetArraySize(ch) : 0;
    }
    if (total > ((size_t)1 << 20)) {
        r = gerr(g, TEXRES_ERROR_LIMIT, "more than %zu animation channels", (size_t)1 << 20);
        goto fail;
    }
    sc->anim_nodes = texres__calloc(g->ctx, (size_t)g->n_nodes + 1, sizeof *sc->anim_nodes);
    sc->anim_channels = texres__calloc(g->ctx, total + 1, sizeof *sc->anim_channels);
    if (!sc->anim_nodes || !sc->anim_channels) {
        r = oom(g);
        goto fail;
    }
    sc->anim_node_count = (size_t)g->n_nodes;
    for (int i = 0; i < g->n_nodes; i++) {
        texres__anim_node *an = &sc->anim_nodes[i];
        const gl_node *nd = &g->nodes[i];
        an->parent = nd->parent;
        an->has_matrix = nd->has_matrix;
        memcpy(an->matrix, nd->local, sizeof an->matrix);
        memcpy(an->t, nd->t, sizeof an->t);
        memcpy(an->r, nd->q, sizeof an->r);
        memcpy(an->s, nd->s, sizeof an->s);
    }
    bool any = false;
    for (int a = 0; a < na; a++) {
        const cJSON *channels, *samplers, *c;
        snprintf(what, sizeof what, "animation %d", a);
        TEXRES__TRY(j_arr(g, anims[a], "channels", what, &channels));
        TEXRES__TRY(j_arr(g, anims[a], "samplers", what, &samplers));
        int ns = samplers ? cJSON_GetArraySize(samplers) : 0, ci = 0;
        cJSON_ArrayForEach(c, channels)
        {
            const cJSON *target, *smp;
            const char *path, *interp;
            int si, node, in, out;
            snprintf(what, sizeof what, "animation %d channel %d", a, ci++);
            if (!cJSON_IsObject(c)) {
                r = gerr(g, TEXRES_ERROR_INVALID_DATA, "%s must be an object", what);
                goto fail;
            }
            TEXRES__TRY(j_index(g, c, "sampler", what, true, ns, "samplers", &si));
            TEXRES__TRY(j_obj(g, c, "target", what, &target));
            if (!target) {
                r = gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: target is missing", what);
                goto fail;
            }
            TEXRES__TRY(j_index(g, target, "node", what, false, g->n_nodes, "nodes", &node));
            TEXRES__TRY(j_str(g, target, "path", what, true, &path));
            int p = !strcmp(path, "translation") ? TEXRES__ANIM_TRANSLATION
                    : !strcmp(path, "rotation")  ? TEXRES__ANIM_ROTATION
                    : !strcmp(path, "scale")     ? TEXRES__ANIM_SCALE
                                                 : -1;
            if (node < 0 || p < 0)
                continue; /* weights (morph targets: bind pose) or an extension's pointer */
            if (g->nodes[node].has_matrix) {
                texres__log(g->ctx, TEXRES_LOG_WARNING, "%s: %s: node %d has a matrix, which glTF never animates; "
                            "channel ignored", g->path, what, node);
                continue;
            }
            smp = cJSON_GetArrayItem(samplers, si);
            if (!cJSON_IsObject(smp)) {
                r = gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: sampler %d must be an object", what, si);
                goto fail;
            }
            TEXRES__TRY(j_index(g, smp, "input", what, true, g->n_accessors, "accessors", &in));
            TEXRES__TRY(j_index(g, smp, "output", what, true, g->n_accessors, "accessors", &out));
            interp = "LINEAR";
            TEXRES__TRY(j_str(g, smp, "interpolation", what, false, &interp));
            if (!interp)
                interp = "LINEAR";
            int ip = !strcmp(interp, "LINEAR") ? TEXRES__INTERP_LINEAR
                     : !strcmp(interp, "STEP") ? TEXRES__INTERP_STEP
                     : !strcmp(interp, "CUBICSPLINE") ? TEXRES__INTERP_CUBIC
                                                       : -1;
            if (ip < 0) {
                r = gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: interpolation '%.32s' is not LINEAR, STEP or CUBICSPLINE",
                         what, interp);
                goto fail;
            }
            const gl_accessor *ai = &g->accessors[in], *ao = &g->accessors[out];
            int ncomp = p == TEXRES__ANIM_ROTATION ? 4 : 3;
            uint64_t want = (uint64_t)ai->count * (ip == TEXRES__INTERP_CUBIC ? 3u : 1u);
            if (ai->ncomp != 1 || ai->count < 1 || (ip == TEXRES__INTERP_CUBIC && ai->count < 2)) {
                r = gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: input accessor %d must be a SCALAR of at least %d times",
                         what, in, ip == TEXRES__INTERP_CUBIC ? 2 : 1);
                goto fail;
            }
            if (ao->ncomp != ncomp || ao->count != want) {
                r = gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: output accessor %d must be %llu VEC%d for %u times", what,
                         out, (unsigned long long)want, ncomp, ai->count);
                goto fail;
            }
            texres__anim_channel *ac = &sc->anim_channels[sc->anim_channel_count];
            ac->times = texres__alloc(g->ctx, ((size_t)ai->count + 1) * sizeof(float));
            ac->values = texres__alloc(g->ctx, ((size_t)want * (size_t)ncomp + 1) * sizeof(float));
            sc->anim_channel_count++; /* owned by the scene from here */
            if (!ac->times || !ac->values) {
                r = oom(g);
                goto fail;
            }
            ac->node = node;
            ac->path = p;
            ac->interp = ip;
            ac->count = ai->count;
            TEXRES__TRY(read_accessor(g, in, 1, ac->times, NULL));
            TEXRES__TRY(read_accessor(g, out, ncomp, ac->values, NULL));
            for (uint32_t k = 1; k < ac->count; k++)
                if (!(ac->times[k] > ac->times[k - 1])) {
                    r = gerr(g, TEXRES_ERROR_INVALID_DATA, "%s: input accessor %d: times are not strictly increasing "
                             "at key %u", what, in, k);
                    goto fail;
                }
            double t0 = ac->times[0], t1 = ac->times[ac->count - 1];
            if (!any || t0 < sc->anim_start)
                sc->anim_start = t0;
            if (!any || t1 > sc->anim_end)
                sc->anim_end = t1;
            any = true;
        }
    }
fail:
    texres__free(g->ctx, anims);
    return r;
}

/* ------------------------------------------------------------------ entry */

/* The scene of an opened document (the reader's part after the container);
 * closes the document. */
static texres_result load_doc(gltf *g, const texres_load_options *opts)
{
    texres_context *ctx = g->ctx;
    texres_result r = TEXRES_OK;
    g->root = g->doc.root;
    g->dir = g->doc.dir;
    TEXRES__TRY(check_asset(g));
    TEXRES__TRY(j_table(g, "buffers", &g->j_buffers, &g->n_buffers));
    TEXRES__TRY(j_table(g, "bufferViews", &g->j_views, &g->n_views));
    TEXRES__TRY(j_table(g, "accessors", &g->j_accessors, &g->n_accessors));
    TEXRES__TRY(j_table(g, "images", &g->j_images, &g->n_images));
    TEXRES__TRY(j_table(g, "textures", &g->j_textures, &g->n_textures));
    TEXRES__TRY(j_table(g, "materials", &g->j_materials, &g->n_materials));
    TEXRES__TRY(j_table(g, "meshes", &g->j_meshes, &g->n_meshes));
    TEXRES__TRY(j_table(g, "nodes", &g->j_nodes, &g->n_nodes));
    TEXRES__TRY(j_table(g, "cameras", &g->j_cameras, &g->n_cameras));
    TEXRES__TRY(j_table(g, "scenes", &g->j_scenes, &g->n_scenes));
    const cJSON *arr;
    TEXRES__TRY(j_arr(g, g->root, "samplers", "glTF", &arr));
    g->n_samplers = arr ? cJSON_GetArraySize(arr) : 0;
    TEXRES__TRY(j_arr(g, g->root, "skins", "glTF", &arr));
    g->n_skins = arr ? cJSON_GetArraySize(arr) : 0;

    TEXRES__TRY(parse_buffers(g));
    TEXRES__TRY(parse_accessors(g));
    TEXRES__TRY(parse_textures(g));
    TEXRES__TRY(parse_cameras(g));
    TEXRES__TRY(parse_nodes(g));
    TEXRES__TRY(load_images(g));
    TEXRES__TRY(load_materials(g));
    TEXRES__TRY(load_meshes(g));
    TEXRES__TRY(load_scene(g, opts));
    TEXRES__TRY(parse_animations(g));
fail:
    for (int i = 0; g->buffers && i < g->n_buffers; i++) {
        texres__free(ctx, g->buffers[i].owned);
        if (g->buffers[i].mapped)
            texres__unmap_file(g->buffers[i].data, g->buffers[i].mapped);
    }
    texres__free(ctx, g->buffers);
    for (int i = 0; g->views && i < g->n_views; i++)
        texres__free(ctx, g->views[i].decoded);
    texres__free(ctx, g->views);
    texres__free(ctx, g->accessors);
    texres__free(ctx, g->texture_image);
    texres__free(ctx, g->prim_start);
    texres__free(ctx, g->prim_mesh);
    texres__free(ctx, g->nodes);
    texres__free(ctx, g->cameras);
    texres__free(ctx, g->j_buffers);
    texres__free(ctx, g->j_views);
    texres__free(ctx, g->j_accessors);
    texres__free(ctx, g->j_images);
    texres__free(ctx, g->j_textures);
    texres__free(ctx, g->j_materials);
    texres__free(ctx, g->j_meshes);
    texres__free(ctx, g->j_nodes);
    texres__free(ctx, g->j_cameras);
    texres__free(ctx, g->j_scenes);
    texres__gltf_doc_close(&g->doc);
    return r;
}

texres_result texres__gltf_load(texres_scene *scene, const char *path, const texres_load_options *opts)
{
    gltf g = {.ctx = scene->ctx, .scene = scene, .path = path};
    texres_result r = texres__gltf_doc_open(scene->ctx, path, 0, &g.doc);
    if (r != TEXRES_OK)
        return r; /* the message already names the path */
    return load_doc(&g, opts);
}

texres_result texres__gltf_load_memory(texres_scene *scene, const char *name, const void *data, size_t size,
                                       const texres_resolver *resolver, const texres_load_options *opts)
{
    gltf g = {.ctx = scene->ctx, .scene = scene, .path = name};
    texres_result r = texres__gltf_doc_open_memory(scene->ctx, name, data, size, resolver, 0, &g.doc);
    if (r != TEXRES_OK)
        return r;
    return load_doc(&g, opts);
}
