cmake_minimum_required(VERSION 3.18)
project(headingd VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

# The shipped unit runs /usr/bin/headingd and reads /etc/headingd: install there by default
# (GNUInstallDirs then puts sysconf in /etc). -DCMAKE_INSTALL_PREFIX=... still overrides.
if(CMAKE_INSTALL_PREFIX_INITIALIZED_TO_DEFAULT)
  set(CMAKE_INSTALL_PREFIX /usr CACHE PATH "install prefix" FORCE)
endif()
include(GNUInstallDirs)

option(HEADINGD_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HEADINGD_FUZZ "Build libFuzzer targets (needs clang)" OFF)

# Warnings apply to project code only (generated LCM bindings get their own, milder set).
set(HEADINGD_WARNINGS
  -Wall -Wextra -Werror -Wshadow -Wpointer-arith -Wcast-align -Wwrite-strings
  -Wformat=2 -Wundef -Wvla -Wnull-dereference
  -Wno-format-truncation)  # bounded message buffers truncate by design
set(HEADINGD_C_WARNINGS -Wstrict-prototypes -Wmissing-prototypes -Wold-style-definition)

if(HEADINGD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
pkg_check_modules(GPIOD REQUIRED IMPORTED_TARGET libgpiod)
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
pkg_check_modules(LAPACKE REQUIRED IMPORTED_TARGET lapacke)
pkg_check_modules(GEOGRAPHICLIB REQUIRED IMPORTED_TARGET geographiclib)
find_program(LCM_GEN lcm-gen REQUIRED)

# Where the installed daemon looks for its magnetic model (GeographicLib's own layout:
# <dir>/magnetic/wmm2025.wmm). GEOGRAPHICLIB_MAGNETIC_PATH / GEOGRAPHICLIB_DATA still win at run time.
set(HEADINGD_DATADIR "${CMAKE_INSTALL_FULL_DATADIR}/headingd")

# One static library per layer (src/<layer>/, headers in include/headingd/<layer>/), each
# linking only the layers its rule allows (src/CMakeLists.txt; tests/unit/test_layers.py
# checks every #include and every symbol against the same rules). headingd_core is all of
# them together, for the CLI, tests, fuzzers and benchmarks.
# For a private build while a neighbour's module is half-written:
# -DHEADINGD_EXCLUDE_REGEX="sim_lsm303|test_sim" drops matching sources and tests.
set(HEADINGD_EXCLUDE_REGEX "" CACHE STRING "regex of src/ and tests/ files to leave out (development only)")

add_subdirectory(tools/bindings/lcm)
add_subdirectory(src)

add_subdirectory(tools)

enable_testing()
add_subdirectory(tests)
# tests/fuzz builds the corpus replayers always and the libFuzzer targets only with HEADINGD_FUZZ.
if(EXISTS ${CMAKE_SOURCE_DIR}/tests/fuzz/CMakeLists.txt)
  add_subdirectory(tests/fuzz)
endif()

# ---- install layout (also the Debian package's; see tools/packaging/) ----
install(TARGETS headingd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# systemd's own pkg-config variables give the distribution's directories (bookworm:
# /lib/systemd/system, /usr/lib/sysusers.d); the fallbacks are the same.
pkg_get_variable(HEADINGD_SYSTEMD_UNITDIR systemd systemdsystemunitdir)
pkg_get_variable(HEADINGD_SYSUSERSDIR systemd sysusersdir)
if(NOT HEADINGD_SYSTEMD_UNITDIR)
  set(HEADINGD_SYSTEMD_UNITDIR /lib/systemd/system)
endif()
if(NOT HEADINGD_SYSUSERSDIR)
  set(HEADINGD_SYSUSERSDIR /usr/lib/sysusers.d)
endif()
set(HEADINGD_SYSTEMD_UNITDIR ${HEADINGD_SYSTEMD_UNITDIR} CACHE PATH "where headingd.service goes")
set(HEADINGD_SYSUSERSDIR ${HEADINGD_SYSUSERSDIR} CACHE PATH "where the sysusers.d file goes")
install(FILES systemd/headingd.service DESTINATION ${HEADINGD_SYSTEMD_UNITDIR})
install(FILES systemd/headingd.sysusers DESTINATION ${HEADINGD_SYSUSERSDIR} RENAME headingd.conf)
# The config is a conffile in the package (tools/packaging/conffiles): dpkg keeps local edits.
install(FILES config/headingd.conf DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/headingd)
install(FILES config/sim.conf DESTINATION ${CMAKE_INSTALL_DATADIR}/headingd)
# (The magnetic model: tools/CMakeLists.txt; the .lcm type files: tools/bindings/lcm/CMakeLists.txt.)
install(DIRECTORY tools/bindings/lcm/python/ DESTINATION ${CMAKE_INSTALL_DATADIR}/headingd/lcm/python
  PATTERN __pycache__ EXCLUDE)
install(DIRECTORY tools/bindings/lcm/c/ DESTINATION ${CMAKE_INSTALL_DATADIR}/headingd/lcm/c)
install(FILES tools/examples/subscribe_heading_tool.c tools/examples/publish_heading_tool.c
  DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)
install(PROGRAMS tools/examples/subscribe_heading.py tools/examples/publish_motion.py DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES LICENSE DESTINATION ${CMAKE_INSTALL_DOCDIR} RENAME copyright)
# The manual pages headingd(8) and headingd.conf(5).
add_subdirectory(tools/man)
# Bash completion, where bash-completion loads it on first use (its pkg-config variable when
# bash-completion is installed; the same directory otherwise).
pkg_get_variable(HEADINGD_BASH_COMPLETIONSDIR bash-completion completionsdir)
if(NOT HEADINGD_BASH_COMPLETIONSDIR)
  set(HEADINGD_BASH_COMPLETIONSDIR ${CMAKE_INSTALL_DATADIR}/bash-completion/completions)
endif()
install(FILES tools/completion/headingd.bash DESTINATION ${HEADINGD_BASH_COMPLETIONSDIR} RENAME headingd)

include(tools/packaging/cpack.cmake)
