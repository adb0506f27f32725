"""``--strength-from FILE``: a virtual test's strength law from crushing tests.

Shared by ``rockfill oedometer run|study`` and ``rockfill triaxial run|study``. The crushing
table goes through the lab's Weibull and size-hardening fits
(:func:`rockfill.breakage.lab_strength.strength_from_crushing_tests`), before anything runs;
the law replaces Table V.2's in the config, and what it was made from is written beside the
results (``lab_strength.json``, ``lab_strength_classes.csv``, ``fig_lab_strength``).
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

from rockfill.errors import InputError

STRENGTH_FROM_HELP = ("single-particle crushing tests (the table `rockfill lab crushing` reads): the strength "
                      "law's q_s at d_n, m and size hardening from their Weibull fits (replaces Table V.2)")
STRENGTH_FIT_HELP = "Weibull fit of each size class of --strength-from: lsq (Eq. IV.3) or mle (ASTM C1239)"
SIZE_HARDENING_HELP = ("size hardening of the --strength-from law: weibull (q_0 ∝ d^(−3/m), Eq. V.12, anchored "
                       "at d_n) or lab (the crushing tests' own fitted exponent, Eq. IV.5)")


def with_lab_strength(cfg, set_, path: Path | None, *, fit: str, hardening: str):
    """``(cfg with --set and the law of the crushing tests at path, LabStrength or None)``.

    ``cfg`` is the config before ``--set``: the overrides and the law's fields are applied
    together, so a ``--set sample.nominal_diameter`` that only the law makes valid (a size with no
    Table V.2 row) is taken, and the law is made for the size the run will have. A ``--set`` of
    one of the fields the law sets is refused: the two would disagree.
    """
    from rockfill.config import parse_overrides, with_overrides

    over = parse_overrides(set_) if set_ else {}
    if path is None:
        return (with_overrides(cfg, over) if over else cfg), None
    from rockfill.breakage.lab_strength import HARDENING, METHODS, STRENGTH_FIELDS, strength_from_crushing_tests

    for option, value, allowed in (("--strength-fit", fit, METHODS), ("--size-hardening", hardening, HARDENING)):
        if value not in allowed:
            raise InputError("unknown choice", field=option, value=value, allowed=", ".join(allowed))
    clash = [k for k in over if k in STRENGTH_FIELDS]
    if clash:
        raise InputError("--strength-from sets this field: leave it out of --set", field=clash[0],
                         allowed="one of the two")
    d_n = over.get("sample.nominal_diameter", cfg.sample.nominal_diameter)
    if not isinstance(d_n, (int, float)) or isinstance(d_n, bool):
        raise InputError("not a number", field="sample.nominal_diameter", value=d_n, allowed="a size [m]")
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always", RuntimeWarning)
        law = strength_from_crushing_tests(path, float(d_n), method=fit, hardening=hardening)
    for w in said:
        print(f"rockfill: note: {w.message}", file=sys.stderr)
    return with_overrides(cfg, over | law.overrides()), law
