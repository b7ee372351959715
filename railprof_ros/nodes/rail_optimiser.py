"""rail_optimiser: service ``optimise_rail_profile`` (railprof_msgs/srv/OptimiseRailProfile).

Converts the section, the two measured rails and the wheels, calls
:func:`railprof_core.optimise.run.optimise_rail_pair` and returns the design as a
GrindingRecommendation (target and measured profile, removal across the rail, largest removal,
passes, conicity before and after). The wheelset is the first LEFT and first RIGHT wheel of the
request (one wheel is used for both sides). ``design_scheme`` is the target:
``reference:WHEEL/RAIL`` or ``regions[:WHEEL/RAIL]`` ("" = the core's default). Wear numbers and
the interval gain are NaN here (not computed by the optimiser; the advisor fills them).
Optimisations run in their own reentrant callback group, so several may run at once.
"""
from __future__ import annotations

import hashlib
import math

from railprof_ros.nodes.common import NAMESPACE, Health, declare, overrides, run_main

from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.serialization import serialize_message

from railprof_core import __version__
from railprof_core.campaign import RailMeasurement
from railprof_core.errors import RailprofError
from railprof_core.frames import Side
from railprof_core.optimise.run import DEFAULT_HIGH_REGION_MM, DEFAULT_LOW_REGION_MM, METHODS, optimise_rail_pair
from railprof_msgs.srv import OptimiseRailProfile
from railprof_ros import convert as cv
from railprof_ros.store import CampaignStore, Result

NAN = float("nan")


