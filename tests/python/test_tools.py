"""Every function of gfmd against the tool it stands for: the same bits for arrays, the same
values for every CSV column (measured times aside)."""

import json

import numpy as np
import pytest

import gfmd
from conftest import SURFACE, read_csv, run_tool, same_bits, same_value


def assert_summary_is(summary, row):
    """gfmd.relax's summary is gfmd-relax's summary.csv row: its columns in order, every value
    but the time."""
    assert list(summary) == list(row)
    for k, v in row.items():
        if k != "seconds":
            assert same_value(summary[k], v), (k, summary[k], v)


def test_surface_is_gen_surface_bit_for_bit(chain):
    assert same_bits(gfmd.surface(**SURFACE), np.load(chain / "s.npy"))


def test_rectangular_surface_by_rms_height_is_gen_surface(tmp_path):
    run_tool("gen-surface", "--nx", 64, "--ny", 32, "--hurst", 0.8, "--ql", 2, "--qs", 8,
             "--rms-height", 0.5, "--seed", 7, "-o", tmp_path / "r.npy")
    mine = gfmd.surface(nx=64, ny=32, hurst=0.8, ql=2, qs=8, rms_height=0.5, seed=7)
    assert same_bits(mine, np.load(tmp_path / "r.npy"))


def test_stats_are_surface_stats_columns(chain):
    row = read_csv(run_tool("surface-stats", chain / "s.npy").stdout, text=True)[0]
    mine = gfmd.stats(np.load(chain / "s.npy"), band=(1, SURFACE["qs"]))
    assert list(mine) == list(row)
    for k, v in row.items():
        assert same_value(mine[k], v), (k, mine[k], v)


def test_relax_is_gfmd_relax_bit_for_bit(chain):
    r = gfmd.relax(np.load(chain / "s.npy"), pressure=0.002)
    run = chain / "run"
    assert same_bits(r.pressure, np.load(run / "pressure.npy"))
    assert same_bits(r.displacement, np.load(run / "displacement.npy"))
    assert same_bits(r.gap, np.load(run / "gap.npy"))
    row = read_csv(run / "summary.csv")[0]
    assert_summary_is(r.summary, row)
    assert (r.iterations, r.residual, r.area_fraction) == (
        int(row["iterations"]), float(row["residual"]), float(row["area_fraction"]))
    assert r.seconds > 0


@pytest.mark.parametrize("flags,kwargs", [
    (["--kernel", "lattice"], dict(kernel="lattice")),
    (["--thickness", "64", "--poisson", "0.3"], dict(thickness=64.0, poisson=0.3)),
])
def test_relax_with_another_solid_is_gfmd_relax_with_it(chain, tmp_path, flags, kwargs):
    out = tmp_path / "solid"
    run_tool("gfmd-relax", chain / "s.npy", "--pressure", "0.002", *flags, "-q", "-o", out)
    r = gfmd.relax(np.load(chain / "s.npy"), pressure=0.002, **kwargs)
    assert same_bits(r.pressure, np.load(out / "pressure.npy"))
    row = read_csv(out / "summary.csv")[0]
    assert_summary_is(r.summary, row)


def test_relax_with_hardness_is_gfmd_relax_with_hardness(chain, tmp_path):
    out = tmp_path / "plastic"
    run_tool("gfmd-relax", chain / "s.npy", "--pressure", "0.002", "--hardness", "0.004",
             "-q", "-o", out)
    r = gfmd.relax(np.load(chain / "s.npy"), pressure=0.002, hardness=0.004)
    assert same_bits(r.pressure, np.load(out / "pressure.npy"))
    row = read_csv(out / "summary.csv")[0]
    assert_summary_is(r.summary, row)
    assert 0 < r.summary["plastic_fraction"] < 1
    assert r.pressure.max() <= 0.004


