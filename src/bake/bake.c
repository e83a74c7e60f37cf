/* texres_bake: writes the scene with every texture at its chosen size into a
 * fresh folder — images decoded, resized for their kind and re-encoded in
 * their format (or copied byte for byte when the size is kept), procedural
 * textures synthesized, report.json — and the scene file as the input's own
 * JSON text with only the image entries (and the views of buffers holding
 * changed embedded images) spliced in place (src/scene/jtext.h).
 * Invariants: the input is only read; every byte of the JSON outside the
 * edited entries is the input's; images stay where they were (file, data
 * URI, buffer view); everything is written into a temporary folder beside
 * the output, renamed into place at the end (so a failure leaves nothing);
 * every file name lands inside the output folder whatever the URIs say. */
#define _XOPEN_SOURCE 700 /* nftw */
#include "../texture/texture.h"
#include "../estimate/estimate.h"
#include "../image/decode.h"
#include "../image/resize.h"
#include "../scene/gltfdoc.h"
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

#define NAME_MAX_BASE 96

/* Where an image's bytes go: beside the scene as a file, back into the
 * buffer view it came from, or into a data URI again. */
typedef enum item_place { PLACE_FILE = 0, PLACE_VIEW, PLACE_DATA } item_place;

typedef enum item_action {
    ACT_COPY = 0, /* keep the encoded bytes */
    ACT_RESIZE,   /* decode, resize (or keep the size for a fold), encode */
    ACT_SYNTH,    /* synthesize at the chosen size, encode PNG */
} item_action;

/* A normal map whose lost length widens this item's roughness (Toksvig). */
typedef struct fold_source {
    int item;        /* the normal map's item */
    float factor;    /* the material's roughnessFactor */
    float scale;     /* the normal map's normalTexture.scale */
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
    item_place place;
    int view;                    /* PLACE_VIEW: the image's buffer view */
    /* output */
    char *name;                  /* file name in the output folder */
    const char *mime;
    uint8_t *out;                /* owned encoded bytes; NULL with ACT_COPY (src is written) */
    size_t out_size;
    bool kept;                   /* could not be resized (format texres cannot decode): kept as it was */
    const char *kept_why;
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
    texres__gltf_doc doc;        /* the scene file: container, JSON tree and spans, buffers */
    bool glb;                    /* GLB in, GLB out */
    const char *json;            /* doc's JSON text */
    size_t json_len;
    texres__jedits edits;        /* the changes spliced into it */
    int *jn_images, *jn_views, *jn_buffers; /* their nodes in jt */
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
    int *item_of_texture;        /* per scene texture: its item, or -1 */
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

static double now_ms(void) { return texres__now_ms(); }

/* ------------------------------------------------------------------ names and paths */

/* The last path component of s as a file name: control characters and
 * those some file systems refuse (\\ : * ? " < > |) become '_', no leading
 * dots, at most NAME_MAX_BASE bytes (keeping the extension, never cutting a
 * UTF-8 sequence), or fallback when nothing is left. Spaces and UTF-8 stay:
 * the URI written is percent-encoded. */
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
        bool ok = c >= 0x20 && c != 0x7f && !strchr(":*?\"<>|", (char)c);
        tmp[o++] = ok ? (char)c : '_';
    }
    tmp[o] = 0;
    const char *t = tmp;
    while (*t == '.' || *t == ' ')
        t++;
    if (!*t)
        t = fallback;
    size_t n = strlen(t);
    if (n > NAME_MAX_BASE) { /* keep the extension */
        const char *dot = strrchr(t, '.');
        size_t ext = dot && strlen(dot) <= 8 ? strlen(dot) : 0, head = NAME_MAX_BASE - ext;
        while (head > 0 && ((unsigned char)t[head] & 0xc0) == 0x80) /* t[head] continues a sequence */
            head--;
        memcpy(out, t, head);
        memcpy(out + head, t + n - ext, ext);
        out[head + ext] = 0;
    } else {
        memcpy(out, t, n + 1);
    }
}

