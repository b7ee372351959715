"""advisor: latched ``grinding_recommendation``, ``maintenance_advice`` and ``profiles_markers``
(``visualization_msgs/MarkerArray`` for RViz2 / Foxglove, :mod:`railprof_ros.markers`); service
``advise_section``.

The latest recommendation and advice in the campaign store are published TRANSIENT_LOCAL with
depth 1, so a subscriber that joins late (or after an advisor restart) still gets them. Results
stored by other nodes (e.g. ``rail_optimiser`` with the same ``store_path``) are picked up every
``poll_period_s`` and published.

``advise_section`` is a thin call: the request's section, rails, wheels and irregularities (the
store's where left empty) go to :func:`railprof_core.advice.section.advise_section`; the advice
comes back as GrindingRecommendation, MaintenanceAdvice and ContactDiagnostics, is kept in the
store and, with ``publish``, published at once. A section that cannot be analysed answers
``success=false`` with the reason. ``quick`` runs the advice's quick settings.

The advice runs on the execution engine of ``railprof advise`` (:mod:`railprof_core.advice.batch`):
``workers`` > 1 starts a local Dask cluster (127.0.0.1 only) for the node's lifetime, which the
section's independent pieces run on; ``scheduler`` (``tcp://HOST:PORT``) uses an existing cluster.
"""
from __future__ import annotations

from contextlib import ExitStack

from railprof_ros.nodes.common import LATCHED_QOS, NAMESPACE, Health, declare, overrides, run_main

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message

from railprof_core.advice.batch import advise_sections
from railprof_core.campaign import Campaign
from railprof_core.errors import RailprofError
from railprof_core.parallel import engine
from railprof_msgs.msg import ContactDiagnostics, GrindingRecommendation, MaintenanceAdvice
from railprof_msgs.srv import AdviseSection
from railprof_ros import convert as cv
from railprof_ros.markers import markers_from_store
from visualization_msgs.msg import MarkerArray
from railprof_ros.store import CampaignStore, Result, default_path

_KINDS = {"grinding_recommendation": GrindingRecommendation, "maintenance_advice": MaintenanceAdvice}
_TYPES = {"grinding_recommendation": "railprof_msgs/msg/GrindingRecommendation",
          "maintenance_advice": "railprof_msgs/msg/MaintenanceAdvice",
          "contact_diagnostics": "railprof_msgs/msg/ContactDiagnostics"}


