// Dual contouring on the analytic samples: closed, oriented 2-manifold surfaces with the right
// Euler characteristic, conforming hex meshes with no inverted element, volumes against the
// analytic values, boundary vertices on the isosurface, and thread-count independence.
#include "support/MeshChecks.h"
#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/core/ElementGeometry.h"
#include "vdbmesh/inputs/Samples.h"

#include <openvdb/tools/SignedFloodFill.h>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <numeric>

using namespace vdbmesh;

namespace {

Sample sample(const std::string& name, double voxel)
{
    SampleParams p;
    p.voxel = voxel;
    return makeSample(name, p);
}

/// Mean and max |distance| of the mesh's boundary vertices to the exact surface, in voxels.
std::pair<double, double> boundaryDistance(const Sample& s, const std::vector<Vec3>& points,
                                           const std::vector<Quad>& quads, double voxel)
{
    return test::surfaceDistance(points, quads, s.distance, voxel);
}

void expectClosedManifold(const std::vector<Quad>& quads, long euler, size_t components = 1)
{
    const test::SurfaceCheck c = test::checkSurface(quads);
    EXPECT_TRUE(c.closed) << c.problem;
    EXPECT_TRUE(c.oriented) << c.problem;
    EXPECT_TRUE(c.manifold) << c.problem;
    ASSERT_EQ(c.components, components);
    for (long e : c.euler) EXPECT_EQ(e, euler);
}

void expectValidHexMesh(const HexMesh& mesh)
{
    const test::HexCheck h = test::checkHexes(mesh);
    EXPECT_TRUE(h.conforming) << h.problem;
    EXPECT_TRUE(h.boundaryMatches) << h.problem;
    EXPECT_EQ(h.inverted, 0u);
    EXPECT_EQ(mesh.boundary.size(), mesh.boundaryTags.size());
}

} // namespace

TEST(DualContour, SphereQuadsClosedGenusZeroOnSurface)
{
    const double voxel = 0.1;
    const Sample s = sample("sphere", voxel);
    ContourReport report;
    const QuadMesh mesh = contourQuads(s.volume, ContourOptions{}, &report);
    ASSERT_GT(mesh.quads.size(), 100u);
    expectClosedManifold(mesh.quads, 2);
    EXPECT_GT(test::enclosedVolume(mesh.points, mesh.quads), 0.0) << "quads must face outward";
    const auto [mean, worst] = boundaryDistance(s, mesh.points, mesh.quads, voxel);
    EXPECT_LT(mean, 0.05);
    EXPECT_LT(worst, 0.5);
}

TEST(DualContour, TorusAndBubbleTopology)
{
    const QuadMesh torus = contourQuads(sample("torus", 0.05).volume, ContourOptions{});
    expectClosedManifold(torus.quads, 0);
    const QuadMesh bubble = contourQuads(sample("bubble", 0.1).volume, ContourOptions{});
    expectClosedManifold(bubble.quads, 2);
}

TEST(DualContour, SphereHexVolumeWithinOnePercent)
{
    const double voxel = 0.05;
    const Sample s = sample("sphere", voxel);
    ContourReport report;
    const HexMesh mesh = contourHexes(s.volume, ContourOptions{}, &report);
    expectValidHexMesh(mesh);
    expectClosedManifold(mesh.boundary, 2);
    const double v = test::hexVolume(mesh);
    EXPECT_NEAR(v / s.exactVolume, 1.0, 0.01);
    EXPECT_NEAR(test::enclosedVolume(mesh.points, mesh.boundary), v, 1e-9 * v);
    const auto [mean, worst] = boundaryDistance(s, mesh.points, mesh.boundary, voxel);
    EXPECT_LT(mean, 0.05);
}

TEST(DualContour, TorusHexVolumeWithinOnePercent)
{
    const double voxel = 0.025;
    const Sample s = sample("torus", voxel);
    const HexMesh mesh = contourHexes(s.volume, ContourOptions{});
    expectValidHexMesh(mesh);
    expectClosedManifold(mesh.boundary, 0);
    EXPECT_NEAR(test::hexVolume(mesh) / s.exactVolume, 1.0, 0.01);
}

TEST(DualContour, CoarseLevelsStayValid)
{
    const Sample s = sample("sphere", 0.05);
    for (int level = 1; level <= 2; ++level) {
        ContourOptions o;
        o.level = level;
        const HexMesh mesh = contourHexes(s.volume, o);
        expectValidHexMesh(mesh);
        expectClosedManifold(mesh.boundary, 2);
        EXPECT_NEAR(test::hexVolume(mesh) / s.exactVolume, 1.0, 0.03 * level);
    }
}

