/* What haze render writes, and what it never touches: no device, FIFO or directory replaced, a
 * symlink written through, no input overwritten, no two outputs on one file, an unwritable place
 * or a failing --png refused before the render with no EXR written, and signals that remove the
 * temporaries and exit 128 + the signal. argv[1] is the haze binary, argv[2] the folder of
 * generated volumes. Each test works in a fresh folder under /tmp. */
#define _DEFAULT_SOURCE /* mknod, makedev, usleep */
#include "support/scratch.h"
#include "support/unit.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "haze/exr.h"
#include "haze/image.h"

static const char *g_haze;
static const char *g_volumes;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

/* Starts haze in s->dir with the NULL-terminated args (at most 30); stderr goes to a file. */
static pid_t start(scratch *s, const char *const *args)
{
    char err_path[128];
    snprintf(err_path, sizeof err_path, "%s.stderr", s->dir);
    const pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        const int fe = open(err_path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
        const int fn = open("/dev/null", O_WRONLY);
        if (fe < 0 || fn < 0 || chdir(s->dir) != 0)
            _exit(127);
        dup2(fn, 1);
        dup2(fe, 2);
        /* As from an interactive shell, whatever ran the test (a background job ignores SIGINT). */
        signal(SIGINT, SIG_DFL);
        signal(SIGTERM, SIG_DFL);
        signal(SIGHUP, SIG_DFL);
        const char *argv[32] = {g_haze};
        for (int i = 0; i < 30 && args[i]; ++i)
            argv[i + 1] = args[i];
        execv(g_haze, (char *const *)argv);
        _exit(127);
    }
    return pid;
}

/* Waits up to timeout_s for pid (then kills it and fails); reads its stderr into s->err and
 * returns the wait status. */
static int finish(scratch *s, pid_t pid, double timeout_s)
{
    int status = 0;
    const double t0 = now_s();
    while (waitpid(pid, &status, WNOHANG) == 0) {
        if (now_s() - t0 > timeout_s) {
            kill(pid, SIGKILL);
            waitpid(pid, &status, 0);
            fail_msg("haze still ran after %.1f s", timeout_s);
        }
        usleep(5000);
    }
    char err_path[128];
    snprintf(err_path, sizeof err_path, "%s.stderr", s->dir);
    FILE *f = fopen(err_path, "rb");
    assert_non_null(f);
    const size_t n = fread(s->err, 1, sizeof s->err - 1, f);
    s->err[n] = '\0';
    fclose(f);
    unlink(err_path);
    return status;
}

/* A guard against a hang, not a time limit: a loaded CI machine under ASan is slow. */
#define HANG_S 120.0

/* Runs haze to the end (killed after HANG_S) and returns its exit code. */
static int run(scratch *s, const char *const *args)
{
    const int status = finish(s, start(s, args), HANG_S);
    if (!WIFEXITED(status))
        fail_msg("haze was killed by signal %d", WTERMSIG(status));
    return WEXITSTATUS(status);
}

/* Exit code 1 and exactly one line, "haze: <file>: ...<problem>...". */
static void expect_refusal(scratch *s, const char *const *args, const char *file,
                           const char *problem)
{
    const int code = run(s, args);
    char prefix[300];
    snprintf(prefix, sizeof prefix, "haze: %s: ", file);
    if (code != 1 || strncmp(s->err, prefix, strlen(prefix)) != 0 ||
        strstr(s->err, problem) == NULL || strchr(s->err, '\n') != s->err + strlen(s->err) - 1)
        fail_msg("exit %d, stderr '%s'; expected exit 1 and '%s...%s'", code, s->err, prefix,
                 problem);
}

/* Entries of dir whose names hold ".tmp": leftover temporaries. */
static int temporaries_in(const char *dir)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    int n = 0;
    for (struct dirent *e; (e = readdir(d)) != NULL;)
        n += strstr(e->d_name, ".tmp") != NULL;
    closedir(d);
    return n;
}

static bool exists(const char *path)
{
    struct stat st;
    return lstat(path, &st) == 0;
}

