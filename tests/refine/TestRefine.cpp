// Template refinement of whole meshes: structured blocks with random flags and a
// dual-contoured sphere. The refined meshes must be conforming (no hanging node: every face of
// a hex is another hex's face or a boundary quad), bounded by a closed oriented 2-manifold,
// free of inverted hexes, of unchanged volume when only the inside is refined, with a boundary
// equal to the refined quad surface, the same with 1 and 2 threads, and refinable again.
#include "support/MeshChecks.h"
#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/core/ElementGeometry.h"
#include "vdbmesh/inputs/Samples.h"
#include "vdbmesh/refine/Refine.h"
#include "vdbmesh/refine/Templates.h"

#include "vdbmesh/smooth/Smooth.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <set>

using namespace vdbmesh;

namespace {

/// The unit block with a cell array and a point array, to follow through refinement.
HexMesh block(int n)
{
    HexMesh m = test::unitBlock(n);
    DataArray material{"material", 1, {}};
    for (size_t h = 0; h < m.hexes.size(); ++h) material.values.push_back(double(h % 3));
    m.cellData.push_back(material);
    DataArray height{"height", 1, {}};
    for (const Vec3& p : m.points) height.values.push_back(p.z());
    m.pointData.push_back(height);
    return m;
}

std::vector<char> randomFlags(size_t n, unsigned seed, double density)
{
    std::mt19937 rng(seed);
    std::bernoulli_distribution pick(density);
    std::vector<char> flags(n);
    for (auto& f : flags) f = pick(rng) ? 1 : 0;
    return flags;
}

/// Refining the thin boundary hexes dual contouring leaves can fold a few sub-hexes (a
/// trilinear map with positive corners may still fold inside); the pipeline untangles after
/// refining, so the sphere tests check the mesh the pipeline hands on.
HexMesh untangled(const HexMesh& mesh)
{
    HexMesh out = mesh;
    SmoothOptions o;
    o.optimize = false;
    o.moveBoundary = false;
    smoothHexMesh(out, SurfaceProjector(), o);
    return out;
}

void expectValid(const HexMesh& mesh, long euler = 2)
{
    const test::HexCheck h = test::checkHexes(mesh);
    EXPECT_TRUE(h.conforming) << h.problem;
    EXPECT_TRUE(h.boundaryMatches) << h.problem;
    EXPECT_EQ(h.inverted, 0u);
    ASSERT_EQ(mesh.boundary.size(), mesh.boundaryTags.size());
    const test::SurfaceCheck s = test::checkSurface(mesh.boundary);
    EXPECT_TRUE(s.closed) << s.problem;
    EXPECT_TRUE(s.oriented) << s.problem;
    EXPECT_TRUE(s.manifold) << s.problem;
    ASSERT_EQ(s.components, 1u);
    EXPECT_EQ(s.euler[0], euler);
    // Every point array has one entry per point, every cell array one per hex.
    for (const DataArray& a : mesh.pointData) EXPECT_EQ(a.size(), mesh.points.size()) << a.name;
    for (const DataArray& a : mesh.cellData) EXPECT_EQ(a.size(), mesh.hexes.size()) << a.name;
}

void expectAdmissible(const HexMesh& mesh, const std::vector<char>& flags)
{
    const auto& table = hexConversionTable();
    for (const Hex& h : mesh.hexes) {
        unsigned p = 0;
        for (int c = 0; c < 8; ++c)
            if (flags[h[c]]) p |= 1u << c;
        EXPECT_EQ(table[p], p) << "a hex keeps an inadmissible pattern after conversion";
    }
}

/// The quads as a multiset of cycles of rounded positions (rotation-normalized).
std::multiset<std::vector<std::array<long long, 3>>> geometricQuads(const std::vector<Vec3>& points,
                                                                    const std::vector<Quad>& quads)
{
    std::multiset<std::vector<std::array<long long, 3>>> result;
    for (const Quad& q : quads) {
        std::vector<std::array<long long, 3>> cycle;
        for (Index v : q) {
            const Vec3& p = points[v];
            cycle.push_back({std::llround(p.x() * 1e7), std::llround(p.y() * 1e7), std::llround(p.z() * 1e7)});
        }
        std::rotate(cycle.begin(), std::min_element(cycle.begin(), cycle.end()), cycle.end());
        result.insert(cycle);
    }
    return result;
}

/// Refining the boundary quads with the converted flags gives the refined hex mesh's boundary.
void expectBoundaryIsRefinedSurface(const HexMesh& in, const std::vector<char>& converted,
                                    const HexMesh& out, const SurfaceProjector& project)
{
    const QuadMesh surface = boundarySurface(in);
    const QuadMesh refined = refineQuads(surface, converted, project);
    EXPECT_EQ(refined.quads.size(), out.boundary.size());
    EXPECT_TRUE(geometricQuads(refined.points, refined.quads) == geometricQuads(out.points, out.boundary))
        << "the refined quad surface differs from the refined hex mesh's boundary";
    const test::SurfaceCheck s = test::checkSurface(refined.quads);
    EXPECT_TRUE(s.manifold) << s.problem;
}

bool identical(const HexMesh& a, const HexMesh& b)
{
    if (a.points.size() != b.points.size() || a.hexes != b.hexes || a.boundary != b.boundary ||
        a.boundaryTags != b.boundaryTags || a.pointData.size() != b.pointData.size())
        return false;
    for (size_t i = 0; i < a.points.size(); ++i)
        if (a.points[i] != b.points[i]) return false;
    for (size_t i = 0; i < a.pointData.size(); ++i)
        if (a.pointData[i].name != b.pointData[i].name || a.pointData[i].values != b.pointData[i].values)
            return false;
    return true;
}

Vec3 centroid(const HexMesh& m, const Hex& h)
{
    Vec3 c(0.0);
    for (Index v : h) c += m.points[v];
    return c / 8.0;
}

double volumeOf(const HexMesh& m, const Hex& h)
{
    HexMesh one;
    one.points = m.points;
    one.hexes = {h};
    return test::hexVolume(one);
}

} // namespace

