# devices/replay/: a recorded session (docs/session-format.md) played into the pipeline like a
# live rig (issue 11, "Replay review").
#   ctr_replay_playback  the pure playback library (C++20 and ctr::core, no Qt): a cursor over the
#                        wrench stream that holds one block, the side streams (config.csv,
#                        markers.csv) in time order, the loop range and the playback clock
#   ctr_device_replay    the device (ReplayDevice: the deadline-paced thread, the control
#                        mailbox) and its factory (static; the tests link it)
#   ctrsense_device_replay  its Qt plugin (the factory only), in ${PROJECT_BINARY_DIR}/plugins
add_library(ctr_replay_playback STATIC replay_playback.cpp ctr/devices/replay_playback.h)
add_library(ctr::replay_playback ALIAS ctr_replay_playback)
target_include_directories(ctr_replay_playback PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ctr_replay_playback PUBLIC ctr::core)
target_compile_features(ctr_replay_playback PUBLIC cxx_std_20)
set_target_properties(ctr_replay_playback PROPERTIES POSITION_INDEPENDENT_CODE ON)
ctrsense_target_defaults(ctr_replay_playback)

ctrsense_device_plugin(replay CLASS ReplayPlugin NO_PROTOCOL
                       SOURCES replay_device.cpp ctr/devices/replay_device.h
                       LIBS ctr::replay_playback)
