/* texres render SCENE -o OUT.png [view] [--spp N] [--env MAP] [--seed S]:
 * the verification path tracer (texres_render_run) into an 8-bit PNG. */
#include "cli.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char cli_render_help[] =
    "render:\n"
    "  --spp N                  samples per pixel (default {render.spp})\n"
    "  --seed S                 random seed (default {render.seed}); same inputs and seed: same bytes\n"
    "  --env MAP.exr|MAP.hdr    lat-long environment map (default: {render.env_map})\n"
    "  --env-intensity F        environment multiplier (default {render.env_intensity})\n"
    "  --exposure F             linear multiplier before sRGB encoding (default {render.exposure})\n"
    "  --max-depth N            surface bounces (default {render.max_depth})\n"
    "  --clamp F                largest indirect sample value, 0: none (default {render.clamp_indirect})\n"
    "  --texture-filter anisotropic|trilinear|nearest\n"
    "                           texture lookups (default {render.filter}; anisotropic: up to 16 taps)\n"
    "  --footprint F            texture footprint in pixels (default {render.footprint})\n";

static void help(FILE *f)
{
    cli_help(f,
             "usage: texres render SCENE -o OUT.png [view] [options]\n"
             "\n"
             "Path-traces SCENE from the view (glTF metallic-roughness materials, punctual lights,\n"
             "an environment map; mip-mapped textures filtered by ray differentials) into an\n"
             "8-bit sRGB PNG of the view's size.\n"
             "\n"
             "%s%s%s"
             "output:\n"
             "  -o, --output OUT.png     the picture (written to a temporary name, then renamed)\n"
             "  -q, --quiet              no summary line\n"
             "  --help                   this text\n"
             "\n%s",
             cli_view_help, cli_input_help, cli_render_help, cli_exit_help);
}

int cli_parse_render_option(int argc, char **argv, int *i, texres_render_options *o)
{
    const char *opt = argv[*i];
    static const char *const with_value[] = {"--spp", "--seed", "--env", "--env-intensity", "--exposure",
                                             "--max-depth", "--clamp", "--texture-filter", "--footprint"};
    const char *val;
    int got = cli_option_value(argc, argv, i, with_value, sizeof with_value / sizeof with_value[0], &val);
    if (got <= 0)
        return got;
    long n;
    double f;
    if (!strcmp(opt, "--spp")) {
        if (!cli_parse_int(val, 1, 1 << 20, &n))
            return cli_fail(CLI_EXIT_USAGE, "--spp '%s': expected a number from 1 to 1048576", val), -1;
        o->spp = (int)n;
    } else if (!strcmp(opt, "--seed")) {
        if (!cli_parse_int(val, 0, 0x7fffffffL, &n))
            return cli_fail(CLI_EXIT_USAGE, "--seed '%s': expected a number from 0 to 2^31-1", val), -1;
        o->seed = (uint32_t)n;
    } else if (!strcmp(opt, "--env")) {
        o->env_map = val;
    } else if (!strcmp(opt, "--env-intensity") || !strcmp(opt, "--exposure")) {
        if (!cli_parse_float(val, 1e-6, 1e6, &f))
            return cli_fail(CLI_EXIT_USAGE, "%s '%s': expected a positive number", opt, val), -1;
        *(opt[2] == 'e' && opt[3] == 'n' ? &o->env_intensity : &o->exposure) = (float)f;
    } else if (!strcmp(opt, "--max-depth")) {
        if (!cli_parse_int(val, 1, 1000, &n))
            return cli_fail(CLI_EXIT_USAGE, "--max-depth '%s': expected a number from 1 to 1000", val), -1;
        o->max_depth = (int)n;
    } else if (!strcmp(opt, "--clamp")) {
        if (!cli_parse_float(val, 0, 1e30, &f))
            return cli_fail(CLI_EXIT_USAGE, "--clamp '%s': expected a number >= 0", val), -1;
        o->clamp_indirect = f > 0 ? (float)f : -1;
    } else if (!strcmp(opt, "--texture-filter")) {
        if (!strcmp(val, "anisotropic"))
            o->filter = TEXRES_RENDER_FILTER_ANISOTROPIC;
        else if (!strcmp(val, "trilinear"))
            o->filter = TEXRES_RENDER_FILTER_TRILINEAR;
        else if (!strcmp(val, "nearest"))
            o->filter = TEXRES_RENDER_FILTER_NEAREST;
        else
            return cli_fail(CLI_EXIT_USAGE, "--texture-filter '%s' is not one of: anisotropic, trilinear, nearest", val),
                   -1;
    } else if (!strcmp(opt, "--footprint")) {
        if (!cli_parse_float(val, 1e-3, 64, &f))
            return cli_fail(CLI_EXIT_USAGE, "--footprint '%s': expected a number in (0, 64]", val), -1;
        o->footprint = (float)f;
    }
    return 1;
}

