// Private to the bridge: the bytes io::Stream parses to read one grid of a file, without holding
// the file in memory. The stream is the file's header and metadata, a grid count of 1, then the
// grid's table entry and data; the grid's part is read from the file a window at a time, so a
// load holds OpenVDB's grid and a few MB, not the grid's bytes as well.
#ifndef HAZE_VDB_GRID_STREAM_H
#define HAZE_VDB_GRID_STREAM_H

#include <cstddef>
#include <cstdint>
#include <streambuf>
#include <vector>

namespace haze_bridge
{

class GridStreamBuffer : public std::streambuf
{
  public:
    // fd stays the caller's. The stream is bytes [0, head) of the file, the int32 1, then bytes
    // [body_at, body_at + body) of the file.
    GridStreamBuffer(int fd, size_t head, int64_t body_at, size_t body);
    // Whether the header could be read; a later read error ends the stream early (OpenVDB then
    // throws on the short read).
    bool ok() const
    {
        return ok_;
    }

  protected:
    int_type underflow() override;
    pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override;
    pos_type seekpos(pos_type pos, std::ios_base::openmode which) override;

  private:
    // Makes the get area the bytes from stream position at on; false past the end or on a read
    // error.
    bool load(size_t at);

    int fd_;
    int64_t body_at_;
    size_t size_;              // the whole stream's
    std::vector<char> prefix_; // the header and the grid count
    std::vector<char> window_; // a window of the grid's bytes
    size_t window_at_ = 0;     // stream position of the get area's first byte
    bool ok_ = false;
};

} // namespace haze_bridge

#endif
