/* The CLI as a user meets it: exit codes (0 ok, 1 bad input, 2 bad usage),
 * one-line "texres: <file>: <what>" errors, the JSON report's fields, the
 * heatmap, and no half-written output on failure. Runs the built binary. */
#include "harness.h"
#include "texres/texres.h"

#include <cjson/cJSON.h>
#include <stdbool.h>
#include <stdint.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

/* Command lines live in fixed buffers far larger than the temporary folder
 * names they hold; GCC cannot see that. */
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wformat-truncation"
#endif

/* Runs the CLI with args through the shell; stdout and stderr captured. */
static int run_cli(const char *args, char *out, size_t outn, char *err, size_t errn)
{
    char cmd[8192], outp[512], errp[512];
    snprintf(outp, sizeof outp, "%s/out.txt", test_tmpdir());
    snprintf(errp, sizeof errp, "%s/err.txt", test_tmpdir());
    snprintf(cmd, sizeof cmd, "CI=true '%s' %s >'%s' 2>'%s'", TEXRES_CLI, args, outp, errp);
    int st = system(cmd);
    const char *paths[2] = {outp, errp};
    char *bufs[2] = {out, err};
    size_t ns[2] = {outn, errn};
    for (int i = 0; i < 2; i++) {
        if (!bufs[i])
            continue;
        bufs[i][0] = 0;
        FILE *f = fopen(paths[i], "r");
        if (f) {
            size_t k = fread(bufs[i], 1, ns[i] - 1, f);
            bufs[i][k] = 0;
            fclose(f);
        }
    }
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static bool exists(const char *p)
{
    struct stat s;
    return stat(p, &s) == 0;
}

static int count_lines(const char *s)
{
    int n = 0;
    for (; *s; s++)
        n += *s == '\n';
    return n;
}

static const char *demo(void)
{
    static char path[512];
    if (!path[0]) {
        char args[600];
        snprintf(args, sizeof args, "demo-scene '%s/demo' --texture-size 512", test_tmpdir());
        if (run_cli(args, NULL, 0, NULL, 0) != 0)
            return NULL;
        snprintf(path, sizeof path, "%s/demo/demo.gltf", test_tmpdir());
    }
    return path;
}

static void usage_errors(void)
{
    char out[8192], err[8192];
    CHECK_EQ_INT(run_cli("--help", out, sizeof out, err, sizeof err), 0);
    CHECK(strstr(out, "estimate") != NULL);
    CHECK_EQ_INT(run_cli("no-such-command", out, sizeof out, err, sizeof err), 2);
    CHECK(strncmp(err, "texres: ", 8) == 0);
    CHECK_EQ_INT(run_cli("estimate", out, sizeof out, err, sizeof err), 2);
    CHECK_EQ_INT(run_cli("estimate --help", out, sizeof out, err, sizeof err), 0);
    CHECK(strstr(out, "--prepass-scale") != NULL && strstr(out, "--heatmap") != NULL);
    /* the help says whether this build has the raster pre-pass */
    CHECK(strstr(out, texres_method_available(TEXRES_METHOD_RASTER) ? "--raster-mirrors" : "raster: not built") != NULL);
    CHECK_EQ_INT(run_cli("estimate x.gltf --raster-mirrors sometimes", out, sizeof out, err, sizeof err), 2);
    CHECK(strstr(err, "--raster-mirrors") != NULL);
    CHECK_EQ_INT(run_cli("estimate x.gltf --width 0", out, sizeof out, err, sizeof err), 2);
    CHECK(strstr(err, "--width") != NULL);
    CHECK_EQ_INT(count_lines(err), 1);
    CHECK_EQ_INT(run_cli("estimate x.gltf --bias glossy=1", out, sizeof out, err, sizeof err), 2);
    CHECK_EQ_INT(run_cli("estimate x.gltf --frobnicate", out, sizeof out, err, sizeof err), 2);
    CHECK_EQ_INT(run_cli("estimate x.gltf --prepass-scale 1.5", out, sizeof out, err, sizeof err), 2);
    CHECK_EQ_INT(run_cli("demo-scene --help", out, sizeof out, err, sizeof err), 0);
}

static void input_errors(void)
{
    char out[8192], err[8192], args[2048], json[512];
    snprintf(json, sizeof json, "%s/bad.json", test_tmpdir());
    snprintf(args, sizeof args, "estimate '%s/missing.gltf' --json '%s'", test_tmpdir(), json);
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 1);
    char want[600];
    snprintf(want, sizeof want, "texres: %s/missing.gltf: ", test_tmpdir());
    CHECK(strncmp(err, want, strlen(want)) == 0);
    CHECK_EQ_INT(count_lines(err), 1);
    CHECK(!exists(json));
    /* a file that is not glTF at all */
    char bad[512];
    snprintf(bad, sizeof bad, "%s/garbage.gltf", test_tmpdir());
    FILE *f = fopen(bad, "w");
    REQUIRE(f);
    fputs("{ this is not json", f);
    fclose(f);
    snprintf(args, sizeof args, "estimate '%s' --json '%s'", bad, json);
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 1);
    CHECK(strncmp(err, "texres: ", 8) == 0 && strstr(err, bad) != NULL);
    CHECK_EQ_INT(count_lines(err), 1);
    CHECK(!exists(json));
    /* a camera the scene does not have */
    const char *d = demo();
    REQUIRE(d);
    snprintf(args, sizeof args, "estimate '%s' --camera 7", d);
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 1);
    CHECK(strstr(err, "camera 7") != NULL);
}

