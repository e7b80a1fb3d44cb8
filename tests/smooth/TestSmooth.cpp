// Quality improvement: the buffer layer keeps the mesh conforming and closed with at most one
// boundary face per hex; the untangler removes every inversion of a deliberately tangled block;
// smoothing never lowers the worst scaled Jacobian, keeps boundary vertices on the isosurface,
// feature vertices on their edges and corners in place; results do not depend on the thread
// count; and the contoured samples reach the quality figures asserted below.
#include "SmoothTestUtil.h"
#include "support/MeshChecks.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <map>
#include <random>
#include <set>

using namespace vdbmesh;

namespace {

/// Moves every interior point of @a mesh by up to @a amplitude in each coordinate, from a fixed
/// seed (the raw 32-bit generator output, so the same on every platform).
void perturbInterior(HexMesh& mesh, double amplitude, unsigned seed)
{
    std::set<Index> boundary;
    for (const Quad& q : mesh.boundary) boundary.insert(q.begin(), q.end());
    std::mt19937 generator(seed);
    auto uniform = [&]() { return double(generator()) / 4294967295.0 * 2.0 - 1.0; };
    for (size_t v = 0; v < mesh.points.size(); ++v) {
        if (boundary.count(Index(v))) continue;
        for (int a = 0; a < 3; ++a) mesh.points[v][a] += amplitude * uniform();
    }
}

/// How many hexes have two or more faces among the boundary quads.
size_t hexesWithTwoBoundaryFaces(const HexMesh& mesh)
{
    std::set<std::array<Index, 4>> faces;
    for (const Quad& q : mesh.boundary) {
        std::array<Index, 4> k = q;
        std::sort(k.begin(), k.end());
        faces.insert(k);
    }
    size_t count = 0;
    for (const Hex& h : mesh.hexes) {
        int onBoundary = 0;
        for (const auto& f : kHexFaces) {
            std::array<Index, 4> k{h[f[0]], h[f[1]], h[f[2]], h[f[3]]};
            std::sort(k.begin(), k.end());
            onBoundary += faces.count(k) ? 1 : 0;
        }
        count += onBoundary >= 2;
    }
    return count;
}

void expectValidHexMesh(const HexMesh& mesh)
{
    const test::HexCheck h = test::checkHexes(mesh);
    EXPECT_TRUE(h.conforming) << h.problem;
    EXPECT_TRUE(h.boundaryMatches) << h.problem;
    EXPECT_EQ(h.inverted, 0u);
    const test::SurfaceCheck s = test::checkSurface(mesh.boundary);
    EXPECT_TRUE(s.closed) << s.problem;
    EXPECT_TRUE(s.oriented) << s.problem;
}

/// A contoured sample with a buffer layer, smoothed, kept for the tests that share it.
struct Smoothed {
    Sample sample;
    HexMesh contoured, layered, mesh;
    QualityReport before, after;
    SmoothReport report;
    double voxel = 0;
};

const Smoothed& smoothed(const std::string& name)
{
    static std::map<std::string, Smoothed> cache;
    auto it = cache.find(name);
    if (it != cache.end()) return it->second;
    Smoothed& s = cache[name];
    s.voxel = 0.1;
    s.sample = test::smoothSample(name, s.voxel);
    s.contoured = contourHexes(s.sample.volume, ContourOptions{});
    s.layered = insertBufferLayer(s.contoured);
    s.mesh = s.layered;
    s.before = measureQuality(s.contoured, Convention::Verdict);
    smoothHexMesh(s.mesh, isosurfaceProjector(s.sample.volume, ContourOptions{}), SmoothOptions{}, &s.report);
    s.after = measureQuality(s.mesh, Convention::Verdict);
    std::cout << test::qualityRow(name + " contoured", s.before) << "\n"
              << test::qualityRow(name + " layer + smoothed", s.after) << "\n";
    return s;
}

} // namespace

