//! The manual against its data: every table in README.md and docs/ that is marked
//!
//! ```text
//! <!-- table: data/paper-scale/paper-check.csv columns=quantity,paper,ours filter=col=value -->
//! | … the table … |
//! <!-- end table -->
//! ```
//!
//! is the named CSV's rows (in file order, the columns given or all of them, the rows whose
//! `col` is `value` if a filter is given), cell for cell. `make docs` (this test with
//! `GFMD_UPDATE_DOCS=1`) rewrites the tables from their CSVs; otherwise a table that differs
//! fails the test. Relative links in the manual must name files that exist.

use std::path::{Path, PathBuf};

const OPEN: &str = "<!-- table: ";
const CLOSE: &str = "<!-- end table -->";

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

/// The manual's pages: README.md and every .md under docs/.
fn pages() -> Vec<PathBuf> {
    let mut pages = vec![repo().join("README.md")];
    if let Ok(dir) = std::fs::read_dir(repo().join("docs")) {
        let mut docs: Vec<PathBuf> = dir
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "md"))
            .collect();
        docs.sort();
        pages.extend(docs);
    }
    pages
}

/// What a marker asks for.
struct Spec {
    csv: String,
    columns: Option<Vec<String>>,
    filter: Option<(String, String)>,
    /// Numbers shown to this many significant digits (the CSV keeps every digit).
    digits: Option<usize>,
}

fn parse_marker(line: &str) -> Result<Spec, String> {
    let body = line
        .trim()
        .strip_prefix(OPEN)
        .and_then(|l| l.strip_suffix("-->"))
        .ok_or_else(|| format!("malformed marker: {line}"))?;
    let mut words = body.split_whitespace();
    let csv = words.next().ok_or_else(|| format!("marker without a file: {line}"))?.to_string();
    let mut spec = Spec { csv, columns: None, filter: None, digits: None };
    for w in words {
        if let Some(c) = w.strip_prefix("columns=") {
            spec.columns = Some(c.split(',').map(str::to_string).collect());
        } else if let Some(d) = w.strip_prefix("digits=") {
            let d: usize = d.parse().map_err(|_| format!("digits needs a count: {w}"))?;
            spec.digits = Some(d.clamp(1, 17));
        } else if let Some(f) = w.strip_prefix("filter=") {
            let (k, v) = f.split_once('=').ok_or_else(|| format!("filter needs COL=VALUE: {w}"))?;
            spec.filter = Some((k.to_string(), v.to_string()));
        } else {
            return Err(format!("unknown marker option {w:?} in: {line}"));
        }
    }
    Ok(spec)
}

fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// A number to `digits` significant digits (through `{:.*e}`: 0.0556519 becomes 0.0557 and
/// 76288 becomes 76300); other text as it is.
fn rounded(s: &str, digits: Option<usize>) -> String {
    match (digits, s.parse::<f64>()) {
        (Some(d), Ok(v)) if v.is_finite() && !s.is_empty() => {
            let r: f64 = format!("{v:.*e}", d - 1).parse().unwrap_or(v);
            r.to_string()
        }
        _ => s.to_string(),
    }
}

/// The markdown table a marker stands for, one line each.
fn table(spec: &Spec) -> Result<Vec<String>, String> {
    let path = repo().join(&spec.csv);
    let mut reader = csv::Reader::from_path(&path).map_err(|e| format!("{}: {e}", spec.csv))?;
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| format!("{}: {e}", spec.csv))?
        .iter()
        .map(str::to_string)
        .collect();
    let index = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| format!("{} has no column {name}", spec.csv))
    };
    let columns = spec.columns.clone().unwrap_or_else(|| header.clone());
    let picked = columns.iter().map(|c| index(c)).collect::<Result<Vec<_>, _>>()?;
    let filter = match &spec.filter {
        Some((k, v)) => Some((index(k)?, v.clone())),
        None => None,
    };
    let mut lines = vec![
        format!("| {} |", columns.iter().map(|c| cell(c)).collect::<Vec<_>>().join(" | ")),
        format!("|{}", "---|".repeat(columns.len())),
    ];
    for record in reader.records() {
        let record = record.map_err(|e| format!("{}: {e}", spec.csv))?;
        if filter.as_ref().is_some_and(|(k, v)| record.get(*k) != Some(v.as_str())) {
            continue;
        }
        let cells: Vec<String> = picked
            .iter()
            .map(|&i| cell(&rounded(record.get(i).unwrap_or(""), spec.digits)))
            .collect();
        lines.push(format!("| {} |", cells.join(" | ")));
    }
    Ok(lines)
}

