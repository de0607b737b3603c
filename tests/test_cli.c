/* The haze command as other tools see it: exit codes, one-line errors on stderr, `info --json`.
 * argv[1] is the haze binary, argv[2] the folder of generated volumes. */
#define _POSIX_C_SOURCE 200809L
#include "support/unit.h"

#include <cjson/cJSON.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "haze/exr.h"
#include "haze/image.h"
#include "haze/tree.h"
#include "haze_bridge.h"

static const char *g_haze;
static const char *g_volumes;
static const char *g_crashes; /* tests/fuzz/crashes: files that once hung OpenVDB */

typedef struct run_result {
    int code;
    char out[1 << 16];
    char err[1 << 12];
} run_result;

static void read_all(int fd, char *buf, size_t cap)
{
    size_t n = 0;
    ssize_t r;
    while (n + 1 < cap && (r = read(fd, buf + n, cap - 1 - n)) > 0)
        n += (size_t)r;
    buf[n] = '\0';
    /* Drain the rest so the child never blocks on a full pipe. */
    char sink[4096];
    while (read(fd, sink, sizeof sink) > 0) {
    }
}

static void run_argv(run_result *r, const char *const *args);

/* Runs haze with up to 4 arguments; stdout and stderr go to temporary files. */
static void run(run_result *r, const char *a1, const char *a2, const char *a3, const char *a4)
{
    const char *args[] = {a1, a2, a3, a4, NULL};
    run_argv(r, args);
}

/* Runs haze with a NULL-terminated argument list (at most 30). */
static void run_argv(run_result *r, const char *const *args)
{
    char out_path[] = "/tmp/haze_cli_outXXXXXX", err_path[] = "/tmp/haze_cli_errXXXXXX";
    const int fo = mkstemp(out_path), fe = mkstemp(err_path);
    assert_true(fo >= 0 && fe >= 0);
    const pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        dup2(fo, 1);
        dup2(fe, 2);
        const char *argv[32] = {g_haze};
        for (int i = 0; i < 30 && args[i]; ++i)
            argv[i + 1] = args[i];
        execv(g_haze, (char *const *)argv);
        _exit(127);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    r->code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    lseek(fo, 0, SEEK_SET);
    lseek(fe, 0, SEEK_SET);
    read_all(fo, r->out, sizeof r->out);
    read_all(fe, r->err, sizeof r->err);
    close(fo);
    close(fe);
    unlink(out_path);
    unlink(err_path);
}

static char *path_of(const char *name)
{
    static char buf[4][1024];
    static int slot = 0;
    slot = (slot + 1) % 4;
    snprintf(buf[slot], sizeof buf[slot], "%s/%s", g_volumes, name);
    return buf[slot];
}

/* Exit code 1, nothing on stdout, exactly one line on stderr: "haze: <file>: ...problem...". */
static void expect_cli_error(const char *file, const char *grid, const char *problem)
{
    static run_result r;
    if (grid)
        run(&r, "info", file, "--grid", grid);
    else
        run(&r, "info", file, NULL, NULL);
    assert_int_equal(r.code, 1);
    assert_string_equal(r.out, "");
    char prefix[1200];
    snprintf(prefix, sizeof prefix, "haze: %s: ", file);
    if (strncmp(r.err, prefix, strlen(prefix)) != 0)
        fail_msg("stderr '%s' does not start with '%s'", r.err, prefix);
    if (strstr(r.err, problem) == NULL)
        fail_msg("stderr '%s' does not say '%s'", r.err, problem);
    const char *nl = strchr(r.err, '\n');
    assert_non_null(nl);
    assert_int_equal(nl[1], '\0');
}

static void bad_files_fail_with_one_line(void **state)
{
    (void)state;
    char empty[1024], text[1024];
    snprintf(empty, sizeof empty, "%s", path_of("cli_empty.vdb"));
    snprintf(text, sizeof text, "%s", path_of("cli_text.vdb"));
    FILE *f = fopen(empty, "wb");
    fclose(f);
    f = fopen(text, "w");
    fputs("{\"not\": \"a vdb\"}\n", f);
    fclose(f);
    expect_cli_error(path_of("no_such.vdb"), NULL, "No such file or directory");
    expect_cli_error(g_volumes, NULL, "is a directory");
    expect_cli_error(empty, NULL, "file is empty");
    expect_cli_error(text, NULL, "not an OpenVDB file");
    expect_cli_error(path_of("truncated.vdb"), NULL, "truncated VDB file");
    expect_cli_error(path_of("multi.vdb"), "smoke", "no grid named 'smoke'");
    expect_cli_error(path_of("multi.vdb"), "velocity", "has type vec3s");
    expect_cli_error(path_of("vec3_only.vdb"), "velocity", "needs a scalar float or double grid");
    expect_cli_error(path_of("frustum.vdb"), "density", "non-affine transform");
    unlink(empty);
    unlink(text);
}

static void usage_errors_exit_2(void **state)
{
    (void)state;
    static run_result r;
    run(&r, NULL, NULL, NULL, NULL);
    assert_int_equal(r.code, 2);
    run(&r, "frobnicate", NULL, NULL, NULL);
    assert_int_equal(r.code, 2);
    assert_non_null(strstr(r.err, "unknown command 'frobnicate'"));
    run(&r, "info", NULL, NULL, NULL);
    assert_int_equal(r.code, 2);
    run(&r, "info", path_of("multi.vdb"), "--bogus", NULL);
    assert_int_equal(r.code, 2);
    assert_non_null(strstr(r.err, "unknown option '--bogus'"));
}

static double num(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!cJSON_IsNumber(v))
        fail_msg("key '%s' is missing or not a number", key);
    return v->valuedouble;
}

