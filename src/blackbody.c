#include "haze/blackbody.h"

/* CIE 1931 2-degree colour matching functions x-bar, y-bar, z-bar every 5 nm from 360 to 830 nm:
 * the CIE's 1 nm table (CIE 018:2019, doi:10.25039/CIE.DS.xvudnb9b, the table of CIE 15:2004)
 * at every fifth wavelength. Summing at 5 nm is the CIE's own practice for smooth spectra. The
 * analytic fit of Wyman, Sloan and Shirley (2013) was tried first: it misses the long-wavelength
 * tail, which dominates below 2000 K, and put 1000 K off by 0.011 in x. */
enum { CMF_FIRST_NM = 360, CMF_STEP_NM = 5, CMF_COUNT = 95 };
static const double cmf[CMF_COUNT][3] = {
    {0.0001299, 3.917e-6, 0.0006061}, /* 360 */
    {0.0002321, 6.965e-6, 0.001086},  /* 365 */
    {0.0004149, 1.239e-5, 0.001946},  /* 370 */
    {0.0007416, 2.202e-5, 0.003486},  /* 375 */
    {0.001368, 3.9e-5, 0.00645},      /* 380 */
    {0.002236, 6.4e-5, 0.01055},      /* 385 */
    {0.004243, 0.00012, 0.02005},     /* 390 */
    {0.00765, 0.000217, 0.03621},     /* 395 */
    {0.01431, 0.000396, 0.06785},     /* 400 */
    {0.02319, 0.00064, 0.1102},       /* 405 */
    {0.04351, 0.00121, 0.2074},       /* 410 */
    {0.07763, 0.00218, 0.3713},       /* 415 */
    {0.13438, 0.004, 0.6456},         /* 420 */
    {0.21477, 0.0073, 1.03905},       /* 425 */
    {0.2839, 0.0116, 1.3856},         /* 430 */
    {0.3285, 0.01684, 1.62296},       /* 435 */
    {0.34828, 0.023, 1.74706},        /* 440 */
    {0.34806, 0.0298, 1.7826},        /* 445 */
    {0.3362, 0.038, 1.77211},         /* 450 */
    {0.3187, 0.048, 1.7441},          /* 455 */
    {0.2908, 0.06, 1.6692},           /* 460 */
    {0.2511, 0.0739, 1.5281},         /* 465 */
    {0.19536, 0.09098, 1.28764},      /* 470 */
    {0.1421, 0.1126, 1.0419},         /* 475 */
    {0.09564, 0.13902, 0.81295},      /* 480 */
    {0.05795, 0.1693, 0.6162},        /* 485 */
    {0.03201, 0.20802, 0.46518},      /* 490 */
    {0.0147, 0.2586, 0.3533},         /* 495 */
    {0.0049, 0.323, 0.272},           /* 500 */
    {0.0024, 0.4073, 0.2123},         /* 505 */
    {0.0093, 0.503, 0.1582},          /* 510 */
    {0.0291, 0.6082, 0.1117},         /* 515 */
    {0.06327, 0.71, 0.07825},         /* 520 */
    {0.1096, 0.7932, 0.05725},        /* 525 */
    {0.1655, 0.862, 0.04216},         /* 530 */
    {0.22575, 0.91485, 0.02984},      /* 535 */
    {0.2904, 0.954, 0.0203},          /* 540 */
    {0.3597, 0.9803, 0.0134},         /* 545 */
    {0.43345, 0.99495, 0.00875},      /* 550 */
    {0.51205, 1.0, 0.00575},          /* 555 */
    {0.5945, 0.995, 0.0039},          /* 560 */
    {0.6784, 0.9786, 0.00275},        /* 565 */
    {0.7621, 0.952, 0.0021},          /* 570 */
    {0.8425, 0.9154, 0.0018},         /* 575 */
    {0.9163, 0.87, 0.00165},          /* 580 */
    {0.9786, 0.8163, 0.0014},         /* 585 */
    {1.0263, 0.757, 0.0011},          /* 590 */
    {1.0567, 0.6949, 0.001},          /* 595 */
    {1.0622, 0.631, 0.0008},          /* 600 */
    {1.0456, 0.5668, 0.0006},         /* 605 */
    {1.0026, 0.503, 0.00034},         /* 610 */
    {0.9384, 0.4412, 0.00024},        /* 615 */
    {0.85445, 0.381, 0.00019},        /* 620 */
    {0.7514, 0.321, 0.0001},          /* 625 */
    {0.6424, 0.265, 5.0e-5},          /* 630 */
    {0.5419, 0.217, 3.0e-5},          /* 635 */
    {0.4479, 0.175, 2.0e-5},          /* 640 */
    {0.3608, 0.1382, 1.0e-5},         /* 645 */
    {0.2835, 0.107, 0.0},             /* 650 */
    {0.2187, 0.0816, 0.0},            /* 655 */
    {0.1649, 0.061, 0.0},             /* 660 */
    {0.1212, 0.04458, 0.0},           /* 665 */
    {0.0874, 0.032, 0.0},             /* 670 */
    {0.0636, 0.0232, 0.0},            /* 675 */
    {0.04677, 0.017, 0.0},            /* 680 */
    {0.0329, 0.01192, 0.0},           /* 685 */
    {0.0227, 0.00821, 0.0},           /* 690 */
    {0.01584, 0.005723, 0.0},         /* 695 */
    {0.0113592, 0.004102, 0.0},       /* 700 */
    {0.00811092, 0.002929, 0.0},      /* 705 */
    {0.00579035, 0.002091, 0.0},      /* 710 */
    {0.00410946, 0.001484, 0.0},      /* 715 */
    {0.00289933, 0.001047, 0.0},      /* 720 */
    {0.00204919, 0.00074, 0.0},       /* 725 */
    {0.00143997, 0.00052, 0.0},       /* 730 */
    {0.000999949, 0.0003611, 0.0},    /* 735 */
    {0.000690079, 0.0002492, 0.0},    /* 740 */
    {0.000476021, 0.0001719, 0.0},    /* 745 */
    {0.000332301, 0.00012, 0.0},      /* 750 */
    {0.000234826, 8.48e-5, 0.0},      /* 755 */
    {0.000166151, 6.0e-5, 0.0},       /* 760 */
    {0.000117413, 4.24e-5, 0.0},      /* 765 */
    {8.30753e-5, 3.0e-5, 0.0},        /* 770 */
    {5.87065e-5, 2.12e-5, 0.0},       /* 775 */
    {4.15099e-5, 1.499e-5, 0.0},      /* 780 */
    {2.93533e-5, 1.06e-5, 0.0},       /* 785 */
    {2.06738e-5, 7.4657e-6, 0.0},     /* 790 */
    {1.45598e-5, 5.2578e-6, 0.0},     /* 795 */
    {1.0254e-5, 3.7029e-6, 0.0},      /* 800 */
    {7.22146e-6, 2.6078e-6, 0.0},     /* 805 */
    {5.08587e-6, 1.8366e-6, 0.0},     /* 810 */
    {3.58165e-6, 1.2934e-6, 0.0},     /* 815 */
    {2.52253e-6, 9.1093e-7, 0.0},     /* 820 */
    {1.77651e-6, 6.4153e-7, 0.0},     /* 825 */
    {1.25114e-6, 4.5181e-7, 0.0},     /* 830 */
};

