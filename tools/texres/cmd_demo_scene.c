/* texres demo-scene DIR: writes the built-in default scene (one generated
 * PNG per object, then the scene built through the public API and written
 * by texres_scene_save: glTF 2.0 text and one binary buffer) for trying the
 * estimator.
 * The objects sit at clearly different distances from the file's camera, so
 * each texture gets a different size, and one texture is on an object behind
 * the camera so "unseen" shows up. Every file goes through a temporary name
 * and a rename, so an interrupted run leaves no half-written file. */
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#define DEMO_DEFAULT_SIZE 2048
#define DEMO_MAX_SIZE 16384

/* printf format: DEMO_DEFAULT_SIZE, DEMO_MAX_SIZE */
static const char usage[] =
    "usage: texres demo-scene [-o] DIR [--texture-size SIDE] [--procedural] [--force]\n"
    "\n"
    "Writes the built-in demo scene: DIR/demo.gltf, DIR/demo.bin and one\n"
    "generated NxN PNG per object in DIR/textures/. The camera is the file's\n"
    "camera (16:9). DIR is created if missing; a non-empty DIR is refused\n"
    "unless --force is given.\n"
    "\n"
    "  -o, --output DIR   the folder to write (or DIR alone)\n"
    "  --texture-size SIDE  side of every texture in pixels (default %d, 8..%d)\n"
    "  --procedural       make every texture but the normal map procedural (glTF image\n"
    "                     extras.texres: a built-in generator, its parameters and N as\n"
    "                     the reference size), with a small preview PNG as its uri\n"
    "  --force            write into a non-empty DIR (existing files are replaced)\n"
    "  --help             this text\n";

/* ------------------------------------------------------------------ textures */

typedef enum pattern {
    PAT_GROUND_CHECKER,
    PAT_NEAR_RINGS,
    PAT_BOX_GRID,
    PAT_BOX_BUMPS_NORMAL,
    PAT_FAR_CHECKER,
    PAT_WALL_GRADIENT,
    PAT_HIDDEN_STRIPES,
} pattern;

typedef struct demo_image {
    const char *name; /* file is textures/<name>.png */
    pattern pat;
    /* With --procedural: the built-in generator and its parameters (JSON
     * object text and the same as key/value pairs), or NULL to stay an image. */
    const char *generator;
    const char *params_json;
    texres_param params[4];
} demo_image;

static const demo_image demo_images[] = {
    {"ground_checker", PAT_GROUND_CHECKER, "bricks", "{\"rows\": \"16\", \"columns\": \"8\"}",
     {{"rows", "16"}, {"columns", "8"}}},
    {"near_rings", PAT_NEAR_RINGS, "marble", "{\"stripes\": \"4\"}", {{"stripes", "4"}}},
    {"box5_grid", PAT_BOX_GRID, "wood", "{\"rings\": \"12\"}", {{"rings", "12"}}},
    {"box5_normal", PAT_BOX_BUMPS_NORMAL, NULL, NULL, {{0}}},
    {"box15_checker", PAT_FAR_CHECKER, "cellular", "{\"scale\": \"12\", \"mode\": \"edges\"}",
     {{"scale", "12"}, {"mode", "edges"}}},
    {"wall_gradient", PAT_WALL_GRADIENT, "noise", "{\"scale\": \"6\", \"color0\": \"0.2,0.3,0.5\"}",
     {{"scale", "6"}, {"color0", "0.2,0.3,0.5"}}},
    {"hidden_unused", PAT_HIDDEN_STRIPES, "checker", "{\"scale\": \"16\"}", {{"scale", "16"}}},
};

/* Size of the preview image a procedural texture's uri points at (a
 * renderer without texres shows it; the bake replaces it). */
#define DEMO_PREVIEW_SIZE 64

static int param_count(const demo_image *im)
{
    int n = 0;
    while (n < 4 && im->params[n].key)
        n++;
    return n;
}
#define DEMO_IMAGE_COUNT (int)(sizeof demo_images / sizeof demo_images[0])

