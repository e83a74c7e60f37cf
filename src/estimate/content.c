/* Content analysis: the detail every mip band of a texture adds, per UV
 * tile, channel and axis (content.h), and its on-disk cache. Each level is
 * made from the one above with the bake's resize; a band is measured by
 * halving the level along one axis and reading it back bilinearly (with
 * repeat, as a renderer's REPEAT sampler does), on 8-bit RGBA values (8-bit
 * RGB read as it is, with alpha 255). Peak memory per call: the source,
 * one level's half along u with the next level, or its half along v (1.75x
 * the source, in one buffer made once, 7/16 of the source's after level 0),
 * plus RGBA8 copies for gray or 16-bit sources, O(width) rows and, with a
 * UV coverage, two bytes per texel of level 0. */
#include "content.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#if (defined(__SSE__) || defined(_M_X64)) && !defined(TEXRES_CONTENT_SCALAR) /* tests/simd_ref.c: the scalar code */
#include <xmmintrin.h>
/* A texel's four channels as one SSE vector: the same operations per
 * channel as the scalar code, so the same bits, four at a time (-O2 does
 * not vectorize these loops itself). */
#define CONTENT_SSE 1
#include <emmintrin.h>
#endif

#define CACHE_MAGIC 0x43525854u /* "TXRC" */
#define CACHE_VERSION 11u

static int tiles_for(int n)
{
    int t = n / TEXRES__CONTENT_TILE;
    return t < 1 ? 1 : t > TEXRES__CONTENT_MAX_TILES ? TEXRES__CONTENT_MAX_TILES : t;
}

void texres__content_layout(int w, int h, int out_tiles[2], int *out_bands)
{
    out_tiles[0] = tiles_for(w);
    out_tiles[1] = tiles_for(h);
    int m = w > h ? w : h, b = 0;
    while ((m >> b) > 1 && b < TEXRES__CONTENT_MAX_BANDS)
        b++;
    *out_bands = b;
}

void texres__content_free(texres_context *ctx, texres__content *c)
{
    if (!c)
        return;
    if (c->map.data)
        texres__cache_close(&c->map); /* d points into the mapping */
    else
        texres__free(ctx, c->d);
    texres__free(ctx, c->product);
    memset(c, 0, sizeof *c);
}

/* Floats of c's bands, and of its cache payload: the bands, the bias by
 * level, then the four means. */
static size_t band_floats(const texres__content *c)
{
    return (size_t)c->bands * 4 * (size_t)c->tiles[0] * (size_t)c->tiles[1] * 4;
}

static size_t bias_floats(const texres__content *c)
{
    return ((size_t)c->bands + 1) * (size_t)c->tiles[0] * (size_t)c->tiles[1] * 4;
}

/* d's storage: the bands, the bias, the tiles' means, the mean */
static size_t payload_floats(const texres__content *c)
{
    return band_floats(c) + bias_floats(c) + (size_t)c->tiles[0] * (size_t)c->tiles[1] * 4 + 4;
}

static void bind_payload(texres__content *c)
{
    c->bias = c->d + band_floats(c);
    c->tile_mean = c->bias + bias_floats(c);
}

/* The channel means of texels [x0, x1) x [y0, y1) of a, w texels a row of
 * C = 3 or 4 8-bit channels, value / 255; 1 for a channel a lacks. The sums
 * are integers (a row's in 32 bits: under 2^24 texels), exact, so any
 * order gives the same means. */
static void rect_means(const uint8_t *a, int C, int w, int x0, int x1, int y0, int y1, float out[4])
{
    uint64_t s[4] = {0, 0, 0, 0};
    for (int y = y0; y < y1; y++) {
        const uint8_t *row = a + ((size_t)y * (size_t)w + (size_t)x0) * (size_t)C;
        size_t n = (size_t)(x1 - x0) * (size_t)C;
        uint32_t r0 = 0, r1 = 0, r2 = 0, r3 = 0;
        if (C == 4) /* the channel count fixed, so that the loop vectorizes */
            for (size_t i = 0; i < n; i += 4)
                r0 += row[i], r1 += row[i + 1], r2 += row[i + 2], r3 += row[i + 3];
        else
            for (size_t i = 0; i < n; i += 3)
                r0 += row[i], r1 += row[i + 1], r2 += row[i + 2];
        s[0] += r0, s[1] += r1, s[2] += r2, s[3] += r3;
    }
    double n = 255.0 * (double)(y1 - y0) * (double)(x1 - x0);
    for (int ch = 0; ch < 4; ch++)
        out[ch] = ch < C ? (float)((double)s[ch] / n) : 1.0f;
}

/* The channel means of the texels of a rect that mask marks (as
 * rect_means); false when it marks none. */
static bool rect_means_masked(const uint8_t *a, int C, int w, const uint8_t *mask, int x0, int x1, int y0, int y1,
                              float out[4])
{
    uint64_t s[4] = {0, 0, 0, 0}, n = 0;
    for (int y = y0; y < y1; y++)
        for (int x = x0; x < x1; x++) {
            size_t i = (size_t)y * (size_t)w + (size_t)x;
            if (!mask[i])
                continue;
            n++;
            for (int ch = 0; ch < C; ch++)
                s[ch] += a[i * (size_t)C + (size_t)ch];
        }
    for (int ch = 0; ch < 4; ch++)
        out[ch] = ch < C ? (float)((double)s[ch] / (255.0 * (double)n)) : 1.0f;
    return n > 0;
}

/* Each tile's mean of level 0 (a: w x h, C channels) into c->tile_mean:
 * over the texels mask covers (NULL: all), or all where it covers none. */
