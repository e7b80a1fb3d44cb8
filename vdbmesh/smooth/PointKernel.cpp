/// @file PointKernel.cpp
/// @brief MovingPoints and HexBatch (PointKernel.h). Built with -fno-math-errno and
/// -fno-trapping-math (CMakeLists.txt), so that square roots and masked divisions vectorize;
/// an AVX-512 or AVX2 clone is picked at load time where the CPU has it. None uses fused
/// multiply-adds, so all give the same bits (a smoothed mesh's .vtu is the same byte for byte),
/// and the measures and the shape energy have those of the scalar formulas in PointEnergy.h.

#include "vdbmesh/smooth/PointKernel.h"

#include "vdbmesh/quality/Quality.h"
#include "vdbmesh/smooth/PointEnergy.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace vdbmesh {
namespace smooth {
namespace internal {

namespace {

/// exp(x): x = k ln 2 + r with |r| <= ln(2) / 2 (Cody and Waite's two-part ln 2, so k ln 2 is
/// exact), exp(r) by its Taylor series to r^13 (error under 1e-17), 2^k put into the exponent
/// bits. k comes from adding 1.5 * 2^52, which leaves round(x / ln 2) in the low bits. Always
/// inlined: a loop that calls it vectorizes only then (the worst-first gradient's would not).
[[gnu::always_inline]] inline double expInRange(double x)
{
    constexpr double kLog2e = 1.4426950408889634074, kShift = 6755399441055744.0; // 1.5 * 2^52
    constexpr double kLn2High = 6.93147180369123816490e-01, kLn2Low = 1.90821492927058770002e-10;
    x = std::min(600.0, std::max(-700.0, x));
    const double shifted = x * kLog2e + kShift;
    const double k = shifted - kShift;
    const double r = (x - k * kLn2High) - k * kLn2Low;
    // Horner's scheme on 1 / j!, j = 13 down to 0 (written out: a loop here would keep the
    // caller's loop from vectorizing).
    double p = 1.0 / 6227020800.0;
    p = p * r + 1.0 / 479001600.0;
    p = p * r + 1.0 / 39916800.0;
    p = p * r + 1.0 / 3628800.0;
    p = p * r + 1.0 / 362880.0;
    p = p * r + 1.0 / 40320.0;
    p = p * r + 1.0 / 5040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
    const std::int64_t exponent =
        (__builtin_bit_cast(std::int64_t, shifted) - __builtin_bit_cast(std::int64_t, kShift) + 1023) << 52;
    return p * __builtin_bit_cast(double, exponent);
}

/// One Verdict point's measures and, @a WithGradient, its energy's derivatives by its axes.
struct PointValues {
    double det, scaled, condition, energy;
    bool live; ///< a term of the worst-first energy not cut off (the condition's: corners only)
    double da[3], db[3], dc[3];
};

/// The measures of the point with axes a, b, c: scoreHexPoint's formulas in its order of
/// operations (the same bits), written for the vectorizer (selects, no branches); and
/// hexPointEnergyGradient's derivatives (with the adjugate's squared norm for its G, the same
/// quantity). Weights of d log(kappa^2) / d axis (valid points) and of d q / d axis (measurable
/// ones): shape, kappa^2 and, for an inverted point, -kInvertedEnergy; worst, the slopes of the
/// penalties, d exp(-s (q - floor)) / dq = -s exp(-s (q - floor)) (zero where cut off), the
/// condition's through dq = -q / 2 d log(kappa^2) (corners only).
template <bool Worst, bool WithGradient>
[[gnu::always_inline]] inline PointValues pointValues(double ax, double ay, double az, double bx, double by,
                                                      double bz, double cx, double cy, double cz, double corner,
                                                      const EnergyConstants& k)
{
    PointValues v;
    const double bcx = by * cz - bz * cy, bcy = bz * cx - bx * cz, bcz = bx * cy - by * cx;
    const double cax = cy * az - cz * ay, cay = cz * ax - cx * az, caz = cx * ay - cy * ax;
    const double abx = ay * bz - az * by, aby = az * bx - ax * bz, abz = ax * by - ay * bx;
    const double d = ax * bcx + ay * bcy + az * bcz;
    const double la = ax * ax + ay * ay + az * az, lb = bx * bx + by * by + bz * bz;
    const double lc = cx * cx + cy * cy + cz * cz;
    const bool measurable = (la > kTiny) & (lb > kTiny) & (lc > kTiny);
    const double root = std::sqrt(la * lb * lc);
    const double q = measurable ? d / root : -1.0;
    const double adj = (abx * abx + aby * aby + abz * abz) + (bcx * bcx + bcy * bcy + bcz * bcz) +
                       (cax * cax + cay * cay + caz * caz);
    const double sumF = la + lb + lc;
    const bool valid = d > kTiny;
    const double kappa = std::sqrt(sumF * adj) / d / 3.0;
    const double inverseKappa = valid ? k.conditionScale / kappa : -1.0; // worst: a corner's 2nd quality
    const double exponentScaled = -k.sharpness * (q - k.floor);
    const double exponentCondition = -k.sharpness * (inverseKappa - k.floor);
    const bool cutScaled = exponentScaled < -k.cutoff, cutCondition = exponentCondition < -k.cutoff;
    const double termScaled = cutScaled ? 0.0 : expInRange(exponentScaled);
    const double termCondition = cutCondition ? 0.0 : expInRange(exponentCondition);
    v.det = d;
    v.scaled = q;
    v.condition = valid ? kappa : kMetricUndefined;
    v.energy = Worst ? termScaled + corner * termCondition : valid ? kappa * kappa : kInvertedEnergy * (2.0 - q);
    v.live = !(cutScaled & ((corner == 0.0) | cutCondition));
    if constexpr (WithGradient) {
        const double slopeScaled = exponentScaled < 600.0 ? -k.sharpness * termScaled : 0.0;
        const double slopeCondition = exponentCondition < 600.0 ? -k.sharpness * termCondition : 0.0;
        const double wc = Worst ? corner * slopeCondition * -0.5 * inverseKappa : v.energy;
        const double ws = Worst ? slopeScaled : -kInvertedEnergy;
        const bool withCondition = valid, withScaled = measurable & (Worst | !valid);
        const double s = 2.0 * wc / sumF, t = 2.0 * wc / adj, u = 2.0 * wc / d;
        const double dab = ax * bx + ay * by + az * bz, dbc = bx * cx + by * cy + bz * cz;
        const double dca = cx * ax + cy * ay + cz * az;
        const double wa = s + t * (lb + lc), wb = s + t * (lc + la), wcc = s + t * (la + lb);
        const double iw = ws / root, iq = ws * q;
        const double ia = iq / la, ib = iq / lb, ic = iq / lc;
        auto term = [&](double conditionPart, double scaledPart) {
            return (withCondition ? conditionPart : 0.0) + (withScaled ? scaledPart : 0.0);
        };
        v.da[0] = term(ax * wa - bx * (t * dab) - cx * (t * dca) - bcx * u, bcx * iw - ax * ia);
        v.da[1] = term(ay * wa - by * (t * dab) - cy * (t * dca) - bcy * u, bcy * iw - ay * ia);
        v.da[2] = term(az * wa - bz * (t * dab) - cz * (t * dca) - bcz * u, bcz * iw - az * ia);
        v.db[0] = term(bx * wb - cx * (t * dbc) - ax * (t * dab) - cax * u, cax * iw - bx * ib);
        v.db[1] = term(by * wb - cy * (t * dbc) - ay * (t * dab) - cay * u, cay * iw - by * ib);
        v.db[2] = term(bz * wb - cz * (t * dbc) - az * (t * dab) - caz * u, caz * iw - bz * ib);
        v.dc[0] = term(cx * wcc - ax * (t * dca) - bx * (t * dbc) - abx * u, abx * iw - cx * ic);
        v.dc[1] = term(cy * wcc - ay * (t * dca) - by * (t * dbc) - aby * u, aby * iw - cy * ic);
        v.dc[2] = term(cz * wcc - az * (t * dca) - bz * (t * dbc) - abz * u, abz * iw - cz * ic);
    }
    return v;
}

struct KernelArrays {
    const double* base[9];
    const double* sign[3];
    const double* corner;
    double* det;
    double* scaled;
    double* condition;
    double* energy;
    double* gradient[3]; ///< null: no gradient
    EnergyConstants constants;
};

/// Every moving point's axes, quality and energy (and, @a WithGradient, its d energy / d y) at
/// the vertex position @a y. Inlined into one clone per energy and output below
/// (target_clones takes no templates); the arrays never overlap (ivdep: GCC would otherwise
/// check 16 pointers pairwise at run time, more than it versions a loop for).
template <bool Worst, bool WithGradient>
[[gnu::always_inline]] inline void pointLoop(size_t n, const double y[3], const KernelArrays& a)
{
    const double *__restrict b0 = a.base[0], *__restrict b1 = a.base[1], *__restrict b2 = a.base[2];
    const double *__restrict b3 = a.base[3], *__restrict b4 = a.base[4], *__restrict b5 = a.base[5];
    const double *__restrict b6 = a.base[6], *__restrict b7 = a.base[7], *__restrict b8 = a.base[8];
    const double *__restrict sign0 = a.sign[0], *__restrict sign1 = a.sign[1], *__restrict sign2 = a.sign[2];
    const double* __restrict corner = a.corner;
    double *__restrict outDet = a.det, *__restrict outScaled = a.scaled;
    double *__restrict outCondition = a.condition, *__restrict outEnergy = a.energy;
    double *__restrict gx = a.gradient[0], *__restrict gy = a.gradient[1], *__restrict gz = a.gradient[2];
    const EnergyConstants constants = a.constants;
    const double yx = y[0], yy = y[1], yz = y[2];
#pragma GCC ivdep
    for (size_t p = 0; p < n; ++p) {
        const double s0 = sign0[p], s1 = sign1[p], s2 = sign2[p];
        const PointValues v = pointValues<Worst, WithGradient>(
            b0[p] + s0 * yx, b1[p] + s0 * yy, b2[p] + s0 * yz, b3[p] + s1 * yx, b4[p] + s1 * yy, b5[p] + s1 * yz,
            b6[p] + s2 * yx, b7[p] + s2 * yy, b8[p] + s2 * yz, corner[p], constants);
        outDet[p] = v.det;
        outScaled[p] = v.scaled;
        outCondition[p] = v.condition;
        outEnergy[p] = v.energy;
        if constexpr (WithGradient) {
            // Weighed by the axes' signs: d axis_k / d y = sign_k.
            gx[p] = s0 * v.da[0] + s1 * v.db[0] + s2 * v.dc[0];
            gy[p] = s0 * v.da[1] + s1 * v.db[1] + s2 * v.dc[1];
            gz[p] = s0 * v.da[2] + s1 * v.db[2] + s2 * v.dc[2];
        }
    }
}

[[gnu::target_clones("avx512f", "avx2", "default")]] void shapeEnergies(size_t n, const double y[3], const KernelArrays& a)
{
    pointLoop<false, false>(n, y, a);
}
[[gnu::target_clones("avx512f", "avx2", "default")]] void shapeEnergiesAndGradients(size_t n, const double y[3],
                                                                      const KernelArrays& a)
{
    pointLoop<false, true>(n, y, a);
}
[[gnu::target_clones("avx512f", "avx2", "default")]] void worstEnergies(size_t n, const double y[3], const KernelArrays& a)
{
    pointLoop<true, false>(n, y, a);
}
[[gnu::target_clones("avx512f", "avx2", "default")]] void worstEnergiesAndGradients(size_t n, const double y[3],
                                                                      const KernelArrays& a)
{
    pointLoop<true, true>(n, y, a);
}

/// HexBatch's arrays: per corner and coordinate, one row of HexBatch::kSize hexes.
using HexRows = double[24][HexBatch::kSize];

/// The axes of Verdict point @a slot of the hexes in @a x, at hex @a i: slot 0 the centre
/// (hexCentreAxes' sums, in its order), slot 1 + c corner c's edges (hexCornerEdges).
struct PointAxes {
    double v[9];
};
template <int Slot> [[gnu::always_inline]] inline PointAxes slotAxes(const HexRows& x, size_t i)
{
    PointAxes a;
    if constexpr (Slot == 0) {
        for (int j = 0; j < 3; ++j) {
            auto at = [&](int c) { return x[3 * c + j][i]; };
            a.v[j] = (at(1) + at(2) + at(5) + at(6)) - (at(0) + at(3) + at(4) + at(7));
            a.v[3 + j] = (at(2) + at(3) + at(6) + at(7)) - (at(0) + at(1) + at(4) + at(5));
            a.v[6 + j] = (at(4) + at(5) + at(6) + at(7)) - (at(0) + at(1) + at(2) + at(3));
        }
    } else {
        constexpr int c = Slot - 1;
        for (int k = 0; k < 3; ++k)
            for (int j = 0; j < 3; ++j) a.v[3 * k + j] = x[3 * kHexCornerNeighbours[c][k] + j][i] - x[3 * c + j][i];
    }
    return a;
}

/// Measures point @a Slot of hexes 0 .. n - 1 into the hexes' worst scaled Jacobian, worst
/// corner condition number, inverted flag and whether any term is not cut off.
template <int Slot>
[[gnu::always_inline]] inline void measureSlot(size_t n, const HexRows& x, double* __restrict scaled,
                                               double* __restrict condition, double* __restrict inverted,
                                               double* __restrict live, const EnergyConstants& k)
{
    constexpr double corner = Slot == 0 ? 0.0 : 1.0;
    // The centre's Jacobian is its determinant / 64 (its axes are 4x edges).
    constexpr double jacobianScale = Slot == 0 ? 1.0 / 64.0 : 1.0;
#pragma GCC ivdep
    for (size_t i = 0; i < n; ++i) {
        const PointAxes a = slotAxes<Slot>(x, i);
        const PointValues v = pointValues<true, false>(a.v[0], a.v[1], a.v[2], a.v[3], a.v[4], a.v[5], a.v[6],
                                                       a.v[7], a.v[8], corner, k);
        scaled[i] = v.scaled < scaled[i] ? v.scaled : scaled[i];
        if constexpr (Slot != 0) condition[i] = v.condition > condition[i] ? v.condition : condition[i];
        inverted[i] = v.det * jacobianScale <= 0 ? 1.0 : inverted[i];
        live[i] = v.live ? 1.0 : live[i];
    }
}

[[gnu::target_clones("avx512f", "avx2", "default")]] void measureHexes(size_t n, const HexRows& x, double* scaled,
                                                          double* condition, double* inverted, double* live,
                                                          const EnergyConstants& k)
{
    for (size_t i = 0; i < n; ++i) {
        scaled[i] = std::numeric_limits<double>::max();
        condition[i] = inverted[i] = live[i] = 0.0;
    }
    measureSlot<0>(n, x, scaled, condition, inverted, live, k);
    measureSlot<1>(n, x, scaled, condition, inverted, live, k);
    measureSlot<2>(n, x, scaled, condition, inverted, live, k);
    measureSlot<3>(n, x, scaled, condition, inverted, live, k);
    measureSlot<4>(n, x, scaled, condition, inverted, live, k);
    measureSlot<5>(n, x, scaled, condition, inverted, live, k);
    measureSlot<6>(n, x, scaled, condition, inverted, live, k);
    measureSlot<7>(n, x, scaled, condition, inverted, live, k);
    measureSlot<8>(n, x, scaled, condition, inverted, live, k);
}

/// Adds the energy of point @a Slot of hexes 0 .. n - 1 to @a energy and its gradient to @a g
/// (per corner and coordinate): a corner's edge k runs from it to its neighbour n_k, the
/// centre's axes from the near faces to the far ones.
template <int Slot>
[[gnu::always_inline]] inline void energySlot(size_t n, const HexRows& x, double* __restrict energy, HexRows& g,
                                              const EnergyConstants& k)
{
    constexpr double corner = Slot == 0 ? 0.0 : 1.0;
#pragma GCC ivdep
    for (size_t i = 0; i < n; ++i) {
        const PointAxes a = slotAxes<Slot>(x, i);
        const PointValues v = pointValues<true, true>(a.v[0], a.v[1], a.v[2], a.v[3], a.v[4], a.v[5], a.v[6],
                                                      a.v[7], a.v[8], corner, k);
        energy[i] += v.energy;
        const double* d[3] = {v.da, v.db, v.dc};
        if constexpr (Slot == 0) {
            for (int c = 0; c < 8; ++c)
                for (int j = 0; j < 3; ++j) {
                    const auto& far = kOnFarFace[c];
                    g[3 * c + j][i] += (far[0] ? d[0][j] : -d[0][j]) + (far[1] ? d[1][j] : -d[1][j]) +
                                       (far[2] ? d[2][j] : -d[2][j]);
                }
        } else {
            constexpr int c = Slot - 1;
            for (int j = 0; j < 3; ++j) {
                g[3 * kHexCornerNeighbours[c][0] + j][i] += d[0][j];
                g[3 * kHexCornerNeighbours[c][1] + j][i] += d[1][j];
                g[3 * kHexCornerNeighbours[c][2] + j][i] += d[2][j];
                g[3 * c + j][i] -= (d[0][j] + d[1][j]) + d[2][j];
            }
        }
    }
}

[[gnu::target_clones("avx512f", "avx2", "default")]] void hexEnergiesAndGradients(size_t n, const HexRows& x, double* energy,
                                                                     HexRows& g, const EnergyConstants& k)
{
    for (size_t i = 0; i < n; ++i) energy[i] = 0.0;
    for (auto& row : g)
        for (size_t i = 0; i < n; ++i) row[i] = 0.0;
    // The centre first, then the corners, as scorePoints sums them.
    energySlot<0>(n, x, energy, g, k);
    energySlot<1>(n, x, energy, g, k);
    energySlot<2>(n, x, energy, g, k);
    energySlot<3>(n, x, energy, g, k);
    energySlot<4>(n, x, energy, g, k);
    energySlot<5>(n, x, energy, g, k);
    energySlot<6>(n, x, energy, g, k);
    energySlot<7>(n, x, energy, g, k);
    energySlot<8>(n, x, energy, g, k);
}

} // namespace

double vectorExp(double x) { return expInRange(x); }

void MovingPoints::resize(size_t n)
{
    for (auto* v : {&mBase[0], &mBase[1], &mBase[2], &mBase[3], &mBase[4], &mBase[5], &mBase[6], &mBase[7],
                    &mBase[8], &mSign[0], &mSign[1], &mSign[2], &mCorner, &mDet, &mScaled, &mCondition, &mEnergy,
                    &mGradient[0], &mGradient[1], &mGradient[2]})
        v->resize(n);
}

void MovingPoints::evaluate(const Vec3& y, bool withGradient)
{
    const size_t n = size();
    KernelArrays a{};
    for (int i = 0; i < 9; ++i) a.base[i] = mBase[i].data();
    for (int k = 0; k < 3; ++k) a.sign[k] = mSign[k].data();
    a.corner = mCorner.data();
    a.det = mDet.data();
    a.scaled = mScaled.data();
    a.condition = mCondition.data();
    a.energy = mEnergy.data();
    a.constants = {mSharpness, mConditionScale, 0.0, std::numeric_limits<double>::infinity()};
    const double at[3] = {y.x(), y.y(), y.z()};
    if (!withGradient) {
        (mWorst ? worstEnergies : shapeEnergies)(n, at, a);
        return;
    }
    for (int k = 0; k < 3; ++k) a.gradient[k] = mGradient[k].data();
    (mWorst ? worstEnergiesAndGradients : shapeEnergiesAndGradients)(n, at, a);
}

void HexBatch::measure(size_t n) { measureHexes(n, mX, mScaled, mCondition, mInverted, mLive, mConstants); }

void HexBatch::evaluate(size_t n)
{
    measure(n);
    // Most hexes of a wide patch lie far above its worst (all their terms cut off): only the
    // others get exponentials and derivatives, packed so that they still fill the vector lanes.
    size_t packed = 0;
    for (size_t i = 0; i < n; ++i) {
        if (mLive[i] == 0.0) {
            mSlot[i] = kDead;
            continue;
        }
        for (int r = 0; r < 24; ++r) mPacked[r][packed] = mX[r][i];
        mSlot[i] = packed++;
    }
    hexEnergiesAndGradients(packed, mPacked, mPackedEnergy, mPackedGradient, mConstants);
}

} // namespace internal
} // namespace smooth
} // namespace vdbmesh
