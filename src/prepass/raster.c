/* The rasterized pre-pass (the paper's own method) on OpenGL 3.3 core through
 * EGL with no window system: opaque surfaces first, then BLEND and
 * transmissive ones peeled layer by layer against the opaque depth; the
 * fragment shader writes, per pre-pass pixel, the ids, the texture
 * coordinates and their derivatives per final pixel into float targets,
 * which are read back tile by tile through pixel buffer objects and handed
 * to the same sink as the ray tracer's samples.
 *
 * Derivatives are not dFdx/dFdy across 2x2 quads: a geometry shader passes
 * each triangle's corners (positions, UVs) flat, and the fragment shader
 * intersects the pixel's ray and its one-final-pixel differentials with
 * that triangle's plane (differentials.c's formulas), so a pixel's Jacobian
 * is its own triangle's at that point. Silhouettes and UV seams (where
 * helper invocations of a quad straddle two triangles or two charts) then
 * neither make a texture look seen where it is not nor inflate the maximum,
 * and the pre-pass scale changes which points are sampled, never the
 * derivatives. */
#include "prepass.h"

#include <dlfcn.h>
#include <epoxy/egl.h>
#include <epoxy/gl.h>
#include <math.h>
#include <stdatomic.h>
#include <stdio.h>
#include <string.h>

/* UV sets per pass: each takes two colour targets (Jacobian, UV) besides the
 * ids; more sets than fit are drawn in further passes with depth EQUAL. */
#define RS_SETS 3
#define RS_TILE 512 /* frame tile side: GPU targets and read-back memory stay bounded */

typedef struct rs_mesh {
    GLuint pos, uv[TEXRES_MAX_UV_SETS], index;
    double uv_per_unit[TEXRES_MAX_UV_SETS]; /* sqrt(UV area / object area), for the mirror heuristic */
} rs_mesh;

typedef struct rs_targets {
    GLuint fbo, tex[1 + 2 * RS_SETS];
} rs_targets;

typedef struct rs_state {
    texres_scene *scene;
    EGLDisplay dpy;
    EGLContext glctx;
    EGLSurface surface;           /* 1x1 pbuffer where surfaceless contexts are not supported */
    GLuint program, vao, pbo;
    int frame_w, frame_h;         /* the targets' size: the largest tile so far */
    bool clip_control;            /* reversed depth in [0, 1] (GL 4.5 / ARB_clip_control) */
    int sets_per_pass;            /* <= RS_SETS, from GL_MAX_DRAW_BUFFERS */
    int groups;                   /* passes per layer */
    rs_mesh *meshes;
    GLuint depth_opaque, depth_peel[2];
    rs_targets opaque[TEXRES_MAX_UV_SETS], peel[TEXRES_MAX_UV_SETS];
    bool any_transparent;
    texres__alpha_map *alpha;
    int alpha_side;
    GLuint *alpha_tex;            /* per texture, 0 where opaque */
    char device[96];
    struct {
        GLint model, clip, dir00, dx, dy, scale, tile0, inst, mat, peel, has_prev, opaque_depth, prev_depth, mask,
            alpha, has_alpha, alpha_size, alpha_shift, moff, mlin, base_alpha, cutoff;
    } u;
} rs_state;

/* ------------------------------------------------------------ shaders */

static const char vs_src[] =
    "layout(location = 0) in vec3 a_pos;\n"
    "layout(location = 1) in vec2 a_uv[SETS];\n"
    "layout(location = SETS1) in vec2 a_muv;\n"
    "uniform mat4 u_model; /* object to eye-relative world */\n"
    "uniform mat4 u_clip;\n"
    "out VS { vec3 rel; vec2 uv[SETS]; vec2 muv; } vo;\n"
    "invariant gl_Position;\n"
    "void main() {\n"
    "    vec4 r = u_model * vec4(a_pos, 1.0);\n"
    "    vo.rel = r.xyz;\n"
    "    for (int k = 0; k < SETS; k++) vo.uv[k] = a_uv[k];\n"
    "    vo.muv = a_muv;\n"
    "    gl_Position = u_clip * r;\n"
    "}\n";

static const char gs_src[] =
    "layout(triangles) in;\n"
    "layout(triangle_strip, max_vertices = 3) out;\n"
    "in VS { vec3 rel; vec2 uv[SETS]; vec2 muv; } vi[];\n"
    "flat out vec3 g_p[3];\n"
    "flat out vec2 g_t[3 * SETS];\n"
    "flat out int g_prim;\n"
    "out vec2 g_uv[SETS];\n"
    "out vec2 g_muv;\n"
    "invariant gl_Position;\n"
    "void main() {\n"
    "    for (int v = 0; v < 3; v++) {\n"
    "        for (int c = 0; c < 3; c++) g_p[c] = vi[c].rel;\n"
    "        for (int c = 0; c < 3; c++) for (int k = 0; k < SETS; k++) g_t[3 * k + c] = vi[c].uv[k];\n"
    "        g_prim = gl_PrimitiveIDIn;\n"
    "        for (int k = 0; k < SETS; k++) g_uv[k] = vi[v].uv[k];\n"
    "        g_muv = vi[v].muv;\n"
    "        gl_Position = gl_in[v].gl_Position;\n"
    "        EmitVertex();\n"
    "    }\n"
    "    EndPrimitive();\n"
    "}\n";

/* Flags in the id target's w: bit k the Jacobian of set k (of this pass)
 * is valid, bit 7 the differentials transferred (TEXRES__SAMPLE_DIFF_OK). */