static void tile_means(texres__content *c, const uint8_t *a, int C, int w, int h, const uint8_t *mask)
{
    for (int tv = 0; tv < c->tiles[1]; tv++) {
        int y0, y1;
        texres__tile_range(tv, c->tiles[1], h, &y0, &y1);
        for (int tu = 0; tu < c->tiles[0]; tu++) {
            int x0, x1;
            texres__tile_range(tu, c->tiles[0], w, &x0, &x1);
            float *out = c->tile_mean + ((size_t)tv * (size_t)c->tiles[0] + (size_t)tu) * 4;
            if (!mask || !rect_means_masked(a, C, w, mask, x0, x1, y0, y1, out))
                rect_means(a, C, w, x0, x1, y0, y1, out);
        }
    }
}

static texres_result content_alloc(texres_context *ctx, texres__content *c, const char *name)
{
    c->d = texres__calloc(ctx, payload_floats(c), sizeof(float));
    if (c->d)
        bind_payload(c);
    return c->d ? TEXRES_OK : texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory for its analysis", name);
}

void texres__make_taps(texres__tap *t, int n, int hn)
{
    for (int i = 0; i < n; i++) {
        float s = ((float)i + 0.5f) * (float)hn / (float)n - 0.5f;
        int s0 = (int)floorf(s);
        t[i].f = s - (float)s0;
        t[i].p = texres__wrap(s0, hn);
        t[i].q = texres__wrap(s0 + 1, hn);
    }
}

/* What a pixel at one texel of this level shows of a texel, per axis. The
 * pixel's box convolved with bilinear interpolation would be [1/8, 3/4,
 * 1/8]; fitted to texres render (jittered box pixels, bilinear lookups in
 * linear light) on sines and on noise (content::halving_matches_render,
 * docs/estimate.md), the texel-scale band shows a little less. */
#define SEEN_SIDE 0.13f
#define SEEN_MID (1 - 2 * SEEN_SIDE)

/* A magnified texel is read bilinearly: the mean square of the bilinear
 * surface between texel centres is sum d (K * d) with K = [1/6, 2/3, 1/6]
 * per axis (the autocorrelation of the differences weighted by the
 * integrals of the tent products), not the mean of d^2. */
#define MAG_SIDE (1.0f / 6)
#define MAG_MID (2.0f / 3)

/* Row yy (wrapped) of the band's difference into diff_out (RGBA), and
 * filtered horizontally by SEEN_* into seen_out and by MAG_* into mag_out.
 * a and half have C = 3 or 4 channels of 8 bits (RGB as RGBA8 with alpha
 * 255 would give an alpha difference of exactly 0). The axis is decided
 * once per row: along u each texel has its own tap, along v the row shares
 * one. */
#ifdef CONTENT_SSE
/* A texel's C = 3 or 4 bytes as four 32-bit lanes: one 4-byte read unless
 * that would pass end (the last texel of a 3-channel image); with C = 3 the
 * fourth lane is the next texel's first byte, for the caller to drop. */
static inline __m128i texel_u8(const uint8_t *p, int C, const uint8_t *end)
{
    int32_t b;
    if (C == 4 || end - p >= 4)
        memcpy(&b, p, 4);
    else
        b = (int32_t)p[0] | (int32_t)p[1] << 8 | (int32_t)p[2] << 16;
    __m128i z = _mm_setzero_si128();
    return _mm_unpacklo_epi16(_mm_unpacklo_epi8(_mm_cvtsi32_si128(b), z), z);
}

/* o - (e0 + f * (e1 - e0)) per lane, as the scalar code (the byte
 * difference in integers, then converted). */
static inline __m128 texel_diff(__m128i o, __m128i e0, __m128i e1, __m128 f)
{
    return _mm_sub_ps(_mm_cvtepi32_ps(o),
                      _mm_add_ps(_mm_cvtepi32_ps(e0), _mm_mul_ps(f, _mm_cvtepi32_ps(_mm_sub_epi32(e1, e0)))));
}
#endif

