/* texres_scene_save: any scene (read from glTF, through assimp, or built
 * through the API) as glTF 2.0. Invariant: what is written validates —
 * POSITION has min/max, normals are unit length, every index is in range,
 * every view starts on a 4-byte boundary, factors stay in their ranges
 * (emissive strength above 1 goes to KHR_materials_emissive_strength). */
#include "scene.h"
#include "gltfdoc.h"
#include "uri.h"
#include "../image/decode.h"
#include "../image/image.h"

#include <cjson/cJSON.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

typedef struct wbuf {
    texres_context *ctx;
    uint8_t *d;
    size_t n, cap;
    bool bad;
} wbuf;

typedef struct writer {
    texres_context *ctx;
    texres_scene *scene;
    const texres_scene_save_options *o;
    const char *path;
    char *dir;                    /* the saved file's folder, "" or ending in '/' */
    cJSON *root, *views, *accessors;
    wbuf bin;
    bool ext_used[8];
} writer;

enum { EXT_TRANSFORM, EXT_EMISSIVE_STRENGTH, EXT_N };

static texres_result oom(writer *w) { return texres__error(w->ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", w->path); }

/* Appends n bytes at a 4-byte boundary; returns the offset. */
static size_t wb_put(wbuf *b, const void *data, size_t n)
{
    size_t at = (b->n + 3) & ~(size_t)3;
    if (b->bad || at < b->n || n > SIZE_MAX - at || !texres__grow(b->ctx, (void **)&b->d, &b->cap, at + n + 4, 1)) {
        b->bad = true;
        return 0;
    }
    memset(b->d + b->n, 0, at - b->n);
    if (n)
        memcpy(b->d + at, data, n);
    b->n = at + n;
    return at;
}

static cJSON *num(double v) { return cJSON_CreateNumber(v); }

/* A view over bytes just put in the buffer, and an accessor on it. */
static int add_view(writer *w, size_t off, size_t len, int target)
{
    cJSON *v = cJSON_CreateObject();
    cJSON_AddItemToObject(v, "buffer", num(0));
    if (off)
        cJSON_AddItemToObject(v, "byteOffset", num((double)off));
    cJSON_AddItemToObject(v, "byteLength", num((double)len));
    if (target)
        cJSON_AddItemToObject(v, "target", num(target));
    cJSON_AddItemToArray(w->views, v);
    return cJSON_GetArraySize(w->views) - 1;
}

static int add_accessor(writer *w, const void *data, size_t elem, uint32_t count, int ctype, const char *type,
                        const float *mn, const float *mx, int ncomp)
{
    size_t off = wb_put(&w->bin, data, elem * count);
    int view = add_view(w, off, elem * count, ctype == 5125 ? 34963 : 34962); /* index or vertex data */
    cJSON *a = cJSON_CreateObject();
    cJSON_AddItemToObject(a, "bufferView", num(view));
    cJSON_AddItemToObject(a, "componentType", num(ctype));
    cJSON_AddItemToObject(a, "count", num(count));
    cJSON_AddStringToObject(a, "type", type);
    if (mn && mx) {
        cJSON *jn = cJSON_AddArrayToObject(a, "min"), *jx = cJSON_AddArrayToObject(a, "max");
        for (int k = 0; k < ncomp; k++) {
            cJSON_AddItemToArray(jn, num(mn[k]));
            cJSON_AddItemToArray(jx, num(mx[k]));
        }
    }
    cJSON_AddItemToArray(w->accessors, a);
    return cJSON_GetArraySize(w->accessors) - 1;
}

static texres_result write_mesh(writer *w, const texres__mesh *m, cJSON *meshes)
{
    uint32_t nv = m->vertex_count;
    size_t n3;
    if (!texres__mul_ok((size_t)nv, 3 * sizeof(float), &n3))
        return texres__error(w->ctx, TEXRES_ERROR_LIMIT, "%s: mesh %s is too large", w->path, m->name ? m->name : "");
    cJSON *jm = cJSON_CreateObject(), *prims = cJSON_AddArrayToObject(jm, "primitives");
    cJSON *p = cJSON_CreateObject(), *attrs = cJSON_AddObjectToObject(p, "attributes");
    cJSON_AddItemToArray(prims, p);
    cJSON_AddItemToArray(meshes, jm);
    if (m->name)
        cJSON_AddStringToObject(jm, "name", m->name);
    float mn[3] = {INFINITY, INFINITY, INFINITY}, mx[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t i = 0; i < nv; i++)
        for (int k = 0; k < 3; k++) {
            float v = m->positions[3 * (size_t)i + k];
            mn[k] = v < mn[k] ? v : mn[k];
            mx[k] = v > mx[k] ? v : mx[k];
        }
    cJSON_AddItemToObject(attrs, "POSITION",
                          num(add_accessor(w, m->positions, 12, nv, 5126, "VEC3", mn, mx, 3)));
    if (m->normals) {
        float *nn = texres__alloc(w->ctx, n3 + 1);
        if (!nn)
            return oom(w);
        for (uint32_t i = 0; i < nv; i++) {
            const float *s = m->normals + 3 * (size_t)i;
            float *d = nn + 3 * (size_t)i;
            double l = sqrt((double)s[0] * s[0] + (double)s[1] * s[1] + (double)s[2] * s[2]);
            if (l > 1e-12 && isfinite(l))
                d[0] = (float)(s[0] / l), d[1] = (float)(s[1] / l), d[2] = (float)(s[2] / l);
            else
                d[0] = 0, d[1] = 0, d[2] = 1;
        }
        cJSON_AddItemToObject(attrs, "NORMAL", num(add_accessor(w, nn, 12, nv, 5126, "VEC3", NULL, NULL, 0)));
        texres__free(w->ctx, nn);
    }
    int last_uv = -1;
    for (int k = 0; k < TEXRES_MAX_UV_SETS; k++)
        if (m->uvs[k])
            last_uv = k;
    float *zeros = NULL;
    for (int k = 0; k <= last_uv; k++) { /* sets are contiguous in glTF: a missing lower one is zeros */
        const float *uv = m->uvs[k];
        if (!uv) {
            if (!zeros && !(zeros = texres__calloc(w->ctx, (size_t)nv * 2 + 1, sizeof *zeros)))
                return oom(w);
            uv = zeros;
        }
        char key[32];
        snprintf(key, sizeof key, "TEXCOORD_%d", k);
        cJSON_AddItemToObject(attrs, key, num(add_accessor(w, uv, 8, nv, 5126, "VEC2", NULL, NULL, 0)));
    }
    texres__free(w->ctx, zeros);
    if ((uint64_t)m->triangle_count * 3 > UINT32_MAX)
        return texres__error(w->ctx, TEXRES_ERROR_LIMIT, "%s: too many triangles", w->path);
    cJSON_AddItemToObject(p, "indices",
                          num(add_accessor(w, m->indices, 4, m->triangle_count * 3, 5125, "SCALAR", NULL, NULL, 0)));
    if (m->material >= 0)
        cJSON_AddItemToObject(p, "material", num(m->material));
    return TEXRES_OK;
}

/* ------------------------------------------------------------------ materials */

/* Where a kind's textureInfo lives: the extension object (NULL: the
 * material or pbrMetallicRoughness) and the key. */
static void slot_place(texres_kind k, const char **ext, const char **key)
{
    static const struct {
        const char *ext, *key;
    } t[TEXRES_KIND_COUNT] = {
        [TEXRES_KIND_BASE_COLOR] = {"pbr", "baseColorTexture"},
        [TEXRES_KIND_METALLIC_ROUGHNESS] = {"pbr", "metallicRoughnessTexture"},
        [TEXRES_KIND_NORMAL] = {NULL, "normalTexture"},
        [TEXRES_KIND_OCCLUSION] = {NULL, "occlusionTexture"},
        [TEXRES_KIND_EMISSIVE] = {NULL, "emissiveTexture"},
        [TEXRES_KIND_TRANSMISSION] = {"KHR_materials_transmission", "transmissionTexture"},
        [TEXRES_KIND_THICKNESS] = {"KHR_materials_volume", "thicknessTexture"},
        [TEXRES_KIND_CLEARCOAT] = {"KHR_materials_clearcoat", "clearcoatTexture"},
        [TEXRES_KIND_CLEARCOAT_ROUGHNESS] = {"KHR_materials_clearcoat", "clearcoatRoughnessTexture"},
        [TEXRES_KIND_CLEARCOAT_NORMAL] = {"KHR_materials_clearcoat", "clearcoatNormalTexture"},
        [TEXRES_KIND_SHEEN_COLOR] = {"KHR_materials_sheen", "sheenColorTexture"},
        [TEXRES_KIND_SHEEN_ROUGHNESS] = {"KHR_materials_sheen", "sheenRoughnessTexture"},
        [TEXRES_KIND_SPECULAR] = {"KHR_materials_specular", "specularTexture"},
        [TEXRES_KIND_SPECULAR_COLOR] = {"KHR_materials_specular", "specularColorTexture"},
        [TEXRES_KIND_IRIDESCENCE] = {"KHR_materials_iridescence", "iridescenceTexture"},
        [TEXRES_KIND_IRIDESCENCE_THICKNESS] = {"KHR_materials_iridescence", "iridescenceThicknessTexture"},
        [TEXRES_KIND_ANISOTROPY] = {"KHR_materials_anisotropy", "anisotropyTexture"},
        [TEXRES_KIND_DIFFUSE_TRANSMISSION] = {"KHR_materials_diffuse_transmission", "diffuseTransmissionTexture"},
        [TEXRES_KIND_DIFFUSE_TRANSMISSION_COLOR] = {"KHR_materials_diffuse_transmission",
                                                    "diffuseTransmissionColorTexture"},
    };
    *ext = (int)k >= 0 && k < TEXRES_KIND_COUNT ? t[k].ext : NULL;
    *key = (int)k >= 0 && k < TEXRES_KIND_COUNT ? t[k].key : NULL;
}

static cJSON *child_obj(cJSON *o, const char *key)
{
    cJSON *c = cJSON_GetObjectItemCaseSensitive(o, key);
    return c ? c : cJSON_AddObjectToObject(o, key);
}

static void write_material(writer *w, const texres__material *mat, cJSON *materials)
{
    const texres_material_desc *d = &mat->desc;
    cJSON *m = cJSON_CreateObject();
    cJSON_AddItemToArray(materials, m);
    if (d->name)
        cJSON_AddStringToObject(m, "name", d->name);
    cJSON *pbr = cJSON_AddObjectToObject(m, "pbrMetallicRoughness");
    bool bc_set = d->base_color[0] || d->base_color[1] || d->base_color[2] || d->base_color[3];
    if (bc_set) {
        cJSON *bc = cJSON_AddArrayToObject(pbr, "baseColorFactor");
        for (int k = 0; k < 4; k++)
            cJSON_AddItemToArray(bc, num(fmin(fmax(d->base_color[k], 0), 1)));
    }
    cJSON_AddItemToObject(pbr, "metallicFactor", num(fmin(fmax(d->metallic, 0), 1)));
    cJSON_AddItemToObject(pbr, "roughnessFactor", num(fmin(fmax(d->roughness, 0), 1)));
    if (d->alpha_mode == TEXRES_ALPHA_MASK) {
        cJSON_AddStringToObject(m, "alphaMode", "MASK");
        if (d->alpha_cutoff > 0)
            cJSON_AddItemToObject(m, "alphaCutoff", num(d->alpha_cutoff));
    } else if (d->alpha_mode == TEXRES_ALPHA_BLEND) {
        cJSON_AddStringToObject(m, "alphaMode", "BLEND");
    }
    if (d->double_sided)
        cJSON_AddTrueToObject(m, "doubleSided");
    float e = fmaxf(d->emissive[0], fmaxf(d->emissive[1], d->emissive[2]));
    if (e > 0 && isfinite(e)) {
        float s = e > 1 ? e : 1;
        cJSON *ef = cJSON_AddArrayToObject(m, "emissiveFactor");
        for (int k = 0; k < 3; k++)
            cJSON_AddItemToArray(ef, num(fmax(d->emissive[k], 0) / s));
        if (s > 1) {
            cJSON_AddItemToObject(child_obj(child_obj(m, "extensions"), "KHR_materials_emissive_strength"),
                                  "emissiveStrength", num(s));
            w->ext_used[EXT_EMISSIVE_STRENGTH] = true;
        }
    }
    if (d->transmission > 0)
        cJSON_AddItemToObject(child_obj(child_obj(m, "extensions"), "KHR_materials_transmission"),
                              "transmissionFactor", num(fmin(d->transmission, 1)));
    if (d->thickness > 0)
        cJSON_AddItemToObject(child_obj(child_obj(m, "extensions"), "KHR_materials_volume"), "thicknessFactor",
                              num(d->thickness));
    if (d->ior > 0 && d->ior != 1.5f && (d->ior >= 1 || d->ior == 0))
        cJSON_AddItemToObject(child_obj(child_obj(m, "extensions"), "KHR_materials_ior"), "ior", num(d->ior));
    for (int s = 0; s < d->slot_count; s++) {
        const texres_texture_slot *sl = &d->slots[s];
        const char *ext, *key;
        slot_place(sl->kind, &ext, &key);
        if (sl->texture < 0 || !key)
            continue;
        cJSON *parent = !ext ? m : !strcmp(ext, "pbr") ? pbr : child_obj(child_obj(m, "extensions"), ext);
        if (cJSON_GetObjectItemCaseSensitive(parent, key))
            continue; /* one use per place: the first */
        cJSON *ti = cJSON_AddObjectToObject(parent, key);
        cJSON_AddItemToObject(ti, "index", num(sl->texture));
        if (sl->uv_set > 0)
            cJSON_AddItemToObject(ti, "texCoord", num(sl->uv_set));
        float st = texres_slot_strength(sl);
        if (st != 1 && (sl->kind == TEXRES_KIND_NORMAL || sl->kind == TEXRES_KIND_CLEARCOAT_NORMAL))
            cJSON_AddItemToObject(ti, "scale", num(st));
        else if (st != 1 && sl->kind == TEXRES_KIND_OCCLUSION)
            cJSON_AddItemToObject(ti, "strength", num(fmin(fmax(st, 0), 1)));
        float sx = sl->scale[0] == 0 && sl->scale[1] == 0 ? 1 : sl->scale[0];
        float sy = sl->scale[0] == 0 && sl->scale[1] == 0 ? 1 : sl->scale[1];
        if (sl->offset[0] || sl->offset[1] || sl->rotation || sx != 1 || sy != 1) {
            cJSON *tt = child_obj(child_obj(ti, "extensions"), "KHR_texture_transform");
            if (sl->offset[0] || sl->offset[1]) {
                cJSON *o = cJSON_AddArrayToObject(tt, "offset");
                cJSON_AddItemToArray(o, num(sl->offset[0]));
                cJSON_AddItemToArray(o, num(sl->offset[1]));
            }
            if (sl->rotation)
                cJSON_AddItemToObject(tt, "rotation", num(sl->rotation));
            if (sx != 1 || sy != 1) {
                cJSON *o = cJSON_AddArrayToObject(tt, "scale");
                cJSON_AddItemToArray(o, num(sx));
                cJSON_AddItemToArray(o, num(sy));
            }
            w->ext_used[EXT_TRANSFORM] = true;
        }
    }
    if (!pbr->child)
        cJSON_DeleteItemFromObjectCaseSensitive(m, "pbrMetallicRoughness");
}

/* ------------------------------------------------------------------ images */

/* file relative to the folder dir (both resolved to absolute paths), or
 * NULL when either does not exist. */
static char *relative_to(texres_context *ctx, const char *dir, const char *file)
{
    char *a = realpath(*dir ? dir : ".", NULL), *f = realpath(file, NULL), *out = NULL;
    if (a && f) {
        /* the longest common prefix that ends at a component boundary */
        size_t la = strlen(a), common = 0;
        for (size_t i = 0;; i++) {
            bool end_a = i == la || a[i] == '/', end_f = !f[i] || f[i] == '/';
            if (end_a && end_f)
                common = i;
            if (i == la || !f[i] || a[i] != f[i])
                break;
        }
        if (la == 1) /* a is "/" */
            common = 0;
        int ups = 0;
        for (size_t i = common; i < la; i++)
            if (a[i] == '/')
                ups++;
        const char *rest = f + common + (f[common] == '/');
        size_t n = (size_t)ups * 3 + strlen(rest) + 1;
        if ((out = texres__alloc(ctx, n)) != NULL) {
            out[0] = 0;
            for (int k = 0; k < ups; k++)
                strcat(out, "../");
            strcat(out, rest);
        }
    }
    free(a);
    free(f);
    return out;
}

static const char *mime_of(texres__image_format f)
{
    switch (f) {
    case TEXRES__IMAGE_PNG: return "image/png";
    case TEXRES__IMAGE_JPEG: return "image/jpeg";
    case TEXRES__IMAGE_WEBP: return "image/webp";
    case TEXRES__IMAGE_KTX2: return "image/ktx2";
    default: return NULL;
    }
}

static texres_result write_image(writer *w, int id, cJSON *images)
{
    const texres__texture *t = &w->scene->textures[id];
    cJSON *im = cJSON_CreateObject();
    cJSON_AddItemToArray(images, im);
    if (t->desc.name)
        cJSON_AddStringToObject(im, "name", t->desc.name);
    const char *given = w->o && id < w->o->image_uri_count && w->o->image_uris ? w->o->image_uris[id] : NULL;
    char *rel = NULL;
    texres_result r = TEXRES_OK;
    if (!given && t->desc.source == TEXRES_SOURCE_IMAGE && t->encoded) {
        texres__image_info info = {0};
        const char *mime = texres__image_probe(w->ctx, t->encoded, t->encoded_size, "image", &info) == TEXRES_OK
                               ? mime_of(info.format)
                               : NULL;
        if (!mime)
            return texres__error(w->ctx, TEXRES_ERROR_UNSUPPORTED, "%s: texture %d: its embedded image is no glTF format",
                                 w->path, id);
        size_t off = wb_put(&w->bin, t->encoded, t->encoded_size);
        cJSON_AddItemToObject(im, "bufferView", num(add_view(w, off, t->encoded_size, 0)));
        cJSON_AddStringToObject(im, "mimeType", mime);
        return TEXRES_OK;
    }
    if (!given) {
        const char *file = t->path ? t->path : t->desc.uri;
        if (file)
            rel = relative_to(w->ctx, w->dir, file);
        if (!rel && file && t->desc.source == TEXRES_SOURCE_IMAGE)
            return texres__error(w->ctx, TEXRES_ERROR_IO, "%s: texture %d: cannot find its file %s", w->path, id, file);
        given = rel;
    }
    if (t->desc.source != TEXRES_SOURCE_IMAGE && t->desc.generator) {
        cJSON *tx = child_obj(child_obj(im, "extras"), "texres");
        cJSON_AddStringToObject(tx, "procedural", t->desc.generator);
        cJSON *ps = cJSON_AddObjectToObject(tx, "params");
        for (int k = 0; k < t->desc.param_count; k++)
            cJSON_AddStringToObject(ps, t->desc.params[k].key, t->desc.params[k].value);
        if (t->desc.width > 0 && t->desc.height > 0) {
            cJSON *sz = cJSON_AddArrayToObject(tx, "size");
            cJSON_AddItemToArray(sz, num(t->desc.width));
            cJSON_AddItemToArray(sz, num(t->desc.height));
        }
    } else if (t->desc.source != TEXRES_SOURCE_IMAGE) {
        texres__log(w->ctx, TEXRES_LOG_WARNING,
                    "%s: texture %d is made by a callback or command, which glTF cannot hold; a placeholder is written",
                    w->path, id);
    }
    if (given) {
        char *enc = texres__uri_encode(w->ctx, given, "/");
        if (!enc)
            r = oom(w);
        else
            cJSON_AddStringToObject(im, "uri", enc);
        texres__free(w->ctx, enc);
    } else { /* a 1x1 grey PNG stands in (procedural without a preview) */
        uint8_t px[4] = {128, 128, 128, 255};
        texres__pixels p1 = {.width = 1, .height = 1, .channels = 4, .bytes_per_channel = 1, .data = px};
        uint8_t *png = NULL;
        size_t n = 0;
        r = texres__image_encode_png(w->ctx, &p1, w->path, &png, &n);
        if (r == TEXRES_OK) {
            size_t off = wb_put(&w->bin, png, n);
            cJSON_AddItemToObject(im, "bufferView", num(add_view(w, off, n, 0)));
            cJSON_AddStringToObject(im, "mimeType", "image/png");
        }
        texres__free(w->ctx, png);
    }
    texres__free(w->ctx, rel);
    return r;
}

/* ------------------------------------------------------------------ nodes */

static void write_camera(writer *w, const texres__camera *c, int index, cJSON *nodes, cJSON *cameras)
{
    const texres_camera_desc *d = &c->desc;
    cJSON *cam = cJSON_CreateObject();
    cJSON_AddItemToArray(cameras, cam);
    if (d->name)
        cJSON_AddStringToObject(cam, "name", d->name);
    if (d->ymag > 0) {
        /* xmag 0 means "from the render's aspect", which glTF cannot say:
         * square (the file's readers take its xmag as it is) */
        cJSON_AddStringToObject(cam, "type", "orthographic");
        cJSON *ort = cJSON_AddObjectToObject(cam, "orthographic");
        cJSON_AddItemToObject(ort, "xmag", num(d->xmag > 0 ? d->xmag : d->ymag));
        cJSON_AddItemToObject(ort, "ymag", num(d->ymag));
        cJSON_AddItemToObject(ort, "zfar", num(1e6));
        cJSON_AddItemToObject(ort, "znear", num(0));
    } else {
        cJSON_AddStringToObject(cam, "type", "perspective");
        cJSON *per = cJSON_AddObjectToObject(cam, "perspective");
        cJSON_AddItemToObject(per, "yfov", num(d->yfov > 0 ? d->yfov : TEXRES__DEFAULT_YFOV));
        cJSON_AddItemToObject(per, "znear", num(0.01));
    }
    /* the node looks along its -Z: z = normalize(position - target) */
    double z[3] = {d->position[0] - d->target[0], d->position[1] - d->target[1], d->position[2] - d->target[2]};
    double up[3] = {d->up[0], d->up[1], d->up[2]};
    if (!up[0] && !up[1] && !up[2])
        up[1] = 1;
    double zl = sqrt(z[0] * z[0] + z[1] * z[1] + z[2] * z[2]);
    if (!(zl > 0))
        z[0] = 0, z[1] = 0, z[2] = 1, zl = 1;
    for (int k = 0; k < 3; k++)
        z[k] /= zl;
    double x[3] = {up[1] * z[2] - up[2] * z[1], up[2] * z[0] - up[0] * z[2], up[0] * z[1] - up[1] * z[0]};
    double xl = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    if (!(xl > 1e-9)) { /* up along the view: any perpendicular */
        double a[3] = {fabs(z[0]) < 0.9 ? 1 : 0, fabs(z[0]) < 0.9 ? 0 : 1, 0};
        x[0] = a[1] * z[2] - a[2] * z[1], x[1] = a[2] * z[0] - a[0] * z[2], x[2] = a[0] * z[1] - a[1] * z[0];
        xl = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    }
    for (int k = 0; k < 3; k++)
        x[k] /= xl;
    double y[3] = {z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0]};
    /* rotation as a unit quaternion (from the matrix [x y z]) */
    double m00 = x[0], m11 = y[1], m22 = z[2], tr = m00 + m11 + m22, q[4];
    if (tr > 0) {
        double s = sqrt(tr + 1) * 2;
        q[3] = 0.25 * s, q[0] = (y[2] - z[1]) / s, q[1] = (z[0] - x[2]) / s, q[2] = (x[1] - y[0]) / s;
    } else if (m00 > m11 && m00 > m22) {
        double s = sqrt(1 + m00 - m11 - m22) * 2;
        q[3] = (y[2] - z[1]) / s, q[0] = 0.25 * s, q[1] = (y[0] + x[1]) / s, q[2] = (z[0] + x[2]) / s;
    } else if (m11 > m22) {
        double s = sqrt(1 + m11 - m00 - m22) * 2;
        q[3] = (z[0] - x[2]) / s, q[0] = (y[0] + x[1]) / s, q[1] = 0.25 * s, q[2] = (z[1] + y[2]) / s;
    } else {
        double s = sqrt(1 + m22 - m00 - m11) * 2;
        q[3] = (x[1] - y[0]) / s, q[0] = (z[0] + x[2]) / s, q[1] = (z[1] + y[2]) / s, q[2] = 0.25 * s;
    }
    double ql = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    cJSON *n = cJSON_CreateObject();
    cJSON_AddItemToArray(nodes, n);
    if (d->name)
        cJSON_AddStringToObject(n, "name", d->name);
    cJSON_AddItemToObject(n, "camera", num(index));
    cJSON *jr = cJSON_AddArrayToObject(n, "rotation"), *jt = cJSON_AddArrayToObject(n, "translation");
    for (int k = 0; k < 4; k++)
        cJSON_AddItemToArray(jr, num((float)(q[k] / ql)));
    for (int k = 0; k < 3; k++)
        cJSON_AddItemToArray(jt, num(d->position[k]));
    (void)w;
}

static bool is_identity(const float m[16])
{
    for (int i = 0; i < 16; i++)
        if (m[i] != (i % 5 == 0 ? 1.0f : 0.0f))
            return false;
    return true;
}

/* ------------------------------------------------------------------ entry */

texres_result texres_scene_save(texres_scene *scene, const char *path, const texres_scene_save_options *opts)
{
    if (!scene || !path || !*path)
        return scene ? texres__error(scene->ctx, TEXRES_ERROR_INVALID_ARGUMENT, "scene save: no path")
                     : TEXRES_ERROR_INVALID_ARGUMENT;
    texres_context *ctx = scene->ctx;
    writer w0 = {.ctx = ctx, .scene = scene, .o = opts, .path = path, .bin = {.ctx = ctx}}, *w = &w0;
    texres_result r = TEXRES_OK;
    char *text = NULL, *binpath = NULL, *binname = NULL;
    uint8_t *glb = NULL;
    size_t pl = strlen(path);
    bool as_glb = pl > 4 && !strcasecmp(path + pl - 4, ".glb");
    const char *slash = strrchr(path, '/');
    size_t dn = slash ? (size_t)(slash - path) + 1 : 0;
    w->dir = texres__alloc(ctx, dn + 1);
    w->root = cJSON_CreateObject();
    if (!w->dir || !w->root) {
        r = oom(w);
        goto fail;
    }
    memcpy(w->dir, path, dn);
    w->dir[dn] = 0;
    cJSON *asset = cJSON_AddObjectToObject(w->root, "asset");
    cJSON_AddStringToObject(asset, "version", "2.0");
    cJSON_AddStringToObject(asset, "generator", "texres 0.1.0");
    cJSON *ext_used = cJSON_AddArrayToObject(w->root, "extensionsUsed");
    cJSON_AddItemToObject(w->root, "scene", num(0));
    cJSON *scenes = cJSON_AddArrayToObject(w->root, "scenes");
    cJSON *nodes = cJSON_AddArrayToObject(w->root, "nodes");
    cJSON *meshes = cJSON_AddArrayToObject(w->root, "meshes");
    cJSON *materials = cJSON_AddArrayToObject(w->root, "materials");
    cJSON *textures = cJSON_AddArrayToObject(w->root, "textures");
    cJSON *images = cJSON_AddArrayToObject(w->root, "images");
    cJSON *samplers = cJSON_AddArrayToObject(w->root, "samplers");
    cJSON *cameras = cJSON_AddArrayToObject(w->root, "cameras");
    w->accessors = cJSON_AddArrayToObject(w->root, "accessors");
    w->views = cJSON_AddArrayToObject(w->root, "bufferViews");
    cJSON *buffers = cJSON_AddArrayToObject(w->root, "buffers");
    if (!scenes || !buffers) {
        r = oom(w);
        goto fail;
    }
    for (size_t i = 0; i < scene->mesh_count; i++)
        TEXRES__TRY(write_mesh(w, &scene->meshes[i], meshes));
    for (size_t i = 0; i < scene->material_count; i++)
        write_material(w, &scene->materials[i], materials);
    if (scene->texture_count)
        cJSON_AddItemToArray(samplers, cJSON_CreateObject()); /* repeat, linear-mipmap: glTF's defaults */
    for (size_t i = 0; i < scene->texture_count; i++) {
        cJSON *t = cJSON_CreateObject();
        cJSON_AddItemToObject(t, "sampler", num(0));
        cJSON_AddItemToObject(t, "source", num((double)i));
        cJSON_AddItemToArray(textures, t);
        TEXRES__TRY(write_image(w, (int)i, images));
    }
    cJSON *sn = cJSON_CreateObject(), *roots = cJSON_AddArrayToObject(sn, "nodes");
    cJSON_AddItemToArray(scenes, sn);
    for (size_t i = 0; i < scene->instance_count; i++) {
        const texres__instance *in = &scene->instances[i];
        cJSON *n = cJSON_CreateObject();
        cJSON_AddItemToObject(n, "mesh", num(in->mesh));
        if (!is_identity(in->transform)) {
            cJSON *m = cJSON_AddArrayToObject(n, "matrix");
            for (int k = 0; k < 16; k++)
                cJSON_AddItemToArray(m, num(in->transform[k]));
        }
        cJSON_AddItemToArray(nodes, n);
        cJSON_AddItemToArray(roots, num(cJSON_GetArraySize(nodes) - 1));
    }
    for (size_t i = 0; i < scene->camera_count; i++) {
        write_camera(w, &scene->cameras[i], (int)i, nodes, cameras);
        cJSON_AddItemToArray(roots, num(cJSON_GetArraySize(nodes) - 1));
    }
    static const char *const ext_names[EXT_N] = {"KHR_texture_transform", "KHR_materials_emissive_strength"};
    for (int k = 0; k < EXT_N; k++)
        if (w->ext_used[k])
            cJSON_AddItemToArray(ext_used, cJSON_CreateString(ext_names[k]));
    for (size_t i = 0; i < scene->material_count; i++) { /* the KHR_materials_* the materials hold */
        const cJSON *ex = cJSON_GetObjectItemCaseSensitive(cJSON_GetArrayItem(materials, (int)i), "extensions"), *e;
        cJSON_ArrayForEach(e, ex)
        {
            bool have = false;
            const cJSON *u;
            cJSON_ArrayForEach(u, ext_used) have |= !strcmp(u->valuestring, e->string);
            if (!have)
                cJSON_AddItemToArray(ext_used, cJSON_CreateString(e->string));
        }
    }
    if (w->bin.bad) {
        r = oom(w);
        goto fail;
    }
    /* empty tables are not valid glTF: drop them */
    static const char *const tables[] = {"extensionsUsed", "nodes",   "meshes",  "materials", "textures", "images",
                                         "samplers",       "cameras", "accessors", "bufferViews"};
    for (size_t k = 0; k < sizeof tables / sizeof *tables; k++)
        if (cJSON_GetArraySize(cJSON_GetObjectItemCaseSensitive(w->root, tables[k])) == 0)
            cJSON_DeleteItemFromObjectCaseSensitive(w->root, tables[k]);
    if (!cJSON_GetArraySize(roots))
        cJSON_DeleteItemFromObjectCaseSensitive(sn, "nodes");
    if (w->bin.n) {
        cJSON *b = cJSON_CreateObject();
        cJSON_AddItemToObject(b, "byteLength", num((double)w->bin.n));
        if (!as_glb) {
            const char *base = slash ? slash + 1 : path;
            size_t bl = strlen(base);
            const char *dot = strrchr(base, '.');
            size_t stem = dot ? (size_t)(dot - base) : bl;
            binname = texres__alloc(ctx, stem + 5);
            binpath = texres__alloc(ctx, dn + stem + 5);
            if (!binname || !binpath) {
                cJSON_Delete(b);
                r = oom(w);
                goto fail;
            }
            snprintf(binname, stem + 5, "%.*s.bin", (int)stem, base);
            snprintf(binpath, dn + stem + 5, "%.*s%s", (int)dn, path, binname);
            char *enc = texres__uri_encode(ctx, binname, "/");
            if (enc)
                cJSON_AddStringToObject(b, "uri", enc);
            texres__free(ctx, enc);
        }
        cJSON_AddItemToArray(buffers, b);
    } else {
        cJSON_DeleteItemFromObjectCaseSensitive(w->root, "buffers");
    }
    text = as_glb ? cJSON_PrintUnformatted(w->root) : cJSON_Print(w->root);
    if (!text) {
        r = oom(w);
        goto fail;
    }
    if (as_glb) {
        size_t size;
        TEXRES__TRY(texres__glb_pack(ctx, path, text, strlen(text), w->bin.n > 0, w->bin.d, w->bin.n, &glb, &size));
        TEXRES__TRY(texres__write_file_atomic(ctx, path, glb, size));
    } else {
        if (binpath)
            TEXRES__TRY(texres__write_file_atomic(ctx, binpath, w->bin.d, w->bin.n));
        size_t n = strlen(text);
        text[n] = '\n';
        r = texres__write_file_atomic(ctx, path, text, n + 1);
        text[n] = 0;
    }
fail:
    cJSON_free(text);
    cJSON_Delete(w->root);
    texres__free(ctx, glb);
    texres__free(ctx, w->bin.d);
    texres__free(ctx, w->dir);
    texres__free(ctx, binpath);
    texres__free(ctx, binname);
    return r;
}
