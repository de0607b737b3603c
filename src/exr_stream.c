/* The I/O callbacks and error capture shared by the EXR reader and writer (exr_stream.h).
 *
 * All I/O goes through these callbacks on a file descriptor we opened, so errors carry errno's
 * reason, writes land in a haze_output temporary that is renamed only on success, and the
 * library's own messages reach haze_error through the context's error handler instead of stderr.
 * Nothing here touches OpenEXR's process-wide defaults. */
#define _POSIX_C_SOURCE 200809L

#include "exr_stream.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/types.h>
#include <unistd.h>

void haze_exr_stream_on_error(exr_const_context_t ctxt, exr_result_t code, const char *msg)
{
    (void)code;
    void *user = NULL;
    if (exr_get_user_data(ctxt, &user) != EXR_ERR_SUCCESS || user == NULL)
        return;
    haze_exr_stream *s = user;
    /* The first message names the root cause; later ones tend to be consequences. */
    if (msg != NULL && !atomic_flag_test_and_set(&s->message_taken))
        snprintf(s->message, sizeof s->message, "%s", msg);
}

int64_t haze_exr_stream_on_read(exr_const_context_t ctxt, void *user, void *buffer, uint64_t size,
                                uint64_t offset, exr_stream_error_func_ptr_t error_cb)
{
    (void)ctxt;
    (void)error_cb;
    haze_exr_stream *s = user;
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

int64_t haze_exr_stream_on_size(exr_const_context_t ctxt, void *user)
{
    (void)ctxt;
    return ((const haze_exr_stream *)user)->size;
}

int64_t haze_exr_stream_on_write(exr_const_context_t ctxt, void *user, const void *buffer,
                                 uint64_t size, uint64_t offset,
                                 exr_stream_error_func_ptr_t error_cb)
{
    (void)ctxt;
    (void)error_cb;
    haze_exr_stream *s = user;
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

haze_status haze_exr_stream_fail(haze_error *err, const haze_exr_stream *s, exr_result_t rv,
                                 const char *what)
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

int haze_exr_channel_index(const haze_image *img, const char *name)
{
    for (int c = 0; c < img->channel_count; ++c)
        if (strcmp(img->channel_names[c], name) == 0)
            return c;
    return -1;
}
