/// @file TestSelfIntersection.cpp
/// @brief Self-intersecting closed meshes are refused with the two faces that cross, clean
/// ones (however many triangles) are accepted, and selfintersect=union meshes the union.
/// Checks the neighbour rules (shared edge, shared vertex), quads and n-gons, file face
/// numbers, and that the answer is the smallest pair whatever the broad phase or thread count.
#include "InputTestUtil.h"

#include "vdbmesh/core/Error.h"
#include "vdbmesh/inputs/ReadVolume.h"
#include "vdbmesh/inputs/Readers.h"
#include "vdbmesh/inputs/SelfIntersection.h"

#include <tbb/global_control.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <sstream>
#include <vector>

using namespace vdbmesh;
using namespace vdbmesh::test;
using openvdb::Index32;
using openvdb::Vec3d;

namespace {

/// Polygons by 0-based corner indices.
struct Polygons {
    std::vector<Vec3d> points;
    std::vector<std::vector<int>> faces;

    /// Adds @a other's faces after this one's (file order follows).
    void append(const Polygons& other)
    {
        const int base = int(points.size());
        points.insert(points.end(), other.points.begin(), other.points.end());
        for (auto f : other.faces) {
            for (int& v : f) v += base;
            faces.push_back(f);
        }
    }
    std::string obj() const
    {
        std::ostringstream o;
        o.precision(17);
        for (const auto& p : points) o << "v " << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
        for (const auto& f : faces) {
            o << 'f';
            for (int v : f) o << ' ' << v + 1;
            o << '\n';
        }
        return o.str();
    }
    PolygonSoup soup() const { return parsePolygonSoup(obj(), ".obj", "test.obj"); }
};

/// Axis-aligned cube [lo, lo + size]^3, outward quads (or each split in two triangles).
Polygons cube(const Vec3d& lo, double size, bool triangles = false)
{
    Polygons c;
    for (int k = 0; k < 8; ++k)
        c.points.push_back(lo + Vec3d(k & 1, (k >> 1) & 1, (k >> 2) & 1) * size);
    const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                             {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& q : quads) {
        if (triangles) {
            c.faces.push_back({q[0], q[1], q[2]});
            c.faces.push_back({q[0], q[2], q[3]});
        } else {
            c.faces.push_back({q[0], q[1], q[2], q[3]});
        }
    }
    return c;
}

/// Icosphere: the icosahedron subdivided @a levels times, points pushed onto the sphere.
Polygons icosphere(const Vec3d& centre, double radius, int levels)
{
    const double t = (1 + std::sqrt(5.0)) / 2;
    std::vector<Vec3d> v{{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    for (auto& p : v) p.normalize();
    std::vector<std::array<int, 3>> f{
        {0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
        {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
        {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
    for (int l = 0; l < levels; ++l) {
        std::map<std::pair<int, int>, int> middle;
        auto mid = [&](int a, int b) {
            const auto key = std::minmax(a, b);
            auto it = middle.find(key);
            if (it != middle.end()) return it->second;
            v.push_back((v[a] + v[b]).unit());
            return middle[key] = int(v.size()) - 1;
        };
        std::vector<std::array<int, 3>> next;
        for (const auto& [a, b, c] : f) {
            const int ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
            next.insert(next.end(), {{a, ab, ca}, {b, bc, ab}, {c, ca, bc}, {ab, bc, ca}});
        }
        f = std::move(next);
    }
    Polygons s;
    for (const auto& p : v) s.points.push_back(centre + p * radius);
    for (const auto& [a, b, c] : f) s.faces.push_back({a, b, c});
    return s;
}

/// Reference answer: every pair of triangles, in face order, without a broad phase.
std::optional<std::pair<size_t, size_t>> bruteForce(const PolygonSoup& soup)
{
    struct Tri {
        Index32 v[3];
        size_t face;
    };
    std::vector<Tri> tris;
    for (size_t t = 0; t < soup.triangles.size(); ++t)
        tris.push_back({{soup.triangles[t][0], soup.triangles[t][1], soup.triangles[t][2]},
                        soup.triangleFaces[t]});
    for (size_t k = 0; k < soup.quads.size(); ++k) {
        const auto& q = soup.quads[k];
        tris.push_back({{q[0], q[1], q[2]}, soup.quadFaces[k]});
        tris.push_back({{q[0], q[2], q[3]}, soup.quadFaces[k]});
    }
    openvdb::BBoxd box;
    for (const auto& p : soup.points) box.expand(Vec3d(p));
    const double tol = 1e-12 * (box.max() - box.min()).length();
    std::optional<std::pair<size_t, size_t>> best;
    for (const Tri& a : tris)
        for (const Tri& b : tris) {
            if (b.face <= a.face) continue;
            const std::pair<size_t, size_t> pair(a.face, b.face);
            if (best && pair >= *best) continue;
            const Vec3d pa[3] = {Vec3d(soup.points[a.v[0]]), Vec3d(soup.points[a.v[1]]),
                                 Vec3d(soup.points[a.v[2]])};
            const Vec3d pb[3] = {Vec3d(soup.points[b.v[0]]), Vec3d(soup.points[b.v[1]]),
                                 Vec3d(soup.points[b.v[2]])};
            if (internal::trianglesIntersect(pa, a.v, pb, b.v, tol)) best = pair;
        }
    return best;
}

/// Distance from @a x to the closest of the triangles of file face @a face.
double distanceToFace(const PolygonSoup& soup, size_t face, const Vec3d& x)
{
    double best = 1e300;
    auto triangle = [&](Index32 a, Index32 b, Index32 c) {
        const Vec3d p(soup.points[a]), q(soup.points[b]), r(soup.points[c]);
        // Inside the prism over the triangle: plane distance; otherwise a corner bounds it.
        if ((q - p).cross(r - p).length() == 0) return; // a fan's degenerate piece
        const Vec3d n = (q - p).cross(r - p).unit();
        const Vec3d y = x - n * n.dot(x - p);
        const bool inside = (q - p).cross(y - p).dot(n) >= -1e-12 &&
                            (r - q).cross(y - q).dot(n) >= -1e-12 &&
                            (p - r).cross(y - r).dot(n) >= -1e-12;
        double d = std::min({(x - p).length(), (x - q).length(), (x - r).length()});
        if (inside) d = std::min(d, std::abs(n.dot(x - p)));
        best = std::min(best, d);
    };
    for (size_t t = 0; t < soup.triangles.size(); ++t)
        if (soup.triangleFaces[t] == face)
            triangle(soup.triangles[t][0], soup.triangles[t][1], soup.triangles[t][2]);
    for (size_t k = 0; k < soup.quads.size(); ++k)
        if (soup.quadFaces[k] == face) {
            triangle(soup.quads[k][0], soup.quads[k][1], soup.quads[k][2]);
            triangle(soup.quads[k][0], soup.quads[k][2], soup.quads[k][3]);
        }
    return best;
}

/// The reported pair is the reference's, and its point lies on both faces.
void expectFirstCrossing(const PolygonSoup& soup)
{
    const auto found = findSelfIntersection(soup);
    const auto expected = bruteForce(soup);
    ASSERT_TRUE(expected.has_value());
    ASSERT_TRUE(found.has_value());
    EXPECT_EQ(found->first, expected->first);
    EXPECT_EQ(found->second, expected->second);
    EXPECT_LT(distanceToFace(soup, found->first, found->point), 1e-6);
    EXPECT_LT(distanceToFace(soup, found->second, found->point), 1e-6);
}

std::optional<Vec3d> pair(std::array<Vec3d, 3> a, std::array<Index32, 3> ia,
                          std::array<Vec3d, 3> b, std::array<Index32, 3> ib)
{
    return internal::trianglesIntersect(a.data(), ia.data(), b.data(), ib.data(), 1e-12);
}

ReadOptions coarse()
{
    ReadOptions o;
    o.voxel = 0.05;
    return o;
}

} // namespace

TEST(SelfIntersection, InterpenetratingCubesAreRefusedNamingTwoFaces)
{
    Polygons two = cube(Vec3d(0), 1, true);
    two.append(cube(Vec3d(0.5), 1, true));
    const std::string path = scratch("two_cubes.obj");
    writeFile(path, two.obj());
    const std::string msg = inputErrorOf([&] { readVolume(path, coarse()); });
    EXPECT_EQ(msg.rfind(path + ": self-intersecting: faces ", 0), 0u) << msg;
    EXPECT_NE(msg.find("(0-based, in file order) cross near ("), std::string::npos) << msg;
    EXPECT_NE(msg.find("selfintersect=union"), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;

    const PolygonSoup soup = two.soup();
    const auto hit = findSelfIntersection(soup);
    ASSERT_TRUE(hit);
    EXPECT_LT(hit->first, 12u);   // a face of the first cube ...
    EXPECT_GE(hit->second, 12u);  // ... crosses one of the second
    EXPECT_NE(msg.find("faces " + std::to_string(hit->first) + " and " +
                       std::to_string(hit->second) + " "), std::string::npos) << msg;
    expectFirstCrossing(soup);
}

TEST(SelfIntersection, InterpenetratingTetrahedraAreFound)
{
    Polygons two;
    for (const double shift : {0.0, 0.3}) {
        Polygons t;
        t.points = {Vec3d(0, 0, 0) + shift, Vec3d(1, 0, 0) + shift, Vec3d(0, 1, 0) + shift,
                    Vec3d(0, 0, 1) + shift};
        t.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
        two.append(t);
    }
    expectFirstCrossing(two.soup());
}

TEST(SelfIntersection, DisjointAndNestedShellsAreAccepted)
{
    Polygons apart = cube(Vec3d(0), 1);
    apart.append(cube(Vec3d(1.001, 0, 0), 1));
    EXPECT_FALSE(findSelfIntersection(apart.soup()));
    const std::string path = scratch("apart.obj");
    writeFile(path, apart.obj());
    EXPECT_NO_THROW(readVolume(path, coarse()));

    // A sphere inside a sphere (a hollow ball) bounds a region; nothing crosses.
    Polygons nested = icosphere(Vec3d(0), 1, 3);
    nested.append(icosphere(Vec3d(0.1, 0, 0), 0.5, 3));
    EXPECT_FALSE(findSelfIntersection(nested.soup()));
}

TEST(SelfIntersection, DisjointPartsThatTouchCount)
{
    // Two cubes sharing the plane x = 1 over a unit square, with separate vertices: the
    // surface pinches there (documented in SelfIntersection.h).
    Polygons touching = cube(Vec3d(0), 1);
    touching.append(cube(Vec3d(1, 0.25, 0.25), 0.5));
    expectFirstCrossing(touching.soup());
}

TEST(SelfIntersection, CubeWithAFaceFoldedThroughIsRefused)
{
    // The top face as a fan around a centre pushed below the bottom face.
    Polygons c;
    for (int k = 0; k < 8; ++k)
        c.points.push_back(Vec3d(k & 1, (k >> 1) & 1, (k >> 2) & 1));
    c.points.push_back(Vec3d(0.5, 0.5, -0.5));
    c.faces = {{0, 2, 3, 1}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5},
               {4, 5, 8},    {5, 7, 8},    {7, 6, 8},    {6, 4, 8}};
    const PolygonSoup soup = c.soup();
    ASSERT_EQ(countOpenEdges(soup), 0u);
    expectFirstCrossing(soup);
    EXPECT_EQ(findSelfIntersection(soup)->first, 0u); // the bottom face is pierced

    // The same fan above the top: a pyramid on a cube, clean.
    c.points[8] = Vec3d(0.5, 0.5, 1.5);
    EXPECT_FALSE(findSelfIntersection(c.soup()));
}

TEST(SelfIntersection, SharedEdgeMeetsOnlyWhenFolded)
{
    const Vec3d s(0, 0, 0), t(1, 0, 0);
    // Coplanar, free corners on the same side: folded onto each other.
    EXPECT_TRUE(pair({s, t, Vec3d(0.3, 1, 0)}, {0, 1, 2}, {s, t, Vec3d(0.6, 0.5, 0)}, {0, 1, 3}));
    // Coplanar, opposite sides: a flat pair.
    EXPECT_FALSE(pair({s, t, Vec3d(0.3, 1, 0)}, {0, 1, 2}, {t, s, Vec3d(0.6, -0.5, 0)}, {1, 0, 3}));
    // A sharp wedge (dihedral angle of about 0.06 degrees): thin but not crossing.
    EXPECT_FALSE(pair({s, t, Vec3d(0.3, 1, 0)}, {0, 1, 2}, {s, t, Vec3d(0.6, 1, 1e-3)}, {0, 1, 3}));
    // A right angle, the usual edge of a closed mesh.
    EXPECT_FALSE(pair({s, t, Vec3d(0.3, 1, 0)}, {0, 1, 2}, {s, t, Vec3d(0.6, 0, 1)}, {0, 1, 3}));

    // A closed mesh that folds: a tetrahedron flattened with its apex inside its base.
    Polygons flat;
    flat.points = {Vec3d(0, 0, 0), Vec3d(1, 0, 0), Vec3d(0, 1, 0), Vec3d(0.25, 0.25, 0)};
    flat.faces = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
    const std::string path = scratch("flat.obj");
    writeFile(path, flat.obj());
    const std::string msg = inputErrorOf([&] { readVolume(path, coarse()); });
    EXPECT_NE(msg.find("self-intersecting: faces 0 and 1 "), std::string::npos) << msg;
}

TEST(SelfIntersection, SharedVertexMeetsOnlyWhenTheRestCrosses)
{
    const Vec3d s(0, 0, 0);
    const std::array<Vec3d, 3> a{s, Vec3d(1, 0, 0), Vec3d(0, 1, 0)};
    // The second triangle pierces the first away from s.
    EXPECT_TRUE(pair(a, {0, 1, 2}, {s, Vec3d(0.3, 0.3, 1), Vec3d(0.3, 0.3, -1)}, {0, 3, 4}));
    // It crosses the first's plane, but outside the first triangle.
    EXPECT_FALSE(pair(a, {0, 1, 2}, {s, Vec3d(-0.3, -0.3, 1), Vec3d(-0.3, -0.3, -1)}, {0, 3, 4}));
    // Standing on s only, above the plane.
    EXPECT_FALSE(pair(a, {0, 1, 2}, {s, Vec3d(0.3, 0.3, 1), Vec3d(-0.3, 0.5, 1)}, {0, 3, 4}));
    // Coplanar, corners at s overlapping / side by side.
    EXPECT_TRUE(pair(a, {0, 1, 2}, {s, Vec3d(1, 1, 0), Vec3d(-1, 2, 0)}, {0, 3, 4}));
    EXPECT_FALSE(pair(a, {0, 1, 2}, {s, Vec3d(-1, 0, 0), Vec3d(0, -1, 0)}, {0, 3, 4}));
    EXPECT_FALSE(pair(a, {0, 1, 2}, {s, Vec3d(0, 1, 0) * 2, Vec3d(-1, 1, 0)}, {0, 3, 4}));
    // Without the shared index: touching at a point, or edge along edge, does not count;
    // an edge resting across the inside of the other does.
    EXPECT_FALSE(pair(a, {0, 1, 2}, {s, Vec3d(0.3, 0.3, 1), Vec3d(-0.3, 0.5, 1)}, {5, 3, 4}));
    EXPECT_FALSE(pair(a, {0, 1, 2}, {Vec3d(0.2, 0, 0), Vec3d(0.6, 0, 0), Vec3d(0.4, 0, 1)},
                      {5, 3, 4}));
    EXPECT_TRUE(pair(a, {0, 1, 2}, {Vec3d(0.1, 0.1, 0), Vec3d(0.4, 0.1, 0), Vec3d(0.2, 0.1, 1)},
                     {5, 3, 4}));
    // ... and coplanar: edges along each other do not count, overlapping insides do.
    EXPECT_FALSE(pair(a, {0, 1, 2}, {Vec3d(0.2, 0, 0), Vec3d(0.6, 0, 0), Vec3d(0.4, -1, 0)},
                      {5, 3, 4}));
    EXPECT_TRUE(pair(a, {0, 1, 2}, {Vec3d(0.2, 0, 0), Vec3d(0.6, 0, 0), Vec3d(0.4, 0.1, 0)},
                     {5, 3, 4}));
}

TEST(SelfIntersection, CleanSphereOfManyTrianglesIsAccepted)
{
    const Polygons sphere = icosphere(Vec3d(0.1, -0.2, 0.3), 1, 5); // 20480 triangles
    const PolygonSoup soup = sphere.soup();
    ASSERT_EQ(soup.triangles.size(), 20480u);
    EXPECT_FALSE(findSelfIntersection(soup));
    const std::string path = scratch("sphere.obj");
    writeFile(path, sphere.obj());
    EXPECT_NO_THROW(readVolume(path, coarse()));
}

TEST(SelfIntersection, OverlappingSpheresGiveTheSameFirstPairOnAnyThreadCount)
{
    Polygons two = icosphere(Vec3d(0), 1, 3);
    two.append(icosphere(Vec3d(1.2, 0.3, 0.1), 0.8, 3));
    const PolygonSoup soup = two.soup();
    expectFirstCrossing(soup);
    std::optional<SelfIntersection> one, many;
    {
        tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
        one = findSelfIntersection(soup);
    }
    {
        tbb::global_control more(tbb::global_control::max_allowed_parallelism, 8);
        many = findSelfIntersection(soup);
    }
    ASSERT_TRUE(one && many);
    EXPECT_EQ(one->first, many->first);
    EXPECT_EQ(one->second, many->second);
    EXPECT_EQ(one->point, many->point);
}

TEST(SelfIntersection, BroadPhaseMissesNoPairOfLatticeTriangles)
{
    // Corners on a small integer lattice: many exactly coplanar, collinear and touching
    // pairs, with shared vertices, quads and n-gons; the box hierarchy must find the same
    // first pair as testing every pair.
    std::mt19937 random(7);
    for (int round = 0; round < 20; ++round) {
        Polygons soup;
        for (int x = 0; x < 5; ++x)
            for (int y = 0; y < 5; ++y)
                for (int z = 0; z < 5; ++z) soup.points.push_back(Vec3d(x, y, z) * 0.37);
        std::uniform_int_distribution<int> corner(0, int(soup.points.size()) - 1), size(3, 5);
        for (int f = 0; f < 40; ++f) {
            std::vector<int> face(size_t(size(random)));
            for (int& v : face) v = corner(random);
            soup.faces.push_back(face);
        }
        const PolygonSoup parsed = soup.soup();
        const auto found = findSelfIntersection(parsed);
        const auto expected = bruteForce(parsed);
        ASSERT_EQ(found.has_value(), expected.has_value()) << "round " << round;
        if (found) {
            EXPECT_EQ(found->first, expected->first) << "round " << round;
            EXPECT_EQ(found->second, expected->second) << "round " << round;
        }
    }
}

TEST(SelfIntersection, QuadHalvesAndFanPiecesAreOneFace)
{
    // A planar quad folded over its 0-2 diagonal (corners 1 and 3 on the same side): its
    // halves overlap, but they are one face of the file.
    Polygons quad;
    quad.points = {Vec3d(0, 0, 0), Vec3d(1, 1, 0), Vec3d(2, 0, 0), Vec3d(1, 0.5, 0)};
    quad.faces = {{0, 1, 2, 3}};
    EXPECT_FALSE(findSelfIntersection(quad.soup()));
    // The same halves as two faces do fold onto each other.
    quad.faces = {{0, 1, 2}, {0, 2, 3}};
    EXPECT_TRUE(findSelfIntersection(quad.soup()));

    // Face numbers are the file's: a dropped degenerate face and n-gons count as one each.
    Polygons mixed;
    mixed.points = {Vec3d(5, 5, 5), Vec3d(6, 5, 5)};
    mixed.faces = {{0, 1, 1}};            // face 0 collapses and is dropped
    mixed.append(cube(Vec3d(0), 1));      // faces 1-6, quads
    mixed.append(cube(Vec3d(0.4, 0.3, 0.2), 1, true)); // faces 7-18, triangles
    const PolygonSoup soup = mixed.soup();
    ASSERT_EQ(soup.quadFaces.size(), 6u);
    EXPECT_EQ(soup.quadFaces.front(), 1u);
    expectFirstCrossing(soup);
    const auto hit = findSelfIntersection(soup);
    EXPECT_GE(hit->first, 1u);
    EXPECT_LE(hit->first, 6u);
    EXPECT_GE(hit->second, 7u);

    // N-gons: the cube's top and front as pentagons (a corner added on their common edge),
    // each fanned into triangles (one of them degenerate) but a single face of the file;
    // the second cube's faces follow.
    Polygons penta = cube(Vec3d(0), 1);
    penta.points.push_back(Vec3d(0.5, 0, 1));
    penta.faces[1] = {4, 8, 5, 7, 6};
    penta.faces[2] = {0, 1, 5, 8, 4};
    penta.append(cube(Vec3d(0.5, 0.5, 0.9), 0.2));
    const PolygonSoup p = penta.soup();
    ASSERT_EQ(countOpenEdges(p), 0u);
    const auto top = findSelfIntersection(p);
    ASSERT_TRUE(top);
    EXPECT_EQ(top->first, 1u);
    EXPECT_GE(top->second, 6u);
    expectFirstCrossing(p);
}

TEST(SelfIntersection, UnionOptionMeshesWhatTheShellsEnclose)
{
    Polygons two = cube(Vec3d(0), 1);
    two.append(cube(Vec3d(0.5), 1));
    const std::string path = scratch("union.obj");
    writeFile(path, two.obj());
    ReadOptions o = coarse();
    o.acceptSelfIntersection = true;
    const Volume v = readVolume(path, o);
    // Union of the two unit cubes: 2 - 0.5^3. Voxels count by the fraction of them below
    // zero, clamp(1/2 - phi/dx, 0, 1), as in TestReadMesh.cpp.
    const double dx = v.grid->voxelSize().x();
    double inside = 0;
    for (auto it = v.grid->tree().cbeginValueAll(); it; ++it)
        inside += double(it.getVoxelCount()) * std::clamp(0.5 - double(*it) / dx, 0.0, 1.0);
    EXPECT_NEAR(inside * dx * dx * dx, 1.875, 0.03);
}
