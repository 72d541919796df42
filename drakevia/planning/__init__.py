"""Planning: specs, experiments, the kick task, constraints, the program, the SIP loop, results.

Modules: ``spec`` (KickSpec and its parts), ``experiments`` (Tables 1 and 2), ``task`` (impact
equalities and cost), ``constraints`` (the semi-infinite families), ``guess``, ``program``
(one MathematicalProgram solve), ``sip`` (the semi-infinite loop), ``pipeline`` (plan, replan),
``results`` (KickPlan), ``table`` (all twelve cases)."""
