# seegrasp_add_module(<name> SOURCES ... [PUBLIC ...] [PRIVATE ...])
#
# Creates the library seegrasp_<name> with the alias seegrasp::<name>, exported as
# seegrasp::<name> from the installed package. Headers live in include/seegrasp/<name>/.
# PUBLIC lists what the module's public headers need; everything else goes in PRIVATE, so that a
# program linking seegrasp::control never sees Bullet, urdfdom or HDF5.
function(seegrasp_add_module name)
  cmake_parse_arguments(arg "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(seegrasp_${name} ${arg_SOURCES})
  add_library(seegrasp::${name} ALIAS seegrasp_${name})
  set_target_properties(seegrasp_${name} PROPERTIES
    EXPORT_NAME ${name}
    OUTPUT_NAME seegrasp_${name}
    VERSION ${PROJECT_VERSION}
    SOVERSION ${PROJECT_VERSION_MAJOR})
  target_include_directories(seegrasp_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(seegrasp_${name} PUBLIC ${arg_PUBLIC} PRIVATE ${arg_PRIVATE})
  # Shared libraries export their own namespace only (cmake/seegrasp_exports.map).
  get_target_property(type seegrasp_${name} TYPE)
  if(type STREQUAL "SHARED_LIBRARY")
    set(map ${PROJECT_SOURCE_DIR}/cmake/seegrasp_exports.map)
    target_link_options(seegrasp_${name} PRIVATE "LINKER:--version-script=${map}")
    set_property(TARGET seegrasp_${name} APPEND PROPERTY LINK_DEPENDS ${map})
  endif()
  install(TARGETS seegrasp_${name} EXPORT seegrasp-targets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()

# seegrasp_add_test(<name> SOURCES ... LIBS ... [LABELS ...] [ENVIRONMENT VAR=value ...])
# One GoogleTest executable per unit; tests are discovered into ctest individually. The label
# "threads" marks a test whose code runs several threads of ours (no OpenMP teams): the target
# threaded_tests builds those, and tools/test.sh --tsan runs them under ThreadSanitizer. The label
# "slow" marks the end-to-end tests that take longest (CLI runs killed at random moments, MPI
# ranks, a converted AlexNet trained): the Release suite runs them, tools/test.sh --sanitize
# leaves them out to keep CI within its budget (docs/development.md).
function(seegrasp_add_test name)
  cmake_parse_arguments(arg "" "TIMEOUT" "SOURCES;LIBS;LABELS;ENVIRONMENT" ${ARGN})
  add_executable(${name} ${arg_SOURCES})
  target_link_libraries(${name} PRIVATE ${arg_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    SEEGRASP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SEEGRASP_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  # A test's own file is driver code: it compiles at -O1 in Release and -O0 in the ASan + UBSan
  # build (a later -O wins), which takes minutes off CI; the libraries it calls keep their flags.
  if(CMAKE_BUILD_TYPE STREQUAL "Release")
    target_compile_options(${name} PRIVATE -O1)
  elseif(SEEGRASP_SANITIZE)
    target_compile_options(${name} PRIVATE -O0)
  endif()
  if("threads" IN_LIST arg_LABELS)
    set_property(GLOBAL APPEND PROPERTY SEEGRASP_THREADED_TESTS ${name})
  endif()
  if(NOT arg_TIMEOUT)
    set(arg_TIMEOUT 300)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${arg_TIMEOUT})
  # Labels and environment go on in a file ctest reads after the discovered tests, not through
  # gtest_discover_tests(PROPERTIES): that flattens a list value, so "LABELS mpi slow" would
  # label a test "mpi" alone and an ENVIRONMENT after it would be lost.
  if(arg_LABELS OR arg_ENVIRONMENT)
    set(properties_file ${CMAKE_CURRENT_BINARY_DIR}/${name}_properties.cmake)
    file(WRITE ${properties_file}
      "if(${name}_TESTS)\n"
      "  set_tests_properties(\${${name}_TESTS} PROPERTIES\n"
      "    LABELS [==[${arg_LABELS}]==] ENVIRONMENT [==[${arg_ENVIRONMENT}]==])\n"
      "endif()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${properties_file})
  endif()
endfunction()
