# @file Exodus.cmake
# @brief Optional Exodus II (.exo) output for vdbmesh_outputs.
#
# Included from the top-level CMakeLists.txt after vdbmesh_stage(outputs ...). When the Exodus II
# C library (Debian: libexodusii-dev, which needs libnetcdf-dev for netcdf.h) is found, it adds
# WriteExodus.cpp's dependency and defines VDBMESH_HAVE_EXODUS=1; otherwise ".exo" reports that
# the build has no Exodus II support. Set VDBMESH_WITH_EXODUS=OFF to build without it anyway.
#
# Only the Exodus library is linked: vdbmesh calls no netCDF function itself, and Debian's
# libexoIIv2c.so already depends on its own netCDF build (libnetcdf_mpi), so linking the serial
# libnetcdf as well would put two netCDF libraries with the same symbols into one program.

option(VDBMESH_WITH_EXODUS "Write Exodus II (.exo) meshes when the Exodus II library is found" ON)

if(VDBMESH_WITH_EXODUS AND TARGET vdbmesh_outputs)
  find_path(EXODUS_INCLUDE_DIR exodusII.h)
  find_path(EXODUS_NETCDF_INCLUDE_DIR netcdf.h)
  find_library(EXODUS_LIBRARY NAMES exodus exoIIv2c)
  mark_as_advanced(EXODUS_INCLUDE_DIR EXODUS_NETCDF_INCLUDE_DIR EXODUS_LIBRARY)

  if(EXODUS_INCLUDE_DIR AND EXODUS_NETCDF_INCLUDE_DIR AND EXODUS_LIBRARY)
    set(exodus_libraries ${EXODUS_LIBRARY})
    # A static Exodus library does not carry its netCDF dependency: link netCDF explicitly then.
    if(EXODUS_LIBRARY MATCHES "\\.a$")
      find_library(EXODUS_NETCDF_LIBRARY NAMES netcdf)
      mark_as_advanced(EXODUS_NETCDF_LIBRARY)
      if(EXODUS_NETCDF_LIBRARY)
        list(APPEND exodus_libraries ${EXODUS_NETCDF_LIBRARY})
      endif()
    endif()
    target_include_directories(vdbmesh_outputs PRIVATE ${EXODUS_INCLUDE_DIR} ${EXODUS_NETCDF_INCLUDE_DIR})
    target_link_libraries(vdbmesh_outputs PRIVATE ${exodus_libraries})
    # PUBLIC like VDBMESH_HAVE_ITK: the tests and cmd/ see which formats this build writes.
    target_compile_definitions(vdbmesh_outputs PUBLIC VDBMESH_HAVE_EXODUS=1)
    message(STATUS "vdbmesh: Exodus II found (${EXODUS_LIBRARY}), .exo output enabled")
  else()
    message(STATUS "vdbmesh: Exodus II not found (install libexodusii-dev), .exo output disabled")
  endif()
endif()
