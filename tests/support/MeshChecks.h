/// @file MeshChecks.h
/// @brief Properties a finite-element mesh must have, checked independently of how it was made:
/// closed, consistently oriented 2-manifold surfaces, Euler characteristic per component,
/// conformity of hexes, enclosed volume, positive corner Jacobians.
#pragma once

#include "vdbmesh/core/Mesh.h"

#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace vdbmesh {
namespace test {

struct SurfaceCheck {
    bool closed = false;     ///< every edge shared by exactly two quads
    bool oriented = false;   ///< the two quads of each edge traverse it in opposite directions
    bool manifold = false;   ///< closed, oriented and every vertex's fan is a single disk
    size_t components = 0;
    std::vector<long> euler; ///< per component: V - E + F
    std::string problem;     ///< first problem found, for messages
};

/// An n x n x n block of unit cubes (points on the integer lattice, x fastest) with its
/// outward boundary quads, all tag 0.
HexMesh unitBlock(int n);

/// Checks a quad surface (only vertices used by quads count).
SurfaceCheck checkSurface(const std::vector<Quad>& quads);

struct HexCheck {
    bool conforming = false;    ///< every face shared by at most two hexes, interior ones opposite
    bool boundaryMatches = false; ///< the faces used once are exactly the boundary quads, same orientation
    size_t inverted = 0;        ///< hexes with a corner Jacobian <= 0
    std::string problem;
};

HexCheck checkHexes(const HexMesh& mesh);

/// Volume enclosed by an outward-oriented closed quad surface (divergence theorem, each quad
/// split into two triangles).
double enclosedVolume(const std::vector<Vec3>& points, const std::vector<Quad>& quads);

/// Mean and max |distance(x)| / @a unit over the vertices the quads use (e.g. a sample's exact
/// signed distance, in voxels).
std::pair<double, double> surfaceDistance(const std::vector<Vec3>& points, const std::vector<Quad>& quads,
                                          const std::function<double(const Vec3&)>& distance, double unit);

/// Sum of hex volumes (each hex split into tetrahedra along its diagonal).
double hexVolume(const HexMesh& mesh);

} // namespace test
} // namespace vdbmesh
