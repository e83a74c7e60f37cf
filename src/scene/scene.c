/* The scene model's public C API: creating, filling, reading and releasing a
 * scene. Every add copies its input and validates indices against what the
 * scene holds, so later stages can trust the model (see scene.h). */
#include "scene.h"
#include "../texture/texture.h"

#include <math.h>
#include <string.h>

static const char *const kind_names[TEXRES_KIND_COUNT] = {
    [TEXRES_KIND_BASE_COLOR] = "baseColor",
    [TEXRES_KIND_METALLIC_ROUGHNESS] = "metallicRoughness",
    [TEXRES_KIND_NORMAL] = "normal",
    [TEXRES_KIND_OCCLUSION] = "occlusion",
    [TEXRES_KIND_EMISSIVE] = "emissive",
    [TEXRES_KIND_TRANSMISSION] = "transmission",
    [TEXRES_KIND_THICKNESS] = "thickness",
    [TEXRES_KIND_CLEARCOAT] = "clearcoat",
    [TEXRES_KIND_CLEARCOAT_ROUGHNESS] = "clearcoatRoughness",
    [TEXRES_KIND_CLEARCOAT_NORMAL] = "clearcoatNormal",
    [TEXRES_KIND_SHEEN_COLOR] = "sheenColor",
    [TEXRES_KIND_SHEEN_ROUGHNESS] = "sheenRoughness",
    [TEXRES_KIND_SPECULAR] = "specular",
    [TEXRES_KIND_SPECULAR_COLOR] = "specularColor",
    [TEXRES_KIND_IRIDESCENCE] = "iridescence",
    [TEXRES_KIND_IRIDESCENCE_THICKNESS] = "iridescenceThickness",
    [TEXRES_KIND_ANISOTROPY] = "anisotropy",
    [TEXRES_KIND_DIFFUSE_TRANSMISSION] = "diffuseTransmission",
    [TEXRES_KIND_DIFFUSE_TRANSMISSION_COLOR] = "diffuseTransmissionColor",
};

const char *texres_kind_name(texres_kind kind)
{
    if ((int)kind < 0 || kind >= TEXRES_KIND_COUNT)
        return NULL;
    return kind_names[kind];
}

int texres_kind_from_name(const char *name)
{
    if (!name)
        return -1;
    for (int k = 0; k < TEXRES_KIND_COUNT; k++)
        if (strcmp(kind_names[k], name) == 0)
            return k;
    return -1;
}

texres_result texres_scene_create(texres_context *ctx, texres_scene **out_scene)
{
    if (!ctx || !out_scene)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    texres_scene *s = texres__calloc(ctx, 1, sizeof *s);
    if (!s)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "scene: out of memory");
    s->ctx = ctx;
    *out_scene = s;
    return TEXRES_OK;
}

static bool has_suffix(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    if (m > n)
        return false;
    for (size_t i = 0; i < m; i++) {
        char a = s[n - m + i], b = suffix[i];
        if (a >= 'A' && a <= 'Z')
            a = (char)(a - 'A' + 'a');
        if (a != b)
            return false;
    }
    return true;
}

texres_result texres_scene_load(texres_context *ctx, const char *path, const texres_load_options *opts,
                                texres_scene **out_scene)
{
    if (!ctx || !path || !out_scene)
        return ctx ? texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "texres_scene_load: NULL argument")
                   : TEXRES_ERROR_INVALID_ARGUMENT;
    texres_load_options o = {0};
    if (opts)
        o = *opts;
    texres_scene *s = NULL;
    texres_result r = texres_scene_create(ctx, &s);
    if (r != TEXRES_OK)
        return r;
    r = texres__scene_set_path(s, path);
    if (r == TEXRES_OK) {
        if (has_suffix(path, ".gltf") || has_suffix(path, ".glb"))
            r = texres__gltf_load(s, path, &o);
        else
            r = texres__assimp_load(s, path, &o);
    }
    if (r != TEXRES_OK) {
        texres_scene_release(s);
        return r;
    }
    *out_scene = s;
    return TEXRES_OK;
}

