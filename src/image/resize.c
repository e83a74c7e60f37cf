/* Separable resizing: source rows are converted to float (linear light and
 * premultiplied for colour, unit vectors for normals), optionally box-summed
 * by an integer factor that divides the size exactly, filtered horizontally
 * into an intermediate of (rows x output width), then vertically into the
 * output, where values are converted back and quantized.
 * Invariant: every output value depends only on the input and the sizes —
 * rows are split into bands that never share an accumulator, so any thread
 * count gives the same bytes. */
#include "resize.h"

#include <math.h>
#include <stdatomic.h>
#include <string.h>

/* Box prefilter: only when the ratio is at least this, and leaving at least
 * BOX_RESIDUAL for the windowed sinc, so that the box's passband droop
 * (sinc(1/(2*residual)), 2.6% at the output's Nyquist frequency for 4) stays
 * small. */
#define BOX_MIN_RATIO 8.0
#define BOX_RESIDUAL 4.0
#define BAND_ROWS 16

/* ------------------------------------------------------------------ transfer functions */

float texres__srgb_to_linear(float v)
{
    if (v <= 0.04045f)
        return v / 12.92f;
    return powf((v + 0.055f) / 1.055f, 2.4f);
}

float texres__linear_to_srgb(float v)
{
    if (v <= 0.0031308f)
        return v * 12.92f;
    return 1.055f * powf(v, 1.0f / 2.4f) - 0.055f;
}

float texres__toksvig_roughness(float roughness, float len)
{
    if (!(len > 1e-4f))
        len = 1e-4f;
    if (len > 1)
        len = 1;
    float a = roughness * roughness;
    float a2 = a * a + 2.0f * (1.0f - len) / len;
    if (a2 > 1)
        a2 = 1;
    return sqrtf(sqrtf(a2));
}

/* Linear -> sRGB for 8-bit output: a table over [0, 1] in 4096 steps,
 * interpolated (error under 0.01 of a code value). */
#define L2S_STEPS 4096
typedef struct tables {
    float s2l_8[256];
    float l2s[L2S_STEPS + 2];
    float *s2l_16; /* 65536 entries, only for 16-bit colour */
} tables;

static void tables_init(tables *t)
{
    for (int i = 0; i < 256; i++)
        t->s2l_8[i] = texres__srgb_to_linear((float)i / 255.0f);
    for (int i = 0; i <= L2S_STEPS; i++)
        t->l2s[i] = texres__linear_to_srgb((float)i / L2S_STEPS);
    t->l2s[L2S_STEPS + 1] = t->l2s[L2S_STEPS];
}

static inline float l2s_fast(const tables *t, float v)
{
    if (!(v > 0))
        return 0;
    if (v >= 1)
        return 1;
    float f = v * L2S_STEPS;
    int i = (int)f;
    float w = f - (float)i;
    return t->l2s[i] + (t->l2s[i + 1] - t->l2s[i]) * w;
}

/* ------------------------------------------------------------------ kernels */

static double sinc(double x)
{
    if (fabs(x) < 1e-9)
        return 1;
    x *= M_PI;
    return sin(x) / x;
}

static double bessel_i0(double x)
{
    double sum = 1, term = 1, q = x * x / 4;
    for (int k = 1; k < 50; k++) {
        term *= q / ((double)k * (double)k);
        sum += term;
        if (term < sum * 1e-17)
            break;
    }
    return sum;
}

static double kernel_radius(texres__resize_filter f) { return f == TEXRES__FILTER_KAISER ? 4.0 : 3.0; }

static double kernel(texres__resize_filter f, double x)
{
    double r = kernel_radius(f);
    if (fabs(x) >= r)
        return 0;
    if (f == TEXRES__FILTER_KAISER) {
        const double beta = 6.0;
        double t = x / r;
        return sinc(x) * bessel_i0(beta * sqrt(1 - t * t)) / bessel_i0(beta);
    }
    return sinc(x) * sinc(x / r);
}

/* Filter taps along one axis: output i reads `count[i]` inputs from
 * `start[i]` with weights from weights + offset[i]. */
typedef struct axis {
    int out_size;
    int *start, *count;
    size_t *offset;
    float *weights;
} axis;

static void axis_free(texres_context *ctx, axis *a)
{
    texres__free(ctx, a->start);
    texres__free(ctx, a->count);
    texres__free(ctx, a->offset);
    texres__free(ctx, a->weights);
}

