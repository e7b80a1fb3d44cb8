/// @file Domain.h
/// @brief The meshed domain as the intersection of half-spaces g_j < 0, one per bounding surface
/// (the isosurface, a second isovalue, an outer sphere), sampled on the fine grid.
///
/// A grid point is material when every g_j is negative there. The first g_j that a non-material
/// point violates names the surface a sign-change edge crosses, so each boundary quad knows which
/// surface it lies on.
#pragma once

#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/contour/LeafBlock.h"

#include <openvdb/math/Mat3.h>
#include <openvdb/tools/Interpolation.h>

#include <vector>

namespace vdbmesh {
namespace contour {

/// Fine grid point of coarse point @a c at @a stride voxels per cell.
inline openvdb::Coord fine(const openvdb::Coord& c, int stride)
{
    return openvdb::Coord(c.x() * stride, c.y() * stride, c.z() * stride);
}

/// Trilinear interpolation of the values @a v at the corners of a unit cell (corner i at offset
/// (i&1, i>>1&1, i>>2&1)) at local position @a f in [0,1]^3; the exact gradient of that
/// interpolant (in the cell's index space) goes to @a gradient.
/// (Always inlined: it runs for every crossing, and a call spills the caller's QEF sums.)
[[gnu::always_inline]] inline double trilinear(const double v[8], const Vec3& f, Vec3& gradient)
{
    const double x = f.x(), y = f.y(), z = f.z();
    // Differences along x on the four x-edges, then blended in y and z.
    const double dx00 = v[1] - v[0], dx10 = v[3] - v[2], dx01 = v[5] - v[4], dx11 = v[7] - v[6];
    const double e00 = v[0] + x * dx00, e10 = v[2] + x * dx10, e01 = v[4] + x * dx01, e11 = v[6] + x * dx11;
    const double f0 = e00 + y * (e10 - e00), f1 = e01 + y * (e11 - e01);
    gradient.x() = (1 - z) * (dx00 + y * (dx10 - dx00)) + z * (dx01 + y * (dx11 - dx01));
    gradient.y() = (1 - z) * (e10 - e00) + z * (e11 - e01);
    gradient.z() = f1 - f0;
    return f0 + z * (f1 - f0);
}

/// One bounding surface: g = sign * (F - iso) on the grid, or |x - centre| - radius in world space.
struct Term {
    enum class Kind { Grid, Sphere } kind = Kind::Grid;
    double sign = 1.0;
    double iso = 0.0;          ///< the isovalue, moved by the tie margin (see makeDomain)
    double requestedIso = 0.0; ///< the isovalue asked for (for messages and measurements)
    Vec3 center{0.0};
    double radius = 0.0;
};

/// The domain at one octree level, with the grid's (affine) index-to-world map.
struct Domain {
    const openvdb::FloatGrid* grid = nullptr;
    std::vector<Term> terms;       ///< index = surface tag
    SurfaceNames surfaceNames;
    int stride = 1;                ///< fine voxels per coarse cell edge: 2^level
    openvdb::math::Mat3d jacobian; ///< world = jacobian * index + translation
    openvdb::math::Mat3d inverse;
    openvdb::math::Mat3d inverseTranspose;
    Vec3 translation{0.0};
    bool mirrored = false;         ///< the map reverses orientation (negative determinant)
    /// J^-1 J^-T: a world step along a world gradient, seen in index space, is
    /// inverseMetric * (index gradient) times the same factor.
    openvdb::math::Mat3d inverseMetric;
    /// J is a multiple of an orthogonal matrix: angles, planes' distances up to one factor, and
    /// so QEF minimizers are the same in index space as in world space.
    bool conformal = false;
    std::string source;

    Vec3 indexToWorld(const Vec3& index) const { return jacobian * index + translation; }
    Vec3 worldToIndex(const Vec3& world) const { return inverse * (world - translation); }
    /// A world-space normal of the index-space plane orthogonal to axis @a axis.
    Vec3 worldNormalOfAxis(int axis) const
    {
        Vec3 e(0.0);
        e[axis] = 1.0;
        return inverseTranspose * e;
    }
};

/// Builds the domain of @a options over @a volume (throws InputError for impossible requests).
Domain makeDomain(const Volume& volume, const ContourOptions& options, bool hexMesh);

/// A grid's trilinear samples at a point and half a voxel either way along each axis (a value
/// and its central-difference gradient: DomainSampler::worldGradient, surfaceDeviation). The
/// seven samples' corners lie in one 3x3x3 block of voxels, read once (27 reads instead of 56);
/// each sample is BoxSampler's own interpolation of its eight corners, so it has
/// BoxSampler::sample's bits.
class HalfVoxelStencil {
public:
    using Accessor = openvdb::FloatGrid::ConstAccessor;

