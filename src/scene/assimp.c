/* Reader for every format assimp imports (OBJ+MTL, FBX, DAE, ...), through
 * its C API. It owns the translation from aiScene to the scene model: one
 * texres material per aiMaterial, one mesh per triangle aiMesh, one instance
 * per node reference, one texture per distinct image file or embedded image.
 * Invariant: every path out of texres__assimp_load releases the aiScene and
 * the temporaries it allocated; UVs are taken as stored (no aiProcess_FlipUVs,
 * no generated UVs), since the density depends only on |dv|, not on its sign. */
#include "scene.h"

#include "../image/image.h"

#include <assimp/cimport.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

/* One distinct image: a file (resolved path) or an embedded texture. */
typedef struct tex_key {
    char *path;                   /* resolved file path, or NULL for embedded */
    int embedded;                 /* index in aiScene.mTextures, or -1 */
    int id;                       /* scene texture id */
} tex_key;

typedef struct loader {
    texres_scene *scene;
    texres_context *ctx;
    const char *path;             /* the model file, for messages */
    char *dir;                    /* its folder with a trailing '/', or "" */
    const struct aiScene *ai;
    tex_key *texs;
    size_t tex_count, tex_cap;
    int *material_ids;            /* aiMaterial index -> texres material id */
    int *mesh_ids;                /* aiMesh index -> texres mesh id, -1 if skipped */
} loader;

/* Node-walk stack entry: a node and its parent's world transform. */
typedef struct walk_item {
    const struct aiNode *node;
    float parent[16];
    uint32_t depth;
} walk_item;

#define OOM(L) texres__error((L)->ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", (L)->path)

/* aiMatrix4x4 is row-major (a4 = x translation); texres is column-major. */
static void matrix_from_ai(const struct aiMatrix4x4 *a, float m[16])
{
    const float r[16] = {
        (float)a->a1, (float)a->b1, (float)a->c1, (float)a->d1, /* column 0 */
        (float)a->a2, (float)a->b2, (float)a->c2, (float)a->d2, /* column 1 */
        (float)a->a3, (float)a->b3, (float)a->c3, (float)a->d3, /* column 2 */
        (float)a->a4, (float)a->b4, (float)a->c4, (float)a->d4, /* column 3 */
    };
    memcpy(m, r, sizeof r);
}

static const char *ai_str(const struct aiString *s) { return s->length ? s->data : ""; }

/* Re-prefixes the context's current message with the model's path, so an
 * error from a texture probe names both files. */
static texres_result wrap_error(loader *L, texres_result r)
{
    char msg[TEXRES__ERROR_MAX];
    snprintf(msg, sizeof msg, "%s", texres_context_error(L->ctx));
    return texres__error(L->ctx, r, "%s: %s", L->path, msg);
}

static bool file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

/* dir + rel, with backslashes turned into slashes; absolute paths kept. */
static char *resolve_path(loader *L, const char *rel)
{
    size_t nd = strlen(L->dir), nr = strlen(rel);
    while (nr > 2 && rel[0] == '.' && (rel[1] == '/' || rel[1] == '\\')) {
        rel += 2;
        nr -= 2;
    }
    bool absolute = rel[0] == '/' || rel[0] == '\\';
    char *out = texres__alloc(L->ctx, (absolute ? 0 : nd) + nr + 1);
    if (!out)
        return NULL;
    size_t k = 0;
    if (!absolute) {
        memcpy(out, L->dir, nd);
        k = nd;
    }
    for (size_t i = 0; i < nr; i++)
        out[k++] = rel[i] == '\\' ? '/' : rel[i];
    out[k] = '\0';
    return out;
}

static const char *short_name(const char *p)
{
    const char *s = strrchr(p, '/');
    const char *b = strrchr(p, '\\');
    if (b && (!s || b > s))
        s = b;
    return s ? s + 1 : p;
}

/* The embedded texture a material path refers to, as aiScene::GetEmbeddedTexture
 * finds it ("*N", or the same short file name); -1 when none. */
static int find_embedded(const struct aiScene *ai, const char *p)
{
    if (!ai->mTextures || ai->mNumTextures == 0)
        return -1;
    if (p[0] == '*') {
        char *end = NULL;
        long idx = strtol(p + 1, &end, 10);
        if (end == p + 1 || *end != '\0' || idx < 0 || idx >= (long)ai->mNumTextures)
            return -1;
        return (int)idx;
    }
    const char *sn = short_name(p);
    for (unsigned i = 0; i < ai->mNumTextures; i++)
        if (ai->mTextures[i] && strcmp(short_name(ai_str(&ai->mTextures[i]->mFilename)), sn) == 0)
            return (int)i;
    return -1;
}

