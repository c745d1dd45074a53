"""Headless rendering with the C++ software rasterizer: images and heat maps (drawing only:
the ``pyskin render`` command, which writes PNG files, is in pyskin.cli).

>>> import pyskin
>>> model = pyskin.load_model("humanoid")
>>> model.set_rotation(5, 0.0, 0.0, -0.8)
>>> img = pyskin.render(model, 640, 480, show_skeleton=True)   # (480, 640, 4) uint8

Images are RGBA, row 0 at the top. Cameras follow pyskin.camera (OpenGL conventions).

Skeleton size: the 6.837 course draws joints as spheres of radius 0.025 and bones as boxes
0.025 wide, for models whose bind-mesh bounding box has a diagonal of about 1.12 (the
course's Model1). pyskin keeps that look at any scale: both sizes are multiplied by
``skeleton_scale(model) = bbox_diagonal(bind vertices) / COURSE_EXTENT``. Those are the
largest sizes: skeleton_style sizes each sphere and box from its own bones (skeleton_sizes), so
short bones such as fingers get small joints that stay apart.
"""
from __future__ import annotations

import math
from typing import List, Optional, Tuple

import numpy as np

from . import _core
from ._checks import check_shape, index_array, out_array, real_array
from .camera import Camera

__all__ = [
    "COURSE_EXTENT",
    "JOINT_RADIUS",
    "BONE_WIDTH",
    "BACKGROUND",
    "Renderer",
    "Shading",
    "RenderSettings",
    "SkeletonStyle",
    "render",
    "default_camera",
    "skeleton_scale",
    "diverging_colormap",
    "distortion_colors",
    "method_difference_colors",
    "skeleton_style",
    "skeleton_sizes",
    "material_arguments",
    "material_groups",
    "render_settings",
    "is_closed_mesh",
    "heat_colormap",
    "weight_colors",
    "influence_colors",
    "INFLUENCE_PALETTE",
]

Shading = _core.Shading
RenderSettings = _core.RenderSettings
SkeletonStyle = _core.SkeletonStyle

COURSE_EXTENT = 1.12
"""Bounding-box diagonal of the 6.837 course models, the scale at which JOINT_RADIUS applies."""
JOINT_RADIUS = 0.025
BONE_WIDTH = 0.025
BONE_FRACTION = 0.3
"""Joint radius / shortest bone at the joint, and bone width / bone length (skeleton_sizes)."""
MIN_SIZE_FRACTION = 0.15
"""The smallest per-bone size, as a fraction of JOINT_RADIUS or BONE_WIDTH at the model's scale."""
BACKGROUND = ((0.34, 0.36, 0.41), (0.13, 0.13, 0.15))
"""(top, bottom) RGB of the background gradient."""

_SHADINGS = {"smooth": Shading.SMOOTH, "flat": Shading.FLAT}


