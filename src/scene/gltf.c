/* glTF 2.0 reader (placeholder until the real reader lands). */
#include "scene.h"

texres_result texres__gltf_load(texres_scene *scene, const char *path, const texres_load_options *opts)
{
    (void)opts;
    return texres__error(scene->ctx, TEXRES_ERROR_UNSUPPORTED, "%s: glTF reader not built yet", path);
}