static texres_result remember_texture(loader *L, char *path, int embedded, int id)
{
    if (!texres__grow(L->ctx, (void **)&L->texs, &L->tex_cap, L->tex_count + 1, sizeof *L->texs)) {
        texres__free(L->ctx, path);
        return OOM(L);
    }
    L->texs[L->tex_count++] = (tex_key){.path = path, .embedded = embedded, .id = id};
    return TEXRES_OK;
}

static texres_result add_embedded_texture(loader *L, int index, int *out_id)
{
    for (size_t i = 0; i < L->tex_count; i++)
        if (L->texs[i].embedded == index) {
            *out_id = L->texs[i].id;
            return TEXRES_OK;
        }
    const struct aiTexture *t = L->ai->mTextures[index];
    const char *fname = ai_str(&t->mFilename);
    char label[64];
    snprintf(label, sizeof label, "*%d", index);
    const char *name = fname[0] ? fname : label;
    texres_texture_desc d = {.source = TEXRES_SOURCE_IMAGE, .name = name};
    if (t->mWidth > 0 && !t->pcData)
        return texres__error(L->ctx, TEXRES_ERROR_INVALID_DATA, "%s: embedded image %s has no data", L->path, name);
    if (t->mHeight == 0) {
        /* Compressed: pcData holds mWidth bytes of an encoded file. */
        texres__image_info info;
        texres_result r = texres__image_probe(L->ctx, (const uint8_t *)t->pcData, t->mWidth, name, &info);
        if (r == TEXRES_ERROR_UNSUPPORTED) {
            texres__log(L->ctx, TEXRES_LOG_WARNING, "%s: embedded image %s: format not supported, size unknown",
                        L->path, name);
        } else if (r != TEXRES_OK) {
            return wrap_error(L, r);
        } else {
            d.width = info.width;
            d.height = info.height;
            d.channels = info.channels;
            d.bytes_per_channel = info.bytes_per_channel;
        }
    } else {
        /* Uncompressed: mWidth x mHeight aiTexel (BGRA8). */
        if (t->mWidth > L->ctx->limits.max_image_side || t->mHeight > L->ctx->limits.max_image_side)
            return texres__error(L->ctx, TEXRES_ERROR_LIMIT, "%s: embedded image %s: %ux%u is over the limit",
                                 L->path, name, t->mWidth, t->mHeight);
        d.width = (int)t->mWidth;
        d.height = (int)t->mHeight;
        d.channels = 4;
        d.bytes_per_channel = 1;
    }
    int id;
    texres_result r = texres__scene_add_texture_indexed(L->scene, &d, -1, &id);
    if (r != TEXRES_OK)
        return wrap_error(L, r);
    r = remember_texture(L, NULL, index, id);
    if (r != TEXRES_OK)
        return r;
    *out_id = id;
    return TEXRES_OK;
}

static texres_result add_file_texture(loader *L, const char *written, int *out_id)
{
    char *resolved = resolve_path(L, written);
    if (!resolved)
        return OOM(L);
    /* Exporters often store absolute paths from the artist's machine; fall
     * back to the bare file name beside the model before giving up. */
    if (!file_exists(resolved)) {
        char *beside = resolve_path(L, short_name(written));
        if (!beside) {
            texres__free(L->ctx, resolved);
            return OOM(L);
        }
        if (file_exists(beside)) {
            texres__free(L->ctx, resolved);
            resolved = beside;
        } else {
            texres__free(L->ctx, beside);
        }
    }
    for (size_t i = 0; i < L->tex_count; i++)
        if (L->texs[i].path && strcmp(L->texs[i].path, resolved) == 0) {
            texres__free(L->ctx, resolved);
            *out_id = L->texs[i].id;
            return TEXRES_OK;
        }
    texres__image_info info;
    texres_result r = texres__image_probe_file(L->ctx, resolved, &info);
    texres_texture_desc d = {.source = TEXRES_SOURCE_IMAGE, .uri = resolved};
    if (r == TEXRES_ERROR_UNSUPPORTED) {
        /* A real file in a format the header probe does not know (TGA, DDS,
         * ...): keep it, with an unknown size, rather than refuse the scene. */
        texres__log(L->ctx, TEXRES_LOG_WARNING, "%s: texture %s: format not supported, size unknown", L->path,
                    resolved);
    } else if (r != TEXRES_OK) {
        texres__free(L->ctx, resolved);
        return wrap_error(L, r);
    } else {
        d.width = info.width;
        d.height = info.height;
        d.channels = info.channels;
        d.bytes_per_channel = info.bytes_per_channel;
    }
    /* The name keeps the path as the material wrote it (slashes normalized);
     * uri is the file to open. */
    while (written[0] == '.' && (written[1] == '/' || written[1] == '\\') && written[2])
        written += 2;
    char *name = texres__strdup(L->ctx, written);
    if (!name) {
        texres__free(L->ctx, resolved);
        return OOM(L);
    }
    for (char *c = name; *c; c++)
        if (*c == '\\')
            *c = '/';
    d.name = name;
    int id;
    r = texres__scene_add_texture_indexed(L->scene, &d, -1, &id);
    texres__free(L->ctx, name);
    if (r != TEXRES_OK) {
        texres__free(L->ctx, resolved);
        return wrap_error(L, r);
    }
    r = remember_texture(L, resolved, -1, id);
    if (r != TEXRES_OK)
        return r;
    *out_id = id;
    return TEXRES_OK;
}

