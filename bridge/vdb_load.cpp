// Opening .vdb files: grid listing and selection, loading and counting, timing. The byte-level
// checks that run before OpenVDB reads a file are in vdb_validate.h.
#include "haze_bridge.h"
#include "vdb_convert.h"
#include "vdb_grid_stream.h"
#include "vdb_names.h"
#include "vdb_validate.h"

#include <openvdb/io/File.h>
#include <openvdb/io/Stream.h>
#include <openvdb/openvdb.h>

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>
#include <string>
#include <vector>

namespace
{

using haze_bridge::check_complete;
using haze_bridge::check_file;
using haze_bridge::check_grids_voxels;
using haze_bridge::check_voxel_data;
using haze_bridge::FileLayout;
using haze_bridge::find_grid;
using haze_bridge::GridEnd;
using haze_bridge::init_openvdb;
using haze_bridge::list_names;
using haze_bridge::pread_all;

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0)
{
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Whether the voxel data of grid g (of the open file fd) is consistent (check_voxel_data): its
// bytes are read for the check and dropped again before OpenVDB parses them. False as well, with
// *readable false, when they cannot be read.
bool voxels_consistent(int fd, const FileLayout &layout, const GridEnd &g, bool half,
                       bool *readable)
{
    const size_t n = static_cast<size_t>(g.end - g.grid);
    std::unique_ptr<unsigned char[]> bytes(new unsigned char[n ? n : 1]); // pread fills it
    *readable = pread_all(fd, bytes.get(), n, g.grid);
    return *readable && check_voxel_data(bytes.get(), n, layout.version, g, half);
}

// Reads grid g through io::Stream: the file's header and metadata, a grid count of 1, then that
// grid's table entry and data, read from the file a window at a time (io::File reads through
// std::ifstream, which makes two lseek calls per leaf; holding the grid's bytes while OpenVDB
// builds the grid would add their size to the load's peak). The bytes OpenVDB parses are the
// same; nullptr (io::File then) when the layout does not allow it: an instance grid
// (check_complete has refused files without grid offsets).
openvdb::GridBase::Ptr read_streamed(const char *path, const FileLayout &layout, const GridEnd *g,
                                     bool half, bool *corrupt)
{
    *corrupt = false;
    if (!g->parent.empty() || g->end < g->descriptor || g->grid < g->descriptor)
        return nullptr;
    struct File {
        int fd;
        ~File()
        {
            if (fd >= 0)
                ::close(fd);
        }
    } file{::open(path, O_RDONLY | O_CLOEXEC)};
    const int fd = file.fd;
    if (fd < 0)
        return nullptr;
    bool readable = false;
    if (!voxels_consistent(fd, layout, *g, half, &readable)) {
        *corrupt = readable;
        return nullptr;
    }
    haze_bridge::GridStreamBuffer buffer(fd, static_cast<size_t>(layout.count_pos), g->descriptor,
                                         static_cast<size_t>(g->end - g->descriptor));
    if (!buffer.ok())
        return nullptr;
    std::istream is(&buffer);
    openvdb::io::Stream stream(is, false);
    openvdb::GridPtrVecPtr grids = stream.getGrids();
    if (!grids || grids->size() != 1 || !(*grids)[0])
        return nullptr;
    return (*grids)[0];
}

bool is_scalar_type(const std::string &t)
{
    return t == "float" || t == "double";
}

bool is_vec3_type(const std::string &t)
{
    return t == "vec3s" || t == "vec3d";
}

void copy_str(char *dst, size_t n, const std::string &src)
{
    std::snprintf(dst, n, "%s", src.c_str());
}

// What a load reads: one scalar grid (as stored, or a level set's interior as fog), or a named
// vec3 grid (a color grid, or a velocity grid, whose values must also be finite).
enum class Kind { scalar, fog, color, velocity };

bool is_vec3_kind(Kind k)
{
    return k == Kind::color || k == Kind::velocity;
}

// Picks the grid to read from the metadata (a scalar one, or a named vec3 one for color or
// velocity) as its position in grids; fails with a message naming what the file has.
haze_status pick_grid(const char *path, const openvdb::GridPtrVec &grids, const char *want,
                      Kind kind, size_t *picked, haze_error *err)
{
    const bool vec3 = is_vec3_kind(kind);
    const char *noun = kind == Kind::velocity ? "velocity" : "color";
    if (vec3 && (want == nullptr || want[0] == '\0'))
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: a %s grid must be named", path, noun);
    if (want != nullptr && want[0] != '\0') {
        haze_status s = find_grid(path, grids, want, picked, err);
        if (s != HAZE_OK && kind == Kind::velocity && err != nullptr) {
            char msg[HAZE_ERROR_MESSAGE_SIZE];
            std::snprintf(msg, sizeof msg, "%s", err->message);
            haze_fail(err, s, "%s; Houdini names the velocity 'vel', Blender 'velocity'", msg);
        }
        if (s != HAZE_OK)
            return s;
        const std::string &type = grids[*picked]->valueType();
        if (vec3 && !is_vec3_type(type))
            return haze_fail(err, HAZE_ERR_UNSUPPORTED,
                             "%s: grid '%s' has type %s; a %s grid must be vec3s or vec3d", path,
                             want, type.c_str(), noun);
        if (!vec3 && !is_scalar_type(type))
            return haze_fail(err, HAZE_ERR_UNSUPPORTED,
                             "%s: grid '%s' has type %s; haze needs a scalar float or double grid",
                             path, want, type.c_str());
        return HAZE_OK;
    }
    for (size_t i = 0; i < grids.size(); ++i)
        if (grids[i]->getName() == "density" && is_scalar_type(grids[i]->valueType())) {
            *picked = i;
            return HAZE_OK;
        }
    for (size_t i = 0; i < grids.size(); ++i)
        if (is_scalar_type(grids[i]->valueType())) {
            *picked = i;
            return HAZE_OK;
        }
    return haze_fail(err, HAZE_ERR_UNSUPPORTED,
                     "%s: no scalar (float or double) grid in the file (the file has: %s)", path,
                     list_names(grids).c_str());
}

haze_status out_of_memory(const char *path, haze_error *err)
{
    return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY,
                     "%s: out of memory reading the file (a corrupt size field can ask for more "
                     "than any machine has)",
                     path);
}

