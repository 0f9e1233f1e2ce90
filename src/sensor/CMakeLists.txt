# The sensor layer. The bus interface (bus.c) is a library of its own: the simulator sits
# behind it and may use nothing else of this layer.
add_library(headingd_sensor_bus STATIC bus.c)
target_include_directories(headingd_sensor_bus PUBLIC ${CMAKE_SOURCE_DIR}/include)
target_link_libraries(headingd_sensor_bus PRIVATE headingd_build_flags PUBLIC headingd_base)

headingd_layer(sensor sensor EXCLUDE bus.c LINKS headingd_sensor_bus headingd_base PkgConfig::GPIOD)
# libgpiod 1.6 (Debian bookworm, Raspberry Pi OS) and 2.x differ in API: gpio_lines.c picks.
string(REGEX MATCH "^[0-9]+" HEADINGD_GPIOD_API_MAJOR "${GPIOD_VERSION}")
target_compile_definitions(headingd_sensor PRIVATE HEADINGD_GPIOD_API_MAJOR=${HEADINGD_GPIOD_API_MAJOR})
