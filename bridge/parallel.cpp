// TBB behind the core's C executor interface.
#include "haze_bridge.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <cstdint>

namespace
{

void run_tbb(void *self, int64_t count, int64_t grain, haze_range_fn fn, void *ctx)
{
    const int threads = static_cast<int>(reinterpret_cast<intptr_t>(self));
    auto body = [&] {
        tbb::parallel_for(
            tbb::blocked_range<int64_t>(0, count, grain > 0 ? grain : 1),
            [&](const tbb::blocked_range<int64_t> &r) { fn(ctx, r.begin(), r.end()); });
    };
    try {
        if (threads == 1) {
            fn(ctx, 0, count);
        } else if (threads > 1) {
            tbb::task_arena arena(threads);
            arena.execute(body);
        } else {
            body();
        }
    } catch (...) {
        // TBB could not schedule (out of memory): finish on this thread. Range functions write
        // only their own outputs, so running a range again gives the same result.
        fn(ctx, 0, count);
    }
}

} // namespace

extern "C" haze_executor haze_tbb_executor(int threads)
{
    haze_executor ex;
    ex.parallel_for = run_tbb;
    ex.self = reinterpret_cast<void *>(static_cast<intptr_t>(threads < 0 ? 0 : threads));
    return ex;
}
