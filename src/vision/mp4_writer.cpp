#include "seegrasp/vision/mp4_writer.hpp"

#include <unistd.h>

#include <opencv2/videoio.hpp>
#include <string>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/error.hpp"

namespace seegrasp::vision {
namespace fs = std::filesystem;

struct Mp4Writer::Impl {
  fs::path path, temporary;
  double fps = 25.0;
  cv::VideoWriter writer;
  cv::Size size;
  int frames = 0;
  bool committed = false;
};

Mp4Writer::Mp4Writer(fs::path path, double fps) : impl_(std::make_unique<Impl>()) {
  check_output_path(path, "the video");
  const fs::path folder = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  std::string name = ".";
  name += path.stem().string();
  name += ".tmp-";
  name += std::to_string(::getpid());
  name += ".mp4";
  impl_->temporary = folder / name;
  impl_->path = std::move(path);
  impl_->fps = fps;
}

Mp4Writer::~Mp4Writer() {
  if (impl_->writer.isOpened()) impl_->writer.release();
  if (!impl_->committed) {
    std::error_code ec;
    fs::remove(impl_->temporary, ec);
  }
}

void Mp4Writer::write(const cv::Mat& frame) {
  Impl& m = *impl_;
  if (!m.writer.isOpened()) {
    for (const char* codec : {"avc1", "mp4v"}) {
      m.writer.open(m.temporary.string(), cv::CAP_FFMPEG,
                    cv::VideoWriter::fourcc(codec[0], codec[1], codec[2], codec[3]), m.fps,
                    frame.size());
      if (m.writer.isOpened()) break;
    }
    if (!m.writer.isOpened()) {
      throw FileError(m.path.string() +
                      ": could not open a video writer (OpenCV's FFmpeg backend, codec avc1 or "
                      "mp4v) for " +
                      m.temporary.string());
    }
    m.size = frame.size();
  }
  if (frame.size() != m.size) {
    throw FormatError(m.path.string() + ": frame size changed within the video");
  }
  m.writer.write(frame);
  ++m.frames;
}

int Mp4Writer::frames() const { return impl_->frames; }

void Mp4Writer::commit() {
  Impl& m = *impl_;
  m.writer.release();
  std::error_code ec;
  if (m.frames == 0 || fs::file_size(m.temporary, ec) == 0 || ec) {
    throw FileError(m.path.string() + ": the video writer produced no data");
  }
  commit_file(m.temporary, m.path);
  m.committed = true;
}

}  // namespace seegrasp::vision
