/* Image comparison (texres_image_compare): MSE and PSNR on the 8-bit scale
 * averaged over pixels and RGB, SSIM per channel (Wang et al. 2004) and a
 * difference picture. Invariant: the two images are never modified and the
 * result depends only on their pixels. */
#include "metrics.h"
#include "png.h"

#include <math.h>
#include <string.h>

#define SSIM_RADIUS 5 /* 11x11 window */
#define SSIM_SIGMA 1.5

/* Separable Gaussian blur of src into dst with weights renormalized over the
 * part of the window inside the image. tmp: w*h floats. */
static void blur(const float *src, float *dst, float *tmp, int w, int h, const double *k)
{
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            double s = 0, ws = 0;
            for (int d = -SSIM_RADIUS; d <= SSIM_RADIUS; d++) {
                int xx = x + d;
                if (xx < 0 || xx >= w)
                    continue;
                s += k[d + SSIM_RADIUS] * src[(size_t)y * w + xx];
                ws += k[d + SSIM_RADIUS];
            }
            tmp[(size_t)y * w + x] = (float)(s / ws);
        }
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            double s = 0, ws = 0;
            for (int d = -SSIM_RADIUS; d <= SSIM_RADIUS; d++) {
                int yy = y + d;
                if (yy < 0 || yy >= h)
                    continue;
                s += k[d + SSIM_RADIUS] * tmp[(size_t)yy * w + x];
                ws += k[d + SSIM_RADIUS];
            }
            dst[(size_t)y * w + x] = (float)(s / ws);
        }
}

double texres__ssim_plane(const float *a, const float *b, int w, int h, float L, float *scratch)
{
    double k[2 * SSIM_RADIUS + 1], ks = 0;
    for (int d = -SSIM_RADIUS; d <= SSIM_RADIUS; d++)
        ks += k[d + SSIM_RADIUS] = exp(-(double)(d * d) / (2 * SSIM_SIGMA * SSIM_SIGMA));
    for (int d = 0; d < 2 * SSIM_RADIUS + 1; d++)
        k[d] /= ks;
    size_t n = (size_t)w * (size_t)h;
    float *mu_a = scratch, *mu_b = scratch + n, *prod = scratch + 2 * n, *tmp = scratch + 3 * n,
          *out = scratch + 4 * n;
    blur(a, mu_a, tmp, w, h, k);
    blur(b, mu_b, tmp, w, h, k);
    /* E[a^2], E[b^2], E[ab] one at a time through prod, so five planes
     * suffice; out ends as sigma_a^2 + sigma_b^2, prod as E[ab]. */
    double c1 = (0.01 * L) * (0.01 * L), c2 = (0.03 * L) * (0.03 * L);
    bool valid = w >= 2 * SSIM_RADIUS + 1 && h >= 2 * SSIM_RADIUS + 1;
    for (size_t i = 0; i < n; i++)
        prod[i] = a[i] * a[i];
    blur(prod, out, tmp, w, h, k); /* E[a^2] */
    for (size_t i = 0; i < n; i++)
        out[i] = (float)((double)out[i] - (double)mu_a[i] * mu_a[i]);
    for (size_t i = 0; i < n; i++)
        prod[i] = b[i] * b[i];
    blur(prod, prod, tmp, w, h, k); /* in place is fine: blur reads src only in its first pass */
    for (size_t i = 0; i < n; i++)
        out[i] = (float)((double)out[i] + (double)prod[i] - (double)mu_b[i] * mu_b[i]);
    for (size_t i = 0; i < n; i++)
        prod[i] = a[i] * b[i];
    blur(prod, prod, tmp, w, h, k); /* E[ab] */
    double sum = 0;
    size_t count = 0;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            if (valid && (x < SSIM_RADIUS || y < SSIM_RADIUS || x >= w - SSIM_RADIUS || y >= h - SSIM_RADIUS))
                continue;
            size_t i = (size_t)y * w + x;
            double ma = mu_a[i], mb = mu_b[i];
            double sab = (double)prod[i] - ma * mb, s2 = out[i];
            sum += ((2 * ma * mb + c1) * (2 * sab + c2)) / ((ma * ma + mb * mb + c1) * (s2 + c2));
            count++;
        }
    return count ? sum / (double)count : 1.0;
}

