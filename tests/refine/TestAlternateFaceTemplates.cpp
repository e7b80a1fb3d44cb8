// Face templates along a refinement front alternate their orientation: every side face two of
// them share is a strip face of exactly one (a checkerboard on a flat front), and the refined
// mesh stays conforming.
#include "support/MeshChecks.h"
#include "vdbmesh/refine/AlternateFaceTemplates.h"
#include "vdbmesh/refine/Refine.h"
#include "vdbmesh/refine/Templates.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>

using namespace vdbmesh;

namespace {

/// Per face-template hex, its side faces (sorted vertices) and whether each is a strip face.
std::map<std::array<Index, 4>, std::vector<bool>> sharedSideFaces(const HexMesh& mesh, const std::vector<char>& flags,
                                                                   const std::vector<char>& turned, size_t& faceTemplates)
{
    std::map<std::array<Index, 4>, std::vector<bool>> faces;
    faceTemplates = 0;
    for (size_t h = 0; h < mesh.hexes.size(); ++h) {
        const std::uint8_t pattern = flaggedCorners(mesh.hexes[h], flags);
        const HexTemplate& t = turned[h] ? turnedHexTemplate(pattern) : hexTemplate(pattern);
        const std::uint8_t sides = hexTemplate(pattern).stripFaces | turnedHexTemplate(pattern).stripFaces;
        if (!sides) {
            EXPECT_EQ(turned[h], 0) << "hex " << h << " is no face template but is turned";
            continue;
        }
        ++faceTemplates;
        for (int f = 0; f < 6; ++f) {
            if (!((sides >> f) & 1)) continue;
            std::array<Index, 4> key;
            for (int k = 0; k < 4; ++k) key[k] = mesh.hexes[h][kHexFaces[f][k]];
            std::sort(key.begin(), key.end());
            faces[key].push_back((t.stripFaces >> f) & 1);
        }
    }
    return faces;
}

} // namespace

TEST(AlternateFaceTemplates, CheckerboardOnAFlatFront)
{
    const int n = 6;
    const HexMesh mesh = test::unitBlock(n);
    // The vertices at z = 0 flagged: the bottom layer of hexes are face templates, a flat front.
    std::vector<char> flags(mesh.points.size(), 0);
    for (size_t v = 0; v < mesh.points.size(); ++v) flags[v] = mesh.points[v].z() == 0.0;
    const std::vector<char> turned = refine::alternateFaceTemplates(mesh.hexes, flags);

    size_t faceTemplates = 0, shared = 0;
    for (const auto& [key, strip] : sharedSideFaces(mesh, flags, turned, faceTemplates)) {
        if (strip.size() != 2) continue;
        ++shared;
        EXPECT_NE(strip[0], strip[1]) << "a side face on the strip of both neighbours or of neither";
    }
    EXPECT_EQ(faceTemplates, size_t(n * n));
    EXPECT_EQ(shared, size_t(2 * n * (n - 1)));
    size_t turnedCount = 0;
    for (char t : turned) turnedCount += t;
    EXPECT_EQ(turnedCount, size_t(n * n / 2));

    std::vector<char> refineFlags = flags;
    const HexMesh refined = refineHexes(mesh, refineFlags, SurfaceProjector());
    EXPECT_EQ(refined.hexes.size(), size_t(n * n * 22 + n * n * (n - 1)));
    const test::HexCheck check = test::checkHexes(refined);
    EXPECT_TRUE(check.conforming) << check.problem;
    EXPECT_TRUE(check.boundaryMatches) << check.problem;
    EXPECT_EQ(check.inverted, 0u);
}

// Fronts in the three directions and with steps (random flags, converted): wherever two face
// templates share a side face and the cycle through them can alternate, they do; on a lattice
// every cycle is even, so all of them do.
TEST(AlternateFaceTemplates, EveryFrontOfALatticeAlternates)
{
    const HexMesh mesh = test::unitBlock(8);
    std::vector<char> flags(mesh.points.size(), 0);
    for (size_t v = 0; v < mesh.points.size(); ++v) {
        const Vec3& p = mesh.points[v];
        flags[v] = (p - Vec3(3.2, 4.1, 3.7)).length() < 2.9;
    }
    HexMesh refined = refineHexes(mesh, flags, SurfaceProjector()); // converts the flags in place
    const std::vector<char> turned = refine::alternateFaceTemplates(mesh.hexes, flags);
    size_t faceTemplates = 0, shared = 0;
    for (const auto& [key, strip] : sharedSideFaces(mesh, flags, turned, faceTemplates)) {
        if (strip.size() != 2) continue;
        ++shared;
        EXPECT_NE(strip[0], strip[1]);
    }
    EXPECT_GT(faceTemplates, 20u);
    EXPECT_GT(shared, 10u);
    const test::HexCheck check = test::checkHexes(refined);
    EXPECT_TRUE(check.conforming) << check.problem;
    EXPECT_EQ(check.inverted, 0u);
}
