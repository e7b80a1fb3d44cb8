/// @file WorstZone.h
/// @brief The smoother's worst zone, run before the patches on hex meshes: every element under
/// a scaled Jacobian threshold, with its vertices and one ring more, descends the worst-first
/// energy at once. An adaptive mesh's transition templates repeat along the refinement front,
/// each with its corners tied to its neighbours'; one patch at a time lifts them one by one
/// (100 patches: adaptive torus 0.323 -> 0.555, ROI sphere 0.417 -> 0.565), the zone lifts them
/// together (0.618 and 0.591 in 5.7 and 3.0 s). Internal to vdbmesh/smooth.
#pragma once

#include "vdbmesh/smooth/WorstPatches.h"

namespace vdbmesh {
namespace smooth {
namespace internal {

struct ZoneOptions {
    /// Elements under this scaled Jacobian make the zone: the target 0.6 and a margin, so the
    /// elements just above the worst move with it (0.6 / 0.65 / 0.7, one round of 100 / 100 /
    /// 300 iterations, adaptive torus: 0.569 / 0.563 / 0.600; 0.65 and 3 rounds: 0.613).
    double below = 0.65;
    /// Element rings added around them: 0 / 1 / 2 gave 0.544 / 0.569 / 0.572 (torus, one
    /// round of 100 or 200 iterations), at 1.1 / 1.0 / 1.4 s.
    int rings = 1;
    /// Rounds, each on the zone of the last one's result, sharper by roundSharper; they stop
    /// once a round lifts the worst by less than minGain. Torus, 150 iterations a round:
    /// 0.584, 0.603, 0.609 after rounds 1, 2, 3, 0.618 after 6 (ROI sphere 0.584, 0.591).
    int rounds = 6;
    int iterations = 150;
    /// The first round's sharpness is this times the smoother's (30): a zone holds thousands
    /// of elements near its worst (torus, 2 rings: 1.5x 0.561 over 2 rounds of 50, 3x 0.597
    /// in one round of 200).
    double sharper = 3.0;
    double roundSharper = 1.5;
    double minGain = 1e-3;
    double conditionScale = 1.4; ///< as PatchOptions::conditionScale
};

struct ZoneReport {
    int rounds = 0, kept = 0;
    size_t vertices = 0; ///< moved in the first round
    double worstBefore = 0, worstAfter = 0;
};

/// Lifts the elements under ZoneOptions::below together (see the file comment): the movable
/// vertices (PatchMesh::movable) of those elements and ZoneOptions::rings rings beyond descend
/// the worst-first energy jointly; from its best iterate (Patch::descend with a ceiling) the
/// move stays only if the zone's worst scaled Jacobian rises, nothing inverts and
/// no condition number passes the ceiling: @a conditionTarget or, if higher, the mesh's worst
/// at the start. So the mesh's worst never drops. The elements are scored in parallel and
/// summed in order: the result does not depend on the thread count.
template <typename Model, typename LocalSize>
ZoneReport improveWorstZone(const PatchMesh<Model, LocalSize>& mesh, double conditionTarget,
                            const ZoneOptions& options, double sharpness)
{
    const auto& elements = mesh.elements();
    ZoneReport report;
    if (elements.empty()) return report;
    auto at = [&](Index u) -> const Vec3& { return mesh.points[u]; };
    std::vector<double> scaled, condition;
    mesh.scoreAll(scaled, condition);
    conditionTarget = std::max(conditionTarget, *std::max_element(condition.begin(), condition.end()));
    report.worstBefore = report.worstAfter = *std::min_element(scaled.begin(), scaled.end());
    sharpness *= options.sharper;
    std::vector<char> seen(mesh.points.size(), 0);
    for (int round = 0; round < options.rounds; ++round, sharpness *= options.roundSharper) {
        std::vector<Index> hood;
        for (size_t e = 0; e < elements.size(); ++e)
            if (scaled[e] < options.below)
                for (Index v : elements[e])
                    if (!seen[v]) {
                        seen[v] = 1;
                        hood.push_back(v);
                    }
        size_t frontier = 0;
        for (int ring = 0; ring < options.rings; ++ring) mesh.grow(hood, frontier, seen);
        for (Index v : hood) seen[v] = 0;
        auto parts = mesh.parts(hood);
        if (parts.free.empty()) break;
        if (round == 0) report.vertices = parts.free.size();
        Patch<Model> patch(mesh.model, mesh.points, parts.free, std::move(parts.surface), parts.around,
                           mesh.project);
        const std::vector<Vec3> saved = patch.save();
        const double ceiling = std::max(conditionTarget, parts.before.maxCondition);
        patch.descend(patchEnergy(sharpness, options.conditionScale, parts.before), parts.size, options.iterations,
                      ceiling);
        ++report.rounds;
        const LocalEval after = evaluateElements(mesh.model, parts.around, at, ScoreParams{});
        const bool kept =
            after.inverted == 0 && after.minScaled > parts.before.minScaled && after.maxCondition <= ceiling;
        if (!kept) {
            patch.restore(saved);
            break;
        }
        ++report.kept;
        mesh.scoreAll(scaled, condition);
        const double worst = *std::min_element(scaled.begin(), scaled.end());
        const double gained = worst - report.worstAfter;
        report.worstAfter = worst;
        if (gained < options.minGain) break;
    }
    return report;
}

} // namespace internal
} // namespace smooth
} // namespace vdbmesh
