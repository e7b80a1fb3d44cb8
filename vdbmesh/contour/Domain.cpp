#include "vdbmesh/contour/Domain.h"

#include "vdbmesh/contour/LeafBlock.h"

#include "vdbmesh/core/Error.h"

#include <openvdb/tree/LeafManager.h>

#include <tbb/parallel_reduce.h>

#include <cmath>
#include <limits>

namespace vdbmesh {
namespace contour {

namespace {

/// How far on the material side of the isovalue a grid value must be to count as material (a
/// value at the isovalue does not). Where a level set's surface runs through grid points (a CAD
/// face on a grid plane), their distances are float noise around zero, so their signs come out
/// at random: the cells on both sides of those points become boundary cells whose vertices all
/// land on the surface, and the hexes between them are a ten-millionth of a voxel thick (valid
/// by every scaled measure, useless to a solver). A ten-thousandth of a voxel is far above that
/// noise and far below any accuracy asked of the surface. Scans keep their exact values (a
/// tie at an integer isovalue is already decided one way: not material).
double tieMargin(const Volume& volume)
{
    return volume.grid->getGridClass() == openvdb::GRID_LEVEL_SET ? 1e-4 * voxelSize(volume) : 0.0;
}

/// g < 0 on the material side of isovalue @a iso for a volume whose material is @a inside;
/// values within @a tie of the isovalue do not count as material.
Term isoTerm(double iso, Inside inside, double tie)
{
    Term t;
    t.kind = Term::Kind::Grid;
    t.sign = inside == Inside::Below ? 1.0 : -1.0;
    t.requestedIso = iso;
    t.iso = iso - t.sign * tie; // sign (F - t.iso) = sign (F - iso) + tie
    return t;
}

/// Index bounding box of the leaf voxels on the material side of @a term (tiles included).
openvdb::CoordBBox materialBoundingBox(const openvdb::FloatGrid& grid, const Term& term)
{
    using Leaves = openvdb::tree::LeafManager<const openvdb::FloatTree>;
    Leaves leaves(grid.tree());
    auto inside = [&](float v) { return term.sign * (double(v) - term.iso) < 0.0; };
    openvdb::CoordBBox box = tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, leaves.leafCount()), openvdb::CoordBBox(),
        [&](const tbb::blocked_range<size_t>& r, openvdb::CoordBBox b) {
            for (size_t n = r.begin(); n != r.end(); ++n) {
                const auto& leaf = leaves.leaf(n);
                const float* data = leaf.buffer().data();
                for (openvdb::Index i = 0; i < leaf.SIZE; ++i)
                    if (inside(data[i])) b.expand(leaf.offsetToGlobalCoord(i));
            }
            return b;
        },
        [](openvdb::CoordBBox a, const openvdb::CoordBBox& b) {
            a.expand(b);
            return a;
        });
    forEachTile(grid.tree(), inside, [&](openvdb::Index, const openvdb::CoordBBox& tile, float) { box.expand(tile); });
    return box;
}

} // namespace

