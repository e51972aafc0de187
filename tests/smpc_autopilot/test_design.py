import numpy as np
import pytest

from smpc_autopilot.design import design_smpc
from smpc_autopilot.sampling import sample_count

from .synthetic_models import synthetic_linearize


def test_design_contract(small_design, small_settings):
    for loop, n, m in ((small_design.longitudinal, 5, 2), (small_design.lateral, 4, 1)):
        T = small_settings.horizon_steps
        assert loop.K.shape == (m, n) and loop.S.shape == (n + T * m,) * 2
        assert loop.G_v.shape[1] == T * m and loop.G_x.shape[1] == n
        assert np.all(loop.G_ax >= 0) and np.all(loop.G_t >= 0)
        assert loop.spectral_radius_max < 1.0
        assert np.all(loop.lyap_vertex_max <= 1e-6 * np.max(np.abs(loop.P)))
        info = loop.info
        assert info["samples_per_constraint"] == 400
        # N samples per (step 1..T-1, state, side); compression leaves one row per cell,
        # the final redundancy removal fewer
        c = info["counts_by_kind"]
        assert c["state"]["before"] == 400 * 2 * n * (T - 1)
        assert 0 < c["state"]["after"] <= 2 * n * (T - 1) * small_settings.compress_cells
        assert 0.0 <= info["feasible_share_quarter_box"] <= 1.0
        assert info["rows_before_final_reduction"] >= info["constraints_after_reduction"]
        assert info["constraints_after_reduction"] == len(loop.h)
        assert sum(v["after"] for v in c.values()) == len(loop.h)
        assert info["feasible_at_trim"]
        assert np.all(np.linalg.eigvalsh(0.5 * (loop.S + loop.S.T)) > -1e-9 * np.abs(loop.S).max())


def test_sample_count_from_bound_when_not_overridden(small_settings):
    s = small_settings.replace(sample_count_override=0)
    assert sample_count(s.horizon_steps * 2, s.epsilon, s.delta) > 400


@pytest.mark.slow
def test_cache_hit_loads_the_same_design_and_is_keyed_by_settings(small_settings, tmp_path):
    d1 = design_smpc(small_settings, models_provider=synthetic_linearize, cache_dir=tmp_path)
    d2 = design_smpc(small_settings, models_provider=synthetic_linearize, cache_dir=tmp_path)
    assert not d1.cache_hit and d2.cache_hit and d1.cache_path == d2.cache_path
    for a, b in ((d1.longitudinal, d2.longitudinal), (d1.lateral, d2.lateral)):
        assert np.array_equal(a.G_v, b.G_v) and np.array_equal(a.S, b.S)
        assert a.info["counts_by_kind"] == b.info["counts_by_kind"]
    d3 = design_smpc(small_settings.replace(seed=8), models_provider=synthetic_linearize,
                     cache_dir=tmp_path)
    assert d3.cache_path != d1.cache_path and not d3.cache_hit
    assert len(list(tmp_path.glob("*.npz"))) == 2 and not list(tmp_path.glob("*.tmp*"))


@pytest.mark.slow
def test_provider_without_fingerprint_is_keyed_by_its_models(small_settings, tmp_path):
    def provider(**kw):
        return synthetic_linearize(**kw)

    def provider_other(**kw):
        lm = synthetic_linearize(**kw)
        import dataclasses
        return dataclasses.replace(lm, lateral=dataclasses.replace(lm.lateral, A=lm.lateral.A * 0.999))

    s = small_settings.replace(interpolation_check_points=0, horizon_steps=2, sample_count_override=50)
    a = design_smpc(s, models_provider=provider, cache_dir=tmp_path)
    b = design_smpc(s, models_provider=provider_other, cache_dir=tmp_path)
    assert a.key != b.key


