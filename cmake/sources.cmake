# Explicit source lists (no GLOB): every .cpp is named in exactly one list, lists are sorted.
#
# tv_sources(<var> <file>...) sets <var> to the files (relative to the repository root) as
# absolute paths, after checking that each exists and that the list is sorted.
# tv_check_source_lists(<folder>...) fails the configure step when a .cpp under the folders is in
# no list (a forgotten file), and writes the listed files for the test Build.SourceLists, which
# runs this file as a script (cmake -DSRC=... -DLISTED=... -DFOLDERS=... -P sources.cmake) to catch a
# file added after the last configure.

if(CMAKE_SCRIPT_MODE_FILE)
  cmake_policy(VERSION 3.20)
endif()

# The .cpp files under FOLDERS (relative to root) that are not in `listed`, into <out>.
function(tv_unlisted_sources out root listed)
  set(missing "")
  foreach(folder IN LISTS ARGN)
    file(GLOB_RECURSE found RELATIVE ${root} ${root}/${folder}/*.cpp)
    foreach(f IN LISTS found)
      if(NOT f IN_LIST listed)
        list(APPEND missing ${f})
      endif()
    endforeach()
  endforeach()
  list(SORT missing)
  set(${out} "${missing}" PARENT_SCOPE)
endfunction()

function(tv_unlisted_message out missing)
  list(JOIN missing "\n  " text)
  string(CONCAT msg "these sources are in no list of CMakeLists.txt (add each to the list of its "
                   "target, keeping the list sorted):\n  ${text}")
  set(${out} "${msg}" PARENT_SCOPE)
endfunction()

if(CMAKE_SCRIPT_MODE_FILE)
  file(READ ${LISTED} listed)
  string(REPLACE "|" ";" folders "${FOLDERS}")
  tv_unlisted_sources(missing ${SRC} "${listed}" ${folders})
  if(missing)
    tv_unlisted_message(text "${missing}")
    message(FATAL_ERROR "${text}")
  endif()
  list(LENGTH listed n)
  message(STATUS "every .cpp under ${folders} is in a source list (${n} listed)")
  return()
endif()

function(tv_sources var)
  set(sorted ${ARGN})
  list(SORT sorted)
  if(NOT "${sorted}" STREQUAL "${ARGN}")
    list(JOIN sorted "\n    " text)
    message(FATAL_ERROR "tv_sources(${var}): keep the list sorted:\n    ${text}")
  endif()
  set(abs "")
  foreach(f IN LISTS ARGN)
    if(NOT EXISTS ${CMAKE_SOURCE_DIR}/${f})
      message(FATAL_ERROR "tv_sources(${var}): ${f} does not exist")
    endif()
    list(APPEND abs ${CMAKE_SOURCE_DIR}/${f})
  endforeach()
  set(${var} ${abs} PARENT_SCOPE)
  set_property(GLOBAL APPEND PROPERTY TV_LISTED_SOURCES ${ARGN})
endfunction()

function(tv_check_source_lists)
  get_property(listed GLOBAL PROPERTY TV_LISTED_SOURCES)
  tv_unlisted_sources(missing ${CMAKE_SOURCE_DIR} "${listed}" ${ARGN})
  if(missing)
    tv_unlisted_message(text "${missing}")
    message(FATAL_ERROR "${text}")
  endif()
  file(WRITE ${CMAKE_BINARY_DIR}/listed_sources.txt "${listed}")
  list(JOIN ARGN "|" folders)
  set(TV_SOURCE_FOLDERS "${folders}" PARENT_SCOPE)
endfunction()
