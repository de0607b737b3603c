/* haze merge PART.exr... -o OUT.exr: regions of one render (haze render --region, as the farm
 * writes them) into the whole image. The parts must be of the same render (header attributes,
 * channels, storage and display window equal) and tile the display window exactly; the result is
 * written with that header, so it is byte for byte what rendering the whole image writes. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "haze/exr.h"
#include "haze/image.h"
#include "haze/output.h"
#include "haze_bridge.h"
#include "options.h"

static void usage(FILE *out)
{
    fputs("usage: haze merge PART.exr... -o OUT.exr [--compression NAME]\n"
          "  Puts the regions of one render (haze render --region, e.g. a farm's parts) into\n"
          "  the whole image: the same file a render of the whole image writes.\n"
          "  --compression NAME     the whole image's (default: the parts'); parts stored\n"
          "                         losslessly and merged into a lossy one (b44, pxr24) give\n"
          "                         the bytes of the whole render, as the farm does\n",
          out);
}

/* One part: its pixels, where they sit, how they are stored and its header. */
typedef struct part {
    const char *path;
    haze_image *image;
    haze_exr_part_info info;
    haze_exr_header *header;
} part;

static bool same_attr(const haze_attr *a, const haze_attr *b)
{
    if (strcmp(a->name, b->name) != 0 || a->type != b->type)
        return false;
    switch (a->type) {
    case HAZE_ATTR_STRING:
        return strcmp(a->v.s, b->v.s) == 0;
    case HAZE_ATTR_FLOAT:
        return memcmp(&a->v.f, &b->v.f, sizeof a->v.f) == 0;
    case HAZE_ATTR_INT:
        return a->v.i == b->v.i;
    case HAZE_ATTR_V2F:
        return memcmp(a->v.v2, b->v.v2, sizeof a->v.v2) == 0;
    case HAZE_ATTR_M44F:
        return memcmp(a->v.m44, b->v.m44, sizeof a->v.m44) == 0;
    }
    return false;
}

/* Part p is of the same render as part 0: one line naming what differs otherwise. */
static haze_status check_same(const part *p0, const part *p, haze_error *err)
{
    const haze_exr_part_info *a = &p0->info, *b = &p->info;
    if (a->display_x0 != b->display_x0 || a->display_y0 != b->display_y0 ||
        a->display_x1 != b->display_x1 || a->display_y1 != b->display_y1)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: its display window differs from %s's",
                         p->path, p0->path);
    if (a->compression != b->compression || a->tile_width != b->tile_width ||
        a->tile_height != b->tile_height || p0->header->half != p->header->half)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "%s: stored differently from %s (compression, tiles or half)", p->path,
                         p0->path);
    const haze_image *x = p0->image, *y = p->image;
    bool channels = x->channel_count == y->channel_count;
    for (int c = 0; channels && c < x->channel_count; ++c)
        channels = strcmp(x->channel_names[c], y->channel_names[c]) == 0;
    if (!channels)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: its channels differ from %s's", p->path,
                         p0->path);
    const haze_exr_header *h = p0->header, *g = p->header;
    for (int i = 0; i < h->attr_count || i < g->attr_count; ++i)
        if (i >= h->attr_count || i >= g->attr_count || !same_attr(&h->attrs[i], &g->attrs[i]))
            return haze_fail(err, HAZE_ERR_INVALID_ARG,
                             "%s: attribute '%s' differs from %s's: parts of different renders",
                             p->path, i < g->attr_count ? g->attrs[i].name : h->attrs[i].name,
                             p0->path);
    return HAZE_OK;
}

static haze_status read_part(part *p, haze_error *err)
{
    int parts = 0;
    haze_status s = haze_exr_part_count(p->path, &parts, err);
    if (s == HAZE_OK && parts != 1)
        return haze_fail(err, HAZE_ERR_UNSUPPORTED,
                         "%s: %d parts; haze merge takes single-part "
                         "files",
                         p->path, parts);
    if (s == HAZE_OK)
        s = haze_exr_read_part(p->path, 0, NULL, &p->info, err);
    if (s == HAZE_OK && p->info.deep)
        return haze_fail(err, HAZE_ERR_UNSUPPORTED,
                         "%s: a deep image; merge deep parts with oiiotool --deepmerge", p->path);
    if (s == HAZE_OK)
        s = haze_exr_read_part(p->path, 0, &p->image, &p->info, err);
    p->header = s == HAZE_OK ? malloc(sizeof *p->header) : NULL;
    if (s == HAZE_OK && p->header == NULL)
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "%s: out of memory", p->path);
    return s == HAZE_OK ? haze_exr_read_header(p->path, p->header, err) : s;
}

