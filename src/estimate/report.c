/* The JSON report of an estimate (docs/report.md), written with cJSON through a
 * temporary file and rename. Field names are the contract with pipelines:
 * add fields, never rename them. */
#include "estimate.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

static const char *method_name(texres_method m) { return m == TEXRES_METHOD_RASTER ? "raster" : "raytrace"; }
static const char *filter_name(texres_filter f) { return f == TEXRES_FILTER_ISOTROPIC ? "isotropic" : "anisotropic"; }
static const char *round_name(texres_round r)
{
    switch (r) {
    case TEXRES_ROUND_POW2: return "pow2";
    case TEXRES_ROUND_MULT4: return "mult4";
    case TEXRES_ROUND_EXACT: return "exact";
    default: return "mip";
    }
}
static const char *source_name(texres_texture_source s)
{
    return s == TEXRES_SOURCE_PROCEDURAL ? "procedural" : s == TEXRES_SOURCE_COMMAND ? "command" : "image";
}

static cJSON *pair_int(int a, int b)
{
    int v[2] = {a, b};
    return cJSON_CreateIntArray(v, 2);
}

/* Rounds to 4 significant digits so reports diff cleanly. */
static double tidy(double x)
{
    if (x == 0 || !isfinite(x))
        return 0;
    double m = pow(10, 3 - floor(log10(fabs(x))));
    return round(x * m) / m;
}

