/* Content-aware sizing (src/estimate/content.c, error.c): answers known in
 * advance. A flat texture drops to the minimum size from any view; a
 * texture whose detail lies in one UV island is sized by that island's
 * demand alone; a smooth checkerboard keeps the level that still resolves
 * its period; the predicted error of halving an image matches the MSE of
 * texres render with the halved texture on a fronto-parallel view, and so
 * does the loss at the geometric size where an anisotropic lookup reads a
 * level finer; the cache gives the same answer without decoding; budgets
 * are met. */
#include "harness.h"

#include "estimate/content.h"
#include "estimate/estimate.h"
#include "scene/scene.h"
#include "texture/texture.h"
#include "texres/texres.h"

#include <math.h>
#include <string.h>

static texres_context *make_ctx(void)
{
    texres_context *ctx = NULL;
    if (texres_context_create(NULL, &ctx) != TEXRES_OK)
        abort();
    return ctx;
}

static uint32_t lcg(uint32_t *s)
{
    *s = *s * 1664525u + 1013904223u;
    return *s >> 8;
}

/* ---- procedural textures (sRGB-encoded [0, 1] values) */

static int flat_texture(void *user, int w, int h, int channels, float *out)
{
    (void)user;
    for (size_t i = 0; i < (size_t)w * h * channels; i++)
        out[i] = i % (size_t)channels == 3 ? 1.0f : 0.4f;
    return 0;
}

/* Detail at every scale: per-texel noise plus sines; left half only when
 * user is non-NULL (the right half is flat). */
static int noise_texture(void *user, int w, int h, int channels, float *out)
{
    uint32_t s = 99;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            double u = (x + 0.5) / w, v = (y + 0.5) / h;
            double n = (lcg(&s) & 255) / 255.0 - 0.5;
            double g = 0.5 + 0.2 * n + 0.1 * sin(2 * M_PI * 37 * u) * sin(2 * M_PI * 29 * v);
            if (user && u >= 0.5)
                g = 0.5;
            for (int c = 0; c < channels; c++)
                out[((size_t)y * w + x) * channels + c] = c == 3 ? 1.0f : (float)g;
        }
    return 0;
}

/* sin(2 pi x / P) sin(2 pi y / P): a checkerboard with no edges, of period
 * *(int *)user texels. */
static int checker_texture(void *user, int w, int h, int channels, float *out)
{
    double p = *(const int *)user;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            double g = 0.5 + 0.35 * sin(2 * M_PI * (x + 0.5) / p) * sin(2 * M_PI * (y + 0.5) / p);
            for (int c = 0; c < channels; c++)
                out[((size_t)y * w + x) * channels + c] = c == 3 ? 1.0f : (float)g;
        }
    return 0;
}

/* ---- scenes: a camera at the origin looking down -Z with a 90 degree
 * field of view, so the square [-1, 1]^2 at z = -1 fills a square picture */

static int add_tex(texres_scene *s, texres_synthesize_fn fn, void *user, int size)
{
    texres_texture_desc d = {.source = TEXRES_SOURCE_PROCEDURAL, .name = "t", .width = size, .height = size,
                             .synthesize = fn, .user = user};
    int id = -1;
    CHECK(texres_scene_add_texture(s, &d, &id) == TEXRES_OK);
    return id;
}

/* A material with the texture in one slot; emissive materials are black
 * and fully rough, so what shows is the emission. */
static int add_mat(texres_scene *s, int tex, texres_kind kind)
{
    texres_material_desc m = {.metallic = 0, .roughness = 1, .slot_count = 1};
    if (kind == TEXRES_KIND_EMISSIVE) {
        m.emissive[0] = m.emissive[1] = m.emissive[2] = 1;
        m.base_color[3] = 1;
    } else {
        for (int c = 0; c < 4; c++)
            m.base_color[c] = 1;
    }
    m.slots[0] = (texres_texture_slot){.texture = tex, .kind = kind};
    int id = -1;
    CHECK(texres_scene_add_material(s, &m, &id) == TEXRES_OK);
    return id;
}

/* The screen rectangle [x0, x1] x [y0, y1] (in [-1, 1], y up) at z = -1,
 * with u over [u0, u1] left to right and v over [0, 1] top to bottom. */
static void add_rect(texres_scene *s, float x0, float y0, float x1, float y1, float u0, float u1, int mat)
{
    float pos[12] = {x0, y0, -1, x1, y0, -1, x1, y1, -1, x0, y1, -1};
    float uv[8] = {u0, 1, u1, 1, u1, 0, u0, 0};
    uint32_t idx[6] = {0, 1, 2, 0, 2, 3};
    texres_mesh_desc m = {.vertex_count = 4, .positions = pos, .uvs = {uv}, .index_count = 6, .indices = idx,
                          .material = mat};
    int mesh = -1;
    CHECK(texres_scene_add_mesh(s, &m, &mesh) == TEXRES_OK);
    CHECK(texres_scene_add_instance(s, mesh, NULL, NULL) == TEXRES_OK);
}

static texres_view square_view(int size)
{
    texres_view v = {.width = size, .height = size, .kind = TEXRES_VIEW_LOOKAT};
    v.lookat = (texres_camera_desc){.position = {0, 0, 0}, .target = {0, 0, -1}, .up = {0, 1, 0},
                                    .yfov = (float)(M_PI / 2)};
    return v;
}

static texres_texture_result estimate_one(texres_scene *s, int size, texres_estimate_options o, int tex,
                                          texres_estimate **keep)
{
    texres_view v = square_view(size);
    texres_estimate *est = NULL;
    texres_texture_result r = {0};
    o.no_cache = 1;
    if (!o.prepass_scale)
        o.prepass_scale = 1;
    if (texres_estimate_run(s, &v, 1, &o, &est) != TEXRES_OK) {
        CHECK(!"estimate failed");
        abort();
    }
    CHECK(texres_estimate_get(est, tex, &r) == TEXRES_OK);
    if (keep)
        *keep = est;
    else
        texres_estimate_release(est);
    return r;
}

/* A flat colour has nothing to lose: the minimum size from a far view and
 * from one that needs every texel, where the geometric size keeps all. */
/* The emission tests' options: pure emission seen head-on reaches the
 * picture at 0.8 of the map's MSE in texres render (its display
 * transform), not at the emissive default, which is calibrated on whole
 * scenes (docs/estimate.md, "Sensitivities"); and through texres render's
 * own profile, mipmap. */
static texres_estimate_options emission_options(double target)
{
    texres_estimate_options o = {.target_mse = target, .sensitivity_set = 1u << TEXRES_KIND_EMISSIVE,
                                 .renderer = TEXRES_RENDERER_MIPMAP};
    o.sensitivity[TEXRES_KIND_EMISSIVE] = 0.8f;
    return o;
}

static void flat_drops_to_min(void)
{
    texres_context *ctx = make_ctx();
    texres_scene *s = NULL;
    REQUIRE(texres_scene_create(ctx, &s) == TEXRES_OK);
    int t = add_tex(s, flat_texture, NULL, 1024);
    add_rect(s, -1, -1, 1, 1, 0, 1, add_mat(s, t, TEXRES_KIND_BASE_COLOR));
    int sizes[2] = {64, 1024};
    for (int i = 0; i < 2; i++) {
        texres_texture_result r = estimate_one(s, sizes[i], (texres_estimate_options){0}, t, NULL);
        CHECK(r.analyzed);
        CHECK_EQ_INT(r.geometric[0], sizes[i]);
        CHECK_EQ_INT(r.chosen[0], 32);
        CHECK_EQ_INT(r.chosen[1], 32);
        CHECK(r.predicted_mse >= 0 && r.predicted_mse < 1e-6);
    }
    texres_scene_release(s);
    texres_context_release(ctx);
}

/* noise_texture, counting its calls in *(int *)user. */
static int counted_noise(void *user, int w, int h, int channels, float *out)
{
    ++*(int *)user;
    return noise_texture(NULL, w, h, channels, out);
}

/* A map that no kind weighs (occlusion and thickness, whose default
 * sensitivity is 0: path tracers compute occlusion and trace the volume)
 * costs nothing at any size: it drops to the minimum without being
 * synthesized (or decoded) for its content, where a map full of detail is
 * measured and kept once its kind weighs. */
