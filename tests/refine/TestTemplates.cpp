// The refinement templates on their own, in the unit square / cube: element and new-vertex
// counts per pattern class, positive corner Jacobians, preserved area / volume, conformity
// inside each template, each hex face equal to the quad template of its corner pattern (which
// is what makes neighbouring hexes agree), symmetry of the quad templates, and the exhaustive
// check of the hex conversion table.
#include "support/MeshChecks.h"
#include "vdbmesh/core/ElementGeometry.h"
#include "vdbmesh/quality/JacobianBound.h"
#include "vdbmesh/refine/Refine.h"
#include "vdbmesh/refine/Templates.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bitset>
#include <map>
#include <set>

using namespace vdbmesh;

namespace {

constexpr int S = kTemplateScale;

int bits(unsigned p) { return int(std::bitset<8>(p).count()); }

/// Quad corner pattern class: 0, 1, 2 adjacent ("2a"), 2 opposite ("2b"), 3, 4.
std::string quadClass(unsigned p)
{
    const int n = bits(p);
    if (n == 2) return (p == 0x5 || p == 0xA) ? "2b" : "2a";
    return std::to_string(n);
}

/// A cyclic sequence of points rotated to start at its smallest element (orientation kept).
template <typename P>
std::vector<P> normalizedCycle(std::vector<P> c)
{
    std::rotate(c.begin(), std::min_element(c.begin(), c.end()), c.end());
    return c;
}

HexMesh templateMesh(const HexTemplate& t)
{
    HexMesh m;
    for (const auto& p : t.points) m.points.push_back(Vec3(p[0], p[1], p[2]) / double(S));
    m.hexes = t.hexes;
    for (const auto& f : t.faces) m.boundary.insert(m.boundary.end(), f.begin(), f.end());
    m.boundaryTags.assign(m.boundary.size(), 0);
    return m;
}

/// Sub-quads of the quad template for @a pattern mapped onto the hex face with corners
/// @a corners (cyclic, counter-clockwise from outside), as normalized cycles of hex coords.
std::set<std::vector<TemplateCoord3>> mappedQuadTemplate(unsigned pattern,
                                                         const std::array<int, 4>& corners)
{
    const auto& hc = hexCornerCoords();
    const QuadTemplate& qt = quadTemplate(std::uint8_t(pattern));
    std::set<std::vector<TemplateCoord3>> result;
    for (const Quad& q : qt.quads) {
        std::vector<TemplateCoord3> cycle;
        for (Index i : q) {
            const int s = qt.points[i][0], t = qt.points[i][1];
            const int w[4] = {(S - s) * (S - t), s * (S - t), s * t, (S - s) * t};
            TemplateCoord3 p{};
            for (int k = 0; k < 3; ++k) {
                int v = 0;
                for (int c = 0; c < 4; ++c) v += w[c] * hc[corners[c]][k];
                p[k] = std::uint8_t(v / (S * S));
            }
            cycle.push_back(p);
        }
        result.insert(normalizedCycle(cycle));
    }
    return result;
}

} // namespace