static const char fs_src[] =
    "flat in vec3 g_p[3];\n"
    "flat in vec2 g_t[3 * SETS];\n"
    "flat in int g_prim;\n"
    "in vec2 g_uv[SETS];\n"
    "in vec2 g_muv;\n"
    "uniform vec3 u_dir00, u_dx, u_dy; /* eye-relative; dx, dy one final pixel */\n"
    "uniform vec2 u_scale;             /* final pixels per pre-pass pixel */\n"
    "uniform vec2 u_tile0;             /* the tile's origin, pre-pass pixels */\n"
    "uniform uint u_inst, u_mat;\n"
    "uniform int u_peel, u_has_prev;\n"
    "uniform sampler2D u_opaque_depth, u_prev_depth;\n"
    "uniform int u_mask, u_has_alpha, u_alpha_shift;\n"
    "uniform usampler2D u_alpha;\n"
    "uniform ivec2 u_alpha_size;\n"
    "uniform vec2 u_moff;\n"
    "uniform vec4 u_mlin;\n"
    "uniform float u_base_alpha, u_cutoff;\n"
    "layout(location = 0) out uvec4 o_id;\n"
    "layout(location = 1) out vec4 o_jac[SETS];\n"
    "layout(location = SETS1) out vec2 o_uv[SETS];\n"
    "void main() {\n"
    "    ivec2 pix = ivec2(gl_FragCoord.xy);\n"
    "    if (u_peel != 0) {\n"
    "        /* reversed depth: larger is nearer */\n"
    "        float z = gl_FragCoord.z;\n"
    "        if (z <= texelFetch(u_opaque_depth, pix, 0).r) discard;\n"
    "        if (u_has_prev != 0 && z >= texelFetch(u_prev_depth, pix, 0).r) discard;\n"
    "    }\n"
    "    if (u_mask != 0) {\n"
    "        float a = u_base_alpha;\n"
    "        if (u_has_alpha != 0) {\n"
    "            /* texres__alpha_at: the original's texel, then its block */\n"
    "            float tu = u_moff.x + u_mlin.x * g_muv.x + u_mlin.y * g_muv.y;\n"
    "            float tv = u_moff.y + u_mlin.z * g_muv.x + u_mlin.w * g_muv.y;\n"
    "            float fu = tu - floor(tu), fv = tv - floor(tv);\n"
    "            int x = clamp(int(fu * float(u_alpha_size.x)), 0, u_alpha_size.x - 1);\n"
    "            int y = clamp(int(fv * float(u_alpha_size.y)), 0, u_alpha_size.y - 1);\n"
    "            a *= float(texelFetch(u_alpha, ivec2(x >> u_alpha_shift, y >> u_alpha_shift), 0).r) / 255.0;\n"
    "        }\n"
    "        if (a < u_cutoff) discard;\n"
    "    }\n"
    "    /* the pre-pass pixel's centre in final pixels, its ray from the eye */\n"
    "    vec2 f = (gl_FragCoord.xy + u_tile0) * u_scale;\n"
    "    vec3 d = u_dir00 + f.x * u_dx + f.y * u_dy;\n"
    "    vec3 e1 = g_p[1] - g_p[0], e2 = g_p[2] - g_p[0];\n"
    "    vec3 n = cross(e1, e2);\n"
    "    float nl = length(n);\n"
    "    bool ok = nl > 0.0;\n"
    "    n = ok ? n / nl : vec3(0.0, 0.0, 1.0);\n"
    "    float nd = dot(n, d);\n"
    "    float t = dot(n, g_p[0]) / nd;\n"
    "    vec3 dp[2];\n"
    "    for (int k = 0; k < 2; k++) {\n"
    "        /* texres__transfer with dorg = 0 (a pinhole) */\n"
    "        vec3 dd = k == 0 ? u_dx : u_dy;\n"
    "        float ndd = dot(n, dd), nd1 = nd + ndd;\n"
    "        vec3 d1 = d + dd;\n"
    "        if (!(nd1 * nd1 > 1e-18 * dot(d1, d1))) ok = false;\n"
    "        float t1 = t * nd / nd1, kk = t * ndd / nd1;\n"
    "        dp[k] = t1 * dd - kk * d;\n"
    "        if (!(t1 > 0.0)) ok = false;\n"
    "    }\n"
    "    /* texres__plane_deltas */\n"
    "    float d00 = dot(e1, e1), d01 = dot(e1, e2), d11 = dot(e2, e2);\n"
    "    float det = d00 * d11 - d01 * d01;\n"
    "    if (!(det > 1e-7 * d00 * d11) || !(det > 0.0)) ok = false;\n"
    "    vec4 ab = vec4(0.0);\n"
    "    if (ok) {\n"
    "        for (int k = 0; k < 2; k++) {\n"
    "            float w1 = dot(dp[k], e1), w2 = dot(dp[k], e2);\n"
    "            ab[2 * k] = (d11 * w1 - d01 * w2) / det;\n"
    "            ab[2 * k + 1] = (d00 * w2 - d01 * w1) / det;\n"
    "        }\n"
    "    }\n"
    "    uint flags = ok ? 128u : 0u;\n"
    "    for (int k = 0; k < SETS; k++) {\n"
    "        o_uv[k] = g_uv[k];\n"
    "        /* texres__uv_from_deltas */\n"
    "        vec2 t0 = g_t[3 * k], t1 = g_t[3 * k + 1], t2 = g_t[3 * k + 2];\n"
    "        float du1 = t1.x - t0.x, dv1 = t1.y - t0.y, du2 = t2.x - t0.x, dv2 = t2.y - t0.y;\n"
    "        float uvdet = du1 * dv2 - du2 * dv1;\n"
    "        float sc = (abs(du1) + abs(du2)) * (abs(dv1) + abs(dv2));\n"
    "        vec4 j = vec4(ab.x * du1 + ab.y * du2, ab.z * du1 + ab.w * du2,\n"
    "                      ab.x * dv1 + ab.y * dv2, ab.z * dv1 + ab.w * dv2);\n"
    "        o_jac[k] = j;\n"
    "        bool fin = !any(isinf(j)) && !any(isnan(j));\n"
    "        if (ok && abs(uvdet) > 1e-6 * sc && sc > 0.0 && fin) flags |= 1u << uint(k);\n"
    "    }\n"
    "    o_id = uvec4(u_inst + 1u, uint(g_prim), u_mat, flags);\n"
    "}\n";

static GLuint compile(GLenum type, const char *src, int sets, char *log, size_t logsize)
{
    char head[64];
    snprintf(head, sizeof head, "#version 330 core\n#define SETS %d\n#define SETS1 %d\n", sets, sets + 1);
    const char *parts[2] = {head, src};
    GLuint s = glCreateShader(type);
    glShaderSource(s, 2, parts, NULL);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        glGetShaderInfoLog(s, (GLsizei)logsize, NULL, log);
        glDeleteShader(s);
        return 0;
    }
    return s;
}

/* ------------------------------------------------------------ EGL */

static const char *egl_error_name(EGLint e)
{
    switch (e) {
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    default: return "EGL error";
    }
}

/* A hardware EGL device first (where a GPU driver is present it is used),
 * else Mesa's surfaceless platform (llvmpipe on a CPU-only machine). */
static EGLDisplay open_display(char *why, size_t whysize)
{
    snprintf(why, whysize, "no EGL platform (neither EGL_EXT_platform_device nor EGL_MESA_platform_surfaceless)");
    EGLint major, minor;
    if (epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_device_enumeration") &&
        epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_platform_device")) {
        EGLDeviceEXT devs[16];
        EGLint n = 0;
        if (eglQueryDevicesEXT(16, devs, &n))
            for (EGLint i = 0; i < n; i++) {
                const char *ext = epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_device_query")
                                      ? eglQueryDeviceStringEXT(devs[i], EGL_EXTENSIONS)
                                      : NULL;
                if (ext && strstr(ext, "EGL_MESA_device_software"))
                    continue;
                EGLDisplay d = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devs[i], NULL);
                if (d != EGL_NO_DISPLAY && eglInitialize(d, &major, &minor))
                    return d;
            }
    }
    if (epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_MESA_platform_surfaceless")) {
        EGLDisplay d = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, NULL);
        if (d != EGL_NO_DISPLAY && eglInitialize(d, &major, &minor))
            return d;
        snprintf(why, whysize, "the surfaceless EGL display did not initialize (%s)", egl_error_name(eglGetError()));
    }
    return EGL_NO_DISPLAY;
}