static void copy_file(const char *from, const char *to)
{
    FILE *in = fopen(from, "rb"), *out = fopen(to, "wb");
    assert_true(in != NULL && out != NULL);
    char buf[1 << 16];
    for (size_t n; (n = fread(buf, 1, sizeof buf, in)) > 0;)
        assert_int_equal(fwrite(buf, 1, n, out), n);
    fclose(in);
    assert_int_equal(fclose(out), 0);
}

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    assert_int_equal(fclose(f), 0);
}

/* Copies the generated cloud into the scratch folder as copy.vdb. */
static void copy_cloud(scratch *s)
{
    char cloud[1024];
    snprintf(cloud, sizeof cloud, "%s/cloud.vdb", g_volumes);
    copy_file(cloud, scratch_at(s, "copy.vdb"));
}

static void refuses_what_is_not_a_regular_file(void **state)
{
    scratch *s = *state;
    copy_cloud(s);
    assert_int_equal(mkfifo(scratch_at(s, "fifo"), 0600), 0);
    assert_int_equal(mkdir(scratch_at(s, "dir"), 0700), 0);
    const char *fifo[] = {"render", "copy.vdb", "-o", "fifo", "--res", "8x8", "--quiet", NULL};
    expect_refusal(s, fifo, "fifo", "is a FIFO, not a regular file; refusing to replace it");
    const char *dir[] = {"render", "copy.vdb", "-o", "dir", "--res", "8x8", "--quiet", NULL};
    expect_refusal(s, dir, "dir", "cannot create file: Is a directory");
    /* A device node: a copy of /dev/null (only root may make one). Not /dev/null itself: were
     * the refusal ever lost, the test would replace the system's. */
    if (mknod(scratch_at(s, "null"), S_IFCHR | 0600, makedev(1, 3)) == 0) {
        const char *dev[] = {"render", "copy.vdb", "-o", "null", "--res", "8x8", "--quiet", NULL};
        expect_refusal(s, dev, "null", "is a character device, not a regular file");
        struct stat st;
        assert_int_equal(lstat(scratch_at(s, "null"), &st), 0);
        assert_true(S_ISCHR(st.st_mode));
    }
    /* A symlink that leads back to itself. */
    assert_int_equal(symlink("loop", scratch_at(s, "loop")), 0);
    const char *loop[] = {"render", "copy.vdb", "-o", "loop", "--res", "8x8", "--quiet", NULL};
    expect_refusal(s, loop, "loop", "cannot create file: Too many levels of symbolic links");
    /* The same through --png, and through a symlink to the FIFO. */
    assert_int_equal(symlink("fifo", scratch_at(s, "to_fifo.png")), 0);
    const char *png[] = {"render",      "copy.vdb", "-o",  "a.exr",   "--png",
                         "to_fifo.png", "--res",    "8x8", "--quiet", NULL};
    expect_refusal(s, png, "to_fifo.png", "is a FIFO");
    struct stat st;
    assert_int_equal(lstat(scratch_at(s, "fifo"), &st), 0);
    assert_true(S_ISFIFO(st.st_mode));
    assert_false(exists(scratch_at(s, "a.exr")));
    assert_int_equal(temporaries_in(s->dir), 0);
}

