/* Image Quilting (Efros and Freeman, SIGGRAPH 2001): the output is tiled in
 * raster order with exemplar patches that overlap their placed neighbours;
 * each patch is drawn at random among the exemplar positions whose overlap
 * error is within (1 + tolerance) of the best, and joined along the
 * minimum-error boundary cut of the overlaps (dynamic programming).
 * Invariants: the error of every candidate is summed in the same order
 * whatever thread computes it, and random draws are seeded by the patch
 * index, so the output is the same for any thread count. */
#include "generators.h"
#include "../image/png.h"

#include <float.h>
#include <math.h>
#include <string.h>

/* Four lanes is what every x86-64 and AArch64 has natively (SSE2, NEON);
 * four accumulators (16 candidates) keep the adds independent. */
#define LANES 4
#define BLOCK (4 * LANES)
typedef float lanes __attribute__((vector_size(LANES * sizeof(float))));

/* One overlap pixel-channel of the patch being placed: where it sits in the
 * exemplar relative to the candidate's corner, and the value it must match. */
typedef struct tap {
    size_t off;
    float value;
} tap;

typedef struct quilt {
    const float *ex;        /* planar, ec planes of eh rows of estride floats */
    int ew, eh, ec;
    size_t estride, eplane;
    int pw, ph, ow, oh;     /* patch and overlap in exemplar pixels */
    int ncx, ncy, ncx_pad;  /* candidate corners */
    float *cost;            /* ncy x ncx_pad */
    const tap *taps;
    int ntaps;
} quilt;

/* Overlap SSD of every candidate in row ey, eight candidates at a time in
 * registers; the taps run in one fixed order. */
static void cost_row(void *user, int ey, int worker)
{
    (void)worker;
    const quilt *q = user;
    const float *base = q->ex + (size_t)ey * q->estride;
    float *row = q->cost + (size_t)ey * (size_t)q->ncx_pad;
    for (int x0 = 0; x0 < q->ncx_pad; x0 += BLOCK) {
        lanes a0 = {0}, a1 = {0}, a2 = {0}, a3 = {0};
        for (int t = 0; t < q->ntaps; t++) {
            const float *e = base + q->taps[t].off + x0;
            float tv = q->taps[t].value;
            lanes v = {tv, tv, tv, tv}, e0, e1, e2, e3;
            memcpy(&e0, e, sizeof e0);
            memcpy(&e1, e + LANES, sizeof e1);
            memcpy(&e2, e + 2 * LANES, sizeof e2);
            memcpy(&e3, e + 3 * LANES, sizeof e3);
            e0 -= v, e1 -= v, e2 -= v, e3 -= v;
            a0 += e0 * e0, a1 += e1 * e1, a2 += e2 * e2, a3 += e3 * e3;
        }
        memcpy(row + x0, &a0, sizeof a0);
        memcpy(row + x0 + LANES, &a1, sizeof a1);
        memcpy(row + x0 + 2 * LANES, &a2, sizeof a2);
        memcpy(row + x0 + 3 * LANES, &a3, sizeof a3);
    }
}

/* Minimum-error path through an error surface of n steps of m cells (the
 * path moves at most one cell sideways per step); out[i] is its cell at
 * step i. e is indexed e[i * m + j]; dp is scratch of n * m doubles. */
static void min_cut(const double *e, int n, int m, double *dp, int *out)
{
    for (int j = 0; j < m; j++)
        dp[j] = e[j];
    for (int i = 1; i < n; i++)
        for (int j = 0; j < m; j++) {
            double best = dp[(size_t)(i - 1) * m + j];
            if (j > 0 && dp[(size_t)(i - 1) * m + j - 1] < best)
                best = dp[(size_t)(i - 1) * m + j - 1];
            if (j + 1 < m && dp[(size_t)(i - 1) * m + j + 1] < best)
                best = dp[(size_t)(i - 1) * m + j + 1];
            dp[(size_t)i * m + j] = e[(size_t)i * m + j] + best;
        }
    int j = 0;
    for (int k = 1; k < m; k++)
        if (dp[(size_t)(n - 1) * m + k] < dp[(size_t)(n - 1) * m + j])
            j = k;
    out[n - 1] = j;
    for (int i = n - 2; i >= 0; i--) {
        int b = j;
        for (int k = j - 1; k <= j + 1; k++)
            if (k >= 0 && k < m && dp[(size_t)i * m + k] < dp[(size_t)i * m + b])
                b = k;
        j = b;
        out[i] = j;
    }
}

