/* Reading deep scanline OpenEXR files (uncompressed, or RLE / ZIPS through the core's decode
 * pipeline) into deep images. */
#define _POSIX_C_SOURCE 200809L
#include "exr_stream.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "haze/exr_deep.h"

/* The channels a sample needs; where each lands in it. */
static const char *const wanted[6] = {"R", "G", "B", "A", "Z", "ZBack"};

static float *sample_slot(haze_deep_sample *s, int w)
{
    return w < 4 ? &s->rgba[w] : (w == 4 ? &s->z : &s->z_back);
}

static uint32_t get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static float half_to_float(uint16_t h)
{
    const int e = (h >> 10) & 0x1f, m = h & 0x3ff;
    const float sign = (h & 0x8000) ? -1.0f : 1.0f;
    if (e == 0)
        return sign * ldexpf((float)m, -24);
    if (e == 31)
        return m ? NAN : sign * INFINITY;
    return sign * ldexpf((float)(m | 0x400), e - 25);
}

static float get_value(const uint8_t *p, exr_pixel_type_t t)
{
    if (t == EXR_PIXEL_HALF)
        return half_to_float((uint16_t)(p[0] | p[1] << 8));
    const uint32_t v = get_u32(p);
    if (t == EXR_PIXEL_UINT)
        return (float)v;
    float f;
    memcpy(&f, &v, sizeof f);
    return f;
}

/* A compressed chunk through the core's decode pipeline, without its unpacking step: the
 * cumulative counts (little-endian, as on disk) into table, the decompressed samples into data
 * (ci->unpacked_size bytes). */
static exr_result_t read_compressed(exr_context_t ctxt, const exr_chunk_info_t *ci, size_t w,
                                    uint8_t *data, uint8_t *table)
{
    exr_decode_pipeline_t d;
    exr_result_t rv = exr_decoding_initialize(ctxt, 0, ci, &d);
    if (rv != EXR_ERR_SUCCESS)
        return rv;
    rv = exr_decoding_choose_default_routines(ctxt, 0, &d);
    d.unpack_and_convert_fn = NULL;
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_decoding_run(ctxt, 0, &d);
    /* An allocation of 0 is a buffer the pipeline borrowed (the chunk's, of its own size). */
    if (rv == EXR_ERR_SUCCESS &&
        (d.unpacked_buffer == NULL || d.sample_count_table == NULL ||
         (d.unpacked_alloc_size > 0 && d.unpacked_alloc_size < ci->unpacked_size) ||
         (d.sample_count_alloc_size > 0 && d.sample_count_alloc_size < 4 * w)))
        rv = EXR_ERR_CORRUPT_CHUNK; /* read_line checks the counts against the data size */
    if (rv == EXR_ERR_SUCCESS) {
        memcpy(data, d.unpacked_buffer, ci->unpacked_size);
        for (size_t x = 0; x < w; ++x) {
            const uint32_t v = (uint32_t)d.sample_count_table[x];
            for (int b = 0; b < 4; ++b)
                table[4 * x + (size_t)b] = (uint8_t)(v >> (8 * b));
        }
    }
    exr_decoding_destroy(ctxt, &d);
    return rv;
}

