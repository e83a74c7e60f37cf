/* Every shared scene (glTF and OBJ) loads and estimates from a chosen view
 * with sane results: every texture accounted for, chosen within
 * [1, original], densities finite, memory never grows, something seen. */
#include "harness.h"

#include "texres/texres.h"

#include <stdio.h>

typedef struct scene_case {
    const char *path;     /* under shared/scenes */
    texres_view_kind kind;
    int all_cameras;      /* every camera of the file, merged */
} scene_case;

static void check_scene(const scene_case *sc)
{
    SKIP_UNLESS(TEXRES_TEST_WITH_ASSIMP || !strstr(sc->path, ".obj"), "built without assimp (TEXRES_WITH_ASSIMP=OFF)");
    char path[4096];
    snprintf(path, sizeof path, "%s/scenes/%s", test_shared_dir(), sc->path);
    texres_context *ctx;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    texres_scene *scene = NULL;
    texres_result lr = texres_scene_load(ctx, path, NULL, &scene);
    if (lr != TEXRES_OK)
        fprintf(stderr, "%s\n", texres_context_error(ctx));
    CHECK(lr == TEXRES_OK);
    if (lr != TEXRES_OK) {
        texres_context_release(ctx);
        return;
    }
    texres_scene_stats ss;
    texres_scene_get_stats(scene, &ss);
    CHECK(ss.textures > 0);
    CHECK(ss.triangles > 0);
    texres_view views[16];
    int nv = 1;
    views[0] = (texres_view){.width = 1920, .height = 1080, .kind = sc->kind};
    if (sc->all_cameras) {
        CHECK(ss.cameras > 0);
        nv = ss.cameras < 16 ? ss.cameras : 16;
        for (int i = 0; i < nv; i++)
            views[i] = (texres_view){.width = 1920, .height = 1080, .kind = TEXRES_VIEW_CAMERA, .camera = i};
    }
    texres_estimate *est = NULL;
    texres_result r = texres_estimate_run(scene, views, nv, NULL, &est);
    if (r != TEXRES_OK)
        fprintf(stderr, "%s\n", texres_context_error(ctx));
    CHECK(r == TEXRES_OK);
    if (r == TEXRES_OK) {
        CHECK_EQ_INT(texres_estimate_texture_count(est), ss.textures);
        int seen = 0;
        uint64_t orig = 0, chosen = 0;
        for (int t = 0; t < ss.textures; t++) {
            texres_texture_result res;
            CHECK(texres_estimate_get(est, t, &res) == TEXRES_OK);
            CHECK(res.kinds != 0 || !res.seen);
            CHECK(res.original[0] > 0 && res.original[1] > 0);
            CHECK(res.chosen[0] >= 1 && res.chosen[0] <= res.original[0]);
            CHECK(res.chosen[1] >= 1 && res.chosen[1] <= res.original[1]);
            CHECK(isfinite(res.density[0]) && isfinite(res.density[1]));
            CHECK(res.density[0] >= 0 && res.density[1] >= 0);
            CHECK(res.bytes_chosen <= res.bytes_original);
            CHECK(res.seen == (res.samples > 0));
            seen += res.seen;
            orig += res.bytes_original;
            chosen += res.bytes_chosen;
        }
        CHECK(seen > 0);
        texres_estimate_stats st;
        texres_estimate_get_stats(est, &st);
        CHECK_EQ_INT(st.bytes_original, orig);
        CHECK_EQ_INT(st.bytes_chosen, chosen);
        CHECK(st.hits > 0);
        CHECK_EQ_INT(st.views, nv);
        fprintf(stderr, "%s: %d textures, %d seen, %.1f -> %.1f MiB\n", sc->path, ss.textures, seen,
                orig / 1048576.0, chosen / 1048576.0);
    }
    texres_estimate_release(est);
    texres_scene_release(scene);
    texres_context_release(ctx);
}

#define SCENE_TEST(name, file, kind, all)                                                                              \
    static void name(void)                                                                                             \
    {                                                                                                                  \
        scene_case c = {file, kind, all};                                                                              \
        check_scene(&c);                                                                                               \
    }

