/// @file LocalImprover.h
/// @brief The vertex-by-vertex improvement engine behind smoothHexMesh and smoothQuadMesh:
/// vertex kinds (free, on a surface, on a sharp edge, fixed), the greedy colouring, the
/// untangling and optimization passes. Internal to vdbmesh/smooth.
///
/// An element model (HexModel, QuadModel) measures one element at given positions; the engine
/// only moves one vertex at a time and compares the incident elements before and after.
#pragma once

#include "vdbmesh/core/StageTimes.h"
#include "vdbmesh/quality/Quality.h"
#include "vdbmesh/smooth/PointKernel.h"
#include "vdbmesh/smooth/Smooth.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace vdbmesh {
namespace smooth {
namespace internal {

/// How a vertex may move.
enum class Kind : std::uint8_t {
    Free,    ///< interior: anywhere
    Surface, ///< in the tangent plane of its surface, then projected onto it
    Edge,    ///< along the line of its two neighbouring feature vertices, then projected
    Fixed    ///< not at all (corners, vertices on two surfaces, no projector)
};

/// A compressed list of lists (vertex -> incident items).
struct Adjacency {
    std::vector<size_t> offsets{0};
    std::vector<Index> items;

    size_t count(size_t v) const { return offsets[v + 1] - offsets[v]; }
    const Index* begin(size_t v) const { return items.data() + offsets[v]; }
    const Index* end(size_t v) const { return items.data() + offsets[v + 1]; }
};

/// vertex -> the elements (of @a nodes nodes each) that use it, in element order.
template <typename Element>
Adjacency incidentElements(const std::vector<Element>& elements, size_t vertexCount)
{
    Adjacency a;
    a.offsets.assign(vertexCount + 1, 0);
    for (const Element& e : elements)
        for (Index v : e) ++a.offsets[v + 1];
    for (size_t v = 0; v < vertexCount; ++v) a.offsets[v + 1] += a.offsets[v];
    a.items.resize(a.offsets.back());
    std::vector<size_t> fill(a.offsets.begin(), a.offsets.end() - 1);
    for (size_t e = 0; e < elements.size(); ++e)
        for (Index v : elements[e]) a.items[fill[v]++] = Index(e);
    return a;
}

/// Quality of the elements around one vertex position.
struct LocalEval {
    double minScaled = std::numeric_limits<double>::max(); ///< scaled Jacobian, Verdict points
    double maxCondition = 0;                               ///< kMetricUndefined if a corner is flat
    int inverted = 0;                                      ///< elements with a Jacobian <= 0
    double energy = 0;                                     ///< sum of exp(-sharpness q)
};

/// Where a model's energiesAndGradients (its energyAndGradient for a list of elements) writes,
/// per element of the list; @a gradients per element and corner.
struct ElementEnergies {
    double* energy;
    char* inverted;    ///< an inverted point, or (quads) folded over its reference normal
    double* scaled;    ///< the worst Verdict point's scaled Jacobian
    double* condition; ///< the worst corner's condition number
    Vec3* gradients;
};

/// What a pass minimizes: untangling, the smooth minimum of the normalized Jacobians; shaping,
/// the sum of squared condition numbers (all corners toward the ideal cube); worst, the smooth
/// minimum of scaled Jacobians and scaled inverse condition numbers (the worst corner first).
/// UntangleJacobian: a squared hinge on the Jacobians (divided by h^3) at the Verdict points;
/// each is affine in any one vertex, so the energy is convex in the moving vertex and a
/// descent cannot stall in a local minimum of that vertex (the last-resort untangling stage).
enum class Mode { Untangle, UntangleJacobian, Shape, Worst };

/// What an element model needs to score its corners.
struct ScoreParams {
    Mode mode = Mode::Shape;
    double sharpness = 30.0;
    double conditionScale = 1.8; ///< q = conditionScale / kappa next to the scaled Jacobian
    double size = 1.0;           ///< local size h: Jacobians are divided by h^3 (quads: h^2)
    /// Mode::Worst's terms are exp(-sharpness (q - floor)), zero where the exponent is under
    /// -cutoff: a patch of thousands of elements then spends no exponential (nor derivative) on
    /// the points far above its worst, whose terms are below 1e-17 of the worst's at a cutoff
    /// of 40 (the shift by floor scales the energy, which no descent step depends on).
    double floor = 0.0;
    double cutoff = std::numeric_limits<double>::infinity();
};

/// The exponent of quality @a q's worst-first term, and whether the term is cut off there.
inline double penaltyExponent(const ScoreParams& p, double q) { return -p.sharpness * (q - p.floor); }
inline bool penaltyCutOff(const ScoreParams& p, double q) { return penaltyExponent(p, q) < -p.cutoff; }

/// The worst-first term of quality @a q: exp(-s (q - floor)), with the exponent clamped so that
/// no term overflows, and zero under -cutoff.
inline double penalty(const ScoreParams& p, double q)
{
    return penaltyCutOff(p, q) ? 0.0 : std::exp(std::min(600.0, penaltyExponent(p, q)));
}

/// d penalty(p, q) / dq (zero where penalty() clamps its exponent or cuts it off).
inline double penaltySlope(const ScoreParams& p, double q)
{
    const double exponent = penaltyExponent(p, q);
    return exponent < 600.0 && !penaltyCutOff(p, q) ? -p.sharpness * std::exp(exponent) : 0.0;
}

/// Greedy colouring of the vertices in @a order (vertex order): two vertices sharing an
/// element never get the same colour. Returns the vertex lists per colour.
template <typename Element>
std::vector<std::vector<Index>> colourVertices(const std::vector<Element>& elements, const Adjacency& incident,
                                               const std::vector<Kind>& kind)
{
    const size_t n = kind.size();
    std::vector<int> colour(n, -1);
    std::vector<size_t> stamp; // stamp[c] == v + 1: colour c is taken by a neighbour of v
    std::vector<std::vector<Index>> classes;
    for (size_t v = 0; v < n; ++v) {
        if (kind[v] == Kind::Fixed || incident.count(v) == 0) continue;
        for (const Index* e = incident.begin(v); e != incident.end(v); ++e)
            for (Index u : elements[*e])
                if (colour[u] >= 0) stamp[colour[u]] = v + 1;
        int c = 0;
        while (c < int(stamp.size()) && stamp[c] == v + 1) ++c;
        if (c == int(stamp.size())) {
            stamp.push_back(0);
            classes.emplace_back();
        }
        colour[v] = c;
        classes[c].push_back(Index(v));
    }
    return classes;
}

/// The engine. @a Model provides
/// - `const std::vector<Element>& elements() const`
/// - `kCorners` (nodes per element) and `kMovingPoints` (quality points that move with one
///   node; each adds at least 1 to the shape energy)
/// - `void score(size_t e, const PointAt& at, const ScoreParams&, LocalEval&) const`
/// - `void pointsOf(size_t e, const PointAt& at, Vec3* x) const`: element e's points, in its order
/// - `void scorePartOf(size_t e, const Vec3* x, int corner, bool moving, const ScoreParams&,
///   LocalEval&, bool& inverted) const`: on those points, the ones that move with its local
///   @a corner (moving) or the others, without counting the element (inverted is or-ed)
/// - `Vec3 gradientPartOf(size_t e, int corner, const Vec3* x, const ScoreParams&) const`: the
///   moving part's energy gradient there (exact models, `kExactGradient`)
/// - `bool surfaceNormal(size_t v, const std::vector<Vec3>& points, Vec3& n) const`
/// - for the patch descent (WorstPatches.h): `energyAndGradient` of one element and
///   `energiesAndGradients` of a list (ElementEnergies)
template <typename Model>
class Improver {
public:
    Improver(const Model& model, std::vector<Vec3>& points, std::vector<Kind> kind, std::vector<int> tag,
             Adjacency featureNeighbours, const SurfaceProjector& project, const SmoothOptions& options)
        : mModel(model), mPoints(points), mKind(std::move(kind)), mTag(std::move(tag)),
          mFeature(std::move(featureNeighbours)), mProject(project), mOptions(options)
    {
        mIncident = incidentElements(model.elements(), points.size());
        buildEdgeNeighbours();
        mStrict = mKind;
        // A feature vertex (edge or corner) on one surface may slide on that surface when the
        // untangler cannot otherwise repair an element around it; the colouring covers it.
        mRelaxed = mKind;
        for (size_t v = 0; v < mKind.size(); ++v)
            if ((mKind[v] == Kind::Edge || mKind[v] == Kind::Fixed) && mTag[v] >= 0 && mProject)
                mRelaxed[v] = Kind::Surface;
        mClasses = colourVertices(model.elements(), mIncident, mRelaxed);
        mStep.assign(points.size(), kFirstStep);
        mStale.assign(model.elements().size(), 0);
        mReach.resize(points.size());
        tbb::parallel_for(tbb::blocked_range<size_t>(0, points.size()), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t v = r.begin(); v != r.end(); ++v) mReach[v] = localSize(Index(v));
        });
    }

