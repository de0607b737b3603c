/* Scratch folders for tests (scratch.h). */
#define _POSIX_C_SOURCE 200809L
#include "support/scratch.h"

#include "support/unit.h"

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int scratch_setup(void **state)
{
    scratch *s = calloc(1, sizeof *s);
    if (s == NULL)
        return -1;
    snprintf(s->dir, sizeof s->dir, "/tmp/haze-test-XXXXXX");
    if (mkdtemp(s->dir) == NULL) {
        free(s);
        return -1;
    }
    *state = s;
    return 0;
}

int scratch_teardown(void **state)
{
    scratch *s = *state;
    scratch_remove_tree(s->dir);
    free(s);
    return 0;
}

const char *scratch_at(scratch *s, const char *name)
{
    s->slot = (s->slot + 1) % 4;
    char *out = s->path[s->slot];
    const size_t n = strlen(s->dir); /* copied by hand: snprintf may not read s while writing it */
    memcpy(out, s->dir, n);
    out[n] = '/';
    snprintf(out + n + 1, sizeof s->path[0] - n - 1, "%s", name);
    return out;
}

void scratch_remove_tree(const char *path)
{
    struct stat st;
    if (lstat(path, &st) != 0)
        return;
    if (S_ISDIR(st.st_mode)) {
        chmod(path, 0700);
        DIR *d = opendir(path);
        for (struct dirent *e; d != NULL && (e = readdir(d)) != NULL;) {
            if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
                continue;
            char p[1024];
            snprintf(p, sizeof p, "%s/%s", path, e->d_name);
            scratch_remove_tree(p);
        }
        if (d != NULL)
            closedir(d);
    }
    remove(path);
}

int scratch_entries_without_temporaries(const char *dir)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    int n = 0;
    for (struct dirent *e; (e = readdir(d)) != NULL;) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
            continue;
        if (strstr(e->d_name, ".tmp.") != NULL)
            fail_msg("temporary left in %s: %s", dir, e->d_name);
        ++n;
    }
    closedir(d);
    return n;
}
