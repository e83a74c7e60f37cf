/* Maps that multiply (docs/estimate.md, "Maps that multiply"): a
 * material's diffuse colour is its base colour a times (1 - f_m m) times
 * (1 - f_t t), m the metallic map's blue and t the transmission map's red
 * (f their factors). Where the maps are correlated (a gilded inlay both
 * bright and metallic; a stained glass whose lead is metal and whose glass
 * is clear) a cell's mean product is not the product of its means, so
 * serving one map at a coarser level shifts the mean diffuse colour by the
 * covariance that level hides, a shift no pixel filter averages away.
 *
 * Per material's set of such maps, the analysis reads them on the grid of
 * their largest size and measures, per UV tile and per level of each map's
 * own pyramid (the bake's resize), the covariance of that map (its factor
 * applied) and the product of the others that the level hides. It is
 * cached under the maps' content keys and factors. The estimate turns it
 * into each map's shift of the tile's mean diffuse colour on the 8-bit
 * sRGB scale (texres__content's product), which the point profile's curve
 * adds as it adds the sRGB bias. */
#include "content.h"
#include "estimate.h"

#include "../texture/texture.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define PRODUCT_MAGIC 0x50525854u /* "TXRP" */
#define PRODUCT_VERSION 5u /* 5: levels by the chain of one-axis halvings (texres__resize), as the analysis makes them */

/* The sides of a product: the base colour, the metallic and the
 * transmission map. */
enum { SIDE_BASE, SIDE_METAL, SIDE_CLEAR, SIDES };

/* A material's diffuse product: per side its texture (-1: none, the
 * factor alone) and, for the data sides, the channel read and the factor
 * (the side's value is 1 - factor x channel). */
typedef struct product_maps {
    int tex[SIDES], ch[SIDES];
    float factor[SIDES];
} product_maps;

/* One product's measure on the grid of its maps' largest size (its
 * layout's tiles): cut[side][level][tile v][tile u][RGB, 0], the hidden
 * covariance of that side's value served at that level alone and the
 * product of the others, cov(v_l, r) - cov(v, r), per channel of the
 * diffuse colour (level 0 and absent sides: none); pass [tile v][tile
 * u][RGB, 0], the tile's mean diffuse colour (base colour factor 1). */
typedef struct product_stats {
    int width, height, tiles[2], levels[SIDES];
    float *cut[SIDES], *pass;
    float *owned;
    texres__cache_map map;
} product_stats;

static size_t tile_floats(const product_stats *s) { return (size_t)s->tiles[0] * (size_t)s->tiles[1] * 4; }

static size_t stats_floats(const product_stats *s)
{
    return ((size_t)s->levels[0] + (size_t)s->levels[1] + (size_t)s->levels[2] + 1) * tile_floats(s);
}

/* The layout for maps whose level 0 sizes are ref[side] (0 x 0: absent). */
static void stats_layout(product_stats *s, const int ref[SIDES][2])
{
    int bands, t[2];
    s->width = s->height = 1;
    for (int side = 0; side < SIDES; side++) {
        s->width = ref[side][0] > s->width ? ref[side][0] : s->width;
        s->height = ref[side][1] > s->height ? ref[side][1] : s->height;
        s->levels[side] = 0;
        if (ref[side][0] > 0) {
            texres__content_layout(ref[side][0], ref[side][1], t, &bands);
            s->levels[side] = bands + 1;
        }
    }
    texres__content_layout(s->width, s->height, s->tiles, &bands);
}

static void stats_bind(product_stats *s, float *f)
{
    for (int side = 0; side < SIDES; side++) {
        s->cut[side] = f;
        f += (size_t)s->levels[side] * tile_floats(s);
    }
    s->pass = f;
}

static void stats_free(texres_context *ctx, product_stats *s)
{
    if (s->map.data)
        texres__cache_close(&s->map);
    texres__free(ctx, s->owned);
    memset(s, 0, sizeof *s);
}

typedef struct cache_header {
    uint32_t magic, version;
    int32_t width, height, tiles[2], levels[SIDES], pad[3];
    uint64_t key, sum; /* 64 bytes: the floats stay 16-byte aligned */
} cache_header;

static bool stats_load(const char *dir, uint64_t key, const int ref[SIDES][2], product_stats *out)
{
    product_stats s = {0};
    stats_layout(&s, ref);
    size_t n = stats_floats(&s);
    texres__cache_map m;
    if (!texres__cache_open(dir, "product", key, sizeof(cache_header) + n * sizeof(float), &m))
        return false;
    cache_header hd;
    memcpy(&hd, m.data, sizeof hd);
    bool ok = hd.magic == PRODUCT_MAGIC && hd.version == PRODUCT_VERSION && hd.key == key && hd.width == s.width &&
              hd.height == s.height && hd.tiles[0] == s.tiles[0] && hd.tiles[1] == s.tiles[1];
    for (int side = 0; side < SIDES; side++)
        ok = ok && hd.levels[side] == s.levels[side];
    if (!ok || hd.sum != texres__checksum64(m.data + sizeof hd, n * sizeof(float), key)) {
        texres__cache_close(&m);
        return false;
    }
    s.map = m;
    stats_bind(&s, (float *)(m.data + sizeof hd));
    *out = s;
    return true;
}

