#include "vdbmesh/core/Volume.h"

#include "vdbmesh/core/Error.h"

namespace vdbmesh {

double requireIso(const Volume& volume)
{
    if (!volume.iso)
        throw InputError(volume.source,
                         "no isovalue for this scan (give iso=VALUE to -read, -quad or -hex)");
    return *volume.iso;
}

} // namespace vdbmesh
