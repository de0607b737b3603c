/* The scalar sample kernel and the run-time choice of kernels. See sample_kernels.h. */
#include "haze/sample_kernels.h"

#include "haze/sampler.h"

static void trilinear_scalar(haze_accessor *acc, const haze_iray *ray, const double *ts, int n,
                             double *out, uint64_t *bad)
{
    uint64_t mask = 0;
    for (int i = 0; i < n; ++i) {
        const double t = ts[i];
        const double p[3] = {ray->origin[0] + t * ray->dir[0], ray->origin[1] + t * ray->dir[1],
                             ray->origin[2] + t * ray->dir[2]};
        bool b = false;
        out[i] = haze_sample_trilinear_clean(acc, p, &b);
        mask |= (uint64_t)b << i;
    }
    *bad = mask;
}

static const haze_sample_kernels scalar = {"scalar", trilinear_scalar};

const haze_sample_kernels *haze_sample_kernels_scalar(void)
{
    return &scalar;
}

#if defined(HAZE_HAVE_AVX2_KERNELS)
/* sample_kernels_avx2.c, compiled for AVX2 alone (no FMA: a fused multiply-add would round
 * differently from the scalar path). */
extern const haze_sample_kernels haze_sample_kernels_avx2_table;

const haze_sample_kernels *haze_sample_kernels_avx2(void)
{
    return __builtin_cpu_supports("avx2") ? &haze_sample_kernels_avx2_table : NULL;
}
#else
const haze_sample_kernels *haze_sample_kernels_avx2(void)
{
    return NULL;
}
#endif

const haze_sample_kernels *haze_sample_kernels_get(void)
{
    const haze_sample_kernels *k = haze_sample_kernels_avx2();
    return k != NULL ? k : &scalar;
}
