// Rollout datasets in HDF5: one episode at a time, in one of three layouts, and the merge of
// shards (`armenv rollout --format`, `--shard`, `armenv rollout merge`). The layouts are
// documented in docs/datasets.md "Formats"; in short:
//
//   armenv     /episode_NNNNNN/{observations (T+1 x obs), actions, rewards, terminated,
//              truncated, diverged[, images (T+1 x H x W x 3)]}, the run in root attributes
//   robomimic  /data/demo_N/{obs/<field>, next_obs/<field>, actions, rewards, dones, states},
//              /data attributes total and env_args (JSON), /mask/{train,valid}
//   minari     a dataset directory: data/main_data.hdf5 with /episode_N/{observations,
//              actions, rewards, terminations, truncations, infos/...} and data/metadata.json
//              (dataset_id, totals, spaces, env_spec), the same metadata as root attributes
//
// Every layout also carries armenv's root attributes (format, model_hash, config, seed, policy,
// action_mode, observation_fields, joint_names (a JSON array of the actuated joints' names, in
// action order), episodes, shard_index, shard_count) so shards can be checked
// and merged, and digests: each episode group's `digest` attribute is a 64-bit FNV-1a (16 hex
// digits) over its datasets (name, type, shape, values) and attributes, the root's over the
// file's attributes, its other datasets and the episodes' digests, written last (a file without
// it was never finished). Merge and replay refuse what does not match.
//
// Outputs are written to temporaries beside their targets and renamed over them only when
// complete (base/io/output_file.h): a failure leaves the old dataset as it was and no partial
// one; a device or FIFO as the output is refused. Errors are std::runtime_error naming the file
// (HDF5, a full disk) or std::invalid_argument (bad input), each one line.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "env/sim/arm_model.h"

namespace armenv::sim {

enum class DatasetFormat { kArmenv, kRobomimic, kMinari };

const char* DatasetFormatName(DatasetFormat format);
// ("armenv" | "robomimic" | "minari", out) => false for anything else
bool ParseDatasetFormat(const std::string& name, DatasetFormat* format);

// one finished episode of T steps
struct EpisodeData {
  int index = -1;                    // the episode's index in the whole (unsharded) run
  uint64_t seed = 0;                 // its reset seed
  int env = 0;                       // the env of the batch that ran it
  std::vector<double> observations;  // ((T+1) x obs_size) the reset observation, then one a step
  std::vector<double> states;        // ((T+1) x (1+nq+nv)) MuJoCo state: time, qpos, qvel
  std::vector<double> actions;       // (T x nu) in the run's action mode
  std::vector<double> rewards;       // (T)
  std::vector<uint8_t> terminated, truncated, diverged, success;  // (T)
  std::vector<uint8_t> images;  // ((T+1) x height x width x 3) RGB, empty without a camera
  int steps() const { return static_cast<int>(rewards.size()); }
};

// what a dataset file says about its run
struct DatasetInfo {
  DatasetFormat format = DatasetFormat::kArmenv;
  std::string out;  // file (armenv, robomimic) or dataset directory (minari)
  uint64_t seed = 0;
  std::string policy;  // the policy's name as given
  ActionMode action_mode = ActionMode::kTorque;
  std::string model_path, controllers_path;
  int episodes = 0;  // episodes of the whole run (all shards)
  int shard_index = 0, shard_count = 1;
  int image_width = 0, image_height = 0;  // 0 = no images
  int gzip_level = 4;                     // images: deflate level 0..9, -1 = uncompressed
  std::string dataset_id;                 // minari: "" = armenv/<task>/<policy>-v0
};

// image size limits of --camera (either side, pixels) and of the images an episode buffers
inline constexpr int kMaxDatasetImageSide = 1024;
inline constexpr double kMaxImageBufferBytes = 2.0 * (1 << 30);  // all envs' episodes in memory

// (format, out) => the HDF5 file a dataset lives in (minari: out/data/main_data.hdf5)
std::string DatasetHdf5Path(DatasetFormat format, const std::string& out);
// (format, episode index) => its group in the HDF5 file ("/episode_000003", "/data/demo_3",
// "/episode_3")
std::string EpisodeGroup(DatasetFormat format, int index);

class DatasetWriter {
 public:
  // (arm, info) => the file created (minari: the directory and data/ too), root metadata written
  DatasetWriter(std::shared_ptr<const ArmModel> arm, const DatasetInfo& info);
  ~DatasetWriter();
  DatasetWriter(const DatasetWriter&) = delete;
  DatasetWriter& operator=(const DatasetWriter&) = delete;

  // (episode) => its group written
  void Write(const EpisodeData& episode);
  // => totals, masks and metadata.json written, the file flushed and closed
  void Finish();

 private:
  void WriteEpisode(const EpisodeData& episode);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// (output path, shard paths) => one dataset holding every shard's episodes (copied), the root
// metadata of the first shard with shard 0/1 and fresh totals. Throws std::invalid_argument when
// a shard is not a regular file, was never finished or does not match its digests, an episode
// lacks a dataset of its format or has one of the wrong size, the shards are of different runs
// (format, model, config, seed, policy, shard count), a shard is given twice, or the union is
// not every episode 0..E-1 exactly once; OUT is then left as it was.
// Returns the number of episodes merged.
int MergeDatasets(const std::string& out, const std::vector<std::string>& shards);

// (dataset path (any format; minari: its directory), episode index) => its actions (T x nu) and
// the dataset's action mode; throws std::invalid_argument when the path is not a regular file,
// the mode is not position or torque (naming it), the episode is missing or does not match its
// digest
std::vector<double> ReadEpisodeActions(const std::string& path, int episode, int nu,
                                       ActionMode* mode);

// one episode of an armenv-format dataset as `armenv sysid fit` reads it
struct RecordedEpisode {
  std::vector<std::pair<std::string, int>> fields;  // observation fields: name, size, in order
  int obs_size = 0;
  int nu = 0;                        // actions per step
  std::vector<double> observations;  // ((T+1) x obs_size)
  std::vector<double> actions;       // (T x nu)
  std::string config_yaml;           // the run's env config (root attribute `config`)
  std::string action_mode;           // the run's action mode name
  std::string model_path, controllers_path;
  // the actuated joints' names in action order (root attribute joint_names, a JSON array);
  // has_joint_names false for files written before it existed (or an LCM log's, which carries
  // its own)
  std::vector<std::string> joint_names;
  bool has_joint_names = false;
  uint64_t seed = 0;
  int episodes = 0;  // episodes in the file
};

// (armenv-format dataset path, episode index) => that episode's observations and actions and
// the run's attributes; throws std::invalid_argument naming the file when it is not a regular
// file, not HDF5, of another format, lacks the episode, fails its digest or has datasets of the
// wrong shape
RecordedEpisode ReadRecordedEpisode(const std::string& path, int episode);

}  // namespace armenv::sim
