// The bridge against OpenVDB itself: every converted value, active state, count and bound is
// compared with what OpenVDB reports for the same grid, and every bad file gets its message.
//
// argv[1] is the folder of generated volumes; argv[2], when given, is ../shared/data (its files
// are checked too when present, and skipped cleanly when not).
#include <openvdb/openvdb.h>
#include <openvdb/tools/Count.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetUtil.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "haze/sampler.h"
#include "haze/tree.h"
#include "haze_bridge.h"

// cmocka last: its macros (fail, skip) would clash with names in the C++ and OpenVDB headers.
#include "support/unit.h"

namespace
{

std::string g_volumes;
std::string g_shared;

bool exists(const std::string &p)
{
    struct stat st;
    return stat(p.c_str(), &st) == 0;
}

std::string vol(const char *name)
{
    return g_volumes + "/" + name;
}

openvdb::GridBase::Ptr read_openvdb(const std::string &path, const std::string &grid)
{
    openvdb::io::File f(path);
    f.open(false);
    auto g = f.readGrid(grid);
    f.close();
    return g;
}

bool same_float(float a, float b)
{
    return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b));
}

// A voxel value as haze holds it: scalars as float, component comp of a vec3 (the color trees).
template <typename T> float as_float(const T &v, int)
{
    return static_cast<float>(v);
}

template <typename T> float as_float(const openvdb::math::Vec3<T> &v, int comp)
{
    return static_cast<float>(v[comp]);
}

// Compares value and active state at one coordinate; counts mismatches instead of failing
// millions of times.
template <typename AccT>
void compare_at(const haze_tree *t, haze_accessor *acc, AccT &vacc, const openvdb::Coord &c,
                int comp, long *bad)
{
    const float want = as_float(vacc.getValue(c), comp);
    const bool on = vacc.isValueOn(c);
    const float got = haze_tree_value(t, c.x(), c.y(), c.z());
    const float got_acc = haze_accessor_value(acc, c.x(), c.y(), c.z());
    const bool got_on = haze_tree_is_active(t, c.x(), c.y(), c.z());
    if (!same_float(want, got) || !same_float(want, got_acc) || on != got_on) {
        if (*bad < 5)
            std::fprintf(stderr, "mismatch at (%d,%d,%d): openvdb %g/%d haze %g/%g/%d\n", c.x(),
                         c.y(), c.z(), double(want), on, double(got), double(got_acc), got_on);
        ++*bad;
    }
}

