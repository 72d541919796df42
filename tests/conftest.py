"""Session-wide fixtures: the HOAP-3 model and the plans of 1-a, 2-a and 1-a', each built once
(once per pytest-xdist worker process: the run uses two, see pyproject.toml's addopts).

Plans are frozen dataclasses, so sharing them across modules cannot leak state.
"""

from __future__ import annotations

import numpy as np
import pytest

from drakevia import HumanoidModel, KickPlan, experiment_spec, load_model, plan, replan
from drakevia.planning.experiments import replan_case


def pytest_addoption(parser: pytest.Parser, pluginmanager: pytest.PytestPluginManager) -> None:
    """Without pytest-xdist (a plain ``pip install pytest``, or ``-p no:xdist``), accept the two-worker
    options that pyproject.toml's addopts give, so that ``pytest`` still runs, in one process."""
    if pluginmanager.has_plugin("xdist"):
        return
    group = parser.getgroup("xdist-absent", "pytest-xdist is not installed: its options are ignored")
    ignored = "ignored without pytest-xdist (the run is serial)"
    group.addoption("--numprocesses", dest="xdist_absent_numprocesses", default=None, help=ignored)
    group.addoption("--dist", dest="xdist_absent_dist", default="no", help=ignored)


def pytest_report_header(config: pytest.Config) -> str | None:
    """Say so when the run is serial because pytest-xdist is missing."""
    if config.pluginmanager.has_plugin("xdist"):
        return None
    return "pytest-xdist is not installed: one process (python -m pip install -e '.[test]' installs it)"


@pytest.fixture(scope="session")
def model() -> HumanoidModel:
    """The shipped HOAP-3 model."""
    return load_model()


@pytest.fixture(scope="session")
def ground(model: HumanoidModel) -> KickPlan:
    """Table 1's ground kick 1-a."""
    return plan(experiment_spec("1-a"), model)


@pytest.fixture(scope="session")
def air(model: HumanoidModel) -> KickPlan:
    """Table 1's air kick 2-a."""
    return plan(experiment_spec("2-a"), model)


@pytest.fixture(scope="session")
def half(ground: KickPlan, model: HumanoidModel) -> KickPlan:
    """Table 2's re-plan 1-a' of 1-a (Eq. 10)."""
    return replan(ground, scale=replan_case("1-a'").scale, model=model, name="1-a'")


def _assert_built() -> None:
    """Both compiled extensions were built (the test install builds them): a machine without a C compiler
    fails here, loudly, instead of testing the numpy passes twice."""
    from drakevia.certify import taylor_compiled
    from drakevia.model import rnea_compiled

    for name, module in (("drakevia.model._rnea", rnea_compiled), ("drakevia.certify._taylor_ne", taylor_compiled)):
        assert module.available(), f"{name} was not built (setup.py needs a C compiler)"


@pytest.fixture(scope="module", params=["compiled", "numpy"])
def passes(request: pytest.FixtureRequest):
    """The compiled kernels (BatchDynamics' Newton-Euler pass and the certificate's Taylor-model pass) and the
    numpy passes (``passes.numpy_passes()``, which switches both); modules that use it run twice."""
    from drakevia.model.passes import numpy_passes

    if request.param == "compiled":
        _assert_built()
        yield request.param
    else:
        with numpy_passes():
            yield request.param


@pytest.fixture(scope="session")
def column_fd():
    """Central differences (step h) of one grid-row column of ``cons.evaluate`` with respect to X: (K, n_x)."""

    def fd(cons, x: np.ndarray, t: np.ndarray, col: int, h: float = 1e-6) -> np.ndarray:
        out = np.empty((len(t), cons.n_x))
        for i in range(cons.n_x):
            e = np.zeros(cons.n_x)
            e[i] = h
            out[:, i] = (cons.evaluate(x + e, t, gradient=False).values[:, col]
                         - cons.evaluate(x - e, t, gradient=False).values[:, col]) / (2 * h)
        return out

    return fd


@pytest.fixture(scope="session")
def kernel():
    """The certificate's extension module (tests/test_certify_compiled*.py; asserted built)."""
    from drakevia.certify import taylor_compiled

    _assert_built()
    return taylor_compiled._kernel()


@pytest.fixture(scope="session")
def cons(ground: KickPlan, model: HumanoidModel):
    """The 1-a plan's grid constraints."""
    from drakevia.planning.pipeline import prepare_problem

    return prepare_problem(ground.kick_spec(), model).cons


@pytest.fixture(scope="session")
def tree(model: HumanoidModel):
    """The model's dynamics tree view."""
    from drakevia.model.batch_dynamics import BatchDynamics

    return BatchDynamics.of(model).tree


@pytest.fixture(scope="session")
def intervals():
    """kk random sub-intervals [t_lo, t_hi] of a plan's segments (a few us to a whole segment)."""

    def draw(cons, kk: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        breaks = cons.param.basis.breaks
        seg = rng.integers(0, len(breaks) - 1, kk)
        h = np.diff(breaks)[seg]
        width = h * np.exp(rng.uniform(np.log(1e-4), 0.0, kk))
        t_lo = breaks[seg] + rng.random(kk) * (h - width)
        return t_lo, np.minimum(t_lo + width, breaks[seg + 1])

    return draw
