// haze_gen OUTDIR: writes the deterministic procedural volumes that the bundled scenes and the
// tests use. Everything here is a pure function of the code: no clock, no random device.
//
//   cloud.vdb        one billowing cumulus cloud (the default scene)
//   fog_sphere.vdb   a fog sphere with a smooth edge; interior stored as active tiles
//   cloud_field.vdb  48 noisy blobs spread over a 2048^3 domain, mostly empty space
//   tiles.vdb        mostly constant active tiles at both internal levels, a little leaf detail
//   rotated_far.vdb  a blob under a rotated, non-uniformly scaled transform 1e5 units away
//   noise_box.vdb    a 128^3 box of noise, every voxel stored (nothing to skip)
//   fire.vdb         a flame rising along +y: "temperature" (kelvin, about 450 K at the rim to
//                    2350 K in the core, stored only inside the flame) and "density" (thin soot in
//                    the flame, thicker smoke above it), one transform, voxel 0.05
//   plume.vdb        a smoke plume in a 64 x 192 x 64 voxel box that widens and gets more turbulent
//                    with height, for directional lighting, voxel 0.05; beside "density" a vec3s
//                    "Cd" color grid over the same voxels (sooty orange at the source to blue-grey
//                    at the top), which only colored_smoke.json reads
//   phantom.vdb      the 3-D Shepp-Logan head phantom (modified intensities, values in [0, 1]) at
//                    1/64 voxels over [-1, 1]^3, 2x2x2 supersampled, constant regions as tiles
// and, for the memory test (loading one grid must not cost the others):
//   multi_big.vdb    "density" (a noisy ball of radius 80 voxels, 2.1M active voxels) beside
//                    "temperature" and "flame" (float) and "vel" (vec3s) of the same size
//   density_only.vdb the same "density" grid alone
// and, through gen_loader_volumes.cpp, the small files of the loader tests.

#include "gen_volumes.h"

#include <openvdb/math/Maps.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Prune.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace
{

using openvdb::Coord;
using openvdb::Vec3d;

// ---- Deterministic noise: hashed value noise with fBm -----------------------------------------

uint32_t hash3(int32_t x, int32_t y, int32_t z, uint32_t seed)
{
    uint32_t h = seed * 0x9E3779B9u;
    h ^= static_cast<uint32_t>(x) * 0x85EBCA6Bu;
    h = (h << 13) | (h >> 19);
    h ^= static_cast<uint32_t>(y) * 0xC2B2AE35u;
    h = (h << 13) | (h >> 19);
    h ^= static_cast<uint32_t>(z) * 0x27D4EB2Fu;
    h ^= h >> 16;
    h *= 0x7FEB352Du;
    h ^= h >> 15;
    h *= 0x846CA68Bu;
    h ^= h >> 16;
    return h;
}

double lattice(int32_t x, int32_t y, int32_t z, uint32_t seed)
{
    return hash3(x, y, z, seed) * (2.0 / 4294967295.0) - 1.0; // [-1, 1]
}

double smooth(double t)
{
    return t * t * (3.0 - 2.0 * t);
}

double value_noise(double x, double y, double z, uint32_t seed)
{
    const double fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
    const auto ix = static_cast<int32_t>(fx), iy = static_cast<int32_t>(fy),
               iz = static_cast<int32_t>(fz);
    const double u = smooth(x - fx), v = smooth(y - fy), w = smooth(z - fz);
    double c[8];
    for (int n = 0; n < 8; ++n)
        c[n] = lattice(ix + (n >> 2), iy + ((n >> 1) & 1), iz + (n & 1), seed);
    const double x00 = c[0] + (c[4] - c[0]) * u, x01 = c[1] + (c[5] - c[1]) * u;
    const double x10 = c[2] + (c[6] - c[2]) * u, x11 = c[3] + (c[7] - c[3]) * u;
    const double y0 = x00 + (x10 - x00) * v, y1 = x01 + (x11 - x01) * v;
    return y0 + (y1 - y0) * w;
}

double fbm(double x, double y, double z, uint32_t seed, int octaves)
{
    double sum = 0.0, amp = 0.5, freq = 1.0;
    for (int o = 0; o < octaves; ++o) {
        sum += amp * value_noise(x * freq, y * freq, z * freq, seed + static_cast<uint32_t>(o));
        amp *= 0.5;
        freq *= 2.03;
    }
    return sum;
}

// Small deterministic generator for blob placement.
struct Lcg {
    uint64_t s;
    double next()
    {
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        return static_cast<double>(s >> 11) * (1.0 / 9007199254740992.0);
    }
};

} // namespace