/* XYZ of a blackbody at kelvin, up to a constant factor: Planck's law, c1 / l^5 / (exp(c2 / (l
 * T)) - 1), summed against the colour matching functions. The factor c1 and the step cancel in
 * every use (chromaticity, luminance normalization). */
static void planck_xyz(double kelvin, double xyz[3])
{
    const double c2_nm_k = 1.438776877e7; /* second radiation constant, nm K (CODATA 2018) */
    double sum[3] = {0.0, 0.0, 0.0};
    for (int n = 0; n < CMF_COUNT; ++n) {
        /* Wavelength in micrometres keeps l^5 near 1. */
        const double nm = (double)(CMF_FIRST_NM + CMF_STEP_NM * n), um = nm * 1e-3;
        const double um2 = um * um;
        const double radiance = 1.0 / (um2 * um2 * um * expm1(c2_nm_k / (nm * kelvin)));
        for (int c = 0; c < 3; ++c)
            sum[c] += radiance * cmf[n][c];
    }
    for (int c = 0; c < 3; ++c)
        xyz[c] = sum[c];
}

static double clamp_kelvin(double kelvin)
{
    return kelvin < HAZE_BLACKBODY_MIN_K
               ? HAZE_BLACKBODY_MIN_K
               : (kelvin > HAZE_BLACKBODY_MAX_K ? HAZE_BLACKBODY_MAX_K : kelvin);
}

void haze_blackbody_xy(double kelvin, double xy[2])
{
    if (!(kelvin > 0.0) || !isfinite(kelvin)) {
        xy[0] = xy[1] = 0.0;
        return;
    }
    double xyz[3];
    planck_xyz(clamp_kelvin(kelvin), xyz);
    const double sum = xyz[0] + xyz[1] + xyz[2];
    xy[0] = xyz[0] / sum;
    xy[1] = xyz[1] / sum;
}

/* Linear sRGB of the blackbody: XYZ to RGB (IEC 61966-2-1, D65), negative components clipped to
 * 0, then scaled to Rec.709 luminance 1. */
static void rgb_at(double kelvin, float rgb[3])
{
    static const double m[3][3] = {
        {3.2404542, -1.5371385, -0.4985314},
        {-0.9692660, 1.8760108, 0.0415560},
        {0.0556434, -0.2040259, 1.0572252},
    };
    double xyz[3], v[3];
    planck_xyz(clamp_kelvin(kelvin), xyz);
    for (int r = 0; r < 3; ++r) {
        v[r] = m[r][0] * xyz[0] + m[r][1] * xyz[1] + m[r][2] * xyz[2];
        v[r] = v[r] > 0.0 ? v[r] : 0.0;
    }
    /* Red is positive everywhere on the locus in [500, 40000] K, so luminance is too. */
    const double luminance = 0.2126 * v[0] + 0.7152 * v[1] + 0.0722 * v[2];
    for (int r = 0; r < 3; ++r)
        rgb[r] = (float)(v[r] / luminance);
}

void haze_blackbody_rgb(double kelvin, float rgb[3])
{
    if (!(kelvin > 0.0) || !isfinite(kelvin)) {
        rgb[0] = rgb[1] = rgb[2] = 0.0f;
        return;
    }
    rgb_at(kelvin, rgb);
}

void haze_blackbody_table_init(haze_blackbody_table *t)
{
    const double step = (HAZE_BLACKBODY_MIRED_MAX - HAZE_BLACKBODY_MIRED_MIN) /
                        (double)(HAZE_BLACKBODY_TABLE_SIZE - 1);
    for (int n = 0; n < HAZE_BLACKBODY_TABLE_SIZE; ++n) {
        const double mired = HAZE_BLACKBODY_MIRED_MIN + step * (double)n;
        rgb_at(1e6 / mired, t->rgb[n]);
    }
}
