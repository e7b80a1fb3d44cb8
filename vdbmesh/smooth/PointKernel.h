/// @file PointKernel.h
/// @brief The optimization energies (PointEnergy.h: Mode::Shape and Mode::Worst) of all the
/// Verdict points that move with one vertex at once, one array per coordinate, so that the
/// compiler runs several points through one vector register. Internal to vdbmesh/smooth.
///
/// Each moving point's three axes are affine in the vertex's position y: axis k = base_k +
/// sign_k y with sign_k in {-1, 0, 1} (a hex corner's edge from or to the vertex, or not
/// touching it; the centre's axes, sums of opposite faces). A trial position then costs one
/// pass over the arrays, and the derivative of a point's energy with respect to y is the
/// sum of its axis derivatives weighed by those signs.
///
/// HexBatch does the same for whole hexes, every corner moving (the patch descent's energy and
/// the passes' element scores), one row per corner coordinate.
#pragma once

#include "vdbmesh/core/Mesh.h"

#include <cstddef>
#include <vector>

namespace vdbmesh {
namespace smooth {
namespace internal {

/// The worst-first energy's constants: ScoreParams' sharpness, conditionScale, floor and
/// cutoff (for MovingPoints, floor 0 and no cutoff: -sharpness * (q - 0) has the bits of
/// -sharpness q).
struct EnergyConstants {
    double sharpness, conditionScale, floor, cutoff;
};

class MovingPoints {
public:
    /// The energy evaluate() scores: the shape energy (sum of squared condition numbers), or
    /// the worst-first one (exp(-sharpness q) of each scaled Jacobian, and of each corner's
    /// conditionScale / kappa).
    void setEnergy(bool worst, double sharpness, double conditionScale)
    {
        mWorst = worst;
        mSharpness = sharpness;
        mConditionScale = conditionScale;
    }

    /// Makes room for @a n points, to be set by set().
    void resize(size_t n);
    /// Point @a p has axes base[k] + sign[k] y; @a corner: a hex corner (its condition number
    /// counts in the worst), else the centre.
    void set(size_t p, const Vec3 base[3], const double sign[3], bool corner)
    {
        for (int k = 0; k < 3; ++k) {
            for (int j = 0; j < 3; ++j) mBase[3 * k + j][p] = base[k][j];
            mSign[k][p] = sign[k];
        }
        mCorner[p] = corner ? 1.0 : 0.0;
    }
    size_t size() const { return mCorner.size(); }
    bool corner(size_t p) const { return mCorner[p] != 0; }

    /// Scores every point with the vertex at @a y: det(), scaled(), condition() (kMetricUndefined
    /// where det <= 1e-30) and energy() as scoreHexPoint does; with @a withGradient also
    /// gradient(p), d energy(p) / d y, as hexPointEnergyGradient.
    void evaluate(const Vec3& y, bool withGradient);

    double det(size_t p) const { return mDet[p]; }
    double scaled(size_t p) const { return mScaled[p]; }
    double condition(size_t p) const { return mCondition[p]; }
    double energy(size_t p) const { return mEnergy[p]; }
    Vec3 gradient(size_t p) const { return Vec3(mGradient[0][p], mGradient[1][p], mGradient[2][p]); }

private:
    bool mWorst = false;
    double mSharpness = 0, mConditionScale = 0;
    std::vector<double> mBase[9]; ///< axis k, coordinate j: mBase[3 k + j]
    std::vector<double> mSign[3];
    std::vector<double> mCorner;  ///< 1 for a corner, 0 for the centre
    std::vector<double> mDet, mScaled, mCondition, mEnergy, mGradient[3];
};

/// Up to kSize hexes at once, every corner moving: the patch descent's energy
/// (HexModel::energiesAndGradients). Mode::Worst with ScoreParams' floor and cutoff, at all 9
/// Verdict points, with the gradient by each corner. One cheap pass measures every point; the
/// hexes with a term not cut off (on a wide patch, under half of them) are packed and get
/// their exponentials and derivatives.
class HexBatch {
public:
    static constexpr size_t kSize = 64;

    void setEnergy(double sharpness, double conditionScale, double floor, double cutoff)
    {
        mConstants = {sharpness, conditionScale, floor, cutoff};
    }
    /// Hex @a i (< kSize) has the corners @a x.
    void set(size_t i, const Vec3 x[8])
    {
        for (int c = 0; c < 8; ++c)
            for (int j = 0; j < 3; ++j) mX[3 * c + j][i] = x[c][j];
    }
    /// Scores hexes 0 .. @a n - 1 (n <= kSize).
    void evaluate(size_t n);
    /// Only their measures: scaled(), condition() and inverted() (no energy).
    void measure(size_t n);

    double energy(size_t i) const { return mSlot[i] == kDead ? 0.0 : mPackedEnergy[mSlot[i]]; }
    double scaled(size_t i) const { return mScaled[i]; }       ///< the worst of its 9 points
    double condition(size_t i) const { return mCondition[i]; } ///< the worst corner's
    bool inverted(size_t i) const { return mInverted[i] != 0; }
    /// d energy(i) / d corner @a c.
    Vec3 gradient(size_t i, int c) const
    {
        const size_t s = mSlot[i];
        if (s == kDead) return Vec3(0.0);
        return Vec3(mPackedGradient[3 * c][s], mPackedGradient[3 * c + 1][s], mPackedGradient[3 * c + 2][s]);
    }

private:
    static constexpr size_t kDead = ~size_t(0);
    EnergyConstants mConstants{0, 0, 0, 0};
    alignas(64) double mX[24][kSize];     ///< corner c, coordinate j: mX[3 c + j]
    alignas(64) double mScaled[kSize], mCondition[kSize], mInverted[kSize], mLive[kSize];
    size_t mSlot[kSize];                  ///< per hex: its place among the packed, or kDead
    alignas(64) double mPacked[24][kSize], mPackedGradient[24][kSize], mPackedEnergy[kSize];
};

/// exp(x) for x in [-700, 600] (clamped there), to a few units in the last place: a form the
/// compiler vectorizes (libm's exp is a call per value). Exposed for its test.
double vectorExp(double x);

} // namespace internal
} // namespace smooth
} // namespace vdbmesh
