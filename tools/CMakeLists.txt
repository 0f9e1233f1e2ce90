# Tools built with the project: benchmarks (bench/bench_*.c), the shipped examples
# (examples/*_tool.c) and the magnetic model's converter (data/wmm/wmm_convert_tool.c).
function(headingd_tool tool_source)
  get_filename_component(tool_name ${tool_source} NAME_WE)
  add_executable(${tool_name} ${tool_source})
  target_compile_options(${tool_name} PRIVATE ${HEADINGD_WARNINGS})
  target_compile_definitions(${tool_name} PRIVATE _GNU_SOURCE
    HEADINGD_SHARED_DIR="${CMAKE_SOURCE_DIR}/../shared" HEADINGD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  target_link_libraries(${tool_name} PRIVATE headingd_core)
  set_target_properties(${tool_name} PROPERTIES LINKER_LANGUAGE CXX)
endfunction()
file(GLOB HEADINGD_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/bench_*.c
  ${CMAKE_CURRENT_SOURCE_DIR}/examples/*_tool.c ${CMAKE_CURRENT_SOURCE_DIR}/data/wmm/*_tool.c)
foreach(tool_source ${HEADINGD_TOOL_SOURCES})
  headingd_tool(${tool_source})
endforeach()

# The World Magnetic Model the project ships: NOAA's public-domain WMM2025.COF is committed
# under tools/data/wmm/ (a clean clone has no ../shared) and converted at build time into
# GeographicLib's format, in the build tree's data dir (where geomag_open looks when run
# from the build tree) and installed next to the daemon's other data.
set(HEADINGD_WMM_COF ${CMAKE_CURRENT_SOURCE_DIR}/data/wmm/WMM2025.COF)
set(HEADINGD_WMM_COF_SHA256 06791cd95faba7bdf4a709808f2715a53fe689b29c23b9886bc2196fa9b3eb13)
set(HEADINGD_MAGNETIC_DIR ${CMAKE_BINARY_DIR}/data/magnetic)
# Checked at configure time; CMAKE_CONFIGURE_DEPENDS re-runs the check if the file changes.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${HEADINGD_WMM_COF})
file(SHA256 ${HEADINGD_WMM_COF} headingd_wmm_sha256)
if(NOT headingd_wmm_sha256 STREQUAL HEADINGD_WMM_COF_SHA256)
  message(FATAL_ERROR "${HEADINGD_WMM_COF} has sha256 ${headingd_wmm_sha256}, expected "
    "${HEADINGD_WMM_COF_SHA256} (NOAA's WMM2025.COF of 11/13/2024): restore it from git "
    "or from https://www.ncei.noaa.gov/products/world-magnetic-model")
endif()
if(TARGET wmm_convert_tool)
  add_custom_command(
    OUTPUT ${HEADINGD_MAGNETIC_DIR}/wmm2025.wmm ${HEADINGD_MAGNETIC_DIR}/wmm2025.wmm.cof
    COMMAND ${CMAKE_COMMAND} -E make_directory ${HEADINGD_MAGNETIC_DIR}
    COMMAND wmm_convert_tool --input ${HEADINGD_WMM_COF} --output-dir ${HEADINGD_MAGNETIC_DIR}
            --name wmm2025
    DEPENDS wmm_convert_tool ${HEADINGD_WMM_COF}
    COMMENT "Converting WMM2025.COF to GeographicLib's magnetic model format"
    VERBATIM)
  add_custom_target(headingd_magnetic_model ALL
    DEPENDS ${HEADINGD_MAGNETIC_DIR}/wmm2025.wmm ${HEADINGD_MAGNETIC_DIR}/wmm2025.wmm.cof)
  add_dependencies(headingd headingd_magnetic_model)
  install(FILES ${HEADINGD_MAGNETIC_DIR}/wmm2025.wmm ${HEADINGD_MAGNETIC_DIR}/wmm2025.wmm.cof
    DESTINATION ${CMAKE_INSTALL_DATADIR}/headingd/magnetic)
endif()