def test_an_adhesive_path_is_gfmd_relax_with_the_path(chain, tmp_path):
    # Loading and unloading over the same approaches: each step starts from the one before.
    path = [-0.05, 0.15, 0.3, 0.15, -0.05]
    run_tool("gfmd-relax", chain / "s.npy", "--approach=" + ",".join(map(str, path)),
             "--adhesion", "exp", "--work", "0.002", "--range", "0.1", "--fields", "gap",
             "-q", "-o", tmp_path)
    results = gfmd.relax(np.load(chain / "s.npy"), approach=path, adhesion="exp",
                         work=0.002, range=0.1)
    assert isinstance(results, list) and len(results) == len(path)
    rows = read_csv(tmp_path / "path.csv")
    for k, (r, step) in enumerate(zip(results, rows)):
        folder = tmp_path / f"step{k:03}"
        assert same_bits(r.pressure, np.load(folder / "pressure.npy"))
        assert same_bits(r.gap, np.load(folder / "gap.npy"))
        assert_summary_is(r.summary, read_csv(folder / "summary.csv")[0])
        assert same_value(r.summary["mean_pressure"], step["mean_pressure"])
        assert same_value(r.summary["attractive_fraction"], step["attractive_fraction"])
        assert r.summary["adhesion"] == "exp" and r.summary["work"] == 0.002
    # Adhesion pulls: the net force is tensile at the negative approaches.
    assert results[0].mean_pressure < 0 and results[-1].mean_pressure < 0


def paraboloid(n=48, radius=50.0):
    """A paraboloid apex up, its apex on node (n/2, n/2) of a periodic cell of unit spacing."""
    y, x = np.mgrid[0:n, 0:n] - n // 2
    return -(x * x + y * y) / (2.0 * radius)


def test_an_adhesive_path_of_loads_is_gfmd_relax_with_the_path(tmp_path):
    # A compression, then a tension held by the neck, repeated: a path under load control.
    loads = [0.002, -0.0005, -0.0005]
    np.save(tmp_path / "sphere.npy", paraboloid())
    law = dict(adhesion="exp", work=0.02, range=0.5, modulus=1.0, tol=1e-7)
    run_tool("gfmd-relax", tmp_path / "sphere.npy", "--pressure=" + ",".join(map(str, loads)),
             "--adhesion", "exp", "--work", "0.02", "--range", "0.5", "--modulus", "1",
             "--tol", "1e-7", "--fields", "gap", "-q", "-o", tmp_path / "run")
    results = gfmd.relax(np.load(tmp_path / "sphere.npy"), pressure=loads, **law)
    assert isinstance(results, list) and len(results) == len(loads)
    rows = read_csv(tmp_path / "run" / "path.csv")
    for k, (r, step, p) in enumerate(zip(results, rows, loads)):
        folder = tmp_path / "run" / f"step{k:03}"
        assert same_bits(r.pressure, np.load(folder / "pressure.npy"))
        assert same_bits(r.gap, np.load(folder / "gap.npy"))
        assert_summary_is(r.summary, read_csv(folder / "summary.csv")[0])
        assert same_value(r.summary["approach"], step["approach"])
        # The load to the tolerance on the residual's pressure scale, W/ρ = 0.04.
        assert abs(r.mean_pressure - p) <= 1e-7 * 0.04
    assert results[1].contact_nodes > 0


def test_a_tension_beyond_pull_off_raises_naming_the_step():
    with pytest.raises(gfmd.ConvergenceError, match=r"step 1 \(load -0.005\): .*beyond the pull-off"):
        gfmd.relax(paraboloid(), pressure=[0.002, -0.005], adhesion="exp", work=0.02,
                   range=0.5, modulus=1.0, tol=1e-7)


def test_adhesive_options_are_checked(chain):
    h = np.load(chain / "s.npy")
    with pytest.raises(ValueError, match="needs both --work"):
        gfmd.relax(h, approach=0.1, adhesion="exp", work=0.002)
    with pytest.raises(ValueError, match="unknown --adhesion"):
        gfmd.relax(h, approach=0.1, adhesion="lj", work=0.002, range=0.1)
    with pytest.raises(ValueError, match="together are not solved"):
        gfmd.relax(h, approach=0.1, adhesion="exp", work=0.002, range=0.1, hardness=0.01)
    with pytest.raises(ValueError, match="range"):
        gfmd.relax(h, approach=0.1, adhesion="dugdale", work=0.002, range=-1.0)


