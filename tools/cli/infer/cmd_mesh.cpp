// higs_infer mesh: marching cubes over an SDF map, limited to observed space.
#include <spdlog/spdlog.h>

#include <memory>

#include "cli/common/app.h"
#include "core/base/output_paths.h"
#include "cli/common/sdf_map_input.h"
#include "core/io/ply_io.h"
#include "cli/common/weights.h"
#include "models/decoders/vl_decoder.h"
#include "models/fields/sdf_map_mesh.h"

namespace higs::cli {
namespace {

// The command's default lattice spacing (2 cm, the mapping outputs' default).
constexpr double kDefaultMeshVoxelM = 0.02;

struct MeshOptions {
  SdfMapInput input;
  std::string out;
  double voxel_m = kDefaultMeshVoxelM;
  std::string color = "none";  // "none" or "vl-pca"
  std::string vl_decoder;      // "" = weights/vl_decoder.pt
};

void run_mesh(const AppState& state, const MeshOptions& o, bool voxel_set) {
  const Json doc = resolve_config(state.opts, {"mesh"});
  Json section = doc.value("mesh", Json::object());
  if (!section.contains("voxel_size_m")) section["voxel_size_m"] = kDefaultMeshVoxelM;
  MarchingCubesConfig config = MarchingCubesConfig::from_json(section, "mesh");
  if (voxel_set) config.voxel_size_m = o.voxel_m;  // flags win over the config file
  config.validate("mesh");

  require_output_file("--out", o.out, {{"--map", o.input.map}, {"--decoder", o.input.decoder},
                                      {"--vl-decoder", o.vl_decoder}});
  const SdfMap map = o.input.load();
  VlField vl{nullptr};
  if (o.color == "vl-pca") {  // check the VL field before the (long) meshing
    const std::string vl_path = o.vl_decoder.empty() ? default_weights_path("vl_decoder.pt") : o.vl_decoder;
    vl = sdf_map_vl_field(map, load_vl_decoder(vl_path), o.input.map, 0, o.input.allow_other_decoder);
    vl->eval();
  }
  TriangleMesh mesh = extract_sdf_map_mesh(map, config);
  if (vl && mesh.num_vertices() > 0) mesh.colors = vl_pca_colors(vl, mesh.vertices);
  write_ply(o.out, mesh);
  write_effective_config(o.out, Json{{"mesh", config.to_json()}, {"input", o.input.to_json()}, {"color", o.color}});
  spdlog::info("mesh: {} vertices, {} faces at {} m -> '{}'", mesh.num_vertices(),
               mesh.num_faces(), config.voxel_size_m, o.out);
}

}  // namespace

void add_mesh_command(CLI::App& app, AppState& state) {
  auto o = std::make_shared<MeshOptions>();
  CLI::App* cmd = app.add_subcommand(
      "mesh", "Extract the zero level set of an SDF map as a PLY mesh (marching cubes)");
  cmd->footer(
      "The lattice spans the SDF grid's bounds (submap frame); only cells of the observed grid\n"
      "that are observed and near the surface are meshed, the same mesher `map` uses, so the\n"
      "mesh equals the one `map` wrote at the same spacing; vertices are in the world frame.\n"
      "Config section \"mesh\": voxel_size_m, chunk_vertices, iso, compute_normals.\n"
      "The effective settings go to OUT.config.json.");
  o->input.add_options(cmd, true);
  cmd->add_option("--out", o->out, "Output mesh (.ply)")->required();
  cmd->add_option("--voxel", o->voxel_m, "Marching-cubes lattice spacing in metres")
      ->check(kPositive)
      ->capture_default_str();
  cmd->add_option("--color", o->color,
                  "Vertex colours: none, or vl-pca (first 3 principal components of the decoded VL features)")
      ->check(CLI::IsMember({"none", "vl-pca"}))
      ->capture_default_str();
  cmd->add_option("--vl-decoder", o->vl_decoder, "VL decoder for --color vl-pca (default: weights/vl_decoder.pt)");
  cmd->callback([&state, o, cmd] {
    const bool voxel_set = cmd->count("--voxel") > 0;
    state.action = [&state, o, voxel_set] { run_mesh(state, *o, voxel_set); };
  });
}

}  // namespace higs::cli
