/* Tests for the built-in generators and texture sources (src/texture):
 * resolution independence (the same parameters at two sizes give the same
 * picture), the band limit, determinism across thread counts, parameters,
 * channels, glTF extras.texres, callback and command sources, and the
 * `texres synth` command. */
#include "harness.h"

#include "image/png.h"
#include "texture/generators.h"
#include "texture/texture.h"

#include <stdint.h>
#include <sys/stat.h>
#include <unistd.h>

static float *synth(texres_context *ctx, const char *gen, const texres_param *p, int n, int w, int h, int c)
{
    float *px = malloc((size_t)w * h * c * sizeof *px);
    if (!px)
        abort();
    texres_result r = texres_synth_run(ctx, gen, p, n, w, h, c, px);
    if (r != TEXRES_OK) {
        fprintf(stderr, "%s: %s\n", gen, texres_context_error(ctx));
        free(px);
        return NULL;
    }
    return px;
}

/* Box-downsamples by an integer factor. */
static float *downsample(const float *src, int w, int h, int c, int f)
{
    int nw = w / f, nh = h / f;
    float *dst = calloc((size_t)nw * nh * c, sizeof *dst);
    for (int y = 0; y < nh; y++)
        for (int x = 0; x < nw; x++)
            for (int k = 0; k < c; k++) {
                double s = 0;
                for (int j = 0; j < f; j++)
                    for (int i = 0; i < f; i++)
                        s += src[(((size_t)y * f + j) * w + (size_t)x * f + i) * c + k];
                dst[((size_t)y * nw + x) * c + k] = (float)(s / (f * f));
            }
    return dst;
}

/* MSE on the 8-bit scale, as texres_image_compare measures images. */
static double mse255(const float *a, const float *b, size_t n)
{
    double s = 0;
    for (size_t i = 0; i < n; i++) {
        double d = 255.0 * ((double)a[i] - b[i]);
        s += d * d;
    }
    return s / (double)n;
}

static double psnr(double mse) { return mse > 0 ? 10.0 * log10(255.0 * 255.0 / mse) : 99.0; }

static const char *const implicit[] = {"noise", "turbulence", "marble", "wood", "cellular", "checker", "bricks"};
#define NIMPLICIT (int)(sizeof implicit / sizeof implicit[0])

/* Every generator is listed with its parameters; every default parses and
 * runs; every generator takes seed. */
static void registry(void)
{
    texres_context *ctx = test_context(0);
    int n = texres_generator_count();
    CHECK(n >= 8);
    for (int i = 0; i < n; i++) {
        texres_generator_info g;
        REQUIRE(texres_generator_get(i, &g) == TEXRES_OK);
        CHECK(g.name && g.summary && g.param_count > 0);
        int has_seed = 0;
        for (int k = 0; k < g.param_count; k++) {
            CHECK(g.params[k].name && g.params[k].default_value && g.params[k].help);
            has_seed |= !strcmp(g.params[k].name, "seed");
        }
        CHECK(has_seed);
        texres_param seed = {"seed", "3"};
        float *px = synth(ctx, g.name, &seed, 1, 40, 24, 3);
        CHECK(px != NULL);
        free(px);
    }
    texres_generator_info g;
    CHECK(texres_generator_get(n, &g) == TEXRES_ERROR_INVALID_ARGUMENT);
    CHECK(texres_generator_get(-1, &g) == TEXRES_ERROR_INVALID_ARGUMENT);
    texres_context_release(ctx);
}

/* The same parameters at 256^2 and at 1024^2 downsampled 4x4 give the same
 * picture: PSNR >= 30 dB (MSE <= 65 on the 8-bit scale) for every implicit
 * generator. The band limit is what makes this hold: octaves between 2 and
 * 4 texels of the small size are faded there but present (then averaged)
 * in the large one, which bounds the difference. */
