# The Python package `seegrasp` (docs/python.md): pybind11 extension modules and the pure-Python
# files beside them, laid out in build/python/seegrasp so that PYTHONPATH=build/python imports it
# from the build tree, and installed into the interpreter's site directory by cmake --install.
#
#   seegrasp._seegrasp   model, controller, detectors, ONNX export (control, nn, vision,
#                        vision_dnn, onnx_export)
#   seegrasp._dataset    the dataset reader (dataset: HDF5)
#   seegrasp._pipeline   the CLI's commands in this process (generate, train, eval: everything)
# Three modules so that `import seegrasp` for a controller loads neither Bullet nor HDF5.
#
# Built for Debian's interpreter by default (/usr/bin/python3, which has numpy, python3-onnx and
# OpenCV): the `python3` first on PATH may be another one.
if(EXISTS /usr/bin/python3)
  set(seegrasp_default_python /usr/bin/python3)
endif()
set(SEEGRASP_PYTHON "${seegrasp_default_python}" CACHE FILEPATH
    "The Python interpreter the package is built for (empty: CMake's choice)")
if(SEEGRASP_PYTHON)
  set(Python3_EXECUTABLE "${SEEGRASP_PYTHON}")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND OR NOT TARGET seegrasp::control)
  # A status line, not a warning: the package is optional (tools/setup.sh builds the CLI only).
  # A test build without it has a failing test instead (tests/CMakeLists.txt).
  message(STATUS "seegrasp: the Python package needs python3-dev, pybind11-dev and the control "
                 "module: skipped (tools/install_deps.sh build installs them)")
  return()
endif()

# The interpreter's site directory below the install prefix: /usr/local/lib/python3.11/
# dist-packages gives lib/python3.11/dist-packages, so the default prefix (/usr/local) installs
# where Debian's python3 looks.
execute_process(
  COMMAND "${Python3_EXECUTABLE}" -c "import sysconfig; print(sysconfig.get_path('platlib'))"
  OUTPUT_VARIABLE seegrasp_platlib OUTPUT_STRIP_TRAILING_WHITESPACE)
string(FIND "${seegrasp_platlib}" "/lib/" seegrasp_lib_at)
if(seegrasp_lib_at GREATER_EQUAL 0)
  math(EXPR seegrasp_lib_at "${seegrasp_lib_at} + 1")
  string(SUBSTRING "${seegrasp_platlib}" ${seegrasp_lib_at} -1 seegrasp_site)
else()
  set(seegrasp_site "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages")
endif()
set(SEEGRASP_PYTHON_INSTALL_DIR "${seegrasp_site}" CACHE STRING
    "Where cmake --install puts the package seegrasp, relative to the install prefix")
set(package_dir ${PROJECT_BINARY_DIR}/python/seegrasp)
set(install_dir ${SEEGRASP_PYTHON_INSTALL_DIR}/seegrasp)
# The installed extensions find the installed libraries through their RPATH.
file(RELATIVE_PATH seegrasp_to_libdir /prefix/${install_dir} /prefix/${CMAKE_INSTALL_LIBDIR})

