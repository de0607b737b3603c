// The small files the loader tests read (tests/test_vdb.cpp, tests/test_cli.c), written by haze_gen
// beside the scenes' volumes:
//   multi.vdb        density + temperature (float) + velocity (vec3s)
//   vec3_only.vdb    one vec3s grid, no scalar grid
//   frustum.vdb      a float grid under a frustum (non-affine) map
//   double.vdb       a double grid
//   half.vdb         a float grid saved as 16-bit halves
//   root_tile.vdb    an active tile at the root level (4096^3) beside a leaf
//   color.vdb        "density" (float) and "Cd" (vec3d): voxels with distinct components and
//                    active 8^3 and 128^3 tiles, on the same topology
//   truncated.vdb    the first 60% of fog_sphere.vdb
//   nonfinite.vdb    float grids whose values are all NaN ("all_nan"), finite but one +inf
//                    ("max_inf"), finite but one -inf ("min_ninf"), one -inf and one +inf
//                    ("both_inf"), and a NaN background ("nan_background")
//   names.vdb        three grids named "density" (balls of radius 4, 6, 8 voxels, values 0.25,
//                    0.5, 1) and an unnamed one (radius 10, value 2)
#include "gen_volumes.h"

#include <openvdb/math/Maps.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>
#include <vector>

namespace haze_gen
{

using openvdb::Coord;
using openvdb::Vec3d;

bool write_loader_volumes(const std::string &dir, const openvdb::FloatGrid::Ptr &sphere)
{
    auto temperature = fog_grid("temperature");
    add_blob(*temperature, Vec3d(0, 10, 0), 12.0, 9, 0.3, 4.0);
    auto velocity = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    velocity->setName("velocity");
    velocity->setGridClass(openvdb::GRID_STAGGERED);
    {
        auto acc = velocity->getAccessor();
        for (int x = 0; x < 16; ++x)
            for (int y = 0; y < 16; ++y)
                acc.setValue(Coord(x, y, 0), openvdb::Vec3s(float(x), float(y), 1.0f));
    }
    write(dir + "/multi.vdb", {sphere, temperature, velocity});
    write(dir + "/vec3_only.vdb", {velocity});

    auto frustum = fog_grid("density");
    frustum->tree().setValue(Coord(1, 2, 3), 1.0f);
    openvdb::math::MapBase::Ptr fmap(new openvdb::math::NonlinearFrustumMap(
        openvdb::BBoxd(Vec3d(0, 0, 0), Vec3d(10, 10, 10)), 0.5, 5.0));
    frustum->setTransform(openvdb::math::Transform::Ptr(new openvdb::math::Transform(fmap)));
    write(dir + "/frustum.vdb", {frustum});

    auto dbl = openvdb::DoubleGrid::create(0.0);
    dbl->setName("density");
    dbl->setGridClass(openvdb::GRID_FOG_VOLUME);
    {
        auto acc = dbl->getAccessor();
        for (int x = -9; x < 9; ++x)
            for (int y = -9; y < 9; ++y)
                for (int z = -9; z < 9; ++z)
                    acc.setValue(Coord(x, y, z), 1.0 / 3.0 + 1e-3 * (x * 81 + y * 9 + z));
    }
    dbl->tree().fill(openvdb::CoordBBox(Coord(128, 0, 0), Coord(255, 127, 127)), 0.1, true);
    write(dir + "/double.vdb", {dbl});

    auto halfg = fog_grid("density");
    {
        auto acc = halfg->getAccessor();
        for (int x = 0; x < 20; ++x)
            for (int y = 0; y < 20; ++y)
                for (int z = 0; z < 20; ++z)
                    acc.setValue(Coord(x, y, z), 1.0f / 3.0f + 1e-4f * float(x * 400 + y * 20 + z));
    }
    halfg->setSaveFloatAsHalf(true);
    write(dir + "/half.vdb", {halfg});

    {
        const float inf = std::numeric_limits<float>::infinity(),
                    nan = std::numeric_limits<float>::quiet_NaN();
        auto grid = [](const char *name, float a, float b, float background, float mid = 0.5f) {
            auto g = openvdb::FloatGrid::create(background);
            g->setName(name);
            auto acc = g->getAccessor();
            for (int x = 0; x < 4; ++x)
                acc.setValue(Coord(x, 0, 0), x == 0 ? a : (x == 3 ? b : mid * float(x)));
            return g;
        };
        write(dir + "/nonfinite.vdb",
              {grid("all_nan", nan, nan, 0.0f, nan), grid("max_inf", 0.25f, inf, 0.0f),
               grid("min_ninf", -inf, 2.0f, 0.0f), grid("both_inf", -inf, inf, 0.0f),
               grid("nan_background", 0.25f, 2.0f, nan)});
    }

    auto rt = fog_grid("density");
    rt->tree().addTile(3, Coord(4096, 0, 0), 0.125f, true);
    rt->tree().setValue(Coord(-5, -6, -7), 0.5f);
    write(dir + "/root_tile.vdb", {rt});

    // A vec3d color grid with an 8^3 and a 128^3 tile beside a density grid of its topology.
    auto cdd = openvdb::Vec3DGrid::create(openvdb::Vec3d(0.0));
    cdd->setName("Cd");
    auto cdens = fog_grid("density");
    {
        auto acc = cdd->getAccessor();
        auto dacc = cdens->getAccessor();
        for (int x = -12; x < 12; ++x)
            for (int y = -12; y < 12; ++y)
                for (int z = -12; z < 12; ++z) {
                    acc.setValue(Coord(x, y, z), openvdb::Vec3d(0.01 * (x + 12), 0.5 + 0.01 * y,
                                                                1.0 / 3.0 + 1e-3 * z));
                    dacc.setValue(Coord(x, y, z), 0.5f);
                }
    }
    cdd->tree().addTile(1, Coord(256, 0, 0), openvdb::Vec3d(0.25, 0.5, 0.75), true);
    cdd->tree().addTile(2, Coord(4096, 0, 0), openvdb::Vec3d(1.0, 0.0, 0.5), true);
    cdens->tree().addTile(1, Coord(256, 0, 0), 1.0f, true);
    cdens->tree().addTile(2, Coord(4096, 0, 0), 1.0f, true);
    write(dir + "/color.vdb", {cdens, cdd});

    // Names as OpenVDB allows them: one shared by three grids, and the empty name.
    openvdb::GridPtrVec named;
    for (int g = 0; g < 4; ++g) {
        auto ball = fog_grid(g < 3 ? "density" : "");
        const int r = 4 + 2 * g;
        for (int x = -r; x <= r; ++x)
            for (int y = -r; y <= r; ++y)
                for (int z = -r; z <= r; ++z)
                    if (x * x + y * y + z * z <= r * r)
                        ball->tree().setValue(Coord(x, y, z), 0.25f * float(1 << g));
        named.push_back(ball);
    }
    write(dir + "/names.vdb", named);

    // A file cut short in the middle of its voxel data.
    std::ifstream in(dir + "/fog_sphere.vdb", std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream out(dir + "/truncated.vdb", std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size() * 6 / 10));
    if (!out) {
        std::fprintf(stderr, "haze_gen: %s/truncated.vdb: cannot write\n", dir.c_str());
        return false;
    }
    return true;
}

} // namespace haze_gen
