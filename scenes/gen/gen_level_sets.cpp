// haze_gen's level sets: surfaces for the surface tests, the level-set bench and the bundled
// surface-in-smoke scene. Each is OpenVDB's own narrow-band sphere (tools::createLevelSetSphere),
// so its values are exact signed distances within the band.
#include <openvdb/tools/LevelSetSphere.h>

#include <cmath>

#include "gen_volumes.h"

namespace haze_gen
{

namespace
{

openvdb::FloatGrid::Ptr sphere(float radius, const openvdb::Vec3f &center, float voxel,
                               const std::string &name)
{
    auto g = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(radius, center, voxel, 3.0f);
    g->setName(name);
    return g;
}

// A sphere of radius 40 voxels in index space under a rotated, non-uniform scale: an ellipsoid
// in the world, in a grid whose transform vdb_render refuses (it needs uniform voxels).
openvdb::FloatGrid::Ptr ellipsoid()
{
    auto g = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(40.0f, openvdb::Vec3f(0.0f),
                                                                      1.0f, 3.0f);
    openvdb::math::Mat4d m = openvdb::math::Mat4d::identity();
    m.preScale(openvdb::Vec3d(0.03, 0.015, 0.02));
    m.postRotate(openvdb::math::Z_AXIS, 0.5);
    m.postRotate(openvdb::math::X_AXIS, 0.3);
    m.postTranslate(openvdb::Vec3d(0.2, -0.1, 0.0));
    g->setTransform(openvdb::math::Transform::createLinearTransform(m));
    g->setName("ellipsoid");
    return g;
}

} // namespace

bool write_level_sets(const std::string &dir)
{
    write(dir + "/sphere_ls.vdb",
          {sphere(1.0f, openvdb::Vec3f(0.1f, -0.05f, 0.0f), 0.02f, "surface")});
    write(dir + "/ellipsoid_ls.vdb", {ellipsoid()});
    // A level set with no narrow band: nothing active, only the background.
    auto empty = openvdb::FloatGrid::create(0.06f);
    empty->setName("surface");
    empty->setGridClass(openvdb::GRID_LEVEL_SET);
    empty->setTransform(openvdb::math::Transform::createLinearTransform(0.02));
    write(dir + "/empty_ls.vdb", {empty});
    // A liquid drop inside smoke: a sphere level set and a noisy smoke blob around it.
    auto drop = sphere(0.45f, openvdb::Vec3f(0.0f, -0.05f, 0.0f), 0.01f, "surface");
    auto smoke = fog_grid("density");
    smoke->setTransform(openvdb::math::Transform::createLinearTransform(0.01));
    add_blob(*smoke, openvdb::Vec3d(0.0, 0.0, 0.0), 75.0, 17u, 0.45, 14.0);
    add_blob(*smoke, openvdb::Vec3d(35.0, 40.0, -10.0), 40.0, 23u, 0.5, 10.0);
    write(dir + "/drop_in_smoke.vdb", {smoke, drop});
    return true;
}

} // namespace haze_gen
