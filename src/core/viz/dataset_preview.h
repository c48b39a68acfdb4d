// A PNG strip for eyeballing a dataset: one column per chosen frame, rows =
// colourised depth, colour, instance ids (each id its own colour).
#pragma once
#include <torch/types.h>

#include <string>
#include <vector>

#include "core/data/dataset.h"

namespace higs {

// depth: [H,W] float32 m, 0 = invalid -> [H,W,3] uint8 (turbo colour map over
// [min_m, max_m]; max_m <= 0 = the 99th percentile of valid depth; invalid black).
torch::Tensor colorize_depth(const torch::Tensor& depth, double min_m = 0.0, double max_m = 0.0);

// instance: [H,W] int32 -> [H,W,3] uint8, a fixed pseudo-random colour per id, -1 black.
torch::Tensor colorize_instance(const torch::Tensor& instance);

// frames: RGB-D frames of one size -> [3H, n W, 3] uint8 (rows depth / rgb /
// instance; missing rgb or instance rows are grey).
torch::Tensor preview_strip(const std::vector<Frame>& frames);

// Loads `count` frames spread over the dataset and writes their strip to `path`.
void write_preview_png(const Dataset& ds, const std::string& path, int count = 4);

}  // namespace higs
