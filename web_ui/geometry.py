"""MuJoCo geoms → instanced render primitives (pure functions, no viser import).

Every visible geom becomes one or more *instances* of three unit meshes:

* ``sphere``   – unit sphere (radius 1); sphere, ellipsoid and the two capsule caps;
* ``box``      – cube with half-extent 1; box and plane (a thin, large box);
* ``cylinder`` – radius 1, half-height 1, axis +z; cylinder and the capsule shaft.

An instance is the geom frame composed with a fixed local offset pose, and a
per-axis scale (metres, because the unit meshes are 1 m in size). Mesh geoms
(``mjGEOM_MESH``) carry their own vertices (:class:`MeshAsset`) and are posed
with an identity offset (one instance each). :func:`instance_poses` maps the
per-frame ``geom_xpos``/``geom_xquat`` to world poses of all instances at once.
"""

from __future__ import annotations

import dataclasses
import functools
import types
from collections.abc import Mapping, Sequence

import mujoco
import numpy as np
import numpy.typing as npt
import trimesh

from web_ui.quaternion import quat_mul, quat_rotate

PRIMITIVES: tuple[str, ...] = ("sphere", "box", "cylinder")
"""Names of the unit primitive meshes, in build order."""

_G = mujoco.mjtGeom
_PLANE, _SPHERE, _CAPSULE = int(_G.mjGEOM_PLANE), int(_G.mjGEOM_SPHERE), int(_G.mjGEOM_CAPSULE)
_ELLIPSOID, _CYLINDER = int(_G.mjGEOM_ELLIPSOID), int(_G.mjGEOM_CYLINDER)
_BOX, _MESH = int(_G.mjGEOM_BOX), int(_G.mjGEOM_MESH)
_Row = tuple[int, tuple[float, float, float], Sequence[float]]
"""(geom id, local position [m], scale [m]) of one instance while building."""
_DEFAULT_RGBA = np.array([0.5, 0.5, 0.5, 1.0], dtype=np.float32)  # MuJoCo's geom rgba default


@dataclasses.dataclass(frozen=True)
class InstanceSet:
    """Instances of one unit mesh; row ``i`` of every array describes instance ``i``.

    Attributes:
        geom_ids: Geom each instance belongs to, shape (N,), int.
        local_positions: Instance origin in its geom frame [m], shape (N, 3).
        local_wxyzs: Instance orientation in its geom frame, shape (N, 4), ``wxyz``.
        scales: Per-axis scale of the unit mesh [m per unit], shape (N, 3), float32.
        has_local_offset: False when every ``local_positions`` row is zero.
        has_local_rotation: False when every ``local_wxyzs`` row is the identity.
    """

    geom_ids: npt.NDArray[np.intp]
    local_positions: npt.NDArray[np.float64]
    local_wxyzs: npt.NDArray[np.float64]
    scales: npt.NDArray[np.float32]
    has_local_offset: bool
    has_local_rotation: bool

    def __len__(self) -> int:
        return int(self.geom_ids.shape[0])


@dataclasses.dataclass(frozen=True)
class MeshAsset:
    """Triangle mesh of one mesh geom, expressed in that geom's frame.

    Attributes:
        geom_id: The mesh geom's id.
        name: The MuJoCo mesh name (``"mesh<k>"`` when unnamed).
        vertices: Vertex positions in the geom frame [m], shape (V, 3), float32.
        faces: Vertex indices of each triangle, shape (F, 3), uint32.
    """

    geom_id: int
    name: str
    vertices: npt.NDArray[np.float32]
    faces: npt.NDArray[np.uint32]


@dataclasses.dataclass(frozen=True)
class InstancePoses:
    """World poses of the instances of one :class:`InstanceSet`.

    Attributes:
        positions: Instance origins in the world frame [m], shape (N, 3), float32.
        wxyzs: Instance orientations in the world frame, shape (N, 4), float32, ``wxyz``.
    """

    positions: npt.NDArray[np.float32]
    wxyzs: npt.NDArray[np.float32]


