// Corrupt files through the command line, as a user meets them: every class of damaged dataset
// given to `seegrasp inspect` and `seegrasp train`, and of damaged model given to `seegrasp eval`
// and `seegrasp inspect`, must end with an error message and a non-zero exit status, never a
// signal. The classes include the inputs on which libhdf5 1.10.8 itself crashes
// (tests/dataset/fuzz_findings/): the reader's checker process contains those.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "hdf5_edit.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/nn/safetensors.hpp"
#include "synthetic_dataset.hpp"

namespace seegrasp {
namespace {

namespace fs = std::filesystem;
using dataset::testing::edit_file;

struct Outcome {
  bool signalled = false;
  int code = 0;  // exit status, or the signal
  std::string output;
};

Outcome run(const std::string& arguments) {
  const std::string command = std::string(SEEGRASP_CLI) + " " + arguments + " 2>&1";
  Outcome o;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return {true, -1, "popen failed"};
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) {
    o.output.append(buffer, n);
  }
  const int status = ::pclose(pipe);
  // The shell reports a child killed by signal s as exit status 128 + s.
  if (WIFSIGNALED(status) || (WIFEXITED(status) && WEXITSTATUS(status) > 128)) {
    o.signalled = true;
    o.code = WIFSIGNALED(status) ? WTERMSIG(status) : WEXITSTATUS(status) - 128;
  } else {
    o.code = WEXITSTATUS(status);
  }
  return o;
}

std::string describe(const Outcome& o) {
  return (o.signalled ? "signal " : "exit ") + std::to_string(o.code);
}

std::string bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

class CorruptFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    // 64 px: the quick network's smallest input, so that train takes the good file.
    dataset::testing::write_dataset(good_, dataset::testing::small_config(64, 1), 3, 4);
  }
  dataset::testing::TempDir dir_;
  fs::path good_ = dir_ / "good.h5";
};