/* The JSON keys of the CLI contract, with the values of the haze tree the bridge builds. */
static void info_json_has_the_contract_keys(void **state)
{
    (void)state;
    static run_result r;
    const char *file = path_of("multi.vdb");
    /* The text form says what a vec3 grid is good for. */
    run(&r, "info", file, NULL, NULL);
    assert_int_equal(r.code, 0);
    assert_non_null(strstr(r.out, "a vec3 grid: haze reads it as a scene's volume.color_grid"));
    run(&r, "info", file, "--json", NULL);
    assert_int_equal(r.code, 0);
    cJSON *root = cJSON_Parse(r.out);
    assert_non_null(root);
    assert_string_equal(cJSON_GetObjectItemCaseSensitive(root, "file")->valuestring, file);
    const cJSON *grids = cJSON_GetObjectItemCaseSensitive(root, "grids");
    assert_int_equal(cJSON_GetArraySize(grids), 3);
    const char *keys[] = {
        "name",         "type",       "class",       "transform",    "active_voxels",
        "active_tiles", "leaf_nodes", "lower_nodes", "upper_nodes",  "index_bbox",
        "world_bbox",   "min",        "max",         "memory_bytes", "openvdb_memory_bytes"};
    for (int g = 0; g < 3; ++g)
        for (size_t k = 0; k < sizeof keys / sizeof keys[0]; ++k)
            if (!cJSON_HasObjectItem(cJSON_GetArrayItem(grids, g), keys[k]))
                fail_msg("grid %d has no key '%s'", g, keys[k]);
    const cJSON *d = cJSON_GetArrayItem(grids, 0);
    haze_tree *t = NULL;
    assert_int_equal(haze_vdb_load(file, "density", NULL, &t, NULL, NULL), HAZE_OK);
    assert_string_equal(cJSON_GetObjectItemCaseSensitive(d, "name")->valuestring, "density");
    assert_string_equal(cJSON_GetObjectItemCaseSensitive(d, "type")->valuestring, "float");
    assert_string_equal(cJSON_GetObjectItemCaseSensitive(d, "class")->valuestring, "fog volume");
    assert_true(num(d, "active_voxels") == (double)t->active_voxel_count);
    assert_true(num(d, "active_tiles") == (double)t->active_tile_count);
    assert_true(num(d, "leaf_nodes") == t->leaf_count);
    assert_true(num(d, "lower_nodes") == t->lower_count);
    assert_true(num(d, "upper_nodes") == t->upper_count);
    assert_true(num(d, "memory_bytes") == (double)haze_tree_memory_bytes(t));
    assert_true(num(d, "memory_bytes") < num(d, "openvdb_memory_bytes"));
    assert_float_equal(num(d, "min"), t->active_min, 1e-7);
    assert_float_equal(num(d, "max"), t->active_max, 1e-7);
    const cJSON *ib = cJSON_GetObjectItemCaseSensitive(d, "index_bbox");
    for (int a = 0; a < 3; ++a) {
        assert_int_equal(cJSON_GetArrayItem(cJSON_GetArrayItem(ib, 0), a)->valueint,
                         t->active_bbox.min[a]);
        assert_int_equal(cJSON_GetArrayItem(cJSON_GetArrayItem(ib, 1), a)->valueint,
                         t->active_bbox.max[a]);
    }
    haze_tree_destroy(t);
    /* The vec3 grid is described from OpenVDB's counts, and says haze made no tree of it. */
    const cJSON *v = cJSON_GetArrayItem(grids, 2);
    assert_string_equal(cJSON_GetObjectItemCaseSensitive(v, "type")->valuestring, "vec3s");
    assert_true(cJSON_IsFalse(cJSON_GetObjectItemCaseSensitive(v, "haze_tree")));
    assert_true(num(v, "active_voxels") == 256);
    assert_true(cJSON_IsNull(cJSON_GetObjectItemCaseSensitive(v, "memory_bytes")));
    cJSON_Delete(root);
}

/* The one convention for numbers JSON cannot hold: the strings "inf", "-inf", "nan", each bound on
 * its own (a finite min beside an infinite max stays a number), "nan" for both bounds of an
 * all-NaN grid; null only for what is not known. Every number-valued key of every grid is a
 * number, one of those strings, null, or an array of them. */
static bool numberish(const cJSON *v)
{
    if (cJSON_IsNumber(v) || cJSON_IsNull(v))
        return true;
    if (cJSON_IsString(v))
        return strcmp(v->valuestring, "inf") == 0 || strcmp(v->valuestring, "-inf") == 0 ||
               strcmp(v->valuestring, "nan") == 0;
    if (!cJSON_IsArray(v))
        return false;
    for (const cJSON *e = v->child; e != NULL; e = e->next)
        if (!numberish(e))
            return false;
    return true;
}

