/* texres — the command-line tool. Dispatches to one file per subcommand and
 * holds the helpers they share; like every subcommand it uses only the
 * public API. */
#include "cli.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

int cli_fail(int code, const char *fmt, ...)
{
    char msg[4096];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (code == CLI_EXIT_USAGE) { /* the grammar's one line, with the hint (cli_args.c) */
        size_t n = cli_command ? strlen(cli_command) : 0;
        const char *m = n && !strncmp(msg, cli_command, n) && msg[n] == ':' && msg[n + 1] == ' ' ? msg + n + 2 : msg;
        return cli_usage("%s", m);
    }
    fprintf(stderr, "texres: %s\n", msg);
    return code;
}

int cli_fail_ctx(const texres_context *ctx)
{
    const char *m = texres_context_error(ctx);
    return cli_fail(CLI_EXIT_INPUT, "%s", m && *m ? m : "failed");
}

typedef struct progress_state {
    double last;
    char stage[32];
    int shown;
} progress_state;

static double wall_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

/* A one-line bar on the terminal, redrawn at most 10 times a second and
 * only once the stage has run for 300 ms, so quick runs print nothing. */
static int progress_bar(void *user, const char *stage, uint64_t done, uint64_t total)
{
    static double started;
    progress_state *p = user;
    double now = wall_ms();
    if (strncmp(p->stage, stage, sizeof p->stage - 1) != 0) {
        snprintf(p->stage, sizeof p->stage, "%s", stage);
        started = now;
        p->last = 0;
    }
    bool finished = done >= total;
    if (finished) {
        if (p->shown)
            fprintf(stderr, "\r\033[K");
        p->shown = 0;
        p->stage[0] = 0;
        return 0;
    }
    if (now - started < 300 || now - p->last < 100)
        return 0;
    p->last = now;
    int width = 30, fill = total ? (int)(width * done / total) : 0;
    /* time left at the stage's rate so far, once there is a rate to go by */
    char left[32] = "";
    if (done > 0 && total > done && now - started > 1000) {
        double s = (now - started) / 1e3 * (double)(total - done) / (double)done;
        if (s < 100)
            snprintf(left, sizeof left, ", %.0f s left", s);
        else
            snprintf(left, sizeof left, ", %d min %02d s left", (int)(s / 60), (int)s % 60);
    }
    fprintf(stderr, "\r%-10s [%.*s%*s] %3d%%%s\033[K", stage, fill, "##############################", width - fill, "",
            total ? (int)(100 * done / total) : 0, left);
    fflush(stderr);
    p->shown = 1;
    return 0;
}

texres_result cli_context_create(texres_context **out_ctx)
{
    static progress_state progress;
    const char *ci = getenv("CI");
    bool tty = isatty(2) && !(ci && *ci);
    texres_context_options o = {
        .log_level = TEXRES_LOG_WARNING,
        .progress = tty ? progress_bar : NULL,
        .progress_user = &progress,
    };
    return texres_context_create(&o, out_ctx);
}

bool cli_parse_int(const char *s, long lo, long hi, long *out)
{
    if (!s || !*s)
        return false;
    char *end;
    long v = strtol(s, &end, 10);
    if (*end || v < lo || v > hi)
        return false;
    *out = v;
    return true;
}

bool cli_parse_float(const char *s, double lo, double hi, double *out)
{
    if (!s || !*s)
        return false;
    char *end;
    double v = strtod(s, &end);
    if (*end || !isfinite(v) || v < lo || v > hi)
        return false;
    *out = v;
    return true;
}

static const struct command {
    const char *name;
    int (*run)(int, char **);
    const char *summary;
} commands[] = {
    {"estimate", texres_cmd_estimate, "how many texels each texture needs for a view"},
    {"bake", texres_cmd_bake, "write the scene with every texture at the size the view needs"},
    {"merge", texres_cmd_merge, "add up the reports of separate estimates (a shot's frames) into one"},
    {"demo-scene", texres_cmd_demo_scene, "write the built-in default scene"},
    {"render", texres_cmd_render, "path-trace a view of a scene into a PNG"},
    {"compare", texres_cmd_compare, "MSE, PSNR and SSIM between two PNGs"},
    {"experiment", texres_cmd_experiment, "original vs baked textures: memory, MSE, PSNR, SSIM"},
    {"synth", texres_cmd_synth, "run a built-in texture generator at a size (--list names them)"},
};

static void usage(FILE *f)
{
    fprintf(f, "usage: texres COMMAND [options]   (texres COMMAND --help for its options)\n\ncommands:\n");
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        fprintf(f, "  %-12s %s\n", commands[i].name, commands[i].summary);
    fprintf(f, "\n  --version    the library's version\n  --help       this text\n\n%s", cli_exit_help);
}

int main(int argc, char **argv)
{
    if (argc < 2)
        return cli_fail(CLI_EXIT_USAGE, "no command (try 'texres --help')");
    if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help"))
        return usage(stdout), CLI_EXIT_OK;
    if (!strcmp(argv[1], "--version")) {
        printf("texres %s\n", texres_version()); /* the library it runs with */
        return CLI_EXIT_OK;
    }
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (!strcmp(argv[1], commands[i].name)) {
            cli_command = commands[i].name;
            return commands[i].run(argc - 1, argv + 1);
        }
    return cli_fail(CLI_EXIT_USAGE, "unknown command '%s' (try 'texres --help')", argv[1]);
}
