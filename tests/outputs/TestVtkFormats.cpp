/// @file TestVtkFormats.cpp
/// @brief .vtu, legacy .vtk, .ply and .obj read back by VTK's own readers (python3 + vtk):
/// counts, cell types, data values and the exact volume / area.
#include "outputs/TestMeshes.h"

#include "vdbmesh/outputs/WriteMesh.h"

#include <cmath>
#include <map>

using namespace vdbmesh;
using namespace vdbmesh::testing;

namespace {

/// What read_vtk.py reports about a file.
struct VtkFacts {
    long points = -1, cells = -1;
    std::map<int, long> types;
    std::map<std::string, std::pair<int, std::vector<double>>> arrays; // "cell:NAME" -> comps, values
    double sizeSum = NAN, sizeMin = NAN, qualitySum = NAN, qualityMin = NAN;
};

/// The python3 that has VTK (Debian's python3-vtk9 installs it for /usr/bin/python3), looked
/// up once.
const std::string& pythonWithVtk()
{
    static const std::string python = [] {
        for (const char* candidate : {"/usr/bin/python3", "python3"}) {
            std::string out;
            if (runCommand(std::string(candidate) + " -c 'import vtkmodules.vtkCommonCore'", out) == 0)
                return std::string(candidate);
        }
        return std::string();
    }();
    return python;
}

VtkFacts readWithVtk(const std::string& path)
{
    VtkFacts facts;
    const std::string python = pythonWithVtk();
    if (python.empty()) {
        ADD_FAILURE() << "no python3 with the vtk module (install Debian's python3-vtk9)";
        return facts;
    }
    std::string out;
    const int rc = runCommand(python + " " VDBMESH_SOURCE_DIR "/tests/outputs/read_vtk.py '" + path + "'", out);
    EXPECT_EQ(rc, 0) << out;
    std::istringstream lines(out);
    std::string line;
    while (std::getline(lines, line)) {
        std::istringstream ls(line);
        std::string key;
        ls >> key;
        if (key == "points") ls >> facts.points;
        else if (key == "cells") ls >> facts.cells;
        else if (key == "type") {
            int t;
            long n;
            ls >> t >> n;
            facts.types[t] = n;
        } else if (key == "array") {
            std::string kind, name;
            int comps;
            long tuples;
            ls >> kind >> name >> comps >> tuples;
            std::vector<double> values;
            double v;
            while (ls >> v) values.push_back(v);
            facts.arrays[kind + ":" + name] = {comps, values};
        } else if (key == "size") ls >> facts.sizeSum >> facts.sizeMin;
        else if (key == "quality") ls >> facts.qualitySum >> facts.qualityMin;
    }
    return facts;
}

HexMesh affineBlockWithData(bool perturb)
{
    HexMesh mesh = hexBlock(2);
    for (Vec3& p : mesh.points) p = affineMap(p);
    if (perturb) perturbInterior(mesh, 2);
    DataArray stress{"von mises", 1, {}};
    for (size_t i = 0; i < mesh.hexes.size(); ++i) stress.values.push_back(0.1 + 1.0 / 3.0 * double(i));
    mesh.cellData.push_back(stress);
    DataArray disp{"displacement", 3, {}};
    for (const Vec3& p : mesh.points)
        for (int k = 0; k < 3; ++k) disp.values.push_back(std::sin(p[k] + k));
    mesh.pointData.push_back(disp);
    DataArray wide{"six", 6, {}}; // more than 4 components: a FIELD array in legacy VTK
    for (size_t i = 0; i < mesh.hexes.size() * 6; ++i) wide.values.push_back(double(i) * 0.25);
    mesh.cellData.push_back(wide);
    return mesh;
}

/// The parameter is the file's ending: ".vtu", ".vtk", or "ascii.vtk" for legacy VTK written
/// as ASCII (WriteOptions::ascii).
class VtkFormat : public ::testing::TestWithParam<std::string> {
protected:
    static WriteOptions options()
    {
        WriteOptions o;
        o.ascii = GetParam().rfind("ascii", 0) == 0;
        return o;
    }
};

} // namespace

TEST_P(VtkFormat, HexBlockReadsBackExactly)
{
    TempDir dir;
    const HexMesh mesh = affineBlockWithData(false);
    const std::string path = dir.file("block" + GetParam());
    writeMesh(path, mesh, options());
    const VtkFacts f = readWithVtk(path);
    EXPECT_EQ(f.points, 27);
    EXPECT_EQ(f.cells, 8);
    EXPECT_EQ(f.types, (std::map<int, long>{{12, 8}}));
    ASSERT_EQ(f.arrays.count("cell:von%20mises"), 1u);
    EXPECT_EQ(f.arrays.at("cell:von%20mises").first, 1);
    // Binary, and ASCII in round-trip digits: exact.
    EXPECT_EQ(f.arrays.at("cell:von%20mises").second, mesh.cellData[0].values);
    ASSERT_EQ(f.arrays.count("point:displacement"), 1u);
    EXPECT_EQ(f.arrays.at("point:displacement").first, 3);
    EXPECT_EQ(f.arrays.at("point:displacement").second, mesh.pointData[0].values);
    ASSERT_EQ(f.arrays.count("cell:six"), 1u);
    EXPECT_EQ(f.arrays.at("cell:six").first, 6);
    EXPECT_EQ(f.arrays.at("cell:six").second, mesh.cellData[1].values);
    // Each hex is an affine image of the unit cube: volume det A, whatever the method.
    EXPECT_NEAR(f.sizeSum, 8 * kAffineDet, 1e-12);
    EXPECT_NEAR(f.sizeMin, kAffineDet, 1e-12);
    EXPECT_NEAR(f.qualitySum, 8 * kAffineDet, 1e-12);
    EXPECT_NEAR(f.qualityMin, kAffineDet, 1e-12);
}