static void info_json_non_finite_numbers_are_strings(void **state)
{
    (void)state;
    static run_result r;
    run(&r, "info", path_of("nonfinite.vdb"), "--json", NULL);
    assert_int_equal(r.code, 0);
    cJSON *root = cJSON_Parse(r.out);
    assert_non_null(root);
    const struct {
        const char *grid, *min, *max, *background; /* NULL: a number, given in the next field */
        double min_v, max_v;
    } want[] = {
        {"all_nan", "nan", "nan", NULL, 0, 0},
        {"max_inf", NULL, "inf", NULL, 0.25, 0},
        {"min_ninf", "-inf", NULL, NULL, 0, 2.0},
        {"both_inf", "-inf", "inf", NULL, 0, 0},
        {"nan_background", NULL, NULL, "nan", 0.25, 2.0},
    };
    const cJSON *grids = cJSON_GetObjectItemCaseSensitive(root, "grids");
    assert_int_equal(cJSON_GetArraySize(grids), 5);
    for (size_t w = 0; w < sizeof want / sizeof want[0]; ++w) {
        const cJSON *g = NULL;
        for (const cJSON *e = grids->child; e != NULL; e = e->next)
            if (strcmp(cJSON_GetObjectItemCaseSensitive(e, "name")->valuestring, want[w].grid) == 0)
                g = e;
        assert_non_null(g);
        const char *keys[] = {"min", "max", "background"};
        const char *strs[] = {want[w].min, want[w].max, want[w].background};
        const double nums[] = {want[w].min_v, want[w].max_v, 0.0};
        for (int k = 0; k < 3; ++k) {
            const cJSON *v = cJSON_GetObjectItemCaseSensitive(g, keys[k]);
            if (strs[k] != NULL ? !(cJSON_IsString(v) && strcmp(v->valuestring, strs[k]) == 0)
                                : !(cJSON_IsNumber(v) && v->valuedouble == nums[k]))
                fail_msg("%s.%s: %s", want[w].grid, keys[k], cJSON_PrintUnformatted(v));
        }
        const char *number_keys[] = {"active_voxels",        "active_tiles", "leaf_nodes",
                                     "lower_nodes",          "upper_nodes",  "root_entries",
                                     "index_bbox",           "world_bbox",   "memory_bytes",
                                     "openvdb_memory_bytes", "read_s",       "convert_s"};
        for (size_t k = 0; k < sizeof number_keys / sizeof number_keys[0]; ++k)
            if (!numberish(cJSON_GetObjectItemCaseSensitive(g, number_keys[k])))
                fail_msg("%s.%s is not a number or inf/-inf/nan", want[w].grid, number_keys[k]);
        const cJSON *xf = cJSON_GetObjectItemCaseSensitive(g, "transform");
        assert_true(numberish(cJSON_GetObjectItemCaseSensitive(xf, "voxel_size")) &&
                    numberish(cJSON_GetObjectItemCaseSensitive(xf, "index_to_world")));
    }
    cJSON_Delete(root);
    /* The text form says the same. */
    run(&r, "info", path_of("nonfinite.vdb"), NULL, NULL);
    assert_non_null(strstr(r.out, "active values all nan (background 0)"));
    assert_non_null(strstr(r.out, "active values 0.25 .. inf (background 0)"));
    assert_non_null(strstr(r.out, "active values 0.25 .. 2 (background nan)"));
}

/* World bounds follow the full affine map: the rotated grid sits 1e5 units away. */
static void info_world_bbox_uses_the_transform(void **state)
{
    (void)state;
    static run_result r;
    run(&r, "info", path_of("rotated_far.vdb"), "--json", NULL);
    assert_int_equal(r.code, 0);
    cJSON *root = cJSON_Parse(r.out);
    const cJSON *g = cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(root, "grids"), 0);
    const cJSON *wb = cJSON_GetObjectItemCaseSensitive(g, "world_bbox");
    const double x0 = cJSON_GetArrayItem(cJSON_GetArrayItem(wb, 0), 0)->valuedouble;
    const double x1 = cJSON_GetArrayItem(cJSON_GetArrayItem(wb, 1), 0)->valuedouble;
    assert_true(x0 > 9.99e4 && x1 < 1.001e5 && x0 < x1);
    const cJSON *xf = cJSON_GetObjectItemCaseSensitive(g, "transform");
    const cJSON *vs = cJSON_GetObjectItemCaseSensitive(xf, "voxel_size");
    assert_float_equal(cJSON_GetArrayItem(vs, 0)->valuedouble, 0.5, 1e-12);
    assert_float_equal(cJSON_GetArrayItem(vs, 1)->valuedouble, 1.0, 1e-12);
    assert_float_equal(cJSON_GetArrayItem(vs, 2)->valuedouble, 2.0, 1e-12);
    cJSON_Delete(root);
    /* The text form names the same things. */
    run(&r, "info", path_of("rotated_far.vdb"), NULL, NULL);
    assert_int_equal(r.code, 0);
    assert_non_null(strstr(r.out, "voxel size 0.5 x 1 x 2"));
    assert_non_null(strstr(r.out, "memory        haze tree"));
}

static haze_image *read_exr(const char *path)
{
    haze_image *img = NULL;
    haze_error err = {0};
    if (haze_exr_read(path, &img, &err) != HAZE_OK)
        fail_msg("%s", err.message);
    return img;
}

/* The render command end to end: identical images for any thread count, sparse against dense,
 * the channels and header, --stats, --png. */
static void render_is_deterministic_and_sparse_equals_dense(void **state)
{
    (void)state;
    static run_result r;
    char vdb[1024], out1[1100], out2[1100], out3[1100], png[1100];
    snprintf(vdb, sizeof vdb, "%s", path_of("cloud.vdb"));
    snprintf(out1, sizeof out1, "%s", path_of("cli_render_1.exr"));
    snprintf(out2, sizeof out2, "%s", path_of("cli_render_2.exr"));
    snprintf(out3, sizeof out3, "%s", path_of("cli_render_dense.exr"));
    snprintf(png, sizeof png, "%s", path_of("cli_render.png"));
    /* The old look (emission-absorption), which casts no shadow rays. */
    const char *a1[] = {
        "render", vdb,       "-o",      out1,    "--res", "96x64",   "--threads",
        "1",      "--quiet", "--stats", "--png", png,     "--model", "emission_absorption",
        NULL};
    run_argv(&r, a1);
    if (r.code != 0)
        fail_msg("render failed: %s", r.err);
    /* --stats: one JSON line with the contract's keys. */
    cJSON *st = cJSON_Parse(r.err);
    assert_non_null(st);
    const char *keys[] = {"rays",      "samples",  "shadow_samples", "nodes_visited", "load_s",
                          "convert_s", "render_s", "write_s",        "peak_rss_bytes"};
    for (size_t k = 0; k < sizeof keys / sizeof keys[0]; ++k)
        if (!cJSON_IsNumber(cJSON_GetObjectItemCaseSensitive(st, keys[k])))
            fail_msg("--stats has no number '%s'", keys[k]);
    assert_true(num(st, "rays") == 96 * 64);
    assert_true(num(st, "shadow_samples") == 0);
    cJSON_Delete(st);
    const char *a2[] = {"render",
                        vdb,
                        "-o",
                        out2,
                        "--res",
                        "96x64",
                        "--threads",
                        "2",
                        "--quiet",
                        "--model",
                        "emission_absorption",
                        NULL};
    run_argv(&r, a2);
    assert_int_equal(r.code, 0);
    const char *a3[] = {"render",
                        vdb,
                        "-o",
                        out3,
                        "--res",
                        "96x64",
                        "--traversal",
                        "dense",
                        "--quiet",
                        "--model",
                        "emission_absorption",
                        NULL};
    run_argv(&r, a3);
    assert_int_equal(r.code, 0);
    haze_image *i1 = read_exr(out1), *i2 = read_exr(out2), *i3 = read_exr(out3);
    const char *names[] = {"R", "G", "B", "A", "Z"};
    float alpha = 0.0f;
    for (int c = 0; c < 5; ++c) {
        const float *p1 = haze_image_channel(i1, names[c]), *p2 = haze_image_channel(i2, names[c]),
                    *p3 = haze_image_channel(i3, names[c]);
        assert_non_null(p1);
        assert_memory_equal(p1, p2, 96 * 64 * sizeof(float));
        for (int i = 0; i < 96 * 64; ++i) {
            if (c < 4)
                assert_close(p1[i], p3[i], 1e-5);
            if (c == 3)
                alpha += p1[i];
        }
    }
    assert_true(alpha > 50.0f); /* the framed cloud fills part of the image */
    haze_attr at;
    assert_int_equal(haze_exr_read_attr(out1, "haze:estimator", &at, NULL), HAZE_OK);
    assert_non_null(strstr(at.v.s, "march"));
    assert_int_equal(haze_exr_read_attr(out1, "worldToCamera", &at, NULL), HAZE_OK);
    assert_int_equal(at.type, HAZE_ATTR_M44F);
    assert_int_equal(access(png, F_OK), 0);
    haze_image_destroy(i1);
    haze_image_destroy(i2);
    haze_image_destroy(i3);
    unlink(out1);
    unlink(out2);
    unlink(out3);
    unlink(png);
}

