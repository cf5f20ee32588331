cmake_minimum_required(VERSION 3.20)
project(turingvertex VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
option(TV_SANITIZE "Build with ASan+UBSan" OFF)
option(TV_BENCH "Build Google Benchmark targets" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

add_compile_options(-Wall -Wextra -Wpedantic)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 false positive on std::string concatenation at -O2/-O3 (GCC bug 105329)
  add_compile_options(-Wno-restrict)
endif()
if(TV_SANITIZE)
  # -O1 keeps the sanitized suite fast enough for CI; assertions stay on (Debug, no NDEBUG)
  add_compile_options(-O1 -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# The sanitizer build is Debug on purpose (assertions and the map checker on): no CGAL notice.
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)
find_package(CGAL REQUIRED)
find_package(assimp REQUIRED)
find_package(GTest REQUIRED)
find_package(TBB QUIET)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(PNG REQUIRED)
find_package(Freetype REQUIRED)
find_package(JPEG REQUIRED)
find_package(ZLIB REQUIRED)  # compressed VTU (vtkZLibDataCompressor), geometry/io.cpp and src/vtu_read.cpp
find_package(CLI11 QUIET)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)

# geometry/ hot passes: the geometry pass and its cache, in a target of their own that never sees
# CGAL's compile flags (CGAL's exact kernels need -frounding-math; the hot code must not get it).
set(TV_GEOMETRY_PASS_SRC ${CMAKE_SOURCE_DIR}/geometry/geometry.cpp ${CMAKE_SOURCE_DIR}/geometry/geometry_cache.cpp)
add_library(tvgeometrypass STATIC ${TV_GEOMETRY_PASS_SRC})
target_include_directories(tvgeometrypass PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(tvgeometrypass PUBLIC Eigen3::Eigen)

# geometry/: the cell network (CGAL lives only in these .cpp files), builders, import/export.
file(GLOB_RECURSE TV_GEOMETRY_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/geometry/*.cpp)
list(REMOVE_ITEM TV_GEOMETRY_SRC ${TV_GEOMETRY_PASS_SRC})
add_library(tvgeometry STATIC ${TV_GEOMETRY_SRC})
target_include_directories(tvgeometry PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(tvgeometry PUBLIC tvgeometrypass Eigen3::Eigen PRIVATE CGAL::CGAL assimp::assimp ZLIB::ZLIB)

# render/: OSMesa figures from a plain render mesh, never CGAL.
file(GLOB_RECURSE TV_RENDER_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/render/*.cpp)
add_library(tvrender STATIC ${TV_RENDER_SRC})
target_include_directories(tvrender PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(tvrender PUBLIC Eigen3::Eigen PRIVATE PkgConfig::OSMESA PNG::PNG Freetype::Freetype JPEG::JPEG)

# src/: the simulation library (everything but the command line).
# (every src/**/*.cpp except main.cpp and the command files under src/cli/)
file(GLOB_RECURSE TV_SIM_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM TV_SIM_SRC ${CMAKE_SOURCE_DIR}/src/main.cpp)
list(FILTER TV_SIM_SRC EXCLUDE REGEX "/src/cli/")
add_library(tvsim STATIC ${TV_SIM_SRC})
target_include_directories(tvsim PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(tvsim PUBLIC tvgeometry tvrender Eigen3::Eigen PkgConfig::TOMLPP PRIVATE ZLIB::ZLIB)
if(TBB_FOUND)
  target_link_libraries(tvsim PUBLIC TBB::tbb)
  target_compile_definitions(tvsim PUBLIC TV_HAVE_TBB=1)
endif()

# The Python package (docs/python.md): pybind11 over the three libraries, built into
# build/python/turingvertex. On when pybind11 and Debian's Python (with headers) are found. A
# static library linked into a shared module must be position-independent, so with TV_PYTHON the
# libraries are compiled with -fPIC (their cost on the step benchmarks: docs/python.md).
if(EXISTS /usr/bin/python3 AND NOT DEFINED Python_EXECUTABLE)
  # Debian's interpreter, not one first on PATH (pyenv): its numpy, pandas and pytest are the ones used.
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter for the turingvertex module")
endif()
find_package(Python 3.8 COMPONENTS Interpreter Development.Module QUIET)
set(TV_PYTHON_DEFAULT OFF)
if(Python_FOUND)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.6 CONFIG QUIET)
  if(pybind11_FOUND)
    set(TV_PYTHON_DEFAULT ON)
  endif()
endif()
option(TV_PYTHON "Build the Python package turingvertex (pybind11)" ${TV_PYTHON_DEFAULT})
if(TV_PYTHON)
  if(NOT (Python_FOUND AND pybind11_FOUND))
    message(FATAL_ERROR "TV_PYTHON=ON needs Python 3 with its headers (python3-dev) and pybind11 (pybind11-dev)")
  endif()
  set_target_properties(tvgeometrypass tvgeometry tvrender tvsim PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()

# The command line: each src/cli/cmd_*.cpp registers one command.
file(GLOB TV_CLI_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/cli/*.cpp)
# `turingvertex --version`: the project version above and the git commit, written at every build
# into one small generated source that only the program compiles; it is rewritten (and rebuilt)
# only when the commit or the version changes, so nothing else recompiles and ccache is untouched.
set(TV_VERSION_CPP ${CMAKE_BINARY_DIR}/generated/tv_version.cpp)
add_custom_target(tv_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${TV_VERSION_CPP} -DVERSION=${PROJECT_VERSION}
          -P ${CMAKE_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${TV_VERSION_CPP}
  COMMENT "git commit for --version"
  VERBATIM)
add_executable(turingvertex ${CMAKE_SOURCE_DIR}/src/main.cpp ${TV_CLI_SRC} ${TV_VERSION_CPP})
add_dependencies(turingvertex tv_version)
target_link_libraries(turingvertex PRIVATE tvsim)
install(TARGETS turingvertex RUNTIME DESTINATION bin)

enable_testing()
file(GLOB TV_TEST_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.cpp)
add_executable(tv_tests ${TV_TEST_SRC})
target_link_libraries(tv_tests PRIVATE tvsim GTest::gtest GTest::gtest_main)
target_compile_definitions(tv_tests PRIVATE TV_SOURCE_DIR="${CMAKE_SOURCE_DIR}" TV_BINARY="$<TARGET_FILE:turingvertex>")
add_dependencies(tv_tests turingvertex)
include(GoogleTest)
gtest_discover_tests(tv_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
# The sweep tool's own tests (scripts/sweep.py, stdlib Python >= 3.11 for tomllib).
find_program(TV_PYTHON3 NAMES python3.11 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(TV_PYTHON3)
  add_test(NAME Sweep.Script COMMAND ${TV_PYTHON3} ${CMAKE_SOURCE_DIR}/scripts/test_sweep.py)
endif()
# The same sweep through the cluster engines, for real: Snakemake (-j 2) and a one-node SLURM
# (slurmctld + slurmd + munge started by the script). Exit 77 = the engine is not installed.
foreach(engine Snakemake Slurm)
  if(engine STREQUAL "Snakemake")
    set(_script ${CMAKE_SOURCE_DIR}/scripts/test_snakemake.sh)
  else()
    set(_script ${CMAKE_SOURCE_DIR}/scripts/slurm_local_test.sh)
  endif()
  add_test(NAME Sweep.${engine} COMMAND bash ${_script} $<TARGET_FILE:turingvertex>)
  set_tests_properties(Sweep.${engine} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endforeach()

if(TV_PYTHON AND TV_SANITIZE)
  # Not in the sanitizer build: an ASan-built module loaded into Debian's uninstrumented Python
  # (LD_PRELOAD libasan) died without a report when a C++ exception crossed into Python
  # (tests/python/test_tissue.py, from_polygons refusing bad input). The Release suite runs the
  # Python tests; the C++ suite covers the same library under ASan+UBSan.
  add_test(NAME Python.NotInSanitizerBuild COMMAND ${CMAKE_COMMAND} -E echo
           "Python tests skipped in the sanitizer build (see CMakeLists.txt); the Release suite runs them")
  set_tests_properties(Python.NotInSanitizerBuild PROPERTIES SKIP_REGULAR_EXPRESSION "Python tests skipped")
elseif(TV_PYTHON)
  add_subdirectory(python)
else()
  # Say so in the suite instead of passing silently: the Python tests need the module.
  add_test(NAME Python.NotBuilt COMMAND ${CMAKE_COMMAND} -E echo
           "Python tests skipped: the module was not built (TV_PYTHON=OFF; needs python3-dev and pybind11-dev)")
  set_tests_properties(Python.NotBuilt PROPERTIES SKIP_REGULAR_EXPRESSION "Python tests skipped")
endif()

if(TV_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    file(GLOB TV_BENCH_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/bench/*.cpp)
    if(TV_BENCH_SRC)
      add_executable(tv_bench ${TV_BENCH_SRC})
      target_link_libraries(tv_bench PRIVATE tvsim benchmark::benchmark benchmark::benchmark_main)
    endif()
  endif()
endif()
