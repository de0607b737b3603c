// OpenVDB tree to haze tree. The layout itself is the C builder's; this file only walks OpenVDB.
#include "vdb_convert.h"

#include <algorithm>
#include <atomic>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstring>
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <memory>
#include <string>
#include <vector>

namespace haze_bridge
{

namespace
{

// A voxel value as haze stores it: scalars as float, vec3 grids one component per tree.
template <typename T> float component(const T &v, int)
{
    return static_cast<float>(v);
}

template <typename T> float component(const openvdb::math::Vec3<T> &v, int c)
{
    return static_cast<float>(v[c]);
}

// Component c of a vec3 value, or a scalar, in double.
template <typename T> double value_of(const T &v, int)
{
    return static_cast<double>(v);
}
template <typename T> double value_of(const openvdb::math::Vec3<T> &v, int c)
{
    return static_cast<double>(v[c]);
}

// Whether a value survives the conversion to float: a finite double beyond float's range would
// become infinite, which the samplers read as 0 (the voxel would vanish silently).
template <typename T> bool fits_float(const T &v, int c)
{
    const double x = value_of(v, c);
    return !std::isfinite(x) || std::fabs(x) <= static_cast<double>(FLT_MAX);
}

// A value haze can store: within float's range, and with finite set (velocity) finite too.
template <typename T> bool acceptable(const T &v, int c, bool finite)
{
    return finite ? std::isfinite(value_of(v, c)) && fits_float(v, c) : fits_float(v, c);
}

template <typename LeafT> struct FillJob {
    std::vector<LeafT *> source;
    std::vector<uint32_t> target;
    haze_tree_builder *builder;
    int component;                           // vec3 grids: which one
    bool finite = false;                     // refuse non-finite values too (velocity)
    bool release = false;                    // free each OpenVDB leaf's values once copied
    std::atomic<uint64_t> overflows{0};      // values beyond float's range
    std::atomic<int64_t> first_overflow{-1}; // a leaf holding one, whose first such voxel is:
    openvdb::Coord overflow_at;              // (written by the one job that set first_overflow)
    double overflow_value = 0.0;
};

template <typename LeafT> void fill_leaves(void *ctx, int64_t begin, int64_t end)
{
    auto *job = static_cast<FillJob<LeafT> *>(ctx);
    for (int64_t n = begin; n < end; ++n) {
        LeafT &src = *job->source[static_cast<size_t>(n)];
        haze_leaf *dst = haze_tree_builder_leaf(job->builder, job->target[static_cast<size_t>(n)]);
        const auto *values = src.buffer().data();
        uint64_t overflows = 0;
        for (int v = 0; v < HAZE_LEAF_SIZE; ++v) {
            dst->values[v] = component(values[v], job->component);
            overflows += !acceptable(values[v], job->component, job->finite);
        }
        int64_t none = -1;
        if (overflows > 0) {
            job->overflows += overflows;
            if (job->first_overflow.compare_exchange_strong(none, n))
                for (auto it = src.cbeginValueAll(); it; ++it)
                    if (!acceptable(*it, job->component, job->finite)) {
                        job->overflow_at = it.getCoord();
                        job->overflow_value = value_of(*it, job->component);
                        break;
                    }
        }
        const auto &mask = src.getValueMask();
        uint64_t *dst_mask = haze_tree_builder_leaf_mask(job->builder, dst);
        for (int w = 0; w < HAZE_LEAF_SIZE / 64; ++w)
            dst_mask[w] = mask.template getWord<uint64_t>(static_cast<openvdb::Index>(w));
        if (job->release) { // the leaf keeps its mask; its values go with `gone`
            typename LeafT::Buffer gone{openvdb::PartialCreate(), typename LeafT::ValueType()};
            src.swap(gone);
        }
    }
}

// Fills every leaf of job. With release, in batches, each followed by a malloc_trim: OpenVDB
// allocated the leaves' values one by one from the heap, and the pages they free go back to the
// system only when asked, so the load peaks at about one grid, not OpenVDB's and haze's together.
template <typename LeafT> void fill_all(FillJob<LeafT> &job, const haze_executor *ex)
{
    const int64_t count = static_cast<int64_t>(job.source.size());
    const int64_t batch = job.release ? 1024 : count; // 2 MB of float leaves
    struct Range {
        FillJob<LeafT> *job;
        int64_t first;
    };
    for (int64_t first = 0; first < count; first += batch) {
        Range r{&job, first};
        const int64_t n = std::min(batch, count - first);
        haze_executor_run(
            ex, n, 64,
            [](void *ctx, int64_t b, int64_t e) {
                const auto *range = static_cast<const Range *>(ctx);
                fill_leaves<LeafT>(range->job, range->first + b, range->first + e);
            },
            &r);
        if (job.release)
            release_free_memory();
    }
}

// Converts the grid (component c of a vec3 grid) into a haze tree.
template <typename GridT>
haze_status convert_typed(GridT &grid, const char *path, const haze_executor *ex, int comp,
                          bool finite, bool release, haze_tree **out, haze_error *err)
{
    using TreeT = typename GridT::TreeType;
    using RootT = typename TreeT::RootNodeType;
    using UpperT = typename RootT::ChildNodeType;
    using LowerT = typename UpperT::ChildNodeType;
    using LeafT = typename LowerT::ChildNodeType;
    static_assert(UpperT::LOG2DIM == HAZE_UPPER_LOG2 && LowerT::LOG2DIM == HAZE_LOWER_LOG2 &&
                      LeafT::LOG2DIM == HAZE_LEAF_LOG2,
                  "haze reads 5-4-3 trees only");

    TreeT &tree = grid.tree();
    const float bg = component(tree.background(), comp);
    haze_tree_builder *b = nullptr;
    haze_status s = haze_tree_builder_create(bg, &b, err);
    if (s != HAZE_OK)
        return s;
    // Owned until finish takes it: OpenVDB may throw on the way (a nearly singular transform,
    // out of memory), and the caller's guard turns that into an error without unwinding to here.
    std::unique_ptr<haze_tree_builder, void (*)(haze_tree_builder *)> owned(
        b, haze_tree_builder_destroy);

    const std::vector<openvdb::Index32> counts = tree.nodeCount(); // leaf, lower, upper, root
    s = haze_tree_builder_reserve(b, counts[2], counts[1], counts[0], err);

    // Topology, serially: the builder decides where every node lives.
    FillJob<LeafT> job;
    job.builder = b;
    job.component = comp;
    job.finite = finite;
    job.release = release;
    job.source.reserve(counts[0]);
    job.target.reserve(counts[0]);
    uint64_t tile_overflows = 0;
    openvdb::Coord overflow_at;
    double overflow_value = 0.0;
    auto note_overflow = [&](const openvdb::Coord &c, const auto &v) {
        if (acceptable(v, comp, finite))
            return;
        if (tile_overflows++ == 0) {
            overflow_at = c;
            overflow_value = value_of(v, comp);
        }
    };
    auto add_tile = [&](haze_level level, const openvdb::Coord &c, float v, bool on) {
        if (s != HAZE_OK)
            return;
        if (!on && std::memcmp(&v, &bg, sizeof v) == 0)
            return; // the default content of any slot
        const int32_t o[3] = {c.x(), c.y(), c.z()};
        s = haze_tree_builder_add_tile(b, level, o, v, on, err);
    };
    RootT &root = tree.root();
    note_overflow(openvdb::Coord(), tree.background());
    for (auto it = root.cbeginValueAll(); it && s == HAZE_OK; ++it) {
        note_overflow(it.getCoord(), *it);
        add_tile(HAZE_LEVEL_ROOT, it.getCoord(), component(*it, comp), it.isValueOn());
    }
    for (auto ui = root.beginChildOn(); ui && s == HAZE_OK; ++ui) {
        UpperT &upper = *ui;
        for (auto it = upper.cbeginValueAll(); it && s == HAZE_OK; ++it) {
            note_overflow(it.getCoord(), *it);
            add_tile(HAZE_LEVEL_UPPER, it.getCoord(), component(*it, comp), it.isValueOn());
        }
        for (auto li = upper.beginChildOn(); li && s == HAZE_OK; ++li) {
            LowerT &lower = *li;
            for (auto it = lower.cbeginValueAll(); it && s == HAZE_OK; ++it) {
                note_overflow(it.getCoord(), *it);
                add_tile(HAZE_LEVEL_LOWER, it.getCoord(), component(*it, comp), it.isValueOn());
            }
            for (auto fi = lower.beginChildOn(); fi && s == HAZE_OK; ++fi) {
                const openvdb::Coord &c = fi->origin();
                const int32_t o[3] = {c.x(), c.y(), c.z()};
                uint32_t index = 0;
                s = haze_tree_builder_add_leaf(b, o, &index, err);
                job.source.push_back(&*fi);
                job.target.push_back(index);
            }
        }
    }
    if (s != HAZE_OK) {
        // The builder's message names no file; put the path in front.
        if (err) {
            char msg[HAZE_ERROR_MESSAGE_SIZE];
            std::snprintf(msg, sizeof msg, "%s", err->message);
            haze_fail(err, s, "%s: grid '%s': %s", path, grid.getName().c_str(), msg);
        }
        return s;
    }

    // Voxel data, in parallel: each job writes only its own leaf.
    fill_all(job, ex);
    const uint64_t overflows = tile_overflows + job.overflows.load();
    if (overflows > 0) {
        if (tile_overflows == 0) { // the first leaf that holds one: which voxel
            overflow_at = job.overflow_at;
            overflow_value = job.overflow_value;
        }
        if (finite)
            return haze_fail(err, HAZE_ERR_UNSUPPORTED,
                             "%s: grid '%s': %llu value%s not finite or beyond float's range (%g "
                             "at [%d, %d, %d]); a velocity must be finite",
                             path, grid.getName().c_str(),
                             static_cast<unsigned long long>(overflows),
                             overflows == 1 ? " is" : "s are", overflow_value, overflow_at.x(),
                             overflow_at.y(), overflow_at.z());
        return haze_fail(err, HAZE_ERR_UNSUPPORTED,
                         "%s: grid '%s': %llu value%s beyond float's range (%g at [%d, %d, %d]); "
                         "haze renders float values, at most %g",
                         path, grid.getName().c_str(), static_cast<unsigned long long>(overflows),
                         overflows == 1 ? " is" : "s are", overflow_value, overflow_at.x(),
                         overflow_at.y(), overflow_at.z(), static_cast<double>(FLT_MAX));
    }

    double m[4][4];
    if (!affine_matrix(grid.transform(), m)) {
        return haze_fail(err, HAZE_ERR_UNSUPPORTED,
                         "%s: grid '%s' has a non-affine transform (%s); haze supports affine maps "
                         "only",
                         path, grid.getName().c_str(), grid.transform().mapType().c_str());
    }
    if ((s = haze_tree_builder_set_transform(b, m, err)) != HAZE_OK) {
        char msg[HAZE_ERROR_MESSAGE_SIZE];
        std::snprintf(msg, sizeof msg, "%s", err ? err->message : "");
        return haze_fail(err, s, "%s: grid '%s': %s", path, grid.getName().c_str(), msg);
    }
    const std::string type = grid.saveFloatAsHalf() ? std::string("half") : grid.valueType();
    std::string name = grid.getName();
    if (openvdb::VecTraits<typename GridT::ValueType>::IsVec)
        name += std::string(".") + "xyz"[comp];
    haze_tree_builder_set_meta(b, name.c_str(), type.c_str(), grid_class_of(grid));
    return haze_tree_builder_finish(owned.release(), ex, out, err);
}

} // namespace

void release_free_memory()
{
#ifdef __GLIBC__
    malloc_trim(0);
#endif
}

haze_grid_class grid_class_of(const openvdb::GridBase &grid)
{
    switch (grid.getGridClass()) {
    case openvdb::GRID_FOG_VOLUME:
        return HAZE_GRID_FOG_VOLUME;
    case openvdb::GRID_LEVEL_SET:
        return HAZE_GRID_LEVEL_SET;
    case openvdb::GRID_STAGGERED:
        return HAZE_GRID_STAGGERED;
    default:
        return HAZE_GRID_UNKNOWN;
    }
}

bool affine_matrix(const openvdb::math::Transform &xform, double m[4][4])
{
    if (!xform.isLinear())
        return false;
    // OpenVDB multiplies row vectors (p' = p * M, translation in the last row); haze uses column
    // vectors, so haze's matrix is OpenVDB's transposed.
    const openvdb::math::Mat4d M = xform.baseMap()->getAffineMap()->getConstMat4();
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c)
            m[r][c] = M(c, r);
    return true;
}

