/// @file TestExodus.cpp
/// @brief Exodus II (.exo) output, read back with netCDF's own `ncdump` (Debian netcdf-bin),
/// which knows nothing of Exodus: counts, connectivity, coordinates, names and side sets are
/// checked against the Exodus II conventions directly. A build without Exodus checks the error.
#include "TestMeshes.h"

#include "vdbmesh/core/Error.h"
#include "vdbmesh/outputs/WriteMesh.h"

#include <algorithm>
#include <map>
#include <set>

namespace vdbmesh {
namespace {

using namespace testing;

bool exoListed(bool hex)
{
    const auto list = writableExtensions(hex);
    return std::find(list.begin(), list.end(), ".exo") != list.end();
}

#ifdef VDBMESH_HAVE_EXODUS

/// The parts of an `ncdump` text dump the tests look at.
class NcDump {
public:
    explicit NcDump(const std::string& path)
    {
        // -p 9,17: doubles with 17 significant digits, so coordinates compare exactly enough.
        const int status = runCommand("ncdump -p 9,17 '" + path + "'", mText);
        if (status != 0) throw std::runtime_error("ncdump failed (install netcdf-bin): " + mText);
        const size_t data = mText.find("\ndata:\n");
        if (data == std::string::npos) throw std::runtime_error("no data section:\n" + mText);
        mHeader = mText.substr(0, data);
        mData = mText.substr(data);
    }

    /// A dimension's length, -1 when the file has no such dimension.
    long dimension(const std::string& name) const
    {
        const std::string key = "\t" + name + " = ";
        const size_t at = mHeader.find(key);
        if (at == std::string::npos) return -1;
        return std::stol(mHeader.substr(at + key.size()));
    }

    bool hasVariable(const std::string& name) const
    {
        return mData.find("\n " + name + " =") != std::string::npos;
    }

    std::vector<double> numbers(const std::string& name) const
    {
        std::vector<double> values;
        std::string text = values_(name);
        std::replace(text.begin(), text.end(), ',', ' ');
        std::istringstream in(text);
        double v;
        while (in >> v) values.push_back(v);
        return values;
    }

    std::vector<int> ints(const std::string& name) const
    {
        std::vector<int> out;
        for (double v : numbers(name)) out.push_back(int(v));
        return out;
    }

    std::vector<std::string> strings(const std::string& name) const
    {
        std::vector<std::string> out;
        const std::string text = values_(name);
        for (size_t at = text.find('"'); at != std::string::npos; at = text.find('"', at + 1)) {
            const size_t end = text.find('"', at + 1);
            out.push_back(text.substr(at + 1, end - at - 1));
            at = end;
        }
        return out;
    }

    /// A text attribute `var:attr = "..."` from the header.
    std::string attribute(const std::string& var, const std::string& attr) const
    {
        const std::string key = var + ":" + attr + " = \"";
        const size_t at = mHeader.find(key);
        if (at == std::string::npos) return {};
        const size_t begin = at + key.size();
        return mHeader.substr(begin, mHeader.find('"', begin) - begin);
    }

    const std::string& text() const { return mText; }

private:
    std::string values_(const std::string& name) const
    {
        const std::string key = "\n " + name + " =";
        const size_t at = mData.find(key);
        if (at == std::string::npos) throw std::runtime_error("no variable " + name);
        const size_t begin = at + key.size();
        return mData.substr(begin, mData.find(" ;", begin) - begin);
    }

