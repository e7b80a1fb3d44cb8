// Refinement keeps every element valid on real data, before any smoothing: new vertices go onto
// the surface only as far as no sub-element flips over its parent or folds in its own plane,
// and sub-elements of poor parents that the templates' own positions fold are repaired.
// Real data: the reference bunny and kitten turned into level sets, and an MRI head scan
// (volpack's brainsmall.den, Debian package libvolpack1-dev), noisy and thin.
#include "support/BrainScan.h"
#include "support/MeshChecks.h"
#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/inputs/ReadVolume.h"
#include "vdbmesh/quality/Quality.h"
#include "vdbmesh/refine/Adapt.h"
#include "vdbmesh/smooth/Smooth.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <iostream>

using namespace vdbmesh;

namespace {

Volume surfaceLevelSet(const std::string& name, int dim)
{
    ReadOptions o;
    o.dim = dim;
    return readVolume(std::string(VDBMESH_SOURCE_DIR) + "/tests/data/surfaces/" + name + ".obj", o);
}

RefineCriteria feature(double eps, int depth)
{
    RefineCriteria c;
    c.kind = RefineCriteria::Kind::Feature;
    c.eps = eps;
    c.depth = depth;
    return c;
}

template <typename Mesh>
void expectNoInverted(const Mesh& mesh, const std::string& what)
{
    for (Convention convention : {Convention::WorstCorner, Convention::Verdict}) {
        const QualityReport q = measureQuality(mesh, convention);
        EXPECT_EQ(q.inverted, 0u) << what << ": worst element " << q.worstElement << " at " << q.worstCentre;
    }
}

void report(const std::string& what, const AdaptReport& r, size_t elements)
{
    std::cout << what << ": " << r.elementsBefore << " -> " << elements << " elements, "
              << r.invalidAtTemplate << " invalid at template positions, " << r.invalidLeft << " left\n";
}

} // namespace

TEST(RefineValidity, QuadFeatureRefinementOfRealSurfaces)
{
    // Before the projection was checked: 23 (bunny) and 2 (kitten) inverted quads.
    for (const std::string name : {"bunny", "kitten"}) {
        const Volume volume = surfaceLevelSet(name, 64);
        ContourOptions o;
        o.level = 2;
        const QuadMesh coarse = contourQuads(volume, o);
        AdaptReport r;
        const QuadMesh fine = adaptQuads(coarse, feature(0.2, 1), volume, 0.0, isosurfaceProjector(volume, o), &r);
        report(name + " quads", r, fine.quads.size());
        ASSERT_EQ(r.passes, 1);
        EXPECT_GT(fine.quads.size(), coarse.quads.size());
        EXPECT_EQ(r.invalidLeft, 0u);
        const test::SurfaceCheck c = test::checkSurface(fine.quads);
        EXPECT_TRUE(c.manifold) << c.problem;
        expectNoInverted(fine, name);
    }
}

TEST(RefineValidity, MriScanQuadsAndHexes)
{
    const Volume volume = test::brainScan();
    ContourOptions o;
    o.level = 2;
    const SurfaceProjector project = isosurfaceProjector(volume, o);
    // Quads, two feature passes: a third of the quads were inverted before the projection was
    // checked, and some second-pass sub-quads of poor parents fold at their template positions.
    const QuadMesh coarseQuads = contourQuads(volume, o);
    AdaptReport rq;
    const QuadMesh quads = adaptQuads(coarseQuads, feature(0.3, 2), volume, test::kBrainIso, project, &rq);
    report("MRI quads", rq, quads.quads.size());
    EXPECT_EQ(rq.passes, 2);
    EXPECT_EQ(rq.invalidLeft, 0u);
    EXPECT_TRUE(test::checkSurface(quads.quads).manifold);
    expectNoInverted(quads, "MRI quads");
    {
        // The repair moves vertices one at a time in a fixed order: the same bits on one thread.
        tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
        const QuadMesh serial = adaptQuads(coarseQuads, feature(0.3, 2), volume, test::kBrainIso, project);
        EXPECT_EQ(serial.points, quads.points);
        EXPECT_EQ(serial.quads, quads.quads);
    }

    // Hexes at level 1 refined in a box: sub-hexes of poor parents fold where the templates put
    // them (11 before their repair).
    ContourOptions o1;
    o1.level = 1;
    const HexMesh coarse = contourHexes(volume, o1);
    RefineCriteria roi;
    roi.kind = RefineCriteria::Kind::Roi;
    addRegionOfInterest(roi, "box:40,40,20,80,80,60");
    AdaptReport rh;
    const HexMesh hexes = adaptHexes(coarse, roi, volume, test::kBrainIso, isosurfaceProjector(volume, o1), &rh);
    report("MRI hexes", rh, hexes.hexes.size());
    EXPECT_EQ(rh.invalidLeft, 0u);
    const test::HexCheck h = test::checkHexes(hexes);
    EXPECT_TRUE(h.conforming) << h.problem;
    EXPECT_TRUE(h.boundaryMatches) << h.problem;
    expectNoInverted(hexes, "MRI hexes");
}

TEST(RefineValidity, RepairMakesNoValidElementInvalid)
{
    // Three feature passes on the bunny: sub-hexes of poor parents fold at their template
    // positions, and a repair move that fixed one of them once folded a valid neighbour (the
    // count of invalid elements around the vertex stayed the same, so the move was kept).
    const Volume volume = surfaceLevelSet("bunny", 96);
    ContourOptions o;
    o.level = 3;
    const HexMesh coarse = contourHexes(volume, o);
    AdaptReport r;
    const HexMesh hexes = adaptHexes(coarse, feature(0.1, 3), volume, 0.0, isosurfaceProjector(volume, o), &r);
    report("bunny hexes", r, hexes.hexes.size());
    EXPECT_EQ(r.passes, 3);
    EXPECT_EQ(r.invalidLeft, 0u);
    const test::HexCheck h = test::checkHexes(hexes);
    EXPECT_TRUE(h.conforming) << h.problem;
    EXPECT_TRUE(h.boundaryMatches) << h.problem;
    expectNoInverted(hexes, "bunny hexes");
}
