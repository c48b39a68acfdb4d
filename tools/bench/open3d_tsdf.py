#!/usr/bin/env python3
"""Open3D's own TSDF fusion of a HIGS dataset folder, the cross-check row of
bench_tsdf and bench_mapping (Debian: apt-get install python3-open3d).

Reads the folder `higs_infer synth` writes (intrinsics.json, poses.txt as TUM
T_world_cam, depth/NNNNNN.png in millimetres) and fuses it twice:

- pipelines.integration.ScalableTSDFVolume (the legacy pipeline most users
  run): its mesh goes to --mesh, its fusion and meshing times to the JSON;
- t.geometry.VoxelBlockGrid with 8^3-voxel blocks, float32 tsdf + weight (the
  layout of Open3D's tensor pipeline and of voxblox): its fusion time, its
  mesh (--vbg-mesh, extract_triangle_mesh with Open3D's default weight
  threshold 3), its meshing time and the number of blocks it allocates.

Writes --json: {"scalable": {"fusion_s", "mesh_s", "faces"}, "voxel_block_grid":
{"fusion_s", "mesh_s", "faces", "blocks", "block_resolution", "memory_bytes"}}
("mesh_s" and "faces" missing when the VoxelBlockGrid meshing aborted);
memory = blocks x 8^3 voxels x 8 bytes (tsdf + weight), the same payload
accounting as the C++ figure. Open3D runs on all cores (its own thread pool).
Exit code 3 when open3d cannot be imported.
"""
import argparse
import json
import os
import sys
import time

try:
    import numpy as np
    import open3d as o3d
except ImportError as e:  # the benches skip the row with this message
    print(f"open3d_tsdf: open3d is not available ({e})", file=sys.stderr)
    sys.exit(3)


def read_poses(path):
    """TUM lines -> list of 4x4 T_world_cam."""
    poses = []
    with open(path) as f:
        for line in f:
            s = line.strip()
            if not s or s[0] == '#':
                continue
            t, tx, ty, tz, qx, qy, qz, qw = map(float, s.split())
            R = o3d.geometry.get_rotation_matrix_from_quaternion([qw, qx, qy, qz])
            T = np.eye(4)
            T[:3, :3] = R
            T[:3, 3] = [tx, ty, tz]
            poses.append(T)
    return poses


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--dataset', required=True, help='HIGS dataset folder')
    ap.add_argument('--voxel', type=float, required=True, help='voxel size (m)')
    ap.add_argument('--trunc', type=float, required=True, help='truncation distance (m)')
    ap.add_argument('--max-depth', type=float, default=10.0, help='depths beyond are ignored (m)')
    ap.add_argument('--mesh', required=True, help='output mesh (.ply) of ScalableTSDFVolume')
    ap.add_argument('--vbg-mesh', required=True, help='output mesh (.ply) of VoxelBlockGrid')
    ap.add_argument('--json', required=True, help='output results (.json)')
    a = ap.parse_args()

    with open(os.path.join(a.dataset, 'intrinsics.json')) as f:
        k = json.load(f)
    intr = o3d.camera.PinholeCameraIntrinsic(k['width'], k['height'], k['fx'], k['fy'], k['cx'], k['cy'])
    poses = read_poses(os.path.join(a.dataset, 'poses.txt'))
    depths = [o3d.io.read_image(os.path.join(a.dataset, 'depth', f'{i:06d}.png')) for i in range(len(poses))]

    # Legacy scalable volume: colour is required by its RGBDImage, not stored.
    vol = o3d.pipelines.integration.ScalableTSDFVolume(
        voxel_length=a.voxel, sdf_trunc=a.trunc,
        color_type=o3d.pipelines.integration.TSDFVolumeColorType.NoColor)
    grey = o3d.geometry.Image(np.zeros((k['height'], k['width'], 3), dtype=np.uint8))
    t0 = time.perf_counter()
    for d, T in zip(depths, poses):
        rgbd = o3d.geometry.RGBDImage.create_from_color_and_depth(
            grey, d, depth_scale=1000.0, depth_trunc=a.max_depth, convert_rgb_to_intensity=False)
        vol.integrate(rgbd, intr, np.linalg.inv(T))  # extrinsic: world -> camera
    scalable_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    mesh = vol.extract_triangle_mesh()
    scalable_mesh_s = time.perf_counter() - t0
    o3d.io.write_triangle_mesh(a.mesh, mesh)

    # Tensor voxel block grid, 8^3 blocks: the allocation count.
    dev = o3d.core.Device('CPU:0')
    vbg = o3d.t.geometry.VoxelBlockGrid(
        attr_names=('tsdf', 'weight'), attr_dtypes=(o3d.core.float32, o3d.core.float32),
        attr_channels=((1), (1)), voxel_size=a.voxel, block_resolution=8, block_count=50000, device=dev)
    K = o3d.core.Tensor(intr.intrinsic_matrix, o3d.core.float64)
    t0 = time.perf_counter()
    for d, T in zip(depths, poses):
        depth = o3d.t.geometry.Image(np.asarray(d)).to(dev)
        ext = o3d.core.Tensor(np.linalg.inv(T), o3d.core.float64)
        coords = vbg.compute_unique_block_coordinates(depth, K, ext, 1000.0, a.max_depth, a.trunc / a.voxel)
        vbg.integrate(coords, depth, K, ext, 1000.0, a.max_depth, a.trunc / a.voxel)
    vbg_s = time.perf_counter() - t0
    blocks = int(vbg.hashmap().size())

    out = {'scalable': {'fusion_s': scalable_s, 'mesh_s': scalable_mesh_s, 'faces': len(mesh.triangles)},
           'voxel_block_grid': {'fusion_s': vbg_s, 'blocks': blocks, 'block_resolution': 8,
                                'memory_bytes': blocks * 8 ** 3 * 8},
           'open3d_version': o3d.__version__, 'frames': len(poses)}
    # Written before the VoxelBlockGrid meshing: Open3D 0.16.1 aborts there on
    # some coarse grids (assertion "GetVoxelAt returns nullptr", seen at
    # 10 cm), and the results so far must survive that.
    with open(a.json, 'w') as f:
        json.dump(out, f, indent=2)
    t0 = time.perf_counter()
    vbg_mesh = vbg.extract_triangle_mesh().to_legacy()
    out['voxel_block_grid']['mesh_s'] = time.perf_counter() - t0
    out['voxel_block_grid']['faces'] = len(vbg_mesh.triangles)
    o3d.io.write_triangle_mesh(a.vbg_mesh, vbg_mesh)
    with open(a.json, 'w') as f:
        json.dump(out, f, indent=2)


if __name__ == '__main__':
    main()
