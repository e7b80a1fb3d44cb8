find_package(GTest REQUIRED)
include(GoogleTest)

# Shared test helpers (mesh checks: manifold, conformity, Euler characteristic, ...).
file(GLOB support_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(vdbmesh_test_support STATIC ${support_sources})
target_include_directories(vdbmesh_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vdbmesh_test_support PUBLIC vdbmesh GTest::gtest)
target_compile_definitions(vdbmesh_test_support PRIVATE VDBMESH_BINARY_DIR="${PROJECT_BINARY_DIR}")

# One test program per stage folder: tests/<stage>/*.cpp -> test_<stage>.
file(GLOB stage_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${stage_dirs})
  get_filename_component(stage ${dir} NAME)
  if(IS_DIRECTORY ${dir} AND NOT stage STREQUAL "support" AND NOT stage STREQUAL "e2e"
     AND NOT stage STREQUAL "perf" AND NOT stage STREQUAL "data" AND NOT stage STREQUAL "fuzz")
    file(GLOB sources CONFIGURE_DEPENDS ${dir}/*.cpp)
    if(sources)
      add_executable(test_${stage} ${sources})
      target_link_libraries(test_${stage} PRIVATE vdbmesh_test_support GTest::gtest_main)
      target_compile_definitions(test_${stage} PRIVATE
        VDBMESH_SOURCE_DIR="${PROJECT_SOURCE_DIR}" VDBMESH_BINARY_DIR="${PROJECT_BINARY_DIR}")
      gtest_discover_tests(test_${stage} DISCOVERY_TIMEOUT 60)
    endif()
  endif()
endforeach()

# End-to-end tests: each tests/e2e/*.sh runs with the vdbmesh binary and the source dir.
file(GLOB e2e_scripts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/e2e/*.sh)
foreach(script ${e2e_scripts})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME e2e.${name} COMMAND bash ${script} $<TARGET_FILE:vdbmesh_cli> ${PROJECT_SOURCE_DIR})
endforeach()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/perf/CMakeLists.txt)
  add_subdirectory(perf)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()

# deal.II as a client (tests/e2e/dealii): built and run where deal.II is installed (setup.sh
# installs it). deal_ii_setup_target gives the program deal.II's own flags and libraries.
find_package(deal.II 9.3 QUIET HINTS /usr/share/cmake/deal.II)
if(deal.II_FOUND)
  add_executable(dealii_client e2e/dealii/dealii_client.cpp)
  deal_ii_setup_target(dealii_client)
  add_test(NAME e2e.dealii COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/dealii/run.sh
           $<TARGET_FILE:vdbmesh_cli> $<TARGET_FILE:dealii_client>)
else()
  message(STATUS "deal.II not found: the deal.II client test is not built")
endif()