static void weightless_skips_analysis(void)
{
    texres_context *ctx = make_ctx();
    texres_scene *s = NULL;
    REQUIRE(texres_scene_create(ctx, &s) == TEXRES_OK);
    int calls[2] = {0, 0};
    int base = add_tex(s, flat_texture, NULL, 256);
    int ao = -1, thick = -1;
    texres_texture_desc d = {.source = TEXRES_SOURCE_PROCEDURAL,
                             .name = "ao",
                             .width = 1024,
                             .height = 1024,
                             .synthesize = counted_noise,
                             .user = &calls[0]};
    CHECK(texres_scene_add_texture(s, &d, &ao) == TEXRES_OK);
    d.name = "thickness";
    d.user = &calls[1];
    CHECK(texres_scene_add_texture(s, &d, &thick) == TEXRES_OK);
    texres_material_desc m = {.metallic = 0,
                              .roughness = 1,
                              .transmission = 0.5f,
                              .thickness = 0.1f,
                              .base_color = {1, 1, 1, 1},
                              .slot_count = 3};
    m.slots[0] = (texres_texture_slot){.texture = base, .kind = TEXRES_KIND_BASE_COLOR};
    m.slots[1] = (texres_texture_slot){.texture = ao, .kind = TEXRES_KIND_OCCLUSION};
    m.slots[2] = (texres_texture_slot){.texture = thick, .kind = TEXRES_KIND_THICKNESS};
    int mat = -1;
    CHECK(texres_scene_add_material(s, &m, &mat) == TEXRES_OK);
    add_rect(s, -1, -1, 1, 1, 0, 1, mat);
    texres_estimate *est = NULL;
    texres_texture_result r = estimate_one(s, 1024, (texres_estimate_options){.target_mse = 0.1}, ao, &est);
    CHECK_EQ_INT(r.geometric[0], 1024);
    CHECK(!r.analyzed);
    CHECK_EQ_INT(r.chosen[0], 32);
    CHECK_NEAR(r.predicted_mse, 0, 0);
    CHECK(texres_estimate_get(est, thick, &r) == TEXRES_OK);
    CHECK(!r.analyzed);
    CHECK_EQ_INT(r.chosen[0], 32);
    CHECK_EQ_INT(calls[0], 0);
    CHECK_EQ_INT(calls[1], 0);
    double p = -1;
    CHECK(texres_estimate_predict(est, ao, 1024, 1024, &p) == TEXRES_OK && p == 0);
    texres_estimate_release(est);
    /* weighed, the same map is measured and keeps its detail */
    texres_estimate_options o = {.target_mse = 0.1, .sensitivity_set = 1u << TEXRES_KIND_OCCLUSION};
    o.sensitivity[TEXRES_KIND_OCCLUSION] = 0.5f;
    r = estimate_one(s, 1024, o, ao, &est);
    CHECK(r.analyzed);
    CHECK(calls[0] >= 1);
    CHECK(r.chosen[0] >= 512);
    CHECK(texres_estimate_predict(est, ao, 256, 256, &p) == TEXRES_OK && p > 0.1);
    CHECK_EQ_INT(calls[1], 0);
    texres_estimate_release(est);
    texres_scene_release(s);
    /* seen only by samples with no density (a mesh without UVs): the
     * weightless map still drops to the minimum, a weighed one keeps its
     * size (its need is unknown) */
    REQUIRE(texres_scene_create(ctx, &s) == TEXRES_OK);
    base = add_tex(s, flat_texture, NULL, 256);
    d.user = &calls[0];
    CHECK(texres_scene_add_texture(s, &d, &ao) == TEXRES_OK);
    m.slot_count = 2;
    CHECK(texres_scene_add_material(s, &m, &mat) == TEXRES_OK);
    float pos[12] = {-1, -1, -1, 1, -1, -1, 1, 1, -1, -1, 1, -1};
    uint32_t idx[6] = {0, 1, 2, 0, 2, 3};
    texres_mesh_desc md = {.vertex_count = 4, .positions = pos, .index_count = 6, .indices = idx, .material = mat};
    int mesh = -1;
    CHECK(texres_scene_add_mesh(s, &md, &mesh) == TEXRES_OK);
    CHECK(texres_scene_add_instance(s, mesh, NULL, NULL) == TEXRES_OK);
    r = estimate_one(s, 256, (texres_estimate_options){.target_mse = 0.1}, ao, &est);
    CHECK(r.seen && !(r.density[0] > 0));
    CHECK_EQ_INT(r.chosen[0], 32);
    CHECK_NEAR(r.predicted_mse, 0, 0);
    CHECK(texres_estimate_get(est, base, &r) == TEXRES_OK);
    CHECK(r.seen);
    CHECK_EQ_INT(r.chosen[0], 256);
    texres_estimate_release(est);
    texres_scene_release(s);
    texres_context_release(ctx);
}

/* Detail only in the left half of the texture (u < 0.5). A big rectangle
 * shows the middle of the flat right half (u 0.625..0.875, away from the
 * detail that filters leak across u = 0.5 and, repeating, u = 1) at 512 x
 * 256 texels per UV unit; a small one the detailed half at 128 (u) x 64
 * (v). The geometric size follows the big rectangle; the content-aware one
 * the small rectangle alone, under any target. */
static void island_decides(void)
{
    texres_context *ctx = make_ctx();
    texres_scene *s = NULL, *alone = NULL;
    REQUIRE(texres_scene_create(ctx, &s) == TEXRES_OK);
    REQUIRE(texres_scene_create(ctx, &alone) == TEXRES_OK);
    int half = 1;
    int t = add_tex(s, noise_texture, &half, 1024);
    int m = add_mat(s, t, TEXRES_KIND_BASE_COLOR);
    add_rect(s, -1, -1, 0, 1, 0.625f, 0.875f, m);  /* 128 x 256 px over u 0.625..0.875 */
    add_rect(s, 0.5f, 0.5f, 1, 1, 0, 0.5f, m);     /* 64 x 64 px over u 0..0.5 */
    int ta = add_tex(alone, noise_texture, &half, 1024);
    add_rect(alone, 0.5f, 0.5f, 1, 1, 0, 0.5f, add_mat(alone, ta, TEXRES_KIND_BASE_COLOR));
    texres_estimate_options g = {.size_mode = TEXRES_SIZE_GEOMETRIC};
    texres_texture_result ra = estimate_one(alone, 256, g, ta, NULL);
    texres_texture_result rg = estimate_one(s, 256, g, t, NULL);
    CHECK_EQ_INT(rg.chosen[0], 512);
    CHECK_EQ_INT(rg.chosen[1], 256);
    CHECK_EQ_INT(ra.chosen[0], 128);
    CHECK_EQ_INT(ra.chosen[1], 64);
    /* Under either renderer profile the flat rectangle adds nothing: the
     * size is the island's alone. The mipmap profile filters away what is
     * finer than the island's pixels, so its finer axis decides (cuts keep
     * the aspect); point sampling keeps part of that detail, more at so
     * low a target. */
    static const texres_renderer_profile profiles[] = {TEXRES_RENDERER_MIPMAP, TEXRES_RENDERER_POINT};
    for (int i = 0; i < 2; i++) {
        texres_estimate_options o = {.target_mse = 1e-3, .renderer = profiles[i]};
        texres_texture_result r = estimate_one(s, 256, o, t, NULL);
        texres_texture_result rc = estimate_one(alone, 256, o, ta, NULL);
        CHECK_EQ_INT(r.chosen[0], rc.chosen[0]);
        CHECK_EQ_INT(r.chosen[1], rc.chosen[1]);
        if (profiles[i] == TEXRES_RENDERER_MIPMAP) {
            CHECK_EQ_INT(r.chosen[0], 128);
            CHECK_EQ_INT(r.chosen[1], 128);
        } else {
            CHECK(r.chosen[0] >= 128 && r.chosen[1] >= 128);
        }
    }
    texres_scene_release(s);
    texres_scene_release(alone);
    texres_context_release(ctx);
}

/* Per-texel noise in the first quarter of every 32-texel column band (a
 * tile's width at 512 texels), flat grey elsewhere. */
static int banded_noise(void *user, int w, int h, int channels, float *out)
{
    (void)user;
    uint32_t s = 7;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            double n = (lcg(&s) & 255) / 255.0 - 0.5;
            double g = x % 32 < 8 ? 0.5 + 0.4 * n : 0.5;
            for (int c = 0; c < channels; c++)
                out[((size_t)y * w + x) * channels + c] = c == 3 ? 1.0f : (float)g;
        }
    return 0;
}

/* The analysis counts only the detail of texels the UVs reach: strips that
 * map only the flat part of each tile (u 16..24 of every 32 texels) lose
 * nothing to a halving, although their tiles share the noise, and so do
 * strips over u 0..8 moved there by KHR_texture_transform's offset; the
 * same strips over the noise (u 0..8) lose what their whole tiles do. A
 * rect over 10^5 UV periods, a triangle over 10^5 in both axes and one
 * whose UVs are not numbers end the coverage's work (the texture counted
 * whole) and are estimated. */
static void uv_cover_weighs_reached_texels(void)
{
    texres_context *ctx = make_ctx();
    double e[3];
    for (int i = 0; i < 3; i++) {
        texres_scene *s = NULL;
        REQUIRE(texres_scene_create(ctx, &s) == TEXRES_OK);
        int t = add_tex(s, banded_noise, NULL, 512);
        int m = add_mat(s, t, TEXRES_KIND_EMISSIVE);
        if (i == 2) { /* the same material, its slot offset by 16 texels */
            texres_material_desc d = s->materials[m].desc;
            d.slots[0].offset[0] = 16.0f / 512;
            REQUIRE(texres_scene_add_material(s, &d, &m) == TEXRES_OK);
        }
        int u0 = i == 0 ? 16 : 0;
        for (int k = 0; k < 16; k++) { /* 8 texels to 8 pixels of 512, in every 32 */
            float x0 = -1 + (float)(32 * k) / 256;
            add_rect(s, x0, -1, x0 + 8.0f / 256, 1, (float)(32 * k + u0) / 512, (float)(32 * k + u0 + 8) / 512, m);
        }
        texres_estimate *est = NULL;
        (void)estimate_one(s, 512, emission_options(1), t, &est);
        REQUIRE(texres_estimate_predict(est, t, 256, 256, &e[i]) == TEXRES_OK);
        texres_estimate_release(est);
        texres_scene_release(s);
    }
    fprintf(stderr, "halving: strips over the flat part %.4f, offset there %.4f, over the noise %.2f\n", e[0], e[2],
            e[1]);
    CHECK(e[1] > 5);
    CHECK(e[0] < 0.01 * e[1]);
    CHECK(e[2] < 0.01 * e[1]);
    for (int i = 0; i < 3; i++) {
        texres_scene *s = NULL;
        REQUIRE(texres_scene_create(ctx, &s) == TEXRES_OK);
        int t = add_tex(s, banded_noise, NULL, 512);
        int m = add_mat(s, t, TEXRES_KIND_EMISSIVE);
        if (i < 2) {
            add_rect(s, -1, -1, 0, 1, 0, i == 0 ? 1e5f : NAN, m);
        } else { /* one triangle over 10^5 periods both ways: 10^10 rows' worth of texels */
            float pos[9] = {-1, -1, -1, 0, -1, -1, -1, 1, -1}, uv[6] = {0, 0, 1e5f, 0, 0, 1e5f};
            uint32_t idx[3] = {0, 1, 2};
            texres_mesh_desc md = {
                .vertex_count = 3, .positions = pos, .uvs = {uv}, .index_count = 3, .indices = idx, .material = m};
            int mesh = -1;
            REQUIRE(texres_scene_add_mesh(s, &md, &mesh) == TEXRES_OK);
            REQUIRE(texres_scene_add_instance(s, mesh, NULL, NULL) == TEXRES_OK);
        }
        add_rect(s, 0, -1, 1, 1, 0, 0.5f, m);
        texres_texture_result r = estimate_one(s, 256, emission_options(1), t, NULL);
        CHECK(r.analyzed);
        CHECK(isfinite(r.predicted_mse));
        texres_scene_release(s);
    }
    texres_context_release(ctx);
}

/* A smooth checkerboard of period P texels, seen at one texel per pixel:
 * the level that keeps it is set by texels per period alone, not by P or
 * the texture's size, and lies where the period still has 4 to 16 texels
 * (2 texels a period lose it all; 32 lose no more than 8-bit rounding). */