static void band_row(int yy, int axis, const uint8_t *a, int C, int w, int h, const uint8_t *half, int hw,
                     const texres__tap *taps, float *restrict diff_out, float *restrict seen_out, float *restrict mag_out)
{
    int y = texres__wrap(yy, h);
    const uint8_t *o = a + (size_t)y * (size_t)w * (size_t)C;
#ifdef CONTENT_SSE
    {
        const uint8_t *a_end = a + (size_t)w * (size_t)h * (size_t)C;
        const uint8_t *h_end = half + (size_t)hw * (size_t)(axis == 0 ? h : (h >> 1 > 0 ? h >> 1 : 1)) * (size_t)C;
        /* lane 3 of an RGB texel: the difference of an alpha of 255, 0 */
        const __m128 keep = _mm_castsi128_ps(_mm_setr_epi32(-1, -1, -1, C == 4 ? -1 : 0));
        if (axis == 0) {
            const uint8_t *hr = half + (size_t)y * (size_t)hw * (size_t)C;
            for (int x = 0; x < w; x++, o += C) {
                const texres__tap *t = &taps[x];
                __m128i e0 = texel_u8(hr + (size_t)t->p * (size_t)C, C, h_end),
                        e1 = texel_u8(hr + (size_t)t->q * (size_t)C, C, h_end);
                _mm_storeu_ps(diff_out + (size_t)x * 4,
                              _mm_and_ps(keep, texel_diff(texel_u8(o, C, a_end), e0, e1, _mm_set1_ps(t->f))));
            }
        } else {
            const texres__tap *t = &taps[y];
            const uint8_t *e0 = half + (size_t)t->p * (size_t)hw * (size_t)C,
                          *e1 = half + (size_t)t->q * (size_t)hw * (size_t)C;
            __m128 f = _mm_set1_ps(t->f);
            for (int x = 0; x < w; x++, o += C, e0 += C, e1 += C)
                _mm_storeu_ps(diff_out + (size_t)x * 4,
                              _mm_and_ps(keep, texel_diff(texel_u8(o, C, a_end), texel_u8(e0, C, h_end),
                                                          texel_u8(e1, C, h_end), f)));
        }
    }
#else
    if (axis == 0) {
        const uint8_t *hr = half + (size_t)y * (size_t)hw * (size_t)C;
        for (int x = 0; x < w; x++, o += C) {
            const texres__tap *t = &taps[x];
            const uint8_t *e0 = hr + (size_t)t->p * (size_t)C, *e1 = hr + (size_t)t->q * (size_t)C;
            float *d = diff_out + (size_t)x * 4;
            for (int ch = 0; ch < C; ch++)
                d[ch] = (float)o[ch] - ((float)e0[ch] + t->f * (float)(e1[ch] - e0[ch]));
            if (C == 3)
                d[3] = 0;
        }
    } else {
        const texres__tap *t = &taps[y];
        const uint8_t *e0 = half + (size_t)t->p * (size_t)hw * (size_t)C,
                      *e1 = half + (size_t)t->q * (size_t)hw * (size_t)C;
        float f = t->f;
        if (C == 4) {
            for (size_t i = 0; i < (size_t)w * 4; i++)
                diff_out[i] = (float)o[i] - ((float)e0[i] + f * (float)(e1[i] - e0[i]));
        } else {
            for (int x = 0; x < w; x++, o += 3, e0 += 3, e1 += 3) {
                float *d = diff_out + (size_t)x * 4;
                for (int ch = 0; ch < 3; ch++)
                    d[ch] = (float)o[ch] - ((float)e0[ch] + f * (float)(e1[ch] - e0[ch]));
                d[3] = 0;
            }
        }
    }
#endif
    for (int x = 0; x < w; x++) {
        int xl = x > 0 ? x - 1 : w - 1, xr = x + 1 < w ? x + 1 : 0;
        const float *l = diff_out + (size_t)xl * 4, *m = diff_out + (size_t)x * 4, *r = diff_out + (size_t)xr * 4;
#ifdef CONTENT_SSE
        __m128 m4 = _mm_loadu_ps(m), lr = _mm_add_ps(_mm_loadu_ps(l), _mm_loadu_ps(r));
        _mm_storeu_ps(seen_out + (size_t)x * 4,
                      _mm_add_ps(_mm_mul_ps(_mm_set1_ps(SEEN_MID), m4), _mm_mul_ps(_mm_set1_ps(SEEN_SIDE), lr)));
        _mm_storeu_ps(mag_out + (size_t)x * 4,
                      _mm_add_ps(_mm_mul_ps(_mm_set1_ps(MAG_MID), m4), _mm_mul_ps(_mm_set1_ps(MAG_SIDE), lr)));
#else
        for (int ch = 0; ch < 4; ch++) {
            seen_out[(size_t)x * 4 + ch] = SEEN_MID * m[ch] + SEEN_SIDE * (l[ch] + r[ch]);
            mag_out[(size_t)x * 4 + ch] = MAG_MID * m[ch] + MAG_SIDE * (l[ch] + r[ch]);
        }
#endif
    }
}

/* Band `axis` of level a (w x h, C channels) against half (halved along
 * axis) read back bilinearly, into c's tiles for band k: variant 0 the
 * energy of the difference as a magnified (bilinear) texture shows it,
 * variant 1 as a pixel of one texel shows it (the difference filtered by
 * SEEN_* in both axes); both wrap. Each tile averages the texels whose
 * index range it covers (at coarse levels, the one texel under it), a
 * texel mask does not cover (NULL: all covered) as 0, since no sample
 * reads it.
 * scratch: 11 rows of w x 4 floats. */