    std::string mText, mHeader, mData;
};

/// Exodus II HEX8 sides (manual's table), 0-based local nodes: the reference the side ids in
/// the file are decoded with, written down independently of the writer's mapping.
const int kSideNodes[6][4] = {
    {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {0, 4, 7, 3}, {0, 3, 2, 1}, {4, 5, 6, 7}};

std::array<Index, 4> sorted(std::array<Index, 4> q)
{
    std::sort(q.begin(), q.end());
    return q;
}

/// A sheared 2x2x2 block whose boundary is tagged 1 ("floor") on z = 0, 2 ("roof") on z = 2 and
/// 0 ("walls") elsewhere.
HexMesh taggedBlock()
{
    HexMesh mesh = hexBlock(2);
    for (size_t b = 0; b < mesh.boundary.size(); ++b) {
        double zmin = 1e9, zmax = -1e9;
        for (Index v : mesh.boundary[b]) {
            zmin = std::min(zmin, mesh.points[v][2]);
            zmax = std::max(zmax, mesh.points[v][2]);
        }
        mesh.boundaryTags[b] = zmax == 0 ? 1 : (zmin == 2 ? 2 : 0);
    }
    mesh.surfaces = {"walls", "floor", "roof"};
    for (Vec3& p : mesh.points) p = affineMap(p);
    return mesh;
}

TEST(Exodus, ListedAsWritable)
{
    EXPECT_TRUE(exoListed(true));
    EXPECT_TRUE(exoListed(false));
}

TEST(Exodus, HexBlockReadsBackWithNcdump)
{
    const HexMesh mesh = taggedBlock();
    TempDir dir;
    const std::string path = dir.file("block.exo");
    writeMesh(path, mesh);
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"block.exo"}); // no temporary left

    const NcDump dump(path);
    EXPECT_EQ(dump.dimension("num_dim"), 3);
    EXPECT_EQ(dump.dimension("num_nodes"), 27);
    EXPECT_EQ(dump.dimension("num_elem"), 8);
    EXPECT_EQ(dump.dimension("num_el_blk"), 1);
    EXPECT_EQ(dump.dimension("num_el_in_blk1"), 8);
    EXPECT_EQ(dump.dimension("num_nod_per_el1"), 8);
    EXPECT_EQ(dump.dimension("num_side_sets"), 3);
    EXPECT_EQ(dump.attribute("connect1", "elem_type"), "HEX8");
    EXPECT_EQ(dump.strings("eb_names"), std::vector<std::string>{"volume"});

    // Coordinates.
    const char* names[3] = {"coordx", "coordy", "coordz"};
    for (int k = 0; k < 3; ++k) {
        const std::vector<double> c = dump.numbers(names[k]);
        ASSERT_EQ(c.size(), mesh.points.size()) << names[k];
        for (size_t i = 0; i < c.size(); ++i) EXPECT_NEAR(c[i], mesh.points[i][k], 1e-14);
    }

    // Connectivity: 1-based, the same node order (Exodus HEX8 = VTK = canonical).
    const std::vector<int> conn = dump.ints("connect1");
    ASSERT_EQ(conn.size(), 8 * mesh.hexes.size());
    for (size_t e = 0; e < mesh.hexes.size(); ++e)
        for (int c = 0; c < 8; ++c) EXPECT_EQ(conn[8 * e + c], int(mesh.hexes[e][c]) + 1);

