"""Input checks of the Weibull fits: sample size and strength values.

Room: lab, Weibull statistics of particle strengths (see :mod:`.weibull`; numpy/scipy only, never dem).
Holds the size limits (:data:`MIN_PARTICLES`, :data:`RECOMMENDED_PARTICLES`), the
:class:`SmallSampleWarning` and the ``_<name>_iv`` helpers. May touch :mod:`rockfill.errors` only.
"""

from __future__ import annotations

import warnings

import numpy as np

from rockfill.errors import InputError

__all__ = ["MIN_PARTICLES", "RECOMMENDED_PARTICLES", "SmallSampleWarning"]

#: Fewer strengths than this in one class is an error (two points always fit a line).
MIN_PARTICLES = 3
#: Fewer than this warns (Sullivan & Lauzon 1986, thesis Ch. II §4.1.1: "less than 20
#: particles were not recommended"); ASTM C1239 recommends at least 30.
RECOMMENDED_PARTICLES = 20


class SmallSampleWarning(UserWarning):
    """A size class has fewer particles than :data:`RECOMMENDED_PARTICLES`."""


# validation

def _strengths_iv(strengths, label: str = "", source=None, *, warn: bool = True) -> np.ndarray:
    """Return the strengths as a sorted float array, or raise InputError / warn."""
    where = label or "strengths"
    try:
        x = np.asarray(strengths, dtype=float)
    except (TypeError, ValueError):
        raise InputError("strengths must be numbers", source=source, field=where) from None
    if x.ndim != 1:
        raise InputError("strengths must be a 1-D sequence", source=source, field=where,
                         value=f"shape {x.shape}")
    bad = ~np.isfinite(x)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputError(f"strength #{i + 1} is not a finite number", source=source, field=where,
                         value=float(x[i]), allowed="finite numbers > 0")
    if (x <= 0).any():
        i = int(np.flatnonzero(x <= 0)[0])
        raise InputError(f"strength #{i + 1} must be positive", source=source, field=where,
                         value=float(x[i]), allowed="> 0")
    if x.size < MIN_PARTICLES:
        raise InputError(f"too few particles for a Weibull fit ({x.size})", source=source,
                         field=where, allowed=f">= {MIN_PARTICLES} particles per class")
    if np.ptp(x) == 0:
        raise InputError("all strengths are equal: the Weibull modulus is infinite",
                         source=source, field=where, value=float(x[0]))
    if warn and x.size < RECOMMENDED_PARTICLES:
        warnings.warn(f"{where}: only {x.size} particles; at least {RECOMMENDED_PARTICLES} are "
                      "recommended for Weibull statistics (30 by ASTM C1239)",
                      SmallSampleWarning, stacklevel=3)
    return np.sort(x)


def _confidence_iv(confidence) -> float:
    c = float(confidence)
    if not (0.0 < c < 1.0):
        raise InputError("confidence must lie strictly between 0 and 1", field="confidence",
                         value=confidence, allowed="0 < confidence < 1, e.g. 0.90")
    return c