/* in_size inputs (after any box of factor box) to out_size outputs; the
 * geometry is that of the original axis: output i's centre maps to
 * (i + 0.5) * in_size / out_size. */
static bool axis_make(texres_context *ctx, axis *a, int in_size, int out_size, texres__resize_filter f)
{
    double scale = (double)in_size / (double)out_size; /* > 1: shrinking */
    double support = kernel_radius(f) * (scale > 1 ? scale : 1);
    double kscale = scale > 1 ? 1 / scale : 1;
    int max_taps = (int)ceil(2 * support) + 2;
    size_t total;
    memset(a, 0, sizeof *a);
    a->out_size = out_size;
    if (!texres__mul_ok((size_t)out_size, (size_t)max_taps, &total))
        return false;
    a->start = texres__calloc(ctx, (size_t)out_size, sizeof *a->start);
    a->count = texres__calloc(ctx, (size_t)out_size, sizeof *a->count);
    a->offset = texres__calloc(ctx, (size_t)out_size, sizeof *a->offset);
    a->weights = texres__calloc(ctx, total, sizeof *a->weights);
    double *tmp = texres__calloc(ctx, (size_t)max_taps, sizeof *tmp);
    if (!a->start || !a->count || !a->offset || !a->weights || !tmp) {
        texres__free(ctx, tmp);
        axis_free(ctx, a);
        return false;
    }
    size_t off = 0;
    for (int i = 0; i < out_size; i++) {
        double centre = ((double)i + 0.5) * scale; /* in input pixel units */
        int lo = (int)floor(centre - support), hi = (int)ceil(centre + support);
        if (lo < 0)
            lo = 0;
        if (hi > in_size - 1)
            hi = in_size - 1;
        int n = 0;
        double sum = 0;
        for (int k = lo; k <= hi && n < max_taps; k++) {
            double w = kernel(f, ((double)k + 0.5 - centre) * kscale);
            tmp[n++] = w;
            sum += w;
        }
        /* trim zero taps at both ends (same-size axes become one tap) */
        int s = 0, e = n;
        while (s < e && fabs(tmp[s]) < 1e-12)
            s++;
        while (e > s && fabs(tmp[e - 1]) < 1e-12)
            e--;
        if (e == s || !(fabs(sum) > 1e-12)) { /* cannot happen with these kernels; nearest as a fallback */
            int k = (int)centre;
            a->start[i] = k < in_size ? k : in_size - 1;
            a->count[i] = 1;
            a->offset[i] = off;
            a->weights[off++] = 1;
            continue;
        }
        a->start[i] = lo + s;
        a->count[i] = e - s;
        a->offset[i] = off;
        for (int k = s; k < e; k++)
            a->weights[off++] = (float)(tmp[k] / sum);
    }
    texres__free(ctx, tmp);
    return true;
}

/* ------------------------------------------------------------------ job */

typedef struct job {
    texres_context *ctx;
    const texres__pixels *src;
    texres__pixels *dst;
    const texres__resize_options *o;
    const tables *t;
    int C;              /* channels */
    int alpha;          /* alpha channel index, or -1 */
    int bx, by;         /* box factors */
    int mid_w, mid_h;   /* after the box */
    axis ax, ay;
    float *mid;         /* mid_h rows x dst width x C, after the horizontal pass */
    atomic_int failed;
} job;

/* Source value of sample i as float in [0,1] (float images as stored). */
static inline float load(const texres__pixels *px, size_t i)
{
    switch (px->bytes_per_channel) {
    case 1:
        return (float)((const uint8_t *)px->data)[i] * (1.0f / 255.0f);
    case 2:
        return (float)((const uint16_t *)px->data)[i] * (1.0f / 65535.0f);
    default:
        return ((const float *)px->data)[i];
    }
}

/* Converts source row y into out (src width x C floats), in the filtering
 * domain of the kind. */
