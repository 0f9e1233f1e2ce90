# The manual pages: headingd(8) is written by hand (headingd.8.in: the version and date are
# filled in here); headingd.conf(5) is generated from config/headingd.conf and config/sim.conf
# (gen-headingd-conf-man.py), so it says what the shipped files say. Both are compressed with
# gzip -9n (Debian policy 12.1: no timestamp, so the package is reproducible) and installed in
# man8/ and man5/. tests/e2e/test_man_pages.sh checks them against the code.
set(HEADINGD_MAN_DATE "2026-12-17" CACHE STRING "date on the manual pages (the release's)")
find_package(Python3 REQUIRED COMPONENTS Interpreter)
find_program(HEADINGD_GZIP gzip REQUIRED)
set(man_out ${CMAKE_BINARY_DIR}/man)
file(MAKE_DIRECTORY ${man_out})
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/headingd.8.in ${man_out}/headingd.8 @ONLY)
add_custom_command(
  OUTPUT ${man_out}/headingd.conf.5
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/gen-headingd-conf-man.py
          ${CMAKE_SOURCE_DIR}/config/headingd.conf ${CMAKE_SOURCE_DIR}/config/sim.conf
          ${PROJECT_VERSION} ${HEADINGD_MAN_DATE} ${man_out}/headingd.conf.5
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gen-headingd-conf-man.py ${CMAKE_SOURCE_DIR}/config/headingd.conf
          ${CMAKE_SOURCE_DIR}/config/sim.conf
  COMMENT "Generating headingd.conf(5) from config/headingd.conf"
  VERBATIM)
set(man_gz "")
foreach(page headingd.8 headingd.conf.5)
  add_custom_command(
    OUTPUT ${man_out}/${page}.gz
    COMMAND sh -c "'${HEADINGD_GZIP}' -9n -c '${man_out}/${page}' > '${man_out}/${page}.gz'"
    DEPENDS ${man_out}/${page}
    VERBATIM)
  list(APPEND man_gz ${man_out}/${page}.gz)
endforeach()
add_custom_target(headingd_man_pages ALL DEPENDS ${man_gz})
install(FILES ${man_out}/headingd.8.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man8)
install(FILES ${man_out}/headingd.conf.5.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man5)
