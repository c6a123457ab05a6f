//! The MPI build (`make test-mpi`, `--features mpi`) on 1, 2, 3 and 4 ranks of this machine
//! (one rank runs as one process): `gen-surface` makes the one-process surface to the byte, and
//! `gfmd-relax` the one-process bccg and cg pressure (and displacement and gap) to the byte, in as many
//! iterations (periodic, load and displacement control, bands that do not divide the rows, 64²
//! to 2048²; the hard wall and a hardness); a killed rank
//! ends the job with no result and a grid with fewer rows than ranks is refused. Needs `mpirun`
//! (Open MPI) on the PATH.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{run, stderr, tool};

fn tmp(name: &str) -> PathBuf {
    common::temp_folder("mpi", name)
}

/// `tool` on `ranks` ranks; Open MPI refuses root without the two variables, and more ranks
/// than cores without --oversubscribe.
fn mpirun(ranks: usize, tool_name: &str) -> Command {
    let bin = Path::new(env!("CARGO_BIN_EXE_gfmd-relax")).parent().unwrap().join(tool_name);
    let mut c = Command::new("mpirun");
    c.args(["--oversubscribe", "-np", &ranks.to_string()])
        .arg(bin)
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("OMPI_MCA_rmaps_base_oversubscribe", "1");
    c
}

fn ok(out: &Output, what: &str) {
    assert!(out.status.success(), "{what}: {}", stderr(out));
}

fn surface(args: &[&str], path: &Path) {
    ok(&run(tool("gen-surface").args(args).arg("-o").arg(path)), "gen-surface");
}

fn sidecar_without_command(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path.with_extension("json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["provenance"]["gen-surface"]["command"] = serde_json::Value::Null;
    v
}

#[test]
fn gen_surface_on_ranks_is_the_one_process_surface() {
    let d = tmp("gen");
    for (nx, ny) in [("64", "50"), ("128", "97"), ("96", "96")] {
        let args = ["--nx", nx, "--ny", ny, "--hurst", "0.3", "--qs", "16", "--rms-slope", "0.03"];
        let one = d.join(format!("one-{nx}x{ny}.npy"));
        surface(&args, &one);
        for ranks in [1, 2, 3, 4] {
            let many = d.join(format!("r{ranks}-{nx}x{ny}.npy"));
            ok(
                &run(mpirun(ranks, "gen-surface").args(args).arg("-o").arg(&many)),
                "mpirun gen-surface",
            );
            assert_eq!(
                std::fs::read(&one).unwrap(),
                std::fs::read(&many).unwrap(),
                "{nx}x{ny} on {ranks} ranks"
            );
            assert_eq!(sidecar_without_command(&one), sidecar_without_command(&many));
        }
    }
}

/// The counts and the residual of `summary.csv` as written, and the spectral ḡ and κ as numbers.
fn summary(dir: &Path) -> (Vec<String>, [f64; 2]) {
    let text = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(str::to_string).collect();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    let column = |k: &str| row[head.iter().position(|h| h == k).unwrap()].to_string();
    let counts =
        ["contact_nodes", "iterations", "operator_applications", "point_updates", "residual"];
    let number = |k: &str| column(k).parse::<f64>().unwrap();
    (counts.iter().map(|k| column(k)).collect(), [number("rms_slope"), number("kappa")])
}

/// Counts and the residual equal; ḡ and κ to 1e-12 (the ranks add the spectral ḡ in another
/// order).
fn same_summary(one: &Path, many: &Path, what: &str) {
    let ((c1, g1), (cr, gr)) = (summary(one), summary(many));
    assert_eq!(c1, cr, "{what}");
    for (a, b) in g1.iter().zip(&gr) {
        assert!((a - b).abs() <= 1e-12 * a.abs(), "{what}: {g1:?} against {gr:?}");
    }
}

/// A solve of the test: columns, rows, the control's arguments, the rank counts, the solvers.
type Case<'a> = (&'a str, &'a str, &'a [&'a str], &'a [usize], &'a [&'a str]);

