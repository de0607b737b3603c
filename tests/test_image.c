/* Images and their files: creation rules, EXR round trips (float exact, half within rounding),
 * attributes, row order, non-finite samples, failure messages and cleanup, hand-built EXR files
 * read independently of the writer, and the sRGB PNG preview read back with libpng.
 *
 * Each test works in its own fresh directory under /tmp, removed afterwards. */
#define _POSIX_C_SOURCE 200809L
#include "support/scratch.h"
#include "support/unit.h"

#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <png.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "haze/exr.h"
#include "haze/image.h"

/* ---- Scratch directories ------------------------------------------------------------------ */

static unsigned char *read_file_bytes(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    assert_int_equal(fseek(f, 0, SEEK_END), 0);
    const long n = ftell(f);
    assert_true(n >= 0);
    rewind(f);
    unsigned char *buf = malloc((size_t)n + 1);
    assert_non_null(buf);
    assert_int_equal(fread(buf, 1, (size_t)n, f), (size_t)n);
    fclose(f);
    *size = (size_t)n;
    return buf;
}

static void write_file_bytes(const char *path, const void *data, size_t size)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(data, 1, size, f), size);
    assert_int_equal(fclose(f), 0);
}

static uint32_t float_bits(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

static haze_image *make_image(int w, int h, int count, const char *const *names)
{
    haze_image *img = NULL;
    haze_error err = {0};
    if (haze_image_create(w, h, count, names, &img, &err) != HAZE_OK)
        fail_msg("haze_image_create: %s", err.message);
    return img;
}

/* Distinct, awkward values per channel and pixel: signs, tiny, huge, fractions. */
static float awkward(int c, int x, int y)
{
    const int n = (c * 7919 + x * 104729 + y * 1299709) % 1000;
    float v = (float)n / 37.0f - 13.0f;
    if (n % 11 == 0)
        v *= 1e-30f; /* near the bottom of float's range */
    if (n % 13 == 0)
        v *= 1e20f;
    return v;
}

/* ---- Images -------------------------------------------------------------------------------- */

static void create_validates_sizes_and_names(void **state)
{
    (void)state;
    haze_image *img = (haze_image *)1;
    haze_error err = {0};
    const char *rgb[] = {"R", "G", "B"};
    struct {
        int w, h, n;
        const char *const *names;
        const char *message;
    } bad[] = {
        {0, 4, 3, rgb, "size 0x4 is outside 1..65536"},
        {4, -1, 3, rgb, "size 4x-1 is outside"},
        {65537, 1, 3, rgb, "size 65537x1 is outside"},
        {4, 4, 0, rgb, "0 channels is outside 1..96"},
        {4, 4, 97, rgb, "97 channels is outside 1..96"}, /* R G B A Z and every AOV */
        {4, 4, 3, NULL, "channel names are NULL"},
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; ++k) {
        assert_int_equal(haze_image_create(bad[k].w, bad[k].h, bad[k].n, bad[k].names, &img, &err),
                         HAZE_ERR_INVALID_ARG);
        assert_null(img);
        assert_non_null(strstr(err.message, bad[k].message));
    }
    const char *empty[] = {"R", ""};
    assert_int_equal(haze_image_create(2, 2, 2, empty, &img, &err), HAZE_ERR_INVALID_ARG);
    assert_string_equal(err.message, "image: channel 1 has an empty name");
    const char *null_name[] = {NULL};
    assert_int_equal(haze_image_create(2, 2, 1, null_name, &img, &err), HAZE_ERR_INVALID_ARG);
    const char *dup[] = {"R", "G", "R"};
    assert_int_equal(haze_image_create(2, 2, 3, dup, &img, &err), HAZE_ERR_INVALID_ARG);
    assert_string_equal(err.message, "image: channel name 'R' appears twice");
    /* 31 characters fit with the terminator, 32 do not. */
    const char *fits[] = {"abcdefghijklmnopqrstuvwxyz01234"};
    const char *too_long[] = {"abcdefghijklmnopqrstuvwxyz012345"};
    assert_int_equal(haze_image_create(2, 2, 1, too_long, &img, &err), HAZE_ERR_INVALID_ARG);
    assert_non_null(strstr(err.message, "is longer than 31 characters"));
    assert_int_equal(haze_image_create(2, 2, 1, fits, &img, &err), HAZE_OK);
    assert_string_equal(img->channel_names[0], fits[0]);
    haze_image_destroy(img);
    /* A NULL err is allowed. */
    assert_int_equal(haze_image_create(0, 0, 1, rgb, &img, NULL), HAZE_ERR_INVALID_ARG);
}

static void create_zero_fills_and_finds_channels(void **state)
{
    (void)state;
    const char *names[] = {"R", "G", "B", "A", "Z", "emission.R"};
    haze_image *img = make_image(65536, 1, 6, names); /* the largest side is allowed */
    haze_image_destroy(img);
    img = make_image(5, 3, 6, names);
    assert_int_equal(img->width, 5);
    assert_int_equal(img->height, 3);
    assert_int_equal(img->channel_count, 6);
    for (int c = 0; c < 6; ++c) {
        assert_string_equal(img->channel_names[c], names[c]);
        assert_ptr_equal(haze_image_channel(img, names[c]), img->channels[c]);
        for (int n = 0; n < 15; ++n)
            assert_true(float_bits(img->channels[c][n]) == 0); /* +0.0, not merely equal */
    }
    assert_null(haze_image_channel(img, "emission"));
    assert_null(haze_image_channel(img, "r"));
    assert_null(haze_image_channel(img, NULL));
    assert_null(haze_image_channel(NULL, "R"));
    haze_image_destroy(img);
    haze_image_destroy(NULL);
}

static void sanitize_counts_and_zeroes_non_finite(void **state)
{
    (void)state;
    const char *names[] = {"R", "G"};
    haze_image *img = make_image(2, 2, 2, names);
    img->channels[0][0] = NAN;
    img->channels[0][1] = INFINITY;
    img->channels[1][2] = -INFINITY;
    img->channels[1][3] = 3.5f;
    img->channels[0][3] = -0.0f;
    assert_int_equal(haze_image_sanitize(img), 3);
    assert_float_equal(img->channels[0][0], 0.0f, 0.0f);
    assert_float_equal(img->channels[0][1], 0.0f, 0.0f);
    assert_float_equal(img->channels[1][2], 0.0f, 0.0f);
    assert_float_equal(img->channels[1][3], 3.5f, 0.0f);
    assert_int_equal(haze_image_sanitize(img), 0);
    assert_int_equal(haze_image_sanitize(NULL), 0);
    haze_image_destroy(img);
}

/* ---- A minimal reader of the header haze writes, independent of OpenEXR ------------------ */

/* Pointer to the value of header attribute name with type type, and its size; NULL if absent.
 * Walks the single-part header: name\0 type\0 int32 size, value. */
static const unsigned char *raw_attr(const unsigned char *file, size_t size, const char *name,
                                     const char *type, int32_t *value_size)
{
    size_t p = 8; /* magic and version */
    while (p < size && file[p] != 0) {
        const char *an = (const char *)file + p;
        p += strlen(an) + 1;
        const char *at_ = (const char *)file + p;
        p += strlen(at_) + 1;
        int32_t n;
        memcpy(&n, file + p, 4); /* the test host is little-endian like the file */
        p += 4;
        if (strcmp(an, name) == 0 && strcmp(at_, type) == 0) {
            *value_size = n;
            return file + p;
        }
        p += (size_t)n;
    }
    return NULL;
}

/* Offset of the chunk offset table: just past the header's terminating NUL. */
static size_t raw_header_end(const unsigned char *file, size_t size)
{
    size_t p = 8;
    while (p < size && file[p] != 0) {
        p += strlen((const char *)file + p) + 1; /* name */
        p += strlen((const char *)file + p) + 1; /* type */
        int32_t n;
        memcpy(&n, file + p, 4);
        p += 4 + (size_t)n;
    }
    assert_true(p < size);
    return p + 1;
}

/* Pixel type (0 UINT, 1 HALF, 2 FLOAT) of channel name in the raw chlist, or -1. */
static int raw_channel_type(const unsigned char *file, size_t size, const char *name)
{
    int32_t n = 0;
    const unsigned char *p = raw_attr(file, size, "channels", "chlist", &n);
    assert_non_null(p);
    const unsigned char *end = p + n;
    while (p < end && *p != 0) {
        const char *cn = (const char *)p;
        p += strlen(cn) + 1;
        int32_t type;
        memcpy(&type, p, 4);
        p += 16;
        if (strcmp(cn, name) == 0)
            return type;
    }
    return -1;
}

/* ---- EXR round trips ---------------------------------------------------------------------- */

static void exr_float_round_trip_is_exact(void **state)
{
    scratch *s = *state;
    /* 37x40 spans three ZIP chunks of 16 lines, the last one partial. */
    const int w = 37, h = 40;
    const char *names[] = {"R", "G", "B", "A", "Z", "emission.R"};
    haze_image *img = make_image(w, h, 6, names);
    for (int c = 0; c < 6; ++c)
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                img->channels[c][y * w + x] = awkward(c, x, y);
    img->channels[1][5] = 1.4e-45f; /* the smallest denormal */
    img->channels[1][6] = -0.0f;
    img->channels[1][7] = 3.4028235e38f; /* FLT_MAX */

    haze_error err = {0};
    const char *path = scratch_at(s, "float.exr");
    assert_int_equal(haze_exr_write(img, path, NULL, &err), HAZE_OK);
    haze_image *back = NULL;
    assert_int_equal(haze_exr_read(path, &back, &err), HAZE_OK);
    assert_int_equal(back->width, w);
    assert_int_equal(back->height, h);
    assert_int_equal(back->channel_count, 6);
    /* The header lists channels sorted by name (byte order), and reading keeps that order. */
    const char *sorted[] = {"A", "B", "G", "R", "Z", "emission.R"};
    for (int c = 0; c < 6; ++c)
        assert_string_equal(back->channel_names[c], sorted[c]);
    for (int c = 0; c < 6; ++c) {
        const float *a = img->channels[c], *b = haze_image_channel(back, names[c]);
        assert_non_null(b);
        for (int n = 0; n < w * h; ++n)
            if (float_bits(a[n]) != float_bits(b[n]))
                fail_msg("%s[%d]: wrote %a, read %a", names[c], n, (double)a[n], (double)b[n]);
    }

    /* The header itself, read byte by byte: ZIP (3), INCREASING_Y (0), both windows
     * (0,0)-(w-1,h-1), every channel FLOAT (2). */
    size_t size;
    unsigned char *file = read_file_bytes(path, &size);
    int32_t n = 0;
    const unsigned char *v = raw_attr(file, size, "compression", "compression", &n);
    assert_non_null(v);
    assert_int_equal(n, 1);
    assert_int_equal(v[0], 3);
    v = raw_attr(file, size, "lineOrder", "lineOrder", &n);
    assert_non_null(v);
    assert_int_equal(v[0], 0);
    const char *windows[] = {"dataWindow", "displayWindow"};
    for (int k = 0; k < 2; ++k) {
        v = raw_attr(file, size, windows[k], "box2i", &n);
        assert_non_null(v);
        assert_int_equal(n, 16);
        int32_t box[4];
        memcpy(box, v, sizeof box);
        assert_int_equal(box[0], 0);
        assert_int_equal(box[1], 0);
        assert_int_equal(box[2], w - 1);
        assert_int_equal(box[3], h - 1);
    }
    for (int c = 0; c < 6; ++c)
        assert_int_equal(raw_channel_type(file, size, names[c]), 2);
    free(file);
    haze_image_destroy(back);
    haze_image_destroy(img);
    assert_int_equal(scratch_entries_without_temporaries(s->dir), 1);
}

/* An executor that runs every index of a batch on its own thread, started last index first, so
 * chunks are encoded concurrently and out of order. */
typedef struct index_task {
    haze_range_fn fn;
    void *ctx;
    int64_t i;
} index_task;

static void *run_index(void *p)
{
    const index_task *t = p;
    t->fn(t->ctx, t->i, t->i + 1);
    return NULL;
}

static void thread_per_index(void *self, int64_t count, int64_t grain, haze_range_fn fn, void *ctx)
{
    int *batches = self;
    (void)grain;
    ++*batches;
    index_task *tasks = calloc((size_t)count, sizeof *tasks);
    pthread_t *threads = calloc((size_t)count, sizeof *threads);
    assert_non_null(tasks);
    assert_non_null(threads);
    for (int64_t i = count - 1; i >= 0; --i) {
        tasks[i] = (index_task){fn, ctx, i};
        assert_int_equal(pthread_create(&threads[i], NULL, run_index, &tasks[i]), 0);
    }
    for (int64_t i = 0; i < count; ++i)
        assert_int_equal(pthread_join(threads[i], NULL), 0);
    free(threads);
    free(tasks);
}

/* Chunks compressed on many threads, in any order and in batches of any size, give the file the
 * serial writer gives, byte for byte (float and half). */
static void exr_parallel_encoding_writes_the_same_bytes(void **state)
{
    scratch *s = *state;
    const int w = 53, h = 200; /* 13 ZIP chunks of 16 lines, the last one partial */
    const char *names[] = {"R", "G", "B", "A", "Z"};
    haze_image *img = make_image(w, h, 5, names);
    for (int c = 0; c < 5; ++c)
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                img->channels[c][y * w + x] = (x + y) % 7 == 0 ? 0.0f : awkward(c, x, y);
    for (int half = 0; half < 2; ++half) {
        haze_error err = {0};
        haze_exr_options serial = HAZE_EXR_OPTIONS_DEFAULT;
        serial.half = half;
        char serial_path[256];
        snprintf(serial_path, sizeof serial_path, "%s", scratch_at(s, "serial.exr"));
        assert_int_equal(haze_exr_write(img, serial_path, &serial, &err), HAZE_OK);
        size_t serial_size;
        unsigned char *want = read_file_bytes(serial_path, &serial_size);
        /* One batch for the whole image, then batches of 1 and of 4 chunks. */
        const size_t chunk_bytes = 16u * (size_t)w * 5u * sizeof(float);
        const size_t budgets[] = {0, 1, 4 * chunk_bytes};
        const int batches_expected[] = {1, 13, 4};
        for (int b = 0; b < 3; ++b) {
            int batches = 0;
            const haze_executor ex = {thread_per_index, &batches};
            haze_exr_options opts = serial;
            opts.executor = &ex;
            opts.batch_bytes = budgets[b];
            const char *path = scratch_at(s, "parallel.exr");
            assert_int_equal(haze_exr_write(img, path, &opts, &err), HAZE_OK);
            assert_int_equal(batches, batches_expected[b]);
            size_t size;
            unsigned char *got = read_file_bytes(path, &size);
            assert_int_equal(size, serial_size);
            assert_memory_equal(got, want, size);
            free(got);
        }
        free(want);
    }
    haze_image_destroy(img);
    assert_int_equal(scratch_entries_without_temporaries(s->dir), 2);
}

/* Scanline and tiled parts of several sizes under every compression the writer offers: the chunks
 * encoded on a thread each (and in batches of one) give the serial writer's file byte for byte.
 * PXR24 and the B44s write half channels. */
static void exr_parallel_encoding_any_layout_same_bytes(void **state)
{
    scratch *s = *state;
    const char *names[] = {"R", "G", "B", "A", "Z"};
    const int sizes[][2] = {{1, 1}, {37, 29}, {300, 70}};
    const int tiles[][2] = {{0, 0}, {16, 16}, {64, 7}};
    /* All the 3.1 core writes (DWAA and DWAB it cannot). */
    const haze_exr_compression comps[] = {HAZE_EXR_COMPRESSION_NONE, HAZE_EXR_COMPRESSION_RLE,
                                          HAZE_EXR_COMPRESSION_ZIPS, HAZE_EXR_COMPRESSION_ZIP,
                                          HAZE_EXR_COMPRESSION_PIZ,  HAZE_EXR_COMPRESSION_PXR24,
                                          HAZE_EXR_COMPRESSION_B44,  HAZE_EXR_COMPRESSION_B44A};
    int files = 0;
    for (int z = 0; z < 3; ++z) {
        const int w = sizes[z][0], h = sizes[z][1];
        haze_image *img = make_image(w, h, 5, names);
        for (int c = 0; c < 5; ++c)
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x)
                    img->channels[c][y * w + x] = (x * 3 + y) % 5 == 0 ? 0.0f : awkward(c, x, y);
        for (size_t k = 0; k < sizeof comps / sizeof comps[0]; ++k)
            for (int t = 0; t < 3; ++t) {
                haze_error err = {0};
                haze_exr_options serial = HAZE_EXR_OPTIONS_DEFAULT;
                serial.compression = comps[k];
                serial.half =
                    comps[k] >= HAZE_EXR_COMPRESSION_PXR24 ? HAZE_EXR_HALF_ALL : HAZE_EXR_HALF_NONE;
                serial.tile_width = tiles[t][0];
                serial.tile_height = tiles[t][1];
                char serial_path[256];
                snprintf(serial_path, sizeof serial_path, "%s", scratch_at(s, "serial.exr"));
                if (haze_exr_write(img, serial_path, &serial, &err) != HAZE_OK)
                    fail_msg("%dx%d compression %d tiles %dx%d: %s", w, h, (int)comps[k],
                             tiles[t][0], tiles[t][1], err.message);
                size_t serial_size;
                unsigned char *want = read_file_bytes(serial_path, &serial_size);
                for (int b = 0; b < 2; ++b) {
                    int batches = 0;
                    const haze_executor ex = {thread_per_index, &batches};
                    haze_exr_options opts = serial;
                    opts.executor = &ex;
                    opts.batch_bytes = b == 0 ? 0 : 1;
                    const char *path = scratch_at(s, "parallel.exr");
                    assert_int_equal(haze_exr_write(img, path, &opts, &err), HAZE_OK);
                    assert_true(batches >= 1);
                    size_t size;
                    unsigned char *got = read_file_bytes(path, &size);
                    if (size != serial_size || memcmp(got, want, size) != 0)
                        fail_msg("%dx%d compression %d tiles %dx%d batch %d: %zu bytes, serial %zu",
                                 w, h, (int)comps[k], tiles[t][0], tiles[t][1], b, size,
                                 serial_size);
                    free(got);
                    files++;
                }
                free(want);
            }
        haze_image_destroy(img);
    }
    assert_int_equal(files, 3 * 8 * 3 * 2);
    assert_int_equal(scratch_entries_without_temporaries(s->dir), 2);
}

