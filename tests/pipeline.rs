//! End to end: the Makefile pipeline at the tiny scale, every figure, in a temporary folder.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

fn bin_dir() -> PathBuf {
    Path::new(env!("CARGO_BIN_EXE_gfmd-relax")).parent().unwrap().to_path_buf()
}

fn make(build: &Path, figs: &Path) -> Command {
    let mut c = Command::new("make");
    c.current_dir(repo())
        .args(["SCALE=tiny", "CARGO_BUILD=true"])
        .arg(format!("BUILD={}", build.display()))
        .arg(format!("FIG={}", figs.display()))
        .arg(format!("BIN={}", bin_dir().display()));
    c
}

#[test]
fn make_figures_at_tiny_scale() {
    let tmp = std::env::temp_dir().join(format!("gfmd-pipeline-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let (build, figs) = (tmp.join("build"), tmp.join("figures"));
    // `make test` builds every binary (plot-figure included) before the tests run.
    assert!(bin_dir().join("plot-figure").exists(), "plot-figure is not built: run `make test`");
    let out = make(&build, &figs)
        .args([
            "figures",
            "paper-check",
            "error-vs-time",
            "stability",
            "convergence",
            "decades",
            "-j2",
        ])
        .output()
        .expect("make runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "make failed:\n{}\n{}",
        stdout,
        String::from_utf8_lossy(&out.stderr)
    );
    for name in (1..=9).map(|k| format!("fig{k}")).chain(["fig9-pressure".to_string()]) {
        for ext in ["png", "svg", "csv"] {
            let f = figs.join(format!("{name}.{ext}"));
            let len = std::fs::metadata(&f).map(|m| m.len()).unwrap_or(0);
            assert!(len > 100, "{} missing or empty", f.display());
        }
    }
    for name in [
        "error-vs-time",
        "error-vs-time-area",
        "error-vs-time-residual",
        "error-vs-time-discretisation",
    ] {
        assert!(figs.join(format!("{name}.png")).exists(), "{name}.png missing");
    }
    let table = std::fs::read_to_string(figs.join("error-vs-time.csv")).unwrap();
    assert!(table.starts_with(
        "kind,solver,n,qa_over_qs,tol,iterations,seconds,residual,area_error,pressure_error"
    ));
    // The paper-check table came out, with the headline quantities.
    assert!(stdout.contains("c (Eq. 4)") && stdout.contains("A_Hertz/A_real"), "{stdout}");
    // Every quantity over the seeds, the estimator said and the others beside it.
    assert!(stdout.contains("estimator of A* and the Hertzian share,,cluster"), "{stdout}");
    assert!(
        stdout.contains("A_Hertz/A_real at qa/qs=16 p=0.002 (cluster estimator)")
            && stdout.contains("binned "),
        "{stdout}"
    );
    // The eq4 estimator's share at every load of Fig. 2 and at the load nearest Fig. 3's contact;
    // Fig. 7 by eq4 beside Fig. 7, both marking the paper's values of Sec. III D.
    for row in [
        "A_Hertz/A_real at p=0.002 qa/qs=16 (eq4 estimator)",
        "A_Hertz/A_real at p=0.006 qa/qs=16 (eq4 estimator)",
        "load whose contact is nearest the paper's Fig. 3,A_real/A0 = 0.145",
        "A_Hertz/A_real at the Fig. 3 contact (p=0.006) qa/qs=16 (eq4 estimator)",
    ] {
        assert!(stdout.lines().any(|l| l.starts_with(row)), "no row {row}:\n{stdout}");
    }
    for name in ["fig7", "fig7-eq4"] {
        let data = std::fs::read_to_string(figs.join(format!("{name}.csv"))).unwrap();
        assert!(data.contains("\"paper (≈, text of Sec. III D)\",reference,2e0,3e-1"), "{data}");
    }
    for row in [
        "c (Eq. 4) at p=0.006",
        "A*/lambda_s^2 at p=0.006",
        "small-cluster exponent at p=0.006",
        "P(h) Gaussian width at H=0.3 qs/ql=8",
    ] {
        let line = stdout
            .lines()
            .find(|l| l.starts_with(row))
            .unwrap_or_else(|| panic!("no row {row}:\n{stdout}"));
        assert!(line.contains(" seeds)") || line.contains("(1 seed)"), "{line}");
    }
    // Pooled distributions and the crossover against load and roughness, over both seeds.
    for name in ["fig2-crossover", "fig3-crossover"] {
        assert!(figs.join(format!("{name}.png")).exists(), "{name}.png missing");
    }
    let crossover = std::fs::read_to_string(build.join("fig2/crossover.csv")).unwrap();
    assert!(
        crossover.starts_with("load,estimator,seeds,a_star,a_star_se,a_star_ci_low,a_star_ci_high"),
        "{crossover}"
    );
    let pooled =
        std::fs::read_to_string(build.join("ensemble/H0.3-N256-qs16/p0.006/load-area.csv"))
            .unwrap();
    assert!(
        pooled.lines().next().unwrap().contains("load_norm_se")
            && pooled.lines().nth(1).unwrap().ends_with(",2"),
        "{pooled}"
    );
    // GFMD over the seeds beside the asperity models, with an interval.
    assert!(
        stdout.contains("kappa at H=0.3 p=0.006: GFMD against models")
            && stdout.contains("(2 seeds),GW "),
        "{stdout}"
    );
    // Each figure's data says how many seeds every point is over.
    for name in ["fig2", "fig4", "fig6", "fig7", "fig8"] {
        let data = std::fs::read_to_string(figs.join(format!("{name}.csv"))).unwrap();
        assert!(
            data.lines().next().unwrap().ends_with(",seeds")
                && data.lines().nth(1).unwrap().ends_with(",2"),
            "{name}: {data}"
        );
    }
    let fig8 = std::fs::read_to_string(figs.join("fig8.csv")).unwrap();
    assert!(
        fig8.starts_with(
            "series,kind,reduced_pressure,area_fraction,area_fraction_err,kappa,kappa_err"
        ),
        "{fig8}"
    );
    assert!(
        fig8.contains("H=0.3 model=persson,curve") && fig8.contains("GFMD H=0.8,points"),
        "{fig8}"
    );
    // One surface refined (Figs. 10 and 11): every figure and table, each resolution over both
    // seeds, the L1 distance only where a coarser resolution of the seed exists, and the
    // surfaces nested (the 64² surface at every other node is the 32² one, doubled).
    for name in [
        "fig10",
        "fig10-hertz",
        "fig10-small-p",
        "fig10-pressure-H0.3",
        "fig10-pressure-H0.8",
        "fig11",
        "fig11-area",
        "fig11-pressure",
    ] {
        for ext in ["png", "svg", "csv"] {
            let f = figs.join(format!("{name}.{ext}"));
            assert!(
                std::fs::metadata(&f).map(|m| m.len()).unwrap_or(0) > 100,
                "{} missing",
                f.display()
            );
        }
    }
    let table = std::fs::read_to_string(figs.join("fig10-H0.3-p0.002.csv")).unwrap();
    assert!(
        table.starts_with("qa_over_qs,seeds,area_fraction,area_fraction_se,area_fraction_ci_low"),
        "{table}"
    );
    let ratios: Vec<&str> = table.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(ratios, ["2", "4", "8"], "{table}");
    assert!(table.lines().skip(1).all(|l| l.split(',').nth(1) == Some("2")), "{table}");
    let per_seed = std::fs::read_to_string(build.join("fig10/H0.3-p0.002-per-seed.csv")).unwrap();
    assert_eq!(per_seed.lines().count(), 1 + 3 * 2, "{per_seed}");
    assert!(per_seed.lines().next().unwrap().ends_with(",l1_to_coarser"), "{per_seed}");
    for line in per_seed.lines().skip(1) {
        let coarsest = line.starts_with("2,");
        assert_eq!(line.ends_with(','), coarsest, "{line}");
    }
    let settled = std::fs::read_to_string(figs.join("fig11-settled.csv")).unwrap();
    assert!(settled.starts_with("quantity,settled_from_qa_over_qs,last_change,last_change_seeds,last_half_interval,resolutions\narea_fraction,"), "{settled}");
    let coarse = gfmd::field::read_field(&build.join("surf/H0.3-N32-qs16-s1.npy")).unwrap().data;
    let fine = gfmd::field::read_field(&build.join("surf/H0.3-N64-qs16-s1.npy")).unwrap().data;
    let rms = (coarse.iter().map(|h| h * h).sum::<f64>() / coarse.len() as f64).sqrt();
    for ((i, j), h) in coarse.indexed_iter() {
        let d = fine[[2 * i, 2 * j]] / 2.0 - h;
        assert!(d.abs() < 1e-12 * rms, "node ({i}, {j}): {d:e}");
    }
    // Measured maps through the whole chain: an AFM text matrix, a `key=value` text header
    // (Koala), a SUR with a z offset and undefined points (filled), and one file of each of
    // these readers: FRT (undefined points, nx != ny), TMD, BCRF, MountainsMap, IBW, NetCDF, MI,
    // NID, WSxM, Park Systems TIFF, NanoFocus NMS, Keyence ZON (undefined rows),
    // Gwyddion GWY (unequal pixel sizes) and JPK (a big-endian TIFF, ten channels). The maps of
    // more than 300² nodes are read, filled and detrended whole, then resampled (the last step
    // of the import) to a quarter of their nodes a side, so that the chain after the import
    // runs on at most 256² nodes.
    let resampled = |name: &str| match name {
        "bcrf-1.bcrf" | "mnt-1.mnt" => Some("--resample 240x150"),
        "zon-1.zon" => Some("--resample 256x192"),
        "example_ps.tiff" | "nms-1.nms" => Some("--resample 128"),
        _ => None,
    };
    let fixtures = repo().join("tests/fixtures/measured");
    for name in [
        "matrix-3.txt",
        "koala-phase.txt",
        "sur-offset.sur",
        "frt-2.frt",
        "tmd-1.tmd",
        "bcrf-1.bcrf",
        "mnt-1.mnt",
        "spot_1-1000nm.ibw",
        "nc-1.nc",
        "mi-1.mi",
        "nid-1.nid",
        "top-1.top",
        "example_ps.tiff",
        "nms-1.nms",
        "zon-1.zon",
        "topostats-landscape.gwy",
        "topostats.jpk",
    ] {
        let out = make(&build, &figs)
            .arg("measured")
            .arg(format!("FILE={}", fixtures.join(name).display()))
            .args(["PRESSURE=5e8", "MODULUS=1e11"])
            // nc-1.nc is a 5×10 ramp: with its plane removed nothing would be left to press on.
            .args((name == "nc-1.nc").then_some("DETREND=mean"))
            .args(resampled(name).map(|flags| format!("IMPORT_FLAGS={flags}")))
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "make measured {name} failed:\n{stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let stem = name.rsplit_once('.').unwrap().0;
        let drawn = std::fs::read_dir(&figs).unwrap().flatten().any(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.starts_with(&format!("measured-{stem}-")) && n.ends_with(".png")
        });
        assert!(drawn, "{name}: no map");
        assert!(
            stdout.contains("contact area") && stdout.contains("band"),
            "{name}: no summary\n{stdout}"
        );
        if name == "matrix-3.txt" {
            assert!(
                stdout.contains("Hertzian share") && stdout.contains("95 % interval"),
                "{stdout}"
            );
        }
    }
    // Every CSV the pipeline wrote parses with a standard CSV reader into rows as long as the
    // header; the tables written through csv::Writer leave inapplicable fields empty, never NaN.
    let mut tables = Vec::new();
    let mut stack = vec![build.clone(), figs.clone()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap().flatten() {
            let path = entry.path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "csv") {
                tables.push(path);
            }
        }
    }
    assert!(tables.len() > 20, "only {} CSV files found", tables.len());
    for path in &tables {
        let mut rdr = csv::Reader::from_path(path).unwrap();
        let width = rdr.headers().unwrap().len();
        for (i, rec) in rdr.records().enumerate() {
            let rec = rec.unwrap_or_else(|e| panic!("{}: row {}: {e}", path.display(), i + 2));
            assert_eq!(
                rec.len(),
                width,
                "{}: row {} has {} fields under {width} columns",
                path.display(),
                i + 2,
                rec.len()
            );
            let name = path.file_name().unwrap().to_string_lossy();
            if ["summary.csv", "error-vs-time.csv", "stability.csv", "hertz.csv"]
                .contains(&name.as_ref())
            {
                assert!(
                    rec.iter().all(|f| f != "NaN"),
                    "{}: row {}: a NaN field",
                    path.display(),
                    i + 2
                );
            }
        }
    }
    // Caching: after a full run nothing is out of date.
    let again = make(&build, &figs).args(["figures", "-q"]).status().unwrap();
    assert!(again.success(), "make -q says something is out of date after a full run");
    // (After the check above: the plan rewrites the SEEDS stamp.) A seed added to SEEDS brings its runs back into every ensemble (its files are new
    // intermediates, which make would otherwise leave unmade behind up-to-date figures).
    let dry = make(&build, &figs).args(["-n", "figures", "SEEDS=1 2 3"]).output().unwrap();
    let plan = String::from_utf8_lossy(&dry.stdout);
    assert!(
        dry.status.success() && plan.contains("-s3/p0.006 -q") && plan.contains("--seed 3"),
        "{plan}"
    );
    // Figs. 2, 8 and 9 solve each surface's loads in one sweep; a goal that needs one load
    // (Fig. 1, from an empty cache) solves that load alone.
    assert!(
        plan.contains("--pressure 0.002,0.006 --solver bccg --tol 1e-8 -o")
            && plan.contains("run/H0.8-N256-qs16-s3 -q"),
        "{plan}"
    );
    let dry = make(&tmp.join("empty/build"), &tmp.join("empty/figures"))
        .args(["-n", "fig1"])
        .output()
        .unwrap();
    let plan = String::from_utf8_lossy(&dry.stdout);
    assert!(
        dry.status.success()
            && plan.contains("--pressure 0.006 --solver")
            && !plan.contains("0.002,0.006"),
        "{plan}"
    );
    // The sweep's second load is the load solved alone, to the byte (a coarse start applies on
    // this surface, so the first load's solution is not its start).
    let surf = build.join("surf/H0.3-N256-qs16-s1.npy");
    let alone = tmp.join("alone");
    let st = Command::new(bin_dir().join("gfmd-relax"))
        .arg(&surf)
        .args(["--pressure", "0.006", "-q", "-o"])
        .arg(&alone)
        .status()
        .unwrap();
    assert!(st.success());
    let swept = std::fs::read(build.join("run/H0.3-N256-qs16-s1/p0.006/pressure.npy")).unwrap();
    assert!(
        swept == std::fs::read(alone.join("pressure.npy")).unwrap(),
        "the swept load differs from the load solved alone"
    );
    let _ = std::fs::remove_dir_all(&tmp);
}
