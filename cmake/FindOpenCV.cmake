# find_package(OpenCV <version> REQUIRED COMPONENTS core imgproc videoio) on Debian 12.
#
# Debian ships OpenCV's own CMake config (OpenCVConfig.cmake) and opencv4.pc only in
# libopencv-dev, which depends on every module's -dev package, highgui and viz included (highgui
# is built against Qt 5, which must never reach this Qt 6 process; viz against Debian's VTK). The
# per-module packages ctrsense needs (libopencv-{core,imgproc,videoio}-dev) hold the headers and
# the libraries but no config. So: OpenCV's own config where it is installed, else this module
# finds the headers and the asked-for libraries and makes the same imported targets the config
# makes (opencv_core, opencv_imgproc, ...), so `target_link_libraries(x PRIVATE opencv_core ...)`
# reads the same either way. Never use ${OpenCV_LIBS} (with OpenCV's config it lists every module).

find_package(OpenCV ${OpenCV_FIND_VERSION} CONFIG QUIET COMPONENTS ${OpenCV_FIND_COMPONENTS})
if(OpenCV_FOUND)
  return()
endif()

find_path(OpenCV_INCLUDE_DIR opencv2/core/version.hpp PATH_SUFFIXES opencv4)
# cvconfig.h sits in the multiarch include folder on Debian.
find_path(OpenCV_CONFIG_INCLUDE_DIR opencv2/cvconfig.h
          PATHS /usr/include/${CMAKE_LIBRARY_ARCHITECTURE} PATH_SUFFIXES opencv4)
if(OpenCV_INCLUDE_DIR)
  file(STRINGS "${OpenCV_INCLUDE_DIR}/opencv2/core/version.hpp" _cv_version_lines
       REGEX "#define CV_VERSION_(MAJOR|MINOR|REVISION) +[0-9]+")
  foreach(_part MAJOR MINOR REVISION)
    string(REGEX REPLACE ".*#define CV_VERSION_${_part} +([0-9]+).*" "\\1" OpenCV_VERSION_${_part}
           "${_cv_version_lines}")
  endforeach()
  set(OpenCV_VERSION "${OpenCV_VERSION_MAJOR}.${OpenCV_VERSION_MINOR}.${OpenCV_VERSION_REVISION}")
endif()

set(_cv_required_vars OpenCV_INCLUDE_DIR)
foreach(_c ${OpenCV_FIND_COMPONENTS})
  # The shared library (Debian's -dev packages also hold a static one that needs every codec).
  find_library(OpenCV_${_c}_LIBRARY NAMES libopencv_${_c}.so opencv_${_c})
  if(OpenCV_${_c}_LIBRARY)
    set(OpenCV_${_c}_FOUND TRUE)
    if(NOT TARGET opencv_${_c})
      add_library(opencv_${_c} UNKNOWN IMPORTED)
      set(_cv_includes "${OpenCV_INCLUDE_DIR}")
      if(OpenCV_CONFIG_INCLUDE_DIR)
        list(APPEND _cv_includes "${OpenCV_CONFIG_INCLUDE_DIR}")
      endif()
      set_target_properties(opencv_${_c} PROPERTIES IMPORTED_LOCATION "${OpenCV_${_c}_LIBRARY}"
                            INTERFACE_INCLUDE_DIRECTORIES "${_cv_includes}")
    endif()
  endif()
  list(APPEND _cv_required_vars OpenCV_${_c}_LIBRARY)
endforeach()

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(OpenCV REQUIRED_VARS ${_cv_required_vars} VERSION_VAR OpenCV_VERSION
                                  HANDLE_COMPONENTS)
mark_as_advanced(OpenCV_INCLUDE_DIR OpenCV_CONFIG_INCLUDE_DIR)
