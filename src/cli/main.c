/* The haze command: dispatches to subcommands. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

bool haze_cli_parse_double(const char *s, double *out)
{
    char *end = NULL;
    const double v = strtod(s, &end);
    if (end == s || *end != '\0' || !isfinite(v))
        return false;
    *out = v;
    return true;
}

static void usage(FILE *out)
{
    fputs("usage: haze render FILE.vdb -o OUT.exr [options]   (haze render --help)\n"
          "       haze info FILE.vdb [--grid NAME] [--json]\n"
          "       haze compare A.exr B.exr [--channels R,G,B,A] [--json] [--diff OUT.png] "
          "[--scale S]\n"
          "       haze --help\n",
          out);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    const char *cmd = argv[1];
    if (strcmp(cmd, "--help") == 0 || strcmp(cmd, "-h") == 0 || strcmp(cmd, "help") == 0) {
        usage(stdout);
        return 0;
    }
    if (strcmp(cmd, "info") == 0)
        return haze_cmd_info(argc - 1, argv + 1);
    if (strcmp(cmd, "render") == 0)
        return haze_cmd_render(argc - 1, argv + 1);
    if (strcmp(cmd, "compare") == 0)
        return haze_cmd_compare(argc - 1, argv + 1);
    fprintf(stderr, "haze: unknown command '%s'\n", cmd);
    usage(stderr);
    return 2;
}
