/* Sample storage shared by the backends and the estimate: blocks owned by a
 * texres__samples, freed together. */
#include "prepass.h"

#include <string.h>

void texres__samples_clear(texres_context *ctx, texres__samples *s)
{
    for (size_t i = 0; i < s->count; i++)
        texres__free(ctx, s->blocks[i].data);
    texres__free(ctx, s->blocks);
    memset(s, 0, sizeof *s);
}
