/// @file JacobianBound.h
/// @brief Whether a hex is valid everywhere inside, not only at the points a metric samples.
///
/// The Jacobian determinant of a trilinear hex, det[x_u, x_v, x_w] over the unit cube, is a
/// polynomial of degree 2 in each of u, v, w: 27 coefficients in the tensor Bernstein basis
/// bound it (it lies between their min and max, and the 8 corner coefficients are its corner
/// values, Verdict's corner Jacobians). Verdict's 8 corners and centre can all be positive
/// while an edge midpoint or a face centre is negative, a fold a solver's quadrature points
/// can land in; this bound (the approach of Johnen, Remacle & Geuzaine 2013, behind Gmsh's
/// AnalyseMeshQuality) sees it. Where the coefficients straddle 0, the cube is split in 8
/// (de Casteljau at 1/2 per axis), whose coefficients are tighter, down to a depth limit.
#pragma once

#include "vdbmesh/core/Mesh.h"

#include <array>

namespace vdbmesh {

enum class HexValidity {
    Positive,  ///< det J > 0 everywhere in the element (every coefficient of a cover positive)
    Negative,  ///< det J <= 0 at some point (a corner coefficient, which is a value, is)
    Undecided  ///< neither shown within the depth limit (det J is within rounding of 0 somewhere)
};

struct HexJacobianBound {
    HexValidity validity = HexValidity::Positive;
    /// A lower bound on det J over the element: the smallest coefficient of the pieces the
    /// subdivision ended on (for a Negative element, of the pieces seen until it stopped).
    double lower = 0;
    /// The smallest value of det J found at a point, and that point (u, v, w) in the unit cube
    /// (corner 0 at (0,0,0), corner 6 at (1,1,1), the VTK order).
    double sampled = 0;
    Vec3 at{0.0};
};

/// The bound for the hex with points @a x (VTK order), splitting pieces whose coefficients
/// straddle 0 down to @a maxDepth levels (each level halves the piece per axis).
HexJacobianBound hexJacobianBound(const std::array<Vec3, 8>& x, int maxDepth = 6);

/// The least Bernstein coefficient of det J over the 8^depth pieces of the unit cube split
/// @a depth times: a lower bound on det J over the element that tightens with depth (by a
/// quarter per level, the pieces' coefficients converging quadratically to the values).
double hexJacobianLowerBound(const std::array<Vec3, 8>& x, int depth);

/// hexJacobianLowerBound(x, depth) over the product of the hex's mean edge lengths along u, v
/// and w: a lower bound of a scaled Jacobian over the whole element (1 for a box), -1 for a hex
/// with an axis of zero length.
double hexScaledJacobianLowerBound(const std::array<Vec3, 8>& x, int depth);

/// det J of the trilinear hex @a x at (u, v, w) in the unit cube: the exact value the bound
/// bounds (at a corner, that corner's Jacobian).
double hexJacobianAt(const std::array<Vec3, 8>& x, const Vec3& uvw);

/// The Bernstein coefficients of det J, b[i][j][k] for u, v, w degrees i, j, k (0..2) stored at
/// 9 i + 3 j + k: the 27 values at the lattice u, v, w in {0, 1/2, 1}, each line converted by
/// b1 = 2 f(1/2) - (f(0) + f(1)) / 2.
std::array<double, 27> hexJacobianCoefficients(const std::array<Vec3, 8>& x);

} // namespace vdbmesh
