/* haze info FILE.vdb [--grid NAME] [--json]: what a .vdb file holds, as haze sees it. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "haze/scene.h"
#include "haze/tree.h"
#include "haze_bridge.h"
#include "options.h"

/* One grid as info reports it: from the haze tree when haze can load it, else OpenVDB's counts. */
typedef struct grid_report {
    haze_vdb_grid_info info;
    bool loaded; /* a haze tree was built */
    uint64_t active_voxels, active_tiles;
    uint32_t root_entries, upper_nodes, lower_nodes, leaf_nodes;
    haze_ibox index_bbox;
    bool has_affine;
    double index_to_world[4][4];
    float min, max, background;
    uint64_t memory_bytes, openvdb_memory_bytes;
    double read_s, convert_s;
    const char *render_as; /* how haze render draws the grid by default: "surface", "density",
                            * or "refused"; NULL when the grid is not loaded */
    char render_note[200];
} grid_report;

/* How haze render draws a loaded grid by default (volume.use auto), in a word and a sentence. */
static void describe_use(const haze_tree *t, grid_report *r)
{
    const haze_grid_use use = haze_grid_use_resolve(HAZE_GRID_USE_AUTO, t->grid_class);
    if (use == HAZE_GRID_USE_SURFACE && t->active_voxel_count == 0) {
        r->render_as = "refused";
        snprintf(r->render_note, sizeof r->render_note,
                 "a level set with no narrow band (no active voxels): no surface");
    } else if (use == HAZE_GRID_USE_SURFACE) {
        r->render_as = "surface";
        snprintf(r->render_note, sizeof r->render_note,
                 "surface at isovalue 0 (a level set; --use fog for its interior as fog)");
    } else if (t->background != 0.0f) {
        r->render_as = "refused";
        snprintf(r->render_note, sizeof r->render_note,
                 "not as density: its background %g would fill all space (--use surface, with "
                 "--isovalue)",
                 (double)t->background);
    } else {
        r->render_as = "density";
        snprintf(r->render_note, sizeof r->render_note, "density");
    }
}

static void usage(FILE *out)
{
    fputs("usage: haze info FILE.vdb [--grid NAME] [--json]\n"
          "  Prints each grid: type, class, transform, active voxels and tiles, node counts,\n"
          "  index and world bounding boxes, active value range, and the memory of the haze tree\n"
          "  next to OpenVDB's. --grid NAME reports one grid and fails unless haze can load it.\n"
          "  Grids that share a name are listed as NAME[N], N from 0, and picked so.\n",
          out);
}

static bool bbox_empty(const haze_ibox *b)
{
    return b->min[0] > b->max[0] || b->min[1] > b->max[1] || b->min[2] > b->max[2];
}

static void voxel_size(const double m[4][4], double vs[3])
{
    for (int c = 0; c < 3; ++c)
        vs[c] = sqrt(m[0][c] * m[0][c] + m[1][c] * m[1][c] + m[2][c] * m[2][c]);
}

/* The name that picks gi out of its file: "name[N]" when several grids share its name, "[0]" for
 * an unnamed one (a bare "" picks the default grid). */
static void grid_selector(const haze_vdb_grid_info *gi, char *out, size_t size)
{
    if (gi->name_count > 1 || gi->name[0] == '\0')
        snprintf(out, size, "%s[%d]", gi->name, gi->name_index);
    else
        snprintf(out, size, "%s", gi->name);
}

