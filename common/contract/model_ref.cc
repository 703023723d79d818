#include "common/contract/model_ref.h"

#include <openssl/evp.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <memory>
#include <vector>

#include "common/contract/field_reader.h"

namespace prism::contract {

using nlohmann::json;

namespace {

std::string Hex(const unsigned char* bytes, unsigned n) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (unsigned i = 0; i < n; ++i) {
    out += digits[bytes[i] >> 4];
    out += digits[bytes[i] & 15];
  }
  return out;
}

// Streams chunks into one SHA-256.
class Sha256 {
 public:
  Sha256() : ctx_(EVP_MD_CTX_new(), EVP_MD_CTX_free) { ok_ = ctx_ && EVP_DigestInit_ex(ctx_.get(), EVP_sha256(), nullptr) == 1; }
  void Update(const void* data, size_t n) { ok_ = ok_ && EVP_DigestUpdate(ctx_.get(), data, n) == 1; }
  StatusOr<std::string> Finish() {
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned n = 0;
    if (!ok_ || EVP_DigestFinal_ex(ctx_.get(), md, &n) != 1) return Internal("SHA-256 failed (OpenSSL EVP)");
    return Hex(md, n);
  }

 private:
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx_;
  bool ok_ = false;
};

}  // namespace

Status ValidateModelSetName(const std::string& name) {
  if (name.empty()) return InvalidArgument("a model-set name must not be empty");
  if (name.size() > 100) return InvalidArgument("a model-set name has at most 100 characters, got " + std::to_string(name.size()));
  if (name == "." || name == "..") return InvalidArgument("'" + name + "' is not a model-set name (no parent or current folder)");
  for (char c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-'))
      return InvalidArgument("model-set name '" + name + "' may hold only letters, digits, '.', '_' and '-' (a name under the "
                             "worker's --models-dir, never a path)");
  return Status::Ok();
}

Status ValidateSha256(const std::string& hex) {
  bool ok = hex.size() == 64;
  for (char c : hex) ok = ok && ((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'));
  if (!ok) return InvalidArgument("sha256 must be 64 lowercase hexadecimal digits, got \"" + hex.substr(0, 80) + "\"");
  return Status::Ok();
}

json ModelRef::ToJson() const {
  if (!sha256) return name;
  return {{"name", name}, {"sha256", *sha256}};
}

StatusOr<ModelRef> ModelRef::FromJson(const json& j) {
  ModelRef ref;
  if (j.is_string()) {
    ref.name = j.get<std::string>();
  } else if (j.is_object()) {
    FieldReader r(j, "models");
    r.OnlyFields({"name", "sha256"});
    ref.name = r.String("name", 100);
    ref.sha256 = r.OptionalString("sha256", 64);
    PRISM_RETURN_IF_ERROR(r.status());
    if (ref.sha256)
      if (Status s = ValidateSha256(*ref.sha256); !s.ok()) return InvalidArgument("models." + s.message());
  } else {
    return InvalidArgument("models must be a model-set name or {\"name\", \"sha256\"}, got " + DescribeJson(j));
  }
  if (Status s = ValidateModelSetName(ref.name); !s.ok()) return InvalidArgument("models: " + s.message());
  return ref;
}

json ModelSetDigest::ToJson() const { return {{"sha256", sha256}, {"files", files}}; }

StatusOr<ModelSetDigest> ModelSetDigest::FromJson(const json& j) {
  FieldReader r(j, "models digest");
  ModelSetDigest d;
  d.sha256 = r.String("sha256", 64);
  PRISM_RETURN_IF_ERROR(r.status());
  PRISM_RETURN_IF_ERROR(ValidateSha256(d.sha256));
  const json* files = r.Member("files");
  if (files == nullptr || !files->is_object()) return InvalidArgument("models digest.files must be an object {file: sha256}");
  for (const auto& [name, hex] : files->items()) {
    if (!hex.is_string()) return InvalidArgument("models digest.files." + name + " must be a string");
    PRISM_RETURN_IF_ERROR(ValidateSha256(hex.get<std::string>()));
    d.files[name] = hex.get<std::string>();
  }
  return d;
}

StatusOr<std::string> Sha256File(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFound("cannot open '" + path + "' to digest it");
  Sha256 h;
  std::vector<char> buf(1 << 20);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    h.Update(buf.data(), static_cast<size_t>(in.gcount()));
  }
  if (in.bad()) return Internal("read error while digesting '" + path + "'");
  return h.Finish();
}

StatusOr<ModelSetDigest> DigestModelSet(const std::string& dir) {
  ModelSetDigest d;
  std::string manifest;
  for (const char* name : kModelSetFiles) {
    const std::string path = dir + "/" + name;
    if (!std::filesystem::is_regular_file(path)) continue;
    PRISM_ASSIGN_OR_RETURN(std::string hex, Sha256File(path));
    manifest += hex + "  " + name + "\n";
    d.files[name] = hex;
  }
  if (d.files.empty()) return NotFound("model set '" + dir + "' holds no weight files (wm.safetensors, prior.safetensors, dp.safetensors)");
  Sha256 h;
  h.Update(manifest.data(), manifest.size());
  PRISM_ASSIGN_OR_RETURN(d.sha256, h.Finish());
  return d;
}

}  // namespace prism::contract
