#include "vdbmesh/contour/CellVertices.h"

#include "vdbmesh/contour/LeafBlock.h"
#include "vdbmesh/contour/Qef.h"
#include "vdbmesh/core/LargeArrays.h"

#include <openvdb/tree/LeafManager.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>

namespace vdbmesh {
namespace contour {

namespace {

using openvdb::Coord;
using CellLeaves = openvdb::tree::LeafManager<openvdb::MaskTree>;
using PointAccessor = openvdb::tree::ValueAccessor<const openvdb::MaskTree>;

Coord corner(const Coord& c, int i) { return c.offsetBy(i & 1, (i >> 1) & 1, (i >> 2) & 1); }

/// Keeps the cells to mesh (their bits on in the cell leaves), numbers the leaves, writes each
/// leaf's row starts counted from the leaf's first cell (CellIndex::rowStart) and its kept
/// cells' corner bits in offset order (bit i: corner i is material; kCellsPerLeaf a leaf), and
/// counts them per leaf. Works a z row of eight cells at a time on the points' mask bytes.
constexpr size_t kCellsPerLeaf = 512;
struct ClassifyCells {
    const openvdb::MaskTree* points;
    const CellLeaves* leaves;
    bool withInterior;
    CellIndex* index;
    FilledArray<unsigned char>* corners;
    std::vector<size_t>* counts;
    std::vector<size_t>* boundaryCounts; ///< per leaf: how many of its kept cells are boundary

    void operator()(const tbb::blocked_range<size_t>& range) const
    {
        PointAccessor acc(*points);
        LeafBlock<openvdb::MaskTree> block;
        for (size_t n = range.begin(); n != range.end(); ++n) {
            auto& leaf = leaves->leaf(n);
            block.read(acc, leaf.origin());
            // Point rows (x, y, z = 0..8) of the cells' corners, x and y in 0..8.
            unsigned rows[9][9];
            for (int x = 0; x < 9; ++x)
                for (int y = 0; y < 9; ++y)
                    rows[x][y] = block.zByte(x, y, 0) | ((block.zByte(x, y, 8) & 1u) << 8);
            size_t count = 0, boundary = 0;
            leaf.setTransientData(openvdb::Index32(n));
            uint32_t* rowStart = &index->rowStart[n * CellIndex::kRows];
            unsigned char* cornersOf = &(*corners)[n * kCellsPerLeaf];
            for (int x = 0; x < 8; ++x)
                for (int y = 0; y < 8; ++y) {
                    rowStart[x * 8 + y] = uint32_t(count);
                    const unsigned r[4] = {rows[x][y], rows[x + 1][y], rows[x][y + 1], rows[x + 1][y + 1]};
                    const unsigned any4 = r[0] | r[1] | r[2] | r[3], all4 = r[0] & r[1] & r[2] & r[3];
                    const unsigned any = (any4 | (any4 >> 1)) & 0xFFu, all = all4 & (all4 >> 1) & 0xFFu;
                    unsigned keep = withInterior ? any : any & ~all;
                    for (; keep; keep &= keep - 1) {
                        const int z = __builtin_ctz(keep);
                        unsigned corners = 0;
                        for (int i = 0; i < 8; ++i) corners |= ((r[i & 3] >> (z + (i >> 2))) & 1u) << i;
                        leaf.setValueOn(openvdb::Index(x * 64 + y * 8 + z));
                        cornersOf[count++] = static_cast<unsigned char>(corners);
                        boundary += corners != 0xFFu;
                    }
                }
            (*counts)[n] = count;
            (*boundaryCounts)[n] = boundary;
        }
    }
};

/// Corner i of the unit cell, (i & 1, (i >> 1) & 1, (i >> 2) & 1), as a point: read, not rebuilt
/// from the bits for every crossing.
const Vec3 kCornerPoints[8] = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0),
                               Vec3(0, 0, 1), Vec3(1, 0, 1), Vec3(0, 1, 1), Vec3(1, 1, 1)};

/// The gradient of the trilinear interpolant of corner values @a v at point @a f on the cell
/// edge from corner @a lo along axis bit @a axisBit (f's other coordinates are 0 or 1): along
/// the edge its own difference; across it, on each other axis, the differences at the edge's
/// two ends blended along it. A third of trilinear()'s work.
[[gnu::always_inline]] inline Vec3 edgeGradient(const double v[8], int lo, int axisBit, const Vec3& f)
{
    const int hi = lo | axisBit;
    const int axis = axisBit == 1 ? 0 : axisBit == 2 ? 1 : 2;
    Vec3 gradient;
    for (int b = 0; b < 3; ++b) {
        const int bit = 1 << b;
        if (b == axis) {
            gradient[b] = v[hi] - v[lo];
            continue;
        }
        const double d0 = v[lo | bit] - v[lo & ~bit], d1 = v[hi | bit] - v[hi & ~bit];
        gradient[b] = d0 + f[axis] * (d1 - d0);
    }
    return gradient;
}

/// The bounding functions g_j at the eight corners of a stride-1 cell, read once; edge crossings
/// and normals (the gradient of the cell's trilinear interpolant) come from them.
struct CornerSamples {
    static constexpr int kMaxTerms = 4;
    double g[kMaxTerms][8];
    const DomainSampler* sampler = nullptr;
    int terms = 0;

