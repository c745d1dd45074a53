"""The 3D view's frame budget (issue #24): coarse pictures while the state changes in a stream
and full-size frames cost more than the budget, the full-size picture once it stops. The
scale choice is a pure function; the viewport runs on a fake clock, without Dear PyGui."""
from __future__ import annotations

import numpy as np
import pytest
from conftest import DATA
from numpy.testing import assert_allclose, assert_array_equal

import pyskin
from pyskin.render import distortion_colors, method_difference_colors
from pyskin_gui.frame_budget import FrameBudget, choose_divisor, predicted_cost
from pyskin_gui.state import AppState, ColorMode, ModelLibrary
from pyskin_gui.viewport import Viewport

W, H = 160, 120


class FakeClock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


@pytest.mark.parametrize(("costs", "divisor"), [
    ({}, 1),                      # nothing measured yet: full size
    ({1: 8.0}, 1),                # within the budget
    ({1: 10.0}, 1),               # at it
    ({1: 12.0}, 2),               # 12 / 4 = 3 ms predicted at half size
    ({1: 50.0}, 4),               # 12.5 at 1/2 is over, 3.1 at 1/4 within
    ({1: 200.0}, 4),              # nothing fits: the coarsest
    ({1: 30.0, 2: 12.0}, 4),      # measured at 1/2 (over) wins over the prediction 7.5
    ({1: 30.0, 2: 9.0}, 2),
    ({1: 9.5, 2: 3.0}, 1),
    ({2: 2.0}, 1),                # from 1/2 alone: 8 ms predicted at full size
    ({4: 1.0}, 2),                # 16 predicted at full size, 4 at half
])
def test_the_finest_divisor_within_the_budget(costs, divisor):
    assert choose_divisor(10.0, costs) == divisor


def test_costs_are_predicted_from_the_nearest_measurement_by_pixel_count():
    assert predicted_cost({}, 2) is None
    assert predicted_cost({2: 8.0}, 2) == 8.0
    assert predicted_cost({2: 8.0}, 1) == 32.0
    assert predicted_cost({2: 8.0}, 4) == 2.0
    assert predicted_cost({1: 40.0, 4: 4.0}, 2) == 10.0   # ties go to the finer measurement


def test_only_a_stream_of_changes_is_moving_and_it_settles():
    b = FrameBudget(budget_ms=10.0, settle_s=0.15)
    b.measured(1, 40.0)
    assert b.divisor(0.0) == 1
    b.changed(1.0)
    assert not b.moving(1.01)
    assert b.divisor(1.01) == 1
    b.changed(1.05)
    assert b.moving(1.06)
    assert b.divisor(1.06) == 2
    b.measured(4, 3.0)
    b.changed(1.5)                                         # after a pause: a new first change
    assert not b.moving(1.51)
    b.changed(1.6)
    assert b.moving(1.7)
    assert not b.moving(1.76)


@pytest.fixture
def state():
    s = AppState(ModelLibrary(DATA))
    s.switch_to(s.library.find_name("humanoid"))
    s.set_aspect(W / H)
    return s


def adaptive_viewport(state, budget_ms: float) -> Viewport:
    vp = Viewport(state, W, H)
    vp.adaptive = True
    vp.budget.budget_ms = budget_ms
    vp.clock = FakeClock()
    return vp


def drag(vp: Viewport, state, steps: int, render) -> list:
    """Move the shoulder a little every 20 ms of fake time; the divisor of each picture."""
    out = []
    for i in range(steps):
        vp.clock.now += 0.02
        state.set_angle(5, 2, -0.1 * (i + 1))
        render()
        out.append(vp.divisor)
    return out


def offscreen(state) -> np.ndarray:
    return pyskin.render(state.model, W, H, state.camera, method=state.method.value)


