// The checkpoint folder every libtorch trainer writes next to its output: <out stem>.ckpt/ holding one
// <name>.pt per torch object (modules, EMA copies, optimisers) and state.json (the trainer's own counters,
// curves and the options it was made with).
//
// Crash safety: state.json is the commit point. Save writes each object as <name>.<generation>.pt (a
// generation one above the folder's current one), then state.json (atomically, recording the generation),
// then removes the older generations' files; Load reads the files of the generation state.json names. A
// process killed at any point leaves the previous checkpoint or the new one, never a mix of the two. A folder
// without state.json holds no checkpoint (HasState() is false and --resume starts over). Checkpoints written
// before generations existed (no "checkpoint_generation" in state.json) are read from <name>.pt.
// What else state.json contains is each trainer's business (its layout is part of the trainer's resume contract
// and must stay readable by later binaries: committed checkpoints are resumed by later sessions).
//
// Errors name the command and the folder: "<command>: cannot read the checkpoint '<dir>': <libtorch's reason>".
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include "common/util/file_io.h"
#include "common/util/status.h"

namespace prism::train {

class CheckpointDir {
 public:
  // One torch object under its file name (without ".pt"); it must outlive the call it is passed to.
  struct Item {
    std::string name;
    std::function<void(const std::string&)> save, load;
  };
  template <typename T>
  static Item Of(std::string name, T& object) {
    return {std::move(name), [&object](const std::string& p) { torch::save(object, p); },
            [&object](const std::string& p) { torch::load(object, p); }};
  }

  // `command` prefixes every error ("train-dp"); `dir` is the folder (<out stem>.ckpt). The folder's current
  // generation is read here, once (0 without a readable state.json); Save advances it.
  CheckpointDir(std::string command, std::string dir) : command_(std::move(command)), dir_(std::move(dir)) {
    if (HasState()) {
      auto state = ReadState();
      if (state.ok()) generation_ = Generation(*state);
    }
  }

  const std::string& path() const { return dir_; }
  bool HasState() const { return std::filesystem::exists(dir_ + "/state.json"); }
  StatusOr<nlohmann::json> ReadState() const { return ReadJsonFile(dir_ + "/state.json"); }

  // Loads every item from the files of the generation `state` (ReadState()) names; DataLoss naming the folder
  // if libtorch refuses one.
  Status Load(const nlohmann::json& state, const std::vector<Item>& items) const {
    const long gen = Generation(state);
    try {
      for (const Item& it : items) it.load(File(it.name, gen));
    } catch (const std::exception& e) {
      return DataLoss(command_ + ": cannot read the checkpoint '" + dir_ + "': " + e.what());
    }
    return Status::Ok();
  }

  // Writes the items and then `state` (plus "checkpoint_generation") as state.json; see the header comment.
  // One object per folder and process: two writing the same folder would reuse generations.
  Status Save(const std::vector<Item>& items, nlohmann::json state) {
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::create_directories(dir_, ec);
    if (ec) return DataLoss(command_ + ": cannot create the checkpoint folder '" + dir_ + "': " + ec.message());
    const long gen = generation_ + 1;
    try {
      for (const Item& it : items) it.save(File(it.name, gen));
    } catch (const std::exception& e) {
      return DataLoss(command_ + ": cannot write the checkpoint '" + dir_ + "': " + e.what());
    }
    state["checkpoint_generation"] = gen;
    PRISM_RETURN_IF_ERROR(WriteFileAtomic(dir_ + "/state.json", state.dump(1)));
    generation_ = gen;
    for (const fs::directory_entry& e : fs::directory_iterator(dir_, ec)) {  // older generations: best effort
      const std::string f = e.path().filename().string();
      for (const Item& it : items)
        if (f.size() >= it.name.size() + 3 && f.compare(0, it.name.size() + 1, it.name + ".") == 0 &&
            f.ends_with(".pt") && e.path().string() != File(it.name, gen))
          fs::remove(e.path(), ec);
    }
    return Status::Ok();
  }

 private:
  static long Generation(const nlohmann::json& state) {
    const auto it = state.find("checkpoint_generation");
    return it != state.end() && it->is_number_integer() ? it->get<long>() : 0;
  }
  std::string File(const std::string& name, long gen) const {
    std::string f = dir_ + "/" + name;
    if (gen > 0) f += '.' + std::to_string(gen);
    return f + ".pt";
  }
  std::string command_, dir_;
  long generation_ = 0;  // the generation state.json names (0: none yet, or a checkpoint from before generations)
};

}  // namespace prism::train