SCENE_TEST(damaged_helmet, "DamagedHelmet/glTF/DamagedHelmet.gltf", TEXRES_VIEW_FRAME, 0)
SCENE_TEST(flight_helmet, "FlightHelmet512/glTF/FlightHelmet.gltf", TEXRES_VIEW_FRAME, 0)
SCENE_TEST(glass_broken_window, "GlassBrokenWindow/glTF/GlassBrokenWindow.gltf", TEXRES_VIEW_FRAME, 0)
SCENE_TEST(glass_hurricane, "GlassHurricaneCandleHolder/glTF/GlassHurricaneCandleHolder.gltf", TEXRES_VIEW_FRAME, 0)
SCENE_TEST(glass_vase_flowers, "GlassVaseFlowers/glTF/GlassVaseFlowers.gltf", TEXRES_VIEW_FRAME, 0)
SCENE_TEST(sheen_chair, "SheenChair/glTF/SheenChair.gltf", TEXRES_VIEW_FRAME, 0)
SCENE_TEST(stained_glass_lamp, "StainedGlassLamp/glTF/StainedGlassLamp.gltf", TEXRES_VIEW_FRAME, 0)
SCENE_TEST(toy_car_cameras, "ToyCar/glTF/ToyCar.gltf", TEXRES_VIEW_CAMERA, 1)
SCENE_TEST(obj_damaged_helmet, "obj/DamagedHelmet/DamagedHelmet.obj", TEXRES_VIEW_FRAME, 0)
SCENE_TEST(obj_stained_glass_lamp, "obj/StainedGlassLamp/StainedGlassLamp.obj", TEXRES_VIEW_FRAME, 0)

/* The glTF and OBJ versions of DamagedHelmet are the same mesh and UVs, so
 * the shared base colour texture gets the same density within 2% (the
 * converters may differ in vertex order, so sampling may differ slightly). */
static void obj_matches_gltf(void)
{
    SKIP_UNLESS(TEXRES_TEST_WITH_ASSIMP, "built without assimp (TEXRES_WITH_ASSIMP=OFF)");
    double dens[2][2] = {{0}};
    const char *files[2] = {"DamagedHelmet/glTF/DamagedHelmet.gltf", "obj/DamagedHelmet/DamagedHelmet.obj"};
    for (int f = 0; f < 2; f++) {
        char path[4096];
        snprintf(path, sizeof path, "%s/scenes/%s", test_shared_dir(), files[f]);
        texres_context *ctx;
        REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
        texres_scene *scene = NULL;
        REQUIRE(texres_scene_load(ctx, path, NULL, &scene) == TEXRES_OK);
        texres_view v = {.width = 1920, .height = 1080, .kind = TEXRES_VIEW_FRAME};
        texres_estimate *est = NULL;
        REQUIRE(texres_estimate_run(scene, &v, 1, NULL, &est) == TEXRES_OK);
        for (int t = 0; t < texres_estimate_texture_count(est); t++) {
            texres_texture_result r;
            texres_estimate_get(est, t, &r);
            if (r.kinds & (1u << TEXRES_KIND_BASE_COLOR)) {
                dens[f][0] = r.density[0];
                dens[f][1] = r.density[1];
            }
        }
        texres_estimate_release(est);
        texres_scene_release(scene);
        texres_context_release(ctx);
    }
    CHECK(dens[0][0] > 0);
    CHECK_REL(dens[1][0], dens[0][0], 0.02);
    CHECK_REL(dens[1][1], dens[0][1], 0.02);
}

/* Real scenes with alpha masks, instances and glass give identical results
 * on 1, 2 and 3 threads: the meshes' BVHs are built side by side and the
 * masks decoded side by side, and neither may change a sample. Showroom at
 * its camera, StainedGlassLamp framed, both at pre-pass scale 1 (masks
 * reduced once) and the default 0.25. */