/// The pressure on several ranks against one process, for bccg and cg: the same bytes,
/// contact nodes, iterations and applications. Every sum of the solve is added in the order
/// one process adds it (rows in row order, spectrum columns in blocks, blocks of the two-level
/// correction whole on one rank), so the ranks take the same path.
#[test]
fn relax_on_ranks_is_the_one_process_solve() {
    let d = tmp("relax");
    let both: &[&str] = &["cg", "bccg"];
    let cases: &[Case] = &[
        ("64", "64", &["--pressure", "0.01"], &[1, 2, 3, 4], both),
        ("128", "97", &["--approach", "0.5", "--fields", "displacement,gap"], &[2, 3, 4], both),
        ("128", "97", &["--pressure", "0.02"], &[3], both),
        ("256", "256", &["--pressure", "0.005"], &[2, 4], both),
        // The largest: 2048², to a looser tolerance so that the test stays short.
        ("2048", "2048", &["--pressure", "0.002", "--tol", "1e-4"], &[2, 3], both),
        // bccg's multi-resolution start: its 1024² level on the ranks, its 512² level
        // gathered onto each.
        ("2048", "2048", &["--pressure", "0.002", "--tol", "1e-6"], &[2, 3], &["bccg"]),
    ];
    for (k, (nx, ny, control, ranks, solvers)) in cases.iter().enumerate() {
        let surf = d.join(format!("s{k}.npy"));
        surface(
            &["--nx", nx, "--ny", ny, "--hurst", "0.5", "--qs", "32", "--rms-slope", "0.05"],
            &surf,
        );
        for solver in *solvers {
            let what = format!("{nx}x{ny} {control:?} --solver {solver}");
            let one = d.join(format!("one{k}-{solver}"));
            ok(
                &run(tool("gfmd-relax")
                    .arg(&surf)
                    .args(*control)
                    .args(["--solver", solver, "-q", "-o"])
                    .arg(&one)),
                "gfmd-relax",
            );
            let p1 = std::fs::read(one.join("pressure.npy")).unwrap();
            for &r in *ranks {
                let many = d.join(format!("r{r}-{k}-{solver}"));
                ok(
                    &run(mpirun(r, "gfmd-relax")
                        .arg(&surf)
                        .args(*control)
                        .args(["--solver", solver, "-q", "-o"])
                        .arg(&many)),
                    "mpirun gfmd-relax",
                );
                let pr = std::fs::read(many.join("pressure.npy")).unwrap();
                assert!(p1 == pr, "{what} on {r} ranks: the pressure differs");
                for field in
                    ["displacement.npy", "gap.npy"].iter().filter(|_| control.contains(&"--fields"))
                {
                    let same = std::fs::read(one.join(field)).unwrap()
                        == std::fs::read(many.join(field)).unwrap();
                    assert!(same, "{what} on {r} ranks: {field} differs");
                }
                same_summary(&one, &many, &format!("{what} on {r} ranks"));
            }
        }
    }
}

/// With a hardness (`--hardness`, p̄/H = 0.5 and 0.99, load and approach control), bccg and cg
/// on 2 ranks (and 3 at p̄/H = 0.5) give the one-process pressure and plastic field to the
/// byte, and the same summary: counts, residual and plastic_fraction as written.
#[test]
fn a_hardness_on_ranks_is_the_one_process_solve() {
    let d = tmp("hardness");
    let surf = d.join("s.npy");
    surface(&["--n", "128", "--hurst", "0.5", "--qs", "32", "--rms-slope", "0.05"], &surf);
    let cases: [&[&str]; 3] = [
        &["--pressure", "0.01", "--hardness", "0.02"],
        &["--pressure", "0.01", "--hardness", "0.010101"],
        &["--approach", "0.5", "--hardness", "0.02"],
    ];
    let plastic_fraction = |dir: &Path| {
        let text = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
        let mut lines = text.lines().map(|l| l.split(',').map(str::to_string).collect::<Vec<_>>());
        let (head, row) = (lines.next().unwrap(), lines.next().unwrap());
        row[head.iter().position(|h| h == "plastic_fraction").unwrap()].clone()
    };
    for (k, args) in cases.iter().enumerate() {
        for solver in ["bccg", "cg"] {
            let what = format!("{args:?} --solver {solver}");
            let common = ["--solver", solver, "--fields", "plastic", "-q", "-o"];
            let one = d.join(format!("one{k}-{solver}"));
            ok(&run(tool("gfmd-relax").arg(&surf).args(*args).args(common).arg(&one)), &what);
            let fraction: f64 = plastic_fraction(&one).parse().unwrap();
            assert!(fraction > 0.0 && fraction < 1.0, "{what}: plastic fraction {fraction}");
            // 3 ranks for the first case only: each mpirun costs a second or so.
            for &ranks in if k == 0 { &[2, 3][..] } else { &[2][..] } {
                let many = d.join(format!("r{ranks}-{k}-{solver}"));
                ok(
                    &run(mpirun(ranks, "gfmd-relax")
                        .arg(&surf)
                        .args(*args)
                        .args(common)
                        .arg(&many)),
                    &what,
                );
                for field in ["pressure.npy", "plastic.npy"] {
                    let same = std::fs::read(one.join(field)).unwrap()
                        == std::fs::read(many.join(field)).unwrap();
                    assert!(same, "{what} on {ranks} ranks: {field} differs");
                }
                assert_eq!(
                    plastic_fraction(&one),
                    plastic_fraction(&many),
                    "{what} on {ranks} ranks"
                );
                same_summary(&one, &many, &format!("{what} on {ranks} ranks"));
            }
        }
    }
}