texres_result texres_scene_load_memory(texres_context *ctx, const void *data, size_t size, const char *name,
                                       const texres_resolver *resolver, const texres_load_options *opts,
                                       texres_scene **out_scene)
{
    if (!ctx || (!data && size) || !out_scene)
        return ctx ? texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "texres_scene_load_memory: NULL argument")
                   : TEXRES_ERROR_INVALID_ARGUMENT;
    if (resolver && !resolver->read)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "texres_scene_load_memory: resolver without read");
    texres_load_options o = {0};
    if (opts)
        o = *opts;
    texres_scene *s = NULL;
    texres_result r = texres_scene_create(ctx, &s);
    if (r == TEXRES_OK)
        r = texres__gltf_load_memory(s, name && *name ? name : "memory", data, size, resolver, &o);
    if (r != TEXRES_OK) {
        texres_scene_release(s);
        return r;
    }
    *out_scene = s;
    return TEXRES_OK;
}

void texres_scene_release(texres_scene *s)
{
    if (!s)
        return;
    texres_context *ctx = s->ctx;
    texres__budget_release(ctx, s->geometry_reserved);
    for (size_t i = 0; i < s->texture_count; i++) {
        texres__free(ctx, s->textures[i].name);
        texres__free(ctx, s->textures[i].uri);
        texres__free(ctx, s->textures[i].command);
        texres__texture_free_params(ctx, &s->textures[i]);
        texres__free(ctx, s->textures[i].path);
        texres__free(ctx, s->textures[i].encoded);
        texres__free(ctx, s->textures[i].mask.alpha);
    }
    for (size_t i = 0; i < s->material_count; i++)
        texres__free(ctx, s->materials[i].name);
    for (size_t i = 0; i < s->mesh_count; i++) {
        texres__mesh *m = &s->meshes[i];
        texres__free(ctx, m->name);
        texres__free(ctx, m->positions);
        texres__free(ctx, m->normals);
        for (int k = 0; k < TEXRES_MAX_UV_SETS; k++)
            texres__free(ctx, m->uvs[k]);
        texres__free(ctx, m->indices);
    }
    for (size_t i = 0; i < s->camera_count; i++)
        texres__free(ctx, s->cameras[i].name);
    for (size_t i = 0; i < s->anim_channel_count; i++) {
        texres__free(ctx, s->anim_channels[i].times);
        texres__free(ctx, s->anim_channels[i].values);
    }
    texres__free(ctx, s->anim_channels);
    texres__free(ctx, s->anim_nodes);
    texres__free(ctx, s->textures);
    texres__free(ctx, s->materials);
    texres__free(ctx, s->meshes);
    texres__free(ctx, s->instances);
    texres__free(ctx, s->cameras);
    texres__free(ctx, s->lights);
    texres__free(ctx, s->path);
    texres__free(ctx, s);
}

texres_result texres__scene_set_path(texres_scene *s, const char *path)
{
    texres__free(s->ctx, s->path);
    s->path = texres__strdup(s->ctx, path);
    if (path && !s->path)
        return texres__error(s->ctx, TEXRES_ERROR_OUT_OF_MEMORY, "scene: out of memory");
    return TEXRES_OK;
}

const char *texres_scene_path(const texres_scene *s) { return s ? s->path : NULL; }

#define OOM(s) texres__error((s)->ctx, TEXRES_ERROR_OUT_OF_MEMORY, "scene: out of memory")

