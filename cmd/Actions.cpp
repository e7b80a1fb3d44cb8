/// @file Actions.cpp
/// @brief The action table of `vdbmesh`: names, one-line descriptions, options with their
/// types, defaults and docs. Defaults here are the ones the tool uses (Tool.cpp reads them
/// through ParsedAction), so -help always tells the truth.
#include "Actions.h"

namespace vdbmesh {
namespace cli {

namespace {

using T = ValueType;

OptionSpec opt(std::string name, T type, std::string def, std::string doc,
               std::vector<std::string> choices = {})
{
    return OptionSpec{std::move(name), type, std::move(def), std::move(doc), std::move(choices)};
}

// Options shared by several actions, written once so their docs agree.
OptionSpec vdbOption() { return opt("vdb", T::Int, "0", "volume to use, by age (0 = newest)"); }
OptionSpec geoOption() { return opt("geo", T::Int, "0", "mesh to use, by age (0 = newest)"); }
OptionSpec levelOption()
{
    return opt("level", T::String, "auto",
               "octree level: cells of 2^level voxels, or auto (the coarsest level with the "
               "finest level's topology whose surface stays within eps= voxels of the isosurface)");
}
OptionSpec maxLevelOption()
{
    return opt("maxlevel", T::Int, "6", "level=auto: the coarsest level to consider");
}
OptionSpec isoOption() { return opt("iso", T::Double, "", "isovalue (default: the volume's)"); }
OptionSpec memoryOption()
{
    return opt("memory", T::String, "auto",
               "memory budget, checked before large allocations: GiB (8), a size with a unit "
               "(512M, 2G), or auto (3/4 of the machine's memory)");
}
OptionSpec projectOption()
{
    return opt("project", T::Bool, "1", "move boundary vertices onto the isosurface");
}

/// Adaptive refinement options shared by -quad and -hex (METHOD.md sections 3 and 4).
std::vector<OptionSpec> refineOptions()
{
    return {opt("err", T::Choice, "none", "what flags cells for refinement",
                {"none", "feature", "roi", "field"}),
            opt("eps", T::Double, "0.4", "geometric tolerance (voxels): err=feature refines where the "
                "feature error exceeds it; level=auto takes no level whose surface strays further"),
            opt("roi", T::String, "", "err=roi: regions box:x0,y0,z0,x1,y1,z1 or sphere:x,y,z,r (world), several joined by ';'"),
            opt("mask", T::String, "", "err=roi: a .vdb whose active voxels are the region"),
            opt("field", T::String, "", "err=field: a .vtu with array=NAME (per element) or a scalar .vdb (world space)"),
            opt("array", T::String, "", "err=field with a .vtu: the cell-data array holding the per-element error"),
            opt("threshold", T::Double, "0", "err=field: refine where the field exceeds this"),
            opt("depth", T::Int, "1", "refinement passes (refined elements refined again)")};
}

std::vector<OptionSpec> withRefine(std::vector<OptionSpec> o)
{
    const std::vector<OptionSpec> r = refineOptions();
    o.insert(o.end(), r.begin(), r.end());
    return o;
}

std::vector<OptionSpec> sampleOptions(std::vector<OptionSpec> shape)
{
    std::vector<OptionSpec> o{opt("voxel", T::Double, "0.05", "voxel size (world units)")};
    o.insert(o.end(), shape.begin(), shape.end());
    o.push_back(opt("center", T::Vec3, "0,0,0", "centre X,Y,Z (world units)"));
    o.push_back(opt("width", T::Double, "3", "narrow-band half width (voxels)"));
    return o;
}

std::vector<ActionSpec> makeActions()
{
    const OptionSpec radius = opt("radius", T::Double, "1", "radius (world units)");
    return {
        {{"read", "i"}, "Read volumes (.vdb, stdin.vdb, .nii, .nrrd, .mha, DICOM dir, .raw, "
                        ".obj/.ply/.stl/.off), each pushed on the volume stack",
         {opt("files", T::List, "", "files to read; stdin.vdb reads standard input"),
          opt("grid", T::String, "", ".vdb: grid name, or its index in the file (default: the first float grid)"),
          isoOption(),
          opt("inside", T::Choice, "", "material side of iso (default: below for level sets, "
                                       "above for scans)", {"below", "above"}),
          opt("dims", T::Int3, "", "raw: samples along X,Y,Z (also makes any file raw)"),
          opt("type", T::Choice, "uint8", "raw: sample type",
              {"int8", "uint8", "int16", "uint16", "int32", "uint32", "float32", "float64"}),
          opt("spacing", T::Vec3, "", "voxel size X,Y,Z (overrides the file's)"),
          opt("origin", T::Vec3, "", "world position X,Y,Z of the first sample"),
          opt("endian", T::Choice, "little", "raw: byte order", {"little", "big"}),
          opt("offset", T::Int, "0", "raw: header bytes to skip"),
          opt("voxel", T::Double, "", "triangle mesh: voxel size (mesh units)"),
          opt("dim", T::Int, "", "triangle mesh: voxels along the longest axis (if no voxel=)"),
          opt("width", T::Double, "3", "triangle mesh: narrow-band half width (voxels)"),
          opt("selfintersect", T::Choice, "reject", "triangle mesh that intersects itself: "
                                                    "refuse it, or mesh the union it encloses",
              {"reject", "union"}),
          opt("close", T::Double, "0", "triangle mesh: bridge holes and gaps narrower than twice "
                                       "this many voxels (a morphological closing; rounds "
                                       "concave edges by as much); 0: the mesh must be closed"),
          memoryOption()},
         "files"},
        {{"sphere"}, "Push a sphere level set", sampleOptions({radius}), ""},
        {{"torus"}, "Push a torus level set (genus 1)",
         sampleOptions({opt("radius", T::Double, "1", "major radius (world units)"),
                        opt("minor", T::Double, "0.4", "minor radius (world units)")}), ""},
        {{"box"}, "Push a box level set (sharp edges and corners)",
         sampleOptions({opt("half", T::Vec3, "0.8,0.6,0.4", "half extents X,Y,Z")}), ""},
        {{"bubble"}, "Push two overlapping spheres as one level set",
         sampleOptions({radius, opt("separation", T::Double, "1.2", "distance between centres")}),
         ""},
        {{"quad"}, "Dual-contour a volume into an all-quad surface mesh (pushed on the mesh stack)",
         withRefine({levelOption(), maxLevelOption(), isoOption(), vdbOption(), projectOption(),
                     memoryOption()}), ""},
        {{"hex"}, "Dual-contour a volume into an all-hex volume mesh (pushed on the mesh stack)",
         withRefine({levelOption(), maxLevelOption(), isoOption(),
          opt("region", T::Choice, "interior", "what to fill: material, outside up to a sphere, "
                                               "or between iso and iso2",
              {"interior", "exterior", "interval"}),
          opt("iso2", T::Double, "", "interval: the second isovalue"),
          opt("sphere", T::Double, "", "exterior: outer sphere radius (world units)"),
          projectOption(), vdbOption(), memoryOption()}),
         ""},
        {{"smooth"}, "Improve quality: buffer layer (hexes), untangle, then optimize the worst "
                     "corners; boundary vertices stay on their surface",
         {geoOption(),
          opt("buffer", T::Choice, "auto",
              "hex meshes: insert a boundary buffer layer first (pillowing); auto: also smooth "
              "without it where the layered mesh misses the quality target, keep the better",
              {"auto", "1", "0"}),
          opt("iterations", T::Int, "100", "shape-optimization passes at most"),
          opt("target", T::Double, "3", "condition number to aim under"),
          opt("tether", T::Double, "2",
              "how far (in local element sizes) boundary vertices of poor elements may leave the "
              "isosurface; 0 keeps every boundary vertex on it"),
          opt("zone", T::Int, "10",
              "hex meshes: rounds in which the elements under scaled Jacobian 0.65 (after the "
              "first, those near the worst) move together"),
          opt("patches", T::Int, "100",
              "patches of vertices around the worst element moved together at the end")},
         ""},
        {{"quality"}, "Print element quality and store per-element metrics on the mesh",
         {geoOption(), opt("convention", T::Choice, "corner",
                           "corner: worst corner (METHOD.md); verdict: Verdict's hex rules",
                           {"corner", "verdict"}),
          opt("hist", T::String, "", "also draw the four histograms (the paper's Fig. 16) into FILE.svg or FILE.png")},
         ""},
        {{"write", "o"}, "Write the mesh to each file (format by extension); a .txt file "
                         "gets the pipeline as a config file",
         {opt("files", T::List, "", "files to write: .vtu .vtk .msh .inp .mesh .obj .ply, .txt"),
          opt("ascii", T::Bool, "0", "legacy .vtk as ASCII (deal.II and MFEM read only that)"), geoOption()},
         "files"},
        {{"print"}, "List the volumes and meshes on the stack (newest first)", {}, ""},
        {{"verbose"}, "Report each action's wall time (and progress on a terminal) on stderr",
         {}, ""},
        {{"for"}, "Loop: -for i=START,END[,STEP] ... -end (END excluded); {$i} is the value, "
                  "{#i} the count", {}, ""},
        {{"each"}, "Loop: -each s=a,b,c ... -end; {$s} is the value, {#s} the count", {}, ""},
        {{"end"}, "End of the innermost -for or -each", {}, ""},
        {{"config", "c"}, "Run the actions stored in config files (as written by -write FILE.txt)",
         {opt("files", T::List, "", "config files")}, "files"},
        {{"help", "h"}, "Print this help, or the help of the named actions (-help quad)",
         {opt("actions", T::List, "", "actions to describe")}, "actions"},
        {{"version"}, "Print the version", {}, ""},
    };
}

} // namespace

const std::string& toolVersion()
{
#ifdef VDBMESH_VERSION_STRING
    static const std::string version = VDBMESH_VERSION_STRING;
#else
    static const std::string version = "(unversioned build)";
#endif
    return version;
}

const ActionTable& actionTable()
{
    static const ActionTable table(makeActions());
    return table;
}

} // namespace cli
} // namespace vdbmesh
