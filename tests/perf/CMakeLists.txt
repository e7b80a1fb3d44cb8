# Benchmarks: not part of the default test set (run them with scripts/bench.sh).
add_executable(bench_contour bench_contour.cpp)
target_link_libraries(bench_contour PRIVATE vdbmesh)