TEST(RefineHexes, NoFlagsIsTheIdentity)
{
    const HexMesh in = block(3);
    std::vector<char> flags(in.points.size(), 0);
    RefineReport r;
    const HexMesh out = refineHexes(in, flags, {}, &r);
    EXPECT_EQ(out.hexes, in.hexes);
    EXPECT_EQ(out.boundary, in.boundary);
    EXPECT_EQ(out.points.size(), in.points.size());
    EXPECT_EQ(r.newVertices, 0u);
    EXPECT_EQ(r.passes, 1);
}

TEST(RefineHexes, SingleHexTemplatesThroughTheMeshPath)
{
    // One unit cube refined with each canonical pattern gives the template's counts.
    const std::map<unsigned, std::pair<size_t, size_t>> cases{
        {0x01, {4, 7}}, {0x03, {11, 20}}, {0x0F, {22, 40}}, {0xFF, {27, 56}}};
    for (const auto& [pattern, counts] : cases) {
        const HexMesh in = block(1);
        std::vector<char> flags(8, 0);
        for (int c = 0; c < 8; ++c) flags[in.hexes[0][c]] = (pattern >> c) & 1;
        RefineReport r;
        const HexMesh out = refineHexes(in, flags, {}, &r);
        EXPECT_EQ(out.hexes.size(), counts.first);
        EXPECT_EQ(r.newVertices, counts.second);
        expectValid(out);
        EXPECT_NEAR(test::hexVolume(out), 1.0, 1e-12);
    }
}

