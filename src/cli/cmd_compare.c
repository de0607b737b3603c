/* haze compare A.exr B.exr [--channels R,G,B,A] [--json] [--diff OUT.png] [--scale S]: how far two
 * images are apart, per channel. A measurement: the exit code is 0 whatever the difference. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "args.h"
#include "cli.h"
#include "haze/exr.h"
#include "haze/image.h"
#include "options.h"

#define MAX_COMPARED HAZE_IMAGE_MAX_CHANNELS
#define UNDEFINED ((double)NAN) /* a figure over no pixels */

/* What one channel's comparison found. Errors are taken over the pixels where both samples are
 * finite; each mean over the finite samples of its own image. */
typedef struct channel_stats {
    char name[HAZE_IMAGE_NAME_SIZE];
    double sum_sq, max_abs, sum_a, sum_b;
    size_t compared, finite_a, finite_b, over_1e3, over_1e2;
} channel_stats;

static void usage(FILE *out)
{
    fputs("usage: haze compare A.exr B.exr [--channels R,G,B,A] [--json] [--diff OUT.png] "
          "[--scale S]\n"
          "  Per channel: RMSE, max |A-B|, the mean of each image, and the fraction of pixels\n"
          "  whose |A-B| exceeds 1e-3 and 1e-2. Images must have the same size. NaN and inf\n"
          "  samples are counted and left out, never propagated.\n"
          "  --channels LIST  channels to compare (default: those of R,G,B,A in both files)\n"
          "  --json           one JSON object, with rgb_rmse (R,G,B pooled) and alpha_rmse\n"
          "  --diff OUT.png   heat map of the luminance of |A-B| over R,G,B (black, red, yellow,\n"
          "                   white); pixels with NaN or inf in either image are magenta\n"
          "  --scale S        heat map gain (default: 1 / the largest difference)\n",
          out);
}

/* Splits a comma-separated list into names; false on an empty, over-long or repeated name. */
static bool parse_channels(const char *list, char names[][HAZE_IMAGE_NAME_SIZE], int *count)
{
    *count = 0;
    const char *p = list;
    for (;;) {
        const char *comma = strchr(p, ',');
        const size_t len = comma != NULL ? (size_t)(comma - p) : strlen(p);
        if (len == 0 || len >= HAZE_IMAGE_NAME_SIZE || *count == MAX_COMPARED)
            return false;
        memcpy(names[*count], p, len);
        names[*count][len] = '\0';
        for (int i = 0; i < *count; ++i)
            if (strcmp(names[i], names[*count]) == 0)
                return false;
        ++*count;
        if (comma == NULL)
            return true;
        p = comma + 1;
    }
}

static void accumulate(channel_stats *s, const float *a, const float *b, size_t n)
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

static bool print_json(const char *path_a, const char *path_b, const haze_image *a,
                       const channel_stats *s, int count, double rgb_rmse, double alpha_rmse)
{
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "a", path_a);
    cJSON_AddStringToObject(root, "b", path_b);
    cJSON_AddNumberToObject(root, "width", a->width);
    cJSON_AddNumberToObject(root, "height", a->height);
    cJSON *chans = cJSON_AddObjectToObject(root, "channels");
    for (int i = 0; i < count; ++i) {
        cJSON *c = cJSON_AddObjectToObject(chans, s[i].name);
        json_number(c, "rmse", sqrt(ratio(s[i].sum_sq, s[i].compared)));
        json_number(c, "max_abs", s[i].compared > 0 ? s[i].max_abs : UNDEFINED);
        json_number(c, "mean_a", ratio(s[i].sum_a, s[i].finite_a));
        json_number(c, "mean_b", ratio(s[i].sum_b, s[i].finite_b));
        json_number(c, "frac_over_1e-3", ratio((double)s[i].over_1e3, s[i].compared));
        json_number(c, "frac_over_1e-2", ratio((double)s[i].over_1e2, s[i].compared));
        const size_t pixels = (size_t)a->width * (size_t)a->height;
        cJSON_AddNumberToObject(c, "nonfinite_a", (double)(pixels - s[i].finite_a));
        cJSON_AddNumberToObject(c, "nonfinite_b", (double)(pixels - s[i].finite_b));
        cJSON_AddNumberToObject(c, "compared", (double)s[i].compared);
    }
    json_number(root, "rgb_rmse", rgb_rmse);
    json_number(root, "alpha_rmse", alpha_rmse);
    char *text = cJSON_PrintUnformatted(root);
    cJSON_Delete(root);
    if (text == NULL)
        return false;
    puts(text);
    cJSON_free(text);
    return true;
}

