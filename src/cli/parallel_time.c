/* Timing the parallel-fors of a render (parallel_time.h). With --threads 1 every range runs on the
 * calling thread, so its CPU time inside them is the render's parallel work and the rest of the
 * process's CPU time is what no thread count can shorten. */
#define _POSIX_C_SOURCE 200809L
#include "parallel_time.h"

#include <time.h>

static double thread_cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void timed_for(void *self, int64_t count, int64_t grain, haze_range_fn fn, void *ctx)
{
    haze_cli_parallel_time *t = self;
    if (atomic_flag_test_and_set(&t->busy)) { /* nested, or from another thread: not timed */
        haze_executor_run(&t->inner, count, grain, fn, ctx);
        return;
    }
    const double t0 = thread_cpu_s();
    haze_executor_run(&t->inner, count, grain, fn, ctx);
    t->parallel_cpu_s += thread_cpu_s() - t0;
    atomic_flag_clear(&t->busy);
}

void haze_cli_parallel_time_init(haze_cli_parallel_time *t, haze_executor inner)
{
    t->inner = inner;
    atomic_flag_clear(&t->busy);
    t->parallel_cpu_s = 0.0;
}

haze_executor haze_cli_parallel_time_executor(haze_cli_parallel_time *t)
{
    const haze_executor ex = {timed_for, t};
    return ex;
}
