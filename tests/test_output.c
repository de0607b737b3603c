/* Files written whole (haze/output.h): the temporary stays invisible until commit, lives in the
 * folder of a symlink's target, and never replaces anything but a regular file, even one that
 * turned into something else after open. Each test works in a fresh folder under /tmp. */
#define _POSIX_C_SOURCE 200809L
#include "support/scratch.h"
#include "support/unit.h"

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "haze/output.h"

static void read_text(const char *path, char *buf, size_t cap)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    const size_t n = fread(buf, 1, cap - 1, f);
    buf[n] = '\0';
    fclose(f);
}

static void finish_keeps_the_file_invisible_until_commit(void **state)
{
    scratch *s = *state;
    haze_output o;
    haze_error err = {0};
    const char *path = scratch_at(s, "out");
    assert_int_equal(haze_output_open(&o, path, &err), HAZE_OK);
    assert_int_equal(haze_output_write_at(&o, "hello\n", 6, 0, &err), HAZE_OK);
    assert_int_equal(haze_output_finish(&o, &err), HAZE_OK);
    assert_int_not_equal(access(path, F_OK), 0);
    assert_int_equal(haze_output_finish(&o, &err), HAZE_OK); /* again: only the check */
    assert_int_equal(haze_output_commit(&o, &err), HAZE_OK);
    char text[16];
    read_text(path, text, sizeof text);
    assert_string_equal(text, "hello\n");
    haze_output_discard(&o); /* after commit: a no-op */
    assert_int_equal(access(path, F_OK), 0);
    assert_int_equal(scratch_entries_without_temporaries(s->dir), 1);
}

/* A relative link into another folder: the temporary and the new file are in that folder. */
static void a_symlink_is_written_through(void **state)
{
    scratch *s = *state;
    assert_int_equal(mkdir(scratch_at(s, "sub"), 0700), 0);
    assert_int_equal(symlink("sub/target", scratch_at(s, "link")), 0);
    haze_output o;
    haze_error err = {0};
    assert_int_equal(haze_output_open(&o, scratch_at(s, "link"), &err), HAZE_OK);
    assert_string_equal(o.target_path, scratch_at(s, "sub/target"));
    assert_memory_equal(o.temp_path, scratch_at(s, "sub/target.tmp."),
                        strlen(scratch_at(s, "sub/target.tmp.")));
    assert_int_equal(haze_output_write_at(&o, "through\n", 8, 0, &err), HAZE_OK);
    assert_int_equal(haze_output_commit(&o, &err), HAZE_OK);
    struct stat st;
    assert_int_equal(lstat(scratch_at(s, "link"), &st), 0);
    assert_true(S_ISLNK(st.st_mode));
    char text[16];
    read_text(scratch_at(s, "sub/target"), text, sizeof text);
    assert_string_equal(text, "through\n");
    assert_int_equal(scratch_entries_without_temporaries(scratch_at(s, "sub")), 1);
}

/* A FIFO takes the target's place between open and commit: it stays, the temporary goes. */
static void commit_refuses_what_took_the_place_of_the_target(void **state)
{
    scratch *s = *state;
    haze_output o;
    haze_error err = {0};
    char path[256];
    snprintf(path, sizeof path, "%s", scratch_at(s, "fifo"));
    assert_int_equal(haze_output_open(&o, path, &err), HAZE_OK);
    assert_int_equal(mkfifo(path, 0600), 0);
    assert_int_equal(haze_output_commit(&o, &err), HAZE_ERR_IO);
    char expect[400];
    snprintf(expect, sizeof expect, "%s: is a FIFO, not a regular file; refusing to replace it",
             path);
    assert_string_equal(err.message, expect);
    struct stat st;
    assert_int_equal(lstat(path, &st), 0);
    assert_true(S_ISFIFO(st.st_mode));
    assert_null(o.temp_path);
    assert_int_equal(scratch_entries_without_temporaries(s->dir), 1);
    /* And at open. */
    assert_int_equal(haze_output_open(&o, path, &err), HAZE_ERR_IO);
    assert_string_equal(err.message, expect);
    assert_int_equal(scratch_entries_without_temporaries(s->dir), 1);
}

int main(void)
{
#define SCRATCH(f) cmocka_unit_test_setup_teardown(f, scratch_setup, scratch_teardown)
    const struct CMUnitTest tests[] = {
        SCRATCH(finish_keeps_the_file_invisible_until_commit),
        SCRATCH(a_symlink_is_written_through),
        SCRATCH(commit_refuses_what_took_the_place_of_the_target),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