static void same_pattern_two_sizes(void)
{
    texres_context *ctx = test_context(0);
    for (int g = 0; g < NIMPLICIT; g++) {
        float *big = synth(ctx, implicit[g], NULL, 0, 1024, 1024, 3);
        float *small = synth(ctx, implicit[g], NULL, 0, 256, 256, 3);
        REQUIRE(big && small);
        float *down = downsample(big, 1024, 1024, 3, 4);
        double m = mse255(down, small, (size_t)256 * 256 * 3);
        fprintf(stderr, "  %-10s 1024->256 vs 256: MSE %.2f, PSNR %.1f dB\n", implicit[g], m, psnr(m));
        CHECK(psnr(m) >= 30.0);
        /* And not trivially: a different seed is a different picture. */
        texres_param seed = {"seed", "99"};
        float *other = synth(ctx, implicit[g], &seed, 1, 256, 256, 3);
        double mo = mse255(other, small, (size_t)256 * 256 * 3);
        if (strcmp(implicit[g], "checker") != 0) /* a checker has no randomness */
            CHECK(mo > 4.0 * m);
        free(big), free(small), free(down), free(other);
    }
    texres_context_release(ctx);
}

/* The band limit against aliasing: 12 octaves of noise point-sampled at
 * 64^2 (aa=0) alias; with the limit the 64^2 image is close to the
 * supersampled reference (1024^2 box-averaged, PSNR >= 26 dB), and its MSE
 * at least 3x below the point-sampled one. Same for a fine checker and
 * small bricks. */
static void band_limit(void)
{
    texres_context *ctx = test_context(0);
    struct {
        const char *gen;
        texres_param p[3];
        int n;
    } cases[] = {
        {"noise", {{"octaves", "12"}, {"scale", "4"}, {"gain", "1"}}, 3},
        {"checker", {{"scale", "50"}}, 1},
        {"bricks", {{"rows", "40"}, {"columns", "20"}}, 2},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        texres_param p[4];
        memcpy(p, cases[c].p, sizeof cases[c].p);
        float *ref = synth(ctx, cases[c].gen, p, cases[c].n, 1024, 1024, 1);
        float *aa = synth(ctx, cases[c].gen, p, cases[c].n, 64, 64, 1);
        p[cases[c].n] = (texres_param){"aa", "0"};
        float *raw = synth(ctx, cases[c].gen, p, cases[c].n + 1, 64, 64, 1);
        REQUIRE(ref && aa && raw);
        float *down = downsample(ref, 1024, 1024, 1, 16);
        double m_aa = mse255(down, aa, 64 * 64), m_raw = mse255(down, raw, 64 * 64);
        fprintf(stderr, "  %-8s 64^2 vs supersampled: band-limited MSE %.2f (%.1f dB), point-sampled %.2f (%.1f dB)\n",
                cases[c].gen, m_aa, psnr(m_aa), m_raw, psnr(m_raw));
        CHECK(psnr(m_aa) >= 26.0);
        CHECK(m_raw > 3.0 * m_aa);
        free(ref), free(aa), free(raw), free(down);
    }
    texres_context_release(ctx);
}

/* Byte-identical output for 1, 2, 3 and 7 threads, for every generator. */
static void threads_deterministic(void)
{
    int counts[] = {1, 2, 3, 7};
    int n = texres_generator_count();
    for (int i = 0; i < n; i++) {
        texres_generator_info g;
        texres_generator_get(i, &g);
        int w = 200, h = 136; /* not multiples of the tile size */
        float *first = NULL;
        for (size_t t = 0; t < sizeof counts / sizeof counts[0]; t++) {
            texres_context *ctx = test_context(counts[t]);
            texres_param seed = {"seed", "12345"};
            float *px = synth(ctx, g.name, &seed, 1, w, h, 4);
            REQUIRE(px);
            if (!first)
                first = px;
            else {
                if (memcmp(first, px, (size_t)w * h * 4 * sizeof *px) != 0)
                    fprintf(stderr, "  %s differs with %d threads\n", g.name, counts[t]);
                CHECK(memcmp(first, px, (size_t)w * h * 4 * sizeof *px) == 0);
                free(px);
            }
            texres_context_release(ctx);
        }
        free(first);
    }
}

