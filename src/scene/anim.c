/* Animation sampling and camera placement in time: a node's local TRS at
 * time t from its channels (glTF 2.0 §3.11: LINEAR, slerp for rotations,
 * STEP, CUBICSPLINE with tangents scaled by the key interval), composed up
 * the parent chain exactly as the glTF reader composes the rest pose, so a
 * scene sampled where nothing moves gives the reader's cameras bit for bit. */
#include "scene.h"

#include <math.h>
#include <string.h>

void texres__trs_matrix(const float t[3], const float q[4], const float s[3], float m[16])
{
    float x = q[0], y = q[1], z = q[2], w = q[3];
    float rot[9] = {
        1 - 2 * (y * y + z * z), 2 * (x * y + z * w),     2 * (x * z - y * w),
        2 * (x * y - z * w),     1 - 2 * (x * x + z * z), 2 * (y * z + x * w),
        2 * (x * z + y * w),     2 * (y * z - x * w),     1 - 2 * (x * x + y * y),
    };
    for (int c = 0; c < 3; c++) {
        for (int row = 0; row < 3; row++)
            m[c * 4 + row] = rot[c * 3 + row] * s[c];
        m[c * 4 + 3] = 0;
    }
    m[12] = t[0], m[13] = t[1], m[14] = t[2], m[15] = 1;
}

static void normalize4(float q[4])
{
    double l = sqrt((double)q[0] * q[0] + (double)q[1] * q[1] + (double)q[2] * q[2] + (double)q[3] * q[3]);
    if (!(l > 1e-12)) {
        q[0] = q[1] = q[2] = 0;
        q[3] = 1;
        return;
    }
    for (int k = 0; k < 4; k++)
        q[k] = (float)(q[k] / l);
}

/* Shortest-arc spherical interpolation from a to b at s in [0, 1]. */
static void slerp(const float *a, const float *b, double s, float out[4])
{
    double d = 0, bb[4];
    for (int k = 0; k < 4; k++)
        d += (double)a[k] * b[k];
    double sign = d < 0 ? -1 : 1;
    d *= sign;
    for (int k = 0; k < 4; k++)
        bb[k] = sign * b[k];
    double wa, wb;
    if (d > 0.9995) { /* nearly parallel: lerp, normalized below */
        wa = 1 - s;
        wb = s;
    } else {
        double th = acos(d), sn = sin(th);
        wa = sin((1 - s) * th) / sn;
        wb = sin(s * th) / sn;
    }
    for (int k = 0; k < 4; k++)
        out[k] = (float)(wa * a[k] + wb * bb[k]);
    normalize4(out);
}

/* The channel's value at time t into out (ncomp floats). */
static void channel_sample(const texres__anim_channel *c, double t, float *out)
{
    int n = c->path == TEXRES__ANIM_ROTATION ? 4 : 3;
    bool cubic = c->interp == TEXRES__INTERP_CUBIC;
    /* key k's value: values[k * n] (LINEAR, STEP) or values[(3k + 1) * n] (CUBICSPLINE) */
#define KEY(k) (c->values + (size_t)(cubic ? 3 * (size_t)(k) + 1 : (size_t)(k)) * (size_t)n)
    uint32_t last = c->count - 1;
    if (c->count == 1 || t <= c->times[0]) {
        memcpy(out, KEY(0), (size_t)n * sizeof *out);
        return;
    }
    if (t >= c->times[last]) {
        memcpy(out, KEY(last), (size_t)n * sizeof *out);
        return;
    }
    uint32_t lo = 0, hi = last; /* times[lo] <= t < times[hi] */
    while (hi - lo > 1) {
        uint32_t mid = lo + (hi - lo) / 2;
        if (c->times[mid] <= t)
            lo = mid;
        else
            hi = mid;
    }
    double td = (double)c->times[hi] - c->times[lo], s = td > 0 ? (t - c->times[lo]) / td : 0;
    if (c->interp == TEXRES__INTERP_STEP) {
        memcpy(out, KEY(lo), (size_t)n * sizeof *out);
    } else if (cubic) {
        const float *v0 = KEY(lo), *b0 = v0 + n, *v1 = KEY(hi), *a1 = v1 - n;
        double s2 = s * s, s3 = s2 * s;
        double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
        for (int k = 0; k < n; k++)
            out[k] = (float)(h00 * v0[k] + h10 * td * b0[k] + h01 * v1[k] + h11 * td * a1[k]);
        if (n == 4)
            normalize4(out);
    } else if (n == 4) {
        slerp(KEY(lo), KEY(hi), s, out);
    } else {
        const float *v0 = KEY(lo), *v1 = KEY(hi);
        for (int k = 0; k < n; k++)
            out[k] = (float)((1 - s) * v0[k] + s * v1[k]);
    }
#undef KEY
}

static void local_at(const texres_scene *scene, int node, double t, float out[16])
{
    const texres__anim_node *nd = &scene->anim_nodes[node];
    if (nd->has_matrix) {
        memcpy(out, nd->matrix, 16 * sizeof *out);
        return;
    }
    float tr[3], q[4], s[3];
    memcpy(tr, nd->t, sizeof tr);
    memcpy(q, nd->r, sizeof q);
    memcpy(s, nd->s, sizeof s);
    bool moved = false;
    for (size_t i = 0; i < scene->anim_channel_count; i++) {
        const texres__anim_channel *c = &scene->anim_channels[i];
        if (c->node != node)
            continue;
        channel_sample(c, t, c->path == TEXRES__ANIM_TRANSLATION ? tr : c->path == TEXRES__ANIM_ROTATION ? q : s);
        moved = true;
    }
    (void)moved;
    texres__trs_matrix(tr, q, s, out);
}