    /// Reads the corners of cell @a c; grid terms from @a grid, a block that covers them.
    void read(const DomainSampler& s, const LeafBlock<openvdb::FloatTree>& grid, const Coord& c)
    {
        sampler = &s;
        terms = int(s.domain().terms.size());
        const int x = c.x() - grid.origin().x(), y = c.y() - grid.origin().y(), z = c.z() - grid.origin().z();
        double v[8];
        if (const float* data = grid.centreData(); data && x < 7 && y < 7 && z < 7) {
            // All eight corners in the centre leaf (most cells): offsets 64 dx + 8 dy + dz.
            const float* d = data + ((x << 6) | (y << 3) | z);
            for (int i = 0; i < 8; ++i) v[i] = double(d[((i & 1) << 6) | (((i >> 1) & 1) << 3) | ((i >> 2) & 1)]);
        } else {
            for (int i = 0; i < 8; ++i) v[i] = double(grid.value(x + (i & 1), y + ((i >> 1) & 1), z + ((i >> 2) & 1)));
        }
        for (int j = 0; j < terms; ++j) {
            const Term& t = s.domain().terms[j];
            for (int i = 0; i < 8; ++i)
                g[j][i] = t.kind == Term::Kind::Grid ? t.sign * (v[i] - t.iso) : s.value(j, corner(c, i));
        }
    }

    /// The crossing and normal on the edge from material corner @a from to corner @a to of
    /// cell @a c: in the cell's own index space (crossing in [0,1]^3, index-space gradient)
    /// when @a cellSpace, else in fine index space with a world normal. Returns the surface
    /// crossed (the first term violated).
    int crossing(int from, int to, const Coord& c, bool cellSpace, Vec3& at, Vec3& normal) const
    {
        int term = 0;
        while (term < terms && g[term][to] < 0.0) ++term;
        if (term == terms) term = 0;
        const double a = g[term][from], b = g[term][to];
        // A point added by the repair (a >= 0): the surface passes halfway.
        const double t = !(a < 0.0) ? 0.5 : !(b < 0.0) ? a / (a - b) : 1.0;
        const Vec3& pa = kCornerPoints[from];
        const Vec3 local = pa + (kCornerPoints[to] - pa) * t;
        at = cellSpace ? local : c.asVec3d() + local;
        const Domain& d = sampler->domain();
        if (d.terms[term].kind == Term::Kind::Grid) {
            normal = edgeGradient(g[term], from & to, from ^ to, local);
            if (!cellSpace) normal = d.inverseTranspose * normal;
        } else {
            normal = sampler->worldGradient(term, c.asVec3d() + local);
            // Back to index space (a direction: conformal maps scale it uniformly).
            if (cellSpace) normal = d.jacobian.transpose() * normal;
        }
        return term;
    }
};

/// The sign-change edges of a cell for each corner byte (bit i: corner i is material), in the
/// order the QEF sums them (axis by axis, then by corner): a cell visits only its crossings,
/// without a hard-to-predict test per edge.
struct CrossingEdges {
    unsigned char count[256];
    unsigned char from[256][12]; ///< the material corner
    unsigned char to[256][12];

