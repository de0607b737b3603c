/* Private to the haze command: one pass over a subcommand's argv with getopt_long. A command
 * declares its flags once, in a table of haze_cli_option; this turns the table into getopt_long's
 * and reports each flag (with its value), each operand, and usage errors as one line on stderr.
 * Accepted: "--name value", "--name=value", "-o value", "-ovalue", and "--" ending the flags.
 * Abbreviated long names are refused (a new flag must not change what an old prefix meant). */
#ifndef HAZE_CLI_OPTIONS_H
#define HAZE_CLI_OPTIONS_H

#include <getopt.h>
#include <stdbool.h>

typedef struct haze_cli_option {
    const char *name;  /* "--grid"; NULL for a flag with only a short name */
    char short_name;   /* 'o' for "-o", or 0 */
    const char *value; /* what the value is ("a grid name"), NULL for a flag without one */
} haze_cli_option;

#define HAZE_CLI_MAX_OPTIONS 96

typedef struct haze_cli_options {
    const char *command; /* "haze render", for the messages */
    int argc;
    char **argv;
    const haze_cli_option *table;
    int count;
    struct option longopts[HAZE_CLI_MAX_OPTIONS + 1]; /* the table, as getopt_long reads it */
    char shortopts[2 * HAZE_CLI_MAX_OPTIONS + 3];
    int next_operand; /* once getopt_long is done: the next operand left in argv */
    bool scanned;
} haze_cli_options;

enum {
    HAZE_CLI_OPT_END = -1,     /* no more arguments */
    HAZE_CLI_OPT_OPERAND = -2, /* an operand (a file), in *value */
    HAZE_CLI_OPT_ERROR = -3    /* a usage error, already on stderr (exit code 2) */
};

/* Starts a pass over argv (argv[0] is the subcommand). count <= HAZE_CLI_MAX_OPTIONS. */
void haze_cli_options_begin(haze_cli_options *p, const char *command, int argc, char **argv,
                            const haze_cli_option *table, int count);

/* The next flag's index in the table with its value in *value ("" for a flag without one), an
 * operand, the end, or an error. Flags and operands come in command-line order. */
int haze_cli_options_next(haze_cli_options *p, const char **value);

#endif
