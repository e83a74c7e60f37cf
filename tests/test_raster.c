/* The raster pre-pass against the ray tracer and against closed forms:
 * the same samples pixel by pixel, UV sets over several passes, alpha-MASK
 * cut-outs, the mirror heuristics, and the one-line failure where no EGL
 * display can be had. Every case but the last is skipped (exit 77) where
 * there is no EGL display; camera and quads as in tests/fixture.h. */
#include "fixture.h"

#include "prepass/prepass.h"

#include <sys/wait.h>

static void skip_without_display(texres_result r, texres_context *ctx)
{
    if (r == TEXRES_ERROR_BACKEND && strstr(texres_context_error(ctx), "no EGL display")) {
        fprintf(stderr, "SKIP: %s\n", texres_context_error(ctx));
        exit(TEST_SKIPPED);
    }
}

static bool run_method(fixture *f, texres_estimate_options *o, texres_method m, texres_estimate **est)
{
    o->method = m;
    texres_view v = camera_view();
    texres_result r = texres_estimate_run(f->scene, &v, 1, o, est);
    if (m == TEXRES_METHOD_RASTER)
        skip_without_display(r, f->ctx);
    if (r != TEXRES_OK)
        fprintf(stderr, "estimate failed: %s\n", texres_context_error(f->ctx));
    return r == TEXRES_OK;
}

/* ---- per-pixel samples of both backends */

typedef struct pixel_rec {
    int count;                    /* samples at layer 0 */
    int material;
    uint8_t uv_mask;
    float jac[4], uv[2];
} pixel_rec;

typedef struct collect {
    pixel_rec *px;
    size_t n;
} collect;

/* Each pixel is emitted by one worker, so its record has one writer. */
static bool collect_emit(void *user, int worker, const texres__sample *s)
{
    (void)worker;
    collect *c = user;
    if (s->layer != 0 || s->pixel >= c->n)
        return true;
    pixel_rec *p = &c->px[s->pixel];
    p->count++;
    p->material = s->material;
    p->uv_mask = s->uv_mask;
    memcpy(p->jac, s->jac[0], sizeof p->jac);
    memcpy(p->uv, s->uv[0], sizeof p->uv);
    return true;
}

static bool backend_samples(fixture *f, const texres__prepass_backend *b, int w, int h, float scale, collect *out)
{
    texres_view v = camera_view();
    v.width = w;
    v.height = h;
    texres__view_setup vs;
    if (texres__view_resolve(f->scene, &v, scale, &vs) != TEXRES_OK)
        return false;
    out->n = (size_t)vs.prepass_width * vs.prepass_height;
    out->px = calloc(out->n, sizeof *out->px);
    void *state = NULL;
    texres_result r = b->create(f->scene, &state);
    skip_without_display(r, f->ctx);
    if (r != TEXRES_OK || !out->px) {
        fprintf(stderr, "%s: %s\n", b->name, texres_context_error(f->ctx));
        return false;
    }
    texres__prepass_options po = {.max_layers = 8, .tile_size = 32, .specular_depth = 4, .mirror_roughness = 0.02f,
                                  .glossy_roughness = 0.1f, .raster_mirrors = TEXRES_RASTER_MIRRORS_OFF};
    texres__prepass_stats ps = {0};
    texres__sample_sink sink = {.emit = collect_emit, .user = out};
    r = b->run(state, &vs, &po, &sink, &ps);
    b->release(state);
    return r == TEXRES_OK;
}

/* A fronto quad, a tilted one and a far one rotated in UV: wherever both
 * backends see a surface the Jacobians agree to 1e-3 of their size (the
 * fragment shader computes in float what differentials.c does in double)
 * and UVs to 1e-4; visibility differs at most along the edges (the
 * rasterizer's fill rule against the ray tracer's watertight test). */
