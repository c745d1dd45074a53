"""Models: build one from arrays or read one from files, pose it, and skin it with the C++ core.

Reading a file and building the model are separate steps, both pyskin.loading's (one loader
for both backends): a format's reader returns the keyword arguments of Model.from_arrays
(load_arrays) and extras, and load_model builds this backend's Model from them. This backend
reads the .skel/.obj/.attach triple with the C++ parsers (TRIPLE_PARSERS).
"""
from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import _core, loading
from ._checks import (
    METHODS,
    PathLike,
    RangeError,
    affine_array,
    check_method,
    check_shape,
    check_threads,
    faces_array,
    finite_scalar,
    joint_bounds,
    joint_index,
    model_arrays,
    out_array,
    real_array,
)
from .clip import Clip
from .data import model_paths
from .extras import extras_of, set_extras
from .morph import morph_arrays, morph_weights_array
from .part import Part

__all__ = ["Model", "load_model", "load_arrays", "skin_batch", "save_obj", "model_paths", "METHODS"]

# Pose arrays the core's set_pose takes as they are (native byte order; C-contiguous or not).
_CORE_POSE_DTYPES = (np.dtype(np.float32), np.dtype(np.float64))


class Model:
    """A skeleton, its bind-pose mesh and skinning weights, and a current pose.

    Conventions (docs/conventions.md): angles in radians, a joint's posed local transform is
    rest_local[j] @ [[R, 0], [0, 1]] with R = Rx @ Ry @ Rz (for .skel models R replaces the
    upper-left 3x3 and the translation is kept), or given directly (set_local_transforms);
    4x4 transforms are row-major and act on column vectors.
    """

    # What the file carried beyond the model (pyskin.extras), set on every model.
    clips: List[Clip]
    parts: Optional[List[Part]]
    notes: List[str]
    texcoords: Optional[np.ndarray]
    base_color_factor: Optional[np.ndarray]
    base_color_texture: Optional[np.ndarray]
    file_normals: Optional[np.ndarray]

    def __init__(self, core: _core.Model, name: str = "model", paths: Optional[Dict[str, Path]] = None,
                 joint_names: Optional[Sequence[str]] = None, source_nodes: Optional[np.ndarray] = None,
                 morph_names: Optional[Sequence[str]] = None):
        """Wraps a core model; use Model.from_arrays or load_model."""
        self._core = core
        K = core.num_morph_targets()
        self._morph_names: Tuple[str, ...] = (tuple(morph_names) if morph_names is not None
                                              else tuple(f"target {k}" for k in range(K)))
        self.name = name
        self.paths = dict(paths or {})
        J = core.num_joints
        self._joint_names: Tuple[str, ...] = (tuple(joint_names) if joint_names is not None
                                              else tuple(f"joint {j}" for j in range(J)))
        nodes = np.arange(J, dtype=np.int32) if source_nodes is None else np.array(source_nodes, np.int32)
        nodes.setflags(write=False)
        self._source_nodes = nodes
        self._cache: Dict[str, np.ndarray] = {}
        set_extras(self)  # clips, notes, material: what the file carried beyond the model

    @classmethod
    def from_arrays(cls, parents, rest_local, vertices, faces, weights, *, inverse_bind=None,
                    joint_names: Optional[Sequence[str]] = None, source_nodes=None, normalize: bool = False,
                    name: str = "model", paths: Optional[Dict[str, Path]] = None, columns=None,
                    morph_targets=None, morph_names: Optional[Sequence[str]] = None, morph_weights=None) -> Model:
        """A model built from arrays; every reader (load_model) ends here.

        parents: (J,) int, each -1 (a root; several roots make a forest) or ``0 <= parents[j] < j``
            (parents come before their children, so joint 0 is a root).
        rest_local: each joint's rest transform relative to its parent, either (J, 4, 4) affine
            transforms (row-major, acting on column vectors; last row 0 0 0 1; the 3x3 invertible
            with a positive determinant: rotation, positive and possibly non-uniform scale,
            shear) or (J, 3) translations with identity rotations (the offsets of a .skel file).
            A pose's rotation R_j gives the local transform rest_local[j] @ [[R_j, 0], [0, 1]].
        inverse_bind: (J, 4, 4) world-to-joint bind transforms (a glTF skin's
            inverseBindMatrices), used as given, checked like rest_local; None (default):
            the inverse of the rest pose's joint-to-world transforms.
        joint_names: J unique strings (Model.joint_names); None: "joint 0", "joint 1", ...
        source_nodes: (J,) unique ints >= 0, each joint's node in the file it came from
            (Model.source_nodes); None: 0 .. J-1.
        vertices: (V, 3) float bind-pose positions (stored as float32); V = 0 (with no faces
            and (0, J) weights) is a skeleton without a mesh, which poses and skins to (0, 3).
        faces: (F, 3) int triangles, indices into vertices; F may be 0.
        weights: (V, J) dense, or the CSR tuple (offsets (V+1,), joints (nnz,), weights (nnz,))
            that weights_sparse() returns. Finite, >= 0, each vertex with a positive sum; any
            joint may carry weight (.attach files give the root none). Zeros are dropped.
        normalize: divide each row by its sum; rows_renormalised and max_row_error describe
            the rows as given.
        name, paths: a label and the files the arrays came from (Model.name, Model.paths).
        columns: (C,) int, the joint of each weight column (docs/conventions.md, "Weight
            columns"): weights are then (V, C) and inverse_bind (C, 4, 4), one per column, so
            two skins may bind one joint differently; None (default): one column per joint.
        morph_targets: None, (K, V, 3) position deltas, a (dpositions, dnormals) pair of (K, V, 3),
            or the sparse (offsets (K+1,), vertices (nnz,), dpositions (nnz, 3), dnormals (nnz, 3))
            that morph_targets() returns; added to the bind pose before skinning,
            v = v_bind + sum_k w_k d_k (docs/conventions.md, "Morph targets").
            morph_names: K labels (default "target k"); morph_weights: (K,) the starting weights
            (default zeros).
        ValueError names the array at fault and what is wrong with it; a skeleton whose transforms
        float32 cannot hold (docs/conventions.md) raises RangeError, or ParseError naming the
        file when ``paths`` names the skeleton's.
        """
        a = model_arrays(parents, rest_local, vertices, faces, weights, inverse_bind, joint_names, source_nodes, paths,
                         columns)
        m = morph_arrays(morph_targets, morph_names, morph_weights, len(a.vertices))
        values, renormalised, row_error = _core.normalize_weights(a.weight_offsets, a.weight_joints, a.weights,
                                                                   bool(normalize))
        ibm = None if a.inverse_bind is None else a.inverse_bind.astype(np.float32)
        try:
            core = _core.Model(a.parents, a.rest_local.astype(np.float32), a.vertices, a.faces, a.weight_offsets,
                               a.weight_joints, values, renormalised, row_error, ibm, a.columns, m.sparse())
        except RangeError as e:  # what model_arrays let through at the edge of float32's range
            raise e.named(a.joint_names, "rest pose") from None
        if m.num_targets:
            core.set_morph_weights(m.weights)
        return cls(core, str(name), paths, a.joint_names, a.source_nodes, m.names)

    def _const(self, key: str) -> np.ndarray:
        arr = self._cache.get(key)
        if arr is None:
            arr = getattr(self._core, key)()
            arr.setflags(write=False)
            self._cache[key] = arr
        return arr

    def __repr__(self) -> str:
        return (f"<pyskin.Model {self.name!r}: {self.num_joints} joints, "
                f"{self.num_vertices} vertices, {self.num_faces} faces>")

    # -- sizes and bind data (read-only arrays) --------------------------------------------
    @property
    def num_joints(self) -> int:
        """J, the number of joints (the root included)."""
        return self._core.num_joints

    @property
    def num_vertices(self) -> int:
        """V, the number of mesh vertices."""
        return self._core.num_vertices

    @property
    def num_faces(self) -> int:
        """F, the number of triangles (polygons are fan-triangulated)."""
        return self._core.num_faces

    @property
    def parents(self) -> np.ndarray:
        """(J,) int32: each joint's parent, -1 for a root (joint 0 and any other); parents[j] < j."""
        return self._const("parents")

    @property
    def joint_names(self) -> List[str]:
        """J unique joint names ("joint 0", ... unless from_arrays was given names)."""
        return list(self._joint_names)

    @property
    def source_nodes(self) -> np.ndarray:
        """(J,) int32 (read-only): each joint's node index in its source file (0 .. J-1 unless given)."""
        return self._source_nodes

    @property
    def num_columns(self) -> int:
        """C, the number of weight columns (J unless from_arrays was given columns)."""
        return self._core.num_columns()

    @property
    def columns(self) -> np.ndarray:
        """(C,) int32 (read-only): the joint of each weight column (0 .. J-1 by default)."""
        return self._const("columns")

    # -- morph targets ----------------------------------------------------------------------
    @property
    def num_morph_targets(self) -> int:
        """K, the number of morph targets (0 without)."""
        return self._core.num_morph_targets()

    @property
    def morph_names(self) -> Tuple[str, ...]:
        """(K,) each target's label (a glTF file's: "mesh name/target name")."""
        return self._morph_names

    @property
    def morph_weights(self) -> np.ndarray:
        """(K,) float32, a new array: the current morph weights."""
        return self._core.morph_weights()

    def set_morph_weights(self, weights) -> None:
        """Set the (K,) morph weights (finite; ValueError otherwise, and nothing changes). The
        next skin() adds sum_k w_k d_k to the bind pose first; all zero is the bind pose itself."""
        self._core.set_morph_weights(morph_weights_array(weights, self.num_morph_targets))

    def morph_targets(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The targets as the core stores them: (offsets (K+1,) uint32, vertices (nnz,) int32,
        dpositions (nnz, 3) float32, dnormals (nnz, 3) float32), target k's entries being
        offsets[k]..offsets[k+1] (the vertices a target moves, ascending)."""
        return self._core.morph_targets()

    def column_inverse_bind(self) -> np.ndarray:
        """(C, 4, 4) float32: each weight column's inverse bind matrix IBM_c; its skinning
        matrix is joint_to_world()[columns[c]] @ IBM_c (bind_world_to_joint() by default)."""
        return self._core.column_inverse_bind()

    @property
    def explicit_inverse_bind(self) -> bool:
        """True if from_arrays was given inverse_bind (bind_world_to_joint returns it as given)."""
        return bool(self._core.explicit_inverse_bind())

    @property
    def offsets(self) -> np.ndarray:
        """(J, 3) float32: each joint's translation relative to its parent (.skel x y z)."""
        return self._const("offsets")

    @property
    def rest_local(self) -> np.ndarray:
        """(J, 4, 4) float32: each joint's rest transform relative to its parent (row-major)."""
        return self._const("rest_local")

    @property
    def bind_vertices(self) -> np.ndarray:
        """(V, 3) float32: the bind-pose mesh."""
        return self._const("bind_vertices")

    @property
    def bind_normals(self) -> np.ndarray:
        """(V, 3) float32: area-weighted unit vertex normals of the bind mesh (0 if unused)."""
        return self._const("bind_normals")

    @property
    def faces(self) -> np.ndarray:
        """(F, 3) int32: zero-based vertex indices of each triangle."""
        return self._const("faces")

    def weights_dense(self) -> np.ndarray:
        """(V, C) float32 weights, one column per weight column (per joint, C = J, by default;
        the root column included)."""
        return self._core.weights_dense()

    def weights_sparse(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """CSR weights: offsets (V+1,) uint32, joints (nnz,) int32, weights (nnz,) float32."""
        return self._core.weights_sparse()

    @property
    def max_influences(self) -> int:
        """The largest number of joints that move one vertex."""
        return self._core.max_influences()

    @property
    def rows_renormalised(self) -> int:
        """How many .attach rows did not sum to 1 (within 1e-6) and were rescaled on load."""
        return self._core.rows_renormalised()

    @property
    def max_row_error(self) -> float:
        """The largest |row sum - 1| in the .attach file, before normalisation."""
        return self._core.max_row_error()

    def bounds(self) -> Tuple[np.ndarray, np.ndarray]:
        """(min (3,), max (3,)) float32 of the bind vertices; of the bind pose's joint positions
        when the model has no mesh (V = 0, a skeleton from a BVH file)."""
        if "bounds_min" not in self._cache:  # the bind mesh never changes: computed once (the app asks every frame)
            if self.num_vertices:
                v = self.bind_vertices
                lo, hi = v.min(axis=0), v.max(axis=0)
            else:
                lo, hi = joint_bounds(self.bind_joint_to_world())
            lo.setflags(write=False)
            hi.setflags(write=False)
            self._cache.update(bounds_min=lo, bounds_max=hi)
        return self._cache["bounds_min"], self._cache["bounds_max"]

    def extent(self) -> float:
        """The diagonal of the bind mesh's bounding box (of the bind joints' when V = 0)."""
        lo, hi = self.bounds()
        return float(np.linalg.norm(hi.astype(np.float64) - lo))  # float32 would overflow beyond ~1.8e19

    # -- pose -------------------------------------------------------------------------------
    @property
    def pose(self) -> np.ndarray:
        """(J, 3) float64 copy of the Euler angles (rx, ry, rz) in radians; 0 for a joint whose
        local transform was set directly (set_local_transforms, until set_rotation/set_pose/reset_pose)."""
        return self._core.pose().astype(np.float64)

    @pose.setter
    def pose(self, rotations) -> None:
        self.set_pose(rotations)

    @property
    def root_translation(self) -> np.ndarray:
        """(3,) float64 copy of the translation added to the root."""
        return self._core.root_translation().reshape(3).astype(np.float64)

    def set_rotation(self, j: int, rx: float, ry: float, rz: float) -> None:
        """Set joint ``j``'s Euler angles in radians, R = Rx(rx) @ Ry(ry) @ Rz(rz).

        IndexError if j is out of range (negatives too); ValueError if an angle is not finite,
        RangeError (a ValueError) if float32 cannot hold the pose's transforms (docs/conventions.md).
        """
        j = joint_index(j, self.num_joints)
        try:
            self._core.set_rotation(j, finite_scalar(rx, "rx"), finite_scalar(ry, "ry"), finite_scalar(rz, "rz"))
        except RangeError as e:
            raise e.named(self._joint_names, "rotation") from None

    def set_pose(self, rotations) -> None:
        """Set every joint's angles from a (J, 3) array of radians. ValueError for NaN, infinities
        or a wrong shape; RangeError (a ValueError) when float32 cannot hold the pose's transforms
        (docs/conventions.md, "What float32 holds"). A refused pose leaves the model as it was."""
        shape = (self.num_joints, 3)
        try:  # the core refuses NaN, infinities, shapes and transforms beyond float32, before changing anything
            if type(rotations) is np.ndarray and rotations.dtype in _CORE_POSE_DTYPES:
                self._core.set_pose(rotations)  # float64 is rounded to float32 there, as the cast would
            else:
                self._core.set_pose(real_array(rotations, shape, "pose", finite=False))
        except RangeError as e:
            raise e.named(self._joint_names) from None
        except ValueError:
            real_array(rotations, shape, "pose")  # raises the precise reason
            raise

    def set_root_translation(self, t) -> None:
        """Set the (3,) translation added to the root's own; RangeError (a ValueError) when a
        joint's transforms then leave float32's range (3e38 on a root offset of 3e38)."""
        x, y, z = real_array(t, (3,), "root translation")
        try:
            self._core.set_root_translation(float(x), float(y), float(z))
        except RangeError as e:
            raise e.named(self._joint_names, "root translation") from None

    def reset_pose(self) -> None:
        """Zero every rotation and the root translation (the rest pose); every joint is posed by
        Euler angles again."""
        self._core.reset_pose()

    def set_local_transforms(self, local) -> None:
        """Set every joint's posed local transform directly: (J, 4, 4), row-major, affine with an
        invertible 3x3 of positive determinant (as rest_local). Overrides the Euler pose:
        ``pose`` then reports zeros; ``set_rotation(j, ...)`` poses joint j by Euler angles
        again (rest_local[j] @ R) and keeps the others' local transforms; ``set_pose`` and
        ``reset_pose`` pose every joint by Euler angles. The root translation is still added to
        each root's translation. ValueError names a bad matrix and why.
        """
        L = affine_array(local, (self.num_joints, 4, 4), "local transforms")
        try:
            self._core.set_local_transforms(L.astype(np.float32))
        except RangeError as e:
            raise e.named(self._joint_names, "local transforms") from None

    def local_transforms(self) -> np.ndarray:
        """(J, 4, 4) float32: every joint's current posed local transform, without the root
        translation (as set_local_transforms takes it): the matrix set directly, else
        rest_local[j] @ [[R_j, 0], [0, 1]]."""
        return self._core.local_transforms()

    def rest_local_transforms(self) -> np.ndarray:
        """(J, 4, 4) float32: the rest local transforms (rest_local), a new array."""
        return self._core.rest_local()

    # -- transforms -------------------------------------------------------------------------
    def joint_to_world(self) -> np.ndarray:
        """(J, 4, 4) float32: T_j for the current pose."""
        return self._core.joint_to_world()

    def bind_joint_to_world(self) -> np.ndarray:
        """(J, 4, 4) float32: B_j, joint-to-world in the bind pose."""
        return self._core.bind_joint_to_world()

    def bind_world_to_joint(self) -> np.ndarray:
        """(J, 4, 4) float32: inverse(B_j), world-to-joint in the bind pose."""
        return self._core.bind_world_to_joint()

    # -- skinning ---------------------------------------------------------------------------
    def skin(self, method: str = "lbs", out: Optional[np.ndarray] = None) -> np.ndarray:
        """Skinned positions for the current pose: (V, 3) float32.

        method: "lbs" (linear blend, p' = sum_j w_j T_j inv(B_j) p) or "dqs" (dual quaternion).
        out: optional (V, 3) float32 C-contiguous array to write into (and return).
        """
        check_method(method)
        if out is None:
            out = np.empty((self.num_vertices, 3), np.float32)
        else:
            out_array(out, (self.num_vertices, 3))
        self._core.skin(method, out, None, 0)
        return out

    def skin_normals(self, method: str = "lbs", out: Optional[np.ndarray] = None) -> np.ndarray:
        """Skinned unit normals for the current pose: (V, 3) float32 (see skin_with_normals)."""
        return self.skin_with_normals(method, out_normals=out)[1]

    def skin_with_normals(self, method: str = "lbs", out: Optional[np.ndarray] = None,
                          out_normals: Optional[np.ndarray] = None) -> Tuple[np.ndarray, np.ndarray]:
        """Positions and unit normals, (V, 3) float32 each, in one pass.

        LBS normals use the cofactor (inverse transpose) of the blended 3x3; DQS normals the
        blended rotation.
        """
        check_method(method)
        shape = (self.num_vertices, 3)
        out = np.empty(shape, np.float32) if out is None else out_array(out, shape)
        if out_normals is None:
            out_normals = np.empty(shape, np.float32)
        else:
            out_array(out_normals, shape, "out_normals")
        self._core.skin(method, out, out_normals, 0)
        return out, out_normals

    def with_weights(self, weights, normalize: bool = False) -> Model:
        """A new model with this one's skeleton, bind mesh, names, paths and extras (parts and
        clips), weight columns with their inverse binds, morph targets and these weights: (V, C)
        dense in this model's weight columns (C = J, one per joint, unless a glTF scene gave it
        columns) or the CSR tuple weights_sparse() gives, checked as from_arrays checks them
        (pyskin.auto_weights gives such rows for one column per joint; for a scene,
        pyskin.autoweights.scene_heat_weights). The new model is in its rest pose."""
        other = Model.from_arrays(self.parents, self.rest_local, self.bind_vertices, self.faces, weights,
                                  inverse_bind=self.column_inverse_bind() if self.explicit_inverse_bind else None,
                                  joint_names=self.joint_names, source_nodes=self.source_nodes,
                                  normalize=normalize, name=self.name, paths=self.paths, columns=self.columns,
                                  morph_targets=self.morph_targets() if self.num_morph_targets else None,
                                  morph_names=self.morph_names, morph_weights=self.morph_weights)
        set_extras(other, extras_of(self))
        return other

    def copy(self) -> Model:
        """An independent copy (pose and morph weights included)."""
        other = Model(self._core.copy(), self.name, self.paths, self._joint_names, self._source_nodes,
                      self._morph_names)
        set_extras(other, extras_of(self))
        return other

    def __copy__(self) -> Model:
        return self.copy()  # a model shares nothing mutable with its copies

    def __deepcopy__(self, memo: Dict[int, Any]) -> Model:
        return self.copy()

    def __reduce__(self) -> Tuple[Any, ...]:
        """Pickles as its arrays, pose and root translation; unpickling rebuilds it bit for bit."""
        c = self._core
        state = {"parents": c.parents(), "rest_local": c.rest_local(), "vertices": c.bind_vertices(),
                 "faces": c.faces(), "weights": c.weights_sparse(), "rows_renormalised": c.rows_renormalised(),
                 "max_row_error": c.max_row_error(), "pose": c.pose(), "root_translation": c.root_translation(),
                 "name": self.name, "paths": self.paths,
                 "inverse_bind": c.column_inverse_bind() if c.explicit_inverse_bind() else None,
                 "columns": None if c.num_columns() == c.num_joints and np.array_equal(c.columns(), np.arange(
                     c.num_joints)) else c.columns(),
                 "local_mask": c.local_mask(), "local_transforms": c.local_transforms(),
                 "joint_names": self._joint_names, "source_nodes": self._source_nodes,
                 "morph_targets": c.morph_targets() if c.num_morph_targets() else None,
                 "morph_names": self._morph_names, "morph_weights": c.morph_weights(),
                 "extras": extras_of(self)}
        return (_unpickle_model, (state,))


def _unpickle_model(state: Dict[str, Any]) -> Model:
    """The inverse of Model.__reduce__: the arrays went in unchanged, so they need no checks
    beyond the C++ constructor's, and the stored weights are used as they are."""
    offsets, joints, weights = state["weights"]
    core = _core.Model(state["parents"], state["rest_local"], state["vertices"], state["faces"], offsets, joints,
                       weights, state["rows_renormalised"], state["max_row_error"], state.get("inverse_bind"),
                       state.get("columns"), state.get("morph_targets"))
    if state.get("morph_targets") is not None:
        core.set_morph_weights(state["morph_weights"])
    mask = state.get("local_mask")
    if mask is not None and mask.any():  # joints posed by local transforms, the others by angles
        core.set_local_transforms(state["local_transforms"])
        for j in np.flatnonzero(mask == 0):
            core.set_rotation(int(j), *(float(a) for a in state["pose"][j]))
    else:
        core.set_pose(state["pose"])
    core.set_root_translation(*(float(t) for t in state["root_translation"].reshape(3)))
    model = Model(core, state["name"], state["paths"], state.get("joint_names"), state.get("source_nodes"),
                  state.get("morph_names"))
    set_extras(model, state.get("extras"))
    return model


# The .skel/.obj/.attach triple, read by the C++ parsers (the weights as the .attach file has them).
TRIPLE_PARSERS = loading.TripleParsers(skel=lambda path: _core.load_skel(str(path)),
                                       obj=lambda path: _core.load_obj(str(path)),
                                       attach=lambda path, J, V: _core.load_attach(str(path), J, V))
_BACKEND = sys.modules[__name__]  # this module (Model, TRIPLE_PARSERS) as pyskin.loading's backend


def load_arrays(path: PathLike) -> Dict[str, Any]:
    """Read a model's files into the keyword arguments of Model.from_arrays (parents,
    rest_local, vertices, faces, weights, name, paths); the weights are as the files have them.

    ``Model.from_arrays(**load_arrays(path), normalize=True)`` is ``load_model(path)`` without
    the extras (clips, parts, notes, material). The reader is chosen by the file's suffix (see
    load_model for the paths it takes; pyskin.loading).
    """
    return loading.load_arrays(path, _BACKEND)


def load_model(path: PathLike, normalize: bool = True, skin: Optional[int] = None) -> Model:
    """Load a model: a .gltf / .glb file (its default scene, every mesh a part of the model
    (model.parts); with ``skin=N`` only the meshes of skins[N]; with the file's clips, material and
    notes on the model, pyskin.extras), a .bvh file (joints and no mesh, V = 0, with the file's
    motion as model.clips[0]; pyskin.bvh), or .skel, .obj and .attach files.

    path: a .gltf/.glb file, or the common stem (``models/foo``), any one of the three course
        files, or a bundled model's name (``"humanoid"``; a path that exists wins, see
        model_paths).
    normalize: divide each weight row by its sum (default), so the bind pose reproduces the
        bind mesh; False keeps the raw weights.
    Raises FileNotFoundError for a missing file and pyskin.ParseError (a ValueError with
    ``.path`` and ``.line``) for a malformed one; nothing is half-built. pyskin.loading.load with
    this backend.
    """
    return loading.load(path, _BACKEND, normalize=normalize, skin=skin)


def _available_memory() -> Optional[int]:
    """Bytes of memory available for new allocations, or None where it cannot be told."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


_CHECKED_ALLOCATION = 64 << 20  # bytes


def check_memory(nbytes: int, what: str, hint: str) -> None:
    """MemoryError, before anything is allocated, when ``nbytes`` (what ``what`` needs) exceed
    the memory available now (unknown: allowed); ``hint`` says what to do instead."""
    # Reading /proc/meminfo costs tens of microseconds: only worth it for large outputs.
    available = _available_memory() if nbytes >= _CHECKED_ALLOCATION else None
    if available is not None and nbytes > available:
        raise MemoryError(f"{what} needs {nbytes / 2**30:.3g} GiB, but only {available / 2**30:.1f} GiB is "
                          f"available; {hint}")


def _alloc(shape: Tuple[int, int, int], what: str) -> np.ndarray:
    """np.empty((N, V, 3), float32), refused up front when it cannot fit in memory.

    Checking first matters: with overcommit, an allocation larger than what is free may
    succeed and only fail (killing the process) when it is written.
    """
    nbytes = int(np.prod(shape, dtype=np.float64)) * 4
    check_memory(nbytes, f"skin_batch: {what} {shape} float32", "pass fewer poses or an out= array")
    try:
        return np.empty(shape, np.float32)
    except (MemoryError, ValueError) as e:
        raise MemoryError(f"skin_batch: cannot allocate {what} {shape} float32 ({nbytes / 2**30:.1f} GiB)") from e


def skin_batch(model: Model, poses, method: str = "lbs", threads: Optional[int] = None,
               out: Optional[np.ndarray] = None, normals: bool = False,
               out_normals: Optional[np.ndarray] = None, morph_weights=None):
    """Skin N poses at once: poses (N, J, 3) radians or (N, J, 4, 4) local transforms -> (N, V, 3)
    float32 positions.

    Each (J, 4, 4) pose is every joint's posed local transform, as Model.set_local_transforms
    takes it (row-major, affine, invertible 3x3 with a positive determinant); results equal
    set_local_transforms then skin, bit for bit. Uses the model's root translation and leaves
    its pose unchanged. The work is spread
    over ``threads`` threads (None: one per core) with the GIL released; results do not
    depend on the number of threads. out: optional (N, V, 3) float32 array to fill.
    normals: also return the skinned normals, as ``(positions, normals)``; out_normals is
    their optional (N, V, 3) float32 array. Memory: the outputs plus O(J) per thread.
    morph_weights: (N, K) finite, each pose's morph weights (Model.set_morph_weights), or None
    (default): every pose with the model's current morph weights.
    ValueError for NaN or infinities (before anything is written); RangeError (a ValueError)
    naming the first pose float32 cannot hold (docs/conventions.md; the outputs are then
    partly written).
    """
    check_method(method)
    poses = np.asarray(poses)
    local = poses.ndim == 4
    pose_shape: Tuple[Optional[int], ...] = (None, model.num_joints, 4, 4) if local else (None, model.num_joints, 3)
    check_shape(poses, pose_shape, "poses")
    shape = (poses.shape[0], model.num_vertices, 3)
    if local:
        p = affine_array(poses, pose_shape, "poses").astype(np.float32)
    out = _alloc(shape, "the output") if out is None else out_array(out, shape)
    if not local:
        p = real_array(poses, pose_shape, "poses", finite=False)
    if normals or out_normals is not None:
        normals = True
        if out_normals is None:
            out_normals = _alloc(shape, "the normals")
        else:
            out_array(out_normals, shape, "out_normals")
    K = model.num_morph_targets
    if morph_weights is not None:
        mw = morph_weights_array(morph_weights, K, "morph_weights", leading=(shape[0],))
    elif K and model.morph_weights.any():
        mw = np.ascontiguousarray(np.broadcast_to(model.morph_weights, (shape[0], K)))
    else:
        mw = None
    try:  # the core refuses NaN and infinities itself, before writing anything
        _core.skin_batch(model._core, p, method, check_threads(threads), out, out_normals, mw)
    except RangeError as e:
        raise e.named(model._joint_names, "poses") from None
    except ValueError:
        real_array(poses, pose_shape, "poses")  # raises the precise reason
        raise
    return (out, out_normals) if normals else out


def save_obj(path: PathLike, vertices, faces) -> None:
    """Write ``v x y z`` lines for (V, 3) vertices and 1-based ``f a b c`` lines for (F, 3) faces."""
    v = real_array(vertices, (None, 3), "vertices")
    f = faces_array(faces, len(v))
    _core.save_obj(os.fspath(path), v, f)
