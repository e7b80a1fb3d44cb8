/// The QEF solver against a reference truncated pseudo-inverse (Eigen's JacobiSVD): the fast
/// rank-1 path and the eigen-decomposition path must give the same minimizer and rank.
#include "vdbmesh/contour/Qef.h"

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <iomanip>
#include <random>
#include <vector>

using vdbmesh::Qef;
using vdbmesh::QefSolution;
using vdbmesh::Vec3;

namespace {

struct Plane {
    Vec3 point, normal;
};

/// The minimizer nearest the mass point with singular values under truncation * largest
/// dropped, by an SVD of the stacked planes (independent of the solver under test).
QefSolution reference(const std::vector<Plane>& planes, double truncation)
{
    Eigen::MatrixXd A(planes.size(), 3);
    Eigen::VectorXd b(planes.size());
    Vec3 mass(0.0);
    for (const Plane& p : planes) mass += p.point;
    mass /= double(planes.size());
    for (size_t i = 0; i < planes.size(); ++i) {
        const Vec3& n = planes[i].normal;
        A.row(Eigen::Index(i)) << n.x(), n.y(), n.z();
        b[Eigen::Index(i)] = n.dot(planes[i].point - mass);
    }
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::VectorXd s = svd.singularValues();
    QefSolution out;
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    for (int i = 0; i < int(s.size()); ++i) {
        // The normal equations' eigenvalues are the squared singular values.
        if (s[i] * s[i] > truncation * s[0] * s[0]) {
            x += svd.matrixV().col(i) * (svd.matrixU().col(i).dot(b) / s[i]);
            ++out.rank;
        }
    }
    out.mass = mass;
    out.point = mass + Vec3(x[0], x[1], x[2]);
    return out;
}

QefSolution solve(const std::vector<Plane>& planes, double truncation)
{
    Qef q;
    for (const Plane& p : planes) q.add(p.point, p.normal);
    return q.solve(truncation);
}

Vec3 unit(std::mt19937& rng)
{
    std::normal_distribution<double> g;
    return Vec3(g(rng), g(rng), g(rng)).unitSafe();
}

/// Planes through points of the unit cell, normals within @a spread of @a axes (cycled).
std::vector<Plane> planes(std::mt19937& rng, const std::vector<Vec3>& axes, double spread, int count)
{
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<Plane> out;
    for (int i = 0; i < count; ++i) {
        const Vec3 n = (axes[size_t(i) % axes.size()] + unit(rng) * spread).unitSafe();
        out.push_back({Vec3(u(rng), u(rng), u(rng)), n});
    }
    return out;
}

void expectSame(const std::vector<Plane>& p, double truncation, const char* what, int trial)
{
    const QefSolution ours = solve(p, truncation), ref = reference(p, truncation);
    ASSERT_EQ(ours.rank, ref.rank) << what << " trial " << trial;
    // Eigen's direct 3x3 eigen-solver (the edge and corner path) is good to ~1e-9 of the cell.
    EXPECT_NEAR((ours.point - ref.point).length(), 0.0, 1e-7) << what << " trial " << trial;
    EXPECT_NEAR((ours.mass - ref.mass).length(), 0.0, 1e-12) << what << " trial " << trial;
}

} // namespace

TEST(Qef, SmoothPatchesMatchTheReference)
{
    std::mt19937 rng(7);
    for (int trial = 0; trial < 2000; ++trial) {
        // From one exact plane to normals spread up to ~17 degrees: rank 1 throughout.
        const double spread = trial % 4 == 0 ? 0.0 : 0.3 * double(trial % 97) / 97.0;
        expectSame(planes(rng, {unit(rng)}, spread, 3 + trial % 10), 0.1, "smooth", trial);
    }
}

TEST(Qef, EdgesAndCornersMatchTheReference)
{
    std::mt19937 rng(11);
    for (int trial = 0; trial < 2000; ++trial) {
        const Vec3 a = unit(rng);
        const Vec3 b = (a.cross(unit(rng))).unitSafe();
        const Vec3 c = a.cross(b);
        const double spread = 0.05 * double(trial % 13) / 13.0;
        expectSame(planes(rng, {a, b}, spread, 4 + trial % 8), 0.1, "edge", trial);
        expectSame(planes(rng, {a, b, c}, spread, 6 + trial % 6), 0.1, "corner", trial);
        // Planes at a shallow angle: the second singular value near the truncation.
        const Vec3 shallow = (a + b * (0.05 + 0.5 * double(trial % 29) / 29.0)).unitSafe();
        expectSame(planes(rng, {a, shallow}, 0.0, 4 + trial % 8), 0.1, "shallow", trial);
    }
}

