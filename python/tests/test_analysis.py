"""The power-law fits on arrays: the estimates of `grainpile fit`, bitwise, and the truth of
synthetic samples."""
import json
import subprocess

import numpy as np
import pytest

import grainpile


def power_law(n, tau, s_min, seed):
    u = np.random.default_rng(seed).random(n)
    return s_min * (1 - u) ** (-1 / (tau - 1))


def test_mle_recovers_a_known_exponent():
    s = power_law(4000, 2.5, 1e-4, 5)
    fit = grainpile.fit_power_law_mle(s, s_min=1e-4)
    assert fit["tail_count"] == 4000 and not fit["s_min_selected"]
    assert abs(fit["tau"] - 2.5) < 3 * fit["tau_error"]
    assert fit["tau_error"] == pytest.approx((fit["tau"] - 1) / np.sqrt(4000))


def test_mle_with_bootstrap_equals_grainpile_fit(grainpile_bin, tmp_path):
    s = np.concatenate([power_law(300, 2.2, 2e-4, 1), np.random.default_rng(2).uniform(3e-6, 2e-4, 200)])
    f = tmp_path / "s.csv"
    f.write_text("s_m\n" + "".join("%.17g\n" % x for x in s))
    out = subprocess.run([grainpile_bin, "fit", str(f), "--method", "mle", "--bootstrap", "50", "--json"],
                         check=True, capture_output=True, text=True).stdout
    cli = json.loads(out)["results"][0]
    fit = grainpile.fit_power_law_mle(s, bootstrap=50, goodness=50, seed=1)
    assert fit["tau"] == cli["tau"] and fit["tau_error"] == cli["tau_stderr"]
    assert fit["s_min"] == cli["s_min_m"]
    assert (fit["tau_low"], fit["tau_high"]) == (cli["ci_low"], cli["ci_high"])
    assert fit["goodness_p_value"] == cli["p_value"]
    assert fit["bootstrap_replicas"] == 50 and fit["s_min_selected"]
    assert [c["preferred"] for c in fit["comparisons"]] == [c["preferred"] for c in cli["details"]["comparisons"]]


def test_paper_form_equals_grainpile_fit(grainpile_bin, tmp_path):
    # D(s) = a + b / (s - s0)^tau sampled: a mixture whose histogram has the paper's shape
    s = np.concatenate([power_law(3000, 2.0, 1e-4, 3) - 0.5e-4, np.random.default_rng(4).uniform(1e-5, 3e-3, 300)])
    f = tmp_path / "s.csv"
    f.write_text("s_m\n" + "".join("%.17g\n" % x for x in s))
    w = 1e-4
    out = subprocess.run([grainpile_bin, "fit", str(f), "--method", "paper", "--bin-width", str(w), "--min-s", "0",
                          "--json"], check=True, capture_output=True, text=True).stdout
    cli = json.loads(out)["results"][0]
    fit = grainpile.fit_paper_form_samples(s, bin_width=w)
    assert fit["tau"] == cli["tau"] and fit["tau_error"] == cli["tau_stderr"]
    assert fit["s0"] == cli["details"]["s0_m"] and fit["s_max"] == cli["details"]["s_max_m"]
    # the same fit from the histogram's points
    h = fit["histogram"]
    again = grainpile.fit_paper_form(h["centres"], h["density"], h["density_error"], s_min=fit["s_min"],
                                     s_max=fit["s_max"])
    assert again["tau"] == fit["tau"]


def test_paper_form_of_an_exact_curve():
    s = np.linspace(1e-4, 3e-3, 40)
    d = 2.0 + 5e-3 / (s + 2e-5) ** 1.5
    fit = grainpile.fit_paper_form(s, d)
    assert fit["converged"] and fit["tau"] == pytest.approx(1.5, rel=1e-6)
    assert fit["s0"] == pytest.approx(-2e-5, rel=1e-4)


def test_fit_errors_are_config_errors():
    with pytest.raises(grainpile.ConfigError, match="s"):
        grainpile.fit_power_law_mle([1.0, -1.0, 2.0])
    with pytest.raises(grainpile.ConfigError):
        grainpile.fit_paper_form([1.0, 2.0], [1.0, 2.0])


def test_histogram():
    h = grainpile.histogram([0.5, 1.5, 1.6, 3.2], bin_width=1.0)
    assert h["edges"].tolist() == [0, 1, 2, 3, 4] and h["counts"].tolist() == [1, 2, 0, 1]


def _ringing(t, amplitude):
    """The pile's breathing: a 20 ms ringing (tests/unit/analysis/test_roughness_minimum.cpp)."""
    return amplitude * np.sin(2 * np.pi * t / 0.02)


def test_prominent_minimum_finds_a_dip_among_breathing_minima():
    # The roughness grid (1.25 ms): breathing of amplitude 0.5, a dip of depth 3 at 0.055 s.
    t = np.arange(241) * 0.00125
    w = 10.0 + _ringing(t, 0.5) - 3.0 * np.exp(-((t - 0.055) / 0.006) ** 2)
    m = grainpile.prominent_minimum(t, w)
    assert m["found"]
    assert abs(m["time"] - 0.055) <= 0.00125
    assert m["value"] == w[np.searchsorted(t, m["time"])]
    assert 0.5 < m["breathing"] < 1.5 and m["prominence"] >= 3 * m["breathing"]
    assert m["candidates"] > 10 and 0 < m["judged"] <= m["candidates"]
    # A stricter rule (the dip's prominence is about 3.5 breathings) finds none: the keywords reach the rule.
    assert not grainpile.prominent_minimum(t, w, prominence_factor=10)["found"]
    # The dip inside the skipped transient is not a candidate.
    assert not grainpile.prominent_minimum(t, w, skip_time=0.07)["found"]


def test_prominent_minimum_finds_none_in_breathing_on_a_rising_trend():
    t = np.arange(241) * 0.00125
    # The ringing is fast enough (0.1 x 2 pi / 20 ms > 20 per s) to make a minimum every cycle.
    w = 10.0 + 20.0 * t + _ringing(t, 0.1)
    m = grainpile.prominent_minimum(t, w)
    assert not m["found"] and np.isnan(m["time"]) and np.isnan(m["prominence"])
    assert m["candidates"] >= 12 and m["judged"] > 5  # judged, and none stood out
    # The record's lowest value is its first sample, which is never a candidate.
    assert np.argmin(w) == 0


def test_prominent_minimum_refuses_bad_input():
    t = np.arange(10) * 0.00125
    with pytest.raises(grainpile.ConfigError, match="10 times but 9 signal values"):
        grainpile.prominent_minimum(t, t[:9])
    with pytest.raises(grainpile.ConfigError, match="breathing count"):
        grainpile.prominent_minimum(t, t, min_breathing_minima=0)
