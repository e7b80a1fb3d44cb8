#include "vdbmesh/core/Volume.h"

#include "vdbmesh/core/Error.h"

#include <cmath>

namespace vdbmesh {

double requireIso(const Volume& volume)
{
    if (!volume.iso)
        throw InputError(volume.source,
                         "no isovalue for this scan (give iso=VALUE to -read, -quad or -hex)");
    return *volume.iso;
}

double voxelSize(const Volume& volume)
{
    const openvdb::Vec3d d = volume.grid->voxelSize();
    return std::cbrt(d.x() * d.y() * d.z());
}

} // namespace vdbmesh
