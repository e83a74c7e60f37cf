/* PNG writing (texres_image_save_png) and the private decoder
 * (texres__png_load): exact round trips for 1-4 channels, libpng's
 * conversions on read, limits, failures that must leave no file behind, and
 * the demo-scene command, whose textures are PNGs written by this code. */
#include "harness.h"

#include "image/decode.h"
#include "image/png.h"

#include <png.h>

#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

/* ------------------------------------------------------------------ helpers */

static texres_context *make_ctx(const texres_limits *limits)
{
    texres_context_options o = {0};
    if (limits)
        o.limits = *limits;
    texres_context *ctx = NULL;
    if (texres_context_create(&o, &ctx) != TEXRES_OK)
        return NULL;
    return ctx;
}

static bool file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

static int count_entries(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        return -1;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL)
        n += strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0;
    closedir(d);
    return n;
}

/* Exit status of a shell command, or -1. */
static int run(const char *cmd)
{
    int st = system(cmd);
    if (st == -1 || !WIFEXITED(st))
        return -1;
    return WEXITSTATUS(st);
}

/* Deterministic pixels that use every byte value and differ per channel. */
static void fill_pattern(uint8_t *px, int w, int h, int c)
{
    uint32_t x = 0x9e3779b9u;
    for (size_t i = 0; i < (size_t)w * h * c; i++) {
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        px[i] = (uint8_t)(i % 3 == 0 ? i : x >> 24);
    }
}

/* ------------------------------------------------------------------ round trips */

static void roundtrip(int channels)
{
    char *dir = test_make_tmpdir();
    REQUIRE(dir);
    texres_context *ctx = make_ctx(NULL);
    REQUIRE(ctx);
    const int w = 67, h = 41; /* odd sizes: no row padding may sneak in */
    uint8_t *px = malloc((size_t)w * h * channels);
    REQUIRE(px);
    fill_pattern(px, w, h, channels);
    char path[256];
    snprintf(path, sizeof path, "%s/rt%d.png", dir, channels);
    texres_image img = {w, h, channels, px};
    texres_result r = texres_image_save_png(ctx, path, &img);
    if (r != TEXRES_OK)
        fprintf(stderr, "%s\n", texres_context_error(ctx));
    REQUIRE(r == TEXRES_OK);
    CHECK_EQ_INT(count_entries(dir), 1); /* no temporary left beside it */
    texres_image back = {0};
    r = texres__png_load(ctx, path, &back);
    if (r != TEXRES_OK)
        fprintf(stderr, "%s\n", texres_context_error(ctx));
    REQUIRE(r == TEXRES_OK);
    CHECK_EQ_INT(back.width, w);
    CHECK_EQ_INT(back.height, h);
    CHECK_EQ_INT(back.channels, channels);
    REQUIRE(back.pixels);
    CHECK(memcmp(back.pixels, px, (size_t)w * h * channels) == 0);
    texres__free(ctx, back.pixels);
    /* Saving again over the existing file replaces it. */
    img.width = 5;
    img.height = 3;
    REQUIRE(texres_image_save_png(ctx, path, &img) == TEXRES_OK);
    REQUIRE(texres__png_load(ctx, path, &back) == TEXRES_OK);
    CHECK_EQ_INT(back.width, 5);
    CHECK_EQ_INT(back.height, 3);
    CHECK(memcmp(back.pixels, px, (size_t)5 * 3 * channels) == 0);
    texres__free(ctx, back.pixels);
    free(px);
    texres_context_release(ctx);
    test_remove_tree(dir);
}

static void roundtrip_gray(void) { roundtrip(1); }
static void roundtrip_gray_alpha(void) { roundtrip(2); }
static void roundtrip_rgb(void) { roundtrip(3); }
static void roundtrip_rgba(void) { roundtrip(4); }

/* ------------------------------------------------------------------ write failures */