class Renderer:
    """A framebuffer and a rasterizer that persist between frames.

    Drawing at an unchanged size allocates nothing in C++. Every array is checked here
    before it reaches C++: a wrong shape raises ValueError naming the shape.
    """

    def __init__(self, width: int, height: int, threads: int = 0) -> None:
        w, h = _check_size(width, height)
        self._fb = _core.Framebuffer(w, h)
        self._raster = _core.Rasterizer()
        self.threads = threads

    @property
    def threads(self) -> int:
        """Threads a big draw (>= 4096 faces) uses: 0 for one per idle core, else exactly that
        many. The picture is the same bits whatever the count (pixels see their triangles in
        face order)."""
        return self._raster.threads

    @threads.setter
    def threads(self, value: int) -> None:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
            raise ValueError(f"threads must be an int >= 0, got {value!r}")
        self._raster.threads = int(value)

    @property
    def width(self) -> int:
        return self._fb.width

    @property
    def height(self) -> int:
        return self._fb.height

    @property
    def aspect(self) -> float:
        return self._fb.width / max(self._fb.height, 1)

    def resize(self, width: int, height: int) -> None:
        """Change the size (free when unchanged). The picture is undefined until cleared."""
        self._fb.resize(*_check_size(width, height))

    def clear(self, top=BACKGROUND[0], bottom=BACKGROUND[1]) -> None:
        """Fill with a vertical gradient (RGB in [0, 1], top row to bottom row); reset depth."""
        self._fb.clear(_rgb(top, "top"), _rgb(bottom, "bottom"))

    def draw_mesh(self, positions, faces, view, proj, *, normals=None, colors=None,
                  settings: Optional[RenderSettings] = None, texcoords=None, texture=None,
                  base_color_factor=None, sampler: Optional[dict] = None) -> None:
        """Draw a triangle mesh with the z-buffer.

        positions: (V, 3) float world positions. faces: (F, 3) int vertex indices.
        normals: (V, 3) float, or None to shade flat. colors: (V, 3) RGB in [0, 1], or None
        for settings.base_color (white when textured). view, proj: (4, 4) row-major
        (Camera.view_matrix() and Camera.projection_matrix(aspect)). A face index outside
        [0, V) raises ValueError.

        Base colour (docs/conventions.md, "Texturing"): texcoords (V, 2) float, u right and
        v DOWN the image (glTF TEXCOORD_0); texture (H, W, 4) uint8 RGBA, row 0 at v = 0,
        sampled bilinearly with wrap REPEAT and perspective-correct (u, v); its bytes are
        used as they are (no sRGB decode). base_color_factor: (4,) RGBA multiplying the albedo
        (alpha unused), None for 1. sampler: how the texture is sampled, a glTF sampler dict
        (``wrapS`` / ``wrapT``: 10497 REPEAT, 33071 CLAMP_TO_EDGE, 33648 MIRRORED_REPEAT;
        ``magFilter``: 9729 LINEAR or 9728 NEAREST; absent keys take glTF's defaults, REPEAT and
        bilinear; minFilter is not used: there are no mipmaps). A texture without texcoords
        raises ValueError.
        """
        p = real_array(positions, (None, 3), "positions")
        f = index_array(faces, (None, 3), "faces")
        n = None if normals is None else real_array(normals, (len(p), 3), "normals")
        c = None if colors is None else real_array(colors, (len(p), 3), "colors")
        uv = None if texcoords is None else real_array(texcoords, (len(p), 2), "texcoords")
        tex = None if texture is None else _texture(texture)
        if tex is not None and uv is None:
            raise ValueError("a texture needs texcoords (V, 2); got texcoords=None")
        k = (1.0, 1.0, 1.0, 1.0)
        if base_color_factor is not None:
            r, g, b, a = (float(x) for x in real_array(base_color_factor, (4,), "base_color_factor"))
            k = (r, g, b, a)
        wrap_s, wrap_t, nearest = _sampler(sampler)
        self._raster.draw_mesh(self._fb, p, f, n, c, _mat4(view, "view"), _mat4(proj, "proj"),
                               settings if settings is not None else RenderSettings(), uv, tex, k,
                               wrap_s, wrap_t, nearest)

    def draw_skeleton(self, joint_to_world, parents, view, proj, style: Optional[SkeletonStyle] = None,
                      settings: Optional[RenderSettings] = None) -> None:
        """Draw a sphere per joint and a box per bone (see the module docstring for sizes).

        joint_to_world: (J, 4, 4) row-major joint-to-world transforms. parents: (J,) int,
        -1 for the root. style.on_top (default True) keeps the skeleton in front of the mesh.
        """
        par = index_array(parents, (None,), "parents")
        t = real_array(joint_to_world, (len(par), 4, 4), "joint_to_world")
        self._raster.draw_skeleton(self._fb, t, par, _mat4(view, "view"), _mat4(proj, "proj"),
                                   style if style is not None else SkeletonStyle(),
                                   settings if settings is not None else RenderSettings())

    def read_rgba8(self, out: Optional[np.ndarray] = None) -> np.ndarray:
        """The picture as (H, W, 4) uint8 RGBA, row 0 at the top (into ``out`` if given)."""
        shape = (self.height, self.width, 4)
        if out is None:
            out = np.empty(shape, np.uint8)
        else:
            out_array(out, shape, dtype=np.uint8)
        self._fb.read_rgba8(out)
        return out

    def read_rgba_f32(self, out: np.ndarray) -> np.ndarray:
        """Write the picture as float32 RGBA in [0, 1] into ``out`` (H*W*4 items, any shape:
        a Dear PyGui raw texture buffer is flat) and return it."""
        if not isinstance(out, np.ndarray) or out.dtype != np.float32:
            raise ValueError(f"out must be a float32 numpy array, got {getattr(out, 'dtype', type(out))}")
        if out.size != self.height * self.width * 4 or not out.flags.c_contiguous or not out.flags.writeable:
            raise ValueError(f"out must be writeable and C-contiguous with {self.height}*{self.width}*4 "
                             f"items, got shape {out.shape}")
        self._fb.read_rgba_f32(out)
        return out

    def read_depth(self) -> np.ndarray:
        """(H, W) float32 NDC depth, 1.0 where nothing was drawn."""
        out = np.empty((self.height, self.width), np.float32)
        self._fb.read_depth(out)
        return out


