/* The built-in generators: their registry and parameter parsing, and the
 * implicit patterns (noise, turbulence, marble, wood, cellular, checker,
 * bricks), evaluated per texel in 64x64 tiles on the context's threads.
 * Invariants: parameters are in UV units (the picture does not depend on
 * the output size, only how finely it is sampled); every texel depends only
 * on its own uv and the parameters, so any thread count gives the same
 * bytes; detail finer than about two texels is faded to its mean, never
 * aliased (box-filtered analytically for the hard-edged patterns). */
#include "generators.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define TWO_PI 6.283185307179586

/* Means of the octave shapes over the plane, measured over 2^22 samples:
 * a faded-out octave contributes its mean, so the picture's brightness does
 * not change with the size it is sampled at. */
#define MEAN_ABS_PERLIN 0.2490
#define MEAN_ABS_SIMPLEX 0.4660
#define MEAN_RIDGED_PERLIN 0.5950
#define MEAN_RIDGED_SIMPLEX 0.3572
#define MEAN_F1 0.4293 /* min(F1, 1), jitter 1 */
#define MEAN_F2 0.6966 /* min(F2, 1) */
/* Area off the borders: borders cover about 4.8 x width of a cell. */
#define EDGE_AREA_PER_WIDTH 4.8

/* ------------------------------------------------------------------ parameter tables */

/* Each table is written once, as a list of P(type, name, default, lo, hi,
 * choices, help), and expanded twice: into the private specs (with type and
 * range) and into the public infos, so both stay static and in step. */
#define AS_SPEC(t, n, d, lo, hi, c, h) {{n, d, h}, TEXRES__P_##t, lo, hi, c},
#define AS_INFO(t, n, d, lo, hi, c, h) {n, d, h},
#define P_SEED(P) P(INT, "seed", "0", 0, 4294967295.0, NULL, "random seed; the same seed gives the same texture")
#define P_AA(P) P(INT, "aa", "1", 0, 1, NULL, "1: fade detail finer than 2 texels (anti-aliased); 0: point-sample")

/* Parameter order is the index each generator reads its values by. */
enum { N_SCALE, N_OCTAVES, N_LACUNARITY, N_GAIN, N_BASIS, N_MODE, N_CONTRAST, N_COLOR0, N_COLOR1, N_AA, N_SEED };
#define NOISE_TABLE(P, mode_default)                                                                                   \
    P(NUMBER, "scale", "4", 0.001, 1e5, NULL, "lattice cells per UV unit of the first octave")                         \
    P(INT, "octaves", "6", 1, 24, NULL, "octaves summed (those finer than 2 texels fade out)")                         \
    P(NUMBER, "lacunarity", "2", 1.01, 8, NULL, "frequency ratio between octaves")                                     \
    P(NUMBER, "gain", "0.5", 0, 1, NULL, "amplitude ratio between octaves")                                            \
    P(CHOICE, "basis", "perlin", 0, 0, "perlin|simplex", "perlin (periodic over UV when scale is whole) or simplex")   \
    P(CHOICE, "mode", mode_default, 0, 0, "fbm|turbulence|ridged", "sum of noise, of |noise|, or of (1-|noise|)^2")    \
    P(NUMBER, "contrast", "1", 0, 100, NULL, "gain around the mean before clamping to [0,1]")                          \
    P(COLOR, "color0", "0,0,0", 0, 1, NULL, "colour at 0 (sRGB r,g,b)")                                                \
    P(COLOR, "color1", "1,1,1", 0, 1, NULL, "colour at 1") P_AA(P) P_SEED(P)
#define NOISE_FBM(P) NOISE_TABLE(P, "fbm")
#define NOISE_TURB(P) NOISE_TABLE(P, "turbulence")

enum { M_SCALE, M_OCTAVES, M_STRIPES, M_WARP, M_SHARPNESS, M_COLOR0, M_COLOR1, M_AA, M_SEED };
#define MARBLE_TABLE(P)                                                                                                \
    P(NUMBER, "scale", "4", 0.001, 1e5, NULL, "turbulence cells per UV unit")                                          \
    P(INT, "octaves", "6", 1, 24, NULL, "turbulence octaves")                                                          \
    P(NUMBER, "stripes", "3", 0, 1e5, NULL, "veins per UV unit along u")                                               \
    P(NUMBER, "warp", "2", 0, 100, NULL, "turbulence displacement of the veins, in vein periods")                      \
    P(NUMBER, "sharpness", "2", 0.1, 16, NULL, "exponent making veins thinner (1: sine)")                              \
    P(COLOR, "color0", "0.30,0.27,0.26", 0, 1, NULL, "vein colour")                                                    \
    P(COLOR, "color1", "0.92,0.90,0.86", 0, 1, NULL, "stone colour") P_AA(P) P_SEED(P)

