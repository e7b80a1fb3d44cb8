/// @file WriteLegacyVtk.cpp
/// @brief Legacy VTK (.vtk), DATASET UNSTRUCTURED_GRID, BINARY.
///
/// The legacy format's binary data is big endian by definition, with int for cell lists and
/// types; we write points and data arrays as double. Single arrays with 1-4 components go out
/// as SCALARS (with the default lookup table), any others together in one FIELD; a quad mesh's
/// surface tags are the int SCALARS "surface". Names are %XX-encoded where the format forbids a
/// character (whitespace, '%'), the way VTK's own writer does it.
#include "vdbmesh/outputs/Writers.h"

#include "vdbmesh/core/Error.h"

#include <cstdint>
#include <limits>

namespace vdbmesh {
namespace outputs {

namespace {

constexpr bool kBig = true;

std::string encodedName(const std::string& name)
{
    static const char* hex = "0123456789ABCDEF";
    std::string out;
    for (unsigned char c : name) {
        if (c <= ' ' || c > '~' || c == '%') {
            out += '%';
            out += hex[c >> 4];
            out += hex[c & 15];
        } else {
            out += char(c);
        }
    }
    return out;
}

void writeDoubles(std::ostream& os, const std::vector<double>& values)
{
    for (double v : values) putBinary(os, v, kBig);
    os << '\n';
}

void writeArrays(AtomicFile& file, const std::vector<DataArray>& arrays, const char* section,
    size_t count, const std::vector<int>* tags)
{
    std::ostream& os = file.stream();
    if (arrays.empty() && !tags) return;
    os << section << ' ' << count << '\n';
    if (tags) {
        os << "SCALARS surface int 1\nLOOKUP_TABLE default\n";
        for (size_t i = 0; i < count; ++i) putBinary(os, std::int32_t(tagOf(*tags, i)), kBig);
        os << '\n';
    }
    std::vector<const DataArray*> fields;
    for (const auto& a : arrays) {
        if (a.components > 4) {
            fields.push_back(&a);
            continue;
        }
        os << "SCALARS " << encodedName(a.name) << " double " << a.components
           << "\nLOOKUP_TABLE default\n";
        writeDoubles(os, a.values);
        file.check();
    }
    if (!fields.empty()) {
        os << "FIELD FieldData " << fields.size() << '\n';
        for (const auto* a : fields) {
            os << encodedName(a->name) << ' ' << a->components << ' ' << a->size() << " double\n";
            writeDoubles(os, a->values);
            file.check();
        }
    }
}

template<size_t N>
void writeGrid(AtomicFile& file, const char* title, const std::vector<Vec3>& points,
    const std::vector<std::array<Index, N>>& cells, std::int32_t cellType,
    const std::vector<DataArray>& pointData, const std::vector<DataArray>& cellData,
    const std::vector<int>* tags)
{
    if (cells.size() * (N + 1) > size_t(std::numeric_limits<std::int32_t>::max()))
        throw InputError(file.path(), "too many cells for legacy VTK's 32-bit cell list "
                                      "(write .vtu instead)");
    std::ostream& os = file.stream();
    os << "# vtk DataFile Version 3.0\n" << title << "\nBINARY\nDATASET UNSTRUCTURED_GRID\n";
    os << "POINTS " << points.size() << " double\n";
    for (const Vec3& p : points)
        for (int k = 0; k < 3; ++k) putBinary(os, double(p[k]), kBig);
    os << '\n';
    file.check();
    os << "CELLS " << cells.size() << ' ' << cells.size() * (N + 1) << '\n';
    for (const auto& c : cells) {
        putBinary(os, std::int32_t(N), kBig);
        for (Index v : c) putBinary(os, std::int32_t(v), kBig);
    }
    os << "\nCELL_TYPES " << cells.size() << '\n';
    for (size_t i = 0; i < cells.size(); ++i) putBinary(os, cellType, kBig);
    os << '\n';
    file.check();
    writeArrays(file, cellData, "CELL_DATA", cells.size(), tags);
    writeArrays(file, pointData, "POINT_DATA", points.size(), nullptr);
}

} // namespace

void writeLegacyVtk(AtomicFile& file, const HexMesh& mesh)
{
    writeGrid(file, "vdbmesh hexahedral mesh", mesh.points, mesh.hexes, 12, mesh.pointData,
        mesh.cellData, nullptr);
}

void writeLegacyVtk(AtomicFile& file, const QuadMesh& mesh)
{
    writeGrid(file, "vdbmesh quadrilateral surface", mesh.points, mesh.quads, 9, mesh.pointData,
        mesh.cellData, &mesh.tags);
}

} // namespace outputs
} // namespace vdbmesh
