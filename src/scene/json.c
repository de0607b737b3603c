/* The scene parser's JSON field readers: typed, range-checked, with the JSON path in every
 * error. */
#include "scene_parse.h"

#include "haze/ranges.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static const char *type_name(const cJSON *v)
{
    if (v == NULL)
        return "nothing";
    if (cJSON_IsBool(v))
        return "a boolean";
    if (cJSON_IsNull(v))
        return "null";
    if (cJSON_IsNumber(v))
        return "a number";
    if (cJSON_IsString(v))
        return "a string";
    if (cJSON_IsArray(v))
        return "an array";
    if (cJSON_IsObject(v))
        return "an object";
    return "an unknown value";
}

haze_status scene_bad(const scene_ctx *c, const char *path, const char *expected, const cJSON *got)
{
    if (got != NULL && cJSON_IsNumber(got))
        return haze_fail(c->err, HAZE_ERR_PARSE, "%s: %s: expected %s, got %g", c->file, path,
                         expected, got->valuedouble);
    if (got != NULL && cJSON_IsString(got))
        return haze_fail(c->err, HAZE_ERR_PARSE, "%s: %s: expected %s, got \"%.60s\"", c->file,
                         path, expected, got->valuestring);
    return haze_fail(c->err, HAZE_ERR_PARSE, "%s: %s: expected %s, got %s", c->file, path, expected,
                     type_name(got));
}

/* Fails on any key of obj not in the NULL-terminated list. */
haze_status scene_known_keys(const scene_ctx *c, const char *path, const cJSON *obj,
                             const char *const *keys)
{
    for (const cJSON *k = obj->child; k != NULL; k = k->next) {
        bool ok = false;
        for (int i = 0; keys[i] && !ok; ++i)
            ok = strcmp(k->string, keys[i]) == 0;
        if (!ok) {
            char names[256] = "";
            for (int i = 0; keys[i]; ++i) {
                strncat(names, i ? ", " : "", sizeof names - strlen(names) - 1);
                strncat(names, keys[i], sizeof names - strlen(names) - 1);
            }
            return haze_fail(c->err, HAZE_ERR_PARSE,
                             "%s: %s%s%s: unknown key (expected one of: %s)", c->file, path,
                             *path ? "." : "", k->string, names);
        }
    }
    return HAZE_OK;
}

static void join(char *out, size_t n, const char *path, const char *key)
{
    snprintf(out, n, "%s%s%s", path, *path ? "." : "", key);
}

/* A number in [lo, hi] (open ends when lo_open / hi_open). Absent keys keep *v. */
haze_status scene_get_number(const scene_ctx *c, const cJSON *obj, const char *path,
                             const char *key, double lo, bool lo_open, double hi, bool hi_open,
                             const char *expected, double *v)
{
    const cJSON *item = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (item == NULL)
        return HAZE_OK;
    char p[256];
    join(p, sizeof p, path, key);
    if (!cJSON_IsNumber(item) || !isfinite(item->valuedouble))
        return scene_bad(c, p, expected, item);
    const double x = item->valuedouble;
    if (fabs(x) > HAZE_NUMBER_MAX)
        return scene_bad(c, p, HAZE_NUMBER_RANGE, item);
    if ((lo_open ? !(x > lo) : !(x >= lo)) || (hi_open ? !(x < hi) : !(x <= hi)))
        return scene_bad(c, p, expected, item);
    *v = x;
    return HAZE_OK;
}

haze_status scene_get_int(const scene_ctx *c, const cJSON *obj, const char *path, const char *key,
                          double lo, double hi, const char *expected, double *v)
{
    double x = *v;
    haze_status s = scene_get_number(c, obj, path, key, lo, false, hi, false, expected, &x);
    if (s != HAZE_OK)
        return s;
    if (x != floor(x)) {
        char p[256];
        join(p, sizeof p, path, key);
        return scene_bad(c, p, expected, cJSON_GetObjectItemCaseSensitive(obj, key));
    }
    *v = x;
    return HAZE_OK;
}

haze_status scene_get_vec3(const scene_ctx *c, const cJSON *obj, const char *path, const char *key,
                           double lo, const char *expected, double v[3])
{
    const cJSON *item = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (item == NULL)
        return HAZE_OK;
    char p[256];
    join(p, sizeof p, path, key);
    if (!cJSON_IsArray(item) || cJSON_GetArraySize(item) != 3)
        return scene_bad(c, p, expected, item);
    for (int a = 0; a < 3; ++a) {
        const cJSON *e = cJSON_GetArrayItem(item, a);
        char pe[300];
        snprintf(pe, sizeof pe, "%s[%d]", p, a);
        if (!cJSON_IsNumber(e) || !isfinite(e->valuedouble) || !(e->valuedouble >= lo))
            return scene_bad(c, pe, expected, e);
        if (fabs(e->valuedouble) > HAZE_NUMBER_MAX)
            return scene_bad(c, pe, HAZE_NUMBER_RANGE, e);
        v[a] = e->valuedouble;
    }
    return HAZE_OK;
}

/* A string from a fixed set; *index gets its position. */
haze_status scene_get_choice(const scene_ctx *c, const cJSON *obj, const char *path,
                             const char *key, const char *const *choices, int *index)
{
    const cJSON *item = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (item == NULL)
        return HAZE_OK;
    char p[256], expected[256] = "one of";
    join(p, sizeof p, path, key);
    for (int i = 0; choices[i]; ++i) {
        if (cJSON_IsString(item) && strcmp(item->valuestring, choices[i]) == 0) {
            *index = i;
            return HAZE_OK;
        }
        strncat(expected, i ? ", \"" : " \"", sizeof expected - strlen(expected) - 1);
        strncat(expected, choices[i], sizeof expected - strlen(expected) - 1);
        strncat(expected, "\"", sizeof expected - strlen(expected) - 1);
    }
    return scene_bad(c, p, expected, item);
}

haze_status scene_get_enum(const scene_ctx *c, const cJSON *obj, const char *path, const char *key,
                           const scene_enum *e, int *value)
{
    const cJSON *item = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (item == NULL)
        return HAZE_OK;
    const int v = cJSON_IsString(item) ? e->parse(item->valuestring) : -1;
    if (v >= 0) {
        *value = v;
        return HAZE_OK;
    }
    char p[256], expected[256] = "one of";
    join(p, sizeof p, path, key);
    for (int i = 0; strcmp(e->name(i), "unknown") != 0; ++i) {
        strncat(expected, i ? ", \"" : " \"", sizeof expected - strlen(expected) - 1);
        strncat(expected, e->name(i), sizeof expected - strlen(expected) - 1);
        strncat(expected, "\"", sizeof expected - strlen(expected) - 1);
    }
    return scene_bad(c, p, expected, item);
}

haze_status scene_get_object(const scene_ctx *c, const cJSON *root, const char *key,
                             const cJSON **out)
{
    *out = cJSON_GetObjectItemCaseSensitive(root, key);
    if (*out != NULL && !cJSON_IsObject(*out))
        return scene_bad(c, key, "an object", *out);
    return HAZE_OK;
}