class Advisor(Node):
    """Latched advice topics fed from the store, and the AdviseSection service."""

    def __init__(self, *, context=None, parameters: dict | None = None, **kw) -> None:
        super().__init__("advisor", namespace=NAMESPACE, context=context,
                         parameter_overrides=overrides(parameters), **kw)
        self.store = CampaignStore(declare(self, "store_path", str(default_path()), "campaign store (SQLite) file",
                                           read_only=True))
        poll = declare(self, "poll_period_s", 1.0, "how often new results in the store are published, s",
                       read_only=True, lo=0.05, hi=3600.0)
        self.health = Health(self, declare(self, "diagnostics_period_s", 1.0, "period of the /diagnostics status",
                                           read_only=True, lo=0.05, hi=60.0))
        self.pubs = {k: self.create_publisher(t, k, LATCHED_QOS) for k, t in _KINDS.items()}
        self.markers_pub = self.create_publisher(MarkerArray, "profiles_markers", LATCHED_QOS)
        self.quick = declare(self, "quick", False, "run the advice with its quick settings (seconds, not minutes)")
        workers = declare(self, "workers", 1, "Dask worker processes of the advice's local cluster, kept for the "
                          "node's lifetime (1: in this process)", read_only=True, lo=1, hi=1024)
        scheduler = declare(self, "scheduler", "", "tcp://HOST:PORT of an existing Dask cluster to advise on "
                            "instead (empty: local; trusted networks only)", read_only=True)
        self._engine = ExitStack()
        self.client = self._engine.enter_context(engine(workers, scheduler or None))
        self.build = cv.RclpyBuilder()
        self._published: dict[str, str] = {}
        group = MutuallyExclusiveCallbackGroup()
        self.srv = self.create_service(AdviseSection, "advise_section", self.on_request, callback_group=group)
        self.create_timer(poll, self.publish_latest, callback_group=group)
        self.publish_latest()

    def publish_latest(self) -> None:
        """Publish the newest stored result of each kind, unless already published; with a new
        recommendation, the markers of every advised section (:mod:`railprof_ros.markers`)."""
        before = self._published.get("grinding_recommendation")
        for kind, msg_type in _KINDS.items():
            r = self.store.latest_result(kind)
            if r is None or r.payload is None or self._published.get(kind) == r.result_id:
                continue
            try:
                msg = deserialize_message(r.payload, msg_type)
            except Exception as exc:  # a damaged record must not stop the others
                self.health.error(f"stored {kind} {r.result_id!r} cannot be read: {exc}")
                self._published[kind] = r.result_id
                continue
            self.pubs[kind].publish(msg)
            self._published[kind] = r.result_id
            self.health.count(f"published_{kind}")
        if self._published.get("grinding_recommendation") not in (None, before):
            types = {**_KINDS, "contact_diagnostics": ContactDiagnostics}
            try:
                self.markers_pub.publish(markers_from_store(self.store, self.build,
                                                            lambda payload, kind: deserialize_message(payload, types[kind])))
            except Exception as exc:  # the advice topics must not depend on the drawing
                self.health.error(f"profiles_markers: {type(exc).__name__}: {exc}")

    def on_request(self, req, res):
        try:
            self.advise(req, res)
        except RailprofError as exc:
            res.success, res.message = False, str(exc)
        except Exception as exc:  # never let a request take the node down
            res.success, res.message = False, f"internal error {type(exc).__name__}: {exc}"
        if not res.success:
            self.health.error(f"advise_section {req.section_id!r}: {res.message}")
        return res

    def campaign(self, req) -> Campaign:
        """The request's inputs, the store's where the request leaves them empty. An inline
        SectionInfo is stored first (the latest SectionInfo wins), so the results stored after the
        analysis have their section."""
        if req.section.section_id:
            s = cv.section_from_msg(req.section)
            if s.section_id != req.section_id:
                raise cv.MessageError(f"the request's section is {s.section_id!r}, not section_id {req.section_id!r}")
            self.store.put_section(s)
        base = cv.campaign_from_store(self.store, req.section_id)
        sections = {s.section_id: s for s in base.sections}
        rails = [cv.rail_from_msg(m, sections).value for m in req.rail_profiles] or list(base.rails)
        wheels = [cv.wheel_from_msg(w).value for w in req.wheels] or list(base.wheels)
        irr = [cv.irregularity_from_msg(g, sections) for g in req.irregularities] or list(base.irregularities)
        return Campaign(tuple(sections.values()), tuple(rails), tuple(wheels), tuple(irr),
                        name=f"advisor request for {req.section_id}")

    def advise(self, req, res) -> None:
        if not req.section_id:
            raise cv.MessageError("advise_section needs a section_id")
        advice, = advise_sections(self.campaign(req), [req.section_id], quick=self.quick, seed=int(req.seed),
                                  client=self.client)
        if advice.status != "advised":
            res.success, res.message = False, advice.rationale
            return
        now = self.get_clock().now().nanoseconds * 1e-9
        rec, adv, diag = cv.advice_to_msgs(advice, self.build, now)
        for kind, msg in (("grinding_recommendation", rec), ("maintenance_advice", adv), ("contact_diagnostics", diag)):
            self.store.add_result(Result(f"{rec.recommendation_id}-{kind}", kind, req.section_id,
                                         payload=serialize_message(msg), payload_type=f"cdr:{_TYPES[kind]}",
                                         summary={"rationale": advice.rationale}, inputs_hash=rec.inputs_hash,
                                         software_version=rec.software_version))
        if req.publish:
            self.publish_latest()
        res.success, res.message = True, advice.rationale
        res.recommendation, res.advice, res.diagnostics = rec, adv, diag
        self.health.count("advised")

    def destroy_node(self) -> None:
        super().destroy_node()
        self._engine.close()
        self.store.close()


def main(args=None) -> None:
    run_main(lambda: [Advisor()], args)
