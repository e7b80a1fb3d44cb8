// The joint descent of a patch (WorstPatches.h) where one surface vertex cannot move: its
// projector throws it off the block at any step, as a scan's thin sheet throws a vertex to its
// other side. The line search freezes that vertex and lifts the others; without the freeze no
// step would pass.
#include "support/MeshChecks.h"
#include "vdbmesh/smooth/ElementModels.h"
#include "vdbmesh/smooth/WorstPatches.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

using namespace vdbmesh;
using namespace vdbmesh::smooth::internal;

TEST(PatchDescent, FreezesAVertexWhoseEveryMoveInverts)
{
    HexMesh mesh = test::unitBlock(4);
    auto at = [&](Index v) { return Vec3(mesh.points[v]); };
    std::vector<Index> free, elements;
    std::vector<int> surface;
    Index jumper = Index(-1);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> jitter(-0.25, 0.25);
    for (size_t v = 0; v < mesh.points.size(); ++v) {
        Vec3& p = mesh.points[v];
        const bool inside = p.x() > 0 && p.x() < 4 && p.y() > 0 && p.y() < 4 && p.z() > 0 && p.z() < 4;
        if (inside) {
            p += Vec3(jitter(rng), jitter(rng), jitter(rng));
            free.push_back(Index(v));
            surface.push_back(kMovesFreely);
        } else if (p.x() == 2 && p.y() == 2 && p.z() == 0) {
            jumper = Index(v); // on the bottom face, sliding on it
            free.push_back(Index(v));
            surface.push_back(0);
        }
    }
    ASSERT_NE(jumper, Index(-1));
    const Vec3 jumperAt = mesh.points[jumper];
    // Anywhere but where it is, the jumper's surface is two cells up, inside the block.
    const SurfaceProjector project = [&](const Vec3& p, int) { return p == jumperAt ? p : p + Vec3(0, 0, 2); };
    for (size_t e = 0; e < mesh.hexes.size(); ++e) elements.push_back(Index(e));
    const HexModel model{&mesh.hexes, &mesh.boundary, incidentElements(mesh.boundary, mesh.points.size())};

    const LocalEval before = evaluateElements(model, elements, at, ScoreParams{});
    ASSERT_EQ(before.inverted, 0);
    Patch<HexModel> patch(model, mesh.points, free, surface, elements, project);
    patch.descend(patchEnergy(30.0, 1.4, before), 1.0, 100, 1e9);
    const LocalEval after = evaluateElements(model, elements, at, ScoreParams{});

    EXPECT_EQ(after.inverted, 0);
    EXPECT_TRUE(mesh.points[jumper] == jumperAt) << "the vertex whose every move inverts stays";
    std::printf("patch with a frozen vertex: worst scaled Jacobian %.4f -> %.4f\n", before.minScaled, after.minScaled);
    EXPECT_GT(after.minScaled, before.minScaled + 0.1);
}
