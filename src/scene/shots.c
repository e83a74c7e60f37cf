/* Many views: the sample times of an animation, a camera placed at each,
 * and orbits around the scene's bounds. Everything here only fills
 * caller-owned arrays of texres_view; the estimate takes them as any views. */
#include "scene.h"

#include <math.h>

void texres_scene_get_animation_range(const texres_scene *scene, double *out_start, double *out_end)
{
    double a = 0, b = 0;
    if (scene && scene->anim_channel_count) {
        a = scene->anim_start;
        b = scene->anim_end;
    }
    if (out_start)
        *out_start = a;
    if (out_end)
        *out_end = b;
}

texres_result texres_scene_get_camera_at(const texres_scene *scene, int id, double time, texres_camera_desc *out)
{
    if (!scene || !out)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    if (!isfinite(time))
        return texres__error(scene->ctx, TEXRES_ERROR_INVALID_ARGUMENT, "camera: time %g is not finite", time);
    return texres__anim_camera(scene, id, time, out);
}

texres_result texres_scene_frame_times(const texres_scene *scene, const texres_frames_options *opts, double *out,
                                       int capacity, int *out_count)
{
    if (!scene || !out_count)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    texres_context *ctx = scene->ctx;
    texres_frames_options o = opts ? *opts : (texres_frames_options){0};
    if (o.start == 0 && o.end == 0)
        texres_scene_get_animation_range(scene, &o.start, &o.end);
    if (!isfinite(o.start) || !isfinite(o.end) || o.end < o.start)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "frames: time range %g:%g is empty or not finite",
                             o.start, o.end);
    if (o.frames < 0 || !(o.fps >= 0) || !isfinite(o.fps))
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "frames: %d frames at %g fps", o.frames, o.fps);
    if (o.fps == 0)
        o.fps = TEXRES__DEFAULT_FPS;
    double n = o.frames > 0 ? o.frames : floor((o.end - o.start) * o.fps * (1 + 1e-12)) + 1;
    if (!(n <= TEXRES_MAX_VIEWS))
        return texres__error(ctx, TEXRES_ERROR_LIMIT, "frames: %.0f frames, more than %d", n, TEXRES_MAX_VIEWS);
    int count = (int)n;
    if (out) {
        if (capacity < count)
            return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "frames: room for %d times, need %d", capacity,
                                 count);
        for (int i = 0; i < count; i++)
            out[i] = o.frames > 0 ? (count > 1 ? o.start + (o.end - o.start) * i / (count - 1) : o.start)
                                  : o.start + i / o.fps;
    }
    *out_count = count;
    return TEXRES_OK;
}

texres_result texres_view_animation(const texres_scene *scene, int camera, const double *times, int count, int width,
                                    int height, texres_view *out)
{
    if (!scene || (count > 0 && (!times || !out)) || count < 0)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    for (int i = 0; i < count; i++) {
        texres_view v = {.width = width, .height = height, .kind = TEXRES_VIEW_LOOKAT, .timed = 1, .time = times[i]};
        texres_result r = texres_scene_get_camera_at(scene, camera, times[i], &v.lookat);
        if (r != TEXRES_OK)
            return r;
        out[i] = v;
    }
    return TEXRES_OK;
}

texres_result texres_view_orbit(const texres_scene *scene, const texres_orbit_options *opts, texres_view *out)
{
    if (!scene || !out)
        return TEXRES_ERROR_INVALID_ARGUMENT;
    texres_context *ctx = scene->ctx;
    texres_orbit_options o = opts ? *opts : (texres_orbit_options){0};
    if (o.count == 0)
        o.count = TEXRES__DEFAULT_ORBIT_COUNT;
    if (o.yfov == 0)
        o.yfov = TEXRES__DEFAULT_YFOV;
    int w = o.width ? o.width : TEXRES__DEFAULT_WIDTH, h = o.height ? o.height : TEXRES__DEFAULT_HEIGHT;
    if (o.count < 0 || o.count > TEXRES_MAX_VIEWS || !(o.elevation_min >= -89 && o.elevation_min <= 89) ||
        !(o.elevation_max >= -89 && o.elevation_max <= 89) || o.elevation_max < o.elevation_min ||
        !(o.yfov > 1e-4f && o.yfov < 3.1f) || !(o.distance >= 0) || !isfinite(o.distance) || w < 1 || h < 1)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT,
                             "orbit: %d views, elevation %g:%g, yfov %g, distance %g are out of range", o.count,
                             (double)o.elevation_min, (double)o.elevation_max, (double)o.yfov, (double)o.distance);
    float lo[3], hi[3];
    if (!texres__scene_bounds(scene, lo, hi))
        return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: scene is empty, nothing to orbit",
                             scene->path ? scene->path : "scene");
    double c[3], r2 = 0;
    for (int a = 0; a < 3; a++) {
        c[a] = 0.5 * ((double)lo[a] + hi[a]);
        r2 += 0.25 * ((double)hi[a] - lo[a]) * ((double)hi[a] - lo[a]);
    }
    double radius = sqrt(r2) > 1e-6 ? sqrt(r2) : 1e-6;
    /* the sphere is inside the frustum when the distance is radius over the
     * sine of the narrower half-angle */
    double ty = tan(o.yfov * 0.5), tx = ty * w / h, half = atan(tx < ty ? tx : ty);
    double dist = o.distance > 0 ? o.distance : 1.05 * radius / sin(half);
    const double golden = M_PI * (3 - sqrt(5.0));
    for (int i = 0; i < o.count; i++) {
        bool ring = o.elevation_max == o.elevation_min || o.count == 1;
        double el = ring ? o.elevation_min
                         : o.elevation_min + (o.elevation_max - o.elevation_min) * (double)i / (o.count - 1);
        double az = ring ? 2 * M_PI * i / o.count : golden * i;
        el *= M_PI / 180;
        double d[3] = {cos(el) * sin(az), sin(el), cos(el) * cos(az)}; /* from the centre to the eye; 0: +Z */
        texres_view *v = &out[i];
        *v = (texres_view){.width = o.width, .height = o.height, .kind = TEXRES_VIEW_LOOKAT};
        v->lookat.name = "orbit";
        v->lookat.yfov = o.yfov;
        v->lookat.up[1] = 1;
        for (int a = 0; a < 3; a++) {
            v->lookat.position[a] = (float)(c[a] + dist * d[a]);
            v->lookat.target[a] = (float)c[a];
        }
        const char *why = texres__camera_problem(&v->lookat);
        if (why)
            return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "orbit: view %d: camera %s", i, why);
    }
    return TEXRES_OK;
}
