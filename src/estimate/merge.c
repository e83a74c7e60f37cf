/* What a report carries for the merge, and the merge: the reduction of an
 * estimate (every integer sum and maximum, per texture and per view) packed
 * into the report with a fingerprint of the scene, its image contents and
 * the options, and texres_estimate_merge, which adds reports up and chooses
 * sizes again. Invariant: every quantity is an integer (or a double kept
 * bit for bit), and addition and maximum are exact and commutative, so the
 * merge of the reports of parts of a shot is the estimate of the whole. */
#include "estimate.h"
#include "../texture/texture.h"

#include <cjson/cJSON.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* 2: the images' fingerprint chains their digests (texres__texture_digest),
 * which the disk cache knows without reading the files; 6: delta lights
 * weigh the demand of normal maps (texres__light_sensitivity); 7: the
 * options carry no_albedo_pass; 8: the light term's gain 4 times what it
 * was at the default sensitivities; 9: the fingerprint has each slot's
 * strength (a normal map's scale, an occlusion map's strength); 10:
 * --mode cap weighs normal maps under delta lights as the error modes do */
#define MERGE_VERSION 10

/* ---- uint64 arrays as text: LEB128 varints of (zero run, value) pairs, in base64 */

typedef struct bytes {
    texres_context *ctx;
    uint8_t *data;
    size_t count, cap;
    bool failed;
} bytes;

static void put_varint(bytes *b, uint64_t v)
{
    if (b->failed || !texres__grow(b->ctx, (void **)&b->data, &b->cap, b->count + 10, 1)) {
        b->failed = true;
        return;
    }
    do {
        uint8_t c = v & 0x7f;
        v >>= 7;
        b->data[b->count++] = c | (v ? 0x80 : 0);
    } while (v);
}

static const char b64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/* n values as text (owned, texres__free), NULL when out of memory. */
static char *encode_u64(texres_context *ctx, const uint64_t *v, size_t n)
{
    bytes b = {.ctx = ctx};
    uint64_t zeros = 0;
    for (size_t i = 0; i < n; i++) {
        if (!v[i]) {
            zeros++;
            continue;
        }
        put_varint(&b, zeros);
        put_varint(&b, v[i]);
        zeros = 0;
    }
    if (zeros) {
        put_varint(&b, zeros);
        put_varint(&b, 0); /* only ever last */
    }
    char *out = b.failed ? NULL : texres__alloc(ctx, (b.count + 2) / 3 * 4 + 1);
    if (out) {
        size_t o = 0;
        for (size_t i = 0; i < b.count; i += 3) {
            uint32_t x = (uint32_t)b.data[i] << 16 | (i + 1 < b.count ? (uint32_t)b.data[i + 1] << 8 : 0) |
                         (i + 2 < b.count ? b.data[i + 2] : 0);
            out[o++] = b64[x >> 18 & 63];
            out[o++] = b64[x >> 12 & 63];
            out[o++] = i + 1 < b.count ? b64[x >> 6 & 63] : '=';
            out[o++] = i + 2 < b.count ? b64[x & 63] : '=';
        }
        out[o] = 0;
    }
    texres__free(ctx, b.data);
    return out;
}

static int b64_value(char c)
{
    unsigned char u = (unsigned char)c;
    if (u >= 'A' && u <= 'Z')
        return u - 'A';
    if (u >= 'a' && u <= 'z')
        return u - 'a' + 26;
    if (u >= '0' && u <= '9')
        return u - '0' + 52;
    return u == '+' ? 62 : u == '/' ? 63 : -1;
}

/* Where decoded values go: consecutive spans of the stream, each added
 * into its array (zeros skipped, so sums build without a copy). */
typedef struct span {
    uint64_t *p;
    size_t n;
} span;

/* Adds the values of text, exactly sum(n) of them, into the spans in order;
 * false on anything else (then the spans may hold a part). */