static void threads_identical(void)
{
    const char *files[2] = {"Showroom/Showroom.gltf", "StainedGlassLamp/glTF/StainedGlassLamp.gltf"};
    const float scales[2] = {1, 0.25f};
    for (int f = 0; f < 2; f++)
        for (int s = 0; s < 2; s++) {
            texres_texture_result first[128];
            int count = 0;
            for (int threads = 1; threads <= 3; threads++) {
                char path[4096];
                snprintf(path, sizeof path, "%s/scenes/%s", test_shared_dir(), files[f]);
                texres_context_options co = {.threads = threads};
                texres_context *ctx;
                REQUIRE(texres_context_create(&co, &ctx) == TEXRES_OK);
                texres_scene *scene = NULL;
                REQUIRE(texres_scene_load(ctx, path, NULL, &scene) == TEXRES_OK);
                texres_view v = {.width = 960, .height = 540};
                texres_estimate_options o = {.prepass_scale = scales[s]};
                texres_estimate *est = NULL;
                REQUIRE(texres_estimate_run(scene, &v, 1, &o, &est) == TEXRES_OK);
                int n = texres_estimate_texture_count(est);
                REQUIRE(n <= 128);
                if (threads == 1)
                    count = n;
                CHECK_EQ_INT(n, count);
                int differ = 0;
                for (int t = 0; t < n && t < count; t++) {
                    texres_texture_result r;
                    texres_estimate_get(est, t, &r);
                    if (threads == 1) {
                        first[t] = r;
                        continue;
                    }
                    differ += r.samples != first[t].samples || r.density[0] != first[t].density[0] ||
                              r.density[1] != first[t].density[1] || r.chosen[0] != first[t].chosen[0] ||
                              r.chosen[1] != first[t].chosen[1];
                }
                if (differ)
                    fprintf(stderr, "%s scale %g: %d textures differ on %d threads\n", files[f], (double)scales[s],
                            differ, threads);
                CHECK_EQ_INT(differ, 0);
                texres_estimate_release(est);
                texres_scene_release(scene);
                texres_context_release(ctx);
            }
        }
}

/* Alpha masks kept with the scene change nothing: estimates at pre-pass
 * scales 1, 0.25, 1, 0.25 on one StainedGlassLamp scene (masks decoded at
 * one reduction, then another, then again) match a fresh scene's. */
static void masks_kept_identical(void)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/scenes/StainedGlassLamp/glTF/StainedGlassLamp.gltf", test_shared_dir());
    texres_context *ctx;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    texres_scene *kept = NULL;
    REQUIRE(texres_scene_load(ctx, path, NULL, &kept) == TEXRES_OK);
    const float scales[4] = {1, 0.25f, 1, 0.25f};
    for (int i = 0; i < 4; i++) {
        texres_scene *fresh = NULL;
        REQUIRE(texres_scene_load(ctx, path, NULL, &fresh) == TEXRES_OK);
        texres_view v = {.width = 960, .height = 540};
        texres_estimate_options o = {.prepass_scale = scales[i]};
        texres_estimate *a = NULL, *b = NULL;
        REQUIRE(texres_estimate_run(kept, &v, 1, &o, &a) == TEXRES_OK);
        REQUIRE(texres_estimate_run(fresh, &v, 1, &o, &b) == TEXRES_OK);
        int differ = 0, n = texres_estimate_texture_count(a);
        CHECK_EQ_INT(texres_estimate_texture_count(b), n);
        for (int t = 0; t < n; t++) {
            texres_texture_result ra, rb;
            texres_estimate_get(a, t, &ra);
            texres_estimate_get(b, t, &rb);
            differ += ra.samples != rb.samples || ra.density[0] != rb.density[0] || ra.density[1] != rb.density[1];
        }
        CHECK_EQ_INT(differ, 0);
        texres_estimate_release(a);
        texres_estimate_release(b);
        texres_scene_release(fresh);
    }
    texres_scene_release(kept);
    texres_context_release(ctx);
}

TEST_MAIN(TEST_CASE(damaged_helmet), TEST_CASE(flight_helmet), TEST_CASE(glass_broken_window),
          TEST_CASE(glass_hurricane), TEST_CASE(glass_vase_flowers), TEST_CASE(sheen_chair),
          TEST_CASE(stained_glass_lamp), TEST_CASE(toy_car_cameras), TEST_CASE(obj_damaged_helmet),
          TEST_CASE(obj_stained_glass_lamp), TEST_CASE(obj_matches_gltf), TEST_CASE(threads_identical),
          TEST_CASE(masks_kept_identical))
