/// @file Tool.cpp
/// @brief The handlers behind the actions of Actions.cpp: each checks its preconditions on the
/// stack (in check() as in run()), then, outside a dry run, calls the library.
#include "Tool.h"

#include "vdbmesh/refine/Adapt.h"
#include "vdbmesh/smooth/Smooth.h"

#include <openvdb/io/File.h>

#include "Actions.h"

#include "vdbmesh/contour/DualContour.h"
#include "vdbmesh/core/Error.h"
#include "vdbmesh/core/FileNames.h"
#include "vdbmesh/core/MemoryBudget.h"
#include "vdbmesh/inputs/ReadVolume.h"
#include "vdbmesh/inputs/Samples.h"
#include "vdbmesh/core/AtomicFile.h"
#include "vdbmesh/outputs/WriteMesh.h"
#include "vdbmesh/quality/Quality.h"
#include "vdbmesh/quality/SurfaceDistance.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <iomanip>
#include <ostream>
#include <sstream>

#include <sys/resource.h>

namespace vdbmesh {
namespace cli {

namespace {

bool isConfigFile(const std::string& path) { return lowerExtension(path) == ".txt"; }

/// "1 volume", "2 volumes"; @a many when the plural is not word + "s".
std::string plural(size_t n, const std::string& word, const std::string& many = "")
{
    return std::to_string(n) + " " + (n == 1 ? word : many.empty() ? word + "s" : many);
}

Vec3 toVec3(const std::array<double, 3>& v) { return Vec3(v[0], v[1], v[2]); }

/// The memory= budget of @a a in bytes; a malformed value is a UsageError.
std::uint64_t memoryBudget(const ParsedAction& a)
{
    const std::string text = a.getString("memory");
    const auto bytes = parseMemorySize(text);
    if (!bytes)
        throw UsageError("-" + a.name() + ": memory=" + text + ": expected a size in GiB (8), "
                         "with a unit K, M, G or T (512M, 2G), or auto");
    return *bytes;
}

bool mentionsRepair(const std::string& note)
{
    std::string l = note;
    std::transform(l.begin(), l.end(), l.begin(), [](unsigned char c) { return std::tolower(c); });
    return l.find("repair") != std::string::npos;
}

} // namespace

Tool::Tool(std::vector<ParsedAction> pipeline, std::ostream& out, std::ostream& err, bool progress)
    : mPipeline(std::move(pipeline)), mOut(out), mErr(err), mProgress(progress)
{
    // Every action of the table needs a handler; a missing one is a bug, found by any run.
    for (const auto& spec : actionTable().actions()) {
        if (!handlers().count(spec.name())) {
            throw std::logic_error("action -" + spec.name() + " has no handler in Tool.cpp");
        }
    }
}

const std::map<std::string, Tool::Handler>& Tool::handlers()
{
    static const std::map<std::string, Handler> table{
        {"read", &Tool::doRead},       {"sphere", &Tool::doSample}, {"torus", &Tool::doSample},
        {"box", &Tool::doSample},      {"bubble", &Tool::doSample}, {"quad", &Tool::doQuad},
        {"hex", &Tool::doHex},         {"quality", &Tool::doQuality}, {"smooth", &Tool::doSmooth},
        {"write", &Tool::doWrite},     {"print", &Tool::doPrint},   {"verbose", &Tool::doVerbose},
        // Loops and config files are expanded by the parser; help and version are answered
        // by main() before a pipeline runs.
        {"for", &Tool::doNothing},     {"each", &Tool::doNothing},  {"end", &Tool::doNothing},
        {"config", &Tool::doNothing},  {"help", &Tool::doNothing},  {"version", &Tool::doNothing},
    };
    return table;
}

void Tool::check() { execute(true); }
void Tool::run() { execute(false); }

void Tool::execute(bool dry)
{
    mDry = dry;
    mVerbose = false;
    mVolumes.clear();
    mMeshes.clear();
    mStdinReads = 0;
    for (const ParsedAction& action : mPipeline) {
        const auto start = std::chrono::steady_clock::now();
        const bool timed = !dry && mVerbose && action.name() != "verbose";
        // On a terminal, say what is running while it runs; the line is erased afterwards.
        const bool progress = timed && mProgress;
        if (progress) mErr << "vdbmesh: running " << action.toString() << " ..." << std::flush;
        mNotes.clear();
        try {
            (this->*handlers().at(action.name()))(action);
        } catch (...) {
            if (progress) mErr << "\r\033[K" << std::flush; // the error gets a line of its own
            throw;
        }
        if (progress) mErr << "\r\033[K";
        for (const auto& note : mNotes) mErr << "vdbmesh: -" << action.name() << ": " << note << "\n";
        if (timed) {
            const double seconds =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            mErr << "vdbmesh: " << action.toString() << ": " << std::fixed << std::setprecision(3)
                 << seconds << " s" << std::defaultfloat << "\n";
        }
        mErr << std::flush;
    }
    if (!dry && mVerbose) {
        // What the whole run needed at its peak (grids, meshes and the stages' scratch).
        rusage usage{};
        if (getrusage(RUSAGE_SELF, &usage) == 0)
            mErr << "vdbmesh: peak resident memory " << std::fixed << std::setprecision(2)
                 << double(usage.ru_maxrss) / (1024.0 * 1024.0) << " GiB" << std::defaultfloat << "\n"
                 << std::flush;
    }
}

Tool::VolumeItem& Tool::volumeAt(const ParsedAction& a)
{
    const int age = a.getInt("vdb");
    if (mVolumes.empty()) {
        throw UsageError("-" + a.name() + ": no volume on the stack (push one first with -read "
                         "FILE or -sphere)");
    }
    if (age < 0 || size_t(age) >= mVolumes.size()) {
        throw UsageError("-" + a.name() + ": vdb=" + std::to_string(age) + " but the stack holds " +
                         plural(mVolumes.size(), "volume") + " (vdb=0 is the newest)");
    }
    return mVolumes[mVolumes.size() - 1 - size_t(age)];
}

Tool::MeshItem& Tool::meshAt(const ParsedAction& a)
{
    const int age = a.getInt("geo");
    if (mMeshes.empty()) {
        throw UsageError("-" + a.name() + ": no mesh on the stack (make one first with -quad or -hex)");
    }
    if (age < 0 || size_t(age) >= mMeshes.size()) {
        throw UsageError("-" + a.name() + ": geo=" + std::to_string(age) + " but the stack holds " +
                         plural(mMeshes.size(), "mesh", "meshes") + " (geo=0 is the newest)");
    }
    return mMeshes[mMeshes.size() - 1 - size_t(age)];
}

void Tool::doRead(const ParsedAction& a)
{
    const auto files = a.getList("files");
    if (files.empty()) throw UsageError("-read: no file given (e.g. -read scan.vdb)");
    if (a.isSet("voxel") && a.isSet("dim")) {
        throw UsageError("-read: voxel= and dim= both set the voxel size of a triangle mesh (give one)");
    }
    ReadOptions options;
    if (a.isSet("grid")) options.grid = a.getString("grid");
    options.iso = a.optDouble("iso");
    if (a.isSet("inside")) options.inside = a.getString("inside") == "above" ? Inside::Above : Inside::Below;
    if (a.isSet("dims")) {
        options.dims = a.getInt3("dims");
        for (int d : *options.dims) {
            if (d <= 0) throw UsageError("-read: dims=" + a.getString("dims") + ": sizes must be positive");
        }
    }
    options.type = a.getString("type");
    if (a.isSet("spacing")) options.spacing = toVec3(a.getVec3("spacing"));
    if (a.isSet("origin")) options.origin = toVec3(a.getVec3("origin"));
    options.endian = a.getString("endian");
    if (a.getInt("offset") < 0) throw UsageError("-read: offset= must not be negative");
    options.offset = size_t(a.getInt("offset"));
    options.voxel = a.optDouble("voxel");
    if (options.voxel && *options.voxel <= 0) throw UsageError("-read: voxel= must be positive");
    options.dim = a.optInt("dim");
    if (options.dim && *options.dim <= 0) throw UsageError("-read: dim= must be positive");
    options.halfWidth = a.getDouble("width");
    if (options.halfWidth <= 0) throw UsageError("-read: width= must be positive");
    options.acceptSelfIntersection = a.getString("selfintersect") == "union";
    options.closeRadius = a.getDouble("close");
    if (!(options.closeRadius >= 0)) throw UsageError("-read: close= must not be negative");
    options.memoryBudget = memoryBudget(a);

    for (const auto& file : files) {
        if (file == "stdin.vdb" && ++mStdinReads > 1) {
            throw UsageError("-read: stdin.vdb given twice (standard input can be read once)");
        }
        VolumeItem item{nullptr, file};
        if (!mDry) {
            item.volume = std::make_shared<Volume>(readVolume(file, options));
            item.label = item.volume->name.empty() ? file : item.volume->name;
            for (const std::string& note : item.volume->notes) mNotes.push_back(note);
        }
        mVolumes.push_back(std::move(item));
    }
}

void Tool::doSample(const ParsedAction& a)
{
    SampleParams p;
    p.voxel = a.getDouble("voxel");
    p.center = toVec3(a.getVec3("center"));
    p.halfWidth = a.getDouble("width");
    if (a.spec().findOption("radius")) p.radius = a.getDouble("radius");
    if (a.spec().findOption("minor")) p.minor = a.getDouble("minor");
    if (a.spec().findOption("half")) p.half = toVec3(a.getVec3("half"));
    if (a.spec().findOption("separation")) p.separation = a.getDouble("separation");
    if (p.voxel <= 0) throw UsageError("-" + a.name() + ": voxel= must be positive");
    if (p.halfWidth <= 0) throw UsageError("-" + a.name() + ": width= must be positive");
    VolumeItem item{nullptr, a.name()};
    if (!mDry) item.volume = std::make_shared<Volume>(makeSample(a.name(), p).volume);
    mVolumes.push_back(std::move(item));
}

namespace {

ContourOptions contourOptions(const ParsedAction& a)
{
    ContourOptions o;
    const std::string level = a.getString("level");
    if (level == "auto") {
        o.autoLevel = true;
    } else {
        size_t used = 0;
        try {
            o.level = std::stoi(level, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (used != level.size() || o.level < 0 || o.level > 12)
            throw UsageError("-" + a.name() + ": level=" + level + ": expected auto or a whole number from 0 to 12");
    }
    o.maxLevel = a.getInt("maxlevel");
    if (o.maxLevel < 0 || o.maxLevel > 12)
        throw UsageError("-" + a.name() + ": maxlevel=" + a.getString("maxlevel") + ": expected 0 to 12");
    o.iso = a.optDouble("iso");
    o.project = a.getBool("project");
    o.levelTolerance = a.getDouble("eps");
    if (!(o.levelTolerance > 0))
        throw UsageError("-" + a.name() + ": eps=" + a.getString("eps") + ": expected a positive distance in voxels");
    return o;
}

} // namespace

namespace {

/// The first grid of a .vdb file, of any value type (its active voxels are a region).
openvdb::GridBase::ConstPtr readMaskGrid(const std::string& path)
{
    try {
        openvdb::io::File file(path);
        file.open();
        openvdb::GridPtrVecPtr grids = file.getGrids();
        file.close();
        if (!grids || grids->empty()) throw InputError(path, "holds no grid to use as a mask");
        return grids->front();
    } catch (const openvdb::Exception& e) {
        throw InputError(path, std::string("cannot read the mask grid: ") + e.what());
    }
}

/// The refinement criteria of -quad / -hex (err= and its options); checked in the dry run.
RefineCriteria refineCriteria(const ParsedAction& a, bool dry)
{
    RefineCriteria c;
    const std::string err = a.getString("err");
    c.depth = a.getInt("depth");
    if (c.depth < 1 || c.depth > 8) throw UsageError("-" + a.name() + ": depth=" + a.getString("depth") + ": expected 1 to 8");
    c.eps = a.getDouble("eps");
    c.threshold = a.getDouble("threshold");
    const bool hasRoi = a.isSet("roi") || a.isSet("mask");
    if (err != "roi" && hasRoi) throw UsageError("-" + a.name() + ": roi=/mask= need err=roi");
    if (err != "field" && a.isSet("field")) throw UsageError("-" + a.name() + ": field= needs err=field");
    if (err != "field" && a.isSet("array")) throw UsageError("-" + a.name() + ": array= needs err=field");
    if (err != "feature" && a.isSet("eps") && a.getString("level") != "auto")
        throw UsageError("-" + a.name() + ": eps= needs err=feature or level=auto");
    if (err == "none") return c;
    if (err == "feature") {
        if (!(c.eps > 0)) throw UsageError("-" + a.name() + ": eps= must be positive");
        c.kind = RefineCriteria::Kind::Feature;
    } else if (err == "roi") {
        if (!hasRoi) throw UsageError("-" + a.name() + ": err=roi needs roi=box:... / sphere:... or mask=FILE.vdb");
        c.kind = RefineCriteria::Kind::Roi;
        if (a.isSet("roi")) {
            std::stringstream specs(a.getString("roi"));
            for (std::string spec; std::getline(specs, spec, ';');)
                if (!spec.empty()) addRegionOfInterest(c, spec);
        }
        if (a.isSet("mask") && !dry) c.mask = readMaskGrid(a.getString("mask"));
    } else if (err == "field") {
        if (!a.isSet("field"))
            throw UsageError("-" + a.name() + ": err=field needs field=FILE.vtu array=NAME or field=FILE.vdb");
        c.kind = RefineCriteria::Kind::Field;
        const std::string path = a.getString("field");
        const bool vtu = path.size() >= 4 && path.compare(path.size() - 4, 4, ".vtu") == 0;
        if (vtu && !a.isSet("array"))
            throw UsageError("-" + a.name() + ": field=" + path + " is a .vtu: name its cell array with array=NAME");
        if (!vtu && a.isSet("array"))
            throw UsageError("-" + a.name() + ": array= applies to a .vtu field only");
        if (!dry) {
            if (vtu) {
                c.elementField = readVtuCellArray(path, a.getString("array"));
            } else {
                ReadOptions r;
                r.iso = 0.0;
                c.field = readVolume(path, r).grid;
            }
        }
    }
    return c;
}

} // namespace

/// "stage times: name 0.123 s, ..." for -verbose.
static std::string stageTimesLine(const StageTimes& times)
{
    std::ostringstream line;
    line << "stage times:" << std::fixed << std::setprecision(3);
    for (size_t k = 0; k < times.stages.size(); ++k)
        line << (k ? ", " : " ") << times.stages[k].first << " " << times.stages[k].second << " s";
    return line.str();
}

void Tool::reportAdapt(const AdaptReport& r)
{
    std::ostringstream line;
    line << "refined " << r.passes << " pass(es): " << r.elementsBefore << " -> " << r.elementsAfter
         << " elements";
    for (size_t k = 0; k < r.flagged.size(); ++k) line << (k ? ", " : " (flagged ") << r.flagged[k];
    if (!r.flagged.empty()) line << " vertices)";
    if (r.reruns)
        line << "; " << r.reruns << " pass(es) run again to refine whole the parents of transition elements a "
             << "later pass refined";
    mNotes.push_back(line.str());
    // Always said: an element left invalid is a defect of the output, one repaired a change.
    if (r.invalidAtTemplate > 0)
        mNotes.push_back("refinement: " + std::to_string(r.invalidAtTemplate) +
                         " sub-element(s) of poor parents were invalid where the templates put them; " +
                         std::to_string(r.invalidAtTemplate - r.invalidLeft) + " repaired by moving their vertices" +
                         (r.invalidLeft ? ", " + std::to_string(r.invalidLeft) + " left (run -smooth)" : ""));
    if (mVerbose && !r.times.stages.empty()) {
        std::ostringstream total;
        total << std::fixed << std::setprecision(3) << r.times.total();
        mNotes.push_back("refinement " + stageTimesLine(r.times) + " (total " + total.str() + " s)");
    }
}

void Tool::reportContour(const ContourReport& report)
{
    // Repairs change the topology the user asked for, so they are always reported, as warnings are.
    for (const auto& note : report.notes) {
        if (mVerbose || mentionsRepair(note) || note.rfind("level=auto", 0) == 0 || note.rfind("WARNING", 0) == 0)
            mNotes.push_back(note);
    }
    if (mVerbose) {
        std::ostringstream line;
        line << "level " << report.level << ", " << report.boundaryCells << " boundary cells, "
             << report.addedPoints << " grid points added by repair, " << report.projected
             << " vertices projected (" << report.projectionKept << " kept), "
             << report.pulledToCenter << " pulled toward the cell centre";
        mNotes.push_back(line.str());
        mNotes.push_back(stageTimesLine(report.times));
    }
}

void Tool::doQuad(const ParsedAction& a)
{
    const ContourOptions options = contourOptions(a);
    pushMesh(a, options, false);
}

void Tool::doHex(const ParsedAction& a)
{
    ContourOptions options = contourOptions(a);
    const std::string region = a.getString("region");
    options.region = region == "exterior" ? Region::Exterior
                   : region == "interval" ? Region::Interval : Region::Interior;
    options.iso2 = a.optDouble("iso2");
    options.sphereRadius = a.optDouble("sphere");
    if (options.region == Region::Interval && !options.iso2) {
        throw UsageError("-hex: region=interval needs iso2= (the second isovalue)");
    }
    if (options.region != Region::Interval && options.iso2) {
        throw UsageError("-hex: iso2= is only used with region=interval (got region=" + region + ")");
    }
    if (options.region != Region::Exterior && options.sphereRadius) {
        throw UsageError("-hex: sphere= is only used with region=exterior (got region=" + region + ")");
    }
    if (options.sphereRadius && *options.sphereRadius <= 0) {
        throw UsageError("-hex: sphere=" + a.getString("sphere") + ": the radius must be positive");
    }
    if (options.iso && options.iso2 && *options.iso == *options.iso2) {
        throw UsageError("-hex: iso= and iso2= are equal: the interval volume is empty");
    }
    pushMesh(a, options, true);
}

namespace {

/// An upper estimate of the hexes contourHexes() builds: the material cells at the level of
/// @a options (chosen already: not level=auto).
std::uint64_t estimateHexCount(const Volume& volume, const ContourOptions& options, double iso)
{
    const openvdb::FloatGrid& grid = *volume.grid;
    const bool above = volume.inside == Inside::Above;
    std::uint64_t voxels = 0;
    if (options.region == Region::Interior) {
        voxels = countMaterialVoxels(grid, iso, above);
    } else if (options.region == Region::Interval && options.iso2) {
        const double lo = std::min(iso, *options.iso2), hi = std::max(iso, *options.iso2);
        const std::uint64_t aboveLo = countMaterialVoxels(grid, lo, true);
        const std::uint64_t aboveHi = countMaterialVoxels(grid, hi, true);
        voxels = aboveLo > aboveHi ? aboveLo - aboveHi : 0;
    } else if (options.sphereRadius) {
        const double r = *options.sphereRadius / grid.voxelSize()[0];
        voxels = std::uint64_t(std::min(4.0 / 3.0 * 3.14159265358979 * r * r * r, 9e18));
    }
    return voxels >> (3 * options.level);
}

} // namespace

/// Contours the volume, refines it by err= if asked, and pushes the mesh.
void Tool::pushMesh(const ParsedAction& a, const ContourOptions& options, bool hex)
{
    const RefineCriteria criteria = refineCriteria(a, mDry);
    VolumeItem& source = volumeAt(a);
    MeshItem item;
    item.isHex = hex;
    item.label = (hex ? "hexes of " : "quads of ") + source.label;
    item.volume = source.volume;
    item.options = options;
    const MemoryBudget budget(memoryBudget(a));
    if (!mDry) {
        ContourReport report;
        const double iso = options.iso ? *options.iso : requireIso(*source.volume);
        checkIsoInRange(*source.volume, iso, options.iso ? "-" + a.name() + ": iso=" : "iso=");
        // The hex mesh's size depends on the level: choose it first so the budget is checked
        // against the mesh this run builds.
        if (hex) item.options = resolveLevel(*source.volume, options, true, &report);
        const ContourOptions& chosen = item.options;
        const bool adapt = criteria.kind != RefineCriteria::Kind::None;
        AdaptReport ar;
        if (hex) {
            budget.require(estimateHexMeshBytes(estimateHexCount(*source.volume, chosen, iso)),
                           source.volume->source, "the hex mesh (-hex)",
                           "or a coarser level=");
            item.hex = std::make_shared<HexMesh>(contourHexes(*source.volume, chosen, &report));
            if (adapt)
                *item.hex = adaptHexes(*item.hex, criteria, *source.volume, iso,
                                       isosurfaceProjector(*source.volume, options), &ar);
        } else {
            item.quad = std::make_shared<QuadMesh>(contourQuads(*source.volume, options, &report));
            if (adapt)
                *item.quad = adaptQuads(*item.quad, criteria, *source.volume, iso,
                                        isosurfaceProjector(*source.volume, options), &ar);
        }
        reportContour(report);
        if (adapt) reportAdapt(ar);
    }
    mMeshes.push_back(std::move(item));
}

void Tool::doSmooth(const ParsedAction& a)
{
    MeshItem& item = meshAt(a);
    SmoothOptions o;
    o.iterations = a.getInt("iterations");
    o.targetCondition = a.getDouble("target");
    o.worstPatches = a.getInt("patches");
    o.zoneRounds = a.getInt("zone");
    o.surfaceTether = a.getDouble("tether");
    if (!(o.surfaceTether >= 0)) throw UsageError("-smooth: tether= must be 0 or more");
    if (o.zoneRounds < 0) throw UsageError("-smooth: zone= must be 0 or more");
    if (o.iterations < 0) throw UsageError("-smooth: iterations= must be 0 or more");
    if (o.worstPatches < 0) throw UsageError("-smooth: patches= must be 0 or more");
    if (!(o.targetCondition >= 1.0)) throw UsageError("-smooth: target= must be at least 1 (the ideal condition number)");
    const std::string buffer = a.getString("buffer");
    if (mDry) return;
    const SurfaceProjector project = isosurfaceProjector(*item.volume, item.options);
    SmoothReport report;
    if (item.isHex) {
        // A mesh smoothed before keeps the layer it got then.
        const BufferChoice choice = item.buffered || buffer == "0" ? BufferChoice::Off
                                    : buffer == "1"               ? BufferChoice::On
                                                                  : BufferChoice::Auto;
        LayeredSmoothReport layered;
        smoothHexMeshWithLayer(*item.hex, project, choice, o, &layered);
        if (layered.layered) {
            item.buffered = true;
            mNotes.push_back("buffer layer: " + std::to_string(layered.layer.newHexes) + " hexes, " +
                             std::to_string(layered.layer.twins) + " inner vertices");
            for (const std::string& note : layered.layer.notes) mNotes.push_back(note);
        }
        if (layered.comparedBoth) {
            const SmoothReport& with = layered.withLayer();
            const SmoothReport& without = layered.withoutLayer();
            std::ostringstream os;
            os << "buffer=auto: with the layer, worst scaled Jacobian " << with.minScaledJacobianAfter << ", "
               << with.invertedAfter << " inverted, " << with.foldedAfter << " folded inside; without it, "
               << without.minScaledJacobianAfter << ", " << without.invertedAfter << ", " << without.foldedAfter
               << "; kept the mesh " << (layered.layered ? "with" : "without") << " the layer";
            mNotes.push_back(os.str());
        }
        if (!layered.decision.empty()) mNotes.push_back(layered.decision);
        report = std::move(layered.smooth);
    } else {
        smoothQuadMesh(*item.quad, project, o, &report);
    }
    std::ostringstream line;
    line << "inverted " << report.invertedBefore << " -> " << report.invertedAfter
         << ", worst scaled Jacobian (Verdict) " << report.minScaledJacobianBefore << " -> "
         << report.minScaledJacobianAfter << ", worst condition " << report.maxConditionBefore
         << " -> " << report.maxConditionAfter;
    mNotes.push_back(line.str());
    // Warnings (elements left inverted, a result undone) always reach the user; the rest of the
    // smoother's notes with -verbose.
    for (const std::string& note : report.notes)
        if (mVerbose || note.rfind("WARNING", 0) == 0) mNotes.push_back(note);
    if (mVerbose) {
        mNotes.push_back(stageTimesLine(report.times) + " (" + std::to_string(report.passes) +
                         " optimization passes)");
    }
}

void Tool::doQuality(const ParsedAction& a)
{
    MeshItem& item = meshAt(a);
    const std::string hist = a.isSet("hist") ? a.getString("hist") : std::string();
    if (!hist.empty() && lowerExtension(hist) != ".svg" && lowerExtension(hist) != ".png")
        throw UsageError("-quality: hist=" + hist + ": histograms are written as .svg or .png pictures");
    if (mDry) return;
    const Convention c =
        a.getString("convention") == "verdict" ? Convention::Verdict : Convention::WorstCorner;
    std::vector<DataArray> arrays;
    const QualityReport report = item.isHex ? measureQuality(*item.hex, c, &arrays)
                                            : measureQuality(*item.quad, c, &arrays);
    auto& cellData = item.isHex ? item.hex->cellData : item.quad->cellData;
    for (auto& array : arrays) setArray(cellData, std::move(array));
    mOut << item.label << ":\n" << formatQualityTable(report);
    // Where the mesh came from a volume: how close its boundary stayed to the surfaces.
    if (item.volume) {
        const SurfaceDistanceBound distance = isosurfaceDistance(*item.volume, item.options);
        const double voxel = voxelSize(*item.volume);
        mOut << formatSurfaceDistance(item.isHex ? surfaceDistance(*item.hex, distance, voxel)
                                                 : surfaceDistance(*item.quad, distance, voxel));
    }
    mOut << std::flush;
    if (!hist.empty()) {
        writeHistogramPicture(hist, report);
        mWritten.push_back(hist);
    }
}

void Tool::doWrite(const ParsedAction& a)
{
    const auto files = a.getList("files");
    if (files.empty()) throw UsageError("-write: no file given (e.g. -write mesh.vtu)");
    const bool needsMesh = std::any_of(files.begin(), files.end(),
                                       [](const std::string& f) { return !isConfigFile(f); });
    MeshItem* item = needsMesh ? &meshAt(a) : nullptr;
    if (item) {
        const auto extensions = writableExtensions(item->isHex);
        for (const auto& file : files) {
            if (isConfigFile(file)) continue;
            const std::string ext = lowerExtension(file);
            if (std::find(extensions.begin(), extensions.end(), ext) == extensions.end()) {
                std::string list;
                for (const auto& e : extensions) list += (list.empty() ? "" : " ") + e;
                throw UsageError("-write: " + file + ": cannot write a " +
                                 (item->isHex ? "hex" : "quad") + " mesh as '" + ext +
                                 "' (use one of: " + list + ", or .txt for the pipeline)");
            }
        }
    }
    if (mDry) return;
    WriteOptions options;
    options.ascii = a.getBool("ascii");
    for (const auto& file : files) {
        if (isConfigFile(file)) {
            writeConfig(file);
        } else if (item->isHex) {
            writeMesh(file, *item->hex, options);
        } else {
            writeMesh(file, *item->quad, options);
        }
        mWritten.push_back(file);
    }
}

void Tool::writeConfig(const std::string& path)
{
    // The whole pipeline, loops unrolled, without the writes of config files themselves
    // (replaying the config would otherwise overwrite it).
    std::vector<ParsedAction> replay;
    for (const ParsedAction& action : mPipeline) {
        if (action.name() != "write") {
            replay.push_back(action);
            continue;
        }
        ParsedAction kept(&action.spec());
        for (const auto& [key, value] : action.givenValues()) {
            if (key != "files") kept.set(*action.spec().findOption(key), value);
        }
        bool anyMesh = false;
        for (const auto& file : action.getList("files")) {
            if (!isConfigFile(file)) {
                kept.set(*action.spec().findOption("files"), file);
                anyMesh = true;
            }
        }
        if (anyMesh) replay.push_back(kept);
    }
    AtomicFile file(path);
    file.stream() << formatConfig(replay, toolVersion());
    file.commit();
}

void Tool::doPrint(const ParsedAction&)
{
    if (mDry) return;
    mOut << "volumes (" << mVolumes.size() << ", newest first):\n";
    for (size_t age = 0; age < mVolumes.size(); ++age) {
        const Volume& v = *mVolumes[mVolumes.size() - 1 - age].volume;
        mOut << "  vdb=" << age << "  " << (v.name.empty() ? "(unnamed)" : v.name) << "  "
             << openvdb::GridBase::gridClassToString(v.grid->getGridClass()) << "  voxel "
             << v.grid->voxelSize()[0] << "  active voxels " << v.grid->activeVoxelCount()
             << "  iso ";
        if (v.iso) mOut << *v.iso; else mOut << "unset";
        mOut
             << " (material " << (v.inside == Inside::Below ? "below" : "above") << ")  from "
             << v.source << "\n";
    }
    mOut << "meshes (" << mMeshes.size() << ", newest first):\n";
    for (size_t age = 0; age < mMeshes.size(); ++age) {
        const MeshItem& m = mMeshes[mMeshes.size() - 1 - age];
        mOut << "  geo=" << age << "  " << m.label << ": ";
        const auto& cellData = m.isHex ? m.hex->cellData : m.quad->cellData;
        if (m.isHex) {
            mOut << plural(m.hex->points.size(), "point") << ", " << plural(m.hex->hexes.size(), "hex", "hexes") << ", "
                 << plural(m.hex->boundary.size(), "boundary quad");
        } else {
            mOut << plural(m.quad->points.size(), "point") << ", " << plural(m.quad->quads.size(), "quad");
        }
        if (!cellData.empty()) {
            mOut << "; cell data:";
            for (const auto& array : cellData) mOut << " " << array.name;
        }
        mOut << "\n";
    }
    mOut << std::flush;
}

void Tool::doVerbose(const ParsedAction&) { mVerbose = true; }

void Tool::doNothing(const ParsedAction&) {}

size_t Tool::removeWrittenFiles()
{
    size_t removed = 0;
    for (const auto& file : mWritten) removed += std::remove(file.c_str()) == 0;
    mWritten.clear();
    return removed;
}

} // namespace cli
} // namespace vdbmesh
