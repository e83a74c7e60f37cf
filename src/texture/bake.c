/* texres_bake: writes the scene with every texture at its chosen size into a
 * fresh folder — images decoded, resized for their kind and re-encoded in
 * their format (or copied byte for byte when the size is kept), procedural
 * textures synthesized, the glTF re-read with cJSON and only its image (and,
 * for GLB, buffer-view) entries changed, and report.json.
 * Invariants: the input is only read; everything is written into a
 * temporary folder beside the output, renamed into place at the end (so a
 * failure leaves nothing); every file name written is made here from an
 * index and a sanitized base name, never taken from a URI. */
#define _XOPEN_SOURCE 700 /* nftw */
#include "texture.h"
#include "../estimate/estimate.h"
#include "../image/decode.h"
#include "../image/resize.h"
#include "../scene/uri.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <dirent.h>
#include <ftw.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#define GLB_MAGIC 0x46546C67u
#define GLB_JSON 0x4E4F534Au
#define GLB_BIN 0x004E4942u
#define NAME_MAX_BASE 96
#define DEFAULT_JPEG_QUALITY 95

typedef enum item_action {
    ACT_COPY = 0, /* keep the encoded bytes */
    ACT_RESIZE,   /* decode, resize (or keep the size for a fold), encode */
    ACT_SYNTH,    /* synthesize at the chosen size, encode PNG */
} item_action;

/* A normal map whose lost length widens this item's roughness (Toksvig). */
typedef struct fold_source {
    int item;        /* the normal map's item */
    float factor;    /* the material's roughnessFactor */
} fold_source;

/* One texture to write: a glTF image (image >= 0) or, for scenes without a
 * glTF file, a scene texture. */
typedef struct item {
    int texture;                 /* scene texture id, or -1 (a glTF image no texture came from) */
    int image;                   /* glTF image index, or -1 */
    item_action action;
    texres__resize_kind kind;
    int w, h, orig_w, orig_h;
    /* source: encoded bytes (borrowed from a buffer, or owned) or a file */
    const uint8_t *src;
    size_t src_size;
    uint8_t *src_owned;
    char *src_path;
    texres__image_format src_format;
    int dup_of;                  /* item with the same output, or -1 */
    /* output */
    char *name;                  /* file name in the output folder */
    const char *mime;
    uint8_t *out;                /* owned encoded bytes; NULL with ACT_COPY (src is written) */
    size_t out_size;
    bool kept;                   /* could not be resized (format texres cannot decode): kept as it was */
    /* Toksvig */
    bool want_length;            /* a normal map some fold reads */
    float *length;               /* w*h mean-normal lengths, when resized */
    fold_source *folds;
    int fold_count;
    bool folded;
    /* outcome */
    texres_result r;
    char error[TEXRES__ERROR_MAX];
    double decode_ms, resize_ms, encode_ms, synth_ms;
} item;

typedef struct bake {
    texres_context *ctx;
    texres_estimate *est;
    texres_scene *scene;
    texres_bake_options o;
    const char *out_dir;
    char *tmp_dir;
    char *dir;                   /* the scene's folder with a trailing '/', or "" */
    bool glb, embed;             /* GLB output; images embedded in its BIN chunk */
    uint8_t *file;               /* the scene file */
    size_t file_size;
    const uint8_t *bin;          /* GLB BIN chunk */
    size_t bin_size;
    cJSON *root;
    cJSON **j_images, **j_views, **j_buffers;
    int n_images, n_views, n_buffers;
    uint8_t **buffer_data;       /* per buffer: loaded bytes (owned unless the BIN), or NULL */
    size_t *buffer_size;
    item *items;
    int n_items;
    char **names;                /* file names taken in the output folder */
    int n_names, cap_names;
    int *order;                  /* work items of a phase, largest first */
} bake;

static texres_result oom(bake *b) { return texres__error(b->ctx, TEXRES_ERROR_OUT_OF_MEMORY, "bake: out of memory"); }

static const char *scene_name(const bake *b) { return b->scene->path ? b->scene->path : "scene"; }

static cJSON *jget(const cJSON *o, const char *k) { return cJSON_GetObjectItemCaseSensitive(o, k); }

static bool j_index(const cJSON *o, const char *k, int count, int *out)
{
    const cJSON *v = jget(o, k);
    if (!cJSON_IsNumber(v) || v->valuedouble != floor(v->valuedouble) || v->valuedouble < 0 ||
        v->valuedouble >= count)
        return false;
    *out = (int)v->valuedouble;
    return true;
}

static uint32_t rd_le32(const uint8_t *p)
{
    return (uint32_t)p[3] << 24 | (uint32_t)p[2] << 16 | (uint32_t)p[1] << 8 | p[0];
}

static void wr_le32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v, p[1] = (uint8_t)(v >> 8), p[2] = (uint8_t)(v >> 16), p[3] = (uint8_t)(v >> 24);
}

static double now_ms(void) { return texres__now_ms(); }

/* ------------------------------------------------------------------ names and paths */

/* Percent-encodes everything but RFC 3986 unreserved characters. */
static char *uri_encode(texres_context *ctx, const char *s)
{
    size_t n = strlen(s);
    char *p = texres__alloc(ctx, 3 * n + 1);
    if (!p)
        return NULL;
    size_t o = 0;
    for (size_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)s[i];
        if ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '.' ||
            c == '_' || c == '~') {
            p[o++] = (char)c;
        } else {
            static const char hex[] = "0123456789ABCDEF";
            p[o++] = '%', p[o++] = hex[c >> 4], p[o++] = hex[c & 15];
        }
    }
    p[o] = 0;
    return p;
}

/* The last path component of s, reduced to [A-Za-z0-9._-], without leading
 * dots, at most NAME_MAX_BASE characters (keeping the extension), or
 * fallback when nothing is left. */
static void sanitize_base(const char *s, const char *fallback, char out[NAME_MAX_BASE + 1])
{
    const char *b = s ? s : "";
    for (const char *p = b; *p; p++)
        if (*p == '/' || *p == '\\')
            b = p + 1;
    char tmp[1024];
    size_t o = 0;
    for (const char *p = b; *p && o < sizeof tmp - 1; p++) {
        unsigned char c = (unsigned char)*p;
        bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '_' ||
                  c == '.';
        tmp[o++] = ok ? (char)c : '_';
    }
    tmp[o] = 0;
    const char *t = tmp;
    while (*t == '.')
        t++;
    if (!*t)
        t = fallback;
    size_t n = strlen(t);
    if (n > NAME_MAX_BASE) { /* keep the extension */
        const char *dot = strrchr(t, '.');
        size_t ext = dot && strlen(dot) <= 8 ? strlen(dot) : 0;
        memcpy(out, t, NAME_MAX_BASE - ext);
        memcpy(out + NAME_MAX_BASE - ext, t + n - ext, ext);
        out[NAME_MAX_BASE] = 0;
    } else {
        memcpy(out, t, n + 1);
    }
}

/* Replaces (or adds) the extension of base so it names format. */
static void set_extension(char base[NAME_MAX_BASE + 16], texres__image_format f)
{
    const char *ext = f == TEXRES__IMAGE_JPEG ? ".jpg" : f == TEXRES__IMAGE_PNG ? ".png" : NULL;
    if (!ext)
        return;
    char *dot = strrchr(base, '.');
    if (dot) {
        if ((f == TEXRES__IMAGE_JPEG && (!strcasecmp(dot, ".jpg") || !strcasecmp(dot, ".jpeg"))) ||
            (f == TEXRES__IMAGE_PNG && !strcasecmp(dot, ".png")))
            return;
    }
    strcat(base, ext);
}

