/* The glTF document layer (see gltfdoc.h): container, JSON, buffers.
 * Invariant: every pointer into the document (JSON text, BIN chunk) lies
 * inside the one file buffer it owns, checked against the lengths the
 * container gives before it is handed out. */
#include "gltfdoc.h"
#include "uri.h"

#include <cjson/cJSON.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#define GLB_MAGIC 0x46546C67u /* "glTF" */
#define GLB_JSON 0x4E4F534Au  /* "JSON" */
#define GLB_BIN 0x004E4942u   /* "BIN\0" */

static texres_result derr(texres__gltf_doc *d, texres_result code, const char *fmt, ...) TEXRES__PRINTF(3, 4);
static texres_result derr(texres__gltf_doc *d, texres_result code, const char *fmt, ...)
{
    char buf[TEXRES__ERROR_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    return texres__error(d->ctx, code, "%s: %s", d->path, buf);
}

static uint32_t rd_le32(const uint8_t *p)
{
    return (uint32_t)p[3] << 24 | (uint32_t)p[2] << 16 | (uint32_t)p[1] << 8 | p[0];
}

static bool is_json_space(uint8_t c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == 0; }

static texres_result parse_json(texres__gltf_doc *d, const uint8_t *json, size_t len, unsigned flags)
{
    size_t tlen = len;
    while (tlen && json[tlen - 1] == 0) /* NUL padding some writers leave in the JSON chunk */
        tlen--;
    d->json = (const char *)json, d->json_len = tlen;
    if (len >= 3 && json[0] == 0xef && json[1] == 0xbb && json[2] == 0xbf) { /* a BOM, against the spec but seen */
        json += 3;
        len -= 3;
    }
    const char *end = NULL;
    d->root = cJSON_ParseWithLengthOpts((const char *)json, len, &end, 0);
    if (!d->root) {
        size_t at = end && end >= (const char *)json ? (size_t)(end - (const char *)json) : 0;
        return derr(d, TEXRES_ERROR_INVALID_DATA, "JSON syntax error at byte %zu", at);
    }
    for (size_t i = (size_t)(end - (const char *)json); i < len; i++)
        if (!is_json_space(json[i]))
            return derr(d, TEXRES_ERROR_INVALID_DATA, "JSON has trailing data at byte %zu", i);
    if (!cJSON_IsObject(d->root))
        return derr(d, TEXRES_ERROR_INVALID_DATA, "JSON top level is not an object");
    if (flags & TEXRES__GLTF_DOC_SPANS)
        return texres__jtext_parse(d->ctx, d->json, d->json_len, d->path, &d->spans);
    return TEXRES_OK;
}

static texres_result parse_glb(texres__gltf_doc *d, unsigned flags)
{
    const uint8_t *b = d->file;
    size_t size = d->file_size;
    if (size < 20)
        return derr(d, TEXRES_ERROR_INVALID_DATA, "GLB of %zu bytes is truncated", size);
    uint32_t version = rd_le32(b + 4), length = rd_le32(b + 8);
    if (version != 2)
        return derr(d, TEXRES_ERROR_UNSUPPORTED, "GLB version %u (only 2 is supported)", version);
    if (length > size)
        return derr(d, TEXRES_ERROR_INVALID_DATA, "GLB header says %u bytes, the file has %zu", length, size);
    if (length < 20)
        return derr(d, TEXRES_ERROR_INVALID_DATA, "GLB header length %u is too small", length);
    if (length < size)
        texres__log(d->ctx, TEXRES_LOG_WARNING, "%s: %zu bytes after the GLB's end are ignored", d->path,
                    size - length);
    size_t total = length;
    uint32_t jlen = rd_le32(b + 12), jtype = rd_le32(b + 16);
    if (jtype != GLB_JSON)
        return derr(d, TEXRES_ERROR_INVALID_DATA, "GLB first chunk is not JSON");
    if (jlen > total - 20)
        return derr(d, TEXRES_ERROR_INVALID_DATA, "GLB JSON chunk of %u bytes runs past the end (%zu)", jlen, total);
    size_t p = 20 + (size_t)jlen;
    while (p < total) {
        if (total - p < 8)
            return derr(d, TEXRES_ERROR_INVALID_DATA, "GLB has %zu stray bytes after its chunks", total - p);
        uint32_t clen = rd_le32(b + p), ctype = rd_le32(b + p + 4);
        if (clen > total - p - 8)
            return derr(d, TEXRES_ERROR_INVALID_DATA, "GLB chunk at byte %zu of %u bytes runs past the end (%zu)", p,
                        clen, total);
        if (ctype == GLB_BIN) {
            if (d->bin)
                return derr(d, TEXRES_ERROR_INVALID_DATA, "GLB has two BIN chunks");
            d->bin = b + p + 8;
            d->bin_size = clen;
        } else if (ctype == GLB_JSON) {
            return derr(d, TEXRES_ERROR_INVALID_DATA, "GLB has two JSON chunks");
        }
        p += 8 + (size_t)clen;
    }
    return parse_json(d, b + 20, jlen, flags);
}

/* The container and JSON of d->file (read or copied), d->dir from the
 * first dn bytes of path. */
static texres_result doc_parse(texres__gltf_doc *d, const char *path, size_t dn, unsigned flags)
{
    texres_result r;
    texres_context *ctx = d->ctx;
    d->dir = texres__alloc(ctx, dn + 1);
    if (!d->dir) {
        r = derr(d, TEXRES_ERROR_OUT_OF_MEMORY, "out of memory");
        goto fail;
    }
    memcpy(d->dir, path, dn);
    d->dir[dn] = 0;
    if (d->file_size >= 4 && rd_le32(d->file) == GLB_MAGIC) {
        d->glb = true;
        r = parse_glb(d, flags);
    } else {
        r = parse_json(d, d->file, d->file_size, flags);
    }
fail:
    if (r != TEXRES_OK)
        texres__gltf_doc_close(d);
    return r;
}

texres_result texres__gltf_doc_open_memory(texres_context *ctx, const char *name, const void *data, size_t size,
                                           const texres_resolver *resolver, unsigned flags, texres__gltf_doc *out)
{
    *out = (texres__gltf_doc){.ctx = ctx, .path = name, .memory = true, .resolver = resolver};
    texres__gltf_doc *d = out;
    if ((uint64_t)size > ctx->limits.max_file_bytes)
        return derr(d, TEXRES_ERROR_LIMIT, "%zu bytes is over the limit of %llu", size,
                    (unsigned long long)ctx->limits.max_file_bytes);
    d->file = texres__alloc(ctx, size ? size : 1);
    if (!d->file)
        return derr(d, TEXRES_ERROR_OUT_OF_MEMORY, "out of memory");
    if (size)
        memcpy(d->file, data, size);
    d->file_size = size;
    return doc_parse(d, "", 0, flags);
}

texres_result texres__gltf_doc_external(texres__gltf_doc *doc, const char *uri, const char *what, uint8_t **out,
                                        size_t *out_size)
{
    texres_context *ctx = doc->ctx;
    char *file = NULL;
    texres_result r = texres__uri_resolve(ctx, doc->dir, uri, &file); /* percent-decoded, no scheme */
    if (r == TEXRES_OK && !doc->memory) {
        r = texres__read_file(ctx, file, out, out_size);
    } else if (r == TEXRES_OK && !doc->resolver) {
        r = texres__error(ctx, TEXRES_ERROR_UNSUPPORTED, "'%.200s' is an external URI and no resolver was given",
                          uri);
    } else if (r == TEXRES_OK) {
        const uint8_t *data = NULL;
        size_t size = 0;
        texres_result rr = doc->resolver->read(doc->resolver->user, file, &data, &size);
        if (rr != TEXRES_OK || (!data && size))
            r = texres__error(ctx, rr != TEXRES_OK ? rr : TEXRES_ERROR_INVALID_ARGUMENT,
                              "the resolver failed on '%.200s' (%s)", file,
                              texres_result_string(rr != TEXRES_OK ? rr : TEXRES_ERROR_INVALID_ARGUMENT));
        else if ((uint64_t)size > ctx->limits.max_file_bytes)
            r = texres__error(ctx, TEXRES_ERROR_LIMIT, "'%.200s': %zu bytes is over the limit of %llu", file, size,
                              (unsigned long long)ctx->limits.max_file_bytes);
        else if (!(*out = texres__alloc(ctx, size ? size : 1)))
            r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "out of memory");
        else if (size)
            memcpy(*out, data, size);
        *out_size = size;
        if (rr == TEXRES_OK && doc->resolver->release)
            doc->resolver->release(doc->resolver->user, file, data, size);
    }
    texres__free(ctx, file);
    if (r != TEXRES_OK) {
        char inner[TEXRES__ERROR_MAX];
        snprintf(inner, sizeof inner, "%s", ctx->error);
        return derr(doc, r, "%s: %s", what, inner);
    }
    return TEXRES_OK;
}

