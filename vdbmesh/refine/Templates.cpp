/// @file Templates.cpp
/// @brief Construction of the quad and hex refinement templates and of the hex conversion
/// table (see Templates.h and Refine.h).

#include "vdbmesh/refine/Templates.h"
#include "vdbmesh/refine/Refine.h"

#include "vdbmesh/core/ElementGeometry.h"

#include <algorithm>
#include <bitset>
#include <stdexcept>
#include <string>

namespace vdbmesh {

namespace {

constexpr std::uint8_t S = kTemplateScale;
/// The designs below are written in sixths of the cell (the 3-refinement lattice and the face
/// template's half height), then scaled to the template unit.
constexpr std::uint8_t D = 6;
constexpr std::uint8_t kPerSixth = S / D;
static_assert(S % D == 0, "the template unit must refine the sixths");

using SubHex = std::array<TemplateCoord3, 8>;
using SubQuad = std::array<TemplateCoord2, 4>;

const std::array<TemplateCoord3, 8> kHexCorners{{
    {0, 0, 0}, {S, 0, 0}, {S, S, 0}, {0, S, 0}, {0, 0, S}, {S, 0, S}, {S, S, S}, {0, S, S}}};
const std::array<TemplateCoord2, 4> kQuadCorners{{{0, 0}, {S, 0}, {S, S}, {0, S}}};

/// Axis-aligned sub-box [x0,x1] x [y0,y1] x [z0,z1] in canonical node order.
SubHex box(std::uint8_t x0, std::uint8_t y0, std::uint8_t z0, std::uint8_t x1, std::uint8_t y1,
           std::uint8_t z1)
{
    return {{{x0, y0, z0}, {x1, y0, z0}, {x1, y1, z0}, {x0, y1, z0},
             {x0, y0, z1}, {x1, y0, z1}, {x1, y1, z1}, {x0, y1, z1}}};
}

SubQuad square(std::uint8_t x0, std::uint8_t y0, std::uint8_t x1, std::uint8_t y1)
{
    return {{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}};
}

Vec3 toVec(const TemplateCoord3& c) { return Vec3(c[0], c[1], c[2]); }

/// Sum of the corner Jacobians: its sign tells the orientation of a (non-twisted) sub-hex.
double orientation(const SubHex& h)
{
    double sum = 0;
    for (int c = 0; c < 8; ++c) {
        const Vec3 x = toVec(h[c]);
        sum += tripleProduct(toVec(h[kHexCornerNeighbours[c][0]]) - x,
                             toVec(h[kHexCornerNeighbours[c][1]]) - x,
                             toVec(h[kHexCornerNeighbours[c][2]]) - x);
    }
    return sum;
}

double orientation(const SubQuad& q)
{
    double area2 = 0;
    for (int k = 0; k < 4; ++k) {
        const auto& a = q[k];
        const auto& b = q[(k + 1) % 4];
        area2 += double(a[0]) * b[1] - double(b[0]) * a[1];
    }
    return area2;
}

/// Mirror images have negative orientation; reordering the nodes as the mirror of the
/// reference cell restores it.
SubHex positive(SubHex h)
{
    if (orientation(h) < 0) h = {h[0], h[3], h[2], h[1], h[4], h[7], h[6], h[5]};
    return h;
}

SubQuad positive(SubQuad q)
{
    if (orientation(q) < 0) q = {q[0], q[3], q[2], q[1]};
    return q;
}

/// A symmetry of the cube: new coordinate k = old coordinate perm[k], mirrored if flip[k].
struct Symmetry3 {
    std::array<int, 3> perm;
    std::array<bool, 3> flip;
    TemplateCoord3 operator()(const TemplateCoord3& p) const
    {
        TemplateCoord3 r{};
        for (int k = 0; k < 3; ++k) {
            const std::uint8_t v = p[perm[k]];
            r[k] = flip[k] ? std::uint8_t(S - v) : v;
        }
        return r;
    }
};

struct Symmetry2 {
    bool swap;
    std::array<bool, 2> flip;
    TemplateCoord2 operator()(const TemplateCoord2& p) const
    {
        TemplateCoord2 r{swap ? p[1] : p[0], swap ? p[0] : p[1]};
        for (int k = 0; k < 2; ++k)
            if (flip[k]) r[k] = std::uint8_t(S - r[k]);
        return r;
    }
};

std::vector<Symmetry3> cubeSymmetries()
{
    std::vector<Symmetry3> result;
    std::array<int, 3> perm{0, 1, 2};
    do {
        for (int f = 0; f < 8; ++f)
            result.push_back({perm, {bool(f & 1), bool(f & 2), bool(f & 4)}});
    } while (std::next_permutation(perm.begin(), perm.end()));
    return result;
}

std::vector<Symmetry2> squareSymmetries()
{
    std::vector<Symmetry2> result;
    for (int s = 0; s < 2; ++s)
        for (int f = 0; f < 4; ++f) result.push_back({s == 1, {bool(f & 1), bool(f & 2)}});
    return result;
}

int hexCornerAt(const TemplateCoord3& p)
{
    for (int c = 0; c < 8; ++c)
        if (kHexCorners[c] == p) return c;
    return -1;
}

int quadCornerAt(const TemplateCoord2& p)
{
    for (int c = 0; c < 4; ++c)
        if (kQuadCorners[c] == p) return c;
    return -1;
}

template <typename Sym>
std::uint8_t mapHexPattern(std::uint8_t pattern, const Sym& g)
{
    std::uint8_t out = 0;
    for (int c = 0; c < 8; ++c)
        if (pattern & (1u << c)) out |= std::uint8_t(1u << hexCornerAt(g(kHexCorners[c])));
    return out;
}

std::uint8_t mapQuadPattern(std::uint8_t pattern, const Symmetry2& g)
{
    std::uint8_t out = 0;
    for (int c = 0; c < 4; ++c)
        if (pattern & (1u << c)) out |= std::uint8_t(1u << quadCornerAt(g(kQuadCorners[c])));
    return out;
}

// ---- Canonical designs --------------------------------------------------------------------

/// Corner 0 flagged: the small cube at the corner and three hexes, one per axis, filling the
/// rest; they meet on the planes x = y, y = z, z = x through the cube's diagonal. Every face
/// touching corner 0 shows the 2D one-corner template, the other three stay whole.
std::vector<SubHex> cornerTemplate()
{
    std::vector<SubHex> hexes{box(0, 0, 0, 2, 2, 2)};
    const SubHex alongX{{{2, 0, 0}, {D, 0, 0}, {D, D, 0}, {2, 2, 0},
                         {2, 0, 2}, {D, 0, D}, {D, D, D}, {2, 2, 2}}};
    // Cyclic permutations of the axes carry the x piece to the y and z pieces.
    const Symmetry3 cycle{{2, 0, 1}, {false, false, false}};
    SubHex h = alongX;
    for (int k = 0; k < 3; ++k) {
        hexes.push_back(positive(h));
        for (auto& p : h) p = cycle(p);
    }
    return hexes;
}

/// The upper four quads of the 2D two-adjacent-corner template (flagged edge at y = 0), in the
/// unit square: they take the three fine segments of the row y = 1/3 to the single top edge.
const std::array<SubQuad, 4> kEdgeTransition2D{{{{{0, 2}, {2, 2}, {2, 4}, {0, D}}},
                                                {{{2, 2}, {4, 2}, {4, 4}, {2, 4}}},
                                                {{{4, 2}, {D, 2}, {D, D}, {4, 4}}},
                                                {{{2, 4}, {4, 4}, {D, D}, {0, D}}}}};

/// Corners 0 and 1 flagged (edge along x at y = z = 0): three small cubes along the edge; the
/// rest is split by the plane y = z into two wedges, each the upper part of the 2D edge
/// template on its bottom face swept to the diagonal plane (z from 0 to y), mirrored for z.
std::vector<SubHex> edgeTemplate()
{
    std::vector<SubHex> hexes{box(0, 0, 0, 2, 2, 2), box(2, 0, 0, 4, 2, 2), box(4, 0, 0, D, 2, 2)};
    std::vector<SubHex> wedge;
    for (const SubQuad& q : kEdgeTransition2D) {
        SubHex h{};
        for (int k = 0; k < 4; ++k) {
            h[k] = {q[k][0], q[k][1], 0};
            h[k + 4] = {q[k][0], q[k][1], q[k][1]};
        }
        wedge.push_back(positive(h));
    }
    const Symmetry3 swapYZ{{0, 2, 1}, {false, false, false}};
    for (const SubHex& h : wedge) hexes.push_back(h);
    for (const SubHex& h : wedge) {
        SubHex m{};
        for (int k = 0; k < 8; ++k) m[k] = swapYZ(h[k]);
        hexes.push_back(positive(m));
    }
    return hexes;
}

/// Corners 0-3 flagged (face z = 0): a 3x3 layer of small cubes, then a transition layer in
/// two stages. Each column x in [i/3, (i+1)/3] takes its three fine squares to a strip across
/// y at z = 2/3 (the 2D edge template in the yz plane; the middle column's inner points sit at
/// z = 1/2 in the design, placed by faceTemplatePlaced); the middle strip then closes under the single top face, the side columns reach
/// the top edges directly. Each side face shows the 2D edge template, the top stays whole.
std::vector<SubHex> faceTemplate()
{
    std::vector<SubHex> hexes;
    for (std::uint8_t j = 0; j < 3; ++j)
        for (std::uint8_t i = 0; i < 3; ++i)
            hexes.push_back(box(2 * i, 2 * j, 0, 2 * i + 2, 2 * j + 2, 2));
    // Middle column: yz cross-section swept from x = 1/3 to x = 2/3.
    const std::array<SubQuad, 4> middle{{{{{0, 2}, {2, 2}, {2, 3}, {0, 4}}},
                                         {{{2, 2}, {4, 2}, {4, 3}, {2, 3}}},
                                         {{{4, 2}, {D, 2}, {D, 4}, {4, 3}}},
                                         {{{2, 3}, {4, 3}, {D, 4}, {0, 4}}}}};
    for (const SubQuad& q : middle) {
        SubHex h{};
        for (int k = 0; k < 4; ++k) {
            h[k] = {2, q[k][0], q[k][1]};
            h[k + 4] = {4, q[k][0], q[k][1]};
        }
        hexes.push_back(positive(h));
    }
    // Top: the middle strip at z = 2/3 to the whole top face.
    hexes.push_back({{{2, 0, 4}, {4, 0, 4}, {4, D, 4}, {2, D, 4},
                      {0, 0, D}, {D, 0, D}, {D, D, D}, {0, D, D}}});
    // Side column x in [0, 1/3]; the one at x in [2/3, 1] is its mirror image.
    const std::array<SubHex, 4> side{{
        {{{0, 0, 2}, {2, 0, 2}, {2, 2, 2}, {0, 2, 2}, {0, 0, D}, {2, 0, 4}, {2, 2, 3}, {0, 2, 4}}},
        {{{0, 2, 2}, {2, 2, 2}, {2, 4, 2}, {0, 4, 2}, {0, 2, 4}, {2, 2, 3}, {2, 4, 3}, {0, 4, 4}}},
        {{{0, 4, 2}, {2, 4, 2}, {2, D, 2}, {0, D, 2}, {0, 4, 4}, {2, 4, 3}, {2, D, 4}, {0, D, D}}},
        {{{0, 2, 4}, {2, 2, 3}, {2, 4, 3}, {0, 4, 4}, {0, 0, D}, {2, 0, 4}, {2, D, 4}, {0, D, D}}}}};
    for (const SubHex& h : side) hexes.push_back(positive(h));
    for (const SubHex& h : side) {
        SubHex m = h;
        for (auto& q : m) q[0] = std::uint8_t(D - q[0]); // mirror x
        hexes.push_back(positive(m));
    }
    return hexes;
}

std::vector<SubHex> fullTemplate()
{
    std::vector<SubHex> hexes;
    for (std::uint8_t k = 0; k < 3; ++k)
        for (std::uint8_t j = 0; j < 3; ++j)
            for (std::uint8_t i = 0; i < 3; ++i)
                hexes.push_back(box(2 * i, 2 * j, 2 * k, 2 * i + 2, 2 * j + 2, 2 * k + 2));
    return hexes;
}

/// The 2D templates for patterns 0, {0}, {0,1}, {0,2}, {0,1,2}, all.
std::vector<SubQuad> quadDesign(int kind)
{
    switch (kind) {
    case 0: return {square(0, 0, D, D)};
    case 1: // corner 0: split along the diagonal from (1/3,1/3) to the far corner
        return {square(0, 0, 2, 2), {{{2, 0}, {D, 0}, {D, D}, {2, 2}}},
                {{{0, 2}, {2, 2}, {D, D}, {0, D}}}};
    case 2: { // corners 0,1: fine row, then the transition to the top edge
        std::vector<SubQuad> q{square(0, 0, 2, 2), square(2, 0, 4, 2), square(4, 0, D, 2)};
        q.insert(q.end(), kEdgeTransition2D.begin(), kEdgeTransition2D.end());
        return q;
    }
    case 3: // corners 0,2: fine squares at both, the centre, two L-shapes split in two
        return {square(0, 0, 2, 2), square(4, 4, D, D), square(2, 2, 4, 4),
                {{{2, 0}, {D, 0}, {4, 2}, {2, 2}}}, {{{4, 2}, {D, 0}, {D, 4}, {4, 4}}},
                {{{0, 2}, {2, 2}, {2, 4}, {0, D}}}, {{{2, 4}, {4, 4}, {4, D}, {0, D}}}};
    case 4: // corners 0,1,2: six fine squares, the L around corner 3 in two
        return {square(0, 0, 2, 2), square(2, 0, 4, 2), square(4, 0, D, 2),
                square(4, 2, D, 4), square(4, 4, D, D), square(2, 2, 4, 4),
                {{{0, 2}, {2, 2}, {2, 4}, {0, D}}}, {{{2, 4}, {4, 4}, {4, D}, {0, D}}}};
    default: {
        std::vector<SubQuad> q;
        for (std::uint8_t j = 0; j < 3; ++j)
            for (std::uint8_t i = 0; i < 3; ++i) q.push_back(square(2 * i, 2 * j, 2 * i + 2, 2 * j + 2));
        return q;
    }
    }
}

/// A design (sub-hexes or sub-quads) in the template unit.
template <typename Sub>
std::vector<Sub> scaled(std::vector<Sub> subs)
{
    for (Sub& element : subs)
        for (auto& p : element)
            for (auto& c : p) c = std::uint8_t(c * kPerSixth);
    return subs;
}

/// Moves the points inside the cell (none lies on a face, so the neighbours' subdivisions do not
/// change) from the lattice to @a moves' places, in template units.
std::vector<SubHex> withInteriorPoints(std::vector<SubHex> subs,
                                       const std::vector<std::pair<TemplateCoord3, TemplateCoord3>>& moves)
{
    for (SubHex& h : subs)
        for (auto& p : h)
            for (const auto& [from, to] : moves)
                if (p == from) {
                    p = to;
                    break;
                }
    return subs;
}

/// The edge and face templates' interior points where the worst scaled Jacobian of their hexes
/// on the unit cube is largest with no condition number over 2.5 (the edge) or 3 (the face):
/// found by a numerical search over the positions with the templates' own symmetries kept
/// (mirror x, and y = z for the edge; mirror x and mirror y for the face), then rounded to
/// sixtieths. The lattice positions (thirds, the face's half height) gave 1/sqrt(6) = 0.408 for
/// the edge, 1/sqrt(10) = 0.316 for the face (condition 1.96 and 3.69); these give 0.477 and
/// 0.500 (condition 2.48 and 2.79). The corner template's 1/sqrt(3) is its best already: its
/// three hexes meet at the cube's diagonal.
std::vector<SubHex> edgeTemplatePlaced()
{
    return withInteriorPoints(scaled(edgeTemplate()), {{{20, 20, 20}, {14, 23, 23}},
                                                       {{40, 20, 20}, {46, 23, 23}},
                                                       {{20, 40, 40}, {22, 43, 43}},
                                                       {{40, 40, 40}, {38, 43, 43}}});
}
std::vector<SubHex> faceTemplatePlaced()
{
    return withInteriorPoints(scaled(faceTemplate()), {{{20, 20, 20}, {18, 20, 17}},
                                                       {{40, 20, 20}, {42, 20, 17}},
                                                       {{20, 40, 20}, {18, 40, 17}},
                                                       {{40, 40, 20}, {42, 40, 17}},
                                                       {{20, 20, 30}, {17, 20, 25}},
                                                       {{40, 20, 30}, {43, 20, 25}},
                                                       {{20, 40, 30}, {17, 40, 25}},
                                                       {{40, 40, 30}, {43, 40, 25}}});
}

// ---- Indexing ------------------------------------------------------------------------------

HexTemplate indexHexTemplate(const std::vector<SubHex>& subs)
{
    HexTemplate t;
    t.points.assign(kHexCorners.begin(), kHexCorners.end());
    std::vector<TemplateCoord3> extra;
    for (const SubHex& h : subs)
        for (const auto& p : h)
            if (hexCornerAt(p) < 0) extra.push_back(p);
    std::sort(extra.begin(), extra.end());
    extra.erase(std::unique(extra.begin(), extra.end()), extra.end());
    t.points.insert(t.points.end(), extra.begin(), extra.end());
    auto indexOf = [&](const TemplateCoord3& p) {
        const int c = hexCornerAt(p);
        if (c >= 0) return Index(c);
        return Index(8 + (std::lower_bound(extra.begin(), extra.end(), p) - extra.begin()));
    };
    for (const SubHex& h : subs) {
        Hex local{};
        for (int k = 0; k < 8; ++k) local[k] = indexOf(h[k]);
        t.hexes.push_back(local);
    }
    // Parent face f lies on the plane axis = value; a sub-face is on it if its 4 nodes are.
    const std::array<std::pair<int, int>, 6> planes{
        {{2, 0}, {2, S}, {1, 0}, {0, S}, {1, S}, {0, 0}}};
    for (int f = 0; f < 6; ++f)
        for (const Hex& h : t.hexes)
            for (const auto& face : kHexFaces) {
                bool on = true;
                for (int k : face) on = on && t.points[h[k]][planes[f].first] == planes[f].second;
                if (on) t.faces[f].push_back({h[face[0]], h[face[1]], h[face[2]], h[face[3]]});
            }
    return t;
}

QuadTemplate indexQuadTemplate(const std::vector<SubQuad>& subs)
{
    QuadTemplate t;
    t.points.assign(kQuadCorners.begin(), kQuadCorners.end());
    std::vector<TemplateCoord2> extra;
    for (const SubQuad& q : subs)
        for (const auto& p : q)
            if (quadCornerAt(p) < 0) extra.push_back(p);
    std::sort(extra.begin(), extra.end());
    extra.erase(std::unique(extra.begin(), extra.end()), extra.end());
    t.points.insert(t.points.end(), extra.begin(), extra.end());
    for (const SubQuad& q : subs) {
        Quad local{};
        for (int k = 0; k < 4; ++k) {
            const int c = quadCornerAt(q[k]);
            local[k] = c >= 0 ? Index(c)
                              : Index(4 + (std::lower_bound(extra.begin(), extra.end(), q[k]) -
                                           extra.begin()));
        }
        t.quads.push_back(local);
    }
    return t;
}

/// The strip faces of a face template (HexTemplate::stripFaces): the side faces (subdivided, not
/// the whole face opposite the refined one) holding a sub-face of the one sub-hex with four
/// parent corners.
std::uint8_t stripFacesOf(const HexTemplate& t)
{
    const auto top = std::find_if(t.hexes.begin(), t.hexes.end(), [](const Hex& h) {
        return std::count_if(h.begin(), h.end(), [](Index v) { return v < 8; }) == 4;
    });
    auto inTop = [&](Index v) { return std::find(top->begin(), top->end(), v) != top->end(); };
    std::uint8_t mask = 0;
    for (int f = 0; f < 6; ++f) {
        if (t.faces[f].size() < 2) continue; // the whole face opposite the refined one
        for (const Quad& q : t.faces[f])
            if (std::all_of(q.begin(), q.end(), inTop)) mask |= std::uint8_t(1u << f);
    }
    return mask;
}

/// A face template design turned a quarter about z, the normal of its refined face z = 0.
std::vector<SubHex> turnedAboutZ(std::vector<SubHex> subs)
{
    for (SubHex& h : subs)
        for (auto& p : h) p = {std::uint8_t(S - p[1]), p[0], p[2]};
    return subs;
}

struct HexTables {
    std::array<bool, 256> admissible{};
    std::array<HexTemplate, 256> templates, turned;
    std::array<std::uint8_t, 256> conversion{};

