/* The table of option defaults (texres_option_get): each entry is what the
 * library's own resolver (or the constant it resolves a zero to) makes of a
 * zeroed struct, formatted when asked, so the table cannot disagree with
 * what a run uses. No state: every call builds the table again (a few
 * microseconds). */
#include "../estimate/estimate.h"
#include "../render/render.h"
#include "core.h"

#include <stdio.h>
#include <string.h>

#define MAX_OPTIONS 96

typedef struct table {
    int n;
    texres_option_info e[MAX_OPTIONS];
} table;

static void put(table *t, const char *name, const char *help, const char *fmt, ...) TEXRES__PRINTF(4, 5);
static void put(table *t, const char *name, const char *help, const char *fmt, ...)
{
    if (t->n >= MAX_OPTIONS)
        return; /* option_table's count check in the tests (defaults::table) catches it */
    texres_option_info *e = &t->e[t->n++];
    e->name = name;
    e->help = help;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e->default_value, sizeof e->default_value, fmt, ap);
    va_end(ap);
}

/* The enum names the CLI and the report use. */
static const char *method_name(texres_method m) { return m == TEXRES_METHOD_RASTER ? "raster" : "raytrace"; }
static const char *filter_name(texres_filter f) { return f == TEXRES_FILTER_ISOTROPIC ? "isotropic" : "anisotropic"; }
static const char *round_name(texres_round r)
{
    static const char *const names[] = {"", "mip", "pow2", "mult4", "exact"};
    return (unsigned)r < 5 ? names[r] : "";
}
static const char *unseen_name(texres_unseen u)
{
    static const char *const names[] = {"", "keep", "min", "cap"};
    return (unsigned)u < 4 ? names[u] : "";
}
static const char *mirrors_name(texres_raster_mirrors m)
{
    static const char *const names[] = {"", "footprint", "cap", "off"};
    return (unsigned)m < 4 ? names[m] : "";
}
static const char *renderer_name(texres_renderer_profile r) { return r == TEXRES_RENDERER_POINT ? "point" : "mipmap"; }
static const char *render_filter_name(texres_render_filter f)
{
    static const char *const names[] = {"", "anisotropic", "trilinear", "nearest"};
    return (unsigned)f < 4 ? names[f] : "";
}

/* "0" when every kind's bias is 0, else "kind=levels,..." of the others. */
static void bias_text(const texres_estimate_options *o, char *buf, size_t n)
{
    buf[0] = 0;
    for (int k = 0; k < TEXRES_KIND_COUNT; k++)
        if (o->bias[k] != 0) {
            size_t at = strlen(buf);
            snprintf(buf + at, n - at, "%s%s=%g", at ? "," : "", texres_kind_name((texres_kind)k), (double)o->bias[k]);
        }
    if (!buf[0])
        snprintf(buf, n, "0");
}

