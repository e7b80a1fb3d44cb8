/// @file TestAtomicFile.cpp
/// @brief A failed write never leaves a partial file nor damages an existing one.
#include "outputs/TestMeshes.h"

#include "vdbmesh/core/Error.h"
#include "vdbmesh/core/AtomicFile.h"
#include "vdbmesh/outputs/WriteMesh.h"

#include <csignal>
#include <sys/resource.h>
#include <sys/stat.h>

using namespace vdbmesh;
using namespace vdbmesh::testing;

namespace {

std::string messageOf(const std::function<void()>& f)
{
    try {
        f();
    } catch (const InputError& e) {
        return e.what();
    }
    return "(no InputError thrown)";
}

} // namespace

TEST(AtomicFile, MissingDirectoryThrowsAndCreatesNothing)
{
    TempDir dir;
    const std::string path = dir.file("missing/mesh.vtu");
    const std::string msg = messageOf([&] { writeMesh(path, hexBlock(1)); });
    EXPECT_NE(msg.find(path + ": directory"), std::string::npos) << msg;
    EXPECT_NE(msg.find("does not exist"), std::string::npos) << msg;
    EXPECT_TRUE(dir.entries().empty());
}

TEST(AtomicFile, ParentThatIsAFileIsReported)
{
    TempDir dir;
    writeText(dir.file("plain"), "x");
    const std::string msg = messageOf([&] { writeMesh(dir.file("plain/mesh.msh"), hexBlock(1)); });
    EXPECT_NE(msg.find("is not a directory"), std::string::npos) << msg;
    EXPECT_EQ(readText(dir.file("plain")), "x");
}

TEST(AtomicFile, TargetThatIsADirectoryIsReported)
{
    TempDir dir;
    std::filesystem::create_directory(dir.file("out.vtu"));
    const std::string msg = messageOf([&] { writeMesh(dir.file("out.vtu"), hexBlock(1)); });
    EXPECT_NE(msg.find("is a directory"), std::string::npos) << msg;
    EXPECT_EQ(dir.entries().size(), 1u);
}

TEST(AtomicFile, UnknownExtensionListsTheSupportedOnesAndKeepsTheOldFile)
{
    TempDir dir;
    writeText(dir.file("mesh.stl"), "old contents");
    const std::string msg = messageOf([&] { writeMesh(dir.file("mesh.stl"), cubeSurface()); });
    EXPECT_NE(msg.find("unknown mesh format '.stl'"), std::string::npos) << msg;
    for (const std::string& ext : writableExtensions(false))
        EXPECT_NE(msg.find(ext), std::string::npos) << ext << " missing in: " << msg;
    EXPECT_EQ(readText(dir.file("mesh.stl")), "old contents");
    EXPECT_EQ(dir.entries().size(), 1u);

    const std::string none = messageOf([&] { writeMesh(dir.file("mesh"), cubeSurface()); });
    EXPECT_NE(none.find("no file extension"), std::string::npos) << none;
}

TEST(AtomicFile, ExtensionIsCaseInsensitive)
{
    TempDir dir;
    writeMesh(dir.file("MESH.VTU"), hexBlock(1));
    EXPECT_EQ(readText(dir.file("MESH.VTU")).rfind("<?xml", 0), 0u);
}

TEST(AtomicFile, FailedWriteKeepsTheExistingFile)
{
    // A file size limit makes the write itself fail (EFBIG), like a full disk would.
    TempDir dir;
    const std::string path = dir.file("mesh.vtu");
    writeText(path, "old contents");
    const HexMesh big = hexBlock(6); // ~40 kB as .vtu

    struct rlimit old;
    ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old), 0);
    auto oldHandler = std::signal(SIGXFSZ, SIG_IGN);
    struct rlimit limited = old;
    limited.rlim_cur = 4096;
    ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &limited), 0);
    const std::string msg = messageOf([&] { writeMesh(path, big); });
    setrlimit(RLIMIT_FSIZE, &old);
    std::signal(SIGXFSZ, oldHandler);

    EXPECT_NE(msg.find(path + ": cannot write: "), std::string::npos) << msg;
    EXPECT_NE(msg.find("File too large"), std::string::npos) << msg;
    EXPECT_EQ(readText(path), "old contents");
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"mesh.vtu"});
}

TEST(AtomicFile, InvalidMeshKeepsTheExistingFile)
{
    TempDir dir;
    const std::string path = dir.file("mesh.inp");
    writeText(path, "old contents");
    HexMesh mesh = hexBlock(1);
    mesh.hexes[0][7] = 99;
    const std::string msg = messageOf([&] { writeMesh(path, mesh); });
    EXPECT_NE(msg.find("hex 0 uses point 99 of only 8"), std::string::npos) << msg;

    // An error found while writing (a boundary quad that is no hex face) also leaves no trace.
    HexMesh bad = hexBlock(1);
    bad.boundary[0] = {0, 1, 2, 7};
    const std::string msg2 = messageOf([&] { writeMesh(path, bad); });
    EXPECT_NE(msg2.find("not a face of any hex"), std::string::npos) << msg2;
    EXPECT_EQ(readText(path), "old contents");
    EXPECT_EQ(dir.entries().size(), 1u);
}

TEST(AtomicFile, UncommittedFileIsRemovedAndCommitReplaces)
{
    TempDir dir;
    const std::string path = dir.file("data.txt");
    writeText(path, "old");
    chmod(path.c_str(), 0640);
    std::string temp;
    {
        AtomicFile file(path);
        temp = file.temporaryPath();
        file.stream() << "new but abandoned";
        EXPECT_TRUE(std::filesystem::exists(temp));
    }
    EXPECT_FALSE(std::filesystem::exists(temp));
    EXPECT_EQ(readText(path), "old");
    {
        AtomicFile file(path);
        file.stream() << "new";
        file.commit();
    }
    EXPECT_EQ(readText(path), "new");
    struct stat st;
    ASSERT_EQ(stat(path.c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0640u) << "commit keeps the replaced file's permissions";
    EXPECT_EQ(dir.entries().size(), 1u);
}
