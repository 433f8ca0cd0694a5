# Read by cpack for each generator (CPACK_PROJECT_CONFIG_FILE, cmake/Packaging.cmake): the checks
# that only packaging time can make.
if(CPACK_GENERATOR STREQUAL "DEB")
  # Without dpkg-shlibdeps CPack would build a package that depends on nothing, saying so in one
  # line among many: refuse instead.
  find_program(CTRSENSE_DPKG_SHLIBDEPS dpkg-shlibdeps)
  if(NOT CTRSENSE_DPKG_SHLIBDEPS)
    message(FATAL_ERROR "ctrsense: dpkg-shlibdeps is missing (Debian package dpkg-dev): without "
                        "it the package's Depends would be empty")
  endif()
endif()
if(CPACK_CTRSENSE_NATIVE)
  message(WARNING "ctrsense: this build compiles the estimator with -march=native "
                  "(CTR_CORE_NATIVE=ON): the package runs only on CPUs with this machine's "
                  "instruction set. Configure with -DCTR_CORE_NATIVE=OFF for other machines.")
endif()
