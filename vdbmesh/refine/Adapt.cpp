#include "vdbmesh/refine/Adapt.h"

#include "vdbmesh/core/ElementGeometry.h"
#include "vdbmesh/core/Error.h"
#include "vdbmesh/refine/Refine.h"
#include "vdbmesh/refine/Templates.h"

#include <openvdb/tools/Interpolation.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <tuple>
#include <vector>

namespace vdbmesh {

namespace {

std::vector<double> parseNumbers(const std::string& text, const std::string& spec)
{
    std::vector<double> values;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        try {
            size_t used = 0;
            values.push_back(std::stod(item, &used));
            if (used != item.size()) throw std::invalid_argument(item);
        } catch (const std::exception&) {
            throw UsageError("roi=" + spec + ": '" + item + "' is not a number");
        }
    }
    return values;
}

/// Is the world point inside the active voxels of @a grid, whatever its value type?
bool inMask(const openvdb::GridBase& grid, const Vec3& world)
{
    const openvdb::Coord ijk = grid.transform().worldToIndexCellCentered(world);
    bool on = false;
    grid.apply<openvdb::GridTypes>([&](const auto& g) { on = g.tree().isValueOn(ijk); });
    return on;
}

/// Mean length of the edges at each vertex (world).
template <typename Element, typename Edges>
std::vector<double> vertexSizes(const std::vector<Vec3>& points, const std::vector<Element>& elements,
                                const Edges& edges)
{
    std::vector<double> sum(points.size(), 0.0);
    std::vector<int> count(points.size(), 0);
    for (const Element& e : elements)
        for (const auto& edge : edges) {
            const double l = (points[e[edge[0]]] - points[e[edge[1]]]).length();
            for (int k = 0; k < 2; ++k) {
                sum[e[edge[k]]] += l;
                ++count[e[edge[k]]];
            }
        }
    for (size_t v = 0; v < sum.size(); ++v) sum[v] = count[v] ? sum[v] / count[v] : 0.0;
    return sum;
}


std::vector<char> boundaryVertices(size_t n, const std::vector<Quad>& quads)
{
    std::vector<char> b(n, 0);
    for (const Quad& q : quads)
        for (Index v : q) b[v] = 1;
    return b;
}

/// The leaf-aligned 8^3 blocks of a float tree around the voxels [a, b], one more block on
/// each side: each block is a leaf, read from its buffer (not voxel by voxel through an
/// accessor), or lies inside one tile and has a single value.
class TreeBlocks {
public:
    using Leaf = openvdb::FloatTree::LeafNodeType;

    TreeBlocks(const openvdb::FloatGrid::ConstAccessor& acc, const openvdb::Coord& a, const openvdb::Coord& b)
        : first_(blockOf(a).offsetBy(-1)), count_(blockOf(b) - first_ + openvdb::Coord(2))
    {
        blocks_.resize(size_t(count_.x()) * size_t(count_.y()) * size_t(count_.z()));
        size_t k = 0;
        for (int i = 0; i < count_.x(); ++i)
            for (int j = 0; j < count_.y(); ++j)
                for (int l = 0; l < count_.z(); ++l, ++k) {
                    const openvdb::Coord origin = startOf(first_ + openvdb::Coord(i, j, l));
                    blocks_[k].leaf = acc.probeConstLeaf(origin);
                    if (!blocks_[k].leaf) blocks_[k].value = acc.getValue(origin);
                }
    }

    /// The grid's values over the box at @a origin of extent @a dim, z fastest, into @a out
    /// (the box lies inside the blocks).
    void copy(const openvdb::Coord& origin, const openvdb::Coord& dim, float* out) const
    {
        const openvdb::Coord last = origin + dim.offsetBy(-1);
        forEachPart(origin, last, [&](const openvdb::Coord& ijk, const openvdb::Coord& from, const openvdb::Coord& to) {
            const Block& block = at(ijk);
            const int run = to.z() - from.z() + 1;
            for (int x = from.x(); x <= to.x(); ++x)
                for (int y = from.y(); y <= to.y(); ++y) {
                    float* dst = out + (size_t(x - origin.x()) * size_t(dim.y()) + size_t(y - origin.y())) *
                                           size_t(dim.z()) + size_t(from.z() - origin.z());
                    if (block.leaf) {
                        const float* src = block.leaf->buffer().data() +
                                           Leaf::coordToOffset(openvdb::Coord(x, y, from.z()));
                        std::copy(src, src + run, dst);
                    } else {
                        std::fill(dst, dst + run, block.value);
                    }
                }
        });
    }

