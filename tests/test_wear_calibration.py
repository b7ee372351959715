"""Calibration of the wear law (issue 13 §2): the scale of the law's rate and its fit to a measured
change of the profile."""

import numpy as np
import pytest

from railprof_core.errors import ParameterError
from railprof_core.profiles import standard_profile
from railprof_core.wear import WearSettings, predict_rail_wear

from test_wear_prediction import R600


def test_a_scaled_law_runs_through_the_unscaled_profiles_after_scaled_traffic():
    # Exact identity of the loop with steps sized by depth: every step applies the same depth, so a
    # law scaled by k reaches the unscaled run's profiles after 1/k of its passes.
    chn, lm = standard_profile("CHN60"), standard_profile("LM")
    runs = {k: predict_rail_wear(R600, lm, chn, chn, steps=2, quick=True,
                                 settings=WearSettings(max_depth_per_step_mm=0.05, wear_scale=k))
            for k in (1.0, 0.3)}
    one, scaled = runs[1.0], runs[0.3]
    np.testing.assert_allclose(scaled.cumulative_passes * 0.3, one.cumulative_passes, rtol=1e-10)
    for p in (1, 2):
        for rail in (0, 1):
            for j in (0, one.chainage_m.size - 1):
                np.testing.assert_allclose(scaled.arcs[p][rail][j].z_mm, one.arcs[p][rail][j].z_mm, atol=1e-9)
    np.testing.assert_allclose(scaled.worn_area_mm2(), one.worn_area_mm2(), rtol=1e-9, atol=1e-12)


def test_per_rail_scales_apply_to_their_rail():
    # one step on the same rails (same dynamics): the high rail's depth scaled, the low rail's not
    chn, lm = standard_profile("CHN60"), standard_profile("LM")
    one, two = (predict_rail_wear(R600, lm, chn, chn, steps=1, quick=True,
                                  settings=WearSettings(passes_per_step=5000.0, wear_scale=k))
                for k in (1.0, (0.5, 1.0)))
    hi, lo = one.high, one.low
    for j in range(one.chainage_m.size):
        np.testing.assert_allclose(two.applied_depth_mm[0][hi][j], 0.5 * one.applied_depth_mm[0][hi][j],
                                   rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(two.applied_depth_mm[0][lo][j], one.applied_depth_mm[0][lo][j], rtol=1e-9, atol=1e-12)
    assert two.steps[0].patch_wear_area_mm2 == pytest.approx(two.steps[0].area_applied_mm2.sum(), rel=1e-9)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), (1.0, 0.0), (1.0, 2.0, 3.0)])
def test_wear_scale_is_validated(bad):
    with pytest.raises(ParameterError, match="wear scale"):
        WearSettings(wear_scale=bad)


def test_a_scaled_law_runs_through_the_unscaled_profiles_with_adaptive_steps():
    # The same identity with adaptive steps (issue 13 §3): the rule sees depths and ratios of wear
    # per pass only, so both runs take the same sequence of depths. A wide rate tolerance (ratios
    # within 0.5–2 grow the step) doubles the depth at the second step.
    chn, lm = standard_profile("CHN60"), standard_profile("LM")
    runs = {k: predict_rail_wear(R600, lm, chn, chn, steps=2, quick=True,
                                 settings=WearSettings(max_depth_per_step_mm=0.02, depth_cap_mm=0.08, rate_tol=1.0,
                                                       wear_scale=k))
            for k in (1.0, 0.3)}
    one, scaled = runs[1.0], runs[0.3]
    depths = [s.depth_mm for s in one.steps]
    assert depths == pytest.approx([0.02, 0.04], rel=1e-12)
    np.testing.assert_allclose([s.depth_mm for s in scaled.steps], depths, rtol=1e-10)
    np.testing.assert_allclose(scaled.cumulative_passes * 0.3, one.cumulative_passes, rtol=1e-10)
    for p in (1, 2):
        for rail in (0, 1):
            for j in (0, one.chainage_m.size - 1):
                np.testing.assert_allclose(scaled.arcs[p][rail][j].z_mm, one.arcs[p][rail][j].z_mm, atol=1e-9)
    np.testing.assert_allclose(scaled.worn_area_mm2(), one.worn_area_mm2(), rtol=1e-9, atol=1e-12)