static void render_errors(void **state)
{
    (void)state;
    static run_result r;
    char vdb[1024];
    snprintf(vdb, sizeof vdb, "%s", path_of("cloud.vdb"));
    /* No output: usage, exit 2. */
    run(&r, "render", vdb, NULL, NULL);
    assert_int_equal(r.code, 2);
    const char *bad_est[] = {"render", vdb, "-o", "/tmp/haze_x.exr", "--estimator", "magic", NULL};
    run_argv(&r, bad_est);
    assert_int_equal(r.code, 2);
    assert_non_null(strstr(r.err, "--estimator 'magic'"));
    const char *bad_res[] = {"render", vdb, "-o", "/tmp/haze_x.exr", "--res", "0x10", NULL};
    run_argv(&r, bad_res);
    assert_int_equal(r.code, 2);
    /* A missing input, a non-VDB, an output in a missing directory: exit 1, one line. */
    const char *missing[] = {"render", "/nonexistent/a.vdb", "-o", "/tmp/haze_x.exr", NULL};
    run_argv(&r, missing);
    assert_int_equal(r.code, 1);
    assert_non_null(strstr(r.err, "haze: /nonexistent/a.vdb: No such file or directory"));
    const char *no_dir[] = {"render", vdb,   "-o",      "/nonexistent/out.exr",
                            "--res",  "8x8", "--quiet", NULL};
    run_argv(&r, no_dir);
    assert_int_equal(r.code, 1);
    assert_non_null(strstr(r.err, "/nonexistent/out.exr"));
    const char *vec[] = {"render", path_of("vec3_only.vdb"), "-o", "/tmp/haze_x.exr", NULL};
    run_argv(&r, vec);
    assert_int_equal(r.code, 1);
    assert_non_null(strstr(r.err, "no scalar (float or double) grid"));
    /* single_scatter on a .vdb is the default look, lit by its key light and sky. */
    const char *scatter[] = {"render",         vdb,       "-o",    "/tmp/haze_x.exr", "--model",
                             "single_scatter", "--quiet", "--res", "16x16",           NULL};
    run_argv(&r, scatter);
    assert_int_equal(r.code, 0);
    unlink("/tmp/haze_x.exr");
    /* transfer_function needs a transfer function, which only scene files give. */
    const char *tf[] = {"render",  vdb, "-o", "/tmp/haze_x.exr", "--model", "transfer_function",
                        "--quiet", NULL};
    run_argv(&r, tf);
    assert_int_equal(r.code, 1);
    assert_non_null(strstr(r.err, "--model transfer_function needs a transfer function"));
    /* Every new flag's bad value: usage error, exit 2, naming the flag and what it takes. */
    const char *const bad_flags[][3] = {
        {"--shadows", "traced", "marched or cached"},
        {"--shadow-estimator", "magic", "march, exact, ratio or reference"},
        {"--reference-subdivisions", "0", "a whole number from 1 to 256"},
        {"--light-cache-factor", "65", "a whole number from 1 to 64"},
        {"--shadow-step", "-1", "a number of voxels from 0.001 to 10000"},
        {"--scatter-step", "-2", "0 or a number of voxels from 0.001 to 10000"},
        {"--compositing", "sideways", "front_to_back or back_to_front"},
        {"--filter", "sinc", "trilinear, nearest or tricubic"},
        /* Work-setting knobs outside their sane ranges, refused before loading anything. */
        {"--step", "1e-30", "a number of voxels from 0.001 to 10000"},
        {"--shadow-step", "1e-9", "a number of voxels from 0.001 to 10000"},
        {"--res", "65536x65536", "at most 268435456 pixels"},
        {"--eye", "0,1e31,0", "magnitude at most 1e30"},
        {"--sigma", "1e300", "magnitude at most 1e30"},
    };
    for (size_t i = 0; i < sizeof bad_flags / sizeof bad_flags[0]; ++i) {
        const char *a[] = {"render",        vdb, "-o", "/tmp/haze_x.exr", bad_flags[i][0],
                           bad_flags[i][1], NULL};
        run_argv(&r, a);
        assert_int_equal(r.code, 2);
        if (strstr(r.err, bad_flags[i][0]) == NULL || strstr(r.err, bad_flags[i][2]) == NULL)
            fail_msg("%s %s: stderr '%s'", bad_flags[i][0], bad_flags[i][1], r.err);
    }
    assert_int_not_equal(access("/tmp/haze_x.exr", F_OK), 0);
}

