/* Estimate against closed-form answers, on scenes built through the C API.
 *
 * Camera: at the origin looking down -Z, vertical field of view 40 degrees,
 * final render 1920x1080. One final pixel at depth z spans q*z world units,
 * q = 2*tan(20 deg)/1080. A fronto-parallel quad of side P*q*z at depth z
 * covers P x P final pixels, so with UV [0,1]^2 it needs P texels per UV
 * unit on both axes (docs/estimate.md, "Demand per sample").
 *
 * Tolerances: the differentials are analytic for a one-final-pixel step, so
 * on planes seen head-on the answer is exact up to float rounding: 1% is
 * the bound and covers it with room. On the grazing plane the
 * answer depends on how close to the near edge the nearest pre-pass sample
 * lands (half a pre-pass pixel at most), which moves the depth by
 * q*z^2/h per final pixel; the bounds below are derived from that. */
#include "fixture.h"

static void quad_density(float scale_opt, double tol)
{
    const double P = 256;
    fixture f = fixture_make(0);
    REQUIRE(f.scene);
    int t = add_texture(&f, "quad", 2048, 2048);
    add_screen_quad(&f, 3.0, P, 0, 0, 1, 1, add_material(&f, t, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
    texres_estimate_options o = {.prepass_scale = scale_opt};
    texres_estimate *est = NULL;
    REQUIRE(run(&f, &o, &est));
    texres_texture_result r = result_of(est, t);
    CHECK(r.seen);
    CHECK_REL(r.density[0], P, tol);
    CHECK_REL(r.density[1], P, tol);
    /* 256 needed of 2048: the mip rounding takes 2048/8 */
    CHECK_EQ_INT(r.chosen[0], 256);
    CHECK_EQ_INT(r.chosen[1], 256);
    CHECK_EQ_INT(r.bytes_original, 2048ull * 2048 * 4);
    CHECK_EQ_INT(r.bytes_chosen, 256ull * 256 * 4);
    /* roughly P*P final pixels: the samples * weight */
    texres_estimate_stats st;
    texres_estimate_get_stats(est, &st);
    CHECK_NEAR((double)r.samples * (double)W * H / ((double)st.prepass_width * st.prepass_height), P * P,
               P * P * 0.05);
    texres_estimate_release(est);
    fixture_free(&f);
}

static void fronto_quad_full_prepass(void) { quad_density(1.0f, 0.01); }
/* At the default 0.25 the plane is still exact: analytic differentials do
 * not depend on the pre-pass resolution, only which points are sampled. */
static void fronto_quad_default_prepass(void) { quad_density(0, 0.01); }

static void tiled_u(texres_filter filter, double eu, double ev)
{
    const double P = 256;
    fixture f = fixture_make(0);
    REQUIRE(f.scene);
    int t = add_texture(&f, "tiled", 1024, 1024);
    add_screen_quad(&f, 2.0, P, 0, 0, 4, 1, add_material(&f, t, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
    texres_estimate_options o = {.prepass_scale = 1, .filter = filter};
    texres_estimate *est = NULL;
    REQUIRE(run(&f, &o, &est));
    texres_texture_result r = result_of(est, t);
    CHECK_REL(r.density[0], eu, 0.01);
    CHECK_REL(r.density[1], ev, 0.01);
    texres_estimate_release(est);
    fixture_free(&f);
}

static void tiled_u4_anisotropic(void) { tiled_u(TEXRES_FILTER_ANISOTROPIC, 256.0 / 4, 256.0); }
static void tiled_u4_isotropic(void) { tiled_u(TEXRES_FILTER_ISOTROPIC, 256.0 / 4, 256.0 / 4); }

/* KHR_texture_transform: scale (2, 3) makes u' run over [0,2] and v' over
 * [0,3]: P/2 and P/3. Rotated by 90 degrees u' follows v and v' follows u:
 * the axes swap to P/3 and P/2. */
static void texture_transform(void)
{
    const double P = 300;
    for (int rot = 0; rot < 2; rot++) {
        fixture f = fixture_make(0);
        REQUIRE(f.scene);
        int t = add_texture(&f, "xf", 4096, 4096);
        float sc[2] = {2, 3};
        add_screen_quad(&f, 4.0, P, 0, 0, 1, 1,
                        add_material(&f, t, TEXRES_KIND_BASE_COLOR, sc, rot ? (float)(M_PI / 2) : 0, 0));
        texres_estimate_options o = {.prepass_scale = 1};
        texres_estimate *est = NULL;
        REQUIRE(run(&f, &o, &est));
        texres_texture_result r = result_of(est, t);
        CHECK_REL(r.density[0], rot ? P / 3 : P / 2, 0.01);
        CHECK_REL(r.density[1], rot ? P / 2 : P / 3, 0.01);
        texres_estimate_release(est);
        fixture_free(&f);
    }
}

/* Ground plane y = -h from depth z0 to z1, world-mapped UVs (L units per
 * UV). At depth z straight ahead: du per pixel = q*z/L, dv per pixel =
 * q*z^2/(h*L): needed L/(q z) and h L/(q z^2), largest at the near edge. */
static void grazing(float scale_opt, double tol_u, double tol_v)
{
    const double h = 1, z0 = 5, z1 = 200, L = 0.5;
    fixture f = fixture_make(0);
    REQUIRE(f.scene);
    int t = add_texture(&f, "ground", 16384, 16384);
    float c[4][3] = {{-100, (float)-h, (float)-z0}, {100, (float)-h, (float)-z0}, {100, (float)-h, (float)-z1},
                     {-100, (float)-h, (float)-z1}};
    float uv[4][2] = {{(float)(-100 / L), (float)(z0 / L)}, {(float)(100 / L), (float)(z0 / L)},
                      {(float)(100 / L), (float)(z1 / L)}, {(float)(-100 / L), (float)(z1 / L)}};
    add_quad(&f, c, uv, add_material(&f, t, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
    texres_estimate_options o = {.prepass_scale = scale_opt};
    texres_estimate *est = NULL;
    REQUIRE(run(&f, &o, &est));
    texres_texture_result r = result_of(est, t);
    double q = pixel_q();
    double eu = L / (q * z0), ev = h * L / (q * z0 * z0);
    /* Never above the near edge's demand, but for the secant: a one-pixel
     * differential measures a finite step, which on the foreshortened v axis
     * is shorter than the derivative by up to q*z0/h (0.34%). */
    CHECK(r.density[0] <= eu * 1.001);
    CHECK(r.density[1] <= ev * (1.001 + q * z0 / h));
    CHECK_REL(r.density[0], eu, tol_u);
    CHECK_REL(r.density[1], ev, tol_v);
    texres_estimate_release(est);
    fixture_free(&f);
}

/* Prepass 1: the nearest sample is within 0.5 final px of the edge; one
 * pixel moves z by q*z^2/h = 0.017 (0.34% of z0): u within 0.5%, v (1/z^2)
 * within 1%. Prepass 0.25: 2 final px, so 4x that: 1.5% and 3%. */
static void grazing_plane_full_prepass(void) { grazing(1.0f, 0.005, 0.01); }
static void grazing_plane_default_prepass(void) { grazing(0, 0.015, 0.03); }

/* One texture on two quads: the nearer (denser) one decides. */
static void nearer_quad_decides(void)
{
    fixture f = fixture_make(0);
    REQUIRE(f.scene);
    int t = add_texture(&f, "shared", 2048, 2048);
    int m = add_material(&f, t, TEXRES_KIND_BASE_COLOR, NULL, 0, 0);
    add_screen_quad(&f, 2.0, 400, -500, 0, 1, 1, m); /* near: 400 px */
    add_screen_quad(&f, 10.0, 100, 500, 0, 1, 1, m); /* far: 100 px */
    texres_estimate_options o = {.prepass_scale = 1};
    texres_estimate *est = NULL;
    REQUIRE(run(&f, &o, &est));
    texres_texture_result r = result_of(est, t);
    CHECK_REL(r.density[0], 400, 0.01);
    CHECK_REL(r.density[1], 400, 0.01);
    texres_estimate_release(est);

    /* Weighted by pixels, the far quad holds 100^2 of the 170000 pixels
     * (~6%), so the 5th percentile is its demand; histogram bins are 1.1%
     * wide. */
    o.percentile = 5;
    REQUIRE(run(&f, &o, &est));
    r = result_of(est, t);
    CHECK_REL(r.density[0], 100, 0.02);
    texres_estimate_release(est);
    fixture_free(&f);
}

/* A texture behind an opaque occluder is unseen; keep holds its size, min
 * shrinks it. The occluder's own texture is seen. */
static void hidden_texture_unseen(void)
{
    fixture f = fixture_make(0);
    REQUIRE(f.scene);
    int hidden = add_texture(&f, "hidden", 1024, 512);
    int front = add_texture(&f, "front", 1024, 1024);
    add_screen_quad(&f, 10.0, 200, 0, 0, 1, 1, add_material(&f, hidden, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
    add_screen_quad(&f, 3.0, 600, 0, 0, 1, 1, add_material(&f, front, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
    texres_estimate_options o = {.prepass_scale = 0.5f, .size_mode = TEXRES_SIZE_GEOMETRIC};
    texres_estimate *est = NULL;
    REQUIRE(run(&f, &o, &est));
    texres_texture_result r = result_of(est, hidden);
    CHECK(!r.seen);
    CHECK_EQ_INT(r.samples, 0);
    CHECK_EQ_INT(r.chosen[0], 1024);
    CHECK_EQ_INT(r.chosen[1], 512);
    CHECK(result_of(est, front).seen);
    texres_estimate_release(est);
    o.unseen = TEXRES_UNSEEN_MIN;
    o.min_size = 16;
    REQUIRE(run(&f, &o, &est));
    r = result_of(est, hidden);
    CHECK_EQ_INT(r.chosen[0], 16);
    CHECK_EQ_INT(r.chosen[1], 16);
    texres_estimate_release(est);
    /* the content-aware default: unseen textures are cut to 128 on their
     * longer side, aspect kept */
    o = (texres_estimate_options){.prepass_scale = 0.5f};
    REQUIRE(run(&f, &o, &est));
    r = result_of(est, hidden);
    CHECK_EQ_INT(r.chosen[0], 128);
    CHECK_EQ_INT(r.chosen[1], 64);
    texres_estimate_release(est);
    fixture_free(&f);
}

/* alphaMode BLEND lets the ray go on: the texture behind is counted too. */
static void blend_surface_passes_rays(void)
{
    fixture f = fixture_make(0);
    REQUIRE(f.scene);
    int back = add_texture(&f, "back", 1024, 1024);
    int glass = add_texture(&f, "glass", 1024, 1024);
    add_screen_quad(&f, 10.0, 200, 0, 0, 1, 1, add_material(&f, back, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
    add_screen_quad(&f, 3.0, 600, 0, 0, 1, 1,
                    add_material(&f, glass, TEXRES_KIND_BASE_COLOR, NULL, 0, TEXRES_ALPHA_BLEND));
    texres_estimate_options o = {.prepass_scale = 1};
    texres_estimate *est = NULL;
    REQUIRE(run(&f, &o, &est));
    texres_texture_result r = result_of(est, back);
    CHECK(r.seen);
    CHECK_REL(r.density[0], 200, 0.01);
    CHECK_REL(result_of(est, glass).density[0], 600, 0.01);
    texres_estimate_release(est);
    /* with a single layer the back one is hidden again */
    o.max_layers = 1;
    REQUIRE(run(&f, &o, &est));
    CHECK(!result_of(est, back).seen);
    texres_estimate_release(est);
    fixture_free(&f);
}

/* An instance scaled 2x in x: the quad covers 2P x P pixels, so its UV
 * [0,1]^2 needs (2P, P). */
static void instance_transform(void)
{
    fixture f = fixture_make(0);
    REQUIRE(f.scene);
    int t = add_texture(&f, "inst", 4096, 4096);
    int m = add_material(&f, t, TEXRES_KIND_BASE_COLOR, NULL, 0, 0);
    double z = 5, s = 100 * pixel_q() * z / 2;
    float c[4][3] = {{(float)-s, (float)-s, 0}, {(float)s, (float)-s, 0}, {(float)s, (float)s, 0}, {(float)-s, (float)s, 0}};
    float pos[12], uv[8] = {0, 1, 1, 1, 1, 0, 0, 0};
    memcpy(pos, c, sizeof pos);
    uint32_t idx[6] = {0, 1, 2, 0, 2, 3};
    texres_mesh_desc md = {.vertex_count = 4, .positions = pos, .uvs = {uv}, .index_count = 6, .indices = idx, .material = m};
    int mesh;
    REQUIRE(texres_scene_add_mesh(f.scene, &md, &mesh) == TEXRES_OK);
    float xf[16] = {2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, (float)-z, 1};
    REQUIRE(texres_scene_add_instance(f.scene, mesh, xf, NULL) == TEXRES_OK);
    texres_estimate_options o = {.prepass_scale = 1};
    texres_estimate *est = NULL;
    REQUIRE(run(&f, &o, &est));
    texres_texture_result r = result_of(est, t);
    CHECK_REL(r.density[0], 200, 0.01);
    CHECK_REL(r.density[1], 100, 0.01);
    texres_estimate_release(est);
    fixture_free(&f);
}

/* The same samples and results whatever the thread count. */
static void deterministic_across_threads(void)
{
    texres_texture_result res[2][2];
    for (int k = 0; k < 2; k++) {
        fixture f = fixture_make(k ? 2 : 1);
        REQUIRE(f.scene);
        int a = add_texture(&f, "a", 2048, 2048), b = add_texture(&f, "b", 2048, 1024);
        add_screen_quad(&f, 3.0, 333, -300, 50, 3, 1, add_material(&f, a, TEXRES_KIND_BASE_COLOR, NULL, 0.3f, 0));
        add_screen_quad(&f, 7.0, 250, 300, -20, 1, 2, add_material(&f, b, TEXRES_KIND_NORMAL, NULL, 0, 0));
        texres_estimate_options o = {.percentile = 90};
        texres_estimate *est = NULL;
        REQUIRE(run(&f, &o, &est));
        res[k][0] = result_of(est, a);
        res[k][1] = result_of(est, b);
        texres_estimate_release(est);
        fixture_free(&f);
    }
    for (int t = 0; t < 2; t++) {
        CHECK(res[0][t].density[0] == res[1][t].density[0]);
        CHECK(res[0][t].density[1] == res[1][t].density[1]);
        CHECK_EQ_INT(res[0][t].samples, res[1][t].samples);
        CHECK_EQ_INT(res[0][t].chosen[0], res[1][t].chosen[0]);
    }
}

/* ---- the pure pieces */

static void choose_rounding(void)
{
    texres_estimate_options o;
    REQUIRE(texres__estimate_options_resolve(NULL, NULL, &o) == TEXRES_OK);
    texres_texture_desc img = {.source = TEXRES_SOURCE_IMAGE, .width = 2048, .height = 1024, .bytes_per_channel = 1};
    int s[2];
    double d[2] = {300, 300};
    texres__choose_size(&img, d, TEXRES__DEMAND_MEASURED, 0, &o, s);
    CHECK_EQ_INT(s[0], 512); /* 2048 / 4 >= 300 */
    CHECK_EQ_INT(s[1], 512); /* 1024 / 2 */
    o.round = TEXRES_ROUND_POW2;
    texres__choose_size(&img, d, TEXRES__DEMAND_MEASURED, 0, &o, s);
    CHECK_EQ_INT(s[0], 512);
    o.round = TEXRES_ROUND_MULT4;
    texres__choose_size(&img, d, TEXRES__DEMAND_MEASURED, 0, &o, s);
    CHECK_EQ_INT(s[0], 300);
    d[0] = 301.5;
    texres__choose_size(&img, d, TEXRES__DEMAND_MEASURED, 0, &o, s);
    CHECK_EQ_INT(s[0], 304);
    o.round = TEXRES_ROUND_EXACT;
    texres__choose_size(&img, d, TEXRES__DEMAND_MEASURED, 0, &o, s);
    CHECK_EQ_INT(s[0], 302);
    /* never upscale an image; min size; bias doubles per level */
    o.round = TEXRES_ROUND_MIP;
    double big[2] = {1e5, 1e5}, tiny[2] = {1, 1};
    texres__choose_size(&img, big, TEXRES__DEMAND_MEASURED, 0, &o, s);
    CHECK_EQ_INT(s[0], 2048);
    CHECK_EQ_INT(s[1], 1024);
    texres__choose_size(&img, tiny, TEXRES__DEMAND_MEASURED, 0, &o, s);
    CHECK_EQ_INT(s[0], 32);
    CHECK_EQ_INT(s[1], 32);
    double d2[2] = {200, 200};
    texres__choose_size(&img, d2, TEXRES__DEMAND_MEASURED, 1, &o, s);
    CHECK_EQ_INT(s[0], 512); /* 400 -> 512 */
    /* float noise just above a mip size does not double it */
    double exact[2] = {256.0 * 1.001, 256};
    texres__choose_size(&img, exact, TEXRES__DEMAND_MEASURED, 0, &o, s);
    CHECK_EQ_INT(s[0], 256);
    /* a procedural texture is capped by max_size, not by its reference */
    texres_texture_desc proc = {.source = TEXRES_SOURCE_PROCEDURAL, .width = 512, .height = 512};
    texres__choose_size(&proc, d, TEXRES__DEMAND_MEASURED, 0, &o, s);
    CHECK_EQ_INT(s[0], 512);
    double d3[2] = {3000, 3000};
    texres__choose_size(&proc, d3, TEXRES__DEMAND_MEASURED, 0, &o, s);
    CHECK_EQ_INT(s[0], 4096);
    /* isotropic keeps the aspect with one mip level */
    o.filter = TEXRES_FILTER_ISOTROPIC;
    double d4[2] = {300, 40};
    texres__choose_size(&img, d4, TEXRES__DEMAND_MEASURED, 0, &o, s);
    CHECK_EQ_INT(s[0], 512);
    CHECK_EQ_INT(s[1], 256);
    /* seen where nothing could be measured: kept whole even under --unseen min */
    o.unseen = TEXRES_UNSEEN_MIN;
    texres__choose_size(&img, d4, TEXRES__DEMAND_UNKNOWN, 0, &o, s);
    CHECK_EQ_INT(s[0], 2048);
    CHECK_EQ_INT(s[1], 1024);
    texres__choose_size(&img, d4, TEXRES__DEMAND_UNSEEN, 0, &o, s);
    CHECK_EQ_INT(s[0], 32);
    CHECK_EQ_INT(s[1], 32);
}

static void density_formulas(void)
{
    /* u over 4 UV units across P pixels, v over 1: ux = 4/P, vy = 1/P */
    const double P = 128;
    float jac[4] = {(float)(4 / P), 0, 0, (float)(1 / P)};
    float id[4] = {1, 0, 0, 1};
    double ref[2] = {1024, 512}, d[2];
    CHECK(texres__sample_density(jac, id, TEXRES_FILTER_ANISOTROPIC, ref, d));
    CHECK_REL(d[0], P / 4, 1e-6);
    CHECK_REL(d[1], P, 1e-6);
    CHECK(texres__sample_density(jac, id, TEXRES_FILTER_ISOTROPIC, ref, d));
    /* rho = max(1024*4/P, 512/P) = 4096/P: needed = (1024, 512) * P / 4096 */
    CHECK_REL(d[0], P / 4, 1e-6);
    CHECK_REL(d[1], P / 8, 1e-6);
    /* vanishing derivatives saturate instead of overflowing */
    float zero[4] = {0, 0, 0, 0};
    CHECK(texres__sample_density(zero, id, TEXRES_FILTER_ANISOTROPIC, ref, d));
    CHECK(d[0] == TEXRES__DENSITY_CAP);
}

static void options_rejected(void)
{
    texres_context *ctx;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    texres_estimate_options in = {.prepass_scale = 2}, out;
    CHECK(texres__estimate_options_resolve(ctx, &in, &out) == TEXRES_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(texres_context_error(ctx), "prepass scale") != NULL);
    in = (texres_estimate_options){.percentile = 101};
    CHECK(texres__estimate_options_resolve(ctx, &in, &out) != TEXRES_OK);
    in = (texres_estimate_options){.min_size = 100, .max_size = 50};
    CHECK(texres__estimate_options_resolve(ctx, &in, &out) != TEXRES_OK);
    /* raster: accepted where built, else refused as unsupported */
    in = (texres_estimate_options){.method = TEXRES_METHOD_RASTER};
    CHECK(texres__estimate_options_resolve(ctx, &in, &out) ==
          (texres_method_available(TEXRES_METHOD_RASTER) ? TEXRES_OK : TEXRES_ERROR_UNSUPPORTED));
    in = (texres_estimate_options){.raster_mirrors = (texres_raster_mirrors)9};
    CHECK(texres__estimate_options_resolve(ctx, &in, &out) == TEXRES_ERROR_INVALID_ARGUMENT);
    texres_context_release(ctx);
}

/* --size-steps follows the renderer profile unless set: whole mip levels
 * under mipmap (its chain would re-filter a half step), half steps under
 * point; 1 and 2 only. */
static void size_steps_by_profile(void)
{
    texres_context *ctx;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    texres_estimate_options in = {0}, out;
    REQUIRE(texres__estimate_options_resolve(ctx, &in, &out) == TEXRES_OK);
    CHECK_EQ_INT(out.size_steps, 2);
    in.renderer = TEXRES_RENDERER_MIPMAP;
    REQUIRE(texres__estimate_options_resolve(ctx, &in, &out) == TEXRES_OK);
    CHECK_EQ_INT(out.size_steps, 1);
    in.size_steps = 2;
    REQUIRE(texres__estimate_options_resolve(ctx, &in, &out) == TEXRES_OK);
    CHECK_EQ_INT(out.size_steps, 2);
    in = (texres_estimate_options){.renderer = TEXRES_RENDERER_POINT, .size_steps = 1};
    REQUIRE(texres__estimate_options_resolve(ctx, &in, &out) == TEXRES_OK);
    CHECK_EQ_INT(out.size_steps, 1);
    in.size_steps = 3;
    CHECK(texres__estimate_options_resolve(ctx, &in, &out) == TEXRES_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(texres_context_error(ctx), "size steps 3") != NULL);
    texres_context_release(ctx);
}

/* An orthographic camera (parallel rays, origin differentials of one
 * final pixel on the image plane): a fronto-parallel quad of side S world
 * units with UV [0,1]^2 needs S / (2 xmag / W) texels per UV unit along u
 * and S / (2 ymag / H) along v, whatever its distance. Exact up to float
 * rounding (1%, as the pinhole planes). With xmag 0 the pixels are square
 * (xmag = ymag * W / H). The camera is a scene camera, as glTF's. */
static void orthographic_plane(void)
{
    const double S = 2, ymag = 1.5;
    const double xmags[2] = {0, 4};
    const double depths[3] = {0.5, 7, 300};
    for (int xi = 0; xi < 2; xi++)
        for (int di = 0; di < 3; di++) {
            fixture f = fixture_make(0);
            REQUIRE(f.scene);
            int t = add_texture(&f, "ortho", 4096, 4096);
            double z = depths[di], h = S / 2;
            float c[4][3] = {{(float)-h, (float)-h, (float)-z}, {(float)h, (float)-h, (float)-z},
                             {(float)h, (float)h, (float)-z}, {(float)-h, (float)h, (float)-z}};
            float uv[4][2] = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
            add_quad(&f, c, uv, add_material(&f, t, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
            texres_camera_desc cd = {.position = {0, 0, 0}, .target = {0, 0, -1}, .up = {0, 1, 0},
                                     .xmag = (float)xmags[xi], .ymag = (float)ymag};
            int cam = -1;
            REQUIRE(texres_scene_add_camera(f.scene, &cd, &cam) == TEXRES_OK);
            texres_view v = {.width = W, .height = H, .kind = TEXRES_VIEW_CAMERA, .camera = cam};
            texres_estimate_options o = {.prepass_scale = 0.5f};
            texres_estimate *est = NULL;
            REQUIRE(texres_estimate_run(f.scene, &v, 1, &o, &est) == TEXRES_OK);
            texres_texture_result r = result_of(est, t);
            double xmag = xmags[xi] > 0 ? xmags[xi] : ymag * W / H;
            CHECK(r.seen);
            CHECK_REL(r.density[0], S / (2 * xmag / W), 0.01);
            CHECK_REL(r.density[1], S / (2 * ymag / H), 0.01);
            texres_estimate_stats st;
            texres_estimate_get_stats(est, &st);
            CHECK_NEAR(st.view_ymag, ymag, 1e-6);
            CHECK_NEAR(st.view_xmag, xmag, 1e-4);
            CHECK_NEAR(st.view_eye[2], 0, 1e-6); /* the camera's position, not the image plane's corner */
            texres_estimate_release(est);
            fixture_free(&f);
        }
    /* a bad magnification is refused when the camera is added */
    fixture f = fixture_make(0);
    REQUIRE(f.scene);
    texres_camera_desc bad = {.position = {0, 0, 0}, .target = {0, 0, -1}, .xmag = 1, .ymag = -1};
    CHECK(texres_scene_add_camera(f.scene, &bad, NULL) == TEXRES_ERROR_INVALID_DATA);
    bad.ymag = INFINITY;
    CHECK(texres_scene_add_camera(f.scene, &bad, NULL) == TEXRES_ERROR_INVALID_DATA);
    fixture_free(&f);
}

/* The default pre-pass: a quarter of the final size per axis, raised to
 * 480 x 270 pixels (the final size when that is smaller), each view its
 * own; an explicit scale is taken as it is. */
static void default_prepass_size(void)
{
    static const struct {
        int w, h;
        float scale;
        int pw, ph;
    } cases[] = {
        {1920, 1080, 0, 480, 270}, {3840, 2160, 0, 960, 540}, {1280, 720, 0, 480, 270},
        {320, 180, 0, 320, 180},   {100, 1000, 0, 100, 1000}, {320, 180, 0.25f, 80, 45},
    };
    fixture f = fixture_make(0);
    REQUIRE(f.scene);
    int t = add_texture(&f, "quad", 256, 256);
    add_screen_quad(&f, 3.0, 256, 0, 0, 1, 1, add_material(&f, t, TEXRES_KIND_BASE_COLOR, NULL, 0, 0));
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        texres_view v = camera_view();
        v.width = cases[i].w;
        v.height = cases[i].h;
        texres_estimate_options o = {.prepass_scale = cases[i].scale, .size_mode = TEXRES_SIZE_GEOMETRIC};
        texres_estimate *est = NULL;
        REQUIRE(texres_estimate_run(f.scene, &v, 1, &o, &est) == TEXRES_OK);
        texres_estimate_stats st;
        texres_estimate_get_stats(est, &st);
        CHECK_EQ_INT(st.prepass_width, cases[i].pw);
        CHECK_EQ_INT(st.prepass_height, cases[i].ph);
        texres_estimate_release(est);
    }
    fixture_free(&f);
}

TEST_MAIN(TEST_CASE(fronto_quad_full_prepass), TEST_CASE(fronto_quad_default_prepass), TEST_CASE(tiled_u4_anisotropic),
          TEST_CASE(tiled_u4_isotropic), TEST_CASE(texture_transform), TEST_CASE(grazing_plane_full_prepass),
          TEST_CASE(grazing_plane_default_prepass), TEST_CASE(nearer_quad_decides), TEST_CASE(hidden_texture_unseen),
          TEST_CASE(blend_surface_passes_rays), TEST_CASE(instance_transform), TEST_CASE(deterministic_across_threads),
          TEST_CASE(choose_rounding), TEST_CASE(density_formulas), TEST_CASE(options_rejected),
          TEST_CASE(size_steps_by_profile), TEST_CASE(orthographic_plane), TEST_CASE(default_prepass_size))
