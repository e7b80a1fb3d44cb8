/// @file Actions.h
/// @brief The one table of `vdbmesh` actions, from which parsing, -help and config files all
/// follow. Adding an action is one entry here and one handler in Tool.cpp (Tool checks at
/// start-up that every action in this table has a handler).
#pragma once

#include "Parser.h"

#include <string>

namespace vdbmesh {
namespace cli {

/// The version printed by -version and written into config files.
const std::string& toolVersion();

/// Every action of the vdbmesh command tool.
const ActionTable& actionTable();

} // namespace cli
} // namespace vdbmesh
