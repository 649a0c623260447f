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
