/* Per-view results of a many-view estimate: each view's own sizes and
 * memory (what an estimate of that view alone would give), and which view
 * decided each texture. A view keeps no tile data (100 views x every tile
 * would be large): its band weights are summed over the tiles, and a band's
 * detail is its mean over the tiles weighted by where all the views' demand
 * falls (texres__band_means). A lone view's own sizes are the estimate's. */
#include "estimate.h"

#include <math.h>
#include <string.h>

void texres__band_means_make(const texres__curve_plan *p, const texres__level_totals *t, texres__band_means *out)
{
    memset(out, 0, sizeof *out);
    for (int a = 0; a < 2; a++)
        for (int k = 0; k < p->bands && k < TEXRES__CONTENT_MAX_BANDS; k++)
            for (int var = 0; var < 2; var++)
                out->d[a][k][var] = t->count[a][k][var] > 0 ? t->band[a][k][var] / t->count[a][k][var] : 0;
    for (int l = 1; l <= p->bands && l <= TEXRES__CONTENT_MAX_BANDS; l++) {
        out->dc[l] = t->seen > 0 ? t->dc[l] / t->seen : 0;
        out->round[l] = t->seen > 0 ? t->round[l] / t->seen : 0;
    }
    out->valid = true;
}

/* The curve of a view from its band sums (per final pixel of that view). */
static void view_curve(const texres__curve_plan *p, const uint64_t *bsum, const texres__band_means *m, double pixels,
                       texres__curve *out)
{
    double band[2][TEXRES__CONTENT_MAX_BANDS][2];
    for (int a = 0; a < 2; a++)
        for (int k = 0; k < p->bands && k < TEXRES__CONTENT_MAX_BANDS; k++)
            for (int var = 0; var < 2; var++)
                band[a][k][var] =
                    (double)bsum[((size_t)a * (size_t)p->bands + (size_t)k) * 2 + (size_t)var] * m->d[a][k][var];
    texres__curve_from_bands(p, (const double(*)[TEXRES__CONTENT_MAX_BANDS][2])band, pixels, out);
    double w = (double)texres__seen_weight(p, bsum);
    for (int l = 1; l <= p->bands && l <= TEXRES__CONTENT_MAX_BANDS; l++) {
        out->dc[l] = w * m->dc[l] / (TEXRES__WEIGHT_QUANTUM * (pixels > 0 ? pixels : 1));
        out->round[l] = w * m->round[l] / (TEXRES__WEIGHT_QUANTUM * (pixels > 0 ? pixels : 1));
    }
}