static bool name_taken(const bake *b, const char *n)
{
    for (int i = 0; i < b->n_names; i++)
        if (strcmp(b->names[i], n) == 0)
            return true;
    return false;
}

/* Reserves a file name in the output folder: want, else "<prefix><k>_want".
 * Returns the owned copy (kept in b->names), NULL when out of memory. */
static char *take_name(bake *b, const char *want, const char *prefix)
{
    char buf[NAME_MAX_BASE + 64];
    snprintf(buf, sizeof buf, "%s", want);
    for (int k = 1; name_taken(b, buf) && k < 100000; k++)
        snprintf(buf, sizeof buf, "%s%d_%s", prefix, k, want);
    if (name_taken(b, buf))
        return NULL;
    size_t cap = (size_t)b->cap_names;
    if (!texres__grow(b->ctx, (void **)&b->names, &cap, (size_t)b->n_names + 1, sizeof *b->names))
        return NULL;
    b->cap_names = (int)cap;
    char *c = texres__strdup(b->ctx, buf);
    if (c)
        b->names[b->n_names++] = c;
    return c;
}

static char *path_join(texres_context *ctx, const char *dir, const char *name)
{
    size_t n = strlen(dir) + strlen(name) + 2;
    char *p = texres__alloc(ctx, n);
    if (p)
        snprintf(p, n, "%s/%s", dir, name);
    return p;
}

/* Percent-decodes uri (for output names); NULL when it cannot be. */
static char *uri_decode(texres_context *ctx, const char *uri)
{
    char *p = NULL;
    return texres__uri_resolve(ctx, "", uri, &p) == TEXRES_OK ? p : NULL;
}

/* File path of a relative (or absolute-path) URI against the scene's folder;
 * NULL (error in the context) when it is no file reference. */
static char *resolve_uri(bake *b, const char *uri)
{
    char *p = NULL;
    return texres__uri_resolve(b->ctx, b->dir, uri, &p) == TEXRES_OK ? p : NULL;
}

/* Bytes of a "data:...;base64,..." URI; false when malformed. */
static bool data_uri_decode(texres_context *ctx, const char *uri, uint8_t **out, size_t *out_size)
{
    return texres__data_uri_decode(ctx, uri, out, out_size, NULL, NULL) == TEXRES_OK;
}

/* ------------------------------------------------------------------ folders */

static int rm_entry(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
    (void)st, (void)flag, (void)ftw;
    remove(path);
    return 0;
}

static void remove_tree(const char *path) { nftw(path, rm_entry, 16, FTW_DEPTH | FTW_PHYS); }

/* 1: exists and is an empty folder, 0: does not exist, 2: non-empty folder,
 * 3: exists and is not a folder. */
static int out_dir_state(const char *path)
{
    struct stat st;
    if (lstat(path, &st) != 0)
        return 0;
    if (!S_ISDIR(st.st_mode))
        return 3;
    DIR *d = opendir(path);
    if (!d)
        return 2;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL)
        if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0)
            n++;
    closedir(d);
    return n == 0 ? 1 : 2;
}

/* ------------------------------------------------------------------ scene file */

static texres_result read_scene(bake *b)
{
    texres_result r = texres__read_file(b->ctx, b->scene->path, &b->file, &b->file_size);
    if (r != TEXRES_OK)
        return r;
    const char *path = b->scene->path;
    const uint8_t *json = b->file;
    size_t jlen = b->file_size;
    if (b->file_size >= 4 && rd_le32(b->file) == GLB_MAGIC) {
        b->glb = true;
        if (b->file_size < 20)
            return texres__error(b->ctx, TEXRES_ERROR_INVALID_DATA, "%s: truncated GLB", path);
        size_t total = rd_le32(b->file + 8);
        if (total > b->file_size)
            total = b->file_size;
        jlen = rd_le32(b->file + 12);
        if (rd_le32(b->file + 16) != GLB_JSON || jlen > total - 20)
            return texres__error(b->ctx, TEXRES_ERROR_INVALID_DATA, "%s: bad GLB JSON chunk", path);
        json = b->file + 20;
        size_t p = 20 + jlen;
        while (p + 8 <= total) {
            uint32_t clen = rd_le32(b->file + p), ctype = rd_le32(b->file + p + 4);
            if (clen > total - p - 8)
                break;
            if (ctype == GLB_BIN && !b->bin) {
                b->bin = b->file + p + 8;
                b->bin_size = clen;
            }
            p += 8 + (size_t)clen;
        }
    }
    if (jlen >= 3 && json[0] == 0xef && json[1] == 0xbb && json[2] == 0xbf)
        json += 3, jlen -= 3;
    b->root = cJSON_ParseWithLength((const char *)json, jlen);
    if (!b->root || !cJSON_IsObject(b->root))
        return texres__error(b->ctx, TEXRES_ERROR_INVALID_DATA, "%s: JSON does not parse", path);
    return TEXRES_OK;
}

static texres_result table(bake *b, const char *key, cJSON ***out, int *count)
{
    cJSON *arr = jget(b->root, key);
    *out = NULL;
    *count = 0;
    if (!arr)
        return TEXRES_OK;
    if (!cJSON_IsArray(arr))
        return texres__error(b->ctx, TEXRES_ERROR_INVALID_DATA, "%s: %s is not an array", scene_name(b), key);
    int n = cJSON_GetArraySize(arr);
    cJSON **t = texres__calloc(b->ctx, (size_t)n + 1, sizeof *t);
    if (!t)
        return oom(b);
    int i = 0;
    cJSON *e;
    cJSON_ArrayForEach(e, arr) t[i++] = e;
    *out = t;
    *count = n;
    return TEXRES_OK;
}

/* Loads buffer bi (external file, data URI or the GLB BIN). */
static texres_result load_buffer(bake *b, int bi)
{
    if (b->buffer_data[bi] || (bi == 0 && b->bin && !jget(b->j_buffers[0], "uri")))
        return TEXRES_OK;
    const cJSON *uri = jget(b->j_buffers[bi], "uri");
    if (!cJSON_IsString(uri))
        return texres__error(b->ctx, TEXRES_ERROR_INVALID_DATA, "%s: buffer %d has no uri", scene_name(b), bi);
    if (strncmp(uri->valuestring, "data:", 5) == 0) {
        if (!data_uri_decode(b->ctx, uri->valuestring, &b->buffer_data[bi], &b->buffer_size[bi]))
            return texres__error(b->ctx, TEXRES_ERROR_INVALID_DATA, "%s: buffer %d: bad data URI", scene_name(b), bi);
        return TEXRES_OK;
    }
    char *path = resolve_uri(b, uri->valuestring);
    if (!path)
        return texres__error(b->ctx, TEXRES_ERROR_UNSUPPORTED, "%s: buffer %d: uri '%.64s' is not a file",
                             scene_name(b), bi, uri->valuestring);
    texres_result r = texres__read_file(b->ctx, path, &b->buffer_data[bi], &b->buffer_size[bi]);
    texres__free(b->ctx, path);
    return r;
}

