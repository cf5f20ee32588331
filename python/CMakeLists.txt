# The Python package turingvertex (docs/python.md): the compiled part turingvertex._core (pybind11
# over tvsim, tvgeometry, tvrender, tvframes) and the pure-Python modules beside it, assembled in
# build/python/turingvertex so that PYTHONPATH=build/python imports it.
set(TV_PY_OUT ${CMAKE_BINARY_DIR}/python/turingvertex)

# No LTO for this thin layer (pybind11 adds it by default): it only slows the link.
set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
# Sources: TV_PYTHON_SRC, listed in the top CMakeLists.txt with the others (cmake/sources.cmake).
pybind11_add_module(tv_python_core MODULE ${TV_PYTHON_SRC})
set_target_properties(tv_python_core PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${TV_PY_OUT})
# tvframes: the render mesh of a tissue (src/render_extract.cpp) and the frames observer of a run.
target_link_libraries(tv_python_core PRIVATE tvframes tvsim)
# Its room (cmake/rooms.cmake): its own folder and the library headers it binds.
tv_room(tv_python_core geometry python render src)
target_compile_definitions(tv_python_core PRIVATE TV_VERSION_STRING="${PROJECT_VERSION}" TV_HAVE_SIMULATION=1)

# The pure-Python modules, copied next to _core (re-copied when they change).
file(GLOB TV_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/turingvertex/*.py)
set(TV_PY_COPIES)
foreach(src ${TV_PY_SOURCES})
  get_filename_component(name ${src} NAME)
  add_custom_command(OUTPUT ${TV_PY_OUT}/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${src} ${TV_PY_OUT}/${name}
                     DEPENDS ${src} VERBATIM)
  list(APPEND TV_PY_COPIES ${TV_PY_OUT}/${name})
endforeach()
add_custom_target(tv_python ALL DEPENDS ${TV_PY_COPIES} tv_python_core)

# pytest files, one ctest entry each (ctest -j runs them in parallel). Each test sets its own
# environment: the module from this build, the program for the CLI comparisons.
set(TV_PY_TEST_ENV "PYTHONPATH=${CMAKE_BINARY_DIR}/python;TV_BINARY=$<TARGET_FILE:turingvertex>;TV_SOURCE_DIR=${CMAKE_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1;TV_REQUIRE_MODULE=1;MPLBACKEND=Agg")
if(TV_SANITIZE)
  # An ASan-built module in an uninstrumented interpreter: the ASan runtime must be loaded first
  # (LD_PRELOAD), and the interpreter's own allocations alive at exit are not leaks of ours
  # (detect_leaks=0; the C++ suite keeps LeakSanitizer on). Checked: an out-of-bounds read in the
  # module is reported, numpy and pandas load.
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE TV_LIBASAN
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  list(APPEND TV_PY_TEST_ENV "LD_PRELOAD=${TV_LIBASAN}" "ASAN_OPTIONS=detect_leaks=0" "TV_SANITIZE=1")
endif()
file(GLOB TV_PY_TESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/python/test_*.py)
foreach(t ${TV_PY_TESTS})
  get_filename_component(name ${t} NAME_WE)
  add_test(NAME Python.${name}
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider --durations=3 ${t}
           WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(Python.${name} PROPERTIES
    ENVIRONMENT "${TV_PY_TEST_ENV}"
    TIMEOUT 300)
endforeach()
