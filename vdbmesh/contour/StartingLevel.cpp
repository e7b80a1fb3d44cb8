#include "vdbmesh/contour/StartingLevel.h"

#include "vdbmesh/contour/Domain.h"
#include "vdbmesh/contour/MaterialPoints.h"

#include <openvdb/tree/LeafManager.h>

#include <tbb/parallel_reduce.h>

#include <sstream>

namespace vdbmesh {

namespace {

using namespace contour;
using openvdb::Coord;

struct SignTestFailure {
    size_t count = 0;
    Coord first{std::numeric_limits<int>::max()}; ///< smallest failing midpoint (level-k coords)
};

/// Midpoints of level k+1's edges, faces and cubes near level k's surface whose sign no corner
/// of their coarse element shares.
SignTestFailure signTest(const openvdb::MaskTree& points, const openvdb::MaskTree& surface)
{
    openvdb::tree::LeafManager<const openvdb::MaskTree> leaves(surface);
    auto reduce = [&](const tbb::blocked_range<size_t>& r, SignTestFailure f) {
        openvdb::tree::ValueAccessor<const openvdb::MaskTree> acc(points);
        for (size_t n = r.begin(); n != r.end(); ++n) {
            for (auto it = leaves.leaf(n).cbeginValueOn(); it; ++it) {
                const Coord p = it.getCoord();
                for (int dz = -1; dz <= 1; ++dz)
                    for (int dy = -1; dy <= 1; ++dy)
                        for (int dx = -1; dx <= 1; ++dx) {
                            const Coord q = p.offsetBy(dx, dy, dz);
                            const bool odd[3] = {(q.x() & 1) != 0, (q.y() & 1) != 0, (q.z() & 1) != 0};
                            if (!odd[0] && !odd[1] && !odd[2]) continue; // a coarse grid point
                            const bool sign = acc.isValueOn(q);
                            bool shared = false;
                            for (int c = 0; c < 8 && !shared; ++c) {
                                Coord corner = q;
                                bool valid = true;
                                for (int a = 0; a < 3; ++a) {
                                    const int bit = (c >> a) & 1;
                                    if (odd[a]) corner[a] += bit ? 1 : -1;
                                    else if (bit) valid = false; // even axes have one corner value
                                }
                                if (valid) shared = acc.isValueOn(corner) == sign;
                            }
                            if (!shared) {
                                ++f.count;
                                if (q < f.first) f.first = q;
                            }
                        }
            }
        }
        return f;
    };
    auto join = [](SignTestFailure a, const SignTestFailure& b) {
        a.count += b.count;
        if (b.first < a.first) a.first = b.first;
        return a;
    };
    return tbb::parallel_reduce(tbb::blocked_range<size_t>(0, leaves.leafCount()), SignTestFailure{},
                                reduce, join);
}

} // namespace

LevelChoice selectStartingLevel(const Volume& volume, const ContourOptions& options, bool hexMesh,
                                int maxLevel)
{
    auto pointsAt = [&](int level) {
        ContourOptions o = options;
        o.level = level;
        return materialPoints(makeDomain(volume, o, hexMesh), Voxelize::Boundary);
    };
    auto chosen = [](int level, const std::string& why) { return LevelChoice{level, why}; };
    // Each level's points serve twice: as the coarser of one pair, then the finer of the next.
    openvdb::MaskTree::Ptr points = pointsAt(0);
    for (int k = 0; k < maxLevel; ++k) {
        openvdb::MaskTree::Ptr coarser = pointsAt(k + 1);
        std::ostringstream why;
        // The coarser level must still hold some material point (else its mesh is empty).
        if (coarser->empty()) {
            why << "level=auto: level " << k << " (level " << k + 1 << " has no material point)";
            return chosen(k, why.str());
        }
        const SignTestFailure f = signTest(*points, *surfacePoints(*points));
        if (f.count > 0) {
            ContourOptions o = options;
            o.level = k;
            const Domain domain = makeDomain(volume, o, hexMesh);
            const Vec3 at = domain.indexToWorld(fine(f.first, domain.stride).asVec3d());
            why << "level=auto: level " << k << " (level " << k + 1 << " would change the topology: "
                << f.count << " sign-test failure(s), the first near world (" << at.x() << ", "
                << at.y() << ", " << at.z() << "))";
            return chosen(k, why.str());
        }
        points = std::move(coarser);
    }
    return chosen(maxLevel, "level=auto: level " + std::to_string(maxLevel) +
                                " (the coarsest allowed; all finer levels agree)");
}

} // namespace vdbmesh
