/// @file WorstPatches.h
/// @brief The smoother's last phase: the vertices around the mesh's worst element move
/// together. Moving one vertex at a time stalls where the worst element's corners are tied with
/// its neighbours' (every single move lowers one of them). A joint descent of the worst-first
/// energy over the patch (L-BFGS; interior vertices anywhere, boundary ones in their tangent
/// plane and back onto their surface) lifts them together. A patch's move is kept only if its
/// worst scaled Jacobian rises, none of its elements inverts and no condition number passes the
/// ceiling, so the mesh's worst never drops. Patches run one after another in a fixed order,
/// their elements scored in parallel and summed in order: the result does not depend on the
/// thread count. Hexes and quads alike. Internal to vdbmesh/smooth.
#pragma once

#include "vdbmesh/core/SurfaceProjector.h"
#include "vdbmesh/smooth/LocalImprover.h"

#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <functional>
#include <limits>
#include <unordered_map>
#include <vector>

namespace vdbmesh {
namespace smooth {
namespace internal {

/// A surface vertex counts as on its surface within this part of its local size.
constexpr double kOnSurface = 1e-3;
/// How a patch vertex moves, where it has no surface tag to be projected onto: anywhere (an
/// interior vertex), or in its tangent plane only (a boundary vertex the tether let off its
/// surface, which keeps its offset: projecting it would undo what the tether rounds gained).
constexpr int kMovesFreely = -1;
constexpr int kMovesTangentially = -2;

/// A patch of r rings descends an energy of sharpness PatchOptions::sharpness times
/// max(1, r / kSharperRings): a wide patch holds many elements near its worst, whose sum of
/// exponentials a soft minimum of the usual sharpness follows too loosely (the ROI sphere's
/// 8-ring patches: 0.562 at sharpness 30, 0.581 at 60, 0.589 at 100, 200 iterations each).
constexpr double kSharperRings = 2.5;
/// Where the widest patch gained nothing, it is tried once more at kLastSharper times its
/// sharpness and kLastLonger times the iterations (ROI sphere with 100 patches: 0.550 -> 0.565,
/// patches 1.6 -> 4.1 s; depth-2 MRI quads 0.171 -> 0.195, 1.5 -> 11.4 s).
constexpr double kLastSharper = 2.0;
constexpr int kLastLonger = 4;
/// A descent that tracks its best iterate stops after this many iterates without a better one
/// (on the depth-1 MRI quads, whose worst element no move lifts, a zone ran 150 iterations of
/// 10-40 halvings each for nothing).
constexpr int kStall = 30;
/// A line search that still inverts an element after this many halvings freezes the patch
/// vertices of the elements it inverts, for the rest of the descent, and starts over from a
/// full step: near a thin sheet of a scan, a surface vertex's projection jumps to the other
/// side at any step length, and the zone of the adaptive MRI hexes (78,000 vertices) spent 150
/// iterations of about 33 halvings each (73 s) without gaining anything.
constexpr int kFreezeAfter = 6;
/// The worst-first energy of a patch cuts off its terms more than this below the patch's
/// start (ScoreParams::cutoff): the adaptive torus's zone ran 1.4x faster for the same worst
/// (0.6091 / 0.6090); at 20, its first round lost 0.04.
constexpr double kCutoff = 40.0;
struct PatchOptions {
    int maxPatches = 100;    ///< patches moved (kept or not) at most
    /// L-BFGS iterations per patch: 50 gives most of what 200 do for a quarter of the time
    /// (100 patches of up to 8 rings: adaptive torus 0.555 / 0.557 in 1.0 / 5.3 s, ROI sphere
    /// 0.550 / 0.562 in 1.7 / 10.9 s).
    int maxIterations = 50;
    /// The widest neighbourhood of the worst element tried, in element rings: 1, 2, 4, ... up
    /// to this, each only when the one before gained nothing.
    int rings = 8;
    double sharpness = 30.0; ///< the worst-first energy's exp(-sharpness q)
    /// A corner's condition number kappa weighs as a scaled Jacobian of conditionScale / kappa:
    /// at the condition target 3, 0.47, about what adaptive transitions reach, so a patch lifts
    /// its worst scaled Jacobian without trading condition numbers above the target for it.
    /// The worst-first passes' 1.8 (0.6 x 3) let the ceiling stop most patches (adaptive torus
    /// 0.324, condition 3.48); 1.2 / 1.4 / 1.6 gave 0.413 / 0.422 / 0.425 at condition 3.00 /
    /// 3.02 / 3.31 there, and 0.490 / 0.523 / 0.536 at 3.00 / 2.89 / 2.99 on the ROI sphere.
    double conditionScale = 1.4;
};

struct PatchReport {
    int tried = 0, kept = 0;
    double worstBefore = 0, worstAfter = 0;
};

/// Quality of a set of elements: the worst Verdict point's scaled Jacobian, the worst corner's
/// condition number, the inverted count and the energy.
template <typename Model, typename PointAt>
LocalEval evaluateElements(const Model& model, const std::vector<Index>& elements, const PointAt& at,
                           const ScoreParams& params)
{
    LocalEval all;
    for (Index e : elements) model.score(e, at, params, all);
    return all;
}

/// One patch: its free vertices, the elements around them, and the descent over their positions.
template <typename Model>
class Patch {
public:
    /// @param surface   per patch vertex: the surface it slides on (its tag), kMovesFreely or
    ///                  kMovesTangentially
    /// @param elements  all elements of the patch's vertices
    Patch(const Model& model, std::vector<Vec3>& points, std::vector<Index> vertices, std::vector<int> surface,
          std::vector<Index> elements, const SurfaceProjector& project)
        : mModel(model), mPoints(points), mVertices(std::move(vertices)), mSurface(std::move(surface)),
          mElements(std::move(elements)), mProject(project)
    {
        std::unordered_map<Index, int> local;
        for (size_t i = 0; i < mVertices.size(); ++i) local.emplace(mVertices[i], int(i));
        mCornerLocal.resize(mElements.size() * kCorners);
        for (size_t i = 0; i < mElements.size(); ++i) {
            const auto& element = mModel.elements()[mElements[i]];
            for (int c = 0; c < kCorners; ++c) {
                const auto it = local.find(element[c]);
                mCornerLocal[i * kCorners + c] = it == local.end() ? -1 : it->second;
            }
        }
    }

