/* The haze command: dispatches to subcommands. */
#define _DEFAULT_SOURCE /* madvise, sbrk */
#include <malloc.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "cli.h"
#include "haze/version.h"

static void usage(FILE *out)
{
    fputs(
        "Usage: haze render FILE.vdb|SCENE.json -o OUT.exr [options]\n"
        "  or:  haze info FILE.vdb [--grid NAME] [--json]\n"
        "  or:  haze compare A.exr B.exr [--channels R,G,B,A] [--json] [--diff OUT.png] "
        "[--scale S] [--warn T] [--fail T]\n"
        "  or:  haze error-report FILE.vdb|SCENE.json [--budget E] [--csv F] [--plot F.png]\n"
        "  or:  haze farm slurm INPUT -o OUT [options] [-- render options]\n"
        "  or:  haze merge PART.exr... -o OUT.exr [--compression NAME]\n"
        "  or:  haze --help | --version\n\n"
        "Renders OpenVDB volumes to OpenEXR images; haze COMMAND --help describes each command.\n",
        out);
}

/* OpenVDB reads a grid into many small heap blocks, and the first touch of each 4 KiB page is a
 * page fault. So the main heap grows in one 64 MiB step and that range asks for transparent huge
 * pages (THP is "madvise" on Debian): far fewer faults while loading, a few MB more peak RSS.
 * Nothing else changes; without THP the advice is ignored. */
static void heap_huge_pages(void)
{
    const size_t pad = (size_t)64 << 20;
    if (mallopt(M_TOP_PAD, (int)pad) != 1)
        return;
    /* Take just more than the top chunk holds, so the heap extends now, by the pad. */
    const struct mallinfo2 mi = mallinfo2();
    const size_t want = mi.keepcost + 4096;
    if (want >= 96 * 1024)
        return; /* would be mmapped, not taken from the heap */
    void *probe = malloc(want);
    if (probe == NULL)
        return;
    const uintptr_t page = 4096;
    const uintptr_t lo = ((uintptr_t)probe + page - 1) & ~(page - 1);
    const uintptr_t hi = (uintptr_t)sbrk(0);
    if (hi > lo)
        (void)madvise((void *)lo, (size_t)(hi - lo), MADV_HUGEPAGE);
    free(probe);
}

int main(int argc, char **argv)
{
    heap_huge_pages();
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    const char *cmd = argv[1];
    if (strcmp(cmd, "--help") == 0 || strcmp(cmd, "-h") == 0 || strcmp(cmd, "help") == 0) {
        usage(stdout);
        return 0;
    }
    if (strcmp(cmd, "--version") == 0) {
        printf("haze %s\n", HAZE_VERSION_STRING);
        return 0;
    }
    if (strcmp(cmd, "info") == 0)
        return haze_cmd_info(argc - 1, argv + 1);
    if (strcmp(cmd, "render") == 0)
        return haze_cmd_render(argc - 1, argv + 1);
    if (strcmp(cmd, "compare") == 0)
        return haze_cmd_compare(argc - 1, argv + 1);
    if (strcmp(cmd, "error-report") == 0)
        return haze_cmd_error_report(argc - 1, argv + 1);
    if (strcmp(cmd, "farm") == 0)
        return haze_cmd_farm(argc - 1, argv + 1);
    if (strcmp(cmd, "merge") == 0)
        return haze_cmd_merge(argc - 1, argv + 1);
    fprintf(stderr, "haze: unknown command '%s'\n", cmd);
    usage(stderr);
    return 2;
}
