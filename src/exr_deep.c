/* Writing deep scanline OpenEXR files through OpenEXR's C core: one part, channels A, B, G, R,
 * Z, ZBack and the AOV channels (FLOAT), one scanline per chunk, packed here and written as they
 * are (NONE) or compressed (ZIPS, RLE) by the core's encode pipeline (docs/deep.md says how). */
#define _POSIX_C_SOURCE 200809L
#include "exr_stream.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "haze/aov.h"
#include "haze/exr_deep.h"

/* The channels in the file's (sorted) order, and where each sample keeps them. */
#define DEEP_CHANNELS 6
static const char *const channel_names[DEEP_CHANNELS] = {"A", "B", "G", "R", "Z", "ZBack"};

/* The file's channels, sorted by name as OpenEXR lists them: c < DEEP_CHANNELS a sample's own,
 * DEEP_CHANNELS + k AOV channel k. */
typedef struct channel_order {
    int count;
    int index[DEEP_CHANNELS + 1024];
    const char *name[DEEP_CHANNELS + 1024];
} channel_order;

static int by_name(const void *a, const void *b)
{
    const char *const *x = a, *const *y = b;
    return strcmp(*x, *y);
}

static void order_channels(const haze_deep_image *img, channel_order *o)
{
    const char *names[DEEP_CHANNELS + 1024];
    o->count = DEEP_CHANNELS + img->aov_count;
    for (int c = 0; c < o->count; ++c)
        names[c] = c < DEEP_CHANNELS ? channel_names[c] : img->aov_names[c - DEEP_CHANNELS];
    memcpy(o->name, names, sizeof(names[0]) * (size_t)o->count);
    qsort(o->name, (size_t)o->count, sizeof o->name[0], by_name);
    for (int c = 0; c < o->count; ++c)
        for (int k = 0; k < o->count; ++k)
            if (o->name[c] == names[k])
                o->index[c] = k;
}

static float sample_value(const haze_deep_sample *s, int channel)
{
    float v = 0.0f;
    switch (channel) {
    case 0:
        v = s->rgba[3];
        break;
    case 1:
        v = s->rgba[2];
        break;
    case 2:
        v = s->rgba[1];
        break;
    case 3:
        v = s->rgba[0];
        break;
    case 4:
        v = s->z;
        break;
    default:
        v = s->z_back;
        break;
    }
    return isfinite(v) ? v : 0.0f;
}

/* An AOV channel's value in the null sample: what its flattening gives an empty pixel. */
static float null_aov(const char *name)
{
    switch (haze_aov_deep_rule_of(name)) {
    case HAZE_AOV_DEEP_PRODUCT:
        return 1.0f;
    case HAZE_AOV_DEEP_PIXEL:
        return HAZE_DEEP_NULL_Z;
    default:
        return 0.0f;
    }
}

/* Little-endian bytes of v (OpenEXR's order) at p. */
static void put_u32(uint8_t *p, uint32_t v)
{
    for (int b = 0; b < 4; ++b)
        p[b] = (uint8_t)(v >> (8 * b));
}

static void put_float(uint8_t *p, float f)
{
    uint32_t v;
    memcpy(&v, &f, sizeof v);
    put_u32(p, v);
}

static exr_result_t define_header(exr_context_t ctxt, const haze_deep_image *img,
                                  const channel_order *order, const haze_exr_options *opts,
                                  exr_compression_t compression, const char **what)
{
    int part = 0;
    *what = "cannot define header";
    exr_result_t rv = exr_add_part(ctxt, NULL, EXR_STORAGE_DEEP_SCANLINE, &part);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_initialize_required_attr_simple(ctxt, part, img->width, img->height, compression);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_set_lineorder(ctxt, part, EXR_LINEORDER_INCREASING_Y);
    for (int c = 0; c < order->count && rv == EXR_ERR_SUCCESS; ++c) {
        *what = "cannot add channel";
        const int k = order->index[c];
        rv = exr_add_channel(ctxt, part, order->name[c], EXR_PIXEL_FLOAT,
                             k >= 4 && k < DEEP_CHANNELS ? EXR_PERCEPTUALLY_LINEAR
                                                         : EXR_PERCEPTUALLY_LOGARITHMIC,
                             1, 1);
    }
    if (rv == EXR_ERR_SUCCESS) {
        *what = "cannot set attribute";
        rv = haze_exr_set_attrs(ctxt, part, opts);
    }
    if (rv == EXR_ERR_SUCCESS) {
        *what = "cannot write header";
        rv = exr_write_header(ctxt);
    }
    return rv;
}

/* The line haze packed, handed to the encode pipeline as its packing step. */
typedef struct packed_line {
    const uint8_t *data;
    size_t bytes;
} packed_line;