texres_result texres__quilt(texres_context *ctx, const float *exemplar, int ew, int eh, int ec,
                            const texres__quilt_options *opts, int w, int h, float *out, int *out_patch_id)
{
    texres_result r = TEXRES_OK;
    if (ew < 2 || eh < 2 || ec < 1 || ec > 4 || w < 1 || h < 1)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "quilt: bad exemplar or output size");
    int pw = opts->patch, ph = opts->patch_h ? opts->patch_h : opts->patch;
    int ow = opts->overlap, oh = opts->overlap_h ? opts->overlap_h : opts->overlap;
    pw = pw < 2 ? 2 : pw > ew ? ew : pw;
    ph = ph < 2 ? 2 : ph > eh ? eh : ph;
    ow = ow < 1 ? 1 : ow > pw / 2 ? pw / 2 : ow;
    oh = oh < 1 ? 1 : oh > ph / 2 ? ph / 2 : oh;
    int sx = pw - ow, sy = ph - oh;
    int nx = w > ow ? (w - ow + sx - 1) / sx : 1, ny = h > oh ? (h - oh + sy - 1) / sy : 1;
    int cw = nx * sx + ow, chh = ny * sy + oh;

    quilt q = {.ew = ew, .eh = eh, .ec = ec, .pw = pw, .ph = ph, .ow = ow, .oh = oh};
    q.ncx = ew - pw + 1;
    q.ncy = eh - ph + 1;
    q.ncx_pad = (q.ncx + BLOCK - 1) / BLOCK * BLOCK;
    /* Rows are padded so the last lanes of the last candidates read zeros
     * inside the allocation (their costs are never looked at). */
    q.estride = (size_t)ew + 2 * BLOCK;
    q.eplane = q.estride * (size_t)eh;
    size_t canvas_plane = (size_t)cw * (size_t)chh;
    size_t ntaps_max = (size_t)ec * ((size_t)ph * (size_t)ow + (size_t)oh * (size_t)pw);
    size_t cut_cells = (size_t)(pw > ph ? pw : ph) * (size_t)(ow > oh ? ow : oh);
    float *ex = texres__calloc(ctx, q.eplane * (size_t)ec + 2 * BLOCK, sizeof *ex);
    float *canvas = texres__calloc(ctx, canvas_plane, (size_t)ec * sizeof *canvas);
    int *ids = texres__calloc(ctx, canvas_plane, sizeof *ids);
    float *cost = texres__calloc(ctx, (size_t)q.ncy * (size_t)q.ncx_pad, sizeof *cost);
    tap *taps = texres__calloc(ctx, ntaps_max + 1, sizeof *taps);
    double *err = texres__calloc(ctx, cut_cells, sizeof *err);
    double *dp = texres__calloc(ctx, cut_cells, sizeof *dp);
    int *cut_left = texres__calloc(ctx, (size_t)ph, sizeof *cut_left);
    int *cut_top = texres__calloc(ctx, (size_t)pw, sizeof *cut_top);
    if (!ex || !canvas || !ids || !cost || !taps || !err || !dp || !cut_left || !cut_top) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "quilt: out of memory for %dx%d", w, h);
        goto fail;
    }
    for (int c = 0; c < ec; c++)
        for (int y = 0; y < eh; y++)
            for (int x = 0; x < ew; x++)
                ex[(size_t)c * q.eplane + (size_t)y * q.estride + (size_t)x] =
                    exemplar[((size_t)y * (size_t)ew + (size_t)x) * (size_t)ec + (size_t)c];
    q.ex = ex;
    q.cost = cost;
    q.taps = taps;
    for (size_t i = 0; i < canvas_plane; i++)
        ids[i] = -1;

    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++) {
            int p = j * nx + i;
            int x0 = i * sx, y0 = j * sy;
            uint32_t hseed = texres__hash3(opts->seed, (uint32_t)p, 0x51C7u);
            int bx, by;
            if (p == 0 || opts->no_search) {
                bx = (int)(hseed % (uint32_t)q.ncx);
                by = (int)(texres__hash3(hseed, 1u, 2u) % (uint32_t)q.ncy);
            } else {
                int nt = 0;
                for (int c = 0; c < ec; c++) {
                    const float *cp = canvas + (size_t)c * canvas_plane;
                    for (int y = 0; y < ph; y++)
                        for (int x = 0; x < pw; x++) {
                            bool in_left = i > 0 && x < ow, in_top = j > 0 && y < oh;
                            if (!in_left && !in_top)
                                continue;
                            taps[nt].off = (size_t)c * q.eplane + (size_t)y * q.estride + (size_t)x;
                            taps[nt].value = cp[(size_t)(y0 + y) * (size_t)cw + (size_t)(x0 + x)];
                            nt++;
                        }
                }
                q.ntaps = nt;
                /* Threads only pay off for a large search (they are started
                 * per patch); either way each row is computed the same. */
                if ((double)q.ncy * q.ncx_pad * nt < 4e6) {
                    for (int y = 0; y < q.ncy; y++)
                        cost_row(&q, y, 0);
                } else if (texres__parallel_for(ctx, q.ncy, cost_row, &q, "quilt")) {
                    r = texres__error(ctx, TEXRES_ERROR_CANCELLED, "quilt: cancelled");
                    goto fail;
                }
                float best = FLT_MAX;
                for (int y = 0; y < q.ncy; y++)
                    for (int x = 0; x < q.ncx; x++)
                        if (cost[(size_t)y * (size_t)q.ncx_pad + (size_t)x] < best)
                            best = cost[(size_t)y * (size_t)q.ncx_pad + (size_t)x];
                /* The floor keeps an exact match (best 0) from allowing only
                 * itself when float noise separates equal candidates. */
                double limit = (double)best * (1.0 + opts->tolerance) + 1e-9 * nt;
                uint32_t n = 0;
                for (int y = 0; y < q.ncy; y++)
                    for (int x = 0; x < q.ncx; x++)
                        n += cost[(size_t)y * (size_t)q.ncx_pad + (size_t)x] <= limit;
                uint32_t pick = hseed % (n ? n : 1);
                bx = by = 0;
                for (int y = 0; y < q.ncy; y++)
                    for (int x = 0; x < q.ncx; x++)
                        if (cost[(size_t)y * (size_t)q.ncx_pad + (size_t)x] <= limit && pick-- == 0) {
                            bx = x, by = y;
                            y = q.ncy;
                            break;
                        }
            }
            /* Boundary cuts through the overlaps: pixels on the new side of
             * every cut take the new patch. */
            bool cut = p > 0 && !opts->no_cut && !opts->no_search;
            for (int y = 0; y < ph; y++)
                cut_left[y] = 0;
            for (int x = 0; x < pw; x++)
                cut_top[x] = 0;
            if (cut && i > 0) {
                for (int y = 0; y < ph; y++)
                    for (int x = 0; x < ow; x++) {
                        double e = 0;
                        for (int c = 0; c < ec; c++) {
                            double d = canvas[(size_t)c * canvas_plane + (size_t)(y0 + y) * cw + (size_t)(x0 + x)] -
                                       ex[(size_t)c * q.eplane + (size_t)(by + y) * q.estride + (size_t)(bx + x)];
                            e += d * d;
                        }
                        err[(size_t)y * ow + x] = e;
                    }
                min_cut(err, ph, ow, dp, cut_left);
            }
            if (cut && j > 0) {
                for (int x = 0; x < pw; x++)
                    for (int y = 0; y < oh; y++) {
                        double e = 0;
                        for (int c = 0; c < ec; c++) {
                            double d = canvas[(size_t)c * canvas_plane + (size_t)(y0 + y) * cw + (size_t)(x0 + x)] -
                                       ex[(size_t)c * q.eplane + (size_t)(by + y) * q.estride + (size_t)(bx + x)];
                            e += d * d;
                        }
                        err[(size_t)x * oh + y] = e;
                    }
                min_cut(err, pw, oh, dp, cut_top);
            }
            for (int y = 0; y < ph; y++)
                for (int x = 0; x < pw; x++) {
                    if (x < cut_left[y] || y < cut_top[x])
                        continue;
                    size_t o = (size_t)(y0 + y) * cw + (size_t)(x0 + x);
                    for (int c = 0; c < ec; c++)
                        canvas[(size_t)c * canvas_plane + o] =
                            ex[(size_t)c * q.eplane + (size_t)(by + y) * q.estride + (size_t)(bx + x)];
                    ids[o] = p;
                }
        }

    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            size_t o = (size_t)y * cw + (size_t)x, d = (size_t)y * (size_t)w + (size_t)x;
            for (int c = 0; c < ec; c++)
                out[d * (size_t)ec + (size_t)c] = canvas[(size_t)c * canvas_plane + o];
            if (out_patch_id)
                out_patch_id[d] = ids[o];
        }