static texres_result texture_for_path(loader *L, const char *written, int *out_id)
{
    int emb = find_embedded(L->ai, written);
    if (emb >= 0)
        return add_embedded_texture(L, emb, out_id);
    if (written[0] == '*')
        return texres__error(L->ctx, TEXRES_ERROR_INVALID_DATA, "%s: embedded texture %s does not exist", L->path,
                             written);
    return add_file_texture(L, written, out_id);
}

/* Which assimp texture types become which texres kinds. Only texture types
 * that carry an image a renderer samples through UVs are listed. */
typedef struct type_map {
    enum aiTextureType type;
    unsigned index_lo, index_hi;  /* texture indices of that type, inclusive */
    texres_kind kind;
} type_map;

static const type_map type_maps[] = {
    {aiTextureType_BASE_COLOR, 0, ~0u, TEXRES_KIND_BASE_COLOR},
    {aiTextureType_DIFFUSE, 0, ~0u, TEXRES_KIND_BASE_COLOR},
    /* An opacity map (OBJ map_d) is sampled like base colour's alpha, at the
     * same footprint, so it gets that kind's bias. */
    {aiTextureType_OPACITY, 0, ~0u, TEXRES_KIND_BASE_COLOR},
    {aiTextureType_NORMALS, 0, ~0u, TEXRES_KIND_NORMAL},
    /* OBJ's bump / map_bump land in HEIGHT; bump and displacement maps need
     * the finer resolution of normal maps. */
    {aiTextureType_HEIGHT, 0, ~0u, TEXRES_KIND_NORMAL},
    {aiTextureType_DISPLACEMENT, 0, ~0u, TEXRES_KIND_NORMAL},
    {aiTextureType_METALNESS, 0, ~0u, TEXRES_KIND_METALLIC_ROUGHNESS},
    {aiTextureType_DIFFUSE_ROUGHNESS, 0, ~0u, TEXRES_KIND_METALLIC_ROUGHNESS},
    /* Phong's shininess map (map_Ns) plays the part of a roughness map. */
    {aiTextureType_SHININESS, 0, ~0u, TEXRES_KIND_METALLIC_ROUGHNESS},
    {aiTextureType_SPECULAR, 0, ~0u, TEXRES_KIND_SPECULAR_COLOR},
    {aiTextureType_EMISSION_COLOR, 0, ~0u, TEXRES_KIND_EMISSIVE},
    {aiTextureType_EMISSIVE, 0, ~0u, TEXRES_KIND_EMISSIVE},
    {aiTextureType_AMBIENT_OCCLUSION, 0, ~0u, TEXRES_KIND_OCCLUSION},
    {aiTextureType_LIGHTMAP, 0, ~0u, TEXRES_KIND_OCCLUSION},
    {aiTextureType_AMBIENT, 0, ~0u, TEXRES_KIND_OCCLUSION},
    /* The PBR extensions, numbered as AI_MATKEY_*_TEXTURE defines them. */
    {aiTextureType_SHEEN, 0, 0, TEXRES_KIND_SHEEN_COLOR},
    {aiTextureType_SHEEN, 1, 1, TEXRES_KIND_SHEEN_ROUGHNESS},
    {aiTextureType_CLEARCOAT, 0, 0, TEXRES_KIND_CLEARCOAT},
    {aiTextureType_CLEARCOAT, 1, 1, TEXRES_KIND_CLEARCOAT_ROUGHNESS},
    {aiTextureType_CLEARCOAT, 2, 2, TEXRES_KIND_CLEARCOAT_NORMAL},
    {aiTextureType_TRANSMISSION, 0, 0, TEXRES_KIND_TRANSMISSION},
    {aiTextureType_TRANSMISSION, 1, 1, TEXRES_KIND_THICKNESS},
};

static bool slot_equal(const texres_texture_slot *a, const texres_texture_slot *b)
{
    return a->texture == b->texture && a->kind == b->kind && a->uv_set == b->uv_set && a->offset[0] == b->offset[0] &&
           a->offset[1] == b->offset[1] && a->rotation == b->rotation && a->scale[0] == b->scale[0] &&
           a->scale[1] == b->scale[1];
}

static bool get_float(const struct aiMaterial *m, const char *key, unsigned type, unsigned index, float *out)
{
    ai_real v = 0;
    unsigned n = 1;
    if (aiGetMaterialFloatArray(m, key, type, index, &v, &n) != aiReturn_SUCCESS || n < 1 || !isfinite(v))
        return false;
    *out = (float)v;
    return true;
}