@dataclasses.dataclass(frozen=True)
class SceneGeometry:
    """Render primitives of a whole model, built once by :func:`build_scene_geometry`.

    Attributes:
        instances: Instance sets keyed by primitive name (:data:`PRIMITIVES`) plus ``"mesh"``,
            whose row ``k`` poses ``mesh_assets[k]``.
        mesh_assets: One entry per visible mesh geom.
        skipped_geom_ids: Geoms not drawn (invisible, group too high, or unsupported type).
    """

    instances: Mapping[str, InstanceSet]
    mesh_assets: tuple[MeshAsset, ...]
    skipped_geom_ids: tuple[int, ...]

    @property
    def num_instances(self) -> int:
        """Total number of drawn instances (mesh geoms included)."""
        return sum(len(s) for s in self.instances.values())


@functools.cache
def unit_mesh(kind: str) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.uint32]]:
    """Vertices (V, 3) float32 [m] and faces (F, 3) uint32 of the named unit primitive."""
    if kind == "sphere":
        mesh = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
    elif kind == "box":
        mesh = trimesh.creation.box(extents=(2.0, 2.0, 2.0))
    elif kind == "cylinder":
        mesh = trimesh.creation.cylinder(radius=1.0, height=2.0, sections=32)
    else:
        raise ValueError(f"unknown primitive {kind!r}; choose one of {PRIMITIVES}")
    return mesh.vertices.astype(np.float32), mesh.faces.astype(np.uint32)


def geom_colors(model: mujoco.MjModel, geom_rgba: np.ndarray | None = None) -> np.ndarray:
    """Effective geom colours: the geom rgba, or its material's rgba if the geom's is default.

    Args:
        model: The model (for ``geom_matid`` and ``mat_rgba``).
        geom_rgba: Geom colours in [0, 1], shape (ngeom, 4); ``model.geom_rgba`` if None.

    Returns:
        RGBA in [0, 1], shape (ngeom, 4), float32.
    """
    rgba = np.array(model.geom_rgba if geom_rgba is None else geom_rgba, dtype=np.float32)
    matid = np.asarray(model.geom_matid)
    use_mat = (matid >= 0) & np.all(rgba == _DEFAULT_RGBA, axis=1)
    if np.any(use_mat):
        rgba[use_mat] = np.asarray(model.mat_rgba, dtype=np.float32)[matid[use_mat]]
    return rgba


def build_scene_geometry(
    model: mujoco.MjModel,
    *,
    max_group: int = 2,
    plane_half_extent: float = 5.0,
    plane_half_thickness: float = 0.002,
) -> SceneGeometry:
    """Convert every visible geom of ``model`` into instances (runs once, not per frame).

    Args:
        model: The compiled model.
        max_group: Geoms with ``geom_group > max_group`` are skipped (MuJoCo shows 0–2).
        plane_half_extent: Half-size [m] used for an infinite plane (size 0).
        plane_half_thickness: Half-thickness [m] of the box drawn for a plane; its top
            face lies in the plane.

    Returns:
        The scene's render primitives.
    """
    rows: dict[str, list[_Row]] = {k: [] for k in (*PRIMITIVES, "mesh")}
    assets: list[MeshAsset] = []
    skipped: list[int] = []
    rgba = geom_colors(model)
    for g in range(model.ngeom):
        gtype = int(model.geom_type[g])
        s = [float(x) for x in model.geom_size[g]]
        if rgba[g, 3] <= 0.0 or int(model.geom_group[g]) > max_group:
            skipped.append(g)
        elif gtype in (_SPHERE, _ELLIPSOID):
            radii = (s[0], s[0], s[0]) if gtype == _SPHERE else s
            rows["sphere"].append((g, (0.0, 0.0, 0.0), radii))
        elif gtype == _BOX:
            rows["box"].append((g, (0.0, 0.0, 0.0), s))
        elif gtype == _PLANE:
            hx, hy = (v if v > 0 else plane_half_extent for v in s[:2])
            t = plane_half_thickness
            rows["box"].append((g, (0.0, 0.0, -t), (hx, hy, t)))
        elif gtype in (_CYLINDER, _CAPSULE):
            r, h = s[0], s[1]
            rows["cylinder"].append((g, (0.0, 0.0, 0.0), (r, r, h)))
            if gtype == _CAPSULE:
                rows["sphere"].append((g, (0.0, 0.0, h), (r, r, r)))
                rows["sphere"].append((g, (0.0, 0.0, -h), (r, r, r)))
        elif gtype == _MESH:
            rows["mesh"].append((g, (0.0, 0.0, 0.0), (1.0, 1.0, 1.0)))
            assets.append(_mesh_asset(model, g))
        else:
            skipped.append(g)
    instances = {kind: _instance_set(r) for kind, r in rows.items()}
    return SceneGeometry(types.MappingProxyType(instances), tuple(assets), tuple(skipped))


