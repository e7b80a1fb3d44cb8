/// @file SelfIntersection.cpp
/// @brief Self-intersection search: a box hierarchy finds the triangle pairs whose boxes
/// overlap, then a plane-side test in the manner of Möller (1997), "A Fast Triangle-Triangle
/// Intersection Test", decides each pair, with the shared-vertex rules of SelfIntersection.h.
#include "vdbmesh/inputs/SelfIntersection.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <utility>
#include <vector>

namespace vdbmesh {

using openvdb::Index32;
using openvdb::Vec3d;

namespace internal {

namespace {

int side(double d, double tol) { return d > tol ? 1 : d < -tol ? -1 : 0; }

/// A triangle's plane as unit normal and a point: signed distances are then in mesh units.
/// (Vec3::normalize() would leave normals shorter than 1e-7 as they are: small triangles.)
struct Plane {
    Vec3d n, origin;
    explicit Plane(const Vec3d p[3]) : n((p[1] - p[0]).cross(p[2] - p[0])), origin(p[0])
    {
        n /= n.length();
    }
    double distance(const Vec3d& x) const { return n.dot(x - origin); }
};

/// The points where triangle @a p (signed distances @a d, sides @a s) meets a plane: its
/// vertices on the plane and its edges that cross it. At most three points.
int planeSection(const Vec3d p[3], const double d[3], const int s[3], Vec3d out[3])
{
    int n = 0;
    for (int i = 0; i < 3; ++i)
        if (s[i] == 0) out[n++] = p[i];
    for (int i = 0; i < 3; ++i) {
        const int j = (i + 1) % 3;
        if (s[i] * s[j] < 0 && n < 3) out[n++] = p[i] + (p[j] - p[i]) * (d[i] / (d[i] - d[j]));
    }
    return n;
}

/// 2D view of a plane: coordinates along the two axes the normal @a n is least aligned with.
struct Projection {
    int u, v;
    explicit Projection(const Vec3d& n)
    {
        const int w = std::abs(n.x()) >= std::abs(n.y()) && std::abs(n.x()) >= std::abs(n.z()) ? 0
                      : std::abs(n.y()) >= std::abs(n.z())                                     ? 1
                                                                                               : 2;
        u = (w + 1) % 3;
        v = (w + 2) % 3;
    }
    /// Distance-scaled orientation of @a c against the line through @a a, @a b (in the
    /// projection, which shrinks distances by at most sqrt(3)).
    double orient(const Vec3d& a, const Vec3d& b, const Vec3d& c) const
    {
        const double ex = b[u] - a[u], ey = b[v] - a[v];
        const double len = std::sqrt(ex * ex + ey * ey);
        const double cr = ex * (c[v] - a[v]) - ey * (c[u] - a[u]);
        return len > 0 ? cr / len : 0;
    }
};

/// Segments [a,b] and [c,d] of one plane cross at a point inside both (beyond @a tol)?
/// Sets @a at.
bool segmentsCross(const Projection& pr, const Vec3d& a, const Vec3d& b, const Vec3d& c,
                   const Vec3d& d, double tol, Vec3d& at)
{
    const double o1 = pr.orient(a, b, c), o2 = pr.orient(a, b, d);
    const double o3 = pr.orient(c, d, a), o4 = pr.orient(c, d, b);
    if (side(o1, tol) * side(o2, tol) >= 0 || side(o3, tol) * side(o4, tol) >= 0) return false;
    at = c + (d - c) * (o1 / (o1 - o2));
    return true;
}

/// Point @a x inside triangle @a t (coplanar with it), farther than @a tol from its edges?
bool strictlyInside(const Projection& pr, const Vec3d t[3], const Vec3d& x, double tol)
{
    const int sense = pr.orient(t[0], t[1], t[2]) > 0 ? 1 : -1;
    for (int i = 0; i < 3; ++i)
        if (sense * pr.orient(t[i], t[(i + 1) % 3], x) <= tol) return false;
    return true;
}

/// Coplanar triangles sharing no vertex: they intersect when their insides overlap. The
/// overlap is a convex polygon whose corners are edge crossings or corners of one inside the
/// other; without those, one triangle covers the other and its centroid is inside both.
/// Edges that merely lie along each other do not count (see the file comment).
std::optional<Vec3d> coplanarOverlap(const Vec3d a[3], const Vec3d b[3], const Vec3d& normal,
                                     double tol)
{
    const Projection pr(normal);
    Vec3d at;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            if (segmentsCross(pr, a[i], a[(i + 1) % 3], b[j], b[(j + 1) % 3], tol, at)) return at;
    const Vec3d ca = (a[0] + a[1] + a[2]) / 3.0, cb = (b[0] + b[1] + b[2]) / 3.0;
    for (const Vec3d& x : {a[0], a[1], a[2], ca})
        if (strictlyInside(pr, b, x, tol)) return x;
    for (const Vec3d& x : {b[0], b[1], b[2], cb})
        if (strictlyInside(pr, a, x, tol)) return x;
    return std::nullopt;
}

/// Coplanar triangles sharing vertex @a s, their other corners @a a1, @a b1 and @a a2, @a b2:
/// both are convex and contain s, so their interiors overlap exactly when their corners at s
/// do. The overlap of two corners (each under 180 degrees), when it has an interior, is
/// bounded by two of the four edge directions, and their bisector lies inside both.
std::optional<Vec3d> coplanarCornersOverlap(const Vec3d& s, const Vec3d& a1, const Vec3d& b1,
                                            const Vec3d& a2, const Vec3d& b2, const Vec3d& normal)
{
    const Vec3d dir[4] = {(a1 - s).unitSafe(), (b1 - s).unitSafe(), (a2 - s).unitSafe(),
                          (b2 - s).unitSafe()};
    // Sines of angles below this count as zero: directions along an edge are not inside.
    constexpr double angleTol = 1e-12;
    auto sine = [&](const Vec3d& u, const Vec3d& w) { return normal.dot(u.cross(w)); };
    auto strictlyInside = [&](const Vec3d& u, const Vec3d& v, const Vec3d& w) {
        const double sense = sine(u, v) > 0 ? 1 : -1;
        return sense * sine(u, w) > angleTol && sense * sine(w, v) > angleTol;
    };
    for (int i = 0; i < 4; ++i)
        for (int j = i + 1; j < 4; ++j) {
            Vec3d w = dir[i] + dir[j];
            const double len = w.length();
            if (len < 1e-6) continue; // opposite directions: no bisector
            w /= len;
            if (strictlyInside(dir[0], dir[1], w) && strictlyInside(dir[2], dir[3], w)) {
                // Half the smaller distance from s to an opposite edge stays inside both.
                const double h1 = (a1 - s).cross(b1 - s).length() / (b1 - a1).length();
                const double h2 = (a2 - s).cross(b2 - s).length() / (b2 - a2).length();
                return s + w * (0.5 * std::min(h1, h2));
            }
        }
    return std::nullopt;
}

/// Rotates the corners of a triangle by @a k places.
void rotate(Vec3d p[3], Index32 i[3], int k)
{
    std::rotate(p, p + k, p + 3);
    std::rotate(i, i + k, i + 3);
}

} // namespace

bool thinnerThan(const Vec3d p[3], double tol)
{
    const double longest =
        std::max({(p[1] - p[0]).length(), (p[2] - p[1]).length(), (p[0] - p[2]).length()});
    // Twice the area over the longest edge is the smallest height.
    return !((p[1] - p[0]).cross(p[2] - p[0]).length() > tol * longest);
}

namespace {

/// trianglesIntersect() for triangles known not to be thin.
std::optional<Vec3d> meet(const Vec3d pa[3], const Index32 ia[3], const Vec3d pb[3],
                          const Index32 ib[3], double tol)
{
    Vec3d p[3] = {pa[0], pa[1], pa[2]}, q[3] = {pb[0], pb[1], pb[2]};
    Index32 ip[3] = {ia[0], ia[1], ia[2]}, iq[3] = {ib[0], ib[1], ib[2]};
    bool sharedP[3] = {false, false, false}, sharedQ[3] = {false, false, false};
    int shared = 0;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            if (ip[i] == iq[j]) {
                sharedP[i] = sharedQ[j] = true;
                ++shared;
            }
    if (shared >= 3) return (p[0] + p[1] + p[2]) / 3.0; // the same triangle twice

    // Shared corners first (one shared vertex) or the free corner last (a shared edge).
    if (shared == 1) {
        rotate(p, ip, int(std::find(sharedP, sharedP + 3, true) - sharedP));
        rotate(q, iq, int(std::find(sharedQ, sharedQ + 3, true) - sharedQ));
    } else if (shared == 2) {
        rotate(p, ip, (int(std::find(sharedP, sharedP + 3, false) - sharedP) + 1) % 3);
        rotate(q, iq, (int(std::find(sharedQ, sharedQ + 3, false) - sharedQ) + 1) % 3);
    }

    // Shared corners lie on both planes by definition, whatever the rounding says.
    auto isShared = [&](int k) { return (shared == 1 && k == 0) || (shared == 2 && k < 2); };
    auto oneSide = [](const int s[3]) { return s[0] * s[1] > 0 && s[1] * s[2] > 0; };
    double dq[3], dp[3];
    int sq[3], sp[3];
    const Plane planeP(p);
    for (int k = 0; k < 3; ++k) {
        dq[k] = isShared(k) ? 0 : planeP.distance(q[k]);
        sq[k] = side(dq[k], tol);
    }
    if (oneSide(sq)) return std::nullopt; // most pairs of a clean mesh end here
    const Plane planeQ(q);
    for (int k = 0; k < 3; ++k) {
        dp[k] = isShared(k) ? 0 : planeQ.distance(p[k]);
        sp[k] = side(dp[k], tol);
    }
    if (oneSide(sp)) return std::nullopt;
    const bool qInP = sq[0] == 0 && sq[1] == 0 && sq[2] == 0;
    const bool pInQ = sp[0] == 0 && sp[1] == 0 && sp[2] == 0;
    const bool coplanar = qInP || pInQ;
    const Vec3d& normal = qInP ? planeP.n : planeQ.n;

    if (shared == 2) {
        // Across a shared edge only a fold meets: the free corners on the same side of it.
        if (!coplanar) return std::nullopt;
        const Vec3d e = p[1] - p[0];
        const Vec3d ca = e.cross(p[2] - p[0]), cb = e.cross(q[2] - q[0]);
        if (ca.dot(cb) <= 0) return std::nullopt;
        return (p[0] + p[1]) * 0.5;
    }
    if (shared == 1) {
        if (coplanar) return coplanarCornersOverlap(p[0], p[1], p[2], q[1], q[2], normal);
        // Both meet the line where their planes cross in a segment from s; they intersect
        // beyond s when the segments go the same way.
        if (sq[1] * sq[2] > 0 || sp[1] * sp[2] > 0) return std::nullopt;
        auto far = [](const Vec3d t[3], const double d[3], const int s[3]) {
            if (s[1] == 0) return t[1];
            if (s[2] == 0) return t[2];
            return t[1] + (t[2] - t[1]) * (d[1] / (d[1] - d[2]));
        };
        const Vec3d u = far(p, dp, sp) - p[0], w = far(q, dq, sq) - p[0];
        if (u.length() <= tol || w.length() <= tol || u.dot(w) <= 0) return std::nullopt;
        // Two edges lying along each other touch without crossing (see the file comment).
        if (sp[1] * sp[2] == 0 && sq[1] * sq[2] == 0) return std::nullopt;
        return p[0] + (u.lengthSqr() < w.lengthSqr() ? u : w) * 0.5;
    }

    if (coplanar) return coplanarOverlap(p, q, normal, tol);
    Vec3d line = planeP.n.cross(planeQ.n);
    const double sine = line.length();
    if (!(sine > 0)) return coplanarOverlap(p, q, normal, tol);
    line /= sine;
    Vec3d sectionP[3], sectionQ[3];
    const int np = planeSection(p, dp, sp, sectionP);
    const int nq = planeSection(q, dq, sq, sectionQ);
    if (np == 0 || nq == 0) return std::nullopt;
    // Both sections lie on the planes' common line: compare them as intervals along it.
    auto interval = [&](const Vec3d* pts, int n, Vec3d& lo, Vec3d& hi, double& tlo, double& thi) {
        tlo = std::numeric_limits<double>::infinity();
        thi = -tlo;
        for (int i = 0; i < n; ++i) {
            const double t = line.dot(pts[i]);
            if (t < tlo) tlo = t, lo = pts[i];
            if (t > thi) thi = t, hi = pts[i];
        }
    };
    Vec3d loP, hiP, loQ, hiQ;
    double tloP, thiP, tloQ, thiQ;
    interval(sectionP, np, loP, hiP, tloP, thiP);
    interval(sectionQ, nq, loQ, hiQ, tloQ, thiQ);
    // Contact over a segment, across the inside of one of them (see the file comment).
    if (std::max(tloP, tloQ) > std::min(thiP, thiQ) - tol) return std::nullopt;
    auto crosses = [](const int sd[3]) {
        return std::max({sd[0], sd[1], sd[2]}) > 0 && std::min({sd[0], sd[1], sd[2]}) < 0;
    };
    if (!crosses(sp) && !crosses(sq)) return std::nullopt;
    const Vec3d& from = tloP > tloQ ? loP : loQ;
    const Vec3d& to = thiP < thiQ ? hiP : hiQ;
    return (from + to) * 0.5;
}

} // namespace

std::optional<Vec3d> trianglesIntersect(const Vec3d pa[3], const Index32 ia[3], const Vec3d pb[3],
                                        const Index32 ib[3], double tol)
{
    if (thinnerThan(pa, tol) || thinnerThan(pb, tol)) return std::nullopt;
    return meet(pa, ia, pb, ib, tol);
}

} // namespace internal

namespace {

/// One triangle of the soup, with the face it belongs to.
struct Triangle {
    std::array<Index32, 3> v;
    std::size_t face;
};

struct Box {
    openvdb::Vec3f lo{std::numeric_limits<float>::max()}, hi{-std::numeric_limits<float>::max()};
    void expand(const Box& b)
    {
        lo = openvdb::math::minComponent(lo, b.lo);
        hi = openvdb::math::maxComponent(hi, b.hi);
    }
    bool overlaps(const Box& b) const
    {
        return lo.x() <= b.hi.x() && b.lo.x() <= hi.x() && lo.y() <= b.hi.y() &&
               b.lo.y() <= hi.y() && lo.z() <= b.hi.z() && b.lo.z() <= hi.z();
    }
};

/// Bounding-volume hierarchy over triangle boxes: node 0 is the root; an inner node's
/// children are `first` and `first + 1`, a leaf holds order[first, first + count).
class BoxTree {
public:
    explicit BoxTree(const std::vector<Box>& boxes) : mBoxes(&boxes), mOrder(boxes.size())
    {
        std::iota(mOrder.begin(), mOrder.end(), std::uint32_t(0));
        mNodes.reserve(2 * boxes.size() / LeafSize + 2);
        mNodes.emplace_back();
        if (!boxes.empty()) build(0, 0, std::uint32_t(boxes.size()));
    }

