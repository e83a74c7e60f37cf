/* The assimp reader when texres is built without assimp
 * (-DTEXRES_WITH_ASSIMP=OFF): every format but glTF is refused by name, so
 * the caller learns which build option it lacks. */
#include "scene.h"

texres_result texres__assimp_load(texres_scene *scene, const char *path, const texres_load_options *opts)
{
    (void)opts;
    return texres__error(scene->ctx, TEXRES_ERROR_UNSUPPORTED,
                         "%s: built without assimp, only glTF is read (TEXRES_WITH_ASSIMP=OFF)", path);
}
