# Per-target settings for chutelab's own code: C++20, strict warnings, optional sanitizers.
function(chutelab_target_settings target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror)
  # Nothing here traps on floating-point exceptions or reads errno after sqrt; without these
  # GCC will not if-convert float compares and conversions, nor vectorise sqrt, which keeps
  # loops such as the resampling weights and the contact kernel scalar. Values are unchanged
  # (no reassociation, no fast-math).
  target_compile_options(${target} PRIVATE -fno-trapping-math -fno-math-errno)
  # GCC 12 reports -Wrestrict on ordinary std::string concatenation at -O2/-O3 (GCC bug 105329,
  # fixed in 13); the warning is off for that compiler only.
  # It also reports -Wmaybe-uninitialized inside its own AVX-512 headers wherever Eigen's
  # linear algebra is inlined with -march=native (GCC bug 105593, fixed in 13).
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-restrict -Wno-maybe-uninitialized)
  endif()
  # The hot loops (resampling, correlation, contact forces) are written to vectorise; AVX2/FMA
  # roughly doubles their speed over the SSE2 baseline. Off for portable binaries.
  if(CHUTELAB_NATIVE)
    target_compile_options(${target} PRIVATE -march=native)
  endif()
  # Eigen's heap alignment follows the vector unit (64 bytes with AVX-512), but Debian's Ceres is
  # built for the x86-64 baseline (16). Eigen templates instantiated by both are merged by the
  # linker, so the two must agree, or memory allocated by one is freed by the other's rule.
  target_compile_definitions(${target} PUBLIC EIGEN_MAX_ALIGN_BYTES=16
                                              EIGEN_MAX_STATIC_ALIGN_BYTES=16)
  if(CHUTELAB_SANITIZE)
    target_compile_options(${target} PUBLIC -fsanitize=address,undefined -fno-omit-frame-pointer
                                            -fno-sanitize-recover=undefined)
    target_link_options(${target} PUBLIC -fsanitize=address,undefined)
  endif()
endfunction()

# chutelab_add_library(<name> SOURCES ... DEPS ...): target chutelab_<name>, alias chutelab::<name>,
# public headers in <name>/include.
function(chutelab_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(chutelab_${name} STATIC ${ARG_SOURCES})
  add_library(chutelab::${name} ALIAS chutelab_${name})
  target_include_directories(chutelab_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(chutelab_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  chutelab_target_settings(chutelab_${name})
endfunction()

# chutelab_add_test(<name> SOURCES ... DEPS ... [LABELS ...] [TIMEOUT s]): one GoogleTest
# executable; TIMEOUT overrides scripts/test.sh's 600 s for each of its tests.
function(chutelab_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  chutelab_target_settings(${name})
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  if(ARG_TIMEOUT)
    gtest_discover_tests(${name} PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT}
                         DISCOVERY_TIMEOUT 60)
  else()
    gtest_discover_tests(${name} PROPERTIES LABELS "${ARG_LABELS}" DISCOVERY_TIMEOUT 60)
  endif()
endfunction()
