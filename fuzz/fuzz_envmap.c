/* The renderer's environment maps: Radiance .hdr (input starting "#?") or
 * OpenEXR, read from a file as `texres render --env` does. */
#include "fuzz.h"
#include "render/render.h"

#include <string.h>
#include <unistd.h>

int fuzz_run_file(const char *path)
{
    texres_context *ctx = fuzz_context();
    if (!ctx)
        return 0;
    texres__envmap env;
    if (texres__envmap_load(ctx, path, &env) == TEXRES_OK)
        texres__envmap_release(ctx, &env);
    texres_context_release(ctx);
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    bool hdr = size >= 2 && memcmp(data, "#?", 2) == 0;
    const char *path = fuzz_write(hdr ? "env.hdr" : "env.exr", data, size);
    if (path) {
        fuzz_run_file(path);
        unlink(path);
    }
    return 0;
}