static texres_result convert_material(loader *L, unsigned mi, int *out_id)
{
    const struct aiMaterial *m = L->ai->mMaterials[mi];
    texres_material_desc d = {0};
    struct aiString name;
    memset(&name, 0, sizeof name);
    if (aiGetMaterialString(m, AI_MATKEY_NAME, &name) == aiReturn_SUCCESS)
        d.name = ai_str(&name);

    struct aiColor4D c;
    if (aiGetMaterialColor(m, AI_MATKEY_BASE_COLOR, &c) == aiReturn_SUCCESS ||
        aiGetMaterialColor(m, AI_MATKEY_COLOR_DIFFUSE, &c) == aiReturn_SUCCESS) {
        d.base_color[0] = (float)c.r;
        d.base_color[1] = (float)c.g;
        d.base_color[2] = (float)c.b;
        d.base_color[3] = 1.0f;
    } else {
        d.base_color[0] = d.base_color[1] = d.base_color[2] = d.base_color[3] = 1.0f;
    }
    float opacity = 1.0f;
    if (get_float(m, AI_MATKEY_OPACITY, &opacity) && opacity < 1.0f) {
        d.alpha_mode = TEXRES_ALPHA_BLEND;
        d.base_color[3] = opacity < 0 ? 0 : opacity;
    }
    /* Formats without PBR factors (OBJ, most FBX) are dielectrics; a Phong
     * exponent maps to roughness as sqrt(2 / (n + 2)) (Walter et al. 2007). */
    d.metallic = 0.0f;
    d.roughness = 1.0f;
    float shininess;
    if (get_float(m, AI_MATKEY_SHININESS, &shininess) && shininess > 0)
        d.roughness = sqrtf(2.0f / (shininess + 2.0f));
    get_float(m, AI_MATKEY_METALLIC_FACTOR, &d.metallic);
    get_float(m, AI_MATKEY_ROUGHNESS_FACTOR, &d.roughness);
    get_float(m, AI_MATKEY_TRANSMISSION_FACTOR, &d.transmission);
    /* OBJ's Ni defaults to 1, which no real dielectric has; keep texres's
     * default (1.5) unless the file gives something that refracts. */
    float ior;
    if (get_float(m, AI_MATKEY_REFRACTI, &ior) && ior > 1.0f)
        d.ior = ior;
    int two = 0;
    unsigned n1 = 1;
    if (aiGetMaterialIntegerArray(m, AI_MATKEY_TWOSIDED, &two, &n1) == aiReturn_SUCCESS)
        d.double_sided = two != 0;

    for (size_t t = 0; t < sizeof type_maps / sizeof type_maps[0]; t++) {
        const type_map *tm = &type_maps[t];
        unsigned count = aiGetMaterialTextureCount(m, tm->type);
        for (unsigned i = tm->index_lo; i < count && i <= tm->index_hi; i++) {
            struct aiString p;
            memset(&p, 0, sizeof p);
            unsigned uvindex = 0;
            if (aiGetMaterialTexture(m, tm->type, i, &p, NULL, &uvindex, NULL, NULL, NULL, NULL) !=
                    aiReturn_SUCCESS ||
                p.length == 0)
                continue;
            int tex = -1;
            texres_result r = texture_for_path(L, ai_str(&p), &tex);
            if (r != TEXRES_OK)
                return r;
            texres_texture_slot sl = {.texture = tex, .kind = tm->kind, .uv_set = (int)uvindex};
            if (uvindex >= TEXRES_MAX_UV_SETS) {
                texres__log(L->ctx, TEXRES_LOG_WARNING, "%s: material %s: texture %s uses UV channel %u; using 0",
                            L->path, d.name ? d.name : "", ai_str(&p), uvindex);
                sl.uv_set = 0;
            }
            struct aiUVTransform uvt;
            if (aiGetMaterialUVTransform(m, AI_MATKEY_UVTRANSFORM(tm->type, i), &uvt) == aiReturn_SUCCESS) {
                float v[5] = {(float)uvt.mTranslation.x, (float)uvt.mTranslation.y, (float)uvt.mRotation,
                              (float)uvt.mScaling.x, (float)uvt.mScaling.y};
                if (isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]) && isfinite(v[3]) && isfinite(v[4])) {
                    /* assimp's rotation turns the other way from
                     * KHR_texture_transform's (its glTF importer negates
                     * it), so it is negated back. Its pivot (0.5, 0.5) moves
                     * only the offset, which the density ignores. */
                    sl.offset[0] = v[0];
                    sl.offset[1] = v[1];
                    sl.rotation = -v[2];
                    sl.scale[0] = v[3];
                    sl.scale[1] = v[4];
                }
            }
            bool dup = false;
            for (int k = 0; k < d.slot_count && !dup; k++)
                dup = slot_equal(&d.slots[k], &sl);
            if (dup)
                continue;
            if (d.slot_count == TEXRES_MAX_SLOTS) {
                texres__log(L->ctx, TEXRES_LOG_WARNING, "%s: material %s: more than %d textures; %s ignored",
                            L->path, d.name ? d.name : "", TEXRES_MAX_SLOTS, ai_str(&p));
                continue;
            }
            d.slots[d.slot_count++] = sl;
        }
    }
    texres_result r = texres_scene_add_material(L->scene, &d, out_id);
    return r == TEXRES_OK ? r : wrap_error(L, r);
}