/* Replaces (or adds) the extension of base so it names format. */
static void set_extension(char base[NAME_MAX_BASE + 16], texres__image_format f)
{
    const char *ext = f == TEXRES__IMAGE_JPEG ? ".jpg"
                      : f == TEXRES__IMAGE_PNG ? ".png"
                      : f == TEXRES__IMAGE_WEBP ? ".webp"
                                                : NULL;
    if (!ext)
        return;
    char *dot = strrchr(base, '.');
    if (dot) {
        if ((f == TEXRES__IMAGE_JPEG && (!strcasecmp(dot, ".jpg") || !strcasecmp(dot, ".jpeg"))) ||
            (f == TEXRES__IMAGE_PNG && !strcasecmp(dot, ".png")) ||
            (f == TEXRES__IMAGE_WEBP && !strcasecmp(dot, ".webp")))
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

/* Reserves a file name in the output folder: want, else want with "_2",
 * "_3", ... before its extension. Returns the owned copy (kept in
 * b->names), NULL when out of memory. */
static char *take_name(bake *b, const char *want)
{
    char buf[NAME_MAX_BASE + 64];
    snprintf(buf, sizeof buf, "%s", want);
    const char *dot = strrchr(want, '.');
    int stem = dot && dot != want ? (int)(dot - want) : (int)strlen(want);
    for (int k = 2; name_taken(b, buf) && k < 100000; k++)
        snprintf(buf, sizeof buf, "%.*s_%d%s", stem, want, k, want + stem);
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

/* The scene file through the document layer, with the spans of its JSON. */
static texres_result read_scene(bake *b)
{
    texres_result r = texres__gltf_doc_open(b->ctx, b->scene->path, TEXRES__GLTF_DOC_SPANS, &b->doc);
    if (r != TEXRES_OK)
        return r;
    b->glb = b->doc.glb;
    b->bin = b->doc.bin, b->bin_size = b->doc.bin_size;
    b->json = b->doc.json, b->json_len = b->doc.json_len;
    b->root = b->doc.root;
    return TEXRES_OK;
}

/* The entries of a top-level array: cJSON values and their text nodes
 * (-1 for an entry that is not an object). */
static texres_result table(bake *b, const char *key, cJSON ***out, int **out_nodes, int *count)
{
    cJSON *arr = jget(b->root, key);
    *out = NULL;
    *out_nodes = NULL;
    *count = 0;
    if (!arr)
        return TEXRES_OK;
    int an = texres__jtext_member(&b->doc.spans, 0, key);
    if (!cJSON_IsArray(arr) || an < 0 || b->doc.spans.nodes[an].type != TEXRES__J_ARRAY)
        return texres__error(b->ctx, TEXRES_ERROR_INVALID_DATA, "%s: %s is not an array", scene_name(b), key);
    int n = cJSON_GetArraySize(arr);
    cJSON **t = texres__calloc(b->ctx, (size_t)n + 1, sizeof *t);
    int *nodes = texres__calloc(b->ctx, (size_t)n + 1, sizeof *nodes);
    if (!t || !nodes) {
        texres__free(b->ctx, t);
        texres__free(b->ctx, nodes);
        return oom(b);
    }
    int i = 0;
    cJSON *e;
    cJSON_ArrayForEach(e, arr) t[i++] = e;
    int c = b->doc.spans.nodes[an].first;
    for (i = 0; i < n; i++, c = c >= 0 ? b->doc.spans.nodes[c].next : -1)
        nodes[i] = c >= 0 && b->doc.spans.nodes[c].type == TEXRES__J_OBJECT ? c : -1;
    *out = t;
    *out_nodes = nodes;
    *count = n;
    return TEXRES_OK;
}

/* Loads buffer bi (external file or data URI; the GLB BIN is b->bin). */
static texres_result load_buffer(bake *b, int bi)
{
    const cJSON *uri = jget(b->j_buffers[bi], "uri");
    if (b->buffer_data[bi] || (bi == 0 && b->bin && !uri))
        return TEXRES_OK;
    if (uri && !cJSON_IsString(uri))
        return texres__error(b->ctx, TEXRES_ERROR_INVALID_DATA, "%s: buffer %d: uri is not a string", scene_name(b),
                             bi);
    char what[32];
    snprintf(what, sizeof what, "buffer %d", bi);
    const uint8_t *data;
    return texres__gltf_doc_buffer(&b->doc, bi, uri ? uri->valuestring : NULL, what, &b->buffer_data[bi], &data,
                                   &b->buffer_size[bi]);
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
    it->kind = texres__resize_kind_of(res ? res->kinds : 0);
    if (jimage) { /* embedded images stay embedded */
        const cJSON *uri = jget(jimage, "uri");
        if (cJSON_IsString(uri) && strncmp(uri->valuestring, "data:", 5) == 0)
            it->place = b->o.external_images ? PLACE_FILE : PLACE_DATA;
        else if (!uri && j_index(jimage, "bufferView", b->n_views, &it->view))
            it->place = PLACE_VIEW;
    }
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
        } else if (!uri && j_index(jimage, "bufferView", b->n_views, &view)) {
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
                     it->src_format == TEXRES__IMAGE_EXR || it->src_format == TEXRES__IMAGE_WEBP;
    if (r != TEXRES_OK) {
        it->action = ACT_COPY;
        it->kept = true;
        it->kept_why = "not an image format texres knows";
        texres__log(ctx, TEXRES_LOG_WARNING, "%s: %s: %s; copied as it is", scene_name(b), what, it->kept_why);
    } else if ((it->w == it->orig_w && it->h == it->orig_h) || it->w <= 0 || it->h <= 0) {
        it->action = ACT_COPY;
    } else if (!decodable) {
        it->action = ACT_COPY;
        it->kept = true;
        it->kept_why = it->src_format == TEXRES__IMAGE_KTX2 ? "texres cannot decode KTX2 images"
                                                            : "texres cannot decode this format";
        texres__log(ctx, TEXRES_LOG_WARNING, "%s: %s: %s; kept at %dx%d", scene_name(b), what, it->kept_why,
                    it->orig_w, it->orig_h);
    } else {
        it->action = ACT_RESIZE;
    }
    if (it->action == ACT_COPY && r == TEXRES_OK)
        it->w = it->orig_w, it->h = it->orig_h;
    return TEXRES_OK;
fail:
    return r;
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
        if (!texres__slot_same_uv(ns, rs)) {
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
        f[rit->fold_count++] = (fold_source){.item = ni, .factor = md->roughness, .scale = texres_slot_strength(ns)};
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
                float f = it->folds[k].factor, s = it->folds[k].scale;
                if (s != 1) /* the scale multiplies the tilts: their variance, 2 (1 - len) / len, by s^2 */
                    len = len / (len + s * s * (1 - len));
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

static texres_result keep_png_colour(texres_context *ctx, const uint8_t *src, size_t src_size, uint8_t **out,
                                     size_t *out_size);

static void process(bake *b, item *it, bool serial)
{
    texres_context wctx = *b->ctx; /* private error buffer; no progress from workers */
    wctx.progress = NULL;
    wctx.error[0] = 0;
    texres_result r;
    texres__pixels src = {0}, dst = {0};
    uint8_t *file = NULL;
    size_t size_in = 0;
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
            size_in = size;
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
    } else if (it->src_format == TEXRES__IMAGE_WEBP) {
        /* lossless stays lossless; lossy colour stays lossy (at
         * webp_quality); a lossy data map is written lossless: VP8 is 4:2:0
         * only, which mixes a data map's unrelated channels (as JPEG's
         * chroma subsampling would, above) */
        bool lossless = it->kind != TEXRES__RESIZE_COLOR ||
                        texres__webp_is_lossless(file ? file : it->src, file ? size_in : it->src_size);
        int q = b->o.webp_quality > 0 ? b->o.webp_quality : TEXRES__DEFAULT_WEBP_QUALITY;
        r = texres__image_encode_webp(&wctx, &dst, lossless, q, label, &it->out, &it->out_size);
    } else if (it->src_format == TEXRES__IMAGE_JPEG) {
        /* 4:4:4 for every map: a shrunk image has detail at its own size in
         * chroma too, and 4:2:0 halved it again (DamagedHelmet in Cycles, every
         * map at 512 square: MSE 0.59 with 4:2:0 colour maps, 0.40 with 4:4:4,
         * 0.39 written losslessly; the colour files 18% larger) */
        int q = it->kind == TEXRES__RESIZE_COLOR
                    ? (b->o.jpeg_quality > 0 ? b->o.jpeg_quality : TEXRES__DEFAULT_JPEG_QUALITY)
                    : (b->o.jpeg_data_quality > 0 ? b->o.jpeg_data_quality : TEXRES__DEFAULT_JPEG_DATA_QUALITY);
        r = texres__image_encode_jpeg(&wctx, &dst, q, true, label, &it->out, &it->out_size);
    } else {
        r = texres__image_encode_png(&wctx, &dst, label, &it->out, &it->out_size);
        if (r == TEXRES_OK && it->action == ACT_RESIZE)
            r = keep_png_colour(&wctx, file ? file : it->src, file ? size_in : it->src_size, &it->out,
                                &it->out_size);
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
    /* the memory budget: what each image holds at once (decoded, resized,
     * the normal lengths a fold reads, and a chain of halvings' first step),
     * as many side by side as it holds */
    texres__budget_item *need = texres__calloc(b->ctx, (size_t)n, sizeof *need);
    if (!need)
        return oom(b);
    for (int i = 0; i < n; i++) {
        const item *it = &b->items[b->order[i]];
        uint64_t px = it->src_format == TEXRES__IMAGE_EXR ? 16 : 8; /* 4 channels, up to 16 bits (EXR: float) */
        uint64_t in = it->action == ACT_SYNTH ? texres__pixel_bytes((uint64_t)it->w, (uint64_t)it->h, 4, 4)
                                              : texres__pixel_bytes((uint64_t)it->orig_w, (uint64_t)it->orig_h, 1, px);
        uint64_t out = texres__pixel_bytes((uint64_t)it->w, (uint64_t)it->h, 1, px + (it->want_length ? 4 : 0));
        /* a fold's normal map (want_length) is resized in one step */
        uint64_t step = it->action == ACT_RESIZE && !it->want_length &&
                                texres__resize_chains(it->orig_w, it->orig_h, it->w, it->h)
                            ? in / 2
                            : 0;
        need[i].bytes = in + out + step < in ? UINT64_MAX : in + out + step;
        need[i].file = it->src_path ? it->src_path : it->name;
        snprintf(need[i].what, sizeof need[i].what, "baking %dx%d into %dx%d", it->orig_w, it->orig_h, it->w, it->h);
    }
    int workers = n < threads ? 1 : threads;
    uint64_t reserved = 0;
    texres_result r = texres__budget_reserve_items(b->ctx, need, n, &workers, &reserved);
    texres__free(b->ctx, need);
    if (r != TEXRES_OK)
        return r;
    int cancelled = 0;
    if (n < threads || workers == 1) { /* few images: one at a time, each resized on every thread */
        for (int i = 0; i < n && !cancelled; i++) {
            process(b, &b->items[b->order[i]], false);
            cancelled = texres__progress(b->ctx, "bake", (uint64_t)i + 1, (uint64_t)n);
        }
    } else {
        cancelled = texres__parallel_for_n(b->ctx, n, workers, process_task, b, "bake");
    }
    texres__budget_release(b->ctx, reserved);
    if (cancelled)
        return texres__error(b->ctx, TEXRES_ERROR_CANCELLED, "bake: cancelled");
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
        if (it->action != ACT_COPY || it->dup_of >= 0 || !it->src_path || it->src)
            continue;
        texres_result r = texres__read_file(b->ctx, it->src_path, &it->src_owned, &it->src_size);
        if (r != TEXRES_OK)
            return r;
        it->src = it->src_owned;
    }
    return TEXRES_OK;
}

/* Names every image written as a file: the base name of its URI (or its
 * glTF name, or "image<N>"), with a suffix only when two would collide. */
static texres_result name_items(bake *b)
{
    for (int i = 0; i < b->n_items; i++) {
        item *it = &b->items[i];
        texres__image_format f = it->action == ACT_SYNTH ? TEXRES__IMAGE_PNG : it->src_format;
        it->mime = mime_of(f);
        if (it->dup_of >= 0 || it->place != PLACE_FILE)
            continue;
        const texres__texture *t = it->texture >= 0 ? &b->scene->textures[it->texture] : NULL;
        const char *from = NULL;
        const cJSON *j = it->image >= 0 ? b->j_images[it->image] : NULL;
        const cJSON *uri = j ? jget(j, "uri") : NULL, *nm = j ? jget(j, "name") : NULL;
        char *dec = NULL, fallback[32];
        if (cJSON_IsString(uri) && strncmp(uri->valuestring, "data:", 5) != 0)
            from = dec = uri_decode(b->ctx, uri->valuestring);
        if (!from && cJSON_IsString(nm) && nm->valuestring[0])
            from = nm->valuestring;
        if (!from && t)
            from = t->uri ? t->uri : t->name;
        snprintf(fallback, sizeof fallback, "image%d", it->image >= 0 ? it->image : it->texture);
        char base[NAME_MAX_BASE + 16];
        sanitize_base(from, fallback, base);
        texres__free(b->ctx, dec);
        set_extension(base, f);
        it->name = take_name(b, base);
        if (!it->name)
            return oom(b);
    }
    return TEXRES_OK;
}

/* RFC 4648 base64 of data, NUL-terminated, after prefix. */
static char *base64_with(texres_context *ctx, const char *prefix, const uint8_t *d, size_t n)
{
    static const char tab[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    size_t pl = strlen(prefix), q;
    if (n > (SIZE_MAX - pl - 8) / 4 * 3)
        return NULL;
    q = (n + 2) / 3 * 4;
    char *s = texres__alloc(ctx, pl + q + 1);
    if (!s)
        return NULL;
    memcpy(s, prefix, pl);
    char *o = s + pl;
    size_t i = 0;
    for (; i + 2 < n; i += 3) {
        uint32_t v = (uint32_t)d[i] << 16 | (uint32_t)d[i + 1] << 8 | d[i + 2];
        *o++ = tab[v >> 18], *o++ = tab[(v >> 12) & 63], *o++ = tab[(v >> 6) & 63], *o++ = tab[v & 63];
    }
    if (i < n) {
        uint32_t v = (uint32_t)d[i] << 16 | (i + 1 < n ? (uint32_t)d[i + 1] << 8 : 0);
        *o++ = tab[v >> 18], *o++ = tab[(v >> 12) & 63];
        *o++ = i + 1 < n ? tab[(v >> 6) & 63] : '=';
        *o++ = '=';
    }
    *o = 0;
    return s;
}

/* The "data:<mime>;base64," prefix of uri (kept for the new bytes). */
static void data_prefix(const char *uri, const char *mime, char out[128])
{
    const char *comma = strchr(uri, ',');
    size_t n = comma ? (size_t)(comma - uri) + 1 : 0;
    if (n && n < 128 && n >= 12 && memcmp(comma - 7, ";base64", 7) == 0) {
        memcpy(out, uri, n);
        out[n] = 0;
    } else {
        snprintf(out, 128, "data:%s;base64,", mime);
    }
}

/* The URI text for file name: the original one when it already names that
 * file (so an unchanged reference stays byte for byte), else the name
 * percent-encoded. Owned, as a JSON literal. */
static char *uri_literal(bake *b, const cJSON *old, const char *name, bool *changed)
{
    *changed = true;
    if (cJSON_IsString(old) && strncmp(old->valuestring, "data:", 5) != 0) {
        char *dec = uri_decode(b->ctx, old->valuestring);
        bool same = dec && strcmp(dec, name) == 0;
        texres__free(b->ctx, dec);
        if (same) {
            *changed = false;
            return NULL;
        }
    }
    char *enc = texres__uri_encode(b->ctx, name, "");
    char *q = enc ? texres__json_quote(b->ctx, enc) : NULL;
    texres__free(b->ctx, enc);
    return q;
}

/* Adds the edit that rewrites object node with the changes (none: no edit). */
static texres_result edit_object(bake *b, int node, const texres__jset *set, int n)
{
    if (n == 0)
        return TEXRES_OK;
    if (node < 0)
        return texres__error(b->ctx, TEXRES_ERROR_INVALID_DATA, "%s: an entry to change is not an object",
                             scene_name(b));
    char *t = texres__jtext_object_with(b->ctx, &b->doc.spans, node, set, n);
    if (!t)
        return oom(b);
    texres_result r = texres__jedits_add(b->ctx, &b->edits, b->doc.spans.nodes[node].start, b->doc.spans.nodes[node].end, t);
    texres__free(b->ctx, t);
    return r;
}

/* The view of an image held in a buffer view, or -1. */
static int image_view(const item *it)
{
    return it->image >= 0 && it->place == PLACE_VIEW ? it->view : -1;
}

/* EXT_meshopt_compression of view v when its compressed bytes are in
 * buffer bi: the extension object, else NULL. */
static const cJSON *meshopt_in(const bake *b, int v, int bi)
{
    const cJSON *mo = jget(jget(b->j_views[v], "extensions"), "EXT_meshopt_compression");
    int mb;
    return mo && j_index(mo, "buffer", b->n_buffers, &mb) && mb == bi ? mo : NULL;
}

/* The compressed bytes a meshopt extension points at, in buffer bi. */
static texres_result meshopt_bytes(bake *b, const cJSON *mo, int bi, const uint8_t **out, size_t *out_size)
{
    texres_result r = load_buffer(b, bi);
    if (r != TEXRES_OK)
        return r;
    const uint8_t *data = b->buffer_data[bi] ? b->buffer_data[bi] : b->bin;
    size_t size = b->buffer_data[bi] ? b->buffer_size[bi] : b->bin_size;
    const cJSON *jo = jget(mo, "byteOffset"), *jl = jget(mo, "byteLength");
    double off = cJSON_IsNumber(jo) ? jo->valuedouble : 0, len = cJSON_IsNumber(jl) ? jl->valuedouble : -1;
    if (!(off >= 0) || !(len >= 0) || off + len > (double)size)
        return texres__error(b->ctx, TEXRES_ERROR_INVALID_DATA, "%s: EXT_meshopt_compression bytes are outside "
                             "buffer %d", scene_name(b), bi);
    *out = data + (size_t)off;
    *out_size = (size_t)len;
    return TEXRES_OK;
}

/* Buffer bi again, with its image views holding the new bytes: every view
 * of bi in index order, then the EXT_meshopt_compression streams stored in
 * bi (their extension's offsets edited like a view's), each on a 4-byte
 * boundary (no bytes orphaned, compressed bytes copied as they are). The
 * views' offsets and lengths are edited; *out (owned) and *out_size. */
static texres_result rebuild_buffer(bake *b, int bi, const int *view_item, uint8_t **out, size_t *out_size)
{
    texres_context *ctx = b->ctx;
    texres_result r = TEXRES_OK;
    size_t *offs = texres__calloc(ctx, 2 * (size_t)b->n_views + 1, sizeof *offs);
    size_t *lens = texres__calloc(ctx, 2 * (size_t)b->n_views + 1, sizeof *lens);
    uint8_t *buf = NULL;
    size_t total = 0;
    if (!offs || !lens) {
        r = oom(b);
        goto fail;
    }
    for (int pass = 0; pass < 2; pass++) {
        total = 0;
        for (int v = 0; v < 2 * b->n_views; v++) {
            int vb;
            const uint8_t *d = NULL;
            size_t n = 0;
            if (v >= b->n_views) {
                const cJSON *mo = meshopt_in(b, v - b->n_views, bi);
                if (!mo)
                    continue;
                TEXRES__TRY(meshopt_bytes(b, mo, bi, &d, &n));
            } else if (!j_index(b->j_views[v], "buffer", b->n_buffers, &vb) || vb != bi) {
                continue;
            } else if (view_item[v] >= 0) {
                output_bytes(&b->items[view_item[v]], &d, &n);
            } else {
                TEXRES__TRY(view_bytes(b, v, &d, &n));
            }
            total = (total + 3) & ~(size_t)3;
            if (n > (size_t)0xfffffff0u - total) {
                r = texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: buffer %d would be over 4 GiB", scene_name(b), bi);
                goto fail;
            }
            if (pass == 1 && n)
                memcpy(buf + total, d, n);
            offs[v] = total, lens[v] = n;
            total += n;
        }
        if (pass == 0 && !(buf = texres__calloc(ctx, total + 4, 1))) {
            r = oom(b);
            goto fail;
        }
    }
    for (int v = 0; v < 2 * b->n_views; v++) {
        int vb;
        const cJSON *obj = b->j_views[v % b->n_views];
        int node = b->jn_views[v % b->n_views];
        if (v >= b->n_views) {
            if (!(obj = meshopt_in(b, v - b->n_views, bi)))
                continue;
            node = texres__jtext_member(&b->doc.spans, texres__jtext_member(&b->doc.spans, node, "extensions"),
                                        "EXT_meshopt_compression");
            if (node < 0)
                continue;
        } else if (!j_index(obj, "buffer", b->n_buffers, &vb) || vb != bi) {
            continue;
        }
        const cJSON *jo = jget(obj, "byteOffset"), *jl = jget(obj, "byteLength");
        double oo = cJSON_IsNumber(jo) ? jo->valuedouble : 0, ol = cJSON_IsNumber(jl) ? jl->valuedouble : -1;
        char so[32], sl[32];
        texres__jset set[2];
        int n = 0;
        snprintf(so, sizeof so, "%zu", offs[v]);
        snprintf(sl, sizeof sl, "%zu", lens[v]);
        if (oo != (double)offs[v])
            set[n++] = (texres__jset){"byteOffset", so};
        if (ol != (double)lens[v])
            set[n++] = (texres__jset){"byteLength", sl};
        TEXRES__TRY(edit_object(b, node, set, n));
    }
    *out = buf, *out_size = total;
    buf = NULL;
fail:
    texres__free(ctx, buf);
    texres__free(ctx, offs);
    texres__free(ctx, lens);
    return r;
}

/* The image entries: a file's URI, a data URI's new bytes, the MIME type of
 * what the image holds now, a synthesized image's extras.texres removed. */
static texres_result edit_images(bake *b)
{
    texres_context *ctx = b->ctx;
    texres_result r = TEXRES_OK;
    for (int i = 0; i < b->n_items; i++) {
        item *it = &b->items[i];
        if (it->image < 0)
            continue;
        const item *o = output_of(b, it);
        const cJSON *j = b->j_images[it->image];
        int node = b->jn_images[it->image];
        texres__jset set[4];
        char *own[4] = {0};
        int n = 0;
        bool changed_bytes = o->action != ACT_COPY;
        if (it->place == PLACE_FILE) {
            bool ch;
            char *u = uri_literal(b, jget(j, "uri"), o->name, &ch);
            if (ch && !u) {
                r = oom(b);
                goto next;
            }
            if (ch)
                set[n] = (texres__jset){"uri", u}, own[n++] = u;
            if (jget(j, "bufferView"))
                set[n++] = (texres__jset){"bufferView", NULL};
        } else if (it->place == PLACE_DATA && changed_bytes) {
            char prefix[128];
            const uint8_t *d;
            size_t sz;
            output_bytes(o, &d, &sz);
            data_prefix(cJSON_GetStringValue(jget(j, "uri")), o->mime, prefix);
            if (o->action == ACT_SYNTH)
                snprintf(prefix, sizeof prefix, "data:%s;base64,", o->mime);
            char *u = base64_with(ctx, prefix, d, sz), *q = u ? texres__json_quote(ctx, u) : NULL;
            texres__free(ctx, u);
            if (!q) {
                r = oom(b);
                goto next;
            }
            set[n] = (texres__jset){"uri", q}, own[n++] = q;
        }
        const cJSON *mt = jget(j, "mimeType");
        bool need_mime = it->place == PLACE_VIEW;
        if (changed_bytes && (mt || need_mime) && !(cJSON_IsString(mt) && strcmp(mt->valuestring, o->mime) == 0)) {
            char *q = texres__json_quote(ctx, o->mime);
            if (!q) {
                r = oom(b);
                goto next;
            }
            set[n] = (texres__jset){"mimeType", q}, own[n++] = q;
        }
        const cJSON *extras = jget(j, "extras");
        if (o->action == ACT_SYNTH && cJSON_IsObject(extras) && jget(extras, "texres")) {
            /* a synthesized image is an image now: loading the bake reads it, not the recipe */
            int en = texres__jtext_member(&b->doc.spans, node, "extras");
            texres__jset drop = {"texres", NULL};
            char *e = extras->child && extras->child->next ? texres__jtext_object_with(ctx, &b->doc.spans, en, &drop, 1)
                                                           : NULL;
            if (extras->child && extras->child->next && !e) {
                r = oom(b);
                goto next;
            }
            set[n] = (texres__jset){"extras", e}, own[n++] = e;
        }
        r = edit_object(b, node, set, n);
    next:
        for (int k = 0; k < n; k++)
            texres__free(ctx, own[k]);
        if (r != TEXRES_OK)
            return r;
    }
    return TEXRES_OK;
}

/* The scene file: the input's JSON with only image entries (and the views
 * and buffers holding changed embedded images) edited; images written as
 * files; external buffers copied (rebuilt when they hold changed images);
 * for GLB the BIN chunk rebuilt the same way. */
static texres_result write_scene(bake *b, const char *scene_file)
{
    texres_context *ctx = b->ctx;
    texres_result r = TEXRES_OK;
    int *view_item = texres__alloc(ctx, ((size_t)b->n_views + 1) * sizeof *view_item);
    bool *rebuild = texres__calloc(ctx, (size_t)b->n_buffers + 1, sizeof *rebuild);
    uint8_t *bin = NULL, *glb = NULL, *nb = NULL;
    size_t bin_size = 0, nb_size = 0;
    char *json = NULL;
    size_t jn = 0;
    if (!view_item || !rebuild) {
        r = oom(b);
        goto fail;
    }
    for (int v = 0; v < b->n_views; v++)
        view_item[v] = -1;
    /* image files */
    for (int i = 0; i < b->n_items; i++) {
        item *it = &b->items[i];
        if (it->dup_of >= 0 || it->place != PLACE_FILE)
            continue;
        const uint8_t *d;
        size_t n;
        output_bytes(it, &d, &n);
        TEXRES__TRY(write_file(b, it->name, d, n));
    }
    /* images in views: their new bytes take the view's place */
    for (int i = 0; i < b->n_items; i++) {
        const item *it = &b->items[i];
        int v = image_view(it), bi;
        if (v < 0 || !j_index(b->j_views[v], "buffer", b->n_buffers, &bi))
            continue;
        const item *o = output_of(b, it);
        view_item[v] = (int)(o - b->items);
        if (o->action != ACT_COPY)
            rebuild[bi] = true;
    }
    TEXRES__TRY(edit_images(b));
    /* buffers */
    for (int bi = 0; bi < b->n_buffers; bi++) {
        const cJSON *uri = jget(b->j_buffers[bi], "uri");
        bool is_bin = bi == 0 && b->glb && !uri;
        texres__jset set[2];
        char *own[2] = {0};
        int n = 0;
        if (rebuild[bi]) {
            TEXRES__TRY(rebuild_buffer(b, bi, view_item, &nb, &nb_size));
            char len[32];
            snprintf(len, sizeof len, "%zu", nb_size ? nb_size : (size_t)1);
            const cJSON *jl = jget(b->j_buffers[bi], "byteLength");
            if (!(cJSON_IsNumber(jl) && jl->valuedouble == (double)(nb_size ? nb_size : 1))) {
                own[n] = texres__strdup(ctx, len);
                set[n] = (texres__jset){"byteLength", own[n]};
                n++;
            }
        } else if (!is_bin && !uri) {
            continue; /* no data (EXT_meshopt_compression's fallback): nothing to write */
        } else if (!is_bin) {
            TEXRES__TRY(load_buffer(b, bi));
        }
        const uint8_t *data = rebuild[bi] ? nb : is_bin ? b->bin : b->buffer_data[bi];
        size_t size = rebuild[bi] ? nb_size : is_bin ? b->bin_size : b->buffer_size[bi];
        if (is_bin) {
            bin = rebuild[bi] ? nb : NULL;
            bin_size = size;
            if (rebuild[bi])
                nb = NULL;
        } else if (cJSON_IsString(uri) && strncmp(uri->valuestring, "data:", 5) == 0) {
            if (rebuild[bi]) {
                char prefix[128];
                data_prefix(uri->valuestring, "application/octet-stream", prefix);
                char *u = base64_with(ctx, prefix, data, size);
                own[n] = u ? texres__json_quote(ctx, u) : NULL;
                texres__free(ctx, u);
                set[n] = (texres__jset){"uri", own[n]};
                n++;
            }
        } else if (cJSON_IsString(uri)) {
            char *dec = uri_decode(ctx, uri->valuestring);
            char base[NAME_MAX_BASE + 16];
            sanitize_base(dec, "buffer.bin", base);
            texres__free(ctx, dec);
            char *name = take_name(b, base);
            if (!name) {
                r = oom(b);
                goto buf_done;
            }
            r = write_file(b, name, data, size);
            if (r != TEXRES_OK)
                goto buf_done;
            bool ch;
            char *u = uri_literal(b, uri, name, &ch);
            if (ch) {
                own[n] = u;
                set[n] = (texres__jset){"uri", u};
                n++;
            }
        }
        for (int k = 0; k < n; k++)
            if (!own[k])
                r = oom(b);
        if (r == TEXRES_OK)
            r = edit_object(b, b->jn_buffers[bi], set, n);
    buf_done:
        for (int k = 0; k < n; k++)
            texres__free(ctx, own[k]);
        texres__free(ctx, nb);
        nb = NULL;
        if (r != TEXRES_OK)
            goto fail;
    }
    TEXRES__TRY(texres__jedits_apply(ctx, &b->edits, b->json, b->json_len, &json, &jn));
    if (!b->glb) {
        TEXRES__TRY(write_file(b, scene_file, json, jn));
        goto fail; /* done */
    }
    {
        size_t size;
        TEXRES__TRY(texres__glb_pack(ctx, scene_file, json, jn, bin || b->bin, bin ? bin : b->bin,
                                     bin ? bin_size : b->bin_size, &glb, &size));
        TEXRES__TRY(write_file(b, scene_file, glb, size));
    }
fail:
    texres__free(ctx, json);
    texres__free(ctx, glb);
    texres__free(ctx, bin);
    texres__free(ctx, nb);
    texres__free(ctx, view_item);
    texres__free(ctx, rebuild);
    return r;
}

/* A scene read from another format: written as glTF (texres_scene_save),
 * its images the files just written. */
static texres_result save_converted(bake *b, const char *scene_file)
{
    texres_context *ctx = b->ctx;
    size_t nt = b->scene->texture_count;
    const char **uris = texres__calloc(ctx, nt + 1, sizeof *uris);
    char *path = path_join(ctx, b->tmp_dir, scene_file);
    texres_result r = TEXRES_OK;
    if (!uris || !path) {
        r = oom(b);
    } else {
        for (size_t t = 0; t < nt; t++) {
            int k = b->item_of_texture[t];
            uris[t] = k >= 0 ? output_of(b, &b->items[k])->name : NULL;
        }
        texres_scene_save_options so = {.image_uris = uris, .image_uri_count = (int)nt};
        r = texres_scene_save(b->scene, path, &so);
    }
    texres__free(ctx, uris);
    texres__free(ctx, path);
    return r;
}

/* ------------------------------------------------------------------ report */

static const char *action_name(const item *it)
{
    return it->kept                    ? "kept"
           : it->action == ACT_SYNTH   ? "synthesized"
           : it->action == ACT_RESIZE  ? "resized"
                                       : "copied";
}

/* report.json: the estimate's report, with per texture what the bake did
 * and where the bytes went. Sizes in it are the sizes written: a kept image
 * was already given its original size back (texres_bake). */
static texres_result write_report(bake *b, const char *scene_file)
{
    cJSON *root = texres__report_build(b->est, b->o.timing);
    cJSON *texs = root ? jget(root, "textures") : NULL;
    if (!root)
        return oom(b);
    int i = 0;
    cJSON *jt;
    bool bad = false;
    cJSON_ArrayForEach(jt, texs)
    {
        int k = i < (int)b->scene->texture_count ? b->item_of_texture[i] : -1;
        i++;
        if (k < 0) {
            bad |= !cJSON_AddNullToObject(jt, "bake");
            continue;
        }
        const item *it = &b->items[k], *o = output_of(b, it);
        cJSON *jb = cJSON_AddObjectToObject(jt, "bake");
        if (!jb) {
            bad = true;
            continue;
        }
        bad |= !cJSON_AddStringToObject(jb, "action", action_name(o));
        if (it->place == PLACE_FILE || !scene_file) {
            bad |= !cJSON_AddStringToObject(jb, "file", o->name ? o->name : "");
        } else {
            bad |= !cJSON_AddStringToObject(jb, "file", scene_file);
            char where[48];
            if (it->place == PLACE_VIEW)
                snprintf(where, sizeof where, "bufferView %d", it->view);
            else
                snprintf(where, sizeof where, "data URI");
            bad |= !cJSON_AddStringToObject(jb, "embedded", where);
        }
        if (o->kept)
            bad |= !cJSON_AddStringToObject(jb, "reason", o->kept_why ? o->kept_why : "kept");
        if (it->dup_of >= 0 && o->image >= 0)
            bad |= !cJSON_AddNumberToObject(jb, "shared_with_image", o->image);
        if (o->folded)
            bad |= !cJSON_AddTrueToObject(jb, "roughness_folded");
    }
    char *text = bad ? NULL : cJSON_Print(root);
    cJSON_Delete(root);
    if (!text)
        return oom(b);
    size_t n = strlen(text);
    text[n] = '\n';
    texres_result r = write_file(b, "report.json", text, n + 1);
    cJSON_free(text);
    return r;
}

/* A kept image (one texres cannot decode) stays at its original size: the
 * estimate's result says so too, so no report or table claims a size that
 * was not written. */
static void give_back_kept_sizes(bake *b)
{
    texres_estimate *est = b->est;
    for (size_t t = 0; t < b->scene->texture_count && t < est->result_count; t++) {
        int k = b->item_of_texture[t];
        if (k < 0 || !output_of(b, &b->items[k])->kept)
            continue;
        texres_texture_result *res = &est->results[t];
        if (res->original[0] <= 0 || res->original[1] <= 0)
            continue;
        est->stats.bytes_chosen += res->bytes_original - res->bytes_chosen;
        res->chosen[0] = res->original[0], res->chosen[1] = res->original[1];
        res->bytes_chosen = res->bytes_original;
    }
}

/* ------------------------------------------------------------------ PNG colour */

static uint32_t rd_be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

/* The encoded PNG out again with the source's colour chunks (iCCP, sRGB,
 * gAMA, cHRM) after its IHDR, so a resized image keeps its colour space.
 * An ICC profile is kept only when source and output are both grey or both
 * colour (a profile is for one of them). Leaves out as it is when src has
 * none or is no PNG. */
static texres_result keep_png_colour(texres_context *ctx, const uint8_t *src, size_t src_size, uint8_t **out,
                                     size_t *out_size)
{
    static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (src_size < 33 || memcmp(src, sig, 8) != 0 || *out_size < 33 || memcmp(*out, sig, 8) != 0)
        return TEXRES_OK;
    bool src_colour = (src[25] & 2) != 0, out_colour = ((*out)[25] & 2) != 0;
    size_t keep = 0;
    for (int pass = 0; pass < 2; pass++) {
        uint8_t *dst = NULL;
        size_t w = 33;
        if (pass == 1) {
            if (!keep)
                return TEXRES_OK;
            dst = texres__alloc(ctx, *out_size + keep);
            if (!dst)
                return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "PNG: out of memory");
            memcpy(dst, *out, 33);
        }
        for (size_t p = 8; p + 12 <= src_size;) {
            uint32_t len = rd_be32(src + p);
            if (len > src_size - p - 12)
                break;
            const uint8_t *type = src + p + 4;
            if (!memcmp(type, "IDAT", 4) || !memcmp(type, "PLTE", 4) || !memcmp(type, "IEND", 4))
                break;
            bool want = !memcmp(type, "sRGB", 4) || !memcmp(type, "gAMA", 4) || !memcmp(type, "cHRM", 4) ||
                        (!memcmp(type, "iCCP", 4) && src_colour == out_colour);
            if (want) {
                if (pass == 0)
                    keep += 12 + (size_t)len;
                else
                    memcpy(dst + w, src + p, 12 + (size_t)len), w += 12 + (size_t)len;
            }
            p += 12 + (size_t)len;
        }
        if (pass == 1) {
            memcpy(dst + w, *out + 33, *out_size - 33);
            texres__free(ctx, *out);
            *out = dst;
            *out_size += keep;
        }
    }
    return TEXRES_OK;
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
    texres__free(ctx, b->item_of_texture);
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
    texres__free(ctx, b->jn_images);
    texres__free(ctx, b->jn_views);
    texres__free(ctx, b->jn_buffers);
    texres__jedits_free(ctx, &b->edits);
    texres__gltf_doc_close(&b->doc);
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
    if (opts->jpeg_data_quality < 0 || opts->jpeg_data_quality > 100)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "bake: JPEG data quality %d is not in 1..100",
                             opts->jpeg_data_quality);
    if (opts->webp_quality < 0 || opts->webp_quality > 100)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "bake: WebP quality %d is not in 1..100",
                             opts->webp_quality);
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
        TEXRES__TRY(table(b, "images", &b->j_images, &b->jn_images, &b->n_images));
        TEXRES__TRY(table(b, "bufferViews", &b->j_views, &b->jn_views, &b->n_views));
        TEXRES__TRY(table(b, "buffers", &b->j_buffers, &b->jn_buffers, &b->n_buffers));
        b->buffer_data = texres__calloc(ctx, (size_t)b->n_buffers + 1, sizeof *b->buffer_data);
        b->buffer_size = texres__calloc(ctx, (size_t)b->n_buffers + 1, sizeof *b->buffer_size);
        if (!b->buffer_data || !b->buffer_size) {
            r = oom(b);
            goto fail;
        }
    }

    /* one item per glTF image (or per texture without a file) */
    size_t nt = b->scene->texture_count;
    int *item_of_texture = b->item_of_texture = texres__alloc(ctx, (nt + 1) * sizeof *item_of_texture);
    b->items = texres__calloc(ctx, (size_t)b->n_images + nt + 1, sizeof *b->items);
    b->order = texres__calloc(ctx, (size_t)b->n_images + nt + 1, sizeof *b->order);
    if (!item_of_texture || !b->items || !b->order) {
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
    if (r != TEXRES_OK)
        goto fail;
    plan_duplicates(b);
    give_back_kept_sizes(b);

    /* the temporary folder beside the output, "<out>.tmp.<random>" */
    TEXRES__TRY(texres__temp_folder(ctx, b->out_dir, &b->tmp_dir));
    tmp_made = true;
    char scene_file[NAME_MAX_BASE + 16] = "";
    if (gltf) {
        sanitize_base(spath, b->glb ? "scene.glb" : "scene.gltf", scene_file);
        if (!take_name(b, scene_file) || !take_name(b, "report.json")) {
            r = oom(b);
            goto fail;
        }
    } else if (spath) { /* read through assimp: written as a new .gltf (and its .bin) */
        char base[NAME_MAX_BASE + 16];
        sanitize_base(spath, "scene.gltf", base);
        char *dot = strrchr(base, '.');
        if (dot && dot != base)
            *dot = 0;
        snprintf(scene_file, sizeof scene_file, "%.*s.gltf", NAME_MAX_BASE, base);
        char bin[NAME_MAX_BASE + 16];
        snprintf(bin, sizeof bin, "%.*s.bin", NAME_MAX_BASE, base);
        if (!take_name(b, scene_file) || !take_name(b, bin) || !take_name(b, "report.json")) {
            r = oom(b);
            goto fail;
        }
    } else if (!take_name(b, "report.json")) {
        r = oom(b);
        goto fail;
    }
    TEXRES__TRY(name_items(b));
    TEXRES__TRY(run_phase(b, 0));
    TEXRES__TRY(run_phase(b, 1));
    TEXRES__TRY(load_copy_sources(b));

    if (gltf) {
        TEXRES__TRY(write_scene(b, scene_file));
    } else {
        for (int i = 0; i < b->n_items; i++) {
            const uint8_t *d;
            size_t n;
            output_bytes(&b->items[i], &d, &n);
            if (b->items[i].dup_of < 0)
                TEXRES__TRY(write_file(b, b->items[i].name, d, n));
        }
        if (spath)
            TEXRES__TRY(save_converted(b, scene_file));
    }
    TEXRES__TRY(write_report(b, gltf || spath ? scene_file : NULL));
    TEXRES__TRY(commit_dir(b));
    tmp_made = false;
    texres__temp_gone(ctx, b->tmp_dir, true);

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
    if (tmp_made) {
        remove_tree(b->tmp_dir);
        texres__temp_gone(ctx, b->tmp_dir, true);
    }
    bake_free(b);
    return r;
}
