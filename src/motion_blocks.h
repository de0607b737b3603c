/* Private to motion.c: a map from integer block coordinates to a float that keeps the largest
 * value put (open addressing, at most half full). Not thread-safe; one per build. */
#ifndef HAZE_MOTION_BLOCKS_H
#define HAZE_MOTION_BLOCKS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef struct block_map {
    int32_t (*key)[3];
    float *value;
    uint8_t *used;
    size_t cap, count; /* cap a power of two, count <= cap / 2 */
} block_map;

/* An empty map of cap slots (a power of two); false when out of memory. */
bool haze_block_map_init(block_map *m, size_t cap);
void haze_block_map_free(block_map *m);

/* value[k] = max(value[k], v); false when out of memory. */
bool haze_block_map_put(block_map *m, const int32_t k[3], float v);

/* Whether k is in the map, its value in *v. */
bool haze_block_map_find(const block_map *m, const int32_t k[3], float *v);

/* The value at k, or 0 when k is not in the map. */
float haze_block_map_get(const block_map *m, const int32_t k[3]);

#endif
