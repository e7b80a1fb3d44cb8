/// @file WritePly.cpp
/// @brief Stanford PLY (.ply), binary little endian: double x y z per vertex, then the quad
/// faces as `list uchar int vertex_indices` (0-based, counter-clockwise = outward) with an int
/// `surface` tag. Data arrays follow as double properties (`name` or `name_0`, `name_1`, ...).
#include "vdbmesh/outputs/Writers.h"

#include <cctype>
#include <cstdint>

namespace vdbmesh {
namespace outputs {

namespace {

constexpr bool kLittle = false;

std::string propertyName(const std::string& name)
{
    std::string out;
    for (unsigned char c : name) out += std::isalnum(c) ? char(c) : '_';
    return out;
}

void declareArrays(std::ostream& os, const std::vector<DataArray>& arrays)
{
    for (const auto& a : arrays) {
        if (a.components == 1) {
            os << "property double " << propertyName(a.name) << '\n';
            continue;
        }
        for (int k = 0; k < a.components; ++k)
            os << "property double " << propertyName(a.name) << '_' << k << '\n';
    }
}

void putArrays(std::ostream& os, const std::vector<DataArray>& arrays, size_t i)
{
    for (const auto& a : arrays)
        for (int k = 0; k < a.components; ++k)
            putBinary(os, a.values[i * size_t(a.components) + size_t(k)], kLittle);
}

} // namespace

void writePly(AtomicFile& file, const QuadMesh& mesh)
{
    std::ostream& os = file.stream();
    os << "ply\nformat binary_little_endian 1.0\ncomment vdbmesh quadrilateral surface\n";
    for (int t : distinctTags(mesh.tags, mesh.quads.size()))
        os << "comment surface " << t << ' ' << surfaceName(mesh.surfaces, t) << '\n';
    os << "element vertex " << mesh.points.size() << '\n'
       << "property double x\nproperty double y\nproperty double z\n";
    declareArrays(os, mesh.pointData);
    os << "element face " << mesh.quads.size() << '\n'
       << "property list uchar int vertex_indices\nproperty int surface\n";
    declareArrays(os, mesh.cellData);
    os << "end_header\n";
    for (size_t i = 0; i < mesh.points.size(); ++i) {
        for (int k = 0; k < 3; ++k) putBinary(os, double(mesh.points[i][k]), kLittle);
        putArrays(os, mesh.pointData, i);
    }
    file.check();
    for (size_t i = 0; i < mesh.quads.size(); ++i) {
        putBinary(os, std::uint8_t(4), kLittle);
        for (Index v : mesh.quads[i]) putBinary(os, std::int32_t(v), kLittle);
        putBinary(os, std::int32_t(tagOf(mesh.tags, i)), kLittle);
        putArrays(os, mesh.cellData, i);
    }
}

} // namespace outputs
} // namespace vdbmesh
