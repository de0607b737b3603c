/* Private to the EXR reader and writer: the user data both hand OpenEXR, the I/O callbacks on it
 * and the error report that prefers our own I/O reason over the library's message. */
#ifndef HAZE_EXR_STREAM_H
#define HAZE_EXR_STREAM_H

#include <openexr.h>

#include <stdatomic.h>
#include <stdbool.h>
#include <stdint.h>

#include "haze/exr.h"

typedef struct haze_exr_stream {
    const char *path;
    int fd;            /* reading: the file; writing: -1 (out is used) */
    int64_t size;      /* reading: file size */
    haze_output *out;  /* writing */
    haze_error io_err; /* first failure of our own callbacks, with errno's reason */
    bool io_failed;
    atomic_flag message_taken; /* chunks are encoded on many threads: one of them reports */
    char message[256];         /* first message OpenEXR reported */
} haze_exr_stream;

/* Error handler: keeps OpenEXR's first message in the stream (thread-safe). */
void haze_exr_stream_on_error(exr_const_context_t ctxt, exr_result_t code, const char *msg);

/* Reading: pread on s->fd, retrying EINTR; the first failure is kept with errno's reason. */
int64_t haze_exr_stream_on_read(exr_const_context_t ctxt, void *user, void *buffer, uint64_t size,
                                uint64_t offset, exr_stream_error_func_ptr_t error_cb);

/* Reading: the file size. */
int64_t haze_exr_stream_on_size(exr_const_context_t ctxt, void *user);

/* Writing: into the haze_output temporary; the first failure is kept. */
int64_t haze_exr_stream_on_write(exr_const_context_t ctxt, void *user, const void *buffer,
                                 uint64_t size, uint64_t offset,
                                 exr_stream_error_func_ptr_t error_cb);

/* Reports a library failure as "<path>: <what>: <reason>", preferring our own I/O error, then
 * the library's message, then its generic text for rv. */
haze_status haze_exr_stream_fail(haze_error *err, const haze_exr_stream *s, exr_result_t rv,
                                 const char *what);

/* The OpenEXR value of a haze compression; false outside the enum (exr_options.c). */
bool haze_exr_compression_value(haze_exr_compression c, exr_compression_t *out);

/* The haze compression of an OpenEXR value, or -1 for one haze does not name. */
int haze_exr_compression_from_value(exr_compression_t v);

/* The index of the image channel called name, or -1. */
int haze_exr_channel_index(const haze_image *img, const char *name);

/* exr_write.c's header attributes, for the deep writer: checked (one line naming path) and set
 * on a part (with the long-name flag when a name needs it). */
haze_status haze_exr_check_attrs(const char *path, const haze_exr_options *opts, haze_error *err);
exr_result_t haze_exr_set_attrs(exr_context_t ctxt, int part, const haze_exr_options *opts);

#endif
