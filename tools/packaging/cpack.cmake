# Debian package (CPack DEB) for the native build (amd64) and the cross builds (arm64, armhf):
#   cmake --build BUILD && (cd BUILD && cpack -G DEB)      -> BUILD/headingd_<ver>-1_<arch>.deb
# Layout: the install() rules of the top-level CMakeLists.txt, prefix /usr. Maintainer scripts
# and conffiles are in this directory; tools/packaging/test-deb.sh installs the package into a
# throwaway bookworm root, runs it and purges it.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME headingd)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
# The Maintainer field (and the changelog's signature): whoever builds the package for their
# robots sets their own, e.g. -DHEADINGD_DEB_MAINTAINER="Ada Lovelace <ada@robots.example.net>".
# The default is a placeholder at example.org (RFC 2606: reserved, never anyone's mail).
set(HEADINGD_DEB_MAINTAINER "headingd packager <headingd-packager@example.org>" CACHE STRING
  "Maintainer of the Debian package: Name <address>")
if(NOT HEADINGD_DEB_MAINTAINER MATCHES "^[^<>]+ <[^<>@ ]+@[^<>@ ]+\\.[^<>@ ]+>$")
  message(FATAL_ERROR "HEADINGD_DEB_MAINTAINER='${HEADINGD_DEB_MAINTAINER}' is not 'Name <user@domain.tld>'")
endif()
set(CPACK_PACKAGE_CONTACT "${HEADINGD_DEB_MAINTAINER}")
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${HEADINGD_DEB_MAINTAINER}")
# Debian policy 3.4.1: the synopsis is short (lintian: at most 80 characters), no article, no
# full stop; the extended description's lines are wrapped below 80 (CPack indents each by one).
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "tilt-compensated compass heading daemon for the LSM303")
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION "headingd polls an ST LSM303DLHC or LSM303AGR accelerometer and
magnetometer over /dev/i2c-N (a Raspberry Pi's header, for instance),
applies its hard- and soft-iron calibration and tilt compensation, gates
disturbed readings, and publishes the magnetic, true and grid heading on
LCM and on a Unix socket. It ships the World Magnetic Model 2025, the LCM
message types with Python bindings, and example subscribers.")
# Installed binaries are stripped (the build tree keeps its debug information).
set(CPACK_STRIP_FILES ON)
# The package installs where the build was configured to (the paths compiled into the binary,
# e.g. the magnetic model's HEADINGD_DATADIR, must match); the unit expects /usr.
set(CPACK_PACKAGING_INSTALL_PREFIX ${CMAKE_INSTALL_PREFIX})
if(NOT CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  message(WARNING "CMAKE_INSTALL_PREFIX is ${CMAKE_INSTALL_PREFIX}: the Debian package and "
    "systemd/headingd.service expect /usr (configure with -DCMAKE_INSTALL_PREFIX=/usr)")
endif()
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_RELEASE 1)
set(CPACK_DEBIAN_PACKAGE_SECTION electronics)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
# Dependencies come from the binary's shared libraries (dpkg-shlibdeps).
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# adduser/passwd: the postinst falls back to useradd where systemd-sysusers is absent.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "passwd")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "systemd, i2c-tools")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "gpiod, python3")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
# postinst.in: the sysusers path and unit name are filled in here.
set(HEADINGD_UNIT headingd.service)
configure_file(${CMAKE_CURRENT_LIST_DIR}/postinst.in ${CMAKE_BINARY_DIR}/packaging/postinst @ONLY)
# The Debian changelog (policy 12.7: /usr/share/doc/PACKAGE/changelog.Debian.gz, gzip -9n).
set(HEADINGD_DEB_VERSION ${PROJECT_VERSION}-${CPACK_DEBIAN_PACKAGE_RELEASE})
configure_file(${CMAKE_CURRENT_LIST_DIR}/changelog.in ${CMAKE_BINARY_DIR}/packaging/changelog.Debian @ONLY)
add_custom_command(
  OUTPUT ${CMAKE_BINARY_DIR}/packaging/changelog.Debian.gz
  COMMAND sh -c "gzip -9n -c '${CMAKE_BINARY_DIR}/packaging/changelog.Debian' > '${CMAKE_BINARY_DIR}/packaging/changelog.Debian.gz'"
  DEPENDS ${CMAKE_BINARY_DIR}/packaging/changelog.Debian
  VERBATIM)
add_custom_target(headingd_deb_changelog ALL DEPENDS ${CMAKE_BINARY_DIR}/packaging/changelog.Debian.gz)
install(FILES ${CMAKE_BINARY_DIR}/packaging/changelog.Debian.gz DESTINATION ${CMAKE_INSTALL_DOCDIR})
configure_file(${CMAKE_CURRENT_LIST_DIR}/conffiles.in ${CMAKE_BINARY_DIR}/packaging/conffiles @ONLY)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
  ${CMAKE_BINARY_DIR}/packaging/postinst
  ${CMAKE_CURRENT_LIST_DIR}/prerm
  ${CMAKE_CURRENT_LIST_DIR}/postrm
  ${CMAKE_BINARY_DIR}/packaging/conffiles)

if(CMAKE_CROSSCOMPILING)
  # CPack would ask dpkg for the build machine's architecture: name the target's.
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64)$")
    set(HEADINGD_DEB_ARCH arm64)
  elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^arm")
    set(HEADINGD_DEB_ARCH armhf)
  else()
    message(FATAL_ERROR "cpack.cmake: no Debian architecture known for ${CMAKE_SYSTEM_PROCESSOR}")
  endif()
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${HEADINGD_DEB_ARCH})
  # dpkg-shlibdeps looks in the target's multiarch directories only when told the host arch
  # (set in the cpack process by cpack-project.cmake.in) ...
  configure_file(${CMAKE_CURRENT_LIST_DIR}/cpack-project.cmake.in
    ${CMAKE_BINARY_DIR}/packaging/cpack-project.cmake @ONLY)
  set(CPACK_PROJECT_CONFIG_FILE ${CMAKE_BINARY_DIR}/packaging/cpack-project.cmake)
  # ... and liblcm1 is unpacked in a private prefix (tools/scripts/install-deps.sh --cross: it is not
  # Multi-Arch: same): dpkg-shlibdeps finds the library there but no package owns it, so the
  # dependency is taken from liblcm1's own shlibs file ("liblcm 1 liblcm1").
  if(HEADINGD_CROSS_EXTRA AND EXISTS ${HEADINGD_CROSS_EXTRA}/liblcm1.shlibs)
    set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS ${HEADINGD_CROSS_EXTRA}/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE})
    file(STRINGS ${HEADINGD_CROSS_EXTRA}/liblcm1.shlibs headingd_lcm_shlibs REGEX "^liblcm 1 ")
    string(REGEX REPLACE "^liblcm 1 " "" headingd_lcm_dep "${headingd_lcm_shlibs}")
    set(CPACK_DEBIAN_PACKAGE_DEPENDS "${CPACK_DEBIAN_PACKAGE_DEPENDS}, ${headingd_lcm_dep}")
  endif()
endif()
include(CPack)
