/// @file ReadTriangleMesh.cpp
/// @brief Closed polygon meshes (.obj .ply .stl .off) turned into narrow-band level sets with
/// openvdb::tools::meshToLevelSet.
///
/// Each format is parsed into one polygon soup; points that coincide exactly are welded
/// (STL stores every triangle's corners separately, other files often split seams), and the
/// mesh must be closed: a sign inside/outside is only defined for a closed surface. Nor may
/// it intersect itself (SelfIntersection.h), unless ReadOptions::acceptSelfIntersection asks
/// for the union of the regions its shells enclose. ReadOptions::closeRadius reads any soup as
/// its morphological closing instead (CloseMesh.h).
#include "vdbmesh/core/Error.h"
#include "vdbmesh/core/MemoryBudget.h"
#include "vdbmesh/inputs/CloseMesh.h"
#include "vdbmesh/inputs/Readers.h"
#include "vdbmesh/inputs/SelfIntersection.h"

#include <openvdb/tools/MeshToVolume.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <optional>
#include <sstream>
#include <unordered_map>

namespace vdbmesh {

namespace {

using openvdb::Vec3I;
using openvdb::Vec3s;
using openvdb::Vec4I;

/// Polygons as index lists (any size >= 3), before triangulation.
struct RawMesh {
    std::vector<Vec3s> points;
    std::vector<std::vector<std::int64_t>> faces;
};

std::string readWhole(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path, "cannot open it for reading (check the path and permissions)");
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::string lower(std::string s)
{
    std::transform(s.begin(), s.end(), s.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return s;
}

[[noreturn]] void parseError(const std::string& path, size_t line, const std::string& what)
{
    throw InputError(path, "line " + std::to_string(line) + ": " + what);
}

// ---------------------------------------------------------------------------------------
// OBJ

/// Vertex index of one "v/vt/vn" corner: 1-based, or negative counting back from the last
/// vertex read so far.
std::int64_t objCorner(const std::string& token, std::int64_t vertexCount, const std::string& path,
                       size_t line)
{
    const std::string head = token.substr(0, token.find('/'));
    char* end = nullptr;
    const long long v = std::strtoll(head.c_str(), &end, 10);
    if (head.empty() || *end != '\0' || v == 0)
        parseError(path, line, "bad face corner '" + token + "' (expected v, v/vt, v//vn or v/vt/vn)");
    return v > 0 ? std::int64_t(v - 1) : vertexCount + std::int64_t(v);
}

RawMesh parseObj(const std::string& data, const std::string& path)
{
    std::istringstream in(data);
    RawMesh mesh;
    std::string text;
    size_t line = 0;
    while (std::getline(in, text)) {
        ++line;
        std::istringstream ls(text);
        std::string key;
        if (!(ls >> key) || key[0] == '#') continue;
        if (key == "v") {
            double x, y, z;
            if (!(ls >> x >> y >> z)) parseError(path, line, "vertex needs three coordinates");
            mesh.points.emplace_back(float(x), float(y), float(z));
        } else if (key == "f") {
            std::vector<std::int64_t> face;
            std::string corner;
            while (ls >> corner)
                face.push_back(objCorner(corner, std::int64_t(mesh.points.size()), path, line));
            if (face.size() < 3) parseError(path, line, "face has fewer than three corners");
            mesh.faces.push_back(std::move(face));
        }
        // vt, vn, g, o, s, usemtl, mtllib, l and the like carry nothing for a level set.
    }
    return mesh;
}

// ---------------------------------------------------------------------------------------
// OFF

RawMesh parseOff(const std::string& data, const std::string& path)
{
    // Comments run from '#' to the end of a line; strip them so counts can be read as tokens.
    std::istringstream raw(data);
    std::string text, cleaned;
    while (std::getline(raw, text)) cleaned += text.substr(0, text.find('#')) + "\n";
    std::istringstream in(cleaned);
    std::string magic;
    in >> magic;
    if (magic != "OFF")
        throw InputError(path, "does not start with OFF (only plain OFF files are read)");
    long long nv, nf, ne;
    if (!(in >> nv >> nf >> ne) || nv < 0 || nf < 0)
        throw InputError(path, "bad OFF counts line (expected: vertices faces edges)");
    RawMesh mesh;
    mesh.points.reserve(size_t(std::min<long long>(nv, 1 << 24)));
    for (long long i = 0; i < nv; ++i) {
        double x, y, z;
        if (!(in >> x >> y >> z))
            throw InputError(path, "vertex " + std::to_string(i) + " is missing or malformed "
                                   "(file truncated?)");
        mesh.points.emplace_back(float(x), float(y), float(z));
    }
    for (long long i = 0; i < nf; ++i) {
        long long n;
        if (!(in >> n) || n < 3 || n > nv)
            throw InputError(path, "face " + std::to_string(i) + " is missing or its corner "
                                   "count is not between 3 and the vertex count (file truncated?)");
        std::vector<std::int64_t> face{};
        face.resize(size_t(n));
        for (auto& v : face)
            if (!(in >> v))
                throw InputError(path, "face " + std::to_string(i) + " is missing indices");
        // Anything after the indices (colour) is ignored up to the end of the line.
        std::string rest;
        std::getline(in, rest);
        mesh.faces.push_back(std::move(face));
    }
    return mesh;
}

// ---------------------------------------------------------------------------------------
// STL

RawMesh parseStl(const std::string& data, const std::string& path)
{
    RawMesh mesh;
    // A binary STL is exactly 84 + 50 * count bytes; that test is safer than the "solid"
    // keyword, which many binary writers also put in their 80-byte header.
    if (data.size() >= 84) {
        std::uint32_t count;
        std::memcpy(&count, data.data() + 80, 4); // little endian by definition
        if (data.size() == 84 + 50 * std::uint64_t(count)) {
            mesh.points.reserve(size_t(count) * 3);
            for (std::uint32_t t = 0; t < count; ++t) {
                const char* rec = data.data() + 84 + 50 * size_t(t);
                std::vector<std::int64_t> face;
                for (int c = 0; c < 3; ++c) {
                    float xyz[3];
                    std::memcpy(xyz, rec + 12 + 12 * c, 12);
                    face.push_back(std::int64_t(mesh.points.size()));
                    mesh.points.emplace_back(xyz[0], xyz[1], xyz[2]);
                }
                mesh.faces.push_back(std::move(face));
            }
            return mesh;
        }
    }
    std::istringstream in(data);
    std::string word;
    if (!(in >> word) || lower(word) != "solid")
        throw InputError(path, "is neither a binary STL (size does not match its triangle count) "
                               "nor an ASCII STL (no 'solid' keyword)");
    std::vector<std::int64_t> face;
    bool ended = false;
    while (in >> word) {
        word = lower(word);
        if (word == "vertex") {
            double x, y, z;
            if (!(in >> x >> y >> z))
                throw InputError(path, "vertex " + std::to_string(mesh.points.size()) +
                                           " needs three coordinates");
            face.push_back(std::int64_t(mesh.points.size()));
            mesh.points.emplace_back(float(x), float(y), float(z));
        } else if (word == "endloop") {
            if (face.size() < 3)
                throw InputError(path, "facet " + std::to_string(mesh.faces.size()) +
                                           " has fewer than three vertices");
            mesh.faces.push_back(std::move(face));
            face.clear();
        } else if (word == "endsolid") {
            ended = true;
            break;
        }
    }
    if (!ended) throw InputError(path, "ASCII STL ends without 'endsolid' (file truncated?)");
    return mesh;
}

// ---------------------------------------------------------------------------------------
// PLY

enum class PlyFormat { Ascii, BinaryLittle, BinaryBig };

struct PlyProperty {
    std::string name;
    std::string type;      ///< value type, or the item type of a list
    std::string countType; ///< empty unless a list
};

struct PlyElement {
    std::string name;
    std::uint64_t count = 0;
    std::vector<PlyProperty> properties;
};

size_t plyTypeSize(const std::string& t)
{
    if (t == "char" || t == "int8" || t == "uchar" || t == "uint8") return 1;
    if (t == "short" || t == "int16" || t == "ushort" || t == "uint16") return 2;
    if (t == "int" || t == "int32" || t == "uint" || t == "uint32" || t == "float" ||
        t == "float32")
        return 4;
    if (t == "double" || t == "float64") return 8;
    return 0;
}

/// Reads PLY values from the body, ASCII tokens or binary in either byte order.
class PlyReader {
public:
    PlyReader(const std::string& data, size_t pos, PlyFormat format, const std::string& path)
        : mData(data), mPos(pos), mFormat(format), mPath(path)
    {
        if (format == PlyFormat::Ascii) mText.str(data.substr(pos));
    }

    double read(const std::string& type)
    {
        if (mFormat == PlyFormat::Ascii) {
            double v;
            if (!(mText >> v)) fail();
            return v;
        }
        const size_t n = plyTypeSize(type);
        if (mPos + n > mData.size()) fail();
        unsigned char b[8];
        std::memcpy(b, mData.data() + mPos, n);
        mPos += n;
        const bool little = mFormat == PlyFormat::BinaryLittle;
        const std::uint16_t one = 1;
        const bool hostLittle = *reinterpret_cast<const unsigned char*>(&one) == 1;
        if (little != hostLittle) std::reverse(b, b + n);
        if (type == "char" || type == "int8") return double(std::int8_t(b[0]));
        if (type == "uchar" || type == "uint8") return double(b[0]);
        if (type == "short" || type == "int16") return cast<std::int16_t>(b);
        if (type == "ushort" || type == "uint16") return cast<std::uint16_t>(b);
        if (type == "int" || type == "int32") return cast<std::int32_t>(b);
        if (type == "uint" || type == "uint32") return cast<std::uint32_t>(b);
        if (type == "float" || type == "float32") return cast<float>(b);
        return cast<double>(b);
    }

private:
    template<typename T>
    static double cast(const unsigned char* b)
    {
        T v;
        std::memcpy(&v, b, sizeof(T));
        return double(v);
    }
    [[noreturn]] void fail() const
    {
        throw InputError(mPath, "PLY body ends early or holds a malformed number "
                                "(file truncated, or header counts wrong)");
    }

    const std::string& mData;
    size_t mPos;
    PlyFormat mFormat;
    std::string mPath;
    std::istringstream mText;
};

RawMesh parsePly(const std::string& data, const std::string& path)
{
    const size_t headerEnd = data.find("end_header");
    if (data.compare(0, 3, "ply") != 0 || headerEnd == std::string::npos)
        throw InputError(path, "is not a PLY file (no 'ply' magic or no 'end_header')");
    size_t bodyStart = data.find('\n', headerEnd);
    if (bodyStart == std::string::npos) bodyStart = data.size();
    else ++bodyStart;

    std::istringstream header(data.substr(0, headerEnd));
    std::string text;
    std::optional<PlyFormat> format;
    std::vector<PlyElement> elements;
    size_t line = 0;
    while (std::getline(header, text)) {
        ++line;
        std::istringstream ls(text);
        std::string key;
        if (!(ls >> key) || key == "comment" || key == "obj_info" || key == "ply") continue;
        if (key == "format") {
            std::string f;
            ls >> f;
            if (f == "ascii") format = PlyFormat::Ascii;
            else if (f == "binary_little_endian") format = PlyFormat::BinaryLittle;
            else if (f == "binary_big_endian") format = PlyFormat::BinaryBig;
            else parseError(path, line, "unknown PLY format '" + f + "'");
        } else if (key == "element") {
            PlyElement e;
            if (!(ls >> e.name >> e.count)) parseError(path, line, "bad element line");
            elements.push_back(e);
        } else if (key == "property") {
            if (elements.empty()) parseError(path, line, "property before any element");
            PlyProperty p;
            std::string first;
            ls >> first;
            if (first == "list") {
                ls >> p.countType >> p.type >> p.name;
                if (!plyTypeSize(p.countType))
                    parseError(path, line, "unknown list count type '" + p.countType + "'");
            } else {
                p.type = first;
                ls >> p.name;
            }
            if (!plyTypeSize(p.type)) parseError(path, line, "unknown property type '" + p.type + "'");
            elements.back().properties.push_back(p);
        } else {
            parseError(path, line, "unknown PLY header keyword '" + key + "'");
        }
    }
    if (!format) throw InputError(path, "PLY header has no format line");

    RawMesh mesh;
    PlyReader reader(data, bodyStart, *format, path);
    for (const PlyElement& e : elements) {
        const bool isVertex = e.name == "vertex";
        const bool isFace = e.name == "face";
        int xyz[3] = {-1, -1, -1};
        int indices = -1;
        for (size_t i = 0; i < e.properties.size(); ++i) {
            const auto& p = e.properties[i];
            if (isVertex && p.countType.empty()) {
                if (p.name == "x") xyz[0] = int(i);
                if (p.name == "y") xyz[1] = int(i);
                if (p.name == "z") xyz[2] = int(i);
            }
            if (isFace && !p.countType.empty() &&
                (p.name == "vertex_indices" || p.name == "vertex_index"))
                indices = int(i);
        }
        if (isVertex && (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0))
            throw InputError(path, "PLY vertex element lacks x, y or z");
        if (isFace && indices < 0)
            throw InputError(path, "PLY face element has no vertex_indices list");
        // An element without properties has no data, whatever its count says.
        if (e.properties.empty()) continue;
        // Counts come from the file: grow as data arrives instead of trusting them up front.
        for (std::uint64_t n = 0; n < e.count; ++n) {
            float position[3] = {0, 0, 0};
            for (size_t i = 0; i < e.properties.size(); ++i) {
                const auto& p = e.properties[i];
                if (p.countType.empty()) {
                    const double v = reader.read(p.type);
                    for (int a = 0; a < 3; ++a)
                        if (int(i) == xyz[a]) position[a] = float(v);
                    continue;
                }
                const double count = reader.read(p.countType);
                // Every listed value takes at least one byte, so a longer list cannot fit.
                if (!(count >= 0) || count != std::floor(count) || count > double(data.size()))
                    throw InputError(path, "PLY list length " + std::to_string(count) +
                                               " is not a count (the file is damaged)");
                std::vector<std::int64_t> face;
                for (std::int64_t k = 0; k < std::int64_t(count); ++k) {
                    const double index = reader.read(p.type);
                    // Out of range indices are reported below; keep the conversion defined.
                    face.push_back(index >= 0 && index < 9.0e18 ? std::int64_t(index) : -1);
                }
                if (int(i) == indices) {
                    if (face.size() < 3)
                        throw InputError(path, "PLY face " + std::to_string(n) +
                                                   " has fewer than three corners");
                    mesh.faces.push_back(std::move(face));
                }
            }
            if (isVertex) mesh.points.emplace_back(position[0], position[1], position[2]);
        }
    }
    return mesh;
}

// ---------------------------------------------------------------------------------------

struct PointHash {
    size_t operator()(const Vec3s& p) const
    {
        std::uint32_t b[3];
        std::memcpy(b, p.asPointer(), 12);
        return size_t(b[0]) * 73856093u ^ size_t(b[1]) * 19349663u ^ size_t(b[2]) * 83492791u;
    }
};

/// Validates indices, welds equal points, drops faces that collapse, splits into triangles,
/// quads and fans.
PolygonSoup toSoup(RawMesh mesh, const std::string& path)
{
    const std::int64_t n = std::int64_t(mesh.points.size());
    if (mesh.faces.empty()) throw InputError(path, "has no faces (a closed surface is needed)");
    for (const auto& p : mesh.points)
        if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z()))
            throw InputError(path, "a vertex has a NaN or infinite coordinate");