static uint8_t to_byte(double v)
{
    if (!(v > 0))
        return 0;
    if (v >= 1)
        return 255;
    return (uint8_t)(v * 255.0 + 0.5);
}

static void put_rgb(uint8_t *p, double r, double g, double b)
{
    p[0] = to_byte(r);
    p[1] = to_byte(g);
    p[2] = to_byte(b);
}

/* Hue in [0,1) to a saturated RGB colour. */
static void hue_rgb(double h, double out[3])
{
    h = (h - floor(h)) * 6.0;
    int i = (int)h;
    double f = h - i;
    double t[6][3] = {{1, f, 0}, {1 - f, 1, 0}, {0, 1, f}, {0, 1 - f, 1}, {f, 0, 1}, {1, 0, 1 - f}};
    memcpy(out, t[i % 6], sizeof t[0]);
}

/* Fills an n x n RGB image; every pattern is defined in units of the image
 * side, so it looks the same at any --texture-size. */
static void generate(pattern pat, int n, uint8_t *px)
{
    for (int y = 0; y < n; y++) {
        for (int x = 0; x < n; x++) {
            uint8_t *p = px + ((size_t)y * (size_t)n + (size_t)x) * 3;
            double u = (x + 0.5) / n, v = (y + 0.5) / n; /* [0,1) */
            switch (pat) {
            case PAT_GROUND_CHECKER: {
                /* 16 x 16 squares, with a dark seam at the tile border so the
                 * 8 x 8 repeats on the ground can be counted. */
                int cx = (int)(u * 16), cy = (int)(v * 16);
                double base = ((cx + cy) & 1) ? 0.78 : 0.42;
                double e = fmax(0.004, 1.0 / n); /* at least a pixel wide */
                double seam = (u < e || u > 1 - e || v < e || v > 1 - e) ? 0.3 : 1.0;
                put_rgb(p, base * 0.92 * seam, base * seam, base * 0.85 * seam);
                break;
            }
            case PAT_NEAR_RINGS: {
                double dx = u - 0.5, dy = v - 0.5;
                double r = sqrt(dx * dx + dy * dy);
                double w = 0.5 + 0.5 * cos(r * 2.0 * 3.14159265358979 * 24.0);
                put_rgb(p, 0.95 * w + 0.1 * (1 - w), 0.55 * w + 0.3 * (1 - w), 0.15 * w + 0.8 * (1 - w));
                break;
            }
            case PAT_BOX_GRID: {
                double fu = u * 16 - floor(u * 16), fv = v * 16 - floor(v * 16);
                double t = fmax(0.06, 16.0 / n); /* at least a pixel wide */
                bool line = fu < t || fu > 1 - t || fv < t || fv > 1 - t;
                if (line)
                    put_rgb(p, 0.08, 0.12, 0.35);
                else
                    put_rgb(p, 0.75 + 0.2 * u, 0.85, 0.95 - 0.2 * v);
                break;
            }
            case PAT_BOX_BUMPS_NORMAL: {
                /* 8 x 8 hemispherical bumps: height h = sqrt(1 - r^2) inside
                 * each cell's circle; tangent-space normal (-dh/du, -dh/dv, 1). */
                double fu = u * 8 - floor(u * 8) - 0.5, fv = v * 8 - floor(v * 8) - 0.5;
                double r2 = (fu * fu + fv * fv) / (0.4 * 0.4);
                double nx = 0, ny = 0, nz = 1;
                if (r2 < 0.98) {
                    double h = sqrt(1 - r2);
                    nx = fu / (0.4 * h) * 0.5;
                    ny = -fv / (0.4 * h) * 0.5; /* image rows go down, +v of the normal goes up */
                    double len = sqrt(nx * nx + ny * ny + 1);
                    nx /= len;
                    ny /= len;
                    nz = 1 / len;
                }
                put_rgb(p, nx * 0.5 + 0.5, ny * 0.5 + 0.5, nz * 0.5 + 0.5);
                break;
            }
            case PAT_FAR_CHECKER: {
                int cx = (int)(u * 8), cy = (int)(v * 8);
                if ((cx + cy) & 1)
                    put_rgb(p, 0.85, 0.12, 0.1);
                else
                    put_rgb(p, 0.98, 0.85, 0.2);
                break;
            }
            case PAT_WALL_GRADIENT: {
                double c[3];
                hue_rgb(u, c);
                double shade = 1.0 - 0.6 * v;
                double stripe = (u * 64 - floor(u * 64)) < fmax(0.1, 64.0 / n) ? 0.55 : 1.0;
                put_rgb(p, c[0] * shade * stripe, c[1] * shade * stripe, c[2] * shade * stripe);
                break;
            }
            case PAT_HIDDEN_STRIPES: {
                double d = (u + v) * 12;
                bool on = d - floor(d) < 0.5;
                put_rgb(p, on ? 0.9 : 0.05, on ? 0.1 : 0.05, on ? 0.8 : 0.05);
                break;
            }
            }
        }
    }
}

