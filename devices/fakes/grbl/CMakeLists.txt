# devices/fakes/grbl/: a GRBL 1.1h emulator on a pseudo-terminal (issue 10), the other end of the
# GRBL drive plugin (devices/grbl/) without hardware:
#   ctr_fake_grbl        the emulator (plain C++ and POSIX openpty; static; the tests link it)
#   ctrsense-fake-grbl   the same as a program: --link PATH makes grbl://PATH work
find_package(Threads REQUIRED)
add_library(ctr_fake_grbl STATIC fake_grbl.cpp ctr/devices/fake_grbl.h)
add_library(ctr::fake_grbl ALIAS ctr_fake_grbl)
target_include_directories(ctr_fake_grbl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
find_library(CTR_UTIL_LIBRARY util)  # openpty
target_link_libraries(ctr_fake_grbl PUBLIC Threads::Threads PRIVATE ${CTR_UTIL_LIBRARY})
target_compile_features(ctr_fake_grbl PUBLIC cxx_std_20)
set_target_properties(ctr_fake_grbl PROPERTIES POSITION_INDEPENDENT_CODE ON)
ctrsense_target_defaults(ctr_fake_grbl)

add_executable(ctrsense-fake-grbl fake_grbl_main.cpp)
target_link_libraries(ctrsense-fake-grbl PRIVATE ctr::fake_grbl)
set_target_properties(ctrsense-fake-grbl PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
ctrsense_target_defaults(ctrsense-fake-grbl)