    CrossingEdges()
    {
        for (unsigned corners = 0; corners < 256; ++corners) {
            int n = 0;
            for (int axis = 0; axis < 3; ++axis)
                for (int i = 0; i < 8; ++i) {
                    if (i & (1 << axis)) continue;
                    const int j = i | (1 << axis);
                    const bool mi = (corners >> i) & 1u, mj = (corners >> j) & 1u;
                    if (mi == mj) continue;
                    from[corners][n] = static_cast<unsigned char>(mi ? i : j);
                    to[corners][n] = static_cast<unsigned char>(mi ? j : i);
                    ++n;
                }
            count[corners] = static_cast<unsigned char>(n);
        }
    }
};

const CrossingEdges kCrossingEdges;

/// The plane through @a point with normal @a normal, or, where the gradient vanishes, with the
/// normal @a fallback() (the edge direction); unit normals by the weight 1 / |n|^2 (no square
/// root), left unweighted when |n| <= 1e-7 as normalize() does.
template <typename Fallback>
[[gnu::always_inline]] inline void addPlane(Qef& qef, const Vec3& point, Vec3 normal, const Fallback& fallback)
{
    double squared = normal.lengthSqr();
    if (!(squared > 1e-24)) {
        normal = fallback();
        squared = normal.lengthSqr();
    }
    qef.add(point, normal, squared > 1e-14 ? 1.0 / squared : 1.0);
}

/// The planes of a cell's crossings of one grid surface, corner values @a g, in the cell's own
/// index space around (0.5)^3: CornerSamples::crossing's planes for that case (the same bits),
/// without its per-crossing choice of surface and space, the common case kept branch-light.
[[gnu::always_inline]] inline void addCellSpacePlanes(const double g[8], unsigned corners, Qef& qef)
{
    const CrossingEdges& edges = kCrossingEdges;
    for (int e = 0, count = edges.count[corners]; e < count; ++e) {
        const int from = edges.from[corners][e], to = edges.to[corners][e];
        const double a = g[from], b = g[to];
        const double t = !(a < 0.0) ? 0.5 : !(b < 0.0) ? a / (a - b) : 1.0;
        const Vec3& pa = kCornerPoints[from];
        const Vec3 direction = kCornerPoints[to] - pa;
        const Vec3 local = pa + direction * t;
        addPlane(qef, local - Vec3(0.5), edgeGradient(g, from & to, from ^ to, local), [&] { return direction; });
    }
}

/// Numbers the kept cells (leaf order) and places their vertices.
struct PlaceVertices {
    const Domain* domain;
    const CellLeaves* leaves;
    const FilledArray<unsigned char>* corners; ///< ClassifyCells'
    const std::vector<size_t>* offsets;
    CellVertices* out;
    double tolerance; ///< projectionTolerance

    /// A boundary cell whose QEF waits to be solved with others (Qef::solveBatch).
    struct Pending {
        Qef qef;
        CornerSamples samples; ///< read when cached
        Coord c;
        size_t v;
        int crossings[4]; ///< per surface crossed (the last counts the rest)
    };

    void operator()(const tbb::blocked_range<size_t>& range) const
    {
        DomainSampler sampler(*domain);
        openvdb::FloatGrid::ConstAccessor gridAcc = domain->grid->getConstAccessor();
        LeafBlock<openvdb::FloatTree> grid;
        const int s = domain->stride;
        Pending pending[Qef::kBatch];
        int waiting = 0;
        const auto solvePending = [&] {
            const Qef* qefs[Qef::kBatch];
            QefSolution solutions[Qef::kBatch];
            for (int k = 0; k < waiting; ++k) qefs[k] = &pending[k].qef;
            Qef::solveBatch(qefs, waiting, solutions);
            for (int k = 0; k < waiting; ++k) placeBoundaryVertex(pending[k], solutions[k]);
            waiting = 0;
        };
        for (size_t n = range.begin(); n != range.end(); ++n) {
            auto& leaf = leaves->leaf(n);
            if (s == 1 && !leaf.isEmpty()) grid.read(gridAcc, leaf.origin());
            const size_t first = (*offsets)[n];
            uint32_t* rowStart = &out->index.rowStart[n * CellIndex::kRows];
            for (int row = 0; row < CellIndex::kRows; ++row) rowStart[row] += uint32_t(first);
            const unsigned char* cornersOf = &(*this->corners)[n * kCellsPerLeaf];
            size_t v = first;
            for (auto it = leaf.getValueMask().beginOn(); it; ++it, ++v) {
                const Coord c = leaf.offsetToGlobalCoord(it.pos());
                const unsigned corners = cornersOf[v - first];
                const bool boundary = corners != 0xFF;
                out->cell[v] = CellCoord{c.x(), c.y(), c.z()};
                out->boundary[v] = boundary;
                out->tag[v] = -1;
                out->rank[v] = 0;
                if (!out->projection.empty()) out->projection[v] = CellVertices::kProjectLater;
                if (!boundary) {
                    out->positions[v] = cellCentre(c);
                    continue;
                }
                Pending& p = pending[waiting++];
                p.c = c;
                p.v = v;
                gatherHermiteData(sampler, grid, corners, p);
                if (waiting == Qef::kBatch) solvePending();
            }
        }
        solvePending();
    }

