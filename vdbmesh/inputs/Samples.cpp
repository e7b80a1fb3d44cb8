/// @file Samples.cpp
/// @brief Analytic shapes as exact narrow-band signed distance grids.
///
/// Only leaves that can touch the band are ever allocated: the signed distance is 1-Lipschitz,
/// so a block whose centre is farther from the surface than the band plus half the block
/// diagonal holds no band voxel. Blocks are split recursively from one box around the shape,
/// so the work and memory scale with the band (surface area / voxel^2), not the bounding box.
#include "vdbmesh/inputs/Samples.h"

#include "vdbmesh/core/Error.h"

#include <openvdb/tools/SignedFloodFill.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace vdbmesh {

namespace {

using LeafT = openvdb::FloatTree::LeafNodeType;
using Distance = std::function<double(const Vec3&)>;

constexpr double kPi = 3.14159265358979323846;

/// More band leaves than this (4 GB of voxels) means a voxel size far too small for the shape.
constexpr size_t kMaxLeaves = size_t(1) << 21;

double sphereDistance(const Vec3& p, const Vec3& c, double r) { return (p - c).length() - r; }

/// Torus around the z axis through @a c: major radius @a R, minor radius @a r.
double torusDistance(const Vec3& p, const Vec3& c, double R, double r)
{
    const Vec3 q = p - c;
    const double ring = std::sqrt(q.x() * q.x() + q.y() * q.y()) - R;
    return std::sqrt(ring * ring + q.z() * q.z()) - r;
}

/// Exact distance to an axis-aligned box: outside, the length of the clamped excess;
/// inside, minus the distance to the nearest face.
double boxDistance(const Vec3& p, const Vec3& c, const Vec3& h)
{
    const Vec3 q(std::abs(p.x() - c.x()) - h.x(), std::abs(p.y() - c.y()) - h.y(),
                 std::abs(p.z() - c.z()) - h.z());
    const Vec3 outside(std::max(q.x(), 0.0), std::max(q.y(), 0.0), std::max(q.z(), 0.0));
    return outside.length() + std::min(std::max(q.x(), std::max(q.y(), q.z())), 0.0);
}

/// Union of two balls of radius @a r centred at c +- (d/2, 0, 0), 0 < d < 2r.
/// Outside, the distance to a union is the smaller distance to either ball. Inside, the
/// nearest boundary point is the radial projection onto one sphere when that point is not
/// swallowed by the other ball, otherwise it lies on the crease circle where they meet
/// (the closest point of a spherical cap to a point outside it is on the cap's rim).
double bubbleDistance(const Vec3& p, const Vec3& c, double r, double d)
{
    const Vec3 q = p - c;
    const Vec3 c1(-0.5 * d, 0, 0), c2(0.5 * d, 0, 0);
    const double d1 = (q - c1).length() - r, d2 = (q - c2).length() - r;
    const double outside = std::min(d1, d2);
    if (outside >= 0) return outside;

    // Crease circle: plane x = 0, radius a around the x axis.
    const double a = std::sqrt(r * r - 0.25 * d * d);
    const double rho = std::sqrt(q.y() * q.y() + q.z() * q.z());
    double best = std::sqrt(q.x() * q.x() + (rho - a) * (rho - a));
    // The radial projection onto sphere i lies outside ball j exactly when it is on i's far
    // side of the crease plane (x <= 0 for sphere 1). At a centre every direction is nearest,
    // including the one pointing away from the other ball.
    const Vec3 v1 = q - c1, v2 = q - c2;
    if (v1.length() == 0 || c1.x() + r * v1.x() / v1.length() <= 0) best = std::min(best, -d1);
    if (v2.length() == 0 || c2.x() + r * v2.x() / v2.length() >= 0) best = std::min(best, -d2);
    return -best;
}

/// World-space box that holds the shape, before padding by the band.
struct Bounds {
    Vec3 min, max;
};

/// Collects the origins of leaves that may hold a voxel with |distance| < band, by recursive
/// splitting of a cube of leaves.
class BandLeafFinder {
public:
    BandLeafFinder(const Distance& distance, double voxel, double band)
        : mDistance(distance), mVoxel(voxel), mBand(band) {}

