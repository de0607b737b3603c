// Opening .vdb files: checks that give one-line errors, grid listing and selection, timing.
#include "haze_bridge.h"
#include "vdb_convert.h"

#include <openvdb/io/Archive.h>
#include <openvdb/io/DelayedLoadMetadata.h>
#include <openvdb/io/File.h>
#include <openvdb/io/GridDescriptor.h>
#include <openvdb/io/Stream.h>
#include <openvdb/openvdb.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <new>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace
{

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0)
{
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

// What OpenVDB writes first: the 64-bit magic number 0x56444220, little-endian.
constexpr unsigned char kMagic[4] = {0x20, 0x42, 0x44, 0x56};

// Checks the things OpenVDB reports badly or not at all: missing, directory, empty, not a VDB.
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

// Reads the file header, file metadata and grid table with every length checked against the file
// size, to learn where each grid's data ends. OpenVDB itself trusts these fields: a file cut short
// inside its last grid loads without complaint (the missing bytes come back as garbage), and a
// cut inside the metadata can make it loop over a garbage entry count for a minute. The layout
// is OpenVDB's Archive::readHeader, MetaMap::readMeta and GridDescriptor::read.
class BoundedReader
{
  public:
    BoundedReader(std::istream &is, int64_t size) : is_(is), size_(size)
    {
    }
    bool ok() const
    {
        return ok_;
    }
    int64_t pos() const
    {
        return pos_;
    }
    bool skip(int64_t n)
    {
        if (!ok_ || n < 0 || n > size_ - pos_)
            return ok_ = false;
        pos_ += n;
        is_.seekg(pos_, std::ios_base::beg);
        return ok_ = static_cast<bool>(is_);
    }
    bool seek(int64_t to)
    {
        if (!ok_ || to < 0 || to > size_)
            return ok_ = false;
        return skip(to - pos_) || (to < pos_ && seek_back(to));
    }
    template <typename T> bool pod(T *v)
    {
        if (!ok_ || static_cast<int64_t>(sizeof(T)) > size_ - pos_)
            return ok_ = false;
        is_.read(reinterpret_cast<char *>(v), sizeof(T));
        pos_ += static_cast<int64_t>(sizeof(T));
        return ok_ = static_cast<bool>(is_);
    }
    bool str(std::string *s)
    {
        uint32_t n = 0;
        if (!pod(&n) || static_cast<int64_t>(n) > size_ - pos_)
            return ok_ = false;
        s->resize(n);
        if (n > 0)
            is_.read(&(*s)[0], n);
        pos_ += n;
        return ok_ = static_cast<bool>(is_);
    }

  private:
    bool seek_back(int64_t to)
    {
        ok_ = true;
        pos_ = to;
        is_.clear();
        is_.seekg(pos_, std::ios_base::beg);
        return ok_ = static_cast<bool>(is_);
    }
    std::istream &is_;
    int64_t size_;
    int64_t pos_ = 0;
    bool ok_ = true;
};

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
// different byte than this walk (found by tests/fuzz: it then read a 1.7 GB name). Strings and
// unregistered types are read at the size field; delayed-load metadata by skip_delayed_load (a
// garbage leaf count made OpenVDB zero 3 GB for an 18 KB file: every leaf stores at least its
// 64-byte value mask, so the count cannot exceed file_size / 64).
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

struct GridEnd {
    std::string name;
    std::string type;   // the tree type, e.g. "Tree_float_5_4_3"
    std::string parent; // the grid whose tree this one shares (an instance), or ""
    int64_t descriptor; // where its entry in the grid table starts
    int64_t grid;       // where the grid's description starts
    int64_t block;      // where the voxel data starts: metadata, transform and topology lie before
    int64_t end;
};

// Bytes a map of this type occupies in a file (what Map::write writes, a fixed layout per type),
// or -1 when OpenVDB does not know the type.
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
        ends->push_back({openvdb::io::GridDescriptor::stripSuffix(unique), type,
                         parent.empty() ? parent : openvdb::io::GridDescriptor::stripSuffix(parent),
                         descriptor, grid_pos, block_pos, end_pos});
        if (g + 1 < grid_count && !r.seek(end_pos))
            return false; // the next descriptor would lie past the end
    }
    return true;
}

