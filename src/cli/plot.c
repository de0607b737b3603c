/* A log-log line plot drawn into an image and written as a PNG (plot.h). */
#include "plot.h"

#include <ctype.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>

#include "haze/image.h"

#define PLOT_W 720
#define PLOT_H 440
#define LEFT 78
#define RIGHT 200 /* the legend's column */
#define TOP 20
#define BOTTOM 52
#define SCALE 2 /* font pixels per glyph pixel */

/* A 3x5 pixel font: five rows of three pixels, top row first, '1' lit. */
static const char *glyph(char ch)
{
    static const struct {
        char c;
        const char *rows;
    } font[] = {
        {'0', "111101101101111"}, {'1', "010110010010111"}, {'2', "111001111100111"},
        {'3', "111001111001111"}, {'4', "101101111001001"}, {'5', "111100111001111"},
        {'6', "111100111101111"}, {'7', "111001010010010"}, {'8', "111101111101111"},
        {'9', "111101111001111"}, {'a', "010101111101101"}, {'b', "110101110101110"},
        {'c', "011100100100011"}, {'d', "110101101101110"}, {'e', "111100110100111"},
        {'f', "111100110100100"}, {'g', "011100101101011"}, {'h', "101101111101101"},
        {'i', "111010010010111"}, {'j', "001001001101010"}, {'k', "101101110101101"},
        {'l', "100100100100111"}, {'m', "101111111101101"}, {'n', "110101101101101"},
        {'o', "010101101101010"}, {'p', "110101110100100"}, {'q', "010101101110011"},
        {'r', "110101110101101"}, {'s', "011100010001110"}, {'t', "111010010010010"},
        {'u', "101101101101111"}, {'v', "101101101101010"}, {'w', "101101111111101"},
        {'x', "101101010101101"}, {'y', "101101010010010"}, {'z', "111001010100111"},
        {'.', "000000000000010"}, {'-', "000000111000000"}, {'+', "000010111010000"},
        {'(', "010100100100010"}, {')', "010001001001010"}, {',', "000000000010100"},
        {':', "000010000010000"}, {'/', "001001010100100"}, {'=', "000111000111000"},
    };
    const char c = (char)tolower((unsigned char)ch);
    for (size_t i = 0; i < sizeof font / sizeof font[0]; ++i)
        if (font[i].c == c)
            return font[i].rows;
    return NULL; /* a space, or a character the font does not have */
}

typedef struct canvas {
    float *r, *g, *b, *a;
} canvas;

static void dot(const canvas *cv, int x, int y, const float rgb[3])
{
    if (x < 0 || y < 0 || x >= PLOT_W || y >= PLOT_H)
        return;
    const int i = y * PLOT_W + x;
    cv->r[i] = rgb[0];
    cv->g[i] = rgb[1];
    cv->b[i] = rgb[2];
    cv->a[i] = 1.0f;
}

static void line(const canvas *cv, int x0, int y0, int x1, int y1, const float rgb[3])
{
    const int dx = abs(x1 - x0), dy = -abs(y1 - y0), sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
    for (int e = dx + dy;;) {
        dot(cv, x0, y0, rgb);
        if (x0 == x1 && y0 == y1)
            return;
        const int e2 = 2 * e;
        if (e2 >= dy) {
            e += dy;
            x0 += sx;
        }
        if (e2 <= dx) {
            e += dx;
            y0 += sy;
        }
    }
}

static void box(const canvas *cv, int cx, int cy, int half, const float rgb[3])
{
    for (int y = cy - half; y <= cy + half; ++y)
        for (int x = cx - half; x <= cx + half; ++x)
            dot(cv, x, y, rgb);
}

/* Text with its top-left corner at (x, y); returns its width in pixels. */
static int text(const canvas *cv, int x, int y, const char *s, const float rgb[3])
{
    int x0 = x;
    for (; *s; ++s, x += 4 * SCALE) {
        const char *rows = glyph(*s);
        for (int k = 0; rows != NULL && k < 15; ++k)
            if (rows[k] == '1')
                for (int d = 0; d < SCALE * SCALE; ++d)
                    dot(cv, x + (k % 3) * SCALE + d % SCALE, y + (k / 3) * SCALE + d / SCALE, rgb);
    }
    return x - x0;
}

