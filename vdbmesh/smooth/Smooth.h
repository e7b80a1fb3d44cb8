/// @file Smooth.h
/// @brief Quality improvement of hex and quad meshes (METHOD.md sections 5 and 6): a buffer
/// layer (pillowing) so no hex keeps two or more faces on the boundary, untangling of inverted
/// elements, and optimization of the worst corner quality per vertex, with boundary vertices
/// sliding on their surface, sharp-edge vertices on their edge and corners fixed.
///
/// Every move is local to one vertex, a line-searched gradient step (exact derivatives for hexes,
/// forward differences for quads) on a smooth energy of the incident corners, and is kept only
/// when that energy decreases, no
/// incident element inverts and the worst quality bound holds:
/// - untangling (squared hinge on the scaled Jacobians below 0.25): no incident element
///   inverts; feature vertices of inverted elements slide on their surface once the plain
///   passes stall, and boundary vertices leave it once those stall too; last, the vertices of
///   the inverted elements and their neighbours move freely on a squared hinge of the plain
///   Jacobians, convex in each vertex (so no vertex stalls in a local minimum); vertices that
///   left their surface are pulled back afterwards as far as no element inverts;
/// - shaping (sum of squared condition numbers, METHOD.md section 5 (b)): every incident
///   element stays above the mesh's worst scaled Jacobian at the start of the pass;
/// - worst-first (smooth minimum of scaled Jacobians and inverse condition numbers, section 6):
///   the smallest incident scaled Jacobian does not drop (the "smart" rule of section 5 (c));
///   only vertices with a corner under 0.85 or within 0.25 of the mesh's worst move (the
///   energy of the others is negligible, and they only wandered); where the gradient stalls under SmoothOptions::featureFloor, a pattern search (26
///   directions, a few step sizes) raises it where the worst corner is not smooth.
/// So the mesh's minimum scaled Jacobian never decreases; should the final measurement show
/// more inverted elements or a lower minimum than the input (which the local checks exclude),
/// the input points are restored and a note starting with "WARNING" says so, as does a note
/// on elements left inverted. Feature vertices of elements still
/// under SmoothOptions::featureFloor afterwards slide on their surface for more worst-first
/// passes (quality before creases on noisy scans; a CAD part meeting the floor keeps them).
/// Last, where a fan of boundary quads is too bent or folded for a good hex corner on it, or
/// for a good quad (a thin tip, a noisy fold), its vertices may leave the surface within SmoothOptions::surfaceTether
/// and come back as far as the quality allows. Then every boundary vertex still off its
/// surface settles toward it once more (the first settle, on the unsmoothed mesh, could take
/// many only part of the way), as far as no element drops under targetScaledJacobian (unless it
/// already was) or rises over targetCondition. Vertices are processed in colour
/// classes (greedy colouring in vertex order; no two vertices of one colour share an element),
/// each class in parallel, so results do not depend on the thread count.
///
/// On hex meshes, last: a hex valid at Verdict's 9 points can still fold between them (det J
/// <= 0 at an edge midpoint or a face centre, where a solver's quadrature points can land);
/// the whole-element Bernstein bound (vdbmesh/quality/JacobianBound.h) finds those, and their
/// vertices move until it shows them valid everywhere (FoldRepair.h), under the same floor.
///
/// Quality is measured as vdbmesh/quality does in its Verdict convention: a hex's scaled
/// Jacobian and Jacobian at its 8 corners and its centre, its condition number at the 8 corners;
/// a quad's corners signed by its centre normal.
#pragma once

#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/core/Mesh.h"
#include "vdbmesh/core/StageTimes.h"
#include "vdbmesh/core/SurfaceProjector.h"
#include "vdbmesh/core/Volume.h"

#include <functional>
#include <string>
#include <vector>