/* ------------------------------------------------------------------ geometry */

#define GEOM_MAX_VERTS 24
#define GEOM_MAX_INDICES 36

typedef struct geom {
    int nv, ni;
    float pos[GEOM_MAX_VERTS * 3], nrm[GEOM_MAX_VERTS * 3], uv[GEOM_MAX_VERTS * 2];
    float tan[GEOM_MAX_VERTS * 4]; /* xyz along +u, w = +1: glTF's bitangent cross(n, t) points to -v */
    uint16_t idx[GEOM_MAX_INDICES];
} geom;

/* A parallelogram o, o+du, o+du+dv, o+dv, front side along du x dv, with UV
 * (0,0) at the top-left corner (o+dv), u along du, v against dv, repeated
 * us x vs times. */
static void geom_quad(geom *g, const float o[3], const float du[3], const float dv[3], float us, float vs)
{
    float n[3] = {du[1] * dv[2] - du[2] * dv[1], du[2] * dv[0] - du[0] * dv[2], du[0] * dv[1] - du[1] * dv[0]};
    float len = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    float tl = sqrtf(du[0] * du[0] + du[1] * du[1] + du[2] * du[2]);
    for (int k = 0; k < 3; k++)
        n[k] /= len;
    static const float cu[4] = {0, 1, 1, 0}, cv[4] = {0, 0, 1, 1};
    int base = g->nv;
    for (int c = 0; c < 4; c++) {
        float *p = &g->pos[g->nv * 3];
        for (int k = 0; k < 3; k++) {
            p[k] = o[k] + cu[c] * du[k] + cv[c] * dv[k];
            g->nrm[g->nv * 3 + k] = n[k];
            g->tan[g->nv * 4 + k] = du[k] / tl;
        }
        g->tan[g->nv * 4 + 3] = 1;
        g->uv[g->nv * 2 + 0] = cu[c] * us;
        g->uv[g->nv * 2 + 1] = (1 - cv[c]) * vs;
        g->nv++;
    }
    static const int tri[6] = {0, 1, 2, 0, 2, 3};
    for (int k = 0; k < 6; k++)
        g->idx[g->ni++] = (uint16_t)(base + tri[k]);
}

/* An axis-aligned cube of side s centred at the origin, each face with the
 * whole texture. */
static void geom_box(geom *g, float s)
{
    float h = s / 2;
    const float faces[6][3][3] = {
        {{h, -h, h}, {0, 0, -s}, {0, s, 0}},   /* +X */
        {{-h, -h, -h}, {0, 0, s}, {0, s, 0}},  /* -X */
        {{-h, h, h}, {s, 0, 0}, {0, 0, -s}},   /* +Y */
        {{-h, -h, -h}, {s, 0, 0}, {0, 0, s}},  /* -Y */
        {{-h, -h, h}, {s, 0, 0}, {0, s, 0}},   /* +Z */
        {{h, -h, -h}, {-s, 0, 0}, {0, s, 0}},  /* -Z */
    };
    for (int f = 0; f < 6; f++)
        geom_quad(g, faces[f][0], faces[f][1], faces[f][2], 1, 1);
}

