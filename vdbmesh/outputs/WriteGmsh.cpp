/// @file WriteGmsh.cpp
/// @brief Gmsh MSH 4.1 ASCII (.msh) with physical groups.
///
/// A hex mesh is one volume entity (tag 1, physical group 1 "volume") holding the hexes
/// (element type 5) and, per boundary surface tag t, one surface entity t+1 in the physical
/// group t+1 named after the surface, holding its boundary quads (type 3). A quad mesh has only
/// the surface entities. All nodes are listed once, in the volume entity (or the first surface
/// entity), which Gmsh accepts for a discrete mesh. Gmsh's hex and quad node orders are ours.
#include "vdbmesh/outputs/Writers.h"

#include <algorithm>
#include <limits>
#include <map>

namespace vdbmesh {
namespace outputs {

namespace {

struct Box {
    Vec3 lo{std::numeric_limits<double>::max()}, hi{-std::numeric_limits<double>::max()};
    void add(const Vec3& p)
    {
        for (int k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], p[k]);
            hi[k] = std::max(hi[k], p[k]);
        }
    }
    void write(std::ostream& os) const
    {
        const bool empty = lo[0] > hi[0];
        for (const Vec3* v : {&lo, &hi})
            for (int k = 0; k < 3; ++k) {
                os << ' ';
                putNumber(os, empty ? 0.0 : (*v)[k]);
            }
    }
};

std::string quotedName(std::string name)
{
    std::replace(name.begin(), name.end(), '"', '\'');
    return "\"" + name + "\"";
}

/// The boundary or surface quads, grouped by tag (ascending), keeping their order.
std::map<int, std::vector<size_t>> quadsByTag(const std::vector<int>& tags, size_t count)
{
    std::map<int, std::vector<size_t>> groups;
    for (size_t i = 0; i < count; ++i) groups[tagOf(tags, i)].push_back(i);
    return groups;
}

void writeNodes(std::ostream& os, const std::vector<Vec3>& points, int entityDim, int entityTag)
{
    const size_t n = points.size();
    os << "$Nodes\n" << (n ? 1 : 0) << ' ' << n << ' ' << (n ? 1 : 0) << ' ' << n << '\n';
    if (n) {
        os << entityDim << ' ' << entityTag << " 0 " << n << '\n';
        for (size_t i = 0; i < n; ++i) {
            putInt(os, i + 1);
            os << '\n';
        }
        for (const Vec3& p : points) {
            putNumber(os, p[0]);
            os << ' ';
            putNumber(os, p[1]);
            os << ' ';
            putNumber(os, p[2]);
            os << '\n';
        }
    }
    os << "$EndNodes\n";
}

template<size_t N>
void writeElement(std::ostream& os, size_t tag, const std::array<Index, N>& nodes)
{
    putInt(os, tag);
    for (Index v : nodes) {
        os << ' ';
        putInt(os, size_t(v) + 1);
    }
    os << '\n';
}

void writeFile(AtomicFile& file, const std::vector<Vec3>& points, const std::vector<Hex>* hexes,
    const std::vector<Quad>& quads, const std::vector<int>& tags, const SurfaceNames& names)
{
    std::ostream& os = file.stream();
    const auto groups = quadsByTag(tags, quads.size());
    os << "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n";

    os << "$PhysicalNames\n" << groups.size() + (hexes ? 1 : 0) << '\n';
    if (hexes) os << "3 1 \"volume\"\n";
    for (const auto& g : groups) os << "2 " << g.first + 1 << ' ' << quotedName(surfaceName(names, g.first)) << '\n';
    os << "$EndPhysicalNames\n";

    os << "$Entities\n0 0 " << groups.size() << ' ' << (hexes ? 1 : 0) << '\n';
    for (const auto& g : groups) {
        Box box;
        for (size_t q : g.second)
            for (Index v : quads[q]) box.add(points[v]);
        os << g.first + 1;
        box.write(os);
        os << " 1 " << g.first + 1 << " 0\n";
    }
    if (hexes) {
        Box box;
        for (const Vec3& p : points) box.add(p);
        os << 1;
        box.write(os);
        os << " 1 1 " << groups.size();
        for (const auto& g : groups) os << ' ' << g.first + 1;
        os << '\n';
    }
    os << "$EndEntities\n";

    if (hexes) writeNodes(os, points, 3, 1);
    else writeNodes(os, points, 2, groups.empty() ? 1 : groups.begin()->first + 1);
    file.check();

    const size_t hexCount = hexes ? hexes->size() : 0;
    const size_t total = hexCount + quads.size();
    const size_t blocks = groups.size() + (hexCount ? 1 : 0);
    os << "$Elements\n" << blocks << ' ' << total << ' ' << (total ? 1 : 0) << ' ' << total << '\n';
    size_t tag = 1;
    if (hexCount) {
        os << "3 1 5 " << hexCount << '\n';
        for (const Hex& h : *hexes) writeElement(os, tag++, h);
        file.check();
    }
    for (const auto& g : groups) {
        os << "2 " << g.first + 1 << " 3 " << g.second.size() << '\n';
        for (size_t q : g.second) writeElement(os, tag++, quads[q]);
    }
    os << "$EndElements\n";
}

} // namespace

void writeGmsh(AtomicFile& file, const HexMesh& mesh)
{
    writeFile(file, mesh.points, &mesh.hexes, mesh.boundary, mesh.boundaryTags, mesh.surfaces);
}

void writeGmsh(AtomicFile& file, const QuadMesh& mesh)
{
    writeFile(file, mesh.points, nullptr, mesh.quads, mesh.tags, mesh.surfaces);
}

} // namespace outputs
} // namespace vdbmesh