static void exr_half_round_trip_keeps_depth_float(void **state)
{
    scratch *s = *state;
    const int w = 19, h = 21;
    const char *names[] = {"R", "G", "B", "A", "Z", "beauty.Z", "N"};
    haze_image *img = make_image(w, h, 7, names);
    for (int c = 0; c < 7; ++c)
        for (int n = 0; n < w * h; ++n) {
            /* Normal half range, both signs: 2^-14 < |v| < 65504. */
            const float mag = 0.001f + (float)((n * 31 + c * 17) % 997) * 0.37f;
            img->channels[c][n] = (n + c) % 3 == 0 ? -mag : mag;
        }
    img->channels[4][0] = 1234.5678f; /* not a half value: survives only as FLOAT */
    img->channels[6][0] = 1e6f;       /* beyond half: clamped, never inf */
    img->channels[6][1] = -70000.0f;
    haze_exr_options opts = HAZE_EXR_OPTIONS_DEFAULT;
    opts.half = true;
    haze_error err = {0};
    const char *path = scratch_at(s, "half.exr");
    assert_int_equal(haze_exr_write(img, path, &opts, &err), HAZE_OK);
    haze_image *back = NULL;
    assert_int_equal(haze_exr_read(path, &back, &err), HAZE_OK);
    for (int c = 0; c < 7; ++c) {
        const float *a = img->channels[c], *b = haze_image_channel(back, names[c]);
        assert_non_null(b);
        const bool depth = c == 4 || c == 5;
        for (int n = 0; n < w * h; ++n) {
            if (c == 6 && n < 2)
                continue;
            if (depth) {
                assert_true(float_bits(a[n]) == float_bits(b[n]));
            } else {
                /* Round to nearest with 11 significant bits: relative error at most 2^-11. */
                const float rel = fabsf(b[n] - a[n]) / fabsf(a[n]);
                if (!(rel <= 0x1p-11f))
                    fail_msg("%s[%d]: %g read back as %g", names[c], n, (double)a[n], (double)b[n]);
            }
        }
    }
    assert_float_equal(haze_image_channel(back, "N")[0], 65504.0f, 0.0f);
    assert_float_equal(haze_image_channel(back, "N")[1], -65504.0f, 0.0f);
    /* 1/3 is not a half value, so its error shows the channel really is HALF. */
    size_t size;
    unsigned char *file = read_file_bytes(path, &size);
    assert_int_equal(raw_channel_type(file, size, "R"), 1);
    assert_int_equal(raw_channel_type(file, size, "N"), 1);
    assert_int_equal(raw_channel_type(file, size, "Z"), 2);
    assert_int_equal(raw_channel_type(file, size, "beauty.Z"), 2);
    free(file);
    haze_image_destroy(back);
    haze_image_destroy(img);
}

