#include "train/common/distributed.h"

#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <cstdlib>

#include "core/base/error.h"

namespace higs {
namespace {

std::string env_or(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : fallback;
}

int64_t env_integer(const char* name, int64_t fallback, int64_t lo, int64_t hi) {
  const std::string v = env_or(name, "");
  if (v.empty()) return fallback;
  char* end = nullptr;
  const long long x = std::strtoll(v.c_str(), &end, 10);
  if (end == v.c_str() || *end != '\0' || x < lo || x > hi) {
    throw Error(std::string(name) + "='" + v + "': expected an integer in [" + std::to_string(lo) + ", " +
                std::to_string(hi) + "]");
  }
  return x;
}

// Concatenates the tensors, runs `op` on the buffer, scatters it back.
template <class Op>
void through_flat_buffer(const std::vector<torch::Tensor>& tensors, Op op) {
  if (tensors.empty()) return;
  std::vector<torch::Tensor> flat;
  for (const auto& t : tensors) {
    TORCH_CHECK(t.device().is_cpu(), "DistributedContext: tensors must be on the CPU");
    flat.push_back(t.detach().reshape({-1}).to(torch::kFloat64));
  }
  torch::Tensor buffer = torch::cat(flat);
  op(buffer);
  int64_t offset = 0;
  for (const auto& t : tensors) {
    const int64_t n = t.numel();
    torch::NoGradGuard no_grad;
    t.copy_(buffer.slice(0, offset, offset + n).view(t.sizes()));
    offset += n;
  }
}

}  // namespace

struct DistributedContext::Group {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> pg;
};

DistributedContext::DistributedContext() = default;
DistributedContext::~DistributedContext() = default;
DistributedContext::DistributedContext(DistributedContext&&) noexcept = default;
DistributedContext& DistributedContext::operator=(DistributedContext&&) noexcept = default;

DistributedContext DistributedContext::from_environment(std::chrono::seconds timeout) {
  DistributedContext d;
  d.world_size_ = int(env_integer("WORLD_SIZE", 1, 1, 4096));
  d.rank_ = int(env_integer("RANK", 0, 0, d.world_size_ - 1));
  if (d.world_size_ == 1) return d;
  const std::string host = env_or("MASTER_ADDR", "127.0.0.1");
  const auto port = static_cast<std::uint16_t>(env_integer("MASTER_PORT", 29500, 1, 65535));
  try {
    c10d::TCPStoreOptions so;
    so.port = port;
    so.isServer = d.rank_ == 0;
    so.numWorkers = size_t(d.world_size_);
    so.waitWorkers = true;
    so.timeout = timeout;
    auto group = std::make_unique<Group>();
    group->store = c10::make_intrusive<c10d::TCPStore>(host, so);
    auto options = c10d::ProcessGroupGloo::Options::create(timeout);
    // The interface named by GLOO_SOCKET_IFNAME, else the one of rank 0's
    // address when it is loopback (single machine), else the hostname's.
    const std::string ifname = env_or("GLOO_SOCKET_IFNAME", "");
    if (!ifname.empty()) {
      options->devices.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(ifname));
    } else if (host == "127.0.0.1" || host == "localhost") {
      options->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
    } else {
      options->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
    }
    options->threads = 2;
    group->pg = c10::make_intrusive<c10d::ProcessGroupGloo>(group->store, d.rank_, d.world_size_, options);
    d.group_ = std::move(group);
  } catch (const std::exception& e) {
    throw Error("distributed training: rank " + std::to_string(d.rank_) + " of " + std::to_string(d.world_size_) +
                " could not join the group at " + host + ":" + std::to_string(port) + " (" + e.what() + ")");
  }
  return d;
}

void DistributedContext::all_reduce_sum(const std::vector<torch::Tensor>& tensors) const {
  if (!group_) return;
  through_flat_buffer(tensors, [&](torch::Tensor& buffer) {
    std::vector<torch::Tensor> io{buffer};
    group_->pg->allreduce(io)->wait();
  });
}

void DistributedContext::all_reduce_gradients(const std::vector<torch::Tensor>& parameters) const {
  if (!group_) return;
  std::vector<torch::Tensor> grads;
  for (const auto& p : parameters) {
    if (!p.requires_grad()) continue;
    if (!p.grad().defined()) p.mutable_grad() = torch::zeros_like(p);
    grads.push_back(p.grad());
  }
  all_reduce_sum(grads);
}

void DistributedContext::all_reduce_mean(const std::vector<torch::Tensor>& tensors) const {
  if (!group_) return;
  through_flat_buffer(tensors, [&](torch::Tensor& buffer) {
    std::vector<torch::Tensor> io{buffer};
    group_->pg->allreduce(io)->wait();
    buffer.div_(double(world_size_));
  });
}

void DistributedContext::broadcast_from_primary(const std::vector<torch::Tensor>& tensors) const {
  if (!group_) return;
  through_flat_buffer(tensors, [&](torch::Tensor& buffer) {
    std::vector<torch::Tensor> io{buffer};
    c10d::BroadcastOptions o;
    o.rootRank = 0;
    group_->pg->broadcast(io, o)->wait();
  });
}

void DistributedContext::barrier() const {
  if (group_) group_->pg->barrier()->wait();
}

}  // namespace higs
