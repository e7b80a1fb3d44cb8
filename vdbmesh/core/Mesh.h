/// @file Mesh.h
/// @brief The plain mesh types every stage passes along: an all-quad surface and an all-hex volume.
///
/// Node order is canonical inside the library; file writers convert at their own boundary.
/// - Quad: counter-clockwise around the outward normal.
/// - Hex: bottom face counter-clockwise seen from +z (nodes 0-3), then the top face above it
///   (nodes 4-7, node 4 above node 0). This is the VTK / Gmsh / Abaqus C3D8 order.
#pragma once

#include <openvdb/math/Vec3.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace vdbmesh {

using Vec3 = openvdb::math::Vec3d;
using Index = std::uint32_t;
using Quad = std::array<Index, 4>;
using Hex = std::array<Index, 8>;

/// A named per-element or per-vertex array, `components` values per entry, stored flat.
struct DataArray {
    std::string name;
    int components = 1;
    std::vector<double> values;

    size_t size() const { return components > 0 ? values.size() / size_t(components) : 0; }
};

/// Finds an array by name in a list, or returns nullptr.
const DataArray* findArray(const std::vector<DataArray>& arrays, const std::string& name);
/// Adds or replaces an array by name.
void setArray(std::vector<DataArray>& arrays, DataArray array);

/// Names of the surfaces the boundary quads lie on, indexed by tag.
/// Tag 0 is the (first) isosurface; others are e.g. the outer sphere or the second isovalue.
using SurfaceNames = std::vector<std::string>;

/// An all-quad surface.
struct QuadMesh {
    std::vector<Vec3> points;
    std::vector<Quad> quads;       ///< counter-clockwise around the outward normal
    std::vector<int> tags;         ///< per quad: which surface it lies on (index into surfaces)
    SurfaceNames surfaces{"isosurface"};
    std::vector<DataArray> cellData;
    std::vector<DataArray> pointData;
};

/// An all-hex volume with its boundary quads (each a face of exactly one hex, oriented outward).
struct HexMesh {
    std::vector<Vec3> points;
    std::vector<Hex> hexes;
    std::vector<Quad> boundary;    ///< outward oriented boundary faces
    std::vector<int> boundaryTags; ///< per boundary quad: which surface it lies on
    SurfaceNames surfaces{"isosurface"};
    std::vector<DataArray> cellData;
    std::vector<DataArray> pointData;
};

/// The boundary surface of a hex mesh as a quad mesh (same points, so the same vertex indices).
QuadMesh boundarySurface(const HexMesh& mesh);

/// The 6 faces of a hex in canonical order, each counter-clockwise seen from outside
/// (for a positively oriented hex): -z, +z, -y, +x, +y, -x.
constexpr std::array<std::array<int, 4>, 6> kHexFaces{{
    {0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}}};

} // namespace vdbmesh
