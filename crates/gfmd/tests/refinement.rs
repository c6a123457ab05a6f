//! The convergence tables against values worked out by hand from synthetic runs.

use gfmd::refinement::{refinement_tables, RunDir, SmallP};
use std::path::{Path, PathBuf};

/// A run folder with the four tables `refinement_tables` reads. P(p) is the density
/// `density(p)` in 50 bins of 0.02 p_c; `hertz` is None for a fit with too few clusters (the
/// header only, as hertz-fraction --allow-too-few writes it).
fn run(
    root: &Path,
    name: &str,
    area: f64,
    clusters: f64,
    hertz: Option<f64>,
    density: fn(f64) -> f64,
) -> PathBuf {
    let dir = root.join(name);
    std::fs::create_dir_all(&dir).unwrap();
    let w = |f: &str, t: String| std::fs::write(dir.join(f), t).unwrap();
    w("summary.csv", format!("n,area_fraction,kappa\n64,{area},{}\n", 2.0 * area));
    w("totals.csv", format!("clusters,contacts_per_area\n{clusters},0.5\n"));
    let header = "estimator,a_star,hertz_fraction\n".to_string();
    w(
        "hertz.csv",
        match hertz {
            Some(h) => header + &format!("cluster,1.0,{h}\nbinned,2.0,{}\n", h / 2.0),
            None => header,
        },
    );
    let mut pd = String::from("p_lo,p_hi,p,count,density\n");
    for k in 0..50 {
        let (lo, hi) = (0.02 * k as f64, 0.02 * (k + 1) as f64);
        pd += &format!("{lo},{hi},{},1,{}\n", 0.5 * (lo + hi), density(0.5 * (lo + hi)));
    }
    w("pressure-dist-pc.csv", pd);
    dir
}

fn column(table: &str, name: &str) -> Vec<String> {
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no {name}"));
    lines.map(|l| l.split(',').nth(k).unwrap().to_string()).collect()
}