static bool decode_add(const char *text, const span *spans, int nspans)
{
    size_t total = 0;
    for (int i = 0; i < nspans; i++)
        total += spans[i].n;
    size_t at = 0, len = strlen(text);
    int si = 0;
    size_t base = 0; /* the stream position where span si starts */
    if (len % 4)
        return false;
    uint64_t cur = 0;
    int shift = 0, field = 0; /* field 0: a zero run, 1: a value */
    bool ended = false;
    for (size_t i = 0; i < len; i += 4) {
        int q[4], nb = 3;
        for (int k = 0; k < 4; k++)
            if ((q[k] = text[i + k] == '=' ? 0 : b64_value(text[i + k])) < 0)
                return false;
        if (text[i + 3] == '=')
            nb = text[i + 2] == '=' ? 1 : 2;
        if (nb < 3 && i + 4 != len)
            return false;
        uint32_t x = (uint32_t)q[0] << 18 | (uint32_t)q[1] << 12 | (uint32_t)q[2] << 6 | (uint32_t)q[3];
        for (int k = 0; k < nb; k++) {
            uint8_t c = (uint8_t)(x >> (16 - 8 * k));
            if (ended || shift > 63)
                return false;
            cur |= (uint64_t)(c & 0x7f) << shift;
            shift += 7;
            if (c & 0x80)
                continue;
            if (field == 0) {
                if (cur > total - at)
                    return false;
                at += (size_t)cur;
            } else if (cur) {
                if (at >= total)
                    return false;
                while (at >= base + spans[si].n) {
                    base += spans[si].n;
                    si++;
                }
                spans[si].p[at - base] += cur;
                at++;
            } else {
                ended = true;
            }
            field ^= 1;
            cur = 0;
            shift = 0;
        }
    }
    return shift == 0 && field == 0 && at == total;
}

static bool decode_u64(const char *text, uint64_t *out, size_t n)
{
    memset(out, 0, n * sizeof *out);
    span sp = {out, n};
    return decode_add(text, &sp, 1);
}

static uint64_t bits(double d)
{
    uint64_t u;
    memcpy(&u, &d, sizeof u);
    return u;
}

static double from_bits(uint64_t u)
{
    double d;
    memcpy(&d, &u, sizeof d);
    return d;
}

/* ---- fingerprint */

static uint64_t hash_f(const float *f, size_t n, uint64_t h) { return f ? texres__hash64(f, n * sizeof *f, h) : h ^ 1; }
static uint64_t hash_i(int64_t v, uint64_t h) { return texres__hash64(&v, sizeof v, h); }
static uint64_t hash_s(const char *s, uint64_t h) { return s ? texres__hash64(s, strlen(s), h) : h ^ 2; }

/* The scene as the estimate sees it: geometry, placements, materials. */
static uint64_t scene_hash(const texres_scene *s)
{
    uint64_t h = hash_i((int64_t)s->mesh_count, 0x5ce2e);
    for (size_t i = 0; i < s->mesh_count; i++) {
        const texres__mesh *m = &s->meshes[i];
        h = hash_i(m->vertex_count, h);
        h = hash_i(m->material, h);
        h = hash_f(m->positions, 3 * (size_t)m->vertex_count, h);
        for (int k = 0; k < TEXRES_MAX_UV_SETS; k++)
            h = hash_f(m->uvs[k], 2 * (size_t)m->vertex_count, h);
        h = texres__hash64(m->indices, 3 * (size_t)m->triangle_count * sizeof *m->indices, h);
    }
    h = hash_i((int64_t)s->instance_count, h);
    for (size_t i = 0; i < s->instance_count; i++) {
        h = hash_i(s->instances[i].mesh, h);
        h = hash_f(s->instances[i].transform, 16, h);
    }
    h = hash_i((int64_t)s->material_count, h);
    for (size_t i = 0; i < s->material_count; i++) {
        const texres_material_desc *d = &s->materials[i].desc;
        h = hash_i(d->alpha_mode, h);
        h = hash_i(d->double_sided, h);
        h = hash_i(d->slot_count, h);
        float f[] = {d->alpha_cutoff, d->base_color[0], d->base_color[1], d->base_color[2], d->base_color[3],
                     d->metallic, d->roughness, d->transmission, d->ior, d->thickness};
        h = hash_f(f, sizeof f / sizeof f[0], h);
        for (int k = 0; k < d->slot_count; k++) {
            const texres_texture_slot *sl = &d->slots[k];
            float g[] = {sl->offset[0], sl->offset[1], sl->rotation,
                         sl->scale[0],  sl->scale[1],  texres_slot_strength(sl)};
            h = hash_i(sl->texture, h);
            h = hash_i(sl->kind, h);
            h = hash_i(sl->uv_set, h);
            h = hash_f(g, 6, h);
        }
    }
    return h;
}

