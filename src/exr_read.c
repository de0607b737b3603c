/* Reading OpenEXR files through its C core: any part of a scanline or tiled (level 0) file into
 * a float image with its windows, and single header attributes. */
#define _POSIX_C_SOURCE 200809L

#include "exr_stream.h"

#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

/* Opens path ourselves (for errno's reason) and starts an OpenEXR read context on it. On
 * success the caller ends with close_read. */
static haze_status open_read(const char *path, haze_exr_stream *stream, exr_context_t *ctxt,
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
    if (haze_exr_stream_on_read(NULL, stream, head, sizeof head, 0, NULL) != (int64_t)sizeof head ||
        memcmp(head, magic, sizeof magic) != 0) {
        const haze_status s =
            stream->io_failed ? haze_fail(err, stream->io_err.status, "%s", stream->io_err.message)
                              : haze_fail(err, HAZE_ERR_PARSE, "%s: not an OpenEXR file", path);
        close(fd);
        stream->fd = -1;
        return s;
    }

    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = haze_exr_stream_on_error;
    init.user_data = stream;
    init.read_fn = haze_exr_stream_on_read;
    init.size_fn = haze_exr_stream_on_size;
    /* A damaged file is an error, not something to patch up silently. */
    init.flags = EXR_CONTEXT_FLAG_DISABLE_CHUNK_RECONSTRUCTION;
    const exr_result_t rv = exr_start_read(ctxt, path, &init);
    if (rv != EXR_ERR_SUCCESS) {
        const haze_status s = haze_exr_stream_fail(err, stream, rv, "cannot read header");
        if (*ctxt != NULL)
            exr_finish(ctxt);
        close(fd);
        stream->fd = -1;
        return s;
    }
    return HAZE_OK;
}

static void close_read(haze_exr_stream *stream, exr_context_t *ctxt)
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
        const int c = haze_exr_channel_index(img, ch->channel_name);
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
static exr_result_t decode_chunk(exr_context_t ctxt, int part, const exr_chunk_info_t *cinfo,
                                 exr_decode_pipeline_t *dec, bool *dec_ready, haze_image *img,
                                 int x0, int y0)
{
    if (x0 < 0 || y0 < 0 || cinfo->width <= 0 || cinfo->height <= 0 ||
        x0 + (int64_t)cinfo->width > img->width || y0 + (int64_t)cinfo->height > img->height)
        return EXR_ERR_INCORRECT_CHUNK;
    exr_result_t rv = *dec_ready ? exr_decoding_update(ctxt, part, cinfo, dec)
                                 : exr_decoding_initialize(ctxt, part, cinfo, dec);
    if (rv != EXR_ERR_SUCCESS)
        return rv;
    *dec_ready = true;
    rv = aim_decoder(dec, img, x0, y0);
    /* The default routines depend on the destination layout, which is the same for every chunk,
     * but choosing again after each update is cheap and keeps no stale choice. */
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_decoding_choose_default_routines(ctxt, part, dec);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_decoding_run(ctxt, part, dec);
    return rv;
}