// ---- Voxel data ------------------------------------------------------------------------------
// OpenVDB 10 trusts the size fields of its compressed chunks: unzipFromStream and bloscFromStream
// read a chunk stored uncompressed (a negative size) into the node's buffer before comparing the
// size with the buffer's, so a file that claims a longer chunk than its leaf holds writes past the
// leaf (a heap overflow, found by tests/fuzz), and a garbage positive size asks for that much
// memory. check_voxel_data walks a grid's topology and buffers the way Tree::readTopology and
// Tree::readBuffers read them (RootNode, InternalNode<5>, InternalNode<4>, LeafNode<3>, and
// io::readCompressedValues) and checks every chunk against the node it fills, before OpenVDB
// reads a byte. Files from OpenVDB 2.0 on (format 222) with the standard 5-4-3 trees of fixed-size
// values are checked; others are left to OpenVDB.

// A cursor over bytes in memory; every read is bounds-checked and a failed one sticks.
class Cursor
{
  public:
    Cursor(const unsigned char *data, size_t size) : p_(data), n_(size)
    {
    }
    size_t pos() const
    {
        return pos_;
    }
    bool skip(uint64_t k)
    {
        if (!ok_ || k > n_ - pos_)
            return ok_ = false;
        pos_ += static_cast<size_t>(k);
        return true;
    }
    template <typename T> bool pod(T *v)
    {
        if (!ok_ || sizeof(T) > n_ - pos_)
            return ok_ = false;
        std::memcpy(v, p_ + pos_, sizeof(T));
        pos_ += sizeof(T);
        return true;
    }
    bool str(std::string *out)
    {
        uint32_t k = 0;
        if (!pod(&k) || k > n_ - pos_)
            return ok_ = false;
        out->assign(reinterpret_cast<const char *>(p_ + pos_), k);
        pos_ += k;
        return true;
    }
    // A node mask of `bytes` bytes: its set bits counted, the words kept when words != NULL.
    bool mask(size_t bytes, uint64_t *on, std::vector<uint64_t> *words = nullptr)
    {
        if (!ok_ || bytes > n_ - pos_)
            return ok_ = false;
        *on = 0;
        if (words != nullptr)
            words->resize(bytes / 8);
        for (size_t w = 0; w < bytes / 8; ++w) {
            uint64_t x;
            std::memcpy(&x, p_ + pos_ + 8 * w, 8);
            *on += static_cast<uint64_t>(__builtin_popcountll(x));
            if (words != nullptr)
                (*words)[w] = x;
        }
        pos_ += bytes;
        return true;
    }

  private:
    const unsigned char *p_;
    size_t n_;
    size_t pos_ = 0;
    bool ok_ = true;
};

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

// Checks a grid's bytes [g.grid, g.end) (data, relative to g.grid) as described above. half is
// the grid's saveFloatAsHalf() as OpenVDB reads it. True when the layout is consistent or not one
// this check knows.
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

// Where a file's grids lie, from its grid table (check_complete).
struct FileLayout {
    uint32_t version = 0;
    int64_t file_size = 0;
    int64_t count_pos = 0; // the grid count: the header and file metadata end here
    std::vector<GridEnd> grids;
};

// Fails when the voxel data of grid `grid` (every grid when NULL; none when "") lies past the end
// of the file: its own, and for an instance its parent's, which hold its tree.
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

// Fails when the grid table is cut, when any grid's description (metadata, transform, topology)
// lies past the end of the file, or when the voxel data of the named grid (every grid when grid is
// NULL; none when "") does (check_voxels_present). The table goes to *layout when it is not NULL.
haze_status check_complete(const char *path, const char *grid, haze_error *err,
                           FileLayout *layout = nullptr)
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

// A read-only stream over bytes in memory, with the seeks and tells OpenVDB uses.
class MemoryBuffer : public std::streambuf
{
  public:
    MemoryBuffer(char *data, size_t size)
    {
        setg(data, data, data + size);
    }

  protected:
    pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override
    {
        char *base =
            dir == std::ios_base::beg ? eback() : (dir == std::ios_base::cur ? gptr() : egptr());
        const off_type at = (base - eback()) + off;
        if (at < 0 || at > egptr() - eback())
            return pos_type(off_type(-1));
        setg(eback(), eback() + at, egptr());
        return pos_type(at);
    }
    pos_type seekpos(pos_type pos, std::ios_base::openmode which) override
    {
        return seekoff(off_type(pos), std::ios_base::beg, which);
    }
};

