# Per-target settings shared by every folder: warnings, strictness and sanitizers.
# Only target_* commands, so that each target states what it needs.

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
endfunction()
