/* Private to the haze command: one entry point per subcommand. Each returns the exit code. */
#ifndef HAZE_CLI_H
#define HAZE_CLI_H

int haze_cmd_info(int argc, char **argv);
int haze_cmd_render(int argc, char **argv);
int haze_cmd_compare(int argc, char **argv);
int haze_cmd_error_report(int argc, char **argv);
int haze_cmd_farm(int argc, char **argv);
int haze_cmd_merge(int argc, char **argv);

#endif
