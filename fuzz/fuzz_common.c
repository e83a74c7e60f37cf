/* fuzz.h: the context, the private folder and the small estimate every
 * target shares. */
#include "fuzz.h"

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static void quiet(void *user, texres_log_level level, const char *message)
{
    (void)user, (void)level, (void)message;
}

texres_context *fuzz_context(void) { return fuzz_context_truncated(0); }

texres_context *fuzz_context_truncated(int allow_truncated)
{
    texres_context_options o = {
        .allow_truncated = allow_truncated,
        .log = quiet,
        .log_level = TEXRES_LOG_DEBUG, /* formatted, then dropped: the formatting is code under test */
        .threads = 1,
        .limits = {.max_file_bytes = 64u << 20,
                   .max_image_side = 8192,
                   .max_image_texels = 1u << 24,
                   .max_triangles = 1u << 20,
                   .max_node_depth = 64,
                   .max_memory = 256u << 20}, /* the budget's refusals are code under test too */
    };
    texres_context *ctx = NULL;
    return texres_context_create(&o, &ctx) == TEXRES_OK ? ctx : NULL;
}

static char dir_path[256];

void fuzz_remove_tree(const char *dir)
{
    DIR *d = opendir(dir);
    if (d) {
        struct dirent *e;
        while ((e = readdir(d))) {
            if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
                continue;
            char p[1024];
            snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
            struct stat st;
            if (lstat(p, &st) == 0 && S_ISDIR(st.st_mode))
                fuzz_remove_tree(p);
            else
                unlink(p);
        }
        closedir(d);
    }
    rmdir(dir);
}

static void remove_dir(void) { fuzz_remove_tree(dir_path); }

const char *fuzz_dir(void)
{
    if (!dir_path[0]) {
        const char *t = getenv("TMPDIR");
        snprintf(dir_path, sizeof dir_path, "%.200s/texres-fuzz-XXXXXX", t && *t ? t : "/tmp");
        if (!mkdtemp(dir_path))
            abort();
        atexit(remove_dir);
    }
    return dir_path;
}

const char *fuzz_cache_dir(void)
{
    static char path[512];
    if (!path[0])
        snprintf(path, sizeof path, "%s/cache", fuzz_dir());
    return path;
}

const char *fuzz_write(const char *name, const uint8_t *data, size_t size)
{
    static char path[512];
    snprintf(path, sizeof path, "%s/%s", fuzz_dir(), name);
    FILE *f = fopen(path, "wb");
    if (!f)
        return NULL;
    size_t w = size ? fwrite(data, 1, size, f) : 0;
    if (fclose(f) != 0 || w != size)
        return NULL;
    return path;
}

void fuzz_estimate(texres_scene *scene, texres_estimate **out_est)
{
    if (out_est)
        *out_est = NULL;
    texres_view view = {.width = 64, .height = 36};
    /* The scene readers and the pre-pass are what this fuzzes: geometric
     * sizes read image headers only, so a real scene's textures are not
     * analyzed again for every mutant of its JSON (fuzz_bake feeds fuzzed
     * images through the content analysis). */
    texres_estimate_options eo = {.prepass_scale = 1, .size_mode = TEXRES_SIZE_GEOMETRIC};
    texres_estimate *est = NULL;
    if (texres_estimate_run(scene, &view, 1, &eo, &est) != TEXRES_OK)
        return;
    texres_scene_stats st;
    texres_scene_get_stats(scene, &st);
    for (int i = 0; i < st.textures; i++) {
        texres_texture_result r;
        texres_estimate_get(est, i, &r);
    }
    char path[512];
    snprintf(path, sizeof path, "%s/report.json", fuzz_dir());
    texres_estimate_save_report(est, path, NULL);
    unlink(path);
    if (out_est)
        *out_est = est;
    else
        texres_estimate_release(est);
}

int fuzz_load_estimate(const char *path)
{
    texres_context *ctx = fuzz_context();
    texres_scene *scene = NULL;
    if (ctx && texres_scene_load(ctx, path, NULL, &scene) == TEXRES_OK)
        fuzz_estimate(scene, NULL);
    texres_scene_release(scene);
    texres_context_release(ctx);
    return 0;
}