static void checker_keeps_resolving_level(void)
{
    texres_context *ctx = make_ctx();
    static int periods[] = {16, 32, 64};
    int per_period[3];
    for (int i = 0; i < 3; i++) {
        texres_scene *s = NULL;
        REQUIRE(texres_scene_create(ctx, &s) == TEXRES_OK);
        int t = add_tex(s, checker_texture, &periods[i], 512);
        add_rect(s, -1, -1, 1, 1, 0, 1, add_mat(s, t, TEXRES_KIND_EMISSIVE));
        texres_estimate *est = NULL;
        texres_texture_result r = estimate_one(s, 512, emission_options(2), t, &est);
        int p = periods[i];
        double e32 = 0, e2;
        if (p >= 32)
            REQUIRE(texres_estimate_predict(est, t, 512 * 32 / p, 512 * 32 / p, &e32) == TEXRES_OK);
        REQUIRE(texres_estimate_predict(est, t, 512 * 2 / p, 512 * 2 / p, &e2) == TEXRES_OK);
        per_period[i] = r.chosen[0] * p / 512;
        fprintf(stderr, "period %d: chosen %dx%d (%d texels a period), E(32 texels a period) %.4f, E(2) %.1f\n", p,
                r.chosen[0], r.chosen[1], per_period[i], e32, e2);
        CHECK(e32 < 0.5); /* the 8-bit rounding of a resize, nothing more */
        CHECK(e2 > 500);
        CHECK(per_period[i] >= 4 && per_period[i] <= 16);
        CHECK_EQ_INT(r.chosen[1], r.chosen[0]);
        CHECK(r.predicted_mse <= 2);
        texres_estimate_release(est);
        texres_scene_release(s);
    }
    CHECK_EQ_INT(per_period[1], per_period[0]);
    CHECK_EQ_INT(per_period[2], per_period[0]);
    texres_context_release(ctx);
}

/* Sines of 9 to 53 cycles over the texture, in both axes: detail below
 * and near a 128-texel texture's Nyquist limit, no noise. */
static int sines_texture(void *user, int w, int h, int channels, float *out)
{
    (void)user;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            double u = (x + 0.5) / w, v = (y + 0.5) / h;
            double g = 0.5 + 0.12 * sin(2 * M_PI * 53 * u) + 0.12 * sin(2 * M_PI * 41 * v + 1) +
                       0.1 * sin(2 * M_PI * 9 * (u + v)) + 0.08 * sin(2 * M_PI * 29 * (u - 0.5 * v));
            for (int c = 0; c < channels; c++)
                out[((size_t)y * w + x) * channels + c] = c == 3 ? 1.0f : (float)(g * (0.8 + 0.1 * c));
        }
    return 0;
}

/* Emission seen head-on at one texel per pixel: the predicted MSE of
 * serving it at half size against texres render's MSE with the half-size
 * texture (the bake's resize): within 10% for band-limited detail (sines),
 * within 15% for per-texel white noise (the fitted one-texel kernel is a
 * compromise between the two spectra). */
static void halving_matches_render(void)
{
    texres_synthesize_fn fns[2] = {noise_texture, sines_texture};
    for (int i = 0; i < 2; i++) {
        texres_context *ctx = make_ctx();
        texres_scene *s = NULL;
        REQUIRE(texres_scene_create(ctx, &s) == TEXRES_OK);
        int t = add_tex(s, fns[i], NULL, 128);
        add_rect(s, -1, -1, 1, 1, 0, 1, add_mat(s, t, TEXRES_KIND_EMISSIVE));
        texres_estimate *est = NULL;
        estimate_one(s, 128, emission_options(0), t, &est);
        texres_view v = square_view(128);
        texres_render_options ro = {.spp = 64, .seed = 3, .max_depth = 1};
        texres_image ref = {0};
        REQUIRE(texres_render_run(s, &v, &ro, &ref, NULL) == TEXRES_OK);
        /* halved, and the half step between (128 / sqrt 2, as --size-steps 2 rounds it) */
        const int sides[2] = {64, 92};
        for (int j = 0; j < 2; j++) {
            double pred;
            REQUIRE(texres_estimate_predict(est, t, sides[j], sides[j], &pred) == TEXRES_OK);
            const int sizes[1][2] = {{sides[j], sides[j]}};
            ro.texture_sizes = sizes;
            ro.texture_size_count = 1;
            texres_image cut = {0};
            REQUIRE(texres_render_run(s, &v, &ro, &cut, NULL) == TEXRES_OK);
            texres_compare_result c;
            REQUIRE(texres_image_compare(ctx, &ref, &cut, 0, &c, NULL) == TEXRES_OK);
            fprintf(stderr, "%d^2 %s: predicted %.3f, rendered %.3f (ratio %.3f)\n", sides[j], i ? "sines" : "noise",
                    pred, c.mse, c.mse / pred);
            CHECK(pred > 5);
            CHECK(fabs(c.mse / pred - 1) < (j ? 0.25 : i ? 0.10 : 0.15));
            texres_image_free(ctx, &cut);
        }
        texres_image_free(ctx, &ref);
        texres_estimate_release(est);
        texres_scene_release(s);
        texres_context_release(ctx);
    }
}

/* Rounding the picture to 8 bits: a change far under a level moves a
 * share of the pixels by one whole level, so the MSE two 8-bit pictures
 * measure is E[d^2] plus E[r (1 - r)], r = frac |d| (error.c; Showroom in
 * Cycles, bench/README.md, "Fifteenth pass"). The sines lose about the same
 * detail in every tile when halved; weighed at 1/5000 of the emission's 0.8,
 * the bands' part e is 1/5000 of the full weight's, and the prediction is e
 * plus that excess for d normal with variance e, summed here from its
 * Fourier series, 1/6 - sum_n exp(-2 pi^2 n^2 e) / (pi n)^2: within 3%
 * (the tiles' spread), and 3.5 times e. At the full weight the excess is
 * 1/6, beside the bands' 255. */
static double excess_series(double e)
{
    double g = 1.0 / 6;
    for (int n = 1; n <= 20000; n++)
        g -= exp(-2 * M_PI * M_PI * n * n * e) / (M_PI * M_PI * n * n);
    return g;
}

static void rounding_excess_predicted(void)
{
    const double weak = 5000;
    double pred[2];
    for (int i = 0; i < 2; i++) {
        texres_context *ctx = make_ctx();
        texres_scene *s = NULL;
        REQUIRE(texres_scene_create(ctx, &s) == TEXRES_OK);
        int t = add_tex(s, sines_texture, NULL, 128);
        add_rect(s, -1, -1, 1, 1, 0, 1, add_mat(s, t, TEXRES_KIND_EMISSIVE));
        texres_estimate_options o = emission_options(0);
        o.sensitivity[TEXRES_KIND_EMISSIVE] /= i ? (float)weak : 1.0f;
        texres_estimate *est = NULL;
        estimate_one(s, 128, o, t, &est);
        REQUIRE(texres_estimate_predict(est, t, 64, 64, &pred[i]) == TEXRES_OK);
        texres_estimate_release(est);
        texres_scene_release(s);
        texres_context_release(ctx);
    }
    double e = (pred[0] - 1.0 / 6) / weak, want = e + excess_series(e);
    fprintf(stderr, "halved: full weight %.3f; weak %.4f, bands %.4f, with the excess %.4f\n", pred[0], pred[1], e,
            want);
    CHECK(pred[0] > 100);
    CHECK(fabs(pred[1] / want - 1) < 0.03);
    CHECK(pred[1] > 3 * e);
}

/* Emission at its geometric size, seen through texres render's anisotropic
 * lookup. Isotropic (two texels a pixel both ways) the lookup reads the
 * level the size keeps, and nothing is lost; with u stretched by 1.25 the
 * footprint is a little longer one way, the lookup takes N = 2 taps a level
 * finer (EXT_texture_filter_anisotropic's rule), and the original's finer
 * level shows where the cut texture has none. The mipmap profile predicts
 * that loss within [0.5, 2] of the render for band-limited detail (sines),
 * and over-predicts per-texel white noise, which the pixel's box averages
 * more than the profile's filter term (fitted on real textures) says:
 * within 4x. */
static void aniso_lookup_at_geometric_size(void)
{
    texres_synthesize_fn fns[2] = {sines_texture, noise_texture};
    for (int f = 0; f < 2; f++) {
        double pred[2], mse[2];
        const float u1[2] = {1, 1.25f};
        for (int i = 0; i < 2; i++) {
            texres_context *ctx = make_ctx();
            texres_scene *s = NULL;
            REQUIRE(texres_scene_create(ctx, &s) == TEXRES_OK);
            int t = add_tex(s, fns[f], NULL, 256);
            add_rect(s, -1, -1, 1, 1, 0, u1[i], add_mat(s, t, TEXRES_KIND_EMISSIVE));
            texres_estimate *est = NULL;
            texres_texture_result r = estimate_one(s, 128, emission_options(0), t, &est);
            CHECK_EQ_INT(r.geometric[0], 128);
            CHECK_EQ_INT(r.geometric[1], 128);
            REQUIRE(texres_estimate_predict(est, t, 128, 128, &pred[i]) == TEXRES_OK);
            texres_view v = square_view(128);
            texres_render_options ro = {.spp = 64, .seed = 3, .max_depth = 1};
            texres_image ref = {0}, cut = {0};
            REQUIRE(texres_render_run(s, &v, &ro, &ref, NULL) == TEXRES_OK);
            const int sizes[1][2] = {{128, 128}};
            ro.texture_sizes = sizes;
            ro.texture_size_count = 1;
            REQUIRE(texres_render_run(s, &v, &ro, &cut, NULL) == TEXRES_OK);
            texres_compare_result c;
            REQUIRE(texres_image_compare(ctx, &ref, &cut, 0, &c, NULL) == TEXRES_OK);
            mse[i] = c.mse;
            fprintf(stderr, "%s, u over [0, %.2f], 128^2: predicted %.3f, rendered %.3f\n", f ? "noise" : "sines",
                    u1[i], pred[i], mse[i]);
            texres_image_free(ctx, &ref);
            texres_image_free(ctx, &cut);
            texres_estimate_release(est);
            texres_scene_release(s);
            texres_context_release(ctx);
        }
        CHECK(mse[1] > 1);             /* the finer level shows */
        CHECK(mse[0] < 0.05 * mse[1]); /* isotropic: nothing read finer */
        CHECK(pred[0] < 0.05 * pred[1]);
        double ratio = mse[1] / pred[1];
        CHECK(ratio >= (f ? 0.25 : 0.5) && ratio <= 2);
    }
}

/* A budget is met with the least predicted error: two textures, one
 * detailed and one flat, and a budget of a quarter of their memory: the
 * flat one goes first, and the detailed one keeps what fits. The same
 * scene estimated twice with a cache folder gives the same curves, the
 * second time from the cache; a PNG file analysed from disk. */
