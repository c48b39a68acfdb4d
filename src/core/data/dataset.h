// The one interface every data source implements: the synthetic world (in
// memory or as a folder), TUM RGB-D, ScanNet, Replica, 7-Scenes/3DMatch and
// KITTI-style LiDAR.
#pragma once
#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/sensor/frame.h"
#include "core/mesh/mesh.h"

namespace higs {

struct ObjectBox {
  int instance_id = -1;
  std::string category;
  std::string color;
  Eigen::Vector3d min = Eigen::Vector3d::Zero();  // world frame, axis-aligned
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
};

struct GroundTruth {
  std::vector<Eigen::Matrix4d> T_world_sensor;  // one per frame (may be empty)
  std::optional<TriangleMesh> mesh;
  std::vector<ObjectBox> objects;
};

class Dataset {
 public:
  virtual ~Dataset() = default;
  virtual std::string name() const = 0;
  virtual int64_t size() const = 0;
  virtual SensorKind sensor() const = 0;
  // Throws higs::Error naming the file and the frame on bad input.
  virtual Frame frame(int64_t i) const = 0;
  virtual const GroundTruth* ground_truth() const { return nullptr; }
  // The dataset's own odometry (T_world_sensor per frame, drifting; e.g. the
  // synthetic world's simulated odometry or a folder's odometry.txt), null
  // when the dataset has none. `higs_infer slam --odometry dataset` reads it.
  virtual const std::vector<Eigen::Matrix4d>* odometry() const { return nullptr; }
};

}  // namespace higs
