/// @file Error.h
/// @brief Exceptions that carry the file and the problem; `cmd/` turns them into one line and
/// an exit code (2 for bad input or usage, 1 for internal errors).
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace vdbmesh {

/// Bad input: a file that cannot be read or makes no sense, an impossible option.
/// what() is the whole one-line message: "FILE: problem (what to do)".
class InputError : public std::runtime_error {
public:
    InputError(const std::string& file, const std::string& problem)
        : std::runtime_error(file.empty() ? problem : file + ": " + problem), mFile(file) {}
    const std::string& file() const { return mFile; }

private:
    std::string mFile;
};

/// A number as a message shows it, the way a user writes it (2, 1.5, 0.001): the stream's
/// default form, 6 significant digits.
inline std::string messageNumber(double x)
{
    std::ostringstream s;
    s << x;
    return s.str();
}

/// A wrong command line: unknown action or option, malformed value.
class UsageError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

} // namespace vdbmesh
