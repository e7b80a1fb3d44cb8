/// @file FuzzMeshReaders.cpp
/// @brief Fuzz target for the OBJ, PLY, STL and OFF parsers (parsePolygonSoup in
/// vdbmesh/inputs/Readers.h). The first byte picks the format, the rest is the file.
///
/// Properties checked beyond "no crash": every face index of the soup points at one of its
/// points, all points are finite, every triangle and quad knows its file face (the parser
/// promises these), and a self-intersection found on a soup of bounded size names two
/// faces of the soup, in order, at a finite point.
#include "vdbmesh/core/Error.h"
#include "vdbmesh/inputs/Readers.h"
#include "vdbmesh/inputs/SelfIntersection.h"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <set>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    if (size == 0) return 0;
    static const char* const extensions[] = {".obj", ".ply", ".stl", ".off"};
    const std::string ext = extensions[data[0] % 4];
    const std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
    try {
        const vdbmesh::PolygonSoup soup = vdbmesh::parsePolygonSoup(bytes, ext, "fuzz" + ext);
        const std::size_t n = soup.points.size();
        for (const auto& p : soup.points)
            if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z())) std::abort();
        for (const auto& t : soup.triangles)
            for (int i = 0; i < 3; ++i)
                if (t[i] >= n) std::abort();
        for (const auto& q : soup.quads)
            for (int i = 0; i < 4; ++i)
                if (q[i] >= n) std::abort();
        vdbmesh::countOpenEdges(soup);
        if (soup.triangleFaces.size() != soup.triangles.size() ||
            soup.quadFaces.size() != soup.quads.size())
            std::abort();
        // Bounded, so that each input stays fast (the search is n log n plus crossings).
        if (soup.triangles.size() + soup.quads.size() <= 20000) {
            if (const auto hit = vdbmesh::findSelfIntersection(soup)) {
                std::set<std::size_t> faces(soup.triangleFaces.begin(), soup.triangleFaces.end());
                faces.insert(soup.quadFaces.begin(), soup.quadFaces.end());
                if (!(hit->first < hit->second) || !faces.count(hit->first) ||
                    !faces.count(hit->second) || !std::isfinite(hit->point.x()) ||
                    !std::isfinite(hit->point.y()) || !std::isfinite(hit->point.z()))
                    std::abort();
            }
        }
    } catch (const vdbmesh::InputError&) {
    }
    return 0;
}
