"""contact_diagnoser: service ``diagnose_contact`` (railprof_msgs/srv/DiagnoseContact).

Converts the four profiles (RAW rails are cleaned, wheels always; others must be clean), calls
:func:`railprof_core.contact.diagnostics.diagnose_contact` and returns ContactDiagnostics. A
zero ``gauge_mm``/``flange_back_mm``/``max_displacement_mm``/``step_mm`` means the nominal
1435 mm / 1360 mm / 20 mm / 0.1 mm. Requests are served concurrently (reentrant callback group).
"""
from __future__ import annotations

import math

from railprof_ros.nodes.common import NAMESPACE, Health, declare, overrides, run_main

from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node

from railprof_core.contact.diagnostics import diagnose_contact
from railprof_core.contact.geometry import Track, Wheelset
from railprof_core.errors import RailprofError
from railprof_core.frames import NOMINAL_FLANGE_BACK_MM, NOMINAL_GAUGE_MM, Side
from railprof_msgs.srv import DiagnoseContact
from railprof_ros import convert as cv


class ContactDiagnoser(Node):
    """DiagnoseContact service over the core contact diagnosis."""

    def __init__(self, *, context=None, parameters: dict | None = None, **kw) -> None:
        super().__init__("contact_diagnoser", namespace=NAMESPACE, context=context,
                         parameter_overrides=overrides(parameters), **kw)
        self.limits = cv.DiagnosticLimits(
            jump_mm=declare(self, "jump_threshold_mm", 20.0, "contact-point jump that raises FLAG_CONTACT_JUMP",
                            lo=0.1, hi=100.0),
            high_conicity=declare(self, "high_conicity", 0.4, "conicity above which FLAG_HIGH_CONICITY",
                                  lo=0.0, hi=2.0),
            low_conicity=declare(self, "low_conicity", 0.05, "conicity below which FLAG_LOW_CONICITY",
                                 lo=0.0, hi=2.0),
            early_flange_mm=declare(self, "early_flange_mm", 3.0, "flange contact nearer than this raises "
                                    "FLAG_EARLY_FLANGE_CONTACT", lo=0.0, hi=20.0))
        self.health = Health(self, declare(self, "diagnostics_period_s", 1.0, "period of the /diagnostics status",
                                           read_only=True, lo=0.05, hi=60.0))
        self.build = cv.RclpyBuilder()
        self.srv = self.create_service(DiagnoseContact, "diagnose_contact", self.on_request,
                                       callback_group=ReentrantCallbackGroup())

    def on_request(self, req, res):
        try:
            res.diagnostics = self.diagnose(req)
            res.success, res.message = True, "ok"
            self.health.count("served")
        except RailprofError as exc:
            res.success, res.message = False, str(exc)
            self.health.error(f"diagnose_contact: {exc}")
        except Exception as exc:  # never let a request take the node down
            res.success, res.message = False, f"internal error {type(exc).__name__}: {exc}"
            self.health.error(f"diagnose_contact: {res.message}")
        return res

    def diagnose(self, req):
        wl = cv.wheel_from_msg(req.wheel_left, slot=Side.LEFT).value
        wr = cv.wheel_from_msg(req.wheel_right, slot=Side.RIGHT).value
        rl = cv.rail_from_msg(req.rail_left, slot=Side.LEFT).value
        rr = cv.rail_from_msg(req.rail_right, slot=Side.RIGHT).value
        gauge = req.gauge_mm or NOMINAL_GAUGE_MM
        flange_back = req.flange_back_mm or NOMINAL_FLANGE_BACK_MM
        y_max = req.max_displacement_mm or 20.0
        step = req.step_mm or 0.1
        for name, v in (("gauge_mm", gauge), ("flange_back_mm", flange_back), ("rail_inclination", req.rail_inclination),
                        ("max_displacement_mm", y_max), ("step_mm", step)):
            if not math.isfinite(v):
                raise cv.MessageError(f"{name} is {v}, not a finite number")
        if not (0.0 < y_max <= 40.0 and 0.0 < step <= y_max):
            raise cv.MessageError(f"displacements +-{y_max:g} mm at {step:g} mm: need 0 < step <= max <= 40 mm")
        wheelset = Wheelset(wl.profile, wr.profile, flange_back, 0.5 * wl.diameter_mm, 0.5 * wr.diameter_mm)
        track = Track(rl.profile, rr.profile, gauge, req.rail_inclination)
        d = diagnose_contact(wheelset, track, y_max, step)
        return cv.diagnosis_to_msg(d, self.build, time_s=max(rl.time_s, rr.time_s), section_id=rl.section_id,
                                   chainage_m=rl.chainage_m, limits=self.limits,
                                   ids=(rl.measurement_id, rr.measurement_id, wl.measurement_id, wr.measurement_id))


def main(args=None) -> None:
    run_main(lambda: [ContactDiagnoser()], args)