/* Whole scales tile over UV: the wrap-around step (last column to first,
 * last row to first) is like any neighbouring step. (The checker tiles too,
 * but its wrap is a square boundary: a full step by design.) */
static void periodic(void)
{
    texres_context *ctx = test_context(0);
    const char *gens[] = {"noise", "turbulence", "cellular", "bricks"};
    for (size_t g = 0; g < sizeof gens / sizeof gens[0]; g++) {
        int w = 256;
        float *px = synth(ctx, gens[g], NULL, 0, w, w, 1);
        REQUIRE(px);
        double inner = 0, wrap = 0;
        for (int y = 0; y < w; y++) {
            for (int x = 0; x + 1 < w; x++)
                inner += fabs(px[y * w + x + 1] - px[y * w + x]);
            wrap += fabs(px[y * w] - px[y * w + w - 1]);
        }
        for (int x = 0; x < w; x++)
            wrap += fabs(px[x] - px[(w - 1) * w + x]);
        inner /= (double)w * (w - 1);
        wrap /= 2.0 * w;
        fprintf(stderr, "  %-8s mean step inside %.4f, across the wrap %.4f\n", gens[g], inner, wrap);
        CHECK(wrap <= 3.0 * inner + 1e-3);
        free(px);
    }
    texres_context_release(ctx);
}

/* Bad names, keys and values are INVALID_ARGUMENT with the key named. */
static void parameter_errors(void)
{
    texres_context *ctx = test_context(1);
    float px[16 * 16 * 4];
    CHECK(texres_synth_run(ctx, "nosuch", NULL, 0, 16, 16, 3, px) == TEXRES_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(texres_context_error(ctx), "nosuch") != NULL);
    texres_param bad[][1] = {{{"nokey", "1"}}, {{"scale", "abc"}}, {{"octaves", "2.5"}}, {{"octaves", "0"}},
                             {{"color0", "1,2,3"}}, {{"basis", "value"}}, {{"scale", ""}}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        CHECK(texres_synth_run(ctx, "noise", bad[i], 1, 16, 16, 3, px) == TEXRES_ERROR_INVALID_ARGUMENT);
        CHECK(strstr(texres_context_error(ctx), bad[i][0].key) != NULL);
    }
    CHECK(texres_synth_run(ctx, "noise", NULL, 0, 0, 16, 3, px) == TEXRES_ERROR_LIMIT);
    CHECK(texres_synth_run(ctx, "noise", NULL, 0, 16, 16, 5, px) == TEXRES_ERROR_INVALID_ARGUMENT);
    texres_param good[] = {{"color0", "0.5"}, {"color1", " 1, 0.5 ,0"}, {"basis", "simplex"}, {"scale", "3.5"}};
    CHECK(texres_synth_run(ctx, "noise", good, 4, 16, 16, 3, px) == TEXRES_OK);
    texres_param missing = {"exemplar", "/nonexistent/x.png"};
    CHECK(texres_synth_run(ctx, "quilt", &missing, 1, 16, 16, 3, px) == TEXRES_ERROR_IO);
    texres_context_release(ctx);
}

/* 1 channel is the luma of the RGB result, 2 adds alpha 1, 4 is RGB + 1. */
static void channels(void)
{
    texres_context *ctx = test_context(0);
    int w = 48, h = 32;
    float *rgb = synth(ctx, "bricks", NULL, 0, w, h, 3);
    float *g1 = synth(ctx, "bricks", NULL, 0, w, h, 1);
    float *g2 = synth(ctx, "bricks", NULL, 0, w, h, 2);
    float *c4 = synth(ctx, "bricks", NULL, 0, w, h, 4);
    REQUIRE(rgb && g1 && g2 && c4);
    double worst = 0;
    for (int i = 0; i < w * h; i++) {
        double l = 0.2126 * rgb[i * 3] + 0.7152 * rgb[i * 3 + 1] + 0.0722 * rgb[i * 3 + 2];
        worst = fmax(worst, fabs(l - g1[i]));
        worst = fmax(worst, fabs(g2[i * 2] - g1[i]) + fabs(g2[i * 2 + 1] - 1.0));
        for (int k = 0; k < 3; k++)
            worst = fmax(worst, fabs(c4[i * 4 + k] - rgb[i * 3 + k]));
        worst = fmax(worst, fabs(c4[i * 4 + 3] - 1.0));
    }
    CHECK(worst < 1e-6);
    free(rgb), free(g1), free(g2), free(c4);
    texres_context_release(ctx);
}

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    if (!f)
        abort();
    fputs(text, f);
    fclose(f);
}

