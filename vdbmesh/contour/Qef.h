/// @file Qef.h
/// @brief The quadratic error function of dual contouring: QEF[x] = sum (n_i . (x - p_i))^2,
/// minimized by a truncated SVD around the mass point (Ju et al. 2002).
#pragma once

#include "vdbmesh/core/Mesh.h"

namespace vdbmesh {

struct QefSolution {
    Vec3 point{0.0}; ///< the minimizer nearest the mass point (0 for no planes)
    Vec3 mass{0.0};  ///< the mean of the p_i
    int rank = 0; ///< singular values kept: 1 smooth patch, 2 sharp edge, 3 corner
};

/// Accumulates planes (p_i, n_i), each with a weight (1 / |n_i|^2 here: the planes of unit normals).
class Qef {
public:
    /// Adds the plane through @a p with normal @a n, weighted by @a w: w = 1 / |n|^2 adds the
    /// plane of the unit normal without a square root. Inline: called for every crossing of
    /// every boundary cell.
    void add(const Vec3& p, const Vec3& n, double w = 1.0)
    {
        const Vec3 wn = n * w;
        mAtA[0] += wn.x() * n.x();
        mAtA[1] += wn.x() * n.y();
        mAtA[2] += wn.x() * n.z();
        mAtA[3] += wn.y() * n.y();
        mAtA[4] += wn.y() * n.z();
        mAtA[5] += wn.z() * n.z();
        mAtb += wn * n.dot(p);
        mSum += p;
        ++mCount;
    }
    int count() const { return mCount; }
    /// Solves with singular values below @a truncation times the largest set to zero.
    QefSolution solve(double truncation = 0.1) const;

    /// Up to this many QEFs are solved together by solveBatch.
    static constexpr int kBatch = 4;
    /// solve() of @a count (at most kBatch) QEFs: the smooth-patch path of all of them at once
    /// in SIMD lanes, each lane the same operations as solve() (the same bits), and solve() for
    /// those that are not smooth patches. The smooth-patch solve is a chain of dependent
    /// divisions; side by side, four chains take the time of one.
    static void solveBatch(const Qef* const qefs[], int count, QefSolution out[], double truncation = 0.1);

private:
    /// The minimizer offset (from the mass point, right-hand side @a r) when the system is of
    /// rank 1 under @a truncation, without an eigen-decomposition; false otherwise.
    bool solveSmoothPatch(const Vec3& r, double truncation, Vec3& x) const;

    double mAtA[6] = {0, 0, 0, 0, 0, 0}; // xx xy xz yy yz zz
    Vec3 mAtb{0.0};
    Vec3 mSum{0.0};
    int mCount = 0;
};

} // namespace vdbmesh
