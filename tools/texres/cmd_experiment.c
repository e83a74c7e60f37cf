/* texres experiment SCENE [view] -o DIR: the paper's experiment for one
 * scene and view. At the view's size and at twice it, estimate the sizes,
 * bake the textures, render the scene with its original and with its baked
 * textures (same seed, so the sampling noise cancels) and compare: memory
 * original/chosen/ratio (the paper's Table 1) and MSE/PSNR/SSIM (Table 2). */
#include "cli.h"

#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* the factor of the one resolution rendered unless --scales asks for more */
#define DEFAULT_SCALE 1

static void help(FILE *f)
{
    cli_help(f,
            "usage: texres experiment SCENE [view] -o DIR [options]\n"
            "\n"
            "Renders SCENE with its original textures and with the textures texres bake makes for\n"
            "the view (same seed), at the view's size (--scales for more), and writes the paper's\n"
            "Tables 1 and 2: texture memory original/chosen/ratio, and MSE (8-bit), PSNR, SSIM.\n"
            "DIR gets reference-WxH.png, baked-WxH.png, diff-WxH.png (the difference in false colour,\n"
            "black none to red the largest, that largest written under it in 8-bit levels), the\n"
            "baked scene in baked-WxH/, experiment.json and tables.md.\n"
            "\n"
            "%s%s%s%s"
            "experiment:\n"
            "  -o, --output DIR         output folder (created; files in it are replaced)\n"
            "  --scales LIST            resolution factors, e.g. 1,2 (default %d)\n"
            "  --inline                 resize the textures in memory with the bake's resizer instead of\n"
            "                           baking files (automatic for scenes the bake cannot write)\n"
            "  --fold-normal-variance   bake with the Toksvig roughness fold\n"
            "  --help                   this text\n"
            "\n%s",
            cli_view_help, cli_input_help, cli_estimate_help, cli_render_help, DEFAULT_SCALE, cli_exit_help);
}

typedef struct run_result {
    int width, height;
    uint64_t bytes_original, bytes_chosen;
    int textures, textures_shrunk;
    double predicted_mse;         /* the estimate's, < 0 when nothing was analyzed */
    texres_compare_result cmp;
    double ref_ms, baked_ms;
    bool inline_resize;
} run_result;

static const char *base_name(const char *s)
{
    const char *b = strrchr(s, '/');
    return b ? b + 1 : s;
}

static bool is_gltf(const char *p)
{
    size_t n = strlen(p);
    return (n > 5 && !strcasecmp(p + n - 5, ".gltf")) || (n > 4 && !strcasecmp(p + n - 4, ".glb"));
}

/* The scene file texres bake wrote into dir. */
static bool find_baked_scene(const char *dir, char *out, size_t n)
{
    DIR *d = opendir(dir);
    if (!d)
        return false;
    struct dirent *e;
    bool found = false;
    while ((e = readdir(d)))
        if (is_gltf(e->d_name)) {
            int k = snprintf(out, n, "%s/%s", dir, e->d_name);
            found = k > 0 && (size_t)k < n;
            break;
        }
    closedir(d);
    return found;
}

static int render_to(texres_context *ctx, texres_scene *scene, const texres_view *v, const texres_render_options *o,
                     const char *path, texres_image *img, double *ms)
{
    texres_render_stats st;
    if (texres_render_run(scene, v, o, img, &st) != TEXRES_OK)
        return cli_fail_ctx(ctx);
    *ms = st.render_ms + st.load_ms;
    if (texres_image_save_png(ctx, path, img) != TEXRES_OK)
        return cli_fail_ctx(ctx);
    return CLI_EXIT_OK;
}

/* later: the pixels of the runs still to come after this one, in units of
 * this run's pixels; with the reference render's time it gives the time
 * left (renders dominate, and take time in proportion to pixels). */