static void write_missing_directory(void)
{
    char *dir = test_make_tmpdir();
    REQUIRE(dir);
    texres_context *ctx = make_ctx(NULL);
    REQUIRE(ctx);
    uint8_t px[4 * 4 * 3] = {0};
    texres_image img = {4, 4, 3, px};
    char path[256];
    snprintf(path, sizeof path, "%s/no/such/dir/x.png", dir);
    CHECK_EQ_INT(texres_image_save_png(ctx, path, &img), TEXRES_ERROR_IO);
    CHECK(strstr(texres_context_error(ctx), path) != NULL);
    CHECK(!file_exists(path));
    CHECK_EQ_INT(count_entries(dir), 0);

    /* The target is a directory: the rename fails, the temporary goes. */
    char target[256];
    snprintf(target, sizeof target, "%s/adir.png", dir);
    REQUIRE(mkdir(target, 0777) == 0);
    CHECK_EQ_INT(texres_image_save_png(ctx, target, &img), TEXRES_ERROR_IO);
    CHECK(strstr(texres_context_error(ctx), target) != NULL);
    CHECK_EQ_INT(count_entries(dir), 1); /* only adir.png itself */
    CHECK_EQ_INT(count_entries(target), 0);
    texres_context_release(ctx);
    test_remove_tree(dir);
}

static void write_bad_arguments(void)
{
    char *dir = test_make_tmpdir();
    REQUIRE(dir);
    texres_context *ctx = make_ctx(NULL);
    REQUIRE(ctx);
    char path[256];
    snprintf(path, sizeof path, "%s/bad.png", dir);
    uint8_t px[64] = {0};
    const texres_image bad[] = {
        {4, 4, 0, px}, {4, 4, 5, px}, {0, 4, 3, px}, {4, 0, 3, px}, {-1, 4, 3, px}, {4, 4, 3, NULL},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        CHECK_EQ_INT(texres_image_save_png(ctx, path, &bad[i]), TEXRES_ERROR_INVALID_ARGUMENT);
        CHECK(strstr(texres_context_error(ctx), path) != NULL);
    }
    CHECK_EQ_INT(texres_image_save_png(ctx, path, NULL), TEXRES_ERROR_INVALID_ARGUMENT);
    CHECK_EQ_INT(texres_image_save_png(ctx, NULL, &bad[0]), TEXRES_ERROR_INVALID_ARGUMENT);
    CHECK_EQ_INT(texres_image_save_png(NULL, path, &bad[0]), TEXRES_ERROR_INVALID_ARGUMENT);
    CHECK_EQ_INT(count_entries(dir), 0);
    texres_context_release(ctx);
    test_remove_tree(dir);
}

static void dimension_limits(void)
{
    char *dir = test_make_tmpdir();
    REQUIRE(dir);
    texres_limits lim = {.max_image_side = 16, .max_image_texels = 200};
    texres_context *ctx = make_ctx(&lim);
    texres_context *big = make_ctx(NULL);
    REQUIRE(ctx && big);
    uint8_t px[32 * 32 * 4];
    fill_pattern(px, 32, 32, 4);
    char path[256];
    snprintf(path, sizeof path, "%s/lim.png", dir);

    texres_image wide = {17, 4, 1, px}, tall = {4, 17, 1, px}, many = {15, 14, 1, px}; /* 210 > 200 texels */
    CHECK_EQ_INT(texres_image_save_png(ctx, path, &wide), TEXRES_ERROR_LIMIT);
    CHECK(strstr(texres_context_error(ctx), path) != NULL);
    CHECK_EQ_INT(texres_image_save_png(ctx, path, &tall), TEXRES_ERROR_LIMIT);
    CHECK_EQ_INT(texres_image_save_png(ctx, path, &many), TEXRES_ERROR_LIMIT);
    CHECK_EQ_INT(count_entries(dir), 0);
    texres_image ok = {16, 12, 4, px}; /* 192 texels, sides <= 16 */
    CHECK_EQ_INT(texres_image_save_png(ctx, path, &ok), TEXRES_OK);

    /* Reading applies the same limits before allocating. */
    texres_image img32 = {32, 32, 4, px};
    char p32[256];
    snprintf(p32, sizeof p32, "%s/big.png", dir);
    REQUIRE(texres_image_save_png(big, p32, &img32) == TEXRES_OK);
    texres_image out = {-7, -7, -7, NULL};
    CHECK_EQ_INT(texres__png_load(ctx, p32, &out), TEXRES_ERROR_LIMIT);
    CHECK(strstr(texres_context_error(ctx), p32) != NULL);
    CHECK_EQ_INT(out.width, -7); /* untouched on failure */
    CHECK(out.pixels == NULL);
    CHECK_EQ_INT(texres__png_load(ctx, path, &out), TEXRES_OK);
    CHECK_EQ_INT(out.width, 16);
    texres__free(ctx, out.pixels);
    texres_context_release(ctx);
    texres_context_release(big);
    test_remove_tree(dir);
}

/* ------------------------------------------------------------------ decoding */

