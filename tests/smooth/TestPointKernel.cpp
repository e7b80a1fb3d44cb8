// The vectorized point kernel (PointKernel.h) scores a hex's moving Verdict points as the scalar
// model does (ElementModels.h), in both optimization energies: the shape energy with the same
// bits at the corners and the centre within round-off (its axes are summed in another order),
// the worst-first one within round-off (its own exp), and the same energy gradient, for good,
// poor and inverted hexes and every corner.
#include "vdbmesh/smooth/ElementModels.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace vdbmesh;
using namespace vdbmesh::smooth::internal;

namespace {

const Vec3 kUnitCube[8] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};

/// The scalar model's measures of one Verdict point (axes a, b, c).
LocalEval scalarPoint(const std::array<Vec3, 3>& axes, bool corner, const ScoreParams& p)
{
    LocalEval ev;
    bool inverted = false;
    scoreHexPoint(axes[0], axes[1], axes[2], corner ? 1.0 : 1.0 / 64.0, corner, p, ev, inverted);
    return ev;
}

void compareWithScalarModel(Mode mode)
{
    std::mt19937 generator(5);
    auto uniform = [&]() { return double(generator()) / 4294967295.0 * 2.0 - 1.0; };
    const std::vector<Hex> hexes{Hex{0, 1, 2, 3, 4, 5, 6, 7}};
    const std::vector<Quad> none;
    HexModel model{&hexes, &none, {}};
    ScoreParams params;
    params.mode = mode;
    params.sharpness = 30.0;
    params.conditionScale = 1.8;
    const bool worst = mode == Mode::Worst;
    int inverted = 0, compared = 0;
    for (double amplitude : {0.05, 0.3, 0.8}) {
        for (int trial = 0; trial < 30; ++trial) {
            std::vector<Vec3> points(kUnitCube, kUnitCube + 8);
            for (Vec3& x : points)
                for (int a = 0; a < 3; ++a) x[a] += amplitude * uniform();
            for (int m = 0; m < 8; ++m) {
                MovingPoints shape;
                shape.setEnergy(worst, params.sharpness, params.conditionScale);
                shape.resize(HexModel::kMovingPoints);
                HexModel::setMovingPoints(points.data(), m, shape, 0);
                // A trial position away from where the points were taken.
                std::vector<Vec3> moved = points;
                for (int a = 0; a < 3; ++a) moved[m][a] += 0.2 * amplitude * uniform();
                shape.evaluate(moved[m], true);

                // The moving points in the kernel's order: the centre, then corners by index.
                std::vector<std::array<Vec3, 3>> axes{hexCentreAxes(moved)};
                for (int i = 0; i < 8; ++i)
                    if (kMovingCorners[m] >> i & 1u) axes.push_back(hexCornerEdges(moved, i));
                ASSERT_EQ(axes.size(), shape.size());
                for (size_t k = 0; k < axes.size(); ++k) {
                    const bool corner = k > 0;
                    EXPECT_EQ(shape.corner(k), corner);
                    const LocalEval s = scalarPoint(axes[k], corner, params);
                    inverted += shape.det(k) <= 0;
                    if (corner) {
                        // Corner edges are the same differences: the same bits (but for exp).
                        EXPECT_EQ(shape.scaled(k), s.minScaled) << "corner " << m << " point " << k;
                        EXPECT_EQ(shape.condition(k), s.maxCondition) << "corner " << m << " point " << k;
                        if (worst) EXPECT_NEAR(shape.energy(k), s.energy, 1e-13 * s.energy);
                        else EXPECT_EQ(shape.energy(k), s.energy) << "corner " << m << " point " << k;
                    } else {
                        EXPECT_NEAR(shape.scaled(k), s.minScaled, 1e-12);
                        EXPECT_NEAR(shape.energy(k), s.energy, 1e-10 * std::abs(s.energy));
                    }
                }

                // The summed gradient is the scalar model's exact one.
                Vec3 gradient(0.0);
                for (size_t k = 0; k < shape.size(); ++k) gradient += shape.gradient(k);
                auto at = [&](Index u) -> const Vec3& { return moved[u]; };
                const Vec3 exact = model.gradientPart(0, m, at, params);
                const double scale = std::max(exact.length(), 1e-12);
                EXPECT_LT((gradient - exact).length(), 1e-9 * scale)
                    << "corner " << m << ": kernel " << gradient << " vs model " << exact;
                ++compared;
            }
        }
    }
    EXPECT_EQ(compared, 3 * 30 * 8);
    EXPECT_GT(inverted, 20); // the strong distortions invert points, whose gradient is compared too
}

} // namespace

TEST(PointKernel, ShapeEnergyAsTheScalarModel) { compareWithScalarModel(Mode::Shape); }

TEST(PointKernel, WorstFirstEnergyAsTheScalarModel) { compareWithScalarModel(Mode::Worst); }

TEST(PointKernel, ExpWithinAFewUnitsInTheLastPlace)
{
    double worst = 0;
    for (double x = -700.0; x <= 600.0; x += 0.0137) {
        const double exact = std::exp(x);
        worst = std::max(worst, std::abs(vectorExp(x) - exact) / exact);
    }
    EXPECT_LT(worst, 1e-15);
    EXPECT_EQ(vectorExp(0.0), 1.0);
    EXPECT_EQ(vectorExp(1000.0), vectorExp(600.0)); // clamped, as penalty() clamps its exponent
}