static int one_run(texres_context *ctx, texres_scene *scene, const texres_view *view,
                   const texres_estimate_options *eopts, const texres_render_options *ropts, const char *dir,
                   bool want_inline, int fold, double later, run_result *res)
{
    int code = CLI_EXIT_OK;
    texres_estimate *est = NULL;
    texres_scene *baked = NULL;
    texres_image ref = {0}, bimg = {0}, diff = {0};
    int (*sizes)[2] = NULL;
    char path[4096], bdir[4096];
    int w = view->width, h = view->height;
    res->width = w;
    res->height = h;
    fprintf(stderr, "experiment %dx%d: estimate\n", w, h);
    if (texres_estimate_run(scene, view, 1, eopts, &est) != TEXRES_OK)
        return cli_fail_ctx(ctx);
    texres_estimate_stats es;
    texres_estimate_get_stats(est, &es);
    res->bytes_original = es.bytes_original;
    res->bytes_chosen = es.bytes_chosen;
    res->predicted_mse = es.analyzed ? es.predicted_mse : -1;
    int n = texres_estimate_texture_count(est);
    res->textures = n;
    for (int i = 0; i < n; i++) {
        texres_texture_result tr;
        texres_estimate_get(est, i, &tr);
        res->textures_shrunk += tr.chosen[0] != tr.original[0] || tr.chosen[1] != tr.original[1];
    }
    bool use_inline = want_inline || !texres_scene_path(scene) || !is_gltf(texres_scene_path(scene));
    res->inline_resize = use_inline;
    texres_render_options ro = *ropts;
    if (use_inline) {
        sizes = calloc((size_t)n + 1, sizeof *sizes);
        if (!sizes) {
            code = cli_fail(CLI_EXIT_INPUT, "out of memory");
            goto done;
        }
        for (int i = 0; i < n; i++) {
            texres_texture_result tr;
            texres_estimate_get(est, i, &tr);
            if (tr.original[0] > 0 && tr.source == TEXRES_SOURCE_IMAGE) {
                sizes[i][0] = tr.chosen[0];
                sizes[i][1] = tr.chosen[1];
            }
        }
    } else {
        snprintf(bdir, sizeof bdir, "%s/baked-%dx%d", dir, w, h);
        fprintf(stderr, "experiment %dx%d: bake into %s\n", w, h, bdir);
        texres_bake_options bo = {.out_dir = bdir, .force = 1, .fold_normal_variance = fold};
        if (texres_bake(est, &bo, NULL) != TEXRES_OK) {
            code = cli_fail_ctx(ctx);
            goto done;
        }
        if (!find_baked_scene(bdir, path, sizeof path)) {
            code = cli_fail(CLI_EXIT_INPUT, "%s: the bake wrote no scene", bdir);
            goto done;
        }
        if (texres_scene_load(ctx, path, NULL, &baked) != TEXRES_OK) {
            code = cli_fail_ctx(ctx);
            goto done;
        }
    }
    fprintf(stderr, "experiment %dx%d: render with the original textures\n", w, h);
    snprintf(path, sizeof path, "%s/reference-%dx%d.png", dir, w, h);
    if ((code = render_to(ctx, scene, view, ropts, path, &ref, &res->ref_ms)) != CLI_EXIT_OK)
        goto done;
    {
        double left_s = res->ref_ms * (1 + 2 * later) / 1e3;
        fprintf(stderr, "experiment %dx%d: render with the %s textures (about %.0f s left in all)\n", w, h,
                use_inline ? "resized" : "baked", left_s);
    }
    snprintf(path, sizeof path, "%s/baked-%dx%d.png", dir, w, h);
    if (use_inline) {
        ro.texture_sizes = (const int(*)[2])sizes;
        ro.texture_size_count = n;
    }
    if ((code = render_to(ctx, use_inline ? scene : baked, view, &ro, path, &bimg, &res->baked_ms)) != CLI_EXIT_OK)
        goto done;
    if (texres_image_compare(ctx, &ref, &bimg, 8, &res->cmp, &diff) != TEXRES_OK) {
        code = cli_fail_ctx(ctx);
        goto done;
    }
    /* the picture people look at: false colour scaled to the largest difference */
    texres_image_free(ctx, &diff);
    texres_image fc = {0};
    snprintf(path, sizeof path, "%s/diff-%dx%d.png", dir, w, h);
    if (cli_diff_picture(&ref, &bimg, &fc) < 0)
        code = cli_fail(CLI_EXIT_INPUT, "%s: out of memory", path);
    else if (texres_image_save_png(ctx, path, &fc) != TEXRES_OK)
        code = cli_fail_ctx(ctx);
    free(fc.pixels);
done:
    free(sizes);
    texres_image_free(ctx, &ref);
    texres_image_free(ctx, &bimg);
    texres_image_free(ctx, &diff);
    texres_scene_release(baked);
    texres_estimate_release(est);
    return code;
}

static void json_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; s && *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            fprintf(f, "\\%c", c);
        else if (c < 0x20)
            fprintf(f, "\\u%04x", c);
        else
            fputc(c, f);
    }
    fputc('"', f);
}

