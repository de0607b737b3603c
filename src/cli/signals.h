/* Private to the haze command: what SIGINT, SIGTERM and SIGHUP do while a command writes files.
 *
 * Once installed, each signal removes the temporaries registered so far and exits with 128 + the
 * signal (130, 143, 129), so an interrupted run leaves nothing behind and says it was
 * interrupted. While the temporaries are being renamed or removed (after haze_cli_signals_hold)
 * a signal is only recorded, so a set of files is never left half renamed. */
#ifndef HAZE_CLI_SIGNALS_H
#define HAZE_CLI_SIGNALS_H

#include <signal.h>
#include <stdbool.h>

#define HAZE_CLI_MAX_TEMPORARIES 4

/* Installs the handler for SIGINT, SIGTERM and SIGHUP, except where the signal was ignored when
 * haze started (nohup, a background job): that choice is the user's. Call once, first. */
void haze_cli_signals_install(void);

/* Blocks the three signals on the calling thread (the previous mask goes to *old), so a file
 * can be created and registered with no signal in between. */
void haze_cli_signals_block(sigset_t *old);

/* Restores the mask haze_cli_signals_block saved. */
void haze_cli_signals_restore(const sigset_t *old);

/* Has a signal remove path, which the caller keeps alive until haze_cli_signals_hold. False when
 * HAZE_CLI_MAX_TEMPORARIES are registered already. Call from one thread, with the signals blocked
 * while the file is created and registered. */
bool haze_cli_signals_remove_on_signal(const char *path);

/* From now on a signal is only recorded (haze_cli_signals_caught), and the registered paths may
 * go away. If a signal's handler is already removing them on another thread, this waits for it
 * to exit the process. */
void haze_cli_signals_hold(void);

/* The first signal recorded since haze_cli_signals_hold, or 0. */
int haze_cli_signals_caught(void);

#endif
