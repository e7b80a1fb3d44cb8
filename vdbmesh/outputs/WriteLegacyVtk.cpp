/// @file WriteLegacyVtk.cpp
/// @brief Legacy VTK (.vtk), DATASET UNSTRUCTURED_GRID, BINARY or (WriteOptions::ascii) ASCII.
///
/// The legacy format's binary data is big endian by definition, with int for cell lists and
/// types; we write points and data arrays as double. ASCII writes the same values as text, one
/// record per line, each double in the shortest form that reads back exactly. Single arrays
/// with 1-4 components go out as SCALARS (with the default lookup table), any others together
/// in one FIELD; a quad mesh's surface tags are the int SCALARS "surface". Names are %XX-encoded where the format forbids a
/// character (whitespace, '%'), the way VTK's own writer does it.
#include "vdbmesh/outputs/Writers.h"

#include "vdbmesh/core/Error.h"

#include <cstdint>
#include <limits>

namespace vdbmesh {
namespace outputs {

namespace {

constexpr bool kBig = true;

/// Puts values as the file's encoding has them: big-endian binary, or text records.
class Encoding {
public:
    Encoding(std::ostream& os, bool ascii) : mOs(os), mAscii(ascii) {}
    void put(double v)
    {
        if (!mAscii) return putBinary(mOs, v, kBig);
        separate();
        putNumber(mOs, v);
    }
    void put(std::int32_t v)
    {
        if (!mAscii) return putBinary(mOs, v, kBig);
        separate();
        mOs << v;
    }
    /// Ends a record: a line in ASCII, nothing in binary.
    void endRecord()
    {
        if (mAscii && mInRecord) mOs << '\n';
        mInRecord = false;
    }
    /// Ends a block of values: the newline both encodings put after one.
    void endBlock()
    {
        if (mAscii) endRecord();
        else mOs << '\n';
    }

private:
    void separate()
    {
        if (mInRecord) mOs << ' ';
        mInRecord = true;
    }
    std::ostream& mOs;
    bool mAscii;
    bool mInRecord = false;
};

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

/// @a values, @a components to a record.
void writeDoubles(Encoding& out, const std::vector<double>& values, int components)
{
    for (size_t i = 0; i < values.size(); ++i) {
        out.put(values[i]);
        if ((i + 1) % size_t(components) == 0) out.endRecord();
    }
    out.endBlock();
}

void writeArrays(AtomicFile& file, Encoding& out, const std::vector<DataArray>& arrays, const char* section,
    size_t count, const std::vector<int>* tags)
{
    std::ostream& os = file.stream();
    if (arrays.empty() && !tags) return;
    os << section << ' ' << count << '\n';
    if (tags) {
        os << "SCALARS surface int 1\nLOOKUP_TABLE default\n";
        for (size_t i = 0; i < count; ++i) {
            out.put(std::int32_t(tagOf(*tags, i)));
            out.endRecord();
        }
        out.endBlock();
    }
    std::vector<const DataArray*> fields;
    for (const auto& a : arrays) {
        if (a.components > 4) {
            fields.push_back(&a);
            continue;
        }
        os << "SCALARS " << encodedName(a.name) << " double " << a.components
           << "\nLOOKUP_TABLE default\n";
        writeDoubles(out, a.values, a.components);
        file.check();
    }
    if (!fields.empty()) {
        os << "FIELD FieldData " << fields.size() << '\n';
        for (const auto* a : fields) {
            os << encodedName(a->name) << ' ' << a->components << ' ' << a->size() << " double\n";
            writeDoubles(out, a->values, a->components);
            file.check();
        }
    }
}

template<size_t N>
void writeGrid(AtomicFile& file, const char* title, const std::vector<Vec3>& points,
    const std::vector<std::array<Index, N>>& cells, std::int32_t cellType,
    const std::vector<DataArray>& pointData, const std::vector<DataArray>& cellData,
    const std::vector<int>* tags, bool ascii)
{
    if (cells.size() * (N + 1) > size_t(std::numeric_limits<std::int32_t>::max()))
        throw InputError(file.path(), "too many cells for legacy VTK's 32-bit cell list "
                                      "(write .vtu instead)");
    std::ostream& os = file.stream();
    Encoding out(os, ascii);
    os << "# vtk DataFile Version 3.0\n"
       << title << (ascii ? "\nASCII" : "\nBINARY") << "\nDATASET UNSTRUCTURED_GRID\n";
    os << "POINTS " << points.size() << " double\n";
    for (const Vec3& p : points) {
        for (int k = 0; k < 3; ++k) out.put(double(p[k]));
        out.endRecord();
    }
    out.endBlock();
    file.check();
    os << "CELLS " << cells.size() << ' ' << cells.size() * (N + 1) << '\n';
    for (const auto& c : cells) {
        out.put(std::int32_t(N));
        for (Index v : c) out.put(std::int32_t(v));
        out.endRecord();
    }
    out.endBlock();
    os << "CELL_TYPES " << cells.size() << '\n';
    for (size_t i = 0; i < cells.size(); ++i) {
        out.put(cellType);
        out.endRecord();
    }
    out.endBlock();
    file.check();
    writeArrays(file, out, cellData, "CELL_DATA", cells.size(), tags);
    writeArrays(file, out, pointData, "POINT_DATA", points.size(), nullptr);
}

} // namespace

void writeLegacyVtk(AtomicFile& file, const HexMesh& mesh, bool ascii)
{
    writeGrid(file, "vdbmesh hexahedral mesh", mesh.points, mesh.hexes, 12, mesh.pointData,
        mesh.cellData, nullptr, ascii);
}

void writeLegacyVtk(AtomicFile& file, const QuadMesh& mesh, bool ascii)
{
    writeGrid(file, "vdbmesh quadrilateral surface", mesh.points, mesh.quads, 9, mesh.pointData,
        mesh.cellData, &mesh.tags, ascii);
}

} // namespace outputs
} // namespace vdbmesh