static void exr_row_zero_is_the_top(void **state)
{
    scratch *s = *state;
    /* A vertical gradient, value = y, and a horizontal one, value = x. */
    const int w = 4, h = 33;
    const char *names[] = {"Y", "X"};
    haze_image *img = make_image(w, h, 2, names);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            img->channels[0][y * w + x] = (float)y;
            img->channels[1][y * w + x] = (float)x;
        }
    const char *path = scratch_at(s, "gradient.exr");
    haze_error err = {0};
    assert_int_equal(haze_exr_write(img, path, NULL, &err), HAZE_OK);
    haze_image *back = NULL;
    assert_int_equal(haze_exr_read(path, &back, &err), HAZE_OK);
    const float *yy = haze_image_channel(back, "Y"), *xx = haze_image_channel(back, "X");
    for (int x = 0; x < w; ++x) {
        assert_float_equal(yy[x], 0.0f, 0.0f);                   /* top row */
        assert_float_equal(yy[(h - 1) * w + x], 32.0f, 0.0f);    /* bottom row */
        assert_float_equal(xx[(h - 1) * w + x], (float)x, 0.0f); /* not mirrored */
    }
    /* In the file, chunk k (16 ZIP lines) starts at y = 16 k and the chunks follow each other in
     * that order (INCREASING_Y). The hand-built files below show the reader puts file y = min at
     * row 0, so together with the round trip above the writer puts row 0 at file y = 0. */
    size_t size;
    unsigned char *file = read_file_bytes(path, &size);
    const size_t table = raw_header_end(file, size);
    uint64_t last = 0;
    for (int k = 0; k < 3; ++k) {
        uint64_t offset;
        memcpy(&offset, file + table + 8 * (size_t)k, 8);
        assert_true(offset > last && offset + 8 <= size);
        int32_t y;
        memcpy(&y, file + offset, 4);
        assert_int_equal(y, 16 * k);
        last = offset;
    }
    free(file);
    haze_image_destroy(back);
    haze_image_destroy(img);
}

