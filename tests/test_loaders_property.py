"""Property tests of the loaders: any document either loads into a valid object or raises
drakevia's own error (never a TypeError, KeyError, numpy or C++ error)."""

from __future__ import annotations

import copy
import json
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drakevia.errors import DrakeviaError
from drakevia.planning.experiments import experiment_spec
from drakevia.planning.results import KickPlan
from drakevia.planning.spec import KickSpec

SETTINGS = settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=True),
                    st.text(max_size=8), st.sampled_from(["1e-3", "0.8", "abc", "nan", "inf", "-1", "true"]))
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                       st.dictionaries(st.text(max_size=6), inner, max_size=4)),
                      max_leaves=12)


def _spec_fields() -> dict:
    return KickSpec().to_dict()


@st.composite
def spec_documents(draw):
    """A valid spec with some fields (top-level or nested) replaced by random values, added or dropped."""
    doc = _spec_fields()
    for _ in range(draw(st.integers(1, 4))):
        key = draw(st.sampled_from(sorted(doc)))
        if isinstance(doc[key], dict) and draw(st.booleans()):
            sub = draw(st.sampled_from(sorted(doc[key]) or ["x"]))
            doc[key][sub] = draw(values)
        elif draw(st.integers(0, 9)) == 0:
            doc.pop(key)
        else:
            doc[key] = draw(values)
    if draw(st.integers(0, 9)) == 0:
        doc[draw(st.text(max_size=5))] = draw(values)
    return doc


def _loads_or_refuses(load, doc):
    try:
        obj = load(doc)
    except DrakeviaError:
        return None
    return obj


@SETTINGS
@given(spec_documents())
def test_spec_documents_load_or_raise_drakevia_errors(doc):
    spec = _loads_or_refuses(KickSpec.from_dict, doc)
    if spec is not None:  # a loaded spec is valid: typed, finite, and round-trips
        assert isinstance(spec.tf_s, float) and math.isfinite(spec.tf_s)
        assert all(isinstance(t, float) and 0 < t < spec.tf_s for t in spec.via_times_s)
        assert isinstance(spec.sip.max_rounds, int) and isinstance(spec.limits.leg_clearance, bool)
        assert KickSpec.from_dict(json.loads(json.dumps(spec.to_dict()))) == spec


@SETTINGS
@given(values)
def test_any_document_as_spec(doc):
    _loads_or_refuses(KickSpec.from_dict, doc)


@SETTINGS
@given(st.binary(max_size=200), st.sampled_from([".yaml", ".json", ""]))
def test_any_bytes_as_spec_or_plan_file(tmp_path_factory, raw, suffix):
    path = tmp_path_factory.mktemp("f") / f"doc{suffix}"
    path.write_bytes(raw)
    _loads_or_refuses(KickSpec.load, path)
    _loads_or_refuses(KickPlan.load, path)


@pytest.fixture(scope="module")
def plan_doc():
    from drakevia.planning.pipeline import plan

    result = plan(experiment_spec("1-c"))
    return json.loads(json.dumps(result.to_dict()))


def _paths(doc, prefix=()):
    """Every (path, value) of a nested document, lists of numbers counted as leaves too."""
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield prefix + (k,), v
            yield from _paths(v, prefix + (k,))
    elif isinstance(doc, list) and len(doc) <= 20:
        for i, v in enumerate(doc):
            yield prefix + (i,), v
            yield from _paths(v, prefix + (i,))
    elif isinstance(doc, list):  # long sample arrays: a few entries
        for i in (0, len(doc) // 2, len(doc) - 1):
            yield prefix + (i,), doc[i]
            yield from _paths(doc[i], prefix + (i,))


@SETTINGS
@given(st.data())
def test_tampered_plan_documents_load_or_raise_drakevia_errors(plan_doc, data):
    doc = copy.deepcopy(plan_doc)
    paths = list(_paths(doc))
    for _ in range(data.draw(st.integers(1, 3))):
        path, _ = data.draw(st.sampled_from(paths))
        parent = doc
        try:
            for key in path[:-1]:
                parent = parent[key]
            if data.draw(st.integers(0, 5)) == 0 and isinstance(parent, (dict, list)):
                del parent[path[-1]]
            else:
                parent[path[-1]] = data.draw(values)
        except (KeyError, IndexError, TypeError):
            continue
    plan = _loads_or_refuses(KickPlan.from_dict, doc)
    if plan is not None:  # a loaded plan is whole: X has the right shape and defines its samples
        assert plan.x().shape == (2 * len(plan.joint_names) * len(plan.t_via),)
        traj = plan.trajectory()
        assert traj.value([0.0, plan.tf]).shape == (2, len(plan.joint_names))


def test_the_untampered_plan_loads(plan_doc):
    plan = KickPlan.from_dict(copy.deepcopy(plan_doc))
    assert plan.success and plan.experiment == "1-c"