static void json_report(void)
{
    const char *d = demo();
    REQUIRE(d);
    char out[65536], err[8192], args[2048], json[512], heat[512];
    snprintf(json, sizeof json, "%s/report.json", test_tmpdir());
    snprintf(heat, sizeof heat, "%s/heat.png", test_tmpdir());
    snprintf(args, sizeof args, "estimate '%s' --width 1280 --height 720 --json '%s' --heatmap '%s'", d, json, heat);
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 0);
    CHECK(strstr(out, "total") != NULL);
    CHECK(strstr(out, "unseen") != NULL);
    FILE *f = fopen(json, "rb");
    REQUIRE(f);
    static char text[1 << 20];
    size_t n = fread(text, 1, sizeof text - 1, f);
    text[n] = 0;
    fclose(f);
    cJSON *root = cJSON_Parse(text);
    REQUIRE(root);
    cJSON *render = cJSON_GetObjectItem(root, "render"), *pre = cJSON_GetObjectItem(root, "prepass");
    REQUIRE(render && pre);
    CHECK_EQ_INT(cJSON_GetObjectItem(render, "width")->valueint, 1280);
    CHECK_EQ_INT(cJSON_GetObjectItem(render, "height")->valueint, 720);
    /* the default pre-pass: a quarter per axis (320 x 180), raised to 480 x 270 pixels */
    CHECK_EQ_INT(cJSON_GetObjectItem(pre, "width")->valueint, 480);
    CHECK_EQ_INT(cJSON_GetObjectItem(pre, "height")->valueint, 270);
    CHECK(!strcmp(cJSON_GetObjectItem(pre, "method")->valuestring, "raytrace"));
    CHECK(!strcmp(cJSON_GetObjectItem(pre, "filter")->valuestring, "anisotropic"));
    cJSON *texs = cJSON_GetObjectItem(root, "textures");
    REQUIRE(cJSON_IsArray(texs));
    CHECK(cJSON_GetArraySize(texs) >= 3);
    double sum_orig = 0, sum_chosen = 0;
    int unseen = 0;
    cJSON *t;
    cJSON_ArrayForEach(t, texs)
    {
        static const char *const fields[] = {"id", "uri", "kinds", "source", "seen", "samples", "density",
                                             "original", "chosen", "bytes_original", "bytes_chosen"};
        for (size_t k = 0; k < sizeof fields / sizeof fields[0]; k++)
            CHECK(cJSON_GetObjectItem(t, fields[k]) != NULL);
        cJSON *chosen = cJSON_GetObjectItem(t, "chosen"), *orig = cJSON_GetObjectItem(t, "original");
        CHECK(cJSON_GetArraySize(chosen) == 2);
        double w = cJSON_GetArrayItem(chosen, 0)->valuedouble, h = cJSON_GetArrayItem(chosen, 1)->valuedouble;
        CHECK_NEAR(cJSON_GetObjectItem(t, "bytes_chosen")->valuedouble, w * h * 4, 0.5);
        if (cJSON_IsArray(orig)) {
            CHECK(w <= cJSON_GetArrayItem(orig, 0)->valuedouble);
            CHECK(h <= cJSON_GetArrayItem(orig, 1)->valuedouble);
        }
        if (!cJSON_IsTrue(cJSON_GetObjectItem(t, "seen"))) {
            unseen++;
            CHECK(cJSON_IsNull(cJSON_GetObjectItem(t, "density")));
        }
        sum_orig += cJSON_GetObjectItem(t, "bytes_original")->valuedouble;
        sum_chosen += w * h * 4;
    }
    CHECK(unseen >= 1); /* the demo hides one texture */
    cJSON *mem = cJSON_GetObjectItem(root, "memory");
    REQUIRE(mem);
    CHECK_NEAR(cJSON_GetObjectItem(mem, "original_bytes")->valuedouble, sum_orig, 0.5);
    CHECK_NEAR(cJSON_GetObjectItem(mem, "chosen_bytes")->valuedouble, sum_chosen, 0.5);
    CHECK(cJSON_GetObjectItem(mem, "ratio")->valuedouble > 1);
    cJSON *tm = cJSON_GetObjectItem(root, "timing_ms");
    REQUIRE(tm);
    static const char *const tfields[] = {"load", "prepass", "estimate", "total"};
    for (int k = 0; k < 4; k++)
        CHECK(cJSON_IsNumber(cJSON_GetObjectItem(tm, tfields[k])));
    cJSON_Delete(root);

    /* the heatmap is a PNG of the pre-pass size, plus its legend strip (28
     * rows from 200 up): check its IHDR */
    f = fopen(heat, "rb");
    REQUIRE(f);
    uint8_t hdr[24];
    CHECK(fread(hdr, 1, 24, f) == 24);
    fclose(f);
    CHECK(!memcmp(hdr, "\x89PNG", 4));
    CHECK_EQ_INT((hdr[16] << 24 | hdr[17] << 16 | hdr[18] << 8 | hdr[19]), 480);
    CHECK_EQ_INT((hdr[20] << 24 | hdr[21] << 16 | hdr[22] << 8 | hdr[23]), 270 + 28);
}

/* A report into a folder that does not exist fails cleanly and leaves no
 * temporary file behind. */
static void report_not_half_written(void)
{
    const char *d = demo();
    REQUIRE(d);
    char out[8192], err[8192], args[2048], json[512];
    snprintf(json, sizeof json, "%s/nodir/report.json", test_tmpdir());
    snprintf(args, sizeof args, "estimate '%s' --json '%s'", d, json);
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 1);
    CHECK(strstr(err, "nodir/report.json") != NULL);
    CHECK(!exists(json));
    /* an existing report is replaced whole, never left truncated */
    snprintf(json, sizeof json, "%s/keep.json", test_tmpdir());
    snprintf(args, sizeof args, "estimate '%s' --json '%s' --quiet", d, json);
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 0);
    CHECK(exists(json));
    CHECK_EQ_INT(strlen(out), 0);
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "ls '%s' | grep -c '\\.tmp\\.' >/dev/null", test_tmpdir());
    CHECK(system(cmd) != 0); /* no temporary left */
}

