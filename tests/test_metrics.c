/* Image metrics (texres_image_compare, texres compare): MSE and PSNR
 * against sums computed here, SSIM against a direct 11x11-window
 * implementation written out plainly here (tolerance 1e-4), SSIM = 1 for
 * identical images and lower for a blurred copy, and the CLI's JSON. */
#include "harness.h"

#include "image/metrics.h"

#include <cjson/cJSON.h>
#include <stdint.h>
#include <sys/wait.h>
#include <unistd.h>

static uint32_t lcg(uint32_t *s)
{
    *s = *s * 1664525u + 1013904223u;
    return *s >> 8;
}

/* A picture with structure: gradients, a disc, stripes and noise. */
static texres_image make_picture(int w, int h, uint32_t seed)
{
    texres_image im = {.width = w, .height = h, .channels = 3, .pixels = malloc((size_t)w * h * 3)};
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            double dx = x - w * 0.4, dy = y - h * 0.5;
            double disc = dx * dx + dy * dy < (w * 0.2) * (w * 0.2) ? 80 : 0;
            for (int c = 0; c < 3; c++) {
                double v = 40 + 120.0 * x / w + disc + 30 * sin((x + 2 * y) * 0.4 + c) + (double)(lcg(&seed) % 21) - 10;
                im.pixels[((size_t)y * w + x) * 3 + c] = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v);
            }
        }
    return im;
}

static texres_image copy_image(const texres_image *a)
{
    texres_image b = *a;
    size_t n = (size_t)a->width * a->height * a->channels;
    b.pixels = malloc(n);
    memcpy(b.pixels, a->pixels, n);
    return b;
}

static texres_image box_blur(const texres_image *a)
{
    texres_image b = copy_image(a);
    for (int y = 0; y < a->height; y++)
        for (int x = 0; x < a->width; x++)
            for (int c = 0; c < 3; c++) {
                int s = 0, n = 0;
                for (int j = -2; j <= 2; j++)
                    for (int i = -2; i <= 2; i++) {
                        int xx = x + i, yy = y + j;
                        if (xx < 0 || yy < 0 || xx >= a->width || yy >= a->height)
                            continue;
                        s += a->pixels[((size_t)yy * a->width + xx) * 3 + c];
                        n++;
                    }
                b.pixels[((size_t)y * a->width + x) * 3 + c] = (uint8_t)((s + n / 2) / n);
            }
    return b;
}

/* SSIM written out directly: at every position where the 11x11 window
 * fits, weighted means, variances and covariance, then the mean. */
static double ssim_direct(const texres_image *a, const texres_image *b, int c)
{
    double g[11], gs = 0;
    for (int i = 0; i < 11; i++)
        gs += g[i] = exp(-(double)((i - 5) * (i - 5)) / (2 * 1.5 * 1.5));
    double C1 = pow(0.01 * 255, 2), C2 = pow(0.03 * 255, 2), sum = 0;
    int count = 0;
    for (int y = 5; y < a->height - 5; y++)
        for (int x = 5; x < a->width - 5; x++) {
            double ma = 0, mb = 0, saa = 0, sbb = 0, sab = 0;
            for (int j = -5; j <= 5; j++)
                for (int i = -5; i <= 5; i++) {
                    double wgt = g[i + 5] * g[j + 5] / (gs * gs);
                    size_t k = ((size_t)(y + j) * a->width + (x + i)) * 3 + c;
                    double va = a->pixels[k], vb = b->pixels[k];
                    ma += wgt * va, mb += wgt * vb;
                    saa += wgt * va * va, sbb += wgt * vb * vb, sab += wgt * va * vb;
                }
            saa -= ma * ma, sbb -= mb * mb, sab -= ma * mb;
            sum += (2 * ma * mb + C1) * (2 * sab + C2) / ((ma * ma + mb * mb + C1) * (saa + sbb + C2));
            count++;
        }
    return sum / count;
}

