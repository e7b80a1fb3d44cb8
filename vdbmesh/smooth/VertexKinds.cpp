/// @file VertexKinds.cpp
/// @brief How each vertex may move (LocalImprover.h): from the boundary quads, their surface
/// tags and the contouring's QEF ranks.

#include "vdbmesh/smooth/LocalImprover.h"

#include "vdbmesh/core/ElementGeometry.h"

#include <cmath>

namespace vdbmesh {
namespace smooth {
namespace internal {

namespace {
/// Quads whose normals differ by less than this (degrees) lie on one flat side of a feature.
constexpr double kFlatSideDegrees = 10.0;
} // namespace

void classifyVertices(size_t vertexCount, const std::vector<Quad>& quads, const std::vector<int>& quadTags,
                      const std::vector<Vec3>& points, const std::vector<DataArray>& pointData,
                      bool canProject, bool interiorFree, std::vector<Kind>& kind, std::vector<int>& tag,
                      Adjacency& featureNeighbours, std::vector<char>& weak)
{
    constexpr int kNone = -2, kTwoSurfaces = -3;
    tag.assign(vertexCount, kNone);
    for (size_t q = 0; q < quads.size(); ++q) {
        const int t = q < quadTags.size() ? quadTags[q] : 0;
        for (Index v : quads[q]) {
            if (tag[v] == kNone) tag[v] = t;
            else if (tag[v] != t) tag[v] = kTwoSurfaces;
        }
    }
    // QEF rank per vertex; without the array every boundary vertex counts as smooth.
    std::vector<int> rank(vertexCount, 1);
    const DataArray* ranks = findArray(pointData, "feature_rank");
    if (ranks && ranks->components == 1 && ranks->size() == vertexCount)
        for (size_t v = 0; v < vertexCount; ++v) rank[v] = int(std::lround(ranks->values[v]));

    // The QEF rank sees the normals of the cell's edge crossings, which on a thin, strongly
    // curved part (an ear tip at a few voxels across) spread enough for rank 2 or 3 without a
    // crease between flat sides. A real crease or corner has its quads on at most `rank` flat
    // sides: their normals fall into that many tight groups. Other features are weak.
    weak.assign(vertexCount, 0);
    {
        const double cosTight = std::cos(kFlatSideDegrees * M_PI / 180.0);
        const Adjacency vertexQuads = incidentElements(quads, vertexCount);
        std::vector<Vec3> normal(quads.size());
        for (size_t q = 0; q < quads.size(); ++q)
            normal[q] = quadOwnNormal(quads[q], [&](Index v) { return points[v]; });
        std::vector<Vec3> sides;
        for (size_t v = 0; v < vertexCount; ++v) {
            if (rank[v] < 2) continue;
            sides.clear();
            for (const Index* q = vertexQuads.begin(v); q != vertexQuads.end(v); ++q) {
                bool found = false;
                for (const Vec3& side : sides) found = found || normal[*q].dot(side) >= cosTight;
                if (!found) sides.push_back(normal[*q]);
            }
            weak[v] = sides.size() > size_t(rank[v]);
        }
    }

    // Feature neighbours: vertices of rank >= 2 joined to v by a boundary edge.
    std::vector<std::vector<Index>> lists(vertexCount);
    for (const Quad& q : quads)
        for (int c = 0; c < 4; ++c) {
            const Index a = q[c], b = q[(c + 1) % 4];
            if (rank[a] >= 2 && rank[b] >= 2) {
                lists[a].push_back(b);
                lists[b].push_back(a);
            }
        }
    kind.assign(vertexCount, interiorFree ? Kind::Free : Kind::Fixed);
    featureNeighbours = Adjacency{};
    featureNeighbours.offsets.assign(vertexCount + 1, 0);
    for (size_t v = 0; v < vertexCount; ++v) {
        std::vector<Index>& l = lists[v];
        std::sort(l.begin(), l.end());
        l.erase(std::unique(l.begin(), l.end()), l.end());
        if (tag[v] == kNone) {
            tag[v] = -1;
        } else if (tag[v] == kTwoSurfaces || !canProject) {
            kind[v] = Kind::Fixed;
            tag[v] = -1;
        } else if (rank[v] <= 1) {
            kind[v] = Kind::Surface;
        } else if (rank[v] == 2 && l.size() == 2) {
            kind[v] = Kind::Edge;
        } else {
            kind[v] = Kind::Fixed; // a corner, or an edge vertex whose line is not clear
        }
        if (kind[v] != Kind::Edge) l.clear();
        featureNeighbours.offsets[v + 1] = featureNeighbours.offsets[v] + l.size();
    }
    for (const auto& l : lists) featureNeighbours.items.insert(featureNeighbours.items.end(), l.begin(), l.end());
}

bool vertexNormal(Index v, const Adjacency& vertexQuads, const std::vector<Quad>& quads,
                  const std::vector<Vec3>& points, Vec3& n)
{
    n = Vec3(0.0);
    for (const Index* q = vertexQuads.begin(v); q != vertexQuads.end(v); ++q) {
        const Quad& k = quads[*q];
        n += (points[k[2]] - points[k[0]]).cross(points[k[3]] - points[k[1]]);
    }
    const double len = n.length();
    if (!(len > 0)) return false;
    n /= len;
    return true;
}

} // namespace internal
} // namespace smooth
} // namespace vdbmesh