    /// Calls @a visit(j) for every triangle j whose box overlaps @a query.
    template<typename Visit>
    void visitOverlaps(const Box& query, Visit&& visit) const
    {
        if (mOrder.empty()) return;
        std::uint32_t stack[128];
        int top = 0;
        stack[top++] = 0;
        while (top > 0) {
            const Node& node = mNodes[stack[--top]];
            if (!node.box.overlaps(query)) continue;
            if (node.count > 0) {
                for (std::uint32_t k = node.first; k < node.first + node.count; ++k)
                    if ((*mBoxes)[mOrder[k]].overlaps(query)) visit(mOrder[k]);
            } else {
                stack[top++] = node.first;
                stack[top++] = node.first + 1;
            }
        }
    }

private:
    static constexpr std::uint32_t LeafSize = 4;
    struct Node {
        Box box;
        std::uint32_t first = 0, count = 0; ///< count 0: inner node
    };

    /// Median split along the longest axis of the box centres: depth stays log2(n), so the
    /// fixed traversal stack cannot overflow.
    void build(std::uint32_t node, std::uint32_t begin, std::uint32_t end)
    {
        Box box, centres;
        for (std::uint32_t k = begin; k < end; ++k) {
            const Box& b = (*mBoxes)[mOrder[k]];
            box.expand(b);
            const openvdb::Vec3f c = (b.lo + b.hi) * 0.5f;
            centres.expand(Box{c, c});
        }
        mNodes[node].box = box;
        if (end - begin <= LeafSize) {
            mNodes[node].first = begin;
            mNodes[node].count = end - begin;
            return;
        }
        const openvdb::Vec3f extent = centres.hi - centres.lo;
        const int axis = extent.x() >= extent.y() && extent.x() >= extent.z() ? 0
                         : extent.y() >= extent.z()                           ? 1
                                                                              : 2;
        const std::uint32_t mid = begin + (end - begin) / 2;
        std::nth_element(mOrder.begin() + begin, mOrder.begin() + mid, mOrder.begin() + end,
                         [&](std::uint32_t a, std::uint32_t b) {
                             const Box &ba = (*mBoxes)[a], &bb = (*mBoxes)[b];
                             return ba.lo[axis] + ba.hi[axis] < bb.lo[axis] + bb.hi[axis];
                         });
        const std::uint32_t child = std::uint32_t(mNodes.size());
        mNodes[node].first = child;
        mNodes.emplace_back();
        mNodes.emplace_back();
        build(child, begin, mid);
        build(child + 1, mid, end);
    }

