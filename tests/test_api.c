/* The public API as a user sees it: haze/haze.h alone is enough to call it, and it includes every
 * header in include/haze/ (a header left out of the umbrella fails here). */
#define _POSIX_C_SOURCE 200809L
#include "support/unit.h"

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "haze/haze.h"

static const char *g_include_dir;

static void umbrella_includes_every_public_header(void **state)
{
    (void)state;
    char path[1024];
    snprintf(path, sizeof path, "%s/haze/haze.h", g_include_dir);
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    static char umbrella[16384];
    const size_t n = fread(umbrella, 1, sizeof umbrella - 1, f);
    umbrella[n] = '\0';
    fclose(f);

    snprintf(path, sizeof path, "%s/haze", g_include_dir);
    DIR *dir = opendir(path);
    assert_non_null(dir);
    int headers = 0;
    for (struct dirent *e; (e = readdir(dir)) != NULL;) {
        const size_t len = strlen(e->d_name);
        if (len < 3 || strcmp(e->d_name + len - 2, ".h") != 0 || strcmp(e->d_name, "haze.h") == 0)
            continue;
        char line[300];
        snprintf(line, sizeof line, "#include \"haze/%s\"", e->d_name);
        if (strstr(umbrella, line) == NULL)
            fail_msg("haze/haze.h does not include haze/%s", e->d_name);
        ++headers;
    }
    closedir(dir);
    assert_true(headers >= 17); /* the API had 17 headers besides the umbrella */
}

/* A few calls through the umbrella alone, one per layer. */
static void umbrella_is_enough_to_call_the_api(void **state)
{
    (void)state;
    assert_string_equal(haze_status_name(HAZE_OK), "ok");
    assert_int_equal(haze_estimator_parse(haze_estimator_name(HAZE_ESTIMATOR_RATIO)),
                     HAZE_ESTIMATOR_RATIO);
    assert_int_equal(haze_model_parse("single_scatter"), HAZE_MODEL_SINGLE_SCATTER);
    haze_image *img = NULL;
    const char *names[] = {"R"};
    assert_int_equal(haze_image_create(2, 1, 1, names, &img, NULL), HAZE_OK);
    haze_image_destroy(img);
}

int main(int argc, char **argv)
{
    g_include_dir = argc > 1 ? argv[1] : "include";
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(umbrella_includes_every_public_header),
        cmocka_unit_test(umbrella_is_enough_to_call_the_api),
    };
    return cmocka_run_group_tests_name("api", tests, NULL, NULL);
}
