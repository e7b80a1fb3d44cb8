/// @file ReadItk.cpp
/// @brief NIfTI, NRRD, MetaImage and DICOM series through ITK, read as float samples.
///
/// ITK gives each image an origin, a spacing and a direction-cosine matrix; physical point =
/// origin + Direction * diag(spacing) * index, in ITK's patient frame (LPS for NIfTI and
/// DICOM). All three go into the grid transform: an axis-aligned image gets a scale-translate
/// map, any other direction a full affine map, so world positions match ITK's exactly.
/// Compiled only when CMake finds ITK (VDBMESH_HAVE_ITK).
#include "vdbmesh/core/Error.h"
#include "vdbmesh/core/MemoryBudget.h"
#include "vdbmesh/inputs/ImageHeaders.h"
#include "vdbmesh/inputs/Readers.h"

#include <itkGDCMImageIO.h>
#include <itkGDCMSeriesFileNames.h>
#include <itkImage.h>
#include <itkImageFileReader.h>
#include <itkImageSeriesReader.h>

#include <openvdb/math/Mat4.h>
#include <openvdb/math/Transform.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <filesystem>
#include <sstream>

namespace vdbmesh {

namespace {

using ImageT = itk::Image<float, 3>;

/// ITK descriptions span several lines with the source location first; keep only the text.
std::string oneLine(const itk::ExceptionObject& e)
{
    std::string what = e.GetDescription();
    for (char& c : what)
        if (c == '\n' || c == '\r') c = ' ';
    while (!what.empty() && what.back() == ' ') what.pop_back();
    return what;
}

ImageT::Pointer readDicomSeries(const std::string& dir, const ReadOptions& options)
{
    auto names = itk::GDCMSeriesFileNames::New();
    names->SetUseSeriesDetails(true);
    names->SetDirectory(dir);
    const auto& uids = names->GetSeriesUIDs();
    if (uids.empty())
        throw InputError(dir, "directory holds no DICOM series (give a directory of DICOM "
                              "slices, or a volume file)");
    std::string uid;
    if (!options.grid.empty()) {
        for (const auto& u : uids)
            if (u == options.grid) uid = u;
        if (uid.empty())
            throw InputError(dir, "no DICOM series '" + options.grid + "' here");
    } else if (uids.size() == 1) {
        uid = uids.front();
    } else {
        std::string list;
        for (const auto& u : uids) list += (list.empty() ? "" : ", ") + u;
        throw InputError(dir, "holds " + std::to_string(uids.size()) +
                                  " DICOM series (choose one with grid=UID: " + list + ")");
    }
    auto reader = itk::ImageSeriesReader<ImageT>::New();
    reader->SetImageIO(itk::GDCMImageIO::New());
    reader->SetFileNames(names->GetFileNames(uid));
    reader->Update();
    return reader->GetOutput();
}

ImageT::Pointer readImageFile(const std::string& path)
{
    auto reader = itk::ImageFileReader<ImageT>::New();
    reader->SetFileName(path);
    reader->Update();
    return reader->GetOutput();
}

bool isIdentity(const ImageT::DirectionType& d)
{
    for (unsigned r = 0; r < 3; ++r)
        for (unsigned c = 0; c < 3; ++c)
            if (std::abs(d[r][c] - (r == c ? 1.0 : 0.0)) > 1e-9) return false;
    return true;
}

/// Grid index (0, 0, 0) is the first buffered sample, ITK index @a start.
openvdb::math::Transform::Ptr imageTransform(const ImageT& image, const ImageT::IndexType& start)
{
    const auto& spacing = image.GetSpacing();
    const auto& origin = image.GetOrigin();
    const auto& dir = image.GetDirection();
    Vec3 first;
    for (unsigned c = 0; c < 3; ++c) {
        first[c] = origin[c];
        for (unsigned r = 0; r < 3; ++r) first[c] += dir[c][r] * spacing[r] * double(start[r]);
    }
    if (isIdentity(dir))
        return internal::axisAlignedTransform(Vec3(spacing[0], spacing[1], spacing[2]), first);
    // OpenVDB multiplies row vectors: world = index * M, so M holds (D S) transposed and the
    // translation in its last row.
    openvdb::math::Mat4d m = openvdb::math::Mat4d::identity();
    for (unsigned r = 0; r < 3; ++r)
        for (unsigned c = 0; c < 3; ++c) m(r, c) = dir[c][r] * spacing[r];
    for (unsigned c = 0; c < 3; ++c) m(3, c) = first[c];
    return openvdb::math::Transform::createLinearTransform(m);
}

} // namespace

bool haveItk() { return true; }

Volume readItk(const std::string& path, const ReadOptions& options)
{
    // ITK trusts headers: it zero-fills truncated files and allocates whatever a header
    // claims. Check the header against the file, and its size against the budget, first.
    if (const auto header = checkImageFile(path)) {
        const std::uint64_t voxels = *header->voxelCount();
        // ITK's float buffer, its buffer of the file's own type when that differs, and the
        // sparse grid built from them.
        const std::uint64_t bytes = voxels * (4 + header->bytesPerSample) +
                                    estimateFloatGridBytes(voxels);
        MemoryBudget(options.memoryBudget ? options.memoryBudget : defaultMemoryBudget())
            .require(bytes, path, "reading its " + std::to_string(voxels) + " samples");
    }
    ImageT::Pointer image;
    try {
        image = std::filesystem::is_directory(path) ? readDicomSeries(path, options)
                                                    : readImageFile(path);
    } catch (const itk::ExceptionObject& e) {
        throw InputError(path, "ITK cannot read it: " + oneLine(e) +
                                   " (check that the file is complete and of this format)");
    } catch (const std::exception& e) {
        throw InputError(path, std::string("cannot read it: ") + e.what() +
                                   " (check that the file is complete and of this format)");
    }

    const auto region = image->GetBufferedRegion();
    const auto size = region.GetSize();
    std::array<int, 3> dims;
    for (unsigned a = 0; a < 3; ++a) {
        if (size[a] == 0 || size[a] > (1u << 30))
            throw InputError(path, "image size along axis " + std::to_string(a) + " is " +
                                       std::to_string(size[a]) + " (not a 3D volume)");
        dims[a] = int(size[a]);
    }
    for (unsigned a = 0; a < 3; ++a)
        if (!(image->GetSpacing()[a] > 0) || !std::isfinite(image->GetSpacing()[a]))
            throw InputError(path, "spacing along axis " + std::to_string(a) +
                                       " is not a positive number (fix the header)");

    const float* values = image->GetBufferPointer();
    const size_t slice = size_t(dims[0]) * size_t(dims[1]);
    const int slab = int(openvdb::FloatTree::LeafNodeType::DIM);
    internal::DenseToGrid builder(dims);
    for (int z0 = 0; z0 < dims[2]; z0 += slab) {
        const int nz = std::min(slab, dims[2] - z0);
        builder.addSlab(z0, nz, values + slice * size_t(z0));
    }
    builder.requireFinite(path, "fix the data");
    auto transform = imageTransform(*image, region.GetIndex());
    image = nullptr; // free the dense buffer before the grid is finished
    return internal::scanVolume(builder, options, transform, std::filesystem::path(path).filename().string(), path);
}

} // namespace vdbmesh