enum { W_RINGS, W_CENTER_U, W_CENTER_V, W_DISTORT, W_SCALE, W_OCTAVES, W_GRAIN, W_COLOR0, W_COLOR1, W_AA, W_SEED };
#define WOOD_TABLE(P)                                                                                                  \
    P(NUMBER, "rings", "10", 0, 1e5, NULL, "growth rings per UV unit of distance from the centre")                     \
    P(NUMBER, "center_u", "0.5", -1e3, 1e3, NULL, "u of the trunk's centre")                                           \
    P(NUMBER, "center_v", "-0.25", -1e3, 1e3, NULL, "v of the trunk's centre")                                         \
    P(NUMBER, "distort", "0.6", 0, 100, NULL, "noise displacement of the rings, in ring periods")                      \
    P(NUMBER, "scale", "3", 0.001, 1e5, NULL, "distortion noise cells per UV unit")                                    \
    P(INT, "octaves", "4", 1, 24, NULL, "distortion noise octaves")                                                    \
    P(NUMBER, "grain", "0.15", 0, 1, NULL, "amount of fine grain noise (16x the distortion's frequency)")              \
    P(COLOR, "color0", "0.36,0.20,0.09", 0, 1, NULL, "late-wood (dark) colour")                                        \
    P(COLOR, "color1", "0.76,0.55,0.33", 0, 1, NULL, "early-wood (light) colour") P_AA(P) P_SEED(P)

enum { C_SCALE, C_JITTER, C_MODE, C_WIDTH, C_COLOR0, C_COLOR1, C_AA, C_SEED };
#define CELLULAR_TABLE(P)                                                                                              \
    P(NUMBER, "scale", "8", 0.001, 1e5, NULL, "cells per UV unit (periodic over UV when whole)")                       \
    P(NUMBER, "jitter", "1", 0, 1, NULL, "how far feature points stray from the cell centres")                         \
    P(CHOICE, "mode", "f1", 0, 0, "f1|f2|edges", "distance to the nearest point, to the second nearest, or borders")  \
    P(NUMBER, "width", "0.05", 0, 1, NULL, "edges: border half-width in cell units")                                   \
    P(COLOR, "color0", "0,0,0", 0, 1, NULL, "colour at 0 (at a point / on a border)")                                  \
    P(COLOR, "color1", "1,1,1", 0, 1, NULL, "colour at 1") P_AA(P) P_SEED(P)

enum { K_SCALE, K_SCALE_V, K_COLOR0, K_COLOR1, K_AA, K_SEED };
#define CHECKER_TABLE(P)                                                                                               \
    P(NUMBER, "scale", "8", 0.001, 1e6, NULL, "squares per UV unit along u")                                           \
    P(NUMBER, "scale_v", "0", 0, 1e6, NULL, "squares per UV unit along v (0: as scale)")                               \
    P(COLOR, "color0", "0.1,0.1,0.1", 0, 1, NULL, "colour of the square at uv 0,0")                                    \
    P(COLOR, "color1", "0.9,0.9,0.9", 0, 1, NULL, "the other colour") P_AA(P) P_SEED(P)

enum { B_ROWS, B_COLUMNS, B_MORTAR, B_OFFSET, B_VARIATION, B_NOISE, B_COLOR0, B_COLOR1, B_AA, B_SEED };
#define BRICKS_TABLE(P)                                                                                                \
    P(NUMBER, "rows", "8", 0.001, 1e5, NULL, "brick rows per UV unit along v")                                         \
    P(NUMBER, "columns", "4", 0.001, 1e5, NULL, "bricks per UV unit along u")                                          \
    P(NUMBER, "mortar", "0.1", 0, 0.9, NULL, "mortar width as a fraction of the brick height")                         \
    P(NUMBER, "offset", "0.5", 0, 1, NULL, "shift of every other row, in bricks")                                      \
    P(NUMBER, "variation", "0.25", 0, 1, NULL, "random brightness change per brick")                                   \
    P(NUMBER, "noise", "0.15", 0, 1, NULL, "fine noise on the bricks")                                                 \
    P(COLOR, "color0", "0.58,0.26,0.17", 0, 1, NULL, "brick colour")                                                   \
    P(COLOR, "color1", "0.78,0.76,0.70", 0, 1, NULL, "mortar colour") P_AA(P) P_SEED(P)

