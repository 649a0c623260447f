// Measures the dataset writer alone: pairs/s and peak memory for realistic iconic images (a white
// anti-aliased disc on black, growing as the camera approaches), and optionally the reader's
// shuffled read rate. Not a test; run by hand:
//   build/dataset_writer_benchmark --size 224 --channels 3 --pairs 20000 --producers 2
// --no-checksums writes without Fletcher-32 (WriterConfig::checksums), for the checksums' cost.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "measure.hpp"
#include "seegrasp/core/resource_usage.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/dataset/reader.hpp"
#include "seegrasp/dataset/sample_index.hpp"
#include "seegrasp/dataset/writer.hpp"

using namespace seegrasp;
using namespace seegrasp::dataset;

namespace {

void draw(std::uint8_t* out, const ImageFormat& f, double cx, double cy, double r) {
  for (int y = 0; y < f.height; ++y) {
    for (int x = 0; x < f.width; ++x) {
      const double d = std::hypot(x + 0.5 - cx, y + 0.5 - cy) - r;
      const auto v = static_cast<std::uint8_t>(std::lround(std::clamp(0.5 - d, 0.0, 1.0) * 255));
      for (int c = 0; c < f.channels; ++c)
        out[(static_cast<std::size_t>(y) * f.width + x) * f.channels + c] = v;
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  int size = 224, channels = 3, producers = 2, compression_threads = 0, level = 1, length = 50;
  long pairs = 20000;
  bool rle = true, read = false, checksums = true;
  std::string out = "/tmp/seegrasp-writer-bench.h5";
  const auto usage = [&] {
    std::fprintf(stderr,
                 "usage: %s [--size PX] [--channels 1|3] [--pairs N] [--demo-length N] "
                 "[--producers T] [--compression-threads T] [--level 0-9] [--no-rle] [--read] "
                 "[--no-checksums] [--out FILE]\n",
                 argv[0]);
    return 2;
  };
  // std::stoi throws on a value that is not a number: a usage error, not an abort.
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      const auto next = [&] { return std::string(i + 1 < argc ? argv[++i] : ""); };
      if (a == "--size")
        size = std::stoi(next());
      else if (a == "--channels")
        channels = std::stoi(next());
      else if (a == "--pairs")
        pairs = std::stol(next());
      else if (a == "--demo-length")
        length = std::stoi(next());
      else if (a == "--producers")
        producers = std::stoi(next());
      else if (a == "--compression-threads")
        compression_threads = std::stoi(next());
      else if (a == "--level")
        level = std::stoi(next());
      else if (a == "--no-rle")
        rle = false;
      else if (a == "--read")
        read = true;
      else if (a == "--no-checksums")
        checksums = false;
      else if (a == "--out")
        out = next();
      else
        return usage();
    }
  } catch (const std::exception&) {
    return usage();
  }
  const ImageFormat f{size, size, channels};
  const std::size_t demos = static_cast<std::size_t>((pairs + length - 1) / length);

  // A bank of approach sequences rendered once, so that the timing is the writer's.
  constexpr int kSequences = 8;
  std::vector<std::vector<std::uint8_t>> bank(kSequences,
                                              std::vector<std::uint8_t>(length * f.bytes()));
  Rng rng(1);
  for (auto& seq : bank) {
    const double cx0 = rng.uniform(0.2, 0.8) * size, cy0 = rng.uniform(0.2, 0.8) * size;
    for (int k = 0; k < length; ++k) {
      const double t = double(k) / (length - 1);
      draw(seq.data() + k * f.bytes(), f, cx0 + t * (size / 2.0 - cx0),
           cy0 + t * (size / 2.0 - cy0), size * (0.05 + 0.2 * t * t));
    }
  }
  std::vector<std::uint8_t> target(f.bytes());
  draw(target.data(), f, size / 2.0, size / 2.0, size * 0.25);
  const double rss_before = peak_rss_mib();

  WriterConfig config;
  config.image = f;
  config.action_min = {-0.2, -0.2, -0.3, 0.0};
  config.action_max = {0.2, 0.2, 0.3, 0.08};
  config.compression_level = level;
  config.run_length_encoding = rle;
  config.compression_threads = compression_threads;
  config.checksums = checksums;

  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = bench::process_cpu_s();
  {
    Writer writer(out, config);
    std::atomic<std::size_t> next{0};
    std::vector<std::thread> threads;
    for (int p = 0; p < producers; ++p) {
      threads.emplace_back([&] {
        for (std::size_t i; (i = next.fetch_add(1)) < demos;) {
          const std::size_t n = std::min<std::size_t>(length, pairs - i * length);
          Demo d;
          d.num_samples = n;
          d.ball_radius = 0.03;
          d.current_images.assign(bank[i % kSequences].begin(),
                                  bank[i % kSequences].begin() + n * f.bytes());
          d.target_image = target;
          d.actions.assign(n * 4, 0.5f);
          d.states.joint_positions.assign(n * 7, 0.1);
          d.states.tcp_pose.assign(n * 7, 0.2);
          d.states.camera_pose.assign(n * 7, 0.3);
          d.states.ball_position.assign(n * 3, 0.4);
          d.states.command.assign(n * 4, 0.01);
          for (std::size_t k = 0; k < n; ++k) d.states.time.push_back(0.04 * k);
          writer.add_demo(i, std::move(d));
        }
      });
    }
    for (auto& t : threads) t.join();
    writer.finish();
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double cpu = bench::process_cpu_s() - cpu_start;
  const double mb = static_cast<double>(std::filesystem::file_size(out)) / 1e6;
  std::printf(
      "write %dx%dx%d: %ld pairs in %zu demos, %.2f s, %.0f pairs/s, file %.1f MB "
      "(%.0f bytes/pair), level %d%s%s, %d producers, %d compression threads, "
      "peak RSS %.0f MB (%.0f MB before writing); CPU %.2f s = %.0f pairs per CPU-second\n",
      size, size, channels, pairs, demos, seconds, pairs / seconds, mb, mb * 1e6 / pairs, level,
      rle ? " RLE" : "", checksums ? ", Fletcher-32" : ", no checksums", producers,
      compression_threads, peak_rss_mib(), rss_before, cpu, pairs / cpu);

  if (read) {
    const auto open_start = std::chrono::steady_clock::now();
    const Reader reader(out);
    std::printf(
        "open (checks, child process included): %.3f s\n",
        std::chrono::duration<double>(std::chrono::steady_clock::now() - open_start).count());
    std::vector<std::uint32_t> all;
    for (const auto& d : reader.demos()) all.push_back(d.demo);
    const SampleIndex index(reader, all);
    std::vector<std::uint64_t> order(index.size());
    for (std::uint64_t k = 0; k < order.size(); ++k) order[k] = k;
    Rng shuffle(3);
    for (std::uint64_t k = order.size(); k > 1; --k)
      std::swap(order[k - 1], order[shuffle.below(k)]);
    const auto t0 = std::chrono::steady_clock::now();
    const double cpu0 = bench::process_cpu_s();
    std::atomic<std::size_t> next_batch{0};
    constexpr std::size_t kBatch = 256;
    std::vector<std::thread> threads;
    for (int p = 0; p < producers; ++p) {
      threads.emplace_back([&] {
        std::vector<SampleRef> refs;
        std::vector<std::uint8_t> images(kBatch * f.bytes());
        std::vector<float> labels(kBatch * 4);
        for (std::size_t b; (b = next_batch.fetch_add(1)) * kBatch < order.size();) {
          const std::size_t n = std::min(kBatch, order.size() - b * kBatch);
          refs.resize(n);
          for (std::size_t k = 0; k < n; ++k) refs[k] = index[order[b * kBatch + k]];
          reader.read_samples(refs, std::span(images.data(), n * f.bytes()),
                              std::span(labels.data(), n * 4));
        }
      });
    }
    for (auto& t : threads) t.join();
    const double rs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double rcpu = bench::process_cpu_s() - cpu0;
    std::printf(
        "read shuffled, %d threads: %.0f samples/s, %.0f samples per CPU-second, peak RSS "
        "%.0f MB\n",
        producers, order.size() / rs, order.size() / rcpu, peak_rss_mib());
  }
  std::filesystem::remove(out);
  return 0;
}
