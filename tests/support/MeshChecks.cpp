#include "support/MeshChecks.h"

#include "vdbmesh/core/ElementGeometry.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <numeric>
#include <set>
#include <unordered_map>

namespace vdbmesh {
namespace test {

namespace {

struct UnionFind {
    std::vector<size_t> parent;
    explicit UnionFind(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
    size_t find(size_t x) { return parent[x] == x ? x : parent[x] = find(parent[x]); }
    void join(size_t a, size_t b) { parent[find(a)] = find(b); }
};

uint64_t edgeKey(Index a, Index b) { return (uint64_t(std::min(a, b)) << 32) | std::max(a, b); }

} // namespace

HexMesh unitBlock(int n)
{
    HexMesh mesh;
    const int m = n + 1;
    auto id = [m](int i, int j, int k) { return Index((k * m + j) * m + i); };
    for (int k = 0; k < m; ++k)
        for (int j = 0; j < m; ++j)
            for (int i = 0; i < m; ++i) mesh.points.emplace_back(i, j, k);
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                const Hex h{id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k),
                            id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)};
                mesh.hexes.push_back(h);
                // A face is on the boundary when the block ends beyond it (kHexFaces order).
                const bool out[6] = {k == 0, k == n - 1, j == 0, i == n - 1, j == n - 1, i == 0};
                for (int f = 0; f < 6; ++f)
                    if (out[f])
                        mesh.boundary.push_back(Quad{h[kHexFaces[f][0]], h[kHexFaces[f][1]], h[kHexFaces[f][2]],
                                                     h[kHexFaces[f][3]]});
            }
    mesh.boundaryTags.assign(mesh.boundary.size(), 0);
    return mesh;
}

SurfaceCheck checkSurface(const std::vector<Quad>& quads)
{
    SurfaceCheck r;
    // Directed edge counts.
    std::unordered_map<uint64_t, int> forward, undirected;
    for (const Quad& q : quads)
        for (int k = 0; k < 4; ++k) {
            const Index a = q[k], b = q[(k + 1) % 4];
            if (a == b) {
                r.problem = "degenerate quad edge";
                return r;
            }
            ++undirected[edgeKey(a, b)];
            forward[(uint64_t(a) << 32) | b] += 1;
        }
    r.closed = true;
    r.oriented = true;
    for (const auto& [key, n] : undirected)
        if (n != 2) {
            r.closed = false;
            r.problem = "an edge is shared by " + std::to_string(n) + " quads";
            break;
        }
    for (const auto& [key, n] : forward)
        if (n != 1) {
            r.oriented = false;
            if (r.problem.empty()) r.problem = "a directed edge is used twice (inconsistent orientation)";
            break;
        }
    // Vertex fans: the quads around a vertex must form one cycle.
    std::unordered_map<Index, std::vector<std::pair<Index, Index>>> fans; // (prev, next) per quad
    for (const Quad& q : quads)
        for (int k = 0; k < 4; ++k) fans[q[k]].push_back({q[(k + 3) % 4], q[(k + 1) % 4]});
    bool singleFans = true;
    for (auto& [v, fan] : fans) {
        // next of one quad is prev of the following one; walk the cycle from fan[0].
        std::unordered_map<Index, Index> nextOf;
        for (auto& [p, n] : fan) nextOf[p] = n;
        size_t steps = 0;
        Index start = fan[0].first, cur = start;
        do {
            auto it = nextOf.find(cur);
            if (it == nextOf.end()) break;
            cur = it->second;
            ++steps;
        } while (cur != start && steps <= fan.size());
        if (steps != fan.size() || cur != start) {
            singleFans = false;
            if (r.problem.empty()) r.problem = "vertex " + std::to_string(v) + " is non-manifold";
            break;
        }
    }
    r.manifold = r.closed && r.oriented && singleFans;

    // Components and Euler characteristic V - E + F of each.
    Index maxV = 0;
    for (const Quad& q : quads)
        for (Index v : q) maxV = std::max(maxV, v);
    UnionFind uf(size_t(maxV) + 1);
    std::vector<char> used(size_t(maxV) + 1, 0);
    for (const Quad& q : quads)
        for (int k = 0; k < 4; ++k) {
            uf.join(q[k], q[(k + 1) % 4]);
            used[q[k]] = 1;
        }
    std::map<size_t, long> v, e, f;
    for (size_t i = 0; i <= maxV; ++i)
        if (used[i]) ++v[uf.find(i)];
    for (const auto& [key, n] : undirected) ++e[uf.find(Index(key >> 32))];
    for (const Quad& q : quads) ++f[uf.find(q[0])];
    for (const auto& [root, count] : v) r.euler.push_back(count - e[root] + f[root]);
    r.components = r.euler.size();
    return r;
}

