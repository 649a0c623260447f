#include "seegrasp/sim/robot_description.hpp"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <mutex>
#include <sstream>
#include <unordered_map>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::sim {

namespace {

// urdfdom reports why a file is malformed only through console_bridge's log. While we parse,
// this handler collects those lines so the exception can carry them. console_bridge's handler is
// process-global, hence the mutex (another thread's console_bridge output during a parse would be
// captured too).
class CapturingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level < console_bridge::CONSOLE_BRIDGE_LOG_WARN) return;
    if (!messages_.empty()) messages_ += "; ";
    messages_ += text;
  }
  const std::string& messages() const { return messages_; }

 private:
  std::string messages_;
};

std::mutex& console_mutex() {
  static std::mutex m;
  return m;
}

[[noreturn]] void fail(const std::string& source, const std::string& what) {
  throw FormatError(source + ": " + what);
}

bool finite(const urdf::Vector3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

Eigen::Isometry3d to_isometry(const urdf::Pose& pose) {
  const Eigen::Quaterniond q(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = q.normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return t;
}

bool finite_pose(const urdf::Pose& pose) {
  return finite(pose.position) && std::isfinite(pose.rotation.x) &&
         std::isfinite(pose.rotation.y) && std::isfinite(pose.rotation.z) &&
         std::isfinite(pose.rotation.w);
}

std::string quoted(const std::string& kind, const std::string& name) {
  return kind + " '" + name + "'";
}

bool xml_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

// Refuses text over the limits of robot_description.hpp before urdfdom parses it. The scan follows
// TinyXML's lexical rules where they matter for nesting (comments, CDATA, declarations and
// processing instructions are skipped, quoted attribute values are skipped inside tags); on text
// TinyXML would read differently it counts more elements, never fewer, and such text is malformed
// anyway. Cost: one pass, no allocation.
void check_urdf_limits(std::string_view xml, const std::string& source) {
  if (xml.size() > kMaxUrdfBytes) {
    fail(source, "URDF text is " + std::to_string(xml.size()) + " bytes, at most " +
                     std::to_string(kMaxUrdfBytes) + " are accepted");
  }
  constexpr auto npos = std::string_view::npos;
  const auto skip_past = [&](std::size_t from, std::string_view end) {
    const std::size_t at = xml.find(end, from);
    return at == npos ? npos : at + end.size();
  };
  int depth = 0;
  std::size_t links = 0, joints = 0;
  for (std::size_t i = xml.find('<'); i != npos; i = i < xml.size() ? xml.find('<', i) : npos) {
    const std::string_view rest = xml.substr(i);
    if (rest.starts_with("<!--")) {
      i = skip_past(i + 4, "-->");
    } else if (rest.starts_with("<![CDATA[")) {
      i = skip_past(i + 9, "]]>");
    } else if (rest.starts_with("</")) {
      if (depth > 0) --depth;
      i = skip_past(i + 2, ">");
    } else if (rest.starts_with("<?") || rest.starts_with("<!")) {
      i = skip_past(i + 2, ">");
    } else {
      if (++depth > kMaxUrdfDepth) {
        fail(source, "elements nest deeper than " + std::to_string(kMaxUrdfDepth) +
                         " levels (at byte " + std::to_string(i) + ")");
      }
      std::size_t end = i + 1;
      while (end < xml.size() && !xml_space(xml[end]) && xml[end] != '>' && xml[end] != '/') {
        ++end;
      }
      const std::string_view name = xml.substr(i + 1, end - i - 1);
      if (depth == 2 && name == "link" && ++links > kMaxUrdfLinks) {
        fail(source, "more than " + std::to_string(kMaxUrdfLinks) + " <link> elements");
      }
      if (depth == 2 && name == "joint" && ++joints > kMaxUrdfLinks) {
        fail(source, "more than " + std::to_string(kMaxUrdfLinks) + " <joint> elements");
      }
      char quote = 0;
      for (; end < xml.size(); ++end) {
        const char c = xml[end];
        if (quote != 0) {
          if (c == quote) quote = 0;
        } else if (c == '"' || c == '\'') {
          quote = c;
        } else if (c == '>') {
          break;
        }
      }
      if (end >= xml.size()) break;  // an unterminated tag: urdfdom refuses it
      if (xml[end - 1] == '/') --depth;  // <name ... />
      i = end + 1;
    }
  }
}

}  // namespace

// Converts urdfdom's model into ours, checking what urdfdom lets through.
class RobotDescriptionBuilder {
 public:
  static RobotDescription build(const urdf::ModelInterface& model, const std::string& source) {
    RobotDescription d;
    d.name_ = model.getName();
    d.source_ = source;
    const urdf::LinkConstSharedPtr root = model.getRoot();
    if (!root) fail(source, "the URDF has no root link");
    // Breadth-first from the root, so every link follows its parent and joints()[i] is the
    // parent joint of links()[i + 1]. Children are visited in urdfdom's order (file order).
    std::vector<urdf::LinkConstSharedPtr> queue{root};
    std::unordered_map<std::string, int> link_index;
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const urdf::LinkConstSharedPtr& ul = queue[head];
      Link link;
      link.name = ul->name;
      link.inertial = convert_inertial(*ul, source);
      link.collisions = convert_collisions(*ul, source);
      const int index = static_cast<int>(d.links_.size());
      link_index[link.name] = index;
      if (ul->parent_joint) {
        link.parent_joint = static_cast<int>(d.joints_.size());
        Joint joint = convert_joint(*ul->parent_joint, source);
        joint.child_link = index;
        joint.parent_link = link_index.at(ul->parent_joint->parent_link_name);
        d.links_[joint.parent_link].child_joints.push_back(link.parent_joint);
        d.joints_.push_back(std::move(joint));
      }
      d.links_.push_back(std::move(link));
      for (const urdf::LinkSharedPtr& child : ul->child_links) queue.push_back(child);
    }
    // Mimic references by name -> index, now that every joint is known.
    for (Joint& joint : d.joints_) {
      const urdf::JointConstSharedPtr uj = model.getJoint(joint.name);
      if (!uj || !uj->mimic) continue;
      const auto leader = d.find_joint(uj->mimic->joint_name);
      if (!leader) {
        fail(source,
             quoted("joint", joint.name) + " mimics unknown joint '" + uj->mimic->joint_name + "'");
      }
      if (*leader == d.joint_index(joint.name) || !d.joints_[*leader].movable()) {
        fail(source, quoted("joint", joint.name) + " mimics '" + uj->mimic->joint_name +
                         "', expected another movable joint");
      }
      if (!std::isfinite(uj->mimic->multiplier) || !std::isfinite(uj->mimic->offset)) {
        fail(source, quoted("joint", joint.name) + " has a non-finite mimic multiplier/offset");
      }
      joint.mimic = Joint::Mimic{*leader, uj->mimic->multiplier, uj->mimic->offset};
    }
    return d;
  }

 private:
  static std::optional<Inertial> convert_inertial(const urdf::Link& link,
                                                  const std::string& source) {
    if (!link.inertial) return std::nullopt;
    const urdf::Inertial& ui = *link.inertial;
    const std::string where = quoted("link", link.name) + " <inertial>";
    if (!finite_pose(ui.origin)) fail(source, where + " has a non-finite origin");
    if (!(std::isfinite(ui.mass) && ui.mass >= 0 && ui.mass <= kMaxLinkMass)) {
      std::ostringstream out;
      out << where << " mass = " << ui.mass << ", expected a value in [0, " << kMaxLinkMass
          << "] kg";
      fail(source, out.str());
    }
    Eigen::Matrix3d inertia;
    inertia << ui.ixx, ui.ixy, ui.ixz, ui.ixy, ui.iyy, ui.iyz, ui.ixz, ui.iyz, ui.izz;
    if (!inertia.allFinite()) fail(source, where + " has a non-finite inertia");
    if (inertia.cwiseAbs().maxCoeff() > kMaxLinkInertia) {
      std::ostringstream out;
      out << where << " inertia has an entry of magnitude " << inertia.cwiseAbs().maxCoeff()
          << ", expected at most " << kMaxLinkInertia << " kg m^2";
      fail(source, out.str());
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(inertia);
    if (eig.eigenvalues().minCoeff() < -1e-12 * std::max(1.0, eig.eigenvalues().maxCoeff())) {
      fail(source, where + " inertia is not positive semi-definite");
    }
    if (ui.mass == 0) return std::nullopt;  // a massless frame, like a link without <inertial>
    const Eigen::Isometry3d origin = to_isometry(ui.origin);
    Inertial result;
    result.mass = ui.mass;
    result.com = origin.translation();
    // URDF gives the tensor in the inertial frame; we keep it in link-frame axes.
    result.inertia = origin.linear() * inertia * origin.linear().transpose();
    return result;
  }

  static std::vector<CollisionShape> convert_collisions(const urdf::Link& link,
                                                        const std::string& source) {
    std::vector<CollisionShape> shapes;
    for (const urdf::CollisionSharedPtr& c : link.collision_array) {
      if (!c || !c->geometry) continue;
      const std::string where = quoted("link", link.name) + " <collision>";
      if (!finite_pose(c->origin)) fail(source, where + " has a non-finite origin");
      CollisionShape shape;
      shape.origin = to_isometry(c->origin);
      switch (c->geometry->type) {
        case urdf::Geometry::SPHERE: {
          const auto& s = static_cast<const urdf::Sphere&>(*c->geometry);
          shape.type = CollisionShape::Type::Sphere;
          shape.size = {s.radius, 0, 0};
          break;
        }
        case urdf::Geometry::BOX: {
          const auto& b = static_cast<const urdf::Box&>(*c->geometry);
          shape.type = CollisionShape::Type::Box;
          shape.size = {b.dim.x, b.dim.y, b.dim.z};
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto& y = static_cast<const urdf::Cylinder&>(*c->geometry);
          shape.type = CollisionShape::Type::Cylinder;
          shape.size = {y.radius, y.length, 0};
          break;
        }
        default:
          continue;  // meshes: not loaded (no contacts are simulated)
      }
      if (!shape.size.allFinite() || shape.size.minCoeff() < 0) {
        fail(source, where + " has a negative or non-finite size");
      }
      shapes.push_back(shape);
    }
    return shapes;
  }

  static Joint convert_joint(const urdf::Joint& uj, const std::string& source) {
    Joint j;
    j.name = uj.name;
    const std::string where = quoted("joint", uj.name);
    switch (uj.type) {
      case urdf::Joint::REVOLUTE:
        j.type = JointType::Revolute;
        break;
      case urdf::Joint::CONTINUOUS:
        j.type = JointType::Continuous;
        break;
      case urdf::Joint::PRISMATIC:
        j.type = JointType::Prismatic;
        break;
      case urdf::Joint::FIXED:
        j.type = JointType::Fixed;
        break;
      case urdf::Joint::FLOATING:
      case urdf::Joint::PLANAR:
      default:
        fail(source, where + " has type " +
                         (uj.type == urdf::Joint::FLOATING ? std::string("floating")
                          : uj.type == urdf::Joint::PLANAR ? std::string("planar")
                                                           : std::string("unknown")) +
                         "; supported: revolute, continuous, prismatic, fixed");
    }
    if (!finite_pose(uj.parent_to_joint_origin_transform)) {
      fail(source, where + " <origin> is not finite");
    }
    j.origin = to_isometry(uj.parent_to_joint_origin_transform);
    if (!j.movable()) return j;
    const Eigen::Vector3d axis(uj.axis.x, uj.axis.y, uj.axis.z);
    if (!axis.allFinite() || axis.norm() < 1e-9) {
      fail(source, where + " <axis> must be a non-zero finite vector");
    }
    j.axis = axis.normalized();
    if (uj.dynamics) {
      j.damping = uj.dynamics->damping;
      j.friction = uj.dynamics->friction;
    }
    if (!uj.limits) {
      fail(source, where + " has no <limit>: seegrasp needs a velocity limit for every joint");
    }
    const urdf::JointLimits& lim = *uj.limits;
    j.max_velocity = lim.velocity;
    j.max_effort = lim.effort;
    if (j.type == JointType::Continuous) {
      j.lower = -std::numeric_limits<double>::infinity();
      j.upper = std::numeric_limits<double>::infinity();
    } else {
      j.lower = lim.lower;
      j.upper = lim.upper;
      if (!(std::isfinite(j.lower) && std::isfinite(j.upper) && j.lower <= j.upper)) {
        std::ostringstream out;
        out << where << " <limit> lower = " << j.lower << ", upper = " << j.upper
            << ": expected finite values with lower <= upper";
        fail(source, out.str());
      }
    }
    if (!(std::isfinite(j.max_velocity) && j.max_velocity > 0)) {
      std::ostringstream out;
      out << where << " <limit> velocity = " << j.max_velocity << ": expected a finite value > 0";
      fail(source, out.str());
    }
    if (!(std::isfinite(j.max_effort) && j.max_effort >= 0)) {
      std::ostringstream out;
      out << where << " <limit> effort = " << j.max_effort << ": expected a finite value >= 0";
      fail(source, out.str());
    }
    return j;
  }
};

RobotDescription RobotDescription::load_file(const std::filesystem::path& path) {
  // 16 MiB is far above any URDF without inline meshes; read_file names the path on failure.
  const std::string xml = read_file(path, kMaxUrdfBytes);
  return parse(xml, path.string());
}

RobotDescription RobotDescription::parse(std::string_view urdf_xml, std::string_view source_name) {
  const std::string source(source_name);
  check_urdf_limits(urdf_xml, source);
  urdf::ModelInterfaceSharedPtr model;
  std::string messages;
  {
    const std::lock_guard<std::mutex> lock(console_mutex());
    CapturingHandler handler;
    console_bridge::useOutputHandler(&handler);
    try {
      model = urdf::parseURDF(std::string(urdf_xml));
    } catch (...) {
      console_bridge::restorePreviousOutputHandler();
      throw;
    }
    console_bridge::restorePreviousOutputHandler();
    messages = handler.messages();
  }
  if (!model) {
    fail(source,
         "invalid URDF: " + (messages.empty() ? std::string("urdfdom gave no reason") : messages));
  }
  return RobotDescriptionBuilder::build(*model, source);
}

std::optional<int> RobotDescription::find_link(std::string_view name) const {
  for (std::size_t i = 0; i < links_.size(); ++i)
    if (links_[i].name == name) return static_cast<int>(i);
  return std::nullopt;
}

std::optional<int> RobotDescription::find_joint(std::string_view name) const {
  for (std::size_t i = 0; i < joints_.size(); ++i)
    if (joints_[i].name == name) return static_cast<int>(i);
  return std::nullopt;
}

int RobotDescription::link_index(std::string_view name) const {
  if (const auto i = find_link(name)) return *i;
  throw ConfigError("robot '" + name_ + "' (" + source_ + ") has no link '" + std::string(name) +
                    "'");
}

int RobotDescription::joint_index(std::string_view name) const {
  if (const auto i = find_joint(name)) return *i;
  throw ConfigError("robot '" + name_ + "' (" + source_ + ") has no joint '" + std::string(name) +
                    "'");
}

RobotDescription RobotDescription::with_fixed_joint_origin(int joint,
                                                           const Eigen::Isometry3d& origin) const {
  if (joint < 0 || joint >= static_cast<int>(joints_.size())) {
    throw ConfigError("RobotDescription::with_fixed_joint_origin: joint index " +
                      std::to_string(joint) + " out of range for robot '" + name_ + "'");
  }
  if (joints_[joint].movable()) {
    throw ConfigError("RobotDescription::with_fixed_joint_origin: joint '" + joints_[joint].name +
                      "' is movable: expected a fixed joint");
  }
  const Eigen::Matrix3d r = origin.linear();
  if (!origin.matrix().allFinite() || !(r.transpose() * r).isApprox(Eigen::Matrix3d::Identity(), 1e-9)) {
    throw ConfigError("RobotDescription::with_fixed_joint_origin: the origin of '" +
                      joints_[joint].name + "' is not a finite rigid transform");
  }
  RobotDescription copy = *this;
  copy.joints_[joint].origin = origin;
  return copy;
}

double RobotDescription::total_mass() const {
  double m = 0;
  for (const Link& l : links_)
    if (l.inertial) m += l.inertial->mass;
  return m;
}

}  // namespace seegrasp::sim
