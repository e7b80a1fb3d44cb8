/// @file TestParser.cpp
/// @brief The vdbmesh command-line grammar: name resolution by prefix, suggestions, value
/// checks, loops and substitution, config files, help generated from the action table.
#include "../../cmd/Actions.h"
#include "../../cmd/Parser.h"

#include "vdbmesh/core/Error.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

using namespace vdbmesh;
using namespace vdbmesh::cli;

namespace {

std::vector<ParsedAction> parse(const std::vector<std::string>& args)
{
    return parseCommandLine(actionTable(), args);
}

/// The UsageError message of parsing @a args; fails the test when parsing succeeds.
std::string usageError(const std::vector<std::string>& args)
{
    try {
        parse(args);
    } catch (const UsageError& e) {
        return e.what();
    }
    ADD_FAILURE() << "no UsageError for the command line";
    return "";
}

bool contains(const std::string& text, const std::string& part)
{
    return text.find(part) != std::string::npos;
}

std::string tempPath(const std::string& name)
{
    return ::testing::TempDir() + "vdbmesh_cli_" + name;
}

/// @a text with every run of blanks and newlines made one space (help text is wrapped).
std::string collapsed(const std::string& text)
{
    std::string out;
    for (char c : text) {
        const bool blank = c == ' ' || c == '\n';
        if (!blank) out += c;
        else if (!out.empty() && out.back() != ' ') out += ' ';
    }
    return out;
}

void writeFile(const std::string& path, const std::string& text)
{
    std::ofstream(path) << text;
}

} // namespace

TEST(CliNames, ExactPrefixAndAliasResolveActions)
{
    const auto actions = parse({"-sph", "-i", "a.vdb", "-qual"});
    ASSERT_EQ(actions.size(), 3u);
    EXPECT_EQ(actions[0].name(), "sphere");
    EXPECT_EQ(actions[1].name(), "read");
    EXPECT_EQ(actions[2].name(), "quality");
    EXPECT_EQ(parse({"--hex"})[0].name(), "hex");
}

TEST(CliNames, AmbiguousActionListsTheCandidates)
{
    const std::string msg = usageError({"-sphere", "-q"});
    EXPECT_TRUE(contains(msg, "'-q' is ambiguous")) << msg;
    EXPECT_TRUE(contains(msg, "-quad")) << msg;
    EXPECT_TRUE(contains(msg, "-quality")) << msg;
}

TEST(CliNames, UnknownActionSuggestsTheNearest)
{
    EXPECT_TRUE(contains(usageError({"-sphre"}), "unknown action '-sphre' (did you mean -sphere?)"));
    EXPECT_TRUE(contains(usageError({"-wirte", "a.obj"}), "did you mean -write?"));
}

TEST(CliNames, OptionPrefixesResolveAndExactNamesWin)
{
    const auto a = parse({"-torus", "rad=2", "mi=0.5", "-hex", "iso=0.1", "reg=interval", "iso2=1"});
    EXPECT_EQ(a[0].getDouble("radius"), 2.0);
    EXPECT_EQ(a[0].getDouble("minor"), 0.5);
    // "iso" is the exact name of one option and a prefix of "iso2": the exact name wins.
    EXPECT_EQ(a[1].getDouble("iso"), 0.1);
    EXPECT_EQ(a[1].getString("region"), "interval");
    EXPECT_EQ(a[1].getDouble("iso2"), 1.0);
}

TEST(CliNames, AmbiguousAndUnknownOptionsNameActionAndSuggest)
{
    const std::string ambiguous = usageError({"-sphere", "-hex", "i=1"});
    EXPECT_TRUE(contains(ambiguous, "-hex: option 'i' is ambiguous")) << ambiguous;
    EXPECT_TRUE(contains(ambiguous, "iso, iso2")) << ambiguous;
    const std::string unknown = usageError({"-sphere", "-quad", "lvel=1"});
    EXPECT_TRUE(contains(unknown, "-quad: unknown option 'lvel' (did you mean level?)")) << unknown;
    EXPECT_TRUE(contains(usageError({"-print", "x=1"}), "-print: takes no options"));
}

