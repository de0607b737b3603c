/* haze compare's figures: per channel statistics, pooled RMSE, the JSON and table reports and the
 * heat map (compare_report.h). */
#include "compare_report.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#define UNDEFINED ((double)NAN) /* a figure over no pixels */

void haze_cli_compare_accumulate(channel_stats *s, const float *a, const float *b, size_t n)
{
    for (size_t i = 0; i < n; ++i) {
        const bool fa = isfinite(a[i]), fb = isfinite(b[i]);
        if (fa) {
            s->finite_a++;
            s->sum_a += (double)a[i];
        }
        if (fb) {
            s->finite_b++;
            s->sum_b += (double)b[i];
        }
        s->nonfinite_mismatch += fa != fb;
        if (!fa || !fb)
            continue;
        const double e = fabs((double)a[i] - (double)b[i]);
        s->compared++;
        s->sum_sq += e * e;
        if (e > s->max_abs)
            s->max_abs = e;
        s->over_1e3 += e > 1e-3;
        s->over_1e2 += e > 1e-2;
    }
}

static double ratio(double num, size_t den)
{
    return den > 0 ? num / (double)den : UNDEFINED;
}

/* RMSE pooled over the named channels, NAN when any is missing or nothing was compared. */
static double pooled_rmse(const channel_stats *s, int count, const char *const *names, int k)
{
    double sum = 0.0;
    size_t n = 0;
    for (int j = 0; j < k; ++j) {
        int found = -1;
        for (int i = 0; i < count; ++i)
            if (strcmp(s[i].name, names[j]) == 0)
                found = i;
        if (found < 0)
            return UNDEFINED;
        sum += s[found].sum_sq;
        n += s[found].compared;
    }
    return sqrt(ratio(sum, n));
}

static void json_number(cJSON *o, const char *key, double v)
{
    /* JSON has no NaN: an undefined figure (nothing compared) is null. */
    if (isfinite(v))
        cJSON_AddNumberToObject(o, key, v);
    else
        cJSON_AddNullToObject(o, key);
}

/* A part's figures: size, window, channels, pooled RMSEs. */
static void json_part(cJSON *o, const compare_part *p)
{
    cJSON_AddNumberToObject(o, "width", p->width);
    cJSON_AddNumberToObject(o, "height", p->height);
    const int win[4] = {p->window[0], p->window[1], p->window[2], p->window[3]};
    cJSON_AddItemToObject(o, "window", cJSON_CreateIntArray(win, 4));
    cJSON *chans = cJSON_AddObjectToObject(o, "channels");
    const size_t pixels = (size_t)p->width * (size_t)p->height;
    for (int i = 0; i < p->count; ++i) {
        const channel_stats *s = &p->stats[i];
        cJSON *c = cJSON_AddObjectToObject(chans, s->name);
        json_number(c, "rmse", sqrt(ratio(s->sum_sq, s->compared)));
        json_number(c, "max_abs", s->compared > 0 ? s->max_abs : UNDEFINED);
        json_number(c, "mean_a", ratio(s->sum_a, s->finite_a));
        json_number(c, "mean_b", ratio(s->sum_b, s->finite_b));
        json_number(c, "frac_over_1e-3", ratio((double)s->over_1e3, s->compared));
        json_number(c, "frac_over_1e-2", ratio((double)s->over_1e2, s->compared));
        cJSON_AddNumberToObject(c, "nonfinite_a", (double)(pixels - s->finite_a));
        cJSON_AddNumberToObject(c, "nonfinite_b", (double)(pixels - s->finite_b));
        cJSON_AddNumberToObject(c, "nonfinite_mismatch", (double)s->nonfinite_mismatch);
        cJSON_AddNumberToObject(c, "compared", (double)s->compared);
    }
    json_number(o, "rgb_rmse", p->rgb_rmse);
    json_number(o, "alpha_rmse", p->alpha_rmse);
}

bool haze_cli_compare_print_json(const char *path_a, const char *path_b, const compare_part *parts,
                                 int part_count, bool multipart, const compare_verdict *v)
{
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "a", path_a);
    cJSON_AddStringToObject(root, "b", path_b);
    if (multipart) {
        cJSON *o = cJSON_AddObjectToObject(root, "parts");
        for (int k = 0; k < part_count; ++k)
            json_part(cJSON_AddObjectToObject(o, parts[k].name), &parts[k]);
    } else {
        json_part(root, &parts[0]);
    }
    json_number(root, "max_abs", v->max_abs);
    cJSON_AddNumberToObject(root, "nonfinite_mismatch", (double)v->nonfinite_mismatch);
    if (v->verdict != NULL)
        cJSON_AddStringToObject(root, "verdict", v->verdict);
    char *text = cJSON_PrintUnformatted(root);
    cJSON_Delete(root);
    if (text == NULL)
        return false;
    puts(text);
    cJSON_free(text);
    return true;
}

