// TorchScript export of SDF maps, SDF decoders and VL decoders
// (docs/ARCHITECTURE.md): a torch::jit::Module whose parameters and buffers
// are copies of the C++ module's tensors and whose methods are TorchScript
// source compiled with Module::define(). The saved file needs nothing of
// HIGS to run: Python's torch.jit.load or C++'s torch::jit::load give the
// same numbers as SdfField / VlField (to float rounding).
//
// Exported decoders:
//   "HigsSdfDecoder": forward(features: Tensor[N, D]) -> Tensor[N]   Eq. 2, D = sum of d_l
//   "HigsVlDecoder":  forward(features: Tensor[N, 128]) -> Tensor[N, 768] (unnormalised)
//   parameters linear<i>_weight / linear<i>_bias, attribute config (JSON text).
// Exported map ("HigsSdfMap"):
//   forward(points: Tensor[N,3] world) -> Tensor[N]        SDF in metres; NaN
//     outside the grid box or at a NaN / inf point (answers outside knowledge)
//   features(points: Tensor[N,3] world) -> Tensor[N, D]    level features, Eq. 1
//   to_submap(points: Tensor[N,3] world) -> Tensor[N,3]
//   sdf_and_gradient(points) -> (Tensor[N], Tensor[N,3])  needs grad mode on;
//     NaN SDF and zero gradient where forward is NaN; [0,3] gives empty tensors
//   inside(points) -> Tensor[N] bool                       in the grid box
//   observed(points) -> Tensor[N] bool                     observed during mapping
//     (all 8 vertices of the observed grid's cell marked; inside() without one)
//   Points must be [N,3] float32 or float64 (other dtypes raise an error).
//   submodule decoder (as above); buffers R_submap_world [3,3],
//   t_submap_world [3], bounds_min / bounds_max [3] (submap frame); per level
//   l: parameter level<l>_features F_l, buffer level<l>_index Q_l (int32
//   [X,Y,Z], sparse levels; [0] for dense ones), level<l>_voxel and
//   level<l>_last_cell [3]; attributes grid_spec, info (JSON text) and
//   has_vl (bool).
// With has_vl (a map with a VL grid exported with its VL decoder), also
//   vl(points: Tensor[N,3] world) -> Tensor[N, 768]        unit-norm h_vl (Sec. 3.1)
//   vl_features(points: Tensor[N,3] world) -> Tensor[N, 128]  VL grid features, Eq. 1
//   vl_observed(points: Tensor[N,3] world) -> Tensor[N] bool  VlField::observed: on
//     every level all 8 corners of the point's cell allocated (the query's
//     rules: false outside the bounds, cells clamped to the last one)
//   submodule vl_decoder ("HigsVlDecoder"); the VL grid's tensors as the SDF
//   grid's with prefix "vl_" (vl_bounds_min, vl_level<l>_features,
//   vl_level<l>_index, ...; plus vl_bounds_min_f64 / vl_bounds_max_f64) and attribute vl_grid_spec.
//   vl() is vl_decoder(vl_features) / max(|.|, 1e-8): points outside the VL
//   grid or in unallocated cells read zero features, as VlField does.
// Maps of several submaps ("HigsSdfFusedMap") hold one submodule submap<i> per
// submap (the members above, vl_* only where the submap has a VL grid, plus
// inside() and observed()) and fuse them as
// FusedSdfField: forward, features, observed, sdf_and_gradient, attribute
// num_submaps. Their vl_features() takes, per point, the first submap (in map
// order) with a VL grid whose VL cells are allocated there (vl_observed);
// where none is, the first submap with a VL grid (as its VlField would give).
// vl_observed() is true where any submap's is.
// The features follow the fused query's rules (core/grid_query.h): vertex
// i of level l at bounds_min + i * voxel_l, lower cell index floor((x - min)
// / voxel) clamped to [0, res - 2], zero rows outside the bounds, zero
// corners at sparse cells without a feature. Exported parameters do not
// require grad (inference files); call requires_grad_() to fine-tune them.
#pragma once
#include <torch/script.h>

#include <string>

#include "models/decoders/sdf_decoder.h"
#include "models/decoders/vl_decoder.h"
#include "models/fields/sdf_map_io.h"

namespace higs {

// The TorchScript module of a decoder (CPU copies of its weights).
torch::jit::Module make_torchscript_decoder(SdfDecoder& decoder);
torch::jit::Module make_torchscript_vl_decoder(VlDecoder& decoder);
// The TorchScript module of a map; `map.info` is stored as text. With a
// `vl_decoder`, the map's VL grids are exported too (has_vl = True); throws
// higs::Error when the map has no VL grid, when the decoder's input_dim is
// not the VL grids' width, or when module_content_hash(*vl_decoder) is not
// map.vl_decoder_hash (unless allow_other_vl_decoder). Without one, a map
// exports its SDF only (has_vl = False), whether or not it has VL grids.
torch::jit::Module make_torchscript_map(const SdfMap& map, VlDecoder vl_decoder = VlDecoder(nullptr),
                                        bool allow_other_vl_decoder = false);

// Build and save (module.save, written to a temporary file and renamed).
// Throws higs::Error naming the output file.
void export_sdf_decoder(SdfDecoder& decoder, const std::string& path);
void export_vl_decoder(VlDecoder& decoder, const std::string& path);
void export_sdf_map(const SdfMap& map, const std::string& path, VlDecoder vl_decoder = VlDecoder(nullptr),
                    bool allow_other_vl_decoder = false);

}  // namespace higs
