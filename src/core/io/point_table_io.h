// Point lists in and tables of per-point values out, in the formats users
// hand to and take from other tools, picked by the file extension:
//   .ply          vertices of a PLY point cloud or mesh (core/ply_io.h)
//   .npy          NumPy float32/float64 array [N,3] (core/npy_io.h)
//   anything else text, one point per line "x y z" separated by spaces, tabs
//                 or commas; blank lines and lines starting with '#' are
//                 skipped, and so is a first line that is not numeric (a
//                 CSV header); extra columns after z are ignored.
#pragma once
#include <torch/types.h>

#include <string>
#include <vector>

namespace higs {

// Returns points [N,3] float32 (CPU). Throws higs::Error naming the file and
// line for malformed input.
torch::Tensor read_points_file(const std::string& path);

// rows: [N,K] floating, one named column each. Writes by extension:
//   .npy  float32 array [N,K] (the column order as given),
//   .csv  comma-separated with a header row of the column names,
//   other whitespace-separated with a "# name name ..." first line.
// Text values use 9 significant digits (float32 round trip). Atomic write.
void write_table_file(const std::string& path, const torch::Tensor& rows,
                      const std::vector<std::string>& columns);

}  // namespace higs
