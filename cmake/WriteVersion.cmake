# Run at every build (cmake -P, from core/CMakeLists.txt): writes the version source with the
# commit the binaries are built from, so the files they write name it. "-dirty" marks a build
# with uncommitted changes. configure_file leaves the output untouched when nothing changed, so
# an unchanged commit recompiles nothing.
#   -DSOURCE_DIR= -DIN= -DOUT= -DPROJECT_VERSION= -DCMAKE_BUILD_TYPE=
execute_process(COMMAND git describe --always --dirty --abbrev=10 --match=NONE
                WORKING_DIRECTORY ${SOURCE_DIR}
                OUTPUT_VARIABLE CHUTELAB_GIT_HASH OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT CHUTELAB_GIT_HASH)
  set(CHUTELAB_GIT_HASH "unknown")  # not a git checkout (a source archive)
endif()
configure_file(${IN} ${OUT} @ONLY)
