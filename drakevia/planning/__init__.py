"""Planning: specs, experiments, the kick task, constraints, the program, the SIP loop, results.

Modules: ``spec`` (KickSpec and its parts), ``experiments`` (Tables 1 and 2), ``task`` (impact
equalities and cost), ``constraints`` (the semi-infinite families), ``guess``, ``program``
(one MathematicalProgram solve), ``sip`` (the semi-infinite loop), ``pipeline`` (plan, replan),
``results`` (KickPlan), ``build`` (build_plan), ``joined`` (a plan re-planned at t0: two pieces),
``online`` (replan_from_state), ``table`` (all twelve cases).
"""

# Every plan schema's class is registered with KickPlan (as a subclass) before any plan is loaded.
from drakevia.planning import joined as _joined  # noqa: F401
