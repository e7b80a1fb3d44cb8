#include "support/BrainScan.h"
#include "support/DebianData.h"
#include "vdbmesh/inputs/ReadVolume.h"

namespace vdbmesh {
namespace test {

Volume brainScan()
{
    ReadOptions o;
    o.dims = std::array<int, 3>{128, 128, 84};
    o.offset = 62;
    o.type = "uint8";
    o.iso = kBrainIso;
    return readVolume(debianFile("libvolpack1-dev", "usr/share/doc/libvolpack1-dev/examples/brainsmall.den"), o);
}

} // namespace test
} // namespace vdbmesh
