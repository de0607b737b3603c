/* A scratch folder for a test: cmocka setup/teardown fixtures that make one under /tmp and remove
 * it with everything in it (read-only folders included). */
#ifndef HAZE_TEST_SCRATCH_H
#define HAZE_TEST_SCRATCH_H

typedef struct scratch {
    char dir[64];
    char err[4096];    /* free for the test: e.g. the stderr of the last command it ran */
    char path[4][512]; /* scratch_at's answers */
    int slot;
} scratch;

/* *state becomes a new scratch with its folder made; 0, or -1 when it cannot be made. */
int scratch_setup(void **state);

/* Removes the folder and everything in it, and frees the scratch. */
int scratch_teardown(void **state);

/* dir/name, in the scratch; the last four answers stay valid. */
const char *scratch_at(scratch *s, const char *name);

/* Removes path, and everything in it when it is a folder (made writable first). */
void scratch_remove_tree(const char *path);

/* The entries of dir; fails the test when one is a leftover temporary (".tmp." in its name). */
int scratch_entries_without_temporaries(const char *dir);

#endif
