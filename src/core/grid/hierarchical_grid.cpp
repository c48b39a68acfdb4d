#include "core/grid/hierarchical_grid.h"

#include "core/grid/grid_allocation.h"
#include "core/grid/grid_query.h"
#include "core/base/tensor_check.h"

namespace higs {
namespace {

bool valid_init_type(const std::string& t) { return t == "zeros" || t == "normal"; }

}  // namespace

std::string grid_level_name(int l, const char* what) { return "level" + std::to_string(l) + "_" + what; }

GridInitConfig GridInitConfig::from_json(const Json& j, const std::string& path) {
  GridInitConfig c;
  ConfigReader r(j, path);
  r.get("type", c.type);
  r.get("std", c.std);
  r.get("grow_type", c.grow_type);
  r.get("grow_std", c.grow_std);
  r.finish();
  c.validate(path);
  return c;
}

Json GridInitConfig::to_json() const {
  return {{"type", type}, {"std", std}, {"grow_type", grow_type}, {"grow_std", grow_std}};
}

void GridInitConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? std::string() : path + ".";
  config_require(valid_init_type(type), p + "type", "must be \"zeros\" or \"normal\"", type);
  config_require(valid_init_type(grow_type), p + "grow_type", "must be \"zeros\" or \"normal\"",
                 grow_type);
  config_require(std::isfinite(std) && std >= 0.0, p + "std", "must be finite and >= 0", std);
  config_require(std::isfinite(grow_std) && grow_std >= 0.0, p + "grow_std",
                 "must be finite and >= 0", grow_std);
}

HierarchicalGridImpl::HierarchicalGridImpl(GridSpec spec, GridInitConfig init, torch::Dtype dtype)
    : spec_(std::move(spec)), init_(std::move(init)) {
  spec_.validate("grid");
  init_.validate("grid.init");
  TORCH_CHECK(dtype == torch::kFloat32 || dtype == torch::kFloat64,
              "HierarchicalGrid: dtype must be float32 or float64, got ", dtype);
  const int L = spec_.num_levels();
  features_.resize(L);
  index_.resize(L);
  enabled_.assign(L, true);
  for (int l = 0; l < L; ++l) {
    const LevelSpec& ls = spec_.levels[l];
    const auto r = spec_.resolution(l);
    torch::Tensor f;
    if (ls.sparse) {
      f = torch::empty({0, ls.feature_dim}, torch::dtype(dtype));
      index_[l] = register_buffer(grid_level_name(l, "index"),
                                  torch::full({r[0], r[1], r[2]}, -1, torch::kInt32));
    } else {
      f = init_rows(spec_.num_vertices(l), ls.feature_dim, init_.type, init_.std).to(dtype);
    }
    features_[l] = register_parameter(grid_level_name(l, "features"), f);
  }
}

torch::Tensor HierarchicalGridImpl::init_rows(int64_t rows, int64_t dim, const std::string& type,
                                              double std) const {
  const auto dtype = features_.empty() || !features_[0].defined() ? torch::kFloat32
                                                                   : features_[0].scalar_type();
  torch::Tensor t = torch::zeros({rows, dim}, torch::dtype(dtype));
  if (type == "normal" && std > 0.0) t.normal_(0.0, std);
  return t;
}

void HierarchicalGridImpl::check_level(int level) const {
  TORCH_CHECK(level >= 0 && level < num_levels(), "HierarchicalGrid: level ", level,
              " out of range [0, ", num_levels(), ")");
}

torch::Tensor HierarchicalGridImpl::query(const torch::Tensor& points) const {
  return grid_query(points, spec_, features_, index_, enabled_);
}

int64_t HierarchicalGridImpl::allocate_near(const torch::Tensor& points, double distance_m) {
  int64_t added = 0;
  for (int l = 0; l < num_levels(); ++l) {
    if (spec_.levels[l].sparse) added += allocate_near(l, points, distance_m);
  }
  return added;
}