// Reads n bytes at offset `at` of fd into dst; false when the file ends first or a read fails.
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

// Reads grid `name` through io::Stream from memory: the file's header and metadata, a grid count
// of 1, then that grid's table entry and data, read with two pread calls. io::File reads through
// std::ifstream, which makes two lseek calls per leaf (5,700 system calls and half the read time
// on the 2 MB sparse cloud). The bytes OpenVDB parses are the same; nullptr (io::File then) when
// the layout does not allow it: an instance grid, or a name two grids share (check_complete has
// refused files without grid offsets).
openvdb::GridBase::Ptr read_from_memory(const char *path, const FileLayout &layout,
                                        const std::string &name, bool half, bool *corrupt)
{
    *corrupt = false;
    const GridEnd *g = nullptr;
    for (const auto &e : layout.grids)
        if (e.name == name) {
            if (g != nullptr)
                return nullptr;
            g = &e;
        }
    if (g == nullptr || !g->parent.empty() || g->end < g->descriptor)
        return nullptr;
    const size_t head = static_cast<size_t>(layout.count_pos);
    const size_t body = static_cast<size_t>(g->end - g->descriptor);
    std::unique_ptr<char[]> owned(new char[head + 4 + body]); // not cleared: pread fills it
    char *const bytes = owned.get();
    const int fd = ::open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return nullptr;
    const bool ok =
        pread_all(fd, bytes, head, 0) && pread_all(fd, bytes + head + 4, body, g->descriptor);
    ::close(fd);
    if (!ok)
        return nullptr;
    const size_t grid_at = head + 4 + static_cast<size_t>(g->grid - g->descriptor);
    if (!check_voxel_data(reinterpret_cast<const unsigned char *>(bytes) + grid_at,
                          head + 4 + body - grid_at, layout.version, *g, half)) {
        *corrupt = true;
        return nullptr;
    }
    const int32_t one = 1;
    std::memcpy(bytes + head, &one, sizeof one);
    MemoryBuffer buffer(bytes, head + 4 + body);
    std::istream is(&buffer);
    openvdb::io::Stream stream(is, false);
    openvdb::GridPtrVecPtr grids = stream.getGrids();
    if (!grids || grids->size() != 1 || !(*grids)[0])
        return nullptr;
    return (*grids)[0];
}

haze_status corrupt_voxels(const char *path, const std::string &grid, haze_error *err)
{
    return haze_fail(err, HAZE_ERR_PARSE,
                     "%s: corrupt VDB file: a chunk of grid '%s' does not fit the node it fills",
                     path, grid.c_str());
}

// The voxel data io::File will read for grid `name`: every grid of that name, or the grid an
// instance shares its tree with, each checked by check_voxel_data (half from the metadata OpenVDB
// read). HAZE_OK when consistent.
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

void init_openvdb()
{
    // Idempotent and internally locked in OpenVDB.
    openvdb::initialize();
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

std::string grid_class_string(const openvdb::GridBase &g)
{
    switch (g.getGridClass()) {
    case openvdb::GRID_FOG_VOLUME:
        return "fog volume";
    case openvdb::GRID_LEVEL_SET:
        return "level set";
    case openvdb::GRID_STAGGERED:
        return "staggered";
    default:
        return "unknown";
    }
}

std::string list_names(const openvdb::GridPtrVec &grids)
{
    std::string names;
    for (const auto &g : grids) {
        if (!names.empty())
            names += ", ";
        names += g->getName() + " (" + g->valueType() + ")";
    }
    return names.empty() ? std::string("none") : names;
}

// Picks the grid to read from the metadata (a scalar one, or a named vec3 one for color); fails
// with a message naming what the file has.
haze_status pick_grid(const char *path, const openvdb::GridPtrVec &grids, const char *want,
                      bool vec3, openvdb::GridBase::Ptr *picked, haze_error *err)
{
    if (vec3 && (want == nullptr || want[0] == '\0'))
        return haze_fail(err, HAZE_ERR_INVALID_ARG, "%s: a color grid must be named", path);
    if (want != nullptr && want[0] != '\0') {
        for (const auto &g : grids) {
            if (g->getName() != want)
                continue;
            if (vec3 && !is_vec3_type(g->valueType()))
                return haze_fail(err, HAZE_ERR_UNSUPPORTED,
                                 "%s: grid '%s' has type %s; a color grid must be vec3s or vec3d",
                                 path, want, g->valueType().c_str());
            if (!vec3 && !is_scalar_type(g->valueType()))
                return haze_fail(err, HAZE_ERR_UNSUPPORTED,
                                 "%s: grid '%s' has type %s; haze needs a scalar float or double "
                                 "grid",
                                 path, want, g->valueType().c_str());
            *picked = g;
            return HAZE_OK;
        }
        return haze_fail(err, HAZE_ERR_NOT_FOUND, "%s: no grid named '%s' (the file has: %s)", path,
                         want, list_names(grids).c_str());
    }
    for (const auto &g : grids) {
        if (g->getName() == "density" && is_scalar_type(g->valueType())) {
            *picked = g;
            return HAZE_OK;
        }
    }
    for (const auto &g : grids) {
        if (is_scalar_type(g->valueType())) {
            *picked = g;
            return HAZE_OK;
        }
    }
    return haze_fail(err, HAZE_ERR_UNSUPPORTED,
                     "%s: no scalar (float or double) grid in the file (the file has: %s)", path,
                     list_names(grids).c_str());
}

haze_status exception_status(const char *path, const std::exception &e, haze_error *err)
{
    std::string what = e.what();
    // OpenVDB prefixes its messages with the exception class; keep them but on one line.
    return haze_fail(err, HAZE_ERR_PARSE, "%s: cannot read VDB file: %s", path, what.c_str());
}

} // namespace

