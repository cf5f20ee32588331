# Build.Rooms: the include rooms hold (cmake/rooms.cmake). For each probe, takes the real compile
# command of SOURCE from compile_commands.json (the target's own flags: include roots, defines,
# standard), swaps the source for a one-line TU `#include "HEADER"` and preprocesses it.
# A forbidden header must fail with "not found"; an allowed one (the control, so that the probe
# itself is known to work) must preprocess cleanly.
#
# cmake -DBUILD=<build dir> -DSRC=<source dir> [-DTV_RENDER=ON] [-DTV_PYTHON_MODULE=ON] -P check_rooms.cmake
# Probes: "<source file>|<header>|<allow|deny>".
cmake_policy(VERSION 3.20)
set(PROBES
    "geometry/geometry.cpp|geometry/tissue.h|allow"
    "geometry/geometry.cpp|src/run/run.h|deny"
    "geometry/geometry.cpp|render/renderer.h|deny"
    "geometry/geometry_cache.cpp|src/run/run.h|deny"
    "geometry/network.cpp|python/bindings.h|deny"
    "src/run/run.cpp|src/run/run.h|allow"
    "src/run/run.cpp|geometry/tissue.h|allow"
    "src/run/run.cpp|render/renderer.h|deny"
    "src/run/run.cpp|src/run/frames.h|deny")
# tvrender and tvframes (src/ code that may draw), built with TV_RENDER=ON.
if(TV_RENDER)
  list(APPEND PROBES
       "render/renderer.cpp|render/renderer.h|allow"
       "render/renderer.cpp|geometry/types.h|allow"
       "render/renderer.cpp|geometry/tissue.h|deny"
       "render/renderer.cpp|src/scene/scene.h|deny"
       "src/run/frames.cpp|render/renderer.h|allow"
       "src/run/frames.cpp|src/run/frames.h|allow")
endif()
# The Python module (python/), when it is built (TV_PYTHON, not with TV_SANITIZE).
if(TV_PYTHON_MODULE)
  list(APPEND PROBES
       "python/bindings.cpp|python/bindings.h|allow"
       "python/bindings.cpp|src/run/simulation.h|allow"
       "python/bindings.cpp|render/renderer.h|allow"
       "python/bindings.cpp|tests/test_files.h|deny")
endif()

file(READ ${BUILD}/compile_commands.json db)
string(JSON n LENGTH "${db}")
math(EXPR last "${n} - 1")
set(fails 0)
set(probe ${BUILD}/rooms_probe.cpp)
foreach(p IN LISTS PROBES)
  string(REPLACE "|" ";" p "${p}")
  list(GET p 0 source)
  list(GET p 1 header)
  list(GET p 2 want)
  set(cmd "")
  foreach(i RANGE ${last})
    string(JSON file GET "${db}" ${i} file)
    if(file STREQUAL "${SRC}/${source}")
      string(JSON cmd GET "${db}" ${i} command)
      string(JSON dir GET "${db}" ${i} directory)
      break()
    endif()
  endforeach()
  if(cmd STREQUAL "")
    message(SEND_ERROR "no compile command for ${source} in ${BUILD}/compile_commands.json")
    math(EXPR fails "${fails} + 1")
    continue()
  endif()
  # Drop ccache, the output, the dependency file and the source; keep every other flag.
  separate_arguments(args UNIX_COMMAND "${cmd}")
  set(keep "")
  set(skip_next FALSE)
  foreach(a IN LISTS args)
    if(skip_next)
      set(skip_next FALSE)
    elseif(a MATCHES "^(-o|-MT|-MF|-MQ)$")
      set(skip_next TRUE)
    elseif(a MATCHES "^(-c|-MD|-MMD)$" OR a STREQUAL "${SRC}/${source}" OR a MATCHES "ccache$")
    else()
      list(APPEND keep "${a}")
    endif()
  endforeach()
  file(WRITE ${probe} "#include \"${header}\"\n")
  execute_process(COMMAND ${keep} -E ${probe} -o /dev/null WORKING_DIRECTORY ${dir}
                  RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
  if(want STREQUAL "allow")
    if(rc EQUAL 0)
      message(STATUS "ok: ${source}'s flags can include ${header}")
    else()
      message(SEND_ERROR "${source}'s flags cannot include ${header}, which its room allows:\n${err}")
      math(EXPR fails "${fails} + 1")
    endif()
  else()
    string(REGEX MATCH "No such file|not found" notfound "${err}")
    if(NOT rc EQUAL 0 AND notfound)
      message(STATUS "ok: ${source}'s flags refuse ${header}")
    elseif(rc EQUAL 0)
      message(SEND_ERROR "${source}'s flags can include ${header}: its room must not")
      math(EXPR fails "${fails} + 1")
    else()
      message(SEND_ERROR "probe of ${header} with ${source}'s flags failed for another reason:\n${err}")
      math(EXPR fails "${fails} + 1")
    endif()
  endif()
endforeach()
file(REMOVE ${probe})
if(fails GREATER 0)
  message(FATAL_ERROR "${fails} room probe(s) failed")
endif()