static texres_result view_bytes(bake *b, int vi, const uint8_t **out, size_t *out_size)
{
    int bi;
    const cJSON *v = b->j_views[vi];
    if (!j_index(v, "buffer", b->n_buffers, &bi))
        return texres__error(b->ctx, TEXRES_ERROR_INVALID_DATA, "%s: bufferView %d: bad buffer", scene_name(b), vi);
    texres_result r = load_buffer(b, bi);
    if (r != TEXRES_OK)
        return r;
    const uint8_t *data = b->buffer_data[bi];
    size_t size = b->buffer_size[bi];
    if (!data)
        data = b->bin, size = b->bin_size;
    const cJSON *jo = jget(v, "byteOffset"), *jl = jget(v, "byteLength");
    double off = cJSON_IsNumber(jo) ? jo->valuedouble : 0, len = cJSON_IsNumber(jl) ? jl->valuedouble : -1;
    if (!(off >= 0) || !(len >= 0) || off + len > (double)size)
        return texres__error(b->ctx, TEXRES_ERROR_INVALID_DATA, "%s: bufferView %d is outside its buffer",
                             scene_name(b), vi);
    *out = data + (size_t)off;
    *out_size = (size_t)len;
    return TEXRES_OK;
}

/* ------------------------------------------------------------------ planning */

static texres__resize_kind kind_of(uint32_t kinds)
{
    if (kinds & (1u << TEXRES_KIND_NORMAL | 1u << TEXRES_KIND_CLEARCOAT_NORMAL))
        return TEXRES__RESIZE_NORMAL;
    const uint32_t colour = 1u << TEXRES_KIND_BASE_COLOR | 1u << TEXRES_KIND_EMISSIVE | 1u << TEXRES_KIND_SHEEN_COLOR |
                            1u << TEXRES_KIND_SPECULAR_COLOR | 1u << TEXRES_KIND_DIFFUSE_TRANSMISSION_COLOR;
    return (kinds & colour) ? TEXRES__RESIZE_COLOR : TEXRES__RESIZE_DATA;
}

static const char *mime_of(texres__image_format f)
{
    switch (f) {
    case TEXRES__IMAGE_PNG: return "image/png";
    case TEXRES__IMAGE_JPEG: return "image/jpeg";
    case TEXRES__IMAGE_WEBP: return "image/webp";
    case TEXRES__IMAGE_KTX2: return "image/ktx2";
    case TEXRES__IMAGE_EXR: return "image/x-exr";
    default: return "application/octet-stream";
    }
}

/* Fills one item's source, size and action from its texture's result. */
static texres_result plan_item(bake *b, item *it, const cJSON *jimage)
{
    texres_context *ctx = b->ctx;
    texres_result r = TEXRES_OK;
    char what[64];
    snprintf(what, sizeof what, "image %d", it->image >= 0 ? it->image : it->texture);
    const texres__texture *t = it->texture >= 0 ? &b->scene->textures[it->texture] : NULL;
    const texres_texture_result *res = it->texture >= 0 ? &b->est->results[it->texture] : NULL;
    it->dup_of = -1;
    it->kind = kind_of(res ? res->kinds : 0);
    if (t && t->desc.source != TEXRES_SOURCE_IMAGE) {
        it->action = ACT_SYNTH;
        it->w = res->chosen[0], it->h = res->chosen[1];
        if (b->o.reference_sizes && t->desc.width > 0 && t->desc.height > 0)
            it->w = t->desc.width, it->h = t->desc.height;
        it->src_format = TEXRES__IMAGE_PNG;
        return TEXRES_OK;
    }
    /* the encoded source */
    if (jimage) {
        const cJSON *uri = jget(jimage, "uri");
        int view;
        if (cJSON_IsString(uri) && strncmp(uri->valuestring, "data:", 5) == 0) {
            if (!data_uri_decode(ctx, uri->valuestring, &it->src_owned, &it->src_size))
                return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: %s: bad data URI", scene_name(b), what);
            it->src = it->src_owned;
        } else if (cJSON_IsString(uri)) {
            it->src_path = resolve_uri(b, uri->valuestring);
            if (!it->src_path)
                return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED, "%s: %s: uri '%.64s' is not a file",
                                     scene_name(b), what, uri->valuestring);
        } else if (j_index(jimage, "bufferView", b->n_views, &view)) {
            TEXRES__TRY(view_bytes(b, view, &it->src, &it->src_size));
        } else {
            return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: %s has neither uri nor bufferView",
                                 scene_name(b), what);
        }
    } else if (t && t->uri) {
        it->src_path = texres__strdup(ctx, t->uri);
        if (!it->src_path)
            return oom(b);
    } else {
        return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED, "%s: texture %d has no image to bake", scene_name(b),
                             it->texture);
    }
    /* its format and size, from the header */
    texres__image_info info = {0};
    if (it->src_path) {
        r = texres__image_probe_file(ctx, it->src_path, &info);
    } else {
        r = texres__image_probe(ctx, it->src, it->src_size, what, &info);
    }
    if (r != TEXRES_OK && r != TEXRES_ERROR_UNSUPPORTED)
        return r;
    it->src_format = r == TEXRES_OK ? info.format : TEXRES__IMAGE_UNKNOWN;
    it->orig_w = info.width, it->orig_h = info.height;
    it->w = res && !b->o.reference_sizes ? res->chosen[0] : info.width;
    it->h = res && !b->o.reference_sizes ? res->chosen[1] : info.height;
    bool decodable = it->src_format == TEXRES__IMAGE_PNG || it->src_format == TEXRES__IMAGE_JPEG ||
                     it->src_format == TEXRES__IMAGE_EXR;
    if (r != TEXRES_OK || (it->w == it->orig_w && it->h == it->orig_h) || it->w <= 0 || it->h <= 0) {
        it->action = ACT_COPY;
    } else if (!decodable) {
        it->action = ACT_COPY;
        it->kept = true;
        texres__log(ctx, TEXRES_LOG_WARNING, "%s: %s: texres cannot decode %s images; kept at %dx%d", scene_name(b),
                    what, mime_of(it->src_format), it->orig_w, it->orig_h);
    } else {
        it->action = ACT_RESIZE;
    }
    if (it->action == ACT_COPY && !it->kept && r == TEXRES_OK)
        it->w = it->orig_w, it->h = it->orig_h;
    return TEXRES_OK;
fail:
    return r;
}

static bool same_transform(const texres_texture_slot *a, const texres_texture_slot *b)
{
    return a->uv_set == b->uv_set && a->offset[0] == b->offset[0] && a->offset[1] == b->offset[1] &&
           a->rotation == b->rotation && a->scale[0] == b->scale[0] && a->scale[1] == b->scale[1];
}

/* --fold-normal-variance: for every material with a normal map and a
 * metallic-roughness texture on the same UVs, the roughness texture reads
 * the normal map's lost length. */
