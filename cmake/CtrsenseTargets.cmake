# Per-target settings shared by every folder: warnings, strictness and sanitizers.
# Only target_* commands, so that each target states what it needs.

# The linker of GCC builds: gold (binutils: on every machine with GCC) links the ~90 test
# programs about 3.5 times faster than the default ld.bfd (tst_main_window: 2.4 s -> 0.7 s),
# minutes of the CI run's two builds. RUNPATH as ld.bfd writes it on Debian (new dtags), so that
# the binaries find their libraries the same way. CTRSENSE_LINKER=default keeps the compiler's.
set(CTRSENSE_LINKER "gold" CACHE STRING "Linker of GCC builds: gold or default")
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CTRSENSE_LINKER STREQUAL "gold")
  find_program(CTRSENSE_LD_GOLD ld.gold)
  if(CTRSENSE_LD_GOLD)
    add_link_options(-fuse-ld=gold -Wl,--enable-new-dtags)
  endif()
endif()

function(ctrsense_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion)
  if(CTRSENSE_STRICT)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(CTRSENSE_SANITIZER)
    target_compile_options(${target} PRIVATE -fsanitize=${CTRSENSE_SANITIZER} -fno-omit-frame-pointer
                                             -fno-sanitize-recover=all)
    target_link_options(${target} PRIVATE -fsanitize=${CTRSENSE_SANITIZER})
  endif()
endfunction()

# ctrsense_protocol_library(<unit>): a device's pure protocol library (issue 10), built the
# same way for every device: static ctr_<unit>_protocol (alias ctr::<unit>_protocol) from
# protocol/<unit>_protocol.cpp and protocol/ctr/devices/<unit>_protocol.h beside the calling
# CMakeLists.txt, C++20, position independent (the Qt plugin beside it is a shared module).
function(ctrsense_protocol_library unit)
  set(target ctr_${unit}_protocol)
  add_library(${target} STATIC
    ${CMAKE_CURRENT_SOURCE_DIR}/protocol/${unit}_protocol.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/protocol/ctr/devices/${unit}_protocol.h)
  add_library(ctr::${unit}_protocol ALIAS ${target})
  target_include_directories(${target} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/protocol)
  target_compile_features(${target} PUBLIC cxx_std_20)
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  ctrsense_target_defaults(${target})
endfunction()