extern "C" haze_status haze_vdb_list(const char *path, haze_vdb_grid_info **grids, int *count,
                                     haze_error *err)
{
    *grids = nullptr;
    *count = 0;
    haze_status s = check_file(path, err);
    if (s != HAZE_OK)
        return s;
    try {
        init_openvdb();
        // Listing reads metadata only; the grid table must be whole, the voxel data need not.
        if ((s = check_complete(path, "", err)) != HAZE_OK)
            return s;
        openvdb::io::File file(path);
        file.open(false);
        openvdb::GridPtrVecPtr meta = file.readAllGridMetadata();
        file.close();
        const size_t n = meta->size();
        auto *out = static_cast<haze_vdb_grid_info *>(std::calloc(n ? n : 1, sizeof **grids));
        if (out == nullptr)
            return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY,
                             "%s: out of memory reading the file (a corrupt size field can ask for "
                             "more than any machine has)",
                             path);
        for (size_t i = 0; i < n; ++i) {
            const openvdb::GridBase &g = *(*meta)[i];
            copy_str(out[i].name, sizeof out[i].name, g.getName());
            copy_str(out[i].value_type, sizeof out[i].value_type, g.valueType());
            copy_str(out[i].grid_class, sizeof out[i].grid_class, grid_class_string(g));
            copy_str(out[i].transform, sizeof out[i].transform, g.transform().mapType());
            out[i].is_scalar = is_scalar_type(g.valueType());
            out[i].is_affine = g.transform().isLinear();
            out[i].saved_as_half = g.saveFloatAsHalf();
        }
        *grids = out;
        *count = static_cast<int>(n);
        return HAZE_OK;
    } catch (const std::bad_alloc &) {
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY,
                         "%s: out of memory reading the file (a corrupt size field can ask for "
                         "more than any machine has)",
                         path);
    } catch (const std::exception &e) {
        return exception_status(path, e, err);
    } catch (...) {
        return haze_fail(err, HAZE_ERR_PARSE, "%s: cannot read VDB file", path);
    }
}