static texres_result stats_save(texres_context *ctx, const char *dir, uint64_t key, const product_stats *s)
{
    size_t n = stats_floats(s);
    cache_header hd = {.magic = PRODUCT_MAGIC,
                       .version = PRODUCT_VERSION,
                       .width = s->width,
                       .height = s->height,
                       .tiles = {s->tiles[0], s->tiles[1]},
                       .key = key,
                       .sum = texres__checksum64(s->owned, n * sizeof(float), key)};
    for (int side = 0; side < SIDES; side++)
        hd.levels[side] = s->levels[side];
    return texres__cache_put(ctx, dir, "product", key, &hd, sizeof hd, s->owned, n * sizeof(float));
}

/* A map's 8-bit texels, C = 3 or 4 channels: its decoded pixels, or an
 * RGBA8 copy of others (owned). */
typedef struct texels {
    const uint8_t *p;
    uint8_t *owned;
    int w, h, C;
} texels;

/* A map read bilinearly (repeat) onto the rows of a grid of gw x gh
 * cells, as a renderer magnifies it: per cell n = 3 values from channels
 * 0..2 or n = 1 from channel ch, each 8-bit value through table. Rows are
 * made one at a time: vertical taps into vrow, then horizontal. */
typedef struct reader {
    const texels *t;
    const float *table;
    int ch, n, gw, gh;
    texres__tap *xt, *yt; /* per grid column and row */
    float *vrow, *out;    /* out: gw * n */
} reader;

static bool reader_make(texres_context *ctx, reader *r, const texels *t, const float *table, int ch, int n, int gw,
                        int gh)
{
    *r = (reader){.t = t, .table = table, .ch = ch, .n = n, .gw = gw, .gh = gh};
    r->xt = texres__calloc(ctx, (size_t)gw, sizeof *r->xt);
    r->yt = texres__calloc(ctx, (size_t)gh, sizeof *r->yt);
    r->vrow = texres__calloc(ctx, (size_t)t->w * (size_t)n, sizeof *r->vrow);
    r->out = texres__calloc(ctx, (size_t)gw * (size_t)n, sizeof *r->out);
    if (!r->xt || !r->yt || !r->vrow || !r->out)
        return false;
    texres__make_taps(r->xt, gw, t->w);
    texres__make_taps(r->yt, gh, t->h);
    return true;
}

static void reader_free(texres_context *ctx, reader *r)
{
    texres__free(ctx, r->xt);
    texres__free(ctx, r->yt);
    texres__free(ctx, r->vrow);
    texres__free(ctx, r->out);
    memset(r, 0, sizeof *r);
}

static const float *reader_row(reader *r, int y)
{
    const texels *t = r->t;
    const texres__tap *ty = &r->yt[y];
    int n = r->n, c0 = n == 1 ? r->ch : 0;
    size_t C = (size_t)t->C;
    const uint8_t *ra = t->p + (size_t)ty->p * (size_t)t->w * C + (size_t)c0,
                  *rb = t->p + (size_t)ty->q * (size_t)t->w * C + (size_t)c0;
    if (t->w == r->gw && t->h == r->gh) { /* the grid's own texels: no taps */
        for (int x = 0; x < t->w; x++)
            for (int c = 0; c < n; c++)
                r->out[x * n + c] = r->table[ra[(size_t)x * C + (size_t)c]];
        return r->out;
    }
    for (int x = 0; x < t->w; x++)
        for (int c = 0; c < n; c++) {
            float p = r->table[ra[(size_t)x * C + (size_t)c]], q = r->table[rb[(size_t)x * C + (size_t)c]];
            r->vrow[x * n + c] = p + ty->f * (q - p);
        }
    for (int x = 0; x < r->gw; x++) {
        const texres__tap *tx = &r->xt[x];
        const float *p = r->vrow + (size_t)tx->p * (size_t)n, *q = r->vrow + (size_t)tx->q * (size_t)n;
        for (int c = 0; c < n; c++)
            r->out[x * n + c] = p[c] + tx->f * (q[c] - p[c]);
    }
    return r->out;
}

/* A grid cell: per side, the product of the other sides' values (RGB
 * where the base colour is among them), at R_BASE (1 float), R_METAL and
 * R_CLEAR (3 each); at level 0 only, then the sides' own values (V_*). */
enum { R_BASE = 0, R_METAL = 1, R_CLEAR = 4, CELL = 7, V_BASE = 7, V_METAL = 10, V_CLEAR = 11, CELL0 = 12 };
static const int R_AT[SIDES] = {R_BASE, R_METAL, R_CLEAR}, V_AT[SIDES] = {V_BASE, V_METAL, V_CLEAR};

/* The product's grid: level 0 read from the maps (readers onto it; an
 * absent side is its constant 1 - factor), and a box pyramid of its cells
 * from level 1 on. */
typedef struct grid {
    int levels;
    int w[TEXRES__CONTENT_MAX_BANDS + 1], h[TEXRES__CONTENT_MAX_BANDS + 1];
    reader side[SIDES];
    float constant[SIDES];                      /* an absent side's value */
    float *row0, *row1;                         /* w[0] * CELL0: level 0's current row, a copy of the one before */
    float *cell[TEXRES__CONTENT_MAX_BANDS + 1]; /* CELL floats a cell; level 0: NULL */
} grid;

