/* SIGINT, SIGTERM and SIGHUP: remove the temporaries and exit 128 + signal, or, while held,
 * record the signal for the command to report after it finished renaming. */
#define _POSIX_C_SOURCE 200809L
#include "signals.h"

#include <stdatomic.h>
#include <stddef.h>
#include <unistd.h>

_Static_assert(ATOMIC_INT_LOCK_FREE == 2, "the handler needs lock-free atomics");

enum { ARMED, HELD, FIRED };

/* The one mutable global of haze: a signal handler gets no context pointer, so what it removes
 * has to be reachable from here. Paths are written before count is raised, and the handler reads
 * count before the paths; phase decides, once, whether the handler or the command owns them. */
static struct signal_state {
    atomic_int phase; /* ARMED, HELD or FIRED */
    atomic_int caught;
    atomic_int count;
    const char *paths[HAZE_CLI_MAX_TEMPORARIES];
} state;

static const int handled[] = {SIGINT, SIGTERM, SIGHUP};

/* Only async-signal-safe calls (unlink, _exit) and lock-free atomics. */
static void on_signal(int sig)
{
    int expected = ARMED;
    if (atomic_compare_exchange_strong(&state.phase, &expected, FIRED)) {
        const int n = atomic_load(&state.count);
        for (int i = 0; i < n; ++i)
            unlink(state.paths[i]);
        _exit(128 + sig);
    }
    if (expected == HELD) {
        int none = 0;
        atomic_compare_exchange_strong(&state.caught, &none, sig);
    }
    /* FIRED: another thread's handler is removing the files and exiting. */
}

void haze_cli_signals_install(void)
{
    /* Again for each frame of a sequence: the last frame's temporaries are gone (renamed or
     * removed while held), so the list starts empty before the handler is armed again. */
    atomic_store(&state.count, 0);
    atomic_store(&state.phase, ARMED);
    struct sigaction sa = {0};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    for (size_t k = 0; k < sizeof handled / sizeof handled[0]; ++k)
        sigaddset(&sa.sa_mask, handled[k]);
    for (size_t k = 0; k < sizeof handled / sizeof handled[0]; ++k) {
        struct sigaction old;
        if (sigaction(handled[k], NULL, &old) == 0 && old.sa_handler != SIG_IGN)
            sigaction(handled[k], &sa, NULL);
    }
}

void haze_cli_signals_block(sigset_t *old)
{
    sigset_t set;
    sigemptyset(&set);
    for (size_t k = 0; k < sizeof handled / sizeof handled[0]; ++k)
        sigaddset(&set, handled[k]);
    pthread_sigmask(SIG_BLOCK, &set, old);
}

void haze_cli_signals_restore(const sigset_t *old)
{
    pthread_sigmask(SIG_SETMASK, old, NULL);
}

bool haze_cli_signals_remove_on_signal(const char *path)
{
    const int n = atomic_load(&state.count);
    if (n >= HAZE_CLI_MAX_TEMPORARIES)
        return false;
    state.paths[n] = path;
    atomic_store(&state.count, n + 1);
    return true;
}

void haze_cli_signals_hold(void)
{
    int expected = ARMED;
    if (atomic_compare_exchange_strong(&state.phase, &expected, HELD) || expected == HELD)
        return;
    /* FIRED on another thread: it removes the files and ends the process in a moment. */
    for (;;)
        pause();
}

int haze_cli_signals_caught(void)
{
    return atomic_load(&state.caught);
}
