// `seegrasp servo` as a user runs it, on real photos (Debian's opencv-doc) and on a short video
// made from one: the JSON report's shape, the annotated outputs, and the messages for bad
// options. The network is an untrained model here: what it commands is not checked (the
// session test does that with a known policy), only what the tool writes.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/nn/model.hpp"
#include "seegrasp/vision/image_io.hpp"

namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

const fs::path kCli = fs::path(SEEGRASP_BINARY_DIR) / "seegrasp";
const fs::path kPhotos = "/usr/share/doc/opencv-doc/examples/data";

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(testing::TempDir()) / "servo_cli";
  fs::create_directories(dir);
  return dir / name;
}

struct CliRun {
  int code = -1;
  std::string output;
};

CliRun run(const std::string& args) {
  const fs::path log = scratch("log.txt");
  const std::string command = kCli.string() + " servo " + args + " > " + log.string() + " 2>&1";
  const int status = std::system(command.c_str());
  std::ifstream in(log);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1,
          {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()}};
}

// An untrained quick-preset model with a trained model's label ranges.
const fs::path& model() {
  static const fs::path path = [] {
    seegrasp::nn::Model m =
        seegrasp::nn::Model::random(seegrasp::nn::Architecture::preset("quick"), 3);
    seegrasp::nn::LabelNormalization n;
    n.action_min = {-0.5, -0.5, -0.5, 0.0};
    n.action_max = {0.5, 0.5, 0.5, 1.0};
    m.label_normalization = n;
    const fs::path p = scratch("model.safetensors");
    seegrasp::nn::save_model(m, p);
    return p;
  }();
  return path;
}

bool ready() {
  if (!fs::exists(kCli)) {
    std::printf("skipped: %s is not built\n", kCli.c_str());
    return false;
  }
  if (!fs::exists(kPhotos / "smarties.png")) {
    ADD_FAILURE() << "install Debian's opencv-doc (tools/install_deps.sh ci)";
    return false;
  }
  return true;
}

void expect_command(const Json& c) {
  for (const char* key : {"vx", "vy", "vz", "width"}) {
    ASSERT_TRUE(c.contains(key)) << key;
    EXPECT_TRUE(c[key].is_number()) << key;
  }
}

TEST(ServoCli, APhotoGivesOneFrameWithItsSteadyCommandAndAnAnnotatedPng) {
  if (!ready()) GTEST_SKIP();
  const fs::path json = scratch("photo.json"), png = scratch("photo.png");
  const CliRun r =
      run("--model " + model().string() + " --image " + (kPhotos / "smarties.png").string() +
          " --pick-hsv 339,226,20,20 --object-width 0.03 --json " + json.string() + " --annotated " +
          png.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("picked HSV range: hsv:"), std::string::npos) << r.output;
  const Json j = Json::parse(seegrasp::read_file(json, 1 << 20));
  EXPECT_EQ(j["object_width_m"], 0.03);
  ASSERT_EQ(j["frames"].size(), 1u);
  const Json& f = j["frames"][0];
  EXPECT_TRUE(f["detection"]["found"].get<bool>());
  EXPECT_EQ(f["detection"]["kind"], "mask");
  // The track starts at the picked region: the middle blue sweet.
  EXPECT_NEAR(f["detection"]["circle"]["centre"][0].get<double>(), 349, 4);
  EXPECT_NEAR(f["detection"]["circle"]["centre"][1].get<double>(), 236, 4);
  expect_command(f["command"]);
  expect_command(f["steady_command"]);
  EXPECT_TRUE(f["status"].is_string());
  EXPECT_TRUE(f["reason"].is_string());
  EXPECT_TRUE(f["steady_status"].is_string());
  const cv::Mat picture = seegrasp::vision::read_image_bgr(png);
  // Frames under 480 rows are drawn enlarged (x2 here) beside the input and target panels.
  EXPECT_EQ(picture.rows, 2 * 356);
  EXPECT_EQ(picture.cols, 2 * 413 + 356);
}