static void budget_and_cache(void)
{
    texres_context *ctx = make_ctx();
    texres_scene *s = NULL;
    REQUIRE(texres_scene_create(ctx, &s) == TEXRES_OK);
    /* the detailed texture as a PNG file, so the cache has bytes to key */
    const int n = 256;
    uint8_t *px = malloc((size_t)n * n * 3);
    REQUIRE(px);
    float *f = malloc((size_t)n * n * 4 * sizeof *f);
    REQUIRE(f);
    noise_texture(NULL, n, n, 4, f);
    for (int i = 0; i < n * n; i++)
        for (int c = 0; c < 3; c++)
            px[i * 3 + c] = (uint8_t)lrintf(f[i * 4 + c] * 255);
    free(f);
    char path[512], cache[512];
    snprintf(path, sizeof path, "%s/noise.png", test_tmpdir());
    snprintf(cache, sizeof cache, "%s/cache", test_tmpdir());
    texres_image img = {.width = n, .height = n, .channels = 3, .pixels = px};
    REQUIRE(texres_image_save_png(ctx, path, &img) == TEXRES_OK);
    free(px);
    texres_texture_desc d = {.source = TEXRES_SOURCE_IMAGE, .name = "noise", .uri = path, .width = n, .height = n};
    int detailed = -1;
    REQUIRE(texres_scene_add_texture(s, &d, &detailed) == TEXRES_OK);
    int flat = add_tex(s, flat_texture, NULL, n);
    add_rect(s, -1, -1, 0, 1, 0, 1, add_mat(s, detailed, TEXRES_KIND_BASE_COLOR));
    add_rect(s, 0, -1, 1, 1, 0, 1, add_mat(s, flat, TEXRES_KIND_BASE_COLOR));
    texres_view v = square_view(2 * n);
    uint64_t full = 2ull * n * n * 4;
    texres_estimate_options o = {.size_mode = TEXRES_SIZE_BUDGET, .budget_bytes = full / 4, .prepass_scale = 1,
                                 .cache_dir = cache};
    texres_estimate *est = NULL;
    REQUIRE(texres_estimate_run(s, &v, 1, &o, &est) == TEXRES_OK);
    texres_estimate_stats st;
    texres_estimate_get_stats(est, &st);
    CHECK(st.bytes_chosen <= o.budget_bytes);
    CHECK_EQ_INT(st.cache_hits, 0);
    texres_texture_result rd, rf;
    texres_estimate_get(est, detailed, &rd);
    texres_estimate_get(est, flat, &rf);
    CHECK_EQ_INT(rf.chosen[0], 32);
    CHECK(rd.chosen[0] * rd.chosen[1] >= n * n / 4); /* what is left after the flat one goes */
    double e1;
    REQUIRE(texres_estimate_predict(est, detailed, n / 4, n / 4, &e1) == TEXRES_OK);
    texres_estimate_release(est);
    REQUIRE(texres_estimate_run(s, &v, 1, &o, &est) == TEXRES_OK);
    texres_estimate_get_stats(est, &st);
    CHECK_EQ_INT(st.cache_hits, 1); /* the PNG; the callback texture has no name to key */
    double e2;
    REQUIRE(texres_estimate_predict(est, detailed, n / 4, n / 4, &e2) == TEXRES_OK);
    CHECK(e1 == e2);
    texres_estimate_release(est);
    /* an impossible budget: every texture at its smallest, and it says so */
    o.budget_bytes = 1024;
    REQUIRE(texres_estimate_run(s, &v, 1, &o, &est) == TEXRES_OK);
    texres_estimate_get(est, detailed, &rd);
    CHECK_EQ_INT(rd.chosen[0], 32);
    texres_estimate_release(est);
    texres_scene_release(s);
    texres_context_release(ctx);
}

static double srgb_decode(double s)
{
    return s <= 0.04045 ? s / 12.92 : pow((s + 0.055) / 1.055, 2.4);
}

static double srgb_encode(double l)
{
    return l <= 0.0031308 ? 12.92 * l : 1.055 * pow(l, 1 / 2.4) - 0.055;
}

/* The analysis's bias of level 0 against the mean shift measured by
 * integrating a renderer's lookups directly: bilinear interpolation of the
 * 8-bit sRGB texels as stored, decoded after (as Blender Cycles reads byte
 * images), 16 x 16 points per texel cell, against the texels' own mean in
 * linear light, both turned into 8-bit sRGB. Within 10% on noise of three
 * contrasts and brightnesses; zero on a flat texture; and the channel means
 * are the texels' means. */
static void srgb_bias_matches_interpolation(void)
{
    texres_context *ctx = make_ctx();
    const int n = 64;
    const double lo[3] = {0.3, 0.05, 0.5}, amp[3] = {0.4, 0.15, 0.1};
    for (int flat = 0; flat < 2; flat++) {
        texres__pixels px = {.width = n, .height = n, .channels = 3, .bytes_per_channel = 1};
        REQUIRE(texres__pixels_alloc(ctx, &px, "t") == TEXRES_OK);
        uint8_t *p = px.data;
        uint32_t seed = 7;
        for (int i = 0; i < n * n; i++)
            for (int c = 0; c < 3; c++)
                p[i * 3 + c] = (uint8_t)lrint(255 * (lo[c] + (flat ? 0.5 : (lcg(&seed) & 255) / 255.0) * amp[c]));
        texres__content ca = {0};
        REQUIRE(texres__content_analyze(ctx, &px, TEXRES__RESIZE_COLOR, 1, 0, NULL, "t", &ca) == TEXRES_OK);
        for (int c = 0; c < 3; c++) {
            double mean = 0, lin = 0, interp = 0;
            for (int i = 0; i < n * n; i++) {
                mean += p[i * 3 + c] / 255.0;
                lin += srgb_decode(p[i * 3 + c] / 255.0);
            }
            mean /= n * n;
            lin /= n * n;
            for (int y = 0; y < n; y++)
                for (int x = 0; x < n; x++) {
                    double t00 = p[(y * n + x) * 3 + c], t10 = p[(y * n + (x + 1) % n) * 3 + c],
                           t01 = p[(((y + 1) % n) * n + x) * 3 + c], t11 = p[(((y + 1) % n) * n + (x + 1) % n) * 3 + c];
                    for (int j = 0; j < 16; j++)
                        for (int i = 0; i < 16; i++) {
                            double fx = (i + 0.5) / 16, fy = (j + 0.5) / 16;
                            double v = (t00 * (1 - fx) + t10 * fx) * (1 - fy) + (t01 * (1 - fx) + t11 * fx) * fy;
                            interp += srgb_decode(v / 255);
                        }
                }
            interp /= (double)n * n * 256;
            double measured = 255 * (srgb_encode(lin) - srgb_encode(interp)), predicted = 0;
            for (int tv = 0; tv < ca.tiles[1]; tv++)
                for (int tu = 0; tu < ca.tiles[0]; tu++)
                    predicted += ca.bias[texres__content_bias_index(&ca, 0, tu, tv) + (size_t)c];
            predicted /= ca.tiles[0] * ca.tiles[1];
            CHECK_NEAR(ca.mean[c], mean, 0.02); /* the coarsest level's: the linear mean, encoded */
            if (flat) {
                CHECK_NEAR(predicted, 0, 1e-6);
            } else {
                CHECK(measured > 0.05);
                CHECK_NEAR(predicted / measured, 1, 0.1);
            }
        }
        texres__content_free(ctx, &ca);
        texres__pixels_free(ctx, &px);
    }
    texres_context_release(ctx);
}

/* Where maps multiply (docs/estimate.md, "Maps that multiply"): a base
 * colour bright exactly where its metallic map is 1 (a gilded inlay) has a
 * diffuse colour A (1 - M) darker than its maps' means say, so serving
 * either map smaller brightens the diffuse colour. The analysis's shift of
 * the diffuse colour's mean (texres__content's product, 8-bit sRGB) must
 * match a direct computation from the bake's own resize within 10%: the
 * maps resized with texres__resize and read bilinearly on the original
 * base colour's grid, the covariance of the cut map with the product of
 * the others against the original's, through the encoding at the mean
 * diffuse colour (the base colour's third level is read against the
 * others' box pyramid: an approximation, within the same 10%). Cases: the
 * metallic map at the base colour's size; at half of it (its levels map
 * onto the base colour's one finer); with a transmission map too, whose
 * clear discs, tinted in the base colour, sit between the metal ones (the
 * diffuse colour A (1 - M) (1 - T), as a stained glass's lead and glass). */
static int inlay_bit(int x, int y, int size, double shift)
{
    /* discs of radius 10 texels of 64 on a grid of 32 (moved by shift),
     * sampled at the centres of the metallic map's texels */
    double s = 64.0 / size, px = (x / (int)s + 0.5) * s + shift, py = (y / (int)s + 0.5) * s + shift;
    double dx = fmod(px, 32) - 16, dy = fmod(py, 32) - 16;
    return dx * dx + dy * dy < 10 * 10;
}

static int inlay_size, inlay_glass; /* the metallic map's size; clear discs, tinted */
static int inlay_base(void *user, int w, int h, int channels, float *out)
{
    (void)user;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++)
            for (int c = 0; c < channels; c++)
                out[((size_t)y * w + x) * channels + c] =
                    c == 3                              ? 1.0f
                    : inlay_bit(x, y, inlay_size, 0)    ? 0.85f - 0.1f * c
                    : inlay_glass && inlay_bit(x, y, 64, 16) ? 0.3f + 0.2f * c
                                                        : 0.45f + 0.05f * c;
    return 0;
}

static int inlay_metal(void *user, int w, int h, int channels, float *out)
{
    (void)user;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++)
            for (int c = 0; c < channels; c++)
                out[((size_t)y * w + x) * channels + c] =
                    c == 2 ? (float)inlay_bit(x * (64 / w), y * (64 / h), inlay_size, 0) : c == 1 ? 0.5f : 1.0f;
    return 0;
}

static int inlay_clear(void *user, int w, int h, int channels, float *out)
{
    (void)user;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++)
            for (int c = 0; c < channels; c++)
                out[((size_t)y * w + x) * channels + c] = c == 0 ? (float)inlay_bit(x, y, 64, 16) : 1.0f;
    return 0;
}

/* Texel (x, y) of an n x n grid read from t (nt x nt, RGBA8, channel c)
 * bilinearly with repeat, as a renderer magnifies it; colour in linear
 * light. */