texres_result texres__scene_add_texture_indexed(texres_scene *s, const texres_texture_desc *desc, int file_index,
                                                int *out_id)
{
    texres_context *ctx = s->ctx;
    if (!desc)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "texture: NULL description");
    if (desc->width < 0 || desc->height < 0 || (uint32_t)desc->width > ctx->limits.max_image_side ||
        (uint32_t)desc->height > ctx->limits.max_image_side ||
        (uint64_t)desc->width * (uint64_t)desc->height > ctx->limits.max_image_texels)
        return texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: texture size %dx%d is out of range",
                             desc->name ? desc->name : "texture", desc->width, desc->height);
    if (desc->channels < 0 || desc->channels > 4 ||
        !(desc->bytes_per_channel == 0 || desc->bytes_per_channel == 1 || desc->bytes_per_channel == 2 ||
          desc->bytes_per_channel == 4))
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: bad channel layout",
                             desc->name ? desc->name : "texture");
    texres_result cr = texres__texture_check(ctx, desc);
    if (cr != TEXRES_OK)
        return cr;
    if (s->texture_count >= INT32_MAX ||
        !texres__grow(ctx, (void **)&s->textures, &s->texture_cap, s->texture_count + 1, sizeof *s->textures))
        return OOM(s);
    texres__texture *t = &s->textures[s->texture_count];
    memset(t, 0, sizeof *t);
    t->desc = *desc;
    t->name = texres__strdup(ctx, desc->name ? desc->name : desc->uri);
    t->uri = texres__strdup(ctx, desc->uri);
    t->command = texres__strdup(ctx, desc->command);
    if ((desc->name || desc->uri) && !t->name) {
        texres__free(ctx, t->uri);
        texres__free(ctx, t->command);
        return OOM(s);
    }
    t->desc.name = t->name;
    t->desc.uri = t->uri;
    t->desc.command = t->command;
    if (texres__texture_copy_params(ctx, t, desc) != TEXRES_OK) {
        texres__free(ctx, t->name);
        texres__free(ctx, t->uri);
        texres__free(ctx, t->command);
        return OOM(s);
    }
    if (!t->desc.channels)
        t->desc.channels = 4;
    if (!t->desc.bytes_per_channel)
        t->desc.bytes_per_channel = 1;
    t->file_index = file_index;
    if (out_id)
        *out_id = (int)s->texture_count;
    s->texture_count++;
    return TEXRES_OK;
}

texres_result texres__scene_texture_set_source(texres_scene *s, int id, const char *path, const uint8_t *bytes,
                                               size_t size)
{
    texres__texture *t = &s->textures[id];
    char *p = texres__strdup(s->ctx, path);
    uint8_t *b = bytes ? texres__alloc(s->ctx, size ? size : 1) : NULL;
    if ((path && !p) || (bytes && !b)) {
        texres__free(s->ctx, p);
        texres__free(s->ctx, b);
        return OOM(s);
    }
    if (b)
        memcpy(b, bytes, size);
    texres__free(s->ctx, t->path);
    texres__free(s->ctx, t->encoded);
    t->path = p;
    t->encoded = b;
    t->encoded_size = bytes ? size : 0;
    return TEXRES_OK;
}

texres_result texres_scene_add_texture(texres_scene *s, const texres_texture_desc *desc, int *out_id)
{
    if (!s)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    return texres__scene_add_texture_indexed(s, desc, -1, out_id);
}

texres_result texres_scene_add_material(texres_scene *s, const texres_material_desc *desc, int *out_id)
{
    if (!s)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    texres_context *ctx = s->ctx;
    if (!desc || desc->slot_count < 0 || desc->slot_count > TEXRES_MAX_SLOTS)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "material: bad slot count");
    for (int i = 0; i < desc->slot_count; i++) {
        const texres_texture_slot *sl = &desc->slots[i];
        if (sl->texture < -1 || sl->texture >= (int)s->texture_count)
            return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "material %s: slot %d names texture %d of %zu",
                                 desc->name ? desc->name : "", i, sl->texture, s->texture_count);
        if (sl->uv_set < 0 || sl->uv_set >= TEXRES_MAX_UV_SETS)
            return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED, "material %s: slot %d uses TEXCOORD_%d (at most %d sets)",
                                 desc->name ? desc->name : "", i, sl->uv_set, TEXRES_MAX_UV_SETS);
        if ((int)sl->kind < 0 || sl->kind >= TEXRES_KIND_COUNT)
            return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "material: bad kind %d", (int)sl->kind);
        float v[5] = {sl->offset[0], sl->offset[1], sl->rotation, sl->scale[0], sl->scale[1]};
        for (int k = 0; k < 5; k++)
            if (!isfinite(v[k]))
                return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "material: non-finite texture transform");
    }
    if (s->material_count >= INT32_MAX ||
        !texres__grow(ctx, (void **)&s->materials, &s->material_cap, s->material_count + 1, sizeof *s->materials))
        return OOM(s);
    texres__material *m = &s->materials[s->material_count];
    memset(m, 0, sizeof *m);
    m->desc = *desc;
    m->name = texres__strdup(ctx, desc->name);
    if (desc->name && !m->name)
        return OOM(s);
    m->desc.name = m->name;
    if (m->desc.alpha_cutoff == 0)
        m->desc.alpha_cutoff = 0.5f;
    if (m->desc.ior == 0)
        m->desc.ior = 1.5f;
    if (!m->desc.base_color[0] && !m->desc.base_color[1] && !m->desc.base_color[2] && !m->desc.base_color[3])
        m->desc.base_color[0] = m->desc.base_color[1] = m->desc.base_color[2] = m->desc.base_color[3] = 1.0f;
    for (int i = 0; i < desc->slot_count; i++) {
        texres_texture_slot *sl = &m->desc.slots[i];
        if (sl->scale[0] == 0 && sl->scale[1] == 0)
            sl->scale[0] = sl->scale[1] = 1.0f;
        /* KHR_texture_transform: M = R * S with the column-major rotation
         * mat3(cos, sin, 0, -sin, cos, 0, ...): u' = c*sx*u - s*sy*v,
         * v' = s*sx*u + c*sy*v. Only the linear part matters for density. */
        float c = cosf(sl->rotation), sn = sinf(sl->rotation);
        m->slot_linear[i][0] = c * sl->scale[0];
        m->slot_linear[i][1] = -sn * sl->scale[1];
        m->slot_linear[i][2] = sn * sl->scale[0];
        m->slot_linear[i][3] = c * sl->scale[1];
        if (sl->texture >= 0)
            m->uv_set_mask |= 1u << sl->uv_set;
    }
    if (out_id)
        *out_id = (int)s->material_count;
    s->material_count++;
    return TEXRES_OK;
}

