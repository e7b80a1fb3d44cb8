/// @file TestReadVdb.cpp
/// @brief .vdb files written by vdb_tool (and, for grid types it cannot make, by OpenVDB's own
/// writer): grid choice, class-dependent iso and side, streams, damaged files.
#include "InputTestUtil.h"

#include "vdbmesh/core/Error.h"
#include "vdbmesh/inputs/ReadVolume.h"
#include "vdbmesh/inputs/Readers.h"

#include <openvdb/io/File.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/Count.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <gtest/gtest.h>

#include <sstream>

using namespace vdbmesh;
using namespace vdbmesh::test;

namespace {

/// vdb_tool writes the file; the test fails (does not skip) when it is missing.
std::string vdbTool(const std::string& file, const std::string& actions)
{
    const std::string cmd = "vdb_tool -quiet " + actions + " -write " + file + " >/dev/null 2>&1";
    EXPECT_EQ(run(cmd), 0) << "failed: " << cmd << " (is libopenvdb-tools installed?)";
    return file;
}

double sampleWorld(const openvdb::FloatGrid& grid, const Vec3& p)
{
    return openvdb::tools::BoxSampler::sample(grid.tree(), grid.worldToIndex(p));
}

} // namespace

TEST(ReadVdb, LevelSetSphereFromVdbTool)
{
    const std::string file = vdbTool(scratch("sphere.vdb"), "-sphere r=1.0 dim=64 name=ball");
    const Volume v = readVolume(file);
    ASSERT_TRUE(v.grid);
    EXPECT_EQ(v.grid->getGridClass(), openvdb::GRID_LEVEL_SET);
    EXPECT_EQ(v.name, "ball");
    EXPECT_EQ(v.source, file);
    ASSERT_TRUE(v.iso);
    EXPECT_EQ(*v.iso, 0.0);
    EXPECT_EQ(v.inside, Inside::Below);
    EXPECT_GT(v.grid->activeVoxelCount(), 1000u);
    // The world-space zero crossing is the unit sphere, whatever voxel size vdb_tool chose.
    const double dx = v.grid->voxelSize().x();
    for (const Vec3& dir : {Vec3(1, 0, 0), Vec3(0, -1, 0), Vec3(0, 0, 1), Vec3(0.6, 0.8, 0)}) {
        EXPECT_NEAR(sampleWorld(*v.grid, dir), 0.0, 0.1 * dx);
        EXPECT_LT(sampleWorld(*v.grid, dir * (1 - 2 * dx)), 0);
        EXPECT_GT(sampleWorld(*v.grid, dir * (1 + 2 * dx)), 0);
    }
    EXPECT_LT(v.grid->tree().getValue(openvdb::Coord(0)), 0); // deep inside
}

TEST(ReadVdb, ChoosesGridByNameAndRejectsNonScalars)
{
    const std::string file = vdbTool(
        scratch("multi.vdb"),
        "-sphere r=1.0 dim=32 name=ball -grad keep=1 -sphere r=0.5 voxel=0.05 name=small");
    ReadOptions o;
    o.grid = "small";
    const Volume small = readVolume(file, o);
    EXPECT_EQ(small.name, "small");
    EXPECT_NEAR(small.grid->voxelSize().x(), 0.05, 1e-9);
    o.grid = "ball";
    EXPECT_EQ(readVolume(file, o).name, "ball");

    o.grid = "nothere";
    const std::string missing = inputErrorOf([&] { readVolume(file, o); });
    EXPECT_NE(missing.find("nothere"), std::string::npos) << missing;
    EXPECT_NE(missing.find("'small'"), std::string::npos) << missing; // lists what exists
    EXPECT_NE(missing.find("'grad_ball'"), std::string::npos) << missing;

    o.grid = "grad_ball";
    const std::string vector = inputErrorOf([&] { readVolume(file, o); });
    EXPECT_NE(vector.find("grad_ball"), std::string::npos) << vector;
    EXPECT_NE(vector.find("vec3s"), std::string::npos) << vector;

    // Without a name: the first float grid in the file, never the vector one.
    const Volume first = readVolume(file);
    EXPECT_TRUE(first.name == "ball" || first.name == "small") << first.name;
}