TEST_P(VtkFormat, DistortedBlockKeepsItsVolume)
{
    // Moving the interior node leaves the boundary, so the total volume, unchanged.
    TempDir dir;
    const std::string path = dir.file("distorted" + GetParam());
    writeMesh(path, affineBlockWithData(true), options());
    const VtkFacts f = readWithVtk(path);
    EXPECT_EQ(f.cells, 8);
    EXPECT_NEAR(f.sizeSum, 8 * kAffineDet, 1e-12);
    EXPECT_GT(f.sizeMin, 0.0);
    EXPECT_LT(f.sizeMin, kAffineDet - 0.01) << "the perturbation should change the hex volumes";
}

TEST_P(VtkFormat, InvertedHexHasNegativeVolume)
{
    TempDir dir;
    HexMesh mesh = hexBlock(2);
    Hex& h = mesh.hexes[3];
    h = {h[4], h[5], h[6], h[7], h[0], h[1], h[2], h[3]}; // top and bottom swapped
    const std::string path = dir.file("inverted" + GetParam());
    writeMesh(path, mesh, options());
    const VtkFacts f = readWithVtk(path);
    EXPECT_NEAR(f.qualityMin, -1.0, 1e-12);
}

TEST_P(VtkFormat, CubeSurfaceWithTags)
{
    TempDir dir;
    const QuadMesh mesh = cubeSurface();
    const std::string path = dir.file("cube" + GetParam());
    writeMesh(path, mesh, options());
    const VtkFacts f = readWithVtk(path);
    EXPECT_EQ(f.points, 8);
    EXPECT_EQ(f.cells, 6);
    EXPECT_EQ(f.types, (std::map<int, long>{{9, 6}}));
    ASSERT_EQ(f.arrays.count("cell:surface"), 1u);
    EXPECT_EQ(f.arrays.at("cell:surface").second, (std::vector<double>{1, 1, 0, 0, 0, 0}));
    EXPECT_NEAR(f.sizeSum, 6.0, 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Writers, VtkFormat, ::testing::Values(".vtu", ".vtk", "ascii.vtk"),
    [](const auto& info) { return info.param == "ascii.vtk" ? std::string("ascii_vtk") : info.param.substr(1); });

TEST(SurfaceFormats, HexBoundaryAsPlyAndObjHasTheExactArea)
{
    TempDir dir;
    HexMesh mesh = hexBlock(2);
    for (Vec3& p : mesh.points) p = affineMap(p);
    perturbInterior(mesh, 2); // interior nodes are not on the boundary: area unchanged
    // Area of the parallelepiped A [0,2]^3: 2 * 4 * (|a1 x a2| + |a2 x a3| + |a3 x a1|).
    const Vec3 a1 = affineMap(Vec3(1, 0, 0)) - affineMap(Vec3(0)),
               a2 = affineMap(Vec3(0, 1, 0)) - affineMap(Vec3(0)),
               a3 = affineMap(Vec3(0, 0, 1)) - affineMap(Vec3(0));
    const double area = 8 * (a1.cross(a2).length() + a2.cross(a3).length() + a3.cross(a1).length());
    for (const std::string ext : {".ply", ".obj"}) {
        const std::string path = dir.file("boundary" + ext);
        writeMesh(path, mesh);
        const VtkFacts f = readWithVtk(path);
        EXPECT_EQ(f.points, 27) << ext;
        EXPECT_EQ(f.cells, 24) << ext;
        EXPECT_EQ(f.types, (std::map<int, long>{{9, 24}})) << ext;
        // VTK's PLY and OBJ readers keep points in single precision.
        EXPECT_NEAR(f.sizeSum, area, 1e-6 * area) << ext;
    }
    // The OBJ groups follow the tags, in face order.
    const std::string cube = dir.file("cube.obj");
    writeMesh(cube, cubeSurface());
    const VtkFacts f = readWithVtk(cube);
    ASSERT_EQ(f.arrays.count("cell:GroupIds"), 1u);
    EXPECT_EQ(f.arrays.at("cell:GroupIds").second, (std::vector<double>{0, 0, 1, 1, 1, 1}));
}
