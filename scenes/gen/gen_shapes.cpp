// shapes.vdb: solid shapes of constant density with soft edges two voxels wide, overlapping in
// depth (a sphere, a smaller denser sphere in front of it, a tilted torus around both and a box),
// for the illustration scenes: their boundaries, silhouettes and halos are clean features, with no
// noise inside. Voxel size 1/64, about 2 world units across.
#include "gen_volumes.h"

#include <openvdb/tools/Prune.h>

#include <algorithm>
#include <cmath>

namespace haze_gen
{

namespace
{

// Density of a shape from its signed distance d (voxels): value inside, 0 outside, linear over
// the two voxels around the surface.
double soft(double d, double value)
{
    return value * std::clamp(0.5 - d / 2.0, 0.0, 1.0);
}

double sphere(double x, double y, double z, double cx, double cy, double cz, double r)
{
    return std::sqrt((x - cx) * (x - cx) + (y - cy) * (y - cy) + (z - cz) * (z - cz)) - r;
}

} // namespace

openvdb::FloatGrid::Ptr make_shapes()
{
    auto g = fog_grid("density");
    g->setTransform(openvdb::math::Transform::createLinearTransform(1.0 / 64.0));
    auto acc = g->getAccessor();
    const double tilt = 60.0 * 3.141592653589793 / 180.0, ct = std::cos(tilt), st = std::sin(tilt);
    for (int x = -64; x <= 64; ++x)
        for (int y = -56; y <= 56; ++y)
            for (int z = -56; z <= 56; ++z) {
                double v = soft(sphere(x, y, z, -12, 0, 0, 34), 0.5);
                v = std::max(v, soft(sphere(x, y, z, 26, 14, 30, 16), 1.0));
                // The torus: major radius 44, minor 6, its axis tilted 60 degrees about x.
                const double ty = ct * (y + 6) - st * (z - 6), tz = st * (y + 6) + ct * (z - 6);
                const double ring = std::sqrt(x * x + tz * tz) - 44.0;
                v = std::max(v, soft(std::sqrt(ring * ring + ty * ty) - 6.0, 0.8));
                // The box: half sizes 12, 9, 12 around (22, -34, -30).
                const double bx = std::abs(x - 22) - 12, by = std::abs(y + 34) - 9,
                             bz = std::abs(z + 30) - 12;
                const double out = std::sqrt(std::max(bx, 0.0) * std::max(bx, 0.0) +
                                             std::max(by, 0.0) * std::max(by, 0.0) +
                                             std::max(bz, 0.0) * std::max(bz, 0.0));
                v = std::max(v, soft(out + std::min(std::max(bx, std::max(by, bz)), 0.0), 0.3));
                if (v > 0.0)
                    acc.setValue(openvdb::Coord(x, y, z), static_cast<float>(v));
            }
    openvdb::tools::prune(g->tree());
    return g;
}

} // namespace haze_gen