    /// The patch's energy and its exact gradient (per patch vertex; Model::energyAndGradient)
    /// at the current points. @a inverted counts the inverted elements (a quad folded over its
    /// reference normal is one, which its energy does not show). The elements are scored in
    /// parallel and summed in their order, so the sums do not depend on the thread count.
    double energy(const ScoreParams& params, std::vector<Vec3>& gradient, int& inverted)
    {
        const size_t count = mElements.size();
        mEnergies.resize(count);
        mInverted.resize(count);
        mScaled.resize(count);
        mCondition.resize(count);
        mGradients.resize(count * kCorners);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, count, 16), [&](const tbb::blocked_range<size_t>& r) {
            const size_t i = r.begin();
            mModel.energiesAndGradients(&mElements[i], r.size(), mPoints, params,
                                        ElementEnergies{&mEnergies[i], &mInverted[i], &mScaled[i], &mCondition[i],
                                                        &mGradients[i * kCorners]});
        });
        gradient.resize(mVertices.size());
        forEachVertex([&](size_t i) { gradient[i] = Vec3(0.0); });
        // Summed in element order on one thread: streaming through the elements' parts beat a
        // parallel gather per vertex, whose reads of them scatter (adaptive torus zone, 2
        // threads: 5.2 against 5.5 s), and each thread streaming them all for its own range of
        // vertices (6.3 against 5.55 s).
        double total = 0;
        int folded = 0;
        mWorstScaled = std::numeric_limits<double>::max();
        mWorstCondition = 0;
        for (size_t i = 0; i < count; ++i) {
            total += mEnergies[i];
            folded += mInverted[i];
            mWorstScaled = std::min(mWorstScaled, mScaled[i]);
            mWorstCondition = std::max(mWorstCondition, mCondition[i]);
            for (int c = 0; c < kCorners; ++c) {
                const int k = mCornerLocal[i * kCorners + c];
                if (k >= 0) gradient[k] += mGradients[i * kCorners + c];
            }
        }
        inverted = folded;
        return total;
    }

