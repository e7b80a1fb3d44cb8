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

#include <algorithm>
#include <cmath>
#include <deque>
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
    /// @param incident  vertex -> elements (the patch's vertices' all lie in @a elements)
    /// @param size      the patch's mean edge length (the difference step of models without
    ///                  exact gradients is a millionth of it)
    Patch(const Model& model, std::vector<Vec3>& points, std::vector<Index> vertices, std::vector<int> surface,
          std::vector<Index> elements, const Adjacency& incident, double size, const SurfaceProjector& project)
        : mModel(model), mPoints(points), mVertices(std::move(vertices)), mSurface(std::move(surface)),
          mElements(std::move(elements)), mIncident(incident), mSize(size), mProject(project)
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

    /// The patch's energy and its gradient (per patch vertex) at the current points: exact
    /// (hexes, Model::energyAndGradient) or by central differences over each vertex's elements.
    /// @a inverted counts the inverted elements (a quad folded over its reference normal is
    /// one, which its energy does not show). The elements are scored in parallel and summed in
    /// their order, so the sums do not depend on the thread count.
    double energy(const ScoreParams& params, std::vector<Vec3>* gradient, int* inverted = nullptr)
    {
        const size_t count = mElements.size();
        mEnergies.resize(count);
        mInverted.resize(count);
        if (gradient) mGradients.resize(count * kCorners);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, count, 16), [&](const tbb::blocked_range<size_t>& r) {
            auto at = [&](Index u) -> const Vec3& { return mPoints[u]; };
            for (size_t i = r.begin(); i != r.end(); ++i) {
                LocalEval ev;
                if constexpr (Model::kExactGradient) {
                    Vec3 x[kCorners];
                    mModel.pointsOf(mElements[i], at, x);
                    bool folded = false;
                    Vec3 unused[kCorners];
                    Vec3* g = gradient ? &mGradients[i * kCorners] : unused;
                    mModel.energyAndGradient(x, params, ev, folded, g);
                    ev.inverted += folded;
                } else {
                    mModel.score(mElements[i], at, params, ev);
                }
                mEnergies[i] = ev.energy;
                mInverted[i] = ev.inverted > 0;
            }
        });
        if (gradient) gradient->assign(mVertices.size(), Vec3(0.0));
        double total = 0;
        int folded = 0;
        for (size_t i = 0; i < count; ++i) {
            total += mEnergies[i];
            folded += mInverted[i];
            if constexpr (Model::kExactGradient) {
                if (!gradient) continue;
                for (int c = 0; c < kCorners; ++c) {
                    const int k = mCornerLocal[i * kCorners + c];
                    if (k >= 0) (*gradient)[k] += mGradients[i * kCorners + c];
                }
            }
        }
        if (inverted) *inverted = folded;
        if constexpr (!Model::kExactGradient) {
            if (gradient) {
                auto at = [&](Index u) -> const Vec3& { return mPoints[u]; };
                const double h = 1e-6 * mSize;
                for (size_t i = 0; i < mVertices.size(); ++i) {
                    const Index v = mVertices[i];
                    const Vec3 x = mPoints[v];
                    for (int k = 0; k < 3; ++k) {
                        double side[2];
                        for (int s = 0; s < 2; ++s) {
                            Vec3 y = x;
                            y[k] += s ? -h : h;
                            mPoints[v] = y;
                            LocalEval ev;
                            for (const Index* e = mIncident.begin(v); e != mIncident.end(v); ++e)
                                mModel.score(*e, at, params, ev);
                            side[s] = ev.energy;
                        }
                        (*gradient)[i][k] = (side[0] - side[1]) / (2.0 * h);
                    }
                    mPoints[v] = x;
                }
            }
        }
        return total;
    }

    /// L-BFGS on the patch's energy from the current points, with an Armijo backtracking line
    /// search; the first step moves the farthest vertex by a tenth of @a size. A surface vertex
    /// moves in its tangent plane and is projected onto its surface (gradient and direction
    /// without their normal parts): the quasi-Newton model is then approximate, which the line
    /// search absorbs. Leaves the points at the last accepted iterate.
    void descend(const ScoreParams& params, double size, int maxIterations)
    {
        constexpr int kHistory = 8;
        constexpr double kArmijo = 1e-4;
        const size_t n = mVertices.size();
        std::vector<Vec3> g, trialGradient, direction(n), start(n);
        int inverted = 0;
        double f = energy(params, &g, &inverted);
        tangential(g);
        std::deque<std::vector<Vec3>> ss, ys;
        std::deque<double> rhos;
        for (int iteration = 0; iteration < maxIterations; ++iteration) {
            // Two-loop recursion: direction = -H g.
            for (size_t i = 0; i < n; ++i) direction[i] = -g[i];
            std::vector<double> alphas(ss.size());
            for (size_t k = ss.size(); k-- > 0;) {
                alphas[k] = rhos[k] * dot(ss[k], direction);
                axpy(-alphas[k], ys[k], direction);
            }
            double step = 1.0;
            if (ss.empty()) {
                double longest = 0;
                for (const Vec3& d : direction) longest = std::max(longest, d.length());
                if (!(longest > 0)) return;
                step = 0.1 * size / longest;
            } else {
                const double gamma = dot(ss.back(), ys.back()) / dot(ys.back(), ys.back());
                for (Vec3& d : direction) d *= gamma;
                for (size_t k = 0; k < ss.size(); ++k) {
                    const double beta = rhos[k] * dot(ys[k], direction);
                    axpy(alphas[k] - beta, ss[k], direction);
                }
            }
            tangential(direction);
            const double slope = dot(g, direction);
            if (!(slope < 0)) return;
            for (size_t i = 0; i < n; ++i) start[i] = mPoints[mVertices[i]];
            double trial = f;
            bool accepted = false;
            for (int halving = 0; halving < 40; ++halving, step *= 0.5) {
                for (size_t i = 0; i < n; ++i) {
                    const Vec3 y = start[i] + direction[i] * step;
                    mPoints[mVertices[i]] = mSurface[i] >= 0 ? mProject(y, mSurface[i]) : y;
                }
                int trialInverted = 0;
                trial = energy(params, &trialGradient, &trialInverted);
                if (trialInverted <= inverted && trial <= f + kArmijo * step * slope) {
                    accepted = true;
                    break;
                }
            }
            if (!accepted) {
                for (size_t i = 0; i < n; ++i) mPoints[mVertices[i]] = start[i];
                return;
            }
            tangential(trialGradient);
            std::vector<Vec3> s(n), y(n);
            for (size_t i = 0; i < n; ++i) {
                s[i] = mPoints[mVertices[i]] - start[i];
                y[i] = trialGradient[i] - g[i];
            }
            const double sy = dot(s, y);
            const double drop = f - trial;
            f = trial;
            g.swap(trialGradient);
            if (drop <= 1e-12 * std::abs(f)) return;
            if (sy > 1e-300) {
                ss.push_back(std::move(s));
                ys.push_back(std::move(y));
                rhos.push_back(1.0 / sy);
                if (ss.size() > kHistory) {
                    ss.pop_front();
                    ys.pop_front();
                    rhos.pop_front();
                }
            }
        }
    }

    std::vector<Vec3> save() const
    {
        std::vector<Vec3> saved;
        saved.reserve(mVertices.size());
        for (Index v : mVertices) saved.push_back(mPoints[v]);
        return saved;
    }

    void restore(const std::vector<Vec3>& saved)
    {
        for (size_t i = 0; i < mVertices.size(); ++i) mPoints[mVertices[i]] = saved[i];
    }

