/* Private estimate stage: per-sample texel demand (DESIGN §2), the
 * per-texture reduction (maximum or weighted percentile), and the choice of
 * a size (bias, texel scale, clamping, rounding). The pure functions here
 * are what the tests check against closed-form answers. */
#ifndef TEXRES_ESTIMATE_H
#define TEXRES_ESTIMATE_H

#include "../prepass/prepass.h"

/* Demand above this (texels per UV unit) is treated as this: it only comes
 * from UV derivatives that vanish, and no texture is that large. */
#define TEXRES__DENSITY_CAP 16777216.0

/* Histogram of log2(density) for percentiles: 64 bins an octave (1.1%
 * steps) from 2^-8 to 2^24. */
#define TEXRES__HIST_PER_OCTAVE 64
#define TEXRES__HIST_MIN_LOG2 (-8)
#define TEXRES__HIST_BINS (32 * TEXRES__HIST_PER_OCTAVE)

/* A density this little above a candidate size still takes it, so float
 * noise on an exact answer does not double the memory. */
#define TEXRES__ROUND_SLACK 1.005

/* Weights are summed as integers of 1/256 pixel, so the sums, and the
 * percentiles read from them, do not depend on the order samples arrive in
 * from the workers. */
#define TEXRES__WEIGHT_QUANTUM 256.0

typedef struct texres__accum {
    uint64_t samples;             /* samples that see the texture */
    uint64_t specular_samples;    /* of them, through mirrors or glass */
    uint64_t dense_samples;       /* of them, with a usable density */
    uint64_t weight;              /* final pixels of the dense samples, in quanta */
    double max[2];
    uint64_t *hist;               /* 2 * TEXRES__HIST_BINS weights in quanta, or NULL */
} texres__accum;

struct texres_estimate {
    texres_context *ctx;
    texres_scene *scene;
    texres_estimate_options opts; /* resolved */
    texres_estimate_stats stats;
    texres_texture_result *results;
    size_t result_count;
    float *levels;                /* first view, prepass_width*prepass_height */
};

/* Fills every zero field with its default and clamps the rest. */
texres_result texres__estimate_options_resolve(texres_context *ctx, const texres_estimate_options *in,
                                               texres_estimate_options *out);

/* Texels per UV unit needed along u and v by one sample with UV Jacobian
 * jac = (du/dx, du/dy, dv/dx, dv/dy) per final pixel, after the slot's
 * 2x2 UV transform `linear` (row-major). ref = the texture's reference size
 * (isotropic only; 1,1 when unknown). false when the Jacobian is unusable. */
bool texres__sample_density(const float jac[4], const float linear[4], texres_filter filter, const double ref[2],
                            double out[2]);

/* What the pre-pass learned about a texture's demand. */
typedef enum texres__demand {
    TEXRES__DEMAND_UNSEEN = 0,    /* no sample: opts->unseen decides */
    TEXRES__DEMAND_UNKNOWN,       /* seen, but only where no density could be measured
                                     (edge-on, UV-degenerate): nothing says it can shrink */
    TEXRES__DEMAND_MEASURED,      /* density holds it */
} texres__demand;

/* Size for one texture from its density and what it is. */
void texres__choose_size(const texres_texture_desc *tex, const double density[2], texres__demand demand, float bias,
                         const texres_estimate_options *opts, int out_size[2]);

/* The report of texres_estimate_save_report as a cJSON tree (owned by the
 * caller, NULL when out of memory): the bake adds what it wrote. */
struct cJSON *texres__report_build(const texres_estimate *est, const texres_report_timing *timing);

#endif
