// Image files <-> tensors: 16-bit PNG depth, 8-bit colour (PNG/JPG) and
// 16-bit PNG instance masks. Every error names the file.
#pragma once
#include <torch/types.h>

#include <cstdint>
#include <string>

namespace higs {

// Depth PNG scale factors (stored value = depth_m * scale).
constexpr double kDepthScaleMm = 1000.0;      // ScanNet, 7-Scenes, 3DMatch, synthetic folder
constexpr double kDepthScaleTum = 5000.0;     // TUM RGB-D
constexpr double kDepthScaleReplica = 6553.5; // Replica as rendered by NICE-SLAM

// Instance PNGs store id + offset in 16 bits, so ids in [-offset, 65535 - offset]
// survive; the default keeps the synthetic background ids -1..-4 (and up to -16).
constexpr int kInstancePngOffset = 16;

// Reads a single-channel 16-bit PNG -> depth [H,W] float32 metres (value / scale),
// 0 = invalid. A stored value equal to `invalid_value` (e.g. 65535 in 7-Scenes)
// also becomes 0; pass -1 to disable. Throws when the file is missing or
// unreadable, not 16-bit, not single-channel, or (expect_* > 0) of another size.
torch::Tensor read_depth_png(const std::string& path, double scale, int invalid_value = -1,
                             int expect_width = 0, int expect_height = 0);

// depth: [H,W] float32 metres, 0 or non-finite = invalid -> 16-bit PNG of
// round(depth * scale). Values that do not fit 16 bits are written as 0
// (invalid) rather than clamped to a wrong distance. Written atomically.
void write_depth_png(const std::string& path, const torch::Tensor& depth, double scale);

// Reads an 8-bit colour image (PNG, JPG, ...) -> rgb [H,W,3] uint8 in RGB order
// (OpenCV decodes BGR; we swap). Grey images are replicated to 3 channels,
// an alpha channel is dropped. Throws on missing/unreadable files, a bit depth
// other than 8 or (expect_* > 0) another size.
torch::Tensor read_rgb(const std::string& path, int expect_width = 0, int expect_height = 0);

// rgb: [H,W,3] uint8 RGB -> image file; the format follows the extension
// (.png lossless, .jpg quality 95). Written atomically.
void write_rgb(const std::string& path, const torch::Tensor& rgb);

// Reads a 16-bit (or 8-bit) single-channel PNG -> instance [H,W] int32 = value - offset.
torch::Tensor read_instance_png(const std::string& path, int offset = kInstancePngOffset,
                                int expect_width = 0, int expect_height = 0);

// instance: [H,W] int32 -> 16-bit PNG of id + offset. Throws naming the file
// when an id falls outside [-offset, 65535 - offset].
void write_instance_png(const std::string& path, const torch::Tensor& instance,
                        int offset = kInstancePngOffset);

// Resizes rgb [H,W,3] uint8 to [height,width,3] (area averaging when shrinking,
// bilinear when enlarging), e.g. ScanNet colour onto the depth grid.
torch::Tensor resize_rgb(const torch::Tensor& rgb, int width, int height);

}  // namespace higs