/* count elements of size bytes plus one zeroed past the end (Embree's
 * 16-byte vertex loads read it); the count is left to the caller. */
static void *alloc_padded(texres_context *ctx, size_t count, size_t size)
{
    size_t total;
    if (!texres__mul_ok(count + 1, size, &total))
        return NULL;
    uint8_t *p = texres__alloc(ctx, total);
    if (p)
        memset(p + count * size, 0, size);
    return p;
}

static texres_result add_mesh(texres_scene *s, const texres_mesh_desc *desc, bool adopt, int *out_id);

texres_result texres_scene_add_mesh(texres_scene *s, const texres_mesh_desc *desc, int *out_id)
{
    return add_mesh(s, desc, false, out_id);
}

texres_result texres__scene_add_mesh_adopt(texres_scene *s, const texres_mesh_desc *desc, int *out_id)
{
    return add_mesh(s, desc, true, out_id);
}

static texres_result add_mesh(texres_scene *s, const texres_mesh_desc *desc, bool adopt, int *out_id)
{
    if (!s)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    texres_context *ctx = s->ctx;
    const char *nm = desc && desc->name ? desc->name : "mesh";
    if (!desc || !desc->positions || !desc->indices || desc->index_count % 3 != 0)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: needs positions and a multiple of 3 indices", nm);
    if (desc->material < -1 || desc->material >= (int)s->material_count)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: material %d of %zu", nm, desc->material,
                             s->material_count);
    if (desc->index_count / 3 > ctx->limits.max_triangles)
        return texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: %u triangles is over the limit", nm, desc->index_count / 3);
    for (uint32_t i = 0; i < desc->index_count; i++)
        if (desc->indices[i] >= desc->vertex_count)
            return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: index %u = %u is past the %u vertices", nm, i,
                                 desc->indices[i], desc->vertex_count);
    for (size_t i = 0; i < (size_t)desc->vertex_count * 3; i++)
        if (!isfinite(desc->positions[i]))
            return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: non-finite vertex position", nm);
    /* the memory budget: the arrays the scene keeps, reserved until it is released */
    uint64_t nvu = desc->vertex_count + 1ull, geometry = ((uint64_t)desc->index_count + 3) * 4 + nvu * 12;
    if (desc->normals)
        geometry += nvu * 12;
    for (int k = 0; k < TEXRES_MAX_UV_SETS; k++)
        if (desc->uvs[k])
            geometry += nvu * 8;
    texres_result rb = texres__budget_reserve(ctx, geometry, s->path ? s->path : "scene",
                                              "%s (%u vertices, %u triangles)", nm, desc->vertex_count,
                                              desc->index_count / 3);
    if (rb != TEXRES_OK)
        return rb;
    if (s->mesh_count >= INT32_MAX ||
        !texres__grow(ctx, (void **)&s->meshes, &s->mesh_cap, s->mesh_count + 1, sizeof *s->meshes)) {
        texres__budget_release(ctx, geometry);
        return OOM(s);
    }
    s->geometry_reserved += geometry;
    texres__mesh *m = &s->meshes[s->mesh_count];
    memset(m, 0, sizeof *m);
    size_t nv = desc->vertex_count;
    m->name = texres__strdup(ctx, desc->name);
    if (adopt) {
        /* the loader's arrays, padded as Embree needs: taken, not copied */
        if (desc->name && !m->name) {
            memset(m, 0, sizeof *m);
            return OOM(s);
        }
        m->positions = (float *)desc->positions;
        m->indices = (uint32_t *)desc->indices;
        m->normals = (float *)desc->normals;
        for (int k = 0; k < TEXRES_MAX_UV_SETS; k++)
            m->uvs[k] = (float *)desc->uvs[k];
        goto filled;
    }
    /* filled by the copies below; only the padding element is zeroed here */
    m->positions = alloc_padded(ctx, nv * 3, sizeof(float));
    m->indices = alloc_padded(ctx, (size_t)desc->index_count, sizeof(uint32_t));
    bool ok = m->positions && m->indices && (!desc->name || m->name);
    if (ok && desc->normals) {
        m->normals = alloc_padded(ctx, nv * 3, sizeof(float));
        ok = m->normals != NULL;
    }
    for (int k = 0; ok && k < TEXRES_MAX_UV_SETS; k++)
        if (desc->uvs[k]) {
            m->uvs[k] = alloc_padded(ctx, nv * 2, sizeof(float));
            ok = m->uvs[k] != NULL;
        }
    if (!ok) {
        texres__free(ctx, m->name);
        texres__free(ctx, m->positions);
        texres__free(ctx, m->indices);
        texres__free(ctx, m->normals);
        for (int k = 0; k < TEXRES_MAX_UV_SETS; k++)
            texres__free(ctx, m->uvs[k]);
        memset(m, 0, sizeof *m);
        return OOM(s);
    }
    memcpy(m->positions, desc->positions, nv * 3 * sizeof(float));
    memcpy(m->indices, desc->indices, (size_t)desc->index_count * sizeof(uint32_t));
    if (desc->normals)
        memcpy(m->normals, desc->normals, nv * 3 * sizeof(float));
    for (int k = 0; k < TEXRES_MAX_UV_SETS; k++)
        if (desc->uvs[k])
            memcpy(m->uvs[k], desc->uvs[k], nv * 2 * sizeof(float));