// Loads the grid with haze (component comp of a vec3 grid through haze_vdb_load_color; by name
// when given, else by the grid's own name) and compares the tree with OpenVDB's.
template <typename GridT>
void check_exact(const std::string &path, const GridT &grid, int comp = 0,
                 const char *name = nullptr)
{
    const std::string pick = name != nullptr ? name : grid.getName();
    haze_tree *t = nullptr;
    haze_error err{};
    const haze_executor ex = haze_tbb_executor(2);
    haze_vdb_load_stats st{};
    constexpr bool vec3 = openvdb::VecTraits<typename GridT::ValueType>::IsVec;
    if (vec3) {
        haze_tree *rgb[3] = {nullptr, nullptr, nullptr};
        if (haze_vdb_load_color(path.c_str(), pick.c_str(), &ex, rgb, &st, &err) != HAZE_OK)
            fail_msg("%s", err.message);
        t = rgb[comp];
        for (int c = 0; c < 3; ++c)
            if (c != comp)
                haze_tree_destroy(rgb[c]);
    } else if (haze_vdb_load(path.c_str(), pick.c_str(), &ex, &t, &st, &err) != HAZE_OK) {
        fail_msg("%s", err.message);
    }
    const auto &tree = grid.tree();
    auto vacc = grid.getConstAccessor();
    haze_accessor acc;
    haze_accessor_init(&acc, t);
    long bad = 0;

    // Counts, like OpenVDB's.
    assert_int_equal(t->active_voxel_count, tree.activeVoxelCount());
    assert_int_equal(t->active_tile_count, tree.activeTileCount());
    const auto counts = tree.nodeCount();
    assert_int_equal(t->leaf_count, counts[0]);
    assert_int_equal(t->lower_count, counts[1]);
    assert_int_equal(t->upper_count, counts[2]);
    assert_true(same_float(t->background, as_float(tree.background(), comp)));
    openvdb::CoordBBox box;
    if (tree.evalActiveVoxelBoundingBox(box)) {
        for (int a = 0; a < 3; ++a) {
            assert_int_equal(t->active_bbox.min[a], box.min()[a]);
            assert_int_equal(t->active_bbox.max[a], box.max()[a]);
        }
        float lo = INFINITY, hi = -INFINITY; // over active voxels and tiles, as minMax does
        for (auto it = tree.cbeginValueOn(); it; ++it) {
            lo = std::fmin(lo, as_float(*it, comp));
            hi = std::fmax(hi, as_float(*it, comp));
        }
        assert_true(same_float(t->active_min, lo));
        assert_true(same_float(t->active_max, hi));
    }

    // Every value (active or not) of every leaf, and the leaf's bounds by brute force.
    for (auto it = tree.cbeginLeaf(); it; ++it) {
        float lo = INFINITY, hi = -INFINITY;
        for (openvdb::Index n = 0; n < 512; ++n) {
            const float v = as_float(it->getValue(n), comp);
            lo = std::fmin(lo, v);
            hi = std::fmax(hi, v);
            compare_at(t, &acc, vacc, it->offsetToGlobalCoord(n), comp, &bad);
        }
        const haze_leaf *hl =
            haze_accessor_leaf(&acc, it->origin().x(), it->origin().y(), it->origin().z());
        assert_non_null(hl);
        if (lo <= hi) {
            assert_true(same_float(hl->min, lo));
            assert_true(same_float(hl->max, hi));
        }
    }
    // Every active tile: its corners and center, and everything around its corners.
    for (auto it = tree.cbeginValueOn(); it; ++it) {
        if (it.isVoxelValue())
            continue;
        openvdb::CoordBBox tb;
        it.getBoundingBox(tb);
        const openvdb::Coord lo = tb.min(), hi = tb.max();
        for (int n = 0; n < 8; ++n) {
            const openvdb::Coord c(n & 4 ? hi.x() : lo.x(), n & 2 ? hi.y() : lo.y(),
                                   n & 1 ? hi.z() : lo.z());
            for (int d = 0; d < 27; ++d)
                compare_at(t, &acc, vacc, c.offsetBy(d / 9 - 1, (d / 3) % 3 - 1, d % 3 - 1), comp,
                           &bad);
        }
        compare_at(t, &acc, vacc, (lo + hi) >> 1, comp, &bad);
    }
    // Internal node bounds against OpenVDB's own node contents.
    using LowerT = typename GridT::TreeType::RootNodeType::ChildNodeType::ChildNodeType;
    std::vector<const LowerT *> lowers;
    tree.getNodes(lowers);
    for (const LowerT *l : lowers) {
        float lo = INFINITY, hi = -INFINITY;
        for (auto v = l->cbeginValueAll(); v; ++v) {
            lo = std::fmin(lo, as_float(*v, comp));
            hi = std::fmax(hi, as_float(*v, comp));
        }
        for (auto c = l->cbeginChildOn(); c; ++c)
            for (openvdb::Index n = 0; n < 512; ++n) {
                lo = std::fmin(lo, as_float(c->getValue(n), comp));
                hi = std::fmax(hi, as_float(c->getValue(n), comp));
            }
        const haze_probe p =
            haze_accessor_probe(&acc, l->origin().x(), l->origin().y(), l->origin().z());
        assert_non_null(p.lower);
        assert_true(same_float(p.lower->min, lo));
        assert_true(same_float(p.lower->max, hi));
    }
    // Random coordinates near and far, and node-boundary coordinates.
    std::mt19937 rng(1234);
    openvdb::CoordBBox around = box;
    around.expand(300);
    std::uniform_int_distribution<int> ux(around.min().x(), around.max().x()),
        uy(around.min().y(), around.max().y()), uz(around.min().z(), around.max().z());
    for (int n = 0; n < 200000; ++n)
        compare_at(t, &acc, vacc, openvdb::Coord(ux(rng), uy(rng), uz(rng)), comp, &bad);
    std::uniform_int_distribution<int> far(-2000000000, 2000000000);
    for (int n = 0; n < 20000; ++n)
        compare_at(t, &acc, vacc, openvdb::Coord(far(rng), far(rng), far(rng)), comp, &bad);
    const int edges[] = {-4097, -4096, -4095, -129, -128, -127, -9,  -8,   -7,   -1,
                         0,     1,     7,     8,    127,  128,  129, 4095, 4096, 4097};
    for (int x : edges)
        for (int y : edges)
            for (int z : edges)
                compare_at(t, &acc, vacc, openvdb::Coord(x, y, z), comp, &bad);
    assert_int_equal(bad, 0);

    // Trilinear reconstruction against OpenVDB's BoxSampler at random points in and around the
    // data. BoxSampler blends in double, haze in float: they agree to float rounding.
    std::uniform_real_distribution<double> fx(around.min().x(), around.max().x()),
        fy(around.min().y(), around.max().y()), fz(around.min().z(), around.max().z());
    for (int n = 0; n < 100000; ++n) {
        const openvdb::Vec3d p(float(fx(rng)), float(fy(rng)), float(fz(rng)));
        const double want = as_float(openvdb::tools::BoxSampler::sample(vacc, p), comp);
        const double got = haze_sample_trilinear(&acc, float(p.x()), float(p.y()), float(p.z()));
        if (!(std::fabs(want - got) <= 2e-6 * (1.0 + std::fabs(want))) &&
            !(std::isnan(want) || std::isinf(want))) {
            if (bad < 5)
                std::fprintf(stderr, "trilinear at (%g,%g,%g): openvdb %.9g haze %.9g\n", p.x(),
                             p.y(), p.z(), want, got);
            ++bad;
        }
    }
    assert_int_equal(bad, 0);

    // The transform: haze's matrix maps index points where OpenVDB does.
    for (int n = 0; n < 10; ++n) {
        const openvdb::Vec3d p(ux(rng) * 0.37, uy(rng) * 1.3, uz(rng) * -0.7);
        const openvdb::Vec3d w = grid.transform().indexToWorld(p);
        for (int a = 0; a < 3; ++a) {
            const double hw = t->index_to_world[a][0] * p[0] + t->index_to_world[a][1] * p[1] +
                              t->index_to_world[a][2] * p[2] + t->index_to_world[a][3];
            assert_true(std::fabs(hw - w[a]) <= 1e-9 * (1.0 + std::fabs(w[a])));
            const double back = t->world_to_index[a][0] * w[0] + t->world_to_index[a][1] * w[1] +
                                t->world_to_index[a][2] * w[2] + t->world_to_index[a][3];
            assert_true(std::fabs(back - p[a]) <= 1e-6 * (1.0 + std::fabs(p[a])));
        }
    }
    // Memory: the haze tree is smaller than OpenVDB's for the same grid.
    assert_true(haze_tree_memory_bytes(t) < st.openvdb_memory_bytes);
    haze_tree_destroy(t);
}