static exr_result_t copy_packed(exr_encode_pipeline_t *e)
{
    const packed_line *line = e->encoding_user_data;
    memcpy(e->packed_buffer, line->data, line->bytes);
    e->packed_bytes = line->bytes;
    return EXR_ERR_SUCCESS;
}

/* One packed scanline compressed by the core's encode pipeline (3.1.5). Its default packing
 * step sizes the buffer by pixels, not samples, and its compressed path never points
 * packed_sample_count_table at the counts, so the write step would fail: haze hands it a buffer
 * of the line's size, its own packing step (a copy), and the cumulative counts as they are,
 * which OpenEXR's readers take uncompressed when they are not smaller. */
static exr_result_t write_compressed(exr_context_t ctxt, int y, const uint8_t *data, size_t bytes,
                                     int32_t *counts, size_t width)
{
    exr_chunk_info_t ci;
    exr_encode_pipeline_t e;
    exr_result_t rv = exr_write_scanline_chunk_info(ctxt, 0, y, &ci);
    if (rv != EXR_ERR_SUCCESS)
        return rv;
    rv = exr_encoding_initialize(ctxt, 0, &ci, &e);
    if (rv != EXR_ERR_SUCCESS)
        return rv;
    packed_line line = {data, bytes};
    for (int c = 0; c < e.channel_count; ++c) {
        e.channels[c].encode_from_ptr = data; /* not read: copy_packed packs */
        e.channels[c].user_bytes_per_element = 4;
        e.channels[c].user_data_type = EXR_PIXEL_FLOAT;
        e.channels[c].user_pixel_stride = 4;
        e.channels[c].user_line_stride = (int32_t)(4 * width);
    }
    rv = exr_encoding_choose_default_routines(ctxt, 0, &e);
    const size_t cap =
        bytes > 4 * width * (size_t)e.channel_count ? bytes : 4 * width * (size_t)e.channel_count;
    e.packed_buffer = malloc(cap); /* the core frees it (its allocator is malloc's) */
    e.packed_alloc_size = e.packed_buffer != NULL ? cap : 0;
    if (rv == EXR_ERR_SUCCESS && e.packed_buffer == NULL)
        rv = EXR_ERR_OUT_OF_MEMORY;
    e.convert_and_pack_fn = copy_packed;
    e.encoding_user_data = &line;
    e.sample_count_table = counts;
    e.sample_count_alloc_size = 4 * width;
    e.packed_sample_count_table = counts;
    e.packed_sample_count_bytes = 4 * width;
    e.packed_sample_count_alloc_size = 0;
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_encoding_run(ctxt, 0, &e);
    e.sample_count_table = NULL; /* haze's, not the core's to free */
    e.packed_sample_count_table = NULL;
    exr_encoding_destroy(ctxt, &e);
    return rv;
}

/* Each scanline: its cumulative sample counts, then per channel every sample of every pixel. */
static exr_result_t write_lines(exr_context_t ctxt, const haze_deep_image *img,
                                const channel_order *order, bool compress, const char **what)
{
    const size_t w = (size_t)img->width;
    uint8_t *table = malloc(4 * w);
    int32_t *counts_native = malloc(4 * w);
    uint8_t *data = NULL;
    size_t data_cap = 0;
    exr_result_t rv =
        table != NULL && counts_native != NULL ? EXR_ERR_SUCCESS : EXR_ERR_OUT_OF_MEMORY;
    *what = "cannot write samples";
    for (int y = 0; y < img->height && rv == EXR_ERR_SUCCESS; ++y) {
        const uint32_t *counts = img->counts + (size_t)y * w;
        haze_deep_sample *const *pixels = img->pixels + (size_t)y * w;
        /* The core refuses an empty chunk: a line without samples gets one null sample (alpha
         * and color 0, at the far depth) in its first pixel, which no compositing sees. */
        uint64_t total = 0;
        for (size_t x = 0; x < w; ++x)
            total += counts[x];
        const bool null_sample = total == 0;
        total = 0;
        for (size_t x = 0; x < w; ++x) {
            total += x == 0 && null_sample ? 1 : counts[x];
            put_u32(table + 4 * x, (uint32_t)total);
            counts_native[x] = (int32_t)total;
        }
        const size_t bytes = (size_t)total * (size_t)order->count * 4;
        if (total > INT32_MAX / ((uint64_t)order->count * 4)) {
            rv = EXR_ERR_ARGUMENT_OUT_OF_RANGE;
            break;
        }
        if (bytes > data_cap) {
            uint8_t *grown = realloc(data, bytes);
            if (grown == NULL) {
                rv = EXR_ERR_OUT_OF_MEMORY;
                break;
            }
            data = grown;
            data_cap = bytes;
        }
        uint8_t *p = data;
        const haze_deep_sample null = {HAZE_DEEP_NULL_Z, HAZE_DEEP_NULL_Z, {0, 0, 0, 0}};
        for (int o = 0; o < order->count; ++o) {
            const int c = order->index[o];
            if (null_sample) {
                put_float(p, c < DEEP_CHANNELS ? sample_value(&null, c)
                                               : null_aov(img->aov_names[c - DEEP_CHANNELS]));
                p += 4;
            }
            for (size_t x = 0; x < w; ++x) {
                const float *aov = c >= DEEP_CHANNELS ? img->aov[(size_t)y * w + x] : NULL;
                const size_t a = (size_t)(c - DEEP_CHANNELS), stride = (size_t)img->aov_count;
                for (uint32_t k = 0; k < counts[x]; ++k, p += 4) {
                    const float v = c < DEEP_CHANNELS ? sample_value(&pixels[x][k], c)
                                    : aov != NULL     ? aov[k * stride + a]
                                                      : 0.0f;
                    put_float(p, isfinite(v) ? v : 0.0f);
                }
            }
        }
        rv = compress ? write_compressed(ctxt, y, data, bytes, counts_native, w)
                      : exr_write_deep_scanline_chunk(ctxt, 0, y, data, bytes, bytes, table, 4 * w);
    }
    free(data);
    free(counts_native);
    free(table);
    return rv;
}