/* Row y of level g (CELL floats a cell; CELL0 at level 0, rebuilt on each
 * call). */
static const float *grid_row(grid *gr, int g, int y)
{
    if (g > 0)
        return gr->cell[g] + (size_t)y * (size_t)gr->w[g] * CELL;
    const float *v[SIDES];
    for (int side = 0; side < SIDES; side++)
        v[side] = gr->side[side].t ? reader_row(&gr->side[side], y) : NULL;
    for (int x = 0; x < gr->w[0]; x++) {
        float *o = gr->row0 + (size_t)x * CELL0, m = v[1] ? v[1][x] : gr->constant[1],
              t = v[2] ? v[2][x] : gr->constant[2];
        for (int c = 0; c < 3; c++)
            o[V_BASE + c] = v[0][x * 3 + c];
        o[V_METAL] = m;
        o[V_CLEAR] = t;
        o[R_BASE] = m * t;
        for (int c = 0; c < 3; c++) {
            o[R_METAL + c] = o[V_BASE + c] * t;
            o[R_CLEAR + c] = o[V_BASE + c] * m;
        }
    }
    return gr->row0;
}

static bool grid_make(texres_context *ctx, int W, int H, const texels *maps, const product_maps *pm,
                      float tables[SIDES][256], grid *gr)
{
    memset(gr, 0, sizeof *gr);
    gr->w[0] = W;
    gr->h[0] = H;
    gr->levels = 1;
    for (int side = 0; side < SIDES; side++) {
        gr->constant[side] = 1 - pm->factor[side];
        if (pm->tex[side] >= 0 && !reader_make(ctx, &gr->side[side], &maps[side], tables[side], pm->ch[side],
                                               side == SIDE_BASE ? 3 : 1, W, H))
            return false;
    }
    if (!(gr->row0 = texres__calloc(ctx, (size_t)W * CELL0, sizeof(float))) ||
        !(gr->row1 = texres__calloc(ctx, (size_t)W * CELL0, sizeof(float))))
        return false;
    while ((gr->w[gr->levels - 1] > 1 || gr->h[gr->levels - 1] > 1) && gr->levels <= TEXRES__CONTENT_MAX_BANDS) {
        int g = gr->levels, pw = gr->w[g - 1], ph = gr->h[g - 1], stride = g == 1 ? CELL0 : CELL;
        gr->w[g] = pw > 1 ? pw >> 1 : 1;
        gr->h[g] = ph > 1 ? ph >> 1 : 1;
        size_t n = (size_t)gr->w[g] * (size_t)gr->h[g] * CELL; /* every cell written below */
        float *cells = gr->cell[g] = texres__mul_ok(n, sizeof(float), &n) ? texres__alloc(ctx, n) : NULL;
        if (!cells)
            return false;
        texres__advise_huge_pages(cells, n);
        for (int y = 0; y < gr->h[g]; y++) {
            /* level 0's rows are made one at a time into row0: the first
             * is kept in row1 */
            const float *a = grid_row(gr, g - 1, 2 * y);
            if (g == 1) {
                memcpy(gr->row1, a, (size_t)pw * CELL0 * sizeof(float));
                a = gr->row1;
            }
            const float *b = grid_row(gr, g - 1, 2 * y + 1 < ph ? 2 * y + 1 : ph - 1);
            float *o = cells + (size_t)y * (size_t)gr->w[g] * CELL;
            for (int x = 0; x < gr->w[g]; x++, o += CELL) {
                size_t x0 = (size_t)(2 * x) * (size_t)stride,
                       x1 = (size_t)(2 * x + 1 < pw ? 2 * x + 1 : pw - 1) * (size_t)stride;
                for (int c = 0; c < CELL; c++)
                    o[c] = 0.25f * ((a[x0 + (size_t)c] + a[x1 + (size_t)c]) + (b[x0 + (size_t)c] + b[x1 + (size_t)c]));
            }
        }
        gr->levels++;
    }
    return true;
}

static void grid_free(texres_context *ctx, grid *gr)
{
    for (int side = 0; side < SIDES; side++)
        reader_free(ctx, &gr->side[side]);
    texres__free(ctx, gr->row0);
    texres__free(ctx, gr->row1);
    for (int g = 0; g <= TEXRES__CONTENT_MAX_BANDS; g++)
        texres__free(ctx, gr->cell[g]);
}

/* Row y's tiles of a grid level of n rows: tiles [*lo, *hi) of the
 * layout's (tiles finer than the level share its rows). */
static void row_tiles(int y, int tiles, int n, int *lo, int *hi)
{
    *lo = *hi = 0;
    for (int t = 0; t < tiles; t++) {
        int y0, y1;
        texres__tile_range(t, tiles, n, &y0, &y1);
        if (y >= y0 && y < y1) {
            if (*hi == *lo)
                *lo = t;
            *hi = t + 1;
        }
    }
}

