/* Frame tokens in paths, frame lists, and the frames a folder holds. */
#define _POSIX_C_SOURCE 200809L
#include "frames.h"

#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A token at path[0]: its length in bytes and its padding (1 for unpadded), or length 0. */
typedef struct token {
    size_t length;
    int pad;
} token;

/* Digits at s, at most 2 of them (a padding of up to 99), as a number; *n the count read. */
static int read_pad(const char *s, size_t *n)
{
    int v = 0;
    *n = 0;
    while (*n < 2 && isdigit((unsigned char)s[*n]))
        v = 10 * v + (s[(*n)++] - '0');
    return v;
}

static token token_at(const char *s)
{
    token t = {0, 1};
    size_t n = 0;
    if (s[0] == '#') {
        while (s[n] == '#')
            ++n;
        t.length = n;
        t.pad = (int)n;
    } else if (s[0] == '%') {
        /* %d, %4d, %04d */
        size_t i = 1;
        if (s[i] == '0')
            ++i;
        const int pad = read_pad(s + i, &n);
        i += n;
        if (s[i] == 'd') {
            t.length = i + 1;
            t.pad = pad > 0 ? pad : 1;
        }
    } else if (s[0] == '$' && s[1] == 'F') {
        /* $F, $F4 (not $FPS or $Frame: a letter after F makes it another variable) */
        const int pad = read_pad(s + 2, &n);
        if (!isalpha((unsigned char)s[2 + n]) && s[2 + n] != '_') {
            t.length = 2 + n;
            t.pad = pad > 0 ? pad : 1;
        }
    }
    return t;
}

bool haze_cli_frames_is_pattern(const char *path)
{
    for (const char *p = path; *p != '\0'; ++p)
        if (token_at(p).length > 0)
            return true;
    return false;
}

bool haze_cli_frames_path(const char *path, int frame, char *out, size_t size)
{
    size_t o = 0;
    for (const char *p = path; *p != '\0';) {
        const token t = token_at(p);
        if (t.length == 0) {
            if (o + 1 >= size)
                return false;
            out[o++] = *p++;
            continue;
        }
        const int n = snprintf(out + o, size - o, "%0*d", t.pad, frame);
        if (n < 0 || (size_t)n >= size - o)
            return false;
        o += (size_t)n;
        p += t.length;
    }
    if (size == 0)
        return false;
    out[o] = '\0';
    return true;
}

static haze_status frames_add(haze_cli_frames *frames, size_t *capacity, int frame, haze_error *err)
{
    if (frames->count == HAZE_CLI_FRAMES_MAX)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "more than %d frames", HAZE_CLI_FRAMES_MAX);
    if (frames->count == *capacity) {
        const size_t grown = *capacity ? 2 * *capacity : 64;
        int *f = realloc(frames->frame, grown * sizeof *f);
        if (f == NULL)
            return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "out of memory for the frame list");
        frames->frame = f;
        *capacity = grown;
    }
    frames->frame[frames->count++] = frame;
    return HAZE_OK;
}

/* A whole number at *s (an optional '-', then digits) in int range; advances *s. */
static bool read_int(const char **s, int *out)
{
    const char *p = *s;
    if (*p == '-')
        ++p;
    if (!isdigit((unsigned char)*p))
        return false;
    errno = 0;
    char *end;
    const long v = strtol(*s, &end, 10);
    if (errno != 0 || v < INT_MIN / 2 || v > INT_MAX / 2)
        return false;
    *out = (int)v;
    *s = end;
    return true;
}

/* One item of a list: "F", "A-B" or "A-BxS", with A <= B and S >= 1. */
static haze_status parse_item(const char *item, size_t len, haze_cli_frames *frames,
                              size_t *capacity, haze_error *err)
{
    char text[64];
    if (len == 0 || len >= sizeof text)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "'%.*s' is not a frame, a range A-B or a range with a step A-BxS",
                         (int)(len < 40 ? len : 40), item);
    memcpy(text, item, len);
    text[len] = '\0';
    const char *p = text;
    int first, last, step = 1;
    bool ok = read_int(&p, &first);
    last = first;
    if (ok && *p == '-') {
        ++p;
        ok = read_int(&p, &last);
        if (ok && *p == 'x') {
            ++p;
            ok = read_int(&p, &step) && step >= 1;
        }
    }
    if (!ok || *p != '\0')
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "'%s' is not a frame, a range A-B or a range with a step A-BxS "
                         "(step at least 1)",
                         text);
    if (last < first)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "'%s': the range ends before it starts", text);
    if ((long long)(last - first) / step >= HAZE_CLI_FRAMES_MAX)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "'%s': more than %d frames", text,
                         HAZE_CLI_FRAMES_MAX);
    for (long long f = first; f <= last; f += step) {
        const haze_status s = frames_add(frames, capacity, (int)f, err);
        if (s != HAZE_OK)
            return s;
    }
    return HAZE_OK;
}