static bool write_outputs(const char *dir, const char *scene_path, const texres_estimate_options *eo,
                          const texres_render_options *ro, const run_result *runs, int nruns)
{
    char path[4096], tmp[4200];
    snprintf(path, sizeof path, "%s/experiment.json", dir);
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "w");
    if (!f)
        return false;
    fprintf(f, "{\"scene\":");
    json_string(f, scene_path);
    fprintf(f, ",\"filter\":\"%s\",\"texel_scale\":%g,\"render\":{\"spp\":%d,\"seed\":%u,\"env\":",
            eo->filter == TEXRES_FILTER_ISOTROPIC ? "isotropic" : "anisotropic",
            eo->texel_scale > 0 ? eo->texel_scale : cli_default("estimate.texel_scale"),
            ro->spp ? ro->spp : (int)cli_default("render.spp"), ro->seed);
    if (ro->env_map)
        json_string(f, ro->env_map);
    else
        fprintf(f, "null");
    fprintf(f, "},\"runs\":[");
    for (int i = 0; i < nruns; i++) {
        const run_result *r = &runs[i];
        fprintf(f,
                "%s{\"width\":%d,\"height\":%d,\"textures\":%d,\"textures_shrunk\":%d,\"resize\":\"%s\","
                "\"memory\":{\"original_bytes\":%llu,\"chosen_bytes\":%llu,\"ratio\":%.4f},\"predicted_mse\":",
                i ? "," : "", r->width, r->height, r->textures, r->textures_shrunk, r->inline_resize ? "inline" : "bake",
                (unsigned long long)r->bytes_original, (unsigned long long)r->bytes_chosen,
                r->bytes_chosen ? (double)r->bytes_original / (double)r->bytes_chosen : 0.0);
        if (r->predicted_mse >= 0)
            fprintf(f, "%.6g", r->predicted_mse);
        else
            fprintf(f, "null");
        fprintf(f, ",\"compare\":");
        cli_write_compare_json(f, &r->cmp);
        fprintf(f, ",\"render_ms\":{\"reference\":%.0f,\"baked\":%.0f}}", r->ref_ms, r->baked_ms);
    }
    fprintf(f, "]}\n");
    if (fclose(f) != 0 || rename(tmp, path) != 0)
        return false;
    snprintf(path, sizeof path, "%s/tables.md", dir);
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    f = fopen(tmp, "w");
    if (!f)
        return false;
    fprintf(f, "Table 1: texture memory (GPU bytes, no mips)\n\n| scene | resolution | original MiB | chosen MiB | ratio |\n|---|---|---|---|---|\n");
    for (int i = 0; i < nruns; i++)
        fprintf(f, "| %s | %dx%d | %.1f | %.1f | %.2fx |\n", base_name(scene_path), runs[i].width, runs[i].height,
                runs[i].bytes_original / 1048576.0, runs[i].bytes_chosen / 1048576.0,
                runs[i].bytes_chosen ? (double)runs[i].bytes_original / (double)runs[i].bytes_chosen : 0.0);
    fprintf(f, "\nTable 2: baked against original textures (8-bit)\n\n| scene | resolution | predicted MSE | MSE | PSNR dB | SSIM |\n|---|---|---|---|---|---|\n");
    for (int i = 0; i < nruns; i++) {
        char psnr[32], pred[32] = "-";
        snprintf(psnr, sizeof psnr, isfinite(runs[i].cmp.psnr) ? "%.2f" : "inf", runs[i].cmp.psnr);
        if (runs[i].predicted_mse >= 0)
            snprintf(pred, sizeof pred, "%.3f", runs[i].predicted_mse);
        fprintf(f, "| %s | %dx%d | %s | %.3f | %s | %.5f |\n", base_name(scene_path), runs[i].width, runs[i].height,
                pred, runs[i].cmp.mse, psnr, runs[i].cmp.ssim);
    }
    if (fclose(f) != 0 || rename(tmp, path) != 0)
        return false;
    return true;
}

static bool parse_scales(const char *s, int *out, int *n)
{
    *n = 0;
    const char *p = s;
    while (*p && *n < 4) {
        char *end;
        long v = strtol(p, &end, 10);
        if (end == p || v < 1 || v > 8)
            return false;
        out[(*n)++] = (int)v;
        p = end;
        if (*p == ',')
            p++;
        else if (*p)
            return false;
    }
    return *n > 0 && !*p;
}

