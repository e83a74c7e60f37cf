/* Private image metrics behind texres_image_compare: MSE and PSNR on the
 * 8-bit scale, Gaussian-window SSIM (Wang, Bovik, Sheikh, Simoncelli 2004)
 * and the amplified difference picture. Pure functions on float planes, so
 * tests can check them against independent sums. */
#ifndef TEXRES_IMAGE_METRICS_H
#define TEXRES_IMAGE_METRICS_H

#include "../core/core.h"

/* SSIM of two w x h planes of values on [0, L] (row-major): the mean of the
 * SSIM map over the positions where the whole 11x11 window (sigma 1.5)
 * fits; planes smaller than the window use a window clipped to the image
 * and renormalized, averaged over every position. K1 = 0.01, K2 = 0.03.
 * scratch: 5 * w * h floats. */
double texres__ssim_plane(const float *a, const float *b, int w, int h, float L, float *scratch);

#endif
