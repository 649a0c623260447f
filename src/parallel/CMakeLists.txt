# seegrasp::parallel (docs/scaling.md): MPI behind a small interface for the CLI's
# data-parallel train and sharded generate. Built only with SEEGRASP_WITH_MPI; MPI stays private
# (the public headers name no MPI type).
seegrasp_add_module(parallel
  SOURCES communicator.cpp gradient_reducer.cpp
  PUBLIC seegrasp::nn seegrasp::core
  PRIVATE MPI::MPI_C)
# mpi.h from C++ would drag in the deprecated MPI C++ bindings (and their library); we use the C API.
target_compile_definitions(seegrasp_parallel PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
