#include "core/map/grid_codec.h"

#include <ATen/ATen.h>

#include "core/base/tensor_check.h"

namespace higs {

QuantizedRows quantize_rows(const torch::Tensor& rows) {
  check_tensor(rows, "quantize_rows: rows", {-1, -1});
  TORCH_CHECK(rows.is_floating_point(), "quantize_rows: rows must be floating, got ", rows.scalar_type());
  const torch::Tensor x = rows.detach().to(torch::kCPU, torch::kFloat64).contiguous();
  QuantizedRows q;
  if (x.size(0) == 0) {
    q.codes = torch::zeros({0, x.size(1)}, torch::kUInt8);
    q.range = torch::zeros({2, x.size(1)}, torch::kFloat32);
    return q;
  }
  TORCH_CHECK(torch::isfinite(x).all().item<bool>(), "quantize_rows: rows hold non-finite values");
  // The range is stored as float32; the codes are computed against the stored
  // values so that decoding reproduces what was rounded here.
  const torch::Tensor lo = std::get<0>(x.min(0)).to(torch::kFloat32);
  const torch::Tensor step = ((std::get<0>(x.max(0)) - lo.to(torch::kFloat64)) / 255.0).to(torch::kFloat32);
  const torch::Tensor lo64 = lo.to(torch::kFloat64), step64 = step.to(torch::kFloat64);
  const torch::Tensor safe = torch::where(step64 > 0, step64, torch::ones_like(step64));
  q.codes = ((x - lo64) / safe).round().clamp(0, 255).to(torch::kUInt8);
  q.range = torch::stack({lo, step});
  return q;
}

torch::Tensor dequantize_rows(const QuantizedRows& q) {
  check_tensor(q.codes, "dequantize_rows: codes", {-1, -1}, torch::kUInt8);
  check_tensor(q.range, "dequantize_rows: range", {2, q.codes.size(1)}, torch::kFloat32);
  const torch::Tensor r = q.range.to(torch::kCPU);
  TORCH_CHECK(torch::isfinite(r).all().item<bool>() && (r[1] >= 0).all().item<bool>(),
              "dequantize_rows: the range holds a non-finite value or a negative step");
  return (r[0].unsqueeze(0).to(torch::kFloat64) +
          q.codes.to(torch::kCPU, torch::kFloat64) * r[1].unsqueeze(0).to(torch::kFloat64))
      .to(torch::kFloat32);
}

torch::Tensor rows_in_vertex_order(const torch::Tensor& index) {
  check_tensor(index, "rows_in_vertex_order: index", {-1, -1, -1}, torch::kInt32);
  const torch::Tensor flat = index.to(torch::kCPU).reshape({-1});
  return flat.masked_select(flat.ge(0)).to(torch::kInt64);
}

torch::Tensor pack_occupancy(const torch::Tensor& index) {
  check_tensor(index, "pack_occupancy: index", {-1, -1, -1}, torch::kInt32);
  const int64_t v = index.numel();
  const int64_t bytes = (v + 7) / 8;
  torch::Tensor bits = torch::zeros({bytes * 8}, torch::kUInt8);
  bits.narrow(0, 0, v).copy_(index.to(torch::kCPU).reshape({-1}).ge(0));
  const torch::Tensor weights = torch::tensor({1, 2, 4, 8, 16, 32, 64, 128}, torch::kInt32);
  return (bits.view({bytes, 8}).to(torch::kInt32) * weights).sum(1).to(torch::kUInt8);
}

torch::Tensor index_from_occupancy(const torch::Tensor& bits, const std::array<int64_t, 3>& resolution) {
  const int64_t v = resolution[0] * resolution[1] * resolution[2];
  check_tensor(bits, "index_from_occupancy: bits", {(v + 7) / 8}, torch::kUInt8);
  const torch::Tensor shifts = torch::arange(8, torch::kInt32);
  const torch::Tensor all = bits.to(torch::kCPU, torch::kInt32).unsqueeze(1).bitwise_right_shift(shifts).bitwise_and(1)
                                .reshape({-1});
  TORCH_CHECK(all.narrow(0, v, all.numel() - v).eq(0).all().item<bool>(),
              "index_from_occupancy: padding bits past the last vertex are set");
  const torch::Tensor occupied = all.narrow(0, 0, v).to(torch::kBool);
  torch::Tensor index = torch::full({v}, -1, torch::kInt32);
  const int64_t rows = occupied.sum().item<int64_t>();
  index.masked_scatter_(occupied, torch::arange(rows, torch::kInt32));
  return index.view({resolution[0], resolution[1], resolution[2]});
}

}  // namespace higs