    /// L-BFGS on the patch's energy from the current points, with an Armijo backtracking line
    /// search; the first step moves the farthest vertex by a tenth of @a size. A surface vertex
    /// moves in its tangent plane and is projected onto its surface, keeping its offset from it
    /// (gradient and direction without their normal parts): the quasi-Newton model is then
    /// approximate, which the line search absorbs. Leaves the points at the last accepted
    /// iterate; or, given a condition @a ceiling, at the iterate of the best worst scaled
    /// Jacobian with no inversion and no condition number over it (the energy's minimum need
    /// not be the max-min point), stopping once kStall iterates in a row did not better it.
    /// With @a resumeStep, each line search after the first starts from twice the step the
    /// last one took (at most 1) instead of 1 (see runDescent).
    void descend(const ScoreParams& params, double size, int maxIterations, double ceiling = -1,
                 bool resumeStep = false)
    {
        const bool tracking = ceiling >= 0;
        std::vector<Vec3> best;
        double bestScaled = -std::numeric_limits<double>::max();
        int sinceBest = 0;
        auto consider = [&](int inverted) {
            ++sinceBest;
            if (!tracking || inverted > 0 || mWorstCondition > ceiling || !(mWorstScaled > bestScaled)) return;
            bestScaled = mWorstScaled;
            saveInto(best);
            sinceBest = 0;
        };
        runDescent(params, size, maxIterations, resumeStep, [&](int inverted) {
            consider(inverted);
            return !(tracking && sinceBest > kStall);
        });
        if (tracking && !best.empty()) restore(best);
    }

    std::vector<Vec3> save() const
    {
        std::vector<Vec3> saved;
        saveInto(saved);
        return saved;
    }

    /// save() into @a saved, reusing its storage (the descent saves its best iterate often).
    void saveInto(std::vector<Vec3>& saved) const
    {
        saved.resize(mVertices.size());
        forEachVertex([&](size_t i) { saved[i] = mPoints[mVertices[i]]; });
    }

