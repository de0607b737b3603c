/* OpenEXR through its C core: writing haze images, reading them (and other scanline or tiled
 * files) back, reading header attributes. The only file that includes openexr.h.
 *
 * All I/O goes through our own callbacks on a file descriptor we opened, so errors carry errno's
 * reason, writes land in a haze_output temporary that is renamed only on success, and the
 * library's own messages reach haze_error through the context's error handler instead of stderr.
 * Nothing here touches OpenEXR's process-wide defaults. */
#define _POSIX_C_SOURCE 200809L

#include "haze/image.h"

#include <openexr.h>

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

/* The largest finite half; finite floats beyond it are clamped so half mode never writes inf. */
#define HALF_MAX 65504.0f

/* ---- Shared plumbing: user data, error capture, I/O callbacks ------------------------------ */

typedef struct exr_stream {
    const char *path;
    int fd;            /* reading: the file; writing: -1 (out is used) */
    int64_t size;      /* reading: file size */
    haze_output *out;  /* writing */
    haze_error io_err; /* first failure of our own callbacks, with errno's reason */
    bool io_failed;
    atomic_flag message_taken; /* chunks are encoded on many threads: one of them reports */
    char message[256];         /* first message OpenEXR reported */
} exr_stream;

static void on_exr_error(exr_const_context_t ctxt, exr_result_t code, const char *msg)
{
    (void)code;
    void *user = NULL;
    if (exr_get_user_data(ctxt, &user) != EXR_ERR_SUCCESS || user == NULL)
        return;
    exr_stream *s = user;
    /* The first message names the root cause; later ones tend to be consequences. */
    if (msg != NULL && !atomic_flag_test_and_set(&s->message_taken))
        snprintf(s->message, sizeof s->message, "%s", msg);
}

static int64_t on_exr_read(exr_const_context_t ctxt, void *user, void *buffer, uint64_t size,
                           uint64_t offset, exr_stream_error_func_ptr_t error_cb)
{
    (void)ctxt;
    (void)error_cb;
    exr_stream *s = user;
    unsigned char *p = buffer;
    uint64_t done = 0;
    while (done < size) {
        if (offset + done > (uint64_t)INT64_MAX)
            break;
        const ssize_t n = pread(s->fd, p + done, (size_t)(size - done), (off_t)(offset + done));
        if (n < 0) {
            if (errno == EINTR)
                continue;
            if (!s->io_failed) {
                s->io_failed = true;
                haze_fail(&s->io_err, HAZE_ERR_IO, "%s: cannot read: %s", s->path, strerror(errno));
            }
            return -1;
        }
        if (n == 0)
            break; /* end of file: the library reports the short read */
        done += (uint64_t)n;
    }
    return (int64_t)done;
}

static int64_t on_exr_size(exr_const_context_t ctxt, void *user)
{
    (void)ctxt;
    return ((const exr_stream *)user)->size;
}

static int64_t on_exr_write(exr_const_context_t ctxt, void *user, const void *buffer, uint64_t size,
                            uint64_t offset, exr_stream_error_func_ptr_t error_cb)
{
    (void)ctxt;
    (void)error_cb;
    exr_stream *s = user;
    if (size > SIZE_MAX || offset > SIZE_MAX || size > (uint64_t)INT64_MAX)
        return -1;
    haze_error e;
    if (haze_output_write_at(s->out, buffer, (size_t)size, (size_t)offset, &e) != HAZE_OK) {
        if (!s->io_failed) {
            s->io_failed = true;
            s->io_err = e;
        }
        return -1;
    }
    return (int64_t)size;
}

/* Reports a library failure as "<path>: <what>: <reason>", preferring our own I/O error, then
 * the library's message, then its generic text for rv. */