void check_file_exact(const std::string &path)
{
    haze_vdb_grid_info *grids = nullptr;
    int count = 0;
    haze_error err{};
    if (haze_vdb_list(path.c_str(), &grids, &count, &err) != HAZE_OK)
        fail_msg("%s", err.message);
    int checked = 0;
    for (int g = 0; g < count; ++g) {
        if (!grids[g].is_affine)
            continue;
        auto base = read_openvdb(path, grids[g].name);
        // vec3 grids load as color: three trees, each exact against its component.
        if (auto v3 = openvdb::gridPtrCast<openvdb::Vec3SGrid>(base)) {
            for (int c = 0; c < 3; ++c)
                check_exact(path, *v3, c);
            ++checked;
            continue;
        }
        if (auto v3 = openvdb::gridPtrCast<openvdb::Vec3DGrid>(base)) {
            for (int c = 0; c < 3; ++c)
                check_exact(path, *v3, c);
            ++checked;
            continue;
        }
        if (!grids[g].is_scalar)
            continue;
        if (auto fg = openvdb::gridPtrCast<openvdb::FloatGrid>(base))
            check_exact(path, *fg);
        else if (auto dg = openvdb::gridPtrCast<openvdb::DoubleGrid>(base))
            check_exact(path, *dg);
        ++checked;
    }
    std::free(grids);
    assert_true(checked > 0);
}

void generated_volumes_are_exact(void **)
{
    for (const char *f :
         {"cloud.vdb", "fog_sphere.vdb", "cloud_field.vdb", "tiles.vdb", "rotated_far.vdb",
          "multi.vdb", "double.vdb", "half.vdb", "root_tile.vdb", "plume.vdb", "color.vdb"})
        check_file_exact(vol(f));
}

