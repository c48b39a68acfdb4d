// Training of the SDF-guided grounding network (Sec. 3.3.1, App. B.3 of the
// paper) on the synthetic world's referring expressions: rooms of the
// training seeds (default 3000..3119, about a third of which hold referring
// expressions; those whose generator split is "train" train, "val" ones are
// evaluated at the end, "test" ones are left to the benchmark), each mapped
// once and cached
// (grounding_rooms.h). One item = up to utterances_per_item utterances of one
// room decoded together after one pass of the scene encoder; one optimiser
// step = items_per_step items (the mean of their losses), split over the
// processes of a data-parallel run (train/common/distributed.h; gradients
// summed by all-reduce, so N processes step exactly as one process over the
// same items). Adam; gradient-norm clipping; stochastic weight averaging
// (Izmailov et al. 2018) over the weights after each of the last swa_epochs
// epochs, then BatchNorm statistics recomputed for the averaged weights
// (App. B.3 averages the last 10 of 20 epochs). The item order of epoch e is
// drawn from seed and e alone, so a resumed run repeats the loss curve of an
// uninterrupted one.
#pragma once
#include <string>
#include <vector>

#include "core/base/config.h"
#include "models/grounding/grounding_loss.h"
#include "models/grounding/grounding_net.h"
#include "slam/mapping/sdf_map_run.h"
#include "train/common/distributed.h"
#include "train/common/training_rooms.h"
#include "train/grounding/grounding_eval.h"
#include "train/grounding/grounding_rooms.h"

namespace higs {

struct GroundingTrainingConfig : TrainingRoomsConfig {
  GroundingNetConfig net = GroundingNetConfig::cpu();  // vocabulary: built from the training utterances
  GroundingLossConfig loss;
  SdfMapRunConfig mapping;  // how each room is mapped (once; cached)
  // The rooms' input: their maps, or ("cloud") their raw lifted clouds,
  // which have no SDF features (net.use_sdf must be false) and carry the
  // lifted features themselves (no VL decoding; net.vl_dim = their width).
  GroundingRoomInput input;
  int epochs = 15;
  double learning_rate = 1e-3;
  int utterances_per_item = 8;
  int items_per_step = 2;
  // Utterances of a room per epoch, a fresh random subset each epoch (a room
  // has ~100-200, mostly the same objects and relations; 0 = all).
  int max_utterances_per_room = 32;
  // Leave out of the gradient steps the utterances whose target has no
  // vertex of the map in its cell: the trajectory never saw it, so neither
  // mask nor box has anything to land on (about a sixth of the test and
  // validation utterances, all in large rooms). The evaluations keep them.
  bool skip_unseen_targets = true;
  int swa_epochs = 5;  // 0 = the last weights
  double grad_clip_norm = 1.0;  // 0 = no clipping
  int checkpoint_every = 1;     // epochs; 0 = only at the end
  uint64_t seed = 0;
  int64_t object_points = 100000;  // surface samples per room for the vertex masks

  GroundingTrainingConfig();  // rooms 3000..3119, 60 frames at 320 x 240
  static GroundingTrainingConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

struct GroundingTrainingResult {
  GroundingNet net{nullptr};  // eval mode (the SWA weights when swa_epochs > 0)
  struct Epoch {
    double total = 0, token = 0, l1 = 0, giou = 0, mask_bce = 0, mask_dice = 0;
    double selection = 0;  // selection BCE + dice (unweighted), 0 without query selection
    Json to_json() const;
  };
  std::vector<Epoch> history;
  GroundingEvaluation validation;  // on the "val" rooms (empty when none)
  GroundingEvaluation training;    // on the training rooms
  int epochs_done = 0, resumed_from_epoch = 0;
  int train_rooms = 0, val_rooms = 0, utterances = 0;
  int unseen_target_utterances = 0;  // of the training rooms' utterances, target without a map vertex
  double data_time_s = 0, train_time_s = 0;
};

// Builds, trains and returns the network. cache_dir: where the rooms' maps
// live ("" = map every run). checkpoint_path ("" = none): written by rank 0
// every checkpoint_every epochs and at the end; resume continues from it
// (higs::Error when missing or made for another config). `engine`: a
// single-process context or one from DistributedContext::from_environment.
// `initial` (fine-tuning; not with resume): the network starts from its
// weights, with its config and vocabulary (config.net is not read), and a
// fresh optimiser; e.g. a shipped network adapted to maps of a new decoder.
GroundingTrainingResult train_grounding(const GroundingTrainingConfig& config, const RoomMappers& mappers,
                                        const std::string& cache_dir, const std::string& checkpoint_path,
                                        bool resume, const DistributedContext& engine,
                                        GroundingNet initial = nullptr);

// Whether each utterance's target has a vertex of the room's map in its
// cell (its vertex mask is not empty): false when the trajectory never saw it.
std::vector<bool> targets_seen(const GroundingRoom& room);

// Items: (room index, utterance indices).
using GroundingItems = std::vector<std::pair<size_t, std::vector<size_t>>>;

// The items of epoch `epoch`, from (seed, epoch) alone: each training
// room's utterances shuffled, the first per_room of them (0 = all) that
// `usable` keeps (usable[room][utterance]; empty = every one) cut into
// items of per_item, then the items shuffled.
GroundingItems epoch_items(const std::vector<GroundingRoom>& rooms, const std::vector<size_t>& train, int per_item,
                           int per_room, uint64_t seed, int epoch, const std::vector<std::vector<bool>>& usable = {});

// The training step on fixed items, exposed for the data-parallel test: the
// mean loss of `items` (room index, utterance indices) of which this process
// handles those with index % world_size == rank (each item reads a random
// subset of its room's vertices, drawn from step_seed and the item's index);
// gradients summed over the processes; one optimiser step. Returns the mean
// total loss over all items.
double grounding_training_step(GroundingNet& net, torch::optim::Optimizer& optimizer,
                               const std::vector<GroundingRoom>& rooms,
                               const std::vector<std::pair<size_t, std::vector<size_t>>>& items,
                               const GroundingTrainingConfig& config, const DistributedContext& engine,
                               uint64_t step_seed, GroundingLossTerms* terms = nullptr);

}  // namespace higs
