// Data-parallel training on LibTorch's c10d engine with the Gloo backend
// (CPU; the same calls run NCCL on GPUs). The usual variables pick the
// process's place:
//   WORLD_SIZE  number of processes (unset or 1: a single process, no engine)
//   RANK        this process, 0 .. WORLD_SIZE-1 (rank 0 writes files)
//   MASTER_ADDR host of rank 0's TCP store (default 127.0.0.1)
//   MASTER_PORT its port (default 29500)
// Rendezvous runs through c10d's TCPStore: rank 0 serves it, the others
// connect; Gloo then connects every pair. Across machines every process
// sets the same MASTER_ADDR / MASTER_PORT (rank 0's address, reachable from
// all), its own RANK, and GLOO_SOCKET_IFNAME if the hostname does not
// resolve to the interface the machines share.
#pragma once
#include <torch/types.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

namespace higs {

class DistributedContext {
 public:
  DistributedContext();  // a single process
  ~DistributedContext();
  DistributedContext(DistributedContext&&) noexcept;
  DistributedContext& operator=(DistributedContext&&) noexcept;

  // Reads the variables above; joins the process group when WORLD_SIZE > 1
  // (waits up to `timeout` for the others). Throws higs::Error naming the
  // variable for bad values, and for a failed rendezvous.
  static DistributedContext from_environment(std::chrono::seconds timeout = std::chrono::seconds(300));

  int rank() const { return rank_; }
  int world_size() const { return world_size_; }
  bool primary() const { return rank_ == 0; }
  bool distributed() const { return world_size_ > 1; }

  // Sums the tensors over all processes, in place (one flattened buffer per
  // call). No-op for a single process. Tensors: CPU, one floating dtype.
  void all_reduce_sum(const std::vector<torch::Tensor>& tensors) const;
  // Sums every parameter's gradient over the processes (a missing gradient
  // counts as zeros and is created).
  void all_reduce_gradients(const std::vector<torch::Tensor>& parameters) const;
  // Averages the tensors (e.g. BatchNorm running statistics) in place.
  void all_reduce_mean(const std::vector<torch::Tensor>& tensors) const;
  // Copies rank 0's values into every process's tensors (start of training).
  void broadcast_from_primary(const std::vector<torch::Tensor>& tensors) const;
  void barrier() const;

 private:
  struct Group;
  int rank_ = 0, world_size_ = 1;
  std::unique_ptr<Group> group_;
};

}  // namespace higs
