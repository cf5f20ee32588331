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
# OFF: no OSMesa, PNG, JPEG or FreeType; the program has no `render` command and refuses a scene
# with [output.frames] by name. The simulation library (tvsim) never needs the renderer.
option(TV_RENDER "Build the renderer: frames of a run ([output.frames]) and turingvertex render" ON)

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
if(TV_RENDER)
  pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
  find_package(PNG REQUIRED)
  find_package(Freetype REQUIRED)
  find_package(JPEG REQUIRED)
endif()
find_package(CLI11 QUIET)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)

# Each target includes only from its room (cmake/rooms.cmake): render/ cannot include src/,
# geometry/ cannot include src/ or render/.
include(cmake/rooms.cmake)

# geometry/: the cell network (CGAL lives only in these .cpp files), builders, import/export.
file(GLOB_RECURSE TV_GEOMETRY_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/geometry/*.cpp)
add_library(tvgeometry STATIC ${TV_GEOMETRY_SRC})
tv_room(tvgeometry geometry)
target_link_libraries(tvgeometry PUBLIC Eigen3::Eigen PRIVATE CGAL::CGAL assimp::assimp)
# CGAL's exact kernels need correct rounding; keep -frounding-math off the hot code elsewhere.

# render/: OSMesa figures from a plain render mesh, never CGAL (sees geometry/types.h only).
if(TV_RENDER)
  file(GLOB_RECURSE TV_RENDER_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/render/*.cpp)
  add_library(tvrender STATIC ${TV_RENDER_SRC})
  tv_room(tvrender render geometry/types.h)
  target_link_libraries(tvrender PUBLIC Eigen3::Eigen PRIVATE PkgConfig::OSMESA PNG::PNG Freetype::Freetype JPEG::JPEG)
endif()

# src/: the simulation library (everything but the command line).
# (every src/**/*.cpp except main.cpp, the command files under src/cli/ and tvframes' files)
# The sources of src/ that draw with render/: the frames observer and its helpers (tvframes).
set(TV_FRAMES_SRC
    ${CMAKE_SOURCE_DIR}/src/render_extract.cpp
    ${CMAKE_SOURCE_DIR}/src/run/frames.cpp
    ${CMAKE_SOURCE_DIR}/src/run/observers/frames.cpp)
file(GLOB_RECURSE TV_SIM_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM TV_SIM_SRC ${CMAKE_SOURCE_DIR}/src/main.cpp ${TV_FRAMES_SRC})
list(FILTER TV_SIM_SRC EXCLUDE REGEX "/src/cli/")
add_library(tvsim STATIC ${TV_SIM_SRC})
tv_room(tvsim geometry src)
target_link_libraries(tvsim PUBLIC tvgeometry Eigen3::Eigen PkgConfig::TOMLPP)
if(TBB_FOUND)
  target_link_libraries(tvsim PUBLIC TBB::tbb)
  target_compile_definitions(tvsim PUBLIC TV_HAVE_TBB=1)
endif()

# tvframes: frames of a run and the render mesh of a tissue (src/ code that draws with render/).
# An OBJECT library, so that its objects are always linked in: src/run/observers/frames.cpp
# registers the frames observer at start-up (tv::run::frames_observer_maker). The program and
# the tests link it; tvsim does not.
if(TV_RENDER)
  add_library(tvframes OBJECT ${TV_FRAMES_SRC})
  tv_room(tvframes geometry src render)
  target_link_libraries(tvframes PUBLIC tvsim tvrender)
endif()

# The command line: each src/cli/cmd_*.cpp registers one command.
file(GLOB TV_CLI_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/cli/*.cpp)
if(NOT TV_RENDER)
  list(REMOVE_ITEM TV_CLI_SRC ${CMAKE_SOURCE_DIR}/src/cli/cmd_render.cpp)
  set_source_files_properties(${CMAKE_SOURCE_DIR}/src/main.cpp PROPERTIES COMPILE_DEFINITIONS TV_NO_RENDER=1)
endif()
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
if(TV_RENDER)
  target_link_libraries(turingvertex PRIVATE tvframes tvsim)
  tv_room(turingvertex geometry src render)
else()
  target_link_libraries(turingvertex PRIVATE tvsim)
  tv_room(turingvertex geometry src)
endif()
install(TARGETS turingvertex RUNTIME DESTINATION bin)

enable_testing()
# The suite checks frames and the render command: it needs the renderer.
if(NOT TV_RENDER)
  message(STATUS "TV_RENDER=OFF: the tests and benchmarks (which check frames) are not built")
  return()
endif()
file(GLOB TV_TEST_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.cpp)
add_executable(tv_tests ${TV_TEST_SRC})
target_link_libraries(tv_tests PRIVATE tvframes tvsim GTest::gtest GTest::gtest_main)
tv_room(tv_tests geometry render src tests)
target_compile_definitions(tv_tests PRIVATE TV_SOURCE_DIR="${CMAKE_SOURCE_DIR}" TV_BINARY="$<TARGET_FILE:turingvertex>")
add_dependencies(tv_tests turingvertex)
include(GoogleTest)
gtest_discover_tests(tv_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
# The include rooms hold: probes compiled with the targets' real flags (cmake/check_rooms.cmake).
add_test(NAME Build.Rooms COMMAND ${CMAKE_COMMAND} -DBUILD=${CMAKE_BINARY_DIR} -DSRC=${CMAKE_SOURCE_DIR}
                                  -DTV_RENDER=${TV_RENDER}
                                  -P ${CMAKE_SOURCE_DIR}/cmake/check_rooms.cmake)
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

if(TV_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    file(GLOB TV_BENCH_SRC CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/bench/*.cpp)
    if(TV_BENCH_SRC)
      add_executable(tv_bench ${TV_BENCH_SRC})
      target_link_libraries(tv_bench PRIVATE tvframes tvsim benchmark::benchmark benchmark::benchmark_main)
      tv_room(tv_bench geometry render src tests)
    endif()
  endif()
endif()