// A level set used as fog is OpenVDB's own sdfToFogVolume of the same grid, voxel for voxel (every
// voxel of the band and around it, and the tiles), and that is the closed form: 1 inside, 0
// outside, -v / background across the inner half of the band.
void level_set_fog_matches_sdf_to_fog_volume(void **)
{
    std::vector<std::string> files = {vol("sphere_ls.vdb")};
    if (!g_shared.empty() && exists(g_shared + "/real/openvdb_sphere_ls.vdb"))
        files.push_back(g_shared + "/real/openvdb_sphere_ls.vdb");
    for (const std::string &path : files) {
        haze_tree *t = nullptr;
        haze_error err;
        assert_int_equal(haze_vdb_load_fog(path.c_str(), nullptr, nullptr, &t, nullptr, &err),
                         HAZE_OK);
        openvdb::io::File f(path);
        f.open(false);
        auto sdf = openvdb::gridPtrCast<openvdb::FloatGrid>(f.readGrid(f.beginName().gridName()));
        f.close();
        const float bg = sdf->background();
        auto fog = sdf->deepCopy();
        openvdb::tools::sdfToFogVolume(*fog);
        assert_true(t->background == 0.0f);
        assert_int_equal(t->active_voxel_count, fog->activeVoxelCount());
        const openvdb::CoordBBox box = sdf->evalActiveVoxelBoundingBox().expandBy(4);
        auto sacc = sdf->getConstAccessor();
        auto facc = fog->getConstAccessor();
        uint64_t inside = 0, band = 0;
        for (auto it = box.begin(); it != box.end(); ++it) {
            const openvdb::Coord c = *it;
            const float h = haze_tree_value(t, c.x(), c.y(), c.z());
            if (!same_float(h, facc.getValue(c)))
                fail_msg("%s: voxel (%d,%d,%d): haze %g, sdfToFogVolume %g", path.c_str(), c.x(),
                         c.y(), c.z(), (double)h, (double)facc.getValue(c));
            const float v = sacc.getValue(c);
            const double want = v >= 0.0f ? 0.0 : std::min(1.0, (double)v / -(double)bg);
            if (!(std::fabs((double)h - want) <= 1e-6))
                fail_msg("%s: voxel (%d,%d,%d) sdf %g: fog %g, closed form %g", path.c_str(), c.x(),
                         c.y(), c.z(), (double)v, (double)h, want);
            inside += h == 1.0f;
            band += h > 0.0f && h < 1.0f;
        }
        assert_true(inside > 1000 && band > 1000);
        haze_tree_destroy(t);
    }
}

void shared_volumes_are_exact(void **)
{
    const char *files[] = {"sphere_fog.vdb",
                           "cloud_sparse.vdb",
                           "smoke_plume.vdb",
                           "tiles_const.vdb",
                           "hard_thin_shell.vdb",
                           "real/openvdb_smoke1.vdb",
                           "real/openvdb_sphere_ls.vdb",
                           "real/usd_densityAndHeat.vdb",
                           "real/blender_fire_0050.vdb"};
    if (g_shared.empty() || !exists(g_shared + "/MANIFEST.txt"))
        skip();
    for (const char *f : files) {
        const std::string p = g_shared + "/" + f;
        if (exists(p))
            check_file_exact(p);
    }
}

void double_grids_round_to_float(void **)
{
    haze_tree *t = nullptr;
    assert_int_equal(
        haze_vdb_load(vol("double.vdb").c_str(), nullptr, nullptr, &t, nullptr, nullptr), HAZE_OK);
    // The generator wrote 1/3 + 1e-3*(81x + 9y + z) in double.
    for (int x = -9; x < 9; ++x)
        for (int z = -9; z < 9; ++z) {
            const double want = 1.0 / 3.0 + 1e-3 * (x * 81 + 2 * 9 + z);
            assert_true(same_float(haze_tree_value(t, x, 2, z), static_cast<float>(want)));
        }
    assert_string_equal(t->value_type, "double");
    assert_float_equal(haze_tree_value(t, 200, 100, 100), 0.1f, 0.0f);
    haze_tree_destroy(t);
}

void half_grids_load_as_their_halves(void **)
{
    haze_tree *t = nullptr;
    assert_int_equal(
        haze_vdb_load(vol("half.vdb").c_str(), "density", nullptr, &t, nullptr, nullptr), HAZE_OK);
    assert_string_equal(t->value_type, "half");
    // Written as 1/3 + 1e-4 n: after the 16-bit round trip each value is within half's relative
    // precision (2^-11) of it, and exactly OpenVDB's read value (checked by the exactness test).
    for (int n = 0; n < 8000; n += 7) {
        const float want = 1.0f / 3.0f + 1e-4f * float(n);
        const float got = haze_tree_value(t, n / 400, (n / 20) % 20, n % 20);
        assert_true(std::fabs(got - want) <= want * 4.9e-4f);
    }
    haze_tree_destroy(t);
}

