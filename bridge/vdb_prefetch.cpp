// Loading a grid in the background: one TBB task, in an arena of its own, runs haze_vdb_load
// while the caller renders. The arena reserves no slot for the caller, so a TBB worker takes the
// load (with --threads 1, whose render runs on the caller alone, a second thread); the worker
// goes back to the render's arena when the load is done.
#include "haze_bridge.h"

#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <cstring>
#include <new>
#include <string>

struct haze_vdb_prefetch {
    std::string path, grid;
    bool has_grid = false;
    int threads = 0;
    tbb::task_arena arena;
    tbb::task_group group;
    // Written by the task, read after group.wait().
    haze_tree *tree = nullptr;
    haze_vdb_load_stats stats{};
    haze_status status = HAZE_OK;
    haze_error err{};

    explicit haze_vdb_prefetch(int arena_threads) : arena(arena_threads, 0)
    {
    }
};

namespace
{

void run_load(haze_vdb_prefetch *p)
{
    // The conversion's parallel-for runs in the prefetch arena (executor 0: the current arena).
    const haze_executor ex = haze_tbb_executor(0);
    p->status = haze_vdb_load(p->path.c_str(), p->has_grid ? p->grid.c_str() : nullptr, &ex,
                              &p->tree, &p->stats, &p->err);
}

} // namespace

extern "C" haze_status haze_vdb_prefetch_start(const char *path, const char *grid, int threads,
                                               haze_vdb_prefetch **out, haze_error *err)
{
    *out = nullptr;
    try {
        // One thread fewer than the render's: TBB's workers are one fewer than the cores, and
        // an arena that asks for more than there are only makes TBB warn.
        const int n = (threads > 0 ? threads : tbb::this_task_arena::max_concurrency()) - 1;
        auto *p = new haze_vdb_prefetch(n < 1 ? 1 : n);
        p->path = path;
        p->has_grid = grid != nullptr;
        if (grid != nullptr)
            p->grid = grid;
        p->arena.execute([p] { p->group.run([p] { run_load(p); }); });
        *out = p;
        return HAZE_OK;
    } catch (const std::bad_alloc &) {
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
    } catch (const std::exception &e) {
        return haze_fail(err, HAZE_ERR_IO, "%s: %s", path, e.what());
    }
}

extern "C" bool haze_vdb_prefetch_is(const haze_vdb_prefetch *p, const char *path, const char *grid)
{
    return p != nullptr && p->path == path && p->has_grid == (grid != nullptr) &&
           (grid == nullptr || p->grid == grid);
}

extern "C" haze_status haze_vdb_prefetch_finish(haze_vdb_prefetch *p, haze_tree **out,
                                                haze_vdb_load_stats *stats, haze_error *err)
{
    if (out != nullptr)
        *out = nullptr;
    if (p == nullptr)
        return HAZE_OK;
    try {
        p->arena.execute([p] { p->group.wait(); });
    } catch (...) {
        // The load catches its own exceptions; a failed wait leaves nothing to hand over.
        if (p->status == HAZE_OK && p->tree == nullptr)
            p->status =
                haze_fail(&p->err, HAZE_ERR_OUT_OF_MEMORY, "%s: out of memory", p->path.c_str());
    }
    const haze_status s = p->status;
    if (s != HAZE_OK && err != nullptr)
        *err = p->err;
    if (stats != nullptr)
        *stats = p->stats;
    if (out != nullptr && s == HAZE_OK)
        *out = p->tree;
    else
        haze_tree_destroy(p->tree);
    delete p;
    return s;
}
