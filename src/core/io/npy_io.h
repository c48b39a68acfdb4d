// NumPy .npy files (format versions 1.0-3.0): the array interchange format of
// the Python side (numpy.save / numpy.load), used for point lists and
// per-frame feature files.
#pragma once
#include <torch/types.h>

#include <string>

namespace higs {

// Reads a C-order little-endian array of dtype <f4, <f8, <i4, <i8, |u1, |b1
// into a CPU tensor of the same shape and dtype. Throws higs::Error naming
// the file for any other content.
torch::Tensor read_npy(const std::string& path);

// Writes a CPU tensor (float32, float64, int32, int64, uint8 or bool; any
// shape) as a version 1.0 .npy file, atomically.
void write_npy(const std::string& path, const torch::Tensor& tensor);

}  // namespace higs