static bool is_triangle_mesh(const struct aiMesh *m)
{
    return m && m->mVertices && m->mNumVertices > 0 && m->mNumFaces > 0 &&
           (m->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) != 0;
}

static texres_result convert_mesh(loader *L, unsigned index, int *out_id)
{
    const struct aiMesh *am = L->ai->mMeshes[index];
    texres_context *ctx = L->ctx;
    *out_id = -1;
    if (!is_triangle_mesh(am))
        return TEXRES_OK; /* points and lines: nothing a texture is seen on */
    size_t nv = am->mNumVertices;
    float *pos = texres__calloc(ctx, nv * 3 + 1, sizeof(float));
    float *nrm = am->mNormals ? texres__calloc(ctx, nv * 3 + 1, sizeof(float)) : NULL;
    float *uvs[TEXRES_MAX_UV_SETS] = {NULL};
    uint32_t *idx = texres__calloc(ctx, (size_t)am->mNumFaces * 3 + 1, sizeof(uint32_t));
    texres_result r = TEXRES_OK;
    if (!pos || !idx || (am->mNormals && !nrm)) {
        r = OOM(L);
        goto done;
    }
    for (size_t v = 0; v < nv; v++) {
        pos[v * 3 + 0] = (float)am->mVertices[v].x;
        pos[v * 3 + 1] = (float)am->mVertices[v].y;
        pos[v * 3 + 2] = (float)am->mVertices[v].z;
    }
    if (nrm) {
        bool finite = true;
        for (size_t v = 0; v < nv; v++) {
            nrm[v * 3 + 0] = (float)am->mNormals[v].x;
            nrm[v * 3 + 1] = (float)am->mNormals[v].y;
            nrm[v * 3 + 2] = (float)am->mNormals[v].z;
            finite = finite && isfinite(nrm[v * 3]) && isfinite(nrm[v * 3 + 1]) && isfinite(nrm[v * 3 + 2]);
        }
        if (!finite) {
            /* assimp marks broken normals with NaN; geometric normals are
             * better than poison. */
            texres__free(ctx, nrm);
            nrm = NULL;
        }
    }
    for (int k = 0; k < TEXRES_MAX_UV_SETS && k < AI_MAX_NUMBER_OF_TEXTURECOORDS; k++) {
        if (!am->mTextureCoords[k] || am->mNumUVComponents[k] < 2)
            continue;
        uvs[k] = texres__calloc(ctx, nv * 2 + 1, sizeof(float));
        if (!uvs[k]) {
            r = OOM(L);
            goto done;
        }
        for (size_t v = 0; v < nv; v++) {
            uvs[k][v * 2 + 0] = (float)am->mTextureCoords[k][v].x;
            uvs[k][v * 2 + 1] = (float)am->mTextureCoords[k][v].y;
        }
    }
    size_t ni = 0;
    for (unsigned f = 0; f < am->mNumFaces; f++) {
        const struct aiFace *face = &am->mFaces[f];
        if (face->mNumIndices != 3 || !face->mIndices)
            continue; /* a stray point or line SortByPType left behind */
        idx[ni++] = face->mIndices[0];
        idx[ni++] = face->mIndices[1];
        idx[ni++] = face->mIndices[2];
    }
    if (ni == 0)
        goto done;
    if (ni > UINT32_MAX || nv > UINT32_MAX) {
        r = texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: mesh %s is too large", L->path, ai_str(&am->mName));
        goto done;
    }
    int material = -1;
    if (am->mMaterialIndex < L->ai->mNumMaterials)
        material = L->material_ids[am->mMaterialIndex];
    texres_mesh_desc d = {
        .name = ai_str(&am->mName),
        .vertex_count = (uint32_t)nv,
        .positions = pos,
        .normals = nrm,
        .index_count = (uint32_t)ni,
        .indices = idx,
        .material = material,
    };
    for (int k = 0; k < TEXRES_MAX_UV_SETS; k++)
        d.uvs[k] = uvs[k];
    r = texres_scene_add_mesh(L->scene, &d, out_id);
    if (r != TEXRES_OK)
        r = wrap_error(L, r);
done:
    texres__free(ctx, pos);
    texres__free(ctx, nrm);
    for (int k = 0; k < TEXRES_MAX_UV_SETS; k++)
        texres__free(ctx, uvs[k]);
    texres__free(ctx, idx);
    return r;
}

