/// @file ElementModels.h
/// @brief What the improvement engine (LocalImprover.h) scores: hexes at Verdict's 9 points,
/// quads at their 4 corners, with the parts that move with one vertex and (hexes) the exact
/// gradient of the energy. Internal to vdbmesh/smooth.
#pragma once

#include "vdbmesh/core/ElementGeometry.h"
#include "vdbmesh/smooth/LocalImprover.h"
#include "vdbmesh/smooth/PointEnergy.h"
#include "vdbmesh/smooth/PointKernel.h"

#include <algorithm>
#include <array>
#include <limits>
#include <vector>

namespace vdbmesh {
namespace smooth {
namespace internal {

/// Per hex corner c: the corners whose Verdict points move with it (c and its edge neighbours).
constexpr std::array<unsigned, 8> kMovingCorners = [] {
    std::array<unsigned, 8> masks{};
    for (int c = 0; c < 8; ++c) {
        masks[c] = 1u << c;
        for (int k : kHexCornerNeighbours[c]) masks[c] |= 1u << k;
    }
    return masks;
}();

/// Model::energyAndGradient of elements @a ids[0 .. count) one by one, into @a out.
template <typename Model>
void energiesOneByOne(const Model& model, const Index* ids, size_t count, const std::vector<Vec3>& points,
                      const ScoreParams& p, const ElementEnergies& out)
{
    auto at = [&](Index u) -> const Vec3& { return points[u]; };
    for (size_t i = 0; i < count; ++i) {
        LocalEval ev;
        Vec3 x[Model::kCorners];
        model.pointsOf(ids[i], at, x);
        bool folded = false;
        model.energyAndGradient(ids[i], x, p, ev, folded, out.gradients + i * Model::kCorners);
        out.energy[i] = ev.energy;
        out.inverted[i] = folded || ev.inverted > 0;
        out.scaled[i] = ev.minScaled;
        out.condition[i] = ev.maxCondition;
    }
}

/// Hexes scored at Verdict's 9 points (8 corners and the centre).
struct HexModel {
    const std::vector<Hex>* hexes;
    const std::vector<Quad>* boundary;
    Adjacency vertexQuads; ///< vertex -> boundary quads, for the surface normal

    const std::vector<Hex>& elements() const { return *hexes; }

    template <typename F> void forEachEdge(const Hex& h, F&& f) const
    {
        for (const auto& e : kHexEdges) f(h[e[0]], h[e[1]]);
    }

    /// Per corner, its three edges (hexCornerEdges); only the corners asked for are filled.
    using CornerEdges = std::array<std::array<Vec3, 3>, 8>;

    /// Nodes per element: the engine keeps this many points per incident element.
    static constexpr int kCorners = 8;
    /// Verdict points that move with one corner (the centre, the corner, its three neighbours).
    static constexpr size_t kMovingPoints = 5;

    /// The points of hex @a e, in its local corner order.
    template <typename PointAt> void pointsOf(size_t e, const PointAt& at, Vec3* x) const
    {
        const Hex& h = (*hexes)[e];
        for (int i = 0; i < 8; ++i) x[i] = at(h[i]);
    }

    template <typename PointAt>
    void score(size_t e, const PointAt& at, const ScoreParams& p, LocalEval& ev) const
    {
        Vec3 x[8];
        pointsOf(e, at, x);
        bool inverted = false;
        scorePoints(x, 0xFF, true, p, ev, inverted);
        ev.inverted += inverted;
    }

    /// The Verdict points of hex @a e that move with its corner @a c (moving: the centre, c and
    /// its three edge neighbours) or that do not (the four others); @a inverted is or-ed.
    template <typename PointAt>
    void scorePart(size_t e, int c, bool moving, const PointAt& at, const ScoreParams& p, LocalEval& ev,
                   bool& inverted) const
    {
        Vec3 x[8];
        pointsOf(e, at, x);
        scorePartOf(e, x, c, moving, p, ev, inverted);
    }