TEST(BufferLayer, BlockKeepsBoundaryAndConformity)
{
    const HexMesh mesh = test::unitBlock(3);
    BufferLayerReport r;
    const HexMesh layered = insertBufferLayer(mesh, BufferLayerOptions{}, &r);
    expectValidHexMesh(layered);
    // Before: the block's corner and edge hexes have 2 or 3 boundary faces; after: none.
    EXPECT_GT(hexesWithTwoBoundaryFaces(mesh), 0u);
    EXPECT_EQ(hexesWithTwoBoundaryFaces(layered), 0u);
    EXPECT_EQ(layered.boundary, mesh.boundary);
    EXPECT_EQ(layered.hexes.size(), mesh.hexes.size() + mesh.boundary.size());
    EXPECT_EQ(r.twins, size_t(4 * 4 * 4 - 2 * 2 * 2)); // every boundary vertex of the 4^3 points
    EXPECT_EQ(layered.points.size(), mesh.points.size() + r.twins);
    for (size_t v = 0; v < mesh.points.size(); ++v) EXPECT_EQ(layered.points[v], mesh.points[v]);
    EXPECT_NEAR(test::hexVolume(layered), 27.0, 1e-9) << "the layer fills the same volume";
}

TEST(BufferLayer, SphereAndExteriorTwoSurfaces)
{
    const Sample s = test::smoothSample("sphere", 0.1);
    {
        HexMesh mesh = contourHexes(s.volume, ContourOptions{});
        setArray(mesh.cellData, DataArray{"stale", 1, std::vector<double>(mesh.hexes.size(), 1.0)});
        const HexMesh layered = insertBufferLayer(mesh);
        expectValidHexMesh(layered);
        EXPECT_GT(hexesWithTwoBoundaryFaces(mesh), 0u);
        EXPECT_EQ(hexesWithTwoBoundaryFaces(layered), 0u);
        EXPECT_EQ(layered.boundary, mesh.boundary);
        EXPECT_EQ(layered.boundaryTags, mesh.boundaryTags);
        EXPECT_TRUE(layered.cellData.empty());
        EXPECT_NEAR(test::hexVolume(layered), test::hexVolume(mesh), 1e-9 * test::hexVolume(mesh));
        const DataArray* surface = findArray(layered.pointData, "surface");
        const DataArray* rank = findArray(layered.pointData, "feature_rank");
        ASSERT_TRUE(surface && rank);
        ASSERT_EQ(surface->size(), layered.points.size());
        ASSERT_EQ(rank->size(), layered.points.size());
        for (size_t v = mesh.points.size(); v < layered.points.size(); ++v) {
            EXPECT_EQ(surface->values[v], -1.0);
            EXPECT_EQ(rank->values[v], 0.0);
        }
    }
    {
        ContourOptions o;
        o.region = Region::Exterior;
        o.sphereRadius = 1.6;
        const HexMesh mesh = contourHexes(s.volume, o);
        const HexMesh layered = insertBufferLayer(mesh);
        std::set<int> tags(layered.boundaryTags.begin(), layered.boundaryTags.end());
        EXPECT_EQ(tags.size(), 2u) << "the isosurface and the outer sphere";
        expectValidHexMesh(layered);
        EXPECT_EQ(hexesWithTwoBoundaryFaces(layered), 0u);
        EXPECT_EQ(test::checkSurface(layered.boundary).components, 2u);

        // Smoothing the exterior mesh keeps each boundary vertex on its own surface.
        HexMesh smooth = layered;
        SmoothReport r;
        SmoothOptions so;
        so.iterations = 10;
        so.worstPasses = 3;
        smoothHexMesh(smooth, isosurfaceProjector(s.volume, o), so, &r);
        EXPECT_EQ(r.invertedAfter, 0u);
        EXPECT_GE(r.minScaledJacobianAfter, r.minScaledJacobianBefore);
        for (size_t q = 0; q < smooth.boundary.size(); ++q)
            for (Index v : smooth.boundary[q]) {
                const double d = smooth.boundaryTags[q] == 0 ? s.distance(smooth.points[v])
                                                              : smooth.points[v].length() - 1.6;
                EXPECT_LT(std::abs(d), 0.5 * 0.1) << "vertex " << v << " tag " << smooth.boundaryTags[q];
            }
    }
}

