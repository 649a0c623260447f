#pragma once
// An MP4 file written the way every file of ours is: frames go to a temporary file beside the
// target (named .<stem>.tmp-<pid>.mp4, since OpenCV's VideoWriter picks the container from the
// extension) and commit() renames it onto the target; a writer destroyed before commit() removes
// the temporary, so a failed or killed run never leaves half a video under the final name.
// Codec avc1 (H.264) where OpenCV's FFmpeg backend has it, else mp4v. Part of vision_io
// (OpenCV videoio stays private to it).
//
// Threading: one writer per video, one thread at a time.
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>

namespace seegrasp::vision {

class Mp4Writer {
 public:
  // Nothing is opened yet: the first frame fixes the size. Throws FileError naming `path` if its
  // folder is missing or not writable, or something that must not be replaced sits there.
  Mp4Writer(std::filesystem::path path, double fps);
  ~Mp4Writer();
  Mp4Writer(const Mp4Writer&) = delete;
  Mp4Writer& operator=(const Mp4Writer&) = delete;

  // Appends a BGR frame. Throws FileError if no video writer opens, FormatError if the frame's
  // size differs from the first's.
  void write(const cv::Mat& frame);
  int frames() const;

  // Finishes the file and renames it onto the target. Throws FileError if no frame was written
  // or the writer produced no data.
  void commit();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace seegrasp::vision
