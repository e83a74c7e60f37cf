/* texres compare A.png B.png [--json OUT] [--diff DIFF.png]: MSE (8-bit
 * scale), PSNR and SSIM between two pictures (texres_image_compare). */
#include "cli.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void help(FILE *f)
{
    cli_help(f, "usage: texres compare A.png B.png [--json OUT.json] [--diff DIFF.png] [--diff-scale F]\n"
               "\n"
               "Prints MSE on the 8-bit scale (mean over pixels and RGB), PSNR in dB and SSIM\n"
               "(Wang et al. 2004: 11x11 Gaussian window, sigma 1.5, per channel, averaged).\n"
               "\n"
               "  --json OUT.json          {\"mse\":..,\"psnr\":..,\"ssim\":..} (docs/report.md; psnr null for\n"
               "                           identical images)\n"
               "  --diff DIFF.png          |A - B| per channel, times --diff-scale\n"
               "  --diff-scale F           the difference picture's gain (default {compare.diff_scale})\n"
               "  --help                   this text\n"
               "\n%s", cli_exit_help);
}

int cli_write_compare_json(FILE *f, const texres_compare_result *r)
{
    char psnr[32];
    if (isfinite(r->psnr))
        snprintf(psnr, sizeof psnr, "%.4f", r->psnr);
    else
        strcpy(psnr, "null");
    return fprintf(f,
                   "{\"width\":%d,\"height\":%d,\"mse\":%.6f,\"psnr\":%s,\"ssim\":%.6f,"
                   "\"mse_rgb\":[%.6f,%.6f,%.6f],\"max_abs\":%d,\"differing\":%.6f}",
                   r->width, r->height, r->mse, psnr, r->ssim, r->mse_channel[0], r->mse_channel[1],
                   r->mse_channel[2], r->max_abs, r->differing);
}

int texres_cmd_compare(int argc, char **argv)
{
    const char *paths[2] = {NULL, NULL}, *json = NULL, *diff = NULL;
    double scale = 8;
    int npaths = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            help(stdout);
            return CLI_EXIT_OK;
        } else if (!strcmp(a, "--json") || !strcmp(a, "--diff") || !strcmp(a, "--diff-scale")) {
            if (i + 1 >= argc)
                return cli_fail(CLI_EXIT_USAGE, "%s needs a value", a);
            if (!strcmp(a, "--diff-scale")) {
                if (!cli_parse_float(argv[i + 1], 1e-3, 1e3, &scale))
                    return cli_fail(CLI_EXIT_USAGE, "--diff-scale '%s': expected a number in (0, 1000]", argv[i + 1]);
            } else {
                *(a[2] == 'j' ? &json : &diff) = argv[i + 1];
            }
            i++;
        } else if (a[0] == '-' && a[1]) {
            return cli_unknown(a);
        } else if (npaths < 2) {
            paths[npaths++] = a;
        } else {
            return cli_usage("takes two images");
        }
    }
    if (npaths != 2)
        return cli_usage("takes two images, A.png B.png");
    int checked = CLI_EXIT_OK;
    if ((json && (checked = cli_check_output("--json", json, ".json")) != CLI_EXIT_OK) ||
        (diff && (checked = cli_check_output("--diff", diff, ".png")) != CLI_EXIT_OK))
        return checked;
    texres_context *ctx = NULL;
    texres_image a = {0}, b = {0}, d = {0};
    int code = CLI_EXIT_OK;
    if (cli_context_create(&ctx) != TEXRES_OK)
        return cli_fail(CLI_EXIT_INPUT, "cannot create a context");
    if (texres_image_load_png(ctx, paths[0], &a) != TEXRES_OK || texres_image_load_png(ctx, paths[1], &b) != TEXRES_OK) {
        code = cli_fail_ctx(ctx);
        goto done;
    }
    texres_compare_result r;
    if (texres_image_compare(ctx, &a, &b, (float)scale, &r, diff ? &d : NULL) != TEXRES_OK) {
        code = cli_fail(CLI_EXIT_INPUT, "%s and %s: %s", paths[0], paths[1], texres_context_error(ctx));
        goto done;
    }
    printf("mse %.4f  psnr %s%.2f dB  ssim %.5f  (max |diff| %d, %.2f%% of pixels differ)\n", r.mse,
           isfinite(r.psnr) ? "" : "inf ", isfinite(r.psnr) ? r.psnr : 0.0, r.ssim, r.max_abs, 100 * r.differing);
    if (diff && texres_image_save_png(ctx, diff, &d) != TEXRES_OK) {
        code = cli_fail_ctx(ctx);
        goto done;
    }
    if (json) {
        char tmp[4096];
        snprintf(tmp, sizeof tmp, "%s.tmp", json);
        FILE *f = fopen(tmp, "w");
        bool ok = f && cli_write_compare_json(f, &r) > 0 && fputc('\n', f) != EOF;
        ok = f && fclose(f) == 0 && ok;
        if (!ok || rename(tmp, json) != 0) {
            remove(tmp);
            code = cli_fail(CLI_EXIT_INPUT, "%s: cannot be written", json);
        }
    }
done:
    texres_image_free(ctx, &a);
    texres_image_free(ctx, &b);
    texres_image_free(ctx, &d);
    texres_context_release(ctx);
    return code;
}