TEST(RefineHexes, RandomFlagsOnABlock)
{
    const int n = 4;
    const HexMesh in = block(n);
    for (unsigned seed : {1u, 2u, 3u, 4u}) {
        std::vector<char> flags = randomFlags(in.points.size(), seed, seed == 4 ? 0.03 : 0.12);
        RefineReport r;
        const HexMesh out = refineHexes(in, flags, {}, &r);
        SCOPED_TRACE("seed " + std::to_string(seed));
        expectValid(out);
        expectAdmissible(in, flags);
        EXPECT_NEAR(test::hexVolume(out), double(n * n * n), 1e-9);
        EXPECT_GE(r.flaggedAfterConversion, r.flaggedIn);
        EXPECT_EQ(r.elementsOut, out.hexes.size());
        EXPECT_EQ(r.newVertices, out.points.size() - in.points.size());
        EXPECT_GT(r.elementsOut, r.elementsIn);
        expectBoundaryIsRefinedSurface(in, flags, out, {});
        // Interpolated point data: "height" is z, trilinear interpolation reproduces it.
        const DataArray* height = findArray(out.pointData, "height");
        ASSERT_NE(height, nullptr);
        for (size_t v = 0; v < out.points.size(); ++v) EXPECT_NEAR(height->values[v], out.points[v].z(), 1e-12);
        const DataArray* surface = findArray(out.pointData, "surface");
        ASSERT_NE(surface, nullptr);
        std::vector<char> onBoundary(out.points.size(), 0);
        for (const Quad& q : out.boundary)
            for (Index v : q) onBoundary[v] = 1;
        for (size_t v = 0; v < out.points.size(); ++v)
            EXPECT_EQ(surface->values[v], onBoundary[v] ? 0.0 : -1.0) << "vertex " << v;
        ASSERT_NE(findArray(out.cellData, "material"), nullptr);
    }
}

TEST(RefineHexes, SameResultWithOneAndTwoThreads)
{
    const HexMesh in = block(5);
    const std::vector<char> given = randomFlags(in.points.size(), 7, 0.1);
    HexMesh one, two;
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
        std::vector<char> f = given;
        one = refineHexes(in, f, {});
    }
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
        std::vector<char> f = given;
        two = refineHexes(in, f, {});
    }
    EXPECT_TRUE(identical(one, two));
}

/// The key Refine.h numbers a new vertex of a refined unit block by (kind: edge 0, face 1,
/// inside 2; then the ends / corners / element; then its place there), worked out from its
/// position: the block's vertices are the lattice points, new ones lie on the template unit's
/// fractions (kTemplateScale per cell), keyed in base kTemplateScale + 1.
std::array<long long, 5> latticeKey(const Vec3& p, int n)
{
    const int m = n + 1;
    auto id = [m](const std::array<int, 3>& c) { return (long long)(c[2] * m + c[1]) * m + c[0]; };
    constexpr int S = kTemplateScale, base = kTemplateScale + 1;
    std::array<int, 3> lo{}, units{};
    std::vector<int> free; // axes along which p is not on a lattice plane
    for (int k = 0; k < 3; ++k) {
        const long long s = std::llround(p[k] * S);
        lo[k] = int(s / S);
        units[k] = int(s % S);
        if (units[k] != 0) free.push_back(k);
    }
    if (free.size() == 1) { // on an edge: ends a < b, place from a
        std::array<int, 3> hi = lo;
        ++hi[free[0]];
        return {0, id(lo), id(hi), 0, units[free[0]]};
    }
    if (free.size() == 2) { // on a face: a the smallest corner, b < c its neighbours
        const int u = free[0], v = free[1]; // id(lo) is the smallest corner; +u steps 1 or m, +v more
        std::array<int, 3> cu = lo, cv = lo;
        ++cu[u];
        ++cv[v];
        return {1, id(lo), id(cu), id(cv), base * units[u] + units[v]};
    }
    const long long hex = ((long long)lo[2] * n + lo[1]) * n + lo[0];
    return {2, hex, 0, 0, (base * units[0] + units[1]) * base + units[2]};
}

TEST(RefineHexes, NewVerticesAreNumberedInKeyOrder)
{
    // A block large enough for many sort buckets and numbering chunks: the new vertices must
    // come in the order of their keys (Refine.h), each key once, at 1, 2 and 4 threads.
    const int n = 20;
    const HexMesh in = test::unitBlock(n);
    const std::vector<char> given = randomFlags(in.points.size(), 5, 0.15);
    HexMesh out[3];
    const int threads[3] = {1, 2, 4};
    for (int t = 0; t < 3; ++t) {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, size_t(threads[t]));
        std::vector<char> f = given;
        out[t] = refineHexes(in, f, {});
    }
    ASSERT_GT(out[0].points.size() - in.points.size(), size_t(1) << 17);
    for (size_t v = in.points.size() + 1; v < out[0].points.size(); ++v)
        ASSERT_LT(latticeKey(out[0].points[v - 1], n), latticeKey(out[0].points[v], n)) << "vertex " << v;
    EXPECT_TRUE(identical(out[0], out[1]));
    EXPECT_TRUE(identical(out[0], out[2]));
    expectValid(out[0]);
    EXPECT_NEAR(test::hexVolume(out[0]), double(n * n * n), 1e-6);
}

