/* JSON text with value spans, and edits spliced into it (see jtext.h).
 * Invariant: an edited document differs from the input only inside the
 * byte ranges the edits name; everything else is copied byte for byte. */
#include "jtext.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define JTEXT_MAX_DEPTH 256

typedef struct jparser {
    texres_context *ctx;
    texres__jtext *jt;
    const char *s;
    size_t n, p;
    const char *what;
} jparser;

static texres_result jp_fail(jparser *jp, const char *why)
{
    return texres__error(jp->ctx, TEXRES_ERROR_INVALID_DATA, "%s: JSON: %s at byte %zu", jp->what, why, jp->p);
}

static void jp_ws(jparser *jp)
{
    while (jp->p < jp->n && (jp->s[jp->p] == ' ' || jp->s[jp->p] == '\t' || jp->s[jp->p] == '\n' ||
                             jp->s[jp->p] == '\r'))
        jp->p++;
}

static int jp_node(jparser *jp, texres__jtype type)
{
    texres__jtext *jt = jp->jt;
    size_t cap = (size_t)jt->cap;
    if (!texres__grow(jp->ctx, (void **)&jt->nodes, &cap, (size_t)jt->count + 1, sizeof *jt->nodes))
        return -1;
    jt->cap = (int)cap;
    jt->nodes[jt->count] = (texres__jnode){.type = type, .first = -1, .next = -1, .start = jp->p};
    return jt->count++;
}

static texres_result jp_string(jparser *jp)
{
    if (jp->p >= jp->n || jp->s[jp->p] != '"')
        return jp_fail(jp, "expected a string");
    jp->p++;
    while (jp->p < jp->n) {
        unsigned char c = (unsigned char)jp->s[jp->p];
        if (c == '"') {
            jp->p++;
            return TEXRES_OK;
        }
        if (c < 0x20)
            return jp_fail(jp, "control character in a string");
        if (c == '\\') {
            if (jp->p + 1 >= jp->n)
                break;
            char e = jp->s[jp->p + 1];
            if (e == 'u') {
                if (jp->p + 6 > jp->n)
                    break;
                for (int k = 2; k < 6; k++) {
                    char h = jp->s[jp->p + k];
                    if (!((h >= '0' && h <= '9') || (h >= 'a' && h <= 'f') || (h >= 'A' && h <= 'F')))
                        return jp_fail(jp, "bad \\u escape");
                }
                jp->p += 6;
                continue;
            }
            if (!strchr("\"\\/bfnrt", e) || !e)
                return jp_fail(jp, "bad escape");
            jp->p += 2;
            continue;
        }
        jp->p++;
    }
    return jp_fail(jp, "unterminated string");
}

static bool is_digit(char c) { return c >= '0' && c <= '9'; }

static texres_result jp_number(jparser *jp)
{
    size_t p = jp->p;
    if (p < jp->n && jp->s[p] == '-')
        p++;
    if (p >= jp->n || !is_digit(jp->s[p]))
        return jp_fail(jp, "bad number");
    if (jp->s[p] == '0')
        p++;
    else
        while (p < jp->n && is_digit(jp->s[p]))
            p++;
    if (p < jp->n && jp->s[p] == '.') {
        p++;
        if (p >= jp->n || !is_digit(jp->s[p]))
            return jp_fail(jp, "bad number");
        while (p < jp->n && is_digit(jp->s[p]))
            p++;
    }
    if (p < jp->n && (jp->s[p] == 'e' || jp->s[p] == 'E')) {
        p++;
        if (p < jp->n && (jp->s[p] == '+' || jp->s[p] == '-'))
            p++;
        if (p >= jp->n || !is_digit(jp->s[p]))
            return jp_fail(jp, "bad number");
        while (p < jp->n && is_digit(jp->s[p]))
            p++;
    }
    jp->p = p;
    return TEXRES_OK;
}

static texres_result jp_value(jparser *jp, int depth, int *out);

/* Links child as the last child of parent (tracked through *last). */
static void jp_link(texres__jtext *jt, int parent, int child, int *last)
{
    if (*last < 0)
        jt->nodes[parent].first = child;
    else
        jt->nodes[*last].next = child;
    *last = child;
    jt->nodes[parent].count++;
}