typedef struct demo_object {
    const char *name;
    float translation[3];
    float rotation[4];            /* quaternion x, y, z, w */
    int base_image;               /* index in demo_images */
    int normal_image;             /* or -1 */
    float roughness;
} demo_object;

/* Camera at eye height looking down -Z, pitched 8 degrees down. */
#define CAM_HEIGHT 1.6f
#define CAM_PITCH_DEG (-8.0)
#define CAM_YFOV 0.8726646 /* 50 degrees */
#define CAM_ASPECT (16.0 / 9.0)

enum { OBJ_GROUND, OBJ_NEAR, OBJ_BOX5, OBJ_BOX15, OBJ_WALL, OBJ_HIDDEN, OBJ_COUNT };

static void build_geometry(geom g[OBJ_COUNT], demo_object obj[OBJ_COUNT])
{
    memset(g, 0, sizeof(geom) * OBJ_COUNT);
    /* Ground: 40 x 40 m from just under the camera to the wall, the texture
     * repeated 8 x 8 (5 m tiles), seen at a grazing angle far away. */
    geom_quad(&g[OBJ_GROUND], (const float[3]){-20, 0, 0.5f}, (const float[3]){40, 0, 0},
              (const float[3]){0, 0, -40}, 8, 8);
    /* Near: a 0.8 m square 1.5 m in front, to the left: a large part of the view. */
    geom_quad(&g[OBJ_NEAR], (const float[3]){-1.2f, 0.95f, -1.5f}, (const float[3]){0.8f, 0, 0},
              (const float[3]){0, 0.8f, 0}, 1, 1);
    geom_box(&g[OBJ_BOX5], 1.0f);
    geom_box(&g[OBJ_BOX15], 2.0f);
    /* Backdrop: 80 x 30 m at 40 m, wider than the view there. */
    geom_quad(&g[OBJ_WALL], (const float[3]){-40, 0, -40}, (const float[3]){80, 0, 0}, (const float[3]){0, 30, 0}, 1,
              1);
    geom_box(&g[OBJ_HIDDEN], 1.0f);

    const float s15 = (float)sin(15.0 * 3.14159265358979 / 180.0), c15 = (float)cos(15.0 * 3.14159265358979 / 180.0);
    const demo_object o[OBJ_COUNT] = {
        [OBJ_GROUND] = {"ground", {0, 0, 0}, {0, 0, 0, 1}, 0, -1, 0.9f},
        [OBJ_NEAR] = {"near_quad", {0, 0, 0}, {0, 0, 0, 1}, 1, -1, 0.6f},
        [OBJ_BOX5] = {"box_5m", {1.0f, 0.5f, -5.0f}, {0, s15, 0, c15}, 2, 3, 0.5f},
        [OBJ_BOX15] = {"box_15m", {-1.0f, 1.0f, -15.0f}, {0, 0, 0, 1}, 4, -1, 0.5f},
        [OBJ_WALL] = {"wall_40m", {0, 0, 0}, {0, 0, 0, 1}, 5, -1, 0.9f},
        /* Behind the camera: its texture is in the scene but never seen. */
        [OBJ_HIDDEN] = {"hidden_box_behind_camera", {0, 1.0f, 6.0f}, {0, 0, 0, 1}, 6, -1, 0.5f},
    };
    memcpy(obj, o, sizeof o);
}

/* ------------------------------------------------------------------ files */

static char *join(const char *a, const char *b)
{
    size_t n = strlen(a) + strlen(b) + 2;
    char *s = malloc(n);
    if (s)
        snprintf(s, n, "%s/%s", a, b);
    return s;
}