@pytest.mark.parametrize("solver", ["bccg", "cg"])
def test_a_list_of_loads_is_gfmd_relax_with_a_list(chain, tmp_path, solver):
    # (bccg starts each load from the one before where its coarse start does not apply.)
    run_tool("gfmd-relax", chain / "s.npy", "--pressure", "0.001,0.004", "--solver", solver,
             "-o", tmp_path, "-q")
    results = gfmd.relax(np.load(chain / "s.npy"), pressure=[0.001, 0.004], solver=solver)
    assert isinstance(results, list) and len(results) == 2
    for r, name in zip(results, ["p0.001", "p0.004"]):
        assert same_bits(r.pressure, np.load(tmp_path / name / "pressure.npy"))
        row = read_csv(tmp_path / name / "summary.csv")[0]
        for k in ("mean_pressure", "iterations", "residual", "operator_applications"):
            assert same_value(r.summary[k], row[k]), (k, r.summary[k], row[k])


def test_approach_on_a_free_boundary_is_gfmd_relax(chain, tmp_path):
    # A measured patch: a sidecar that says periodic false, and a pixel size.
    h = np.load(chain / "s.npy")[:48, :64] * 1e-6
    np.save(tmp_path / "m.npy", h)
    (tmp_path / "m.json").write_text(json.dumps(
        {"dx": 2e-6, "dy": 2e-6, "unit": "m", "periodic": False, "nx": 64, "ny": 48}))
    run_tool("gfmd-relax", tmp_path / "m.npy", "--approach", 2e-7, "--modulus", 1e11,
             "--fields", "gap", "-o", tmp_path / "run", "-q")
    r = gfmd.relax(h, approach=2e-7, modulus=1e11, boundary="free", dx=2e-6)
    assert same_bits(r.pressure, np.load(tmp_path / "run" / "pressure.npy"))
    assert same_bits(r.gap, np.load(tmp_path / "run" / "gap.npy"))
    row = read_csv(tmp_path / "run" / "summary.csv")[0]
    for k in ("boundary", "approach", "mean_pressure", "rms_slope", "kappa", "iterations"):
        assert same_value(r.summary[k], row[k]), (k, r.summary[k], row[k])


def test_labels_are_hk_label_bit_for_bit(chain, tmp_path):
    p = np.load(chain / "run" / "pressure.npy")
    labels = gfmd.label(p)
    assert labels.dtype == np.uint32
    assert same_bits(labels, np.load(chain / "run" / "labels.npy"))
    run_tool("hk-label", chain / "run" / "pressure.npy", "--open", "-o", tmp_path / "o.npy")
    assert same_bits(gfmd.label(p, periodic=False), np.load(tmp_path / "o.npy"))
    # A mask is the contact of the pressure field.
    assert same_bits(gfmd.label(p > 0), labels)


def test_clusters_are_cluster_stats_columns(chain):
    run = chain / "run"
    table = gfmd.clusters(np.load(run / "labels.npy"), np.load(run / "pressure.npy"),
                          heights=np.load(chain / "s.npy"))
    rows = read_csv(run / "clusters.csv")
    assert list(table) == list(rows[0])
    assert all(len(c) == len(rows) for c in table.values())
    for k in rows[0]:
        for i, row in enumerate(rows):
            assert same_value(table[k][i], row[k]), (k, i, table[k][i], row[k])
    without = gfmd.clusters(np.load(run / "labels.npy"), np.load(run / "pressure.npy"))
    assert np.isnan(without["mean_height"]).all()


