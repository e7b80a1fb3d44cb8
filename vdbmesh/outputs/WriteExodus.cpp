/// @file WriteExodus.cpp
/// @brief Exodus II (.exo) through the Exodus C library (compiled only with VDBMESH_HAVE_EXODUS).
///
/// A hex mesh is one HEX8 element block (id 1, named "volume") and one side set per boundary
/// surface tag t (id t+1, named after the surface) listing, for every boundary quad, the hex it
/// bounds and the Exodus side number of that face. A quad mesh is one SHELL4 element block per
/// surface tag t (id t+1, named after the surface), its elements grouped block by block.
/// Exodus' HEX8 and SHELL4 node orders are ours (the VTK order); only the side numbers differ.
///
/// The library writes the file itself, so it writes into AtomicFile's temporary (the open but
/// still empty stream adds nothing) and AtomicFile renames it once ex_close has succeeded.
#include "vdbmesh/outputs/Writers.h"

#ifdef VDBMESH_HAVE_EXODUS

#include "vdbmesh/core/Error.h"

#include <exodusII.h>

#include <algorithm>
#include <climits>
#include <map>
#include <utility>

namespace vdbmesh {
namespace outputs {

namespace {

/// Exodus side number (1-based) of each face of kHexFaces (-z, +z, -y, +x, +y, -x). Exodus'
/// HEX8 sides, in its 1-based node numbers: 1 = (1,2,6,5) -y, 2 = (2,3,7,6) +x,
/// 3 = (3,4,8,7) +y, 4 = (1,5,8,4) -x, 5 = (1,4,3,2) -z, 6 = (5,6,7,8) +z.
constexpr int kExodusHexSide[6] = {5, 6, 1, 2, 3, 4};

/// Exodus stores names of at most this many characters unless told otherwise; longer names are
/// cut here rather than by the library, which would warn on stderr.
constexpr size_t kMaxName = MAX_NAME_LENGTH;

/// Owns an open Exodus file id and turns failing calls into InputError.
class ExodusFile {
public:
    explicit ExodusFile(const std::string& path) : mPath(path) {}
    ~ExodusFile()
    {
        if (mId >= 0) ex_close(mId);
    }
    ExodusFile(const ExodusFile&) = delete;
    ExodusFile& operator=(const ExodusFile&) = delete;

    void create(const std::string& temporary)
    {
        int computeWordSize = int(sizeof(double)), ioWordSize = int(sizeof(double));
        mId = ex_create(temporary.c_str(), EX_CLOBBER, &computeWordSize, &ioWordSize);
        if (mId < 0) fail("ex_create", mId);
    }

    int id() const { return mId; }

    /// Throws unless @a status (an Exodus return code) is success; warnings (> 0) are accepted.
    void check(int status, const char* call) const
    {
        if (status < 0) fail(call, status);
    }

    void close()
    {
        const int id = mId;
        mId = -1;
        check(ex_close(id), "ex_close");
    }

private:
    [[noreturn]] void fail(const char* call, int status) const
    {
        const char* message = nullptr;
        const char* function = nullptr;
        int code = 0;
        ex_get_err(&message, &function, &code);
        std::string detail = message && *message ? message : "error " + std::to_string(status);
        throw InputError(mPath, "cannot write Exodus II: " + std::string(call) + " failed: " +
                                    detail + " (check free disk space and permissions)");
    }

