/* The option grammar every command follows, in one place so the commands
 * cannot drift apart (docs/cli.md):
 *  - options are --lower-case-words, a value is the next argument, and the
 *    command's main output is -o/--output; an option a command does not
 *    use is unknown to it (refused), never accepted and ignored;
 *  - a usage error is one line, "texres: CMD: <what> (try 'texres CMD
 *    --help')", and exit 2; bad input or I/O is "texres: <file>: <what>"
 *    and exit 1;
 *  - a value that is not one of the choices lists them;
 *  - an output file's extension names its format and must be one the
 *    option writes; its folder must exist, checked before any work. */
#include "cli.h"

#include <dirent.h>
#include <errno.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

const char *cli_command;

const char cli_exit_help[] =
    "exit status:\n"
    "  0  done\n"
    "  1  bad input or I/O: a file that cannot be read, is malformed, or an output that\n"
    "     cannot be written (\"texres: <file>: <what>\")\n"
    "  2  bad usage: an unknown option, a bad or missing value (\"texres: <command>: <what>\n"
    "     (try 'texres <command> --help')\")\n";

void cli_help(FILE *f, const char *fmt, ...)
{
    static char text[65536]; /* the CLI is one thread; the longest help is under 8 KiB */
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    for (const char *p = text; *p;) {
        const char *open = strchr(p, '{'), *close = open ? strchr(open, '}') : NULL;
        if (!close) {
            fputs(p, f);
            break;
        }
        size_t k = (size_t)(close - open - 1);
        if (k == 0 || k >= 96 || strspn(open + 1, "abcdefghijklmnopqrstuvwxyz0123456789_.:") != k) {
            fwrite(p, 1, (size_t)(open - p) + 1, f); /* a brace of the text itself (JSON) */
            p = open + 1;
            continue;
        }
        fwrite(p, 1, (size_t)(open - p), f);
        char name[96];
        snprintf(name, sizeof name, "%.*s", (int)k, open + 1);
        char *suffix = strchr(name, ':');
        if (suffix)
            *suffix++ = 0;
        texres_option_info o;
        if (texres_option_find(name, &o) != TEXRES_OK)
            fprintf(f, "{?%s}", name);
        else if (suffix && !strcmp(suffix, "deg"))
            fprintf(f, "%.1f", strtod(o.default_value, NULL) * 180.0 / 3.14159265358979323846);
        else
            fputs(o.default_value, f);
        p = close + 1;
    }
}

double cli_default(const char *name)
{
    texres_option_info o;
    return texres_option_find(name, &o) == TEXRES_OK ? strtod(o.default_value, NULL) : 0;
}

int cli_usage(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fputs("texres: ", stderr);
    if (cli_command)
        fprintf(stderr, "%s: ", cli_command);
    vfprintf(stderr, fmt, ap);
    if (cli_command)
        fprintf(stderr, " (try 'texres %s --help')", cli_command);
    fputc('\n', stderr);
    va_end(ap);
    return CLI_EXIT_USAGE;
}

int cli_unknown(const char *arg) { return cli_usage("unknown option '%s'", arg); }

int cli_choice(const char *opt, const char *val, const char *const *names, int n)
{
    for (int j = 0; j < n; j++)
        if (!strcmp(val, names[j]))
            return j;
    char list[512] = "";
    for (int j = 0; j < n; j++) {
        strncat(list, names[j], sizeof list - strlen(list) - 1);
        strncat(list, j + 1 < n ? ", " : "", sizeof list - strlen(list) - 1);
    }
    cli_usage("%s '%s' is not one of: %s", opt, val, list);
    return -1;
}

const char *cli_take_value(int argc, char **argv, int *i)
{
    if (*i + 1 >= argc) {
        cli_usage("%s needs a value", argv[*i]);
        return NULL;
    }
    *i += 1;
    return argv[*i];
}

/* The folder part of path ("." when it has none), in buf. */
static const char *folder_of(const char *path, char *buf, size_t n)
{
    const char *slash = strrchr(path, '/');
    if (!slash)
        return ".";
    size_t k = slash == path ? 1 : (size_t)(slash - path);
    if (k >= n)
        k = n - 1;
    memcpy(buf, path, k);
    buf[k] = 0;
    return buf;
}

static int folder_writable(const char *path, const char *folder)
{
    struct stat st;
    if (stat(folder, &st) != 0)
        return cli_fail(CLI_EXIT_INPUT, "%s: folder '%s' does not exist", path, folder);
    if (!S_ISDIR(st.st_mode))
        return cli_fail(CLI_EXIT_INPUT, "%s: '%s' is not a folder", path, folder);
    if (access(folder, W_OK | X_OK) != 0)
        return cli_fail(CLI_EXIT_INPUT, "%s: folder '%s' is not writable", path, folder);
    return CLI_EXIT_OK;
}

int cli_check_output(const char *opt, const char *path, const char *ext)
{
    size_t n = strlen(path), m = strlen(ext);
    if (!*path)
        return cli_usage("%s needs a file name", opt);
    if (n <= m || strcasecmp(path + n - m, ext) != 0)
        return cli_usage("%s '%s': the name must end in %s, the format it writes", opt, path, ext);
    struct stat st;
    if (stat(path, &st) == 0 && S_ISDIR(st.st_mode))
        return cli_fail(CLI_EXIT_INPUT, "%s: is a folder", path);
    char buf[4096];
    return folder_writable(path, folder_of(path, buf, sizeof buf));
}

int cli_check_output_dir(const char *opt, const char *dir, bool nested, bool nonempty_ok)
{
    if (!*dir)
        return cli_usage("%s needs a folder", opt);
    struct stat st;
    if (stat(dir, &st) == 0) {
        if (!S_ISDIR(st.st_mode))
            return cli_fail(CLI_EXIT_INPUT, "%s: exists and is not a folder", dir);
        if (!nonempty_ok) {
            int any = cli_dir_has_entries(dir);
            if (any < 0)
                return cli_fail(CLI_EXIT_INPUT, "%s: %s", dir, strerror(errno));
            if (any)
                return cli_fail(CLI_EXIT_INPUT, "%s: folder is not empty (--force writes into it)", dir);
        }
        return access(dir, W_OK | X_OK) == 0 ? CLI_EXIT_OK
                                              : cli_fail(CLI_EXIT_INPUT, "%s: folder is not writable", dir);
    }
    /* to be made: its nearest existing ancestor (nested) or its parent must be a writable folder */
    char buf[4096];
    snprintf(buf, sizeof buf, "%s", dir);
    size_t n = strlen(buf);
    while (n > 1 && buf[n - 1] == '/')
        buf[--n] = 0;
    for (;;) {
        char *slash = strrchr(buf, '/');
        const char *parent = !slash ? "." : slash == buf ? "/" : (*slash = 0, buf);
        if (stat(parent, &st) == 0 || !nested || !slash)
            return folder_writable(dir, parent);
    }
}

int cli_dir_has_entries(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        return -1;
    struct dirent *e;
    int any = 0;
    while (!any && (e = readdir(d)))
        any = strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0;
    closedir(d);
    return any;
}
