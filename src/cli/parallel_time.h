/* Private to haze render: an executor that times the parallel-fors it forwards, so that --stats
 * can say how much of a render's CPU time ran outside them (the serial phases). */
#ifndef HAZE_CLI_PARALLEL_TIME_H
#define HAZE_CLI_PARALLEL_TIME_H

#include <stdatomic.h>

#include "haze/parallel.h"

/* Wraps inner (not owned; it must outlive this). One per render, on the caller's stack. */
typedef struct haze_cli_parallel_time {
    haze_executor inner;
    atomic_flag busy;      /* a parallel-for is running (nested ones are not timed again) */
    double parallel_cpu_s; /* the calling thread's CPU time inside the outermost parallel-fors */
} haze_cli_parallel_time;

void haze_cli_parallel_time_init(haze_cli_parallel_time *t, haze_executor inner);

/* The executor to hand to the core: runs through inner and adds to t->parallel_cpu_s. */
haze_executor haze_cli_parallel_time_executor(haze_cli_parallel_time *t);

#endif