static texres_result start_gl(rs_state *st)
{
    texres_context *ctx = st->scene->ctx;
    /* libepoxy aborts the process when it cannot load libEGL: look first */
    void *lib = dlopen("libEGL.so.1", RTLD_LAZY | RTLD_LOCAL);
    if (!lib)
        return texres__error(ctx, TEXRES_ERROR_BACKEND,
                             "raster: no EGL display: libEGL.so.1 is not installed (use --method raytrace)");
    dlclose(lib);
    char why[160];
    st->dpy = open_display(why, sizeof why);
    if (st->dpy == EGL_NO_DISPLAY)
        return texres__error(ctx, TEXRES_ERROR_BACKEND, "raster: no EGL display: %s (use --method raytrace)", why);
    if (!eglBindAPI(EGL_OPENGL_API))
        return texres__error(ctx, TEXRES_ERROR_BACKEND, "raster: EGL has no desktop OpenGL (use --method raytrace)");
    EGLint cfg_attr[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig cfg;
    EGLint ncfg = 0;
    if (!eglChooseConfig(st->dpy, cfg_attr, &cfg, 1, &ncfg) || ncfg < 1)
        return texres__error(ctx, TEXRES_ERROR_BACKEND,
                             "raster: no EGL config for OpenGL with pbuffers (use --method raytrace)");
    EGLint ctx_attr[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3, EGL_CONTEXT_OPENGL_PROFILE_MASK,
                         EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    st->glctx = eglCreateContext(st->dpy, cfg, EGL_NO_CONTEXT, ctx_attr);
    if (st->glctx == EGL_NO_CONTEXT)
        return texres__error(ctx, TEXRES_ERROR_BACKEND, "raster: no OpenGL 3.3 core context (%s; use --method raytrace)",
                             egl_error_name(eglGetError()));
    st->surface = EGL_NO_SURFACE;
    if (!epoxy_has_egl_extension(st->dpy, "EGL_KHR_surfaceless_context")) {
        EGLint pb[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
        st->surface = eglCreatePbufferSurface(st->dpy, cfg, pb);
    }
    if (!eglMakeCurrent(st->dpy, st->surface, st->surface, st->glctx))
        return texres__error(ctx, TEXRES_ERROR_BACKEND, "raster: eglMakeCurrent failed (%s; use --method raytrace)",
                             egl_error_name(eglGetError()));
    const char *renderer = (const char *)glGetString(GL_RENDERER);
    snprintf(st->device, sizeof st->device, "%s", renderer ? renderer : "OpenGL");
    st->clip_control = epoxy_gl_version() >= 45 || epoxy_has_gl_extension("GL_ARB_clip_control");
    GLint maxdb = 0;
    glGetIntegerv(GL_MAX_DRAW_BUFFERS, &maxdb);
    st->sets_per_pass = (maxdb - 1) / 2 < RS_SETS ? (maxdb - 1) / 2 : RS_SETS;
    if (st->sets_per_pass < 1)
        return texres__error(ctx, TEXRES_ERROR_BACKEND, "raster: %d draw buffers are too few", (int)maxdb);
    return TEXRES_OK;
}

/* ------------------------------------------------------------ set-up */

static GLuint make_target(GLenum internal, GLenum format, GLenum type, int w, int h)
{
    GLuint t;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexImage2D(GL_TEXTURE_2D, 0, (GLint)internal, w, h, 0, format, type, NULL);
    return t;
}

static bool make_targets(rs_state *st, rs_targets *t, GLuint depth, int w, int h)
{
    int n = st->sets_per_pass;
    glGenFramebuffers(1, &t->fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, t->fbo);
    GLenum bufs[1 + 2 * RS_SETS];
    t->tex[0] = make_target(GL_RGBA32UI, GL_RGBA_INTEGER, GL_UNSIGNED_INT, w, h);
    for (int k = 0; k < n; k++) {
        t->tex[1 + k] = make_target(GL_RGBA32F, GL_RGBA, GL_FLOAT, w, h);
        t->tex[1 + n + k] = make_target(GL_RG32F, GL_RG, GL_FLOAT, w, h);
    }
    for (int a = 0; a < 1 + 2 * n; a++) {
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + (GLenum)a, GL_TEXTURE_2D, t->tex[a], 0);
        bufs[a] = GL_COLOR_ATTACHMENT0 + (GLenum)a;
    }
    if (depth)
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, depth, 0);
    glDrawBuffers(1 + 2 * n, bufs);
    return glCheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE;
}

static void free_targets(rs_targets *t)
{
    if (t->fbo)
        glDeleteFramebuffers(1, &t->fbo);
    for (int a = 0; a < 1 + 2 * RS_SETS; a++)
        if (t->tex[a])
            glDeleteTextures(1, &t->tex[a]);
    memset(t, 0, sizeof *t);
}

static bool is_transparent(const texres__material *mat)
{
    return mat && (mat->desc.alpha_mode == TEXRES_ALPHA_BLEND || mat->desc.transmission > 0);
}

static bool is_mirror(const texres__material *mat, const texres__prepass_options *po)
{
    return mat && po->specular_depth > 0 && !(mat->desc.transmission > 0) && mat->desc.metallic >= 0.9f &&
           mat->desc.roughness < po->glossy_roughness;
}

/* The frame's targets, depth buffers and read-back buffer. */
static void free_frame(rs_state *st)
{
    for (int g = 0; g < TEXRES_MAX_UV_SETS; g++) {
        free_targets(&st->opaque[g]);
        free_targets(&st->peel[g]);
    }
    GLuint depths[3] = {st->depth_opaque, st->depth_peel[0], st->depth_peel[1]};
    for (int k = 0; k < 3; k++)
        if (depths[k])
            glDeleteTextures(1, &depths[k]);
    st->depth_opaque = st->depth_peel[0] = st->depth_peel[1] = 0;
    if (st->pbo)
        glDeleteBuffers(1, &st->pbo);
    st->pbo = 0;
    st->frame_w = st->frame_h = 0;
}

/* Targets for tiles of w x h: made by the first run, again only when a
 * later view's tiles are larger. */
static texres_result ensure_frame(rs_state *st, int w, int h)
{
    if (w <= st->frame_w && h <= st->frame_h)
        return TEXRES_OK;
    w = w > st->frame_w ? w : st->frame_w;
    h = h > st->frame_h ? h : st->frame_h;
    free_frame(st);
    st->depth_opaque = make_target(GL_DEPTH_COMPONENT32F, GL_DEPTH_COMPONENT, GL_FLOAT, w, h);
    st->depth_peel[0] = make_target(GL_DEPTH_COMPONENT32F, GL_DEPTH_COMPONENT, GL_FLOAT, w, h);
    st->depth_peel[1] = make_target(GL_DEPTH_COMPONENT32F, GL_DEPTH_COMPONENT, GL_FLOAT, w, h);
    for (int g = 0; g < st->groups; g++)
        if (!make_targets(st, &st->opaque[g], st->depth_opaque, w, h) ||
            (st->any_transparent && !make_targets(st, &st->peel[g], st->depth_peel[0], w, h)))
            return texres__error(st->scene->ctx, TEXRES_ERROR_BACKEND, "raster: the float render targets are not supported");
    /* read-back: every target of every pass of one tile */
    size_t bytes = (size_t)w * h * (16 + (size_t)st->sets_per_pass * 24) * (size_t)st->groups;
    glGenBuffers(1, &st->pbo);
    glBindBuffer(GL_PIXEL_PACK_BUFFER, st->pbo);
    glBufferData(GL_PIXEL_PACK_BUFFER, (GLsizeiptr)bytes, NULL, GL_STREAM_READ);
    glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
    if (glGetError() != GL_NO_ERROR)
        return texres__error(st->scene->ctx, TEXRES_ERROR_BACKEND, "raster: out of GPU memory for %dx%d targets", w, h);
    st->frame_w = w;
    st->frame_h = h;
    return TEXRES_OK;
}

static void rs_release(void *state)
{
    rs_state *st = state;
    if (!st)
        return;
    texres_context *ctx = st->scene->ctx;
    if (st->glctx != EGL_NO_CONTEXT && eglMakeCurrent(st->dpy, st->surface, st->surface, st->glctx)) {
        if (st->meshes)
            for (size_t i = 0; i < st->scene->mesh_count; i++) {
                rs_mesh *m = &st->meshes[i];
                glDeleteBuffers(1, &m->pos);
                glDeleteBuffers(TEXRES_MAX_UV_SETS, m->uv);
                glDeleteBuffers(1, &m->index);
            }
        free_frame(st);
        if (st->alpha_tex)
            glDeleteTextures((GLsizei)st->scene->texture_count, st->alpha_tex);
        glDeleteVertexArrays(1, &st->vao);
        glDeleteProgram(st->program);
        eglMakeCurrent(st->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    }
    if (st->dpy != EGL_NO_DISPLAY) {
        if (st->glctx != EGL_NO_CONTEXT)
            eglDestroyContext(st->dpy, st->glctx);
        if (st->surface != EGL_NO_SURFACE)
            eglDestroySurface(st->dpy, st->surface);
        /* the display stays initialized: EGL displays are per process and
         * another state (another estimate) may hold the same one */
    }
    texres__free(ctx, st->meshes);
    texres__free(ctx, st->alpha_tex);
    texres__alpha_maps_release(st->scene, st->alpha);
    texres__free(ctx, st);
}

static GLuint upload(GLenum target, const void *data, size_t bytes)
{
    GLuint b;
    glGenBuffers(1, &b);
    glBindBuffer(target, b);
    glBufferData(target, (GLsizeiptr)bytes, data, GL_STATIC_DRAW);
    return b;
}

static texres_result rs_create(texres_scene *scene, void **out_state)
{
    texres_context *ctx = scene->ctx;
    rs_state *st = texres__calloc(ctx, 1, sizeof *st);
    if (!st)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "raster: out of memory");
    st->scene = scene;
    st->dpy = EGL_NO_DISPLAY;
    st->glctx = EGL_NO_CONTEXT;
    texres_result r = start_gl(st);
    if (r != TEXRES_OK)
        goto fail;
    char log[1024] = "";
    int n = st->sets_per_pass;
    GLuint vs = compile(GL_VERTEX_SHADER, vs_src, n, log, sizeof log);
    GLuint gs = vs ? compile(GL_GEOMETRY_SHADER, gs_src, n, log, sizeof log) : 0;
    GLuint fs = gs ? compile(GL_FRAGMENT_SHADER, fs_src, n, log, sizeof log) : 0;
    if (!fs) {
        r = texres__error(ctx, TEXRES_ERROR_BACKEND, "raster: shader does not compile: %.400s", log);
        goto fail;
    }
    st->program = glCreateProgram();
    glAttachShader(st->program, vs);
    glAttachShader(st->program, gs);
    glAttachShader(st->program, fs);
    glLinkProgram(st->program);
    glDeleteShader(vs);
    glDeleteShader(gs);
    glDeleteShader(fs);
    GLint linked = 0;
    glGetProgramiv(st->program, GL_LINK_STATUS, &linked);
    if (!linked) {
        glGetProgramInfoLog(st->program, sizeof log, NULL, log);
        r = texres__error(ctx, TEXRES_ERROR_BACKEND, "raster: shaders do not link: %.400s", log);
        goto fail;
    }
#define U(name) st->u.name = glGetUniformLocation(st->program, "u_" #name)
    U(model), U(clip), U(dir00), U(dx), U(dy), U(scale), U(tile0), U(inst), U(mat), U(peel), U(has_prev);
    U(opaque_depth), U(prev_depth), U(mask), U(alpha), U(has_alpha), U(alpha_size), U(alpha_shift), U(moff);
    U(mlin), U(base_alpha), U(cutoff);
#undef U
    glGenVertexArrays(1, &st->vao);

    /* geometry: one buffer per attribute per mesh, instanced by draws */
    if (!(st->meshes = texres__calloc(ctx, scene->mesh_count + 1, sizeof *st->meshes))) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "raster: out of memory");
        goto fail;
    }
    int max_set = 0;
    for (size_t i = 0; i < scene->mesh_count; i++) {
        const texres__mesh *m = &scene->meshes[i];
        rs_mesh *g = &st->meshes[i];
        g->pos = upload(GL_ARRAY_BUFFER, m->positions, (size_t)m->vertex_count * 3 * sizeof(float));
        g->index = upload(GL_ARRAY_BUFFER, m->indices, (size_t)m->triangle_count * 3 * sizeof(uint32_t));
        const texres__material *mat = m->material >= 0 ? &scene->materials[m->material] : NULL;
        st->any_transparent |= is_transparent(mat);
        double area = 0, uvarea[TEXRES_MAX_UV_SETS] = {0};
        for (uint32_t t = 0; t < m->triangle_count; t++) {
            const uint32_t *tri = m->indices + 3 * (size_t)t;
            const float *p0 = m->positions + 3 * tri[0], *p1 = m->positions + 3 * tri[1], *p2 = m->positions + 3 * tri[2];
            texres__v3 c = texres__v3_cross(texres__v3_make(p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]),
                                            texres__v3_make(p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]));
            area += texres__v3_length(c);
            for (int k = 0; k < TEXRES_MAX_UV_SETS; k++)
                if (m->uvs[k]) {
                    const float *T = m->uvs[k];
                    uvarea[k] += fabs((double)(T[tri[1] * 2] - T[tri[0] * 2]) * (T[tri[2] * 2 + 1] - T[tri[0] * 2 + 1]) -
                                      (double)(T[tri[2] * 2] - T[tri[0] * 2]) * (T[tri[1] * 2 + 1] - T[tri[0] * 2 + 1]));
                }
        }
        for (int k = 0; k < TEXRES_MAX_UV_SETS; k++) {
            if (!m->uvs[k])
                continue;
            g->uv[k] = upload(GL_ARRAY_BUFFER, m->uvs[k], (size_t)m->vertex_count * 2 * sizeof(float));
            g->uv_per_unit[k] = area > 0 ? sqrt(uvarea[k] / area) : 0;
            if (mat && (mat->uv_set_mask & (1u << k)) && k + 1 > max_set)
                max_set = k + 1;
        }
    }
    st->groups = max_set ? (max_set + n - 1) / n : 1;

    if (glGetError() != GL_NO_ERROR) {
        r = texres__error(ctx, TEXRES_ERROR_BACKEND, "raster: out of GPU memory for the scene");
        goto fail;
    }
    eglMakeCurrent(st->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    *out_state = st;
    return TEXRES_OK;
fail:
    rs_release(st);
    return r;
}

