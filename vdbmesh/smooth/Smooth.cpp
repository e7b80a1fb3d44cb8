/// @file Smooth.cpp
/// @brief smoothHexMesh and smoothQuadMesh (Smooth.h): the element models the improvement
/// engine (LocalImprover.h) scores, and the driver that measures before and after.

#include "vdbmesh/smooth/Smooth.h"

#include "vdbmesh/core/ElementGeometry.h"
#include "vdbmesh/core/Error.h"
#include "vdbmesh/quality/Quality.h"
#include "vdbmesh/smooth/LocalImprover.h"

#include <sstream>

namespace vdbmesh {

namespace {

using namespace smooth::internal;

/// Verdict's threshold below which a squared length or determinant counts as zero.
constexpr double kTiny = 1e-30;
/// Energy of an inverted point in the shape energy: far above any condition number squared.
constexpr double kInvertedEnergy = 1e8;
/// Untangling pushes every scaled Jacobian above this: a squared hinge on the scaled (not the
/// plain) Jacobian, so an inverted sliver of a buffer layer weighs as much as a large hex.
constexpr double kUntangleAim = 0.25;

/// The last-resort untangler pushes every Jacobian (divided by the cube of the local size, 1
/// for a unit cube's corner) above this.
constexpr double kJacobianAim = 0.1;

inline double untangleEnergy(double scaled)
{
    const double gap = std::max(0.0, kUntangleAim - scaled);
    return gap * gap;
}

inline double jacobianUntangleEnergy(double normalized)
{
    const double gap = std::max(0.0, kJacobianAim - normalized);
    return gap * gap;
}

/// Adds one Verdict point of a hex (corner or centre) to @a ev: scaled Jacobian, Jacobian,
/// condition (corners only) and the energy of the mode.
/// @param jacobianScale  1 for corners, 1/64 for the centre (its axes are 4x edges)
inline void scoreHexPoint(const Vec3& a, const Vec3& b, const Vec3& c, double jacobianScale, bool corner,
                          const ScoreParams& p, LocalEval& ev, bool& inverted)
{
    const double det = tripleProduct(a, b, c);
    const double la = a.lengthSqr(), lb = b.lengthSqr(), lc = c.lengthSqr();
    const double scaled = (la > kTiny && lb > kTiny && lc > kTiny) ? det / std::sqrt(la * lb * lc) : -1.0;
    const double jac = det * jacobianScale;
    if (jac <= 0) inverted = true;
    ev.minScaled = std::min(ev.minScaled, scaled);
    const double normalized = jac / (p.size * p.size * p.size);
    ev.minJacobian = std::min(ev.minJacobian, normalized);
    double condition = kMetricUndefined;
    if (det > kTiny) {
        const double adj = a.cross(b).lengthSqr() + b.cross(c).lengthSqr() + c.cross(a).lengthSqr();
        condition = std::sqrt((la + lb + lc) * adj) / det / 3.0;
    }
    if (corner) ev.maxCondition = std::max(ev.maxCondition, condition);
    switch (p.mode) {
    case Mode::Untangle: ev.energy += untangleEnergy(scaled); break;
    case Mode::UntangleJacobian: ev.energy += jacobianUntangleEnergy(normalized); break;
    case Mode::Shape: ev.energy += det > kTiny ? condition * condition : kInvertedEnergy * (2.0 - scaled); break;
    case Mode::Worst:
        ev.energy += penalty(p.sharpness, scaled);
        if (corner) ev.energy += penalty(p.sharpness, det > kTiny ? p.conditionScale / condition : -1.0);
        break;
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

    template <typename PointAt>
    void score(size_t e, const PointAt& at, const ScoreParams& p, LocalEval& ev) const
    {
        bool inverted = false;
        scorePoints(e, 0xFF, true, at, p, ev, inverted);
        ev.inverted += inverted;
    }

    /// The Verdict points of hex @a e that move with its corner @a c (moving: the centre, c and
    /// its three edge neighbours) or that do not (the four others); @a inverted is or-ed.
    template <typename PointAt>
    void scorePart(size_t e, int c, bool moving, const PointAt& at, const ScoreParams& p, LocalEval& ev,
                   bool& inverted) const
    {
        unsigned mask = 1u << c;
        for (int k : kHexCornerNeighbours[c]) mask |= 1u << k;
        scorePoints(e, moving ? mask : ~mask & 0xFFu, moving, at, p, ev, inverted);
    }

    template <typename PointAt>
    void scorePoints(size_t e, unsigned corners, bool centre, const PointAt& at, const ScoreParams& p,
                     LocalEval& ev, bool& inverted) const
    {
        const Hex& h = (*hexes)[e];
        Vec3 x[8];
        for (int i = 0; i < 8; ++i) x[i] = at(h[i]);
        if (centre)
            scoreHexPoint((x[1] + x[2] + x[5] + x[6]) - (x[0] + x[3] + x[4] + x[7]),
                          (x[2] + x[3] + x[6] + x[7]) - (x[0] + x[1] + x[4] + x[5]),
                          (x[4] + x[5] + x[6] + x[7]) - (x[0] + x[1] + x[2] + x[3]), 1.0 / 64.0, false, p, ev,
                          inverted);
        for (int i = 0; i < 8; ++i) {
            if (!(corners >> i & 1u)) continue;
            const auto& n = kHexCornerNeighbours[i];
            scoreHexPoint(x[n[0]] - x[i], x[n[1]] - x[i], x[n[2]] - x[i], 1.0, true, p, ev, inverted);
        }
    }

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

    template <typename PointAt>
    void score(size_t e, const PointAt& at, const ScoreParams& p, LocalEval& ev) const
    {
        const Quad& q = (*quads)[e];
        Vec3 x[4];
        for (int i = 0; i < 4; ++i) x[i] = at(q[i]);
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
            const double normalized = area / (p.size * p.size);
            ev.minScaled = std::min(ev.minScaled, scaled);
            ev.minJacobian = std::min(ev.minJacobian, normalized);
            ev.maxCondition = std::max(ev.maxCondition, condition);
            switch (p.mode) {
            case Mode::Untangle: ev.energy += untangleEnergy(scaled); break;
            case Mode::UntangleJacobian: ev.energy += jacobianUntangleEnergy(normalized); break;
            case Mode::Shape:
                ev.energy += area > kTiny ? condition * condition : kInvertedEnergy * (2.0 - scaled);
                break;
            case Mode::Worst:
                ev.energy += penalty(p.sharpness, scaled);
                ev.energy += penalty(p.sharpness, area > kTiny ? p.conditionScale / condition : -1.0);
                break;
            }
        }
        if (inverted) ev.minScaled = std::min(ev.minScaled, -1.0);
        ev.inverted += inverted;
    }

    /// Every corner of a quad moves with each of its vertices (through the centre normal).
    template <typename PointAt>
    void scorePart(size_t e, int, bool moving, const PointAt& at, const ScoreParams& p, LocalEval& ev,
                   bool& inverted) const
    {
        if (!moving) return;
        LocalEval part;
        score(e, at, p, part);
        ev.minScaled = std::min(ev.minScaled, part.minScaled);
        ev.minJacobian = std::min(ev.minJacobian, part.minJacobian);
        ev.maxCondition = std::max(ev.maxCondition, part.maxCondition);
        ev.energy += part.energy;
        inverted = inverted || part.inverted > 0;
    }

    bool surfaceNormal(Index v, const std::vector<Vec3>& points, Vec3& n) const
    {
        return vertexNormal(v, vertexQuads, *quads, points, n);
    }
};

template <typename Element>
void checkIndices(const std::vector<Element>& elements, size_t n, const char* what)
{
    for (const Element& e : elements)
        for (Index v : e)
            if (v >= n)
                throw InputError("mesh", std::string("a ") + what + " refers to vertex " + std::to_string(v) +
                                             " of " + std::to_string(n) + " (corrupt mesh)");
}

std::string kindCounts(const std::vector<Kind>& kind)
{
    size_t c[4] = {0, 0, 0, 0};
    for (Kind k : kind) ++c[int(k)];
    std::ostringstream os;
    os << "vertices: " << c[0] << " free, " << c[1] << " on a surface, " << c[2] << " on a sharp edge, " << c[3]
       << " fixed";
    return os.str();
}

/// The passes both meshes share, with the report before and after.
template <typename MeshT, typename Model>
void runSmoothing(MeshT& mesh, const Model& model, std::vector<Kind> kind, std::vector<int> tag,
                  Adjacency feature, std::vector<char> weak, const SurfaceProjector& project,
                  const SmoothOptions& options, SmoothReport& r)
{
    r = SmoothReport{};
    StageClock clock(&r.times);
    const QualityReport before = measureQuality(mesh, Convention::Verdict);
    r.invertedBefore = before.inverted;
    r.minScaledJacobianBefore = before.metrics[int(Metric::ScaledJacobian)].worst;
    r.maxConditionBefore = before.metrics[int(Metric::Condition)].worst;
    r.notes.push_back(kindCounts(kind));
    const std::vector<Vec3> input = mesh.points; // restored if the passes made things worse

    Improver<Model> improver(model, mesh.points, std::move(kind), std::move(tag), std::move(feature), project,
                             options);
    r.notes.push_back(std::to_string(improver.colours()) + " vertex colours");
    improver.setWeakFeatures(std::move(weak));
    improver.setTimes(&r.times);
    clock.mark("measure and colour");
    if (options.untangle) {
        size_t freed = 0, away = 0;
        r.untanglePasses = improver.untangle(options.untanglePasses, r.moves, &freed, &away);
        if (freed)
            r.notes.push_back("untangling: " + std::to_string(freed) +
                              " boundary vertices of inverted elements left their feature or surface");
        if (away)
            r.notes.push_back("untangling: " + std::to_string(away) +
                              " of them stay off their surface (projecting back would invert an element)");
        clock.mark("untangle");
    }
    if (options.moveBoundary) {
        const size_t settled = improver.settleOnSurface();
        if (settled)
            r.notes.push_back(std::to_string(settled) + " boundary vertices moved (toward) onto their surface");
        clock.mark("settle");
    }

    if (options.optimize) {
        size_t relaxed = 0;
        r.passes = improver.optimize(options.iterations, options.worstPasses, r.moves, &relaxed);
        if (relaxed)
            r.notes.push_back("optimization: " + std::to_string(relaxed) +
                              " feature vertices of elements under scaled Jacobian " +
                              std::to_string(options.featureFloor) + " (weak features: " +
                              std::to_string(std::max(options.featureFloor, options.targetScaledJacobian)) +
                              ") slid on their surface");
        r.tethered = improver.tethered();
        if (r.tethered)
            r.notes.push_back("optimization: " + std::to_string(r.tethered) +
                              " boundary vertices of elements under scaled Jacobian " +
                              std::to_string(options.targetScaledJacobian) + " (at weak features, or under " +
                              std::to_string(options.featureFloor) + ") left their surface by up to " +
                              std::to_string(options.surfaceTether) + " of the local size");
    }

    clock = StageClock(&r.times); // optimize() timed its own phases
    QualityReport after = measureQuality(mesh, Convention::Verdict);
    // The guarantee: never more inverted elements, never a lower worst scaled Jacobian. Every
    // kept move checks its own elements, so this only trips on what a local check cannot see
    // (elements measured differently by measureQuality); then the input stands.
    if (after.inverted > before.inverted ||
        after.metrics[int(Metric::ScaledJacobian)].worst < r.minScaledJacobianBefore) {
        mesh.points = input;
        after = before;
        r.notes.push_back("WARNING: smoothing would have left more inverted elements or a lower worst scaled "
                          "Jacobian; the input points are kept");
    }
    r.invertedAfter = after.inverted;
    r.minScaledJacobianAfter = after.metrics[int(Metric::ScaledJacobian)].worst;
    r.maxConditionAfter = after.metrics[int(Metric::Condition)].worst;
    clock.mark("measure");
    if (r.invertedAfter)
        r.notes.push_back("WARNING: " + std::to_string(r.invertedAfter) +
                          " element(s) still inverted: their vertices are fixed, or no move of one vertex "
                          "at a time repairs them");
}

} // namespace

void smoothHexMesh(HexMesh& mesh, const SurfaceProjector& project, const SmoothOptions& options,
                   SmoothReport* report)
{
    SmoothReport local;
    SmoothReport& r = report ? *report : local;
    const size_t n = mesh.points.size();
    checkIndices(mesh.hexes, n, "hex");
    checkIndices(mesh.boundary, n, "boundary quad");

    std::vector<Kind> kind;
    std::vector<int> tag;
    Adjacency feature;
    std::vector<char> weak;
    classifyVertices(n, mesh.boundary, mesh.boundaryTags, mesh.points, mesh.pointData,
                     bool(project) && options.moveBoundary, /*interiorFree=*/true, kind, tag, feature, weak);
    HexModel model{&mesh.hexes, &mesh.boundary, incidentElements(mesh.boundary, n)};
    runSmoothing(mesh, model, std::move(kind), std::move(tag), std::move(feature), std::move(weak), project, options,
                 r);
}

void smoothQuadMesh(QuadMesh& mesh, const SurfaceProjector& project, const SmoothOptions& options,
                    SmoothReport* report)
{
    SmoothReport local;
    SmoothReport& r = report ? *report : local;
    const size_t n = mesh.points.size();
    checkIndices(mesh.quads, n, "quad");

    std::vector<Kind> kind;
    std::vector<int> tag;
    Adjacency feature;
    std::vector<char> weak;
    classifyVertices(n, mesh.quads, mesh.tags, mesh.points, mesh.pointData,
                     bool(project) && options.moveBoundary, /*interiorFree=*/false, kind, tag, feature, weak);
    QuadModel model{&mesh.quads, {}, incidentElements(mesh.quads, n)};
    // The tether answers a bound of hex corners on a bent fan of boundary quads; a quad
    // surface has no such corners, and its vertices stay on the surface.
    SmoothOptions quadOptions = options;
    quadOptions.surfaceTether = 0;
    model.reference.reserve(mesh.quads.size());
    for (const Quad& q : mesh.quads)
        model.reference.push_back((mesh.points[q[2]] - mesh.points[q[0]]).cross(mesh.points[q[3]] - mesh.points[q[1]]));
    runSmoothing(mesh, model, std::move(kind), std::move(tag), std::move(feature), std::move(weak), project,
                 quadOptions, r);
}

} // namespace vdbmesh