    size_t colours() const { return mClasses.size(); }

    /// How each vertex moves (as classified) and the elements around each vertex.
    const std::vector<Kind>& kinds() const { return mStrict; }
    /// The same with feature vertices on one surface sliding on it (SmoothOptions::featureFloor).
    const std::vector<Kind>& relaxedKinds() const { return mRelaxed; }
    const Adjacency& incident() const { return mIncident; }
    const std::vector<int>& tags() const { return mTag; }

    /// Mean length of the edges at @a v (the local size).
    double localSize(Index v) const
    {
        double sum = 0;
        for (const Index* u = mEdges.begin(v); u != mEdges.end(v); ++u) sum += (mPoints[*u] - mPoints[v]).length();
        return mEdges.count(v) ? sum / double(mEdges.count(v)) : 0.0;
    }

    /// Where optimize() adds the seconds of its phases (may be null).
    void setTimes(StageTimes* times) { mTimes = times; }

    /// Marks the weak feature vertices (see classifyVertices): they give way below the scaled
    /// Jacobian target, not only below the feature floor.
    void setWeakFeatures(std::vector<char> weak) { mWeak = std::move(weak); }

    /// Elements with a Jacobian <= 0 (at any Verdict point).
    std::vector<char> invertedElements() const
    {
        const auto& elements = mModel.elements();
        std::vector<char> bad(elements.size(), 0);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, elements.size()), [&](const tbb::blocked_range<size_t>& r) {
            auto at = [&](Index u) -> const Vec3& { return mPoints[u]; };
            for (size_t e = r.begin(); e != r.end(); ++e) {
                LocalEval ev;
                mModel.score(e, at, ScoreParams{}, ev);
                bad[e] = ev.inverted > 0;
            }
        });
        return bad;
    }

    /// Untangling passes until no element is inverted; returns the passes run. Four stages,
    /// each entered when the previous one stalls (a pass moves nothing, or the inverted count
    /// has not dropped for a few passes): (1) every vertex as classified; (2) feature vertices
    /// (edge, corner) of inverted elements slide on their surface, a valid mesh coming before a
    /// sharp crease; (3) boundary vertices of inverted elements leave their surface; (4) the
    /// vertices of inverted elements and of the elements around them, boundary ones too, move
    /// freely on the convex Jacobian hinge (Mode::UntangleJacobian), which the scaled hinge's
    /// local minima (a buffer twin collapsed onto its original, a folded boundary fan) do not
    /// stop. Vertices that left their surface are pulled back onto it afterwards as far as no
    /// element inverts (backtracking). @a freed counts the vertices of stages 2 to 4,
    /// @a offSurface those left off their surface.
    int untangle(int maxPasses, size_t& moves, size_t* freed = nullptr, size_t* offSurface = nullptr)
    {
        constexpr int kLastStage = 4;
        int pass = 0, stage = 1;
        size_t bestCount = std::numeric_limits<size_t>::max();
        int sinceBest = 0;
        std::vector<char> relaxed(mPoints.size(), 0), left(mPoints.size(), 0);
        const auto& elements = mModel.elements();
        for (; pass < maxPasses; ++pass) {
            const std::vector<char> bad = invertedElements();
            std::vector<char> active(mPoints.size(), 0);
            size_t badCount = 0;
            for (size_t e = 0; e < bad.size(); ++e) {
                if (!bad[e]) continue;
                ++badCount;
                for (Index v : elements[e]) active[v] = 1;
            }
            if (badCount == 0) break;
            if (badCount < bestCount) {
                bestCount = badCount;
                sinceBest = 0;
            } else if (++sinceBest >= 3 && stage < kLastStage) {
                ++stage;
                sinceBest = 0;
            }
            if (stage == kLastStage) {
                // The neighbourhood takes part: a collapsed layer needs its neighbours to open.
                const std::vector<char> core = active;
                for (size_t v = 0; v < core.size(); ++v) {
                    if (!core[v]) continue;
                    for (const Index* e = mIncident.begin(v); e != mIncident.end(v); ++e)
                        for (Index u : elements[*e]) active[u] = 1;
                }
            }
            for (size_t v = 0; v < active.size(); ++v) {
                if (!active[v]) continue;
                if (stage >= 2 && mKind[v] != mRelaxed[v] && mKind[v] != Kind::Free && !left[v]) {
                    mKind[v] = mRelaxed[v];
                    relaxed[v] = 1;
                }
                if (stage >= 3 && mStrict[v] != Kind::Free && mTag[v] >= 0 && mProject) {
                    mKind[v] = Kind::Free;
                    left[v] = 1;
                }
            }
            const size_t moved = runPass(stage == kLastStage ? Mode::UntangleJacobian : Mode::Untangle, &active);
            moves += moved;
            if (moved == 0) {
                if (stage == kLastStage) {
                    ++pass;
                    break;
                }
                ++stage;
                sinceBest = 0;
            }
        }
        mKind = mStrict;
        const size_t away = projectBack(left);
        if (freed) {
            *freed = 0;
            for (size_t v = 0; v < relaxed.size(); ++v) *freed += relaxed[v] || left[v];
        }
        if (offSurface) *offSurface = away;
        return pass;
    }

    /// Optimization: shape passes, then worst-first passes, each phase until a pass moves
    /// nothing or its pass budget is spent. Returns the passes run.
    int optimize(int shapePasses, int worstPasses, size_t& moves, size_t* relaxedOut = nullptr)
    {
        int passes = 0;
        StageClock clock(mTimes);
        for (Mode mode : {Mode::Shape, Mode::Worst}) {
            std::vector<char> active(mPoints.size(), 1);
            passes += optimizePhase(mode, mode == Mode::Shape ? shapePasses : worstPasses, active, moves);
            clock.mark(mode == Mode::Shape ? "shape" : "worst-first");
        }
        // Then quality before creases: feature vertices of the elements still under the feature
        // floor slide on their surface for more worst-first passes (on a noisy scan most QEF
        // "features" are noise; on a CAD part the floor is met and no feature moves).
        size_t relaxed = 0;
        if (mOptions.featureFloor > 0 && worstPasses > 0) {
            std::vector<char> active(mPoints.size(), 0);
            const auto& elements = mModel.elements();
            const double weakFloor = std::max(mOptions.featureFloor, mOptions.targetScaledJacobian);
            scoreElements();
            for (size_t e = 0; e < elements.size(); ++e) {
                if (mElementScaled[e] >= weakFloor) continue;
                const bool all = mElementScaled[e] < mOptions.featureFloor;
                bool any = false;
                for (Index v : elements[e]) {
                    if (!all && !(v < mWeak.size() && mWeak[v])) continue;
                    if (mKind[v] != mRelaxed[v] && !active[v]) ++relaxed;
                    mKind[v] = mRelaxed[v];
                    any = true;
                }
                if (!any) continue;
                // The whole neighbourhood takes part: the quads beside a freed vertex reshape too.
                for (Index v : elements[e])
                    for (const Index* f = mIncident.begin(v); f != mIncident.end(v); ++f)
                        for (Index u : elements[*f]) active[u] = 1;
            }
            if (relaxed) passes += optimizePhase(Mode::Worst, 2 * worstPasses, active, moves);
            mKind = mStrict;
            clock.mark("features");
        }
        if (relaxedOut) *relaxedOut = relaxed;
        if (mOptions.surfaceTether > 0 && worstPasses > 0) {
            // Each round frees the vertices of the elements still under the target from where
            // the last one settled; rounds go on while the mesh's worst rises.
            updateBounds();
            for (int round = 0; round < kTetherRounds; ++round) {
                const double worst = mFloorScaled;
                const int ran = tetherPhase(2 * worstPasses, moves);
                passes += ran;
                updateBounds();
                if (ran == 0 || !(mFloorScaled > worst + kTetherGain)) break;
            }
            clock.mark("tether");
        }
        return passes;
    }

    /// Boundary vertices let off their surface by the tether rounds (SmoothOptions::surfaceTether).
    size_t tethered() const { return mTetheredCount; }

    /// Last, every boundary vertex more than 1% of the local size off its surface (a feature the
    /// contouring could not project, a vertex the untangler let go) moves onto it, or as far
    /// toward it as keeps its elements valid and above the mesh's worst scaled Jacobian
    /// (halving the move up to 10 times), in vertex order; where it cannot go the whole way alone,
    /// its interior neighbourhood moves with it (settleWithFollowers). Returns the vertices moved.
    /// @param floor  if given, a bound above the mesh's worst scaled Jacobian: no element drops
    ///               under it, and none grows a condition number over the target or its own
    size_t settleOnSurface(const double* floor = nullptr)
    {
        if (!mProject) return 0;
        updateBounds();
        if (floor) mFloorScaled = std::max(mFloorScaled, *floor);
        size_t count = 0;
        ScoreParams params;
        for (size_t v = 0; v < mPoints.size(); ++v) {
            if (mStrict[v] == Kind::Free || mTag[v] < 0) continue;
            const Vec3 x = mPoints[v];
            const Vec3 target = mProject(x, mTag[v]);
            params.size = localSize(Index(v));
            if (!((target - x).length() > 0.01 * params.size)) continue;
            const LocalEval now = evalAt(Index(v), x, params);
            auto kept = [&](const LocalEval& s, const LocalEval& before) {
                const bool shapeKept =
                    !floor || s.maxCondition <= std::max(before.maxCondition, mOptions.targetCondition);
                return s.inverted <= before.inverted && s.minScaled >= std::min(before.minScaled, mFloorScaled) &&
                       shapeKept;
            };
            double t = 1.0, reached = 0.0;
            for (int k = 0; k <= 10; ++k, t *= 0.5) {
                const Vec3 y = x + (target - x) * t;
                if (withinReach(Index(v), y) && kept(evalAt(Index(v), y, params), now)) {
                    mPoints[v] = y;
                    reached = t;
                    break;
                }
            }
            // Where the vertex alone cannot reach its surface, far from it (its inner twin and the
            // interior behind it bulge out with it, as at a coarse level's cell corners), it
            // moves with that neighbourhood. Not after the tether: there, the surface gave way.
            if (reached < 1.0 && !floor && (target - x).length() > kFollowDistance * params.size)
                settleWithFollowers(Index(v), x, target - x, reached, params, kept);
            count += reached > 0;
        }
        return count;
    }

