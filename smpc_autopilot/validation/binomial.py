"""Exact (Clopper-Pearson) confidence bounds of a binomial probability, for the violation
shares of the closed-loop checks (:mod:`~smpc_autopilot.validation.closed_loop`,
:mod:`~smpc_autopilot.validation.linear_check`).
"""

from __future__ import annotations

from scipy.special import betaincinv

__all__ = ["clopper_pearson", "clopper_pearson_upper"]


def clopper_pearson(k: int, n: int, confidence: float = 0.99) -> tuple[float, float]:
    """Two-sided exact binomial confidence interval of k successes in n trials."""
    a = 1.0 - confidence
    lo = 0.0 if k == 0 else float(betaincinv(k, n - k + 1, a / 2))
    hi = 1.0 if k == n else float(betaincinv(k + 1, n - k, 1 - a / 2))
    return lo, hi


def clopper_pearson_upper(k: int, n: int, confidence: float = 0.99) -> float:
    r"""One-sided exact (Clopper-Pearson) upper confidence bound of a binomial probability.

    For ``k`` successes in ``n`` independent trials the bound at confidence ``c`` is the
    p at which ``k`` or fewer successes have probability ``1 - c``:

    .. math::

        p_u = B^{-1}(c;\, k + 1,\, n - k), \qquad
        \sum_{i=0}^{k} \binom{n}{i} p_u^i (1 - p_u)^{n-i} = 1 - c,

    the c-quantile of the Beta(k + 1, n - k) distribution; ``p_u = 1`` for ``k = n`` and
    ``p_u = 1 - (1 - c)^{1/n}`` for ``k = 0``. ``P{p <= p_u} >= c`` for every true p.
    """
    k, n = int(k), int(n)
    if n < 1 or not (0 <= k <= n):
        raise ValueError(f"clopper_pearson_upper: need 0 <= k <= n and n >= 1, got k={k}, n={n}")
    if not (0.0 < confidence < 1.0):
        raise ValueError(f"clopper_pearson_upper: confidence must be in (0, 1), got {confidence}")
    if k == n:
        return 1.0
    return float(betaincinv(k + 1, n - k, confidence))