TEST_F(CorruptFiles, EveryDamagedDatasetIsAnErrorExitInInspectAndTrainNeverASignal) {
  const std::string good = bytes_of(good_);
  const fs::path findings = fs::path(SEEGRASP_SOURCE_DIR) / "tests/dataset/fuzz_findings";
  struct Case {
    std::string name;
    std::function<fs::path()> make;
  };
  const auto with_bytes = [&](const std::string& name, const std::string& bytes) {
    const fs::path p = dir_ / (name + ".h5");
    write_bytes(p, bytes);
    return p;
  };
  const auto edited = [&](const std::string& name, const std::function<void(hid_t)>& edit) {
    const fs::path p = dir_ / (name + ".h5");
    fs::copy_file(good_, p, fs::copy_options::overwrite_existing);
    edit_file(p, edit);
    return p;
  };
  // One bit flipped in the middle of the first chunk of a dataset: Fletcher-32 catches it.
  const auto flipped_chunk = [&](const std::string& name, const std::string& dataset) {
    haddr_t address = 0;
    hsize_t size = 0;
    const hid_t f = H5Fopen(good_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    const hid_t ds = H5Dopen2(f, dataset.c_str(), H5P_DEFAULT);
    const hid_t space = H5Dget_space(ds);
    hsize_t offset[4] = {};
    unsigned mask = 0;
    EXPECT_GE(H5Dget_chunk_info(ds, space, 0, offset, &mask, &address, &size), 0) << dataset;
    H5Sclose(space);
    H5Dclose(ds);
    H5Fclose(f);
    std::string b = good;
    b[address + size / 2] = static_cast<char>(b[address + size / 2] ^ 0x10);
    return with_bytes(name, b);
  };
  std::vector<Case> cases = {
      {"missing file", [&] { return dir_ / "absent.h5"; }},
      {"a folder",
       [&] {
         fs::create_directories(dir_ / "folder.h5");
         return dir_ / "folder.h5";
       }},
      {"empty file", [&] { return with_bytes("empty", ""); }},
      {"text, not HDF5", [&] { return with_bytes("text", "not an HDF5 file\n"); }},
      {"truncated to half", [&] { return with_bytes("half", good.substr(0, good.size() / 2)); }},
      {"truncated by 100 bytes",
       [&] { return with_bytes("short", good.substr(0, good.size() - 100)); }},
      {"4 KiB zeroed in the middle",
       [&] {
         std::string b = good;
         const auto middle = b.begin() + static_cast<long>(b.size() / 2);
         std::fill(middle, middle + 4096, '\0');
         return with_bytes("zeroed", b);
       }},
      {"HDF5 of another kind",
       [&] {
         const fs::path p = dir_ / "foreign.h5";
         const hid_t f = H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
         H5Fclose(f);
         return p;
       }},
      {"another layout version",
       [&] {
         return edited("version", [](hid_t f) {
           dataset::testing::set_int_attribute(f, "/data", "version", 2);
         });
       }},
      {"a dataset missing",
       [&] {
         return edited("missing_ds",
                       [](hid_t f) { H5Ldelete(f, "/data/demo_1/states/time", H5P_DEFAULT); });
       }},
      {"NaN in action_min",
       [&] {
         return edited("nan_bounds", [](hid_t f) {
           dataset::testing::set_doubles_attribute(f, "/data", "action_min",
                                                   {std::nan(""), 0, 0, 0});
         });
       }},
      {"mask naming a missing demo",
       [&] {
         return edited("mask", [](hid_t f) {
           dataset::testing::replace_names(f, "/mask/valid", {"demo_9"});
         });
       }},
      {"one bit flipped in the labels",
       [&] { return flipped_chunk("flip_labels", "/data/demo_1/actions"); }},
      {"one bit flipped in a state",
       [&] { return flipped_chunk("flip_state", "/data/demo_2/states/tcp_pose"); }},
      {"one bit flipped in an attribute (ball_radius)",
       [&] {
         // The radius's 8 bytes appear once in the file, in demo_1's object header.
         const double radius =
             dataset::testing::make_demo(1, dataset::testing::demo_length(1, 4), {64, 64, 1})
                 .ball_radius;
         const std::string pattern(reinterpret_cast<const char*>(&radius), sizeof radius);
         std::string b = good;
         const std::size_t at = b.find(pattern);
         EXPECT_NE(at, std::string::npos);
         if (at != std::string::npos) b[at + 6] = static_cast<char>(b[at + 6] ^ 0x01);
         return with_bytes("flip_attribute", b);
       }},
      {"libhdf5 SEGV: corrupt local heap", [&] { return findings / "hdf5-segv-local-heap.h5"; }},
      {"libhdf5 SEGV: corrupt global heap (variable-length string)",
       [&] { return findings / "hdf5-segv-global-heap.h5"; }},
      {"libhdf5 SEGV: chunk larger than its dataset",
       [&] { return findings / "hdf5-segv-chunk-larger-than-dataset.h5"; }},
      {"libhdf5 use-after-free: corrupt attribute",
       [&] { return findings / "hdf5-use-after-free-attr-exists.h5"; }},
  };

  std::printf("[ corrupt datasets ] %-58s %8s %8s\n", "class", "inspect", "train");
  int signals = 0;
  for (const Case& c : cases) {
    const fs::path file = c.make();
    const Outcome inspect = run("inspect " + file.string());
    fs::remove_all(dir_ / "run");
    const Outcome train = run("train --dataset " + file.string() + " --out " +
                              (dir_ / "run").string() + " --preset quick --steps 1 --threads 1");
    std::printf("[ corrupt datasets ] %-58s %8s %8s\n", c.name.c_str(), describe(inspect).c_str(),
                describe(train).c_str());
    for (const Outcome* o : {&inspect, &train}) {
      EXPECT_FALSE(o->signalled) << c.name << ": signal " << o->code << "\n" << o->output;
      EXPECT_NE(o->code, 0) << c.name << " was accepted:\n" << o->output;
      signals += o->signalled ? 1 : 0;
    }
    EXPECT_NE(inspect.output.find("seegrasp"), std::string::npos) << c.name << inspect.output;
  }
  std::printf("[ corrupt datasets ] %zu classes x 2 commands, %d signals\n", cases.size(), signals);
  // The good file passes both, so the failures above are about the damage.
  EXPECT_EQ(run("inspect " + good_.string()).code, 0);
  fs::remove_all(dir_ / "run");
  const Outcome trained = run("train --dataset " + good_.string() + " --out " +
                              (dir_ / "run").string() + " --preset quick --steps 1 --threads 1");
  EXPECT_EQ(trained.code, 0) << trained.output;
}

TEST_F(CorruptFiles, EveryDamagedModelIsAnErrorExitInEvalAndInspectNeverASignal) {
  nn::Model m = nn::Model::random(nn::Architecture::quick(), 1);
  m.label_normalization = nn::LabelNormalization{{-0.5, -0.5, -0.5, 0}, {0.5, 0.5, 0.5, 1}};
  m.setup = nn::ModelSetup{};
  const fs::path good = dir_ / "model.safetensors";
  nn::save_model(m, good);
  const std::string bytes = bytes_of(good);
  const auto with_bytes = [&](const std::string& name, const std::string& b) {
    const fs::path p = dir_ / (name + ".safetensors");
    write_bytes(p, b);
    return p;
  };
  nn::Model nan_model = m;
  nan_model.weights.tensors()[0].values[3] = std::numeric_limits<float>::quiet_NaN();
  std::vector<nn::safetensors::TensorToWrite> tensors;
  for (const auto& t : nan_model.weights.tensors()) {
    tensors.push_back(
        {t.name, std::vector<std::uint64_t>(t.shape.begin(), t.shape.end()), t.span()});
  }
  nn::safetensors::write(dir_ / "nan.safetensors", tensors, nn::model_metadata(m));
  std::map<std::string, std::string> bad_setup = nn::model_metadata(m);
  bad_setup["gripper_max_width"] = "-1";
  nn::safetensors::write(dir_ / "setup.safetensors", tensors, bad_setup);

  const std::vector<std::pair<std::string, fs::path>> cases = {
      {"empty file", with_bytes("empty", "")},
      {"truncated to half", with_bytes("half", bytes.substr(0, bytes.size() / 2))},
      {"header length past the end",
       with_bytes("prefix", std::string("\xff\xff\xff\xff\x0f", 5) + bytes.substr(5))},
      {"garbage", with_bytes("garbage", std::string(4096, '\x7f'))},
      {"NaN weight", dir_ / "nan.safetensors"},
      {"invalid setup metadata", dir_ / "setup.safetensors"},
  };
  std::printf("[ corrupt models ] %-30s %8s %8s\n", "class", "eval", "inspect");
  for (const auto& [name, file] : cases) {
    const Outcome eval = run("eval --model " + file.string() + " --episodes 1 --threads 1");
    const Outcome inspect = run("inspect " + file.string());
    std::printf("[ corrupt models ] %-30s %8s %8s\n", name.c_str(), describe(eval).c_str(),
                describe(inspect).c_str());
    for (const Outcome* o : {&eval, &inspect}) {
      EXPECT_FALSE(o->signalled) << name << ": signal " << o->code << "\n" << o->output;
      EXPECT_NE(o->code, 0) << name << " was accepted:\n" << o->output;
    }
  }
}

}  // namespace
}  // namespace seegrasp
