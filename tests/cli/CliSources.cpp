/// @file CliSources.cpp
/// @brief Compiles the library-independent part of the command tool (its grammar and action
/// table) into test_cli, so the parser is tested without the meshing library or the binary.
/// Test programs are made per folder from tests/<stage>/*.cpp, hence the include.
#include "../../cmd/Actions.cpp"
#include "../../cmd/Parser.cpp"