/* Writes a PNG with libpng directly, in layouts texres never writes. */
static bool write_raw_png(const char *path, int w, int h, int depth, int color, int interlace, const uint8_t *rows,
                          size_t stride, const png_color *palette, int npalette, const uint8_t *trans, int ntrans)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return false;
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    if (!png || !info || setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        fclose(f);
        return false;
    }
    png_init_io(png, f);
    png_set_IHDR(png, info, (png_uint_32)w, (png_uint_32)h, depth, color, interlace, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    if (palette)
        png_set_PLTE(png, info, palette, npalette);
    if (trans)
        png_set_tRNS(png, info, trans, ntrans, NULL);
    png_write_info(png, info);
    if (depth == 16)
        png_set_swap(png); /* our test rows hold little-endian 16-bit samples */
    int passes = png_set_interlace_handling(png);
    for (int p = 0; p < passes; p++)
        for (int y = 0; y < h; y++)
            png_write_row(png, rows + (size_t)y * stride);
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    return fclose(f) == 0;
}

static void load_conversions(void)
{
    char *dir = test_make_tmpdir();
    REQUIRE(dir);
    texres_context *ctx = make_ctx(NULL);
    REQUIRE(ctx);
    char path[256];
    texres_image out;

    /* 4-bit palette with transparency: expanded to RGBA. */
    {
        png_color pal[3] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}};
        uint8_t trans[3] = {255, 128, 0};
        /* 5 pixels a row, 2 per byte: indices 0 1 2 0 1 | 2 0 1 2 0 */
        uint8_t rows[2][3] = {{0x01, 0x20, 0x10}, {0x20, 0x12, 0x00}};
        snprintf(path, sizeof path, "%s/pal.png", dir);
        REQUIRE(write_raw_png(path, 5, 2, 4, PNG_COLOR_TYPE_PALETTE, PNG_INTERLACE_NONE, &rows[0][0], 3, pal, 3, trans,
                              3));
        REQUIRE(texres__png_load(ctx, path, &out) == TEXRES_OK);
        CHECK_EQ_INT(out.width, 5);
        CHECK_EQ_INT(out.height, 2);
        CHECK_EQ_INT(out.channels, 4);
        static const int idx[10] = {0, 1, 2, 0, 1, 2, 0, 1, 2, 0};
        for (int i = 0; i < 10; i++) {
            const uint8_t *p = out.pixels + i * 4;
            CHECK_EQ_INT(p[0], pal[idx[i]].red);
            CHECK_EQ_INT(p[1], pal[idx[i]].green);
            CHECK_EQ_INT(p[2], pal[idx[i]].blue);
            CHECK_EQ_INT(p[3], trans[idx[i]]);
        }
        texres__free(ctx, out.pixels);
    }
    /* 16-bit gray: scaled to 8 bits (v / 257, rounded). */
    {
        uint16_t rows[3] = {0, 0xabcd, 0xffff};
        snprintf(path, sizeof path, "%s/g16.png", dir);
        REQUIRE(write_raw_png(path, 3, 1, 16, PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE, (const uint8_t *)rows, 6, NULL,
                              0, NULL, 0));
        REQUIRE(texres__png_load(ctx, path, &out) == TEXRES_OK);
        CHECK_EQ_INT(out.channels, 1);
        CHECK_EQ_INT(out.pixels[0], 0);
        CHECK_NEAR(out.pixels[1], 0xabcd / 257.0, 0.51);
        CHECK_EQ_INT(out.pixels[2], 255);
        texres__free(ctx, out.pixels);
    }
    /* 1-bit gray: 0 / 255. */
    {
        uint8_t rows[1] = {0xa0}; /* 1 0 1 */
        snprintf(path, sizeof path, "%s/g1.png", dir);
        REQUIRE(write_raw_png(path, 3, 1, 1, PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE, rows, 1, NULL, 0, NULL, 0));
        REQUIRE(texres__png_load(ctx, path, &out) == TEXRES_OK);
        CHECK_EQ_INT(out.channels, 1);
        CHECK_EQ_INT(out.pixels[0], 255);
        CHECK_EQ_INT(out.pixels[1], 0);
        CHECK_EQ_INT(out.pixels[2], 255);
        texres__free(ctx, out.pixels);
    }
    /* Adam7-interlaced RGB: the same pixels as written. */
    {
        enum { W = 13, H = 9 };
        uint8_t px[W * H * 3];
        fill_pattern(px, W, H, 3);
        snprintf(path, sizeof path, "%s/adam7.png", dir);
        REQUIRE(write_raw_png(path, W, H, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_ADAM7, px, W * 3, NULL, 0, NULL, 0));
        REQUIRE(texres__png_load(ctx, path, &out) == TEXRES_OK);
        CHECK_EQ_INT(out.channels, 3);
        CHECK(memcmp(out.pixels, px, sizeof px) == 0);
        texres__free(ctx, out.pixels);
    }
    texres_context_release(ctx);
    test_remove_tree(dir);
}