def test_hertz_fraction_is_the_tools_table(chain, tmp_path):
    out = run_tool("hertz-fraction", chain / "run" / "clusters.csv", "--roughness-ratio", 16,
                   "--lambda-s", 8, "--bootstrap", 50)
    rows = read_csv(out.stdout, text=True)
    run = chain / "run"
    table = gfmd.clusters(np.load(run / "labels.npy"), np.load(run / "pressure.npy"))
    mine = gfmd.hertz_fraction(table, roughness_ratio=16, lambda_s=8, bootstrap=50)
    # cluster, binned, split and (with the roughness ratio) eq4.
    assert list(mine) == list(rows[0]) and len(mine["estimator"]) == len(rows) == 4
    assert list(mine["estimator"]) == ["cluster", "binned", "split", "eq4"]
    for i, row in enumerate(rows):
        for k, v in row.items():
            assert same_value(mine[k][i], v), (k, i, mine[k][i], v)
    # The areas and loads as two arrays are the same table.
    again = gfmd.hertz_fraction(table["area"], table["load"], roughness_ratio=16,
                                lambda_s=8, bootstrap=50)
    assert all(np.array_equal(again[k], mine[k], equal_nan=k != "estimator") for k in mine)


def test_asperity_model_is_the_tools_table(chain):
    out = run_tool("asperity-model", chain / "s.npy", "--pressure", "0.001,0.004",
                   "--modulus", 3)
    rows = read_csv(out.stdout, text=True)
    mine = gfmd.asperity_model(np.load(chain / "s.npy"), [0.001, 0.004], modulus=3)
    assert list(mine) == list(rows[0]) and len(mine["model"]) == len(rows) == 6
    for i, row in enumerate(rows):
        for k, v in row.items():
            assert same_value(mine[k][i], v), (k, i, mine[k][i], v)
    just = gfmd.asperity_model(np.load(chain / "s.npy"), 0.001, modulus=3, models=["bgt"])
    assert list(just["model"]) == ["bgt"] and just["kappa"][0] == float(rows[1]["kappa"])


def test_read_surface_is_import_surface_bit_for_bit(chain, tmp_path):
    # A "measured" map: the surface with undefined points and a tilt, in micrometres.
    h = np.load(chain / "s.npy")[:40, :50].copy() + np.linspace(0, 3, 50)
    h[5, 7] = h[20, 30] = np.nan
    np.save(tmp_path / "scan.npy", h)
    run_tool("import-surface", tmp_path / "scan.npy", "--pixel-size", 0.5, "--unit", "um",
             "--fill", "--detrend", "plane", "--crop", "2,3,40,30", "-o", tmp_path / "i.npy")
    heights, meta = gfmd.read_surface(tmp_path / "scan.npy", pixel_size=0.5, unit="um",
                                      fill=True, detrend="plane", crop=(2, 3, 40, 30))
    assert same_bits(heights, np.load(tmp_path / "i.npy"))
    side = json.loads((tmp_path / "i.json").read_text())
    for k in ("dx", "dy", "unit", "periodic"):
        assert meta[k] == side[k], k
    entry = meta["provenance"]["gfmd.read_surface"]
    assert entry["filled"] == side["provenance"]["import-surface"]["filled"] == 2
    assert entry["format"] == side["provenance"]["import-surface"]["format"]


def test_read_surface_filters_as_import_surface_does(chain, tmp_path):
    # The same preparation code: a low-pass and a tip's cutoff give the tool's bits and record.
    h = np.load(chain / "s.npy")[:48, :40].copy() + np.linspace(0, 2, 40)
    np.save(tmp_path / "scan.npy", h)
    cases = [(["--lowpass", 4], dict(lowpass=4.0)),
             (["--tip-radius", 30], dict(tip_radius=30.0)),
             (["--tip-radius", 30, "--reliable-only"], dict(tip_radius=30.0, reliable_only=True))]
    for k, (flags, keywords) in enumerate(cases):
        out = tmp_path / f"i{k}.npy"
        run_tool("import-surface", tmp_path / "scan.npy", "--pixel-size", 1, "--unit", "m",
                 "--detrend", "plane", *flags, "-o", out)
        heights, meta = gfmd.read_surface(tmp_path / "scan.npy", pixel_size=1, unit="m",
                                          detrend="plane", **keywords)
        assert same_bits(heights, np.load(out)), flags
        tool = json.loads(out.with_suffix(".json").read_text())["provenance"]["import-surface"]
        assert meta["provenance"]["gfmd.read_surface"]["filter"] == tool["filter"], flags
