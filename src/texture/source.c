/* Texture sources: checking and copying a texture's generator and
 * parameters into the scene, and making a procedural or command texture's pixels at the
 * size the bake asks for. Invariant: an external command is run from an
 * argv built here (posix_spawn, no shell), so nothing in a template or a
 * substituted value is ever interpreted by a shell. */
#include "texture.h"
#include "generators.h"
#include "../core/cache.h"
#include "../image/png.h"

#include <errno.h>
#include <math.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

extern char **environ;

static const char *tname(const texres_texture_desc *d)
{
    return d->name ? d->name : d->uri ? d->uri : "texture";
}

texres_result texres__texture_check(texres_context *ctx, const texres_texture_desc *desc)
{
    if (desc->source == TEXRES_SOURCE_PROCEDURAL && !desc->synthesize) {
        if (!desc->generator)
            return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT,
                                 "%s: procedural texture without a callback or a generator", tname(desc));
        const texres__generator *g = texres__generator_find(desc->generator);
        if (!g)
            return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: no generator named '%.64s'", tname(desc),
                                 desc->generator);
        texres__pvalue values[TEXRES__MAX_PARAMS];
        return texres__generator_parse(ctx, g, desc->params, desc->param_count, tname(desc), values);
    }
    if (desc->source == TEXRES_SOURCE_COMMAND && (!desc->command || !*desc->command))
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: command texture without a command",
                             tname(desc));
    return TEXRES_OK;
}

texres_result texres__texture_copy_params(texres_context *ctx, texres__texture *t, const texres_texture_desc *desc)
{
    t->generator = NULL, t->params = NULL, t->param_text = NULL;
    t->desc.generator = NULL, t->desc.params = NULL, t->desc.param_count = 0;
    if (!desc->generator)
        return TEXRES_OK;
    size_t text = 0;
    int n = desc->param_count > 0 && desc->params ? desc->param_count : 0;
    for (int i = 0; i < n; i++)
        text += strlen(desc->params[i].key ? desc->params[i].key : "") +
                strlen(desc->params[i].value ? desc->params[i].value : "") + 2;
    t->generator = texres__strdup(ctx, desc->generator);
    t->params = texres__calloc(ctx, (size_t)n + 1, sizeof *t->params);
    t->param_text = texres__alloc(ctx, text + 1);
    if (!t->generator || !t->params || !t->param_text) {
        texres__texture_free_params(ctx, t);
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", tname(desc));
    }
    char *p = t->param_text;
    for (int i = 0; i < n; i++) {
        const char *kv[2] = {desc->params[i].key ? desc->params[i].key : "",
                             desc->params[i].value ? desc->params[i].value : ""};
        for (int k = 0; k < 2; k++) {
            size_t len = strlen(kv[k]);
            memcpy(p, kv[k], len + 1);
            if (k == 0)
                t->params[i].key = p;
            else
                t->params[i].value = p;
            p += len + 1;
        }
    }
    t->desc.generator = t->generator;
    t->desc.params = t->params;
    t->desc.param_count = n;
    return TEXRES_OK;
}

void texres__texture_free_params(texres_context *ctx, texres__texture *t)
{
    texres__free(ctx, t->generator);
    texres__free(ctx, t->params);
    texres__free(ctx, t->param_text);
    t->generator = NULL, t->params = NULL, t->param_text = NULL;
}

/* ------------------------------------------------------------------ commands */

/* Splits a template into words at blanks; '...' keeps everything literally,
 * "..." keeps blanks, a backslash outside single quotes escapes the next
 * character. Then {w} {h} {channels} {out} are replaced inside each word.
 * Returns a NULL-terminated argv in one allocation, or NULL with *why set. */