void texres__anim_world(const texres_scene *scene, int node, double t, float out[16])
{
    /* root first: world = local(root) * ... * local(node), as the reader's
     * top-down walk multiplies (depth is bounded by the reader's limit) */
    int chain[64], depth = 0;
    float w[16], l[16];
    for (int i = node; i >= 0 && depth < 64; i = scene->anim_nodes[i].parent)
        chain[depth++] = i;
    if (depth == 64 && scene->anim_nodes[chain[63]].parent >= 0) {
        /* deeper than the buffer: compose the rest iteratively from the top */
        float up[16];
        texres__anim_world(scene, scene->anim_nodes[chain[63]].parent, t, up);
        local_at(scene, chain[63], t, l);
        texres__m4_mul(up, l, w);
    } else {
        local_at(scene, chain[depth - 1], t, w);
    }
    for (int k = depth - 2; k >= 0; k--) {
        local_at(scene, chain[k], t, l);
        texres__m4_mul(w, l, w);
    }
    memcpy(out, w, sizeof w);
}

bool texres__camera_from_world(const float world[16], float yfov, const char *name, texres_camera_desc *out)
{
    texres__v3 pos = texres__m4_point(world, texres__v3_make(0, 0, 0));
    texres__v3 fwd = texres__m4_vector(world, texres__v3_make(0, 0, -1));
    texres__v3 up = texres__m4_vector(world, texres__v3_make(0, 1, 0));
    if (!(texres__v3_length(fwd) > 0) || !(texres__v3_length(up) > 0))
        return false;
    fwd = texres__v3_scale(texres__v3_normalize(fwd), texres__far_reach(pos));
    up = texres__v3_normalize(up);
    *out = (texres_camera_desc){
        .name = name,
        .position = {pos.x, pos.y, pos.z},
        .target = {pos.x + fwd.x, pos.y + fwd.y, pos.z + fwd.z},
        .up = {up.x, up.y, up.z},
        .yfov = yfov,
    };
    return true;
}

texres_result texres__anim_camera(const texres_scene *scene, int camera, double t, texres_camera_desc *out)
{
    if (camera < 0 || (size_t)camera >= scene->camera_count)
        return texres__error(scene->ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: no camera %d (the scene has %zu)",
                             scene->path ? scene->path : "scene", camera, scene->camera_count);
    const texres__camera *c = &scene->cameras[camera];
    if (c->node < 0 || (size_t)c->node >= scene->anim_node_count || !scene->anim_channel_count) {
        *out = c->desc;
        return TEXRES_OK;
    }
    float w[16];
    texres__anim_world(scene, c->node, t, w);
    bool placed = texres__camera_from_world(w, c->desc.yfov, c->desc.name, out);
    out->xmag = c->desc.xmag; /* an orthographic camera keeps its magnitudes */
    out->ymag = c->desc.ymag;
    if (!placed || texres__camera_problem(out))
        return texres__error(scene->ctx, TEXRES_ERROR_INVALID_DATA, "%s: camera %d at time %g: its node's transform "
                             "collapses or leaves the valid range", scene->path ? scene->path : "scene", camera, t);
    return TEXRES_OK;
}

/* Whether a channel moves node i or one of its ancestors. */
static bool node_moves(const texres_scene *scene, int i, const bool *animated)
{
    for (int depth = 0; i >= 0 && depth < (1 << 20); i = scene->anim_nodes[i].parent, depth++)
        if (animated[i])
            return true;
    return false;
}

bool texres__anim_instances(const texres_scene *scene, double t, float *out)
{
    if (!scene->anim_channel_count || !scene->anim_node_count)
        return false;
    bool *animated = texres__calloc(scene->ctx, scene->anim_node_count + 1, sizeof *animated);
    if (!animated)
        return false;
    for (size_t c = 0; c < scene->anim_channel_count; c++)
        animated[scene->anim_channels[c].node] = true;
    bool any = false;
    for (size_t i = 0; i < scene->instance_count; i++) {
        const texres__instance *in = &scene->instances[i];
        float *m = out + 16 * i;
        memcpy(m, in->transform, 16 * sizeof *m);
        if (in->node < 0 || (size_t)in->node >= scene->anim_node_count || !node_moves(scene, in->node, animated))
            continue;
        float w[16];
        texres__anim_world(scene, in->node, t, w);
        const texres__mesh *mesh = &scene->meshes[in->mesh];
        const char *why = texres__transform_problem(w, mesh->bounds_min, mesh->bounds_max);
        if (why) {
            texres__log(scene->ctx, TEXRES_LOG_WARNING, "%s: node %d at time %g: %s; kept at rest",
                        scene->path ? scene->path : "scene", in->node, t, why);
            continue;
        }
        memcpy(m, w, sizeof w);
        any = true;
    }
    texres__free(scene->ctx, animated);
    return any;
}