static double inlay_read(const uint8_t *t, int nt, int n, int x, int y, int c, int color)
{
    double fx = (x + 0.5) * nt / n - 0.5, fy = (y + 0.5) * nt / n - 0.5, v = 0;
    int x0 = (int)floor(fx), y0 = (int)floor(fy);
    for (int j = 0; j < 2; j++)
        for (int i = 0; i < 2; i++) {
            double w = (i ? fx - x0 : 1 - (fx - x0)) * (j ? fy - y0 : 1 - (fy - y0));
            double q = t[((((y0 + j) % nt + nt) % nt) * nt + ((x0 + i) % nt + nt) % nt) * 4 + c] / 255.0;
            v += w * (color ? srgb_decode(q) : q);
        }
    return v;
}

/* Over the original base colour's grid (64 squared), maps t[i] (n[i]
 * squared; base colour, metallic, transmission or NULL) read bilinearly:
 * the mean diffuse colour A (1 - M) (1 - T) of channel c (*pass) and the
 * covariance of side's value (A, 1 - M or 1 - T) with the others'
 * product. */
static double inlay_cov(uint8_t *const t[3], const int n[3], int side, int c, double *pass)
{
    const int g = 64, ch[3] = {c, 2, 0};
    double sv = 0, sr = 0, svr = 0;
    for (int y = 0; y < g; y++)
        for (int x = 0; x < g; x++) {
            double v[3];
            for (int i = 0; i < 3; i++)
                v[i] = !t[i] ? 1 : i ? 1 - inlay_read(t[i], n[i], g, x, y, ch[i], 0) : inlay_read(t[i], n[i], g, x, y, c, 1);
            double r = v[(side + 1) % 3] * v[(side + 2) % 3];
            sv += v[side];
            sr += r;
            svr += v[side] * r;
        }
    *pass = svr / (g * g);
    return svr / (g * g) - sv / (g * g) * (sr / (g * g));
}

static uint8_t *inlay_pixels(texres_context *ctx, const texres__texture *t, int size, texres__resize_kind kind)
{
    texres__pixels px = {0}, r = {0};
    texres__resize_options ro = {.kind = kind, .serial = 1};
    uint8_t *p = NULL;
    if (texres__texture_pixels(ctx, t, NULL, 0, &px) == TEXRES_OK &&
        texres__resize(ctx, &px, size, size, &ro, "t", &r) == TEXRES_OK)
        p = texres__pixels_to_rgba8(ctx, &r);
    texres__pixels_free(ctx, &px);
    texres__pixels_free(ctx, &r);
    return p;
}

static double product_shift(const texres__content *c, int level, int ch)
{
    double s = 0;
    for (int tv = 0; tv < c->tiles[1]; tv++)
        for (int tu = 0; tu < c->tiles[0]; tu++)
            s += c->product[texres__content_bias_index(c, level, tu, tv) + (size_t)ch] -
                 c->product[texres__content_bias_index(c, 0, tu, tv) + (size_t)ch];
    return s / (c->tiles[0] * c->tiles[1]);
}

static void product_shift_matches_resize(void)
{
    texres_context *ctx = make_ctx();
    for (int variant = 0; variant < 3; variant++) {
        inlay_size = variant == 1 ? 32 : 64;
        inlay_glass = variant == 2;
        int nt = variant == 2 ? 3 : 2;
        texres_scene *s = NULL;
        REQUIRE(texres_scene_create(ctx, &s) == TEXRES_OK);
        int tex[3] = {add_tex(s, inlay_base, NULL, 64), add_tex(s, inlay_metal, NULL, inlay_size), -1};
        texres_material_desc md = {.metallic = 1, .roughness = 1, .slot_count = nt};
        for (int c = 0; c < 4; c++)
            md.base_color[c] = 1;
        md.slots[0] = (texres_texture_slot){.texture = tex[0], .kind = TEXRES_KIND_BASE_COLOR};
        md.slots[1] = (texres_texture_slot){.texture = tex[1], .kind = TEXRES_KIND_METALLIC_ROUGHNESS};
        if (nt == 3) {
            tex[2] = add_tex(s, inlay_clear, NULL, 64);
            md.transmission = 1;
            md.slots[2] = (texres_texture_slot){.texture = tex[2], .kind = TEXRES_KIND_TRANSMISSION};
        }
        int mat = -1;
        REQUIRE(texres_scene_add_material(s, &md, &mat) == TEXRES_OK);
        /* room for the fourth texture added below */
        texres__curve_plan plans[4] = {{0}};
        texres__content content[4] = {{0}};
        uint64_t keys[4] = {0, 0, 0, 0};
        const float share[4] = {1, 1, 1, 1};
        const texres__resize_kind kinds[3] = {TEXRES__RESIZE_COLOR, TEXRES__RESIZE_DATA, TEXRES__RESIZE_DATA};
        uint8_t *orig[3] = {NULL, NULL, NULL};
        int size[3];
        for (int t = 0; t < nt; t++) {
            texres__pixels px = {0};
            plans[t].active = true;
            size[t] = plans[t].ref[0] = plans[t].ref[1] = t == 1 ? inlay_size : 64;
            texres__content_layout(plans[t].ref[0], plans[t].ref[1], plans[t].tiles, &plans[t].bands);
            REQUIRE(texres__texture_pixels(ctx, &s->textures[tex[t]], NULL, 0, &px) == TEXRES_OK);
            REQUIRE(texres__content_analyze(ctx, &px, kinds[t], 1, 0, NULL, "t", &content[t]) == TEXRES_OK);
            texres__pixels_free(ctx, &px);
            REQUIRE((orig[t] = inlay_pixels(ctx, &s->textures[tex[t]], size[t], kinds[t])));
        }
        texres_estimate est = {.ctx = ctx, .scene = s};
        const bool has[4] = {true, true, nt == 3, false};
        texres__products *ps = NULL;
        {
            /* measured with every map decoded there */
            texres__pixels none[3] = {{0}};
            REQUIRE(texres__products_plan(s, has, &ps) == TEXRES_OK);
            texres__products_measure(ps, 0, s, plans, NULL, keys, none);
            REQUIRE(texres__product_shifts(&est, plans, share, content, ps) == TEXRES_OK);
            texres__products_release(ctx, ps);
        }
        {
            /* measured from pixels the caller decoded (as the analysis
             * hands them over), the same shifts to the bit */
            size_t n = ((size_t)plans[0].bands + 1) * (size_t)plans[0].tiles[0] * (size_t)plans[0].tiles[1] * 4;
            float *apart = malloc(n * sizeof *apart);
            REQUIRE(apart);
            REQUIRE(content[0].product);
            memcpy(apart, content[0].product, n * sizeof *apart);
            texres__free(ctx, content[0].product);
            content[0].product = NULL;
            REQUIRE(texres__products_plan(s, has, &ps) == TEXRES_OK);
            REQUIRE(texres__products_count(ps) == 1);
            texres__pixels px[3] = {{0}};
            int maps[3];
            texres__products_maps(ps, 0, maps);
            for (int side = 0; side < 3; side++) {
                CHECK(maps[side] == (side < nt ? tex[side] : -1));
                if (maps[side] >= 0 && side != 1) /* the metallic map left to decode there */
                    REQUIRE(texres__texture_pixels(ctx, &s->textures[maps[side]], NULL, 0, &px[side]) == TEXRES_OK);
            }
            texres__products_measure(ps, 0, s, plans, NULL, keys, px);
            REQUIRE(texres__product_shifts(&est, plans, share, content, ps) == TEXRES_OK);
            REQUIRE(content[0].product);
            CHECK(memcmp(apart, content[0].product, n * sizeof *apart) == 0);
            texres__products_release(ctx, ps);
            /* and they are what it uses: measured from another base colour,
             * other shifts */
            int noise = add_tex(s, noise_texture, NULL, 64);
            texres__free(ctx, content[0].product);
            content[0].product = NULL;
            REQUIRE(texres__products_plan(s, has, &ps) == TEXRES_OK);
            REQUIRE(texres__texture_pixels(ctx, &s->textures[noise], NULL, 0, &px[0]) == TEXRES_OK);
            texres__products_measure(ps, 0, s, plans, NULL, keys, px);
            REQUIRE(texres__product_shifts(&est, plans, share, content, ps) == TEXRES_OK);
            REQUIRE(content[0].product);
            CHECK(memcmp(apart, content[0].product, n * sizeof *apart) != 0);
            texres__products_release(ctx, ps);
            /* and a product planned but not measured leaves no shift */
            texres__free(ctx, content[0].product);
            content[0].product = NULL;
            REQUIRE(texres__products_plan(s, has, &ps) == TEXRES_OK);
            REQUIRE(texres__product_shifts(&est, plans, share, content, ps) == TEXRES_OK);
            CHECK(content[0].product == NULL);
            texres__products_release(ctx, ps);
            REQUIRE((content[0].product = texres__alloc(ctx, n * sizeof *apart)));
            memcpy(content[0].product, apart, n * sizeof *apart); /* for the checks below */
            free(apart);
        }
        /* the base colour cut 1, 2 and 3 levels (from 3 on, the others are
         * read from the grid's box pyramid), the metallic and the
         * transmission map 1 */
        const int cut_tex[5] = {0, 0, 0, 1, 2}, cut_level[5] = {1, 2, 3, 1, 1};
        for (int k = 0; k < 5; k++) {
            int t = cut_tex[k], n = size[t] >> cut_level[k];
            if (t >= nt)
                continue;
            REQUIRE(content[t].product);
            uint8_t *maps[3] = {orig[0], orig[1], orig[2]}, *cut = inlay_pixels(ctx, &s->textures[tex[t]], n, kinds[t]);
            int sizes[3] = {size[0], size[1], size[2]};
            REQUIRE(cut);
            maps[t] = cut;
            sizes[t] = n;
            double largest = 0;
            for (int c = 0; c < 3; c++) {
                /* the diffuse colour moves with each map's own mean (its
                 * bands' and bias's part of the error) and with the
                 * covariance the cut hides, the part modelled here */
                double pass, cut_pass, hidden = inlay_cov(maps, sizes, t, c, &cut_pass) - inlay_cov(orig, size, t, c, &pass),
                       measured = 255 * (srgb_encode(pass + hidden) - srgb_encode(pass)),
                       predicted = product_shift(&content[t], cut_level[k], c);
                CHECK(fabs(predicted - measured) <= 0.1 * fabs(measured) + 0.02);
                largest = fmax(largest, fabs(measured));
            }
            CHECK(largest > 1); /* a shift of levels, not noise */
            texres__free(ctx, cut);
        }
        for (int t = 0; t < nt; t++) {
            texres__free(ctx, orig[t]);
            texres__content_free(ctx, &content[t]);
        }
        texres_scene_release(s);
    }
    texres_context_release(ctx);
}

