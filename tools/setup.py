"""The compiled part of dm2tools (the rest is declared in pyproject.toml).

dm2tools.analysis._lamboseen: the vortex fit's residual and Jacobian in C (see its source and
dm2tools.analysis.vortices._LambOseenFit). It computes the numpy code's operations in the same
order, so the two agree to round-off (tests/python/test_vortex_fit_compiled.py): no fused
multiply-add (-ffp-contract=off) and no fast-math, whatever CFLAGS say (these come last on the
command line, so they win). Optional: where it cannot be compiled the package installs
without it and the fit uses its numpy code (the same numbers to round-off, slower).
"""

from setuptools import Extension, setup

setup(ext_modules=[Extension(
    "dm2tools.analysis._lamboseen", ["dm2tools/analysis/_lamboseen.c"],
    extra_compile_args=["-O2", "-fno-fast-math", "-ffp-contract=off", "-fno-finite-math-only"],
    optional=True)])