/* Alpha textures for the view's masks (texres__alpha_maps_ensure decides
 * when they are decoded again). */
static texres_result ensure_alpha(rs_state *st, int side, const char *cache_dir, texres__prepass_stats *stats)
{
    texres__alpha_map *before = st->alpha;
    int counts[2] = {0, 0};
    texres_result r = texres__alpha_maps_ensure(st->scene, side, cache_dir, &st->alpha, &st->alpha_side, counts);
    stats->masks_decoded += counts[0];
    stats->masks_cached += counts[1];
    if (r != TEXRES_OK || (st->alpha == before && st->alpha_tex))
        return r;
    size_t nt = st->scene->texture_count;
    if (!st->alpha_tex && !(st->alpha_tex = texres__calloc(st->scene->ctx, nt + 1, sizeof *st->alpha_tex)))
        return texres__error(st->scene->ctx, TEXRES_ERROR_OUT_OF_MEMORY, "raster: out of memory");
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    for (size_t t = 0; t < nt; t++) {
        const texres__alpha_map *m = &st->alpha[t];
        if (st->alpha_tex[t]) {
            glDeleteTextures(1, &st->alpha_tex[t]);
            st->alpha_tex[t] = 0;
        }
        if (!m->alpha)
            continue;
        int rows = (m->height + (1 << m->shift) - 1) >> m->shift;
        glGenTextures(1, &st->alpha_tex[t]);
        glBindTexture(GL_TEXTURE_2D, st->alpha_tex[t]);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_R8UI, m->stride, rows, 0, GL_RED_INTEGER, GL_UNSIGNED_BYTE, m->alpha);
    }
    return glGetError() == GL_NO_ERROR
               ? TEXRES_OK
               : texres__error(st->scene->ctx, TEXRES_ERROR_BACKEND, "raster: alpha masks too large for the GPU");
}