/* A rotated, non-uniformly scaled grid 1e5 units from the origin renders (framed automatically),
 * the same through sparse and dense traversal, with no NaN. */
static void render_rotated_far_grid(void **state)
{
    (void)state;
    static run_result r;
    char vdb[1024], o1[1100], o2[1100];
    snprintf(vdb, sizeof vdb, "%s", path_of("rotated_far.vdb"));
    snprintf(o1, sizeof o1, "%s", path_of("cli_far_sparse.exr"));
    snprintf(o2, sizeof o2, "%s", path_of("cli_far_dense.exr"));
    /* --quality fixed: the budget counts a dense walk's extra work and could choose another step.
     */
    const char *a[] = {"render", vdb,       "-o",        o1,      "--res",
                       "64x48",  "--quiet", "--quality", "fixed", NULL};
    run_argv(&r, a);
    assert_int_equal(r.code, 0);
    const char *b[] = {"render",  vdb,           "-o",    o2,          "--res", "64x48",
                       "--quiet", "--traversal", "dense", "--quality", "fixed", NULL};
    run_argv(&r, b);
    assert_int_equal(r.code, 0);
    haze_image *s1 = read_exr(o1), *s2 = read_exr(o2);
    const float *a1 = haze_image_channel(s1, "A"), *a2 = haze_image_channel(s2, "A");
    float covered = 0.0f;
    for (int i = 0; i < 64 * 48; ++i) {
        assert_true(isfinite(a1[i]) && isfinite(haze_image_channel(s1, "Z")[i]));
        assert_close(a1[i], a2[i], 1e-5);
        covered += a1[i];
    }
    assert_true(covered > 20.0f);
    haze_image_destroy(s1);
    haze_image_destroy(s2);
    unlink(o1);
    unlink(o2);
}

/* A scene file: its volume resolved beside it, its settings used, flags on top. */
static void render_scene_files(void **state)
{
    (void)state;
    static run_result r;
    char scene[1100], out[1100], bad[1100];
    snprintf(scene, sizeof scene, "%s", path_of("cli_scene.json"));
    snprintf(out, sizeof out, "%s", path_of("cli_scene.exr"));
    snprintf(bad, sizeof bad, "%s", path_of("cli_scene_bad.json"));
    FILE *f = fopen(scene, "w");
    fputs("{\"volume\": {\"file\": \"cloud.vdb\", \"placement\": {\"translate\": [100, 0, 0]}},\n"
          " \"render\": {\"resolution\": [40, 30], \"spp\": 2}}\n",
          f);
    fclose(f);
    const char *a[] = {"render", scene, "-o", out, "--quiet", "--res", "48x32", "--stats", NULL};
    run_argv(&r, a);
    if (r.code != 0)
        fail_msg("scene render failed: %s", r.err);
    cJSON *st = cJSON_Parse(r.err);
    assert_non_null(st);
    assert_true(num(st, "rays") == 48 * 32 * 2); /* --res overrides, spp from the scene */
    cJSON_Delete(st);
    haze_image *img = read_exr(out);
    assert_int_equal(img->width, 48);
    float alpha = 0.0f;
    for (int i = 0; i < 48 * 32; ++i)
        alpha += haze_image_channel(img, "A")[i];
    assert_true(alpha > 10.0f); /* auto framing follows the placed volume */
    haze_image_destroy(img);
    unlink(out);
    f = fopen(bad, "w");
    fputs("{\"volume\": {\"file\": \"nowhere.vdb\"}}", f);
    fclose(f);
    const char *b[] = {"render", bad, "-o", out, NULL};
    run_argv(&r, b);
    assert_int_equal(r.code, 1);
    assert_non_null(strstr(r.err, "volume.file: 'nowhere.vdb'"));
    f = fopen(bad, "w");
    fputs("{\"volume\": {\"file\": \"cloud.vdb\"}, \"render\": {\"spp\": -1}}", f);
    fclose(f);
    run_argv(&r, b);
    assert_int_equal(r.code, 1);
    assert_non_null(strstr(r.err, "render.spp: expected"));
    assert_int_not_equal(access(out, F_OK), 0);
    unlink(scene);
    unlink(bad);
}

/* Renders names.vdb (48x32) with the given --grid, or the scene at `scene` when grid is NULL, and
 * returns the image's summed alpha; *img keeps the image. */
static float render_alpha(const char *grid, const char *scene, haze_image **img)
{
    static run_result r;
    char vdb[1024], out[1100];
    snprintf(vdb, sizeof vdb, "%s", path_of("names.vdb"));
    snprintf(out, sizeof out, "%s", path_of("cli_names.exr"));
    const char *with_grid[] = {"render", vdb,     "--grid", grid,      "-o",
                               out,      "--res", "48x32",  "--model", "emission_absorption",
                               NULL}; /* the old look */
    const char *from_scene[] = {"render", scene, "-o", out, "--res", "48x32", NULL};
    run_argv(&r, grid != NULL ? with_grid : from_scene);
    if (r.code != 0)
        fail_msg("render of %s failed: %s", grid != NULL ? grid : scene, r.err);
    *img = read_exr(out);
    unlink(out);
    float alpha = 0.0f;
    for (int i = 0; i < 48 * 32; ++i)
        alpha += haze_image_channel(*img, "A")[i];
    return alpha;
}

/* names.vdb: three grids named "density" (balls of radius 4, 6, 8 voxels with values 0.25, 0.5, 1)
 * and an unnamed one. Each is reachable as OpenVDB names it, and listed with its own values. */