    /// int(std::floor(x)) for x in int's range, without a libm call (the baseline x86-64
    /// target has no rounding instruction).
    static int floorToInt(double x)
    {
        const int i = int(x);
        return i - int(x < double(i));
    }
    static openvdb::Vec3i floorOf(const Vec3& v)
    {
        return openvdb::Vec3i(floorToInt(v.x()), floorToInt(v.y()), floorToInt(v.z()));
    }

    void read(const Accessor& acc, const Vec3& index)
    {
        const openvdb::Coord start(floorOf(index - Vec3(0.5)));
        // The grid does not change under a sampler: the same stencil holds the same values
        // (Newton steps and line searches come back to the same half-voxel cell).
        if (mAcc == &acc && start == mStart) return;
        mStart = start;
        const openvdb::FloatTree::LeafNodeType* leaf = acc.probeConstLeaf(mStart);
        const openvdb::Coord local = mStart - (leaf ? leaf->origin() : openvdb::Coord());
        const bool inLeaf = leaf && local.x() <= 5 && local.y() <= 5 && local.z() <= 5;
        for (int x = 0; x < 3; ++x)
            for (int y = 0; y < 3; ++y)
                for (int z = 0; z < 3; ++z)
                    mValues[x][y][z] = inLeaf ? leaf->getValue(local.offsetBy(x, y, z))
                                              : acc.getValue(mStart.offsetBy(x, y, z));
        mAcc = &acc;
    }

    /// BoxSampler::sample at @a index, which must be one of the seven points of read()'s.
    float sample(const Vec3& index) const
    {
        const openvdb::Vec3i base = floorOf(index);
        const openvdb::Vec3R uvw = index - base;
        const openvdb::Coord o = openvdb::Coord(base) - mStart;
        float data[2][2][2];
        const bool inside = o.x() >= 0 && o.y() >= 0 && o.z() >= 0 && o.x() <= 1 && o.y() <= 1 && o.z() <= 1;
        if (inside) {
            for (int x = 0; x < 2; ++x)
                for (int y = 0; y < 2; ++y)
                    for (int z = 0; z < 2; ++z) data[x][y][z] = mValues[o.x() + x][o.y() + y][o.z() + z];
        } else {
            openvdb::tools::BoxSampler::getValues(data, *mAcc, openvdb::Coord(base));
        }
        return openvdb::tools::BoxSampler::trilinearInterpolation(data, uvw);
    }

    /// sample() at @a index - 0.5 and + 0.5 along each axis a, into @a lo[a] and @a hi[a],
    /// with the same bits: the six trilinear interpolations share their z and y steps where
    /// they read the same samples with the same weights (34 steps instead of 42, one gather).
    void halfSteps(const Vec3& index, float lo[3], float hi[3]) const
    {
        const openvdb::Vec3i base = floorOf(index);
        const openvdb::Vec3R frac = index - base;
        const int ox = base.x() - mStart.x(), oy = base.y() - mStart.y(), oz = base.z() - mStart.z();
        // The shifted points' own cells and weights along their axis, as sample() finds them.
        double weight[3][2];
        bool inside = ox >= 0 && oy >= 0 && oz >= 0 && ox <= 1 && oy <= 1 && oz <= 1;
        for (int a = 0; a < 3 && inside; ++a)
            for (int side = 0; side < 2; ++side) {
                const double p = index[a] + (side ? 0.5 : -0.5);
                const int cell = floorToInt(p);
                weight[a][side] = p - cell;
                inside = cell - mStart[a] == side;
            }
        if (!inside) {
            for (int a = 0; a < 3; ++a) {
                Vec3 l = index, h = index;
                l[a] -= 0.5;
                h[a] += 0.5;
                lo[a] = sample(l);
                hi[a] = sample(h);
            }
            return;
        }
        // z steps at the centre's z weight, for every x and y column of the stencil.
        float z[3][3];
        for (int x = 0; x < 3; ++x)
            for (int y = 0; y < 3; ++y) z[x][y] = lerp(mValues[x][y][oz], mValues[x][y][oz + 1], frac.z());
        // Shifted along x: x columns 0, 1 (lo) and 1, 2 (hi).
        float yx[3];
        for (int x = 0; x < 3; ++x) yx[x] = lerp(z[x][oy], z[x][oy + 1], frac.y());
        lo[0] = lerp(yx[0], yx[1], weight[0][0]);
        hi[0] = lerp(yx[1], yx[2], weight[0][1]);
        // Shifted along y: y rows 0, 1 (lo) and 1, 2 (hi).
        for (int side = 0; side < 2; ++side) {
            const float a = lerp(z[ox][side], z[ox][side + 1], weight[1][side]);
            const float b = lerp(z[ox + 1][side], z[ox + 1][side + 1], weight[1][side]);
            (side ? hi : lo)[1] = lerp(a, b, frac.x());
        }
        // Shifted along z: z layers 0, 1 (lo) and 1, 2 (hi), at their own z weights.
        for (int side = 0; side < 2; ++side) {
            float column[2][2];
            for (int x = 0; x < 2; ++x)
                for (int y = 0; y < 2; ++y)
                    column[x][y] = lerp(mValues[ox + x][oy + y][side], mValues[ox + x][oy + y][side + 1],
                                        weight[2][side]);
            const float a = lerp(column[0][0], column[0][1], frac.y());
            const float b = lerp(column[1][0], column[1][1], frac.y());
            (side ? hi : lo)[2] = lerp(a, b, frac.x());
        }
    }

private:
    /// One step of BoxSampler::trilinearInterpolation, with its bits.
    static float lerp(float a, float b, double weight)
    {
        const double step = (b - a) * weight;
        return float(a + float(step));
    }

