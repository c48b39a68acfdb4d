#include "slam/tracking/point_icp.h"

#include <pcl/features/normal_3d.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>
#include <pcl/search/kdtree.h>

#include <cmath>

#include "core/base/error.h"

namespace higs {
namespace {

pcl::PointCloud<pcl::PointXYZ>::Ptr to_cloud(const Eigen::Matrix3Xf& p, double voxel_m) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->reserve(size_t(p.cols()));
  for (Eigen::Index i = 0; i < p.cols(); ++i) {
    if (p.col(i).allFinite()) cloud->push_back(pcl::PointXYZ(p(0, i), p(1, i), p(2, i)));
  }
  if (voxel_m <= 0) return cloud;
  pcl::PointCloud<pcl::PointXYZ>::Ptr down(new pcl::PointCloud<pcl::PointXYZ>);
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(cloud);
  grid.setLeafSize(float(voxel_m), float(voxel_m), float(voxel_m));
  grid.filter(*down);
  return down;
}

pcl::PointCloud<pcl::PointNormal>::Ptr with_normals(const pcl::PointCloud<pcl::PointXYZ>::Ptr& cloud,
                                                    int neighbours) {
  pcl::PointCloud<pcl::Normal> normals;
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setInputCloud(cloud);
  ne.setSearchMethod(pcl::search::KdTree<pcl::PointXYZ>::Ptr(new pcl::search::KdTree<pcl::PointXYZ>));
  ne.setKSearch(neighbours);
  ne.compute(normals);
  pcl::PointCloud<pcl::PointNormal>::Ptr out(new pcl::PointCloud<pcl::PointNormal>);
  for (size_t i = 0; i < cloud->size(); ++i) {
    const auto& n = normals[i];
    if (!std::isfinite(n.normal_x) || !std::isfinite(n.normal_y) || !std::isfinite(n.normal_z)) continue;
    pcl::PointNormal q;
    q.x = (*cloud)[i].x, q.y = (*cloud)[i].y, q.z = (*cloud)[i].z;
    q.normal_x = n.normal_x, q.normal_y = n.normal_y, q.normal_z = n.normal_z;
    q.curvature = n.curvature;
    out->push_back(q);
  }
  return out;
}

template <class Reg>
IcpResult run_registration(Reg& reg, const IcpConfig& c, const Eigen::Matrix4d& guess) {
  reg.setMaxCorrespondenceDistance(c.max_correspondence_m);
  reg.setMaximumIterations(c.max_iterations);
  reg.setTransformationEpsilon(c.transformation_epsilon);
  typename Reg::PointCloudSource aligned;
  reg.align(aligned, guess.cast<float>());
  IcpResult r;
  r.converged = reg.hasConverged();
  r.T_target_source = reg.getFinalTransformation().template cast<double>();
  r.fitness = reg.getFitnessScore(c.max_correspondence_m);
  return r;
}

}  // namespace

IcpConfig IcpConfig::from_json(const Json& j, const std::string& path) {
  IcpConfig c;
  ConfigReader r(j, path);
  r.get("method", c.method);
  r.get("voxel_m", c.voxel_m);
  r.get("max_correspondence_m", c.max_correspondence_m);
  r.get("max_iterations", c.max_iterations);
  r.get("transformation_epsilon", c.transformation_epsilon);
  r.get("normal_neighbours", c.normal_neighbours);
  r.finish();
  c.validate(path);
  return c;
}

Json IcpConfig::to_json() const {
  return {{"method", method},
          {"voxel_m", voxel_m},
          {"max_correspondence_m", max_correspondence_m},
          {"max_iterations", max_iterations},
          {"transformation_epsilon", transformation_epsilon},
          {"normal_neighbours", normal_neighbours}};
}

void IcpConfig::validate(const std::string& path) const {
  config_require(method == "gicp" || method == "point-to-plane", config_key_path(path, "method"),
                 "must be \"gicp\" or \"point-to-plane\"", method);
  config_require(std::isfinite(voxel_m) && voxel_m >= 0, config_key_path(path, "voxel_m"),
                 "must be >= 0 (0 = no downsampling)", voxel_m);
  config_require(std::isfinite(max_correspondence_m) && max_correspondence_m > 0,
                 config_key_path(path, "max_correspondence_m"), "must be > 0", max_correspondence_m);
  config_require(max_iterations > 0, config_key_path(path, "max_iterations"), "must be > 0",
                 max_iterations);
  config_require(std::isfinite(transformation_epsilon) && transformation_epsilon >= 0,
                 config_key_path(path, "transformation_epsilon"), "must be >= 0", transformation_epsilon);
  config_require(normal_neighbours >= 3, config_key_path(path, "normal_neighbours"), "must be >= 3",
                 normal_neighbours);
}

struct IcpCloud::Impl {
  pcl::PointCloud<pcl::PointXYZ>::Ptr points;
  pcl::PointCloud<pcl::PointNormal>::Ptr with_normals;  // point-to-plane only
};

IcpCloud::IcpCloud() : impl_(std::make_unique<Impl>()) {}
IcpCloud::~IcpCloud() = default;
IcpCloud::IcpCloud(IcpCloud&&) noexcept = default;
IcpCloud& IcpCloud::operator=(IcpCloud&&) noexcept = default;
int IcpCloud::size() const { return impl_->points ? int(impl_->points->size()) : 0; }

IcpCloud prepare_icp_cloud(const Eigen::Matrix3Xf& points, const IcpConfig& c) {
  IcpCloud out;
  out.impl_->points = to_cloud(points, c.voxel_m);
  if (c.method == "point-to-plane" && out.impl_->points->size() >= 10) {
    out.impl_->with_normals = with_normals(out.impl_->points, c.normal_neighbours);
  }
  return out;
}

IcpResult icp_align(const IcpCloud& source, const IcpCloud& target, const Eigen::Matrix4d& guess,
                    const IcpConfig& c) {
  const auto& src = source.impl().points;
  const auto& dst = target.impl().points;
  if (!src || !dst || src->size() < 10 || dst->size() < 10) {
    throw Error("icp: too few points after " + std::to_string(c.voxel_m) + " m downsampling (source " +
                std::to_string(source.size()) + ", target " + std::to_string(target.size()) + ")");
  }
  IcpResult r;
  if (c.method == "gicp") {
    pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> gicp;
    gicp.setCorrespondenceRandomness(c.normal_neighbours);
    gicp.setInputSource(src);
    gicp.setInputTarget(dst);
    r = run_registration(gicp, c, guess);
  } else {
    if (!source.impl().with_normals || !target.impl().with_normals) {
      throw Error("icp: point-to-plane needs clouds prepared with method \"point-to-plane\"");
    }
    pcl::IterativeClosestPointWithNormals<pcl::PointNormal, pcl::PointNormal> icp;
    icp.setInputSource(source.impl().with_normals);
    icp.setInputTarget(target.impl().with_normals);
    r = run_registration(icp, c, guess);
  }
  r.source_points = int(src->size());
  r.target_points = int(dst->size());
  return r;
}

IcpResult icp_align(const Eigen::Matrix3Xf& source, const Eigen::Matrix3Xf& target,
                    const Eigen::Matrix4d& guess, const IcpConfig& c) {
  return icp_align(prepare_icp_cloud(source, c), prepare_icp_cloud(target, c), guess, c);
}

}  // namespace higs
