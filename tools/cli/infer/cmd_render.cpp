// higs_infer render: a PNG picture of a mesh (PLY) from a default view
// (top, oblique) or a given camera pose, through the software rasteriser.
#include <spdlog/spdlog.h>

#include <chrono>
#include <memory>

#include "cli/common/app.h"
#include "core/base/output_paths.h"
#include "core/io/image_write.h"
#include "core/viz/mesh_render.h"
#include "cli/common/sdf_map_input.h"
#include "core/io/ply_io.h"
#include "models/fields/sdf_map_mesh.h"

namespace higs::cli {
namespace {

struct RenderOptions {
  std::string mesh;
  SdfMapInput map_input;  // --map instead of --mesh: meshed first (the one mesher)
  double map_voxel_m = 0.02;
  std::string out;
  std::string view = "oblique";
  int width = 0;
  int height = 0;
  double hfov_deg = 0;
  bool two_sided = false;
};

constexpr const char* kPosePrefix = "pose:";

void run_render(const AppState& state, const RenderOptions& o) {
  const Json doc = resolve_config(state.opts, {"render"});
  MeshRenderConfig config = MeshRenderConfig::from_json(doc.value("render", Json::object()), "render");
  if (o.width > 0) config.width = o.width;  // flags win over the config file
  if (o.height > 0) config.height = o.height;
  if (o.hfov_deg > 0) config.hfov_deg = o.hfov_deg;
  if (o.two_sided) config.cull_back_faces = false;
  config.validate("render");

  if (o.mesh.empty() == o.map_input.map.empty()) throw Error("render: give exactly one of --mesh and --map");
  require_output_file("--out", o.out, {{"--mesh", o.mesh}, {"--map", o.map_input.map},
                                      {"--decoder", o.map_input.decoder}});
  TriangleMesh mesh;
  if (!o.mesh.empty()) {
    mesh = read_ply(o.mesh);
  } else {
    // A map (one or several submaps): its fused field meshed as `mesh` does.
    MarchingCubesConfig mc;
    mc.voxel_size_m = o.map_voxel_m;
    mesh = extract_sdf_map_mesh(o.map_input.load(), mc);
  }
  const std::string what = o.mesh.empty() ? o.map_input.map : o.mesh;
  if (mesh.num_faces() == 0) throw Error("render: '" + what + "' has no faces");
  const PinholeCamera cam = config.camera();
  Eigen::Matrix4d T_world_cam;
  if (o.view == "top") {
    T_world_cam = default_mesh_view(mesh, cam, MeshView::kTop);
  } else if (o.view == "oblique") {
    T_world_cam = default_mesh_view(mesh, cam, MeshView::kOblique);
  } else if (o.view.rfind(kPosePrefix, 0) == 0) {
    T_world_cam = parse_pose_string(o.view.substr(std::string(kPosePrefix).size()));
  } else {
    throw Error("render: --view must be top, oblique or pose:\"tx ty tz qx qy qz qw\" (got '" +
                o.view + "')");
  }
  const auto t0 = std::chrono::steady_clock::now();
  const MeshRender r = render_mesh(mesh, cam, T_world_cam, config);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  write_image(o.out, r.image);
  write_effective_config(o.out, Json{{"render", config.to_json()}, {"view", o.view}});
  spdlog::info("render: {} faces at {}x{} in {:.3f} s -> '{}'", mesh.num_faces(), config.width,
               config.height, s, o.out);
}

}  // namespace

void add_render_command(CLI::App& app, AppState& state) {
  auto o = std::make_shared<RenderOptions>();
  CLI::App* cmd = app.add_subcommand("render", "Render a PLY mesh (or a map, meshed first) to a PNG picture");
  cmd->add_option("--mesh", o->mesh, "Input mesh (PLY)");
  o->map_input.add_options(cmd, false);
  cmd->add_option("--map-voxel", o->map_voxel_m, "Marching-cubes spacing for --map (m)")
      ->check(kPositive)
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Output picture (.png or .jpg)")->required();
  cmd->add_option("--view", o->view,
                  "top | oblique | pose:\"tx ty tz qx qy qz qw\" (T_world_cam, OpenCV camera)")
      ->capture_default_str();
  cmd->add_option("--width", o->width, "Image width (default: config render.width, 640)")
      ->check(kPositive);
  cmd->add_option("--height", o->height, "Image height (default: config render.height, 480)")
      ->check(kPositive);
  cmd->add_option("--hfov", o->hfov_deg, "Horizontal field of view in degrees (default 60)")
      ->check(kPositive);
  cmd->add_flag("--two-sided", o->two_sided,
                "Draw faces seen from behind too (default: culled, which opens rooms up)");
  cmd->callback([&state, o] { state.action = [&state, o] { run_render(state, *o); }; });
}

}  // namespace higs::cli
