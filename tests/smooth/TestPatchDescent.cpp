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

// Under the feature floor the worst element's features give way in the patches too, as in the
// optimization (SmoothOptions::featureFloor): on a noisy scan most "sharp edges" are noise,
// and the worst quad of the depth-2 MRI surface had two of its corners on one. Here the only
// vertex that can lift the worst quad is a feature vertex, pushed off its place on a plane.
TEST(PatchDescent, FeaturesGiveWayUnderTheFeatureFloor)
{
    constexpr int kSide = 4;
    QuadMesh grid;
    for (int j = 0; j <= kSide; ++j)
        for (int i = 0; i <= kSide; ++i) grid.points.push_back(Vec3(i, j, 0));
    auto id = [](int i, int j) { return Index(j * (kSide + 1) + i); };
    for (int j = 0; j < kSide; ++j)
        for (int i = 0; i < kSide; ++i) grid.quads.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
    const Index feature = id(2, 2);
    const size_t n = grid.points.size();
    QuadModel model{&grid.quads, {}, incidentElements(grid.quads, n)};
    for (size_t q = 0; q < grid.quads.size(); ++q) model.reference.push_back(Vec3(0, 0, 1));
    std::vector<Kind> strict(n, Kind::Fixed), relaxed(n, Kind::Fixed);
    strict[feature] = Kind::Edge;
    relaxed[feature] = Kind::Surface;
    const std::vector<int> tag(n, 0);
    const SurfaceProjector plane = [](const Vec3& p, int) { return Vec3(p.x(), p.y(), 0.0); };
    const auto size = [](Index) { return 1.0; };
    const Adjacency incident = incidentElements(grid.quads, n);

    auto lift = [&](const std::vector<Kind>* relaxedKind, double floor, Vec3& endsAt) {
        std::vector<Vec3> points = grid.points;
        points[feature] = Vec3(2.45, 2.45, 0.0); // its quad toward (3, 3): 0.198
        const PatchMesh<QuadModel, decltype(size)> mesh{model, incident, strict, tag, size, plane, points,
                                                        relaxedKind, floor};
        const PatchReport r = improveWorstPatches(mesh, 3.0, PatchOptions{});
        endsAt = points[feature];
        return r;
    };
    Vec3 at;
    const PatchReport fixedFeature = lift(nullptr, 0.3, at);
    ASSERT_LT(fixedFeature.worstBefore, 0.3);
    EXPECT_EQ(fixedFeature.worstAfter, fixedFeature.worstBefore); // nothing else can move
    EXPECT_EQ(at, Vec3(2.45, 2.45, 0.0));

    const PatchReport aboveFloor = lift(&relaxed, fixedFeature.worstBefore - 0.01, at);
    EXPECT_EQ(aboveFloor.worstAfter, aboveFloor.worstBefore); // the worst is over the floor: the feature holds
    EXPECT_EQ(at, Vec3(2.45, 2.45, 0.0));

    const PatchReport givesWay = lift(&relaxed, 0.3, at);
    std::printf("worst quad with its feature vertex held / giving way: %.4f / %.4f\n", fixedFeature.worstAfter,
                givesWay.worstAfter);
    EXPECT_GT(givesWay.worstAfter, 0.9);
    EXPECT_EQ(at.z(), 0.0); // on its surface
}
