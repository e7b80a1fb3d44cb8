/// @file ShapeKernel.cpp
/// @brief ShapePoints (ShapeKernel.h). Built with -fno-math-errno (CMakeLists.txt), so that
/// square roots vectorize; an AVX2 clone is picked at load time where the CPU has it. Neither
/// uses fused multiply-adds, so both give the bits of the scalar formulas in PointEnergy.h.

#include "vdbmesh/smooth/ShapeKernel.h"

#include "vdbmesh/quality/Quality.h"
#include "vdbmesh/smooth/PointEnergy.h"

#include <cmath>

namespace vdbmesh {
namespace smooth {
namespace internal {

namespace {

struct KernelArrays {
    const double* base[9];
    const double* sign[3];
    double* det;
    double* scaled;
    double* condition;
    double* energy;
    double* gradient[3]; ///< null: no gradient
};

/// One point's axes, quality and shape energy: scoreHexPoint's formulas in its order of
/// operations (the same bits), written for the vectorizer (selects, no branches).
#define VDBMESH_SHAPE_POINT                                                                                   \
    const double s0 = sign0[p], s1 = sign1[p], s2 = sign2[p];                                                \
    const double ax = b0[p] + s0 * yx, ay = b1[p] + s0 * yy, az = b2[p] + s0 * yz;                          \
    const double bx = b3[p] + s1 * yx, by = b4[p] + s1 * yy, bz = b5[p] + s1 * yz;                          \
    const double cx = b6[p] + s2 * yx, cy = b7[p] + s2 * yy, cz = b8[p] + s2 * yz;                          \
    const double bcx = by * cz - bz * cy, bcy = bz * cx - bx * cz, bcz = bx * cy - by * cx;                  \
    const double cax = cy * az - cz * ay, cay = cz * ax - cx * az, caz = cx * ay - cy * ax;                  \
    const double abx = ay * bz - az * by, aby = az * bx - ax * bz, abz = ax * by - ay * bx;                  \
    const double d = ax * bcx + ay * bcy + az * bcz;                                                         \
    const double la = ax * ax + ay * ay + az * az, lb = bx * bx + by * by + bz * bz;                         \
    const double lc = cx * cx + cy * cy + cz * cz;                                                           \
    const bool measurable = (la > kTiny) & (lb > kTiny) & (lc > kTiny);                                        \
    const double root = std::sqrt(la * lb * lc);                                                             \
    const double q = measurable ? d / root : -1.0;                                                           \
    const double adj = (abx * abx + aby * aby + abz * abz) + (bcx * bcx + bcy * bcy + bcz * bcz) +           \
                       (cax * cax + cay * cay + caz * caz);                                                   \
    const double sumF = la + lb + lc;                                                                        \
    const bool valid = d > kTiny;                                                                            \
    const double kappa = std::sqrt(sumF * adj) / d / 3.0;                                                    \
    const double e = valid ? kappa * kappa : kInvertedEnergy * (2.0 - q);                                    \
    outDet[p] = d;                                                                                           \
    outScaled[p] = q;                                                                                        \
    outCondition[p] = valid ? kappa : kMetricUndefined;                                                      \
    outEnergy[p] = e;

#define VDBMESH_SHAPE_SETUP                                                                                   \
    const double *__restrict b0 = a.base[0], *__restrict b1 = a.base[1], *__restrict b2 = a.base[2];         \
    const double *__restrict b3 = a.base[3], *__restrict b4 = a.base[4], *__restrict b5 = a.base[5];         \
    const double *__restrict b6 = a.base[6], *__restrict b7 = a.base[7], *__restrict b8 = a.base[8];         \
    const double *__restrict sign0 = a.sign[0], *__restrict sign1 = a.sign[1], *__restrict sign2 = a.sign[2]; \
    double *__restrict outDet = a.det, *__restrict outScaled = a.scaled;                                     \
    double *__restrict outCondition = a.condition, *__restrict outEnergy = a.energy;                         \
    const double yx = y[0], yy = y[1], yz = y[2];

[[gnu::target_clones("avx2", "default")]] void shapeEnergies(size_t n, const double y[3], const KernelArrays& a)
{
    VDBMESH_SHAPE_SETUP
#pragma GCC ivdep
    for (size_t p = 0; p < n; ++p) {
        VDBMESH_SHAPE_POINT
    }
}

/// shapeEnergies and each point's d energy / d y: hexPointEnergyGradient's Mode::Shape terms
/// (with the adjugate's squared norm for G, the same quantity), weighed by the axes' signs.
[[gnu::target_clones("avx2", "default")]] void shapeEnergiesAndGradients(size_t n, const double y[3],
                                                                      const KernelArrays& a)
{
    VDBMESH_SHAPE_SETUP
    double *__restrict gx = a.gradient[0], *__restrict gy = a.gradient[1], *__restrict gz = a.gradient[2];
#pragma GCC ivdep
    for (size_t p = 0; p < n; ++p) {
        VDBMESH_SHAPE_POINT
        // A valid point: weight * d log(kappa^2) / d axis, weight = kappa^2.
        const double s = 2.0 * e / sumF, t = 2.0 * e / adj, u = 2.0 * e / d;
        const double dab = ax * bx + ay * by + az * bz, dbc = bx * cx + by * cy + bz * cz;
        const double dca = cx * ax + cy * ay + cz * az;
        const double wa = s + t * (lb + lc), wb = s + t * (lc + la), wc = s + t * (la + lb);
        double dax = ax * wa - bx * (t * dab) - cx * (t * dca) - bcx * u;
        double day = ay * wa - by * (t * dab) - cy * (t * dca) - bcy * u;
        double daz = az * wa - bz * (t * dab) - cz * (t * dca) - bcz * u;
        double dbx = bx * wb - cx * (t * dbc) - ax * (t * dab) - cax * u;
        double dby = by * wb - cy * (t * dbc) - ay * (t * dab) - cay * u;
        double dbz = bz * wb - cz * (t * dbc) - az * (t * dab) - caz * u;
        double dcx = cx * wc - ax * (t * dca) - bx * (t * dbc) - abx * u;
        double dcy = cy * wc - ay * (t * dca) - by * (t * dbc) - aby * u;
        double dcz = cz * wc - az * (t * dca) - bz * (t * dbc) - abz * u;
        // An inverted one: -kInvertedEnergy * d q / d axis, zero where q is not measurable.
        const double w = -kInvertedEnergy / root, wq = -kInvertedEnergy * q;
        const double ia = wq / la, ib = wq / lb, ic = wq / lc;
        const double ix = bcx * w - ax * ia, iy = bcy * w - ay * ia, iz = bcz * w - az * ia;
        const double jx = cax * w - bx * ib, jy = cay * w - by * ib, jz = caz * w - bz * ib;
        const double kx = abx * w - cx * ic, ky = aby * w - cy * ic, kz = abz * w - cz * ic;
        dax = valid ? dax : measurable ? ix : 0.0;
        day = valid ? day : measurable ? iy : 0.0;
        daz = valid ? daz : measurable ? iz : 0.0;
        dbx = valid ? dbx : measurable ? jx : 0.0;
        dby = valid ? dby : measurable ? jy : 0.0;
        dbz = valid ? dbz : measurable ? jz : 0.0;
        dcx = valid ? dcx : measurable ? kx : 0.0;
        dcy = valid ? dcy : measurable ? ky : 0.0;
        dcz = valid ? dcz : measurable ? kz : 0.0;
        gx[p] = s0 * dax + s1 * dbx + s2 * dcx;
        gy[p] = s0 * day + s1 * dby + s2 * dcy;
        gz[p] = s0 * daz + s1 * dbz + s2 * dcz;
    }
}

#undef VDBMESH_SHAPE_POINT
#undef VDBMESH_SHAPE_SETUP

} // namespace

void ShapePoints::resize(size_t n)
{
    for (auto& b : mBase) b.resize(n);
    for (auto& s : mSign) s.resize(n);
    mCorner.resize(n);
}

void ShapePoints::evaluate(const Vec3& y, bool withGradient)
{
    const size_t n = size();
    for (auto* v : {&mDet, &mScaled, &mCondition, &mEnergy}) v->resize(n);
    KernelArrays a{};
    for (int i = 0; i < 9; ++i) a.base[i] = mBase[i].data();
    for (int k = 0; k < 3; ++k) a.sign[k] = mSign[k].data();
    a.det = mDet.data();
    a.scaled = mScaled.data();
    a.condition = mCondition.data();
    a.energy = mEnergy.data();
    const double at[3] = {y.x(), y.y(), y.z()};
    if (!withGradient) {
        shapeEnergies(n, at, a);
        return;
    }
    for (int k = 0; k < 3; ++k) {
        mGradient[k].resize(n);
        a.gradient[k] = mGradient[k].data();
    }
    shapeEnergiesAndGradients(n, at, a);
}

} // namespace internal
} // namespace smooth
} // namespace vdbmesh
