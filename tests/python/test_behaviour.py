"""What the module does beyond the numbers: conversions, refusals and their exceptions, the
GIL released during a solve, the progress callback, the manual."""

import inspect
import math
import threading
import time

import numpy as np
import pytest

import gfmd


@pytest.fixture(scope="module")
def heights():
    return gfmd.surface(64, 0.3, 8, 0.031, 3)


def test_any_memory_order_is_converted(heights):
    base = gfmd.relax(heights, pressure=0.002).pressure
    fortran = np.asfortranarray(heights)
    assert np.array_equal(gfmd.relax(fortran, pressure=0.002).pressure, base)
    assert np.array_equal(gfmd.label(np.asfortranarray(base)), gfmd.label(base))
    labels = np.asfortranarray(gfmd.label(base))
    assert np.array_equal(gfmd.clusters(labels, base)["area"], gfmd.clusters(labels.copy(order="C"), base)["area"])
    strided = np.zeros((64, 128))
    strided[:, ::2] = heights
    assert np.array_equal(gfmd.relax(strided[:, ::2], pressure=0.002).pressure, base)
    swapped = heights.astype(">f8")
    assert np.array_equal(gfmd.relax(swapped, pressure=0.002).pressure, base)


def test_float32_is_widened_exactly(heights):
    single = heights.astype(np.float32)
    assert np.array_equal(gfmd.relax(single, pressure=0.002).pressure,
                          gfmd.relax(single.astype(np.float64), pressure=0.002).pressure)


def test_integers_are_heights_where_a_double_holds_them(heights):
    ints = np.round(heights * 100).astype(np.int32)
    assert gfmd.stats(ints) == gfmd.stats(ints.astype(np.float64))


@pytest.mark.parametrize("bad,exc,words", [
    (lambda h: np.where(np.arange(h.size).reshape(h.shape) == 70, np.nan, h), ValueError,
     "1 undefined (NaN or infinite) heights, the first at row 1, column 6"),
    (lambda h: h[0], TypeError, "2-D array"),
    (lambda h: h[None], TypeError, "got 3-D"),
    (lambda h: h.astype(complex), TypeError, "float64 array"),
    (lambda h: h > 0, TypeError, "got dtype bool"),
    (lambda h: h.astype(object), TypeError, "got dtype object"),
    (lambda h: (h * 1e6).astype(np.int64) * 2**40, TypeError, "up to 2**53"),
])
def test_bad_heights_raise(heights, bad, exc, words):
    with pytest.raises(exc, match=None) as e:
        gfmd.relax(bad(heights), pressure=0.002)
    assert words in str(e.value)


@pytest.mark.parametrize("kwargs,exc,words", [
    (dict(pressure=-0.002), ValueError, "the mean pressure must be positive and finite, got -0.002"),
    (dict(pressure=0.0), ValueError, "must be positive and finite, got 0"),
    (dict(pressure=math.inf), ValueError, "a load of inf is outside the supported range"),
    (dict(pressure=math.nan), ValueError, "must be positive and finite, got NaN"),
    (dict(pressure=[0.001, -1]), ValueError, "got -1"),
    (dict(pressure=[]), ValueError, "empty list"),
    (dict(pressure="0.002"), TypeError, "a number or a sequence of numbers, got str"),
    (dict(approach=-1.0), ValueError, "the approach must be non-negative and finite, got -1"),
    (dict(approach=math.nan), ValueError, "the approach must be non-negative"),
    (dict(), ValueError, "give pressure or approach"),
    (dict(pressure=0.002, approach=0.1), ValueError, "not both"),
    (dict(pressure=0.002, solver="newton"), ValueError,
     "unknown solver 'newton' (known: gfmd, fire, cg, bccg)"),
    (dict(pressure=0.002, boundary="open"), ValueError, "unknown boundary 'open'"),
    (dict(pressure=0.002, tol=0.0), ValueError, "the tolerance must be at least"),
    (dict(pressure=0.002, modulus=-1.0), ValueError, "modulus"),
    (dict(pressure=0.002, dx=0.0), ValueError, ""),
    (dict(approach=0.01, solver="gfmd"), ValueError, "is solved by --solver bccg or cg"),
    (dict(pressure=0.002, boundary="free", solver="fire"), ValueError, "periodic grids only"),
    (dict(pressure=0.002, hardness=0.0), ValueError, "hardness"),
    (dict(pressure=0.002, hardness=math.nan), ValueError, "hardness"),
    (dict(pressure=0.002, hardness=0.001), ValueError, "hardness"),
    (dict(pressure=0.002, hardness=0.004, solver="fire"), ValueError, "hardness"),
])
def test_bad_arguments_raise(heights, kwargs, exc, words):
    with pytest.raises(exc) as e:
        gfmd.relax(heights, **kwargs)
    assert words in str(e.value)


