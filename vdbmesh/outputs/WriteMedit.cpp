/// @file WriteMedit.cpp
/// @brief MEDIT / INRIA ASCII mesh (.mesh), MeshVersionFormatted 2 (double precision).
///
/// Vertices carry reference 0, hexahedra reference 1, quadrilaterals the surface tag + 1 (so
/// reference 0 keeps meaning "no surface"). MEDIT numbers a hexahedron like we do (P.-L. George's
/// convention: 1-2-3-4 the bottom face, counter-clockwise seen from above, 5-8 above 1-4, the
/// triple (12, 14, 15) direct), so nodes are written in our order, 1-based.
#include "vdbmesh/outputs/Writers.h"

namespace vdbmesh {
namespace outputs {

namespace {

void writeVertices(std::ostream& os, const std::vector<Vec3>& points)
{
    os << "MeshVersionFormatted 2\nDimension 3\n";
    if (points.empty()) return;
    os << "Vertices\n" << points.size() << '\n';
    for (const Vec3& p : points) {
        for (int k = 0; k < 3; ++k) {
            putNumber(os, p[k]);
            os << ' ';
        }
        os << "0\n";
    }
}

template<size_t N>
void writeElements(std::ostream& os, const char* keyword,
    const std::vector<std::array<Index, N>>& elements, const std::vector<int>* tags)
{
    if (elements.empty()) return;
    os << keyword << '\n' << elements.size() << '\n';
    for (size_t e = 0; e < elements.size(); ++e) {
        for (Index v : elements[e]) {
            putInt(os, size_t(v) + 1);
            os << ' ';
        }
        putInt(os, tags ? tagOf(*tags, e) + 1 : 1);
        os << '\n';
    }
}

} // namespace

void writeMedit(AtomicFile& file, const HexMesh& mesh)
{
    std::ostream& os = file.stream();
    writeVertices(os, mesh.points);
    file.check();
    writeElements(os, "Hexahedra", mesh.hexes, nullptr);
    file.check();
    writeElements(os, "Quadrilaterals", mesh.boundary, &mesh.boundaryTags);
    os << "End\n";
}

void writeMedit(AtomicFile& file, const QuadMesh& mesh)
{
    std::ostream& os = file.stream();
    writeVertices(os, mesh.points);
    file.check();
    writeElements(os, "Quadrilaterals", mesh.quads, &mesh.tags);
    os << "End\n";
}

} // namespace outputs
} // namespace vdbmesh
