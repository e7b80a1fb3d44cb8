/// @file AtomicFile.cpp
/// @brief Temporary-file-then-rename writing (see AtomicFile.h).
#include "vdbmesh/core/AtomicFile.h"

#include "vdbmesh/core/Error.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace vdbmesh {

namespace {

std::string parentDirectory(const std::string& path)
{
    const size_t slash = path.find_last_of('/');
    if (slash == std::string::npos) return ".";
    if (slash == 0) return "/";
    return path.substr(0, slash);
}

std::string baseName(const std::string& path)
{
    const size_t slash = path.find_last_of('/');
    return slash == std::string::npos ? path : path.substr(slash + 1);
}

std::string reason(int err) { return err != 0 ? std::strerror(err) : "input/output error"; }

} // namespace

AtomicFile::AtomicFile(const std::string& path) : mPath(path)
{
    if (path.empty()) throw InputError(path, "empty output file name (give a file name)");
    const std::string base = baseName(path);
    if (base.empty() || base == "." || base == "..")
        throw InputError(path, "is a directory name, not a file name (give a file name)");

    const std::string dir = parentDirectory(path);
    struct stat st;
    if (::stat(dir.c_str(), &st) != 0) {
        const int err = errno;
        if (err == ENOENT)
            throw InputError(path, "directory '" + dir + "' does not exist (create it first)");
        throw InputError(path, "cannot use directory '" + dir + "': " + reason(err));
    }
    if (!S_ISDIR(st.st_mode))
        throw InputError(path, "'" + dir + "' is not a directory (choose another output path)");
    if (::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
        throw InputError(path, "is a directory (give a file name)");

    // mkstemp makes the name unique even when several runs write to the same directory.
    std::string pattern = (dir == "/" ? std::string() : dir) + "/." + base + ".tmp.XXXXXX";
    std::vector<char> buffer(pattern.begin(), pattern.end());
    buffer.push_back('\0');
    const int fd = ::mkstemp(buffer.data());
    if (fd < 0) {
        const int err = errno;
        throw InputError(path, "cannot create a file in '" + dir + "': " + reason(err) +
                                   " (choose a writable directory)");
    }
    mTemp = buffer.data();

    // mkstemp creates the file 0600; give the final file the permissions a plain open would.
    mode_t mode = 0;
    if (::stat(path.c_str(), &st) == 0) {
        mode = st.st_mode & 07777;
    } else {
        const mode_t mask = ::umask(0);
        ::umask(mask);
        mode = 0666 & ~mask;
    }
    ::fchmod(fd, mode);
    ::close(fd);

    mStream.open(mTemp, std::ios::binary | std::ios::trunc);
    if (!mStream) {
        const int err = errno;
        ::unlink(mTemp.c_str());
        throw InputError(path, "cannot write: " + reason(err));
    }
}

AtomicFile::~AtomicFile()
{
    if (!mCommitted && !mTemp.empty()) {
        if (mStream.is_open()) mStream.close();
        ::unlink(mTemp.c_str());
    }
}

void AtomicFile::fail(const std::string& what, int err)
{
    if (mStream.is_open()) mStream.close();
    ::unlink(mTemp.c_str());
    mTemp.clear();
    throw InputError(mPath, what + ": " + reason(err) + " (check free disk space and permissions)");
}

void AtomicFile::check()
{
    if (!mStream) fail("cannot write", errno);
}

void AtomicFile::commit()
{
    if (mCommitted) return;
    errno = 0;
    mStream.flush();
    if (!mStream) fail("cannot write", errno);
    errno = 0;
    mStream.close();
    if (mStream.fail()) fail("cannot write", errno);
    if (::rename(mTemp.c_str(), mPath.c_str()) != 0) fail("cannot rename the finished file", errno);
    mCommitted = true;
}

} // namespace vdbmesh
