/// @file ReadVdb.cpp
/// @brief .vdb files and streams: pick one scalar grid, convert it to float, and decide the
/// isovalue and material side from its grid class.
#include "vdbmesh/core/Error.h"
#include "vdbmesh/inputs/Readers.h"

#include <openvdb/io/Stream.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/parallel_reduce.h>

#include <cmath>

#include <exception>
#include <fstream>
#include <ios>
#include <optional>
#include <sstream>

namespace vdbmesh {

namespace {

/// "[index] 'name' (type)" for every grid, for messages (names may repeat: vdb_tool writes
/// every sphere as "sphere").
std::string describeGrids(const openvdb::GridPtrVec& grids)
{
    std::string list;
    for (size_t i = 0; i < grids.size(); ++i) {
        if (!list.empty()) list += ", ";
        list += "[" + std::to_string(i) + "] '" + grids[i]->getName() + "' (" + grids[i]->valueType() + ")";
    }
    return list.empty() ? "none" : list;
}

bool isScalarFloat(const openvdb::GridBase& grid)
{
    return grid.isType<openvdb::FloatGrid>() || grid.isType<openvdb::DoubleGrid>();
}

/// @a text as a grid position in a file of @a count grids, if it is one ("0", "12").
std::optional<size_t> gridPosition(const std::string& text, size_t count)
{
    if (text.empty() || text.size() > 9 || text.find_first_not_of("0123456789") != std::string::npos)
        return std::nullopt;
    const size_t i = std::stoul(text);
    return i < count ? std::optional<size_t>(i) : std::nullopt;
}

/// Index of the grid to read: by name, or by position in the file where no grid has that
/// name; else the first float or double grid (with a note when there are others).
size_t chooseGrid(const openvdb::GridPtrVec& grids, const std::string& source, const ReadOptions& options,
                  std::vector<std::string>& notes)
{
    if (grids.empty()) throw InputError(source, "holds no grids (write a grid into it)");
    auto scalar = [&](size_t i) {
        if (!isScalarFloat(*grids[i]))
            throw InputError(source, "grid [" + std::to_string(i) + "] '" + grids[i]->getName() + "' holds " +
                                         grids[i]->valueType() +
                                         " values, not a scalar float field (choose a float or double grid "
                                         "with grid=NAME or grid=INDEX; available: " + describeGrids(grids) + ")");
        return i;
    };
    if (!options.grid.empty()) {
        std::vector<size_t> named;
        for (size_t i = 0; i < grids.size(); ++i)
            if (grids[i]->getName() == options.grid) named.push_back(i);
        if (named.size() > 1)
            notes.push_back(source + " holds " + std::to_string(named.size()) + " grids named '" + options.grid +
                            "'; read [" + std::to_string(named[0]) + "] (choose with grid=INDEX: " +
                            describeGrids(grids) + ")");
        if (!named.empty()) return scalar(named[0]);
        if (const auto i = gridPosition(options.grid, grids.size())) return scalar(*i);
        throw InputError(source, "no grid named '" + options.grid + "' nor at that index (available: " +
                                     describeGrids(grids) + ")");
    }
    std::vector<size_t> floats;
    for (size_t i = 0; i < grids.size(); ++i)
        if (isScalarFloat(*grids[i])) floats.push_back(i);
    if (floats.empty())
        throw InputError(source, "has no float or double grid (available: " + describeGrids(grids) +
                                     "; vector, bool and integer grids cannot be meshed)");
    if (floats.size() > 1)
        notes.push_back(source + " holds " + std::to_string(floats.size()) + " float grids; read [" +
                        std::to_string(floats[0]) + "] '" + grids[floats[0]]->getName() +
                        "' (choose with grid=NAME or grid=INDEX: " + describeGrids(grids) + ")");
    return floats[0];
}

/// Counts NaN and infinite values per leaf; remembers the first (in leaf order) for messages.
struct CountNonFinite {
    std::uint64_t count = 0;
    openvdb::Coord first;
    bool found = false;

    CountNonFinite() = default;
    CountNonFinite(const CountNonFinite&, tbb::split) {}