static void exr_attributes_round_trip_by_type(void **state)
{
    scratch *s = *state;
    const char *names[] = {"R", "G", "B"};
    haze_image *img = make_image(3, 2, 3, names);
    haze_attr attrs[7];
    memset(attrs, 0, sizeof attrs);
    snprintf(attrs[0].name, sizeof attrs[0].name, "haze:scene");
    attrs[0].type = HAZE_ATTR_STRING;
    snprintf(attrs[0].v.s, sizeof attrs[0].v.s, "scenes/smoke.json");
    snprintf(attrs[1].name, sizeof attrs[1].name, "screenWindowWidth");
    attrs[1].type = HAZE_ATTR_FLOAT;
    attrs[1].v.f = 0.8125f;
    snprintf(attrs[2].name, sizeof attrs[2].name, "haze:spp");
    attrs[2].type = HAZE_ATTR_INT;
    attrs[2].v.i = -123456;
    snprintf(attrs[3].name, sizeof attrs[3].name, "screenWindowCenter");
    attrs[3].type = HAZE_ATTR_V2F;
    attrs[3].v.v2[0] = 0.25f;
    attrs[3].v.v2[1] = -1.5f;
    snprintf(attrs[4].name, sizeof attrs[4].name, "worldToCamera");
    attrs[4].type = HAZE_ATTR_M44F;
    for (int k = 0; k < 16; ++k)
        attrs[4].v.m44[k] = (float)k + 0.5f;
    /* Over 31 characters: needs OpenEXR's long-name flag. */
    snprintf(attrs[5].name, sizeof attrs[5].name, "haze:a_rather_long_attribute_name_here");
    attrs[5].type = HAZE_ATTR_STRING;
    memset(attrs[5].v.s, 'x', 255); /* the longest string a haze_attr holds */
    snprintf(attrs[6].name, sizeof attrs[6].name, "haze:empty");
    attrs[6].type = HAZE_ATTR_STRING;
    haze_exr_options opts = HAZE_EXR_OPTIONS_DEFAULT;
    opts.attrs = attrs;
    opts.attr_count = 7;
    haze_error err = {0};
    const char *path = scratch_at(s, "attrs.exr");
    if (haze_exr_write(img, path, &opts, &err) != HAZE_OK)
        fail_msg("%s", err.message);

    for (int k = 0; k < 7; ++k) {
        haze_attr got;
        memset(&got, 0xee, sizeof got);
        if (haze_exr_read_attr(path, attrs[k].name, &got, &err) != HAZE_OK)
            fail_msg("%s", err.message);
        assert_string_equal(got.name, attrs[k].name);
        assert_int_equal(got.type, attrs[k].type);
        switch (attrs[k].type) {
        case HAZE_ATTR_STRING:
            assert_string_equal(got.v.s, attrs[k].v.s);
            break;
        case HAZE_ATTR_FLOAT:
            assert_float_equal(got.v.f, attrs[k].v.f, 0.0f);
            break;
        case HAZE_ATTR_INT:
            assert_int_equal(got.v.i, attrs[k].v.i);
            break;
        case HAZE_ATTR_V2F:
            assert_memory_equal(got.v.v2, attrs[k].v.v2, sizeof got.v.v2);
            break;
        case HAZE_ATTR_M44F:
            assert_memory_equal(got.v.m44, attrs[k].v.m44, sizeof got.v.m44);
            break;
        }
    }
    /* m44f goes into the file in haze's (row-major) order, 16 floats. */
    size_t size;
    unsigned char *file = read_file_bytes(path, &size);
    int32_t n = 0;
    const unsigned char *v = raw_attr(file, size, "worldToCamera", "m44f", &n);
    assert_non_null(v);
    assert_int_equal(n, 64);
    assert_memory_equal(v, attrs[4].v.m44, 64);
    v = raw_attr(file, size, "screenWindowWidth", "float", &n);
    assert_non_null(v);
    assert_memory_equal(v, &attrs[1].v.f, 4);
    free(file);

    /* Absent, of a type haze_attr cannot hold, and a required attribute that it can. */
    haze_attr got;
    assert_int_equal(haze_exr_read_attr(path, "haze:nothing", &got, &err), HAZE_ERR_NOT_FOUND);
    char expect[512];
    snprintf(expect, sizeof expect, "%s: no attribute 'haze:nothing'", path);
    assert_string_equal(err.message, expect);
    assert_int_equal(haze_exr_read_attr(path, "dataWindow", &got, &err), HAZE_ERR_UNSUPPORTED);
    assert_non_null(strstr(err.message, "has type 'box2i'"));
    assert_int_equal(haze_exr_read_attr(path, "pixelAspectRatio", &got, &err), HAZE_OK);
    assert_int_equal(got.type, HAZE_ATTR_FLOAT);
    assert_float_equal(got.v.f, 1.0f, 0.0f);

    /* Attributes are checked before anything touches the disk. */
    attrs[1].v.f = NAN;
    assert_int_equal(haze_exr_write(img, scratch_at(s, "nan-attr.exr"), &opts, &err),
                     HAZE_ERR_INVALID_ARG);
    assert_non_null(strstr(err.message, "attribute 'screenWindowWidth' is not finite"));
    attrs[1].v.f = 1.0f;
    attrs[0].name[0] = '\0';
    assert_int_equal(haze_exr_write(img, scratch_at(s, "no-name.exr"), &opts, &err),
                     HAZE_ERR_INVALID_ARG);
    assert_int_equal(scratch_entries_without_temporaries(s->dir), 1);
    haze_image_destroy(img);
}