void haze_cli_compare_print_table(const char *path_a, const char *path_b, const compare_part *parts,
                                  int part_count, bool multipart, const compare_verdict *v)
{
    for (int k = 0; k < part_count; ++k) {
        const compare_part *p = &parts[k];
        const size_t pixels = (size_t)p->width * (size_t)p->height;
        if (multipart)
            printf("part '%s': ", p->name);
        printf("%s vs %s: %dx%d, %zu pixels (window %d,%d to %d,%d)\n", path_a, path_b, p->width,
               p->height, pixels, p->window[0], p->window[1], p->window[2], p->window[3]);
        printf("%-10s %12s %12s %12s %12s %9s %9s %8s %8s\n", "channel", "rmse", "max_abs",
               "mean_a", "mean_b", ">1e-3", ">1e-2", "bad_a", "bad_b");
        for (int i = 0; i < p->count; ++i) {
            const channel_stats *s = &p->stats[i];
            printf("%-10s %12.6g %12.6g %12.6g %12.6g %9.6f %9.6f %8zu %8zu\n", s->name,
                   sqrt(ratio(s->sum_sq, s->compared)), s->compared > 0 ? s->max_abs : UNDEFINED,
                   ratio(s->sum_a, s->finite_a), ratio(s->sum_b, s->finite_b),
                   ratio((double)s->over_1e3, s->compared), ratio((double)s->over_1e2, s->compared),
                   pixels - s->finite_a, pixels - s->finite_b);
        }
        if (isfinite(p->rgb_rmse))
            printf("rgb rmse %.6g\n", p->rgb_rmse);
        if (isfinite(p->alpha_rmse))
            printf("alpha rmse %.6g\n", p->alpha_rmse);
    }
    if (v->verdict != NULL)
        printf("%s: max |A-B| %.6g, %zu samples finite in one file only\n", v->verdict, v->max_abs,
               v->nonfinite_mismatch);
}

void haze_cli_compare_finish_part(compare_part *p)
{
    static const char *const rgb[3] = {"R", "G", "B"};
    static const char *const alpha[1] = {"A"};
    p->rgb_rmse = pooled_rmse(p->stats, p->count, rgb, 3);
    p->alpha_rmse = pooled_rmse(p->stats, p->count, alpha, 1);
}

/* The heat map: luminance of |A-B| over R,G,B (Rec. 709 weights) when all three are compared,
 * else the mean |A-B| over the compared channels; times scale, through black-red-yellow-white.
 * The PNG writer sRGB-encodes, which lifts small differences into view. */
haze_status haze_cli_compare_write_diff(const char *path, const haze_image *a, const haze_image *b,
                                        char names[][HAZE_IMAGE_NAME_SIZE], int count,
                                        bool have_scale, double scale, haze_error *err)
{
    const size_t n = (size_t)a->width * (size_t)a->height;
    static const char *const rgb[3] = {"R", "G", "B"};
    static const double luma[3] = {0.2126, 0.7152, 0.0722};
    const float *ca[MAX_COMPARED], *cb[MAX_COMPARED];
    double weight[MAX_COMPARED];
    int used = 0;
    bool have_rgb = true;
    for (int j = 0; j < 3; ++j) {
        bool found = false;
        for (int i = 0; i < count; ++i)
            found = found || strcmp(names[i], rgb[j]) == 0;
        have_rgb = have_rgb && found;
    }
    for (int i = 0; i < count; ++i) {
        double w = have_rgb ? 0.0 : 1.0 / count;
        for (int j = 0; j < 3 && have_rgb; ++j)
            if (strcmp(names[i], rgb[j]) == 0)
                w = luma[j];
        if (w == 0.0)
            continue;
        ca[used] = haze_image_channel(a, names[i]);
        cb[used] = haze_image_channel(b, names[i]);
        weight[used++] = w;
    }
    haze_image *map = NULL;
    haze_status s = haze_image_create(a->width, a->height, 3, rgb, &map, err);
    if (s != HAZE_OK)
        return s;
    float *out[3] = {map->channels[0], map->channels[1], map->channels[2]};
    /* First the difference itself into R (NaN marks a non-finite input), then the colors. */
    double largest = 0.0;
    for (size_t p = 0; p < n; ++p) {
        double v = 0.0;
        bool bad = false;
        for (int i = 0; i < used; ++i) {
            bad = bad || !isfinite(ca[i][p]) || !isfinite(cb[i][p]);
            v += weight[i] * fabs((double)ca[i][p] - (double)cb[i][p]);
        }
        out[0][p] = bad ? NAN : (float)v;
        if (!bad && v > largest)
            largest = v;
    }
    const double gain = have_scale ? scale : (largest > 0.0 ? 1.0 / largest : 1.0);
    for (size_t p = 0; p < n; ++p) {
        if (isnan(out[0][p])) {
            out[0][p] = 1.0f;
            out[1][p] = 0.0f;
            out[2][p] = 1.0f;
            continue;
        }
        double v = gain * (double)out[0][p];
        v = v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v);
        for (int c = 0; c < 3; ++c) {
            const double x = 3.0 * v - (double)c;
            out[c][p] = (float)(x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x));
        }
    }
    s = haze_png_write(map, path, NULL, err);
    haze_image_destroy(map);
    return s;
}