static void convert_row(const job *j, int y, float *out)
{
    const texres__pixels *s = j->src;
    int C = j->C, W = s->width;
    size_t base = (size_t)y * (size_t)W * (size_t)C;
    texres__resize_kind kind = j->o->kind;
    if (kind == TEXRES__RESIZE_NORMAL && C < 3)
        kind = TEXRES__RESIZE_DATA;
    if (kind == TEXRES__RESIZE_DATA || (kind == TEXRES__RESIZE_COLOR && s->bytes_per_channel == 4 && j->alpha < 0)) {
        for (size_t i = 0; i < (size_t)W * (size_t)C; i++)
            out[i] = load(s, base + i);
        return;
    }
    if (kind == TEXRES__RESIZE_COLOR) {
        const float *lut = s->bytes_per_channel == 1 ? j->t->s2l_8 : j->t->s2l_16;
        for (int x = 0; x < W; x++) {
            size_t i = base + (size_t)x * (size_t)C;
            float *o = out + (size_t)x * (size_t)C;
            for (int c = 0; c < C; c++) {
                if (c == j->alpha)
                    o[c] = load(s, i + (size_t)c);
                else if (s->bytes_per_channel == 1)
                    o[c] = lut[((const uint8_t *)s->data)[i + (size_t)c]];
                else if (s->bytes_per_channel == 2)
                    o[c] = lut[((const uint16_t *)s->data)[i + (size_t)c]];
                else
                    o[c] = load(s, i + (size_t)c);
            }
            if (j->alpha >= 0) {
                float a = o[j->alpha];
                for (int c = 0; c < C; c++)
                    if (c != j->alpha)
                        o[c] *= a;
            }
        }
        return;
    }
    /* normals */
    for (int x = 0; x < W; x++) {
        size_t i = base + (size_t)x * (size_t)C;
        float *o = out + (size_t)x * (size_t)C;
        float v[3];
        for (int c = 0; c < 3; c++)
            v[c] = s->bytes_per_channel == 4 ? load(s, i + (size_t)c) : 2.0f * load(s, i + (size_t)c) - 1.0f;
        float len = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        if (len > 1e-6f) {
            for (int c = 0; c < 3; c++)
                o[c] = v[c] / len;
        } else {
            o[0] = o[1] = 0, o[2] = 1;
        }
        for (int c = 3; c < C; c++)
            o[c] = load(s, i + (size_t)c);
    }
}

/* One intermediate row: bx*by source texels box-averaged, then filtered
 * horizontally into j->mid row my. row and acc: scratch of W*C floats. */
static void horizontal_row(job *j, int my, float *row, float *acc)
{
    int C = j->C, W = j->src->width;
    size_t n = (size_t)W * (size_t)C;
    const float *in;
    if (j->by == 1 && j->bx == 1) {
        convert_row(j, my, row);
        in = row;
    } else {
        memset(acc, 0, n * sizeof *acc);
        for (int k = 0; k < j->by; k++) {
            convert_row(j, my * j->by + k, row);
            for (size_t i = 0; i < n; i++)
                acc[i] += row[i];
        }
        /* box across x into the front of acc */
        float norm = 1.0f / (float)(j->bx * j->by);
        for (int x = 0; x < j->mid_w; x++)
            for (int c = 0; c < C; c++) {
                float s = 0;
                for (int k = 0; k < j->bx; k++)
                    s += acc[((size_t)x * (size_t)j->bx + (size_t)k) * (size_t)C + (size_t)c];
                acc[(size_t)x * (size_t)C + (size_t)c] = s * norm;
            }
        in = acc;
    }
    int w = j->dst->width;
    float *out = j->mid + (size_t)my * (size_t)w * (size_t)C;
    const axis *a = &j->ax;
    for (int x = 0; x < w; x++) {
        const float *wt = a->weights + a->offset[x];
        const float *p = in + (size_t)a->start[x] * (size_t)C;
        int cnt = a->count[x];
        float s[4] = {0, 0, 0, 0};
        switch (C) {
        case 4:
            for (int k = 0; k < cnt; k++, p += 4) {
                s[0] += p[0] * wt[k], s[1] += p[1] * wt[k];
                s[2] += p[2] * wt[k], s[3] += p[3] * wt[k];
            }
            break;
        case 3:
            for (int k = 0; k < cnt; k++, p += 3)
                s[0] += p[0] * wt[k], s[1] += p[1] * wt[k], s[2] += p[2] * wt[k];
            break;
        case 2:
            for (int k = 0; k < cnt; k++, p += 2)
                s[0] += p[0] * wt[k], s[1] += p[1] * wt[k];
            break;
        default:
            for (int k = 0; k < cnt; k++, p += 1)
                s[0] += p[0] * wt[k];
            break;
        }
        for (int c = 0; c < C; c++)
            out[(size_t)x * (size_t)C + (size_t)c] = s[c];
    }
}