/* A glTF image with extras.texres is a procedural texture: generator,
 * params (numbers, strings, colour arrays), reference size; its preview uri
 * need not exist; a quilt exemplar path is relative to the glTF. Synthesis
 * through the texture gives exactly what texres_synth_run gives. */
static void gltf_extras(void)
{
    char dir[300], path[400], ex[400];
    snprintf(dir, sizeof dir, "%s/gltf", test_tmpdir());
    mkdir(dir, 0755);
    snprintf(path, sizeof path, "%s/proc.gltf", dir);
    snprintf(ex, sizeof ex, "%s/stone.png", dir);
    texres_context *ctx = test_context(0);
    /* An exemplar for the quilt image, from the checker generator. */
    {
        float *px = synth(ctx, "cellular", NULL, 0, 64, 64, 3);
        REQUIRE(px);
        uint8_t *b = malloc(64 * 64 * 3);
        for (int i = 0; i < 64 * 64 * 3; i++)
            b[i] = (uint8_t)lrintf(px[i] * 255.0f);
        texres_image img = {64, 64, 3, b};
        REQUIRE(texres_image_save_png(ctx, ex, &img) == TEXRES_OK);
        free(b), free(px);
    }
    write_text(path,
               "{\"asset\":{\"version\":\"2.0\"},\n"
               " \"images\":[\n"
               "  {\"uri\":\"preview_missing.png\",\"extras\":{\"texres\":{\"procedural\":\"marble\",\n"
               "     \"params\":{\"stripes\":5,\"color0\":[0.1,0.2,0.3],\"seed\":4},\"size\":[600,300]}}},\n"
               "  {\"name\":\"bricks\",\"extras\":{\"texres\":{\"procedural\":\"bricks\",\"size\":[1024,1024]}}},\n"
               "  {\"extras\":{\"texres\":{\"procedural\":\"quilt\",\"params\":{\"exemplar\":\"stone.png\",\n"
               "     \"patch\":16,\"overlap\":4},\"size\":[128,128]}}},\n"
               "  {\"uri\":\"also_missing.png\",\"extras\":{\"other\":1,\"texres\":{\"procedural\":\"checker\"}}}\n"
               " ]}\n");
    texres_scene *scene = NULL;
    texres_result r = texres_scene_load(ctx, path, NULL, &scene);
    if (r != TEXRES_OK)
        fprintf(stderr, "%s\n", texres_context_error(ctx));
    REQUIRE(r == TEXRES_OK);
    texres_scene_stats st;
    texres_scene_get_stats(scene, &st);
    CHECK_EQ_INT(st.textures, 4);
    texres_texture_desc d;
    REQUIRE(texres_scene_get_texture(scene, 0, &d) == TEXRES_OK);
    CHECK(d.source == TEXRES_SOURCE_PROCEDURAL);
    CHECK(d.generator && !strcmp(d.generator, "marble"));
    CHECK_EQ_INT(d.width, 600);
    CHECK_EQ_INT(d.height, 300);
    CHECK(d.uri && !strcmp(d.uri, "preview_missing.png"));
    CHECK_EQ_INT(d.param_count, 3);
    REQUIRE(texres_scene_get_texture(scene, 3, &d) == TEXRES_OK);
    CHECK(d.source == TEXRES_SOURCE_PROCEDURAL && !strcmp(d.generator, "checker"));
    CHECK_EQ_INT(d.width, 0);

    /* Synthesis through the scene's texture equals the direct call. */
    const texres__texture *t = &scene->textures[0];
    int w = 96, h = 48;
    float *a = malloc((size_t)w * h * 3 * sizeof *a);
    REQUIRE(texres__texture_synthesize(ctx, t, w, h, 3, a) == TEXRES_OK);
    texres_param p[] = {{"stripes", "5"}, {"color0", "0.1,0.2,0.3"}, {"seed", "4"}};
    float *b = synth(ctx, "marble", p, 3, w, h, 3);
    REQUIRE(b);
    CHECK(memcmp(a, b, (size_t)w * h * 3 * sizeof *a) == 0);
    free(a), free(b);
    /* The quilt finds its exemplar beside the glTF, at half the reference. */
    float *q = malloc(64 * 64 * 3 * sizeof *q);
    r = texres__texture_synthesize(ctx, &scene->textures[2], 64, 64, 3, q);
    if (r != TEXRES_OK)
        fprintf(stderr, "%s\n", texres_context_error(ctx));
    CHECK(r == TEXRES_OK);
    free(q);
    /* An image texture is not synthesized. */
    texres_scene_release(scene);

    /* Bad extras are errors naming the image. */
    const char *bad[] = {
        "{\"asset\":{\"version\":\"2.0\"},\"images\":[{\"extras\":{\"texres\":{\"procedural\":\"nosuch\"}}}]}",
        "{\"asset\":{\"version\":\"2.0\"},\"images\":[{\"extras\":{\"texres\":{\"procedural\":\"noise\",\"size\":[0,5]}}}]}",
        "{\"asset\":{\"version\":\"2.0\"},\"images\":[{\"extras\":{\"texres\":{\"procedural\":\"noise\",\"params\":{\"zz\":1}}}}]}",
        "{\"asset\":{\"version\":\"2.0\"},\"images\":[{\"extras\":{\"texres\":{\"procedural\":\"noise\",\"params\":{\"scale\":{}}}}}]}",
        "{\"asset\":{\"version\":\"2.0\"},\"images\":[{\"extras\":{\"texres\":5}}]}",
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        write_text(path, bad[i]);
        scene = NULL;
        CHECK(texres_scene_load(ctx, path, NULL, &scene) != TEXRES_OK);
        CHECK(strstr(texres_context_error(ctx), "image 0") != NULL);
        texres_scene_release(scene);
    }
    texres_context_release(ctx);
}