static void exr_writes_non_finite_as_zero_and_leaves_the_image(void **state)
{
    scratch *s = *state;
    const int w = 5, h = 18;
    const char *names[] = {"R", "Z"};
    haze_image *img = make_image(w, h, 2, names);
    for (int n = 0; n < w * h; ++n) {
        img->channels[0][n] = (float)n;
        img->channels[1][n] = (float)n * 0.5f;
    }
    img->channels[0][0] = NAN;
    img->channels[0][7] = INFINITY;
    img->channels[0][w * h - 1] = -INFINITY; /* in the last, partial chunk */
    img->channels[1][3] = NAN;
    uint32_t before[2][5 * 18];
    for (int c = 0; c < 2; ++c)
        for (int n = 0; n < w * h; ++n)
            before[c][n] = float_bits(img->channels[c][n]);

    for (int half = 0; half < 2; ++half) {
        haze_exr_options opts = HAZE_EXR_OPTIONS_DEFAULT;
        opts.half = half != 0;
        haze_error err = {0};
        const char *path = scratch_at(s, half ? "nan-half.exr" : "nan-float.exr");
        assert_int_equal(haze_exr_write(img, path, &opts, &err), HAZE_OK);
        haze_image *back = NULL;
        assert_int_equal(haze_exr_read(path, &back, &err), HAZE_OK);
        const float *r = haze_image_channel(back, "R"), *z = haze_image_channel(back, "Z");
        for (int n = 0; n < w * h; ++n) {
            assert_true(isfinite(r[n]) && isfinite(z[n]));
            const bool bad = n == 0 || n == 7 || n == w * h - 1;
            assert_float_equal(r[n], bad ? 0.0f : (float)n, 0.0f); /* integers < 2048: exact */
            assert_float_equal(z[n], n == 3 ? 0.0f : (float)n * 0.5f, 0.0f);
        }
        haze_image_destroy(back);
        for (int c = 0; c < 2; ++c)
            for (int n = 0; n < w * h; ++n)
                assert_true(float_bits(img->channels[c][n]) == before[c][n]);
    }
    haze_image_destroy(img);
}

/* ---- EXR failures ------------------------------------------------------------------------- */

static void expect_message(const haze_error *err, const char *path, const char *problem)
{
    char expect[600];
    snprintf(expect, sizeof expect, "%s: %s", path, problem);
    if (strcmp(err->message, expect) != 0)
        fail_msg("message '%s', expected '%s'", err->message, expect);
}

static void exr_write_failures_say_why_and_leave_nothing(void **state)
{
    scratch *s = *state;
    const char *names[] = {"R", "G", "B"};
    haze_image *img = make_image(8, 8, 3, names);
    haze_error err = {0};

    /* A directory that does not exist. */
    char path[300];
    snprintf(path, sizeof path, "%s/missing/x.exr", s->dir);
    assert_int_equal(haze_exr_write(img, path, NULL, &err), HAZE_ERR_IO);
    expect_message(&err, path, "cannot create file: No such file or directory");

    /* An unwritable directory. Root ignores permission bits, so as root use sysfs, which refuses
     * new files to everyone. */
    const char *ro = scratch_at(s, "readonly");
    assert_int_equal(mkdir(ro, 0500), 0);
    snprintf(path, sizeof path, "%s/x.exr", ro);
    if (access(ro, W_OK) == 0)
        snprintf(path, sizeof path, "/sys/haze-test-image.exr");
    assert_int_equal(haze_exr_write(img, path, NULL, &err), HAZE_ERR_IO);
    expect_message(&err, path, "cannot create file: Permission denied");
    assert_int_equal(chmod(ro, 0700), 0);
    assert_int_equal(scratch_entries_without_temporaries(ro), 0);

    /* The path is a directory. */
    const char *dir = scratch_at(s, "adir");
    assert_int_equal(mkdir(dir, 0700), 0);
    snprintf(path, sizeof path, "%s", dir);
    assert_int_equal(haze_exr_write(img, path, NULL, &err), HAZE_ERR_IO);
    expect_message(&err, path, "cannot create file: Is a directory");

    /* A failure inside OpenEXR after the temporary exists: screenWindowWidth must be a float.
     * The previous file at the path survives untouched. */
    img->channels[0][0] = 42.0f;
    snprintf(path, sizeof path, "%s/keep.exr", s->dir);
    assert_int_equal(haze_exr_write(img, path, NULL, &err), HAZE_OK);
    size_t size_before, size_after;
    unsigned char *before = read_file_bytes(path, &size_before);
    haze_attr bad;
    memset(&bad, 0, sizeof bad);
    snprintf(bad.name, sizeof bad.name, "screenWindowWidth");
    bad.type = HAZE_ATTR_STRING;
    snprintf(bad.v.s, sizeof bad.v.s, "wide");
    haze_exr_options opts = HAZE_EXR_OPTIONS_DEFAULT;
    opts.attrs = &bad;
    opts.attr_count = 1;
    img->channels[0][0] = 7.0f;
    assert_int_equal(haze_exr_write(img, path, &opts, &err), HAZE_ERR_INVALID_ARG);
    char prefix[400];
    snprintf(prefix, sizeof prefix, "%s: cannot set attribute: ", path);
    assert_memory_equal(err.message, prefix, strlen(prefix));
    assert_null(strchr(err.message, '\n'));
    unsigned char *after = read_file_bytes(path, &size_after);
    assert_int_equal(size_after, size_before);
    assert_memory_equal(after, before, size_before);
    free(before);
    free(after);
    /* readonly, adir and keep.exr; no temporaries. */
    assert_int_equal(scratch_entries_without_temporaries(s->dir), 3);

    assert_int_equal(haze_exr_write(NULL, path, NULL, &err), HAZE_ERR_INVALID_ARG);
    assert_int_equal(haze_exr_write(img, NULL, NULL, &err), HAZE_ERR_INVALID_ARG);
    haze_image_destroy(img);
}

