# Every tests/test_*.c is one ctest executable linked against the core library.
# Test data: ../shared/data (real recordings, WMM) is passed in by path.
get_filename_component(HEADINGD_SHARED_DIR ${CMAKE_SOURCE_DIR}/../shared ABSOLUTE)
file(GLOB HEADINGD_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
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
  target_link_libraries(${test_name} PRIVATE headingd_core)
  set_target_properties(${test_name} PROPERTIES LINKER_LANGUAGE CXX)
  # Tests may run the CLI and read the build-tree magnetic model.
  add_dependencies(${test_name} headingd headingd_magnetic_model)
  add_test(NAME ${test_name} COMMAND ${test_name})
  set_tests_properties(${test_name} PROPERTIES TIMEOUT 300
    ENVIRONMENT "HEADINGD_BIN=$<TARGET_FILE:headingd>")
endforeach()

# Shell-driven tests (tests/*.sh) run the installed-layout binary end to end.
file(GLOB HEADINGD_SHELL_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.sh)
foreach(test_script ${HEADINGD_SHELL_TESTS})
  get_filename_component(test_name ${test_script} NAME_WE)
  add_test(NAME ${test_name} COMMAND bash ${test_script})
  set_tests_properties(${test_name} PROPERTIES TIMEOUT 600
    ENVIRONMENT "HEADINGD_BIN=$<TARGET_FILE:headingd>;HEADINGD_SOURCE_DIR=${CMAKE_SOURCE_DIR};HEADINGD_BINARY_DIR=${CMAKE_BINARY_DIR};HEADINGD_SHARED_DIR=${HEADINGD_SHARED_DIR}")
endforeach()
