// prism models-digest: the SHA-256 digests of model sets, as workers report them and sweeps pin them
// (common/contract/model_ref.h).
#include <iostream>

#include "cli/commands.h"
#include "common/contract/model_ref.h"
#include "common/nn/world_model.h"
#include "common/util/file_io.h"

namespace prism::cli {
namespace {

struct ModelsDigestArgs {
  std::vector<std::string> dirs;
  bool json = false;
};

int RunModelsDigest(const ModelsDigestArgs& a) {
  nlohmann::json all = nlohmann::json::array();
  for (const std::string& dir : a.dirs) {
    auto d = contract::DigestModelSet(dir);
    if (!d.ok()) {
      std::cerr << "prism models-digest: " << d.status().ToString() << "\n";
      return 1;
    }
    nlohmann::json j = d->ToJson();
    j["dir"] = dir;
    // What a dp file's metadata records about its world model (model_bundle.h): the file's digest and its encoder's.
    const std::string wm = dir + "/wm.safetensors";
    if (auto fd = FileDigest(wm); fd.ok()) j["wm_file_digest"] = *fd;
    if (auto ed = EncoderDigest(wm); ed.ok()) j["encoder_digest"] = *ed;
    all.push_back(j);
    if (!a.json) {
      std::printf("%s  %s\n", d->sha256.c_str(), dir.c_str());
      for (const auto& [file, hex] : d->files) std::printf("  %s  %s\n", hex.c_str(), file.c_str());
      if (j.contains("encoder_digest"))
        std::printf("  encoder digest %s (wm.safetensors file digest %s)\n", j["encoder_digest"].get<std::string>().c_str(),
                    j.value("wm_file_digest", std::string("?")).c_str());
    }
  }
  if (a.json) std::cout << (all.size() == 1 ? all[0] : all).dump(2) << "\n";
  return 0;
}

}  // namespace

void RegisterModelsDigest(CLI::App& app) {
  auto a = std::make_shared<ModelsDigestArgs>();
  CLI::App* cmd = app.add_subcommand(
      "models-digest",
      "Print the SHA-256 set digest of model folders (what workers report and a sweep's {\"name\", \"sha256\"} pins)");
  cmd->add_option("dirs", a->dirs, "model-set folders (holding wm.safetensors and/or prior.safetensors)")->required();
  cmd->add_flag("--json", a->json, "print JSON");
  cmd->callback([a] { SetExitCode(RunModelsDigest(*a)); });
}

}  // namespace prism::cli