    void restore(const std::vector<Vec3>& saved)
    {
        for (size_t i = 0; i < mVertices.size(); ++i) mPoints[mVertices[i]] = saved[i];
    }

private:
    /// The descent itself; @a accepted(inverted) sees each accepted iterate (its energy() just
    /// evaluated) and returns whether to go on. With @a resumeStep a line search starts from
    /// twice the last accepted step (at most the quasi-Newton step 1): where the projected
    /// surface vertices bend the model (a scan's folds), every search halved from 1 some 30
    /// times (the level-0 MRI zone: 1,001 energies for 32 iterations, 13 s; 133 and 2.2 s so).
    template <typename Accepted>
    void runDescent(const ScoreParams& params, double size, int maxIterations, bool resumeStep,
                    const Accepted& accepted)
    {
        constexpr int kHistory = 8;
        constexpr double kArmijo = 1e-4;
        const size_t n = mVertices.size();
        std::vector<Vec3> g, trialGradient, direction(n), start(n);
        // A surface vertex keeps its offset from its surface (at most kOnSurface of its size):
        // snapped there by the first step, however short, it could raise the energy of a large
        // patch at every step length (the depth-1 MRI quads: no first step was accepted).
        std::vector<Vec3> offset(n, Vec3(0.0));
        forEachVertex([&](size_t i) {
            if (mSurface[i] >= 0) offset[i] = mPoints[mVertices[i]] - mProject(mPoints[mVertices[i]], mSurface[i]);
        });
        int inverted = 0;
        double f = energy(params, g, inverted);
        if (!accepted(inverted)) return;
        std::vector<char> frozen(n, 0);
        auto fixFrozen = [&](std::vector<Vec3>& d) {
            tangential(d);
            forEachVertex([&](size_t i) {
                if (frozen[i]) d[i] = Vec3(0.0);
            });
        };
        fixFrozen(g);
        std::deque<std::vector<Vec3>> ss, ys;
        std::deque<double> sys, yys; ///< per pair: s.y and y.y
        auto rho = [&](size_t k) { return 1.0 / sys[k]; };
        std::vector<Vec3> spareS, spareY;
        double lastStep = 1.0; // of the quasi-Newton direction, in the last line search
        for (int iteration = 0; iteration < maxIterations; ++iteration) {
            // Two-loop recursion: direction = -H g. Each update of the direction and the dot
            // product that follows it share one pass (on a million-hex zone the vectors are
            // far beyond the caches); the per-vertex operations and the sums' order are those
            // of separate passes, so the bits are too.
            const size_t m = ss.size();
            std::vector<double> alphas(m);
            double step = resumeStep ? std::min(1.0, 2.0 * lastStep) : 1.0;
            if (m == 0) {
                forEachVertex([&](size_t i) { direction[i] = -g[i]; });
                double longest = 0;
                for (const Vec3& d : direction) longest = std::max(longest, d.length());
                if (!(longest > 0)) return;
                step = 0.1 * size / longest;
            } else {
                double product = sumOver(n, [&](size_t i) {
                    direction[i] = -g[i];
                    return ss[m - 1][i].dot(direction[i]);
                });
                for (size_t k = m; k-- > 1;) {
                    alphas[k] = rho(k) * product;
                    product = sumOver(n, [&](size_t i) {
                        direction[i] += ys[k][i] * -alphas[k];
                        return ss[k - 1][i].dot(direction[i]);
                    });
                }
                alphas[0] = rho(0) * product;
                const double gamma = sys.back() / yys.back();
                product = sumOver(n, [&](size_t i) {
                    direction[i] += ys[0][i] * -alphas[0];
                    direction[i] *= gamma;
                    return ys[0][i].dot(direction[i]);
                });
                for (size_t k = 0; k < m; ++k) {
                    const double weight = alphas[k] - rho(k) * product;
                    if (k + 1 == m) {
                        axpy(weight, ss[k], direction);
                        break;
                    }
                    product = sumOver(n, [&](size_t i) {
                        direction[i] += ss[k][i] * weight;
                        return ys[k + 1][i].dot(direction[i]);
                    });
                }
            }
            fixFrozen(direction);
            double slope = dot(g, direction);
            if (!(slope < 0)) return;
            forEachVertex([&](size_t i) { start[i] = mPoints[mVertices[i]]; });
            double trial = f;
            bool stepped = false;
            int trialInverted = 0;
            const double fullStep = step;
            for (int halving = 0; halving < 40; ++halving, step *= 0.5) {
                forEachVertex([&](size_t i) {
                    const Vec3 y = start[i] + direction[i] * step;
                    mPoints[mVertices[i]] = mSurface[i] >= 0 ? mProject(y, mSurface[i]) + offset[i] : y;
                });
                trial = energy(params, trialGradient, trialInverted);
                if (trialInverted <= inverted && trial <= f + kArmijo * step * slope) {
                    stepped = true;
                    break;
                }
                if (halving + 1 == kFreezeAfter && trialInverted > inverted && freezeInverting(frozen)) {
                    // Restart this line search without the frozen vertices (whose moves the
                    // energy's gradient cannot see coming), and the curvature history with it.
                    fixFrozen(g);
                    fixFrozen(direction);
                    ss.clear();
                    ys.clear();
                    sys.clear();
                    yys.clear();
                    slope = dot(g, direction);
                    if (!(slope < 0)) break;
                    step = 2.0 * fullStep; // halved to the full step by the loop
                    halving = -1;
                }
            }
            if (!stepped) {
                forEachVertex([&](size_t i) { mPoints[mVertices[i]] = start[i]; });
                return;
            }
            if (m > 0) lastStep = step;
            if (!accepted(trialInverted)) return;
            fixFrozen(trialGradient);
            // The storage of the pair the history drops is used again for the next one.
            std::vector<Vec3> s, y;
            s.swap(spareS);
            y.swap(spareY);
            s.resize(n);
            y.resize(n);
            forEachVertex([&](size_t i) {
                s[i] = mPoints[mVertices[i]] - start[i];
                y[i] = trialGradient[i] - g[i];
            });
            const double sy = dot(s, y);
            const double drop = f - trial;
            f = trial;
            g.swap(trialGradient);
            if (drop <= 1e-12 * std::abs(f)) return;
            if (sy > 1e-300) {
                yys.push_back(dot(y, y));
                ss.push_back(std::move(s));
                ys.push_back(std::move(y));
                sys.push_back(sy);
                if (ss.size() > kHistory) {
                    spareS.swap(ss.front());
                    spareY.swap(ys.front());
                    ss.pop_front();
                    ys.pop_front();
                    sys.pop_front();
                    yys.pop_front();
                }
            } else {
                spareS.swap(s);
                spareY.swap(y);
            }
        }
    }

