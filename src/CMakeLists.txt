# The layers, lowest first. Each may use only the layers below it that its rule names:
#   base       nothing                    (errors, log, clock, event loop, vectors, sample)
#   engine     base                       (the per-sample heading pipeline and its gates)
#   calib      engine, base               (fits, sessions, calibration files, reports)
#   geo        base                       (World Magnetic Model, grid convergence)
#   sensor     base                       (the bus, the LSM303 driver, GPIO lines)
#   recording  base                       (the raw-sample CSV, raw samples from LCM logs)
#   sim        base, the sensor bus interface (sensor/bus.h) only
#   publish    the engine's face (engine/heading.h, engine/motion_input.h), base
#   config     engine, sensor, sim, geo, base
#   daemon     everything below
#   cli        anything
# A layer's library links exactly the layers its rule allows, so a call across a forbidden
# edge does not link; tests/unit/test_layers.py names any forbidden #include.

# Compile settings every layer shares (warnings, feature macros, build-time paths).
add_library(headingd_build_flags INTERFACE)
target_include_directories(headingd_build_flags INTERFACE ${CMAKE_SOURCE_DIR}/include)
target_compile_options(headingd_build_flags INTERFACE ${HEADINGD_WARNINGS}
  $<$<COMPILE_LANGUAGE:C>:${HEADINGD_C_WARNINGS}>)
target_compile_definitions(headingd_build_flags INTERFACE
  _GNU_SOURCE
  HEADINGD_VERSION="${PROJECT_VERSION}")

# headingd_layer(NAME DIR [LINKS lib...]): the sources of src/DIR (not its subfolders) as
# the static library headingd_NAME, linking LINKS publicly.
# Sources named in EXCLUDE (file names in that folder) belong to another library.
set(HEADINGD_SRC ${CMAKE_CURRENT_SOURCE_DIR})
function(headingd_layer name dir)
  cmake_parse_arguments(arg "" "" "LINKS;EXCLUDE" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${HEADINGD_SRC}/${dir}/*.c ${HEADINGD_SRC}/${dir}/*.cpp)
  foreach(excluded ${arg_EXCLUDE})
    list(REMOVE_ITEM sources ${HEADINGD_SRC}/${dir}/${excluded})
  endforeach()
  if(HEADINGD_EXCLUDE_REGEX)
    list(FILTER sources EXCLUDE REGEX "${HEADINGD_EXCLUDE_REGEX}")
  endif()
  add_library(headingd_${name} STATIC ${sources})
  target_include_directories(headingd_${name} PUBLIC ${CMAKE_SOURCE_DIR}/include)
  target_link_libraries(headingd_${name} PRIVATE headingd_build_flags PUBLIC ${arg_LINKS})
endfunction()

headingd_layer(base base LINKS m)
# The engine's face (engine/heading.h, engine/motion_input.h): what publish/ may use.
add_library(headingd_engine_face STATIC engine/heading.c)
target_include_directories(headingd_engine_face PUBLIC ${CMAKE_SOURCE_DIR}/include)
target_link_libraries(headingd_engine_face PRIVATE headingd_build_flags PUBLIC headingd_base)
headingd_layer(engine engine EXCLUDE heading.c LINKS headingd_engine_face headingd_base)
headingd_layer(calib calib LINKS headingd_engine headingd_base PkgConfig::JANSSON PkgConfig::LAPACKE)
headingd_layer(geo geo LINKS headingd_base PkgConfig::GEOGRAPHICLIB)
target_compile_definitions(headingd_geo PRIVATE
  HEADINGD_DATADIR="${HEADINGD_DATADIR}"
  HEADINGD_BUILD_DATADIR="${CMAKE_BINARY_DIR}/data")
add_subdirectory(sensor)
# recording reads LCM event logs with liblcm and the generated raw_sample_t (raw_lcmlog.c).
headingd_layer(recording recording LINKS headingd_base headingd_lcmtypes PkgConfig::LCM)
headingd_layer(sim sim LINKS headingd_sensor_bus headingd_base)
headingd_layer(publish_socket publish/socket LINKS headingd_engine_face headingd_base PkgConfig::JANSSON)
headingd_layer(publish_lcm publish/lcm LINKS headingd_engine_face headingd_base headingd_lcmtypes
  PkgConfig::LCM)
headingd_layer(config config LINKS headingd_engine headingd_sensor headingd_sim headingd_geo headingd_base
  PkgConfig::INIH)
# The daemon runs recalibration fits on a thread (daemon_fit_worker).
find_package(Threads REQUIRED)
headingd_layer(daemon daemon LINKS headingd_config headingd_publish_socket headingd_publish_lcm
  headingd_recording headingd_sim headingd_sensor headingd_geo headingd_calib headingd_engine headingd_base
  PkgConfig::SYSTEMD PkgConfig::JANSSON Threads::Threads)
headingd_layer(cli cli EXCLUDE main.c LINKS headingd_daemon)

# Everything, for tests, fuzzers and tools.
add_library(headingd_core INTERFACE)
target_link_libraries(headingd_core INTERFACE headingd_cli headingd_daemon headingd_config
  headingd_publish_socket headingd_publish_lcm headingd_recording headingd_sim headingd_sensor
  headingd_geo headingd_calib headingd_engine headingd_engine_face headingd_sensor_bus headingd_base)

add_executable(headingd cli/main.c)
target_link_libraries(headingd PRIVATE headingd_build_flags headingd_cli)
# The geo layer has a C++ part (GeographicLib wrapper): link with the C++ driver. The binary
# stays at the top of the build tree (build/headingd), where the scripts and README run it.
set_target_properties(headingd PROPERTIES LINKER_LANGUAGE CXX
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