    /// @a lo: index of the first leaf of the cube (in leaf units), @a size: leaves per side.
    void find(const openvdb::Coord& lo, int size, std::vector<openvdb::Coord>& out) const
    {
        const int voxels = size * int(LeafT::DIM);
        const openvdb::Coord origin(lo.x() * int(LeafT::DIM), lo.y() * int(LeafT::DIM),
                                    lo.z() * int(LeafT::DIM));
        // Block centre in world space; voxels of the block span [origin, origin + voxels - 1].
        const Vec3 centre = (origin.asVec3d() + 0.5 * double(voxels - 1)) * mVoxel;
        const double halfDiagonal = 0.5 * std::sqrt(3.0) * double(voxels - 1) * mVoxel;
        if (std::abs(mDistance(centre)) >= mBand + halfDiagonal) return;
        if (size == 1) {
            if (out.size() >= kMaxLeaves) {
                std::ostringstream msg;
                msg << "voxel size " << mVoxel << " needs more than " << kMaxLeaves
                    << " leaf nodes for this shape (use a larger voxel)";
                throw UsageError(msg.str());
            }
            out.push_back(origin);
            return;
        }
        const int half = size / 2;
        for (int i = 0; i < 8; ++i)
            find(lo + openvdb::Coord((i & 1) * half, ((i >> 1) & 1) * half, ((i >> 2) & 1) * half),
                 half, out);
    }

private:
    const Distance& mDistance;
    double mVoxel, mBand;
};

/// Fills one leaf per task with the exact distance; voxels outside the band stay inactive
/// at +-background so signedFloodFill sees consistent signs.
struct FillBandLeaves {
    const Distance* distance;
    const std::vector<openvdb::Coord>* origins;
    std::vector<LeafT*>* leaves;
    double voxel;
    double band; ///< halfWidth * voxel; voxels with |distance| < band are active
    float background;

    void operator()(const tbb::blocked_range<size_t>& range) const
    {
        for (size_t n = range.begin(); n != range.end(); ++n) {
            auto leaf = std::make_unique<LeafT>((*origins)[n], background, false);
            bool any = false;
            for (auto it = leaf->beginValueAll(); it; ++it) {
                const Vec3 world = it.getCoord().asVec3d() * voxel;
                const double d = (*distance)(world);
                if (std::abs(d) < band) {
                    it.setValue(float(d));
                    it.setValueOn(true);
                    any = true;
                } else {
                    it.setValue(d < 0 ? -background : background);
                }
            }
            if (any) (*leaves)[n] = leaf.release();
        }
    }
};

openvdb::FloatGrid::Ptr makeLevelSet(const Distance& distance, const Bounds& bounds,
                                     double voxel, double halfWidth, const std::string& name)
{
    const double band = halfWidth * voxel;
    const float background = float(band);

    // Smallest power-of-two cube of leaves that covers the padded bounds.
    const double pad = band + 2 * voxel;
    const openvdb::Coord lo(int(std::floor((bounds.min.x() - pad) / voxel)),
                            int(std::floor((bounds.min.y() - pad) / voxel)),
                            int(std::floor((bounds.min.z() - pad) / voxel)));
    const openvdb::Coord hi(int(std::ceil((bounds.max.x() + pad) / voxel)),
                            int(std::ceil((bounds.max.y() + pad) / voxel)),
                            int(std::ceil((bounds.max.z() + pad) / voxel)));
    auto toLeaf = [](int v) {
        return v >= 0 ? v / int(LeafT::DIM) : -((-v + int(LeafT::DIM) - 1) / int(LeafT::DIM));
    };
    const openvdb::Coord leafLo(toLeaf(lo.x()), toLeaf(lo.y()), toLeaf(lo.z()));
    const openvdb::Coord leafHi(toLeaf(hi.x()), toLeaf(hi.y()), toLeaf(hi.z()));
    const openvdb::Coord span = leafHi - leafLo;
    const int extent = std::max(span.x(), std::max(span.y(), span.z())) + 1;
    int size = 1;
    while (size < extent) size *= 2;

    std::vector<openvdb::Coord> origins;
    BandLeafFinder(distance, voxel, band).find(leafLo, size, origins);

    std::vector<LeafT*> leaves(origins.size(), nullptr);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, origins.size()),
                      FillBandLeaves{&distance, &origins, &leaves, voxel, band, background});

    auto tree = std::make_shared<openvdb::FloatTree>(background);
    for (auto* leaf : leaves)
        if (leaf) tree->addLeaf(leaf);
    openvdb::tools::signedFloodFill(*tree);

    auto grid = openvdb::FloatGrid::create(tree);
    grid->setTransform(openvdb::math::Transform::createLinearTransform(voxel));
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    grid->setName(name);
    return grid;
}