/* One covariance a pass over a grid level measures: per tile of the
 * layout, cov(v, r) per channel into cov (tiles x 3), v the side's value
 * (rd: a level read onto the grid level; NULL: level 0's own), r the
 * others' product; acc: tiles x 9 doubles of scratch (sums of v, r, v r). */
typedef struct cov_job {
    int side;
    reader *rd;
    double *acc, *cov;
} cov_job;

/* The jobs over grid level g, in one pass over its rows. */
static void tile_covs(const product_stats *s, grid *gr, int g, cov_job *jobs, int n_jobs)
{
    int gw = gr->w[g], gh = gr->h[g], stride = g == 0 ? CELL0 : CELL;
    size_t T = (size_t)s->tiles[0] * (size_t)s->tiles[1];
    for (int j = 0; j < n_jobs; j++)
        memset(jobs[j].acc, 0, T * 9 * sizeof *jobs[j].acc);
    for (int y = 0; y < gh; y++) {
        const float *cells = grid_row(gr, g, y);
        int t0, t1;
        row_tiles(y, s->tiles[1], gh, &t0, &t1);
        for (int j = 0; j < n_jobs; j++) {
            int side = jobs[j].side;
            const float *vals = jobs[j].rd ? reader_row(jobs[j].rd, y) : NULL;
            for (int tv = t0; tv < t1; tv++)
                for (int tu = 0; tu < s->tiles[0]; tu++) {
                    int x0, x1;
                    texres__tile_range(tu, s->tiles[0], gw, &x0, &x1);
                    double *o = jobs[j].acc + ((size_t)tv * (size_t)s->tiles[0] + (size_t)tu) * 9;
                    /* the sums in locals (o might alias the rows): v, r and
                     * v r, three channels of the one that has them */
                    double v0 = 0, v1 = 0, v2 = 0, r0 = 0, r1 = 0, r2 = 0, p0 = 0, p1 = 0, p2 = 0;
                    if (side == SIDE_BASE) { /* v RGB, r one value */
                        for (int x = x0; x < x1; x++) {
                            const float *cell = cells + (size_t)x * (size_t)stride,
                                        *v = vals ? vals + (size_t)x * 3 : cell + V_BASE;
                            double r = cell[R_BASE];
                            v0 += v[0], v1 += v[1], v2 += v[2], r0 += r;
                            p0 += v[0] * r, p1 += v[1] * r, p2 += v[2] * r;
                        }
                        r1 = r2 = r0;
                    } else { /* v one value, r RGB */
                        for (int x = x0; x < x1; x++) {
                            const float *cell = cells + (size_t)x * (size_t)stride, *r = cell + R_AT[side];
                            double v = vals ? vals[x] : cell[V_AT[side]];
                            v0 += v, r0 += r[0], r1 += r[1], r2 += r[2];
                            p0 += v * r[0], p1 += v * r[1], p2 += v * r[2];
                        }
                        v1 = v2 = v0;
                    }
                    o[0] += v0, o[1] += v1, o[2] += v2, o[3] += r0, o[4] += r1, o[5] += r2;
                    o[6] += p0, o[7] += p1, o[8] += p2;
                }
        }
    }
    for (int tv = 0; tv < s->tiles[1]; tv++) {
        int y0, y1;
        texres__tile_range(tv, s->tiles[1], gh, &y0, &y1);
        for (int tu = 0; tu < s->tiles[0]; tu++) {
            int x0, x1;
            texres__tile_range(tu, s->tiles[0], gw, &x0, &x1);
            double n = (double)(y1 - y0) * (double)(x1 - x0);
            size_t tile = (size_t)tv * (size_t)s->tiles[0] + (size_t)tu;
            for (int j = 0; j < n_jobs; j++) {
                const double *o = jobs[j].acc + tile * 9;
                for (int c = 0; c < 3; c++)
                    jobs[j].cov[tile * 3 + (size_t)c] = o[6 + c] / n - o[c] / n * (o[3 + c] / n);
            }
        }
    }
}

/* px's 8-bit texels: 8-bit RGB and RGBA as they are, others as RGBA8. */
static bool to_texels(texres_context *ctx, const texres__pixels *px, texels *out)
{
    *out = (texels){.p = px->data, .w = px->width, .h = px->height, .C = px->channels};
    if (px->bytes_per_channel == 1 && px->channels >= 3)
        return true;
    out->p = out->owned = texres__pixels_to_rgba8(ctx, px);
    out->C = 4;
    return out->p != NULL;
}

/* The grid level on which a level l >= 1 of a side whose level 0 is w0
 * texels wide is read: two finer than its texels (the others' finer detail
 * averages out against it). */
static int cut_grid(const grid *gr, int W, int w0, int l)
{
    double texel = (double)W / w0 * (double)(1 << l);
    int g = 0;
    while (g + 1 < gr->levels && (double)(8 << g) <= texel)
        g++;
    return g;
}

#define MAX_LEVELS (TEXRES__CONTENT_MAX_BANDS + 1)

/* Measures the product of px[side] (base colour sRGB; the others data;
 * width 0: absent). Holds the maps' texels (RGBA8 copies of those not
 * 8-bit RGB or RGBA), every side's pyramid (a third of the map more), the
 * grid's box pyramid from its second level (28 bytes a cell), and one pass
 * over each grid level measures every covariance read there. */