namespace haze_gen
{

openvdb::FloatGrid::Ptr fog_grid(const std::string &name)
{
    auto g = openvdb::FloatGrid::create(0.0f);
    g->setName(name);
    g->setGridClass(openvdb::GRID_FOG_VOLUME);
    return g;
}

// Adds a noisy blob of radius r (voxels) at c: density falls from 1 to 0 at the displaced edge.
void add_blob(openvdb::FloatGrid &grid, const Vec3d &c, double r, uint32_t seed, double noise_amp,
              double noise_scale)
{
    auto acc = grid.getAccessor();
    const double reach = r * (1.0 + noise_amp) + 1.0;
    const Coord lo(static_cast<int>(std::floor(c.x() - reach)),
                   static_cast<int>(std::floor(c.y() - reach)),
                   static_cast<int>(std::floor(c.z() - reach)));
    const Coord hi(static_cast<int>(std::ceil(c.x() + reach)),
                   static_cast<int>(std::ceil(c.y() + reach)),
                   static_cast<int>(std::ceil(c.z() + reach)));
    for (int x = lo.x(); x <= hi.x(); ++x)
        for (int y = lo.y(); y <= hi.y(); ++y)
            for (int z = lo.z(); z <= hi.z(); ++z) {
                const Vec3d p(x, y, z);
                const double d = (p - c).length() / r;
                if (d > 1.0 + noise_amp)
                    continue;
                const double n = fbm(x / noise_scale, y / noise_scale, z / noise_scale, seed, 4);
                const double v = (1.0 - d + noise_amp * n) * 2.5;
                if (v <= 0.0)
                    continue;
                const float val = static_cast<float>(std::min(1.0, v));
                const Coord ijk(x, y, z);
                acc.setValue(ijk, std::max(acc.getValue(ijk), val));
            }
}

void write(const std::string &path, const openvdb::GridPtrVec &grids)
{
    openvdb::io::File file(path);
    file.write(grids);
    file.close();
}

} // namespace haze_gen

