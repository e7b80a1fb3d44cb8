#include "vdbmesh/refine/Adapt.h"

#include "vdbmesh/core/Error.h"
#include "vdbmesh/refine/Refine.h"

#include <openvdb/tools/Interpolation.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <sstream>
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
template <typename Element>
std::vector<double> vertexSizes(const std::vector<Vec3>& points, const std::vector<Element>& elements,
                                const std::vector<std::array<int, 2>>& edges)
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

const std::vector<std::array<int, 2>>& hexEdges()
{
    static const std::vector<std::array<int, 2>> e{{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                                   {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
    return e;
}
const std::vector<std::array<int, 2>>& quadEdges()
{
    static const std::vector<std::array<int, 2>> e{{0, 1}, {1, 2}, {2, 3}, {3, 0}};
    return e;
}

std::vector<char> boundaryVertices(size_t n, const std::vector<Quad>& quads)
{
    std::vector<char> b(n, 0);
    for (const Quad& q : quads)
        for (Index v : q) b[v] = 1;
    return b;
}

/// The cell array that carries an element field through the passes (removed at the end).
const char* const kElementErrorArray = "vdbmesh_refine_element_error";

/// The refinement loop both mesh kinds share.
template <typename MeshT, typename Elements, typename Boundary, typename RefineOnce>
MeshT adapt(const MeshT& input, const RefineCriteria& criteria, const Volume& volume, double iso,
            Elements elements, Boundary boundary, const std::vector<std::array<int, 2>>& edges,
            RefineOnce refineOnce, AdaptReport* report)
{
    MeshT mesh = input;
    AdaptReport local;
    AdaptReport& r = report ? *report : local;
    r.elementsBefore = elements(mesh).size();
    const double voxel = voxelSize(volume);
    // A per-element field rides along as a cell array: refinement copies a parent's value to
    // its sub-elements, so each pass sees the error of the element it came from.
    const bool byElement = criteria.kind == RefineCriteria::Kind::Field && !criteria.elementField.values.empty();
    if (byElement) {
        checkElementCount(criteria.elementField, elements(mesh).size());
        setArray(mesh.cellData, DataArray{kElementErrorArray, 1, criteria.elementField.values});
    }
    for (int pass = 0; pass < criteria.depth; ++pass) {
        const std::vector<double> sizes = vertexSizes(mesh.points, elements(mesh), edges);
        std::vector<char> flags =
            byElement ? flagsFromElementError(mesh, findArray(mesh.cellData, kElementErrorArray)->values,
                                              criteria.threshold)
                      : flagVertices(mesh.points, sizes, boundaryVertices(mesh.points.size(), boundary(mesh)),
                                     criteria, volume, iso);
        // Elements a voxel across are at the finest level: not refined further.
        for (size_t v = 0; v < flags.size(); ++v)
            if (sizes[v] < 1.5 * voxel) flags[v] = 0;
        size_t flagged = 0;
        for (char f : flags) flagged += f != 0;
        if (flagged == 0) break;
        mesh = refineOnce(mesh, flags);
        flagged = 0;
        for (char f : flags) flagged += f != 0;
        r.flagged.push_back(flagged);
        ++r.passes;
    }
    r.elementsAfter = elements(mesh).size();
    if (byElement)
        mesh.cellData.erase(std::remove_if(mesh.cellData.begin(), mesh.cellData.end(),
                                           [](const DataArray& a) { return a.name == kElementErrorArray; }),
                            mesh.cellData.end());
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

double featureError(const Volume& volume, double iso, const Vec3& point, double size)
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
    double worst = 0.0;
    const openvdb::Coord a = openvdb::Coord::ceil(lo), b = openvdb::Coord::floor(hi);
    // The fine values of the cell and a one-voxel border, read once (each voxel's gradient
    // would read six neighbours again), z fastest as in OpenVDB's leaves.
    const openvdb::Coord origin = a.offsetBy(-1), dim = (b - a).offsetBy(3);
    if (dim.x() <= 2 || dim.y() <= 2 || dim.z() <= 2) return 0.0;
    thread_local std::vector<float> values;
    values.resize(size_t(dim.x()) * size_t(dim.y()) * size_t(dim.z()));
    const size_t sy = size_t(dim.z()), sx = size_t(dim.y()) * sy;
    {
        size_t k = 0;
        for (int x = 0; x < dim.x(); ++x)
            for (int y = 0; y < dim.y(); ++y)
                for (int z = 0; z < dim.z(); ++z) values[k++] = acc.getValue(origin.offsetBy(x, y, z));
    }
    for (int z = a.z(); z <= b.z(); ++z)
        for (int y = a.y(); y <= b.y(); ++y)
            for (int x = a.x(); x <= b.x(); ++x) {
                const size_t k = size_t(x - origin.x()) * sx + size_t(y - origin.y()) * sy + size_t(z - origin.z());
                const double f = values[k];
                const double gx = 0.5 * (double(values[k + sx]) - double(values[k - sx]));
                const double gy = 0.5 * (double(values[k + sy]) - double(values[k - sy]));
                const double gz = 0.5 * (double(values[k + 1]) - double(values[k - 1]));
                const double g = std::sqrt(gx * gx + gy * gy + gz * gz);
                if (!(g > 1e-12) || std::abs(f - iso) > 2.0 * g) continue; // only near the surface
                const double u = (x - lo.x()) / (hi.x() - lo.x()), v = (y - lo.y()) / (hi.y() - lo.y()),
                             w = (z - lo.z()) / (hi.z() - lo.z());
                const double t = (1 - w) * ((1 - v) * ((1 - u) * corner[0] + u * corner[1]) +
                                            v * ((1 - u) * corner[2] + u * corner[3])) +
                                 w * ((1 - v) * ((1 - u) * corner[4] + u * corner[5]) +
                                      v * ((1 - u) * corner[6] + u * corner[7]));
                worst = std::max(worst, std::abs(f - t) / g);
            }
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
                flag = onBoundary[v] && featureError(volume, iso, x, sizes[v]) > criteria.eps;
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
        [](const HexMesh& m) -> const std::vector<Quad>& { return m.boundary; }, hexEdges(),
        [&](const HexMesh& m, std::vector<char>& flags) { return refineHexes(m, flags, project); }, report);
}

QuadMesh adaptQuads(const QuadMesh& mesh, const RefineCriteria& criteria, const Volume& volume, double iso,
                    const SurfaceProjector& project, AdaptReport* report)
{
    return adapt(
        mesh, criteria, volume, iso, [](const QuadMesh& m) -> const std::vector<Quad>& { return m.quads; },
        [](const QuadMesh& m) -> const std::vector<Quad>& { return m.quads; }, quadEdges(),
        [&](const QuadMesh& m, std::vector<char>& flags) { return refineQuads(m, flags, project); }, report);
}

} // namespace vdbmesh