    const std::vector<Box>* mBoxes;
    std::vector<std::uint32_t> mOrder;
    std::vector<Node> mNodes;
};

constexpr std::size_t NoFace = std::numeric_limits<std::size_t>::max();

/// Parallel pass: for each triangle, the intersecting partner of a later face with the
/// smallest face number; the reduction keeps the smallest pair. Triangles are sorted by
/// face, and once a pair is known, triangles of later faces cannot improve on it and are
/// skipped (the shared bound only ever decreases, so the result does not depend on timing).
struct FirstCrossing {
    const std::vector<Triangle>* triangles;
    const std::vector<Box>* boxes;
    const std::vector<Vec3d>* points;
    const BoxTree* tree;
    double tol;
    std::atomic<std::size_t>* bound;

    std::size_t first = NoFace, second = NoFace;
    Vec3d point;

    FirstCrossing(const std::vector<Triangle>& t, const std::vector<Box>& b,
                  const std::vector<Vec3d>& p, const BoxTree& tr, double tolerance,
                  std::atomic<std::size_t>& firstBound)
        : triangles(&t), boxes(&b), points(&p), tree(&tr), tol(tolerance), bound(&firstBound)
    {
    }
    FirstCrossing(const FirstCrossing& o, tbb::split)
        : triangles(o.triangles), boxes(o.boxes), points(o.points), tree(o.tree), tol(o.tol),
          bound(o.bound)
    {
    }

