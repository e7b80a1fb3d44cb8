/// @file test_verdict_reference.cpp
/// @brief Convention::Verdict against the real Verdict: element coordinates go to a file,
/// tests/quality/verdict_reference.py measures them with VTK's vtkMeshQuality, and the values
/// must agree to 1e-6. Fails (not skips) when no python3 with VTK is found.

#include "QualityTestUtil.h"

#include "vdbmesh/quality/Quality.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace vdbmesh;
using namespace vdbmesh::testing;

namespace {

constexpr int J = int(Metric::Jacobian), SJ = int(Metric::ScaledJacobian), K = int(Metric::Condition);

struct Element {
    bool hex;
    std::vector<Vec3> nodes;
    std::string what;
};

/// The first interpreter that can import VTK's Verdict module: $VDBMESH_PYTHON, then
/// python3 on the PATH, then the system one (a pyenv/venv python3 usually lacks python3-vtk9).
std::string findPythonWithVtk()
{
    std::vector<std::string> candidates;
    if (const char* env = std::getenv("VDBMESH_PYTHON")) candidates.push_back(env);
    candidates.push_back("python3");
    candidates.push_back("/usr/bin/python3");
    for (const auto& python : candidates) {
        const std::string probe = "'" + python + "' -c 'import vtkmodules.vtkFiltersVerdict' >/dev/null 2>&1";
        if (std::system(probe.c_str()) == 0) return python;
    }
    return {};
}

/// Runs the reference script on @a elements; returns one MetricValues per element.
std::vector<MetricValues> verdictReference(const std::vector<Element>& elements)
{
    const std::string python = findPythonWithVtk();
    if (python.empty()) {
        ADD_FAILURE() << "no python3 that can import vtkmodules.vtkFiltersVerdict (install python3-vtk9, "
                         "or set VDBMESH_PYTHON to a python3 with VTK)";
        return {};
    }
    const std::string input = std::string(VDBMESH_BINARY_DIR) + "/quality_reference_" +
                              std::to_string(::getpid()) + ".txt";
    {
        std::ofstream file(input);
        file.precision(17);
        for (const auto& e : elements) {
            file << (e.hex ? "hex" : "quad");
            for (const auto& p : e.nodes) file << ' ' << p.x() << ' ' << p.y() << ' ' << p.z();
            file << '\n';
        }
        if (!file) {
            ADD_FAILURE() << input << ": cannot write";
            return {};
        }
    }
    const std::string script = std::string(VDBMESH_SOURCE_DIR) + "/tests/quality/verdict_reference.py";
    const std::string command = "'" + python + "' '" + script + "' '" + input + "'";
    FILE* pipe = ::popen(command.c_str(), "r");
    if (!pipe) {
        ADD_FAILURE() << "cannot run " << command;
        return {};
    }
    std::string output;
    char buffer[4096];
    while (size_t n = std::fread(buffer, 1, sizeof buffer, pipe)) output.append(buffer, n);
    const int status = ::pclose(pipe);
    std::remove(input.c_str());
    if (status != 0) {
        ADD_FAILURE() << command << " failed with status " << status;
        return {};
    }

    std::vector<MetricValues> values;
    std::istringstream lines(output);
    std::string kind;
    MetricValues v;
    while (lines >> kind >> v[0] >> v[1] >> v[2] >> v[3]) values.push_back(v);
    EXPECT_EQ(values.size(), elements.size()) << "reference output:\n" << output;
    return values;
}

std::vector<Vec3> nodes(const std::array<Vec3, 8>& x) { return std::vector<Vec3>(x.begin(), x.end()); }
std::vector<Vec3> nodes(const std::array<Vec3, 4>& x) { return std::vector<Vec3>(x.begin(), x.end()); }

MetricValues ours(const Element& e, Convention c)
{
    if (e.hex) {
        std::array<Vec3, 8> x;
        std::copy(e.nodes.begin(), e.nodes.end(), x.begin());
        return hexMetrics(x, c);
    }
    std::array<Vec3, 4> x;
    std::copy(e.nodes.begin(), e.nodes.end(), x.begin());
    return quadMetrics(x, c);
}

/// The test set: distorted hexes (fixed seed), hexes with one node pushed through the
/// element, mirrored hexes, a hex with a zero-length edge; distorted and warped quads,
/// darts, a clockwise quad and a quad collapsed to a triangle.
std::vector<Element> makeElements()
{
    std::mt19937 rng(20240611);
    std::vector<Element> out;
    for (int n = 0; n < 24; ++n)
        out.push_back({true, nodes(randomHex(rng, n < 12 ? 0.15 : 0.35)), "distorted hex " + std::to_string(n)});
    for (double deg : {30.0, 60.0, 80.0, 100.0}) {
        // Top face twisted about the axis: the centre, not a corner, has the smallest Jacobian,
        // which only the Verdict convention sees.
        const double t = deg * M_PI / 180.0, c = std::cos(t), s = std::sin(t);
        std::array<Vec3, 8> x = boxHex(1, 1, 0.3);
        for (int k = 4; k < 8; ++k) {
            const Vec3 p = x[k] - Vec3(0.5, 0.5, 0);
            x[k] = Vec3(c * p.x() - s * p.y(), s * p.x() + c * p.y(), p.z()) + Vec3(0.5, 0.5, 0);
        }
        const auto r = randomRotation(rng);
        for (auto& p : x) p = r * p;
        out.push_back({true, nodes(x), "hex twisted by " + std::to_string(int(deg))});
    }
    for (int n = 0; n < 5; ++n) {
        // Push node n far through the centroid: its corner (at least) inverts.
        auto x = randomHex(rng, 0.1);
        Vec3 centre(0.0);
        for (const auto& p : x) centre += p / 8.0;
        x[n] = centre - 0.6 * (x[n] - centre);
        out.push_back({true, nodes(x), "hex with node " + std::to_string(n) + " pushed through"});
    }
    for (int n = 0; n < 2; ++n) {
        const auto x = randomHex(rng, 0.15);
        out.push_back({true, nodes(std::array<Vec3, 8>{{x[4], x[5], x[6], x[7], x[0], x[1], x[2], x[3]}}),
                       "mirrored hex " + std::to_string(n)});
    }
    {
        auto x = randomHex(rng, 0.1);
        x[5] = x[1];
        out.push_back({true, nodes(x), "hex with a zero-length edge"});
    }
    for (int n = 0; n < 12; ++n)
        out.push_back({false, nodes(randomQuad(rng, 0.2, n < 6 ? 0.0 : 0.2)), "distorted quad " + std::to_string(n)});
    out.push_back({false, {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.2, 0.2, 0), Vec3(0, 1, 0)}, "dart"});
    out.push_back({false, {Vec3(0, 0, 0), Vec3(2, 0.1, 0.3), Vec3(1.4, 1.2, 0.1), Vec3(1.1, 0.4, -0.2)}, "warped dart"});
    out.push_back({false, {Vec3(0, 0, 0), Vec3(0, 1, 0), Vec3(1, 1.2, 0), Vec3(1.1, 0, 0)}, "clockwise quad"});
    out.push_back({false, {Vec3(0, 0, 0), Vec3(1, 0, 0.1), Vec3(0.3, 0.9, 0), Vec3(0.3, 0.9, 0)}, "collapsed quad"});
    return out;
}

