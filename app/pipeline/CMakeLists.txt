# ctr_pipeline: the estimator thread between the devices and the GUI (estimator_worker.h).
find_package(Qt6 6.4 REQUIRED COMPONENTS Core)

add_library(ctr_pipeline STATIC estimator_worker.cpp estimator_worker.h rig_runner.cpp rig_runner.h
            record_tap.cpp record_tap.h session_recorder.cpp session_recorder.h
            # Issue 11, part 2: the sweep (averaging windows in the worker, the engine).
            wrench_window.cpp wrench_window.h sweep_runner.cpp sweep_runner.h)
add_library(ctr::pipeline ALIAS ctr_pipeline)
target_include_directories(ctr_pipeline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ctr_pipeline PUBLIC ctr::core ctr::devices Qt6::Core)
set_target_properties(ctr_pipeline PROPERTIES AUTOMOC ON)
ctrsense_target_defaults(ctr_pipeline)