/* The channel weights follow the materials' other maps (docs/estimate.md,
 * "Sensitivities", "The diffuse-colour pass"): a normal map weighs 0.25 x
 * 0.32 / roughness within [0.2, 2], roughness the factor times the
 * metallic-roughness map's mean G; a metallic channel at least a quarter of
 * 0.434 b^0.833, b the base colour factor times its map's mean in linear
 * light, else its opaque default 0.003 / 2 (under a sky), and the map's
 * channels five times that in a scene with delta lights (its roughness also
 * on a transmissive material, by transmission squared); a masked alpha 0.05
 * where the renderer thresholds it (mipmap), 0.3 where it is coverage
 * (point). */
static void weights_follow_materials(void)
{
    texres_context *ctx = make_ctx();
    const float rough_mean[3] = {0.1f, 0.5f, 1.0f}, normal_gain[3] = {2.0f, 0.64f, 0.32f};
    const float base_factor[2] = {1.0f, 0.01f};
    for (int r = 0; r < 3; r++)
        for (int b = 0; b < 2; b++) {
            texres_scene *s = NULL;
            REQUIRE(texres_scene_create(ctx, &s) == TEXRES_OK);
            int tn = add_tex(s, flat_texture, NULL, 64), tmr = add_tex(s, flat_texture, NULL, 32),
                tbc = add_tex(s, flat_texture, NULL, 16);
            REQUIRE(tn != tmr && tmr != tbc && tn != tbc);
            texres_material_desc m = {.metallic = 1, .roughness = 1, .slot_count = 3};
            for (int c = 0; c < 4; c++)
                m.base_color[c] = c < 3 ? base_factor[b] : 1;
            m.slots[0] = (texres_texture_slot){.texture = tn, .kind = TEXRES_KIND_NORMAL};
            m.slots[1] = (texres_texture_slot){.texture = tmr, .kind = TEXRES_KIND_METALLIC_ROUGHNESS};
            m.slots[2] = (texres_texture_slot){.texture = tbc, .kind = TEXRES_KIND_BASE_COLOR};
            int mat = -1;
            REQUIRE(texres_scene_add_material(s, &m, &mat) == TEXRES_OK);
            float dummy = 0;
            texres__content content[3] = {{.d = &dummy}, {.d = &dummy}, {.d = &dummy}};
            content[tmr].mean[1] = rough_mean[r];
            for (int c = 0; c < 3; c++)
                content[tbc].mean[c] = 0.5f; /* sRGB 0.5: 0.214 in linear light */
            texres_estimate_options o = {0};
            float wn[4], wmr[4];
            texres__channel_weights(s, content, tn, &o, wn);
            texres__channel_weights(s, content, tmr, &o, wmr);
            for (int c = 0; c < 3; c++)
                CHECK_REL(wn[c], 0.25 * normal_gain[r] / 3, 1e-5);
            CHECK_NEAR(wn[3], 0, 0);
            double lin = 0.2140411, pass = 0.25 * 0.434 * pow(lin * base_factor[b], 0.833);
            CHECK_REL(wmr[2], fmax(pass, 0.0015), 1e-4);
            CHECK_REL(wmr[1], 0.0015, 1e-5);
            /* with the full render's error alone the metallic channel weighs its kind's share */
            o.no_albedo_pass = 1;
            texres__channel_weights(s, content, tmr, &o, wmr);
            CHECK_REL(wmr[2], 0.0015, 1e-5);
            /* a delta light: the map's own share five times, the normal map's unchanged */
            texres_light_desc L = {.type = TEXRES_LIGHT_DIRECTIONAL, .intensity = 3};
            REQUIRE(texres_scene_add_light(s, &L, NULL) == TEXRES_OK);
            texres__channel_weights(s, content, tmr, &o, wmr);
            CHECK_REL(wmr[1], 0.0075, 1e-5);
            CHECK_REL(wmr[2], 0.0075, 1e-5);
            texres__channel_weights(s, content, tn, &o, wn);
            CHECK_REL(wn[0], 0.25 * normal_gain[r] / 3, 1e-5);
            o.no_albedo_pass = 0;
            /* the caller's sensitivity scales the whole kind */
            o.sensitivity_set = 1u << TEXRES_KIND_NORMAL;
            o.sensitivity[TEXRES_KIND_NORMAL] = 1;
            texres__channel_weights(s, content, tn, &o, wn);
            CHECK_REL(wn[0], normal_gain[r] / 3, 1e-5);
            texres_scene_release(s);
        }
    /* a masked base colour's alpha: thresholded under mipmap (0.05), a
     * stochastic coverage, as a blend, under point (0.3) */
    texres_scene *s = NULL;
    REQUIRE(texres_scene_create(ctx, &s) == TEXRES_OK);
    int tbc = add_tex(s, flat_texture, NULL, 64);
    texres_material_desc m = {.alpha_mode = TEXRES_ALPHA_MASK, .metallic = 0, .roughness = 1, .slot_count = 1};
    m.slots[0] = (texres_texture_slot){.texture = tbc, .kind = TEXRES_KIND_BASE_COLOR};
    int mat = -1;
    REQUIRE(texres_scene_add_material(s, &m, &mat) == TEXRES_OK);
    const texres_renderer_profile profiles[2] = {TEXRES_RENDERER_MIPMAP, TEXRES_RENDERER_POINT};
    const double alpha_weight[2] = {0.05, 0.3};
    for (int i = 0; i < 2; i++) {
        texres_estimate_options o = {.renderer = profiles[i]};
        float w[4];
        texres__channel_weights(s, NULL, tbc, &o, w);
        CHECK_REL(w[3], alpha_weight[i], 1e-5);
        CHECK_REL(w[0], 0.2 / 3, 1e-5);
    }
    texres_scene_release(s);
    /* a transmissive material's roughness blurs what is behind it, lit or
     * not: 7.5 times the opaque share, by transmission squared; the
     * transmission is the factor times its map's mean (i = 2: a map of mean
     * 0.5 under a factor of 1 weighs as a factor of 0.5 without one) */
    const float transmission[3] = {1.0f, 0.5f, 0.5f};
    for (int i = 0; i < 3; i++) {
        REQUIRE(texres_scene_create(ctx, &s) == TEXRES_OK);
        int tmr = add_tex(s, flat_texture, NULL, 32), tt = add_tex(s, flat_texture, NULL, 16);
        texres_material_desc g = {.roughness = 1, .transmission = i == 2 ? 1 : transmission[i],
                                  .slot_count = i == 2 ? 2 : 1};
        g.slots[0] = (texres_texture_slot){.texture = tmr, .kind = TEXRES_KIND_METALLIC_ROUGHNESS};
        g.slots[1] = (texres_texture_slot){.texture = tt, .kind = TEXRES_KIND_TRANSMISSION};
        REQUIRE(texres_scene_add_material(s, &g, &mat) == TEXRES_OK);
        float dummy = 0;
        texres__content content[2] = {{.d = &dummy}, {.d = &dummy}};
        content[tmr].mean[1] = 1;
        content[tt].mean[0] = 0.5f;
        texres_estimate_options o = {.no_albedo_pass = 1};
        float w[4];
        texres__channel_weights(s, content, tmr, &o, w);
        CHECK_REL(w[1], 0.0015 * fmax(1, 7.5 * transmission[i] * transmission[i]), 1e-5);
        CHECK_NEAR(w[2], 0, 0); /* metallic factor 0 */
        texres_scene_release(s);
    }
    texres_context_release(ctx);
}

/* A normal map's scale multiplies the tilt its error makes, so its weight
 * goes as the scale squared (a steeper map's at most 4 times, its tilt
 * saturating); an occlusion map's strength squared; a zeroed strength
 * reads as glTF's 1. The map's largest over the materials using it. */
static void strengths_scale_weights(void)
{
    texres_context *ctx = make_ctx();
    const float strength[5] = {0, 1, 0.5f, -0.5f, 3}, gain[5] = {1, 1, 0.25f, 0.25f, 4};
    float ref[4] = {0}, ref_occ[4] = {0};
    for (int i = 0; i < 5; i++) {
        texres_scene *s = NULL;
        REQUIRE(texres_scene_create(ctx, &s) == TEXRES_OK);
        int tn = add_tex(s, flat_texture, NULL, 64), to = add_tex(s, flat_texture, NULL, 32);
        texres_material_desc m = {.metallic = 1, .roughness = 0.32f, .slot_count = 2};
        m.slots[0] = (texres_texture_slot){.texture = tn, .kind = TEXRES_KIND_NORMAL, .strength = strength[i]};
        m.slots[1] = (texres_texture_slot){
            .texture = to, .kind = TEXRES_KIND_OCCLUSION, .strength = fminf(fabsf(strength[i]), 1)};
        REQUIRE(texres_scene_add_material(s, &m, NULL) == TEXRES_OK);
        texres_estimate_options o = {.sensitivity_set = 1u << TEXRES_KIND_OCCLUSION};
        o.sensitivity[TEXRES_KIND_OCCLUSION] = 0.1f;
        float wn[4], wo[4];
        texres__channel_weights(s, NULL, tn, &o, wn);
        texres__channel_weights(s, NULL, to, &o, wo);
        if (i == 0)
            memcpy(ref, wn, sizeof ref), memcpy(ref_occ, wo, sizeof ref_occ);
        CHECK(ref[0] > 0 && ref_occ[0] > 0);
        for (int c = 0; c < 3; c++)
            CHECK_REL(wn[c], gain[i] * ref[c], 1e-6);
        float so = fminf(fabsf(strength[i]), 1), go = i == 0 ? 1 : so * so;
        CHECK_REL(wo[0], go * ref_occ[0], 1e-6);
        if (i == 2) { /* the same map at scale 1 in a second material: the larger weight */
            texres_material_desc m2 = m;
            m2.slots[0].strength = 1;
            REQUIRE(texres_scene_add_material(s, &m2, NULL) == TEXRES_OK);
            texres__channel_weights(s, NULL, tn, &o, wn);
            CHECK_REL(wn[0], ref[0], 1e-6);
        }
        texres_scene_release(s);
    }
    texres_context_release(ctx);
}

/* A white metal of roughness `rough` and transmission `transmission` whose
 * one map, a noisy 256-squared texture of `kind`, is *out_tex; its material
 * id in *out_mat. */