namespace
{

using haze_gen::add_blob;
using haze_gen::fog_grid;
using haze_gen::write;

openvdb::FloatGrid::Ptr make_cloud()
{
    auto g = fog_grid("density");
    // A cumulus: a flat-bottomed heap of overlapping billows.
    Lcg rng{7};
    add_blob(*g, Vec3d(0, 0, 0), 34.0, 11, 0.35, 9.0);
    for (int b = 0; b < 10; ++b) {
        const double a = rng.next() * 6.283185307179586;
        const double rad = 18.0 + 22.0 * rng.next();
        const Vec3d c(std::cos(a) * rad, 8.0 + 18.0 * rng.next(), std::sin(a) * rad * 0.7);
        add_blob(*g, c, 16.0 + 10.0 * rng.next(), 20 + static_cast<uint32_t>(b), 0.4, 7.0);
    }
    // Cut the base flat, as condensation level does.
    for (auto it = g->tree().beginValueOn(); it; ++it)
        if (it.getCoord().y() < -20) {
            it.setValue(0.0f);
            it.setValueOff();
        }
    openvdb::tools::prune(g->tree());
    g->setTransform(openvdb::math::Transform::createLinearTransform(0.05));
    return g;
}

openvdb::FloatGrid::Ptr make_fog_sphere()
{
    auto g = fog_grid("density");
    const int r = 40;
    auto acc = g->getAccessor();
    for (int x = -r - 4; x <= r + 4; ++x)
        for (int y = -r - 4; y <= r + 4; ++y)
            for (int z = -r - 4; z <= r + 4; ++z) {
                const double d = std::sqrt(double(x * x + y * y + z * z));
                const double v = std::min(1.0, (r - d) / 6.0); // 6-voxel soft edge
                if (v > 0.0)
                    acc.setValue(Coord(x, y, z), static_cast<float>(v));
            }
    // The solid interior collapses into active tiles.
    openvdb::tools::prune(g->tree());
    return g;
}

openvdb::FloatGrid::Ptr make_cloud_field()
{
    auto g = fog_grid("density");
    Lcg rng{2026};
    for (int b = 0; b < 48; ++b) {
        const Vec3d c(-1024.0 + 2048.0 * rng.next(), -1024.0 + 2048.0 * rng.next(),
                      -1024.0 + 2048.0 * rng.next());
        const double r = 8.0 + 16.0 * rng.next();
        add_blob(*g, c, r, 100 + static_cast<uint32_t>(b), 0.5, 5.0);
    }
    openvdb::tools::prune(g->tree());
    return g;
}

openvdb::FloatGrid::Ptr make_tiles()
{
    auto g = fog_grid("density");
    auto &tree = g->tree();
    // A 384^3 slab of constant density: 128^3 tiles inside the upper nodes.
    tree.fill(openvdb::CoordBBox(Coord(-256, -128, -128), Coord(127, 255, 255)), 0.25f, true);
    // A 64^3 block of another value: 8^3 tiles inside a lower node.
    tree.fill(openvdb::CoordBBox(Coord(136, 8, 8), Coord(199, 71, 71)), 0.75f, true);
    // An inactive tile with a value that is not the background (value, not active).
    tree.fill(openvdb::CoordBBox(Coord(200, 0, 0), Coord(207, 7, 7)), 0.5f, false);
    // A little leaf detail next to the tiles.
    auto acc = g->getAccessor();
    for (int x = 130; x < 136; ++x)
        for (int y = -20; y < 20; ++y)
            for (int z = -20; z < 20; ++z)
                acc.setValue(
                    Coord(x, y, z),
                    static_cast<float>(0.5 + 0.5 * value_noise(x * 0.3, y * 0.3, z * 0.3, 5)));
    return g;
}

// A 128^3 box of fBm noise with every voxel stored: nothing for the DDA to skip.
openvdb::FloatGrid::Ptr make_noise_box()
{
    auto g = fog_grid("density");
    auto acc = g->getAccessor();
    for (int x = 0; x < 128; ++x)
        for (int y = 0; y < 128; ++y)
            for (int z = 0; z < 128; ++z)
                acc.setValue(
                    Coord(x, y, z),
                    static_cast<float>(0.55 + 0.45 * fbm(x / 11.0, y / 11.0, z / 11.0, 3, 4)));
    return g;
}

openvdb::FloatGrid::Ptr make_rotated_far()
{
    auto g = fog_grid("density");
    add_blob(*g, Vec3d(10, -5, 3), 20.0, 77, 0.3, 6.0);
    auto xf = openvdb::math::Transform::createLinearTransform(1.0);
    xf->preScale(Vec3d(0.5, 1.0, 2.0));
    xf->postRotate(0.7, openvdb::math::X_AXIS);
    xf->postRotate(-0.4, openvdb::math::Y_AXIS);
    xf->postTranslate(Vec3d(1.0e5, -2.0e5, 5.0e4));
    g->setTransform(xf);
    return g;
}

// ---- Fire, smoke and phantom volumes ---------------------------------------------------------

double smoothstep(double e0, double e1, double x)
{
    const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

// Three independent fBm fields: a displacement vector for domain warping.
Vec3d fbm3(const Vec3d &p, uint32_t seed, int octaves)
{
    return Vec3d(fbm(p.x(), p.y(), p.z(), seed, octaves),
                 fbm(p.x(), p.y(), p.z(), seed + 101, octaves),
                 fbm(p.x(), p.y(), p.z(), seed + 202, octaves));
}

// Flame radius over its widest radius at height s (0 base, 1 tip): a teardrop, 0.83 at the base,
// widest near s = 0.27, closing to a point at the tip, with a rounded bottom just below the base.
// Past the bottom and the tip it goes negative, so noise can push the flame only a little further.
double flame_profile(double s)
{
    if (s >= 1.0)
        return -2.0 * (s - 1.0);
    if (s < 0.0)
        return 0.834 * (1.0 - (s / 0.06) * (s / 0.06));
    return std::pow(1.0 - s, 1.1) * (0.7 + 1.8 * s) / 0.839;
}

// fire.vdb: a flame rising along +y from a base at y = 0, and its smoke. "temperature" (kelvin)
// is stored only inside the flame: about 450 K at its rim, up to about 2350 K in the core just
// above the base, cooler towards the tips. "density" is thin soot inside the flame and a thicker,
// widening smoke column above it. Both share one transform (voxel 0.05, world = index * 0.05).
openvdb::GridPtrVec make_fire()
{
    const double voxel = 0.05;     // world units
    const double height = 5.0;     // flame base to tip (100 voxels)
    const double radius = 0.85;    // widest flame radius
    const double smoke_base = 3.0; // smoke starts inside the upper flame
    const double smoke_top = 8.0;  // and is gone by here (160 voxels)
    // Noise bounds, so the loops skip only voxels that are provably empty: value noise lies in
    // [-1, 1], fBm of n octaves within 1 - 2^-n, and an fbm3 warp moves a point by at most
    // sqrt(3) (1 - 2^-n) times its amplitude.
    const double fbm3_max = 0.875, fbm4_max = 0.9375, warp3_max = 1.52;
    auto temperature = fog_grid("temperature");
    auto density = fog_grid("density");
    auto t_acc = temperature->getAccessor();
    auto d_acc = density->getAccessor();
    for (int y = -10; y <= 186; ++y) {
        const double py = y * voxel;

        // Flame rows: the flame needs -0.0645 < s < 1.44 at the warped point (see phi below).
        const double s = py / height;
        const double amp = 0.05 + 0.45 * std::clamp(s, 0.0, 1.3);
        const double flame_warp = warp3_max * amp;
        const bool flame_row =
            py > -0.0645 * height - flame_warp && py < 1.44 * height + flame_warp;
        const double flame_reach = radius * (1.0 + fbm3_max) + flame_warp;

        // Smoke rows: the smoke needs 0 < hq < 1 at the warped point and e > 0, i.e. a distance
        // from the axis below (1 + 0.8 fbm4_max) rs.
        const double h = (py - smoke_base) / (smoke_top - smoke_base);
        const double hc = std::clamp(h, 0.0, 1.0);
        const double smoke_amp = 0.15 + 0.6 * hc;
        const double smoke_warp = warp3_max * smoke_amp;
        const bool smoke_row = py > smoke_base - smoke_warp && py < smoke_top + smoke_warp;
        const double hq_max = (py + smoke_warp - smoke_base) / (smoke_top - smoke_base);
        const double smoke_reach =
            (1.0 + 0.8 * fbm4_max) * (0.3 + 0.9 * std::clamp(hq_max, 0.0, 1.0)) + smoke_warp;

        for (int x = -66; x <= 66; ++x)
            for (int z = -66; z <= 66; ++z) {
                const Vec3d p = Vec3d(x, y, z) * voxel;
                const double d_axis = std::sqrt(p.x() * p.x() + p.z() * p.z());
                float kelvin = 0.0f;
                double soot = 0.0;

                // Flame: a warped teardrop whose surface breaks into tongues towards the tip.
                // The warp grows with height, and its noise is stretched along y so features rise
                // as vertical licks.
                if (flame_row && d_axis < flame_reach) {
                    const Vec3d q =
                        p + fbm3(Vec3d(p.x() * 1.5, p.y() * 0.7, p.z() * 1.5), 300, 3) * amp;
                    const double sq = q.y() / height;
                    const double r = radius * flame_profile(sq);
                    const double d = std::sqrt(q.x() * q.x() + q.z() * q.z());
                    const double tongue = fbm(q.x() * 3.0, q.y() * 0.9, q.z() * 3.0, 310, 3);
                    const double phi =
                        (r - d) / radius + (0.15 + 0.85 * std::clamp(sq, 0.0, 1.0)) * tongue;
                    if (phi > 0.0) {
                        const double heat = std::pow(smoothstep(0.0, 0.8, phi), 1.3);
                        const double core = 2250.0 * (1.0 - 0.5 * smoothstep(0.15, 1.1, sq)) *
                                            (0.88 + 0.12 * smoothstep(-0.05, 0.1, sq));
                        const double flicker =
                            1.0 + 0.1 * fbm(q.x() * 4.0, q.y() * 2.0, q.z() * 4.0, 320, 2);
                        const double k = (450.0 + (core - 450.0) * heat) * flicker;
                        kelvin = static_cast<float>(std::clamp(k, 300.0, 2400.0));
                        soot = (0.03 + 0.1 * smoothstep(0.3, 1.0, sq)) * smoothstep(0.0, 0.2, phi);
                    }
                }

                // Smoke: a column that widens and billows as it rises from the flame's tips.
                if (smoke_row && d_axis < smoke_reach) {
                    const Vec3d q = p + fbm3(p * 0.9, 330, 3) * smoke_amp;
                    const double hq = (q.y() - smoke_base) / (smoke_top - smoke_base);
                    const double rs = 0.3 + 0.9 * std::clamp(hq, 0.0, 1.0);
                    const double d = std::sqrt(q.x() * q.x() + q.z() * q.z()) / rs;
                    const double billow = fbm(q.x() * 1.8, q.y() * 1.8, q.z() * 1.8, 340, 4);
                    const double e = 1.0 - d + 0.8 * billow;
                    const double smoke =
                        0.7 * smoothstep(0.0, 0.8, e) * (1.0 - 0.4 * std::clamp(hq, 0.0, 1.0)) *
                        smoothstep(0.0, 0.25, hq) * (1.0 - smoothstep(0.7, 1.0, hq));
                    soot = std::max(soot, smoke);
                }

                const Coord ijk(x, y, z);
                if (kelvin > 0.0f)
                    t_acc.setValue(ijk, kelvin);
                if (soot > 1e-3)
                    d_acc.setValue(ijk, static_cast<float>(soot));
            }
    }
    auto xf = openvdb::math::Transform::createLinearTransform(voxel);
    temperature->setTransform(xf);
    density->setTransform(xf);
    return {density, temperature};
}

// plume.vdb: a smoke plume from a small source at the bottom of a 64 x 192 x 64 voxel box: a
// column that drifts, widens and gets more turbulent with height, with billows, thinning as it
// rises. Voxel 0.05 (world = index * 0.05).
openvdb::FloatGrid::Ptr make_plume()
{
    auto g = fog_grid("density");
    auto acc = g->getAccessor();
    for (int y = 0; y < 192; ++y) {
        const double h = y / 191.0;
        // The centre line drifts slowly sideways, more with height.
        const double cx = 6.0 * h * h * (0.5 + fbm(0.3, y / 60.0, 0.7, 400, 2));
        const double cz = 5.0 * h * h * fbm(0.9, y / 60.0, 0.2, 410, 2);
        const double r = 4.0 + 17.0 * std::pow(h, 0.85);
        const double warp = 1.5 + 10.0 * h;
        // Nothing beyond this distance from the centre line can be dense: |fbm| < 0.94 for 4
        // octaves, so the billows reach at most 1.875 (0.2 + 0.6 h) radii past the edge, and the
        // warp moves points by at most sqrt(3) * 0.875 * warp.
        const double reach = r * (1.0 + 1.875 * (0.2 + 0.6 * h)) + 1.52 * warp + 1.0;
        for (int x = -32; x < 32; ++x)
            for (int z = -32; z < 32; ++z) {
                if (std::hypot(x - cx, z - cz) > reach)
                    continue;
                const Vec3d p(x, y, z);
                const Vec3d q = p + fbm3(p / 14.0, 420, 3) * warp;
                const double d = std::hypot(q.x() - cx, q.z() - cz) / r;
                const double billow = fbm(q.x() / 7.0, q.y() / 7.0, q.z() / 7.0, 430, 4);
                const double e = 1.0 - d + (0.2 + 0.6 * h) * billow * 2.0;
                const double v = std::clamp(e * 1.6, 0.0, 1.0) * (1.0 - 0.6 * h) *
                                 smoothstep(0.0, 6.0, y) * (1.0 - smoothstep(165.0, 191.0, y)) *
                                 (1.0 - smoothstep(26.0, 32.0, std::max(std::abs(x), std::abs(z))));
                if (v > 1e-3)
                    acc.setValue(Coord(x, y, z), static_cast<float>(v));
            }
    }
    g->setTransform(openvdb::math::Transform::createLinearTransform(0.05));
    return g;
}

// phantom.vdb: the 3-D Shepp-Logan head phantom, ten additive ellipsoids in [-1, 1]^3. The table
// is the "modified Shepp-Logan" of M. Schabel's phantom3d.m (MATLAB Central File Exchange 9416),
// the 3-D extension of Shepp & Logan (1974) in the style of Kak & Slaney, "Principles of
// Computerized Tomographic Imaging" (1988); its higher-contrast intensities are from P. Toft,
// "The Radon Transform" (1996), pp. 199-200. Columns: intensity A (here in tenths, so sums are
// exact), semi-axes a b c, centre x0 y0 z0, Euler angles phi theta psi (degrees). As in phantom3d,
// a point x is inside when R x - centre lies in the axis-aligned ellipsoid, R the z-x-z rotation.
// Values: skull 1, brain 0.2, ventricles 0, the small features 0.3 (0.4 where they overlap).
openvdb::FloatGrid::Ptr make_phantom()
{
    struct Ellipsoid {
        int tenths;
        double a, b, c, x0, y0, z0, phi, theta, psi;
    };
    static const Ellipsoid table[10] = {
        {10, 0.6900, 0.920, 0.810, 0.00, 0.0000, 0.00, 0, 0, 0},
        {-8, 0.6624, 0.874, 0.780, 0.00, -0.0184, 0.00, 0, 0, 0},
        {-2, 0.1100, 0.310, 0.220, 0.22, 0.0000, 0.00, -18, 0, 10},
        {-2, 0.1600, 0.410, 0.280, -0.22, 0.0000, 0.00, 18, 0, 10},
        {1, 0.2100, 0.250, 0.410, 0.00, 0.3500, -0.15, 0, 0, 0},
        {1, 0.0460, 0.046, 0.050, 0.00, 0.1000, 0.25, 0, 0, 0},
        {1, 0.0460, 0.046, 0.050, 0.00, -0.1000, 0.25, 0, 0, 0},
        {1, 0.0460, 0.023, 0.050, -0.08, -0.6050, 0.00, 0, 0, 0},
        {1, 0.0230, 0.023, 0.020, 0.00, -0.6060, 0.00, 0, 0, 0},
        {1, 0.0230, 0.046, 0.020, 0.06, -0.6050, 0.00, 0, 0, 0},
    };
    struct Prepared {
        double m[3][3], centre[3], inv_sq[3];
        int tenths;
    };
    std::array<Prepared, 10> ell;
    const double deg = 3.141592653589793 / 180.0;
    for (int k = 0; k < 10; ++k) {
        const Ellipsoid &e = table[k];
        const double cphi = std::cos(e.phi * deg), sphi = std::sin(e.phi * deg);
        const double cth = std::cos(e.theta * deg), sth = std::sin(e.theta * deg);
        const double cpsi = std::cos(e.psi * deg), spsi = std::sin(e.psi * deg);
        Prepared &p = ell[static_cast<size_t>(k)];
        const double m[3][3] = {
            {cpsi * cphi - cth * sphi * spsi, cpsi * sphi + cth * cphi * spsi, spsi * sth},
            {-spsi * cphi - cth * sphi * cpsi, -spsi * sphi + cth * cphi * cpsi, cpsi * sth},
            {sth * sphi, -sth * cphi, cth}};
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
                p.m[i][j] = m[i][j];
        p.centre[0] = e.x0;
        p.centre[1] = e.y0;
        p.centre[2] = e.z0;
        p.inv_sq[0] = 1.0 / (e.a * e.a);
        p.inv_sq[1] = 1.0 / (e.b * e.b);
        p.inv_sq[2] = 1.0 / (e.c * e.c);
        p.tenths = e.tenths;
    }

    // 129^3 voxels, index -64..64, world = index / 64; each voxel averages 2 x 2 x 2 samples at
    // +-1/4 voxel. A voxel is active when any of its samples is inside the skull (ellipsoid 0).
    const double voxel = 1.0 / 64.0;
    auto g = fog_grid("density");
    auto acc = g->getAccessor();
    for (int x = -64; x <= 64; ++x)
        for (int y = -64; y <= 64; ++y)
            for (int z = -64; z <= 64; ++z) {
                const double w[3] = {x * voxel, y * voxel, z * voxel};
                if (std::abs(w[0]) > 0.70 || std::abs(w[1]) > 0.93 || std::abs(w[2]) > 0.82)
                    continue;
                int sum = 0;
                bool inside = false;
                for (int n = 0; n < 8; ++n) {
                    const double s[3] = {w[0] + ((n >> 2) - 0.5) * 0.5 * voxel,
                                         w[1] + (((n >> 1) & 1) - 0.5) * 0.5 * voxel,
                                         w[2] + ((n & 1) - 0.5) * 0.5 * voxel};
                    for (size_t k = 0; k < ell.size(); ++k) {
                        const Prepared &e = ell[k];
                        double r = 0.0;
                        for (int i = 0; i < 3; ++i) {
                            const double c = e.m[i][0] * s[0] + e.m[i][1] * s[1] +
                                             e.m[i][2] * s[2] - e.centre[i];
                            r += c * c * e.inv_sq[i];
                        }
                        if (r <= 1.0) {
                            sum += e.tenths;
                            inside = inside || k == 0;
                        } else if (k == 0) {
                            break; // everything else lies inside the skull
                        }
                    }
                }
                if (inside)
                    acc.setValue(Coord(x, y, z), static_cast<float>(std::max(sum, 0) / 80.0));
            }
    // Constant regions (brain, ventricles, skull) collapse into tiles; tolerance 0 merges only
    // blocks whose values are exactly equal.
    openvdb::tools::prune(g->tree(), 0.0f);
    g->setTransform(openvdb::math::Transform::createLinearTransform(voxel));
    return g;
}

// The plume's color: per active density voxel, from sooty orange at the source to blue-grey at
// the top, with a little noise so the tint varies inside the column.
openvdb::Vec3SGrid::Ptr make_plume_color(const openvdb::FloatGrid &density)
{
    auto cd = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    cd->setName("Cd");
    auto acc = cd->getAccessor();
    const Vec3d low(1.0, 0.55, 0.25), high(0.55, 0.65, 0.85);
    for (auto it = density.cbeginValueOn(); it; ++it) {
        const Coord c = it.getCoord();
        const double h = std::clamp(
            c.y() / 191.0 + 0.15 * fbm(c.x() / 9.0, c.y() / 9.0, c.z() / 9.0, 440, 3), 0.0, 1.0);
        const double s = smoothstep(0.05, 0.6, h);
        const Vec3d col = low * (1.0 - s) + high * s;
        acc.setValue(c, openvdb::Vec3s(static_cast<float>(col.x()), static_cast<float>(col.y()),
                                       static_cast<float>(col.z())));
    }
    cd->setTransform(density.transform().copy());
    return cd;
}

// multi_big.vdb and density_only.vdb, for the memory test: the same "density" grid (a noisy ball
// of radius 80 voxels, about 2.1 million active voxels) alone and beside three grids of similar
// size ("temperature", "flame" float; "vel" vec3s), so loading one grid from the big file can be
// compared with loading the file that holds only that grid.
openvdb::GridPtrVec make_multi_big()
{
    auto density = fog_grid("density");
    auto temperature = fog_grid("temperature");
    auto flame = fog_grid("flame");
    auto vel = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    vel->setName("vel");
    auto d_acc = density->getAccessor();
    auto t_acc = temperature->getAccessor();
    auto f_acc = flame->getAccessor();
    auto v_acc = vel->getAccessor();
    const int r = 80;
    for (int x = -r; x <= r; ++x)
        for (int y = -r; y <= r; ++y)
            for (int z = -r; z <= r; ++z) {
                if (x * x + y * y + z * z > r * r)
                    continue;
                const Coord ijk(x, y, z);
                const double n = fbm(x / 9.0, y / 9.0, z / 9.0, 500, 3);
                d_acc.setValue(ijk, static_cast<float>(0.5 + 0.5 * n));
                const double t = value_noise(x / 7.0, y / 7.0, z / 7.0, 510);
                t_acc.setValue(ijk, static_cast<float>(0.5 + 0.5 * t));
                f_acc.setValue(ijk, static_cast<float>(0.25 * (2.0 + n + t)));
                v_acc.setValue(ijk, openvdb::Vec3s(static_cast<float>(n), static_cast<float>(t),
                                                   static_cast<float>(n * t)));
            }
    return {density, temperature, flame, vel};
}

} // namespace

int main(int argc, char **argv)
{
    static const char usage[] = "usage: haze_gen OUTDIR\n"
                                "Writes the procedural test volumes (*.vdb) into OUTDIR.\n";
    if (argc == 2 && (std::strcmp(argv[1], "-h") == 0 || std::strcmp(argv[1], "--help") == 0)) {
        std::fputs(usage, stdout);
        return 0;
    }
    if (argc != 2 || argv[1][0] == '-') {
        if (argc == 2)
            std::fprintf(stderr, "haze_gen: unknown option %s\n", argv[1]);
        std::fputs(usage, stderr);
        return 2;
    }
    const std::string dir = argv[1];
    try {
        openvdb::initialize();
        std::filesystem::create_directories(dir);

        write(dir + "/cloud.vdb", {make_cloud()});
        auto sphere = make_fog_sphere();
        write(dir + "/fog_sphere.vdb", {sphere});
        write(dir + "/cloud_field.vdb", {make_cloud_field()});
        write(dir + "/tiles.vdb", {make_tiles()});
        write(dir + "/rotated_far.vdb", {make_rotated_far()});
        write(dir + "/noise_box.vdb", {make_noise_box()});
        write(dir + "/fire.vdb", make_fire());
        auto plume = make_plume();
        write(dir + "/plume.vdb", {plume, make_plume_color(*plume)});
        write(dir + "/phantom.vdb", {make_phantom()});
        write(dir + "/shapes.vdb", {haze_gen::make_shapes()}); // illustration scenes
        const openvdb::GridPtrVec big = make_multi_big();
        write(dir + "/multi_big.vdb", big);
        write(dir + "/density_only.vdb", {big[0]});

        haze_gen::write_puff_sequence(dir);
        if (!haze_gen::write_loader_volumes(dir, sphere) || !haze_gen::write_level_sets(dir))
            return 1;
    } catch (const std::exception &e) {
        std::fprintf(stderr, "haze_gen: %s\n", e.what());
        return 1;
    }
    return 0;
}