static void identical_images(void)
{
    texres_context *ctx;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    texres_image a = make_picture(40, 30, 1), b = copy_image(&a);
    texres_compare_result r;
    REQUIRE(texres_image_compare(ctx, &a, &b, 0, &r, NULL) == TEXRES_OK);
    CHECK(r.mse == 0);
    CHECK(isinf(r.psnr));
    CHECK_NEAR(r.ssim, 1.0, 1e-6);
    CHECK_EQ_INT(r.max_abs, 0);
    free(a.pixels);
    free(b.pixels);
    texres_context_release(ctx);
}

static void mse_psnr_independent(void)
{
    texres_context *ctx;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    texres_image a = make_picture(57, 23, 2), b = make_picture(57, 23, 3);
    /* b with an alpha channel: ignored */
    texres_image b4 = {.width = 57, .height = 23, .channels = 4, .pixels = malloc(57 * 23 * 4)};
    for (int i = 0; i < 57 * 23; i++) {
        memcpy(b4.pixels + i * 4, b.pixels + i * 3, 3);
        b4.pixels[i * 4 + 3] = (uint8_t)i;
    }
    double se = 0;
    for (int i = 0; i < 57 * 23 * 3; i++) {
        double d = (double)a.pixels[i] - b.pixels[i];
        se += d * d;
    }
    double mse = se / (57 * 23 * 3), psnr = 10 * log10(255.0 * 255.0 / mse);
    texres_compare_result r;
    texres_image diff = {0};
    REQUIRE(texres_image_compare(ctx, &a, &b4, 4, &r, &diff) == TEXRES_OK);
    CHECK_NEAR(r.mse, mse, 1e-9);
    CHECK_NEAR(r.psnr, psnr, 1e-9);
    CHECK_EQ_INT(diff.width, 57);
    CHECK_EQ_INT(diff.channels, 3);
    int d0 = abs((int)a.pixels[5] - (int)b.pixels[5]) * 4;
    CHECK_EQ_INT(diff.pixels[5], d0 > 255 ? 255 : d0);
    texres_image_free(ctx, &diff);
    /* sizes must agree */
    texres_image small = make_picture(10, 10, 4);
    CHECK(texres_image_compare(ctx, &a, &small, 0, &r, NULL) == TEXRES_ERROR_INVALID_ARGUMENT);
    free(a.pixels);
    free(b.pixels);
    free(b4.pixels);
    free(small.pixels);
    texres_context_release(ctx);
}

static void ssim_matches_direct_formula(void)
{
    texres_context *ctx;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    texres_image a = make_picture(48, 36, 5), b = box_blur(&a);
    for (int i = 0; i < 48 * 36 * 3; i += 7) /* and some noise */
        b.pixels[i] = (uint8_t)(b.pixels[i] ^ 0x15);
    texres_compare_result r;
    REQUIRE(texres_image_compare(ctx, &a, &b, 0, &r, NULL) == TEXRES_OK);
    double expect = (ssim_direct(&a, &b, 0) + ssim_direct(&a, &b, 1) + ssim_direct(&a, &b, 2)) / 3;
    CHECK_NEAR(r.ssim, expect, 1e-4);
    texres_compare_result r2;
    REQUIRE(texres_image_compare(ctx, &b, &a, 0, &r2, NULL) == TEXRES_OK);
    CHECK_NEAR(r2.ssim, r.ssim, 1e-6); /* symmetric (float planes) */
    free(a.pixels);
    free(b.pixels);
    texres_context_release(ctx);
}

static void ssim_drops_for_blur(void)
{
    texres_context *ctx;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    texres_image a = make_picture(64, 64, 6), b = box_blur(&a), c = box_blur(&b);
    texres_compare_result rb, rc;
    REQUIRE(texres_image_compare(ctx, &a, &b, 0, &rb, NULL) == TEXRES_OK);
    REQUIRE(texres_image_compare(ctx, &a, &c, 0, &rc, NULL) == TEXRES_OK);
    fprintf(stderr, "ssim blurred %.4f, blurred twice %.4f\n", rb.ssim, rc.ssim);
    CHECK(rb.ssim < 0.95 && rb.ssim > 0);
    CHECK(rc.ssim < rb.ssim);
    /* a small image (under the window) still works, and is 1 for itself */
    texres_image s = make_picture(6, 5, 7), s2 = copy_image(&s);
    REQUIRE(texres_image_compare(ctx, &s, &s2, 0, &rb, NULL) == TEXRES_OK);
    CHECK_NEAR(rb.ssim, 1.0, 1e-6);
    free(a.pixels);
    free(b.pixels);
    free(c.pixels);
    free(s.pixels);
    free(s2.pixels);
    texres_context_release(ctx);
}

