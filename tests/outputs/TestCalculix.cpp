/// @file TestCalculix.cpp
/// @brief Patch test with CalculiX (ccx): the .inp mesh, *INCLUDEd by a deck the test writes,
/// reproduces a prescribed linear displacement field at the interior nodes exactly.
#include "outputs/TestMeshes.h"

#include "vdbmesh/outputs/WriteMesh.h"

#include <cmath>
#include <iomanip>
#include <map>
#include <set>

using namespace vdbmesh;
using namespace vdbmesh::testing;

namespace {

/// Node ids listed under "*NSET, NSET=name" in an .inp file.
std::set<int> nodeSet(const std::string& inp, const std::string& name)
{
    std::set<int> ids;
    std::istringstream in(inp);
    bool inside = false;
    for (std::string line; std::getline(in, line);) {
        if (!line.empty() && line[0] == '*') {
            inside = line == "*NSET, NSET=" + name;
            continue;
        }
        if (!inside) continue;
        std::istringstream ls(line);
        for (std::string tok; std::getline(ls, tok, ',');) ids.insert(std::stoi(tok));
    }
    return ids;
}

/// u(x) = A x + b, a small linear field.
Vec3 linearField(const Vec3& x)
{
    const double A[3][3] = {{1e-3, 2e-3, -5e-4}, {3e-4, -1e-3, 7e-4}, {2e-4, 4e-4, 1.5e-3}};
    const double b[3] = {1e-2, -2e-2, 5e-3};
    Vec3 u;
    for (int i = 0; i < 3; ++i) u[i] = A[i][0] * x[0] + A[i][1] * x[1] + A[i][2] * x[2] + b[i];
    return u;
}

} // namespace

TEST(Calculix, PatchTestOnDistortedHexBlock)
{
    std::string out;
    ASSERT_EQ(runCommand("command -v ccx", out), 0)
        << "CalculiX 'ccx' not found: it is required for this test (install Debian's calculix-ccx)";

    TempDir dir;
    HexMesh mesh = hexBlock(3);
    for (Vec3& p : mesh.points) p = affineMap(p);
    perturbInterior(mesh, 3);
    writeMesh(dir.file("mesh.inp"), mesh);

    const std::string inp = readText(dir.file("mesh.inp"));
    const std::set<int> boundary = nodeSet(inp, "ISOSURFACE");
    ASSERT_EQ(boundary.size(), 64u - 8u) << "the boundary NSET has every boundary node";
    EXPECT_NE(inp.find("*SURFACE, TYPE=ELEMENT, NAME=ISOSURFACE_1\n"), std::string::npos);

    std::ostringstream job;
    job << std::setprecision(17);
    job << "*INCLUDE, INPUT=mesh.inp\n*MATERIAL, NAME=STEEL\n*ELASTIC\n210000, 0.3\n"
        << "*SOLID SECTION, ELSET=VOLUME, MATERIAL=STEEL\n*STEP\n*STATIC\n*BOUNDARY\n";
    for (int id : boundary) {
        const Vec3 u = linearField(mesh.points[size_t(id - 1)]);
        for (int d = 1; d <= 3; ++d) job << id << ", " << d << ", " << d << ", " << u[d - 1] << '\n';
    }
    // The surface is usable too: a zero pressure on it must be accepted and change nothing.
    job << "*DLOAD\nISOSURFACE_1, P, 0.\n";
    job << "*NODE PRINT, NSET=NALL\nU\n*END STEP\n";
    writeText(dir.file("job.inp"), job.str());

    const int rc = runCommand("cd '" + dir.path() + "' && ccx -i job", out);
    ASSERT_EQ(rc, 0) << out;
    ASSERT_EQ(out.find("*ERROR"), std::string::npos) << out;

    // .dat: "displacements (vx,vy,vz) for set NALL and time ..." then "node ux uy uz" lines.
    std::map<int, Vec3> displacement;
    std::istringstream dat(readText(dir.file("job.dat")));
    bool inside = false;
    for (std::string line; std::getline(dat, line);) {
        if (line.find("displacements") != std::string::npos) {
            inside = true;
            continue;
        }
        if (!inside) continue;
        std::istringstream ls(line);
        int id;
        Vec3 u;
        if (ls >> id >> u[0] >> u[1] >> u[2]) displacement[id] = u;
    }
    ASSERT_EQ(displacement.size(), mesh.points.size());

    double scale = 0;
    for (const Vec3& p : mesh.points) scale = std::max(scale, linearField(p).length());
    int interior = 0;
    for (const auto& [id, u] : displacement) {
        if (boundary.count(id)) continue;
        ++interior;
        const Vec3 exact = linearField(mesh.points[size_t(id - 1)]);
        EXPECT_LE((u - exact).length(), 1e-6 * scale) << "node " << id << ": " << u << " vs " << exact;
    }
    EXPECT_EQ(interior, 8);
}
