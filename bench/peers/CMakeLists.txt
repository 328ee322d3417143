# The peer harness: VTK's CPU ray caster on the data tvcast exports. Built only on request
# (scripts/bench --peers), never by the default build or CI.
cmake_minimum_required(VERSION 3.25)
project(tvcast_peers CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# Debian's VTK 9.1 config names MPI::MPI_C in VTK::mpi's link interface; the peer does not use MPI.
if(NOT TARGET MPI::MPI_C)
  add_library(MPI::MPI_C INTERFACE IMPORTED)
endif()
find_package(VTK 9 REQUIRED COMPONENTS CommonCore CommonDataModel RenderingCore RenderingOpenGL2
             RenderingVolume RenderingVolumeOpenGL2 IOImage InteractionStyle)
find_package(nlohmann_json REQUIRED)
add_executable(vtk_peer vtk_peer.cpp)
target_link_libraries(vtk_peer PRIVATE ${VTK_LIBRARIES} nlohmann_json::nlohmann_json)
vtk_module_autoinit(TARGETS vtk_peer MODULES ${VTK_LIBRARIES})