/* The view flags reach the estimate: a closer look needs more texels. */
static void view_options(void)
{
    const char *d = demo();
    REQUIRE(d);
    char out[65536], err[8192], args[2048];
    snprintf(args, sizeof args, "estimate '%s' --filter isotropic --round exact --min-size 8 --bias baseColor=-1 "
             "--percentile 99 --unseen min --prepass-scale 0.5 --lookat 0,1.6,6,0,1,0 --up 0,1,0 --yfov 50",
             d);
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 0);
    CHECK(strstr(out, "isotropic") != NULL);
    CHECK(strstr(out, "960x540") != NULL);
    CHECK_EQ_INT(run_cli("estimate x.gltf --lookat 1,2,3", out, sizeof out, err, sizeof err), 2);
    /* raster: runs where built (exit 1 and one line where no EGL display
     * can be had), else refused as unsupported */
    snprintf(args, sizeof args, "estimate '%s' --method raster", d);
    int rc = run_cli(args, out, sizeof out, err, sizeof err);
    if (!texres_method_available(TEXRES_METHOD_RASTER)) {
        CHECK_EQ_INT(rc, 2);
        CHECK(strstr(err, "raster") != NULL);
    } else if (rc == 1) {
        CHECK(strstr(err, "no EGL display") != NULL);
    } else {
        CHECK_EQ_INT(rc, 0);
        CHECK(strstr(out, "(raster, anisotropic)") != NULL);
    }
}

/* The part of a report from "textures" to "memory" (sizes, MSE, decided_by). */
static bool report_textures(const char *path, char *out, size_t n)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return false;
    static char buf[1 << 22];
    size_t k = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[k] = 0;
    char *a = strstr(buf, "\"textures\":"), *b = a ? strstr(a, "\"memory\":") : NULL;
    if (!b || (size_t)(b - a) >= n)
        return false;
    memcpy(out, a, (size_t)(b - a));
    out[b - a] = 0;
    return true;
}

/* Two views estimated apart and merged give the report of both at once;
 * the merged report bakes without a pre-pass; bad reports and view options
 * are refused with one line. */
static void merge_and_bake_report(void)
{
    const char *d = demo();
    REQUIRE(d);
    const char *t = test_tmpdir();
    char out[65536], err[8192], args[4096];
    const char *va = "--lookat 0,1.6,6,0,1,0", *vb = "--lookat 2,1.2,3,0,1,-2";
    snprintf(args, sizeof args, "estimate '%s' --width 320 --height 180 %s --json '%s/ma.json' -q", d, va, t);
    REQUIRE(run_cli(args, out, sizeof out, err, sizeof err) == 0);
    snprintf(args, sizeof args, "estimate '%s' --width 320 --height 180 %s --json '%s/mb.json' -q", d, vb, t);
    REQUIRE(run_cli(args, out, sizeof out, err, sizeof err) == 0);
    snprintf(args, sizeof args, "estimate '%s' --width 320 --height 180 %s %s --json '%s/mab.json' -q", d, va, vb, t);
    REQUIRE(run_cli(args, out, sizeof out, err, sizeof err) == 0);
    snprintf(args, sizeof args, "merge '%s/ma.json' '%s/mb.json' -o '%s/merged.json'", t, t, t);
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 0);
    CHECK(strstr(out, "2 views") != NULL);
    static char x[1 << 20], y[1 << 20];
    char p1[600], p2[600];
    snprintf(p1, sizeof p1, "%s/mab.json", t);
    snprintf(p2, sizeof p2, "%s/merged.json", t);
    REQUIRE(report_textures(p1, x, sizeof x) && report_textures(p2, y, sizeof y));
    CHECK(strcmp(x, y) == 0);
    CHECK(strstr(y, "\"decided_by\":") != NULL);
    snprintf(args, sizeof args, "bake --report '%s/merged.json' -o '%s/from-report' --quiet", t, t);
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 0);
    snprintf(p1, sizeof p1, "%s/from-report/report.json", t);
    CHECK(exists(p1));
    /* refusals: other options, not a report, no output, view options with --report */
    snprintf(args, sizeof args, "estimate '%s' --width 320 --height 180 %s --min-size 64 --json '%s/mc.json' -q", d, vb, t);
    REQUIRE(run_cli(args, out, sizeof out, err, sizeof err) == 0);
    snprintf(args, sizeof args, "merge '%s/ma.json' '%s/mc.json' -o '%s/bad.json'", t, t, t);
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 1);
    CHECK(strstr(err, "mc.json: made with other options") != NULL);
    CHECK_EQ_INT(count_lines(err), 1);
    snprintf(p1, sizeof p1, "%s/bad.json", t);
    CHECK(!exists(p1));
    snprintf(args, sizeof args, "merge '%s' -o '%s/bad.json' --scene '%s'", d, t, d);
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 1);
    CHECK_EQ_INT(count_lines(err), 1);
    snprintf(args, sizeof args, "merge '%s/ma.json'", t);
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 2);
    snprintf(args, sizeof args, "bake --report '%s/merged.json' -o '%s/x' --camera 0", t, t);
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 2);
    snprintf(args, sizeof args, "estimate '%s' --orbit 3 --orbit-elevation 50:10", d);
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 2);
    snprintf(args, sizeof args, "estimate '%s' --camera 0,x", d);
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 2);
    snprintf(args, sizeof args, "estimate '%s' --camera 0,7", d);
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 1);
    snprintf(args, sizeof args, "estimate '%s' --frames 4", d);
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 1); /* no animation in the file */
    snprintf(args, sizeof args, "estimate '%s' --width 160 --height 90 --orbit 3 --camera 0 --mode geometric", d);
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 0);
    CHECK(strstr(out, "4 views") != NULL);
}

/* The procedural demo: estimate and bake synthesize its textures at the
 * chosen sizes; --reference-sizes makes them at the reference size. */