static texres_result stats_measure(texres_context *ctx, const texres__pixels *px, const product_maps *pm,
                                   const char *name, product_stats *out)
{
    product_stats s = {0};
    int ref[SIDES][2];
    for (int side = 0; side < SIDES; side++) {
        ref[side][0] = px[side].width;
        ref[side][1] = px[side].height;
    }
    stats_layout(&s, ref);
    size_t T = (size_t)s.tiles[0] * (size_t)s.tiles[1];
    texels maps[SIDES] = {{0}}, lt[SIDES][MAX_LEVELS];
    texres__pixels lev[SIDES][MAX_LEVELS];
    reader rd[SIDES][MAX_LEVELS];
    cov_job jobs[SIDES * MAX_LEVELS];
    memset(lt, 0, sizeof lt);
    memset(lev, 0, sizeof lev);
    memset(rd, 0, sizeof rd);
    grid gr = {0};
    float tables[SIDES][256];
    for (int i = 0; i < 256; i++) {
        tables[SIDE_BASE][i] = texres__srgb_to_linear(i / 255.0f);
        for (int side = 1; side < SIDES; side++)
            tables[side][i] = 1 - pm->factor[side] * (i / 255.0f);
    }
    /* per side and level: the covariance and its scratch (level 0: the
     * original's) */
    double *mem = texres__calloc(ctx, (size_t)SIDES * MAX_LEVELS * T * 12, sizeof *mem);
    texres_result r = TEXRES_ERROR_OUT_OF_MEMORY;
#define COV(side, l) (mem + ((size_t)(side)*MAX_LEVELS + (size_t)(l)) * T * 12)
    if (!mem || !(s.owned = texres__calloc(ctx, stats_floats(&s), sizeof(float))))
        goto fail;
    for (int side = 0; side < SIDES; side++)
        if (px[side].width > 0 && !to_texels(ctx, &px[side], &maps[side]))
            goto fail;
    if (!grid_make(ctx, s.width, s.height, maps, pm, tables, &gr))
        goto fail;
    stats_bind(&s, s.owned);
    /* each side's pyramid, made as the content analysis makes it */
    for (int side = 0; side < SIDES; side++) {
        texres__resize_options ro = {.kind = side == SIDE_BASE ? TEXRES__RESIZE_COLOR : TEXRES__RESIZE_DATA,
                                     .serial = 1};
        for (int l = 1; l < s.levels[side]; l++) {
            const texres__pixels *cur = l == 1 ? &px[side] : &lev[side][l - 1];
            int w = cur->width > 1 ? cur->width >> 1 : 1, h = cur->height > 1 ? cur->height >> 1 : 1;
            if ((r = texres__resize(ctx, cur, w, h, &ro, name, &lev[side][l])) != TEXRES_OK)
                goto fail;
            r = TEXRES_ERROR_OUT_OF_MEMORY;
            if (!to_texels(ctx, &lev[side][l], &lt[side][l]))
                goto fail;
        }
    }
    /* per grid level, one pass: the original's covariances at level 0,
     * and every side's levels read there */
    for (int g = 0; g < gr.levels; g++) {
        int n = 0;
        for (int side = 0; side < SIDES; side++) {
            if (!s.levels[side])
                continue;
            if (g == 0)
                jobs[n++] = (cov_job){.side = side, .acc = COV(side, 0) + T * 3, .cov = COV(side, 0)};
            for (int l = 1; l < s.levels[side]; l++) {
                if (cut_grid(&gr, s.width, px[side].width, l) != g)
                    continue;
                if (!reader_make(ctx, &rd[side][l], &lt[side][l], tables[side], pm->ch[side], side == SIDE_BASE ? 3 : 1,
                                 gr.w[g], gr.h[g]))
                    goto fail;
                jobs[n++] = (cov_job){
                    .side = side, .rd = &rd[side][l], .acc = COV(side, l) + T * 3, .cov = COV(side, l)};
            }
        }
        if (n)
            tile_covs(&s, &gr, g, jobs, n);
        for (int j = 0; j < n; j++)
            if (jobs[j].rd)
                reader_free(ctx, jobs[j].rd);
    }
    for (size_t t = 0; t < T; t++) {
        int y0, y1, x0, x1;
        texres__tile_range((int)(t / (size_t)s.tiles[0]), s.tiles[1], s.height, &y0, &y1);
        texres__tile_range((int)(t % (size_t)s.tiles[0]), s.tiles[0], s.width, &x0, &x1);
        /* v r on the base side is the whole product: the diffuse colour */
        const double *sums = COV(SIDE_BASE, 0) + T * 3 + t * 9;
        for (int c = 0; c < 3; c++)
            s.pass[t * 4 + (size_t)c] = (float)(sums[6 + c] / ((double)(y1 - y0) * (double)(x1 - x0)));
        for (int side = 0; side < SIDES; side++)
            for (int l = 1; l < s.levels[side]; l++)
                for (int c = 0; c < 3; c++)
                    s.cut[side][((size_t)l * T + t) * 4 + (size_t)c] = (float)(COV(side, l)[t * 3 + (size_t)c] -
                                                                               COV(side, 0)[t * 3 + (size_t)c]);
    }
#undef COV
    r = TEXRES_OK;
fail:
    texres__free(ctx, mem);
    for (int side = 0; side < SIDES; side++) {
        texres__free(ctx, maps[side].owned);
        for (int l = 0; l < MAX_LEVELS; l++) {
            reader_free(ctx, &rd[side][l]);
            texres__free(ctx, lt[side][l].owned);
            texres__pixels_free(ctx, &lev[side][l]);
        }
    }
    grid_free(ctx, &gr);
    if (r != TEXRES_OK) {
        texres__free(ctx, s.owned);
        return r == TEXRES_ERROR_OUT_OF_MEMORY
                   ? texres__error(ctx, r, "%s: out of memory for its product analysis", name)
                   : r;
    }
    *out = s;
    return TEXRES_OK;
}

