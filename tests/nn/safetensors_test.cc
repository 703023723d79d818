#include "common/nn/safetensors.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

namespace prism {
namespace {

std::string WithHeader(const std::string& header_json, const std::string& data) {
  std::string out(8, '\0');
  const uint64_t n = header_json.size();
  std::memcpy(out.data(), &n, 8);
  return out + header_json + data;
}

std::string Floats(std::initializer_list<float> v) {
  std::string s(v.size() * 4, '\0');
  std::memcpy(s.data(), std::data(v), s.size());
  return s;
}

TEST(Safetensors, ParsesAHandWrittenFileAsHuggingFaceWritesIt) {
  const std::string bytes = WithHeader(
      R"({"__metadata__":{"config":"{\"a\":1}"},"b":{"dtype":"F32","shape":[2],"data_offsets":[12,20]},)"
      R"("w":{"dtype":"F32","shape":[1,3],"data_offsets":[0,12]}})",
      Floats({1, 2, 3, -1, 0.5f}));
  auto f = SafetensorsFile::Parse(bytes, "mem");
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  EXPECT_EQ(f->metadata().at("config"), R"({"a":1})");
  float w[3], b[2];
  ASSERT_TRUE(f->ReadF32("w", {1, 3}, w).ok());
  ASSERT_TRUE(f->ReadF32("b", {2}, b).ok());
  EXPECT_EQ(w[2], 3.0f);
  EXPECT_EQ(b[0], -1.0f);
  EXPECT_EQ(b[1], 0.5f);
}

TEST(Safetensors, FileRoundTrip) {
  const std::string path = (std::filesystem::temp_directory_path() / "prism_st_roundtrip.safetensors").string();
  std::vector<float> a = {1, 2, 3, 4, 5, 6}, b = {7};
  ASSERT_TRUE(WriteSafetensors(path, {{"layer.weight", {2, 3}, a.data()}, {"layer.bias", {1}, b.data()}},
                               {{"provenance", "test"}})
                  .ok());
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  auto f = SafetensorsFile::Load(path);
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  std::vector<float> a2(6), b2(1);
  ASSERT_TRUE(f->ReadF32("layer.weight", {2, 3}, a2.data()).ok());
  ASSERT_TRUE(f->ReadF32("layer.bias", {1}, b2.data()).ok());
  EXPECT_EQ(a2, a);
  EXPECT_EQ(b2, b);
  EXPECT_EQ(f->metadata().at("provenance"), "test");
  // The data section starts 8-byte aligned, as the format recommends.
  std::ifstream in(path, std::ios::binary);
  uint64_t n = 0;
  in.read(reinterpret_cast<char*>(&n), 8);
  EXPECT_EQ((8 + n) % 8, 0u);
  std::filesystem::remove(path);
}

TEST(Safetensors, MissingFileIsNotFound) {
  auto f = SafetensorsFile::Load("/nonexistent/prism.safetensors");
  EXPECT_EQ(f.status().code(), StatusCode::kNotFound);
}

struct BadCase {
  const char* what;
  std::string bytes;
  const char* expect_in_message;
};

TEST(Safetensors, MalformedFilesGiveClearErrors) {
  const std::string good_header = R"({"w":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}})";
  std::string huge(8, '\0');
  const uint64_t big = kMaxSafetensorsHeaderBytes + 1;
  std::memcpy(huge.data(), &big, 8);
  const std::string full = WithHeader(good_header, Floats({1, 2}));
  const std::vector<BadCase> cases = {
      {"empty", "", "shorter than the 8-byte"},
      {"short", "abc", "shorter than the 8-byte"},
      {"header too big", huge + "{}", "exceeds the limit"},
      {"header past end", full.substr(0, 20), "truncated"},
      {"not json", WithHeader("{nope", ""), "not valid JSON"},
      {"not an object", WithHeader("[1,2]", ""), "must be a JSON object"},
      {"data truncated", full.substr(0, full.size() - 3), "tensor 'w'"},
      {"unknown dtype", WithHeader(R"({"w":{"dtype":"F33","shape":[2],"data_offsets":[0,8]}})", Floats({1, 2})), "unknown dtype"},
      {"count mismatch", WithHeader(R"({"w":{"dtype":"F32","shape":[3],"data_offsets":[0,8]}})", Floats({1, 2})), "needs 12"},
      {"negative dim", WithHeader(R"({"w":{"dtype":"F32","shape":[-2],"data_offsets":[0,8]}})", Floats({1, 2})), "non-negative"},
      {"bad offsets", WithHeader(R"({"w":{"dtype":"F32","shape":[2],"data_offsets":[8,0]}})", Floats({1, 2})), "data_offsets"},
      {"missing field", WithHeader(R"({"w":{"dtype":"F32","shape":[2]}})", Floats({1, 2})), "data_offsets"},
      {"metadata not strings", WithHeader(R"({"__metadata__":{"a":1}})", ""), "must be a string"},
  };
  for (const BadCase& c : cases) {
    auto f = SafetensorsFile::Parse(c.bytes, "bad.safetensors");
    ASSERT_FALSE(f.ok()) << c.what;
    EXPECT_NE(f.status().message().find(c.expect_in_message), std::string::npos)
        << c.what << ": " << f.status().message();
    EXPECT_NE(f.status().message().find("bad.safetensors"), std::string::npos) << c.what;
  }
}

TEST(Safetensors, ReadChecksNameDtypeAndShape) {
  const std::string bytes = WithHeader(
      R"({"w":{"dtype":"F32","shape":[2,2],"data_offsets":[0,16]},"h":{"dtype":"F16","shape":[2],"data_offsets":[16,20]}})",
      Floats({1, 2, 3, 4, 0}));
  auto f = SafetensorsFile::Parse(bytes, "m.safetensors");
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  float out[4];
  Status s = f->ReadF32("v", {2, 2}, out);
  EXPECT_EQ(s.code(), StatusCode::kNotFound);
  EXPECT_NE(s.message().find("'v'"), std::string::npos);
  s = f->ReadF32("w", {4}, out);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("[2, 2]"), std::string::npos);
  EXPECT_NE(s.message().find("[4]"), std::string::npos);
  s = f->ReadF32("h", {2}, out);
  EXPECT_NE(s.message().find("F16"), std::string::npos);
}

}  // namespace
}  // namespace prism
