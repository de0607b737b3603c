// Private to the bridge: OpenVDB grid to haze tree.
#ifndef HAZE_VDB_CONVERT_H
#define HAZE_VDB_CONVERT_H

#include <openvdb/openvdb.h>

#include "haze_bridge.h"

namespace haze_bridge
{

// Converts a loaded float or double grid (5-4-3 tree) into a haze tree through the C builder.
// path is only used in messages. Throws nothing it does not catch itself except std::bad_alloc.
haze_status convert_grid(const openvdb::GridBase &grid, const char *path, const haze_executor *ex,
                         haze_tree **out, haze_error *err);

// Converts a loaded vec3s or vec3d grid into three haze trees, one per component (x, y, z), each
// with the grid's topology; with finite (a velocity) a non-finite value is an error naming its
// voxel. On failure none is left.
haze_status convert_vec3_grid(const openvdb::GridBase &grid, const char *path,
                              const haze_executor *ex, bool finite, haze_tree *out[3],
                              haze_error *err);

// Turns a level set grid (float or double) into OpenVDB's fog volume of its interior, in place
// (tools::sdfToFogVolume); fails naming path and shown (the grid's name) for any other grid.
haze_status sdf_to_fog(openvdb::GridBase &grid, const char *path, const char *shown,
                       haze_error *err);

// The grid's class as haze names it (haze_grid_class_name).
haze_grid_class grid_class_of(const openvdb::GridBase &grid);

// Copies the grid's affine index-to-world map into m (column-vector convention). Returns false
// when the map is not linear.
bool affine_matrix(const openvdb::math::Transform &xform, double m[4][4]);

} // namespace haze_bridge

#endif