static haze_status exr_fail(haze_error *err, const exr_stream *s, exr_result_t rv, const char *what)
{
    if (s->io_failed)
        return haze_fail(err, s->io_err.status, "%s", s->io_err.message);
    haze_status status = HAZE_ERR_IO;
    switch (rv) {
    case EXR_ERR_OUT_OF_MEMORY:
        status = HAZE_ERR_OUT_OF_MEMORY;
        break;
    case EXR_ERR_FILE_BAD_HEADER:
    case EXR_ERR_MISSING_REQ_ATTR:
    case EXR_ERR_INVALID_ATTR:
    case EXR_ERR_BAD_CHUNK_LEADER:
    case EXR_ERR_CORRUPT_CHUNK:
    case EXR_ERR_INCORRECT_CHUNK:
        status = HAZE_ERR_PARSE;
        break;
    case EXR_ERR_FEATURE_NOT_IMPLEMENTED:
        status = HAZE_ERR_UNSUPPORTED;
        break;
    case EXR_ERR_INVALID_ARGUMENT:
    case EXR_ERR_ARGUMENT_OUT_OF_RANGE:
    case EXR_ERR_NAME_TOO_LONG:
    case EXR_ERR_ATTR_TYPE_MISMATCH:
    case EXR_ERR_ATTR_SIZE_MISMATCH:
        status = HAZE_ERR_INVALID_ARG;
        break;
    default:
        break;
    }
    const char *reason = s->message[0] != '\0' ? s->message : exr_get_default_error_message(rv);
    return haze_fail(err, status, "%s: %s: %s", s->path, what, reason);
}

/* Depth keeps FLOAT in half mode. */
static bool is_depth(const char *name)
{
    const size_t n = strlen(name);
    return strcmp(name, "Z") == 0 || (n >= 2 && strcmp(name + n - 2, ".Z") == 0);
}

static int image_channel_index(const haze_image *img, const char *name)
{
    for (int c = 0; c < img->channel_count; ++c)
        if (strcmp(img->channel_names[c], name) == 0)
            return c;
    return -1;
}

/* ---- Writing ----------------------------------------------------------------------------- */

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

/* Copies rows [y0, y0+lines) of channel c into dst, non-finite samples as 0 and, for half
 * channels, finite samples clamped to the half range. */
static void copy_rows(const haze_image *img, int c, int y0, int lines, bool half, float *dst)
{
    const size_t count = (size_t)lines * (size_t)img->width;
    const float *src = img->channels[c] + (size_t)y0 * (size_t)img->width;
    for (size_t n = 0; n < count; ++n) {
        float v = src[n];
        if (!isfinite(v))
            v = 0.0f;
        else if (half)
            v = v > HALF_MAX ? HALF_MAX : (v < -HALF_MAX ? -HALF_MAX : v);
        dst[n] = v;
    }
}