#define QUILT_TABLE(P)                                                                                                 \
    P(PATH, "exemplar", "", 0, 0, NULL, "PNG to quilt from (empty: a built-in 128x128 stone exemplar)")                \
    P(INT, "patch", "32", 4, 4096, NULL, "patch side in exemplar pixels (at the reference size)")                      \
    P(INT, "overlap", "8", 1, 2048, NULL, "overlap between patches in exemplar pixels (at most patch/2)")              \
    P(NUMBER, "tolerance", "0.1", 0, 10, NULL, "take candidates within (1+tolerance) of the best overlap error")       \
    P(INT, "ref_width", "0", 0, 65536, NULL, "reference width: the exemplar is scaled by width/ref_width (0: 1)")      \
    P(INT, "ref_height", "0", 0, 65536, NULL, "reference height (0: from ref_width and the aspect)") P_SEED(P)

#define TABLES(name, table)                                                                                            \
    static const texres__pspec name##_params[] = {table(AS_SPEC)};                                                    \
    static const texres_generator_param_info name##_info[] = {table(AS_INFO)};
TABLES(noise, NOISE_FBM)
TABLES(turbulence, NOISE_TURB)
TABLES(marble, MARBLE_TABLE)
TABLES(wood, WOOD_TABLE)
TABLES(cellular, CELLULAR_TABLE)
TABLES(checker, CHECKER_TABLE)
TABLES(bricks, BRICKS_TABLE)
TABLES(quilt, QUILT_TABLE)

typedef texres_result (*run_fn)(texres_context *, const texres__pvalue *, const texres__synth_size *, float *);
static texres_result noise_run(texres_context *, const texres__pvalue *, const texres__synth_size *, float *);
static texres_result marble_run(texres_context *, const texres__pvalue *, const texres__synth_size *, float *);
static texres_result wood_run(texres_context *, const texres__pvalue *, const texres__synth_size *, float *);
static texres_result cellular_run(texres_context *, const texres__pvalue *, const texres__synth_size *, float *);
static texres_result checker_run(texres_context *, const texres__pvalue *, const texres__synth_size *, float *);
static texres_result bricks_run(texres_context *, const texres__pvalue *, const texres__synth_size *, float *);

#define COUNT(a) (int)(sizeof a / sizeof a[0])
#define ENTRY(n, summary, run) {#n, summary, n##_params, n##_info, COUNT(n##_params), run}
static const texres__generator generators[] = {
    ENTRY(noise, "fractal noise (fBm) of Perlin or simplex noise", noise_run),
    ENTRY(turbulence, "sum of |noise| over octaves (Perlin's turbulence)", noise_run),
    ENTRY(marble, "veins along u warped by turbulence", marble_run),
    ENTRY(wood, "growth rings around a trunk, distorted by noise, with grain", wood_run),
    ENTRY(cellular, "Worley cellular noise: distances to jittered feature points", cellular_run),
    ENTRY(checker, "two-colour checkerboard, box-filtered", checker_run),
    ENTRY(bricks, "running-bond bricks with mortar, per-brick tint and noise", bricks_run),
    ENTRY(quilt, "Image Quilting (Efros-Freeman 2001) from an exemplar PNG", texres__quilt_generator_run),
};
#define GENERATOR_COUNT COUNT(generators)

/* ------------------------------------------------------------------ registry */

int texres_generator_count(void) { return GENERATOR_COUNT; }

texres_result texres_generator_get(int index, texres_generator_info *out)
{
    if (index < 0 || index >= GENERATOR_COUNT || !out)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    const texres__generator *g = &generators[index];
    out->name = g->name;
    out->summary = g->summary;
    out->param_count = g->param_count;
    out->params = g->infos;
    return TEXRES_OK;
}

const texres__generator *texres__generator_find(const char *name)
{
    if (!name)
        return NULL;
    for (int i = 0; i < GENERATOR_COUNT; i++)
        if (strcmp(generators[i].name, name) == 0)
            return &generators[i];
    return NULL;
}

static bool parse_number(const char *s, double *out)
{
    if (!s || !*s)
        return false;
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    while (*end == ' ')
        end++;
    if (end == s || *end || errno == ERANGE || !isfinite(v))
        return false;
    *out = v;
    return true;
}

