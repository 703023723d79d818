// prism data-info: a dataset's attributes and statistics (common/dataset/dataset_stats.h).
#include <iostream>

#include "cli/commands.h"
#include "common/dataset/dataset_stats.h"

namespace prism::cli {
namespace {

struct DataInfoArgs {
  std::vector<std::string> data;
  int offset = 25;
  bool json = false;
};

int RunDataInfo(const DataInfoArgs& a) {
  nlohmann::json all = nlohmann::json::array();
  for (const std::string& path : a.data) {
    auto ds = EpisodeDataset::Open(path);
    if (!ds.ok()) {
      std::cerr << "prism data-info: " << ds.status().ToString() << "\n";
      return 1;
    }
    auto s = ComputeDatasetStats(**ds, a.offset);
    if (!s.ok()) {
      std::cerr << "prism data-info: " << s.status().ToString() << "\n";
      return 1;
    }
    nlohmann::json j = s->ToJson();
    j["data"] = path;
    j["offset"] = a.offset;
    j["attributes"] = (*ds)->attributes();
    all.push_back(j);
    if (!a.json)
      std::printf("%s: %s, %lld episodes, %lld frames, episode length mean %.1f (min %lld, max %lld), "
                  "object displacement over %d steps: mean %.3g, median %.3g\n",
                  path.c_str(), (*ds)->task().c_str(), static_cast<long long>(s->episodes),
                  static_cast<long long>(s->frames), s->mean_episode_length, static_cast<long long>(s->min_episode_length),
                  static_cast<long long>(s->max_episode_length), a.offset, s->mean_displacement, s->median_displacement);
  }
  if (a.json) std::cout << (all.size() == 1 ? all[0] : all).dump(2) << "\n";
  return 0;
}

}  // namespace

void RegisterDataInfo(CLI::App& app) {
  auto a = std::make_shared<DataInfoArgs>();
  CLI::App* cmd = app.add_subcommand("data-info", "Print a dataset's attributes, sizes and mean object displacement");
  cmd->add_option("--data", a->data, "datasets (.h5), repeatable")->required();
  cmd->add_option("--offset", a->offset, "env steps for the displacement (the protocol's goal offset)")->check(CLI::Range(1, 100000));
  cmd->add_flag("--json", a->json, "print JSON");
  cmd->callback([a] { SetExitCode(RunDataInfo(*a)); });
}

}  // namespace prism::cli