static int callback_calls;
static int gradient(void *user, int w, int h, int c, float *out)
{
    callback_calls++;
    float k = *(const float *)user;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++)
            for (int i = 0; i < c; i++)
                out[((size_t)y * w + x) * c + i] = k * (x + 0.5f) / w;
    return 0;
}
static int failing(void *user, int w, int h, int c, float *out)
{
    (void)user, (void)w, (void)h, (void)c, (void)out;
    return 7;
}

/* API textures: a callback, a built-in generator by name, a command; what
 * each needs is checked when it is added. */
static void api_sources(void)
{
    texres_context *ctx = test_context(0);
    texres_scene *scene;
    REQUIRE(texres_scene_create(ctx, &scene) == TEXRES_OK);
    float k = 0.5f;
    texres_texture_desc cb = {.source = TEXRES_SOURCE_PROCEDURAL, .name = "cb", .synthesize = gradient, .user = &k};
    texres_param bp[] = {{"rows", "4"}};
    texres_texture_desc gen = {.source = TEXRES_SOURCE_PROCEDURAL, .name = "gen", .generator = "bricks",
                               .params = bp, .param_count = 1, .width = 512, .height = 512};
    texres_texture_desc fail = {.source = TEXRES_SOURCE_PROCEDURAL, .name = "fail", .synthesize = failing};
    int id_cb, id_gen, id_fail;
    REQUIRE(texres_scene_add_texture(scene, &cb, &id_cb) == TEXRES_OK);
    REQUIRE(texres_scene_add_texture(scene, &gen, &id_gen) == TEXRES_OK);
    REQUIRE(texres_scene_add_texture(scene, &fail, &id_fail) == TEXRES_OK);
    /* The params were copied: the caller's array may go. */
    bp[0].value = "junk";
    float out[32 * 8 * 3], ref[32 * 8 * 3];
    CHECK(texres__texture_synthesize(ctx, &scene->textures[id_cb], 32, 8, 3, out) == TEXRES_OK);
    CHECK_EQ_INT(callback_calls, 1);
    CHECK_NEAR(out[3 * 31], 0.5f * 31.5f / 32, 1e-6);
    CHECK(texres__texture_synthesize(ctx, &scene->textures[id_gen], 32, 8, 3, out) == TEXRES_OK);
    texres_param bp2[] = {{"rows", "4"}};
    CHECK(texres_synth_run(ctx, "bricks", bp2, 1, 32, 8, 3, ref) == TEXRES_OK);
    CHECK(memcmp(out, ref, sizeof out) == 0);
    CHECK(texres__texture_synthesize(ctx, &scene->textures[id_fail], 32, 8, 3, out) == TEXRES_ERROR_BACKEND);
    CHECK(strstr(texres_context_error(ctx), "fail") != NULL);

    texres_texture_desc none = {.source = TEXRES_SOURCE_PROCEDURAL, .name = "none"};
    CHECK(texres_scene_add_texture(scene, &none, NULL) == TEXRES_ERROR_INVALID_ARGUMENT);
    texres_texture_desc unknown = {.source = TEXRES_SOURCE_PROCEDURAL, .name = "u", .generator = "nosuch"};
    CHECK(texres_scene_add_texture(scene, &unknown, NULL) == TEXRES_ERROR_INVALID_ARGUMENT);
    texres_param badp[] = {{"rows", "-1"}};
    texres_texture_desc badv = {.source = TEXRES_SOURCE_PROCEDURAL, .name = "b", .generator = "bricks",
                                .params = badp, .param_count = 1};
    CHECK(texres_scene_add_texture(scene, &badv, NULL) == TEXRES_ERROR_INVALID_ARGUMENT);
    texres_texture_desc nocmd = {.source = TEXRES_SOURCE_COMMAND, .name = "c"};
    CHECK(texres_scene_add_texture(scene, &nocmd, NULL) == TEXRES_ERROR_INVALID_ARGUMENT);
    texres_scene_release(scene);
    texres_context_release(ctx);
}