class RailOptimiser(Node):
    """OptimiseRailProfile service over the core rail-pair design."""

    def __init__(self, *, context=None, parameters: dict | None = None, **kw) -> None:
        super().__init__("rail_optimiser", namespace=NAMESPACE, context=context,
                         parameter_overrides=overrides(parameters), **kw)
        self.max_evaluations = declare(self, "max_evaluations", 500, "solver budget (contact tables) per design",
                                       lo=2, hi=100_000)
        self.control_points = declare(self, "control_points", 8, "movable control points per rail", lo=2, hi=40)
        self.default_removal = declare(self, "default_max_removal_mm", 1.0, "largest removal when the request "
                                       "gives 0, mm", lo=0.01, hi=20.0)
        self.default_per_pass = declare(self, "default_removal_per_pass_mm", 0.2, "removal per grinding pass "
                                        "when the request gives 0, mm", lo=0.01, hi=5.0)
        self.low_region = declare(self, "low_region_mm", list(DEFAULT_LOW_REGION_MM),
                                  "design region [y_A, y_B] of the low rail, mm (profile frame)")
        self.high_region = declare(self, "high_region_mm", list(DEFAULT_HIGH_REGION_MM),
                                   "design region [y_A, y_B] of the high rail, mm (inside a side-worn head)")
        self.flange_back = declare(self, "flange_back_mm", 1360.0, "flange-back spacing of the wheelset, mm",
                                   lo=1300.0, hi=1400.0)
        store_path = declare(self, "store_path", "", "campaign store to keep each recommendation in ('' = none)",
                             read_only=True)
        self.store = CampaignStore(store_path) if store_path else None
        self.health = Health(self, declare(self, "diagnostics_period_s", 1.0, "period of the /diagnostics status",
                                           read_only=True, lo=0.05, hi=60.0))
        self.build = cv.RclpyBuilder()
        self.srv = self.create_service(OptimiseRailProfile, "optimise_rail_profile", self.on_request,
                                       callback_group=ReentrantCallbackGroup())

    def on_request(self, req, res):
        try:
            res.recommendation = self.optimise(req)
            res.success = True
            res.message = res.recommendation.summary
            self.health.count("served")
        except RailprofError as exc:
            res.success, res.message = False, str(exc)
            self.health.error(f"optimise_rail_profile: {exc}")
        except Exception as exc:  # never let a request take the node down
            res.success, res.message = False, f"internal error {type(exc).__name__}: {exc}"
            self.health.error(f"optimise_rail_profile: {res.message}")
        return res

    def optimise(self, req):
        section = cv.section_from_msg(req.section)
        if section.radius_m == 0.0:
            raise cv.MessageError(f"section {section.section_id!r}: radius_m is 0; optimise_rail_profile designs a "
                                  "curve's high and low rail: give the signed radius (|R| >= 50 m, > 0 curving left)")
        sections = {section.section_id: section}
        rails = {Side.LEFT: cv.rail_from_msg(req.rail_left, sections, slot=Side.LEFT).value,
                 Side.RIGHT: cv.rail_from_msg(req.rail_right, sections, slot=Side.RIGHT).value}
        if not req.wheels:
            raise cv.MessageError("no wheel profiles; give at least one (the fleet's worn wheels)")
        wheels = [cv.wheel_from_msg(w).value for w in req.wheels]
        by_side = {w.side: w for w in reversed(wheels)}
        wl = by_side.get(Side.LEFT, wheels[0])
        wr = by_side.get(Side.RIGHT, wheels[0])
        method = req.solver or "mars"
        if method not in METHODS:
            raise cv.MessageError(f"solver {method!r}: use one of {', '.join(METHODS)}")
        scheme = req.design_scheme
        if scheme and not (scheme.startswith("reference:") or scheme == "regions" or scheme.startswith("regions:")):
            raise cv.MessageError(f"design_scheme {scheme!r}: use reference:WHEEL/RAIL, regions or regions:WHEEL/RAIL")
        for name in ("max_removal_mm", "removal_per_pass_mm"):
            if not math.isfinite(getattr(req, name)) or getattr(req, name) < 0:
                raise cv.MessageError(f"{name} must be finite and >= 0")
        high = Side.RIGHT if section.radius_m > 0 else Side.LEFT
        low = Side.LEFT if high is Side.RIGHT else Side.RIGHT
        kw = {"target": scheme} if scheme else {}
        run = optimise_rail_pair(
            wl.profile, wr.profile, rails[low].profile, rails[high].profile, radius_m=section.radius_m,
            cant_mm=abs(section.cant_mm), control_points=self.control_points, method=method,
            max_removal_mm=req.max_removal_mm or self.default_removal,
            depth_per_pass_mm=req.removal_per_pass_mm or self.default_per_pass, seed=int(req.seed),
            max_evaluations=self.max_evaluations, flange_back_mm=self.flange_back,
            low_region_mm=tuple(self.low_region), high_region_mm=tuple(self.high_region),
            wheel_radius_mm=0.25 * (wl.diameter_mm + wr.diameter_mm), gauge_mm=section.gauge_mm,
            inclination=float(rails[low].profile.meta.get("inclination", section.rail_inclination)), **kw)
        rec = self._recommendation(req, section, rails, run)
        if self.store is not None:
            self.store.put_section(section)  # the request's SectionInfo is the latest
            self.store.add_result(Result(rec.recommendation_id, "grinding_recommendation", section.section_id,
                                         payload=serialize_message(rec),
                                         payload_type="cdr:railprof_msgs/msg/GrindingRecommendation",
                                         summary={"summary": rec.summary}, inputs_hash=rec.inputs_hash,
                                         software_version=__version__))
        return rec

    def _recommendation(self, req, section, rails, run):
        d = run.to_dict()
        designed = {r.side: r for r in run.after.rails}
        out = {}
        for role in ("low", "high"):
            side = run.side_of(role)
            meas = rails[side]
            r = designed.get(role)
            g = r.grinding if r is not None else None
            target = r.profile if r is not None else meas.profile
            tgt = RailMeasurement(meas.measurement_id + "-target", meas.section_id, meas.chainage_m, side, target,
                                 meas.time_s, "railprof rail_optimiser")
            out[side] = self.build(
                "railprof_msgs/msg/RailGrinding", side=cv.LEFT if side is Side.LEFT else cv.RIGHT,
                role=cv.HIGH if role == "high" else cv.LOW,
                grinding_required=bool(g is not None and g.max_removal_mm > 0.0),
                target_profile=cv.rail_to_msg(tgt, self.build, section=section, stage=cv.TARGET),
                measured_profile=cv.rail_to_msg(meas, self.build, section=section, stage=cv.CLEANED),
                removal_chainage_m=[float(meas.chainage_m)] if g is not None else [],
                removal_y_mm=g.y_mm if g is not None else [], removal_mm=g.depth_mm if g is not None else [],
                max_removal_mm=float(g.max_removal_mm) if g else 0.0,
                removed_area_mm2=float(g.removed_area_mm2) if g else 0.0,
                grinding_passes=int(g.passes) if g else 0,
                removal_per_pass_mm=float(g.depth_per_pass_mm) if g else float(run.problem.depth_per_pass_mm),
                equivalent_conicity_current=float(run.before.equivalent_conicity),
                equivalent_conicity_target=float(run.after.equivalent_conicity),
                wear_number_current_n=NAN, wear_number_target_n=NAN, wear_rate_reduction=NAN)
        inputs = hashlib.sha256(serialize_message(req)).hexdigest()[:16]
        summary = (f"{section.section_id}: {run.method} design against {d['target']['name']}, objective "
                   f"{d['objective_before']:.4g} -> {d['objective']:.4g}, tread contact jump "
                   f"{d['tread_contact_jump_mm_before']:.1f} -> {d['tread_contact_jump_mm_after']:.1f} mm; removal "
                   + ", ".join(f"{role} {d['rails'][role]['max_removal_mm']:.2f} mm in "
                               f"{d['rails'][role]['grinding_passes']} passes" for role in ("low", "high")))
        return self.build("railprof_msgs/msg/GrindingRecommendation",
                          header=cv.header(self.build, self.get_clock().now().nanoseconds * 1e-9),
                          section_id=section.section_id, recommendation_id=f"{section.section_id}-opt-{inputs}",
                          left=out[Side.LEFT], right=out[Side.RIGHT], design_scheme=d["target"]["name"],
                          solver=run.method, interval_gain=NAN, summary=summary, inputs_hash=inputs,
                          software_version=__version__)

    def destroy_node(self) -> None:
        super().destroy_node()
        if self.store is not None:
            self.store.close()


def main(args=None) -> None:
    run_main(lambda: [RailOptimiser()], args)