# -- model rendering ---------------------------------------------------------------------------

_FLOAT32_MAX = float(np.finfo(np.float32).max)

def default_camera(model, aspect: float = 4.0 / 3.0) -> Camera:
    """A 3/4 front view (30 degrees to the model's left, 12 degrees above) framing the bind mesh,
    or, for a model without a mesh (V = 0, a BVH skeleton), its joints where the current pose
    puts them (a motion capture clip walks away from the rest pose's place)."""
    cam = Camera(yaw=math.radians(30.0), pitch=math.radians(12.0))
    if model.num_vertices:
        v = np.asarray(model.bind_vertices)
    else:
        v = np.asarray(model.joint_to_world(), np.float64)[:, :3, 3]
    cam.fit(v.min(axis=0), v.max(axis=0), aspect)
    return cam


def skeleton_scale(model) -> float:
    """bbox diagonal of the bind vertices / COURSE_EXTENT (1 for the course models); of the bind
    joints when the model has no mesh (model.extent() is that for V = 0)."""
    return model.extent() / COURSE_EXTENT


def skeleton_sizes(model) -> Tuple[np.ndarray, np.ndarray]:
    """(joint radii (J,), bone widths (J,)) in world units, each bone's from its own length.

    A joint's sphere has radius BONE_FRACTION (0.3) of the shortest nonzero bone that starts or
    ends at it, so the spheres at the two ends of a bone leave at least 40% of it bare and a
    hand's finger joints stay apart; a bone's box (widths[j]: the bone from j's parent to j) is
    BONE_FRACTION of its length wide. Both are clamped to [MIN_SIZE_FRACTION, 1] (0.15 to 1)
    times the course's size at the model's scale (JOINT_RADIUS or BONE_WIDTH times
    skeleton_scale): a long bone keeps the course look, a tiny one stays visible. A joint with
    no nonzero bone gets the full size. Lengths are those of the current pose."""
    world = np.asarray(model.joint_to_world(), np.float64)[:, :3, 3]
    parents = np.asarray(model.parents, np.int64)
    J = len(parents)
    s = skeleton_scale(model)
    radius, width = JOINT_RADIUS * s, BONE_WIDTH * s
    child = np.flatnonzero(parents >= 0)
    length = np.zeros(J)
    length[child] = np.linalg.norm(world[child] - world[parents[child]], axis=1)
    shortest = np.full(J, np.inf)
    bones = child[length[child] > 0.0]
    np.minimum.at(shortest, bones, length[bones])
    np.minimum.at(shortest, parents[bones], length[bones])
    radii = np.where(np.isfinite(shortest), np.clip(BONE_FRACTION * shortest, MIN_SIZE_FRACTION * radius, radius),
                     radius)
    widths = np.where(length > 0.0, np.clip(BONE_FRACTION * length, MIN_SIZE_FRACTION * width, width), width)
    return radii.astype(np.float32), widths.astype(np.float32)


def skeleton_style(model, selected_joint: Optional[int] = None, on_top: bool = True,
                   per_bone: bool = True) -> SkeletonStyle:
    """The course's joint spheres and bone boxes, scaled with the model (see skeleton_scale);
    per_bone (default): each sized from its bones' lengths (skeleton_sizes), else all alike."""
    style = SkeletonStyle()
    s = skeleton_scale(model)
    style.joint_radius = JOINT_RADIUS * s
    style.bone_width = BONE_WIDTH * s
    if per_bone and model.num_joints:
        radii, widths = skeleton_sizes(model)
        style.joint_radii = radii.tolist()
        style.bone_widths = widths.tolist()
    style.selected_joint = -1 if selected_joint is None else int(selected_joint)
    style.on_top = bool(on_top)
    return style


def is_closed_mesh(faces) -> bool:
    """True if the (F, 3) faces form closed, consistently wound surfaces: every directed edge
    (a, b) occurs exactly once and so does (b, a). From outside such a mesh no back face is
    ever visible, so culling them changes nothing in the picture and halves the work."""
    f = index_array(faces, (None, 3), "faces").astype(np.int64)
    if f.size == 0:
        return False
    a = f.reshape(-1)
    b = f[:, [1, 2, 0]].reshape(-1)
    n = int(a.max()) + 1
    edges = np.sort(a * n + b)
    if np.any(edges[1:] == edges[:-1]):
        return False  # an edge used twice in the same direction
    return bool(np.array_equal(edges, np.sort(b * n + a)))


