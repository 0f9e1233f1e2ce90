# Fuzz targets: one tests/fuzz/fuzz_<target>.c per parser, each defining LLVMFuzzerTestOneInput.
#
# Two ways to link each:
#   replay_<target>  any compiler, every build: replay_main.c feeds files to the target once.
#                    tests/fuzz/test_fuzz_corpus.sh replays corpus/<target>/ with it, so the normal
#                    ctest run (and its ASan+UBSan tree) keeps the seed corpus passing.
#   fuzz_<target>    only with -DHEADINGD_FUZZ=ON and clang: the libFuzzer binary that
#                    tools/scripts/fuzz.sh runs (configure with CC=clang CXX=clang++
#                    -DHEADINGD_FUZZ=ON -DHEADINGD_SANITIZE=ON).
file(GLOB HEADINGD_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.c)
set(HEADINGD_FUZZ_TARGET_NAMES "")

foreach(fuzz_source ${HEADINGD_FUZZ_SOURCES})
  get_filename_component(fuzz_name ${fuzz_source} NAME_WE)
  string(REGEX REPLACE "^fuzz_" "" target_name ${fuzz_name})
  list(APPEND HEADINGD_FUZZ_TARGET_NAMES ${target_name})

  add_executable(replay_${target_name} ${fuzz_source} ${CMAKE_CURRENT_SOURCE_DIR}/replay_main.c)
  target_compile_options(replay_${target_name} PRIVATE ${HEADINGD_WARNINGS} ${HEADINGD_C_WARNINGS})
  target_compile_definitions(replay_${target_name} PRIVATE _GNU_SOURCE)
  target_link_libraries(replay_${target_name} PRIVATE headingd_core)
  set_target_properties(replay_${target_name} PROPERTIES LINKER_LANGUAGE CXX)

  if(HEADINGD_FUZZ)
    add_executable(fuzz_${target_name} ${fuzz_source})
    target_compile_options(fuzz_${target_name} PRIVATE ${HEADINGD_WARNINGS} ${HEADINGD_C_WARNINGS}
      -fsanitize=fuzzer)
    target_compile_definitions(fuzz_${target_name} PRIVATE _GNU_SOURCE)
    target_link_options(fuzz_${target_name} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(fuzz_${target_name} PRIVATE headingd_core)
    set_target_properties(fuzz_${target_name} PROPERTIES LINKER_LANGUAGE CXX)
  endif()
endforeach()

# The target names, for tools/scripts/fuzz.sh and tests/fuzz/test_fuzz_corpus.sh to check against.
string(REPLACE ";" "\n" headingd_fuzz_target_lines "${HEADINGD_FUZZ_TARGET_NAMES}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/targets.txt "${headingd_fuzz_target_lines}\n")

if(HEADINGD_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "HEADINGD_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++ "
      "(Debian: apt-get install clang)")
  endif()
  # Coverage instrumentation for the code under test: every layer's library compiles with
  # headingd_build_flags (src/CMakeLists.txt); setting its options from here keeps the fuzz
  # knobs in this file.
  target_compile_options(headingd_build_flags INTERFACE -fsanitize=fuzzer-no-link)
  # clang does not know gcc's -Wno-format-truncation: without this, -Werror fails on it.
  target_compile_options(headingd_build_flags INTERFACE -Wno-unknown-warning-option)
  foreach(target_name ${HEADINGD_FUZZ_TARGET_NAMES})
    target_compile_options(fuzz_${target_name} PRIVATE -Wno-unknown-warning-option)
    target_compile_options(replay_${target_name} PRIVATE -Wno-unknown-warning-option)
  endforeach()
endif()
