/// @file DebianData.h
/// @brief Real test inputs from Debian packages, fetched at test time with `apt-get download`
/// into the build tree (never committed). A missing package is a test failure, not a skip.
#pragma once

#include <string>

namespace vdbmesh {
namespace test {

/// Path of @a file (a path inside the package, e.g. "usr/share/doc/x/y.stl") after extracting
/// Debian package @a package under VDBMESH_BINARY_DIR/test_data/<package>. Gzipped files
/// ("name.gz") are unpacked beside themselves when @a file names them without ".gz".
/// Throws std::runtime_error with the reason when the package or file cannot be had.
std::string debianFile(const std::string& package, const std::string& file);

/// Runs a shell command; returns its exit status (and its output in @a output when given).
int runCommand(const std::string& command, std::string* output = nullptr);

} // namespace test
} // namespace vdbmesh