/* The textures' contents: image bytes' digests (as the disk cache keys
 * them; from its index, without reading the files, when dir is a cache
 * folder), generators with their parameters, commands; sizes. */
static texres_result images_hash(texres_context *ctx, const texres_scene *s, const char *dir, uint64_t *out)
{
    uint64_t h = hash_i((int64_t)s->texture_count, 0x1a6e5);
    for (size_t i = 0; i < s->texture_count; i++) {
        const texres__texture *t = &s->textures[i];
        int64_t meta[] = {t->desc.source, t->desc.width, t->desc.height, t->desc.channels, t->desc.bytes_per_channel};
        h = texres__hash64(meta, sizeof meta, h);
        if (t->desc.source == TEXRES_SOURCE_IMAGE) {
            const uint8_t *data;
            size_t size;
            uint8_t *owned = NULL;
            uint64_t digest;
            if (texres__texture_digest(ctx, t, dir, &digest, &data, &size, &owned) == TEXRES_OK) {
                h = texres__hash64(&digest, sizeof digest, h);
                texres__free(ctx, owned);
            } else {
                h = hash_s("unreadable", h); /* the same on every machine that cannot read it either */
            }
        } else {
            h = hash_s(t->generator, h);
            h = hash_s(t->command, h);
            for (int k = 0; k < t->desc.param_count; k++) {
                h = hash_s(t->desc.params[k].key, h);
                h = hash_s(t->desc.params[k].value, h);
            }
        }
    }
    *out = h;
    return TEXRES_OK;
}

/* The resolved options that shape the reduction and the sizes, exactly. */
static cJSON *options_json(const texres_estimate_options *o)
{
    cJSON *j = cJSON_CreateObject();
    if (!j)
        return NULL;
    cJSON_AddNumberToObject(j, "prepass_scale", o->prepass_scale);
    cJSON_AddNumberToObject(j, "method", o->method);
    cJSON_AddNumberToObject(j, "filter", o->filter);
    cJSON_AddNumberToObject(j, "texel_scale", o->texel_scale);
    cJSON_AddNumberToObject(j, "min_size", o->min_size);
    cJSON_AddNumberToObject(j, "max_size", o->max_size);
    cJSON_AddNumberToObject(j, "round", o->round);
    cJSON_AddNumberToObject(j, "percentile", o->percentile);
    cJSON_AddNumberToObject(j, "unseen", o->unseen);
    cJSON_AddNumberToObject(j, "max_layers", o->max_layers);
    cJSON_AddNumberToObject(j, "tile_size", o->tile_size);
    cJSON_AddNumberToObject(j, "specular_depth", o->specular_depth);
    cJSON_AddNumberToObject(j, "mirror_roughness", o->mirror_roughness);
    cJSON_AddNumberToObject(j, "glossy_roughness", o->glossy_roughness);
    cJSON_AddNumberToObject(j, "size_mode", o->size_mode);
    cJSON_AddNumberToObject(j, "target_mse", o->target_mse);
    char budget[32];
    snprintf(budget, sizeof budget, "%" PRIu64, o->budget_bytes);
    cJSON_AddStringToObject(j, "budget_bytes", budget);
    cJSON_AddNumberToObject(j, "cap", o->cap);
    cJSON_AddNumberToObject(j, "unseen_size", o->unseen_size);
    cJSON_AddNumberToObject(j, "renderer", o->renderer);
    cJSON_AddNumberToObject(j, "size_steps", o->size_steps);
    cJSON_AddNumberToObject(j, "no_albedo_pass", o->no_albedo_pass);
    double b[TEXRES_KIND_COUNT], sn[TEXRES_KIND_COUNT];
    for (int k = 0; k < TEXRES_KIND_COUNT; k++) {
        b[k] = o->bias[k];
        sn[k] = o->sensitivity[k];
    }
    cJSON_AddItemToObject(j, "bias", cJSON_CreateDoubleArray(b, TEXRES_KIND_COUNT));
    cJSON_AddItemToObject(j, "sensitivity", cJSON_CreateDoubleArray(sn, TEXRES_KIND_COUNT));
    return j;
}

static bool num(const cJSON *o, const char *key, double *out)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!cJSON_IsNumber(v) || !isfinite(v->valuedouble))
        return false;
    *out = v->valuedouble;
    return true;
}