TEST(CliValues, DefaultsAndGivenValuesAreTyped)
{
    const auto a = parse({"-box", "half=(1,2,3)", "center=0.5", "-quad", "project=false"});
    EXPECT_EQ(a[0].getVec3("half"), (std::array<double, 3>{1, 2, 3}));
    EXPECT_EQ(a[0].getVec3("center"), (std::array<double, 3>{0.5, 0.5, 0.5}));
    EXPECT_EQ(a[0].getDouble("voxel"), 0.05); // the table's default
    EXPECT_FALSE(a[0].isSet("voxel"));
    EXPECT_FALSE(a[1].getBool("project"));
    EXPECT_EQ(a[1].getString("level"), "auto");
    EXPECT_EQ(a[1].getInt("maxlevel"), 6);
    EXPECT_FALSE(a[1].optDouble("iso").has_value());
}

TEST(CliValues, MalformedValuesNameActionOptionAndType)
{
    EXPECT_EQ(usageError({"-sphere", "-quad", "maxlevel=abc"}), "-quad: maxlevel=abc: expected an integer");
    EXPECT_EQ(usageError({"-sphere", "-quad", "maxlevel=1.5"}), "-quad: maxlevel=1.5: expected an integer");
    EXPECT_TRUE(contains(usageError({"-sphere", "radius=1x"}), "-sphere: radius=1x: expected a number"));
    EXPECT_TRUE(contains(usageError({"-sphere", "radius=inf"}), "expected a number"));
    EXPECT_TRUE(contains(usageError({"-sphere", "center=1,2"}), "-sphere: center=1,2: expected a vector"));
    EXPECT_TRUE(contains(usageError({"-read", "a.raw", "dims=4,4,x"}), "expected three integers"));
    EXPECT_TRUE(contains(usageError({"-sphere", "-quad", "project=maybe"}), "expected a boolean"));
    EXPECT_TRUE(contains(usageError({"-sphere", "-quad", "level="}), "-quad: level= has no value"));
    EXPECT_TRUE(contains(usageError({"-sphere", "=1"}), "no option name before '='"));
}

TEST(CliValues, ChoicesResolveByPrefixAndSuggest)
{
    EXPECT_EQ(parse({"-hex", "region=ext"})[0].getString("region"), "exterior");
    EXPECT_TRUE(contains(usageError({"-hex", "region=inter"}), "ambiguous, could be interior or interval"));
    const std::string msg = usageError({"-read", "a.vdb", "inside=abve"});
    EXPECT_TRUE(contains(msg, "-read: inside=abve: expected one of below|above (did you mean above?)"))
        << msg;
}

TEST(CliValues, BareWordsAreFilesAndListsAppend)
{
    const auto a = parse({"-read", "a.vdb", "files=b.vdb", "c.vdb", "-write", "x.vtu", "y.txt"});
    EXPECT_EQ(a[0].getList("files"), (std::vector<std::string>{"a.vdb", "b.vdb", "c.vdb"}));
    EXPECT_EQ(a[1].getList("files"), (std::vector<std::string>{"x.vtu", "y.txt"}));
    // -read a.vdb is -read files=a.vdb.
    EXPECT_EQ(parse({"-read", "a.vdb"})[0], parse({"-read", "files=a.vdb"})[0]);
}

TEST(CliValues, MisplacedWordsAndRepeatedOptionsAreErrors)
{
    EXPECT_TRUE(contains(usageError({"a.vdb"}), "an action must come first"));
    EXPECT_TRUE(contains(usageError({"-sphere", "-quad", "foo"}), "-quad: unexpected argument 'foo'"));
    EXPECT_TRUE(contains(usageError({"-sphere", "voxel=1", "vox=2"}), "voxel given twice"));
    EXPECT_TRUE(contains(usageError({"-write", "a,,b"}), "expected a comma separated list"));
}

TEST(CliLoops, ForSubstitutesValuesAndCounters)
{
    const auto a = parse({"-for", "i=0,10,4", "-sphere", "radius={$i}", "-write", "s{#i}_{$i}.obj", "-end"});
    ASSERT_EQ(a.size(), 6u); // 0, 4, 8 (end excluded)
    EXPECT_EQ(a[0].getDouble("radius"), 0);
    EXPECT_EQ(a[2].getDouble("radius"), 4);
    EXPECT_EQ(a[4].getDouble("radius"), 8);
    EXPECT_EQ(a[5].getList("files"), (std::vector<std::string>{"s2_8.obj"}));
}

