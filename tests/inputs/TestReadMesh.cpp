/// @file TestReadMesh.cpp
/// @brief Triangle/polygon mesh files written here by hand (a cube in every format and
/// encoding) and the shared bunny: closedness, index checks, and a level set that encloses
/// the mesh's own volume.
#include "InputTestUtil.h"

#include "vdbmesh/core/Error.h"
#include "vdbmesh/inputs/ReadVolume.h"
#include "vdbmesh/inputs/Readers.h"

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetMeasure.h>

#include <gtest/gtest.h>

#include <array>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>

using namespace vdbmesh;
using namespace vdbmesh::test;

namespace {

const std::array<Vec3, 8> kCube{Vec3(-.5, -.5, -.5), Vec3(.5, -.5, -.5), Vec3(.5, .5, -.5),
                                Vec3(-.5, .5, -.5),  Vec3(-.5, -.5, .5), Vec3(.5, -.5, .5),
                                Vec3(.5, .5, .5),    Vec3(-.5, .5, .5)};
const std::array<std::array<int, 4>, 6> kQuads{{{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                                {2, 3, 7, 6}, {0, 4, 7, 3}, {1, 2, 6, 5}}};

std::vector<std::array<int, 3>> cubeTriangles()
{
    std::vector<std::array<int, 3>> t;
    for (const auto& q : kQuads) {
        t.push_back({q[0], q[1], q[2]});
        t.push_back({q[0], q[2], q[3]});
    }
    return t;
}

/// Interior volume from the level set: each voxel counts by the fraction of it below zero,
/// estimated as clamp(1/2 - phi/dx, 0, 1), so a surface through voxel centres (a box face at
/// a multiple of the voxel size) counts half, not all or nothing. Deep tiles count whole.
double interiorVolume(const openvdb::FloatGrid& grid)
{
    const double dx = grid.voxelSize().x();
    double count = 0;
    for (auto it = grid.tree().cbeginValueAll(); it; ++it)
        count += double(it.getVoxelCount()) * std::clamp(0.5 - double(*it) / dx, 0.0, 1.0);
    return count * dx * dx * dx;
}

template<typename T>
std::string bin(T v, bool big = false)
{
    std::string b(sizeof(T), '\0');
    std::memcpy(&b[0], &v, sizeof(T));
    if (big) std::reverse(b.begin(), b.end());
    return b;
}

/// A unit cube level set: encloses volume 1, zero crossing on the faces.
void expectUnitCube(const Volume& v)
{
    ASSERT_TRUE(v.grid);
    EXPECT_EQ(v.grid->getGridClass(), openvdb::GRID_LEVEL_SET);
    EXPECT_EQ(*v.iso, 0.0);
    EXPECT_EQ(v.inside, Inside::Below);
    EXPECT_NEAR(interiorVolume(*v.grid), 1.0, 0.03);
    const auto& g = *v.grid;
    auto at = [&](const Vec3& p) {
        return openvdb::tools::BoxSampler::sample(g.tree(), g.worldToIndex(p));
    };
    const double dx = g.voxelSize().x();
    for (const Vec3& p : {Vec3(0.5, 0.1, -0.2), Vec3(0.1, -0.5, 0.3), Vec3(-0.2, 0.2, 0.5)}) {
        EXPECT_NEAR(at(p), 0.0, 0.2 * dx) << p;
        EXPECT_LT(at(p * (1 - 4 * dx)), 0) << p;
        EXPECT_GT(at(p * (1 + 4 * dx)), 0) << p;
    }
}

ReadOptions voxel(double size)
{
    ReadOptions o;
    o.voxel = size;
    return o;
}

} // namespace

TEST(ReadMesh, BunnyObjEnclosesItsVolume)
{
    const std::string path = std::string(VDBMESH_SOURCE_DIR) + "/tests/data/surfaces/bunny.obj";
    // Volume by the divergence theorem over the file's own triangles (parsed here).
    std::istringstream in(readFile(path));
    ASSERT_TRUE(in.str().size() > 1000) << "missing " << path;
    std::vector<Vec3> v;
    double volume = 0;
    std::string key;
    for (std::string line; std::getline(in, line);) {
        std::istringstream ls(line);
        if (!(ls >> key)) continue;
        if (key == "v") {
            Vec3 p;
            ls >> p[0] >> p[1] >> p[2];
            v.push_back(p);
        } else if (key == "f") {
            int a, b, c;
            ls >> a >> b >> c;
            volume += v[a - 1].dot(v[b - 1].cross(v[c - 1])) / 6;
        }
    }
    ReadOptions o;
    o.dim = 96;
    const Volume ls = readVolume(path, o);
    EXPECT_EQ(ls.grid->getGridClass(), openvdb::GRID_LEVEL_SET);
    EXPECT_EQ(*ls.iso, 0.0);
    EXPECT_EQ(ls.inside, Inside::Below);
    EXPECT_NEAR(interiorVolume(*ls.grid), std::abs(volume), 0.03 * std::abs(volume));
    // dim= voxels along the longest axis of the bounding box.
    openvdb::BBoxd box;
    for (const auto& p : v) box.expand(p);
    EXPECT_NEAR(ls.grid->voxelSize().x(), box.extents()[box.maxExtent()] / 96, 1e-9);
}

TEST(ReadMesh, CubeAsciiAndBinaryStl)
{
    std::ostringstream ascii;
    ascii << "solid cube\n";
    std::string binary(80, ' ');
    binary.replace(0, 10, "solid fake"); // binary files may start with "solid" too
    binary += bin(std::uint32_t(12));
    for (const auto& t : cubeTriangles()) {
        ascii << " facet normal 0 0 0\n  outer loop\n";
        binary += bin(0.f) + bin(0.f) + bin(0.f);
        for (int i : t) {
            ascii << "   vertex " << kCube[i].x() << " " << kCube[i].y() << " " << kCube[i].z()
                  << "\n";
            binary += bin(float(kCube[i].x())) + bin(float(kCube[i].y())) + bin(float(kCube[i].z()));
        }
        ascii << "  endloop\n endfacet\n";
        binary += std::string(2, '\0');
    }
    ascii << "endsolid cube\n";
    writeFile(scratch("a.stl"), ascii.str());
    writeFile(scratch("b.stl"), binary);
    expectUnitCube(readVolume(scratch("a.stl"), voxel(0.05)));
    expectUnitCube(readVolume(scratch("b.stl"), voxel(0.05)));
    // STL corners are welded: 8 points, closed.
    const PolygonSoup soup = readPolygonSoup(scratch("b.stl"));
    EXPECT_EQ(soup.points.size(), 8u);
    EXPECT_EQ(countOpenEdges(soup), 0u);
}

TEST(ReadMesh, CubePlyAsciiAndBinary)
{
    // ASCII with quads, an extra vertex property and an extra element to skip.
    std::ostringstream a;
    a << "ply\nformat ascii 1.0\ncomment by hand\nelement vertex 8\nproperty float x\n"
         "property float y\nproperty float z\nproperty uchar red\nelement face 6\n"
         "property list uchar int vertex_indices\nelement note 1\nproperty int n\nend_header\n";
    for (const auto& p : kCube) a << p.x() << " " << p.y() << " " << p.z() << " 255\n";
    for (const auto& q : kQuads) a << "4 " << q[0] << " " << q[1] << " " << q[2] << " " << q[3] << "\n";
    a << "42\n";
    writeFile(scratch("a.ply"), a.str());
    expectUnitCube(readVolume(scratch("a.ply"), voxel(0.05)));

    for (bool big : {false, true}) {
        std::string b = std::string("ply\nformat ") +
                        (big ? "binary_big_endian" : "binary_little_endian") +
                        " 1.0\nelement vertex 8\nproperty double x\nproperty double y\n"
                        "property double z\nelement face 12\n"
                        "property list int uint vertex_index\nend_header\n";
        for (const auto& p : kCube) b += bin(p.x(), big) + bin(p.y(), big) + bin(p.z(), big);
        for (const auto& t : cubeTriangles()) {
            b += bin(std::int32_t(3), big);
            for (int i : t) b += bin(std::uint32_t(i), big);
        }
        const std::string file = scratch(big ? "be.ply" : "le.ply");
        writeFile(file, b);
        expectUnitCube(readVolume(file, voxel(0.05)));
        writeFile(scratch("cut.ply"), b.substr(0, b.size() - 5));
        const std::string msg = inputErrorOf([&] { readVolume(scratch("cut.ply"), voxel(0.05)); });
        EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
    }
}

TEST(ReadMesh, CubeObjWithNegativeIndicesAndNgons)
{
    // The top and front faces share a vertex in the middle of their common edge, so both
    // are pentagons; corners use every "v/vt/vn" form and negative (relative) indices.
    std::ostringstream o;
    o << "# cube\no cube\n";
    for (const auto& p : kCube) o << "v " << p.x() << " " << p.y() << " " << p.z() << "\n";
    o << "v 0 -0.5 0.5\n"; // index 9: middle of edge 4-5
    o << "vt 0 0\nvn 0 0 1\n";
    o << "f 1/1 4/1 3/1 2/1\n";                  // bottom
    o << "f 5//1 9//1 6//1 7//1 8//1\n";         // top pentagon
    o << "f -9/1/1 -8/1/1 -4/1/1 -1/1/1 -5/1/1\n"; // front pentagon 1 2 6 9 5
    o << "f 3 4 8 7\nf 1 5 8 4\nf 2 3 7 6\n";
    writeFile(scratch("c.obj"), o.str());
    expectUnitCube(readVolume(scratch("c.obj"), voxel(0.05)));
    const PolygonSoup soup = readPolygonSoup(scratch("c.obj"));
    EXPECT_EQ(soup.quads.size(), 4u);
    EXPECT_EQ(soup.triangles.size(), 6u); // two pentagons, three triangles each
}

TEST(ReadMesh, CubeOff)
{
    std::ostringstream o;
    o << "OFF\n# a cube\n8 6 12\n";
    for (const auto& p : kCube) o << p.x() << " " << p.y() << " " << p.z() << "\n";
    for (const auto& q : kQuads) o << "4 " << q[0] << " " << q[1] << " " << q[2] << " " << q[3] << "\n";
    writeFile(scratch("c.off"), o.str());
    ReadOptions opt;
    opt.dim = 20; // voxel = 1 / 20
    const Volume v = readVolume(scratch("c.off"), opt);
    EXPECT_NEAR(v.grid->voxelSize().x(), 0.05, 1e-9);
    expectUnitCube(v);
}

TEST(ReadMesh, OpenMeshAndBadIndicesAreRejected)
{
    std::ostringstream o;
    o << "OFF\n8 5 0\n";
    for (const auto& p : kCube) o << p.x() << " " << p.y() << " " << p.z() << "\n";
    for (int f = 0; f < 5; ++f)
        o << "4 " << kQuads[f][0] << " " << kQuads[f][1] << " " << kQuads[f][2] << " "
          << kQuads[f][3] << "\n";
    writeFile(scratch("open.off"), o.str());
    const std::string msg = inputErrorOf([&] { readVolume(scratch("open.off")); });
    EXPECT_NE(msg.find("not closed: 4 boundary"), std::string::npos) << msg;
    EXPECT_NE(msg.find("repair"), std::string::npos) << msg;
    EXPECT_EQ(msg.rfind(scratch("open.off"), 0), 0u) << msg;

    writeFile(scratch("bad.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
    const std::string bad = inputErrorOf([&] { readVolume(scratch("bad.obj")); });
    EXPECT_NE(bad.find("vertex 8"), std::string::npos) << bad;
    writeFile(scratch("zero.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n");
    inputErrorOf([&] { readVolume(scratch("zero.obj")); });
    writeFile(scratch("neg.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n");
    inputErrorOf([&] { readVolume(scratch("neg.obj")); });
    writeFile(scratch("empty.stl"), "solid x\nendsolid x\n");
    inputErrorOf([&] { readVolume(scratch("empty.stl")); });
    writeFile(scratch("junk.ply"), "not a ply\n");
    inputErrorOf([&] { readVolume(scratch("junk.ply")); });
    writeFile(scratch("short.off"), "OFF\n8 6 0\n0 0 0\n");
    inputErrorOf([&] { readVolume(scratch("short.off")); });
}

namespace {

/// An OBJ of a unit sphere (@a rings x @a sectors, poles as fans), without the fan at the top
/// pole and the ring of quads below it when @a hole: an open mesh with a hole 2 sin(2 pi /
/// rings) wide.
std::string uvSphere(int rings, int sectors, bool hole)
{
    std::ostringstream o;
    o << "v 0 0 1\nv 0 0 -1\n";
    for (int r = 1; r < rings; ++r)
        for (int s = 0; s < sectors; ++s) {
            const double t = M_PI * r / rings, p = 2 * M_PI * s / sectors;
            o << "v " << std::sin(t) * std::cos(p) << " " << std::sin(t) * std::sin(p) << " " << std::cos(t) << "\n";
        }
    auto at = [&](int r, int s) { return 3 + (r - 1) * sectors + (s % sectors); }; // 1-based
    for (int s = 0; s < sectors; ++s) {
        if (!hole) o << "f 1 " << at(1, s) << " " << at(1, s + 1) << "\n";
        o << "f 2 " << at(rings - 1, s + 1) << " " << at(rings - 1, s) << "\n";
        for (int r = hole ? 2 : 1; r + 1 < rings; ++r)
            o << "f " << at(r, s) << " " << at(r + 1, s) << " " << at(r + 1, s + 1) << " " << at(r, s + 1) << "\n";
    }
    return o.str();
}

double enclosedVolume(const Volume& v)
{
    return openvdb::tools::levelSetVolume(*openvdb::gridPtrCast<openvdb::FloatGrid>(v.grid));
}

} // namespace

// close=R reads an open mesh as its morphological closing: a sphere with a hole 0.39 wide at its
// pole (8 voxels of 0.05) comes out whole with close=3, its volume within 2% of the closed
// sphere's; close=1 cannot bridge it and says how much of the surface the result misses;
// without close= it is refused. On a closed convex mesh the closing changes nothing but
// round-off (no concave edge to round).
TEST(ReadMesh, CloseBridgesSmallHoles)
{
    writeFile(scratch("sphere.obj"), uvSphere(32, 48, false));
    writeFile(scratch("holed.obj"), uvSphere(32, 48, true));
    ReadOptions options;
    options.voxel = 0.05;
    const double closed = enclosedVolume(readVolume(scratch("sphere.obj"), options));
    EXPECT_NEAR(closed, 4.0 / 3.0 * M_PI, 0.03 * 4.0);

    const std::string refused = inputErrorOf([&] { readVolume(scratch("holed.obj"), options); });
    EXPECT_NE(refused.find("not closed: 48 boundary"), std::string::npos) << refused;
    EXPECT_NE(refused.find("close=R"), std::string::npos) << refused;

    options.closeRadius = 3;
    const Volume bridged = readVolume(scratch("holed.obj"), options);
    EXPECT_NEAR(enclosedVolume(bridged), closed, 0.02 * closed);
    ASSERT_EQ(bridged.notes.size(), 1u);
    EXPECT_NE(bridged.notes[0].find("closed by 3 voxels (48 open"), std::string::npos) << bridged.notes[0];
    EXPECT_NEAR(enclosedVolume(readVolume(scratch("sphere.obj"), options)), closed, 0.01 * closed);

    options.closeRadius = 1;
    const std::string narrow = inputErrorOf([&] { readVolume(scratch("holed.obj"), options); });
    EXPECT_NE(narrow.find("close=1 does not close it ("), std::string::npos) << narrow;
    EXPECT_NE(narrow.find("% of its surface lies outside"), std::string::npos) << narrow;
}
