// The three layouts of a dataset (docs/datasets.md "Formats"), one file each: armenv.cc,
// robomimic.cc, minari.cc. Each writes an episode's group, says which datasets (at which sizes)
// an episode of its layout must hold, and writes what its format keeps beside the episodes. The
// writer (env/sim/dataset.cc) and the merge (merge.cc) call them by format; what every layout
// shares (the root attributes, the digests, the output files) stays with the callers.
#pragma once

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <utility>
#include <vector>

#include "env/sim/dataset.h"
#include "env/sim/dataset/hdf5.h"

namespace armenv::sim::internal {

// what an episode writer needs of its run, the same for every episode of a file
struct EpisodeContext {
  const ArmModel& arm;
  const DatasetInfo& info;
  const std::string& config_yaml;  // the run's env config (WriteEnvConfigYaml)
  hid_t bool_type;                 // Minari's booleans (MakeBoolType)
  int obs_size;                    // observation length
  int nu;                          // action length of the rollout's mode
};

// (context, group, dataset name, episode, first frame, frames) => those camera frames written as
// one dataset (frames x height x width x 3, uint8), a chunk a frame, compressed at the run's
// gzip level
void WriteImages(const EpisodeContext& ctx, hid_t where, const char* name, const EpisodeData& e,
                 size_t first, hsize_t count);

// the sizes a run's episodes have
struct RunShape {
  std::vector<std::pair<std::string, int64_t>> fields;  // observation fields: name, size
  int64_t obs_size = 0;
  int64_t image_width = 0, image_height = 0;
  int64_t nu = -1;  // the action size: the first episode's, then the same in every one
};

// (file) => its run's shape, from its root attributes; "" or the problem (read.cc)
std::string ReadRunShape(hid_t file, RunShape* shape);

// the datasets an episode must hold: path in its group, dims (kAnyDim: any size, kNuDim: the
// run's action size)
using ExpectedDatasets = std::vector<std::pair<std::string, std::vector<int64_t>>>;
inline constexpr int64_t kAnyDim = -1;
inline constexpr int64_t kNuDim = -2;

// (file, format, episodes (any order), total steps, dataset directory, the temporary
// metadata.json, metadata) => the totals of a format written: robomimic's data/total and
// masks, Minari's root attributes and metadata.json; then the root digest (dataset.cc)
void WriteTotals(hid_t file, DatasetFormat format, std::vector<int> episodes, int64_t total_steps,
                 const std::string& out, const std::string& json_path, nlohmann::json metadata);

// ---- each layout: (context, its episode group, episode) => the episode's datasets and
// attributes written (the caller adds the seed and the digest); (episode group, its name,
// episode index, run shape) => "" and its step count and the datasets it must hold, or the
// first problem found before them

// armenv: /episode_NNNNNN/{observations, actions, rewards, terminated, truncated, diverged
// [, images]}
void WriteArmenvEpisode(const EpisodeContext& ctx, hid_t g, const EpisodeData& e);
std::string ArmenvEpisodeShape(hid_t g, const std::string& group, int index, const RunShape& shape,
                               int64_t* steps, ExpectedDatasets* expect);

// robomimic: /data/demo_N/{obs/<field>, next_obs/<field>, actions, rewards, dones, states}
void WriteRobomimicEpisode(const EpisodeContext& ctx, hid_t g, const EpisodeData& e);
std::string RobomimicEpisodeShape(hid_t g, const std::string& group, int index,
                                  const RunShape& shape, int64_t* steps, ExpectedDatasets* expect);
// (root, the file errors name, task name, env kwargs) => /data with env_args and total 0
void BeginRobomimic(hid_t root, const std::string& path, const std::string& task,
                    const nlohmann::json& kwargs);
// (a shard's root, the merged file's root, the file errors name) => /data with the shard's
// env_args
void CopyRobomimicData(hid_t from, hid_t to, const std::string& path);
// (file, episodes sorted, total steps) => /data total and the train/valid masks
void WriteRobomimicTotals(hid_t file, const std::vector<int>& episodes, int64_t total_steps);

// minari: /episode_N/{observations[/image, /state], actions, rewards, terminations,
// truncations, infos/{success, diverged}} and data/metadata.json
void WriteMinariEpisode(const EpisodeContext& ctx, hid_t g, const EpisodeData& e);
std::string MinariEpisodeShape(hid_t g, const std::string& group, int index, const RunShape& shape,
                               int64_t* steps, ExpectedDatasets* expect);
// (arm, policy as given) => "armenv/<task>/<policy kind>-v0"
std::string DefaultDatasetId(const ArmModel& arm, const std::string& policy);
// the spaces and the env spec as Minari serialises them (JSON text)
struct MinariSpaces {
  std::string observation_space, action_space, env_spec;
};
// (arm, info (its dataset_id set), env kwargs) => the spaces and env spec
MinariSpaces MakeMinariSpaces(const ArmModel& arm, const DatasetInfo& info,
                              const nlohmann::json& kwargs);
// (info, spaces) => metadata.json's fields but the totals
nlohmann::json MinariMetadata(const DatasetInfo& info, const MinariSpaces& spaces);
// (a shard's dataset directory) => its data/metadata.json; throws std::invalid_argument when it
// cannot be read or is not JSON
nlohmann::json ReadMinariMetadata(const std::string& dir);
// (file, episodes, total steps, dataset directory, the temporary metadata.json, metadata) =>
// the totals in metadata, its numbers and strings as root attributes, metadata.json written
void WriteMinariTotals(hid_t file, size_t episodes, int64_t total_steps, const std::string& out,
                       const std::string& json_path, nlohmann::json metadata);

}  // namespace armenv::sim::internal
