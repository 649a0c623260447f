// Bounded resources for URDF text: a robot with thousands of links, elements nested
// deep enough to overflow TinyXML's recursive parser, and oversized text are refused with a
// FormatError naming the source before urdfdom allocates anything for them. Also checks the fuzz
// seed corpus (tests/sim/fuzz_corpus): valid_* load, reject_* are refused.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "allocation_tracker.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/sim/kinematics.hpp"
#include "seegrasp/sim/panda.hpp"
#include "seegrasp/sim/robot_description.hpp"

namespace seegrasp::sim {
namespace {

namespace fs = std::filesystem;

// The message of the FormatError that parsing `xml` throws ("" when it loads), and the heap
// growth while it ran.
struct Outcome {
  std::string message;
  std::uint64_t heap_growth = 0;
};

Outcome parse(const std::string& xml) {
  Outcome out;
  const test::HeapPeak peak;
  try {
    RobotDescription::parse(xml, "big.urdf");
  } catch (const FormatError& e) {
    out.message = e.what();
  }
  out.heap_growth = peak.growth();
  return out;
}

// A chain of `links` links joined by fixed joints.
std::string chain(std::size_t links) {
  std::string xml = "<?xml version=\"1.0\"?>\n<robot name=\"chain\">\n";
  for (std::size_t i = 0; i < links; ++i) xml += "<link name=\"l" + std::to_string(i) + "\"/>\n";
  for (std::size_t i = 1; i < links; ++i) {
    xml += "<joint name=\"j" + std::to_string(i) + "\" type=\"fixed\"><parent link=\"l" +
           std::to_string(i - 1) + "\"/><child link=\"l" + std::to_string(i) + "\"/></joint>\n";
  }
  return xml + "</robot>\n";
}

std::string nested(int depth, const std::string& open, const std::string& close) {
  std::string xml = "<robot name=\"deep\"><link name=\"a\">";
  for (int i = 0; i < depth; ++i) xml += open;
  for (int i = 0; i < depth; ++i) xml += close;
  return xml + "</link></robot>";
}

TEST(UrdfLimits, TheTrackerSeesAllocations) { EXPECT_TRUE(test::allocation_tracking_available()); }

TEST(UrdfLimits, ThePandaIsFarInsideTheLimits) {
  const RobotDescription d = panda::load();
  EXPECT_LT(d.links().size(), kMaxUrdfLinks / 10);
}

TEST(UrdfLimits, ARobotWithThousandsOfLinksIsRefusedBeforeUrdfdomParsesIt) {
  const std::string xml = chain(5000);
  const Outcome o = parse(xml);
  EXPECT_EQ(o.message.rfind("big.urdf: ", 0), 0u) << o.message;
  EXPECT_NE(o.message.find("more than 1024 <link> elements"), std::string::npos) << o.message;
  // urdfdom would have built a DOM and 5000 links (megabytes); the scan allocates only the message.
  EXPECT_LT(o.heap_growth, 64u << 10);
}

TEST(UrdfLimits, TheLinkLimitIsWhereTheHeaderSaysAndJointsCountToo) {
  EXPECT_EQ(parse(chain(kMaxUrdfLinks)).message, "");
  EXPECT_NE(parse(chain(kMaxUrdfLinks + 1)).message.find("<link> elements"), std::string::npos);
  const RobotDescription d = RobotDescription::parse(chain(kMaxUrdfLinks));
  EXPECT_EQ(d.links().size(), kMaxUrdfLinks);
  const Kinematics k(d, "l1023");  // 1023 fixed joints: no DOF, but every pose is computed
  EXPECT_EQ(k.dof(), 0);
  // Joints beyond the limit are refused even when the links are few.
  std::string joints = "<robot name=\"j\"><link name=\"a\"/>";
  for (std::size_t i = 0; i <= kMaxUrdfLinks; ++i) joints += "<joint name=\"j\"/>";
  joints += "</robot>";
  EXPECT_NE(parse(joints).message.find("more than 1024 <joint> elements"), std::string::npos);
}

TEST(UrdfLimits, DeepNestingIsRefusedInsteadOfOverflowingTheParsersStack) {
  // 100 000 levels crash TinyXML 2.6 (Debian 12's, under urdfdom) with a stack overflow.
  const Outcome o = parse(nested(100000, "<x>", "</x>"));
  EXPECT_EQ(o.message.rfind("big.urdf: ", 0), 0u) << o.message;
  EXPECT_NE(o.message.find("elements nest deeper than 64 levels"), std::string::npos) << o.message;
  EXPECT_LT(o.heap_growth, 64u << 10);
  // Just inside the limit (robot and link are two levels) it loads; one more is refused.
  EXPECT_EQ(parse(nested(kMaxUrdfDepth - 2, "<x>", "</x>")).message, "");
  EXPECT_NE(parse(nested(kMaxUrdfDepth - 1, "<x>", "</x>")).message.find("nest deeper"),
            std::string::npos);
  // Self-closing tags, comments, CDATA and declarations do not nest.
  std::string flat = "<?xml version=\"1.0\"?><!DOCTYPE robot><robot name=\"f\"><link name=\"a\">";
  for (int i = 0; i < 1000; ++i) flat += "<x/><!-- <y><y> --><![CDATA[<z><z>]]><?pi <w>?>";
  EXPECT_EQ(parse(flat + "</link></robot>").message, "");
}

TEST(UrdfLimits, QuotedAttributesCannotHideNesting) {
  // A scan that took '>' or '</x>' inside attribute values for markup would count these levels
  // as closed; TinyXML nests them, so they must be refused.
  EXPECT_NE(parse(nested(200, "<x a=\"</x>\" b='>'>", "</x>")).message.find("nest deeper"),
            std::string::npos);
  EXPECT_NE(parse(nested(200, "<x a=\"/\">", "</x>")).message.find("nest deeper"),
            std::string::npos);
}

TEST(UrdfLimits, OversizedTextIsRefusedByParseAndByLoadFile) {
  std::string xml = chain(3);
  xml.insert(xml.size() - 9, kMaxUrdfBytes, ' ');  // whitespace before </robot>
  const Outcome o = parse(xml);
  EXPECT_NE(o.message.find("bytes, at most 16777216 are accepted"), std::string::npos)
      << o.message.substr(0, 200);
  EXPECT_LT(o.heap_growth, 64u << 10);

  const fs::path path = fs::temp_directory_path() / "seegrasp_bounded_big.urdf";
  {
    std::ofstream out(path, std::ios::binary);
    out << xml;
  }
  try {
    RobotDescription::load_file(path);
    ADD_FAILURE() << "a 16 MiB + URDF file loaded";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  fs::remove(path);
}

TEST(UrdfLimits, MassesAndInertiasThatWouldOverflowTheirSumsAreRefused) {
  // Found by fuzz_urdf: two links of 1e308 kg each, both finite, summed to an infinite mass.
  const auto robot = [](const std::string& mass, const std::string& ixx) {
    std::string xml = "<robot name=\"r\">";
    for (const char* name : {"a", "b"}) {
      xml += std::string("<link name=\"") + name + "\"><inertial><mass value=\"" + mass +
             "\"/><inertia ixx=\"" + ixx +
             "\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>";
    }
    return xml + "<joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/>" +
           "</joint></robot>";
  };
  EXPECT_EQ(parse(robot("2", "1")).message, "");
  EXPECT_NE(parse(robot("1e308", "1")).message.find("mass = 1e+308, expected a value in [0, 1e+09] kg"),
            std::string::npos);
  EXPECT_NE(parse(robot("1", "1e300")).message.find("inertia has an entry of magnitude 1e+300"),
            std::string::npos);
}

TEST(UrdfFuzzCorpus, ValidSeedsLoadAndRejectSeedsAreRefused) {
  const fs::path dir = fs::path(SEEGRASP_SOURCE_DIR) / "tests/sim/fuzz_corpus";
  int valid = 0, rejected = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("valid_", 0) == 0) {
      EXPECT_NO_THROW(RobotDescription::load_file(entry.path())) << name;
      ++valid;
    } else if (name.rfind("reject_", 0) == 0) {
      EXPECT_THROW(RobotDescription::load_file(entry.path()), FormatError) << name;
      ++rejected;
    }
  }
  EXPECT_GE(valid, 3);
  EXPECT_GE(rejected, 12);
  // Loads, but Kinematics supports at most kMaxDof joints on a chain.
  const RobotDescription d = RobotDescription::load_file(dir / "chain_thirteen_dof.urdf");
  EXPECT_THROW(Kinematics(d, "l13"), ConfigError);
}

}  // namespace
}  // namespace seegrasp::sim
