// The reader: what it refuses (each malformed file with a message naming the object), streaming
// reads through every storage path, thread safety, and the sample index.
#include "seegrasp/dataset/reader.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <thread>

#include "hdf5_edit.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/dataset/audit.hpp"
#include "seegrasp/dataset/sample_index.hpp"
#include "synthetic_dataset.hpp"

namespace seegrasp::dataset {
namespace {
namespace fs = std::filesystem;
using testing::demo_length;
using testing::edit_file;
using testing::make_demo;
using testing::replace_dataset;
using testing::replace_names;
using testing::small_config;
using testing::TempDir;
using testing::write_dataset;

constexpr std::size_t kDemos = 5;
constexpr std::size_t kBase = 10;

std::string file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

class DatasetReader : public ::testing::Test {
 protected:
  void SetUp() override {
    config_ = small_config(32, 1);
    path_ = dir_ / "d.h5";
    write_dataset(path_, config_, kDemos, kBase);
  }

  // Expects the reader to refuse `path` with a FormatError whose message holds every fragment.
  static void expect_refused(const fs::path& path, const std::vector<std::string>& fragments) {
    try {
      Reader reader(path);
      ADD_FAILURE() << path << " was accepted";
    } catch (const FormatError& e) {
      const std::string message = e.what();
      if (std::getenv("SEEGRASP_SHOW_MESSAGES") != nullptr)
        std::printf("  refused: %s\n", message.c_str());
      EXPECT_NE(message.find(path.string()), std::string::npos) << message;
      for (const auto& f : fragments)
        EXPECT_NE(message.find(f), std::string::npos) << "[" << f << "] not in: " << message;
    }
  }