    void operator()(const tbb::blocked_range<std::size_t>& range)
    {
        std::vector<std::uint32_t> candidates;
        for (std::size_t i = range.begin(); i != range.end(); ++i) {
            const Triangle& a = (*triangles)[i];
            if (a.face > bound->load(std::memory_order_relaxed)) return; // sorted by face
            candidates.clear();
            tree->visitOverlaps((*boxes)[i], [&](std::uint32_t j) {
                if ((*triangles)[j].face > a.face) candidates.push_back(j);
            });
            // Smallest face first: the first hit is this triangle's best.
            std::sort(candidates.begin(), candidates.end());
            const Vec3d pa[3] = {(*points)[a.v[0]], (*points)[a.v[1]], (*points)[a.v[2]]};
            for (std::uint32_t j : candidates) {
                const Triangle& b = (*triangles)[j];
                if (a.face == first && b.face >= second) break;
                const Vec3d pb[3] = {(*points)[b.v[0]], (*points)[b.v[1]], (*points)[b.v[2]]};
                // Thin triangles were left out when the list was made.
                const auto hit = internal::meet(pa, a.v.data(), pb, b.v.data(), tol);
                if (!hit) continue;
                if (a.face < first || (a.face == first && b.face < second)) {
                    first = a.face;
                    second = b.face;
                    point = *hit;
                    std::size_t known = bound->load();
                    while (first < known && !bound->compare_exchange_weak(known, first)) {
                    }
                }
                break;
            }
        }
    }

