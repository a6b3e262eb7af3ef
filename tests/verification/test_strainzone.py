"""erosion_verification.strainzone on two made-up curves: the areas above each plastic strain
come from mass / rho of the nodes above it, the pairs are found by folder name, and the ratio
fine / coarse is the median over the pairs (docs/curve.md)."""

import json

import h5py
import numpy as np
import pytest

from erosion_verification import strainzone


def write_run(folder, eps, area, touched, damage=None):
    folder.mkdir(parents=True)
    n = len(eps)
    with h5py.File(folder / "results.h5", "w") as f:
        for name, scale in (("000000", 0.0), ("000001", 1.0)):  # the last frame is read
            g = f.create_group(f"frames/{name}")
            g["eps_p"] = scale*np.asarray(eps, float)
            g["rho"] = np.full(n, 8960.0)
            g["mass"] = 8960.0*np.asarray(area, float)
            g["damage"] = np.zeros(n) if damage is None else np.asarray(damage, float)
        f["contact/t_first"] = np.where(touched, 1e-7, -1.0)
    (folder / "summary.json").write_text(json.dumps({"case": f"study_{folder.name}"}))


def test_the_areas_the_pairs_and_the_ratios(tmp_path, capsys):
    fine, coarse = tmp_path / "fine", tmp_path / "coarse"
    # two angles; the fine runs have twice the area above 1 and the same above 0.1
    for k, name in enumerate(["B_a30_o000", "B_a90_o000"]):
        write_run(fine / "cases" / name, [0.2, 1.5, 1.2, 0.0], [4e-12, 1e-12, 1e-12, 5e-12],
                  [False, True, False, False], damage=[0, 1, 0, 0])
        write_run(coarse / "cases" / name, [0.3, 1.1, 0.6, 0.0], [4e-12, 1e-12, 1e-12, 5e-12],
                  [False, True, True, False])
    write_run(fine / "cases" / "B_a45_o000", [2.0], [1e-12], [True])  # no partner: left out
    out = strainzone.compare(fine, coarse)
    assert out["runs"] == 2
    assert set(out["groups"]) == {"30 deg", "90 deg"}
    f, c = out["all"]["fine"], out["all"]["coarse"]
    assert f["area_eps_gt_0.1"] == pytest.approx(6e-12, rel=1e-12)
    assert c["area_eps_gt_0.1"] == pytest.approx(6e-12, rel=1e-12)
    assert f["area_eps_gt_1"] == pytest.approx(2e-12, rel=1e-12)
    assert c["area_eps_gt_1"] == pytest.approx(1e-12, rel=1e-12)
    assert f["area_eps_gt_2"] == 0.0
    assert f["max_eps_p"] == 1.5 and c["max_eps_p"] == 1.1
    assert f["touched_share_eps_gt_1"] == 0.5 and c["touched_share_eps_gt_1"] == 1.0
    assert f["failed_nodes"] == 1 and c["failed_nodes"] == 0
    r = out["median_ratio_fine_over_coarse"]
    assert r["area_eps_gt_1"] == pytest.approx(2.0, rel=1e-12)
    assert r["area_eps_gt_0.1"] == pytest.approx(1.0, rel=1e-12)
    assert r["area_eps_gt_2"] is None  # nothing above 2 at the coarse spacing
    assert strainzone.main([str(fine), str(coarse)]) == 0
    assert "median ratio fine / coarse" in capsys.readouterr().out


def test_folders_without_runs_are_a_clear_error(tmp_path):
    (tmp_path / "a").mkdir()
    with pytest.raises(SystemExit):
        strainzone.main([str(tmp_path / "a"), str(tmp_path / "a")])
    (tmp_path / "a" / "cases").mkdir()
    with pytest.raises(SystemExit, match="no run folder name"):
        strainzone.compare(tmp_path / "a", tmp_path / "a")
    with pytest.raises(SystemExit):
        strainzone.main([str(tmp_path / "a"), str(tmp_path / "a"), "--levels", "0,1"])