static bool num_int(const cJSON *o, const char *key, int lo, int hi, int *out)
{
    double d;
    if (!num(o, key, &d) || d != floor(d) || d < lo || d > hi)
        return false;
    *out = (int)d;
    return true;
}

static bool options_parse(const cJSON *j, texres_estimate_options *o)
{
    memset(o, 0, sizeof *o);
    double d;
    int e;
#define F(key, field)                                                                                                  \
    if (!num(j, key, &d))                                                                                              \
        return false;                                                                                                  \
    o->field = (float)d;
#define I(key, field, lo, hi)                                                                                          \
    if (!num_int(j, key, lo, hi, &e))                                                                                  \
        return false;                                                                                                  \
    o->field = e;
    F("prepass_scale", prepass_scale);
    I("method", method, 0, 8);
    I("filter", filter, 0, 8);
    F("texel_scale", texel_scale);
    I("min_size", min_size, 1, 65536);
    I("max_size", max_size, 1, 65536);
    I("round", round, 0, 8);
    F("percentile", percentile);
    I("unseen", unseen, 0, 8);
    I("max_layers", max_layers, 1, 64);
    I("tile_size", tile_size, 4, 32);
    I("specular_depth", specular_depth, -1, 64);
    F("mirror_roughness", mirror_roughness);
    F("glossy_roughness", glossy_roughness);
    I("size_mode", size_mode, 0, 8);
    I("cap", cap, 1, 65536);
    I("unseen_size", unseen_size, 1, 65536);
    I("renderer", renderer, 0, 8);
    I("size_steps", size_steps, 1, 2);
    I("no_albedo_pass", no_albedo_pass, 0, 1);
#undef F
#undef I
    if (!num(j, "target_mse", &o->target_mse))
        return false;
    const cJSON *bud = cJSON_GetObjectItemCaseSensitive(j, "budget_bytes");
    char *end;
    if (!cJSON_IsString(bud) || !bud->valuestring[0])
        return false;
    o->budget_bytes = strtoull(bud->valuestring, &end, 10);
    if (*end)
        return false;
    const cJSON *b = cJSON_GetObjectItemCaseSensitive(j, "bias"), *sn = cJSON_GetObjectItemCaseSensitive(j, "sensitivity");
    if (cJSON_GetArraySize(b) != TEXRES_KIND_COUNT || cJSON_GetArraySize(sn) != TEXRES_KIND_COUNT)
        return false;
    for (int k = 0; k < TEXRES_KIND_COUNT; k++) {
        const cJSON *x = cJSON_GetArrayItem(b, k), *y = cJSON_GetArrayItem(sn, k);
        if (!cJSON_IsNumber(x) || !cJSON_IsNumber(y))
            return false;
        o->bias[k] = (float)x->valuedouble;
        o->sensitivity[k] = (float)y->valuedouble;
    }
    o->bias_set = o->sensitivity_set = (1u << TEXRES_KIND_COUNT) - 1;
    return true;
}

static uint64_t options_hash(const texres_estimate_options *o)
{
    cJSON *j = options_json(o);
    char *text = j ? cJSON_PrintUnformatted(j) : NULL;
    uint64_t h = text ? texres__hash64(text, strlen(text), 0x0971) : 0;
    cJSON_free(text);
    cJSON_Delete(j);
    return h;
}

static void hex(uint64_t v, char out[17]) { snprintf(out, 17, "%016" PRIx64, v); }

/* ---- the report's "merge" section */

static size_t texture_words(const texres_estimate *est, size_t t)
{
    return 6 + (est->opts.percentile < 100 ? 2 * (size_t)TEXRES__HIST_BINS : 0) +
           (est->plans[t].active ? texres__bandw_count(&est->plans[t]) : 0);
}

static size_t view_words(const texres_estimate *est)
{
    size_t n = 0;
    for (size_t t = 0; t < est->scene->texture_count; t++)
        n += 4 + (est->plans[t].active ? 4 * (size_t)est->plans[t].bands : 0);
    return n;
}

static cJSON *add_encoded(texres_context *ctx, cJSON *obj, const char *key, const uint64_t *v, size_t n)
{
    char *text = encode_u64(ctx, v, n);
    cJSON *item = text ? cJSON_AddStringToObject(obj, key, text) : NULL;
    texres__free(ctx, text);
    return item;
}

