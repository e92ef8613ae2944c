# Cross-compiling surfrec for 64-bit Windows with Debian's MinGW-w64 (posix thread model), running
# the results under Wine. Used by scripts/windows/cross-test.sh and the `mingw-cross` preset.
#
# Header-only dependencies (CLI11, nlohmann-json, doctest) are found in an overlay prefix that holds
# copies of the Debian headers and CMake configs, so /usr/include never enters the build. Pass it as
# -DSURFREC_MINGW_OVERLAY=<dir> (or set the environment variable of the same name); the default is
# <build dir>/hdr-prefix, where scripts/windows/cross-test.sh puts it.
set(CMAKE_SYSTEM_NAME Windows)
set(CMAKE_SYSTEM_PROCESSOR x86_64)

set(_surfrec_mingw x86_64-w64-mingw32)
set(CMAKE_C_COMPILER   ${_surfrec_mingw}-gcc-posix)
set(CMAKE_CXX_COMPILER ${_surfrec_mingw}-g++-posix)
set(CMAKE_RC_COMPILER  ${_surfrec_mingw}-windres)

if(NOT SURFREC_MINGW_OVERLAY)
  if(DEFINED ENV{SURFREC_MINGW_OVERLAY})
    set(SURFREC_MINGW_OVERLAY "$ENV{SURFREC_MINGW_OVERLAY}")
  else()
    set(SURFREC_MINGW_OVERLAY "${CMAKE_BINARY_DIR}/hdr-prefix")
  endif()
endif()
set(SURFREC_MINGW_OVERLAY "${SURFREC_MINGW_OVERLAY}" CACHE PATH "Overlay prefix with the header-only dependencies")
# try_compile projects (FindOpenMP, compiler checks) read this file again in another binary dir.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES SURFREC_MINGW_OVERLAY)

set(CMAKE_FIND_ROOT_PATH /usr/${_surfrec_mingw} ${SURFREC_MINGW_OVERLAY})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# ctest runs the test executables through Wine.
set(CMAKE_CROSSCOMPILING_EMULATOR wine)
