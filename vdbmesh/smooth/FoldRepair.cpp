/// @file FoldRepair.cpp
/// @brief repairFoldedHexes (FoldRepair.h): a pattern search per vertex on the folded hexes'
/// Bernstein coefficients, under the smoother's quality guarantees.

#include "vdbmesh/smooth/FoldRepair.h"

#include "vdbmesh/core/ElementGeometry.h"
#include "vdbmesh/quality/JacobianBound.h"
#include "vdbmesh/quality/Quality.h"

#include <algorithm>
#include <limits>

namespace vdbmesh {
namespace smooth {
namespace internal {

namespace {

constexpr double kValid = std::numeric_limits<double>::infinity(); ///< fold measure of a valid hex
/// The fold measure's bound splits the hex 0 or this many times: at 0 (the 27 coefficients) a
/// shallow fold of the MRI scan's level-0 mesh (det J -0.002 where 0.05 is usual) did not move
/// its least coefficient, set far from the fold; at 2 the level-1 mesh's deep fold stalled
/// where 0 repaired it.
constexpr int kFoldDepth = 2;
constexpr int kRounds = 20;                                         ///< rounds over a hex's vertices
constexpr double kSteps[] = {0.25, 0.125, 0.0625, 0.03125, 0.015625}; ///< of the local size

struct Attempt {
    bool relaxed; ///< feature vertices slide on their surface
    int depth;    ///< the fold measure's splits (kFoldDepth)
    bool offSurface = false; ///< boundary vertices move freely, off their surface
};

struct HexState {
    double scaled = 0, condition = 0; ///< Verdict convention
    double fold = kValid;             ///< kValid, or the scaled least Bernstein coefficient (<= 0)
};

class Repairer {
public:
    Repairer(const std::vector<Hex>& hexes, std::vector<Vec3>& points, const std::vector<Kind>& kinds,
             const std::vector<int>& tags, const Adjacency& incident, const SurfaceProjector& project)
        : mHexes(hexes), mPoints(points), mKinds(kinds), mTags(tags), mIncident(incident), mProject(project)
    {
    }

    /// No hex may drop under scaled Jacobian @a floorScaled or rise over condition number
    /// @a ceilingCondition, unless it already was.
    void setLimits(double floorScaled, double ceilingCondition)
    {
        mFloor = std::max(floorScaled, kMinValidCorner);
        mCeiling = ceilingCondition;
    }

    std::array<Vec3, 8> corners(Index h) const
    {
        std::array<Vec3, 8> x;
        for (int k = 0; k < 8; ++k) x[k] = mPoints[mHexes[h][k]];
        return x;
    }

    /// The hex's Verdict measures and (with @a withFold) its fold measure, its bound split
    /// @a depth times.
    HexState state(Index h, int depth, bool withFold = true) const
    {
        const std::array<Vec3, 8> x = corners(h);
        const MetricValues m = hexMetrics(x, Convention::Verdict);
        HexState s;
        s.scaled = m[int(Metric::ScaledJacobian)];
        s.condition = m[int(Metric::Condition)];
        if (withFold) s.fold = foldOf(x, depth);
        return s;
    }

    static double foldOf(const std::array<Vec3, 8>& x, int depth)
    {
        if (validEverywhere(x)) return kValid;
        return std::min(hexScaledJacobianLowerBound(x, depth), 0.0);
    }

    static bool validEverywhere(const std::array<Vec3, 8>& x)
    {
        return hexJacobianBound(x).validity == HexValidity::Positive;
    }

    bool valid(Index h) const { return validEverywhere(corners(h)); }

    /// Mean length of the hex edges at @a v.
    double localSize(Index v) const
    {
        double sum = 0;
        int count = 0;
        for (const Index* h = mIncident.begin(v); h != mIncident.end(v); ++h) {
            const Hex& hex = mHexes[*h];
            const int c = int(std::find(hex.begin(), hex.end(), v) - hex.begin());
            for (int n : kHexCornerNeighbours[c]) {
                sum += (mPoints[hex[n]] - mPoints[v]).length();
                ++count;
            }
        }
        return count ? sum / count : 0.0;
    }

    /// How @a v may move: Free, Surface (projected) or not at all (Fixed); with @a relaxed, a
    /// feature vertex (Edge, Fixed) on one surface slides on it, as the untangler's do.
    Kind moveOf(Index v, bool relaxed) const
    {
        const bool slides = mProject && mTags[v] >= 0;
        switch (mKinds[v]) {
        case Kind::Free: return Kind::Free;
        case Kind::Surface: return slides ? Kind::Surface : Kind::Fixed;
        default: return relaxed && slides ? Kind::Surface : Kind::Fixed;
        }
    }

