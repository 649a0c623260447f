find_package(GTest REQUIRED)
include(GoogleTest)
add_subdirectory(support)
foreach(module core nn vision vision_dnn sim expert dataset train control servo eval report dagger parallel onnx_export cli package)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt AND
     (TARGET seegrasp::${module} OR module STREQUAL "cli" OR module STREQUAL "package"))
    add_subdirectory(${module})
  endif()
endforeach()
# The Python package's pytest suite (src/python). A test build that asked for the package and
# could not build it fails here rather than passing without the Python tests.
if(TARGET seegrasp_python)
  add_subdirectory(python)
elseif(SEEGRASP_BUILD_PYTHON)
  add_test(NAME python_package_built
    COMMAND sh -c "echo 'the Python package was not built (pybind11-dev, python3-dev missing?): tools/install_deps.sh ci installs them, -DSEEGRASP_BUILD_PYTHON=OFF leaves it out'; exit 1")
endif()

# Everything labelled "threads" (seegrasp_add_test), for tools/test.sh --tsan.
get_property(threaded GLOBAL PROPERTY SEEGRASP_THREADED_TESTS)
add_custom_target(threaded_tests)
if(threaded)
  add_dependencies(threaded_tests ${threaded})
endif()
