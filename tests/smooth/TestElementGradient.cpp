// The hex model's exact energy gradient (ElementModels.h, PointEnergy.h) equals central
// differences of the energy it scores, for every mode and every corner of distorted hexes: good
// ones, ones under the untangling aims, and inverted ones.
#include "vdbmesh/smooth/ElementModels.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <iterator>
#include <random>

using namespace vdbmesh;
using namespace vdbmesh::smooth::internal;

namespace {

/// One hex on nodes 0-7 and its model (not copyable: the model points at the lists).
struct OneHex {
    std::vector<Hex> hexes{Hex{0, 1, 2, 3, 4, 5, 6, 7}};
    std::vector<Quad> none;
    HexModel model{&hexes, &none, {}};
    OneHex() = default;
    OneHex(const OneHex&) = delete;
};

/// One quad, 0 1 2 3, whose reference normal is +z (the unit square's).
struct OneQuad {
    std::vector<Quad> quads{Quad{0, 1, 2, 3}};
    QuadModel model;
    OneQuad()
    {
        model.quads = &quads;
        model.reference = {Vec3(0, 0, 1)};
    }
    OneQuad(const OneQuad&) = delete;
};

const Vec3 kUnitCube[8] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};

/// The energy of the hex's points that move with corner @a m, with corner m at @a y.
double movingEnergy(const HexModel& model, const std::vector<Vec3>& points, int m, const Vec3& y,
                    const ScoreParams& p)
{
    auto at = [&](Index u) -> const Vec3& { return int(u) == m ? y : points[u]; };
    LocalEval ev;
    bool inverted = false;
    model.scorePart(0, m, true, at, p, ev, inverted);
    return ev.energy;
}

struct Counts {
    int compared = 0, nonzero = 0;
};

/// Compares the exact gradient with central differences at every corner of @a points in @a mode;
/// corners where the energy has a kink within the difference step are skipped (counted apart).
Counts compareGradients(const std::vector<Vec3>& points, Mode mode, double size)
{
    const OneHex one;
    const HexModel& model = one.model;
    ScoreParams p;
    p.mode = mode;
    p.size = size;
    p.sharpness = 30.0;
    p.conditionScale = 1.8;
    Counts counts;
    for (int m = 0; m < 8; ++m) {
        auto at = [&](Index u) -> const Vec3& { return points[u]; };
        const Vec3 exact = model.gradientPart(0, m, at, p);
        const double step = 1e-6 * size;
        Vec3 central, forward, backward;
        const double e0 = movingEnergy(model, points, m, points[m], p);
        for (int a = 0; a < 3; ++a) {
            Vec3 hi = points[m], lo = points[m];
            hi[a] += step;
            lo[a] -= step;
            const double eh = movingEnergy(model, points, m, hi, p), el = movingEnergy(model, points, m, lo, p);
            central[a] = (eh - el) / (2 * step);
            forward[a] = (eh - e0) / step;
            backward[a] = (e0 - el) / step;
        }
        const double scale = std::max({central.length(), exact.length(), 1e-12});
        // A hinge or an inversion switching within the step: one-sided differences disagree.
        if ((forward - backward).length() > 1e-3 * scale) continue;
        // Round-off of the differences: an inverted corner's exp(sharpness) term dwarfs the rest.
        if (std::abs(e0) * 1e-15 / step > 1e-5 * scale) continue;
        ++counts.compared;
        counts.nonzero += exact.length() > 1e-9;
        EXPECT_LT((exact - central).length(), 1e-4 * scale)
            << "mode " << int(mode) << " corner " << m << ": exact " << exact << " vs differences " << central;
    }
    return counts;
}

} // namespace

TEST(ElementGradient, ExactGradientMatchesDifferencesInEveryMode)
{
    std::mt19937 generator(7);
    auto uniform = [&]() { return double(generator()) / 4294967295.0 * 2.0 - 1.0; };
    for (Mode mode : {Mode::Untangle, Mode::UntangleJacobian, Mode::Shape, Mode::Worst}) {
        Counts total;
        // Mild to strong distortion: the strong ones fall under the untangling aims or invert.
        for (double amplitude : {0.1, 0.3, 0.5, 0.8}) {
            for (int trial = 0; trial < 20; ++trial) {
                std::vector<Vec3> points(kUnitCube, kUnitCube + 8);
                const double size = 0.5 + 0.5 * (uniform() + 1.0);
                for (Vec3& x : points) {
                    x *= size;
                    for (int a = 0; a < 3; ++a) x[a] += amplitude * size * uniform();
                }
                const Counts c = compareGradients(points, mode, size);
                total.compared += c.compared;
                total.nonzero += c.nonzero;
            }
        }
        // Most corners are compared, and (every mode) many with a gradient that is not zero.
        EXPECT_GT(total.compared, 400) << "mode " << int(mode);
        EXPECT_GT(total.nonzero, 100) << "mode " << int(mode);
    }
}

TEST(ElementGradient, CubeCornersAreStationaryForShape)
{
    // The unit cube minimizes every condition number: no corner's shape energy has a slope.
    const std::vector<Vec3> points(kUnitCube, kUnitCube + 8);
    const OneHex one;
    const HexModel& model = one.model;
    ScoreParams p;
    p.mode = Mode::Shape;
    auto at = [&](Index u) -> const Vec3& { return points[u]; };
    for (int m = 0; m < 8; ++m) EXPECT_LT(model.gradientPart(0, m, at, p).length(), 1e-12) << "corner " << m;
}

