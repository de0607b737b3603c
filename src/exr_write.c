/* Writing haze images as OpenEXR through its C core: one scanline or tiled part with a data
 * window inside its display window, any compression the core writes, FLOAT or HALF channels,
 * header attributes; chunks compressed in parallel batches. */
#define _POSIX_C_SOURCE 200809L

#include "exr_stream.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The largest finite half; finite floats beyond it are clamped so half mode never writes inf. */
#define HALF_MAX 65504.0f

/* Depth keeps FLOAT unless every channel is half. */
static bool is_depth(const char *name)
{
    const size_t n = strlen(name);
    return strcmp(name, "Z") == 0 || (n >= 2 && strcmp(name + n - 2, ".Z") == 0);
}

static bool is_half(haze_exr_half half, const char *name)
{
    return half == HAZE_EXR_HALF_ALL || (half == HAZE_EXR_HALF_COLOR && !is_depth(name));
}

/* The storage options: a known compression and half mode, tiles of a sane size, a data window
 * inside the display window. */
static haze_status check_layout(const haze_image *img, const char *path,
                                const haze_exr_options *opts, haze_error *err)
{
    exr_compression_t comp;
    if (!haze_exr_compression_value(opts->compression, &comp))
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: unknown compression %d", path,
                         (int)opts->compression);
    if ((int)opts->half < HAZE_EXR_HALF_NONE || (int)opts->half > HAZE_EXR_HALF_ALL)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: unknown half mode %d", path,
                         (int)opts->half);
    bool any_float = false;
    for (int c = 0; c < img->channel_count; ++c)
        any_float = any_float || !is_half(opts->half, img->channel_names[c]);
    haze_error why;
    if (haze_exr_check_compression(opts->compression, any_float, &why) != HAZE_OK)
        return haze_fail(err, why.status, "%s: %s", path, why.message);
    const bool tiled = opts->tile_width != 0 || opts->tile_height != 0;
    if (tiled &&
        (opts->tile_width < 1 || opts->tile_height < 1 || opts->tile_width > HAZE_IMAGE_MAX_SIDE ||
         opts->tile_height > HAZE_IMAGE_MAX_SIDE))
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: tiles of %dx%d (sides are 1..%d)", path,
                         opts->tile_width, opts->tile_height, HAZE_IMAGE_MAX_SIDE);
    const bool own = opts->display_width == 0 && opts->display_height == 0;
    const int dw = own ? img->width : opts->display_width;
    const int dh = own ? img->height : opts->display_height;
    if (dw < 1 || dh < 1 || dw > HAZE_IMAGE_MAX_SIDE || dh > HAZE_IMAGE_MAX_SIDE ||
        opts->data_x < 0 || opts->data_y < 0 || opts->data_x > dw - img->width ||
        opts->data_y > dh - img->height)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "%s: a %dx%d image at (%d,%d) is not inside a %dx%d display window", path,
                         img->width, img->height, opts->data_x, opts->data_y, dw, dh);
    return HAZE_OK;
}

static haze_status check_attrs(const char *path, const haze_exr_options *opts, haze_error *err)
{
    if (opts->attr_count < 0 || (opts->attr_count > 0 && opts->attrs == NULL))
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: %d attributes but no array", path,
                         opts->attr_count);
    for (int n = 0; n < opts->attr_count; ++n) {
        const haze_attr *a = &opts->attrs[n];
        const size_t len = strnlen(a->name, sizeof a->name);
        if (len == 0 || len == sizeof a->name)
            return haze_fail(err, HAZE_ERR_INVALID_ARG,
                             "%s: attribute %d has an empty or unterminated name", path, n);
        int floats = 0;
        const float *f = NULL;
        switch (a->type) {
        case HAZE_ATTR_STRING:
            if (strnlen(a->v.s, sizeof a->v.s) == sizeof a->v.s)
                return haze_fail(err, HAZE_ERR_INVALID_ARG,
                                 "%s: attribute '%s': string is not NUL-terminated", path, a->name);
            break;
        case HAZE_ATTR_INT:
            break;
        case HAZE_ATTR_FLOAT:
            f = &a->v.f;
            floats = 1;
            break;
        case HAZE_ATTR_V2F:
            f = a->v.v2;
            floats = 2;
            break;
        case HAZE_ATTR_M44F:
            f = a->v.m44;
            floats = 16;
            break;
        default:
            return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: attribute '%s': unknown type %d", path,
                             a->name, (int)a->type);
        }
        /* Same rule as for samples: nothing non-finite goes into a file. */
        for (int k = 0; k < floats; ++k)
            if (!isfinite(f[k]))
                return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: attribute '%s' is not finite",
                                 path, a->name);
    }
    return HAZE_OK;
}

