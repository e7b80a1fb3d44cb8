// The boundary's distance to its surface (SurfaceDistance.h), against analytic distances:
// a box of 2 x 2 x 2 unit hexes whose boundary vertices are moved off a sphere by known amounts.
#include "vdbmesh/quality/SurfaceDistance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

using namespace vdbmesh;

namespace {

/// A block of n x n x n unit hexes over [0, n]^3 with its boundary quads (tag 0), as the
/// contouring lays them out.
HexMesh block(int n)
{
    HexMesh m;
    auto id = [n](int i, int j, int k) { return Index((k * (n + 1) + j) * (n + 1) + i); };
    for (int k = 0; k <= n; ++k)
        for (int j = 0; j <= n; ++j)
            for (int i = 0; i <= n; ++i) m.points.push_back(Vec3(i, j, k));
    std::map<std::array<Index, 4>, int> faces;
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                const Hex h{id(i, j, k),         id(i + 1, j, k),         id(i + 1, j + 1, k),
                            id(i, j + 1, k),     id(i, j, k + 1),         id(i + 1, j, k + 1),
                            id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)};
                m.hexes.push_back(h);
            }
    // Boundary quads: the faces on the block's sides (orientation does not matter here).
    for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b)
            for (int side : {0, n}) {
                m.boundary.push_back({id(side, a, b), id(side, a + 1, b), id(side, a + 1, b + 1), id(side, a, b + 1)});
                m.boundary.push_back({id(a, side, b), id(a + 1, side, b), id(a + 1, side, b + 1), id(a, side, b + 1)});
                m.boundary.push_back({id(a, b, side), id(a + 1, b, side), id(a + 1, b + 1, side), id(a, b + 1, side)});
            }
    m.boundaryTags.assign(m.boundary.size(), 0);
    return m;
}

} // namespace

TEST(SurfaceDistance, BoundaryVerticesOnlyInTheGivenUnit)
{
    HexMesh m = block(2);
    const Vec3 centre(1, 1, 1);
    // Surface 0: the sphere through the block's corners, radius sqrt 3 about its centre.
    const double radius = std::sqrt(3.0);
    const SurfaceDistanceBound onSphere = [&](const Vec3& p, int tag) {
        EXPECT_EQ(tag, 0);
        return std::abs((p - centre).length() - radius);
    };
    // Analytic expectation over the 26 boundary vertices (the centre vertex is interior).
    double sum = 0, max = 0;
    Vec3 farthest;
    for (const Vec3& p : m.points) {
        if (p == centre) continue;
        const double d = std::abs((p - centre).length() - radius);
        sum += d;
        if (d > max) {
            max = d;
            farthest = p;
        }
    }
    const SurfaceDistance d = surfaceDistance(m, onSphere, 0.5); // a voxel of 0.5
    EXPECT_EQ(d.vertices, 26u);
    EXPECT_NEAR(d.mean, sum / 26 / 0.5, 1e-12);
    EXPECT_NEAR(d.max, max / 0.5, 1e-12);
    EXPECT_EQ(d.farthest, farthest); // a face centre, sqrt 3 - 1 from the sphere
    EXPECT_EQ(d.beyondOne, 6u);      // the 6 face centres, 1.46 voxels off
    // Moving the interior vertex changes nothing; moving a corner out by 0.25 makes it count.
    m.points[13] += Vec3(0.3, 0.1, 0.2);
    EXPECT_NEAR(surfaceDistance(m, onSphere, 0.5).mean, d.mean, 1e-12);
    const Vec3 corner = m.points[0];
    m.points[0] = centre + (corner - centre) * ((radius + 0.25) / radius);
    EXPECT_NEAR(surfaceDistance(m, onSphere, 0.5).mean, (sum + 0.25) / 26 / 0.5, 1e-12);
    // Without a distance function nothing is measured.
    EXPECT_EQ(surfaceDistance(m, SurfaceDistanceBound(), 1.0).vertices, 0u);
}

TEST(SurfaceDistance, QuadMeshesMeasureEveryVertexOnItsQuadsSurface)
{
    QuadMesh q;
    q.points = {Vec3(0, 0, 0.1), Vec3(1, 0, -0.2), Vec3(1, 1, 0.0), Vec3(0, 1, 0.3), Vec3(2, 0, 1.0), Vec3(2, 1, 1.0)};
    q.quads = {{0, 1, 2, 3}, {1, 4, 5, 2}};
    q.tags = {0, 1};
    // Surface 0: the plane z = 0; surface 1: the plane z = 1 (vertices 1 and 2 belong to quad 0 first).
    const SurfaceDistanceBound planes = [](const Vec3& p, int tag) { return std::abs(p[2] - (tag == 0 ? 0.0 : 1.0)); };
    const SurfaceDistance d = surfaceDistance(q, planes, 1.0);
    EXPECT_EQ(d.vertices, 6u);
    EXPECT_NEAR(d.mean, (0.1 + 0.2 + 0.0 + 0.3 + 0.0 + 0.0) / 6, 1e-12);
    EXPECT_NEAR(d.max, 0.3, 1e-12);
    EXPECT_EQ(d.farthest, Vec3(0, 1, 0.3));
    EXPECT_NE(formatSurfaceDistance(d).find("mean 0.1, max 0.3 at (0, 1, 0.3), 0 of 6 vertices farther than 1"),
              std::string::npos)
        << formatSurfaceDistance(d);
    // On the surface everywhere: no farthest vertex to name.
    const SurfaceDistance none = surfaceDistance(q, [](const Vec3&, int) { return 0.0; }, 1.0);
    EXPECT_EQ(formatSurfaceDistance(none), "boundary distance to its surface (voxels): mean 0, max 0, 0 of 6 vertices farther than 1\n");
}