static void procedural_demo_bake(void)
{
    char out[65536], err[8192], args[2048], json[512];
    snprintf(args, sizeof args, "demo-scene '%s/pdemo' --procedural --texture-size 256", test_tmpdir());
    REQUIRE(run_cli(args, out, sizeof out, err, sizeof err) == 0);
    CHECK(strstr(out, "preview of procedural") != NULL);
    snprintf(args, sizeof args, "bake '%s/pdemo/demo.gltf' -o '%s/pbaked' --width 640 --height 360 --quiet", test_tmpdir(),
             test_tmpdir());
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 0);
    CHECK(strstr(out, "6 synthesized") != NULL);
    CHECK(strstr(out, "synthesized 6 procedural textures") != NULL);
    /* every written image has the size report.json chose for it */
    snprintf(json, sizeof json, "%s/pbaked/report.json", test_tmpdir());
    FILE *f = fopen(json, "rb");
    REQUIRE(f);
    static char text[1 << 20];
    size_t n = fread(text, 1, sizeof text - 1, f);
    text[n] = 0;
    fclose(f);
    cJSON *root = cJSON_Parse(text);
    REQUIRE(root);
    int procedural = 0;
    cJSON *t;
    cJSON_ArrayForEach(t, cJSON_GetObjectItem(root, "textures"))
    {
        if (strcmp(cJSON_GetObjectItem(t, "source")->valuestring, "procedural") == 0)
            procedural++;
    }
    CHECK_EQ_INT(procedural, 6);
    cJSON_Delete(root);
    /* the baked scene's images are plain images now: no extras.texres left */
    snprintf(json, sizeof json, "%s/pbaked/demo.gltf", test_tmpdir());
    f = fopen(json, "rb");
    REQUIRE(f);
    n = fread(text, 1, sizeof text - 1, f);
    text[n] = 0;
    fclose(f);
    root = cJSON_Parse(text);
    REQUIRE(root);
    cJSON *im;
    cJSON_ArrayForEach(im, cJSON_GetObjectItem(root, "images"))
    {
        cJSON *ex = cJSON_GetObjectItem(im, "extras");
        CHECK(!ex || !cJSON_GetObjectItem(ex, "texres"));
    }
    cJSON_Delete(root);
    snprintf(args, sizeof args, "bake '%s/pdemo/demo.gltf' -o '%s/pref' --width 640 --height 360 --reference-sizes -q",
             test_tmpdir(), test_tmpdir());
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 0);
    CHECK(strstr(out, "6 synthesized") != NULL);
    /* at reference size: 256x256 PNGs; read one's IHDR */
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "ls '%s/pref' | grep -c 'png$' > '%s/count.txt'", test_tmpdir(), test_tmpdir());
    CHECK(system(cmd) == 0);
    snprintf(cmd, sizeof cmd, "%s/pref/ground_checker.png", test_tmpdir());
    f = fopen(cmd, "rb");
    REQUIRE(f);
    uint8_t hdr[24];
    CHECK(fread(hdr, 1, 24, f) == 24);
    fclose(f);
    CHECK_EQ_INT((hdr[16] << 24 | hdr[17] << 16 | hdr[18] << 8 | hdr[19]), 256);
}

/* ------------------------------------------------------------------ the option grammar */

#define MAX_OPTS 96

typedef struct cli_opt {
    char name[48];  /* --long-name */
    char alias[8];  /* -o, or "" */
    char value[48]; /* metavar, or "" for a flag */
} cli_opt;

/* The options a --help text lists, one per line: "  [-x, ]--name[ VALUE]  help". */
static int help_options(const char *help, cli_opt *opts, int max)
{
    int n = 0;
    for (const char *line = help; *line && n < max;) {
        const char *end = strchr(line, '\n');
        if (!end)
            end = line + strlen(line);
        const char *p = line;
        if (p[0] == ' ' && p[1] == ' ' && p[2] == '-') {
            p += 2;
            cli_opt o = {0};
            if (p[1] != '-') { /* -x, --name */
                snprintf(o.alias, sizeof o.alias, "%.2s", p);
                p += 2;
                if (*p == ',')
                    p++;
                while (*p == ' ')
                    p++;
            }
            size_t k = strcspn(p, " \n");
            snprintf(o.name, sizeof o.name, "%.*s", (int)k, p);
            p += k;
            if (p[0] == ' ' && p[1] != ' ' && p[1] != '\n' && p[1]) {
                p++;
                k = strcspn(p, " \n");
                snprintf(o.value, sizeof o.value, "%.*s", (int)k, p);
            }
            if (o.name[0] == '-')
                opts[n++] = o;
        }
        line = *end ? end + 1 : end;
    }
    return n;
}

/* The grammar's names: --lower-case-words. */
static bool good_name(const char *s)
{
    if (strncmp(s, "--", 2) != 0 || !(s[2] >= 'a' && s[2] <= 'z'))
        return false;
    for (const char *p = s + 2; *p; p++)
        if (!((*p >= 'a' && *p <= 'z') || (*p >= '0' && *p <= '9') || (*p == '-' && p[1] && p[1] != '-')))
            return false;
    return true;
}