/* ------------------------------------------------------------ drawing */

typedef struct rs_frame {
    const texres__view_setup *view;
    double binv[3][3];            /* eye-relative world -> (fx c, fy c, c) */
    float near_plane;
} rs_frame;

/* Clip space for one frame tile: the tile's pre-pass pixels [x0, x0+tw) x
 * [y0, y0+th) fill the viewport; window row 0 is image row y0 (the image's
 * top), so read-back rows come top first; depth is near/c, reversed. */
static void tile_clip(const rs_state *st, const rs_frame *fr, int x0, int y0, int tw, int th, float out[16])
{
    const texres__view_setup *v = fr->view;
    double sx = 2.0 * v->prepass_width / ((double)v->render_width * tw), ox = -(2.0 * x0 / tw + 1);
    double sy = 2.0 * v->prepass_height / ((double)v->render_height * th), oy = -(2.0 * y0 / th + 1);
    double P[4][3] = {{sx, 0, ox}, {0, sy, oy}, {0, 0, st->clip_control ? 0 : -1}, {0, 0, 1}};
    double pz = st->clip_control ? fr->near_plane : 2.0 * fr->near_plane;
    for (int row = 0; row < 4; row++) {
        for (int col = 0; col < 3; col++) {
            double s = 0;
            for (int k = 0; k < 3; k++)
                s += P[row][k] * fr->binv[k][col];
            out[col * 4 + row] = (float)s;
        }
        out[12 + row] = row == 2 ? (float)pz : 0;
    }
}

static void bind_attr(GLuint loc, GLuint buffer, int comps)
{
    if (buffer) {
        glBindBuffer(GL_ARRAY_BUFFER, buffer);
        glVertexAttribPointer(loc, comps, GL_FLOAT, GL_FALSE, 0, NULL);
        glEnableVertexAttribArray(loc);
    } else {
        glDisableVertexAttribArray(loc);
        glVertexAttrib4f(loc, 0, 0, 0, 1);
    }
}

/* Draws the opaque (transparent == false) or the transparent instances for
 * UV-set group g. */
static void draw_instances(rs_state *st, const texres__view_setup *view, int g, bool transparent)
{
    const texres_scene *scene = st->scene;
    int n = st->sets_per_pass;
    for (size_t i = 0; i < scene->instance_count; i++) {
        const texres__instance *in = &scene->instances[i];
        const texres__mesh *m = &scene->meshes[in->mesh];
        const texres__material *mat = m->material >= 0 ? &scene->materials[m->material] : NULL;
        if (is_transparent(mat) != transparent || !m->triangle_count)
            continue;
        const rs_mesh *gm = &st->meshes[in->mesh];
        float model[16];
        memcpy(model, in->transform, sizeof model);
        model[12] = (float)((double)model[12] - view->eye.x);
        model[13] = (float)((double)model[13] - view->eye.y);
        model[14] = (float)((double)model[14] - view->eye.z);
        glUniformMatrix4fv(st->u.model, 1, GL_FALSE, model);
        glUniform1ui(st->u.inst, (GLuint)i);
        glUniform1ui(st->u.mat, (GLuint)(m->material + 1));
        bind_attr(0, gm->pos, 3);
        for (int k = 0; k < n; k++) {
            int set = g * n + k;
            bind_attr(1 + (GLuint)k, set < TEXRES_MAX_UV_SETS ? gm->uv[set] : 0, 2);
        }
        /* alpha MASK: the first textured base colour slot, as the ray tracer */
        int mask = mat && mat->desc.alpha_mode == TEXRES_ALPHA_MASK;
        int has_alpha = 0;
        GLuint mask_uv = 0;
        if (mask) {
            for (int s = 0; s < mat->desc.slot_count; s++) {
                const texres_texture_slot *sl = &mat->desc.slots[s];
                if (sl->kind != TEXRES_KIND_BASE_COLOR || sl->texture < 0 || !m->uvs[sl->uv_set])
                    continue;
                const texres__alpha_map *am = &st->alpha[sl->texture];
                mask_uv = gm->uv[sl->uv_set];
                if (am->alpha) {
                    has_alpha = 1;
                    glActiveTexture(GL_TEXTURE2);
                    glBindTexture(GL_TEXTURE_2D, st->alpha_tex[sl->texture]);
                    glUniform2i(st->u.alpha_size, am->width, am->height);
                    glUniform1i(st->u.alpha_shift, am->shift);
                    glUniform2f(st->u.moff, sl->offset[0], sl->offset[1]);
                    const float *L = mat->slot_linear[s];
                    glUniform4f(st->u.mlin, L[0], L[1], L[2], L[3]);
                }
                break;
            }
            glUniform1f(st->u.base_alpha, mat->desc.base_color[3]);
            glUniform1f(st->u.cutoff, mat->desc.alpha_cutoff);
        }
        glUniform1i(st->u.mask, mask);
        glUniform1i(st->u.has_alpha, has_alpha);
        bind_attr(1 + (GLuint)n, mask_uv, 2);
        glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, gm->index);
        glDrawElements(GL_TRIANGLES, (GLsizei)(m->triangle_count * 3), GL_UNSIGNED_INT, NULL);
    }
}

