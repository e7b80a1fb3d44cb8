/// @file TestGmshMedit.cpp
/// @brief Gmsh (4.8, the `gmsh` binary) reads our .msh, .vtk and MEDIT .mesh files: element
/// counts, physical groups, and all Jacobians positive (negative for an inverted hex).
#include "outputs/TestMeshes.h"

#include "vdbmesh/outputs/WriteMesh.h"

#include <cmath>
#include <regex>

using namespace vdbmesh;
using namespace vdbmesh::testing;

namespace {

struct GmshFacts {
    long elements = -1;          ///< as gmsh reports reading (.msh)
    long vtkCells = -1;          ///< as gmsh reports reading (.vtk)
    long hexahedra = -1, quadrangles = -1; ///< as gmsh reports reading (.mesh)
    long physicalSurfaces = -1, physicalVolumes = -1;
    double minJ = NAN;           ///< smallest scaled Jacobian minimum over the 3D elements
    bool inverted = false;       ///< gmsh warned about a completely inverted element
};

GmshFacts readWithGmsh(const TempDir& dir, const std::string& file, bool analyse)
{
    GmshFacts facts;
    std::string out;
    if (runCommand("gmsh --version", out) != 0) {
        ADD_FAILURE() << "gmsh not found (install Debian's gmsh): " << out;
        return facts;
    }
    const std::string script = dir.file("check.geo");
    std::string geo = "Merge \"" + file + "\";\n"
                      "s[] = Physical Surface{:};\nPrintf(\"physical surfaces: %g\", #s[]);\n"
                      "v[] = Physical Volume{:};\nPrintf(\"physical volumes: %g\", #v[]);\n";
    if (analyse)
        geo += "Plugin(AnalyseMeshQuality).JacobianDeterminant = 1;\n"
               "Plugin(AnalyseMeshQuality).DimensionOfElements = 3;\n"
               "Plugin(AnalyseMeshQuality).CreateView = 0;\n"
               "Plugin(AnalyseMeshQuality).Run;\n";
    writeText(script, geo);
    const int rc = runCommand("cd '" + dir.path() + "' && gmsh -0 -nopopup check.geo", out);
    EXPECT_EQ(rc, 0) << out;
    EXPECT_EQ(out.find("Error"), std::string::npos) << out;
    std::smatch m;
    if (std::regex_search(out, m, std::regex(R"(Info\s*: (\d+) elements)"))) facts.elements = std::stol(m[1]);
    if (std::regex_search(out, m, std::regex(R"(Info\s*: (\d+) hexahedra)"))) facts.hexahedra = std::stol(m[1]);
    if (std::regex_search(out, m, std::regex(R"(Info\s*: (\d+) quadrangles)"))) facts.quadrangles = std::stol(m[1]);
    if (std::regex_search(out, m, std::regex(R"(Reading (\d+) cells)"))) facts.vtkCells = std::stol(m[1]);
    if (std::regex_search(out, m, std::regex(R"(physical surfaces: (\d+))"))) facts.physicalSurfaces = std::stol(m[1]);
    if (std::regex_search(out, m, std::regex(R"(physical volumes: (\d+))"))) facts.physicalVolumes = std::stol(m[1]);
    // "minJ      =   0.0945,    0.124,    0.148 (min, avg, max)"
    if (std::regex_search(out, m, std::regex(R"(minJ\s+=\s+([-+0-9.eE]+),)"))) facts.minJ = std::stod(m[1]);
    facts.inverted = out.find("completely inverted") != std::string::npos;
    if (analyse) {
        EXPECT_FALSE(std::isnan(facts.minJ)) << "no Jacobian report in:\n" << out;
    }
    return facts;
}

HexMesh distortedBlock(int n)
{
    HexMesh mesh = hexBlock(n);
    for (Vec3& p : mesh.points) p = affineMap(p);
    perturbInterior(mesh, n);
    return mesh;
}

} // namespace