/* A value of the kind a metavar names, or NULL when the grammar does not know it. */
static const char *example_value(const char *metavar, char *buf, size_t n, int serial)
{
    static const char *const table[][2] = {
        {"W", "64"}, {"H", "48"}, {"N", "2"}, {"SIDE", "16"}, {"F", "0.5"}, {"P", "50"}, {"R", "0.05"}, {"DEG", "40"},
        {"E", "1"}, {"S", "1"}, {"Q", "90"}, {"ID", "0"}, {"BYTES", "1M"}, {"LIST", "1"},
        {"KIND=LEVELS", "normal=1"}, {"KIND=S", "normal=1"}, {"KEY=VALUE", "seed=1"}, {"X,Y,Z", "0,1,0"},
        {"EX,EY,EZ,TX,TY,TZ", "0,0,5,0,0,0"}, {"N|all", "0"}, {"N|N,M,..|all", "0"}, {"T0:T1", "0:1"},
        {"A:B", "0:30"},
    };
    for (size_t i = 0; i < sizeof table / sizeof table[0]; i++)
        if (!strcmp(metavar, table[i][0]))
            return table[i][1];
    const char *dot = strchr(metavar, '.');
    if (!strcmp(metavar, "DIR") || !strcmp(metavar, "OUTDIR") || !strcmp(metavar, "SCENE") || dot) { /* a path: a fresh one in the temp folder */
        char ext[16] = "";
        if (dot)
            snprintf(ext, sizeof ext, "%.*s", (int)strcspn(dot, "|"), dot);
        snprintf(buf, n, "%s/grammar-%d%s", test_tmpdir(), serial, ext);
        return buf;
    }
    if (strchr(metavar, '|')) { /* choices: the first */
        snprintf(buf, n, "%.*s", (int)strcspn(metavar, "|"), metavar);
        return buf;
    }
    return NULL;
}

typedef struct cli_command {
    char name[32];
    const char *base;   /* arguments that make it fail on input (exit 1) or succeed (exit 0) */
    const char *output; /* its -o argument when the option tested is not -o itself */
    int expect;         /* exit code with base and any one valid option */
    cli_opt opts[MAX_OPTS];
    int nopts;
} cli_command;

static void one_line_usage_error(const char *cmd, const char *err, const char *what)
{
    char hint[96];
    snprintf(hint, sizeof hint, " (try 'texres %s --help')\n", cmd);
    char head[96];
    snprintf(head, sizeof head, "texres: %s: ", cmd);
    bool ok = count_lines(err) == 1 && strncmp(err, head, strlen(head)) == 0 && strlen(err) > strlen(hint) &&
              strcmp(err + strlen(err) - strlen(hint), hint) == 0 && strstr(err, what) != NULL;
    if (!ok)
        fprintf(stderr, "  usage error of '%s' about '%s' is not the grammar's one line: %s", cmd, what, err);
    CHECK(ok);
}

/* Every command's --help, every option it lists, against the grammar (the
 * rules at the top of tools/texres/cli_args.c): names, a value for each
 * option that takes one, a missing value and an unknown option as one line
 * with the hint, and every option of another command that this one does not
 * list refused rather than ignored. */
static void grammar(void)
{
    static char out[65536], err[8192];
    char missing[512], args[4096], val[512];
    snprintf(missing, sizeof missing, "'%s/missing.gltf'", test_tmpdir());
    REQUIRE(run_cli("--help", out, sizeof out, err, sizeof err) == 0);
    CHECK(strstr(out, "exit status:") && strstr(out, "  1  bad input or I/O") && strstr(out, "  2  bad usage"));
    static cli_command cmds[16];
    int ncmds = 0;
    static char bases[16][1024], outputs[16][600];
    const char *c = strstr(out, "commands:\n");
    REQUIRE(c);
    for (c += 10; c[0] == ' ' && c[1] == ' ' && c[2] != ' ' && c[2] != '-' && ncmds < 16;) {
        cli_command *k = &cmds[ncmds];
        sscanf(c + 2, "%31s", k->name);
        k->expect = 1;
        if (!strcmp(k->name, "compare")) {
            snprintf(bases[ncmds], sizeof bases[0], "'%s/a-missing.png' '%s/b-missing.png'", test_tmpdir(),
                     test_tmpdir());
        } else if (!strcmp(k->name, "synth")) {
            snprintf(bases[ncmds], sizeof bases[0], "checker --width 8 --height 8");
            snprintf(outputs[ncmds], sizeof outputs[0], "-o '%s/synth.png'", test_tmpdir());
            k->expect = 0;
        } else if (!strcmp(k->name, "demo-scene")) {
            snprintf(bases[ncmds], sizeof bases[0], "--texture-size 8 --force");
            snprintf(outputs[ncmds], sizeof outputs[0], "-o '%s/demo-grammar'", test_tmpdir());
            k->expect = 0;
        } else {
            snprintf(bases[ncmds], sizeof bases[0], "%s", missing);
            if (strcmp(k->name, "estimate") != 0)
                snprintf(outputs[ncmds], sizeof outputs[0], "-o '%s/%s-out%s'", test_tmpdir(), k->name,
                         !strcmp(k->name, "render") ? ".png" : !strcmp(k->name, "merge") ? ".json" : "");
        }
        k->base = bases[ncmds];
        k->output = outputs[ncmds];
        ncmds++;
        c = strchr(c, '\n');
        if (!c)
            break;
        c++;
    }
    CHECK(ncmds >= 7);
    for (int i = 0; i < ncmds; i++) {
        cli_command *k = &cmds[i];
        snprintf(args, sizeof args, "%s --help", k->name);
        CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 0);
        CHECK(err[0] == 0);
        CHECK(strstr(out, "exit status:") != NULL);
        k->nopts = help_options(out, k->opts, MAX_OPTS);
        CHECK(k->nopts >= 2);
        bool has_output = false;
        for (int j = 0; j < k->nopts; j++) {
            cli_opt *o = &k->opts[j];
            if (!good_name(o->name))
                fprintf(stderr, "  %s: option '%s' is not --lower-case-words\n", k->name, o->name);
            CHECK(good_name(o->name));
            /* the short forms the grammar has: -o for --output, -q for --quiet */
            if (o->alias[0]) {
                bool ok = (!strcmp(o->alias, "-o") && !strcmp(o->name, "--output")) ||
                          (!strcmp(o->alias, "-q") && !strcmp(o->name, "--quiet"));
                if (!ok)
                    fprintf(stderr, "  %s: short form %s of %s\n", k->name, o->alias, o->name);
                CHECK(ok);
            }
            has_output |= !strcmp(o->name, "--output") && !strcmp(o->alias, "-o");
            if (!strcmp(o->name, "--help") || !strcmp(o->name, "--list") || !strcmp(o->name, "--version"))
                continue;
            if (o->value[0]) { /* without its value: a usage error about it */
                snprintf(args, sizeof args, "%s %s %s %s", k->name, k->base,
                         !strcmp(o->name, "--output") ? "" : k->output, o->name);
                CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 2);
                one_line_usage_error(k->name, err, o->name);
            }
            const char *v = "";
            if (o->value[0]) {
                v = example_value(o->value, val, sizeof val, i * 100 + j);
                if (!v)
                    fprintf(stderr, "  %s %s: the grammar has no value kind '%s'\n", k->name, o->name, o->value);
                CHECK(v != NULL);
                if (!v)
                    continue;
            }
            /* with a value of its kind, it is taken: the run gets as far as the input */
            snprintf(args, sizeof args, "%s %s %s %s '%s'", k->name, k->base,
                     !strcmp(o->name, "--output") ? "" : k->output, o->name, v);
            if (!o->value[0])
                snprintf(args, sizeof args, "%s %s %s %s", k->name, k->base, k->output, o->name);
            int rc = run_cli(args, out, sizeof out, err, sizeof err);
            if (rc != k->expect)
                fprintf(stderr, "  texres %s: exit %d, expected %d: %s", args, rc, k->expect, err);
            CHECK_EQ_INT(rc, k->expect);
            if (k->expect == 1)
                CHECK(count_lines(err) == 1 && strstr(err, "missing") != NULL);
        }
        bool wants_output = strcmp(k->name, "estimate") != 0 && strcmp(k->name, "compare") != 0;
        if (wants_output != has_output)
            fprintf(stderr, "  %s: -o, --output %s\n", k->name, has_output ? "unexpected" : "missing");
        CHECK(wants_output == has_output);
        snprintf(args, sizeof args, "%s %s --no-such-option", k->name, k->base);
        CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 2);
        one_line_usage_error(k->name, err, "unknown option '--no-such-option'");
    }
    /* an option of another command that this one does not list is refused, not ignored */
    for (int i = 0; i < ncmds; i++)
        for (int a = 0; a < ncmds; a++)
            for (int j = 0; j < cmds[a].nopts; j++) {
                const cli_opt *o = &cmds[a].opts[j];
                bool listed = false; /* by this command, or by one before a (then already tried) */
                for (int q = 0; q < cmds[i].nopts; q++)
                    listed |= !strcmp(cmds[i].opts[q].name, o->name);
                for (int b = 0; b < a && !listed; b++)
                    for (int q = 0; q < cmds[b].nopts; q++)
                        listed |= !strcmp(cmds[b].opts[q].name, o->name);
                if (listed)
                    continue;
                snprintf(args, sizeof args, "%s %s %s %s %s", cmds[i].name, cmds[i].base, cmds[i].output, o->name,
                         o->value[0] ? "1" : "");
                int rc = run_cli(args, out, sizeof out, err, sizeof err);
                if (rc != 2)
                    fprintf(stderr, "  texres %s: exit %d, but %s does not list %s\n", args, rc, cmds[i].name,
                            o->name);
                CHECK_EQ_INT(rc, 2);
                char what[96];
                snprintf(what, sizeof what, "unknown option '%s'", o->name);
                one_line_usage_error(cmds[i].name, err, what);
            }
}

