/* Pictures the CLI draws for people to look at: text in 3x5 glyphs (the
 * heatmap's and the difference picture's legends) and the false-colour
 * difference picture, scaled to its own largest difference so a small one
 * is still visible, with that scale written in it. */
#include "cli.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* 3x5 glyphs: digits, '+', '<' and '-' (bit 2 = left column). */
static const uint8_t GLYPHS[][5] = {
    {7, 5, 5, 5, 7}, {2, 6, 2, 2, 7}, {7, 1, 7, 4, 7}, {7, 1, 7, 1, 7}, {5, 5, 7, 1, 1},
    {7, 4, 7, 1, 7}, {7, 4, 7, 5, 7}, {7, 1, 1, 1, 1}, {7, 5, 7, 5, 7}, {7, 5, 7, 1, 7},
    {0, 2, 7, 2, 0}, {1, 2, 4, 2, 1}, {0, 0, 7, 0, 0},
};

void cli_draw_text(uint8_t *px, int w, int h, int x, int y, const char *s, int scale)
{
    for (; *s; s++, x += 4 * scale) {
        int g = *s >= '0' && *s <= '9' ? *s - '0' : *s == '+' ? 10 : *s == '<' ? 11 : 12;
        for (int r = 0; r < 5; r++)
            for (int c = 0; c < 3; c++)
                if (GLYPHS[g][r] & (4 >> c))
                    for (int dy = 0; dy < scale; dy++)
                        for (int dx = 0; dx < scale; dx++) {
                            int X = x + c * scale + dx, Y = y + r * scale + dy;
                            if (X >= 0 && X < w && Y >= 0 && Y < h)
                                memset(px + 3 * ((size_t)Y * w + X), 255, 3);
                        }
    }
}

/* t in [0, 1] -> black, blue, cyan, green, yellow, red: dark for no
 * difference, the hottest colour for the largest. */
static void ramp(double t, uint8_t rgb[3])
{
    static const float stops[6][3] = {{0, 0, 0}, {30, 40, 200}, {30, 190, 220}, {40, 200, 60}, {240, 220, 30},
                                      {230, 30, 30}};
    double x = (t < 0 ? 0 : t > 1 ? 1 : t) * 5;
    int i = (int)x;
    if (i >= 5)
        i = 4;
    double f = x - i;
    for (int c = 0; c < 3; c++)
        rgb[c] = (uint8_t)(stops[i][c] * (1 - f) + stops[i + 1][c] * f + 0.5);
}

int cli_diff_picture(const texres_image *a, const texres_image *b, texres_image *out)
{
    *out = (texres_image){0};
    if (a->width != b->width || a->height != b->height || a->channels != b->channels || a->channels < 1)
        return -1;
    int w = a->width, h = a->height, ch = a->channels < 3 ? a->channels : 3;
    int strip = h >= 120 ? 16 : 10, scale = strip >= 16 ? 2 : 1;
    uint8_t *px = calloc((size_t)w * (size_t)(h + strip), 3);
    if (!px)
        return -1;
    int max = 0;
    size_t n = (size_t)w * (size_t)h;
    for (size_t i = 0; i < n; i++)
        for (int c = 0; c < ch; c++) {
            int d = abs((int)a->pixels[i * a->channels + c] - (int)b->pixels[i * b->channels + c]);
            max = d > max ? d : max;
        }
    for (size_t i = 0; i < n; i++) {
        int d = 0;
        for (int c = 0; c < ch; c++) {
            int e = abs((int)a->pixels[i * a->channels + c] - (int)b->pixels[i * b->channels + c]);
            d = e > d ? e : d;
        }
        ramp(max ? (double)d / max : 0, px + 3 * i);
    }
    /* the legend: "0", the ramp, and the largest difference (8-bit levels) */
    char label[16];
    snprintf(label, sizeof label, "%d", max);
    int lw = 4 * scale * (int)strlen(label), x0 = 4 * scale + 4, x1 = w - lw - 4;
    int y0 = h + (strip - 5 * scale) / 2;
    cli_draw_text(px, w, h + strip, 2, y0, "0", scale);
    for (int x = x0; x < x1; x++) {
        uint8_t rgb[3];
        ramp((double)(x - x0) / (x1 - x0 > 1 ? x1 - x0 - 1 : 1), rgb);
        for (int y = h + 2; y < h + strip - 2; y++)
            memcpy(px + 3 * ((size_t)y * w + x), rgb, 3);
    }
    cli_draw_text(px, w, h + strip, x1 + 2, y0, label, scale);
    *out = (texres_image){.width = w, .height = h + strip, .channels = 3, .pixels = px};
    return max;
}