static cJSON *floats3(const float *f)
{
    double d[3] = {f[0], f[1], f[2]};
    return cJSON_CreateDoubleArray(d, 3);
}

bool texres__report_add_merge(const texres_estimate *est, cJSON *root)
{
    texres_context *ctx = est->ctx;
    const texres_scene *scene = est->scene;
    size_t nt = scene->texture_count;
    if (!est->acc || !est->plans)
        return true; /* nothing to carry */
    cJSON *m = cJSON_AddObjectToObject(root, "merge");
    if (!m)
        return false;
    cJSON_AddNumberToObject(m, "version", MERGE_VERSION);
    uint64_t ih = 0;
    images_hash(ctx, scene, est->cache, &ih);
    char h[17];
    cJSON *fp = cJSON_AddObjectToObject(m, "fingerprint");
    hex(scene_hash(scene), h);
    cJSON_AddStringToObject(fp, "scene", h);
    hex(ih, h);
    cJSON_AddStringToObject(fp, "images", h);
    hex(options_hash(&est->opts), h);
    cJSON_AddStringToObject(fp, "options", h);
    cJSON_AddItemToObject(m, "options", options_json(&est->opts));
    cJSON_AddNumberToObject(m, "pixels", est->pixels);
    cJSON_AddNumberToObject(m, "textures", (double)nt);
    const texres_estimate_stats *st = &est->stats;
    uint64_t rays[4] = {st->primary_rays, st->rays, st->hits, st->specular_rays};
    if (!add_encoded(ctx, m, "rays", rays, 4))
        return false;
    size_t words = 0;
    for (size_t t = 0; t < nt; t++)
        words = texture_words(est, t) > words ? texture_words(est, t) : words;
    size_t vw = view_words(est);
    uint64_t *buf = texres__calloc(ctx, (words > vw ? words : vw) + 1, sizeof *buf);
    if (!buf)
        return false;
    bool ok = true;
    cJSON *texs = cJSON_AddArrayToObject(m, "data");
    for (size_t t = 0; t < nt && ok; t++) {
        const texres__accum *a = &est->acc[t];
        size_t n = 0;
        buf[n++] = a->samples;
        buf[n++] = a->specular_samples;
        buf[n++] = a->dense_samples;
        buf[n++] = a->weight;
        buf[n++] = bits(a->max[0]);
        buf[n++] = bits(a->max[1]);
        if (est->opts.percentile < 100) {
            memcpy(buf + n, a->hist, 2 * TEXRES__HIST_BINS * sizeof *buf);
            n += 2 * TEXRES__HIST_BINS;
        }
        if (est->plans[t].active) {
            if (a->bandw)
                memcpy(buf + n, a->bandw, texres__bandw_count(&est->plans[t]) * sizeof *buf);
            else /* no sample saw it */
                memset(buf + n, 0, texres__bandw_count(&est->plans[t]) * sizeof *buf);
            n += texres__bandw_count(&est->plans[t]);
        }
        char *text = encode_u64(ctx, buf, n);
        /* textures of one material often share their demand exactly (same
         * UVs): the index of the first with the same data instead */
        int same = -1;
        const cJSON *prev = texs->child;
        for (int k = 0; text && prev; k++, prev = prev->next)
            if (cJSON_IsString(prev) && !strcmp(prev->valuestring, text)) {
                same = k;
                break;
            }
        ok = text && cJSON_AddItemToArray(texs, same >= 0 ? cJSON_CreateNumber(same) : cJSON_CreateString(text));
        texres__free(ctx, text);
    }
    cJSON *views = cJSON_AddArrayToObject(m, "views");
    for (size_t v = 0; v < est->view_count && ok; v++) {
        const texres__view_record *rec = &est->views[v];
        cJSON *j = cJSON_CreateObject();
        cJSON_AddItemToArray(views, j);
        cJSON_AddNumberToObject(j, "camera", rec->camera);
        cJSON_AddItemToObject(j, "eye", floats3(rec->eye));
        cJSON_AddItemToObject(j, "forward", floats3(rec->forward));
        cJSON_AddNumberToObject(j, "yfov", rec->yfov);
        if (rec->timed)
            cJSON_AddNumberToObject(j, "time", rec->time);
        int sz[4] = {rec->render_width, rec->render_height, rec->prepass_width, rec->prepass_height};
        cJSON_AddItemToObject(j, "sizes", cJSON_CreateIntArray(sz, 4));
        size_t n = 0;
        for (size_t t = 0; t < nt; t++) {
            const texres__view_accum *va = &est->vacc[v * nt + t];
            buf[n++] = va->samples;
            buf[n++] = va->dense_samples;
            buf[n++] = bits(va->max[0]);
            buf[n++] = bits(va->max[1]);
            if (est->plans[t].active) {
                memcpy(buf + n, va->bsum, 4 * (size_t)est->plans[t].bands * sizeof *buf);
                n += 4 * (size_t)est->plans[t].bands;
            }
        }
        ok = add_encoded(ctx, j, "data", buf, n) != NULL;
    }
    texres__free(ctx, buf);
    return ok;
}

