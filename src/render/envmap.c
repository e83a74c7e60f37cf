/* Environment lighting for the renderer: lat-long maps read from OpenEXR
 * (image/exr.c's bounded decoder) or Radiance .hdr (stb_image, after a
 * header check), the built-in sky, and importance sampling by luminance
 * times sin(theta) (piecewise constant over texels, as pbrt's infinite area
 * light). */
#include "render.h"

#include "../image/decode.h"

#include <math.h>
#include <stb/stb_image.h>
#include <string.h>

#define PI_F 3.14159265358979f

static bool alloc_rgb(texres_context *ctx, texres__envmap *env, int w, int h)
{
    size_t n;
    if (w < 1 || h < 1 || !texres__mul_ok((size_t)w * (size_t)h, 3 * sizeof(float), &n))
        return false;
    env->rgb = texres__alloc(ctx, n);
    env->width = w;
    env->height = h;
    return env->rgb != NULL;
}

/* What a w x h map holds at most at once, reserved from its header before it
 * is decoded and kept until it is released: the decoder's floats (RGBA for
 * EXR, RGB for HDR; 16 bytes a texel at most), the map's RGB (12) and the
 * sampling tables (4). */
#define ENV_BYTES_PER_TEXEL 32

static texres_result reserve(texres_context *ctx, texres__envmap *env, const char *path, int w, int h)
{
    uint64_t n = texres__pixel_bytes((uint64_t)w, (uint64_t)h, 1, ENV_BYTES_PER_TEXEL);
    texres_result r = texres__budget_reserve(ctx, n, path, "the %dx%d environment map", w, h);
    if (r == TEXRES_OK)
        env->reserved = n;
    return r;
}

/* Through the bake's bounded OpenEXR decoder (image/exr.c: header held to
 * the limits and the file's length, no temporary file left anywhere),
 * which decodes every compression; luminance-chroma files come back as RGB. */
static texres_result load_exr(texres_context *ctx, const char *path, texres__envmap *out)
{
    uint8_t *data = NULL;
    size_t size = 0;
    texres__pixels px = {0};
    texres__image_info info;
    texres_result r = texres__read_file(ctx, path, &data, &size);
    /* what the file's length can hold first, then what it costs */
    if (r == TEXRES_OK && (r = texres__exr_check(ctx, data, size, path)) == TEXRES_OK &&
        (r = texres__image_probe(ctx, data, size, path, &info)) == TEXRES_OK &&
        (r = reserve(ctx, out, path, info.width, info.height)) == TEXRES_OK)
        r = texres__exr_decode(ctx, data, size, path, &px);
    texres__free(ctx, data);
    if (r != TEXRES_OK)
        return r;
    if (!alloc_rgb(ctx, out, px.width, px.height)) {
        texres__pixels_free(ctx, &px);
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", path);
    }
    const float *f = px.data;
    for (size_t i = 0; i < (size_t)px.width * (size_t)px.height; i++)
        for (int c = 0; c < 3; c++)
            out->rgb[i * 3 + c] = f[i * 4 + c];
    texres__pixels_free(ctx, &px);
    return TEXRES_OK;
}

/* Radiance RGBE through stb_image, after its header's size passed the
 * limits and what the file's length can hold (run-length scan lines carry
 * at most 127 pixels in 2 bytes per channel: under 16 pixels a byte). */
#define HDR_PIXELS_PER_BYTE 32

static texres_result load_hdr(texres_context *ctx, const char *path, texres__envmap *out)
{
    uint8_t *file = NULL;
    size_t size = 0;
    texres_result r = texres__read_file(ctx, path, &file, &size); /* NUL-terminated */
    if (r != TEXRES_OK)
        return r;
    const char *text = (const char *)file, *blank = strstr(text, "\n\n");
    int w = 0, h = 0;
    char ys[3] = "", xs[3] = "";
    if (size > INT32_MAX || strncmp(text, "#?", 2) != 0 || !blank ||
        sscanf(blank + 2, "%2s %d %2s %d", ys, &h, xs, &w) != 4 || w < 1 || h < 1) {
        texres__free(ctx, file);
        return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: not a Radiance HDR file", path);
    }
    if (w > (int)ctx->limits.max_image_side || h > (int)ctx->limits.max_image_side ||
        (uint64_t)w * (uint64_t)h > ctx->limits.max_image_texels) {
        texres__free(ctx, file);
        return texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: %dx%d is over the image limits", path, w, h);
    }
    if ((uint64_t)w * (uint64_t)h / HDR_PIXELS_PER_BYTE > size) {
        texres__free(ctx, file);
        return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: %dx%d pixels cannot come from %zu bytes (truncated?)",
                             path, w, h, size);
    }
    if ((r = reserve(ctx, out, path, w, h)) != TEXRES_OK) {
        texres__free(ctx, file);
        return r;
    }
    int n;
    float *data = stbi_loadf_from_memory(file, (int)size, &w, &h, &n, 3);
    texres__free(ctx, file);
    if (!data)
        return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: %s", path, stbi_failure_reason());
    if (w > (int)ctx->limits.max_image_side || h > (int)ctx->limits.max_image_side ||
        (uint64_t)w * (uint64_t)h > ctx->limits.max_image_texels)
        r = texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: %dx%d is over the image limits", path, w, h);
    else if (!alloc_rgb(ctx, out, w, h))
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", path);
    else
        memcpy(out->rgb, data, (size_t)w * (size_t)h * 3 * sizeof(float));
    stbi_image_free(data);
    return r;
}