TEST(ServoCli, AVideoGivesAFramePerFrameAndAnAnnotatedMp4) {
  if (!ready()) GTEST_SKIP();
  // 20 frames of a window panning across smarties.png, 15 fps.
  const cv::Mat photo = seegrasp::vision::read_image_bgr(kPhotos / "smarties.png");
  const fs::path video = scratch("pan.mp4");
  {
    cv::VideoWriter w(video.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('m', 'p', '4', 'v'),
                      15.0, cv::Size(240, 240));
    ASSERT_TRUE(w.isOpened());
    for (int k = 0; k < 20; ++k) w.write(photo(cv::Rect(120 + 2 * k, 100, 240, 240)).clone());
  }
  const fs::path json = scratch("video.json"), out = scratch("annotated.mp4");
  const CliRun r =
      run("--model " + model().string() + " --video " + video.string() +
          " --detector hsv:100,122,92,121 --json " + json.string() + " --annotated " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const Json j = Json::parse(seegrasp::read_file(json, 1 << 22));
  ASSERT_EQ(j["frames"].size(), 20u);
  EXPECT_NEAR(j["source"]["fps"].get<double>(), 15.0, 0.01);
  for (std::size_t k = 0; k < 20; ++k) {
    const Json& f = j["frames"][k];
    EXPECT_EQ(f["index"], k);
    EXPECT_NEAR(f["time_s"].get<double>(), k / 15.0, 1e-9);
    EXPECT_TRUE(f["detection"]["found"].get<bool>()) << k;
    EXPECT_FALSE(f.contains("steady_command"));
    expect_command(f["command"]);
  }
  cv::VideoCapture back(out.string(), cv::CAP_FFMPEG);
  ASSERT_TRUE(back.isOpened());
  EXPECT_EQ(static_cast<int>(back.get(cv::CAP_PROP_FRAME_COUNT)), 20);
  // A window that moves right: the tracked sweet moves left in the frame.
  EXPECT_LT(j["frames"][19]["detection"]["circle"]["centre"][0].get<double>(),
            j["frames"][0]["detection"]["circle"]["centre"][0].get<double>() - 30);
}

TEST(ServoCli, BadOptionsAreRefusedWithTheReason) {
  if (!ready()) GTEST_SKIP();
  const std::string m = "--model " + model().string();
  const std::string img = " --image " + (kPhotos / "apple.jpg").string();
  const struct {
    std::string args, says;
  } cases[] = {
      {m + " --detector hsv:1,2,3,4", "exactly one of --image, --video and --camera-device"},
      {m + img, "--detector is required"},
      {m + img + " --detector exact", "simulator's silhouette"},
      {m + img + " --detector hsv", "no HSV range given"},
      {m + img + " --detector yolo", "expected exact, hsv"},
      {m + img + " --detector hsv:200,10,1,1", "outside [0, 179]"},
      {m + img + " --detector onnx:/nonexistent.onnx", "/nonexistent.onnx"},
      {m + img + " --detector hsv:1,2,3,4 --annotated x.mp4", "expected a .png"},
      {m + " --image " + (kPhotos / "smarties.png").string() + " --pick-hsv 40,40,40,40",
       "are coloured"},  // white paper
      {m + " --video /nonexistent.mp4 --detector hsv:1,2,3,4", "/nonexistent.mp4"},
  };
  for (const auto& c : cases) {
    const CliRun r = run(c.args);
    EXPECT_EQ(r.code, 1) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.says), std::string::npos) << c.args << "\n" << r.output;
  }
  // Spellings retired in version 1: a usage error (exit 2) naming the successor.
  for (const auto& [args, says] : {std::pair{m + img + " --detector hsv:1,2,3,4 --out a.png",
                                             "servo --out was renamed in seegrasp 1.0: use "
                                             "--annotated FILE"},
                                   std::pair{m + " --camera 0 --detector hsv:1,2,3,4",
                                             "use --camera-device N"}}) {
    const CliRun r = run(args);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(says), std::string::npos) << args << "\n" << r.output;
  }
}

}  // namespace
