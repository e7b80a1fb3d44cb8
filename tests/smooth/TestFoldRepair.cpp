// The fold repair (FoldRepair.h) on random hexes valid at Verdict's 9 points that fold between
// them (their whole-element Bernstein bound finds det J <= 0): with every corner free the repair
// must make each valid everywhere; with its top face fixed (a boundary face whose vertices stay)
// it must either do so or leave the hex as it was; in both, none inverted at the 9 points, the
// worst scaled Jacobian no lower than before, and the same points for 1 and 2 threads. (Random
// jitter of a block's interior vertices gives such folds too rarely to find: it inverts first.)
#include "quality/QualityTestUtil.h"
#include "support/MeshChecks.h"
#include "vdbmesh/quality/JacobianBound.h"
#include "vdbmesh/quality/Quality.h"
#include "vdbmesh/smooth/FoldRepair.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cstdio>
#include <random>

using namespace vdbmesh;
using namespace vdbmesh::smooth::internal;

namespace {

HexMesh singleHex(const std::array<Vec3, 8>& x)
{
    HexMesh m;
    m.points.assign(x.begin(), x.end());
    m.hexes.push_back({0, 1, 2, 3, 4, 5, 6, 7});
    return m;
}

} // namespace

TEST(FoldRepair, FoldsBetweenVerdictPointsAreRepaired)
{
    // Random hexes valid at Verdict's 9 points that fold between them: a few in 10,000.
    std::mt19937 rng(2026);
    int found = 0, repairedWithHalfFixed = 0;
    for (int trial = 0; trial < 40000 && found < 4; ++trial) {
        const HexMesh mesh = singleHex(vdbmesh::testing::randomHex(rng, 0.6));
        const QualityReport before = measureQuality(mesh, Convention::Verdict);
        if (before.inverted > 0 || before.foldedInside == 0) continue;
        ++found;
        // The table names it, as the worst element (one hex: index 0 at the mean of its points).
        EXPECT_EQ(before.firstFolded, 0u);
        EXPECT_NE(formatQualityTable(before).find("first folded: hex 0 at ("), std::string::npos)
            << formatQualityTable(before);
        const double worstBefore = before.metrics[int(Metric::ScaledJacobian)].worst;
        const std::vector<int> tags(8, -1);
        const Adjacency incident = incidentElements(mesh.hexes, 8);
        // All corners free, then the top face fixed (a boundary face whose vertices stay).
        for (int fixedTop : {0, 1}) {
            std::vector<Kind> kinds(8, Kind::Free);
            if (fixedTop) std::fill(kinds.begin() + 4, kinds.end(), Kind::Fixed);
            std::vector<Vec3> points[2];
            FoldRepairReport reports[2];
            for (int threads : {1, 2}) {
                tbb::global_control control(tbb::global_control::max_allowed_parallelism, threads);
                points[threads - 1] = mesh.points;
                reports[threads - 1] =
                    repairFoldedHexes(mesh.hexes, points[threads - 1], kinds, tags, incident, SurfaceProjector(), 3.0);
            }
            EXPECT_EQ(points[0], points[1]) << "trial " << trial;
            HexMesh repaired = mesh;
            repaired.points = points[1];
            const QualityReport after = measureQuality(repaired, Convention::Verdict);
            EXPECT_EQ(reports[1].folded, 1u) << "trial " << trial;
            EXPECT_EQ(after.inverted, 0u) << "trial " << trial;
            EXPECT_GE(after.metrics[int(Metric::ScaledJacobian)].worst, worstBefore) << "trial " << trial;
            if (!fixedTop) {
                EXPECT_EQ(reports[1].repaired, 1u) << "trial " << trial;
            } else {
                repairedWithHalfFixed += int(reports[1].repaired);
                for (int k = 4; k < 8; ++k) EXPECT_EQ(points[1][k], mesh.points[k]) << "trial " << trial;
            }
            // Repaired means valid everywhere; not repaired means left as it was.
            if (reports[1].repaired) {
                EXPECT_EQ(after.foldedInside + after.undecidedInside, 0u) << "trial " << trial;
            } else {
                EXPECT_EQ(points[1], mesh.points) << "trial " << trial;
            }
        }
    }
    EXPECT_EQ(found, 4);
    std::printf("fold repair: %d of %d folded hexes repaired with their top face fixed\n", repairedWithHalfFixed, found);
}