/* A material's use of a product, and its base colour factor. */
typedef struct product_use {
    product_maps maps;
    int material, stats;
    float base[3];
} product_use;

/* The distinct products of a scene's materials (estimate.h): per material
 * using one its use, per distinct set of maps its first use and, once
 * measured, its stats. */
struct texres__products {
    int n_uses, count;
    product_use *uses;  /* n_uses, each naming its product (stats) */
    product_use *first; /* count: the first use of each product */
    product_stats *stats;
    texres_result *results; /* TEXRES_ERROR_UNSUPPORTED: not measured yet */
    char (*errors)[TEXRES__ERROR_MAX];
};

static uint64_t product_key(const product_maps *pm, const uint64_t key[SIDES])
{
    uint64_t k[SIDES * 2];
    for (int side = 0; side < SIDES; side++) {
        uint32_t f;
        memcpy(&f, &pm->factor[side], sizeof f);
        if (pm->tex[side] >= 0 && !key[side])
            return 0; /* a map with no key: not cached */
        k[side * 2] = pm->tex[side] >= 0 ? key[side] : 0;
        k[side * 2 + 1] = (uint64_t)f << 8 | (uint64_t)pm->ch[side];
    }
    return texres__hash64(k, sizeof k, 0x70726f64u) | 1;
}

void texres__products_measure(texres__products *p, int index, const texres_scene *scene,
                              const texres__curve_plan *plans, const char *cache, const uint64_t key[3],
                              texres__pixels px[3])
{
    const product_maps *pm = &p->first[index].maps;
    texres_context *ctx = scene->ctx;
    const texres__texture *base = &scene->textures[pm->tex[SIDE_BASE]];
    const char *name = base->name ? base->name : "texture";
    int ref[SIDES][2] = {{0}};
    for (int side = 0; side < SIDES; side++)
        if (pm->tex[side] >= 0)
            memcpy(ref[side], plans[pm->tex[side]].ref, sizeof ref[side]);
    uint64_t k = cache ? product_key(pm, key) : 0;
    texres_result r = TEXRES_OK;
    if (!k || !stats_load(cache, k, ref, &p->stats[index])) {
        /* the maps the caller has not decoded */
        for (int side = 0; side < SIDES && r == TEXRES_OK; side++) {
            if (pm->tex[side] < 0 || px[side].data)
                continue;
            const texres__texture *t = &scene->textures[pm->tex[side]];
            const uint8_t *bytes = NULL;
            size_t size = 0;
            uint8_t *owned = NULL;
            if (t->desc.source == TEXRES_SOURCE_IMAGE)
                r = texres__texture_read(ctx, t, &bytes, &size, &owned);
            if (r == TEXRES_OK)
                r = texres__texture_pixels(ctx, t, bytes, size, &px[side]);
            texres__free(ctx, owned);
            if (r == TEXRES_OK && (px[side].width != ref[side][0] || px[side].height != ref[side][1]))
                r = texres__error(ctx, TEXRES_ERROR_INVALID_DATA, "%s: decodes to another size than its header's",
                                  t->name ? t->name : "texture");
        }
        if (r == TEXRES_OK)
            r = stats_measure(ctx, px, pm, name, &p->stats[index]);
        if (r == TEXRES_OK && k)
            (void)stats_save(ctx, cache, k, &p->stats[index]); /* a cache is an optimization */
    }
    if (r != TEXRES_OK)
        snprintf(p->errors[index], sizeof p->errors[index], "%s", ctx->error);
    p->results[index] = r;
    for (int side = 0; side < SIDES; side++)
        texres__pixels_free(ctx, &px[side]);
}

/* Material m's diffuse product into *out: false when it has none to
 * measure (no analyzed base colour map, or no analyzed metallic or
 * transmission map read through the same UVs with a factor above 0;
 * has: per texture, whether it is analyzed). */
