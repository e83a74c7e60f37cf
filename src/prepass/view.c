/* Views: from the public texres_view (camera id, look-at or framing) to a
 * pinhole or orthographic setup whose pixel steps are exactly one
 * final-render pixel. */
#include "prepass.h"

#include <math.h>

static texres_result setup_camera(const texres_scene *scene, const texres_camera_desc *cam, int w, int h,
                                  float prepass_scale, texres__view_setup *out)
{
    texres_context *ctx = scene->ctx;
    texres__v3 eye = texres__v3_make(cam->position[0], cam->position[1], cam->position[2]);
    texres__v3 target = texres__v3_make(cam->target[0], cam->target[1], cam->target[2]);
    texres__v3 up = texres__v3_make(cam->up[0], cam->up[1], cam->up[2]);
    if (up.x == 0 && up.y == 0 && up.z == 0)
        up = texres__v3_make(0, 1, 0);
    float yfov = cam->yfov > 0 ? cam->yfov : TEXRES__DEFAULT_YFOV;
    if (!(yfov > 1e-4f && yfov < 3.1f))
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "view: field of view %g rad is out of range",
                             (double)yfov);
    const char *why = texres__camera_problem(cam);
    if (why)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "view: camera %s", why);
    texres__v3 fwd = texres__v3_sub(target, eye);
    float fl = texres__v3_length(fwd);
    if (!(fl > 0) || !isfinite(fl))
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "view: camera position equals its target");
    fwd = texres__v3_scale(fwd, 1.0f / fl);
    texres__v3 right = texres__v3_cross(fwd, up);
    if (!(texres__v3_length(right) > 1e-6f)) {
        /* up parallel to the view direction: pick any perpendicular up */
        up = fabsf(fwd.y) < 0.9f ? texres__v3_make(0, 1, 0) : texres__v3_make(1, 0, 0);
        right = texres__v3_cross(fwd, up);
    }
    right = texres__v3_normalize(right);
    texres__v3 cup = texres__v3_cross(right, fwd); /* unit, orthogonal */

    float half_h = tanf(yfov * 0.5f);
    float half_w = half_h * (float)w / (float)h;
    out->render_width = w;
    out->render_height = h;
    double scale = prepass_scale;
    if (scale == 0)
        scale = fmin(1, fmax(TEXRES__PREPASS_SCALE, sqrt(TEXRES__PREPASS_MIN_PIXELS / ((double)w * (double)h))));
    int pw = (int)lround(w * scale), ph = (int)lround(h * scale);
    out->prepass_width = pw < 1 ? 1 : pw;
    out->prepass_height = ph < 1 ? 1 : ph;
    out->forward = fwd;
    out->yfov = yfov;
    out->position = eye;
    if (cam->ymag > 0) {
        /* parallel rays along fwd from the plane through the camera; glTF's
         * projection maps [-xmag, xmag] x [-ymag, ymag] onto the image */
        float ymag = cam->ymag, xmag = cam->xmag > 0 ? cam->xmag : cam->ymag * (float)w / (float)h;
        out->xmag = xmag;
        out->ymag = ymag;
        out->odx = texres__v3_scale(right, 2.0f * xmag / (float)w);
        out->ody = texres__v3_scale(cup, -2.0f * ymag / (float)h);
        out->eye = texres__v3_add(eye, texres__v3_add(texres__v3_scale(right, -xmag), texres__v3_scale(cup, ymag)));
        out->dir00 = fwd;
        out->dx = out->dy = texres__v3_make(0, 0, 0);
        out->yfov = 0;
        out->weight = (float)((double)w * h / ((double)out->prepass_width * out->prepass_height));
        return TEXRES_OK;
    }
    out->eye = eye;
    out->odx = out->ody = texres__v3_make(0, 0, 0);
    out->xmag = out->ymag = 0;
    out->dx = texres__v3_scale(right, 2.0f * half_w / (float)w);
    out->dy = texres__v3_scale(cup, -2.0f * half_h / (float)h);
    /* top-left corner of the image plane at distance 1 */
    out->dir00 = texres__v3_add(fwd, texres__v3_add(texres__v3_scale(right, -half_w), texres__v3_scale(cup, half_h)));
    out->weight = (float)((double)w * h / ((double)out->prepass_width * out->prepass_height));
    return TEXRES_OK;
}