static texres_result add_camera(loader *L, const struct aiCamera *cam, const float world[16])
{
    texres__v3 p = texres__m4_point(world, texres__v3_make((float)cam->mPosition.x, (float)cam->mPosition.y,
                                                           (float)cam->mPosition.z));
    /* mLookAt is a direction in the node's frame, not a point. */
    texres__v3 dir =
        texres__m4_vector(world, texres__v3_make((float)cam->mLookAt.x, (float)cam->mLookAt.y, (float)cam->mLookAt.z));
    texres__v3 up = texres__m4_vector(world, texres__v3_make((float)cam->mUp.x, (float)cam->mUp.y, (float)cam->mUp.z));
    if (!(texres__v3_length(dir) > 0))
        dir = texres__v3_make(0, 0, -1);
    if (!(texres__v3_length(up) > 0))
        up = texres__v3_make(0, 1, 0);
    up = texres__v3_normalize(up);
    texres__v3 target = texres__v3_add(p, texres__v3_scale(texres__v3_normalize(dir), texres__far_reach(p)));
    /* assimp documents mHorizontalFOV as a half angle, but its importers
     * (FBX, Collada, glTF 2) store the full angle; take it as full. (assimp
     * 5.2's glTF 2 importer also stores yfov * aspect rather than the true
     * horizontal angle and repeats the node's translation in mPosition;
     * texres reads glTF itself, so that path does not go through here.) */
    float hfov = cam->mHorizontalFOV;
    float yfov = hfov;
    if (cam->mAspect > 0)
        yfov = 2.0f * atanf(tanf(hfov * 0.5f) / cam->mAspect);
    texres_camera_desc d = {
        .name = ai_str(&cam->mName),
        .position = {p.x, p.y, p.z},
        .target = {target.x, target.y, target.z},
        .up = {up.x, up.y, up.z},
        .yfov = isfinite(yfov) && yfov > 0 ? yfov : 0,
    };
    texres_result r = texres_scene_add_camera(L->scene, &d, NULL);
    return r == TEXRES_OK ? r : wrap_error(L, r);
}

/* Depth-first over the node tree with an explicit stack, so a deep or
 * hostile file cannot overflow the C stack; depth is capped by the limits.
 * camera_world[i] receives the world transform of the node named like
 * camera i (identity when no node has its name). */
static texres_result walk_nodes(loader *L, float (*camera_world)[16], bool *camera_found)
{
    texres_context *ctx = L->ctx;
    const struct aiScene *ai = L->ai;
    walk_item *stack = NULL;
    size_t top = 0, cap = 0;
    texres_result r = TEXRES_OK;
    if (!ai->mRootNode)
        return TEXRES_OK;
    if (!texres__grow(ctx, (void **)&stack, &cap, 1, sizeof *stack))
        return OOM(L);
    stack[0].node = ai->mRootNode;
    texres__m4_identity(stack[0].parent);
    stack[0].depth = 1;
    top = 1;
    while (top > 0) {
        walk_item it = stack[--top];
        if (it.depth > ctx->limits.max_node_depth) {
            r = texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: node tree deeper than %u", L->path,
                              ctx->limits.max_node_depth);
            goto done;
        }
        float local[16], world[16];
        matrix_from_ai(&it.node->mTransformation, local);
        texres__m4_mul(it.parent, local, world);
        for (unsigned k = 0; k < it.node->mNumMeshes; k++) {
            unsigned mi = it.node->mMeshes[k];
            if (mi >= ai->mNumMeshes) {
                r = texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: node %s names mesh %u of %u", L->path,
                                  ai_str(&it.node->mName), mi, ai->mNumMeshes);
                goto done;
            }
            if (L->mesh_ids[mi] < 0)
                continue;
            char node[96];
            snprintf(node, sizeof node, "node %.64s", ai_str(&it.node->mName));
            r = texres__scene_add_node_instance(L->scene, L->mesh_ids[mi], world, node, NULL);
            if (r != TEXRES_OK) {
                r = wrap_error(L, r);
                goto done;
            }
        }
        for (unsigned c = 0; c < ai->mNumCameras; c++) {
            if (camera_found[c] || !ai->mCameras[c])
                continue;
            const struct aiString *cn = &ai->mCameras[c]->mName;
            if (cn->length == it.node->mName.length && memcmp(cn->data, it.node->mName.data, cn->length) == 0) {
                memcpy(camera_world[c], world, sizeof world);
                camera_found[c] = true;
            }
        }
        if (it.node->mNumChildren == 0 || !it.node->mChildren)
            continue;
        if (!texres__grow(ctx, (void **)&stack, &cap, top + it.node->mNumChildren, sizeof *stack)) {
            r = OOM(L);
            goto done;
        }
        /* Pushed in reverse so children are visited (and instanced) in file order. */
        for (unsigned k = it.node->mNumChildren; k-- > 0;) {
            if (!it.node->mChildren[k])
                continue;
            stack[top].node = it.node->mChildren[k];
            memcpy(stack[top].parent, world, sizeof world);
            stack[top].depth = it.depth + 1;
            top++;
        }
    }
