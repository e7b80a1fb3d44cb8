/// @file ElementModels.cpp
/// @brief HexModel::energiesAndGradients (ElementModels.h): the patch descent's hexes, 64 at a
/// time, their corners gathered into the vectorized kernel's rows (HexBatch) and their
/// energies, scores and corner gradients copied out.

#include "vdbmesh/smooth/ElementModels.h"

namespace vdbmesh {
namespace smooth {
namespace internal {

HexBatch& HexModel::threadBatch()
{
    // Per thread, reused: a patch's energy is evaluated hundreds of times.
    thread_local HexBatch batch;
    return batch;
}

void HexModel::energiesAndGradients(const Index* ids, size_t count, const std::vector<Vec3>& points,
                                    const ScoreParams& p, const ElementEnergies& out) const
{
    if (p.mode != Mode::Worst) {
        energiesOneByOne(*this, ids, count, points, p, out);
        return;
    }
    HexBatch& batch = threadBatch();
    batch.setEnergy(p.sharpness, p.conditionScale, p.floor, p.cutoff);
    inBatches(count, [&](size_t i) { return size_t(ids[i]); }, points, batch, [&](size_t first, size_t n) {
        batch.evaluate(n);
        for (size_t i = 0; i < n; ++i) {
            const size_t e = first + i;
            out.energy[e] = batch.energy(i);
            out.inverted[e] = batch.inverted(i);
            out.scaled[e] = batch.scaled(i);
            out.condition[e] = batch.condition(i);
            for (int c = 0; c < 8; ++c) out.gradients[8 * e + c] = batch.gradient(i, c);
        }
    });
}

} // namespace internal
} // namespace smooth
} // namespace vdbmesh
