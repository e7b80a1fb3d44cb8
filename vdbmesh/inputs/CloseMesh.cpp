/// @file CloseMesh.cpp
/// @brief closedLevelSet (CloseMesh.h): dilate the surface into a shell, keep the sheets that
/// bound it from outside, erode.

#include "vdbmesh/inputs/CloseMesh.h"

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetRebuild.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <cmath>
#include <numeric>
#include <vector>

namespace vdbmesh {

namespace {

/// The share of the input's points a closing must hold (on its surface, within a voxel, or inside).
constexpr double kLeastInside = 0.99;

/// The share of @a soup's points (the vertices of its faces, and their centres) where @a closed
/// is at most a voxel.
double insideShare(const openvdb::FloatGrid& closed, const PolygonSoup& soup, double voxel)
{
    const openvdb::FloatGrid::ConstAccessor accessor = closed.getConstAccessor();
    const openvdb::tools::GridSampler<openvdb::FloatGrid::ConstAccessor, openvdb::tools::BoxSampler> sample(
        accessor, closed.transform());
    size_t inside = 0, count = 0;
    auto test = [&](const openvdb::Vec3d& p) {
        ++count;
        inside += sample.wsSample(p) <= voxel;
    };
    std::vector<char> used(soup.points.size(), 0);
    for (const auto& t : soup.triangles) used[t[0]] = used[t[1]] = used[t[2]] = 1;
    for (const auto& q : soup.quads) used[q[0]] = used[q[1]] = used[q[2]] = used[q[3]] = 1;
    for (size_t p = 0; p < soup.points.size(); ++p)
        if (used[p]) test(openvdb::Vec3d(soup.points[p]));
    for (const auto& t : soup.triangles)
        test((openvdb::Vec3d(soup.points[t[0]]) + soup.points[t[1]] + soup.points[t[2]]) / 3.0);
    for (const auto& q : soup.quads)
        test((openvdb::Vec3d(soup.points[q[0]]) + soup.points[q[1]] + soup.points[q[2]] + soup.points[q[3]]) / 4.0);
    return count ? double(inside) / double(count) : 0.0;
}

/// Connected components of a polygon mesh by shared points: a component id per point.
std::vector<size_t> pointComponents(size_t pointCount, const std::vector<openvdb::Vec3I>& triangles,
                                    const std::vector<openvdb::Vec4I>& quads)
{
    std::vector<size_t> parent(pointCount);
    std::iota(parent.begin(), parent.end(), size_t(0));
    auto find = [&](size_t a) {
        while (parent[a] != a) a = parent[a] = parent[parent[a]];
        return a;
    };
    auto join = [&](size_t a, size_t b) { parent[find(a)] = find(b); };
    for (const auto& t : triangles) join(t[0], t[1]), join(t[1], t[2]);
    for (const auto& q : quads) join(q[0], q[1]), join(q[1], q[2]), join(q[2], q[3]);
    for (size_t p = 0; p < pointCount; ++p) parent[p] = find(p);
    return parent;
}

} // namespace

openvdb::FloatGrid::Ptr closedLevelSet(const PolygonSoup& soup, const openvdb::math::Transform& xform,
                                       double radius, double halfWidth, double* outside)
{
    if (outside) *outside = 1.0;
    const double voxel = xform.voxelSize()[0];
    // Distances up to the shell's surface and a band beyond it.
    const float band = float(radius + halfWidth + 2);
    const openvdb::FloatGrid::Ptr distance = openvdb::tools::meshToUnsignedDistanceField<openvdb::FloatGrid>(
        xform, soup.points, soup.triangles, soup.quads, band);

    // The shell's surface: an outer sheet around each part, and an inner sheet in each region
    // the shell encloses (the part's inside, once its holes are bridged).
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> triangles;
    std::vector<openvdb::Vec4I> quads;
    openvdb::tools::volumeToMesh(*distance, points, triangles, quads, radius * voxel);
    if (points.empty()) return nullptr;

    // A sheet's signed volume tells the outer sheets from the inner ones, which face the other
    // way; the sheet enclosing the most volume is an outer one.
    const std::vector<size_t> component = pointComponents(points.size(), triangles, quads);
    std::vector<double> volume(points.size(), 0.0);
    auto add = [&](unsigned a, unsigned b, unsigned c) {
        const openvdb::Vec3d p(points[a]), q(points[b]), r(points[c]);
        volume[component[a]] += p.dot(q.cross(r)) / 6.0;
    };
    for (const auto& t : triangles) add(t[0], t[1], t[2]);
    for (const auto& q : quads) add(q[0], q[1], q[2]), add(q[0], q[2], q[3]);
    size_t largest = 0;
    for (size_t c = 0; c < volume.size(); ++c)
        if (std::abs(volume[c]) > std::abs(volume[largest])) largest = c;
    const double outward = volume[largest] > 0 ? 1.0 : -1.0;
    auto outer = [&](unsigned p) { return volume[component[p]] * outward > 0; };
    std::vector<openvdb::Vec3I> keptTriangles;
    std::vector<openvdb::Vec4I> keptQuads;
    for (const auto& t : triangles)
        if (outer(t[0])) keptTriangles.push_back(t);
    for (const auto& q : quads)
        if (outer(q[0])) keptQuads.push_back(q);

    // The filled shell as a level set, deep enough inside to erode it by the radius.
    const openvdb::FloatGrid::Ptr filled = openvdb::tools::meshToSignedDistanceField<openvdb::FloatGrid>(
        xform, points, keptTriangles, keptQuads, float(halfWidth + 1), band);
    if (!filled || filled->activeVoxelCount() == 0) return nullptr;
    const openvdb::FloatGrid::Ptr closed = openvdb::tools::levelSetRebuild(
        *filled, float(-radius * voxel), float(halfWidth), float(halfWidth), &xform);
    if (!closed || closed->activeVoxelCount() == 0) return nullptr;
    // A closing contains what it closes: every point of the input lies on or inside it. Where the
    // shell bridged no hole, the erosion leaves at most a sliver of where the surface was, and
    // most of the input lies outside it.
    const double share = insideShare(*closed, soup, voxel);
    if (outside) *outside = 1.0 - share;
    return share >= kLeastInside ? closed : nullptr;
}

} // namespace vdbmesh
