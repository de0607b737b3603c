// The pre-validator's voxel-data checks. OpenVDB 10 trusts the size fields of its compressed
// chunks: unzipFromStream and bloscFromStream read a chunk stored uncompressed (a negative size)
// into the node's buffer before comparing the size with the buffer's, so a file that claims a
// longer chunk than its leaf holds writes past the leaf (a heap overflow, found by tests/fuzz), and
// a garbage positive size asks for that much memory. check_voxel_data walks a grid's topology and
// buffers the way Tree::readTopology and Tree::readBuffers read them (RootNode, InternalNode<5>,
// InternalNode<4>, LeafNode<3>, and io::readCompressedValues) and checks every chunk against the
// node it fills, before OpenVDB reads a byte. Files from OpenVDB 2.0 on (format 222) with the
// standard 5-4-3 trees of fixed-size values are checked; others are left to OpenVDB.
#include "vdb_readers.h"
#include "vdb_validate.h"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <map>
#include <memory>
#include <utility>

namespace haze_bridge
{

namespace
{

struct VoxelLayout {
    uint32_t compression;  // the grid's COMPRESS_* flags
    uint32_t value_bytes;  // sizeof(ValueType)
    uint32_t stored_bytes; // bytes per value in the buffers (half floats: 2 per component)
    bool bool_leaves;      // LeafNode<bool>: masks, no compressed values
};

// One chunk of io::readData: `count` values into a buffer of that many.
bool check_chunk(Cursor &c, const VoxelLayout &v, uint64_t count)
{
    const uint64_t bytes = count * v.stored_bytes;
    const bool half = v.stored_bytes != v.value_bytes;
    if (half && count < 1)
        return true; // HalfReader reads nothing for no values
    if (v.compression & (openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ZIP)) {
        int64_t size = 0;
        if (!c.pod(&size))
            return false;
        if (size <= 0) // stored uncompressed: exactly the buffer
            return static_cast<uint64_t>(-(size + 1)) + 1 == bytes && c.skip(bytes);
        if (v.compression & openvdb::io::COMPRESS_BLOSC) {
            // A Blosc frame states its uncompressed size (bytes 4-7 of its 16-byte header), which
            // OpenVDB allocates before comparing it with the buffer's: it must be the buffer's.
            uint32_t head[4] = {0, 0, 0, 0};
            const size_t at = c.pos();
            if (size < 16 || !c.pod(&head))
                return false;
            if (head[1] != bytes)
                return false;
            return c.skip(static_cast<uint64_t>(size) - (c.pos() - at));
        }
        return c.skip(static_cast<uint64_t>(size)); // zip: no more than the file holds
    }
    return c.skip(bytes);
}

// io::readCompressedValues for a node of `values` values whose value mask has `active` bits on.
bool check_values(Cursor &c, const VoxelLayout &v, uint64_t values, uint64_t active,
                  size_t mask_bytes)
{
    int8_t meta = 6; // NO_MASK_AND_ALL_VALS
    if (!c.pod(&meta))
        return false;
    if (meta == 2 || meta == 4 || meta == 5) // one or two inactive values
        if (!c.skip(static_cast<uint64_t>(v.value_bytes) * (meta == 5 ? 2 : 1)))
            return false;
    if (meta == 3 || meta == 4 || meta == 5) // a selection mask
        if (!c.skip(mask_bytes))
            return false;
    const bool active_only = (v.compression & openvdb::io::COMPRESS_ACTIVE_MASK) && meta != 6;
    return check_chunk(c, v, active_only ? active : values);
}

// A lower (log2 4) or upper (log2 5) internal node's topology; the masks of its leaves (upper:
// of its lower nodes' leaves) are appended to leaf_masks, in reading order.
bool check_internal(Cursor &c, const VoxelLayout &v, int log2,
                    std::vector<std::vector<uint64_t>> *leaf_masks)
{
    const uint64_t values = uint64_t(1) << (3 * log2);
    const size_t mask_bytes = static_cast<size_t>(values / 8);
    uint64_t children = 0, active = 0;
    std::vector<uint64_t> child_words;
    if (!c.mask(mask_bytes, &children, &child_words) || !c.mask(mask_bytes, &active) ||
        !check_values(c, v, values, active, mask_bytes))
        return false;
    for (uint64_t i = 0; i < children; ++i) {
        if (log2 == 5) {
            if (!check_internal(c, v, 4, leaf_masks))
                return false;
        } else {
            std::vector<uint64_t> words;
            uint64_t on = 0;
            if (!c.mask(64, &on, &words))
                return false;
            leaf_masks->push_back(std::move(words));
        }
    }
    return true;
}

// The tree type's value sizes; false for trees this check does not know.
bool voxel_layout(const std::string &tree_type, bool half, VoxelLayout *v)
{
    static const struct {
        const char *type;
        uint32_t bytes, half_bytes; // half_bytes 0: not a real type
    } known[] = {{"Tree_float_5_4_3", 4, 2},  {"Tree_double_5_4_3", 8, 2},
                 {"Tree_int32_5_4_3", 4, 0},  {"Tree_int64_5_4_3", 8, 0},
                 {"Tree_vec3s_5_4_3", 12, 6}, {"Tree_vec3d_5_4_3", 24, 6},
                 {"Tree_vec3i_5_4_3", 12, 0}, {"Tree_bool_5_4_3", 1, 0}};
    for (const auto &k : known)
        if (tree_type == k.type) {
            v->value_bytes = k.bytes;
            v->stored_bytes = half && k.half_bytes ? k.half_bytes : k.bytes;
            v->bool_leaves = tree_type == "Tree_bool_5_4_3";
            return true;
        }
    return false;
}

} // namespace

bool check_voxel_data(const unsigned char *data, size_t size, uint32_t version, const GridEnd &g,
                      bool half)
{
    // The table names a grid saved as half floats with a suffix on its tree type; whether OpenVDB
    // reads it as half is `half` (its metadata can say otherwise, and wins).
    std::string tree_type = g.type;
    const std::string suffix = "_HalfFloat";
    if (tree_type.size() > suffix.size() &&
        tree_type.compare(tree_type.size() - suffix.size(), suffix.size(), suffix) == 0)
        tree_type.resize(tree_type.size() - suffix.size());
    VoxelLayout v{};
    if (version < openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION || !g.parent.empty() ||
        !voxel_layout(tree_type, half, &v))
        return true;
    Cursor c(data, size);
    std::string name, type;
    uint32_t meta_count = 0, bytes = 0;
    if (!c.pod(&v.compression) || !c.pod(&meta_count))
        return false;
    for (uint32_t m = 0; m < meta_count; ++m)
        if (!c.str(&name) || !c.str(&type) || !c.pod(&bytes) || !c.skip(bytes))
            return false;
    std::string map_type;
    if (!c.str(&map_type))
        return false;
    const int64_t mb = map_bytes(map_type);
    if (mb < 0)
        return true; // an unknown map: OpenVDB reports it
    int32_t buffer_count = 0;
    uint32_t tiles = 0, children = 0;
    if (!c.skip(static_cast<uint64_t>(mb)) || !c.pod(&buffer_count) || !c.skip(v.value_bytes) ||
        !c.pod(&tiles) || !c.pod(&children) || !c.skip(uint64_t(tiles) * (12 + v.value_bytes + 1)))
        return false;
    // Root children: their topology in file order; their buffers come in the order of the root's
    // map (by origin; a later child at the same origin replaces an earlier one).
    std::map<std::array<int32_t, 3>, std::vector<std::vector<uint64_t>>> roots;
    for (uint32_t i = 0; i < children; ++i) {
        std::array<int32_t, 3> origin;
        if (!c.pod(&origin))
            return false;
        std::vector<std::vector<uint64_t>> leaves;
        if (!check_internal(c, v, 5, &leaves))
            return false;
        roots[origin] = std::move(leaves);
    }
    const size_t block = static_cast<size_t>(g.block - g.grid);
    if (c.pos() != block)
        return false; // io::File seeks to the voxel data, io::Stream reads on: no gap allowed
    Cursor b(data, size);
    if (!b.skip(block))
        return false;
    for (const auto &root : roots)
        for (const auto &topology_mask : root.second) {
            uint64_t active = 0;
            std::vector<uint64_t> words;
            if (!b.mask(64, &active, &words))
                return false;
            // io::File seeks over this copy and keeps the topology's, io::Stream reads it: they
            // must agree for both to size the leaf alike.
            if (words != topology_mask)
                return false;
            if (v.bool_leaves) {
                if (!b.skip(12 + 64)) // origin and the value bits
                    return false;
            } else if (!check_values(b, v, 512, active, 64)) {
                return false;
            }
        }
    return true;
}

bool pread_all(int fd, void *dst, size_t n, int64_t at)
{
    char *p = static_cast<char *>(dst);
    while (n > 0) {
        const ssize_t got = ::pread(fd, p, n, static_cast<off_t>(at));
        if (got <= 0)
            return false;
        p += got;
        n -= static_cast<size_t>(got);
        at += got;
    }
    return true;
}

haze_status corrupt_voxels(const char *path, const std::string &grid, haze_error *err)
{
    return haze_fail(err, HAZE_ERR_PARSE,
                     "%s: corrupt VDB file: a chunk of grid '%s' does not fit the node it fills",
                     path, grid.c_str());
}

haze_status check_grids_voxels(const char *path, const FileLayout &layout, const std::string &name,
                               const openvdb::GridPtrVec &meta, haze_error *err)
{
    std::vector<const GridEnd *> read;
    for (const auto &e : layout.grids)
        if (e.name == name)
            read.push_back(&e);
    for (size_t i = 0, n = read.size(); i < n; ++i)
        if (!read[i]->parent.empty())
            for (const auto &e : layout.grids)
                if (e.name == read[i]->parent && e.parent.empty())
                    read.push_back(&e);
    for (const GridEnd *g : read) {
        if (!g->parent.empty())
            continue;
        bool half = false;
        for (const auto &m : meta)
            if (m && m->getName() == g->name)
                half = m->saveFloatAsHalf();
        const size_t size = static_cast<size_t>(g->end - g->grid);
        std::unique_ptr<unsigned char[]> bytes(new unsigned char[size > 0 ? size : 1]);
        const int fd = ::open(path, O_RDONLY | O_CLOEXEC);
        if (fd < 0)
            return haze_fail(err, HAZE_ERR_IO, "%s: %s", path, std::strerror(errno));
        const bool got = pread_all(fd, bytes.get(), size, g->grid);
        ::close(fd);
        if (!got || !check_voxel_data(bytes.get(), size, layout.version, *g, half))
            return corrupt_voxels(path, g->name, err);
    }
    return HAZE_OK;
}

} // namespace haze_bridge
