/* The view options every scene command shares, and the estimate options of
 * those that estimate, parsed once here so estimate, bake, render and
 * experiment agree (the grammar: cli_args.c). */
#include "cli.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char cli_view_help[] =
    "view:\n"
    "  --width W                final render width (default 1920)\n"
    "  --height H               final render height (default 1080)\n"
    "  --camera N|all           the scene's camera N (from 0), or every camera (default: camera 0,\n"
    "                           or frame the scene's bounds when it has none)\n"
    "  --lookat EX,EY,EZ,TX,TY,TZ  a camera at E looking at T\n"
    "  --up X,Y,Z               up vector for --lookat (default 0,1,0)\n"
    "  --yfov DEG               vertical field of view for --lookat or framing (default 39.6)\n";

/* The estimate's help, with the --method lines for this build (the raster
 * backend may be left out). */
#define ESTIMATE_HELP(METHOD_LINE) \
    "estimate:\n" \
    "  --prepass-scale F        pre-pass = final x F, in (0, 1] (default 0.25)\n" \
    METHOD_LINE \
    "  --filter anisotropic|isotropic\n" \
    "                           per-axis demand (default), or the paper's OpenGL LOD\n" \
    "  --bias KIND=LEVELS       mip levels finer (+) or coarser (-) for a texture kind, e.g.\n" \
    "                           normal=1 (default 0; with --mode geometric, normal and\n" \
    "                           clearcoatNormal +1)\n" \
    "  --texel-scale F          texels per final pixel (default 1)\n" \
    "  --min-size N             smallest side a texture shrinks to (default 32)\n" \
    "  --max-size N             largest side of a procedural texture (default 16384)\n" \
    "  --round mip|pow2|mult4|exact\n" \
    "                           sizes as original/2^k per axis (default), powers of two,\n" \
    "                           multiples of 4, or exact\n" \
    "  --percentile P           demand percentile over pixels, (0, 100] (default 100 = max)\n" \
    "  --unseen keep|min|cap    textures no pixel sees keep their size, shrink to --min-size,\n" \
    "                           or are cut to --unseen-size (default: cap; keep with --mode geometric)\n" \
    "  --unseen-size N          the cap for unseen textures (default 128)\n" \
    "  --max-layers N           surfaces a ray passes through (BLEND, thin glass, alpha cut-outs)\n" \
    "                           (default 8)\n" \
    "  --specular-depth N       mirror reflections and glass refractions followed (default 4;\n" \
    "                           0: none)\n" \
    "  --mirror-roughness R     metallic surfaces below are perfect mirrors (default 0.02)\n" \
    "  --glossy-roughness R     ... and below this near-specular, followed too (default 0.1)\n" \
    "sizes (docs/estimate.md):\n" \
    "  --mode target|budget|geometric|cap\n" \
    "                           least memory under a predicted picture MSE (default), least\n" \
    "                           predicted MSE in a memory budget, the paper's geometric maximum\n" \
    "                           (content-blind), or every texture capped at --cap (the blind baseline)\n" \
    "  --target-mse E           predicted MSE of the final picture, 8-bit scale (default 0.25)\n" \
    "  --budget BYTES           texture memory, K/M/G suffixes (implies --mode budget)\n" \
    "  --cap N                  texels per side for --mode cap (default 1024)\n" \
    "  --renderer mipmap|point  how the final renderer reads textures: filtered mip maps\n" \
    "                           (GPU, texres render; default), or point-sampled under a pixel\n" \
    "                           filter (Blender Cycles)\n" \
    "  --sensitivity KIND=S     pixel MSE per unit map MSE for a kind (default: measured table)\n" \
    "  --cache DIR              content-analysis cache (default $XDG_CACHE_HOME/texres or\n" \
    "                           ~/.cache/texres)\n" \
    "  --no-cache               neither read nor write the cache\n"

static const char estimate_help_raster[] = ESTIMATE_HELP(
    "  --method raytrace|raster pre-pass backend (default raytrace; raster: OpenGL through headless EGL)\n"
    "  --raster-mirrors footprint|cap|off\n"
    "                           raster: surfaces a visible mirror may show get the mirror's\n"
    "                           footprint (default), at most the screen's size, or nothing\n");
static const char estimate_help_no_raster[] = ESTIMATE_HELP(
    "  --method raytrace        pre-pass backend (raster: not built into this texres, no EGL/libepoxy)\n");

const char *cli_estimate_help_text(void)
{
    return texres_method_available(TEXRES_METHOD_RASTER) ? estimate_help_raster : estimate_help_no_raster;
}

