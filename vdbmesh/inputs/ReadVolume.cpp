/// @file ReadVolume.cpp
/// @brief Dispatch by extension to the per-format readers, and the dense-to-sparse builder
/// they share.
#include "vdbmesh/inputs/ReadVolume.h"

#include "vdbmesh/core/Error.h"
#include "vdbmesh/core/TreeTiles.h"
#include "vdbmesh/inputs/Readers.h"

#include <openvdb/math/Maps.h>
#include <openvdb/math/Transform.h>
#include <openvdb/tools/Count.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <iterator>
#include <limits>
#include <sstream>

namespace vdbmesh {

namespace fs = std::filesystem;

std::string volumeExtension(const std::string& path)
{
    std::string name = fs::path(path).filename().string();
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    auto dot = name.rfind('.');
    if (dot == std::string::npos || dot == 0) return {};
    std::string ext = name.substr(dot);
    if (ext == ".gz") {
        // Keep the inner extension so ".nii.gz" is told apart from any other gzip file.
        auto inner = name.rfind('.', dot - 1);
        if (inner != std::string::npos && inner != 0) return name.substr(inner);
    }
    return ext;
}

namespace {

bool isMeshExtension(const std::string& ext)
{
    return ext == ".obj" || ext == ".ply" || ext == ".stl" || ext == ".off";
}

bool isItkExtension(const std::string& ext)
{
    return ext == ".nii" || ext == ".nii.gz" || ext == ".nrrd" || ext == ".nhdr" ||
           ext == ".mha" || ext == ".mhd";
}

bool isStdinVdb(const std::string& path) { return path == "stdin.vdb"; }

void applyOverrides(Volume& volume, const ReadOptions& options)
{
    if (options.iso) volume.iso = *options.iso;
    if (options.inside) volume.inside = *options.inside;
}

} // namespace

bool isVolumeFile(const std::string& path)
{
    if (isStdinVdb(path)) return true;
    std::error_code ec;
    if (fs::is_directory(path, ec)) return haveItk();
    const std::string ext = volumeExtension(path);
    if (ext == ".vdb" || ext == ".raw" || isMeshExtension(ext)) return true;
    return isItkExtension(ext) && haveItk();
}

Volume readVolume(const std::string& path, const ReadOptions& options)
{
    Volume volume;
    if (isStdinVdb(path)) {
        // io::Stream needs to seek nowhere, but std::cin may be a pipe whose reads are
        // short; reading it whole first makes the parse independent of how stdin arrives.
        std::string bytes((std::istreambuf_iterator<char>(std::cin)),
                          std::istreambuf_iterator<char>());
        if (bytes.empty())
            throw InputError(path, "standard input is empty (pipe a .vdb file into it)");
        std::istringstream in(bytes);
        volume = readVdbStream(in, path, options);
    } else {
        std::error_code ec;
        if (!fs::exists(path, ec))
            throw InputError(path, "no such file or directory (check the path)");
        const std::string ext = volumeExtension(path);
        if (options.dims || ext == ".raw") {
            volume = readRaw(path, options);
        } else if (fs::is_directory(path, ec) || isItkExtension(ext)) {
            volume = readItk(path, options);
        } else if (ext == ".vdb") {
            volume = readVdbFile(path, options);
        } else if (isMeshExtension(ext)) {
            volume = readTriangleMesh(path, options);
        } else {
            throw InputError(path, "unknown volume format '" + ext +
                                       "' (use .vdb .nii .nii.gz .nrrd .nhdr .mha .mhd .raw "
                                       ".obj .ply .stl .off, a DICOM directory, or give dims= "
                                       "for raw samples)");
        }
    }
    applyOverrides(volume, options);
    if (options.iso) checkIsoInRange(volume, *options.iso);
    return volume;
}

namespace {

/// True when @a tree holds an active value below @a iso and one above it, so that the range
/// of its active values, which tools::minMax would work out over the whole tree, has @a iso
/// strictly inside. Leaves first, in parallel, each task stopping once both are seen (a level
/// set's first leaf holds both signs), then the tiles if still needed.
bool activeValuesStraddle(const openvdb::FloatTree& tree, double iso)
{
    constexpr unsigned kBelow = 1, kAbove = 2;
    std::atomic<unsigned> seen{0};
    const auto side = [iso](float v) { return double(v) < iso ? kBelow : double(v) > iso ? kAbove : 0u; };
    openvdb::tree::LeafManager<const openvdb::FloatTree> leaves(tree);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.leafCount()), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t n = r.begin(); n != r.end() && seen.load(std::memory_order_relaxed) != (kBelow | kAbove); ++n) {
            unsigned found = 0;
            for (auto it = leaves.leaf(n).cbeginValueOn(); it && found != (kBelow | kAbove); ++it) found |= side(*it);
            if (found) seen.fetch_or(found, std::memory_order_relaxed);
        }
    });
    if (seen.load() == (kBelow | kAbove)) return true;
    for (const unsigned s : {kBelow, kAbove}) {
        if (seen.load() & s) continue;
        const auto count = sumOverTiles(tree, [&](float v, std::uint64_t, bool active) {
            return std::uint64_t(active && side(v) == s);
        });
        if (count == 0) return false;
    }
    return true;
}

} // namespace

