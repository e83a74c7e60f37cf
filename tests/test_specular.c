/* Specular chains against closed-form answers (camera of fixture.h: origin,
 * looking down -Z, q = world size of one final pixel at unit depth).
 *
 * A fronto-parallel quad of side S seen along a path whose footprint grows
 * by q*L per pixel needs S/(q*L) texels per UV unit. Through a flat mirror
 * L is the total path length; through a thin pane the direct distance;
 * through a slab of thickness T and index n the paraxial footprint is
 * q*(D - T + T/n); off a convex mirror of radius R (shading normals only)
 * the reflected spread gains 2*dp/R, so L = D1 + D2 + 2*D1*D2/R.
 * Tolerance 1%: the quads subtend a few degrees, so the paraxial forms hold
 * to well under that; 2% for the curved mirror, whose normals are the
 * first-order (linearly interpolated) sphere. */
#include "fixture.h"

#include <unistd.h>

static int plain_material(fixture *f, float metallic, float roughness, float transmission, float thickness)
{
    texres_material_desc m = {.metallic = metallic,
                              .roughness = roughness,
                              .transmission = transmission,
                              .thickness = thickness,
                              .ior = 1.5f};
    int id = -1;
    CHECK(texres_scene_add_material(f->scene, &m, &id) == TEXRES_OK);
    return id;
}

/* A square of half-side a at depth z (z < 0: in front of the camera),
 * facing +Z (towards the camera) or -Z. */
static void add_square(fixture *f, double a, double z, bool facing_camera, const float nrm[4][3], int material)
{
    float A = (float)a, Z = (float)z;
    float front[4][3] = {{-A, -A, Z}, {A, -A, Z}, {A, A, Z}, {-A, A, Z}};
    float back[4][3] = {{-A, -A, Z}, {-A, A, Z}, {A, A, Z}, {A, -A, Z}};
    float uv[4][2] = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
    add_quad_normals(f, facing_camera ? front : back, uv, nrm, material);
}

static texres_texture_result run_one(fixture *f, int texture, int specular_depth)
{
    texres_estimate_options o = {.prepass_scale = 0.5f, .specular_depth = specular_depth};
    texres_estimate *est = NULL;
    texres_texture_result r = {0};
    if (run(f, &o, &est))
        r = result_of(est, texture);
    texres_estimate_release(est);
    return r;
}

/* Mirror at z = -4 facing the camera; the textured quad behind the camera at
 * z = +2 facing the mirror: path length 4 + 6 = 10. */
