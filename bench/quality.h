/* Shared by the quality benchmarks (calibrate.c, tradeoff.c,
 * texture_cost.c): the command line SCENE WIDTH HEIGHT SPP_LO SPP_HI
 * [CAMERA], reference renders at both sample counts, and the MSE of a
 * render with resized textures extrapolated to convergence. Public API
 * only. QUALITY_TOP=1: how much of each MSE its largest errors carry
 * (quality_print_top). */
#ifndef TEXRES_BENCH_QUALITY_H
#define TEXRES_BENCH_QUALITY_H

#include "texres/texres.h"

#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>

#define QUALITY_SEED 11

typedef struct quality_run {
    texres_context *ctx;
    texres_scene *scene;
    texres_view view;
    int spp[2];
    texres_render_filter filter;  /* every render's lookups (QUALITY_FILTER: its number; default anisotropic) */
    texres_image ref[2];          /* the original textures at spp[0], spp[1] */
} quality_run;

/* Loads the scene and renders the references; prints the error and returns
 * an exit code (0: ready). */
static inline int quality_open(int argc, char **argv, const char *tool, quality_run *q)
{
    if (argc < 6) {
        fprintf(stderr, "usage: %s SCENE WIDTH HEIGHT SPP_LO SPP_HI [CAMERA]\n", tool);
        return 2;
    }
    *q = (quality_run){.view = {.width = atoi(argv[2]), .height = atoi(argv[3])},
                       .spp = {atoi(argv[4]), atoi(argv[5])}};
    if (getenv("QUALITY_FILTER"))
        q->filter = (texres_render_filter)atoi(getenv("QUALITY_FILTER"));
    if (argc > 6 && atoi(argv[6]) >= 0) { /* -1: the scene's default view */
        q->view.kind = TEXRES_VIEW_CAMERA;
        q->view.camera = atoi(argv[6]);
    }
    if (texres_context_create(NULL, &q->ctx) != TEXRES_OK || texres_scene_load(q->ctx, argv[1], NULL, &q->scene) != TEXRES_OK)
        goto fail;
    for (int s = 0; s < 2; s++) {
        texres_render_options ro = {.spp = q->spp[s], .seed = QUALITY_SEED, .filter = q->filter};
        if (texres_render_run(q->scene, &q->view, &ro, &q->ref[s], NULL) != TEXRES_OK)
            goto fail;
    }
    return 0;
fail:
    fprintf(stderr, "%s: %s\n", tool, q->ctx ? texres_context_error(q->ctx) : "no context");
    return 1;
}

static int quality_desc(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x < y) - (x > y);
}

/* QUALITY_TOP (environment) set: prints to stderr the share of img's MSE
 * against ref carried by its 1, 10 and 100 pixels of largest error (a
 * view whose error is a few glints shows most of it in a handful). */
static inline void quality_print_top(const texres_image *ref, const texres_image *img)
{
    size_t n = (size_t)ref->width * (size_t)ref->height;
    double *e = getenv("QUALITY_TOP") && n ? calloc(n, sizeof *e) : NULL, total = 0, part = 0;
    if (!e)
        return;
    for (size_t i = 0; i < n; i++) {
        for (int c = 0; c < 3; c++) {
            double d = (double)ref->pixels[i * (size_t)ref->channels + (size_t)c] -
                       (double)img->pixels[i * (size_t)img->channels + (size_t)c];
            e[i] += d * d / 3;
        }
        total += e[i];
    }
    qsort(e, n, sizeof *e, quality_desc);
    fprintf(stderr, "largest errors:");
    for (size_t i = 0, mark = 1; i < n && mark <= 100; i++) {
        part += e[i];
        if (i + 1 == mark) {
            fprintf(stderr, " top %zu %.3f", mark, total > 0 ? part / total : 0);
            mark *= 10;
        }
    }
    fprintf(stderr, " of MSE %.4f\n", total / (double)n);
    free(e);
}

/* MSE against the references of renders with texture t resized to
 * sizes[t] ({0, 0}: as loaded) at both sample counts (m[0], m[1]); returns
 * the converged MSE A of MSE(N) = A + B/N through the two, or -1 on
 * failure. */