TEST(Qef, PlanesOfTheUnitCellMeetAtTheCorner)
{
    // Three axis planes through (0.25, 0.5, 0.75): rank 3, the exact corner.
    Qef q;
    q.add(Vec3(0.25, 0.0, 0.0), Vec3(1, 0, 0));
    q.add(Vec3(0.0, 0.5, 0.3), Vec3(0, 1, 0));
    q.add(Vec3(0.9, 0.1, 0.75), Vec3(0, 0, 1));
    const QefSolution s = q.solve();
    EXPECT_EQ(s.rank, 3);
    EXPECT_NEAR((s.point - Vec3(0.25, 0.5, 0.75)).length(), 0.0, 1e-12);
    // One plane, many points on it: the mass point projected onto the plane.
    Qef flat;
    const Vec3 n = Vec3(1, 2, 2) / 3.0;
    for (int i = 0; i < 6; ++i) {
        const Vec3 p = Vec3(0.1 * i, 0.7 - 0.1 * i, 0.2);
        flat.add(p - n * (n.dot(p) - 0.5), n);
    }
    const QefSolution f = flat.solve();
    EXPECT_EQ(f.rank, 1);
    EXPECT_NEAR(n.dot(f.point), 0.5, 1e-12);
    EXPECT_NEAR((f.point - f.mass).cross(n).length(), 0.0, 1e-12);
}

TEST(Qef, BatchGivesTheBitsOfSolve)
{
    // Smooth patches, edges, corners, shallow pairs, weighted planes and empty QEFs, four at a
    // time and in shorter batches: solveBatch must give solve()'s exact bits and rank.
    std::mt19937 rng(23);
    std::uniform_real_distribution<double> weight(0.01, 100.0);
    std::vector<Qef> qefs;
    for (int trial = 0; trial < 3000; ++trial) {
        const Vec3 a = unit(rng), b = a.cross(unit(rng)).unitSafe(), c = a.cross(b);
        const double spread = 0.3 * double(trial % 37) / 37.0;
        std::vector<Plane> p;
        switch (trial % 5) {
        case 0: p = planes(rng, {a}, trial % 3 == 0 ? 0.0 : spread, 3 + trial % 10); break;
        case 1: p = planes(rng, {a, b}, spread * 0.2, 4 + trial % 8); break;
        case 2: p = planes(rng, {a, b, c}, spread * 0.2, 6 + trial % 6); break;
        case 3: p = planes(rng, {a, (a + b * (0.05 + 0.5 * double(trial % 29) / 29.0)).unitSafe()}, 0.0, 4); break;
        default: break; // empty
        }
        Qef q;
        for (const Plane& plane : p) q.add(plane.point, plane.normal * weight(rng), 1.0 / weight(rng));
        qefs.push_back(q);
    }
    size_t smooth = 0, checked = 0;
    for (size_t start = 0; start < qefs.size();) {
        const int count = int(std::min<size_t>(1 + start % Qef::kBatch, qefs.size() - start));
        const Qef* batch[Qef::kBatch];
        QefSolution out[Qef::kBatch];
        for (int k = 0; k < count; ++k) batch[k] = &qefs[start + size_t(k)];
        Qef::solveBatch(batch, count, out);
        for (int k = 0; k < count; ++k) {
            const QefSolution one = batch[k]->solve();
            const size_t i = start + size_t(k);
            ASSERT_EQ(out[k].rank, one.rank) << "QEF " << i;
            ASSERT_EQ(std::memcmp(out[k].point.asPointer(), one.point.asPointer(), 3 * sizeof(double)), 0) << "QEF " << i << " rank " << one.rank << " count " << count << " k " << k << std::setprecision(17) << " " << out[k].point << " vs " << one.point;
            ASSERT_EQ(std::memcmp(out[k].mass.asPointer(), one.mass.asPointer(), 3 * sizeof(double)), 0) << "QEF " << i;
            smooth += one.rank == 1;
            ++checked;
        }
        start += size_t(count);
    }
    EXPECT_EQ(checked, qefs.size());
    // An empty batch reads nothing (its pointers may be anything) and writes nothing.
    const Qef* none[Qef::kBatch] = {nullptr, nullptr, nullptr, nullptr};
    QefSolution untouched[Qef::kBatch];
    untouched[0].rank = 7;
    Qef::solveBatch(none, 0, untouched);
    EXPECT_EQ(untouched[0].rank, 7);
    EXPECT_GT(smooth, qefs.size() / 5); // the vector path was taken
}