    Vec3 cellCentre(const Coord& c) const
    {
        return domain->indexToWorld((c.asVec3d() + Vec3(0.5)) * double(domain->stride));
    }

    /// At stride 1 the cell's eight corner samples give every crossing and normal; where the
    /// map is conformal, the QEF is set up and solved in the cell's own index space.
    bool cached() const
    {
        return domain->stride == 1 && domain->terms.size() <= size_t(CornerSamples::kMaxTerms);
    }
    bool cellSpace() const { return cached() && domain->conformal; }
    /// Where the QEF's sums are taken: around the cell centre in world space, around (0.5)^3
    /// in cell space (well-conditioned sums).
    Vec3 sumsCentre(const Coord& c) const { return cellSpace() ? Vec3(0.0) : cellCentre(c); }

    /// The QEF of cell p.c, whose corner bit i is set when corner i is a material point.
    void gatherHermiteData(const DomainSampler& sampler, const LeafBlock<openvdb::FloatTree>& grid,
                           unsigned corners, Pending& p) const
    {
        const int s = domain->stride;
        const Coord& c = p.c;
        CornerSamples& samples = p.samples;
        const bool cached = this->cached();
        if (cached) samples.read(sampler, grid, c);
        const bool cellSpace = this->cellSpace();
        const Vec3 centre = sumsCentre(c);
        Qef& qef = p.qef;
        qef = Qef();
        int* crossings = p.crossings;
        std::fill(crossings, crossings + 4, 0);
        const CrossingEdges& edges = kCrossingEdges;
        if (cellSpace && samples.terms == 1 && domain->terms[0].kind == Term::Kind::Grid) {
            addCellSpacePlanes(samples.g[0], corners, qef);
            crossings[0] = edges.count[corners];
            return;
        }
        for (int e = 0, count = edges.count[corners]; e < count; ++e) {
            const int from = edges.from[corners][e], to = edges.to[corners][e];
            Vec3 crossing, normal;
            int term;
            if (cached) {
                term = samples.crossing(from, to, c, cellSpace, crossing, normal);
            } else {
                const Coord a = fine(corner(c, from), s), b = fine(corner(c, to), s);
                term = std::max(0, sampler.violated(b));
                crossing = edgeCrossing(sampler, term, a, b, s);
                normal = sampler.worldGradientNear(term, crossing);
            }
            // Where the gradient vanishes, the edge direction.
            const auto direction = [&] {
                return cellSpace ? kCornerPoints[to] - kCornerPoints[from]
                                 : domain->indexToWorld(fine(corner(c, to), s).asVec3d()) -
                                       domain->indexToWorld(fine(corner(c, from), s).asVec3d());
            };
            addPlane(qef, cellSpace ? crossing - Vec3(0.5) : domain->indexToWorld(crossing) - centre, normal,
                     direction);
            ++crossings[std::min(term, 3)];
        }
    }

    /// Vertex p.v at the QEF minimizer @a solution of its cell, kept inside the cell (else at
    /// the mass point), with its projection onto the surface where the samples allow it.
    void placeBoundaryVertex(const Pending& p, const QefSolution& solution) const
    {
        const int s = domain->stride;
        const Coord& c = p.c;
        const size_t v = p.v;
        const bool cached = this->cached(), cellSpace = this->cellSpace();
        const Vec3 centre = sumsCentre(c);
        const int* crossings = p.crossings;
        // Keep the vertex inside its cell, else fall back to the mass point.
        Vec3 local = cellSpace ? solution.point + Vec3(0.5)
                               : domain->worldToIndex(solution.point + centre) / double(s) - c.asVec3d();
        const double tolerance = 1e-9;
        const bool inside = local.x() >= -tolerance && local.y() >= -tolerance && local.z() >= -tolerance &&
                            local.x() <= 1 + tolerance && local.y() <= 1 + tolerance && local.z() <= 1 + tolerance;
        Vec3 x;
        if (cellSpace) {
            if (!inside) local = solution.mass + Vec3(0.5);
            x = domain->indexToWorld(c.asVec3d() + local);
        } else {
            x = (inside ? solution.point : solution.mass) + centre;
            if (!inside) local = domain->worldToIndex(x) / double(s) - c.asVec3d();
        }
        out->positions[v] = x;
        out->rank[v] = static_cast<signed char>(solution.rank);
        int best = 0;
        for (int t = 1; t < 4; ++t)
            if (crossings[t] > crossings[best]) best = t;
        out->tag[v] = static_cast<signed char>(best);
        if (cached && !out->projection.empty() && domain->terms[size_t(best)].kind == Term::Kind::Grid)
            projectCandidate(p.samples.g[best], c, local, v);
    }

