// Grids by name, as OpenVDB's io::File names them (see vdb_names.h), and OpenVDB's log.
#include "vdb_names.h"

#include <cstdio>
#include <iostream>
#include <mutex>
#include <streambuf>
#include <vector>

namespace haze_bridge
{

namespace
{

// A stream buffer that writes to stderr, dropping ANSI escape sequences (ESC '[' ... a letter):
// OpenVDB colours its log lines for a terminal.
class StderrWithoutColour : public std::streambuf
{
  protected:
    int_type overflow(int_type c) override
    {
        if (traits_type::eq_int_type(c, traits_type::eof()))
            return traits_type::not_eof(c);
        const char ch = traits_type::to_char_type(c);
        if (state_ == 0 && ch == '\x1b')
            state_ = 1;
        else if (state_ == 1)
            state_ = ch == '[' ? 2 : 0;
        else if (state_ == 2)
            state_ = (ch >= '@' && ch <= '~') ? 0 : 2;
        else
            std::fputc(ch, stderr);
        return c;
    }
    int sync() override
    {
        return std::fflush(stderr) == 0 ? 0 : -1;
    }

  private:
    int state_ = 0; // 0: text, 1: after ESC, 2: inside ESC '[' ...
};

// True when s[from, to) is one or more decimal digits.
bool all_digits(const std::string &s, size_t from, size_t to)
{
    if (from >= to)
        return false;
    for (size_t i = from; i < to; ++i)
        if (s[i] < '0' || s[i] > '9')
            return false;
    return true;
}

} // namespace

void init_openvdb()
{
    static std::once_flag once;
    std::call_once(once, [] {
        openvdb::initialize();
        static StderrWithoutColour log;
        std::cout.rdbuf(&log);
    });
}

size_t name_index(const openvdb::GridPtrVec &meta, size_t at, size_t *name_count)
{
    const std::string &name = meta[at]->getName();
    size_t index = 0, count = 0;
    for (size_t i = 0; i < meta.size(); ++i)
        if (meta[i]->getName() == name) {
            index += i < at;
            ++count;
        }
    if (name_count != nullptr)
        *name_count = count;
    return index;
}

std::string display_name(const openvdb::GridPtrVec &meta, size_t at)
{
    size_t count = 0;
    const size_t index = name_index(meta, at, &count);
    const std::string &name = meta[at]->getName();
    return count > 1 ? name + "[" + std::to_string(index) + "]" : name;
}

std::string list_names(const openvdb::GridPtrVec &meta)
{
    std::string names;
    for (size_t i = 0; i < meta.size(); ++i) {
        if (!names.empty())
            names += ", ";
        names += display_name(meta, i) + " (" + meta[i]->valueType() + ")";
    }
    return names.empty() ? std::string("none") : names;
}

long find_name(const std::vector<std::string> &names, const std::string &want, size_t *shared)
{
    *shared = 0;
    for (size_t i = 0; i < names.size(); ++i)
        if (names[i] == want)
            return static_cast<long>(i);
    const size_t open = want.rfind('[');
    if (open == std::string::npos || want.back() != ']' ||
        !all_digits(want, open + 1, want.size() - 1) || want.size() - open > 11)
        return -1;
    const std::string name = want.substr(0, open);
    const unsigned long n = std::stoul(want.substr(open + 1, want.size() - open - 2));
    long found = -1;
    for (size_t i = 0; i < names.size(); ++i)
        if (names[i] == name && (*shared)++ == n)
            found = static_cast<long>(i);
    return found;
}

haze_status find_grid(const char *path, const openvdb::GridPtrVec &meta, const std::string &want,
                      size_t *at, haze_error *err)
{
    std::vector<std::string> names;
    for (const auto &g : meta)
        names.push_back(g->getName());
    size_t shared = 0;
    const long found = find_name(names, want, &shared);
    if (found >= 0) {
        *at = static_cast<size_t>(found);
        return HAZE_OK;
    }
    if (shared > 0) {
        const std::string name = want.substr(0, want.rfind('['));
        return haze_fail(err, HAZE_ERR_NOT_FOUND,
                         "%s: no grid '%s': the file has %zu grid%s named '%s' (%s[0] to %s[%zu])",
                         path, want.c_str(), shared, shared == 1 ? "" : "s", name.c_str(),
                         name.c_str(), name.c_str(), shared - 1);
    }
    return haze_fail(err, HAZE_ERR_NOT_FOUND, "%s: no grid named '%s' (the file has: %s)", path,
                     want.c_str(), list_names(meta).c_str());
}

} // namespace haze_bridge

extern "C" int haze_vdb_find(const haze_vdb_grid_info *grids, int count, const char *name)
{
    try {
        std::vector<std::string> names;
        for (int i = 0; i < count; ++i)
            names.push_back(grids[i].name);
        size_t shared = 0;
        return static_cast<int>(haze_bridge::find_name(names, name, &shared));
    } catch (...) {
        return -1;
    }
}