    /// The descent's vertex loops run in parallel over fixed chunks of this many vertices; its
    /// sums add the chunks' partial sums in a fixed tree (parallel_deterministic_reduce), so
    /// they do not depend on the thread count. A patch of at most one chunk sums in order, as
    /// a serial loop. On a million-hex zone (122,745 vertices) the serial loops were 8.6% of
    /// the whole run, and their surface projections more.
    static constexpr size_t kChunk = 2048;

    template <typename F> void forEachVertex(const F& f) const
    {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, mVertices.size(), kChunk),
                          [&](const tbb::blocked_range<size_t>& r) {
                              for (size_t i = r.begin(); i != r.end(); ++i) f(i);
                          },
                          tbb::simple_partitioner());
    }

    /// The sum of term(i) for i < @a count.
    template <typename Term> static double sumOver(size_t count, const Term& term)
    {
        return tbb::parallel_deterministic_reduce(
            tbb::blocked_range<size_t>(0, count, kChunk), 0.0,
            [&](const tbb::blocked_range<size_t>& r, double sum) {
                for (size_t i = r.begin(); i != r.end(); ++i) sum += term(i);
                return sum;
            },
            std::plus<>());
    }

    /// Marks in @a frozen the patch vertices of the elements the last energy() found inverted
    /// (in element order); returns whether any was not frozen yet.
    bool freezeInverting(std::vector<char>& frozen) const
    {
        bool more = false;
        for (size_t e = 0; e < mElements.size(); ++e) {
            if (!mInverted[e]) continue;
            for (int c = 0; c < kCorners; ++c) {
                const int k = mCornerLocal[e * kCorners + c];
                if (k >= 0 && !frozen[k]) frozen[k] = more = true;
            }
        }
        return more;
    }

    /// Removes the normal parts of @a d at the surface vertices (their current normals).
    void tangential(std::vector<Vec3>& d) const
    {
        forEachVertex([&](size_t i) {
            if (mSurface[i] == kMovesFreely) return;
            Vec3 normal;
            if (mModel.surfaceNormal(mVertices[i], mPoints, normal))
                d[i] -= normal * d[i].dot(normal);
            else
                d[i] = Vec3(0.0);
        });
    }

    static double dot(const std::vector<Vec3>& a, const std::vector<Vec3>& b)
    {
        return sumOver(a.size(), [&](size_t i) { return a[i].dot(b[i]); });
    }
    void axpy(double alpha, const std::vector<Vec3>& x, std::vector<Vec3>& y) const
    {
        forEachVertex([&](size_t i) { y[i] += x[i] * alpha; });
    }

    const Model& mModel;
    std::vector<Vec3>& mPoints;
    std::vector<Index> mVertices;
    std::vector<int> mSurface;
    std::vector<Index> mElements;
    const SurfaceProjector& mProject;
    static constexpr int kCorners = Model::kCorners;
    std::vector<int> mCornerLocal; ///< per element and corner: its patch vertex, or -1
    std::vector<double> mEnergies; ///< per element, at the last energy()
    std::vector<char> mInverted;
    std::vector<double> mScaled, mCondition; ///< per element, at the last energy()
    double mWorstScaled = 0, mWorstCondition = 0;
    std::vector<Vec3> mGradients;  ///< per element and corner
};

/// What the patches and the zone (WorstZone.h) move: the mesh's elements, its vertices' kinds
/// and surfaces. Builds a patch of the movable vertices among a neighbourhood's.
/// @param localSize  a vertex's local size (Improver::localSize): a boundary vertex within
///                   kOnSurface of it from its surface slides on it
template <typename Model, typename LocalSize>
struct PatchMesh {
    const Model& model;
    const Adjacency& incident; ///< vertex -> elements
    const std::vector<Kind>& kind;
    const std::vector<int>& tag;
    const LocalSize& localSize;
    const SurfaceProjector& project; ///< may be empty: boundary vertices then stay
    std::vector<Vec3>& points;
    /// The kinds with feature vertices sliding on their surface (Improver::relaxedKinds), for
    /// patches whose worst element is under featureFloor (SmoothOptions::featureFloor: quality
    /// before creases, as in the optimization). Null: features never move in a patch.
    const std::vector<Kind>* relaxedKind = nullptr;
    double featureFloor = 0;