static inline double quality_mse(quality_run *q, const int (*sizes)[2], int n, double m[2])
{
    for (int s = 0; s < 2; s++) {
        texres_render_options ro = {.spp = q->spp[s], .seed = QUALITY_SEED, .filter = q->filter, .texture_sizes = sizes,
                                    .texture_size_count = n};
        texres_image img = {0};
        texres_compare_result cr;
        bool ok = texres_render_run(q->scene, &q->view, &ro, &img, NULL) == TEXRES_OK &&
                  texres_image_compare(q->ctx, &q->ref[s], &img, 0, &cr, NULL) == TEXRES_OK;
        if (ok && s == 1)
            quality_print_top(&q->ref[s], &img);
        texres_image_free(q->ctx, &img);
        if (!ok)
            return -1;
        m[s] = cr.mse;
    }
    double a = (q->spp[1] * m[1] - q->spp[0] * m[0]) / (q->spp[1] - q->spp[0]);
    return a < 0 ? 0 : a;
}

/* texres render's own model in o: its profile, its full render alone (it
 * makes no albedo pass), and nothing for the kinds
 * it does not render (their textures' cuts cannot show in it; they are
 * checked in Cycles, bench/cycles_check.sh). */
static inline void quality_render_model(texres_estimate_options *o)
{
    o->renderer = TEXRES_RENDERER_MIPMAP;
    o->no_albedo_pass = 1; /* texres render's full render is what is measured */
    for (int k = 0; k < TEXRES_KIND_COUNT; k++) {
        texres_kind kind = (texres_kind)k;
        o->sensitivity[k] = texres_render_reads_kind(kind) ? texres_estimate_default_sensitivity(kind) : 0;
        o->sensitivity_set |= 1u << k;
    }
}

/* The estimate's chosen size per image texture ({0, 0} for the others: as
 * loaded), for quality_mse; *out_n: the texture count. Free with free(). */
static inline int (*quality_chosen_sizes(const texres_estimate *est, int *out_n))[2]
{
    int n = texres_estimate_texture_count(est);
    int(*sizes)[2] = calloc((size_t)n + 1, sizeof *sizes);
    for (int t = 0; sizes && t < n; t++) {
        texres_texture_result r;
        texres_estimate_get(est, t, &r);
        if (r.source == TEXRES_SOURCE_IMAGE && r.original[0] > 0) {
            sizes[t][0] = r.chosen[0];
            sizes[t][1] = r.chosen[1];
        }
    }
    *out_n = n;
    return sizes;
}

/* An estimate and what its chosen sizes measure in texres render. */
typedef struct quality_estimate {
    texres_estimate *est;
    int (*sizes)[2]; /* quality_chosen_sizes */
    int n;           /* textures */
    texres_estimate_stats st;
    double m[2], mse; /* quality_mse: at both sample counts, converged */
} quality_estimate;

/* Runs the estimate of o on q's view and measures its chosen sizes into
 * *out (free with quality_estimate_free); false with the error printed
 * under tool. */
static inline bool quality_estimate_measure(quality_run *q, const texres_estimate_options *o, const char *tool,
                                            quality_estimate *out)
{
    *out = (quality_estimate){0};
    if (texres_estimate_run(q->scene, &q->view, 1, o, &out->est) != TEXRES_OK ||
        !(out->sizes = quality_chosen_sizes(out->est, &out->n))) {
        fprintf(stderr, "%s: %s\n", tool, out->est ? "out of memory" : texres_context_error(q->ctx));
        return false;
    }
    texres_estimate_get_stats(out->est, &out->st);
    if ((out->mse = quality_mse(q, (const int(*)[2])out->sizes, out->n, out->m)) < 0) {
        fprintf(stderr, "%s: %s\n", tool, texres_context_error(q->ctx));
        return false;
    }
    return true;
}

static inline void quality_estimate_free(quality_estimate *e)
{
    free(e->sizes);
    texres_estimate_release(e->est);
    *e = (quality_estimate){0};
}

static inline void quality_close(quality_run *q)
{
    for (int s = 0; s < 2; s++)
        texres_image_free(q->ctx, &q->ref[s]);
    texres_scene_release(q->scene);
    texres_context_release(q->ctx);
}

#endif
