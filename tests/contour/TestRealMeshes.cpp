// Dual contouring of real surfaces turned into level sets: the genus-1 kitten of the reference
// set and a CAD part from Debian's gmsh-doc (STEP, surfaced with `gmsh -2`). The quad and hex
// boundaries must be closed oriented 2-manifolds with the input's Euler characteristic. And a
// real MRI scan (volpack's brainsmall.den), whose noisy surface is where quads fold.
#include "support/BrainScan.h"
#include "support/DebianData.h"
#include "support/MeshChecks.h"
#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/inputs/ReadVolume.h"
#include "vdbmesh/quality/Quality.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

using namespace vdbmesh;

namespace {

/// Euler characteristics of the components of a triangle file (.obj or ASCII .stl), with
/// vertices welded by exact coordinates.
std::vector<long> triangleFileEuler(const std::string& path)
{
    std::ifstream in(path);
    std::vector<Vec3> points;
    std::vector<std::array<Index, 3>> triangles;
    std::map<std::array<double, 3>, Index> weld;
    auto vertex = [&](double x, double y, double z) {
        auto [it, added] = weld.insert({{x, y, z}, Index(points.size())});
        if (added) points.push_back(Vec3(x, y, z));
        return it->second;
    };
    std::string line;
    std::vector<Index> objIds, facet;
    while (std::getline(in, line)) {
        std::istringstream ls(line);
        std::string key;
        ls >> key;
        if (key == "v") {
            double x, y, z;
            ls >> x >> y >> z;
            objIds.push_back(vertex(x, y, z));
        } else if (key == "f") {
            std::vector<Index> f;
            std::string tok;
            while (ls >> tok) f.push_back(objIds[std::stoul(tok.substr(0, tok.find('/'))) - 1]);
            for (size_t k = 1; k + 1 < f.size(); ++k) triangles.push_back({f[0], f[k], f[k + 1]});
        } else if (key == "vertex") {
            double x, y, z;
            ls >> x >> y >> z;
            facet.push_back(vertex(x, y, z));
            if (facet.size() == 3) {
                triangles.push_back({facet[0], facet[1], facet[2]});
                facet.clear();
            }
        }
    }
    // Components by union-find over triangle edges, then V - E + F per component.
    std::vector<Index> parent(points.size());
    for (Index i = 0; i < parent.size(); ++i) parent[i] = i;
    std::function<Index(Index)> find = [&](Index x) { return parent[x] == x ? x : parent[x] = find(parent[x]); };
    std::set<std::pair<Index, Index>> edges;
    for (const auto& t : triangles)
        for (int k = 0; k < 3; ++k) {
            const Index a = t[k], b = t[(k + 1) % 3];
            parent[find(a)] = find(b);
            edges.insert({std::min(a, b), std::max(a, b)});
        }
    std::map<Index, long> chi;
    for (Index i = 0; i < points.size(); ++i) chi[find(i)] += 1;
    for (const auto& e : edges) chi[find(e.first)] -= 1;
    for (const auto& t : triangles) chi[find(t[0])] += 1;
    std::vector<long> out;
    for (const auto& [root, c] : chi) out.push_back(c);
    std::sort(out.begin(), out.end());
    return out;
}

void expectSameTopology(const std::vector<Quad>& quads, const std::vector<long>& expected)
{
    const test::SurfaceCheck c = test::checkSurface(quads);
    EXPECT_TRUE(c.manifold) << c.problem;
    std::vector<long> euler = c.euler;
    std::sort(euler.begin(), euler.end());
    EXPECT_EQ(euler, expected);
}

void meshAndCheck(const std::string& path, int dim)
{
    const std::vector<long> expected = triangleFileEuler(path);
    ASSERT_FALSE(expected.empty());
    ReadOptions read;
    read.dim = dim;
    const Volume volume = readVolume(path, read);
    const QuadMesh surface = contourQuads(volume, ContourOptions{});
    expectSameTopology(surface.quads, expected);
    const HexMesh hexes = contourHexes(volume, ContourOptions{});
    const test::HexCheck h = test::checkHexes(hexes);
    EXPECT_TRUE(h.conforming) << h.problem;
    EXPECT_TRUE(h.boundaryMatches) << h.problem;
    EXPECT_EQ(h.inverted, 0u);
    expectSameTopology(hexes.boundary, expected);
}

} // namespace

TEST(RealMeshes, KittenGenusOne)
{
    const std::string kitten = std::string(VDBMESH_SOURCE_DIR) + "/tests/data/surfaces/kitten.obj";
    ASSERT_EQ(triangleFileEuler(kitten), std::vector<long>{0});
    meshAndCheck(kitten, 80);
}

TEST(RealMeshes, CadPartFromGmshDoc)
{
    const std::string step =
        test::debianFile("gmsh-doc", "usr/share/doc/gmsh-doc/doc/gmsh/demos/boolean/component8.step");
    const std::string stl = std::string(VDBMESH_BINARY_DIR) + "/test_data/component8.stl";
    std::string log;
    ASSERT_EQ(test::runCommand("gmsh -2 '" + step + "' -format stl -o '" + stl + "'", &log), 0) << log;
    meshAndCheck(stl, 96);
}

TEST(RealMeshes, MriScanQuadsHaveNoInvertedCorner)
{
    // `-read brainsmall.den dims=128,128,84 offset=62 type=uint8 iso=60 -quad`, no smoothing:
    // a quad positive against its dual edge's grid direction can still fold in its own plane,
    // and quality (Verdict) signs corners by the quad's own normal. Both must be positive.
    const Volume volume = test::brainScan();
    const QuadMesh surface = contourQuads(volume, ContourOptions{});
    ASSERT_GT(surface.quads.size(), 100000u);
    const test::SurfaceCheck c = test::checkSurface(surface.quads);
    EXPECT_TRUE(c.manifold) << c.problem;
    for (Convention convention : {Convention::WorstCorner, Convention::Verdict}) {
        const QualityReport q = measureQuality(surface, convention);
        EXPECT_EQ(q.inverted, 0u) << "worst quad " << q.worstElement << " at " << q.worstCentre;
    }
}