static exr_result_t set_attr(exr_context_t ctxt, int part, const haze_attr *a)
{
    switch (a->type) {
    case HAZE_ATTR_STRING:
        return exr_attr_set_string(ctxt, part, a->name, a->v.s);
    case HAZE_ATTR_FLOAT:
        return exr_attr_set_float(ctxt, part, a->name, a->v.f);
    case HAZE_ATTR_INT:
        return exr_attr_set_int(ctxt, part, a->name, a->v.i);
    case HAZE_ATTR_V2F: {
        exr_attr_v2f_t v;
        v.x = a->v.v2[0];
        v.y = a->v.v2[1];
        return exr_attr_set_v2f(ctxt, part, a->name, &v);
    }
    case HAZE_ATTR_M44F: {
        exr_attr_m44f_t m;
        memcpy(m.m, a->v.m44, sizeof m.m);
        return exr_attr_set_m44f(ctxt, part, a->name, &m);
    }
    }
    return EXR_ERR_INVALID_ARGUMENT; /* check_attrs rules this out */
}

/* Copies the w x h block at image pixel (x0, y0) of channel c into dst (packed rows), non-finite
 * samples as 0 and, for half channels, finite samples clamped to the half range. */
static void copy_block(const haze_image *img, int c, int x0, int y0, int w, int h, bool half,
                       float *dst)
{
    for (int y = 0; y < h; ++y) {
        const float *src = img->channels[c] + (size_t)(y0 + y) * (size_t)img->width + (size_t)x0;
        float *row = dst + (size_t)y * (size_t)w;
        for (int x = 0; x < w; ++x) {
            float v = src[x];
            if (!isfinite(v))
                v = 0.0f;
            else if (half)
                v = v > HALF_MAX ? HALF_MAX : (v < -HALF_MAX ? -HALF_MAX : v);
            row[x] = v;
        }
    }
}

static bool is_tiled(const haze_exr_options *opts)
{
    return opts->tile_width > 0 && opts->tile_height > 0;
}

/* Header: one scanline or tiled part, required attributes, channels, caller attributes. */
static exr_result_t define_header(exr_context_t ctxt, const haze_image *img,
                                  const haze_exr_options *opts, const char **what)
{
    int part = 0;
    exr_result_t rv =
        exr_add_part(ctxt, NULL, is_tiled(opts) ? EXR_STORAGE_TILED : EXR_STORAGE_SCANLINE, &part);
    *what = "cannot define header";
    if (rv != EXR_ERR_SUCCESS)
        return rv;
    /* The display window, the image as the data window inside it, pixel aspect 1, the screen
     * window OpenEXR defaults to (the caller's attributes may replace it), INCREASING_Y. */
    const bool own = opts->display_width == 0 && opts->display_height == 0;
    exr_attr_box2i_t display, data;
    memset(&display, 0, sizeof display);
    display.max.x = (own ? img->width : opts->display_width) - 1;
    display.max.y = (own ? img->height : opts->display_height) - 1;
    data.min.x = opts->data_x;
    data.min.y = opts->data_y;
    data.max.x = opts->data_x + img->width - 1;
    data.max.y = opts->data_y + img->height - 1;
    exr_attr_v2f_t center;
    memset(&center, 0, sizeof center);
    exr_compression_t comp = EXR_COMPRESSION_ZIP;
    (void)haze_exr_compression_value(opts->compression, &comp); /* checked by check_layout */
    rv = exr_initialize_required_attr(ctxt, part, &display, &data, 1.0f, &center, 1.0f,
                                      EXR_LINEORDER_INCREASING_Y, comp);
    if (rv == EXR_ERR_SUCCESS && is_tiled(opts))
        rv = exr_set_tile_descriptor(ctxt, part, (uint32_t)opts->tile_width,
                                     (uint32_t)opts->tile_height, EXR_TILE_ONE_LEVEL,
                                     EXR_TILE_ROUND_DOWN);
    for (int c = 0; c < img->channel_count && rv == EXR_ERR_SUCCESS; ++c) {
        const char *name = img->channel_names[c];
        const bool depth = is_depth(name);
        const exr_pixel_type_t type = is_half(opts->half, name) ? EXR_PIXEL_HALF : EXR_PIXEL_FLOAT;
        *what = "cannot add channel";
        /* pLinear is a hint only B44 acts on: it re-encodes such channels for display-range
         * values, which ruins depths (1000 comes back near 90), so under B44 none has it. */
        const bool b44 = comp == EXR_COMPRESSION_B44 || comp == EXR_COMPRESSION_B44A;
        rv = exr_add_channel(ctxt, part, name, type,
                             depth && !b44 ? EXR_PERCEPTUALLY_LINEAR : EXR_PERCEPTUALLY_LOGARITHMIC,
                             1, 1);
    }
    /* Names over 31 characters need the long-name flag; set it only then, so files stay
     * readable by old readers whenever they can. */
    bool long_names = false;
    for (int n = 0; n < opts->attr_count; ++n)
        if (strlen(opts->attrs[n].name) > 31)
            long_names = true;
    if (long_names && rv == EXR_ERR_SUCCESS)
        rv = exr_set_longname_support(ctxt, 1);
    for (int n = 0; n < opts->attr_count && rv == EXR_ERR_SUCCESS; ++n) {
        *what = "cannot set attribute";
        rv = set_attr(ctxt, part, &opts->attrs[n]);
    }
    if (rv == EXR_ERR_SUCCESS) {
        *what = "cannot write header";
        rv = exr_write_header(ctxt);
    }
    return rv;
}