static char **build_argv(texres_context *ctx, const char *tmpl, int w, int h, int channels, const char *out,
                         const char **why)
{
    char wbuf[16], hbuf[16], cbuf[16];
    snprintf(wbuf, sizeof wbuf, "%d", w);
    snprintf(hbuf, sizeof hbuf, "%d", h);
    snprintf(cbuf, sizeof cbuf, "%d", channels);
    const char *keys[4] = {"{w}", "{h}", "{channels}", "{out}"}, *vals[4] = {wbuf, hbuf, cbuf, out};
    size_t tl = strlen(tmpl), maxv = strlen(out) > 16 ? strlen(out) : 16;
    /* Every character may become a substituted value at worst. */
    size_t words_max = tl / 2 + 2, text_max = tl * (maxv + 1) + tl + 2;
    char *word = texres__alloc(ctx, tl + 1);
    char **argv = texres__calloc(ctx, 1, words_max * sizeof(char *) + text_max);
    if (!word || !argv) {
        texres__free(ctx, word);
        texres__free(ctx, argv);
        *why = "out of memory";
        return NULL;
    }
    char *text = (char *)(argv + words_max);
    size_t nw = 0, to = 0;
    const char *s = tmpl;
    for (;;) {
        while (*s == ' ' || *s == '\t' || *s == '\n')
            s++;
        if (!*s)
            break;
        size_t wl = 0;
        char quote = 0;
        while (*s && (quote || (*s != ' ' && *s != '\t' && *s != '\n'))) {
            char c = *s++;
            if (quote == '\'') {
                if (c == '\'')
                    quote = 0;
                else
                    word[wl++] = c;
            } else if (c == '\\' && *s) {
                word[wl++] = *s++;
            } else if (quote == '"' && c == '"') {
                quote = 0;
            } else if (!quote && (c == '\'' || c == '"')) {
                quote = c;
            } else {
                word[wl++] = c;
            }
        }
        if (quote) {
            texres__free(ctx, word);
            texres__free(ctx, argv);
            *why = "unterminated quote";
            return NULL;
        }
        word[wl] = 0;
        argv[nw++] = text + to;
        for (size_t i = 0; i < wl;) {
            int k = 0;
            for (; k < 4; k++)
                if (strncmp(word + i, keys[k], strlen(keys[k])) == 0)
                    break;
            if (k < 4) {
                size_t vl = strlen(vals[k]);
                memcpy(text + to, vals[k], vl);
                to += vl;
                i += strlen(keys[k]);
            } else {
                text[to++] = word[i++];
            }
        }
        text[to++] = 0;
    }
    texres__free(ctx, word);
    if (nw == 0) {
        texres__free(ctx, argv);
        *why = "empty command";
        return NULL;
    }
    argv[nw] = NULL;
    return argv;
}

static texres_result run_command(texres_context *ctx, const texres__texture *t, int w, int h, int channels,
                                 float *out)
{
    const char *name = tname(&t->desc);
    texres_result r = TEXRES_OK;
    const char *tmp = getenv("TMPDIR");
    char dir[4096], path[4200];
    snprintf(dir, sizeof dir, "%s/texres-cmd-XXXXXX", tmp && *tmp ? tmp : "/tmp");
    if (!mkdtemp(dir))
        return texres__error(ctx, TEXRES_ERROR_IO, "%s: cannot make a temporary folder: %s", name, strerror(errno));
    snprintf(path, sizeof path, "%s/out.png", dir);
    const char *why = NULL;
    char **argv = build_argv(ctx, t->desc.command, w, h, channels, path, &why);
    texres_image img = {0};
    if (!argv) {
        r = texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: command: %s", name, why);
        goto fail;
    }
    /* The command's stdout goes to our stderr: a tool's stdout may be a report. */
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, 2, 1);
    pid_t pid;
    int err = posix_spawnp(&pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (err) {
        r = texres__error(ctx, TEXRES_ERROR_IO, "%s: cannot run '%.200s': %s", name, argv[0], strerror(err));
        goto fail;
    }
    int status = 0;
    while (waitpid(pid, &status, 0) < 0)
        if (errno != EINTR) {
            r = texres__error(ctx, TEXRES_ERROR_IO, "%s: waiting for '%.200s': %s", name, argv[0], strerror(errno));
            goto fail;
        }
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        r = texres__error(ctx, TEXRES_ERROR_IO, "%s: '%.200s' failed (%s %d)", name, argv[0],
                          WIFEXITED(status) ? "exit status" : "signal",
                          WIFEXITED(status) ? WEXITSTATUS(status) : WTERMSIG(status));
        goto fail;
    }
    r = texres__png_load(ctx, path, &img);
    if (r != TEXRES_OK) {
        char inner[TEXRES__ERROR_MAX];
        snprintf(inner, sizeof inner, "%s", ctx->error);
        r = texres__error(ctx, r, "%s: the command's output: %s", name, inner);
        goto fail;
    }
    if (img.width != w || img.height != h) {
        r = texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: the command wrote %dx%d, not the %dx%d asked for",
                          name, img.width, img.height, w, h);
        goto fail;
    }
    for (size_t i = 0; i < (size_t)w * (size_t)h; i++) {
        float px[4];
        for (int k = 0; k < img.channels; k++)
            px[k] = img.pixels[i * (size_t)img.channels + (size_t)k] * (1.0f / 255.0f);
        texres__convert_pixel(px, img.channels, out + i * (size_t)channels, channels);
    }