TEST(Untangle, RandomlyTangledBlockIsUntangled)
{
    HexMesh mesh = test::unitBlock(6);
    perturbInterior(mesh, 0.75, 12345u);
    const QualityReport before = measureQuality(mesh, Convention::Verdict);
    ASSERT_GT(before.inverted, 5u) << "the perturbation must tangle the block for this test to mean anything";
    SmoothReport r;
    SmoothOptions o;
    o.optimize = false;
    smoothHexMesh(mesh, SurfaceProjector{}, o, &r); // no projector: the block's boundary stays fixed
    EXPECT_EQ(r.invertedBefore, before.inverted);
    EXPECT_EQ(r.invertedAfter, 0u);
    EXPECT_EQ(measureQuality(mesh, Convention::Verdict).inverted, 0u);
    EXPECT_EQ(test::checkHexes(mesh).inverted, 0u);
    // Then the optimizer makes it good again without tangling it.
    SmoothReport r2;
    smoothHexMesh(mesh, SurfaceProjector{}, SmoothOptions{}, &r2);
    EXPECT_EQ(r2.invertedAfter, 0u);
    EXPECT_GE(r2.minScaledJacobianAfter, r2.minScaledJacobianBefore);
    EXPECT_GT(r2.minScaledJacobianAfter, 0.5);
    // The fixed boundary did not move.
    const HexMesh original = test::unitBlock(6);
    for (const Quad& q : mesh.boundary)
        for (Index v : q) EXPECT_EQ(mesh.points[v], original.points[v]);
}

TEST(Smooth, NeverLowersTheWorstScaledJacobian)
{
    // A valid but poor block, and meshes where the optimizer can only do a little.
    HexMesh mesh = test::unitBlock(5);
    perturbInterior(mesh, 0.2, 777u);
    ASSERT_EQ(measureQuality(mesh, Convention::Verdict).inverted, 0u);
    for (int iterations : {1, 3, 20}) {
        HexMesh m = mesh;
        SmoothReport r;
        SmoothOptions o;
        o.iterations = iterations;
        o.worstPasses = iterations;
        smoothHexMesh(m, SurfaceProjector{}, o, &r);
        const QualityReport after = measureQuality(m, Convention::Verdict);
        EXPECT_GE(after.metrics[int(Metric::ScaledJacobian)].worst, r.minScaledJacobianBefore) << iterations;
        EXPECT_EQ(after.metrics[int(Metric::ScaledJacobian)].worst, r.minScaledJacobianAfter);
        EXPECT_GT(r.minScaledJacobianAfter, r.minScaledJacobianBefore) << "a poor block must improve";
    }
    const Smoothed& s = smoothed("sphere");
    EXPECT_GE(s.report.minScaledJacobianAfter, s.report.minScaledJacobianBefore);
    EXPECT_GE(s.after.metrics[int(Metric::ScaledJacobian)].worst,
              measureQuality(s.layered, Convention::Verdict).metrics[int(Metric::ScaledJacobian)].worst);
}

TEST(Smooth, BoundaryStaysOnTheIsosurface)
{
    for (const char* name : {"sphere", "torus"}) {
        const Smoothed& s = smoothed(name);
        const auto [mean, worst] = test::surfaceDistance(s.sample, s.mesh.points, s.mesh.boundary, s.voxel);
        EXPECT_LT(mean, 0.05) << name;
        EXPECT_LT(worst, 0.5) << name;
        // Smoothing moved the boundary (it slides), so this is not the contoured surface unchanged.
        double moved = 0;
        for (const Quad& q : s.mesh.boundary)
            for (Index v : q) moved = std::max(moved, (s.mesh.points[v] - s.layered.points[v]).length());
        EXPECT_GT(moved, 0.01 * s.voxel) << name;
        expectValidHexMesh(s.mesh);
    }
}

TEST(Smooth, SharpFeaturesOfTheBoxStay)
{
    const Smoothed& s = smoothed("box");
    const DataArray* rank = findArray(s.mesh.pointData, "feature_rank");
    ASSERT_TRUE(rank);
    size_t corners = 0;
    for (size_t v = 0; v < s.contoured.points.size(); ++v)
        if (rank->values[v] == 3) {
            ++corners;
            EXPECT_EQ(s.mesh.points[v], s.layered.points[v]) << "a corner moved";
        }
    EXPECT_EQ(corners, 8u);
    // Every boundary vertex still on the box surface, edge vertices on two faces.
    const Vec3 half(0.8, 0.6, 0.4);
    for (size_t v = 0; v < s.contoured.points.size(); ++v) {
        if (rank->values[v] < 1) continue;
        const Vec3& p = s.mesh.points[v];
        EXPECT_LT(std::abs(s.sample.distance(p)), 0.05 * s.voxel) << p;
        int onFaces = 0;
        for (int a = 0; a < 3; ++a) onFaces += std::abs(std::abs(p[a]) - half[a]) < 0.05 * s.voxel;
        if (rank->values[v] == 2) EXPECT_GE(onFaces, 2) << "edge vertex left its edge: " << p;
    }
    expectValidHexMesh(s.mesh);
    EXPECT_EQ(s.report.invertedAfter, 0u);
    EXPECT_GE(s.report.minScaledJacobianAfter, 0.3);
}

