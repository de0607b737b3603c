/* haze compare A.exr B.exr [--channels R,G,B,A] [--json] [--diff OUT.png] [--scale S]
 * [--warn T] [--fail T]: how far two images are apart, per part and channel, over the union of
 * their data windows (compare_window.h). Without thresholds a measurement (exit 0 whatever the
 * difference); with them a test whose exit code says which threshold the largest difference
 * passed, ordered as idiff's: 0 ok, 3 warn, 4 fail (idiff's 1 and 2 are our runtime and usage
 * errors). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "args.h"
#include "cli.h"
#include "compare_report.h"
#include "compare_window.h"
#include "haze/exr.h"
#include "haze/image.h"
#include "options.h"

/* Exit codes of a comparison with thresholds (1 and 2 are runtime and usage errors). */
#define EXIT_WARN 3
#define EXIT_FAIL 4

static void usage(FILE *out)
{
    fputs("usage: haze compare A.exr B.exr [--channels R,G,B,A] [--json] [--diff OUT.png] "
          "[--scale S]\n"
          "                    [--warn T] [--fail T]\n"
          "  Per channel: RMSE, max |A-B|, the mean of each image, and the fraction of pixels\n"
          "  whose |A-B| exceeds 1e-3 and 1e-2. NaN and inf samples are counted and left out,\n"
          "  never propagated.\n"
          "  Windows: the display windows must be the same; pixels are compared over the union\n"
          "  of the two data windows, a sample outside its file's data window counting as 0\n"
          "  (transparent black), as oiiotool --diff does. Scanline and tiled files alike.\n"
          "  Parts: single-part files are compared part to part; multi-part files part by part\n"
          "  of the same name, and both must have the same part names (else an error).\n"
          "  --warn T, --fail T  thresholds on the largest |A-B| over every compared channel\n"
          "                   and part (a pixel finite in one file only exceeds any): exit 0\n"
          "                   when within them, 3 above --warn, 4 above --fail (1 is a runtime\n"
          "                   error, 2 a usage error). Without them the exit is 0.\n"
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

typedef struct compare_args {
    const char *path[2];
    const char *diff; /* --diff PNG, or NULL */
    bool json, have_list, have_scale, have_warn, have_fail;
    double scale, warn, fail;                       /* --scale, --warn, --fail */
    char names[MAX_COMPARED][HAZE_IMAGE_NAME_SIZE]; /* --channels */
    int count;
} compare_args;

/* Reads argv into *a. Returns -1 to go on, else the exit code (0 after --help, 2 on a usage
 * error, with its message on stderr). */
static int parse_args(int argc, char **argv, compare_args *a)
{
    memset(a, 0, sizeof *a);
    a->scale = 1.0;
    enum { OPT_CHANNELS, OPT_DIFF, OPT_SCALE, OPT_JSON, OPT_HELP, OPT_WARN, OPT_FAIL };
    static const haze_cli_option table[] = {
        [OPT_CHANNELS] = {"--channels", 0, "a value"},
        [OPT_DIFF] = {"--diff", 0, "a value"},
        [OPT_SCALE] = {"--scale", 0, "a value"},
        [OPT_JSON] = {"--json", 0, NULL},
        [OPT_HELP] = {"--help", 'h', NULL},
        [OPT_WARN] = {"--warn", 0, "a value"},
        [OPT_FAIL] = {"--fail", 0, "a value"},
    };
    haze_cli_options p;
    haze_cli_options_begin(&p, "haze compare", argc, argv, table, 7);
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
        } else if (k == OPT_WARN || k == OPT_FAIL) {
            const bool warn = k == OPT_WARN;
            double t = 0.0;
            if (!haze_cli_parse_double(v, &t) || !(t >= 0.0) || !isfinite(t)) {
                fprintf(stderr, "haze compare: %s '%s': expected a number >= 0\n",
                        warn ? "--warn" : "--fail", v);
                return 2;
            }
            *(warn ? &a->warn : &a->fail) = t;
            *(warn ? &a->have_warn : &a->have_fail) = true;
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
    if (a->have_warn && a->have_fail && a->warn > a->fail) {
        fprintf(stderr, "haze compare: --warn %g is above --fail %g\n", a->warn, a->fail);
        return 2;
    }
    return -1;
}

/* A part's channels into names: as listed (each must be in both files), else R,G,B,A where
 * both have them. where names the part in messages ("" for single-part files). */
static haze_status pick_channels(const compare_args *a, haze_image *const img[2], const char *where,
                                 char names[][HAZE_IMAGE_NAME_SIZE], int *count, haze_error *err)
{
    *count = 0;
    if (a->have_list) {
        for (int i = 0; i < a->count; ++i) {
            for (int k = 0; k < 2; ++k)
                if (haze_image_channel(img[k], a->names[i]) == NULL)
                    return haze_fail(err, HAZE_ERR_NOT_FOUND, "%s: %sno channel '%s'", a->path[k],
                                     where, a->names[i]);
            memcpy(names[(*count)++], a->names[i], HAZE_IMAGE_NAME_SIZE);
        }
        return HAZE_OK;
    }
    static const char *const rgba[4] = {"R", "G", "B", "A"};
    for (int j = 0; j < 4; ++j)
        if (haze_image_channel(img[0], rgba[j]) != NULL &&
            haze_image_channel(img[1], rgba[j]) != NULL)
            snprintf(names[(*count)++], HAZE_IMAGE_NAME_SIZE, "%s", rgba[j]);
    if (*count == 0)
        return haze_fail(err, HAZE_ERR_NOT_FOUND,
                         "%s: %sshares none of R, G, B, A with %s (name channels with --channels)",
                         a->path[1], where, a->path[0]);
    return HAZE_OK;
}

#define MAX_PARTS 64

/* Which part of B goes with each part of A: part to part for two single-part files, else by
 * name, and then both files must hold the same names. */
static haze_status match_parts(const char *const path[2], int *pairs, int pair[][2],
                               char names[][64], haze_error *err)
{
    int count[2];
    haze_exr_part_info info[2][MAX_PARTS];
    for (int k = 0; k < 2; ++k) {
        haze_status s = haze_exr_part_count(path[k], &count[k], err);
        if (s == HAZE_OK && count[k] > MAX_PARTS)
            s = haze_fail(err, HAZE_ERR_UNSUPPORTED, "%s: %d parts (haze compare reads up to %d)",
                          path[k], count[k], MAX_PARTS);
        for (int p = 0; p < count[k] && s == HAZE_OK; ++p)
            s = haze_exr_read_part(path[k], p, NULL, &info[k][p], err);
        if (s != HAZE_OK)
            return s;
    }
    if (count[0] == 1 && count[1] == 1) {
        *pairs = 1;
        pair[0][0] = pair[0][1] = 0;
        names[0][0] = '\0';
        return HAZE_OK;
    }
    if (count[0] != count[1])
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "%s: %d parts, %s has %d: multi-part files are compared part by part of "
                         "the same name",
                         path[1], count[1], path[0], count[0]);
    for (int p = 0; p < count[0]; ++p) {
        int q = 0;
        while (q < count[1] && strcmp(info[0][p].name, info[1][q].name) != 0)
            ++q;
        if (info[0][p].name[0] == '\0' || q == count[1])
            return haze_fail(err, HAZE_ERR_NOT_FOUND,
                             "%s: no part named '%s' (part %d of %s): multi-part files are "
                             "compared part by part of the same name",
                             path[1], info[0][p].name, p, path[0]);
        pair[p][0] = p;
        pair[p][1] = q;
        memcpy(names[p], info[0][p].name, sizeof info[0][p].name);
    }
    *pairs = count[0];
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
    static compare_part parts[MAX_PARTS];
    int pair[MAX_PARTS][2];
    char part_names[MAX_PARTS][64];
    int part_count = 0;
    int code = 1;
    if (match_parts(path, &part_count, pair, part_names, &err) != HAZE_OK)
        goto fail;
    const bool multipart = part_names[0][0] != '\0';
    if (multipart && a.diff != NULL) {
        haze_fail(&err, HAZE_ERR_INVALID_ARG,
                  "%s: --diff draws one image, and these files have %d parts", path[0], part_count);
        goto fail;
    }
    compare_verdict v = {0.0, 0, NULL};
    for (int k = 0; k < part_count; ++k) {
        compare_part *p = &parts[k];
        memset(p, 0, sizeof *p);
        snprintf(p->name, sizeof p->name, "%s", part_names[k]);
        char where[96] = "";
        if (multipart)
            snprintf(where, sizeof where, "part '%.63s': ", p->name);
        if (haze_cli_compare_read_pair(path, pair[k], img, p->window, &err) != HAZE_OK)
            goto fail;
        char names[MAX_COMPARED][HAZE_IMAGE_NAME_SIZE];
        if (pick_channels(&a, img, where, names, &p->count, &err) != HAZE_OK)
            goto fail;
        p->width = img[0]->width;
        p->height = img[0]->height;
        const size_t n = (size_t)p->width * (size_t)p->height;
        for (int i = 0; i < p->count; ++i) {
            channel_stats *s = &p->stats[i];
            memcpy(s->name, names[i], sizeof s->name);
            haze_cli_compare_accumulate(s, haze_image_channel(img[0], names[i]),
                                        haze_image_channel(img[1], names[i]), n);
            if (s->compared > 0 && s->max_abs > v.max_abs)
                v.max_abs = s->max_abs;
            v.nonfinite_mismatch += s->nonfinite_mismatch;
        }
        haze_cli_compare_finish_part(p);
        if (a.diff != NULL && haze_cli_compare_write_diff(a.diff, img[0], img[1], names, p->count,
                                                          a.have_scale, a.scale, &err) != HAZE_OK)
            goto fail;
        haze_image_destroy(img[0]);
        haze_image_destroy(img[1]);
        img[0] = img[1] = NULL;
    }

    /* Thresholds: a sample finite in one file only is further apart than any. */
    const double worst = v.nonfinite_mismatch > 0 ? HUGE_VAL : v.max_abs;
    code = 0;
    if (a.have_warn || a.have_fail) {
        v.verdict = "ok";
        if (a.have_fail && worst > a.fail) {
            v.verdict = "fail";
            code = EXIT_FAIL;
        } else if (a.have_warn && worst > a.warn) {
            v.verdict = "warn";
            code = EXIT_WARN;
        }
    }
    if (a.json) {
        if (!haze_cli_compare_print_json(path[0], path[1], parts, part_count, multipart, &v)) {
            haze_fail(&err, HAZE_ERR_OUT_OF_MEMORY, "compare: out of memory printing JSON");
            code = 1;
            goto fail;
        }
    } else {
        haze_cli_compare_print_table(path[0], path[1], parts, part_count, multipart, &v);
    }
    return code;
fail:
    fprintf(stderr, "haze: %s\n", err.message);
    haze_image_destroy(img[0]);
    haze_image_destroy(img[1]);
    return 1;
}