void checkIsoInRange(const Volume& volume, double iso, const std::string& option)
{
    if (!std::isfinite(iso))
        throw InputError(volume.source, option + std::to_string(iso) + " is not a finite number");
    if (!volume.grid || activeValuesStraddle(volume.grid->tree(), iso)) return;
    if (volume.grid->activeVoxelCount() == 0) return; // nothing to check against
    // The message names the range: the whole tree's extremes, worked out only on this path.
    const auto range = openvdb::tools::minMax(volume.grid->tree());
    const double lo = range.min(), hi = range.max();
    // The surface lies where values cross iso; at or beyond the extremes there is none.
    if (iso > lo && iso < hi) return;
    std::ostringstream msg;
    msg << option << iso << " is outside the range of the data, [" << lo << ", " << hi
        << "]: no surface there (choose an isovalue between them)";
    throw InputError(volume.source, msg.str());
}

#ifndef VDBMESH_HAVE_ITK
bool haveItk() { return false; }

Volume readItk(const std::string& path, const ReadOptions&)
{
    throw InputError(path, "this build has no ITK, so it cannot read NIfTI, NRRD, MetaImage "
                           "or DICOM (rebuild with ITK, or convert the scan to .vdb or .raw)");
}
#endif

namespace internal {

float exteriorBackground(float minValue, float maxValue, Inside inside)
{
    return inside == Inside::Above ? minValue : maxValue;
}

Volume scanVolume(DenseToGrid& builder, const ReadOptions& options, openvdb::math::Transform::Ptr transform,
                  const std::string& name, const std::string& path)
{
    const Inside inside = options.inside.value_or(Inside::Above);
    auto grid = builder.finish(exteriorBackground(builder.minValue(), builder.maxValue(), inside));
    grid->setTransform(transform);
    grid->setGridClass(openvdb::GRID_UNKNOWN);
    grid->setName(name);
    Volume volume;
    volume.grid = grid;
    volume.iso = options.iso;
    volume.inside = inside;
    volume.source = path;
    volume.name = name;
    return volume;
}

openvdb::math::Transform::Ptr axisAlignedTransform(const Vec3& spacing, const Vec3& origin)
{
    openvdb::math::MapBase::Ptr map;
    if (spacing.x() == spacing.y() && spacing.y() == spacing.z())
        map.reset(new openvdb::math::UniformScaleTranslateMap(spacing.x(), origin));
    else
        map.reset(new openvdb::math::ScaleTranslateMap(spacing, origin));
    return std::make_shared<openvdb::math::Transform>(map);
}

DenseToGrid::DenseToGrid(const std::array<int, 3>& dims)
    : mDims(dims)
    , mMin(std::numeric_limits<float>::max())
    , mMax(std::numeric_limits<float>::lowest())
{
}

DenseToGrid::~DenseToGrid()
{
    for (auto* leaf : mLeaves) delete leaf;
}

namespace {

using LeafT = openvdb::FloatTree::LeafNodeType;
constexpr int kLeafDim = int(LeafT::DIM);

/// Builds the leaves of one z-slab, one (x, y) leaf column per task; a leaf whose samples
/// are all equal becomes a tile instead.
struct SlabToLeaves {
    std::array<int, 3> dims;
    int z0, nz;
    const float* values;
    int columnsX;
    std::vector<LeafT*>* leaves;               ///< one slot per column, null for a tile
    std::vector<std::pair<bool, float>>* tile; ///< per column: constant?, value