static texres_scene *one_map_metal(texres_context *ctx, texres_kind kind, float rough, float transmission, int *out_tex,
                                   int *out_mat)
{
    texres_scene *s = NULL;
    if (texres_scene_create(ctx, &s) != TEXRES_OK)
        abort();
    *out_tex = add_tex(s, noise_texture, NULL, 256);
    texres_material_desc m = {.metallic = 1, .roughness = rough, .transmission = transmission, .slot_count = 1};
    for (int c = 0; c < 4; c++)
        m.base_color[c] = 1;
    m.slots[0] = (texres_texture_slot){.texture = *out_tex, .kind = kind};
    if (texres_scene_add_material(s, &m, out_mat) != TEXRES_OK)
        abort();
    return s;
}

/* A normal map's detail finer than the pixel still moves a glossy opaque
 * surface's highlight under the point profile (error.c, the lobe share):
 * 0.43 at mean roughness 0.37 and below, falling with roughness^4, none on
 * glass, none under mipmap. Seen at 4 texels a pixel, halving a noisy
 * 256-squared normal map costs a glossy metal several times what it costs
 * the same map on clear glass (the same channel weights: transmission does
 * not change them), and exactly as much under mipmap. */
static void normal_lobe(void)
{
    texres_context *ctx = make_ctx();
    const float rough[4] = {0.1f, 0.37f, 0.74f, 0.37f}, transmission[4] = {0, 0, 0, 1};
    const double share[4] = {0.43, 0.43, 0.43 / 16, 0};
    double half[2][2]; /* [opaque, glass][mipmap, point] */
    for (int i = 0; i < 4; i++) {
        int tn = -1, mat = -1;
        texres_scene *s = one_map_metal(ctx, TEXRES_KIND_NORMAL, rough[i], transmission[i], &tn, &mat);
        float ls, rl;
        texres__lobe_share(s, NULL, tn, TEXRES_RENDERER_POINT, &ls, &rl);
        CHECK_NEAR(ls, share[i], 1e-4 * share[i]);
        CHECK(rl == 0);
        texres__lobe_share(s, NULL, tn, TEXRES_RENDERER_MIPMAP, &ls, &rl);
        CHECK(ls == 0 && rl == 0);
        if (i == 1 || i == 3) {
            add_rect(s, -1, -1, 1, 1, 0, 1, mat);
            for (int p = 0; p < 2; p++) {
                texres_estimate_options o = {.renderer = p ? TEXRES_RENDERER_POINT : TEXRES_RENDERER_MIPMAP};
                texres_estimate *est = NULL;
                texres_texture_result r = estimate_one(s, 64, o, tn, &est);
                CHECK(r.analyzed);
                REQUIRE(texres_estimate_predict(est, tn, 128, 128, &half[i == 3][p]) == TEXRES_OK);
                texres_estimate_release(est);
            }
        }
        texres_scene_release(s);
    }
    CHECK(half[1][1] > 0);
    CHECK(half[0][1] > 4 * half[1][1]);
    CHECK_REL(half[0][0], half[1][0], 1e-6);
    texres_context_release(ctx);
}

/* Under delta lights a metallic-roughness map's roughness detail finer than
 * the pixel moves the highlight's mean (error.c, ROUGHNESS_LOBE_SHARE):
 * its share falls with roughness^4 as the normal's does, none on glass,
 * none without a light or under mipmap. A light multiplies what halving a
 * noisy 256-squared map costs (the bands' and DC terms: the 8-bit
 * rounding's excess is not linear in them) by exactly MR_LIGHT_GAIN (5)
 * under mipmap (seen at a texel a pixel), and by more than twice that
 * under point at 4 texels a pixel, where the bands fade and the lobe
 * counts the detail however fine it is. */
static void roughness_lobe(void)
{
    texres_context *ctx = make_ctx();
    const float rough[3] = {0.2f, 0.74f, 0.2f}, transmission[3] = {0, 0, 1};
    const double g[3] = {1, 1.0 / 16, 0};
    double first = -1;
    for (int i = 0; i < 3; i++) {
        int tmr = -1, mat = -1;
        texres_scene *s = one_map_metal(ctx, TEXRES_KIND_METALLIC_ROUGHNESS, rough[i], transmission[i], &tmr, &mat);
        add_rect(s, -1, -1, 1, 1, 0, 1, mat);
        float ls, rl;
        double half[2][2]; /* [unlit, lit][mipmap, point] */
        for (int lit = 0; lit < 2; lit++) {
            if (lit) {
                texres_light_desc L = {.type = TEXRES_LIGHT_DIRECTIONAL, .intensity = 3};
                REQUIRE(texres_scene_add_light(s, &L, NULL) == TEXRES_OK);
            }
            texres__lobe_share(s, NULL, tmr, TEXRES_RENDERER_POINT, &ls, &rl);
            CHECK(ls == 0);
            if (!lit)
                CHECK(rl == 0);
            else if (i == 0) {
                CHECK(rl > 1);
                first = rl;
            } else
                CHECK_REL(rl, first * g[i], 1e-4);
            texres__lobe_share(s, NULL, tmr, TEXRES_RENDERER_MIPMAP, &ls, &rl);
            CHECK(ls == 0 && rl == 0);
            for (int p = 0; i == 0 && p < 2; p++) {
                texres_estimate_options o = {.renderer = p ? TEXRES_RENDERER_POINT : TEXRES_RENDERER_MIPMAP,
                                             .no_albedo_pass = 1};
                texres_estimate *est = NULL;
                texres_texture_result r = estimate_one(s, p ? 64 : 256, o, tmr, &est);
                CHECK(r.analyzed);
                /* the curve's level 1 (128 squared) less the 8-bit rounding's
                 * excess, which is not linear in the weight */
                const texres__curve *c = &est->curves[tmr];
                REQUIRE(c->valid && c->bands >= 1);
                half[lit][p] = c->e[0][1] + c->e[1][1] + c->dc[1];
                double whole = 0;
                REQUIRE(texres_estimate_predict(est, tmr, 128, 128, &whole) == TEXRES_OK);
                CHECK_REL(whole, half[lit][p] + c->round[1], 1e-9);
                texres_estimate_release(est);
            }
        }
        if (i == 0) {
            CHECK(half[0][0] > 0 && half[0][1] > 0);
            CHECK_REL(half[1][0], 5 * half[0][0], 1e-4);
            CHECK(half[1][1] > 10 * half[0][1]);
        }
        texres_scene_release(s);
    }
    texres_context_release(ctx);
}

/* A metallic-roughness map cut below what the view needs weighs its bands
 * 2.2 times more per level past the first below the need, for at most 4
 * levels (a normal map's, 2), under the mipmap profile only (error.c,
 * MR_DEPTH_GAIN). The same
 * grey noise as an occlusion map (given a weight; no gain) and as a
 * metallic-roughness map, seen at 4 texels a pixel (need 64 of 256): band
 * by band, the second's error over the first's is the gain's power of the
 * band's depth below the need, and constant under point. */
static void mr_depth_gain(void)
{
    texres_context *ctx = make_ctx();
    for (int p = 0; p < 2; p++) {
        texres_estimate_options o = {.renderer = p ? TEXRES_RENDERER_POINT : TEXRES_RENDERER_MIPMAP,
                                     .no_albedo_pass = 1,
                                     .sensitivity_set = 1u << TEXRES_KIND_OCCLUSION};
        o.sensitivity[TEXRES_KIND_OCCLUSION] = 0.01f; /* weightless by default */
        double inc[2][TEXRES__CONTENT_MAX_BANDS];     /* [occlusion, metallic-roughness][band] */
        float need[2] = {0, 0};
        int bands = 0;
        for (int i = 0; i < 2; i++) {
            int t = -1, mat = -1;
            texres_scene *s = one_map_metal(ctx, i ? TEXRES_KIND_METALLIC_ROUGHNESS : TEXRES_KIND_OCCLUSION, 0.5f, 0,
                                            &t, &mat);
            add_rect(s, -1, -1, 1, 1, 0, 1, mat);
            texres_estimate *est = NULL;
            texres_texture_result r = estimate_one(s, 64, o, t, &est);
            CHECK(r.analyzed);
            float gain, levels, ngain, nlevels, nneed[2];
            texres__depth_gain(r.kinds, o.renderer, &est->plans[t], r.density, &gain, need, &levels);
            CHECK(gain == (i && !p ? 2.2f : 1.0f));
            CHECK(levels == (i && !p ? 4.0f : 0.0f));
            /* a normal map's gain stops after two levels */
            texres__depth_gain(1u << TEXRES_KIND_NORMAL, o.renderer, &est->plans[t], r.density, &ngain, nneed,
                               &nlevels);
            CHECK(ngain == (!p ? 2.2f : 1.0f));
            CHECK(nlevels == (!p ? 2.0f : 0.0f));
            if (i)
                CHECK(nneed[0] == need[0]);
            if (i && !p)
                for (int a = 0; a < 2; a++) /* 64 texels of 256 a pixel, give or take the default bias */
                    CHECK(need[a] > 1 && need[a] < 3);
            const texres__curve *c = &est->curves[t];
            REQUIRE(c->valid && c->bands >= 6);
            bands = c->bands;
            for (int k = 0; k < bands; k++)
                inc[i][k] = c->e[0][k + 1] - c->e[0][k];
            texres_estimate_release(est);
            texres_scene_release(s);
        }
        /* against the first band that costs anything (finer ones vanish under mipmap) */
        int k0 = 0, n = 0;
        while (k0 < bands && !(inc[0][k0] > 0))
            k0++;
        for (int k = k0; k < bands; k++, n++) {
            double x = p ? 0 : fmin(fmax(k - need[0], 0), 4) - fmin(fmax(k0 - need[0], 0), 4);
            CHECK_REL(inc[1][k] / inc[0][k], inc[1][k0] / inc[0][k0] * pow(2.2, x), 1e-4);
        }
        CHECK(n >= 5);
    }
    texres_context_release(ctx);
}

/* The analysis runs in units side by side (estimate.c: each map alone,
 * the last of a product's maps measuring the product, a map of two
 * products kept for the first): the same sizes and predictions whatever
 * the thread count, and the products are in them (without the
 * diffuse-colour pass's share, the base colour predicts less). */