static texres_result jp_value(jparser *jp, int depth, int *out)
{
    texres_result r;
    if (depth > JTEXT_MAX_DEPTH)
        return jp_fail(jp, "nested too deep");
    jp_ws(jp);
    if (jp->p >= jp->n)
        return jp_fail(jp, "unexpected end");
    char c = jp->s[jp->p];
    texres__jtype type = c == '{'   ? TEXRES__J_OBJECT
                         : c == '[' ? TEXRES__J_ARRAY
                         : c == '"' ? TEXRES__J_STRING
                         : c == 't' ? TEXRES__J_TRUE
                         : c == 'f' ? TEXRES__J_FALSE
                         : c == 'n' ? TEXRES__J_NULL
                                    : TEXRES__J_NUMBER;
    int node = jp_node(jp, type);
    if (node < 0)
        return texres__error(jp->ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory", jp->what);
    texres__jtext *jt = jp->jt;
    if (type == TEXRES__J_OBJECT || type == TEXRES__J_ARRAY) {
        char close = type == TEXRES__J_OBJECT ? '}' : ']';
        int last = -1;
        jp->p++;
        jp_ws(jp);
        if (jp->p < jp->n && jp->s[jp->p] == close) {
            jp->p++;
        } else {
            for (;;) {
                size_t ks = 0, ke = 0;
                if (type == TEXRES__J_OBJECT) {
                    jp_ws(jp);
                    ks = jp->p + 1;
                    if ((r = jp_string(jp)) != TEXRES_OK)
                        return r;
                    ke = jp->p - 1;
                    jp_ws(jp);
                    if (jp->p >= jp->n || jp->s[jp->p] != ':')
                        return jp_fail(jp, "expected ':'");
                    jp->p++;
                }
                int child;
                if ((r = jp_value(jp, depth + 1, &child)) != TEXRES_OK)
                    return r;
                jt->nodes[child].key_start = ks;
                jt->nodes[child].key_end = ke;
                jp_link(jt, node, child, &last);
                jp_ws(jp);
                if (jp->p < jp->n && jp->s[jp->p] == ',') {
                    jp->p++;
                    continue;
                }
                if (jp->p < jp->n && jp->s[jp->p] == close) {
                    jp->p++;
                    break;
                }
                return jp_fail(jp, type == TEXRES__J_OBJECT ? "expected ',' or '}'" : "expected ',' or ']'");
            }
        }
    } else if (type == TEXRES__J_STRING) {
        if ((r = jp_string(jp)) != TEXRES_OK)
            return r;
    } else if (type == TEXRES__J_NUMBER) {
        if ((r = jp_number(jp)) != TEXRES_OK)
            return r;
    } else {
        const char *word = type == TEXRES__J_TRUE ? "true" : type == TEXRES__J_FALSE ? "false" : "null";
        size_t wl = strlen(word);
        if (jp->n - jp->p < wl || memcmp(jp->s + jp->p, word, wl) != 0)
            return jp_fail(jp, "unexpected character");
        jp->p += wl;
    }
    jt->nodes[node].end = jp->p;
    *out = node;
    return TEXRES_OK;
}

texres_result texres__jtext_parse(texres_context *ctx, const char *text, size_t len, const char *what,
                                  texres__jtext *out)
{
    *out = (texres__jtext){.text = text, .len = len};
    jparser jp = {.ctx = ctx, .jt = out, .s = text, .n = len, .what = what ? what : "JSON"};
    if (len >= 3 && (unsigned char)text[0] == 0xef && (unsigned char)text[1] == 0xbb &&
        (unsigned char)text[2] == 0xbf)
        jp.p = 3;
    int root;
    texres_result r = jp_value(&jp, 0, &root);
    if (r == TEXRES_OK) {
        jp_ws(&jp);
        if (jp.p != len)
            r = jp_fail(&jp, "text after the document");
    }
    if (r != TEXRES_OK)
        texres__jtext_free(ctx, out);
    return r;
}

void texres__jtext_free(texres_context *ctx, texres__jtext *jt)
{
    if (!jt)
        return;
    texres__free(ctx, jt->nodes);
    *jt = (texres__jtext){0};
}

int texres__jtext_member(const texres__jtext *jt, int node, const char *key)
{
    if (node < 0 || node >= jt->count || jt->nodes[node].type != TEXRES__J_OBJECT)
        return -1;
    size_t kl = strlen(key);
    for (int c = jt->nodes[node].first; c >= 0; c = jt->nodes[c].next) { /* the first of duplicates, as cJSON */
        const texres__jnode *m = &jt->nodes[c];
        if (m->key_end - m->key_start == kl && memcmp(jt->text + m->key_start, key, kl) == 0)
            return c;
    }
    return -1;
}

int texres__jtext_at(const texres__jtext *jt, int node, int i)
{
    if (node < 0 || node >= jt->count || jt->nodes[node].type != TEXRES__J_ARRAY || i < 0)
        return -1;
    int c = jt->nodes[node].first;
    while (c >= 0 && i-- > 0)
        c = jt->nodes[c].next;
    return c;
}

/* ------------------------------------------------------------------ edits */

texres_result texres__jedits_add(texres_context *ctx, texres__jedits *ed, size_t start, size_t end, const char *repl)
{
    if (!texres__grow(ctx, (void **)&ed->e, &ed->cap, ed->count + 1, sizeof *ed->e))
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "JSON edit: out of memory");
    char *t = texres__strdup(ctx, repl ? repl : "");
    if (!t)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "JSON edit: out of memory");
    ed->e[ed->count++] = (texres__jedit){.start = start, .end = end, .text = t};
    return TEXRES_OK;
}

static int edit_cmp(const void *a, const void *b)
{
    const texres__jedit *x = a, *y = b;
    return x->start < y->start ? -1 : x->start > y->start ? 1 : x->end < y->end ? -1 : x->end > y->end;
}