/* One layer of the tile: group 0 decides visibility (and writes depth),
 * the further groups draw the same fragments again with depth EQUAL. */
static void draw_layer(rs_state *st, const texres__view_setup *view, rs_targets *targets, GLuint depth, bool peel,
                       int tw, int th)
{
    static const GLuint zero_u[4] = {0, 0, 0, 0};
    for (int g = 0; g < st->groups; g++) {
        glBindFramebuffer(GL_FRAMEBUFFER, targets[g].fbo);
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, depth, 0);
        glViewport(0, 0, tw, th);
        /* only the ids: the other targets are read where an id is set */
        glClearBufferuiv(GL_COLOR, 0, zero_u);
        if (g == 0) {
            glDepthMask(GL_TRUE);
            glClearDepth(0.0);
            glClear(GL_DEPTH_BUFFER_BIT);
            glDepthFunc(GL_GREATER);
        } else {
            glDepthMask(GL_FALSE);
            glDepthFunc(GL_EQUAL);
        }
        draw_instances(st, view, g, peel);
    }
    glDepthMask(GL_TRUE);
}

/* ------------------------------------------------------------ read-back */

typedef struct rs_job {
    rs_state *st;
    const texres__view_setup *view;
    const texres__prepass_options *opts;
    const texres__sample_sink *sink;
    const uint8_t *data;          /* the mapped read-back: per group ids, jac[n], uv[n] */
    int x0, y0, tw, th;
    bool peel;
    int layer;                    /* the peel's index */
    uint8_t *count;               /* per tile pixel: transparent surfaces in front (bit 7: transmissive) */
    float *mirror_min;            /* per worker: smallest mirror footprint seen */
    uint64_t *hits;               /* per worker */
    atomic_int failed;
} rs_job;

static size_t group_bytes(const rs_job *job) { return (size_t)job->tw * job->th * (16 + (size_t)job->st->sets_per_pass * 24); }

/* The world footprint of one final pixel on the mirror's plane at this
 * pixel: what the mirror heuristic gives the surfaces seen in it. */
static float mirror_footprint(const rs_job *job, const texres__instance *in, const texres__mesh *m, uint32_t prim,
                              int px, int py)
{
    const texres__view_setup *v = job->view;
    if (prim >= m->triangle_count)
        return INFINITY;
    const uint32_t *tri = m->indices + 3 * (size_t)prim;
    texres__v3 p[3];
    for (int c = 0; c < 3; c++)
        p[c] = texres__v3_sub(texres__m4_point(in->transform, texres__v3_make(m->positions[3 * tri[c]],
                                                                              m->positions[3 * tri[c] + 1],
                                                                              m->positions[3 * tri[c] + 2])),
                              v->eye);
    texres__v3 ng = texres__v3_cross(texres__v3_sub(p[1], p[0]), texres__v3_sub(p[2], p[0]));
    float fx = (float)((px + 0.5) * v->render_width / v->prepass_width);
    float fy = (float)((py + 0.5) * v->render_height / v->prepass_height);
    texres__v3 d = texres__v3_add(v->dir00, texres__v3_add(texres__v3_scale(v->dx, fx), texres__v3_scale(v->dy, fy)));
    float nd = texres__v3_dot(ng, d);
    if (!(fabsf(nd) > 0))
        return INFINITY;
    float t = texres__v3_dot(ng, p[0]) / nd;
    texres__v3 zero = texres__v3_make(0, 0, 0), dp[2];
    if (!texres__transfer(d, t, ng, zero, v->dx, &dp[0]) || !texres__transfer(d, t, ng, zero, v->dy, &dp[1]))
        return INFINITY;
    return fmaxf(texres__v3_length(dp[0]), texres__v3_length(dp[1]));
}

static void read_row(void *user, int row, int worker)
{
    rs_job *job = user;
    if (atomic_load(&job->failed))
        return;
    const rs_state *st = job->st;
    const texres_scene *scene = st->scene;
    int n = st->sets_per_pass, tw = job->tw;
    size_t plane = (size_t)job->tw * job->th, gb = group_bytes(job);
    for (int col = 0; col < tw; col++) {
        size_t i = (size_t)row * tw + col;
        const uint32_t *id = (const uint32_t *)(job->data) + 4 * i;
        if (id[0] == 0 || id[0] > scene->instance_count)
            continue;
        const texres__instance *in = &scene->instances[id[0] - 1];
        const texres__mesh *m = &scene->meshes[in->mesh];
        const texres__material *mat = m->material >= 0 ? &scene->materials[m->material] : NULL;
        int px = job->x0 + col, py = job->y0 + row;
        uint8_t *cnt = &job->count[i];
        int layer = job->peel ? job->layer : (*cnt & 0x7f);
        bool behind_glass = !job->peel && (*cnt & 0x80);
        if (job->peel) {
            *cnt = (uint8_t)(((*cnt & 0x7f) + 1) | (*cnt & 0x80) | (mat && mat->desc.transmission > 0 ? 0x80 : 0));
        } else if (layer >= job->opts->max_layers) {
            continue; /* the ray tracer stops after max_layers surfaces */
        }
        if (!job->peel && is_mirror(mat, job->opts)) {
            float fp = mirror_footprint(job, in, m, id[1], px, py);
            if (fp < job->mirror_min[worker])
                job->mirror_min[worker] = fp;
        }
        if (!mat || !mat->uv_set_mask)
            continue;
        texres__sample s;
        memset(&s, 0, sizeof s);
        s.pixel = (uint32_t)py * (uint32_t)job->view->prepass_width + (uint32_t)px;
        s.material = m->material;
        s.weight = job->view->weight;
        s.layer = (uint8_t)layer;
        if (behind_glass)
            s.flags |= TEXRES__SAMPLE_SPECULAR;
        if (id[3] & 128u)
            s.flags |= TEXRES__SAMPLE_DIFF_OK;
        for (int k = 0; k < TEXRES_MAX_UV_SETS; k++) {
            if (!(mat->uv_set_mask & (1u << k)) || !m->uvs[k])
                continue;
            int g = k / n, j = k % n;
            const uint8_t *base = job->data + (size_t)g * gb;
            const uint32_t *gid = (const uint32_t *)base + 4 * i;
            const float *jac = (const float *)(base + plane * 16) + ((size_t)j * plane + i) * 4;
            const float *uv = (const float *)(base + plane * (16 + (size_t)n * 16)) + ((size_t)j * plane + i) * 2;
            if (gid[0] != id[0]) /* not the same surface in a later pass: depth EQUAL lost it */
                continue;
            s.uv[k][0] = uv[0];
            s.uv[k][1] = uv[1];
            s.uv_at_mask |= (uint8_t)(1u << k);
            if ((gid[3] & (1u << j)) && (s.flags & TEXRES__SAMPLE_DIFF_OK)) {
                memcpy(s.jac[k], jac, sizeof s.jac[k]);
                s.uv_mask |= (uint8_t)(1u << k);
            }
        }
        job->hits[worker]++;
        if (!job->sink->emit(job->sink->user, worker, &s)) {
            atomic_store(&job->failed, 1);
            return;
        }
    }
}

