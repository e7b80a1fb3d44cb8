#include "vdbmesh/contour/StartingLevel.h"

#include "vdbmesh/contour/Domain.h"
#include "vdbmesh/contour/LeafBlock.h"
#include "vdbmesh/contour/MaterialPoints.h"

#include "vdbmesh/core/Error.h"

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tree/LeafManager.h>

#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

namespace vdbmesh {

namespace {

using namespace contour;
using openvdb::Coord;

struct SignTestFailure {
    size_t count = 0;
    Coord first{std::numeric_limits<int>::max()}; ///< smallest failing midpoint (level-k coords)
};

/// The origins of the leaves of @a points that hold both material and non-material points.
std::vector<Coord> mixedLeaves(const openvdb::MaskTree& points)
{
    std::vector<Coord> origins;
    for (auto it = points.cbeginLeaf(); it; ++it)
        if (!it->isValueMaskOn() && !it->isValueMaskOff()) origins.push_back(it->origin());
    return origins;
}

/// Midpoints of level k+1's edges, faces and cubes whose sign no corner of their coarse
/// element shares. A midpoint's corner one step back along each odd axis lies in the
/// midpoint's own leaf (its odd coordinates are 1, 3, 5 or 7 there), so only leaves holding
/// both signs hold failures (never tiles); they are scanned a z row at a time on the points'
/// mask bytes, each midpoint once.
SignTestFailure signTest(const openvdb::MaskTree& points)
{
    const std::vector<Coord> origins = mixedLeaves(points);
    // Row bit k is z = k - 1 (LeafBlock::zRow); the leaf's own z = 0..7 by parity of z.
    constexpr unsigned kEvenZ = 0x0AAu, kOddZ = 0x154u;
    auto reduce = [&](const tbb::blocked_range<size_t>& r, SignTestFailure f) {
        openvdb::tree::ValueAccessor<const openvdb::MaskTree> acc(points);
        LeafBlock<openvdb::MaskTree> block;
        for (size_t n = r.begin(); n != r.end(); ++n) {
            block.read(acc, origins[n]);
            const ZRows zRow(block);
            for (int x = 0; x < 8; ++x)
                for (int y = 0; y < 8; ++y) {
                    const unsigned sign = zRow(x, y);
                    const bool px = x & 1, py = y & 1;
                    unsigned failing = 0;
                    for (int pz = 0; pz < 2; ++pz) {
                        if (!px && !py && !pz) continue; // coarse grid points
                        unsigned shared = 0;
                        for (int sx = px ? -1 : 0; sx <= (px ? 1 : 0); sx += 2)
                            for (int sy = py ? -1 : 0; sy <= (py ? 1 : 0); sy += 2) {
                                const unsigned row = zRow(x + sx, y + sy);
                                if (pz) shared |= ~((row >> 1) ^ sign) | ~((row << 1) ^ sign);
                                else shared |= ~(row ^ sign);
                            }
                        failing |= ~shared & (pz ? kOddZ : kEvenZ);
                    }
                    for (; failing; failing &= failing - 1) {
                        const Coord q = origins[n].offsetBy(x, y, __builtin_ctz(failing) - 1);
                        ++f.count;
                        if (q < f.first) f.first = q;
                    }
                }
        }
        return f;
    };
    auto join = [](SignTestFailure a, const SignTestFailure& b) {
        a.count += b.count;
        if (b.first < a.first) a.first = b.first;
        return a;
    };
    return tbb::parallel_reduce(tbb::blocked_range<size_t>(0, origins.size()), SignTestFailure{}, reduce, join);
}

/// The coarsest level k <= @a maxLevel whose contour keeps level 0's topology, and why not k+1.
/// @a extent gets the smallest side (voxels) of level 0's material bounding box.
LevelChoice coarsestSameTopology(const Volume& volume, const ContourOptions& options, bool hexMesh,
                                 int maxLevel, int& extent)
{
    ContourOptions o = options;
    o.level = 0;
    // Each level's points serve twice: as the coarser of one pair, then the finer of the next.
    openvdb::MaskTree::Ptr points = materialPoints(makeDomain(volume, o, hexMesh), Voxelize::None);
    openvdb::CoordBBox box;
    points->evalActiveVoxelBoundingBox(box);
    extent = box.empty() ? 0 : box.dim()[box.minExtent()];
    for (int k = 0; k < maxLevel; ++k) {
        // Level k + 1's points are level k's at even coordinates (the domain's test is the
        // same at every level; only its level range can fail where level 0's did not).
        o.level = k + 1;
        if (o.level > 12) makeDomain(volume, o, hexMesh);
        openvdb::MaskTree::Ptr coarser = coarserMaterialPoints(*points, Voxelize::None);
        std::ostringstream why;
        // The coarser level must still hold some material point (else its mesh is empty).
        if (coarser->empty()) {
            why << "level " << k + 1 << " has no material point";
            return LevelChoice{k, why.str()};
        }
        const SignTestFailure f = signTest(*points);
        if (f.count > 0) {
            o.level = k;
            const Domain domain = makeDomain(volume, o, hexMesh);
            const Vec3 at = domain.indexToWorld(fine(f.first, domain.stride).asVec3d());
            why << "level " << k + 1 << " would change the topology: " << f.count
                << " sign-test failure(s), the first near world (" << at.x() << ", " << at.y()
                << ", " << at.z() << ")";
            return LevelChoice{k, why.str()};
        }
        points = std::move(coarser);
    }
    return LevelChoice{maxLevel, "the coarsest allowed, maxlevel=" + std::to_string(maxLevel) +
                                     "; all finer levels agree"};
}

/// The isovalues of the grid surfaces bounding the domain (one, or two for an interval).
std::vector<double> gridIsovalues(const Volume& volume, const ContourOptions& options, bool hexMesh)
{
    std::vector<double> isos;
    for (const Term& t : makeDomain(volume, options, hexMesh).terms)
        if (t.kind == Term::Kind::Grid) isos.push_back(t.requestedIso);
    return isos;
}

} // namespace

double surfaceDeviation(const Volume& volume, double iso, const QuadMesh& mesh)
{
    const openvdb::FloatGrid& grid = *volume.grid;
    const openvdb::math::Transform& xform = grid.transform();
    const double voxel = voxelSize(volume);
    // A level set holds F only in its band; a point beyond it is at least a band away.
    const bool levelSet = grid.getGridClass() == openvdb::GRID_LEVEL_SET;
    const double band = std::abs(double(grid.background()));
    const double beyondBand = (levelSet ? band : 0.0) / voxel + 1.0;
    const openvdb::math::MapBase& map = *xform.baseMap(); // not a shared_ptr copy per point
    // F - iso and its world gradient at @a world (trilinear F, central differences half a
    // voxel each side); false beyond a level set's band or where F is flat.
    auto sample = [&](HalfVoxelStencil& stencil, const openvdb::FloatGrid::ConstAccessor& acc, const Vec3& world,
                      double& offset, Vec3& gradient) {
        const Vec3 i = xform.worldToIndex(world);
        stencil.read(acc, i);
        offset = double(stencil.sample(i)) - iso;
        if (levelSet && std::abs(offset + iso) >= 0.9 * band) return false;
        float lo[3], hi[3];
        stencil.halfSteps(i, lo, hi); // sample() half a voxel either way, the same bits
        const Vec3 g(double(hi[0]) - double(lo[0]), double(hi[1]) - double(lo[1]), double(hi[2]) - double(lo[2]));
        gradient = map.applyIJT(g, world);
        return gradient.lengthSqr() > 0;
    };
    // The level's surface is measured with its vertices on the isosurface (Newton steps of at
    // most a voxel): what the level can resolve, not where the contour's validity passes left
    // a few vertices (on a torus at voxel 0.005 they strayed 4 voxels at level 3, 0.7 at level
    // 1, while level 3's surface through its projected vertices stays within 0.16).
    std::vector<Vec3> onSurface(mesh.points.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, mesh.points.size()), [&](const tbb::blocked_range<size_t>& r) {
        const openvdb::FloatGrid::ConstAccessor acc = grid.getConstAccessor();
        HalfVoxelStencil stencil;
        for (size_t v = r.begin(); v != r.end(); ++v) {
            Vec3 x = mesh.points[v];
            double offset;
            Vec3 g;
            for (int step = 0; step < 16 && sample(stencil, acc, x, offset, g); ++step) {
                const Vec3 move = (-offset / g.lengthSqr()) * g;
                const double length = move.length() / voxel;
                if (length < 1e-3) break;
                x += length > 1.0 ? move * (1.0 / length) : move;
            }
            onSurface[v] = x;
        }
    });
    auto reduce = [&](const tbb::blocked_range<size_t>& r, double worst) {
        const openvdb::FloatGrid::ConstAccessor acc = grid.getConstAccessor();
        HalfVoxelStencil stencil;
        auto deviation = [&](const Vec3& world) {
            double offset;
            Vec3 g;
            if (!sample(stencil, acc, world, offset, g)) return beyondBand;
            return std::abs(offset) / g.length() / voxel;
        };
        for (size_t q = r.begin(); q != r.end(); ++q) {
            const Quad& quad = mesh.quads[q];
            Vec3 centre(0.0);
            for (int c = 0; c < 4; ++c) {
                const Index a = quad[c], b = quad[(c + 1) % 4];
                centre += 0.25 * onSurface[a];
                // A closed surface walks each edge twice, once each way: measured once.
                if (a < b) worst = std::max(worst, deviation(0.5 * (onSurface[a] + onSurface[b])));
            }
            worst = std::max(worst, deviation(centre));
        }
        return worst;
    };
    return tbb::parallel_reduce(tbb::blocked_range<size_t>(0, mesh.quads.size(), 256), 0.0, reduce,
                                [](double a, double b) { return std::max(a, b); });
}

