/// HalfVoxelStencil::halfSteps against sample(): the six half-voxel samples of the projector's
/// gradient, with their shared trilinear steps, must carry the very bits of six sample() calls,
/// anywhere in a voxel (its faces and corners included) and across leaf borders.
#include "vdbmesh/contour/Domain.h"

#include <openvdb/openvdb.h>

#include <gtest/gtest.h>

#include <cstring>
#include <random>

using vdbmesh::Vec3;
using vdbmesh::contour::HalfVoxelStencil;

namespace {

/// Bitwise equality (sample() and halfSteps() must not differ even in the last place).
bool sameBits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

} // namespace

TEST(HalfVoxelStencil, HalfStepsHaveTheBitsOfSixSamples)
{
    openvdb::initialize();
    // Random values over two leaves along each axis, so stencils straddle leaf borders.
    openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(0.0f);
    std::mt19937 random(7);
    std::uniform_real_distribution<float> value(-3.0f, 3.0f);
    auto acc = grid->getAccessor();
    for (int x = -9; x < 17; ++x)
        for (int y = -9; y < 17; ++y)
            for (int z = -9; z < 17; ++z) acc.setValue(openvdb::Coord(x, y, z), value(random));
    const openvdb::FloatGrid::ConstAccessor reader = grid->getConstAccessor();

    std::uniform_int_distribution<int> cell(-7, 14);
    // Fractions: random ones and the exact edges of the voxel and of its half-voxel shifts.
    const double edges[] = {0.0, 0.5, 0.25, 0.75, 1e-12, 0.5 - 1e-12, 0.5 + 1e-12, 1.0 - 1e-12};
    std::uniform_real_distribution<double> fraction(0.0, 1.0);
    for (int n = 0; n < 20000; ++n) {
        Vec3 index;
        for (int a = 0; a < 3; ++a)
            index[a] = cell(random) + (n % 4 == 0 ? edges[(n / 4 + a) % 8] : fraction(random));
        HalfVoxelStencil stencil;
        stencil.read(reader, index);
        float lo[3], hi[3];
        stencil.halfSteps(index, lo, hi);
        for (int a = 0; a < 3; ++a) {
            Vec3 l = index, h = index;
            l[a] -= 0.5;
            h[a] += 0.5;
            ASSERT_TRUE(sameBits(lo[a], stencil.sample(l))) << "axis " << a << " at " << index;
            ASSERT_TRUE(sameBits(hi[a], stencil.sample(h))) << "axis " << a << " at " << index;
        }
    }
}