private:
    /// Boundary vertex @a v moves by a fraction t of @a offset from @a x, its interior edge
    /// neighbours (in a buffered mesh: its twin) by the same, and their interior edge
    /// neighbours by half (kFollowerRings), for the largest t = 1, 1/2, ... 1/1024 above @a reached that @a kept
    /// accepts for all their elements. Returns whether one was taken (@a reached is then t).
    template <typename Kept>
    bool settleWithFollowers(Index v, const Vec3& x, const Vec3& offset, double& reached, const ScoreParams& params,
                             const Kept& kept)
    {
        std::vector<std::pair<Index, double>> group{{v, 1.0}};
        auto has = [&](Index u) {
            return std::any_of(group.begin(), group.end(), [u](const auto& g) { return g.first == u; });
        };
        // Rings of interior vertices by edges: the first (the twin) with the whole move, the
        // next with half of it.
        size_t ringStart = 0;
        double weight = 1.0;
        for (int ring = 0; ring < kFollowerRings; ++ring) {
            const size_t ringEnd = group.size();
            for (size_t i = ringStart; i < ringEnd; ++i)
                for (const Index* w = mEdges.begin(group[i].first); w != mEdges.end(group[i].first); ++w)
                    if (mStrict[*w] == Kind::Free && !has(*w)) group.push_back({*w, weight});
            if (group.size() == ringEnd) break;
            ringStart = ringEnd;
            weight *= 0.5;
        }
        if (group.size() == 1) return false;
        std::vector<Index> elements;
        for (const auto& g : group) elements.insert(elements.end(), mIncident.begin(g.first), mIncident.end(g.first));
        std::sort(elements.begin(), elements.end());
        elements.erase(std::unique(elements.begin(), elements.end()), elements.end());
        std::vector<Vec3> start(group.size());
        for (size_t i = 0; i < group.size(); ++i) start[i] = group[i].first == v ? x : mPoints[group[i].first];
        std::vector<Vec3> trial = start;
        auto evaluate = [&](const std::vector<Vec3>& at) {
            auto point = [&](Index u) -> const Vec3& {
                for (size_t i = 0; i < group.size(); ++i)
                    if (group[i].first == u) return at[i];
                return mPoints[u];
            };
            LocalEval ev;
            for (Index e : elements) mModel.score(e, point, params, ev);
            return ev;
        };
        const LocalEval before = evaluate(start);
        double t = 1.0;
        for (int k = 0; k <= 10 && t > reached; ++k, t *= 0.5) {
            for (size_t i = 0; i < group.size(); ++i) trial[i] = start[i] + offset * (t * group[i].second);
            if (!withinReach(v, trial[0]) || !kept(evaluate(trial), before)) continue;
            for (size_t i = 0; i < group.size(); ++i) mPoints[group[i].first] = trial[i];
            reached = t;
            return true;
        }
        return false;
    }

    /// Whether @a v may leave its surface in the tether phase: a boundary vertex on one
    /// surface that is not a sharp feature between flat sides.
    bool mayLeaveSurface(Index v) const
    {
        if (mStrict[v] == Kind::Free || mTag[v] < 0) return false;
        const bool weak = v < mWeak.size() && mWeak[v];
        return mStrict[v] == Kind::Surface || weak;
    }

    /// The tether phase (SmoothOptions::surfaceTether): the boundary vertices of elements under
    /// the target that hold a weak feature vertex (sharp features excepted), and all boundary
    /// vertices of elements under the feature floor, move freely within their tether of the
    /// surface for worst-first passes, then settle back toward it. Returns the passes run.
    int tetherPhase(int budget, size_t& moves)
    {
        if (!mProject) return 0;
        const auto& elements = mModel.elements();
        std::vector<char> active(mPoints.size(), 0);
        mTether.assign(mPoints.size(), 0.0);
        mEverTethered.resize(mPoints.size(), 0);
        size_t count = 0;
        scoreElements();
        for (size_t e = 0; e < elements.size(); ++e) {
            bool weakCorner = false;
            for (Index v : elements[e]) weakCorner = weakCorner || (v < mWeak.size() && mWeak[v]);
            const double scaled = mElementScaled[e];
            // Under the feature floor every feature gives way, as in optimize().
            const bool all = scaled < mOptions.featureFloor;
            if (!all && (!weakCorner || scaled >= mOptions.targetScaledJacobian)) continue;
            for (Index v : elements[e]) {
                const bool may = all ? mStrict[v] != Kind::Free && mTag[v] >= 0 : mayLeaveSurface(v);
                if (!may || mTether[v] > 0) continue;
                mTether[v] = mOptions.surfaceTether * localSize(v);
                mKind[v] = Kind::Free;
                ++count;
                if (!mEverTethered[v]) ++mTetheredCount;
                mEverTethered[v] = 1;
            }
            for (Index v : elements[e])
                for (const Index* f = mIncident.begin(v); f != mIncident.end(v); ++f)
                    for (Index u : elements[*f]) active[u] = 1;
        }
        const int passes = count ? optimizePhase(Mode::Worst, budget, active, moves) : 0;
        mKind = mStrict;
        mTether.clear();
        // Back toward the surface as far as no element drops under the target (or under its
        // quality now, if that is lower): the tether's gains stay.
        if (count) settleOnSurface(&mOptions.targetScaledJacobian);
        return passes;
    }

    /// Passes of one mode from the @a active vertices, until a pass moves nothing or @a budget
    /// passes ran; each next pass takes the vertices of the elements around a moved one.
    int optimizePhase(Mode mode, int budget, std::vector<char>& active, size_t& moves)
    {
        int passes = 0;
        double firstGain = 0;
        // Every phase starts from the first step again: a step remembered from the last phase
        // (shrunk where its energy was steep, around a buffer layer's slivers) grows back only
        // 1.5x per kept step: a worst corner whose vertex started the worst-first passes at a
        // ten-thousandth of its size was still rising, that slowly, when they ended.
        std::fill(mStep.begin(), mStep.end(), kFirstStep);
        for (int pass = 0; pass < budget; ++pass) {
            std::vector<char> moved;
            // After the first pass only the elements around a vertex that moved have changed.
            if (pass == 0) scoreElements();
            else rescoreTouchedElements();
            boundsFromScores();
            // Worst-first lifts the worst corners: a vertex whose corners all lie kWorstBand
            // above the mesh's worst weighs under exp(-sharpness * band) of it in the energy;
            // under kWorstAbove its moves still lift the poorer elements.
            mWorstSkip = std::max(std::min(mFloorScaled, conditionScale() / mCeilingCondition) + kWorstBand,
                                  kWorstAbove);
            double gain = 0;
            mScoresCurrent = true;
            const size_t count = runPass(mode, &active, &moved, &gain);
            mScoresCurrent = false;
            moves += count;
            ++passes;
            if (count == 0) break;
            if (pass == 0) firstGain = gain;
            else if (mode == Mode::Worst && !(gain > kWorstStop * firstGain)) break;
            std::fill(active.begin(), active.end(), 0);
            for (size_t v = 0; v < moved.size(); ++v) {
                if (!moved[v]) continue;
                for (const Index* e = mIncident.begin(v); e != mIncident.end(v); ++e)
                    for (Index u : mModel.elements()[*e]) active[u] = 1;
            }
        }
        return passes;
    }

    /// Moves each vertex marked in @a left back onto its surface, or as far toward it as keeps
    /// every incident element as valid as it is (halving the move up to 10 times), in vertex
    /// order. Returns the vertices left off the surface by more than 1e-6 of the local size.
    size_t projectBack(const std::vector<char>& left)
    {
        size_t away = 0;
        ScoreParams params;
        for (size_t v = 0; v < left.size(); ++v) {
            if (!left[v]) continue;
            const Vec3 x = mPoints[v];
            const Vec3 target = mProject(x, mTag[v]);
            params.size = localSize(Index(v));
            const LocalEval now = evalAt(Index(v), x, params);
            double t = 1.0;
            for (int k = 0; k <= 10; ++k, t *= 0.5) {
                const Vec3 y = x + (target - x) * t;
                if (!withinReach(Index(v), y)) continue;
                const LocalEval s = evalAt(Index(v), y, params);
                if (s.inverted <= now.inverted && s.minScaled >= std::min(now.minScaled, 0.0)) {
                    mPoints[v] = y;
                    break;
                }
            }
            if ((mPoints[v] - target).length() > 1e-6 * params.size) ++away;
        }
        return away;
    }

    /// mEdges from mIncident: per vertex, in parallel, the other ends of its elements' edges
    /// at it (sorted, unique), counted in one pass and written at their offsets in a second.
    void buildEdgeNeighbours()
    {
        const size_t n = mPoints.size();
        const auto& elements = mModel.elements();
        auto neighbours = [&](size_t v, std::vector<Index>& out) {
            out.clear();
            for (const Index* e = mIncident.begin(v); e != mIncident.end(v); ++e)
                mModel.forEachEdge(elements[*e], [&](Index a, Index b) {
                    if (a == v) out.push_back(b);
                    else if (b == v) out.push_back(a);
                });
            std::sort(out.begin(), out.end());
            out.erase(std::unique(out.begin(), out.end()), out.end());
        };
        mEdges.offsets.assign(n + 1, 0);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n), [&](const tbb::blocked_range<size_t>& r) {
            std::vector<Index> list;
            for (size_t v = r.begin(); v != r.end(); ++v) {
                neighbours(v, list);
                mEdges.offsets[v + 1] = list.size();
            }
        });
        for (size_t v = 0; v < n; ++v) mEdges.offsets[v + 1] += mEdges.offsets[v];
        mEdges.items.resize(mEdges.offsets.back());
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n), [&](const tbb::blocked_range<size_t>& r) {
            std::vector<Index> list;
            for (size_t v = r.begin(); v != r.end(); ++v) {
                neighbours(v, list);
                std::copy(list.begin(), list.end(), mEdges.items.begin() + std::ptrdiff_t(mEdges.offsets[v]));
            }
        });
    }

    /// A worst-first phase stops once a pass lowers its energy by less than this part of what the
    /// first pass took: that energy is dominated by the few worst corners, which settle within a
    /// few passes, while the passes would go on moving the others a little. (Shaping has no such
    /// stop: its late passes, of small gains, still open the worst corners.)
    static constexpr double kWorstStop = 1e-3;
    /// A vertex's first descent step in a phase, as a fraction of its local size.
    static constexpr double kFirstStep = 0.25;
    /// Worst-first passes visit only the vertices with a corner quality (scaled Jacobian, or
    /// conditionScale / kappa) within kWorstBand of the mesh's worst or under kWorstAbove. (All
    /// others took normalized steps on energies down to 1e-12, most of the phase's time; with
    /// the band alone, the MRI scan's share of hexes above 0.5 fell from 93% to 59%.)
    static constexpr double kWorstBand = 0.25;
    static constexpr double kWorstAbove = 0.85;

    /// One pass over the colour classes; each class in parallel. Returns the moves longer than
    /// activeMove (smaller ones are kept but do not count); @a gain gets the energy decrease.
    size_t runPass(Mode mode, const std::vector<char>* active, std::vector<char>* movedOut = nullptr,
                   double* gain = nullptr)
    {
        std::vector<char> moved(mPoints.size(), 0);
        mGain.assign(mPoints.size(), 0.0);
        for (const std::vector<Index>& cls : mClasses) {
            tbb::parallel_for(tbb::blocked_range<size_t>(0, cls.size(), 16), [&](const tbb::blocked_range<size_t>& r) {
                for (size_t i = r.begin(); i != r.end(); ++i) {
                    const Index v = cls[i];
                    if (active && !(*active)[v]) continue;
                    moved[v] = improveVertex(v, mode);
                }
            });
        }
        size_t count = 0;
        for (char m : moved) count += m;
        if (gain) {
            // Summed in vertex order: the same figure, and the same stop, for any thread count.
            *gain = 0;
            for (double g : mGain) *gain += g;
        }
        if (movedOut) movedOut->swap(moved);
        return count;
    }

    /// q = conditionScale / kappa weighs a condition number next to a scaled Jacobian q.
    double conditionScale() const { return mOptions.targetScaledJacobian * mOptions.targetCondition; }

    /// The elements around one vertex, with the part of their quality that does not move with it
    /// (a hex's four corners away from the vertex), scored once per vertex visit: a trial
    /// position then scores only the points that move. Their points are copied once per visit
    /// too (no other point of them moves meanwhile: a colour class shares no element), so a
    /// trial only puts the vertex at its new place.
    struct Neighbourhood {
        struct Item {
            Index element;
            int corner;          ///< the vertex's place in the element
            unsigned slots;      ///< every place of the vertex in the element (bit mask)
            bool fixedInverted;  ///< the element is inverted at a point that does not move
            std::array<Vec3, Model::kCorners> x; ///< the element's points, the vertex at the trial
        };
        LocalEval fixed;
        std::vector<Item> items;
        Index vertex = 0;
        bool boxReady = false; ///< lo, hi worked out (reachable: only once a trial passes)
        Vec3 lo, hi;           ///< where the vertex may go (reachBox)
        /// In optimization passes (models with kPointKernel): the moving points of all items,
        /// which then score trials instead of the items' points (these stay at the start).
        MovingPoints moving;
        bool kernel = false;

        /// Puts the vertex at @a y in every element.
        void place(const Vec3& y)
        {
            for (Item& item : items)
                for (int i = 0; i < Model::kCorners; ++i)
                    if (item.slots >> i & 1u) item.x[i] = y;
        }
    };

    /// Copies the elements around @a v into @a hood and scores their fixed part (hood.fixed);
    /// without @a scoreFixed only whether each is inverted there (see improveVertex).
    void gather(Index v, const ScoreParams& params, Neighbourhood& hood, bool scoreFixed = true) const
    {
        hood.fixed = LocalEval{};
        hood.items.clear();
        auto at = [&](Index u) -> const Vec3& { return mPoints[u]; };
        const auto& elements = mModel.elements();
        for (const Index* e = mIncident.begin(v); e != mIncident.end(v); ++e) {
            const auto& element = elements[*e];
            int corner = 0;
            while (element[corner] != v) ++corner;
            unsigned slots = 0;
            for (int i = 0; i < Model::kCorners; ++i) slots |= unsigned(element[i] == v) << i;
            hood.items.push_back({*e, corner, slots, false, {}});
            typename Neighbourhood::Item& item = hood.items.back();
            mModel.pointsOf(*e, at, item.x.data());
            if (scoreFixed) mModel.scorePartOf(*e, item.x.data(), corner, false, params, hood.fixed, item.fixedInverted);
            else item.fixedInverted = mModel.fixedPartInverted(item.x.data(), corner);
        }
        hood.vertex = v;
        hood.boxReady = false;
    }

    /// Whether the vertex of @a hood may go to @a y (reachBox, worked out once per visit).
    bool reachable(Neighbourhood& hood, const Vec3& y) const
    {
        if (!hood.boxReady) {
            reachBox(hood.vertex, hood.lo, hood.hi);
            hood.boxReady = true;
        }
        return inBox(hood.lo, hood.hi, y);
    }

    /// The box of the other points of @a v's elements, grown by the vertex's local size when
    /// smoothing began (mReach). A vertex never leaves it: one set free by the untangler could
    /// otherwise run away from the mesh, flattening its elements far out (a flat element is
    /// valid and, to the worst-first energy, better than an inverted one), each step longer
    /// than the last as its edges grow.
    void reachBox(Index v, Vec3& lo, Vec3& hi) const
    {
        constexpr double kHuge = std::numeric_limits<double>::max();
        lo = Vec3(kHuge);
        hi = Vec3(-kHuge);
        const auto& elements = mModel.elements();
        for (const Index* e = mIncident.begin(v); e != mIncident.end(v); ++e)
            for (Index u : elements[*e]) {
                if (u == v) continue;
                lo = minComponent(lo, mPoints[u]);
                hi = maxComponent(hi, mPoints[u]);
            }
        lo -= Vec3(mReach[v]);
        hi += Vec3(mReach[v]);
    }

    static bool inBox(const Vec3& lo, const Vec3& hi, const Vec3& y)
    {
        return y.x() >= lo.x() && y.y() >= lo.y() && y.z() >= lo.z() && y.x() <= hi.x() && y.y() <= hi.y() &&
               y.z() <= hi.z();
    }

    /// Whether @a v may move to @a y (see reachBox).
    bool withinReach(Index v, const Vec3& y) const
    {
        Vec3 lo, hi;
        reachBox(v, lo, hi);
        return inBox(lo, hi, y);
    }

    /// skipped() for a visit whose fixed part went unscored (@a state: the moving part): only
    /// a vertex whose moving part alone is skipped can be, and then the fixed part decides.
    bool skippedWithFixed(const Neighbourhood& hood, Mode mode, const LocalEval& state, const ScoreParams& params) const
    {
        if (!skipped(mode, state, params.conditionScale)) return false;
        LocalEval full = state;
        for (const auto& item : hood.items) {
            bool inverted = false;
            mModel.scorePartOf(item.element, item.x.data(), item.corner, false, params, full, inverted);
        }
        return skipped(mode, full, params.conditionScale);
    }

    /// Adds to @a ev the points of @a item that move with the vertex, and the element if it is
    /// inverted (at a moving point or a fixed one).
    void addMovingPart(const typename Neighbourhood::Item& item, const ScoreParams& params, LocalEval& ev) const
    {
        bool inverted = item.fixedInverted;
        mModel.scorePartOf(item.element, item.x.data(), item.corner, true, params, ev, inverted);
        ev.inverted += inverted;
    }

    /// Readies hood.moving for the visit of an optimization pass (when the model has the
    /// kernel and the vertex holds one corner of each of its elements).
    void prepareKernel(Neighbourhood& hood, Mode mode, const ScoreParams& params) const
    {
        hood.kernel = false;
        if constexpr (Model::kPointKernel) {
            if (mode != Mode::Shape && mode != Mode::Worst) return;
            for (const auto& item : hood.items)
                if (item.slots != 1u << item.corner) return;
            hood.moving.setEnergy(mode == Mode::Worst, params.sharpness, params.conditionScale);
            hood.moving.resize(hood.items.size() * Model::kMovingPoints);
            for (size_t i = 0; i < hood.items.size(); ++i)
                mModel.setMovingPoints(hood.items[i].x.data(), hood.items[i].corner, hood.moving,
                                       i * Model::kMovingPoints);
            hood.kernel = true;
        }
    }

    /// The measures of the vertex of @a hood at @a y from hood.moving (and, if asked, the
    /// energy's gradient there): evalAt's sums in its order.
    LocalEval kernelEval(Neighbourhood& hood, const Vec3& y, Vec3* gradient) const
    {
        MovingPoints& points = hood.moving;
        points.evaluate(y, gradient != nullptr);
        LocalEval ev = hood.fixed;
        if (gradient) *gradient = Vec3(0.0);
        size_t p = 0;
        for (const auto& item : hood.items) {
            bool inverted = item.fixedInverted;
            for (size_t k = 0; k < Model::kMovingPoints; ++k, ++p) {
                inverted = inverted || points.det(p) <= 0;
                ev.minScaled = std::min(ev.minScaled, points.scaled(p));
                if (points.corner(p)) ev.maxCondition = std::max(ev.maxCondition, points.condition(p));
                ev.energy += points.energy(p);
                if (gradient) *gradient += points.gradient(p);
            }
            ev.inverted += inverted;
        }
        return ev;
    }

    /// evalAt for the vertex of @a hood, its other vertices where they are.
    LocalEval evalAt(Neighbourhood& hood, Index, const Vec3& y, const ScoreParams& params) const
    {
        if (hood.kernel) return kernelEval(hood, y, nullptr);
        hood.place(y);
        LocalEval ev = hood.fixed;
        for (const auto& item : hood.items) addMovingPart(item, params, ev);
        return ev;
    }

    /// evalAt and gradientAt at @a y together (exact-gradient models): the same bits as the two.
    LocalEval evalWithGradient(Neighbourhood& hood, const Vec3& y, const ScoreParams& params, Vec3& gradient) const
    {
        if (hood.kernel) return kernelEval(hood, y, &gradient);
        hood.place(y);
        LocalEval ev = hood.fixed;
        gradient = Vec3(0.0);
        if constexpr (Model::kExactGradient) {
            for (const auto& item : hood.items) {
                bool inverted = item.fixedInverted;
                gradient += mModel.scoreAndGradientPartOf(item.x.data(), item.corner, params, ev, inverted);
                ev.inverted += inverted;
            }
        }
        return ev;
    }

    /// Whether @a y is better() than @a old for the vertex of @a hood, its measures in @a s.
    /// The scoring stops early (@a s then partial) once the trial cannot pass: as elements add,
    /// the energy only grows (no term is negative), the inverted count too, the worst scaled
    /// Jacobian only falls and the worst condition number only rises. A trial that passes is
    /// scored in full, in the same order as evalAt.
    bool evalBetter(Neighbourhood& hood, const Vec3& y, const ScoreParams& params, Mode mode, const LocalEval& old,
                    LocalEval& s) const
    {
        if (hood.kernel) {
            s = kernelEval(hood, y, nullptr);
            return better(mode, s, old) && reachable(hood, y);
        }
        hood.place(y);
        s = hood.fixed;
        for (size_t i = 0; i < hood.items.size(); ++i) {
            if (fails(mode, s, old, hood.items.size() - i)) return false;
            addMovingPart(hood.items[i], params, s);
        }
        return better(mode, s, old) && reachable(hood, y);
    }

    LocalEval evalAt(Index v, const Vec3& y, const ScoreParams& params) const
    {
        auto at = [&](Index u) -> const Vec3& { return u == v ? y : mPoints[u]; };
        LocalEval ev;
        for (const Index* e = mIncident.begin(v); e != mIncident.end(v); ++e) mModel.score(*e, at, params, ev);
        return ev;
    }

    /// The energy's gradient at @a x (its value there @a energy): exact where the model gives
    /// it, else forward differences of step @a delta (unused for exact models).
    Vec3 gradientAt(Neighbourhood& hood, Index v, const Vec3& x, const ScoreParams& params, double delta,
                    double energy) const
    {
        Vec3 g(0.0);
        if (hood.kernel) {
            kernelEval(hood, x, &g);
            return g;
        }
        if constexpr (Model::kExactGradient) {
            hood.place(x);
            for (const auto& item : hood.items)
                g += mModel.gradientPartOf(item.element, item.corner, item.x.data(), params);
        } else {
            for (int a = 0; a < 3; ++a) {
                Vec3 hi = x;
                hi[a] += delta;
                g[a] = (evalAt(hood, v, hi, params).energy - energy) / delta;
            }
        }
        return g;
    }

    /// The candidate position: @a y constrained to the vertex's surface or edge line.
    Vec3 constrain(Index v, const Vec3& y) const
    {
        if (mKind[v] == Kind::Free) return mTether.empty() || !(mTether[v] > 0) ? y : tetherTo(v, y);
        return mProject(y, mTag[v]);
    }

    /// @a y pulled toward its projection onto the vertex's surface until within the tether.
    Vec3 tetherTo(Index v, const Vec3& y) const
    {
        const Vec3 onSurface = mProject(y, mTag[v]);
        const Vec3 off = y - onSurface;
        const double distance = off.length();
        return distance > mTether[v] ? onSurface + off * (mTether[v] / distance) : y;
    }

    /// Projects a direction onto the vertex's freedom (tangent plane, edge line). False when
    /// the vertex cannot move along it.
    bool constrainDirection(Index v, Vec3& d) const
    {
        if (mKind[v] == Kind::Surface) {
            Vec3 n;
            if (!mModel.surfaceNormal(v, mPoints, n)) return false;
            d -= n * d.dot(n);
        } else if (mKind[v] == Kind::Edge) {
            Vec3 line;
            if (!edgeLine(v, line)) return false;
            d = line * d.dot(line);
        }
        return true;
    }

    /// The unit direction of edge vertex @a v's feature line (through its two neighbouring
    /// feature vertices); false where they coincide.
    bool edgeLine(Index v, Vec3& line) const
    {
        const Index* f = mFeature.begin(v);
        line = mPoints[f[0]] - mPoints[f[1]];
        const double len = line.length();
        if (!(len > 0)) return false;
        line /= len;
        return true;
    }

    /// Whether a move from @a old to @a s is kept. Untangling: the smallest Jacobian around the
    /// vertex must not decrease. Worst-first: nor the smallest scaled Jacobian, and the largest
    /// condition number must not grow above the target. Shaping trades locally: it only keeps
    /// every incident element above the mesh's worst scaled Jacobian (and under its worst
    /// condition number, or the target) at the start of the pass. Strict local monotonicity
    /// there would freeze a thin buffer hex beside a poor old one, whose worst corner gets a
    /// little worse while the thin hex opens up. Either way the mesh's worst never gets worse.
    bool better(Mode mode, const LocalEval& s, const LocalEval& old) const
    {
        if (!(s.energy < old.energy) || s.inverted > old.inverted) return false;
        if (mode == Mode::Untangle || mode == Mode::UntangleJacobian) return true;
        if (mode == Mode::Shape)
            return s.minScaled >= std::min(old.minScaled, mFloorScaled) &&
                   s.maxCondition <= std::max({old.maxCondition, mCeilingCondition, mOptions.targetCondition});
        if (s.minScaled < old.minScaled) return false;
        return s.maxCondition <= std::max(old.maxCondition, mOptions.targetCondition);
    }

    /// Whether a partial measure @a s, with the moving parts of @a remaining elements still to
    /// add, already fails better(mode, ., old): the tests of better() that more elements cannot
    /// undo. In the shape energy every point adds its squared condition number, at least 1.
    bool fails(Mode mode, const LocalEval& s, const LocalEval& old, size_t remaining) const
    {
        if (!(s.energy < old.energy) || s.inverted > old.inverted) return true;
        if (mode == Mode::Untangle || mode == Mode::UntangleJacobian) return false;
        if (mode == Mode::Shape)
            return !(s.energy + kLeastPointShape * double(Model::kMovingPoints * remaining) < old.energy) ||
                   s.minScaled < std::min(old.minScaled, mFloorScaled) ||
                   s.maxCondition > std::max({old.maxCondition, mCeilingCondition, mOptions.targetCondition});
        return s.minScaled < old.minScaled || s.maxCondition > std::max(old.maxCondition, mOptions.targetCondition);
    }

    /// The mesh's worst scaled Jacobian and condition number, the bounds of the shaping moves.
    void updateBounds()
    {
        scoreElements();
        boundsFromScores();
    }

    /// Scores every element into mElementScaled and mElementCondition (Verdict points), and
    /// clears the marks of the vertices moved since (see rescoreTouchedElements).
    void scoreElements()
    {
        const size_t count = mModel.elements().size();
        mElementScaled.resize(count);
        mElementCondition.resize(count);
        mElementInverted.resize(count);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, count), [&](const tbb::blocked_range<size_t>& r) {
            scoreElementsAt(r.size(), [&](size_t i) { return r.begin() + i; });
        });
        std::fill(mStale.begin(), mStale.end(), 0);
    }

    /// Scores again only the elements around the vertices moved since the last scoring (marked
    /// in mStale by improveVertex): the others kept their points and their scores.
    void rescoreTouchedElements()
    {
        std::vector<Index> list;
        for (size_t e = 0; e < mStale.size(); ++e)
            if (mStale[e]) {
                mStale[e] = 0;
                list.push_back(Index(e));
            }
        tbb::parallel_for(tbb::blocked_range<size_t>(0, list.size()), [&](const tbb::blocked_range<size_t>& r) {
            scoreElementsAt(r.size(), [&](size_t i) { return size_t(list[r.begin() + i]); });
        });
    }

    /// The scores of elements element(0 .. count - 1) at the current points (as
    /// measureQuality's Verdict points).
    template <typename ElementAt> void scoreElementsAt(size_t count, const ElementAt& element)
    {
        mModel.measureElements(count, element, mPoints, [&](size_t e, double scaled, double condition, bool inverted) {
            mElementScaled[e] = scaled;
            mElementCondition[e] = condition;
            mElementInverted[e] = inverted;
        });
    }

    /// mFloorScaled and mCeilingCondition from the element scores (a minimum and a maximum: the
    /// same for any split among threads).
    void boundsFromScores()
    {
        using Pair = std::pair<double, double>;
        const Pair worst = tbb::parallel_reduce(
            tbb::blocked_range<size_t>(0, mElementScaled.size()), Pair(std::numeric_limits<double>::max(), 0.0),
            [&](const tbb::blocked_range<size_t>& r, Pair w) {
                for (size_t e = r.begin(); e != r.end(); ++e) {
                    w.first = std::min(w.first, mElementScaled[e]);
                    w.second = std::max(w.second, mElementCondition[e]);
                }
                return w;
            },
            [](Pair a, const Pair& b) { return Pair(std::min(a.first, b.first), std::max(a.second, b.second)); });
        mFloorScaled = worst.first;
        mCeilingCondition = worst.second;
    }

    /// Where the descent stalls at a poor corner, a derivative-free try: the directions of
    /// patternDirections at steps from 0.3 down to 0.01 of the local size; the candidate that
    /// raises the smallest incident scaled Jacobian most (by at least kPatternGain) is kept.
    /// The worst corner's quality is not smooth where two corners tie or an edge has collapsed
    /// (a buffer twin on its original, whose corners depend on the direction to it only), and
    /// there a gradient points nowhere useful.
    bool patternSearch(Neighbourhood& hood, Index v, double h, const ScoreParams& params, Vec3& x,
                       LocalEval& state)
    {
        Vec3 best = x;
        LocalEval bestEval = state;
        const double ceiling = std::max(state.maxCondition, mOptions.targetCondition);
        std::array<Vec3, 26> directions;
        std::array<double, 26> lengths;
        const int count = patternDirections(v, directions, lengths);
        for (double step : kPatternSteps) {
            for (int i = 0; i < count; ++i) {
                const Vec3 y = constrain(v, x + directions[i] * (step * h / lengths[i]));
                const LocalEval s = evalAt(hood, v, y, params);
                if (s.inverted > state.inverted || s.maxCondition > ceiling) continue;
                if (s.minScaled > bestEval.minScaled && reachable(hood, y)) {
                    best = y;
                    bestEval = s;
                }
            }
            // The largest step that gains wins: smaller ones only refine it.
            if (bestEval.minScaled >= state.minScaled + kPatternGain) break;
        }
        if (!(bestEval.minScaled >= state.minScaled + kPatternGain)) return false;
        x = best;
        state = bestEval;
        return true;
    }

    /// The pattern search's directions (of @a lengths) within vertex @a v's freedom: for a free
    /// vertex the 26 toward a cube's neighbours; on a surface kPatternTangents of its tangent
    /// plane, evenly apart; on a feature edge the 2 along it. The 26 directions flattened into
    /// the tangent plane or onto the edge gave about these, three and thirteen times over: on
    /// the level-1 MRI, 3.8 million of the smoothing's 10 million surface projections were such
    /// near-repeats (its smoothing 7.9 -> 6.6 s, the worst scaled Jacobian the same, 0.4168).
    /// Returns how many; none where the vertex cannot move (no normal, a collapsed edge).
    int patternDirections(Index v, std::array<Vec3, 26>& out, std::array<double, 26>& lengths) const
    {
        int count = 0;
        lengths.fill(1.0);
        if (mKind[v] == Kind::Surface) {
            Vec3 n;
            if (!mModel.surfaceNormal(v, mPoints, n) || !(n.length() > 0)) return 0;
            n.normalize();
            // The tangent basis from the axis least along the normal.
            const Vec3 absN(std::abs(n.x()), std::abs(n.y()), std::abs(n.z()));
            const Vec3 axis = absN.x() <= absN.y() && absN.x() <= absN.z() ? Vec3(1, 0, 0)
                              : absN.y() <= absN.z()                      ? Vec3(0, 1, 0)
                                                                          : Vec3(0, 0, 1);
            const Vec3 u = n.cross(axis).unitSafe(), w = n.cross(u);
            for (int k = 0; k < kPatternTangents; ++k) {
                const double angle = 2.0 * M_PI * k / kPatternTangents;
                out[count++] = u * std::cos(angle) + w * std::sin(angle);
            }
        } else if (mKind[v] == Kind::Edge) {
            Vec3 line;
            if (!edgeLine(v, line)) return 0;
            out[count++] = line;
            out[count++] = -line;
        } else {
            for (int i = -1; i <= 1; ++i)
                for (int j = -1; j <= 1; ++j)
                    for (int k = -1; k <= 1; ++k)
                        if (i || j || k) {
                            lengths[count] = Vec3(i, j, k).length();
                            out[count++] = Vec3(i, j, k);
                        }
        }
        return count;
    }

    /// Up to innerSteps (untangling: untangleSteps) line-searched descent steps of vertex @a v
    /// from @a x (energy and quality @a state), each kept only when better(); returns whether
    /// any was kept.
    /// @param first  if given, the energy's gradient at @a x (evalWithGradient's)
    bool descend(Neighbourhood& hood, Index v, Mode mode, const ScoreParams& params, double h, double delta,
                 Vec3& x, LocalEval& state, const Vec3* first = nullptr)
    {
        bool moved = false;
        const bool untangling = mode == Mode::Untangle || mode == Mode::UntangleJacobian;
        const int steps = untangling ? mOptions.untangleSteps : mOptions.innerSteps;
        for (int step = 0; step < steps; ++step) {
            // The line search below only needs a descent direction.
            Vec3 d = -(step == 0 && first ? *first : gradientAt(hood, v, x, params, delta, state.energy));
            if (!constrainDirection(v, d)) break;
            const double len = d.length();
            if (!(len > 0) || !std::isfinite(len)) break;
            d /= len;
            bool accepted = false;
            double t = mStep[v];
            for (int k = 0; k < 8; ++k, t *= 0.5) {
                const Vec3 y = constrain(v, x + d * (t * h));
                LocalEval s;
                if (evalBetter(hood, y, params, mode, state, s)) {
                    x = y;
                    state = s;
                    accepted = true;
                    break;
                }
            }
            // Remember a step that worked (grown a little), or a smaller one after a failure.
            mStep[v] = accepted ? std::min(0.5, 1.5 * t) : std::max(1e-3, t);
            if (!accepted) break;
            moved = true;
        }
        return moved;
    }

    /// Moves one vertex: (untangling) a Laplacian try, then line-searched descent steps on the
    /// smooth energy, each kept only when better(). Returns whether it moved.
    bool improveVertex(Index v, Mode mode)
    {
        if (mKind[v] == Kind::Fixed) return false;
        ScoreParams params;
        params.mode = mode;
        const bool untangling = mode == Mode::Untangle || mode == Mode::UntangleJacobian;
        params.sharpness = untangling ? 10.0 : mOptions.sharpness;
        params.conditionScale = conditionScale();
        // The element scores decide most visits before anything is measured.
        if (!untangling && mScoresCurrent && skippedByScores(v, mode, params.conditionScale)) return false;
        const double h = localSize(v);
        if (!(h > 0)) return false;
        params.size = h;
        // Shaping weighs a trial against the start by the moving points alone: the fixed ones
        // add the same energy to both, and they lie above the pass's floor and under its
        // ceiling (every kept move keeps all points so), which is all better() asks of them.
        // So they are scored only where skipped() needs them.
        const bool scoreFixed = mode != Mode::Shape;
        thread_local Neighbourhood hood;
        gather(v, params, hood, scoreFixed);
        prepareKernel(hood, mode, params);

        Vec3 x = mPoints[v];
        Vec3 gradient(0.0);
        const bool withGradient = Model::kExactGradient && !untangling;
        LocalEval state = withGradient ? evalWithGradient(hood, x, params, gradient) : evalAt(hood, v, x, params);
        const double startEnergy = state.energy;
        if (!untangling && (scoreFixed ? skipped(mode, state, params.conditionScale)
                                       : skippedWithFixed(hood, mode, state, params)))
            return false;
        bool moved = false;

        if (untangling) {
            Vec3 mean(0.0);
            for (const Index* u = mEdges.begin(v); u != mEdges.end(v); ++u) mean += mPoints[*u];
            mean /= double(mEdges.count(v));
            Vec3 d = mean - x;
            if (constrainDirection(v, d)) {
                const Vec3 y = constrain(v, x + d);
                LocalEval s;
                if (evalBetter(hood, y, params, mode, state, s)) {
                    x = y;
                    state = s;
                    moved = true;
                }
            }
        }

        // The difference step (models without exact gradients) follows the shortest edge too: a
        // thin buffer hex changes on the scale of its thickness, far below the mean edge.
        double delta = 0;
        if constexpr (!Model::kExactGradient) {
            double shortest = h;
            for (const Index* u = mEdges.begin(v); u != mEdges.end(v); ++u)
                shortest = std::min(shortest, (mPoints[*u] - x).length());
            delta = std::max(1e-4 * std::min(h, 10.0 * shortest), 1e-9 * h);
        }
        moved = descend(hood, v, mode, params, h, delta, x, state, withGradient ? &gradient : nullptr) || moved;
        if (!moved && mode == Mode::Worst && state.minScaled < mOptions.featureFloor)
            moved = patternSearch(hood, v, h, params, x, state);
        if (!moved) return false;
        // Only a move of some size wakes the neighbours for the next pass; while untangling any
        // kept move counts (a sliver's repair is a move on the scale of its thickness).
        const double distance = (x - mPoints[v]).length();
        mPoints[v] = x;
        // No other vertex of this colour class shares these elements, so no other visit reads
        // or writes their flags meanwhile.
        for (const Index* e = mIncident.begin(v); e != mIncident.end(v); ++e) mStale[*e] = 1;
        mGain[v] = startEnergy - state.energy;
        return untangling || distance > mOptions.activeMove * h;
    }

    /// Whether a vertex whose corners measure @a state is left alone: the structured interior
    /// (every corner near the ideal cube), and in worst-first passes every corner above mWorstSkip.
    bool skipped(Mode mode, const LocalEval& state, double conditionScale) const
    {
        if (state.inverted == 0 && state.minScaled > mOptions.skipAbove && state.maxCondition < mOptions.skipCondition)
            return true;
        return mode == Mode::Worst && state.inverted == 0 && state.maxCondition > 0 &&
               std::min(state.minScaled, conditionScale / state.maxCondition) > mWorstSkip;
    }

    /// skipped() from the element scores of the pass's start, before any scoring of the visit:
    /// exact while no point of the vertex's elements has moved since (the same corners, so the
    /// same minimum and maximum). False where one has (the visit then measures).
    bool skippedByScores(Index v, Mode mode, double conditionScale) const
    {
        LocalEval state;
        for (const Index* e = mIncident.begin(v); e != mIncident.end(v); ++e) {
            if (mStale[*e]) return false;
            state.minScaled = std::min(state.minScaled, mElementScaled[*e]);
            state.maxCondition = std::max(state.maxCondition, mElementCondition[*e]);
            state.inverted += mElementInverted[*e];
        }
        return skipped(mode, state, conditionScale);
    }

    /// The least shape energy of one Verdict point (a condition number is at least 1), less a
    /// margin far above the rounding of the sums.
    static constexpr double kLeastPointShape = 0.99;
    /// Pattern search (see patternSearch): steps as fractions of the local size, and the
    /// smallest rise of the worst incident scaled Jacobian that counts.
    static constexpr double kPatternSteps[] = {0.3, 0.1, 0.03, 0.01};
    static constexpr double kPatternGain = 1e-3;
    /// Pattern directions in a surface vertex's tangent plane (patternDirections).
    static constexpr int kPatternTangents = 8;
    /// Tether rounds at most, and the rise of the mesh's worst scaled Jacobian that earns another.
    static constexpr int kTetherRounds = 3;
    static constexpr double kTetherGain = 1e-3;
    /// Rings of interior vertices that follow a boundary vertex settling onto its surface.
    static constexpr int kFollowerRings = 2;
    /// ... when the vertex is farther than this part of its local size from its surface.
    static constexpr double kFollowDistance = 0.5;

    const Model& mModel;
    std::vector<Vec3>& mPoints;
    std::vector<Kind> mKind;   ///< how each vertex moves now
    std::vector<Kind> mStrict; ///< as classified (features on their edge or corner)
    std::vector<Kind> mRelaxed; ///< feature vertices on one surface sliding on it
    std::vector<int> mTag;
    Adjacency mFeature; ///< per Edge vertex: its two neighbouring feature vertices
    const SurfaceProjector& mProject;
    SmoothOptions mOptions;
    Adjacency mIncident, mEdges;
    std::vector<std::vector<Index>> mClasses;
    double mFloorScaled = -1.0, mCeilingCondition = kMetricUndefined; ///< see updateBounds()
    double mWorstSkip = 2.0; ///< worst-first: vertices whose corners are all above this stay
    std::vector<double> mStep; ///< per vertex: the last good step, as a fraction of the local size
    std::vector<double> mGain; ///< per vertex, in a pass: the energy its move took off
    std::vector<double> mReach; ///< per vertex: its local size when smoothing began (reachBox)
    /// Per element: a vertex of it moved (improveVertex) since the elements were scored. One
    /// flag per element, not per vertex: a visit then reads its elements' flags, not their
    /// vertices' (the skip test's loads of the elements' corners were its cache misses).
    std::vector<char> mStale;
    /// Per element, at its last scoring: its smallest scaled Jacobian and largest condition number.
    std::vector<double> mElementScaled, mElementCondition;
    std::vector<char> mElementInverted;
    /// In an optimization pass: the element scores are those of the pass's start, and mStale
    /// marks the elements changed since (see skippedByScores).
    bool mScoresCurrent = false;
    std::vector<char> mWeak;   ///< per vertex: a weak feature (see setWeakFeatures)
    std::vector<double> mTether; ///< per vertex, in the tether phase: how far it may leave its surface
    size_t mTetheredCount = 0;    ///< vertices tethered in any round
    StageTimes* mTimes = nullptr;
    std::vector<char> mEverTethered;
};

/// Vertex kinds and tags from the boundary quads (hex: mesh.boundary; quad mesh: its quads):
/// rank 1 -> Surface, 2 with exactly two feature neighbours on boundary edges -> Edge, else
/// Fixed; on quads of two surfaces, or without a projector -> Fixed. Vertices in no quad are
/// Free when @a interiorFree, else Fixed. @a weak marks the feature vertices (rank 2 or 3)
/// whose boundary quads do not lie on at most `rank` flat sides (normals within 10 degrees):
/// a curved thin part, not a crease between faces (see SmoothOptions::featureFloor).
void classifyVertices(size_t vertexCount, const std::vector<Quad>& quads, const std::vector<int>& quadTags,
                      const std::vector<Vec3>& points, const std::vector<DataArray>& pointData,
                      bool canProject, bool interiorFree, std::vector<Kind>& kind, std::vector<int>& tag,
                      Adjacency& featureNeighbours, std::vector<char>& weak);

/// Outward normal at a boundary vertex: the normalized sum of the area vectors of its quads.
bool vertexNormal(Index v, const Adjacency& vertexQuads, const std::vector<Quad>& quads,
                  const std::vector<Vec3>& points, Vec3& n);

} // namespace internal
} // namespace smooth
} // namespace vdbmesh