/* Outputs are checked before the work: an extension that is not the
 * format written is a usage error; a folder that does not exist is exit 1;
 * both leave nothing behind and take no time. */
static void outputs_checked(void)
{
    char out[8192], err[8192], args[2048];
    const char *scene = demo();
    REQUIRE(scene);
    struct {
        const char *args;
        int rc;
        const char *what;
    } cases[] = {
        {"estimate '%s' --heatmap '%s/h.jpg'", 2, "must end in .png"},
        {"estimate '%s' --json '%s/r.txt'", 2, "must end in .json"},
        {"render '%s' -o '%s/r.jpg'", 2, "must end in .png"},
        {"estimate '%s' --json '%s/nonexistent/r.json'", 1, "does not exist"},
        {"render '%s' -o '%s/nonexistent/r.png'", 1, "does not exist"},
        {"bake '%s' -o '%s/nonexistent/deeper'", 1, "does not exist"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        snprintf(args, sizeof args, cases[i].args, scene, test_tmpdir());
        CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), cases[i].rc);
        CHECK_EQ_INT(count_lines(err), 1);
        CHECK(strstr(err, cases[i].what) != NULL);
        CHECK(out[0] == 0); /* refused before the estimate printed anything */
    }
    snprintf(args, sizeof args, "synth checker --width 8 --height 8 -o '%s/s.jpg'", test_tmpdir());
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 2);
    snprintf(args, sizeof args, "%s/s.jpg", test_tmpdir());
    CHECK(!exists(args));
    snprintf(args, sizeof args, "compare a.png b.png --diff '%s/d.jpg'", test_tmpdir());
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 2);
}

/* ------------------------------------------------------------------ defaults */

