// One SDF mapping run from a dataset to outputs (`higs_infer map`, the demo
// and the mapping benchmark): load the posed frames, map them
// (local_mapper.h), extract the zero level set inside observed space with
// marching cubes, and evaluate against the dataset's ground-truth mesh.
//
// Evaluation region: the ground truth counts for completeness and recall
// only within metrics.region_radius_m (0.1 m) of the back-projected depth
// points of the mapped frames (core/mesh_metrics.h evaluate_mesh_observed),
// so walls no camera saw do not count as missing; accuracy and precision use
// every predicted mesh point.
#pragma once
#include <torch/types.h>

#include <map>
#include <string>
#include <vector>

#include "core/base/config.h"
#include "core/data/dataset.h"
#include "core/mesh/mesh.h"
#include "core/mesh/mesh_metrics.h"
#include "models/fields/sdf_map_io.h"
#include "slam/mapping/local_mapper.h"
#include "models/fields/sdf_map_mesh.h"

namespace higs {

struct SdfMapRunConfig {
  LocalMappingConfig mapping;
  double mesh_voxel_m = 0.02;          // marching-cubes lattice spacing
  int64_t max_frames = 0;              // 0 = every frame
  int64_t frame_stride = 1;            // use every n-th frame
  int64_t eval_observed_points = 300000;  // back-projected depth points that define the region
  MeshMetricsConfig metrics;           // threshold_m = 0.05 (F-score@5cm)

  static SdfMapRunConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

struct SdfMapRunResult {
  SdfMap map;
  TriangleMesh mesh;
  LocalMappingResult mapping;
  // {"time_s", "time_breakdown_s": {load, mapping, meshing, evaluation},
  //  "map_bytes", "frames", "rays", "mapping": {...}, and with a GT mesh
  //  "chamfer_l1_m", "accuracy_m", "completeness_m", "precision", "recall",
  //  "fscore", "fscore_threshold_m"}
  Json metrics;
};

// Runs load + map + mesh + evaluation (when the dataset has a GT mesh).
// encoders: one per grid level, used when mapping.initialisation = "full".
// Joint VL mapping (mapping.vl.semantics "auto" with features in the frames,
// or "on") needs vl_decoder; the map then holds grid "vl" and the metrics
// "vl": the mean cosine similarity of the decoded field at held-out lifted
// points, overall and per category. vl_encoders: one per VL level, used
// when mapping.initialisation = "full". Without mesh_and_evaluate the map
// alone is made (no mesh, no mesh metrics; e.g. to cache training maps).
SdfMapRunResult run_sdf_mapping(const Dataset& dataset, SdfDecoder decoder,
                                const SdfMapRunConfig& config,
                                std::vector<SdfEncoder> encoders = {},
                                VlDecoder vl_decoder = VlDecoder(nullptr),
                                std::vector<VlEncoder> vl_encoders = {},
                                bool mesh_and_evaluate = true);

// Category names of dataset instance ids for the per-category VL metrics:
// the ground-truth objects' categories, and the synthetic world's background
// ids (wall -2, floor -3, ceiling -4).
std::map<int, std::string> instance_category_names(const Dataset& dataset);

}  // namespace higs
