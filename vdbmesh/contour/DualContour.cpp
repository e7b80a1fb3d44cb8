#include "vdbmesh/contour/DualContour.h"

#include "vdbmesh/contour/CellVertices.h"
#include "vdbmesh/contour/Domain.h"
#include "vdbmesh/contour/Elements.h"
#include "vdbmesh/contour/MaterialPoints.h"
#include "vdbmesh/contour/StartingLevel.h"
#include "vdbmesh/contour/VertexPlacement.h"
#include "vdbmesh/core/Error.h"
#include "vdbmesh/core/LargeArrays.h"

#include <openvdb/tools/Statistics.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

namespace vdbmesh {

namespace {

using namespace contour;

void noCrossing(const Domain& domain, const Volume& volume)
{
    const openvdb::math::MinMax<float> range = openvdb::tools::minMax(volume.grid->tree());
    const float lo = range.min(), hi = range.max();
    std::ostringstream os;
    os << "no crossing of the isovalue";
    if (domain.terms.size() && domain.terms[0].kind == Term::Kind::Grid)
        os << " " << domain.terms[0].requestedIso;
    os << " at level " << domain.stride << " voxel(s) per cell (the data range is [" << lo << ", "
       << hi << "]; choose iso= inside it, or a finer level=)";
    throw InputError(volume.source, os.str());
}

/// A level set's values stop at +-background past its narrow band. Where an isovalue lies within
/// a voxel of that edge, its crossings' normals come from clamped values (a sphere's iso=-0.3
/// with a 3-voxel band at voxel 0.1: the inner surface moved by 0.08, a tenth of its radius), so
/// the report says so, once.
void noteBandEdge(const Domain& domain, const Volume& volume, ContourReport& report)
{
    if (volume.grid->getGridClass() != openvdb::GRID_LEVEL_SET) return;
    const double band = std::abs(double(volume.grid->background())), voxel = voxelSize(volume);
    for (const Term& term : domain.terms) {
        if (term.kind != Term::Kind::Grid || !(std::abs(term.requestedIso) > band - voxel)) continue;
        std::ostringstream os;
        os << "WARNING: iso=" << term.requestedIso << " lies within a voxel of the level set's narrow-band edge "
           << "(its values stop at +-" << band << ", " << band / voxel << " voxels): the surface there follows "
           << "clamped values; choose |iso| <= " << std::max(0.0, band - voxel)
           << ", or a level set with a wider band (width= where vdbmesh converts one)";
        if (std::find(report.notes.begin(), report.notes.end(), os.str()) == report.notes.end())
            report.notes.push_back(os.str());
    }
}

/// The stages both meshes share: points, repair, cells, vertices, boundary quads.
struct Contour {
    Domain domain;
    openvdb::MaskTree::Ptr points;
    openvdb::MaskTree::Ptr surface; ///< points with a non-material face neighbour
    CellVertices cells;
    BoundaryQuads quads;
};

Contour runContour(const Volume& volume, const ContourOptions& options, bool hexMesh,
                ContourReport& report)
{
    Contour c;
    const ContourOptions chosen = resolveLevel(volume, options, hexMesh, &report);
    StageClock clock(&report.times);
    c.domain = makeDomain(volume, chosen, hexMesh);
    noteBandEdge(c.domain, volume, report);
    c.points = materialPoints(c.domain, hexMesh ? Voxelize::All : Voxelize::Boundary);
    report.level = chosen.level;
    clock.mark("material points");
    report.addedPoints = makeWellComposed(*c.points, c.domain, &c.surface);
    if (report.addedPoints)
        report.notes.push_back("repaired non-manifold grid-point patterns (points touching only "
                               "along an edge or at a corner) by adding " +
                               std::to_string(report.addedPoints) + " grid point(s)");
    clock.mark("manifold repair (and surface points)");
    c.cells = buildCellVertices(c.domain, *c.points, hexMesh ? *c.points : *c.surface, hexMesh, options.project);
    clock.mark("cell vertices (QEF)");
    c.quads = buildBoundaryQuads(c.domain, *c.points, *c.surface, c.cells);
    clock.mark("boundary quads");
    if (c.quads.quads.empty()) noCrossing(c.domain, volume);
    report.boundaryCells = c.cells.boundaryCount;
    return c;
}

/// Per-vertex arrays later stages need: which surface a boundary vertex lies on (-1 inside) and
/// its QEF rank (1 smooth patch, 2 sharp edge, 3 corner; 0 inside).
std::vector<DataArray> vertexArrays(const CellVertices& cells)
{
    const size_t n = cells.tag.size();
    std::vector<DataArray> arrays(2);
    arrays[0].name = "surface";
    arrays[1].name = "feature_rank";
    resizeLarge(arrays[0].values, n);
    resizeLarge(arrays[1].values, n);
    double* surface = arrays[0].values.data();
    double* rank = arrays[1].values.data();
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t v = r.begin(); v != r.end(); ++v) {
            surface[v] = cells.boundary[v] ? cells.tag[v] : -1;
            rank[v] = cells.boundary[v] ? cells.rank[v] : 0;
        }
    });
    return arrays;
}