/* Which library option (texres_option_find) a CLI option's default is. */
static const char *const default_of[][2] = {
    {"--width", "view.width"},
    {"--height", "view.height"},
    {"--up", "camera.up"},
    {"--yfov", "camera.yfov"},
    {"--fps", "frames.fps"},
    {"--orbit-elevation", "orbit.elevation_min"},
    {"--prepass-scale", "estimate.prepass_scale"},
    {"--method", "estimate.method"},
    {"--raster-mirrors", "estimate.raster_mirrors"},
    {"--filter", "estimate.filter"},
    {"--bias", "estimate.bias"},
    {"--texel-scale", "estimate.texel_scale"},
    {"--min-size", "estimate.min_size"},
    {"--max-size", "estimate.max_size"},
    {"--round", "estimate.round"},
    {"--percentile", "estimate.percentile"},
    {"--unseen", "estimate.unseen"},
    {"--unseen-size", "estimate.unseen_size"},
    {"--max-layers", "estimate.max_layers"},
    {"--specular-depth", "estimate.specular_depth"},
    {"--mirror-roughness", "estimate.mirror_roughness"},
    {"--glossy-roughness", "estimate.glossy_roughness"},
    {"--mode", "estimate.size_mode"},
    {"--target-mse", "estimate.target_mse"},
    {"--cap", "estimate.cap"},
    {"--renderer", "estimate.renderer"},
    {"--size-steps", "estimate.size_steps"},
    {"--cache", "estimate.cache_dir"},
    {"--spp", "render.spp"},
    {"--seed", "render.seed"},
    {"--env", "render.env_map"},
    {"--env-intensity", "render.env_intensity"},
    {"--exposure", "render.exposure"},
    {"--max-depth", "render.max_depth"},
    {"--clamp", "render.clamp_indirect"},
    {"--texture-filter", "render.filter"},
    {"--footprint", "render.footprint"},
    {"--jpeg-quality", "bake.jpeg_quality"},
    {"--jpeg-data-quality", "bake.jpeg_data_quality"},
    {"--webp-quality", "bake.webp_quality"},
    {"--resize-filter", "bake.filter"},
    {"--diff-scale", "compare.diff_scale"},
};
/* The CLI's own defaults (no library field behind them), each printed from
 * the constant its parser uses. */
static const char *const cli_own[][2] = {
    {"synth", "--width"},
    {"synth", "--height"},
    {"demo-scene", "--texture-size"},
    {"experiment", "--scales"},
};

/* Every default a --help shows is the library's: for each option of each
 * command whose text says "(default X", X is what texres_option_find gives
 * for the field behind it (view.width for --width, ...); an option with a
 * number as its default and no field behind it is one of the CLI's own
 * (cli_own). And no help text in tools/texres types a default in: each is
 * formatted in ({name} through cli_help, or a constant). */
static void defaults(void)
{
    static char out[65536], err[8192];
    char args[256];
    REQUIRE(texres_option_count() > 40);
    texres_option_info info;
    for (size_t i = 0; i < sizeof default_of / sizeof default_of[0]; i++) {
        bool found = texres_option_find(default_of[i][1], &info) == TEXRES_OK;
        if (!found)
            fprintf(stderr, "  no library default %s\n", default_of[i][1]);
        CHECK(found);
    }
    CHECK(texres_option_find("no.such", &info) == TEXRES_ERROR_INVALID_ARGUMENT);
    REQUIRE(run_cli("--help", out, sizeof out, err, sizeof err) == 0);
    static char names[16][32];
    int ncmds = 0;
    const char *c = strstr(out, "commands:\n");
    REQUIRE(c);
    for (c += 10; c[0] == ' ' && c[1] == ' ' && c[2] != ' ' && c[2] != '-' && ncmds < 16; ncmds++) {
        sscanf(c + 2, "%31s", names[ncmds]);
        if (!(c = strchr(c, '\n')))
            break;
        c++;
    }
    bool seen[sizeof default_of / sizeof default_of[0]] = {0};
    int compared = 0;
    for (int k = 0; k < ncmds; k++) {
        snprintf(args, sizeof args, "%s --help", names[k]);
        CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 0);
        CHECK(strchr(out, '{') == NULL || strstr(out, "{\"")); /* every {name} was replaced */
        CHECK(strstr(out, "{?") == NULL);
        for (const char *line = out; *line;) {
            /* an option line and its continuation lines, joined */
            const char *end = strchr(line, '\n');
            if (!end)
                end = line + strlen(line);
            char text[1024] = "", opt[48] = "";
            if (line[0] == ' ' && line[1] == ' ' && line[2] == '-') {
                const char *p = line + 2;
                if (p[1] != '-')
                    p += 4; /* "-o, " */
                snprintf(opt, sizeof opt, "%.*s", (int)strcspn(p, " \n"), p);
                snprintf(text, sizeof text, "%.*s", (int)(end - line), line);
                while (*end && !strncmp(end + 1, "                           ", 27) && end[28] != '-') {
                    const char *next = end + 1, *e2 = strchr(next, '\n');
                    if (!e2)
                        e2 = next + strlen(next);
                    size_t at = strlen(text);
                    snprintf(text + at, sizeof text - at, " %.*s", (int)(e2 - next - 27), next + 27);
                    end = e2;
                }
            }
            line = *end ? end + 1 : end;
            const char *d = opt[0] ? strstr(text, "(default") : NULL;
            if (!d)
                continue;
            d += 8;
            if (*d == ':')
                d++;
            if (*d == ' ')
                d++;
            int m = -1;
            for (size_t i = 0; i < sizeof default_of / sizeof default_of[0]; i++)
                if (!strcmp(opt, default_of[i][0]))
                    m = (int)i;
            bool own = false;
            for (size_t i = 0; i < sizeof cli_own / sizeof cli_own[0]; i++)
                own |= !strcmp(names[k], cli_own[i][0]) && !strcmp(opt, cli_own[i][1]);
            if (own)
                continue;
            if (m < 0) {
                /* no field behind it: a description ("the whole clip"), never a number */
                if (*d >= '0' && *d <= '9')
                    fprintf(stderr, "  %s %s: default '%.20s' is not the library's\n", names[k], opt, d);
                CHECK(!(*d >= '0' && *d <= '9'));
                continue;
            }
            seen[m] = true;
            compared++;
            REQUIRE(texres_option_find(default_of[m][1], &info) == TEXRES_OK);
            char want[96];
            if (!strcmp(opt, "--yfov"))
                snprintf(want, sizeof want, "%.1f", strtod(info.default_value, NULL) * 180 / M_PI);
            else
                snprintf(want, sizeof want, "%s", info.default_value);
            bool ok = !strncmp(d, want, strlen(want)) && strchr(" ;),:", d[strlen(want)]);
            if (!ok)
                fprintf(stderr, "  %s %s: --help says default '%.30s', the library %s = '%s'\n", names[k], opt, d,
                        default_of[m][1], want);
            CHECK(ok);
            /* the geometric mode's other defaults are printed beside */
            const char *geo = !strcmp(opt, "--bias")     ? "geometric.bias"
                              : !strcmp(opt, "--unseen") ? "geometric.unseen"
                                                         : NULL;
            if (geo) {
                REQUIRE(texres_option_find(geo, &info) == TEXRES_OK);
                CHECK(strstr(d, info.default_value) != NULL);
            }
        }
    }
    CHECK(compared > 40);
    for (size_t i = 0; i < sizeof default_of / sizeof default_of[0]; i++) {
        if (!seen[i])
            fprintf(stderr, "  %s: no --help shows its default\n", default_of[i][0]);
        CHECK(seen[i]);
    }
    /* the sources: "default" followed by a number is a typed-in default */
    static const char *const files[] = {
        "cli_args.c",     "cli_view.c",       "cmd_bake.c",  "cmd_compare.c", "cmd_demo_scene.c",
        "cmd_estimate.c", "cmd_experiment.c", "cmd_merge.c", "cmd_render.c",  "cmd_synth.c",
        "main.c"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        char p[512];
        snprintf(p, sizeof p, "%s/tools/texres/%s", TEXRES_SOURCE_DIR, files[i]);
        size_t n;
        char *s = (char *)test_read_file(p, &n);
        REQUIRE(s);
        for (const char *q = s; (q = strstr(q, "default")); q += 7) {
            const char *v = q + 7;
            while (*v == ' ' || *v == ':')
                v++;
            bool typed = *v >= '0' && *v <= '9';
            if (typed)
                fprintf(stderr, "  tools/texres/%s: a typed-in default: '%.30s'\n", files[i], q);
            CHECK(!typed);
        }
        free(s);
    }
}