static void measure_band(texres__content *c, int k, int axis, const uint8_t *a, int C, int w, int h,
                         const uint8_t *half, float coverage, const uint8_t *mask, texres__tap *taps, float *scratch)
{
    int hw = axis == 0 ? (w >> 1 > 0 ? w >> 1 : 1) : w;
    texres__make_taps(taps, axis == 0 ? w : h, axis == 0 ? hw : (h >> 1 > 0 ? h >> 1 : 1));
    size_t rw = (size_t)w * 4;
    float *diff = scratch, *seen = scratch + 3 * rw, *mag = scratch + 6 * rw, *e_seen = scratch + 9 * rw,
          *e_mag = scratch + 10 * rw;
    for (int tv = 0; tv < c->tiles[1]; tv++)
        for (int tu = 0; tu < c->tiles[0]; tu++)
            for (int v = 0; v < 2; v++)
                memset(c->d + texres__content_index(c, k, axis, v, tu, tv), 0, 4 * sizeof(float));
    /* rows y-1, y, y+1 live in slots (y mod 3) */
#define SLOT(buf, yy) ((buf) + (size_t)texres__wrap((yy), 3) * rw)
    band_row(-1, axis, a, C, w, h, half, hw, taps, SLOT(diff, -1), SLOT(seen, -1), SLOT(mag, -1));
    band_row(0, axis, a, C, w, h, half, hw, taps, SLOT(diff, 0), SLOT(seen, 0), SLOT(mag, 0));
    for (int y = 0; y < h; y++) {
        band_row(y + 1, axis, a, C, w, h, half, hw, taps, SLOT(diff, y + 1), SLOT(seen, y + 1), SLOT(mag, y + 1));
        const float *restrict su = SLOT(seen, y - 1), *restrict sm = SLOT(seen, y), *restrict sd = SLOT(seen, y + 1);
        const float *restrict mu = SLOT(mag, y - 1), *restrict mm = SLOT(mag, y), *restrict md = SLOT(mag, y + 1),
                    *restrict d = SLOT(diff, y);
        float *restrict es = e_seen, *restrict em = e_mag;
#ifdef CONTENT_SSE
        if (w >= c->tiles[0] && h >= c->tiles[1]) {
            /* the tiles partition the row (and each row is in one tile
             * row): each texel's energies go straight into its tile's sums,
             * in the order the loops below give them, without the rows
             * e_seen and e_mag; coverage multiplies alpha by 1, itself */
            int tv = 0, y0, y1;
            for (;; tv++) {
                texres__tile_range(tv, c->tiles[1], h, &y0, &y1);
                if (y < y1)
                    break;
            }
            const uint8_t *row = a + (size_t)y * (size_t)w * 4, *mrow = mask ? mask + (size_t)y * (size_t)w : NULL;
            bool cov_on = coverage > 0 && C == 4;
            for (int tu = 0; tu < c->tiles[0]; tu++) {
                int x0, x1;
                texres__tile_range(tu, c->tiles[0], w, &x0, &x1);
                float *o0 = c->d + texres__content_index(c, k, axis, 0, tu, tv);
                float *o1 = c->d + texres__content_index(c, k, axis, 1, tu, tv);
                __m128 s0 = _mm_loadu_ps(o0), s1 = _mm_loadu_ps(o1);
                for (int x = x0; x < x1; x++) {
                    if (mrow && !mrow[x])
                        continue; /* no sample reads it */
                    size_t i = (size_t)x * 4;
                    __m128 f = _mm_add_ps(
                        _mm_mul_ps(_mm_set1_ps(SEEN_MID), _mm_loadu_ps(sm + i)),
                        _mm_mul_ps(_mm_set1_ps(SEEN_SIDE), _mm_add_ps(_mm_loadu_ps(su + i), _mm_loadu_ps(sd + i))));
                    __m128 g = _mm_add_ps(
                        _mm_mul_ps(_mm_set1_ps(MAG_MID), _mm_loadu_ps(mm + i)),
                        _mm_mul_ps(_mm_set1_ps(MAG_SIDE), _mm_add_ps(_mm_loadu_ps(mu + i), _mm_loadu_ps(md + i))));
                    __m128 e_s = _mm_mul_ps(f, f), e_m = _mm_mul_ps(_mm_loadu_ps(d + i), g);
                    if (cov_on) {
                        float cov = fminf(1, row[i + 3] * (1.0f / 255) / coverage), c2 = cov * cov;
                        __m128 cv = _mm_setr_ps(c2, c2, c2, 1.0f);
                        e_s = _mm_mul_ps(e_s, cv);
                        e_m = _mm_mul_ps(e_m, cv);
                    }
                    s0 = _mm_add_ps(s0, e_m);
                    s1 = _mm_add_ps(s1, e_s);
                }
                _mm_storeu_ps(o0, s0);
                _mm_storeu_ps(o1, s1);
            }
            continue;
        }
        for (size_t i = 0; i < rw; i += 4) {
            __m128 f = _mm_add_ps(_mm_mul_ps(_mm_set1_ps(SEEN_MID), _mm_loadu_ps(sm + i)),
                                  _mm_mul_ps(_mm_set1_ps(SEEN_SIDE), _mm_add_ps(_mm_loadu_ps(su + i), _mm_loadu_ps(sd + i))));
            __m128 g = _mm_add_ps(_mm_mul_ps(_mm_set1_ps(MAG_MID), _mm_loadu_ps(mm + i)),
                                  _mm_mul_ps(_mm_set1_ps(MAG_SIDE), _mm_add_ps(_mm_loadu_ps(mu + i), _mm_loadu_ps(md + i))));
            _mm_storeu_ps(es + i, _mm_mul_ps(f, f));
            _mm_storeu_ps(em + i, _mm_mul_ps(_mm_loadu_ps(d + i), g));
        }
#else
        for (size_t i = 0; i < rw; i++) {
            float f = SEEN_MID * sm[i] + SEEN_SIDE * (su[i] + sd[i]);
            es[i] = f * f;
            em[i] = d[i] * (MAG_MID * mm[i] + MAG_SIDE * (mu[i] + md[i]));
        }
#endif
        if (coverage > 0 && C == 4) {
            const uint8_t *row = a + (size_t)y * (size_t)w * 4;
            for (int x = 0; x < w; x++) {
                float cov = fminf(1, row[(size_t)x * 4 + 3] * (1.0f / 255) / coverage), c2 = cov * cov;
                for (int ch = 0; ch < 3; ch++) {
                    es[(size_t)x * 4 + ch] *= c2;
                    em[(size_t)x * 4 + ch] *= c2;
                }
            }
        }
        if (mask) {
            const uint8_t *mrow = mask + (size_t)y * (size_t)w;
            for (int x = 0; x < w; x++)
                if (!mrow[x])
                    for (int ch = 0; ch < 4; ch++)
                        es[(size_t)x * 4 + ch] = em[(size_t)x * 4 + ch] = 0;
        }
        for (int tv = 0; tv < c->tiles[1]; tv++) {
            int y0, y1;
            texres__tile_range(tv, c->tiles[1], h, &y0, &y1);
            if (y < y0 || y >= y1)
                continue;
            for (int tu = 0; tu < c->tiles[0]; tu++) {
                int x0, x1;
                texres__tile_range(tu, c->tiles[0], w, &x0, &x1);
                float *o0 = c->d + texres__content_index(c, k, axis, 0, tu, tv);
                float *o1 = c->d + texres__content_index(c, k, axis, 1, tu, tv);
                /* in locals (the same sums in the same order), which the
                 * compiler cannot keep o0 and o1 in: they might alias e_* */
#ifdef CONTENT_SSE
                __m128 s0 = _mm_loadu_ps(o0), s1 = _mm_loadu_ps(o1);
                for (int x = x0; x < x1; x++) {
                    s0 = _mm_add_ps(s0, _mm_loadu_ps(e_mag + (size_t)x * 4));
                    s1 = _mm_add_ps(s1, _mm_loadu_ps(e_seen + (size_t)x * 4));
                }
                _mm_storeu_ps(o0, s0);
                _mm_storeu_ps(o1, s1);
#else
                float s0[4], s1[4];
                for (int ch = 0; ch < 4; ch++)
                    s0[ch] = o0[ch], s1[ch] = o1[ch];
                for (int x = x0; x < x1; x++)
                    for (int ch = 0; ch < 4; ch++) {
                        s0[ch] += e_mag[(size_t)x * 4 + ch];
                        s1[ch] += e_seen[(size_t)x * 4 + ch];
                    }
                for (int ch = 0; ch < 4; ch++)
                    o0[ch] = s0[ch], o1[ch] = s1[ch];
#endif
            }
        }
    }
#undef SLOT
    for (int tv = 0; tv < c->tiles[1]; tv++) {
        int y0, y1;
        texres__tile_range(tv, c->tiles[1], h, &y0, &y1);
        for (int tu = 0; tu < c->tiles[0]; tu++) {
            int x0, x1;
            texres__tile_range(tu, c->tiles[0], w, &x0, &x1);
            float cnt = (float)(y1 - y0) * (float)(x1 - x0);
            for (int v = 0; v < 2; v++) {
                float *o = c->d + texres__content_index(c, k, axis, v, tu, tv);
                for (int ch = 0; ch < 4; ch++)
                    o[ch] = o[ch] > 0 ? o[ch] / cnt : 0; /* a mean square is never negative */
            }
        }
    }
}

