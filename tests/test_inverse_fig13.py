"""Fig. 13's two treatments of the unstable zeros, from constructed metrics."""

from flexarm.experiments import inverse_fig13


def _metrics(nmp, main, other):
    models = {k: {"sim_error_max_m": main, "zeros": [[3.0, 40.0], [3.0, -40.0], [-1.0, 0.0]],
                  "sim_error_other_nmp": {"nmp": "mirror" if nmp == "stable" else "stable",
                                          "sim_error_max_m": other}}
              for k in ("paper", "deviation")}
    m = {"nmp": nmp, "models": models}
    m["fig13_treatments"] = inverse_fig13.treatments(m)
    return m


def test_the_papers_treatment_is_checked_by_the_same_limit():
    m = _metrics("stable", 1e-3, 9.7e-3)
    t = m["fig13_treatments"]["paper"]
    assert t["stable"] == 1e-3 and t["mirror"] == 9.7e-3
    zs = t["unstable_zeros_hz"]
    assert len(zs) == 2 and abs(zs[0] - abs(complex(3, 40)) / (2 * 3.141592653589793)) < 1e-9
    fs = inverse_fig13.findings_fig13(m, 5e-3)
    assert [f.verdict for f in fs] == ["not", "not"]
    assert "9.70 mm" in fs[0].ours and "2 unstable zeros" in fs[0].reason
    assert "paper's treatment" in fs[0].claim
    ok = inverse_fig13.findings_fig13(_metrics("stable", 1e-3, 4.9e-3), 5e-3)
    assert all(f.match and f.reason == "" for f in ok)


def test_with_the_papers_treatment_as_main_ours_is_reported_beside():
    fs = inverse_fig13.findings_fig13(_metrics("mirror", 9.7e-3, 1e-3), 5e-3)
    assert all("non-causally" in f.claim and f.match for f in fs)
    assert all(f.key.startswith("fig13 stable") for f in fs)