TEST(DualContour, BoxKeepsSharpCornersAndEdges)
{
    const double voxel = 0.05;
    const Sample s = sample("box", voxel);
    const HexMesh mesh = contourHexes(s.volume, ContourOptions{});
    expectValidHexMesh(mesh);
    expectClosedManifold(mesh.boundary, 2);
    // The half extents are not multiples of the voxel: only QEF vertices reach the corners.
    SampleParams p;
    for (int corner = 0; corner < 8; ++corner) {
        const Vec3 c((corner & 1 ? 1 : -1) * p.half.x(), (corner & 2 ? 1 : -1) * p.half.y(),
                     (corner & 4 ? 1 : -1) * p.half.z());
        double nearest = 1e9;
        for (const Vec3& x : mesh.points) nearest = std::min(nearest, (x - c).length());
        EXPECT_LT(nearest / voxel, 0.05) << "corner " << corner;
    }
    EXPECT_NEAR(test::hexVolume(mesh) / s.exactVolume, 1.0, 0.002);
}

TEST(DualContour, ExteriorMeshHasTwoTaggedBoundaries)
{
    const double voxel = 0.1;
    const Sample s = sample("sphere", voxel);
    ContourOptions o;
    o.region = Region::Exterior;
    o.sphereRadius = 2.0;
    const HexMesh mesh = contourHexes(s.volume, o);
    expectValidHexMesh(mesh);
    expectClosedManifold(mesh.boundary, 2, 2);
    ASSERT_EQ(mesh.surfaces.size(), 2u);
    std::vector<Quad> inner, outer;
    for (size_t q = 0; q < mesh.boundary.size(); ++q)
        (mesh.boundaryTags[q] == 0 ? inner : outer).push_back(mesh.boundary[q]);
    expectClosedManifold(inner, 2);
    expectClosedManifold(outer, 2);
    const double exact = 4.0 / 3.0 * M_PI * (8.0 - 1.0);
    EXPECT_NEAR(test::hexVolume(mesh) / exact, 1.0, 0.02);
    double sum = 0, worst = 0;
    for (const Quad& q : outer)
        for (Index v : q) {
            const double d = std::abs(mesh.points[v].length() - 2.0) / voxel;
            sum += d / 4.0;
            worst = std::max(worst, d);
        }
    EXPECT_LT(sum / double(outer.size()), 0.05);
    EXPECT_LT(worst, 0.5);
}

TEST(DualContour, IntervalMeshIsAShell)
{
    const double voxel = 0.05;
    const Sample s = sample("sphere", voxel);
    ContourOptions o;
    o.region = Region::Interval;
    o.iso = -0.1; // both inside the narrow band (3 voxels = 0.15)
    o.iso2 = 0.1;
    const HexMesh mesh = contourHexes(s.volume, o);
    expectValidHexMesh(mesh);
    expectClosedManifold(mesh.boundary, 2, 2);
    const double exact = 4.0 / 3.0 * M_PI * (std::pow(1.1, 3) - std::pow(0.9, 3));
    EXPECT_NEAR(test::hexVolume(mesh) / exact, 1.0, 0.02);
}

TEST(DualContour, SameOutputWithOneAndTwoThreads)
{
    const Sample s = sample("torus", 0.05);
    auto run = [&](int threads) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
        return contourHexes(s.volume, ContourOptions{});
    };
    const HexMesh a = run(1), b = run(2);
    ASSERT_EQ(a.points.size(), b.points.size());
    ASSERT_EQ(a.hexes, b.hexes);
    ASSERT_EQ(a.boundary, b.boundary);
    for (size_t i = 0; i < a.points.size(); ++i) ASSERT_EQ(a.points[i], b.points[i]);
}

TEST(DualContour, NoCrossingIsAnInputError)
{
    const Sample s = sample("sphere", 0.1);
    ContourOptions o;
    o.iso = 5.0; // beyond the band: everything inside
    EXPECT_THROW(contourQuads(s.volume, o), std::exception);
}

namespace {
/// A grid whose material voxels (value -1, background +1) are exactly @a inside.
Volume voxelVolume(const std::vector<openvdb::Coord>& inside)
{
    auto grid = openvdb::FloatGrid::create(1.0f);
    auto acc = grid->getAccessor();
    for (const auto& c : inside) acc.setValue(c, -1.0f);
    return Volume{grid, 0.0, Inside::Below, "voxels"};
}
} // namespace

TEST(DualContour, EdgeAndCornerContactsAreRepaired)
{
    using openvdb::Coord;
    const std::vector<std::vector<Coord>> cases = {
        {Coord(0, 0, 0), Coord(1, 1, 0)},                 // touching along an edge
        {Coord(0, 0, 0), Coord(1, 1, 1)},                 // touching at a corner
        {Coord(0, 0, 0), Coord(1, 0, 0), Coord(1, 1, 0), Coord(0, 1, 0), Coord(0, 0, 1),
         Coord(1, 1, 1)},                                 // complement touching at a corner
        {Coord(0, 0, 0), Coord(2, 0, 0), Coord(1, 1, 0), Coord(0, 2, 0), Coord(2, 2, 0)}, // checkerboard
    };
    for (const auto& material : cases) {
        const Volume v = voxelVolume(material);
        ContourReport report;
        const HexMesh mesh = contourHexes(v, ContourOptions{}, &report);
        EXPECT_GT(report.addedPoints, 0u);
        EXPECT_FALSE(report.notes.empty());
        expectValidHexMesh(mesh);
        const test::SurfaceCheck c = test::checkSurface(mesh.boundary);
        EXPECT_TRUE(c.manifold) << c.problem;
        const QuadMesh quads = contourQuads(v, ContourOptions{});
        EXPECT_TRUE(test::checkSurface(quads.quads).manifold);
    }
}

