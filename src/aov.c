/* AOV layer names, meanings and channel lists. See aov.h. */
#include "haze/aov.h"

#include <stdio.h>
#include <string.h>

static const char *const names[HAZE_AOV_KIND_COUNT] = {
    "emission",    "scatter",    "light",  "transmittance", "tau",
    "depth_front", "depth_back", "normal", "position",
};

static const char *const meanings[HAZE_AOV_KIND_COUNT] = {
    "premultiplied radiance the medium emits itself (emission, fire, emission grid, transfer "
    "function color), attenuated to the eye",
    "premultiplied single-scattered radiance of all lights, attenuated to the eye",
    "premultiplied single-scattered radiance of this light group; emission plus every light "
    "layer is the beauty",
    "transmittance of the whole ray per channel (1 - A for grey media)",
    "optical depth per channel along the ray, up to where the ray stopped (t_min)",
    "camera-space depth where alpha first reaches 1% of its final value; 3.40282e+38 where "
    "alpha stays below 1e-4",
    "camera-space depth where alpha reaches 99% of its final value; 3.40282e+38 where alpha "
    "stays below 1e-4",
    "world-space unit normal of the surface hit; 0 where no surface is hit",
    "world-space position of the surface hit; 0 where no surface is hit",
};

int haze_aov_parse(const char *name)
{
    for (int k = 0; name != NULL && k < HAZE_AOV_KIND_COUNT; ++k)
        if (strcmp(name, names[k]) == 0)
            return k;
    return -1;
}

const char *haze_aov_name(haze_aov_kind k)
{
    return k >= 0 && k < HAZE_AOV_KIND_COUNT ? names[k] : "unknown";
}

const char *haze_aov_meaning(haze_aov_kind k)
{
    return k >= 0 && k < HAZE_AOV_KIND_COUNT ? meanings[k] : "unknown";
}

haze_status haze_aovs_add_list(haze_aovs *a, const char *list, haze_error *err)
{
    uint32_t kinds = a->kinds;
    const char *p = list != NULL ? list : "";
    for (;;) {
        const char *end = strchr(p, ',');
        const size_t n = end != NULL ? (size_t)(end - p) : strlen(p);
        char name[32];
        const int k = n > 0 && n < sizeof name
                          ? (memcpy(name, p, n), name[n] = '\0', haze_aov_parse(name))
                          : -1;
        if (k < 0)
            return haze_fail(err, HAZE_ERR_INVALID_ARG,
                             "unknown AOV '%.*s' (known: emission, scatter, light, transmittance, "
                             "tau, depth_front, depth_back, normal, position)",
                             (int)(n < 40 ? n : 40), p);
        kinds |= 1u << (unsigned)k;
        if (end == NULL)
            break;
        p = end + 1;
    }
    a->kinds = kinds;
    return HAZE_OK;
}

/* Letters, digits, '_' and '-': a name part that compositors keep as it is. */
static bool valid_group(const char *s)
{
    if (*s == '\0')
        return false;
    for (; *s; ++s)
        if (!((*s >= 'a' && *s <= 'z') || (*s >= 'A' && *s <= 'Z') || (*s >= '0' && *s <= '9') ||
              *s == '_' || *s == '-'))
            return false;
    return true;
}

haze_status haze_aovs_set_groups(haze_aovs *a, int light_count, const char *const *group,
                                 haze_error *err)
{
    haze_aovs g = *a;
    g.group_count = 0;
    memset(g.group_lights, 0, sizeof g.group_lights);
    for (int i = 0; i < light_count && i < HAZE_AOV_MAX_GROUPS; ++i) {
        char own[HAZE_AOV_GROUP_NAME_SIZE];
        const char *name = group != NULL && group[i] != NULL ? group[i] : "";
        if (name[0] == '\0') {
            snprintf(own, sizeof own, "%d", i);
            name = own;
        }
        if (strlen(name) >= HAZE_AOV_GROUP_NAME_SIZE || !valid_group(name))
            return haze_fail(err, HAZE_ERR_INVALID_ARG,
                             "lights[%d]: group '%.40s' is not a layer name (1 to %d letters, "
                             "digits, '_' or '-')",
                             i, name, HAZE_AOV_GROUP_NAME_SIZE - 1);
        int j = 0;
        while (j < g.group_count && strcmp(g.group_name[j], name) != 0)
            ++j;
        if (j == g.group_count) {
            snprintf(g.group_name[j], sizeof g.group_name[j], "%s", name);
            g.group_count++;
        }
        g.group_lights[j] |= 1u << (unsigned)i;
    }
    *a = g;
    return HAZE_OK;
}

int haze_aovs_channels(const haze_aovs *a, char out[][40])
{
    static const char *const rgb[] = {"R", "G", "B"}, *const xyz[] = {"X", "Y", "Z"};
    int n = 0;
    for (int k = 0; k < HAZE_AOV_KIND_COUNT; ++k) {
        if (!haze_aovs_has(a, (haze_aov_kind)k))
            continue;
        if (k == HAZE_AOV_LIGHT) {
            for (int g = 0; g < a->group_count; ++g)
                for (int c = 0; c < 3; ++c)
                    snprintf(out[n++], 40, "light.%s.%s", a->group_name[g], rgb[c]);
        } else if (k == HAZE_AOV_DEPTH_FRONT || k == HAZE_AOV_DEPTH_BACK) {
            snprintf(out[n++], 40, "%s.Z", names[k]);
        } else {
            const char *const *ch = k == HAZE_AOV_NORMAL || k == HAZE_AOV_POSITION ? xyz : rgb;
            for (int c = 0; c < 3; ++c)
                snprintf(out[n++], 40, "%s.%s", names[k], ch[c]);
        }
    }
    return n;
}

haze_aov_deep_rule haze_aov_deep_rule_of(const char *channel)
{
    const char *dot = channel != NULL ? strchr(channel, '.') : NULL;
    if (dot == NULL)
        return HAZE_AOV_DEEP_OVER;
    char layer[32];
    const size_t n = (size_t)(dot - channel);
    if (n >= sizeof layer)
        return HAZE_AOV_DEEP_OVER;
    memcpy(layer, channel, n);
    layer[n] = '\0';
    switch (haze_aov_parse(layer)) {
    case HAZE_AOV_TRANSMITTANCE:
        return HAZE_AOV_DEEP_PRODUCT;
    case HAZE_AOV_TAU:
        return HAZE_AOV_DEEP_SUM;
    case HAZE_AOV_DEPTH_FRONT:
    case HAZE_AOV_DEPTH_BACK:
        return HAZE_AOV_DEEP_PIXEL;
    case HAZE_AOV_NORMAL:
    case HAZE_AOV_POSITION:
        return HAZE_AOV_DEEP_SURFACE;
    default:
        return HAZE_AOV_DEEP_OVER;
    }
}
