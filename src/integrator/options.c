/* The integrator's options and counters: enum names, defaults, sums. See integrator.h. */
#include <string.h>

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
    sum->tentative += c->tentative;
    sum->emission_lookups += c->emission_lookups;
    sum->culled_rays += c->culled_rays;
    sum->color_lookups += c->color_lookups;
}

/* Looks name up in a NULL-terminated table; its index, or -1 when absent (or name is NULL). */
static int name_index(const char *const *names, const char *name)
{
    for (int i = 0; name != NULL && names[i] != NULL; ++i)
        if (strcmp(name, names[i]) == 0)
            return i;
    return -1;
}

static const char *const traversal_names[] = {"sparse", "dense", NULL};
static const char *const estimator_names[] = {"march", "exact", "ratio", "reference", NULL};
static const char *const compositing_names[] = {"front_to_back", "back_to_front", NULL};

int haze_traversal_parse(const char *name)
{
    return name_index(traversal_names, name);
}

const char *haze_traversal_name(haze_traversal t)
{
    return (int)t >= 0 && (int)t < 2 ? traversal_names[t] : "unknown";
}

int haze_estimator_parse(const char *name)
{
    return name_index(estimator_names, name);
}

const char *haze_estimator_name(haze_estimator e)
{
    return (int)e >= 0 && (int)e < 4 ? estimator_names[e] : "unknown";
}

int haze_compositing_parse(const char *name)
{
    return name_index(compositing_names, name);
}

const char *haze_compositing_name(haze_compositing c)
{
    return (int)c >= 0 && (int)c < 2 ? compositing_names[c] : "unknown";
}

void haze_integrate_options_resolve(haze_integrate_options *o)
{
    if (o->reference_subdivisions <= 0)
        o->reference_subdivisions = 8;
    if (o->shadow_estimator <= 0)
        o->shadow_estimator = 1 + (int)o->estimator;
}
