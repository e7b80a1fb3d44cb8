/// @file Smooth.cpp
/// @brief smoothHexMesh and smoothQuadMesh (Smooth.h): the driver that classifies the vertices,
/// runs the improvement engine (LocalImprover.h) on an element model (ElementModels.h) and
/// measures before and after.

#include "vdbmesh/smooth/Smooth.h"

#include "vdbmesh/core/ElementGeometry.h"
#include "vdbmesh/core/Error.h"
#include "vdbmesh/quality/Quality.h"
#include "vdbmesh/smooth/ElementModels.h"
#include "vdbmesh/smooth/FoldRepair.h"
#include "vdbmesh/smooth/WorstZone.h"

#include <sstream>
#include <type_traits>

namespace vdbmesh {

namespace {

using namespace smooth::internal;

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
        if (options.moveBoundary) {
            // The first settle ran on the unsmoothed mesh, where many boundary vertices could go
            // only part of the way (their interior neighbours not yet moved); the optimizer's
            // candidates are projected, but a vertex off its surface only gets there if a whole
            // move pays off. Now the interior has made room: settle again, as the tether rounds
            // do (no element under the scaled Jacobian target unless it already was, none over
            // the condition target), so their gains stay.
            StageClock settleClock(&r.times);
            const size_t resettled = improver.settleOnSurface(&options.targetScaledJacobian);
            settleClock.mark("final settle");
            if (resettled)
                r.notes.push_back("optimization: " + std::to_string(resettled) +
                                  " boundary vertices moved (toward) onto their surface at the end");
        }
        const bool zone = options.zoneRounds > 0 && std::is_same_v<Model, HexModel>;
        if ((zone || options.worstPatches > 0) && options.worstPasses > 0) {
            const auto localSize = [&improver](Index v) { return improver.localSize(v); };
            const SurfaceProjector slide = options.moveBoundary ? project : SurfaceProjector();
            const PatchMesh<Model, decltype(localSize)> patchMesh{
                model, improver.incident(), improver.kinds(), improver.tags(), localSize, slide, mesh.points,
                &improver.relaxedKinds(), options.featureFloor};
            if (zone) {
                // Where one vertex at a time stalled: the elements under the zone's threshold,
                // an adaptive mesh's transition templates tied along the refinement front,
                // move together (WorstZone.h).
                StageClock zoneClock(&r.times);
                ZoneOptions zoneOptions;
                zoneOptions.rounds = options.zoneRounds;
                zoneOptions.blockEdges = options.zoneBlockEdges;
                const ZoneReport zoned = improveWorstZone(patchMesh, options.targetCondition, zoneOptions,
                                                          options.sharpness);
                zoneClock.mark("worst zone");
                r.zoneBlocks = zoned.blocks;
                if (zoned.worstAfter > zoned.worstBefore)
                    r.notes.push_back("optimization: the " + std::to_string(zoned.vertices) +
                                      " vertices of elements under scaled Jacobian " +
                                      std::to_string(zoneOptions.below) + " and one ring more moved together, " +
                                      std::to_string(zoned.blocks) + " blocks in " + std::to_string(zoned.rounds) +
                                      " rounds (" + std::to_string(zoned.kept) + " kept), lifting the worst scaled Jacobian " +
                                      std::to_string(zoned.worstBefore) + " -> " + std::to_string(zoned.worstAfter));
            }
            if (options.worstPatches > 0) {
                // Last: the vertices around the worst element move together (WorstPatches.h),
                // never past the condition target or the mesh's worst.
                StageClock patchClock(&r.times);
                PatchOptions patchOptions;
                patchOptions.maxPatches = options.worstPatches;
                patchOptions.sharpness = options.sharpness;
                const PatchReport patches = improveWorstPatches(patchMesh, options.targetCondition, patchOptions);
                patchClock.mark("worst patches");
                if (patches.worstAfter > patches.worstBefore)
                    r.notes.push_back("optimization: " + std::to_string(patches.kept) + " of " +
                                      std::to_string(patches.tried) +
                                      " patches around the worst element, their vertices moved together, lifted "
                                      "the worst scaled Jacobian " +
                                      std::to_string(patches.worstBefore) + " -> " +
                                      std::to_string(patches.worstAfter));
            }
        }
        if constexpr (std::is_same_v<Model, HexModel>) {
            // Verdict's 9 points can all be positive around a fold between them (an edge
            // midpoint, a face centre): the whole-element bound finds those, and a last search
            // moves their vertices until it shows them valid everywhere.
            StageClock foldClock(&r.times);
            const FoldRepairReport folds =
                repairFoldedHexes(model.elements(), mesh.points, improver.kinds(), improver.tags(),
                                  improver.incident(), options.moveBoundary ? project : SurfaceProjector(),
                                  options.targetCondition);
            foldClock.mark("fold repair");
            r.foldedBefore = folds.folded;
            if (folds.folded)
                r.notes.push_back("optimization: " + std::to_string(folds.repaired) + " of " +
                                  std::to_string(folds.folded) +
                                  " hexes folded between Verdict's points (Jacobian <= 0 inside, by its "
                                  "Bernstein bound) made valid everywhere (" +
                                  std::to_string(folds.moves) + " vertex moves)");
        }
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
    r.foldedAfter = after.foldedInside + after.undecidedInside;
    r.minScaledJacobianAfter = after.metrics[int(Metric::ScaledJacobian)].worst;
    r.maxConditionAfter = after.metrics[int(Metric::Condition)].worst;
    clock.mark("measure");
    if (r.foldedAfter)
        r.notes.push_back("WARNING: " + std::to_string(r.foldedAfter) +
                          " hex(es) fold inside (Jacobian <= 0 between Verdict's points, or not shown positive)");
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
    model.reference.reserve(mesh.quads.size());
    for (const Quad& q : mesh.quads)
        model.reference.push_back((mesh.points[q[2]] - mesh.points[q[0]]).cross(mesh.points[q[3]] - mesh.points[q[1]]));
    runSmoothing(mesh, model, std::move(kind), std::move(tag), std::move(feature), std::move(weak), project,
                 options, r);
}

} // namespace vdbmesh
