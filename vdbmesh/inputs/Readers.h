/// @file Readers.h
/// @brief One reader per file format, behind readVolume(). Exposed so tests and tools can call
/// a format directly (e.g. a .vdb from any std::istream) and so every reader shares one way of
/// turning dense samples into a sparse grid.
///
/// Every reader throws InputError("FILE", "problem (what to do)").
#pragma once

#include "vdbmesh/inputs/ReadVolume.h"

#include <openvdb/openvdb.h>

#include <array>
#include <cstdint>
#include <istream>
#include <string>
#include <vector>

namespace vdbmesh {

/// Reads grid @a options.grid (default: the first float or double grid) from the .vdb file
/// @a path. Level sets get iso 0 and inside below; other scalar grids inside above and no iso.
Volume readVdbFile(const std::string& path, const ReadOptions& options);

/// Same as readVdbFile() for a .vdb byte stream (e.g. standard input); @a source names the
/// stream in messages.
Volume readVdbStream(std::istream& in, const std::string& source, const ReadOptions& options);

/// Reads raw samples: options.dims (required), type, endian, offset, spacing, origin.
Volume readRaw(const std::string& path, const ReadOptions& options);

/// Reads a closed triangle/polygon mesh (.obj .ply .stl .off) into a narrow-band level set.
Volume readTriangleMesh(const std::string& path, const ReadOptions& options);

/// Polygon soup as read from a mesh file, before it becomes a level set.
struct PolygonSoup {
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> triangles;
    std::vector<openvdb::Vec4I> quads;
    /// The file face (0-based, in file order) each triangle and each quad came from: an n-gon
    /// gives several triangles of one face, a degenerate face none. Lets messages name the
    /// file's faces; empty in a soup built by hand.
    std::vector<std::size_t> triangleFaces;
    std::vector<std::size_t> quadFaces;
};

/// Parses a mesh file by extension into triangles and quads (n-gons are fanned into
/// triangles), with indices validated and exactly coincident points welded.
PolygonSoup readPolygonSoup(const std::string& path);

/// Same as readPolygonSoup() for the bytes of a file already in memory; @a extension
/// (".obj" ".ply" ".stl" ".off") chooses the format and @a source names it in messages.
PolygonSoup parsePolygonSoup(const std::string& bytes, const std::string& extension,
                             const std::string& source);

/// Number of edges of @a soup not shared by exactly two faces (0 for a closed manifold mesh).
std::size_t countOpenEdges(const PolygonSoup& soup);

/// True when this build reads NIfTI / NRRD / MetaImage / DICOM (built with ITK).
bool haveItk();

/// Reads a NIfTI, NRRD or MetaImage file, or a DICOM series in a directory, through ITK.
/// Throws InputError saying so in a build without ITK.
Volume readItk(const std::string& path, const ReadOptions& options);

/// Lower-case extension of @a path including the dot, with ".gz" kept as part of a double
/// extension (".nii.gz").
std::string volumeExtension(const std::string& path);

namespace internal {

/// Collects a dense block of samples (x fastest, then y, then z), slab by slab along z, into a
/// sparse FloatGrid: every sample becomes an active voxel, constant 8^3 blocks become tiles and
/// tools::prune merges larger constant regions. Memory is one leaf set plus the slab the caller
/// holds, never a second dense copy.
class DenseToGrid {
public:
    explicit DenseToGrid(const std::array<int, 3>& dims);
    ~DenseToGrid();
    DenseToGrid(const DenseToGrid&) = delete;
    DenseToGrid& operator=(const DenseToGrid&) = delete;

    /// Adds slices [z0, z0 + nz) given as nx*ny*nz floats. z0 must be a multiple of 8 and nz
    /// 8 (or what is left at the end). Returns the linear index (x + nx*(y + ny*z)) of the
    /// first NaN or infinite sample of the slab, or -1 when all are finite (then they are
    /// kept). Once a slab had such samples, later slabs are only counted, not kept.
    std::int64_t addSlab(int z0, int nz, const float* values);

    /// NaN or infinite samples seen so far, and the linear index of the first (-1: none).
    std::uint64_t nonFiniteCount() const { return mNonFinite; }
    std::int64_t firstNonFinite() const { return mFirstNonFinite; }

    /// Throws InputError(@a source, "N samples are NaN or infinite, the first at x= y= z=
    /// (@a advice)") when any were seen.
    void requireFinite(const std::string& source, const std::string& advice) const;

    /// Smallest and largest sample seen so far.
    float minValue() const { return mMin; }
    float maxValue() const { return mMax; }

    /// Builds the grid. @a background is the value outside the sampled box.
    openvdb::FloatGrid::Ptr finish(float background);

private:
    std::array<int, 3> mDims;
    std::vector<openvdb::FloatTree::LeafNodeType*> mLeaves;
    std::vector<std::pair<openvdb::Coord, float>> mTiles; ///< constant leaf-sized blocks
    float mMin, mMax;
    std::uint64_t mNonFinite = 0;
    std::int64_t mFirstNonFinite = -1;
};

/// Background value that keeps the region outside a scanned box on the exterior side, so the
/// isosurface closes at the box boundary: the darkest sample for bright-inside scans.
float exteriorBackground(float minValue, float maxValue, Inside inside);

/// A scan's volume from its samples: @a builder's grid, with exteriorBackground outside the
/// sampled box, no grid class, @a transform and @a name; the isovalue, if any, from @a options.
Volume scanVolume(DenseToGrid& builder, const ReadOptions& options, openvdb::math::Transform::Ptr transform,
                  const std::string& name, const std::string& path);

/// Transform that puts index (i, j, k) at @a origin + (i, j, k) * @a spacing; isotropic
/// spacing gets the uniform map, which OpenVDB's level set tools require.
openvdb::math::Transform::Ptr axisAlignedTransform(const Vec3& spacing, const Vec3& origin);

} // namespace internal
} // namespace vdbmesh