    decltype(auto) elements() const { return model.elements(); }

    /// Adds the vertices one element ring beyond @a hood's from @a frontier on (the ring last
    /// added) and moves @a frontier to the new ring; @a seen marks the members.
    void grow(std::vector<Index>& hood, size_t& frontier, std::vector<char>& seen) const
    {
        const size_t count = hood.size();
        for (size_t i = frontier; i < count; ++i)
            for (const Index* e = incident.begin(hood[i]); e != incident.end(hood[i]); ++e)
                for (Index u : elements()[*e])
                    if (!seen[u]) {
                        seen[u] = 1;
                        hood.push_back(u);
                    }
        frontier = count;
    }

    /// @a relax: with features sliding on their surface (relaxedKind).
    bool movable(Index v, bool relax = false) const
    {
        const Kind k = kindOf(v, relax);
        return k == Kind::Free || (k == Kind::Surface && project && tag[v] >= 0);
    }
    Kind kindOf(Index v, bool relax) const { return relax && relaxedKind ? (*relaxedKind)[v] : kind[v]; }

    /// A patch's parts: its movable vertices (sorted) and how each moves, the elements around
    /// them (sorted), their quality and mean edge length.
    struct Parts {
        std::vector<Index> free;
        std::vector<int> surface;
        std::vector<Index> around;
        LocalEval before;
        double size = 0;
    };

    Parts parts(const std::vector<Index>& hood, bool relax = false) const
    {
        Parts p;
        for (Index v : hood)
            if (movable(v, relax)) p.free.push_back(v);
        std::sort(p.free.begin(), p.free.end());
        auto onSurface = [&](Index v) {
            return (project(points[v], tag[v]) - points[v]).length() <= kOnSurface * localSize(v);
        };
        for (Index v : p.free)
            p.surface.push_back(kindOf(v, relax) == Kind::Free ? kMovesFreely
                                : onSurface(v)                      ? tag[v]
                                                                    : kMovesTangentially);
        for (Index v : p.free) p.around.insert(p.around.end(), incident.begin(v), incident.end(v));
        std::sort(p.around.begin(), p.around.end());
        p.around.erase(std::unique(p.around.begin(), p.around.end()), p.around.end());
        auto at = [&](Index u) -> const Vec3& { return points[u]; };
        p.before = evaluateElements(model, p.around, at, ScoreParams{});
        for (Index e : p.around) {
            const auto& h = elements()[e];
            p.size += (points[h[0]] - points[h[1]]).length();
        }
        if (!p.around.empty()) p.size /= double(p.around.size());
        return p;
    }

    /// Elements @a list's worst scaled Jacobians (-1 if inverted) and worst condition numbers,
    /// into @a scaled and @a condition (sized to the elements).
    void score(const std::vector<Index>& list, std::vector<double>& scaled, std::vector<double>& condition) const
    {
        scoreAt(list.size(), [&](size_t i) { return size_t(list[i]); }, scaled, condition);
    }

    /// The same for every element, in parallel.
    void scoreAll(std::vector<double>& scaled, std::vector<double>& condition) const
    {
        const size_t count = elements().size();
        scaled.resize(count);
        condition.resize(count);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, count), [&](const tbb::blocked_range<size_t>& r) {
            scoreAt(r.size(), [&](size_t i) { return r.begin() + i; }, scaled, condition);
        });
    }

private:
    template <typename ElementAt>
    void scoreAt(size_t count, const ElementAt& element, std::vector<double>& scaled,
                 std::vector<double>& condition) const
    {
        model.measureElements(count, element, points, [&](size_t e, double worst, double kappa, bool inverted) {
            scaled[e] = inverted ? -1.0 : worst;
            condition[e] = kappa;
        });
    }
};

/// The worst-first energy of a patch whose elements' quality is @a before: terms far above
/// its worst point are cut off (kCutoff), the rest shifted to it.
inline ScoreParams patchEnergy(double sharpness, double conditionScale, const LocalEval& before)
{
    ScoreParams params;
    params.mode = Mode::Worst;
    params.sharpness = sharpness;
    params.conditionScale = conditionScale;
    params.floor = std::min(before.minScaled, conditionScale / before.maxCondition);
    params.cutoff = kCutoff;
    return params;
}

