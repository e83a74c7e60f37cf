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
    "  --width W                final render width (default {view.width})\n"
    "  --height H               final render height (default {view.height})\n"
    "  --camera N|N,M,..|all    the scene's camera N (from 0), a list, or every camera (default:\n"
    "                           camera 0, or frame the scene's bounds when it has none)\n"
    "  --lookat EX,EY,EZ,TX,TY,TZ  a camera at E looking at T; repeat for more views\n"
    "  --up X,Y,Z               up vector for --lookat (default {camera.up})\n"
    "  --yfov DEG               vertical field of view for --lookat, --orbit or framing (default {camera.yfov:deg})\n";

const char cli_views_help[] =
    "many views (one texture set for all of them):\n"
    "  --frames N               animated cameras (glTF animations on the camera's node or its\n"
    "                           parents): N frames over the clip (or --time), ends included\n"
    "  --fps F                  ... or one frame every 1/F s (default {frames.fps} when --time alone)\n"
    "  --time T0:T1             the animation's time range in seconds (default: the whole clip)\n"
    "  --orbit N                N more views on a sphere around the scene's bounds, looking at\n"
    "                           their centre (a product viewer's orbit)\n"
    "  --orbit-elevation A:B    degrees above the horizon, climbing from A to B (default {orbit.elevation_min}:{orbit.elevation_max}, a ring)\n";

/* The estimate's help, with the --method lines for this build (the raster
 * backend may be left out). */
#define ESTIMATE_HELP(METHOD_LINE) \
    "estimate:\n" \
    "  --prepass-scale F        pre-pass = final x F, in (0, 1] (default {estimate.prepass_scale})\n" \
    METHOD_LINE \
    "  --filter anisotropic|isotropic\n" \
    "                           per-axis demand (anisotropic), or the paper's OpenGL LOD\n" \
    "                           (default {estimate.filter})\n" \
    "  --bias KIND=LEVELS       mip levels finer (+) or coarser (-) for a texture kind, e.g.\n" \
    "                           normal=1 (default {estimate.bias}; with --mode geometric:\n" \
    "                           {geometric.bias})\n" \
    "  --texel-scale F          texels per final pixel (default {estimate.texel_scale})\n" \
    "  --min-size N             smallest side a texture shrinks to (default {estimate.min_size})\n" \
    "  --max-size N             largest side of a procedural texture (default {estimate.max_size})\n" \
    "  --round mip|pow2|mult4|exact\n" \
    "                           sizes as original/2^k per axis (mip), powers of two,\n" \
    "                           multiples of 4, or exact (default {estimate.round})\n" \
    "  --percentile P           demand percentile over pixels, (0, 100] (default {estimate.percentile}; 100 = max)\n" \
    "  --unseen keep|min|cap    textures no pixel sees keep their size, shrink to --min-size,\n" \
    "                           or are cut to --unseen-size (default {estimate.unseen}; {geometric.unseen} with --mode geometric)\n" \
    "  --unseen-size N          the cap for unseen textures (default {estimate.unseen_size})\n" \
    "  --max-layers N           surfaces a ray passes through (BLEND, thin glass, alpha cut-outs)\n" \
    "                           (default {estimate.max_layers})\n" \
    "  --specular-depth N       mirror reflections and glass refractions followed (default\n" \
    "                           {estimate.specular_depth}; 0: none)\n" \
    "  --mirror-roughness R     metallic surfaces below are perfect mirrors (default {estimate.mirror_roughness})\n" \
    "  --glossy-roughness R     ... and below this near-specular, followed too (default {estimate.glossy_roughness})\n" \
    "sizes (docs/estimate.md):\n" \
    "  --mode target|budget|geometric|cap\n" \
    "                           least memory under a predicted picture MSE (target), least\n" \
    "                           predicted MSE in a memory budget, the paper's geometric maximum\n" \
    "                           (content-blind), or every texture capped at --cap (the blind baseline)\n" \
    "                           (default {estimate.size_mode})\n" \
    "  --target-mse E           predicted MSE of the final picture, 8-bit scale (default {estimate.target_mse})\n" \
    "  --budget BYTES           texture memory, K/M/G suffixes (implies --mode budget)\n" \
    "  --cap N                  texels per side for --mode cap (default {estimate.cap})\n" \
    "  --size-steps 1|2         sizes per octave for target and budget: 1, mip levels of the\n" \
    "                           original only; 2, also halfway (side / sqrt 2, half the texels)\n" \
    "                           (default {estimate.size_steps})\n" \
    "  --renderer point|mipmap  how the final renderer reads textures: point-sampled under a\n" \
    "                           pixel filter (Blender Cycles, most path tracers; the safe side\n" \
    "                           for both), or filtered mip maps (GPU rasterizers, texture\n" \
    "                           caches, texres render) (default {estimate.renderer})\n" \
    "  --sensitivity KIND=S     pixel MSE per unit map MSE for a kind (default: measured table)\n" \
    "  --no-albedo-pass         count the full render's error alone, not also a quarter of the\n" \
    "                           diffuse-colour pass's (the guide denoisers read)\n" \
    "  --cache DIR              content-analysis and alpha-mask cache (default\n" \
    "                           {estimate.cache_dir})\n" \
    "  --no-cache               neither read nor write the cache\n"

