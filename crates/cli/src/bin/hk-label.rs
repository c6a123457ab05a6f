//! hk-label: Hoshen–Kopelman labelling of the contact clusters of a pressure field.

use clap::Parser;
use gfmd::clusters::hoshen_kopelman;
use gfmd::field::{check_writable, read_field, write_labels};
use serde_json::json;
use std::path::PathBuf;

/// Label the contact clusters: nodes with pressure above --threshold, joined to their four
/// nearest neighbours; on a periodic field (the sidecar's `periodic`, default) a cluster that
/// crosses an edge is one cluster. Writes uint32 labels, 0 = no contact, 1..K numbered in raster
/// order of each cluster's first node.
#[derive(Parser)]
#[command(name = "hk-label", version)]
struct Args {
    /// Pressure field (.npy); '-' reads standard input.
    pressure: PathBuf,
    /// Output labels (.npy, uint32).
    #[arg(short, long)]
    output: PathBuf,
    /// A node is in contact where its pressure exceeds this.
    #[arg(long, default_value_t = 0.0)]
    threshold: f64,
    /// Do not join clusters across the edges (non-periodic fields).
    #[arg(long)]
    open: bool,
    /// Print the number of clusters on standard output (on standard error when the labels go to
    /// standard output).
    #[arg(long)]
    count: bool,
}

fn main() -> std::process::ExitCode {
    gfmd_cli::run("hk-label", || {
        let a = gfmd_cli::parse::<Args>();
        if !a.threshold.is_finite() {
            return Err(gfmd::Error::input("--threshold must be finite"));
        }
        let field = read_field(&a.pressure)?;
        field.require_finite(&a.pressure)?;
        check_writable(&a.output)?;
        let periodic = field.meta.periodic && !a.open;
        let values = field.data.as_slice().unwrap_or(&[]);
        let (labels, k) =
            hoshen_kopelman(values, field.grid().with_periodic(periodic), a.threshold);
        if k > u32::MAX as usize {
            return Err(gfmd::Error::Failed("more clusters than uint32 labels can number".into()));
        }
        let mut meta = field.meta.clone();
        meta.periodic = periodic;
        meta.record(
            "hk-label",
            json!({ "source": a.pressure.display().to_string(), "threshold": a.threshold, "periodic": periodic,
                    "clusters": k, "connectivity": 4 }),
        );
        let arr = ndarray::Array2::from_shape_vec((field.ny(), field.nx()), labels)
            .map_err(|e| gfmd::Error::Failed(e.to_string()))?;
        write_labels(&a.output, &arr, &meta)?;
        if a.count && a.output.as_os_str() == "-" {
            eprintln!("{k}");
        } else if a.count {
            gfmd_cli::outln!("{k}");
        }
        Ok(())
    })
}