    /// scorePart on the hex's points @a x (pointsOf): the engine keeps them per visit.
    void scorePartOf(size_t, const Vec3* x, int c, bool moving, const ScoreParams& p, LocalEval& ev,
                     bool& inverted) const
    {
        const unsigned mask = kMovingCorners[c];
        scorePoints(x, moving ? mask : ~mask & 0xFFu, moving, p, ev, inverted);
    }

    /// Whether hex @a x is inverted at a Verdict point that does not move with its corner @a c
    /// (scorePartOf's flag for the fixed part, from the four Jacobians alone).
    static bool fixedPartInverted(const Vec3* x, int c)
    {
        const unsigned fixed = ~kMovingCorners[c] & 0xFFu;
        for (int i = 0; i < 8; ++i) {
            if (!(fixed >> i & 1u)) continue;
            const auto e = hexCornerEdges(x, i);
            if (tripleProduct(e[0], e[1], e[2]) <= 0) return true;
        }
        return false;
    }

    /// The hot kernel of the smoother (with gradientPartOf): flattened, so that its small
    /// geometry helpers are inlined here even where the engine's large loops exhaust the inliner.
    /// @a axes, @a edges: if given, the centre's axes and the scored corners' edges, kept for
    /// movingGradient.
    [[gnu::flatten]] void scorePoints(const Vec3* x, unsigned corners, bool centre, const ScoreParams& p,
                                      LocalEval& ev, bool& inverted, std::array<Vec3, 3>* axes = nullptr,
                                      CornerEdges* edges = nullptr, unsigned* cutOff = nullptr) const
    {
        bool cut = false;
        if (cutOff) *cutOff = 0;
        if (centre) {
            const auto a = hexCentreAxes(x);
            if (axes) *axes = a;
            scoreHexPoint(a[0], a[1], a[2], 1.0 / 64.0, false, p, ev, inverted, cutOff ? &cut : nullptr);
            if (cut) *cutOff |= 1u << 8;
        }
        for (int i = 0; i < 8; ++i) {
            if (!(corners >> i & 1u)) continue;
            const auto e = hexCornerEdges(x, i);
            if (edges) (*edges)[i] = e;
            scoreHexPoint(e[0], e[1], e[2], 1.0, true, p, ev, inverted, cutOff ? &cut : nullptr);
            if (cut) *cutOff |= 1u << i;
        }
    }

    /// The energy's derivatives are exact (PointEnergy.h).
    static constexpr bool kExactGradient = true;

    /// Optimization passes score the moving points through MovingPoints (setMovingPoints).
    static constexpr bool kPointKernel = true;

    /// Sets points @a first.. of @a out to the Verdict points of hex @a x that move with its
    /// corner @a m (kMovingPoints of them), in scorePoints' order (the centre, then the corners
    /// by index), each as axes affine in the corner's position: the centre's axes hold it with
    /// sign +1 on their far faces, -1 on the near ones; corner m's edges start at it (-1); a
    /// neighbour's edge toward it ends there (+1).
    static void setMovingPoints(const Vec3* x, int m, MovingPoints& out, size_t first)
    {
        Vec3 base[3];
        double sign[3];
        Vec3 without[8];
        for (int i = 0; i < 8; ++i) without[i] = i == m ? Vec3(0.0) : x[i];
        const auto centre = hexCentreAxes(without);
        for (int k = 0; k < 3; ++k) {
            base[k] = centre[k];
            sign[k] = kOnFarFace[m][k] ? 1.0 : -1.0;
        }
        out.set(first++, base, sign, false);
        const unsigned mask = kMovingCorners[m];
        for (int i = 0; i < 8; ++i) {
            if (!(mask >> i & 1u)) continue;
            const auto& n = kHexCornerNeighbours[i];
            for (int k = 0; k < 3; ++k) {
                if (i == m) {
                    base[k] = x[n[k]];
                    sign[k] = -1.0;
                } else if (n[k] == m) {
                    base[k] = -x[i];
                    sign[k] = 1.0;
                } else {
                    base[k] = x[n[k]] - x[i];
                    sign[k] = 0.0;
                }
            }
            out.set(first++, base, sign, true);
        }
    }