/* The sRGB decode's first and second derivatives (per unit of the encoded
 * value). */
static double srgb_decode_d1(double s)
{
    return s <= 0.04045 ? 1 / 12.92 : 2.4 / 1.055 * pow((s + 0.055) / 1.055, 1.4);
}

static double srgb_decode_d2(double s)
{
    return s <= 0.04045 ? 0 : 2.4 * 1.4 / (1.055 * 1.055) * pow((s + 0.055) / 1.055, 0.4);
}

/* The bias of level k (a: w x h, C channels of 8-bit sRGB) into c->bias:
 * interpolating a cell's four texels in sRGB and decoding after loses, on
 * the cell's mean, decode''(mean) / 2 times the weighted variance of the
 * corners under the bilinear weights, integrated over the cell (Jensen's
 * gap to second order), against decoding first: with corners a b / c d,
 * (a^2 + b^2 + c^2 + d^2) / 4 - t'Mt, M the integrals of the weights'
 * products (1/9 a corner with itself, 1/18 an edge's two, 1/36 a
 * diagonal's). Each texel is the top-left corner of one cell (wrapped);
 * the loss is averaged over the tile and turned into 8-bit sRGB at the
 * tile's mean (255 x loss / decode'(mean)). coverage: weighed as the bands
 * are. */
typedef struct bias_tables {
    float lin[256];               /* an 8-bit sRGB value decoded */
    float half_d2[1021];          /* by the sum of four 8-bit values: decode''(their mean) / 2, per 8-bit unit squared */
} bias_tables;

static void bias_tables_make(bias_tables *t)
{
    for (int i = 0; i < 256; i++)
        t->lin[i] = texres__srgb_to_linear(i / 255.0f);
    for (int i = 0; i < 1021; i++)
        t->half_d2[i] = (float)(srgb_decode_d2(i / 1020.0) / (2.0 * 255.0 * 255.0));
}