static bool material_product(const texres_scene *scene, const bool *has, int m, product_use *out)
{
    const texres_material_desc *d = &scene->materials[m].desc;
    const texres_texture_slot *slot[SIDES] = {NULL, NULL, NULL};
    for (int s = 0; s < d->slot_count; s++) {
        const texres_texture_slot *sl = &d->slots[s];
        if (sl->texture < 0 || (size_t)sl->texture >= scene->texture_count || !has[sl->texture])
            continue;
        if (sl->kind == TEXRES_KIND_BASE_COLOR)
            slot[SIDE_BASE] = sl;
        else if (sl->kind == TEXRES_KIND_METALLIC_ROUGHNESS)
            slot[SIDE_METAL] = sl;
        else if (sl->kind == TEXRES_KIND_TRANSMISSION)
            slot[SIDE_CLEAR] = sl;
    }
    if (!slot[SIDE_BASE])
        return false;
    *out = (product_use){.maps = {.tex = {slot[SIDE_BASE]->texture, -1, -1},
                                  .ch = {0, 2, 0},
                                  .factor = {0, d->metallic, d->transmission}},
                         .material = m,
                         .base = {d->base_color[0], d->base_color[1], d->base_color[2]}};
    bool any = false;
    for (int side = 1; side < SIDES; side++) {
        const texres_texture_slot *sl = slot[side];
        if (!sl || out->maps.factor[side] <= 0 || sl->texture == slot[SIDE_BASE]->texture ||
            !texres__slot_same_uv(slot[SIDE_BASE], sl))
            continue;
        out->maps.tex[side] = sl->texture;
        any = true;
    }
    /* a factor alone at 1 (clear glass with no transmission map, a pure
     * metal) or a black base colour factor: the diffuse colour is 0
     * whatever the maps, and no level shifts it */
    for (int side = 1; side < SIDES; side++)
        if (out->maps.tex[side] < 0 && out->maps.factor[side] >= 1)
            return false;
    return any && (out->base[0] > 0 || out->base[1] > 0 || out->base[2] > 0);
}

/* Adds use u's shift of its map on side `side` (plan px) into acc ([level
 * 0..bands][tile][RGBA] of px's layout). */
static void add_shift(const product_use *u, const product_stats *s, int side, const texres__curve_plan *px, float *acc)
{
    int T = s->tiles[0] * s->tiles[1];
    size_t xt = (size_t)px->tiles[0] * (size_t)px->tiles[1];
    /* the product's tiles are as fine as the map's or finer: each falls in one */
    float n_in = (float)T / (float)xt;
    for (int l = 1; l <= px->bands && l < s->levels[side]; l++) {
        float *o = acc + (size_t)l * xt * 4;
        for (int tv = 0; tv < s->tiles[1]; tv++)
            for (int tu = 0; tu < s->tiles[0]; tu++) {
                size_t tile = (size_t)tv * (size_t)s->tiles[0] + (size_t)tu;
                size_t xtile = (size_t)(tv * px->tiles[1] / s->tiles[1]) * (size_t)px->tiles[0] +
                               (size_t)(tu * px->tiles[0] / s->tiles[0]);
                const float *cut = s->cut[side] + ((size_t)l * (size_t)T + tile) * 4, *pass = s->pass + tile * 4;
                for (int c = 0; c < 3; c++) {
                    double p0 = (double)u->base[c] * pass[c], p1 = p0 + (double)u->base[c] * cut[c];
                    p0 = p0 < 0 ? 0 : p0 > 1 ? 1 : p0;
                    p1 = p1 < 0 ? 0 : p1 > 1 ? 1 : p1;
                    o[xtile * 4 + (size_t)c] +=
                        255 * (texres__linear_to_srgb((float)p1) - texres__linear_to_srgb((float)p0)) / n_in;
                }
            }
    }
}

static bool same_maps(const product_maps *a, const product_maps *b)
{
    for (int side = 0; side < SIDES; side++)
        if (a->tex[side] != b->tex[side] || a->ch[side] != b->ch[side] || a->factor[side] != b->factor[side])
            return false;
    return true;
}

texres_result texres__products_plan(const texres_scene *scene, const bool *has, texres__products **out)
{
    texres_context *ctx = scene->ctx;
    size_t nm = scene->material_count;
    texres__products *p = texres__calloc(ctx, 1, sizeof *p);
    *out = NULL;
    if (!p || !(p->uses = texres__calloc(ctx, nm + 1, sizeof *p->uses)) ||
        !(p->first = texres__calloc(ctx, nm + 1, sizeof *p->first))) {
        texres__products_release(ctx, p);
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory");
    }
    for (size_t m = 0; m < nm; m++)
        if (material_product(scene, has, (int)m, &p->uses[p->n_uses])) {
            int j = 0;
            while (j < p->count && !same_maps(&p->first[j].maps, &p->uses[p->n_uses].maps))
                j++;
            if (j == p->count)
                p->first[p->count++] = p->uses[p->n_uses];
            p->uses[p->n_uses++].stats = j;
        }
    if (p->count && (!(p->stats = texres__calloc(ctx, (size_t)p->count, sizeof *p->stats)) ||
                     !(p->results = texres__calloc(ctx, (size_t)p->count, sizeof *p->results)) ||
                     !(p->errors = texres__calloc(ctx, (size_t)p->count, sizeof *p->errors)))) {
        texres__products_release(ctx, p);
        return texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory");
    }
    for (int i = 0; i < p->count; i++)
        p->results[i] = TEXRES_ERROR_UNSUPPORTED;
    *out = p;
    return TEXRES_OK;
}

int texres__products_count(const texres__products *p) { return p ? p->count : 0; }