static texres_result plan_folds(bake *b, const int *item_of_texture)
{
    for (size_t m = 0; m < b->scene->material_count; m++) {
        const texres_material_desc *md = &b->scene->materials[m].desc;
        const texres_texture_slot *ns = NULL, *rs = NULL;
        for (int s = 0; s < md->slot_count; s++) {
            const texres_texture_slot *sl = &md->slots[s];
            if (sl->texture < 0)
                continue;
            if (sl->kind == TEXRES_KIND_NORMAL)
                ns = sl;
            else if (sl->kind == TEXRES_KIND_METALLIC_ROUGHNESS)
                rs = sl;
        }
        if (!ns || !rs)
            continue;
        int ni = item_of_texture[ns->texture], ri = item_of_texture[rs->texture];
        if (ni < 0 || ri < 0 || ni == ri)
            continue;
        item *n = &b->items[ni], *rit = &b->items[ri];
        if (n->action != ACT_RESIZE || n->kind != TEXRES__RESIZE_NORMAL)
            continue; /* a normal map kept at its size loses nothing */
        if (!same_transform(ns, rs)) {
            texres__log(b->ctx, TEXRES_LOG_WARNING,
                        "%s: material %zu: normal and roughness maps use different UVs; roughness not widened",
                        scene_name(b), m);
            continue;
        }
        if (!(md->roughness > 0)) {
            continue;
        }
        if (!(rit->src_format == TEXRES__IMAGE_PNG || rit->src_format == TEXRES__IMAGE_JPEG) ||
            rit->action == ACT_SYNTH)
            continue;
        fold_source *f = texres__realloc(b->ctx, rit->folds, ((size_t)rit->fold_count + 1) * sizeof *f);
        if (!f)
            return oom(b);
        rit->folds = f;
        f[rit->fold_count++] = (fold_source){.item = ni, .factor = md->roughness};
        n->want_length = true;
        rit->action = ACT_RESIZE; /* re-encoded, at its chosen size (which may be the original) */
    }
    return TEXRES_OK;
}

/* Items with the same source, size and kind share one output. */
static void plan_duplicates(bake *b)
{
    for (int i = 0; i < b->n_items; i++) {
        item *a = &b->items[i];
        if (a->action == ACT_SYNTH || a->fold_count)
            continue;
        for (int j = 0; j < i; j++) {
            item *o = &b->items[j];
            if (o->dup_of >= 0 || o->action == ACT_SYNTH || o->fold_count || o->w != a->w || o->h != a->h ||
                o->kind != a->kind)
                continue;
            bool same = (a->src_path && o->src_path && strcmp(a->src_path, o->src_path) == 0) ||
                        (a->src && o->src && a->src == o->src && a->src_size == o->src_size);
            if (same) {
                a->dup_of = j;
                break;
            }
        }
    }
}

/* ------------------------------------------------------------------ work */

static void item_fail(item *it, texres_context *wctx, texres_result r)
{
    it->r = r;
    snprintf(it->error, sizeof it->error, "%s", wctx->error);
}

static float bilinear(const float *img, int w, int h, float x, float y)
{
    x = x < 0 ? 0 : x > (float)(w - 1) ? (float)(w - 1) : x;
    y = y < 0 ? 0 : y > (float)(h - 1) ? (float)(h - 1) : y;
    int x0 = (int)x, y0 = (int)y, x1 = x0 + 1 < w ? x0 + 1 : x0, y1 = y0 + 1 < h ? y0 + 1 : y0;
    float fx = x - (float)x0, fy = y - (float)y0;
    float a = img[(size_t)y0 * w + x0] * (1 - fx) + img[(size_t)y0 * w + x1] * fx;
    float c = img[(size_t)y1 * w + x0] * (1 - fx) + img[(size_t)y1 * w + x1] * fx;
    return a * (1 - fy) + c * fy;
}

/* Widens the roughness (green) channel by the fold sources' lost length. */
static void apply_folds(bake *b, item *it, texres__pixels *px)
{
    if (px->channels < 2)
        return;
    int W = px->width, H = px->height, C = px->channels;
    float maxv = px->bytes_per_channel == 1 ? 255.0f : 65535.0f;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            size_t i = ((size_t)y * W + x) * C + 1;
            float t = px->bytes_per_channel == 1 ? ((uint8_t *)px->data)[i] / maxv : ((uint16_t *)px->data)[i] / maxv;
            float best = t;
            for (int k = 0; k < it->fold_count; k++) {
                const item *n = &b->items[it->folds[k].item];
                if (!n->length)
                    continue;
                float u = ((float)x + 0.5f) / (float)W, v = ((float)y + 0.5f) / (float)H;
                float len = bilinear(n->length, n->w, n->h, u * n->w - 0.5f, v * n->h - 0.5f);
                float f = it->folds[k].factor;
                float nt = texres__toksvig_roughness(t * f, len) / f;
                if (nt > best)
                    best = nt;
            }
            if (best > 1)
                best = 1;
            long q = lrintf(best * maxv);
            if (px->bytes_per_channel == 1)
                ((uint8_t *)px->data)[i] = (uint8_t)q;
            else
                ((uint16_t *)px->data)[i] = (uint16_t)q;
        }
    it->folded = true;
}