/* ---- the merge */

typedef struct report {
    const char *path;
    cJSON *root, *merge;
} report;

static texres_result bad_report(texres_context *ctx, const char *path, const char *what)
{
    return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: %s", path, what);
}

static texres_result open_report(texres_context *ctx, const char *path, report *out)
{
    uint8_t *data = NULL;
    size_t size = 0;
    out->path = path;
    out->root = NULL;
    texres_result r = texres__read_file(ctx, path, &data, &size);
    if (r != TEXRES_OK)
        return r;
    out->root = cJSON_ParseWithLength((const char *)data, size);
    texres__free(ctx, data);
    if (!out->root || !cJSON_IsObject(out->root))
        return bad_report(ctx, path, "not a JSON report");
    out->merge = cJSON_GetObjectItemCaseSensitive(out->root, "merge");
    double v;
    if (!cJSON_IsObject(out->merge) || !num(out->merge, "version", &v))
        return bad_report(ctx, path, "carries no merge data (a report of texres estimate --json, texres merge or a "
                                     "bake's report.json)");
    if (v != MERGE_VERSION)
        return bad_report(ctx, path, "merge data of another version of texres");
    return TEXRES_OK;
}

static const char *fp_field(const report *r, const char *key)
{
    const cJSON *fp = cJSON_GetObjectItemCaseSensitive(r->merge, "fingerprint");
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(fp, key);
    return cJSON_IsString(v) ? v->valuestring : "";
}