texres_result texres__envmap_load(texres_context *ctx, const char *path, texres__envmap *out)
{
    memset(out, 0, sizeof *out);
    const char *ext = strrchr(path, '.');
    texres_result r;
    if (ext && !strcasecmp(ext, ".exr"))
        r = load_exr(ctx, path, out);
    else if (ext && !strcasecmp(ext, ".hdr"))
        r = load_hdr(ctx, path, out);
    else
        return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED, "%s: environment maps are .exr or .hdr", path);
    if (r != TEXRES_OK) {
        texres__envmap_release(ctx, out);
        return r;
    }
    size_t n = (size_t)out->width * (size_t)out->height * 3;
    for (size_t i = 0; i < n; i++) /* NaN, infinities and negatives are not light */
        if (!(out->rgb[i] >= 0) || !isfinite(out->rgb[i]))
            out->rgb[i] = 0;
    return TEXRES_OK;
}

texres_result texres__envmap_sky(texres_context *ctx, texres__envmap *out)
{
    memset(out, 0, sizeof *out);
    int w = 256, h = 128;
    if (!alloc_rgb(ctx, out, w, h))
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "render: out of memory for the sky");
    static const float zenith[3] = {0.25f, 0.45f, 0.9f}, horizon[3] = {1.0f, 1.0f, 1.0f}, ground[3] = {0.3f, 0.28f, 0.25f};
    for (int y = 0; y < h; y++) {
        float theta = ((float)y + 0.5f) / (float)h * PI_F, up = cosf(theta);
        for (int x = 0; x < w; x++) {
            float *p = out->rgb + ((size_t)y * w + x) * 3;
            for (int c = 0; c < 3; c++) {
                if (up >= 0) {
                    float t = sqrtf(up);
                    p[c] = horizon[c] * (1 - t) + zenith[c] * t;
                } else {
                    float t = fminf(1, -up * 8);
                    p[c] = horizon[c] * 0.6f * (1 - t) + ground[c] * t;
                }
            }
        }
    }
    return TEXRES_OK;
}

static float luminance(const float *p) { return 0.2126f * p[0] + 0.7152f * p[1] + 0.0722f * p[2]; }

texres_result texres__envmap_prepare(texres_context *ctx, texres__envmap *env, float intensity)
{
    int w = env->width, h = env->height;
    size_t n = (size_t)w * (size_t)h;
    for (size_t i = 0; i < n * 3; i++)
        env->rgb[i] *= intensity;
    env->cdf_rows = texres__calloc(ctx, (size_t)h + 1, sizeof(float));
    env->func_rows = texres__calloc(ctx, (size_t)h, sizeof(float));
    env->cdf_cols = texres__calloc(ctx, (size_t)h, ((size_t)w + 1) * sizeof(float));
    if (!env->cdf_rows || !env->func_rows || !env->cdf_cols)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "render: out of memory for the environment");
    /* A small floor keeps every direction samplable (bilinear lookups reach
     * past texels whose own value is zero). */
    double mean = 0;
    for (size_t i = 0; i < n; i++)
        mean += luminance(env->rgb + 3 * i);
    mean /= (double)n;
    float floor_v = (float)(mean > 0 ? mean * 1e-3 : 1e-6);
    double total = 0;
    for (int y = 0; y < h; y++) {
        float s = sinf(((float)y + 0.5f) / (float)h * PI_F);
        float *cdf = env->cdf_cols + (size_t)y * ((size_t)w + 1);
        double acc = 0;
        cdf[0] = 0;
        for (int x = 0; x < w; x++) {
            acc += (double)(luminance(env->rgb + ((size_t)y * w + x) * 3) + floor_v) * s;
            cdf[x + 1] = (float)acc;
        }
        for (int x = 1; x <= w; x++)
            cdf[x] = acc > 0 ? (float)(cdf[x] / acc) : (float)x / (float)w;
        cdf[w] = 1;
        env->func_rows[y] = (float)(acc / w); /* mean over the row */
        total += acc / w;
    }
    env->cdf_rows[0] = 0;
    double acc = 0;
    for (int y = 0; y < h; y++) {
        acc += env->func_rows[y];
        env->cdf_rows[y + 1] = (float)(acc / total);
    }
    env->cdf_rows[h] = 1;
    env->total = total / h; /* integral over [0,1]^2 */
    return TEXRES_OK;
}

