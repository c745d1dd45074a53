cmake_minimum_required(VERSION 3.18)
project(pyskin LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# GLM comes from the system; nothing is downloaded at build time.
find_package(glm CONFIG QUIET)
if(NOT TARGET glm::glm)
  message(FATAL_ERROR
    "pyskin needs the GLM headers and could not find them (find_package(glm CONFIG)).\n"
    "Install GLM, then build again:\n"
    "  Debian/Ubuntu: sudo apt-get install libglm-dev\n"
    "  Homebrew:      brew install glm\n"
    "  conda:         conda install -c conda-forge glm\n"
    "or point CMake at it with -Dglm_DIR=/path/to/share/cmake/glm")
endif()

find_package(Threads REQUIRED)

# The core: plain C++ with no Python in it.
file(GLOB PYSKIN_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/*.cpp)
add_library(pyskin_core STATIC ${PYSKIN_CORE_SOURCES})
target_include_directories(pyskin_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cpp)
target_link_libraries(pyskin_core PUBLIC glm::glm Threads::Threads)
target_compile_definitions(pyskin_core PUBLIC GLM_ENABLE_EXPERIMENTAL GLM_FORCE_CXX17)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  # No errno from sqrt and no FP traps: lets the SoA loops vectorise; results are unchanged.
  # -Wno-psabi: the 256-bit vector helpers (simd.h) are always inlined into their kernel's
  # build, so the ABI of passing them to a function that is not inlined never comes up.
  target_compile_options(pyskin_core PRIVATE -Wall -Wextra -Wno-psabi -O3 -fno-math-errno -fno-trapping-math)
endif()

option(PYSKIN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(PYSKIN_SANITIZE)
  # -O1 comes after the -O3 above (the last -O wins): the level ASan documents, with every check
  # kept, and a compile many times shorter than -O3's (UBSan's checks multiply what -O3 inlines).
  # -g1: line tables, enough for the reports' stack traces.
  target_compile_options(pyskin_core PUBLIC -fsanitize=address,undefined -fno-omit-frame-pointer -g1)
  target_compile_options(pyskin_core PRIVATE -O1)
  target_link_options(pyskin_core PUBLIC -fsanitize=address,undefined)
  # No link-time optimisation either (pybind11 adds it unless this is defined): it redoes the
  # whole compile at link time for nothing a sanitizer needs.
  set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
endif()

# The extension: bindings that only convert types.
if(SKBUILD)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG REQUIRED)
  file(GLOB PYSKIN_BINDING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/bindings/*.cpp)
  pybind11_add_module(_core ${PYSKIN_BINDING_SOURCES})
  target_link_libraries(_core PRIVATE pyskin_core)
  if(PYSKIN_SANITIZE)
    # The bindings at -O0, every check still in: pybind11's templates under ASan + UBSan took
    # over half the sanitized build at -O1, and -O0 halves that; they only convert types, so
    # the tests hardly run slower (the core's kernels stay at -O1).
    target_compile_options(_core PRIVATE -O0)
  endif()
  install(TARGETS _core DESTINATION pyskin)
endif()