HexCheck checkHexes(const HexMesh& mesh)
{
    HexCheck r;
    // Faces keyed by sorted node ids; value: list of (hex, oriented face rotation-free key).
    std::map<std::array<Index, 4>, std::vector<std::array<Index, 4>>> faces;
    for (const Hex& h : mesh.hexes)
        for (const auto& f : kHexFaces) {
            std::array<Index, 4> q{h[f[0]], h[f[1]], h[f[2]], h[f[3]]};
            std::array<Index, 4> key = q;
            std::sort(key.begin(), key.end());
            faces[key].push_back(q);
        }
    auto sameCycle = [](const std::array<Index, 4>& a, const std::array<Index, 4>& b, bool reversed) {
        for (int s = 0; s < 4; ++s) {
            bool ok = true;
            for (int k = 0; k < 4 && ok; ++k)
                ok = a[k] == (reversed ? b[(s - k + 8) % 4] : b[(s + k) % 4]);
            if (ok) return true;
        }
        return false;
    };
    r.conforming = true;
    std::map<std::array<Index, 4>, std::array<Index, 4>> outer;
    for (const auto& [key, list] : faces) {
        if (list.size() > 2) {
            r.conforming = false;
            r.problem = "a face is shared by " + std::to_string(list.size()) + " hexes";
            break;
        }
        if (list.size() == 2 && !sameCycle(list[0], list[1], true)) {
            r.conforming = false;
            r.problem = "an interior face is not traversed oppositely by its two hexes";
            break;
        }
        if (list.size() == 1) outer[key] = list[0];
    }
    r.boundaryMatches = outer.size() == mesh.boundary.size();
    if (!r.boundaryMatches && r.problem.empty())
        r.problem = std::to_string(outer.size()) + " boundary faces but " +
                    std::to_string(mesh.boundary.size()) + " boundary quads";
    for (const Quad& q : mesh.boundary) {
        std::array<Index, 4> key{q[0], q[1], q[2], q[3]};
        std::sort(key.begin(), key.end());
        auto it = outer.find(key);
        if (it == outer.end() || !sameCycle(it->second, {q[0], q[1], q[2], q[3]}, false)) {
            r.boundaryMatches = false;
            if (r.problem.empty()) r.problem = "a boundary quad is not an outward hex face";
            break;
        }
    }
    auto at = [&](Index v) { return mesh.points[v]; };
    for (const Hex& h : mesh.hexes)
        if (!(hexMinScaledCornerJacobian(h, at) > 0.0)) ++r.inverted;
    return r;
}

double enclosedVolume(const std::vector<Vec3>& points, const std::vector<Quad>& quads)
{
    double v = 0;
    for (const Quad& q : quads) {
        const Vec3 &a = points[q[0]], &b = points[q[1]], &c = points[q[2]], &d = points[q[3]];
        v += a.dot(b.cross(c)) + a.dot(c.cross(d));
    }
    return v / 6.0;
}

std::pair<double, double> surfaceDistance(const std::vector<Vec3>& points, const std::vector<Quad>& quads,
                                          const std::function<double(const Vec3&)>& distance, double unit)
{
    std::vector<char> used(points.size(), 0);
    for (const Quad& q : quads)
        for (Index v : q) used[v] = 1;
    double sum = 0, worst = 0;
    size_t n = 0;
    for (size_t v = 0; v < points.size(); ++v) {
        if (!used[v]) continue;
        const double d = std::abs(distance(points[v])) / unit;
        sum += d;
        worst = std::max(worst, d);
        ++n;
    }
    return {n ? sum / double(n) : 0.0, worst};
}

double hexVolume(const HexMesh& mesh)
{
    // Each hex volume from its (outward) faces via the divergence theorem.
    double total = 0;
    for (const Hex& h : mesh.hexes) {
        std::vector<Quad> faces;
        for (const auto& f : kHexFaces) faces.push_back({h[f[0]], h[f[1]], h[f[2]], h[f[3]]});
        total += enclosedVolume(mesh.points, faces);
    }
    return total;
}

} // namespace test
} // namespace vdbmesh
