// The pre-validator's file-level checks: the file itself, its header and file metadata, its grid
// table, and each grid's description, read with every length checked against the file size to
// learn where each grid's data ends. OpenVDB itself trusts these fields: a file cut short inside
// its last grid loads without complaint (the missing bytes come back as garbage), and a cut inside
// the metadata can make it loop over a garbage entry count. The layout is OpenVDB's
// Archive::readHeader, MetaMap::readMeta and GridDescriptor::read.
#include "vdb_validate.h"
#include "vdb_readers.h"

#include <openvdb/io/DelayedLoadMetadata.h>
#include <openvdb/io/GridDescriptor.h>

#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <utility>

namespace haze_bridge
{

namespace
{

// What OpenVDB writes first: the 64-bit magic number 0x56444220, little-endian.
constexpr unsigned char kMagic[4] = {0x20, 0x42, 0x44, 0x56};

// A DelayedLoadMetadata value as its readValue reads it, whatever its size field says: a leaf
// count, then a mask and a table of sizes, each either a Blosc frame or raw. Its reads must end
// within `bytes` (then OpenVDB skips the rest, as this walk does), and a frame must state about the
// size its table needs (OpenVDB reserves what the frame states).
bool skip_delayed_load(BoundedReader &r, uint32_t bytes, int64_t file_size)
{
    if (bytes == 0)
        return true;
    const int64_t start = r.pos();
    uint32_t count = 0, size = 0;
    if (!r.pod(&count) || static_cast<int64_t>(count) > file_size / 64)
        return false;
    for (int table = 0; table < 2; ++table) {
        const uint64_t want = uint64_t(count) * (table == 0 ? 1 : 8); // int8 masks, int64 sizes
        if (!r.pod(&size))
            return false;
        if (table == 1 && size == UINT32_MAX)
            break; // no size table
        if (size == 0) {
            if (!r.skip(static_cast<int64_t>(want)))
                return false;
            continue;
        }
        // The writer compresses its padded table: the frame may state more than the table needs,
        // not arbitrarily more.
        uint32_t head[4] = {0, 0, 0, 0};
        if (size < 16 || !r.pod(&head) || head[1] < want || head[1] > 2 * want + 1024 ||
            !r.skip(size - 16))
            return false;
    }
    const int64_t used = r.pos() - start;
    return used <= static_cast<int64_t>(bytes) && r.skip(bytes - used);
}

// Skips a MetaMap (MetaMap::readMeta: a count, then name, type name and sized value per entry),
// reading each value as OpenVDB does. A registered fixed-size type is read at its own size,
// whatever the entry's size field says, so the two must agree or OpenVDB would go on from a
// different byte than this walk and read garbage as lengths (found by tests/fuzz). Strings and
// unregistered types are read at the size field; delayed-load metadata by skip_delayed_load (a
// garbage leaf count makes OpenVDB allocate and clear that many entries: every leaf stores at least
// its 64-byte value mask, so the count cannot exceed file_size / 64).
bool skip_meta_map(BoundedReader &r, int64_t file_size)
{
    uint32_t meta_count = 0;
    if (!r.pod(&meta_count))
        return false;
    for (uint32_t m = 0; m < meta_count; ++m) {
        std::string name, type;
        uint32_t bytes = 0;
        if (!r.str(&name) || !r.str(&type) || !r.pod(&bytes))
            return false;
        if (type == openvdb::io::DelayedLoadMetadata::staticTypeName()) {
            if (!skip_delayed_load(r, bytes, file_size))
                return false;
            continue;
        }
        if (type != openvdb::StringMetadata::staticTypeName() &&
            openvdb::Metadata::isRegisteredType(type)) {
            const openvdb::Metadata::Ptr value = openvdb::Metadata::createMetadata(type);
            if (value && value->size() != bytes)
                return false;
        }
        if (!r.skip(bytes))
            return false;
    }
    return true;
}

// Checks a grid's own description (OpenVDB's Archive::readGrid: compression flags, MetaMap::
// readMeta, Transform::read, the root of Tree::readTopology) against the bytes before its voxel
// data. OpenVDB trusts its counts: a garbage metadata count or root tile count makes it loop for
// minutes or allocate terabytes (found by tests/fuzz). Returns false when a count or length
// cannot fit.
bool check_description(std::istream &is, int64_t file_size, uint32_t version, const GridEnd &g)
{
    if (g.block > file_size)
        return true; // reported as a cut description by the caller
    BoundedReader r(is, g.block);
    if (!r.seek(g.grid))
        return false;
    if (version >= openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION && !r.skip(4))
        return false;
    if (!skip_meta_map(r, file_size))
        return false;
    if (version < openvdb::OPENVDB_FILE_VERSION_GRID_INSTANCING)
        return true; // older layouts put the transform after the topology: not checked
    std::string map_type;
    if (!r.str(&map_type))
        return false;
    const int64_t mb = map_bytes(map_type);
    if (!g.parent.empty())
        return mb < 0 || r.skip(mb); // an instance: its topology is its parent's
    int64_t value_bytes = 0;
    if (g.type == "Tree_float_5_4_3")
        value_bytes = 4;
    else if (g.type == "Tree_double_5_4_3")
        value_bytes = 8;
    if (mb < 0 || value_bytes == 0)
        return true; // an unknown map or value type: OpenVDB reports those itself
    int32_t buffers = 0;
    uint32_t tiles = 0, children = 0;
    if (!r.skip(mb) || !r.pod(&buffers) || !r.skip(value_bytes) || !r.pod(&tiles) ||
        !r.pod(&children))
        return false;
    // A root tile is a coordinate, a value and an active flag; a child at least its coordinate
    // and its two 32^3-bit masks.
    const double need = static_cast<double>(tiles) * static_cast<double>(12 + value_bytes + 1) +
                        static_cast<double>(children) * (12.0 + 2.0 * 4096.0);
    return need <= static_cast<double>(g.block - r.pos());
}

// Fills ends with each grid's end offset; returns false when the header or table is cut or
// malformed. *has_offsets is false for stream archives that record no offsets (check_complete
// refuses them).
bool read_grid_table(std::istream &is, int64_t size, std::vector<GridEnd> *ends, bool *has_offsets,
                     uint32_t *file_version, int64_t *count_pos)
{
    BoundedReader r(is, size);
    uint32_t version = 0, a = 0, b = 0;
    char flag = 1;
    if (!r.skip(8) || !r.pod(&version))
        return false;
    if (!r.pod(&a) || !r.pod(&b)) // library major/minor, or minor/patch before 211
        return false;
    if (version < 211)
        version = 100 * version + 10 * a + b;
    *file_version = version;
    if (version >= 212 && !r.pod(&flag))
        return false;
    *has_offsets = flag != 0;
    if (version >= openvdb::OPENVDB_FILE_VERSION_SELECTIVE_COMPRESSION &&
        version < openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION && !r.skip(1))
        return false;
    if (!r.skip(version >= openvdb::OPENVDB_FILE_VERSION_BOOST_UUID ? 36 : 16))
        return false;
    if (!skip_meta_map(r, size))
        return false;
    if (!*has_offsets)
        return true;
    int32_t grid_count = 0;
    *count_pos = r.pos();
    if (!r.pod(&grid_count) || grid_count < 0)
        return false;
    for (int32_t g = 0; g < grid_count; ++g) {
        std::string unique, type, parent;
        int64_t grid_pos = 0, block_pos = 0, end_pos = 0;
        const int64_t descriptor = r.pos();
        if (!r.str(&unique) || !r.str(&type))
            return false;
        if (version >= openvdb::OPENVDB_FILE_VERSION_GRID_INSTANCING && !r.str(&parent))
            return false;
        if (!r.pod(&grid_pos) || !r.pod(&block_pos) || !r.pod(&end_pos))
            return false;
        // An instance grid (sharing its parent's tree) records no voxel data: block_pos is 0 and
        // its description (metadata and transform) runs to end_pos.
        if (!parent.empty() && block_pos == 0)
            block_pos = end_pos;
        if (grid_pos < r.pos() || block_pos < grid_pos || end_pos < block_pos)
            return false;
        ends->push_back({openvdb::io::GridDescriptor::stripSuffix(unique), unique, type,
                         parent.empty() ? parent : openvdb::io::GridDescriptor::stripSuffix(parent),
                         descriptor, grid_pos, block_pos, end_pos});
        if (g + 1 < grid_count && !r.seek(end_pos))
            return false; // the next descriptor would lie past the end
    }
    return true;
}

} // namespace

haze_status check_file(const char *path, haze_error *err)
{
    if (path == nullptr || path[0] == '\0')
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "(no file): no .vdb file name given");
    struct stat st;
    if (stat(path, &st) != 0)
        return haze_fail(err, HAZE_ERR_IO, "%s: %s", path, std::strerror(errno));
    if (S_ISDIR(st.st_mode))
        return haze_fail(err, HAZE_ERR_IO, "%s: is a directory, not a .vdb file", path);
    if (!S_ISREG(st.st_mode))
        return haze_fail(err, HAZE_ERR_IO, "%s: not a regular file", path);
    if (st.st_size == 0)
        return haze_fail(err, HAZE_ERR_PARSE, "%s: file is empty, not a VDB file", path);
    std::FILE *f = std::fopen(path, "rb");
    if (f == nullptr)
        return haze_fail(err, HAZE_ERR_IO, "%s: %s", path, std::strerror(errno));
    unsigned char head[8] = {0};
    const size_t got = std::fread(head, 1, sizeof head, f);
    std::fclose(f);
    if (got < sizeof head || std::memcmp(head, kMagic, sizeof kMagic) != 0 || head[4] || head[5] ||
        head[6] || head[7])
        return haze_fail(err, HAZE_ERR_PARSE, "%s: not an OpenVDB file (no VDB magic number)",
                         path);
    return HAZE_OK;
}