static const char *parse_value(const texres__pspec *p, const char *s, texres__pvalue *v)
{
    switch (p->type) {
    case TEXRES__P_NUMBER:
    case TEXRES__P_INT:
        if (!parse_number(s, &v->num))
            return "expected a number";
        if (p->type == TEXRES__P_INT && v->num != floor(v->num))
            return "expected an integer";
        if (v->num < p->lo || v->num > p->hi)
            return "out of range";
        return NULL;
    case TEXRES__P_COLOR: {
        char buf[128];
        if (!s || strlen(s) >= sizeof buf)
            return "expected r,g,b";
        memcpy(buf, s, strlen(s) + 1);
        double c[3] = {0, 0, 0};
        int n = 0;
        char *save = NULL;
        for (char *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
            while (*tok == ' ')
                tok++;
            if (n == 3 || !parse_number(tok, &c[n]) || c[n] < 0 || c[n] > 1)
                return "expected r,g,b with each in [0,1]";
            n++;
        }
        if (n == 1)
            c[1] = c[2] = c[0];
        else if (n != 3)
            return "expected r,g,b with each in [0,1]";
        for (int k = 0; k < 3; k++)
            v->color[k] = (float)c[k];
        v->num = c[0];
        return NULL;
    }
    case TEXRES__P_CHOICE: {
        if (!s)
            return "missing value";
        size_t n = strlen(s);
        int idx = 0;
        for (const char *c = p->choices; c && *c; idx++) {
            const char *bar = strchr(c, '|');
            size_t len = bar ? (size_t)(bar - c) : strlen(c);
            if (len == n && strncmp(c, s, n) == 0) {
                v->choice = idx;
                return NULL;
            }
            if (!bar)
                break;
            c = bar + 1;
        }
        return "not one of the choices";
    }
    case TEXRES__P_PATH: v->str = s ? s : ""; return NULL;
    }
    return "bad parameter";
}

texres_result texres__generator_parse(texres_context *ctx, const texres__generator *g, const texres_param *params,
                                      int count, const char *what, texres__pvalue *values)
{
    for (int i = 0; i < g->param_count; i++) {
        memset(&values[i], 0, sizeof values[i]);
        const char *why = parse_value(&g->params[i], g->params[i].info.default_value, &values[i]);
        if (why)
            return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: default of %s: %s", g->name,
                                 g->params[i].info.name, why);
    }
    if (count < 0 || (count > 0 && !params))
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: bad parameter list", what);
    for (int k = 0; k < count; k++) {
        const char *key = params[k].key, *val = params[k].value;
        int idx = -1;
        for (int i = 0; key && i < g->param_count; i++)
            if (strcmp(g->params[i].info.name, key) == 0)
                idx = i;
        if (idx < 0)
            return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT,
                                 "%s: %s has no parameter '%.64s' (see texres synth --list)", what, g->name,
                                 key ? key : "(null)");
        const char *why = parse_value(&g->params[idx], val, &values[idx]);
        if (why)
            return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: %s=%.64s: %s", what, key,
                                 val ? val : "(null)", why);
    }
    return TEXRES_OK;
}

texres_result texres__generator_run(texres_context *ctx, const char *name, const texres_param *params, int count,
                                    const texres__synth_size *size, float *out)
{
    const texres__generator *g = texres__generator_find(name);
    if (!g)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT,
                             "synth: no generator named '%.64s' (see texres synth --list)", name ? name : "(null)");
    if (size->channels < 1 || size->channels > 4)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: channels must be 1..4, not %d", g->name,
                             size->channels);
    if (size->width < 1 || size->height < 1 || (uint32_t)size->width > ctx->limits.max_image_side ||
        (uint32_t)size->height > ctx->limits.max_image_side ||
        (uint64_t)size->width * (uint64_t)size->height > ctx->limits.max_image_texels)
        return texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: size %dx%d is out of range", g->name, size->width,
                             size->height);
    texres__pvalue values[TEXRES__MAX_PARAMS];
    texres_result r = texres__generator_parse(ctx, g, params, count, g->name, values);
    if (r != TEXRES_OK)
        return r;
    return g->run(ctx, values, size, out);
}

texres_result texres_synth_run(texres_context *ctx, const char *name, const texres_param *params, int param_count,
                               int width, int height, int channels, float *out_pixels)
{
    if (!ctx)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    if (!out_pixels)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "texres_synth_run: NULL output");
    texres__synth_size size = {.width = width, .height = height, .channels = channels};
    return texres__generator_run(ctx, name, params, param_count, &size, out_pixels);
}

void texres__convert_pixel(const float *src, int sc, float *dst, int dc)
{
    float rgb[3], a = 1.0f;
    if (sc <= 2) {
        if (dc <= 2) { /* gray to gray: no round trip through the luma weights */
            dst[0] = src[0];
            if (dc == 2)
                dst[1] = sc == 2 ? src[1] : 1.0f;
            return;
        }
        rgb[0] = rgb[1] = rgb[2] = src[0];
        if (sc == 2)
            a = src[1];
    } else {
        rgb[0] = src[0], rgb[1] = src[1], rgb[2] = src[2];
        if (sc == 4)
            a = src[3];
    }
    texres__put_color(dst, dc, rgb, a);
}

/* ------------------------------------------------------------------ implicit driver */

#define TILE 64

typedef void (*eval_fn)(const void *state, double u, double v, float rgb[3]);

typedef struct implicit_job {
    const void *state;
    eval_fn eval;
    int width, height, channels, tiles_x;
    float *out;
} implicit_job;

