// Private to the bridge: bounds-checked readers the VDB pre-validator walks a file with, one over
// a stream (the header and grid table) and one over bytes in memory (a grid's voxel data).
#ifndef HAZE_VDB_READERS_H
#define HAZE_VDB_READERS_H

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <istream>
#include <string>
#include <vector>

namespace haze_bridge
{

// Reads a stream no further than `size` bytes: every read and seek is checked against that limit,
// and a failed one sticks: every later call fails too, except a seek back.
class BoundedReader
{
  public:
    BoundedReader(std::istream &is, int64_t size) : is_(is), size_(size)
    {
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

} // namespace haze_bridge

#endif
