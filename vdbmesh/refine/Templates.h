/// @file Templates.h
/// @brief The refinement templates of METHOD.md section 3 in the element's parametric cell:
/// Schneiders-style 3-refinement templates for quads (all 16 corner patterns, "Method 3") and
/// hexes (the 28 admissible corner patterns: none, one corner, one edge, one face, all;
/// "Method 2"), and the table that converts any hex corner pattern to an admissible one.
///
/// Coordinates are integers in sixtieths of the unit cell (0..60, kTemplateScale): the
/// 3-refinement lattice {0, 1/3, 2/3, 1} is 0, 20, 40, 60. Every point on the cell's faces lies
/// on that lattice; the edge and face templates' points inside the cell sit where their hexes'
/// worst scaled Jacobian is largest (Templates.cpp: 0.477 and 0.500 on the unit cube, against
/// 0.408 and 0.316 at the lattice points and the face template's half height). Corner i of the unit hex / square is where the
/// canonical node i of vdbmesh/core/Mesh.h sits (hex: (0,0,0) (1,0,0) (1,1,0) (0,1,0), then the
/// same at z = 1; quad: (0,0) (1,0) (1,1) (0,1)).
///
/// Each template is designed once for one pattern (corner 0; corners 0-1; face 0-1-2-3) and
/// mapped to the others by the 48 symmetries of the cube (8 of the square). The subdivision a
/// template induces on any of its faces depends only on that face's four corner flags: it is
/// the 2D template of that pattern. So two elements sharing a face subdivide it identically,
/// and the edge rule (two points at 1/3 and 2/3 if both ends are flagged, one point at 1/3 from
/// the flagged end if one is) holds on every edge.
///
/// Element / new-vertex counts: quad 0: 1/0, 1: 3/3, 2 adjacent: 7/8, 2 opposite: 7/8,
/// 3: 8/10, 4: 9/12. Hex 0: 1/0, corner: 4/7, edge: 11/20, face: 22/40, all: 27/56.
///
/// The paper quotes 19 and 39 new vertices for the edge and face templates; ours have 20 and
/// 40, and so do the authors' own. Their LBIE-Mesher code (octree.cpp add_hexa_adaptive_2_2 /
/// _2_4 with the geoframe's AddVert_hexa_adaptive_2_2 / _2_4, e.g. in the transfix/volrover
/// repository) builds the edge template's 11 hexes on 28 distinct vertices: the 8 corners, 16
/// edge and face points created through the shared edge / face vertex tables, and 4 interior
/// points; the face template's 22 hexes use 48: 8 corners, 32 edge and face points, 8 interior.
/// The boundary part is forced, whatever the construction: the faces must be the 2D templates
/// of their corner patterns (2 adjacent, 1, 0 for the edge template: 8 + 8 + 3 + 3 points less
/// the 2 + 1 + 1 + 1 + 1 the faces share on their edges = 16; for the face template 12 on the
/// full face and 6 more on each side face less the 4 vertical edge points they share = 32),
/// so 19 / 39 are not the templates the authors implemented (a miscount in the text, as the
/// corner and full templates' 7 and 56 agree with the code). The interior points used here,
/// like theirs, keep every sub-hex convex-cornered.
///
/// Nor can an edge template of 11 valid hexes built as ours and theirs are have 19 (in thirds,
/// edge y = z = 0 refined). No hex holds two coplanar faces, so a hex holds at most one quad of
/// face y = 0 and one of z = 0; if only hexes at the edge hold one of each (as two adjacent
/// faces), the 14 boundary quads of those faces need 11 hexes at least, and 11 only as 3 cubes
/// along the edge (each holding its two small quads) and 8 "wing" hexes, one on each remaining
/// quad of those faces. (Not covered: a strongly bent hex holding a quad of each face as two
/// opposite faces. We found no valid template of that kind, and do not claim there is none:
/// scripts/template_counts searches every set of at most 3 interior points on the sixths of
/// the cell, for meshes of any number of hexes, and finds none; off that lattice it is open.)
/// A cube's two far corners (i, 1, 1) lie off the cube's faces (else a cube would hold a vertex
/// twice or two coplanar faces): 2 interior points. The wing hexes on the middle quads of the faces, over
/// x in [1, 2], each share a face with the middle cube, so both have the cube's edge
/// (1,1,1)-(2,1,1) in their top faces; no other of the 11 hexes reaches that edge, so the two
/// top faces are one, whose other two corners are new interior points too: 4 at least.
/// (Likewise the face template's centre hex over the first layer needs four new points above
/// the layer's four interior ones.)
#pragma once

#include "vdbmesh/core/Mesh.h"

#include <array>
#include <cstdint>
#include <vector>

namespace vdbmesh {

/// Subdivisions of the unit cell edge in template coordinates.
constexpr int kTemplateScale = 60;

/// A point of a hex template, in sixtieths of the unit cube.
using TemplateCoord3 = std::array<std::uint8_t, 3>;
/// A point of a quad template, in sixtieths of the unit square.
using TemplateCoord2 = std::array<std::uint8_t, 2>;

/// One hex template: its distinct points (the 8 corners first, in canonical order, then the
/// new ones sorted), its sub-hexes as indices into @c points (canonical node order, positive
/// orientation) and, for each face of the parent (kHexFaces order), the sub-hex faces lying on
/// it, outward, as indices into @c points.
struct HexTemplate {
    std::vector<TemplateCoord3> points;
    std::vector<Hex> hexes;
    std::array<std::vector<Quad>, 6> faces;
    /// Face templates only (else 0): bit f set for the two side faces (kHexFaces order) that the
    /// hex under the whole opposite face reaches with a face of its own, i.e. the faces its
    /// middle strip runs between. The other two side faces meet that hex in an edge only.
    std::uint8_t stripFaces = 0;
};

/// One quad template: distinct points (4 corners first) and counter-clockwise sub-quads.
struct QuadTemplate {
    std::vector<TemplateCoord2> points;
    std::vector<Quad> quads;
};

/// True for the hex corner patterns that have a template (bit i = corner i flagged): none, one
/// corner, the two corners of an edge, the four corners of a face, all eight.
bool hexPatternAdmissible(std::uint8_t pattern);

/// The template of an admissible hex pattern; throws std::invalid_argument for any other.
const HexTemplate& hexTemplate(std::uint8_t pattern);

/// hexTemplate() turned a quarter about the refined face's normal for a face pattern (its strip
/// faces become the other two side faces), the same template for every other pattern. Every
/// parent face is subdivided as by hexTemplate(), so either may sit beside any neighbour; a flat
/// front of face templates alternating the two reaches a better worst element after smoothing
/// (Refine.h).
const HexTemplate& turnedHexTemplate(std::uint8_t pattern);

/// The template of a quad corner pattern (bits 0-3; all 16 are admissible).
const QuadTemplate& quadTemplate(std::uint8_t pattern);

/// Local corner coordinates of the unit hex (0 or kTemplateScale), by canonical corner.
const std::array<TemplateCoord3, 8>& hexCornerCoords();

/// Local corner coordinates of the unit square, by canonical corner.
const std::array<TemplateCoord2, 4>& quadCornerCoords();

} // namespace vdbmesh