/* As cp does: the file the link points to becomes the EXR, in its own folder; the link stays. */
static void writes_through_symlinks(void **state)
{
    scratch *s = *state;
    copy_cloud(s);
    assert_int_equal(mkdir(scratch_at(s, "sub"), 0700), 0);
    write_text(scratch_at(s, "sub/old.exr"), "not an image yet\n");
    assert_int_equal(symlink("sub/old.exr", scratch_at(s, "link.exr")), 0);
    assert_int_equal(symlink("sub/new.exr", scratch_at(s, "dangling.exr")), 0);
    const char *a[] = {"render",       "copy.vdb", "-o",   "link.exr", "--png",
                       "dangling.exr", "--res",    "16x8", "--quiet",  NULL};
    if (run(s, a) != 0)
        fail_msg("render through links failed: %s", s->err);
    char text[64];
    ssize_t n = readlink(scratch_at(s, "link.exr"), text, sizeof text - 1);
    assert_true(n > 0);
    text[n] = '\0';
    assert_string_equal(text, "sub/old.exr");
    n = readlink(scratch_at(s, "dangling.exr"), text, sizeof text - 1);
    assert_true(n > 0);
    text[n] = '\0';
    assert_string_equal(text, "sub/new.exr");
    haze_image *img = NULL;
    assert_int_equal(haze_exr_read(scratch_at(s, "sub/old.exr"), &img, NULL), HAZE_OK);
    assert_int_equal(img->width, 16);
    haze_image_destroy(img);
    unsigned char sig[8] = {0};
    FILE *f = fopen(scratch_at(s, "sub/new.exr"), "rb");
    assert_non_null(f);
    assert_int_equal(fread(sig, 1, 8, f), 8);
    fclose(f);
    assert_memory_equal(sig, "\x89PNG\r\n\x1a\n", 8);
    assert_int_equal(temporaries_in(s->dir), 0);
    assert_int_equal(temporaries_in(scratch_at(s, "sub")), 0);
}

/* Inputs are compared as files (device and inode), not as names. */
static void never_overwrites_an_input(void **state)
{
    scratch *s = *state;
    copy_cloud(s);
    struct stat before;
    assert_int_equal(stat(scratch_at(s, "copy.vdb"), &before), 0);
    const char *vdb[] = {"render", "copy.vdb", "-o", "./copy.vdb", "--res", "8x8", "--quiet", NULL};
    expect_refusal(s, vdb, "./copy.vdb", "is the input of the render (copy.vdb)");
    assert_int_equal(link(scratch_at(s, "copy.vdb"), scratch_at(s, "hard.exr")), 0);
    const char *hard[] = {"render",   "copy.vdb", "-o",  "a.exr",   "--png",
                          "hard.exr", "--res",    "8x8", "--quiet", NULL};
    expect_refusal(s, hard, "hard.exr", "is the input of the render");
    write_text(scratch_at(s, "s.json"), "{\"volume\": {\"file\": \"copy.vdb\"}}\n");
    const char *scene[] = {"render", "s.json", "-o", "s.json", "--res", "8x8", "--quiet", NULL};
    expect_refusal(s, scene, "s.json", "is the input of the render");
    const char *vol[] = {"render", "s.json", "-o", "copy.vdb", "--res", "8x8", "--quiet", NULL};
    expect_refusal(s, vol, "copy.vdb", "is the volume the scene reads");
    struct stat after;
    assert_int_equal(stat(scratch_at(s, "copy.vdb"), &after), 0);
    assert_true(after.st_ino == before.st_ino && after.st_size == before.st_size &&
                after.st_mtime == before.st_mtime);
    assert_false(exists(scratch_at(s, "a.exr")));
    assert_int_equal(temporaries_in(s->dir), 0);
}

static void refuses_two_outputs_on_one_file(void **state)
{
    scratch *s = *state;
    copy_cloud(s);
    const char *same[] = {"render", "copy.vdb", "-o",  "x.exr",   "--png",
                          "x.exr",  "--res",    "8x8", "--quiet", NULL};
    expect_refusal(s, same, "x.exr", "--png names the same file as -o x.exr");
    assert_int_equal(symlink("x.exr", scratch_at(s, "y.png")), 0);
    const char *link[] = {"render", "copy.vdb", "-o",  "./x.exr", "--png",
                          "y.png",  "--res",    "8x8", "--quiet", NULL};
    expect_refusal(s, link, "y.png", "--png names the same file as -o ./x.exr");
    assert_false(exists(scratch_at(s, "x.exr")));
    assert_int_equal(temporaries_in(s->dir), 0);
}

/* A render that takes seconds: the refusals below must come before it, in well under one. */
#define SLOW_RENDER "--res", "2000x2000", "--step", "0.02", "--quality", "fixed", "--quiet"

/* The same render refused by the work bound: an output refused for its place, not for the work,
 * was refused before the work estimate, which comes before the render (no clock involved). */
#define REFUSED_RENDER SLOW_RENDER, "--max-work", "1"

