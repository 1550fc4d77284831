"""verification.report uses the equilibria its comparisons computed."""

import pytest

from symmuscle import verification


def test_report_computes_no_equilibrium_again(monkeypatch):
    results = verification.comparisons()
    rows = verification.opensim_equilibrium_differences()
    calls = []
    original = verification._equilibrium_points
    monkeypatch.setattr(verification, "_equilibrium_points",
                        lambda case: calls.append(case) or original(case))
    text = verification.report(results)
    assert calls == []
    assert len(rows) == 9 and sum(len(c.details) for c in results) == 9
    for row in rows:       # every parameter set's line, with the figures computed once
        assert f"{row['points']:3d} points, max |dF|/Fo {row['max_difference_over_fo']:.2e}" \
            in text
    thelen = [r for r in rows if r["variant"].startswith("Thelen")]
    assert len(thelen) == 3 and max(r["max_difference_over_fo"] for r in thelen) <= 1e-12
    assert pytest.approx(0.08430907793870654, rel=1e-9) in [
        r["max_difference_over_fo"] for r in rows]
