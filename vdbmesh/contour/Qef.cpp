#include "vdbmesh/contour/Qef.h"

#include <Eigen/Dense>

namespace vdbmesh {

void Qef::add(const Vec3& p, const Vec3& n)
{
    mAtA[0] += n.x() * n.x();
    mAtA[1] += n.x() * n.y();
    mAtA[2] += n.x() * n.z();
    mAtA[3] += n.y() * n.y();
    mAtA[4] += n.y() * n.z();
    mAtA[5] += n.z() * n.z();
    mAtb += n * n.dot(p);
    mSum += p;
    ++mCount;
}

QefSolution Qef::solve(double truncation) const
{
    QefSolution s;
    if (mCount == 0) return s;
    s.mass = mSum / double(mCount);
    Eigen::Matrix3d A;
    A << mAtA[0], mAtA[1], mAtA[2], mAtA[1], mAtA[3], mAtA[4], mAtA[2], mAtA[4], mAtA[5];
    const Eigen::Vector3d m(s.mass.x(), s.mass.y(), s.mass.z());
    const Eigen::Vector3d r = Eigen::Vector3d(mAtb.x(), mAtb.y(), mAtb.z()) - A * m;
    // A is symmetric positive semi-definite: its eigen-decomposition is its SVD.
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(A);
    const Eigen::Vector3d sigma = eig.eigenvalues();
    const double largest = sigma.cwiseAbs().maxCoeff();
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    for (int i = 0; i < 3; ++i) {
        if (largest > 0 && sigma[i] > truncation * largest) {
            const Eigen::Vector3d u = eig.eigenvectors().col(i);
            x += u * (u.dot(r) / sigma[i]);
            ++s.rank;
        }
    }
    x += m;
    s.point = Vec3(x[0], x[1], x[2]);
    return s;
}

} // namespace vdbmesh