// The patch descent's batch (HexModel::energiesAndGradients, HexBatch) scores whole hexes as
// the scalar model does one by one (energiesOneByOne), and so do the passes' element scores
// (HexModel::measureElements): the same worst scaled Jacobian,
// condition number and inverted flag, the energy within round-off of its exp and the gradient
// by every corner, over more hexes than one batch holds, with a floor and a cutoff that cut off
// the good hexes (energy and gradient zero in both).
TEST(PointKernel, HexBatchAsTheScalarModel)
{
    std::mt19937 generator(11);
    auto uniform = [&]() { return double(generator()) / 4294967295.0 * 2.0 - 1.0; };
    std::vector<Hex> hexes;
    std::vector<Vec3> points;
    const double amplitudes[] = {0.0, 0.02, 0.1, 0.3, 0.8};
    for (int h = 0; h < 3 * int(HexBatch::kSize) + 7; ++h) {
        Hex hex;
        const double amplitude = amplitudes[h % 5];
        for (int c = 0; c < 8; ++c) {
            hex[c] = Index(points.size());
            Vec3 x = kUnitCube[c] * 0.5 + Vec3(h, 0, 0);
            for (int a = 0; a < 3; ++a) x[a] += 0.5 * amplitude * uniform();
            points.push_back(x);
        }
        hexes.push_back(hex);
    }
    const std::vector<Quad> none;
    HexModel model{&hexes, &none, {}};
    ScoreParams params;
    params.mode = Mode::Worst;
    params.sharpness = 90.0;
    params.conditionScale = 1.4;
    params.floor = 0.5;
    params.cutoff = 40.0;
    std::vector<Index> ids(hexes.size());
    for (size_t e = 0; e < ids.size(); ++e) ids[e] = Index(ids.size() - 1 - e); // not in mesh order

    struct Scores {
        std::vector<double> energy, scaled, condition;
        std::vector<char> inverted;
        std::vector<Vec3> gradients;
        explicit Scores(size_t n) : energy(n), scaled(n), condition(n), inverted(n), gradients(8 * n) {}
        ElementEnergies out()
        {
            return {energy.data(), inverted.data(), scaled.data(), condition.data(), gradients.data()};
        }
    };
    Scores batch(ids.size()), scalar(ids.size());
    model.energiesAndGradients(ids.data(), ids.size(), points, params, batch.out());
    energiesOneByOne(model, ids.data(), ids.size(), points, params, scalar.out());

    int cut = 0, inverted = 0;
    for (size_t e = 0; e < ids.size(); ++e) {
        EXPECT_EQ(batch.scaled[e], scalar.scaled[e]) << "hex " << ids[e];
        EXPECT_EQ(batch.condition[e], scalar.condition[e]) << "hex " << ids[e];
        EXPECT_EQ(batch.inverted[e], scalar.inverted[e]) << "hex " << ids[e];
        EXPECT_NEAR(batch.energy[e], scalar.energy[e], 1e-13 * scalar.energy[e]) << "hex " << ids[e];
        cut += scalar.energy[e] == 0;
        inverted += scalar.inverted[e];
        double scale = 1e-300;
        for (int c = 0; c < 8; ++c) scale = std::max(scale, scalar.gradients[8 * e + c].length());
        for (int c = 0; c < 8; ++c) {
            const Vec3 difference = batch.gradients[8 * e + c] - scalar.gradients[8 * e + c];
            EXPECT_LE(difference.length(), 1e-12 * scale) << "hex " << ids[e] << " corner " << c;
            if (scalar.energy[e] == 0) EXPECT_EQ(batch.gradients[8 * e + c], Vec3(0.0));
        }
    }
    // The element scores of the passes (measureElements) have the scalar scores' bits too.
    std::vector<double> scaled(ids.size(), 0.0), condition(ids.size(), 0.0);
    std::vector<char> flagged(ids.size(), 0), seen(ids.size(), 0);
    model.measureElements(ids.size(), [&](size_t i) { return size_t(ids[i]); }, points,
                          [&](size_t e, double q, double kappa, bool folded) {
                              scaled[e] = q;
                              condition[e] = kappa;
                              flagged[e] = folded;
                              ++seen[e];
                          });
    for (size_t e = 0; e < hexes.size(); ++e) {
        LocalEval ev;
        model.score(e, [&](Index u) -> const Vec3& { return points[u]; }, ScoreParams{}, ev);
        EXPECT_EQ(seen[e], 1) << "hex " << e;
        EXPECT_EQ(scaled[e], ev.minScaled) << "hex " << e;
        EXPECT_EQ(condition[e], ev.maxCondition) << "hex " << e;
        EXPECT_EQ(flagged[e] != 0, ev.inverted > 0) << "hex " << e;
    }
    EXPECT_GT(cut, 30);      // the undistorted and slightly distorted hexes are cut off
    EXPECT_GT(inverted, 10); // and the strongly distorted ones invert
    EXPECT_LT(cut + inverted, int(ids.size()) - 30);
}