    /// settleOntoSurface's Newton steps (x <- x - grad g g / |grad g|^2 in world space, taken
    /// in index space) from local point @a f on the trilinear interpolant of the cell's corner
    /// values @a g: inside the cell it is the function the sampler would evaluate. Left to
    /// settleOntoSurface when a step leaves the cell.
    void projectCandidate(const double g[8], const Coord& c, Vec3 f, size_t v) const
    {
        const auto inCell = [](const Vec3& p) {
            return p.x() >= 0 && p.y() >= 0 && p.z() >= 0 && p.x() < 1 && p.y() < 1 && p.z() < 1;
        };
        if (!inCell(f)) return;
        const openvdb::math::Mat3d& metric = domain->inverseMetric;
        Vec3 gradient;
        double value = trilinear(g, f, gradient);
        const double start = std::abs(value);
        for (int step = 0; step < kProjectionSteps && std::abs(value) > tolerance; ++step) {
            const Vec3 direction = metric * gradient;
            const double g2 = gradient.dot(direction); // |world gradient|^2
            if (!(g2 > 1e-24)) break;
            f -= direction * (value / g2);
            if (!inCell(f)) return;
            value = trilinear(g, f, gradient);
        }
        if (!(std::isfinite(value) && std::abs(value) <= start)) {
            out->projection[v] = CellVertices::kProjectionRejected;
            return;
        }
        out->projected[v] = domain->indexToWorld(c.asVec3d() + f);
        out->projection[v] = std::abs(value) <= tolerance ? CellVertices::kProjectedOn : CellVertices::kProjectedOff;
    }
};

/// Bit d (d = dx | dy << 1 | dz << 2 in {0,1}^3) set when seed leaf mask @a mask has a point on
/// all the low sides d names (x = 0 for dx, ...): its cells reach the cell leaf at O - 8 d.
unsigned reachOf(const openvdb::util::NodeMask<3>& mask)
{
    // Word x of the mask holds points (x, y, z) as bit 8 y + z.
    constexpr uint64_t kY0 = 0xFFull, kZ0 = 0x0101010101010101ull;
    uint64_t any = 0, y0 = 0, z0 = 0;
    for (openvdb::Index x = 0; x < 8; ++x) {
        const uint64_t w = mask.getWord<uint64_t>(x);
        any |= w;
        y0 |= w & kY0;
        z0 |= w & kZ0;
    }
    const uint64_t x0 = mask.getWord<uint64_t>(0);
    return unsigned(any != 0) | unsigned(x0 != 0) << 1 | unsigned(y0 != 0) << 2 | unsigned((x0 & kY0) != 0) << 3 |
           unsigned(z0 != 0) << 4 | unsigned((x0 & kZ0) != 0) << 5 | unsigned((y0 & 1) != 0) << 6 |
           unsigned((x0 & 1) != 0) << 7;
}

openvdb::Coord lowerLeaf(const openvdb::Coord& origin, int d)
{
    return origin.offsetBy(-8 * (d & 1), -8 * ((d >> 1) & 1), -8 * ((d >> 2) & 1));
}

/// Empty leaves of a cell mask holding every cell with a corner in @a seeds (leaf voxels):
/// cell c has corners c + {0,1}^3, so a seed leaf at O reaches the cell leaves at O - 8 * d,
/// d in {0,1}^3, on the sides where it has seeds (its first x, y or z layer). The leaves are
/// made in parallel, each by the one seed leaf that reaches it with the smallest d, and only
/// linked into the tree serially.
openvdb::MaskTree::Ptr cellLeavesAround(const openvdb::MaskTree& seeds)
{
    using CellLeaf = openvdb::MaskTree::LeafNodeType;
    std::vector<const openvdb::MaskTree::LeafNodeType*> leaves;
    leaves.reserve(seeds.leafCount());
    for (auto it = seeds.cbeginLeaf(); it; ++it) leaves.push_back(&*it);
    std::vector<std::array<std::unique_ptr<CellLeaf>, 8>> made(leaves.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.size()), [&](const tbb::blocked_range<size_t>& r) {
        openvdb::tree::ValueAccessor<const openvdb::MaskTree> acc(seeds);
        for (size_t n = r.begin(); n != r.end(); ++n) {
            const unsigned reach = reachOf(leaves[n]->getValueMask());
            for (int d = 0; d < 8; ++d) {
                if (!(reach >> d & 1u)) continue;
                const Coord origin = lowerLeaf(leaves[n]->origin(), d);
                bool owner = true; // no seed leaf reaches it with a smaller d
                for (int e = 0; e < d && owner; ++e) {
                    const auto* other = acc.probeConstLeaf(origin.offsetBy(8 * (e & 1), 8 * ((e >> 1) & 1), 8 * ((e >> 2) & 1)));
                    owner = !(other && (reachOf(other->getValueMask()) >> e & 1u));
                }
                if (owner) made[n][size_t(d)] = std::make_unique<CellLeaf>(origin, false);
            }
        }
    });
    auto tree = std::make_shared<openvdb::MaskTree>(false);
    openvdb::tree::ValueAccessor<openvdb::MaskTree> acc(*tree);
    for (auto& slots : made)
        for (auto& leaf : slots)
            if (leaf) acc.addLeaf(leaf.release());
    return tree;
}

} // namespace