texres_result texres__views_finish(texres_estimate *est)
{
    texres_context *ctx = est->ctx;
    const texres_scene *scene = est->scene;
    const texres_estimate_options *o = &est->opts;
    size_t nt = scene->texture_count, nv = est->view_count;
    texres_result r = TEXRES_OK;
    est->decided = texres__calloc(ctx, nt + 1, sizeof *est->decided);
    uint64_t *best = texres__calloc(ctx, nt + 1, sizeof *best);
    double *best_d = texres__calloc(ctx, nt + 1, sizeof *best_d);
    int (*geo)[2] = texres__calloc(ctx, nt + 1, sizeof *geo);
    texres__choice *items = texres__calloc(ctx, nt + 1, sizeof *items);
    texres__curve *curves = texres__calloc(ctx, nt + 1, sizeof *curves);
    if (!est->decided || !best || !best_d || !geo || !items || !curves) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory");
        goto done;
    }
    for (size_t t = 0; t < nt; t++)
        est->decided[t] = -1;
    bool content = o->size_mode != TEXRES_SIZE_GEOMETRIC;
    int steps = o->size_mode == TEXRES_SIZE_CAP ? 1 : o->size_steps;
    for (size_t v = 0; v < nv; v++) {
        const texres__view_accum *va = est->vacc + v * nt;
        texres__view_record *rec = &est->views[v];
        double pixels = (double)rec->render_width * (double)rec->render_height;
        rec->bytes_geometric = rec->bytes_chosen = 0;
        for (size_t t = 0; t < nt; t++) {
            const texres_texture_desc *d = &scene->textures[t].desc;
            const texres_texture_result *res = &est->results[t];
            texres__demand demand = va[t].dense_samples ? TEXRES__DEMAND_MEASURED
                                    : va[t].samples     ? TEXRES__DEMAND_UNKNOWN
                                                        : TEXRES__DEMAND_UNSEEN;
            /* the view's own maximum (a percentile would need a histogram per view) */
            texres__choose_size(d, va[t].max, demand, res->bias, o, geo[t]);
            rec->bytes_geometric += texres__texture_bytes(d, geo[t][0], geo[t][1]);
            texres__choice *it = &items[t];
            memset(it, 0, sizeof *it);
            it->bytes_per_texel = 4 * (d->bytes_per_channel ? d->bytes_per_channel : 1);
            it->ref[0] = geo[t][0];
            it->ref[1] = geo[t][1];
            if (!content)
                continue;
            /* analyzed, or weightless (texres__weightless) */
            bool sized = est->curves && est->curves[t].valid;
            bool curve = sized && va[t].dense_samples && va[t].bsum && est->means && est->means[t].valid;
            if (curve || (nv == 1 && sized)) {
                it->ref[0] = est->plans[t].ref[0];
                it->ref[1] = est->plans[t].ref[1];
                it->max_level = texres__cap_level(it->ref, 1, o->min_size) * steps;
                if (nv == 1) {
                    it->curve = &est->curves[t]; /* a lone view: the estimate's own curve */
                } else {
                    view_curve(&est->plans[t], va[t].bsum, &est->means[t], pixels, &curves[t]);
                    it->curve = &curves[t];
                }
                if (o->size_mode == TEXRES_SIZE_CAP) {
                    it->level = texres__cap_level(it->ref, o->cap, o->min_size) * steps;
                    it->curve = NULL;
                }
            } else if (o->size_mode == TEXRES_SIZE_CAP && d->source == TEXRES_SOURCE_IMAGE && res->original[0] > 0) {
                int k = texres__cap_level(res->original, o->cap, o->min_size);
                it->ref[0] = res->original[0] >> k;
                it->ref[1] = res->original[1] >> k;
            }
        }
        if (content && o->size_mode != TEXRES_SIZE_CAP)
            texres__choose_levels(items, nt, steps, o->size_mode, o->target_mse, o->budget_bytes);
        for (size_t t = 0; t < nt; t++) {
            const texres__choice *it = &items[t];
            uint64_t w = (uint64_t)texres__step_side(it->ref[0], it->level, steps);
            uint64_t h = (uint64_t)texres__step_side(it->ref[1], it->level, steps);
            rec->bytes_chosen += w * h * (uint64_t)it->bytes_per_texel;
            /* decided by: the view whose own size is the largest; ties to the
             * larger demand, then the first */
            double dd = va[t].max[0] * va[t].max[1];
            if (va[t].samples && (est->decided[t] < 0 || w * h > best[t] || (w * h == best[t] && dd > best_d[t]))) {
                est->decided[t] = (int)v;
                best[t] = w * h;
                best_d[t] = dd;
            }
        }
    }
    if (nv == 1) { /* a lone view's own sizes are the estimate's, percentile and all */
        est->views[0].bytes_chosen = est->stats.bytes_chosen;
        est->views[0].bytes_geometric = 0;
        for (size_t t = 0; t < nt; t++)
            est->views[0].bytes_geometric += texres__texture_bytes(&scene->textures[t].desc, est->results[t].geometric[0],
                                                                   est->results[t].geometric[1]);
    }
done:
    texres__free(ctx, best);
    texres__free(ctx, best_d);
    texres__free(ctx, geo);
    texres__free(ctx, items);
    texres__free(ctx, curves);
    return r;
}

int texres_estimate_view_count(const texres_estimate *est) { return est ? (int)est->view_count : 0; }

texres_result texres_estimate_get_view(const texres_estimate *est, int view, texres_view_result *out)
{
    if (!est || !out || view < 0 || (size_t)view >= est->view_count)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    const texres__view_record *v = &est->views[view];
    *out = (texres_view_result){.camera = v->camera, .timed = v->timed, .time = v->time, .yfov = v->yfov,
                                .width = v->render_width,
                                .height = v->render_height, .bytes_chosen = v->bytes_chosen,
                                .bytes_geometric = v->bytes_geometric};
    memcpy(out->eye, v->eye, sizeof out->eye);
    memcpy(out->forward, v->forward, sizeof out->forward);
    return TEXRES_OK;
}

int texres_estimate_decided_by(const texres_estimate *est, int id)
{
    if (!est || !est->decided || id < 0 || (size_t)id >= est->result_count)
        return -1;
    return est->decided[id];
}