    openvdb::Coord mStart;
    float mValues[3][3][3];
    const Accessor* mAcc = nullptr;
};

/// Samples a Domain; holds its own grid accessor, so make one per thread.
class DomainSampler {
public:
    explicit DomainSampler(const Domain& domain)
        : mDomain(domain), mAccessor(domain.grid->getConstAccessor()) {}

    const Domain& domain() const { return mDomain; }

    /// g_j at a fine grid point.
    double value(int term, const openvdb::Coord& fine) const
    {
        const Term& t = mDomain.terms[term];
        if (t.kind == Term::Kind::Grid) return t.sign * (double(mAccessor.getValue(fine)) - t.iso);
        return (mDomain.indexToWorld(fine.asVec3d()) - t.center).length() - t.radius;
    }

    /// g_j at a fine index-space position (trilinear interpolation of the grid).
    double value(int term, const Vec3& fineIndex) const
    {
        const Term& t = mDomain.terms[term];
        if (t.kind == Term::Kind::Grid) return t.sign * (double(boxSample(fineIndex)) - t.iso);
        return (mDomain.indexToWorld(fineIndex) - t.center).length() - t.radius;
    }

    /// BoxSampler::sample of the grid at @a fineIndex, with its bits; where the eight corners
    /// lie in one leaf (7 in 8 points along each axis) they are read from it directly, not
    /// through eight accessor look-ups.
    float boxSample(const Vec3& fineIndex) const
    {
        const openvdb::Vec3i base = HalfVoxelStencil::floorOf(fineIndex);
        const openvdb::Vec3R uvw = fineIndex - base;
        const openvdb::Coord c(base);
        float (&data)[2][2][2] = mCorners;
        // The grid does not change under a sampler: the last cell's corners still hold.
        if (!mCornersRead || c != mCornersAt) {
            const openvdb::FloatTree::LeafNodeType* leaf = mAccessor.probeConstLeaf(c);
            const openvdb::Coord local = leaf ? c - leaf->origin() : openvdb::Coord(7);
            if (local.x() < 7 && local.y() < 7 && local.z() < 7) {
                const openvdb::Index o = openvdb::FloatTree::LeafNodeType::coordToOffset(local);
                for (int x = 0; x < 2; ++x)
                    for (int y = 0; y < 2; ++y)
                        for (int z = 0; z < 2; ++z) data[x][y][z] = leaf->getValue(o + (x << 6) + (y << 3) + z);
            } else {
                openvdb::tools::BoxSampler::getValues(data, mAccessor, c);
            }
            mCornersAt = c;
            mCornersRead = true;
        }
        return openvdb::tools::BoxSampler::trilinearInterpolation(data, uvw);
    }

    /// World-space gradient of g_j at a fine index-space position.
    Vec3 worldGradient(int term, const Vec3& fineIndex) const
    {
        const Term& t = mDomain.terms[term];
        if (t.kind == Term::Kind::Sphere) {
            Vec3 d = mDomain.indexToWorld(fineIndex) - t.center;
            const double len = d.length();
            return len > 0 ? d / len : Vec3(0.0);
        }
        // Central differences of the trilinear interpolant, half a voxel each way.
        mStencil.read(mAccessor, fineIndex);
        float lo[3], hi[3];
        mStencil.halfSteps(fineIndex, lo, hi);
        Vec3 g;
        for (int a = 0; a < 3; ++a) g[a] = hi[a] - lo[a];
        return (mDomain.inverseTranspose * g) * t.sign;
    }

