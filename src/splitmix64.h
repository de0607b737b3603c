/* splitmix64 (Steele, Lea and Flood): the one hash and random stream of haze. Private to src/. */
#ifndef HAZE_SPLITMIX64_H
#define HAZE_SPLITMIX64_H

#include <stdint.h>

/* The stream's increment, 2^64 / golden ratio. */
#define HAZE_SPLITMIX64_GAMMA 0x9e3779b97f4a7c15ull

/* splitmix64's finalizer: a bijection of 64-bit words with good avalanche. */
static inline uint64_t haze_splitmix64_mix(uint64_t x)
{
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ull;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebull;
    x ^= x >> 31;
    return x;
}

/* The next word of the stream whose state is *state. */
static inline uint64_t haze_splitmix64_next(uint64_t *state)
{
    *state += HAZE_SPLITMIX64_GAMMA;
    return haze_splitmix64_mix(*state);
}

/* The top 53 bits of x as a uniform double in [0, 1). */
static inline double haze_unit_double(uint64_t x)
{
    return (double)(x >> 11) * (1.0 / 9007199254740992.0);
}

#endif