static void implicit_tile(void *user, int index, int worker)
{
    (void)worker;
    const implicit_job *j = user;
    int x0 = (index % j->tiles_x) * TILE, y0 = (index / j->tiles_x) * TILE;
    int x1 = x0 + TILE < j->width ? x0 + TILE : j->width;
    int y1 = y0 + TILE < j->height ? y0 + TILE : j->height;
    for (int y = y0; y < y1; y++) {
        double v = (y + 0.5) / j->height;
        float *px = j->out + ((size_t)y * (size_t)j->width + (size_t)x0) * (size_t)j->channels;
        for (int x = x0; x < x1; x++, px += j->channels) {
            float rgb[3];
            j->eval(j->state, (x + 0.5) / j->width, v, rgb);
            texres__put_color(px, j->channels, rgb, 1.0f);
        }
    }
}

static texres_result implicit_run(texres_context *ctx, const char *name, const void *state, eval_fn eval,
                                  const texres__synth_size *size, float *out)
{
    int tx = (size->width + TILE - 1) / TILE, ty = (size->height + TILE - 1) / TILE;
    implicit_job job = {state, eval, size->width, size->height, size->channels, tx, out};
    if (texres__parallel_for(ctx, tx * ty, implicit_tile, &job, "synthesize"))
        return texres__error(ctx, TEXRES_ERROR_CANCELLED, "%s: cancelled", name);
    return TEXRES_OK;
}

/* Weight of detail of `freq` cycles per UV unit on `texels` texels per UV
 * unit: 1 down to 4 texels per cycle, 0 at 2 (Nyquist) and below, smooth in
 * log2 between. */
static inline double band(double freq, double texels, int aa)
{
    if (!aa || freq <= 0)
        return 1.0;
    double t = log2(texels / freq) - 1.0;
    if (t <= 0)
        return 0.0;
    if (t >= 1)
        return 1.0;
    return t * t * (3.0 - 2.0 * t);
}

static inline double clamp01(double x) { return x < 0 ? 0 : x > 1 ? 1 : x; }

static inline void mix_color(const float a[3], const float b[3], double t, float out[3])
{
    for (int k = 0; k < 3; k++)
        out[k] = (float)(a[k] + (b[k] - a[k]) * t);
}

/* The lattice period that makes an octave of frequency f tile over UV, or
 * 0 when f is not whole. */
static inline int whole_period(double f)
{
    double r = floor(f + 0.5);
    return (r >= 1 && r < 1e9 && fabs(f - r) < 1e-9 * r) ? (int)r : 0;
}

static inline double min_side(const texres__synth_size *size)
{
    /* Isotropic detail aliases first along the axis with fewer texels. */
    return size->width < size->height ? size->width : size->height;
}

/* ------------------------------------------------------------------ fractal noise */

enum { MODE_FBM, MODE_TURBULENCE, MODE_RIDGED };

typedef struct fractal {
    double scale, lacunarity, gain, texels;
    int octaves, simplex, mode, aa;
    uint32_t seed;
} fractal;

static double fractal_mean(const fractal *f)
{
    if (f->mode == MODE_FBM)
        return 0.0;
    if (f->mode == MODE_TURBULENCE)
        return f->simplex ? MEAN_ABS_SIMPLEX : MEAN_ABS_PERLIN;
    return f->simplex ? MEAN_RIDGED_SIMPLEX : MEAN_RIDGED_PERLIN;
}

/* Sum of octaves normalized by the total amplitude: fbm in about [-1,1],
 * turbulence and ridged in [0,1]. An octave finer than the band limit adds
 * its mean instead of its value. */
static double fractal_eval(const fractal *f, double u, double v)
{
    double freq = f->scale, amp = 1.0, sum = 0.0, norm = 0.0, mean = fractal_mean(f);
    for (int k = 0; k < f->octaves; k++) {
        double w = band(freq, f->texels, f->aa);
        double n = 0;
        if (w > 0) {
            uint32_t seed = texres__hash3(f->seed, (uint32_t)k, 0x6E6F6973u);
            /* Offsets keep the octaves' lattice zeros from lining up at uv 0;
             * whole offsets on a periodic lattice keep the period. */
            double ox = floor(64.0 * texres__hash_unit(seed)), oy = floor(64.0 * texres__hash_unit(seed ^ 0xA5A5u));
            ox += 0.37, oy += 0.61;
            if (f->simplex) {
                n = texres__simplex2(u * freq + ox, v * freq + oy, seed);
            } else {
                int p = whole_period(freq);
                n = texres__perlin2(u * freq + ox, v * freq + oy, p, p, seed);
            }
            if (f->mode == MODE_TURBULENCE)
                n = fabs(n);
            else if (f->mode == MODE_RIDGED)
                n = (1.0 - fabs(n)) * (1.0 - fabs(n));
        }
        sum += amp * (w * n + (1.0 - w) * mean);
        norm += amp;
        amp *= f->gain;
        freq *= f->lacunarity;
    }
    return norm > 0 ? sum / norm : 0.0;
}

