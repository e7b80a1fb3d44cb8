#include "vdbmesh/contour/Qef.h"

#include <Eigen/Dense>

#include <cmath>

namespace vdbmesh {

namespace {

/// y = A x for the symmetric 3x3 matrix stored as xx xy xz yy yz zz.
inline Vec3 multiply(const double a[6], const Vec3& x)
{
    return Vec3(a[0] * x.x() + a[1] * x.y() + a[2] * x.z(), a[1] * x.x() + a[3] * x.y() + a[4] * x.z(),
                a[2] * x.x() + a[4] * x.y() + a[5] * x.z());
}

/// The largest eigenvalue of a symmetric positive semi-definite matrix with characteristic
/// polynomial p(l) = l^3 - trace l^2 + minors l - det, by Newton's method from
/// trace - minors / trace: an upper bound (minors / trace <= l2 + l3) within (l2 + l3)^2 / l1 of
/// the root, right of which p is increasing and convex, so the iterates fall monotonically onto
/// it. Newton's error after a step of d is about 2 d^2 / l1: once a step is under 1e-7 trace,
/// its result is within 1e-13 and is returned. Returns false when they have not settled after a
/// few steps (a double largest root, where Newton slows to a halving per step).
inline bool largestEigenvalue(double trace, double minors, double det, double& largest)
{
    double l = trace - minors / trace;
    for (int step = 0; step < 8; ++step) {
        const double p = ((l - trace) * l + minors) * l - det;
        const double slope = (3.0 * l - 2.0 * trace) * l + minors;
        if (!(slope > 0)) return false;
        const double next = l - p / slope;
        if (!(l - next > 1e-7 * trace)) {
            largest = std::min(l, std::max(next, 0.0));
            return true;
        }
        l = next;
    }
    return false;
}

} // namespace

bool Qef::solveSmoothPatch(const Vec3& r, double truncation, Vec3& x) const
{
    // Rank 1 (one plane, up to noise): the pseudo-inverse is v1 v1^T / l1, and the projector
    // v1 v1^T is the polynomial (A - l2)(A - l3) / ((l1 - l2)(l1 - l3)) of A, whose terms need
    // only l1 and the sums l2 + l3 = trace - l1, l2 l3 = det / l1: no eigenvectors, no roots of
    // unity. Taken only when l2 + l3 <= truncation * l1 (then l2 is under the truncation too).
    const double* a = mAtA;
    const double trace = a[0] + a[3] + a[5];
    const double minors = a[0] * a[3] - a[1] * a[1] + a[0] * a[5] - a[2] * a[2] + a[3] * a[5] - a[4] * a[4];
    const double det = a[0] * (a[3] * a[5] - a[4] * a[4]) - a[1] * (a[1] * a[5] - a[4] * a[2]) +
                       a[2] * (a[1] * a[4] - a[3] * a[2]);
    double l1 = 0;
    if (!(trace > 0) || !largestEigenvalue(trace, minors, det, l1) || !(l1 > 0)) return false;
    const double rest = trace - l1; // l2 + l3
    if (!(rest <= truncation * l1)) return false;
    const double product = std::max(det, 0.0) / l1; // l2 l3
    const double gaps = l1 * l1 - l1 * rest + product;  // (l1 - l2)(l1 - l3)
    if (!(gaps > 0)) return false;
    const Vec3 ar = multiply(a, r);
    x = (multiply(a, ar) - ar * rest + r * product) / (l1 * gaps);
    return std::isfinite(x.x()) && std::isfinite(x.y()) && std::isfinite(x.z());
}

QefSolution Qef::solve(double truncation) const
{
    QefSolution s;
    if (mCount == 0) return s;
    s.mass = mSum / double(mCount);
    const Vec3 r = mAtb - multiply(mAtA, s.mass);
    Vec3 smooth;
    if (solveSmoothPatch(r, truncation, smooth)) {
        s.point = smooth + s.mass;
        s.rank = 1;
        return s;
    }
    Eigen::Matrix3d A;
    A << mAtA[0], mAtA[1], mAtA[2], mAtA[1], mAtA[3], mAtA[4], mAtA[2], mAtA[4], mAtA[5];
    const Eigen::Vector3d m(s.mass.x(), s.mass.y(), s.mass.z());
    const Eigen::Vector3d rr(r.x(), r.y(), r.z());
    // A is symmetric positive semi-definite: its eigen-decomposition is its SVD.
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(A);
    const Eigen::Vector3d sigma = eig.eigenvalues();
    const double largest = sigma.cwiseAbs().maxCoeff();
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    for (int i = 0; i < 3; ++i) {
        if (largest > 0 && sigma[i] > truncation * largest) {
            const Eigen::Vector3d u = eig.eigenvectors().col(i);
            x += u * (u.dot(rr) / sigma[i]);
            ++s.rank;
        }
    }
    x += m;
    s.point = Vec3(x[0], x[1], x[2]);
    return s;
}

} // namespace vdbmesh
