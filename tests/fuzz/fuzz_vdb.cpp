// libFuzzer target for the OpenVDB loading path: the input bytes are a .vdb file.
//
// Each input is written to one temporary file per process (/tmp/haze_fuzz_vdb_<pid>.vdb, reused
// and removed at exit), listed with haze_vdb_list, then loaded with haze_vdb_load for the default
// grid and for each listed scalar grid (and vec3 grids as color, with haze_vdb_load_color; up to 4
// in all) on the serial executor. Any error status is fine;
// a crash, a leak, a sanitizer report or a hang is a bug. The same file builds the corpus replay
// (tests/fuzz/replay_main.c) without libFuzzer.
#include "haze_bridge.h"

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

namespace
{

char g_path[64];

void remove_temp()
{
    std::remove(g_path);
}

// Writes the input to the per-process temporary; false when it cannot (then the input is skipped,
// which is not a finding).
bool write_temp(const uint8_t *data, size_t size)
{
    if (g_path[0] == '\0') {
        std::snprintf(g_path, sizeof g_path, "/tmp/haze_fuzz_vdb_%ld.vdb", (long)getpid());
        std::atexit(remove_temp);
    }
    std::FILE *f = std::fopen(g_path, "wb");
    if (f == nullptr)
        return false;
    const size_t wrote = size ? std::fwrite(data, 1, size, f) : 0;
    return std::fclose(f) == 0 && wrote == size;
}

// Every failure must say what went wrong.
void check_error(haze_status s, const haze_error &err)
{
    if (s != HAZE_OK && err.message[0] == '\0')
        std::abort();
}

void load(const char *grid)
{
    haze_tree *tree = nullptr;
    haze_error err;
    const haze_status s = haze_vdb_load(g_path, grid, nullptr, &tree, nullptr, &err);
    check_error(s, err);
    if ((s == HAZE_OK) != (tree != nullptr))
        std::abort(); // a tree exactly when the load succeeded
    haze_tree_destroy(tree);
}

// A vec3 grid as color: three trees exactly when the load succeeded, none otherwise.
void load_color(const char *grid)
{
    haze_tree *rgb[3] = {nullptr, nullptr, nullptr};
    haze_error err;
    const haze_status s = haze_vdb_load_color(g_path, grid, nullptr, rgb, nullptr, &err);
    check_error(s, err);
    for (int c = 0; c < 3; ++c) {
        if ((s == HAZE_OK) != (rgb[c] != nullptr))
            std::abort();
        haze_tree_destroy(rgb[c]);
    }
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!write_temp(data, size))
        return 0;
    haze_vdb_grid_info *grids = nullptr;
    int count = 0;
    haze_error err;
    const haze_status s = haze_vdb_list(g_path, &grids, &count, &err);
    check_error(s, err);
    load(nullptr);
    for (int i = 0, tried = 0; s == HAZE_OK && i < count && tried < 4; ++i) {
        const std::string type = grids[i].value_type;
        if (grids[i].is_scalar)
            load(grids[i].name);
        else if (type == "vec3s" || type == "vec3d")
            load_color(grids[i].name);
        else
            continue;
        ++tried;
    }
    std::free(grids);
    return 0;
}
