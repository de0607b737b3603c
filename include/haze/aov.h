/* haze/aov.h: AOV layers, the parts of a render a compositor takes apart.
 *
 * Each layer is written into the same image (and EXR) as channels named layer.channel, the
 * convention of OpenEXR, Nuke and OpenImageIO:
 *
 *   emission       emission.R G B        the medium's own light (emission, fire, emission grid)
 *   scatter        scatter.R G B         single-scattered light of all lights
 *   light          light.<group>.R G B   one layer per light group (a light's name or group)
 *   transmittance  transmittance.R G B   per-channel transmittance of the whole ray
 *   tau            tau.R G B             per-channel optical depth
 *   depth_front    depth_front.Z         camera depth where the visible medium starts
 *   depth_back     depth_back.Z          camera depth where it ends
 *   normal         normal.X Y Z          a surface hit's world normal (0 where none is hit)
 *   position       position.X Y Z        a surface hit's world position (0 where none is hit)
 *
 * emission + every light layer = the beauty R, G, B (docs/aovs.md says why, and what each
 * layer means exactly). */
#ifndef HAZE_AOV_H
#define HAZE_AOV_H

#include <stdbool.h>
#include <stdint.h>

#include "haze/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum haze_aov_kind {
    HAZE_AOV_EMISSION,
    HAZE_AOV_SCATTER,
    HAZE_AOV_LIGHT,
    HAZE_AOV_TRANSMITTANCE,
    HAZE_AOV_TAU,
    HAZE_AOV_DEPTH_FRONT,
    HAZE_AOV_DEPTH_BACK,
    HAZE_AOV_NORMAL,
    HAZE_AOV_POSITION,
    HAZE_AOV_KIND_COUNT
} haze_aov_kind;

#define HAZE_AOV_MAX_GROUPS 16      /* one per light at most */
#define HAZE_AOV_GROUP_NAME_SIZE 24 /* light.<group>.R stays a short channel name */
#define HAZE_AOV_MAX_CHANNELS 72    /* every layer with HAZE_AOV_MAX_GROUPS light layers */

/* The visible medium (depth_front, depth_back): where the ray's alpha first reaches these
 * fractions of its final alpha, on rays whose final alpha reaches HAZE_AOV_VISIBLE_ALPHA. */
#define HAZE_AOV_FRONT_FRACTION 0.01
#define HAZE_AOV_BACK_FRACTION 0.99
#define HAZE_AOV_VISIBLE_ALPHA 1e-4

/* The layers asked for, and the light groups (filled by haze_aovs_set_groups). Zero: none. */
typedef struct haze_aovs {
    uint32_t kinds; /* bit k: layer kind k */
    int group_count;
    char group_name[HAZE_AOV_MAX_GROUPS][HAZE_AOV_GROUP_NAME_SIZE];
    uint32_t group_lights[HAZE_AOV_MAX_GROUPS]; /* bit i: light i belongs to the group */
} haze_aovs;

/* "emission", "scatter", ...: the kind, or -1 when unknown (or NULL). */
int haze_aov_parse(const char *name);
const char *haze_aov_name(haze_aov_kind k); /* static string, "unknown" when out of range */

/* What a layer kind holds, one sentence (the EXR header's haze:aov:<layer> attributes). */
const char *haze_aov_meaning(haze_aov_kind k);

/* Adds the kinds of a comma-separated list ("emission,light") to a. HAZE_ERR_INVALID_ARG naming
 * the unknown name (and listing the known ones) otherwise; a is then unchanged. */
haze_status haze_aovs_add_list(haze_aovs *a, const char *list, haze_error *err);

/* Groups light_count lights: group[i] is light i's group name ("" or NULL: its own group, named
 * by its index, "0", "1", ...). Lights of one name share a layer, in the order of their first
 * light. HAZE_ERR_INVALID_ARG when a name is too long or is not a valid layer name part. */
haze_status haze_aovs_set_groups(haze_aovs *a, int light_count, const char *const *group,
                                 haze_error *err);

/* The channel names the asked layers add, in layer order, into names (at most
 * HAZE_AOV_MAX_CHANNELS of 40 bytes each); returns how many. Light layers exist only when
 * groups were set (no lights: no light layers). */
int haze_aovs_channels(const haze_aovs *a, char names[][40]);

/* How a layer's channel is held in a deep sample and flattened (docs/deep.md). */
typedef enum haze_aov_deep_rule {
    HAZE_AOV_DEEP_OVER,    /* premultiplied radiance of the sample's segment: "over" */
    HAZE_AOV_DEEP_PRODUCT, /* the segment's own transmittance: the pixel's is the product */
    HAZE_AOV_DEEP_SUM,     /* the segment's own optical depth: the pixel's is the sum */
    HAZE_AOV_DEEP_PIXEL,   /* the pixel's value, the same in every sample */
    HAZE_AOV_DEEP_SURFACE, /* the surface's, in its opaque sample; 0 in the fog's samples */
} haze_aov_deep_rule;

/* The rule of a channel by its layer name ("tau.R": SUM); OVER for any other name. */
haze_aov_deep_rule haze_aov_deep_rule_of(const char *channel);

/* True when a asks for kind k. */
static inline bool haze_aovs_has(const haze_aovs *a, haze_aov_kind k)
{
    return (a->kinds >> (unsigned)k) & 1u;
}

#ifdef __cplusplus
}
#endif
#endif
