/// @file Parser.h
/// @brief The command-line grammar of `vdbmesh`, independent of the meshing library:
/// a table of actions (name, description, typed options with defaults), and a parser that
/// turns `argv` into a flat list of actions with validated values.
///
/// The grammar follows OpenVDB's `vdb_tool`:
/// - actions are chained: `-action key=value ... -action ...`;
/// - a unique prefix of an action or option name is enough (`-sph rad=2`); an unknown or
///   ambiguous name is a UsageError that names it and suggests the nearest valid name;
/// - a bare word goes to the action's anonymous option (`-read a.vdb` == `-read files=a.vdb`);
/// - `-for i=0,10,2 ... -end` and `-each s=a,b,c ... -end` repeat their body, replacing
///   `{$i}` in later arguments by the loop value (and `{#i}` by the iteration counter);
///   the end of a `-for` range is exclusive, as in vdb_tool;
/// - `-config FILE` splices the arguments stored in FILE (written by formatConfig) in place.
///
/// Loops and config files are expanded before anything runs, so every usage error is found
/// before the first action does any work.
#pragma once

#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace vdbmesh {
namespace cli {

/// What a value must look like; checked when the command line is parsed.
enum class ValueType {
    String, ///< anything non-empty
    Int,    ///< a whole number
    Double, ///< a finite real number
    Bool,   ///< 1|0|true|false|on|off|yes|no
    Vec3,   ///< X,Y,Z or (X,Y,Z), or one number for all three
    Int3,   ///< three whole numbers X,Y,Z
    Choice, ///< one of OptionSpec::choices
    List    ///< comma separated items; repeated occurrences append
};

/// One option of an action.
struct OptionSpec {
    std::string name;
    ValueType type = ValueType::String;
    std::string defaultValue;          ///< empty: unset unless given
    std::string doc;                   ///< one line
    std::vector<std::string> choices;  ///< ValueType::Choice only
};

/// One action: its names (the first is canonical, the others aliases), a one-line
/// description, its options, and the option that receives bare words (if any).
struct ActionSpec {
    std::vector<std::string> names;
    std::string brief;
    std::vector<OptionSpec> options;
    std::string anonymous;             ///< option name for bare words; empty: none

    const std::string& name() const { return names.front(); }
    const OptionSpec* findOption(const std::string& exactName) const;
};

/// All actions a tool knows, in help order. Lookups accept unique prefixes.
class ActionTable {
public:
    explicit ActionTable(std::vector<ActionSpec> actions);

    const std::vector<ActionSpec>& actions() const { return mActions; }

    /// The action named @a word (without its dash): an exact name or alias first, else the
    /// only action whose name or alias starts with it. Throws UsageError otherwise.
    const ActionSpec& resolve(const std::string& word) const;

    /// The option of @a action named @a key, exact or by unique prefix. Throws UsageError.
    static const OptionSpec& resolveOption(const ActionSpec& action, const std::string& key);

private:
    std::vector<ActionSpec> mActions;
};

/// One action of the command line with the values its options were given.
class ParsedAction {
public:
    explicit ParsedAction(const ActionSpec* spec = nullptr) : mSpec(spec) {}

    const ActionSpec& spec() const { return *mSpec; }
    const std::string& name() const { return mSpec->name(); }

    /// True when the option was given on the command line (not just defaulted).
    bool isSet(const std::string& option) const { return mValues.count(option) > 0; }
    /// The given value, else the default, else nothing.
    std::optional<std::string> value(const std::string& option) const;
    /// The values given explicitly, by option name.
    const std::map<std::string, std::string>& givenValues() const { return mValues; }

    // Typed access. The values were checked at parse time, so these throw only for a
    // programming error (unknown option, or a required value without default).
    std::string getString(const std::string& option) const;
    int getInt(const std::string& option) const;
    double getDouble(const std::string& option) const;
    bool getBool(const std::string& option) const;
    std::array<double, 3> getVec3(const std::string& option) const;
    std::array<int, 3> getInt3(const std::string& option) const;
    std::vector<std::string> getList(const std::string& option) const;
    std::optional<double> optDouble(const std::string& option) const;
    std::optional<int> optInt(const std::string& option) const;

    /// Sets (or, for a List, appends to) an option after checking the value's type.
    /// Throws UsageError naming the action, the option and the expected type.
    void set(const OptionSpec& option, const std::string& value);

    /// The action as one line of arguments: `-name key=value ...` (given values only,
    /// in table order, quoted when they contain blanks), as formatConfig writes it.
    std::string toString() const;

    bool operator==(const ParsedAction& other) const
    {
        return mSpec == other.mSpec && mValues == other.mValues;
    }

private:
    const OptionSpec& option(const std::string& name) const;

    const ActionSpec* mSpec;
    std::map<std::string, std::string> mValues;
};

/// Parses a command line (without the program name) into actions: expands -config files,
/// -for / -each loops and {$var} substitutions, resolves names, checks value types.
/// Throws UsageError (bad command line) or InputError (unreadable config file).
std::vector<ParsedAction> parseCommandLine(const ActionTable& table,
                                           const std::vector<std::string>& args);

/// Splits the text of a config file into arguments: blanks separate, `#` at the start of an
/// argument comments out the rest of the line, double quotes group (with \" and \\ escapes).
/// @a source names the file in error messages.
std::vector<std::string> splitConfigText(const std::string& text, const std::string& source);

/// A config file replaying @a actions: a comment header, then one action per line.
std::string formatConfig(const std::vector<ParsedAction>& actions, const std::string& version);

/// Help for all actions (@a only empty) or for the listed ones (names resolved as usual).
std::string formatHelp(const ActionTable& table, const std::vector<std::string>& only,
                       const std::string& program, const std::string& version);

/// Levenshtein distance between @a a and @a b (insertions, deletions, substitutions).
size_t editDistance(const std::string& a, const std::string& b);

/// The candidate nearest to @a word by edit distance (ties: the first), or empty.
std::string nearest(const std::string& word, const std::vector<std::string>& candidates);

/// A short name for the type, as used in error messages ("an integer", "X,Y,Z", ...).
std::string describeType(const OptionSpec& option);

} // namespace cli
} // namespace vdbmesh
