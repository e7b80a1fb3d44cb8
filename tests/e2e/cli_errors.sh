#!/usr/bin/env bash
# Bad command lines: exit code 2, one line "vdbmesh: error: ..." on stderr naming the problem,
# and no output file left behind. Usage: cli_errors.sh VDBMESH SOURCE_DIR
set -u
VDBMESH=$1
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
failures=0

# expect CODE PATTERN ARGS...: runs vdbmesh ARGS, checks the exit code, that stderr
# ending in one "vdbmesh: error:" line (for code 2) and that it contains PATTERN (fixed string).
expect() {
    local code=$1 pattern=$2
    shift 2
    "$VDBMESH" "$@" >"$T/out" 2>"$T/err"
    local rc=$?
    # Notes printed by actions that ran before the error may precede it; the error itself is
    # one line, and the last.
    local lines
    lines=$(grep -c '^vdbmesh: error: ' "$T/err")
    if [ "$rc" -ne "$code" ]; then
        echo "FAIL: vdbmesh $*: exit $rc, expected $code; stderr: $(cat "$T/err")"
        failures=$((failures + 1))
    elif [ "$code" -eq 2 ] && { [ "$lines" -ne 1 ] || ! tail -n 1 "$T/err" | grep -q '^vdbmesh: error: '; }; then
        echo "FAIL: vdbmesh $*: expected one 'vdbmesh: error:' line, got: $(cat "$T/err")"
        failures=$((failures + 1))
    elif ! grep -qF -- "$pattern" "$T/err" "$T/out"; then
        echo "FAIL: vdbmesh $*: output lacks '$pattern'; stderr: $(cat "$T/err")"
        failures=$((failures + 1))
    fi
}

# absent FILE...: fails when any file exists.
absent() {
    for f in "$@"; do
        if [ -e "$f" ]; then
            echo "FAIL: $f was left behind after an error"
            failures=$((failures + 1))
        fi
    done
}

expect 2 "no action given"
expect 2 "unknown action '-sphre' (did you mean -sphere?)" -sphre
expect 2 "'-q' is ambiguous" -sphere -q
expect 2 "an action must come first" a.vdb
expect 2 "-quad: level=abc: expected auto or a whole number" -sphere voxel=0.1 -quad level=abc -write "$T/a.obj"
absent "$T/a.obj"
expect 2 "-quad: unknown option 'lvel' (did you mean level?)" -sphere -quad lvel=1
expect 2 "-hex: option 'i' is ambiguous" -sphere -hex i=0
expect 2 "-write: no mesh on the stack" -sphere voxel=0.1 -write "$T/b.vtu"
expect 2 "-smooth: tether= must be 0 or more" -sphere voxel=0.1 -hex -smooth tether=-1 -write "$T/t.vtu"
absent "$T/t.vtu"
absent "$T/b.vtu"
expect 2 "-quad: no volume on the stack" -quad -write "$T/c.obj"
absent "$T/c.obj"
expect 2 "vdb=3 but the stack holds 1 volume" -sphere -quad vdb=3
expect 2 "region=interval needs iso2=" -sphere -hex region=interval
expect 2 "iso2= is only used with region=interval" -sphere -hex iso2=1
expect 2 "sphere= is only used with region=exterior" -sphere -hex sphere=3
expect 2 "missing -end" -for i=0,2 -sphere
expect 2 "undefined variable 'j'" -sphere radius={\$j}
expect 2 "cannot open the config file" -config "$T/none.txt"
expect 2 "cannot write a quad mesh as '.xyz'" -sphere voxel=0.1 -quad -write "$T/d.xyz"
# A usage error late in the line stops the run before anything is written.
expect 2 "geo=4 but the stack holds 1 mesh" -sphere voxel=0.1 -quad -write "$T/e.obj" -write geo=4 "$T/f.obj"
absent "$T/e.obj" "$T/f.obj"
# An input error after a write: the run removes what it wrote.
expect 2 "missing.vdb" -sphere voxel=0.1 -quad -write "$T/g.obj" -read "$T/missing.vdb"
absent "$T/g.obj"

expect 2 "unknown action '-hexx' (did you mean -hex?)" -help hexx

# Loops that would expand without bound stop before anything runs.
expect 2 "the loops run more than 1000000 iterations" -for i=0,100000 -for j=0,100000 -end -end
expect 2 "expands to more than 1000000 arguments" -for i=0,1000 -for j=0,1000 -sphere radius=1 voxel=0.1 -end -end
# The memory budget: a malformed value is a usage error found before any work.
expect 2 "-hex: memory=lots: expected a size in GiB" -sphere voxel=0.1 -hex memory=lots -write "$T/h.vtu"
absent "$T/h.vtu"
expect 2 "-read: memory=-2: expected a size" -read x.vdb memory=-2

# Informational actions succeed and print to stdout.
expect 0 "" -help
grep -q -- "-quad" "$T/out" || { echo "FAIL: -help does not list -quad"; failures=$((failures + 1)); }
expect 0 "" -help quad
grep -q -- "-hex" "$T/out" && { echo "FAIL: -help quad also shows -hex"; failures=$((failures + 1)); }
expect 0 "vdbmesh " -version

if [ "$failures" -ne 0 ]; then
    echo "$failures check(s) failed"
    exit 1
fi
echo "cli_errors: all checks passed"