TEST(RefineQuads, SameResultWithOneAndTwoThreadsOnALargeSurface)
{
    const HexMesh in = block(40);
    const QuadMesh surface = boundarySurface(in);
    const std::vector<char> flags = randomFlags(surface.points.size(), 3, 0.3);
    QuadMesh one, two;
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
        one = refineQuads(surface, flags, {});
    }
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
        two = refineQuads(surface, flags, {});
    }
    ASSERT_GT(one.points.size() - surface.points.size(), size_t(1) << 14); // several chunks
    EXPECT_EQ(one.quads, two.quads);
    EXPECT_EQ(one.tags, two.tags);
    EXPECT_TRUE(one.points == two.points);
    ASSERT_EQ(one.pointData.size(), two.pointData.size());
    for (size_t i = 0; i < one.pointData.size(); ++i) EXPECT_EQ(one.pointData[i].values, two.pointData[i].values);
    const test::SurfaceCheck s = test::checkSurface(one.quads);
    EXPECT_TRUE(s.manifold) << s.problem;
    EXPECT_NEAR(test::enclosedVolume(one.points, one.quads), 40.0 * 40.0 * 40.0, 1e-6);
}

TEST(RefineHexes, SecondLevelOnTheOutput)
{
    const HexMesh in = block(3);
    std::vector<char> flags = flagsInSphere(in, Vec3(1.5, 1.5, 1.5), 0.9);
    const HexMesh level1 = refineHexes(in, flags, {});
    expectValid(level1);
    std::vector<char> flags2 = flagsInSphere(level1, Vec3(1.5, 1.5, 1.5), 0.5);
    RefineReport r;
    const HexMesh level2 = refineHexes(level1, flags2, {}, &r);
    expectValid(level2);
    expectAdmissible(level1, flags2);
    EXPECT_GT(r.elementsOut, r.elementsIn);
    EXPECT_NEAR(test::hexVolume(level2), 27.0, 1e-9);
}

TEST(RefineHexes, ElementsShrinkInsideTheRegionOnly)
{
    const HexMesh in = block(6);
    std::vector<char> flags = flagsInBox(in, Vec3(1.5), Vec3(4.5)); // vertices 2..4 per axis
    RefineReport r;
    const HexMesh out = refineHexes(in, flags, {}, &r);
    expectValid(out);
    EXPECT_EQ(r.flaggedAfterConversion, r.flaggedIn); // the box pattern needs no conversion
    auto inside = [](const Vec3& c, double lo, double hi) {
        return c.x() > lo && c.x() < hi && c.y() > lo && c.y() < hi && c.z() > lo && c.z() < hi;
    };
    for (const Hex& h : out.hexes) {
        const Vec3 c = centroid(out, h);
        const double v = volumeOf(out, h);
        if (inside(c, 2, 4))
            EXPECT_NEAR(v, 1.0 / 27.0, 1e-12); // fully refined
        else if (!inside(c, 1, 5))
            EXPECT_NEAR(v, 1.0, 1e-12);        // untouched
        else
            EXPECT_LT(v, 1.0 - 1e-9);          // transition layer
    }
}

TEST(RefineHexes, RejectsWrongFlagCount)
{
    const HexMesh in = block(1);
    std::vector<char> flags(3, 1);
    EXPECT_THROW(refineHexes(in, flags, {}), std::invalid_argument);
}

