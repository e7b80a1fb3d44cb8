/// @file MemoryBudget.cpp
/// @brief Usable memory from sysconf and cgroups, budget parsing, and the allocation
/// estimates the readers and the command tool check before they build anything large.
#include "vdbmesh/core/MemoryBudget.h"

#include "vdbmesh/core/Error.h"
#include "vdbmesh/core/TreeTiles.h"

#include <openvdb/tree/LeafManager.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>

#include <unistd.h>

namespace vdbmesh {

namespace {

/// The memory limit of this process's cgroup (v2 memory.max, or v1 limit_in_bytes), or 0.
std::uint64_t cgroupLimit()
{
    for (const char* path : {"/sys/fs/cgroup/memory.max",
                             "/sys/fs/cgroup/memory/memory.limit_in_bytes"}) {
        std::ifstream in(path);
        std::string text;
        if (!(in >> text) || text == "max") continue;
        char* end = nullptr;
        const unsigned long long v = std::strtoull(text.c_str(), &end, 10);
        // cgroup v1 reports "no limit" as a huge page-aligned number; treat it as none.
        if (*end == '\0' && v > 0 && v < (1ull << 60)) return v;
    }
    return 0;
}

} // namespace

std::uint64_t usableMemoryBytes()
{
    const long pages = sysconf(_SC_PHYS_PAGES);
    const long pageSize = sysconf(_SC_PAGESIZE);
    std::uint64_t physical = pages > 0 && pageSize > 0 ? std::uint64_t(pages) * std::uint64_t(pageSize) : 0;
    const std::uint64_t limit = cgroupLimit();
    if (limit && (physical == 0 || limit < physical)) physical = limit;
    return physical;
}

std::uint64_t defaultMemoryBudget()
{
    const std::uint64_t usable = usableMemoryBytes();
    // A quarter stays for the system, other processes and what the estimates leave out.
    return usable ? usable / 4 * 3 : (std::uint64_t(4) << 30);
}

std::optional<std::uint64_t> parseMemorySize(const std::string& text)
{
    std::string s;
    for (char c : text) s += char(std::tolower(static_cast<unsigned char>(c)));
    if (s == "auto") return defaultMemoryBudget();
    if (s.empty() || !(std::isdigit(static_cast<unsigned char>(s[0])) || s[0] == '.'))
        return std::nullopt;
    char* end = nullptr;
    const double value = std::strtod(s.c_str(), &end);
    std::string unit(end);
    if (unit.size() > 1 && unit.back() == 'b') unit.pop_back();
    if (unit.size() > 1 && unit.back() == 'i') unit.pop_back();
    double scale;
    if (unit.empty() || unit == "g") scale = double(1ull << 30); // a bare number is GiB
    else if (unit == "k") scale = 1024.0;
    else if (unit == "m") scale = double(1ull << 20);
    else if (unit == "t") scale = double(1ull << 40);
    else return std::nullopt;
    const double bytes = value * scale;
    if (!std::isfinite(bytes) || bytes < 1 || bytes > 9.0e18) return std::nullopt;
    return std::uint64_t(bytes);
}

std::string formatBytes(std::uint64_t bytes)
{
    const char* units[] = {"KiB", "MiB", "GiB", "TiB", "PiB"};
    if (bytes < 1024) return std::to_string(bytes) + " bytes";
    double v = double(bytes);
    int u = -1;
    while (v >= 1024 && u < 4) {
        v /= 1024;
        ++u;
    }
    char buf[32];
    std::snprintf(buf, sizeof buf, v < 10 ? "%.1f %s" : "%.0f %s", v, units[u]);
    return buf;
}

std::uint64_t estimateFloatGridBytes(std::uint64_t voxels)
{
    // A leaf holds 512 floats (2 KiB) plus two 64-byte masks and its header; a partly filled
    // border leaf costs as much as a full one, hence the round-up to whole leaves, and the
    // internal nodes add about 1% on top.
    const std::uint64_t leaves = voxels / 512 + 1;
    return leaves * (2048 + 192) + leaves * 24;
}

std::uint64_t estimateHexMeshBytes(std::uint64_t hexes)
{
    // Per hex: 8 corner indices (32 B), about one point (24 B) with its two point arrays
    // (16 B), the per-cell maps and flags of the contouring, and vector growth slack.
    // Measured on the sphere sample: peak RSS grows by about 150 bytes per hex (65k -> 268k
    // hexes: +29 MB); 256 leaves room for -quality's cell data and -smooth's copies.
    return hexes * 256;
}

std::uint64_t estimateQuadMeshBytes(std::uint64_t quads)
{
    // Per quad: 4 indices, a tag, one point with its arrays, QEF work per boundary cell.
    return quads * 192;
}

std::uint64_t countMaterialVoxels(const openvdb::FloatGrid& grid, double iso, bool insideAbove)
{
    const float f = float(iso);
    const auto material = [f, insideAbove](float v) { return insideAbove ? v > f : v < f; };
    // Tiles stand for whole blocks of voxels.
    std::uint64_t count = sumOverTiles(grid.tree(), [&](float v, std::uint64_t voxels, bool) {
        return material(v) ? voxels : 0;
    });
    openvdb::tree::LeafManager<const openvdb::FloatTree> leaves(grid.tree());
    count += tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, leaves.leafCount()), std::uint64_t(0),
        [&](const tbb::blocked_range<size_t>& r, std::uint64_t c) {
            constexpr openvdb::Index kSize = openvdb::FloatTree::LeafNodeType::SIZE;
            for (size_t n = r.begin(); n != r.end(); ++n) {
                const float* values = leaves.leaf(n).buffer().data();
                // One loop per side, each a plain compare-and-add the compiler vectorizes.
                unsigned inLeaf = 0;
                if (insideAbove)
                    for (openvdb::Index i = 0; i < kSize; ++i) inLeaf += values[i] > f;
                else
                    for (openvdb::Index i = 0; i < kSize; ++i) inLeaf += values[i] < f;
                c += inLeaf;
            }
            return c;
        },
        [](std::uint64_t a, std::uint64_t b) { return a + b; });
    return count;
}

void MemoryBudget::require(std::uint64_t needed, const std::string& file,
                           const std::string& what, const std::string& advice) const
{
    if (needed <= mBytes) return;
    throw InputError(file, what + " needs about " + formatBytes(needed) +
                               ", over the memory budget of " + formatBytes(mBytes) +
                               " (give memory=SIZE to allow more, e.g. memory=" +
                               std::to_string((needed >> 30) + 1) +
                               "G, " + advice + ")");
}

} // namespace vdbmesh