    /// d energy / d x of the Verdict points of hex @a e that move with its corner @a m (the
    /// centre, m and m's three edge neighbours).
    template <typename PointAt>
    Vec3 gradientPart(size_t e, int m, const PointAt& at, const ScoreParams& p) const
    {
        Vec3 x[8];
        pointsOf(e, at, x);
        return gradientPartOf(e, m, x, p);
    }

    /// gradientPart on the hex's points @a x (pointsOf).
    [[gnu::flatten]] Vec3 gradientPartOf(size_t, int m, const Vec3* x, const ScoreParams& p) const
    {
        CornerEdges edges;
        edges[m] = hexCornerEdges(x, m);
        for (int i : kHexCornerNeighbours[m]) edges[i] = hexCornerEdges(x, i);
        return movingGradient(m, hexCentreAxes(x), edges, p);
    }

    /// scorePartOf(moving) and gradientPartOf together, on axes worked out once: the same
    /// sums in the same order as the two calls, so the same bits. The smoother's first descent
    /// step needs both at the vertex's own position.
    [[gnu::flatten]] Vec3 scoreAndGradientPartOf(const Vec3* x, int m, const ScoreParams& p, LocalEval& ev,
                                                 bool& inverted) const
    {
        std::array<Vec3, 3> axes;
        CornerEdges edges;
        scorePoints(x, kMovingCorners[m], true, p, ev, inverted, &axes, &edges);
        return movingGradient(m, axes, edges, p);
    }

    /// The gradient of the moving points' energy with respect to corner @a m, from the centre's
    /// @a axes and the edges of m and its three neighbours.
    static Vec3 movingGradient(int m, const std::array<Vec3, 3>& axes, const CornerEdges& edges, const ScoreParams& p)
    {
        Vec3 d[3];
        // The centre's axes are sums of opposite faces: corner m counts + on the far ones.
        hexPointEnergyGradient(axes[0], axes[1], axes[2], 1.0 / 64.0, false, p, 0x7u, d);
        Vec3 g(0.0);
        for (int k = 0; k < 3; ++k) g += kOnFarFace[m][k] ? d[k] : -d[k];
        // Corner m moves all three of its axes; each edge neighbour, the one axis toward m.
        const auto& own = edges[m];
        hexPointEnergyGradient(own[0], own[1], own[2], 1.0, true, p, 0x7u, d);
        g -= d[0] + d[1] + d[2];
        for (int i : kHexCornerNeighbours[m]) {
            const auto& n = kHexCornerNeighbours[i];
            const int k = n[0] == m ? 0 : n[1] == m ? 1 : 2;
            hexPointEnergyGradient(edges[i][0], edges[i][1], edges[i][2], 1.0, true, p, 1u << k, d);
            g += d[k];
        }
        return g;
    }

    /// The energy of hex @a x at all 9 Verdict points (scorePoints, into @a ev) and its gradient
    /// @a g with respect to each of the 8 corners: each point's axis derivatives spread onto the
    /// corners its axes are made of. The patch descent (WorstPatches.h) moves many corners at once.
    [[gnu::flatten]] void energyAndGradient(size_t, const Vec3* x, const ScoreParams& p, LocalEval& ev,
                                            bool& inverted, Vec3 g[8]) const
    {
        std::array<Vec3, 3> axes;
        CornerEdges edges;
        const double before = ev.energy;
        unsigned cutOff = 0; // points whose terms are all cut off (Mode::Worst): zero gradient
        scorePoints(x, 0xFFu, true, p, ev, inverted, &axes, &edges, &cutOff);
        for (int i = 0; i < 8; ++i) g[i] = Vec3(0.0);
        // All its terms cut off (ScoreParams::cutoff): the hex far above a patch's worst.
        if (ev.energy == before) return;
        Vec3 d[3];
        if (!(cutOff >> 8 & 1u)) {
            hexPointEnergyGradient(axes[0], axes[1], axes[2], 1.0 / 64.0, false, p, 0x7u, d);
            for (int i = 0; i < 8; ++i)
                for (int k = 0; k < 3; ++k) g[i] += kOnFarFace[i][k] ? d[k] : -d[k];
        }
        for (int i = 0; i < 8; ++i) {
            if (cutOff >> i & 1u) continue;
            const auto& e = edges[i];
            hexPointEnergyGradient(e[0], e[1], e[2], 1.0, true, p, 0x7u, d);
            const auto& n = kHexCornerNeighbours[i];
            for (int k = 0; k < 3; ++k) {
                g[n[k]] += d[k];
                g[i] -= d[k];
            }
        }
    }