static bool parse_floats(const char *s, float *out, int n)
{
    const char *p = s;
    for (int i = 0; i < n; i++) {
        char *end;
        double v = strtod(p, &end);
        if (end == p || !isfinite(v))
            return false;
        out[i] = (float)v;
        p = end;
        if (i < n - 1) {
            if (*p != ',')
                return false;
            p++;
        }
    }
    return *p == 0;
}

static int bad(const char *opt, const char *val, const char *want)
{
    cli_usage("%s '%s': expected %s", opt, val ? val : "", want);
    return -1;
}

/* A choice: its index, or -1 after the usage error listing the choices. */
static int choice_of(const char *opt, const char *val, const char *const *names, int n)
{
    return cli_choice(opt, val, names, n);
}

int cli_parse_view_option(int argc, char **argv, int *i, cli_view_args *v, texres_estimate_options *e)
{
    const char *opt = argv[*i];
    static const char *const view_values[] = {"--width", "--height", "--camera", "--lookat", "--up", "--yfov"};
    static const char *const estimate_values[] = {
        "--prepass-scale", "--method", "--filter", "--bias", "--texel-scale", "--min-size", "--max-size", "--round",
        "--percentile", "--unseen", "--max-layers", "--specular-depth", "--mirror-roughness", "--glossy-roughness",
        "--mode", "--target-mse", "--budget", "--cap", "--unseen-size", "--renderer", "--sensitivity", "--cache",
        "--raster-mirrors",
    };
    if (e && !strcmp(opt, "--no-cache")) {
        e->no_cache = 1;
        (*i)++;
        return 1;
    }
    const char *val;
    int got = cli_option_value(argc, argv, i, view_values, sizeof view_values / sizeof view_values[0], &val);
    if (!got && e)
        got = cli_option_value(argc, argv, i, estimate_values, sizeof estimate_values / sizeof estimate_values[0],
                               &val);
    if (got <= 0)
        return got;
    long n;
    double f;
    if (!strcmp(opt, "--width") || !strcmp(opt, "--height")) {
        if (!cli_parse_int(val, 1, 65536, &n))
            return bad(opt, val, "a size from 1 to 65536");
        *(opt[2] == 'w' ? &v->width : &v->height) = (int)n;
    } else if (!strcmp(opt, "--camera")) {
        if (strcmp(val, "all") != 0 && !cli_parse_int(val, 0, 1 << 20, &n))
            return bad(opt, val, "a camera number or 'all'");
        v->camera = val;
    } else if (!strcmp(opt, "--lookat")) {
        float q[6];
        if (!parse_floats(val, q, 6))
            return bad(opt, val, "EX,EY,EZ,TX,TY,TZ");
        memcpy(v->lookat.position, q, 3 * sizeof(float));
        memcpy(v->lookat.target, q + 3, 3 * sizeof(float));
        v->have_lookat = true;
    } else if (!strcmp(opt, "--up")) {
        if (!parse_floats(val, v->lookat.up, 3))
            return bad(opt, val, "X,Y,Z");
    } else if (!strcmp(opt, "--yfov")) {
        if (!cli_parse_float(val, 0.01, 179, &f))
            return bad(opt, val, "degrees in (0, 180)");
        v->yfov = (float)(f * M_PI / 180.0);
    } else if (!strcmp(opt, "--prepass-scale")) {
        if (!cli_parse_float(val, 1e-4, 1, &f))
            return bad(opt, val, "a number in (0, 1]");
        e->prepass_scale = (float)f;
    } else if (!strcmp(opt, "--method")) {
        static const char *const names[] = {"raytrace", "raster"};
        int k = choice_of(opt, val, names, 2);
        if (k < 0)
            return -1;
        e->method = k ? TEXRES_METHOD_RASTER : TEXRES_METHOD_RAYTRACE;
    } else if (!strcmp(opt, "--filter")) {
        static const char *const names[] = {"anisotropic", "isotropic"};
        int k = choice_of(opt, val, names, 2);
        if (k < 0)
            return -1;
        e->filter = k ? TEXRES_FILTER_ISOTROPIC : TEXRES_FILTER_ANISOTROPIC;
    } else if (!strcmp(opt, "--bias") || !strcmp(opt, "--sensitivity")) {
        bool bias = opt[2] == 'b';
        const char *eq = strchr(val, '=');
        char kind[64];
        if (!eq || eq == val || (size_t)(eq - val) >= sizeof kind)
            return bad(opt, val, bias ? "KIND=LEVELS" : "KIND=S");
        memcpy(kind, val, (size_t)(eq - val));
        kind[eq - val] = 0;
        int k = texres_kind_from_name(kind);
        if (k < 0) {
            char names[512] = "";
            for (int j = 0; j < TEXRES_KIND_COUNT; j++) {
                strncat(names, texres_kind_name((texres_kind)j), sizeof names - strlen(names) - 1);
                strncat(names, j + 1 < TEXRES_KIND_COUNT ? ", " : "", sizeof names - strlen(names) - 1);
            }
            cli_usage("%s '%s': '%s' is not one of: %s", opt, val, kind, names);
            return -1;
        }
        if (bias) {
            if (!cli_parse_float(eq + 1, -16, 16, &f))
                return bad(opt, val, "a number of mip levels in [-16, 16]");
            e->bias[k] = (float)f;
            e->bias_set |= 1u << k;
        } else {
            if (!cli_parse_float(eq + 1, 0, 1000, &f))
                return bad(opt, val, "a sensitivity in [0, 1000]");
            e->sensitivity[k] = (float)f;
            e->sensitivity_set |= 1u << k;
        }
    } else if (!strcmp(opt, "--texel-scale")) {
        if (!cli_parse_float(val, 1e-3, 64, &f))
            return bad(opt, val, "a number in (0, 64]");
        e->texel_scale = (float)f;
    } else if (!strcmp(opt, "--min-size") || !strcmp(opt, "--max-size")) {
        if (!cli_parse_int(val, 1, 65536, &n))
            return bad(opt, val, "a size from 1 to 65536");
        *(opt[3] == 'i' ? &e->min_size : &e->max_size) = (int)n;
    } else if (!strcmp(opt, "--round")) {
        static const char *const names[] = {"mip", "pow2", "mult4", "exact"};
        int k = choice_of(opt, val, names, 4);
        if (k < 0)
            return -1;
        e->round = (texres_round)(TEXRES_ROUND_MIP + k);
    } else if (!strcmp(opt, "--percentile")) {
        if (!cli_parse_float(val, 1e-6, 100, &f))
            return bad(opt, val, "a number in (0, 100]");
        e->percentile = (float)f;
    } else if (!strcmp(opt, "--unseen")) {
        static const char *const names[] = {"keep", "min", "cap"};
        int k = choice_of(opt, val, names, 3);
        if (k < 0)
            return -1;
        e->unseen = (texres_unseen)(TEXRES_UNSEEN_KEEP + k);
    } else if (!strcmp(opt, "--unseen-size") || !strcmp(opt, "--cap")) {
        if (!cli_parse_int(val, 1, 65536, &n))
            return bad(opt, val, "a size from 1 to 65536");
        *(opt[2] == 'u' ? &e->unseen_size : &e->cap) = (int)n;
        if (opt[2] == 'c' && !e->size_mode)
            e->size_mode = TEXRES_SIZE_CAP;
    } else if (!strcmp(opt, "--mode")) {
        int k = TEXRES_SIZE_GEOMETRIC;
        while (k <= TEXRES_SIZE_CAP && strcmp(val, texres_size_mode_name((texres_size_mode)k)))
            k++;
        if (k > TEXRES_SIZE_CAP)
            return bad(opt, val, "one of: target, budget, geometric, cap");
        e->size_mode = (texres_size_mode)k;
    } else if (!strcmp(opt, "--target-mse")) {
        if (!cli_parse_float(val, 1e-9, 65000, &f))
            return bad(opt, val, "an MSE above 0 (8-bit scale)");
        e->target_mse = f;
    } else if (!strcmp(opt, "--budget")) {
        char *end;
        double b = strtod(val, &end);
        double mul = 1;
        if (*end == 'K' || *end == 'k')
            mul = 1024, end++;
        else if (*end == 'M' || *end == 'm')
            mul = 1048576, end++;
        else if (*end == 'G' || *end == 'g')
            mul = 1073741824, end++;
        if (end == val || *end || !(b > 0) || !(b * mul < 1.8e19))
            return bad(opt, val, "bytes above 0, with an optional K, M or G suffix");
        e->budget_bytes = (uint64_t)(b * mul);
        e->size_mode = TEXRES_SIZE_BUDGET;
    } else if (!strcmp(opt, "--renderer")) {
        static const char *const names[] = {"mipmap", "point"};
        int k = choice_of(opt, val, names, 2);
        if (k < 0)
            return -1;
        e->renderer = k ? TEXRES_RENDERER_POINT : TEXRES_RENDERER_MIPMAP;
    } else if (!strcmp(opt, "--cache")) {
        e->cache_dir = val;
    } else if (!strcmp(opt, "--specular-depth")) {
        if (!cli_parse_int(val, 0, 64, &n))
            return bad(opt, val, "a number from 0 to 64");
        e->specular_depth = n ? (int)n : TEXRES_SPECULAR_OFF;
    } else if (!strcmp(opt, "--mirror-roughness") || !strcmp(opt, "--glossy-roughness")) {
        if (!cli_parse_float(val, 1e-6, 1, &f))
            return bad(opt, val, "a roughness in (0, 1]");
        *(opt[2] == 'm' ? &e->mirror_roughness : &e->glossy_roughness) = (float)f;
    } else if (!strcmp(opt, "--raster-mirrors")) {
        static const char *const names[] = {"footprint", "cap", "off"};
        static const texres_raster_mirrors modes[] = {TEXRES_RASTER_MIRRORS_FOOTPRINT, TEXRES_RASTER_MIRRORS_CAP,
                                                      TEXRES_RASTER_MIRRORS_OFF};
        int k = choice_of(opt, val, names, 3);
        if (k < 0)
            return -1;
        e->raster_mirrors = modes[k];
    } else if (!strcmp(opt, "--max-layers")) {
        if (!cli_parse_int(val, 1, 64, &n))
            return bad(opt, val, "a number from 1 to 64");
        e->max_layers = (int)n;
    }
    return 1;
}

