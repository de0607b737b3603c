/* A subcommand's flags through getopt_long: the table becomes getopt_long's long and short
 * options, in "return in order" mode so that flags and operands keep their command-line order,
 * with getopt's own messages off so that every usage error is one line in haze's words. */
#include "options.h"

#include <stdio.h>
#include <string.h>

#define LONG_BASE 256 /* getopt_long's val for table entry k is LONG_BASE + k */

void haze_cli_options_begin(haze_cli_options *p, const char *command, int argc, char **argv,
                            const haze_cli_option *table, int count)
{
    memset(p, 0, sizeof *p);
    p->command = command;
    p->argc = argc;
    p->argv = argv;
    p->table = table;
    p->count = count < HAZE_CLI_MAX_OPTIONS ? count : HAZE_CLI_MAX_OPTIONS;
    int n = 0;
    size_t s = 0;
    p->shortopts[s++] = '-'; /* operands come back in order, as option 1 */
    p->shortopts[s++] = ':'; /* a missing value is ':', not a message of getopt's */
    for (int k = 0; k < p->count; ++k) {
        const haze_cli_option *o = &table[k];
        if (o->name != NULL)
            p->longopts[n++] =
                (struct option){o->name + 2, o->value != NULL ? required_argument : no_argument,
                                NULL, LONG_BASE + k};
        if (o->short_name != 0) {
            p->shortopts[s++] = o->short_name;
            if (o->value != NULL)
                p->shortopts[s++] = ':';
        }
    }
    p->longopts[n] = (struct option){NULL, 0, NULL, 0};
    p->shortopts[s] = '\0';
    optind = 0; /* getopt_long's state is global: a full restart for this argv */
    opterr = 0;
}

static int short_index(const haze_cli_options *p, int c)
{
    for (int k = 0; k < p->count; ++k)
        if (p->table[k].short_name == c)
            return k;
    return -1;
}

/* The flag as written, without an "=value": "--bogus" of "--bogus=1". */
static void flag_of(const char *arg, char *out, size_t n)
{
    const size_t len = strcspn(arg, "=");
    snprintf(out, n, "%.*s", (int)(len < n ? len : n - 1), arg);
}

int haze_cli_options_next(haze_cli_options *p, const char **value)
{
    *value = "";
    if (p->scanned) {
        if (p->next_operand >= p->argc)
            return HAZE_CLI_OPT_END;
        *value = p->argv[p->next_operand++];
        return HAZE_CLI_OPT_OPERAND;
    }
    const int before = optind > 0 ? optind : 1; /* the argument getopt_long reads next */
    const int c = getopt_long(p->argc, p->argv, p->shortopts, p->longopts, NULL);
    char flag[128], name[8];
    if (c == -1) { /* the end, or "--": what is left are operands */
        p->scanned = true;
        p->next_operand = optind;
        return haze_cli_options_next(p, value);
    }
    if (c == 1) {
        *value = optarg;
        return HAZE_CLI_OPT_OPERAND;
    }
    if (c == ':') {
        const int k = optopt >= LONG_BASE ? optopt - LONG_BASE : short_index(p, optopt);
        const haze_cli_option *o = &p->table[k];
        if (optopt < LONG_BASE) /* as written: "-o" */
            snprintf(name, sizeof name, "-%c", optopt);
        fprintf(stderr, "%s: %s needs %s\n", p->command, optopt < LONG_BASE ? name : o->name,
                o->value);
        return HAZE_CLI_OPT_ERROR;
    }
    if (c == '?') {
        if (optopt >= LONG_BASE) {
            fprintf(stderr, "%s: %s takes no value\n", p->command,
                    p->table[optopt - LONG_BASE].name);
        } else if (optopt != 0) {
            fprintf(stderr, "%s: unknown option '-%c'\n", p->command, optopt);
        } else {
            flag_of(p->argv[before], flag, sizeof flag);
            fprintf(stderr, "%s: unknown option '%s'\n", p->command, flag);
        }
        return HAZE_CLI_OPT_ERROR;
    }
    if (c >= LONG_BASE) {
        /* getopt_long takes any unambiguous prefix; haze wants the whole name. */
        const int k = c - LONG_BASE;
        flag_of(p->argv[before], flag, sizeof flag);
        if (strcmp(flag, p->table[k].name) != 0) {
            fprintf(stderr, "%s: unknown option '%s' (did you mean %s?)\n", p->command, flag,
                    p->table[k].name);
            return HAZE_CLI_OPT_ERROR;
        }
        *value = p->table[k].value != NULL ? optarg : "";
        return k;
    }
    const int k = short_index(p, c);
    *value = p->table[k].value != NULL ? optarg : "";
    return k;
}