/* Adds report r (checked against the scene) into est; views from *next_view on. */
static texres_result add_report(texres_estimate *est, const report *r, uint64_t *buf, size_t *next_view)
{
    texres_context *ctx = est->ctx;
    size_t nt = est->scene->texture_count;
    const cJSON *data = cJSON_GetObjectItemCaseSensitive(r->merge, "data");
    const cJSON *views = cJSON_GetObjectItemCaseSensitive(r->merge, "views");
    double pixels;
    if (!cJSON_IsArray(data) || (size_t)cJSON_GetArraySize(data) != nt || !cJSON_IsArray(views) ||
        !num(r->merge, "pixels", &pixels) || pixels < 0)
        return bad_report(ctx, r->path, "merge data do not match the scene's textures");
    uint64_t rays[4];
    const cJSON *rj = cJSON_GetObjectItemCaseSensitive(r->merge, "rays");
    if (!cJSON_IsString(rj) || !decode_u64(rj->valuestring, rays, 4))
        return bad_report(ctx, r->path, "merge data: rays are malformed");
    est->stats.primary_rays += rays[0];
    est->stats.rays += rays[1];
    est->stats.hits += rays[2];
    est->stats.specular_rays += rays[3];
    est->pixels += pixels;
    const cJSON *t_item = data->child;
    for (size_t t = 0; t < nt; t++, t_item = t_item->next) {
        const cJSON *text = t_item;
        if (cJSON_IsNumber(t_item)) { /* the same data as an earlier texture */
            double k = t_item->valuedouble;
            text = k >= 0 && k < (double)t && k == floor(k) ? cJSON_GetArrayItem(data, (int)k) : NULL;
        }
        texres__accum *a = &est->acc[t];
        uint64_t head[6] = {0};
        span sp[3] = {{head, 6}};
        int ns = 1;
        if (est->opts.percentile < 100)
            sp[ns++] = (span){a->hist, 2 * (size_t)TEXRES__HIST_BINS};
        if (est->plans[t].active)
            sp[ns++] = (span){a->bandw, texres__bandw_count(&est->plans[t])};
        if (!cJSON_IsString(text) || !decode_add(text->valuestring, sp, ns))
            return bad_report(ctx, r->path, "merge data: a texture's reduction is malformed");
        a->samples += head[0];
        a->specular_samples += head[1];
        a->dense_samples += head[2];
        a->weight += head[3];
        for (int ax = 0; ax < 2; ax++) {
            double m = from_bits(head[4 + ax]);
            if (!(m >= 0 && m <= TEXRES__DENSITY_CAP))
                return bad_report(ctx, r->path, "merge data: a density is out of range");
            if (m > a->max[ax])
                a->max[ax] = m;
        }
    }
    size_t vw = view_words(est);
    const cJSON *vj;
    cJSON_ArrayForEach(vj, views)
    {
        size_t v = (*next_view)++;
        texres__view_record *rec = &est->views[v];
        const cJSON *eye = cJSON_GetObjectItemCaseSensitive(vj, "eye"), *fwd = cJSON_GetObjectItemCaseSensitive(vj, "forward");
        const cJSON *sz = cJSON_GetObjectItemCaseSensitive(vj, "sizes"), *d = cJSON_GetObjectItemCaseSensitive(vj, "data");
        double yfov;
        if (!num_int(vj, "camera", -1, 1 << 30, &rec->camera) || !num(vj, "yfov", &yfov) ||
            cJSON_GetArraySize(eye) != 3 || cJSON_GetArraySize(fwd) != 3 || cJSON_GetArraySize(sz) != 4 ||
            !cJSON_IsString(d) || !decode_u64(d->valuestring, buf, vw))
            return bad_report(ctx, r->path, "merge data: a view is malformed");
        rec->yfov = (float)yfov;
        rec->timed = num(vj, "time", &rec->time);
        for (int c = 0; c < 3; c++) {
            const cJSON *e = cJSON_GetArrayItem(eye, c), *f = cJSON_GetArrayItem(fwd, c);
            if (!cJSON_IsNumber(e) || !cJSON_IsNumber(f))
                return bad_report(ctx, r->path, "merge data: a view is malformed");
            rec->eye[c] = (float)e->valuedouble;
            rec->forward[c] = (float)f->valuedouble;
        }
        int s[4];
        for (int c = 0; c < 4; c++) {
            const cJSON *e = cJSON_GetArrayItem(sz, c);
            if (!cJSON_IsNumber(e) || !(e->valuedouble >= 1 && e->valuedouble <= 65536))
                return bad_report(ctx, r->path, "merge data: a view's size is out of range");
            s[c] = (int)e->valuedouble;
        }
        rec->render_width = s[0], rec->render_height = s[1], rec->prepass_width = s[2], rec->prepass_height = s[3];
        size_t k = 0;
        for (size_t t = 0; t < nt; t++) {
            texres__view_accum *va = &est->vacc[v * nt + t];
            va->samples = buf[k++];
            va->dense_samples = buf[k++];
            va->max[0] = from_bits(buf[k++]);
            va->max[1] = from_bits(buf[k++]);
            if (!(va->max[0] >= 0 && va->max[0] <= TEXRES__DENSITY_CAP && va->max[1] >= 0 &&
                  va->max[1] <= TEXRES__DENSITY_CAP))
                return bad_report(ctx, r->path, "merge data: a density is out of range");
            if (est->plans[t].active) {
                memcpy(va->bsum, buf + k, 4 * (size_t)est->plans[t].bands * sizeof *buf);
                k += 4 * (size_t)est->plans[t].bands;
            }
        }
    }
    return TEXRES_OK;
}

