/// @file PointEnergy.h
/// @brief The energy the smoother minimizes at one Verdict point of a hex (a corner or the
/// centre, given by its three axes a, b, c) in each mode, and its exact derivatives with
/// respect to the axes. Internal to vdbmesh/smooth.
///
/// With det = a . (b x c), F = |a|^2 + |b|^2 + |c|^2 and G = |b x c|^2 + |c x a|^2 + |a x b|^2:
/// scaled Jacobian q = det / (|a| |b| |c|), condition number kappa = sqrt(F G) / (3 det). The
/// derivatives follow from d det / da = b x c, dF / da = 2a, dG / da = 2 (a (|b|^2 + |c|^2) -
/// b (a.b) - c (a.c)), and their cyclic forms.
#pragma once

#include "vdbmesh/core/ElementGeometry.h"
#include "vdbmesh/core/Mesh.h"
#include "vdbmesh/quality/Quality.h"
#include "vdbmesh/smooth/LocalImprover.h"

#include <algorithm>
#include <cmath>

namespace vdbmesh {
namespace smooth {
namespace internal {

/// Verdict's threshold below which a squared length or determinant counts as zero.
constexpr double kTiny = 1e-30;
/// Energy of an inverted point in the shape energy: far above any condition number squared.
constexpr double kInvertedEnergy = 1e8;
/// Untangling pushes every scaled Jacobian above this: a squared hinge on the scaled (not the
/// plain) Jacobian, so an inverted sliver of a buffer layer weighs as much as a large hex.
constexpr double kUntangleAim = 0.25;
/// The last-resort untangler pushes every Jacobian (divided by the cube of the local size, 1
/// for a unit cube's corner) above this.
constexpr double kJacobianAim = 0.1;

inline double untangleEnergy(double scaled)
{
    const double gap = std::max(0.0, kUntangleAim - scaled);
    return gap * gap;
}

inline double jacobianUntangleEnergy(double normalized)
{
    const double gap = std::max(0.0, kJacobianAim - normalized);
    return gap * gap;
}

/// Adds one Verdict point of a hex (corner or centre) to @a ev: scaled Jacobian, Jacobian,
/// condition (corners only) and the energy of the mode.
/// @param jacobianScale  1 for corners, 1/64 for the centre (its axes are 4x edges)
inline void scoreHexPoint(const Vec3& a, const Vec3& b, const Vec3& c, double jacobianScale, bool corner,
                          const ScoreParams& p, LocalEval& ev, bool& inverted, bool* cutOff = nullptr)
{
    const double det = tripleProduct(a, b, c);
    const double la = a.lengthSqr(), lb = b.lengthSqr(), lc = c.lengthSqr();
    const double scaled = (la > kTiny && lb > kTiny && lc > kTiny) ? det / std::sqrt(la * lb * lc) : -1.0;
    const double jac = det * jacobianScale;
    if (jac <= 0) inverted = true;
    ev.minScaled = std::min(ev.minScaled, scaled);
    double condition = kMetricUndefined;
    // The centre's condition number counts only in the shape energy.
    if (det > kTiny && (corner || p.mode == Mode::Shape)) {
        const double adj = a.cross(b).lengthSqr() + b.cross(c).lengthSqr() + c.cross(a).lengthSqr();
        condition = std::sqrt((la + lb + lc) * adj) / det / 3.0;
    }
    if (corner) ev.maxCondition = std::max(ev.maxCondition, condition);
    switch (p.mode) {
    case Mode::Untangle: ev.energy += untangleEnergy(scaled); break;
    case Mode::UntangleJacobian: ev.energy += jacobianUntangleEnergy(jac / (p.size * p.size * p.size)); break;
    case Mode::Shape: ev.energy += det > kTiny ? condition * condition : kInvertedEnergy * (2.0 - scaled); break;
    case Mode::Worst: {
        const double conditionQuality = det > kTiny ? p.conditionScale / condition : -1.0;
        ev.energy += penalty(p, scaled);
        if (corner) ev.energy += penalty(p, conditionQuality);
        // Both terms cut off: the point's gradient (penaltySlope) is zero too.
        if (cutOff) *cutOff = penaltyCutOff(p, scaled) && (!corner || penaltyCutOff(p, conditionQuality));
        break;
    }
    }
}

/// The derivatives @a d of scoreHexPoint's energy (same mode and arguments) with respect to the
/// axes a, b, c; only those in the bit mask @a axes are computed (the others are left as they
/// are). Where the energy is flat (a collapsed axis, a hinge at rest), they are zero.
inline void hexPointEnergyGradient(const Vec3& a, const Vec3& b, const Vec3& c, double jacobianScale, bool corner,
                                   const ScoreParams& p, unsigned axes, Vec3 d[3])
{
    const Vec3* axis[3] = {&a, &b, &c};
    // d det / d axis; det needs the first, the others only their own axes (an edge neighbour
    // of a moving corner asks for one).
    Vec3 cofactor[3] = {b.cross(c), Vec3(0.0), Vec3(0.0)};
    if (axes & 2u) cofactor[1] = c.cross(a);
    if (axes & 4u) cofactor[2] = a.cross(b);
    const double det = a.dot(cofactor[0]);
    const double len[3] = {a.lengthSqr(), b.lengthSqr(), c.lengthSqr()};
    for (int k = 0; k < 3; ++k)
        if (axes >> k & 1u) d[k] = Vec3(0.0);
    // weight * d q / d axis, q the scaled Jacobian det / (|a| |b| |c|).
    auto addScaled = [&](double weight) {
        if (!(len[0] > kTiny && len[1] > kTiny && len[2] > kTiny) || weight == 0) return;
        const double inverseRoot = 1.0 / std::sqrt(len[0] * len[1] * len[2]);
        const double q = det * inverseRoot;
        for (int k = 0; k < 3; ++k)
            if (axes >> k & 1u) d[k] += cofactor[k] * (weight * inverseRoot) - *axis[k] * (weight * q / len[k]);
    };
    // weight * d log(kappa^2) / d axis = weight (dF / F + dG / G - 2 d det / det), det > kTiny;
    // G = sum over axis pairs of |x|^2 |y|^2 - (x.y)^2.
    const double dots[3] = {a.dot(b), b.dot(c), c.dot(a)}; // pairs (0,1), (1,2), (2,0)
    const double sumF = len[0] + len[1] + len[2];
    auto sumG = [&]() {
        return len[0] * len[1] - dots[0] * dots[0] + len[1] * len[2] - dots[1] * dots[1] + len[2] * len[0] -
               dots[2] * dots[2];
    };
    auto addLogCondition = [&](double weight, double g) {
        if (weight == 0) return;
        const double s = 2.0 * weight / sumF, t = 2.0 * weight / g, u = 2.0 * weight / det;
        for (int k = 0; k < 3; ++k) {
            if (!(axes >> k & 1u)) continue;
            const int i = (k + 1) % 3, j = (k + 2) % 3;
            // x_k . x_i is dots[k]; x_k . x_j is dots[j].
            d[k] += *axis[k] * (s + t * (len[i] + len[j])) - *axis[i] * (t * dots[k]) - *axis[j] * (t * dots[j]) -
                    cofactor[k] * u;
        }
    };
    switch (p.mode) {
    case Mode::Untangle: {
        const bool measurable = len[0] > kTiny && len[1] > kTiny && len[2] > kTiny;
        const double gap = kUntangleAim - (measurable ? det / std::sqrt(len[0] * len[1] * len[2]) : -1.0);
        if (gap > 0) addScaled(-2.0 * gap);
        break;
    }
    case Mode::UntangleJacobian: {
        const double unit = jacobianScale / (p.size * p.size * p.size);
        const double gap = kJacobianAim - det * unit;
        if (gap > 0)
            for (int k = 0; k < 3; ++k)
                if (axes >> k & 1u) d[k] = cofactor[k] * (-2.0 * gap * unit);
        break;
    }
    case Mode::Shape:
        if (det > kTiny) {
            const double g = sumG();
            addLogCondition(sumF * g / (9.0 * det * det), g);
        } else {
            addScaled(-kInvertedEnergy);
        }
        break;
    case Mode::Worst: {
        const bool measurable = len[0] > kTiny && len[1] > kTiny && len[2] > kTiny;
        const double scaled = measurable ? det / std::sqrt(len[0] * len[1] * len[2]) : -1.0;
        addScaled(penaltySlope(p, scaled));
        if (corner && det > kTiny) {
            // q = conditionScale / kappa: dq = -q / 2 d log(kappa^2).
            const double g = sumG();
            const double q = p.conditionScale * 3.0 * det / std::sqrt(sumF * g);
            addLogCondition(penaltySlope(p, q) * -0.5 * q, g);
        }
        break;
    }
    }
}

} // namespace internal
} // namespace smooth
} // namespace vdbmesh
