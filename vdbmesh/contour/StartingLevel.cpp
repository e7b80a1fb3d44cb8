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
    LevelChoice choice;
    std::ostringstream why;
    for (int k = 0; k < maxLevel; ++k) {
        ContourOptions o = options;
        o.level = k;
        const Domain domain = makeDomain(volume, o, hexMesh);
        const openvdb::MaskTree::Ptr points = materialPoints(domain, Voxelize::Boundary);
        const openvdb::MaskTree::Ptr surface = surfacePoints(*points);
        // The coarser level must still hold some material point (else its mesh is empty).
        ContourOptions coarse = o;
        coarse.level = k + 1;
        const Domain coarseDomain = makeDomain(volume, coarse, hexMesh);
        if (materialPoints(coarseDomain, Voxelize::Boundary)->empty()) {
            why << "level=auto: level " << k << " (level " << k + 1 << " has no material point)";
            choice.level = k;
            choice.why = why.str();
            return choice;
        }
        const SignTestFailure f = signTest(*points, *surface);
        if (f.count > 0) {
            const Vec3 at = domain.indexToWorld(fine(f.first, domain.stride).asVec3d());
            why << "level=auto: level " << k << " (level " << k + 1 << " would change the topology: "
                << f.count << " sign-test failure(s), the first near world (" << at.x() << ", "
                << at.y() << ", " << at.z() << "))";
            choice.level = k;
            choice.why = why.str();
            return choice;
        }
    }
    why << "level=auto: level " << maxLevel << " (the coarsest allowed; all finer levels agree)";
    choice.level = maxLevel;
    choice.why = why.str();
    return choice;
}

} // namespace vdbmesh