fn numbers(table: &str, name: &str) -> Vec<f64> {
    column(table, name).iter().map(|v| v.parse().unwrap()).collect()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

/// (q_a/q_s, seed, A/A0, clusters, Hertzian share, P(p)) of one synthetic run.
type Synthetic = (f64, &'static str, f64, f64, Option<f64>, fn(f64) -> f64);

#[test]
fn tables_of_a_refinement_study() {
    let root = std::env::temp_dir().join(format!("gfmd-refinement-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let linear: fn(f64) -> f64 = |p| 2.0 * p; // ∫₀¹ 2p dp = 1
    let flat: fn(f64) -> f64 = |_| 1.0;
    // (ratio, seed, A/A0, clusters, Hertzian share, P(p)); given out of order.
    let spec: [Synthetic; 6] = [
        (4.0, "1", 0.11, 2.0, Some(0.3), linear),
        (2.0, "1", 0.10, 1.0, Some(0.4), flat),
        (2.0, "2", 0.12, 1.001, None, flat),
        (4.0, "2", 0.13, 2.001, Some(0.2), linear),
        (8.0, "1", 0.111, 2.0005, Some(0.25), linear),
        (8.0, "2", 0.131, 2.0015, Some(0.15), linear),
    ];
    let runs: Vec<RunDir> = spec
        .iter()
        .map(|&(ratio, seed, a, c, h, d)| RunDir {
            ratio,
            seed: seed.into(),
            dir: run(&root, &format!("r{ratio}-s{seed}"), a, c, h, d),
        })
        .collect();
    let t = refinement_tables(&runs, SmallP { below: 0.1, fit_to: 0.2 }).unwrap();

    // Per seed, sorted by resolution then seed; the L1 distance from the flat P(p) to 2p is
    // Σ|2p_k − 1|·0.02 = 1/2 exactly over the midpoints, and 0 between equal tables.
    assert_eq!(column(&t.per_seed, "qa_over_qs"), ["2", "2", "4", "4", "8", "8"]);
    assert_eq!(column(&t.per_seed, "seed"), ["1", "2", "1", "2", "1", "2"]);
    let l1 = column(&t.per_seed, "l1_to_coarser");
    assert_eq!(&l1[..2], ["", ""]);
    assert!(close(l1[2].parse().unwrap(), 0.5) && close(l1[3].parse().unwrap(), 0.5), "{l1:?}");
    assert_eq!(&l1[4..], ["0", "0"]);
    // The small-p end of P = 2p: first bin 2·0.01, share below 0.1 p_c = 0.1² = 0.01, and the
    // line through the bins below 0.2 p_c is P(0) = 0, slope 2.
    let first = numbers(&t.per_seed, "p_density_first_bin");
    assert!(close(first[2], 0.02) && close(first[0], 1.0));
    assert!(close(numbers(&t.per_seed, "area_share_below")[2], 0.01));
    assert!(numbers(&t.per_seed, "p_density_at_zero")[2].abs() < 1e-12);
    assert!(close(numbers(&t.per_seed, "p_density_slope")[2], 2.0));
    // The run that fitted no Hertzian share leaves its cells empty.
    assert_eq!(column(&t.per_seed, "hertz_fraction_cluster")[1], "");
    assert_eq!(column(&t.per_seed, "hertz_fraction_binned")[1], "");

    // Over the seeds: mean 0.11 of 0.10 and 0.12, standard error 0.01, 95 % half-width
    // t(1) · 0.01 = 0.12706; one seed's Hertzian share is a mean without an interval.
    assert_eq!(column(&t.ensemble, "seeds"), ["2", "2", "2"]);
    let mean = numbers(&t.ensemble, "area_fraction");
    let se = numbers(&t.ensemble, "area_fraction_se");
    let hi = numbers(&t.ensemble, "area_fraction_ci_high");
    assert!(close(mean[0], 0.11) && close(se[0], 0.01) && close(hi[0], 0.11 + 0.12706));
    assert!(close(numbers(&t.ensemble, "kappa")[0], 0.22));
    assert_eq!(column(&t.ensemble, "hertz_fraction_cluster")[0], "0.4");
    assert_eq!(column(&t.ensemble, "hertz_fraction_cluster_ci_low")[0], "");

    // Settled, on the changes of each seed's own surface: A/A0 changes by 0.01 and 0.001
    // against half-widths of 0.127, so from the coarsest resolution on; the clusters jump by 1
    // from 2 to 4 (half-width 0.0064), then move by 0.0005 (half-width 0.0064), so from 4; the
    // Hertzian share is paired on seed 1 alone from 2 to 4 (0.4 → 0.3, against 0.64 at 4), then
    // moves by 0.05 on both seeds: from 2; P(p) in the first bin jumps from 1 to 0.02, then
    // does not move (a zero change against a zero interval counts as settled): from 4.
    let settled = &t.settled;
    let row =
        |q: &str| settled.lines().find(|l| l.starts_with(&format!("{q},"))).unwrap().to_string();
    assert!(row("area_fraction").starts_with("area_fraction,2,"), "{settled}");
    assert!(row("clusters").starts_with("clusters,4,"), "{settled}");
    assert!(row("area_fraction").ends_with(",0.0010000000000000009,2,0.12706,3"), "{settled}");
    assert!(!settled.contains("l1_to_coarser"), "{settled}");
    // Every estimator of hertz-fraction is a column, even one no run names.
    assert_eq!(column(&t.per_seed, "hertz_fraction_split"), ["", "", "", "", "", ""]);
    assert_eq!(column(&t.ensemble, "hertz_fraction_cluster_seeds"), ["1", "2", "2"]);
    assert!(row("hertz_fraction_cluster").starts_with("hertz_fraction_cluster,2,"), "{settled}");
    assert!(row("p_density_first_bin").starts_with("p_density_first_bin,4,"), "{settled}");

    // P(p) per resolution: 50 bins each, the mean over both seeds.
    assert_eq!(t.pressure_dist.lines().count(), 1 + 3 * 50);
    assert!(t.pressure_dist.lines().nth(1).unwrap().starts_with("2,0,0.02,0.01,1,0,2"));

    // Bins that differ between two resolutions of one seed are refused.
    let odd = run(&root, "odd", 0.1, 1.0, None, flat);
    let text = std::fs::read_to_string(odd.join("pressure-dist-pc.csv")).unwrap();
    std::fs::write(odd.join("pressure-dist-pc.csv"), text.replace("0.02,0.04,", "0.02,0.05,"))
        .unwrap();
    let mut bad = runs.clone();
    bad.push(RunDir { ratio: 16.0, seed: "1".into(), dir: odd });
    let err = refinement_tables(&bad, SmallP { below: 0.1, fit_to: 0.2 }).err().unwrap();
    assert!(err.to_string().contains("other bins"), "{err}");
    // A run given twice, a pressure off the bin edges, a missing column, a table of two rows
    // where one run has one, and a header-only P(p) (a run without contact: no distance).
    let mut twice = runs.clone();
    twice.push(runs[0].clone());
    let err = refinement_tables(&twice, SmallP { below: 0.1, fit_to: 0.2 }).err().unwrap();
    assert!(err.to_string().contains("given twice"), "{err}");
    let err = refinement_tables(&runs, SmallP { below: 0.11, fit_to: 0.2 }).err().unwrap();
    assert!(err.to_string().contains("not an edge"), "{err}");
    let broken = run(&root, "broken", 0.1, 1.0, None, flat);
    std::fs::write(broken.join("summary.csv"), "n,area_fraction\n64,0.1\n").unwrap();
    let one = |dir: PathBuf| vec![RunDir { ratio: 2.0, seed: "1".into(), dir }];
    let err = refinement_tables(&one(broken.clone()), SmallP { below: 0.1, fit_to: 0.2 });
    assert!(err.err().unwrap().to_string().contains("no column kappa"));
    std::fs::write(broken.join("summary.csv"), "n,area_fraction,kappa\n64,0.1,1\n64,0.2,1\n")
        .unwrap();
    let err = refinement_tables(&one(broken.clone()), SmallP { below: 0.1, fit_to: 0.2 });
    assert!(err.err().unwrap().to_string().contains("2 rows"));
    let empty = run(&root, "empty", 0.0, 0.0, None, flat);
    std::fs::write(empty.join("pressure-dist-pc.csv"), "p_lo,p_hi,p,count,density\n").unwrap();
    let mut no_contact = runs.clone();
    no_contact.push(RunDir { ratio: 16.0, seed: "1".into(), dir: empty });
    let t = refinement_tables(&no_contact, SmallP { below: 0.1, fit_to: 0.2 }).unwrap();
    let last = t.per_seed.lines().last().unwrap().to_string();
    assert!(last.starts_with("16,1,") && last.ends_with(",,,,,"), "{last}");
    let _ = std::fs::remove_dir_all(&root);
}

/// A finer resolution solved for one seed is judged against the spread over the three seeds of
/// the coarser one: seeds 0.10, 0.12, 0.14 have a 95 % half-width of t(2)·0.02/√3 = 0.04968,
/// and seed 1's change of 0.1 exceeds it.
#[test]
fn a_refinement_with_fewer_seeds_is_judged_against_the_wider_ensemble() {
    let root = std::env::temp_dir().join(format!("gfmd-refinement-few-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let flat: fn(f64) -> f64 = |_| 1.0;
    let mut runs = Vec::new();
    for (ratio, seed, area) in
        [(2.0, "1", 0.10), (2.0, "2", 0.12), (2.0, "3", 0.14), (4.0, "1", 0.20)]
    {
        let dir = run(&root, &format!("r{ratio}-s{seed}"), area, 5.0, None, flat);
        runs.push(RunDir { ratio, seed: seed.into(), dir });
    }
    let t = refinement_tables(&runs, SmallP { below: 0.1, fit_to: 0.2 }).unwrap();
    let row = t.settled.lines().find(|l| l.starts_with("area_fraction,")).unwrap().to_string();
    let cells: Vec<&str> = row.split(',').collect();
    assert_eq!(cells[1], "", "{row}");
    assert!(close(cells[2].parse().unwrap(), 0.1) && cells[3] == "1", "{row}");
    assert!((cells[4].parse::<f64>().unwrap() - 4.303 * 0.02 / 3f64.sqrt()).abs() < 1e-12, "{row}");
    let _ = std::fs::remove_dir_all(&root);
}
