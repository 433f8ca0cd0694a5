# devices/fakes/: devices with no hardware behind them, so that a rig of several devices can be
# tried anywhere and the application's device handling tested (issue 9):
#   ctr_device_fakes             the fake drive (a ctr::devices::DriveDevice) and the fake marker
#                                tracker, with the faults they can be told to show (static; the
#                                tests link it directly)
#   ctrsense_device_fakedrive    Qt plugin, kind "fakedrive" (fakedrive://), and
#   ctrsense_device_faketracker  Qt plugin, kind "faketracker" (faketracker://): the factories
#                                only, in ${PROJECT_BINARY_DIR}/plugins next to the simulator's
add_library(ctr_device_fakes STATIC
  fake_faults.cpp
  fake_drive_device.cpp
  fake_tracker_device.cpp
  ctr/devices/fake_device.h
  ctr/devices/fake_faults.h
  ctr/devices/fake_drive_device.h
  ctr/devices/fake_tracker_device.h
)
add_library(ctr::device_fakes ALIAS ctr_device_fakes)
target_include_directories(ctr_device_fakes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ctr_device_fakes PUBLIC ctr::devices ctr::core Qt6::Core)
set_target_properties(ctr_device_fakes PROPERTIES AUTOMOC ON POSITION_INDEPENDENT_CODE ON)
ctrsense_target_defaults(ctr_device_fakes)

# Qt 6.4's qt_add_plugin drops sources given after CLASS_NAME: declare, then target_sources().
foreach(kind fakedrive faketracker)
  if(kind STREQUAL "fakedrive")
    set(_class FakeDrivePlugin)
  else()
    set(_class FakeTrackerPlugin)
  endif()
  qt_add_plugin(ctrsense_device_${kind} SHARED CLASS_NAME ${_class})
  target_sources(ctrsense_device_${kind} PRIVATE ${kind}_plugin.cpp ${kind}.json)
  target_link_libraries(ctrsense_device_${kind} PRIVATE ctr::device_fakes)
  set_target_properties(ctrsense_device_${kind} PROPERTIES
    AUTOMOC ON LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/plugins)
  ctrsense_target_defaults(ctrsense_device_${kind})
endforeach()
# Everything a user needs to run resources/rigs/sim-fake-drive-tracker.json.
add_custom_target(ctrsense_device_fakes DEPENDS ctrsense_device_fakedrive
                                                ctrsense_device_faketracker)

# The fake ATI Net F/T sensor (issue 10): ctr_fake_netft and ctrsense-fake-netft.
add_subdirectory(netft)

# The GRBL 1.1h emulator on a pseudo-terminal and ctrsense-fake-grbl (devices/fakes/grbl/).
add_subdirectory(grbl)