static texres_result synthesize(bake *b, texres_context *wctx, item *it, texres__pixels *out)
{
    const texres__texture *t = &b->scene->textures[it->texture];
    int C = t->desc.channels >= 1 && t->desc.channels <= 4 ? t->desc.channels : 4;
    texres__pixels px = {.width = it->w, .height = it->h, .channels = C, .bytes_per_channel = 1};
    size_t n;
    if (!texres__mul_ok((size_t)it->w * (size_t)it->h, (size_t)C, &n) || n > SIZE_MAX / sizeof(float))
        return texres__error(wctx, TEXRES_ERROR_LIMIT, "%s: %dx%d is too large", t->name, it->w, it->h);
    texres_result r = texres__pixels_alloc(wctx, &px, t->name ? t->name : "texture");
    if (r != TEXRES_OK)
        return r;
    float *f = texres__alloc(wctx, n * sizeof *f);
    if (!f) {
        texres__pixels_free(wctx, &px);
        return texres__error(wctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", t->name);
    }
    r = texres__texture_synthesize(wctx, t, it->w, it->h, C, f);
    if (r == TEXRES_OK)
        for (size_t i = 0; i < n; i++) {
            float v = f[i] < 0 ? 0 : f[i] > 1 ? 1 : f[i];
            ((uint8_t *)px.data)[i] = (uint8_t)lrintf(v * 255.0f);
        }
    texres__free(wctx, f);
    if (r != TEXRES_OK) {
        texres__pixels_free(wctx, &px);
        return r;
    }
    *out = px;
    return TEXRES_OK;
}

static void process(bake *b, item *it, bool serial)
{
    texres_context wctx = *b->ctx; /* private error buffer; no progress from workers */
    wctx.progress = NULL;
    wctx.error[0] = 0;
    texres_result r;
    texres__pixels src = {0}, dst = {0};
    uint8_t *file = NULL;
    const char *label = it->src_path ? it->src_path : it->name;
    double t0 = now_ms();
    if (it->action == ACT_SYNTH) {
        r = synthesize(b, &wctx, it, &dst);
        if (r != TEXRES_OK)
            goto fail;
        it->synth_ms += now_ms() - t0;
    } else {
        const uint8_t *data = it->src;
        size_t size = it->src_size;
        if (it->src_path) {
            r = texres__read_file(&wctx, it->src_path, &file, &size);
            if (r != TEXRES_OK)
                goto fail;
            data = file;
        }
        r = texres__image_decode(&wctx, data, size, label, &src);
        if (r != TEXRES_OK)
            goto fail;
        double t1 = now_ms();
        it->decode_ms += t1 - t0;
        if (src.width != it->w || src.height != it->h) {
            size_t n;
            if (it->want_length) {
                if (!texres__mul_ok((size_t)it->w, (size_t)it->h, &n) ||
                    !(it->length = texres__alloc(&wctx, n * sizeof *it->length))) {
                    r = texres__error(&wctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", label);
                    goto fail;
                }
            }
            texres__resize_options ro = {.kind = it->kind,
                                         .filter = b->o.filter == TEXRES_BAKE_FILTER_KAISER ? TEXRES__FILTER_KAISER
                                                                                            : TEXRES__FILTER_LANCZOS3,
                                         .serial = serial,
                                         .out_normal_length = it->length};
            r = texres__resize(&wctx, &src, it->w, it->h, &ro, label, &dst);
            if (r != TEXRES_OK)
                goto fail;
            texres__pixels_free(&wctx, &src);
        } else {
            dst = src;
            memset(&src, 0, sizeof src);
        }
        if (it->fold_count)
            apply_folds(b, it, &dst);
        it->resize_ms += now_ms() - t1;
    }
    double t2 = now_ms();
    if (it->src_format == TEXRES__IMAGE_EXR) {
        r = texres__image_encode_exr(&wctx, &dst, label, &it->out, &it->out_size);
    } else if (it->src_format == TEXRES__IMAGE_JPEG) {
        int q = b->o.jpeg_quality > 0 ? b->o.jpeg_quality : DEFAULT_JPEG_QUALITY;
        r = texres__image_encode_jpeg(&wctx, &dst, q, it->kind != TEXRES__RESIZE_COLOR, label, &it->out,
                                      &it->out_size);
    } else {
        r = texres__image_encode_png(&wctx, &dst, label, &it->out, &it->out_size);
    }
    if (r != TEXRES_OK)
        goto fail;
    it->encode_ms += now_ms() - t2;
    texres__pixels_free(&wctx, &dst);
    texres__free(&wctx, file);
    return;
fail:
    item_fail(it, &wctx, r);
    texres__pixels_free(&wctx, &src);
    texres__pixels_free(&wctx, &dst);
    texres__free(&wctx, file);
}

static void process_task(void *user, int index, int worker)
{
    (void)worker;
    bake *b = user;
    process(b, &b->items[b->order[index]], true);
}

static double item_cost(const item *it) { return (double)it->orig_w * it->orig_h + (double)it->w * it->h; }

/* Runs every item of the phase (0: all but the folds, 1: the folds). */
static texres_result run_phase(bake *b, int phase)
{
    int n = 0;
    for (int i = 0; i < b->n_items; i++) {
        item *it = &b->items[i];
        if (it->action == ACT_COPY || it->dup_of >= 0 || (phase == 0) != (it->fold_count == 0))
            continue;
        b->order[n++] = i;
    }
    /* largest first, so no big image starts last */
    for (int i = 1; i < n; i++)
        for (int j = i; j > 0 && item_cost(&b->items[b->order[j]]) > item_cost(&b->items[b->order[j - 1]]); j--) {
            int t = b->order[j];
            b->order[j] = b->order[j - 1];
            b->order[j - 1] = t;
        }
    if (n == 0)
        return TEXRES_OK;
    int threads = b->ctx->threads;
    if (n < threads) { /* few images: one at a time, each resized on every thread */
        for (int i = 0; i < n; i++) {
            process(b, &b->items[b->order[i]], false);
            if (texres__progress(b->ctx, "bake", (uint64_t)i + 1, (uint64_t)n))
                return texres__error(b->ctx, TEXRES_ERROR_CANCELLED, "bake: cancelled");
        }
    } else if (texres__parallel_for(b->ctx, n, process_task, b, "bake")) {
        return texres__error(b->ctx, TEXRES_ERROR_CANCELLED, "bake: cancelled");
    }
    for (int i = 0; i < b->n_items; i++) /* the first failure in item order, whatever the threads did */
        if (b->items[i].r != TEXRES_OK)
            return texres__error(b->ctx, b->items[i].r, "%s", b->items[i].error);
    return TEXRES_OK;
}

/* ------------------------------------------------------------------ output */

static texres_result write_file(bake *b, const char *name, const void *data, size_t size)
{
    char *path = path_join(b->ctx, b->tmp_dir, name);
    if (!path)
        return oom(b);
    texres_result r = TEXRES_OK;
    FILE *f = fopen(path, "wbx");
    if (!f) {
        r = texres__error(b->ctx, TEXRES_ERROR_IO, "%s: %s", path, strerror(errno));
    } else {
        size_t put = size ? fwrite(data, 1, size, f) : 0;
        int bad = put != size || fflush(f) != 0;
        int e = errno;
        bad |= fclose(f) != 0;
        if (bad)
            r = texres__error(b->ctx, TEXRES_ERROR_IO, "%s: write failed: %s", path, strerror(e ? e : errno));
    }
    texres__free(b->ctx, path);
    return r;
}

static const item *output_of(const bake *b, const item *it)
{
    return it->dup_of >= 0 ? &b->items[it->dup_of] : it;
}

static void output_bytes(const item *it, const uint8_t **data, size_t *size)
{
    *data = it->out ? it->out : it->src;
    *size = it->out ? it->out_size : it->src_size;
}

/* Reads the bytes of a copied item kept in a file. */
static texres_result load_copy_sources(bake *b)
{
    for (int i = 0; i < b->n_items; i++) {
        item *it = &b->items[i];
        if (it->action != ACT_COPY || it->dup_of >= 0 || !it->src_path)
            continue;
        texres_result r = texres__read_file(b->ctx, it->src_path, &it->src_owned, &it->src_size);
        if (r != TEXRES_OK)
            return r;
        it->src = it->src_owned;
    }
    return TEXRES_OK;
}

static texres_result set_string(bake *b, cJSON *obj, const char *key, const char *value)
{
    cJSON *s = cJSON_CreateString(value);
    if (!s)
        return oom(b);
    if (jget(obj, key))
        cJSON_ReplaceItemInObjectCaseSensitive(obj, key, s);
    else
        cJSON_AddItemToObject(obj, key, s);
    return TEXRES_OK;
}

static texres_result set_number(bake *b, cJSON *obj, const char *key, double value)
{
    cJSON *s = cJSON_CreateNumber(value);
    if (!s)
        return oom(b);
    if (jget(obj, key))
        cJSON_ReplaceItemInObjectCaseSensitive(obj, key, s);
    else
        cJSON_AddItemToObject(obj, key, s);
    return TEXRES_OK;
}

/* Names every output image file (external images). */
static texres_result name_items(bake *b)
{
    for (int i = 0; i < b->n_items; i++) {
        item *it = &b->items[i];
        if (it->dup_of >= 0)
            continue;
        const texres__texture *t = it->texture >= 0 ? &b->scene->textures[it->texture] : NULL;
        const char *from = NULL;
        const cJSON *j = it->image >= 0 ? b->j_images[it->image] : NULL;
        const cJSON *uri = j ? jget(j, "uri") : NULL, *nm = j ? jget(j, "name") : NULL;
        char *dec = NULL;
        if (cJSON_IsString(uri) && strncmp(uri->valuestring, "data:", 5) != 0)
            from = dec = uri_decode(b->ctx, uri->valuestring);
        if (!from && cJSON_IsString(nm))
            from = nm->valuestring;
        if (!from && t)
            from = t->uri ? t->uri : t->name;
        char base[NAME_MAX_BASE + 16], want[NAME_MAX_BASE + 48];
        sanitize_base(from, "image", base);
        texres__free(b->ctx, dec);
        set_extension(base, it->action == ACT_SYNTH ? TEXRES__IMAGE_PNG : it->src_format);
        snprintf(want, sizeof want, "%d_%s", it->image >= 0 ? it->image : it->texture, base);
        it->name = take_name(b, want, "t_");
        if (!it->name)
            return oom(b);
        it->mime = mime_of(it->action == ACT_SYNTH ? TEXRES__IMAGE_PNG : it->src_format);
    }
    return TEXRES_OK;
}

/* .gltf (or a GLB whose images stay outside): image files beside the scene,
 * external buffers copied, URIs pointing at them. */
/* A synthesized image is an image now: its extras.texres (what made the
 * preview) goes, so the baked scene does not make it again when loaded. */
static void drop_procedural(cJSON *jimage)
{
    cJSON *extras = cJSON_GetObjectItemCaseSensitive(jimage, "extras");
    if (!cJSON_IsObject(extras))
        return;
    cJSON_DeleteItemFromObjectCaseSensitive(extras, "texres");
    if (!extras->child)
        cJSON_DeleteItemFromObjectCaseSensitive(jimage, "extras");
}

static texres_result write_external(bake *b)
{
    texres_result r = TEXRES_OK;
    for (int i = 0; i < b->n_items; i++) {
        item *it = &b->items[i];
        const item *o = output_of(b, it);
        if (it->dup_of < 0) {
            const uint8_t *d;
            size_t n;
            output_bytes(it, &d, &n);
            TEXRES__TRY(write_file(b, it->name, d, n));
        }
        if (it->image < 0)
            continue;
        cJSON *j = b->j_images[it->image];
        char *enc = uri_encode(b->ctx, o->name);
        if (!enc)
            return oom(b);
        r = set_string(b, j, "uri", enc);
        texres__free(b->ctx, enc);
        if (r != TEXRES_OK)
            return r;
        cJSON_DeleteItemFromObjectCaseSensitive(j, "bufferView");
        if (jget(j, "mimeType"))
            TEXRES__TRY(set_string(b, j, "mimeType", o->mime));
        if (o->action == ACT_SYNTH)
            drop_procedural(j);
    }
    for (int bi = 0; bi < b->n_buffers; bi++) {
        const cJSON *uri = jget(b->j_buffers[bi], "uri");
        if (!cJSON_IsString(uri) || strncmp(uri->valuestring, "data:", 5) == 0)
            continue;
        TEXRES__TRY(load_buffer(b, bi));
        char *dec = uri_decode(b->ctx, uri->valuestring);
        char base[NAME_MAX_BASE + 1];
        sanitize_base(dec, "buffer.bin", base);
        texres__free(b->ctx, dec);
        char *name = take_name(b, base, "b_");
        if (!name)
            return oom(b);
        TEXRES__TRY(write_file(b, name, b->buffer_data[bi], b->buffer_size[bi]));
        char *enc = uri_encode(b->ctx, name);
        if (!enc)
            return oom(b);
        r = set_string(b, b->j_buffers[bi], "uri", enc);
        texres__free(b->ctx, enc);
        if (r != TEXRES_OK)
            return r;
    }
fail:
    return r;
}

/* GLB: the BIN chunk rebuilt from every buffer view of buffer 0 in order,
 * image views replaced by the new bytes, images held elsewhere moved into
 * new views; each view starts on a 4-byte boundary. */
static texres_result write_glb(bake *b, const char *scene_file)
{
    texres_context *ctx = b->ctx;
    texres_result r = TEXRES_OK;
    int *view_item = texres__alloc(ctx, ((size_t)b->n_views + 1) * sizeof *view_item);
    int *item_view = texres__alloc(ctx, ((size_t)b->n_items + 1) * sizeof *item_view);
    uint8_t *bin = NULL, *glb = NULL;
    char *json = NULL;
    size_t total = 0, *offs = NULL;
    if (!view_item || !item_view) {
        r = oom(b);
        goto fail;
    }
    for (int v = 0; v < b->n_views; v++)
        view_item[v] = -1;
    for (int i = 0; i < b->n_items; i++)
        item_view[i] = -1;
    if (!b->embed)
        goto container; /* images and buffers were written beside it */
    /* an image's own view on buffer 0 is reused for its new bytes */
    for (int i = 0; i < b->n_items; i++) {
        item *it = &b->items[i];
        int v, bi;
        if (it->image < 0 || it->dup_of >= 0 || !j_index(b->j_images[it->image], "bufferView", b->n_views, &v))
            continue;
        if (jget(b->j_images[it->image], "uri"))
            continue;
        if (!j_index(b->j_views[v], "buffer", b->n_buffers, &bi) || bi != 0 || view_item[v] >= 0)
            continue;
        view_item[v] = i;
        item_view[i] = v;
    }
    /* lay out buffer 0 */
    cJSON *views_arr = jget(b->root, "bufferViews");
    int n_new = 0;
    for (int i = 0; i < b->n_items; i++)
        if (b->items[i].dup_of < 0 && b->items[i].image >= 0 && item_view[i] < 0)
            n_new++;
    if (n_new && !views_arr && !(views_arr = cJSON_AddArrayToObject(b->root, "bufferViews"))) {
        r = oom(b);
        goto fail;
    }
    offs = texres__calloc(ctx, (size_t)b->n_views + (size_t)n_new + 1, sizeof *offs);
    if (!offs) {
        r = oom(b);
        goto fail;
    }
    for (int pass = 0; pass < 2; pass++) {
        total = 0;
        int k = 0;
        for (int v = 0; v < b->n_views + n_new; v++) {
            const uint8_t *d = NULL;
            size_t n = 0;
            if (v < b->n_views) {
                int bi;
                if (!j_index(b->j_views[v], "buffer", b->n_buffers, &bi) || bi != 0)
                    continue;
                if (view_item[v] >= 0) {
                    output_bytes(&b->items[view_item[v]], &d, &n);
                } else {
                    TEXRES__TRY(view_bytes(b, v, &d, &n));
                }
            } else {
                while (k < b->n_items && !(b->items[k].dup_of < 0 && b->items[k].image >= 0 && item_view[k] < 0))
                    k++;
                output_bytes(&b->items[k], &d, &n);
                if (pass == 1)
                    item_view[k] = v;
                k++;
            }
            total = (total + 3) & ~(size_t)3;
            if (pass == 1 && n)
                memcpy(bin + total, d, n);
            offs[v] = total;
            if (n > (size_t)0xfffffff0u - total) {
                r = texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: the GLB would be over 4 GiB", scene_file);
                goto fail;
            }
            total += n;
            if (pass == 1 && v < b->n_views) {
                TEXRES__TRY(set_number(b, b->j_views[v], "byteOffset", (double)offs[v]));
                TEXRES__TRY(set_number(b, b->j_views[v], "byteLength", (double)n));
            } else if (pass == 1) {
                cJSON *nv = cJSON_CreateObject();
                if (!nv) {
                    r = oom(b);
                    goto fail;
                }
                cJSON_AddItemToArray(views_arr, nv);
                TEXRES__TRY(set_number(b, nv, "buffer", 0));
                TEXRES__TRY(set_number(b, nv, "byteOffset", (double)offs[v]));
                TEXRES__TRY(set_number(b, nv, "byteLength", (double)n));
            }
        }
        total = (total + 3) & ~(size_t)3;
        if (pass == 0) {
            bin = texres__calloc(ctx, total + 4, 1);
            if (!bin) {
                r = oom(b);
                goto fail;
            }
        }
    }
    /* images point at their views */
    for (int i = 0; i < b->n_items; i++) {
        item *it = &b->items[i];
        if (it->image < 0)
            continue;
        const item *o = output_of(b, it);
        int v = item_view[o - b->items];
        cJSON *j = b->j_images[it->image];
        cJSON_DeleteItemFromObjectCaseSensitive(j, "uri");
        TEXRES__TRY(set_number(b, j, "bufferView", v));
        TEXRES__TRY(set_string(b, j, "mimeType", o->mime));
        if (o->action == ACT_SYNTH)
            drop_procedural(j);
    }
    /* buffer 0 is the BIN chunk */
    cJSON *bufs = jget(b->root, "buffers");
    if (!bufs) {
        bufs = cJSON_AddArrayToObject(b->root, "buffers");
        if (!bufs) {
            r = oom(b);
            goto fail;
        }
    }
    if (cJSON_GetArraySize(bufs) == 0) {
        cJSON *nb = cJSON_CreateObject();
        if (!nb) {
            r = oom(b);
            goto fail;
        }
        cJSON_AddItemToArray(bufs, nb);
    }
    cJSON *b0 = cJSON_GetArrayItem(bufs, 0);
    if (total == 0) /* an empty BIN chunk: a buffer must hold at least one byte */
        total = 4;
    TEXRES__TRY(set_number(b, b0, "byteLength", (double)total));
    /* other external buffers are copied beside the GLB */
    for (int bi = 1; bi < b->n_buffers; bi++) {
        const cJSON *uri = jget(b->j_buffers[bi], "uri");
        if (!cJSON_IsString(uri) || strncmp(uri->valuestring, "data:", 5) == 0)
            continue;
        TEXRES__TRY(load_buffer(b, bi));
        char *dec = uri_decode(ctx, uri->valuestring);
        char base[NAME_MAX_BASE + 1];
        sanitize_base(dec, "buffer.bin", base);
        texres__free(ctx, dec);
        char *name = take_name(b, base, "b_");
        if (!name) {
            r = oom(b);
            goto fail;
        }
        TEXRES__TRY(write_file(b, name, b->buffer_data[bi], b->buffer_size[bi]));
        char *enc = uri_encode(ctx, name);
        if (!enc) {
            r = oom(b);
            goto fail;
        }
        r = set_string(b, b->j_buffers[bi], "uri", enc);
        texres__free(ctx, enc);
        if (r != TEXRES_OK)
            goto fail;
    }
container:
    json = cJSON_PrintUnformatted(b->root);
    if (!json) {
        r = oom(b);
        goto fail;
    }
    size_t jn = strlen(json), jpad = (jn + 3) & ~(size_t)3;
    size_t size = 12 + 8 + jpad + (total ? 8 + total : 0);
    if (size > 0xffffffffu) {
        r = texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: the GLB would be over 4 GiB", scene_file);
        goto fail;
    }
    glb = texres__alloc(ctx, size);
    if (!glb) {
        r = oom(b);
        goto fail;
    }
    wr_le32(glb, GLB_MAGIC);
    wr_le32(glb + 4, 2);
    wr_le32(glb + 8, (uint32_t)size);
    wr_le32(glb + 12, (uint32_t)jpad);
    wr_le32(glb + 16, GLB_JSON);
    memcpy(glb + 20, json, jn);
    memset(glb + 20 + jn, ' ', jpad - jn);
    if (total) {
        wr_le32(glb + 20 + jpad, (uint32_t)total);
        wr_le32(glb + 24 + jpad, GLB_BIN);
        memcpy(glb + 28 + jpad, bin, total);
    }
    TEXRES__TRY(write_file(b, scene_file, glb, size));
fail:
    cJSON_free(json);
    texres__free(ctx, glb);
    texres__free(ctx, bin);
    texres__free(ctx, offs);
    texres__free(ctx, view_item);
    texres__free(ctx, item_view);
    return r;
}

/* ------------------------------------------------------------------ entry */

static void bake_free(bake *b)
{
    texres_context *ctx = b->ctx;
    for (int i = 0; i < b->n_items; i++) {
        item *it = &b->items[i];
        texres__free(ctx, it->src_owned);
        texres__free(ctx, it->src_path);
        texres__free(ctx, it->out);
        texres__free(ctx, it->length);
        texres__free(ctx, it->folds);
    }
    texres__free(ctx, b->items);
    texres__free(ctx, b->order);
    for (int i = 0; i < b->n_buffers; i++)
        if (b->buffer_data)
            texres__free(ctx, b->buffer_data[i]);
    texres__free(ctx, b->buffer_data);
    texres__free(ctx, b->buffer_size);
    for (int i = 0; i < b->n_names; i++)
        texres__free(ctx, b->names[i]);
    texres__free(ctx, b->names);
    texres__free(ctx, b->j_images);
    texres__free(ctx, b->j_views);
    texres__free(ctx, b->j_buffers);
    cJSON_Delete(b->root);
    texres__free(ctx, b->file);
    texres__free(ctx, b->dir);
    texres__free(ctx, b->tmp_dir);
}

static bool is_gltf_path(const char *p)
{
    size_t n = p ? strlen(p) : 0;
    return (n > 5 && !strcasecmp(p + n - 5, ".gltf")) || (n > 4 && !strcasecmp(p + n - 4, ".glb"));
}

/* Moves the finished folder to out_dir: onto a missing or empty folder
 * directly, over a non-empty one (force) through a rename aside. */
static texres_result commit_dir(bake *b)
{
    texres_context *ctx = b->ctx;
    int st = out_dir_state(b->out_dir);
    if (st == 0 || st == 1) {
        if (rename(b->tmp_dir, b->out_dir) != 0)
            return texres__error(ctx, TEXRES_ERROR_IO, "%s: %s", b->out_dir, strerror(errno));
        return TEXRES_OK;
    }
    if (st == 3)
        return texres__error(ctx, TEXRES_ERROR_IO, "%s: exists and is not a folder", b->out_dir);
    size_t n = strlen(b->out_dir) + 32;
    char *old = texres__alloc(ctx, n);
    if (!old)
        return oom(b);
    snprintf(old, n, "%s.old.%ld", b->out_dir, (long)getpid());
    texres_result r = TEXRES_OK;
    if (rename(b->out_dir, old) != 0) {
        r = texres__error(ctx, TEXRES_ERROR_IO, "%s: %s", b->out_dir, strerror(errno));
    } else if (rename(b->tmp_dir, b->out_dir) != 0) {
        r = texres__error(ctx, TEXRES_ERROR_IO, "%s: %s", b->out_dir, strerror(errno));
        rename(old, b->out_dir); /* put the old one back */
    } else {
        remove_tree(old);
    }
    texres__free(ctx, old);
    return r;
}

texres_result texres_bake(texres_estimate *est, const texres_bake_options *opts, texres_bake_stats *out_stats)
{
    if (!est)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    texres_context *ctx = est->ctx;
    if (!opts || !opts->out_dir || !*opts->out_dir)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "bake: no output folder");
    if (opts->jpeg_quality < 0 || opts->jpeg_quality > 100)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "bake: JPEG quality %d is not in 1..100",
                             opts->jpeg_quality);
    double t0 = now_ms();
    bake b0 = {.ctx = ctx, .est = est, .scene = est->scene, .o = *opts, .out_dir = opts->out_dir}, *b = &b0;
    texres_result r = TEXRES_OK;
    bool tmp_made = false;
    const char *spath = b->scene->path;
    bool gltf = is_gltf_path(spath);

    int st = out_dir_state(b->out_dir);
    if (st == 3) {
        r = texres__error(ctx, TEXRES_ERROR_IO, "%s: exists and is not a folder", b->out_dir);
        goto fail;
    }
    if (st == 2 && !opts->force) {
        r = texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: folder is not empty (force replaces it)",
                          b->out_dir);
        goto fail;
    }
    {
        /* the scene's folder, for relative URIs */
        const char *slash = spath ? strrchr(spath, '/') : NULL;
        size_t dn = slash ? (size_t)(slash - spath) + 1 : 0;
        b->dir = texres__alloc(ctx, dn + 1);
        if (!b->dir) {
            r = oom(b);
            goto fail;
        }
        if (dn)
            memcpy(b->dir, spath, dn);
        b->dir[dn] = 0;
    }
    if (gltf) {
        TEXRES__TRY(read_scene(b));
        TEXRES__TRY(table(b, "images", &b->j_images, &b->n_images));
        TEXRES__TRY(table(b, "bufferViews", &b->j_views, &b->n_views));
        TEXRES__TRY(table(b, "buffers", &b->j_buffers, &b->n_buffers));
        b->buffer_data = texres__calloc(ctx, (size_t)b->n_buffers + 1, sizeof *b->buffer_data);
        b->buffer_size = texres__calloc(ctx, (size_t)b->n_buffers + 1, sizeof *b->buffer_size);
        if (!b->buffer_data || !b->buffer_size) {
            r = oom(b);
            goto fail;
        }
        if (b->glb) {
            b->embed = b->n_buffers == 0 || (b->bin && !jget(b->j_buffers[0], "uri"));
        }
    }

    /* one item per glTF image (or per texture without a file) */
    size_t nt = b->scene->texture_count;
    int *item_of_texture = texres__alloc(ctx, (nt + 1) * sizeof *item_of_texture);
    b->items = texres__calloc(ctx, (size_t)b->n_images + nt + 1, sizeof *b->items);
    b->order = texres__calloc(ctx, (size_t)b->n_images + nt + 1, sizeof *b->order);
    if (!item_of_texture || !b->items || !b->order) {
        texres__free(ctx, item_of_texture);
        r = oom(b);
        goto fail;
    }
    for (size_t t = 0; t < nt; t++)
        item_of_texture[t] = -1;
    for (int i = 0; i < b->n_images; i++)
        b->items[b->n_items++] = (item){.texture = -1, .image = i};
    for (size_t t = 0; t < nt && t < est->result_count; t++) {
        int fi = b->scene->textures[t].file_index;
        if (gltf && fi >= 0 && fi < b->n_images) {
            b->items[fi].texture = (int)t;
            item_of_texture[t] = fi;
        } else if (!gltf) {
            item_of_texture[t] = b->n_items;
            b->items[b->n_items++] = (item){.texture = (int)t, .image = -1};
        } else if (b->scene->textures[t].desc.source != TEXRES_SOURCE_IMAGE) {
            item_of_texture[t] = b->n_items; /* procedural, not in the file: written beside it */
            b->items[b->n_items++] = (item){.texture = (int)t, .image = -1};
        }
    }
    for (int i = 0; i < b->n_items && r == TEXRES_OK; i++)
        r = plan_item(b, &b->items[i], b->items[i].image >= 0 ? b->j_images[b->items[i].image] : NULL);
    if (r == TEXRES_OK && opts->fold_normal_variance)
        r = plan_folds(b, item_of_texture);
    texres__free(ctx, item_of_texture);
    if (r != TEXRES_OK)
        goto fail;
    plan_duplicates(b);

    /* the temporary folder beside the output */
    {
        size_t n = strlen(b->out_dir) + 32;
        b->tmp_dir = texres__alloc(ctx, n);
        if (!b->tmp_dir) {
            r = oom(b);
            goto fail;
        }
        snprintf(b->tmp_dir, n, "%s.tmp.%ld", b->out_dir, (long)getpid());
        size_t len = strlen(b->tmp_dir);
        while (len > 1 && b->tmp_dir[len - 1] == '/') /* "out/" -> "out.tmp.N", not "out/.tmp.N" */
            b->tmp_dir[--len] = 0;
        if (mkdir(b->tmp_dir, 0777) != 0) {
            r = texres__error(ctx, TEXRES_ERROR_IO, "%s: cannot create a temporary folder beside it: %s", b->out_dir,
                              strerror(errno));
            goto fail;
        }
        tmp_made = true;
    }
    char scene_file[NAME_MAX_BASE + 16] = "";
    if (gltf) {
        sanitize_base(spath, b->glb ? "scene.glb" : "scene.gltf", scene_file);
        if (!take_name(b, scene_file, "") || !take_name(b, "report.json", "")) {
            r = oom(b);
            goto fail;
        }
    } else if (!take_name(b, "report.json", "")) {
        r = oom(b);
        goto fail;
    }
    TEXRES__TRY(name_items(b));
    TEXRES__TRY(run_phase(b, 0));
    TEXRES__TRY(run_phase(b, 1));
    TEXRES__TRY(load_copy_sources(b));

    if (gltf && b->glb && b->embed) {
        TEXRES__TRY(write_glb(b, scene_file));
    } else if (gltf) {
        TEXRES__TRY(write_external(b));
        if (b->glb) {
            TEXRES__TRY(write_glb(b, scene_file)); /* no BIN to embed into: images stay beside it */
        } else {
            char *text = cJSON_Print(b->root);
            if (!text) {
                r = oom(b);
                goto fail;
            }
            size_t n = strlen(text);
            text[n] = '\n';
            r = write_file(b, scene_file, text, n + 1);
            cJSON_free(text);
            if (r != TEXRES_OK)
                goto fail;
        }
    } else {
        for (int i = 0; i < b->n_items; i++) {
            const uint8_t *d;
            size_t n;
            output_bytes(&b->items[i], &d, &n);
            if (b->items[i].dup_of < 0)
                TEXRES__TRY(write_file(b, b->items[i].name, d, n));
        }
    }
    {
        char *rp = path_join(ctx, b->tmp_dir, "report.json");
        if (!rp) {
            r = oom(b);
            goto fail;
        }
        r = texres_estimate_save_report(est, rp, opts->timing);
        texres__free(ctx, rp);
        if (r != TEXRES_OK)
            goto fail;
    }
    TEXRES__TRY(commit_dir(b));
    tmp_made = false;

    if (out_stats) {
        texres_bake_stats s = {0};
        for (int i = 0; i < b->n_items; i++) {
            const item *it = &b->items[i];
            if (it->dup_of >= 0) {
                s.images_shared++;
                continue;
            }
            if (it->action == ACT_COPY)
                s.images_copied++;
            else if (it->action == ACT_SYNTH)
                s.images_synthesized++;
            else
                s.images_resized++;
            s.images_kept += it->kept;
            s.roughness_folded += it->folded;
            s.file_bytes_out += it->out ? it->out_size : it->src_size;
            s.decode_ms += it->decode_ms;
            s.resize_ms += it->resize_ms;
            s.encode_ms += it->encode_ms;
            s.synth_ms += it->synth_ms;
        }
        s.bytes_original = est->stats.bytes_original;
        s.bytes_chosen = b->o.reference_sizes ? est->stats.bytes_original : est->stats.bytes_chosen;
        s.total_ms = now_ms() - t0;
        *out_stats = s;
    }
fail:
    if (tmp_made)
        remove_tree(b->tmp_dir);
    bake_free(b);
    return r;
}