static void load_errors(void)
{
    char *dir = test_make_tmpdir();
    REQUIRE(dir);
    texres_context *ctx = make_ctx(NULL);
    REQUIRE(ctx);
    texres_image out = {-1, -1, -1, NULL};
    char path[256];

    snprintf(path, sizeof path, "%s/missing.png", dir);
    CHECK_EQ_INT(texres__png_load(ctx, path, &out), TEXRES_ERROR_IO);
    CHECK(strstr(texres_context_error(ctx), path) != NULL);

    snprintf(path, sizeof path, "%s/text.png", dir);
    FILE *f = fopen(path, "wb");
    REQUIRE(f);
    fputs("this is not a PNG file at all\n", f);
    fclose(f);
    CHECK_EQ_INT(texres__png_load(ctx, path, &out), TEXRES_ERROR_INVALID_DATA);
    CHECK(strstr(texres_context_error(ctx), path) != NULL);

    /* A valid PNG cut in half, and one with a corrupted data chunk. */
    uint8_t px[40 * 30 * 3];
    fill_pattern(px, 40, 30, 3);
    char good[256];
    snprintf(good, sizeof good, "%s/good.png", dir);
    texres_image img = {40, 30, 3, px};
    REQUIRE(texres_image_save_png(ctx, good, &img) == TEXRES_OK);
    f = fopen(good, "rb");
    REQUIRE(f);
    static uint8_t bytes[65536];
    size_t n = fread(bytes, 1, sizeof bytes, f);
    fclose(f);
    REQUIRE(n > 100 && n < sizeof bytes);
    snprintf(path, sizeof path, "%s/half.png", dir);
    f = fopen(path, "wb");
    REQUIRE(f);
    fwrite(bytes, 1, n / 2, f);
    fclose(f);
    CHECK_EQ_INT(texres__png_load(ctx, path, &out), TEXRES_ERROR_INVALID_DATA);
    CHECK(strstr(texres_context_error(ctx), path) != NULL);
    bytes[n / 2] ^= 0x55;
    snprintf(path, sizeof path, "%s/corrupt.png", dir);
    f = fopen(path, "wb");
    REQUIRE(f);
    fwrite(bytes, 1, n, f);
    fclose(f);
    CHECK_EQ_INT(texres__png_load(ctx, path, &out), TEXRES_ERROR_INVALID_DATA);
    CHECK_EQ_INT(out.width, -1);
    CHECK(out.pixels == NULL);
    texres_context_release(ctx);
    test_remove_tree(dir);
}

/* A real file from ../shared: 2048x1024 RGBA. */
static void load_shared_file(void)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/scenes/obj/StainedGlassLamp/StainedGlassLamp_glass_basecolor-alpha.png",
             test_shared_dir());
    texres_context *ctx = make_ctx(NULL);
    REQUIRE(ctx);
    texres_image out = {0};
    texres_result r = texres__png_load(ctx, path, &out);
    if (r != TEXRES_OK)
        fprintf(stderr, "%s\n", texres_context_error(ctx));
    REQUIRE(r == TEXRES_OK);
    CHECK_EQ_INT(out.width, 2048);
    CHECK_EQ_INT(out.height, 1024);
    CHECK_EQ_INT(out.channels, 4);
    /* Stained glass is partly see-through: some alpha below 255. */
    size_t translucent = 0;
    for (size_t i = 0; i < (size_t)out.width * out.height; i++)
        translucent += out.pixels[i * 4 + 3] < 255;
    CHECK(translucent > 0);
    texres__free(ctx, out.pixels);
    texres_context_release(ctx);
}

/* ------------------------------------------------------------------ demo scene */

static const char *const demo_textures[] = {"ground_checker", "near_rings",    "box5_grid",    "box5_normal",
                                            "box15_checker",  "wall_gradient", "hidden_unused"};

/* `texres demo-scene DIR` at the default size: the files, their sizes, and
 * the scene read back with texres's own reader (6 meshes, 42 triangles, 7
 * textures, 6 materials, the camera at (0, 1.6, 0) with yfov 50 degrees).
 * Needs the CLI dispatcher (tools/texres/main.c) and the glTF reader. */