  TempDir dir_;
  WriterConfig config_;
  fs::path path_;
};

TEST_F(DatasetReader, RefusesATruncatedFile) {
  const std::string bytes = file_bytes(path_);
  for (const double keep : {0.001, 0.1, 0.5, 0.9, 0.999}) {
    const fs::path cut = dir_ / "cut.h5";
    std::ofstream(cut, std::ios::binary | std::ios::trunc)
        .write(bytes.data(),
               static_cast<std::streamsize>(static_cast<double>(bytes.size()) * keep));
    EXPECT_THROW(Reader{cut}, FormatError) << "kept " << keep;
  }
  const fs::path cut = dir_ / "half.h5";
  std::ofstream(cut, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
  expect_refused(cut, {"truncated"});
}

TEST_F(DatasetReader, RefusesAFileThatIsNotHdf5) {
  const fs::path text = dir_ / "notes.h5";
  std::ofstream(text) << "just some text, long enough to have a superblock's worth of bytes";
  expect_refused(text, {"not an HDF5 file"});
  const fs::path empty = dir_ / "empty.h5";
  std::ofstream{empty};
  expect_refused(empty, {"not an HDF5 file"});
}

TEST_F(DatasetReader, RefusesAForeignHdf5File) {
  const fs::path foreign = dir_ / "foreign.h5";
  {
    const hid_t file = H5Fcreate(foreign.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    const hid_t g = H5Gcreate2(file, "observations", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Gclose(g);
    const double v[3] = {1, 2, 3};
    replace_dataset(file, "observations/values", H5T_NATIVE_DOUBLE, {3}, v);
    H5Fclose(file);
  }
  expect_refused(foreign, {"not a seegrasp dataset", "no group /data", "observations"});

  // A robomimic file of someone else's: /data without our format attribute.
  const fs::path other = dir_ / "robomimic.h5";
  {
    const hid_t file = H5Fcreate(other.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    const hid_t g = H5Gcreate2(file, "data", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Gclose(g);
    testing::set_int_attribute(file, "/data", "total", 0);
    H5Fclose(file);
  }
  expect_refused(other, {"not a seegrasp dataset", "no attribute format"});

  edit_file(path_,
            [](hid_t f) { testing::set_string_attribute(f, "/data", "format", "robomimic"); });
  expect_refused(path_, {"format = \"robomimic\"", "expected \"seegrasp-dataset\""});
}

// What h5py writes for a Python str: variable-length strings, in attributes and in the masks.
// Their bytes live in HDF5's global heap, where corrupt files crash libhdf5: the checker process
// the reader opens the file in first (ReaderOptions::isolate) is what makes reading them safe.
TEST_F(DatasetReader, ReadsVariableLengthStringsAsH5pyWritesThem) {
  edit_file(path_, [](hid_t f) {
    testing::set_string_attribute(f, "/data", "env_args", "{\"seed\": 1}", true);
    testing::set_string_attribute(f, "/data", "format", "seegrasp-dataset", true);
    std::vector<std::string> train;
    for (std::size_t i = 1; i < kDemos; ++i) train.push_back("demo_" + std::to_string(i));
    testing::replace_names(f, "/mask/train", train, true);
    testing::replace_names(f, "/mask/valid", {"demo_0"}, true);
  });
  const Reader reader(path_);
  EXPECT_EQ(reader.env_args(), "{\"seed\": 1}");
  EXPECT_EQ(reader.split("valid"), (std::vector<std::uint32_t>{0}));
  EXPECT_EQ(reader.split("train").size(), kDemos - 1);
  // A string longer than the limit is refused all the same.
  ReaderOptions small;
  small.max_attribute_bytes = 4;
  EXPECT_THROW(Reader(path_, small), FormatError);
}

TEST_F(DatasetReader, RefusesAnotherVersion) {
  edit_file(path_, [](hid_t f) { testing::set_int_attribute(f, "/data", "version", 2); });
  expect_refused(path_, {"/data", "version = 2"});
}

TEST_F(DatasetReader, RefusesAMissingDataset) {
  edit_file(path_, [](hid_t f) { H5Ldelete(f, "/data/demo_1/states/time", H5P_DEFAULT); });
  expect_refused(path_, {"/data/demo_1/states/time", "missing", "float64"});
}

TEST_F(DatasetReader, RefusesAMissingGroup) {
  edit_file(path_, [](hid_t f) { H5Ldelete(f, "/data/demo_3/states", H5P_DEFAULT); });
  expect_refused(path_, {"/data/demo_3/states/", "missing"});
}

TEST_F(DatasetReader, RefusesAWrongDtype) {
  const std::size_t n = demo_length(2, kBase);
  edit_file(path_, [&](hid_t f) {
    std::vector<double> values(n * 4, 0.5);
    replace_dataset(f, "/data/demo_2/actions", H5T_NATIVE_DOUBLE, {n, 4}, values.data());
  });
  expect_refused(path_, {"/data/demo_2/actions", "float64", "expected float32"});
}

TEST_F(DatasetReader, RefusesSignedImages) {
  const std::size_t n = demo_length(0, kBase);
  edit_file(path_, [&](hid_t f) {
    std::vector<std::int8_t> values(n * 32 * 32, 1);
    replace_dataset(f, "/data/demo_0/obs/current_image", H5T_NATIVE_INT8, {n, 32, 32, 1},
                    values.data());
  });
  expect_refused(path_, {"/data/demo_0/obs/current_image", "int8", "expected uint8"});
}

TEST_F(DatasetReader, RefusesMismatchedSampleCounts) {
  const std::size_t n = demo_length(3, kBase);
  edit_file(path_, [&](hid_t f) {
    std::vector<double> values((n - 1) * 4, 0.0);
    replace_dataset(f, "/data/demo_3/states/command", H5T_NATIVE_DOUBLE, {n - 1, 4}, values.data());
  });
  expect_refused(path_, {"/data/demo_3/states/command", "shape (" + std::to_string(n - 1) + ", 4)",
                         "expected (" + std::to_string(n) + ", 4)"});
}

TEST_F(DatasetReader, RefusesATotalThatDisagreesWithTheDemos) {
  edit_file(path_, [](hid_t f) { testing::set_int_attribute(f, "/data", "total", 3); });
  expect_refused(path_, {"total = 3"});
}

TEST_F(DatasetReader, RefusesImagesOfAnotherSize) {
  const std::size_t n = demo_length(1, kBase);
  edit_file(path_, [&](hid_t f) {
    std::vector<std::uint8_t> images(n * 16 * 16, 0);
    replace_dataset(f, "/data/demo_1/obs/current_image", H5T_NATIVE_UINT8, {n, 16, 16, 1},
                    images.data());
  });
  expect_refused(path_, {"/data/demo_1/obs/current_image", "(16, 16, 1)",
                         "expected (32, 32, 1) as in demo_0"});
}

TEST_F(DatasetReader, RefusesATargetImageOfAnotherSize) {
  edit_file(path_, [&](hid_t f) {
    std::vector<std::uint8_t> image(32 * 32 * 3, 0);
    replace_dataset(f, "/data/demo_4/target_image", H5T_NATIVE_UINT8, {32, 32, 3}, image.data());
  });
  expect_refused(path_, {"/data/demo_4/target_image", "(32, 32, 3)", "expected (32, 32, 1)"});
}

TEST_F(DatasetReader, RefusesUnorderedActionLimits) {
  edit_file(path_, [](hid_t f) {
    testing::set_doubles_attribute(f, "/data", "action_min", {-0.2, 0.3, -0.3, 0.0});
  });
  expect_refused(path_, {"action_min[1] = 0.3 is not below action_max[1] = 0.2"});
}

TEST_F(DatasetReader, RefusesLabelsOutsideTheUnitRange) {
  const std::size_t n = demo_length(2, kBase);
  edit_file(path_, [&](hid_t f) {
    std::vector<float> values(n * 4, 0.5f);
    values[6] = 1.5f;
    replace_dataset(f, "/data/demo_2/actions", H5T_NATIVE_FLOAT, {n, 4}, values.data());
  });
  expect_refused(path_, {"/data/demo_2/actions", "sample 1", "vz = 1.5"});
}

TEST_F(DatasetReader, RefusesMasksNamingMissingOrRepeatedDemos) {
  edit_file(path_, [](hid_t f) { replace_names(f, "/mask/valid", {"demo_99"}); });
  expect_refused(path_, {"/mask/valid", "\"demo_99\"", "not a demo"});
  edit_file(path_, [](hid_t f) { replace_names(f, "/mask/valid", {"demo_1", "demo_1"}); });
  expect_refused(path_, {"/mask/valid", "\"demo_1\" twice"});
  edit_file(path_, [](hid_t f) { replace_names(f, "/mask/valid", {"demo_0"}); });
  expect_refused(path_, {"demo_0 is in both mask/train and mask/valid"});
  edit_file(path_, [](hid_t f) { H5Ldelete(f, "/mask/valid", H5P_DEFAULT); });
  expect_refused(path_, {"/mask/valid", "missing"});
}

TEST_F(DatasetReader, RefusesUnexpectedObjectsInData) {
  edit_file(path_, [](hid_t f) {
    const hid_t g = H5Gcreate2(f, "/data/demo_007", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Gclose(g);
  });
  expect_refused(path_, {"/data", "\"demo_007\""});
}

// Claims of huge sizes are refused from the metadata alone, before anything is allocated.
TEST_F(DatasetReader, RefusesHugeClaimedSizesBeforeAllocating) {
  edit_file(path_, [](hid_t f) {
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    const hsize_t chunk[4] = {1, 32, 32, 1};
    H5Pset_chunk(dcpl, 4, chunk);
    H5Pset_deflate(dcpl, 1);
    testing::set_int_attribute(f, "/data/demo_0", "num_samples", 1 << 22);
    replace_dataset(f, "/data/demo_0/obs/current_image", H5T_NATIVE_UINT8, {1 << 22, 32, 32, 1},
                    nullptr, dcpl);
    H5Pclose(dcpl);
  });
  expect_refused(path_, {"/data/demo_0/obs/current_image", "0 of its 4194304 chunks written"});

  write_dataset(path_, config_, kDemos, kBase);
  const std::size_t n = demo_length(0, kBase);
  edit_file(path_, [&](hid_t f) {
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    const hsize_t chunk[4] = {1, 64, 64, 3};
    H5Pset_chunk(dcpl, 4, chunk);
    replace_dataset(f, "/data/demo_0/obs/current_image", H5T_NATIVE_UINT8, {n, 50000, 50000, 3},
                    nullptr, dcpl);
    H5Pclose(dcpl);
  });
  expect_refused(path_, {"/data/demo_0/obs/current_image", "50000 x 50000", "1 .. 4096"});

  write_dataset(path_, config_, kDemos, kBase);
  edit_file(path_, [](hid_t f) {
    testing::set_int_attribute(f, "/data/demo_2", "num_samples", 1ll << 40);
  });
  expect_refused(path_, {"/data/demo_2", "num_samples = 1099511627776"});
}

// Flips four bytes in the middle of the compressed chunk of `sample` of `demo`, found with
// H5Dget_chunk_info.
void corrupt_chunk(const fs::path& path, int demo, hsize_t sample) {
  haddr_t address = 0;
  hsize_t size = 0;
  edit_file(path, [&](hid_t f) {
    const std::string name = "/data/demo_" + std::to_string(demo) + "/obs/current_image";
    const hid_t ds = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
    const hid_t space = H5Dget_space(ds);
    hsize_t offset[4];
    unsigned mask = 0;
    ASSERT_GE(H5Dget_chunk_info(ds, space, sample, offset, &mask, &address, &size), 0);
    EXPECT_EQ(offset[0], sample);
    H5Sclose(space);
    H5Dclose(ds);
  });
  ASSERT_GT(size, 16u);
  std::fstream io(path, std::ios::binary | std::ios::in | std::ios::out);
  for (hsize_t k = size / 2; k < size / 2 + 4; ++k) {
    io.seekg(static_cast<std::streamoff>(address + k));
    const char c = static_cast<char>(io.get());
    io.seekp(static_cast<std::streamoff>(address + k));
    io.put(static_cast<char>(~c));
  }
}

// A corrupt chunk passes the layout checks (its metadata is intact) and is reported when read,
// naming the demo and the sample.
TEST_F(DatasetReader, ReportsACorruptChunkNamingTheDemo) {
  corrupt_chunk(path_, 2, 3);
  const Reader reader(path_);  // the layout is intact
  std::vector<std::uint8_t> image(config_.image.bytes());
  reader.read_samples(std::vector<SampleRef>{{2, 2}}, image, {});  // its neighbour is fine
  try {
    reader.read_samples(std::vector<SampleRef>{{2, 3}}, image, {});
    FAIL() << "the corrupt chunk was read without error";
  } catch (const FormatError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("/data/demo_2/obs/current_image"), std::string::npos) << message;
    EXPECT_NE(message.find("sample 3"), std::string::npos) << message;
  }
  try {
    audit_dataset(reader);
    FAIL() << "audit_dataset accepted the corrupt chunk";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("demo_2"), std::string::npos) << e.what();
  }
}

TEST_F(DatasetReader, ChecksReportTheFirstCorruptDemoWhateverTheThreadCount) {
  corrupt_chunk(path_, 3, 1);
  corrupt_chunk(path_, 1, 7);
  const Reader reader(path_);
  for (const int threads : {1, 2, 3, 5}) {
    try {
      audit_dataset(reader, {.threads = threads});
      ADD_FAILURE() << "accepted with " << threads << " threads";
    } catch (const FormatError& e) {
      EXPECT_NE(std::string(e.what()).find("/data/demo_1/obs/current_image: sample 7"),
                std::string::npos)
          << threads << " threads: " << e.what();
    }
  }
}

// Inputs on which fuzz_dataset made libhdf5 1.10.8 crash, hang or read out of bounds before the
// reader learned to refuse them (variable-length strings, chunks larger than a fixed shape).
// Each must now be refused with an Error, quickly.
TEST(DatasetReaderFuzzFindings, AreRefusedCleanly) {
  const fs::path folder = fs::path(SEEGRASP_SOURCE_DIR) / "tests/dataset/fuzz_findings";
  // One of them makes libhdf5 loop forever: the checker is given seconds, not the default minutes.
  ReaderOptions options;
  options.isolation_timeout_s = 5.0;
  int files = 0;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (entry.path().extension() != ".h5") continue;
    ++files;
    const std::string bytes = file_bytes(entry.path());
    EXPECT_THROW(
        {
          const Reader reader =
              Reader::from_memory(bytes, entry.path().filename().string(), options);
          audit_dataset(reader, {.threads = 1});
        },
        Error)
        << entry.path();
    EXPECT_THROW(
        {
          const Reader reader(entry.path(), options);
          audit_dataset(reader, {.threads = 1});
        },
        Error)
        << entry.path();
  }
  EXPECT_GE(files, 5);
}

// libhdf5 1.10.8 copies from a NULL address (H5G__stab_lookup -> H5HL_protect) on an old-style
// group whose local heap says its data segment lies at the undefined address: no check of ours
// sees the heap before libhdf5 follows it. The reader opens the file in its checker process
// first (ReaderOptions::isolate): the crash ends the checker and comes back as an error.
TEST(DatasetReaderIsolation, ACrashInsideLibhdf5IsAFormatErrorNamingTheSignal) {
  const fs::path file =
      fs::path(SEEGRASP_SOURCE_DIR) / "tests/dataset/fuzz_findings/hdf5-segv-local-heap.h5";
  const auto message = [](auto&& open) {
    try {
      open();
    } catch (const FormatError& e) {
      return std::string(e.what());
    }
    return std::string("no FormatError");
  };
  const std::string from_file = message([&] { Reader reader(file); });
  // Under AddressSanitizer the checker's crash is ASan's report and exit status instead.
#if defined(__SANITIZE_ADDRESS__)
  EXPECT_NE(from_file.find(file.string() + ": the process that checked it "), std::string::npos)
      << from_file;
#else
  EXPECT_NE(from_file.find(file.string() + ": the process that checked it was killed by "
                                           "signal 11 (SIGSEGV)"),
            std::string::npos)
      << from_file;
#endif
  const std::string from_memory =
      message([&] { Reader::from_memory(file_bytes(file), "heap.h5"); });
  EXPECT_NE(from_memory.find("heap.h5: the process that checked it"), std::string::npos)
      << from_memory;
  // Without the checker the same file takes the process down: the containment is what saves it.
  ReaderOptions trusting;
  trusting.isolate = false;
  EXPECT_DEATH_IF_SUPPORTED({ Reader reader(file, trusting); }, "");
}

// libhdf5 1.10.8 loops forever in its global-heap code on this file's corrupt variable-length
// string: the checker is killed at the time limit and the file refused.
TEST(DatasetReaderIsolation, AHangInsideLibhdf5EndsAtTheTimeLimit) {
  const fs::path file =
      fs::path(SEEGRASP_SOURCE_DIR) / "tests/dataset/fuzz_findings/hdf5-hang-global-heap.h5";
  ReaderOptions options;
  options.isolation_timeout_s = 2.0;
  const auto start = std::chrono::steady_clock::now();
  try {
    Reader reader(file, options);
    ADD_FAILURE() << "accepted";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("took longer than 2 s"), std::string::npos) << e.what();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(30));
}

// What the checker finds wrong comes back as the same error a reader in this process would give.
TEST(DatasetReaderIsolation, RefusalsInTheCheckerKeepTheirTypeAndMessage) {
  TempDir dir;
  const fs::path path = dir.path() / "d.h5";
  testing::write_dataset(path, small_config(8, 1), 2, 3);
  ReaderOptions trusting;
  trusting.isolate = false;
  trusting.max_samples_per_demo = 2;
  ReaderOptions isolated = trusting;
  isolated.isolate = true;
  std::string direct, through_checker;
  try {
    Reader r(path, trusting);
  } catch (const FormatError& e) {
    direct = e.what();
  }
  try {
    Reader r(path, isolated);
  } catch (const FormatError& e) {
    through_checker = e.what();
  }
  EXPECT_FALSE(direct.empty());
  EXPECT_EQ(through_checker, direct);
  EXPECT_THROW(Reader(dir.path() / "absent.h5"), FileError);
  ReaderOptions bad;
  bad.isolation_timeout_s = 0.0;
  EXPECT_THROW(Reader(path, bad), ConfigError);
}

TEST_F(DatasetReader, OpensTheSameDataFromMemory) {
  const Reader from_file(path_);
  const Reader from_memory = Reader::from_memory(file_bytes(path_), "in-memory.h5");
  EXPECT_EQ(from_memory.name(), "in-memory.h5");
  ASSERT_EQ(from_memory.total_samples(), from_file.total_samples());
  const auto all = SampleIndex(from_file, from_file.split("train")).all();
  std::vector<std::uint8_t> a(all.size() * config_.image.bytes());
  std::vector<std::uint8_t> b(a.size());
  from_file.read_samples(all, a, {});
  from_memory.read_samples(all, b, {});
  EXPECT_EQ(a, b);
  EXPECT_THROW(Reader::from_memory("garbage", "garbage.h5"), FormatError);
}

// Files rewritten by other tools (h5py with other chunking, shuffle, no compression) read the
// same through HDF5's own path or the direct one.
TEST_F(DatasetReader, ReadsImagesStoredWithOtherChunkingAndFilters) {
  const ImageFormat f = config_.image;
  const Demo d0 = make_demo(0, demo_length(0, kBase), f);
  const Demo d1 = make_demo(1, demo_length(1, kBase), f);
  const Demo d3 = make_demo(3, demo_length(3, kBase), f);
  edit_file(path_, [&](hid_t file) {
    const hid_t shuffled = H5Pcreate(H5P_DATASET_CREATE);
    const hsize_t chunk0[4] = {4, 16, 32, 1};
    H5Pset_chunk(shuffled, 4, chunk0);
    H5Pset_shuffle(shuffled);
    H5Pset_deflate(shuffled, 4);
    replace_dataset(file, "/data/demo_0/obs/current_image", H5T_NATIVE_UINT8,
                    {d0.num_samples, 32, 32, 1}, d0.current_images.data(), shuffled);
    H5Pclose(shuffled);
    replace_dataset(file, "/data/demo_1/obs/current_image", H5T_NATIVE_UINT8,
                    {d1.num_samples, 32, 32, 1}, d1.current_images.data());
    const hid_t several = H5Pcreate(H5P_DATASET_CREATE);
    const hsize_t chunk3[4] = {3, 32, 32, 1};  // 3 images a chunk, the last one partial
    H5Pset_chunk(several, 4, chunk3);
    H5Pset_deflate(several, 6);
    replace_dataset(file, "/data/demo_3/obs/current_image", H5T_NATIVE_UINT8,
                    {d3.num_samples, 32, 32, 1}, d3.current_images.data(), several);
    H5Pclose(several);
  });
  for (const std::size_t cache : {std::size_t{0}, std::size_t{1} << 20}) {
    const Reader reader(path_, {.cache_bytes = cache});
    for (const Demo* d : {&d0, &d1, &d3}) {
      const std::uint32_t demo = d == &d0 ? 0 : d == &d1 ? 1 : 3;
      std::vector<SampleRef> refs;
      // Backwards, to defeat any reliance on sequential access.
      for (std::uint32_t k = static_cast<std::uint32_t>(d->num_samples); k-- > 0;)
        refs.push_back({demo, k});
      std::vector<std::uint8_t> images(refs.size() * f.bytes());
      reader.read_samples(refs, images, {});
      for (std::size_t k = 0; k < refs.size(); ++k) {
        EXPECT_TRUE(std::equal(images.begin() + k * f.bytes(), images.begin() + (k + 1) * f.bytes(),
                               d->current_images.begin() + refs[k].index * f.bytes()))
            << "demo " << demo << " sample " << refs[k].index << " cache " << cache;
      }
    }
  }
}

TEST_F(DatasetReader, ChecksItsArguments) {
  const Reader reader(path_);
  std::vector<std::uint8_t> image(config_.image.bytes());
  std::vector<float> label(4);
  std::vector<SampleRef> one{{0, 0}};
  EXPECT_THROW(reader.read_samples(one, std::span(image.data(), image.size() - 1), label),
               ConfigError);
  EXPECT_THROW(reader.read_samples(one, image, std::span(label.data(), 3)), ConfigError);
  EXPECT_THROW(reader.read_samples(std::vector<SampleRef>{{99, 0}}, image, label), ConfigError);
  EXPECT_THROW(reader.read_samples(std::vector<SampleRef>{{0, 10}}, image, label), ConfigError);
  EXPECT_NO_THROW(reader.read_samples(std::vector<SampleRef>{{0, 9}}, image, label));
  EXPECT_NO_THROW(reader.read_samples(one, {}, label));  // labels only
  EXPECT_THROW(reader.split("test"), ConfigError);
  EXPECT_THROW(reader.demo(7), ConfigError);
  EXPECT_THROW(Reader(dir_ / "missing.h5"), FileError);
  EXPECT_THROW(Reader(path_, {.open_datasets = 0}), ConfigError);
}

TEST_F(DatasetReader, ReadsTheSameFromSeveralThreads) {
  const Reader reader(path_, {.cache_bytes = 8 * 1024, .open_datasets = 2});  // force evictions
  std::vector<Demo> demos;
  for (std::size_t i = 0; i < kDemos; ++i)
    demos.push_back(make_demo(i, demo_length(i, kBase), config_.image));
  const std::size_t bytes = config_.image.bytes();
  std::vector<int> mismatches(4, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      Rng rng(static_cast<std::uint64_t>(t));
      std::vector<SampleRef> refs(8);
      std::vector<std::uint8_t> images(refs.size() * bytes);
      std::vector<float> labels(refs.size() * 4);
      for (int round = 0; round < 30; ++round) {
        for (auto& r : refs) {
          r.demo = static_cast<std::uint32_t>(rng.below(kDemos));
          r.index = static_cast<std::uint32_t>(rng.below(demos[r.demo].num_samples));
        }
        reader.read_samples(refs, images, labels);
        for (std::size_t k = 0; k < refs.size(); ++k) {
          const Demo& d = demos[refs[k].demo];
          if (!std::equal(images.begin() + k * bytes, images.begin() + (k + 1) * bytes,
                          d.current_images.begin() + refs[k].index * bytes) ||
              labels[k * 4 + 3] != d.actions[refs[k].index * 4 + 3]) {
            ++mismatches[t];
          }
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  for (int t = 0; t < 4; ++t) EXPECT_EQ(mismatches[t], 0) << "thread " << t;
}

TEST_F(DatasetReader, IndexesASplitInMaskOrderThenSampleOrder) {
  const Reader reader(path_);
  const std::vector<std::uint32_t> train = reader.split("train");
  const SampleIndex index(reader, "train");
  std::vector<SampleRef> expected;
  for (const std::uint32_t d : train) {
    for (std::uint32_t k = 0; k < reader.demo(d).num_samples; ++k) expected.push_back({d, k});
  }
  ASSERT_EQ(index.size(), expected.size());
  EXPECT_EQ(index.all(), expected);
  for (std::uint64_t k = 0; k < index.size(); ++k) EXPECT_EQ(index[k], expected[k]) << k;
  std::vector<SampleRef> window;
  index.range(7, 9, window);  // crosses a demo boundary
  EXPECT_EQ(window, std::vector<SampleRef>(expected.begin() + 7, expected.begin() + 16));
  EXPECT_THROW(index[index.size()], ConfigError);
  EXPECT_THROW(index.range(index.size() - 2, 3, window), ConfigError);

  // An explicit order (e.g. a reversed mask) is followed as given.
  const SampleIndex reversed(reader, std::vector<std::uint32_t>{4, 0});
  EXPECT_EQ(reversed[0], (SampleRef{4, 0}));
  EXPECT_EQ(reversed[demo_length(4, kBase)], (SampleRef{0, 0}));
  EXPECT_THROW(SampleIndex(reader, std::vector<std::uint32_t>{9}), ConfigError);
}

}  // namespace
}  // namespace seegrasp::dataset
