cmake_minimum_required(VERSION 3.22)
project(surfrec VERSION 0.1.0 DESCRIPTION "Surface reconstruction for SPH particle fluids" LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SURFREC_WITH_VTK "Build the VTK reference readers that the tests compare surfrec's VTK formats with" ON)
option(SURFREC_WITH_OPENMESH "Build the OpenMesh post-processing module" ON)
option(SURFREC_WITH_VIEWER "Build the ImGui/GLFW viewer" ON)
option(SURFREC_BUILD_TESTS "Build the doctest unit tests" ON)
option(SURFREC_BUILD_BENCHMARKS "Build the Google Benchmark stage benchmarks" ON)
set(SURFREC_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. \"address,undefined\" or \"thread\" (see docs/reliability.md)")
option(SURFREC_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only)" OFF)
option(SURFREC_WITH_PYTHON "Build the surfrec Python module (pybind11; not in sanitizer, fuzz or MinGW builds)" ON)
# The Python that runs the module and its tests: Debian's, which has numpy (another python3 earlier
# on PATH, e.g. a version manager's, usually has not).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)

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

if(SURFREC_SANITIZE)
  add_compile_options(-fsanitize=${SURFREC_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${SURFREC_SANITIZE})
endif()
if(SURFREC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SURFREC_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(OpenMP REQUIRED)
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

add_subdirectory(lib)
# surfrec_vtk (tests/vtk_reference): VTK's readers and writer wrapped for surfrec, the reference its
# own VTK formats are tested against; linked only by tests and benchmarks, so added before them, and
# the only target that sees VTK.
if(SURFREC_WITH_VTK AND (SURFREC_BUILD_TESTS OR SURFREC_BUILD_BENCHMARKS))
  add_subdirectory(tests/vtk_reference)
endif()
add_subdirectory(cli)
if(SURFREC_WITH_PYTHON AND NOT SURFREC_SANITIZE AND NOT SURFREC_FUZZ AND NOT MINGW)
  # The static libraries end up in a shared module.
  set_target_properties(surfrec_core surfrec_components PROPERTIES POSITION_INDEPENDENT_CODE ON)
  if(TARGET surfrec_post)
    set_target_properties(surfrec_post PROPERTIES POSITION_INDEPENDENT_CODE ON)
  endif()
  add_subdirectory(python)
endif()
if(SURFREC_WITH_VIEWER AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/viewer/CMakeLists.txt)
  add_subdirectory(viewer)
endif()

if(SURFREC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SURFREC_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(SURFREC_BUILD_BENCHMARKS)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(tests/bench)
  endif()
endif()
