// A grid's bytes for io::Stream, read from the file a window at a time (see vdb_grid_stream.h).
#include "vdb_grid_stream.h"

#include "vdb_validate.h"

#include <algorithm>
#include <cstring>

namespace haze_bridge
{

namespace
{
// Large enough that a window costs one pread among thousands of leaf reads, small enough not to
// matter beside a grid.
constexpr size_t kWindowBytes = size_t(4) << 20;
} // namespace

GridStreamBuffer::GridStreamBuffer(int fd, size_t head, int64_t body_at, size_t body)
    : fd_(fd), body_at_(body_at), size_(head + 4 + body), prefix_(head + 4),
      window_(std::min(body, kWindowBytes))
{
    const int32_t one = 1;
    ok_ = pread_all(fd_, prefix_.data(), head, 0);
    std::memcpy(prefix_.data() + head, &one, sizeof one);
    if (ok_)
        ok_ = load(0);
}

bool GridStreamBuffer::load(size_t at)
{
    if (at < prefix_.size()) {
        setg(prefix_.data(), prefix_.data() + at, prefix_.data() + prefix_.size());
        window_at_ = 0;
        return true;
    }
    if (at >= size_ || window_.empty()) {
        setg(nullptr, nullptr, nullptr);
        window_at_ = at;
        return false;
    }
    const size_t n = std::min(window_.size(), size_ - at);
    const int64_t from = body_at_ + static_cast<int64_t>(at - prefix_.size());
    if (!pread_all(fd_, window_.data(), n, from)) {
        setg(nullptr, nullptr, nullptr);
        window_at_ = size_; // the stream ends here: OpenVDB's read comes up short
        return false;
    }
    setg(window_.data(), window_.data(), window_.data() + n);
    window_at_ = at;
    return true;
}

GridStreamBuffer::int_type GridStreamBuffer::underflow()
{
    if (gptr() < egptr())
        return traits_type::to_int_type(*gptr());
    const size_t at = window_at_ + static_cast<size_t>(egptr() - eback());
    if (!load(at))
        return traits_type::eof();
    return traits_type::to_int_type(*gptr());
}

GridStreamBuffer::pos_type GridStreamBuffer::seekoff(off_type off, std::ios_base::seekdir dir,
                                                     std::ios_base::openmode)
{
    const off_type here = static_cast<off_type>(window_at_) + (gptr() - eback());
    const off_type base = dir == std::ios_base::beg   ? 0
                          : dir == std::ios_base::cur ? here
                                                      : static_cast<off_type>(size_);
    const off_type to = base + off;
    if (to < 0 || to > static_cast<off_type>(size_))
        return pos_type(off_type(-1));
    const off_type start = static_cast<off_type>(window_at_);
    if (eback() != nullptr && to >= start && to < start + (egptr() - eback()))
        setg(eback(), eback() + (to - start), egptr());
    else if (!load(static_cast<size_t>(to)) && to != static_cast<off_type>(size_))
        return pos_type(off_type(-1));
    return pos_type(to);
}

GridStreamBuffer::pos_type GridStreamBuffer::seekpos(pos_type pos, std::ios_base::openmode which)
{
    return seekoff(off_type(pos), std::ios_base::beg, which);
}

} // namespace haze_bridge
