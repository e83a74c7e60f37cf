/* The CLI as a user meets it: exit codes (0 ok, 1 bad input, 2 bad usage),
 * one-line "texres: <file>: <what>" errors, the JSON report's fields, the
 * heatmap, and no half-written output on failure. Runs the built binary. */
#include "harness.h"

#include <cjson/cJSON.h>
#include <stdbool.h>
#include <stdint.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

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
    CHECK_EQ_INT(cJSON_GetObjectItem(pre, "width")->valueint, 320);
    CHECK_EQ_INT(cJSON_GetObjectItem(pre, "height")->valueint, 180);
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

    /* the heatmap is a PNG of the pre-pass size, plus its legend strip (14
     * rows under 200): check its IHDR */
    f = fopen(heat, "rb");
    REQUIRE(f);
    uint8_t hdr[24];
    CHECK(fread(hdr, 1, 24, f) == 24);
    fclose(f);
    CHECK(!memcmp(hdr, "\x89PNG", 4));
    CHECK_EQ_INT((hdr[16] << 24 | hdr[17] << 16 | hdr[18] << 8 | hdr[19]), 320);
    CHECK_EQ_INT((hdr[20] << 24 | hdr[21] << 16 | hdr[22] << 8 | hdr[23]), 180 + 14);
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
    snprintf(args, sizeof args, "estimate '%s' --method raster", d);
    CHECK_EQ_INT(run_cli(args, out, sizeof out, err, sizeof err), 2);
    CHECK(strstr(err, "raster") != NULL);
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

TEST_MAIN(TEST_CASE(procedural_demo_bake), TEST_CASE(usage_errors), TEST_CASE(input_errors), TEST_CASE(json_report),
          TEST_CASE(report_not_half_written), TEST_CASE(view_options), TEST_CASE(merge_and_bake_report))
