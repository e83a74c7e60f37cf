/* The bake of a tiny scene (one textured quad seen from the front) whose
 * base-colour image is the input, into a fresh folder removed afterwards:
 * probe, estimate, decode, resize, encode, report. */
#include "fuzz.h"
#include "image/image.h"

#include <stdio.h>
#include <string.h>
#include <unistd.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    texres_context *ctx = fuzz_context();
    if (!ctx)
        return 0;
    texres__image_info info;
    texres_scene *scene = NULL;
    texres_estimate *est = NULL;
    static const char *const ext[] = {"img", "png", "jpg", "webp", "exr", "ktx2"};
    char name[32];
    if (texres__image_probe(ctx, data, size, "fuzz", &info) != TEXRES_OK || info.width > 1024 ||
        info.height > 1024)
        goto done;
    snprintf(name, sizeof name, "in.%s", ext[info.format]);
    const char *path = fuzz_write(name, data, size);
    if (!path || texres_scene_create(ctx, &scene) != TEXRES_OK)
        goto done;
    texres_texture_desc td = {.source = TEXRES_SOURCE_IMAGE, .name = name, .uri = path, .width = info.width,
                              .height = info.height, .bytes_per_channel = info.bytes_per_channel};
    int tex = -1, mat = -1, mesh = -1;
    texres_material_desc md = {.metallic = 0, .roughness = 1, .slot_count = 1};
    md.slots[0] = (texres_texture_slot){.texture = 0, .kind = TEXRES_KIND_BASE_COLOR};
    float pos[12] = {-1, -1, -3, 1, -1, -3, 1, 1, -3, -1, 1, -3}, uv[8] = {0, 1, 1, 1, 1, 0, 0, 0};
    uint32_t idx[6] = {0, 1, 2, 0, 2, 3};
    texres_mesh_desc m = {.vertex_count = 4, .positions = pos, .uvs = {uv}, .index_count = 6, .indices = idx};
    if (texres_scene_add_texture(scene, &td, &tex) != TEXRES_OK ||
        texres_scene_add_material(scene, &md, &mat) != TEXRES_OK)
        goto done;
    m.material = mat;
    if (texres_scene_add_mesh(scene, &m, &mesh) != TEXRES_OK ||
        texres_scene_add_instance(scene, mesh, NULL, NULL) != TEXRES_OK)
        goto done;
    texres_view view = {.width = 48, .height = 48, .kind = TEXRES_VIEW_LOOKAT,
                        .lookat = {.position = {0, 0, 0}, .target = {0, 0, -1}, .up = {0, 1, 0}, .yfov = 1.2f}};
    texres_estimate_options eo = {.prepass_scale = 1, .cache_dir = fuzz_cache_dir()};
    if (texres_estimate_run(scene, &view, 1, &eo, &est) != TEXRES_OK)
        goto done;
    char out[512];
    snprintf(out, sizeof out, "%s/baked", fuzz_dir());
    texres_bake_options bo = {.out_dir = out, .force = 1};
    texres_bake(est, &bo, NULL);
    fuzz_remove_tree(out);
done:
    texres_estimate_release(est);
    texres_scene_release(scene);
    texres_context_release(ctx);
    for (int i = 0; i < 6; i++) {
        char p[512];
        snprintf(p, sizeof p, "%s/in.%s", fuzz_dir(), ext[i]);
        unlink(p);
    }
    return 0;
}