def test_a_solve_short_of_its_tolerance_raises_convergence_error(heights):
    with pytest.raises(gfmd.ConvergenceError) as e:
        gfmd.relax(heights, pressure=0.002, solver="gfmd", max_iter=3)
    assert isinstance(e.value, RuntimeError)
    assert "did not reach --tol 1e-8 within --max-iter 3" in str(e.value)


def test_files_that_cannot_be_read_raise_oserror(tmp_path):
    with pytest.raises(FileNotFoundError) as e:
        gfmd.read_surface(tmp_path / "missing.x3p")
    assert "missing.x3p" in str(e.value)
    with pytest.raises(OSError):
        gfmd.read_surface(tmp_path)  # a folder
    (tmp_path / "junk.bin").write_bytes(bytes(range(256)) * 4)
    with pytest.raises(OSError) as e:
        gfmd.read_surface(tmp_path / "junk.bin")
    assert "junk.bin" in str(e.value)


def test_read_surface_options_are_checked(tmp_path, heights):
    np.save(tmp_path / "h.npy", heights)
    with pytest.raises(ValueError, match="unknown detrend 'tilt'"):
        gfmd.read_surface(tmp_path / "h.npy", pixel_size=1, unit="m", detrend="tilt")
    with pytest.raises(ValueError, match="no channel 'Phase'"):
        gfmd.read_surface(tmp_path / "h.npy", pixel_size=1, unit="m", channel="Phase")
    with pytest.warns(UserWarning, match="no length unit"):
        h, meta = gfmd.read_surface(tmp_path / "h.npy", pixel_size=1)
    assert meta["unit"] == "unknown" and meta["periodic"] is False
    with pytest.raises(ValueError, match="--reliable-only needs --tip-radius"):
        gfmd.read_surface(tmp_path / "h.npy", pixel_size=1, unit="m", reliable_only=True)
    np.save(tmp_path / "nan.npy", np.full((4, 4), np.nan))
    with pytest.raises(ValueError, match="every point of the 4x4 map is undefined"):
        gfmd.read_surface(tmp_path / "nan.npy", pixel_size=1, unit="m")


def test_other_functions_refuse_bad_input(heights):
    with pytest.raises(ValueError, match="undefined"):
        gfmd.label(np.full((4, 4), np.nan))
    with pytest.raises(TypeError, match="must be an array of uint32 labels"):
        gfmd.clusters(np.zeros((4, 4)), np.zeros((4, 4)))
    with pytest.raises(ValueError, match="labels must lie in"):
        gfmd.clusters(-np.ones((4, 4), dtype=np.int64), np.zeros((4, 4)))
    with pytest.raises(TypeError, match=r"labels are \(4, 4\) but pressure is \(4, 5\)"):
        gfmd.clusters(np.zeros((4, 4), np.uint32), np.zeros((4, 5)))
    with pytest.raises(ValueError, match="make loads beyond the range of a double"):
        gfmd.clusters(np.ones((4, 4), np.uint32), np.full((4, 4), 1e299))
    with pytest.raises(ValueError, match="too few to fit"):
        gfmd.hertz_fraction({"area": np.ones(3), "load": np.ones(3)})
    with pytest.warns(UserWarning, match="too few to fit"):
        empty = gfmd.hertz_fraction(np.ones(3), np.ones(3), allow_too_few=True)
    assert len(empty["a_star"]) == 0
    with pytest.raises(ValueError, match="--roughness-ratio is q_s/q_l"):
        gfmd.hertz_fraction(np.ones(3), np.ones(3), roughness_ratio=0.5)
    with pytest.raises(ValueError, match="--pressure values must be positive"):
        gfmd.asperity_model(heights, [0.001, -0.001])
    with pytest.raises(ValueError, match="unknown model 'jkr'"):
        gfmd.asperity_model(heights, 0.001, models=["jkr"])
    with pytest.raises(ValueError, match="Hurst exponent must lie in"):
        gfmd.surface(64, 1.5, 8, 0.031, 1)
    with pytest.raises(ValueError, match="exceeds the Nyquist"):
        gfmd.surface(64, 0.3, 40, 0.031, 1)
    with pytest.raises(TypeError, match="needs rms_slope or rms_height"):
        gfmd.surface(64, 0.3, 8)
    with pytest.raises(ValueError, match="--bins-per-decade"):
        gfmd.stats(heights, bins_per_decade=0)