static void exr_read_failures_say_why(void **state)
{
    scratch *s = *state;
    haze_image *img = (haze_image *)1;
    haze_error err = {0};
    haze_attr attr;

    const char *missing = scratch_at(s, "missing.exr");
    assert_int_equal(haze_exr_read(missing, &img, &err), HAZE_ERR_IO);
    assert_null(img);
    expect_message(&err, missing, "cannot open file: No such file or directory");
    assert_int_equal(haze_exr_read_attr(missing, "owner", &attr, &err), HAZE_ERR_IO);
    expect_message(&err, missing, "cannot open file: No such file or directory");

    assert_int_equal(haze_exr_read(s->dir, &img, &err), HAZE_ERR_IO);
    expect_message(&err, s->dir, "cannot open file: Is a directory");

    const char *text = scratch_at(s, "notes.exr");
    const char words[] = "this is a text file, not an image\n";
    write_file_bytes(text, words, sizeof words - 1);
    assert_int_equal(haze_exr_read(text, &img, &err), HAZE_ERR_PARSE);
    expect_message(&err, text, "not an OpenEXR file");
    assert_int_equal(haze_exr_read_attr(text, "owner", &attr, &err), HAZE_ERR_PARSE);

    const char *empty = scratch_at(s, "empty.exr");
    write_file_bytes(empty, "", 0);
    assert_int_equal(haze_exr_read(empty, &img, &err), HAZE_ERR_PARSE);
    expect_message(&err, empty, "not an OpenEXR file");

    /* A real file cut in half: the header parses, the pixels do not. */
    const int w = 64, h = 64;
    const char *names[] = {"R"};
    haze_image *full = make_image(w, h, 1, names);
    for (int n = 0; n < w * h; ++n)
        full->channels[0][n] = awkward(0, n % w, n / w);
    const char *cut = scratch_at(s, "cut.exr");
    assert_int_equal(haze_exr_write(full, cut, NULL, &err), HAZE_OK);
    haze_image_destroy(full);
    struct stat st;
    assert_int_equal(stat(cut, &st), 0);
    assert_int_equal(truncate(cut, st.st_size / 2), 0);
    img = (haze_image *)1;
    assert_int_equal(haze_exr_read(cut, &img, &err), HAZE_ERR_PARSE);
    assert_null(img);
    char prefix[400];
    snprintf(prefix, sizeof prefix, "%s: cannot read pixels: ", cut);
    assert_memory_equal(err.message, prefix, strlen(prefix));
    assert_null(strchr(err.message, '\n'));

    /* The right magic number over a garbage header. */
    const char *garbage = scratch_at(s, "garbage.exr");
    unsigned char junk[64];
    for (size_t k = 0; k < sizeof junk; ++k)
        junk[k] = (unsigned char)(k * 37 + 11);
    memcpy(junk, (const unsigned char[8]){0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0}, 8);
    write_file_bytes(garbage, junk, sizeof junk);
    assert_int_equal(haze_exr_read(garbage, &img, &err), HAZE_ERR_PARSE);
    snprintf(prefix, sizeof prefix, "%s: cannot read header: ", garbage);
    assert_memory_equal(err.message, prefix, strlen(prefix));
}

/* ---- Hand-built EXR files: the reader against the file format itself ----------------------- */

typedef struct bytes {
    unsigned char data[8192];
    size_t n;
} bytes;

static void put(bytes *b, const void *p, size_t n)
{
    assert_true(b->n + n <= sizeof b->data);
    memcpy(b->data + b->n, p, n); /* little-endian host, like the file format */
    b->n += n;
}
static void put_i32(bytes *b, int32_t v)
{
    put(b, &v, 4);
}
static void put_f32(bytes *b, float v)
{
    put(b, &v, 4);
}
static void put_u16(bytes *b, uint16_t v)
{
    put(b, &v, 2);
}
static void put_u8(bytes *b, uint8_t v)
{
    put(b, &v, 1);
}
static void put_str(bytes *b, const char *s)
{
    put(b, s, strlen(s) + 1);
}
static void put_attr(bytes *b, const char *name, const char *type, int32_t size)
{
    put_str(b, name);
    put_str(b, type);
    put_i32(b, size);
}
static void put_box(bytes *b, const char *name, int x0, int y0, int x1, int y1)
{
    put_attr(b, name, "box2i", 16);
    put_i32(b, x0);
    put_i32(b, y0);
    put_i32(b, x1);
    put_i32(b, y1);
}
static void put_common(bytes *b, int dx0, int dy0, int dx1, int dy1)
{
    put_attr(b, "compression", "compression", 1);
    put_u8(b, 0); /* NO_COMPRESSION: one scanline per chunk, raw samples */
    put_box(b, "dataWindow", dx0, dy0, dx1, dy1);
    put_box(b, "displayWindow", 0, 0, 9, 9);
    put_attr(b, "lineOrder", "lineOrder", 1);
    put_u8(b, 0);
    put_attr(b, "pixelAspectRatio", "float", 4);
    put_f32(b, 1.0f);
    put_attr(b, "screenWindowCenter", "v2f", 8);
    put_f32(b, 0.0f);
    put_f32(b, 0.0f);
    put_attr(b, "screenWindowWidth", "float", 4);
    put_f32(b, 1.0f);
}
static void put_channel(bytes *b, const char *name, int32_t type)
{
    put_str(b, name);
    put_i32(b, type);
    put_u8(b, 0);
    put_u8(b, 0);
    put_u8(b, 0);
    put_u8(b, 0);
    put_i32(b, 1);
    put_i32(b, 1);
}
static void patch_u64(bytes *b, size_t at_, uint64_t v)
{
    memcpy(b->data + at_, &v, 8);
}