    std::string mPath;
    int mId = -1;
};

void checkFitsInt(const std::string& path, size_t count, const char* what)
{
    if (count > size_t(INT_MAX))
        throw InputError(path, "cannot write Exodus II: " + std::to_string(count) + " " + what +
                                   " exceed the 32-bit indices of this writer (use .vtu)");
}

/// Block or side set names in the (char*) array ex_put_names takes, cut to kMaxName.
class NameList {
public:
    void add(std::string name)
    {
        if (name.size() > kMaxName) name.resize(kMaxName);
        mNames.push_back(std::move(name));
    }
    char** data()
    {
        mPointers.clear();
        for (std::string& n : mNames) mPointers.push_back(n.data());
        return mPointers.data();
    }
    bool empty() const { return mNames.empty(); }

private:
    std::vector<std::string> mNames;
    std::vector<char*> mPointers;
};

void putCoordinates(ExodusFile& exo, const std::vector<Vec3>& points)
{
    std::vector<double> x(points.size()), y(points.size()), z(points.size());
    for (size_t i = 0; i < points.size(); ++i) {
        x[i] = points[i][0];
        y[i] = points[i][1];
        z[i] = points[i][2];
    }
    exo.check(ex_put_coord(exo.id(), x.data(), y.data(), z.data()), "ex_put_coord");
    char cx[] = "x", cy[] = "y", cz[] = "z";
    char* names[] = {cx, cy, cz};
    exo.check(ex_put_coord_names(exo.id(), names), "ex_put_coord_names");
}

/// 1-based node numbers of @a elements, flat, in Exodus order (= canonical order).
template<size_t N>
std::vector<int> connectivity(const std::vector<std::array<Index, N>>& elements,
    const std::vector<size_t>* subset)
{
    std::vector<int> conn;
    const size_t count = subset ? subset->size() : elements.size();
    conn.reserve(N * count);
    for (size_t e = 0; e < count; ++e)
        for (Index v : elements[subset ? (*subset)[e] : e]) conn.push_back(int(v) + 1);
    return conn;
}

using FaceKey = std::array<Index, 4>;

FaceKey faceKey(FaceKey q)
{
    std::sort(q.begin(), q.end());
    return q;
}

/// For every boundary quad, the 1-based hex it is a face of and the Exodus side number.
/// Throws when a boundary quad is no face of any hex (a side set could not name it).
void sidesOfBoundary(const std::string& path, const HexMesh& mesh, std::vector<int>& elements,
    std::vector<int>& sides)
{
    const size_t count = mesh.boundary.size();
    elements.assign(count, 0);
    sides.assign(count, 0);
    std::vector<std::pair<FaceKey, size_t>> keys(count);
    for (size_t b = 0; b < count; ++b) keys[b] = {faceKey(mesh.boundary[b]), b};
    std::sort(keys.begin(), keys.end());

    for (size_t h = 0; h < mesh.hexes.size(); ++h)
        for (int f = 0; f < 6; ++f) {
            FaceKey face;
            for (int c = 0; c < 4; ++c) face[c] = mesh.hexes[h][kHexFaces[f][c]];
            const FaceKey key = faceKey(face);
            auto it = std::lower_bound(keys.begin(), keys.end(), std::make_pair(key, size_t(0)));
            // The same quad listed twice goes to one face each, first come first served.
            for (; it != keys.end() && it->first == key; ++it)
                if (elements[it->second] == 0) {
                    elements[it->second] = int(h) + 1;
                    sides[it->second] = kExodusHexSide[f];
                    break;
                }
        }
    for (size_t b = 0; b < count; ++b)
        if (elements[b] == 0)
            throw InputError(path, "cannot write Exodus II: boundary quad " + std::to_string(b) +
                                       " is not a face of any hex, so no side set can hold it"
                                       " (nothing written)");
}

/// The indices 0..count-1 grouped by tag (ascending), keeping their order.
std::map<int, std::vector<size_t>> groupByTag(const std::vector<int>& tags, size_t count)
{
    std::map<int, std::vector<size_t>> groups;
    for (size_t i = 0; i < count; ++i) groups[tagOf(tags, i)].push_back(i);
    return groups;
}

} // namespace

void writeExodus(const std::string& path, const HexMesh& mesh)
{
    checkFitsInt(path, mesh.points.size(), "points");
    checkFitsInt(path, mesh.hexes.size() * 8, "hex node references");
    std::vector<int> sideElements, sideNumbers;
    sidesOfBoundary(path, mesh, sideElements, sideNumbers);
    const auto sets = groupByTag(mesh.boundaryTags, mesh.boundary.size());
    const bool haveHexes = !mesh.hexes.empty();

    AtomicFile file(path);
    ExodusFile exo(path); // declared after file: closed before the temporary is removed
    exo.create(file.temporaryPath());
    exo.check(ex_put_init(exo.id(), "vdbmesh hex mesh", 3, int64_t(mesh.points.size()),
                  int64_t(mesh.hexes.size()), haveHexes ? 1 : 0, 0, int64_t(sets.size())),
        "ex_put_init");
    putCoordinates(exo, mesh.points);

    if (haveHexes) {
        exo.check(ex_put_elem_block(exo.id(), 1, "HEX8", int64_t(mesh.hexes.size()), 8, 0),
            "ex_put_elem_block");
        NameList blockNames;
        blockNames.add("volume");
        exo.check(ex_put_names(exo.id(), EX_ELEM_BLOCK, blockNames.data()), "ex_put_names");
        const std::vector<int> conn = connectivity(mesh.hexes, nullptr);
        exo.check(ex_put_elem_conn(exo.id(), 1, conn.data()), "ex_put_elem_conn");
    }

    NameList setNames;
    for (const auto& set : sets) {
        const ex_entity_id id = set.first + 1;
        std::vector<int> elements, sides;
        for (size_t b : set.second) {
            elements.push_back(sideElements[b]);
            sides.push_back(sideNumbers[b]);
        }
        exo.check(ex_put_side_set_param(exo.id(), id, int64_t(elements.size()), 0),
            "ex_put_side_set_param");
        exo.check(ex_put_side_set(exo.id(), id, elements.data(), sides.data()), "ex_put_side_set");
        setNames.add(surfaceName(mesh.surfaces, set.first));
    }
    if (!setNames.empty())
        exo.check(ex_put_names(exo.id(), EX_SIDE_SET, setNames.data()), "ex_put_names");

    exo.close();
    file.commit();
}

void writeExodus(const std::string& path, const QuadMesh& mesh)
{
    checkFitsInt(path, mesh.points.size(), "points");
    checkFitsInt(path, mesh.quads.size() * 4, "quad node references");
    const auto blocks = groupByTag(mesh.tags, mesh.quads.size());

    AtomicFile file(path);
    ExodusFile exo(path);
    exo.create(file.temporaryPath());
    exo.check(ex_put_init(exo.id(), "vdbmesh quad surface", 3, int64_t(mesh.points.size()),
                  int64_t(mesh.quads.size()), int64_t(blocks.size()), 0, 0),
        "ex_put_init");
    putCoordinates(exo, mesh.points);

    // Define every block before writing any connectivity, so netCDF leaves define mode once.
    NameList blockNames;
    for (const auto& block : blocks) {
        exo.check(ex_put_elem_block(exo.id(), block.first + 1, "SHELL4",
                      int64_t(block.second.size()), 4, 0),
            "ex_put_elem_block");
        blockNames.add(surfaceName(mesh.surfaces, block.first));
    }
    if (!blockNames.empty())
        exo.check(ex_put_names(exo.id(), EX_ELEM_BLOCK, blockNames.data()), "ex_put_names");
    for (const auto& block : blocks) {
        const std::vector<int> conn = connectivity(mesh.quads, &block.second);
        exo.check(ex_put_elem_conn(exo.id(), block.first + 1, conn.data()), "ex_put_elem_conn");
    }

    exo.close();
    file.commit();
}

} // namespace outputs
} // namespace vdbmesh

#endif // VDBMESH_HAVE_EXODUS