texres_result texres__jedits_apply(texres_context *ctx, const texres__jedits *ed, const char *text, size_t len,
                                   char **out, size_t *out_len)
{
    if (ed->count)
        qsort(ed->e, ed->count, sizeof *ed->e, edit_cmp);
    size_t total = len;
    for (size_t i = 0; i < ed->count; i++) {
        const texres__jedit *e = &ed->e[i];
        if (e->end < e->start || e->end > len || (i && e->start < ed->e[i - 1].end))
            return texres__error(ctx, TEXRES_ERROR_INVALID_ARGUMENT, "JSON edit: overlapping ranges");
        total += strlen(e->text);
    }
    char *o = texres__alloc(ctx, total + 1);
    if (!o)
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "JSON edit: out of memory");
    size_t p = 0, w = 0;
    for (size_t i = 0; i < ed->count; i++) {
        const texres__jedit *e = &ed->e[i];
        memcpy(o + w, text + p, e->start - p);
        w += e->start - p;
        size_t tl = strlen(e->text);
        memcpy(o + w, e->text, tl);
        w += tl;
        p = e->end;
    }
    memcpy(o + w, text + p, len - p);
    w += len - p;
    o[w] = 0;
    *out = o;
    *out_len = w;
    return TEXRES_OK;
}

void texres__jedits_free(texres_context *ctx, texres__jedits *ed)
{
    if (!ed)
        return;
    for (size_t i = 0; i < ed->count; i++)
        texres__free(ctx, ed->e[i].text);
    texres__free(ctx, ed->e);
    *ed = (texres__jedits){0};
}

/* ------------------------------------------------------------------ building text */

typedef struct sbuf {
    texres_context *ctx;
    char *s;
    size_t n, cap;
    bool bad;
} sbuf;

static void sb_put(sbuf *b, const char *s, size_t n)
{
    if (b->bad)
        return;
    if (!texres__grow(b->ctx, (void **)&b->s, &b->cap, b->n + n + 1, 1)) {
        b->bad = true;
        return;
    }
    memcpy(b->s + b->n, s, n);
    b->n += n;
    b->s[b->n] = 0;
}

static void sb_str(sbuf *b, const char *s) { sb_put(b, s, strlen(s)); }

static char *sb_done(sbuf *b)
{
    if (b->bad) {
        texres__free(b->ctx, b->s);
        return NULL;
    }
    if (!b->s)
        return texres__strdup(b->ctx, "");
    return b->s;
}

char *texres__json_quote(texres_context *ctx, const char *s)
{
    sbuf b = {.ctx = ctx};
    sb_put(&b, "\"", 1);
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        char esc[8];
        if (*p == '"' || *p == '\\') {
            esc[0] = '\\', esc[1] = (char)*p;
            sb_put(&b, esc, 2);
        } else if (*p < 0x20) {
            snprintf(esc, sizeof esc, "\\u%04x", *p);
            sb_put(&b, esc, 6);
        } else {
            sb_put(&b, (const char *)p, 1);
        }
    }
    sb_put(&b, "\"", 1);
    return sb_done(&b);
}

char *texres__jtext_object_with(texres_context *ctx, const texres__jtext *jt, int node, const texres__jset *set,
                                int n)
{
    sbuf b = {.ctx = ctx};
    bool *used = texres__calloc(ctx, (size_t)n + 1, 1);
    if (!used)
        return NULL;
    bool any = false;
    sb_put(&b, "{", 1);
    for (int c = jt->nodes[node].first; c >= 0; c = jt->nodes[c].next) {
        const texres__jnode *m = &jt->nodes[c];
        int k = -1;
        for (int i = 0; i < n && k < 0; i++)
            if (m->key_end - m->key_start == strlen(set[i].key) &&
                memcmp(jt->text + m->key_start, set[i].key, m->key_end - m->key_start) == 0)
                k = i;
        if (k >= 0 && (used[k] || !set[k].value)) { /* removed (or a duplicate key of a changed one) */
            used[k] = true;
            continue;
        }
        if (any)
            sb_put(&b, ",", 1);
        any = true;
        if (k < 0) {
            sb_put(&b, jt->text + m->key_start - 1, m->end - (m->key_start - 1));
        } else {
            used[k] = true;
            sb_put(&b, jt->text + m->key_start - 1, m->key_end + 1 - (m->key_start - 1));
            sb_put(&b, ":", 1);
            sb_str(&b, set[k].value);
        }
    }
    for (int i = 0; i < n; i++) {
        if (used[i] || !set[i].value)
            continue;
        char *q = texres__json_quote(ctx, set[i].key);
        if (!q) {
            b.bad = true;
            break;
        }
        if (any)
            sb_put(&b, ",", 1);
        any = true;
        sb_str(&b, q);
        sb_put(&b, ":", 1);
        sb_str(&b, set[i].value);
        texres__free(ctx, q);
    }
    sb_put(&b, "}", 1);
    texres__free(ctx, used);
    return sb_done(&b);
}