fail:
    texres__free(ctx, img.pixels);
    texres__free(ctx, argv);
    unlink(path);
    rmdir(dir);
    return r;
}

/* ------------------------------------------------------------------ synthesis */

texres_result texres__texture_synthesize(texres_context *ctx, const texres__texture *t, int width, int height,
                                         int channels, float *out)
{
    const char *name = tname(&t->desc);
    if (!out || width < 1 || height < 1 || channels < 1 || channels > 4)
        return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "%s: bad synthesis request %dx%dx%d", name, width,
                             height, channels);
    if ((uint32_t)width > ctx->limits.max_image_side || (uint32_t)height > ctx->limits.max_image_side ||
        (uint64_t)width * (uint64_t)height > ctx->limits.max_image_texels)
        return texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: size %dx%d is over the limits", name, width, height);
    if (t->desc.source == TEXRES_SOURCE_COMMAND)
        return run_command(ctx, t, width, height, channels, out);
    if (t->desc.source != TEXRES_SOURCE_PROCEDURAL)
        return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED, "%s: an image texture is resized, not synthesized",
                             name);
    if (t->desc.synthesize) {
        int rc = t->desc.synthesize(t->desc.user, width, height, channels, out);
        if (rc)
            return texres__error(ctx, TEXRES_ERROR_BACKEND, "%s: the synthesis callback failed (%d)", name, rc);
        return TEXRES_OK;
    }
    /* The reference size goes to generators that need it (quilting scales
     * its exemplar by chosen/reference). */
    texres__synth_size size = {width, height, channels, 0, 0};
    texres_param params[TEXRES__MAX_PARAMS + 2];
    int n = t->desc.param_count < TEXRES__MAX_PARAMS ? t->desc.param_count : TEXRES__MAX_PARAMS;
    bool has_ref = false;
    for (int i = 0; i < n; i++) {
        params[i] = t->desc.params[i];
        has_ref |= !strcmp(params[i].key, "ref_width") || !strcmp(params[i].key, "ref_height");
    }
    const texres__generator *g = texres__generator_find(t->desc.generator);
    char rw[16], rh[16];
    if (g && !has_ref && t->desc.width > 0 && t->desc.height > 0) {
        for (int i = 0; i < g->param_count; i++)
            if (!strcmp(g->params[i].info.name, "ref_width")) {
                snprintf(rw, sizeof rw, "%d", t->desc.width);
                snprintf(rh, sizeof rh, "%d", t->desc.height);
                params[n++] = (texres_param){"ref_width", rw};
                params[n++] = (texres_param){"ref_height", rh};
                break;
            }
    }
    texres_result r = texres__generator_run(ctx, t->desc.generator, params, n, &size, out);
    if (r != TEXRES_OK && !strstr(ctx->error, name)) {
        char inner[TEXRES__ERROR_MAX];
        snprintf(inner, sizeof inner, "%s", ctx->error);
        texres__error(ctx, r, "%s: %s", name, inner);
    }
    return r;
}

/* ------------------------------------------------------------------ pixels */

void texres__texture_budget_item(const texres__texture *t, texres__budget_item *out)
{
    bool image = t->desc.source == TEXRES_SOURCE_IMAGE;
    int w = t->desc.width > 0 ? t->desc.width : image ? 1 : TEXRES__DEFAULT_REFERENCE,
        h = t->desc.height > 0 ? t->desc.height : image ? 1 : TEXRES__DEFAULT_REFERENCE;
    int b = image && t->desc.bytes_per_channel <= 1 ? 1 : 4;
    out->bytes = texres__pixel_bytes((uint64_t)w, (uint64_t)h, 4, (uint64_t)b);
    out->file = tname(&t->desc);
    snprintf(out->what, sizeof out->what, "decoding its %dx%d pixels", w, h);
}

