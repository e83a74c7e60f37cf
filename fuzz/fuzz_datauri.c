/* Data URIs and relative URIs, as the glTF reader and the bake read them. */
#include "fuzz.h"
#include "core/core.h"
#include "scene/uri.h"

#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    texres_context *ctx = fuzz_context();
    char *s = malloc(size + 1);
    if (ctx && s) {
        memcpy(s, data, size);
        s[size] = 0;
        uint8_t *out = NULL;
        size_t n = 0, mlen = 0;
        const char *mime = NULL;
        if (texres__data_uri_decode(ctx, s, &out, &n, &mime, &mlen) == TEXRES_OK) {
            volatile uint8_t sink = 0;
            for (size_t i = 0; i < n; i++)
                sink ^= out[i];
            for (size_t i = 0; i < mlen; i++)
                sink ^= (uint8_t)mime[i];
            (void)sink;
        }
        texres__free(ctx, out);
        char *path = NULL;
        texres__uri_resolve(ctx, "scenes/", s, &path);
        texres__free(ctx, path);
    }
    free(s);
    texres_context_release(ctx);
    return 0;
}
