"""Base colour textures in the rasterizer: perspective-correct (u, v), the factor, wrap REPEAT,
v down the image, refused arguments, untextured draws unchanged, and a glTF model textured."""
from __future__ import annotations

import numpy as np
import pytest
from conftest import ROOT
from numpy.testing import assert_array_equal

import pyskin
from pyskin import _core
from pyskin.render import Renderer, RenderSettings, Shading, render

FOX = ROOT.parent / "shared" / "data" / "gltf" / "Fox.glb"
EYE4 = np.eye(4)
BLUE = (0.0, 0.0, 1.0)


def unlit() -> RenderSettings:
    """Ambient 1 and no lights: the pixel is the albedo (times the texture)."""
    s = RenderSettings()
    s.ambient = (1.0, 1.0, 1.0)
    s.key_color = (0.0, 0.0, 0.0)
    s.fill_color = (0.0, 0.0, 0.0)
    s.specular = 0.0
    return s


def perspective(fovy: float, aspect: float, near: float, far: float) -> np.ndarray:
    f = 1.0 / np.tan(fovy / 2)
    return np.array([[f / aspect, 0, 0, 0], [0, f, 0, 0],
                     [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)], [0, 0, -1, 0]])


QUAD_FACES = np.array([[0, 1, 2], [0, 2, 3]], np.int32)


def screen_quad(uv):
    """A quad covering the whole identity-projected image (corners top-left, top-right,
    bottom-right, bottom-left) and the given (4, 2) texcoords: (positions, texcoords)."""
    pos = np.float32([[-1, 1, 0], [1, 1, 0], [1, -1, 0], [-1, -1, 0]])
    return pos, np.float32(uv)


def draw(pos, uv, texture, *, size=64, proj=EYE4, factor=None, settings=None):
    r = Renderer(size, size)
    r.clear(BLUE, BLUE)
    r.draw_mesh(pos, QUAD_FACES, EYE4, proj, settings=settings or unlit(), texcoords=uv, texture=texture,
                base_color_factor=factor)
    return r.read_rgba8()


