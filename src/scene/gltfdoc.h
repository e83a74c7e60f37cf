/* Private: one glTF document as a file holds it — the container (JSON or
 * GLB with its chunks), the JSON tree (cJSON) and, when asked, the byte
 * spans of its values (jtext.h), and its buffers' bytes (GLB BIN, data URI
 * or file). The glTF reader (gltf.c) and the bake (src/bake) both open
 * scenes through it, so they agree on what a file holds. Messages are
 * "<path>: <why>". */
#ifndef TEXRES_SCENE_GLTFDOC_H
#define TEXRES_SCENE_GLTFDOC_H

#include "jtext.h"

struct cJSON;

enum { TEXRES__GLTF_DOC_SPANS = 1u }; /* also record the spans of the JSON text's values */

typedef struct texres__gltf_doc {
    texres_context *ctx;
    const char *path;          /* borrowed */
    char *dir;                 /* the file's folder with a trailing '/', or "" */
    uint8_t *file;             /* the whole file */
    size_t file_size;
    bool glb;
    const uint8_t *bin;        /* GLB BIN chunk (in file), or NULL */
    size_t bin_size;
    const char *json;          /* the JSON text (in file), trailing NUL padding left out */
    size_t json_len;
    struct cJSON *root;        /* an object */
    texres__jtext spans;       /* with TEXRES__GLTF_DOC_SPANS; nodes NULL otherwise */
    bool memory;               /* opened from memory: external URIs go through resolver */
    const texres_resolver *resolver; /* borrowed; NULL: external URIs refused */
} texres__gltf_doc;

/* Reads path and splits its container: a GLB must be version 2, with one
 * JSON chunk first, chunks inside the length the header gives, at most one
 * BIN chunk (bytes after the GLB's end are ignored with a warning). The
 * JSON must parse (a BOM is tolerated) to an object with nothing but white
 * space after it. TEXRES_ERROR_INVALID_DATA / _UNSUPPORTED / _IO. */
texres_result texres__gltf_doc_open(texres_context *ctx, const char *path, unsigned flags, texres__gltf_doc *out);

/* As texres__gltf_doc_open, for size bytes of data (copied) named name
 * (borrowed) in messages; external URIs go through resolver (may be NULL:
 * refused). dir is "". */
texres_result texres__gltf_doc_open_memory(texres_context *ctx, const char *name, const void *data, size_t size,
                                           const texres_resolver *resolver, unsigned flags, texres__gltf_doc *out);

/* The bytes an external (not data:) URI names, owned by the caller (*out):
 * the file against the document's folder or, for a document in memory,
 * what its resolver returns (copied). Messages "<path>: <what>: <why>". */
texres_result texres__gltf_doc_external(texres__gltf_doc *doc, const char *uri, const char *what, uint8_t **out,
                                        size_t *out_size);

/* The bytes of buffer index whose uri is uri (NULL: the GLB BIN chunk,
 * only for buffer 0): the BIN chunk (borrowed), a data URI of a buffer MIME
 * type, or the file the relative URI names (owned: *out_owned, which the
 * caller frees). what names the buffer in messages. */
texres_result texres__gltf_doc_buffer(texres__gltf_doc *doc, int index, const char *uri, const char *what,
                                      uint8_t **out_owned, const uint8_t **out_data, size_t *out_size);

void texres__gltf_doc_close(texres__gltf_doc *doc);

/* A GLB container of json (padded with spaces) and, when has_bin, a BIN
 * chunk of bin (padded with zeros): *out owned, *out_size its length.
 * TEXRES_ERROR_LIMIT past 4 GiB (name in the message). */
texres_result texres__glb_pack(texres_context *ctx, const char *name, const char *json, size_t json_len, bool has_bin,
                               const uint8_t *bin, size_t bin_len, uint8_t **out, size_t *out_size);

#endif
