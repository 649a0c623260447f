# Installs the build tree into a scratch prefix and builds tests/package/app against it.
set(prefix ${PROJECT_BINARY_DIR}/package-test/prefix)
set(app_build ${PROJECT_BINARY_DIR}/package-test/app)
# The consumer links the controller and what it needs, never the dataset module (which brings
# HDF5: the test at the end); the docs/api.md programs link their own modules.
set(consumer_modules core)
foreach(m nn control)
  if(TARGET seegrasp::${m})
    list(APPEND consumer_modules ${m})
  endif()
endforeach()
set(consumer_api OFF)
if(TARGET seegrasp::control AND TARGET seegrasp::dataset)
  set(consumer_api ON)
endif()
string(REPLACE ";" "\\;" consumer_modules_arg "${consumer_modules}")
# A sanitized library needs the sanitizer runtime first in the program that loads it.
set(consumer_flags)
if(SEEGRASP_SANITIZE)
  set(consumer_flags "-DCMAKE_CXX_FLAGS=-fsanitize=address,undefined"
                     "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=address,undefined")
endif()
add_test(NAME package_install
  COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${prefix})
add_test(NAME package_find_package_consumer_builds
  COMMAND ${CMAKE_COMMAND} -E env --unset=CMAKE_PREFIX_PATH
          ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/app -B ${app_build}
          -DCMAKE_PREFIX_PATH=${prefix} -DSEEGRASP_CONSUMER_MODULES=${consumer_modules_arg}
          -DSEEGRASP_CONSUMER_API=${consumer_api}
          ${consumer_flags})
add_test(NAME package_consumer_compiles
  COMMAND ${CMAKE_COMMAND} --build ${app_build})
add_test(NAME package_consumer_runs COMMAND ${app_build}/consumer)
set_tests_properties(package_install PROPERTIES FIXTURES_SETUP package_prefix)
set_tests_properties(package_find_package_consumer_builds PROPERTIES
  FIXTURES_REQUIRED package_prefix FIXTURES_SETUP package_configured)
set_tests_properties(package_consumer_compiles PROPERTIES
  FIXTURES_REQUIRED package_configured FIXTURES_SETUP package_built)
# The consumer is C++17 (tests/package/app/CMakeLists.txt) and must stay so: nothing the
# installed package exports may raise it to C++20.
set(consumer_output "standard 201703L?\nrng [0-9]+")
if(TARGET seegrasp::control)
  string(APPEND consumer_output ".*load refused: no-such-model.safetensors")
endif()
set_tests_properties(package_consumer_runs PROPERTIES FIXTURES_REQUIRED package_built
  PASS_REGULAR_EXPRESSION "${consumer_output}")
if(TARGET seegrasp::nn)
  add_test(NAME package_nn_consumer_runs COMMAND ${app_build}/consumer_nn)
  set_tests_properties(package_nn_consumer_runs PROPERTIES FIXTURES_REQUIRED package_built
    PASS_REGULAR_EXPRESSION "dtype F32")
endif()

# The programs written against docs/api.md: the C++20 one leaves a model for the C++17 one.
if(TARGET seegrasp::control AND TARGET seegrasp::dataset)
  set(api_dir ${PROJECT_BINARY_DIR}/package-test/api)
  add_test(NAME package_api_cpp20_runs COMMAND ${app_build}/api_cpp20 ${api_dir})
  set_tests_properties(package_api_cpp20_runs PROPERTIES FIXTURES_REQUIRED package_built
    FIXTURES_SETUP package_api_model
    PASS_REGULAR_EXPRESSION "api20 dataset 3 samples.*api20 refused: .*missing.safetensors")
  add_test(NAME package_api_cpp17_runs COMMAND ${app_build}/api_cpp17 ${api_dir}/model.safetensors)
  set_tests_properties(package_api_cpp17_runs PROPERTIES FIXTURES_REQUIRED package_api_model
    PASS_REGULAR_EXPRESSION "api17 ok: [1-9]")
endif()

# Linking the controller must not drag Bullet, urdfdom or HDF5 into the program, not even
# indirectly at run time (Debian's OpenCV imgcodecs loads GDAL, which loads HDF5), nor OpenCV's
# dnn module (the ONNX detector lives in seegrasp::vision_dnn for that reason).
if(TARGET seegrasp::control)
  add_test(NAME package_controller_pulls_in_no_bullet_urdfdom_or_hdf5
    COMMAND sh -c "ldd '${app_build}/consumer' | grep -iE 'bullet|urdf|hdf5|opencv_dnn' && exit 1 || exit 0")
  set_tests_properties(package_controller_pulls_in_no_bullet_urdfdom_or_hdf5 PROPERTIES
    FIXTURES_REQUIRED package_built)
endif()
