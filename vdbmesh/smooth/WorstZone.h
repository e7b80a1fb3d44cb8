/// @file WorstZone.h
/// @brief The smoother's worst zone, run before the patches on hex meshes: every element under
/// a scaled Jacobian threshold, with its vertices and one ring more, descends the worst-first
/// energy at once. An adaptive mesh's transition templates repeat along the refinement front,
/// each with its corners tied to its neighbours'; one patch at a time lifts them one by one
/// (100 patches: adaptive torus 0.323 -> 0.555, ROI sphere 0.417 -> 0.565), the zone lifts them
/// together (0.618 and 0.591 in 5.7 and 3.0 s). A large zone descends in spatial blocks at
/// once, each stopping and kept on its own (zoneBlocks): the million-hex ROI sphere's zone
/// 18.6 -> 12.9 s, its worst 0.6036 -> 0.6026. After its first round the zone narrows to the
/// elements near its worst (ZoneOptions::band): 12.2 -> 9.6 s, 0.6029. Internal to
/// vdbmesh/smooth.
#pragma once

#include "vdbmesh/smooth/WorstPatches.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdint>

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
    /// once a round of the whole zone lifts the worst by less than minGain. Torus, 150
    /// iterations a round: 0.584, 0.603, 0.609 after rounds 1, 2, 3, 0.618 after 6 (ROI sphere
    /// 0.584, 0.591).
    int rounds = 10;
    /// After the first round the zone narrows to the elements whose worst-first weight,
    /// exp(-sharpness * (q - worst)), is at least exp(-band) (q < worst + band / sharpness,
    /// and under `below`): the others hardly pull on the descent but cost as much as the
    /// rest. A round that lifts the worst by less than minGain is followed by one of the whole
    /// zone again. The million-hex ROI sphere: zone 12.2 -> 9.7 s, worst 0.6026 -> 0.6029 (its
    /// zone after the first round: 3,600-45,000 of 120,000 vertices, except where its worst is
    /// crowded); the adaptive torus, whose worst lies in a crowd, keeps nearly the whole zone
    /// (0.624 -> 0.625). Narrow from the first round, the torus stalls at 0.41 (its worst needs
    /// the wide zone's room once).
    double band = 7.0;
    int iterations = 150;
    /// The first round's sharpness is this times the smoother's (30): a zone holds thousands
    /// of elements near its worst (torus, 2 rings: 1.5x 0.561 over 2 rounds of 50, 3x 0.597
    /// in one round of 200).
    double sharper = 3.0;
    double roundSharper = 1.5;
    double minGain = 1e-3;
    double conditionScale = 1.4; ///< as PatchOptions::conditionScale
    /// The blocks' cube edge, in mean edge lengths of the zone (SmoothOptions::zoneBlockEdges).
    double blockEdges = 128.0;
};

struct ZoneReport {
    int rounds = 0;
    size_t blocks = 0, kept = 0; ///< blocks moved, blocks whose move stayed, over all rounds
    size_t vertices = 0; ///< moved in the first round
    double worstBefore = 0, worstAfter = 0;
};

/// The zone's hood split into blocks that can descend at once: a cube grid of @a edge, moved
/// by @a shift, assigns each vertex the cube of its point. A movable hood vertex joins its cube's
/// block only if every vertex of every element around it lies in that cube, so no element holds
/// free vertices of two blocks, and the blocks' elements are disjoint. The rest wait for a round
/// whose grid is shifted. Blocks in cube order, each sorted.
template <typename Model, typename LocalSize>
std::vector<std::vector<Index>> zoneBlocks(const PatchMesh<Model, LocalSize>& mesh, const std::vector<Index>& hood,
                                           double edge, double shift)
{
    const auto& elements = mesh.elements();
    auto cube = [&](Index u) {
        const Vec3& p = mesh.points[u];
        auto axis = [&](int a) { return uint64_t(int64_t(std::floor((p[a] + shift) / edge)) + (1 << 20)) & 0x1fffff; };
        return (axis(0) << 42) | (axis(1) << 21) | axis(2);
    };
    std::vector<std::pair<uint64_t, Index>> keyed;
    for (Index v : hood) {
        if (!mesh.movable(v)) continue;
        const uint64_t key = cube(v);
        bool inside = true;
        for (const Index* e = mesh.incident.begin(v); inside && e != mesh.incident.end(v); ++e)
            for (Index u : elements[*e])
                if (cube(u) != key) {
                    inside = false;
                    break;
                }
        if (inside) keyed.emplace_back(key, v);
    }
    std::sort(keyed.begin(), keyed.end());
    std::vector<std::vector<Index>> blocks;
    for (size_t i = 0; i < keyed.size(); ++i) {
        if (i == 0 || keyed[i].first != keyed[i - 1].first) blocks.emplace_back();
        blocks.back().push_back(keyed[i].second);
    }
    return blocks;
}

