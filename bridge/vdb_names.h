// Private to the bridge: grids by name, as OpenVDB's io::File names them. Several grids may share
// a name (OpenVDB stores them as "name\x1e0", "name\x1e1", ..., shown as "name[N]"), and a grid may
// have the empty name. haze reads "name[N]" as the N-th grid called name, 0-based in file order,
// after a grid called exactly "name[N]"; "[0]" is the first grid with the empty name.
#ifndef HAZE_VDB_NAMES_H
#define HAZE_VDB_NAMES_H

#include <openvdb/openvdb.h>

#include <cstddef>
#include <string>
#include <vector>

#include "haze_bridge.h"

namespace haze_bridge
{

// Starts OpenVDB once (its type registries) and sends its log to stderr without colour: it
// writes to std::cout, and haze's stdout carries only what haze prints (e.g. JSON).
void init_openvdb();

// Of meta (readAllGridMetadata: grouped by name, each name's grids in file order): the position
// of meta[at] among the grids of its name, and how many grids have that name.
size_t name_index(const openvdb::GridPtrVec &meta, size_t at, size_t *name_count = nullptr);

// How haze shows meta[at] to the user: its name, or "name[N]" when the name is shared.
std::string display_name(const openvdb::GridPtrVec &meta, size_t at);

// Every grid of meta with its value type, for error messages: "density (float), Cd (vec3s)".
std::string list_names(const openvdb::GridPtrVec &meta);

// The position in names of the grid want names (see find_grid), or -1; *shared is how many grids
// have the name before "[N]" when want has that form and names no grid.
long find_name(const std::vector<std::string> &names, const std::string &want, size_t *shared);

// Finds the grid `want` names in meta: a grid called exactly want (the first of them), else for
// "name[N]" the N-th grid called name. Fails naming the file and what it has.
haze_status find_grid(const char *path, const openvdb::GridPtrVec &meta, const std::string &want,
                      size_t *at, haze_error *err);

} // namespace haze_bridge

#endif