// vdb_tool names every sphere "sphere": such grids are told apart by their place in the file,
// and a reader that picks one of several says which and how to pick another.
TEST(ReadVdb, SameNamedGridsAreChosenByIndex)
{
    const std::string file =
        vdbTool(scratch("twins.vdb"), "-sphere r=1.0 voxel=0.05 -sphere r=0.5 voxel=0.05 center=2,0,0");
    ReadOptions o;
    std::vector<openvdb::Index64> voxels;
    for (const char* index : {"0", "1"}) {
        o.grid = index;
        const Volume v = readVolume(file, o);
        EXPECT_EQ(v.name, "sphere");
        EXPECT_TRUE(v.notes.empty()) << v.notes.front();
        voxels.push_back(v.grid->activeVoxelCount());
    }
    EXPECT_NE(voxels[0], voxels[1]); // two different grids
    // The bigger sphere has about 4 times the band voxels of the smaller one.
    EXPECT_GT(double(std::max(voxels[0], voxels[1])) / double(std::min(voxels[0], voxels[1])), 3.0);

    const Volume first = readVolume(file);
    EXPECT_EQ(first.grid->activeVoxelCount(), voxels[0]);
    ASSERT_EQ(first.notes.size(), 1u);
    EXPECT_NE(first.notes[0].find("2 float grids"), std::string::npos) << first.notes[0];
    EXPECT_NE(first.notes[0].find("[1] 'sphere'"), std::string::npos) << first.notes[0];
    o.grid = "sphere";
    const Volume byName = readVolume(file, o);
    EXPECT_EQ(byName.grid->activeVoxelCount(), voxels[0]);
    ASSERT_EQ(byName.notes.size(), 1u);
    EXPECT_NE(byName.notes[0].find("grid=INDEX"), std::string::npos) << byName.notes[0];

    o.grid = "2";
    const std::string missing = inputErrorOf([&] { readVolume(file, o); });
    EXPECT_NE(missing.find("[0] 'sphere' (float), [1] 'sphere' (float)"), std::string::npos) << missing;
}

TEST(ReadVdb, FogVolumeIsInsideAboveWithoutIso)
{
    const std::string file =
        vdbTool(scratch("fog.vdb"), "-sphere r=1.0 dim=40 name=ball -ls2fog name=fog");
    const Volume v = readVolume(file);
    EXPECT_EQ(v.name, "fog");
    EXPECT_EQ(v.grid->getGridClass(), openvdb::GRID_FOG_VOLUME);
    EXPECT_EQ(v.inside, Inside::Above);
    EXPECT_FALSE(v.iso);
    EXPECT_THROW(requireIso(v), InputError);
    // Density is 1 deep inside, 0 outside.
    EXPECT_GT(v.grid->tree().getValue(openvdb::Coord(0)), 0.99f);
    EXPECT_EQ(sampleWorld(*v.grid, Vec3(2, 0, 0)), 0.0);

    ReadOptions o;
    o.iso = 0.5;
    o.inside = Inside::Below;
    const Volume w = readVolume(file, o);
    EXPECT_EQ(*w.iso, 0.5);
    EXPECT_EQ(w.inside, Inside::Below);
}

TEST(ReadVdb, StreamMatchesFile)
{
    const std::string file = vdbTool(scratch("s.vdb"), "-sphere r=0.7 dim=48");
    const Volume fromFile = readVolume(file);
    std::istringstream in(readFile(file));
    const Volume fromStream = readVdbStream(in, "stdin.vdb", {});
    EXPECT_EQ(fromStream.source, "stdin.vdb");
    EXPECT_EQ(fromStream.grid->activeVoxelCount(), fromFile.grid->activeVoxelCount());
    EXPECT_EQ(fromStream.iso, fromFile.iso);
    EXPECT_EQ(fromStream.grid->tree().getValue(openvdb::Coord(20, 3, 1)),
              fromFile.grid->tree().getValue(openvdb::Coord(20, 3, 1)));
}