static fractal fractal_make(double scale, int octaves, double lacunarity, double gain, int simplex, int mode, int aa,
                            uint32_t seed, const texres__synth_size *size)
{
    fractal f = {.scale = scale, .lacunarity = lacunarity, .gain = gain, .texels = min_side(size),
                 .octaves = octaves, .simplex = simplex, .mode = mode, .aa = aa, .seed = seed};
    return f;
}

typedef struct noise_state {
    fractal f;
    double contrast, center;
    float c0[3], c1[3];
} noise_state;

static void noise_eval(const void *st, double u, double v, float rgb[3])
{
    const noise_state *s = st;
    double n = fractal_eval(&s->f, u, v);
    /* fbm is centred on 0 and spans about [-1,1]; turbulence and ridged
     * already lie in [0,1]: contrast scales around their centre. */
    double t = s->f.mode == MODE_FBM ? 0.5 + 0.5 * s->contrast * n : s->center + s->contrast * (n - s->center);
    mix_color(s->c0, s->c1, clamp01(t), rgb);
}

static texres_result noise_run(texres_context *ctx, const texres__pvalue *p, const texres__synth_size *size,
                               float *out)
{
    noise_state s = {.contrast = p[N_CONTRAST].num};
    s.f = fractal_make(p[N_SCALE].num, (int)p[N_OCTAVES].num, p[N_LACUNARITY].num, p[N_GAIN].num,
                       p[N_BASIS].choice == 1, p[N_MODE].choice, (int)p[N_AA].num, (uint32_t)p[N_SEED].num, size);
    s.center = fractal_mean(&s.f);
    memcpy(s.c0, p[N_COLOR0].color, sizeof s.c0);
    memcpy(s.c1, p[N_COLOR1].color, sizeof s.c1);
    return implicit_run(ctx, "noise", &s, noise_eval, size, out);
}

/* ------------------------------------------------------------------ marble */

typedef struct marble_state {
    fractal f;
    double stripes, warp, sharpness, stripe_weight;
    float c0[3], c1[3];
} marble_state;

static void marble_eval(const void *st, double u, double v, float rgb[3])
{
    const marble_state *s = st;
    double n = fractal_eval(&s->f, u, v);
    double phase = s->stripes * u + s->warp * n;
    /* 0 in a vein, 1 between veins; the exponent narrows the veins. */
    double t = pow(fabs(sin(M_PI * phase)), 1.0 / s->sharpness);
    /* Veins finer than the band limit fade to about their mean. */
    t = s->stripe_weight * t + (1.0 - s->stripe_weight) * 0.75;
    mix_color(s->c0, s->c1, clamp01(t), rgb);
}

static texres_result marble_run(texres_context *ctx, const texres__pvalue *p, const texres__synth_size *size,
                                float *out)
{
    marble_state s = {.stripes = p[M_STRIPES].num, .warp = p[M_WARP].num, .sharpness = p[M_SHARPNESS].num};
    s.f = fractal_make(p[M_SCALE].num, (int)p[M_OCTAVES].num, 2.0, 0.5, 0, MODE_TURBULENCE, (int)p[M_AA].num,
                       (uint32_t)p[M_SEED].num, size);
    /* |sin(pi x)|^(1/k) has one vein per unit of phase, with harmonics up to
     * about k times that: fade by the highest that matters. */
    s.stripe_weight = band(s.stripes * s.sharpness, s.f.texels, s.f.aa);
    memcpy(s.c0, p[M_COLOR0].color, sizeof s.c0);
    memcpy(s.c1, p[M_COLOR1].color, sizeof s.c1);
    return implicit_run(ctx, "marble", &s, marble_eval, size, out);
}

/* ------------------------------------------------------------------ wood */

typedef struct wood_state {
    fractal f, grain_f;
    double rings, cu, cv, distort, grain, ring_weight;
    float c0[3], c1[3];
} wood_state;

static void wood_eval(const void *st, double u, double v, float rgb[3])
{
    const wood_state *s = st;
    double du = u - s->cu, dv = v - s->cv;
    double r = sqrt(du * du + dv * dv) * s->rings + s->distort * fractal_eval(&s->f, u, v);
    /* Ring profile: light early wood rising slowly, dark late wood. */
    double ph = r - floor(r);
    double ring = 0.5 + 0.5 * sin(TWO_PI * (ph + 0.15 * sin(TWO_PI * ph)));
    ring = s->ring_weight * ring + (1.0 - s->ring_weight) * 0.5;
    double g = s->grain > 0 ? 0.5 + 0.5 * fractal_eval(&s->grain_f, u, v) : 0.5;
    double t = ring * (1.0 - s->grain) + s->grain * g;
    mix_color(s->c0, s->c1, clamp01(t), rgb);
}

