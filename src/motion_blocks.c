/* The block map of motion.c. See motion_blocks.h. */
#include "motion_blocks.h"

#include <stdlib.h>
#include <string.h>

static size_t block_hash(const int32_t k[3], size_t cap)
{
    uint64_t h = (uint64_t)(uint32_t)k[0] * 0x9e3779b97f4a7c15ull;
    h ^= (uint64_t)(uint32_t)k[1] * 0xc2b2ae3d27d4eb4full;
    h ^= (uint64_t)(uint32_t)k[2] * 0x165667b19e3779f9ull;
    h ^= h >> 29;
    return (size_t)h & (cap - 1);
}

void haze_block_map_free(block_map *m)
{
    free(m->key);
    free(m->value);
    free(m->used);
    memset(m, 0, sizeof *m);
}

bool haze_block_map_init(block_map *m, size_t cap)
{
    m->cap = cap;
    m->count = 0;
    m->key = malloc(cap * sizeof *m->key);
    m->value = malloc(cap * sizeof *m->value);
    m->used = calloc(cap, 1);
    if (m->key == NULL || m->value == NULL || m->used == NULL) {
        haze_block_map_free(m);
        return false;
    }
    return true;
}

static bool block_map_grow(block_map *m)
{
    block_map bigger;
    if (!haze_block_map_init(&bigger, m->cap * 2))
        return false;
    for (size_t i = 0; i < m->cap; ++i)
        if (m->used[i])
            (void)haze_block_map_put(&bigger, m->key[i], m->value[i]);
    haze_block_map_free(m);
    *m = bigger;
    return true;
}

/* value[k] = max(value[k], v); false when out of memory. */
bool haze_block_map_put(block_map *m, const int32_t k[3], float v)
{
    if (2 * (m->count + 1) > m->cap && !block_map_grow(m))
        return false;
    for (size_t i = block_hash(k, m->cap);; i = (i + 1) & (m->cap - 1)) {
        if (!m->used[i]) {
            m->used[i] = 1;
            memcpy(m->key[i], k, sizeof m->key[i]);
            m->value[i] = v;
            m->count++;
            return true;
        }
        if (memcmp(m->key[i], k, sizeof m->key[i]) == 0) {
            if (v > m->value[i])
                m->value[i] = v;
            return true;
        }
    }
}

/* Whether k is in the map, its value in *v. */
bool haze_block_map_find(const block_map *m, const int32_t k[3], float *v)
{
    for (size_t i = block_hash(k, m->cap); m->used[i]; i = (i + 1) & (m->cap - 1))
        if (memcmp(m->key[i], k, sizeof m->key[i]) == 0) {
            *v = m->value[i];
            return true;
        }
    return false;
}

/* The value at k, or 0 when k is not in the map. */
float haze_block_map_get(const block_map *m, const int32_t k[3])
{
    for (size_t i = block_hash(k, m->cap); m->used[i]; i = (i + 1) & (m->cap - 1))
        if (memcmp(m->key[i], k, sizeof m->key[i]) == 0)
            return m->value[i];
    return 0.0f;
}