static void print_table(const char *path_a, const char *path_b, const haze_image *a,
                        const channel_stats *s, int count, double rgb_rmse, double alpha_rmse)
{
    const size_t pixels = (size_t)a->width * (size_t)a->height;
    printf("%s vs %s: %dx%d, %zu pixels\n", path_a, path_b, a->width, a->height, pixels);
    printf("%-10s %12s %12s %12s %12s %9s %9s %8s %8s\n", "channel", "rmse", "max_abs", "mean_a",
           "mean_b", ">1e-3", ">1e-2", "bad_a", "bad_b");
    for (int i = 0; i < count; ++i)
        printf("%-10s %12.6g %12.6g %12.6g %12.6g %9.6f %9.6f %8zu %8zu\n", s[i].name,
               sqrt(ratio(s[i].sum_sq, s[i].compared)),
               s[i].compared > 0 ? s[i].max_abs : UNDEFINED, ratio(s[i].sum_a, s[i].finite_a),
               ratio(s[i].sum_b, s[i].finite_b), ratio((double)s[i].over_1e3, s[i].compared),
               ratio((double)s[i].over_1e2, s[i].compared), pixels - s[i].finite_a,
               pixels - s[i].finite_b);
    if (isfinite(rgb_rmse))
        printf("rgb rmse %.6g\n", rgb_rmse);
    if (isfinite(alpha_rmse))
        printf("alpha rmse %.6g\n", alpha_rmse);
}

/* The heat map: luminance of |A-B| over R,G,B (Rec. 709 weights) when all three are compared,
 * else the mean |A-B| over the compared channels; times scale, through black-red-yellow-white.
 * The PNG writer sRGB-encodes, which lifts small differences into view. */
static haze_status write_diff(const char *path, const haze_image *a, const haze_image *b,
                              char names[][HAZE_IMAGE_NAME_SIZE], int count, bool have_scale,
                              double scale, haze_error *err)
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

typedef struct compare_args {
    const char *path[2];
    const char *diff; /* --diff PNG, or NULL */
    bool json, have_list, have_scale;
    double scale;
    char names[MAX_COMPARED][HAZE_IMAGE_NAME_SIZE]; /* --channels */
    int count;
} compare_args;

/* Reads argv into *a. Returns -1 to go on, else the exit code (0 after --help, 2 on a usage
 * error, with its message on stderr). */
static int parse_args(int argc, char **argv, compare_args *a)
{
    memset(a, 0, sizeof *a);
    a->scale = 1.0;
    enum { OPT_CHANNELS, OPT_DIFF, OPT_SCALE, OPT_JSON, OPT_HELP };
    static const haze_cli_option table[] = {
        [OPT_CHANNELS] = {"--channels", 0, "a value"},
        [OPT_DIFF] = {"--diff", 0, "a value"},
        [OPT_SCALE] = {"--scale", 0, "a value"},
        [OPT_JSON] = {"--json", 0, NULL},
        [OPT_HELP] = {"--help", 'h', NULL},
    };
    haze_cli_options p;
    haze_cli_options_begin(&p, "haze compare", argc, argv, table, 5);
    for (;;) {
        const char *v = "";
        const int k = haze_cli_options_next(&p, &v);
        if (k == HAZE_CLI_OPT_END)
            break;
        if (k == HAZE_CLI_OPT_ERROR)
            return 2;
        if (k == OPT_CHANNELS) {
            if (!parse_channels(v, a->names, &a->count)) {
                fprintf(stderr,
                        "haze compare: --channels '%s': expected distinct names separated by "
                        "commas, at most %d\n",
                        v, MAX_COMPARED);
                return 2;
            }
            a->have_list = true;
        } else if (k == OPT_DIFF) {
            a->diff = v;
        } else if (k == OPT_SCALE) {
            if (!haze_cli_parse_double(v, &a->scale) || !(a->scale > 0.0)) {
                fprintf(stderr, "haze compare: --scale '%s': expected a positive number\n", v);
                return 2;
            }
            a->have_scale = true;
        } else if (k == OPT_JSON) {
            a->json = true;
        } else if (k == OPT_HELP) {
            usage(stdout);
            return 0;
        } else if (a->path[0] == NULL) {
            a->path[0] = v;
        } else if (a->path[1] == NULL) {
            a->path[1] = v;
        } else {
            fprintf(stderr, "haze compare: more than two images given ('%s')\n", v);
            return 2;
        }
    }
    if (a->path[1] == NULL) {
        usage(stderr);
        return 2;
    }
    return -1;
}