TEST(CliLoops, ForRangesDefaultStepFractionsAndDescending)
{
    EXPECT_EQ(parse({"-for", "i=0,3", "-sphere", "-end"}).size(), 3u);
    const auto f = parse({"-for", "r=0.1,0.4,0.1", "-sphere", "radius={$r}", "-end"});
    ASSERT_EQ(f.size(), 3u);
    EXPECT_EQ(f[2].getString("radius"), "0.3"); // START + k*STEP, printed short
    const auto d = parse({"-for", "i=3,0,-1", "-sphere", "radius={$i}", "-end"});
    ASSERT_EQ(d.size(), 3u);
    EXPECT_EQ(d[2].getString("radius"), "1");
    EXPECT_TRUE(parse({"-for", "i=2,2", "-sphere", "-end"}).empty());
}

TEST(CliLoops, EachAndNestedLoops)
{
    const auto a = parse({"-each", "s=sphere,torus", "-for", "l=0,2", "-read", "{$s}.vdb",
                          "-quad", "level={$l}", "-end", "-end"});
    ASSERT_EQ(a.size(), 8u);
    EXPECT_EQ(a[0].getList("files")[0], "sphere.vdb");
    EXPECT_EQ(a[3].getString("level"), "1");
    EXPECT_EQ(a[4].getList("files")[0], "torus.vdb");
    // An inner range may use the outer variable.
    const auto t = parse({"-for", "n=1,3", "-for", "k=0,{$n}", "-sphere", "-end", "-end"});
    EXPECT_EQ(t.size(), 3u); // 1 + 2
}

TEST(CliLoops, LoopErrors)
{
    EXPECT_TRUE(contains(usageError({"-for", "i=0,3", "-sphere"}), "missing -end"));
    EXPECT_TRUE(contains(usageError({"-sphere", "-end"}), "-end without a matching -for"));
    EXPECT_TRUE(contains(usageError({"-for", "i=0,3,0", "-sphere", "-end"}), "STEP must not be zero"));
    EXPECT_TRUE(contains(usageError({"-for", "i=0,x", "-sphere", "-end"}), "'x' is not a number"));
    EXPECT_TRUE(contains(usageError({"-for", "0,3", "-sphere", "-end"}), "expected one VARIABLE=VALUES"));
    EXPECT_TRUE(contains(usageError({"-each", "s=a,,b", "-sphere", "-end"}), "empty value"));
    EXPECT_TRUE(contains(usageError({"-for", "i=0,1e9", "-sphere", "-end"}), "iterations"));
    // Variables are scoped to their loop.
    const std::string msg = usageError({"-for", "i=0,2", "-sphere", "-end", "-sphere", "radius={$i}"});
    EXPECT_TRUE(contains(msg, "undefined variable 'i'")) << msg;
    EXPECT_TRUE(contains(usageError({"-for", "i=0,2", "-sphere", "radius={$i:1:+}", "-end"}),
                         "only {$name} and {#name}"));
}

TEST(CliConfig, SplitHandlesCommentsAndQuotes)
{
    const auto args = splitConfigText("# header\n-read \"my scan.raw\" dims=4,4,4 # note\n"
                                      "  -write \"a\\\"b.vtu\"\n", "cfg.txt");
    EXPECT_EQ(args, (std::vector<std::string>{"-read", "my scan.raw", "dims=4,4,4", "-write", "a\"b.vtu"}));
    try {
        splitConfigText("-read\n\"open", "cfg.txt");
        ADD_FAILURE() << "no error for an unterminated quote";
    } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()), "cfg.txt: line 2: unterminated quote (close it with \")");
    }
}