int cli_make_views(const texres_scene *scene, const cli_view_args *v, texres_view **out_views, int *out_count)
{
    texres_scene_stats st;
    texres_scene_get_stats(scene, &st);
    const char *path = texres_scene_path(scene) ? texres_scene_path(scene) : "scene";
    if (v->have_lookat && v->camera)
        return cli_fail(CLI_EXIT_USAGE, "--lookat and --camera exclude each other");
    int count = 1;
    if (v->camera && !strcmp(v->camera, "all")) {
        if (st.cameras == 0)
            return cli_fail(CLI_EXIT_INPUT, "%s: --camera all, but the scene has no cameras", path);
        count = st.cameras;
    }
    texres_view *views = calloc((size_t)count, sizeof *views);
    if (!views)
        return cli_fail(CLI_EXIT_INPUT, "out of memory");
    for (int i = 0; i < count; i++) {
        texres_view *w = &views[i];
        w->width = v->width ? v->width : 1920;
        w->height = v->height ? v->height : 1080;
        w->lookat.yfov = v->yfov;
        if (v->have_lookat) {
            w->kind = TEXRES_VIEW_LOOKAT;
            w->lookat = v->lookat;
            w->lookat.yfov = v->yfov;
        } else if (v->camera && !strcmp(v->camera, "all")) {
            w->kind = TEXRES_VIEW_CAMERA;
            w->camera = i;
        } else if (v->camera) {
            long n = strtol(v->camera, NULL, 10);
            if (n >= st.cameras) {
                free(views);
                return cli_fail(CLI_EXIT_INPUT, "%s: no camera %ld (the scene has %d)", path, n, st.cameras);
            }
            w->kind = TEXRES_VIEW_CAMERA;
            w->camera = (int)n;
        } else {
            w->kind = TEXRES_VIEW_AUTO; /* the library's rule: camera 0, else framing */
        }
    }
    *out_views = views;
    *out_count = count;
    return CLI_EXIT_OK;
}

