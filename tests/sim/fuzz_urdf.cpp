// libFuzzer target for the URDF loader: RobotDescription::parse, then Kinematics,
// forward kinematics, Jacobians and a short IK solve on what it accepted. Build with clang and
// -DSEEGRASP_FUZZ=ON (tests/sim/CMakeLists.txt) and run it with tools/fuzz.sh urdf SECONDS.
//
// Each input is used twice:
//   1. as the URDF text itself (the corpus holds the Panda and small variants; fuzz_urdf.dict
//      gives the mutator URDF's tags and attributes, since urdfdom and TinyXML are not
//      coverage-instrumented);
//   2. as a recipe for a generated URDF (a tree, chain or tangle of links and joints with numbers
//      picked from a table of awkward values), so that the checks after urdfdom (ours) see many
//      structurally valid robots however the bytes mutate.
//
// Expected outcomes: success, seegrasp::Error (FormatError, FileError) or seegrasp::ConfigError
// (a chain Kinematics does not support). Anything else is a crash: another exception escapes to
// libFuzzer, a sanitizer report, or a broken invariant of an accepted description (trap below).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include "seegrasp/core/error.hpp"
#include "seegrasp/sim/inverse_kinematics.hpp"
#include "seegrasp/sim/kinematics.hpp"
#include "seegrasp/sim/robot_description.hpp"