done:
    texres__free(ctx, stack);
    return r;
}

static texres_result convert_scene(loader *L)
{
    texres_context *ctx = L->ctx;
    const struct aiScene *ai = L->ai;
    texres_result r = TEXRES_OK;
    float (*camera_world)[16] = NULL;
    bool *camera_found = NULL;

    uint64_t triangles = 0;
    for (unsigned i = 0; i < ai->mNumMeshes; i++)
        if (is_triangle_mesh(ai->mMeshes[i]))
            triangles += ai->mMeshes[i]->mNumFaces;
    if (triangles > ctx->limits.max_triangles)
        return texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: %llu triangles is over the limit of %llu", L->path,
                             (unsigned long long)triangles, (unsigned long long)ctx->limits.max_triangles);

    L->material_ids = texres__calloc(ctx, (size_t)ai->mNumMaterials + 1, sizeof(int));
    L->mesh_ids = texres__calloc(ctx, (size_t)ai->mNumMeshes + 1, sizeof(int));
    if (!L->material_ids || !L->mesh_ids)
        return OOM(L);
    for (unsigned i = 0; i < ai->mNumMaterials; i++) {
        L->material_ids[i] = -1;
        if (!ai->mMaterials[i])
            continue;
        r = convert_material(L, i, &L->material_ids[i]);
        if (r != TEXRES_OK)
            return r;
    }
    for (unsigned i = 0; i < ai->mNumMeshes; i++) {
        r = convert_mesh(L, i, &L->mesh_ids[i]);
        if (r != TEXRES_OK)
            return r;
    }
    camera_world = texres__calloc(ctx, (size_t)ai->mNumCameras + 1, sizeof *camera_world);
    camera_found = texres__calloc(ctx, (size_t)ai->mNumCameras + 1, sizeof *camera_found);
    if (!camera_world || !camera_found) {
        r = OOM(L);
        goto done;
    }
    r = walk_nodes(L, camera_world, camera_found);
    if (r != TEXRES_OK)
        goto done;
    for (unsigned c = 0; c < ai->mNumCameras; c++) {
        if (!ai->mCameras[c])
            continue;
        if (!camera_found[c])
            texres__m4_identity(camera_world[c]);
        r = add_camera(L, ai->mCameras[c], camera_world[c]);
        if (r != TEXRES_OK)
            goto done;
    }
done:
    texres__free(ctx, camera_world);
    texres__free(ctx, camera_found);
    return r;
}

/* assimp 5.2's MTL reader writes through a NULL material when a statement
 * comes before the first newmtl (found by fuzz_obj: map_Kd, bump, disp,
 * and others after NUL bytes, which assimp skips), so an MTL with anything
 * but blank lines and comments before its first newmtl is refused before
 * assimp reads it. Returns true when the MTL at path (or, missing, assimp's
 * fallback: the OBJ's name with .mtl; path becomes the file read) is safe,
 * or neither opens. */
static bool mtl_safe(char *path, size_t path_size, const char *obj_path, char *bad_line, size_t n)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(path, path_size, "%.*smtl", (int)(strlen(obj_path) - 3), obj_path);
        f = fopen(path, "r");
    }
    if (!f)
        return true;
    bool safe = true;
    int c;
    for (;;) {
        c = fgetc(f);
        while (c == ' ' || c == '\t' || c == '\r')
            c = fgetc(f);
        if (c == EOF)
            break;
        if (c == '\n')
            continue;
        if (c == '#') {
            while ((c = fgetc(f)) != EOF && c != '\n')
                ;
            continue;
        }
        /* the statement: newmtl ends the check, anything else is refused */
        char word[64];
        size_t k = 0;
        while (c != EOF && c != '\n' && k + 1 < sizeof word) {
            word[k++] = c >= 32 && c < 127 ? (char)c : '?';
            c = fgetc(f);
        }
        word[k] = 0;
        if (!strncmp(word, "newmtl", 6))
            break;
        snprintf(bad_line, n, "%s", word);
        safe = false;
        break;
    }
    fclose(f);
    return safe;
}

/* The MTL files an OBJ names (mtllib statements; the rest of the statement
 * is one name, as assimp reads it), each checked by mtl_safe. A NUL byte
 * ends a statement for assimp as a newline does (found by fuzz_obj:
 * "/<NUL>mtllib x" names an MTL), so statements end at both. Read a byte at
 * a time into a bounded name: a line of any length costs no memory. */
