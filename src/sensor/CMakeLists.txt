# The sensor layer. The bus interface (bus.c) is a library of its own: the simulator sits
# behind it and may use nothing else of this layer.
add_library(headingd_sensor_bus STATIC bus.c)
target_include_directories(headingd_sensor_bus PUBLIC ${CMAKE_SOURCE_DIR}/include)
target_link_libraries(headingd_sensor_bus PRIVATE headingd_build_flags PUBLIC headingd_base)

# libgpiod 1.6 (Debian bookworm, Raspberry Pi OS) and 2.x differ in API: gpio_line_set.c is
# the same for both, and one backend per major version (gpio_line_handle_v1.c, _v2.c) makes the
# library calls. The one for the libgpiod pkg-config found is compiled; the glob leaves both out.
string(REGEX MATCH "^[0-9]+" HEADINGD_GPIOD_API_MAJOR "${GPIOD_VERSION}")
if(HEADINGD_GPIOD_API_MAJOR LESS 2)
  set(HEADINGD_GPIO_BACKEND gpio_line_handle_v1.c)
else()
  set(HEADINGD_GPIO_BACKEND gpio_line_handle_v2.c)
endif()
message(STATUS "GPIO lines: libgpiod ${GPIOD_VERSION}, backend src/sensor/${HEADINGD_GPIO_BACKEND}")

headingd_layer(sensor sensor EXCLUDE bus.c gpio_line_handle_v1.c gpio_line_handle_v2.c
  LINKS headingd_sensor_bus headingd_base PkgConfig::GPIOD)
target_sources(headingd_sensor PRIVATE ${HEADINGD_GPIO_BACKEND})
