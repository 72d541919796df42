"""The premise of ``planning.rest_ends``: from rest to rest (Eq. 3) the constraint rows at t = 0 and
tf are the same for every X, so a limit broken there is broken for every X."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from drakevia import experiment_spec, prepare_problem
from drakevia.errors import InputError
from drakevia.planning.rest_ends import check_rest_ends


@pytest.mark.parametrize("name", ["1-a", "2-a"])
def test_the_rows_at_both_ends_do_not_depend_on_x(name):
    problem = prepare_problem(experiment_spec(name))
    cons, rng = problem.cons, np.random.default_rng(3)
    ends = np.array([0.0, cons.tf])
    base = cons.evaluate(np.zeros(problem.param.n_x), ends, gradient=True)
    other = cons.evaluate(rng.normal(0.0, 2.0, problem.param.n_x), ends, gradient=False)
    assert np.abs(base.values - other.values).max() < 1e-9
    assert np.abs(base.jacobians).max() < 1e-9  # and no row there has a gradient in X
    check_rest_ends(problem)  # the paper's limits hold at rest


def test_the_fraction_named_is_what_the_posture_needs():
    """Just below the need it is refused, just above it passes (the solve may still fail later)."""
    spec = experiment_spec("1-a")
    with pytest.raises(InputError, match="at least 0.837") as info:
        check_rest_ends(prepare_problem(spec.replace(limits=replace(spec.limits, torque_fraction=0.5))))
    need = float(str(info.value).split("at least ")[1].split(":")[0])
    low, high = (replace(spec.limits, torque_fraction=need * f) for f in (0.999, 1.001))
    with pytest.raises(InputError):
        check_rest_ends(prepare_problem(spec.replace(limits=low)))
    check_rest_ends(prepare_problem(spec.replace(limits=high)))
