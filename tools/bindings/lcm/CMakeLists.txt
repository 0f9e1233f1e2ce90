# LCM message types: compiled by lcm-gen at build time (C for the daemon; Python is generated
# beside these files by tools/scripts/gen-lcm-bindings.sh so it ships with the examples).
file(GLOB HEADINGD_LCM_TYPES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
set(LCM_C_OUT ${CMAKE_CURRENT_BINARY_DIR}/c)
set(HEADINGD_LCM_C_SOURCES "")
set(HEADINGD_LCM_C_HEADERS "")
foreach(type_file ${HEADINGD_LCM_TYPES})
  get_filename_component(type_name ${type_file} NAME_WE)
  list(APPEND HEADINGD_LCM_C_SOURCES ${LCM_C_OUT}/headingd_${type_name}.c)
  list(APPEND HEADINGD_LCM_C_HEADERS ${LCM_C_OUT}/headingd_${type_name}.h)
endforeach()
if(HEADINGD_LCM_TYPES)
  add_custom_command(
    OUTPUT ${HEADINGD_LCM_C_SOURCES} ${HEADINGD_LCM_C_HEADERS}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${LCM_C_OUT}
    COMMAND ${LCM_GEN} --c --c-cpath ${LCM_C_OUT} --c-hpath ${LCM_C_OUT} ${HEADINGD_LCM_TYPES}
    DEPENDS ${HEADINGD_LCM_TYPES}
    COMMENT "lcm-gen: C bindings for headingd message types")
  add_library(headingd_lcmtypes STATIC ${HEADINGD_LCM_C_SOURCES})
else()
  add_library(headingd_lcmtypes INTERFACE)
endif()
target_include_directories(headingd_lcmtypes PUBLIC ${LCM_C_OUT})
target_link_libraries(headingd_lcmtypes PUBLIC PkgConfig::LCM)
set_target_properties(headingd_lcmtypes PROPERTIES POSITION_INDEPENDENT_CODE ON)
install(FILES ${HEADINGD_LCM_TYPES} DESTINATION ${CMAKE_INSTALL_DATADIR}/headingd/lcm)
