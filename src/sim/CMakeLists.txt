# seegrasp::sim: the Panda URDF, the Bullet world, kinematics and the eye-in-hand camera.
# Bullet (double precision) and urdfdom stay PRIVATE: no public header names their types.
if(NOT TARGET PkgConfig::BULLET)
  message(FATAL_ERROR "seegrasp::sim needs Bullet's double-precision build (pkg-config module "
                      "bullet-float64, Debian package libbullet-dev)")
endif()
if(NOT TARGET urdfdom::urdfdom_model)
  message(FATAL_ERROR "seegrasp::sim needs urdfdom (Debian package liburdfdom-dev)")
endif()
seegrasp_add_module(sim
  SOURCES robot_description.cpp kinematics.cpp inverse_kinematics.cpp velocity_controller.cpp
          camera.cpp conic_raster.cpp polygon_raster.cpp sphere_renderer.cpp object_shape.cpp grasp_axis.cpp
          object_renderer.cpp bullet_shapes.cpp franka_hand.cpp physical_scene.cpp physics_config.cpp
          color_camera.cpp ray_bodies.cpp hand_view.cpp procedural_texture.cpp appearance.cpp scene.cpp panda.cpp world.cpp
          world_impl.cpp
  PUBLIC seegrasp::core seegrasp::vision Eigen3::Eigen
  PRIVATE PkgConfig::BULLET urdfdom::urdfdom_model)
# Where panda::urdf_path() looks for data/franka_panda.urdf: the install tree, then the source.
target_compile_definitions(seegrasp_sim PRIVATE
  SEEGRASP_INSTALL_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/seegrasp"
  SEEGRASP_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
# GCC 12 reports false "may be used uninitialized" warnings inside Eigen's AVX-512 kernels
# (GEBP, reductions) instantiated by the 6x6 solvers and dynamic-size reductions in these files.
set_source_files_properties(inverse_kinematics.cpp velocity_controller.cpp world.cpp world_impl.cpp
  physical_scene.cpp
  PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
