/// @file ReadRaw.cpp
/// @brief Raw sample files: dims, sample type, byte order, header offset, spacing and origin
/// all come from the options. The file is read eight z-slices at a time, so memory is the
/// sparse grid plus one slab.
#include "vdbmesh/core/Error.h"
#include "vdbmesh/core/MemoryBudget.h"
#include "vdbmesh/inputs/Readers.h"


#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

namespace vdbmesh {

namespace {

enum class SampleType { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

struct TypeInfo {
    const char* name;
    SampleType type;
    size_t size;
};

constexpr TypeInfo kTypes[] = {
    {"int8", SampleType::Int8, 1},       {"uint8", SampleType::UInt8, 1},
    {"int16", SampleType::Int16, 2},     {"uint16", SampleType::UInt16, 2},
    {"int32", SampleType::Int32, 4},     {"uint32", SampleType::UInt32, 4},
    {"float32", SampleType::Float32, 4}, {"float64", SampleType::Float64, 8},
};

const TypeInfo& findType(const std::string& name, const std::string& path)
{
    for (const auto& t : kTypes)
        if (name == t.name) return t;
    throw InputError(path, "unknown sample type '" + name +
                               "' (use int8 uint8 int16 uint16 int32 uint32 float32 float64)");
}

bool hostIsLittleEndian()
{
    const std::uint16_t one = 1;
    unsigned char first;
    std::memcpy(&first, &one, 1);
    return first == 1;
}

/// Decodes one sample of @a size bytes at @a p, swapping bytes when the file's order differs.
template<typename T>
float decode(const unsigned char* p, bool swap)
{
    unsigned char bytes[sizeof(T)];
    for (size_t i = 0; i < sizeof(T); ++i) bytes[i] = swap ? p[sizeof(T) - 1 - i] : p[i];
    T value;
    std::memcpy(&value, bytes, sizeof(T));
    return float(value);
}

void decodeAll(SampleType type, const unsigned char* in, size_t count, bool swap, float* out)
{
    switch (type) {
    case SampleType::Int8:
        for (size_t i = 0; i < count; ++i) out[i] = decode<std::int8_t>(in + i, swap);
        break;
    case SampleType::UInt8:
        for (size_t i = 0; i < count; ++i) out[i] = decode<std::uint8_t>(in + i, swap);
        break;
    case SampleType::Int16:
        for (size_t i = 0; i < count; ++i) out[i] = decode<std::int16_t>(in + 2 * i, swap);
        break;
    case SampleType::UInt16:
        for (size_t i = 0; i < count; ++i) out[i] = decode<std::uint16_t>(in + 2 * i, swap);
        break;
    case SampleType::Int32:
        for (size_t i = 0; i < count; ++i) out[i] = decode<std::int32_t>(in + 4 * i, swap);
        break;
    case SampleType::UInt32:
        for (size_t i = 0; i < count; ++i) out[i] = decode<std::uint32_t>(in + 4 * i, swap);
        break;
    case SampleType::Float32:
        for (size_t i = 0; i < count; ++i) out[i] = decode<float>(in + 4 * i, swap);
        break;
    case SampleType::Float64:
        // Values beyond float range become infinite and are reported as bad samples.
        for (size_t i = 0; i < count; ++i) out[i] = decode<double>(in + 8 * i, swap);
        break;
    }
}

/// a * b, or false when it does not fit in 64 bits.
bool multiply(std::uint64_t a, std::uint64_t b, std::uint64_t& out)
{
    if (a != 0 && b > std::numeric_limits<std::uint64_t>::max() / a) return false;
    out = a * b;
    return true;
}

bool positiveFinite(const Vec3& v)
{
    for (int i = 0; i < 3; ++i)
        if (!std::isfinite(v[i]) || v[i] <= 0) return false;
    return true;
}

std::string formatDims(const std::array<int, 3>& d)
{
    return std::to_string(d[0]) + "," + std::to_string(d[1]) + "," + std::to_string(d[2]);
}

} // namespace

Volume readRaw(const std::string& path, const ReadOptions& options)
{
    if (!options.dims)
        throw InputError(path, "a raw volume needs its size (give dims=NX,NY,NZ, and type=, "
                               "endian=, offset= as needed)");
    const std::array<int, 3> dims = *options.dims;
    for (int d : dims)
        if (d <= 0)
            throw InputError(path, "dims=" + formatDims(dims) +
                                       " must be three positive numbers");
    // OpenVDB index coordinates are 32-bit; keep a margin for neighbour lookups.
    for (int d : dims)
        if (d > (1 << 30))
            throw InputError(path, "dims=" + formatDims(dims) + " is too large for a grid");
    const TypeInfo& type = findType(options.type, path);
    if (options.endian != "little" && options.endian != "big")
        throw InputError(path, "endian=" + options.endian + " is not little or big");
    const Vec3 spacing = options.spacing.value_or(Vec3(1.0));
    if (!positiveFinite(spacing))
        throw InputError(path, "spacing must be three positive numbers");
    const Vec3 origin = options.origin.value_or(Vec3(0.0));
    for (int i = 0; i < 3; ++i)
        if (!std::isfinite(origin[i])) throw InputError(path, "origin must be finite");

    // Check the size before allocating anything: products are overflow-checked.
    std::uint64_t samples = 0, bytes = 0, expected = 0;
    bool fits = multiply(std::uint64_t(dims[0]), std::uint64_t(dims[1]), samples) &&
                multiply(samples, std::uint64_t(dims[2]), samples) &&
                multiply(samples, type.size, bytes);
    expected = bytes + options.offset;
    fits = fits && expected >= bytes;
    if (!fits)
        throw InputError(path, "dims=" + formatDims(dims) + " with type=" + type.name +
                                   " overflows a 64-bit size (check dims)");
    std::error_code ec;
    const std::uint64_t actual = std::filesystem::file_size(path, ec);
    if (ec) throw InputError(path, "cannot read its size: " + ec.message());
    if (actual != expected) {
        std::ostringstream msg;
        msg << "has " << actual << " bytes but dims=" << formatDims(dims) << " type="
            << type.name << " offset=" << options.offset << " needs exactly " << expected
            << (actual < expected ? " (file truncated, or wrong dims/type/offset)"
                                  : " (wrong dims/type/offset, or a header to skip)");
        throw InputError(path, msg.str());
    }

    // Memory: one slab of file bytes and of floats, and the grid (every sample an active
    // voxel in the worst case of no constant 8^3 blocks).
    const std::uint64_t slabBytes =
        std::uint64_t(dims[0]) * std::uint64_t(dims[1]) * 8 * (type.size + 4);
    MemoryBudget(options.memoryBudget ? options.memoryBudget : defaultMemoryBudget())
        .require(slabBytes + estimateFloatGridBytes(samples), path,
                 "a grid of dims=" + formatDims(dims));

    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path, "cannot open it for reading (check permissions)");
    in.seekg(std::streamoff(options.offset));

    const bool swap = (options.endian == "little") != hostIsLittleEndian();
    const size_t slice = size_t(dims[0]) * size_t(dims[1]);
    const int slab = int(openvdb::FloatTree::LeafNodeType::DIM);
    std::vector<unsigned char> raw(slice * slab * type.size);
    std::vector<float> values(slice * slab);
    internal::DenseToGrid builder(dims);
    for (int z0 = 0; z0 < dims[2]; z0 += slab) {
        const int nz = std::min(slab, dims[2] - z0);
        const size_t count = slice * size_t(nz);
        if (!in.read(reinterpret_cast<char*>(raw.data()), std::streamsize(count * type.size)))
            throw InputError(path, "read failed at slice " + std::to_string(z0) +
                                       " (the file changed or is unreadable)");
        decodeAll(type.type, raw.data(), count, swap, values.data());
        builder.addSlab(z0, nz, values.data());
    }
    builder.requireFinite(path, "fix the data, or check type= and endian=");

    return internal::scanVolume(builder, options, internal::axisAlignedTransform(spacing, origin),
                                std::filesystem::path(path).stem().string(), path);
}

} // namespace vdbmesh