TEST(Gmsh, ReadsHexMshWithPhysicalGroupsAndPositiveJacobians)
{
    TempDir dir;
    HexMesh mesh = distortedBlock(2);
    // Two boundary surfaces: the top faces (z = 2 before the map) are a second tag.
    const HexMesh straight = hexBlock(2);
    for (size_t i = 0; i < mesh.boundary.size(); ++i) {
        double z = 0;
        for (Index v : mesh.boundary[i]) z += straight.points[v][2] / 4;
        mesh.boundaryTags[i] = z == 2 ? 1 : 0;
    }
    mesh.surfaces = {"isosurface", "outer \"sphere\""};
    writeMesh(dir.file("block.msh"), mesh);
    const GmshFacts f = readWithGmsh(dir, "block.msh", true);
    EXPECT_EQ(f.elements, 8 + 24);
    EXPECT_EQ(f.physicalSurfaces, 2);
    EXPECT_EQ(f.physicalVolumes, 1);
    EXPECT_GT(f.minJ, 0.0);
    EXPECT_FALSE(f.inverted);
    const std::string text = readText(dir.file("block.msh"));
    EXPECT_NE(text.find("2 2 \"outer 'sphere'\""), std::string::npos);
}

TEST(Gmsh, ReportsAnInvertedHex)
{
    // The same check must fail on a bad mesh, or it proves nothing.
    TempDir dir;
    HexMesh mesh = distortedBlock(2);
    Hex& h = mesh.hexes[5];
    h = {h[4], h[5], h[6], h[7], h[0], h[1], h[2], h[3]};
    writeMesh(dir.file("inverted.msh"), mesh);
    const GmshFacts f = readWithGmsh(dir, "inverted.msh", true);
    EXPECT_LT(f.minJ, 0.0);
    EXPECT_TRUE(f.inverted);
}

TEST(Gmsh, ReadsLegacyVtkAndMedit)
{
    TempDir dir;
    const HexMesh mesh = distortedBlock(3);
    writeMesh(dir.file("block.vtk"), mesh);
    const GmshFacts vtk = readWithGmsh(dir, "block.vtk", true);
    EXPECT_EQ(vtk.vtkCells, 27);
    EXPECT_GT(vtk.minJ, 0.0);

    writeMesh(dir.file("block.mesh"), mesh);
    const GmshFacts medit = readWithGmsh(dir, "block.mesh", true);
    EXPECT_EQ(medit.hexahedra, 27);
    EXPECT_EQ(medit.quadrangles, 54);
    EXPECT_GT(medit.minJ, 0.0);
    EXPECT_FALSE(medit.inverted);
}

TEST(Gmsh, ReadsQuadSurfaceMsh)
{
    TempDir dir;
    writeMesh(dir.file("cube.msh"), cubeSurface());
    const GmshFacts f = readWithGmsh(dir, "cube.msh", false);
    EXPECT_EQ(f.elements, 6);
    EXPECT_EQ(f.physicalSurfaces, 2);
    EXPECT_EQ(f.physicalVolumes, 0);
}

TEST(TextFormats, NumbersRoundTrip)
{
    // Text writers print enough digits that every double reads back identical.
    TempDir dir;
    QuadMesh mesh = cubeSurface();
    mesh.points[0] = Vec3(0.1 + 0.2, 1.0 / 3.0, -2.0 / 7.0);
    mesh.points[6] = Vec3(1e-300, 123456789.123456789, std::nextafter(1.0, 2.0));
    writeMesh(dir.file("cube.obj"), mesh);
    writeMesh(dir.file("cube.mesh"), mesh);
    writeMesh(dir.file("cube.msh"), mesh);

    std::vector<Vec3> obj;
    std::istringstream objText(readText(dir.file("cube.obj")));
    for (std::string line; std::getline(objText, line);)
        if (line.rfind("v ", 0) == 0) {
            Vec3 p;
            std::sscanf(line.c_str(), "v %lf %lf %lf", &p[0], &p[1], &p[2]);
            obj.push_back(p);
        }
    EXPECT_EQ(obj, mesh.points);

    std::istringstream medit(readText(dir.file("cube.mesh")));
    std::string word;
    while (medit >> word && word != "Vertices") {}
    size_t n = 0;
    medit >> n;
    ASSERT_EQ(n, mesh.points.size());
    for (size_t i = 0; i < n; ++i) {
        Vec3 p;
        int ref;
        medit >> p[0] >> p[1] >> p[2] >> ref;
        EXPECT_EQ(p, mesh.points[i]) << i;
    }
}
