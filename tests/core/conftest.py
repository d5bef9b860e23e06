"""Shared statistics of the sampler tests: Pearson's chi-square against exact counts."""

import math

import numpy as np
import pytest


def _chi2_upper(dof: int, z: float = 3.72) -> float:
    """Wilson-Hilferty chi-square quantile; z = 3.72 is the one-sided 1e-4 level."""
    a = 2.0 / (9.0 * dof)
    return dof * (1.0 - a + z * math.sqrt(a)) ** 3


def _chi2(counts: np.ndarray, expected: np.ndarray) -> tuple[float, int]:
    """Pearson statistic and its degrees of freedom, cells below 5 expected pooled."""
    keep = expected >= 5
    obs = np.append(counts[keep], counts[~keep].sum())
    exp = np.append(expected[keep], expected[~keep].sum())
    used = exp > 0
    return float(((obs[used] - exp[used]) ** 2 / exp[used]).sum()), int(used.sum()) - 1


@pytest.fixture
def chi2():
    return _chi2


@pytest.fixture
def chi2_upper():
    return _chi2_upper
