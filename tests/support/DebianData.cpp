#include "support/DebianData.h"

#include <array>
#include <cstdio>
#include <stdexcept>
#include <sys/stat.h>
#include <sys/wait.h>

#ifndef VDBMESH_BINARY_DIR
#define VDBMESH_BINARY_DIR "."
#endif

namespace vdbmesh {
namespace test {

namespace {
bool exists(const std::string& path)
{
    struct stat st;
    return ::stat(path.c_str(), &st) == 0;
}
} // namespace

int runCommand(const std::string& command, std::string* output)
{
    FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
    if (!pipe) return -1;
    std::array<char, 4096> buffer;
    std::string text;
    size_t n;
    while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) text.append(buffer.data(), n);
    const int status = ::pclose(pipe);
    if (output) *output = text;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string debianFile(const std::string& package, const std::string& file)
{
    const std::string dir = std::string(VDBMESH_BINARY_DIR) + "/test_data/" + package;
    const std::string path = dir + "/" + file;
    if (exists(path)) return path;
    // flock serializes test programs that ctest runs in parallel.
    const std::string cmd = "mkdir -p '" + dir + "' && cd '" + dir + "' && flock '" + dir +
                            "/.lock' sh -c 'ls " + package + "_*.deb >/dev/null 2>&1 || apt-get download " +
                            package + "; dpkg-deb -x " + package + "_*.deb .'";
    std::string log;
    if (runCommand(cmd, &log) != 0)
        throw std::runtime_error("could not fetch Debian package " + package +
                                 " with apt-get download (needs the package archive): " + log);
    if (!exists(path) && exists(path + ".gz"))
        runCommand("gzip -dkf '" + path + ".gz'");
    if (!exists(path)) throw std::runtime_error(package + " does not contain " + file);
    return path;
}

} // namespace test
} // namespace vdbmesh