/// Boundary vertices onto the surface (options.project) where no element inverts, else only
/// pulled toward their cell centres where an element would be invalid.
template <typename Validity>
void placeValidly(Contour& c, const Validity& valid, const IndexList& movable, const ContourOptions& options,
                  ContourReport& r, StageClock& clock)
{
    if (!options.project) {
        r.pulledToCenter = keepValid(c.domain, c.cells, valid, movable);
        clock.mark("validity");
        return;
    }
    const SettleResult s = settleOntoSurface(c.domain, c.cells, valid, movable);
    r.projected = s.moved;
    r.projectionKept = s.kept;
    r.pulledToCenter = s.pulled;
    clock.mark("projection and validity");
}

} // namespace

ContourOptions resolveLevel(const Volume& volume, const ContourOptions& options, bool hexMesh,
                            ContourReport* report, QuadMesh* surface)
{
    ContourOptions chosen = options;
    if (!options.autoLevel) return chosen;
    const auto start = std::chrono::steady_clock::now();
    ContourReport measured;
    const LevelChoice choice =
        selectStartingLevel(volume, options, hexMesh, options.maxLevel, surface, &measured);
    chosen.level = choice.level;
    chosen.autoLevel = false;
    if (!report) return chosen;
    report->notes.push_back(choice.why);
    // The level's own contouring, when kept, reports its stages apart from the choice.
    const bool kept = surface && !surface->quads.empty();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    report->times.add("starting level", seconds - (kept ? measured.times.total() : 0.0));
    if (kept) {
        for (const auto& stage : measured.times.stages) report->times.add(stage.first, stage.second);
        report->level = measured.level;
        report->boundaryCells = measured.boundaryCells;
        report->addedPoints = measured.addedPoints;
        report->projected = measured.projected;
        report->projectionKept = measured.projectionKept;
        report->pulledToCenter = measured.pulledToCenter;
        report->notes.insert(report->notes.end(), measured.notes.begin(), measured.notes.end());
    }
    return chosen;
}

QuadMesh contourQuads(const Volume& volume, const ContourOptions& options, ContourReport* report)
{
    ContourReport local;
    ContourReport& r = report ? *report : local;
    if (options.autoLevel) {
        // The level choice contours the chosen level's surface to measure it: that is the result.
        QuadMesh chosen;
        const ContourOptions resolved = resolveLevel(volume, options, false, &r, &chosen);
        if (!chosen.quads.empty()) return chosen;
        return contourQuads(volume, resolved, &r);
    }
    Contour c = runContour(volume, options, false, r);
    StageClock clock(&r.times);

    QuadValidity valid{&c.quads};
    const IndexList movable = movableElements(c.cells, valid, c.quads.quads.size());
    placeValidly(c, valid, movable, options, r, clock);
    // Done with: its memory goes to the mesh arrays below instead of fresh pages.
    releaseLarge(c.cells.projected);

    QuadMesh mesh;
    mesh.pointData = vertexArrays(c.cells);
    mesh.points = std::move(c.cells.positions);
    mesh.quads = std::move(c.quads.quads);
    mesh.tags = std::move(c.quads.tags);
    mesh.surfaces = c.domain.surfaceNames;
    clock.mark("mesh arrays");
    return mesh;
}

HexMesh contourHexes(const Volume& volume, const ContourOptions& options, ContourReport* report)
{
    ContourReport local;
    ContourReport& r = report ? *report : local;
    Contour c = runContour(volume, options, true, r);
    StageClock clock(&r.times);
    std::vector<Hex> hexes = buildHexes(c.domain, *c.points, c.cells);
    clock.mark("hexes");

    HexValidity valid{&hexes};
    const IndexList movable = movableElements(c.cells, valid, hexes.size());
    placeValidly(c, valid, movable, options, r, clock);
    releaseLarge(c.cells.projected); // as for quads

    HexMesh mesh;
    mesh.pointData = vertexArrays(c.cells);
    mesh.points = std::move(c.cells.positions);
    mesh.hexes = std::move(hexes);
    mesh.boundary = std::move(c.quads.quads);
    mesh.boundaryTags = std::move(c.quads.tags);
    mesh.surfaces = c.domain.surfaceNames;
    clock.mark("mesh arrays");
    return mesh;
}

} // namespace vdbmesh
