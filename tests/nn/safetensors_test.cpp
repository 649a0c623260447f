// Tests of the safetensors reader/writer: round trips, every rejection rule with its own message,
// overflow, truncation and mutation robustness, a file laid out by PyTorch
// (tools/make_safetensors_fixture.py), and our files read back by an independent Python reader.
#include "seegrasp/nn/safetensors.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <optional>
#include <set>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/crc32c.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"
#include "seegrasp/nn/half.hpp"

namespace st = seegrasp::nn::safetensors;
namespace fs = std::filesystem;
using seegrasp::ConfigError;
using seegrasp::FileError;
using seegrasp::FormatError;

namespace {

constexpr const char* kSource = "test.safetensors";

// Prefix (N = json.size() unless overridden) + json + buffer.
std::string make_file(std::string_view json, std::string_view buffer = {},
                      std::optional<std::uint64_t> declared = std::nullopt) {
  const std::uint64_t n = declared.value_or(json.size());
  std::string out(8, '\0');
  for (int i = 0; i < 8; ++i) out[i] = static_cast<char>((n >> (8 * i)) & 0xFF);
  out.append(json);
  out.append(buffer);
  return out;
}

std::span<const std::byte> bytes_of(std::string_view s) {
  return {reinterpret_cast<const std::byte*>(s.data()), s.size()};
}

st::Header parse_string(std::string_view file) { return st::parse(bytes_of(file), kSource); }

// The FormatError message parse() gives for `file`, or "" (with a test failure) if it accepts it.
std::string rejection(std::string_view file) {
  try {
    parse_string(file);
  } catch (const FormatError& error) {
    return error.what();
  }
  ADD_FAILURE() << "accepted: " << std::string(file.substr(8));
  return "";
}

std::string f32_bytes(std::initializer_list<float> values) {
  std::string out;
  for (float v : values) out.append(reinterpret_cast<const char*>(&v), 4);
  return out;
}

fs::path scratch_root() {
  return fs::path(SEEGRASP_BINARY_DIR) / "test-scratch" /
         ("safetensors-" + std::to_string(::getpid()));
}

// Removes this process's scratch files when the run ends (a failed run's are removed too; rerun a
// single test with --gtest_filter to look at its files before teardown).
class ScratchCleanup : public testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(scratch_root(), ec);
  }
};
const testing::Environment* const kScratchCleanup =
    testing::AddGlobalTestEnvironment(new ScratchCleanup);

// A fresh folder under the build tree for files the tests write.
fs::path scratch_dir(const std::string& name) {
  const fs::path dir = scratch_root() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write_bytes(const fs::path& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

// One F32 tensor, as the span-taking API wants.
std::vector<st::TensorToWrite> single(const std::string& name, std::vector<std::uint64_t> shape,
                                      std::span<const float> data) {
  return {{.name = name, .shape = std::move(shape), .data = data}};
}

std::uint32_t bits_of(float v) { return std::bit_cast<std::uint32_t>(v); }

// A single valid F32 tensor "a" of shape [2] at [0, 8].
const std::string kTensorA = R"("a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]})";
const std::string kBuffer8 = f32_bytes({1.0f, 2.0f});