/* Copies each part's pixels into whole, refusing overlaps and holes. */
static haze_status assemble(const part *parts, int n, haze_image *whole, haze_error *err)
{
    const int w = whole->width, h = whole->height;
    const int x0 = parts[0].info.display_x0, y0 = parts[0].info.display_y0;
    unsigned char *owner = calloc((size_t)w * (size_t)h, 1); /* 1 + part index, 0: none yet */
    int *index = calloc((size_t)w * (size_t)h, sizeof *index);
    if (owner == NULL || index == NULL) {
        free(owner);
        free(index);
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "out of memory for a %dx%d image", w, h);
    }
    haze_status s = HAZE_OK;
    for (int k = 0; k < n && s == HAZE_OK; ++k) {
        const haze_exr_part_info *in = &parts[k].info;
        if (in->data_x0 < in->display_x0 || in->data_y0 < in->display_y0 ||
            in->data_x1 > in->display_x1 || in->data_y1 > in->display_y1) {
            s = haze_fail(err, HAZE_ERR_INVALID_ARG,
                          "%s: its data window leaves the display "
                          "window",
                          parts[k].path);
            break;
        }
        const haze_image *img = parts[k].image;
        for (int y = 0; y < img->height && s == HAZE_OK; ++y)
            for (int x = 0; x < img->width; ++x) {
                const size_t at =
                    (size_t)(in->data_y0 - y0 + y) * (size_t)w + (size_t)(in->data_x0 - x0 + x);
                if (owner[at]) {
                    s = haze_fail(err, HAZE_ERR_INVALID_ARG, "%s overlaps %s at pixel (%d, %d)",
                                  parts[k].path, parts[index[at]].path, in->data_x0 + x,
                                  in->data_y0 + y);
                    break;
                }
                owner[at] = 1;
                index[at] = k;
                for (int c = 0; c < img->channel_count; ++c)
                    whole->channels[c][at] = img->channels[c][(size_t)y * (size_t)img->width + x];
            }
    }
    for (size_t at = 0; s == HAZE_OK && at < (size_t)w * (size_t)h; ++at)
        if (!owner[at])
            s = haze_fail(err, HAZE_ERR_INVALID_ARG,
                          "the parts leave pixel (%d, %d) uncovered: a region is missing",
                          x0 + (int)(at % (size_t)w), y0 + (int)(at / (size_t)w));
    free(owner);
    free(index);
    return s;
}

static haze_status write_whole(const part *p0, const haze_image *whole, const char *path,
                               int compression, haze_error *err)
{
    haze_exr_options xo = HAZE_EXR_OPTIONS_DEFAULT;
    xo.half = p0->header->half;
    xo.attrs = p0->header->attrs;
    xo.attr_count = p0->header->attr_count;
    xo.compression = (haze_exr_compression)(compression >= 0 ? compression : p0->info.compression);
    if (xo.compression < 0)
        return haze_fail(err, HAZE_ERR_UNSUPPORTED, "%s: a compression haze cannot write",
                         p0->path);
    haze_status s = haze_exr_check_compression(xo.compression, xo.half != HAZE_EXR_HALF_ALL, err);
    if (s != HAZE_OK)
        return s;
    xo.tile_width = p0->info.tile_width;
    xo.tile_height = p0->info.tile_height;
    const haze_executor ex = haze_tbb_executor(0);
    xo.executor = &ex;
    haze_output out;
    s = haze_output_open(&out, path, err);
    if (s != HAZE_OK)
        return s;
    s = haze_exr_write_output(whole, &out, &xo, err);
    if (s == HAZE_OK)
        s = haze_output_commit(&out, err);
    haze_output_discard(&out);
    return s;
}