/// The reference values of makeElements(), computed once per test program (starting
/// python and VTK takes most of this test's time).
const std::vector<MetricValues>& referenceValues()
{
    static const std::vector<MetricValues> values = verdictReference(makeElements());
    return values;
}

} // namespace

TEST(VerdictReference, VerdictConventionMatchesVtkMeshQuality)
{
    const auto elements = makeElements();
    const auto& reference = referenceValues();
    ASSERT_EQ(reference.size(), elements.size());

    int hexes = 0, quads = 0, inverted = 0;
    for (size_t e = 0; e < elements.size(); ++e) {
        const MetricValues got = ours(elements[e], Convention::Verdict);
        const MetricValues& want = reference[e];
        (elements[e].hex ? hexes : quads)++;
        if (want[J] <= 0) ++inverted;
        for (int k = 0; k < kMetricCount; ++k) {
            // Verdict marks undefined values with VERDICT_DBL_MAX (1e30; VTK 9.1's hex and quad
            // condition report it divided by 3 or 2). We report kMetricUndefined there.
            if (want[k] >= 1e29) {
                EXPECT_FALSE(metricDefined(got[k])) << elements[e].what << " " << metricName(Metric(k));
                continue;
            }
            EXPECT_NEAR(got[k], want[k], 1e-6 * std::max(1.0, std::abs(want[k])))
                << elements[e].what << " " << metricName(Metric(k));
        }
    }
    EXPECT_GE(hexes, 20);
    EXPECT_GE(quads, 10);
    EXPECT_GE(inverted, 4) << "the set must contain inverted elements";
}

TEST(VerdictReference, WorstCornerAgreesWhereTheDefinitionsCoincide)
{
    // Worst corner and Verdict share the hex condition (max over 8 corners) and, for quads, the
    // Jacobian, scaled Jacobian and condition (same corners, same centre normal). Inverted
    // elements (Verdict Jacobian <= 0 at a corner) must be flagged with an undefined condition.
    const auto elements = makeElements();
    const auto& reference = referenceValues();
    ASSERT_EQ(reference.size(), elements.size());
    for (size_t e = 0; e < elements.size(); ++e) {
        const Element& el = elements[e];
        if (!el.hex && el.what == "collapsed quad") continue; // Verdict switches to a triangle there
        const MetricValues got = ours(el, Convention::WorstCorner);
        const MetricValues& want = reference[e];
        if (got[J] <= 0) {
            EXPECT_FALSE(metricDefined(got[K])) << el.what;
            EXPECT_GE(want[K], 1e29) << el.what << ": Verdict should also find an inverted corner";
            continue;
        }
        EXPECT_NEAR(got[K], want[K], 1e-6 * want[K]) << el.what;
        if (!el.hex) {
            EXPECT_NEAR(got[J], want[J], 1e-6 * std::max(1.0, std::abs(want[J]))) << el.what;
            EXPECT_NEAR(got[SJ], want[SJ], 1e-6) << el.what;
        }
    }
}
