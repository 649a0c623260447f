// A dataset written from scratch by Python with h5py's defaults (variable-length str attributes
// and masks, as robomimic's tools write them), with the snippet docs/dataset.md shows ("Writing
// one from Python"), trains: the docs' code is run as it stands.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "seegrasp/dataset/reader.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/train/trainer.hpp"
#include "train_fixture.hpp"

namespace seegrasp::train {
namespace {

namespace fs = std::filesystem;

// The Python between the <!-- python-writer --> markers of docs/dataset.md, without its fence.
std::string docs_snippet() {
  std::ifstream in(fs::path(SEEGRASP_SOURCE_DIR) / "docs/dataset.md");
  std::stringstream all;
  all << in.rdbuf();
  const std::string text = all.str();
  const std::string open = "<!-- python-writer -->\n```python\n";
  const std::string close = "```\n<!-- /python-writer -->";
  const std::size_t begin = text.find(open), end = text.find(close);
  if (begin == std::string::npos || end == std::string::npos || end < begin) return "";
  return text.substr(begin + open.size(), end - begin - open.size());
}

TEST(H5pyDataset, TheDocsPythonWriterMakesADatasetThatTrains) {
  if (std::system("/usr/bin/python3 -c 'import h5py, numpy' > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "/usr/bin/python3 has no h5py (apt install python3-h5py)";
  }
  const testing::TempDir dir("h5py_dataset");
  const std::string snippet = docs_snippet();
  ASSERT_FALSE(snippet.empty()) << "docs/dataset.md lost its python-writer block";
  const fs::path script = dir.path() / "writer.py", data = dir.path() / "python.h5";
  std::ofstream(script) << snippet;
  ASSERT_EQ(std::system(("/usr/bin/python3 " + script.string() + " " + data.string()).c_str()), 0);

  const dataset::Reader reader(data);
  EXPECT_EQ(reader.demos().size(), 5u);
  EXPECT_EQ(reader.split("valid"), (std::vector<std::uint32_t>{4}));
  EXPECT_EQ(reader.action_names(), (std::vector<std::string>{"vx", "vy", "vz", "width"}));
  // The run's fingerprint covers the masks' variable-length strings by their characters: the
  // same file read again, with other allocations between, has the same digest.
  const std::string digest = reader.content_digest();
  {
    const std::vector<std::string> elsewhere(64, std::string(40, 'x'));
    const dataset::Reader again(data);
    EXPECT_EQ(again.content_digest(), digest);
  }

  TrainerConfig c;
  c.dataset = data;
  c.run_dir = dir.path() / "run";
  c.preset = "quick";
  c.batch_size = 8;
  c.steps = 2;
  c.threads = 1;
  TrainerHooks quiet;
  quiet.progress = nullptr;
  quiet.message = [](const std::string&) {};
  const TrainingSummary s = Trainer(c, quiet).run();
  EXPECT_EQ(s.steps, 2);
  const nn::Model model = nn::load_model(c.run_dir / "model.safetensors");
  EXPECT_EQ(model.architecture.input_size, 64);
  ASSERT_TRUE(model.setup.has_value());  // from the snippet's env_args
  EXPECT_EQ(model.setup->gripper_max_width, 0.08);
  EXPECT_EQ(model.setup->camera_fov_deg_min, 70.0);
}

}  // namespace
}  // namespace seegrasp::train