/* One chunk (scanlines or a tile), encoded (packed and compressed) apart from the others. */
typedef struct encoded_chunk {
    exr_chunk_info_t info;
    int tile_x, tile_y; /* tiled: the tile's index */
    int x0, y0;         /* the chunk's top-left pixel in the image */
    void *data;         /* what the file stores for the chunk, malloc'd */
    size_t size;
    exr_result_t rv;
} encoded_chunk;

typedef struct encode_job {
    exr_const_context_t ctxt;
    const haze_image *img;
    haze_exr_half half;
    size_t chunk_pixels; /* the most pixels of one chunk */
    encoded_chunk *chunks;
} encode_job;

/* The pipeline's last stage: keeps the bytes instead of writing them, so chunks encoded on many
 * threads are written afterwards, in file order. */
static exr_result_t keep_chunk(exr_encode_pipeline_t *enc)
{
    encoded_chunk *ch = enc->encoding_user_data;
    ch->size = (size_t)enc->compressed_bytes;
    ch->data = malloc(ch->size > 0 ? ch->size : 1);
    if (ch->data == NULL)
        return EXR_ERR_OUT_OF_MEMORY;
    if (ch->size > 0)
        memcpy(ch->data, enc->compressed_buffer, ch->size);
    return EXR_ERR_SUCCESS;
}

/* Encodes chunks [begin, end) from sanitized copies of their rows; one pipeline per range. */
static void encode_range(void *ctx, int64_t begin, int64_t end)
{
    const encode_job *job = ctx;
    const haze_image *img = job->img;
    const size_t plane = job->chunk_pixels;
    float *scratch = malloc(plane * (size_t)img->channel_count * sizeof(float));
    exr_encode_pipeline_t enc = EXR_ENCODE_PIPELINE_INITIALIZER;
    bool enc_ready = false;
    for (int64_t i = begin; i < end; ++i) {
        encoded_chunk *ch = &job->chunks[i];
        if (scratch == NULL) {
            ch->rv = EXR_ERR_OUT_OF_MEMORY;
            continue;
        }
        exr_result_t rv = enc_ready ? exr_encoding_update(job->ctxt, 0, &ch->info, &enc)
                                    : exr_encoding_initialize(job->ctxt, 0, &ch->info, &enc);
        const bool first = !enc_ready;
        if (rv == EXR_ERR_SUCCESS)
            enc_ready = true;
        /* The pipeline lists channels in header (sorted) order; match them by name. */
        for (int k = 0; k < enc.channel_count && rv == EXR_ERR_SUCCESS; ++k) {
            exr_coding_channel_info_t *cc = &enc.channels[k];
            const int c = haze_exr_channel_index(img, cc->channel_name);
            if (c < 0) {
                rv = EXR_ERR_INCORRECT_CHUNK;
                break;
            }
            float *dst = scratch + plane * (size_t)c;
            if (ch->x0 < 0 || ch->y0 < 0 || ch->x0 + (int64_t)ch->info.width > img->width ||
                ch->y0 + (int64_t)ch->info.height > img->height ||
                (size_t)ch->info.width * (size_t)ch->info.height > plane) {
                rv = EXR_ERR_INCORRECT_CHUNK;
                break;
            }
            copy_block(img, c, ch->x0, ch->y0, ch->info.width, ch->info.height,
                       is_half(job->half, img->channel_names[c]), dst);
            cc->encode_from_ptr = (const uint8_t *)dst;
            cc->user_pixel_stride = (int32_t)sizeof(float);
            cc->user_line_stride = (int32_t)(sizeof(float) * (size_t)ch->info.width);
            cc->user_data_type = EXR_PIXEL_FLOAT;
            cc->user_bytes_per_element = (int16_t)sizeof(float);
        }
        if (rv == EXR_ERR_SUCCESS && first) {
            rv = exr_encoding_choose_default_routines(job->ctxt, 0, &enc);
            enc.yield_until_ready_fn = NULL; /* nothing is written from here */
            enc.write_fn = keep_chunk;
        }
        if (rv == EXR_ERR_SUCCESS) {
            enc.encoding_user_data = ch;
            rv = exr_encoding_run(job->ctxt, 0, &enc);
        }
        ch->rv = rv;
    }
    if (enc_ready)
        exr_encoding_destroy(job->ctxt, &enc);
    free(scratch);
}

