/* Shared by the subcommands of the texres CLI, which use only the public API.
 * Each subcommand lives in its own cmd_<name>.c as
 *     int texres_cmd_<name>(int argc, char **argv)   (argv[0] = subcommand name)
 * handles --help itself, and returns the process exit code. */
#ifndef TEXRES_CLI_H
#define TEXRES_CLI_H

#include "texres/texres.h"

#include <stdbool.h>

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

/* Prints "texres: <message>" to stderr and returns code. */
int cli_fail(int code, const char *fmt, ...) CLI_PRINTF(2, 3);
/* Prints "texres: <context error>" (which names the file) and returns 1. */
int cli_fail_ctx(const texres_context *ctx);

/* A context for a subcommand: warnings on stderr, a progress bar on stderr
 * when it is a terminal (and CI is unset). */
texres_result cli_context_create(texres_context **out_ctx);

/* Number parsing; false on junk or out of range. */
bool cli_parse_int(const char *s, long lo, long hi, long *out);
bool cli_parse_float(const char *s, double lo, double hi, double *out);

int texres_cmd_estimate(int argc, char **argv);
int texres_cmd_demo_scene(int argc, char **argv);

#endif
