// Private to the bridge: OpenVDB grid to haze tree.
#ifndef HAZE_VDB_CONVERT_H
#define HAZE_VDB_CONVERT_H

#include <openvdb/openvdb.h>

#include "haze_bridge.h"

namespace haze_bridge
{

// Converts a loaded float or double grid (5-4-3 tree) into a haze tree through the C builder,
// freeing the grid's leaf values as they are copied: the grid keeps its topology and tiles, and
// its memUsage() shrinks by the values (take it before). path is only used in messages. Throws
// nothing it does not catch itself except std::bad_alloc.
haze_status convert_grid(openvdb::GridBase &grid, const char *path, const haze_executor *ex,
                         haze_tree **out, haze_error *err);

// Converts a loaded vec3s or vec3d grid into three haze trees, one per component (x, y, z), each
// with the grid's topology; with finite (a velocity) a non-finite value is an error naming its
// voxel. On failure none is left. The grid's leaf values are freed as convert_grid does.
haze_status convert_vec3_grid(openvdb::GridBase &grid, const char *path, const haze_executor *ex,
                              bool finite, haze_tree *out[3], haze_error *err);

// Turns a level set grid (float or double) into OpenVDB's fog volume of its interior, in place
// (tools::sdfToFogVolume); fails naming path and shown (the grid's name) for any other grid.
haze_status sdf_to_fog(openvdb::GridBase &grid, const char *path, const char *shown,
                       haze_error *err);

// Hands the heap's free pages back to the system (glibc's malloc_trim; nothing elsewhere). OpenVDB
// allocates nodes and leaf values one by one, and what they free mid-heap stays counted in the
// process's memory until asked for.
void release_free_memory();

// The grid's class as haze names it (haze_grid_class_name).
haze_grid_class grid_class_of(const openvdb::GridBase &grid);

// Copies the grid's affine index-to-world map into m (column-vector convention). Returns false
// when the map is not linear.
bool affine_matrix(const openvdb::math::Transform &xform, double m[4][4]);

} // namespace haze_bridge

#endif
