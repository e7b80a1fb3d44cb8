/// @file WriteMesh.cpp
/// @brief Picks the writer by extension, checks the mesh, and writes through an AtomicFile.
#include "vdbmesh/outputs/WriteMesh.h"

#include "vdbmesh/core/Error.h"
#include "vdbmesh/core/AtomicFile.h"
#include "vdbmesh/outputs/Writers.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>

namespace vdbmesh {

namespace outputs {

std::vector<int> distinctTags(const std::vector<int>& tags, size_t count)
{
    if (count == 0) return {};
    if (tags.empty()) return {0};
    std::set<int> s(tags.begin(), tags.end());
    return {s.begin(), s.end()};
}

} // namespace outputs

namespace {

enum class Format { Vtu, Vtk, Msh, Inp, Medit, Exodus, Obj, Ply };

struct FormatEntry {
    const char* extension;
    Format format;
};

// In the order of preference the documentation gives.
constexpr FormatEntry kFormats[] = {{".vtu", Format::Vtu}, {".vtk", Format::Vtk},
    {".msh", Format::Msh}, {".inp", Format::Inp}, {".mesh", Format::Medit},
#ifdef VDBMESH_HAVE_EXODUS
    {".exo", Format::Exodus},
#endif
    {".obj", Format::Obj}, {".ply", Format::Ply}};

std::string joined(const std::vector<std::string>& items)
{
    std::string s;
    for (const auto& item : items) s += (s.empty() ? "" : " ") + item;
    return s;
}

Format formatOf(const std::string& path, bool hex)
{
    const size_t slash = path.find_last_of('/');
    const std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
    const size_t dot = base.find_last_of('.');
    const std::string supported = joined(writableExtensions(hex));
    if (dot == std::string::npos || dot == 0)
        throw InputError(path, "no file extension to choose the mesh format (use one of " +
                                   supported + ")");
    std::string ext = base.substr(dot);
    std::transform(ext.begin(), ext.end(), ext.begin(),
        [](unsigned char c) { return char(std::tolower(c)); });
    for (const auto& entry : kFormats)
        if (ext == entry.extension) return entry.format;
#ifndef VDBMESH_HAVE_EXODUS
    // Known but optional: say how to get it rather than calling it unknown.
    if (ext == ".exo")
        throw InputError(path, "this build has no Exodus II support"
                               " (install libexodusii-dev and rebuild)");
#endif
    throw InputError(path, "unknown mesh format '" + ext + "' (use one of " + supported + ")");
}

void checkPoints(const std::string& path, const std::vector<Vec3>& points)
{
    for (size_t i = 0; i < points.size(); ++i)
        for (int k = 0; k < 3; ++k)
            if (!std::isfinite(points[i][k]))
                throw InputError(path, "point " + std::to_string(i) +
                                           " has a non-finite coordinate (nothing written)");
}

template<size_t N>
void checkElements(const std::string& path, const std::vector<std::array<Index, N>>& elements,
    size_t pointCount, const char* what)
{
    for (size_t e = 0; e < elements.size(); ++e)
        for (Index v : elements[e])
            if (size_t(v) >= pointCount)
                throw InputError(path, std::string(what) + " " + std::to_string(e) +
                                           " uses point " + std::to_string(v) + " of only " +
                                           std::to_string(pointCount) + " (nothing written)");
}

void checkTags(const std::string& path, const std::vector<int>& tags, size_t quadCount)
{
    if (!tags.empty() && tags.size() != quadCount)
        throw InputError(path, "has " + std::to_string(tags.size()) + " surface tags for " +
                                   std::to_string(quadCount) + " quads (nothing written)");
    for (int t : tags)
        if (t < 0) throw InputError(path, "negative surface tag " + std::to_string(t) +
                                              " (nothing written)");
}

void checkArrays(const std::string& path, const std::vector<DataArray>& arrays, size_t count,
    const char* what)
{
    for (const auto& a : arrays) {
        if (a.components <= 0 || a.values.size() != size_t(a.components) * count)
            throw InputError(path, std::string(what) + " array '" + a.name + "' has " +
                                       std::to_string(a.values.size()) + " values for " +
                                       std::to_string(count) + " entries of " +
                                       std::to_string(a.components) +
                                       " components (nothing written)");
        if (a.name.empty())
            throw InputError(path, std::string(what) + " array without a name (nothing written)");
    }
}

/// Writes @a mesh as @a format (not Exodus: its library writes by name) through a temporary
/// that is renamed when complete; the surface-only formats take @a surface().
template <typename MeshT, typename SurfaceOf>
void writeThroughTemporary(const std::string& path, Format format, const MeshT& mesh, const SurfaceOf& surface,
                           const WriteOptions& options)
{
    AtomicFile file(path);
    switch (format) {
    case Format::Vtu: outputs::writeVtu(file, mesh); break;
    case Format::Vtk: outputs::writeLegacyVtk(file, mesh, options.ascii); break;
    case Format::Msh: outputs::writeGmsh(file, mesh); break;
    case Format::Inp: outputs::writeAbaqus(file, mesh); break;
    case Format::Medit: outputs::writeMedit(file, mesh); break;
    case Format::Exodus: break; // the caller writes it
    case Format::Obj: outputs::writeObj(file, surface()); break;
    case Format::Ply: outputs::writePly(file, surface()); break;
    }
    file.commit();
}

} // namespace

std::vector<std::string> writableExtensions(bool /*hex*/)
{
    // A hex mesh writes its boundary to the surface-only formats, so both lists are the same.
    std::vector<std::string> list;
    for (const auto& entry : kFormats) list.push_back(entry.extension);
    return list;
}

void writeMesh(const std::string& path, const HexMesh& mesh, const WriteOptions& options)
{
    const Format format = formatOf(path, true);
    checkPoints(path, mesh.points);
    checkElements(path, mesh.hexes, mesh.points.size(), "hex");
    checkElements(path, mesh.boundary, mesh.points.size(), "boundary quad");
    checkTags(path, mesh.boundaryTags, mesh.boundary.size());
    checkArrays(path, mesh.cellData, mesh.hexes.size(), "cell");
    checkArrays(path, mesh.pointData, mesh.points.size(), "point");
#ifdef VDBMESH_HAVE_EXODUS
    // The Exodus library writes by file name, through its own temporary.
    if (format == Format::Exodus) return outputs::writeExodus(path, mesh);
#endif

    writeThroughTemporary(path, format, mesh, [&mesh]() { return boundarySurface(mesh); }, options);
}

void writeMesh(const std::string& path, const QuadMesh& mesh, const WriteOptions& options)
{
    const Format format = formatOf(path, false);
    checkPoints(path, mesh.points);
    checkElements(path, mesh.quads, mesh.points.size(), "quad");
    checkTags(path, mesh.tags, mesh.quads.size());
    checkArrays(path, mesh.cellData, mesh.quads.size(), "cell");
    checkArrays(path, mesh.pointData, mesh.points.size(), "point");
#ifdef VDBMESH_HAVE_EXODUS
    // The Exodus library writes by file name, through its own temporary.
    if (format == Format::Exodus) return outputs::writeExodus(path, mesh);
#endif

    writeThroughTemporary(path, format, mesh, [&mesh]() -> const QuadMesh& { return mesh; }, options);
}

} // namespace vdbmesh