/* Looks at the bounds' centre from the front (+Z), a little above, from the
 * nearest distance at which all eight corners of the box are inside the
 * frustum, with a 5% margin. */
static texres_result frame_bounds(const texres_scene *scene, float yfov, int w, int h, texres_camera_desc *out)
{
    float lo[3], hi[3];
    if (!texres__scene_bounds(scene, lo, hi))
        return texres__error(scene->ctx, TEXRES_ERROR_INVALID_DATA, "%s: scene is empty, nothing to frame",
                             scene->path ? scene->path : "scene");
    if (!(yfov > 0))
        yfov = TEXRES__DEFAULT_YFOV;
    texres__v3 c = texres__v3_make((lo[0] + hi[0]) * 0.5f, (lo[1] + hi[1]) * 0.5f, (lo[2] + hi[2]) * 0.5f);
    texres__v3 back = texres__v3_normalize(texres__v3_make(0, 0.3f, 1)); /* from the target to the eye */
    texres__v3 right = texres__v3_normalize(texres__v3_cross(texres__v3_make(0, 1, 0), back));
    texres__v3 up = texres__v3_cross(back, right);
    float ty = tanf(yfov * 0.5f), tx = ty * (float)w / (float)h;
    float dist = 0;
    for (int k = 0; k < 8; k++) {
        texres__v3 o = texres__v3_sub(texres__v3_make(k & 1 ? hi[0] : lo[0], k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]), c);
        /* depth of the corner = dist - o.back; it must see |o.right| and |o.up| */
        float need_x = texres__v3_dot(o, back) + fabsf(texres__v3_dot(o, right)) / tx;
        float need_y = texres__v3_dot(o, back) + fabsf(texres__v3_dot(o, up)) / ty;
        dist = fmaxf(dist, fmaxf(need_x, need_y));
    }
    float extent = texres__v3_length(texres__v3_make(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]));
    if (!(dist > 0))
        dist = extent > 0 ? extent : 1;
    dist *= 1.05f;
    texres__v3 eye = texres__v3_add(c, texres__v3_scale(back, dist));
    *out = (texres_camera_desc){
        .name = "framed",
        .position = {eye.x, eye.y, eye.z},
        .target = {c.x, c.y, c.z},
        .up = {0, 1, 0},
        .yfov = yfov,
    };
    return TEXRES_OK;
}

texres_result texres__view_resolve(const texres_scene *scene, const texres_view *view, float prepass_scale,
                                   texres__view_setup *out)
{
    texres_context *ctx = scene->ctx;
    int w = view->width ? view->width : TEXRES__DEFAULT_WIDTH, h = view->height ? view->height : TEXRES__DEFAULT_HEIGHT;
    if (w < 1 || h < 1 || w > 65536 || h > 65536)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "view: render size %dx%d is out of range", w, h);
    texres_camera_desc cam = {0};
    texres_view_kind kind = view->kind;
    if (kind == TEXRES_VIEW_AUTO)
        kind = scene->camera_count ? TEXRES_VIEW_CAMERA : TEXRES_VIEW_FRAME;
    switch (kind) {
    case TEXRES_VIEW_CAMERA: {
        int id = view->kind == TEXRES_VIEW_AUTO ? 0 : view->camera;
        if (id < 0 || id >= (int)scene->camera_count)
            return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: no camera %d (the scene has %zu)",
                                 scene->path ? scene->path : "scene", id, scene->camera_count);
        cam = scene->cameras[id].desc;
        break;
    }
    case TEXRES_VIEW_LOOKAT:
        cam = view->lookat;
        break;
    case TEXRES_VIEW_FRAME: {
        texres_result r = frame_bounds(scene, view->lookat.yfov, w, h, &cam);
        if (r != TEXRES_OK)
            return r;
        break;
    }
    default:
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "view: unknown kind %d", (int)view->kind);
    }
    return setup_camera(scene, &cam, w, h, prepass_scale, out);
}
