"""A skinned model: skeleton + mesh + weights + the current pose.

Loading is pyskin.loading's, the same code as the core's; this backend reads the
.skel/.obj/.attach triple with its own Python parsers (TRIPLE_PARSERS, pyskin.reference.parsers).
"""
from __future__ import annotations

import copy as _copy
import sys
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from pyskin import loading
from pyskin._checks import (
    FLOAT32_MAX,
    METHODS,
    affine_array,
    check_method,
    check_pose_range,
    check_threads,
    finite_scalar,
    joint_bounds,
    joint_index,
    model_arrays,
    out_array,
    real_array,
)
from pyskin.data import model_paths
from pyskin.extras import extras_of, set_extras
from pyskin.morph import dense_targets, morph_arrays, morph_weights_array

from .matrix_stack import MatrixStack
from .parsers import PathLike, load_attach, load_obj, load_skel
from .skinning import dqs, lbs
from .transforms import rotation_matrix

__all__ = ["METHODS", "Model", "load_arrays", "load_model", "model_paths", "skin_batch"]


def _area_weighted_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(V, 3): per vertex, the normalised sum of (v1-v0) x (v2-v0) over its faces."""
    normals = np.zeros_like(vertices)
    if len(faces):
        v0, v1, v2 = (vertices[faces[:, k]] for k in range(3))
        face_normals = np.cross(v1 - v0, v2 - v0)
        for k in range(3):
            np.add.at(normals, faces[:, k], face_normals)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)


class Model:
    """A skeleton, a triangle mesh bound to it, per-vertex weights and a current pose.

    Made by :meth:`from_arrays` (the constructor takes the same arguments) or
    :func:`load_model`. All transforms are (4, 4), row-major, acting on column vectors.
    Rotations are Euler angles in radians with ``R = Rx @ Ry @ Rz``; a joint's posed local
    transform is ``rest_local[j] @ [[R, 0], [0, 1]]`` or given directly (set_local_transforms).
    """

    def __init__(self, parents, rest_local, vertices, faces, weights, *, inverse_bind=None,
                 joint_names: Optional[Sequence[str]] = None, source_nodes=None, normalize: bool = False,
                 name: str = "model", paths: Optional[Dict[str, Path]] = None, columns=None,
                 morph_targets=None, morph_names: Optional[Sequence[str]] = None, morph_weights=None) -> None:
        a = model_arrays(parents, rest_local, vertices, faces, weights, inverse_bind, joint_names, source_nodes, paths,
                         columns)
        m = morph_arrays(morph_targets, morph_names, morph_weights, len(a.vertices))
        self._morph = m
        # Dense (K, V, 3) deltas: v = v_bind + sum_k w_k d_k, n = n_bind + sum_k w_k dn_k.
        self._morph_dp, self._morph_dn = dense_targets(m, len(a.vertices))
        self._morph_names = m.names
        self._morph_weights = m.weights.copy()
        num_joints, num_vertices = len(a.parents), len(a.vertices)
        # Weight column c is (joint columns[c], inverse bind matrix _column_inv[c]); one per joint by default.
        self._columns = np.arange(num_joints, dtype=np.int32) if a.columns is None else a.columns.copy()
        self._columns.setflags(write=False)
        counts = a.weight_offsets[1:].astype(np.int64) - a.weight_offsets[:-1]
        rows = np.repeat(np.arange(num_vertices), counts)
        dense = np.zeros((num_vertices, len(self._columns)))
        dense[rows, a.weight_joints] = a.weights
        sums = dense.sum(axis=1)
        errors = np.abs(sums - 1.0)
        self._max_row_error = float(errors.max(initial=0.0))
        self._rows_renormalised = int(np.count_nonzero(errors > 1e-6)) if normalize else 0
        weights = (dense / sums[:, None] if normalize else dense).astype(np.float32)

        self.name = str(name)
        self.paths: Dict[str, Path] = dict(paths or {})
        set_extras(self)  # clips, notes, material: what the file carried beyond the model
        self._parents = a.parents
        self._rest_local = a.rest_local
        self._vertices = a.vertices
        self._faces = a.faces
        self._weights = weights
        # Skinning works in float64 on exactly the stored (float32) data.
        self._p64 = a.vertices.astype(np.float64)
        self._w64 = weights.astype(np.float64)
        self._normals = _area_weighted_normals(self._p64, self._faces).astype(np.float32)
        self._n64 = self._normals.astype(np.float64)
        self._joint_names = a.joint_names
        self._source_nodes = (np.arange(num_joints, dtype=np.int32) if a.source_nodes is None
                              else a.source_nodes.copy())
        self._source_nodes.setflags(write=False)
        self._children: List[List[int]] = [[] for _ in range(num_joints)]
        self._roots: List[int] = []
        for j in range(num_joints):
            if a.parents[j] == -1:
                self._roots.append(j)
            else:
                self._children[int(a.parents[j])].append(j)
        self._pose = np.zeros((num_joints, 3))
        self._root_translation = np.zeros(3)
        # Joints posed by a local transform given directly: _local[j] where _use_local[j].
        self._local = np.tile(np.eye(4), (num_joints, 1, 1))
        self._use_local = np.zeros(num_joints, bool)
        self._explicit_inverse_bind = a.inverse_bind is not None
        if a.inverse_bind is None:
            bind = self._walk(np.zeros((num_joints, 3)), np.zeros(3))
            self._bind = bind
            self._bind_inv = np.linalg.inv(bind)
            self._column_inv = self._bind_inv[self._columns]
        elif a.columns is None:
            self._bind_inv = a.inverse_bind
            self._bind = np.linalg.inv(a.inverse_bind)
            self._column_inv = self._bind_inv
        else:  # a joint's bind: the inverse of its first column's inverse bind, else its rest pose's
            self._column_inv = a.inverse_bind
            self._bind = self._walk(np.zeros((num_joints, 3)), np.zeros(3))
            first = np.full(num_joints, -1)
            for c in range(len(self._columns) - 1, -1, -1):
                first[self._columns[c]] = c
            has = first >= 0
            self._bind[has] = np.linalg.inv(a.inverse_bind[first[has]])
            self._bind_inv = np.linalg.inv(self._bind)
            self._bind_inv[has] = a.inverse_bind[first[has]]

    @classmethod
    def from_arrays(cls, parents, rest_local, vertices, faces, weights, *, inverse_bind=None,
                    joint_names: Optional[Sequence[str]] = None, source_nodes=None, normalize: bool = False,
                    name: str = "model", paths: Optional[Dict[str, Path]] = None, columns=None,
                    morph_targets=None, morph_names: Optional[Sequence[str]] = None, morph_weights=None) -> Model:
        """A model built from arrays; every reader (load_model) ends here.

        parents: (J,) int, each -1 (a root; several make a forest) or ``0 <= parents[j] < j``.
        rest_local: each joint's rest transform relative to its parent, either (J, 4, 4) affine
            transforms (invertible 3x3 with a positive determinant) or (J, 3) translations with
            identity rotations (.skel offsets). A pose's rotation R_j gives the local transform
            ``rest_local[j] @ [[R_j, 0], [0, 1]]``.
        inverse_bind: (J, 4, 4) world-to-joint bind transforms used as given, or None: the
            inverse of the rest pose's joint-to-world.
        joint_names: J unique strings, or None ("joint 0", ...); source_nodes: (J,) unique
            ints >= 0, or None (0 .. J-1).
        vertices: (V, 3) float bind-pose positions (stored as float32); V = 0 is a skeleton
            without a mesh.
        faces: (F, 3) int triangles, indices into vertices; F may be 0.
        weights: (V, J) dense, or the CSR tuple (offsets (V+1,), joints (nnz,), weights (nnz,))
            that weights_sparse() returns. Finite, >= 0, each vertex with a positive sum.
        normalize: divide each row by its sum; rows_renormalised and max_row_error describe
            the rows as given.
        name, paths: a label and the files the arrays came from.
        columns: (C,) the joint of each weight column (weights (V, C), inverse_bind (C, 4, 4)),
            or None: one column per joint.
        morph_targets, morph_names, morph_weights: the morph targets (pyskin.morph.morph_arrays:
            (K, V, 3) position deltas, a (dpositions, dnormals) pair or the sparse tuple
            morph_targets() returns), their K labels and (K,) starting weights.
        ValueError names the array at fault and what is wrong with it.
        """
        return cls(parents, rest_local, vertices, faces, weights, inverse_bind=inverse_bind, joint_names=joint_names,
                   source_nodes=source_nodes, normalize=normalize, name=name, paths=paths, columns=columns,
                   morph_targets=morph_targets, morph_names=morph_names, morph_weights=morph_weights)

    # ---- morph targets ----
    @property
    def num_morph_targets(self) -> int:
        """K, the number of morph targets."""
        return self._morph.num_targets

    @property
    def morph_names(self) -> Tuple[str, ...]:
        """(K,) each target's label."""
        return self._morph_names

    @property
    def morph_weights(self) -> np.ndarray:
        """(K,) float32, a new array: the current morph weights."""
        return self._morph_weights.copy()

    def set_morph_weights(self, weights) -> None:
        """Set the (K,) finite morph weights (ValueError otherwise, or when a morphed vertex or
        normal is beyond float32's range, and nothing changes)."""
        w = morph_weights_array(weights, self.num_morph_targets).copy()
        self._check_morphed(w, "morph weights")
        self._morph_weights = w

    def _check_morphed(self, weights: np.ndarray, what: str) -> None:
        p, n = self._morphed(weights)
        if not ((np.abs(p) <= FLOAT32_MAX).all() and (np.abs(n) <= FLOAT32_MAX).all()):
            raise ValueError(f"{what}: a morphed vertex or normal is beyond float32's range")

    def morph_targets(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(offsets (K+1,) uint32, vertices (nnz,) int32, dpositions (nnz, 3), dnormals (nnz, 3) float32)."""
        m = self._morph
        return m.offsets.copy(), m.vertices.copy(), m.dpositions.copy(), m.dnormals.copy()

    def _morphed(self, weights: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """(V, 3) float64 bind positions and normals morphed by (K,) weights."""
        if not weights.any():
            return self._p64, self._n64
        w = weights.astype(np.float64)
        return (self._p64 + np.einsum("k,kvc->vc", w, self._morph_dp),
                self._n64 + np.einsum("k,kvc->vc", w, self._morph_dn))

    # ---- read-only data (copies, so the model cannot be changed by accident) ----
    @property
    def num_joints(self) -> int:
        return len(self._parents)

    @property
    def num_vertices(self) -> int:
        return len(self._vertices)

    @property
    def num_faces(self) -> int:
        return len(self._faces)

    @property
    def parents(self) -> np.ndarray:
        """(J,) int32 parent indices, -1 for a root."""
        return self._parents.copy()

    @property
    def joint_names(self) -> List[str]:
        """J unique joint names."""
        return list(self._joint_names)

    @property
    def source_nodes(self) -> np.ndarray:
        """(J,) int32 (read-only): each joint's node index in its source file."""
        return self._source_nodes

    @property
    def explicit_inverse_bind(self) -> bool:
        """True if from_arrays was given inverse_bind."""
        return self._explicit_inverse_bind

    @property
    def num_columns(self) -> int:
        """C, the number of weight columns (J unless from_arrays was given columns)."""
        return len(self._columns)

    @property
    def columns(self) -> np.ndarray:
        """(C,) int32 (read-only): the joint of each weight column."""
        return self._columns

    def column_inverse_bind(self) -> np.ndarray:
        """(C, 4, 4) float64: each weight column's inverse bind matrix."""
        return self._column_inv.copy()

    @property
    def offsets(self) -> np.ndarray:
        """(J, 3) float64 rest translations relative to the parent."""
        return self._rest_local[:, :3, 3].copy()

    @property
    def rest_local(self) -> np.ndarray:
        """(J, 4, 4) float64 rest transforms relative to the parent (row-major)."""
        return self._rest_local.copy()

    @property
    def bind_vertices(self) -> np.ndarray:
        """(V, 3) float32 bind-pose positions."""
        return self._vertices.copy()

    @property
    def faces(self) -> np.ndarray:
        """(F, 3) int32 zero-based triangles."""
        return self._faces.copy()

    @property
    def bind_normals(self) -> np.ndarray:
        """(V, 3) float32 area-weighted unit vertex normals of the bind pose (0 if none)."""
        return self._normals.copy()

    def weights_dense(self) -> np.ndarray:
        """(V, C) float32 weights, one per weight column (per joint by default, the root's included)."""
        return self._weights.copy()

    def weights_sparse(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """CSR weights without zeros: offsets (V+1,) uint32, joints (nnz,) int32, weights (nnz,) float32."""
        rows, joints = np.nonzero(self._weights)  # row-major order: joints ascending per row
        offsets = np.zeros(self.num_vertices + 1, dtype=np.uint32)
        offsets[1:] = np.cumsum(np.bincount(rows, minlength=self.num_vertices))
        return offsets, joints.astype(np.int32), self._weights[rows, joints]

    @property
    def max_influences(self) -> int:
        """The largest number of joints with a nonzero weight on one vertex."""
        return int(np.count_nonzero(self._weights, axis=1).max(initial=0))

    @property
    def rows_renormalised(self) -> int:
        """How many .attach rows did not sum to 1 (within 1e-6) and were rescaled on load."""
        return self._rows_renormalised

    @property
    def max_row_error(self) -> float:
        """The largest |row sum - 1| of the weights as read, before normalisation."""
        return self._max_row_error

    def bounds(self) -> Tuple[np.ndarray, np.ndarray]:
        """(min (3,), max (3,)) float32 of the bind vertices; of the bind pose's joint positions
        when the model has no mesh (V = 0)."""
        if not self.num_vertices:
            return joint_bounds(self._bind)
        return self._vertices.min(axis=0), self._vertices.max(axis=0)

    def extent(self) -> float:
        """The diagonal of the bind mesh's bounding box (of the bind joints' when V = 0)."""
        lo, hi = self.bounds()
        return float(np.linalg.norm(hi.astype(np.float64) - lo))

    # ---- pose ----
    @property
    def pose(self) -> np.ndarray:
        """(J, 3) float64 copy of the per-joint Euler angles (rx, ry, rz), radians; 0 for a joint
        whose local transform was set directly."""
        return self._pose.copy()

    @pose.setter
    def pose(self, poses) -> None:
        self.set_pose(poses)

    @property
    def root_translation(self) -> np.ndarray:
        """(3,) float64 copy of the translation added to the root joint."""
        return self._root_translation.copy()

    def _commit(self, what: str, pose: np.ndarray, root_translation: np.ndarray, local: np.ndarray,
                use_local: np.ndarray) -> None:
        """Take this pose, unless float32 (the core's precision) cannot hold its transforms:
        RangeError then, as the core raises it (pyskin._checks.check_pose_range), and the model
        keeps its pose."""
        world = self._walk(pose, root_translation, local, use_local)
        with np.errstate(all="ignore"):
            skinning = world[self._columns] @ self._column_inv
        check_pose_range(world, skinning, what, self._joint_names, columns=self._column_list())
        self._pose, self._root_translation, self._local, self._use_local = pose, root_translation, local, use_local

    def set_rotation(self, j: int, rx: float, ry: float, rz: float) -> None:
        """Set joint j's rotation to ``Rx(rx) @ Ry(ry) @ Rz(rz)`` (radians)."""
        j = joint_index(j, self.num_joints)
        pose, use_local = self._pose.copy(), self._use_local.copy()
        pose[j] = (finite_scalar(rx, "rx"), finite_scalar(ry, "ry"), finite_scalar(rz, "rz"))
        use_local[j] = False
        self._commit("rotation", pose, self._root_translation, self._local, use_local)

    def set_pose(self, rotations) -> None:
        """Set every joint's rotation from a (J, 3) array of Euler angles in radians."""
        self._commit("pose", self._check_pose(rotations), self._root_translation, self._local,
                     np.zeros(self.num_joints, bool))

    def set_local_transforms(self, local) -> None:
        """Set every joint's posed local transform, (J, 4, 4) affine; ``pose`` then reports zeros
        (see pyskin.Model.set_local_transforms)."""
        self._commit("local transforms", np.zeros((self.num_joints, 3)), self._root_translation,
                     affine_array(local, (self.num_joints, 4, 4), "local transforms"), np.ones(self.num_joints, bool))

    def local_transforms(self) -> np.ndarray:
        """(J, 4, 4) float64: every joint's posed local transform, without the root translation."""
        return self._locals(self._pose, self._local, self._use_local)

    def rest_local_transforms(self) -> np.ndarray:
        """(J, 4, 4) float64 rest local transforms."""
        return self._rest_local.copy()

    def set_root_translation(self, t) -> None:
        """Set the (3,) translation added to the root joint's rest translation."""
        self._commit("root translation", self._pose, real_array(t, (3,), "root translation", dtype=np.float64),
                     self._local, self._use_local)

    def reset_pose(self) -> None:
        """All rotations zero and root translation zero (the bind pose)."""
        self._pose = np.zeros((self.num_joints, 3))
        self._root_translation = np.zeros(3)
        self._use_local[:] = False

    def _check_pose(self, poses) -> np.ndarray:
        return real_array(poses, (self.num_joints, 3), "pose", dtype=np.float64)

    # ---- transforms ----
    def _locals(self, pose: np.ndarray, given: Optional[np.ndarray] = None,
                use_given: Optional[np.ndarray] = None) -> np.ndarray:
        """(J, 4, 4) posed local transforms: given[j] where use_given[j], else
        rest_local[j] @ [[R_j, 0], [0, 1]] (the translation is kept)."""
        local = self._rest_local.copy()
        for j in range(self.num_joints):
            if use_given is not None and use_given[j]:
                local[j] = given[j]  # type: ignore[index]
            else:
                local[j, :3, :3] = self._rest_local[j, :3, :3] @ rotation_matrix(*pose[j])
        return local

    def _walk(self, pose: np.ndarray, root_translation: np.ndarray, given: Optional[np.ndarray] = None,
              use_given: Optional[np.ndarray] = None) -> np.ndarray:
        """(J, 4, 4) joint-to-world by a depth-first walk with a MatrixStack from each root."""
        num_joints = self.num_joints
        local = self._locals(pose, given, use_given)
        local[self._roots, :3, 3] += root_translation
        world = np.empty((num_joints, 4, 4))
        stack = MatrixStack()
        # Iterative form of: visit(j): push(L_j); world[j] = top; visit children; pop.
        todo = [(r, False) for r in reversed(self._roots)]
        while todo:
            j, leaving = todo.pop()
            if leaving:
                stack.pop()
                continue
            stack.push(local[j])
            world[j] = stack.top()
            todo.append((j, True))
            todo.extend((c, False) for c in reversed(self._children[j]))
        return world

    def joint_to_world(self) -> np.ndarray:
        """(J, 4, 4) float64 ``T_j`` for the current pose."""
        return self._walk(self._pose, self._root_translation, self._local, self._use_local)

    def bind_joint_to_world(self) -> np.ndarray:
        """(J, 4, 4) float64 ``B_j``: the walk with zero rotations and zero root translation."""
        return self._bind.copy()

    def bind_world_to_joint(self) -> np.ndarray:
        """(J, 4, 4) float64 ``inv(B_j)``."""
        return self._bind_inv.copy()

    def _skinning_matrices(self, pose, root_translation, given=None, use_given=None) -> np.ndarray:
        """(C, 4, 4): M_c = T_joint(c) @ IBM_c, one per weight column."""
        return self._walk(pose, root_translation, given, use_given)[self._columns] @ self._column_inv

    def _column_list(self) -> Optional[np.ndarray]:
        """The columns for check_pose_range: None when there is one per joint."""
        J = self.num_joints
        return None if len(self._columns) == J and np.array_equal(self._columns, np.arange(J)) else self._columns

    # ---- skinning ----
    def skin(self, method: str = "lbs", out: Optional[np.ndarray] = None) -> np.ndarray:
        """(V, 3) float32 skinned positions for the current pose ("lbs" or "dqs").

        If ``out`` (float32 (V, 3), C-contiguous) is given it is filled and returned.
        """
        method = check_method(method)
        if out is not None:
            out_array(out, (self.num_vertices, 3))
        M = self._skinning_matrices(self._pose, self._root_translation, self._local, self._use_local)
        positions = (lbs if method == "lbs" else dqs)(M, self._w64, self._morphed(self._morph_weights)[0])
        if out is None:
            return np.ascontiguousarray(positions, dtype=np.float32)
        out[...] = positions
        return out

    def skin_normals(self, method: str = "lbs", out: Optional[np.ndarray] = None) -> np.ndarray:
        """(V, 3) float32 unit normals for the current pose ("lbs" or "dqs").

        LBS: ``normalize(cof(A3) @ n)`` of the blended 3x3; DQS: ``normalize(rotate(b0, n))``.
        """
        return self.skin_with_normals(method, out_normals=out)[1]

    def skin_with_normals(
        self, method: str = "lbs", out: Optional[np.ndarray] = None,
        out_normals: Optional[np.ndarray] = None,
    ) -> Tuple[np.ndarray, np.ndarray]:
        """Positions and unit normals, (V, 3) float32 each, for the current pose."""
        method = check_method(method)
        shape = (self.num_vertices, 3)
        out = np.empty(shape, np.float32) if out is None else out_array(out, shape)
        if out_normals is None:
            out_normals = np.empty(shape, np.float32)
        else:
            out_array(out_normals, shape, "out_normals")
        M = self._skinning_matrices(self._pose, self._root_translation, self._local, self._use_local)
        bind_p, bind_n = self._morphed(self._morph_weights)
        out[...], out_normals[...] = (lbs if method == "lbs" else dqs)(M, self._w64, bind_p, bind_n)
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
        """An independent copy, current pose included."""
        return _copy.deepcopy(self)

    def __repr__(self) -> str:
        return (f"Model(name={self.name!r}, num_joints={self.num_joints}, "
                f"num_vertices={self.num_vertices}, num_faces={self.num_faces})")


def skin_batch(model: Model, poses, method: str = "lbs", threads=None, out=None, normals: bool = False,
               out_normals=None, morph_weights=None):
    """Skin many poses at once: (N, J, 3) radians or (N, J, 4, 4) local transforms (as
    Model.set_local_transforms takes them) -> (N, V, 3) float32 positions.

    Uses the model's root translation; the model's own pose is not changed. ``threads``
    (None or a positive int) is checked like the C++ backend's and otherwise ignored. ``out``, if given, must be a
    float32 (N, V, 3) C-contiguous array; it is filled and returned. With ``normals`` (or an
    ``out_normals`` array) the skinned normals are returned too, as ``(positions, normals)``.
    morph_weights: (N, K) each pose's morph weights, or None: the model's current ones.
    """
    method = check_method(method)
    check_threads(threads)
    local = np.ndim(poses) == 4
    if local:
        p = affine_array(poses, (None, model.num_joints, 4, 4), "poses")
    else:
        p = real_array(poses, (None, model.num_joints, 3), "poses", dtype=np.float64)
    result_shape = (len(p), model.num_vertices, 3)
    K = model.num_morph_targets
    mw = (np.broadcast_to(model._morph_weights, (len(p), K)) if morph_weights is None
          else morph_weights_array(morph_weights, K, "morph_weights", leading=(len(p),)))
    out = np.empty(result_shape, dtype=np.float32) if out is None else out_array(out, result_shape)
    want_normals = normals or out_normals is not None
    if want_normals:
        out_normals = (np.empty(result_shape, dtype=np.float32) if out_normals is None
                       else out_array(out_normals, result_shape, "out_normals"))
    skin = lbs if method == "lbs" else dqs
    zeros, every = np.zeros((model.num_joints, 3)), np.ones(model.num_joints, bool)
    for n, pose in enumerate(p):
        if local:
            world = model._walk(zeros, model._root_translation, pose, every)
        else:
            world = model._walk(pose, model._root_translation)
        with np.errstate(all="ignore"):
            M = world[model._columns] @ model._column_inv
        check_pose_range(world, M, "poses", model._joint_names, pose=n, columns=model._column_list())
        model._check_morphed(mw[n], f"pose {n}: the morph weights")
        bind_p, bind_n = model._morphed(mw[n])
        if want_normals:
            out[n], out_normals[n] = skin(M, model._w64, bind_p, bind_n)
        else:
            out[n] = skin(M, model._w64, bind_p)
    return (out, out_normals) if want_normals else out


# The .skel/.obj/.attach triple, read by the Python parsers (the weights as the .attach file has them).
TRIPLE_PARSERS = loading.TripleParsers(skel=load_skel, obj=load_obj,
                                       attach=lambda path, J, V: load_attach(path, J, V, normalize=False))
_BACKEND = sys.modules[__name__]  # this module (Model, TRIPLE_PARSERS) as pyskin.loading's backend


def load_arrays(path: PathLike) -> Dict[str, Any]:
    """Read a model's files into the keyword arguments of Model.from_arrays (parents,
    rest_local, vertices, faces, weights, name, paths); the weights are as the files have them.

    ``Model.from_arrays(**load_arrays(path), normalize=True)`` is ``load_model(path)`` without
    the extras (clips, parts, notes, material).
    """
    return loading.load_arrays(path, _BACKEND)


def load_model(path: PathLike, normalize: bool = True, skin: Optional[int] = None) -> Model:
    """Load ``stem.skel``, ``stem.obj`` and ``stem.attach`` into a :class:`Model`.

    ``path`` is the common stem (``models/foo``), any one of the three files, or a bundled
    model's name (``"humanoid"``; a path that exists wins, see model_paths). A missing
    file raises FileNotFoundError naming it; a bad file raises ParseError. ``normalize``
    divides each weight row by its sum; False keeps the raw weights. A .gltf / .glb file gives
    its default scene (every mesh, model.parts; ``skin=N``: skins[N]'s meshes only), with the file's
    clips, material and notes (pyskin.extras); a .bvh file a
    skeleton without a mesh and the file's motion as model.clips[0]. pyskin.loading.load with
    this backend.
    """
    return loading.load(path, _BACKEND, normalize=normalize, skin=skin)