/* The decades that hold every positive value of the series along one axis. */
static void decades(const haze_cli_series *s, int count, bool along_x, int *lo, int *hi)
{
    double mn = HUGE_VAL, mx = 0.0;
    for (int i = 0; i < count; ++i)
        for (int k = 0; k < s[i].count; ++k) {
            const double v = along_x ? s[i].x[k] : s[i].y[k];
            if (v > 0.0 && isfinite(v)) {
                mn = fmin(mn, v);
                mx = fmax(mx, v);
            }
        }
    if (!(mx > 0.0)) {
        mn = 1.0;
        mx = 10.0;
    }
    *lo = (int)floor(log10(mn));
    *hi = (int)ceil(log10(mx));
    if (*hi <= *lo)
        *hi = *lo + 1;
}

haze_status haze_cli_plot_loglog(const char *path, const haze_cli_series *series, int count,
                                 const char *x_label, const char *y_label, haze_error *err)
{
    static const float colors[8][3] = {
        {0.85f, 0.10f, 0.10f}, {0.10f, 0.45f, 0.85f}, {0.10f, 0.65f, 0.20f}, {0.60f, 0.20f, 0.75f},
        {0.95f, 0.55f, 0.00f}, {0.00f, 0.65f, 0.65f}, {0.45f, 0.30f, 0.15f}, {0.90f, 0.20f, 0.60f}};
    static const float ink[3] = {0.0f, 0.0f, 0.0f}, grid[3] = {0.85f, 0.85f, 0.85f};
    const char *names[4] = {"R", "G", "B", "A"};
    haze_image *img = NULL;
    haze_status s = haze_image_create(PLOT_W, PLOT_H, 4, names, &img, err);
    if (s != HAZE_OK)
        return s;
    canvas cv = {haze_image_channel(img, "R"), haze_image_channel(img, "G"),
                 haze_image_channel(img, "B"), haze_image_channel(img, "A")};
    for (int i = 0; i < PLOT_W * PLOT_H; ++i)
        cv.r[i] = cv.g[i] = cv.b[i] = cv.a[i] = 1.0f;
    int x_lo, x_hi, y_lo, y_hi;
    decades(series, count, true, &x_lo, &x_hi);
    decades(series, count, false, &y_lo, &y_hi);
    const int x0 = LEFT, x1 = PLOT_W - RIGHT, y0 = PLOT_H - BOTTOM, y1 = TOP;
    /* Decade grid lines and their labels. */
    char label[32];
    for (int d = x_lo; d <= x_hi; ++d) {
        const int x = x0 + (x1 - x0) * (d - x_lo) / (x_hi - x_lo);
        line(&cv, x, y0, x, y1, grid);
        snprintf(label, sizeof label, "1e%d", d);
        text(&cv, x - 8, y0 + 6, label, ink);
    }
    for (int d = y_lo; d <= y_hi; ++d) {
        const int y = y0 - (y0 - y1) * (d - y_lo) / (y_hi - y_lo);
        line(&cv, x0, y, x1, y, grid);
        snprintf(label, sizeof label, "1e%d", d);
        text(&cv, 8, y - 5, label, ink);
    }
    line(&cv, x0, y0, x1, y0, ink);
    line(&cv, x0, y0, x0, y1, ink);
    text(&cv, x0 + 10, PLOT_H - 18, x_label, ink);
    text(&cv, x1 + 14, TOP, y_label, ink);
    /* The curves, and the legend beside the plot. */
    for (int i = 0; i < count && i < 8; ++i) {
        int px = 0, py = 0;
        for (int k = 0; k < series[i].count; ++k) {
            const double lx = log10(fmax(series[i].x[k], pow(10.0, x_lo)));
            const double ly = log10(fmax(series[i].y[k], pow(10.0, y_lo)));
            const int x = x0 + (int)lround((x1 - x0) * (lx - x_lo) / (x_hi - x_lo));
            const int y = y0 - (int)lround((y0 - y1) * (ly - y_lo) / (y_hi - y_lo));
            if (k > 0 && !series[i].points_only)
                line(&cv, px, py, x, y, colors[i]);
            box(&cv, x, y, 2, colors[i]);
            px = x;
            py = y;
        }
        const int ly = TOP + 30 + 18 * i;
        box(&cv, x1 + 20, ly + 4, 4, colors[i]);
        text(&cv, x1 + 30, ly, series[i].name, ink);
    }
    const float white[3] = {1.0f, 1.0f, 1.0f};
    s = haze_png_write(img, path, white, err);
    haze_image_destroy(img);
    return s;
}
