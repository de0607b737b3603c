// haze_gen's animated volume: puff/puff.0001.vdb ... puff.0024.vdb, a noisy puff of smoke rising
// and spreading over 24 frames at 24 fps, with the velocity that moves it ("vel", world units
// per second: up, and outward from the puff's centre), for sequence benchmarks and tests.
#include "gen_volumes.h"

#include <openvdb/openvdb.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

namespace
{

constexpr int kFrames = 24;
constexpr double kFps = 24.0;
constexpr double kVoxel = 0.1; // world units per voxel

// The puff at frame f (1-based): centre and radius in voxels.
void puff_at(int f, openvdb::Vec3d *centre, double *radius)
{
    const double t = (f - 1) / kFps; // seconds
    *centre = openvdb::Vec3d(0.0, 40.0 * t, 0.0);
    *radius = 14.0 + 12.0 * t;
}

openvdb::Vec3SGrid::Ptr velocity(const openvdb::FloatGrid &density, const openvdb::Vec3d &centre,
                                 double radius)
{
    auto vel = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    vel->setName("vel");
    vel->setVectorType(openvdb::VEC_CONTRAVARIANT_RELATIVE);
    vel->setTransform(density.transform().copy());
    auto acc = vel->getAccessor();
    // d(centre)/dt = 40 voxels/s up; d(radius)/dt = 12 voxels/s outward at the edge. Like a
    // simulation's, the velocity fills the air around the smoke too (out to 8 voxels beyond its
    // box), so that motion blur can carry the smoke there.
    const openvdb::CoordBBox box = density.evalActiveVoxelBoundingBox().expandBy(8);
    for (auto it = box.begin(); it; ++it) {
        const openvdb::Vec3d p = (*it).asVec3d();
        const openvdb::Vec3d out = (p - centre) * (12.0 / radius);
        const openvdb::Vec3d v = (openvdb::Vec3d(0.0, 40.0, 0.0) + out) * kVoxel;
        acc.setValue(*it, openvdb::Vec3s(v));
    }
    return vel;
}

} // namespace

namespace haze_gen
{

void write_puff_sequence(const std::string &dir)
{
    const std::string folder = dir + "/puff";
    std::filesystem::create_directories(folder);
    for (int f = 1; f <= kFrames; ++f) {
        openvdb::Vec3d centre;
        double radius = 0.0;
        puff_at(f, &centre, &radius);
        auto density = fog_grid("density");
        density->setTransform(openvdb::math::Transform::createLinearTransform(kVoxel));
        add_blob(*density, centre, radius, 7u, 0.35, 6.0);
        char name[64];
        std::snprintf(name, sizeof name, "/puff.%04d.vdb", f);
        write(folder + name, {density, velocity(*density, centre, radius)});
    }
    // Motion blur's bad inputs: a velocity with a NaN voxel, and a sequence whose frame 2 has no
    // velocity grid.
    openvdb::Vec3d centre;
    double radius = 0.0;
    puff_at(1, &centre, &radius);
    auto density = fog_grid("density");
    density->setTransform(openvdb::math::Transform::createLinearTransform(kVoxel));
    add_blob(*density, centre, radius, 7u, 0.35, 6.0);
    auto vel = velocity(*density, centre, radius);
    vel->getAccessor().setValue(openvdb::Coord(0, 0, 0), openvdb::Vec3s(0.0f, NAN, 0.0f));
    write(dir + "/velocity_nan.vdb", {density, vel});
    // A file that says its frame rate (12), as the "fps" metadata motion blur reads.
    {
        openvdb::io::File file(dir + "/velocity_fps12.vdb");
        openvdb::MetaMap meta;
        meta.insertMeta("fps", openvdb::DoubleMetadata(12.0));
        file.write({density, velocity(*density, centre, radius)}, meta);
        file.close();
    }
    const std::string gap = dir + "/velocity_gap";
    std::filesystem::create_directories(gap);
    for (int f = 1; f <= 3; ++f) {
        char name[64];
        std::snprintf(name, sizeof name, "/puff.%04d.vdb", f);
        if (f == 2)
            write(gap + name, {density});
        else
            write(gap + name, {density, velocity(*density, centre, radius)});
    }
}

} // namespace haze_gen