    /// The scores of elements element(0 .. count - 1) at @a points, as score() gives them:
    /// emit(e, worst scaled Jacobian, worst condition number, inverted), in order, through the
    /// vectorized kernel (HexBatch, the same bits).
    template <typename ElementAt, typename Emit>
    void measureElements(size_t count, const ElementAt& element, const std::vector<Vec3>& points,
                         const Emit& emit) const
    {
        HexBatch& batch = threadBatch();
        batch.setEnergy(0.0, 1.0, 0.0, std::numeric_limits<double>::infinity());
        inBatches(count, element, points, batch, [&](size_t first, size_t n) {
            batch.measure(n);
            for (size_t i = 0; i < n; ++i)
                emit(element(first + i), batch.scaled(i), batch.condition(i), batch.inverted(i));
        });
    }

    /// This thread's batch (measureElements, energiesAndGradients).
    static HexBatch& threadBatch();

    /// Loads the corners of hexes element(first .. first + n - 1) into @a batch and calls
    /// score(first, n), for each run of at most HexBatch::kSize of the @a count hexes.
    template <typename ElementAt, typename Score>
    void inBatches(size_t count, const ElementAt& element, const std::vector<Vec3>& points, HexBatch& batch,
                   const Score& score) const
    {
        for (size_t first = 0; first < count; first += HexBatch::kSize) {
            const size_t n = std::min(HexBatch::kSize, count - first);
            for (size_t i = 0; i < n; ++i) {
                const Hex& h = (*hexes)[element(first + i)];
                const Vec3 x[8] = {points[h[0]], points[h[1]], points[h[2]], points[h[3]],
                                   points[h[4]], points[h[5]], points[h[6]], points[h[7]]};
                batch.set(i, x);
            }
            score(first, n);
        }
    }

    /// energyAndGradient of hexes @a ids[0 .. count) at @a points, into @a out; in Mode::Worst
    /// (the patch descent's) all their Verdict points at once through the vectorized kernel
    /// (HexBatch: the same formulas, its own exp, so within round-off of the scalar model).
    void energiesAndGradients(const Index* ids, size_t count, const std::vector<Vec3>& points,
                              const ScoreParams& p, const ElementEnergies& out) const;

    bool surfaceNormal(Index v, const std::vector<Vec3>& points, Vec3& n) const
    {
        return vertexNormal(v, vertexQuads, *boundary, points, n);
    }
};

/// Quads scored at their 4 corners, signed by the centre normal (Verdict); a quad whose centre
/// normal turns against its normal before smoothing counts as inverted.
struct QuadModel {
    const std::vector<Quad>* quads;
    std::vector<Vec3> reference; ///< per quad: centre normal before smoothing
    Adjacency vertexQuads;

    const std::vector<Quad>& elements() const { return *quads; }

    template <typename F> void forEachEdge(const Quad& q, F&& f) const
    {
        for (int c = 0; c < 4; ++c) f(q[c], q[(c + 1) % 4]);
    }

    static constexpr int kCorners = 4;
    static constexpr size_t kMovingPoints = 4; ///< all corners move with each vertex

    template <typename PointAt> void pointsOf(size_t e, const PointAt& at, Vec3* x) const
    {
        const Quad& q = (*quads)[e];
        for (int i = 0; i < 4; ++i) x[i] = at(q[i]);
    }

    template <typename PointAt>
    void score(size_t e, const PointAt& at, const ScoreParams& p, LocalEval& ev) const
    {
        Vec3 x[4];
        pointsOf(e, at, x);
        scorePointsOf(e, x, p, ev);
    }

