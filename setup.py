"""Build hook for the one compiled part: the Newton-Euler kernel (drakevia/model/_rnea.c).

Everything else is in pyproject.toml. The extension is optional: without a C compiler the
install still succeeds and drakevia.model.rnea_compiled falls back to the numpy pass (slower,
the same values); ``drakevia.model.rnea_compiled.available()`` says which one runs.
"""

from setuptools import Extension, setup

setup(ext_modules=[Extension("drakevia.model._rnea", ["drakevia/model/_rnea.c"], optional=True, libraries=["m"],
                             extra_compile_args=["-O3", "-std=c99", "-Wall", "-Wextra"])])