// Runs body() and returns its status, turning an exception into one error line naming the file:
// OpenVDB reports a corrupt file by throwing, and no exception may cross the C ABI.
template <typename Body> haze_status guard(const char *path, haze_error *err, Body &&body)
{
    try {
        return body();
    } catch (const std::bad_alloc &) {
        return out_of_memory(path, err);
    } catch (const std::exception &e) {
        // OpenVDB prefixes its messages with the exception class; keep them but on one line.
        return haze_fail(err, HAZE_ERR_PARSE, "%s: cannot read VDB file: %s", path, e.what());
    } catch (...) {
        return haze_fail(err, HAZE_ERR_PARSE, "%s: cannot read VDB file", path);
    }
}

// The writer's file_bbox_min/max metadata (Vec3i, inclusive), when present and not empty.
void file_bbox(const openvdb::GridBase &g, haze_vdb_grid_info *out)
{
    const auto lo = g.getMetadata<openvdb::Vec3IMetadata>("file_bbox_min");
    const auto hi = g.getMetadata<openvdb::Vec3IMetadata>("file_bbox_max");
    if (!lo || !hi)
        return;
    for (int a = 0; a < 3; ++a) {
        out->file_bbox.min[a] = lo->value()[a];
        out->file_bbox.max[a] = hi->value()[a];
        if (out->file_bbox.min[a] > out->file_bbox.max[a])
            return;
    }
    out->has_file_bbox = true;
}

haze_status list_grids(const char *path, haze_vdb_grid_info **grids, int *count, haze_error *err)
{
    init_openvdb();
    // Listing reads metadata only; the grid table must be whole, the voxel data need not.
    haze_status s = check_complete(path, "", err);
    if (s != HAZE_OK)
        return s;
    openvdb::io::File file(path);
    file.open(false);
    openvdb::GridPtrVecPtr meta = file.readAllGridMetadata();
    const openvdb::MetaMap::Ptr file_meta = file.getMetadata();
    file.close();
    const openvdb::Metadata::Ptr creator = file_meta ? (*file_meta)["creator"] : nullptr;
    const std::string creator_text = creator ? creator->str() : std::string();
    const openvdb::Metadata::Ptr fps_meta = file_meta ? (*file_meta)["fps"] : nullptr;
    const double fps = fps_meta ? std::strtod(fps_meta->str().c_str(), nullptr) : 0.0;
    const size_t n = meta->size();
    auto *out = static_cast<haze_vdb_grid_info *>(std::calloc(n ? n : 1, sizeof **grids));
    if (out == nullptr)
        return out_of_memory(path, err);
    // Owned until handed back: OpenVDB may throw below (a nearly singular transform).
    std::unique_ptr<haze_vdb_grid_info, void (*)(void *)> owned(out, std::free);
    for (size_t i = 0; i < n; ++i) {
        const openvdb::GridBase &g = *(*meta)[i];
        copy_str(out[i].name, sizeof out[i].name, g.getName());
        copy_str(out[i].value_type, sizeof out[i].value_type, g.valueType());
        copy_str(out[i].grid_class, sizeof out[i].grid_class,
                 haze_grid_class_name(haze_bridge::grid_class_of(g)));
        copy_str(out[i].transform, sizeof out[i].transform, g.transform().mapType());
        out[i].is_scalar = is_scalar_type(g.valueType());
        out[i].is_affine = g.transform().isLinear();
        out[i].saved_as_half = g.saveFloatAsHalf();
        size_t name_count = 1;
        out[i].name_index = static_cast<int>(haze_bridge::name_index(*meta, i, &name_count));
        out[i].name_count = static_cast<int>(name_count);
        copy_str(out[i].creator, sizeof out[i].creator, creator_text);
        out[i].fps = std::isfinite(fps) && fps > 0.0 ? fps : 0.0;
        if (out[i].is_affine)
            (void)haze_bridge::affine_matrix(g.transform(), out[i].index_to_world);
        file_bbox(g, &out[i]);
    }
    *grids = owned.release();
    *count = static_cast<int>(n);
    return HAZE_OK;
}

