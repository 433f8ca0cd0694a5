# What `cmake --install` puts where, and the Debian package `cpack -G DEB` makes of it (issue 12,
# "Ship it: install and package"). Included by the top-level CMakeLists.txt after every folder,
# so that the targets exist; the layout itself is cmake/CtrsenseInstallDirs.cmake.
# tests/install/tst_install.cpp installs the built tree, runs the installed programs from a copy
# of the prefix and checks that nothing is missing (every plugin the build makes is installed).

# Programs. The fakes of the lab hardware (ctrsense-fake-netft, ctrsense-fake-grbl) ship too: the
# example rig loopback.json needs them, and they let a lab try the Net F/T and GRBL plugins, its
# network and serial set-up included, before the hardware is there (docs/hardware.md). They are
# small and need nothing the package does not already depend on.
set(_ctr_programs ctrsense ctrsense-cli ctrsense-fake-netft ctrsense-fake-grbl)
install(TARGETS ${_ctr_programs} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# ctrsense and ctrsense-cli link libctr_devices.so (the fakes link nothing of ours that is shared).
set_target_properties(ctrsense ctrsense-cli PROPERTIES
  INSTALL_RPATH "${CTRSENSE_INSTALL_RPATH_PROGRAM}")

# libctr_devices.so is shared (one Device meta-object for the programs and the plugins,
# devices/CMakeLists.txt); every other library of the project is static and inside the programs.
# It is private to ctrsense, so it lives in lib/ctrsense, not on the linker's path.
install(TARGETS ctr_devices LIBRARY DESTINATION ${CTRSENSE_INSTALL_LIBDIR})

# The device plugins: every real one (devices/CMakeLists.txt, ctrsense_plugins), never the broken
# test plugins.
set(_ctr_plugins ctrsense_device_simulator ctrsense_device_fakedrive ctrsense_device_faketracker
                 ctrsense_device_jr3 ctrsense_device_netft ctrsense_device_grbl
                 ctrsense_device_replay)
install(TARGETS ${_ctr_plugins} LIBRARY DESTINATION ${CTRSENSE_INSTALL_PLUGINDIR})
set_target_properties(${_ctr_plugins} PROPERTIES INSTALL_RPATH "${CTRSENSE_INSTALL_RPATH_PLUGIN}")

# Example robots, rigs and plans. The programs need none of them to start (the default robot is
# compiled in, resources/ctrsense.qrc); they are what --robot, --rig and --plan are pointed at.
foreach(dir robots rigs plans)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/resources/${dir} DESTINATION ${CTRSENSE_INSTALL_DATADIR}
          FILES_MATCHING PATTERN "*.json")
endforeach()

# The desktop entry and its icon (freedesktop.org: the icon's name is the file's, ctrsense).
install(FILES ${PROJECT_SOURCE_DIR}/resources/ctrsense.desktop
        DESTINATION ${CMAKE_INSTALL_DATADIR}/applications)
install(FILES ${PROJECT_SOURCE_DIR}/resources/icons/ctrsense.svg
        DESTINATION ${CMAKE_INSTALL_DATADIR}/icons/hicolor/scalable/apps)

# The documentation the help texts refer to.
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs
        FILES_MATCHING PATTERN "*.md")

# The Debian package: `cpack -G DEB` in the build folder (README, "Install").
set(CTRSENSE_PACKAGE_MAINTAINER "ctrsense developers <dev@ctrsense.invalid>" CACHE STRING
    "The Debian package's Maintainer field")
set(CPACK_GENERATOR DEB)  # plain `cpack` makes the Debian package too
set(CPACK_PACKAGE_NAME ctrsense)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_VENDOR ctrsense)
set(CPACK_PACKAGE_CONTACT "${CTRSENSE_PACKAGE_MAINTAINER}")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "shape estimation for concentric tube continuum robots from a base F/T sensor")
set(CPACK_PACKAGE_INSTALL_DIRECTORY ctrsense)
set(CPACK_PACKAGE_CHECKSUM SHA256)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # ctrsense_<version>_<arch>.deb
set(CPACK_DEBIAN_PACKAGE_NAME ctrsense)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${CTRSENSE_PACKAGE_MAINTAINER}")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
# The Description field's long text (CPack puts the summary line above it).
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION
    "ctrsense estimates the shape of a concentric tube continuum robot in real time
from one force/torque sensor at the tubes' base (the discrete Kirchhoff rod
estimator, and the Cosserat rod model of Rucker, Jones and Webster). ctrsense is
the operator application (3D view, wrench plots, tube controls, sessions, reports);
ctrsense-cli the headless tool. Device plugins: a simulated robot, the JR3 PCI and
ATI Net F/T sensors, a GRBL stepper drive, session replay.")
# Depends: the runtime packages of every program, library and plugin in the package, found by
# dpkg-shlibdeps (package dpkg-dev, with file; scripts/deps.sh) from the libraries they link;
# it finds libctr_devices.so, the package's own, through the $ORIGIN RUNPATHs.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# Text in the charts that the programs paint without a display (the CLI's PNG and PDF output).
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "fonts-dejavu-core")
# Said at packaging time, where it matters: a package of a -march=native build runs only on CPUs
# with the build machine's instruction set (core/CMakeLists.txt, CTR_CORE_NATIVE).
# cpack sees only CPACK_* variables (CPackConfig.cmake).
set(CPACK_CTRSENSE_NATIVE ${CTR_CORE_NATIVE})
set(CPACK_PROJECT_CONFIG_FILE ${CMAKE_CURRENT_LIST_DIR}/PackagingAtCPackTime.cmake)
include(CPack)