static texres_result wood_run(texres_context *ctx, const texres__pvalue *p, const texres__synth_size *size,
                              float *out)
{
    wood_state s = {.rings = p[W_RINGS].num, .cu = p[W_CENTER_U].num, .cv = p[W_CENTER_V].num,
                    .distort = p[W_DISTORT].num, .grain = p[W_GRAIN].num};
    int aa = (int)p[W_AA].num;
    uint32_t seed = (uint32_t)p[W_SEED].num;
    s.f = fractal_make(p[W_SCALE].num, (int)p[W_OCTAVES].num, 2.0, 0.5, 0, MODE_FBM, aa, seed, size);
    s.grain_f = fractal_make(p[W_SCALE].num * 16.0, 4, 2.0, 0.5, 0, MODE_FBM, aa, seed ^ 0x9A1Bu, size);
    /* The profile's second harmonic is weak; the distortion steepens rings
     * locally, hence a margin over the ring frequency. */
    s.ring_weight = band(s.rings * 1.5, s.f.texels, aa);
    memcpy(s.c0, p[W_COLOR0].color, sizeof s.c0);
    memcpy(s.c1, p[W_COLOR1].color, sizeof s.c1);
    return implicit_run(ctx, "wood", &s, wood_eval, size, out);
}

/* ------------------------------------------------------------------ cellular */

enum { CELL_F1, CELL_F2, CELL_EDGES };

typedef struct cellular_state {
    double scale, jitter, width, footprint, weight, mean;
    int period, mode;
    uint32_t seed;
    float c0[3], c1[3];
} cellular_state;

static double smoothstep(double a, double b, double x)
{
    if (b <= a)
        return x < a ? 0.0 : 1.0;
    double t = clamp01((x - a) / (b - a));
    return t * t * (3.0 - 2.0 * t);
}

static void cellular_eval(const void *st, double u, double v, float rgb[3])
{
    const cellular_state *s = st;
    double t = s->mean;
    if (s->weight > 0) {
        double f1, f2;
        texres__worley2(u * s->scale, v * s->scale, s->period, s->period, s->jitter, s->seed, &f1, &f2);
        double x = s->mode == CELL_F1 ? f1 : f2;
        /* Borders are where f2 - f1 = 0; the step is blurred over the
         * texel's footprint (in cell units), so they never alias. */
        if (s->mode == CELL_EDGES)
            x = smoothstep(s->width - s->footprint, s->width + s->footprint, 0.5 * (f2 - f1));
        t = s->weight * clamp01(x) + (1.0 - s->weight) * s->mean;
    }
    mix_color(s->c0, s->c1, t, rgb);
}

static texres_result cellular_run(texres_context *ctx, const texres__pvalue *p, const texres__synth_size *size,
                                  float *out)
{
    cellular_state s = {.scale = p[C_SCALE].num, .jitter = p[C_JITTER].num, .width = p[C_WIDTH].num,
                        .mode = p[C_MODE].choice, .seed = (uint32_t)p[C_SEED].num};
    int aa = (int)p[C_AA].num;
    s.period = whole_period(s.scale);
    s.footprint = aa ? 0.5 * s.scale / min_side(size) : 0.0;
    s.weight = band(s.scale, min_side(size), aa);
    s.mean = s.mode == CELL_F1 ? MEAN_F1 : s.mode == CELL_F2 ? MEAN_F2 : clamp01(1.0 - EDGE_AREA_PER_WIDTH * s.width);
    memcpy(s.c0, p[C_COLOR0].color, sizeof s.c0);
    memcpy(s.c1, p[C_COLOR1].color, sizeof s.c1);
    return implicit_run(ctx, "cellular", &s, cellular_eval, size, out);
}

/* ------------------------------------------------------------------ checker */

/* Measure of {x' in [0, x]: floor(x') odd}. */
static inline double odd_measure(double x)
{
    double h = floor(x * 0.5);
    double r = x - 2.0 * h; /* in [0, 2) */
    return h + (r > 1.0 ? r - 1.0 : 0.0);
}

/* Fraction of [x - w/2, x + w/2] where floor is odd: the box-filtered
 * square wave (w = 0: a point sample). */
static inline double odd_fraction(double x, double w)
{
    if (w <= 1e-12)
        return fmod(fabs(floor(x)), 2.0) != 0.0 ? 1.0 : 0.0;
    return (odd_measure(x + 0.5 * w) - odd_measure(x - 0.5 * w)) / w;
}

typedef struct checker_state {
    double su, sv, wu, wv;
    float c0[3], c1[3];
} checker_state;