TEST(RefineQuads, RandomFlagsOnAllPatterns)
{
    // The boundary of a block with random flags (no conversion): every quad pattern occurs.
    const HexMesh in = block(4);
    const QuadMesh surface = boundarySurface(in);
    const std::vector<char> flags = randomFlags(surface.points.size(), 11, 0.4);
    RefineReport r;
    const QuadMesh out = refineQuads(surface, flags, {}, &r);
    const test::SurfaceCheck s = test::checkSurface(out.quads);
    EXPECT_TRUE(s.manifold) << s.problem;
    ASSERT_EQ(s.components, 1u);
    EXPECT_EQ(s.euler[0], 2);
    EXPECT_NEAR(test::enclosedVolume(out.points, out.quads), 64.0, 1e-9);
    EXPECT_EQ(out.tags.size(), out.quads.size());
    EXPECT_EQ(r.elementsOut, out.quads.size());
    std::set<int> classes;
    for (const Quad& q : surface.quads) {
        int n = 0;
        for (Index v : q) n += flags[v];
        classes.insert(n);
    }
    EXPECT_EQ(classes.size(), 5u);
}

TEST(RefineSphere, RegionAcrossTheSurfaceAndInside)
{
    SampleParams params;
    params.voxel = 0.1;
    const Sample sphere = makeSample("sphere", params);
    ContourOptions options;
    const HexMesh in = contourHexes(sphere.volume, options);
    ASSERT_GT(in.hexes.size(), 100u);
    const SurfaceProjector onSphere = [&](const Vec3& p, int) {
        return p * (params.radius / p.length());
    };

    // Inside only: the volume is unchanged, nothing is projected.
    {
        std::vector<char> flags = flagsInSphere(in, Vec3(0.0), 0.45);
        RefineReport r;
        const HexMesh out = refineHexes(in, flags, onSphere, &r);
        expectValid(out);
        EXPECT_GT(r.newVertices, 0u);
        EXPECT_NEAR(test::hexVolume(out), test::hexVolume(in), 1e-9);
        EXPECT_EQ(out.boundary.size(), in.boundary.size());
    }
    // Across the surface: new boundary vertices go onto the sphere.
    std::vector<char> flags = flagsInSphere(in, Vec3(0.6, 0.3, 0.2), 0.5);
    RefineReport r;
    HexMesh out;
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
        std::vector<char> f = flags;
        out = refineHexes(in, f, onSphere, &r);
    }
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
        const HexMesh again = refineHexes(in, flags, onSphere);
        EXPECT_TRUE(identical(out, again));
    }
    expectValid(untangled(out));
    expectAdmissible(in, flags);
    EXPECT_GT(out.boundary.size(), in.boundary.size());
    const DataArray* surface = findArray(out.pointData, "surface");
    ASSERT_NE(surface, nullptr);
    // Every new boundary vertex is projected, fully unless that would spoil a sub-hex.
    // A shortened move still brings the vertex closer to the sphere than interpolation left it.
    std::vector<char> plainFlags = flags;
    const HexMesh plain = refineHexes(in, plainFlags, {});
    ASSERT_EQ(plain.points.size(), out.points.size());
    size_t boundaryNew = 0, onSurface = 0;
    for (size_t v = in.points.size(); v < out.points.size(); ++v)
        if (surface->values[v] == 0.0) {
            ++boundaryNew;
            const double d = std::abs(out.points[v].length() - params.radius);
            onSurface += d < 1e-12;
            EXPECT_LE(d, std::abs(plain.points[v].length() - params.radius) + 1e-12);
        }
    EXPECT_EQ(r.projected, boundaryNew);
    EXPECT_EQ(onSurface, r.projected - r.projectionLimited);
    EXPECT_GT(onSurface, boundaryNew / 2);
    std::printf("sphere: %zu new boundary vertices, %zu projected fully\n", boundaryNew, onSurface);
    std::vector<char> onBoundary(out.points.size(), 0);
    for (const Quad& q : out.boundary)
        for (Index v : q) onBoundary[v] = 1;
    for (size_t v = 0; v < out.points.size(); ++v)
        EXPECT_EQ(surface->values[v] >= 0, bool(onBoundary[v])) << "vertex " << v;
    // Projection moves the surface only a little.
    EXPECT_NEAR(test::hexVolume(out), test::hexVolume(in), 1e-2 * test::hexVolume(in));
    // Without projection, the refined boundary is exactly the refined quad surface.
    expectValid(untangled(plain));
    expectBoundaryIsRefinedSurface(in, plainFlags, plain, {});

    // And once more on the output.
    std::vector<char> flags2 = flagsInSphere(out, Vec3(0.7, 0.35, 0.25), 0.25);
    const HexMesh level2 = refineHexes(out, flags2, onSphere);
    expectValid(untangled(level2));
}

