// Written against docs/api.md only, as C++20: makes a model, saves it, reads it back and runs the
// network on it; writes a one-demonstration dataset and reads it through the installed reader
// (whose checker program must be found in the installation). argv[1]: a folder to write into.
// api_cpp17.cpp then drives the controller with the model file this program leaves there.
#include <cstdio>
#include <filesystem>
#include <vector>

#include "seegrasp/core/error.hpp"
#include "seegrasp/dataset/reader.hpp"
#include "seegrasp/dataset/writer.hpp"
#include "seegrasp/nn/inference_session.hpp"
#include "seegrasp/nn/model.hpp"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: api_cpp20 FOLDER\n");
    return 2;
  }
  const fs::path folder = argv[1];
  try {
    fs::create_directories(folder);
    using namespace seegrasp;
    nn::Model model = nn::Model::random(nn::Architecture::quick(), 7);
    model.label_normalization = nn::LabelNormalization{{-0.1, -0.1, -0.1, 0.0}, {0.1, 0.1, 0.1, 1.0}};
    model.setup = nn::ModelSetup{};
    nn::save_model(model, folder / "model.safetensors");
    const nn::Model back = nn::load_model(folder / "model.safetensors");

    const int side = back.architecture.input_size;
    std::vector<std::uint8_t> pixels(static_cast<std::size_t>(side) * side, 0);
    for (int i = 0; i < side; ++i) pixels[static_cast<std::size_t>(i) * side + i] = 255;
    const nn::ImageView image{pixels.data(), side, side, 1, side};
    nn::InferenceSession session(back, {.threads = 1});
    session.set_target(image);
    const nn::RawOutput out = session.predict(image);
    std::printf("api20 predict %.4f %.4f %.4f %.4f\n", out[0], out[1], out[2], out[3]);

    dataset::WriterConfig config;
    config.image = {8, 8, 1};
    config.action_min = {-0.1, -0.1, -0.1, 0.0};
    config.action_max = {0.1, 0.1, 0.1, 1.0};
    config.valid_fraction = 0.0;
    dataset::Writer writer(folder / "d.h5", config);
    dataset::Demo demo;
    demo.num_samples = 3;
    demo.ball_radius = 0.03;
    demo.current_images.assign(3 * 64, 100);
    demo.target_image.assign(64, 200);
    demo.actions.assign(3 * 4, 0.5f);
    demo.states.joint_positions.assign(3 * 7, 0.0);
    demo.states.tcp_pose.assign(3 * 7, 0.0);
    demo.states.camera_pose.assign(3 * 7, 0.0);
    demo.states.ball_position.assign(3 * 3, 0.0);
    demo.states.command.assign(3 * 4, 0.0);
    demo.states.time = {0.0, 0.04, 0.08};
    writer.add_demo(0, std::move(demo));
    writer.finish();
    const dataset::Reader reader(folder / "d.h5");  // through the installed checker program
    std::printf("api20 dataset %llu samples, digest %s\n",
                static_cast<unsigned long long>(reader.total_samples()),
                reader.content_digest().c_str());
    try {
      (void)nn::load_model(folder / "missing.safetensors");
    } catch (const Error& e) {  // one root catches everything the library refuses
      std::printf("api20 refused: %s\n", e.what());
    }
  } catch (const seegrasp::Error& e) {
    std::fprintf(stderr, "api20: %s\n", e.what());
    return 1;
  }
  return 0;
}
