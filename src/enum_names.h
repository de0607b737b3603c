/* Enum names: each enum keeps one table of names indexed by its values, and its public
 * haze_X_parse / haze_X_name pair looks up through these two. Private to src/. */
#ifndef HAZE_ENUM_NAMES_H
#define HAZE_ENUM_NAMES_H

#include <stddef.h>
#include <string.h>

/* The value whose name is name, or -1 when none is (or name is NULL). */
static inline int haze_enum_parse(const char *const *names, int count, const char *name)
{
    for (int i = 0; name != NULL && i < count; ++i)
        if (strcmp(name, names[i]) == 0)
            return i;
    return -1;
}

/* The name of value, or "unknown" outside the table. */
static inline const char *haze_enum_name(const char *const *names, int count, int value)
{
    return value >= 0 && value < count ? names[value] : "unknown";
}

#define HAZE_ENUM_COUNT(names) ((int)(sizeof(names) / sizeof((names)[0])))

#endif