/// A rank killed in the middle of a solve ends the job: a non-zero exit, and nothing in the
/// output folder that looks like a result.
#[test]
fn a_killed_rank_ends_the_job_without_a_result() {
    let d = tmp("kill");
    let surf = d.join("s.npy");
    surface(&["--n", "1024", "--hurst", "0.3", "--qs", "64", "--rms-slope", "0.031"], &surf);
    let out = d.join("run");
    let mut job = mpirun(2, "gfmd-relax")
        .arg(&surf)
        .args(["--pressure", "0.002", "--tol", "1e-12", "-q", "-o"])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for both ranks to be solving, then kill one of them.
    let pattern = format!("gfmd-relax {}", surf.display());
    let start = Instant::now();
    let victim = loop {
        let pids = Command::new("pgrep").args(["-f", &pattern]).output().unwrap();
        let pids: Vec<String> =
            String::from_utf8_lossy(&pids.stdout).lines().map(str::to_string).collect();
        // mpirun's own command line holds the pattern too: the ranks are the newest two.
        if pids.len() >= 3 {
            break pids.last().unwrap().clone();
        }
        assert!(start.elapsed() < Duration::from_secs(60), "the ranks did not start");
        std::thread::sleep(Duration::from_millis(50));
    };
    std::thread::sleep(Duration::from_millis(500));
    assert!(Command::new("kill").args(["-9", &victim]).status().unwrap().success());
    let deadline = Instant::now() + Duration::from_secs(60);
    let status = loop {
        if let Some(s) = job.try_wait().unwrap() {
            break s;
        }
        if Instant::now() > deadline {
            let _ = job.kill();
            panic!("the job did not end after a rank was killed");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(!status.success(), "the job reported success");
    let left: Vec<_> = std::fs::read_dir(&out)
        .map(|r| r.flatten().map(|e| e.file_name()).collect())
        .unwrap_or_default();
    let results: Vec<_> = left.iter().filter(|n| !n.to_string_lossy().starts_with('.')).collect();
    assert!(results.is_empty(), "left behind: {left:?}");
}

#[test]
fn fewer_rows_than_ranks_is_refused() {
    let d = tmp("rows");
    let surf = d.join("s.npy");
    surface(
        &["--nx", "16", "--ny", "4", "--hurst", "0.3", "--qs", "2", "--rms-slope", "0.03"],
        &surf,
    );
    let out = d.join("run");
    let o =
        run(mpirun(5, "gfmd-relax").arg(&surf).args(["--pressure", "0.01", "-q", "-o"]).arg(&out));
    assert!(!o.status.success());
    assert!(stderr(&o).contains("cannot be shared by 5 ranks"), "{}", stderr(&o));
    assert!(!out.join("pressure.npy").exists() && !out.join("summary.csv").exists());
    let o = run(mpirun(5, "gen-surface")
        .args([
            "--nx",
            "16",
            "--ny",
            "4",
            "--hurst",
            "0.3",
            "--qs",
            "2",
            "--rms-slope",
            "0.03",
            "-o",
        ])
        .arg(d.join("g.npy")));
    assert!(!o.status.success());
    assert!(stderr(&o).contains("cannot be shared by 5 ranks"), "{}", stderr(&o));
    assert!(!d.join("g.npy").exists());
}

/// A load list on ranks: every load's folder holds the one-process pressure to the byte (cg,
/// and bccg where its multi-resolution start applies, which the one process then uses too
/// instead of the load before).
#[test]
fn a_load_list_on_ranks_is_the_one_process_list() {
    let d = tmp("list");
    let surf = d.join("s.npy");
    surface(&["--n", "256", "--hurst", "0.5", "--qs", "32", "--rms-slope", "0.05"], &surf);
    let loads = ["--pressure", "0.002", "--pressure", "0.005", "--tol", "1e-6"];
    for solver in ["cg", "bccg"] {
        let one = d.join(format!("one-{solver}"));
        let args = ["--solver", solver, "-q", "-o"];
        ok(&run(tool("gfmd-relax").arg(&surf).args(loads).args(args).arg(&one)), "gfmd-relax");
        let many = d.join(format!("r3-{solver}"));
        ok(&run(mpirun(3, "gfmd-relax").arg(&surf).args(loads).args(args).arg(&many)), "mpirun");
        for load in ["p0.002", "p0.005"] {
            let read = |dir: &Path| std::fs::read(dir.join(load).join("pressure.npy")).unwrap();
            assert!(read(&one) == read(&many), "--solver {solver} {load}: the pressure differs");
            same_summary(&one.join(load), &many.join(load), &format!("{solver} {load}"));
        }
    }
}

/// Every rank ends a failed run with one exit code: an output folder that cannot be made is
/// bad input on every rank (exit 2 each time, never 1 from the ranks that only heard of it),
/// and the job leaves nothing behind.
#[test]
fn a_failed_run_ends_every_rank_with_one_code() {
    let d = tmp("codes");
    let surf = d.join("s.npy");
    surface(&["--n", "64", "--hurst", "0.3", "--qs", "8", "--rms-slope", "0.03"], &surf);
    std::fs::write(d.join("file"), "in the way").unwrap();
    for ranks in [2, 3] {
        for _ in 0..4 {
            let o = run(mpirun(ranks, "gfmd-relax")
                .arg(&surf)
                .args(["--pressure", "0.002,0.004", "-q", "-o"])
                .arg(d.join("file/run")));
            assert_eq!(o.status.code(), Some(2), "{ranks} ranks: {}", stderr(&o));
            assert!(stderr(&o).contains("error"), "{}", stderr(&o));
        }
    }
    let o = run(mpirun(2, "gfmd-relax")
        .arg(&surf)
        .args(["--pressure", "0.002", "--history", "/dev/full/h.csv", "-q", "-o"])
        .arg(d.join("run")));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!d.join("run").exists(), "a failed job left its folder");
}

/// Paths that are not UTF-8 work on ranks as in one process: the surface and the run are
/// written under those names.
#[test]
fn paths_that_are_not_utf8_work_on_ranks() {
    use std::os::unix::ffi::OsStringExt;
    let d = tmp("not-utf8");
    let name = |s: &[u8]| d.join(std::ffi::OsString::from_vec(s.to_vec()));
    let surf = name(b"Messung_\xfc.npy");
    ok(
        &run(mpirun(2, "gen-surface")
            .args(["--n", "64", "--hurst", "0.3", "--qs", "8", "--rms-slope", "0.03", "-o"])
            .arg(&surf)),
        "mpirun gen-surface",
    );
    let out = name(b"run\xff");
    ok(
        &run(mpirun(2, "gfmd-relax").arg(&surf).args(["--pressure", "0.01", "-q", "-o"]).arg(&out)),
        "mpirun gfmd-relax",
    );
    assert!(out.join("summary.csv").exists() && surf.with_extension("json").exists());
}

/// An interrupt of a job on 2 ranks (SIGINT to mpirun, which ends the ranks with SIGTERM)
/// while they solve leaves no result, no temporary and none of the folders the run made, and
/// the job exits non-zero. The signal goes only once the run's folder exists (the ranks have
/// read the surface and made their folders, their handlers long installed) and the job is
/// still running; the solve (1024², --tol 1e-12: 42 iterations, 32 s on the two ranks of a
/// loaded two-core machine) lasts seconds beyond that, so the signal always lands mid-run,
/// which the ranks' `interrupted` line shows; the test itself ends with the signal.
#[test]
fn an_interrupted_job_leaves_no_temporaries() {
    let d = tmp("interrupt");
    let surf = d.join("s.npy");
    surface(&["--n", "1024", "--hurst", "0.3", "--qs", "64", "--rms-slope", "0.031"], &surf);
    let out = d.join("new/run");
    let mut job = mpirun(2, "gfmd-relax")
        .arg(&surf)
        .args(["--pressure", "0.002", "--tol", "1e-12", "--fields", "gap", "-q", "-o"])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while !out.exists() {
        assert!(job.try_wait().unwrap().is_none(), "the job ended before it made its folder");
        assert!(start.elapsed() < Duration::from_secs(60), "the job made no folder in 60 s");
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(job.try_wait().unwrap().is_none(), "the job ended before the signal");
    let pid = job.id().to_string();
    assert!(Command::new("kill").args(["-INT", &pid]).status().unwrap().success());
    let deadline = Instant::now() + Duration::from_secs(60);
    while job.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            let _ = job.kill();
            panic!("the job still ran 60 s after SIGINT");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let o = job.wait_with_output().unwrap();
    let err = stderr(&o);
    assert!(!o.status.success(), "an interrupted job reported success: {err}");
    assert!(err.contains("gfmd-relax: interrupted"), "no rank saw the signal mid-run: {err}");
    let mut left: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["s.json", "s.npy"], "the job left files or folders: {err}");
}
