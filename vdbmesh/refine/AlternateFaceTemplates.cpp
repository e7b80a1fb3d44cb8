/// @file AlternateFaceTemplates.cpp
/// @brief Alternating face template orientations (see AlternateFaceTemplates.h).

#include "vdbmesh/refine/AlternateFaceTemplates.h"

#include "vdbmesh/refine/Refine.h"
#include "vdbmesh/refine/Templates.h"

#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <deque>
#include <limits>

namespace vdbmesh {
namespace refine {

namespace {

constexpr std::uint32_t kNoSide = std::numeric_limits<std::uint32_t>::max();

/// A side face of a face template: its sorted vertices, then its slot (6 x the template's rank
/// among the face templates + the face), so that a sort puts the two sides of a face together.
struct SideFace {
    std::array<Index, 4> key;
    std::uint32_t slot;
    bool operator<(const SideFace& o) const { return key != o.key ? key < o.key : slot < o.slot; }
};

} // namespace

std::vector<char> alternateFaceTemplates(const std::vector<Hex>& hexes, const std::vector<char>& flags)
{
    std::vector<char> turned(hexes.size(), 0);
    std::vector<Index> faceHexes;
    std::vector<std::uint8_t> strips; // strip faces of each face template as it is, and turned
    std::vector<std::uint8_t> turnedStrips;
    for (size_t h = 0; h < hexes.size(); ++h) {
        const std::uint8_t pattern = flaggedCorners(hexes[h], flags);
        const std::uint8_t strip = hexTemplate(pattern).stripFaces;
        if (!strip) continue;
        faceHexes.push_back(Index(h));
        strips.push_back(strip);
        turnedStrips.push_back(turnedHexTemplate(pattern).stripFaces);
    }
    if (faceHexes.empty()) return turned;

    std::vector<SideFace> sides;
    sides.reserve(faceHexes.size() * 4);
    for (size_t i = 0; i < faceHexes.size(); ++i) {
        const Hex& h = hexes[faceHexes[i]];
        for (int f = 0; f < 6; ++f) {
            if (!(((strips[i] | turnedStrips[i]) >> f) & 1)) continue;
            SideFace s{{h[kHexFaces[f][0]], h[kHexFaces[f][1]], h[kHexFaces[f][2]], h[kHexFaces[f][3]]},
                       std::uint32_t(6 * i + f)};
            std::sort(s.key.begin(), s.key.end());
            sides.push_back(s);
        }
    }
    tbb::parallel_sort(sides.begin(), sides.end()); // a total order: the result is unique
    std::vector<std::uint32_t> across(6 * faceHexes.size(), kNoSide);
    for (size_t k = 0; k + 1 < sides.size(); ++k)
        if (sides[k].key == sides[k + 1].key) {
            across[sides[k].slot] = sides[k + 1].slot;
            across[sides[k + 1].slot] = sides[k].slot;
        }

    std::vector<signed char> state(faceHexes.size(), -1);
    auto stripOf = [&](size_t i) { return state[i] ? turnedStrips[i] : strips[i]; };
    std::deque<size_t> queue;
    for (size_t start = 0; start < faceHexes.size(); ++start) {
        if (state[start] >= 0) continue;
        state[start] = 0;
        queue.push_back(start);
        while (!queue.empty()) {
            const size_t a = queue.front();
            queue.pop_front();
            for (int f = 0; f < 6; ++f) {
                const std::uint32_t other = across[6 * a + f];
                if (other == kNoSide || state[other / 6] >= 0) continue;
                const size_t b = other / 6;
                const int fb = int(other % 6);
                const bool stripOfA = (stripOf(a) >> f) & 1;
                const bool stripAsIs = (strips[b] >> fb) & 1;
                state[b] = stripAsIs == stripOfA ? 1 : 0; // the shared face is a strip face of one
                queue.push_back(b);
            }
        }
    }
    for (size_t i = 0; i < faceHexes.size(); ++i) turned[faceHexes[i]] = char(state[i]);
    return turned;
}

} // namespace refine
} // namespace vdbmesh