texres_result texres__gltf_doc_open(texres_context *ctx, const char *path, unsigned flags, texres__gltf_doc *out)
{
    *out = (texres__gltf_doc){.ctx = ctx, .path = path};
    texres__gltf_doc *d = out;
    texres_result r = texres__read_file(ctx, path, &d->file, &d->file_size);
    if (r != TEXRES_OK)
        return r; /* the message already names the path */
    const char *slash = strrchr(path, '/');
    return doc_parse(d, path, slash ? (size_t)(slash - path) + 1 : 0, flags);
}

texres_result texres__gltf_doc_buffer(texres__gltf_doc *doc, int index, const char *uri, const char *what,
                                      uint8_t **out_owned, const uint8_t **out_data, size_t *out_size)
{
    *out_owned = NULL;
    if (!uri) {
        if (index != 0 || !doc->bin)
            return derr(doc, TEXRES_ERROR_INVALID_DATA, "%s has no uri and there is no GLB BIN chunk", what);
        *out_data = doc->bin;
        *out_size = doc->bin_size;
        return TEXRES_OK;
    }
    texres_result r;
    if (strncmp(uri, "data:", 5) == 0) {
        const char *mime;
        size_t mlen;
        r = texres__data_uri_decode(doc->ctx, uri, out_owned, out_size, &mime, &mlen);
        if (r != TEXRES_OK) {
            char inner[TEXRES__ERROR_MAX];
            snprintf(inner, sizeof inner, "%s", doc->ctx->error);
            return derr(doc, r, "%s: %s", what, inner);
        }
        if (!(mlen == 0 || (mlen == 24 && memcmp(mime, "application/octet-stream", 24) == 0) ||
              (mlen == 23 && memcmp(mime, "application/gltf-buffer", 23) == 0))) {
            texres__free(doc->ctx, *out_owned);
            *out_owned = NULL;
            return derr(doc, TEXRES_ERROR_UNSUPPORTED, "%s: data URI of type '%.*s' is not a buffer", what,
                        (int)(mlen > 64 ? 64 : mlen), mime);
        }
        *out_data = *out_owned;
        return TEXRES_OK;
    }
    r = texres__gltf_doc_external(doc, uri, what, out_owned, out_size);
    if (r != TEXRES_OK)
        return r;
    *out_data = *out_owned;
    return TEXRES_OK;
}

