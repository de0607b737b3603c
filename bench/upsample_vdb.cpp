// bench/upsample_vdb: a production-size fog volume from a real one, for bench/vs_vdb_render_real.
//
//   bench_upsample IN.vdb OUT.vdb FACTOR [GRID]
//
// Reads GRID (default: density) of IN.vdb and writes it to OUT.vdb resampled FACTOR times finer
// per axis with OpenVDB's own tools (tools::resampleToMatch with the trilinear BoxSampler, the
// reconstruction both renderers use): the same world extent and field, FACTOR^3 as many active
// voxels. The voxel i of the input is the voxel FACTOR * i of the output, so both grids sample
// the same function at the input's voxel centers. The file is written to OUT.vdb.tmp and renamed.
#include <openvdb/openvdb.h>
#include <openvdb/tools/GridTransformer.h>
#include <openvdb/tools/Interpolation.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

int main(int argc, char **argv)
{
    if (argc < 4 || argc > 5) {
        std::fprintf(stderr, "usage: bench_upsample IN.vdb OUT.vdb FACTOR [GRID]\n");
        return 2;
    }
    const std::string in = argv[1], out = argv[2], name = argc == 5 ? argv[4] : "density";
    const int factor = std::atoi(argv[3]);
    if (factor < 1 || factor > 16) {
        std::fprintf(stderr, "bench_upsample: FACTOR must be 1 to 16 (got '%s')\n", argv[3]);
        return 2;
    }
    try {
        openvdb::initialize();
        openvdb::io::File file(in);
        file.open();
        openvdb::GridBase::Ptr base = file.readGrid(name);
        file.close();
        auto src = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
        if (!src) {
            std::fprintf(stderr, "bench_upsample: %s: grid '%s' is not a float grid\n", in.c_str(),
                         name.c_str());
            return 1;
        }
        const openvdb::Vec3d vs = src->voxelSize();
        if (!src->hasUniformVoxels() || !src->transform().isLinear()) {
            std::fprintf(stderr, "bench_upsample: %s: needs a linear transform with cubic voxels\n",
                         in.c_str());
            return 1;
        }
        // Index i of the input is index factor * i of the output: same origin, finer voxels.
        openvdb::math::Transform::Ptr xf = src->transform().copy();
        xf->preScale(1.0 / factor);
        openvdb::FloatGrid::Ptr dst = openvdb::FloatGrid::create(src->background());
        dst->setTransform(xf);
        openvdb::tools::resampleToMatch<openvdb::tools::BoxSampler>(*src, *dst);
        dst->setName(name);
        dst->setGridClass(src->getGridClass());
        dst->insertMeta(*src);
        const std::string tmp = out + ".tmp";
        openvdb::io::File(tmp).write({dst});
        if (std::rename(tmp.c_str(), out.c_str()) != 0) {
            std::fprintf(stderr, "bench_upsample: %s: cannot rename into place\n", out.c_str());
            return 1;
        }
        std::printf("%s: %s x%d: %llu active voxels (from %llu), voxel size %g\n", out.c_str(),
                    name.c_str(), factor, (unsigned long long)dst->activeVoxelCount(),
                    (unsigned long long)src->activeVoxelCount(), vs[0] / factor);
        return 0;
    } catch (const std::exception &e) {
        std::fprintf(stderr, "bench_upsample: %s: %s\n", in.c_str(), e.what());
        return 1;
    }
}
