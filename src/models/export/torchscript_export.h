// TorchScript export of SDF maps and SDF decoders (docs/ARCHITECTURE.md): a
// torch::jit::Module whose parameters and buffers are copies of the C++
// module's tensors and whose methods are TorchScript source compiled with
// Module::define(). The saved file needs nothing of HIGS to run: Python's
// torch.jit.load or C++'s torch::jit::load give the same numbers as
// SdfField (to float rounding).
//
// Exported decoder ("HigsSdfDecoder"):
//   forward(features: Tensor[N, D]) -> Tensor[N]          Eq. 2, D = sum of d_l
//   parameters linear<i>_weight / linear<i>_bias, attribute config (JSON text).
// Exported map ("HigsSdfMap"):
//   forward(points: Tensor[N,3] world) -> Tensor[N]        SDF in metres
//   features(points: Tensor[N,3] world) -> Tensor[N, D]    level features, Eq. 1
//   to_submap(points: Tensor[N,3] world) -> Tensor[N,3]
//   sdf_and_gradient(points) -> (Tensor[N], Tensor[N,3])  needs grad mode on
//   submodule decoder (as above); buffers R_submap_world [3,3],
//   t_submap_world [3], bounds_min / bounds_max [3] (submap frame); per level
//   l: parameter level<l>_features F_l, buffer level<l>_index Q_l (int32
//   [X,Y,Z], sparse levels; [0] for dense ones), level<l>_voxel and
//   level<l>_last_cell [3]; attributes grid_spec and info (JSON text).
// The features follow the fused query's rules (core/grid_query.h): vertex
// i of level l at bounds_min + i * voxel_l, lower cell index floor((x - min)
// / voxel) clamped to [0, res - 2], zero rows outside the bounds, zero
// corners at sparse cells without a feature. Exported parameters do not
// require grad (inference files); call requires_grad_() to fine-tune them.
#pragma once
#include <torch/script.h>

#include <string>

#include "models/decoders/sdf_decoder.h"
#include "models/fields/sdf_map_io.h"

namespace higs {

// The TorchScript module of a decoder (CPU copies of its weights).
torch::jit::Module make_torchscript_decoder(SdfDecoder& decoder);
// The TorchScript module of a map; `map.info` is stored as text.
torch::jit::Module make_torchscript_map(const SdfMap& map);

// Build and save (module.save, written to a temporary file and renamed).
// Throws higs::Error naming the output file.
void export_sdf_decoder(SdfDecoder& decoder, const std::string& path);
void export_sdf_map(const SdfMap& map, const std::string& path);

}  // namespace higs