// names.vdb holds three grids named "density" (257, 925 and 2109 voxels) and an unnamed one (4169).
// "density[N]" is the N-th of them and "[0]" the unnamed one, each exactly the grid OpenVDB's
// io::File reads for the same name (it stores them as "density\x1eN" and "\x1e0").
void shared_names_pick_each_grid(void **)
{
    const std::string p = vol("names.vdb");
    const char *names[] = {"density[0]", "density[1]", "density[2]", "[0]"};
    const openvdb::Index64 voxels[] = {257, 925, 2109, 4169};
    for (int k = 0; k < 4; ++k) {
        auto g = openvdb::gridPtrCast<openvdb::FloatGrid>(read_openvdb(p, names[k]));
        assert_true(g != nullptr);
        assert_int_equal(g->activeVoxelCount(), voxels[k]);
        check_exact(p, *g, 0, names[k]);
        haze_vdb_counts c;
        assert_int_equal(haze_vdb_count(p.c_str(), names[k], &c, nullptr), HAZE_OK);
        assert_int_equal(c.active_voxels, voxels[k]);
    }
    // A plain name is the first of its grids, as in OpenVDB.
    auto first = openvdb::gridPtrCast<openvdb::FloatGrid>(read_openvdb(p, "density"));
    check_exact(p, *first, 0, "density");

    haze_vdb_grid_info *grids = nullptr;
    int count = 0;
    assert_int_equal(haze_vdb_list(p.c_str(), &grids, &count, nullptr), HAZE_OK);
    assert_int_equal(count, 4);
    for (int i = 1; i < 4; ++i) {
        assert_string_equal(grids[i].name, "density");
        assert_int_equal(grids[i].name_index, i - 1);
        assert_int_equal(grids[i].name_count, 3);
        assert_int_equal(haze_vdb_find(grids, count, names[i - 1]), i);
    }
    assert_int_equal(grids[0].name_count, 1);
    assert_int_equal(haze_vdb_find(grids, count, "[0]"), 0);
    assert_int_equal(haze_vdb_find(grids, count, "density[3]"), -1);
    std::free(grids);
    haze_vdb_counts none;
    haze_error why{};
    assert_int_equal(haze_vdb_count(p.c_str(), nullptr, &none, &why), HAZE_ERR_INVALID_ARG);
    assert_string_equal(why.message, (p + ": a grid must be named").c_str());

    // One past the last: one line naming the file, the name and how many there are.
    haze_tree *t = nullptr;
    haze_error err{};
    assert_int_equal(haze_vdb_load(p.c_str(), "density[3]", nullptr, &t, nullptr, &err),
                     HAZE_ERR_NOT_FOUND);
    assert_null(t);
    assert_string_equal(err.message, (p + ": no grid 'density[3]': the file has 3 grids named "
                                          "'density' (density[0] to density[2])")
                                         .c_str());
}

// Runs fn with stdout and stderr going to files; returns what each received.
template <typename Fn> void capture(Fn &&fn, std::string *out, std::string *errs)
{
    std::fflush(stdout);
    std::fflush(stderr);
    const int saved[2] = {dup(1), dup(2)};
    std::FILE *files[2] = {std::tmpfile(), std::tmpfile()};
    dup2(fileno(files[0]), 1);
    dup2(fileno(files[1]), 2);
    fn();
    std::fflush(stdout);
    std::fflush(stderr);
    dup2(saved[0], 1);
    dup2(saved[1], 2);
    std::string *got[2] = {out, errs};
    for (int i = 0; i < 2; ++i) {
        close(saved[i]);
        std::rewind(files[i]);
        got[i]->clear();
        for (int c; (c = std::fgetc(files[i])) != EOF;)
            got[i]->push_back(static_cast<char>(c));
        std::fclose(files[i]);
    }
}