fail:
    texres__free(ctx, ex);
    texres__free(ctx, canvas);
    texres__free(ctx, ids);
    texres__free(ctx, cost);
    texres__free(ctx, taps);
    texres__free(ctx, err);
    texres__free(ctx, dp);
    texres__free(ctx, cut_left);
    texres__free(ctx, cut_top);
    return r;
}

/* ------------------------------------------------------------------ the generator */

/* Box resampling of an interleaved image to nw x nh: every output pixel is
 * the area-weighted mean of the source pixels under it. */
static float *resample(texres_context *ctx, const float *src, int w, int h, int c, int nw, int nh)
{
    float *tmp = texres__calloc(ctx, (size_t)nw * (size_t)h, (size_t)c * sizeof *tmp);
    float *dst = texres__calloc(ctx, (size_t)nw * (size_t)nh, (size_t)c * sizeof *dst);
    if (!tmp || !dst) {
        texres__free(ctx, tmp);
        texres__free(ctx, dst);
        return NULL;
    }
    double fx = (double)w / nw, fy = (double)h / nh;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < nw; x++) {
            double a = x * fx, b = (x + 1) * fx;
            for (int k = 0; k < c; k++) {
                double s = 0;
                for (int sx = (int)a; sx < w && sx < b; sx++) {
                    double lo = sx > a ? sx : a, hi = sx + 1 < b ? sx + 1 : b;
                    s += (hi - lo) * src[((size_t)y * w + sx) * c + k];
                }
                tmp[((size_t)y * nw + x) * c + k] = (float)(s / fx);
            }
        }
    for (int y = 0; y < nh; y++) {
        double a = y * fy, b = (y + 1) * fy;
        for (int x = 0; x < nw; x++)
            for (int k = 0; k < c; k++) {
                double s = 0;
                for (int sy = (int)a; sy < h && sy < b; sy++) {
                    double lo = sy > a ? sy : a, hi = sy + 1 < b ? sy + 1 : b;
                    s += (hi - lo) * tmp[((size_t)sy * nw + x) * c + k];
                }
                dst[((size_t)y * nw + x) * c + k] = (float)(s / fy);
            }
    }
    texres__free(ctx, tmp);
    return dst;
}