/* Raw bytes of the chunks encoded in one batch, unless the options say otherwise. */
#define BATCH_BYTES ((size_t)64 << 20)

/* Chunk i's info and its place in the image: scanline blocks of `lines` rows from the data
 * window's top, or tiles row by row (INCREASING_Y order). */
static exr_result_t chunk_info(exr_context_t ctxt, const haze_exr_options *opts, int64_t i,
                               int32_t lines, int tiles_x, encoded_chunk *ch)
{
    memset(ch, 0, sizeof *ch);
    if (!is_tiled(opts)) {
        ch->y0 = (int)(i * lines);
        return exr_write_scanline_chunk_info(ctxt, 0, opts->data_y + ch->y0, &ch->info);
    }
    ch->tile_x = (int)(i % tiles_x);
    ch->tile_y = (int)(i / tiles_x);
    ch->x0 = ch->tile_x * opts->tile_width;
    ch->y0 = ch->tile_y * opts->tile_height;
    return exr_write_tile_chunk_info(ctxt, 0, ch->tile_x, ch->tile_y, 0, 0, &ch->info);
}

/* Encodes the chunks in batches, in parallel through ex (compression is most of a write), and
 * writes each batch in file order. */
static exr_result_t write_chunks(exr_context_t ctxt, const haze_image *img,
                                 const haze_exr_options *opts, const char **what)
{
    int32_t lines = 0;
    *what = "cannot write pixels";
    exr_result_t rv = EXR_ERR_SUCCESS;
    int64_t total = 0;
    int tiles_x = 0;
    size_t chunk_pixels = 0;
    if (is_tiled(opts)) {
        tiles_x = (img->width + opts->tile_width - 1) / opts->tile_width;
        const int tiles_y = (img->height + opts->tile_height - 1) / opts->tile_height;
        total = (int64_t)tiles_x * tiles_y;
        chunk_pixels = (size_t)opts->tile_width * (size_t)opts->tile_height;
    } else {
        rv = exr_get_scanlines_per_chunk(ctxt, 0, &lines);
        if (rv != EXR_ERR_SUCCESS)
            return rv;
        if (lines < 1)
            return EXR_ERR_INVALID_ARGUMENT;
        total = ((int64_t)img->height + lines - 1) / lines;
        chunk_pixels = (size_t)lines * (size_t)img->width;
    }
    const size_t chunk_bytes = chunk_pixels * (size_t)img->channel_count * sizeof(float);
    const size_t batch_bytes = opts->batch_bytes;
    int64_t batch = (int64_t)((batch_bytes > 0 ? batch_bytes : BATCH_BYTES) /
                              (chunk_bytes > 0 ? chunk_bytes : 1));
    if (batch < 1)
        batch = 1;
    if (batch > total)
        batch = total;
    encoded_chunk *chunks = calloc((size_t)batch, sizeof *chunks);
    if (chunks == NULL)
        return EXR_ERR_OUT_OF_MEMORY;
    encode_job job = {ctxt, img, opts->half, chunk_pixels, chunks};
    for (int64_t first = 0; first < total && rv == EXR_ERR_SUCCESS; first += batch) {
        const int64_t n = total - first < batch ? total - first : batch;
        for (int64_t i = 0; i < n && rv == EXR_ERR_SUCCESS; ++i)
            rv = chunk_info(ctxt, opts, first + i, lines, tiles_x, &chunks[i]);
        if (rv != EXR_ERR_SUCCESS)
            break;
        haze_executor_run(opts->executor, n, 1, encode_range, &job);
        for (int64_t i = 0; i < n; ++i) {
            const encoded_chunk *ch = &chunks[i];
            if (rv == EXR_ERR_SUCCESS)
                rv = ch->rv;
            if (rv == EXR_ERR_SUCCESS)
                rv = is_tiled(opts)
                         ? exr_write_tile_chunk(ctxt, 0, ch->tile_x, ch->tile_y, 0, 0, ch->data,
                                                ch->size)
                         : exr_write_scanline_chunk(ctxt, 0, ch->info.start_y, ch->data, ch->size);
            free(chunks[i].data);
            chunks[i].data = NULL;
        }
    }
    free(chunks);
    return rv;
}