cJSON *texres__report_build(const texres_estimate *est, const texres_report_timing *timing)
{
    const texres_estimate_stats *st = &est->stats;
    const texres_estimate_options *o = &est->opts;
    cJSON *root = cJSON_CreateObject();
    if (!root)
        return NULL;
    char generator[32];
    snprintf(generator, sizeof generator, "texres %s", texres_version());
    cJSON_AddStringToObject(root, "generator", generator);
    if (est->scene->path)
        cJSON_AddStringToObject(root, "scene", est->scene->path);
    cJSON *render = cJSON_AddObjectToObject(root, "render");
    cJSON_AddNumberToObject(render, "width", st->render_width);
    cJSON_AddNumberToObject(render, "height", st->render_height);
    cJSON *pre = cJSON_AddObjectToObject(root, "prepass");
    cJSON_AddNumberToObject(pre, "width", st->prepass_width);
    cJSON_AddNumberToObject(pre, "height", st->prepass_height);
    cJSON_AddStringToObject(pre, "method", method_name(st->method));
    cJSON_AddStringToObject(pre, "filter", filter_name(st->filter));
    cJSON_AddStringToObject(pre, "device", st->device);
    if (st->method == TEXRES_METHOD_RASTER) {
        texres_raster_mirrors rm = st->options.raster_mirrors;
        cJSON_AddStringToObject(pre, "mirrors", rm == TEXRES_RASTER_MIRRORS_CAP   ? "cap"
                                                : rm == TEXRES_RASTER_MIRRORS_OFF ? "off"
                                                                                  : "footprint");
    }
    cJSON_AddNumberToObject(pre, "views", st->views);
    cJSON_AddNumberToObject(pre, "rays", (double)st->rays);
    cJSON_AddNumberToObject(pre, "hits", (double)st->hits);
    cJSON_AddNumberToObject(pre, "specular_rays", (double)st->specular_rays);
    cJSON_AddNumberToObject(pre, "masks", st->masks);
    cJSON_AddNumberToObject(pre, "masks_cached", st->masks_cached);
    cJSON *view = cJSON_AddObjectToObject(root, "view");
    if (st->view_camera >= 0)
        cJSON_AddNumberToObject(view, "camera", st->view_camera);
    else
        cJSON_AddNullToObject(view, "camera");
    double eye[3], fwd[3];
    for (int c = 0; c < 3; c++) {
        eye[c] = tidy(st->view_eye[c]);
        fwd[c] = tidy(st->view_forward[c]);
    }
    cJSON_AddItemToObject(view, "eye", cJSON_CreateDoubleArray(eye, 3));
    cJSON_AddItemToObject(view, "forward", cJSON_CreateDoubleArray(fwd, 3));
    if (st->view_ymag > 0) {
        cJSON_AddStringToObject(view, "projection", "orthographic");
        cJSON_AddNumberToObject(view, "xmag", tidy(st->view_xmag));
        cJSON_AddNumberToObject(view, "ymag", tidy(st->view_ymag));
    } else {
        cJSON_AddStringToObject(view, "projection", "perspective");
        cJSON_AddNumberToObject(view, "yfov_deg", tidy(st->view_yfov * 180.0 / M_PI));
    }

    cJSON *opt = cJSON_AddObjectToObject(root, "options");
    cJSON_AddNumberToObject(opt, "prepass_scale", tidy(o->prepass_scale));
    cJSON_AddNumberToObject(opt, "texel_scale", tidy(o->texel_scale));
    cJSON_AddNumberToObject(opt, "min_size", o->min_size);
    cJSON_AddNumberToObject(opt, "max_size", o->max_size);
    cJSON_AddStringToObject(opt, "round", round_name(o->round));
    cJSON_AddNumberToObject(opt, "percentile", tidy(o->percentile));
    cJSON_AddStringToObject(opt, "unseen",
                            o->unseen == TEXRES_UNSEEN_MIN ? "min" : o->unseen == TEXRES_UNSEEN_CAP ? "cap" : "keep");
    cJSON_AddStringToObject(opt, "mode", texres_size_mode_name(o->size_mode));
    cJSON_AddNumberToObject(opt, "target_mse", tidy(o->target_mse));
    cJSON_AddNumberToObject(opt, "budget_bytes", (double)o->budget_bytes);
    cJSON_AddNumberToObject(opt, "cap", o->cap);
    cJSON_AddNumberToObject(opt, "unseen_size", o->unseen_size);
    cJSON_AddStringToObject(opt, "renderer", o->renderer == TEXRES_RENDERER_POINT ? "point" : "mipmap");
    cJSON_AddBoolToObject(opt, "albedo_pass", !o->no_albedo_pass);
    cJSON_AddNumberToObject(opt, "size_steps", o->size_steps);
    cJSON *sens = cJSON_AddObjectToObject(opt, "sensitivity");
    for (int k = 0; k < TEXRES_KIND_COUNT; k++)
        cJSON_AddNumberToObject(sens, texres_kind_name((texres_kind)k), tidy(o->sensitivity[k]));
    cJSON_AddNumberToObject(opt, "max_layers", o->max_layers);
    cJSON_AddNumberToObject(opt, "specular_depth", o->specular_depth < 0 ? 0 : o->specular_depth);
    cJSON_AddNumberToObject(opt, "mirror_roughness", tidy(o->mirror_roughness));
    cJSON_AddNumberToObject(opt, "glossy_roughness", tidy(o->glossy_roughness));
    cJSON *bias = cJSON_AddObjectToObject(opt, "bias");
    for (int k = 0; k < TEXRES_KIND_COUNT; k++)
        cJSON_AddNumberToObject(bias, texres_kind_name((texres_kind)k), o->bias[k]);

    cJSON *texs = cJSON_AddArrayToObject(root, "textures");
    for (size_t i = 0; i < est->result_count; i++) {
        const texres_texture_result *r = &est->results[i];
        const texres__texture *t = &est->scene->textures[i];
        cJSON *j = cJSON_CreateObject();
        cJSON_AddItemToArray(texs, j);
        cJSON_AddNumberToObject(j, "id", t->file_index >= 0 ? t->file_index : r->id);
        if (t->uri)
            cJSON_AddStringToObject(j, "uri", t->uri);
        else
            cJSON_AddNullToObject(j, "uri");
        if (t->name)
            cJSON_AddStringToObject(j, "name", t->name);
        cJSON *kinds = cJSON_AddArrayToObject(j, "kinds");
        for (int k = 0; k < TEXRES_KIND_COUNT; k++)
            if (r->kinds & (1u << k))
                cJSON_AddItemToArray(kinds, cJSON_CreateString(texres_kind_name((texres_kind)k)));
        cJSON_AddStringToObject(j, "source", source_name(r->source));
        cJSON_AddBoolToObject(j, "seen", r->seen);
        cJSON_AddNumberToObject(j, "samples", (double)r->samples);
        cJSON_AddNumberToObject(j, "specular_samples", (double)r->specular_samples);
        if (r->density[0] > 0 || r->density[1] > 0) {
            double d[2] = {tidy(r->density[0]), tidy(r->density[1])};
            cJSON_AddItemToObject(j, "density", cJSON_CreateDoubleArray(d, 2));
        } else {
            cJSON_AddNullToObject(j, "density");
        }
        if (r->original[0] > 0 && r->original[1] > 0)
            cJSON_AddItemToObject(j, "original", pair_int(r->original[0], r->original[1]));
        else
            cJSON_AddNullToObject(j, "original");
        cJSON_AddItemToObject(j, "chosen", pair_int(r->chosen[0], r->chosen[1]));
        cJSON_AddItemToObject(j, "geometric", pair_int(r->geometric[0], r->geometric[1]));
        cJSON_AddBoolToObject(j, "under_need", r->under_need);
        cJSON_AddBoolToObject(j, "analyzed", r->analyzed);
        if (r->predicted_mse >= 0)
            cJSON_AddNumberToObject(j, "predicted_mse", tidy(r->predicted_mse));
        else
            cJSON_AddNullToObject(j, "predicted_mse");
        cJSON_AddNumberToObject(j, "bias", r->bias);
        cJSON_AddNumberToObject(j, "bytes_original", (double)r->bytes_original);
        cJSON_AddNumberToObject(j, "bytes_chosen", (double)r->bytes_chosen);
        int by = texres_estimate_decided_by(est, (int)i);
        if (by >= 0)
            cJSON_AddNumberToObject(j, "decided_by", by);
        else
            cJSON_AddNullToObject(j, "decided_by");
    }
    /* per view, its own memory (docs/estimate.md, "Many views") */
    cJSON *vs = cJSON_AddArrayToObject(root, "views");
    for (int v = 0; v < texres_estimate_view_count(est); v++) {
        texres_view_result vr;
        texres_estimate_get_view(est, v, &vr);
        cJSON *j = cJSON_CreateObject();
        cJSON_AddItemToArray(vs, j);
        cJSON_AddNumberToObject(j, "index", v);
        if (vr.camera >= 0)
            cJSON_AddNumberToObject(j, "camera", vr.camera);
        else
            cJSON_AddNullToObject(j, "camera");
        double e[3], f[3];
        for (int c = 0; c < 3; c++) {
            e[c] = tidy(vr.eye[c]);
            f[c] = tidy(vr.forward[c]);
        }
        cJSON_AddItemToObject(j, "eye", cJSON_CreateDoubleArray(e, 3));
        cJSON_AddItemToObject(j, "forward", cJSON_CreateDoubleArray(f, 3));
        cJSON_AddItemToObject(j, "render", pair_int(vr.width, vr.height));
        if (vr.timed)
            cJSON_AddNumberToObject(j, "time", vr.time);
        else
            cJSON_AddNullToObject(j, "time");
        cJSON_AddNumberToObject(j, "chosen_bytes", (double)vr.bytes_chosen);
        cJSON_AddNumberToObject(j, "geometric_bytes", (double)vr.bytes_geometric);
    }
    cJSON *mem = cJSON_AddObjectToObject(root, "memory");
    cJSON_AddNumberToObject(mem, "original_bytes", (double)st->bytes_original);
    cJSON_AddNumberToObject(mem, "chosen_bytes", (double)st->bytes_chosen);
    cJSON_AddNumberToObject(mem, "ratio",
                            st->bytes_chosen ? tidy((double)st->bytes_original / (double)st->bytes_chosen) : 0);
    cJSON *q = cJSON_AddObjectToObject(root, "quality");
    cJSON_AddNumberToObject(q, "analyzed", st->analyzed);
    cJSON_AddNumberToObject(q, "cache_hits", st->cache_hits);
    cJSON_AddNumberToObject(q, "under_need", st->under_need);
    if (st->analyzed)
        cJSON_AddNumberToObject(q, "predicted_mse", tidy(st->predicted_mse));
    else
        cJSON_AddNullToObject(q, "predicted_mse");
    cJSON *tm = cJSON_AddObjectToObject(root, "timing_ms");
    cJSON_AddNumberToObject(tm, "load", timing ? tidy(timing->load_ms) : 0);
    cJSON_AddNumberToObject(tm, "prepass", tidy(st->prepass_ms));
    cJSON_AddNumberToObject(tm, "prepass_setup", tidy(st->build_ms));
    cJSON_AddNumberToObject(tm, "estimate", tidy(st->estimate_ms));
    cJSON_AddNumberToObject(tm, "analysis", tidy(st->analysis_ms));
    cJSON_AddNumberToObject(tm, "total",
                            tidy(timing && timing->total_ms > 0 ? timing->total_ms : st->prepass_ms + st->estimate_ms));
    if (!texres__report_add_merge(est, root)) {
        cJSON_Delete(root);
        return NULL;
    }
    return root;
}

texres_result texres_estimate_save_report(const texres_estimate *est, const char *path,
                                          const texres_report_timing *timing)
{
    if (!est || !path)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    texres_context *ctx = est->ctx;
    cJSON *root = texres__report_build(est, timing);
    char *text = root ? cJSON_Print(root) : NULL;
    cJSON_Delete(root);
    if (!text)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory building the report", path);
    size_t n = strlen(text);
    text[n] = '\n'; /* replace the terminator: the file ends in a newline */
    texres_result r = texres__write_file_atomic(ctx, path, text, n + 1);
    cJSON_free(text);
    return r;
}
