/* Private URI handling shared by the glTF reader and the bake: data URIs
 * (base64) and relative file references (percent-encoded). Messages name
 * no file; callers prefix what they are reading. */
#ifndef TEXRES_SCENE_URI_H
#define TEXRES_SCENE_URI_H

#include "../core/core.h"

/* Bytes of "data:<mime>;base64,<data>" (strict: length a multiple of 4,
 * padding only at the end). The MIME type is left in *out_mime /
 * *out_mime_len (possibly empty). */
texres_result texres__data_uri_decode(texres_context *ctx, const char *uri, uint8_t **out, size_t *out_size,
                                      const char **out_mime, size_t *out_mime_len);

/* The file path of a relative or absolute-path URI: percent-decoded (%00
 * and bad escapes refused) and, when relative, prefixed by dir (which ends
 * in '/' or is ""). A URI with a scheme ("http:", "file:") is
 * TEXRES_ERROR_UNSUPPORTED. */
texres_result texres__uri_resolve(texres_context *ctx, const char *dir, const char *uri, char **out_path);

/* s percent-encoded for a URI: everything but RFC 3986's unreserved
 * characters and those in keep (e.g. "/" for a relative path) becomes %XX.
 * Allocated through ctx; NULL when out of memory. */
char *texres__uri_encode(texres_context *ctx, const char *s, const char *keep);

#endif
