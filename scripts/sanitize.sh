#!/usr/bin/env bash
# Runs the test suite under sanitizers.
#   scripts/sanitize.sh asan [CTEST ARGS...]  AddressSanitizer + UndefinedBehaviorSanitizer
#                                             (VDBMESH_SANITIZE=ON) in build-asan
#   scripts/sanitize.sh tsan [CTEST ARGS...]  ThreadSanitizer (VDBMESH_TSAN=ON) in build-tsan,
#                                             by default on the parallel stages' tests, against
#                                             a oneTBB built with TSan from Debian's source
# TARGETS="test_inputs vdbmesh_cli" limits what is built (the whole suite takes long on two
# cores); CTEST ARGS (e.g. -R 'ReadRaw|e2e') limit what runs. Exit status: ctest's.
set -u
MODE=${1:-asan}
shift || true
SRC=$(cd "$(dirname "$0")/.." && pwd)
JOBS=${JOBS:-2}
case $MODE in
asan)
    BUILD=$SRC/build-asan
    options=(-DVDBMESH_SANITIZE=ON)
    # Leaks are errors; an UB report stops the test that caused it.
    export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}
    # One suppression: OpenVDB's own leak when a truncated .vdb throws mid-read (see the file).
    export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$SRC/tests/lsan.supp:print_suppressions=0}
    export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
    default_ctest=()
    ;;
tsan)
    BUILD=$SRC/build-tsan
    options=(-DVDBMESH_TSAN=ON)
    export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1:suppressions=$SRC/tests/tsan.supp}
    # Debian's libtbb is not instrumented: TSan cannot see its task hand-offs and reports races
    # in every parallel loop. Build the same oneTBB version from Debian's source package with
    # -fsanitize=thread (once, into the build dir) and run the tests against it.
    TBB_LIB=$BUILD/onetbb-tsan/lib
    if [ ! -e "$TBB_LIB/libtbb.so.12" ]; then
        mkdir -p "$BUILD/onetbb-src" "$BUILD/apt-lists/partial"
        ( cd "$BUILD/onetbb-src" || exit 2
          # A private source list and package index: the system's apt configuration is untouched.
          printf 'deb-src http://deb.debian.org/debian bookworm main\n' >"$BUILD/sources.list"
          apt_opts=(-o "Dir::Etc::SourceList=$BUILD/sources.list" -o "Dir::Etc::SourceParts=-"
                    -o "Dir::State::Lists=$BUILD/apt-lists" -o "APT::Sandbox::User=root")
          apt-get "${apt_opts[@]}" update >/dev/null &&
              apt-get "${apt_opts[@]}" source --download-only "onetbb=$(dpkg-query -W -f='${source:Version}' libtbb-dev)" >/dev/null &&
              tar xf onetbb_*.orig.tar.* ) ||
            { echo "sanitize.sh: cannot fetch Debian's onetbb source (needs the package archive)" >&2; exit 2; }
        tbb_src=$(ls -d "$BUILD"/onetbb-src/oneTBB-*/ | head -1)
        cmake -S "$tbb_src" -B "$BUILD/onetbb-build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTBB_SANITIZE=thread \
            -DTBB_STRICT=OFF -DCMAKE_CXX_FLAGS="-Wno-error=tsan -Wno-tsan" -DTBB_TEST=OFF -DTBB_EXAMPLES=OFF \
            -DTBBMALLOC_BUILD=OFF >"$BUILD/onetbb-configure.log" 2>&1 &&
            cmake --build "$BUILD/onetbb-build" -j "$JOBS" >"$BUILD/onetbb-build.log" 2>&1 ||
            { echo "sanitize.sh: building an instrumented oneTBB failed (see $BUILD/onetbb-build.log)" >&2; exit 2; }
        mkdir -p "$TBB_LIB"
        cp -P "$BUILD"/onetbb-build/*/libtbb.so* "$TBB_LIB"/
    fi
    # Through the run path of our binaries, not LD_LIBRARY_PATH: tools the tests run (gmsh,
    # vdb_tool) must keep the system's library.
    options+=("-DCMAKE_BUILD_RPATH=$TBB_LIB")
    # The stages that run TBB loops.
    default_ctest=(-R '^(DualContour|StartingLevel|RealMeshes|Refine|Adapt|Templates|ErrorField|Smooth\.|SmoothScan|BufferLayer|VertexKinds)')
    ;;
*)
    echo "usage: $0 asan|tsan [ctest args...]" >&2
    exit 2
    ;;
esac
mkdir -p "$BUILD"
cmake -S "$SRC" -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo "${options[@]}" >"$BUILD/configure.log" 2>&1 ||
    { cat "$BUILD/configure.log"; exit 2; }
if [ -n "${TARGETS:-}" ]; then
    for t in $TARGETS; do cmake --build "$BUILD" --target "$t" -j "$JOBS" || exit 2; done
else
    cmake --build "$BUILD" -j "$JOBS" || exit 2
fi
cd "$BUILD" || exit 2
if [ $# -gt 0 ]; then
    ctest --output-on-failure "$@"
else
    ctest --output-on-failure "${default_ctest[@]}"
fi