TEST(DualContour, AnisotropicSpacingIsMeshedInWorldSpace)
{
    // A unit sphere sampled with voxels 0.04 x 0.08 x 0.06: exact distances, world-space transform.
    const Vec3 spacing(0.04, 0.08, 0.06);
    auto grid = openvdb::FloatGrid::create(float(3 * spacing.y()));
    openvdb::math::Mat4d m = openvdb::math::Mat4d::identity();
    m.preScale(spacing);
    grid->setTransform(openvdb::math::Transform::createLinearTransform(m));
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    auto acc = grid->getAccessor();
    const double band = 3 * spacing.y();
    for (int k = -20; k <= 20; ++k)
        for (int j = -15; j <= 15; ++j)
            for (int i = -30; i <= 30; ++i) {
                const Vec3 w = grid->indexToWorld(openvdb::Coord(i, j, k));
                const double d = w.length() - 1.0;
                if (std::abs(d) < band) acc.setValue(openvdb::Coord(i, j, k), float(d));
            }
    openvdb::tools::signedFloodFill(grid->tree());
    const Volume v{grid, 0.0, Inside::Below, "anisotropic sphere"};
    const HexMesh mesh = contourHexes(v, ContourOptions{});
    expectValidHexMesh(mesh);
    expectClosedManifold(mesh.boundary, 2);
    EXPECT_NEAR(test::hexVolume(mesh) / (4.0 / 3.0 * M_PI), 1.0, 0.01);
    double sum = 0;
    size_t n = 0;
    std::vector<char> seen(mesh.points.size(), 0);
    for (const Quad& q : mesh.boundary)
        for (Index i : q)
            if (!seen[i]) {
                seen[i] = 1;
                sum += std::abs(mesh.points[i].length() - 1.0);
                ++n;
            }
    // In voxels of the grid's mean size (the cube root of the voxel volume).
    const double voxel = std::cbrt(spacing.x() * spacing.y() * spacing.z());
    EXPECT_LT(sum / double(n) / voxel, 0.05) << "mean world distance to the sphere";
}

TEST(DualContour, LevelSetFacesOnGridPlanesGiveNoFlatHexes)
{
    // A cube of a level set whose faces run through grid points, where the distances carry
    // float noise of either sign (as meshToLevelSet's do on a CAD face on a grid plane): the
    // points on the faces must fall on one side together. Taken at random, they left hexes a
    // noise-width thick (the CAD part of TestRealMeshes had 96 pairs of vertices 1.8e-7 apart),
    // or, here, cells pulled apart into bulges (3.8% too much volume).
    const double voxel = 0.1;
    auto grid = openvdb::FloatGrid::create(float(3 * voxel));
    grid->setTransform(openvdb::math::Transform::createLinearTransform(voxel));
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    auto acc = grid->getAccessor();
    for (int k = -14; k <= 14; ++k)
        for (int j = -14; j <= 14; ++j)
            for (int i = -14; i <= 14; ++i) {
                double d = voxel * (std::max({std::abs(i), std::abs(j), std::abs(k)}) - 10);
                if (d == 0.0) d = unsigned((i * 73856093) ^ (j * 19349663) ^ (k * 83492791)) % 5 == 0 ? 1e-8 : -1e-8;
                if (std::abs(d) < 3 * voxel) acc.setValue(openvdb::Coord(i, j, k), float(d));
            }
    openvdb::tools::signedFloodFill(grid->tree());
    const Volume v{grid, 0.0, Inside::Below, "noisy cube"};
    ContourOptions o;
    o.level = 0;
    const HexMesh mesh = contourHexes(v, o);
    expectValidHexMesh(mesh);
    expectClosedManifold(mesh.boundary, 2);
    double shortest = 1e300;
    for (const Hex& h : mesh.hexes)
        for (const auto& e : kHexEdges) shortest = std::min(shortest, (mesh.points[h[e[0]]] - mesh.points[h[e[1]]]).length());
    EXPECT_GT(shortest, 1e-3 * voxel);
    EXPECT_NEAR(test::hexVolume(mesh) / std::pow(20 * voxel, 3), 1.0, 0.01);
    const QuadMesh quads = contourQuads(v, o);
    double shortestQuadEdge = 1e300;
    for (const Quad& q : quads.quads)
        for (int c = 0; c < 4; ++c)
            shortestQuadEdge = std::min(shortestQuadEdge, (quads.points[q[c]] - quads.points[q[(c + 1) % 4]]).length());
    EXPECT_GT(shortestQuadEdge, 1e-3 * voxel);
}