static void build(table *t)
{
    t->n = 0;
    put(t, "context.threads", "worker threads", "all cores");
    texres_limits lim = {0};
    texres__limits_resolve(&lim);
    put(t, "limits.max_file_bytes", "largest scene or buffer file read, bytes", "%llu",
        (unsigned long long)lim.max_file_bytes);
    put(t, "limits.max_image_side", "texels", "%u", lim.max_image_side);
    put(t, "limits.max_image_texels", "texels (width x height)", "%llu", (unsigned long long)lim.max_image_texels);
    put(t, "limits.max_triangles", "triangles over all meshes", "%llu", (unsigned long long)lim.max_triangles);
    put(t, "limits.max_node_depth", "glTF node nesting", "%u", lim.max_node_depth);
    put(t, "limits.max_memory", "bytes of decoded pixels and geometry in a run (half of this machine's memory)",
        "%llu", (unsigned long long)lim.max_memory);

    put(t, "view.width", "final render width, pixels", "%d", TEXRES__DEFAULT_WIDTH);
    put(t, "view.height", "final render height, pixels", "%d", TEXRES__DEFAULT_HEIGHT);
    put(t, "camera.yfov", "vertical field of view, radians", "%g", (double)TEXRES__DEFAULT_YFOV);
    put(t, "camera.up", "up vector", "0,1,0");
    put(t, "frames.fps", "frames per second when frames is 0", "%d", TEXRES__DEFAULT_FPS);
    put(t, "orbit.count", "views", "%d", TEXRES__DEFAULT_ORBIT_COUNT);
    put(t, "orbit.elevation_min", "degrees above the horizontal plane", "0");
    put(t, "orbit.elevation_max", "degrees above the horizontal plane", "0");

    /* A zeroed texres_estimate_options, resolved by the estimate itself; the
     * context only holds a message, which a zeroed struct never raises. */
    texres_context ctx = {0};
    texres_estimate_options e, g, zero = {0}, geo = {.size_mode = TEXRES_SIZE_GEOMETRIC};
    if (texres__estimate_options_resolve(&ctx, &zero, &e) != TEXRES_OK ||
        texres__estimate_options_resolve(&ctx, &geo, &g) != TEXRES_OK)
        return; /* an empty table: the tests fail on it */
    put(t, "estimate.prepass_scale", "pre-pass size over final size, per axis", "%g, at least %dx%d pixels or the final size",
        TEXRES__PREPASS_SCALE, TEXRES__PREPASS_MIN_WIDTH, TEXRES__PREPASS_MIN_HEIGHT);
    put(t, "estimate.method", "pre-pass backend", "%s", method_name(e.method));
    put(t, "estimate.filter", "texture filter the demand assumes", "%s", filter_name(e.filter));
    char bias[64];
    bias_text(&e, bias, sizeof bias);
    put(t, "estimate.bias", "mip levels finer per kind (texres_estimate_default_bias)", "%s", bias);
    put(t, "estimate.texel_scale", "texels per final pixel", "%g", (double)e.texel_scale);
    put(t, "estimate.min_size", "texels per side", "%d", e.min_size);
    put(t, "estimate.max_size", "texels per side, procedural textures", "%d", e.max_size);
    put(t, "estimate.round", "size rounding", "%s", round_name(e.round));
    put(t, "estimate.percentile", "of the sample demand; 100 = max", "%g", (double)e.percentile);
    put(t, "estimate.unseen", "unseen textures", "%s", unseen_name(e.unseen));
    put(t, "estimate.max_layers", "surfaces a ray passes through", "%d", e.max_layers);
    put(t, "estimate.tile_size", "pre-pass tile side, pixels", "%d", e.tile_size);
    put(t, "estimate.specular_depth", "mirror and glass bounces followed", "%d", e.specular_depth);
    put(t, "estimate.mirror_roughness", "roughness below which metal is a mirror", "%g", (double)e.mirror_roughness);
    put(t, "estimate.glossy_roughness", "roughness below which metal is near-specular", "%g",
        (double)e.glossy_roughness);
    put(t, "estimate.raster_mirrors", "raster pre-pass mirror heuristic", "%s", mirrors_name(e.raster_mirrors));
    put(t, "estimate.size_mode", "how sizes are chosen", "%s", texres_size_mode_name(e.size_mode));
    put(t, "estimate.target_mse", "predicted MSE of the final picture, 8-bit scale", "%g", e.target_mse);
    put(t, "estimate.cap", "texels per side, size_mode cap", "%d", e.cap);
    put(t, "estimate.unseen_size", "texels per side, unseen cap", "%d", e.unseen_size);
    put(t, "estimate.renderer", "renderer profile", "%s", renderer_name(e.renderer));
    put(t, "estimate.size_steps", "content-aware sizes per octave", "%d, 1 under renderer mipmap", e.size_steps);
    put(t, "estimate.sensitivity", "pixel MSE per unit map MSE",
        "measured per kind (texres_estimate_default_sensitivity)");
    put(t, "estimate.cache_dir", "content-analysis cache", "$XDG_CACHE_HOME/texres, else ~/.cache/texres");
    /* What size_mode geometric resolves otherwise. */
    bias_text(&g, bias, sizeof bias);
    put(t, "geometric.bias", "mip levels finer per kind, size_mode geometric", "%s", bias);
    put(t, "geometric.unseen", "unseen textures, size_mode geometric", "%s", unseen_name(g.unseen));

    texres_render_options r = {0};
    texres__render_options_resolve(&r);
    put(t, "render.spp", "samples per pixel", "%d", r.spp);
    put(t, "render.seed", "random seed", "%u", r.seed);
    put(t, "render.max_depth", "surface bounces", "%d", r.max_depth);
    put(t, "render.env_map", "environment", "the built-in sky");
    put(t, "render.env_intensity", "environment multiplier", "%g", (double)r.env_intensity);
    put(t, "render.exposure", "linear multiplier before sRGB encoding", "%g", (double)r.exposure);
    put(t, "render.clamp_indirect", "largest indirect sample value", "%g", (double)r.clamp_indirect);
    put(t, "render.filter", "texture lookups", "%s", render_filter_name(r.filter));
    put(t, "render.footprint", "texture footprint, final pixels", "%g", (double)r.footprint);
    put(t, "render.tile_size", "pixels per tile side", "%d", r.tile_size);

    put(t, "bake.jpeg_quality", "JPEG quality of colour maps, 1..100", "%d", TEXRES__DEFAULT_JPEG_QUALITY);
    put(t, "bake.jpeg_data_quality", "JPEG quality of the other maps, 1..100", "%d", TEXRES__DEFAULT_JPEG_DATA_QUALITY);
    put(t, "bake.webp_quality", "lossy WebP quality, 1..100", "%d", TEXRES__DEFAULT_WEBP_QUALITY);
    put(t, "bake.filter", "resize filter", "lanczos3");
    put(t, "compare.diff_scale", "gain of the difference picture", "%d", TEXRES__DEFAULT_DIFF_SCALE);
}

int texres_option_count(void)
{
    table t;
    build(&t);
    return t.n;
}

texres_result texres_option_get(int index, texres_option_info *out)
{
    table t;
    build(&t);
    if (!out || index < 0 || index >= t.n)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    *out = t.e[index];
    return TEXRES_OK;
}

texres_result texres_option_find(const char *name, texres_option_info *out)
{
    table t;
    build(&t);
    for (int i = 0; name && out && i < t.n; i++)
        if (!strcmp(t.e[i].name, name)) {
            *out = t.e[i];
            return TEXRES_OK;
        }
    return TEXRES_ERROR_INVALID_ARGUMENT;
}