filled:
    m->vertex_count = desc->vertex_count;
    m->triangle_count = desc->index_count / 3;
    for (size_t v = 0; v < nv; v++)
        for (int k = 0; k < 3; k++) {
            float x = m->positions[v * 3 + k];
            if (!v || x < m->bounds_min[k])
                m->bounds_min[k] = x;
            if (!v || x > m->bounds_max[k])
                m->bounds_max[k] = x;
        }
    m->material = desc->material;
    if (out_id)
        *out_id = (int)s->mesh_count;
    s->mesh_count++;
    return TEXRES_OK;
}

const char *texres__transform_problem(const float m[16], const float lo[3], const float hi[3])
{
    static const char *const out_of_range = "transform places the mesh out of range (more than 1e10 from the origin)";
    for (int i = 0; i < 16; i++)
        if (!isfinite(m[i]))
            return "transform is not finite";
    double a[3][3], cof[3][3], len[3];
    double det = texres__m4_cofactors(m, a, cof);
    for (int c = 0; c < 3; c++)
        len[c] = sqrt(a[0][c] * a[0][c] + a[1][c] * a[1][c] + a[2][c] * a[2][c]);
    for (int c = 0; c < 3; c++)
        if (!(len[c] * TEXRES__SHRINK_MAX >= 1))
            return "transform has a zero or vanishing scale";
    /* relative to the column lengths, so a uniformly small (or large) but
     * well-shaped transform is not called singular */
    if (!(fabs(det) > 1e-6 * len[0] * len[1] * len[2]))
        return "transform is singular";
    /* the inverse is cof^T / det; its Frobenius norm bounds how much any
     * direction shrinks */
    double inv2 = 0;
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            inv2 += cof[r][c] * cof[r][c];
    if (!(sqrt(inv2) / fabs(det) <= TEXRES__SHRINK_MAX))
        return "transform has a vanishing scale";
    for (int k = 0; k < 3; k++)
        if (!(fabs(m[12 + k]) <= TEXRES__WORLD_MAX))
            return out_of_range;
    for (int c = 0; lo && hi && c < 8; c++) {
        double p[3] = {c & 1 ? hi[0] : lo[0], c & 2 ? hi[1] : lo[1], c & 4 ? hi[2] : lo[2]};
        for (int r = 0; r < 3; r++) {
            double w = a[r][0] * p[0] + a[r][1] * p[1] + a[r][2] * p[2] + m[12 + r];
            if (!(fabs(w) <= TEXRES__WORLD_MAX))
                return out_of_range;
        }
    }
    return NULL;
}