void texres__gltf_doc_close(texres__gltf_doc *doc)
{
    if (!doc || !doc->ctx)
        return;
    texres_context *ctx = doc->ctx;
    texres__jtext_free(ctx, &doc->spans);
    cJSON_Delete(doc->root);
    texres__free(ctx, doc->dir);
    texres__free(ctx, doc->file);
    *doc = (texres__gltf_doc){0};
}

static void wr_le32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v, p[1] = (uint8_t)(v >> 8), p[2] = (uint8_t)(v >> 16), p[3] = (uint8_t)(v >> 24);
}

texres_result texres__glb_pack(texres_context *ctx, const char *name, const char *json, size_t json_len, bool has_bin,
                               const uint8_t *bin, size_t bin_len, uint8_t **out, size_t *out_size)
{
    if (json_len > 0xfffffff0u || bin_len > 0xfffffff0u)
        return texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: the GLB would be over 4 GiB", name);
    size_t jpad = (json_len + 3) & ~(size_t)3, bpad = (bin_len + 3) & ~(size_t)3;
    size_t size = 12 + 8 + jpad + (has_bin ? 8 + bpad : 0);
    if (size > 0xffffffffu)
        return texres__error(ctx, TEXRES_ERROR_LIMIT, "%s: the GLB would be over 4 GiB", name);
    uint8_t *g = texres__calloc(ctx, size, 1);
    if (!g)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", name);
    wr_le32(g, GLB_MAGIC);
    wr_le32(g + 4, 2);
    wr_le32(g + 8, (uint32_t)size);
    wr_le32(g + 12, (uint32_t)jpad);
    wr_le32(g + 16, GLB_JSON);
    memcpy(g + 20, json, json_len);
    memset(g + 20 + json_len, ' ', jpad - json_len);
    if (has_bin) {
        wr_le32(g + 20 + jpad, (uint32_t)bpad);
        wr_le32(g + 24 + jpad, GLB_BIN);
        if (bin_len)
            memcpy(g + 28 + jpad, bin, bin_len);
    }
    *out = g;
    *out_size = size;
    return TEXRES_OK;
}
