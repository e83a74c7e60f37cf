/* texres — the command-line tool. Dispatches to one file per subcommand and
 * holds the helpers they share; like every subcommand it uses only the
 * public API. Also the process's own state: the input options every context
 * is made with, and the registry of temporary files that SIGINT, SIGTERM and
 * SIGHUP remove before the process dies of the signal. */
#include "cli.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/syscall.h>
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

/* ------------------------------------------------ temporaries and signals
 * Slots of fixed size, so the handler touches no allocator and no lock:
 * a slot is claimed by an atomic exchange of its state (0 free, 1 being
 * written, 2 a file, 3 a folder) and its path written before it is published. */
#define TEMP_SLOTS 256
#define TEMP_PATH 4096
static char temp_paths[TEMP_SLOTS][TEMP_PATH];
static _Atomic int temp_state[TEMP_SLOTS];

static void temp_event(void *user, const char *path, int is_folder, int created)
{
    (void)user;
    size_t n = strlen(path);
    if (n >= TEMP_PATH)
        return; /* too long to keep: removed on every path but a signal */
    for (int i = 0; i < TEMP_SLOTS; i++) {
        int want = created ? 0 : (is_folder ? 3 : 2);
        if (atomic_load(&temp_state[i]) != want || (!created && strcmp(temp_paths[i], path) != 0))
            continue;
        if (created) {
            int free_slot = 0;
            if (!atomic_compare_exchange_strong(&temp_state[i], &free_slot, 1))
                continue;
            memcpy(temp_paths[i], path, n + 1);
            atomic_store(&temp_state[i], is_folder ? 3 : 2);
        } else {
            atomic_store(&temp_state[i], 0);
        }
        return;
    }
}

/* The entries of a temporary folder (flat: the bake writes no subfolders),
 * then the folder, with system calls only: getdents64 is what readdir runs. */
