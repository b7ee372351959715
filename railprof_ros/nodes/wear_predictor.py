"""wear_predictor: service and action ``predict_wear`` (railprof_msgs srv/action PredictWear).

Converts the section, the two rails and the wheels (their fleet mean by
:func:`railprof_core.advice.diagnose.fleet_of`; ``nominal_wheel`` when the request has none) and
calls :func:`railprof_core.wear.prediction.predict_rail_wear` with ``steps`` update steps of
``total_passes / steps`` passes. The action reports progress per step and stops at the next
progress report once cancelled. Both run in a reentrant callback group: a long prediction never
blocks another request.
"""
from __future__ import annotations

import math

import numpy as np

from railprof_ros.nodes.common import NAMESPACE, Health, declare, overrides, run_main

from rclpy.action import ActionServer, CancelResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node

from railprof_core.advice.diagnose import fleet_of
from railprof_core.budget import PASSES
from railprof_core.campaign import Campaign, RailMeasurement
from railprof_core.errors import RailprofError
from railprof_core.frames import Side
from railprof_core.profiles import ProfileKind
from railprof_core.profiles.resolve import load_profile
from railprof_core.wear.laws import LAWS
from railprof_core.wear.prediction import WearSettings, predict_rail_wear
from railprof_core.wear.wearmap import wear_map
from railprof_msgs.action import PredictWear as PredictWearAction
from railprof_msgs.srv import PredictWear
from railprof_ros import convert as cv

#: Request wear_model -> wear law of the engine ("" = the engine's default).
MODELS = {"archard": "archard", "tgamma": "tgamma-u75v", **{law: law for law in LAWS}}
MAX_STEPS = 50


class Cancelled(RailprofError):
    """The action goal was cancelled."""