static haze_status fill_report(const char *path, const haze_vdb_grid_info *gi, bool require_tree,
                               const haze_executor *ex, grid_report *r, haze_error *err)
{
    memset(r, 0, sizeof *r);
    r->info = *gi;
    char name[sizeof gi->name + 16];
    grid_selector(gi, name, sizeof name);
    if (gi->is_scalar && (gi->is_affine || require_tree)) {
        haze_tree *tree = NULL;
        haze_vdb_load_stats st;
        haze_status s = haze_vdb_load(path, name, ex, &tree, &st, err);
        if (s != HAZE_OK)
            return s;
        r->loaded = true;
        r->active_voxels = tree->active_voxel_count;
        r->active_tiles = tree->active_tile_count;
        r->root_entries = tree->root_count;
        r->upper_nodes = tree->upper_count;
        r->lower_nodes = tree->lower_count;
        r->leaf_nodes = tree->leaf_count;
        r->index_bbox = tree->active_bbox;
        r->has_affine = true;
        memcpy(r->index_to_world, tree->index_to_world, sizeof r->index_to_world);
        r->min = tree->active_min;
        r->max = tree->active_max;
        r->background = tree->background;
        describe_use(tree, r);
        r->memory_bytes = haze_tree_memory_bytes(tree);
        r->openvdb_memory_bytes = st.openvdb_memory_bytes;
        r->read_s = st.read_s;
        r->convert_s = st.convert_s;
        haze_tree_destroy(tree);
        return HAZE_OK;
    }
    if (require_tree) {
        /* Let the loader produce its precise message (type or transform). */
        haze_tree *tree = NULL;
        haze_status s = haze_vdb_load(path, name, ex, &tree, NULL, err);
        haze_tree_destroy(tree);
        if (s != HAZE_OK)
            return s;
        return haze_fail(err, HAZE_ERR_UNSUPPORTED, "%s: grid '%s' cannot be loaded", path, name);
    }
    haze_vdb_counts c;
    haze_status s = haze_vdb_count(path, name, &c, err);
    if (s != HAZE_OK)
        return s;
    r->active_voxels = c.active_voxels;
    r->active_tiles = c.active_tiles;
    r->upper_nodes = c.upper_nodes;
    r->lower_nodes = c.lower_nodes;
    r->leaf_nodes = c.leaf_nodes;
    r->index_bbox = c.index_bbox;
    r->has_affine = c.is_affine;
    memcpy(r->index_to_world, c.index_to_world, sizeof r->index_to_world);
    r->openvdb_memory_bytes = c.openvdb_memory_bytes;
    return HAZE_OK;
}

static cJSON *json_ibox(const haze_ibox *b)
{
    if (bbox_empty(b))
        return cJSON_CreateNull();
    cJSON *o = cJSON_CreateArray();
    cJSON_AddItemToArray(o, cJSON_CreateIntArray(b->min, 3));
    cJSON_AddItemToArray(o, cJSON_CreateIntArray(b->max, 3));
    return o;
}

/* Numbers in --json: finite ones as JSON numbers, the others (JSON has none) always as the
 * strings "inf", "-inf" and "nan"; null only says a value is not known. README "haze info". */
static cJSON *json_number(double v)
{
    if (isfinite(v))
        return cJSON_CreateNumber(v);
    return cJSON_CreateString(isnan(v) ? "nan" : (v < 0.0 ? "-inf" : "inf"));
}

static cJSON *json_numbers(const double *v, int n)
{
    cJSON *a = cJSON_CreateArray();
    for (int i = 0; i < n; ++i)
        cJSON_AddItemToArray(a, json_number(v[i]));
    return a;
}

static void add_number(cJSON *o, const char *key, double v)
{
    cJSON_AddItemToObject(o, key, json_number(v));
}