void texres__products_maps(const texres__products *p, int i, int out[3])
{
    memcpy(out, p->first[i].maps.tex, sizeof p->first[i].maps.tex);
}

/* Each product holds its maps decoded and (at most) as RGBA8, the grid's
 * box pyramid (28 bytes a cell, a third of the grid) and a level and the
 * next (the larger map's half, twice). */
void texres__products_budget(const texres__products *p, int i, const texres_scene *scene,
                             const texres__curve_plan *plans, texres__budget_item *out)
{
    uint64_t w = 1, h = 1;
    out->bytes = 0;
    for (int side = SIDES - 1; side >= 0; side--) {
        int t = p->first[i].maps.tex[side];
        if (t < 0)
            continue;
        texres__budget_item ib;
        texres__texture_budget_item(&scene->textures[t], &ib);
        uint64_t bytes = out->bytes + ib.bytes +
                         texres__pixel_bytes((uint64_t)plans[t].ref[0], (uint64_t)plans[t].ref[1], 4, 1);
        *out = ib; /* the base colour's file names it, last */
        out->bytes = bytes;
        w = (uint64_t)plans[t].ref[0] > w ? (uint64_t)plans[t].ref[0] : w;
        h = (uint64_t)plans[t].ref[1] > h ? (uint64_t)plans[t].ref[1] : h;
    }
    out->bytes += texres__pixel_bytes(w / 2 + 1, h / 2 + 1, CELL, 4 * 4 / 3 + 1) +
                  texres__pixel_bytes(w / 2 + 1, h / 2 + 1, 4, 4);
}

void texres__products_release(texres_context *ctx, texres__products *p)
{
    if (!p)
        return;
    for (int i = 0; p->stats && i < p->count; i++)
        stats_free(ctx, &p->stats[i]);
    texres__free(ctx, p->stats);
    texres__free(ctx, p->results);
    texres__free(ctx, p->errors);
    texres__free(ctx, p->uses);
    texres__free(ctx, p->first);
    texres__free(ctx, p);
}

bool texres__products_measured(const texres__products *p, int i) { return p->results[i] != TEXRES_ERROR_UNSUPPORTED; }

void texres__products_adopt(texres__products *p, texres__products *from)
{
    for (int i = 0; from && i < p->count; i++)
        for (int j = 0; !texres__products_measured(p, i) && j < from->count; j++)
            if (texres__products_measured(from, j) && same_maps(&p->first[i].maps, &from->first[j].maps)) {
                product_stats tmp = p->stats[i];
                p->stats[i] = from->stats[j];
                from->stats[j] = tmp;
                p->results[i] = from->results[j];
                from->results[j] = TEXRES_ERROR_UNSUPPORTED;
                memcpy(p->errors[i], from->errors[j], sizeof p->errors[i]);
            }
}

texres_result texres__product_shifts(texres_estimate *est, const texres__curve_plan *plans, const float *share,
                                     texres__content *content, texres__products *measured)
{
    texres_context *ctx = est->ctx;
    const texres_scene *scene = est->scene;
    size_t nt = scene->texture_count;
    texres__products *p = NULL;
    bool *has = texres__calloc(ctx, nt + 1, sizeof *has);
    texres_result r = TEXRES_OK;
    if (!has) {
        r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory");
        goto done;
    }
    for (size_t t = 0; t < nt; t++)
        has[t] = content[t].d != NULL;
    /* the products measured with the analysis, planned again from the
     * textures it analyzed: a map that failed leaves its products out */
    TEXRES__TRY(texres__products_plan(scene, has, &p));
    texres__products_adopt(p, measured);
    for (int i = 0; i < p->count; i++)
        if (texres__products_measured(p, i) && p->results[i] != TEXRES_OK) /* the maps' own analyses stand */
            texres__log(ctx, TEXRES_LOG_WARNING, "%s; its product with other maps is not modelled", p->errors[i]);
    /* Per material, each of its maps gets its own shift; over materials,
     * each tile keeps the larger (other pixels). */
    for (int i = 0; i < p->n_uses; i++) {
        const product_use *u = &p->uses[i];
        if (p->results[u->stats] != TEXRES_OK)
            continue;
        for (int side = 0; side < SIDES; side++) {
            int t = u->maps.tex[side];
            if (t < 0)
                continue;
            const texres__curve_plan *px = &plans[t];
            size_t n = ((size_t)px->bands + 1) * (size_t)px->tiles[0] * (size_t)px->tiles[1] * 4;
            float *acc = texres__calloc(ctx, n, sizeof *acc);
            texres__content *c = &content[t];
            c->product_share = share[t];
            if (!acc || (!c->product && !(c->product = texres__calloc(ctx, n, sizeof *c->product)))) {
                texres__free(ctx, acc);
                r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "estimate: out of memory");
                goto done;
            }
            add_shift(u, &p->stats[u->stats], side, px, acc);
            for (size_t e = 0; e < n; e++)
                if (fabsf(acc[e]) > fabsf(c->product[e]))
                    c->product[e] = acc[e];
            texres__free(ctx, acc);
        }
    }
fail:
done:
    texres__free(ctx, has);
    texres__products_release(ctx, p);
    return r;
}