static void demo_scene(void)
{
    char *dir = test_make_tmpdir();
    REQUIRE(dir);
    char out[256], cmd[1024], path[512];
    snprintf(out, sizeof out, "%s/demo", dir);
    snprintf(cmd, sizeof cmd, "'%s' demo-scene '%s' > '%s/log.txt'", TEXRES_CLI, out, dir);
    CHECK_EQ_INT(run(cmd), 0);
    texres_context *ctx = make_ctx(NULL);
    REQUIRE(ctx);
    for (size_t i = 0; i < sizeof demo_textures / sizeof demo_textures[0]; i++) {
        snprintf(path, sizeof path, "%s/textures/%s.png", out, demo_textures[i]);
        texres_image img = {0};
        texres_result r = texres__png_load(ctx, path, &img);
        if (r != TEXRES_OK)
            fprintf(stderr, "%s\n", texres_context_error(ctx));
        CHECK(r == TEXRES_OK);
        CHECK_EQ_INT(img.width, 2048);
        CHECK_EQ_INT(img.height, 2048);
        CHECK_EQ_INT(img.channels, 3);
        texres__free(ctx, img.pixels);
    }
    snprintf(path, sizeof path, "%s/demo.bin", out);
    CHECK(file_exists(path));
    snprintf(path, sizeof path, "%s/textures", out);
    CHECK_EQ_INT(count_entries(path), 7); /* no temporaries left */
    snprintf(path, sizeof path, "%s/demo.gltf", out);
    REQUIRE(file_exists(path));

    texres_scene *s = NULL;
    texres_result r = texres_scene_load(ctx, path, NULL, &s);
    if (r != TEXRES_OK)
        fprintf(stderr, "%s\n", texres_context_error(ctx));
    REQUIRE(r == TEXRES_OK);
    texres_scene_stats st;
    texres_scene_get_stats(s, &st);
    CHECK_EQ_INT(st.meshes, 6);
    CHECK_EQ_INT(st.instances, 6);
    CHECK_EQ_INT(st.triangles, 42);
    CHECK_EQ_INT(st.textures, 7);
    CHECK_EQ_INT(st.materials, 6);
    CHECK_EQ_INT(st.cameras, 1);
    for (int i = 0; i < st.textures && i < 7; i++) {
        texres_texture_desc td;
        REQUIRE(texres_scene_get_texture(s, i, &td) == TEXRES_OK);
        CHECK_EQ_INT(td.width, 2048);
        CHECK_EQ_INT(td.height, 2048);
    }
    texres_camera_desc cam;
    REQUIRE(texres_scene_get_camera(s, 0, &cam) == TEXRES_OK);
    CHECK_NEAR(cam.position[0], 0, 1e-5);
    CHECK_NEAR(cam.position[1], 1.6, 1e-5);
    CHECK_NEAR(cam.position[2], 0, 1e-5);
    CHECK_NEAR(cam.yfov, 0.8726646, 1e-5);
    /* Looking down -Z, pitched 8 degrees down. */
    double dx = cam.target[0] - cam.position[0], dy = cam.target[1] - cam.position[1],
           dz = cam.target[2] - cam.position[2];
    double len = sqrt(dx * dx + dy * dy + dz * dz);
    REQUIRE(len > 0);
    CHECK_NEAR(dx / len, 0, 1e-5);
    CHECK_NEAR(dy / len, -sin(8 * 3.14159265358979 / 180), 1e-4);
    CHECK_NEAR(dz / len, -cos(8 * 3.14159265358979 / 180), 1e-4);
    texres_scene_release(s);
    texres_context_release(ctx);
    test_remove_tree(dir);
}

/* The command line of demo-scene: help, usage errors (2), refusing a
 * non-empty DIR (1) unless --force, a DIR that is a file, nested DIRs. */