Vec3 edgeCrossing(const DomainSampler& sampler, int term, const Coord& from, const Coord& to,
                  int stride)
{
    const Coord step((to.x() - from.x()) / stride, (to.y() - from.y()) / stride,
                     (to.z() - from.z()) / stride);
    double previous = sampler.value(term, from);
    if (!(previous < 0.0)) {
        // A point added by the repair: the surface passes between it and its neighbour.
        return 0.5 * (from.asVec3d() + to.asVec3d());
    }
    for (int k = 1; k <= stride; ++k) {
        const Coord p = from + Coord(step.x() * k, step.y() * k, step.z() * k);
        const double g = sampler.value(term, p);
        if (!(g < 0.0)) {
            const double t = (k - 1) + previous / (previous - g);
            return from.asVec3d() + step.asVec3d() * t;
        }
        previous = g;
    }
    return to.asVec3d();
}

double projectionTolerance(const Domain& domain)
{
    return 1e-3 * std::cbrt(std::abs(domain.jacobian.det()));
}

CellVertices buildCellVertices(const Domain& domain, const openvdb::MaskTree& points,
                               const openvdb::MaskTree& seeds, bool withInterior, bool projectionCandidates)
{
    CellVertices out;
    out.index.cells = cellLeavesAround(seeds);
    CellLeaves leaves(*out.index.cells);
    const size_t leafCount = leaves.leafCount();
    resizeLarge(out.index.rowStart, leafCount * CellIndex::kRows);
    FilledArray<unsigned char> corners;
    resizeLarge(corners, leafCount * kCellsPerLeaf);
    std::vector<size_t> counts(leafCount), boundaryCounts(leafCount), offsets(leafCount + 1, 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, leafCount),
                      ClassifyCells{&points, &leaves, withInterior, &out.index, &corners, &counts, &boundaryCounts});
    for (size_t n = 0; n < leafCount; ++n) offsets[n + 1] = offsets[n] + counts[n];
    const size_t total = offsets[leafCount];
    resizeLarge(out.positions, total);
    out.stride = domain.stride;
    resizeLarge(out.cell, total);
    resizeLarge(out.boundary, total);
    resizeLarge(out.tag, total);
    resizeLarge(out.rank, total);
    if (projectionCandidates && domain.stride == 1) {
        resizeLarge(out.projection, total);
        resizeLarge(out.projected, total);
    }
    tbb::parallel_for(tbb::blocked_range<size_t>(0, leafCount),
                      PlaceVertices{&domain, &leaves, &corners, &offsets, &out, projectionTolerance(domain)});
    for (size_t b : boundaryCounts) out.boundaryCount += b;
    return out;
}

} // namespace contour
} // namespace vdbmesh
