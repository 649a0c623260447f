# MPI: `mpirun -np 2 seegrasp train|generate` against one process. Only configured with
# SEEGRASP_WITH_MPI (tests/CMakeLists.txt adds this folder when seegrasp::parallel exists), and
# only with the CLI, which they run. Tiny datasets and networks: seconds each.
if(NOT TARGET seegrasp OR NOT MPIEXEC_EXECUTABLE)
  return()
endif()
# Under the sanitizers, OpenMPI's plugins leak at MPI_Finalize (blocks from modules LeakSanitizer
# cannot even name); leak checking is off for the ranks, the other ASan and UBSan checks stay on.
set(mpi_environment)
if(SEEGRASP_SANITIZE)
  set(mpi_environment ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
endif()
foreach(unit mpi_train mpi_generate)
  seegrasp_add_test(parallel_${unit}_test SOURCES ${unit}_test.cpp
    LIBS seegrasp::train seegrasp::dataset LABELS mpi slow ${mpi_environment})
  add_dependencies(parallel_${unit}_test seegrasp)
  target_include_directories(parallel_${unit}_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/train)
  target_compile_definitions(parallel_${unit}_test PRIVATE
    SEEGRASP_CLI="$<TARGET_FILE:seegrasp>" SEEGRASP_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endforeach()
