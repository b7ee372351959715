"""``visualization_msgs/MarkerArray`` of the advice, for RViz2 and Foxglove (``/railprof/profiles_markers``).

Built from the stored result messages, so every advised section is shown, after a restart too:
per section (marker namespace = section id, frame ``railprof/<section_id>``) the measured rails
(grey), the recommended target profiles (green), the removal band between them (orange), the
contact points of the fleet's mean wheels on the rails over the diagnosed displacements (blue) and
a label. The frame is the track cross-section seen in the running direction: x along the track,
y to the left, z up, metres; each rail's profile frame (y to the field side, z down, mm;
``docs/frames.md``) is drawn with its crown at y = ±:data:`CROWN_Y_M`, without the inclination.
No rclpy here: messages come from a builder (:class:`~railprof_ros.convert.RclpyBuilder`).
"""
from __future__ import annotations

import numpy as np

from railprof_ros.convert import LEFT

CROWN_Y_M = 0.75
"""Lateral position (m) of each rail's crown in the drawing: half the 1500 mm between rail-head
centres of standard-gauge track (a drawing position, not the laid geometry)."""
FRAME_PREFIX = "railprof/"
GREY, GREEN, ORANGE, BLUE, WHITE = ((0.6, 0.6, 0.6, 1.0), (0.1, 0.8, 0.2, 1.0), (1.0, 0.55, 0.0, 0.6),
                                    (0.2, 0.4, 1.0, 1.0), (1.0, 1.0, 1.0, 1.0))
LINE_STRIP, TEXT_VIEW_FACING, POINTS, TRIANGLE_LIST = 4, 9, 8, 11
"""visualization_msgs/Marker types used."""
LINE_WIDTH_M = 0.0006
POINT_SIZE_M = 0.0015
TEXT_SIZE_M = 0.01


def frame_of(section_id: str) -> str:
    return FRAME_PREFIX + section_id


def _track_points(side: int, y_mm, z_mm) -> np.ndarray:
    """(n, 3) track-frame points (m) of a profile-frame rail on ``side``."""
    sign = 1.0 if side == LEFT else -1.0  # the left rail's field side is +y of the track
    y, z = np.asarray(y_mm, dtype=float), np.asarray(z_mm, dtype=float)
    return np.column_stack([np.zeros_like(y), sign * (CROWN_Y_M + 1e-3 * y), -1e-3 * z])


def _marker(build, header, ns: str, mid: int, kind: int, color, points: np.ndarray, scale: float, text: str = ""):
    pts = [build("geometry_msgs/msg/Point", x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in points]
    pose = build("geometry_msgs/msg/Pose", position=build("geometry_msgs/msg/Point", x=0.0, y=0.0, z=0.0),
                 orientation=build("geometry_msgs/msg/Quaternion", x=0.0, y=0.0, z=0.0, w=1.0))
    if kind == TEXT_VIEW_FACING:  # placed by its pose
        pose.position.z = float(points[0][2])
        pts = []
    return build("visualization_msgs/msg/Marker", header=header, ns=ns, id=mid, type=kind, action=0, pose=pose,
                 scale=build("geometry_msgs/msg/Vector3", x=scale, y=scale, z=scale),
                 color=build("std_msgs/msg/ColorRGBA", r=color[0], g=color[1], b=color[2], a=color[3]),
                 points=pts, text=text, frame_locked=False)


def _band(measured: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Triangles (TRIANGLE_LIST points) filling between two polylines sampled at the same y."""
    tri = []
    for i in range(len(measured) - 1):
        a, b, c, d = measured[i], measured[i + 1], target[i], target[i + 1]
        tri += [a, b, c, b, d, c]
    return np.array(tri).reshape(-1, 3)


def section_markers(recommendation, diagnostics, build) -> list:
    """The markers of one section from its GrindingRecommendation and (optionally) ContactDiagnostics."""
    sid = recommendation.section_id
    header = build("std_msgs/msg/Header", stamp=recommendation.header.stamp, frame_id=frame_of(sid))
    out, k = [], 0
    for g in (recommendation.left, recommendation.right):
        m = g.measured_profile
        if len(m.y_mm) < 2:
            continue
        my, mz = np.asarray(m.y_mm), np.asarray(m.z_mm)
        measured = _track_points(g.side, my, mz)
        out.append(_marker(build, header, sid, k, LINE_STRIP, GREY, measured, LINE_WIDTH_M))
        t = g.target_profile
        if g.grinding_required and len(t.y_mm) >= 2:
            ty, tz = np.asarray(t.y_mm), np.asarray(t.z_mm)
            out.append(_marker(build, header, sid, k + 1, LINE_STRIP, GREEN, _track_points(g.side, ty, tz), LINE_WIDTH_M))
            y = np.linspace(max(my[0], ty[0]), min(my[-1], ty[-1]), 200)
            band = _band(_track_points(g.side, y, np.interp(y, my, mz)), _track_points(g.side, y, np.interp(y, ty, tz)))
            out.append(_marker(build, header, sid, k + 2, TRIANGLE_LIST, ORANGE, band, 1.0))
        if diagnostics is not None:
            cy = np.asarray(diagnostics.contact_rail_left_y_mm if g.side == LEFT else diagnostics.contact_rail_right_y_mm)
            cy = cy[np.isfinite(cy) & (cy >= my[0]) & (cy <= my[-1])]
            if cy.size:
                out.append(_marker(build, header, sid, k + 3, POINTS, BLUE, _track_points(g.side, cy, np.interp(cy, my, mz)),
                                   POINT_SIZE_M))
        k += 4
    label = (f"{sid}: " + ", ".join(f"{'left' if g.side == LEFT else 'right'} "
                                    + (f"grind {g.max_removal_mm:.2f} mm" if g.grinding_required else "no grinding")
                                    for g in (recommendation.left, recommendation.right)))
    out.append(_marker(build, header, sid, k, TEXT_VIEW_FACING, WHITE, np.array([[0.0, 0.0, 0.03]]), TEXT_SIZE_M, label))
    return out


def markers_from_store(store, build, deserialize) -> object:
    """One MarkerArray with the markers of every section's latest stored recommendation
    (``deserialize(payload, kind)`` turns a stored CDR payload into a message)."""
    markers = []
    for s in store.sections():
        rec = store.latest_result("grinding_recommendation", s.section_id)
        if rec is None or rec.payload is None:
            continue
        diag = store.latest_result("contact_diagnostics", s.section_id)
        markers += section_markers(deserialize(rec.payload, "grinding_recommendation"),
                                   None if diag is None or diag.payload is None else
                                   deserialize(diag.payload, "contact_diagnostics"), build)
    return build("visualization_msgs/msg/MarkerArray", markers=markers)


__all__ = ["CROWN_Y_M", "frame_of", "markers_from_store", "section_markers"]
