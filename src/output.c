/* Files written whole: a temporary beside the target, renamed over it only on success. */
#define _POSIX_C_SOURCE 200809L

#include "haze/output.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

/* Temporary names are "<target>.tmp.<pid>.<n>"; the first n that does not exist wins (O_EXCL), so
 * threads and processes writing beside each other never share a temporary. open() with 0666
 * leaves the umask in charge of the final permissions, which mkstemp's fixed 0600 would not. */
enum { OUTPUT_MAX_ATTEMPTS = 1000 };

/* As many symlinks as Linux follows in one path lookup. */
enum { OUTPUT_MAX_LINKS = 40 };

static char *copy_string(const char *s)
{
    const size_t n = strlen(s) + 1;
    char *c = malloc(n);
    if (c != NULL)
        memcpy(c, s, n);
    return c;
}

/* The file a symlink at path points to: its text, from the link's folder when relative. */
static char *link_target(const char *path, const char *text)
{
    const char *slash = strrchr(path, '/');
    if (text[0] == '/' || slash == NULL)
        return copy_string(text);
    const size_t dir = (size_t)(slash - path) + 1;
    char *t = malloc(dir + strlen(text) + 1);
    if (t != NULL) {
        memcpy(t, path, dir);
        strcpy(t + dir, text);
    }
    return t;
}

/* path with every symlink followed, as a new string; a link's missing target is the answer too,
 * so writing through a dangling link creates its target, as cp does. */
static haze_status follow_links(const char *path, char **out, haze_error *err)
{
    char *cur = copy_string(path);
    for (int hops = 0; cur != NULL; ++hops) {
        struct stat st;
        if (lstat(cur, &st) != 0 || !S_ISLNK(st.st_mode)) {
            *out = cur;
            return HAZE_OK;
        }
        char text[PATH_MAX];
        const ssize_t n = hops < OUTPUT_MAX_LINKS ? readlink(cur, text, sizeof text - 1) : -1;
        if (n < 0) {
            const int e = hops < OUTPUT_MAX_LINKS ? errno : ELOOP;
            free(cur);
            return haze_fail(err, HAZE_ERR_IO, "%s: cannot create file: %s", path, strerror(e));
        }
        text[n] = '\0';
        char *next = link_target(cur, text);
        free(cur);
        cur = next;
    }
    return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
}

/* What a non-regular file is, for the message that refuses to replace it. */
static const char *file_kind(mode_t mode)
{
    if (S_ISCHR(mode))
        return "character device";
    if (S_ISBLK(mode))
        return "block device";
    if (S_ISFIFO(mode))
        return "FIFO";
    if (S_ISSOCK(mode))
        return "socket";
    if (S_ISLNK(mode))
        return "symbolic link";
    return "special file";
}

/* HAZE_OK when target is absent or a regular file; anything else is never replaced. */
static haze_status check_replaceable(const char *path, const char *target, haze_error *err)
{
    struct stat st;
    if (lstat(target, &st) != 0 || S_ISREG(st.st_mode))
        return HAZE_OK;
    if (S_ISDIR(st.st_mode))
        return haze_fail(err, HAZE_ERR_IO, "%s: cannot create file: Is a directory", path);
    return haze_fail(err, HAZE_ERR_IO, "%s: is a %s, not a regular file; refusing to replace it",
                     path, file_kind(st.st_mode));
}

static void free_paths(haze_output *o)
{
    free(o->temp_path);
    free(o->target_path);
    o->temp_path = NULL;
    o->target_path = NULL;
}