    /// The cosine between the quad's centre normal @a n (unit; @a length before normalizing)
    /// and its reference: the worst-first energy weighs it as a quality, so a quad that turns
    /// over (inverted at cosine 0) meets a barrier the corners' own measures, taken against the
    /// centre normal itself, do not raise. Without it the patch descent on the depth-1 MRI quads
    /// stalled on a quad's inversion boundary (steps of 1e-10; 0.288, now 0.301); on smooth
    /// shapes, whose quads turn little, nothing changed.
    double turnQuality(size_t e, const Vec3& n, double length) const
    {
        const double r = reference[e].length();
        return length > 0 && r > 0 ? n.dot(reference[e]) / r : -1.0;
    }

    /// score on the quad's points @a x (pointsOf).
    void scorePointsOf(size_t e, const Vec3* x, const ScoreParams& p, LocalEval& ev) const
    {
        Vec3 n = (x[2] - x[0]).cross(x[3] - x[1]);
        const double nl = n.length();
        bool inverted = !(nl > 0) || n.dot(reference[e]) <= 0;
        if (nl > 0) n /= nl;
        for (int i = 0; i < 4; ++i) {
            const Vec3 a = x[(i + 1) % 4] - x[i], b = x[(i + 3) % 4] - x[i];
            const double area = n.dot(a.cross(b));
            const double la = a.lengthSqr(), lb = b.lengthSqr();
            double scaled = (la > kTiny && lb > kTiny) ? area / std::sqrt(la * lb) : -1.0;
            if (area <= 0) inverted = true;
            const double condition = area > kTiny ? (la + lb) / (2.0 * area) : kMetricUndefined;
            ev.minScaled = std::min(ev.minScaled, scaled);
            ev.maxCondition = std::max(ev.maxCondition, condition);
            switch (p.mode) {
            case Mode::Untangle: ev.energy += untangleEnergy(scaled); break;
            case Mode::UntangleJacobian: ev.energy += jacobianUntangleEnergy(area / (p.size * p.size)); break;
            case Mode::Shape:
                ev.energy += area > kTiny ? condition * condition : kInvertedEnergy * (2.0 - scaled);
                break;
            case Mode::Worst:
                ev.energy += penalty(p, scaled);
                ev.energy += penalty(p, area > kTiny ? p.conditionScale / condition : -1.0);
                if (i == 0) ev.energy += penalty(p, turnQuality(e, n, nl));
                break;
            }
        }
        if (inverted) ev.minScaled = std::min(ev.minScaled, -1.0);
        ev.inverted += inverted;
    }

    /// Every corner of a quad moves with each of its vertices (through the centre normal).
    template <typename PointAt>
    void scorePart(size_t e, int c, bool moving, const PointAt& at, const ScoreParams& p, LocalEval& ev,
                   bool& inverted) const
    {
        Vec3 x[4];
        pointsOf(e, at, x);
        scorePartOf(e, x, c, moving, p, ev, inverted);
    }

    /// No point of a quad stays put when one of its vertices moves.
    static bool fixedPartInverted(const Vec3*, int) { return false; }

    void scorePartOf(size_t e, const Vec3* x, int, bool moving, const ScoreParams& p, LocalEval& ev,
                     bool& inverted) const
    {
        if (!moving) return;
        scoreInto(e, x, p, ev, inverted);
    }

    /// scorePointsOf into @a ev, its inversion into @a inverted; returns the quad's energy.
    double scoreInto(size_t e, const Vec3* x, const ScoreParams& p, LocalEval& ev, bool& inverted) const
    {
        LocalEval part;
        scorePointsOf(e, x, p, part);
        ev.minScaled = std::min(ev.minScaled, part.minScaled);
        ev.maxCondition = std::max(ev.maxCondition, part.maxCondition);
        ev.energy += part.energy;
        inverted = inverted || part.inverted > 0;
        return part.energy;
    }

