"""Wilson intervals against published values, and latency percentiles."""

import pytest

from rynn.eval.metrics import latency_summary, wilson_interval


@pytest.mark.parametrize(
    ("successes", "n", "low", "high"),
    [
        (5, 10, 0.2366, 0.7634),  # Wilson (1927) / Newcombe (1998) table values
        (0, 10, 0.0, 0.2775),
        (10, 10, 0.7225, 1.0),
        (50, 50, 0.9287, 1.0),
        (1, 20, 0.0089, 0.2361),
        (81, 263, 0.2553, 0.3662),  # Newcombe (1998), example (a)
    ],
)
def test_wilson_interval_known_values(successes, n, low, high):
    lo, hi = wilson_interval(successes, n)
    assert lo == pytest.approx(low, abs=5e-4)
    assert hi == pytest.approx(high, abs=5e-4)


def test_wilson_interval_edges():
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError, match="successes=3, n=2"):
        wilson_interval(3, 2)


@pytest.mark.parametrize("n", range(1, 121))
def test_wilson_interval_always_holds_the_rate(n):
    """At 0 of n, 0.0 - 5.6e-17 once made matplotlib refuse a negative error bar (0 of 3, in rynn-eval)."""
    for k in (0, n // 3, n):
        lo, hi = wilson_interval(k, n)
        assert 0.0 <= lo <= k / n <= hi <= 1.0


def test_latency_summary():
    s = latency_summary([0.001] * 95 + [0.1] * 5)
    assert s["n"] == 100 and s["p50_ms"] == pytest.approx(1.0)
    assert s["p95_ms"] == pytest.approx(1.0 + 0.05 * 99)  # linear interpolation between ranks 94 and 95
    assert latency_summary([])["p50_ms"] is None
