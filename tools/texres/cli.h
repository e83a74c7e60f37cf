/* Shared by the subcommands of the texres CLI, which use only the public API.
 * Each subcommand lives in its own cmd_<name>.c as
 *     int texres_cmd_<name>(int argc, char **argv)   (argv[0] = subcommand name)
 * handles --help itself, and returns the process exit code. */
#ifndef TEXRES_CLI_H
#define TEXRES_CLI_H

#include "texres/texres.h"

#include <stdbool.h>
#include <stdio.h>

enum {
    CLI_EXIT_OK = 0,
    CLI_EXIT_INPUT = 1, /* bad input file, failed work */
    CLI_EXIT_USAGE = 2, /* bad command line */
};

#if defined(__GNUC__)
#define CLI_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define CLI_PRINTF(a, b)
#endif

/* ------------------------------------------------ the grammar (cli_args.c)
 * Every command follows it; its rules are at the top of cli_args.c and in
 * docs/cli.md. A command's --help lists one option per line, as
 *     "  -o, --output OUT.png    text"   or   "  --flag                  text",
 * which tests/test_cli.c (cli::grammar) walks for every command. */

/* The running command's name, set by main before it dispatches. */
extern const char *cli_command;
/* Prints a --help text: printf's fmt, then every "{name}" replaced by the
 * library's default of option name (texres_option_find: "{estimate.cap}"),
 * "{name:deg}" by a radian default in degrees (other braces, JSON's, print
 * as they are). Defaults are never typed
 * into help texts (cli::defaults checks). An unknown name prints as
 * "{?name}". */
void cli_help(FILE *f, const char *fmt, ...) CLI_PRINTF(2, 3);
/* The library's default of an option field as a number (texres_option_find:
 * "view.width", "render.spp"); 0 for an unknown name or one that is not. */
double cli_default(const char *name);
/* "exit status:" and the table of exit codes, for --help. */
extern const char cli_exit_help[];
/* A usage error: one line "texres: CMD: <message> (try 'texres CMD --help')"
 * on stderr; returns CLI_EXIT_USAGE. */
int cli_usage(const char *fmt, ...) CLI_PRINTF(1, 2);
/* cli_usage("unknown option 'ARG'"). */
int cli_unknown(const char *arg);
/* The value after the option at argv[*i] (advancing *i to it), or NULL
 * after a usage error when there is none. */
const char *cli_take_value(int argc, char **argv, int *i);
/* Index of val in names, or -1 after a usage error that lists them all. */
int cli_choice(const char *opt, const char *val, const char *const *names, int n);
/* Before any work: the output file path of option opt must end in ext
 * (its format; else a usage error) and its folder must exist and be
 * writable (else exit 1). CLI_EXIT_OK when it may be written. */
int cli_check_output(const char *opt, const char *path, const char *ext);
/* The same for an output folder: an existing one must be a folder, and
 * empty unless nonempty_ok; a new one's parent (nested: its nearest
 * existing ancestor) must be a writable folder. */
int cli_check_output_dir(const char *opt, const char *dir, bool nested, bool nonempty_ok);
/* 1 when dir has entries, 0 when empty, -1 when it cannot be read. */
int cli_dir_has_entries(const char *dir);

/* Prints "texres: <message>" to stderr and returns code. */
int cli_fail(int code, const char *fmt, ...) CLI_PRINTF(2, 3);
/* Prints "texres: <context error>" (which names the file) and returns 1. */
int cli_fail_ctx(const texres_context *ctx);

/* A context for a subcommand: warnings on stderr, a progress bar on stderr
 * when it is a terminal (and CI is unset), the input options, and its
 * temporary files removed if the process gets SIGINT, SIGTERM or SIGHUP
 * (handlers installed on the first call). */
texres_result cli_context_create(texres_context **out_ctx);

/* The input options of the commands that read images (estimate, bake,
 * render, experiment): --max-memory and --allow-truncated, kept for every
 * context cli_context_create makes. Returns as cli_parse_view_option. */
extern const char cli_input_help[];
int cli_parse_input_option(int argc, char **argv, int *i);

/* Number parsing; false on junk or out of range. */
bool cli_parse_int(const char *s, long lo, long hi, long *out);
bool cli_parse_float(const char *s, double lo, double hi, double *out);
/* "512", "64K", "1.5G": bytes, with an optional K, M or G (powers of 1024). */
bool cli_parse_bytes(const char *s, uint64_t *out);

/* If argv[*i] is one of the count names (options that take a value), sets
 * *out_value to the argument after it, advances *i past both and returns 1;
 * returns 0 when it is none of them; prints "<option> needs a value" and
 * returns -1 when the value is missing. */
int cli_option_value(int argc, char **argv, int *i, const char *const *names, size_t count, const char **out_value);