def render_settings(shading: str = "smooth", wireframe: bool = False, vertex_colors: bool = False,
                    cull_back_faces: bool = False) -> RenderSettings:
    """RenderSettings for a shading name ("smooth" or "flat"). With vertex colours (heat
    maps) the lighting is softened so the colours stay readable. cull_back_faces: only for
    closed meshes (is_closed_mesh), where it saves time without changing the picture."""
    if shading not in _SHADINGS:
        raise ValueError(f"shading must be 'smooth' or 'flat', got {shading!r}")
    s = RenderSettings()
    s.shading = _SHADINGS[shading]
    s.cull_back_faces = bool(cull_back_faces)
    s.wireframe = bool(wireframe)
    s.wire_width = 0.4  # ~1 px lines: each of the two faces along an edge draws half
    if vertex_colors:
        s.ambient = (0.45, 0.45, 0.45)
        s.key_color = (0.55, 0.55, 0.55)
        s.fill_color = (0.15, 0.15, 0.15)
        s.specular = 0.08
    return s


def render(model, width: int, height: int, camera: Optional[Camera] = None, *, method: str = "lbs",
           show_mesh: bool = True, show_skeleton: bool = False, wireframe: bool = False,
           shading: str = "smooth", colors=None, selected_joint: Optional[int] = None,
           out: Optional[np.ndarray] = None, textured: bool = True) -> np.ndarray:
    """Render a model in its current pose: (height, width, 4) uint8 RGBA, row 0 at the top.

    camera: None for default_camera(model). method: "lbs" or "dqs". show_mesh/show_skeleton
    choose what is drawn (the skeleton is drawn in front of the mesh; a model without a mesh,
    V = 0, draws its skeleton when either is set). wireframe draws the
    triangle edges over the mesh. shading: "smooth" or "flat". colors: (V, 3) RGB in [0, 1]
    per vertex (see weight_colors, influence_colors). selected_joint: index drawn highlighted.
    out: optional (height, width, 4) uint8 C-contiguous array to fill and return.
    textured: draw the model's base colour (``model.base_color_texture`` over
    ``model.texcoords``, times ``model.base_color_factor``) where it has one; False, or
    ``colors`` given, draws the plain surface as for models without a material (so does a
    model whose only base colour is a white factor).
    """
    w, h = _check_size(width, height)
    cam = camera if camera is not None else default_camera(model, w / h)
    r = Renderer(w, h)
    r.clear()
    view, proj = cam.view_matrix(), cam.projection_matrix(w / h)
    if not (np.abs(view) <= _FLOAT32_MAX).all() or not (np.abs(proj) <= _FLOAT32_MAX).all():
        raise ValueError(f"the camera's view of {model.name} (its size {model.extent():.3g}, at "
                         f"{np.array2string(cam.target, precision=3)}) is beyond float32's range (3.4e38), the "
                         "rasterizer's precision; move the model nearer the origin or scale it down")
    if show_mesh and model.num_vertices:  # a model without a mesh draws only its skeleton
        positions, normals = model.skin_with_normals(method)
        settings = render_settings(shading, wireframe, colors is not None, is_closed_mesh(model.faces))
        groups = material_groups(model) if textured and colors is None else [(model.faces, {})]
        if any(material for _, material in groups):
            settings.base_color = (1.0, 1.0, 1.0)  # the factor alone is the albedo
        for faces, material in groups:
            r.draw_mesh(positions, faces, view, proj, normals=normals, colors=colors, settings=settings, **material)
    if show_skeleton or (show_mesh and not model.num_vertices):  # no mesh: its bones stand in for it
        if selected_joint is not None and not 0 <= int(selected_joint) < model.num_joints:
            raise IndexError(f"selected joint {selected_joint} out of range for {model.num_joints} joints")
        r.draw_skeleton(model.joint_to_world(), model.parents, view, proj,
                        skeleton_style(model, selected_joint, on_top=show_mesh and model.num_vertices > 0))
    return r.read_rgba8(out)


# -- per-vertex colours ------------------------------------------------------------------------

_HEAT_STOPS = np.array([0.0, 0.25, 0.5, 0.75, 1.0])
_HEAT_RGB = np.array([
    [0.24, 0.30, 0.58],   # 0: slate blue (no influence)
    [0.15, 0.50, 0.85],
    [0.30, 0.78, 0.45],
    [0.96, 0.80, 0.22],
    [0.88, 0.18, 0.12],   # 1: red (full influence)
])

