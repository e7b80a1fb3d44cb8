# Benchmarks: not part of the default test set (run them with scripts/bench.sh).
add_executable(bench_contour bench_contour.cpp)
target_link_libraries(bench_contour PRIVATE vdbmesh)
add_executable(profile_contour profile_contour.cpp)
target_link_libraries(profile_contour PRIVATE vdbmesh)

# The paper's Fig. 17 table (inputs, chosen level, uniform / adaptive element counts and times).
add_executable(fig17_table fig17_table.cpp)
target_link_libraries(fig17_table PRIVATE vdbmesh)
target_compile_definitions(fig17_table PRIVATE VDBMESH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Bit-exact digest of the contouring output on fixed cases: diff it before and after a change.
add_executable(contour_digest contour_digest.cpp)
target_link_libraries(contour_digest PRIVATE vdbmesh)