    void operator()(const tbb::blocked_range<size_t>& range) const
    {
        const std::int64_t nx = dims[0], ny = dims[1];
        for (size_t c = range.begin(); c != range.end(); ++c) {
            const int x0 = int(c % size_t(columnsX)) * kLeafDim;
            const int y0 = int(c / size_t(columnsX)) * kLeafDim;
            const int x1 = std::min(x0 + kLeafDim, dims[0]);
            const int y1 = std::min(y0 + kLeafDim, dims[1]);
            const bool full = x1 - x0 == kLeafDim && y1 - y0 == kLeafDim && nz == kLeafDim;
            const float first = values[x0 + nx * y0];
            bool constant = full;
            for (int z = 0; z < nz && constant; ++z)
                for (int y = y0; y < y1 && constant; ++y)
                    for (int x = x0; x < x1; ++x)
                        if (values[x + nx * (y + ny * z)] != first) { constant = false; break; }
            if (constant) {
                (*tile)[c] = {true, first};
                continue;
            }
            auto* leaf = new LeafT(openvdb::Coord(x0, y0, z0), 0.0f, false);
            for (int z = 0; z < nz; ++z)
                for (int y = y0; y < y1; ++y)
                    for (int x = x0; x < x1; ++x)
                        leaf->setValueOn(openvdb::Coord(x, y, z0 + z),
                                         values[x + nx * (y + ny * z)]);
            (*leaves)[c] = leaf;
        }
    }
};

} // namespace

std::int64_t DenseToGrid::addSlab(int z0, int nz, const float* values)
{
    const std::int64_t count = std::int64_t(mDims[0]) * mDims[1] * nz;
    const std::int64_t base = std::int64_t(mDims[0]) * mDims[1] * z0;
    float lo = mMin, hi = mMax;
    std::int64_t first = -1;
    for (std::int64_t i = 0; i < count; ++i) {
        const float v = values[i];
        if (!std::isfinite(v)) {
            // Go on counting, so the message can say how many there are.
            if (first < 0) first = base + i;
            ++mNonFinite;
            continue;
        }
        lo = std::min(lo, v);
        hi = std::max(hi, v);
    }
    mMin = lo;
    mMax = hi;
    if (first >= 0 && mFirstNonFinite < 0) mFirstNonFinite = first;
    if (mNonFinite > 0) return first; // the grid will not be built: keep nothing more

    const int columnsX = (mDims[0] + kLeafDim - 1) / kLeafDim;
    const int columnsY = (mDims[1] + kLeafDim - 1) / kLeafDim;
    const size_t columns = size_t(columnsX) * size_t(columnsY);
    std::vector<LeafT*> leaves(columns, nullptr);
    std::vector<std::pair<bool, float>> tiles(columns, {false, 0.0f});
    tbb::parallel_for(tbb::blocked_range<size_t>(0, columns),
                      SlabToLeaves{mDims, z0, nz, values, columnsX, &leaves, &tiles});
    for (size_t c = 0; c < columns; ++c) {
        if (leaves[c]) {
            mLeaves.push_back(leaves[c]);
        } else if (tiles[c].first) {
            const int x0 = int(c % size_t(columnsX)) * kLeafDim;
            const int y0 = int(c / size_t(columnsX)) * kLeafDim;
            mTiles.emplace_back(openvdb::Coord(x0, y0, z0), tiles[c].second);
        }
    }
    return -1;
}

void DenseToGrid::requireFinite(const std::string& source, const std::string& advice) const
{
    if (mNonFinite == 0) return;
    const std::int64_t nx = mDims[0], ny = mDims[1], i = mFirstNonFinite;
    std::ostringstream msg;
    msg << mNonFinite << (mNonFinite == 1 ? " sample is" : " samples are")
        << " NaN or infinite, the first at x=" << i % nx << " y=" << (i / nx) % ny
        << " z=" << i / (nx * ny) << " (" << advice << ")";
    throw InputError(source, msg.str());
}

openvdb::FloatGrid::Ptr DenseToGrid::finish(float background)
{
    auto tree = std::make_shared<openvdb::FloatTree>(background);
    for (auto* leaf : mLeaves) {
        // Voxels of a border leaf that lie outside the sampled box read as background.
        for (auto it = leaf->beginValueOff(); it; ++it) it.setValue(background);
        tree->addLeaf(leaf);
    }
    mLeaves.clear();
    for (const auto& [origin, value] : mTiles) tree->addTile(1, origin, value, true);
    mTiles.clear();
    openvdb::tools::prune(*tree);
    return openvdb::FloatGrid::create(tree);
}

} // namespace internal
} // namespace vdbmesh
