// A level set's interior as fog: OpenVDB's own sdfToFogVolume, so haze's "fog" use of a level set
// is exactly the density OpenVDB (and Houdini's Convert VDB) make from it.
#include <openvdb/tools/LevelSetUtil.h>

#include "vdb_convert.h"

namespace haze_bridge
{

haze_status sdf_to_fog(openvdb::GridBase &grid, const char *path, const char *shown,
                       haze_error *err)
{
    if (grid.getGridClass() != openvdb::GRID_LEVEL_SET)
        return haze_fail(err, HAZE_ERR_INVALID_ARG,
                         "%s: grid '%s' is not a level set (class '%s'): only a level set's "
                         "interior can be turned into fog",
                         path, shown,
                         openvdb::GridBase::gridClassToString(grid.getGridClass()).c_str());
    if (auto *f = dynamic_cast<openvdb::FloatGrid *>(&grid)) {
        openvdb::tools::sdfToFogVolume(*f);
        return HAZE_OK;
    }
    if (auto *d = dynamic_cast<openvdb::DoubleGrid *>(&grid)) {
        openvdb::tools::sdfToFogVolume(*d);
        return HAZE_OK;
    }
    return haze_fail(err, HAZE_ERR_UNSUPPORTED, "%s: grid '%s': fog needs a float or double grid",
                     path, shown);
}

} // namespace haze_bridge