# ctrsense_device_plugin(<unit> CLASS <PluginClass> SOURCES a.cpp a.h ... [LIBS lib ...]
#                        [PRIVATE_LIBS lib ...] [NO_PROTOCOL]): a hardware device beside its
# protocol library (issue 10), built the same way for every device: static, position-independent
# ctr_device_<unit> (alias ctr::device_<unit>) from SOURCES, linking ctr::devices,
# ctr::<unit>_protocol, ctr::core, Qt6::Core and LIBS (PRIVATE_LIBS privately), which the tests
# link directly; and its Qt plugin ctrsense_device_<unit> (the factory only: <unit>_plugin.cpp and
# <unit>.json beside the calling CMakeLists.txt) in ${PROJECT_BINARY_DIR}/plugins. NO_PROTOCOL:
# a device without a wire protocol (file replay, whose pure library is given in LIBS).
function(ctrsense_device_plugin unit)
  cmake_parse_arguments(P "NO_PROTOCOL" "CLASS" "SOURCES;LIBS;PRIVATE_LIBS" ${ARGN})
  set(lib ctr_device_${unit})
  add_library(${lib} STATIC ${P_SOURCES})
  add_library(ctr::device_${unit} ALIAS ${lib})
  target_include_directories(${lib} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  set(protocol ctr::${unit}_protocol)
  if(P_NO_PROTOCOL)
    set(protocol "")
  endif()
  target_link_libraries(${lib} PUBLIC ctr::devices ${protocol} ctr::core Qt6::Core
                                      ${P_LIBS} PRIVATE ${P_PRIVATE_LIBS})
  set_target_properties(${lib} PROPERTIES AUTOMOC ON POSITION_INDEPENDENT_CODE ON)
  ctrsense_target_defaults(${lib})
  # Qt 6.4's qt_add_plugin drops sources given after CLASS_NAME: declare, then target_sources().
  set(plugin ctrsense_device_${unit})
  qt_add_plugin(${plugin} SHARED CLASS_NAME ${P_CLASS})
  target_sources(${plugin} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/${unit}_plugin.cpp
                                   ${CMAKE_CURRENT_SOURCE_DIR}/${unit}.json)
  target_link_libraries(${plugin} PRIVATE ctr::device_${unit})
  set_target_properties(${plugin} PROPERTIES
    AUTOMOC ON LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/plugins)
  ctrsense_target_defaults(${plugin})
endfunction()

# ctrsense_add_test(NAME name SOURCES a.cpp ... LIBS lib ... LABELS core ...)
# One Qt Test executable per unit (tst_<unit>.cpp); ctest runs it with the offscreen platform.
function(ctrsense_add_test)
  cmake_parse_arguments(T "" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS;ENV" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  ctrsense_target_defaults(${T_NAME})
  target_link_libraries(${T_NAME} PRIVATE Qt6::Test ${T_LIBS})
  target_compile_definitions(${T_NAME} PRIVATE
    CTRSENSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CTRSENSE_BINARY_DIR="${PROJECT_BINARY_DIR}")
  add_test(NAME ${T_NAME} COMMAND ${T_NAME})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  set_tests_properties(${T_NAME} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
                       ENVIRONMENT "QT_QPA_PLATFORM=offscreen;${T_ENV}")
  # Every test made here, with its labels, for the sanitizer set (tests/CMakeLists.txt): CMake
  # 3.25 cannot read a test's labels from another folder.
  set_property(GLOBAL APPEND PROPERTY CTRSENSE_OFFSCREEN_TESTS ${T_NAME})
  set_property(GLOBAL PROPERTY CTRSENSE_TEST_LABELS_${T_NAME} "${T_LABELS}")
endfunction()

# ctrsense_add_render_test(NAME name SOURCES ... LIBS ... [LABELS ...])
# A test that renders pixels: runs under xvfb-run on the xcb platform (Qt's offscreen platform has
# no OpenGL here). Label render. Skipped (return code 77 = skip) when xvfb-run is missing.
function(ctrsense_add_render_test)
  cmake_parse_arguments(T "" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS;ENVIRONMENT" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  ctrsense_target_defaults(${T_NAME})
  target_link_libraries(${T_NAME} PRIVATE Qt6::Test ${T_LIBS})
  target_compile_definitions(${T_NAME} PRIVATE
    CTRSENSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CTRSENSE_BINARY_DIR="${PROJECT_BINARY_DIR}")
  ctrsense_add_render_run(NAME ${T_NAME} TARGET ${T_NAME} TIMEOUT "${T_TIMEOUT}"
                          LABELS ${T_LABELS} ENVIRONMENT ${T_ENVIRONMENT})
endfunction()

# One more ctest run of a render test's executable, under its own name and environment (e.g.
# the 3D view presented the other way).
function(ctrsense_add_render_run)
  cmake_parse_arguments(T "" "NAME;TARGET;TIMEOUT" "LABELS;ENVIRONMENT" ${ARGN})
  find_program(CTRSENSE_XVFB_RUN xvfb-run)
  if(CTRSENSE_XVFB_RUN)
    add_test(NAME ${T_NAME} COMMAND ${CTRSENSE_XVFB_RUN} -a -s "-screen 0 1600x1000x24"
             $<TARGET_FILE:${T_TARGET}>)
  else()
    add_test(NAME ${T_NAME} COMMAND ${CMAKE_COMMAND} -E echo "xvfb-run missing")
    set_tests_properties(${T_NAME} PROPERTIES DISABLED TRUE)
  endif()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  set(_env QT_QPA_PLATFORM=xcb ${T_ENVIRONMENT})
  set_tests_properties(${T_NAME} PROPERTIES LABELS "render;${T_LABELS}" TIMEOUT ${T_TIMEOUT}
                       ENVIRONMENT "${_env}")
endfunction()
