"""Build hook for the compiled parts: the Newton-Euler kernel (drakevia/model/_rnea.c, with a frame's
motion and its derivatives in _frame.c) and the certificate's Newton-Euler pass on Taylor models
(drakevia/certify/_taylor_*.c, one extension).

Everything else is in pyproject.toml. Both extensions are optional: without a C compiler the
install still succeeds and drakevia.model.rnea_compiled / drakevia.certify.taylor_compiled fall
back to the numpy passes (slower, the same values; the certificate's enclosures agree to rounding);
their ``available()`` says which one runs. ``-std=c99`` keeps floating-point contraction off (the
certificate's rounding bounds assume plain IEEE double operations).
"""

from setuptools import Extension, setup

_FLAGS = ["-O3", "-std=c99", "-Wall", "-Wextra"]
# The certificate's extension: its translation units and their private header (which says what each holds).
_TAYLOR_NE = ["drakevia/certify/_taylor_ops.c", "drakevia/certify/_taylor_pass.c",
              "drakevia/certify/_taylor_front.c", "drakevia/certify/_taylor_args.c",
              "drakevia/certify/_taylor_pass_py.c", "drakevia/certify/_taylor_front_py.c",
              "drakevia/certify/_taylor_module.c"]

setup(ext_modules=[Extension("drakevia.model._rnea", ["drakevia/model/_rnea.c", "drakevia/model/_frame.c"],
                             optional=True, libraries=["m"], extra_compile_args=_FLAGS),
                   Extension("drakevia.certify._taylor_ne", _TAYLOR_NE,
                             depends=["drakevia/certify/_taylor_ne.h"], optional=True, libraries=["m"],
                             extra_compile_args=_FLAGS)])
