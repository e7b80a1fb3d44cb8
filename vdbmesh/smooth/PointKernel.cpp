/// @file PointKernel.cpp
/// @brief MovingPoints (PointKernel.h). Built with -fno-math-errno and -fno-trapping-math
/// (CMakeLists.txt), so that square roots and masked divisions vectorize; an AVX2 clone is
/// picked at load time where the CPU has it. Neither uses fused multiply-adds, so both give
/// the same bits, and the shape energy has those of the scalar formulas in PointEnergy.h.

#include "vdbmesh/smooth/PointKernel.h"

#include "vdbmesh/quality/Quality.h"
#include "vdbmesh/smooth/PointEnergy.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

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

struct KernelArrays {
    const double* base[9];
    const double* sign[3];
    const double* corner;
    double* det;
    double* scaled;
    double* condition;
    double* energy;
    double* gradient[3]; ///< null: no gradient
    double sharpness, conditionScale;
};

/// Every point's axes, quality and energy (and, @a WithGradient, its d energy / d y) at the
/// vertex position @a y. The quality is scoreHexPoint's formulas in its order of operations
/// (the same bits), written for the vectorizer: selects, no branches. Inlined into one clone
/// per energy and output below (target_clones takes no templates); the arrays never overlap
/// (ivdep: GCC would otherwise check 16 pointers pairwise at run time, more than it versions a
/// loop for).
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
    const double sharpness = a.sharpness, conditionScale = a.conditionScale;
    const double yx = y[0], yy = y[1], yz = y[2];
#pragma GCC ivdep
    for (size_t p = 0; p < n; ++p) {
        const double s0 = sign0[p], s1 = sign1[p], s2 = sign2[p];
        const double ax = b0[p] + s0 * yx, ay = b1[p] + s0 * yy, az = b2[p] + s0 * yz;
        const double bx = b3[p] + s1 * yx, by = b4[p] + s1 * yy, bz = b5[p] + s1 * yz;
        const double cx = b6[p] + s2 * yx, cy = b7[p] + s2 * yy, cz = b8[p] + s2 * yz;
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
        const double inverseKappa = valid ? conditionScale / kappa : -1.0; // worst: a corner's 2nd quality
        const double e = Worst ? expInRange(-sharpness * q) + corner[p] * expInRange(-sharpness * inverseKappa)
                               : valid ? kappa * kappa : kInvertedEnergy * (2.0 - q);
        outDet[p] = d;
        outScaled[p] = q;
        outCondition[p] = valid ? kappa : kMetricUndefined;
        outEnergy[p] = e;
        if constexpr (WithGradient) {
            // hexPointEnergyGradient's terms (with the adjugate's squared norm for its G, the same
            // quantity), weighed by the axes' signs. Weights of d log(kappa^2) / d axis (valid
            // points) and of d q / d axis (measurable ones): shape, kappa^2 and, for an inverted
            // point, -kInvertedEnergy; worst, the slopes of the penalties, d exp(-s q) / dq =
            // -s exp(-s q), the condition's through dq = -q / 2 d log(kappa^2) (corners only).
            const double slopeScaled = -sharpness * q < 600.0 ? -sharpness * expInRange(-sharpness * q) : 0.0;
            const double slopeCondition =
                -sharpness * inverseKappa < 600.0 ? -sharpness * expInRange(-sharpness * inverseKappa) : 0.0;
            const double wc = Worst ? corner[p] * slopeCondition * -0.5 * inverseKappa : e;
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
            const double dax = term(ax * wa - bx * (t * dab) - cx * (t * dca) - bcx * u, bcx * iw - ax * ia);
            const double day = term(ay * wa - by * (t * dab) - cy * (t * dca) - bcy * u, bcy * iw - ay * ia);
            const double daz = term(az * wa - bz * (t * dab) - cz * (t * dca) - bcz * u, bcz * iw - az * ia);
            const double dbx = term(bx * wb - cx * (t * dbc) - ax * (t * dab) - cax * u, cax * iw - bx * ib);
            const double dby = term(by * wb - cy * (t * dbc) - ay * (t * dab) - cay * u, cay * iw - by * ib);
            const double dbz = term(bz * wb - cz * (t * dbc) - az * (t * dab) - caz * u, caz * iw - bz * ib);
            const double dcx = term(cx * wcc - ax * (t * dca) - bx * (t * dbc) - abx * u, abx * iw - cx * ic);
            const double dcy = term(cy * wcc - ay * (t * dca) - by * (t * dbc) - aby * u, aby * iw - cy * ic);
            const double dcz = term(cz * wcc - az * (t * dca) - bz * (t * dbc) - abz * u, abz * iw - cz * ic);
            gx[p] = s0 * dax + s1 * dbx + s2 * dcx;
            gy[p] = s0 * day + s1 * dby + s2 * dcy;
            gz[p] = s0 * daz + s1 * dbz + s2 * dcz;
        }
    }
}

[[gnu::target_clones("avx2", "default")]] void shapeEnergies(size_t n, const double y[3], const KernelArrays& a)
{
    pointLoop<false, false>(n, y, a);
}
[[gnu::target_clones("avx2", "default")]] void shapeEnergiesAndGradients(size_t n, const double y[3],
                                                                      const KernelArrays& a)
{
    pointLoop<false, true>(n, y, a);
}
[[gnu::target_clones("avx2", "default")]] void worstEnergies(size_t n, const double y[3], const KernelArrays& a)
{
    pointLoop<true, false>(n, y, a);
}
[[gnu::target_clones("avx2", "default")]] void worstEnergiesAndGradients(size_t n, const double y[3],
                                                                      const KernelArrays& a)
{
    pointLoop<true, true>(n, y, a);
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
    a.sharpness = mSharpness;
    a.conditionScale = mConditionScale;
    const double at[3] = {y.x(), y.y(), y.z()};
    if (!withGradient) {
        (mWorst ? worstEnergies : shapeEnergies)(n, at, a);
        return;
    }
    for (int k = 0; k < 3; ++k) a.gradient[k] = mGradient[k].data();
    (mWorst ? worstEnergiesAndGradients : shapeEnergiesAndGradients)(n, at, a);
}

} // namespace internal
} // namespace smooth
} // namespace vdbmesh