    /// Calls @a visit(from, to) with the part of [a, b] in each block where the central
    /// gradient may be non-zero. A tile block whose six face neighbours are tiles of the same
    /// value is skipped: every voxel there and its six neighbours hold that value, so the
    /// differences are exactly zero (NaN for an infinite value), which the caller skips too.
    template <typename Visit>
    void forEachBlock(const openvdb::Coord& a, const openvdb::Coord& b, Visit visit) const
    {
        forEachPart(a, b, [&](const openvdb::Coord& ijk, const openvdb::Coord& from, const openvdb::Coord& to) {
            if (!isFlat(ijk)) visit(from, to);
        });
    }

private:
    struct Block {
        const Leaf* leaf = nullptr;
        float value = 0.0f; ///< the tile's value when there is no leaf
    };

    /// The block holding voxel @a ijk (an arithmetic shift: floor division, also below zero).
    static openvdb::Coord blockOf(const openvdb::Coord& ijk) { return ijk >> Leaf::LOG2DIM; }
    /// The first voxel of @a block (a product: shifting a negative number left is undefined).
    static openvdb::Coord startOf(const openvdb::Coord& block)
    {
        return openvdb::Coord(block.x() * Leaf::DIM, block.y() * Leaf::DIM, block.z() * Leaf::DIM);
    }

    const Block& at(const openvdb::Coord& block) const
    {
        const openvdb::Coord i = block - first_;
        return blocks_[(size_t(i.x()) * size_t(count_.y()) + size_t(i.y())) * size_t(count_.z()) + size_t(i.z())];
    }

