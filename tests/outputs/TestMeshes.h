/// @file TestMeshes.h
/// @brief Small meshes built by hand for the writer tests, and helpers to run the independent
/// readers (VTK's Python module, gmsh, CalculiX) the tests check the files with.
#pragma once

#include "vdbmesh/core/Mesh.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

namespace vdbmesh {
namespace testing {

/// Index of grid point (i, j, k) of an (n+1)^3 block.
inline Index gridIndex(int n, int i, int j, int k) { return Index(i + (n + 1) * (j + (n + 1) * k)); }

/// An n x n x n block of unit hexes on [0, n]^3 in canonical node order, with its 6 n^2 outward
/// boundary quads, all tagged 0 ("isosurface").
inline HexMesh hexBlock(int n)
{
    HexMesh mesh;
    for (int k = 0; k <= n; ++k)
        for (int j = 0; j <= n; ++j)
            for (int i = 0; i <= n; ++i) mesh.points.emplace_back(i, j, k);
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                const Hex h{gridIndex(n, i, j, k), gridIndex(n, i + 1, j, k),
                    gridIndex(n, i + 1, j + 1, k), gridIndex(n, i, j + 1, k),
                    gridIndex(n, i, j, k + 1), gridIndex(n, i + 1, j, k + 1),
                    gridIndex(n, i + 1, j + 1, k + 1), gridIndex(n, i, j + 1, k + 1)};
                mesh.hexes.push_back(h);
                // kHexFaces order: -z, +z, -y, +x, +y, -x.
                const bool onBoundary[6] = {k == 0, k == n - 1, j == 0, i == n - 1, j == n - 1, i == 0};
                for (int f = 0; f < 6; ++f) {
                    if (!onBoundary[f]) continue;
                    Quad q;
                    for (int c = 0; c < 4; ++c) q[c] = h[kHexFaces[f][c]];
                    mesh.boundary.push_back(q);
                    mesh.boundaryTags.push_back(0);
                }
            }
    return mesh;
}

/// x -> A x + b with det A = 1.185 > 0: a sheared, stretched block, every hex of volume det A.
inline Vec3 affineMap(const Vec3& p)
{
    return Vec3(1.2 * p[0] + 0.3 * p[1] + 0.1 * p[2] + 0.5, 0.9 * p[1] + 0.2 * p[2] - 1.0,
        0.1 * p[0] + 1.1 * p[2] + 2.0);
}
constexpr double kAffineDet = 1.185;

/// Moves every interior grid point of an n-block by a fixed, smallish offset pattern; the
/// boundary (and so the enclosed volume) is unchanged.
inline void perturbInterior(HexMesh& mesh, int n)
{
    for (int k = 1; k < n; ++k)
        for (int j = 1; j < n; ++j)
            for (int i = 1; i < n; ++i) {
                const double s = 0.17 * (1 + ((i + 2 * j + 3 * k) % 3));
                mesh.points[gridIndex(n, i, j, k)] += Vec3(s, -0.7 * s, 0.4 * s);
            }
}

/// The unit cube's surface as 6 outward quads: 4 sides tagged 0 ("side wall"), bottom and top
/// tagged 1 ("lids").
inline QuadMesh cubeSurface()
{
    QuadMesh mesh;
    mesh.points = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
    const Hex h{0, 1, 2, 3, 4, 5, 6, 7};
    const int tags[6] = {1, 1, 0, 0, 0, 0};
    for (int f = 0; f < 6; ++f) {
        Quad q;
        for (int c = 0; c < 4; ++c) q[c] = h[kHexFaces[f][c]];
        mesh.quads.push_back(q);
        mesh.tags.push_back(tags[f]);
    }
    mesh.surfaces = {"side wall", "lids"};
    return mesh;
}

/// A fresh directory under the system temp dir, removed with everything in it at scope exit.
class TempDir {
public:
    TempDir()
    {
        std::string pattern = (std::filesystem::temp_directory_path() / "vdbmesh-out-XXXXXX").string();
        std::vector<char> buf(pattern.begin(), pattern.end());
        buf.push_back('\0');
        if (!mkdtemp(buf.data())) throw std::runtime_error("mkdtemp failed");
        mPath = buf.data();
    }
    ~TempDir()
    {
        std::error_code ec;
        std::filesystem::remove_all(mPath, ec);
    }
    std::string file(const std::string& name) const { return mPath + "/" + name; }
    const std::string& path() const { return mPath; }
    /// Names of all entries in the directory (to check no temporary is left behind).
    std::vector<std::string> entries() const
    {
        std::vector<std::string> names;
        for (const auto& e : std::filesystem::directory_iterator(mPath))
            names.push_back(e.path().filename().string());
        return names;
    }

private:
    std::string mPath;
};

/// Runs a shell command, returns its exit status and puts stdout+stderr into @a output.
inline int runCommand(const std::string& command, std::string& output)
{
    output.clear();
    FILE* pipe = popen((command + " 2>&1").c_str(), "r");
    if (!pipe) return -1;
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof(buf), pipe)) > 0) output.append(buf, n);
    const int status = pclose(pipe);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

inline std::string readText(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

inline void writeText(const std::string& path, const std::string& text)
{
    std::ofstream out(path, std::ios::binary);
    out << text;
}

} // namespace testing
} // namespace vdbmesh
