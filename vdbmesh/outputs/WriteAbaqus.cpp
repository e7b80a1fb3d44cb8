/// @file WriteAbaqus.cpp
/// @brief Flat Abaqus input (.inp), as CalculiX reads it: nodes, one element block, and sets for
/// each boundary surface, ready to be *INCLUDEd by an analysis deck.
///
/// Hex mesh: `*NODE, NSET=NALL`, `*ELEMENT, TYPE=C3D8, ELSET=VOLUME` (C3D8's node order is ours),
/// then per boundary surface tag an `*NSET` of its nodes, one `*ELSET` per element face id
/// (<NAME>_S1 ... <NAME>_S6) and a `*SURFACE, TYPE=ELEMENT, NAME=<NAME>_<tag + 1>` made of them
/// (ISOSURFACE_1: deal.II reads the name's digits as the boundary id, so surfaceSetName leaves
/// out <NAME>'s own). The face id of each boundary quad is found by matching its sorted node ids
/// against the faces of every hex.
/// Quad mesh: `*ELEMENT, TYPE=S4, ELSET=SURFACE`, then per tag an `*NSET` and an `*ELSET`.
/// Node and element ids are 1-based; set lists hold at most 16 ids per line and stay well below
/// the 132 characters CalculiX reads per line.
#include "vdbmesh/outputs/Writers.h"

#include "vdbmesh/core/Error.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <set>
#include <unordered_map>