static void samples_match(int w, int h, float scale, size_t min_both)
{
    fixture f = fixture_make(2);
    REQUIRE(f.scene);
    int a = add_texture(&f, "a", 2048, 2048), b = add_texture(&f, "b", 2048, 2048);
    add_screen_quad(&f, 3.0, 301.3, -400.7, 0.6, 2, 1, add_material(&f, a, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
    float c[4][3] = {{0.2f, -0.6f, -2.5f}, {1.6f, -0.6f, -5.0f}, {1.6f, 0.7f, -5.5f}, {0.2f, 0.7f, -3.0f}};
    float uv[4][2] = {{0, 0}, {3, 0.5f}, {3.2f, 2}, {0.1f, 1.7f}};
    add_quad(&f, c, uv, add_material(&f, b, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
    collect rt = {0}, rs = {0};
    REQUIRE(backend_samples(&f, &texres__prepass_raytrace, w, h, scale, &rt));
    REQUIRE(backend_samples(&f, &texres__prepass_raster, w, h, scale, &rs));
    REQUIRE(rt.n == rs.n);
    size_t both = 0, only = 0, bad_jac = 0, bad_uv = 0, doubled = 0;
    for (size_t i = 0; i < rt.n; i++) {
        const pixel_rec *p = &rt.px[i], *q = &rs.px[i];
        doubled += q->count > 1;
        if (!p->count && !q->count)
            continue;
        if (!p->count || !q->count || p->material != q->material) {
            if (getenv("TEXRES_TEST_VERBOSE"))
                fprintf(stderr, "pixel %zu: raytrace %d (material %d), raster %d (material %d)\n", i, p->count,
                        p->material, q->count, q->material);
            only++;
            continue;
        }
        both++;
        double size = 0, diff = 0;
        for (int k = 0; k < 4; k++) {
            size = fmax(size, fabs(p->jac[k]));
            diff = fmax(diff, fabs((double)p->jac[k] - q->jac[k]));
        }
        bad_jac += p->uv_mask != q->uv_mask || diff > 1e-3 * size;
        bad_uv += fabs((double)p->uv[0] - q->uv[0]) > 1e-4 || fabs((double)p->uv[1] - q->uv[1]) > 1e-4;
    }
    fprintf(stderr, "pixels seen by both %zu, by one %zu, Jacobians off %zu, UVs off %zu\n", both, only, bad_jac,
            bad_uv);
    CHECK(both > min_both);
    CHECK(only <= both / 1000); /* edges through pixel centres: fill-rule ties */
    CHECK_EQ_INT(bad_jac, 0);
    CHECK_EQ_INT(bad_uv, 0);
    CHECK_EQ_INT(doubled, 0);
    free(rt.px);
    free(rs.px);
    fixture_free(&f);
}

static void samples_match_raytrace(void) { samples_match(W, H, 0.25f, 10000); }
/* Portrait, a pre-pass of 630 x 980: four frame tiles of at most 512 x 512,
 * the quads across their borders. */
static void samples_match_raytrace_tiled(void) { samples_match(900, 1400, 0.7f, 100000); }

/* Several views in one estimate, the second's tiles larger than the
 * first's (the targets grow): each texture's density is the larger of the
 * two views' alone, as with the ray tracer. */
static void views_take_the_maximum(void)
{
    fixture f = fixture_make(0);
    REQUIRE(f.scene);
    int a = add_texture(&f, "a", 4096, 4096), b = add_texture(&f, "b", 4096, 4096);
    add_screen_quad(&f, 3.0, 301.3, -400.7, 0.6, 2, 1, add_material(&f, a, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
    add_screen_quad(&f, 6.0, 250.2, 300.4, 100.3, 1, 1, add_material(&f, b, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
    texres_view views[2] = {camera_view(), camera_view()};
    views[0].width = 640, views[0].height = 360;
    views[1].lookat.position[0] = 0.8f;
    views[1].lookat.position[2] = 1.5f;
    texres_estimate_options o = {.prepass_scale = 0.5f, .size_mode = TEXRES_SIZE_GEOMETRIC,
                                 .method = TEXRES_METHOD_RASTER};
    double alone[2][2];
    texres_estimate *est = NULL;
    for (int v = 0; v < 2; v++) {
        texres_result r = texres_estimate_run(f.scene, &views[v], 1, &o, &est);
        skip_without_display(r, f.ctx);
        REQUIRE(r == TEXRES_OK);
        alone[v][0] = result_of(est, a).density[0];
        alone[v][1] = result_of(est, b).density[0];
        texres_estimate_release(est);
    }
    REQUIRE(texres_estimate_run(f.scene, views, 2, &o, &est) == TEXRES_OK);
    CHECK(result_of(est, a).density[0] == fmax(alone[0][0], alone[1][0]));
    CHECK(result_of(est, b).density[0] == fmax(alone[0][1], alone[1][1]));
    CHECK(alone[0][0] != alone[1][0]);
    texres_estimate_release(est);
    /* and the ray tracer agrees on both */
    o.method = TEXRES_METHOD_RAYTRACE;
    REQUIRE(texres_estimate_run(f.scene, views, 2, &o, &est) == TEXRES_OK);
    CHECK_REL(result_of(est, a).density[0], fmax(alone[0][0], alone[1][0]), 0.001);
    CHECK_REL(result_of(est, b).density[0], fmax(alone[0][1], alone[1][1]), 0.001);
    texres_estimate_release(est);
    fixture_free(&f);
}

/* Four UV sets, u running over [0, k+1] in set k, each feeding its own
 * texture: more sets than one pass holds (3), so a second pass draws the
 * same fragments with depth EQUAL; every set still gets P/(k+1). */
static void uv_sets_in_two_passes(void)
{
    const double P = 256, z = 3;
    fixture f = fixture_make(0);
    REQUIRE(f.scene);
    texres_material_desc md = {.roughness = 1, .slot_count = TEXRES_MAX_UV_SETS};
    int tex[TEXRES_MAX_UV_SETS];
    for (int k = 0; k < TEXRES_MAX_UV_SETS; k++) {
        tex[k] = add_texture(&f, "set", 4096, 4096);
        md.slots[k] = (texres_texture_slot){.texture = tex[k], .kind = TEXRES_KIND_BASE_COLOR, .uv_set = k};
    }
    int mat;
    REQUIRE(texres_scene_add_material(f.scene, &md, &mat) == TEXRES_OK);
    double s = P * pixel_q() * z / 2;
    float pos[12] = {(float)-s, (float)-s, (float)-z, (float)s, (float)-s, (float)-z,
                     (float)s,  (float)s,  (float)-z, (float)-s, (float)s, (float)-z};
    float uvs[TEXRES_MAX_UV_SETS][8];
    texres_mesh_desc m = {.vertex_count = 4, .positions = pos, .index_count = 6, .material = mat};
    uint32_t idx[6] = {0, 1, 2, 0, 2, 3};
    m.indices = idx;
    for (int k = 0; k < TEXRES_MAX_UV_SETS; k++) {
        float u = (float)(k + 1);
        float q[8] = {0, 1, u, 1, u, 0, 0, 0};
        memcpy(uvs[k], q, sizeof q);
        m.uvs[k] = uvs[k];
    }
    int mesh;
    REQUIRE(texres_scene_add_mesh(f.scene, &m, &mesh) == TEXRES_OK);
    REQUIRE(texres_scene_add_instance(f.scene, mesh, NULL, NULL) == TEXRES_OK);
    texres_estimate_options o = {.prepass_scale = 0.5f, .size_mode = TEXRES_SIZE_GEOMETRIC};
    texres_estimate *est = NULL;
    REQUIRE(run_method(&f, &o, TEXRES_METHOD_RASTER, &est));
    for (int k = 0; k < TEXRES_MAX_UV_SETS; k++) {
        texres_texture_result r = result_of(est, tex[k]);
        CHECK(r.seen);
        CHECK_REL(r.density[0], P / (k + 1), 0.01);
        CHECK_REL(r.density[1], P, 0.01);
    }
    texres_estimate_release(est);
    fixture_free(&f);
}

/* alphaMode MASK: a front quad whose base colour texture is transparent on
 * its left half, in front of a back quad. The cut-out is discarded in the
 * shader, so the back texture is seen through it on as many pixels as the
 * ray tracer finds (2%: the reduced mask's blocks along the cut), and a
 * factor under the cutoff removes the whole front quad. */
static void alpha_mask_cutout(void)
{
    fixture f = fixture_make(0);
    REQUIRE(f.scene);
    const char *dir = test_tmpdir();
    char path[512];
    snprintf(path, sizeof path, "%s/half.png", dir);
    enum { S = 256 };
    static uint8_t px[S * S * 4];
    for (int y = 0; y < S; y++)
        for (int x = 0; x < S; x++) {
            uint8_t *p = px + 4 * (y * S + x);
            p[0] = p[1] = p[2] = 200;
            p[3] = x < S / 2 ? 0 : 255;
        }
    texres_image img = {.width = S, .height = S, .channels = 4, .pixels = px};
    REQUIRE(texres_image_save_png(f.ctx, path, &img) == TEXRES_OK);
    int back = add_texture(&f, "back", 1024, 1024);
    texres_texture_desc d = {.source = TEXRES_SOURCE_IMAGE, .name = "half", .uri = path, .width = S, .height = S};
    int front;
    REQUIRE(texres_scene_add_texture(f.scene, &d, &front) == TEXRES_OK);
    add_screen_quad(&f, 10.0, 300, 0, 0, 1, 1, add_material(&f, back, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
    add_screen_quad(&f, 3.0, 600, 0, 0, 1, 1,
                    add_material(&f, front, TEXRES_KIND_BASE_COLOR, NULL, 0, TEXRES_ALPHA_MASK));
    texres_estimate_options o = {.prepass_scale = 0.5f, .size_mode = TEXRES_SIZE_GEOMETRIC};
    texres_estimate *est = NULL;
    texres_texture_result r[2][2];
    for (int m = 0; m < 2; m++) {
        REQUIRE(run_method(&f, &o, m ? TEXRES_METHOD_RASTER : TEXRES_METHOD_RAYTRACE, &est));
        r[m][0] = result_of(est, back);
        r[m][1] = result_of(est, front);
        texres_estimate_release(est);
    }
    CHECK(r[1][0].seen);
    CHECK_REL(r[1][0].density[0], 300, 0.01);
    CHECK_REL(r[1][1].density[0], 600, 0.01);
    CHECK_REL((double)r[1][0].samples, (double)r[0][0].samples, 0.02);
    CHECK_REL((double)r[1][1].samples, (double)r[0][1].samples, 0.02);
    /* about half of the back quad shows: 150 x 300 final px over 4 per sample */
    CHECK_REL((double)r[1][0].samples, 150.0 * 300 / 4, 0.05);
    fixture_free(&f);

    /* the factor alone under the cutoff: the front quad is gone */
    fixture g = fixture_make(0);
    REQUIRE(g.scene);
    int b2 = add_texture(&g, "back", 1024, 1024), f2 = add_texture(&g, "front", 1024, 1024);
    add_screen_quad(&g, 10.0, 300, 0, 0, 1, 1, add_material(&g, b2, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
    texres_material_desc md = {.alpha_mode = TEXRES_ALPHA_MASK, .base_color = {1, 1, 1, 0.3f}, .roughness = 1,
                               .slot_count = 1};
    md.slots[0] = (texres_texture_slot){.texture = f2, .kind = TEXRES_KIND_BASE_COLOR};
    int mat;
    REQUIRE(texres_scene_add_material(g.scene, &md, &mat) == TEXRES_OK);
    add_screen_quad(&g, 3.0, 600, 0, 0, 1, 1, mat);
    REQUIRE(run_method(&g, &o, TEXRES_METHOD_RASTER, &est));
    CHECK(result_of(est, b2).seen);
    CHECK(!result_of(est, f2).seen);
    texres_estimate_release(est);
    fixture_free(&g);
}

/* An untextured mirror filling the middle of the view at depth 4, and a
 * textured quad behind the camera (only the mirror shows it). The ray
 * tracer follows the reflection; the raster heuristics give it: OFF
 * nothing, CAP a UV unit over the screen's longer side (1920), FOOTPRINT
 * the mirror's finest footprint q*z_m on its L x L square: L / (q z_m). */
static void mirror_heuristics(void)
{
    const double zm = 4, L = 2, zb = 6;
    fixture f = fixture_make(0);
    REQUIRE(f.scene);
    int t = add_texture(&f, "behind", 4096, 4096);
    texres_material_desc mirror = {.metallic = 1, .roughness = 0};
    int mm;
    REQUIRE(texres_scene_add_material(f.scene, &mirror, &mm) == TEXRES_OK);
    add_screen_quad(&f, zm, 800, 0, 0, 1, 1, mm);
    float c[4][3] = {{(float)(L / 2), (float)(-L / 2), (float)zb},
                     {(float)(-L / 2), (float)(-L / 2), (float)zb},
                     {(float)(-L / 2), (float)(L / 2), (float)zb},
                     {(float)(L / 2), (float)(L / 2), (float)zb}};
    float uv[4][2] = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
    add_quad(&f, c, uv, add_material(&f, t, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
    texres_estimate_options o = {.prepass_scale = 0.5f, .size_mode = TEXRES_SIZE_GEOMETRIC};
    texres_estimate *est = NULL;
    REQUIRE(run_method(&f, &o, TEXRES_METHOD_RAYTRACE, &est));
    texres_texture_result exact = result_of(est, t);
    texres_estimate_release(est);
    CHECK(exact.seen && exact.specular_samples > 0);
    /* the reflected path is zm + (zm + zb) long: L / (q * 14) */
    CHECK_REL(exact.density[0], L / (pixel_q() * (2 * zm + zb)), 0.05);

    o.raster_mirrors = TEXRES_RASTER_MIRRORS_OFF;
    REQUIRE(run_method(&f, &o, TEXRES_METHOD_RASTER, &est));
    CHECK(!result_of(est, t).seen);
    texres_estimate_release(est);
    o.raster_mirrors = TEXRES_RASTER_MIRRORS_CAP;
    REQUIRE(run_method(&f, &o, TEXRES_METHOD_RASTER, &est));
    CHECK_REL(result_of(est, t).density[0], 1920, 0.001);
    CHECK_REL(result_of(est, t).density[1], 1920, 0.001);
    texres_estimate_release(est);
    o.raster_mirrors = TEXRES_RASTER_MIRRORS_DEFAULT; /* footprint */
    REQUIRE(run_method(&f, &o, TEXRES_METHOD_RASTER, &est));
    texres_texture_result fp = result_of(est, t);
    CHECK(fp.seen);
    /* the nearest mirror pixel centre is within a pre-pass pixel of the axis */
    CHECK_REL(fp.density[0], L / (pixel_q() * zm), 0.01);
    CHECK_REL(fp.density[1], L / (pixel_q() * zm), 0.01);
    /* conservative: never below the exact chain's demand */
    CHECK(fp.density[0] >= exact.density[0]);
    texres_estimate_release(est);
    fixture_free(&f);
}

/* With no EGL vendor to load, the raster method fails with one line naming
 * the cause, and the ray tracer still works in the same process; the CLI
 * prints that one line and exits 1. */
static void no_display_fails_cleanly(void)
{
    setenv("__EGL_VENDOR_LIBRARY_FILENAMES", "/nonexistent/egl_vendor.json", 1);
    fixture f = fixture_make(0);
    REQUIRE(f.scene);
    int t = add_texture(&f, "quad", 2048, 2048);
    add_screen_quad(&f, 3.0, 256, 0, 0, 1, 1, add_material(&f, t, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
    texres_estimate_options o = {.method = TEXRES_METHOD_RASTER};
    texres_view v = camera_view();
    texres_estimate *est = NULL;
    CHECK(texres_estimate_run(f.scene, &v, 1, &o, &est) == TEXRES_ERROR_BACKEND);
    const char *msg = texres_context_error(f.ctx);
    CHECK(strstr(msg, "raster: no EGL display") == msg);
    CHECK(strchr(msg, '\n') == NULL);
    o.method = TEXRES_METHOD_RAYTRACE;
    REQUIRE(texres_estimate_run(f.scene, &v, 1, &o, &est) == TEXRES_OK);
    CHECK_REL(result_of(est, t).density[0], 256, 0.01);
    texres_estimate_release(est);
    fixture_free(&f);

    char cmd[1024];
    snprintf(cmd, sizeof cmd,
             "%s estimate '%s/scenes/DamagedHelmet/glTF/DamagedHelmet.gltf' --method raster --quiet 2>'%s/err.txt'",
             TEXRES_CLI, test_shared_dir(), test_tmpdir());
    int rc = system(cmd);
    CHECK(WIFEXITED(rc) && WEXITSTATUS(rc) == 1);
    char path[512], line[512] = "";
    snprintf(path, sizeof path, "%s/err.txt", test_tmpdir());
    FILE *e = fopen(path, "r");
    REQUIRE(e);
    int lines = 0;
    while (fgets(line, sizeof line, e))
        if (strstr(line, "texres:") == line && strstr(line, "no EGL display"))
            lines++;
        else
            lines += 100; /* any other line is a failure */
    fclose(e);
    CHECK_EQ_INT(lines, 1);
}

TEST_MAIN(TEST_CASE(samples_match_raytrace), TEST_CASE(samples_match_raytrace_tiled), TEST_CASE(views_take_the_maximum), TEST_CASE(uv_sets_in_two_passes), TEST_CASE(alpha_mask_cutout),
          TEST_CASE(mirror_heuristics), TEST_CASE(no_display_fails_cleanly))
