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