    /// The worst-first energy (Mode::Worst) of quad @a e at points @a x and its exact
    /// gradient per corner, through the centre normal too (the patch descent of
    /// WorstPatches.h follows it); @a ev and @a inverted as scorePointsOf.
    void energyAndGradient(size_t e, const Vec3* x, const ScoreParams& p, LocalEval& ev, bool& inverted,
                           Vec3 g[4]) const
    {
        const double energy = scoreInto(e, x, p, ev, inverted);
        for (int i = 0; i < 4; ++i) g[i] = Vec3(0.0);
        if (energy == 0) return; // all its terms cut off (ScoreParams::cutoff)
        const Vec3 u = x[2] - x[0], w = x[3] - x[1];
        Vec3 n = u.cross(w);
        const double nl = n.length();
        if (!(nl > 0)) return;
        n /= nl;
        // Each corner's energy depends on its two edges a, b and, through its signed area
        // n.(a x b), on the normal: d area = da.(b x n) + db.(n x a) + (P (a x b) / |N|).dN,
        // P the projection off n, N = u x w, dN = du x w + u x dw.
        Vec3 normalPart(0.0); // sum over corners of dE/d area * P (a x b) / |N|
        for (int i = 0; i < 4; ++i) {
            const int next = (i + 1) % 4, previous = (i + 3) % 4;
            const Vec3 a = x[next] - x[i], b = x[previous] - x[i];
            const Vec3 c = a.cross(b);
            const double area = n.dot(c);
            const double la = a.lengthSqr(), lb = b.lengthSqr();
            double byArea = 0, byLa = 0, byLb = 0; // dE / d area, d la, d lb
            if (la > kTiny && lb > kTiny) {
                const double root = std::sqrt(la * lb), scaled = area / root;
                if (const double dq = penaltySlope(p, scaled)) {
                    byArea += dq / root;
                    byLa -= dq * 0.5 * scaled / la;
                    byLb -= dq * 0.5 * scaled / lb;
                }
            }
            if (area > kTiny) {
                const double sum = la + lb, q = p.conditionScale * 2.0 * area / sum;
                if (const double dq = penaltySlope(p, q)) {
                    byArea += dq * p.conditionScale * 2.0 / sum;
                    byLa -= dq * q / sum;
                    byLb -= dq * q / sum;
                }
            }
            const Vec3 da = b.cross(n) * byArea + a * (2.0 * byLa);
            const Vec3 db = n.cross(a) * byArea + b * (2.0 * byLb);
            g[next] += da;
            g[previous] += db;
            g[i] -= da + db;
            normalPart += (c - n * area) * (byArea / nl);
        }
        {
            const double r = reference[e].length();
            if (r > 0) {
                const Vec3 ref = reference[e] / r;
                const double cosine = n.dot(ref);
                if (const double dq = penaltySlope(p, cosine)) normalPart += (ref - n * cosine) * (dq / nl);
            }
        }
        const Vec3 du = w.cross(normalPart), dw = normalPart.cross(u);
        g[2] += du;
        g[0] -= du;
        g[3] += dw;
        g[1] -= dw;
    }

    /// The corners' normal makes exact derivatives of every mode long: the per-vertex engine
    /// takes differences (energyAndGradient above is exact for Mode::Worst, the patch descent's).
    static constexpr bool kExactGradient = false;
    static constexpr bool kPointKernel = false;
    template <typename PointAt> Vec3 gradientPart(size_t, int, const PointAt&, const ScoreParams&) const
    {
        return Vec3(0.0);
    }
    Vec3 gradientPartOf(size_t, int, const Vec3*, const ScoreParams&) const { return Vec3(0.0); }

    void energiesAndGradients(const Index* ids, size_t count, const std::vector<Vec3>& points,
                              const ScoreParams& p, const ElementEnergies& out) const
    {
        energiesOneByOne(*this, ids, count, points, p, out);
    }

    /// As HexModel::measureElements, one quad at a time.
    template <typename ElementAt, typename Emit>
    void measureElements(size_t count, const ElementAt& element, const std::vector<Vec3>& points,
                         const Emit& emit) const
    {
        auto at = [&](Index u) -> const Vec3& { return points[u]; };
        for (size_t i = 0; i < count; ++i) {
            const size_t e = element(i);
            LocalEval ev;
            score(e, at, ScoreParams{}, ev);
            emit(e, ev.minScaled, ev.maxCondition, ev.inverted > 0);
        }
    }

    bool surfaceNormal(Index v, const std::vector<Vec3>& points, Vec3& n) const
    {
        return vertexNormal(v, vertexQuads, *quads, points, n);
    }
};

} // namespace internal
} // namespace smooth
} // namespace vdbmesh