int cli_option_value(int argc, char **argv, int *i, const char *const *names, size_t count, const char **out_value)
{
    const char *opt = argv[*i];
    size_t k = 0;
    while (k < count && strcmp(opt, names[k]) != 0)
        k++;
    if (k == count)
        return 0;
    if (*i + 1 >= argc) {
        cli_fail(CLI_EXIT_USAGE, "%s needs a value", opt);
        return -1;
    }
    *out_value = argv[*i + 1];
    *i += 2;
    return 1;
}

int cli_scene_arg(const char *cmd, const char *a, const char **scene_path, void (*help)(FILE *))
{
    (void)cmd, (void)help;
    if (a[0] == '-' && a[1])
        return cli_unknown(a);
    if (*scene_path)
        return cli_usage("more than one scene ('%s' and '%s')", *scene_path, a);
    *scene_path = a;
    return CLI_EXIT_OK;
}

int cli_open_scene(const char *path, const cli_view_args *v, texres_context **out_ctx, texres_scene **out_scene,
                   texres_view **out_views, int *out_count)
{
    *out_scene = NULL;
    *out_views = NULL;
    *out_count = 0;
    if (cli_context_create(out_ctx) != TEXRES_OK) {
        *out_ctx = NULL;
        return cli_fail(CLI_EXIT_INPUT, "cannot create a context");
    }
    if (texres_scene_load(*out_ctx, path, NULL, out_scene) != TEXRES_OK)
        return cli_fail_ctx(*out_ctx);
    return cli_make_views(*out_scene, v, out_views, out_count);
}