static void measure_bias(texres__content *c, const bias_tables *bt, int k, const uint8_t *a, int C, int w, int h,
                         float coverage, const uint8_t *mask)
{
    const float *lin = bt->lin, *half_d2 = bt->half_d2;
    for (int tv = 0; tv < c->tiles[1]; tv++) {
        int y0, y1;
        texres__tile_range(tv, c->tiles[1], h, &y0, &y1);
        for (int tu = 0; tu < c->tiles[0]; tu++) {
            int x0, x1;
            texres__tile_range(tu, c->tiles[0], w, &x0, &x1);
            double loss[3] = {0, 0, 0}, mean[3] = {0, 0, 0};
            size_t covered = 0;
#ifdef CONTENT_SSE
            /* a cell's three channels in lanes (the fourth dropped): the
             * integer variance in floats is exact (every term under 2^24),
             * then the same float products, and the same double sums per
             * channel in the same order */
            const uint8_t *end = a + (size_t)w * (size_t)h * (size_t)C;
            const __m128 k5 = _mm_set1_ps(5), k4 = _mm_set1_ps(4), k2 = _mm_set1_ps(2), inv36 = _mm_set1_ps(1.0f / 36);
            __m128d l01 = _mm_setzero_pd(), l23 = l01, m01 = l01, m23 = l01;
            for (int y = y0; y < y1; y++) {
                const uint8_t *row = a + (size_t)y * (size_t)w * (size_t)C,
                              *down = a + (size_t)(y + 1 < h ? y + 1 : 0) * (size_t)w * (size_t)C;
                for (int x = x0; x < x1; x++) {
                    if (mask && !mask[(size_t)y * (size_t)w + (size_t)x])
                        continue;
                    covered++;
                    size_t x_0 = (size_t)x * (size_t)C, x_1 = x + 1 < w ? x_0 + (size_t)C : 0;
                    float cov = coverage > 0 && C == 4 ? fminf(1, row[x_0 + 3] * (1.0f / 255) / coverage) : 1;
                    __m128i ia = texel_u8(row + x_0, C, end), ib = texel_u8(row + x_1, C, end),
                            ic = texel_u8(down + x_0, C, end), id = texel_u8(down + x_1, C, end);
                    __m128 ta = _mm_cvtepi32_ps(ia), tb = _mm_cvtepi32_ps(ib), tc = _mm_cvtepi32_ps(ic),
                           td = _mm_cvtepi32_ps(id);
                    __m128 sq = _mm_add_ps(
                        _mm_add_ps(_mm_add_ps(_mm_mul_ps(ta, ta), _mm_mul_ps(tb, tb)), _mm_mul_ps(tc, tc)),
                        _mm_mul_ps(td, td));
                    __m128 side = _mm_add_ps(
                        _mm_add_ps(_mm_add_ps(_mm_mul_ps(ta, tb), _mm_mul_ps(tc, td)), _mm_mul_ps(ta, tc)),
                        _mm_mul_ps(tb, td));
                    __m128 diag = _mm_add_ps(_mm_mul_ps(ta, td), _mm_mul_ps(tb, tc));
                    __m128 var36 = _mm_sub_ps(_mm_sub_ps(_mm_mul_ps(k5, sq), _mm_mul_ps(k4, side)),
                                              _mm_mul_ps(k2, diag));
                    int si[4], ai[4];
                    _mm_storeu_si128((__m128i *)si, _mm_add_epi32(_mm_add_epi32(ia, ib), _mm_add_epi32(ic, id)));
                    _mm_storeu_si128((__m128i *)ai, ia);
                    __m128 hd = _mm_setr_ps(half_d2[si[0]], half_d2[si[1]], half_d2[si[2]], 0);
                    __m128 t = _mm_mul_ps(_mm_mul_ps(_mm_mul_ps(_mm_set1_ps(cov * cov), hd), var36), inv36);
                    __m128 ln = _mm_setr_ps(lin[ai[0]], lin[ai[1]], lin[ai[2]], 0);
                    l01 = _mm_add_pd(l01, _mm_cvtps_pd(t));
                    l23 = _mm_add_pd(l23, _mm_cvtps_pd(_mm_movehl_ps(t, t)));
                    m01 = _mm_add_pd(m01, _mm_cvtps_pd(ln));
                    m23 = _mm_add_pd(m23, _mm_cvtps_pd(_mm_movehl_ps(ln, ln)));
                }
            }
            double l4[4], m4[4];
            _mm_storeu_pd(l4, l01);
            _mm_storeu_pd(l4 + 2, l23);
            _mm_storeu_pd(m4, m01);
            _mm_storeu_pd(m4 + 2, m23);
            for (int ch = 0; ch < 3; ch++)
                loss[ch] = l4[ch], mean[ch] = m4[ch];
#else
            for (int y = y0; y < y1; y++) {
                const uint8_t *row = a + (size_t)y * (size_t)w * (size_t)C,
                              *down = a + (size_t)(y + 1 < h ? y + 1 : 0) * (size_t)w * (size_t)C;
                for (int x = x0; x < x1; x++) {
                    if (mask && !mask[(size_t)y * (size_t)w + (size_t)x])
                        continue;
                    covered++;
                    size_t x_0 = (size_t)x * (size_t)C, x_1 = x + 1 < w ? x_0 + (size_t)C : 0;
                    float cov = coverage > 0 && C == 4 ? fminf(1, row[x_0 + 3] * (1.0f / 255) / coverage) : 1;
                    for (int ch = 0; ch < 3; ch++) {
                        int ta = row[x_0 + (size_t)ch], tb = row[x_1 + (size_t)ch], tc = down[x_0 + (size_t)ch],
                            td = down[x_1 + (size_t)ch];
                        /* 36 x the variance, exact in integers (0 on a flat cell) */
                        int var36 = 5 * (ta * ta + tb * tb + tc * tc + td * td) -
                                    4 * (ta * tb + tc * td + ta * tc + tb * td) - 2 * (ta * td + tb * tc);
                        loss[ch] += cov * cov * half_d2[ta + tb + tc + td] * (float)var36 * (1.0f / 36);
                        mean[ch] += lin[ta];
                    }
                }
            }
#endif
            /* the loss per texel of the tile (as the bands), at the covered texels' mean */
            double n = (double)(y1 - y0) * (double)(x1 - x0), nm = covered ? (double)covered : 1;
            float *out = c->bias + texres__content_bias_index(c, k, tu, tv);
            for (int ch = 0; ch < 3; ch++)
                out[ch] = (float)(255 * (loss[ch] / n) /
                                  srgb_decode_d1(texres__linear_to_srgb((float)(mean[ch] / nm))));
            out[3] = 0;
        }
    }
}

/* Where the pyramid's images go, in one buffer allocated once: at level k
 * (w x h) each half at offset 0 and level k+1 after the larger half. Level
 * k itself lies after level k-1's larger half, at least twice the bytes of
 * everything level k writes (each half plus level k+1 is at most 3/4 of
 * level k, level k at most 1/2 of level k-1's larger half), so nothing
 * overwrites what is still read. Returns level k's offset for level k+1
 * and the buffer's bytes over all levels; texel = bytes per texel. */
static size_t next_offset(int w, int h, size_t texel)
{
    size_t u = w >= 2 ? (size_t)(w >> 1) * (size_t)h : 0, v = h >= 2 ? (size_t)w * (size_t)(h >> 1) : 0;
    return (u > v ? u : v) * texel;
}

static size_t pyramid_bytes(int w, int h, int bands, size_t texel)
{
    size_t most = 0;
    for (int k = 0; k < bands; k++) {
        int nw = w >> 1 > 0 ? w >> 1 : 1, nh = h >> 1 > 0 ? h >> 1 : 1;
        size_t need = next_offset(w, h, texel) + (k + 1 < bands ? (size_t)nw * (size_t)nh * texel : 0);
        if (need > most)
            most = need;
        w = nw, h = nh;
    }
    return most;
}