namespace {

using namespace seegrasp::sim;

#define FUZZ_CHECK(condition)         \
  do {                                \
    if (!(condition)) __builtin_trap(); \
  } while (0)

// Reads the fuzzer's bytes as small decisions; past the end it reads zeros.
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  std::uint8_t byte() { return pos_ < size_ ? data_[pos_++] : 0; }
  // An integer in [0, n), n >= 1.
  unsigned below(unsigned n) { return byte() % n; }
  bool chance(unsigned in_256) { return byte() < in_256; }
  bool done() const { return pos_ >= size_; }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

// Number texts that stress parsing and the checks: ordinary values, zero and signs, huge and tiny
// magnitudes, overflow to infinity, NaN, and text urdfdom must refuse.
constexpr const char* kNumbers[] = {
    "0",     "1",      "-1",     "0.5",   "2.8973", "-2.8973", "0.333", "1e-9",  "1e-300",
    "1e300", "-1e300", "1e400",  "nan",   "inf",    "-inf",    "-0",    "3",     "100",
    "0.1",   "-0.5",   "1e-320", "0x10",  "abc",    "",        " 1 ",   "1,5",   "+2",
    "7e22",  "-7e22",  "1e308",  "4e-3",  "6.28318530717958647692"};

const char* number(Bytes& b) { return kNumbers[b.below(std::size(kNumbers))]; }

// "a b c" with the usual three entries, or a wrong count now and then.
std::string triple(Bytes& b) {
  const unsigned count = b.chance(16) ? b.below(5) : 3;
  std::string out;
  for (unsigned i = 0; i < count; ++i) {
    if (i) out += ' ';
    out += number(b);
  }
  return out;
}

std::string link_name(Bytes& b, unsigned links) {
  if (b.chance(8)) return "ghost";  // no such link
  return "l" + std::to_string(b.below(links == 0 ? 1 : links));
}

// A URDF text generated from the bytes. Mostly a tree (each link's parent is an earlier link),
// sometimes anything: unknown links, two parents, cycles, unsupported joint types.
std::string generated_urdf(Bytes& b) {
  static constexpr const char* kJointTypes[] = {"revolute", "continuous", "prismatic", "fixed",
                                                "revolute", "revolute",   "floating",  "planar",
                                                "hinge"};
  static constexpr const char* kGeometry[] = {"<box size=\"%\"/>", "<sphere radius=\"%\"/>",
                                              "<cylinder radius=\"%\" length=\"%\"/>",
                                              "<mesh filename=\"m.stl\"/>", "<capsule/>"};
  const unsigned links = 1 + b.below(24);
  const bool tangled = b.chance(24);
  std::string xml = "<?xml version=\"1.0\"?>\n<robot name=\"fuzz\">\n";
  for (unsigned i = 0; i < links; ++i) {
    xml += "<link name=\"l" + std::to_string(i) + "\">";
    if (b.chance(128)) {
      xml += "<inertial><origin xyz=\"" + triple(b) + "\" rpy=\"" + triple(b) + "\"/>";
      xml += std::string("<mass value=\"") + number(b) + "\"/>";
      xml += "<inertia";
      for (const char* key : {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"}) {
        xml += std::string(" ") + key + "=\"" + (b.chance(160) ? (key[1] == key[2] ? "1" : "0")
                                                               : number(b)) + "\"";
      }
      xml += "/></inertial>";
    }
    for (unsigned c = b.below(3); c > 0; --c) {
      xml += "<collision><origin xyz=\"" + triple(b) + "\"/><geometry>";
      std::string g = kGeometry[b.below(std::size(kGeometry))];
      for (std::size_t at; (at = g.find('%')) != std::string::npos;) {
        g.replace(at, 1, g.compare(0, 4, "<box") == 0 ? triple(b) : std::string(number(b)));
      }
      xml += g + "</geometry></collision>";
    }
    xml += "</link>\n";
  }
  for (unsigned i = 1; i < links + (tangled ? b.below(3) : 0); ++i) {
    const char* type = kJointTypes[b.below(std::size(kJointTypes))];
    xml += "<joint name=\"j" + std::to_string(i) + "\" type=\"" + type + "\">";
    const std::string parent = tangled ? link_name(b, links) : "l" + std::to_string(b.below(i));
    const std::string child = tangled ? link_name(b, links) : "l" + std::to_string(i);
    xml += "<parent link=\"" + parent + "\"/><child link=\"" + child + "\"/>";
    if (b.chance(200)) xml += "<origin xyz=\"" + triple(b) + "\" rpy=\"" + triple(b) + "\"/>";
    if (b.chance(200)) xml += "<axis xyz=\"" + (b.chance(192) ? "0 0 1" : triple(b)) + "\"/>";
    if (b.chance(224)) {
      xml += "<limit";
      if (b.chance(224)) xml += std::string(" lower=\"") + (b.chance(128) ? "-1" : number(b)) + "\"";
      if (b.chance(224)) xml += std::string(" upper=\"") + (b.chance(128) ? "1" : number(b)) + "\"";
      if (b.chance(224)) xml += std::string(" effort=\"") + number(b) + "\"";
      if (b.chance(224)) xml += std::string(" velocity=\"") + (b.chance(128) ? "2" : number(b)) + "\"";
      xml += "/>";
    }
    if (b.chance(32)) {
      xml += std::string("<dynamics damping=\"") + number(b) + "\" friction=\"" + number(b) + "\"/>";
    }
    if (b.chance(24)) {
      xml += "<mimic joint=\"j" + std::to_string(b.below(links + 1)) + "\"";
      if (b.chance(128)) xml += std::string(" multiplier=\"") + number(b) + "\"";
      if (b.chance(128)) xml += std::string(" offset=\"") + number(b) + "\"";
      xml += "/>";
    }
    xml += "</joint>\n";
  }
  xml += "</robot>\n";
  return xml;
}

bool finite_isometry(const Eigen::Isometry3d& t) { return t.matrix().allFinite(); }

// What RobotDescription promises about anything it accepts (robot_description.hpp).
void check_description(const RobotDescription& d) {
  const auto& links = d.links();
  const auto& joints = d.joints();
  FUZZ_CHECK(!links.empty());
  FUZZ_CHECK(joints.size() + 1 == links.size());
  FUZZ_CHECK(links[0].parent_joint == -1);
  for (std::size_t i = 0; i < links.size(); ++i) {
    const Link& link = links[i];
    FUZZ_CHECK(d.find_link(link.name) == static_cast<int>(i));  // names are unique
    if (i > 0) FUZZ_CHECK(link.parent_joint == static_cast<int>(i) - 1);
    for (int j : link.child_joints) {
      FUZZ_CHECK(j >= 0 && j < static_cast<int>(joints.size()));
      FUZZ_CHECK(joints[j].parent_link == static_cast<int>(i));
    }
    if (link.inertial) {
      FUZZ_CHECK(std::isfinite(link.inertial->mass) && link.inertial->mass > 0);
      FUZZ_CHECK(link.inertial->com.allFinite() && link.inertial->inertia.allFinite());
    }
    for (const CollisionShape& shape : link.collisions) {
      FUZZ_CHECK(finite_isometry(shape.origin));
      FUZZ_CHECK(shape.size.allFinite() && shape.size.minCoeff() >= 0);
    }
  }
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const Joint& joint = joints[j];
    FUZZ_CHECK(joint.child_link == static_cast<int>(j) + 1);
    FUZZ_CHECK(joint.parent_link >= 0 && joint.parent_link < joint.child_link);
    FUZZ_CHECK(d.find_joint(joint.name) == static_cast<int>(j));
    FUZZ_CHECK(finite_isometry(joint.origin));
    if (!joint.movable()) {
      FUZZ_CHECK(!joint.mimic);
      continue;
    }
    FUZZ_CHECK(joint.axis.allFinite() && std::abs(joint.axis.norm() - 1.0) < 1e-9);
    FUZZ_CHECK(std::isfinite(joint.max_velocity) && joint.max_velocity > 0);
    FUZZ_CHECK(std::isfinite(joint.max_effort) && joint.max_effort >= 0);
    if (joint.type == JointType::Continuous) {
      FUZZ_CHECK(std::isinf(joint.lower) && joint.lower < 0 && std::isinf(joint.upper));
    } else {
      FUZZ_CHECK(std::isfinite(joint.lower) && std::isfinite(joint.upper));
      FUZZ_CHECK(joint.lower <= joint.upper);
    }
    if (joint.mimic) {
      const int leader = joint.mimic->joint;
      FUZZ_CHECK(leader >= 0 && leader < static_cast<int>(joints.size()) &&
                 leader != static_cast<int>(j) && joints[leader].movable());
      FUZZ_CHECK(std::isfinite(joint.mimic->multiplier) && std::isfinite(joint.mimic->offset));
    }
  }
  FUZZ_CHECK(std::isfinite(d.total_mass()));
}

// Kinematics from each of the first links as the tip: construction (ConfigError for a chain it
// does not support), forward kinematics at a few configurations, Jacobians, limits, off-chain
// positions and a short IK solve.
void exercise_kinematics(const RobotDescription& d, Bytes& b) {
  const std::size_t tips = std::min<std::size_t>(d.links().size(), 8);
  for (std::size_t tip = 0; tip < tips; ++tip) {
    try {
      const Kinematics k(d, d.links()[tip].name);
      FUZZ_CHECK(k.dof() >= 0 && k.dof() <= kMaxDof);
      FUZZ_CHECK(k.tip_link() == static_cast<int>(tip));
      KinematicState state = k.make_state();
      JointVector q = JointVector::Zero(k.dof());
      for (int i = 0; i < k.dof(); ++i) {
        static constexpr double kValues[] = {0.0, 1.0, -1.0, 0.5, 3.2, -100.0, 1e6, 1e-12};
        q[i] = kValues[b.below(std::size(kValues))];
        FUZZ_CHECK(k.lower()[i] <= k.upper()[i] && k.max_velocity()[i] > 0);
      }
      k.forward(q, state);
      FUZZ_CHECK(k.base_T_link(state, 0).matrix() == Eigen::Matrix4d::Identity());
      FUZZ_CHECK(k.positions(state) == q);
      const JointVector clamped = k.clamp_to_limits(q);
      FUZZ_CHECK(k.within_limits(clamped));
      const Jacobian jac = k.jacobian(state, static_cast<int>(tip), Eigen::Vector3d(0.1, 0, 0));
      FUZZ_CHECK(jac.rows() == 6 && jac.cols() == k.dof());
      // Off-chain joints: settable when movable, free and finite; ConfigError otherwise.
      for (std::size_t j = 0; j < d.joints().size() && j < 16; ++j) {
        try {
          k.set_off_chain_position(state, static_cast<int>(j), b.chance(16) ? NAN : 0.01);
        } catch (const seegrasp::ConfigError&) {
        }
      }
      k.forward(clamped, state);
      if (k.dof() > 0 && b.chance(64)) {
        IkConfig config;
        config.max_iterations = 8;
        config.restarts = 1;
        config.orientation = b.chance(128);
        const Eigen::Isometry3d target = k.base_T_link(state, static_cast<int>(tip));
        const IkResult r = solve_ik(k, static_cast<int>(tip), target, clamped, config, &state);
        FUZZ_CHECK(r.q.size() == k.dof());
        if (r.success) FUZZ_CHECK(k.within_limits(r.q, 1e-9));
      }
    } catch (const seegrasp::ConfigError&) {
      // Unsupported chain (too many DOFs, a mimic on the chain) or a non-finite pose for IK.
    }
  }
}

void exercise(std::string_view xml, std::string_view source, Bytes& choices) {
  try {
    const RobotDescription d = RobotDescription::parse(xml, source);
    check_description(d);
    exercise_kinematics(d, choices);
  } catch (const seegrasp::Error& e) {
    FUZZ_CHECK(std::string_view(e.what()).substr(0, source.size()) == source);
  } catch (const seegrasp::ConfigError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // 1. The bytes as URDF text; the same bytes choose the joint positions.
  Bytes choices(data, size);
  exercise(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.urdf", choices);
  // 2. The bytes as a recipe.
  Bytes recipe(data, size);
  const std::string xml = generated_urdf(recipe);
  exercise(xml, "generated.urdf", recipe);
  return 0;
}