texres_result texres__texture_read(texres_context *ctx, const texres__texture *t, const uint8_t **out_data,
                                   size_t *out_size, uint8_t **out_owned)
{
    *out_owned = NULL;
    if (t->encoded) {
        *out_data = t->encoded;
        *out_size = t->encoded_size;
        return TEXRES_OK;
    }
    const char *path = t->path ? t->path : t->uri;
    if (!path)
        return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED, "%s: no pixels", tname(&t->desc));
    texres_result r = texres__read_file(ctx, path, out_owned, out_size);
    *out_data = *out_owned;
    return r;
}

texres_result texres__texture_digest(texres_context *ctx, const texres__texture *t, const char *dir,
                                     uint64_t *out_digest, const uint8_t **out_data, size_t *out_size,
                                     uint8_t **out_owned)
{
    *out_data = NULL;
    *out_size = 0;
    *out_owned = NULL;
    const char *path = t->encoded ? NULL : t->path ? t->path : t->uri;
    texres__file_id id = {0};
    if (path && dir && texres__cache_digest_get(dir, path, out_digest, &id))
        return TEXRES_OK;
    texres_result r = texres__texture_read(ctx, t, out_data, out_size, out_owned);
    if (r != TEXRES_OK)
        return r;
    *out_digest = texres__hash64(*out_data, *out_size, 0);
    if (path && dir)
        texres__cache_digest_put(dir, path, &id, *out_digest);
    return TEXRES_OK;
}

texres_result texres__texture_pixels(texres_context *ctx, const texres__texture *t, const uint8_t *data, size_t size,
                                     texres__pixels *px)
{
    if (t->desc.source == TEXRES_SOURCE_IMAGE)
        return texres__image_decode(ctx, data, size, tname(&t->desc), px);
    int w = t->desc.width > 0 ? t->desc.width : TEXRES__DEFAULT_REFERENCE,
        h = t->desc.height > 0 ? t->desc.height : TEXRES__DEFAULT_REFERENCE;
    *px = (texres__pixels){.width = w, .height = h, .channels = 4, .bytes_per_channel = 4};
    texres_result r = texres__pixels_alloc(ctx, px, tname(&t->desc));
    if (r != TEXRES_OK)
        return r;
    r = texres__texture_synthesize(ctx, t, w, h, 4, px->data);
    if (r != TEXRES_OK) {
        texres__pixels_free(ctx, px);
        return r;
    }
    /* Sources give sRGB-encoded floats; as 16-bit samples they are what an
     * image holds (the resizer takes float images as linear). In place:
     * sample i's 2 bytes never pass float i's 4. */
    float *f = px->data;
    uint16_t *q = px->data;
    size_t n = (size_t)w * (size_t)h * 4;
    for (size_t i = 0; i < n; i++) {
        float v = f[i];
        q[i] = (uint16_t)lrintf((v > 0 ? (v < 1 ? v : 1) : 0) * 65535.0f);
    }
    px->bytes_per_channel = 2;
    return TEXRES_OK;
}

bool texres__kind_is_color(texres_kind k)
{
    return k == TEXRES_KIND_BASE_COLOR || k == TEXRES_KIND_EMISSIVE || k == TEXRES_KIND_SHEEN_COLOR ||
           k == TEXRES_KIND_SPECULAR_COLOR || k == TEXRES_KIND_DIFFUSE_TRANSMISSION_COLOR;
}

texres__resize_kind texres__resize_kind_of(uint32_t kinds)
{
    if (kinds & (1u << TEXRES_KIND_NORMAL | 1u << TEXRES_KIND_CLEARCOAT_NORMAL))
        return TEXRES__RESIZE_NORMAL;
    for (int k = 0; k < TEXRES_KIND_COUNT; k++)
        if ((kinds & (1u << k)) && texres__kind_is_color((texres_kind)k))
            return TEXRES__RESIZE_COLOR;
    return TEXRES__RESIZE_DATA;
}