int64_t map_bytes(const std::string &type)
{
    try {
        openvdb::math::MapBase::Ptr map = openvdb::math::MapRegistry::createMap(type);
        if (!map)
            return -1;
        std::ostringstream os(std::ios_base::binary);
        map->write(os);
        return static_cast<int64_t>(os.str().size());
    } catch (...) {
        return -1;
    }
}

haze_status check_voxels_present(const char *path, const FileLayout &layout, const char *grid,
                                 haze_error *err)
{
    for (const auto &e : layout.grids) {
        bool wanted = grid == nullptr || e.name == grid;
        for (const auto &o : layout.grids)
            wanted = wanted || (o.name == grid && o.parent == e.name);
        if (wanted && e.end > layout.file_size)
            return haze_fail(err, HAZE_ERR_PARSE,
                             "%s: truncated VDB file: grid '%s' ends at byte %lld but the file "
                             "has %lld bytes",
                             path, e.name.c_str(), static_cast<long long>(e.end),
                             static_cast<long long>(layout.file_size));
    }
    return HAZE_OK;
}

haze_status check_complete(const char *path, const char *grid, haze_error *err, FileLayout *layout)
{
    struct stat st;
    if (stat(path, &st) != 0)
        return haze_fail(err, HAZE_ERR_IO, "%s: %s", path, std::strerror(errno));
    std::ifstream is(path, std::ios_base::in | std::ios_base::binary);
    if (!is)
        return haze_fail(err, HAZE_ERR_IO, "%s: %s", path, std::strerror(errno));
    std::vector<GridEnd> ends;
    bool has_offsets = true;
    uint32_t version = 0;
    int64_t count_pos = 0;
    if (!read_grid_table(is, static_cast<int64_t>(st.st_size), &ends, &has_offsets, &version,
                         &count_pos))
        return haze_fail(err, HAZE_ERR_PARSE,
                         "%s: truncated or corrupt VDB file: its header or grid table is cut",
                         path);
    FileLayout local;
    FileLayout &lay = layout != nullptr ? *layout : local;
    lay.version = version;
    lay.file_size = static_cast<int64_t>(st.st_size);
    lay.count_pos = count_pos;
    lay.grids = std::move(ends);
    // Without grid offsets (a stream archive) io::File reads every grid whole while opening the
    // file, before anything here could check it; io::File itself writes offsets.
    if (!has_offsets)
        return haze_fail(err, HAZE_ERR_UNSUPPORTED,
                         "%s: VDB stream archive without grid offsets; haze reads .vdb files "
                         "written by openvdb::io::File",
                         path);
    for (const auto &e : lay.grids) {
        if (e.block > lay.file_size)
            return haze_fail(err, HAZE_ERR_PARSE,
                             "%s: truncated VDB file: the description of grid '%s' is cut", path,
                             e.name.c_str());
        if (!check_description(is, lay.file_size, version, e))
            return haze_fail(err, HAZE_ERR_PARSE,
                             "%s: corrupt VDB file: the metadata or topology counts of grid '%s' "
                             "do not fit in the file",
                             path, e.name.c_str());
    }
    return check_voxels_present(path, lay, grid, err);
}

} // namespace haze_bridge