/* The exemplar used when none is named: 128x128 of irregular stones
 * (Worley borders) with a mottled surface (fBm), made by the generators
 * themselves, so `texres synth quilt` works with no file. */
static texres_result builtin_exemplar(texres_context *ctx, float **out, int *ow, int *oh)
{
    enum { S = 128 };
    float *a = texres__calloc(ctx, (size_t)S * S, 3 * sizeof *a);
    float *b = texres__calloc(ctx, (size_t)S * S, sizeof *b);
    texres_result r = TEXRES_OK;
    if (!a || !b) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "quilt: out of memory");
        goto fail;
    }
    const texres_param cells[] = {{"scale", "5"},
                                  {"mode", "edges"},
                                  {"width", "0.07"},
                                  {"color0", "0.30,0.28,0.25"},
                                  {"color1", "0.72,0.66,0.56"},
                                  {"seed", "7"}};
    const texres_param mottle[] = {{"scale", "12"}, {"octaves", "4"}, {"seed", "8"}};
    texres__synth_size s3 = {S, S, 3, 0, 0}, s1 = {S, S, 1, 0, 0};
    r = texres__generator_run(ctx, "cellular", cells, 6, &s3, a);
    if (r == TEXRES_OK)
        r = texres__generator_run(ctx, "noise", mottle, 3, &s1, b);
    if (r != TEXRES_OK)
        goto fail;
    for (size_t i = 0; i < (size_t)S * S; i++)
        for (int k = 0; k < 3; k++) {
            float v = a[i * 3 + k] * (0.7f + 0.6f * b[i]);
            a[i * 3 + k] = v > 1 ? 1 : v;
        }
    *out = a, *ow = S, *oh = S;
    a = NULL;
fail:
    texres__free(ctx, a);
    texres__free(ctx, b);
    return r;
}