static void grids_are_named_as_in_openvdb(void **state)
{
    (void)state;
    static run_result r;
    /* density[2] is four times as dense and twice as wide as density[0]: far more opaque. */
    haze_image *first, *third, *plain, *unnamed, *from_scene;
    const float a0 = render_alpha("density[0]", NULL, &first);
    const float a2 = render_alpha("density[2]", NULL, &third);
    assert_true(a0 > 1.0f && a2 > 4.0f * a0);
    render_alpha("density", NULL, &plain); /* a plain name is the first */
    assert_memory_equal(haze_image_channel(plain, "A"), haze_image_channel(first, "A"),
                        48 * 32 * sizeof(float));
    /* A scene names the unnamed grid as "", the CLI as "[0]". */
    char scene[1100];
    snprintf(scene, sizeof scene, "%s", path_of("cli_unnamed.json"));
    FILE *f = fopen(scene, "w");
    fputs("{\"volume\": {\"file\": \"names.vdb\", \"grid\": \"\"}}\n", f);
    fclose(f);
    const float au = render_alpha("[0]", NULL, &unnamed);
    assert_true(au > a2); /* value 2, radius 10 */
    assert_true(render_alpha(NULL, scene, &from_scene) == au);
    assert_memory_equal(haze_image_channel(from_scene, "A"), haze_image_channel(unnamed, "A"),
                        48 * 32 * sizeof(float));
    unlink(scene);
    haze_image_destroy(first);
    haze_image_destroy(third);
    haze_image_destroy(plain);
    haze_image_destroy(unnamed);
    haze_image_destroy(from_scene);

    /* One past the last: one line naming the file, the name and the count; exit 1. */
    char vdb[1024], out[1100];
    snprintf(vdb, sizeof vdb, "%s", path_of("names.vdb"));
    snprintf(out, sizeof out, "%s", path_of("cli_names.exr"));
    const char *past[] = {"render", vdb, "--grid", "density[3]", "-o", out, NULL};
    run_argv(&r, past);
    assert_int_equal(r.code, 1);
    assert_non_null(strstr(r.err, vdb));
    assert_non_null(strstr(r.err, "no grid 'density[3]': the file has 3 grids named 'density' "
                                  "(density[0] to density[2])"));
    assert_int_equal(strchr(r.err, '\n') - r.err + 1, (long)strlen(r.err));
    assert_int_not_equal(access(out, F_OK), 0);
    run(&r, "info", vdb, "--grid", "density[3]");
    assert_int_equal(r.code, 1);
    assert_non_null(strstr(r.err, "the file has 3 grids named 'density'"));

    /* info --json is JSON (OpenVDB's warnings once went to stdout) and lists each grid with its
     * own values: the three "density" grids with their index. */
    run(&r, "info", "--json", vdb, NULL);
    assert_int_equal(r.code, 0);
    cJSON *root = cJSON_Parse(r.out);
    assert_non_null(root);
    const cJSON *grids = cJSON_GetObjectItemCaseSensitive(root, "grids");
    assert_int_equal(cJSON_GetArraySize(grids), 4);
    const double voxels[] = {257, 925, 2109}, max[] = {0.25, 0.5, 1.0};
    int seen = 0;
    for (int g = 0; g < 4; ++g) {
        const cJSON *o = cJSON_GetArrayItem(grids, g);
        const char *name = cJSON_GetObjectItemCaseSensitive(o, "name")->valuestring;
        if (name[0] == '\0') {
            assert_null(cJSON_GetObjectItemCaseSensitive(o, "index"));
            assert_true(num(o, "active_voxels") == 4169 && num(o, "max") == 2.0);
            continue;
        }
        assert_string_equal(name, "density");
        const int index = (int)num(o, "index");
        assert_int_equal(index, seen++);
        assert_true(num(o, "active_voxels") == voxels[index] && num(o, "max") == max[index]);
    }
    assert_int_equal(seen, 3);
    cJSON_Delete(root);
    run(&r, "info", vdb, NULL, NULL);
    assert_int_equal(r.code, 0);
    assert_non_null(strstr(r.out, "grid 'density[1]'\n"));
    assert_string_equal(r.err, "");
}

/* A corrupt file from tests/fuzz/crashes: `haze info` gives one line with `problem`, exit 1, and
 * `haze render` fails the same way without writing an image. */
static void expect_corrupt_file(const char *name, const char *problem)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/%s", g_crashes, name);
    expect_cli_error(path, NULL, problem);
    static run_result r;
    const char *a[] = {"render", path, "-o", "/tmp/haze_corrupt.exr", "--quiet", NULL};
    run_argv(&r, a);
    assert_int_equal(r.code, 1);
    if (strstr(r.err, problem) == NULL)
        fail_msg("render %s: stderr '%s' does not say '%s'", name, r.err, problem);
    assert_int_not_equal(access("/tmp/haze_corrupt.exr", F_OK), 0);
}

/* Files whose grid metadata, root tile or delayed-load leaf counts are garbage, or whose typed
 * metadata's size field disagrees with its type (they made OpenVDB 10 loop for minutes, zero 3 GB
 * for an 18 KB file, or read a 1.7 GB name): one line, exit 1, at once, for info and render
 * alike. A stream archive without grid offsets (here a flipped flag byte) is refused by name. */
static void corrupt_counts_fail_with_one_line(void **state)
{
    (void)state;
    if (g_crashes == NULL)
        skip();
    const char *files[] = {"timeout-grid-metadata-count.vdb", "timeout-root-tile-count.vdb",
                           "slow-delayedload-count.vdb", "slow-metadata-size-mismatch.vdb"};
    for (int i = 0; i < 4; ++i)
        expect_corrupt_file(files[i], "corrupt VDB file: the metadata or topology counts of grid");
    expect_corrupt_file("slow-no-grid-offsets.vdb", "VDB stream archive without grid offsets");
}

/* Files whose voxel data claims chunks larger than the nodes they fill (OpenVDB 10 reads such an
 * uncompressed chunk into the node's buffer before checking its size: heap corruption, an abort
 * in the release build; or a Blosc frame stating a 28 GB size it allocates), found by
 * tests/fuzz: one line, exit 1, for info and render alike, no image. */