void texres__envmap_release(texres_context *ctx, texres__envmap *env)
{
    if (!env)
        return;
    texres__budget_release(ctx, env->reserved);
    texres__free(ctx, env->rgb);
    texres__free(ctx, env->cdf_rows);
    texres__free(ctx, env->cdf_cols);
    texres__free(ctx, env->func_rows);
    memset(env, 0, sizeof *env);
}

static void dir_to_uv(texres__v3 d, float *u, float *v)
{
    *u = 0.5f + atan2f(d.x, -d.z) / (2 * PI_F);
    float y = d.y < -1 ? -1 : d.y > 1 ? 1 : d.y;
    *v = acosf(y) / PI_F;
}

static texres__v3 uv_to_dir(float u, float v)
{
    float phi = (u - 0.5f) * 2 * PI_F, theta = v * PI_F;
    float st = sinf(theta);
    return texres__v3_make(st * sinf(phi), cosf(theta), -st * cosf(phi));
}

texres__v3 texres__envmap_eval(const texres__envmap *env, texres__v3 d)
{
    float u, v;
    dir_to_uv(d, &u, &v);
    int w = env->width, h = env->height;
    float x = u * (float)w - 0.5f, y = v * (float)h - 0.5f;
    float fx = floorf(x), fy = floorf(y), ax = x - fx, ay = y - fy;
    int x0 = (int)fx, y0 = (int)fy;
    float out[3] = {0, 0, 0};
    for (int k = 0; k < 4; k++) {
        int xx = x0 + (k & 1), yy = y0 + (k >> 1);
        xx = ((xx % w) + w) % w;
        yy = yy < 0 ? 0 : yy >= h ? h - 1 : yy;
        float wt = ((k & 1) ? ax : 1 - ax) * ((k >> 1) ? ay : 1 - ay);
        const float *p = env->rgb + ((size_t)yy * w + xx) * 3;
        out[0] += wt * p[0], out[1] += wt * p[1], out[2] += wt * p[2];
    }
    return texres__v3_make(out[0], out[1], out[2]);
}

float texres__envmap_pdf(const texres__envmap *env, texres__v3 d)
{
    float u, v;
    dir_to_uv(d, &u, &v);
    int w = env->width, h = env->height;
    int x = (int)(u * (float)w), y = (int)(v * (float)h);
    x = x < 0 ? 0 : x >= w ? w - 1 : x;
    y = y < 0 ? 0 : y >= h ? h - 1 : y;
    float s = sqrtf(fmaxf(0, 1 - d.y * d.y)); /* sin(theta) of the direction itself */
    if (!(s > 0) || !(env->total > 0))
        return 0;
    const float *cdf = env->cdf_cols + (size_t)y * ((size_t)w + 1);
    float p_row = (env->cdf_rows[y + 1] - env->cdf_rows[y]) * (float)h;
    float p_col = (cdf[x + 1] - cdf[x]) * (float)w;
    return p_row * p_col / (2 * PI_F * PI_F * s);
}

/* First index i with cdf[i+1] > u, in [0, n). */
static int find_interval(const float *cdf, int n, float u)
{
    int lo = 0, hi = n - 1;
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (cdf[mid + 1] <= u)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

texres__v3 texres__envmap_sample(const texres__envmap *env, float u1, float u2, texres__v3 *out_radiance,
                                 float *out_pdf)
{
    int w = env->width, h = env->height;
    int y = find_interval(env->cdf_rows, h, u1);
    float dy = env->cdf_rows[y + 1] - env->cdf_rows[y];
    float fy = dy > 0 ? (u1 - env->cdf_rows[y]) / dy : 0.5f;
    const float *cdf = env->cdf_cols + (size_t)y * ((size_t)w + 1);
    int x = find_interval(cdf, w, u2);
    float dx = cdf[x + 1] - cdf[x];
    float fx = dx > 0 ? (u2 - cdf[x]) / dx : 0.5f;
    float u = ((float)x + fx) / (float)w, v = ((float)y + fy) / (float)h;
    texres__v3 d = uv_to_dir(u, v);
    float s = sinf(v * PI_F);
    *out_pdf = s > 0 ? dy * (float)h * dx * (float)w / (2 * PI_F * PI_F * s) : 0;
    *out_radiance = texres__envmap_eval(env, d);
    return d;
}