/// The page with every marked table made from its CSV, and the markers that changed.
fn remade(text: &str) -> Result<(String, Vec<String>), String> {
    let mut out = Vec::new();
    let mut changed = Vec::new();
    let mut lines = text.lines();
    while let Some(line) = lines.next() {
        out.push(line.to_string());
        if !line.trim_start().starts_with(OPEN) {
            continue;
        }
        let spec = parse_marker(line)?;
        let mut old = Vec::new();
        loop {
            match lines.next() {
                Some(l) if l.trim() == CLOSE => break,
                Some(l) => old.push(l.to_string()),
                None => return Err(format!("no `{CLOSE}` after: {line}")),
            }
        }
        let new = table(&spec)?;
        if new != old {
            changed.push(line.trim().to_string());
        }
        out.extend(new);
        out.push(CLOSE.to_string());
    }
    let mut text = out.join("\n");
    text.push('\n');
    Ok((text, changed))
}

#[test]
fn docs_tables_match_their_csvs() {
    let update = std::env::var_os("GFMD_UPDATE_DOCS").is_some();
    let mut stale = Vec::new();
    for page in pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        let (new, changed) = remade(&text).unwrap_or_else(|e| panic!("{}: {e}", page.display()));
        if changed.is_empty() {
            continue;
        }
        if update {
            std::fs::write(&page, new).unwrap();
            eprintln!("{}: {} table(s) remade", page.display(), changed.len());
        } else {
            stale.extend(changed.into_iter().map(|c| format!("{}: {c}", page.display())));
        }
    }
    assert!(
        stale.is_empty(),
        "tables that differ from their CSVs (run `make docs`):\n{}",
        stale.join("\n")
    );
}

#[test]
fn a_table_marker_is_parsed_whole() {
    let spec = parse_marker("<!-- table: x.csv columns=a,b filter=solver=bccg -->").unwrap();
    assert_eq!(spec.csv, "x.csv");
    assert_eq!(spec.columns.unwrap(), ["a", "b"]);
    assert_eq!(spec.filter.unwrap(), ("solver".to_string(), "bccg".to_string()));
    assert!(parse_marker("<!-- table: x.csv rows=3 -->").is_err());
    assert_eq!(parse_marker("<!-- table: x.csv digits=3 -->").unwrap().digits, Some(3));
    assert_eq!(rounded("0.05565187335", Some(3)), "0.0557");
    assert_eq!(rounded("76288", Some(3)), "76300");
    assert_eq!(rounded("cluster", Some(3)), "cluster");
    assert_eq!(rounded("", Some(3)), "");
    let text = "a\n<!-- table: data/scales/none.csv -->\n| x |\n";
    assert!(remade(text).is_err(), "an unclosed marker is an error");
}

/// Relative links `[text](path)` in the manual name files or folders that exist.
#[test]
fn manual_links_resolve() {
    let mut broken = Vec::new();
    for page in pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        let dir = page.parent().unwrap();
        let mut rest = text.as_str();
        while let Some(i) = rest.find("](") {
            rest = &rest[i + 2..];
            let Some(end) = rest.find(')') else { break };
            let target = &rest[..end];
            rest = &rest[end..];
            let path = target.split('#').next().unwrap_or("");
            if path.is_empty() || path.contains("://") || path.starts_with("mailto:") {
                continue;
            }
            if !dir.join(path).exists() {
                broken.push(format!("{}: {target}", page.display()));
            }
        }
    }
    assert!(broken.is_empty(), "links to files that do not exist:\n{}", broken.join("\n"));
}
