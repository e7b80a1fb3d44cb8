/// @file FileNames.h
/// @brief A path's extension, lower-cased: how the tool and the writers that choose a format by
/// the file name (the histogram pictures) read it alike.
#pragma once

#include <algorithm>
#include <cctype>
#include <string>

namespace vdbmesh {

/// The extension of @a path's last component with its dot, lower-cased (".svg" for "Q.SVG");
/// empty when that component has no dot.
inline std::string lowerExtension(const std::string& path)
{
    const size_t slash = path.find_last_of('/');
    const size_t dot = path.find_last_of('.');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
    std::string ext = path.substr(dot);
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}

} // namespace vdbmesh