static void planar_mirror(void)
{
    const double D1 = 4, D2 = 6, P = 200, L = D1 + D2, S = P * pixel_q() * L;
    fixture f = fixture_make(0);
    REQUIRE(f.scene);
    int t = add_texture(&f, "reflected", 2048, 2048);
    add_square(&f, 3, -D1, true, NULL, plain_material(&f, 1, 0, 0, 0));
    add_square(&f, S / 2, D2 - D1, false, NULL, add_material(&f, t, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
    texres_texture_result r = run_one(&f, t, 0);
    CHECK(r.seen);
    CHECK_REL(r.density[0], P, 0.01);
    CHECK_REL(r.density[1], P, 0.01);
    CHECK_EQ_INT(r.specular_samples, r.samples);
    /* without specular paths it is not seen at all */
    r = run_one(&f, t, TEXRES_SPECULAR_OFF);
    CHECK(!r.seen);
    /* a rough metal is no mirror */
    fixture_free(&f);
}

static void rough_metal_is_no_mirror(void)
{
    fixture f = fixture_make(0);
    REQUIRE(f.scene);
    int t = add_texture(&f, "reflected", 2048, 2048);
    add_square(&f, 3, -4, true, NULL, plain_material(&f, 1, 0.5f, 0, 0));
    add_square(&f, 0.5, 2, false, NULL, add_material(&f, t, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
    CHECK(!run_one(&f, t, 0).seen);
    fixture_free(&f);
}

/* A thin-walled pane (transmission, no volume) at z = -2 changes nothing:
 * the quad at z = -6 needs what it needs seen directly. */
static void thin_glass_pane(void)
{
    const double D = 6, P = 200, S = P * pixel_q() * D;
    fixture f = fixture_make(0);
    REQUIRE(f.scene);
    int t = add_texture(&f, "behind", 2048, 2048);
    add_square(&f, 3, -2, true, NULL, plain_material(&f, 0, 0, 1, 0));
    add_square(&f, S / 2, -D, true, NULL, add_material(&f, t, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
    texres_texture_result r = run_one(&f, t, 0);
    CHECK(r.seen);
    CHECK_REL(r.density[0], P, 0.01);
    CHECK_REL(r.density[1], P, 0.01);
    CHECK(r.specular_samples > 0);
    fixture_free(&f);
}

/* A slab from z = -2 to z = -3 (front face towards the camera, back face
 * away), index 1.5, then the quad at z = -6: footprint q*(6 - 1 + 1/1.5). */
static void thick_slab(void)
{
    const double D = 6, T = 1, n = 1.5, P = 150, S = P * pixel_q() * D;
    fixture f = fixture_make(0);
    REQUIRE(f.scene);
    int t = add_texture(&f, "behind", 2048, 2048);
    int glass = plain_material(&f, 0, 0, 1, (float)T);
    add_square(&f, 3, -2, true, NULL, glass);
    add_square(&f, 3, -2 - T, false, NULL, glass);
    add_square(&f, S / 2, -D, true, NULL, add_material(&f, t, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
    double expect = S / (pixel_q() * (D - T + T / n));
    texres_texture_result r = run_one(&f, t, 0);
    CHECK(r.seen);
    CHECK_REL(r.density[0], expect, 0.01);
    CHECK_REL(r.density[1], expect, 0.01);
    CHECK(r.density[0] > P * 1.04); /* visibly not the direct answer */
    /* one bounce gets the ray into the slab but not out: unseen */
    CHECK(!run_one(&f, t, 1).seen);
    fixture_free(&f);
}

/* A flat quad whose shading normals are those of a convex sphere of radius
 * R (bulging towards the camera): only the normal derivatives curve it. */
static void convex_mirror_shading_normals(void)
{
    const double D1 = 4, D2 = 6, R = 10, P = 100;
    const double L = D1 + D2 + 2 * D1 * D2 / R, S = P * pixel_q() * L;
    fixture f = fixture_make(0);
    REQUIRE(f.scene);
    int t = add_texture(&f, "reflected", 2048, 2048);
    const float a = 3;
    float nrm[4][3] = {{-a / (float)R, -a / (float)R, 1}, {a / (float)R, -a / (float)R, 1},
                       {a / (float)R, a / (float)R, 1}, {-a / (float)R, a / (float)R, 1}};
    add_square(&f, a, -D1, true, nrm, plain_material(&f, 1, 0, 0, 0));
    add_square(&f, S / 2, D2 - D1, false, NULL, add_material(&f, t, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
    texres_texture_result r = run_one(&f, t, 0);
    CHECK(r.seen);
    CHECK_REL(r.density[0], P, 0.02);
    CHECK_REL(r.density[1], P, 0.02);
    fixture_free(&f);
}

/* An alpha-masked quad (left half alpha 0, right half 255) in front of a
 * textured quad: the texture behind is seen through the open half only,
 * with its direct density; the mask's own texture only where it is solid. */
static void alpha_mask_opens(void)
{
    char dir[] = "/tmp/texres-mask-XXXXXX", png[64];
    REQUIRE(mkdtemp(dir));
    snprintf(png, sizeof png, "%s/mask.png", dir);
    enum { MW = 64, MH = 32 };
    static uint8_t px[MW * MH * 4];
    for (int y = 0; y < MH; y++)
        for (int x = 0; x < MW; x++) {
            uint8_t *p = px + (y * MW + x) * 4;
            p[0] = p[1] = p[2] = 200;
            p[3] = x < MW / 2 ? 0 : 255;
        }
    for (int mode = 0; mode < 2; mode++) {
        fixture f = fixture_make(0);
        REQUIRE(f.scene);
        texres_image img = {.width = MW, .height = MH, .channels = 4, .pixels = px};
        REQUIRE(texres_image_save_png(f.ctx, png, &img) == TEXRES_OK);
        texres_texture_desc md = {.source = TEXRES_SOURCE_IMAGE, .name = "mask", .uri = png, .width = MW, .height = MH};
        int mask_tex = -1, back = add_texture(&f, "behind", 2048, 2048);
        REQUIRE(texres_scene_add_texture(f.scene, &md, &mask_tex) == TEXRES_OK);
        add_screen_quad(&f, 6.0, 200, 0, 0, 1, 1, add_material(&f, back, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
        add_screen_quad(&f, 2.0, 600, 0, 0, 1, 1,
                        add_material(&f, mask_tex, TEXRES_KIND_BASE_COLOR, NULL, 0,
                                     mode ? TEXRES_ALPHA_MASK : TEXRES_ALPHA_OPAQUE));
        texres_estimate_options o = {.prepass_scale = 1};
        texres_estimate *est = NULL;
        REQUIRE(run(&f, &o, &est));
        texres_texture_result rb = result_of(est, back), rm = result_of(est, mask_tex);
        if (!mode) {
            CHECK(!rb.seen); /* opaque: hidden */
            CHECK_NEAR((double)rm.samples, 600.0 * 600, 600.0 * 600 * 0.02);
        } else {
            CHECK(rb.seen);
            CHECK_REL(rb.density[0], 200, 0.01);
            /* half of its 200 x 200 pixels show, within a pixel column */
            CHECK_NEAR((double)rb.samples, 200.0 * 100, 200.0 * 2);
            CHECK_NEAR((double)rm.samples, 600.0 * 300, 600.0 * 4);
        }
        texres_estimate_release(est);
        fixture_free(&f);
    }
    remove(png);
    rmdir(dir);
}

/* ---- the alpha masks' disk cache (src/prepass/alpha.c) */

enum { CMW = 1024, CMH = 512 };

/* A mask PNG with a diagonal cut-out and soft edges, so its reduced blocks
 * hold values between 0 and 255 (a wrong block shows in the samples). */
static bool write_mask_png(texres_context *ctx, const char *png)
{
    static uint8_t px[CMW * CMH * 4];
    for (int y = 0; y < CMH; y++)
        for (int x = 0; x < CMW; x++) {
            uint8_t *p = px + (y * CMW + x) * 4;
            int d = 2 * x - 3 * y - 160;
            p[0] = p[1] = p[2] = 180;
            p[3] = (uint8_t)(d < -8 ? 0 : d > 8 ? 255 : (d + 8) * 15);
        }
    texres_image img = {.width = CMW, .height = CMH, .channels = 4, .pixels = px};
    return texres_image_save_png(ctx, png, &img) == TEXRES_OK;
}

typedef struct mask_run {
    bool ok;
    uint64_t mask_samples, back_samples;
    int masks, masks_cached;
} mask_run;

/* The masked quad in front of a textured one, in a new scene (nothing kept
 * in memory from an earlier run), estimated with o. */
static mask_run run_masked(const char *png, texres_estimate_options o)
{
    mask_run m = {0};
    fixture f = fixture_make(0);
    if (!f.scene)
        return m;
    texres_texture_desc md = {.source = TEXRES_SOURCE_IMAGE, .name = "mask", .uri = png, .width = CMW, .height = CMH};
    int mask_tex = -1, back = add_texture(&f, "behind", 2048, 2048);
    if (texres_scene_add_texture(f.scene, &md, &mask_tex) == TEXRES_OK) {
        add_screen_quad(&f, 6.0, 200, 0, 0, 1, 1, add_material(&f, back, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
        add_screen_quad(&f, 2.0, 300, 0, 0, 1, 1,
                        add_material(&f, mask_tex, TEXRES_KIND_BASE_COLOR, NULL, 0, TEXRES_ALPHA_MASK));
        o.prepass_scale = 0.25f; /* a 480x270 pre-pass: the mask reduced to 512x256 blocks */
        texres_estimate *est = NULL;
        if (run(&f, &o, &est)) {
            texres_estimate_stats st;
            texres_estimate_get_stats(est, &st);
            m = (mask_run){.ok = true, .mask_samples = result_of(est, mask_tex).samples,
                           .back_samples = result_of(est, back).samples, .masks = st.masks,
                           .masks_cached = st.masks_cached};
        }
        texres_estimate_release(est);
    }
    fixture_free(&f);
    return m;
}

/* Names of the mask entries in dir (up to 8), their count. */
static int mask_entries(const char *dir, char names[8][512])
{
    char cmd[600];
    snprintf(cmd, sizeof cmd, "ls '%s' 2>/dev/null | grep '^mask-.*\\.bin$'", dir);
    FILE *p = popen(cmd, "r");
    int n = 0;
    char line[256];
    while (p && n < 8 && fgets(line, sizeof line, p)) {
        line[strcspn(line, "\n")] = 0;
        snprintf(names[n++], 512, "%s/%s", dir, line);
    }
    if (p)
        pclose(p);
    return n;
}

static bool same_masks(mask_run a, mask_run b)
{
    return a.ok && b.ok && a.mask_samples == b.mask_samples && a.back_samples == b.back_samples;
}

/* The mask image "<tmp>/mask-<tag>.png" written, and the cache folder
 * "<tmp>/cache-<tag>" named, for one test. */
static void mask_files(const char *tag, char png[512], char cache[512])
{
    snprintf(png, 512, "%s/mask-%s.png", test_tmpdir(), tag);
    snprintf(cache, 512, "%s/cache-%s", test_tmpdir(), tag);
    fixture f = fixture_make(0);
    REQUIRE(f.scene && write_mask_png(f.ctx, png));
    fixture_free(&f);
}

/* A cache hit gives the masks a decode gives: the same samples, exactly,
 * with no cache, writing it, and reading it. */
static void mask_cache_hit_same(void)
{
    char png[512], cache[512];
    mask_files("hit", png, cache);
    mask_run plain = run_masked(png, (texres_estimate_options){.no_cache = 1});
    REQUIRE(plain.ok);
    CHECK(plain.mask_samples > 1000 && plain.back_samples > 1000); /* both seen: the cut-out opens */
    CHECK_EQ_INT(plain.masks, 1);
    CHECK_EQ_INT(plain.masks_cached, 0);
    mask_run cold = run_masked(png, (texres_estimate_options){.cache_dir = cache});
    char names[8][512];
    CHECK_EQ_INT(mask_entries(cache, names), 1);
    mask_run warm = run_masked(png, (texres_estimate_options){.cache_dir = cache});
    CHECK(same_masks(plain, cold));
    CHECK(same_masks(plain, warm));
    CHECK_EQ_INT(cold.masks_cached, 0);
    CHECK_EQ_INT(warm.masks, 1);
    CHECK_EQ_INT(warm.masks_cached, 1);
}

/* A damaged entry (a flipped byte in the alpha, a wrong header, a cut file)
 * is ignored: the mask is decoded again, the samples do not change, and the
 * entry is written anew (the next run hits it). */
static void mask_cache_corrupt_ignored(void)
{
    char png[512], cache[512];
    mask_files("corrupt", png, cache);
    mask_run ref = run_masked(png, (texres_estimate_options){.cache_dir = cache});
    REQUIRE(ref.ok);
    char names[8][512];
    REQUIRE(mask_entries(cache, names) == 1);
    for (int damage = 0; damage < 3; damage++) {
        size_t n = 0;
        uint8_t *d = test_read_file(names[0], &n);
        REQUIRE(d && n > 64);
        if (damage == 0)
            d[n - 100] ^= 0x40; /* one alpha byte */
        else if (damage == 1)
            d[16] ^= 1; /* the width in the header */
        else
            n -= 1; /* cut short */
        FILE *o = fopen(names[0], "wb");
        REQUIRE(o);
        CHECK(fwrite(d, 1, n, o) == n);
        fclose(o);
        free(d);
        mask_run bad = run_masked(png, (texres_estimate_options){.cache_dir = cache});
        CHECK(same_masks(ref, bad));
        CHECK_EQ_INT(bad.masks_cached, 0);
        mask_run again = run_masked(png, (texres_estimate_options){.cache_dir = cache});
        CHECK(same_masks(ref, again));
        CHECK_EQ_INT(again.masks_cached, 1);
    }
}

/* --no-cache neither reads nor writes: the named folder and the default
 * one ($XDG_CACHE_HOME/texres) stay empty. */
static void mask_no_cache_writes_nothing(void)
{
    char png[512], cache[512], xdg[512], cmd[1200];
    mask_files("none", png, cache);
    snprintf(xdg, sizeof xdg, "%s/xdg", test_tmpdir());
    REQUIRE(setenv("XDG_CACHE_HOME", xdg, 1) == 0);
    mask_run m = run_masked(png, (texres_estimate_options){.no_cache = 1, .cache_dir = cache});
    mask_run d = run_masked(png, (texres_estimate_options){.no_cache = 1});
    CHECK(m.ok && d.ok);
    CHECK_EQ_INT(m.masks, 1);
    CHECK_EQ_INT(m.masks_cached, 0);
    snprintf(cmd, sizeof cmd, "test -z \"$(ls -A '%s' '%s' 2>/dev/null)\"", cache, xdg);
    CHECK(system(cmd) == 0);
    /* the same run with the default cache does write there */
    mask_run w = run_masked(png, (texres_estimate_options){0});
    CHECK(same_masks(m, w));
    char names[8][512], where[600];
    snprintf(where, sizeof where, "%s/texres", xdg);
    CHECK_EQ_INT(mask_entries(where, names), 1);
}

TEST_MAIN(TEST_CASE(alpha_mask_opens), TEST_CASE(planar_mirror), TEST_CASE(rough_metal_is_no_mirror), TEST_CASE(thin_glass_pane),
          TEST_CASE(thick_slab), TEST_CASE(convex_mirror_shading_normals), TEST_CASE(mask_cache_hit_same),
          TEST_CASE(mask_cache_corrupt_ignored), TEST_CASE(mask_no_cache_writes_nothing))
