/* haze/sample_kernels.h: the marcher's density samples, a batch at a time.
 *
 * A batch is up to HAZE_SAMPLE_BATCH points of one index-space ray, p = origin + t dir for each
 * t of ts[]: out[i] is haze_sample_trilinear_clean at that point, bit for bit (the points must be
 * within HAZE_SAMPLE_INDEX_LIMIT, as the marcher's clipped samples are), and bit i of *bad is set
 * when sample i read a NaN, infinite or negative voxel (counted as 0). The scalar kernel is plain
 * C; the AVX2 one does four points at once where all four cells lie inside the accessor's cached
 * leaf (the common case inside dense data) with the very same IEEE operations in the same order,
 * so the two agree exactly (tests/test_sampler.c checks it on random rays). Which one runs is
 * chosen at run time from the CPU, once per render (haze_medium_init keeps the table).
 * Thread-safe with one accessor per thread; the tables are constant. */
#ifndef HAZE_SAMPLE_KERNELS_H
#define HAZE_SAMPLE_KERNELS_H

#include <stdint.h>

#include "haze/hdda.h"
#include "haze/tree.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { HAZE_SAMPLE_BATCH = 64 };

typedef void (*haze_trilinear_batch_fn)(haze_accessor *acc, const haze_iray *ray, const double *ts,
                                        int n, double *out, uint64_t *bad);

typedef struct haze_sample_kernels {
    const char *name; /* "scalar", "avx2" */
    haze_trilinear_batch_fn trilinear;
} haze_sample_kernels;

/* The fastest kernels this CPU runs (AVX2 when it has it). Static; never NULL. */
const haze_sample_kernels *haze_sample_kernels_get(void);

/* The plain C kernels, on any CPU. */
const haze_sample_kernels *haze_sample_kernels_scalar(void);

/* The AVX2 kernels, or NULL when the CPU lacks AVX2 or the build has none. */
const haze_sample_kernels *haze_sample_kernels_avx2(void);

#ifdef __cplusplus
}
#endif
#endif
