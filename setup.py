"""Build hook for the compiled parts: the Newton-Euler kernel (drakevia/model/_rnea.c, with a frame's
motion and its derivatives in _frame.c) and the certificate's Newton-Euler pass on Taylor models
(drakevia/certify/_taylor_ne.c).

Everything else is in pyproject.toml. Both extensions are optional: without a C compiler the
install still succeeds and drakevia.model.rnea_compiled / drakevia.certify.taylor_compiled fall
back to the numpy passes (slower, the same values; the certificate's enclosures agree to rounding);
their ``available()`` says which one runs. ``-std=c99`` keeps floating-point contraction off (the
certificate's rounding bounds assume plain IEEE double operations).
"""

from setuptools import Extension, setup

_FLAGS = ["-O3", "-std=c99", "-Wall", "-Wextra"]

setup(ext_modules=[Extension("drakevia.model._rnea", ["drakevia/model/_rnea.c", "drakevia/model/_frame.c"],
                             optional=True, libraries=["m"], extra_compile_args=_FLAGS),
                   Extension("drakevia.certify._taylor_ne", ["drakevia/certify/_taylor_ne.c"], optional=True,
                             libraries=["m"], extra_compile_args=_FLAGS)])