INFLUENCE_PALETTE = np.array([
    [0.45, 0.45, 0.45],   # 0 influences (should not happen)
    [0.20, 0.40, 0.85],   # 1
    [0.25, 0.75, 0.40],   # 2
    [0.95, 0.80, 0.20],   # 3
    [0.95, 0.45, 0.15],   # 4
    [0.85, 0.15, 0.35],   # 5 or more
], np.float32)
"""RGB per influence count (row k = k influences; the last row is for that many or more)."""


def heat_colormap(values) -> np.ndarray:
    """Map values in [0, 1] (clipped) to (N, 3) float32 RGB: dark blue -> cyan -> green ->
    yellow -> red."""
    v = np.clip(np.asarray(values, np.float64).reshape(-1), 0.0, 1.0)
    rgb = np.stack([np.interp(v, _HEAT_STOPS, _HEAT_RGB[:, k]) for k in range(3)], axis=1)
    return rgb.astype(np.float32)


def weight_colors(model, joint: int) -> np.ndarray:
    """(V, 3) float32 heat map of each vertex's weight for ``joint`` (IndexError if out of range)."""
    if not 0 <= int(joint) < model.num_joints:
        raise IndexError(f"joint {joint} out of range for {model.num_joints} joints")
    return heat_colormap(np.asarray(model.weights_dense())[:, int(joint)])


def influence_colors(model) -> np.ndarray:
    """(V, 3) float32: each vertex coloured by its number of non-zero weights
    (INFLUENCE_PALETTE)."""
    counts = np.count_nonzero(np.asarray(model.weights_dense()) > 0.0, axis=1)
    return INFLUENCE_PALETTE[np.minimum(counts, len(INFLUENCE_PALETTE) - 1)].copy()


DISTORTION_RANGE = 0.5
"""distortion_colors saturates at this relative volume change (-50% deep blue, +50% deep red)."""
DIFFERENCE_RANGE = 0.02
"""method_difference_colors saturates at this distance, as a fraction of the model's size."""

_DIVERGING_STOPS = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])
_DIVERGING_RGB = np.array([
    [0.10, 0.25, 0.80],   # -1: volume lost (deep blue)
    [0.45, 0.62, 0.92],
    [0.86, 0.86, 0.86],   # 0: as rigid
    [0.95, 0.58, 0.45],
    [0.82, 0.13, 0.12],   # +1: volume gained (deep red)
])


def diverging_colormap(values) -> np.ndarray:
    """Map values in [-1, 1] (clipped) to (N, 3) float32 RGB: blue -> light grey (0) -> red."""
    v = np.clip(np.asarray(values, np.float64).reshape(-1), -1.0, 1.0)
    rgb = np.stack([np.interp(v, _DIVERGING_STOPS, _DIVERGING_RGB[:, k]) for k in range(3)], axis=1)
    return rgb.astype(np.float32)


def distortion_colors(model, method: str = "lbs") -> np.ndarray:
    """(V, 3) float32: each vertex by the local volume change of ``method``'s skin of the
    model's current pose (pyskin.distortion's volume; blue lost, red gained, saturating at
    DISTORTION_RANGE)."""
    from .distortion import distortion
    return diverging_colormap(distortion(model, model.skin(method)).volume / DISTORTION_RANGE)


def method_difference_colors(model) -> np.ndarray:
    """(V, 3) float32 heat map of where LBS and DQS place each vertex apart in the current
    pose: |p_lbs - p_dqs| / model size, saturating at DIFFERENCE_RANGE."""
    gap = np.linalg.norm(np.asarray(model.skin("lbs"), np.float64) - np.asarray(model.skin("dqs"), np.float64), axis=1)
    return heat_colormap(gap / (DIFFERENCE_RANGE * max(float(model.extent()), 1e-12)))


# -- helpers -----------------------------------------------------------------------------------

def _check_size(width, height) -> Tuple[int, int]:
    try:
        w, h = int(width), int(height)
    except (TypeError, ValueError):
        raise ValueError(f"width and height must be integers, got {width!r} x {height!r}") from None
    if w != width or h != height or w < 1 or h < 1:
        raise ValueError(f"width and height must be positive integers, got {width!r} x {height!r}")
    return w, h


WRAPS = (10497, 33071, 33648)   # glTF sampler wrap modes: REPEAT, CLAMP_TO_EDGE, MIRRORED_REPEAT
FILTERS = (9728, 9729)          # glTF magFilter: NEAREST, LINEAR