/* node NULL: through the API, where a bad transform is an error */
static texres_result add_instance(texres_scene *s, int mesh, const float transform[16], const char *node, int *out_id)
{
    if (out_id)
        *out_id = -1;
    if (mesh < 0 || mesh >= (int)s->mesh_count)
        return texres__error(s->ctx, TEXRES_ERROR_INVALID_ARGUMENT, "instance: mesh %d of %zu", mesh, s->mesh_count);
    float identity[16];
    texres__m4_identity(identity);
    const texres__mesh *m = &s->meshes[mesh];
    bool box = m->vertex_count > 0;
    const char *why = texres__transform_problem(transform ? transform : identity, box ? m->bounds_min : NULL,
                                                box ? m->bounds_max : NULL);
    if (why && node) {
        texres__log(s->ctx, TEXRES_LOG_WARNING, "%s: %s: %s; skipped", s->path ? s->path : "scene", node, why);
        return TEXRES_OK;
    }
    if (why)
        return texres__error(s->ctx, TEXRES_ERROR_INVALID_DATA, "instance: %s", why);
    if (s->instance_count >= INT32_MAX ||
        !texres__grow(s->ctx, (void **)&s->instances, &s->instance_cap, s->instance_count + 1, sizeof *s->instances))
        return OOM(s);
    texres__instance *in = &s->instances[s->instance_count];
    in->mesh = mesh;
    in->node = -1;
    memcpy(in->transform, transform ? transform : identity, sizeof in->transform);
    if (out_id)
        *out_id = (int)s->instance_count;
    s->instance_count++;
    return TEXRES_OK;
}

texres_result texres_scene_add_instance(texres_scene *s, int mesh, const float transform[16], int *out_id)
{
    if (!s)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    return add_instance(s, mesh, transform, NULL, out_id);
}

texres_result texres__scene_add_node_instance(texres_scene *s, int mesh, const float transform[16], const char *node,
                                              int *out_id)
{
    return add_instance(s, mesh, transform, node ? node : "node", out_id);
}

/* |v[k]| <= TEXRES__WORLD_MAX for each coordinate */
static bool in_world(const float v[3])
{
    for (int k = 0; k < 3; k++)
        if (!(fabsf(v[k]) <= (float)TEXRES__WORLD_MAX))
            return false;
    return true;
}

const char *texres__camera_problem(const texres_camera_desc *d)
{
    const float *v[3] = {d->position, d->target, d->up};
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            if (!isfinite(v[i][k]))
                return "non-finite vector";
    if (!in_world(d->position) || !in_world(d->target))
        return "position or target is out of range (more than 1e10 from the origin)";
    if (d->xmag != 0 || d->ymag != 0) {
        if (!(d->ymag > 0 && d->ymag <= 1e10f) || !(d->xmag >= 0 && d->xmag <= 1e10f))
            return "orthographic xmag/ymag must be in (0, 1e10] (xmag 0: from the aspect)";
    }
    /* The view direction is target - position in float: it must be well
     * above the rounding of either point, or the view is noise. */
    double dd = 0, mag = 0;
    for (int k = 0; k < 3; k++) {
        double e = (double)d->target[k] - d->position[k];
        dd += e * e;
        mag = fmax(mag, fmax(fabs(d->position[k]), fabs(d->target[k])));
    }
    if (dd == 0 || !(sqrt(dd) > 1e-5 * mag))
        return "target is too close to its position";
    return NULL;
}