static void products_across_threads(void)
{
    double pred[4][4];
    int chosen[4][4];
    for (int k = 0; k < 4; k++) {
        texres_context_options co = {.threads = k < 3 ? k + 1 : 2};
        texres_context *ctx = NULL;
        REQUIRE(texres_context_create(&co, &ctx) == TEXRES_OK);
        texres_scene *s = NULL;
        REQUIRE(texres_scene_create(ctx, &s) == TEXRES_OK);
        inlay_size = 64;
        inlay_glass = 0;
        int tex[4] = {add_tex(s, inlay_base, NULL, 64), add_tex(s, inlay_metal, NULL, 64),
                      add_tex(s, inlay_metal, NULL, 32), add_tex(s, noise_texture, NULL, 128)};
        /* the base colour in two products, with each metallic map; a normal map alone */
        for (int m = 0; m < 2; m++) {
            texres_material_desc md = {.metallic = 1, .roughness = 1, .slot_count = 3};
            for (int c = 0; c < 4; c++)
                md.base_color[c] = 1;
            md.slots[0] = (texres_texture_slot){.texture = tex[0], .kind = TEXRES_KIND_BASE_COLOR};
            md.slots[1] = (texres_texture_slot){.texture = tex[1 + m], .kind = TEXRES_KIND_METALLIC_ROUGHNESS};
            md.slots[2] = (texres_texture_slot){.texture = tex[3], .kind = TEXRES_KIND_NORMAL};
            int mat = -1;
            REQUIRE(texres_scene_add_material(s, &md, &mat) == TEXRES_OK);
            add_rect(s, m ? 0.0f : -1.0f, -1, m ? 1.0f : 0.0f, 1, 0, 1, mat);
        }
        texres_estimate_options o = {.target_mse = 0.05f, .no_albedo_pass = k == 3};
        texres_estimate *est = NULL;
        estimate_one(s, 256, o, tex[0], &est);
        for (int t = 0; t < 4; t++) {
            texres_texture_result r;
            REQUIRE(texres_estimate_get(est, tex[t], &r) == TEXRES_OK);
            CHECK(r.analyzed);
            REQUIRE(texres_estimate_predict(est, tex[t], 16, 16, &pred[k][t]) == TEXRES_OK);
            chosen[k][t] = r.chosen[0];
        }
        texres_estimate_release(est);
        texres_scene_release(s);
        texres_context_release(ctx);
    }
    for (int k = 1; k < 3; k++)
        for (int t = 0; t < 4; t++) {
            CHECK(pred[k][t] == pred[0][t]);
            CHECK_EQ_INT(chosen[k][t], chosen[0][t]);
        }
    CHECK(pred[0][0] > pred[3][0] * 1.01);
}

/* Delta lights (error.c, texres__light_sensitivity): a normal map's extra
 * sensitivity at a point is weight x 1.5 x (255 srgb'(L) g)^2 / 127.5^2
 * (weight: LIGHT_GAIN), L the GGX highlight E F
 * D / (4 n.wo) of a white metal (no diffuse, no ambient) and g its slope
 * against the half-vector's angle, at most L / 0.07 (LIGHT_TILT: a tilt
 * wider than the lobe moves it no further than its height); checked here
 * against a numeric derivative of D, at tilts across the lobe, on both
 * sides of the cap. */
static double ggx_d(double a2, double c)
{
    double k = c * c * (a2 - 1) + 1;
    return a2 / (M_PI * k * k);
}

static void light_slope_matches_difference(void)
{
    texres_context *ctx = make_ctx();
    texres_scene *s = NULL;
    REQUIRE(texres_scene_create(ctx, &s) == TEXRES_OK);
    texres_light_desc L = {
        .type = TEXRES_LIGHT_DIRECTIONAL, .color = {1, 1, 1}, .intensity = 0.02f, .direction = {0, 0, -1}};
    REQUIRE(texres_scene_add_light(s, &L, NULL) == TEXRES_OK);
    texres__light_surface lm = {.alpha = 0.05f, .f0 = 1, .diffuse = 0};
    const float p[3] = {0, 0, 0}, wo[3] = {0, 0, 1};
    int capped = 0;
    for (int i = 1; i <= 6; i++) {
        /* the normal tilted by theta about y: the half-vector (wi = wo = z)
         * is theta off the normal */
        double th = 0.005 * i, a2 = (double)lm.alpha * lm.alpha, e = 1e-6;
        float n[3] = {(float)sin(th), 0, (float)cos(th)};
        double cv = cos(th), scale = 0.02 / (4 * cv); /* E F / (4 n.wo), F = 1 */
        double level = scale * ggx_d(a2, cos(th));
        double slope = scale * (ggx_d(a2, cos(th - e)) - ggx_d(a2, cos(th + e))) / (2 * e);
        double srgb = level <= 0.0031308 ? 12.92 : 1.055 / 2.4 * pow(level, 1 / 2.4 - 1);
        double g = fmin(slope, level / 0.07);
        double want = 1.5 * pow(255 * srgb * g, 2) / (127.5 * 127.5);
        capped += slope > level / 0.07;
        REQUIRE(level < 1);
        CHECK_REL(texres__light_sensitivity(s, &lm, 1, p, n, wo), want, 5e-3); /* n in float */
    }
    CHECK(capped > 0 && capped < 6);
    /* lit from behind: nothing */
    float n[3] = {0, 0, -1};
    CHECK(texres__light_sensitivity(s, &lm, 1, p, n, wo) == 0);
    texres_scene_release(s);
    texres_context_release(ctx);
}

/* A glossy metal rect with a normal map (*tn, 256 squared) and a base
 * colour (*tb, 128 squared), seen head-on; light 0: unlit, 1: lit from the
 * camera by a sun whose highlight the view holds (below the clamp), 2: lit
 * from behind the surface. */
static texres_scene *lit_metal_scene(texres_context *ctx, int light, int *tn, int *tb)
{
    texres_scene *s = NULL;
    if (texres_scene_create(ctx, &s) != TEXRES_OK)
        abort();
    *tn = add_tex(s, noise_texture, NULL, 256);
    *tb = add_tex(s, noise_texture, NULL, 128);
    texres_material_desc m = {.metallic = 1, .roughness = 0.37f, .slot_count = 2};
    for (int c = 0; c < 4; c++)
        m.base_color[c] = 1;
    m.slots[0] = (texres_texture_slot){.texture = *tn, .kind = TEXRES_KIND_NORMAL};
    m.slots[1] = (texres_texture_slot){.texture = *tb, .kind = TEXRES_KIND_BASE_COLOR};
    int mat = -1;
    if (texres_scene_add_material(s, &m, &mat) != TEXRES_OK)
        abort();
    add_rect(s, -1, -1, 1, 1, 0, 1, mat);
    texres_light_desc L = {.type = TEXRES_LIGHT_DIRECTIONAL,
                           .color = {1, 1, 1},
                           .intensity = 0.2f,
                           .direction = {0, 0, light == 1 ? -1.0f : 1.0f}};
    if (light > 0 && texres_scene_add_light(s, &L, NULL) != TEXRES_OK)
        abort();
    return s;
}

/* lit_metal_scene's normal map at half size costs more than twice what it
 * costs unlit (3.7); lit from behind the surface, exactly what it costs
 * unlit; its base colour costs the same in all three. */
static void light_weighs_normals(void)
{
    texres_context *ctx = make_ctx();
    double cost[3][2]; /* [unlit, lit, lit from behind][normal, base colour] */
    for (int i = 0; i < 3; i++) {
        int tn, tb;
        texres_scene *s = lit_metal_scene(ctx, i, &tn, &tb);
        texres_estimate_options o = {.renderer = TEXRES_RENDERER_MIPMAP};
        texres_estimate *est = NULL;
        texres_texture_result r = estimate_one(s, 256, o, tn, &est);
        CHECK(r.analyzed);
        REQUIRE(texres_estimate_predict(est, tn, 128, 128, &cost[i][0]) == TEXRES_OK);
        REQUIRE(texres_estimate_predict(est, tb, 64, 64, &cost[i][1]) == TEXRES_OK);
        texres_estimate_release(est);
        texres_scene_release(s);
    }
    CHECK(cost[0][0] > 0);
    CHECK(cost[1][0] > 2 * cost[0][0]); /* 3.7 */
    CHECK(cost[2][0] == cost[0][0]);
    CHECK(cost[1][1] == cost[0][1] && cost[2][1] == cost[0][1]);
    texres_context_release(ctx);
}

/* The blind cap's report predicts by the same model as the error modes,
 * the light term included: under the sun, the normal map capped at 128
 * predicts what the target mode predicts for it at 128. */
static void cap_predicts_as_target(void)
{
    texres_context *ctx = make_ctx();
    int tn, tb;
    texres_scene *s = lit_metal_scene(ctx, 1, &tn, &tb);
    texres_estimate *est = NULL;
    estimate_one(s, 256, (texres_estimate_options){.renderer = TEXRES_RENDERER_MIPMAP}, tn, &est);
    double want = 0, unlit = 0;
    REQUIRE(texres_estimate_predict(est, tn, 128, 128, &want) == TEXRES_OK);
    texres_estimate_release(est);
    texres_texture_result r = estimate_one(
        s, 256, (texres_estimate_options){.renderer = TEXRES_RENDERER_MIPMAP, .size_mode = TEXRES_SIZE_CAP, .cap = 128},
        tn, NULL);
    CHECK_EQ_INT(r.chosen[0], 128);
    CHECK_REL(r.predicted_mse, want, 1e-9);
    texres_scene_release(s);
    s = lit_metal_scene(ctx, 0, &tn, &tb);
    estimate_one(s, 256, (texres_estimate_options){.renderer = TEXRES_RENDERER_MIPMAP}, tn, &est);
    REQUIRE(texres_estimate_predict(est, tn, 128, 128, &unlit) == TEXRES_OK);
    CHECK(want > 2 * unlit); /* the light term is in it */
    texres_estimate_release(est);
    texres_scene_release(s);
    texres_context_release(ctx);
}

TEST_MAIN(TEST_CASE(flat_drops_to_min), TEST_CASE(island_decides), TEST_CASE(uv_cover_weighs_reached_texels),
          TEST_CASE(checker_keeps_resolving_level), TEST_CASE(halving_matches_render),
          TEST_CASE(rounding_excess_predicted), TEST_CASE(aniso_lookup_at_geometric_size), TEST_CASE(budget_and_cache),
          TEST_CASE(srgb_bias_matches_interpolation), TEST_CASE(weights_follow_materials),
          TEST_CASE(product_shift_matches_resize), TEST_CASE(normal_lobe), TEST_CASE(strengths_scale_weights),
          TEST_CASE(roughness_lobe), TEST_CASE(light_slope_matches_difference), TEST_CASE(light_weighs_normals),
          TEST_CASE(cap_predicts_as_target), TEST_CASE(weightless_skips_analysis), TEST_CASE(mr_depth_gain),
          TEST_CASE(products_across_threads))
