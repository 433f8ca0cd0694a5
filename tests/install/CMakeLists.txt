# The installed tree and the Debian package (issue 12, "Ship it"; label install): tst_install
# installs the built tree into a temporary prefix (cmake --install builds nothing) and runs the
# copy of it; tst_install_deb builds the package with cpack. Neither rebuilds the project: the
# test's target depends on everything that is installed, so building it builds them.
find_package(Qt6 6.4 REQUIRED COMPONENTS Widgets)
find_program(CTRSENSE_XVFB_RUN xvfb-run)
if(NOT CTRSENSE_XVFB_RUN)
  set(CTRSENSE_XVFB_RUN "")
endif()
ctrsense_add_test(NAME tst_install SOURCES tst_install.cpp LIBS ctr::ui_view3d Qt6::Widgets
                  LABELS install TIMEOUT 300)
target_compile_definitions(tst_install PRIVATE
  CTRSENSE_CMAKE="${CMAKE_COMMAND}" CTRSENSE_CPACK="${CMAKE_CPACK_COMMAND}"
  CTRSENSE_CLI="$<TARGET_FILE:ctrsense-cli>" CTRSENSE_GUI="$<TARGET_FILE:ctrsense>"
  CTRSENSE_XVFB_RUN="${CTRSENSE_XVFB_RUN}" CTRSENSE_VERSION="${PROJECT_VERSION}"
  CTRSENSE_INSTALL_BINDIR="${CMAKE_INSTALL_BINDIR}"
  CTRSENSE_INSTALL_LIBDIR="${CTRSENSE_INSTALL_LIBDIR}"
  CTRSENSE_INSTALL_PLUGINDIR="${CTRSENSE_INSTALL_PLUGINDIR}"
  CTRSENSE_INSTALL_DATADIR="${CTRSENSE_INSTALL_DATADIR}"
  CTRSENSE_INSTALL_DATAROOTDIR="${CMAKE_INSTALL_DATADIR}")
set_target_properties(tst_install PROPERTIES AUTOMOC ON)
add_dependencies(tst_install ctrsense ctrsense-cli ctrsense_plugins ctrsense-fake-netft
                 ctrsense-fake-grbl)
add_test(NAME tst_install_deb COMMAND tst_install deb)
set_tests_properties(tst_install_deb PROPERTIES LABELS install TIMEOUT 300
                     ENVIRONMENT "QT_QPA_PLATFORM=offscreen")
