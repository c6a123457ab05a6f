//! hk-label: Hoshen–Kopelman labelling of the contact clusters of a pressure field.

use clap::Parser;
use gfmd::clusters::RowLabeller;
use gfmd::field::{check_writable, open_field_rows, write_label_rows, FiniteCheck};
use serde_json::json;
use std::path::PathBuf;

/// Label the contact clusters: nodes with pressure above --threshold, joined to their four
/// nearest neighbours; on a periodic field (the sidecar's `periodic`, default) a cluster that
/// crosses an edge is one cluster. Writes uint32 labels, 0 = no contact, 1..K numbered in raster
/// order of each cluster's first node.
///
/// The field is read row by row, twice (provisional labels and their equivalences, then the
/// final labels, written as they are made): memory goes by the width of a row and the number of
/// clusters, not by the size of the field. Standard input, and a dtype other than little-endian
/// float64 in C order, are read whole first; labels for standard output or a pipe are held
/// until the end.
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
        use gfmd_cli::File::Field;
        gfmd_cli::check_outputs(&[Field(&a.pressure)], &[Field(&a.output)])?;
        if !a.threshold.is_finite() {
            return Err(gfmd::Error::input("--threshold must be finite"));
        }
        let mut field = open_field_rows(&a.pressure)?;
        let (nx, ny) = (field.rows.nx(), field.rows.ny());
        let periodic = field.meta.periodic && !a.open;
        // First pass: provisional labels, their equivalences, and the field's undefined values.
        let mut labeller = RowLabeller::new(nx, a.threshold, periodic);
        let mut finite = FiniteCheck::default();
        for y in 0..ny {
            let row = field.rows.next_row()?;
            finite.row(y, row);
            if !finite.found() {
                labeller.push_row(row)?;
            }
        }
        finite.result(&a.pressure)?;
        check_writable(&a.output)?;
        let numbering = labeller.finish();
        let k = numbering.count();
        let mut meta = field.meta.clone();
        meta.periodic = periodic;
        meta.record(
            "hk-label",
            json!({ "source": a.pressure.display().to_string(), "threshold": a.threshold, "periodic": periodic,
                    "clusters": k, "connectivity": 4 }),
        );
        // Second pass: the final labels, row by row into the output.
        field.rows.rewind()?;
        let mut relabel = numbering.relabel();
        write_label_rows(&a.output, &meta, (ny, nx), |out| {
            relabel.row(field.rows.next_row()?, out);
            Ok(())
        })?;
        if a.count && a.output.as_os_str() == "-" {
            eprintln!("{k}");
        } else if a.count {
            gfmd_cli::outln!("{k}");
        }
        Ok(())
    })
}