static void horizontal_band(void *user, int band, int worker)
{
    (void)worker;
    job *j = user;
    size_t n = (size_t)j->src->width * (size_t)j->C;
    float *row = texres__alloc(j->ctx, n * sizeof *row), *acc = texres__alloc(j->ctx, n * sizeof *acc);
    if (!row || !acc) {
        atomic_store(&j->failed, 1);
    } else {
        int y0 = band * BAND_ROWS, y1 = y0 + BAND_ROWS < j->mid_h ? y0 + BAND_ROWS : j->mid_h;
        for (int y = y0; y < y1; y++)
            horizontal_row(j, y, row, acc);
    }
    texres__free(j->ctx, row);
    texres__free(j->ctx, acc);
}

static inline float clamp01(float v) { return v < 0 ? 0 : v > 1 ? 1 : v; }

static inline void store(texres__pixels *px, size_t i, float v)
{
    switch (px->bytes_per_channel) {
    case 1:
        ((uint8_t *)px->data)[i] = (uint8_t)lrintf(clamp01(v) * 255.0f);
        break;
    case 2:
        ((uint16_t *)px->data)[i] = (uint16_t)lrintf(clamp01(v) * 65535.0f);
        break;
    default:
        ((float *)px->data)[i] = v;
        break;
    }
}