/* Reads scanline y's chunk into img's row. */
static haze_status read_line(exr_context_t ctxt, const exr_attr_chlist_t *ch, const int slot[],
                             haze_deep_image *img, int y, int y0, const char *path, haze_error *err)
{
    exr_chunk_info_t ci;
    exr_result_t rv = exr_read_scanline_chunk_info(ctxt, 0, y + y0, &ci);
    if (rv != EXR_ERR_SUCCESS)
        return haze_fail(err, HAZE_ERR_PARSE, "%s: scanline %d: %s", path, y,
                         exr_get_error_code_as_string(rv));
    const size_t w = (size_t)img->width;
    const bool raw = ci.sample_count_table_size == 4 * w && ci.packed_size == ci.unpacked_size;
    if (ci.unpacked_size > (uint64_t)INT32_MAX)
        return haze_fail(err, HAZE_ERR_PARSE, "%s: scanline %d: too large", path, y);
    uint8_t *table = malloc(4 * w), *data = malloc(ci.unpacked_size > 0 ? ci.unpacked_size : 1);
    haze_status s = HAZE_OK;
    if (table == NULL || data == NULL)
        s = haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
    else if ((rv = raw ? exr_read_deep_chunk(ctxt, 0, &ci, data, table)
                       : read_compressed(ctxt, &ci, w, data, table)) != EXR_ERR_SUCCESS)
        s = haze_fail(err, HAZE_ERR_PARSE, "%s: scanline %d: %s", path, y,
                      exr_get_error_code_as_string(rv));
    uint64_t total = 0, bytes_per_sample = 0;
    for (int c = 0; s == HAZE_OK && c < ch->num_channels; ++c)
        bytes_per_sample += ch->entries[c].pixel_type == EXR_PIXEL_HALF ? 2 : 4;
    uint32_t prev = 0;
    for (size_t x = 0; s == HAZE_OK && x < w; ++x) {
        const uint32_t cum = get_u32(table + 4 * x);
        if (cum < prev || (uint64_t)cum * bytes_per_sample > ci.unpacked_size) {
            s = haze_fail(err, HAZE_ERR_PARSE, "%s: scanline %d: bad sample counts", path, y);
            break;
        }
        prev = cum;
    }
    total = prev;
    if (s == HAZE_OK && total * bytes_per_sample != ci.unpacked_size)
        s = haze_fail(err, HAZE_ERR_PARSE, "%s: scanline %d: sample data size mismatch", path, y);
    haze_deep_sample *row = s == HAZE_OK ? calloc(total > 0 ? total : 1, sizeof *row) : NULL;
    const size_t stride = (size_t)img->aov_count;
    float *aov = s == HAZE_OK ? calloc(total * stride + 1, sizeof *aov) : NULL;
    if (s == HAZE_OK && (row == NULL || aov == NULL))
        s = haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
    const uint8_t *p = data;
    for (int c = 0; s == HAZE_OK && c < ch->num_channels; ++c) {
        const exr_pixel_type_t t = ch->entries[c].pixel_type;
        const size_t size = t == EXR_PIXEL_HALF ? 2 : 4;
        for (uint64_t k = 0; k < total; ++k, p += size)
            if (slot[c] >= 6)
                aov[k * stride + (size_t)(slot[c] - 6)] = get_value(p, t);
            else if (slot[c] >= 0)
                *sample_slot(&row[k], slot[c]) = get_value(p, t);
    }
    prev = 0;
    for (size_t x = 0; s == HAZE_OK && x < w; ++x) {
        const uint32_t cum = get_u32(table + 4 * x);
        const haze_deep_sample *first = row + prev;
        const bool null = cum - prev == 1 && first->z == HAZE_DEEP_NULL_Z &&
                          first->rgba[3] == 0.0f && first->rgba[0] == 0.0f &&
                          first->rgba[1] == 0.0f && first->rgba[2] == 0.0f;
        if (!haze_deep_image_set(img, (int)x, y, first, null ? 0 : cum - prev) || /* writer's pad */
            !haze_deep_image_set_aovs(img, (int)x, y, aov + (size_t)prev * stride))
            s = haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
        prev = cum;
    }
    free(aov);
    free(row);
    free(data);
    free(table);
    return s;
}

haze_status haze_exr_read_deep(const char *path, haze_deep_image **out, haze_error *err)
{
    *out = NULL;
    exr_context_t ctxt = NULL;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = NULL;
    exr_result_t rv = exr_start_read(&ctxt, path, &init);
    if (rv != EXR_ERR_SUCCESS)
        return haze_fail(err, HAZE_ERR_IO, "%s: cannot read: %s", path,
                         exr_get_error_code_as_string(rv));
    exr_storage_t storage;
    exr_attr_box2i_t dw;
    const exr_attr_chlist_t *ch = NULL;
    haze_status s = HAZE_OK;
    if (exr_get_storage(ctxt, 0, &storage) != EXR_ERR_SUCCESS ||
        exr_get_data_window(ctxt, 0, &dw) != EXR_ERR_SUCCESS ||
        exr_get_channels(ctxt, 0, &ch) != EXR_ERR_SUCCESS || ch == NULL)
        s = haze_fail(err, HAZE_ERR_PARSE, "%s: cannot read header", path);
    else if (storage != EXR_STORAGE_DEEP_SCANLINE)
        s = haze_fail(err, HAZE_ERR_UNSUPPORTED, "%s: not a deep scanline image", path);
    int slot[128];
    int found = 0;
    const char *aov_names[128];
    int aov_count = 0;
    for (int c = 0; s == HAZE_OK && c < ch->num_channels; ++c) {
        if (c >= 128 || ch->entries[c].x_sampling != 1 || ch->entries[c].y_sampling != 1) {
            s = haze_fail(err, HAZE_ERR_UNSUPPORTED, "%s: too many or subsampled channels", path);
            break;
        }
        slot[c] = -1;
        for (int w = 0; w < 6; ++w)
            if (strcmp(ch->entries[c].name.str, wanted[w]) == 0) {
                slot[c] = w;
                found |= 1 << w;
            }
        /* Any other channel is an AOV channel of every sample. */
        if (slot[c] < 0 && ch->entries[c].name.length < HAZE_DEEP_AOV_NAME_SIZE) {
            slot[c] = 6 + aov_count;
            aov_names[aov_count++] = ch->entries[c].name.str;
        }
    }
    if (s == HAZE_OK && found != 0x3f)
        s = haze_fail(err, HAZE_ERR_UNSUPPORTED, "%s: needs channels R, G, B, A, Z and ZBack",
                      path);
    haze_deep_image *img = NULL;
    if (s == HAZE_OK)
        s = haze_deep_image_create(dw.max.x - dw.min.x + 1, dw.max.y - dw.min.y + 1, &img, err);
    if (s == HAZE_OK && aov_count > 0)
        s = haze_deep_image_add_aovs(img, aov_count, aov_names, err);
    for (int y = 0; s == HAZE_OK && y < img->height; ++y)
        s = read_line(ctxt, ch, slot, img, y, dw.min.y, path, err);
    exr_finish(&ctxt);
    if (s != HAZE_OK) {
        haze_deep_image_destroy(img);
        return s;
    }
    *out = img;
    return HAZE_OK;
}
