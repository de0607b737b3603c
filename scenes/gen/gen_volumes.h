// haze_gen's shared pieces: the grid helpers of gen_volumes.cpp and the loader test files of
// gen_loader_volumes.cpp. Everything is a pure function of the code.
#ifndef HAZE_GEN_VOLUMES_H
#define HAZE_GEN_VOLUMES_H

#include <openvdb/openvdb.h>

#include <cstdint>
#include <string>

namespace haze_gen
{

// An empty fog-volume float grid (background 0) called name.
openvdb::FloatGrid::Ptr fog_grid(const std::string &name);

// Adds a noisy blob of radius r (voxels) at c: density falls from 1 to 0 at the displaced edge.
void add_blob(openvdb::FloatGrid &grid, const openvdb::Vec3d &c, double r, uint32_t seed,
              double noise_amp, double noise_scale);

// Writes grids to path with openvdb::io::File; throws on failure.
void write(const std::string &path, const openvdb::GridPtrVec &grids);

// Writes the loader test files into dir (sphere is fog_sphere.vdb's grid, which dir already
// holds); false, with a message on stderr, when one cannot be written.
bool write_loader_volumes(const std::string &dir, const openvdb::FloatGrid::Ptr &sphere);

// Writes the level sets (gen_level_sets.cpp) into dir: sphere_ls.vdb, ellipsoid_ls.vdb (a
// non-uniform transform), empty_ls.vdb (no narrow band), drop_in_smoke.vdb (a sphere in smoke).
bool write_level_sets(const std::string &dir);
// Writes the animated puff (gen_sequence.cpp): dir/puff/puff.0001.vdb ... puff.0024.vdb, each
// with its density and velocity ("vel"); throws on failure.
void write_puff_sequence(const std::string &dir);

// shapes.vdb's grid: clean solid shapes for the illustration scenes (gen_shapes.cpp).
openvdb::FloatGrid::Ptr make_shapes();

} // namespace haze_gen

#endif