/* Checks the image and options before any file is touched; opts NULL becomes the defaults. */
static haze_status exr_inputs(const haze_image *img, const char *path,
                              const haze_exr_options **opts, haze_error *err)
{
    static const haze_exr_options defaults = HAZE_EXR_OPTIONS_DEFAULT;
    if (img == NULL || img->channel_count <= 0)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: no image or no channels to write", path);
    if (*opts == NULL)
        *opts = &defaults;
    const haze_status s = check_layout(img, path, *opts, err);
    return s == HAZE_OK ? check_attrs(path, *opts, err) : s;
}

haze_status haze_exr_write_output(const haze_image *img, haze_output *out,
                                  const haze_exr_options *opts, haze_error *err)
{
    const char *path = out->path;
    haze_status s = exr_inputs(img, path, &opts, err);
    if (s != HAZE_OK)
        return s;
    haze_exr_stream stream = {.path = path, .fd = -1, .out = out};
    atomic_flag_clear(&stream.message_taken);
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = haze_exr_stream_on_error;
    init.user_data = &stream;
    init.write_fn = haze_exr_stream_on_write;
    exr_context_t ctxt = NULL;
    const char *what = "cannot start writing";
    /* With our write_fn the mode is ignored: haze_output does the temporary and the rename. */
    exr_result_t rv = exr_start_write(&ctxt, path, EXR_WRITE_FILE_DIRECTLY, &init);
    if (rv == EXR_ERR_SUCCESS)
        rv = define_header(ctxt, img, opts, &what);
    if (rv == EXR_ERR_SUCCESS)
        rv = write_chunks(ctxt, img, opts, &what);
    if (rv == EXR_ERR_SUCCESS) {
        /* finish writes the chunk offset table; its failure means a broken file. */
        what = "cannot finish file";
        rv = exr_finish(&ctxt);
    } else if (ctxt != NULL) {
        exr_finish(&ctxt);
    }
    return rv == EXR_ERR_SUCCESS ? HAZE_OK : haze_exr_stream_fail(err, &stream, rv, what);
}

haze_status haze_exr_write(const haze_image *img, const char *path, const haze_exr_options *opts,
                           haze_error *err)
{
    if (path == NULL)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "exr: path is NULL");
    haze_status s = exr_inputs(img, path, &opts, err);
    if (s != HAZE_OK)
        return s;
    haze_output out;
    s = haze_output_open(&out, path, err);
    if (s == HAZE_OK)
        s = haze_exr_write_output(img, &out, opts, err);
    if (s == HAZE_OK)
        return haze_output_commit(&out, err);
    haze_output_discard(&out);
    return s;
}

/* ---- Shared with the deep writer (exr_deep.c) ------------------------------------------------ */

haze_status haze_exr_check_attrs(const char *path, const haze_exr_options *opts, haze_error *err)
{
    return check_attrs(path, opts, err);
}

exr_result_t haze_exr_set_attrs(exr_context_t ctxt, int part, const haze_exr_options *opts)
{
    exr_result_t rv = EXR_ERR_SUCCESS;
    for (int n = 0; n < opts->attr_count && rv == EXR_ERR_SUCCESS; ++n)
        if (strlen(opts->attrs[n].name) > 31)
            rv = exr_set_longname_support(ctxt, 1);
    for (int n = 0; n < opts->attr_count && rv == EXR_ERR_SUCCESS; ++n)
        rv = set_attr(ctxt, part, &opts->attrs[n]);
    return rv;
}