class WearPredictor(Node):
    """PredictWear service and action over the core wear prediction."""

    def __init__(self, *, context=None, parameters: dict | None = None, **kw) -> None:
        super().__init__("wear_predictor", namespace=NAMESPACE, context=context,
                         parameter_overrides=overrides(parameters), **kw)
        self.quick = declare(self, "quick", False, "the wear engine's quick settings (2 m wear region)")
        self.nominal_wheel = declare(self, "nominal_wheel", "LM", "wheel profile when the request has none")
        self.health = Health(self, declare(self, "diagnostics_period_s", 1.0, "period of the /diagnostics status",
                                           read_only=True, lo=0.05, hi=60.0))
        self.build = cv.RclpyBuilder()
        group = ReentrantCallbackGroup()
        self.srv = self.create_service(PredictWear, "predict_wear", self.on_request, callback_group=group)
        self.action = ActionServer(self, PredictWearAction, "predict_wear", self.on_goal, callback_group=group,
                                   cancel_callback=lambda _: CancelResponse.ACCEPT)

    def on_request(self, req, res):
        return self._answer(req, res, None)

    def on_goal(self, goal_handle):
        res = self._answer(goal_handle.request, PredictWearAction.Result(), goal_handle)
        if goal_handle.is_cancel_requested:
            goal_handle.canceled()
        elif res.success:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        return res

    def _answer(self, req, res, goal_handle):
        try:
            res.left, res.right = self.predict(req, goal_handle)
            res.success, res.message = True, "ok"
            self.health.count("served")
        except Cancelled as exc:
            res.success, res.message = False, str(exc)
        except RailprofError as exc:
            res.success, res.message = False, str(exc)
            self.health.error(f"predict_wear: {exc}")
        except Exception as exc:  # never let a request take the node down
            res.success, res.message = False, f"internal error {type(exc).__name__}: {exc}"
            self.health.error(f"predict_wear: {res.message}")
        return res

    def predict(self, req, goal_handle=None):
        section = cv.section_from_msg(req.section)
        if section.radius_m == 0.0:
            raise cv.MessageError("predict_wear needs a curve (radius_m != 0): the rails are predicted as high and low")
        sections = {section.section_id: section}
        rails = {Side.LEFT: cv.rail_from_msg(req.rail_left, sections, slot=Side.LEFT).value,
                 Side.RIGHT: cv.rail_from_msg(req.rail_right, sections, slot=Side.RIGHT).value}
        if not (math.isfinite(req.total_passes) and req.total_passes > 0):
            raise cv.MessageError(f"total_passes must be > 0, got {req.total_passes}")
        PASSES.check(req.total_passes, "total_passes", "ask for fewer passes")
        if not 0 < req.steps <= MAX_STEPS:
            raise cv.MessageError(f"steps must be 1 .. {MAX_STEPS}, got {req.steps}")
        if req.wear_model not in ("", *MODELS):
            raise cv.MessageError(f"wear_model {req.wear_model!r}: use archard or tgamma")
        if req.wheels:
            wheels = tuple(cv.wheel_from_msg(w).value for w in req.wheels)
            wheel = fleet_of(Campaign((section,), wheels=wheels), section.rail_profile, None, None).mean
        else:
            wheel = load_profile(self.nominal_wheel, ProfileKind.WHEEL)
        settings = {"passes_per_step": req.total_passes / req.steps, "seed": int(req.seed)}
        if req.wear_model:
            settings["law"] = MODELS[req.wear_model]
        high = Side.LEFT if section.role(Side.LEFT).value == "high" else Side.RIGHT
        low = Side.RIGHT if high is Side.LEFT else Side.LEFT

        def progress(step: int, fraction: float) -> None:
            if goal_handle is None:
                return
            if goal_handle.is_cancel_requested:
                raise Cancelled(f"cancelled during step {step} of {req.steps}")
            goal_handle.publish_feedback(PredictWearAction.Feedback(
                step=step - 1 + int(fraction >= 1.0), steps=req.steps,
                passes_done=(step - 1 + fraction) * settings["passes_per_step"],
                max_wear_depth_mm=float("nan"), progress=(step - 1 + fraction) / req.steps))

        pred = predict_rail_wear(section, wheel, rails[high].profile, rails[low].profile, steps=int(req.steps),
                                 quick=self.quick, settings=WearSettings(**settings), progress=progress)
        return tuple(self._rail_msg(pred, section, rails[side], i) for i, side in enumerate((Side.LEFT, Side.RIGHT)))

    def _rail_msg(self, pred, section, measured: RailMeasurement, rail: int):
        wm = wear_map(pred)
        k = len(pred.steps)
        mid = pred.chainage_m.size // 2
        passes = pred.cumulative_passes[1:]
        measures = [pred.wear_measures(p) for p in range(1, k + 1)]

        def profile(step: int):
            m = cv.replace_profile(measured, pred.profile(step, rail, mid),
                                   f"{measured.measurement_id}-wear-step{step}")
            return cv.rail_to_msg(m, self.build, section=section, stage=cv.TARGET if step else cv.CLEANED)

        return self.build(
            "railprof_msgs/msg/WearPrediction", header=cv.header(self.build, self.get_clock().now().nanoseconds * 1e-9),
            section_id=section.section_id, side=cv.LEFT if rail == 0 else cv.RIGHT,
            role=cv.HIGH if rail == pred.high else cv.LOW, wear_model=pred.settings.law, initial_profile=profile(0),
            passes=np.asarray(passes, dtype=float), mgt=np.asarray(passes * pred.mgt_per_pass, dtype=float),
            worn_profiles=[profile(p) for p in range(1, k + 1)],
            max_wear_depth_mm=np.array([wm.depth_mm[p, rail].max() for p in range(1, k + 1)]),
            vertical_wear_mm=np.array([m["vertical_wear_mm"][rail].max() for m in measures]),
            side_wear_mm=np.array([m["side_wear_mm"][rail].max() for m in measures]),
            worn_area_mm2=np.array([pred.worn_area_mm2()[p, rail].mean() for p in range(1, k + 1)]),
            wear_map_chainage_m=np.asarray(section.start_chainage_m + wm.chainage_m, dtype=float),
            wear_map_y_mm=np.asarray(wm.y_mm, dtype=float), wear_depth_mm=np.asarray(wm.depth_mm[k, rail]).reshape(-1),
            mean_wear_number_n=float("nan"), inputs_hash=pred.input_hash)


def main(args=None) -> None:
    run_main(lambda: [WearPredictor()], args)
