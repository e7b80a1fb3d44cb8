/// @file WriteMesh.h
/// @brief Writes a mesh to a file, the format chosen by the extension:
/// `.vtu` (VTK XML, binary appended, with data arrays), `.vtk` (legacy VTK), `.msh` (Gmsh 4.1,
/// physical groups for the volume and each boundary surface), `.inp` (flat Abaqus / CalculiX
/// input, C3D8 or S4, node and element sets for each boundary surface), `.mesh` (MEDIT),
/// `.exo` (Exodus II, when built with it), `.obj` and `.ply` (quad surfaces; a hex mesh writes
/// its boundary). Conversions from the canonical node order happen only inside each writer.
///
/// Each file is written to a temporary name in the target directory and renamed when complete,
/// so a failed run never leaves a half-written file under the final name.
/// Problems throw InputError(path, "what is wrong").
#pragma once

#include "vdbmesh/core/Mesh.h"

#include <string>
#include <vector>

namespace vdbmesh {

/// How to write where a format offers a choice.
struct WriteOptions {
    /// Legacy `.vtk` as ASCII instead of binary: deal.II's GridIn::read_vtk and MFEM read only
    /// ASCII legacy VTK. Other formats are unaffected (`.msh`, `.inp` and `.mesh` are text anyway).
    bool ascii = false;
};

void writeMesh(const std::string& path, const HexMesh& mesh, const WriteOptions& options = {});
void writeMesh(const std::string& path, const QuadMesh& mesh, const WriteOptions& options = {});

/// Extensions (with dot) that writeMesh accepts for hex / quad meshes in this build.
std::vector<std::string> writableExtensions(bool hex);

} // namespace vdbmesh
