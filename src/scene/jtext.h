/* Private: JSON text with the byte span of every value, so a writer can
 * change a few values and keep every other byte of the document (numbers,
 * key order, whitespace, unknown extensions) as it was. The values
 * themselves are read through cJSON; this only locates them. */
#ifndef TEXRES_SCENE_JTEXT_H
#define TEXRES_SCENE_JTEXT_H

#include "../core/core.h"

typedef enum texres__jtype {
    TEXRES__J_NULL = 0,
    TEXRES__J_FALSE,
    TEXRES__J_TRUE,
    TEXRES__J_NUMBER,
    TEXRES__J_STRING,
    TEXRES__J_ARRAY,
    TEXRES__J_OBJECT,
} texres__jtype;

typedef struct texres__jnode {
    texres__jtype type;
    int first, next;          /* first child, next sibling (node indices), -1 */
    int count;                /* children */
    size_t start, end;        /* the value's bytes: text[start, end) */
    size_t key_start, key_end; /* a member's key without its quotes; 0, 0 for array elements */
} texres__jnode;

typedef struct texres__jtext {
    const char *text;         /* borrowed */
    size_t len;
    texres__jnode *nodes;     /* node 0 is the document's value */
    int count, cap;
} texres__jtext;

/* Parses text (RFC 8259; depth at most 256). what names the document in
 * errors (TEXRES_ERROR_INVALID_DATA, with the byte offset). */
texres_result texres__jtext_parse(texres_context *ctx, const char *text, size_t len, const char *what,
                                  texres__jtext *out);
void texres__jtext_free(texres_context *ctx, texres__jtext *jt);

/* The value of member key of object node, or -1. */
int texres__jtext_member(const texres__jtext *jt, int node, const char *key);
/* Element i of array node, or -1. */
int texres__jtext_at(const texres__jtext *jt, int node, int i);

/* A set of replacements of byte ranges of one text. */
typedef struct texres__jedit {
    size_t start, end;
    char *text;               /* owned */
} texres__jedit;

typedef struct texres__jedits {
    texres__jedit *e;
    size_t count, cap;
} texres__jedits;

/* Adds "replace text[start, end) by repl" (repl copied). */
texres_result texres__jedits_add(texres_context *ctx, texres__jedits *ed, size_t start, size_t end, const char *repl);
/* The text with every edit applied (they must not overlap), owned, with
 * its length in *out_len. */
texres_result texres__jedits_apply(texres_context *ctx, const texres__jedits *ed, const char *text, size_t len,
                                   char **out, size_t *out_len);
void texres__jedits_free(texres_context *ctx, texres__jedits *ed);

/* One member change of an object: value is the new JSON text of the
 * member, or NULL to remove it. */
typedef struct texres__jset {
    const char *key;
    const char *value;
} texres__jset;

/* The text of object node with the changes made: members kept in their
 * order and bytes, changed ones in place, new ones appended. Owned, NULL
 * when out of memory. */
char *texres__jtext_object_with(texres_context *ctx, const texres__jtext *jt, int node, const texres__jset *set,
                                int n);

/* s as a JSON string literal (quotes, escapes), owned; NULL: out of memory. */
char *texres__json_quote(texres_context *ctx, const char *s);

#endif
