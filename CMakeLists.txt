cmake_minimum_required(VERSION 3.20)
project(turingvertex VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
option(TV_SANITIZE "Build with ASan+UBSan" OFF)
option(TV_TESTS "Build the test suite (tv_tests, GoogleTest) and register the ctest tests" ON)
option(TV_BENCH "Build Google Benchmark targets" ON)
# OFF: no OSMesa, PNG, JPEG or FreeType; the program has no `render` command and refuses a scene
# with [output.frames] by name. The simulation library (tvsim) never needs the renderer.
option(TV_RENDER "Build the renderer: frames of a run ([output.frames]) and turingvertex render" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow)
# CI (.ci/run) turns warnings into errors; off by default so that a newer compiler's new warning
# does not stop a user's build.
option(TV_WERROR "Treat warnings as errors" OFF)
if(TV_WERROR)
  add_compile_options(-Werror)
endif()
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
find_package(TBB QUIET)
find_package(PkgConfig REQUIRED)
if(TV_RENDER)
  pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
  find_package(PNG REQUIRED)
  find_package(Freetype REQUIRED)
  find_package(JPEG REQUIRED)
endif()
find_package(ZLIB REQUIRED)  # compressed VTU (vtkZLibDataCompressor), geometry/io.cpp and src/vtu_read.cpp
find_package(CLI11 REQUIRED)  # header-only; the command line (src/cli.h)
# METIS (libmetis-dev): the nested-dissection ordering of the friction solve's cell matrix
# (src/mechanics/friction.cpp; docs/performance.md "The friction factor's ordering").
find_path(METIS_INCLUDE_DIR metis.h)
find_library(METIS_LIBRARY metis)
if(NOT METIS_INCLUDE_DIR OR NOT METIS_LIBRARY)
  message(FATAL_ERROR "METIS not found: apt-get install libmetis-dev (scripts/setup.sh installs it)")
endif()
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
if(TV_TESTS)
  find_package(GTest REQUIRED)
endif()

# Each target includes only from its room (cmake/rooms.cmake): render/ cannot include src/,
# geometry/ cannot include src/ or render/.
include(cmake/rooms.cmake)

# ---- Sources: one sorted list per target; adding a source is one line in one list ------------
# (cmake/sources.cmake: a .cpp under geometry/, python/, render/, src/ or tests/ in no list fails.)
include(cmake/sources.cmake)
# geometry/ hot passes: the geometry pass and its cache (tvgeometrypass, never CGAL's flags).
tv_sources(TV_GEOMETRY_PASS_SRC
    geometry/geometry.cpp
    geometry/geometry_cache.cpp)
# geometry/: the cell network (CGAL lives only in these .cpp files), builders, import/export.
tv_sources(TV_GEOMETRY_SRC
    geometry/builders.cpp
    geometry/builders_simple.cpp
    geometry/compiled.cpp
    geometry/io.cpp
    geometry/network.cpp
    geometry/tissue.cpp
    geometry/topology_common.cpp
    geometry/topology_division.cpp
    geometry/topology_reconnect.cpp
    geometry/validity.cpp)
# render/: OSMesa figures from a plain render mesh, never CGAL.
tv_sources(TV_RENDER_SRC
    render/camera.cpp
    render/colormap.cpp
    render/font.cpp
    render/image_io.cpp
    render/movie.cpp
    render/renderer.cpp)
# src/: the simulation library, everything but the command line and what draws.
tv_sources(TV_SIM_SRC
    src/analysis/analysis.cpp
    src/analysis/classify.cpp
    src/analysis/morphology.cpp
    src/checkpoint.cpp
    src/continuum/continuum1d.cpp
    src/continuum/dispersion.cpp
    src/growth/growth.cpp
    src/load.cpp
    src/mechanics/energy.cpp
    src/mechanics/energy_terms.cpp
    src/mechanics/friction.cpp
    src/mechanics/implicit.cpp
    src/mechanics/integrators.cpp
    src/mechanics/line_tension.cpp
    src/mechanics/mechanics.cpp
    src/mechanics/params.cpp
    src/mechanics/supernodal_ldlt.cpp
    src/run/coupled_bench.cpp
    src/run/modules/division.cpp
    src/run/modules/growth.cpp
    src/run/modules/mechanics.cpp
    src/run/modules/reconnection.cpp
    src/run/modules/registry.cpp
    src/run/modules/turing.cpp
    src/run/observers/adjacency.cpp
    src/run/observers/cells.cpp
    src/run/observers/checkpoint.cpp
    src/run/observers/registry.cpp
    src/run/observers/series.cpp
    src/run/observers/topology_ops.cpp
    src/run/observers/vtu.cpp
    src/run/progress.cpp
    src/run/report.cpp
    src/run/run.cpp
    src/run/setup.cpp
    src/run/simulation.cpp
    src/run/state_check.cpp
    src/scene/module_params.cpp
    src/scene/scene.cpp
    src/scene/sections.cpp
    src/turing/brusselator.cpp
    src/turing/integrators.cpp
    src/turing/reaction.cpp
    src/turing/turing.cpp
    src/vtu_read.cpp)
# src/ code that draws with render/: frames of a run and the render mesh of a tissue (tvframes).
tv_sources(TV_FRAMES_SRC
    src/render_extract.cpp
    src/run/frames.cpp
    src/run/observers/frames.cpp)
# The program: main() and one file per command (each src/cli/cmd_*.cpp registers itself).
tv_sources(TV_CLI_SRC
    src/cli/cmd_analyze.cpp
    src/cli/cmd_bench.cpp
    src/cli/cmd_check.cpp
    src/cli/cmd_continuum1d.cpp
    src/cli/cmd_dispersion.cpp
    src/cli/cmd_generate.cpp
    src/cli/cmd_run.cpp
    src/cli/cmd_study.cpp
    src/cli/cmd_study_chemistry.cpp
    src/main.cpp)
# The program's commands that draw (TV_RENDER).
tv_sources(TV_CLI_RENDER_SRC
    src/cli/cmd_render.cpp)
tv_sources(TV_TEST_SRC
    tests/lsan_suppressions.cpp
    tests/test_analysis.cpp
    tests/test_brusselator.cpp
    tests/test_builders.cpp
    tests/test_classify.cpp
    tests/test_continuum.cpp
    tests/test_docs.cpp
    tests/test_friction_reuse.cpp
    tests/test_fuzz.cpp
    tests/test_geometry.cpp
    tests/test_geometry_cache.cpp
    tests/test_growth.cpp
    tests/test_guards.cpp
    tests/test_io.cpp
    tests/test_mechanics.cpp
    tests/test_morphology.cpp
    tests/test_outer_surface.cpp
    tests/test_progress.cpp
    tests/test_random.cpp
    tests/test_readers.cpp
    tests/test_reconnect_sliver.cpp
    tests/test_render.cpp
    tests/test_run.cpp
    tests/test_scene.cpp
    tests/test_simulation.cpp
    tests/test_state_check.cpp
    tests/test_supernodal_ldlt.cpp
    tests/test_threads.cpp
    tests/test_topology.cpp
    tests/test_topology_matrix.cpp
    tests/test_turing.cpp
    tests/test_vtk_formats.cpp)
tv_sources(TV_BENCH_SRC
    tests/bench/bench_coupled.cpp
    tests/bench/bench_friction.cpp
    tests/bench/bench_geometry.cpp
    tests/bench/bench_io.cpp
    tests/bench/bench_mechanics.cpp
    tests/bench/bench_render.cpp
    tests/bench/bench_topology.cpp
    tests/bench/bench_turing.cpp)
# The friction factor's orderings and CHOLMOD's factorisations measured (docs/performance.md).
tv_sources(TV_ORDERINGS_SRC tests/bench/orderings/cholmod_orderings.cpp)
# The Python module turingvertex._core (python/CMakeLists.txt, TV_PYTHON).
tv_sources(TV_PYTHON_SRC
    python/bindings.cpp
    python/simulation.cpp)
tv_check_source_lists(geometry python render src tests)

# ---- Libraries ---------------------------------------------------------------------------------
# The geometry pass and its cache, in a target of their own that never sees CGAL's compile flags
# (CGAL's exact kernels need -frounding-math; the hot code must not get it).
add_library(tvgeometrypass STATIC ${TV_GEOMETRY_PASS_SRC})
tv_room(tvgeometrypass geometry)
target_link_libraries(tvgeometrypass PUBLIC Eigen3::Eigen)

add_library(tvgeometry STATIC ${TV_GEOMETRY_SRC})
tv_room(tvgeometry geometry)
target_link_libraries(tvgeometry PUBLIC tvgeometrypass Eigen3::Eigen PRIVATE CGAL::CGAL assimp::assimp ZLIB::ZLIB)

add_library(tvsim STATIC ${TV_SIM_SRC})
tv_room(tvsim geometry src)
target_link_libraries(tvsim PUBLIC tvgeometry Eigen3::Eigen PkgConfig::TOMLPP PRIVATE ZLIB::ZLIB ${METIS_LIBRARY})
target_include_directories(tvsim SYSTEM PRIVATE ${METIS_INCLUDE_DIR})
if(TBB_FOUND)
  target_link_libraries(tvsim PUBLIC TBB::tbb)
  target_compile_definitions(tvsim PUBLIC TV_HAVE_TBB=1)
endif()

if(TV_RENDER)
  add_library(tvrender STATIC ${TV_RENDER_SRC})
  tv_room(tvrender render geometry/types.h)
  target_link_libraries(tvrender PUBLIC Eigen3::Eigen PRIVATE PkgConfig::OSMESA PNG::PNG Freetype::Freetype JPEG::JPEG)
  # An OBJECT library, so that its objects are always linked in: src/run/observers/frames.cpp
  # registers the frames observer at start-up (tv::run::frames_observer_maker). The program and
  # the tests link it; tvsim does not.
  add_library(tvframes OBJECT ${TV_FRAMES_SRC})
  tv_room(tvframes geometry src render)
  target_link_libraries(tvframes PUBLIC tvsim tvrender)
endif()

# The Python package (docs/python.md): pybind11 over the libraries (it draws: tvframes), built into
# build/python/turingvertex. On when pybind11 and Debian's Python (with headers) are found and the
# renderer is built. A static library linked into a shared module must be position-independent,
# so with TV_PYTHON the libraries are compiled with -fPIC (their cost on the step benchmarks:
# docs/python.md).
if(EXISTS /usr/bin/python3 AND NOT DEFINED Python_EXECUTABLE)
  # Debian's interpreter, not one first on PATH (pyenv): its numpy, pandas and pytest are the ones used.
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter for the turingvertex module")
endif()
set(TV_PYTHON_DEFAULT OFF)
if(TV_RENDER)
  find_package(Python 3.8 COMPONENTS Interpreter Development.Module QUIET)
  if(Python_FOUND)
    set(PYBIND11_FINDPYTHON ON)
    find_package(pybind11 2.6 CONFIG QUIET)
    if(pybind11_FOUND)
      set(TV_PYTHON_DEFAULT ON)
    endif()
  endif()
endif()
option(TV_PYTHON "Build the Python package turingvertex (pybind11)" ${TV_PYTHON_DEFAULT})
if(TV_PYTHON AND NOT TV_RENDER)
  message(FATAL_ERROR "TV_PYTHON=ON needs TV_RENDER=ON (turingvertex.render draws with tvrender)")
endif()
if(TV_PYTHON)
  if(NOT (Python_FOUND AND pybind11_FOUND))
    message(FATAL_ERROR "TV_PYTHON=ON needs Python 3 with its headers (python3-dev) and pybind11 (pybind11-dev)")
  endif()
  set_target_properties(tvgeometrypass tvgeometry tvrender tvsim tvframes PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()

# ---- The program -------------------------------------------------------------------------------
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
add_executable(turingvertex ${TV_CLI_SRC} ${TV_VERSION_CPP})
add_dependencies(turingvertex tv_version)
target_link_libraries(turingvertex PRIVATE tvsim CLI11::CLI11)
if(TV_RENDER)
  target_sources(turingvertex PRIVATE ${TV_CLI_RENDER_SRC})
  target_link_libraries(turingvertex PRIVATE tvframes)
  tv_room(turingvertex geometry src render)
else()
  set_source_files_properties(${CMAKE_SOURCE_DIR}/src/main.cpp PROPERTIES COMPILE_DEFINITIONS TV_NO_RENDER=1)
  tv_room(turingvertex geometry src)
endif()
install(TARGETS turingvertex RUNTIME DESTINATION bin)

# ---- Tests -------------------------------------------------------------------------------------
if(TV_TESTS AND NOT TV_RENDER)
  message(STATUS "TV_RENDER=OFF: the test suite (which checks frames) is not built")
elseif(TV_TESTS)
  enable_testing()
  add_executable(tv_tests ${TV_TEST_SRC})
  target_link_libraries(tv_tests PRIVATE tvframes tvsim CLI11::CLI11 GTest::gtest GTest::gtest_main)
  tv_room(tv_tests geometry render src tests)
  target_compile_definitions(tv_tests PRIVATE TV_SOURCE_DIR="${CMAKE_SOURCE_DIR}" TV_BINARY="$<TARGET_FILE:turingvertex>")
  add_dependencies(tv_tests turingvertex)
  include(GoogleTest)
  gtest_discover_tests(tv_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  # The include rooms hold: probes compiled with the targets' real flags (cmake/check_rooms.cmake).
  if(TV_PYTHON AND NOT TV_SANITIZE)
    set(TV_PYTHON_MODULE ON)
  else()
    set(TV_PYTHON_MODULE OFF)
  endif()
  add_test(NAME Build.Rooms COMMAND ${CMAKE_COMMAND} -DBUILD=${CMAKE_BINARY_DIR} -DSRC=${CMAKE_SOURCE_DIR}
                                    -DTV_RENDER=${TV_RENDER} -DTV_PYTHON_MODULE=${TV_PYTHON_MODULE}
                                    -P ${CMAKE_SOURCE_DIR}/cmake/check_rooms.cmake)
  # `bench step --host-check` runs its side-by-side copies and reports the host's capacity.
  add_test(NAME Bench.HostCheck
           COMMAND bash -c "$<TARGET_FILE:turingvertex> generate vesicle --cells 60 -o host_check.obj && $<TARGET_FILE:turingvertex> bench step host_check.obj --threads 2 --repeat 3 --host-check --json"
           WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(Bench.HostCheck PROPERTIES PASS_REGULAR_EXPRESSION
                       "\"what\":\"host-check\",\"copies\":2,\"round_trip_ns\":[0-9.e+-]+,\"alone_seconds\":[0-9.e+-]+,\"side_by_side_seconds\":\\[[0-9.e+-]+,[0-9.e+-]+\\],\"capacity\":[0-9.e+-]+")
  # No .cpp is left out of the source lists, also one added since the last configure.
  add_test(NAME Build.SourceLists COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR}
                                          -DLISTED=${CMAKE_BINARY_DIR}/listed_sources.txt
                                          "-DFOLDERS=${TV_SOURCE_FOLDERS}" -P ${CMAKE_SOURCE_DIR}/cmake/sources.cmake)
  # The sweep tool's own tests (scripts/sweep.py, stdlib Python >= 3.11 for tomllib).
  find_program(TV_PYTHON3 NAMES python3.11 python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(TV_PYTHON3)
    add_test(NAME Sweep.Script COMMAND ${TV_PYTHON3} ${CMAKE_SOURCE_DIR}/scripts/test_sweep.py)
    # The figure tools of issue 13 (spot tracking, tips, the Fig 8 grid script on a 150-cell
    # tissue). The grid's growth run is left to the Release suite (TV_FIG_SMOKE=0 under the sanitizers).
    add_test(NAME Figures.Tools COMMAND ${TV_PYTHON3} ${CMAKE_SOURCE_DIR}/scripts/test_figures.py
                                        --bin $<TARGET_FILE:turingvertex>)
    if(TV_SANITIZE)
      set_tests_properties(Figures.Tools PROPERTIES ENVIRONMENT TV_FIG_SMOKE=0)
    endif()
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
  elseif(NOT TV_PYTHON)
    # Say so in the suite instead of passing silently: the Python tests need the module.
    add_test(NAME Python.NotBuilt COMMAND ${CMAKE_COMMAND} -E echo
             "Python tests skipped: the module was not built (TV_PYTHON=OFF; needs python3-dev and pybind11-dev)")
    set_tests_properties(Python.NotBuilt PROPERTIES SKIP_REGULAR_EXPRESSION "Python tests skipped")
  endif()
endif()

# The module itself (python/CMakeLists.txt; its tests when TV_TESTS and not TV_SANITIZE).
if(TV_PYTHON AND NOT TV_SANITIZE)
  add_subdirectory(python)
endif()

if(TV_BENCH AND TV_RENDER)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_executable(tv_bench ${TV_BENCH_SRC})
    target_link_libraries(tv_bench PRIVATE tvframes tvsim benchmark::benchmark benchmark::benchmark_main)
    tv_room(tv_bench geometry render src tests)
  endif()
endif()
# tv_orderings: the design measurement of docs/performance.md "The friction factor's ordering";
# built only where SuiteSparse's CHOLMOD is installed (libsuitesparse-dev, not a dependency of
# the project: the solver is Eigen's, the ordering METIS's).
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
find_library(CHOLMOD_LIBRARY cholmod)
if(TV_BENCH AND CHOLMOD_INCLUDE_DIR AND CHOLMOD_LIBRARY)
  add_executable(tv_orderings ${TV_ORDERINGS_SRC})
  target_include_directories(tv_orderings SYSTEM PRIVATE ${CHOLMOD_INCLUDE_DIR})
  target_link_libraries(tv_orderings PRIVATE Eigen3::Eigen ${CHOLMOD_LIBRARY})
endif()
