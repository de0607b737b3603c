/* Frame sequences (src/cli/frames.c): tokens in the forms users type, frame lists, and the frames
 * a folder holds. */
#define _POSIX_C_SOURCE 200809L
#include "support/scratch.h"
#include "support/unit.h"

#include <stdio.h>
#include <string.h>

#include "cli/frames.h"

static void tokens_are_found_in_every_form(void **state)
{
    (void)state;
    const char *patterns[] = {"a.####.vdb", "a.#.vdb",   "a.%04d.vdb", "a.%d.vdb",
                              "a.%4d.vdb",  "a.$F4.vdb", "a.$F.vdb",   "$F"};
    for (size_t i = 0; i < sizeof patterns / sizeof *patterns; ++i)
        assert_true(haze_cli_frames_is_pattern(patterns[i]));
    const char *plain[] = {"a.vdb", "$FPS.vdb", "100%.vdb", "a%s.vdb", "a.$Frame.vdb", "$", "%"};
    for (size_t i = 0; i < sizeof plain / sizeof *plain; ++i)
        assert_false(haze_cli_frames_is_pattern(plain[i]));
}

static void expect_path(const char *pattern, int frame, const char *want)
{
    char out[128];
    assert_true(haze_cli_frames_path(pattern, frame, out, sizeof out));
    assert_string_equal(out, want);
}

static void paths_are_padded_as_the_token_says(void **state)
{
    (void)state;
    expect_path("smoke.####.vdb", 7, "smoke.0007.vdb");
    expect_path("smoke.####.vdb", 12345, "smoke.12345.vdb"); /* padding is a minimum */
    expect_path("smoke.#.vdb", 7, "smoke.7.vdb");
    expect_path("smoke.%04d.vdb", 12, "smoke.0012.vdb");
    expect_path("smoke.%4d.vdb", 12, "smoke.0012.vdb"); /* zeros, not spaces, in a file name */
    expect_path("smoke.%d.vdb", 12, "smoke.12.vdb");
    expect_path("smoke.$F4.vdb", 3, "smoke.0003.vdb");
    expect_path("smoke.$F.vdb", 42, "smoke.42.vdb");
    expect_path("$F3/smoke.$F3.vdb", 5, "005/smoke.005.vdb"); /* every token */
    expect_path("smoke.####.vdb", -3, "smoke.-003.vdb");      /* the sign counts in the width */
    expect_path("$FPS/a.vdb", 3, "$FPS/a.vdb");
    char small[8];
    assert_false(haze_cli_frames_path("smoke.####.vdb", 1, small, sizeof small));
    assert_true(haze_cli_frames_path("a.##", 1, small, sizeof small));
    assert_string_equal(small, "a.01");
    assert_false(haze_cli_frames_path("a.###", 1, small, 5));
}

static void expect_frames(const char *list, const int *want, size_t n)
{
    haze_cli_frames frames;
    haze_error err = {0};
    assert_int_equal(haze_cli_frames_parse(list, &frames, &err), HAZE_OK);
    assert_int_equal(frames.count, n);
    for (size_t i = 0; i < n; ++i)
        assert_int_equal(frames.frame[i], want[i]);
    haze_cli_frames_free(&frames);
}

static void lists_read_as_users_type_them(void **state)
{
    (void)state;
    expect_frames("1-5", (int[]){1, 2, 3, 4, 5}, 5);
    expect_frames("1-10x3", (int[]){1, 4, 7, 10}, 4);
    expect_frames("1-11x3", (int[]){1, 4, 7, 10}, 4);
    expect_frames("1,5,9-12", (int[]){1, 5, 9, 10, 11, 12}, 6);
    expect_frames("7", (int[]){7}, 1);
    expect_frames("3,1-4,3", (int[]){3, 1, 2, 4}, 4); /* each frame once, at its first place */
    expect_frames("-2-1", (int[]){-2, -1, 0, 1}, 4);
    expect_frames("-5--3", (int[]){-5, -4, -3}, 3);
    haze_cli_frames frames;
    haze_error err = {0};
    assert_int_equal(haze_cli_frames_parse("1-1000000", &frames, &err), HAZE_OK);
    assert_int_equal(frames.count, 1000000);
    haze_cli_frames_free(&frames);
}