def rows_texture(top, bottom, height=64):
    """(height, 1, 4): the top half of the rows `top`, the bottom half `bottom` (RGB bytes)."""
    t = np.zeros((height, 1, 4), np.uint8)
    t[: height // 2, 0, :3] = top
    t[height // 2:, 0, :3] = bottom
    t[..., 3] = 255
    return t


# -- perspective-correct interpolation ---------------------------------------------------------

@pytest.mark.parametrize("near_z", [-1.0, 2.0])  # 2: the floor starts behind the camera (clipped)
def test_checker_edge_on_a_receding_floor_lands_where_perspective_puts_it(near_z):
    # A floor quad at y = -1 from z = near_z (v = 0.1) to z = -10 (far, v = 0.9); v is linear
    # along the floor, so the texture's black/white edge at v = 0.5 is the world line halfway.
    size = 64
    far_z = -10.0
    pos = np.float32([[-1, -1, near_z], [1, -1, near_z], [1, -1, far_z], [-1, -1, far_z]])
    uv = np.float32([[0.5, 0.1], [0.5, 0.1], [0.5, 0.9], [0.5, 0.9]])
    proj = perspective(np.radians(90.0), 1.0, 0.1, 100.0)
    img = draw(pos, uv, rows_texture(0, 255), size=size, proj=proj)

    def row_of(z):  # image row (y down, continuous) of the floor point at depth z, x = 0
        ndc_y = -1.0 / -z
        return (0.5 - 0.5 * ndc_y) * size

    edge = row_of(0.5 * (near_z + far_z))              # perspective-correct: ~37.8 (unclipped)
    column = img[:, size // 2, 0].astype(int)
    centres = np.arange(size) + 0.5
    floor = (centres > row_of(far_z) + 1) & (centres < size - 1)
    assert (column[floor & (centres < edge - 1)] > 200).all()   # the far half is white
    assert (column[floor & (centres > edge + 1)] < 55).all()    # the near half is black,
    if near_z < 0:
        affine = 0.5 * (row_of(near_z) + row_of(far_z))    # screen-space midpoint: ~49.6
        assert affine - edge > 10
        assert (column[(centres > edge + 1) & (centres < affine - 1)] < 55).all()  # also where affine says white
    assert img[2, size // 2, 2] == 255
    assert img[2, size // 2, 0] == 0


# -- factor, wrap, orientation -----------------------------------------------------------------

def test_factor_multiplies_the_texture():
    tex = np.full((4, 4, 4), 255, np.uint8)
    tex[..., :3] = (200, 100, 50)
    pos, uv = screen_quad([[0, 0], [1, 0], [1, 1], [0, 1]])
    plain = draw(pos, uv, tex)
    assert np.abs(plain[..., :3].astype(int) - (200, 100, 50)).max() <= 1
    scaled = draw(pos, uv, tex, factor=(0.5, 0.25, 1.0, 0.3))  # alpha is not used
    assert np.abs(scaled[..., :3].astype(int) - (100, 25, 50)).max() <= 1
    assert (scaled[..., 3] == 255).all()


def test_factor_without_texture_multiplies_the_base_colour():
    pos, _ = screen_quad([[0, 0], [1, 0], [1, 1], [0, 1]])
    s = unlit()
    s.base_color = (1.0, 0.8, 0.4)
    img = draw(pos, None, None, factor=(0.5, 0.5, 0.5, 1.0), settings=s)
    assert np.abs(img[..., :3].astype(int) - (127, 102, 51)).max() <= 1


def test_wrap_repeat_on_both_sides_of_the_unit_square():
    # Left half of the texture red, right half green; u runs -1 .. 1 across the image, so the
    # pattern shows twice: red, green, red, green.
    tex = np.zeros((1, 16, 4), np.uint8)
    tex[0, :8] = (255, 0, 0, 255)
    tex[0, 8:] = (0, 255, 0, 255)
    pos, uv = screen_quad([[-1, 0.5], [1, 0.5], [1, 0.5], [-1, 0.5]])
    img = draw(pos, uv, tex)
    row = img[32, :, :3].astype(int)
    for x, rgb in [(8, (255, 0, 0)), (24, (0, 255, 0)), (40, (255, 0, 0)), (56, (0, 255, 0))]:
        assert np.abs(row[x] - rgb).max() <= 1, (x, row[x])
    # Pixels 31 and 32 sample u = -1/64 and +1/64, a quarter texel either side of the seam
    # u = 0 (== 1): REPEAT blends the last column (green) and the first (red) 3:1 and 1:3
    # (clamping to the edge would give pure colours).
    assert np.abs(row[31] - (64, 191, 0)).max() <= 1
    assert np.abs(row[32] - (191, 64, 0)).max() <= 1


def test_v_zero_is_the_top_row_of_the_texture():
    tex = rows_texture((255, 0, 0), (0, 255, 0))
    pos, uv = screen_quad([[0, 0], [1, 0], [1, 1], [0, 1]])  # glTF: (0, 0) at the image's top-left
    img = draw(pos, uv, tex)
    assert_array_equal(img[4, 32, :3], (255, 0, 0))   # top of the screen shows texture row 0
    assert_array_equal(img[60, 32, :3], (0, 255, 0))
    flipped = draw(pos, uv[[3, 2, 1, 0]], tex)
    assert_array_equal(flipped[4, 32, :3], (0, 255, 0))


# -- arguments ---------------------------------------------------------------------------------

def test_a_texture_needs_texcoords():
    pos, _ = screen_quad([[0, 0]] * 4)
    tex = np.zeros((2, 2, 4), np.uint8)
    with pytest.raises(ValueError, match="texcoords"):
        draw(pos, None, tex)
    # The C++ core refuses it too (for callers that skip Renderer's checks).
    fb, raster = _core.Framebuffer(8, 8), _core.Rasterizer()
    with pytest.raises(ValueError, match="texcoords"):
        raster.draw_mesh(fb, pos, QUAD_FACES, None, None, EYE4, EYE4, unlit(), None, tex)


@pytest.mark.parametrize(("texture", "message"), [
    (np.zeros((2, 2, 3), np.uint8), r"\(2, 2, 3\)"),
    (np.zeros((2, 2, 4), np.float32), "dtype float32"),
    (np.zeros((0, 2, 4), np.uint8), r"\(0, 2, 4\)"),
])
def test_bad_textures_are_refused_naming_the_shape(texture, message):
    pos, uv = screen_quad([[0, 0]] * 4)
    with pytest.raises(ValueError, match=message):
        draw(pos, uv, texture)


def test_bad_texcoords_are_refused_naming_the_shape():
    pos, _ = screen_quad([[0, 0]] * 4)
    with pytest.raises(ValueError, match=r"texcoords.*\(4, 3\)"):
        draw(pos, np.zeros((4, 3), np.float32), np.zeros((2, 2, 4), np.uint8))


def test_non_contiguous_texture_is_sampled_as_given():
    tex = np.ascontiguousarray(rows_texture((255, 0, 0), (0, 255, 0))[::-1])  # green on top
    strided = rows_texture((255, 0, 0), (0, 255, 0))[::-1]
    pos, uv = screen_quad([[0, 0], [1, 0], [1, 1], [0, 1]])
    assert_array_equal(draw(pos, uv, strided), draw(pos, uv, tex))


def test_untextured_draw_ignores_texcoords_and_a_unit_factor():
    pos = np.float32([[-0.9, 0.8, 0.1], [0.7, 0.9, -0.2], [0.2, -0.8, 0.3], [-0.6, -0.5, 0.0]])
    normals = np.float32([[0.2, 0.1, 1], [0, 0.3, 1], [-0.4, 0, 1], [0.1, -0.2, 1]])
    uv = np.float32([[0, 0], [3, 0], [3, 2], [0, 2]])
    for shading in (Shading.SMOOTH, Shading.FLAT):
        s = RenderSettings()
        s.shading = shading
        s.wireframe = True
        imgs = []
        for kwargs in ({}, {"texcoords": uv}, {"base_color_factor": (1, 1, 1, 1)}):
            r = Renderer(48, 40)
            r.clear()
            r.draw_mesh(pos, QUAD_FACES, EYE4, EYE4, normals=normals, settings=s, **kwargs)
            imgs.append(r.read_rgba8())
        assert_array_equal(imgs[1], imgs[0])
        assert_array_equal(imgs[2], imgs[0])


# -- render() on a glTF model ------------------------------------------------------------------

def fox():
    if not FOX.is_file():
        pytest.skip(f"{FOX} not found")
    return pyskin.load_model(str(FOX))


def checker(n=8, size=256):
    cells = (np.add.outer(np.arange(size) * n // size, np.arange(size) * n // size) % 2).astype(bool)
    tex = np.empty((size, size, 4), np.uint8)
    tex[cells] = (230, 120, 30, 255)
    tex[~cells] = (40, 60, 200, 255)
    return tex


def test_render_draws_a_models_texture_and_textured_false_ignores_it():
    model = fox()
    assert model.texcoords is not None
    assert model.texcoords.shape == (model.num_vertices, 2)
    plain = render(model, 160, 120)
    if model.base_color_texture is None:  # the shared Fox.glb carries no image: give it one
        model.base_color_texture = checker()
    textured = render(model, 160, 120)
    assert_array_equal(render(model, 160, 120, textured=False), plain)
    background = (plain == render(model, 160, 120, show_mesh=False)).all(axis=2)
    assert_array_equal(textured[background], plain[background])
    fox_px = textured[~background][:, :3].astype(int)
    orange = (fox_px[:, 0] > fox_px[:, 2] + 40).mean()
    blue = (fox_px[:, 2] > fox_px[:, 0] + 40).mean()
    assert orange > 0.2, orange  # both checker colours on the fox
    assert blue > 0.2, blue


def test_render_of_an_untextured_gltf_keeps_the_default_surface():
    model = fox()
    model.base_color_texture = None
    model.base_color_factor = np.ones(4, np.float32)  # white factor alone: as before materials
    assert_array_equal(render(model, 96, 72), render(model, 96, 72, textured=False))
    model.base_color_factor = np.float32([1.0, 0.2, 0.2, 1.0])  # a red factor is drawn
    red = render(model, 96, 72)
    mask = (red != render(model, 96, 72, textured=False)).any(axis=2)
    assert mask.sum() > 100
    assert (red[mask][:, 0].astype(int) > red[mask][:, 1].astype(int) + 30).mean() > 0.9


# -- the glTF sampler: wrap modes and nearest filtering -----------------------------------------

def _strip_texture():
    """A 4 x 1 texture of four distinct texel colours (red, green, blue, white)."""
    tex = np.zeros((1, 4, 4), np.uint8)
    tex[0, :, :3] = [[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 255]]
    tex[..., 3] = 255
    return tex


def _row_of_texels(u_range, sampler, size=64):
    """The middle row of an unlit quad whose u runs over u_range left to right (v = 0.5)."""
    u0, u1 = u_range
    pos, uv = screen_quad([[u0, 0.5], [u1, 0.5], [u1, 0.5], [u0, 0.5]])
    r = Renderer(size, size)
    r.clear()
    r.draw_mesh(pos, QUAD_FACES, EYE4, EYE4, settings=unlit(), texcoords=uv, texture=_strip_texture(),
                sampler=sampler)
    return r.read_rgba8()[size // 2, :, :3].astype(int)


def _expected_row(u_range, wrap, size=64, nearest=True):
    """What the sampler must give, texel by texel, written out from the glTF rules: pixel centre
    x -> u, texel index floor(u * 4) wrapped by the mode."""
    u0, u1 = u_range
    colours = _strip_texture()[0, :, :3].astype(int)
    out = []
    for px in range(size):
        u = u0 + (px + 0.5) / size * (u1 - u0)
        i = int(np.floor(u * 4))
        if wrap == 10497:
            i %= 4
        elif wrap == 33071:
            i = min(max(i, 0), 3)
        else:  # mirrored: 0 1 2 3 3 2 1 0 0 1 ...
            k = i % 8
            i = k if k < 4 else 7 - k
        out.append(colours[i])
    return np.array(out)


@pytest.mark.parametrize("wrap", [10497, 33071, 33648], ids=["repeat", "clamp", "mirror"])
def test_nearest_sampling_wraps_by_the_glTF_rule(wrap):
    u_range = (-1.0, 2.0)   # three texture widths: before, on and after the image
    got = _row_of_texels(u_range, {"wrapS": wrap, "wrapT": wrap, "magFilter": 9728})
    want = _expected_row(u_range, wrap)
    # Pixels whose centre sits near a texel edge may round either way: compare the others.
    size = 64
    u = u_range[0] + (np.arange(size) + 0.5) / size * (u_range[1] - u_range[0])
    clear = np.abs(u * 4 - np.round(u * 4)) > 0.05
    assert_array_equal(got[clear], want[clear])


def test_clamp_keeps_the_edge_texel_and_repeat_does_not():
    clamp = _row_of_texels((1.0, 3.0), {"wrapS": 33071, "magFilter": 9728})
    assert (clamp == [255, 255, 255]).all()   # past u = 1: the last texel (white) all the way
    repeat = _row_of_texels((1.0, 3.0), {"wrapS": 10497, "magFilter": 9728})
    assert (repeat == [255, 0, 0]).all(axis=1).any()   # the image again: red comes back


def test_bilinear_clamp_blends_only_inside_the_image():
    row = _row_of_texels((0.0, 1.0), {"wrapS": 33071})
    # At the left edge, clamp blends texel 0 with itself: pure red; repeat would mix in white.
    assert_array_equal(row[0], [255, 0, 0])
    wrapped = _row_of_texels((0.0, 1.0), None)
    assert wrapped[0, 1] > 100 and wrapped[0, 2] > 100   # red mixed with the white of texel 3


def test_a_bad_sampler_is_refused_by_name():
    with pytest.raises(ValueError, match="wrapS"):
        _row_of_texels((0.0, 1.0), {"wrapS": 12345})
    with pytest.raises(ValueError, match="magFilter"):
        _row_of_texels((0.0, 1.0), {"magFilter": 9984})   # a minFilter code is no magFilter