    // Side sets: ids, names, and every (element, side) decoded through the Exodus table must be
    // a boundary quad of that set's tag; together they cover the boundary exactly once.
    EXPECT_EQ(dump.ints("ss_prop1"), (std::vector<int>{1, 2, 3}));
    EXPECT_EQ(dump.strings("ss_names"), (std::vector<std::string>{"walls", "floor", "roof"}));
    std::map<std::array<Index, 4>, int> boundaryTag;
    for (size_t b = 0; b < mesh.boundary.size(); ++b)
        boundaryTag[sorted(mesh.boundary[b])] = mesh.boundaryTags[b];
    std::set<std::array<Index, 4>> seen;
    const size_t expectedCount[3] = {16, 4, 4};
    for (int s = 1; s <= 3; ++s) {
        const std::vector<int> elems = dump.ints("elem_ss" + std::to_string(s));
        const std::vector<int> sides = dump.ints("side_ss" + std::to_string(s));
        EXPECT_EQ(dump.dimension("num_side_ss" + std::to_string(s)), long(expectedCount[s - 1]));
        ASSERT_EQ(elems.size(), expectedCount[s - 1]);
        ASSERT_EQ(sides.size(), elems.size());
        for (size_t i = 0; i < elems.size(); ++i) {
            ASSERT_GE(elems[i], 1);
            ASSERT_LE(elems[i], 8);
            ASSERT_GE(sides[i], 1);
            ASSERT_LE(sides[i], 6);
            std::array<Index, 4> face;
            for (int c = 0; c < 4; ++c)
                face[c] = Index(conn[8 * (elems[i] - 1) + kSideNodes[sides[i] - 1][c]] - 1);
            const auto it = boundaryTag.find(sorted(face));
            ASSERT_NE(it, boundaryTag.end()) << "set " << s << " entry " << i << " is not a boundary face";
            EXPECT_EQ(it->second, s - 1) << "set " << s << " entry " << i;
            EXPECT_TRUE(seen.insert(sorted(face)).second) << "face listed twice";
        }
    }
    EXPECT_EQ(seen.size(), mesh.boundary.size());
}

TEST(Exodus, QuadSurfaceIsOneShellBlockPerSurface)
{
    const QuadMesh mesh = cubeSurface(); // tags 1, 1, 0, 0, 0, 0
    TempDir dir;
    const std::string path = dir.file("cube.EXO"); // extension case does not matter
    writeMesh(path, mesh);

    const NcDump dump(path);
    EXPECT_EQ(dump.dimension("num_nodes"), 8);
    EXPECT_EQ(dump.dimension("num_elem"), 6);
    EXPECT_EQ(dump.dimension("num_el_blk"), 2);
    EXPECT_EQ(dump.dimension("num_side_sets"), -1);
    EXPECT_EQ(dump.attribute("connect1", "elem_type"), "SHELL4");
    EXPECT_EQ(dump.attribute("connect2", "elem_type"), "SHELL4");
    EXPECT_EQ(dump.ints("eb_prop1"), (std::vector<int>{1, 2}));
    EXPECT_EQ(dump.strings("eb_names"), (std::vector<std::string>{"side wall", "lids"}));

    // Block 1 holds the tag-0 quads, block 2 the tag-1 quads, each in the mesh's order.
    for (int block = 1; block <= 2; ++block) {
        std::vector<int> expected;
        for (size_t q = 0; q < mesh.quads.size(); ++q)
            if (mesh.tags[q] == block - 1)
                for (Index v : mesh.quads[q]) expected.push_back(int(v) + 1);
        EXPECT_EQ(dump.ints("connect" + std::to_string(block)), expected) << "block " << block;
    }
    const std::vector<double> z = dump.numbers("coordz");
    ASSERT_EQ(z.size(), 8u);
    for (size_t i = 0; i < 8; ++i) EXPECT_EQ(z[i], mesh.points[i][2]);
}

TEST(Exodus, BoundaryQuadOfNoHexIsRejected)
{
    HexMesh mesh = hexBlock(1);
    // Two opposite corners of different faces: a valid point list but no face of the hex.
    mesh.boundary[0] = {0, 1, 6, 7};
    TempDir dir;
    const std::string path = dir.file("bad.exo");
    try {
        writeMesh(path, mesh);
        FAIL() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("not a face of any hex"), std::string::npos) << e.what();
    }
    EXPECT_TRUE(dir.entries().empty());
}

TEST(Exodus, MissingDirectoryIsAnInputError)
{
    TempDir dir;
    EXPECT_THROW(writeMesh(dir.file("no/such/dir/x.exo"), hexBlock(1)), InputError);
    EXPECT_TRUE(dir.entries().empty());
}

#else // no Exodus in this build

TEST(Exodus, ExtensionGivesClearError)
{
    EXPECT_FALSE(exoListed(true));
    EXPECT_FALSE(exoListed(false));
    TempDir dir;
    try {
        writeMesh(dir.file("block.exo"), hexBlock(1));
        FAIL() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(
                      "this build has no Exodus II support (install libexodusii-dev and rebuild)"),
            std::string::npos)
            << e.what();
    }
    EXPECT_TRUE(dir.entries().empty());
}

#endif

} // namespace
} // namespace vdbmesh