static texres_result obj_check(texres_context *ctx, const char *path, const char *dir)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return TEXRES_OK; /* assimp reports it */
    static const char key[] = "mtllib";
    enum { START, KEY, NAME, SKIP } state = START;
    char name[1025], mtl[1200], bad[96];
    size_t at = 0; /* into key, then into name */
    texres_result r = TEXRES_OK;
    for (int c = 0; r == TEXRES_OK && c != EOF;) {
        c = getc_unlocked(f); /* this thread's own FILE */
        bool end = c == EOF || c == '\n' || c == '\0';
        if (state == NAME && (end || c == '\r')) {
            while (at > 0 && (name[at - 1] == ' ' || name[at - 1] == '\t'))
                at--;
            name[at] = 0;
            snprintf(mtl, sizeof mtl, "%s%s", name[0] == '/' ? "" : dir, name);
            if (!mtl_safe(mtl, sizeof mtl, path, bad, sizeof bad)) {
                size_t nd = strlen(dir);
                r = texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: MTL %s: '%s' before the first newmtl", path,
                                  strncmp(mtl, dir, nd) == 0 ? mtl + nd : mtl, bad);
            }
            state = SKIP;
        }
        if (end) {
            state = START;
            at = 0;
            continue;
        }
        switch (state) {
        case START:
            if (c == ' ' || c == '\t')
                break;
            state = c == key[0] ? KEY : SKIP;
            at = 1;
            break;
        case KEY:
            if (at < sizeof key - 1) {
                state = c == key[at] ? KEY : SKIP;
                at++;
            } else {
                state = c == ' ' || c == '\t' ? NAME : SKIP;
                at = 0;
            }
            break;
        case NAME:
            if ((at > 0 || (c != ' ' && c != '\t')) && at < sizeof name - 1)
                name[at++] = (char)c;
            break;
        case SKIP: break;
        }
    }
    fclose(f);
    return r;
}

static bool is_obj(const char *path)
{
    size_t n = strlen(path);
    return n >= 4 && strcasecmp(path + n - 4, ".obj") == 0;
}

texres_result texres__assimp_load(texres_scene *scene, const char *path, const texres_load_options *opts)
{
    texres_context *ctx = scene->ctx;
    if (opts && opts->scene > 1)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: scene %d requested; this format has one scene",
                             path, opts->scene);
    struct stat st;
    if (stat(path, &st) != 0)
        return texres__error(ctx, TEXRES_ERROR_IO, "%s: %s", path, strerror(errno));
    if (!S_ISREG(st.st_mode))
        return texres__error(ctx, TEXRES_ERROR_IO, "%s: not a regular file", path);
    if ((uint64_t)st.st_size > ctx->limits.max_file_bytes)
        return texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: %llu bytes is over the limit of %llu", path,
                             (unsigned long long)st.st_size, (unsigned long long)ctx->limits.max_file_bytes);

    loader L = {.scene = scene, .ctx = ctx, .path = path};
    const char *slash = strrchr(path, '/');
    size_t nd = slash ? (size_t)(slash - path) + 1 : 0;
    L.dir = texres__alloc(ctx, nd + 1);
    if (!L.dir)
        return OOM(&L);
    memcpy(L.dir, path, nd);
    L.dir[nd] = '\0';
    texres_result r = is_obj(path) ? obj_check(ctx, path, L.dir) : TEXRES_OK;
    if (r != TEXRES_OK) {
        texres__free(ctx, L.dir);
        return r;
    }

    /* Points and lines are dropped at import: no texture is seen on them. No
     * aiProcess_FlipUVs, GenUVCoords or PreTransformVertices: UVs stay as
     * authored and instances stay instances. */
    struct aiPropertyStore *props = aiCreatePropertyStore();
    if (props)
        aiSetImportPropertyInteger(props, AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
    const unsigned flags = aiProcess_Triangulate | aiProcess_SortByPType | aiProcess_ValidateDataStructure;
    L.ai = props ? aiImportFileExWithProperties(path, flags, NULL, props) : aiImportFile(path, flags);
    if (props)
        aiReleasePropertyStore(props);
    if (!L.ai) {
        /* assimp keeps one last-error string per process: two contexts
         * failing at the same moment may see each other's message. */
        const char *why = aiGetErrorString();
        r = texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: %s", path, why && *why ? why : "assimp could not read it");
        goto done;
    }
    if (L.ai->mFlags & AI_SCENE_FLAGS_INCOMPLETE) {
        r = texres__error(ctx, TEXRES_ERROR_UNSUPPORTED, "%s: assimp imported an incomplete scene (no meshes)", path);
        goto done;
    }
    r = convert_scene(&L);
done:
    if (L.ai)
        aiReleaseImport(L.ai);
    for (size_t i = 0; i < L.tex_count; i++)
        texres__free(ctx, L.texs[i].path);
    texres__free(ctx, L.texs);
    texres__free(ctx, L.material_ids);
    texres__free(ctx, L.mesh_ids);
    texres__free(ctx, L.dir);
    return r;
}