/* Keeps each frame once, at its first place: sorts (frame, place) pairs, marks the repeats. */
typedef struct placed {
    int frame;
    size_t place;
} placed;

static int compare_placed(const void *a, const void *b)
{
    const placed *x = a, *y = b;
    if (x->frame != y->frame)
        return (x->frame > y->frame) - (x->frame < y->frame);
    return (x->place > y->place) - (x->place < y->place);
}

static haze_status drop_repeats(haze_cli_frames *frames, haze_error *err)
{
    placed *p = malloc(frames->count * sizeof *p);
    unsigned char *keep = calloc(frames->count, 1);
    if (p == NULL || keep == NULL) {
        free(p);
        free(keep);
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "out of memory for the frame list");
    }
    for (size_t i = 0; i < frames->count; ++i)
        p[i] = (placed){frames->frame[i], i};
    qsort(p, frames->count, sizeof *p, compare_placed);
    for (size_t i = 0; i < frames->count; ++i)
        if (i == 0 || p[i].frame != p[i - 1].frame)
            keep[p[i].place] = 1;
    size_t n = 0;
    for (size_t i = 0; i < frames->count; ++i)
        if (keep[i])
            frames->frame[n++] = frames->frame[i];
    frames->count = n;
    free(p);
    free(keep);
    return HAZE_OK;
}

haze_status haze_cli_frames_parse(const char *list, haze_cli_frames *frames, haze_error *err)
{
    *frames = (haze_cli_frames){0};
    size_t capacity = 0;
    for (const char *p = list;;) {
        const char *comma = strchr(p, ',');
        const size_t len = comma ? (size_t)(comma - p) : strlen(p);
        const haze_status s = parse_item(p, len, frames, &capacity, err);
        if (s != HAZE_OK) {
            haze_cli_frames_free(frames);
            return s;
        }
        if (comma == NULL) {
            const haze_status d = drop_repeats(frames, err);
            if (d != HAZE_OK)
                haze_cli_frames_free(frames);
            return d;
        }
        p = comma + 1;
    }
}

static int compare_ints(const void *a, const void *b)
{
    const int x = *(const int *)a, y = *(const int *)b;
    return (x > y) - (x < y);
}

/* The frame a file name is, if the name pattern formats it back exactly. */
static bool name_frame(const char *name_pattern, const char *name, int *frame)
{
    const char *p = name_pattern, *n = name;
    bool have = false;
    int value = 0;
    while (*p != '\0') {
        const token t = token_at(p);
        if (t.length == 0) {
            if (*n++ != *p++)
                return false;
            continue;
        }
        int v;
        if (!read_int(&n, &v) || (have && v != value))
            return false;
        have = true;
        value = v;
        p += t.length;
    }
    if (*n != '\0' || !have)
        return false;
    char back[512];
    if (!haze_cli_frames_path(name_pattern, value, back, sizeof back) || strcmp(back, name) != 0)
        return false;
    *frame = value;
    return true;
}

haze_status haze_cli_frames_find(const char *pattern, haze_cli_frames *frames, haze_error *err)
{
    *frames = (haze_cli_frames){0};
    const char *slash = strrchr(pattern, '/');
    char dir[4096];
    if (slash == NULL)
        snprintf(dir, sizeof dir, ".");
    else if ((size_t)(slash - pattern) < sizeof dir)
        snprintf(dir, sizeof dir, "%.*s", slash == pattern ? 1 : (int)(slash - pattern), pattern);
    else
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: the folder's name is too long", pattern);
    const char *name_pattern = slash ? slash + 1 : pattern;
    if (haze_cli_frames_is_pattern(dir))
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "%s: a frame token in the folder's name; say which frames with --frames",
                         pattern);
    DIR *d = opendir(dir);
    if (d == NULL)
        return haze_fail(err, HAZE_ERR_IO, "%s: cannot list the folder %s: %s", pattern, dir,
                         strerror(errno));
    size_t capacity = 0;
    haze_status s = HAZE_OK;
    for (struct dirent *e; s == HAZE_OK && (e = readdir(d)) != NULL;) {
        int frame;
        if (name_frame(name_pattern, e->d_name, &frame))
            s = frames_add(frames, &capacity, frame, err);
    }
    closedir(d);
    if (s == HAZE_OK && frames->count == 0)
        s = haze_fail(err, HAZE_ERR_NOT_FOUND, "%s: no file matches the pattern", pattern);
    if (s != HAZE_OK) {
        haze_cli_frames_free(frames);
        return s;
    }
    qsort(frames->frame, frames->count, sizeof *frames->frame, compare_ints);
    return HAZE_OK;
}

void haze_cli_frames_free(haze_cli_frames *frames)
{
    free(frames->frame);
    *frames = (haze_cli_frames){0};
}
