// Private to the bridge: the byte-level pre-validator of .vdb files. OpenVDB trusts the lengths,
// counts and chunk sizes a file states; these checks read the same fields with every one bounded
// by the file, so a cut or corrupt file gives one error line instead of a hang, a huge allocation
// or a heap overflow inside OpenVDB. vdb_validate.cpp checks the file, its header, grid table and
// grid descriptions; vdb_validate_voxels.cpp a grid's topology and voxel chunks.
#ifndef HAZE_VDB_VALIDATE_H
#define HAZE_VDB_VALIDATE_H

#include <openvdb/openvdb.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "haze_bridge.h"

namespace haze_bridge
{

// One entry of a file's grid table: where the grid's parts lie.
struct GridEnd {
    std::string name;        // as OpenVDB names the grid: shared by grids of the same name
    std::string unique_name; // as the table stores it: "name\x1eN" for the N-th of a shared name
    std::string type;        // the tree type, e.g. "Tree_float_5_4_3"
    std::string parent;      // the grid whose tree this one shares (an instance), or ""
    int64_t descriptor;      // where its entry in the grid table starts
    int64_t grid;            // where the grid's description starts
    int64_t block; // where the voxel data starts: metadata, transform and topology lie before
    int64_t end;
};

// Where a file's grids lie, from its grid table (check_complete).
struct FileLayout {
    uint32_t version = 0;
    int64_t file_size = 0;
    int64_t count_pos = 0; // the grid count: the header and file metadata end here
    std::vector<GridEnd> grids;
};

// Checks the things OpenVDB reports badly or not at all: missing, directory, empty, not a VDB.
haze_status check_file(const char *path, haze_error *err);

// Fails when the grid table is cut, when any grid's description (metadata, transform, topology)
// lies past the end of the file, or when the voxel data of the named grid (every grid when grid is
// NULL; none when "") does (check_voxels_present). The table goes to *layout when it is not NULL.
haze_status check_complete(const char *path, const char *grid, haze_error *err,
                           FileLayout *layout = nullptr);

// Fails when the voxel data of grid `grid` (every grid when NULL; none when "") lies past the end
// of the file: its own, and for an instance its parent's, which hold its tree.
haze_status check_voxels_present(const char *path, const FileLayout &layout, const char *grid,
                                 haze_error *err);

// Checks a grid's bytes [g.grid, g.end) (data, relative to g.grid): every chunk of its voxel data
// against the node it fills. half is the grid's saveFloatAsHalf() as OpenVDB reads it. True when
// the layout is consistent or not one this check knows.
bool check_voxel_data(const unsigned char *data, size_t size, uint32_t version, const GridEnd &g,
                      bool half);

// The voxel data io::File will read for grid `name`: every grid of that name, or the grid an
// instance shares its tree with, each checked by check_voxel_data (half from the metadata OpenVDB
// read). HAZE_OK when consistent.
haze_status check_grids_voxels(const char *path, const FileLayout &layout, const std::string &name,
                               const openvdb::GridPtrVec &meta, haze_error *err);

// The error check_voxel_data's refusal of grid `grid` is reported with.
haze_status corrupt_voxels(const char *path, const std::string &grid, haze_error *err);

// Bytes a map of this type occupies in a file (what Map::write writes, a fixed layout per type),
// or -1 when OpenVDB does not know the type.
int64_t map_bytes(const std::string &type);

// Reads n bytes at offset `at` of fd into dst; false when the file ends first or a read fails.
bool pread_all(int fd, void *dst, size_t n, int64_t at);

} // namespace haze_bridge

#endif