/// Lifts the mesh's worst element by patches: the movable vertices (PatchMesh::movable; a
/// boundary vertex off its surface only in its tangent plane) within 1, 2, 4, ... up to
/// PatchOptions::rings element rings of the worst element descend the worst-first energy
/// together, a wider patch only where the narrower one gained nothing, and the widest once
/// more, sharper and longer. A move stays only if the patch's worst scaled Jacobian rises by
/// at least @a gain, nothing inverts and no condition number passes the ceiling:
/// @a conditionTarget or, if higher, the mesh's worst at the start (or the patch's own worst).
/// Stops when the worst element's widest patch gains nothing (the mesh's worst can then not
/// rise) or after PatchOptions::maxPatches patches.
template <typename Model, typename LocalSize>
PatchReport improveWorstPatches(const PatchMesh<Model, LocalSize>& mesh, double conditionTarget,
                                const PatchOptions& options, double gain = 1e-4)
{
    const auto& elements = mesh.elements();
    if (elements.empty()) return PatchReport{};
    auto at = [&](Index u) -> const Vec3& { return mesh.points[u]; };
    std::vector<double> scaled, condition;
    mesh.scoreAll(scaled, condition);
    // The ceiling: the target, or the mesh's worst condition number if that is above it.
    conditionTarget = std::max(conditionTarget, *std::max_element(condition.begin(), condition.end()));
    PatchReport report;
    auto worstElement = [&]() { return size_t(std::min_element(scaled.begin(), scaled.end()) - scaled.begin()); };
    report.worstBefore = report.worstAfter = scaled[worstElement()];
    std::vector<char> seen(mesh.points.size(), 0);
    // Patches of 1, 2, 4, ... rings; then the widest once more, sharper and longer.
    struct Stage {
        int rings;
        double sharper;
        int iterations;
    };
    std::vector<Stage> stages;
    for (int rings = 1; rings <= options.rings; rings *= 2)
        stages.push_back({rings, std::max(1.0, rings / kSharperRings), options.maxIterations});
    if (!stages.empty())
        stages.push_back({stages.back().rings, stages.back().sharper * kLastSharper, options.maxIterations * kLastLonger});
    while (report.tried < options.maxPatches) {
        const size_t worst = worstElement();
        // Under the feature floor the worst element's features give way (as in the optimization).
        const bool relax = scaled[worst] < mesh.featureFloor;
        bool lifted = false;
        // The vertices within `grown` element rings of the worst element; the ring last added
        // starts at `frontier`. Each stage grows it to its own rings.
        std::vector<Index> hood(elements[worst].begin(), elements[worst].end());
        for (Index v : hood) seen[v] = 1;
        size_t frontier = 0;
        for (size_t stage = 0, grown = 0; stage < stages.size() && !lifted && report.tried < options.maxPatches;
             ++stage) {
            for (; grown < size_t(stages[stage].rings); ++grown) mesh.grow(hood, frontier, seen);
            // A patch that cannot move the worst element cannot lift it.
            const auto& corners = elements[worst];
            if (std::none_of(corners.begin(), corners.end(), [&](Index v) { return mesh.movable(v, relax); })) break;
            auto parts = mesh.parts(hood, relax);
            Patch<Model> patch(mesh.model, mesh.points, parts.free, std::move(parts.surface), parts.around,
                               mesh.project);
            const std::vector<Vec3> saved = patch.save();
            const double ceiling = std::max(conditionTarget, parts.before.maxCondition);
            patch.descend(patchEnergy(options.sharpness * stages[stage].sharper, options.conditionScale, parts.before),
                          parts.size, stages[stage].iterations);
            ++report.tried;
            const LocalEval after = evaluateElements(mesh.model, parts.around, at, ScoreParams{});
            const bool better = after.minScaled > parts.before.minScaled + gain && after.maxCondition <= ceiling;
            if (after.inverted == 0 && better) {
                ++report.kept;
                lifted = true;
                mesh.score(parts.around, scaled, condition);
            } else {
                patch.restore(saved);
            }
        }
        for (Index v : hood) seen[v] = 0;
        if (!lifted) break;
    }
    report.worstAfter = scaled[worstElement()];
    return report;
}

} // namespace internal
} // namespace smooth
} // namespace vdbmesh