static void demo_scene_cli(void)
{
    char *dir = test_make_tmpdir();
    REQUIRE(dir);
    char cmd[1024], path[512];
    snprintf(cmd, sizeof cmd, "'%s' demo-scene --help > '%s/help.txt'", TEXRES_CLI, dir);
    CHECK_EQ_INT(run(cmd), 0);
    snprintf(path, sizeof path, "%s/help.txt", dir);
    FILE *f = fopen(path, "r");
    REQUIRE(f);
    char line[256] = {0};
    CHECK(fgets(line, sizeof line, f) && strstr(line, "demo-scene"));
    fclose(f);
    remove(path);

    snprintf(cmd, sizeof cmd, "'%s' demo-scene 2>/dev/null", TEXRES_CLI);
    CHECK_EQ_INT(run(cmd), 2);
    snprintf(cmd, sizeof cmd, "'%s' demo-scene '%s/a' --texture-size 3 2>/dev/null", TEXRES_CLI, dir);
    CHECK_EQ_INT(run(cmd), 2);
    snprintf(cmd, sizeof cmd, "'%s' demo-scene '%s/a' --texture-size 2k 2>/dev/null", TEXRES_CLI, dir);
    CHECK_EQ_INT(run(cmd), 2);
    snprintf(cmd, sizeof cmd, "'%s' demo-scene '%s/a' --bogus 2>/dev/null", TEXRES_CLI, dir);
    CHECK_EQ_INT(run(cmd), 2);
    snprintf(cmd, sizeof cmd, "'%s' demo-scene '%s/a' '%s/b' 2>/dev/null", TEXRES_CLI, dir, dir);
    CHECK_EQ_INT(run(cmd), 2);
    CHECK_EQ_INT(count_entries(dir), 0); /* usage errors create nothing */

    /* Nested DIR created; then refused because not empty; then --force. */
    snprintf(cmd, sizeof cmd, "'%s' demo-scene '%s/x/y' --texture-size 32 >/dev/null", TEXRES_CLI, dir);
    CHECK_EQ_INT(run(cmd), 0);
    snprintf(path, sizeof path, "%s/x/y/demo.gltf", dir);
    CHECK(file_exists(path));
    snprintf(cmd, sizeof cmd, "'%s' demo-scene '%s/x/y' --texture-size 32 2>'%s/err.txt' >/dev/null", TEXRES_CLI, dir,
             dir);
    CHECK_EQ_INT(run(cmd), 1);
    snprintf(path, sizeof path, "%s/err.txt", dir);
    f = fopen(path, "r");
    REQUIRE(f);
    memset(line, 0, sizeof line);
    CHECK(fgets(line, sizeof line, f) && strncmp(line, "texres: ", 8) == 0 && strstr(line, "/x/y"));
    fclose(f);
    snprintf(cmd, sizeof cmd, "'%s' demo-scene '%s/x/y' --texture-size 16 --force >/dev/null", TEXRES_CLI, dir);
    CHECK_EQ_INT(run(cmd), 0);
    texres_context *ctx = make_ctx(NULL);
    REQUIRE(ctx);
    texres_image img = {0};
    snprintf(path, sizeof path, "%s/x/y/textures/near_rings.png", dir);
    CHECK_EQ_INT(texres__png_load(ctx, path, &img), TEXRES_OK);
    CHECK_EQ_INT(img.width, 16);
    texres__free(ctx, img.pixels);
    texres_context_release(ctx);

    /* DIR is a regular file. */
    snprintf(path, sizeof path, "%s/err.txt", dir);
    snprintf(cmd, sizeof cmd, "'%s' demo-scene '%s' 2>/dev/null", TEXRES_CLI, path);
    CHECK_EQ_INT(run(cmd), 1);
    test_remove_tree(dir);
}

/* ------------------------------------------------------------------ alpha masks */

/* texres__image_decode_alpha against the full decode: at every reduction
 * each block is the rounded mean of the alpha it covers (edge blocks of
 * what they hold), for 8-bit RGBA and gray+alpha, 16-bit RGBA (high byte);
 * images without alpha (RGB PNG, JPEG) are opaque without pixels. */