    PolygonSoup soup;
    std::vector<openvdb::Index32> remap(static_cast<size_t>(n));
    std::unordered_map<Vec3s, openvdb::Index32, PointHash> seen;
    for (std::int64_t i = 0; i < n; ++i) {
        auto [it, added] = seen.emplace(mesh.points[size_t(i)], openvdb::Index32(soup.points.size()));
        if (added) soup.points.push_back(mesh.points[size_t(i)]);
        remap[size_t(i)] = it->second;
    }

    for (size_t f = 0; f < mesh.faces.size(); ++f) {
        std::vector<openvdb::Index32> face;
        for (std::int64_t v : mesh.faces[f]) {
            if (v < 0 || v >= n)
                throw InputError(path, "face " + std::to_string(f) + " uses vertex " +
                                           std::to_string(v) + " but there are only " +
                                           std::to_string(n) + " vertices (0-based)");
            const auto w = remap[size_t(v)];
            // Consecutive repeats (after welding) are degenerate corners, not edges.
            if (face.empty() || face.back() != w) face.push_back(w);
        }
        while (face.size() > 1 && face.front() == face.back()) face.pop_back();
        if (face.size() < 3) continue;
        if (face.size() == 4) {
            soup.quads.emplace_back(face[0], face[1], face[2], face[3]);
            soup.quadFaces.push_back(f);
            continue;
        }
        for (size_t k = 1; k + 1 < face.size(); ++k) {
            soup.triangles.emplace_back(face[0], face[k], face[k + 1]);
            soup.triangleFaces.push_back(f);
        }
    }
    return soup;
}

} // namespace

