/* Private registry of the built-in generators (implicit patterns and Image
 * Quilting), their parameter tables and the noise primitives they share.
 * Invariant: a generator only ever sees parameter values that parsed and are
 * in range, one per entry of its table (defaults filled in). */
#ifndef TEXRES_TEXTURE_GENERATORS_H
#define TEXRES_TEXTURE_GENERATORS_H

#include "../core/core.h"

typedef enum texres__ptype {
    TEXRES__P_NUMBER = 0, /* a finite number in [lo, hi] */
    TEXRES__P_INT,        /* an integer in [lo, hi] */
    TEXRES__P_COLOR,      /* "r,g,b" or "g", sRGB in [0,1] */
    TEXRES__P_CHOICE,     /* one of the '|'-separated names in choices */
    TEXRES__P_PATH,       /* a file (not opened when parsed) */
} texres__ptype;

typedef struct texres__pspec {
    texres_generator_param_info info;
    texres__ptype type;
    double lo, hi;
    const char *choices;
} texres__pspec;

typedef struct texres__pvalue {
    double num;          /* NUMBER, INT (exact), COLOR: its first component */
    float color[3];      /* COLOR */
    int choice;          /* CHOICE: index in choices */
    const char *str;     /* PATH: points into the caller's params or the default */
} texres__pvalue;

#define TEXRES__MAX_PARAMS 24

/* The size a generator is asked for, and the texture's reference size (the
 * artist's, 0 x 0: the same as the output). Implicit generators ignore the
 * reference (their parameters are in UV units); quilting scales its
 * exemplar by output/reference so the texture looks the same at any size. */
typedef struct texres__synth_size {
    int width, height, channels;
    int ref_width, ref_height;
} texres__synth_size;

typedef struct texres__generator {
    const char *name, *summary;
    const texres__pspec *params;
    const texres_generator_param_info *infos; /* the same table, public half */
    int param_count;
    texres_result (*run)(texres_context *ctx, const texres__pvalue *values, const texres__synth_size *size,
                         float *out);
} texres__generator;

/* NULL when there is no generator of that name. */
const texres__generator *texres__generator_find(const char *name);
/* Parses params (keys may repeat: the last wins) against g's table into
 * values[g->param_count]; unknown keys and bad values are
 * INVALID_ARGUMENT errors "<what>: <key>: <why>". */
texres_result texres__generator_parse(texres_context *ctx, const texres__generator *g, const texres_param *params,
                                      int count, const char *what, texres__pvalue *values);
/* Parses and runs: the checked entry point behind texres_synth_run and the
 * bake. size->channels 1..4. */
texres_result texres__generator_run(texres_context *ctx, const char *name, const texres_param *params, int count,
                                    const texres__synth_size *size, float *out);

/* ---- shared helpers */

/* Writes sRGB colour rgb (and alpha a) as `channels` values: 1 luma
 * (Rec. 709 weights on the encoded values), 2 luma+alpha, 3 RGB, 4 RGBA. */
static inline void texres__put_color(float *px, int channels, const float rgb[3], float a)
{
    switch (channels) {
    case 1: px[0] = 0.2126f * rgb[0] + 0.7152f * rgb[1] + 0.0722f * rgb[2]; break;
    case 2:
        px[0] = 0.2126f * rgb[0] + 0.7152f * rgb[1] + 0.0722f * rgb[2];
        px[1] = a;
        break;
    case 3: px[0] = rgb[0], px[1] = rgb[1], px[2] = rgb[2]; break;
    default: px[0] = rgb[0], px[1] = rgb[1], px[2] = rgb[2], px[3] = a; break;
    }
}

/* Converts one pixel of sc channels to dc channels (gray is replicated, RGB
 * to gray by luma, missing alpha is 1). */
void texres__convert_pixel(const float *src, int sc, float *dst, int dc);

/* Stable 32-bit hash of three integers (seeds from texel/cell ids). */
static inline uint32_t texres__hash3(uint32_t a, uint32_t b, uint32_t c)
{
    uint32_t h = c * 0x9E3779B9u;
    h ^= b + 0x7F4A7C15u + (h << 6) + (h >> 2);
    h ^= a + 0x85EBCA6Bu + (h << 6) + (h >> 2);
    h ^= h >> 16;
    h *= 0x7FEB352Du;
    h ^= h >> 15;
    h *= 0x846CA68Bu;
    h ^= h >> 16;
    return h;
}
/* Uniform in [0,1) from a hash. */
static inline double texres__hash_unit(uint32_t h) { return (h >> 8) * (1.0 / 16777216.0); }

/* Gradient noise in about [-1, 1] on a unit lattice. period_x/period_y > 0
 * make it periodic (lattice coordinates taken modulo the period). */
double texres__perlin2(double x, double y, int period_x, int period_y, uint32_t seed);
/* Simplex noise in about [-1, 1] (not periodic). */
double texres__simplex2(double x, double y, uint32_t seed);
/* Worley: distances to the nearest and second-nearest feature point, one
 * point per unit cell jittered by `jitter` in [0,1]; periodic when period > 0. */
void texres__worley2(double x, double y, int period_x, int period_y, double jitter, uint32_t seed, double *f1,
                     double *f2);

/* Image Quilting (generators.c registers it as "quilt"; quilt.c). */
texres_result texres__quilt_generator_run(texres_context *ctx, const texres__pvalue *values,
                                          const texres__synth_size *size, float *out);

/* Quilting on an exemplar in memory, for tests and benchmarks: exemplar is
 * ew x eh x ec floats in [0,1] interleaved; out gets w x h x ec. patch and
 * overlap in exemplar pixels; tolerance: candidates within (1+tolerance) of
 * the best are taken at random. out_patch_id (w*h ints, may be NULL) gets the
 * index of the patch that each output pixel came from. */
typedef struct texres__quilt_options {
    int patch, overlap;        /* along x */
    int patch_h, overlap_h;    /* along y; 0: as along x */
    double tolerance;
    uint32_t seed;
    int no_cut;     /* tests: keep the overlap of the newer patch whole (no boundary cut) */
    int no_search;  /* tests: random patches, no overlap matching */
} texres__quilt_options;
texres_result texres__quilt(texres_context *ctx, const float *exemplar, int ew, int eh, int ec,
                            const texres__quilt_options *opts, int w, int h, float *out, int *out_patch_id);

#endif