    HexTables()
    {
        const std::vector<Symmetry3> syms = cubeSymmetries();
        const std::array<std::pair<std::uint8_t, std::vector<SubHex>>, 5> designs{{
            {0x00, {box(0, 0, 0, S, S, S)}},
            {0x01, scaled(cornerTemplate())},
            {0x03, edgeTemplatePlaced()},
            {0x0F, faceTemplatePlaced()},
            {0xFF, scaled(fullTemplate())}}};
        for (const auto& [canonical, subs] : designs)
            for (const Symmetry3& g : syms) {
                const std::uint8_t p = mapHexPattern(canonical, g);
                if (admissible[p]) continue; // the first symmetry found is kept: deterministic
                admissible[p] = true;
                auto mappedBy = [&](const std::vector<SubHex>& design) {
                    std::vector<SubHex> mapped;
                    for (const SubHex& h : design) {
                        SubHex m{};
                        for (int k = 0; k < 8; ++k) m[k] = g(h[k]);
                        mapped.push_back(positive(m));
                    }
                    return indexHexTemplate(mapped);
                };
                templates[p] = mappedBy(subs);
                if (canonical == 0x0F) {
                    templates[p].stripFaces = stripFacesOf(templates[p]);
                    turned[p] = mappedBy(turnedAboutZ(subs));
                    turned[p].stripFaces = stripFacesOf(turned[p]);
                } else {
                    turned[p] = templates[p];
                }
            }
        // Admissible patterns are closed under intersection (two faces meet in an edge, two
        // edges in a corner), so each pattern has a unique smallest admissible superset.
        for (int p = 0; p < 256; ++p) {
            int best = 0xFF;
            for (int q = 0; q < 256; ++q)
                if (admissible[q] && (q & p) == p &&
                    std::bitset<8>(q).count() < std::bitset<8>(best).count())
                    best = q;
            conversion[p] = std::uint8_t(best);
        }
    }
};

struct QuadTables {
    std::array<QuadTemplate, 16> templates;
    QuadTables()
    {
        const std::array<std::uint8_t, 6> canonical{0x0, 0x1, 0x3, 0x5, 0x7, 0xF};
        std::array<bool, 16> done{};
        for (int kind = 0; kind < 6; ++kind) {
            const std::vector<SubQuad> subs = scaled(quadDesign(kind));
            for (const Symmetry2& g : squareSymmetries()) {
                const std::uint8_t p = mapQuadPattern(canonical[kind], g);
                if (done[p]) continue;
                done[p] = true;
                std::vector<SubQuad> mapped;
                for (const SubQuad& q : subs) {
                    SubQuad m{};
                    for (int k = 0; k < 4; ++k) m[k] = g(q[k]);
                    mapped.push_back(positive(m));
                }
                templates[p] = indexQuadTemplate(mapped);
            }
        }
    }
};

const HexTables& hexTables()
{
    static const HexTables tables;
    return tables;
}

const QuadTables& quadTables()
{
    static const QuadTables tables;
    return tables;
}

} // namespace

bool hexPatternAdmissible(std::uint8_t pattern) { return hexTables().admissible[pattern]; }

const HexTemplate& hexTemplate(std::uint8_t pattern)
{
    if (!hexTables().admissible[pattern])
        throw std::invalid_argument("hexTemplate: corner pattern " + std::to_string(pattern) +
                                    " has no template (convert it with hexConversionTable())");
    return hexTables().templates[pattern];
}

const HexTemplate& turnedHexTemplate(std::uint8_t pattern)
{
    hexTemplate(pattern); // throws for a pattern with no template
    return hexTables().turned[pattern];
}

const QuadTemplate& quadTemplate(std::uint8_t pattern)
{
    if (pattern > 15)
        throw std::invalid_argument("quadTemplate: corner pattern " + std::to_string(pattern) +
                                    " has more than 4 bits");
    return quadTables().templates[pattern];
}

const std::array<std::uint8_t, 256>& hexConversionTable() { return hexTables().conversion; }

const std::array<TemplateCoord3, 8>& hexCornerCoords() { return kHexCorners; }
const std::array<TemplateCoord2, 4>& quadCornerCoords() { return kQuadCorners; }

} // namespace vdbmesh