TEST(QuadTemplates, CountsAndValidity)
{
    const std::map<std::string, std::pair<size_t, size_t>> expected{
        {"0", {1, 0}}, {"1", {3, 3}}, {"2a", {7, 8}}, {"2b", {7, 8}}, {"3", {8, 10}}, {"4", {9, 12}}};
    for (unsigned p = 0; p < 16; ++p) {
        const QuadTemplate& t = quadTemplate(std::uint8_t(p));
        const auto [elements, fresh] = expected.at(quadClass(p));
        EXPECT_EQ(t.quads.size(), elements) << "pattern " << p;
        EXPECT_EQ(t.points.size() - 4, fresh) << "pattern " << p;
        std::vector<Vec3> pts;
        for (const auto& c : t.points) pts.push_back(Vec3(c[0], c[1], 0) / double(S));
        double area = 0;
        std::map<std::pair<Index, Index>, int> directed;
        for (const Quad& q : t.quads) {
            EXPECT_GT(quadMinScaledCornerArea(q, Vec3(0, 0, 1), [&](Index i) { return pts[i]; }), 0.0)
                << "pattern " << p;
            for (int k = 0; k < 4; ++k) {
                area += pts[q[k]].x() * pts[q[(k + 1) % 4]].y() - pts[q[(k + 1) % 4]].x() * pts[q[k]].y();
                ++directed[{q[k], q[(k + 1) % 4]}];
            }
        }
        EXPECT_NEAR(area / 2, 1.0, 1e-12) << "pattern " << p;
        // Conforming inside: an edge used once lies on the square's border, others are
        // traversed once each way; the border points follow the edge rule.
        std::set<TemplateCoord2> border;
        for (const auto& [e, n] : directed) {
            EXPECT_EQ(n, 1);
            if (directed.count({e.second, e.first})) continue;
            const auto &a = t.points[e.first], &b = t.points[e.second];
            EXPECT_TRUE((a[0] == b[0] && (a[0] == 0 || a[0] == S)) || (a[1] == b[1] && (a[1] == 0 || a[1] == S)))
                << "pattern " << p << ": an open edge inside the square";
            border.insert(a);
            border.insert(b);
        }
        std::set<TemplateCoord2> rule;
        const auto& qc = quadCornerCoords();
        for (int c = 0; c < 4; ++c) {
            const int d = (c + 1) % 4;
            rule.insert(qc[c]);
            const bool fc = p & (1u << c), fd = p & (1u << d);
            auto at = [&](int third) { // third/3 of the way from c to d
                return TemplateCoord2{std::uint8_t(qc[c][0] + (qc[d][0] - qc[c][0]) * third / 3),
                                      std::uint8_t(qc[c][1] + (qc[d][1] - qc[c][1]) * third / 3)};
            };
            if (fc) rule.insert(at(1));
            if (fd) rule.insert(at(2));
        }
        EXPECT_EQ(border, rule) << "pattern " << p << ": border points break the edge rule";
    }
}

TEST(QuadTemplates, SymmetricUnderTheSquareSymmetries)
{
    // template(g(p)) == g(template(p)): the subdivision depends on the pattern only, not on
    // the corner a face's listing starts at or its direction (as two hexes see a shared face).
    const auto& qc = quadCornerCoords();
    for (unsigned p = 0; p < 16; ++p)
        for (int rot = 0; rot < 4; ++rot)
            for (int mirror = 0; mirror < 2; ++mirror) {
                std::array<int, 4> corners{}; // face corner k -> unit square corner
                for (int k = 0; k < 4; ++k) corners[k] = mirror ? (rot - k + 8) % 4 : (rot + k) % 4;
                unsigned image = 0;
                for (int k = 0; k < 4; ++k)
                    if (p & (1u << k)) image |= 1u << corners[k];
                std::set<std::set<TemplateCoord2>> direct, mapped;
                const QuadTemplate& ti = quadTemplate(std::uint8_t(image));
                for (const Quad& q : ti.quads) {
                    std::set<TemplateCoord2> s;
                    for (Index i : q) s.insert(ti.points[i]);
                    direct.insert(s);
                }
                const QuadTemplate& tp = quadTemplate(std::uint8_t(p));
                for (const Quad& q : tp.quads) {
                    std::set<TemplateCoord2> s;
                    for (Index i : q) {
                        const int u = tp.points[i][0], v = tp.points[i][1];
                        const int w[4] = {(S - u) * (S - v), u * (S - v), u * v, (S - u) * v};
                        int x = 0, y = 0;
                        for (int k = 0; k < 4; ++k) {
                            x += w[k] * qc[corners[k]][0];
                            y += w[k] * qc[corners[k]][1];
                        }
                        s.insert({std::uint8_t(x / (S * S)), std::uint8_t(y / (S * S))});
                    }
                    mapped.insert(s);
                }
                EXPECT_EQ(direct, mapped) << "pattern " << p << " rot " << rot << " mirror " << mirror;
            }
}

