// Prints a digest (FNV-1a of the exact bits) of the contouring output for a fixed set of cases,
// so a speed change can be checked for bit-identical output against the code before it:
// run before and after, diff the two listings. Usage: contour_digest
#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/inputs/Samples.h"

#include <openvdb/tools/LevelSetSphere.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

using namespace vdbmesh;

namespace {

struct Digest {
    uint64_t h = 1469598103934665603ull;
    void bytes(const void* p, size_t n)
    {
        const unsigned char* c = static_cast<const unsigned char*>(p);
        for (size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 1099511628211ull;
    }
    template <typename T> void all(const std::vector<T>& v) { bytes(v.data(), v.size() * sizeof(T)); }
};

uint64_t arraysDigest(const std::vector<DataArray>& arrays)
{
    Digest d;
    for (const auto& a : arrays) d.all(a.values);
    return d.h;
}

/// Edges not shared by exactly two quads, and vertices whose quads form more than one fan
/// (non-manifold spots of a quad surface).
std::pair<size_t, size_t> nonManifold(const std::vector<Quad>& quads, size_t pointCount)
{
    std::map<std::pair<Index, Index>, std::vector<size_t>> edges;
    for (size_t q = 0; q < quads.size(); ++q)
        for (int k = 0; k < 4; ++k) {
            Index a = quads[q][k], b = quads[q][(k + 1) % 4];
            if (a > b) std::swap(a, b);
            edges[{a, b}].push_back(q);
        }
    size_t badEdges = 0;
    std::vector<size_t> parent(quads.size());
    for (size_t q = 0; q < quads.size(); ++q) parent[q] = q;
    std::function<size_t(size_t)> root = [&](size_t q) { return parent[q] == q ? q : parent[q] = root(parent[q]); };
    for (const auto& [e, list] : edges) {
        if (list.size() != 2) ++badEdges;
        for (size_t i = 1; i < list.size(); ++i) parent[root(list[i])] = root(list[0]);
    }
    // Fans around a vertex: its quads joined through edges at that vertex.
    std::vector<std::vector<size_t>> around(pointCount);
    for (size_t q = 0; q < quads.size(); ++q)
        for (Index v : quads[q]) around[v].push_back(q);
    size_t badVertices = 0;
    for (size_t v = 0; v < pointCount; ++v) {
        std::map<size_t, size_t> up;
        for (size_t q : around[v]) up[q] = q;
        std::function<size_t(size_t)> r = [&](size_t q) { return up[q] == q ? q : up[q] = r(up[q]); };
        for (size_t q : around[v])
            for (int k = 0; k < 4; ++k)
                if (quads[q][k] == v)
                    for (Index w : {quads[q][(k + 1) % 4], quads[q][(k + 3) % 4]}) {
                        const auto it = edges.find({std::min<Index>(v, w), std::max<Index>(v, w)});
                        for (size_t o : it->second) up[r(o)] = r(q);
                    }
        std::set<size_t> fans;
        for (size_t q : around[v]) fans.insert(r(q));
        if (fans.size() > 1) ++badVertices;
    }
    return {badEdges, badVertices};
}

/// One line per case: sizes, digests of points, elements, the surface (@a surfaceDigest: tags,
/// or boundary quads and tags) and point arrays, and the report's counts; non-manifold
/// surfaces (@a surface) are flagged first.
template <typename Elements>
void printDigest(const std::string& name, const char* kind, const std::vector<Vec3>& points,
                 const Elements& elements, const std::vector<Quad>& surface, const Digest& surfaceDigest,
                 const std::vector<DataArray>& pointData, const ContourReport& r)
{
    const auto bad = nonManifold(surface, points.size());
    if (bad.first || bad.second)
        std::printf("%s: %zu non-manifold surface edges, %zu non-manifold surface vertices\n", name.c_str(),
                    bad.first, bad.second);
    Digest p, e;
    p.all(points);
    e.all(elements);
    std::printf("%-26s %s %9zu points %9zu  P %016llx E %016llx S %016llx A %016llx  added %zu "
                "projected %zu kept %zu pulled %zu\n",
                name.c_str(), kind, elements.size(), points.size(), (unsigned long long)p.h,
                (unsigned long long)e.h, (unsigned long long)surfaceDigest.h,
                (unsigned long long)arraysDigest(pointData), r.addedPoints, r.projected,
                r.projectionKept, r.pulledToCenter);
}

void printQuads(const std::string& name, const Volume& v, const ContourOptions& o)
{
    ContourReport r;
    const QuadMesh m = contourQuads(v, o, &r);
    Digest t;
    t.all(m.tags);
    printDigest(name, "quads", m.points, m.quads, m.quads, t, m.pointData, r);
}

void printHexes(const std::string& name, const Volume& v, const ContourOptions& o)
{
    ContourReport r;
    HexMesh m;
    try {
        m = contourHexes(v, o, &r);
    } catch (const std::exception& e) {
        // A case the input cannot mesh (a shell thinner than the cells) digests as its message.
        std::printf("%-26s error: %s\n", name.c_str(), e.what());
        return;
    }
    Digest b;
    b.all(m.boundary);
    b.all(m.boundaryTags);
    printDigest(name, "hexes", m.points, m.hexes, m.boundary, b, m.pointData, r);
}

Volume sample(const std::string& name, double voxel)
{
    SampleParams p;
    p.voxel = voxel;
    return makeSample(name, p).volume;
}

/// A noisy field (deterministic): many edge and corner contacts for the repair to fix.
Volume noise()
{
    auto grid = openvdb::FloatGrid::create(1.0f);
    auto acc = grid->getAccessor();
    uint32_t state = 12345;
    for (int x = 0; x < 24; ++x)
        for (int y = 0; y < 24; ++y)
            for (int z = 0; z < 24; ++z) {
                state = state * 1664525u + 1013904223u;
                acc.setValue(openvdb::Coord(x, y, z), float(state >> 8) / float(1 << 24) * 2.0f - 0.7f);
            }
    return Volume{grid, 0.0, Inside::Below, "noise"};
}

} // namespace

int main()
{
    openvdb::initialize();
    const auto ball = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(60.0f, openvdb::Vec3f(0.3f), 1.0f, 3.0f);
    const Volume sphere{ball, 0.0, Inside::Below, "sphere"};
    ContourOptions o;
    for (int level = 0; level <= 2; ++level) {
        o.level = level;
        printQuads("vdb-sphere quad L" + std::to_string(level), sphere, o);
        printHexes("vdb-sphere hex L" + std::to_string(level), sphere, o);
    }
    for (const std::string name : {"torus", "box", "bubble"}) {
        const Volume v = sample(name, 0.04);
        for (int level = 0; level <= 1; ++level) {
            o = ContourOptions{};
            o.level = level;
            printQuads(name + " quad L" + std::to_string(level), v, o);
            printHexes(name + " hex L" + std::to_string(level), v, o);
        }
        o = ContourOptions{};
        o.project = false;
        printQuads(name + " quad noproject", v, o);
        o.iso = 0.02;
        printQuads(name + " quad iso", v, o);
    }
    const Volume box = sample("box", 0.1);
    o = ContourOptions{};
    o.region = Region::Exterior;
    printHexes("box exterior", box, o);
    o.level = 1;
    printHexes("box exterior L1", box, o);
    o = ContourOptions{};
    o.region = Region::Interval;
    o.iso2 = 0.1;
    printHexes("box interval", box, o);
    o.level = 1;
    printHexes("box interval L1", box, o);
    const Volume n = noise();
    for (int level = 0; level <= 1; ++level) {
        o = ContourOptions{};
        o.level = level;
        printQuads("noise quad L" + std::to_string(level), n, o);
        printHexes("noise hex L" + std::to_string(level), n, o);
    }
    return 0;
}
