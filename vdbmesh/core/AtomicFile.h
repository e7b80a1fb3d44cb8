/// @file AtomicFile.h
/// @brief A file that appears under its final name only once it is completely written.
///
/// The data goes to a uniquely named temporary file in the target directory (so the final
/// rename stays on one file system and is atomic); commit() checks every write and renames it.
/// If commit() is never reached (an exception, a failed write), the destructor removes the
/// temporary and any existing file under the final name is left untouched.
#pragma once

#include <fstream>
#include <string>

namespace vdbmesh {

class AtomicFile {
public:
    /// Creates the temporary file next to @a path.
    /// Throws InputError(path, ...) when the directory does not exist or is not writable.
    explicit AtomicFile(const std::string& path);
    ~AtomicFile();

    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    /// The binary output stream to write into.
    std::ostream& stream() { return mStream; }

    /// Throws InputError(path, "cannot write: <reason>") if the stream is in a failed state.
    /// Writers call it after large blocks so a full disk is reported where it happened.
    void check();

    /// Flushes, closes and renames the temporary onto the final path (replacing any old file).
    /// Throws InputError on any failure; the temporary is then removed.
    void commit();

    const std::string& path() const { return mPath; }
    const std::string& temporaryPath() const { return mTemp; }

private:
    [[noreturn]] void fail(const std::string& what, int err);

    std::string mPath;
    std::string mTemp;
    std::ofstream mStream;
    bool mCommitted = false;
};

} // namespace vdbmesh
