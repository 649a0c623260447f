#pragma once
// Shared helpers of the sim tests: an independent Panda model from the modified DH table
// (Franka docs, Craig convention), written without any of the library's kinematics code.
#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "seegrasp/core/rng.hpp"
#include "seegrasp/sim/kinematics.hpp"

namespace seegrasp::sim::test {

// T(i-1 -> i) = RotX(alpha) TransX(a) RotZ(theta) TransZ(d).
inline Eigen::Matrix4d mdh(double a, double d, double alpha, double theta) {
  const double ca = std::cos(alpha), sa = std::sin(alpha), ct = std::cos(theta),
               st = std::sin(theta);
  Eigen::Matrix4d t;
  t << ct, -st, 0, a,                  //
      st * ca, ct * ca, -sa, -d * sa,  //
      st * sa, ct * sa, ca, d * ca,    //
      0, 0, 0, 1;
  return t;
}

// Flange (link8) pose for the Panda's 7 joint angles.
inline Eigen::Matrix4d panda_flange_mdh(const Eigen::VectorXd& q) {
  constexpr double h = std::numbers::pi / 2;
  const double a[7] = {0, 0, 0, 0.0825, -0.0825, 0, 0.088};
  const double d[7] = {0.333, 0, 0.316, 0, 0.384, 0, 0};
  const double alpha[7] = {0, -h, h, h, -h, h, h};
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  for (int i = 0; i < 7; ++i) t = t * mdh(a[i], d[i], alpha[i], q[i]);
  return t * mdh(0, 0.107, 0, 0);
}

// TCP: the hand turned -pi/4 about the flange z, then 0.1034 m along z.
inline Eigen::Matrix4d panda_tcp_mdh(const Eigen::VectorXd& q) {
  Eigen::Matrix4d hand = Eigen::Matrix4d::Identity();
  hand.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(-std::numbers::pi / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Matrix4d tcp = Eigen::Matrix4d::Identity();
  tcp(2, 3) = 0.1034;
  return panda_flange_mdh(q) * hand * tcp;
}

// Uniform in the joint limits shrunk by `margin` on each side.
inline Eigen::VectorXd random_q(const Kinematics& kin, Rng& rng, double margin = 0.0) {
  Eigen::VectorXd q(kin.dof());
  for (int i = 0; i < kin.dof(); ++i)
    q[i] = rng.uniform(kin.lower()[i] + margin, kin.upper()[i] - margin);
  return q;
}

}  // namespace seegrasp::sim::test
