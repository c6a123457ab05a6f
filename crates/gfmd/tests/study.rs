//! The stability table at a reduced size (small enough to run with every test run), and the
//! error studies.

use gfmd::contact::Solver;
use gfmd::elastic::Kernel;
use gfmd::study::{discretisation, solver_convergence, stability};

#[test]
fn every_stability_case_passes_at_reduced_size() {
    let rows = stability(32, &Solver::ALL, Kernel::Continuum).unwrap();
    let failed: Vec<String> = rows.iter().filter(|r| !r.passed).map(|r| format!("{r:?}")).collect();
    assert!(failed.is_empty(), "failing cases:\n{}", failed.join("\n"));
    assert!(rows.len() > 60);
}

#[test]
fn errors_fall_as_the_tolerance_tightens() {
    let rows =
        solver_convergence(64, &[1e-3, 1e-6, 1e-9], &Solver::ALL, Kernel::Continuum).unwrap();
    for solver in ["gfmd", "fire", "cg", "bccg"] {
        let r: Vec<_> = rows.iter().filter(|r| r.solver == solver).collect();
        assert!(r[2].pressure_error < r[0].pressure_error, "{solver}");
        // At tolerance 1e-9 the pressure is within 1e-6 of the reference (conditioning of the
        // contact edge amplifies the residual by a few hundred at most; measured ~1e-8).
        assert!(r[2].pressure_error < 1e-6, "{solver}: {}", r[2].pressure_error);
    }
    let d = discretisation(128, 4.0, &[1, 2, 4], 1e-8, Kernel::Continuum).unwrap();
    assert_eq!(d[0].area_error, 0.0);
    assert!(d[2].seconds.is_finite() && d[2].area_error > 0.0);
}