/* mkdir -p; 0 or errno. */
static int make_dirs(const char *path)
{
    char *p = malloc(strlen(path) + 1);
    if (!p)
        return ENOMEM;
    strcpy(p, path);
    int rc = 0;
    for (char *c = p + 1;; c++) {
        if (*c == '/' || *c == '\0') {
            char saved = *c;
            *c = '\0';
            if (mkdir(p, 0777) != 0 && errno != EEXIST) {
                rc = errno;
                break;
            }
            struct stat st;
            if (stat(p, &st) != 0 || !S_ISDIR(st.st_mode)) {
                rc = ENOTDIR;
                break;
            }
            *c = saved;
            if (saved == '\0')
                break;
        }
    }
    free(p);
    return rc;
}

/* 1 when dir holds anything, 0 when empty, -1 on error (errno set). */
static int dir_has_entries(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        return -1;
    int any = 0;
    struct dirent *e;
    while (!any && (e = readdir(d)) != NULL)
        any = strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0;
    closedir(d);
    return any;
}

/* ------------------------------------------------------------------ the scene */

/* Column-major matrix of a translation and a unit quaternion (x, y, z, w). */
static void trs_matrix(const float t[3], const float q[4], float m[16])
{
    float x = q[0], y = q[1], z = q[2], w = q[3];
    const float r[9] = {1 - 2 * (y * y + z * z), 2 * (x * y + z * w),     2 * (x * z - y * w),
                        2 * (x * y - z * w),     1 - 2 * (x * x + z * z), 2 * (y * z + x * w),
                        2 * (x * z + y * w),     2 * (y * z - x * w),     1 - 2 * (x * x + y * y)};
    for (int c = 0; c < 3; c++) {
        for (int k = 0; k < 3; k++)
            m[c * 4 + k] = r[c * 3 + k];
        m[c * 4 + 3] = 0;
    }
    m[12] = t[0], m[13] = t[1], m[14] = t[2], m[15] = 1;
}

/* Builds the scene through the public API and writes it with
 * texres_scene_save: the images are the PNGs in DIR/textures (procedural
 * ones as built-in generators with their preview as uri). */