TEST(Smooth, SameResultWithOneAndTwoThreads)
{
    const Sample s = test::smoothSample("torus", 0.15);
    const HexMesh layered = insertBufferLayer(contourHexes(s.volume, ContourOptions{}));
    const SurfaceProjector project = isosurfaceProjector(s.volume, ContourOptions{});
    SmoothOptions o;
    o.iterations = 10;
    o.worstPasses = 3;
    HexMesh one = layered, two = layered;
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
        smoothHexMesh(one, project, o);
    }
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
        smoothHexMesh(two, project, o);
    }
    ASSERT_EQ(one.points.size(), two.points.size());
    size_t differ = 0;
    for (size_t v = 0; v < one.points.size(); ++v) differ += !(one.points[v] == two.points[v]);
    EXPECT_EQ(differ, 0u);
    size_t movedAtAll = 0;
    for (size_t v = 0; v < one.points.size(); ++v) movedAtAll += !(one.points[v] == layered.points[v]);
    EXPECT_GT(movedAtAll, one.points.size() / 10);
}

// The quality figures at voxel 0.1, asserted at the level reached (the report gives the 0.05
// figures; the targets are min scaled Jacobian 0.6, 99% above 0.5, condition <= 3, box 0.3).
TEST(Smooth, SampleFigures)
{
    for (const char* name : {"sphere", "torus"}) {
        const Smoothed& s = smoothed(name);
        EXPECT_EQ(s.after.inverted, 0u) << name;
        EXPECT_GE(s.after.metrics[int(Metric::ScaledJacobian)].worst, 0.6) << name;
        EXPECT_GE(s.after.above05, 0.99) << name;
        EXPECT_LE(s.after.metrics[int(Metric::Condition)].worst, 3.0) << name;
        EXPECT_GT(s.after.metrics[int(Metric::ScaledJacobian)].average,
                  s.before.metrics[int(Metric::ScaledJacobian)].average) << name;
    }
}

TEST(SmoothQuads, SurfaceQualityAndPlacement)
{
    for (const char* name : {"sphere", "torus"}) {
        const Sample s = test::smoothSample(name, 0.1);
        QuadMesh mesh = contourQuads(s.volume, ContourOptions{});
        const QuadMesh original = mesh;
        SmoothReport r;
        smoothQuadMesh(mesh, isosurfaceProjector(s.volume, ContourOptions{}), SmoothOptions{}, &r);
        const QualityReport q = measureQuality(mesh, Convention::Verdict);
        EXPECT_EQ(q.inverted, 0u) << name;
        EXPECT_GE(r.minScaledJacobianAfter, r.minScaledJacobianBefore) << name;
        EXPECT_GE(q.metrics[int(Metric::ScaledJacobian)].worst, 0.6) << name;
        EXPECT_EQ(mesh.quads, original.quads);
        const test::SurfaceCheck c = test::checkSurface(mesh.quads);
        EXPECT_TRUE(c.manifold) << c.problem;
        EXPECT_GT(test::enclosedVolume(mesh.points, mesh.quads), 0.0);
        const auto [mean, worst] = test::surfaceDistance(s, mesh.points, mesh.quads, 0.1);
        EXPECT_LT(mean, 0.05) << name;
        EXPECT_LT(worst, 0.5) << name;
    }
}

namespace {

/// @a contoured smoothed with @a choice.
std::pair<HexMesh, LayeredSmoothReport> smoothedWith(const Sample& sample, const HexMesh& contoured,
                                                     BufferChoice choice, const SmoothOptions& options = {})
{
    std::pair<HexMesh, LayeredSmoothReport> run{contoured, {}};
    smoothHexMeshWithLayer(run.first, isosurfaceProjector(sample.volume, ContourOptions{}), choice, options,
                           &run.second);
    return run;
}

double worstScaledJacobian(const HexMesh& mesh)
{
    return measureQuality(mesh, Convention::Verdict).metrics[int(Metric::ScaledJacobian)].worst;
}

} // namespace