int64_t HierarchicalGridImpl::allocate_near(int level, const torch::Tensor& points,
                                            double distance_m) {
  check_level(level);
  TORCH_CHECK(spec_.levels[level].sparse, "HierarchicalGrid::allocate_near: level ", level,
              " is dense");
  torch::Tensor& q = index_[level];
  TORCH_CHECK(q.device().is_cpu(), "HierarchicalGrid::allocate_near: the grid must be on the CPU");
  const torch::Tensor marks = mark_vertices_near(spec_, level, points, distance_m);
  const bool* m = marks.data_ptr<bool>();
  int32_t* qi = q.data_ptr<int32_t>();
  const int64_t old_rows = features_[level].size(0);
  int64_t next = old_rows;
  // Sequential in linear vertex order, so row numbers do not depend on the
  // order of the points or on the thread count.
  const int64_t nv = q.numel();
  for (int64_t i = 0; i < nv; ++i) {
    if (m[i] && qi[i] < 0) qi[i] = static_cast<int32_t>(next++);
  }
  TORCH_CHECK(next < (int64_t{1} << 31), "HierarchicalGrid: level ", level,
              " exceeds 2^31 feature rows");
  const int64_t added = next - old_rows;
  if (added == 0) return 0;
  torch::Tensor& f = features_[level];
  torch::NoGradGuard no_grad;
  torch::Tensor fresh = init_rows(added, f.size(1), init_.grow_type, init_.grow_std)
                            .to(f.options().requires_grad(false));
  f.set_data(torch::cat({f.detach(), fresh}, 0));
  f.mutable_grad() = torch::Tensor();  // the old gradient has the old row count
  return added;
}

void HierarchicalGridImpl::set_level_enabled(int level, bool enabled) {
  check_level(level);
  enabled_[level] = enabled;
}

bool HierarchicalGridImpl::level_enabled(int level) const {
  check_level(level);
  return enabled_[level];
}

void HierarchicalGridImpl::set_level_frozen(int level, bool frozen) {
  check_level(level);
  features_[level].requires_grad_(!frozen);
}

bool HierarchicalGridImpl::level_frozen(int level) const {
  check_level(level);
  return !features_[level].requires_grad();
}

std::vector<LevelMemory> HierarchicalGridImpl::memory_bytes() const {
  std::vector<LevelMemory> out(num_levels());
  for (int l = 0; l < num_levels(); ++l) {
    out[l].feature_rows = features_[l].size(0);
    out[l].feature_bytes = features_[l].numel() * features_[l].element_size();
    if (index_[l].defined()) out[l].index_bytes = index_[l].numel() * index_[l].element_size();
  }
  return out;
}

int64_t HierarchicalGridImpl::total_memory_bytes() const {
  int64_t total = 0;
  for (const auto& m : memory_bytes()) total += m.total_bytes();
  return total;
}

int64_t HierarchicalGridImpl::num_feature_rows(int level) const {
  check_level(level);
  return features_[level].size(0);
}

torch::Tensor HierarchicalGridImpl::level_features(int level) const {
  check_level(level);
  return features_[level];
}

torch::Tensor HierarchicalGridImpl::level_index(int level) const {
  check_level(level);
  return index_[level];
}

void HierarchicalGridImpl::set_level(int level, const torch::Tensor& features,
                                     const torch::Tensor& index) {
  check_level(level);
  const LevelSpec& ls = spec_.levels[level];
  const auto r = spec_.resolution(level);
  const std::string name = "HierarchicalGrid::set_level(" + std::to_string(level) + "): features";
  check_tensor(features, name.c_str(), {ls.sparse ? -1 : spec_.num_vertices(level), ls.feature_dim});
  TORCH_CHECK(features.is_floating_point(), name, " must be floating, got ", features.scalar_type());
  torch::Tensor& f = features_[level];
  torch::NoGradGuard no_grad;
  if (ls.sparse) {
    const std::string iname = "HierarchicalGrid::set_level(" + std::to_string(level) + "): index";
    check_tensor(index, iname.c_str(), {r[0], r[1], r[2]}, torch::kInt32);
    if (index.numel() > 0) {
      const int64_t lo = index.min().item<int64_t>(), hi = index.max().item<int64_t>();
      TORCH_CHECK(lo >= -1 && hi < features.size(0), iname, " values must lie in [-1, ",
                  features.size(0), "), got [", lo, ", ", hi, "]");
    }
    index_[level].set_data(index.detach().to(index_[level].device()).contiguous());
  } else {
    TORCH_CHECK(!index.defined() || index.numel() == 0, "HierarchicalGrid::set_level(", level,
                "): a dense level takes no index tensor");
  }
  f.set_data(features.detach().to(f.options().requires_grad(false)).contiguous());
  f.mutable_grad() = torch::Tensor();
}

void HierarchicalGridImpl::to(torch::Device device, torch::Dtype dtype, bool non_blocking) {
  torch::nn::Module::to(device, non_blocking);  // moves buffers and parameters
  to(dtype, non_blocking);
}

void HierarchicalGridImpl::to(torch::Dtype dtype, bool non_blocking) {
  TORCH_CHECK(dtype == torch::kFloat32 || dtype == torch::kFloat64,
              "HierarchicalGrid::to: dtype must be float32 or float64, got ", dtype);
  torch::NoGradGuard no_grad;
  for (auto& f : features_) f.set_data(f.detach().to(dtype, non_blocking));
}

}  // namespace higs
