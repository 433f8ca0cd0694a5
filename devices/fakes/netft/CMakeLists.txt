# devices/fakes/netft/: a fake ATI Net F/T sensor on 127.0.0.1 (issue 10), for the Net F/T
# plugin's tests and for trying netft:// without hardware:
#   ctr_fake_netft       the fake (RDT over UDP, READCALINFO over TCP, injected faults; plain C++
#                        and POSIX sockets, its own thread; static, the tests link it)
#   ctrsense-fake-netft  the same as a program a user runs beside ctrsense, in ${PROJECT_BINARY_DIR}/bin
find_package(Threads REQUIRED)
add_library(ctr_fake_netft STATIC fake_netft.cpp ctr/devices/fake_netft.h)
add_library(ctr::fake_netft ALIAS ctr_fake_netft)
target_include_directories(ctr_fake_netft PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ctr_fake_netft PUBLIC ctr::netft_protocol Threads::Threads)
set_target_properties(ctr_fake_netft PROPERTIES POSITION_INDEPENDENT_CODE ON)
ctrsense_target_defaults(ctr_fake_netft)

add_executable(ctrsense-fake-netft fake_netft_main.cpp)
target_link_libraries(ctrsense-fake-netft PRIVATE ctr::fake_netft Qt6::Core)
set_target_properties(ctrsense-fake-netft PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
ctrsense_target_defaults(ctrsense-fake-netft)