static texres_result save_scene(texres_context *ctx, const char *dir, const char *path, const geom g[OBJ_COUNT],
                                const demo_object obj[OBJ_COUNT], int texture_size, bool procedural)
{
    texres_scene *scene = NULL;
    texres_result r = texres_scene_create(ctx, &scene);
    char *files[DEMO_IMAGE_COUNT] = {0}, uris[DEMO_IMAGE_COUNT][96];
    const char *uri_list[DEMO_IMAGE_COUNT];
    for (int i = 0; i < DEMO_IMAGE_COUNT && r == TEXRES_OK; i++) {
        const demo_image *im = &demo_images[i];
        snprintf(uris[i], sizeof uris[i], "textures/%s.png", im->name);
        uri_list[i] = uris[i];
        if (!(files[i] = join(dir, uris[i]))) {
            r = TEXRES_ERROR_OUT_OF_MEMORY;
            break;
        }
        texres_texture_desc td = {.name = im->name, .uri = files[i], .width = texture_size, .height = texture_size};
        if (procedural && im->generator) {
            td.source = TEXRES_SOURCE_PROCEDURAL;
            td.generator = im->generator;
            td.params = im->params;
            td.param_count = param_count(im);
            td.channels = 4;
        }
        r = texres_scene_add_texture(scene, &td, NULL);
    }
    for (int m = 0; m < OBJ_COUNT && r == TEXRES_OK; m++) {
        const geom *q = &g[m];
        texres_material_desc md = {.name = obj[m].name, .base_color = {1, 1, 1, 1}, .metallic = 0,
                                   .roughness = obj[m].roughness, .slot_count = 1};
        md.slots[0] = (texres_texture_slot){.texture = obj[m].base_image, .kind = TEXRES_KIND_BASE_COLOR};
        if (obj[m].normal_image >= 0)
            md.slots[md.slot_count++] =
                (texres_texture_slot){.texture = obj[m].normal_image, .kind = TEXRES_KIND_NORMAL};
        int mat = -1, mesh = -1;
        if ((r = texres_scene_add_material(scene, &md, &mat)) != TEXRES_OK)
            break;
        uint32_t idx[GEOM_MAX_INDICES];
        for (int k = 0; k < q->ni; k++)
            idx[k] = q->idx[k];
        texres_mesh_desc mesh_desc = {.name = obj[m].name, .vertex_count = (uint32_t)q->nv, .positions = q->pos,
                                      .normals = q->nrm, .uvs = {q->uv}, .index_count = (uint32_t)q->ni,
                                      .indices = idx, .material = mat};
        if ((r = texres_scene_add_mesh(scene, &mesh_desc, &mesh)) != TEXRES_OK)
            break;
        float xf[16];
        trs_matrix(obj[m].translation, obj[m].rotation, xf);
        r = texres_scene_add_instance(scene, mesh, xf, NULL);
    }
    if (r == TEXRES_OK) {
        /* at eye height looking down -Z, pitched CAM_PITCH_DEG */
        double pitch = CAM_PITCH_DEG * 3.14159265358979 / 180.0;
        texres_camera_desc cd = {.name = "main",
                                 .position = {0, CAM_HEIGHT, 0},
                                 .target = {0, (float)(CAM_HEIGHT + sin(pitch)), (float)-cos(pitch)},
                                 .up = {0, 1, 0},
                                 .yfov = (float)CAM_YFOV};
        r = texres_scene_add_camera(scene, &cd, NULL);
    }
    if (r == TEXRES_OK) {
        texres_scene_save_options so = {.image_uris = uri_list, .image_uri_count = DEMO_IMAGE_COUNT};
        r = texres_scene_save(scene, path, &so);
    }
    for (int i = 0; i < DEMO_IMAGE_COUNT; i++)
        free(files[i]);
    texres_scene_release(scene);
    return r;
}

/* ------------------------------------------------------------------ command */