static haze_status deep_compression(haze_exr_compression c, exr_compression_t *out, haze_error *err)
{
    switch (c) {
    case HAZE_EXR_COMPRESSION_NONE:
        *out = EXR_COMPRESSION_NONE;
        return HAZE_OK;
    case HAZE_EXR_COMPRESSION_RLE:
        *out = EXR_COMPRESSION_RLE;
        return HAZE_OK;
    case HAZE_EXR_COMPRESSION_ZIP: /* the default: uncompressed until the ZIPS path is fixed */
        *out = EXR_COMPRESSION_NONE;
        return HAZE_OK;
    case HAZE_EXR_COMPRESSION_ZIPS:
        *out = EXR_COMPRESSION_ZIPS;
        return HAZE_OK;
    default:
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "deep output takes compression none, rle or zips (zip: zips), not %s",
                         haze_exr_compression_name(c));
    }
}

haze_status haze_exr_deep_check_compression(haze_exr_compression c, haze_error *err)
{
    exr_compression_t v = EXR_COMPRESSION_NONE;
    return deep_compression(c, &v, err);
}

haze_status haze_exr_write_deep_output(const haze_deep_image *img, haze_output *out,
                                       const haze_exr_options *opts, haze_error *err)
{
    static const haze_exr_options defaults = HAZE_EXR_OPTIONS_DEFAULT;
    const char *path = out->path;
    if (img == NULL)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: no deep image to write", path);
    if (opts == NULL)
        opts = &defaults;
    haze_status s = haze_exr_check_attrs(path, opts, err);
    if (s != HAZE_OK)
        return s;
    haze_exr_stream stream = {.path = path, .fd = -1, .out = out};
    atomic_flag_clear(&stream.message_taken);
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = haze_exr_stream_on_error;
    init.user_data = &stream;
    init.write_fn = haze_exr_stream_on_write;
    if (img->aov_count > 1024)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: too many deep AOV channels", path);
    exr_compression_t compression = EXR_COMPRESSION_NONE;
    haze_error why;
    if (deep_compression(opts->compression, &compression, &why) != HAZE_OK)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: %s", path, why.message);
    channel_order order;
    order_channels(img, &order);
    exr_context_t ctxt = NULL;
    const char *what = "cannot start writing";
    exr_result_t rv = exr_start_write(&ctxt, path, EXR_WRITE_FILE_DIRECTLY, &init);
    if (rv == EXR_ERR_SUCCESS)
        rv = define_header(ctxt, img, &order, opts, compression, &what);
    if (rv == EXR_ERR_SUCCESS)
        rv = write_lines(ctxt, img, &order, compression != EXR_COMPRESSION_NONE, &what);
    if (rv == EXR_ERR_SUCCESS) {
        what = "cannot finish file";
        rv = exr_finish(&ctxt);
    } else if (ctxt != NULL) {
        exr_finish(&ctxt);
    }
    return rv == EXR_ERR_SUCCESS ? HAZE_OK : haze_exr_stream_fail(err, &stream, rv, what);
}

haze_status haze_exr_write_deep(const haze_deep_image *img, const char *path,
                                const haze_exr_options *opts, haze_error *err)
{
    haze_output out;
    haze_status s = haze_output_open(&out, path, err);
    if (s == HAZE_OK)
        s = haze_exr_write_deep_output(img, &out, opts, err);
    if (s == HAZE_OK)
        return haze_output_commit(&out, err);
    haze_output_discard(&out);
    return s;
}