// The contouring pulls a boundary vertex toward its cell centre where its hex would be invalid
// on the surface (at a coarse level, up to half a cell off it: the torus's inner rim at level 1;
// a sphere's level-1 vertices all reach its surface). Refining around it makes its hexes
// smaller, so refinement moves it onto the surface too, as far as the sub-hexes allow; old
// vertices outside the flagged region stay where they are.
TEST(RefineTorus, FlaggedOldBoundaryVerticesSettleOntoTheSurface)
{
    SampleParams params;
    params.voxel = 0.05;
    const Sample torus = makeSample("torus", params);
    ContourOptions options;
    options.level = 1;
    ContourReport contour;
    const HexMesh in = contourHexes(torus.volume, options, &contour);
    ASSERT_GT(contour.pulledToCenter, 0u);
    // The nearest point of the torus around the z axis (major radius params.radius, minor params.minor).
    auto ringPoint = [&](const Vec3& p) { return Vec3(p.x(), p.y(), 0.0).unitSafe() * params.radius; };
    const SurfaceProjector onTorus = [&](const Vec3& p, int) {
        const Vec3 k = ringPoint(p);
        return k + (p - k).unitSafe() * params.minor;
    };
    auto offSurface = [&](const HexMesh& m, size_t v) {
        return std::abs((m.points[v] - ringPoint(m.points[v])).length() - params.minor);
    };
    const DataArray* surface = findArray(in.pointData, "surface");
    ASSERT_NE(surface, nullptr);

    // Half the sphere flagged: x > 0.
    std::vector<char> flags = flagsInBox(in, Vec3(0.0, -2.0, -2.0), Vec3(2.0, 2.0, 2.0));
    RefineReport r;
    const HexMesh out = refineHexes(in, flags, onTorus, &r);
    expectValid(untangled(out), 0);
    EXPECT_GT(r.oldProjected, 0u);
    EXPECT_LE(r.oldProjectionLimited, r.oldProjected);
    double flaggedBefore = 0, flaggedAfter = 0, farBefore = 0, farAfter = 0;
    size_t flaggedCount = 0, onSurface = 0;
    for (size_t v = 0; v < in.points.size(); ++v) {
        if (surface->values[v] < 0) continue;
        const double before = offSurface(in, v), after = offSurface(out, v);
        if (!flags[v]) {
            EXPECT_EQ(out.points[v], in.points[v]) << "unflagged vertex " << v;
            continue;
        }
        EXPECT_LE(after, before + 1e-12) << "vertex " << v;
        flaggedBefore += before;
        flaggedAfter += after;
        ++flaggedCount;
        onSurface += after < 1e-12;
        farBefore = std::max(farBefore, before);
        farAfter = std::max(farAfter, after);
    }
    ASSERT_GT(flaggedCount, 0u);
    std::printf("%zu flagged old boundary vertices (%zu now on the torus), off it by: mean %.4f -> %.4f, "
                "worst %.4f -> %.4f voxels\n",
                flaggedCount, onSurface, flaggedBefore / flaggedCount / params.voxel,
                flaggedAfter / flaggedCount / params.voxel, farBefore / params.voxel, farAfter / params.voxel);
    // Every projected vertex that was not held back lands on the sphere.
    EXPECT_GE(onSurface, r.oldProjected - r.oldProjectionLimited);
    // The sub-hexes, a third the size of the contoured hexes, let most of the offset go.
    EXPECT_LT(flaggedAfter, 0.6 * flaggedBefore);
    EXPECT_LT(farAfter, 0.75 * farBefore);
}