    /// The best kept move of @a v by the pattern search of @a attempt; whether one was
    /// kept.
    bool improve(Index v, const Attempt& attempt)
    {
        Kind kind = moveOf(v, attempt.relaxed);
        if (attempt.offSurface && kind == Kind::Surface) kind = Kind::Free;
        if (kind == Kind::Fixed) return false;
        const size_t n = mIncident.count(v);
        std::vector<HexState> before(n);
        Outcome now{kValid, std::numeric_limits<double>::infinity()};
        for (size_t i = 0; i < n; ++i) {
            before[i] = state(mIncident.begin(v)[i], attempt.depth);
            now = {std::min(now.fold, before[i].fold), std::min(now.scaled, before[i].scaled)};
        }
        if (now.fold == kValid) return false;
        const Vec3 start = mPoints[v];
        const double size = localSize(v);
        Vec3 best = start;
        Outcome bestOutcome = now;
        for (double step : kSteps)
            for (int dz = -1; dz <= 1; ++dz)
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dx = -1; dx <= 1; ++dx) {
                        if (!dx && !dy && !dz) continue;
                        Vec3 trial = start + Vec3(dx, dy, dz).unitSafe() * (step * size);
                        if (kind == Kind::Surface) trial = mProject(trial, mTags[v]);
                        mPoints[v] = trial;
                        Outcome o;
                        if (outcome(v, before, attempt, o) && o.betterThan(bestOutcome)) {
                            bestOutcome = o;
                            best = trial;
                        }
                    }
        mPoints[v] = best;
        return bestOutcome.betterThan(now);
    }

private:
    /// Around a vertex: the least fold measure and, to choose among moves that leave no fold,
    /// the least scaled Jacobian.
    struct Outcome {
        double fold, scaled;
        bool betterThan(const Outcome& o) const
        {
            return fold > o.fold || (fold == kValid && o.fold == kValid && scaled > o.scaled);
        }
    };

    /// The outcome around @a v at its current position; false where a hex breaks the scaled
    /// Jacobian floor or the condition ceiling, or a hex shown valid everywhere no longer is.
    bool outcome(Index v, const std::vector<HexState>& before, const Attempt& attempt, Outcome& o) const
    {
        o = {kValid, std::numeric_limits<double>::infinity()};
        const Index* around = mIncident.begin(v);
        for (size_t i = 0; i < before.size(); ++i) { // the cheap measures first
            const HexState s = state(around[i], attempt.depth, false);
            if (s.scaled < std::min(before[i].scaled, mFloor)) return false;
            if (s.condition > std::max(before[i].condition, mCeiling)) return false;
            o.scaled = std::min(o.scaled, s.scaled);
        }
        for (size_t i = 0; i < before.size(); ++i) {
            const double fold = foldOf(corners(around[i]), attempt.depth);
            if (before[i].fold == kValid && fold != kValid) return false;
            o.fold = std::min(o.fold, fold);
        }
        return true;
    }

    const std::vector<Hex>& mHexes;
    std::vector<Vec3>& mPoints;
    const std::vector<Kind>& mKinds;
    const std::vector<int>& mTags;
    const Adjacency& mIncident;
    const SurfaceProjector& mProject;
    double mFloor = 0, mCeiling = 0;
};

} // namespace

FoldRepairReport repairFoldedHexes(const std::vector<Hex>& hexes, std::vector<Vec3>& points,
                                   const std::vector<Kind>& kinds, const std::vector<int>& tags,
                                   const Adjacency& incident, const SurfaceProjector& project,
                                   double ceilingCondition)
{
    FoldRepairReport report;
    Repairer repairer(hexes, points, kinds, tags, incident, project);
    // Find them in parallel (the mesh is large, the folds few), repair them in order.
    std::vector<char> folded(hexes.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, hexes.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t h = r.begin(); h != r.end(); ++h) folded[h] = !repairer.valid(Index(h));
    });
    if (std::find(folded.begin(), folded.end(), 1) == folded.end()) return report;
    using Extremes = std::pair<double, double>; // the least scaled Jacobian, the largest condition
    const Extremes worst = tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, hexes.size(), 1024), Extremes(std::numeric_limits<double>::infinity(), 0.0),
        [&](const tbb::blocked_range<size_t>& r, Extremes e) {
            for (size_t h = r.begin(); h != r.end(); ++h) {
                const HexState s = repairer.state(Index(h), 0, false);
                if (s.scaled <= 0) folded[h] = 0; // inverted at Verdict's points: the untangler's
                e = {std::min(e.first, s.scaled), std::max(e.second, s.condition)};
            }
            return e;
        },
        [](Extremes a, Extremes b) { return Extremes(std::min(a.first, b.first), std::max(a.second, b.second)); });
    repairer.setLimits(worst.first, std::max(ceilingCondition, worst.second));
    // Features stay where they are unless the fold needs them (a boundary face of sharp-edge
    // vertices folded over itself): then they slide on their surface; then boundary vertices
    // leave it (where a thin element spans a bump of a scan's surface). The mesh's worst
    // scaled Jacobian holds throughout: attempts that let it drop to the feature floor (0.3)
    // repaired no more of the adaptive MRI mesh's folds (2 of 13 either way) and cost it
    // 0.355 -> 0.351. Each measure (depth 0 and kFoldDepth) in turn.
    const Attempt attempts[] = {{false, 0},      {false, kFoldDepth},      {true, 0},
                                {true, kFoldDepth}, {true, 0, true},      {true, kFoldDepth, true}};
    for (size_t h = 0; h < hexes.size(); ++h) {
        if (!folded[h]) continue;
        ++report.folded;
        // Each attempt starts from the hex as it was; a fold no attempt repairs stays as it was.
        std::array<Vec3, 8> start;
        for (int k = 0; k < 8; ++k) start[k] = points[hexes[h][k]];
        for (const Attempt& attempt : attempts) {
            size_t moves = 0;
            for (int round = 0; round < kRounds && !repairer.valid(Index(h)); ++round) {
                bool moved = false;
                for (Index v : hexes[h])
                    if (repairer.improve(v, attempt)) {
                        moved = true;
                        ++moves;
                    }
                if (!moved) break;
            }
            if (repairer.valid(Index(h))) {
                ++report.repaired;
                report.moves += moves;
                break;
            }
            for (int k = 0; k < 8; ++k) points[hexes[h][k]] = start[k];
        }
    }
    return report;
}

} // namespace internal
} // namespace smooth
} // namespace vdbmesh