haze_status haze_output_open(haze_output *o, const char *path, haze_error *err)
{
    o->fd = -1;
    o->path = path;
    o->target_path = NULL;
    o->temp_path = NULL;
    if (path == NULL || path[0] == '\0')
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "output: empty path");
    haze_status s = follow_links(path, &o->target_path, err);
    if (s == HAZE_OK)
        s = check_replaceable(path, o->target_path, err);
    if (s != HAZE_OK) {
        free_paths(o);
        return s;
    }

    const size_t size = strlen(o->target_path) + 64;
    o->temp_path = malloc(size);
    if (o->temp_path == NULL) {
        free_paths(o);
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
    }
    const long pid = (long)getpid();
    for (int n = 0; n < OUTPUT_MAX_ATTEMPTS; ++n) {
        snprintf(o->temp_path, size, "%s.tmp.%ld.%d", o->target_path, pid, n);
        const int fd = open(o->temp_path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (fd >= 0) {
            o->fd = fd;
            return HAZE_OK;
        }
        if (errno != EEXIST && errno != EINTR) {
            const int e = errno;
            free_paths(o);
            return haze_fail(err, HAZE_ERR_IO, "%s: cannot create file: %s", path, strerror(e));
        }
    }
    free_paths(o);
    return haze_fail(err, HAZE_ERR_IO, "%s: cannot create file: %d temporary names in use", path,
                     OUTPUT_MAX_ATTEMPTS);
}

haze_status haze_output_write_at(haze_output *o, const void *data, size_t size, size_t offset,
                                 haze_error *err)
{
    if (o->fd < 0)
        return haze_fail(err, HAZE_ERR_IO, "%s: cannot write: file is not open", o->path);
    const unsigned char *p = data;
    while (size > 0) {
        if (offset > (size_t)INT64_MAX)
            return haze_fail(err, HAZE_ERR_IO, "%s: cannot write: offset too large", o->path);
        const ssize_t n = pwrite(o->fd, p, size, (off_t)offset);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            return haze_fail(err, HAZE_ERR_IO, "%s: cannot write: %s", o->path, strerror(errno));
        }
        if (n == 0)
            return haze_fail(err, HAZE_ERR_IO, "%s: cannot write: no progress", o->path);
        p += n;
        size -= (size_t)n;
        offset += (size_t)n;
    }
    return HAZE_OK;
}

/* fsync so the rename never publishes a file whose data is still only in the page cache;
 * filesystems that cannot sync (EINVAL) have nothing better to offer. Closes fd either way. */
static int sync_and_close(int fd)
{
    int e = fsync(fd) != 0 && errno != EINVAL ? errno : 0;
    if (close(fd) != 0 && e == 0)
        e = errno;
    return e;
}

haze_status haze_output_finish(haze_output *o, haze_error *err)
{
    if (o->temp_path == NULL)
        return haze_fail(err, HAZE_ERR_IO, "%s: cannot write: file is not open", o->path);
    if (o->fd >= 0) {
        const int e = sync_and_close(o->fd);
        o->fd = -1;
        if (e != 0) {
            haze_output_discard(o);
            return haze_fail(err, HAZE_ERR_IO, "%s: cannot write: %s", o->path, strerror(e));
        }
    }
    /* Something may have taken the target's place since open; never replace that. */
    const haze_status s = check_replaceable(o->path, o->target_path, err);
    if (s != HAZE_OK)
        haze_output_discard(o);
    return s;
}

haze_status haze_output_commit(haze_output *o, haze_error *err)
{
    haze_status s = haze_output_finish(o, err);
    if (s != HAZE_OK)
        return s;
    /* Once more, as close to the rename as it gets. */
    s = check_replaceable(o->path, o->target_path, err);
    if (s == HAZE_OK && rename(o->temp_path, o->target_path) != 0) {
        const int e = errno;
        s = haze_fail(err, HAZE_ERR_IO, "%s: cannot replace file: %s", o->path, strerror(e));
    }
    if (s != HAZE_OK) {
        haze_output_discard(o);
        return s;
    }
    free_paths(o);
    return HAZE_OK;
}

void haze_output_discard(haze_output *o)
{
    if (o->fd >= 0) {
        close(o->fd);
        o->fd = -1;
    }
    if (o->temp_path != NULL)
        remove(o->temp_path);
    free_paths(o);
}
