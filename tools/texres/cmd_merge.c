/* texres merge A.json B.json ... -o OUT.json: the estimate of every view of
 * the reports (frames of a shot estimated as separate jobs), from what the
 * reports carry (texres_estimate_merge), without a pre-pass. */
#include "cli.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void help(FILE *f)
{
    cli_help(f,
            "usage: texres merge A.json B.json ... -o OUT.json [--scene SCENE] [options]\n"
            "\n"
            "Adds up the reports of estimates of one scene made separately (texres estimate --json,\n"
            "a bake's report.json, or an earlier merge), as if one estimate had run over all their\n"
            "views in the order given: per texture the maximum demand, the percentile histogram and\n"
            "the demand by UV tile, then the sizes again (the content analysis from the cache).\n"
            "The result is the estimate of the whole, bit for bit. Reports of another scene, other\n"
            "image contents or other options are refused. OUT.json can be baked with\n"
            "texres bake --report OUT.json.\n"
            "\n"
            "options:\n"
            "  -o, --output OUT.json    the merged report (written through a temporary name)\n"
            "  --scene SCENE            the scene (default: the path the first report names)\n"
            "  --cache DIR              content-analysis cache (default\n"
            "                           {estimate.cache_dir})\n"
            "  --no-cache               neither read nor write the cache\n"
            "  --quiet                  no table\n"
            "  --help                   this text\n"
            "\n%s",
            cli_exit_help);
}

int texres_cmd_merge(int argc, char **argv)
{
    const char *out = NULL, *scene_path = NULL;
    texres_merge_options mo = {0};
    bool quiet = false;
    const char **inputs = calloc((size_t)argc + 1, sizeof *inputs);
    int n = 0, code = CLI_EXIT_OK;
    if (!inputs)
        return cli_fail(CLI_EXIT_INPUT, "out of memory");
    for (int i = 1; i < argc;) {
        const char *a = argv[i];
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            help(stdout);
            free(inputs);
            return CLI_EXIT_OK;
        } else if (!strcmp(a, "-o") || !strcmp(a, "--output") || !strcmp(a, "--scene") || !strcmp(a, "--cache")) {
            const char *v = cli_take_value(argc, argv, &i);
            if (!v) {
                free(inputs);
                return CLI_EXIT_USAGE;
            }
            *(a[1] == 'o' || a[2] == 'o' ? &out : a[2] == 's' ? &scene_path : &mo.cache_dir) = v;
            i++;
        } else if (!strcmp(a, "--no-cache")) {
            mo.no_cache = 1;
            i++;
        } else if (!strcmp(a, "--quiet") || !strcmp(a, "-q")) {
            quiet = true;
            i++;
        } else if (a[0] == '-' && a[1]) {
            free(inputs);
            return cli_unknown(a);
        } else {
            inputs[n++] = a;
            i++;
        }
    }
    if (n == 0 || !out) {
        free(inputs);
        return cli_usage(n ? "-o OUT.json is required" : "no report given");
    }
    int checked = cli_check_output("--output", out, ".json");
    if (checked != CLI_EXIT_OK) {
        free(inputs);
        return checked;
    }
    /* the reports first: a missing one is the error to name, not the scene */
    for (int k = 0; k < n; k++) {
        FILE *f = fopen(inputs[k], "rb");
        if (!f) {
            code = cli_fail(CLI_EXIT_INPUT, "%s: %s", inputs[k], strerror(errno));
            free(inputs);
            return code;
        }
        fclose(f);
    }
    char named[4096];
    if (!scene_path) {
        if (!cli_report_scene(inputs[0], named, sizeof named)) {
            code = cli_fail(CLI_EXIT_INPUT, "%s: names no scene (give --scene SCENE)", inputs[0]);
            free(inputs);
            return code;
        }
        scene_path = named;
    }
    texres_context *ctx = NULL;
    texres_scene *scene = NULL;
    texres_estimate *est = NULL;
    if (cli_context_create(&ctx) != TEXRES_OK) {
        code = cli_fail(CLI_EXIT_INPUT, "cannot create a context");
        goto done;
    }
    if (texres_scene_load(ctx, scene_path, NULL, &scene) != TEXRES_OK) {
        code = cli_fail_ctx(ctx);
        goto done;
    }
    if (texres_estimate_merge(scene, inputs, n, &mo, &est) != TEXRES_OK) {
        code = cli_fail_ctx(ctx);
        goto done;
    }
    if (!quiet)
        cli_print_table(est);
    if (texres_estimate_save_report(est, out, NULL) != TEXRES_OK)
        code = cli_fail_ctx(ctx);
done:
    free(inputs);
    texres_estimate_release(est);
    texres_scene_release(scene);
    texres_context_release(ctx);
    return code;
}
