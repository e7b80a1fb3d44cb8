/// @file Tool.h
/// @brief Runs a parsed `vdbmesh` pipeline on a stack of volumes and meshes.
///
/// The pipeline is first checked without doing any work (check()): every action sees a stack
/// of placeholders, so an impossible combination (-quad with no volume, -write with no mesh,
/// vdb=3 on a stack of one) is a UsageError before the first file is read or written.
/// run() then does the work. Files written by run() are remembered so that a failed run can
/// remove them (removeWrittenFiles()): a run either completes or leaves no output behind.
#pragma once

#include "Parser.h"

#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/refine/Adapt.h"
#include "vdbmesh/core/Mesh.h"
#include "vdbmesh/core/Volume.h"

#include <iosfwd>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace vdbmesh {
namespace cli {

class Tool {
public:
    /// @param pipeline    the parsed actions, in order
    /// @param out         where -print and -quality tables go (stdout)
    /// @param err         where notes, timings and progress go (stderr)
    /// @param progress    show progress lines (only when @a err is a terminal)
    Tool(std::vector<ParsedAction> pipeline, std::ostream& out, std::ostream& err, bool progress);

    /// Simulates the pipeline on placeholders; throws UsageError for impossible combinations.
    void check();
    /// Runs the pipeline. Throws UsageError, InputError, or anything the library throws.
    void run();

    /// Files this run has completed, in order.
    const std::vector<std::string>& writtenFiles() const { return mWritten; }
    /// Removes the files this run wrote (after a failure); returns how many were removed.
    size_t removeWrittenFiles();

private:
    /// A stack entry; in check() the data pointers stay null.
    struct VolumeItem {
        std::shared_ptr<Volume> volume;
        std::string label;
    };
    struct MeshItem {
        std::shared_ptr<QuadMesh> quad;
        std::shared_ptr<HexMesh> hex;
        bool isHex = false;
        bool buffered = false;             ///< has a buffer layer already
        std::shared_ptr<Volume> volume;    ///< the volume it was meshed from (for projection)
        ContourOptions options;            ///< and how
        std::string label;
    };
    using Handler = void (Tool::*)(const ParsedAction&);
    static const std::map<std::string, Handler>& handlers();

    void execute(bool dry);
    VolumeItem& volumeAt(const ParsedAction& a);
    MeshItem& meshAt(const ParsedAction& a);

    void doRead(const ParsedAction& a);
    void doSample(const ParsedAction& a);
    void doQuad(const ParsedAction& a);
    void doHex(const ParsedAction& a);
    void doQuality(const ParsedAction& a);
    void doWrite(const ParsedAction& a);
    void doPrint(const ParsedAction& a);
    void doVerbose(const ParsedAction& a);
    void doNothing(const ParsedAction& a);

    void writeConfig(const std::string& path);
    void reportContour(const ContourReport& report);
    void reportAdapt(const AdaptReport& report);
    void doSmooth(const ParsedAction& a);
    void pushMesh(const ParsedAction& a, const ContourOptions& options, bool hex);

    std::vector<ParsedAction> mPipeline;
    std::ostream& mOut;
    std::ostream& mErr;
    bool mProgress;
    bool mDry = false;
    bool mVerbose = false;
    std::vector<VolumeItem> mVolumes; ///< back() is the newest (age 0)
    std::vector<MeshItem> mMeshes;    ///< back() is the newest (age 0)
    std::vector<std::string> mWritten;
    size_t mStdinReads = 0;
    std::vector<std::string> mNotes;  ///< what the running action has to tell the user
};

} // namespace cli
} // namespace vdbmesh
