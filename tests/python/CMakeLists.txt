# The Python package's tests (pytest, Debian's python3-pytest), one ctest test per file so that
# ctest runs them in parallel. They import the package from the build tree (build/python) and
# run build/seegrasp where they compare with the CLI.
set(python_tests test_errors test_model test_onnx_export test_onnx_paper test_dataset
                 test_pipeline test_controller test_stubs test_examples)
set(cli_path "")
if(TARGET seegrasp)
  set(cli_path $<TARGET_FILE:seegrasp>)
endif()
foreach(test ${python_tests})
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${test}.py)
    continue()
  endif()
  add_test(NAME python_${test}
    COMMAND ${SEEGRASP_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
            ${CMAKE_CURRENT_SOURCE_DIR}/${test}.py)
  set_tests_properties(python_${test} PROPERTIES
    LABELS python
    TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${SEEGRASP_PYTHON_PACKAGE_DIR};SEEGRASP_CLI=${cli_path};SEEGRASP_BINARY_DIR=${PROJECT_BINARY_DIR};SEEGRASP_PYTHON_SITE=${SEEGRASP_PYTHON_SITE};OMP_NUM_THREADS=2")
endforeach()
if(TEST python_test_onnx_paper)
  set_tests_properties(python_test_onnx_paper PROPERTIES LABELS "python;slow")
endif()
# After `cmake --install` into the package tests' prefix (tests/package): the package imports
# from the prefix's site folder, with the build tree nowhere on its path.
# (--noconftest: conftest.py imports the package from the build tree.)
add_test(NAME python_test_install
  COMMAND ${SEEGRASP_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider --noconftest
          ${CMAKE_CURRENT_SOURCE_DIR}/test_install.py)
set_tests_properties(python_test_install PROPERTIES
  LABELS python
  FIXTURES_REQUIRED package_prefix
  ENVIRONMENT "SEEGRASP_INSTALL_PREFIX=${PROJECT_BINARY_DIR}/package-test/prefix;SEEGRASP_PYTHON_SITE=${SEEGRASP_PYTHON_SITE};SEEGRASP_BINARY_DIR=${PROJECT_BINARY_DIR}")