static void alpha_reduced(void)
{
    texres_context *ctx = make_ctx(NULL);
    REQUIRE(ctx);
    const int w = 67, h = 41;
    for (int layout = 0; layout < 3; layout++) {
        int ch = layout == 1 ? 2 : 4, bpc = layout == 2 ? 2 : 1;
        texres__pixels px = {.width = w, .height = h, .channels = ch, .bytes_per_channel = bpc};
        REQUIRE(texres__pixels_alloc(ctx, &px, "test") == TEXRES_OK);
        fill_pattern(px.data, w, h * bpc, ch);
        uint8_t *png;
        size_t size;
        REQUIRE(texres__image_encode_png(ctx, &px, "test", &png, &size) == TEXRES_OK);
        texres__pixels full = {0};
        REQUIRE(texres__image_decode(ctx, png, size, "test", &full) == TEXRES_OK);
        for (int shift = 0; shift <= 7; shift++) {
            texres__alpha_pixels a = {0};
            REQUIRE(texres__image_decode_alpha(ctx, png, size, "test", shift, &a) == TEXRES_OK);
            int f = 1 << shift, ow = (w + f - 1) / f, oh = (h + f - 1) / f;
            CHECK_EQ_INT(a.width, ow);
            CHECK_EQ_INT(a.height, oh);
            CHECK_EQ_INT(a.src_width, w);
            CHECK_EQ_INT(a.src_height, h);
            REQUIRE(a.alpha);
            int bad = 0;
            for (int by = 0; by < oh; by++)
                for (int bx = 0; bx < ow; bx++) {
                    uint32_t sum = 0, n = 0;
                    for (int y = by * f; y < h && y < (by + 1) * f; y++)
                        for (int x = bx * f; x < w && x < (bx + 1) * f; x++, n++) {
                            size_t k = ((size_t)y * w + x) * ch + ch - 1;
                            sum += bpc == 1 ? ((const uint8_t *)full.data)[k] : ((const uint16_t *)full.data)[k] >> 8;
                        }
                    bad += a.alpha[by * ow + bx] != (sum + n / 2) / n;
                }
            CHECK_EQ_INT(bad, 0);
            texres__free(ctx, a.alpha);
        }
        texres__pixels_free(ctx, &full);
        texres__free(ctx, png);
        texres__pixels_free(ctx, &px);
    }
    /* no alpha channel: opaque, nothing decoded */
    texres__pixels rgb = {.width = w, .height = h, .channels = 3, .bytes_per_channel = 1};
    REQUIRE(texres__pixels_alloc(ctx, &rgb, "test") == TEXRES_OK);
    fill_pattern(rgb.data, w, h, 3);
    for (int jpeg = 0; jpeg < 2; jpeg++) {
        uint8_t *enc;
        size_t size;
        REQUIRE((jpeg ? texres__image_encode_jpeg(ctx, &rgb, 90, false, "test", &enc, &size)
                      : texres__image_encode_png(ctx, &rgb, "test", &enc, &size)) == TEXRES_OK);
        texres__alpha_pixels a = {0};
        REQUIRE(texres__image_decode_alpha(ctx, enc, size, "test", 2, &a) == TEXRES_OK);
        CHECK(!a.alpha);
        CHECK_EQ_INT(a.src_width, w);
        CHECK_EQ_INT(a.src_height, h);
        /* a cut-off stream fails cleanly */
        if (!jpeg) {
            texres__alpha_pixels b = {0};
            CHECK(texres__image_decode_alpha(ctx, enc, size / 2, "test", 1, &b) != TEXRES_OK || !b.alpha);
            texres__free(ctx, b.alpha);
        }
        texres__free(ctx, enc);
    }
    texres__pixels_free(ctx, &rgb);
    texres_context_release(ctx);
}

/* The alpha-only reader on real files (every PNG filter type occurs in
 * them) against libpng's full decode, at full resolution and reduced. */
static void alpha_shared_files(void)
{
    static const char *const files[] = {"StainedGlassLamp/glTF/StainedGlassLamp_grill_basecolor-alpha.png",
                                        "StainedGlassLamp/glTF/StainedGlassLamp_glass_basecolor-alpha.png",
                                        "GlassVaseFlowers/glTF/shrub_sorrel_01_color_1k.png"};
    texres_context *ctx = make_ctx(NULL);
    REQUIRE(ctx);
    for (int f = 0; f < 3; f++) {
        char path[4096];
        snprintf(path, sizeof path, "%s/scenes/%s", test_shared_dir(), files[f]);
        uint8_t *data;
        size_t size;
        REQUIRE(texres__read_file(ctx, path, &data, &size) == TEXRES_OK);
        texres__pixels full = {0};
        REQUIRE(texres__image_decode(ctx, data, size, path, &full) == TEXRES_OK);
        REQUIRE(full.channels == 4 && full.bytes_per_channel == 1);
        for (int shift = 0; shift <= 3; shift += 3) {
            texres__alpha_pixels a = {0};
            REQUIRE(texres__image_decode_alpha(ctx, data, size, path, shift, &a) == TEXRES_OK);
            REQUIRE(a.alpha);
            int fs = 1 << shift, bad = 0;
            for (int by = 0; by < a.height; by++)
                for (int bx = 0; bx < a.width; bx++) {
                    uint32_t sum = 0, n = 0;
                    for (int y = by * fs; y < full.height && y < (by + 1) * fs; y++)
                        for (int x = bx * fs; x < full.width && x < (bx + 1) * fs; x++, n++)
                            sum += ((const uint8_t *)full.data)[((size_t)y * full.width + x) * 4 + 3];
                    bad += a.alpha[(size_t)by * a.width + bx] != (sum + n / 2) / n;
                }
            CHECK_EQ_INT(bad, 0);
            texres__free(ctx, a.alpha);
        }
        texres__pixels_free(ctx, &full);
        texres__free(ctx, data);
    }
    texres_context_release(ctx);
}