// Reads meta[at] (of file, open, with its layout): the n-th grid of its name is the n-th entry of
// that name in the grid table, as both keep the file's order.
haze_status read_grid(const char *path, const FileLayout &layout, openvdb::io::File &file,
                      const openvdb::GridPtrVec &meta, size_t at, openvdb::GridBase::Ptr *out,
                      haze_error *err)
{
    const std::string &name = meta[at]->getName();
    size_t nth = haze_bridge::name_index(meta, at);
    const GridEnd *entry = nullptr;
    for (const auto &e : layout.grids)
        if (e.name == name && nth-- == 0) {
            entry = &e;
            break;
        }
    if (entry == nullptr)
        return haze_fail(err, HAZE_ERR_PARSE, "%s: grid '%s' is missing from the grid table", path,
                         name.c_str());
    // Read only the chosen grid's voxels, once they are known to be all there.
    haze_status s = haze_bridge::check_voxels_present(path, layout, name.c_str(), err);
    if (s != HAZE_OK)
        return s;
    bool corrupt = false;
    *out = read_streamed(path, layout, entry, meta[at]->saveFloatAsHalf(), &corrupt);
    if (corrupt)
        return haze_bridge::corrupt_voxels(path, name, err);
    if (!*out) {
        if ((s = check_grids_voxels(path, layout, name, meta, err)) != HAZE_OK)
            return s;
        // io::File finds a grid by the name it was stored under: "name[N]" for the N-th.
        *out = file.readGrid(openvdb::io::GridDescriptor::nameAsString(entry->unique_name));
    }
    return HAZE_OK;
}

// haze_vdb_load (one scalar grid into out[0]) and haze_vdb_load_color (a vec3 grid into
// out[0..2]). On failure out may hold trees; the caller destroys them.
haze_status load_grid(const char *path, const char *grid, Kind kind, const haze_executor *ex,
                      haze_tree **out, haze_vdb_load_stats *stats, haze_error *err)
{
    init_openvdb();
    FileLayout layout;
    haze_status s = check_complete(path, "", err, &layout);
    if (s != HAZE_OK)
        return s;
    const auto t0 = Clock::now();
    openvdb::io::File file(path);
    file.open(false);
    openvdb::GridPtrVecPtr meta = file.readAllGridMetadata();
    size_t at = 0;
    if ((s = pick_grid(path, *meta, grid, kind, &at, err)) != HAZE_OK)
        return s;
    const openvdb::GridBase &picked = *(*meta)[at];
    if (!picked.transform().isLinear())
        return haze_fail(err, HAZE_ERR_UNSUPPORTED,
                         "%s: grid '%s' has a non-affine transform (%s); haze supports "
                         "affine maps only",
                         path, haze_bridge::display_name(*meta, at).c_str(),
                         picked.transform().mapType().c_str());
    openvdb::GridBase::Ptr loaded;
    if ((s = read_grid(path, layout, file, *meta, at, &loaded, err)) != HAZE_OK)
        return s;
    file.close();
    const double read_s = seconds_since(t0);
    const auto t1 = Clock::now();
    // Before the conversion, which frees the grid's values as it goes.
    const uint64_t openvdb_bytes = loaded->memUsage();
    if (kind == Kind::fog &&
        (s = haze_bridge::sdf_to_fog(*loaded, path, haze_bridge::display_name(*meta, at).c_str(),
                                     err)) != HAZE_OK)
        return s;
    s = is_vec3_kind(kind)
            ? haze_bridge::convert_vec3_grid(*loaded, path, ex, kind == Kind::velocity, out, err)
            : haze_bridge::convert_grid(*loaded, path, ex, out, err);
    if (s != HAZE_OK)
        return s;
    if (stats != nullptr)
        copy_str(stats->transform, sizeof stats->transform, loaded->transform().mapType());
    // What is left of OpenVDB's grid (its nodes) goes back to the system before the render.
    loaded.reset();
    meta.reset();
    haze_bridge::release_free_memory();
    if (stats != nullptr) {
        stats->read_s = read_s;
        stats->convert_s = seconds_since(t1);
        stats->openvdb_memory_bytes = openvdb_bytes;
    }
    return HAZE_OK;
}

