/* The integrator's options and counters: enum names, defaults, sums, and whether a volume is lit.
 * See integrator.h. */
#include "enum_names.h"
#include "haze/integrator.h"

void haze_counters_add(haze_counters *sum, const haze_counters *c)
{
    sum->rays += c->rays;
    sum->samples += c->samples;
    sum->shadow_samples += c->shadow_samples;
    sum->shadow_rays += c->shadow_rays;
    sum->nodes_visited += c->nodes_visited;
    sum->tile_intervals += c->tile_intervals;
    sum->bad_samples += c->bad_samples;
    sum->temperature_lookups += c->temperature_lookups;
    sum->light_cache_lookups += c->light_cache_lookups;
    sum->light_cache_voxels += c->light_cache_voxels;
    sum->light_cache_build_ns += c->light_cache_build_ns;
    sum->tentative += c->tentative;
    sum->emission_lookups += c->emission_lookups;
    sum->culled_rays += c->culled_rays;
    sum->color_lookups += c->color_lookups;
    sum->illustrated_samples += c->illustrated_samples;
    sum->surface_cells += c->surface_cells;
}

static const char *const traversal_names[] = {"sparse", "dense"};
static const char *const estimator_names[] = {"march", "exact", "ratio", "reference"};
static const char *const compositing_names[] = {"front_to_back", "back_to_front"};
static const char *const shader_names[] = {"diffuse", "matte", "normal", "position"};

int haze_shader_parse(const char *name)
{
    return haze_enum_parse(shader_names, HAZE_ENUM_COUNT(shader_names), name);
}

const char *haze_shader_name(haze_shader s)
{
    return haze_enum_name(shader_names, HAZE_ENUM_COUNT(shader_names), (int)s);
}

int haze_traversal_parse(const char *name)
{
    return haze_enum_parse(traversal_names, HAZE_ENUM_COUNT(traversal_names), name);
}

const char *haze_traversal_name(haze_traversal t)
{
    return haze_enum_name(traversal_names, HAZE_ENUM_COUNT(traversal_names), (int)t);
}

int haze_estimator_parse(const char *name)
{
    return haze_enum_parse(estimator_names, HAZE_ENUM_COUNT(estimator_names), name);
}

const char *haze_estimator_name(haze_estimator e)
{
    return haze_enum_name(estimator_names, HAZE_ENUM_COUNT(estimator_names), (int)e);
}

int haze_compositing_parse(const char *name)
{
    return haze_enum_parse(compositing_names, HAZE_ENUM_COUNT(compositing_names), name);
}

const char *haze_compositing_name(haze_compositing c)
{
    return haze_enum_name(compositing_names, HAZE_ENUM_COUNT(compositing_names), (int)c);
}

bool haze_volume_scatters(const haze_volume *vol)
{
    return vol->material.model == HAZE_MODEL_SINGLE_SCATTER && vol->light_count > 0;
}

void haze_integrate_options_resolve(haze_integrate_options *o)
{
    if (o->reference_subdivisions <= 0)
        o->reference_subdivisions = 8;
    if (o->shadow_estimator <= 0)
        o->shadow_estimator = 1 + (int)o->estimator;
}
