cmake_minimum_required(VERSION 3.18)
project(vdbmesh VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VDBMESH_BUILD_TESTS "Build the tests" ON)
option(VDBMESH_WITH_ITK "Read NIfTI/NRRD/MetaImage/DICOM through ITK" ON)
option(VDBMESH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

option(VDBMESH_TSAN "Build with ThreadSanitizer (for the parallel stages)" OFF)

if(VDBMESH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(VDBMESH_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

# OpenVDB ships its Find module in its own folder on Debian.
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)
find_package(TBB REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(ZLIB REQUIRED)

# One library per stage (vdbmesh/<stage>/), so each stage builds and tests on its own;
# vdbmesh::vdbmesh links them all.
set(VDBMESH_STAGES)
function(vdbmesh_stage name)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/vdbmesh/${name}/*.cpp)
  file(GLOB itk_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/vdbmesh/${name}/*Itk*.cpp)
  if(itk_sources)
    list(REMOVE_ITEM sources ${itk_sources})
  endif()
  if(NOT sources)
    return() # a stage folder with no sources yet
  endif()
  add_library(vdbmesh_${name} ${sources})
  target_include_directories(vdbmesh_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}> $<INSTALL_INTERFACE:include>)
  target_link_libraries(vdbmesh_${name} PUBLIC ${ARGN})
  # Calls inside a stage bind locally (no PLT calls between its own inline helpers).
  target_compile_options(vdbmesh_${name} PRIVATE -fno-semantic-interposition)
  set(VDBMESH_STAGES ${VDBMESH_STAGES} vdbmesh_${name} PARENT_SCOPE)
  set(itk_sources_${name} ${itk_sources} PARENT_SCOPE)
endfunction()

vdbmesh_stage(core OpenVDB::openvdb TBB::tbb Eigen3::Eigen)
vdbmesh_stage(inputs vdbmesh_core ZLIB::ZLIB)
vdbmesh_stage(outputs vdbmesh_core ZLIB::ZLIB)
include(cmake/Exodus.cmake)
vdbmesh_stage(quality vdbmesh_core ZLIB::ZLIB)
vdbmesh_stage(contour vdbmesh_core)
vdbmesh_stage(refine vdbmesh_contour ZLIB::ZLIB)
vdbmesh_stage(smooth vdbmesh_contour vdbmesh_quality)
# The point kernel's loops vectorize only if a square root need not set errno and a masked
# division need not trap; no fused multiply-adds, so its AVX2 clone and its default one give
# the same bits.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/vdbmesh/smooth/PointKernel.cpp PROPERTIES
  COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math;-ffp-contract=off")
# No fused multiply-adds in the QEF's four-lane solve either: its lanes must give solve()'s bits.
# (Its vector helpers are always inlined, so the AVX argument-passing note does not apply.)
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/vdbmesh/contour/QefBatch.cpp PROPERTIES
  COMPILE_OPTIONS "-ffp-contract=off;-Wno-psabi")

if(VDBMESH_WITH_ITK)
  find_package(ITK QUIET COMPONENTS ITKIOImageBase ITKIONIFTI ITKIONRRD ITKIOMeta ITKIOGDCM ITKIORAW)
  if(ITK_FOUND)
    include(${ITK_USE_FILE})
    target_sources(vdbmesh_inputs PRIVATE ${itk_sources_inputs})
    target_link_libraries(vdbmesh_inputs PRIVATE ${ITK_LIBRARIES})
    target_compile_definitions(vdbmesh_inputs PUBLIC VDBMESH_HAVE_ITK=1)
    message(STATUS "vdbmesh: ITK ${ITK_VERSION} found, medical image formats enabled")
  else()
    message(STATUS "vdbmesh: ITK not found, medical image formats disabled")
  endif()
endif()

add_library(vdbmesh INTERFACE)
add_library(vdbmesh::vdbmesh ALIAS vdbmesh)
target_link_libraries(vdbmesh INTERFACE ${VDBMESH_STAGES})
# An instrumented install needs its sanitizer runtime in every program that links it.
if(VDBMESH_SANITIZE)
  target_link_options(vdbmesh INTERFACE -fsanitize=address,undefined)
endif()
if(VDBMESH_TSAN)
  target_link_options(vdbmesh INTERFACE -fsanitize=thread)
endif()

add_subdirectory(cmd)

if(VDBMESH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Install with a package config so other projects can find_package(vdbmesh).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS vdbmesh ${VDBMESH_STAGES} EXPORT vdbmeshTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY vdbmesh/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vdbmesh FILES_MATCHING PATTERN "*.h")
install(EXPORT vdbmeshTargets NAMESPACE vdbmesh:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vdbmesh)
configure_package_config_file(cmake/vdbmeshConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/vdbmeshConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vdbmesh)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/vdbmeshConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/vdbmeshConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/vdbmeshConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vdbmesh)