Domain makeDomain(const Volume& volume, const ContourOptions& options, bool hexMesh)
{
    if (!volume.grid) throw InputError(volume.source, "no grid to mesh");
    const openvdb::math::Transform& xform = volume.grid->transform();
    if (!xform.isLinear())
        throw InputError(volume.source, "the grid's transform is not linear (frustum grids are not "
                                        "supported; resample it to a linear transform first)");
    if (options.level < 0 || options.level > 12)
        throw UsageError("level=" + std::to_string(options.level) + " is out of range (0 to 12)");

    Domain domain;
    domain.grid = volume.grid.get();
    domain.source = volume.source;
    domain.stride = 1 << options.level;
    const openvdb::math::Mat4d m = xform.baseMap()->getAffineMap()->getMat4();
    domain.jacobian = m.getMat3().transpose(); // OpenVDB maps row vectors: world = index * M
    domain.translation = m.getTranslation();
    if (std::abs(domain.jacobian.det()) < 1e-300)
        throw InputError(volume.source, "the grid's transform is singular (a zero voxel size)");
    domain.inverse = domain.jacobian.inverse();
    domain.inverseTranspose = domain.inverse.transpose();
    domain.mirrored = domain.jacobian.det() < 0.0;
    domain.inverseMetric = domain.inverse * domain.inverseTranspose;
    // Conformal: J^T J = h^2 I (a voxel size with a rotation or mirror, no shear or stretch).
    const openvdb::math::Mat3d metric = domain.jacobian.transpose() * domain.jacobian;
    const double h2 = (metric(0, 0) + metric(1, 1) + metric(2, 2)) / 3.0;
    domain.conformal = true;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            domain.conformal &= std::abs(metric(i, j) - (i == j ? h2 : 0.0)) <= 1e-12 * h2;

    const double iso = options.iso ? *options.iso : requireIso(volume);
    if (!std::isfinite(iso)) throw UsageError("iso must be a finite number");
    if (!hexMesh && options.region != Region::Interior)
        throw UsageError("region= applies to -hex only (a -quad surface has no region)");
    if (options.iso2 && options.region != Region::Interval)
        throw UsageError("iso2= needs region=interval");
    if (options.sphereRadius && options.region != Region::Exterior)
        throw UsageError("sphere= needs region=exterior");

    const double tie = tieMargin(volume);
    switch (options.region) {
    case Region::Interior:
        domain.terms.push_back(isoTerm(iso, volume.inside, tie));
        domain.surfaceNames = {"isosurface"};
        break;
    case Region::Exterior: {
        // Exactly the complement of the interior: the tie band around the isovalue, outside the
        // object, is exterior material (a margin toward the exterior would leave the points
        // where the surface touches a grid point, a torus's tangent plane, in neither domain).
        const Term inside = isoTerm(iso, volume.inside, tie);
        Term outside = inside;
        outside.sign = -outside.sign;
        domain.terms.push_back(outside);
        // The outer sphere: centred on the object's bounding box, by default twice its radius.
        const openvdb::CoordBBox box = materialBoundingBox(*volume.grid, inside);
        if (box.empty())
            throw InputError(volume.source, "nothing is inside the isosurface at iso " + messageNumber(iso));
        Vec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
        for (int corner = 0; corner < 8; ++corner) {
            const Vec3 w = domain.indexToWorld(Vec3(corner & 1 ? box.max().x() : box.min().x(),
                                                    corner & 2 ? box.max().y() : box.min().y(),
                                                    corner & 4 ? box.max().z() : box.min().z()));
            lo = minComponent(lo, w);
            hi = maxComponent(hi, w);
        }
        Term sphere;
        sphere.kind = Term::Kind::Sphere;
        sphere.center = 0.5 * (lo + hi);
        const double halfDiagonal = 0.5 * (hi - lo).length();
        sphere.radius = options.sphereRadius ? *options.sphereRadius : 2.0 * halfDiagonal;
        if (!(sphere.radius > 0.0) || !std::isfinite(sphere.radius))
            throw UsageError("sphere=" + messageNumber(sphere.radius) + " must be a positive radius");
        if (sphere.radius <= halfDiagonal)
            throw UsageError("sphere=" + messageNumber(sphere.radius) + " does not enclose the object (its "
                             "bounding box needs a radius above " + messageNumber(halfDiagonal) + ")");
        domain.terms.push_back(sphere);
        domain.surfaceNames = {"isosurface", "outer_sphere"};
        break;
    }
    case Region::Interval: {
        if (!options.iso2) throw UsageError("region=interval needs iso2=");
        const double a = std::min(iso, *options.iso2), b = std::max(iso, *options.iso2);
        if (!(a < b)) throw UsageError("region=interval needs iso2 different from iso");
        // Material is a <= F <= b whatever the volume's inside side.
        domain.terms.push_back(isoTerm(a, Inside::Above, tie));
        domain.terms.push_back(isoTerm(b, Inside::Below, tie));
        domain.surfaceNames = {"isosurface_" + messageNumber(a), "isosurface_" + messageNumber(b)};
        break;
    }
    }
    return domain;
}

} // namespace contour
} // namespace vdbmesh