def _sampler(sampler: Optional[dict]) -> Tuple[int, int, bool]:
    """(wrap_s, wrap_t, nearest) of a glTF sampler dict (None: the defaults)."""
    s = sampler or {}
    wrap_s, wrap_t, mag = s.get("wrapS", 10497), s.get("wrapT", 10497), s.get("magFilter", 9729)
    for name, value, allowed in (("wrapS", wrap_s, WRAPS), ("wrapT", wrap_t, WRAPS), ("magFilter", mag, FILTERS)):
        if value not in allowed or isinstance(value, bool):
            raise ValueError(f"sampler {name} must be one of {', '.join(map(str, allowed))}, got {value!r}")
    return int(wrap_s), int(wrap_t), mag == 9728


def _texture(value) -> np.ndarray:
    """An (H, W, 4) uint8 RGBA image, C-contiguous (copied if it is not)."""
    arr = np.asarray(value)
    if arr.dtype != np.uint8:
        raise ValueError(f"texture must be uint8 RGBA (H, W, 4), got dtype {arr.dtype} shape {arr.shape}")
    check_shape(arr, (None, None, 4), "texture")
    if arr.shape[0] < 1 or arr.shape[1] < 1:
        raise ValueError(f"texture must be at least 1x1, got shape {arr.shape}")
    return np.ascontiguousarray(arr)


def material_arguments(model) -> dict:
    """draw_mesh's base-colour arguments from a model's glTF extras (empty: none). When they
    are not empty, the settings' base_color should be white: the factor is the albedo. For a
    model of several materials (model.face_materials) see material_groups."""
    return _base_color_arguments(getattr(model, "texcoords", None), getattr(model, "base_color_texture", None),
                                 getattr(model, "base_color_factor", None), getattr(model, "base_color_sampler", None))


def material_groups(model, shown: Optional[np.ndarray] = None) -> List[Tuple[np.ndarray, dict]]:
    """(faces (F_k, 3), draw_mesh base-colour arguments) for each material of a model: one group
    of every face with material_arguments(model) when ``model.face_materials`` is None, else
    one per entry of ``model.materials`` (dicts with base_color_factor and
    base_color_texture), holding the faces that name it. Draw every group into one frame (the
    z-buffer sorts them out); when any group's arguments are not empty, use a white base_color
    for all, and each group gets its factor (white for a material that has none).

    shown: (F,) bool, the faces to draw (the app leaves hidden parts out); None: every face."""
    faces = np.asarray(model.faces)
    ids = getattr(model, "face_materials", None)
    materials = getattr(model, "materials", None)
    if shown is not None:
        shown = np.asarray(shown, bool)
        if shown.shape != (len(faces),):
            raise ValueError(f"shown must be ({len(faces)},) bool, not {shown.shape}")
    if ids is None or not materials:
        return [(faces if shown is None else faces[shown], material_arguments(model))]
    ids = np.asarray(ids)
    if ids.shape != (len(faces),) or ids.min(initial=0) < 0 or ids.max(initial=0) >= len(materials):
        raise ValueError(f"face_materials must be ({len(faces)},) indices into the {len(materials)} materials")
    if shown is not None:
        faces, ids = faces[shown], ids[shown]
    uv = getattr(model, "texcoords", None)
    groups = []
    for k, m in enumerate(materials):
        chosen = faces[ids == k]
        if len(chosen):
            groups.append((chosen, _base_color_arguments(uv, m.get("base_color_texture"), m.get("base_color_factor"),
                                                         m.get("base_color_sampler"))))
    if any(args for _, args in groups):
        for _, args in groups:
            args.setdefault("base_color_factor", np.ones(4))
    return groups


def _base_color_arguments(uv, tex, factor, sampler=None) -> dict:
    out = {}
    if tex is not None and uv is not None:
        out["texcoords"], out["texture"] = uv, tex
        if sampler:
            out["sampler"] = sampler
    # A white factor without a texture says nothing (the reader gives it to files without a
    # material too): such a model keeps the default surface colour, as before glTF materials.
    if factor is not None and (out or not np.array_equal(factor, np.ones(4))):
        out["base_color_factor"] = factor
    return out


def _rgb(value, what: str) -> Tuple[float, float, float]:
    c = real_array(value, (3,), what)
    return float(c[0]), float(c[1]), float(c[2])


def _mat4(value, what: str) -> np.ndarray:
    return np.ascontiguousarray(real_array(value, (4, 4), what), dtype=np.float64)