/* The output must not be one of the parts (same file, whatever the name). */
static haze_status check_output(const char *output, const part *parts, int n, haze_error *err)
{
    struct stat so;
    if (stat(output, &so) != 0)
        return HAZE_OK;
    for (int k = 0; k < n; ++k) {
        struct stat sp;
        if (stat(parts[k].path, &sp) == 0 && sp.st_dev == so.st_dev && sp.st_ino == so.st_ino)
            return haze_fail(err, HAZE_ERR_INVALID_ARG,
                             "%s: is the part %s; refusing to overwrite it", output, parts[k].path);
    }
    return HAZE_OK;
}

static int merge(const char *output, char **paths, int n, int compression)
{
    part *parts = calloc((size_t)n, sizeof *parts);
    haze_image *whole = NULL;
    haze_error err = {0};
    haze_status s = parts ? HAZE_OK : haze_fail(&err, HAZE_ERR_OUT_OF_MEMORY, "out of memory");
    for (int k = 0; k < n && s == HAZE_OK; ++k)
        parts[k].path = paths[k];
    if (s == HAZE_OK)
        s = check_output(output, parts, n, &err);
    for (int k = 0; k < n && s == HAZE_OK; ++k) {
        s = read_part(&parts[k], &err);
        if (s == HAZE_OK && k > 0)
            s = check_same(&parts[0], &parts[k], &err);
    }
    if (s == HAZE_OK) {
        const haze_exr_part_info *d = &parts[0].info;
        const haze_image *first = parts[0].image;
        const char *names[HAZE_IMAGE_MAX_CHANNELS];
        for (int c = 0; c < first->channel_count; ++c)
            names[c] = first->channel_names[c];
        s = haze_image_create(d->display_x1 - d->display_x0 + 1, d->display_y1 - d->display_y0 + 1,
                              first->channel_count, names, &whole, &err);
    }
    if (s == HAZE_OK)
        s = assemble(parts, n, whole, &err);
    if (s == HAZE_OK)
        s = write_whole(&parts[0], whole, output, compression, &err);
    if (s != HAZE_OK)
        fprintf(stderr, "haze: %s\n", err.message);
    for (int k = 0; parts != NULL && k < n; ++k) {
        haze_image_destroy(parts[k].image);
        free(parts[k].header);
    }
    free(parts);
    haze_image_destroy(whole);
    return s == HAZE_OK ? 0 : 1;
}

int haze_cmd_merge(int argc, char **argv)
{
    static const haze_cli_option flags[] = {{"--output", 'o', "an output path"},
                                            {"--compression", 0, "a compression"},
                                            {"--help", 'h', NULL}};
    haze_cli_options p;
    haze_cli_options_begin(&p, "haze merge", argc, argv, flags, 3);
    const char *output = NULL;
    int compression = -1;
    char **inputs = calloc((size_t)argc + 1, sizeof *inputs);
    int n = 0;
    int code = inputs ? -1 : 1;
    while (code < 0) {
        const char *v = "";
        const int k = haze_cli_options_next(&p, &v);
        if (k == HAZE_CLI_OPT_END)
            break;
        if (k == HAZE_CLI_OPT_ERROR)
            code = 2;
        else if (k == HAZE_CLI_OPT_OPERAND)
            inputs[n++] = (char *)v;
        else if (k == 0)
            output = v;
        else if (k == 1 && (compression = haze_exr_compression_parse(v)) < 0) {
            fprintf(stderr,
                    "haze merge: --compression '%s': expected none, rle, zips, zip, piz, "
                    "pxr24, b44 or b44a\n",
                    v);
            code = 2;
        } else if (k == 2) {
            usage(stdout);
            code = 0;
        }
    }
    if (code < 0 && (n == 0 || output == NULL)) {
        fprintf(stderr, "haze merge: %s (usage: haze merge PART.exr... -o OUT.exr)\n",
                n == 0 ? "no parts given" : "no output given: -o OUT.exr");
        code = 2;
    }
    if (code < 0)
        code = merge(output, inputs, n, compression);
    free(inputs);
    return code;
}