static cJSON *json_report(const grid_report *r)
{
    cJSON *g = cJSON_CreateObject();
    cJSON_AddStringToObject(g, "name", r->info.name);
    if (r->info.name_count > 1) /* several grids share the name: which one this is */
        add_number(g, "index", r->info.name_index);
    cJSON_AddStringToObject(g, "type", r->info.value_type);
    cJSON_AddStringToObject(g, "class", r->info.grid_class);
    cJSON_AddBoolToObject(g, "saved_as_half", r->info.saved_as_half);
    cJSON *xf = cJSON_AddObjectToObject(g, "transform");
    cJSON_AddStringToObject(xf, "map", r->info.transform);
    cJSON_AddBoolToObject(xf, "affine", r->has_affine);
    if (r->has_affine) {
        double vs[3];
        voxel_size(r->index_to_world, vs);
        cJSON_AddItemToObject(xf, "voxel_size", json_numbers(vs, 3));
        cJSON_AddItemToObject(xf, "index_to_world", json_numbers(&r->index_to_world[0][0], 16));
    }
    cJSON_AddBoolToObject(g, "haze_tree", r->loaded);
    add_number(g, "active_voxels", (double)r->active_voxels);
    add_number(g, "active_tiles", (double)r->active_tiles);
    add_number(g, "leaf_nodes", r->leaf_nodes);
    add_number(g, "lower_nodes", r->lower_nodes);
    add_number(g, "upper_nodes", r->upper_nodes);
    if (r->loaded)
        add_number(g, "root_entries", r->root_entries);
    cJSON_AddItemToObject(g, "index_bbox", json_ibox(&r->index_bbox));
    if (r->has_affine && !bbox_empty(&r->index_bbox)) {
        double lo[3], hi[3];
        haze_ibox_world_bounds(r->index_to_world, &r->index_bbox, lo, hi);
        cJSON *wb = cJSON_AddArrayToObject(g, "world_bbox");
        cJSON_AddItemToArray(wb, json_numbers(lo, 3));
        cJSON_AddItemToArray(wb, json_numbers(hi, 3));
    } else {
        cJSON_AddNullToObject(g, "world_bbox");
    }
    if (r->loaded && r->active_voxels > 0) {
        /* min > max: no active value is a number (all NaN), so neither bound is one. */
        const bool none = !(r->min <= r->max);
        add_number(g, "min", none ? (double)NAN : (double)r->min);
        add_number(g, "max", none ? (double)NAN : (double)r->max);
    } else {
        cJSON_AddNullToObject(g, "min");
        cJSON_AddNullToObject(g, "max");
    }
    if (r->loaded) {
        add_number(g, "background", (double)r->background);
        add_number(g, "memory_bytes", (double)r->memory_bytes);
    } else {
        cJSON_AddNullToObject(g, "background");
        cJSON_AddNullToObject(g, "memory_bytes");
    }
    add_number(g, "openvdb_memory_bytes", (double)r->openvdb_memory_bytes);
    if (r->render_as != NULL) {
        cJSON_AddStringToObject(g, "render_as", r->render_as);
        cJSON_AddStringToObject(g, "render_note", r->render_note);
    }
    if (r->loaded) {
        add_number(g, "read_s", r->read_s);
        add_number(g, "convert_s", r->convert_s);
    }
    return g;
}

static void print_mb(const char *label, uint64_t bytes)
{
    printf("%s %.3f MB", label, (double)bytes / 1e6);
}

static void print_report(const grid_report *r)
{
    if (r->info.name_count > 1)
        printf("grid '%s[%d]'\n", r->info.name, r->info.name_index);
    else
        printf("grid '%s'\n", r->info.name);
    printf("  type          %s%s, %s\n", r->info.value_type,
           r->info.saved_as_half ? " (saved as half)" : "", r->info.grid_class);
    printf("  transform     %s", r->info.transform);
    if (r->has_affine) {
        double vs[3];
        voxel_size(r->index_to_world, vs);
        printf(", voxel size %g x %g x %g\n", vs[0], vs[1], vs[2]);
        for (int row = 0; row < 3; ++row)
            printf("  %s [%12g %12g %12g %12g]\n", row == 0 ? "index->world" : "            ",
                   r->index_to_world[row][0], r->index_to_world[row][1], r->index_to_world[row][2],
                   r->index_to_world[row][3]);
    } else {
        printf(" (not affine)\n");
    }
    printf("  active voxels %llu\n", (unsigned long long)r->active_voxels);
    printf("  active tiles  %llu\n", (unsigned long long)r->active_tiles);
    if (r->loaded)
        printf("  nodes         root %u, upper %u, lower %u, leaf %u\n", r->root_entries,
               r->upper_nodes, r->lower_nodes, r->leaf_nodes);
    else
        printf("  nodes         upper %u, lower %u, leaf %u\n", r->upper_nodes, r->lower_nodes,
               r->leaf_nodes);
    if (bbox_empty(&r->index_bbox)) {
        printf("  index bbox    empty\n");
    } else {
        const haze_ibox *b = &r->index_bbox;
        printf("  index bbox    [%d, %d, %d] -> [%d, %d, %d]\n", b->min[0], b->min[1], b->min[2],
               b->max[0], b->max[1], b->max[2]);
        if (r->has_affine) {
            double lo[3], hi[3];
            haze_ibox_world_bounds(r->index_to_world, b, lo, hi);
            printf("  world bbox    [%g, %g, %g] -> [%g, %g, %g]\n", lo[0], lo[1], lo[2], hi[0],
                   hi[1], hi[2]);
        }
    }
    if (r->loaded && r->active_voxels > 0 && !(r->min <= r->max)) /* as in --json */
        printf("  active values all nan (background %g)\n", (double)r->background);
    else if (r->loaded && r->active_voxels > 0)
        printf("  active values %g .. %g (background %g)\n", (double)r->min, (double)r->max,
               (double)r->background);
    printf("  memory        ");
    if (r->loaded) {
        print_mb("haze tree", r->memory_bytes);
        printf(", ");
    }
    print_mb("OpenVDB", r->openvdb_memory_bytes);
    printf("\n");
    if (r->render_as != NULL)
        printf("  render as     %s\n", r->render_note);
    const bool vec3 =
        strcmp(r->info.value_type, "vec3s") == 0 || strcmp(r->info.value_type, "vec3d") == 0;
    if (!r->loaded && vec3 && r->info.is_affine)
        printf(
            "  note          a vec3 grid: haze reads it as a scene's volume.color_grid (one tree "
            "per component), not as density\n");
    else if (!r->loaded)
        printf("  note          haze renders scalar grids with affine transforms only\n");
}

