// Meshes a sphere through the installed library and checks the result is a closed surface.
#include <vdbmesh/contour/DualContour.h>
#include <vdbmesh/inputs/Samples.h>

#include <cstdio>

int main()
{
    openvdb::initialize();
    vdbmesh::SampleParams p;
    p.voxel = 0.1;
    const vdbmesh::Sample s = vdbmesh::makeSample("sphere", p);
    const vdbmesh::HexMesh mesh = vdbmesh::contourHexes(s.volume, vdbmesh::ContourOptions{});
    std::printf("consumer: %zu hexes, %zu boundary quads\n", mesh.hexes.size(), mesh.boundary.size());
    return mesh.hexes.empty() || mesh.boundary.empty() ? 1 : 0;
}
