/* bridge/haze_bridge.h: the C ABI of haze's only C++ code.
 *
 * Callable from C, implemented in C++ with OpenVDB and TBB. No exception crosses this boundary:
 * every failure comes back as a haze_status with a one-line message naming the file. */
#ifndef HAZE_BRIDGE_H
#define HAZE_BRIDGE_H

#include <stdbool.h>
#include <stdint.h>

#include "haze/parallel.h"
#include "haze/status.h"
#include "haze/tree.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- Threads ----------------------------------------------------------------------------- */

/* An executor that runs parallel-for over TBB with at most `threads` workers (0 = all cores).
 * It holds no resources, so there is nothing to destroy. Range functions must tolerate being
 * re-run serially: if TBB itself fails (out of memory), the whole range is run on this thread. */
haze_executor haze_tbb_executor(int threads);

/* ---- OpenVDB files ----------------------------------------------------------------------- */

typedef struct haze_vdb_grid_info {
    char name[128];
    char value_type[32]; /* OpenVDB's name: "float", "double", "vec3s", "int32", ... */
    char grid_class[32]; /* "fog volume", "level set", "staggered", "unknown" */
    char transform[64];  /* OpenVDB map type, e.g. "UniformScaleTranslateMap" */
    bool is_scalar;      /* float or double: haze can load it */
    bool is_affine;      /* the map is linear (affine); frustum maps are not */
    bool saved_as_half;  /* float values stored as 16-bit halves in the file */
    int name_index;      /* among the grids of this name, in file order: "name[name_index]" */
    int name_count;      /* grids of this name (1 unless shared) */
    char creator[64];    /* the file's "creator" metadata (e.g. "Houdini/SOP_OpenVDB_Write"), or
                          * "" when the file does not say; the same for every grid */
    /* The active voxels' index box as the writer stored it (OpenVDB's file_bbox_min/max
     * metadata), and the index-to-world matrix (when is_affine): a frame's bounds without
     * reading its voxels. */
    bool has_file_bbox;
    haze_ibox file_bbox;
    double index_to_world[4][4];
    double fps; /* the file's frames per second ("fps" metadata, motion blur), 0 when it has none */
} haze_vdb_grid_info;

/* Lists the grids of a .vdb file from its metadata, without reading any voxel data.
 * *grids is malloc'ed (free() it) and holds *count entries. */
haze_status haze_vdb_list(const char *path, haze_vdb_grid_info **grids, int *count,
                          haze_error *err);

/* The position in grids (from haze_vdb_list) of the grid name names, as haze_vdb_load reads a
 * name ("density", "density[2]", "[0]"), or -1 when none. */
int haze_vdb_find(const haze_vdb_grid_info *grids, int count, const char *name);

typedef struct haze_vdb_load_stats {
    double read_s;                 /* reading the grid from disk into OpenVDB */
    double convert_s;              /* OpenVDB tree to haze tree */
    uint64_t openvdb_memory_bytes; /* OpenVDB's memUsage() of the loaded grid */
    char transform[64];            /* OpenVDB map type */
} haze_vdb_load_stats;

/* Reads one scalar grid and converts it into a haze tree (values as float; double grids are
 * rounded to float; half-saved grids are expanded by OpenVDB). grid NULL or "" picks "density"
 * when the file has a scalar grid of that name, else the first scalar grid. Otherwise grid is a
 * name as OpenVDB's io::File reads it: a grid called exactly that, else "name[N]" for the N-th
 * (0-based) of the grids called name, "[0]" for the first with the empty name. Only the chosen
 * grid is read. ex runs the conversion in parallel (NULL: serial). stats may be NULL.
 * The tree is the caller's; free it with haze_tree_destroy. */
haze_status haze_vdb_load(const char *path, const char *grid, const haze_executor *ex,
                          haze_tree **out, haze_vdb_load_stats *stats, haze_error *err);

/* A haze_vdb_load running in the background (a TBB task in an arena of its own, with at most
 * `threads` threads, 0 = all cores), so that a sequence loads frame N+1 while frame N renders.
 * The load is the same call, so its tree is the one haze_vdb_load makes. Owned by the caller
 * until haze_vdb_prefetch_finish. */
typedef struct haze_vdb_prefetch haze_vdb_prefetch;

/* Starts loading (path, grid) as haze_vdb_load does (grid NULL: its default). Fails only when the
 * task cannot be made; the load's own errors come from haze_vdb_prefetch_finish. */
haze_status haze_vdb_prefetch_start(const char *path, const char *grid, int threads,
                                    haze_vdb_prefetch **out, haze_error *err);

/* Whether p loads exactly (path, grid), grid NULL matching only NULL. */
bool haze_vdb_prefetch_is(const haze_vdb_prefetch *p, const char *path, const char *grid);

/* Waits for the load and frees p: the tree into *out (the caller's), or the load's status and
 * message. out NULL discards the tree. NULL p is a no-op. */
haze_status haze_vdb_prefetch_finish(haze_vdb_prefetch *p, haze_tree **out,
                                     haze_vdb_load_stats *stats, haze_error *err);

/* As haze_vdb_load, for a level set grid turned into fog by OpenVDB's tools::sdfToFogVolume
 * before conversion: 1 in the interior, falling linearly to 0 across the inner half of the
 * narrow band, 0 outside (background 0). Any other grid class is an error naming it. */
haze_status haze_vdb_load_fog(const char *path, const char *grid, const haze_executor *ex,
                              haze_tree **out, haze_vdb_load_stats *stats, haze_error *err);

/* Reads the vec3s or vec3d grid named grid (required) and converts it into three haze trees, one
 * per component (x, y, z: red, green, blue), each with the grid's topology and transform. On
 * failure no tree is left. Otherwise as haze_vdb_load. */
haze_status haze_vdb_load_color(const char *path, const char *grid, const haze_executor *ex,
                                haze_tree *out[3], haze_vdb_load_stats *stats, haze_error *err);

/* As haze_vdb_load_color, for a velocity grid (world units per second; motion.h): also fails,
 * naming the grid and the first voxel, when a value is not finite (NaN or infinite), and a
 * missing grid's message says where Houdini and Blender put theirs ('vel', 'velocity'). */
haze_status haze_vdb_load_velocity(const char *path, const char *grid, const haze_executor *ex,
                                   haze_tree *out[3], haze_vdb_load_stats *stats, haze_error *err);

/* OpenVDB's own view of any grid, whatever its value type: what `haze info` shows for grids haze
 * cannot load (vec3, int, bool), and what tests compare haze trees against. */
typedef struct haze_vdb_counts {
    uint64_t active_voxels; /* activeVoxelCount() */
    uint64_t active_tiles;  /* activeTileCount() */
    uint32_t leaf_nodes, lower_nodes, upper_nodes;
    haze_ibox index_bbox;          /* evalActiveVoxelBoundingBox(); empty when no active voxels */
    uint64_t openvdb_memory_bytes; /* memUsage() */
    bool is_affine;
    double index_to_world[4][4]; /* when is_affine */
} haze_vdb_counts;

/* Reads the named grid (required; named as for haze_vdb_load) with OpenVDB and fills out. */
haze_status haze_vdb_count(const char *path, const char *grid, haze_vdb_counts *out,
                           haze_error *err);

#ifdef __cplusplus
}
#endif
#endif