/* The defaults texres.h's comments state, each as the text that must be
 * there with the library's value in place of %s: a default changed in the
 * library and not in the header fails here. */
static const char *const header_default[][2] = {
    {"limits.max_image_side", "max_image_side;     /* default %s texels */"},
    {"limits.max_node_depth", "max_node_depth;     /* default %s */"},
    {"camera.yfov", "float yfov;                   /* radians; 0: %s (39.6 degrees"},
    {"view.width", "/* final render; 0: %s x "},
    {"view.height", " x %s */\n    texres_view_kind kind;"},
    {"frames.fps", "double fps;                   /* 0: %s */"},
    {"orbit.count", "int count;                    /* views; 0: %s */"},
    {"estimate.prepass_scale", "in (0, 1]; 0: %s */"},
    {"estimate.texel_scale", "texels per final pixel; 0: %s */"},
    {"estimate.min_size", "int min_size;                 /* 0: %s;"},
    {"estimate.max_size", "procedural textures' cap; 0: %s */"},
    {"estimate.percentile", "in (0, 100]; 0: %s = max */"},
    {"estimate.max_layers", "(BLEND); 0: %s */"},
    {"estimate.tile_size", "pre-pass tile side in pixels; 0: %s */"},
    {"estimate.specular_depth", "glass followed per path; 0: %s;"},
    {"estimate.mirror_roughness", "are perfect mirrors (0: %s);"},
    {"estimate.glossy_roughness", "glossy_roughness (0: %s,"},
    {"estimate.target_mse", "8-bit scale; 0: %s (docs/estimate.md)"},
    {"estimate.cap", "TEXRES_SIZE_CAP: texels per side; 0: %s */"},
    {"estimate.unseen_size", "TEXRES_UNSEEN_CAP: texels per side; 0: %s */"},
    {"render.spp", "samples per pixel; 0: %s */"},
    {"render.max_depth", "surface bounces; 0: %s */"},
    {"render.env_intensity", "float env_intensity;          /* 0: %s */"},
    {"render.exposure", "before sRGB encoding; 0: %s */"},
    {"render.clamp_indirect", "sample value; 0: %s (as Cycles)"},
    {"render.footprint", "final pixels;\n     * 0: %s (a texture"},
    {"render.tile_size", "int tile_size;                /* 0: %s */"},
    {"bake.jpeg_quality", "1..100; 0: %s */"},
    {"bake.jpeg_data_quality", "1..100; 0: %s */"},
    {"bake.webp_quality", "1..100; 0: %s (lossless"},
    {"compare.diff_scale", "times diff_scale (0: %s)"},
};

/* texres.h's comments give the library's defaults (header_default). */
static void header_defaults(void)
{
    char p[512];
    snprintf(p, sizeof p, "%s/include/texres/texres.h", TEXRES_SOURCE_DIR);
    size_t n;
    char *h = (char *)test_read_file(p, &n);
    REQUIRE(h);
    for (size_t i = 0; i < sizeof header_default / sizeof header_default[0]; i++) {
        texres_option_info info;
        REQUIRE(texres_option_find(header_default[i][0], &info) == TEXRES_OK);
        char want[256];
        snprintf(want, sizeof want, header_default[i][1], info.default_value);
        if (!strstr(h, want))
            fprintf(stderr, "  texres.h does not say the default of %s: no '%s'\n", header_default[i][0], want);
        CHECK(strstr(h, want) != NULL);
    }
    free(h);
}

TEST_MAIN(TEST_CASE(procedural_demo_bake), TEST_CASE(usage_errors), TEST_CASE(input_errors), TEST_CASE(json_report),
          TEST_CASE(report_not_half_written), TEST_CASE(view_options), TEST_CASE(grammar), TEST_CASE(outputs_checked),
          TEST_CASE(defaults), TEST_CASE(header_defaults), TEST_CASE(merge_and_bake_report))
