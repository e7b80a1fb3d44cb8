#include "vdbmesh/core/Mesh.h"

namespace vdbmesh {

const DataArray* findArray(const std::vector<DataArray>& arrays, const std::string& name)
{
    for (const auto& a : arrays)
        if (a.name == name) return &a;
    return nullptr;
}

void setArray(std::vector<DataArray>& arrays, DataArray array)
{
    for (auto& a : arrays) {
        if (a.name == array.name) {
            a = std::move(array);
            return;
        }
    }
    arrays.push_back(std::move(array));
}

QuadMesh boundarySurface(const HexMesh& mesh)
{
    QuadMesh surface;
    surface.points = mesh.points;
    surface.quads = mesh.boundary;
    surface.tags = mesh.boundaryTags;
    surface.surfaces = mesh.surfaces;
    return surface;
}

} // namespace vdbmesh