static void checker_eval(const void *st, double u, double v, float rgb[3])
{
    const checker_state *s = st;
    double a = odd_fraction(u * s->su, s->wu), b = odd_fraction(v * s->sv, s->wv);
    /* The box filter is separable and the checker is the XOR of two square
     * waves, so its filtered value is exactly a(1-b) + b(1-a). */
    mix_color(s->c0, s->c1, a * (1.0 - b) + b * (1.0 - a), rgb);
}

static texres_result checker_run(texres_context *ctx, const texres__pvalue *p, const texres__synth_size *size,
                                 float *out)
{
    checker_state s = {.su = p[K_SCALE].num, .sv = p[K_SCALE_V].num > 0 ? p[K_SCALE_V].num : p[K_SCALE].num};
    int aa = (int)p[K_AA].num;
    /* The box is the texel: a texel of the 4x size is a quarter of one
     * here, so downsampling a larger checker gives exactly this one. */
    s.wu = aa ? s.su / size->width : 0.0;
    s.wv = aa ? s.sv / size->height : 0.0;
    memcpy(s.c0, p[K_COLOR0].color, sizeof s.c0);
    memcpy(s.c1, p[K_COLOR1].color, sizeof s.c1);
    return implicit_run(ctx, "checker", &s, checker_eval, size, out);
}

/* ------------------------------------------------------------------ bricks */

/* Measure of {x' in [0, x]: frac(x') < m}. */
static inline double pulse_measure(double x, double m)
{
    double f = floor(x);
    double r = x - f;
    return f * m + (r < m ? r : m);
}

/* Box-filtered indicator of frac(x) < m over a window of width w. */
static inline double pulse_fraction(double x, double m, double w)
{
    if (w <= 1e-12)
        return (x - floor(x)) < m ? 1.0 : 0.0;
    return (pulse_measure(x + 0.5 * w, m) - pulse_measure(x - 0.5 * w, m)) / w;
}

typedef struct bricks_state {
    double rows, cols, mortar_v, mortar_u, offset, variation, noise, wu, wv, var_weight;
    fractal f;
    uint32_t seed;
    float c0[3], c1[3];
} bricks_state;

static void bricks_eval(const void *st, double u, double v, float rgb[3])
{
    const bricks_state *s = st;
    double y = v * s->rows;
    double row = floor(y);
    double x = u * s->cols + s->offset * row;
    /* Mortar lines are centred on the brick boundaries; each direction is
     * box-filtered exactly, their union assuming independence. */
    double av = pulse_fraction(y + 0.5 * s->mortar_v, s->mortar_v, s->wv);
    double au = pulse_fraction(x + 0.5 * s->mortar_u, s->mortar_u, s->wu);
    double mortar = 1.0 - (1.0 - av) * (1.0 - au);
    double col = floor(x);
    uint32_t h = texres__hash3((uint32_t)(int64_t)col, (uint32_t)(int64_t)row, s->seed);
    double tint = 1.0 + s->var_weight * s->variation * (texres__hash_unit(h) - 0.5) * 2.0;
    if (s->noise > 0)
        tint += s->noise * fractal_eval(&s->f, u, v);
    float brick[3];
    for (int k = 0; k < 3; k++)
        brick[k] = (float)clamp01(s->c0[k] * tint);
    mix_color(brick, s->c1, clamp01(mortar), rgb);
}

static texres_result bricks_run(texres_context *ctx, const texres__pvalue *p, const texres__synth_size *size,
                                float *out)
{
    bricks_state s = {.rows = p[B_ROWS].num, .cols = p[B_COLUMNS].num, .offset = p[B_OFFSET].num,
                      .variation = p[B_VARIATION].num, .noise = p[B_NOISE].num, .seed = (uint32_t)p[B_SEED].num};
    int aa = (int)p[B_AA].num;
    s.mortar_v = p[B_MORTAR].num;
    /* The joints are as wide in UV as the bed lines. */
    s.mortar_u = s.mortar_v * s.cols / s.rows;
    if (s.mortar_u > 0.9)
        s.mortar_u = 0.9;
    s.wu = aa ? s.cols / size->width : 0.0;
    s.wv = aa ? s.rows / size->height : 0.0;
    double finest = s.rows > s.cols ? s.rows : s.cols;
    /* Per-brick tints are flat areas between joints: they fade when a brick
     * is under about 2 texels. */
    s.var_weight = band(finest, min_side(size), aa);
    s.f = fractal_make(finest * 4.0, 4, 2.0, 0.5, 0, MODE_FBM, aa, s.seed ^ 0xB41Cu, size);
    memcpy(s.c0, p[B_COLOR0].color, sizeof s.c0);
    memcpy(s.c1, p[B_COLOR1].color, sizeof s.c1);
    return implicit_run(ctx, "bricks", &s, bricks_eval, size, out);
}
