/* Corpus replay without libFuzzer: runs LLVMFuzzerTestOneInput on every regular file named on the
 * command line or found (not recursively) in a directory named there, so the normal build checks
 * the committed corpus under CTest. Exits 1 when an argument cannot be read or no input was found,
 * 2 on an unknown option; a bug in the target crashes or aborts as it would under the fuzzer. */
#include <dirent.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Runs the target on one file's bytes; 0 on success, -1 when the file cannot be read. */
static int replay_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        fprintf(stderr, "replay: %s: cannot open\n", path);
        return -1;
    }
    size_t cap = 1 << 16, n = 0;
    uint8_t *buf = malloc(cap);
    while (buf != NULL) {
        n += fread(buf + n, 1, cap - n, f);
        if (n < cap)
            break;
        uint8_t *grown = realloc(buf, cap * 2);
        if (grown == NULL) {
            free(buf);
            buf = NULL;
            break;
        }
        buf = grown;
        cap *= 2;
    }
    const int bad = buf == NULL || ferror(f);
    fclose(f);
    if (bad) {
        free(buf);
        fprintf(stderr, "replay: %s: cannot read\n", path);
        return -1;
    }
    LLVMFuzzerTestOneInput(buf, n);
    free(buf);
    return 0;
}

static int by_name(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Replays every regular file of dir in name order (so a failure is reproducible); returns the
 * number replayed, or -1 on an error. */
static long replay_dir(const char *dir)
{
    DIR *d = opendir(dir);
    if (d == NULL) {
        fprintf(stderr, "replay: %s: cannot open directory\n", dir);
        return -1;
    }
    char **names = NULL;
    size_t count = 0, cap = 0;
    long result = 0;
    for (struct dirent *e; (e = readdir(d)) != NULL;) {
        if (e->d_name[0] == '.')
            continue;
        if (count == cap) {
            const size_t grown_cap = cap ? cap * 2 : 64;
            char **grown = realloc(names, grown_cap * sizeof *names);
            if (grown == NULL) {
                result = -1;
                break;
            }
            names = grown;
            cap = grown_cap;
        }
        const size_t len = strlen(dir) + strlen(e->d_name) + 2;
        char *full = malloc(len);
        if (full == NULL) {
            result = -1;
            break;
        }
        snprintf(full, len, "%s/%s", dir, e->d_name);
        names[count++] = full;
    }
    closedir(d);
    if (result == 0 && count > 0)
        qsort(names, count, sizeof *names, by_name);
    for (size_t i = 0; i < count; ++i) {
        struct stat st;
        if (result >= 0 && stat(names[i], &st) == 0 && S_ISREG(st.st_mode))
            result = replay_file(names[i]) == 0 ? result + 1 : -1;
        free(names[i]);
    }
    free(names);
    return result;
}

int main(int argc, char **argv)
{
    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
            printf("usage: %s DIR|FILE...\nReplays each file (or each file of each DIR) through "
                   "the fuzz target.\n",
                   argv[0]);
            return 0;
        }
        if (argv[i][0] == '-') {
            fprintf(stderr, "replay: unknown option %s (usage: %s DIR|FILE...)\n", argv[i],
                    argv[0]);
            return 2;
        }
    }
    long total = 0;
    for (int i = 1; i < argc; ++i) {
        struct stat st;
        if (stat(argv[i], &st) != 0) {
            fprintf(stderr, "replay: %s: no such file or directory\n", argv[i]);
            return 1;
        }
        const long n = S_ISDIR(st.st_mode) ? replay_dir(argv[i]) : replay_file(argv[i]) + 1;
        if (n < 0)
            return 1;
        total += n;
    }
    if (total == 0) {
        fprintf(stderr, "replay: no inputs (usage: %s DIR|FILE...)\n", argv[0]);
        return 1;
    }
    printf("replay: %ld inputs, no crash\n", total);
    return 0;
}
