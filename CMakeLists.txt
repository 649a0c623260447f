cmake_minimum_required(VERSION 3.25)
project(seegrasp VERSION 1.0.0 LANGUAGES C CXX
        DESCRIPTION "Learned image-based visual servoing for arm-gripper synergy grasping")

# Options are prefixed with the project name; tests, tools and benchmarks only when top-level.
option(SEEGRASP_NATIVE "Compile everything for this machine's CPU (-march=native); the default build runs on any x86-64 and picks its vector kernels at run time" OFF)
option(SEEGRASP_BUILD_TESTS "Build the unit tests" ${PROJECT_IS_TOP_LEVEL})
option(SEEGRASP_BUILD_BENCH "Build the Google Benchmark programs" ${PROJECT_IS_TOP_LEVEL})
option(SEEGRASP_BUILD_CLI "Build the seegrasp command-line tool" ${PROJECT_IS_TOP_LEVEL})
option(SEEGRASP_BUILD_EXAMPLES "Build the examples" ${PROJECT_IS_TOP_LEVEL})
option(SEEGRASP_BUILD_PYTHON "Build the Python package seegrasp when pybind11 and python3-dev are found (src/python, docs/python.md)" ${PROJECT_IS_TOP_LEVEL})
option(SEEGRASP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# ThreadSanitizer: tools/test.sh --tsan builds the tests labelled "threads" (target
# threaded_tests) with it and runs them. Not together with SEEGRASP_SANITIZE.
option(SEEGRASP_TSAN "Build with ThreadSanitizer" OFF)
# CI turns it on (.ci/run exports SEEGRASP_WERROR=ON for tools/test.sh's Release build): a
# warning in our code fails the build there, while a plain build only prints it. Everything
# compiled in this tree is ours (dependencies come as system packages, whose headers are -isystem).
option(SEEGRASP_WERROR "Treat compiler warnings as errors" OFF)
# The libFuzzer targets tests/*/fuzz_*.cpp (docs/security.md). Needs clang; the
# libraries are then static and coverage-instrumented. tools/fuzz.sh configures and runs them.
option(SEEGRASP_FUZZ "Build the libFuzzer targets fuzz_* (needs clang; see tools/fuzz.sh)" OFF)
option(BUILD_SHARED_LIBS "Build shared libraries (keeps private dependencies private)" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
# Installed binaries find the installed libraries without LD_LIBRARY_PATH.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

# All binaries of the build tree land side by side: build/seegrasp is the CLI.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

add_compile_options(-Wall -Wextra -Wpedantic)
if(SEEGRASP_WERROR)
  add_compile_options(-Werror)
  # With -march=native Eigen vectorises with AVX-512 and GCC 12 reports "may be used
  # uninitialized" inside its own intrinsics (avx512fintrin.h): still printed, not fatal. The
  # portable build, which CI checks, keeps the warning as an error.
  if(SEEGRASP_NATIVE)
    add_compile_options(-Wno-error=maybe-uninitialized)
  endif()
endif()
if(SEEGRASP_NATIVE)
  add_compile_options(-march=native)
endif()
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-O3)
endif()
if(SEEGRASP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SEEGRASP_TSAN)
  if(SEEGRASP_SANITIZE)
    message(FATAL_ERROR "SEEGRASP_TSAN and SEEGRASP_SANITIZE cannot be combined")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
# Fuzzing: every library carries libFuzzer's coverage instrumentation, so the fuzz targets are
# guided by the code they call, not only by their own file. Static libraries, because a shared one
# would need the fuzzer runtime's coverage callbacks exported to it by each program that loads it.
if(SEEGRASP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SEEGRASP_FUZZ needs clang: configure with CC=clang CXX=clang++")
  endif()
  set(BUILD_SHARED_LIBS OFF)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

include(cmake/Dependencies.cmake)
include(cmake/SeegraspModule.cmake)

# The module graph (each folder under src/ is one library, seegrasp::<name>):
#   core                          errors, atomic files, seeded RNG, progress
#   nn       -> core              the Siamese AlexNet, forward/backward, optimisers, safetensors
#   vision   -> core              iconic images, detections, colour segmentation (OpenCV)
#   vision_io -> vision           image files (OpenCV imgcodecs; kept out of the controller)
#   vision_dnn -> vision          a user's YOLO ONNX detector (OpenCV dnn, private; kept out of
#                                 the controller: control never links it)
#   sim      -> core, vision      Panda URDF, Bullet world, kinematics, eye-in-hand camera
#   expert   -> sim, vision, dataset  Eq. 2 / Eq. 3 demonstrations, seegrasp generate
#   dataset  -> core              robomimic-layout HDF5 reader/writer
#   train    -> nn, dataset       the trainer
#   control  -> nn, vision        the integrator-facing controller (no Bullet, no HDF5, no
#                                 OpenCV dnn)
#   servo    -> control, vision   the bench test on real images behind `seegrasp servo`
#                                 (its CLI adds vision_dnn for ONNX detectors)
#   eval     -> control, expert, sim, vision_dnn  closed-loop evaluation, baselines, metrics
#                                                 (no codecs)
#   report   -> eval, dataset, vision_io  plots, figures, episode video, contact sheet, the
#                                         demo's report (OpenCV imgcodecs + videoio)
#   dagger   -> eval, train, report  on-policy data (DAgger): rollouts, rounds, resume (built
#                                    with report, not listed in SEEGRASP_MODULES)
#   parallel -> nn, core (+ MPI, private)  mpirun for train and generate; only with
#                                          SEEGRASP_WITH_MPI (cmake/Dependencies.cmake)
#   onnx_export -> nn (+ libonnx's protobuf classes, private)  the network as an ONNX file;
#                                          skipped when libonnx-dev is not found
# The Python package (src/python, SEEGRASP_BUILD_PYTHON) sits above every module, as the CLI does.
set(SEEGRASP_ALL_MODULES core nn vision sim expert dataset train control servo eval onnx_export)
set(SEEGRASP_MODULES "all" CACHE STRING
    "Modules to build: all, or a subset (handy while working on one; dependencies must be included)")
if(SEEGRASP_MODULES STREQUAL "all")
  set(seegrasp_modules ${SEEGRASP_ALL_MODULES})
else()
  set(seegrasp_modules ${SEEGRASP_MODULES})
  set(left_out ${SEEGRASP_ALL_MODULES})
  list(REMOVE_ITEM left_out ${seegrasp_modules})
  if(left_out)
    message(WARNING "seegrasp: SEEGRASP_MODULES leaves out ${left_out}; configure with "
                    "-DSEEGRASP_MODULES=all to build every module")
  endif()
endif()
foreach(module ${seegrasp_modules})
  if(EXISTS ${PROJECT_SOURCE_DIR}/src/${module}/CMakeLists.txt)
    add_subdirectory(src/${module})
  endif()
  # vision_dnn follows vision (as vision_io does), so a build folder configured before it existed
  # picks it up too; it skips itself without OpenCV's dnn.
  if(module STREQUAL "vision")
    add_subdirectory(src/vision_dnn)
  endif()
endforeach()
# Not in SEEGRASP_MODULES: whether it exists follows SEEGRASP_WITH_MPI alone.
if(SEEGRASP_WITH_MPI AND TARGET seegrasp::nn)
  add_subdirectory(src/parallel)
endif()
# Not in SEEGRASP_MODULES either: the drawing side of eval and dataset, built with both.
if(TARGET seegrasp::eval AND TARGET seegrasp::dataset)
  add_subdirectory(src/report)
endif()
# On-policy data (DAgger), built whenever what it drives is: evaluation, training, the report.
if(TARGET seegrasp::report AND TARGET seegrasp::train)
  add_subdirectory(src/dagger)
endif()

# bench/ holds seegrasp_bench (what `seegrasp bench` measures) and the benchmark programs.
if(SEEGRASP_BUILD_CLI OR SEEGRASP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(SEEGRASP_BUILD_CLI)
  add_subdirectory(src/cli)
endif()
# The Python package, above every module as the CLI is (its pipeline runs the CLI's commands).
if(SEEGRASP_BUILD_PYTHON)
  add_subdirectory(src/python)
endif()

if(SEEGRASP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(SEEGRASP_BUILD_EXAMPLES AND EXISTS ${PROJECT_SOURCE_DIR}/examples/CMakeLists.txt)
  add_subdirectory(examples)
endif()

# Package config: find_package(seegrasp CONFIG REQUIRED) after cmake --install.
install(DIRECTORY include/seegrasp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/seegrasp
        FILES_MATCHING PATTERN "*.urdf" PATTERN "*.safetensors" PATTERN "*.json")
install(EXPORT seegrasp-targets NAMESPACE seegrasp::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/seegrasp)
configure_package_config_file(cmake/seegrasp-config.cmake.in
  ${PROJECT_BINARY_DIR}/seegrasp-config.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/seegrasp)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/seegrasp-config-version.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/seegrasp-config.cmake
              ${PROJECT_BINARY_DIR}/seegrasp-config-version.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/seegrasp)