static void corrupt_chunks_fail_with_one_line(void **state)
{
    (void)state;
    if (g_crashes == NULL)
        skip();
    const char *files[] = {"overflow-raw-zip-chunk.vdb", "overflow-raw-blosc-half-chunk.vdb",
                           "overflow-raw-zip-half-chunk.vdb", "oom-blosc-frame-size.vdb"};
    for (int i = 0; i < 4; ++i)
        expect_corrupt_file(files[i],
                            "corrupt VDB file: a chunk of grid 'density' does not fit the node it "
                            "fills");
}

/* Renders args (NULL-terminated, after "render" ... "-o" out) and returns the --stats object. */
static cJSON *render_stats(const char *input, const char *const *extra)
{
    static run_result r;
    const char *a[32] = {"render",  input,     "-o",        path_of("cli_work.exr"),
                         "--quiet", "--stats", "--threads", "1"};
    int n = 8;
    for (int i = 0; extra[i] && n < 30; ++i)
        a[n++] = extra[i];
    a[n] = NULL;
    run_argv(&r, a);
    if (r.code != 0)
        fail_msg("render %s failed: %s", input, r.err);
    cJSON *st = cJSON_Parse(r.err);
    assert_non_null(st);
    return st;
}

/* What a scene does not use costs nothing: no shadow rays without lights, no temperature lookups
 * without a temperature grid, and a file's other grids are never read (peak memory). */
static void unused_work_is_zero(void **state)
{
    (void)state;
    char scene[1100];
    const char *none[] = {"--res", "48x48", NULL};
    const char *unlit[] = {"--res", "48x48", "--model", "emission_absorption", NULL};
    cJSON *st = render_stats(path_of("cloud.vdb"), unlit);
    assert_true(num(st, "shadow_samples") == 0.0);
    assert_true(num(st, "shadow_rays") == 0.0);
    assert_true(num(st, "temperature_lookups") == 0.0);
    assert_true(num(st, "light_cache_lookups") == 0.0);
    cJSON_Delete(st);
    /* fire.vdb with and without its temperature grid. */
    snprintf(scene, sizeof scene, "%s", path_of("cli_fire.json"));
    FILE *f = fopen(scene, "w");
    fputs("{\"volume\": {\"file\": \"fire.vdb\", \"temperature_grid\": \"temperature\"},\n"
          " \"material\": {\"model\": \"emission_absorption\", \"fire\": {\"intensity\": 1}}}\n",
          f);
    fclose(f);
    st = render_stats(scene, none);
    assert_true(num(st, "temperature_lookups") > 0.0);
    assert_true(num(st, "shadow_samples") == 0.0);
    cJSON_Delete(st);
    st = render_stats(path_of("fire.vdb"), unlit);
    assert_true(num(st, "temperature_lookups") == 0.0);
    assert_true(num(st, "emission_lookups") == 0.0);
    cJSON_Delete(st);
    /* An emission grid (here the temperature grid read as plain emission strength). */
    f = fopen(scene, "w");
    fputs("{\"volume\": {\"file\": \"fire.vdb\", \"emission_grid\": \"temperature\"},\n"
          " \"material\": {\"model\": \"emission_absorption\", \"emission\": [1, 0.5, 0.2],\n"
          "              \"emission_scale\": 1e-3}}\n",
          f);
    fclose(f);
    st = render_stats(scene, none);
    assert_true(num(st, "emission_lookups") > 0.0);
    assert_true(num(st, "temperature_lookups") == 0.0);
    cJSON_Delete(st);
    {
        haze_image *img = read_exr(path_of("cli_work.exr"));
        double r = 0.0, b = 0.0;
        for (int i = 0; i < img->width * img->height; ++i) {
            r += (double)haze_image_channel(img, "R")[i];
            b += (double)haze_image_channel(img, "B")[i];
        }
        assert_true(r > 0.0 && r > 4.0 * b); /* the emission color, [1, 0.5, 0.2] */
        haze_image_destroy(img);
    }
    /* A color grid tints the plume's scattering; the plume alone never looks it up. */
    f = fopen(scene, "w");
    fputs("{\"volume\": {\"file\": \"plume.vdb\", \"color_grid\": \"Cd\"},\n"
          " \"material\": {\"model\": \"single_scatter\", \"emission\": [0, 0, 0]},\n"
          " \"lights\": [{\"type\": \"ambient\"}]}\n",
          f);
    fclose(f);
    double tinted[3] = {0.0, 0.0, 0.0}, plain[3] = {0.0, 0.0, 0.0};
    for (int pass = 0; pass < 2; ++pass) {
        st = render_stats(pass == 0 ? scene : path_of("plume.vdb"), pass == 0 ? none : unlit);
        if (pass == 0)
            assert_true(num(st, "color_lookups") > 0.0);
        else
            assert_true(num(st, "color_lookups") == 0.0);
        cJSON_Delete(st);
        haze_image *img = read_exr(path_of("cli_work.exr"));
        const char *ch[3] = {"R", "G", "B"};
        for (int c = 0; c < 3; ++c)
            for (int i = 0; i < img->width * img->height; ++i)
                (pass == 0 ? tinted : plain)[c] += (double)haze_image_channel(img, ch[c])[i];
        haze_image_destroy(img);
    }
    /* Grey without the color grid; with it, between the two tints (orange and blue-grey). */
    assert_true(fabs(plain[0] - plain[2]) <= 1e-6 * plain[0]);
    assert_true(tinted[0] > 0.0 && tinted[2] > 0.0 && fabs(tinted[0] / tinted[2] - 1.0) > 0.02);
    /* A scalar grid is no color grid: one line naming the file, exit 1, no image. */
    f = fopen(scene, "w");
    fputs("{\"volume\": {\"file\": \"plume.vdb\", \"color_grid\": \"density\"}}\n", f);
    fclose(f);
    {
        static run_result rr;
        const char *a[] = {"render", scene, "-o", path_of("cli_color.exr"), "--quiet", NULL};
        run_argv(&rr, a);
        assert_int_equal(rr.code, 1);
        assert_non_null(strstr(rr.err, "plume.vdb: grid 'density' has type float; a color grid "
                                       "must be vec3s or vec3d"));
        const char *nl = strchr(rr.err, '\n');
        assert_true(nl != NULL && nl[1] == '\0'); /* one line */
        assert_int_not_equal(access(path_of("cli_color.exr"), F_OK), 0);
    }
    /* Lights: shadow rays, or none at all with the cache. */
    f = fopen(scene, "w");
    fputs("{\"volume\": {\"file\": \"cloud.vdb\"},\n"
          " \"material\": {\"model\": \"single_scatter\", \"emission\": [0, 0, 0]},\n"
          " \"lights\": [{\"type\": \"directional\", \"direction\": [1, -1, 0]}]}\n",
          f);
    fclose(f);
    const char *fixed[] = {"--res", "48x48", "--quality", "fixed", NULL}; /* marched shadows */
    st = render_stats(scene, fixed);
    assert_true(num(st, "shadow_samples") > 0.0);
    assert_true(num(st, "light_cache_lookups") == 0.0);
    cJSON_Delete(st);
    /* exact lights the ray at every quadrature node; with --scatter-step on a lattice: fewer
     * shadow samples, the same alpha, and the step in the header. */
    const char *exact_nodes[] = {"--res",          "48x48", "--estimator", "exact",
                                 "--scatter-step", "0",     NULL};
    const char *exact_step[] = {"--res",          "48x48", "--estimator", "exact",
                                "--scatter-step", "2",     NULL};
    st = render_stats(scene, exact_nodes);
    const double nodes_shadow = num(st, "shadow_samples"), nodes_rays = num(st, "shadow_rays");
    cJSON_Delete(st);
    haze_image *at_nodes = read_exr(path_of("cli_work.exr"));
    st = render_stats(scene, exact_step);
    assert_true(num(st, "shadow_samples") > 0.0 && num(st, "shadow_samples") < 0.8 * nodes_shadow);
    assert_true(num(st, "shadow_rays") > 0.0 && num(st, "shadow_rays") < 0.8 * nodes_rays);
    cJSON_Delete(st);
    haze_image *on_lattice = read_exr(path_of("cli_work.exr"));
    assert_memory_equal(haze_image_channel(at_nodes, "A"), haze_image_channel(on_lattice, "A"),
                        48 * 48 * sizeof(float));
    haze_image_destroy(at_nodes);
    haze_image_destroy(on_lattice);
    {
        haze_attr at;
        assert_int_equal(haze_exr_read_attr(path_of("cli_work.exr"), "haze:estimator", &at, NULL),
                         HAZE_OK);
        assert_non_null(strstr(at.v.s, "scatter_step_voxels=2"));
    }
    const char *cached[] = {"--res", "48x48", "--shadows", "cached", NULL};
    st = render_stats(scene, cached);
    assert_true(num(st, "light_cache_lookups") > 0.0);
    cJSON_Delete(st);
    unlink(scene);
    /* Peak memory: the density grid of a four-grid file against the same grid alone. */
    const char *dens[] = {"--res", "64x64", "--grid", "density", NULL};
    st = render_stats(path_of("multi_big.vdb"), dens);
    const double multi = num(st, "peak_rss_bytes");
    cJSON_Delete(st);
    st = render_stats(path_of("density_only.vdb"), dens);
    const double alone = num(st, "peak_rss_bytes");
    cJSON_Delete(st);
    print_message("peak RSS: multi_big %.1f MB, density_only %.1f MB (%+.1f%%)\n", multi / 1e6,
                  alone / 1e6, (multi / alone - 1.0) * 100.0);
    assert_true(multi <= 1.10 * alone);
}