/* Scanline, uncompressed, data window (2,3)-(4,4): channels F (FLOAT), H (HALF), U (UINT). */
static void exr_reads_handmade_scanline_types_and_window(void **state)
{
    scratch *s = *state;
    bytes b = {.n = 0};
    put_i32(&b, 20000630);
    put_i32(&b, 2);
    put_attr(&b, "channels", "chlist", 3 * 18 + 1);
    put_channel(&b, "F", 2);
    put_channel(&b, "H", 1);
    put_channel(&b, "U", 0);
    put_u8(&b, 0);
    put_common(&b, 2, 3, 4, 4);
    put_u8(&b, 0); /* end of header */
    const size_t table = b.n;
    put(&b, (uint64_t[2]){0, 0}, 16);
    /* Half bits: 1.0, -2.0, 0.5, 65504, 2^-24 (smallest denormal), 0.333251953125. */
    const uint16_t halves[2][3] = {{0x3C00, 0xC000, 0x3800}, {0x7BFF, 0x0001, 0x3555}};
    const float half_values[2][3] = {{1.0f, -2.0f, 0.5f}, {65504.0f, 0x1p-24f, 0.333251953125f}};
    const uint32_t uints[2][3] = {{0, 7, 123456}, {16777216, 1, 4096}};
    for (int row = 0; row < 2; ++row) {
        patch_u64(&b, table + 8 * (size_t)row, b.n);
        put_i32(&b, 3 + row);               /* y in file coordinates */
        put_i32(&b, 3 * 4 + 3 * 2 + 3 * 4); /* one line: F, H, U in chlist order */
        for (int x = 0; x < 3; ++x)
            put_f32(&b, (float)(10 * row + x) + 0.25f);
        for (int x = 0; x < 3; ++x)
            put_u16(&b, halves[row][x]);
        for (int x = 0; x < 3; ++x)
            put(&b, &uints[row][x], 4);
    }
    const char *path = scratch_at(s, "handmade.exr");
    write_file_bytes(path, b.data, b.n);

    haze_image *img = NULL;
    haze_error err = {0};
    if (haze_exr_read(path, &img, &err) != HAZE_OK)
        fail_msg("%s", err.message);
    /* The data window is the image: 3x2, file y 3 is row 0. */
    assert_int_equal(img->width, 3);
    assert_int_equal(img->height, 2);
    assert_int_equal(img->channel_count, 3);
    const float *f = haze_image_channel(img, "F"), *h = haze_image_channel(img, "H"),
                *u = haze_image_channel(img, "U");
    assert_non_null(f);
    assert_non_null(h);
    assert_non_null(u);
    for (int row = 0; row < 2; ++row)
        for (int x = 0; x < 3; ++x) {
            assert_float_equal(f[row * 3 + x], (float)(10 * row + x) + 0.25f, 0.0f);
            assert_float_equal(h[row * 3 + x], half_values[row][x], 0.0f);
            assert_float_equal(u[row * 3 + x], (float)uints[row][x], 0.0f);
        }
    haze_image_destroy(img);
}

/* Tiled, one level, 2x2 tiles over a 5x3 image: partial tiles on the right and bottom. */
static void exr_reads_handmade_tiles(void **state)
{
    scratch *s = *state;
    const int w = 5, h = 3, tw = 2, th = 2, nx = 3, ny = 2;
    bytes b = {.n = 0};
    put_i32(&b, 20000630);
    put_i32(&b, 2 | 0x200); /* single-part tiled */
    put_attr(&b, "channels", "chlist", 18 + 1);
    put_channel(&b, "Y", 2);
    put_u8(&b, 0);
    put_common(&b, 0, 0, w - 1, h - 1);
    put_attr(&b, "tiles", "tiledesc", 9);
    put_i32(&b, tw);
    put_i32(&b, th);
    put_u8(&b, 0); /* ONE_LEVEL, ROUND_DOWN */
    put_u8(&b, 0);
    const size_t table = b.n;
    for (int k = 0; k < nx * ny; ++k)
        put(&b, (uint64_t[1]){0}, 8);
    for (int ty = 0; ty < ny; ++ty)
        for (int tx = 0; tx < nx; ++tx) {
            patch_u64(&b, table + 8 * (size_t)(ty * nx + tx), b.n);
            const int x0 = tx * tw, y0 = ty * th;
            const int cw = x0 + tw <= w ? tw : w - x0, ch = y0 + th <= h ? th : h - y0;
            put_i32(&b, tx);
            put_i32(&b, ty);
            put_i32(&b, 0);
            put_i32(&b, 0);
            put_i32(&b, cw * ch * 4);
            for (int y = y0; y < y0 + ch; ++y)
                for (int x = x0; x < x0 + cw; ++x)
                    put_f32(&b, (float)(10 * y + x));
        }
    const char *path = scratch_at(s, "tiled.exr");
    write_file_bytes(path, b.data, b.n);

    haze_image *img = NULL;
    haze_error err = {0};
    if (haze_exr_read(path, &img, &err) != HAZE_OK)
        fail_msg("%s", err.message);
    assert_int_equal(img->width, w);
    assert_int_equal(img->height, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            assert_float_equal(img->channels[0][y * w + x], (float)(10 * y + x), 0.0f);
    haze_image_destroy(img);
}

/* ---- PNG --------------------------------------------------------------------------------------
 */

/* Reads an 8-bit RGB PNG into rgb (w*h*3 bytes). */
static void read_png(const char *path, int *w, int *h, unsigned char *rgb, size_t cap)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png_create_info_struct(png);
    assert_non_null(png);
    assert_non_null(info);
    if (setjmp(png_jmpbuf(png)))
        fail_msg("libpng could not read %s", path);
    png_init_io(png, f);
    png_read_info(png, info);
    *w = (int)png_get_image_width(png, info);
    *h = (int)png_get_image_height(png, info);
    assert_int_equal(png_get_bit_depth(png, info), 8);
    assert_int_equal(png_get_color_type(png, info), PNG_COLOR_TYPE_RGB);
    int intent = -1;
    assert_true(png_get_sRGB(png, info, &intent) != 0); /* tagged sRGB */
    assert_true((size_t)(*w) * (size_t)(*h) * 3 <= cap);
    for (int y = 0; y < *h; ++y)
        png_read_row(png, rgb + (size_t)y * (size_t)(*w) * 3, NULL);
    png_read_end(png, NULL);
    png_destroy_read_struct(&png, &info, NULL);
    fclose(f);
}

static void srgb_bytes_follow_the_exact_curve(void **state)
{
    (void)state;
    /* Expected codes from the sRGB definition in double precision, rounded:
     * 0.5 -> 187.516 -> 188; 0.0031308 is the last linear point, 12.92 x 255 x = 10.31 -> 10;
     * 0.001 -> 3.29 -> 3; 0.04 -> 56.33 -> 56; 0.18 -> 117.65 -> 118; 0.25 -> 136.96 -> 137. */
    assert_int_equal(haze_srgb_byte(0.0f), 0);
    assert_int_equal(haze_srgb_byte(1.0f), 255);
    assert_int_equal(haze_srgb_byte(0.5f), 188);
    assert_int_equal(haze_srgb_byte(0.0031308f), 10);
    assert_int_equal(haze_srgb_byte(0.001f), 3);
    assert_int_equal(haze_srgb_byte(0.04f), 56);
    assert_int_equal(haze_srgb_byte(0.18f), 118);
    assert_int_equal(haze_srgb_byte(0.25f), 137);
    assert_int_equal(haze_srgb_byte(-3.0f), 0);
    assert_int_equal(haze_srgb_byte(7.0f), 255);
    assert_int_equal(haze_srgb_byte(NAN), 0);
    assert_int_equal(haze_srgb_byte(INFINITY), 255);
    /* Monotonic over the whole range, and every code is reached. */
    int last = 0, seen = 0;
    for (int k = 0; k <= 100000; ++k) {
        const int b = haze_srgb_byte((float)k / 100000.0f);
        assert_true(b >= last && b <= last + 1);
        seen += b != last;
        last = b;
    }
    assert_int_equal(seen, 255);
}