texres_result texres_estimate_merge(texres_scene *scene, const char *const *paths, int count,
                                    const texres_merge_options *mopts, texres_estimate **out_est)
{
    if (!scene || !paths || count < 1 || !out_est)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    texres_context *ctx = scene->ctx;
    double t0 = texres__now_ms();
    texres_result r = TEXRES_OK;
    report *reps = texres__calloc(ctx, (size_t)count, sizeof *reps);
    texres_estimate *est = texres__calloc(ctx, 1, sizeof *est);
    uint64_t *buf = NULL;
    if (!reps || !est) {
        texres__free(ctx, reps);
        texres__free(ctx, est);
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "merge: out of memory");
    }
    est->ctx = ctx;
    est->scene = scene;
    size_t views = 0;
    for (int i = 0; i < count; i++) {
        TEXRES__TRY(open_report(ctx, paths[i], &reps[i]));
        const cJSON *vj = cJSON_GetObjectItemCaseSensitive(reps[i].merge, "views");
        views += cJSON_IsArray(vj) ? (size_t)cJSON_GetArraySize(vj) : 0;
    }
    if (views < 1 || views > TEXRES_MAX_VIEWS) {
        r = bad_report(ctx, paths[0], views ? "more views than texres takes in one estimate" : "no views");
        goto fail;
    }
    /* every report against the first, the first against the scene */
    static const char *const keys[] = {"scene", "images", "options"};
    static const char *const what[] = {"another scene", "other image contents", "other options"};
    for (int i = 1; i < count; i++)
        for (int k = 0; k < 3; k++)
            if (strcmp(fp_field(&reps[i], keys[k]), fp_field(&reps[0], keys[k])) != 0) {
                r = texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: made with %s than %s (fingerprint %s %s, not %s)",
                                  paths[i], what[k], paths[0], keys[k], fp_field(&reps[i], keys[k]),
                                  fp_field(&reps[0], keys[k]));
                goto fail;
            }
    texres_estimate_options o;
    if (!options_parse(cJSON_GetObjectItemCaseSensitive(reps[0].merge, "options"), &o)) {
        r = bad_report(ctx, paths[0], "merge data: the options are malformed");
        goto fail;
    }
    if (mopts) {
        o.cache_dir = mopts->cache_dir;
        o.no_cache = mopts->no_cache;
    }
    TEXRES__TRY(texres__estimate_options_resolve(ctx, &o, &est->opts));
    TEXRES__TRY(texres__estimate_cache_set(est));
    uint64_t ih;
    char h[3][17];
    hex(scene_hash(scene), h[0]);
    images_hash(ctx, scene, est->cache, &ih);
    hex(ih, h[1]);
    hex(options_hash(&est->opts), h[2]);
    for (int k = 0; k < 3; k++)
        if (strcmp(fp_field(&reps[0], keys[k]), h[k]) != 0) {
            r = texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: made with %s than %s has now (fingerprint %s %s, "
                              "not %s)", paths[0], what[k], scene->path ? scene->path : "the scene", keys[k],
                              fp_field(&reps[0], keys[k]), h[k]);
            goto fail;
        }
    TEXRES__TRY(texres__estimate_reduction_create(est, views, false));
    size_t words = view_words(est);
    for (size_t t = 0; t < scene->texture_count; t++)
        words = texture_words(est, t) > words ? texture_words(est, t) : words;
    if (!(buf = texres__calloc(ctx, words + 1, sizeof *buf))) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "merge: out of memory");
        goto fail;
    }
    size_t next = 0;
    for (int i = 0; i < count; i++) {
        TEXRES__TRY(add_report(est, &reps[i], buf, &next));
        cJSON_Delete(reps[i].root);
        reps[i].root = NULL;
    }
    double t1 = texres__now_ms();
    TEXRES__TRY(texres__estimate_finish(est));
    texres_estimate_stats *st = &est->stats;
    const texres__view_record *v0 = &est->views[0];
    st->view_camera = v0->camera;
    memcpy(st->view_eye, v0->eye, sizeof st->view_eye);
    memcpy(st->view_forward, v0->forward, sizeof st->view_forward);
    st->view_yfov = v0->yfov;
    st->render_width = v0->render_width;
    st->render_height = v0->render_height;
    st->prepass_width = v0->prepass_width;
    st->prepass_height = v0->prepass_height;
    st->method = est->opts.method;
    st->filter = est->opts.filter;
    st->options = est->opts;
    st->prepass_ms = t1 - t0; /* reading and adding the reports */
    st->estimate_ms = texres__now_ms() - t1;
    texres__free(ctx, buf);
    texres__free(ctx, reps);
    *out_est = est;
    return TEXRES_OK;
fail:
    for (int i = 0; i < count; i++)
        cJSON_Delete(reps[i].root);
    texres__free(ctx, reps);
    texres__free(ctx, buf);
    texres_estimate_release(est);
    return r;
}
