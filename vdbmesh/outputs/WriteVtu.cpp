/// @file WriteVtu.cpp
/// @brief VTK XML UnstructuredGrid (.vtu) with all arrays in one raw appended binary block.
///
/// Layout: header_type UInt64 (each array is preceded by its byte count as a UInt64), little
/// endian whatever the host, points Float64, connectivity/offsets Int64, types UInt8
/// (12 = VTK_HEXAHEDRON, 9 = VTK_QUAD; our canonical orders are VTK's, so no reordering).
/// Data arrays are Float64 with their NumberOfComponents; a quad mesh's surface tags become the
/// Int32 cell array "surface".
#include "vdbmesh/outputs/Writers.h"

#include <cstdint>
#include <functional>

namespace vdbmesh {
namespace outputs {

namespace {

constexpr bool kLittle = false; // putBinary's bigEndian flag

std::string xmlEscaped(const std::string& s)
{
    std::string out;
    for (char c : s) {
        switch (c) {
        case '&': out += "&amp;"; break;
        case '<': out += "&lt;"; break;
        case '>': out += "&gt;"; break;
        case '"': out += "&quot;"; break;
        default: out += c;
        }
    }
    return out;
}

/// One array of the appended block: its XML attributes and how to write its bytes.
struct Block {
    std::string type, name;
    int components;
    std::uint64_t bytes;
    std::function<void(std::ostream&)> write;
};

template<size_t N>
void writeGrid(AtomicFile& file, const std::vector<Vec3>& points,
    const std::vector<std::array<Index, N>>& cells, std::uint8_t cellType,
    const std::vector<DataArray>& pointData, const std::vector<DataArray>& cellData,
    const std::vector<int>* tags)
{
    const size_t nc = cells.size();
    auto doubles = [](const DataArray& a) {
        return Block{"Float64", a.name, a.components, std::uint64_t(a.values.size()) * 8,
            [&a](std::ostream& os) {
                for (double v : a.values) putBinary(os, v, kLittle);
            }};
    };

    std::vector<Block> pointBlocks, cellBlocks, pointsBlock, cellsBlocks;
    for (const auto& a : pointData) pointBlocks.push_back(doubles(a));
    for (const auto& a : cellData) cellBlocks.push_back(doubles(a));
    if (tags)
        cellBlocks.push_back({"Int32", "surface", 1, std::uint64_t(nc) * 4,
            [tags, nc](std::ostream& os) {
                for (size_t i = 0; i < nc; ++i) putBinary(os, std::int32_t(tagOf(*tags, i)), kLittle);
            }});
    pointsBlock.push_back({"Float64", "Points", 3, std::uint64_t(points.size()) * 24,
        [&points](std::ostream& os) {
            for (const Vec3& p : points)
                for (int k = 0; k < 3; ++k) putBinary(os, double(p[k]), kLittle);
        }});
    cellsBlocks.push_back({"Int64", "connectivity", 1, std::uint64_t(nc) * N * 8,
        [&cells](std::ostream& os) {
            for (const auto& c : cells)
                for (Index v : c) putBinary(os, std::int64_t(v), kLittle);
        }});
    cellsBlocks.push_back({"Int64", "offsets", 1, std::uint64_t(nc) * 8, [nc](std::ostream& os) {
        for (size_t i = 0; i < nc; ++i) putBinary(os, std::int64_t((i + 1) * N), kLittle);
    }});
    cellsBlocks.push_back({"UInt8", "types", 1, std::uint64_t(nc), [nc, cellType](std::ostream& os) {
        for (size_t i = 0; i < nc; ++i) putBinary(os, cellType, kLittle);
    }});

    std::ostream& os = file.stream();
    std::uint64_t offset = 0;
    auto declare = [&](const std::vector<Block>& blocks, const char* indent) {
        for (const auto& b : blocks) {
            os << indent << "<DataArray type=\"" << b.type << "\" Name=\"" << xmlEscaped(b.name)
               << "\" NumberOfComponents=\"" << b.components
               << "\" format=\"appended\" offset=\"" << offset << "\"/>\n";
            offset += 8 + b.bytes;
        }
    };
    os << "<?xml version=\"1.0\"?>\n"
       << "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\""
       << " header_type=\"UInt64\">\n"
       << "  <UnstructuredGrid>\n"
       << "    <Piece NumberOfPoints=\"" << points.size() << "\" NumberOfCells=\"" << nc << "\">\n";
    os << "      <PointData>\n";
    declare(pointBlocks, "        ");
    os << "      </PointData>\n      <CellData>\n";
    declare(cellBlocks, "        ");
    os << "      </CellData>\n      <Points>\n";
    declare(pointsBlock, "        ");
    os << "      </Points>\n      <Cells>\n";
    declare(cellsBlocks, "        ");
    os << "      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n"
       << "  <AppendedData encoding=\"raw\">\n   _";
    for (const auto* blocks : {&pointBlocks, &cellBlocks, &pointsBlock, &cellsBlocks}) {
        for (const auto& b : *blocks) {
            putBinary(os, b.bytes, kLittle);
            b.write(os);
            file.check();
        }
    }
    os << "\n  </AppendedData>\n</VTKFile>\n";
}

} // namespace

void writeVtu(AtomicFile& file, const HexMesh& mesh)
{
    writeGrid(file, mesh.points, mesh.hexes, 12, mesh.pointData, mesh.cellData, nullptr);
}

void writeVtu(AtomicFile& file, const QuadMesh& mesh)
{
    writeGrid(file, mesh.points, mesh.quads, 9, mesh.pointData, mesh.cellData, &mesh.tags);
}

} // namespace outputs
} // namespace vdbmesh