int texres_cmd_demo_scene(int argc, char **argv)
{
    const char *dir = NULL;
    long size = DEMO_DEFAULT_SIZE;
    bool force = false, procedural = false;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            cli_help(stdout, usage, DEMO_DEFAULT_SIZE, DEMO_MAX_SIZE);
            fprintf(stdout, "\n%s", cli_exit_help);
            return CLI_EXIT_OK;
        } else if (strcmp(a, "--texture-size") == 0) {
            if (i + 1 >= argc)
                return cli_fail(CLI_EXIT_USAGE, "demo-scene: --texture-size needs a value");
            if (!cli_parse_int(argv[++i], 8, DEMO_MAX_SIZE, &size))
                return cli_fail(CLI_EXIT_USAGE, "demo-scene: --texture-size %s: expected an integer in 8..%d",
                                argv[i], DEMO_MAX_SIZE);
        } else if (strcmp(a, "--force") == 0) {
            force = true;
        } else if (strcmp(a, "--procedural") == 0) {
            procedural = true;
        } else if (strcmp(a, "-o") == 0 || strcmp(a, "--output") == 0) {
            const char *v = cli_take_value(argc, argv, &i);
            if (!v)
                return CLI_EXIT_USAGE;
            if (dir)
                return cli_usage("one DIR expected, got %s and %s", dir, v);
            dir = v;
        } else if (a[0] == '-' && a[1] != '\0') {
            return cli_unknown(a);
        } else if (!dir) {
            dir = a;
        } else {
            return cli_fail(CLI_EXIT_USAGE, "demo-scene: one DIR expected, got %s and %s", dir, a);
        }
    }
    if (!dir)
        return cli_usage("no output folder (-o DIR)");
    int checked = cli_check_output_dir("--output", dir, true, true);
    if (checked != CLI_EXIT_OK)
        return checked;

    struct stat st;
    if (stat(dir, &st) == 0) {
        if (!S_ISDIR(st.st_mode))
            return cli_fail(CLI_EXIT_INPUT, "%s: exists and is not a directory", dir);
        int any = dir_has_entries(dir);
        if (any < 0)
            return cli_fail(CLI_EXIT_INPUT, "%s: %s", dir, strerror(errno));
        if (any && !force)
            return cli_fail(CLI_EXIT_INPUT, "%s: directory is not empty (use --force to write into it)", dir);
    }

    int code = CLI_EXIT_INPUT;
    texres_context *ctx = NULL;
    uint8_t *pixels = NULL;
    char *texdir = NULL, *path = NULL;
    geom *g = NULL;
    demo_object obj[OBJ_COUNT];
    int e;

    if ((e = make_dirs(dir)) != 0) {
        code = cli_fail(CLI_EXIT_INPUT, "%s: cannot create: %s", dir, strerror(e));
        goto done;
    }
    texdir = join(dir, "textures");
    g = calloc(OBJ_COUNT, sizeof *g);
    pixels = malloc((size_t)size * (size_t)size * 3);
    if (!texdir || !g || !pixels) {
        code = cli_fail(CLI_EXIT_INPUT, "%s: out of memory", dir);
        goto done;
    }
    if ((e = make_dirs(texdir)) != 0) {
        code = cli_fail(CLI_EXIT_INPUT, "%s: cannot create: %s", texdir, strerror(e));
        goto done;
    }
    if (cli_context_create(&ctx) != TEXRES_OK) {
        code = cli_fail(CLI_EXIT_INPUT, "%s: cannot create a texres context", dir);
        goto done;
    }

    for (int i = 0; i < DEMO_IMAGE_COUNT; i++) {
        char file[128];
        snprintf(file, sizeof file, "textures/%s.png", demo_images[i].name);
        free(path);
        path = join(dir, file);
        if (!path) {
            code = cli_fail(CLI_EXIT_INPUT, "%s: out of memory", dir);
            goto done;
        }
        const demo_image *im = &demo_images[i];
        int side = (int)size;
        if (procedural && im->generator) {
            /* only a small preview on disk: the bake synthesizes the texture */
            side = size < DEMO_PREVIEW_SIZE ? (int)size : DEMO_PREVIEW_SIZE;
            float rgb[DEMO_PREVIEW_SIZE * DEMO_PREVIEW_SIZE * 3];
            if (texres_synth_run(ctx, im->generator, im->params, param_count(im), side, side, 3, rgb) != TEXRES_OK) {
                code = cli_fail_ctx(ctx);
                goto done;
            }
            for (int k = 0; k < side * side * 3; k++)
                pixels[k] = to_byte(rgb[k]);
        } else {
            generate(im->pat, side, pixels);
        }
        texres_image img = {.width = side, .height = side, .channels = 3, .pixels = pixels};
        if (texres_image_save_png(ctx, path, &img) != TEXRES_OK) {
            code = cli_fail_ctx(ctx);
            goto done;
        }
        if (procedural && im->generator)
            printf("wrote %s (preview of procedural %s, %ldx%ld reference)\n", path, im->generator, size, size);
        else
            printf("wrote %s (%ldx%ld)\n", path, size, size);
    }

    build_geometry(g, obj);
    free(path);
    path = join(dir, "demo.gltf");
    if (!path) {
        code = cli_fail(CLI_EXIT_INPUT, "%s: out of memory", dir);
        goto done;
    }
    if (save_scene(ctx, dir, path, g, obj, (int)size, procedural) != TEXRES_OK) {
        code = cli_fail_ctx(ctx);
        goto done;
    }
    printf("wrote %s (%d objects, %d textures of %ldx%ld, camera \"main\")\n", path, OBJ_COUNT, DEMO_IMAGE_COUNT, size,
           size);
    code = CLI_EXIT_OK;

done:
    texres_context_release(ctx);
    free(g);
    free(pixels);
    free(path);
    free(texdir);
    return code;
}
