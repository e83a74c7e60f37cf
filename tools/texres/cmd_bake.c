/* texres bake SCENE -o OUTDIR [view] [options]: estimates, then writes the
 * scene with every texture at its chosen size (texres_bake), and prints the
 * memory table (the paper's Table 1). */
#include "cli.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static void help(FILE *f)
{
    cli_help(f,
            "usage: texres bake SCENE -o OUTDIR [view] [options]\n"
            "       texres bake [SCENE] --report REPORT.json -o OUTDIR [bake options]\n"
            "\n"
            "Runs the estimate of SCENE for the view and writes into OUTDIR the scene (a .gltf or\n"
            "a .glb as the input's own JSON with only the image entries changed; other formats\n"
            "as a new .gltf), every texture resized to its chosen size, and report.json. Images\n"
            "keep their format (PNG, JPEG) and their place (file, data URI, buffer view); an\n"
            "image whose size is kept is copied byte for byte. OUTDIR is written into a\n"
            "temporary folder beside it and renamed at the end: a failed bake leaves nothing.\n"
            "With --report, the sizes come from a report (texres estimate --json or texres merge)\n"
            "without running the pre-pass again; SCENE defaults to the one the report names.\n"
            "\n"
            "%s%s%s%s"
            "bake:\n"
            "  -o, --output OUTDIR      the folder to create (must not exist, or be empty)\n"
            "  --force                  replace OUTDIR even when it is not empty\n"
            "  --report REPORT.json     sizes from a report (view and estimate options are the report's)\n"
            "  --jpeg-quality Q         colour maps (base colour, emissive, ...), 1..100 (default {bake.jpeg_quality})\n"
            "  --jpeg-data-quality Q    the other maps (metallic-roughness, normal, occlusion, ...), 1..100\n"
            "                           (default {bake.jpeg_data_quality})\n"
            "  --webp-quality Q         lossy WebP colour maps, 1..100 (default {bake.webp_quality}; lossless images stay\n"
            "                           lossless, and lossy data maps are written lossless)\n"
            "  --resize-filter lanczos3|kaiser\n"
            "                           windowed sinc used to shrink images (default {bake.filter})\n"
            "  --reference-sizes        make every texture at its original (procedural: reference) size,\n"
            "                           as without texres: the baseline to compare memory and time with\n"
            "  --fold-normal-variance   widen the roughness of materials whose normal map shrinks by\n"
            "                           the variance the shrinking averages away (Toksvig)\n"
            "  --external-images        write images embedded as data URIs as files instead\n"
            "  -q, --quiet              no table (the summary lines still print)\n"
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

int texres_cmd_bake(int argc, char **argv)
{
    double t0 = now_ms();
    cli_view_args view = {0};
    texres_estimate_options eopts = {0};
    texres_bake_options bopts = {0};
    const char *scene_path = NULL, *report = NULL;
    bool quiet = false;
    int view_options = 0;
    for (int i = 1; i < argc;) {
        int got = cli_parse_view_option(argc, argv, &i, &view, &eopts);
        if (got < 0)
            return CLI_EXIT_USAGE;
        if (got) {
            view_options++;
            continue;
        }
        const char *a = argv[i];
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            help(stdout);
            return CLI_EXIT_OK;
        } else if (!strcmp(a, "-o") || !strcmp(a, "--output")) {
            if (i + 1 >= argc || !argv[i + 1][0])
                return cli_fail(CLI_EXIT_USAGE, "%s needs a folder", a);
            bopts.out_dir = argv[i + 1];
            i += 2;
        } else if (!strcmp(a, "--report")) {
            if (i + 1 >= argc || !argv[i + 1][0])
                return cli_fail(CLI_EXIT_USAGE, "%s needs a file", a);
            report = argv[i + 1];
            i += 2;
        } else if (!strcmp(a, "--force")) {
            bopts.force = 1;
            i++;
        } else if (!strcmp(a, "--external-images")) {
            bopts.external_images = 1;
            i++;
        } else if (!strcmp(a, "--reference-sizes")) {
            bopts.reference_sizes = 1;
            i++;
        } else if (!strcmp(a, "--fold-normal-variance")) {
            bopts.fold_normal_variance = 1;
            i++;
        } else if (!strcmp(a, "--jpeg-quality")) {
            long q;
            if (i + 1 >= argc || !cli_parse_int(argv[i + 1], 1, 100, &q))
                return cli_fail(CLI_EXIT_USAGE, "--jpeg-quality '%s': expected 1..100", i + 1 < argc ? argv[i + 1] : "");
            bopts.jpeg_quality = (int)q;
            i += 2;
        } else if (!strcmp(a, "--jpeg-data-quality")) {
            long q;
            if (i + 1 >= argc || !cli_parse_int(argv[i + 1], 1, 100, &q))
                return cli_fail(CLI_EXIT_USAGE, "--jpeg-data-quality '%s': expected 1..100",
                                i + 1 < argc ? argv[i + 1] : "");
            bopts.jpeg_data_quality = (int)q;
            i += 2;
        } else if (!strcmp(a, "--webp-quality")) {
            long q;
            if (i + 1 >= argc || !cli_parse_int(argv[i + 1], 1, 100, &q))
                return cli_fail(CLI_EXIT_USAGE, "--webp-quality '%s': expected 1..100", i + 1 < argc ? argv[i + 1] : "");
            bopts.webp_quality = (int)q;
            i += 2;
        } else if (!strcmp(a, "--resize-filter")) {
            static const char *const names[] = {"lanczos3", "kaiser"};
            const char *v = cli_take_value(argc, argv, &i);
            int k = v ? cli_choice(a, v, names, 2) : -1;
            if (k < 0)
                return CLI_EXIT_USAGE;
            bopts.filter = k ? TEXRES_BAKE_FILTER_KAISER : TEXRES_BAKE_FILTER_LANCZOS3;
            i++;
        } else if (!strcmp(a, "--quiet") || !strcmp(a, "-q")) {
            quiet = true;
            i++;
        } else {
            int c = cli_scene_arg("bake", a, &scene_path, help);
            if (c != CLI_EXIT_OK)
                return c;
            i++;
        }
    }
    if (report && view_options)
        return cli_usage("--report takes its views and estimate options from the report");
    char named[4096];
    if (!scene_path && report) {
        if (!cli_report_scene(report, named, sizeof named))
            return cli_fail(CLI_EXIT_INPUT, "%s: names no scene (give SCENE)", report);
        scene_path = named;
    }
    if (!scene_path)
        return cli_usage("no scene given");
    if (!bopts.out_dir)
        return cli_usage("no output folder (-o OUTDIR)");
    int checked = cli_check_output_dir("--output", bopts.out_dir, false, bopts.force);
    if (checked != CLI_EXIT_OK)
        return checked;

    texres_context *ctx = NULL;
    texres_scene *scene = NULL;
    texres_estimate *est = NULL;
    texres_view *views = NULL;
    int nviews = 0, code = CLI_EXIT_OK;
    if ((code = cli_open_scene(scene_path, &view, &ctx, &scene, report ? NULL : &views, &nviews)) != CLI_EXIT_OK)
        goto done;
    double t_load = now_ms() - t0;

    texres_merge_options mo = {.cache_dir = eopts.cache_dir, .no_cache = eopts.no_cache};
    texres_result r = report ? texres_estimate_merge(scene, &report, 1, &mo, &est)
                             : texres_estimate_run(scene, views, nviews, &eopts, &est);
    if (r != TEXRES_OK) {
        code = r == TEXRES_ERROR_INVALID_ARGUMENT || r == TEXRES_ERROR_UNSUPPORTED
                   ? cli_fail(CLI_EXIT_USAGE, "%s", texres_context_error(ctx))
                   : cli_fail_ctx(ctx);
        goto done;
    }
    texres_report_timing timing = {.load_ms = t_load, .total_ms = now_ms() - t0};
    bopts.timing = &timing;
    texres_bake_stats bs;
    r = texres_bake(est, &bopts, &bs);
    if (r != TEXRES_OK) {
        code = r == TEXRES_ERROR_INVALID_ARGUMENT && bopts.out_dir ? cli_fail(CLI_EXIT_USAGE, "%s", texres_context_error(ctx))
                                                                   : cli_fail_ctx(ctx);
        goto done;
    }
    if (!quiet)
        cli_print_table(est);
    {
        printf("baked into %s: %d resized, %d copied, %d synthesized, %d shared%s; %.1f MiB of image files; "
               "%.0f ms (estimate %.0f ms, bake %.0f ms)\n",
               bopts.out_dir, bs.images_resized, bs.images_copied, bs.images_synthesized, bs.images_shared,
               bs.roughness_folded ? ", roughness widened" : "", (double)bs.file_bytes_out / 1048576.0,
               now_ms() - t0, timing.total_ms, bs.total_ms);
        if (bs.images_synthesized)
            printf("synthesized %d procedural texture%s in %.0f ms (summed over threads), %.1f MiB of GPU memory\n",
                   bs.images_synthesized, bs.images_synthesized == 1 ? "" : "s", bs.synth_ms,
                   (double)bs.bytes_chosen / 1048576.0);
        if (bs.images_kept)
            printf("%d image%s in a format texres cannot decode kept at the original size\n", bs.images_kept,
                   bs.images_kept == 1 ? "" : "s");
    }
done:
    free(views);
    texres_estimate_release(est);
    texres_scene_release(scene);
    texres_context_release(ctx);
    return code;
}