haze_status convert_grid(openvdb::GridBase &grid, const char *path, const haze_executor *ex,
                         haze_tree **out, haze_error *err)
{
    if (auto *g = dynamic_cast<openvdb::FloatGrid *>(&grid))
        return convert_typed(*g, path, ex, 0, false, true, out, err);
    if (auto *g = dynamic_cast<openvdb::DoubleGrid *>(&grid))
        return convert_typed(*g, path, ex, 0, false, true, out, err);
    return haze_fail(err, HAZE_ERR_UNSUPPORTED,
                     "%s: grid '%s' has type %s; haze needs a scalar float or double grid", path,
                     grid.getName().c_str(), grid.valueType().c_str());
}

haze_status convert_vec3_grid(openvdb::GridBase &grid, const char *path, const haze_executor *ex,
                              bool finite, haze_tree *out[3], haze_error *err)
{
    out[0] = out[1] = out[2] = nullptr;
    haze_status s = HAZE_OK;
    auto *gs = dynamic_cast<openvdb::Vec3SGrid *>(&grid);
    auto *gd = dynamic_cast<openvdb::Vec3DGrid *>(&grid);
    for (int c = 0; c < 3 && s == HAZE_OK; ++c) {
        const bool last = c == 2; // the values go with the last component
        if (gs != nullptr)
            s = convert_typed(*gs, path, ex, c, finite, last, &out[c], err);
        else if (gd != nullptr)
            s = convert_typed(*gd, path, ex, c, finite, last, &out[c], err);
        else
            s = haze_fail(err, HAZE_ERR_UNSUPPORTED,
                          "%s: grid '%s' has type %s; a %s grid must be vec3s or vec3d", path,
                          grid.getName().c_str(), grid.valueType().c_str(),
                          finite ? "velocity" : "color");
    }
    if (s != HAZE_OK)
        for (int c = 0; c < 3; ++c) {
            haze_tree_destroy(out[c]);
            out[c] = nullptr;
        }
    return s;
}

} // namespace haze_bridge