/* Hostile bytes: every prefix, and every byte of a small RGBA and
 * gray+alpha PNG set to a few values, decode to a mask of the right size
 * or fail cleanly (run under AddressSanitizer by make test-asan). */
static void alpha_hostile(void)
{
    texres_context *ctx = make_ctx(NULL);
    REQUIRE(ctx);
    for (int ch = 2; ch <= 4; ch += 2) {
        texres__pixels px = {.width = 19, .height = 7, .channels = ch, .bytes_per_channel = 1};
        REQUIRE(texres__pixels_alloc(ctx, &px, "test") == TEXRES_OK);
        fill_pattern(px.data, 19, 7, ch);
        uint8_t *png;
        size_t size;
        REQUIRE(texres__image_encode_png(ctx, &px, "test", &png, &size) == TEXRES_OK);
        uint8_t *bad = malloc(size);
        REQUIRE(bad);
        int accepted = 0, rejected = 0;
        static const uint8_t values[] = {0x00, 0x01, 0x7f, 0x80, 0xff};
        for (size_t i = 0; i <= size; i++)
            for (int v = -1; v < (int)(sizeof values); v++) {
                size_t n = v < 0 ? i : size;
                if (n > size || (v >= 0 && i == size))
                    continue;
                memcpy(bad, png, size);
                if (v >= 0)
                    bad[i] = values[v];
                texres__alpha_pixels a = {0};
                for (int shift = 0; shift <= 2; shift += 2) {
                    if (texres__image_decode_alpha(ctx, bad, n, "hostile", shift, &a) == TEXRES_OK) {
                        accepted++;
                        if (a.alpha) {
                            CHECK(a.width == ((a.src_width + (1 << shift) - 1) >> shift));
                            CHECK(a.height == ((a.src_height + (1 << shift) - 1) >> shift));
                        }
                        texres__free(ctx, a.alpha);
                        a.alpha = NULL;
                    } else {
                        rejected++;
                    }
                }
            }
        CHECK(accepted > 0);
        CHECK(rejected > 0);
        free(bad);
        texres__free(ctx, png);
        texres__pixels_free(ctx, &px);
    }
    texres_context_release(ctx);
}

/* A truncated RGBA stream is an error, not a partial mask. */
static void alpha_truncated(void)
{
    texres_context *ctx = make_ctx(NULL);
    REQUIRE(ctx);
    texres__pixels px = {.width = 64, .height = 64, .channels = 4, .bytes_per_channel = 1};
    REQUIRE(texres__pixels_alloc(ctx, &px, "test") == TEXRES_OK);
    fill_pattern(px.data, 64, 64, 4);
    uint8_t *png;
    size_t size;
    REQUIRE(texres__image_encode_png(ctx, &px, "test", &png, &size) == TEXRES_OK);
    for (size_t cut = 8; cut < size; cut += size / 7) {
        texres__alpha_pixels a = {0};
        CHECK(texres__image_decode_alpha(ctx, png, cut, "test", 1, &a) != TEXRES_OK);
        CHECK(!a.alpha);
    }
    texres__free(ctx, png);
    texres__pixels_free(ctx, &px);
    texres_context_release(ctx);
}

TEST_MAIN(TEST_CASE(roundtrip_gray), TEST_CASE(roundtrip_gray_alpha), TEST_CASE(roundtrip_rgb),
          TEST_CASE(roundtrip_rgba), TEST_CASE(write_missing_directory), TEST_CASE(write_bad_arguments),
          TEST_CASE(dimension_limits), TEST_CASE(load_conversions), TEST_CASE(load_errors),
          TEST_CASE(load_shared_file), TEST_CASE(demo_scene), TEST_CASE(demo_scene_cli),
          TEST_CASE(alpha_reduced), TEST_CASE(alpha_truncated), TEST_CASE(alpha_shared_files),
          TEST_CASE(alpha_hostile))
