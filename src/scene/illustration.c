/* The scene's material.illustration section: which non-photorealistic effects are on and their
 * parameters (haze/illustration.h). Each block is an object (on, with defaults for what it leaves
 * out), true (on, all defaults) or false (off). */
#include "scene_parse.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#define EXPONENT_MAX 1000.0

/* A color: 3 finite non-negative numbers that a float holds. */
static haze_status get_color(const scene_ctx *c, const cJSON *o, const char *path, const char *key,
                             float out[3])
{
    static const char expected[] = "an array of 3 finite non-negative numbers";
    double v[3] = {(double)out[0], (double)out[1], (double)out[2]};
    haze_status s = scene_get_vec3(c, o, path, key, 0.0, expected, v);
    for (int k = 0; k < 3 && s == HAZE_OK; ++k) {
        if (v[k] > (double)FLT_MAX) {
            char p[128];
            snprintf(p, sizeof p, "%s.%s[%d]", path, key, k);
            return scene_bad(c, p, expected,
                             cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(o, key), k));
        }
        out[k] = (float)v[k];
    }
    return s;
}

static haze_status get_exponent(const scene_ctx *c, const cJSON *o, const char *path, double *v)
{
    return scene_get_number(c, o, path, "exponent", 0.0, true, EXPONENT_MAX, false,
                            "a positive exponent up to 1000", v);
}

static haze_status get_non_negative(const scene_ctx *c, const cJSON *o, const char *path,
                                    const char *key, double *v)
{
    return scene_get_number(c, o, path, key, 0.0, false, HUGE_VAL, true,
                            "a finite non-negative number", v);
}

static haze_status parse_silhouette(const scene_ctx *c, const cJSON *o, const char *path, void *out)
{
    haze_silhouette *s = out;
    haze_status st = get_non_negative(c, o, path, "strength", &s->strength);
    return st == HAZE_OK ? get_exponent(c, o, path, &s->exponent) : st;
}

static haze_status parse_boundary(const scene_ctx *c, const cJSON *o, const char *path, void *out)
{
    haze_boundary *b = out;
    haze_status st = get_non_negative(c, o, path, "constant", &b->constant);
    if (st == HAZE_OK)
        st = get_non_negative(c, o, path, "scale", &b->scale);
    return st == HAZE_OK ? get_exponent(c, o, path, &b->exponent) : st;
}

static haze_status parse_tone(const scene_ctx *c, const cJSON *o, const char *path, void *out)
{
    haze_tone *t = out;
    haze_status st = get_color(c, o, path, "warm", t->warm);
    if (st == HAZE_OK)
        st = get_color(c, o, path, "cool", t->cool);
    if (st == HAZE_OK)
        st = get_non_negative(c, o, path, "warm_base", &t->warm_base);
    return st == HAZE_OK ? get_non_negative(c, o, path, "cool_base", &t->cool_base) : st;
}

static haze_status parse_distance(const scene_ctx *c, const cJSON *o, const char *path, void *out)
{
    haze_distance_blend *d = out;
    if (!cJSON_IsObject(o) || !cJSON_HasObjectItem(o, "end")) {
        char p[96];
        snprintf(p, sizeof p, "%s.end", path);
        return scene_bad(c, p, "a distance where the blend reaches the color (required)", NULL);
    }
    haze_status st = get_non_negative(c, o, path, "start", &d->start);
    if (st == HAZE_OK)
        st = scene_get_number(c, o, path, "end", d->start, true, HUGE_VAL, true,
                              "a finite distance beyond start", &d->end);
    if (st == HAZE_OK)
        st = get_exponent(c, o, path, &d->exponent);
    return st == HAZE_OK ? get_color(c, o, path, "color", d->color) : st;
}

static haze_status parse_halo(const scene_ctx *c, const cJSON *o, const char *path, void *out)
{
    haze_halo *h = out;
    haze_status st = get_non_negative(c, o, path, "strength", &h->strength);
    if (st == HAZE_OK)
        st = get_exponent(c, o, path, &h->exponent);
    if (st == HAZE_OK)
        st = scene_get_number(c, o, path, "radius_voxels", 0.0, true, HAZE_HALO_MAX_RADIUS, false,
                              "a radius in voxels in (0, 64]", &h->radius_voxels);
    return st == HAZE_OK ? get_color(c, o, path, "color", h->color) : st;
}

/* One effect's block: false, true or an object of the given keys, read by parse (o may be NULL
 * for true: every key absent). */
typedef haze_status (*block_fn)(const scene_ctx *c, const cJSON *o, const char *path, void *out);

static haze_status parse_block(const scene_ctx *c, const cJSON *il, const char *name,
                               const char *const *keys, block_fn parse, void *out, bool *enabled)
{
    const cJSON *o = cJSON_GetObjectItemCaseSensitive(il, name);
    if (o == NULL)
        return HAZE_OK;
    char path[64];
    snprintf(path, sizeof path, "material.illustration.%s", name);
    if (cJSON_IsBool(o)) {
        *enabled = cJSON_IsTrue(o);
        return *enabled ? parse(c, NULL, path, out) : HAZE_OK;
    }
    if (!cJSON_IsObject(o))
        return scene_bad(c, path, "true, false or an object", o);
    haze_status s = scene_known_keys(c, path, o, keys);
    if (s == HAZE_OK)
        s = parse(c, o, path, out);
    *enabled = s == HAZE_OK;
    return s;
}

haze_status scene_parse_illustration(const scene_ctx *c, const cJSON *il, haze_illustration *out)
{
    static const char *const keys[] = {"silhouette", "boundary", "tone", "distance", "halo", NULL};
    static const char *const silhouette[] = {"strength", "exponent", NULL};
    static const char *const boundary[] = {"constant", "scale", "exponent", NULL};
    static const char *const tone[] = {"warm", "cool", "warm_base", "cool_base", NULL};
    static const char *const distance[] = {"start", "end", "exponent", "color", NULL};
    static const char *const halo[] = {"strength", "exponent", "radius_voxels", "color", NULL};
    if (!cJSON_IsObject(il))
        return scene_bad(c, "material.illustration", "an object", il);
    haze_status s = scene_known_keys(c, "material.illustration", il, keys);
    if (s == HAZE_OK)
        s = parse_block(c, il, "silhouette", silhouette, parse_silhouette, &out->silhouette,
                        &out->silhouette.enabled);
    if (s == HAZE_OK)
        s = parse_block(c, il, "boundary", boundary, parse_boundary, &out->boundary,
                        &out->boundary.enabled);
    if (s == HAZE_OK)
        s = parse_block(c, il, "tone", tone, parse_tone, &out->tone, &out->tone.enabled);
    if (s == HAZE_OK)
        s = parse_block(c, il, "distance", distance, parse_distance, &out->distance,
                        &out->distance.enabled);
    if (s == HAZE_OK)
        s = parse_block(c, il, "halo", halo, parse_halo, &out->halo, &out->halo.enabled);
    return s;
}