def test_the_gil_is_released_during_a_solve():
    h = gfmd.surface(512, 0.3, 64, 0.031, 2)
    done = threading.Event()
    solves = []

    def solve():
        # Solves one after another until the counting below has had half a second of them,
        # so that the test does not depend on how fast one solve is.
        begun = time.perf_counter()
        while time.perf_counter() - begun < 0.5 and len(solves) < 100:
            solves.append(gfmd.relax(h, pressure=0.001, tol=1e-12).iterations)
        done.set()

    t = threading.Thread(target=solve)
    start, ticks = time.perf_counter(), 0
    t.start()
    # Counted while the solves run: with the GIL held by a solve this loop would stand still.
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    elapsed = time.perf_counter() - start
    t.join()
    assert solves and elapsed >= 0.5
    assert ticks > 0.1 * elapsed / 0.001, (ticks, elapsed, len(solves))


def test_progress_is_called_during_the_solve(heights):
    calls = []
    r = gfmd.relax(heights, pressure=0.002, solver="fire",
                   progress=lambda i, res: calls.append((i, res)), progress_interval=0.0)
    assert calls and all(isinstance(i, int) and isinstance(x, float) for i, x in calls)
    assert calls[-1][0] <= r.iterations


def test_an_exception_in_progress_stops_the_solve(heights):
    class Stop(Exception):
        pass

    def stop(i, res):
        raise Stop(f"at {i}")

    with pytest.raises(Stop, match="at "):
        gfmd.relax(heights, pressure=0.002, solver="fire", progress=stop, progress_interval=0.0)
    # The module is usable after an interrupted solve.
    assert gfmd.relax(heights, pressure=0.002).residual <= 1e-8


def test_help_is_the_manual():
    for f in (gfmd.surface, gfmd.read_surface, gfmd.stats, gfmd.relax, gfmd.label,
              gfmd.clusters, gfmd.hertz_fraction, gfmd.asperity_model):
        assert f.__doc__ and "Raises:" in f.__doc__, f.__name__
        inspect.signature(f)  # every signature reads as Python's
    assert "modulus' unit" in gfmd.relax.__doc__ or "Pa" in gfmd.relax.__doc__
    assert gfmd.relax.__text_signature__.startswith("(heights, pressure=None")


def test_result_fields_meet_the_contact_conditions(heights):
    r = gfmd.relax(heights, pressure=0.003)
    assert r.pressure.shape == heights.shape and r.pressure.flags["C_CONTIGUOUS"]
    assert math.isclose(r.pressure.mean(), 0.003, rel_tol=1e-12)
    # The gap is zero where there is contact and non-negative everywhere.
    assert (r.gap >= 0).all() and (r.gap[r.pressure > 0] <= 1e-7 * heights.std()).all()
    assert np.allclose(r.displacement - heights, r.gap)


def test_the_summary_counts_the_contact_nodes(heights):
    r = gfmd.relax(heights, pressure=0.003)
    assert r.summary["contact_nodes"] == (r.pressure > 0).sum() == r.contact_nodes
    assert "RelaxResult(" in repr(r)


def test_stats_warns_of_scan_line_offsets_as_surface_stats_does(heights):
    # Each scan line (row) shifted by its own random offset, as an AFM's drift leaves them.
    offsets = np.random.default_rng(1).normal(size=(64, 1)) * 10 * heights.std()
    stepped = heights + offsets
    with pytest.warns(UserWarning, match="align-rows"):
        gfmd.stats(stepped)
