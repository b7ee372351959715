"""The suite's shared set-ups and its split over pytest-xdist workers (issue 15 §5).

``make test`` runs ``pytest -n 2 --dist loadgroup --no-loadscope-reorder``: each xdist worker is a
process with its own session, so a module- or session-scoped fixture is computed once *per worker
that runs a test needing it*. :func:`pytest_collection_modifyitems` therefore puts every test that
shares a costly fixture into one ``xdist_group`` (one worker):

* a module with module-scoped fixtures is one group (the fixtures are built once), except where
  :data:`SPLIT_BY_FIXTURE` names fixtures whose tests may go to different workers (each fixture's
  tests are one group there: the two hindcast fixtures run side by side);
* the tests using a session fixture of this file listed in :data:`SHARED` are one group across
  modules;
* every other test is scheduled on its own.

The groups known to be long (:data:`LONG_FIRST`, measured) are sent first, so that the other worker
works through the short ones meanwhile. The order only balances the workers; what runs is the same.
"""
from __future__ import annotations

import pytest

#: module -> fixtures whose users are grouped per fixture (not the module as a whole)
SPLIT_BY_FIXTURE = {"tests/test_hindcast.py": ("twin", "three")}

#: session fixtures of this file whose users, in whatever module, form one group
SHARED = {"bag_quick_advice": "bag-quick-advice"}

#: groups in the order they are sent first (longest first, from --durations on 2 cores)
LONG_FIRST = ("tests/test_hindcast.py::three", "tests/test_hindcast.py::twin")


# --------------------------------------------------------------------------------------------------
# Shared set-ups
# --------------------------------------------------------------------------------------------------


@pytest.fixture(scope="session")
def bag_quick_advice():
    """``bag_quick_advice(section_id)``: ``advise_section`` of that section of the bundled sample bag
    (``read_campaign(SAMPLE_BAG)``), quick mode, seed 0; computed once per session (per xdist
    worker) and shared, so a test must not change what it gets."""
    from railprof_core.advice.section import advise_section
    from railprof_ros.bags import read_campaign
    from railprof_ros.cli.advise import SAMPLE_BAG

    campaign = read_campaign(SAMPLE_BAG)
    done: dict[str, object] = {}

    def get(section_id: str):
        if section_id not in done:
            done[section_id] = advise_section(campaign, section_id, quick=True, seed=0)
        return done[section_id]

    return get


# --------------------------------------------------------------------------------------------------
# Grouping for pytest-xdist
# --------------------------------------------------------------------------------------------------


def _broad_fixtures(item: pytest.Item) -> list[tuple[str, str]]:
    """(scope, name) of the module-, package- and session-scoped fixtures the item uses."""
    info = getattr(item, "_fixtureinfo", None)
    if info is None:
        return []
    out = []
    for name in info.names_closure:
        defs = info.name2fixturedefs.get(name)
        if defs and defs[-1].scope in ("module", "package", "session") and name != "tmp_path_factory":
            out.append((defs[-1].scope, name))
    return out


def _module(item: pytest.Item) -> str:
    return item.nodeid.split("::", 1)[0]


def pytest_collection_modifyitems(config, items):
    if not getattr(config.option, "loadgroup", False) and config.getoption("dist", "no") != "loadgroup":
        return  # (an xdist worker has dist "no" and the option loadgroup)
    # a module is one group when any of its tests uses a module-scoped fixture (some are reached
    # only through request.getfixturevalue, so the whole module goes together)
    broad = {item.nodeid: _broad_fixtures(item) for item in items}
    grouped_modules = {_module(item) for item in items if any(sc == "module" for sc, _ in broad[item.nodeid])}
    parent: dict[str, str] = {}

    def root(label: str) -> str:
        while parent[label] != label:
            label = parent[label]
        return label

    touched = {}
    for item in items:
        module, names = _module(item), {n for _, n in broad[item.nodeid]}
        labels = [SHARED[n] for n in sorted(names) if n in SHARED]
        if module in SPLIT_BY_FIXTURE:
            labels += [f"{module}::{n}" for n in SPLIT_BY_FIXTURE[module] if n in names]
        elif module in grouped_modules:
            labels.append(module)
        for label in labels:
            parent.setdefault(label, label)
        for label in labels[1:]:  # tests sharing fixtures of two groups join them
            a, b = root(labels[0]), root(label)
            if a != b:
                parent[b] = a
        touched[item.nodeid] = labels[0] if labels else None
    rank: dict[str, int] = {}
    for i, label in enumerate(LONG_FIRST):
        if label in parent:
            rank.setdefault(root(label), i)
    groups = {}
    for item in items:
        g = root(touched[item.nodeid]) if touched[item.nodeid] else None
        groups[item.nodeid] = g
        if g is not None:
            item.add_marker(pytest.mark.xdist_group(g))
    items.sort(key=lambda it: rank.get(groups[it.nodeid], len(LONG_FIRST)))  # stable: the rest keep their order