private:
    /// Removes the normal parts of @a d at the surface vertices (their current normals).
    void tangential(std::vector<Vec3>& d) const
    {
        for (size_t i = 0; i < mVertices.size(); ++i) {
            if (mSurface[i] == kMovesFreely) continue;
            Vec3 normal;
            if (mModel.surfaceNormal(mVertices[i], mPoints, normal))
                d[i] -= normal * d[i].dot(normal);
            else
                d[i] = Vec3(0.0);
        }
    }

    static double dot(const std::vector<Vec3>& a, const std::vector<Vec3>& b)
    {
        double sum = 0;
        for (size_t i = 0; i < a.size(); ++i) sum += a[i].dot(b[i]);
        return sum;
    }
    static void axpy(double alpha, const std::vector<Vec3>& x, std::vector<Vec3>& y)
    {
        for (size_t i = 0; i < x.size(); ++i) y[i] += x[i] * alpha;
    }

    const Model& mModel;
    std::vector<Vec3>& mPoints;
    std::vector<Index> mVertices;
    std::vector<int> mSurface;
    std::vector<Index> mElements;
    const Adjacency& mIncident;
    double mSize;
    const SurfaceProjector& mProject;
    static constexpr int kCorners = Model::kCorners;
    std::vector<int> mCornerLocal; ///< per element and corner: its patch vertex, or -1
    std::vector<double> mEnergies; ///< per element, at the last energy()
    std::vector<char> mInverted;
    std::vector<Vec3> mGradients;  ///< per element and corner
};

