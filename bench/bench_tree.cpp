// bench_tree CSV FILE.vdb...: the haze tree against OpenVDB on the same grids.
//
// Per file (its density grid, else its first scalar grid):
//   read_s      OpenVDB reading the grid from disk (best of 3)
//   convert_s   OpenVDB tree to haze tree, 2 TBB threads (best of 3)
//   memory      haze_tree_memory_bytes against OpenVDB's memUsage()
//   ns/sample   trilinear samples along coherent rays, one thread: haze accessor against
//               OpenVDB ValueAccessor + tools::BoxSampler on the same points, and a plain dense
//               float array sampled the same way (the physical limit) where the box fits in memory
// The points are those of orthographic rays (a slight tilt off +z, step 0.5 voxel) that fall in
// allocated leaves: the marcher samples only there, the hierarchical DDA skips the rest.
#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "haze/sampler.h"
#include "haze/tree.h"
#include "haze_bridge.h"

namespace
{

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0)
{
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct Row {
    std::string file;
    long leaves = 0;
    double read_s = 0, convert_s = 0;
    double haze_mb = 0, vdb_mb = 0;
    long samples = 0;
    double haze_ns = 0, vdb_ns = 0, dense_ns = -1;
    double max_diff = 0;
};

std::vector<float> ray_points(const openvdb::FloatGrid &grid, size_t want)
{
    const openvdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
    const openvdb::Vec3d dir = openvdb::Vec3d(0.031, 0.017, 1.0).unit();
    const auto dim = box.dim();
    const double area = double(dim.x()) * dim.y();
    // Enough rays to collect `want` in-leaf points, within reason.
    std::vector<float> pts;
    pts.reserve(want * 3);
    const auto &tree = grid.tree();
    for (double spacing = std::max(1.0, std::sqrt(area / 4096.0)); pts.size() < want * 3;
         spacing *= 0.5) {
        pts.clear();
        for (double x = box.min().x(); x <= box.max().x() && pts.size() < want * 3; x += spacing)
            for (double y = box.min().y(); y <= box.max().y() && pts.size() < want * 3;
                 y += spacing)
                for (double t = 0; t < dim.z() + 2.0 && pts.size() < want * 3; t += 0.5) {
                    const openvdb::Vec3d p =
                        openvdb::Vec3d(x + 0.25, y + 0.125, box.min().z() - 1.0 + 0.1) + dir * t;
                    const openvdb::Coord c = openvdb::Coord::floor(p);
                    if (tree.probeConstLeaf(c) == nullptr)
                        continue;
                    pts.push_back(float(p.x()));
                    pts.push_back(float(p.y()));
                    pts.push_back(float(p.z()));
                }
        if (spacing <= 1.0 / 64)
            break;
    }
    return pts;
}

template <typename F> double best_ns(size_t n, int reps, F &&f)
{
    double best = 1e30;
    for (int r = 0; r < reps; ++r) {
        const auto t0 = Clock::now();
        f();
        best = std::min(best, since(t0) * 1e9 / double(n));
    }
    return best;
}

volatile double g_sink;

Row bench_file(const std::string &path)
{
    Row row;
    row.file = path.substr(path.find_last_of('/') + 1);
    const haze_executor ex = haze_tbb_executor(2);
    haze_tree *tree = nullptr;
    row.read_s = row.convert_s = 1e30;
    for (int r = 0; r < 3; ++r) {
        haze_tree_destroy(tree);
        tree = nullptr;
        haze_vdb_load_stats st{};
        haze_error err{};
        if (haze_vdb_load(path.c_str(), nullptr, &ex, &tree, &st, &err) != HAZE_OK) {
            std::fprintf(stderr, "bench_tree: %s\n", err.message);
            std::exit(1);
        }
        row.read_s = std::min(row.read_s, st.read_s);
        row.convert_s = std::min(row.convert_s, st.convert_s);
        row.vdb_mb = double(st.openvdb_memory_bytes) / 1e6;
    }
    row.leaves = tree->leaf_count;
    row.haze_mb = double(haze_tree_memory_bytes(tree)) / 1e6;

    openvdb::io::File file(path);
    file.open(false);
    auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid(tree->name));
    file.close();

    const std::vector<float> pts = ray_points(*grid, 4000000);
    const size_t n = pts.size() / 3;
    row.samples = long(n);
    std::vector<float> a(n), b(n);
    const int reps = 9;
    row.haze_ns = best_ns(n, reps, [&] {
        haze_accessor acc;
        haze_accessor_init(&acc, tree);
        for (size_t i = 0; i < n; ++i)
            a[i] = haze_sample_trilinear_in_range(&acc, pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]);
    });
    row.vdb_ns = best_ns(n, reps, [&] {
        auto acc = grid->getConstAccessor();
        for (size_t i = 0; i < n; ++i)
            b[i] = openvdb::tools::BoxSampler::sample(
                acc, openvdb::Vec3R(pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]));
    });
    for (size_t i = 0; i < n; ++i)
        row.max_diff = std::max(row.max_diff, double(std::fabs(a[i] - b[i])));

    // The dense array: the active box plus the one-voxel trilinear border.
    openvdb::CoordBBox box = grid->evalActiveVoxelBoundingBox();
    box.expand(2);
    const auto dim = box.dim();
    const double voxels = double(dim.x()) * dim.y() * dim.z();
    if (voxels < 3e8) {
        std::vector<float> dense(static_cast<size_t>(voxels));
        auto acc = grid->getConstAccessor();
        const int nx = dim.x(), ny = dim.y(), nz = dim.z();
        const openvdb::Coord lo = box.min();
        for (int x = 0; x < nx; ++x)
            for (int y = 0; y < ny; ++y)
                for (int z = 0; z < nz; ++z)
                    dense[(size_t(x) * ny + y) * nz + z] = acc.getValue(lo.offsetBy(x, y, z));
        row.dense_ns = best_ns(n, reps, [&] {
            for (size_t i = 0; i < n; ++i) {
                const float x = pts[3 * i] - float(lo.x()), y = pts[3 * i + 1] - float(lo.y()),
                            z = pts[3 * i + 2] - float(lo.z());
                // The same libm-free floor haze uses, so the comparison is of memory layout only.
                const float fx = float(haze_floor_i32(x)), fy = float(haze_floor_i32(y)),
                            fz = float(haze_floor_i32(z));
                const size_t o = (size_t(fx) * ny + size_t(fy)) * nz + size_t(fz);
                const float *c = &dense[o];
                const size_t sy = size_t(nz), sx = size_t(ny) * nz;
                const float u = x - fx, v = y - fy, w = z - fz;
                const float c00 = c[0] + (c[1] - c[0]) * w;
                const float c01 = c[sy] + (c[sy + 1] - c[sy]) * w;
                const float c10 = c[sx] + (c[sx + 1] - c[sx]) * w;
                const float c11 = c[sx + sy] + (c[sx + sy + 1] - c[sx + sy]) * w;
                const float c0 = c00 + (c01 - c00) * v, c1 = c10 + (c11 - c10) * v;
                b[i] = c0 + (c1 - c0) * u;
            }
        });
    }
    double sum = 0;
    for (size_t i = 0; i < n; ++i)
        sum += a[i] + b[i];
    g_sink = sum;
    haze_tree_destroy(tree);
    return row;
}

} // namespace