@pytest.mark.slow
def test_exact_reduction_design_is_not_more_conservative(small_settings, tmp_path, rng):
    s = small_settings.replace(horizon_steps=2, sample_count_override=120,
                               interpolation_check_points=0)
    dc = design_smpc(s, models_provider=synthetic_linearize, cache_dir=tmp_path)
    de = design_smpc(s.replace(reduction_method="exact"), models_provider=synthetic_linearize,
                     cache_dir=tmp_path)
    from smpc_autopilot.qp import LoopQP
    for lc, le in ((dc.longitudinal, de.longitudinal), (dc.lateral, de.lateral)):
        assert le.info["reduction_method"] == "exact" and np.all(le.G_t == 0)
        qc, qe = LoopQP(lc, "daqp"), LoopQP(le, "daqp")
        n_c = n_e = 0
        for _ in range(40):
            dx = rng.uniform(-1, 1, lc.n) * lc.state_box * 0.2
            ok_c, ok_e = qc.solve(dx).ok, qe.solve(dx).ok
            assert not (ok_c and not ok_e)     # compress feasible => exact feasible
            n_c += ok_c
            n_e += ok_e
        assert n_e >= n_c


@pytest.mark.slow
def test_final_redundancy_removal_keeps_the_feasible_set(small_settings, tmp_path, rng):
    from smpc_autopilot.qp import LoopQP
    a = design_smpc(small_settings, models_provider=synthetic_linearize, cache_dir=tmp_path)
    b = design_smpc(small_settings.replace(final_redundancy_removal=False),
                    models_provider=synthetic_linearize, cache_dir=tmp_path)
    for la, lb in ((a.longitudinal, b.longitudinal), (a.lateral, b.lateral)):
        assert len(la.h) < len(lb.h)
        assert la.info["rows_before_final_reduction"] == len(lb.h)
        qa, qb = LoopQP(la, "daqp"), LoopQP(lb, "daqp")
        agree = 0
        for _ in range(60):
            dx = rng.uniform(-1, 1, la.n) * la.state_box * rng.choice([0.05, 0.2, 0.4])
            sa, sb = qa.solve(dx), qb.solve(dx)
            assert sa.ok == sb.ok
            if sa.ok:
                agree += 1
                assert np.max(np.abs(sa.v - sb.v)) < 1e-6   # same set, same optimum
        assert agree > 10
        # membership of random (dx, v) points: reduced rows accept exactly what all rows accept
        k = 40000
        pts_dx = rng.uniform(-1, 1, (k, la.n)) * la.state_box * rng.choice([0.01, 0.05, 0.2], (k, 1))
        pts_v = rng.uniform(-1, 1, (k, la.G_v.shape[1])) * rng.choice([1e-4, 1e-3, 1e-2], (k, 1))

        def accepts(L):
            lhs = pts_v @ L.G_v.T + np.abs(pts_v) @ L.G_t.T
            rhs = L.h - pts_dx @ L.G_x.T - np.abs(pts_dx) @ L.G_ax.T
            return np.all(lhs <= rhs + 1e-12, axis=1)

        fa, fb = accepts(la), accepts(lb)
        assert 0 < fb.sum() < len(fb) and np.array_equal(fa, fb)


@pytest.mark.slow
def test_more_cells_are_less_conservative(small_settings, tmp_path):
    """Partitioned compression: more cells accept at least as many deviations (each cell's
    row lies inside the one-cell row's half-space up to the shared centre, so the set grows
    or stays), and both are inside the sampled set (tests/.../test_tightening_reduction)."""
    shares = {}
    for cells in (1, 4):
        d = design_smpc(small_settings.replace(compress_cells=cells),
                        models_provider=synthetic_linearize, cache_dir=tmp_path)
        shares[cells] = [d.longitudinal.info["feasible_share_quarter_box"],
                         d.lateral.info["feasible_share_quarter_box"]]
    assert shares[4][0] >= shares[1][0] - 0.02 and shares[4][1] >= shares[1][1] - 0.02
    assert sum(shares[4]) > sum(shares[1])


def test_default_cache_dir_is_per_user_not_the_working_directory(monkeypatch, tmp_path):
    from smpc_autopilot.design import default_cache_dir

    monkeypatch.delenv("MH850_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert default_cache_dir() == tmp_path / "xdg" / "mh850" / "smpc"
    monkeypatch.setenv("MH850_CACHE_DIR", str(tmp_path / "mine"))
    assert default_cache_dir() == tmp_path / "mine"
    monkeypatch.chdir(tmp_path)
    assert default_cache_dir().is_absolute()