    bool isFlat(const openvdb::Coord& block) const
    {
        const Block& centre = at(block);
        if (centre.leaf) return false;
        static const openvdb::Coord faces[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
        for (const openvdb::Coord& d : faces) {
            const Block& n = at(block + d);
            if (n.leaf || !(n.value == centre.value)) return false;
        }
        return true;
    }

    /// Calls @a visit(block, from, to) with the part of the voxels [lo, hi] in each block.
    template <typename Visit>
    void forEachPart(const openvdb::Coord& lo, const openvdb::Coord& hi, Visit visit) const
    {
        const openvdb::Coord b0 = blockOf(lo), b1 = blockOf(hi);
        for (int i = b0.x(); i <= b1.x(); ++i)
            for (int j = b0.y(); j <= b1.y(); ++j)
                for (int l = b0.z(); l <= b1.z(); ++l) {
                    const openvdb::Coord start = startOf(openvdb::Coord(i, j, l));
                    const openvdb::Coord from = openvdb::Coord::maxComponent(lo, start);
                    const openvdb::Coord to = openvdb::Coord::minComponent(hi, start.offsetBy(Leaf::DIM - 1));
                    visit(openvdb::Coord(i, j, l), from, to);
                }
    }

    openvdb::Coord first_, count_;
    std::vector<Block> blocks_;
};

/// The cell array that carries an element field through the passes (removed at the end).
const char* const kElementErrorArray = "vdbmesh_refine_element_error";
/// The cell array that tells each sub-element of a pass which element it came from.
const char* const kParentArray = "vdbmesh_refine_parent";

/// Whether a template's sub-element (its points in template units) is a regular
/// part of its parent: an axis-aligned cube (square) at the corners of its box. The others are
/// a partial template's transition elements.
template <typename Points, typename Element>
bool regularPart(const Points& points, const Element& sub)
{
    constexpr size_t kAxes = std::tuple_size<typename Points::value_type>::value;
    int lo[kAxes], hi[kAxes];
    for (size_t a = 0; a < kAxes; ++a) {
        lo[a] = hi[a] = points[sub[0]][a];
        for (Index i : sub) {
            lo[a] = std::min(lo[a], int(points[i][a]));
            hi[a] = std::max(hi[a], int(points[i][a]));
        }
        if (hi[a] - lo[a] != hi[0] - lo[0] || hi[a] == lo[a]) return false;
    }
    unsigned corners = 0; // bit per corner of the box the sub-element's points take
    for (Index i : sub) {
        unsigned bit = 0;
        for (size_t a = 0; a < kAxes; ++a) {
            if (points[i][a] != lo[a] && points[i][a] != hi[a]) return false;
            bit |= unsigned(points[i][a] == hi[a]) << a;
        }
        corners |= 1u << bit;
    }
    return corners == (1u << sub.size()) - 1;
}

/// Per corner pattern, per sub-element of its template: regularPart() (worked out once).
const std::vector<std::vector<char>>& regularHexParts()
{
    static const std::vector<std::vector<char>> parts = [] {
        std::vector<std::vector<char>> r(256);
        for (unsigned p = 0; p < 256; ++p) {
            if (!hexPatternAdmissible(std::uint8_t(p))) continue;
            const HexTemplate& t = hexTemplate(std::uint8_t(p));
            for (const Hex& h : t.hexes) r[p].push_back(regularPart(t.points, h));
        }
        return r;
    }();
    return parts;
}
const std::vector<std::vector<char>>& regularQuadParts()
{
    static const std::vector<std::vector<char>> parts = [] {
        std::vector<std::vector<char>> r(16);
        for (unsigned p = 0; p < 16; ++p) {
            const QuadTemplate& t = quadTemplate(std::uint8_t(p));
            for (const Quad& q : t.quads) r[p].push_back(regularPart(t.points, q));
        }
        return r;
    }();
    return parts;
}

/// One accepted pass's output: the mesh, each element's parent in the pass's input, and
/// whether it is a transition element (not a regular part of its parent).
template <typename MeshT>
struct Level {
    MeshT mesh;
    std::vector<size_t> parent;
    std::vector<char> transition;
    RefineReport report;
};

/// Removes cell array @a name from @a data, returning its values.
std::vector<double> takeArray(std::vector<DataArray>& data, const char* name)
{
    std::vector<double> values;
    for (auto it = data.begin(); it != data.end(); ++it)
        if (it->name == name) {
            values = std::move(it->values);
            data.erase(it);
            break;
        }
    return values;
}

/// The refinement loop both mesh kinds share.
///
/// A transition element of one pass (a distorted part of a partial template) is not refined
/// by a later pass: refining it again stacks transitions inside transitions, whose elements
/// span two levels with edges 9 to 12 times apart. Where a pass would refine one, its parent
/// is refined whole instead (all its corners flagged in the earlier pass), and the earlier
/// pass and those after it run again, until no pass touches an earlier transition (red-green
/// refinement's rule). Flags only grow, so this ends.
template <typename MeshT, typename Elements, typename Boundary, typename Edges, typename RefineOnce>
MeshT adapt(const MeshT& input, const RefineCriteria& criteria, const Volume& volume, double iso,
            Elements elements, Boundary boundary, const Edges& edges,
            RefineOnce refineOnce, const std::vector<std::vector<char>>& regularParts, AdaptReport* report)
{
    AdaptReport local;
    AdaptReport& r = report ? *report : local;
    r.elementsBefore = elements(input).size();
    const double voxel = voxelSize(volume);
    // A per-element field rides along as a cell array: refinement copies a parent's value to
    // its sub-elements, so each pass sees the error of the element it came from.
    const bool byElement = criteria.kind == RefineCriteria::Kind::Field && !criteria.elementField.values.empty();
    std::vector<Level<MeshT>> levels(1);
    levels[0].mesh = input;
    if (byElement) {
        checkElementCount(criteria.elementField, elements(input).size());
        setArray(levels[0].mesh.cellData, DataArray{kElementErrorArray, 1, criteria.elementField.values});
    }
    // Flags added to level k's vertices so that its transition elements are not refined later.
    std::vector<std::vector<char>> wholeParents(1);
    // Each rerun of a pass adds flags to an earlier level, where flags never go away while that
    // level stays, so reruns are bounded; the cap only guards against a mistake in that argument.
    const size_t kMaxReruns = 1000;
    size_t k = 0;
    while (k < size_t(criteria.depth)) {
        MeshT& mesh = levels[k].mesh;
        StageClock clock(&r.times);
        const std::vector<double> sizes = vertexSizes(mesh.points, elements(mesh), edges);
        clock.mark("vertex sizes");
        std::vector<char> flags =
            byElement ? flagsFromElementError(mesh, findArray(mesh.cellData, kElementErrorArray)->values,
                                              criteria.threshold)
                      : flagVertices(mesh.points, sizes, boundaryVertices(mesh.points.size(), boundary(mesh)),
                                     criteria, volume, iso);
        // Elements a voxel across are at the finest level: not refined further.
        for (size_t v = 0; v < flags.size(); ++v)
            if (sizes[v] < 1.5 * voxel) flags[v] = 0;
        if (wholeParents[k].size() == flags.size())
            for (size_t v = 0; v < flags.size(); ++v) flags[v] |= wholeParents[k][v];
        size_t flagged = 0;
        for (char f : flags) flagged += f != 0;
        clock.mark("flags");
        if (flagged == 0) break;
        std::vector<double> ids(elements(mesh).size());
        for (size_t e = 0; e < ids.size(); ++e) ids[e] = double(e);
        setArray(mesh.cellData, DataArray{kParentArray, 1, std::move(ids)});
        Level<MeshT> next;
        next.mesh = refineOnce(mesh, flags, &next.report); // flags: converted to what was refined
        for (const auto& step : next.report.times.stages) r.times.add(step.first, step.second);
        // Transition elements of the previous pass that this one refined: their parents are
        // refined whole instead, and that pass runs again.
        if (k > 0 && r.reruns < kMaxReruns) {
            const Level<MeshT>& here = levels[k];
            const auto& parents = elements(levels[k - 1].mesh);
            std::vector<char>& whole = wholeParents[k - 1];
            if (whole.size() != levels[k - 1].mesh.points.size()) whole.assign(levels[k - 1].mesh.points.size(), 0);
            bool rerun = false;
            const auto& own = elements(mesh);
            for (size_t e = 0; e < own.size(); ++e) {
                if (!here.transition[e] || !flaggedCorners(own[e], flags)) continue;
                for (Index v : parents[here.parent[e]]) {
                    rerun |= !whole[v];
                    whole[v] = 1;
                }
            }
            if (rerun) {
                ++r.reruns;
                --k;
                levels.resize(k + 1);
                wholeParents.resize(k + 1);
                continue;
            }
        }
        const std::vector<double> parentOf = takeArray(next.mesh.cellData, kParentArray);
        takeArray(mesh.cellData, kParentArray);
        next.parent.resize(parentOf.size());
        next.transition.assign(parentOf.size(), 0);
        const auto& own = elements(mesh);
        for (size_t e = 0, first = 0; e < parentOf.size(); ++e) {
            next.parent[e] = size_t(parentOf[e]);
            if (e > 0 && next.parent[e] != next.parent[e - 1]) first = e; // a parent's parts are contiguous
            const std::vector<char>& regular = regularParts[flaggedCorners(own[next.parent[e]], flags)];
            next.transition[e] = !regular[e - first];
        }
        levels.push_back(std::move(next));
        wholeParents.emplace_back();
        ++k;
    }
    for (size_t l = 1; l < levels.size(); ++l) {
        const RefineReport& refined = levels[l].report;
        r.flagged.push_back(refined.flaggedAfterConversion);
        r.invalidAtTemplate += refined.invalidAtTemplate;
        r.invalidLeft += refined.invalidLeft;
    }
    r.passes = int(levels.size()) - 1;
    MeshT mesh = std::move(levels.back().mesh);
    r.elementsAfter = elements(mesh).size();
    if (byElement) takeArray(mesh.cellData, kElementErrorArray);
    return mesh;
}

} // namespace

void addRegionOfInterest(RefineCriteria& criteria, const std::string& spec)
{
    const size_t colon = spec.find(':');
    const std::string kind = spec.substr(0, colon);
    const std::vector<double> v =
        colon == std::string::npos ? std::vector<double>{} : parseNumbers(spec.substr(colon + 1), spec);
    if (kind == "box" && v.size() == 6) {
        RoiBox b{Vec3(std::min(v[0], v[3]), std::min(v[1], v[4]), std::min(v[2], v[5])),
                 Vec3(std::max(v[0], v[3]), std::max(v[1], v[4]), std::max(v[2], v[5]))};
        criteria.boxes.push_back(b);
    } else if (kind == "sphere" && v.size() == 4 && v[3] > 0) {
        criteria.spheres.push_back(RoiSphere{Vec3(v[0], v[1], v[2]), v[3]});
    } else {
        throw UsageError("roi=" + spec + ": expected box:x0,y0,z0,x1,y1,z1 or sphere:x,y,z,r (r > 0)");
    }
}

double featureError(const Volume& volume, double iso, const Vec3& point, double size, double stopAbove)
{
    const auto& xform = volume.grid->transform();
    const Vec3 c = xform.worldToIndex(point);
    const double half = 0.5 * size / voxelSize(volume);
    if (half < 0.5) return 0.0;
    const auto acc = volume.grid->getConstAccessor();
    const Vec3 lo = c - Vec3(half), hi = c + Vec3(half);
    double corner[8];
    for (int i = 0; i < 8; ++i)
        corner[i] = openvdb::tools::BoxSampler::sample(
            acc, Vec3(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z()));
    // A narrow-band level set only knows F within its band (3 voxels by default); beyond it the
    // tree returns the clamped background, and a cell wider than the band would compare the
    // surface with an interpolant of clamped values, an error of several voxels everywhere.
    // There the corners take the values of F's tangent plane at the cell's vertex instead (the
    // signed distance a flat surface would have): the error is then how far the fine surface
    // bends away from a flat element over the cell, which is what the coarse cell misses.
    if (volume.grid->getGridClass() == openvdb::GRID_LEVEL_SET) {
        const double band = 0.9 * std::abs(double(volume.grid->background()));
        bool outside = false;
        for (double v : corner) outside |= std::abs(v) >= band;
        if (outside) {
            auto f = [&](const Vec3& x) { return double(openvdb::tools::BoxSampler::sample(acc, x)); };
            const double f0 = f(c);
            const Vec3 g(0.5 * (f(c + Vec3(1, 0, 0)) - f(c - Vec3(1, 0, 0))),
                         0.5 * (f(c + Vec3(0, 1, 0)) - f(c - Vec3(0, 1, 0))),
                         0.5 * (f(c + Vec3(0, 0, 1)) - f(c - Vec3(0, 0, 1))));
            for (int i = 0; i < 8; ++i) {
                const Vec3 x(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
                corner[i] = f0 + g.dot(x - c);
            }
        }
    }
    const openvdb::Coord a = openvdb::Coord::ceil(lo), b = openvdb::Coord::floor(hi);
    // The fine values of the cell and a one-voxel border, read once (each voxel's gradient
    // would read six neighbours again), z fastest as in OpenVDB's leaves.
    const openvdb::Coord origin = a.offsetBy(-1), dim = (b - a).offsetBy(3);
    if (dim.x() <= 2 || dim.y() <= 2 || dim.z() <= 2) return 0.0;
    thread_local std::vector<float> values;
    values.resize(size_t(dim.x()) * size_t(dim.y()) * size_t(dim.z()));
    const size_t sy = size_t(dim.z()), sx = size_t(dim.y()) * sy;
    const TreeBlocks blocks(acc, a, b);
    blocks.copy(origin, dim, values.data());
    const float* const value = values.data();
    // The voxels' cell coordinates per axis, computed once (the same divisions per voxel).
    thread_local std::vector<double> cellU, cellV, cellW;
    auto cellCoords = [](std::vector<double>& out, int first, int last, double l, double h) {
        out.resize(size_t(last - first + 1));
        for (int i = first; i <= last; ++i) out[size_t(i - first)] = (i - l) / (h - l);
    };
    cellCoords(cellU, a.x(), b.x(), lo.x(), hi.x());
    cellCoords(cellV, a.y(), b.y(), lo.y(), hi.y());
    cellCoords(cellW, a.z(), b.z(), lo.z(), hi.z());
    double worst = 0.0;
    // Voxel by voxel within each block; the max does not depend on the order.
    blocks.forEachBlock(a, b, [&](const openvdb::Coord& from, const openvdb::Coord& to) {
        if (worst > stopAbove) return; // the answer is known
        double blockWorst = worst; // a local the compiler keeps in a register
        const int n = to.z() - from.z() + 1;
        for (int x = from.x(); x <= to.x(); ++x)
            for (int y = from.y(); y <= to.y(); ++y) {
                const size_t k0 =
                    size_t(x - origin.x()) * sx + size_t(y - origin.y()) * sy + size_t(from.z() - origin.z());
                // A row along z first, without branches so that the compiler vectorises it:
                // each voxel's squared gradient and distance to the isovalue.
                double g2[TreeBlocks::Leaf::DIM], d[TreeBlocks::Leaf::DIM];
                // Locals, not captures, so that the vectoriser sees they do not change.
                const float *row = value + k0, *x0 = row - sx, *x1 = row + sx, *y0 = row - sy, *y1 = row + sy;
                const double level = iso;
                for (int i = 0; i < n; ++i) {
                    const double f = row[i];
                    const double gx = 0.5 * (double(x1[i]) - double(x0[i]));
                    const double gy = 0.5 * (double(y1[i]) - double(y0[i]));
                    const double gz = 0.5 * (double(row[i + 1]) - double(row[i - 1]));
                    g2[i] = gx * gx + gy * gy + gz * gz;
                    d[i] = std::abs(f - level);
                }
                for (int i = 0; i < n; ++i) {
                    // Most voxels are far from the surface: d^2 > 4.0000001 g2 means d > 2 sqrt(g2)
                    // beyond any rounding, so the exact test below skips them too (a g2 so small
                    // that the product loses precision fails g > 1e-12 there; NaN fails here).
                    // This saves their square root.
                    if (d[i] * d[i] > 4.0000001 * g2[i]) continue;
                    const double g = std::sqrt(g2[i]);
                    if (!(g > 1e-12) || d[i] > 2.0 * g) continue; // only near the surface
                    const double f = value[k0 + size_t(i)];
                    const double u = cellU[size_t(x - a.x())], v = cellV[size_t(y - a.y())],
                                 w = cellW[size_t(from.z() + i - a.z())];
                    const double t = (1 - w) * ((1 - v) * ((1 - u) * corner[0] + u * corner[1]) +
                                                v * ((1 - u) * corner[2] + u * corner[3])) +
                                     w * ((1 - v) * ((1 - u) * corner[4] + u * corner[5]) +
                                          v * ((1 - u) * corner[6] + u * corner[7]));
                    blockWorst = std::max(blockWorst, std::abs(f - t) / g);
                }
            }
        worst = blockWorst;
    });
    return worst;
}

std::vector<char> flagVertices(const std::vector<Vec3>& points, const std::vector<double>& sizes,
                               const std::vector<char>& onBoundary, const RefineCriteria& criteria,
                               const Volume& volume, double iso)
{
    if (criteria.kind == RefineCriteria::Kind::Field && !criteria.field)
        throw std::invalid_argument("flagVertices: err=field without a field grid (a per-element field "
                                    "is applied by adaptHexes / adaptQuads)");
    std::vector<char> flags(points.size(), 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, points.size()), [&](const tbb::blocked_range<size_t>& r) {
        std::unique_ptr<openvdb::FloatGrid::ConstAccessor> field;
        if (criteria.field) field.reset(new openvdb::FloatGrid::ConstAccessor(criteria.field->getConstAccessor()));
        for (size_t v = r.begin(); v != r.end(); ++v) {
            const Vec3& x = points[v];
            bool flag = false;
            switch (criteria.kind) {
            case RefineCriteria::Kind::None: break;
            case RefineCriteria::Kind::Feature:
                flag = onBoundary[v] && featureError(volume, iso, x, sizes[v], criteria.eps) > criteria.eps;
                break;
            case RefineCriteria::Kind::Roi:
                for (const RoiBox& b : criteria.boxes)
                    flag |= x.x() >= b.lo.x() && x.y() >= b.lo.y() && x.z() >= b.lo.z() &&
                            x.x() <= b.hi.x() && x.y() <= b.hi.y() && x.z() <= b.hi.z();
                for (const RoiSphere& s : criteria.spheres) flag |= (x - s.center).length() <= s.radius;
                if (criteria.mask) flag |= inMask(*criteria.mask, x);
                break;
            case RefineCriteria::Kind::Field: {
                const Vec3 i = criteria.field->transform().worldToIndex(x);
                flag = openvdb::tools::BoxSampler::sample(*field, i) > criteria.threshold;
                break;
            }
            case RefineCriteria::Kind::Callback: flag = criteria.callback && criteria.callback(x, sizes[v]); break;
            }
            flags[v] = flag;
        }
    });
    return flags;
}

HexMesh adaptHexes(const HexMesh& mesh, const RefineCriteria& criteria, const Volume& volume, double iso,
                   const SurfaceProjector& project, AdaptReport* report)
{
    return adapt(
        mesh, criteria, volume, iso, [](const HexMesh& m) -> const std::vector<Hex>& { return m.hexes; },
        [](const HexMesh& m) -> const std::vector<Quad>& { return m.boundary; }, kHexEdges,
        [&](const HexMesh& m, std::vector<char>& flags, RefineReport* refined) {
            return refineHexes(m, flags, project, refined);
        }, regularHexParts(), report);
}

QuadMesh adaptQuads(const QuadMesh& mesh, const RefineCriteria& criteria, const Volume& volume, double iso,
                    const SurfaceProjector& project, AdaptReport* report)
{
    return adapt(
        mesh, criteria, volume, iso, [](const QuadMesh& m) -> const std::vector<Quad>& { return m.quads; },
        [](const QuadMesh& m) -> const std::vector<Quad>& { return m.quads; }, kQuadEdges,
        [&](const QuadMesh& m, std::vector<char>& flags, RefineReport* refined) {
            return refineQuads(m, flags, project, refined);
        }, regularQuadParts(), report);
}

} // namespace vdbmesh
