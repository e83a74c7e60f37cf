/* Scenes and runs shared by the pre-pass benchmarks (prepass.c,
 * embree_bare.c): an instanced grid of a scene, the close view, and the CLI
 * timed end to end. Public API only. */
#ifndef TEXRES_BENCH_SCENE_H
#define TEXRES_BENCH_SCENE_H

#include "texres/texres.h"

#include "bench.h"

#include <math.h>
#include <spawn.h>
#include <sys/wait.h>

extern char **environ;

/* Adds grid copies of every instance so the scene has n*n times the triangles. */
static inline int bench_instance_grid(texres_scene *scene, int n)
{
    texres_scene_stats st;
    texres_scene_get_stats(scene, &st);
    float size = 0;
    for (int k = 0; k < 3; k++)
        size = fmaxf(size, st.bounds_max[k] - st.bounds_min[k]);
    float step = size * 1.1f;
    int base = st.instances;
    for (int gz = 0; gz < n; gz++)
        for (int gx = 0; gx < n; gx++) {
            if (!gx && !gz)
                continue;
            for (int i = 0; i < base; i++) {
                int mesh;
                float xf[16];
                texres_scene_get_instance(scene, i, &mesh, xf);
                xf[12] += gx * step;
                xf[14] -= gz * step;
                if (texres_scene_add_instance(scene, mesh, xf, NULL) != TEXRES_OK)
                    return -1;
            }
        }
    return 0;
}

/* A view close enough that the box [bmin, bmax] fills the frame: most rays hit. */
static inline texres_view bench_close_view(const float bmin[3], const float bmax[3], int w, int h)
{
    float c[3], ext = 0;
    for (int k = 0; k < 3; k++) {
        c[k] = 0.5f * (bmin[k] + bmax[k]);
        ext = fmaxf(ext, bmax[k] - bmin[k]);
    }
    float d = 0.35f * ext;
    texres_view v = {.width = w, .height = h, .kind = TEXRES_VIEW_LOOKAT};
    v.lookat = (texres_camera_desc){.position = {c[0], c[1] + 0.3f * d, c[2] + d}, .target = {c[0], c[1], c[2]}};
    return v;
}

/* Milliseconds of `cli estimate SCENE` at 1920x1080 (a cold process, output
 * discarded); -1 when it fails. */
static inline double bench_run_cli(const char *cli, const char *scene)
{
    char *argv[] = {(char *)cli, "estimate", (char *)scene, "--width", "1920", "--height", "1080", "--quiet", NULL};
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", 1, 0);
    pid_t pid;
    double t0 = bench_now_ms();
    int rc = posix_spawn(&pid, cli, &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0)
        return -1;
    int status;
    waitpid(pid, &status, 0);
    return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? bench_now_ms() - t0 : -1;
}

#endif
