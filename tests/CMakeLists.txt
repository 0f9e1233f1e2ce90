# Tests by tier: unit/ (one C program per module), accuracy/ (against real recordings and the
# simulator's truth at scale), e2e/ (the shell tests that run the daemon and the CLI, with
# their helpers), soak/, fuzz/ (the seed corpus replayed), vm/ (the real kernel under qemu).
# Every test_*.c is one ctest executable linked against the core library.
# Test data: ../shared/data (real recordings, WMM) is passed in by path.
get_filename_component(HEADINGD_SHARED_DIR ${CMAKE_SOURCE_DIR}/../shared ABSOLUTE)
file(GLOB HEADINGD_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_*.c
  ${CMAKE_CURRENT_SOURCE_DIR}/accuracy/test_*.c)
if(HEADINGD_EXCLUDE_REGEX)
  list(FILTER HEADINGD_TEST_SOURCES EXCLUDE REGEX "${HEADINGD_EXCLUDE_REGEX}")
endif()
foreach(test_source ${HEADINGD_TEST_SOURCES})
  get_filename_component(test_name ${test_source} NAME_WE)
  add_executable(${test_name} ${test_source})
  target_compile_options(${test_name} PRIVATE ${HEADINGD_WARNINGS})
  target_compile_definitions(${test_name} PRIVATE _GNU_SOURCE
    HEADINGD_SHARED_DIR="${HEADINGD_SHARED_DIR}"
    HEADINGD_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    HEADINGD_BINARY_DIR="${CMAKE_BINARY_DIR}"
    HEADINGD_VERSION="${PROJECT_VERSION}")
  # check.h and the shared test helpers are in unit/.
  target_include_directories(${test_name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/unit)
  target_link_libraries(${test_name} PRIVATE headingd_core)
  set_target_properties(${test_name} PROPERTIES LINKER_LANGUAGE CXX)
  # Tests may run the CLI and read the build-tree magnetic model.
  add_dependencies(${test_name} headingd headingd_magnetic_model)
  # test_conf_man reads the generated manual page.
  if(test_name STREQUAL "test_conf_man")
    add_dependencies(${test_name} headingd_man_pages)
  endif()
  add_test(NAME ${test_name} COMMAND ${test_name})
  set_tests_properties(${test_name} PROPERTIES TIMEOUT 300
    ENVIRONMENT "HEADINGD_BIN=$<TARGET_FILE:headingd>")
endforeach()

# Shell-driven tests (test_*.sh in every tier) run the installed-layout binary end to end.
file(GLOB HEADINGD_SHELL_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.sh)
foreach(test_script ${HEADINGD_SHELL_TESTS})
  get_filename_component(test_name ${test_script} NAME_WE)
  add_test(NAME ${test_name} COMMAND bash ${test_script})
  set_tests_properties(${test_name} PROPERTIES TIMEOUT 600
    ENVIRONMENT "HEADINGD_BIN=$<TARGET_FILE:headingd>;HEADINGD_SOURCE_DIR=${CMAKE_SOURCE_DIR};HEADINGD_BINARY_DIR=${CMAKE_BINARY_DIR};HEADINGD_SHARED_DIR=${HEADINGD_SHARED_DIR}")
endforeach()
# The ctest timeouts catch a hang, not slowness: every test bounds its own waits. 600 s is
# over 4 x the longest shell test but test_recalibration's 229 s (quiet 2-core machine): it is
# CPU-bound, and with CI's ctest -j2 beside other sessions' work the machine runs 2-3 x slower,
# which would bring it near 600 s.
if(TEST test_recalibration)
  set_tests_properties(test_recalibration PROPERTIES TIMEOUT 1200)
endif()

# The layer rules (src/CMakeLists.txt): every #include and every call between the layers'
# libraries, with a self-test on planted violations.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME test_layers COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_layers.py
  --self-test --source ${CMAKE_SOURCE_DIR} --build ${CMAKE_BINARY_DIR})
set_tests_properties(test_layers PROPERTIES TIMEOUT 120)