static exr_result_t read_pixels(exr_context_t ctxt, int part, exr_storage_t storage,
                                const exr_attr_box2i_t *dw, haze_image *img)
{
    exr_decode_pipeline_t dec = EXR_DECODE_PIPELINE_INITIALIZER;
    bool dec_ready = false;
    exr_result_t rv = EXR_ERR_SUCCESS;
    if (storage == EXR_STORAGE_SCANLINE) {
        int32_t lines = 0;
        rv = exr_get_scanlines_per_chunk(ctxt, part, &lines);
        if (rv == EXR_ERR_SUCCESS && lines <= 0)
            rv = EXR_ERR_INVALID_ATTR;
        for (int64_t y = dw->min.y; y <= dw->max.y && rv == EXR_ERR_SUCCESS; y += lines) {
            exr_chunk_info_t cinfo;
            rv = exr_read_scanline_chunk_info(ctxt, part, (int)y, &cinfo);
            if (rv == EXR_ERR_SUCCESS)
                rv = decode_chunk(ctxt, part, &cinfo, &dec, &dec_ready, img, 0,
                                  (int)((int64_t)cinfo.start_y - dw->min.y));
        }
    } else {
        /* Level 0 of a tiled file; tile (tx, ty) starts at data-window offset (tx*tw, ty*th). */
        int32_t tw = 0, th = 0;
        rv = exr_get_tile_sizes(ctxt, part, 0, 0, &tw, &th);
        if (rv == EXR_ERR_SUCCESS && (tw <= 0 || th <= 0))
            rv = EXR_ERR_INVALID_ATTR;
        const int nx = rv == EXR_ERR_SUCCESS ? (img->width + tw - 1) / tw : 0;
        const int ny = rv == EXR_ERR_SUCCESS ? (img->height + th - 1) / th : 0;
        for (int ty = 0; ty < ny && rv == EXR_ERR_SUCCESS; ++ty)
            for (int tx = 0; tx < nx && rv == EXR_ERR_SUCCESS; ++tx) {
                exr_chunk_info_t cinfo;
                rv = exr_read_tile_chunk_info(ctxt, part, tx, ty, 0, 0, &cinfo);
                if (rv == EXR_ERR_SUCCESS)
                    rv = decode_chunk(ctxt, part, &cinfo, &dec, &dec_ready, img, tx * tw, ty * th);
            }
    }
    if (dec_ready)
        exr_decoding_destroy(ctxt, &dec);
    return rv;
}

/* The part's windows, storage and name. */
static exr_result_t part_info(exr_context_t ctxt, int part, exr_storage_t storage,
                              const exr_attr_box2i_t *dw, haze_exr_part_info *info)
{
    memset(info, 0, sizeof *info);
    exr_attr_box2i_t disp;
    exr_compression_t comp = EXR_COMPRESSION_NONE;
    exr_result_t rv = exr_get_display_window(ctxt, part, &disp);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_get_compression(ctxt, part, &comp);
    if (rv != EXR_ERR_SUCCESS)
        return rv;
    info->data_x0 = dw->min.x;
    info->data_y0 = dw->min.y;
    info->data_x1 = dw->max.x;
    info->data_y1 = dw->max.y;
    info->display_x0 = disp.min.x;
    info->display_y0 = disp.min.y;
    info->display_x1 = disp.max.x;
    info->display_y1 = disp.max.y;
    info->deep = storage == EXR_STORAGE_DEEP_SCANLINE || storage == EXR_STORAGE_DEEP_TILED;
    info->compression = haze_exr_compression_from_value(comp);
    if (storage == EXR_STORAGE_TILED || storage == EXR_STORAGE_DEEP_TILED) {
        uint32_t tx = 0, ty = 0;
        exr_tile_level_mode_t level;
        exr_tile_round_mode_t round;
        rv = exr_get_tile_descriptor(ctxt, part, &tx, &ty, &level, &round);
        if (rv != EXR_ERR_SUCCESS)
            return rv;
        info->tile_width = (int)tx;
        info->tile_height = (int)ty;
    }
    const char *name = NULL;
    if (exr_get_name(ctxt, part, &name) == EXR_ERR_SUCCESS && name != NULL &&
        strlen(name) < sizeof info->name)
        memcpy(info->name, name, strlen(name) + 1);
    return EXR_ERR_SUCCESS;
}

haze_status haze_exr_part_count(const char *path, int *count, haze_error *err)
{
    if (count == NULL)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: count is NULL", path ? path : "exr");
    haze_exr_stream stream;
    exr_context_t ctxt;
    haze_status s = open_read(path, &stream, &ctxt, err);
    if (s != HAZE_OK)
        return s;
    const exr_result_t rv = exr_get_count(ctxt, count);
    s = rv == EXR_ERR_SUCCESS ? HAZE_OK
                              : haze_exr_stream_fail(err, &stream, rv, "cannot read header");
    close_read(&stream, &ctxt);
    return s;
}

haze_status haze_exr_read(const char *path, haze_image **out, haze_error *err)
{
    if (out == NULL)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: out is NULL", path ? path : "exr");
    return haze_exr_read_part(path, 0, out, NULL, err);
}