/// Lifts the elements under ZoneOptions::below together (see the file comment), after the first
/// round those within ZoneOptions::band of the worst, unless the last round stalled: the movable
/// vertices (PatchMesh::movable) of those elements and ZoneOptions::rings rings beyond descend
/// the worst-first energy, block by block (zoneBlocks, cubes of ZoneOptions::blockEdges mean
/// edges, the grid shifted by half a cube each round), the blocks at once. From its best iterate
/// (Patch::descend with a ceiling) a block's move stays only if its worst scaled Jacobian rises,
/// nothing inverts and no condition number passes the ceiling: @a conditionTarget or, if
/// higher, the mesh's worst at the start. So the mesh's worst never drops. Each block's sums
/// run in a fixed order and the blocks share no element: the result does not depend on the
/// thread count.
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
    std::vector<char> seen(mesh.points.size(), 0), waiting(mesh.points.size(), 0);
    bool whole = true; // the first round, and one after a round that stalled, take the whole zone
    for (int round = 0; round < options.rounds; ++round, sharpness *= options.roundSharper) {
        const double below =
            whole ? options.below : std::min(options.below, report.worstAfter + options.band / sharpness);
        std::vector<Index> hood;
        for (size_t e = 0; e < elements.size(); ++e)
            if (scaled[e] < below)
                for (Index v : elements[e])
                    if (!seen[v]) {
                        seen[v] = 1;
                        hood.push_back(v);
                    }
        size_t frontier = 0;
        for (int ring = 0; ring < options.rings; ++ring) mesh.grow(hood, frontier, seen);
        for (Index v : hood) seen[v] = 0;
        double edge = 0;
        size_t edges = 0;
        for (Index v : hood)
            for (const Index* e = mesh.incident.begin(v); e != mesh.incident.end(v); ++e, ++edges)
                edge += (mesh.points[elements[*e][0]] - mesh.points[elements[*e][1]]).length();
        if (edges == 0) break;
        edge = options.blockEdges * edge / double(edges);
        const auto blocks = zoneBlocks(mesh, hood, edge, (round % 2 ? 0.75 : 0.25) * edge);
        if (blocks.empty()) break;
        // The movable hood vertices no block took: they wait for the next round's grid.
        for (Index v : hood) waiting[v] = mesh.movable(v);
        for (const auto& block : blocks)
            for (Index v : block) waiting[v] = 0;
        std::vector<char> kept(blocks.size(), 0);
        std::vector<size_t> moved(blocks.size(), 0);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, blocks.size(), 1), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t b = r.begin(); b != r.end(); ++b) {
                auto parts = mesh.parts(blocks[b]);
                if (parts.free.empty()) continue;
                moved[b] = parts.free.size();
                Patch<Model> patch(mesh.model, mesh.points, parts.free, std::move(parts.surface), parts.around,
                                   mesh.project);
                const std::vector<Vec3> saved = patch.save();
                const double ceiling = std::max(conditionTarget, parts.before.maxCondition);
                patch.descend(patchEnergy(sharpness, options.conditionScale, parts.before), parts.size,
                              options.iterations, ceiling, /*resumeStep=*/true);
                const LocalEval after = evaluateElements(mesh.model, parts.around, at, ScoreParams{});
                kept[b] = after.inverted == 0 && after.minScaled > parts.before.minScaled &&
                          after.maxCondition <= ceiling;
                if (!kept[b]) patch.restore(saved);
            }
        });
        ++report.rounds;
        if (round == 0)
            for (size_t m : moved) report.vertices += m;
        const size_t keptBlocks = size_t(std::count(kept.begin(), kept.end(), 1));
        report.kept += keptBlocks;
        report.blocks += blocks.size();
        mesh.scoreAll(scaled, condition);
        const size_t worstAt = size_t(std::min_element(scaled.begin(), scaled.end()) - scaled.begin());
        const double worst = scaled[worstAt];
        const double gained = worst - report.worstAfter;
        report.worstAfter = worst;
        // A worst element held by a block border waits for the shifted grid of the next round.
        bool held = false;
        for (Index v : elements[worstAt]) held = held || waiting[v];
        for (Index v : hood) waiting[v] = 0;
        const bool stalled = gained < options.minGain && !held;
        if (stalled && whole) break;
        whole = stalled;
    }
    return report;
}

} // namespace internal
} // namespace smooth
} // namespace vdbmesh