texres_result texres_scene_add_camera(texres_scene *s, const texres_camera_desc *desc, int *out_id)
{
    if (!s)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    if (!desc)
        return texres__error(s->ctx, TEXRES_ERROR_INVALID_ARGUMENT, "camera: NULL description");
    texres_camera_desc d = *desc;
    if (d.yfov == 0)
        d.yfov = TEXRES__DEFAULT_YFOV;
    if (d.up[0] == 0 && d.up[1] == 0 && d.up[2] == 0)
        d.up[1] = 1;
    const char *why = texres__camera_problem(&d);
    if (why)
        return texres__error(s->ctx, TEXRES_ERROR_INVALID_DATA, "camera: %s", why);
    if (!(d.yfov > 1e-4f && d.yfov < 3.1f))
        return texres__error(s->ctx, TEXRES_ERROR_INVALID_DATA, "camera: yfov %g is out of range", (double)d.yfov);
    if (s->camera_count >= INT32_MAX ||
        !texres__grow(s->ctx, (void **)&s->cameras, &s->camera_cap, s->camera_count + 1, sizeof *s->cameras))
        return OOM(s);
    texres__camera *c = &s->cameras[s->camera_count];
    c->desc = d;
    c->name = texres__strdup(s->ctx, desc->name);
    if (desc->name && !c->name)
        return OOM(s);
    c->desc.name = c->name;
    c->node = -1;
    if (out_id)
        *out_id = (int)s->camera_count;
    s->camera_count++;
    return TEXRES_OK;
}

bool texres__scene_bounds(const texres_scene *s, float out_min[3], float out_max[3])
{
    bool any = false;
    for (size_t i = 0; i < s->instance_count; i++) {
        const texres__instance *in = &s->instances[i];
        const texres__mesh *m = &s->meshes[in->mesh];
        if (!m->vertex_count)
            continue;
        for (int c = 0; c < 8; c++) {
            texres__v3 corner = texres__v3_make(c & 1 ? m->bounds_max[0] : m->bounds_min[0],
                                                c & 2 ? m->bounds_max[1] : m->bounds_min[1],
                                                c & 4 ? m->bounds_max[2] : m->bounds_min[2]);
            texres__v3 p = texres__m4_point(in->transform, corner);
            float q[3] = {p.x, p.y, p.z};
            for (int k = 0; k < 3; k++) {
                if (!any || q[k] < out_min[k])
                    out_min[k] = q[k];
                if (!any || q[k] > out_max[k])
                    out_max[k] = q[k];
            }
            any = true;
        }
    }
    return any;
}

texres_result texres__scene_add_node_light(texres_scene *s, const texres_light_desc *desc, const char *node,
                                           int *out_id)
{
    const char *path = s->path ? s->path : "scene", *nm = node ? node : "node";
    if (out_id)
        *out_id = -1;
    if (desc && desc->type != TEXRES_LIGHT_DIRECTIONAL && !in_world(desc->position)) {
        texres__log(s->ctx, TEXRES_LOG_WARNING, "%s: %s: light position is out of range; skipped", path, nm);
        return TEXRES_OK;
    }
    if (desc && desc->type != TEXRES_LIGHT_POINT) {
        double l = 0;
        for (int k = 0; k < 3; k++)
            l += (double)desc->direction[k] * desc->direction[k];
        if (!(sqrt(l) * TEXRES__SHRINK_MAX >= 1) || !isfinite(l)) {
            texres__log(s->ctx, TEXRES_LOG_WARNING, "%s: %s: light direction has a zero or vanishing scale; skipped",
                        path, nm);
            return TEXRES_OK;
        }
    }
    return texres_scene_add_light(s, desc, out_id);
}

