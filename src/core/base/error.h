// Project exception for config, IO and data errors (tensor contracts use TORCH_CHECK).
#pragma once
#include <stdexcept>
#include <string>

namespace higs {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace higs