namespace vdbmesh {


/// A projector onto the bounding surfaces of the domain that contourHexes / contourQuads mesh
/// for @a volume and @a options (tag j = the j-th surface of that domain: the isosurface, the
/// second isovalue, the outer sphere). A few steps x <- x - g(x) grad g / |grad g|^2 on the
/// trilinear interpolant of the grid (exact for the sphere), each at most half a voxel long (a
/// scan's weak gradient made full steps jump across thin sheets); from beyond a level set's narrow
/// band (an interpolation stencil touching an inactive voxel), where the interpolant is flat,
/// it first searches its way to the band (up to 4 voxels per search, 3 searches; a coarse
/// level's vertex can lie half a cell off). Scans never search. The projector keeps the grid
/// alive (it holds the volume's grid pointer); it throws InputError for impossible options,
/// as makeDomain does. A tag outside the domain's surfaces returns the point unchanged.
SurfaceProjector isosurfaceProjector(const Volume& volume, const ContourOptions& options);

/// An upper bound on the distance (world units) from a point to surface @a tag of the same
/// domain: how far isosurfaceProjector moves it, if it gets onto the surface; or, on a grid and
/// where that is more than a tenth of a voxel (or did not reach it), the distance to the
/// nearest point where a voxel edge up to 6 voxels around crosses the surface (along an edge
/// the interpolant is linear: such a point is on it), if nearer. The projector follows the
/// gradient, which past a thin sheet of a scan can lead to a farther one, or nowhere beyond a
/// level set's band. Where neither finds the surface, the search's radius: a lower bound
/// there. Thread-safe. 0 for a tag outside the domain's surfaces.
SurfaceDistanceBound isosurfaceDistance(const Volume& volume, const ContourOptions& options);

struct BufferLayerOptions {
    /// The inner twin of a boundary vertex sits this fraction of the local element size (mean
    /// length of the boundary edges at the vertex) inside, along the inward vertex normal
    /// blended with the interior edges; where the boundary quads around the vertex disagree
    /// (a crease), along the direction that sees every quad corner best.
    double thickness = 0.4;
    /// Where a twin would make an element invalid (its scaled Jacobian at a corner or the
    /// centre at or below minValidCorner), its offset is halved; halfway it falls back to the
    /// plain inward direction at half the thickness, and is halved this many times more.
    int maxHalvings = 16;
    double minValidCorner = 1e-3;
};

struct BufferLayerReport {
    size_t twins = 0;        ///< boundary vertices that got an inner twin (= new vertices)
    size_t newHexes = 0;     ///< one per boundary quad
    size_t thinned = 0;      ///< twins whose offset had to be reduced to keep elements valid
    size_t invalid = 0;      ///< hexes left with a corner at or below minValidCorner
    std::vector<std::string> notes;
};

/// Inserts a buffer layer (pillowing, Mitchell & Tautges 1995): every boundary vertex v gets an
/// inner twin v' (moved inward along the vertex normal), every hex that used v uses v', and every
/// boundary quad (v1..v4) becomes the hex (v1'..v4', v1..v4) whose top face is that quad. The
/// boundary (vertices, quads, tags, surfaces) is unchanged, the mesh stays conforming, and no hex
/// has two or more faces on the boundary. Works for any number of boundary surfaces.
///
/// Point arrays are carried over, the twin taking its original's value, except "surface" (-1
/// for twins: they are interior) and "feature_rank" (0 for twins). Cell arrays are dropped
/// (they described the old hexes). Twin positions are checked: where an element would be
/// invalid, the twins' offsets are reduced (see BufferLayerOptions).
/// @param mesh  a hex mesh with outward boundary quads, each a face of exactly one hex
HexMesh insertBufferLayer(const HexMesh& mesh, const BufferLayerOptions& options = {},
                          BufferLayerReport* report = nullptr);

struct SmoothOptions {
    /// Shape passes at most: each moves every active vertex up to innerSteps gradient steps
    /// down the sum of squared condition numbers of its corners. A phase stops early when a
    /// pass moves nothing; after the first pass only vertices near a moved one are active.
    int iterations = 100;
    /// Worst-first passes at most, after the shape passes: the same steps on a smooth minimum
    /// of the incident corner qualities (see sharpness), which lifts the worst corners.
    int worstPasses = 10;
    /// The condition number the optimizer aims under: above it, a move must not increase the
    /// local worst condition number; below it, condition may trade for scaled Jacobian.
    double targetCondition = 3.0;
    /// The scaled Jacobian the optimizer aims at: the objective weighs a corner's condition
    /// number kappa as targetScaledJacobian * targetCondition / kappa next to its scaled
    /// Jacobian, so both targets weigh the same.
    double targetScaledJacobian = 0.6;
    bool untangle = true;      ///< remove inverted elements first (Laplacian, then the hinge energy)
    bool optimize = true;      ///< then maximize the worst incident corner quality per vertex
    int untanglePasses = 100;  ///< passes of the untangler at most
    /// Line-searched descent steps per vertex visit in the optimization passes. Each vertex's
    /// energy moves with its neighbours' moves, so one step and the next pass gain about what
    /// more steps in place would: on a 1.1M-hex adaptive mesh smoothing took 24 s with one step
    /// (100 shape passes at most) against 42 s with three (50), for the same worst element.
    int innerSteps = 1;
    int untangleSteps = 3;     ///< the same while untangling (a sliver's repair takes several)
    /// Sharpness of the smooth minimum the gradient follows: sum_k exp(-sharpness * q_k) over
    /// the incident corner qualities q_k. Larger follows the true worst more closely.
    double sharpness = 30.0;
    /// A vertex whose incident corners all have a scaled Jacobian above this and condition
    /// below skipCondition is left alone (the structured interior of a contoured mesh).
    double skipAbove = 0.98;
    double skipCondition = 1.05;
    /// A move shorter than this fraction of the local size is kept but does not count: it
    /// neither keeps a phase going nor wakes the neighbours for the next pass. (At 1e-3 nearly
    /// every vertex of a contoured mesh stayed active for all 50 shape passes.)
    double activeMove = 1e-2;
    bool moveBoundary = true;  ///< let boundary vertices slide on their surface (else fixed)
    /// Features give way below this: after the optimization, the sharp-edge and corner vertices
    /// of elements whose scaled Jacobian is still under it slide on their surface for further
    /// worst-first passes (0: features never move). The default is the CAD-part target. Weak
    /// features (a rank 2 or 3 vertex whose quads do not lie on that many flat sides: a thin,
    /// strongly curved part such as an ear tip, not a crease between faces) give way already
    /// under targetScaledJacobian.
    double featureFloor = 0.3;
    /// Where the boundary surface itself bounds the quality (a weak feature: a tip thinner than
    /// a few cells, a noisy fold of a scan, whose fan of boundary quads is too bent for any
    /// hex corner on it to be good), the surface gives way last: the boundary vertices of
    /// elements still under targetScaledJacobian that contain a weak feature vertex may leave
    /// their surface by up to this fraction of their local size (mean edge length) for more
    /// worst-first passes, and are then pulled back toward it as far as no element drops under
    /// targetScaledJacobian (or its quality then, if lower) or gets a condition number over
    /// targetCondition (or its own); up to 3 rounds while the mesh's worst rises. Under
    /// featureFloor, all boundary vertices of an element take part, sharp features too (a CAD
    /// part meeting the floor keeps its creases and corners on the surface). Quad surfaces too:
    /// a quad straddling a fold of a noisy scan's isosurface is bent across its diagonal
    /// wherever its corners sit on the surface. 0: no vertex leaves its surface. (1 was the
    /// default until the MRI scan's quads showed 2 better: min scaled Jacobian 0.234 -> 0.302,
    /// the hexes 0.300 -> 0.303, with the same mean distance to the surface.)
    double surfaceTether = 2.0;
    /// Last, the vertices around the worst element (interior ones, and those on their surface)
    /// move together, in at most this many patches (see WorstPatches.h): where the worst
    /// element's corners are tied with its neighbours', no move of one vertex lifts it. 0: none.
    int worstPatches = 100;
    /// Before the patches, on hex meshes: the elements under scaled Jacobian 0.65 (and a ring
    /// around) move together, in at most this many rounds (see WorstZone.h): an adaptive mesh's
    /// transition templates, tied along its refinement front, rise together; after the first
    /// round, only those near the zone's worst (ZoneOptions::band) unless a round stalls. 0: none.
    int zoneRounds = 10;
    /// The zone descends in blocks, cubes of this many mean edge lengths (a vertex whose
    /// elements reach past its cube waits for the next round, on a grid shifted by half a cube),
    /// the blocks at once, each kept or undone on its own worst. The million-hex ROI sphere's
    /// zone (122,770 vertices): one joint descent 18.6 s to 0.6036; cubes of 16 / 32 / 64 / 128
    /// edges 5.3 / 8.2 / 10.6 / 12.9 s to 0.571 / 0.576 / 0.599 / 0.6026 after the patches:
    /// the transition templates along the refinement front are tied over long distances.
    double zoneBlockEdges = 128.0;
};

struct SmoothReport {
    size_t invertedBefore = 0, invertedAfter = 0;              ///< elements with Jacobian <= 0
    /// Hexes valid at Verdict's points that fold inside (QualityReport::foldedInside, with the
    /// undecided ones): before the fold repair, after smoothing. 0 for quads.
    size_t foldedBefore = 0, foldedAfter = 0;
    double minScaledJacobianBefore = 0, minScaledJacobianAfter = 0; ///< Verdict convention
    double maxConditionBefore = 0, maxConditionAfter = 0;      ///< kMetricUndefined if inverted
    int untanglePasses = 0;    ///< untangling passes run
    int passes = 0;            ///< optimization passes run
    size_t moves = 0;          ///< vertex moves longer than activeMove (all passes)
    size_t tethered = 0;       ///< boundary vertices let off their surface (surfaceTether)
    size_t zoneBlocks = 0;     ///< blocks the worst zone moved, over all its rounds (hexes)
    std::vector<std::string> notes;
    StageTimes times;          ///< seconds per phase (measuring, untangling, shaping, ...)
};

/// Untangles and optimizes a hex mesh in place (see the file comment). Boundary vertices (those
/// of the boundary quads) slide on surface `boundaryTags` of their quads through @a project:
/// "feature_rank" 1 (or no such array) in the tangent plane, 2 along the line of the
/// neighbouring feature vertices, 3 fixed; a vertex on quads of two surfaces is fixed. Topology,
/// boundary and arrays are unchanged; only points move.
/// @param project  may be empty (boundary vertices then stay fixed)
void smoothHexMesh(HexMesh& mesh, const SurfaceProjector& project, const SmoothOptions& options = {},
                   SmoothReport* report = nullptr);

/// Whether smoothHexMeshWithLayer inserts a buffer layer first.
enum class BufferChoice {
    Off,
    On,
    /// With the layer; where that mesh is not valid everywhere (an inverted or folded hex) or
    /// stays under SmoothOptions::targetScaledJacobian, the input is smoothed without the layer
    /// too and the better of the two stays: fewer inverted hexes, then fewer folded, then the
    /// higher worst scaled Jacobian. (A valid layered mesh less than 0.05 under the target is
    /// compared only where the input as it came scores at least as well: see
    /// SmoothWithLayer.cpp.) The layer lifts a smooth shape's boundary hexes (sphere
    /// 0.41 -> 0.76, CAD part 0.30 -> 0.74); a coarse level of a noisy scan has boundary quads
    /// bent too much for a thin layer under them (MRI level 1: 0.316 with, 0.417 without;
    /// adaptive MRI: 11 hexes folded inside with, none and 0.312 without), and a box's grid
    /// needs none (0.577 with, 1 without).
    Auto
};

struct LayeredSmoothReport {
    bool layered = false;      ///< the kept mesh has the buffer layer
    bool comparedBoth = false; ///< Auto smoothed without the layer too
    BufferLayerReport layer;   ///< of the layer inserted (if any)
    SmoothReport smooth;       ///< of the kept mesh
    SmoothReport other;        ///< Auto, both smoothed: of the mesh not kept
    /// Auto, the layered mesh under the target but not smoothed without the layer: why.
    std::string decision;

    /// Auto, both smoothed: the reports of the mesh with and without the layer.
    const SmoothReport& withLayer() const { return layered ? smooth : other; }
    const SmoothReport& withoutLayer() const { return layered ? other : smooth; }
};

/// A buffer layer (insertBufferLayer, by @a choice) and smoothHexMesh, in place. The report's
/// times have the layer's, then the smoother's phases (and, where Auto smoothed twice, the
/// second smoothing's whole time).
void smoothHexMeshWithLayer(HexMesh& mesh, const SurfaceProjector& project, BufferChoice choice,
                            const SmoothOptions& options = {}, LayeredSmoothReport* report = nullptr);

/// The same for a quad surface: every vertex slides on surface `tags` of its quads.
void smoothQuadMesh(QuadMesh& mesh, const SurfaceProjector& project, const SmoothOptions& options = {},
                    SmoothReport* report = nullptr);

} // namespace vdbmesh