def _instance_set(rows: list[_Row]) -> InstanceSet:
    n = len(rows)
    wxyz = np.zeros((n, 4))
    wxyz[:, 0] = 1.0
    offsets = np.array([r[1] for r in rows], dtype=np.float64).reshape(n, 3)
    return InstanceSet(
        geom_ids=np.array([r[0] for r in rows], dtype=np.intp),
        local_positions=offsets,
        local_wxyzs=wxyz,
        scales=np.array([r[2] for r in rows], dtype=np.float32).reshape(n, 3),
        has_local_offset=bool(np.any(offsets)),
        has_local_rotation=False,
    )


def _mesh_asset(model: mujoco.MjModel, geom_id: int) -> MeshAsset:
    mesh_id = int(model.geom_dataid[geom_id])
    v0, nv = int(model.mesh_vertadr[mesh_id]), int(model.mesh_vertnum[mesh_id])
    f0, nf = int(model.mesh_faceadr[mesh_id]), int(model.mesh_facenum[mesh_id])
    name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_MESH, mesh_id) or f"mesh{mesh_id}"
    return MeshAsset(
        geom_id=geom_id,
        name=name,
        vertices=np.array(model.mesh_vert[v0 : v0 + nv], dtype=np.float32),
        faces=np.array(model.mesh_face[f0 : f0 + nf], dtype=np.uint32),
    )


def instance_poses(
    instances: InstanceSet, geom_xpos: np.ndarray, geom_xquat: np.ndarray
) -> InstancePoses:
    """World poses of all instances of one set, vectorised over instances.

    Args:
        instances: The instance set.
        geom_xpos: Geom origins in the world frame [m], shape (ngeom, 3) (``MjData.geom_xpos``).
        geom_xquat: Geom orientations, shape (ngeom, 4), ``wxyz`` (``MjData.geom_xquat``).

    Returns:
        ``p = xpos[g] + R(xquat[g]) @ local_pos`` and ``q = xquat[g] ⊗ local_wxyz``.
    """
    q = np.asarray(geom_xquat)[instances.geom_ids]
    p = np.asarray(geom_xpos)[instances.geom_ids]
    if instances.has_local_offset:
        p = p + quat_rotate(q, instances.local_positions)
    if instances.has_local_rotation:
        q = quat_mul(q, instances.local_wxyzs)
    return InstancePoses(p.astype(np.float32), q.astype(np.float32))


def scene_poses(
    geometry: SceneGeometry, geom_xpos: np.ndarray, geom_xquat: np.ndarray
) -> dict[str, InstancePoses]:
    """:func:`instance_poses` for every instance set of ``geometry`` (same keys)."""
    return {k: instance_poses(s, geom_xpos, geom_xquat) for k, s in geometry.instances.items()}


def instance_colors(
    instances: InstanceSet, rgba: np.ndarray
) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.float32]]:
    """Per-instance RGB (N, 3) uint8 in 0–255 and opacity (N,) float32 in [0, 1].

    Args:
        instances: The instance set.
        rgba: Effective geom colours in [0, 1], shape (ngeom, 4) (see :func:`geom_colors`).
    """
    c = np.asarray(rgba, dtype=np.float32)[instances.geom_ids]
    rgb = np.clip(np.rint(c[:, :3] * 255.0), 0, 255).astype(np.uint8)
    return rgb, np.clip(c[:, 3], 0.0, 1.0).astype(np.float32)