/* Filtered values back to the stored encoding. */
static void finish_row(const job *j, int y, float *v)
{
    texres__pixels *d = j->dst;
    int C = j->C, w = d->width;
    size_t base = (size_t)y * (size_t)w * (size_t)C;
    texres__resize_kind kind = j->o->kind;
    if (kind == TEXRES__RESIZE_NORMAL && C < 3)
        kind = TEXRES__RESIZE_DATA;
    if (kind == TEXRES__RESIZE_NORMAL) {
        for (int x = 0; x < w; x++) {
            float *p = v + (size_t)x * (size_t)C;
            float len = sqrtf(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
            if (j->o->out_normal_length)
                j->o->out_normal_length[(size_t)y * (size_t)w + (size_t)x] = len > 1 ? 1 : len;
            if (len > 1e-6f) {
                for (int c = 0; c < 3; c++)
                    p[c] /= len;
            } else {
                p[0] = p[1] = 0, p[2] = 1;
            }
            for (int c = 0; c < 3; c++)
                store(d, base + (size_t)x * (size_t)C + (size_t)c,
                      d->bytes_per_channel == 4 ? p[c] : p[c] * 0.5f + 0.5f);
            for (int c = 3; c < C; c++)
                store(d, base + (size_t)x * (size_t)C + (size_t)c, p[c]);
        }
        return;
    }
    bool srgb = kind == TEXRES__RESIZE_COLOR && d->bytes_per_channel != 4;
    for (int x = 0; x < w; x++) {
        float *p = v + (size_t)x * (size_t)C;
        if (kind == TEXRES__RESIZE_COLOR && j->alpha >= 0) {
            float a = p[j->alpha];
            float inv = a > 1.0f / 65536.0f ? 1.0f / a : 0.0f;
            for (int c = 0; c < C; c++)
                if (c != j->alpha)
                    p[c] *= inv;
        }
        for (int c = 0; c < C; c++) {
            float val = p[c];
            if (srgb && c != j->alpha)
                val = d->bytes_per_channel == 1 ? l2s_fast(j->t, val) : texres__linear_to_srgb(clamp01(val));
            store(d, base + (size_t)x * (size_t)C + (size_t)c, val);
        }
    }
}

static void vertical_band(void *user, int band, int worker)
{
    (void)worker;
    job *j = user;
    int C = j->C, w = j->dst->width;
    size_t n = (size_t)w * (size_t)C;
    float *acc = texres__alloc(j->ctx, n * sizeof *acc);
    if (!acc) {
        atomic_store(&j->failed, 1);
        return;
    }
    int y0 = band * BAND_ROWS, y1 = y0 + BAND_ROWS < j->dst->height ? y0 + BAND_ROWS : j->dst->height;
    const axis *a = &j->ay;
    for (int y = y0; y < y1; y++) {
        memset(acc, 0, n * sizeof *acc);
        const float *wt = a->weights + a->offset[y];
        for (int k = 0; k < a->count[y]; k++) {
            const float *row = j->mid + (size_t)(a->start[y] + k) * n;
            float wk = wt[k];
            for (size_t i = 0; i < n; i++)
                acc[i] += row[i] * wk;
        }
        finish_row(j, y, acc);
    }
    texres__free(j->ctx, acc);
}

static void run(job *j, int count, texres__task_fn fn, const char *stage)
{
    if (j->o->serial) {
        for (int i = 0; i < count; i++)
            fn(j, i, 0);
    } else {
        texres__parallel_for(j->ctx, count, fn, j, stage);
    }
}

/* Largest factor k <= kmax that divides n. */
static int box_factor(int n, double ratio, int no_box)
{
    if (no_box || ratio < BOX_MIN_RATIO)
        return 1;
    int kmax = (int)floor(ratio / BOX_RESIDUAL);
    for (int k = kmax; k > 1; k--)
        if (n % k == 0)
            return k;
    return 1;
}

texres_result texres__resize(texres_context *ctx, const texres__pixels *src, int width, int height,
                             const texres__resize_options *opts, const char *name, texres__pixels *out)
{
    if (!ctx)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    if (!name)
        name = "image";
    static const texres__resize_options defaults = {0};
    const texres__resize_options *o = opts ? opts : &defaults;
    if (!src || !src->data || !out || src->width < 1 || src->height < 1 || src->channels < 1 || src->channels > 4)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: nothing to resize", name);
    texres__pixels dst = {.width = width,
                          .height = height,
                          .channels = src->channels,
                          .bytes_per_channel = src->bytes_per_channel,
                          .format = src->format};
    if (width < 1 || height < 1)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: target size %dx%d is empty", name, width, height);
    texres_result r = texres__pixels_alloc(ctx, &dst, name);
    if (r != TEXRES_OK)
        return r;
    tables *t = texres__alloc(ctx, sizeof *t);
    job j = {.ctx = ctx, .src = src, .dst = &dst, .o = o, .t = t, .C = src->channels};
    atomic_init(&j.failed, 0);
    if (!t)
        goto oom;
    tables_init(t);
    t->s2l_16 = NULL;
    j.alpha = o->kind == TEXRES__RESIZE_COLOR && (j.C == 2 || j.C == 4) ? j.C - 1 : -1;
    if (o->kind == TEXRES__RESIZE_COLOR && src->bytes_per_channel == 2) {
        t->s2l_16 = texres__alloc(ctx, 65536 * sizeof *t->s2l_16);
        if (!t->s2l_16)
            goto oom;
        for (int i = 0; i < 65536; i++)
            t->s2l_16[i] = texres__srgb_to_linear((float)i / 65535.0f);
    }
    j.bx = box_factor(src->width, (double)src->width / width, o->no_box);
    j.by = box_factor(src->height, (double)src->height / height, o->no_box);
    j.mid_w = src->width / j.bx;
    j.mid_h = src->height / j.by;
    if (!axis_make(ctx, &j.ax, j.mid_w, width, o->filter) || !axis_make(ctx, &j.ay, j.mid_h, height, o->filter))
        goto oom;
    size_t mid_n;
    if (!texres__mul_ok((size_t)j.mid_h, (size_t)width * (size_t)j.C, &mid_n))
        goto oom;
    j.mid = texres__alloc(ctx, mid_n * sizeof *j.mid);
    if (!j.mid)
        goto oom;
    run(&j, (j.mid_h + BAND_ROWS - 1) / BAND_ROWS, horizontal_band, "resize");
    if (atomic_load(&j.failed))
        goto oom;
    run(&j, (height + BAND_ROWS - 1) / BAND_ROWS, vertical_band, "resize");
    if (atomic_load(&j.failed))
        goto oom;
    r = TEXRES_OK;
    *out = dst;
    dst.data = NULL;
    goto done;
oom:
    r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory resizing to %dx%d", name, width, height);
done:
    texres__free(ctx, j.mid);
    axis_free(ctx, &j.ax);
    axis_free(ctx, &j.ay);
    if (t)
        texres__free(ctx, t->s2l_16);
    texres__free(ctx, t);
    texres__pixels_free(ctx, &dst);
    return r;
}