/* Level k+1's coverage (nw x nh) from level k's (w x h): a texel is
 * covered where a texel it is made from is (an odd size's last column or
 * row joins the texel before it). */
static void cover_halve(const uint8_t *src, int w, int h, uint8_t *dst, int nw, int nh)
{
    memset(dst, 0, (size_t)nw * (size_t)nh);
    for (int y = 0; y < h; y++) {
        const uint8_t *row = src + (size_t)y * (size_t)w;
        uint8_t *out = dst + (size_t)(y >> 1 < nh ? y >> 1 : nh - 1) * (size_t)nw;
        int pairs = w >> 1 < nw ? w >> 1 : nw;
        for (int x = 0; x < pairs; x++)
            out[x] |= row[2 * x] | row[2 * x + 1];
        for (int x = 2 * pairs; x < w; x++)
            out[nw - 1] |= row[x];
    }
}

/* What the lookups near covered texels read (w x h): src dilated by one
 * texel, wrapping (a bilinear tap's neighbour, a pixel's one-texel
 * filter), rows OR-ed first into dst's row, then its neighbours through
 * tmp (w bytes). false when that is every texel (dst then unused). */
static bool cover_dilate(const uint8_t *src, int w, int h, uint8_t *dst, uint8_t *tmp)
{
    for (int y = 0; y < h; y++) {
        const uint8_t *r0 = src + (size_t)texres__wrap(y - 1, h) * (size_t)w, *r1 = src + (size_t)y * (size_t)w,
                      *r2 = src + (size_t)texres__wrap(y + 1, h) * (size_t)w;
        for (int x = 0; x < w; x++)
            tmp[x] = r0[x] | r1[x] | r2[x];
        uint8_t *out = dst + (size_t)y * (size_t)w;
        for (int x = 1; x + 1 < w; x++)
            out[x] = tmp[x - 1] | tmp[x] | tmp[x + 1];
        out[0] = tmp[w - 1] | tmp[0] | tmp[w > 1 ? 1 : 0];
        if (w > 1)
            out[w - 1] = tmp[w - 2] | tmp[w - 1] | tmp[0];
    }
    return memchr(dst, 0, (size_t)w * (size_t)h) != NULL;
}

texres_result texres__content_analyze(texres_context *ctx, const texres__pixels *px, texres__resize_kind kind,
                                      int serial, float coverage, const uint8_t *cover, const char *name,
                                      texres__content *out)
{
    texres__content c = {.width = px->width, .height = px->height};
    texres__content_layout(px->width, px->height, c.tiles, &c.bands);
    texres__resize_options ro = {.kind = kind, .serial = serial};
    /* every level and half in one buffer (pyramid_bytes), so that the
     * levels cost one allocation and one set of page faults */
    texres__pixels level = {0};
    uint8_t *a8 = NULL, *h8 = NULL, *buf = NULL;
    const texres__pixels *cur = px;
    texres__resizer *rz = NULL;
    texres_result r;
    size_t texel = (size_t)px->channels * (size_t)px->bytes_per_channel; /* the levels' bytes are under px's */
    texres__tap *taps = texres__calloc(ctx, (size_t)(px->width > px->height ? px->width : px->height), sizeof *taps);
    float *scratch = texres__calloc(ctx, (size_t)px->width * 4 * 11, sizeof *scratch);
    size_t buf_n = pyramid_bytes(px->width, px->height, c.bands, texel);
    /* the coverage by level: the level's own (level 0's the caller's),
     * the next one's, and the level's dilated */
    size_t n0 = (size_t)px->width * (size_t)px->height, half_n = n0 / 2 + 1;
    uint8_t *cov_buf = cover ? texres__alloc(ctx, n0 + 2 * half_n + (size_t)px->width) : NULL;
    const uint8_t *cov_level = cover;
    if (cover && !cov_buf)
        goto oom;
    if (!taps || !scratch || (buf_n && !(buf = texres__alloc(ctx, buf_n))) ||
        texres__resizer_create(ctx, &rz) != TEXRES_OK)
        goto oom;
    texres__advise_huge_pages(buf, buf_n); /* written once through, in every analysis a fresh one */
    TEXRES__TRY(content_alloc(ctx, &c, name));
    bias_tables bt;
    if (kind == TEXRES__RESIZE_COLOR)
        bias_tables_make(&bt);
    for (int k = 0; k < c.bands; k++) {
        int w = cur->width, h = cur->height;
        bool last = k + 1 == c.bands;
        /* 8-bit RGB and RGBA are read as they are; others as RGBA8 copies */
        bool direct = cur->bytes_per_channel == 1 && cur->channels >= 3;
        int C = direct ? cur->channels : 4;
        const uint8_t *av = cur->data;
        texres__pixels half = {.channels = px->channels,
                               .bytes_per_channel = px->bytes_per_channel,
                               .format = px->format,
                               .data = buf},
                       next = {.width = w >> 1 > 0 ? w >> 1 : 1,
                               .height = h >> 1 > 0 ? h >> 1 : 1,
                               .channels = px->channels,
                               .bytes_per_channel = px->bytes_per_channel,
                               .format = px->format,
                               .data = buf + next_offset(w, h, texel)};
        bool made = false;
        if (!direct && !(av = a8 = texres__pixels_to_rgba8(ctx, cur)))
            goto oom;
        const uint8_t *seen = cov_level && cover_dilate(cov_level, w, h, cov_buf, cov_buf + n0 + 2 * half_n) ? cov_buf
                                                                                                             : NULL;
        if (!seen)
            cov_level = NULL; /* all covered here, so at every coarser level */
        if (last)
            rect_means(av, C, w, 0, w, 0, h, c.mean);
        if (k == 0)
            tile_means(&c, av, C, w, h, seen);
        if (kind == TEXRES__RESIZE_COLOR)
            measure_bias(&c, &bt, k, av, C, w, h, coverage, seen);
        for (int axis = 0; axis < 2; axis++) {
            if ((axis == 0 ? w : h) < 2)
                continue; /* nothing to halve: the band is zero */
            half.width = axis == 0 ? w >> 1 : w;
            half.height = axis == 1 ? h >> 1 : h;
            TEXRES__TRY(texres__resizer_run(rz, cur, &half, &ro, name));
            const uint8_t *hv = half.data;
            if (!direct && !(hv = h8 = texres__pixels_to_rgba8(ctx, &half)))
                goto oom;
            measure_band(&c, k, axis, av, C, w, h, hv, coverage, seen, taps, scratch);
            texres__free(ctx, h8);
            h8 = NULL;
            if (axis == 0 && !last) {
                /* the next level from the u-halved one: the same separable
                 * filter, on half the input */
                TEXRES__TRY(texres__resizer_run(rz, &half, &next, &ro, name));
                made = true;
            }
        }
        texres__free(ctx, a8);
        a8 = NULL;
        if (cov_level && !last) {
            uint8_t *dst = cov_buf + n0 + (k % 2) * half_n; /* the other of the two */
            cover_halve(cov_level, w, h, dst, next.width, next.height);
            cov_level = dst;
        }
        if (!last) {
            if (!made) /* one texel wide: only v halves */
                TEXRES__TRY(texres__resizer_run(rz, cur, &next, &ro, name));
            level = next;
            cur = &level;
            size_t rest = pyramid_bytes(next.width, next.height, c.bands - k - 1, texel),
                   lb = (size_t)next.width * (size_t)next.height * texel;
            if (k == 0 && rest + lb < buf_n) {
                /* the other levels need 7/16 of level 0's buffer: level 1
                 * moves behind what they write, and the rest goes back (as
                 * the old per-level images did; a failed shrink keeps all) */
                memmove(buf + rest, next.data, lb);
                uint8_t *nb = texres__realloc(ctx, buf, rest + lb);
                if (nb)
                    buf = nb;
                level.data = buf + rest;
            }
        }
    }
    if (c.bands == 0) { /* one texel */
        if (!(a8 = texres__pixels_to_rgba8(ctx, px)))
            goto oom;
        rect_means(a8, 4, 1, 0, 1, 0, 1, c.mean);
        tile_means(&c, a8, 4, 1, 1, NULL);
        texres__free(ctx, a8);
        a8 = NULL;
    }
    memcpy(c.d + payload_floats(&c) - 4, c.mean, sizeof c.mean);
    texres__resizer_release(rz);
    texres__free(ctx, cov_buf);
    texres__free(ctx, buf);
    texres__free(ctx, taps);
    texres__free(ctx, scratch);
    *out = c;
    return TEXRES_OK;
oom:
    r = texres__error(ctx, TEXRES_ERROR_OUT_OF_MEMORY, "%s: out of memory for its analysis", name);
fail:
    texres__resizer_release(rz);
    texres__free(ctx, cov_buf);
    texres__free(ctx, buf);
    texres__free(ctx, taps);
    texres__free(ctx, scratch);
    texres__free(ctx, a8);
    texres__free(ctx, h8);
    texres__content_free(ctx, &c);
    return r;
}