int texres_cmd_render(int argc, char **argv)
{
    cli_view_args view = {.single = true};
    texres_render_options ropts = {0};
    const char *scene_path = NULL, *out_path = NULL;
    bool quiet = false;
    for (int i = 1; i < argc;) {
        int got = cli_parse_view_option(argc, argv, &i, &view, NULL); /* render does not estimate */
        if (!got)
            got = cli_parse_render_option(argc, argv, &i, &ropts);
        if (got < 0)
            return CLI_EXIT_USAGE;
        if (got)
            continue;
        const char *a = argv[i];
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            help(stdout);
            return CLI_EXIT_OK;
        } else if (!strcmp(a, "-o") || !strcmp(a, "--output")) {
            if (i + 1 >= argc)
                return cli_fail(CLI_EXIT_USAGE, "%s needs a file name", a);
            out_path = argv[i + 1];
            i += 2;
        } else if (!strcmp(a, "--quiet") || !strcmp(a, "-q")) {
            quiet = true;
            i++;
        } else {
            int c = cli_scene_arg("render", a, &scene_path, help);
            if (c != CLI_EXIT_OK)
                return c;
            i++;
        }
    }
    if (!scene_path)
        return cli_usage("no scene given");
    if (!out_path)
        return cli_usage("-o OUT.png is required");
    if ((view.camera && (!strcmp(view.camera, "all") || strchr(view.camera, ','))) || view.lookat_count > 1 ||
        view.orbit.count || view.animate)
        return cli_usage("one view at a time (--camera N or one --lookat)");
    int checked = cli_check_output("--output", out_path, ".png");
    if (checked != CLI_EXIT_OK)
        return checked;
    texres_context *ctx = NULL;
    texres_scene *scene = NULL;
    texres_view *views = NULL;
    texres_image img = {0};
    int nviews = 0, code = CLI_EXIT_OK;
    if ((code = cli_open_scene(scene_path, &view, &ctx, &scene, &views, &nviews)) != CLI_EXIT_OK)
        goto done;

    texres_render_stats st;
    texres_result r = texres_render_run(scene, &views[0], &ropts, &img, &st);
    if (r != TEXRES_OK) {
        code = r == TEXRES_ERROR_INVALID_ARGUMENT ? cli_fail(CLI_EXIT_USAGE, "%s", texres_context_error(ctx))
                                                  : cli_fail_ctx(ctx);
        goto done;
    }
    if (texres_image_save_png(ctx, out_path, &img) != TEXRES_OK) {
        code = cli_fail_ctx(ctx);
        goto done;
    }
    if (!quiet)
        fprintf(stderr, "render %dx%d, %d spp: %.2f Mrays in %.1f s (+%.1f s loading, %.0f MiB of textures)\n",
                st.width, st.height, st.spp, st.rays / 1e6, st.render_ms / 1e3, st.load_ms / 1e3,
                st.texture_bytes / 1048576.0);
done:
    texres_image_free(ctx, &img);
    free(views);
    texres_scene_release(scene);
    texres_context_release(ctx);
    return code;
}