static void expect_bad_list(const char *list, const char *needle)
{
    haze_cli_frames frames;
    haze_error err = {0};
    assert_int_not_equal(haze_cli_frames_parse(list, &frames, &err), HAZE_OK);
    if (strstr(err.message, needle) == NULL)
        fail_msg("'%s': message '%s' lacks '%s'", list, err.message, needle);
    assert_null(frames.frame);
    assert_int_equal(frames.count, 0);
}

static void bad_lists_say_which_part(void **state)
{
    (void)state;
    expect_bad_list("", "is not a frame");
    expect_bad_list("a", "'a' is not a frame");
    expect_bad_list("1,,2", "is not a frame");
    expect_bad_list("1-", "'1-' is not a frame");
    expect_bad_list("1-5x0", "step at least 1");
    expect_bad_list("1-5x", "'1-5x'");
    expect_bad_list("1.5", "'1.5'");
    expect_bad_list("5-1", "'5-1': the range ends before it starts");
    expect_bad_list("1-2000000", "more than 1000000 frames");
    expect_bad_list("99999999999", "'99999999999'");
}

static void touch(scratch *s, const char *name)
{
    FILE *f = fopen(scratch_at(s, name), "wb");
    assert_non_null(f);
    fclose(f);
}

static void a_folder_lists_the_frames_a_pattern_formats_back(void **state)
{
    scratch *s = *state;
    const char *names[] = {"smoke.0001.vdb", "smoke.0010.vdb",  "smoke.0003.vdb", "smoke.12345.vdb",
                           "smoke.01.vdb",   "smoke.00003.vdb", "smoke.0002.exr", "smoke.x.vdb",
                           "other.0004.vdb", "smoke.7.vdb",     "smoke.12.vdb",   "smoke.012.vdb"};
    for (size_t i = 0; i < sizeof names / sizeof *names; ++i)
        touch(s, names[i]);
    haze_cli_frames frames;
    haze_error err = {0};
    char pattern[256];
    snprintf(pattern, sizeof pattern, "%s/smoke.####.vdb", s->dir);
    assert_int_equal(haze_cli_frames_find(pattern, &frames, &err), HAZE_OK);
    assert_int_equal(frames.count, 4);
    const int want[] = {1, 3, 10, 12345};
    for (size_t i = 0; i < 4; ++i)
        assert_int_equal(frames.frame[i], want[i]);
    haze_cli_frames_free(&frames);

    snprintf(pattern, sizeof pattern, "%s/smoke.$F.vdb", s->dir);
    assert_int_equal(haze_cli_frames_find(pattern, &frames, &err), HAZE_OK);
    assert_int_equal(frames.count, 3);
    assert_int_equal(frames.frame[0], 7);
    assert_int_equal(frames.frame[1], 12);
    assert_int_equal(frames.frame[2], 12345);
    haze_cli_frames_free(&frames);
}

static void a_pattern_that_matches_nothing_is_named(void **state)
{
    scratch *s = *state;
    haze_cli_frames frames;
    haze_error err = {0};
    char pattern[256];
    snprintf(pattern, sizeof pattern, "%s/fluid_####.vdb", s->dir);
    assert_int_equal(haze_cli_frames_find(pattern, &frames, &err), HAZE_ERR_NOT_FOUND);
    char want[320];
    snprintf(want, sizeof want, "%s: no file matches the pattern", pattern);
    assert_string_equal(err.message, want);
    snprintf(pattern, sizeof pattern, "%s/$F/fluid_####.vdb", s->dir);
    assert_int_not_equal(haze_cli_frames_find(pattern, &frames, &err), HAZE_OK);
    assert_non_null(strstr(err.message, "say which frames with --frames"));
    snprintf(pattern, sizeof pattern, "%s/nodir/fluid_####.vdb", s->dir);
    assert_int_equal(haze_cli_frames_find(pattern, &frames, &err), HAZE_ERR_IO);
    assert_non_null(strstr(err.message, "cannot list the folder"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(tokens_are_found_in_every_form),
        cmocka_unit_test(paths_are_padded_as_the_token_says),
        cmocka_unit_test(lists_read_as_users_type_them),
        cmocka_unit_test(bad_lists_say_which_part),
        cmocka_unit_test_setup_teardown(a_folder_lists_the_frames_a_pattern_formats_back,
                                        scratch_setup, scratch_teardown),
        cmocka_unit_test_setup_teardown(a_pattern_that_matches_nothing_is_named, scratch_setup,
                                        scratch_teardown),
    };
    return cmocka_run_group_tests_name("frames", tests, NULL, NULL);
}
