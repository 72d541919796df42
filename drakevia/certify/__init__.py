"""Certificates that a plan's limits hold for all t in [0, tf], not only on a grid.

``certify(cons, x)`` bounds every constraint row (joint angles, torques, ZMP, normal
force, foot heights, leg clearances) over sub-intervals of [0, tf] by Taylor models in
t propagated through the Newton-Euler dynamics, and subdivides where a bound does not
yet prove its limit (branch and bound). See docs/certificate.md.
"""

from drakevia.certify.bound import (
    CertifyOptions,
    certify,
    certify_plan,
    problem_certifier,
)
from drakevia.certify.result import Certificate, FamilyBound

__all__ = ["Certificate", "CertifyOptions", "FamilyBound", "certify", "certify_plan", "problem_certifier"]
