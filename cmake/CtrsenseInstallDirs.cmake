# The installed layout (issue 12, "Ship it"): GNUInstallDirs plus ctrsense's own folders, known
# before any folder is configured (devices/ compiles the plugin folder into the registry).
#
#   ${CMAKE_INSTALL_BINDIR}                    ctrsense, ctrsense-cli, ctrsense-fake-netft,
#                                              ctrsense-fake-grbl
#   ${CTRSENSE_INSTALL_LIBDIR}                 libctr_devices.so (private: only ctrsense's
#                                              programs and plugins link it)
#   ${CTRSENSE_INSTALL_PLUGINDIR}              the device plugins
#   ${CTRSENSE_INSTALL_DATADIR}                robots/, rigs/, plans/ (a rig names its robot as
#                                              ../robots/..., so the folders keep their places)
#   ${CMAKE_INSTALL_DATADIR}/applications      ctrsense.desktop
#   ${CMAKE_INSTALL_DATADIR}/icons/hicolor/scalable/apps  ctrsense.svg
#
# Every path inside the installed tree is relative ($ORIGIN RUNPATHs, the registry's plugin
# folder relative to the program), so a prefix can be moved or copied as a whole and still runs;
# the relative paths are computed here once, from the configured layout.
include(GNUInstallDirs)

set(CTRSENSE_INSTALL_LIBDIR ${CMAKE_INSTALL_LIBDIR}/ctrsense)
set(CTRSENSE_INSTALL_PLUGINDIR ${CTRSENSE_INSTALL_LIBDIR}/plugins)
set(CTRSENSE_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/ctrsense)

# ctrsense_install_relative(<var> <from> <to>): the path from install folder <from> to <to>
# (both as given above: relative to the prefix, or absolute), "." when they are the same.
function(ctrsense_install_relative var from to)
  foreach(p from to)
    if(IS_ABSOLUTE "${${p}}")
      set(_${p} "${${p}}")
    else()
      set(_${p} "${CMAKE_INSTALL_PREFIX}/${${p}}")
    endif()
  endforeach()
  file(RELATIVE_PATH _rel "${_from}" "${_to}")
  if(_rel STREQUAL "")
    set(_rel ".")
  endif()
  set(${var} "${_rel}" PARENT_SCOPE)
endfunction()

# The registry's installed plugin folder, relative to the program's folder
# (DeviceRegistry::defaultSearchPaths()), and the RUNPATHs that find libctr_devices.so.
ctrsense_install_relative(CTRSENSE_INSTALL_PLUGINDIR_FROM_BINDIR ${CMAKE_INSTALL_BINDIR}
                          ${CTRSENSE_INSTALL_PLUGINDIR})
ctrsense_install_relative(_ctr_lib_from_bin ${CMAKE_INSTALL_BINDIR} ${CTRSENSE_INSTALL_LIBDIR})
ctrsense_install_relative(_ctr_lib_from_plugins ${CTRSENSE_INSTALL_PLUGINDIR}
                          ${CTRSENSE_INSTALL_LIBDIR})
set(CTRSENSE_INSTALL_RPATH_PROGRAM "$ORIGIN/${_ctr_lib_from_bin}")
set(CTRSENSE_INSTALL_RPATH_PLUGIN "$ORIGIN/${_ctr_lib_from_plugins}")
