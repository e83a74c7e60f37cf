/* texres estimate SCENE [view] [options] [--json OUT] [--heatmap OUT.png]:
 * the per-texture table on stdout, the JSON report, the heatmap. */
#include "cli.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static void help(FILE *f)
{
    cli_help(f,
            "usage: texres estimate SCENE [view] [options] [--json OUT.json] [--heatmap OUT.png]\n"
            "\n"
            "Runs a pre-pass of SCENE (.gltf, .glb, or anything assimp reads) from the view and\n"
            "prints, per texture, the size it needs at the final resolution.\n"
            "\n"
            "%s%s%s%s"
            "output:\n"
            "  --json OUT.json          the JSON report (docs/report.md), written to a temporary name, then renamed\n"
            "  --heatmap OUT.png        per pre-pass pixel, how many mip levels coarser than the\n"
            "                           chosen size the pixel could take: red 0, yellow 1, green 2,\n"
            "                           cyan 3, blue 4, violet 5+; magenta where the chosen size is\n"
            "                           below the pixel's need; grey: no texture (legend in the picture)\n"
            "  --heatmap-texture ID     the heatmap of texture ID alone (default: the most demanding\n"
            "                           texture per pixel)\n"
            "  -q, --quiet              no table\n"
            "  --help                   this text\n"
            "\n%s",
            cli_view_help, cli_input_help, cli_views_help, cli_estimate_help, cli_exit_help);
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

/* Level -> colour: red 0, yellow 1, green 2, cyan 3, blue 4, violet 5+. */
static void level_colour(float l, uint8_t rgb[3])
{
    if (isnan(l)) {
        rgb[0] = rgb[1] = rgb[2] = 40;
        return;
    }
    if (l < -0.25f) {
        rgb[0] = 255, rgb[1] = 0, rgb[2] = 255;
        return;
    }
    static const float stops[6][3] = {{230, 30, 30}, {240, 220, 30}, {40, 200, 60}, {30, 200, 220}, {40, 60, 230},
                                      {120, 40, 160}};
    float x = l < 0 ? 0 : l > 5 ? 5 : l;
    int i = (int)x;
    if (i >= 5)
        i = 4;
    float t = x - (float)i;
    for (int c = 0; c < 3; c++)
        rgb[c] = (uint8_t)lrintf(stops[i][c] * (1 - t) + stops[i + 1][c] * t);
}

/* A strip under the picture: a swatch per level 0..5+, '<' (the chosen size
 * is below the need) and '-' (no texture), each with its label. */
static void draw_legend(uint8_t *px, int w, int y0, int strip)
{
    static const float levels[] = {0, 1, 2, 3, 4, 5, -1, NAN};
    static const char *const labels[] = {"0", "1", "2", "3", "4", "5+", "<", "-"};
    int scale = strip >= 24 ? 2 : 1, cell = w / 8;
    for (int i = 0; i < 8; i++) {
        uint8_t rgb[3];
        level_colour(levels[i], rgb);
        for (int y = y0 + 2; y < y0 + strip - 2; y++)
            for (int x = i * cell + 2; x < i * cell + cell / 2; x++)
                memcpy(px + 3 * ((size_t)y * w + x), rgb, 3);
        cli_draw_text(px, w, y0 + strip, i * cell + cell / 2 + 2, y0 + (strip - 5 * scale) / 2, labels[i], scale);
    }
}

static int write_heatmap(texres_context *ctx, const texres_estimate *est, const char *path)
{
    texres_estimate_stats st;
    texres_estimate_get_stats(est, &st);
    size_t n = (size_t)st.prepass_width * (size_t)st.prepass_height;
    int strip = st.prepass_height >= 200 ? 28 : 14;
    float *levels = malloc(n * sizeof *levels);
    uint8_t *px = calloc(n + (size_t)st.prepass_width * (size_t)strip, 3);
    int code = CLI_EXIT_OK;
    if (!levels || !px) {
        code = cli_fail(CLI_EXIT_INPUT, "%s: out of memory", path);
        goto done;
    }
    if (texres_estimate_get_levels(est, levels, n) != TEXRES_OK) {
        code = cli_fail_ctx(ctx);
        goto done;
    }
    for (size_t i = 0; i < n; i++)
        level_colour(levels[i], px + 3 * i);
    draw_legend(px, st.prepass_width, st.prepass_height, strip);
    texres_image img = {.width = st.prepass_width, .height = st.prepass_height + strip, .channels = 3, .pixels = px};
    if (texres_image_save_png(ctx, path, &img) != TEXRES_OK)
        code = cli_fail_ctx(ctx);
done:
    free(levels);
    free(px);
    return code;
}

int texres_cmd_estimate(int argc, char **argv)
{
    double t0 = now_ms();
    cli_view_args view = {0};
    texres_estimate_options eopts = {0};
    const char *scene_path = NULL, *json = NULL, *heatmap = NULL;
    bool quiet = false;
    for (int i = 1; i < argc;) {
        int got = cli_parse_view_option(argc, argv, &i, &view, &eopts);
        if (got < 0)
            return CLI_EXIT_USAGE;
        if (got)
            continue;
        const char *a = argv[i];
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            help(stdout);
            return CLI_EXIT_OK;
        } else if (!strcmp(a, "--json") || !strcmp(a, "--heatmap")) {
            if (i + 1 >= argc)
                return cli_fail(CLI_EXIT_USAGE, "%s needs a file name", a);
            *(a[2] == 'j' ? &json : &heatmap) = argv[i + 1];
            i += 2;
        } else if (!strcmp(a, "--heatmap-texture")) {
            long id;
            if (i + 1 >= argc || !cli_parse_int(argv[i + 1], 0, 1 << 24, &id))
                return cli_usage("--heatmap-texture needs a texture id (from 0)");
            eopts.levels_texture = (int)id + 1;
            i += 2;
        } else if (!strcmp(a, "--quiet") || !strcmp(a, "-q")) {
            quiet = true;
            i++;
        } else {
            int c = cli_scene_arg("estimate", a, &scene_path, help);
            if (c != CLI_EXIT_OK)
                return c;
            i++;
        }
    }
    if (!scene_path)
        return cli_usage("no scene given");
    int checked = CLI_EXIT_OK;
    if ((json && (checked = cli_check_output("--json", json, ".json")) != CLI_EXIT_OK) ||
        (heatmap && (checked = cli_check_output("--heatmap", heatmap, ".png")) != CLI_EXIT_OK))
        return checked;

    texres_context *ctx = NULL;
    texres_scene *scene = NULL;
    texres_estimate *est = NULL;
    texres_view *views = NULL;
    int nviews = 0, code = CLI_EXIT_OK;
    if ((code = cli_open_scene(scene_path, &view, &ctx, &scene, &views, &nviews)) != CLI_EXIT_OK)
        goto done;
    double t_load = now_ms() - t0;

    eopts.keep_levels = heatmap != NULL;
    texres_result r = texres_estimate_run(scene, views, nviews, &eopts, &est);
    if (r != TEXRES_OK) {
        code = r == TEXRES_ERROR_INVALID_ARGUMENT || r == TEXRES_ERROR_UNSUPPORTED
                   ? cli_fail(CLI_EXIT_USAGE, "%s", texres_context_error(ctx))
                   : cli_fail_ctx(ctx);
        goto done;
    }
    if (!quiet)
        cli_print_table(est);
    if (heatmap && (code = write_heatmap(ctx, est, heatmap)) != CLI_EXIT_OK)
        goto done;
    if (json) {
        texres_report_timing timing = {.load_ms = t_load, .total_ms = now_ms() - t0};
        if (texres_estimate_save_report(est, json, &timing) != TEXRES_OK) {
            code = cli_fail_ctx(ctx);
        }
    }
done:
    free(views);
    texres_estimate_release(est);
    texres_scene_release(scene);
    texres_context_release(ctx);
    return code;
}
