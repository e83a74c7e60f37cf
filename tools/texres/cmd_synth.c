/* texres synth GENERATOR --width W --height H [--param k=v]... -o OUT.png:
 * runs one built-in generator (texres_synth_run) and writes an 8-bit PNG;
 * `texres synth --list` prints every generator with its parameters and
 * defaults. Public API only. */
#include "cli.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define SYNTH_MAX_PARAMS 64

#define SYNTH_DEFAULT_SIDE 512

/* printf format: SYNTH_DEFAULT_SIDE twice */
static const char usage[] =
    "usage: texres synth GENERATOR --width W --height H [--param KEY=VALUE]... -o OUT.png\n"
    "       texres synth --list\n"
    "\n"
    "Runs a built-in texture generator at W x H and writes an 8-bit PNG.\n"
    "Implicit generators take their parameters in UV units, so the same\n"
    "parameters give the same picture at any size; detail finer than two\n"
    "texels is faded out rather than aliased. Every parameter has a default\n"
    "and every generator takes seed.\n"
    "\n"
    "  --width W               output width (default %d; 1..65536)\n"
    "  --height H              output height (default %d; 1..65536)\n"
    "  --channels N            1 gray, 2 gray+alpha, 3 RGB (default), 4 RGBA\n"
    "  --param KEY=VALUE       a generator parameter (repeatable)\n"
    "  -o, --output OUT.png    where to write (required)\n"
    "  --list                  the generators, their parameters and defaults\n"
    "  --help                  this text\n"
    "\n"
    "Quilting: texres synth quilt --param exemplar=IMAGE.png [--param patch=N\n"
    "--param overlap=N --param seed=N] --width W --height H -o OUT.png\n";

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

static void list_generators(void)
{
    for (int i = 0; i < texres_generator_count(); i++) {
        texres_generator_info g;
        if (texres_generator_get(i, &g) != TEXRES_OK)
            continue;
        printf("%s: %s\n", g.name, g.summary);
        for (int k = 0; k < g.param_count; k++)
            printf("    %-12s %-16s %s\n", g.params[k].name,
                   g.params[k].default_value[0] ? g.params[k].default_value : "\"\"", g.params[k].help);
    }
}

static unsigned char to_byte(float v)
{
    if (!(v > 0))
        return 0;
    if (v >= 1)
        return 255;
    return (unsigned char)(v * 255.0f + 0.5f);
}

int texres_cmd_synth(int argc, char **argv)
{
    const char *gen = NULL, *out = NULL;
    long width = SYNTH_DEFAULT_SIDE, height = SYNTH_DEFAULT_SIDE, channels = 3;
    texres_param params[SYNTH_MAX_PARAMS];
    int nparams = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            cli_help(stdout, usage, SYNTH_DEFAULT_SIDE, SYNTH_DEFAULT_SIDE);
            fprintf(stdout, "\n%s", cli_exit_help);
            return CLI_EXIT_OK;
        } else if (!strcmp(a, "--list")) {
            list_generators();
            return CLI_EXIT_OK;
        } else if (!strcmp(a, "--width") || !strcmp(a, "--height") || !strcmp(a, "--channels")) {
            long *dst = a[2] == 'w' ? &width : a[2] == 'h' ? &height : &channels;
            long hi = a[2] == 'c' ? 4 : 65536;
            if (i + 1 >= argc)
                return cli_fail(CLI_EXIT_USAGE, "synth: %s needs a value", a);
            if (!cli_parse_int(argv[++i], 1, hi, dst))
                return cli_fail(CLI_EXIT_USAGE, "synth: %s %s: expected an integer in 1..%ld", a, argv[i], hi);
        } else if (!strcmp(a, "--param")) {
            if (i + 1 >= argc)
                return cli_fail(CLI_EXIT_USAGE, "synth: --param needs KEY=VALUE");
            char *kv = argv[++i], *eq = strchr(kv, '=');
            if (!eq || eq == kv)
                return cli_fail(CLI_EXIT_USAGE, "synth: --param %s: expected KEY=VALUE", kv);
            if (nparams == SYNTH_MAX_PARAMS)
                return cli_fail(CLI_EXIT_USAGE, "synth: more than %d --param", SYNTH_MAX_PARAMS);
            *eq = 0; /* argv is ours to split */
            params[nparams].key = kv;
            params[nparams].value = eq + 1;
            nparams++;
        } else if (!strcmp(a, "-o") || !strcmp(a, "--output")) {
            if (i + 1 >= argc)
                return cli_fail(CLI_EXIT_USAGE, "synth: %s needs a path", a);
            out = argv[++i];
        } else if (a[0] == '-') {
            return cli_unknown(a);
        } else if (!gen) {
            gen = a;
        } else {
            return cli_fail(CLI_EXIT_USAGE, "synth: one generator only (got %s and %s)", gen, a);
        }
    }
    if (!gen)
        return cli_fail(CLI_EXIT_USAGE, "synth: no generator given (texres synth --list names them)");
    if (!out)
        return cli_fail(CLI_EXIT_USAGE, "synth: no output given (-o OUT.png)");
    int checked = cli_check_output("--output", out, ".png");
    if (checked != CLI_EXIT_OK)
        return checked;
    size_t n = (size_t)width * (size_t)height * (size_t)channels;
    float *pixels = malloc(n * sizeof *pixels);
    unsigned char *bytes = malloc(n);
    texres_context *ctx = NULL;
    int code = CLI_EXIT_OK;
    if (!pixels || !bytes) {
        code = cli_fail(CLI_EXIT_INPUT, "synth: out of memory for %ldx%ld", width, height);
        goto done;
    }
    if (cli_context_create(&ctx) != TEXRES_OK) {
        code = cli_fail(CLI_EXIT_INPUT, "synth: cannot create a context");
        goto done;
    }
    double t0 = now_ms();
    texres_result r = texres_synth_run(ctx, gen, params, nparams, (int)width, (int)height, (int)channels, pixels);
    double ms = now_ms() - t0;
    if (r != TEXRES_OK) {
        /* A bad generator name or parameter is a usage error; a bad exemplar is input. */
        code = r == TEXRES_ERROR_INVALID_ARGUMENT ? CLI_EXIT_USAGE : CLI_EXIT_INPUT;
        cli_fail(code, "%s", texres_context_error(ctx));
        goto done;
    }
    for (size_t i = 0; i < n; i++)
        bytes[i] = to_byte(pixels[i]);
    texres_image img = {(int)width, (int)height, (int)channels, bytes};
    if (texres_image_save_png(ctx, out, &img) != TEXRES_OK) {
        code = cli_fail_ctx(ctx);
        goto done;
    }
    printf("%s %ldx%ld in %.1f ms (%d threads) -> %s\n", gen, width, height, ms, texres_context_threads(ctx), out);
done:
    texres_context_release(ctx);
    free(pixels);
    free(bytes);
    return code;
}