# What every extension module shares: the error translation and numpy images.
add_library(seegrasp_python_support STATIC errors.cpp numpy_image.cpp)
target_link_libraries(seegrasp_python_support PUBLIC pybind11::module seegrasp::nn opencv_core)
target_include_directories(seegrasp_python_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(seegrasp_python_support PROPERTIES CXX_VISIBILITY_PRESET hidden
                      VISIBILITY_INLINES_HIDDEN ON)

# seegrasp_python_module(<name> SOURCES ... LIBS ...): one extension module in the package.
# NO_EXTRAS: without pybind11's link-time optimisation, which costs minutes of CI for nothing
# measurable (the work is in the libraries).
function(seegrasp_python_module name)
  cmake_parse_arguments(arg "" "" "SOURCES;LIBS" ${ARGN})
  pybind11_add_module(${name} MODULE NO_EXTRAS ${arg_SOURCES})
  target_link_libraries(${name} PRIVATE seegrasp_python_support ${arg_LIBS})
  target_compile_definitions(${name} PRIVATE SEEGRASP_VERSION="${PROJECT_VERSION}")
  set_target_properties(${name} PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY ${package_dir}
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON
    INSTALL_RPATH "$ORIGIN/${seegrasp_to_libdir}")
  install(TARGETS ${name} LIBRARY DESTINATION ${install_dir})
  add_dependencies(seegrasp_python ${name})
endfunction()

add_custom_target(seegrasp_python ALL)

seegrasp_python_module(_seegrasp SOURCES module_seegrasp.cpp bind_nn.cpp
                       LIBS seegrasp::nn seegrasp::control seegrasp::vision)
target_sources(_seegrasp PRIVATE bind_control.cpp bind_control_configs.cpp)
target_compile_definitions(_seegrasp PRIVATE SEEGRASP_HAVE_CONTROL_BINDINGS=1)
# Detectors for camera frames: the HSV segmenter and ONNX models (vision_dnn, OpenCV's dnn).
if(TARGET seegrasp::vision_dnn)
  target_sources(_seegrasp PRIVATE bind_vision.cpp)
  target_link_libraries(_seegrasp PRIVATE seegrasp::vision_dnn)
  target_compile_definitions(_seegrasp PRIVATE SEEGRASP_HAVE_VISION_BINDINGS=1)
endif()
if(TARGET seegrasp::onnx_export)
  target_link_libraries(_seegrasp PRIVATE seegrasp::onnx_export)
  target_compile_definitions(_seegrasp PRIVATE SEEGRASP_HAVE_ONNX_EXPORT=1)
endif()
if(TARGET seegrasp::dataset)
  seegrasp_python_module(_dataset SOURCES module_dataset.cpp bind_dataset.cpp
                         LIBS seegrasp::dataset)
endif()
# The pipeline needs the CLI's commands (SEEGRASP_BUILD_CLI).
if(TARGET seegrasp_cli_commands)
  seegrasp_python_module(_pipeline SOURCES module_pipeline.cpp bind_pipeline.cpp
                         LIBS seegrasp_cli_commands)
  target_include_directories(_pipeline PRIVATE ${PROJECT_SOURCE_DIR}/src/cli)
endif()

# The pure-Python files, copied into the package folder (again when they change).
set(python_files __init__.py _errors.py _pipeline_api.py dataset.py __init__.pyi dataset.pyi
                 py.typed)
foreach(file ${python_files})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/seegrasp/${file})
    configure_file(seegrasp/${file} ${package_dir}/${file} COPYONLY)
    install(FILES ${package_dir}/${file} DESTINATION ${install_dir})
  endif()
endforeach()

# _pipeline_api.pyi: the stubs of generate/train/evaluate, written from the CLI's own options
# (names, types, help) by the built package, so they cannot drift from the commands.
if(TARGET _pipeline)
  add_custom_command(
    OUTPUT ${package_dir}/_pipeline_api.pyi
    COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PROJECT_BINARY_DIR}/python
            "${Python3_EXECUTABLE}" ${CMAKE_CURRENT_SOURCE_DIR}/make_stubs.py
            ${package_dir}/_pipeline_api.pyi
    DEPENDS _seegrasp _pipeline ${CMAKE_CURRENT_SOURCE_DIR}/make_stubs.py
            ${package_dir}/_pipeline_api.py
    COMMENT "Writing the stubs of seegrasp.generate/train/evaluate")
  add_custom_target(seegrasp_python_stubs ALL DEPENDS ${package_dir}/_pipeline_api.pyi)
  add_dependencies(seegrasp_python seegrasp_python_stubs)
  install(FILES ${package_dir}/_pipeline_api.pyi DESTINATION ${install_dir})
endif()

# For tests/python: the interpreter and the package folder.
set(SEEGRASP_PYTHON_EXECUTABLE "${Python3_EXECUTABLE}" PARENT_SCOPE)
set(SEEGRASP_PYTHON_PACKAGE_DIR ${PROJECT_BINARY_DIR}/python PARENT_SCOPE)
set(SEEGRASP_PYTHON_SITE ${SEEGRASP_PYTHON_INSTALL_DIR} PARENT_SCOPE)
