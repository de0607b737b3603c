/* Private to the haze command: the compare subcommand (kept out of cli.h while that file has
 * another owner; it belongs there). Returns the exit code. */
#ifndef HAZE_CMD_COMPARE_H
#define HAZE_CMD_COMPARE_H

int haze_cmd_compare(int argc, char **argv);

#endif