int main(int argc, char **argv)
{
    static const char usage[] = "usage: bench_tree OUT.csv FILE.vdb...\n"
                                "Times haze's tree against OpenVDB on each file; writes OUT.csv.\n";
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "-h") == 0 || std::strcmp(argv[i], "--help") == 0) {
            std::fputs(usage, stdout);
            return 0;
        }
        if (argv[i][0] == '-') {
            std::fprintf(stderr, "bench_tree: unknown option %s\n%s", argv[i], usage);
            return 2;
        }
    }
    if (argc < 3) {
        std::fputs(usage, stderr);
        return 2;
    }
    openvdb::initialize();
    std::vector<Row> rows;
    for (int i = 2; i < argc; ++i)
        rows.push_back(bench_file(argv[i]));

    std::printf(
        "| file | leaves | read s | convert s (2 thr) | convert/read | haze MB | OpenVDB MB "
        "| haze/OpenVDB mem | samples | haze ns | OpenVDB ns | dense ns | speedup vs "
        "OpenVDB | haze/dense | max diff |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    std::FILE *csv = std::fopen(argv[1], "w");
    if (csv == nullptr) {
        std::fprintf(stderr, "bench_tree: %s: cannot write\n", argv[1]);
        return 1;
    }
    std::fprintf(csv, "file,leaves,read_s,convert_s,haze_mb,openvdb_mb,samples,haze_ns,"
                      "openvdb_ns,dense_ns,max_diff\n");
    double worst_speedup = 1e30;
    for (const Row &r : rows) {
        const double speedup = r.vdb_ns / r.haze_ns;
        worst_speedup = std::min(worst_speedup, speedup);
        char dense[32] = "n/a", ratio[32] = "n/a";
        if (r.dense_ns > 0) {
            std::snprintf(dense, sizeof dense, "%.1f", r.dense_ns);
            std::snprintf(ratio, sizeof ratio, "%.2f", r.haze_ns / r.dense_ns);
        }
        std::printf("| %s | %ld | %.4f | %.4f | %.2f | %.2f | %.2f | %.2f | %ld | %.1f | %.1f | "
                    "%s | %.2fx | %s | %.1e |\n",
                    r.file.c_str(), r.leaves, r.read_s, r.convert_s, r.convert_s / r.read_s,
                    r.haze_mb, r.vdb_mb, r.haze_mb / r.vdb_mb, r.samples, r.haze_ns, r.vdb_ns,
                    dense, speedup, ratio, r.max_diff);
        std::fprintf(csv, "%s,%ld,%.6f,%.6f,%.4f,%.4f,%ld,%.3f,%.3f,%.3f,%.3g\n", r.file.c_str(),
                     r.leaves, r.read_s, r.convert_s, r.haze_mb, r.vdb_mb, r.samples, r.haze_ns,
                     r.vdb_ns, r.dense_ns, r.max_diff);
    }
    std::fclose(csv);
    std::printf("result: trilinear_speedup_vs_openvdb %.2f\n", worst_speedup);
    return 0;
}