typedef struct cache_header {
    uint32_t magic, version;
    int32_t width, height, bands, tiles[2], pad;
    uint64_t key;
    uint64_t sum;                 /* texres__checksum64 of the floats, seeded by key: a damaged entry is a miss */
    uint64_t pad2;                /* keeps the floats 16-byte aligned */
} cache_header;

texres_result texres__content_cache_load(texres_context *ctx, const char *dir, uint64_t key, int w, int h,
                                         texres__content *out)
{
    (void)ctx;
    memset(out, 0, sizeof *out);
    texres__content c = {.width = w, .height = h};
    texres__content_layout(w, h, c.tiles, &c.bands);
    size_t n = payload_floats(&c);
    texres__cache_map m;
    if (!texres__cache_open(dir, "content", key, sizeof(cache_header) + n * sizeof(float), &m))
        return TEXRES_ERROR_IO;
    cache_header hd;
    memcpy(&hd, m.data, sizeof hd);
    if (hd.magic != CACHE_MAGIC || hd.version != CACHE_VERSION || hd.key != key || hd.width != w || hd.height != h ||
        hd.bands != c.bands || hd.tiles[0] != c.tiles[0] || hd.tiles[1] != c.tiles[1] ||
        hd.sum != texres__checksum64(m.data + sizeof hd, n * sizeof(float), key)) {
        texres__cache_close(&m);
        return TEXRES_ERROR_IO;
    }
    /* read in place: the mapping's pages are the page cache's, so a warm
     * read copies nothing (the header keeps the floats 16-byte aligned) */
    c.map = m;
    c.d = (float *)(m.data + sizeof hd);
    bind_payload(&c);
    memcpy(c.mean, c.d + n - 4, sizeof c.mean);
    *out = c;
    return TEXRES_OK;
}

texres_result texres__content_cache_save(texres_context *ctx, const char *dir, uint64_t key, const texres__content *c)
{
    size_t n = payload_floats(c);
    cache_header hd = {.magic = CACHE_MAGIC, .version = CACHE_VERSION, .width = c->width, .height = c->height,
                       .bands = c->bands, .tiles = {c->tiles[0], c->tiles[1]}, .key = key,
                       .sum = texres__checksum64(c->d, n * sizeof(float), key)};
    return texres__cache_put(ctx, dir, "content", key, &hd, sizeof hd, c->d, n * sizeof(float));
}
