// Fine-tuning from ImageNet AlexNet: tools/convert_torchvision_alexnet.py on a torchvision-shaped
// state dict (random values, made here: nothing is downloaded), then the trainer starts from the
// converted file. Needs /usr/bin/python3 with torch; skipped without it.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "seegrasp/nn/model.hpp"
#include "seegrasp/train/trainer.hpp"
#include "train_fixture.hpp"

namespace seegrasp::train {
namespace {

namespace fs = std::filesystem;

bool have_torch() { return std::system("/usr/bin/python3 -c 'import torch' 2>/dev/null") == 0; }

TEST(ConvertedAlexNet, GrayConversionSumsRgbFiltersAndTrains) {
  if (!have_torch()) GTEST_SKIP() << "/usr/bin/python3 has no torch";
  testing::TempDir dir("convert");
  const fs::path pth = dir / "alexnet.pth", rgb = dir / "rgb.safetensors",
                 gray = dir / "gray.safetensors", script = dir / "make.py";
  const std::string tool =
      std::string(SEEGRASP_SOURCE_DIR) + "/tools/convert_torchvision_alexnet.py";
  {
    // One interpreter (importing torch takes seconds): a torchvision AlexNet state dict
    // (features.{0,3,6,8,10} and a classifier), then the converter twice, in-process.
    std::ofstream out(script);
    out << "import runpy, sys, torch\n"
           "torch.manual_seed(0)\n"
           "s = {}\n"
           "for i, shape in [(0, (64, 3, 11, 11)), (3, (192, 64, 5, 5)), (6, (384, 192, 3, 3)),\n"
           "                 (8, (256, 384, 3, 3)), (10, (256, 256, 3, 3))]:\n"
           "    s['features.%d.weight' % i] = torch.randn(shape) * 0.05\n"
           "    s['features.%d.bias' % i] = torch.randn(shape[0]) * 0.05\n"
           "s['classifier.1.weight'] = torch.randn(8, 9216)\n"
           "s['classifier.1.bias'] = torch.randn(8)\n"
           "torch.save(s, '" << pth.string() << "')\n"
           "for out, fmt in [('" << rgb.string() << "', 'rgb'), ('" << gray.string()
        << "', 'gray')]:\n"
           "    sys.argv = ['convert', '" << pth.string() << "', out, '--pixel-format', fmt, "
           "'--head', '16']\n"
           "    runpy.run_path('" << tool << "', run_name='__main__')\n";
  }
  ASSERT_EQ(std::system(("/usr/bin/python3 " + script.string() + " > /dev/null").c_str()), 0);
  const nn::Model m_rgb = nn::load_model(rgb), m_gray = nn::load_model(gray);
  EXPECT_EQ(m_gray.architecture.pixel_format, nn::PixelFormat::Gray);
  EXPECT_EQ(m_gray.architecture.width_multiplier, 1.0);
  EXPECT_EQ(m_gray.architecture.head_hidden, std::vector<int>{16});
  // conv 1 of the gray model is the sum of the RGB filters (the response to R = G = B).
  const auto& w3 = m_rgb.weights.conv_weight(0);
  const auto& w1 = m_gray.weights.conv_weight(0);
  ASSERT_EQ(w1.size() * 3, w3.size());
  for (std::size_t o = 0; o < 64; ++o) {
    for (std::size_t k = 0; k < 121; ++k) {
      const float sum = w3.values[(o * 3 + 0) * 121 + k] + w3.values[(o * 3 + 1) * 121 + k] +
                        w3.values[(o * 3 + 2) * 121 + k];
      ASSERT_NEAR(w1.values[o * 121 + k], sum, 1e-6f) << o << "," << k;
    }
  }
  for (int l = 1; l < 5; ++l) {
    EXPECT_TRUE(m_gray.weights.conv_weight(l).values == m_rgb.weights.conv_weight(l).values);
  }

  // The trainer starts from it on 64-pixel gray images: the input size follows the dataset, the
  // ImageNet normalisation and the rest of the network come from the file.
  testing::write_tiny_dataset(dir / "tiny.h5");
  TrainerConfig c = testing::tiny_config(dir / "tiny.h5", gray, dir / "run");
  c.steps = 2;
  std::vector<std::string> notes;
  TrainerHooks hooks;
  hooks.progress = nullptr;
  hooks.message = [&](const std::string& m) { notes.push_back(m); };
  Trainer trainer(c, hooks);
  EXPECT_EQ(trainer.model().architecture.input_size, 64);
  EXPECT_EQ(trainer.model().input_normalization, m_gray.input_normalization);
  ASSERT_FALSE(notes.empty());
  EXPECT_NE(notes[0].find("224-pixel"), std::string::npos) << notes[0];
  trainer.run();
  const nn::Model trained = nn::load_model(c.run_dir / "last.safetensors");
  EXPECT_EQ(trained.architecture.width_multiplier, 1.0);
  EXPECT_EQ(trained.input_normalization, m_gray.input_normalization);
  EXPECT_FALSE(trained.weights.conv_weight(0).values == w1.values);  // it trained

  // An RGB network is refused on gray images, before anything is written.
  c.init = rgb;
  c.run_dir = dir / "rgb-run";
  EXPECT_THROW(Trainer(c, hooks), ConfigError);
  EXPECT_FALSE(fs::exists(c.run_dir));
}

}  // namespace
}  // namespace seegrasp::train