TEST(CliConfig, FormatThenParseGivesTheSamePipeline)
{
    const auto original = parse({"-read", "my scan.raw", "dims=8,8,8", "iso=100", "inside=ab",
                                 "-for", "l=0,2", "-hex", "level={$l}", "reg=interval", "iso2=200",
                                 "-end", "-quality", "conv=verdict", "-write", "a.vtu", "b.msh"});
    const std::string text = formatConfig(original, toolVersion());
    const auto replayed = parse(splitConfigText(text, "pipeline.txt"));
    ASSERT_EQ(replayed.size(), original.size());
    for (size_t i = 0; i < original.size(); ++i) EXPECT_EQ(replayed[i], original[i]) << i;
    EXPECT_TRUE(contains(text, "-hex level=1 region=interval iso2=200\n")) << text; // written with full names
    EXPECT_TRUE(contains(text, "\"files=my scan.raw\"")) << text;
}

TEST(CliConfig, ConfigFilesAreSplicedInPlace)
{
    const std::string path = tempPath("splice.txt");
    writeFile(path, "# test\n-sphere radius=2\n-quad level={$l}\n");
    const auto a = parse({"-for", "l=0,2", "-config", path, "-end", "-write", "x.obj"});
    ASSERT_EQ(a.size(), 5u);
    EXPECT_EQ(a[0].getDouble("radius"), 2);
    EXPECT_EQ(a[3].getString("level"), "1");
    EXPECT_EQ(a[4].name(), "write");
    std::remove(path.c_str());
}

TEST(CliConfig, MissingAndSelfIncludingConfigsAreErrors)
{
    const std::string missing = tempPath("does_not_exist.txt");
    try {
        parse({"-config", missing});
        ADD_FAILURE() << "no error for a missing config";
    } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()), missing + ": cannot open the config file (check the path)");
    }
    const std::string self = tempPath("self.txt");
    writeFile(self, "-sphere\n-config " + self + "\n");
    EXPECT_TRUE(contains(usageError({"-config", self}), "nested more than"));
    std::remove(self.c_str());
    EXPECT_TRUE(contains(usageError({"-config"}), "-config: no file given"));
}

TEST(CliHelp, GeneratedFromTheTable)
{
    const std::string all = formatHelp(actionTable(), {}, "vdbmesh", toolVersion());
    for (const auto& action : actionTable().actions()) {
        EXPECT_TRUE(contains(all, "\n-" + action.name())) << action.name();
        EXPECT_TRUE(contains(collapsed(all), collapsed(action.brief))) << action.name();
        for (const auto& option : action.options) {
            EXPECT_TRUE(contains(all, "    " + option.name + "=" + option.defaultValue)) << option.name;
        }
    }
    const std::string quad = formatHelp(actionTable(), {"quad"}, "vdbmesh", toolVersion());
    EXPECT_TRUE(contains(quad, "-quad")) << quad;
    EXPECT_TRUE(contains(quad, "    level=auto")) << quad;
    EXPECT_FALSE(contains(quad, "-hex")) << quad;
    EXPECT_THROW(formatHelp(actionTable(), {"hexx"}, "vdbmesh", ""), UsageError);
    // -help takes action names as bare words.
    EXPECT_EQ(parse({"-help", "quad", "hex"})[0].getList("actions"), (std::vector<std::string>{"quad", "hex"}));
}

TEST(CliTable, EveryDefaultPassesItsOwnTypeCheck)
{
    for (const auto& action : actionTable().actions()) {
        for (const auto& option : action.options) {
            if (option.defaultValue.empty()) continue;
            ParsedAction a(&action);
            EXPECT_NO_THROW(a.set(option, option.defaultValue)) << action.name() << " " << option.name;
        }
    }
}

TEST(CliTable, DuplicateNamesAreRejected)
{
    EXPECT_THROW(ActionTable({{{"a", "b"}, "x", {}, ""}, {{"b"}, "y", {}, ""}}), std::logic_error);
    EXPECT_THROW(ActionTable({{{"a"}, "x", {}, "files"}}), std::logic_error);
}

TEST(CliText, EditDistanceAndNearest)
{
    EXPECT_EQ(editDistance("", "abc"), 3u);
    EXPECT_EQ(editDistance("kitten", "sitting"), 3u);
    EXPECT_EQ(editDistance("level", "level"), 0u);
    EXPECT_EQ(editDistance("lvel", "level"), 1u);
    EXPECT_EQ(nearest("sphre", {"box", "sphere", "torus"}), "sphere");
    EXPECT_EQ(nearest("x", {}), "");
}