    void join(const FirstCrossing& o)
    {
        if (o.first < first || (o.first == first && o.second < second)) {
            first = o.first;
            second = o.second;
            point = o.point;
        }
    }
};

} // namespace

std::optional<SelfIntersection> findSelfIntersection(const PolygonSoup& soup)
{
    const bool fileFaces = soup.triangleFaces.size() == soup.triangles.size() &&
                           soup.quadFaces.size() == soup.quads.size();
    std::vector<Vec3d> points(soup.points.begin(), soup.points.end());
    openvdb::BBoxd bounds;
    for (const Vec3d& p : points) bounds.expand(p);
    const double tol = points.empty() ? 0 : 1e-12 * (bounds.max() - bounds.min()).length();

    std::vector<Triangle> triangles;
    triangles.reserve(soup.triangles.size() + 2 * soup.quads.size());
    auto add = [&](Index32 a, Index32 b, Index32 c, std::size_t face) {
        const Vec3d corners[3] = {points[a], points[b], points[c]};
        if (!internal::thinnerThan(corners, tol)) triangles.push_back({{a, b, c}, face});
    };
    for (std::size_t t = 0; t < soup.triangles.size(); ++t) {
        const auto& v = soup.triangles[t];
        add(v[0], v[1], v[2], fileFaces ? soup.triangleFaces[t] : t);
    }
    for (std::size_t k = 0; k < soup.quads.size(); ++k) {
        const auto& v = soup.quads[k];
        const std::size_t face = fileFaces ? soup.quadFaces[k] : soup.triangles.size() + k;
        add(v[0], v[1], v[2], face);
        add(v[0], v[2], v[3], face);
    }
    std::stable_sort(triangles.begin(), triangles.end(),
                     [](const Triangle& a, const Triangle& b) { return a.face < b.face; });

    // Boxes in float, rounded outward and grown by the tolerance so touching counts.
    std::vector<Box> boxes(triangles.size());
    for (std::size_t i = 0; i < triangles.size(); ++i) {
        Vec3d lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
        for (Index32 v : triangles[i].v) {
            lo = openvdb::math::minComponent(lo, points[v]);
            hi = openvdb::math::maxComponent(hi, points[v]);
        }
        for (int a = 0; a < 3; ++a) {
            boxes[i].lo[a] = std::nextafter(float(lo[a] - tol), -std::numeric_limits<float>::max());
            boxes[i].hi[a] = std::nextafter(float(hi[a] + tol), std::numeric_limits<float>::max());
        }
    }
    const BoxTree tree(boxes);

    std::atomic<std::size_t> bound(NoFace);
    FirstCrossing search(triangles, boxes, points, tree, tol, bound);
    tbb::parallel_reduce(tbb::blocked_range<std::size_t>(0, triangles.size(), 256), search);
    if (search.first == NoFace) return std::nullopt;
    return SelfIntersection{search.first, search.second, search.point};
}

} // namespace vdbmesh
