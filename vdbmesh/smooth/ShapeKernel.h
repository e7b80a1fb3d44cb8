/// @file ShapeKernel.h
/// @brief The shape energy (PointEnergy.h, Mode::Shape) of all the Verdict points that move with
/// one vertex at once, one array per coordinate, so that the compiler runs several points
/// through one vector register. Internal to vdbmesh/smooth.
///
/// Each moving point's three axes are affine in the vertex's position y: axis k = base_k +
/// sign_k y with sign_k in {-1, 0, 1} (a hex corner's edge from or to the vertex, or not
/// touching it; the centre's axes, sums of opposite faces). A trial position then costs one
/// pass over the arrays, and the derivative of a point's energy with respect to y is the
/// sum of its axis derivatives weighed by those signs.
#pragma once

#include "vdbmesh/core/Mesh.h"

#include <cstddef>
#include <vector>

namespace vdbmesh {
namespace smooth {
namespace internal {

class ShapePoints {
public:
    /// Makes room for @a n points, to be set by set().
    void resize(size_t n);
    /// Point @a p has axes base[k] + sign[k] y; @a corner: a hex corner (its condition number
    /// counts in the worst), else the centre (only its energy does).
    void set(size_t p, const Vec3 base[3], const double sign[3], bool corner)
    {
        for (int k = 0; k < 3; ++k) {
            for (int j = 0; j < 3; ++j) mBase[3 * k + j][p] = base[k][j];
            mSign[k][p] = sign[k];
        }
        mCorner[p] = corner;
    }
    size_t size() const { return mCorner.size(); }
    bool corner(size_t p) const { return mCorner[p] != 0; }

    /// Scores every point with the vertex at @a y: det(), scaled(), condition() (kMetricUndefined
    /// where det <= 1e-30), energy() as scoreHexPoint in Mode::Shape; with @a withGradient also
    /// gradient(p), d energy(p) / d y.
    void evaluate(const Vec3& y, bool withGradient);

    double det(size_t p) const { return mDet[p]; }
    double scaled(size_t p) const { return mScaled[p]; }
    double condition(size_t p) const { return mCondition[p]; }
    double energy(size_t p) const { return mEnergy[p]; }
    Vec3 gradient(size_t p) const { return Vec3(mGradient[0][p], mGradient[1][p], mGradient[2][p]); }

private:
    std::vector<double> mBase[9]; ///< axis k, coordinate j: mBase[3 k + j]
    std::vector<double> mSign[3];
    std::vector<char> mCorner;
    std::vector<double> mDet, mScaled, mCondition, mEnergy, mGradient[3];
};

} // namespace internal
} // namespace smooth
} // namespace vdbmesh