enum { Q_EXEMPLAR, Q_PATCH, Q_OVERLAP, Q_TOLERANCE, Q_REF_WIDTH, Q_REF_HEIGHT, Q_SEED };

texres_result texres__quilt_generator_run(texres_context *ctx, const texres__pvalue *p,
                                          const texres__synth_size *size, float *out)
{
    texres_result r;
    float *ex = NULL, *scaled = NULL, *res = NULL;
    int ew, eh, ec;
    const char *path = p[Q_EXEMPLAR].str;
    if (path && *path) {
        texres_image img = {0};
        r = texres__png_load(ctx, path, &img);
        if (r != TEXRES_OK)
            return r;
        ew = img.width, eh = img.height, ec = img.channels;
        size_t n = (size_t)ew * (size_t)eh * (size_t)ec;
        ex = texres__calloc(ctx, n, sizeof *ex);
        if (!ex) {
            texres__free(ctx, img.pixels);
            return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", path);
        }
        for (size_t i = 0; i < n; i++)
            ex[i] = img.pixels[i] * (1.0f / 255.0f);
        texres__free(ctx, img.pixels);
    } else {
        r = builtin_exemplar(ctx, &ex, &ew, &eh);
        if (r != TEXRES_OK)
            return r;
        ec = 3;
    }
    /* At a size other than the reference the exemplar is resampled by the
     * same factor, so a patch covers the same part of UV space: the texture
     * looks the same, only sampled more coarsely (and far faster). */
    int rw = (int)p[Q_REF_WIDTH].num, rh = (int)p[Q_REF_HEIGHT].num;
    if (rw && !rh)
        rh = (int)((int64_t)rw * size->height / size->width);
    if (!rw && rh)
        rw = (int)((int64_t)rh * size->width / size->height);
    double fx = rw ? (double)size->width / rw : 1.0, fy = rh ? (double)size->height / rh : 1.0;
    texres__quilt_options o = {.patch = (int)p[Q_PATCH].num, .overlap = (int)p[Q_OVERLAP].num,
                               .tolerance = p[Q_TOLERANCE].num, .seed = (uint32_t)p[Q_SEED].num};
    if (fabs(fx - 1.0) > 1e-6 || fabs(fy - 1.0) > 1e-6) {
        int nw = (int)lround(ew * fx), nh = (int)lround(eh * fy);
        nw = nw < 2 ? 2 : nw;
        nh = nh < 2 ? 2 : nh;
        if ((uint64_t)nw * (uint64_t)nh > ctx->limits.max_image_texels) {
            r = texres__error(ctx, TEXRES_ERROR_LIMIT, "quilt: scaled exemplar %dx%d is too large", nw, nh);
            goto fail;
        }
        scaled = resample(ctx, ex, ew, eh, ec, nw, nh);
        if (!scaled) {
            r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "quilt: out of memory");
            goto fail;
        }
        texres__free(ctx, ex);
        ex = scaled, scaled = NULL, ew = nw, eh = nh;
        int patch = o.patch, overlap = o.overlap;
        o.patch = (int)lround(patch * fx), o.patch_h = (int)lround(patch * fy);
        o.overlap = (int)lround(overlap * fx), o.overlap_h = (int)lround(overlap * fy);
        o.patch = o.patch < 4 ? 4 : o.patch, o.patch_h = o.patch_h < 4 ? 4 : o.patch_h;
        o.overlap = o.overlap < 1 ? 1 : o.overlap, o.overlap_h = o.overlap_h < 1 ? 1 : o.overlap_h;
    }
    if (ec == size->channels) {
        r = texres__quilt(ctx, ex, ew, eh, ec, &o, size->width, size->height, out, NULL);
    } else {
        res = texres__calloc(ctx, (size_t)size->width * (size_t)size->height, (size_t)ec * sizeof *res);
        if (!res) {
            r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "quilt: out of memory");
            goto fail;
        }
        r = texres__quilt(ctx, ex, ew, eh, ec, &o, size->width, size->height, res, NULL);
        if (r == TEXRES_OK)
            for (size_t i = 0; i < (size_t)size->width * (size_t)size->height; i++)
                texres__convert_pixel(res + i * ec, ec, out + i * size->channels, size->channels);
    }
fail:
    texres__free(ctx, ex);
    texres__free(ctx, scaled);
    texres__free(ctx, res);
    return r;
}
