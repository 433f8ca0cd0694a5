# ctrsense-cli: the headless tool (plain C++ over ctr_core).
add_executable(ctrsense-cli cli/main.cpp cli/cli.cpp)
target_include_directories(ctrsense-cli PRIVATE cli)
target_link_libraries(ctrsense-cli PRIVATE ctr::core)
ctrsense_target_defaults(ctrsense-cli)