/* Reads every target of every group of the layer into the PBO, maps it and
 * hands the samples to the sink on the context's threads. */
static texres_result read_layer(rs_state *st, rs_targets *targets, rs_job *job)
{
    int n = st->sets_per_pass;
    size_t plane = (size_t)job->tw * job->th, gb = group_bytes(job);
    glBindBuffer(GL_PIXEL_PACK_BUFFER, st->pbo);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    for (int g = 0; g < st->groups; g++) {
        glBindFramebuffer(GL_READ_FRAMEBUFFER, targets[g].fbo);
        size_t off = (size_t)g * gb;
        glReadBuffer(GL_COLOR_ATTACHMENT0);
        glReadPixels(0, 0, job->tw, job->th, GL_RGBA_INTEGER, GL_UNSIGNED_INT, (void *)off);
        for (int k = 0; k < n; k++) {
            glReadBuffer(GL_COLOR_ATTACHMENT1 + (GLenum)k);
            glReadPixels(0, 0, job->tw, job->th, GL_RGBA, GL_FLOAT, (void *)(off + plane * 16 + (size_t)k * plane * 16));
        }
        for (int k = 0; k < n; k++) {
            glReadBuffer(GL_COLOR_ATTACHMENT1 + (GLenum)(n + k));
            glReadPixels(0, 0, job->tw, job->th, GL_RG, GL_FLOAT,
                         (void *)(off + plane * (16 + (size_t)n * 16) + (size_t)k * plane * 8));
        }
    }
    job->data = glMapBufferRange(GL_PIXEL_PACK_BUFFER, 0, (GLsizeiptr)(gb * (size_t)st->groups), GL_MAP_READ_BIT);
    if (!job->data) {
        glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
        return texres__error(st->scene->ctx, TEXRES_ERROR_BACKEND, "raster: the read-back buffer does not map");
    }
    int cancelled = texres__parallel_for(st->scene->ctx, job->th, read_row, job, NULL);
    glUnmapBuffer(GL_PIXEL_PACK_BUFFER);
    glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
    job->data = NULL;
    if (cancelled)
        return texres__error(st->scene->ctx, TEXRES_ERROR_CANCELLED, "prepass: cancelled");
    if (atomic_load(&job->failed))
        return texres__error(st->scene->ctx, TEXRES_ERROR_OUT_OF_MEMORY, "prepass: out of memory for samples");
    return TEXRES_OK;
}

/* The paper's heuristics for what mirrors show, which a rasterizer cannot
 * follow: every textured surface may be seen in a visible mirror, at no
 * finer a footprint than the mirror's own (FOOTPRINT: a flat mirror shows
 * things farther away than itself), or at most as large as the screen
 * (CAP). Samples without UV positions: the content analysis weighs tiles by
 * the direct samples only. */
static bool mirror_samples(rs_state *st, const texres__view_setup *view, const texres__prepass_options *po,
                           float footprint, const texres__sample_sink *sink)
{
    const texres_scene *scene = st->scene;
    for (size_t i = 0; i < scene->instance_count; i++) {
        const texres__instance *in = &scene->instances[i];
        const texres__mesh *m = &scene->meshes[in->mesh];
        const texres__material *mat = m->material >= 0 ? &scene->materials[m->material] : NULL;
        if (!mat || !mat->uv_set_mask)
            continue;
        double a[3][3], cof[3][3];
        double det = fabs(texres__m4_cofactors(in->transform, a, cof));
        double lin = det > 0 ? cbrt(det) : 0;
        texres__sample s;
        memset(&s, 0, sizeof s);
        s.material = m->material;
        s.weight = view->weight;
        s.layer = 1;
        s.flags = TEXRES__SAMPLE_DIFF_OK | TEXRES__SAMPLE_SPECULAR;
        for (int k = 0; k < TEXRES_MAX_UV_SETS; k++) {
            if (!(mat->uv_set_mask & (1u << k)) || !m->uvs[k])
                continue;
            double j;
            if (po->raster_mirrors == TEXRES_RASTER_MIRRORS_CAP) {
                int side = view->render_width > view->render_height ? view->render_width : view->render_height;
                j = 1.0 / side;
            } else {
                if (!(lin > 0) || !(st->meshes[in->mesh].uv_per_unit[k] > 0))
                    continue;
                j = footprint * st->meshes[in->mesh].uv_per_unit[k] / lin;
            }
            s.jac[k][0] = s.jac[k][3] = (float)j;
            s.uv_mask |= (uint8_t)(1u << k);
        }
        if (s.uv_mask && !sink->emit(sink->user, 0, &s))
            return false;
    }
    return true;
}

