/* bench/bake: the whole bake of a scene (load, estimate, decode, resize,
 * encode, write) against `vips thumbnail` resizing the same textures to the
 * same sizes, one process per texture, in the same run; and the resizer's
 * quality against a trusted reference (oiiotool --resize:filter=lanczos3,
 * on linearized data for colour maps), as PSNR.
 *
 *   build/bench/bake_bench SHARED [--scene StainedGlassLamp] [--runs N] [--width W --height H]
 *
 * One warm-up, then N timed runs (default 3) of each; medians reported.
 * Needs vips (libvips-tools) and oiiotool (openimageio-tools) on PATH for
 * the comparisons; says so and skips that part when they are missing. */
#include "texres/texres.h"

#include "bench.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#if defined(__GNUC__) && !defined(__clang__) /* clang has no such warning */
#pragma GCC diagnostic ignored "-Wformat-truncation"
#endif

static int sh(const char *cmd) { return system(cmd); }

static bool have(const char *tool)
{
    char cmd[256];
    snprintf(cmd, sizeof cmd, "command -v %s >/dev/null 2>&1", tool);
    return sh(cmd) == 0;
}

typedef struct tex {
    int id;
    char uri[512], kinds[128];
    int ow, oh, cw, ch;
    bool colour, normal;
} tex;

static char tmpdir[256];

/* One full bake through the library; ms, or -1. */
static double bake_once(const char *scene_path, const texres_view *view, const char *out, texres_bake_stats *bs)
{
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", out);
    if (sh(cmd) != 0)
        return -1;
    double t0 = bench_now_ms();
    texres_context *ctx = NULL;
    texres_scene *scene = NULL;
    texres_estimate *est = NULL;
    double ms = -1;
    if (texres_context_create(NULL, &ctx) != TEXRES_OK)
        return -1;
    if (texres_scene_load(ctx, scene_path, NULL, &scene) == TEXRES_OK &&
        texres_estimate_run(scene, view, 1, NULL, &est) == TEXRES_OK) {
        texres_bake_options bo = {.out_dir = out};
        if (texres_bake(est, &bo, bs) == TEXRES_OK)
            ms = bench_now_ms() - t0;
    }
    if (ms < 0)
        fprintf(stderr, "bake failed: %s\n", texres_context_error(ctx));
    texres_estimate_release(est);
    texres_scene_release(scene);
    texres_context_release(ctx);
    return ms;
}

/* Colour with alpha is compared as a renderer blends it: RGB times alpha
 * (unpremultiplied colour where alpha is near 0 says nothing). */
static void premultiply(texres_image *im)
{
    if (im->channels != 4)
        return;
    for (size_t i = 0; i < (size_t)im->width * im->height; i++) {
        uint8_t *p = im->pixels + i * 4;
        for (int c = 0; c < 3; c++)
            p[c] = (uint8_t)lrint(p[c] * p[3] / 255.0);
    }
}

static double psnr_files(const char *a, const char *b, bool premult, double *ssim)
{
    texres_context *ctx;
    texres_context_create(NULL, &ctx);
    texres_image ia = {0}, ib = {0};
    texres_compare_result r = {0};
    double p = NAN;
    bool ok = texres_image_load_png(ctx, a, &ia) == TEXRES_OK && texres_image_load_png(ctx, b, &ib) == TEXRES_OK;
    if (ok && premult)
        premultiply(&ia), premultiply(&ib);
    if (ok && texres_image_compare(ctx, &ia, &ib, 0, &r, NULL) == TEXRES_OK) {
        p = r.psnr;
        *ssim = r.ssim;
    } else {
        fprintf(stderr, "compare %s %s: %s\n", a, b, texres_context_error(ctx));
    }
    texres_image_free(ctx, &ia);
    texres_image_free(ctx, &ib);
    texres_context_release(ctx);
    return p;
}

/* The reference for normal maps: oiiotool's filtered vectors renormalized
 * (what a renderer does on lookup, and what texres writes). */
static void renormalize(const char *path)
{
    texres_context *ctx;
    texres_context_create(NULL, &ctx);
    texres_image im = {0};
    if (texres_image_load_png(ctx, path, &im) == TEXRES_OK && im.channels >= 3) {
        for (size_t i = 0; i < (size_t)im.width * im.height; i++) {
            uint8_t *p = im.pixels + i * im.channels;
            double v[3], l = 0;
            for (int c = 0; c < 3; c++)
                v[c] = p[c] / 255.0 * 2 - 1, l += v[c] * v[c];
            l = sqrt(l);
            for (int c = 0; c < 3 && l > 1e-6; c++)
                p[c] = (uint8_t)lrint((v[c] / l * 0.5 + 0.5) * 255);
        }
        texres_image_save_png(ctx, path, &im);
    }
    texres_image_free(ctx, &im);
    texres_context_release(ctx);
}

