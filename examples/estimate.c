/* The README's example as a whole program: load a scene, estimate the size
 * every texture needs for a 1920x1080 render from the file's first camera,
 * print them. Built against the installed library by the install test
 * (tests/install_example.sh) through pkg-config and through find_package.
 * Usage: estimate SCENE.gltf */
#include <texres/texres.h>

#include <stdio.h>

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: %s SCENE.gltf\n", argv[0]);
        return 2;
    }
    texres_context *ctx;
    texres_scene *scene;
    texres_estimate *est;
    if (texres_context_create(NULL, &ctx) != TEXRES_OK)
        return 1;
    printf("texres %s\n", texres_version());
    if (texres_scene_load(ctx, argv[1], NULL, &scene) != TEXRES_OK) {
        fprintf(stderr, "texres: %s\n", texres_context_error(ctx));
        texres_context_release(ctx);
        return 1;
    }
    texres_view view = {.width = 1920, .height = 1080}; /* the file's first camera */
    if (texres_estimate_run(scene, &view, 1, NULL, &est) != TEXRES_OK) { /* zeroed options = defaults */
        fprintf(stderr, "texres: %s\n", texres_context_error(ctx));
        texres_scene_release(scene);
        texres_context_release(ctx);
        return 1;
    }
    for (int i = 0; i < texres_estimate_texture_count(est); i++) {
        texres_texture_result r;
        texres_estimate_get(est, i, &r);
        printf("%s: %dx%d -> %dx%d\n", r.name, r.original[0], r.original[1], r.chosen[0], r.chosen[1]);
    }
    texres_estimate_release(est);
    texres_scene_release(scene);
    texres_context_release(ctx);
    return 0;
}