#define METHOD_HELP(RASTER) \
    "  --method raytrace|raster pre-pass backend (default {estimate.method}; raster: " RASTER ")\n" \
    "  --raster-mirrors footprint|cap|off\n" \
    "                           raster: surfaces a visible mirror may show get the mirror's\n" \
    "                           footprint, at most the screen's size, or nothing (default\n" \
    "                           {estimate.raster_mirrors})\n"
static const char estimate_help_raster[] = ESTIMATE_HELP(METHOD_HELP("OpenGL through headless EGL"));
static const char estimate_help_no_raster[] =
    ESTIMATE_HELP(METHOD_HELP("not built into this texres, no EGL/libepoxy"));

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

/* Parses "N" or "N,M,..." (each in [0, 2^20]) into out (room for cap; NULL
 * to check only); returns the count, 0 on junk. */
static int camera_list(const char *s, long *out, int cap)
{
    int count = 0;
    const char *p = s;
    for (;;) {
        char *end;
        long n = strtol(p, &end, 10);
        if (end == p || n < 0 || n > (1 << 20) || (*p < '0' || *p > '9'))
            return 0;
        if (out && count < cap)
            out[count] = n;
        count++;
        if (*end == 0)
            return count;
        if (*end != ',')
            return 0;
        p = end + 1;
    }
}

/* A choice: its index, or -1 after the usage error listing the choices. */
static int choice_of(const char *opt, const char *val, const char *const *names, int n)
{
    return cli_choice(opt, val, names, n);
}