haze_status haze_exr_read_part(const char *path, int part, haze_image **out,
                               haze_exr_part_info *info, haze_error *err)
{
    if (out != NULL)
        *out = NULL;
    haze_exr_stream stream;
    exr_context_t ctxt;
    haze_status s = open_read(path, &stream, &ctxt, err);
    if (s != HAZE_OK)
        return s;
    haze_image *img = NULL;

    /* Step 1: what the part holds, and whether a haze_image can hold it. */
    int parts = 0;
    exr_result_t rv = exr_get_count(ctxt, &parts);
    if (rv == EXR_ERR_SUCCESS && (part < 0 || part >= parts)) {
        s = haze_fail(err, HAZE_ERR_NOT_FOUND, "%s: no part %d (the file has %d)", path, part,
                      parts);
        goto fail;
    }
    exr_storage_t storage;
    exr_attr_box2i_t dw;
    const exr_attr_chlist_t *chlist = NULL;
    haze_exr_part_info found;
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_get_storage(ctxt, part, &storage);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_get_data_window(ctxt, part, &dw);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_get_channels(ctxt, part, &chlist);
    if (rv == EXR_ERR_SUCCESS)
        rv = part_info(ctxt, part, storage, &dw, &found);
    if (rv != EXR_ERR_SUCCESS) {
        s = haze_exr_stream_fail(err, &stream, rv, "cannot read header");
        goto fail;
    }
    if (info != NULL)
        *info = found;
    if (out == NULL) {
        close_read(&stream, &ctxt);
        return HAZE_OK;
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
    /* OpenEXR 3.1's core decodes FLOAT (and UINT) channels under B44 wrongly. */
    if (found.compression == HAZE_EXR_COMPRESSION_B44 ||
        found.compression == HAZE_EXR_COMPRESSION_B44A)
        for (int c = 0; c < chlist->num_channels; ++c)
            if (chlist->entries[c].pixel_type != EXR_PIXEL_HALF) {
                s = haze_fail(err, HAZE_ERR_UNSUPPORTED,
                              "%s: channel '%s' is not HALF under %s compression, which "
                              "OpenEXR 3.1's C core decodes wrong",
                              path, chlist->entries[c].name.str,
                              haze_exr_compression_name((haze_exr_compression)found.compression));
                goto fail;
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
    rv = read_pixels(ctxt, part, storage, &dw, img);
    if (rv != EXR_ERR_SUCCESS) {
        s = haze_exr_stream_fail(err, &stream, rv, "cannot read pixels");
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

/* An attribute as haze holds it; HAZE_ERR_UNSUPPORTED for a type haze_attr cannot hold or a
 * string longer than 255 bytes. */
static haze_status convert_attr(const char *path, const exr_attribute_t *a, haze_attr *out,
                                haze_error *err)
{
    const char *name = a->name;
    if (strlen(name) >= sizeof out->name)
        return haze_fail(err, HAZE_ERR_UNSUPPORTED, "%s: attribute name '%.40s...' is too long",
                         path, name);
    haze_attr v;
    memset(&v, 0, sizeof v);
    memcpy(v.name, name, strlen(name) + 1);
    switch (a->type) {
    case EXR_ATTR_STRING:
        if (a->string->length < 0 || (size_t)a->string->length >= sizeof v.v.s)
            return haze_fail(err, HAZE_ERR_UNSUPPORTED,
                             "%s: attribute '%s' is a string of %d bytes (haze holds %zu)", path,
                             name, (int)a->string->length, sizeof v.v.s - 1);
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
        return haze_fail(err, HAZE_ERR_UNSUPPORTED,
                         "%s: attribute '%s' has type '%s', which haze_attr cannot hold", path,
                         name, a->type_name ? a->type_name : "?");
    }
    *out = v;
    return HAZE_OK;
}

haze_status haze_exr_read_attr(const char *path, const char *name, haze_attr *out, haze_error *err)
{
    if (name == NULL || out == NULL)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: attribute name or output is NULL",
                         path ? path : "exr");
    if (strlen(name) >= sizeof out->name)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: attribute name '%.40s...' is too long",
                         path ? path : "exr", name);
    haze_exr_stream stream;
    exr_context_t ctxt;
    haze_status s = open_read(path, &stream, &ctxt, err);
    if (s != HAZE_OK)
        return s;
    const exr_attribute_t *a = NULL;
    const exr_result_t rv = exr_get_attribute_by_name(ctxt, 0, name, &a);
    if (rv == EXR_ERR_NO_ATTR_BY_NAME || (rv == EXR_ERR_SUCCESS && a == NULL))
        s = haze_fail(err, HAZE_ERR_NOT_FOUND, "%s: no attribute '%s'", path, name);
    else if (rv != EXR_ERR_SUCCESS)
        s = haze_exr_stream_fail(err, &stream, rv, "cannot read attribute");
    else
        s = convert_attr(path, a, out, err);
    close_read(&stream, &ctxt);
    return s;
}

/* The attributes OpenEXR's writer sets itself from the options: not copied back. */
static bool structural(const char *name)
{
    static const char *const names[] = {
        "channels", "compression", "dataWindow", "displayWindow", "lineOrder", "pixelAspectRatio",
        "tiles",    "chunkCount",  "name",       "type",          "version",   NULL};
    for (int i = 0; names[i] != NULL; ++i)
        if (strcmp(name, names[i]) == 0)
            return true;
    return false;
}

/* Depth channels, which HAZE_EXR_HALF_COLOR keeps FLOAT (as the writer decides). */
static bool is_depth(const char *name)
{
    const size_t n = strlen(name);
    return strcmp(name, "Z") == 0 || (n > 2 && strcmp(name + n - 2, ".Z") == 0);
}

/* The half mode that stores every channel as chlist says, or -1. */
static int half_mode(const exr_attr_chlist_t *chlist)
{
    bool color_half = true, color_float = true, depth_half = true, depth_float = true;
    for (int c = 0; c < chlist->num_channels; ++c) {
        const exr_pixel_type_t t = chlist->entries[c].pixel_type;
        const bool depth = is_depth(chlist->entries[c].name.str);
        bool *half = depth ? &depth_half : &color_half, *flt = depth ? &depth_float : &color_float;
        *half = *half && t == EXR_PIXEL_HALF;
        *flt = *flt && t == EXR_PIXEL_FLOAT;
    }
    if (color_float && depth_float)
        return HAZE_EXR_HALF_NONE;
    if (color_half && depth_float)
        return HAZE_EXR_HALF_COLOR;
    if (color_half && depth_half)
        return HAZE_EXR_HALF_ALL;
    return -1;
}

haze_status haze_exr_read_header(const char *path, haze_exr_header *out, haze_error *err)
{
    memset(out, 0, sizeof *out);
    haze_exr_stream stream;
    exr_context_t ctxt;
    haze_status s = open_read(path, &stream, &ctxt, err);
    if (s != HAZE_OK)
        return s;
    int32_t count = 0;
    const exr_attr_chlist_t *chlist = NULL;
    exr_result_t rv = exr_get_attribute_count(ctxt, 0, &count);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_get_channels(ctxt, 0, &chlist);
    if (rv != EXR_ERR_SUCCESS)
        s = haze_exr_stream_fail(err, &stream, rv, "cannot read the header");
    const int half = s == HAZE_OK ? half_mode(chlist) : 0;
    if (s == HAZE_OK && half < 0)
        s = haze_fail(err, HAZE_ERR_UNSUPPORTED,
                      "%s: its channels are stored half and float as no --half mode does", path);
    out->half = (haze_exr_half)(half < 0 ? 0 : half);
    for (int32_t i = 0; i < count && s == HAZE_OK; ++i) {
        const exr_attribute_t *a = NULL;
        rv = exr_get_attribute_by_index(ctxt, 0, EXR_ATTR_LIST_FILE_ORDER, i, &a);
        if (rv != EXR_ERR_SUCCESS || a == NULL) {
            s = haze_exr_stream_fail(err, &stream, rv, "cannot read the header");
        } else if (!structural(a->name)) {
            if (out->attr_count == HAZE_EXR_HEADER_MAX_ATTRS)
                s = haze_fail(err, HAZE_ERR_UNSUPPORTED, "%s: more than %d attributes", path,
                              HAZE_EXR_HEADER_MAX_ATTRS);
            else
                s = convert_attr(path, a, &out->attrs[out->attr_count++], err);
        }
    }
    close_read(&stream, &ctxt);
    return s;
}
