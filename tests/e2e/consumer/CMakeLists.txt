# A project outside the tree that uses an installed vdbmesh through its package config.
cmake_minimum_required(VERSION 3.18)
project(vdbmesh_consumer C CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(vdbmesh REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE vdbmesh::vdbmesh)
