# Every dependency comes from a Debian 12 package (tools/setup.sh installs them). Nothing is
# downloaded at configure time.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Threads REQUIRED)

# Bullet: the double-precision build through pkg-config. CMake's FindBullet gives the float
# libraries, and mixing float headers with double libraries links silently but breaks.
find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET IMPORTED_TARGET bullet-float64)
find_package(urdfdom QUIET)
find_package(HDF5 COMPONENTS C)
find_package(ZLIB)  # the dataset writer and reader deflate image chunks themselves

if(SEEGRASP_BUILD_CLI OR SEEGRASP_BUILD_TESTS)
  find_package(CLI11 2.1 REQUIRED)
endif()

# MPI (docs/scaling.md): data-parallel `seegrasp train` and sharded `seegrasp generate`
# under mpirun. Optional: on when Debian's OpenMPI (libopenmpi-dev) is found; without it the CLI
# runs one process and refuses to be started as several ranks. Only seegrasp::parallel and the
# CLI link it: no other module's headers name an MPI type.
find_package(MPI COMPONENTS C QUIET)
option(SEEGRASP_WITH_MPI "Build seegrasp::parallel (MPI) for mpirun -np N seegrasp train/generate"
       ${MPI_C_FOUND})
if(SEEGRASP_WITH_MPI AND NOT MPI_C_FOUND)
  message(FATAL_ERROR "SEEGRASP_WITH_MPI=ON but no MPI C library was found: install "
                      "libopenmpi-dev (tools/install_deps.sh build) or pass -DSEEGRASP_WITH_MPI=OFF")
endif()

# ONNX export (seegrasp::onnx_export, `seegrasp export`): the ONNX project's protobuf classes from
# Debian's libonnx-dev, and libprotobuf-dev. Optional: without them the module is skipped.
find_package(Protobuf QUIET)
if(Protobuf_FOUND)
  find_package(ONNX QUIET CONFIG)
endif()
