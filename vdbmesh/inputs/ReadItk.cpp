/// @file ReadItk.cpp
/// @brief NIfTI, NRRD, MetaImage and DICOM series through ITK, read as float samples.
///
/// ITK gives each image an origin, a spacing and a direction-cosine matrix; physical point =
/// origin + Direction * diag(spacing) * index, in ITK's patient frame (LPS for NIfTI and
/// DICOM). All three go into the grid transform: an axis-aligned image gets a scale-translate
/// map, any other direction a full affine map, so world positions match ITK's exactly.
/// Compiled only when CMake finds ITK (VDBMESH_HAVE_ITK).
#include "vdbmesh/core/Error.h"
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

/// ITK's NIfTI reader zero-fills a truncated uncompressed file without a word, so check the
/// size its header implies: vox_offset + (product of dims) * bitpix / 8. NIfTI-1 has a
/// 348-byte header (dims int16 at 40, bitpix at 72, vox_offset float at 108), NIfTI-2 a
/// 540-byte one (bitpix at 14, dims int64 at 16, vox_offset int64 at 168); either may be in
/// the other byte order.
void checkNiftiSize(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    char h[540] = {};
    in.read(h, sizeof h);
    const std::streamsize got = in.gcount();
    auto field = [&](size_t at, size_t n, bool swap) {
        std::array<unsigned char, 8> b{};
        for (size_t i = 0; i < n; ++i) b[i] = std::uint8_t(h[at + (swap ? n - 1 - i : i)]);
        return b;
    };
    auto i32 = [&](size_t at, bool swap) {
        std::int32_t v; std::memcpy(&v, field(at, 4, swap).data(), 4); return std::int64_t(v);
    };
    auto i16 = [&](size_t at, bool swap) {
        std::int16_t v; std::memcpy(&v, field(at, 2, swap).data(), 2); return std::int64_t(v);
    };
    auto i64 = [&](size_t at, bool swap) {
        std::int64_t v; std::memcpy(&v, field(at, 8, swap).data(), 8); return v;
    };
    auto f32 = [&](size_t at, bool swap) {
        float v; std::memcpy(&v, field(at, 4, swap).data(), 4); return double(v);
    };
    if (got < 348) throw InputError(path, "too short for a NIfTI header (file truncated?)");
    bool swap = false, two = false;
    if (i32(0, false) == 348) {
    } else if (i32(0, true) == 348) {
        swap = true;
    } else if (i32(0, false) == 540 || i32(0, true) == 540) {
        two = true;
        swap = i32(0, false) != 540;
        if (got < 540) throw InputError(path, "too short for a NIfTI-2 header (file truncated?)");
    } else {
        return; // not a NIfTI header we know: let ITK judge it
    }
    const std::int64_t ndim = two ? i64(16, swap) : i16(40, swap);
    const std::int64_t bitpix = two ? i16(14, swap) : i16(72, swap);
    const double offset = two ? double(i64(168, swap)) : f32(108, swap);
    if (ndim < 1 || ndim > 7 || bitpix <= 0 || !(offset >= 0)) return;
    double bytes = double(bitpix) / 8;
    for (std::int64_t d = 1; d <= ndim; ++d)
        bytes *= double(two ? i64(16 + 8 * size_t(d), swap) : i16(40 + 2 * size_t(d), swap));
    const double needed = std::max(offset, double(two ? 544 : 352)) + bytes;
    const double actual = double(std::filesystem::file_size(path));
    if (actual < needed) {
        std::ostringstream msg;
        msg << "has " << std::uint64_t(actual) << " bytes but its NIfTI header needs "
            << std::uint64_t(needed) << " (the file is truncated)";
        throw InputError(path, msg.str());
    }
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
    if (volumeExtension(path) == ".nii") checkNiftiSize(path);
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
        const std::int64_t bad = builder.addSlab(z0, nz, values + slice * size_t(z0));
        if (bad >= 0) {
            std::ostringstream msg;
            msg << "sample " << bad << " (x=" << bad % dims[0] << " y="
                << (bad / dims[0]) % dims[1] << " z=" << bad / (std::int64_t(slice))
                << ") is NaN or infinite (fix the data)";
            throw InputError(path, msg.str());
        }
    }
    auto transform = imageTransform(*image, region.GetIndex());
    image = nullptr; // free the dense buffer before the grid is finished
    const Inside inside = options.inside.value_or(Inside::Above);
    auto grid = builder.finish(
        internal::exteriorBackground(builder.minValue(), builder.maxValue(), inside));
    grid->setName(std::filesystem::path(path).filename().string());
    grid->setGridClass(openvdb::GRID_UNKNOWN);
    grid->setTransform(transform);

    Volume volume;
    volume.grid = grid;
    volume.iso = options.iso;
    volume.inside = inside;
    volume.source = path;
    volume.name = grid->getName();
    return volume;
}

} // namespace vdbmesh
