# Run at every build (cmake -P, from core/CMakeLists.txt): writes the version source with the
# commit the binaries are built from, so the files they write name it. "-dirty" marks a build
# with uncommitted changes; --match=NONE keeps tags out, so the name is always the bare hash.
# configure_file leaves the output untouched when nothing changed, so an unchanged commit
# recompiles nothing.
#   -DGIT_EXECUTABLE= -DSOURCE_DIR= -DIN= -DOUT= -DPROJECT_VERSION= -DCMAKE_BUILD_TYPE=
set(CHUTELAB_GIT_HASH "unknown")  # not a git checkout (a source archive), or no git
if(GIT_EXECUTABLE)
  # Only the source tree's own repository: an archive unpacked inside another work tree must
  # not take that one's commit.
  execute_process(COMMAND "${GIT_EXECUTABLE}" rev-parse --show-toplevel
                  WORKING_DIRECTORY "${SOURCE_DIR}"
                  OUTPUT_VARIABLE top OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(top)
    file(REAL_PATH "${top}" top)
    file(REAL_PATH "${SOURCE_DIR}" source)
    if(top STREQUAL source)
      execute_process(COMMAND "${GIT_EXECUTABLE}" describe --always --dirty --abbrev=10 --match=NONE
                      WORKING_DIRECTORY "${SOURCE_DIR}"
                      OUTPUT_VARIABLE hash OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
      if(hash)
        set(CHUTELAB_GIT_HASH "${hash}")
      endif()
    endif()
  endif()
endif()
configure_file("${IN}" "${OUT}" @ONLY)