int main(int argc, char **argv)
{
    const char *shared = argc > 1 ? argv[1] : "../shared";
    const char *scene_name = "StainedGlassLamp";
    int runs = 3;
    texres_view view = {.width = 1920, .height = 1080};
    for (int i = 2; i < argc; i++) {
        if (!strcmp(argv[i], "--scene") && i + 1 < argc)
            scene_name = argv[++i];
        else if (!strcmp(argv[i], "--runs") && i + 1 < argc)
            runs = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--width") && i + 1 < argc)
            view.width = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--height") && i + 1 < argc)
            view.height = atoi(argv[++i]);
    }
    if (runs < 1 || runs > 50)
        runs = 3;
    char dir[1024], scene_path[1200];
    snprintf(dir, sizeof dir, "%s/scenes/%s/glTF", shared, scene_name);
    snprintf(scene_path, sizeof scene_path, "%s/%s.gltf", dir, scene_name);
    snprintf(tmpdir, sizeof tmpdir, "/tmp/texres-bench-bake-XXXXXX");
    if (!mkdtemp(tmpdir))
        return 1;
    char out[512];
    snprintf(out, sizeof out, "%s/ours", tmpdir);

    /* texres bake */
    texres_bake_stats bs = {0};
    double t[64];
    if (bake_once(scene_path, &view, out, &bs) < 0)
        return 1;
    for (int r = 0; r < runs; r++)
        t[r] = bake_once(scene_path, &view, out, &bs);
    double ours = bench_median(t, runs);

    /* what it resized, from its report */
    char rp[600];
    snprintf(rp, sizeof rp, "%s/report.json", out);
    FILE *f = fopen(rp, "rb");
    if (!f)
        return 1;
    static char text[1 << 20];
    size_t n = fread(text, 1, sizeof text - 1, f);
    fclose(f);
    text[n] = 0;
    cJSON *rep = cJSON_Parse(text);
    tex texs[256];
    int nt = 0, nresized = 0;
    cJSON *j;
    cJSON_ArrayForEach(j, cJSON_GetObjectItem(rep, "textures"))
    {
        if (nt >= 256)
            break;
        tex *x = &texs[nt++];
        memset(x, 0, sizeof *x);
        x->id = cJSON_GetObjectItem(j, "id")->valueint;
        snprintf(x->uri, sizeof x->uri, "%s", cJSON_GetStringValue(cJSON_GetObjectItem(j, "uri")));
        cJSON *o = cJSON_GetObjectItem(j, "original"), *c = cJSON_GetObjectItem(j, "chosen"), *k;
        x->ow = cJSON_GetArrayItem(o, 0)->valueint, x->oh = cJSON_GetArrayItem(o, 1)->valueint;
        x->cw = cJSON_GetArrayItem(c, 0)->valueint, x->ch = cJSON_GetArrayItem(c, 1)->valueint;
        cJSON_ArrayForEach(k, cJSON_GetObjectItem(j, "kinds"))
        {
            const char *s = cJSON_GetStringValue(k);
            if (!strcmp(s, "baseColor") || !strcmp(s, "emissive") || !strcmp(s, "sheenColor") ||
                !strcmp(s, "specularColor"))
                x->colour = true;
            if (!strcmp(s, "normal") || !strcmp(s, "clearcoatNormal"))
                x->normal = true;
            if (*x->kinds)
                strncat(x->kinds, ",", sizeof x->kinds - strlen(x->kinds) - 1);
            strncat(x->kinds, s, sizeof x->kinds - strlen(x->kinds) - 1);
        }
        nresized += x->cw != x->ow || x->ch != x->oh;
    }
    cJSON_Delete(rep);
    /* the names the bake gave its outputs: "<id>_<base>" */
    printf("## bake: %s, %dx%d, %d textures (%d resized, %d copied), %d runs after a warm-up, medians\n\n",
           scene_name, view.width, view.height, nt, nresized, nt - nresized, runs);
    printf("| what | ms |\n|---|---:|\n");
    printf("| texres bake, whole (load, estimate, decode, resize, encode, write) | %.0f |\n", ours);
    printf("| of which decode / resize / encode, summed over %s threads | %.0f / %.0f / %.0f |\n", "2", bs.decode_ms,
           bs.resize_ms, bs.encode_ms);

    if (!have("vips")) {
        printf("\nvips not found (apt-get install libvips-tools): no comparison\n");
    } else {
        /* vips thumbnail, one process per resized texture, sequentially and nproc at a time */
        char list[600], cmd[8192];
        snprintf(list, sizeof list, "%s/vips.sh", tmpdir);
        FILE *s = fopen(list, "w");
        for (int i = 0; i < nt; i++) {
            tex *x = &texs[i];
            if (x->cw == x->ow && x->ch == x->oh)
                continue;
            fprintf(s, "vips thumbnail '%s/%s' '%s/vips_%d.png' %d --height %d --size force\n", dir, x->uri, tmpdir,
                    x->id, x->cw, x->ch);
        }
        fclose(s);
        double tv[64], tp[64];
        snprintf(cmd, sizeof cmd, "sh '%s'", list);
        sh(cmd); /* warm-up */
        for (int r = 0; r < runs; r++) {
            double t0 = bench_now_ms();
            sh(cmd);
            tv[r] = bench_now_ms() - t0;
        }
        snprintf(cmd, sizeof cmd, "xargs -P $(nproc) -I{} sh -c {} < '%s'", list);
        for (int r = 0; r < runs; r++) {
            double t0 = bench_now_ms();
            sh(cmd);
            tp[r] = bench_now_ms() - t0;
        }
        printf("| vips thumbnail, the %d resized textures, one process each, one after another | %.0f |\n", nresized,
               bench_median(tv, runs));
        printf("| vips thumbnail, the same, $(nproc) processes at a time | %.0f |\n", bench_median(tp, runs));
    }

    if (!have("oiiotool")) {
        printf("\noiiotool not found (apt-get install openimageio-tools): no quality table\n");
        return 0;
    }
    printf("\n### quality: PSNR (dB, 8-bit RGB) against oiiotool lanczos3 (colour maps filtered in linear light, compared as RGB x alpha; normal maps renormalized)\n\n");
    printf("| id | texture | kinds | original | chosen | texres | vips thumbnail |\n|---:|---|---|---|---|---:|---:|\n");
    double sum_ours = 0, sum_vips = 0;
    int nq = 0, nv = 0;
    for (int i = 0; i < nt; i++) {
        tex *x = &texs[i];
        if (x->cw == x->ow && x->ch == x->oh)
            continue;
        char ref[700], cmd[4096], mine[1200], vp[700];
        snprintf(ref, sizeof ref, "%s/ref_%d.png", tmpdir, x->id);
        /* colour: OIIO associates alpha on reading, so the filtering is on premultiplied
         * linear values, as texres does; data and normals: values as stored */
        if (x->colour)
            snprintf(cmd, sizeof cmd,
                     "oiiotool '%s/%s' --colorconvert sRGB linear --resize:filter=lanczos3 %dx%d "
                     "--colorconvert linear sRGB -d uint8 -o '%s' 2>/dev/null",
                     dir, x->uri, x->cw, x->ch, ref);
        else
            snprintf(cmd, sizeof cmd,
                     "oiiotool --no-autopremult '%s/%s' --resize:filter=lanczos3 %dx%d -d uint8 -o '%s' 2>/dev/null",
                     dir, x->uri, x->cw, x->ch, ref);
        if (sh(cmd) != 0)
            continue;
        if (x->normal)
            renormalize(ref);
        const char *base = strrchr(x->uri, '/');
        base = base ? base + 1 : x->uri;
        snprintf(mine, sizeof mine, "%s/%s", out, base); /* the bake keeps the image's name */
        snprintf(vp, sizeof vp, "%s/vips_%d.png", tmpdir, x->id);
        double s1 = 0, s2 = 0;
        double p1 = psnr_files(mine, ref, x->colour, &s1),
               p2 = access(vp, R_OK) == 0 ? psnr_files(vp, ref, x->colour, &s2) : NAN;
        printf("| %d | %s | %s | %dx%d | %dx%d | %.1f | %.1f |\n", x->id, base, x->kinds, x->ow, x->oh, x->cw, x->ch,
               p1, p2);
        if (isfinite(p1))
            sum_ours += p1, nq++;
        if (isfinite(p2))
            sum_vips += p2, nv++;
    }
    if (nq)
        printf("| | mean | | | | %.1f | %.1f |\n", sum_ours / nq, nv ? sum_vips / nv : NAN);
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
    sh(cmd);
    return 0;
}