static void remove_folder(const char *path)
{
    /* again while another thread still puts a file in it */
    for (int tries = 0; tries < 4 && rmdir(path) != 0 && errno == ENOTEMPTY; tries++) {
        int fd = open(path, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
        if (fd < 0)
            break;
        char buf[8192];
        long got;
        while ((got = syscall(SYS_getdents64, fd, buf, sizeof buf)) > 0)
            for (long off = 0; off < got;) {
                const char *name = buf + off + 19; /* d_ino 8, d_off 8, d_reclen 2, d_type 1 */
                unsigned short reclen;
                memcpy(&reclen, buf + off + 16, sizeof reclen);
                if (strcmp(name, ".") != 0 && strcmp(name, "..") != 0)
                    unlinkat(fd, name, 0);
                off += reclen;
            }
        close(fd);
    }
}

static void on_signal(int sig)
{
    for (int pass = 2; pass <= 3; pass++) /* files, then folders */
        for (int i = 0; i < TEMP_SLOTS; i++)
            if (atomic_load(&temp_state[i]) == pass) {
                if (pass == 2)
                    unlink(temp_paths[i]);
                else
                    remove_folder(temp_paths[i]);
            }
    /* die of the signal itself, so the parent sees it */
    signal(sig, SIG_DFL);
    raise(sig);
}

static void install_signal_handlers(void)
{
    static bool done;
    if (done)
        return;
    done = true;
    static const int sigs[] = {SIGINT, SIGTERM, SIGHUP};
    for (size_t k = 0; k < sizeof sigs / sizeof sigs[0]; k++) {
        struct sigaction sa;
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = on_signal;
        sigfillset(&sa.sa_mask); /* one handler at a time */
        struct sigaction old;
        if (sigaction(sigs[k], NULL, &old) == 0 && old.sa_handler == SIG_IGN)
            continue; /* nohup's SIGHUP stays ignored */
        sigaction(sigs[k], &sa, NULL);
    }
}

/* ------------------------------------------------ input options */

static struct {
    uint64_t max_memory;
    bool allow_truncated;
} cli_input;

const char cli_input_help[] =
    "input:\n"
    "  --max-memory BYTES       budget of decoded pixels and geometry for the whole run, checked\n"
    "                           from headers before decoding; K, M, G suffixes (default: half of\n"
    "                           the physical memory and of ulimit -v, 256M to 64G)\n"
    "  --allow-truncated        decode an image whose file ends early, with a warning naming it\n"
    "                           (default: an error)\n";

int cli_parse_input_option(int argc, char **argv, int *i)
{
    const char *a = argv[*i];
    if (!strcmp(a, "--allow-truncated")) {
        cli_input.allow_truncated = true;
        *i += 1;
        return 1;
    }
    if (strcmp(a, "--max-memory") != 0)
        return 0;
    const char *v = cli_take_value(argc, argv, i);
    if (!v)
        return -1;
    uint64_t b;
    if (!cli_parse_bytes(v, &b) || b < ((uint64_t)1 << 20)) {
        cli_usage("--max-memory '%s' is not a size of at least 1M (BYTES, or with K, M or G)", v);
        return -1;
    }
    cli_input.max_memory = b;
    *i += 1;
    return 1;
}

texres_result cli_context_create(texres_context **out_ctx)
{
    install_signal_handlers();
    static progress_state progress;
    const char *ci = getenv("CI");
    bool tty = isatty(2) && !(ci && *ci);
    texres_context_options o = {
        .log_level = TEXRES_LOG_WARNING,
        .progress = tty ? progress_bar : NULL,
        .progress_user = &progress,
        .limits = {.max_memory = cli_input.max_memory},
        .allow_truncated = cli_input.allow_truncated,
        .temp = temp_event,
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

bool cli_parse_bytes(const char *s, uint64_t *out)
{
    if (!s || *s < '0' || *s > '9' || strpbrk(s, "xX")) /* decimal only: strtod reads hex too */
        return false;
    char *end;
    double v = strtod(s, &end), mul = 1;
    if (*end == 'K' || *end == 'k')
        mul = 1024, end++;
    else if (*end == 'M' || *end == 'm')
        mul = 1048576, end++;
    else if (*end == 'G' || *end == 'g')
        mul = 1073741824, end++;
    if (*end || !(v * mul < 1.8e19)) /* below 2^64; NaN fails too */
        return false;
    *out = (uint64_t)(v * mul);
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

/* glibc's malloc takes memory from the kernel 4 KiB at a time, and each page
 * costs a fault when first touched: about 15,000 in a warm estimate of
 * Showroom, a third of its CPU time in a virtual machine (bench/README.md).
 * Its tunables ask instead for transparent huge pages (one fault per 2 MiB)
 * and a heap grown 64 MiB at a time, but glibc reads them once, at start-up:
 * so the CLI runs itself again, once, with them set: about 12 ms of loading
 * the libraries again, so not for a --help. Not where the user set
 * GLIBC_TUNABLES (theirs stand), a tool is preloaded (valgrind) or the
 * dynamic loader was run by name (/proc/self/exe is then the loader, which
 * would take the command for a program), and never again in the process it
 * starts (the variable is then set). */
#define CLI_TUNABLES "glibc.malloc.hugetlb=1:glibc.malloc.top_pad=67108864"

static void exec_with_huge_pages(int argc, char **argv)
{
#if defined(__linux__) && defined(__GLIBC__)
    for (int i = 1; i < argc; i++)
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h"))
            return;
    const char *t = getenv("GLIBC_TUNABLES");
    if (t) {
        if (!strcmp(t, CLI_TUNABLES))
            unsetenv("GLIBC_TUNABLES"); /* ours, read: not for the commands a bake runs */
        return;
    }
    char exe[4096];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0 || getenv("LD_PRELOAD"))
        return;
    exe[n] = 0;
    const char *base = strrchr(exe, '/') ? strrchr(exe, '/') + 1 : exe;
    if (!strncmp(base, "ld-", 3) || !strncmp(base, "ld.so", 5) || setenv("GLIBC_TUNABLES", CLI_TUNABLES, 0) != 0)
        return;
    execv("/proc/self/exe", argv);
    unsetenv("GLIBC_TUNABLES"); /* no exec: this process goes on as it is */
#else
    (void)argc, (void)argv;
#endif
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
    exec_with_huge_pages(argc, argv);
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (!strcmp(argv[1], commands[i].name)) {
            cli_command = commands[i].name;
            return commands[i].run(argc - 1, argv + 1);
        }
    return cli_fail(CLI_EXIT_USAGE, "unknown command '%s' (try 'texres --help')", argv[1]);
}