static texres_result rs_run(void *state, const texres__view_setup *view, const texres__prepass_options *opts,
                            const texres__sample_sink *sink, texres__prepass_stats *stats)
{
    rs_state *st = state;
    texres_context *ctx = st->scene->ctx;
    /* the clip matrix below is a pinhole's; parallel rays would need their own */
    if (view->ymag > 0)
        return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED,
                             "raster: orthographic cameras are not supported by the raster pre-pass "
                             "(use --method raytrace)");
    if (!eglMakeCurrent(st->dpy, st->surface, st->surface, st->glctx))
        return texres__error(ctx, TEXRES_ERROR_BACKEND, "raster: eglMakeCurrent failed");
    snprintf(stats->device, sizeof stats->device, "%s", st->device);
    int workers = texres_context_threads(ctx);
    uint8_t *count = texres__calloc(ctx, (size_t)RS_TILE * RS_TILE, 1);
    float *mirror_min = texres__calloc(ctx, (size_t)workers, sizeof(float));
    uint64_t *hits = texres__calloc(ctx, (size_t)workers, sizeof(uint64_t));
    texres_result r = TEXRES_OK;
    if (!count || !mirror_min || !hits) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "raster: out of memory");
        goto done;
    }
    for (int w = 0; w < workers; w++)
        mirror_min[w] = INFINITY;
    double t_masks = texres__now_ms();
    r = ensure_alpha(st, view->prepass_width > view->prepass_height ? view->prepass_width : view->prepass_height,
                     opts->cache_dir, stats);
    if (r != TEXRES_OK)
        goto done;
    stats->setup_ms += texres__now_ms() - t_masks;

    /* (fx c, fy c, c) = B^-1 X for B = [dx dy dir00], X eye-relative */
    rs_frame fr = {.view = view};
    {
        double B[3][3] = {{view->dx.x, view->dy.x, view->dir00.x},
                          {view->dx.y, view->dy.y, view->dir00.y},
                          {view->dx.z, view->dy.z, view->dir00.z}};
        double c00 = B[1][1] * B[2][2] - B[1][2] * B[2][1], c01 = B[1][2] * B[2][0] - B[1][0] * B[2][2],
               c02 = B[1][0] * B[2][1] - B[1][1] * B[2][0];
        double det = B[0][0] * c00 + B[0][1] * c01 + B[0][2] * c02;
        if (!(fabs(det) > 0)) {
            r = texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "raster: degenerate view");
            goto done;
        }
        double inv[3][3] = {
            {c00, B[0][2] * B[2][1] - B[0][1] * B[2][2], B[0][1] * B[1][2] - B[0][2] * B[1][1]},
            {c01, B[0][0] * B[2][2] - B[0][2] * B[2][0], B[0][2] * B[1][0] - B[0][0] * B[1][2]},
            {c02, B[0][1] * B[2][0] - B[0][0] * B[2][1], B[0][0] * B[1][1] - B[0][1] * B[1][0]},
        };
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++)
                fr.binv[a][b] = inv[a][b] / det;
        /* the nearest depth drawn: relative to the scene's far reach, tiny
         * with reversed float depth (precision is relative there) */
        float lo[3], hi[3], reach = 1;
        if (texres__scene_bounds(st->scene, lo, hi))
            for (int k = 0; k < 3; k++) {
                float e = fmaxf(fabsf(lo[k] - (&view->eye.x)[k]), fabsf(hi[k] - (&view->eye.x)[k]));
                reach = fmaxf(reach, e);
            }
        fr.near_plane = reach * (st->clip_control ? 1e-7f : 1e-4f);
    }

    glUseProgram(st->program);
    glBindVertexArray(st->vao);
    if (st->clip_control)
        glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
    glEnable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glDisable(GL_BLEND);
    glUniform3f(st->u.dir00, view->dir00.x, view->dir00.y, view->dir00.z);
    glUniform3f(st->u.dx, view->dx.x, view->dx.y, view->dx.z);
    glUniform3f(st->u.dy, view->dy.x, view->dy.y, view->dy.z);
    glUniform2f(st->u.scale, (float)((double)view->render_width / view->prepass_width),
                (float)((double)view->render_height / view->prepass_height));
    glUniform1i(st->u.opaque_depth, 0);
    glUniform1i(st->u.prev_depth, 1);
    glUniform1i(st->u.alpha, 2);

    r = ensure_frame(st, view->prepass_width < RS_TILE ? view->prepass_width : RS_TILE,
                     view->prepass_height < RS_TILE ? view->prepass_height : RS_TILE);
    if (r != TEXRES_OK)
        goto done;
    int tiles_x = (view->prepass_width + RS_TILE - 1) / RS_TILE, tiles_y = (view->prepass_height + RS_TILE - 1) / RS_TILE;
    int peels = st->any_transparent ? opts->max_layers : 0;
    for (int ty = 0; ty < tiles_y && r == TEXRES_OK; ty++)
        for (int tx = 0; tx < tiles_x && r == TEXRES_OK; tx++) {
            int x0 = tx * RS_TILE, y0 = ty * RS_TILE;
            int tw = view->prepass_width - x0 < RS_TILE ? view->prepass_width - x0 : RS_TILE;
            int th = view->prepass_height - y0 < RS_TILE ? view->prepass_height - y0 : RS_TILE;
            float clip[16];
            tile_clip(st, &fr, x0, y0, tw, th, clip);
            glUniformMatrix4fv(st->u.clip, 1, GL_FALSE, clip);
            glUniform2f(st->u.tile0, (float)x0, (float)y0);
            memset(count, 0, (size_t)tw * th);
            rs_job job = {.st = st, .view = view, .opts = opts, .sink = sink, .x0 = x0, .y0 = y0,
                          .tw = tw, .th = th, .count = count, .mirror_min = mirror_min, .hits = hits};
            atomic_init(&job.failed, 0);
            /* opaque first: its depth bounds every peel */
            glUniform1i(st->u.peel, 0);
            draw_layer(st, view, st->opaque, st->depth_opaque, false, tw, th);
            stats->primary_rays += (uint64_t)tw * th;
            stats->rays += (uint64_t)tw * th;
            /* then BLEND and transmissive surfaces, nearest first, each
             * peel behind the one before and in front of the opaque depth,
             * writing no depth the opaque pass keeps */
            glActiveTexture(GL_TEXTURE0);
            glBindTexture(GL_TEXTURE_2D, st->depth_opaque);
            glUniform1i(st->u.peel, 1);
            for (int p = 0; p < peels && r == TEXRES_OK; p++) {
                glActiveTexture(GL_TEXTURE1);
                glBindTexture(GL_TEXTURE_2D, p ? st->depth_peel[(p - 1) & 1] : 0);
                glUniform1i(st->u.has_prev, p > 0);
                GLuint q;
                glGenQueries(1, &q);
                glBeginQuery(GL_ANY_SAMPLES_PASSED, q);
                draw_layer(st, view, st->peel, st->depth_peel[p & 1], true, tw, th);
                glEndQuery(GL_ANY_SAMPLES_PASSED);
                GLuint any = 0;
                glGetQueryObjectuiv(q, GL_QUERY_RESULT, &any);
                glDeleteQueries(1, &q);
                glActiveTexture(GL_TEXTURE1);
                glBindTexture(GL_TEXTURE_2D, 0);
                if (!any)
                    break;
                stats->rays += (uint64_t)tw * th;
                job.peel = true;
                job.layer = p;
                r = read_layer(st, st->peel, &job);
            }
            glActiveTexture(GL_TEXTURE0);
            glBindTexture(GL_TEXTURE_2D, 0);
            glUniform1i(st->u.peel, 0);
            if (r != TEXRES_OK)
                break;
            job.peel = false;
            r = read_layer(st, st->opaque, &job);
        }
    if (r == TEXRES_OK && glGetError() != GL_NO_ERROR)
        r = texres__error(ctx, TEXRES_ERROR_BACKEND, "raster: OpenGL error while drawing");
    if (r == TEXRES_OK && opts->raster_mirrors != TEXRES_RASTER_MIRRORS_OFF) {
        float fp = INFINITY;
        for (int w = 0; w < workers; w++)
            fp = fminf(fp, mirror_min[w]);
        if (isfinite(fp) && !mirror_samples(st, view, opts, fp, sink))
            r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "prepass: out of memory for samples");
    }
    for (int w = 0; w < workers; w++)
        stats->hits += hits[w];
done:
    eglMakeCurrent(st->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    texres__free(ctx, count);
    texres__free(ctx, mirror_min);
    texres__free(ctx, hits);
    return r;
}

const texres__prepass_backend texres__prepass_raster = {
    .name = "raster",
    .create = rs_create,
    .run = rs_run,
    .release = rs_release,
};