def test_coarse_while_dragging_then_the_full_picture_pyskin_render_draws(state):
    vp = adaptive_viewport(state, budget_ms=1e-6)   # every frame is over this budget
    vp.render(full=False)
    assert drag(vp, state, 4, lambda: vp.render(full=False)) == [1, 4, 4, 4]   # the first change is not a stream
    assert vp.texture_size == (W // 4, H // 4)
    assert vp.texture.shape == (W // 4 * H // 4 * 4,)
    coarse = vp.image()
    assert coarse.shape == (H // 4, W // 4, 4)
    vp.clock.now += 0.1
    assert not vp.needs_render()                    # still within the settle time: nothing to redraw
    vp.clock.now += 0.06
    assert vp.needs_render()
    assert vp.render(full=False)
    assert not vp.render(full=False)
    assert vp.divisor == 1
    assert vp.texture_size == (W, H)
    picture = vp.image()
    assert_array_equal(picture, offscreen(state))
    # The coarse picture showed the same pose: a subsampling of the full one, nearly.
    small = picture[1::4, 1::4].astype(int)
    assert np.mean(np.abs(small - coarse.astype(int)) > 40) < 0.1


def test_the_worker_refines_too_and_both_buffers_of_each_size_are_kept(state):
    vp = adaptive_viewport(state, budget_ms=1e-6)
    try:
        def pipelined():
            vp.render_async()
            vp.finish()
        pipelined()
        assert drag(vp, state, 3, pipelined) == [1, 4, 4]
        coarse_buffers = {id(b) for b in vp._pairs[(W // 4, H // 4)]}
        pipelined()
        assert id(vp.texture) in coarse_buffers             # nothing allocated per frame
        vp.clock.now += 0.2
        assert vp.needs_render()
        pipelined()
        assert vp.divisor == 1
        assert not vp.needs_render()
        assert_array_equal(vp.image(), offscreen(state))
        assert_allclose(vp.texture.reshape(H, W, 4), vp.image() / 255.0, atol=1e-6)   # the texture shows it
    finally:
        vp.close()


def test_full_size_while_dragging_when_within_the_budget_or_not_adaptive(state):
    generous = adaptive_viewport(state, budget_ms=1e9)
    plain = Viewport(state, W, H)
    plain.clock = generous.clock
    plain.budget.budget_ms = 1e-6                        # not adaptive: the budget is not looked at
    for vp in (generous, plain):
        vp.render(full=False)
        assert drag(vp, state, 4, lambda vp=vp: vp.render(full=False)) == [1, 1, 1, 1]
    assert_array_equal(generous.image(), plain.image())


def test_render_at_full_size_when_asked_even_while_dragging(state):
    vp = adaptive_viewport(state, budget_ms=1e-6)
    vp.render(full=False)
    drag(vp, state, 3, lambda: vp.render(full=False))
    assert vp.divisor == 4
    assert vp.render()                                   # what capture does: the full picture now
    assert vp.divisor == 1
    assert_array_equal(vp.image(), offscreen(state))


def test_a_resize_forgets_the_costs_and_starts_at_full_size(state):
    vp = adaptive_viewport(state, budget_ms=1e-6)
    vp.render(full=False)
    drag(vp, state, 3, lambda: vp.render(full=False))
    assert vp.resize(200, 100)
    assert vp.divisor == 1
    assert vp.texture_size == (200, 100)
    assert vp.budget.costs == {}


def test_the_stream_window_stretches_with_slow_frames():
    """At 6 fps a drag's changes are 170 ms apart: still a stream (1.5 frames), bounded."""
    b = FrameBudget(budget_ms=10.0, settle_s=0.15)
    assert b.window_s == 0.15
    for k in range(4):
        b.tick(1.0 + 0.17 * k)
    assert abs(b.frame_s - 0.17) < 1e-9
    assert abs(b.window_s - 0.255) < 1e-9
    b.changed(2.0)
    b.changed(2.17)
    assert b.moving(2.34)
    assert not b.moving(2.43)
    for k in range(10):
        b.tick(3.0 + 2.0 * k)                               # very slow frames: at most half a second
    assert b.window_s == 0.5


@pytest.mark.parametrize("mode", [ColorMode.DISTORTION_LBS, ColorMode.DISTORTION_DQS, ColorMode.LBS_VS_DQS])
def test_colours_that_follow_the_pose_are_computed_by_the_worker_as_pyskin_render_colours(state, mode):
    """Distortion colours take ~150 ms a pose on a character: the worker computes them from its
    own posed copy, not the frame loop; the picture is the one pyskin.render draws with them."""
    state.set_angle(5, 2, -1.0)
    state.set_color_mode(mode)
    vp = Viewport(state, W, H)
    try:
        vp.render_async()
        vp.finish()
        assert state._colors_key is None                    # the frame loop computed nothing
        m = state.model
        colors = (method_difference_colors(m) if mode is ColorMode.LBS_VS_DQS
                  else distortion_colors(m, "lbs" if mode is ColorMode.DISTORTION_LBS else "dqs"))
        assert_array_equal(vp.image(), pyskin.render(m, W, H, state.camera, colors=colors))
        state.set_angle(5, 2, 0.5)                          # a new pose: new colours
        vp.render_async()
        vp.finish()
        colors2 = (method_difference_colors(m) if mode is ColorMode.LBS_VS_DQS
                   else distortion_colors(m, "lbs" if mode is ColorMode.DISTORTION_LBS else "dqs"))
        assert not np.array_equal(colors, colors2)
        assert_array_equal(vp.image(), pyskin.render(m, W, H, state.camera, colors=colors2))
    finally:
        vp.close()
