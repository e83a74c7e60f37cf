/* Data URIs and relative file URIs (see uri.h). Nothing here trusts its
 * input: every length is checked before it is used. */
#include "uri.h"

#include <string.h>

static int b64_value(unsigned char c)
{
    if (c >= 'A' && c <= 'Z')
        return c - 'A';
    if (c >= 'a' && c <= 'z')
        return c - 'a' + 26;
    if (c >= '0' && c <= '9')
        return c - '0' + 52;
    return c == '+' ? 62 : c == '/' ? 63 : -1;
}

texres_result texres__data_uri_decode(texres_context *ctx, const char *uri, uint8_t **out, size_t *out_size,
                                      const char **out_mime, size_t *out_mime_len)
{
    if (strncmp(uri, "data:", 5) != 0)
        return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "not a data URI");
    const char *comma = strchr(uri, ',');
    if (!comma)
        return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "data URI has no ','");
    const char *mime = uri + 5;
    size_t hlen = (size_t)(comma - mime);
    if (hlen < 7 || memcmp(comma - 7, ";base64", 7) != 0)
        return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED, "data URI is not base64");
    const unsigned char *s = (const unsigned char *)comma + 1;
    size_t n = strlen((const char *)s);
    if (n % 4 != 0)
        return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "base64 data of %zu characters is not a multiple of 4", n);
    size_t pad = (n >= 1 && s[n - 1] == '=') + (n >= 2 && s[n - 2] == '=');
    size_t size = n / 4 * 3 - pad;
    uint8_t *data = texres__alloc(ctx, size + 1);
    if (!data)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "out of memory for %zu bytes of data URI", size);
    size_t o = 0;
    for (size_t i = 0; i < n; i += 4) {
        int v[4];
        for (int k = 0; k < 4; k++) {
            size_t at = i + (size_t)k;
            v[k] = (s[at] == '=' && at >= n - pad) ? 0 : b64_value(s[at]);
            if (v[k] < 0) {
                texres__free(ctx, data);
                return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "bad base64 character 0x%02x at %zu", s[at], at);
            }
        }
        uint32_t w = (uint32_t)v[0] << 18 | (uint32_t)v[1] << 12 | (uint32_t)v[2] << 6 | (uint32_t)v[3];
        uint8_t b[3] = {(uint8_t)(w >> 16), (uint8_t)(w >> 8), (uint8_t)w};
        for (int k = 0; k < 3 && o < size; k++)
            data[o++] = b[k];
    }
    *out = data;
    *out_size = size;
    if (out_mime)
        *out_mime = mime;
    if (out_mime_len)
        *out_mime_len = hlen - 7;
    return TEXRES_OK;
}

static int hex_value(char c)
{
    if (c >= '0' && c <= '9')
        return c - '0';
    if (c >= 'a' && c <= 'f')
        return c - 'a' + 10;
    if (c >= 'A' && c <= 'F')
        return c - 'A' + 10;
    return -1;
}

texres_result texres__uri_resolve(texres_context *ctx, const char *dir, const char *uri, char **out_path)
{
    const char *colon = strchr(uri, ':'), *slash = strchr(uri, '/');
    if (colon && (!slash || colon < slash) && colon - uri >= 2)
        return texres__error(ctx, TEXRES_ERROR_UNSUPPORTED, "uri '%.64s' is not a relative file reference", uri);
    size_t n = strlen(uri), dn = strlen(dir);
    if (n == 0)
        return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "empty uri");
    char *p = texres__alloc(ctx, dn + n + 1);
    if (!p)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "out of memory");
    size_t o = 0;
    if (uri[0] != '/') {
        memcpy(p, dir, dn);
        o = dn;
    }
    for (size_t i = 0; i < n; i++) {
        char c = uri[i];
        if (c == '%') {
            int hi = i + 1 < n ? hex_value(uri[i + 1]) : -1;
            int lo = i + 2 < n ? hex_value(uri[i + 2]) : -1;
            if (hi < 0 || lo < 0 || (hi == 0 && lo == 0)) {
                texres__free(ctx, p);
                return texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "bad percent-encoding in uri '%.64s'", uri);
            }
            c = (char)(hi * 16 + lo);
            i += 2;
        }
        p[o++] = c;
    }
    p[o] = 0;
    *out_path = p;
    return TEXRES_OK;
}

char *texres__uri_encode(texres_context *ctx, const char *s, const char *keep)
{
    size_t n = strlen(s);
    char *p = texres__alloc(ctx, 3 * n + 1);
    if (!p)
        return NULL;
    size_t o = 0;
    for (size_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)s[i];
        if ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || (c && strchr("-._~", c)) ||
            (c && strchr(keep, c))) {
            p[o++] = (char)c;
        } else {
            static const char hex[] = "0123456789ABCDEF";
            p[o++] = '%', p[o++] = hex[c >> 4], p[o++] = hex[c & 15];
        }
    }
    p[o] = 0;
    return p;
}