std::string one(const std::string& entries, const std::string& buffer = kBuffer8) {
  return make_file("{" + entries + "}", buffer);
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from << " in " << text;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// ------------------------------------------------------------------------------ rejection rules

struct RejectionCase {
  std::string id;       // test name suffix
  std::string file;     // the malformed file
  std::string message;  // a substring only this rule's message contains
  std::string tensor;   // tensor the message must name ("" if none)
};

std::vector<RejectionCase> rejection_cases() {
  const std::string a = kTensorA;
  const std::string b = R"("b":{"dtype":"F32","shape":[1],"data_offsets":[4,8]})";
  return {
      {"FileShorterThanPrefix", std::string("\x08\x00\x00", 3),
       "shorter than the 8-byte length prefix", ""},
      {"HeaderOverLimit", make_file("{}", "", 100'000'001), "exceeds the limit of 100000000 bytes",
       ""},
      {"HeaderPastEndOfFile", make_file("{}", "", 64), "runs past the end of the file", ""},
      {"HeaderNotUtf8", make_file("{\"\xff\":1}"), "header is not valid UTF-8", ""},
      {"HeaderNotAnObject", make_file("[1,2]"), "header must start with '{'", ""},
      {"HeaderNotJson", make_file(R"({"a":{"dtype":"F32",)"), "header is not valid JSON", ""},
      {"DuplicateTensorName", one(a + "," + replaced(a, "[0,8]", "[8,16]"), kBuffer8 + kBuffer8),
       "tensor \"a\" is defined twice", "a"},
      {"MetadataDefinedTwice", one(R"("__metadata__":{},"__metadata__":{},)" + a),
       "\"__metadata__\" is defined twice", ""},
      {"DuplicateMetadataKey", one(R"("__metadata__":{"k":"1","k":"2"},)" + a),
       "__metadata__ key \"k\" is defined twice", ""},
      {"MetadataNotAnObject", one(R"("__metadata__":["x"],)" + a),
       "__metadata__ must be an object of string values", ""},
      {"MetadataValueNotString", one(R"("__metadata__":{"k":1},)" + a),
       "__metadata__ value for key \"k\" must be a string", ""},
      {"EntryNotAnObject", one(R"("a":[0,8])"), "entry must be an object", "a"},
      {"UnknownField", one(replaced(a, "}", R"(,"extra":1})")), "unknown field \"extra\"", "a"},
      {"RepeatedField", one(replaced(a, "}", R"(,"dtype":"F32"})")),
       "field \"dtype\" is given twice", "a"},
      {"MissingField", one(R"("a":{"dtype":"F32","data_offsets":[0,8]})"),
       "missing field \"shape\"", "a"},
      {"DtypeNotString", one(replaced(a, "\"F32\"", "4")), "dtype must be a string", "a"},
      {"UnknownDtype", one(replaced(a, "F32", "F31")), "unknown dtype \"F31\"", "a"},
      {"ShapeNotArray", one(replaced(a, "[2]", "2")),
       "shape must be an array of non-negative integers", "a"},
      {"ShapeEntryNegative", one(replaced(a, "[2]", "[-2]")),
       "shape[0] must be a non-negative integer", "a"},
      {"OffsetsNotArray", one(replaced(a, "[0,8]", "\"0-8\"")),
       "data_offsets must be an array [begin, end]", "a"},
      {"OffsetsWrongLength", one(replaced(a, "[0,8]", "[0,8,8]")),
       "data_offsets must have 2 entries", "a"},
      {"OffsetEntryNotInteger", one(replaced(a, "[0,8]", "[0.0,8]")),
       "data_offsets[0] must be a non-negative integer", "a"},
      {"OffsetsReversed", one(replaced(a, "[0,8]", "[8,0]")), "are reversed (end < begin)", "a"},
      {"ElementCountOverflows", one(replaced(a, "[2]", "[4611686018427387904,8]")),
       "element count of shape [4611686018427387904,8] overflows 64 bits", "a"},
      {"ByteSizeOverflows", one(replaced(a, "[2]", "[4611686018427387904]")),
       "byte size of shape [4611686018427387904]", "a"},
      {"ShapeDisagreesWithOffsets", one(replaced(a, "[2]", "[3]")),
       "needs 12 bytes, but data_offsets [0, 8] cover 8", "a"},
      {"OffsetsPastBuffer", one(replaced(replaced(a, "[2]", "[3]"), "[0,8]", "[0,12]")),
       "end past the 8-byte buffer", "a"},
      {"OverlappingTensors", one(a + "," + b), "overlaps tensor \"a\"", "b"},
      {"HoleInBuffer", one(replaced(a, "[0,8]", "[4,12]"), kBuffer8 + std::string(4, '\0')),
       "hole of 4 bytes in the buffer", "a"},
      {"TrailingBytes", one(a, kBuffer8 + std::string(4, '\0')),
       "trailing bytes in the buffer are not covered by any tensor", ""},
  };
}

// gtest prints the case by its id, not as raw bytes.
void PrintTo(const RejectionCase& c, std::ostream* out) { *out << c.id; }

class SafetensorsRejection : public testing::TestWithParam<RejectionCase> {};

TEST_P(SafetensorsRejection, RejectsWithItsOwnMessageNamingFileAndTensor) {
  const RejectionCase& c = GetParam();
  const std::string message = rejection(c.file);
  EXPECT_EQ(message.rfind(std::string(kSource) + ": ", 0), 0u) << message;
  EXPECT_NE(message.find(c.message), std::string::npos) << message;
  if (!c.tensor.empty()) {
    EXPECT_NE(message.find("tensor \"" + c.tensor + "\""), std::string::npos) << message;
  }
  // Distinct: no other rule's signature appears in this message.
  for (const auto& other : rejection_cases()) {
    if (other.id == c.id) continue;
    EXPECT_EQ(message.find(other.message), std::string::npos)
        << c.id << "'s message also matches rule " << other.id << ": " << message;
  }
}

INSTANTIATE_TEST_SUITE_P(Rules, SafetensorsRejection, testing::ValuesIn(rejection_cases()),
                         [](const testing::TestParamInfo<RejectionCase>& info) {
                           return info.param.id;
                         });

TEST(SafetensorsReader, HasThirtyDistinctRejectionRules) {
  const auto cases = rejection_cases();
  std::set<std::string> signatures;
  for (const auto& c : cases) signatures.insert(c.message);
  EXPECT_EQ(signatures.size(), cases.size());
  EXPECT_GE(cases.size(), 30u);
}

// ------------------------------------------------------------------------------ finer points

TEST(SafetensorsReader, RefusesEveryNonIntegerShapeEntry) {
  for (const std::string entry :
       {"-1", "1.5", "2.0", "1e2", "18446744073709551616", "\"2\"", "null", "true", "[2]", "{}"}) {
    SCOPED_TRACE(entry);
    const std::string message = rejection(one(replaced(kTensorA, "[2]", "[1," + entry + "]")));
    EXPECT_NE(message.find("shape[1] must be a non-negative integer"), std::string::npos)
        << message;
  }
}

TEST(SafetensorsReader, ParsesTheLargestUnsigned64BitIntegerExactly) {
  const std::string file =
      one(replaced(replaced(kTensorA, "[2]", "[18446744073709551615]"), "F32", "U8"));
  const std::string message = rejection(file);
  EXPECT_NE(message.find("needs 18446744073709551615 bytes"), std::string::npos) << message;
}

TEST(SafetensorsReader, FoldsElementCountLeftToRightAsTheReference) {
  // [2^63, 2^63, 0] overflows before the 0 is reached; [0, 2^63, 2^63] never does.
  const std::string big = "9223372036854775808";
  const std::string overflow = rejection(make_file(R"({"a":{"dtype":"U8","shape":[)" + big + "," +
                                                   big + R"(,0],"data_offsets":[0,0]}})"));
  EXPECT_NE(overflow.find("overflows 64 bits"), std::string::npos) << overflow;
  const st::Header ok = parse_string(make_file(R"({"a":{"dtype":"U8","shape":[0,)" + big + "," +
                                               big + R"(],"data_offsets":[0,0]}})"));
  ASSERT_EQ(ok.tensors.size(), 1u);
  EXPECT_EQ(ok.tensors[0].element_count(), 0u);
}

TEST(SafetensorsReader, ByteOverflowNamesDtypeAndElementCount) {
  // 2^62 elements fit in 64 bits; 2^62 x 8 bytes (F64) does not.
  const std::string message =
      rejection(one(replaced(replaced(kTensorA, "[2]", "[4611686018427387904]"), "F32", "F64")));
  EXPECT_NE(message.find("(4611686018427387904 elements) x F64 (8 bytes) overflows"),
            std::string::npos)
      << message;
}

TEST(SafetensorsReader, RejectsMalformedUtf8Sequences) {
  for (const std::string& bad :
       {std::string("\xC0\xAF"), std::string("\xED\xA0\x80"), std::string("\xF4\x90\x80\x80"),
        std::string("\xE2\x82"), std::string("\x80"), std::string("\xF8\x88\x80\x80\x80")}) {
    const std::string message = rejection(make_file("{\"" + bad + "\":{}}"));
    EXPECT_NE(message.find("header is not valid UTF-8"), std::string::npos) << message;
  }
}

TEST(SafetensorsReader, RejectsEscapedLoneSurrogateAsInvalidJson) {
  const std::string message = rejection(make_file(R"({"\ud800":{}})"));
  EXPECT_NE(message.find("header is not valid JSON"), std::string::npos) << message;
}

TEST(SafetensorsReader, RejectsTrailingJsonAfterTheObjectButAcceptsSpacePadding) {
  EXPECT_NE(rejection(make_file("{} {}")).find("header is not valid JSON"), std::string::npos);
  EXPECT_NE(rejection(make_file(" {}")).find("must start with '{'"), std::string::npos);
  EXPECT_NO_THROW(parse_string(make_file("{}      ")));
  EXPECT_NO_THROW(parse_string(make_file("{}\n\t ")));
}

TEST(SafetensorsReader, RefusesDeepNestingAtTheFirstUnexpectedBracket) {
  const std::string deep(200'000, '[');
  EXPECT_NE(rejection(make_file(R"({"a":)" + deep)).find("entry must be an object"),
            std::string::npos);
  EXPECT_NE(rejection(make_file(R"({"a":{"shape":)" + deep)).find("shape[0] must be"),
            std::string::npos);
  EXPECT_NE(rejection(make_file(R"({"__metadata__":{"k":)" + deep)).find("must be a string"),
            std::string::npos);
  EXPECT_NE(rejection(make_file(R"({"a":{"dtype":)" + std::string(200'000, '{')))
                .find("dtype must be a string"),
            std::string::npos);
}

TEST(SafetensorsReader, KeepsMessagesShortForHugeNames) {
  const std::string name(1'000'000, 'x');
  const std::string message = rejection(one("\"" + name + R"(":[0])"));
  EXPECT_LT(message.size(), 400u);
  EXPECT_NE(message.find("(1000000 bytes)"), std::string::npos);
}

TEST(SafetensorsReader, EscapesControlCharactersInNames) {
  const std::string message = rejection(one(R"("a\nb\u0000":[0])"));
  EXPECT_NE(message.find(R"(tensor "a\u000ab\u0000")"), std::string::npos) << message;
}

TEST(SafetensorsReader, AcceptsWhatTheReferenceAccepts) {
  // Out-of-order entries, a scalar, zero-size tensors sharing an offset, non-ASCII names,
  // F8 dtypes, metadata anywhere in the object.
  const std::string json = R"({"z":{"dtype":"F32","shape":[0,5],"data_offsets":[8,8]},)"
                           R"("caf\u00e9":{"dtype":"I64","shape":[],"data_offsets":[0,8]},)"
                           R"("__metadata__":{"format":"pt","":""},)"
                           R"("y":{"dtype":"BF16","shape":[0],"data_offsets":[8,8]},)"
                           R"("ñ":{"dtype":"F8_E4M3","shape":[2,1],"data_offsets":[8,10]}})";
  const st::Header header = parse_string(make_file(json, std::string(10, '\0')));
  ASSERT_EQ(header.tensors.size(), 4u);
  EXPECT_EQ(header.tensors[0].name, "caf\xC3\xA9");
  EXPECT_TRUE(header.tensors[0].shape.empty());
  EXPECT_EQ(header.tensors[0].element_count(), 1u);
  EXPECT_EQ(header.tensors[1].name, "y");  // ties at [8, 8] ordered by name
  EXPECT_EQ(header.tensors[2].name, "z");
  EXPECT_EQ(header.tensors[3].name, "ñ");
  EXPECT_EQ(header.tensors[3].dtype, st::DType::F8E4M3);
  EXPECT_EQ(header.metadata.at("format"), "pt");
  EXPECT_EQ(header.metadata.at(""), "");
  EXPECT_EQ(header.find("z"), &header.tensors[2]);
  EXPECT_EQ(header.find("absent"), nullptr);

  const st::Header empty = parse_string(make_file("{}"));
  EXPECT_TRUE(empty.tensors.empty());
  EXPECT_TRUE(empty.metadata.empty());
}

TEST(SafetensorsReader, AcceptsNegativeZeroAsZeroAsSerdeDoes) {
  const st::Header header = parse_string(one(replaced(kTensorA, "[0,8]", "[-0,8]")));
  EXPECT_EQ(header.tensors.at(0).begin, 0u);
}

TEST(SafetensorsReader, ThrowsFormatErrorForEveryTruncationOfAValidFile) {
  const std::vector<float> w = {1, 2, 3, 4, 5, 6};
  const std::vector<st::TensorToWrite> tensors = {
      {.name = "w", .shape = {2, 3}, .data = w},
      {.name = "b", .shape = {3}, .data = std::span(w).first(3), .dtype = st::DType::Bf16}};
  const std::string file = st::serialize(tensors, {{"k", "v"}});
  ASSERT_NO_THROW(parse_string(file));
  const fs::path dir = scratch_dir("truncated");
  for (std::size_t size = 0; size < file.size(); ++size) {
    SCOPED_TRACE(size);
    const std::string prefix = file.substr(0, size);
    EXPECT_THROW(parse_string(prefix), FormatError);
    const fs::path path = dir / ("cut" + std::to_string(size) + ".safetensors");
    write_bytes(path, prefix);
    EXPECT_THROW(st::Reader::open(path), FormatError);
  }
}

TEST(SafetensorsReader, SurvivesEverySingleByteMutationOfAValidFile) {
  // A miniature fuzzer: each byte replaced by values that matter to the grammar. Each result must
  // be accepted or refused with FormatError, never crash (run under ASan in the sanitizer build).
  const std::vector<float> w = {1, 2, 3, 4};
  const std::vector<st::TensorToWrite> tensors = {
      {.name = "w", .shape = {2, 2}, .data = w},
      {.name = "v", .shape = {}, .data = std::span(w).first(1)}};
  const std::string file = st::serialize(tensors, {{"k", "v"}});
  std::size_t accepted = 0, refused = 0;
  for (std::size_t i = 0; i < file.size(); ++i) {
    for (const char value :
         {'\0', '\xff', '{', '}', '[', ']', '"', ',', ':', '0', '9', '-', ' ', '\x80', 'e', '.'}) {
      std::string mutated = file;
      mutated[i] = value;
      try {
        parse_string(mutated);
        ++accepted;
      } catch (const FormatError&) {
        ++refused;
      }
    }
  }
  EXPECT_GT(refused, 0u);
  EXPECT_GT(accepted, 0u);  // e.g. mutations inside the tensor data
}

// ------------------------------------------------------------------------------ conversions

TEST(SafetensorsConversion, F16MatchesItsDefinitionForAllBitPatterns) {
  for (std::uint32_t h = 0; h < 0x10000; ++h) {
    const float got = seegrasp::nn::f16_to_f32(static_cast<std::uint16_t>(h));
    const int exponent = static_cast<int>((h >> 10) & 0x1F);
    const int mantissa = static_cast<int>(h & 0x3FF);
    const double sign = (h & 0x8000) ? -1.0 : 1.0;
    if (exponent == 0x1F) {
      if (mantissa == 0) {
        EXPECT_EQ(got, sign * INFINITY) << h;
      } else {
        EXPECT_TRUE(std::isnan(got)) << h;
        EXPECT_EQ(std::signbit(got), (h & 0x8000) != 0) << h;
      }
      continue;
    }
    const double expected = exponent == 0 ? sign * std::ldexp(mantissa, -24)
                                          : sign * std::ldexp(1024 + mantissa, exponent - 25);
    ASSERT_EQ(static_cast<double>(got), expected) << h;
    ASSERT_EQ(std::signbit(got), (h & 0x8000) != 0) << h;  // -0 stays -0
  }
}

// Round to nearest even, done with doubles (exact for these magnitudes) instead of bit tricks.
std::uint16_t bf16_reference(float value) {
  const std::uint32_t bits = bits_of(value);
  const std::uint32_t low = bits & 0xFFFF0000u;
  const std::uint32_t high = low + 0x10000u;  // next bf16 away from zero (may be inf)
  const double v = std::fabs(static_cast<double>(value));
  const double lo = std::fabs(static_cast<double>(std::bit_cast<float>(low)));
  // The bf16 above the largest finite one is 2^128, a value float cannot hold.
  const double hi = (high & 0x7FFFFFFFu) == 0x7F800000u
                        ? std::ldexp(1.0, 128)
                        : std::fabs(static_cast<double>(std::bit_cast<float>(high)));
  const double down = v - lo, up = hi - v;
  const bool take_high = up < down || (up == down && ((low >> 16) & 1u));
  return static_cast<std::uint16_t>((take_high ? high : low) >> 16);
}

TEST(SafetensorsConversion, Bf16RoundsToNearestEvenOnRandomAndSpecialValues) {
  seegrasp::Rng rng(7);
  std::vector<std::uint32_t> patterns = {0x3F808000u, 0x3F818000u, 0x3F807FFFu, 0x3F808001u,
                                         0x7F7FFFFFu, 0xFF7FFFFFu, 0x7F7F8000u, 0x00008000u,
                                         0x00018000u, 0x80000000u, 0x7F800000u, 0xFF800000u};
  for (int i = 0; i < 2'000'000; ++i)
    patterns.push_back(static_cast<std::uint32_t>(rng.next_u64()));
  for (const std::uint32_t p : patterns) {
    const float value = std::bit_cast<float>(p);
    const std::uint16_t got = seegrasp::nn::f32_to_bf16(value);
    if (std::isnan(value)) {
      ASSERT_TRUE(std::isnan(seegrasp::nn::bf16_to_f32(got))) << std::hex << p;
      continue;
    }
    ASSERT_EQ(got, bf16_reference(value)) << std::hex << p;
    ASSERT_EQ(bits_of(seegrasp::nn::bf16_to_f32(got)), static_cast<std::uint32_t>(got) << 16);
  }
  EXPECT_EQ(seegrasp::nn::f32_to_bf16(1.0f + 0x1p-8f), 0x3F80);      // tie, even below
  EXPECT_EQ(seegrasp::nn::f32_to_bf16(1.0f + 3 * 0x1p-8f), 0x3F82);  // tie, even above
  EXPECT_EQ(seegrasp::nn::f32_to_bf16(std::bit_cast<float>(0x7F7FFFFFu)),
            0x7F80);  // FLT_MAX -> inf
  EXPECT_EQ(seegrasp::nn::f32_to_bf16(std::bit_cast<float>(0x7F800001u)) & 0x7FC0,
            0x7FC0);  // quiet NaN
}

// ------------------------------------------------------------------------------ round trips

TEST(SafetensorsRoundTrip, WritesF32ExactlyWithShapesOrderAndMetadata) {
  const std::vector<float> weight = {1.5f, -0.0f, INFINITY, NAN, 1e-45f, -3.25f};
  const std::vector<float> scalar = {42.0f};
  const std::vector<st::TensorToWrite> tensors = {
      {.name = "head.0.weight", .shape = {2, 3}, .data = weight},
      {.name = "a.scalar", .shape = {}, .data = scalar},
      {.name = "empty", .shape = {0, 4}, .data = {}}};
  const std::map<std::string, std::string> metadata = {{"arch", "{\"width\": 0.25}"},
                                                       {"naïve", "ünïcode \"quoted\"\n"}};
  const fs::path path = scratch_dir("roundtrip") / "model.safetensors";
  st::write(path, tensors, metadata);

  const st::Reader reader = st::Reader::open(path);
  EXPECT_EQ(reader.path(), path);
  EXPECT_EQ(reader.metadata(), metadata);
  const auto& header = reader.header();
  ASSERT_EQ(header.tensors.size(), 3u);
  // Written in the given order, contiguously.
  EXPECT_EQ(header.tensors[0].name, "head.0.weight");
  EXPECT_EQ(header.tensors[0].begin, 0u);
  EXPECT_EQ(header.tensors[0].end, 24u);
  EXPECT_EQ(header.tensors[1].name, "a.scalar");
  EXPECT_EQ(header.tensors[1].begin, 24u);
  EXPECT_EQ(header.tensors[2].name, "empty");
  EXPECT_EQ(header.tensors[2].begin, 28u);
  EXPECT_EQ(header.tensors[2].end, 28u);
  EXPECT_EQ(header.tensors[0].shape, (std::vector<std::uint64_t>{2, 3}));
  EXPECT_TRUE(header.tensors[1].shape.empty());

  const std::vector<float> back = reader.read_f32("head.0.weight");
  ASSERT_EQ(back.size(), weight.size());
  for (std::size_t i = 0; i < weight.size(); ++i) EXPECT_EQ(bits_of(back[i]), bits_of(weight[i]));
  EXPECT_EQ(reader.read_f32("a.scalar"), scalar);
  EXPECT_TRUE(reader.read_f32("empty").empty());

  // No temporary left behind, file size = prefix + padded header + 28 bytes.
  EXPECT_FALSE(fs::exists(seegrasp::temporary_path_for(path)));
  const std::string raw = seegrasp::read_file(path, 1 << 20);
  std::uint64_t n = 0;
  std::memcpy(&n, raw.data(), 8);
  EXPECT_EQ(n % 8, 0u);
  EXPECT_EQ(raw.size(), 8 + n + 28);
  EXPECT_EQ(raw.substr(8 + n), std::string(reinterpret_cast<const char*>(weight.data()), 24) +
                                   std::string(reinterpret_cast<const char*>(scalar.data()), 4));
}

TEST(SafetensorsRoundTrip, WritesBf16RoundedAndReadsItBack) {
  seegrasp::Rng rng(3);
  std::vector<float> values(1000);
  for (auto& v : values) v = static_cast<float>(rng.normal() * 100.0);
  values[0] = 1.0f + 0x1p-8f;
  values[1] = 1.0f + 3 * 0x1p-8f;
  const std::vector<st::TensorToWrite> tensors = {
      {.name = "w", .shape = {10, 100}, .data = values, .dtype = st::DType::Bf16}};
  const std::string file = st::serialize(tensors, {});
  const st::Header header = parse_string(file);
  ASSERT_EQ(header.tensors.at(0).dtype, st::DType::Bf16);
  EXPECT_EQ(header.tensors.at(0).end, 2000u);

  const fs::path path = scratch_dir("bf16") / "w.safetensors";
  st::write(path, tensors, {});
  EXPECT_EQ(seegrasp::read_file(path, 1 << 20), file);  // write() streams the same bytes
  const st::Reader reader = st::Reader::open(path);
  std::vector<float> back(1000);
  reader.read_f32(reader.header().tensors.at(0), back);
  for (std::size_t i = 0; i < values.size(); ++i) {
    ASSERT_EQ(bits_of(back[i]), static_cast<std::uint32_t>(bf16_reference(values[i])) << 16) << i;
  }
  EXPECT_EQ(back[0], 1.0f);
  EXPECT_EQ(back[1], 1.0f + 4 * 0x1p-8f);
}

// The reference writer's output given the same tensors and metadata: our writer adds one
// metadata key, each tensor's CRC-32C (kChecksumKey), and is otherwise byte for byte the same.
TEST(SafetensorsRoundTrip, ProducesTheReferenceWritersBytes) {
  const std::vector<float> data = {0, 1, 2, 3, 4, 5};
  const std::vector<st::TensorToWrite> tensors = {
      {.name = "attn.0", .shape = {1, 2, 3}, .data = data}};
  const std::string buffer = f32_bytes({0, 1, 2, 3, 4, 5});
  char crc[9];
  std::snprintf(crc, sizeof crc, "%08x", seegrasp::crc32c(0, buffer.data(), buffer.size()));
  const std::string sums = std::string(R"({\"attn.0\":\")") + crc + R"(\"})";
  std::string expected_json = R"({"__metadata__":{"seegrasp.crc32c":")" + sums +
                              R"("},"attn.0":{"dtype":"F32","shape":[1,2,3],"data_offsets":[0,24]}})";
  expected_json.append((8 - expected_json.size() % 8) % 8, ' ');
  EXPECT_EQ(st::serialize(tensors, {}), make_file(expected_json, buffer));
  EXPECT_EQ(st::serialize({}, {}), make_file(R"({"__metadata__":{"seegrasp.crc32c":"{}"}}       )"));
  EXPECT_EQ(st::serialize({}, {{"framework", "pt"}}),
            make_file(R"({"__metadata__":{"framework":"pt","seegrasp.crc32c":"{}"}}      )"));
  // A checksum key handed in is replaced by the real one.
  EXPECT_EQ(st::serialize(tensors, {{std::string(st::kChecksumKey), "forged"}}),
            st::serialize(tensors, {}));
}

// A tensor byte changed after writing is refused when read, naming the tensor; a file without
// checksums (another writer's) reads as before.
TEST(SafetensorsReader, RefusesATensorWhoseBytesDoNotMatchItsChecksum) {
  const fs::path dir = scratch_dir("crc");
  const std::vector<float> a(100, 0.5f), b(50, -1.0f);
  const std::vector<st::TensorToWrite> tensors = {{.name = "a", .shape = {100}, .data = a},
                                                  {.name = "b", .shape = {50}, .data = b}};
  const fs::path file = dir / "m.safetensors";
  st::write(file, tensors, {{"k", "v"}});
  {
    const st::Reader reader = st::Reader::open(file);
    EXPECT_TRUE(reader.has_checksums());
    EXPECT_EQ(reader.metadata(), (std::map<std::string, std::string>{{"k", "v"}}));
    EXPECT_EQ(reader.read_f32("b"), b);
  }
  std::string bytes = seegrasp::read_file(file, 1 << 20);
  bytes[bytes.size() - 4 * 50 + 17] ^= 0x01;  // a bit of b's 5th value
  write_bytes(file, bytes);
  const st::Reader reader = st::Reader::open(file);
  EXPECT_EQ(reader.read_f32("a"), a);
  try {
    reader.read_f32("b");
    ADD_FAILURE() << "a changed weight was read";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("tensor \"b\": its bytes have CRC-32C "),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("the weights changed after they were written"),
              std::string::npos)
        << e.what();
  }
}

TEST(SafetensorsSerialize, RefusesBadTensorsWithConfigError) {
  const std::vector<float> six(6, 1.0f);
  const auto message = [](const std::vector<st::TensorToWrite>& tensors,
                          const std::map<std::string, std::string>& metadata = {}) {
    try {
      st::serialize(tensors, metadata);
    } catch (const ConfigError& error) {
      return std::string(error.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(
      message({{.name = "a", .shape = {6}, .data = six}, {.name = "a", .shape = {6}, .data = six}})
          .find("tensor \"a\" is given twice"),
      std::string::npos);
  EXPECT_NE(message({{.name = "a", .shape = {2, 2}, .data = six}})
                .find("data has 6 values, shape [2,2] needs 4"),
            std::string::npos);
  EXPECT_NE(message({{.name = "__metadata__", .shape = {6}, .data = six}}).find("__metadata__"),
            std::string::npos);
  EXPECT_NE(message({{.name = "a", .shape = {6}, .data = six, .dtype = st::DType::F16}})
                .find("dtype F16 cannot be written"),
            std::string::npos);
  EXPECT_NE(message({{.name = "bad\xff", .shape = {6}, .data = six}}).find("not valid UTF-8"),
            std::string::npos);
  EXPECT_NE(message({}, {{"k", "\xc3"}}).find("metadata value for key \"k\" is not valid UTF-8"),
            std::string::npos);
  EXPECT_NE(message({{.name = "a", .shape = {1ull << 40, 1ull << 40}, .data = six}})
                .find("overflows 64 bits"),
            std::string::npos);
}

TEST(SafetensorsWrite, CreatesNoFileWhenTheTensorsAreInvalid) {
  const fs::path path = scratch_dir("invalid-write") / "m.safetensors";
  const std::vector<float> one_value = {1.0f};
  const std::vector<st::TensorToWrite> tensors = {{.name = "a", .shape = {2}, .data = one_value}};
  EXPECT_THROW(st::write(path, tensors, {}), ConfigError);
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(seegrasp::temporary_path_for(path)));
}

TEST(SafetensorsWrite, ThrowsFileErrorNamingAnUnwritablePath) {
  const fs::path path = scratch_dir("unwritable") / "no-such-folder" / "m.safetensors";
  try {
    st::write(path, {}, {});
    FAIL() << "wrote into a missing folder";
  } catch (const FileError& error) {
    EXPECT_NE(std::string(error.what()).find(path.string()), std::string::npos) << error.what();
  }
}

// ------------------------------------------------------------------------------ Reader on disk

TEST(SafetensorsReader, ThrowsFileErrorForMissingFilesAndFolders) {
  const fs::path dir = scratch_dir("missing");
  try {
    st::Reader::open(dir / "absent.safetensors");
    FAIL();
  } catch (const FileError& error) {
    EXPECT_NE(std::string(error.what()).find("absent.safetensors: cannot read: No such file"),
              std::string::npos)
        << error.what();
  }
  try {
    st::Reader::open(dir);
    FAIL();
  } catch (const FileError& error) {
    EXPECT_NE(std::string(error.what()).find("is a directory, not a regular file: refused"),
              std::string::npos)
        << error.what();
  }
  const st::Reader never_opened;
  std::vector<float> out;
  EXPECT_THROW(never_opened.read_f32(st::TensorInfo{}, out), FileError);
}

TEST(SafetensorsReader, ChecksTheDeclaredBufferAgainstTheSizeOnDisk) {
  const std::vector<float> w(64, 0.5f);
  const std::string file = st::serialize(single("w", {64}, w), {});
  const fs::path path = scratch_dir("on-disk") / "short.safetensors";
  write_bytes(path, file.substr(0, file.size() - 1));
  try {
    st::Reader::open(path);
    FAIL();
  } catch (const FormatError& error) {
    const std::string message = error.what();
    EXPECT_EQ(message.rfind(path.string() + ": tensor \"w\"", 0), 0u) << message;
    EXPECT_NE(message.find("255-byte buffer"), std::string::npos) << message;
  }
  write_bytes(path, file + "x");
  EXPECT_THROW(st::Reader::open(path), FormatError);
}

TEST(SafetensorsReader, ReadsTensorDataOnlyOnDemand) {
  // Opening reads the header only: a file whose data is cut away *after* open() still opens, and
  // the read that needs the missing bytes fails with FileError.
  const std::vector<float> w(256, 2.0f);
  const fs::path path = scratch_dir("on-demand") / "m.safetensors";
  st::write(path, single("w", {256}, w), {});
  const st::Reader reader = st::Reader::open(path);
  fs::resize_file(path, fs::file_size(path) - 512);
  std::vector<float> out(256);
  try {
    reader.read_f32(reader.header().tensors.at(0), out);
    FAIL();
  } catch (const FileError& error) {
    EXPECT_NE(std::string(error.what()).find("shorter than when it was opened"), std::string::npos)
        << error.what();
  }
}

TEST(SafetensorsReader, KeepsReadingTheFileItOpenedWhenItIsReplaced) {
  const std::vector<float> first(8, 1.0f), second(8, 2.0f);
  const fs::path path = scratch_dir("replaced") / "m.safetensors";
  st::write(path, single("w", {8}, first), {});
  const st::Reader reader = st::Reader::open(path);
  const st::Reader copy = reader;                 // copies share the open file
  st::write(path, single("w", {8}, second), {});  // atomic rename over it
  EXPECT_EQ(copy.read_f32("w"), first);
  EXPECT_EQ(st::Reader::open(path).read_f32("w"), second);
}

TEST(SafetensorsReader, RefusesReadsOfTheWrongDtypeSizeOrName) {
  const std::string json = R"({"i":{"dtype":"I32","shape":[2],"data_offsets":[0,8]},)"
                           R"("f":{"dtype":"F32","shape":[2],"data_offsets":[8,16]}})";
  const fs::path path = scratch_dir("wrong-read") / "m.safetensors";
  write_bytes(path, make_file(json, std::string(16, '\0')));
  const st::Reader reader = st::Reader::open(path);
  const auto message = [&](auto&& read) {
    try {
      read();
    } catch (const FormatError& error) {
      return std::string(error.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message([&] { reader.read_f32("i"); }).find("I32, which cannot be read as float32"),
            std::string::npos);
  std::vector<float> three(3);
  EXPECT_NE(message([&] {
              reader.read_f32(*reader.header().find("f"), three);
            }).find("has 2 elements (shape [2]), but the output holds 3"),
            std::string::npos);
  EXPECT_NE(message([&] {
              reader.read_f32("g");
            }).find("no tensor \"g\" in the file (it has 2 tensors: i, f)"),
            std::string::npos);
  st::TensorInfo foreign{
      .name = "f", .dtype = st::DType::F32, .shape = {2}, .begin = 16, .end = 24};
  std::vector<float> two(2);
  EXPECT_NE(message([&] { reader.read_f32(foreign, two); }).find("do not describe this file"),
            std::string::npos);
}

// ------------------------------------------------------------------------------ PyTorch layout

struct ExpectedTensor {
  std::string name, dtype, shape, values;
};

// Parses tests/nn/fixtures/*.expected.txt or the Python reader's output (same line format).
// `verified`: the tensors whose CRC-32C the Python reader checked (its "checksums verified N").
void parse_listing(std::istream& in, std::map<std::string, std::string>& metadata,
                   std::vector<ExpectedTensor>& tensors, int* verified = nullptr) {
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::string kind;
    fields >> kind;
    if (kind == "meta") {
      std::string key, value;
      fields >> std::quoted(key) >> std::quoted(value);
      metadata[key] = value;
    } else if (kind == "tensor") {
      ExpectedTensor t;
      fields >> t.name >> t.dtype >> t.shape >> t.values;
      tensors.push_back(t);
    } else if (kind == "checksums" && verified != nullptr) {
      std::string word;
      fields >> word >> *verified;
    } else {
      ADD_FAILURE() << "unexpected line: " << line;
    }
  }
}

std::string shape_csv(const std::vector<std::uint64_t>& shape) {
  if (shape.empty()) return "scalar";
  std::string out;
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) out += ',';
    out += std::to_string(shape[i]);
  }
  return out;
}

std::vector<std::uint32_t> hex_values(const std::string& csv) {
  std::vector<std::uint32_t> out;
  std::istringstream in(csv);
  std::string item;
  while (std::getline(in, item, ','))
    out.push_back(static_cast<std::uint32_t>(std::stoul(item, nullptr, 16)));
  return out;
}

void expect_same_float(std::uint32_t got, std::uint32_t expected, const std::string& where) {
  const float g = std::bit_cast<float>(got), e = std::bit_cast<float>(expected);
  if (std::isnan(e)) {
    EXPECT_TRUE(std::isnan(g)) << where;
  } else {
    EXPECT_EQ(got, expected) << where << std::hex << ": got " << got << ", expected " << expected;
  }
}

TEST(SafetensorsTorchFixture, ReadsAFileLaidOutByPyTorchWithTorchsValues) {
  const fs::path dir = fs::path(SEEGRASP_SOURCE_DIR) / "tests" / "nn" / "fixtures";
  const st::Reader reader = st::Reader::open(dir / "torch_written.safetensors");
  std::ifstream listing(dir / "torch_written.expected.txt");
  ASSERT_TRUE(listing.good());
  std::map<std::string, std::string> metadata;
  std::vector<ExpectedTensor> expected;
  parse_listing(listing, metadata, expected);
  ASSERT_GE(expected.size(), 8u);
  EXPECT_EQ(reader.metadata(), metadata);
  EXPECT_EQ(reader.header().tensors.size(), expected.size());

  for (const auto& e : expected) {
    SCOPED_TRACE(e.name);
    const st::TensorInfo* info = reader.header().find(e.name);
    ASSERT_NE(info, nullptr);
    EXPECT_EQ(st::dtype_name(info->dtype), e.dtype);
    EXPECT_EQ(shape_csv(info->shape), e.shape);
    if (e.values == "-") {
      EXPECT_THROW(reader.read_f32(e.name), FormatError);
      continue;
    }
    const std::vector<float> got = reader.read_f32(e.name);
    const std::vector<std::uint32_t> want =
        e.values == "none" ? std::vector<std::uint32_t>{} : hex_values(e.values);
    ASSERT_EQ(got.size(), want.size());
    for (std::size_t i = 0; i < got.size(); ++i) {
      expect_same_float(bits_of(got[i]), want[i], e.name + "[" + std::to_string(i) + "]");
    }
  }
  // The F16 tensor carries subnormals, infinities and NaN; the F64 one a value that rounds to inf.
  EXPECT_EQ(reader.header().find("head.0.weight")->dtype, st::DType::F16);
  EXPECT_EQ(reader.header().find("head.1.weight")->dtype, st::DType::F64);
}

TEST(SafetensorsTorchFixture, OurBf16RoundingMatchesTorchs) {
  const fs::path path =
      fs::path(SEEGRASP_SOURCE_DIR) / "tests" / "nn" / "fixtures" / "torch_written.safetensors";
  const st::Reader reader = st::Reader::open(path);
  const std::vector<float> source = reader.read_f32("roundtrip.source");
  const std::vector<float> torch_bf16 = reader.read_f32("roundtrip.bf16");
  ASSERT_EQ(source.size(), torch_bf16.size());
  ASSERT_GE(source.size(), 30u);
  for (std::size_t i = 0; i < source.size(); ++i) {
    const std::uint32_t ours = static_cast<std::uint32_t>(seegrasp::nn::f32_to_bf16(source[i]))
                               << 16;
    expect_same_float(ours, bits_of(torch_bf16[i]), "roundtrip[" + std::to_string(i) + "]");
  }
}

// ------------------------------------------------------------------------------ Python reads ours

TEST(SafetensorsInterop, AnIndependentPythonReaderReadsOurFiles) {
  const char* python = "/usr/bin/python3";
  if (!fs::exists(python)) GTEST_SKIP() << "no " << python;
  seegrasp::Rng rng(11);
  std::vector<float> conv(2 * 3 * 5 * 5), bias(7);
  for (auto& v : conv) v = static_cast<float>(rng.normal());
  for (auto& v : bias) v = static_cast<float>(rng.uniform(-1e5, 1e5));
  bias[0] = NAN;
  bias[1] = -0.0f;
  const std::vector<st::TensorToWrite> tensors = {
      {.name = "features.0.weight", .shape = {2, 3, 5, 5}, .data = conv},
      {.name = "head.5.bias", .shape = {7}, .data = bias, .dtype = st::DType::Bf16},
      {.name = "ünï", .shape = {}, .data = std::span(bias).subspan(2, 1)}};
  const std::map<std::string, std::string> metadata = {{"arch", "{\"a\": [1, 2]}"},
                                                       {"pixel format", "rgb8 ✓"}};
  const fs::path dir = scratch_dir("python");
  const fs::path file = dir / "ours.safetensors";
  const fs::path out = dir / "listing.txt";
  st::write(file, tensors, metadata);
  const std::string command = "PYTHONIOENCODING=utf-8 " + std::string(python) + " " +
                              SEEGRASP_SOURCE_DIR + "/tools/make_safetensors_fixture.py read '" +
                              file.string() + "' > '" + out.string() + "'";
  const int rc = std::system(command.c_str());
  if (rc != 0) {
    // numpy missing is a skip; anything else (the reader refused our file) is a failure.
    if (std::system((std::string(python) + " -c 'import numpy' 2>/dev/null").c_str()) != 0) {
      GTEST_SKIP() << "python3-numpy not installed";
    }
    FAIL() << "the Python reader refused our file (" << command << ")";
  }
  std::ifstream listing(out);
  std::map<std::string, std::string> read_metadata;
  std::vector<ExpectedTensor> read_tensors;
  int verified = 0;
  parse_listing(listing, read_metadata, read_tensors, &verified);
  EXPECT_EQ(read_metadata, metadata);
  // The independent reader recomputed each tensor's CRC-32C and found the recorded one.
  EXPECT_EQ(verified, 3);
  ASSERT_EQ(read_tensors.size(), tensors.size());
  for (std::size_t t = 0; t < tensors.size(); ++t) {
    const auto& written = tensors[t];
    const auto& read = read_tensors[t];  // the Python reader lists them by offset: our order
    SCOPED_TRACE(written.name);
    EXPECT_EQ(read.name, written.name);
    EXPECT_EQ(read.dtype, st::dtype_name(written.dtype));
    EXPECT_EQ(read.shape, shape_csv(written.shape));
    const auto values = hex_values(read.values);
    ASSERT_EQ(values.size(), written.data.size());
    for (std::size_t i = 0; i < values.size(); ++i) {
      const std::uint32_t expected =
          written.dtype == st::DType::Bf16
              ? static_cast<std::uint32_t>(seegrasp::nn::f32_to_bf16(written.data[i])) << 16
              : bits_of(written.data[i]);
      expect_same_float(values[i], expected, std::to_string(i));
    }
  }
}

// ------------------------------------------------------------------------------ fuzz seed corpus

TEST(SafetensorsFuzzCorpus, ValidSeedsLoadAndEveryRejectSeedIsRefused) {
  const fs::path dir = fs::path(SEEGRASP_SOURCE_DIR) / "tests" / "nn" / "fuzz_corpus";
  std::size_t valid = 0, rejected = 0;
  std::set<std::string> messages;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    SCOPED_TRACE(name);
    const std::string bytes = seegrasp::read_file(entry.path(), 1 << 20);
    if (name.rfind("valid_", 0) == 0) {
      EXPECT_NO_THROW(st::parse(bytes_of(bytes), name));
      EXPECT_NO_THROW(st::Reader::open(entry.path()));
      ++valid;
    } else if (name.rfind("reject_", 0) == 0) {
      try {
        st::parse(bytes_of(bytes), name);
        ADD_FAILURE() << "accepted";
      } catch (const FormatError& error) {
        messages.insert(std::string(error.what()).substr(name.size()));
      }
      EXPECT_THROW(st::Reader::open(entry.path()), FormatError);
      ++rejected;
    }
  }
  EXPECT_GE(valid, 2u);
  EXPECT_GE(rejected, 30u);
  EXPECT_EQ(messages.size(), rejected);  // no two seeds produce the same message
}

}  // namespace
