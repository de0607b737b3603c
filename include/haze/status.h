/* haze/status.h: the one list of error codes and the error struct every fallible call fills.
 *
 * Functions that can fail return haze_status and take `haze_error *err` last; err may be NULL.
 * On failure err->message holds one line for the user, "<file>: <problem>", with no newline. */
#ifndef HAZE_STATUS_H
#define HAZE_STATUS_H

#ifdef __cplusplus
extern "C" {
#endif

#define HAZE_STATUS_LIST(X)                                                                        \
    X(HAZE_OK, "ok")                                                                               \
    X(HAZE_ERR_INVALID_ARG, "invalid argument")                                                    \
    X(HAZE_ERR_OUT_OF_MEMORY, "out of memory")                                                     \
    X(HAZE_ERR_IO, "cannot read or write file")                                                    \
    X(HAZE_ERR_PARSE, "malformed input")                                                           \
    X(HAZE_ERR_NOT_FOUND, "not found")                                                             \
    X(HAZE_ERR_UNSUPPORTED, "unsupported feature")                                                 \
    X(HAZE_ERR_LIMIT, "over a work or memory limit")

typedef enum haze_status {
#define HAZE_X(name, text) name,
    HAZE_STATUS_LIST(HAZE_X)
#undef HAZE_X
} haze_status;

#define HAZE_ERROR_MESSAGE_SIZE 512

typedef struct haze_error {
    haze_status status;
    char message[HAZE_ERROR_MESSAGE_SIZE]; /* "<file>: <problem>", one line */
} haze_error;

/* Static name of a status ("invalid argument"); never NULL, do not free. Thread-safe. */
const char *haze_status_name(haze_status s);

/* Fills err (when not NULL) with status and a printf-formatted message and returns status.
 * Newlines in the message are replaced by spaces so it stays one line. Thread-safe. */
haze_status haze_fail(haze_error *err, haze_status status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Resets err to HAZE_OK with an empty message; NULL is a no-op. */
void haze_error_clear(haze_error *err);

#if !defined(NDEBUG) || defined(HAZE_ASSERTS)
#include <stdio.h>
#include <stdlib.h>
#define HAZE_ASSERT(x)                                                                             \
    do {                                                                                           \
        if (!(x)) {                                                                                \
            fprintf(stderr, "%s:%d: assertion failed: %s\n", __FILE__, __LINE__, #x);              \
            abort();                                                                               \
        }                                                                                          \
    } while (0)
#else
#define HAZE_ASSERT(x) ((void)0)
#endif

#ifdef __cplusplus
}
#endif
#endif