TEST(ElementGradient, EveryMovingPointAddsAtLeastOneToTheShapeEnergy)
{
    // The engine rejects a trial position early once what it has summed, plus at least 1 per
    // Verdict point still to add (a condition number is never under 1, an inverted point weighs
    // kInvertedEnergy), reaches the energy to beat: that floor must hold for any hex, inverted too.
    std::mt19937 generator(11);
    auto uniform = [&]() { return double(generator()) / 4294967295.0 * 2.0 - 1.0; };
    const OneHex one;
    const HexModel& model = one.model;
    ScoreParams p;
    p.mode = Mode::Shape;
    int inverted = 0;
    for (double amplitude : {0.0, 0.05, 0.3, 0.8, 1.5}) {
        for (int trial = 0; trial < 50; ++trial) {
            std::vector<Vec3> points(kUnitCube, kUnitCube + 8);
            for (Vec3& x : points)
                for (int a = 0; a < 3; ++a) x[a] += amplitude * uniform();
            auto at = [&](Index u) -> const Vec3& { return points[u]; };
            for (int m = 0; m < 8; ++m) {
                LocalEval ev;
                bool flat = false;
                model.scorePart(0, m, true, at, p, ev, flat);
                inverted += flat;
                EXPECT_GE(ev.energy, double(HexModel::kMovingPoints) * (1.0 - 1e-12))
                    << "amplitude " << amplitude << " corner " << m;
            }
        }
    }
    EXPECT_GT(inverted, 50); // the strong distortions do invert
}

// Compares Model::energyAndGradient (the patch descent of WorstPatches.h follows it) with
// central differences of @a energyAt, per corner, on 40 random distortions of @a rest by up to
// @a amplitude; returns the corners compared (inverted elements are skipped).
template <typename Model, size_t N, typename EnergyAt>
int compareWholeGradient(const Model& model, const std::array<Vec3, N>& rest, double amplitude, unsigned seed,
                         const ScoreParams& p, const EnergyAt& energyAt)
{
    std::mt19937 generator(seed);
    auto uniform = [&]() { return double(generator()) / 4294967295.0 * 2.0 - 1.0; };
    int compared = 0;
    for (int trial = 0; trial < 40; ++trial) {
        Vec3 x[N];
        for (size_t i = 0; i < N; ++i) {
            x[i] = rest[i];
            for (int a = 0; a < 3; ++a) x[i][a] += amplitude * uniform();
        }
        Vec3 g[N];
        LocalEval ev;
        bool inverted = false;
        model.energyAndGradient(0, x, p, ev, inverted, g);
        if (inverted) continue;
        EXPECT_DOUBLE_EQ(ev.energy, energyAt(x));
        for (size_t m = 0; m < N; ++m) {
            Vec3 central;
            for (int a = 0; a < 3; ++a) {
                Vec3 hi[N], lo[N];
                std::copy(x, x + N, hi);
                std::copy(x, x + N, lo);
                hi[m][a] += 1e-6;
                lo[m][a] -= 1e-6;
                central[a] = (energyAt(hi) - energyAt(lo)) / 2e-6;
            }
            const double scale = std::max(central.length(), 1e-9);
            EXPECT_LT((g[m] - central).length(), 1e-4 * scale) << "trial " << trial << " corner " << m;
            ++compared;
        }
    }
    return compared;
}

ScoreParams worstFirst()
{
    ScoreParams p;
    p.mode = Mode::Worst;
    p.sharpness = 30.0;
    p.conditionScale = 1.4;
    return p;
}

// The whole hex's energy gradient (HexModel::energyAndGradient) equals central differences
// of the energy at all 9 points.
TEST(ElementGradient, WholeHexGradientMatchesDifferences)
{
    const OneHex one;
    const ScoreParams p = worstFirst();
    auto energyAt = [&](const Vec3* x) {
        LocalEval ev;
        bool inverted = false;
        one.model.scorePoints(x, 0xFFu, true, p, ev, inverted);
        return ev.energy;
    };
    std::array<Vec3, 8> cube;
    std::copy(std::begin(kUnitCube), std::end(kUnitCube), cube.begin());
    EXPECT_GT(compareWholeGradient(one.model, cube, 0.25, 11, p, energyAt), 200);
}

// The same for a quad (QuadModel::energyAndGradient): its 4 corners' energies move with the
// centre normal too, which the gradient follows.
TEST(ElementGradient, WholeQuadGradientMatchesDifferences)
{
    const OneQuad one;
    const QuadModel& model = one.model;
    const ScoreParams p = worstFirst();
    auto energyAt = [&](const Vec3* x) {
        LocalEval ev;
        model.scorePointsOf(0, x, p, ev);
        return ev.energy;
    };
    const std::array<Vec3, 4> square{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0)};
    EXPECT_GT(compareWholeGradient(model, square, 0.3, 12, p, energyAt), 100); // out of plane too
}

// A quad turning over its reference normal (inverted at 90 degrees) meets a barrier in the
// worst-first energy, although its corners, measured against its own centre normal, stay
// perfect squares all the way.
TEST(ElementGradient, QuadTurningOverRaisesTheWorstFirstEnergy)
{
    const OneQuad one;
    const QuadModel& model = one.model;
    const ScoreParams p = worstFirst();
    double last = 0;
    for (int degrees = 0; degrees <= 85; degrees += 17) {
        const double t = degrees * M_PI / 180.0;
        // The unit square turned about the x axis.
        const Vec3 x[4] = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, std::cos(t), std::sin(t)),
                           Vec3(0, std::cos(t), std::sin(t))};
        LocalEval ev;
        model.scorePointsOf(0, x, p, ev);
        EXPECT_NEAR(ev.minScaled, 1.0, 1e-12) << degrees;
        EXPECT_EQ(ev.inverted, 0) << degrees;
        EXPECT_GT(ev.energy, last) << degrees;
        last = ev.energy;
    }
}
