# Rooms: which folders of this repository a target may #include from.
#
# No target has the repository root on its include path. Each gets one private include root,
# ${CMAKE_BINARY_DIR}/rooms/<target>, holding a symbolic link per allowed entry (a folder, or a
# single header, named relative to the repository root). `#include "src/run/run.h"` in a target
# whose room has no src/ fails to compile ("No such file or directory"). The rooms are private:
# linking a library does not open its room to the linker; every target lists what it sees.
# The test Build.Rooms (cmake/check_rooms.cmake) compiles probes with the targets' real flags.
#
# The root's path relative to the build dir is the same in every build dir and worktree, so
# ccache (CCACHE_BASEDIR = the worktree, set by scripts/setup.sh) shares objects between them.

# tv_room(<target> <entry>...)
function(tv_room target)
  set(root ${CMAKE_BINARY_DIR}/rooms/${target})
  file(MAKE_DIRECTORY ${root})
  # Remove links that are no longer in the list (never following a link: CMP0009).
  file(GLOB_RECURSE old LIST_DIRECTORIES true RELATIVE ${root} ${root}/*)
  foreach(o IN LISTS old)
    if(IS_SYMLINK ${root}/${o} AND NOT o IN_LIST ARGN)
      file(REMOVE ${root}/${o})
    endif()
  endforeach()
  foreach(entry IN LISTS ARGN)
    if(NOT EXISTS ${CMAKE_SOURCE_DIR}/${entry})
      message(FATAL_ERROR "tv_room(${target}): ${entry} does not exist in ${CMAKE_SOURCE_DIR}")
    endif()
    get_filename_component(parent ${root}/${entry} DIRECTORY)
    file(MAKE_DIRECTORY ${parent})
    if(NOT IS_SYMLINK ${root}/${entry})
      file(CREATE_LINK ${CMAKE_SOURCE_DIR}/${entry} ${root}/${entry} SYMBOLIC)
    endif()
  endforeach()
  target_include_directories(${target} PRIVATE ${root})
  set_property(GLOBAL APPEND PROPERTY TV_ROOMS "${target}")
endfunction()
