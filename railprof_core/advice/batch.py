"""Many sections of a campaign advised at once: one task per section on the execution engine
(:mod:`railprof_core.parallel`: a local cluster, an existing one, or in-process), each result
written to the out folder as soon as it is done, and a rerun resumed from those results.

In ``out_dir/sections/``, per section (file names :func:`~.report.figure_stem`): ``<stem>.json``,
the section's ``advice.json`` entry, and ``<stem>.pickle``, the :class:`~.section.SectionAdvice`
the report plots from. Both are written to a temporary file first and renamed, so a killed run
leaves whole files only. With ``resume`` a section whose stored run key (its inputs' hash,
parameters, quick, seed and software version: :func:`run_key`) is unchanged is loaded instead of
computed; the pickles are trusted as this program's own output, so resume only from folders you
wrote.
"""

from __future__ import annotations

import json
import os
import pickle
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from threadpoolctl import threadpool_limits

from .. import __version__
from ..campaign.model import Campaign
from ..parallel import as_done
from .recommend import AdviceParameters
from .report import figure_stem, json_default
from .section import SectionAdvice, advise_section, failed_entry, input_hash, provenance, run_parameters

if TYPE_CHECKING:
    from distributed import Client

RESULTS_DIR = "sections"
"""The folder of the per-section results inside ``out_dir``."""


def run_key(inputs_all: str, params: dict, quick: bool, seed: int, software_version: str) -> str:
    """What a stored result must match to be reused: the inputs' hash (``provenance["inputs"]["all"]``),
    the parameters, quick, seed and software version, as one canonical JSON string."""
    return json.dumps({"inputs": inputs_all, "parameters": params, "quick": bool(quick), "seed": int(seed),
                       "software_version": software_version}, sort_keys=True, default=str)


def _stored_key(advice: SectionAdvice) -> str:
    p = advice.provenance
    return run_key(p["inputs"]["all"], p["parameters"], p["quick"], p["seed"], p["software_version"])


def _write_atomic(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def store_result(advice: SectionAdvice, folder: Path) -> None:
    """Write a section's JSON entry and pickle into ``folder`` (created), each atomically."""
    folder.mkdir(parents=True, exist_ok=True)
    stem = figure_stem(advice.section_id)
    _write_atomic(folder / f"{stem}.json", json.dumps(advice.to_dict(), indent=1, allow_nan=False,
                                                      default=json_default).encode())
    _write_atomic(folder / f"{stem}.pickle", pickle.dumps(advice, protocol=pickle.HIGHEST_PROTOCOL))


def load_result(folder: Path, section_id: str, key: str) -> SectionAdvice | None:
    """The stored advice of a section when it was advised under ``key``; None when there is none,
    it cannot be read (e.g. written by another version) or its key differs."""
    try:
        advice = pickle.loads((folder / f"{figure_stem(section_id)}.pickle").read_bytes())
        ok = (isinstance(advice, SectionAdvice) and advice.section_id == section_id and advice.status == "advised"
              and _stored_key(advice) == key)
    except Exception:  # noqa: BLE001 — an unreadable record is recomputed, not fatal
        return None
    return advice if ok else None


def _advise(section_id: str, campaign: Campaign, seed: int, params: AdviceParameters) -> SectionAdvice:
    """One section's task, its BLAS on one thread wherever it runs (as in the workers,
    :data:`~railprof_core.parallel.WORKER_ENV`): a threaded BLAS sums in another order, and the
    last bits can change which design scheme wins."""
    with threadpool_limits(limits=1):
        return advise_section(campaign, section_id, quick=params.quick_mode, seed=seed, params=params)


def _failed(campaign: Campaign, section_id: str, p: AdviceParameters, seed: int, exc: BaseException) -> SectionAdvice:
    """The not-analysed advice of a section whose task failed (raised or lost its worker)."""
    name = type(exc).__name__
    why = (f"the worker running it died ({name}: {exc})" if name == "KilledWorker"
           else f"its task failed ({name}: {exc})")
    msg = f"{why}; the other sections are unaffected"
    return SectionAdvice(section_id, "not analysed", False, f"not analysed: {msg}", failed_entry(section_id, msg),
                         provenance(campaign, section_id, p, seed), error=msg)


def advise_sections(campaign: Campaign, section_ids: list[str], *, quick: bool = False, seed: int = 0,
                    params: AdviceParameters | None = None, client: Client | None = None,
                    out_dir: Path | None = None, resume: bool = False,
                    on_done: Callable[[SectionAdvice, bool], None] | None = None) -> list[SectionAdvice]:
    """The advice of each section (in the order of ``section_ids``), each a task on ``client``
    (:func:`railprof_core.parallel.engine`; None: in this process). Every advised section is
    stored in ``out_dir/sections`` as soon as it is done; with ``resume`` one stored under the
    same run key is loaded instead. A task that raises or whose worker dies gives that section
    "not analysed" with the reason; the others go on. ``on_done(advice, resumed)`` is called in
    this process as each section is finished or loaded."""
    p = run_parameters(quick, params)
    folder = Path(out_dir) / RESULTS_DIR if out_dir is not None else None
    results: dict[str, SectionAdvice] = {}
    if resume and folder is not None:
        for sid in section_ids:
            key = run_key(input_hash(campaign, sid)["all"], p.to_dict(), p.quick_mode, seed, __version__)
            stored = load_result(folder, sid, key)
            if stored is not None:
                results[sid] = stored
                if on_done is not None:
                    on_done(stored, True)
    todo = [sid for sid in dict.fromkeys(section_ids) if sid not in results]
    for i, advice, exc in as_done(client, _advise, todo, campaign, seed, p):
        sid = todo[i]
        advice = _failed(campaign, sid, p, seed, exc) if exc is not None else advice
        if folder is not None and advice.status == "advised":
            store_result(advice, folder)
        results[sid] = advice
        if on_done is not None:
            on_done(advice, False)
    return [results[sid] for sid in section_ids]


__all__ = ["RESULTS_DIR", "advise_sections", "load_result", "run_key", "store_result"]
