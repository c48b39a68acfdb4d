// The front of an anchor box, for "left of" / "right of". Those relations
// name the side of an oriented object as someone facing it sees it (Sr3D's
// convention, and the synthetic generator's: right = the front turned 90
// degrees counter-clockwise about +z). A box has no front, but the map's
// surface points in and around it have two cues:
//   back:  furniture with a back (chair backrest, sofa back, headboard) is
//          tallest there: the xy centroid of the points in the box's top
//          quarter lies off the box centre, towards the back;
//   wall:  furniture stands with its back to a wall: a dense layer of
//          surface points just behind one vertical face of the box, rising
//          above the box's top.
// The back cue is tried first (it also orients free-standing chairs), then
// the wall.
#pragma once
#include <torch/types.h>

#include <Eigen/Core>

namespace higs {

struct BoxExtent;

// points: [N,3] float32 surface points (world, z up; e.g. mesh vertices at
// 5 cm). box: the anchor's box. -> the unit xy direction the object faces,
// or zero when neither cue decides.
Eigen::Vector2d anchor_front(const torch::Tensor& points, const BoxExtent& box);

}  // namespace higs