texres_result texres_scene_add_light(texres_scene *s, const texres_light_desc *desc, int *out_id)
{
    if (!s)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    if (!desc)
        return texres__error(s->ctx, TEXRES_ERROR_INVALID_ARGUMENT, "light: NULL description");
    texres_light_desc d = *desc;
    if ((unsigned)d.type > TEXRES_LIGHT_DIRECTIONAL)
        return texres__error(s->ctx, TEXRES_ERROR_INVALID_ARGUMENT, "light: unknown type %d", (int)d.type);
    const float *vals[3] = {d.color, d.position, d.direction};
    for (int k = 0; k < 3; k++)
        for (int c = 0; c < 3; c++)
            if (!isfinite(vals[k][c]))
                return texres__error(s->ctx, TEXRES_ERROR_INVALID_DATA, "light: non-finite vector");
    if (!in_world(d.position))
        return texres__error(s->ctx, TEXRES_ERROR_INVALID_DATA,
                             "light: position is out of range (more than 1e10 from the origin)");
    if (!isfinite(d.intensity) || d.intensity < 0 || !isfinite(d.range) || d.range < 0 || !isfinite(d.inner_cone) ||
        !isfinite(d.outer_cone))
        return texres__error(s->ctx, TEXRES_ERROR_INVALID_DATA, "light: bad intensity, range or cone");
    if (d.color[0] == 0 && d.color[1] == 0 && d.color[2] == 0)
        d.color[0] = d.color[1] = d.color[2] = 1;
    texres__v3 dir = texres__v3_make(d.direction[0], d.direction[1], d.direction[2]);
    dir = texres__v3_length(dir) > 0 ? texres__v3_normalize(dir) : texres__v3_make(0, 0, -1);
    d.direction[0] = dir.x, d.direction[1] = dir.y, d.direction[2] = dir.z;
    if (!(d.outer_cone > 0))
        d.outer_cone = 0.7853982f;
    if (d.inner_cone >= d.outer_cone)
        d.inner_cone = 0;
    if (s->light_count >= INT32_MAX ||
        !texres__grow(s->ctx, (void **)&s->lights, &s->light_cap, s->light_count + 1, sizeof *s->lights))
        return texres__error(s->ctx, TEXRES_ERROR_OUT_OF_MEMORY, "light: out of memory");
    s->lights[s->light_count] = d;
    if (out_id)
        *out_id = (int)s->light_count;
    s->light_count++;
    return TEXRES_OK;
}

bool texres__light_towards(const texres_light_desc *L, texres__v3 p, texres__v3 *wi, float *dist, float *fall)
{
    texres__v3 lpos = texres__v3_make(L->position[0], L->position[1], L->position[2]);
    texres__v3 ldir = texres__v3_make(L->direction[0], L->direction[1], L->direction[2]);
    *dist = INFINITY;
    *fall = 1;
    if (L->type == TEXRES_LIGHT_DIRECTIONAL) {
        *wi = texres__v3_scale(ldir, -1);
        return true;
    }
    texres__v3 to = texres__v3_sub(lpos, p);
    *dist = texres__v3_length(to);
    if (!(*dist > 0))
        return false;
    *wi = texres__v3_scale(to, 1 / *dist);
    *fall = 1 / (*dist * *dist);
    if (L->range > 0) { /* glTF's recommended window */
        float r = *dist / L->range, w = 1 - r * r * r * r;
        *fall *= w > 0 ? w * w : 0;
    }
    if (L->type == TEXRES_LIGHT_SPOT) {
        float cd = -texres__v3_dot(*wi, ldir), ci = cosf(L->inner_cone), co = cosf(L->outer_cone);
        float s = fminf(fmaxf((cd - co) / fmaxf(ci - co, 1e-4f), 0), 1);
        *fall *= s * s;
    }
    return *fall > 0;
}

void texres_scene_get_stats(const texres_scene *s, texres_scene_stats *st)
{
    memset(st, 0, sizeof *st);
    if (!s)
        return;
    st->meshes = (int)s->mesh_count;
    st->instances = (int)s->instance_count;
    st->materials = (int)s->material_count;
    st->textures = (int)s->texture_count;
    st->cameras = (int)s->camera_count;
    for (size_t i = 0; i < s->instance_count; i++)
        st->triangles += s->meshes[s->instances[i].mesh].triangle_count;
    texres__scene_bounds(s, st->bounds_min, st->bounds_max);
}

texres_result texres_scene_get_texture(const texres_scene *s, int id, texres_texture_desc *out)
{
    if (!s || !out || id < 0 || id >= (int)s->texture_count)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    *out = s->textures[id].desc;
    return TEXRES_OK;
}

texres_result texres_scene_get_camera(const texres_scene *s, int id, texres_camera_desc *out)
{
    if (!s || !out || id < 0 || id >= (int)s->camera_count)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    *out = s->cameras[id].desc;
    return TEXRES_OK;
}

texres_result texres_scene_get_instance(const texres_scene *s, int id, int *out_mesh, float out_transform[16])
{
    if (!s || id < 0 || id >= (int)s->instance_count)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    if (out_mesh)
        *out_mesh = s->instances[id].mesh;
    if (out_transform)
        memcpy(out_transform, s->instances[id].transform, 16 * sizeof(float));
    return TEXRES_OK;
}