// OpenVDB logs to std::cout in colour, e.g. a warning when asked for a name several grids share.
// Once the bridge has started OpenVDB its log goes to stderr without colour, never to stdout,
// which carries haze's output (e.g. JSON).
void openvdb_log_goes_to_stderr_without_colour(void **)
{
    const std::string p = vol("names.vdb");
    haze_vdb_grid_info *grids = nullptr;
    int count = 0;
    assert_int_equal(haze_vdb_list(p.c_str(), &grids, &count, nullptr), HAZE_OK);
    std::free(grids);
    std::string out, errs;
    capture([&] { read_openvdb(p, "density"); }, &out, &errs);
    assert_string_equal(out.c_str(), "");
    assert_non_null(std::strstr(errs.c_str(), "has more than one grid named \"density\""));
    assert_null(std::strchr(errs.c_str(), '\x1b'));
}

void default_grid_is_density_else_first_scalar(void **)
{
    haze_tree *t = nullptr;
    assert_int_equal(
        haze_vdb_load(vol("multi.vdb").c_str(), nullptr, nullptr, &t, nullptr, nullptr), HAZE_OK);
    assert_string_equal(t->name, "density");
    haze_tree_destroy(t);
    assert_int_equal(
        haze_vdb_load(vol("multi.vdb").c_str(), "temperature", nullptr, &t, nullptr, nullptr),
        HAZE_OK);
    assert_string_equal(t->name, "temperature");
    haze_tree_destroy(t);
}

// Loads only what is asked for: with the last grid's voxel data cut off, the first still loads.
void only_the_named_grid_is_read(void **)
{
    std::ifstream in(vol("multi.vdb"), std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string cut = vol("multi_cut_tail.vdb");
    std::ofstream(cut, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size() - 200));
    haze_tree *t = nullptr;
    haze_error err{};
    if (haze_vdb_load(cut.c_str(), "density", nullptr, &t, nullptr, &err) != HAZE_OK)
        fail_msg("%s", err.message);
    haze_tree_destroy(t);
    t = nullptr;
    // The velocity grid is the one cut: reading it (through OpenVDB's counts) fails cleanly.
    haze_vdb_counts c;
    assert_int_not_equal(haze_vdb_count(cut.c_str(), "velocity", &c, &err), HAZE_OK);
    assert_non_null(std::strstr(err.message, cut.c_str()));
    std::remove(cut.c_str());
}

// The bridge reads a grid from memory (its table entry and data behind the file's header), and
// through io::File where that layout does not fit: an instance grid (sharing another grid's tree),
// or a name two grids share. Each way gives OpenVDB's own values, for the first grid of a file,
// one after others, an instance and a shared name (io::File reads the first of those).
void every_layout_reads_exactly(void **)
{
    auto make = [](const char *name, float v, int shift) {
        auto g = openvdb::FloatGrid::create(0.0f);
        g->setName(name);
        auto acc = g->getAccessor();
        for (int i = 0; i < 40; ++i)
            acc.setValue(openvdb::Coord(i + shift, (i * 7) % 19, (i * 3) % 23), v + 0.25f * i);
        return g;
    };
    const std::string path = vol("layouts.vdb");
    {
        openvdb::GridPtrVec grids;
        auto first = make("first", 1.0f, 0), second = make("second", 2.0f, 5);
        auto inst = openvdb::FloatGrid::create(second->treePtr()); // shares second's tree
        inst->setName("instance");
        grids.push_back(first);
        grids.push_back(second);
        grids.push_back(inst);
        grids.push_back(make("twice", 3.0f, 9));
        grids.push_back(make("twice", 4.0f, 13));
        openvdb::io::File(path).write(grids);
    }
    for (const char *name : {"first", "second", "instance", "twice"}) {
        auto g = openvdb::gridPtrCast<openvdb::FloatGrid>(read_openvdb(path, name));
        assert_non_null(g.get());
        assert_true(g->activeVoxelCount() == 40);
        check_exact(path, *g);
    }
    std::remove(path.c_str());
}

// One bad input: status, message naming the file, and the problem in words.
void expect_error(const std::string &path, const char *grid, const char *problem)
{
    haze_tree *t = nullptr;
    haze_error err{};
    const haze_status s = haze_vdb_load(path.c_str(), grid, nullptr, &t, nullptr, &err);
    if (s == HAZE_OK)
        fail_msg("%s: loaded, expected an error '%s'", path.c_str(), problem);
    assert_null(t);
    assert_true(std::strncmp(err.message, path.c_str(), path.size()) == 0);
    if (std::strstr(err.message, problem) == nullptr)
        fail_msg("message '%s' does not say '%s'", err.message, problem);
    assert_null(std::strchr(err.message, '\n'));
}

