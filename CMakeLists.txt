cmake_minimum_required(VERSION 3.22)
project(surfrec VERSION 0.1.0 DESCRIPTION "Surface reconstruction for SPH particle fluids" LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SURFREC_WITH_VTK "Build the VTK IO adapter (.vtk/.vtu/.vtp reading)" ON)
option(SURFREC_WITH_OPENMESH "Build the OpenMesh post-processing module" ON)
option(SURFREC_WITH_VIEWER "Build the ImGui/GLFW viewer" ON)
option(SURFREC_BUILD_TESTS "Build the doctest unit tests" ON)
option(SURFREC_BUILD_BENCHMARKS "Build the Google Benchmark stage benchmarks" ON)

if(MSVC)
  add_compile_options(/W4 /permissive- /utf-8)
else()
  add_compile_options(-Wall -Wextra -Wpedantic)
endif()

if(MINGW)
  # MinGW builds are fully static so the .exe runs (under Wine or on Windows) without libgomp-1.dll,
  # zlib1.dll, libstdc++-6.dll or libwinpthread-1.dll beside it. FindOpenMP and FindZLIB would pick
  # the import libraries (*.dll.a) otherwise, so only static archives are searched.
  set(CMAKE_FIND_LIBRARY_SUFFIXES .a)
  add_link_options(-static -static-libgcc -static-libstdc++)
endif()

find_package(OpenMP REQUIRED)
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

add_subdirectory(lib)
add_subdirectory(cli)
if(SURFREC_WITH_VIEWER AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/viewer/CMakeLists.txt)
  add_subdirectory(viewer)
endif()

if(SURFREC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SURFREC_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(tests/bench)
  endif()
endif()