/* A command texture: the template runs `texres synth` itself at the asked
 * size; the result is that generator's picture (8-bit). Words are split
 * without a shell: a ';' or '$(...)' stays a literal argument, so nothing
 * else runs. Failing commands and wrong sizes are errors. */
static void command_source(void)
{
    texres_context *ctx = test_context(0);
    texres_scene *scene;
    REQUIRE(texres_scene_create(ctx, &scene) == TEXRES_OK);
    char tmpl[1024], marker[400];
    snprintf(marker, sizeof marker, "%s/injected", test_tmpdir());
    const char *cmds[5];
    char c0[1024], c1[1024], c2[1024], c3[1024], c4[1024];
    snprintf(c0, sizeof c0, "'%s' synth checker --width {w} --height {h} --channels {channels} -o {out}", TEXRES_CLI);
    snprintf(c1, sizeof c1, "'%s' synth checker --width {w} --height {h} -o {out} ; touch '%s'", TEXRES_CLI, marker);
    snprintf(c2, sizeof c2, "'%s' synth checker --width 5 --height {h} -o {out}", TEXRES_CLI);
    snprintf(c3, sizeof c3, "/nonexistent/generator {out}");
    snprintf(c4, sizeof c4, "'%s' synth checker --width {w} --height {h} -o \"$(touch %s)\"", TEXRES_CLI, marker);
    cmds[0] = c0, cmds[1] = c1, cmds[2] = c2, cmds[3] = c3, cmds[4] = c4;
    (void)tmpl;
    int ids[5];
    for (int i = 0; i < 5; i++) {
        texres_texture_desc d = {.source = TEXRES_SOURCE_COMMAND, .name = "cmd", .command = cmds[i]};
        REQUIRE(texres_scene_add_texture(scene, &d, &ids[i]) == TEXRES_OK);
    }
    int w = 40, h = 24;
    float *out = malloc((size_t)w * h * 3 * sizeof *out);
    float *ref = synth(ctx, "checker", NULL, 0, w, h, 3);
    REQUIRE(out && ref);
    texres_result r = texres__texture_synthesize(ctx, &scene->textures[ids[0]], w, h, 3, out);
    if (r != TEXRES_OK)
        fprintf(stderr, "%s\n", texres_context_error(ctx));
    CHECK(r == TEXRES_OK);
    double worst = 0;
    for (int i = 0; i < w * h * 3; i++)
        worst = fmax(worst, fabs(out[i] - ref[i]));
    CHECK(worst <= 0.5 / 255.0 + 1e-6);
    for (int i = 1; i < 5; i++) {
        CHECK(texres__texture_synthesize(ctx, &scene->textures[ids[i]], w, h, 3, out) != TEXRES_OK);
        fprintf(stderr, "  command %d: %s\n", i, texres_context_error(ctx));
    }
    CHECK(access(marker, F_OK) != 0);
    free(out), free(ref);
    texres_scene_release(scene);
    texres_context_release(ctx);
}