int texres_cmd_experiment(int argc, char **argv)
{
    cli_view_args view = {.single = true};
    texres_estimate_options eopts = {0};
    texres_render_options ropts = {0};
    const char *scene_path = NULL, *dir = NULL;
    int scales[4] = {DEFAULT_SCALE}, nscales = 1, fold = 0;
    bool want_inline = false;
    for (int i = 1; i < argc;) {
        int got = cli_parse_view_option(argc, argv, &i, &view, &eopts);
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
        } else if (!strcmp(a, "-o") || !strcmp(a, "--output") || !strcmp(a, "--scales")) {
            if (i + 1 >= argc)
                return cli_fail(CLI_EXIT_USAGE, "%s needs a value", a);
            if (!strcmp(a, "--scales")) {
                if (!parse_scales(argv[i + 1], scales, &nscales))
                    return cli_fail(CLI_EXIT_USAGE, "--scales '%s': expected factors 1..8, e.g. 1,2", argv[i + 1]);
            } else {
                dir = argv[i + 1];
            }
            i += 2;
        } else if (!strcmp(a, "--inline")) {
            want_inline = true;
            i++;
        } else if (!strcmp(a, "--fold-normal-variance")) {
            fold = 1;
            i++;
        } else {
            int c = cli_scene_arg("experiment", a, &scene_path, help);
            if (c != CLI_EXIT_OK)
                return c;
            i++;
        }
    }
    if (!scene_path)
        return cli_usage("no scene given");
    if (!dir)
        return cli_usage("-o DIR is required");
    if ((view.camera && (!strcmp(view.camera, "all") || strchr(view.camera, ','))) || view.lookat_count > 1 ||
        view.orbit.count || view.animate)
        return cli_usage("one view at a time (--camera N or one --lookat)");
    int checked = cli_check_output_dir("--output", dir, false, true);
    if (checked != CLI_EXIT_OK)
        return checked;
    if (mkdir(dir, 0777) != 0 && errno != EEXIST)
        return cli_fail(CLI_EXIT_INPUT, "%s: %s", dir, strerror(errno));
    texres_context *ctx = NULL;
    texres_scene *scene = NULL;
    texres_view *views = NULL;
    run_result runs[4];
    memset(runs, 0, sizeof runs);
    int nviews = 0, code = CLI_EXIT_OK;
    if ((code = cli_open_scene(scene_path, &view, &ctx, &scene, &views, &nviews)) != CLI_EXIT_OK)
        goto done;

    /* what it will do, before the long part */
    fprintf(stderr, "experiment: %s at", base_name(scene_path));
    for (int k = 0; k < nscales; k++)
        fprintf(stderr, "%s %dx%d", k ? "," : "", views[0].width * scales[k], views[0].height * scales[k]);
    fprintf(stderr, ": estimate, %s, render with the original and the new textures (%d spp each), compare; into %s\n",
            want_inline ? "resize in memory" : "bake", ropts.spp ? ropts.spp : (int)cli_default("render.spp"), dir);
    for (int k = 0; k < nscales; k++) {
        texres_view v = views[0];
        v.width *= scales[k];
        v.height *= scales[k];
        double later = 0;
        for (int j = k + 1; j < nscales; j++)
            later += (double)scales[j] * scales[j] / ((double)scales[k] * scales[k]);
        if ((code = one_run(ctx, scene, &v, &eopts, &ropts, dir, want_inline, fold, later, &runs[k])) != CLI_EXIT_OK)
            goto done;
    }
    if (!write_outputs(dir, scene_path, &eopts, &ropts, runs, nscales)) {
        code = cli_fail(CLI_EXIT_INPUT, "%s: cannot write experiment.json or tables.md", dir);
        goto done;
    }
    printf("%-28s %11s %12s %12s %7s %9s %9s %8s %8s\n", "scene", "resolution", "original", "chosen", "ratio",
           "pred.MSE", "MSE", "PSNR", "SSIM");
    for (int k = 0; k < nscales; k++) {
        const run_result *r = &runs[k];
        char res[32];
        snprintf(res, sizeof res, "%dx%d", r->width, r->height);
        char pred[32] = "-";
        if (r->predicted_mse >= 0)
            snprintf(pred, sizeof pred, "%.3f", r->predicted_mse);
        printf("%-28s %11s %8.1f MiB %8.1f MiB %6.2fx %9s %9.3f %8.2f %8.5f\n", base_name(scene_path), res,
               r->bytes_original / 1048576.0, r->bytes_chosen / 1048576.0,
               r->bytes_chosen ? (double)r->bytes_original / (double)r->bytes_chosen : 0.0, pred, r->cmp.mse,
               isfinite(r->cmp.psnr) ? r->cmp.psnr : INFINITY, r->cmp.ssim);
    }
done:
    free(views);
    texres_scene_release(scene);
    texres_context_release(ctx);
    return code;
}