static void png_composites_over_background_in_srgb(void **state)
{
    scratch *s = *state;
    const char *names[] = {"R", "G", "B", "A"};
    haze_image *img = make_image(3, 2, 4, names);
    float *r = img->channels[0], *g = img->channels[1], *b = img->channels[2],
          *a = img->channels[3];
    /* Top row, opaque: the curve itself and clamping. */
    r[0] = 0.5f, g[0] = 0.0f, b[0] = 1.0f, a[0] = 1.0f;
    r[1] = 0.0031308f, g[1] = 0.04f, b[1] = 0.001f, a[1] = 1.0f;
    r[2] = -1.0f, g[2] = 2.0f, b[2] = NAN, a[2] = 1.0f;
    /* Bottom row over bg (0.25, 0.5, 1.0): half coverage, none, and a NaN alpha counted as 0. */
    r[3] = 0.1f, g[3] = 0.2f, b[3] = 0.3f, a[3] = 0.5f;
    r[4] = 0.0f, g[4] = 0.0f, b[4] = 0.0f, a[4] = 0.0f;
    r[5] = 0.1f, g[5] = 0.2f, b[5] = 0.3f, a[5] = NAN;
    const float bg[3] = {0.25f, 0.5f, 1.0f};
    const unsigned char expect[18] = {
        188, 0,   255, /* 0.5, 0, 1 */
        10,  56,  3,   /* 0.0031308 (linear segment), 0.04, 0.001 */
        0,   255, 0,   /* clamped below, clamped above, NaN as 0 */
        130, 179, 231, /* 0.1+0.125 = 0.225, 0.2+0.25 = 0.45, 0.3+0.5 = 0.8 */
        137, 188, 255, /* the background: 0.25, 0.5, 1.0 */
        160, 218, 255, /* 0.1+0.25 = 0.35, 0.2+0.5 = 0.7, 0.3+1.0 clamped */
    };
    haze_error err = {0};
    const char *path = scratch_at(s, "preview.png");
    if (haze_png_write(img, path, bg, &err) != HAZE_OK)
        fail_msg("%s", err.message);
    unsigned char got[64];
    int w = 0, h = 0;
    read_png(path, &w, &h, got, sizeof got);
    assert_int_equal(w, 3);
    assert_int_equal(h, 2);
    assert_memory_equal(got, expect, sizeof expect);
    assert_true(isnan(b[2]) && isnan(a[5])); /* the caller's image is untouched */

    /* Without A every pixel is opaque, so the background does not show. */
    haze_image *rgb = make_image(3, 2, 3, names);
    for (int c = 0; c < 3; ++c)
        memcpy(rgb->channels[c], img->channels[c], 6 * sizeof(float));
    assert_int_equal(haze_png_write(rgb, path, bg, &err), HAZE_OK);
    read_png(path, &w, &h, got, sizeof got);
    /* 0.1 -> 89.04 -> 89, 0.2 -> 123.55 -> 124, 0.3 -> 148.88 -> 149. */
    const unsigned char opaque[18] = {188, 0,   255, 10, 56, 3, 0,  255, 0,
                                      89,  124, 149, 0,  0,  0, 89, 124, 149};
    assert_memory_equal(got, opaque, sizeof opaque);
    /* A NULL background is black. */
    assert_int_equal(haze_png_write(img, path, NULL, &err), HAZE_OK);
    read_png(path, &w, &h, got, sizeof got);
    assert_int_equal(got[12], 0);
    assert_int_equal(got[13], 0);
    assert_int_equal(got[14], 0);
    haze_image_destroy(rgb);
    haze_image_destroy(img);
    assert_int_equal(scratch_entries_without_temporaries(s->dir), 1);
}

static void png_failures_say_why_and_leave_nothing(void **state)
{
    scratch *s = *state;
    const char *names[] = {"R", "G"};
    haze_image *img = make_image(2, 2, 2, names);
    haze_error err = {0};
    const char *path = scratch_at(s, "x.png");
    assert_int_equal(haze_png_write(img, path, NULL, &err), HAZE_ERR_INVALID_ARG);
    expect_message(&err, path, "image has no B channel");
    haze_image_destroy(img);

    const char *rgb[] = {"R", "G", "B"};
    img = make_image(2, 2, 3, rgb);
    const float bad_bg[3] = {0.0f, INFINITY, 0.0f};
    assert_int_equal(haze_png_write(img, path, bad_bg, &err), HAZE_ERR_INVALID_ARG);
    expect_message(&err, path, "background is not finite");

    char missing[300];
    snprintf(missing, sizeof missing, "%s/missing/x.png", s->dir);
    assert_int_equal(haze_png_write(img, missing, NULL, &err), HAZE_ERR_IO);
    expect_message(&err, missing, "cannot create file: No such file or directory");
    assert_int_equal(haze_png_write(img, s->dir, NULL, &err), HAZE_ERR_IO);
    expect_message(&err, s->dir, "cannot create file: Is a directory");
    assert_int_equal(scratch_entries_without_temporaries(s->dir), 0);
    haze_image_destroy(img);
}

int main(void)
{
#define SCRATCH(f) cmocka_unit_test_setup_teardown(f, scratch_setup, scratch_teardown)
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(create_validates_sizes_and_names),
        cmocka_unit_test(create_zero_fills_and_finds_channels),
        cmocka_unit_test(sanitize_counts_and_zeroes_non_finite),
        SCRATCH(exr_float_round_trip_is_exact),
        SCRATCH(exr_parallel_encoding_writes_the_same_bytes),
        SCRATCH(exr_parallel_encoding_any_layout_same_bytes),
        SCRATCH(exr_half_round_trip_keeps_depth_float),
        SCRATCH(exr_row_zero_is_the_top),
        SCRATCH(exr_attributes_round_trip_by_type),
        SCRATCH(exr_writes_non_finite_as_zero_and_leaves_the_image),
        SCRATCH(exr_write_failures_say_why_and_leave_nothing),
        SCRATCH(exr_read_failures_say_why),
        SCRATCH(exr_reads_handmade_scanline_types_and_window),
        SCRATCH(exr_reads_handmade_tiles),
        cmocka_unit_test(srgb_bytes_follow_the_exact_curve),
        SCRATCH(png_composites_over_background_in_srgb),
        SCRATCH(png_failures_say_why_and_leave_nothing),
    };
#undef SCRATCH
    return cmocka_run_group_tests_name("image", tests, NULL, NULL);
}