int cli_parse_view_option(int argc, char **argv, int *i, cli_view_args *v, texres_estimate_options *e)
{
    int in = cli_parse_input_option(argc, argv, i);
    if (in)
        return in;
    const char *opt = argv[*i];
    /* commands of one view (render, experiment) do not take the many-view options */
    static const char *const many[] = {"--frames", "--fps", "--time", "--orbit", "--orbit-elevation"};
    for (size_t k = 0; v->single && k < sizeof many / sizeof many[0]; k++)
        if (!strcmp(opt, many[k]))
            return 0;
    static const char *const view_values[] = {"--width", "--height", "--camera", "--lookat", "--up", "--yfov",
                                              "--frames", "--fps", "--time", "--orbit", "--orbit-elevation"};
    static const char *const estimate_values[] = {
        "--prepass-scale", "--method", "--filter", "--bias", "--texel-scale", "--min-size", "--max-size", "--round",
        "--percentile", "--unseen", "--max-layers", "--specular-depth", "--mirror-roughness", "--glossy-roughness",
        "--mode", "--target-mse", "--budget", "--cap", "--unseen-size", "--renderer", "--sensitivity", "--cache",
        "--raster-mirrors", "--size-steps",
    };
    if (e && !strcmp(opt, "--no-cache")) {
        e->no_cache = 1;
        (*i)++;
        return 1;
    }
    if (e && !strcmp(opt, "--no-albedo-pass")) {
        e->no_albedo_pass = 1;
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
        if (strcmp(val, "all") != 0 && !camera_list(val, NULL, 0))
            return bad(opt, val, "a camera number, a list N,M,... or 'all'");
        v->camera = val;
    } else if (!strcmp(opt, "--lookat")) {
        float q[6];
        if (!parse_floats(val, q, 6))
            return bad(opt, val, "EX,EY,EZ,TX,TY,TZ");
        if (v->lookat_count >= CLI_MAX_LOOKATS)
            return bad(opt, val, "at most " "256" " --lookat views");
        if (!v->have_lookat) {
            memcpy(v->lookat.position, q, 3 * sizeof(float));
            memcpy(v->lookat.target, q + 3, 3 * sizeof(float));
        }
        memcpy(v->lookats[v->lookat_count++], q, sizeof q);
        v->have_lookat = true;
    } else if (!strcmp(opt, "--frames")) {
        if (!cli_parse_int(val, 1, TEXRES_MAX_VIEWS, &n))
            return bad(opt, val, "a frame count from 1 to 100000");
        v->frames.frames = (int)n;
        v->animate = true;
    } else if (!strcmp(opt, "--fps")) {
        if (!cli_parse_float(val, 1e-3, 1e4, &f))
            return bad(opt, val, "frames per second in (0, 10000]");
        v->frames.fps = f;
        v->animate = true;
    } else if (!strcmp(opt, "--time") || !strcmp(opt, "--orbit-elevation")) {
        bool time = opt[2] == 't';
        char *end;
        double a = strtod(val, &end), b;
        if (end == val || *end != ':' || (b = strtod(end + 1, &end), *end) || !isfinite(a) || !isfinite(b) || b < a ||
            (!time && (a < -89 || b > 89)))
            return bad(opt, val, time ? "T0:T1 in seconds, T0 <= T1" : "A:B in degrees, -89 <= A <= B <= 89");
        if (time) {
            v->frames.start = a;
            v->frames.end = b;
            v->animate = true;
        } else {
            v->orbit.elevation_min = (float)a;
            v->orbit.elevation_max = (float)b;
        }
    } else if (!strcmp(opt, "--orbit")) {
        if (!cli_parse_int(val, 1, 10000, &n))
            return bad(opt, val, "a number of views from 1 to 10000");
        v->orbit.count = (int)n;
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
        uint64_t b;
        if (!cli_parse_bytes(val, &b) || b == 0)
            return bad(opt, val, "bytes above 0, with an optional K, M or G suffix");
        e->budget_bytes = b;
        e->size_mode = TEXRES_SIZE_BUDGET;
    } else if (!strcmp(opt, "--renderer")) {
        static const char *const names[] = {"point", "mipmap"};
        int k = choice_of(opt, val, names, 2);
        if (k < 0)
            return -1;
        e->renderer = k ? TEXRES_RENDERER_MIPMAP : TEXRES_RENDERER_POINT;
    } else if (!strcmp(opt, "--size-steps")) {
        if (!cli_parse_int(val, 1, 2, &n))
            return bad(opt, val, "1 or 2");
        e->size_steps = (int)n;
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
    texres_context *ctx = NULL;
    const char *path = texres_scene_path(scene) ? texres_scene_path(scene) : "scene";
    int w = v->width ? v->width : (int)cli_default("view.width");
    int h = v->height ? v->height : (int)cli_default("view.height");
    /* cameras: a list, all, or (with an animation asked for and no list) camera 0 */
    int ncam = 0;
    long *cams = NULL;
    bool want_cameras = v->camera || (v->animate && !v->have_lookat && !v->orbit.count);
    if (want_cameras) {
        if (st.cameras == 0)
            return cli_fail(CLI_EXIT_INPUT, "%s: %s, but the scene has no cameras", path,
                            v->camera ? "--camera" : "--frames/--fps/--time");
        ncam = !v->camera ? 1 : !strcmp(v->camera, "all") ? st.cameras : camera_list(v->camera, NULL, 0);
        cams = calloc((size_t)ncam, sizeof *cams);
        if (!cams)
            return cli_fail(CLI_EXIT_INPUT, "out of memory");
        for (int i = 0; i < ncam; i++)
            cams[i] = i;
        if (v->camera && strcmp(v->camera, "all") != 0)
            camera_list(v->camera, cams, ncam);
        for (int i = 0; i < ncam; i++)
            if (cams[i] >= st.cameras) {
                long bad_camera = cams[i];
                free(cams);
                return cli_fail(CLI_EXIT_INPUT, "%s: no camera %ld (the scene has %d)", path, bad_camera, st.cameras);
            }
    }
    int ntimes = 1;
    double *times = NULL;
    if (v->animate && ncam) {
        double t0, t1;
        texres_scene_get_animation_range(scene, &t0, &t1);
        if (t0 == t1 && v->frames.start == 0 && v->frames.end == 0 && v->frames.frames != 1) {
            free(cams);
            return cli_fail(CLI_EXIT_INPUT, "%s: --frames/--fps, but the scene has no animation (give --time)", path);
        }
        if (texres_scene_frame_times(scene, &v->frames, NULL, 0, &ntimes) != TEXRES_OK ||
            !(times = calloc((size_t)ntimes, sizeof *times)) ||
            texres_scene_frame_times(scene, &v->frames, times, ntimes, &ntimes) != TEXRES_OK) {
            free(cams);
            free(times);
            return cli_fail(CLI_EXIT_USAGE, "--frames/--fps/--time name no frames (or more than %d)", TEXRES_MAX_VIEWS);
        }
    }
    long count = (long)ncam * ntimes + v->lookat_count + v->orbit.count;
    if (count == 0)
        count = 1; /* the default view */
    if (count > TEXRES_MAX_VIEWS) {
        free(cams);
        free(times);
        return cli_fail(CLI_EXIT_USAGE, "%ld views, more than %d", count, TEXRES_MAX_VIEWS);
    }
    texres_view *views = calloc((size_t)count, sizeof *views);
    if (!views) {
        free(cams);
        free(times);
        return cli_fail(CLI_EXIT_INPUT, "out of memory");
    }
    int k = 0, code = CLI_EXIT_OK;
    for (int c = 0; c < ncam && code == CLI_EXIT_OK; c++) {
        if (times) {
            if (texres_view_animation(scene, (int)cams[c], times, ntimes, w, h, views + k) != TEXRES_OK)
                code = cli_fail(CLI_EXIT_INPUT, "%s: camera %ld cannot be placed at every frame", path, cams[c]);
            for (int t = 0; t < ntimes; t++)
                views[k + t].lookat.yfov = v->yfov ? v->yfov : views[k + t].lookat.yfov;
            k += ntimes;
        } else {
            views[k++] = (texres_view){.width = w, .height = h, .kind = TEXRES_VIEW_CAMERA, .camera = (int)cams[c]};
        }
    }
    for (int i = 0; i < v->lookat_count; i++) {
        texres_view *x = &views[k++];
        *x = (texres_view){.width = w, .height = h, .kind = TEXRES_VIEW_LOOKAT};
        memcpy(x->lookat.position, v->lookats[i], 3 * sizeof(float));
        memcpy(x->lookat.target, v->lookats[i] + 3, 3 * sizeof(float));
        memcpy(x->lookat.up, v->lookat.up, sizeof x->lookat.up);
        x->lookat.yfov = v->yfov;
    }
    if (v->orbit.count && code == CLI_EXIT_OK) {
        texres_orbit_options o = v->orbit;
        o.width = w;
        o.height = h;
        o.yfov = v->yfov;
        if (texres_view_orbit(scene, &o, views + k) != TEXRES_OK)
            code = cli_fail(CLI_EXIT_INPUT, "%s: no orbit: the scene is empty", path);
        k += o.count;
    }
    if (k == 0) {
        views[0] = (texres_view){.width = w, .height = h, .kind = TEXRES_VIEW_AUTO};
        views[0].lookat.yfov = v->yfov; /* the library's rule: camera 0, else framing */
        k = 1;
    }
    (void)ctx;
    free(cams);
    free(times);
    if (code != CLI_EXIT_OK) {
        free(views);
        return code;
    }
    *out_views = views;
    *out_count = k;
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
    if (out_views)
        *out_views = NULL;
    *out_count = 0;
    if (cli_context_create(out_ctx) != TEXRES_OK) {
        *out_ctx = NULL;
        return cli_fail(CLI_EXIT_INPUT, "cannot create a context");
    }
    if (texres_scene_load(*out_ctx, path, NULL, out_scene) != TEXRES_OK)
        return cli_fail_ctx(*out_ctx);
    return out_views ? cli_make_views(*out_scene, v, out_views, out_count) : CLI_EXIT_OK;
}

/* The scene path a report names ("scene"), copied into buf; false when none. */
bool cli_report_scene(const char *report, char *buf, size_t n)
{
    FILE *f = fopen(report, "rb");
    if (!f)
        return false;
    /* "scene" is among the first members the report writes */
    char head[8192];
    size_t got = fread(head, 1, sizeof head - 1, f);
    fclose(f);
    head[got] = 0;
    const char *p = strstr(head, "\"scene\":");
    if (!p)
        return false;
    p = strchr(p + 8, '"');
    if (!p)
        return false;
    p++;
    size_t k = 0;
    for (; *p && *p != '"' && k + 1 < n; p++) {
        if (*p == '\\') {
            p++;
            if (!*p || (*p != '"' && *p != '\\' && *p != '/'))
                return false; /* an escape a path would not need */
        }
        buf[k++] = *p;
    }
    buf[k] = 0;
    return *p == '"' && k > 0;
}

