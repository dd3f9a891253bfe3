"""Geom → instance conversion and vectorised world poses, checked against MuJoCo's own kinematics."""

import mujoco
import numpy as np
import pytest

from web_ui.geometry import (
    build_scene_geometry,
    geom_colors,
    instance_colors,
    instance_poses,
    scene_poses,
    unit_mesh,
)
from web_ui.quaternion import quat_mul, quat_rotate, quat_to_mat

TOL = 1e-6  # [m] and unit-quaternion components; float32 output is exact to ~1e-7 at 1 m

XML = """
<mujoco>
  <asset>
    <mesh name="tetra" vertex="0 0 0  0.1 0 0  0 0.1 0  0 0 0.1"/>
    <material name="red" rgba="1 0 0 1"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.1"/>
    <geom name="table" type="plane" size="0.4 0.3 0.1" pos="0.6 0 0.75"/>
    <geom name="ghost" type="sphere" size="0.05" rgba="1 1 1 0"/>
    <geom name="collision_only" type="box" size="0.1 0.1 0.1" group="3"/>
    <body name="link" pos="0.2 0.1 0.9" euler="30 -20 45">
      <freejoint/>
      <geom name="box" type="box" size="0.1 0.02 0.03" pos="0.05 0 0" material="red"/>
      <geom name="capsule" type="capsule" size="0.02 0.07" pos="0 0.05 0" euler="0 90 0"/>
      <geom name="ball" type="sphere" size="0.03" pos="0 0 0.1" rgba="0 0 1 0.5"/>
      <geom name="can" type="cylinder" size="0.04 0.06" pos="0 -0.1 0" euler="90 0 0"/>
      <geom name="egg" type="ellipsoid" size="0.03 0.02 0.01" pos="0.1 0.1 0" euler="10 20 30"/>
      <geom name="tet" type="mesh" mesh="tetra" pos="-0.1 0 0"/>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.fixture(scope="module")
def model_data() -> tuple[mujoco.MjModel, mujoco.MjData]:
    m = mujoco.MjModel.from_xml_string(XML)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    q = rng.normal(size=4)
    d.qpos[3:7] = q / np.linalg.norm(q)  # an arbitrary free-body rotation
    mujoco.mj_kinematics(m, d)
    return m, d


def gid(m: mujoco.MjModel, name: str) -> int:
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)


def test_instance_counts_and_skips(model_data):
    m, _ = model_data
    g = build_scene_geometry(m)
    assert len(g.instances["sphere"]) == 4  # ball, egg, 2 capsule caps
    assert len(g.instances["box"]) == 3  # floor, table, box
    assert len(g.instances["cylinder"]) == 2  # can, capsule shaft
    assert len(g.instances["mesh"]) == 1 and len(g.mesh_assets) == 1
    assert g.num_instances == 10
    assert set(g.skipped_geom_ids) == {gid(m, "ghost"), gid(m, "collision_only")}


def test_scales(model_data):
    m, _ = model_data
    g = build_scene_geometry(m, plane_half_extent=5.0, plane_half_thickness=0.002)

    def scales_of(kind, name):
        s = g.instances[kind]
        return s.scales[s.geom_ids == gid(m, name)]

    np.testing.assert_allclose(scales_of("box", "box"), [[0.1, 0.02, 0.03]], rtol=1e-6)
    np.testing.assert_allclose(scales_of("box", "floor"), [[5.0, 5.0, 0.002]], rtol=1e-6)
    np.testing.assert_allclose(scales_of("box", "table"), [[0.4, 0.3, 0.002]], rtol=1e-6)
    np.testing.assert_allclose(scales_of("sphere", "ball"), [[0.03] * 3], rtol=1e-6)
    np.testing.assert_allclose(scales_of("sphere", "egg"), [[0.03, 0.02, 0.01]], rtol=1e-6)
    np.testing.assert_allclose(scales_of("sphere", "capsule"), [[0.02] * 3] * 2, rtol=1e-6)
    np.testing.assert_allclose(scales_of("cylinder", "capsule"), [[0.02, 0.02, 0.07]], rtol=1e-6)
    np.testing.assert_allclose(scales_of("cylinder", "can"), [[0.04, 0.04, 0.06]], rtol=1e-6)


def test_world_poses_match_mujoco_xmat(model_data):
    m, d = model_data
    g = build_scene_geometry(m)
    poses = scene_poses(g, d.geom_xpos, d.geom_xquat)
    for kind, inst in g.instances.items():
        p = poses[kind]
        assert p.positions.dtype == np.float32 and p.positions.shape == (len(inst), 3)
        assert p.wxyzs.dtype == np.float32 and p.wxyzs.shape == (len(inst), 4)
        # Independent reference: MuJoCo's rotation matrices, one instance at a time.
        for i, g_id in enumerate(inst.geom_ids):
            R = d.geom_xmat[g_id].reshape(3, 3)
            expected = d.geom_xpos[g_id] + R @ inst.local_positions[i]
            np.testing.assert_allclose(p.positions[i], expected, atol=TOL)
            np.testing.assert_allclose(quat_to_mat(p.wxyzs[i]), R, atol=TOL)


def test_capsule_end_spheres(model_data):
    m, d = model_data
    g = build_scene_geometry(m)
    c = gid(m, "capsule")
    R = d.geom_xmat[c].reshape(3, 3)
    half = m.geom_size[c, 1]
    ends = np.sort(d.geom_xpos[c] + np.array([1, -1])[:, None] * (R @ [0, 0, half]), axis=0)
    s = g.instances["sphere"]
    got = instance_poses(s, d.geom_xpos, d.geom_xquat).positions[s.geom_ids == c]
    np.testing.assert_allclose(np.sort(got, axis=0), ends, atol=TOL)
    cyl = g.instances["cylinder"]
    shaft = instance_poses(cyl, d.geom_xpos, d.geom_xquat).positions[cyl.geom_ids == c]
    np.testing.assert_allclose(shaft, [d.geom_xpos[c]], atol=TOL)


def test_plane_top_face_lies_in_plane(model_data):
    m, d = model_data
    g = build_scene_geometry(m, plane_half_thickness=0.002)
    b = g.instances["box"]
    t = gid(m, "table")
    pos = instance_poses(b, d.geom_xpos, d.geom_xquat).positions[b.geom_ids == t][0]
    np.testing.assert_allclose(pos, [0.6, 0.0, 0.75 - 0.002], atol=TOL)


def test_mesh_asset_vertices_in_world_match_mujoco(model_data):
    m, d = model_data
    g = build_scene_geometry(m)
    (asset,) = g.mesh_assets
    assert asset.name == "tetra" and asset.faces.shape == (4, 3)
    assert asset.faces.max() < asset.vertices.shape[0]
    pose = instance_poses(g.instances["mesh"], d.geom_xpos, d.geom_xquat)
    world = quat_rotate(pose.wxyzs[0], asset.vertices) + pose.positions[0]
    # The body-frame tetrahedron corners, mapped by MuJoCo's body pose (mesh geom pos -0.1 0 0).
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "link")
    corners = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]) + [-0.1, 0, 0]
    expected = d.xpos[body] + corners @ d.xmat[body].reshape(3, 3).T
    dist = np.linalg.norm(world[:, None, :] - expected[None, :, :], axis=-1)
    np.testing.assert_allclose(dist.min(axis=1), 0.0, atol=1e-5)


def test_colors_material_and_alpha(model_data):
    m, _ = model_data
    g = build_scene_geometry(m)
    rgba = geom_colors(m)
    np.testing.assert_allclose(rgba[gid(m, "box")], [1, 0, 0, 1])  # from material "red"
    s = g.instances["sphere"]
    rgb, alpha = instance_colors(s, rgba)
    ball = s.geom_ids == gid(m, "ball")
    assert rgb.dtype == np.uint8 and rgb[ball].tolist() == [[0, 0, 255]]
    np.testing.assert_allclose(alpha[ball], [0.5])


def test_unit_meshes_are_unit_sized():
    for kind in ("sphere", "box", "cylinder"):
        v, f = unit_mesh(kind)
        assert v.dtype == np.float32 and f.dtype == np.uint32 and f.shape[1] == 3
        np.testing.assert_allclose(np.abs(v).max(axis=0), [1, 1, 1], atol=1e-6)
    with pytest.raises(ValueError, match="sphere"):
        unit_mesh("torus")


def test_quaternion_helpers_against_mujoco():
    rng = np.random.default_rng(1)
    q1, q2 = rng.normal(size=(2, 4))
    q1, q2 = q1 / np.linalg.norm(q1), q2 / np.linalg.norm(q2)
    ref = np.zeros(4)
    mujoco.mju_mulQuat(ref, q1, q2)
    np.testing.assert_allclose(quat_mul(q1, q2), ref, atol=1e-12)
    v = rng.normal(size=3)
    ref_v = np.zeros(3)
    mujoco.mju_rotVecQuat(ref_v, v, q1)
    np.testing.assert_allclose(quat_rotate(q1, v), ref_v, atol=1e-12)
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, q1)
    np.testing.assert_allclose(quat_to_mat(q1), mat.reshape(3, 3), atol=1e-12)