static int run_cmd(const char *cmd)
{
    int st = system(cmd);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static void compare_cli(void)
{
    char dir[] = "/tmp/texres-metrics-XXXXXX";
    REQUIRE(mkdtemp(dir) != NULL);
    texres_context *ctx;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    texres_image a = make_picture(40, 30, 8), b = box_blur(&a), c = make_picture(20, 20, 9);
    char pa[256], pb[256], pc[256], js[256], df[256], cmd[2048];
    snprintf(pa, sizeof pa, "%s/a.png", dir);
    snprintf(pb, sizeof pb, "%s/b.png", dir);
    snprintf(pc, sizeof pc, "%s/c.png", dir);
    snprintf(js, sizeof js, "%s/r.json", dir);
    snprintf(df, sizeof df, "%s/d.png", dir);
    REQUIRE(texres_image_save_png(ctx, pa, &a) == TEXRES_OK);
    REQUIRE(texres_image_save_png(ctx, pb, &b) == TEXRES_OK);
    REQUIRE(texres_image_save_png(ctx, pc, &c) == TEXRES_OK);
    texres_compare_result r;
    REQUIRE(texres_image_compare(ctx, &a, &b, 0, &r, NULL) == TEXRES_OK);
    snprintf(cmd, sizeof cmd, "'%s' compare '%s' '%s' --json '%s' --diff '%s' >/dev/null", TEXRES_CLI, pa, pb, js, df);
    CHECK_EQ_INT(run_cmd(cmd), 0);
    FILE *f = fopen(js, "r");
    REQUIRE(f);
    char buf[4096];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    buf[n] = 0;
    fclose(f);
    cJSON *j = cJSON_Parse(buf);
    REQUIRE(j);
    CHECK_NEAR(cJSON_GetObjectItem(j, "mse")->valuedouble, r.mse, 1e-5);
    CHECK_NEAR(cJSON_GetObjectItem(j, "psnr")->valuedouble, r.psnr, 1e-3);
    CHECK_NEAR(cJSON_GetObjectItem(j, "ssim")->valuedouble, r.ssim, 1e-5);
    cJSON_Delete(j);
    texres_image d = {0};
    CHECK(texres_image_load_png(ctx, df, &d) == TEXRES_OK);
    CHECK_EQ_INT(d.width, 40);
    texres_image_free(ctx, &d);
    /* identical: psnr null */
    snprintf(cmd, sizeof cmd, "'%s' compare '%s' '%s' --json '%s' >/dev/null", TEXRES_CLI, pa, pa, js);
    CHECK_EQ_INT(run_cmd(cmd), 0);
    f = fopen(js, "r");
    REQUIRE(f);
    n = fread(buf, 1, sizeof buf - 1, f);
    buf[n] = 0;
    fclose(f);
    CHECK(strstr(buf, "\"psnr\":null") != NULL);
    /* different sizes: bad input; one image: bad usage */
    snprintf(cmd, sizeof cmd, "'%s' compare '%s' '%s' 2>/dev/null", TEXRES_CLI, pa, pc);
    CHECK_EQ_INT(run_cmd(cmd), 1);
    snprintf(cmd, sizeof cmd, "'%s' compare '%s' 2>/dev/null", TEXRES_CLI, pa);
    CHECK_EQ_INT(run_cmd(cmd), 2);
    free(a.pixels);
    free(b.pixels);
    free(c.pixels);
    texres_context_release(ctx);
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    CHECK_EQ_INT(run_cmd(cmd), 0);
}

TEST_MAIN(TEST_CASE(identical_images), TEST_CASE(mse_psnr_independent), TEST_CASE(ssim_matches_direct_formula),
          TEST_CASE(ssim_drops_for_blur), TEST_CASE(compare_cli))
