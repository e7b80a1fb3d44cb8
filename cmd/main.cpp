/// @file main.cpp
/// @brief Entry point of `vdbmesh`: parses the command line, answers -help / -version, checks
/// the pipeline, runs it, and turns every exception into one line on stderr and an exit code:
/// 0 success, 2 bad command line or bad input (UsageError, InputError), 1 anything else.
#include "Actions.h"
#include "Parser.h"
#include "Tool.h"

#include "vdbmesh/core/Error.h"
#include "vdbmesh/core/HeapTuning.h"

#include <openvdb/openvdb.h>

#include <exception>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <unistd.h>

namespace {

int fail(vdbmesh::cli::Tool* tool, const std::string& kind, const char* what, int code)
{
    // A run either completes or leaves no output behind (see Tool.h).
    if (tool) tool->removeWrittenFiles();
    std::cerr << "vdbmesh: " << kind << ": " << what << std::endl;
    return code;
}

} // namespace

int main(int argc, char** argv)
{
    using namespace vdbmesh::cli;
    vdbmesh::keepFreedHeapMapped();
    std::unique_ptr<Tool> tool;
    try {
        const std::vector<std::string> args(argv + 1, argv + argc);
        const std::vector<ParsedAction> pipeline = parseCommandLine(actionTable(), args);
        if (pipeline.empty()) {
            throw vdbmesh::UsageError("no action given (try: vdbmesh -help)");
        }
        // -help and -version answer and stop, whatever else the line holds.
        bool answered = false;
        for (const ParsedAction& action : pipeline) {
            if (action.name() == "help") {
                std::cout << formatHelp(actionTable(), action.getList("actions"), "vdbmesh",
                                        toolVersion());
                answered = true;
            } else if (action.name() == "version") {
                std::cout << "vdbmesh " << toolVersion() << " (OpenVDB "
                          << openvdb::getLibraryVersionString() << ")\n";
                answered = true;
            }
        }
        if (answered) return 0;

        openvdb::initialize();
        tool = std::make_unique<Tool>(pipeline, std::cout, std::cerr, isatty(STDERR_FILENO) == 1);
        tool->check();
        tool->run();
        std::cout.flush();
        return 0;
    } catch (const vdbmesh::UsageError& e) {
        return fail(tool.get(), "error", e.what(), 2);
    } catch (const vdbmesh::InputError& e) {
        return fail(tool.get(), "error", e.what(), 2);
    } catch (const std::exception& e) {
        return fail(tool.get(), "internal error", e.what(), 1);
    } catch (...) {
        return fail(tool.get(), "internal error", "unknown exception", 1);
    }
}
