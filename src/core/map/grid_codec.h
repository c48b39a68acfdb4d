// Compact storage of one grid level (the .higs "compact" storage,
// core/map/map_file.h): features as 8-bit codes with a per-column affine
// range, a sparse level's lookup tensor Q_l as one occupancy bit per lattice
// vertex with the feature rows stored in vertex order. A float32 map spends
// 4 bytes per feature value and 4 per lattice vertex (dense Q_l); compact
// spends 1 and 1/8.
#pragma once
#include <torch/types.h>

#include <array>

namespace higs {

// Per-column 8-bit codes of a feature matrix: x = lo + code * step.
struct QuantizedRows {
  torch::Tensor codes;  // uint8 [N,d]
  torch::Tensor range;  // float32 [2,d]: row 0 lo (the column's minimum), row 1 step ((max - lo) / 255)
};

// rows: [N,d] floating, finite. |dequantize_rows(q) - rows| <= step / 2 per
// column (round to nearest); a constant column has step 0 and decodes exactly.
QuantizedRows quantize_rows(const torch::Tensor& rows);

// -> float32 [N,d]. Checks the shapes and that every step is finite and >= 0.
torch::Tensor dequantize_rows(const QuantizedRows& q);

// The rows of F_l in the row-major order of their vertices in Q_l.
// index: [X,Y,Z] int32, -1 = none -> int64 [number of vertices with a row].
torch::Tensor rows_in_vertex_order(const torch::Tensor& index);

// index: [X,Y,Z] int32 -> uint8 [ceil(X*Y*Z / 8)]: bit (v % 8) of byte v / 8 is
// set where vertex v (row-major) has a row.
torch::Tensor pack_occupancy(const torch::Tensor& index);

// The lookup tensor of rows stored in vertex order: [X,Y,Z] int32 holding
// 0, 1, ... at the set bits in row-major order and -1 elsewhere. bits: uint8
// [ceil(X*Y*Z / 8)] (pack_occupancy); trailing padding bits must be 0.
torch::Tensor index_from_occupancy(const torch::Tensor& bits, const std::array<int64_t, 3>& resolution);

}  // namespace higs