/* View options shared by estimate, bake, render and experiment: --width
 * --height --camera --lookat --up --yfov and the many-view ones; and the
 * estimate options of estimate, bake and experiment. */
#define CLI_MAX_LOOKATS 256

typedef struct cli_view_args {
    int width, height;
    const char *camera;          /* "N", "N,M,...", "all" or NULL */
    bool have_lookat;
    texres_camera_desc lookat;   /* the first --lookat */
    int lookat_count;            /* --lookat may repeat: every one is a view */
    float lookats[CLI_MAX_LOOKATS][6];
    float yfov;                  /* radians, 0: default */
    bool single;                 /* set by a command of one view: the many-view options are not its */
    /* animated cameras: --frames N, --fps F, --time T0:T1 */
    bool animate;
    texres_frames_options frames;
    /* --orbit N views, --orbit-elevation A:B degrees */
    texres_orbit_options orbit;
} cli_view_args;

/* Text for --help listing the options cli_parse_view_option takes: the
 * view's, and the estimate's (with e not NULL; its --method lines say
 * whether this build has the raster backend). */
extern const char cli_view_help[];
/* The many-view options (--frames --fps --time --orbit --orbit-elevation),
 * for commands that take more than one view (estimate, bake). */
extern const char cli_views_help[];
const char *cli_estimate_help_text(void);
#define cli_estimate_help cli_estimate_help_text()

/* If argv[*i] is one of the shared options, consumes it (and its value),
 * advances *i past it and returns 1; returns 0 when it is not one; prints a
 * usage error and returns -1 on a bad value. With e NULL (a command that
 * does not estimate: render) the estimate options are not among them. */
int cli_parse_view_option(int argc, char **argv, int *i, cli_view_args *v, texres_estimate_options *e);

/* The views the arguments name for this scene, in this order: the cameras
 * (--camera N, a list or all; each sampled at every frame time when
 * animated), every --lookat, then the --orbit views; the default (the
 * library's first camera, else framing) when none is named. *out_views is malloc'ed; free() it. Prints the
 * error and returns an exit code on failure, CLI_EXIT_OK on success. */
int cli_make_views(const texres_scene *scene, const cli_view_args *v, texres_view **out_views, int *out_count);

/* The end of every scene command's argument loop: an unknown option is a
 * usage error (one line); any other argument is the
 * scene, of which there is one. Returns CLI_EXIT_OK when a was taken as the
 * scene, else the exit code to return. */
int cli_scene_arg(const char *cmd, const char *a, const char **scene_path, void (*help)(FILE *));

/* Creates the command's context, loads the scene and makes its views
 * (out_views NULL: none made; bake --report).
 * Prints the error and returns its exit code on failure; whatever was made
 * is in the outputs either way (release them: NULL is fine). */
int cli_open_scene(const char *path, const cli_view_args *v, texres_context **out_ctx, texres_scene **out_scene,
                   texres_view **out_views, int *out_count);

int texres_cmd_estimate(int argc, char **argv);
int texres_cmd_demo_scene(int argc, char **argv);

/* Render options shared by render and experiment (cmd_render.c): --spp
 * --seed --env --env-intensity --exposure --max-depth --clamp
 * --texture-filter --footprint; same contract as cli_parse_view_option. */
extern const char cli_render_help[];
int cli_parse_render_option(int argc, char **argv, int *i, texres_render_options *o);
/* One compare result as a JSON object, no newline (cmd_compare.c). */
int cli_write_compare_json(FILE *f, const texres_compare_result *r);
int texres_cmd_render(int argc, char **argv);
int texres_cmd_compare(int argc, char **argv);
int texres_cmd_experiment(int argc, char **argv);
int texres_cmd_bake(int argc, char **argv);
int texres_cmd_merge(int argc, char **argv);
/* The scene path a report names (its "scene" member) into buf; false when none. */
bool cli_report_scene(const char *report, char *buf, size_t n);
/* The per-texture memory table of an estimate (the paper's Table 1: original
 * and chosen size and bytes, ratio; totals), on stdout (cli_table.c). */
void cli_print_table(const texres_estimate *est);
int texres_cmd_synth(int argc, char **argv);

/* Pictures (cli_picture.c), 8-bit RGB pixels of width w and height h. */
/* s in 3x5 glyphs (digits, '+', '<', '-'), white, each glyph scale^2 pixels. */
void cli_draw_text(uint8_t *px, int w, int h, int x, int y, const char *s, int scale);
/* The difference of a and b in false colour (black: none, red: the largest
 * difference of any channel), with a strip under it: the colour ramp from
 * 0 to that largest difference, in 8-bit levels, written at its end.
 * out->pixels is malloc'ed (free()). Returns the largest difference, or -1
 * when a and b do not match or memory runs out. */
int cli_diff_picture(const texres_image *a, const texres_image *b, texres_image *out);

#endif