/* The channels: as listed (each must be in both files), else R,G,B,A where both have them. */
static haze_status pick_channels(compare_args *a, haze_image *const img[2], haze_error *err)
{
    if (a->have_list) {
        for (int i = 0; i < a->count; ++i)
            for (int k = 0; k < 2; ++k)
                if (haze_image_channel(img[k], a->names[i]) == NULL)
                    return haze_fail(err, HAZE_ERR_NOT_FOUND, "%s: no channel '%s'", a->path[k],
                                     a->names[i]);
        return HAZE_OK;
    }
    static const char *const rgba[4] = {"R", "G", "B", "A"};
    for (int j = 0; j < 4; ++j)
        if (haze_image_channel(img[0], rgba[j]) != NULL &&
            haze_image_channel(img[1], rgba[j]) != NULL)
            snprintf(a->names[a->count++], HAZE_IMAGE_NAME_SIZE, "%s", rgba[j]);
    if (a->count == 0)
        return haze_fail(err, HAZE_ERR_NOT_FOUND,
                         "%s: shares none of R, G, B, A with %s (name channels with --channels)",
                         a->path[1], a->path[0]);
    return HAZE_OK;
}

int haze_cmd_compare(int argc, char **argv)
{
    static compare_args a;
    const int usage_code = parse_args(argc, argv, &a);
    if (usage_code >= 0)
        return usage_code;
    const char *const *path = a.path;

    haze_error err = {0};
    haze_image *img[2] = {NULL, NULL};
    int code = 1;
    for (int k = 0; k < 2; ++k)
        if (haze_exr_read(path[k], &img[k], &err) != HAZE_OK)
            goto fail;
    if (img[0]->width != img[1]->width || img[0]->height != img[1]->height) {
        haze_fail(&err, HAZE_ERR_INVALID_ARG, "%s: size %dx%d differs from %dx%d of %s", path[1],
                  img[1]->width, img[1]->height, img[0]->width, img[0]->height, path[0]);
        goto fail;
    }
    if (pick_channels(&a, img, &err) != HAZE_OK)
        goto fail;

    channel_stats stats[MAX_COMPARED];
    memset(stats, 0, sizeof stats);
    const size_t n = (size_t)img[0]->width * (size_t)img[0]->height;
    for (int i = 0; i < a.count; ++i) {
        memcpy(stats[i].name, a.names[i], sizeof stats[i].name);
        accumulate(&stats[i], haze_image_channel(img[0], a.names[i]),
                   haze_image_channel(img[1], a.names[i]), n);
    }
    static const char *const rgb[3] = {"R", "G", "B"};
    static const char *const alpha[1] = {"A"};
    const double rgb_rmse = pooled_rmse(stats, a.count, rgb, 3);
    const double alpha_rmse = pooled_rmse(stats, a.count, alpha, 1);

    if (a.diff != NULL && write_diff(a.diff, img[0], img[1], a.names, a.count, a.have_scale,
                                     a.scale, &err) != HAZE_OK)
        goto fail;
    if (a.json) {
        if (!print_json(path[0], path[1], img[0], stats, a.count, rgb_rmse, alpha_rmse)) {
            haze_fail(&err, HAZE_ERR_OUT_OF_MEMORY, "compare: out of memory printing JSON");
            goto fail;
        }
    } else {
        print_table(path[0], path[1], img[0], stats, a.count, rgb_rmse, alpha_rmse);
    }
    code = 0;
fail:
    if (code != 0)
        fprintf(stderr, "haze: %s\n", err.message);
    haze_image_destroy(img[0]);
    haze_image_destroy(img[1]);
    return code;
}