namespace
{

void destroy_trees(haze_tree **out, int n)
{
    for (int c = 0; c < n; ++c) {
        haze_tree_destroy(out[c]);
        out[c] = nullptr;
    }
}

// haze_vdb_load (one scalar grid into out[0]) and haze_vdb_load_color (a vec3 grid into
// out[0..2]).
haze_status load_grid(const char *path, const char *grid, bool vec3, const haze_executor *ex,
                      haze_tree **out, haze_vdb_load_stats *stats, haze_error *err)
{
    const int n = vec3 ? 3 : 1;
    for (int c = 0; c < n; ++c)
        out[c] = nullptr;
    haze_status s = check_file(path, err);
    if (s != HAZE_OK)
        return s;
    try {
        init_openvdb();
        FileLayout layout;
        if ((s = check_complete(path, "", err, &layout)) != HAZE_OK)
            return s;
        const auto t0 = Clock::now();
        openvdb::io::File file(path);
        file.open(false);
        openvdb::GridPtrVecPtr meta = file.readAllGridMetadata();
        openvdb::GridBase::Ptr picked;
        if ((s = pick_grid(path, *meta, grid, vec3, &picked, err)) != HAZE_OK)
            return s;
        if (!picked->transform().isLinear())
            return haze_fail(err, HAZE_ERR_UNSUPPORTED,
                             "%s: grid '%s' has a non-affine transform (%s); haze supports "
                             "affine maps only",
                             path, picked->getName().c_str(),
                             picked->transform().mapType().c_str());
        // Read only the chosen grid's voxels, once they are known to be all there.
        if ((s = check_voxels_present(path, layout, picked->getName().c_str(), err)) != HAZE_OK)
            return s;
        bool corrupt = false;
        openvdb::GridBase::Ptr loaded =
            read_from_memory(path, layout, picked->getName(), picked->saveFloatAsHalf(), &corrupt);
        if (corrupt)
            return corrupt_voxels(path, picked->getName(), err);
        if (!loaded) {
            if ((s = check_grids_voxels(path, layout, picked->getName(), *meta, err)) != HAZE_OK)
                return s;
            loaded = file.readGrid(picked->getName());
        }
        file.close();
        const double read_s = seconds_since(t0);
        const auto t1 = Clock::now();
        s = vec3 ? haze_bridge::convert_vec3_grid(*loaded, path, ex, out, err)
                 : haze_bridge::convert_grid(*loaded, path, ex, out, err);
        if (s != HAZE_OK)
            return s;
        if (stats != nullptr) {
            stats->read_s = read_s;
            stats->convert_s = seconds_since(t1);
            stats->openvdb_memory_bytes = loaded->memUsage();
            copy_str(stats->transform, sizeof stats->transform, loaded->transform().mapType());
        }
        return HAZE_OK;
    } catch (const std::bad_alloc &) {
        destroy_trees(out, n);
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY,
                         "%s: out of memory reading the file (a corrupt size field can ask for "
                         "more than any machine has)",
                         path);
    } catch (const std::exception &e) {
        destroy_trees(out, n);
        return exception_status(path, e, err);
    } catch (...) {
        destroy_trees(out, n);
        return haze_fail(err, HAZE_ERR_PARSE, "%s: cannot read VDB file", path);
    }
}

} // namespace

extern "C" haze_status haze_vdb_load(const char *path, const char *grid, const haze_executor *ex,
                                     haze_tree **out, haze_vdb_load_stats *stats, haze_error *err)
{
    return load_grid(path, grid, false, ex, out, stats, err);
}

extern "C" haze_status haze_vdb_load_color(const char *path, const char *grid,
                                           const haze_executor *ex, haze_tree *out[3],
                                           haze_vdb_load_stats *stats, haze_error *err)
{
    return load_grid(path, grid, true, ex, out, stats, err);
}

extern "C" haze_status haze_vdb_count(const char *path, const char *grid, haze_vdb_counts *out,
                                      haze_error *err)
{
    std::memset(out, 0, sizeof *out);
    haze_status s = check_file(path, err);
    if (s != HAZE_OK)
        return s;
    try {
        init_openvdb();
        FileLayout layout;
        if ((s = check_complete(path, grid ? grid : "", err, &layout)) != HAZE_OK)
            return s;
        openvdb::io::File file(path);
        file.open(false);
        openvdb::GridPtrVecPtr meta = file.readAllGridMetadata();
        if (grid == nullptr || !file.hasGrid(grid))
            return haze_fail(err, HAZE_ERR_NOT_FOUND, "%s: no grid named '%s' (the file has: %s)",
                             path, grid ? grid : "", list_names(*meta).c_str());
        if ((s = check_grids_voxels(path, layout, grid, *meta, err)) != HAZE_OK)
            return s;
        openvdb::GridBase::Ptr g = file.readGrid(grid);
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
    } catch (const std::bad_alloc &) {
        return haze_fail(err, HAZE_ERR_OUT_OF_MEMORY,
                         "%s: out of memory reading the file (a corrupt size field can ask for "
                         "more than any machine has)",
                         path);
    } catch (const std::exception &e) {
        return exception_status(path, e, err);
    } catch (...) {
        return haze_fail(err, HAZE_ERR_PARSE, "%s: cannot read VDB file", path);
    }
}