    /// g_j at a fine index-space position and its world-space gradient there: the trilinear
    /// interpolant of the voxel holding the point and that interpolant's exact gradient
    /// (8 samples), so Newton steps converge on the very function they evaluate.
    double valueAndGradient(int term, const Vec3& fineIndex, Vec3& gradient) const
    {
        const Term& t = mDomain.terms[term];
        if (t.kind == Term::Kind::Sphere) {
            gradient = worldGradient(term, fineIndex);
            return value(term, fineIndex);
        }
        const openvdb::Coord lo = openvdb::Coord::floor(fineIndex);
        double v[8];
        gridCorners(lo, v);
        Vec3 g;
        const double value = trilinear(v, fineIndex - lo.asVec3d(), g);
        gradient = (mDomain.inverseTranspose * g) * t.sign;
        return t.sign * (value - t.iso);
    }

    /// World-space gradient of g_j near a point on a grid edge: central differences at the
    /// two grid points of the edge, blended linearly (12 samples instead of 48).
    Vec3 worldGradientNear(int term, const Vec3& fineIndex) const
    {
        const Term& t = mDomain.terms[term];
        if (t.kind == Term::Kind::Sphere) return worldGradient(term, fineIndex);
        const openvdb::Coord lo = openvdb::Coord::floor(fineIndex);
        int axis = 0;
        double w = 0;
        for (int a = 0; a < 3; ++a) {
            const double f = fineIndex[a] - lo[a];
            if (f > w) {
                w = f;
                axis = a;
            }
        }
        openvdb::Coord hi = lo;
        hi[axis] += 1;
        const Vec3 g = centralDifference(lo) * (1.0 - w) + centralDifference(hi) * w;
        return (mDomain.inverseTranspose * g) * t.sign;
    }

    /// The grid at the corners lo + {0,1}^3 (corner i at (i&1, i>>1&1, i>>2&1)), from the leaf
    /// buffers around the last leaf visited (callers walk points in tree order).
    void gridCorners(const openvdb::Coord& lo, double v[8]) const
    {
        if (!mBlockRead || !mBlock.covers(lo) || !mBlock.covers(lo.offsetBy(1))) {
            mBlock.read(mAccessor, openvdb::Coord(lo.x() & ~7, lo.y() & ~7, lo.z() & ~7));
            mBlockRead = true;
        }
        const int x = lo.x() - mBlock.origin().x(), y = lo.y() - mBlock.origin().y(), z = lo.z() - mBlock.origin().z();
        for (int i = 0; i < 8; ++i) v[i] = double(mBlock.value(x + (i & 1), y + ((i >> 1) & 1), z + ((i >> 2) & 1)));
    }

    /// violated() of a fine grid point whose grid value @a gridValue the caller has read
    /// (from a leaf buffer): the same test without the lookup.
    int violated(const openvdb::Coord& fine, float gridValue) const
    {
        for (int j = 0; j < int(mDomain.terms.size()); ++j) {
            const Term& t = mDomain.terms[j];
            const double g = t.kind == Term::Kind::Grid ? t.sign * (double(gridValue) - t.iso) : value(j, fine);
            if (!(g < 0.0)) return j;
        }
        return -1;
    }

    /// -1 when the fine point is material, else the first violated term.
    int violated(const openvdb::Coord& fine) const
    {
        for (int j = 0; j < int(mDomain.terms.size()); ++j)
            if (!(value(j, fine) < 0.0)) return j;
        return -1;
    }

    /// max_j g_j: negative inside, and how far from material a point is.
    double materialValue(const openvdb::Coord& fine) const
    {
        double m = -std::numeric_limits<double>::max();
        for (int j = 0; j < int(mDomain.terms.size()); ++j) m = std::max(m, value(j, fine));
        return m;
    }

private:
    Vec3 centralDifference(const openvdb::Coord& c) const
    {
        Vec3 g;
        for (int a = 0; a < 3; ++a) {
            openvdb::Coord lo = c, hi = c;
            lo[a] -= 1;
            hi[a] += 1;
            g[a] = 0.5 * (double(mAccessor.getValue(hi)) - double(mAccessor.getValue(lo)));
        }
        return g;
    }

    const Domain& mDomain;
    openvdb::FloatGrid::ConstAccessor mAccessor;
    mutable LeafBlock<openvdb::FloatTree> mBlock; ///< gridCorners' leaf neighbourhood
    mutable HalfVoxelStencil mStencil;            ///< worldGradient's samples
    mutable bool mBlockRead = false;
    mutable float mCorners[2][2][2];  ///< boxSample's last cell corners
    mutable openvdb::Coord mCornersAt; ///< and that cell
    mutable bool mCornersRead = false;
};

} // namespace contour
} // namespace vdbmesh