static int run(const char *args)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "'%s' %s > '%s/cli.out' 2> '%s/cli.err'", TEXRES_CLI, args, test_tmpdir(), test_tmpdir());
    int s = system(cmd);
    return WIFEXITED(s) ? WEXITSTATUS(s) : -1;
}

static char *slurp(const char *name)
{
    char path[400];
    snprintf(path, sizeof path, "%s/%s", test_tmpdir(), name);
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    static char buf[65536];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    buf[n] = 0;
    fclose(f);
    return buf;
}

/* texres synth: --list, a PNG of the asked size, usage errors exit 2. */
static void cli(void)
{
    CHECK_EQ_INT(run("synth --list"), 0);
    const char *out = slurp("cli.out");
    REQUIRE(out);
    const char *names[] = {"noise:", "turbulence:", "marble:", "wood:", "cellular:", "checker:", "bricks:", "quilt:",
                           "exemplar", "seed"};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        CHECK(strstr(out, names[i]) != NULL);
    char args[1024], png[400];
    snprintf(png, sizeof png, "%s/wood.png", test_tmpdir());
    snprintf(args, sizeof args, "synth wood --width 70 --height 30 --param rings=4 --param seed=2 -o '%s'", png);
    CHECK_EQ_INT(run(args), 0);
    texres_context *ctx = test_context(1);
    texres_image img = {0};
    CHECK(texres__png_load(ctx, png, &img) == TEXRES_OK);
    CHECK_EQ_INT(img.width, 70);
    CHECK_EQ_INT(img.height, 30);
    CHECK_EQ_INT(img.channels, 3);
    texres__free(ctx, img.pixels);
    texres_context_release(ctx);
    CHECK_EQ_INT(run("synth wood --width 8 --height 8"), 2);
    CHECK_EQ_INT(run("synth --width 8 -o x.png"), 2);
    snprintf(args, sizeof args, "synth wood --param rings=abc -o '%s/x.png'", test_tmpdir());
    CHECK_EQ_INT(run(args), 2);
    const char *err = slurp("cli.err");
    CHECK(err && strncmp(err, "texres: ", 8) == 0 && strstr(err, "rings"));
    snprintf(args, sizeof args, "synth nosuch -o '%s/x.png'", test_tmpdir());
    CHECK_EQ_INT(run(args), 2);
    snprintf(args, sizeof args, "synth quilt --param exemplar=/nonexistent.png -o '%s/x.png'", test_tmpdir());
    CHECK_EQ_INT(run(args), 1);
    CHECK_EQ_INT(run("synth --help"), 0);
}

TEST_MAIN(TEST_CASE(registry), TEST_CASE(same_pattern_two_sizes), TEST_CASE(band_limit),
          TEST_CASE(threads_deterministic), TEST_CASE(periodic), TEST_CASE(parameter_errors), TEST_CASE(channels),
          TEST_CASE(gltf_extras), TEST_CASE(api_sources), TEST_CASE(command_source), TEST_CASE(cli))