LevelChoice selectStartingLevel(const Volume& volume, const ContourOptions& options, bool hexMesh,
                                int maxLevel, QuadMesh* surface, ContourReport* surfaceReport)
{
    int extent = 0;
    const LevelChoice topology = coarsestSameTopology(volume, options, hexMesh, maxLevel, extent);
    const double tol = options.levelTolerance;
    std::ostringstream why;
    why << "level=auto: level ";
    if (topology.level == 0 || !(tol > 0) || !std::isfinite(tol)) {
        why << topology.level << " (" << topology.why << ")";
        return LevelChoice{topology.level, why.str()};
    }
    // However flat the surface, a shape gets kCellsAcross cells across its smallest side: a box
    // as one hex is exact but leaves a solver nothing to work with.
    constexpr int kCellsAcross = 8;
    int bound = topology.level;
    std::string boundWhy = topology.why;
    while (bound > 0 && (extent >> bound) < kCellsAcross) --bound;
    if (bound < topology.level)
        boundWhy = "level " + std::to_string(bound + 1) + " would give fewer than " +
                   std::to_string(kCellsAcross) + " cells across the shape's smallest side, " +
                   std::to_string(extent) + " voxels";
    // Top down from that bound: the first level whose surface, at its edge midpoints and quad
    // centres, stays within tol voxels of every grid isosurface.
    const std::vector<double> isos = gridIsovalues(volume, options, hexMesh);
    std::ostringstream strays;
    // A quad surface of one isovalue is the surface measured here: it is kept for the caller.
    const bool keep = surface && !hexMesh && isos.size() == 1;
    for (int k = bound; k > 0; --k) {
        double worst = 0.0;
        QuadMesh measured;
        ContourReport measuredReport;
        for (double iso : isos) {
            // The isosurface alone, as a quad surface (whatever region the hex mesh fills).
            ContourOptions o = options;
            o.autoLevel = false;
            o.level = k;
            o.iso = iso;
            o.region = Region::Interior;
            o.iso2.reset();
            o.sphereRadius.reset();
            try {
                measured = contourQuads(volume, o, &measuredReport);
                worst = std::max(worst, surfaceDeviation(volume, iso, measured));
            } catch (const InputError&) {
                worst = std::numeric_limits<double>::infinity(); // no surface at this level
            }
        }
        if (worst <= tol) {
            if (keep) {
                *surface = std::move(measured);
                if (surfaceReport) *surfaceReport = std::move(measuredReport);
            }
            why << k << " (its surface stays within " << worst << " voxel of the isosurface, eps="
                << tol << strays.str() << "; " << boundWhy << ")";
            return LevelChoice{k, why.str()};
        }
        strays.str("");
        strays << "; level " << k << "'s surface strays " << worst << " voxel";
    }
    if (bound == 0) why << "0 (" << boundWhy << ")";
    else why << "0 (" << strays.str().substr(2) << ", over eps=" << tol << "; " << boundWhy << ")";
    return LevelChoice{0, why.str()};
}

} // namespace vdbmesh