// buffer=auto keeps the layer where the layered mesh meets the target (the sphere), and
// otherwise the better of the two meshes, here the box without it (its grid needs no layer;
// with one, its corners' hexes stay under 0.6): in both cases the very points of the explicit
// choice, valid and conforming.
TEST(BufferChoice, AutoKeepsTheBetterMesh)
{
    for (const std::string name : {"sphere", "box"}) {
        SCOPED_TRACE(name);
        const Sample sample = test::smoothSample(name, 0.1);
        const HexMesh contoured = contourHexes(sample.volume, ContourOptions{});
        const auto on = smoothedWith(sample, contoured, BufferChoice::On);
        const auto off = smoothedWith(sample, contoured, BufferChoice::Off);
        const auto automatic = smoothedWith(sample, contoured, BufferChoice::Auto);
        const SmoothReport& a = on.second.smooth;
        const SmoothReport& b = off.second.smooth;
        std::printf("%s: with the layer %zu hexes, worst scaled Jacobian %.4f; without %zu, %.4f; auto kept %s\n",
                    name.c_str(), on.first.hexes.size(), a.minScaledJacobianAfter, off.first.hexes.size(),
                    b.minScaledJacobianAfter, automatic.second.layered ? "the layer" : "no layer");
        const bool valid = a.invertedAfter == 0 && a.foldedAfter == 0;
        const bool layerMeets = valid && a.minScaledJacobianAfter >= 0.6;
        // Just under the target, only an input that starts as well as the layered mesh ended
        // is smoothed without the layer too.
        const bool near = valid && a.minScaledJacobianAfter >= 0.55;
        EXPECT_EQ(automatic.second.comparedBoth,
                  !layerMeets && (!near || worstScaledJacobian(contoured) >= a.minScaledJacobianAfter));
        const bool keepLayer = layerMeets || b.minScaledJacobianAfter <= a.minScaledJacobianAfter;
        EXPECT_EQ(automatic.second.layered, keepLayer);
        const HexMesh& expected = keepLayer ? on.first : off.first;
        ASSERT_EQ(automatic.first.points.size(), expected.points.size());
        EXPECT_TRUE(automatic.first.points == expected.points);
        EXPECT_EQ(automatic.first.hexes.size(), expected.hexes.size());
        expectValidHexMesh(automatic.first);
        EXPECT_GE(automatic.second.smooth.minScaledJacobianAfter,
                  std::max(a.minScaledJacobianAfter, b.minScaledJacobianAfter));
    }
    // The box is the case where the choice matters.
    const Sample box = test::smoothSample("box", 0.1);
    EXPECT_FALSE(smoothedWith(box, contourHexes(box.volume, ContourOptions{}), BufferChoice::Auto).second.layered);
}

// A smooth shape's layered mesh just under the target keeps its layer without a second
// smoothing: the mesh without the layer starts with hexes of two faces on the curved boundary
// (0.001 here), and the note says so. The sphere, aimed at a target 0.02 above what it reaches.
TEST(BufferChoice, AutoNearTheTargetKeepsTheLayerAtOnce)
{
    const Sample sample = test::smoothSample("sphere", 0.1);
    const HexMesh contoured = contourHexes(sample.volume, ContourOptions{});
    SmoothOptions options;
    options.targetScaledJacobian = smoothedWith(sample, contoured, BufferChoice::On).second.smooth.minScaledJacobianAfter + 0.02;
    const auto on = smoothedWith(sample, contoured, BufferChoice::On, options);
    const auto automatic = smoothedWith(sample, contoured, BufferChoice::Auto, options);
    const SmoothReport& a = on.second.smooth;
    std::printf("target %.4f: with the layer %.4f, the input %.4f; %s\n", options.targetScaledJacobian,
                a.minScaledJacobianAfter, worstScaledJacobian(contoured), automatic.second.decision.c_str());
    ASSERT_LT(a.minScaledJacobianAfter, options.targetScaledJacobian);
    ASSERT_GE(a.minScaledJacobianAfter, options.targetScaledJacobian - 0.05);
    EXPECT_LT(worstScaledJacobian(contoured), 0.1);
    EXPECT_FALSE(automatic.second.comparedBoth);
    EXPECT_TRUE(automatic.second.layered);
    EXPECT_NE(automatic.second.decision.find("not smoothed without the layer"), std::string::npos);
    EXPECT_TRUE(automatic.first.points == on.first.points);
}