void bad_inputs_give_one_line_errors(void **)
{
    const std::string empty = vol("empty.vdb"), text = vol("text.vdb");
    std::ofstream(empty, std::ios::binary).close();
    std::ofstream(text) << "this is not a VDB file, just text\n";
    expect_error(vol("missing.vdb"), nullptr, "No such file");
    expect_error(g_volumes, nullptr, "is a directory");
    expect_error(empty, nullptr, "file is empty");
    expect_error(text, nullptr, "not an OpenVDB file");
    expect_error(vol("truncated.vdb"), nullptr, "truncated");
    expect_error(vol("multi.vdb"), "nope",
                 "no grid named 'nope' (the file has: density (float), "
                 "temperature (float), velocity (vec3s))");
    expect_error(vol("vec3_only.vdb"), nullptr, "no scalar (float or double) grid");
    expect_error(vol("multi.vdb"), "velocity", "grid 'velocity' has type vec3s");
    expect_error(vol("frustum.vdb"), nullptr, "non-affine transform (NonlinearFrustumMap)");
    std::remove(empty.c_str());
    std::remove(text.c_str());
}

// A double voxel or tile beyond float's range would load as infinity, which renders as nothing:
// it is an error naming the grid, the count and where the first one is. The largest float loads.
void doubles_beyond_float_are_errors(void **)
{
    const std::string path = vol("double_overflow.vdb");
    for (int where = 0; where < 3; ++where) {
        auto g = openvdb::DoubleGrid::create(0.0);
        g->setName("density");
        auto acc = g->getAccessor();
        acc.setValue(openvdb::Coord(1, 2, 3), 0.5);
        if (where == 0)
            acc.setValue(openvdb::Coord(9, -4, 7), 1e300);
        else if (where == 1)
            acc.setValue(openvdb::Coord(9, -4, 7), -1e39);
        else
            g->tree().addTile(1, openvdb::Coord(64, 0, 0), 1e40, true);
        openvdb::io::File(path).write({g});
        expect_error(path, nullptr,
                     where == 0
                         ? "grid 'density': 1 value is beyond float's range (1e+300 at [9, -4, 7])"
                     : where == 1 ? "(-1e+39 at [9, -4, 7])"
                                  : "(1e+40 at [64, 0, 0])");
    }
    auto g = openvdb::DoubleGrid::create(0.0);
    g->setName("density");
    g->getAccessor().setValue(openvdb::Coord(9, -4, 7), static_cast<double>(FLT_MAX));
    openvdb::io::File(path).write({g});
    haze_tree *t = nullptr;
    assert_int_equal(haze_vdb_load(path.c_str(), nullptr, nullptr, &t, nullptr, nullptr), HAZE_OK);
    assert_true(haze_tree_value(t, 9, -4, 7) == FLT_MAX);
    haze_tree_destroy(t);
    std::remove(path.c_str());
}

// A file cut anywhere fails with a message (never a crash, hang or a silently partial tree).
// Color grids: three trees named after the components, values as OpenVDB's (vec3d rounded to
// float); a scalar grid or no name is a one-line error and leaves no tree.
void color_grids_load_per_component(void **)
{
    haze_tree *rgb[3] = {nullptr, nullptr, nullptr};
    haze_error err{};
    if (haze_vdb_load_color(vol("color.vdb").c_str(), "Cd", nullptr, rgb, nullptr, &err) != HAZE_OK)
        fail_msg("%s", err.message);
    assert_string_equal(rgb[0]->name, "Cd.x");
    assert_string_equal(rgb[2]->name, "Cd.z");
    assert_string_equal(rgb[1]->value_type, "vec3d");
    assert_true(same_float(haze_tree_value(rgb[0], 3, -2, 5), static_cast<float>(0.01 * 15)));
    assert_true(same_float(haze_tree_value(rgb[1], 3, -2, 5), static_cast<float>(0.5 - 0.02)));
    assert_true(
        same_float(haze_tree_value(rgb[2], 3, -2, 5), static_cast<float>(1.0 / 3.0 + 5e-3)));
    assert_true(same_float(haze_tree_value(rgb[1], 260, 3, 3), 0.5f));    // the 8^3 tile
    assert_true(same_float(haze_tree_value(rgb[2], 4200, 10, 10), 0.5f)); // the 128^3 tile
    assert_true(same_float(haze_tree_value(rgb[0], 4200, 10, 10), 1.0f));
    for (int c = 0; c < 3; ++c)
        haze_tree_destroy(rgb[c]);
    const std::string p = vol("color.vdb");
    for (const char *grid : {"density", "", "nothing"}) {
        rgb[0] = rgb[1] = rgb[2] = nullptr;
        assert_int_not_equal(haze_vdb_load_color(p.c_str(), grid, nullptr, rgb, nullptr, &err),
                             HAZE_OK);
        assert_null(rgb[0]);
        assert_null(rgb[2]);
        assert_non_null(std::strstr(err.message, p.c_str()));
        assert_null(std::strchr(err.message, '\n'));
    }
    assert_non_null(std::strstr(err.message, "no grid named 'nothing'"));
    haze_vdb_load_color(p.c_str(), "density", nullptr, rgb, nullptr, &err);
    assert_non_null(
        std::strstr(err.message, "has type float; a color grid must be vec3s or vec3d"));
    haze_vdb_load_color(p.c_str(), "", nullptr, rgb, nullptr, &err);
    assert_non_null(std::strstr(err.message, "a color grid must be named"));
}

