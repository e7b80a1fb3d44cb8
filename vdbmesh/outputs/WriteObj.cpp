/// @file WriteObj.cpp
/// @brief Wavefront OBJ (.obj): vertices and quad faces (1-based, counter-clockwise = outward,
/// as OBJ expects), a group line `g <surface name>` wherever the
/// surface tag changes (faces stay in the mesh's order).
#include "vdbmesh/outputs/Writers.h"


namespace vdbmesh {
namespace outputs {

void writeObj(AtomicFile& file, const QuadMesh& mesh)
{
    std::ostream& os = file.stream();
    os << "# vdbmesh quadrilateral surface: " << mesh.points.size() << " vertices, "
       << mesh.quads.size() << " faces\n";
    for (const Vec3& p : mesh.points) {
        os << 'v';
        for (int k = 0; k < 3; ++k) {
            os << ' ';
            putNumber(os, p[k]);
        }
        os << '\n';
    }
    file.check();
    // A group line wherever the tag changes keeps the faces in the mesh's order.
    int current = -1;
    for (size_t q = 0; q < mesh.quads.size(); ++q) {
        const int tag = tagOf(mesh.tags, q);
        if (tag != current) {
            std::string name = surfaceName(mesh.surfaces, tag);
            for (char& c : name)
                if (c == ' ' || c == '\t') c = '_'; // a group name is one word
            os << "g " << name << '\n';
            current = tag;
        }
        os << 'f';
        for (Index v : mesh.quads[q]) {
            os << ' ';
            putInt(os, size_t(v) + 1);
        }
        os << '\n';
    }
}

} // namespace outputs
} // namespace vdbmesh
