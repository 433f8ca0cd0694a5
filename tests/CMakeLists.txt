set(CMAKE_AUTOMOC ON)
find_package(Qt6 6.4 REQUIRED COMPONENTS Core Test)

# Core: numerical tests of ctr_core (label core; the ASan/UBSan build runs exactly these).
include_directories(${CMAKE_CURRENT_SOURCE_DIR}/support)
foreach(unit robot csv configuration segments estimator butterworth cosserat)
  ctrsense_add_test(NAME tst_${unit} SOURCES core/tst_${unit}.cpp LIBS ctr::core LABELS core)
endforeach()
# The allocation test replaces the global operator new to count heap allocations.
ctrsense_add_test(NAME tst_estimator_alloc SOURCES core/tst_estimator_alloc.cpp LIBS ctr::core
                  LABELS core)

# The headless tool, run as a process (label app).
ctrsense_add_test(NAME tst_cli SOURCES app/tst_cli.cpp LIBS ctr::core LABELS app)
target_compile_definitions(tst_cli PRIVATE CTRSENSE_CLI="$<TARGET_FILE:ctrsense-cli>")
add_dependencies(tst_cli ctrsense-cli)

# Everything labelled core, for the sanitizer build (scripts/test.sh builds only this).
add_custom_target(core_tests)
get_property(_ctr_tests DIRECTORY PROPERTY TESTS)
foreach(t ${_ctr_tests})
  get_test_property(${t} LABELS _labels)
  if("core" IN_LIST _labels)
    add_dependencies(core_tests ${t})
  endif()
endforeach()