PolygonSoup parsePolygonSoup(const std::string& bytes, const std::string& extension,
                             const std::string& source)
{
    RawMesh mesh;
    if (extension == ".obj") mesh = parseObj(bytes, source);
    else if (extension == ".off") mesh = parseOff(bytes, source);
    else if (extension == ".stl") mesh = parseStl(bytes, source);
    else if (extension == ".ply") mesh = parsePly(bytes, source);
    else throw InputError(source, "not a mesh file (use .obj .ply .stl or .off)");
    return toSoup(std::move(mesh), source);
}

PolygonSoup readPolygonSoup(const std::string& path)
{
    const std::string ext = volumeExtension(path);
    if (ext != ".obj" && ext != ".off" && ext != ".stl" && ext != ".ply")
        throw InputError(path, "not a mesh file (use .obj .ply .stl or .off)");
    return parsePolygonSoup(readWhole(path), ext, path);
}

std::size_t countOpenEdges(const PolygonSoup& soup)
{
    std::vector<std::uint64_t> edges;
    edges.reserve(3 * soup.triangles.size() + 4 * soup.quads.size());
    auto add = [&](openvdb::Index32 a, openvdb::Index32 b) {
        if (a > b) std::swap(a, b);
        edges.push_back(std::uint64_t(a) << 32 | b);
    };
    for (const auto& t : soup.triangles)
        for (int i = 0; i < 3; ++i) add(t[i], t[(i + 1) % 3]);
    for (const auto& q : soup.quads)
        for (int i = 0; i < 4; ++i) add(q[i], q[(i + 1) % 4]);
    // Sorting keeps memory at one word per edge (a hash map would need several).
    std::sort(edges.begin(), edges.end());
    std::size_t open = 0;
    for (size_t i = 0; i < edges.size();) {
        size_t j = i;
        while (j < edges.size() && edges[j] == edges[i]) ++j;
        if (j - i != 2) ++open;
        i = j;
    }
    return open;
}

