#pragma once
// A robot as described by a URDF file: links (inertia, collision primitives) and the joints
// between them, loaded with urdfdom into our own types. Any URDF whose joints are revolute,
// continuous, prismatic or fixed loads (a tree: the Panda's fingers branch off the hand); the
// kinematic chain used for control is chosen later (Kinematics).
//
// Units: metres, radians, kilograms, kg m^2, N or N m, m/s or rad/s. Frames: each link has the
// URDF link frame; joint origins are parent-link -> child-link transforms; a joint's axis is in
// the child link frame (URDF semantics).
//
// Immutable once loaded; share it freely between threads.
#include <Eigen/Geometry>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace seegrasp::sim {

// Limits on URDF text, checked before urdfdom sees it (so before any allocation proportional to
// the robot): its size, how deeply elements nest (urdfdom's TinyXML parser recurses once per level
// and overflows the stack on a file of 100 000 nested tags), and the number of <link> and <joint>
// elements. A real robot is far inside them (the Panda: 12 KB, depth 5, 14 links).
inline constexpr std::size_t kMaxUrdfBytes = std::size_t{16} << 20;  // 16 MiB
inline constexpr int kMaxUrdfDepth = 64;                             // nested elements
inline constexpr std::size_t kMaxUrdfLinks = 1024;                   // and as many joints
// Largest link mass (kg) and inertia entry (kg m^2) accepted: far above any robot, and small
// enough that sums and rotations of them over kMaxUrdfLinks links stay finite (found by fuzz_urdf:
// two masses of 1e308 summed to infinity).
inline constexpr double kMaxLinkMass = 1e9;
inline constexpr double kMaxLinkInertia = 1e9;

enum class JointType { Revolute, Continuous, Prismatic, Fixed };

// Mass properties of a link, from URDF <inertial>.
struct Inertial {
  double mass = 0.0;                                  // kg, > 0
  Eigen::Vector3d com = Eigen::Vector3d::Zero();      // m, centre of mass in the link frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // kg m^2, about the COM, link-frame axes
};

// A collision primitive. URDF has no capsule: write one as a cylinder plus two spheres.
struct CollisionShape {
  enum class Type { Sphere, Box, Cylinder };
  Type type = Type::Sphere;
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // shape frame in the link frame
  // Sphere: (radius, 0, 0); box: full edge lengths (x, y, z); cylinder: (radius, length, 0),
  // its axis along the shape frame's z. Metres.
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
};

struct Link {
  std::string name;
  std::optional<Inertial> inertial;        // absent: a massless frame (flange, TCP, camera)
  std::vector<CollisionShape> collisions;  // mesh collisions are not loaded (ignored)
  int parent_joint = -1;                   // index into joints(); -1 for the root
  std::vector<int> child_joints;           // indices into joints()
};

struct Joint {
  struct Mimic {
    int joint = -1;           // the joint followed (index into joints())
    double multiplier = 1.0;  // position = multiplier * followed + offset
    double offset = 0.0;      // rad or m
  };
  std::string name;
  JointType type = JointType::Fixed;
  int parent_link = -1;  // index into links()
  int child_link = -1;   // index into links()
  Eigen::Isometry3d origin =
      Eigen::Isometry3d::Identity();                // child frame in the parent frame at q = 0
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit vector, child frame
  double lower = 0.0;                               // rad or m; -inf for continuous joints
  double upper = 0.0;                               // rad or m; +inf for continuous joints
  double max_velocity = 0.0;                        // rad/s or m/s, > 0 for movable joints
  double max_effort = 0.0;                          // N m or N
  double damping = 0.0;                             // N m s/rad or N s/m (URDF <dynamics>)
  double friction = 0.0;                            // N m or N
  std::optional<Mimic> mimic;
  bool movable() const { return type != JointType::Fixed; }
};

class RobotDescription {
 public:
  // Loads a URDF file. Throws FileError naming the path if it cannot be read, FormatError naming
  // the file and the offending element (urdfdom's own message, captured from its log, or ours:
  // text over one of the limits above, unsupported joint type, missing or inverted limits, zero
  // axis, negative mass, inertia that is not positive semi-definite, non-finite numbers, mimic of
  // an unknown joint).
  static RobotDescription load_file(const std::filesystem::path& path);

  // The same from a string; `source_name` stands for the file name in messages.
  static RobotDescription parse(std::string_view urdf_xml,
                                std::string_view source_name = "<urdf string>");

  const std::string& name() const { return name_; }      // <robot name="...">
  const std::string& source() const { return source_; }  // file path or source_name

  // links()[0] is the root; every link comes after its parent. joints()[i] is the parent joint
  // of links()[i + 1].
  const std::vector<Link>& links() const { return links_; }
  const std::vector<Joint>& joints() const { return joints_; }

  std::optional<int> find_link(std::string_view name) const;
  std::optional<int> find_joint(std::string_view name) const;
  // Throw ConfigError naming the unknown link/joint and the robot.
  int link_index(std::string_view name) const;
  int joint_index(std::string_view name) const;

  // Total mass of all links, kg.
  double total_mass() const;

  // A copy with the origin (child frame in the parent frame) of the fixed joint `joint` replaced,
  // e.g. a camera mount moved along the hand. Throws ConfigError for a bad index, a movable joint
  // or a non-finite or non-rigid origin.
  RobotDescription with_fixed_joint_origin(int joint, const Eigen::Isometry3d& origin) const;

 private:
  std::string name_;
  std::string source_;
  std::vector<Link> links_;
  std::vector<Joint> joints_;
  friend class RobotDescriptionBuilder;
};

}  // namespace seegrasp::sim
