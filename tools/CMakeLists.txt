# Tools built with the project: benchmarks and converters (each tools/*_tool.c or bench_*.c).
file(GLOB HEADINGD_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.c ${CMAKE_CURRENT_SOURCE_DIR}/*_tool.c)
foreach(tool_source ${HEADINGD_TOOL_SOURCES})
  get_filename_component(tool_name ${tool_source} NAME_WE)
  add_executable(${tool_name} ${tool_source})
  target_compile_options(${tool_name} PRIVATE ${HEADINGD_WARNINGS})
  target_compile_definitions(${tool_name} PRIVATE _GNU_SOURCE
    HEADINGD_SHARED_DIR="${CMAKE_SOURCE_DIR}/../shared" HEADINGD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  target_link_libraries(${tool_name} PRIVATE headingd_core)
  set_target_properties(${tool_name} PROPERTIES LINKER_LANGUAGE CXX)
endforeach()