void require(bool ok, const std::string& name, const std::string& what)
{
    if (!ok) throw UsageError("sample " + name + ": " + what);
}

bool positive(double v) { return std::isfinite(v) && v > 0; }

} // namespace

const std::vector<std::string>& sampleNames()
{
    static const std::vector<std::string> names{"sphere", "torus", "box", "bubble"};
    return names;
}

Sample makeSample(const std::string& name, const SampleParams& params)
{
    require(positive(params.voxel), name, "voxel must be a positive number");
    require(std::isfinite(params.halfWidth) && params.halfWidth >= 1, name,
            "halfWidth must be at least 1 voxel");
    require(std::isfinite(params.center.x()) && std::isfinite(params.center.y()) &&
                std::isfinite(params.center.z()),
            name, "center must be finite");

    const Vec3 c = params.center;
    Sample sample;
    Bounds bounds;
    if (name == "sphere") {
        const double r = params.radius;
        require(positive(r), name, "radius must be positive");
        sample.distance = [c, r](const Vec3& p) { return sphereDistance(p, c, r); };
        sample.exactVolume = 4.0 / 3.0 * kPi * r * r * r;
        sample.genus = 0;
        bounds = {c - Vec3(r), c + Vec3(r)};
    } else if (name == "torus") {
        const double R = params.radius, r = params.minor;
        require(positive(R) && positive(r), name, "radius and minor must be positive");
        require(r < R, name, "minor radius must be smaller than the major radius");
        sample.distance = [c, R, r](const Vec3& p) { return torusDistance(p, c, R, r); };
        sample.exactVolume = 2.0 * kPi * kPi * R * r * r;
        sample.genus = 1;
        bounds = {c - Vec3(R + r, R + r, r), c + Vec3(R + r, R + r, r)};
    } else if (name == "box") {
        const Vec3 h = params.half;
        require(positive(h.x()) && positive(h.y()) && positive(h.z()), name,
                "half extents must be positive");
        sample.distance = [c, h](const Vec3& p) { return boxDistance(p, c, h); };
        sample.exactVolume = 8.0 * h.x() * h.y() * h.z();
        sample.genus = 0;
        bounds = {c - h, c + h};
    } else if (name == "bubble") {
        const double r = params.radius, d = params.separation;
        require(positive(r), name, "radius must be positive");
        require(positive(d) && d < 2 * r, name,
                "separation must be between 0 and twice the radius (the spheres must overlap)");
        sample.distance = [c, r, d](const Vec3& p) { return bubbleDistance(p, c, r, d); };
        const double lens = kPi * (4 * r + d) * (2 * r - d) * (2 * r - d) / 12.0;
        sample.exactVolume = 2.0 * (4.0 / 3.0 * kPi * r * r * r) - lens;
        sample.genus = 0;
        bounds = {c - Vec3(0.5 * d + r, r, r), c + Vec3(0.5 * d + r, r, r)};
    } else {
        std::string known;
        for (const auto& n : sampleNames()) known += (known.empty() ? "" : ", ") + n;
        throw UsageError("unknown sample '" + name + "' (use one of: " + known + ")");
    }

    Volume& volume = sample.volume;
    volume.grid = makeLevelSet(sample.distance, bounds, params.voxel, params.halfWidth, name);
    volume.iso = 0.0;
    volume.inside = Inside::Below;
    volume.source = "sample:" + name;
    volume.name = name;
    return sample;
}

} // namespace vdbmesh
