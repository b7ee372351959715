"""Checkpoints of a wear prediction: the state after every completed step, resumable.

One directory per run: ``state.npz`` (every step's profiles, applied depths, contact states) and
``state.json`` (input hash, step records), both written to a temporary file and renamed into place,
so an interrupted run loses at most the step in progress and never leaves a half-written state.
A run resumes only with the same inputs (:func:`railprof_core.wear.prediction.input_hash`).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from ..errors import ParameterError
from ..profiles import ProfileKind
from .update import ArcProfile

STATE_NPZ = "state.npz"
STATE_JSON = "state.json"


def _pack(arcs_or_depths, key: str) -> np.ndarray:
    """Nested [step][rail][section] arrays → one NaN-padded array (steps, rails, sections, nodes)."""
    n = max(len(_values(x, key)) for step in arcs_or_depths for rail in step for x in rail)
    out = np.full((len(arcs_or_depths), len(arcs_or_depths[0]), len(arcs_or_depths[0][0]), n), np.nan)
    for p, step in enumerate(arcs_or_depths):
        for r, rail in enumerate(step):
            for j, x in enumerate(rail):
                v = _values(x, key)
                out[p, r, j, :v.size] = v
    return out


def _values(x, key: str) -> np.ndarray:
    return np.asarray(getattr(x, key) if isinstance(x, ArcProfile) else x)


def _unpack_arcs(s: np.ndarray, y: np.ndarray, z: np.ndarray, names, kind: ProfileKind = ProfileKind.RAIL) -> list:
    out = []
    for p in range(s.shape[0]):
        step = [[] for _ in range(s.shape[1])]
        for r in range(s.shape[1]):
            for j in range(s.shape[2]):
                ok = np.isfinite(s[p, r, j])
                step[r].append(ArcProfile(s[p, r, j, ok], y[p, r, j, ok], z[p, r, j, ok], names[r], kind))
        out.append(step)
    return out


def _atomic(path: Path, write) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        write(fh)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def save(directory: str | Path, digest: str, run) -> Path:
    """Write the state of ``run`` (prediction._Run) after its last completed step."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    arrays = {"s": _pack(run.arcs, "s_mm"), "y": _pack(run.arcs, "y_mm"), "z": _pack(run.arcs, "z_mm")}
    if run.applied:
        arrays["applied"] = _pack(run.applied, "")
    if run.wheel_arcs:
        wheel = [[[a]] for a in run.wheel_arcs]
        arrays.update(wheel_s=_pack(wheel, "s_mm"), wheel_y=_pack(wheel, "y_mm"), wheel_z=_pack(wheel, "z_mm"))
    if run.warm is not None:
        arrays["warm_x"] = run.warm[1]
    for i, c in enumerate(run.contact):
        arrays[f"rrd_y_{i}"], arrays[f"rrd_{i}"] = c.y_mm, c.rrd_mm
        arrays[f"rail_y_left_{i}"], arrays[f"rail_y_right_{i}"] = c.rail_y_left_mm, c.rail_y_right_mm
    _atomic(d / STATE_NPZ, lambda fh: np.savez_compressed(fh, **arrays))
    meta = {
        "input_hash": digest, "completed_steps": len(run.steps),
        "steps": [s.to_json() for s in run.steps],
        "contact": [{"equivalent_conicity": c.equivalent_conicity, "max_contact_jump_mm": c.max_contact_jump_mm}
                    for c in run.contact],
        "static_wheel_load_n": run.static_wheel_load_n,
        "warm_start_m": run.warm[0] if run.warm is not None else None,
        "names": [run.nominal[0].name, run.nominal[1].name],
    }
    _atomic(d / STATE_JSON, lambda fh: fh.write(json.dumps(meta).encode()))
    return d


def holds_state(directory: str | Path) -> bool:
    """Whether ``directory`` holds a saved state (both files)."""
    d = Path(directory)
    return (d / STATE_JSON).is_file() and (d / STATE_NPZ).is_file()


def restore(directory: str | Path, digest: str, run) -> bool:
    """Load a saved state into ``run``; False when the directory holds none. Raises
    :class:`ParameterError` when it holds another run's state (different inputs)."""
    from .prediction import ContactState, WearStep

    d = Path(directory)
    if not holds_state(d):
        return False
    meta = json.loads((d / STATE_JSON).read_text())
    if meta["input_hash"] != digest:
        raise ParameterError(f"{d} holds a run with other inputs (hash {meta['input_hash']}, this run {digest}); "
                             "use a new directory or the same inputs")
    with np.load(d / STATE_NPZ) as z:
        n_done = int(meta["completed_steps"])
        run.arcs = _unpack_arcs(z["s"], z["y"], z["z"], meta["names"])
        if n_done:
            a = z["applied"]
            run.applied = [[[a[p, r, j][np.isfinite(a[p, r, j])] for j in range(a.shape[2])] for r in range(2)]
                           for p in range(a.shape[0])]
        if "wheel_s" in z:
            run.wheel_arcs = [a[0][0] for a in _unpack_arcs(z["wheel_s"], z["wheel_y"], z["wheel_z"], [run.wheel.name],
                                                           ProfileKind.WHEEL)]
        run.contact = [ContactState(c["equivalent_conicity"], c["max_contact_jump_mm"], z[f"rrd_y_{i}"], z[f"rrd_{i}"],
                                    z[f"rail_y_left_{i}"], z[f"rail_y_right_{i}"])
                       for i, c in enumerate(meta["contact"])]
        run.warm = (float(meta["warm_start_m"]), np.array(z["warm_x"])) if meta.get("warm_start_m") is not None else None
    run.steps = [WearStep.from_json(s) for s in meta["steps"]]
    run.static_wheel_load_n = float(meta["static_wheel_load_n"])
    return True