texres_result texres_image_load_png(texres_context *ctx, const char *path, texres_image *out)
{
    if (!ctx || !path || !out)
        return ctx ? texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "texres_image_load_png: NULL argument")
                   : TEXRES_ERROR_INVALID_ARGUMENT;
    return texres__png_load(ctx, path, out);
}

void texres_image_free(texres_context *ctx, texres_image *img)
{
    if (!img)
        return;
    if (ctx)
        texres__free(ctx, img->pixels);
    memset(img, 0, sizeof *img);
}

static float rgb_at(const texres_image *im, size_t i, int c)
{
    const uint8_t *p = im->pixels + i * (size_t)im->channels;
    return im->channels >= 3 ? p[c] : p[0];
}

texres_result texres_image_compare(texres_context *ctx, const texres_image *a, const texres_image *b, float diff_scale,
                                   texres_compare_result *out, texres_image *out_diff)
{
    if (!ctx)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    if (!a || !b || !out || !a->pixels || !b->pixels)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "compare: NULL image");
    if (a->channels < 1 || a->channels > 4 || b->channels < 1 || b->channels > 4 || a->width < 1 || a->height < 1)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "compare: bad image layout");
    if (a->width != b->width || a->height != b->height)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "compare: sizes differ (%dx%d and %dx%d)", a->width,
                             a->height, b->width, b->height);
    int w = a->width, h = a->height;
    size_t n = (size_t)w * (size_t)h, bytes;
    if (!texres__mul_ok(n, 7 * sizeof(float), &bytes))
        return texres__error(ctx, TEXRES_ERROR_LIMIT, "compare: image too large");
    float *planes = texres__alloc(ctx, bytes);
    uint8_t *diff = NULL;
    if (out_diff && planes)
        diff = texres__alloc(ctx, n * 3);
    if (!planes || (out_diff && !diff)) {
        texres__free(ctx, planes);
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "compare: out of memory");
    }
    float scale = diff_scale > 0 ? diff_scale : TEXRES__DEFAULT_DIFF_SCALE;
    texres_compare_result r = {.width = w, .height = h};
    size_t differing = 0;
    for (size_t i = 0; i < n; i++) {
        bool any = false;
        for (int c = 0; c < 3; c++) {
            float va = rgb_at(a, i, c), vb = rgb_at(b, i, c);
            double d = (double)va - vb;
            r.mse_channel[c] += d * d;
            int ad = (int)fabs(d);
            if (ad > r.max_abs)
                r.max_abs = ad;
            any |= ad != 0;
            if (diff) {
                float v = (float)ad * scale;
                diff[i * 3 + (size_t)c] = (uint8_t)(v > 255 ? 255 : v + 0.5f);
            }
        }
        differing += any;
    }
    double total = 0;
    for (int c = 0; c < 3; c++) {
        r.mse_channel[c] /= (double)n;
        total += r.mse_channel[c];
    }
    r.mse = total / 3;
    r.psnr = r.mse > 0 ? 10 * log10(255.0 * 255.0 / r.mse) : INFINITY;
    r.differing = (double)differing / (double)n;
    float *pa = planes, *pb = planes + n, *scratch = planes + 2 * n;
    double ssim = 0;
    for (int c = 0; c < 3; c++) {
        for (size_t i = 0; i < n; i++) {
            pa[i] = rgb_at(a, i, c);
            pb[i] = rgb_at(b, i, c);
        }
        ssim += texres__ssim_plane(pa, pb, w, h, 255.0f, scratch);
    }
    r.ssim = ssim / 3;
    texres__free(ctx, planes);
    *out = r;
    if (out_diff)
        *out_diff = (texres_image){.width = w, .height = h, .channels = 3, .pixels = diff};
    return TEXRES_OK;
}