    template<typename RangeT>
    void operator()(const RangeT& range)
    {
        for (auto leaf = range.begin(); leaf; ++leaf)
            for (auto it = leaf->cbeginValueAll(); it; ++it)
                if (!std::isfinite(*it)) {
                    if (!found) { first = it.getCoord(); found = true; }
                    ++count;
                }
    }
    void join(const CountNonFinite& other)
    {
        if (!found && other.found) { first = other.first; found = true; }
        count += other.count;
    }
};

/// A NaN anywhere in the tree (voxel, tile or background) would turn into vertices at
/// nonsense positions, so it is refused with the count and the first position.
void requireFinite(const openvdb::FloatGrid& grid, const std::string& source)
{
    CountNonFinite body;
    openvdb::tree::LeafManager<const openvdb::FloatTree> leaves(grid.tree());
    tbb::parallel_reduce(leaves.leafRange(), body);
    std::uint64_t tileVoxels = 0;
    auto tiles = grid.tree().cbeginValueAll();
    tiles.setMaxDepth(openvdb::FloatTree::ValueAllCIter::LEAF_DEPTH - 1);
    for (; tiles; ++tiles)
        if (!std::isfinite(*tiles)) {
            if (!body.found) { body.first = tiles.getCoord(); body.found = true; }
            tileVoxels += tiles.getVoxelCount();
        }
    if (!std::isfinite(grid.background()))
        throw InputError(source, "grid '" + grid.getName() + "' has a NaN or infinite background "
                                 "value (fix the grid)");
    if (!body.found) return;
    std::ostringstream msg;
    msg << "grid '" << grid.getName() << "' has " << body.count + tileVoxels
        << " NaN or infinite voxel values, the first at index " << body.first
        << " (fix the grid, e.g. replace them by the background value)";
    throw InputError(source, msg.str());
}

/// Turns the chosen grid into a Volume: float values, defaults from the grid class.
Volume toVolume(const openvdb::GridBase::Ptr& base, const std::string& source,
                const ReadOptions& options)
{
    openvdb::FloatGrid::Ptr grid;
    if (auto f = openvdb::gridPtrCast<openvdb::FloatGrid>(base)) {
        grid = f;
    } else if (auto d = openvdb::gridPtrCast<openvdb::DoubleGrid>(base)) {
        // The tree's converting copy keeps topology, tiles and active states.
        auto tree = std::make_shared<openvdb::FloatTree>(d->tree());
        grid = openvdb::FloatGrid::create(tree);
        grid->setTransform(d->transform().copy());
        for (auto it = d->beginMeta(); it != d->endMeta(); ++it)
            grid->insertMeta(it->first, *it->second);
    }
    if (!grid) throw InputError(source, "grid '" + base->getName() + "' is not a float grid");
    if (grid->activeVoxelCount() == 0)
        throw InputError(source, "grid '" + grid->getName() +
                                     "' is empty: no active voxels (choose another grid)");
    requireFinite(*grid, source);

    Volume volume;
    volume.grid = grid;
    volume.source = source;
    volume.name = grid->getName();
    if (grid->getGridClass() == openvdb::GRID_LEVEL_SET) {
        volume.iso = 0.0;
        volume.inside = Inside::Below;
    } else {
        // Fog volumes and unclassified scalars are densities: bright is material, and no
        // isovalue is implied.
        volume.inside = Inside::Above;
    }
    if (options.iso) volume.iso = *options.iso;
    if (options.inside) volume.inside = *options.inside;
    return volume;
}

/// One line from whatever a damaged file makes OpenVDB or the stream library throw.
[[noreturn]] void rethrowAsInput(const std::string& source)
{
    try {
        throw;
    } catch (const InputError&) {
        throw;
    } catch (const std::exception& e) {
        std::string what = e.what();
        for (char& c : what)
            if (c == '\n') c = ' ';
        throw InputError(source, "cannot read it as a .vdb file: " + what +
                                     " (the file may be truncated or not a VDB)");
    }
}

} // namespace

Volume readVdbFile(const std::string& path, const ReadOptions& options)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path, "cannot open it for reading (check the path and permissions)");
    if (in.peek() == std::ifstream::traits_type::eof())
        throw InputError(path, "is empty (0 bytes): not a .vdb file (write it again)");
    return readVdbStream(in, path, options);
}

Volume readVdbStream(std::istream& in, const std::string& source, const ReadOptions& options)
{
    openvdb::initialize();
    try {
        // OpenVDB does not check every read: past the end of a truncated file it goes on with
        // stale lengths and counts (taking seconds, or reading nonsense). Making the stream
        // throw on the first failed read turns every truncation into one clean error.
        in.exceptions(std::ios::failbit | std::ios::badbit);
        // No delayed loading: everything is read (and checked) here, not later while meshing.
        openvdb::io::Stream stream(in, /*delayLoad=*/false);
        openvdb::GridPtrVecPtr grids = stream.getGrids();
        in.exceptions(std::ios::goodbit);
        std::vector<std::string> notes;
        const size_t index = chooseGrid(*grids, source, options, notes);
        Volume volume = toVolume((*grids)[index], source, options);
        volume.notes = std::move(notes);
        return volume;
    } catch (const std::ios_base::failure&) {
        in.exceptions(std::ios::goodbit);
        throw InputError(source, "ends too early: the .vdb data is truncated (write it again)");
    } catch (...) {
        in.exceptions(std::ios::goodbit);
        rethrowAsInput(source);
    }
}

} // namespace vdbmesh