namespace vdbmesh {
namespace outputs {

namespace {

/// C3D8 faces S1..S6 (Abaqus numbering, here 0-based nodes).
constexpr std::array<std::array<int, 4>, 6> kAbaqusFaces{{
    {0, 1, 2, 3}, {4, 7, 6, 5}, {0, 4, 5, 1}, {1, 5, 6, 2}, {2, 6, 7, 3}, {3, 7, 4, 0}}};

/// Set names: letters, digits and '_', starting with a letter, upper case (Abaqus folds case),
/// unique within the file.
class Names {
public:
    explicit Names(std::initializer_list<const char*> reserved)
    {
        for (const char* r : reserved) mUsed.insert(r);
    }
    std::string make(const std::string& surface)
    {
        std::string base;
        for (unsigned char c : surface) base += std::isalnum(c) ? char(std::toupper(c)) : '_';
        if (base.empty() || !std::isalpha(static_cast<unsigned char>(base[0]))) base = "S_" + base;
        if (base.size() > 64) base.resize(64);
        std::string name = base;
        for (int k = 2; mUsed.count(name) || mUsed.count(name + "_S1"); ++k)
            name = base + "_" + std::to_string(k);
        mUsed.insert(name);
        for (int f = 1; f <= 6; ++f) mUsed.insert(name + "_S" + std::to_string(f));
        return name;
    }

private:
    std::set<std::string> mUsed;
};

/// The *SURFACE name of set name @a name with boundary id @a id: its letters and single
/// underscores, then _<id>. deal.II (GridIn::read_abaqus) reads all the digits of a surface's
/// name as its boundary id, so the name holds no other digits (ISOSURFACE__0_1, an interval's
/// isovalue -0.1, gives ISOSURFACE_1).
std::string surfaceSetName(const std::string& name, int id)
{
    std::string out;
    for (char c : name)
        if (!std::isdigit(static_cast<unsigned char>(c)) && !(c == '_' && (out.empty() || out.back() == '_')))
            out += c;
    while (!out.empty() && out.back() == '_') out.pop_back();
    return (out.empty() ? std::string("SURFACE") : out) + "_" + std::to_string(id);
}

/// Writes 1-based ids, at most 16 per line and at most ~120 characters per line (CalculiX
/// reads 132 characters of a line).
void writeIdList(std::ostream& os, const std::vector<size_t>& ids)
{
    size_t onLine = 0, chars = 0;
    for (size_t id : ids) {
        const std::string text = std::to_string(id);
        if (onLine == 16 || (onLine && chars + 2 + text.size() > 120)) {
            os << '\n';
            onLine = chars = 0;
        }
        if (onLine) {
            os << ", ";
            chars += 2;
        }
        os << text;
        chars += text.size();
        ++onLine;
    }
    if (onLine) os << '\n';
}

void writeNodes(std::ostream& os, const std::vector<Vec3>& points)
{
    os << "*NODE, NSET=NALL\n";
    for (size_t i = 0; i < points.size(); ++i) {
        putInt(os, i + 1);
        for (int k = 0; k < 3; ++k) {
            os << ", ";
            putFixedWidthNumber(os, points[i][k]);
        }
        os << '\n';
    }
}

template<size_t N>
void writeElements(std::ostream& os, const std::vector<std::array<Index, N>>& elements)
{
    for (size_t e = 0; e < elements.size(); ++e) {
        putInt(os, e + 1);
        for (Index v : elements[e]) {
            os << ", ";
            putInt(os, size_t(v) + 1);
        }
        os << '\n';
    }
}

/// Sorted 1-based node ids of all quads with @a quadIndices.
std::vector<size_t> nodesOf(const std::vector<Quad>& quads, const std::vector<size_t>& quadIndices)
{
    std::vector<size_t> ids;
    for (size_t q : quadIndices)
        for (Index v : quads[q]) ids.push_back(size_t(v) + 1);
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    return ids;
}

std::map<int, std::vector<size_t>> quadsByTag(const std::vector<int>& tags, size_t count)
{
    std::map<int, std::vector<size_t>> groups;
    for (size_t i = 0; i < count; ++i) groups[tagOf(tags, i)].push_back(i);
    return groups;
}

using FaceKey = std::array<Index, 4>;

struct FaceKeyHash {
    size_t operator()(const FaceKey& k) const
    {
        size_t h = 1469598103934665603ull;
        for (Index v : k) h = (h ^ v) * 1099511628211ull;
        return h;
    }
};

FaceKey sortedKey(FaceKey k)
{
    std::sort(k.begin(), k.end());
    return k;
}

/// Element id (1-based) and face id (1..6) of one boundary quad.
struct ElementFace {
    size_t element;
    int face;
};

/// Matches every boundary quad with the one hex face that has the same four nodes.
std::vector<ElementFace> boundaryFaces(const std::string& path, const HexMesh& mesh)
{
    std::unordered_map<FaceKey, ElementFace, FaceKeyHash> boundaryIndex;
    boundaryIndex.reserve(mesh.boundary.size() * 2);
    for (const Quad& q : mesh.boundary) boundaryIndex.emplace(sortedKey(q), ElementFace{0, 0});
    if (boundaryIndex.size() != mesh.boundary.size())
        throw InputError(path, "the same boundary quad is listed twice (nothing written)");
    // Only faces that are boundary quads are kept, so memory follows the boundary size.
    for (size_t h = 0; h < mesh.hexes.size(); ++h) {
        for (int f = 0; f < 6; ++f) {
            FaceKey key;
            for (int k = 0; k < 4; ++k) key[k] = mesh.hexes[h][kAbaqusFaces[f][k]];
            auto it = boundaryIndex.find(sortedKey(key));
            if (it == boundaryIndex.end()) continue;
            if (it->second.face != 0)
                throw InputError(path, "boundary quad is a face of hexes " +
                                           std::to_string(it->second.element) + " and " +
                                           std::to_string(h + 1) + ", so not on the boundary "
                                           "(nothing written)");
            it->second = ElementFace{h + 1, f + 1};
        }
    }
    std::vector<ElementFace> faces(mesh.boundary.size());
    for (size_t i = 0; i < mesh.boundary.size(); ++i) {
        faces[i] = boundaryIndex[sortedKey(mesh.boundary[i])];
        if (faces[i].face == 0)
            throw InputError(path, "boundary quad " + std::to_string(i) +
                                       " is not a face of any hex (nothing written)");
    }
    return faces;
}

} // namespace

void writeAbaqus(AtomicFile& file, const HexMesh& mesh)
{
    const std::vector<ElementFace> faces = boundaryFaces(file.path(), mesh);
    std::ostream& os = file.stream();
    os << "*HEADING\nvdbmesh hexahedral mesh: " << mesh.points.size() << " nodes, "
       << mesh.hexes.size() << " C3D8 elements, " << mesh.boundary.size() << " boundary faces\n";
    writeNodes(os, mesh.points);
    file.check();
    os << "*ELEMENT, TYPE=C3D8, ELSET=VOLUME\n";
    writeElements(os, mesh.hexes);
    file.check();

    Names names{"NALL", "VOLUME"};
    for (const auto& group : quadsByTag(mesh.boundaryTags, mesh.boundary.size())) {
        const std::string surface = surfaceName(mesh.surfaces, group.first);
        const std::string name = names.make(surface);
        os << "** boundary surface \"" << surface << "\" (tag " << group.first << ")\n";
        os << "*NSET, NSET=" << name << '\n';
        writeIdList(os, nodesOf(mesh.boundary, group.second));
        std::array<std::vector<size_t>, 7> byFace;
        for (size_t q : group.second) byFace[faces[q].face].push_back(faces[q].element);
        for (int f = 1; f <= 6; ++f) {
            if (byFace[f].empty()) continue;
            std::sort(byFace[f].begin(), byFace[f].end());
            os << "*ELSET, ELSET=" << name << "_S" << f << '\n';
            writeIdList(os, byFace[f]);
        }
        // Boundary id tag + 1, as the .msh's physical group and the .mesh's reference.
        os << "*SURFACE, TYPE=ELEMENT, NAME=" << surfaceSetName(name, group.first + 1) << '\n';
        for (int f = 1; f <= 6; ++f)
            if (!byFace[f].empty()) os << name << "_S" << f << ", S" << f << '\n';
        file.check();
    }
}

void writeAbaqus(AtomicFile& file, const QuadMesh& mesh)
{
    std::ostream& os = file.stream();
    os << "*HEADING\nvdbmesh quadrilateral surface: " << mesh.points.size() << " nodes, "
       << mesh.quads.size() << " S4 elements\n";
    writeNodes(os, mesh.points);
    file.check();
    os << "*ELEMENT, TYPE=S4, ELSET=SURFACE\n";
    writeElements(os, mesh.quads);
    file.check();

    Names names{"NALL", "SURFACE"};
    for (const auto& group : quadsByTag(mesh.tags, mesh.quads.size())) {
        const std::string surface = surfaceName(mesh.surfaces, group.first);
        const std::string name = names.make(surface);
        os << "** surface \"" << surface << "\" (tag " << group.first << ")\n";
        os << "*NSET, NSET=" << name << '\n';
        writeIdList(os, nodesOf(mesh.quads, group.second));
        os << "*ELSET, ELSET=" << name << '\n';
        std::vector<size_t> ids;
        for (size_t q : group.second) ids.push_back(q + 1);
        writeIdList(os, ids);
        file.check();
    }
}

} // namespace outputs
} // namespace vdbmesh