/// Lifts the mesh's worst element by patches: the free vertices (Kind::Free) and, with a
/// projector, those sliding on a surface (Kind::Surface, surface @a tag; those off it only in
/// their tangent plane) within 1, 2, 4, ... up to PatchOptions::rings element rings of the
/// worst element descend the worst-first energy together, a wider patch only where the
/// narrower one gained nothing, and the widest once more, sharper and longer. A move stays only if the patch's worst scaled Jacobian rises by
/// at least @a gain, nothing inverts and no condition number passes the ceiling:
/// @a conditionTarget or, if higher, the mesh's worst at the start (or the patch's own worst).
/// Stops when the worst element's widest patch gains nothing (the mesh's worst can then not
/// rise) or after PatchOptions::maxPatches patches.
/// @param localSize  a vertex's local size (Improver::localSize): a boundary vertex within
///                   kOnSurface of it from its surface slides on it
template <typename Model, typename LocalSize>
PatchReport improveWorstPatches(const Model& model, const Adjacency& incident, const std::vector<Kind>& kind,
                                const std::vector<int>& tag, const LocalSize& localSize, const SurfaceProjector& project,
                                std::vector<Vec3>& points, double conditionTarget, const PatchOptions& options,
                                double gain = 1e-4)
{
    const auto& elements = model.elements();
    if (elements.empty()) return PatchReport{};
    auto at = [&](Index u) -> const Vec3& { return points[u]; };
    // Element e's worst scaled Jacobian (-1 if inverted), into scaled; returns its scores.
    std::vector<double> scaled(elements.size()), condition(elements.size());
    auto score = [&](size_t e) {
        LocalEval ev;
        model.score(e, at, ScoreParams{}, ev);
        scaled[e] = ev.inverted ? -1.0 : ev.minScaled;
        return ev;
    };
    tbb::parallel_for(tbb::blocked_range<size_t>(0, elements.size()), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t e = r.begin(); e != r.end(); ++e) condition[e] = score(e).maxCondition;
    });
    // The ceiling: the target, or the mesh's worst condition number if that is above it.
    conditionTarget = std::max(conditionTarget, *std::max_element(condition.begin(), condition.end()));
    PatchReport report;
    auto worstElement = [&]() { return size_t(std::min_element(scaled.begin(), scaled.end()) - scaled.begin()); };
    report.worstBefore = report.worstAfter = scaled[worstElement()];
    ScoreParams params;
    params.mode = Mode::Worst;
    params.sharpness = options.sharpness;
    params.conditionScale = options.conditionScale;
    std::vector<char> seen(points.size(), 0);
    auto onSurface = [&](Index v) {
        return project && tag[v] >= 0 && (project(points[v], tag[v]) - points[v]).length() <= kOnSurface * localSize(v);
    };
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
        bool lifted = false;
        // The vertices within `grown` element rings of the worst element; the ring last added
        // starts at `frontier`. Each stage grows it to its own rings.
        std::vector<Index> hood(elements[worst].begin(), elements[worst].end());
        for (Index v : hood) seen[v] = 1;
        size_t frontier = 0;
        for (size_t stage = 0, grown = 0; stage < stages.size() && !lifted && report.tried < options.maxPatches;
             ++stage) {
            const int rings = stages[stage].rings;
            for (; grown < size_t(rings); ++grown) {
                const size_t count = hood.size();
                for (size_t i = frontier; i < count; ++i)
                    for (const Index* e = incident.begin(hood[i]); e != incident.end(hood[i]); ++e)
                        for (Index u : elements[*e])
                            if (!seen[u]) {
                                seen[u] = 1;
                                hood.push_back(u);
                            }
                frontier = count;
            }
            std::vector<Index> free;
            for (Index v : hood)
                if (kind[v] == Kind::Free || (kind[v] == Kind::Surface && project && tag[v] >= 0)) free.push_back(v);
            // A patch that cannot move the worst element cannot lift it.
            const auto& corners = elements[worst];
            if (std::none_of(corners.begin(), corners.end(),
                             [&](Index v) { return std::find(free.begin(), free.end(), v) != free.end(); }))
                break;
            std::sort(free.begin(), free.end());
            std::vector<int> surface;
            for (Index v : free)
                surface.push_back(kind[v] == Kind::Free ? kMovesFreely : onSurface(v) ? tag[v] : kMovesTangentially);
            std::vector<Index> around;
            for (Index v : free) around.insert(around.end(), incident.begin(v), incident.end(v));
            std::sort(around.begin(), around.end());
            around.erase(std::unique(around.begin(), around.end()), around.end());

            const LocalEval before = evaluateElements(model, around, at, ScoreParams{});
            double size = 0;
            for (Index e : around) {
                const auto& h = elements[e];
                size += (points[h[0]] - points[h[1]]).length();
            }
            size /= double(around.size());

            Patch<Model> patch(model, points, free, std::move(surface), around, incident, size, project);
            const std::vector<Vec3> saved = patch.save();
            ScoreParams sharper = params;
            sharper.sharpness = params.sharpness * stages[stage].sharper;
            patch.descend(sharper, size, stages[stage].iterations);
            ++report.tried;
            const LocalEval after = evaluateElements(model, around, at, ScoreParams{});
            const double ceiling = std::max(conditionTarget, before.maxCondition);
            const bool better = after.minScaled > before.minScaled + gain && after.maxCondition <= ceiling;
            if (after.inverted == 0 && better) {
                ++report.kept;
                lifted = true;
                for (Index e : around) score(e);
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