/* Header: one scanline part, required attributes, channels, caller attributes. */
static exr_result_t define_header(exr_context_t ctxt, const haze_image *img,
                                  const haze_exr_options *opts, const char **what)
{
    int part = 0;
    exr_result_t rv = exr_add_part(ctxt, NULL, EXR_STORAGE_SCANLINE, &part);
    *what = "cannot define header";
    if (rv != EXR_ERR_SUCCESS)
        return rv;
    /* Display and data window (0,0)-(w-1,h-1), pixel aspect 1, INCREASING_Y, ZIP. */
    rv = exr_initialize_required_attr_simple(ctxt, part, img->width, img->height,
                                             EXR_COMPRESSION_ZIP);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_set_compression(ctxt, part, EXR_COMPRESSION_ZIP);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_set_lineorder(ctxt, part, EXR_LINEORDER_INCREASING_Y);
    for (int c = 0; c < img->channel_count && rv == EXR_ERR_SUCCESS; ++c) {
        const char *name = img->channel_names[c];
        const bool depth = is_depth(name);
        const exr_pixel_type_t type = opts->half && !depth ? EXR_PIXEL_HALF : EXR_PIXEL_FLOAT;
        *what = "cannot add channel";
        rv = exr_add_channel(ctxt, part, name, type,
                             depth ? EXR_PERCEPTUALLY_LINEAR : EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1);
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

/* One scanline chunk, encoded (packed and compressed) apart from the others. */
typedef struct encoded_chunk {
    exr_chunk_info_t info;
    void *data; /* what the file stores for the chunk, malloc'd */
    size_t size;
    exr_result_t rv;
} encoded_chunk;

typedef struct encode_job {
    exr_const_context_t ctxt;
    const haze_image *img;
    bool half;
    int32_t lines;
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
    const size_t plane = (size_t)job->lines * (size_t)img->width;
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
            const int c = image_channel_index(img, cc->channel_name);
            if (c < 0) {
                rv = EXR_ERR_INCORRECT_CHUNK;
                break;
            }
            float *dst = scratch + plane * (size_t)c;
            copy_rows(img, c, ch->info.start_y, ch->info.height,
                      job->half && !is_depth(img->channel_names[c]), dst);
            cc->encode_from_ptr = (const uint8_t *)dst;
            cc->user_pixel_stride = (int32_t)sizeof(float);
            cc->user_line_stride = (int32_t)(sizeof(float) * (size_t)img->width);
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

/* Encodes the scanline chunks in batches, in parallel through ex (compression is most of a
 * write), and writes each batch in file order. */
static exr_result_t write_chunks(exr_context_t ctxt, const haze_image *img, bool half,
                                 const haze_executor *ex, size_t batch_bytes, const char **what)
{
    int32_t lines = 0;
    *what = "cannot write pixels";
    exr_result_t rv = exr_get_scanlines_per_chunk(ctxt, 0, &lines);
    if (rv != EXR_ERR_SUCCESS)
        return rv;
    if (lines < 1)
        return EXR_ERR_INVALID_ARGUMENT;
    const int64_t total = ((int64_t)img->height + lines - 1) / lines;
    const size_t chunk_bytes =
        (size_t)lines * (size_t)img->width * (size_t)img->channel_count * sizeof(float);
    int64_t batch = (int64_t)((batch_bytes > 0 ? batch_bytes : BATCH_BYTES) /
                              (chunk_bytes > 0 ? chunk_bytes : 1));
    if (batch < 1)
        batch = 1;
    if (batch > total)
        batch = total;
    encoded_chunk *chunks = calloc((size_t)batch, sizeof *chunks);
    if (chunks == NULL)
        return EXR_ERR_OUT_OF_MEMORY;
    encode_job job = {ctxt, img, half, lines, chunks};
    for (int64_t first = 0; first < total && rv == EXR_ERR_SUCCESS; first += batch) {
        const int64_t n = total - first < batch ? total - first : batch;
        for (int64_t i = 0; i < n && rv == EXR_ERR_SUCCESS; ++i) {
            memset(&chunks[i], 0, sizeof chunks[i]);
            rv =
                exr_write_scanline_chunk_info(ctxt, 0, (int)((first + i) * lines), &chunks[i].info);
        }
        if (rv != EXR_ERR_SUCCESS)
            break;
        haze_executor_run(ex, n, 1, encode_range, &job);
        for (int64_t i = 0; i < n; ++i) {
            if (rv == EXR_ERR_SUCCESS)
                rv = chunks[i].rv;
            if (rv == EXR_ERR_SUCCESS)
                rv = exr_write_scanline_chunk(ctxt, 0, chunks[i].info.start_y, chunks[i].data,
                                              chunks[i].size);
            free(chunks[i].data);
            chunks[i].data = NULL;
        }
    }
    free(chunks);
    return rv;
}

haze_status haze_exr_write(const haze_image *img, const char *path, const haze_exr_options *opts,
                           haze_error *err)
{
    if (path == NULL)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "exr: path is NULL");
    if (img == NULL || img->channel_count <= 0)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: no image or no channels to write", path);
    const haze_exr_options defaults = HAZE_EXR_OPTIONS_DEFAULT;
    if (opts == NULL)
        opts = &defaults;
    haze_status s = check_attrs(path, opts, err);
    if (s != HAZE_OK)
        return s;

    haze_output out;
    s = haze_output_open(&out, path, err);
    if (s != HAZE_OK)
        return s;

    exr_stream stream = {.path = path, .fd = -1, .out = &out};
    atomic_flag_clear(&stream.message_taken);
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = on_exr_error;
    init.user_data = &stream;
    init.write_fn = on_exr_write;
    exr_context_t ctxt = NULL;
    const char *what = "cannot start writing";
    /* With our write_fn the mode is ignored: haze_output does the temporary and the rename. */
    exr_result_t rv = exr_start_write(&ctxt, path, EXR_WRITE_FILE_DIRECTLY, &init);
    if (rv == EXR_ERR_SUCCESS)
        rv = define_header(ctxt, img, opts, &what);
    if (rv == EXR_ERR_SUCCESS)
        rv = write_chunks(ctxt, img, opts->half, opts->executor, opts->batch_bytes, &what);
    if (rv == EXR_ERR_SUCCESS) {
        /* finish writes the chunk offset table; its failure means a broken file. */
        what = "cannot finish file";
        rv = exr_finish(&ctxt);
    } else if (ctxt != NULL) {
        exr_finish(&ctxt);
    }
    if (rv != EXR_ERR_SUCCESS) {
        s = exr_fail(err, &stream, rv, what);
        haze_output_discard(&out);
        return s;
    }
    return haze_output_commit(&out, err);
}

/* ---- Reading ----------------------------------------------------------------------------- */

/* Opens path ourselves (for errno's reason) and starts an OpenEXR read context on it. On
 * success the caller ends with close_read. */
static haze_status open_read(const char *path, exr_stream *stream, exr_context_t *ctxt,
                             haze_error *err)
{
    *ctxt = NULL;
    memset(stream, 0, sizeof *stream);
    atomic_flag_clear(&stream->message_taken);
    stream->path = path;
    stream->fd = -1;
    if (path == NULL)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "exr: path is NULL");
    const int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return haze_fail(err, HAZE_ERR_IO, "%s: cannot open file: %s", path, strerror(errno));
    struct stat st;
    if (fstat(fd, &st) != 0) {
        const int e = errno;
        close(fd);
        return haze_fail(err, HAZE_ERR_IO, "%s: cannot open file: %s", path, strerror(e));
    }
    if (S_ISDIR(st.st_mode)) {
        close(fd);
        return haze_fail(err, HAZE_ERR_IO, "%s: cannot open file: Is a directory", path);
    }
    stream->fd = fd;
    stream->size = S_ISREG(st.st_mode) ? (int64_t)st.st_size : -1;

    /* The magic number first, so any other file gets a plain answer, not the library's dump. */
    static const unsigned char magic[4] = {0x76, 0x2f, 0x31, 0x01};
    unsigned char head[4] = {0};
    if (on_exr_read(NULL, stream, head, sizeof head, 0, NULL) != (int64_t)sizeof head ||
        memcmp(head, magic, sizeof magic) != 0) {
        const haze_status s =
            stream->io_failed ? haze_fail(err, stream->io_err.status, "%s", stream->io_err.message)
                              : haze_fail(err, HAZE_ERR_PARSE, "%s: not an OpenEXR file", path);
        close(fd);
        stream->fd = -1;
        return s;
    }

    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = on_exr_error;
    init.user_data = stream;
    init.read_fn = on_exr_read;
    init.size_fn = on_exr_size;
    /* A damaged file is an error, not something to patch up silently. */
    init.flags = EXR_CONTEXT_FLAG_DISABLE_CHUNK_RECONSTRUCTION;
    const exr_result_t rv = exr_start_read(ctxt, path, &init);
    if (rv != EXR_ERR_SUCCESS) {
        const haze_status s = exr_fail(err, stream, rv, "cannot read header");
        if (*ctxt != NULL)
            exr_finish(ctxt);
        close(fd);
        stream->fd = -1;
        return s;
    }
    return HAZE_OK;
}

static void close_read(exr_stream *stream, exr_context_t *ctxt)
{
    if (*ctxt != NULL)
        exr_finish(ctxt);
    if (stream->fd >= 0)
        close(stream->fd);
    stream->fd = -1;
}

/* Points every decoder channel at its place in img for a chunk whose top-left pixel is at
 * (x0, y0) in image coordinates. */
static exr_result_t aim_decoder(exr_decode_pipeline_t *dec, haze_image *img, int x0, int y0)
{
    for (int k = 0; k < dec->channel_count; ++k) {
        exr_coding_channel_info_t *ch = &dec->channels[k];
        const int c = image_channel_index(img, ch->channel_name);
        if (c < 0)
            return EXR_ERR_INCORRECT_CHUNK;
        float *dst = img->channels[c] + (size_t)y0 * (size_t)img->width + (size_t)x0;
        ch->decode_to_ptr = (uint8_t *)dst;
        ch->user_pixel_stride = (int32_t)sizeof(float);
        ch->user_line_stride = (int32_t)(sizeof(float) * (size_t)img->width);
        ch->user_data_type = EXR_PIXEL_FLOAT;
        ch->user_bytes_per_element = (int16_t)sizeof(float);
    }
    return EXR_ERR_SUCCESS;
}

/* Decodes one chunk into img; dec is initialized on the first call. */
static exr_result_t decode_chunk(exr_context_t ctxt, const exr_chunk_info_t *cinfo,
                                 exr_decode_pipeline_t *dec, bool *dec_ready, haze_image *img,
                                 int x0, int y0)
{
    if (x0 < 0 || y0 < 0 || cinfo->width <= 0 || cinfo->height <= 0 ||
        x0 + (int64_t)cinfo->width > img->width || y0 + (int64_t)cinfo->height > img->height)
        return EXR_ERR_INCORRECT_CHUNK;
    exr_result_t rv = *dec_ready ? exr_decoding_update(ctxt, 0, cinfo, dec)
                                 : exr_decoding_initialize(ctxt, 0, cinfo, dec);
    if (rv != EXR_ERR_SUCCESS)
        return rv;
    *dec_ready = true;
    rv = aim_decoder(dec, img, x0, y0);
    /* The default routines depend on the destination layout, which is the same for every chunk,
     * but choosing again after each update is cheap and keeps no stale choice. */
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_decoding_choose_default_routines(ctxt, 0, dec);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_decoding_run(ctxt, 0, dec);
    return rv;
}

static exr_result_t read_pixels(exr_context_t ctxt, exr_storage_t storage,
                                const exr_attr_box2i_t *dw, haze_image *img)
{
    exr_decode_pipeline_t dec = EXR_DECODE_PIPELINE_INITIALIZER;
    bool dec_ready = false;
    exr_result_t rv = EXR_ERR_SUCCESS;
    if (storage == EXR_STORAGE_SCANLINE) {
        int32_t lines = 0;
        rv = exr_get_scanlines_per_chunk(ctxt, 0, &lines);
        if (rv == EXR_ERR_SUCCESS && lines <= 0)
            rv = EXR_ERR_INVALID_ATTR;
        for (int64_t y = dw->min.y; y <= dw->max.y && rv == EXR_ERR_SUCCESS; y += lines) {
            exr_chunk_info_t cinfo;
            rv = exr_read_scanline_chunk_info(ctxt, 0, (int)y, &cinfo);
            if (rv == EXR_ERR_SUCCESS)
                rv = decode_chunk(ctxt, &cinfo, &dec, &dec_ready, img, 0,
                                  (int)((int64_t)cinfo.start_y - dw->min.y));
        }
    } else {
        /* Level 0 of a tiled file; tile (tx, ty) starts at data-window offset (tx*tw, ty*th). */
        int32_t tw = 0, th = 0;
        rv = exr_get_tile_sizes(ctxt, 0, 0, 0, &tw, &th);
        if (rv == EXR_ERR_SUCCESS && (tw <= 0 || th <= 0))
            rv = EXR_ERR_INVALID_ATTR;
        const int nx = rv == EXR_ERR_SUCCESS ? (img->width + tw - 1) / tw : 0;
        const int ny = rv == EXR_ERR_SUCCESS ? (img->height + th - 1) / th : 0;
        for (int ty = 0; ty < ny && rv == EXR_ERR_SUCCESS; ++ty)
            for (int tx = 0; tx < nx && rv == EXR_ERR_SUCCESS; ++tx) {
                exr_chunk_info_t cinfo;
                rv = exr_read_tile_chunk_info(ctxt, 0, tx, ty, 0, 0, &cinfo);
                if (rv == EXR_ERR_SUCCESS)
                    rv = decode_chunk(ctxt, &cinfo, &dec, &dec_ready, img, tx * tw, ty * th);
            }
    }
    if (dec_ready)
        exr_decoding_destroy(ctxt, &dec);
    return rv;
}

haze_status haze_exr_read(const char *path, haze_image **out, haze_error *err)
{
    if (out == NULL)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: out is NULL", path ? path : "exr");
    *out = NULL;
    exr_stream stream;
    exr_context_t ctxt;
    haze_status s = open_read(path, &stream, &ctxt, err);
    if (s != HAZE_OK)
        return s;
    haze_image *img = NULL;

    /* Step 1: what the first part holds, and whether a haze_image can hold it. */
    exr_storage_t storage;
    exr_attr_box2i_t dw;
    const exr_attr_chlist_t *chlist = NULL;
    exr_result_t rv = exr_get_storage(ctxt, 0, &storage);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_get_data_window(ctxt, 0, &dw);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_get_channels(ctxt, 0, &chlist);
    if (rv != EXR_ERR_SUCCESS) {
        s = exr_fail(err, &stream, rv, "cannot read header");
        goto fail;
    }
    if (storage != EXR_STORAGE_SCANLINE && storage != EXR_STORAGE_TILED) {
        s = haze_fail(err, HAZE_ERR_UNSUPPORTED, "%s: deep images are not supported", path);
        goto fail;
    }
    const int64_t w = (int64_t)dw.max.x - dw.min.x + 1, h = (int64_t)dw.max.y - dw.min.y + 1;
    if (w <= 0 || h <= 0 || w > HAZE_IMAGE_MAX_SIDE || h > HAZE_IMAGE_MAX_SIDE) {
        s = haze_fail(err, HAZE_ERR_UNSUPPORTED,
                      "%s: data window %lldx%lld is outside 1..%d on a side", path, (long long)w,
                      (long long)h, HAZE_IMAGE_MAX_SIDE);
        goto fail;
    }
    if (chlist == NULL || chlist->num_channels <= 0 ||
        chlist->num_channels > HAZE_IMAGE_MAX_CHANNELS) {
        s = haze_fail(err, HAZE_ERR_UNSUPPORTED, "%s: %d channels (haze reads 1..%d)", path,
                      chlist ? chlist->num_channels : 0, HAZE_IMAGE_MAX_CHANNELS);
        goto fail;
    }
    const char *names[HAZE_IMAGE_MAX_CHANNELS];
    for (int c = 0; c < chlist->num_channels; ++c) {
        const exr_attr_chlist_entry_t *e = &chlist->entries[c];
        names[c] = e->name.str;
        if (e->x_sampling != 1 || e->y_sampling != 1) {
            s = haze_fail(err, HAZE_ERR_UNSUPPORTED, "%s: channel '%s' is subsampled", path,
                          e->name.str);
            goto fail;
        }
        if (e->pixel_type != EXR_PIXEL_UINT && e->pixel_type != EXR_PIXEL_HALF &&
            e->pixel_type != EXR_PIXEL_FLOAT) {
            s = haze_fail(err, HAZE_ERR_UNSUPPORTED, "%s: channel '%s' has unknown pixel type %d",
                          path, e->name.str, (int)e->pixel_type);
            goto fail;
        }
    }
    haze_error create_err;
    if (haze_image_create((int)w, (int)h, chlist->num_channels, names, &img, &create_err) !=
        HAZE_OK) {
        /* Whatever haze_image cannot hold (such as a long channel name) is unsupported here. */
        const haze_status st =
            create_err.status == HAZE_ERR_INVALID_ARG ? HAZE_ERR_UNSUPPORTED : create_err.status;
        s = haze_fail(err, st, "%s: %s", path, create_err.message);
        goto fail;
    }

    /* Step 2: the pixels, converted to float by the decoder. */
    rv = read_pixels(ctxt, storage, &dw, img);
    if (rv != EXR_ERR_SUCCESS) {
        s = exr_fail(err, &stream, rv, "cannot read pixels");
        goto fail;
    }
    close_read(&stream, &ctxt);
    *out = img;
    return HAZE_OK;

fail:
    haze_image_destroy(img);
    close_read(&stream, &ctxt);
    return s;
}

haze_status haze_exr_read_attr(const char *path, const char *name, haze_attr *out, haze_error *err)
{
    if (name == NULL || out == NULL)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: attribute name or output is NULL",
                         path ? path : "exr");
    if (strlen(name) >= sizeof out->name)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: attribute name '%.40s...' is too long",
                         path ? path : "exr", name);
    exr_stream stream;
    exr_context_t ctxt;
    haze_status s = open_read(path, &stream, &ctxt, err);
    if (s != HAZE_OK)
        return s;

    const exr_attribute_t *a = NULL;
    const exr_result_t rv = exr_get_attribute_by_name(ctxt, 0, name, &a);
    if (rv == EXR_ERR_NO_ATTR_BY_NAME || (rv == EXR_ERR_SUCCESS && a == NULL)) {
        s = haze_fail(err, HAZE_ERR_NOT_FOUND, "%s: no attribute '%s'", path, name);
        goto done;
    }
    if (rv != EXR_ERR_SUCCESS) {
        s = exr_fail(err, &stream, rv, "cannot read attribute");
        goto done;
    }
    haze_attr v;
    memset(&v, 0, sizeof v);
    memcpy(v.name, name, strlen(name) + 1);
    switch (a->type) {
    case EXR_ATTR_STRING:
        if (a->string->length < 0 || (size_t)a->string->length >= sizeof v.v.s) {
            s = haze_fail(err, HAZE_ERR_UNSUPPORTED,
                          "%s: attribute '%s' is a string of %d bytes (haze holds %zu)", path, name,
                          (int)a->string->length, sizeof v.v.s - 1);
            goto done;
        }
        v.type = HAZE_ATTR_STRING;
        memcpy(v.v.s, a->string->str, (size_t)a->string->length);
        v.v.s[a->string->length] = '\0';
        break;
    case EXR_ATTR_FLOAT:
        v.type = HAZE_ATTR_FLOAT;
        v.v.f = a->f;
        break;
    case EXR_ATTR_INT:
        v.type = HAZE_ATTR_INT;
        v.v.i = a->i;
        break;
    case EXR_ATTR_V2F:
        v.type = HAZE_ATTR_V2F;
        v.v.v2[0] = a->v2f->x;
        v.v.v2[1] = a->v2f->y;
        break;
    case EXR_ATTR_M44F:
        v.type = HAZE_ATTR_M44F;
        memcpy(v.v.m44, a->m44f->m, sizeof v.v.m44);
        break;
    default:
        s = haze_fail(err, HAZE_ERR_UNSUPPORTED,
                      "%s: attribute '%s' has type '%s', which haze_attr cannot hold", path, name,
                      a->type_name ? a->type_name : "?");
        goto done;
    }
    *out = v;
    s = HAZE_OK;

done:
    close_read(&stream, &ctxt);
    return s;
}