TEST(HexTemplates, CountsValidityVolumeAndFaces)
{
    // Classes by number of flagged corners (admissible: 0, corner, edge, face, all).
    // The paper's text gives 19 and 39 new vertices for the edge and face templates; the
    // authors' LBIE-Mesher code builds them on 20 and 40 (28 and 48 distinct vertices with
    // the corners, see Templates.h), as we do. The split below shows why 19 / 39 cannot hold
    // with these element counts and interiors: the faces alone, being the 2D templates of
    // their corner flags (which conformity with the neighbours demands), carry 16 and 32.
    const std::map<int, std::pair<size_t, size_t>> expected{
        {0, {1, 0}}, {1, {4, 7}}, {2, {11, 20}}, {4, {22, 40}}, {8, {27, 56}}};
    // New vertices on the cube's surface / strictly inside, per class.
    const std::map<int, std::pair<size_t, size_t>> split{
        {0, {0, 0}}, {1, {6, 1}}, {2, {16, 4}}, {4, {32, 8}}, {8, {48, 8}}};
    int admissible = 0;
    for (unsigned p = 0; p < 256; ++p) {
        if (!hexPatternAdmissible(std::uint8_t(p))) {
            EXPECT_THROW(hexTemplate(std::uint8_t(p)), std::invalid_argument);
            continue;
        }
        ++admissible;
        for (bool turn : {false, true}) {
            SCOPED_TRACE(turn ? "turned" : "as designed");
            const HexTemplate& t = turn ? turnedHexTemplate(std::uint8_t(p)) : hexTemplate(std::uint8_t(p));
            ASSERT_TRUE(expected.count(bits(p))) << "pattern " << p;
            EXPECT_EQ(t.hexes.size(), expected.at(bits(p)).first) << "pattern " << p;
            EXPECT_EQ(t.points.size() - 8, expected.at(bits(p)).second) << "pattern " << p;
            size_t onSurface = 0, inside = 0;
            for (size_t i = 8; i < t.points.size(); ++i) {
                const auto& c = t.points[i];
                const bool surface = std::any_of(c.begin(), c.end(), [](int v) { return v == 0 || v == S; });
                (surface ? onSurface : inside)++;
            }
            EXPECT_EQ(onSurface, split.at(bits(p)).first) << "pattern " << p;
            EXPECT_EQ(inside, split.at(bits(p)).second) << "pattern " << p;

            const HexMesh m = templateMesh(t);
            // Positive everywhere, and not poor: on the unit cube the worst corner of the
            // templates is 1/sqrt(3) (corner), 0.477 (edge) and 0.500 (face) with their interior
            // points placed (scripts/template_search.py); at the lattice points the edge and face
            // templates had 1/sqrt(6) = 0.408 and 1/sqrt(10) = 0.316.
            for (const Hex& h : m.hexes) {
                EXPECT_GT(hexMinScaledCornerJacobian(h, [&](Index i) { return m.points[i]; }), 0.47)
                    << "pattern " << p;
                // ... over the whole element, not only at its corners (JacobianBound.h).
                std::array<Vec3, 8> x;
                for (int k = 0; k < 8; ++k) x[k] = m.points[h[k]];
                EXPECT_EQ(hexJacobianBound(x).validity, HexValidity::Positive) << "pattern " << p;
            }
            EXPECT_NEAR(test::hexVolume(m), 1.0, 1e-12) << "pattern " << p;
            const test::HexCheck check = test::checkHexes(m);
            EXPECT_TRUE(check.conforming) << "pattern " << p << ": " << check.problem;
            EXPECT_TRUE(check.boundaryMatches) << "pattern " << p << ": " << check.problem;
            EXPECT_EQ(check.inverted, 0u);

            // Each face is exactly the quad template of its four corner flags.
            for (int f = 0; f < 6; ++f) {
                unsigned facePattern = 0;
                std::array<int, 4> corners{};
                for (int k = 0; k < 4; ++k) {
                    corners[k] = kHexFaces[f][k];
                    if (p & (1u << corners[k])) facePattern |= 1u << k;
                }
                std::set<std::vector<TemplateCoord3>> actual;
                for (const Quad& q : t.faces[f]) {
                    std::vector<TemplateCoord3> cycle;
                    for (Index i : q) cycle.push_back(t.points[i]);
                    actual.insert(normalizedCycle(cycle));
                }
                EXPECT_EQ(actual, mappedQuadTemplate(facePattern, corners))
                    << "pattern " << p << " face " << f;
                const std::string cls = quadClass(facePattern);
                EXPECT_TRUE(cls == "0" || cls == "1" || cls == "2a" || cls == "4")
                    << "pattern " << p << " face " << f << " shows pattern class " << cls;
            }
        }
    }
    EXPECT_EQ(admissible, 1 + 8 + 12 + 6 + 1);
}

