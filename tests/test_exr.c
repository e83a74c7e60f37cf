/* OpenEXR in the bake: a float image survives encode/decode within half
 * precision (relative error 2^-11), and an EXR texture of a scene built
 * through the C API is baked EXR -> EXR at its chosen size. */
#include "fixture.h"

#include "image/decode.h"
#include "image/image.h"

static void roundtrip(void)
{
    texres_context *ctx;
    REQUIRE(texres_context_create(NULL, &ctx) == TEXRES_OK);
    texres__pixels px = {.width = 37, .height = 21, .channels = 4, .bytes_per_channel = 4};
    REQUIRE(texres__pixels_alloc(ctx, &px, "t") == TEXRES_OK);
    float *f = px.data;
    for (int i = 0; i < 37 * 21 * 4; i++)
        f[i] = (float)(0.01 + 3.0 * ((i * 7919) % 1000) / 1000.0); /* HDR values up to 3 */
    uint8_t *data = NULL;
    size_t size = 0;
    REQUIRE(texres__image_encode_exr(ctx, &px, "t.exr", &data, &size) == TEXRES_OK);
    texres__image_info info;
    REQUIRE(texres__image_probe(ctx, data, size, "t.exr", &info) == TEXRES_OK);
    CHECK_EQ_INT(info.format, TEXRES__IMAGE_EXR);
    CHECK_EQ_INT(info.width, 37);
    CHECK_EQ_INT(info.height, 21);
    texres__pixels back = {0};
    REQUIRE(texres__image_decode(ctx, data, size, "t.exr", &back) == TEXRES_OK);
    CHECK_EQ_INT(back.width, 37);
    CHECK_EQ_INT(back.channels, 4);
    CHECK_EQ_INT(back.bytes_per_channel, 4);
    double worst = 0;
    for (int i = 0; i < 37 * 21 * 4; i++) {
        double e = fabs(((float *)back.data)[i] - f[i]) / f[i];
        worst = e > worst ? e : worst;
    }
    CHECK(worst <= 1.0 / 2048); /* half: 11 significant bits */
    /* garbage is refused with the name in the message */
    uint8_t junk[64] = {0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0};
    texres__pixels bad = {0};
    CHECK(texres__image_decode(ctx, junk, sizeof junk, "junk.exr", &bad) != TEXRES_OK);
    CHECK(strstr(texres_context_error(ctx), "junk.exr") != NULL);
    texres__free(ctx, data);
    texres__pixels_free(ctx, &back);
    texres__pixels_free(ctx, &px);
    texres_context_release(ctx);
}

static void bake_exr_to_exr(void)
{
    fixture f = fixture_make(0);
    REQUIRE(f.scene);
    const char *dir = test_tmpdir();
    char src[512], out[512], baked[600];
    snprintf(src, sizeof src, "%s/hdr.exr", dir);
    snprintf(out, sizeof out, "%s/baked", dir);
    /* a 512x512 float texture on a quad covering ~100 pixels: it shrinks */
    texres__pixels px = {.width = 512, .height = 512, .channels = 4, .bytes_per_channel = 4};
    REQUIRE(texres__pixels_alloc(f.ctx, &px, "hdr") == TEXRES_OK);
    for (int i = 0; i < 512 * 512 * 4; i++)
        ((float *)px.data)[i] = (float)(1.0 + 0.5 * sin(i * 0.01));
    uint8_t *data = NULL;
    size_t size = 0;
    REQUIRE(texres__image_encode_exr(f.ctx, &px, src, &data, &size) == TEXRES_OK);
    FILE *fp = fopen(src, "wb");
    REQUIRE(fp);
    CHECK(fwrite(data, 1, size, fp) == size);
    fclose(fp);
    texres__free(f.ctx, data);
    texres__pixels_free(f.ctx, &px);
    texres_texture_desc td = {.name = "hdr.exr", .uri = src, .width = 512, .height = 512, .bytes_per_channel = 2};
    int t = -1;
    REQUIRE(texres_scene_add_texture(f.scene, &td, &t) == TEXRES_OK);
    add_screen_quad(&f, 4.0, 100, 0, 0, 1, 1, add_material(&f, t, TEXRES_KIND_EMISSIVE, NULL, 0, 0));
    texres_estimate_options o = {.prepass_scale = 0.5f};
    texres_estimate *est = NULL;
    REQUIRE(run(&f, &o, &est));
    texres_texture_result r = result_of(est, t);
    CHECK_EQ_INT(r.chosen[0], 128); /* 100 px needs 128 of 512 */
    texres_bake_options bo = {.out_dir = out};
    texres_bake_stats bs;
    REQUIRE(texres_bake(est, &bo, &bs) == TEXRES_OK);
    CHECK_EQ_INT(bs.images_resized, 1);
    CHECK_EQ_INT(bs.images_kept, 0);
    snprintf(baked, sizeof baked, "%s/hdr.exr", out);
    texres__image_info info;
    REQUIRE(texres__image_probe_file(f.ctx, baked, &info) == TEXRES_OK);
    CHECK_EQ_INT(info.format, TEXRES__IMAGE_EXR);
    CHECK_EQ_INT(info.width, r.chosen[0]);
    CHECK_EQ_INT(info.height, r.chosen[1]);
    texres_estimate_release(est);
    fixture_free(&f);
}

TEST_MAIN(TEST_CASE(roundtrip), TEST_CASE(bake_exr_to_exr))