static void unwritable_places_fail_before_the_render(void **state)
{
    scratch *s = *state;
    copy_cloud(s);
    const char *nodir[] = {"render", "copy.vdb", "-o", "nodir/a.exr", REFUSED_RENDER, NULL};
    expect_refusal(s, nodir, "nodir/a.exr", "cannot create file: No such file or directory");
    /* A failing --png writes no EXR either. */
    const char *png[] = {"render", "copy.vdb",    "-o",           "a.exr",
                         "--png",  "nodir/a.png", REFUSED_RENDER, NULL};
    expect_refusal(s, png, "nodir/a.png", "cannot create file: No such file or directory");
    assert_false(exists(scratch_at(s, "a.exr")));
    assert_int_equal(temporaries_in(s->dir), 0);
}

/* Polls (up to 3 s) until dir holds n temporaries. */
static bool wait_for_temporaries(const char *dir, int n)
{
    for (const double t0 = now_s(); now_s() - t0 < 3.0; usleep(5000))
        if (temporaries_in(dir) >= n)
            return true;
    return false;
}

/* The PNG's place turns into a directory during the render: neither file is written. */
static void a_set_of_outputs_is_all_or_nothing(void **state)
{
    scratch *s = *state;
    copy_cloud(s);
    const char *a[] = {"render",  "copy.vdb", "-o",   "a.exr",     "--png", "a.png",   "--res",
                       "200x150", "--step",   "0.05", "--quality", "fixed", "--quiet", NULL};
    const pid_t pid = start(s, a);
    const bool early = wait_for_temporaries(s->dir, 2);
    const int made = mkdir(scratch_at(s, "a.png"), 0700);
    const int status = finish(s, pid, HANG_S);
    assert_true(early); /* the temporaries exist before the render */
    assert_int_equal(made, 0);
    assert_true(WIFEXITED(status) && WEXITSTATUS(status) == 1);
    if (strstr(s->err, "haze: a.png: cannot create file: Is a directory") != s->err)
        fail_msg("stderr '%s'", s->err);
    assert_false(exists(scratch_at(s, "a.exr")));
    assert_int_equal(temporaries_in(s->dir), 0);
}

/* SIGTERM, SIGINT and SIGHUP during the render: exit 128 + signal, no temporaries, no output. */
static void signals_remove_the_temporaries(void **state)
{
    scratch *s = *state;
    copy_cloud(s);
    const int sigs[] = {SIGTERM, SIGINT, SIGHUP};
    for (int k = 0; k < 3; ++k) {
        const char *a[] = {"render", "copy.vdb", "-o",        "big.exr",
                           "--png",  "big.png",  SLOW_RENDER, NULL};
        const pid_t pid = start(s, a);
        const bool early = wait_for_temporaries(s->dir, 2);
        usleep(500000); /* well into the load and render */
        kill(pid, sigs[k]);
        const int status = finish(s, pid, HANG_S);
        assert_true(early);
        if (!WIFEXITED(status) || WEXITSTATUS(status) != 128 + sigs[k])
            fail_msg("signal %d: %s %d, expected exit %d", sigs[k],
                     WIFEXITED(status) ? "exit" : "killed by",
                     WIFEXITED(status) ? WEXITSTATUS(status) : WTERMSIG(status), 128 + sigs[k]);
        assert_int_equal(temporaries_in(s->dir), 0);
        assert_false(exists(scratch_at(s, "big.exr")));
        assert_false(exists(scratch_at(s, "big.png")));
    }
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: test_outputs HAZE VOLUME_DIR\n");
        return 2;
    }
    g_haze = argv[1];
    g_volumes = argv[2];
#define SCRATCH(f) cmocka_unit_test_setup_teardown(f, scratch_setup, scratch_teardown)
    const struct CMUnitTest tests[] = {
        SCRATCH(refuses_what_is_not_a_regular_file),
        SCRATCH(writes_through_symlinks),
        SCRATCH(never_overwrites_an_input),
        SCRATCH(refuses_two_outputs_on_one_file),
        SCRATCH(unwritable_places_fail_before_the_render),
        SCRATCH(a_set_of_outputs_is_all_or_nothing),
        SCRATCH(signals_remove_the_temporaries),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