// The face templates' strip faces: two opposite side faces as designed, the other two turned,
// so that alternating the two along a front puts every shared side face on the strip of one
// neighbour. The other templates have none and are not turned.
TEST(HexTemplates, TurnedFaceTemplatesSwapTheirStripFaces)
{
    for (unsigned p = 0; p < 256; ++p) {
        if (!hexPatternAdmissible(std::uint8_t(p))) continue;
        const HexTemplate& t = hexTemplate(std::uint8_t(p));
        const HexTemplate& turned = turnedHexTemplate(std::uint8_t(p));
        if (bits(p) != 4) {
            EXPECT_EQ(t.stripFaces, 0) << "pattern " << p;
            EXPECT_EQ(turned.hexes, t.hexes) << "pattern " << p;
            EXPECT_EQ(turned.points, t.points) << "pattern " << p;
            continue;
        }
        std::uint8_t sides = 0; // the faces with two flagged corners
        for (int f = 0; f < 6; ++f) {
            int flagged = 0;
            for (int c : kHexFaces[f]) flagged += (p >> c) & 1;
            if (flagged == 2) sides |= std::uint8_t(1u << f);
        }
        EXPECT_EQ(bits(t.stripFaces), 2) << "pattern " << p;
        EXPECT_EQ(bits(turned.stripFaces), 2) << "pattern " << p;
        EXPECT_EQ(t.stripFaces & turned.stripFaces, 0) << "pattern " << p;
        EXPECT_EQ(t.stripFaces | turned.stripFaces, sides) << "pattern " << p;
        EXPECT_NE(turned.hexes, t.hexes) << "pattern " << p;
        std::set<int> stripCorners; // opposite faces: 8 distinct corners
        for (int f = 0; f < 6; ++f)
            if ((t.stripFaces >> f) & 1) stripCorners.insert(kHexFaces[f].begin(), kHexFaces[f].end());
        EXPECT_EQ(stripCorners.size(), 8u) << "pattern " << p;
    }
}

TEST(HexConversionTable, SmallestAdmissibleSupersetOfEveryPattern)
{
    const auto& table = hexConversionTable();
    for (unsigned p = 0; p < 256; ++p) {
        const unsigned q = table[p];
        EXPECT_EQ(q & p, p) << "pattern " << p << " is not contained in its conversion";
        EXPECT_TRUE(hexPatternAdmissible(std::uint8_t(q))) << "pattern " << p;
        EXPECT_EQ(table[q], q) << "conversion of an admissible pattern changes it";
        if (hexPatternAdmissible(std::uint8_t(p))) {
            EXPECT_EQ(q, p);
        }
        for (unsigned r = 0; r < 256; ++r) {
            if (hexPatternAdmissible(std::uint8_t(r)) && (r & p) == p && r != q) {
                EXPECT_GT(bits(r), bits(q)) << "pattern " << p << ": " << r << " is as small as " << q;
            }
        }
    }
    // Spot checks: two opposite corners of a face -> that face; two opposite corners of the
    // cube -> everything; three corners of the bottom face -> the bottom face.
    EXPECT_EQ(table[0x05], 0x0F);
    EXPECT_EQ(table[0x41], 0xFF);
    EXPECT_EQ(table[0x07], 0x0F);
    EXPECT_EQ(table[0x11], 0x11); // corners 0 and 4: the edge 0-4
}