/* Every estimator renders through the CLI and names itself in the EXR header. */
static void estimators_and_header(void **state)
{
    (void)state;
    const char *names[] = {"march", "exact", "ratio", "reference"};
    for (int e = 0; e < 4; ++e) {
        const char *extra[] = {"--res", "32x32", "--estimator", names[e], NULL};
        cJSON *st = render_stats(path_of("cloud.vdb"), extra);
        assert_string_equal(cJSON_GetObjectItem(st, "estimator")->valuestring, names[e]);
        cJSON_Delete(st);
        haze_attr at;
        haze_error err = {0};
        assert_int_equal(haze_exr_read_attr(path_of("cli_work.exr"), "haze:estimator", &at, &err),
                         HAZE_OK);
        assert_true(strncmp(at.v.s, names[e], strlen(names[e])) == 0);
    }
    static run_result r;
    const char *bad[] = {
        "render", path_of("cloud.vdb"), "-o", path_of("cli_work.exr"), "--estimator", "magic",
        NULL};
    run_argv(&r, bad);
    assert_int_equal(r.code, 2);
    assert_non_null(strstr(r.err, "march, exact, ratio or reference"));
    unlink(path_of("cli_work.exr"));
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: test_cli HAZE_BINARY VOLUME_DIR [FUZZ_CRASH_DIR]\n");
        return 2;
    }
    g_haze = argv[1];
    g_volumes = argv[2];
    g_crashes = argc > 3 ? argv[3] : NULL;
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(bad_files_fail_with_one_line),
        cmocka_unit_test(usage_errors_exit_2),
        cmocka_unit_test(info_json_has_the_contract_keys),
        cmocka_unit_test(info_json_non_finite_numbers_are_strings),
        cmocka_unit_test(info_world_bbox_uses_the_transform),
        cmocka_unit_test(render_is_deterministic_and_sparse_equals_dense),
        cmocka_unit_test(render_errors),
        cmocka_unit_test(render_scene_files),
        cmocka_unit_test(render_rotated_far_grid),
        cmocka_unit_test(grids_are_named_as_in_openvdb),
        cmocka_unit_test(unused_work_is_zero),
        cmocka_unit_test(corrupt_counts_fail_with_one_line),
        cmocka_unit_test(corrupt_chunks_fail_with_one_line),
        cmocka_unit_test(estimators_and_header),
    };
    return cmocka_run_group_tests_name("cli", tests, NULL, NULL);
}