TEST(ReadVdb, TruncatedOrCorruptIsInputError)
{
    const std::string file = vdbTool(scratch("t.vdb"), "-sphere r=1.0 dim=64");
    const std::string bytes = readFile(file);
    for (size_t keep : {size_t(0), size_t(7), size_t(200), bytes.size() / 2, bytes.size() - 9}) {
        const std::string cut = scratch("cut" + std::to_string(keep) + ".vdb");
        writeFile(cut, bytes.substr(0, keep));
        const std::string msg = inputErrorOf([&] { readVolume(cut); });
        EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
        EXPECT_EQ(msg.rfind(cut, 0), 0u) << msg; // starts with the file name
        std::istringstream in(bytes.substr(0, keep));
        inputErrorOf([&] { readVdbStream(in, "stdin.vdb", {}); });
    }
    std::string garbage = bytes;
    for (size_t i = 8; i < 64; ++i) garbage[i] = char(0xA5);
    const std::string bad = scratch("garbage.vdb");
    writeFile(bad, garbage);
    inputErrorOf([&] { readVolume(bad); });
    inputErrorOf([&] { readVolume(scratch("missing.vdb")); });
}

TEST(ReadVdb, DoubleGridIsConvertedAndEmptyGridRejected)
{
    openvdb::initialize();
    auto dbl = openvdb::tools::createLevelSetSphere<openvdb::DoubleGrid>(1.0, openvdb::Vec3f(0),
                                                                         0.05);
    dbl->setName("dsphere");
    auto empty = openvdb::FloatGrid::create(1.0f);
    empty->setName("nothing");
    auto integer = openvdb::Int32Grid::create(0);
    integer->setName("labels");
    integer->tree().setValue(openvdb::Coord(1, 2, 3), 5);
    const std::string file = scratch("mixed.vdb");
    openvdb::io::File(file).write({empty, integer, dbl});

    // The default is the first float or double grid, here the empty one: an error, not a
    // silent pick of another grid.
    EXPECT_NE(inputErrorOf([&] { readVolume(file); }).find("'nothing' is empty"),
              std::string::npos);
    ReadOptions o;
    o.grid = "dsphere";
    const Volume d = readVolume(file, o);
    EXPECT_EQ(d.grid->getGridClass(), openvdb::GRID_LEVEL_SET);
    EXPECT_EQ(d.grid->activeVoxelCount(), dbl->activeVoxelCount());
    EXPECT_NEAR(d.grid->tree().getValue(openvdb::Coord(20, 0, 0)),
                dbl->tree().getValue(openvdb::Coord(20, 0, 0)), 1e-7);
    EXPECT_NEAR(d.grid->voxelSize().x(), 0.05, 1e-8); // the sphere tool takes a float
    EXPECT_EQ(*d.iso, 0.0);

    o.grid = "nothing";
    const std::string msg = inputErrorOf([&] { readVolume(file, o); });
    EXPECT_NE(msg.find("empty"), std::string::npos) << msg;
    o.grid = "labels";
    const std::string labels = inputErrorOf([&] { readVolume(file, o); });
    EXPECT_NE(labels.find("int32"), std::string::npos) << labels;
}

TEST(ReadVdb, IsoRangeCountsActiveTilesAsMinMaxDoes)
{
    // Leaves all below the isovalue; the only values above it are tiles: an active one makes
    // the isovalue lie inside the data's range (tools::minMax counts active values), an
    // inactive one does not.
    openvdb::initialize();
    for (const bool activeTile : {true, false}) {
        auto grid = openvdb::FloatGrid::create(-3.0f);
        grid->tree().setValue(openvdb::Coord(1, 2, 3), -1.0f);
        grid->tree().fill(openvdb::CoordBBox(openvdb::Coord(128), openvdb::Coord(128 + 7)), 4.0f, activeTile);
        const vdbmesh::Volume volume{grid, 0.0, vdbmesh::Inside::Below, "tiles.vdb"};
        const auto range = openvdb::tools::minMax(grid->tree());
        const bool inRange = 0.0 > range.min() && 0.0 < range.max();
        EXPECT_EQ(inRange, activeTile);
        if (inRange) EXPECT_NO_THROW(vdbmesh::checkIsoInRange(volume, 0.0));
        else EXPECT_THROW(vdbmesh::checkIsoInRange(volume, 0.0), vdbmesh::InputError);
    }
}