Volume readTriangleMesh(const std::string& path, const ReadOptions& options)
{
    PolygonSoup soup = readPolygonSoup(path);
    if (soup.triangles.empty() && soup.quads.empty())
        throw InputError(path, "all faces are degenerate (a closed surface is needed)");
    const bool closing = options.closeRadius > 0;
    const std::size_t open = countOpenEdges(soup);
    if (open && !closing) {
        // Debian's admesh repairs STL files only.
        const std::string repair =
            volumeExtension(path) == ".stl"
                ? ", e.g. with Debian's admesh: admesh --nearby --fill-holes --write-binary-stl=closed.stl " +
                      path + ", then read closed.stl (with selfintersect=union if its faces cross); or close its "
                             "holes with MeshLab or PyMeshFix"
                : " or close its holes, e.g. with MeshLab or PyMeshFix";
        throw InputError(path, "not closed: " + std::to_string(open) +
                                   " boundary or non-manifold edges (edges not shared by exactly two faces) "
                                   "(read it with close=R to bridge holes narrower than 2R voxels, or repair it" +
                                   repair + ")");
    }
    if (!options.acceptSelfIntersection && !closing)
        if (const auto crossing = findSelfIntersection(soup)) {
            std::ostringstream where;
            where << std::setprecision(6) << crossing->point.x() << ", " << crossing->point.y()
                  << ", " << crossing->point.z();
            throw InputError(path, "self-intersecting: faces " + std::to_string(crossing->first) +
                                       " and " + std::to_string(crossing->second) +
                                       " (0-based, in file order) cross near (" + where.str() +
                                       ") (repair it, e.g. with MeshLab's 'Select Self "
                                       "Intersecting Faces' or PyMeshFix, or read it with "
                                       "selfintersect=union to mesh the union of the regions "
                                       "it encloses)");
        }

    openvdb::BBoxd box;
    for (const auto& p : soup.points) box.expand(openvdb::Vec3d(p));
    const double longest = box.extents()[box.maxExtent()];
    if (!(longest > 0)) throw InputError(path, "all vertices coincide (nothing to mesh)");

    double voxel;
    if (options.voxel) {
        voxel = *options.voxel;
        if (!(std::isfinite(voxel) && voxel > 0))
            throw InputError(path, "voxel= must be a positive size");
    } else {
        const int dim = options.dim.value_or(128);
        if (dim < 4 || dim > 8192) throw InputError(path, "dim= must be between 4 and 8192");
        voxel = longest / dim;
    }
    if (longest / voxel > 16384)
        throw InputError(path, "voxel= " + std::to_string(voxel) + " gives over 16384 voxels "
                               "along the longest axis (use a larger voxel or dim=)");
    if (!(options.halfWidth >= 1 && std::isfinite(options.halfWidth)))
        throw InputError(path, "halfWidth must be at least 1 voxel");
    if (!(options.closeRadius >= 0 && options.closeRadius <= 64))
        throw InputError(path, "close= must be between 0 and 64 voxels");

    // meshToLevelSet fills a band of about 2 * halfWidth voxels around the surface, and
    // keeps an index grid (which triangle is nearest) of the same topology while it works:
    // three grids of band size bound its peak.
    double area = 0;
    auto triangleArea = [&](unsigned a, unsigned b, unsigned c) {
        const openvdb::Vec3d p(soup.points[a]), q(soup.points[b]), r(soup.points[c]);
        return 0.5 * (q - p).cross(r - p).length();
    };
    for (const auto& t : soup.triangles) area += triangleArea(t[0], t[1], t[2]);
    for (const auto& q : soup.quads)
        area += triangleArea(q[0], q[1], q[2]) + triangleArea(q[0], q[2], q[3]);
    // Closing keeps distances up to the radius and a band beyond, on both sides.
    const double band = area / (voxel * voxel) * (2 * (options.halfWidth + options.closeRadius) + 1) + 512;
    MemoryBudget(options.memoryBudget ? options.memoryBudget : defaultMemoryBudget())
        .require(3 * estimateFloatGridBytes(std::uint64_t(std::min(band, 1e18))), path,
                 "its level set at voxel=" + std::to_string(voxel),
                 "or a larger voxel= or smaller dim=");

    auto transform = openvdb::math::Transform::createLinearTransform(voxel);
    openvdb::FloatGrid::Ptr grid;
    if (closing) {
        double outside = 1.0;
        grid = closedLevelSet(soup, *transform, options.closeRadius, options.halfWidth, &outside);
        if (!grid)
            throw InputError(path, "close=" + messageNumber(options.closeRadius) + " does not close it (" +
                                       messageNumber(std::round(1000.0 * outside) / 10.0) +
                                       "% of its surface lies outside the result: a hole wider than "
                                       "twice that many voxels; try a larger close=, or repair it)");
    } else {
        grid = openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*transform, soup.points, soup.triangles,
                                                                 soup.quads, float(options.halfWidth));
    }
    if (!grid || grid->activeVoxelCount() == 0)
        throw InputError(path, "the mesh gives an empty level set (is it too thin for voxel=?)");
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    grid->setName(std::filesystem::path(path).stem().string());

    Volume volume;
    volume.grid = grid;
    volume.iso = options.iso.value_or(0.0);
    volume.inside = options.inside.value_or(Inside::Below);
    volume.source = path;
    volume.name = grid->getName();
    if (closing)
        volume.notes.push_back(std::filesystem::path(path).filename().string() + ": closed by " +
                               messageNumber(options.closeRadius) + " voxels (" + std::to_string(open) +
                               " open or non-manifold edges; concave edges rounded by as much)");
    return volume;
}

} // namespace vdbmesh