int haze_cmd_info(int argc, char **argv)
{
    const char *path = NULL, *only = NULL;
    bool json = false;
    enum { OPT_JSON, OPT_GRID, OPT_HELP };
    static const haze_cli_option table[] = {
        [OPT_JSON] = {"--json", 0, NULL},
        [OPT_GRID] = {"--grid", 0, "a grid name"},
        [OPT_HELP] = {"--help", 'h', NULL},
    };
    haze_cli_options p;
    haze_cli_options_begin(&p, "haze info", argc, argv, table, 3);
    for (;;) {
        const char *v = "";
        const int k = haze_cli_options_next(&p, &v);
        if (k == HAZE_CLI_OPT_END)
            break;
        if (k == HAZE_CLI_OPT_ERROR)
            return 2;
        if (k == OPT_JSON) {
            json = true;
        } else if (k == OPT_GRID) {
            only = v;
        } else if (k == OPT_HELP) {
            usage(stdout);
            return 0;
        } else if (path == NULL) {
            path = v;
        } else {
            fprintf(stderr, "haze info: more than one file given ('%s')\n", v);
            return 2;
        }
    }
    if (path == NULL) {
        usage(stderr);
        return 2;
    }

    haze_error err = {0};
    haze_vdb_grid_info *grids = NULL;
    int count = 0;
    grid_report *reports = NULL;
    int n_reports = 0, code = 1;
    const haze_executor ex = haze_tbb_executor(0);
    if (haze_vdb_list(path, &grids, &count, &err) != HAZE_OK)
        goto fail;
    reports = calloc(count > 0 ? (size_t)count : 1, sizeof *reports);
    if (reports == NULL) {
        haze_fail(&err, HAZE_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
        goto fail;
    }
    if (only != NULL) {
        const int found = haze_vdb_find(grids, count, only);
        if (found < 0) {
            /* The loader names the grids the file does have. */
            haze_tree *t = NULL;
            haze_vdb_load(path, only, &ex, &t, NULL, &err);
            haze_tree_destroy(t);
            goto fail;
        }
        if (fill_report(path, &grids[found], true, &ex, &reports[0], &err) != HAZE_OK)
            goto fail;
        n_reports = 1;
    } else {
        for (int g = 0; g < count; ++g) {
            if (fill_report(path, &grids[g], false, &ex, &reports[n_reports], &err) != HAZE_OK)
                goto fail;
            n_reports++;
        }
    }

    if (json) {
        cJSON *root = cJSON_CreateObject();
        cJSON_AddStringToObject(root, "file", path);
        cJSON *arr = cJSON_AddArrayToObject(root, "grids");
        for (int g = 0; g < n_reports; ++g)
            cJSON_AddItemToArray(arr, json_report(&reports[g]));
        char *text = cJSON_PrintUnformatted(root);
        cJSON_Delete(root);
        if (text == NULL) {
            haze_fail(&err, HAZE_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
            goto fail;
        }
        puts(text);
        free(text);
    } else {
        printf("%s: %d grid%s\n", path, n_reports, n_reports == 1 ? "" : "s");
        for (int g = 0; g < n_reports; ++g)
            print_report(&reports[g]);
    }
    code = 0;
fail:
    if (code != 0)
        fprintf(stderr, "haze: %s\n", err.message);
    free(reports);
    free(grids);
    return code;
}