void truncation_anywhere_is_an_error(void **)
{
    std::ifstream in(vol("fog_sphere.vdb"), std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string cut = vol("cut.vdb");
    const size_t n = bytes.size();
    const size_t lengths[] = {4,    8,    12,     20,    40,    100,      200,    400,
                              1000, 4000, n / 10, n / 3, n / 2, n - 1000, n - 10, n - 1};
    for (size_t len : lengths) {
        std::ofstream(cut, std::ios::binary).write(bytes.data(), std::streamsize(len));
        haze_tree *t = nullptr;
        haze_error err{};
        const haze_status s = haze_vdb_load(cut.c_str(), nullptr, nullptr, &t, nullptr, &err);
        if (s == HAZE_OK)
            fail_msg("cut at %zu of %zu bytes loaded without error", len, n);
        assert_null(t);
        assert_true(std::strncmp(err.message, cut.c_str(), cut.size()) == 0);
    }
    std::remove(cut.c_str());
}

void listing_reads_metadata(void **)
{
    haze_vdb_grid_info *grids = nullptr;
    int count = 0;
    assert_int_equal(haze_vdb_list(vol("multi.vdb").c_str(), &grids, &count, nullptr), HAZE_OK);
    assert_int_equal(count, 3);
    assert_string_equal(grids[0].name, "density");
    assert_string_equal(grids[0].grid_class, "fog volume");
    assert_true(grids[0].is_scalar);
    assert_string_equal(grids[2].value_type, "vec3s");
    assert_false(grids[2].is_scalar);
    assert_string_equal(grids[2].grid_class, "staggered");
    std::free(grids);
    assert_int_equal(haze_vdb_list(vol("frustum.vdb").c_str(), &grids, &count, nullptr), HAZE_OK);
    assert_false(grids[0].is_affine);
    std::free(grids);
}

} // namespace

int main(int argc, char **argv)
{
    if (argc < 2) {
        std::fprintf(stderr, "usage: test_vdb VOLUME_DIR [SHARED_DATA_DIR]\n");
        return 2;
    }
    g_volumes = argv[1];
    g_shared = argc > 2 ? argv[2] : "";
    openvdb::initialize();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(generated_volumes_are_exact),
        cmocka_unit_test(shared_volumes_are_exact),
        cmocka_unit_test(level_set_fog_matches_sdf_to_fog_volume),
        cmocka_unit_test(double_grids_round_to_float),
        cmocka_unit_test(half_grids_load_as_their_halves),
        cmocka_unit_test(default_grid_is_density_else_first_scalar),
        cmocka_unit_test(only_the_named_grid_is_read),
        cmocka_unit_test(every_layout_reads_exactly),
        cmocka_unit_test(bad_inputs_give_one_line_errors),
        cmocka_unit_test(doubles_beyond_float_are_errors),
        cmocka_unit_test(color_grids_load_per_component),
        cmocka_unit_test(truncation_anywhere_is_an_error),
        cmocka_unit_test(listing_reads_metadata),
        cmocka_unit_test(shared_names_pick_each_grid),
        cmocka_unit_test(openvdb_log_goes_to_stderr_without_colour),
    };
    return cmocka_run_group_tests_name("vdb", tests, nullptr, nullptr);
}