// haze_vdb_load and haze_vdb_load_color: out[0..n-1] are trees on success, all NULL on failure.
haze_status load_trees(const char *path, const char *grid, Kind kind, const haze_executor *ex,
                       haze_tree **out, haze_vdb_load_stats *stats, haze_error *err)
{
    const int n = is_vec3_kind(kind) ? 3 : 1;
    for (int c = 0; c < n; ++c)
        out[c] = nullptr;
    haze_status s = check_file(path, err);
    if (s == HAZE_OK)
        s = guard(path, err, [&] { return load_grid(path, grid, kind, ex, out, stats, err); });
    if (s != HAZE_OK)
        for (int c = 0; c < n; ++c) {
            haze_tree_destroy(out[c]);
            out[c] = nullptr;
        }
    return s;
}

haze_status count_grid(const char *path, const char *grid, haze_vdb_counts *out, haze_error *err)
{
    init_openvdb();
    FileLayout layout;
    haze_status s = check_complete(path, "", err, &layout);
    if (s != HAZE_OK)
        return s;
    openvdb::io::File file(path);
    file.open(false);
    openvdb::GridPtrVecPtr meta = file.readAllGridMetadata();
    size_t at = 0;
    if (grid == nullptr)
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: a grid must be named", path);
    if ((s = find_grid(path, *meta, grid, &at, err)) != HAZE_OK)
        return s;
    openvdb::GridBase::Ptr g;
    if ((s = read_grid(path, layout, file, *meta, at, &g, err)) != HAZE_OK)
        return s;
    file.close();
    const openvdb::TreeBase &tree = g->baseTree();
    out->active_voxels = tree.activeVoxelCount();
    out->active_tiles = tree.activeTileCount();
    const std::vector<openvdb::Index32> counts = tree.nodeCount();
    out->leaf_nodes = counts.size() > 0 ? counts[0] : 0;
    out->lower_nodes = counts.size() > 1 ? counts[1] : 0;
    out->upper_nodes = counts.size() > 2 ? counts[2] : 0;
    openvdb::CoordBBox box;
    if (tree.evalActiveVoxelBoundingBox(box)) {
        for (int a = 0; a < 3; ++a) {
            out->index_bbox.min[a] = box.min()[a];
            out->index_bbox.max[a] = box.max()[a];
        }
    } else {
        for (int a = 0; a < 3; ++a) {
            out->index_bbox.min[a] = 0;
            out->index_bbox.max[a] = -1;
        }
    }
    out->openvdb_memory_bytes = g->memUsage();
    out->is_affine = haze_bridge::affine_matrix(g->transform(), out->index_to_world);
    return HAZE_OK;
}

} // namespace

extern "C" haze_status haze_vdb_list(const char *path, haze_vdb_grid_info **grids, int *count,
                                     haze_error *err)
{
    *grids = nullptr;
    *count = 0;
    const haze_status s = check_file(path, err);
    if (s != HAZE_OK)
        return s;
    return guard(path, err, [&] { return list_grids(path, grids, count, err); });
}

extern "C" haze_status haze_vdb_load(const char *path, const char *grid, const haze_executor *ex,
                                     haze_tree **out, haze_vdb_load_stats *stats, haze_error *err)
{
    return load_trees(path, grid, Kind::scalar, ex, out, stats, err);
}

extern "C" haze_status haze_vdb_load_fog(const char *path, const char *grid,
                                         const haze_executor *ex, haze_tree **out,
                                         haze_vdb_load_stats *stats, haze_error *err)
{
    return load_trees(path, grid, Kind::fog, ex, out, stats, err);
}

extern "C" haze_status haze_vdb_load_color(const char *path, const char *grid,
                                           const haze_executor *ex, haze_tree *out[3],
                                           haze_vdb_load_stats *stats, haze_error *err)
{
    return load_trees(path, grid, Kind::color, ex, out, stats, err);
}

extern "C" haze_status haze_vdb_load_velocity(const char *path, const char *grid,
                                              const haze_executor *ex, haze_tree *out[3],
                                              haze_vdb_load_stats *stats, haze_error *err)
{
    return load_trees(path, grid, Kind::velocity, ex, out, stats, err);
}

extern "C" haze_status haze_vdb_count(const char *path, const char *grid, haze_vdb_counts *out,
                                      haze_error *err)
{
    std::memset(out, 0, sizeof *out);
    const haze_status s = check_file(path, err);
    if (s != HAZE_OK)
        return s;
    return guard(path, err, [&] { return count_grid(path, grid, out, err); });
}
