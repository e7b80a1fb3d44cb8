/// @file ReadVdb.cpp
/// @brief .vdb files and streams: pick one scalar grid, convert it to float, and decide the
/// isovalue and material side from its grid class.
#include "vdbmesh/core/Error.h"
#include "vdbmesh/inputs/Readers.h"

#include <openvdb/io/File.h>
#include <openvdb/io/Stream.h>

#include <exception>
#include <ios>
#include <sstream>

namespace vdbmesh {

namespace {

/// "name (type, class)" for every grid, for messages.
std::string describeGrids(const openvdb::GridPtrVec& grids)
{
    std::string list;
    for (const auto& g : grids) {
        if (!list.empty()) list += ", ";
        list += "'" + g->getName() + "' (" + g->valueType() + ")";
    }
    return list.empty() ? "none" : list;
}

bool isScalarFloat(const openvdb::GridBase& grid)
{
    return grid.isType<openvdb::FloatGrid>() || grid.isType<openvdb::DoubleGrid>();
}

/// Index of the grid to read: by name, else the first float or double grid.
size_t chooseGrid(const openvdb::GridPtrVec& grids, const std::string& source,
                  const ReadOptions& options)
{
    if (grids.empty()) throw InputError(source, "holds no grids (write a grid into it)");
    if (!options.grid.empty()) {
        for (size_t i = 0; i < grids.size(); ++i) {
            if (grids[i]->getName() != options.grid) continue;
            if (!isScalarFloat(*grids[i]))
                throw InputError(source, "grid '" + options.grid + "' holds " +
                                             grids[i]->valueType() +
                                             " values, not a scalar float field (choose a "
                                             "float or double grid with grid=NAME)");
            return i;
        }
        throw InputError(source, "no grid named '" + options.grid + "' (available: " +
                                     describeGrids(grids) + ")");
    }
    for (size_t i = 0; i < grids.size(); ++i)
        if (isScalarFloat(*grids[i])) return i;
    throw InputError(source, "has no float or double grid (available: " +
                                 describeGrids(grids) + "; vector, bool and integer grids "
                                 "cannot be meshed)");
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
    openvdb::initialize();
    try {
        openvdb::io::File file(path);
        // No delayed loading: a truncated file must fail here, not later while meshing.
        file.open(/*delayLoad=*/false);
        openvdb::GridPtrVecPtr metas = file.readAllGridMetadata();
        const size_t index = chooseGrid(*metas, path, options);
        // Grids may share a name; the file tells them apart by their unique names, so read
        // by position through the full list when the name is ambiguous.
        const std::string name = (*metas)[index]->getName();
        size_t sameName = 0;
        for (const auto& m : *metas) sameName += m->getName() == name;
        openvdb::GridBase::Ptr grid;
        if (sameName == 1) {
            grid = file.readGrid(name);
        } else {
            grid = (*file.getGrids())[index];
        }
        file.close();
        return toVolume(grid, path, options);
    } catch (...) {
        rethrowAsInput(path);
    }
}

Volume readVdbStream(std::istream& in, const std::string& source, const ReadOptions& options)
{
    openvdb::initialize();
    try {
        in.exceptions(std::ios::badbit);
        openvdb::io::Stream stream(in, /*delayLoad=*/false);
        openvdb::GridPtrVecPtr grids = stream.getGrids();
        if (!in.good() && !in.eof())
            throw InputError(source, "the stream ended inside a grid (it is truncated)");
        const size_t index = chooseGrid(*grids, source, options);
        return toVolume((*grids)[index], source, options);
    } catch (...) {
        rethrowAsInput(source);
    }
}

} // namespace vdbmesh
