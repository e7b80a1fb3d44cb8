// Qef::solveBatch: Qef::solve's smooth-patch path (Qef.cpp) for four QEFs in the lanes of one
// vector. Every expression below is the scalar one in its order of operations, branches turned
// into lane masks, so each lane gets the bits solve() gets.
#include "vdbmesh/contour/Qef.h"

namespace vdbmesh {

namespace {

using Lanes = double __attribute__((vector_size(4 * sizeof(double))));
using Mask = long long __attribute__((vector_size(4 * sizeof(double))));

static_assert(Qef::kBatch == 4, "one lane per QEF");

[[gnu::always_inline]] inline bool any(const Mask& m) { return (m[0] | m[1] | m[2] | m[3]) != 0; }

/// std::max(a, b) and std::min(a, b), lane by lane (b when a < b, and a otherwise).
[[gnu::always_inline]] inline Lanes maxOf(const Lanes& a, const Lanes& b) { return a < b ? b : a; }
[[gnu::always_inline]] inline Lanes minOf(const Lanes& a, const Lanes& b) { return b < a ? b : a; }

/// The lanes of @a x that are finite: x - x is 0 exactly for them, NaN for an infinity or NaN.
[[gnu::always_inline]] inline Mask finite(const Lanes& x) { return (x - x) == 0.0; }

} // namespace

[[gnu::target_clones("avx2", "default")]] void Qef::solveBatch(const Qef* const qefs[], int count,
                                                                QefSolution out[], double truncation)
{
    if (count <= 0) return; // no QEF to read, not even the one unused lanes repeat
    // Unused lanes repeat the first QEF; their results are not read.
    Lanes a[6], atb[3], sum[3], n;
    Mask used;
    for (int k = 0; k < kBatch; ++k) {
        const Qef& q = *qefs[k < count ? k : 0];
        for (int i = 0; i < 6; ++i) a[i][k] = q.mAtA[i];
        for (int i = 0; i < 3; ++i) {
            atb[i][k] = q.mAtb[i];
            sum[i][k] = q.mSum[i];
        }
        n[k] = double(q.mCount);
        used[k] = k < count && q.mCount > 0 ? -1 : 0;
    }
    // solve(): the mass point and the right-hand side around it.
    const Lanes mass[3] = {sum[0] / n, sum[1] / n, sum[2] / n};
    const auto multiply = [&](const Lanes x[3], Lanes y[3]) {
        y[0] = a[0] * x[0] + a[1] * x[1] + a[2] * x[2];
        y[1] = a[1] * x[0] + a[3] * x[1] + a[4] * x[2];
        y[2] = a[2] * x[0] + a[4] * x[1] + a[5] * x[2];
    };
    Lanes ax[3];
    multiply(mass, ax);
    const Lanes r[3] = {atb[0] - ax[0], atb[1] - ax[1], atb[2] - ax[2]};

    // solveSmoothPatch(): the invariants, then largestEigenvalue()'s Newton steps.
    const Lanes trace = a[0] + a[3] + a[5];
    const Lanes minors = a[0] * a[3] - a[1] * a[1] + a[0] * a[5] - a[2] * a[2] + a[3] * a[5] - a[4] * a[4];
    const Lanes det = a[0] * (a[3] * a[5] - a[4] * a[4]) - a[1] * (a[1] * a[5] - a[4] * a[2]) +
                      a[2] * (a[1] * a[4] - a[3] * a[2]);
    const Lanes zero = {0.0, 0.0, 0.0, 0.0};
    Mask active = used & (trace > 0.0);
    Mask settled = active & 0;
    Lanes l1 = zero;
    Lanes l = trace - minors / trace;
    for (int step = 0; step < 8 && any(active); ++step) {
        const Lanes p = ((l - trace) * l + minors) * l - det;
        const Lanes slope = (3.0 * l - 2.0 * trace) * l + minors;
        active &= slope > 0.0; // a lane without a positive slope fails
        const Lanes next = l - p / slope;
        const Mask now = active & ~(l - next > 1e-7 * trace);
        l1 = now ? minOf(l, maxOf(next, zero)) : l1;
        settled |= now;
        active &= ~now;
        l = active ? next : l;
    }
    Mask ok = settled & (l1 > 0.0);
    const Lanes rest = trace - l1; // l2 + l3
    ok &= rest <= truncation * l1;
    const Lanes product = maxOf(det, zero) / l1; // l2 l3
    const Lanes gaps = l1 * l1 - l1 * rest + product;  // (l1 - l2)(l1 - l3)
    ok &= gaps > 0.0;
    Lanes ar[3], aar[3];
    multiply(r, ar);
    multiply(ar, aar);
    const Lanes scale = l1 * gaps;
    Lanes x[3];
    for (int i = 0; i < 3; ++i) {
        x[i] = (aar[i] - ar[i] * rest + r[i] * product) / scale;
        ok &= finite(x[i]);
    }
    for (int k = 0; k < count; ++k) {
        if (!ok[k]) {
            out[k] = qefs[k]->solve(truncation);
            continue;
        }
        out[k].mass = Vec3(mass[0][k], mass[1][k], mass[2][k]);
        out[k].point = Vec3(x[0][k], x[1][k], x[2][k]) + out[k].mass;
        out[k].rank = 1;
    }
}

} // namespace vdbmesh
