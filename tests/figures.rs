//! What a reader of the figures is told, read back from plot-figure's SVG and from the
//! Makefile's figure recipes: bars over their letters, named legend entries, guides through
//! the points they guide, single-seed points marked, error bars and axes that say what they are.

mod common;

use common::{run, temp_folder, tool};
use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    temp_folder("figures", name)
}

/// One element of an SVG: a text (its x, y, font size in pixels, whether it reads upwards, and
/// its content), a polyline (its points and stroke colour), a circle (centre), a rectangle.
#[derive(Debug)]
enum El {
    Text { x: f64, y: f64, size: f64, up: bool, text: String },
    Line { points: Vec<(f64, f64)>, stroke: String },
    Circle { x: f64, y: f64 },
    Rect { w: f64, h: f64, stroke: Option<String> },
}

fn attr(tag: &str, name: &str) -> Option<String> {
    let at = tag.find(&format!(" {name}=\""))? + name.len() + 3;
    Some(tag[at..].split('"').next()?.to_string())
}

/// Text as written, from the SVG's escaped form.
fn unescape(s: &str) -> String {
    s.replace("&apos;", "'")
        .replace("&quot;", "\"")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&")
}

fn num(tag: &str, name: &str) -> f64 {
    attr(tag, name).and_then(|v| v.parse().ok()).unwrap_or(f64::NAN)
}

/// The elements of plotters' SVG in drawing order.
fn elements(svg: &str) -> Vec<El> {
    let mut out = Vec::new();
    for piece in svg.split('<').skip(1) {
        let (tag, rest) = piece.split_once('>').unwrap_or((piece, ""));
        if tag.starts_with("text ") {
            out.push(El::Text {
                x: num(tag, "x"),
                y: num(tag, "y"),
                // plotters writes the size in points, 1/1.24 of the pixel size it was given.
                size: num(tag, "font-size") * 1.24,
                up: attr(tag, "transform").is_some_and(|t| t.starts_with("rotate(270")),
                text: unescape(rest.trim()),
            });
        } else if tag.starts_with("polyline ") {
            let points = attr(tag, "points")
                .unwrap_or_default()
                .split_whitespace()
                .filter_map(|p| p.split_once(','))
                .map(|(x, y)| (x.parse().unwrap(), y.parse().unwrap()))
                .collect();
            out.push(El::Line { points, stroke: attr(tag, "stroke").unwrap_or_default() });
        } else if tag.starts_with("circle ") {
            out.push(El::Circle { x: num(tag, "cx"), y: num(tag, "cy") });
        } else if tag.starts_with("rect ") {
            let stroke = attr(tag, "stroke").filter(|s| s != "none");
            out.push(El::Rect { w: num(tag, "width"), h: num(tag, "height"), stroke });
        }
    }
    out
}

fn texts(els: &[El]) -> Vec<String> {
    els.iter()
        .filter_map(|e| match e {
            El::Text { text, .. } => Some(text.clone()),
            _ => None,
        })
        .collect()
}

fn plot(args: &[&str], prefix: &Path) -> Vec<El> {
    let o = run(tool("plot-figure").arg("lines").args(args).arg("-o").arg(prefix));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    elements(&std::fs::read_to_string(prefix.with_extension("svg")).unwrap())
}

/// p̄ in the title, the x axis' name and the (upright) y axis' name: the macron is not left
/// in the text for the renderer to misplace; the p is drawn on its own and a bar right above
/// it spans most of its width, across for the title and the x axis, upwards for the y axis.
#[test]
fn the_bar_of_p_bar_is_drawn_over_the_p() {
    let d = tmp("bar");
    let t = d.join("t.csv");
    std::fs::write(&t, "x,y\n1,2\n2,3\n").unwrap();
    let els = plot(
        &[
            "--input",
            &format!("a={}", t.display()),
            "--x",
            "x",
            "--y",
            "y",
            "--title",
            "load p\u{304} = 0.002",
            "--x-label",
            "p\u{304} (lattice units)",
            "--y-label",
            "\u{3ba} at p\u{304}",
        ],
        &d.join("f"),
    );
    assert!(texts(&els).iter().all(|t| !t.contains('\u{304}')), "{:?}", texts(&els));
    let mut bars = (0, 0);
    for w in els.windows(2) {
        let (El::Text { x, y, size, up, text }, El::Line { points, stroke }) = (&w[0], &w[1])
        else {
            continue;
        };
        if text != "p" {
            continue;
        }
        assert_eq!((points.len(), stroke.as_str()), (2, "#000000"), "{points:?}");
        let [(x1, y1), (x2, y2)] = [points[0], points[1]];
        if *up {
            // Reading upwards the p runs from y to y − its width; above it is left of x.
            assert_eq!(x1, x2);
            assert!(x1 < *x && x1 > x - 0.3 * size, "bar at x {x1}, p at {x}");
            assert!(y1 <= *y && y2 < y1 && y2 >= y - 0.7 * size, "bar {y1}..{y2}, p at {y}");
            bars.1 += 1;
        } else {
            assert_eq!(y1, y2);
            assert!(x1 >= *x && x2 > x1 && x2 <= x + 0.7 * size, "bar {x1}..{x2}, p at {x}");
            assert!(y1 < *y && y1 > y - 0.3 * size, "bar at y {y1}, p at {y}");
            bars.0 += 1;
        }
    }
    assert_eq!(bars, (2, 1), "bars across (title, x axis) and upwards (y axis)");
}

/// A straight line through the points (x, y) of these polylines, in pixels, at `x`.
fn line_at(lines: &[&Vec<(f64, f64)>], x: f64) -> f64 {
    let p: Vec<(f64, f64)> = lines.iter().flat_map(|l| l.iter().copied()).collect();
    let n = p.len() as f64;
    let (mx, my) = (p.iter().map(|q| q.0).sum::<f64>() / n, p.iter().map(|q| q.1).sum::<f64>() / n);
    let sxy: f64 = p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    let sxx: f64 = p.iter().map(|q| (q.0 - mx).powi(2)).sum();
    my + sxy / sxx * (x - mx)
}

/// Fig. 2's guides: the solid linear one passes through the largest clusters, the dashed
/// Hertzian one through the smallest; the legend names both and shows each in its own line
/// (one sample line for the solid, two dashes for the dashed), and names the error bars.
#[test]
fn guides_pass_through_the_points_they_guide_in_the_legends_style() {
    let d = tmp("guides");
    let t = d.join("t.csv");
    // y = x^1.5 below x = 1, y = x above: the Hertzian and the linear branch.
    let mut csv = String::from("x,y,y_se\n");
    for i in 0..40 {
        let x = 10f64.powf(-2.0 + 4.0 * i as f64 / 39.0);
        let y = if x < 1.0 { x.powf(1.5) } else { x };
        csv += &format!("{x},{y},{}\n", 0.05 * y);
    }
    std::fs::write(&t, csv).unwrap();
    let els = plot(
        &[
            "--input",
            &format!("clusters={}", t.display()),
            "--x",
            "x",
            "--y",
            "y",
            "--err",
            "y=y_se",
            "--err-label",
            "± 1 s.e. of the group's mean",
            "--log-x",
            "--log-y",
            "--slope",
            "1@high",
            "--slope-style",
            "solid",
            "--slope-label",
            "linear L_c ∼ A_c",
            "--slope",
            "1.5@low",
            "--slope-style",
            "dashed",
            "--slope-label",
            "Hertzian L_c ∼ A_c^(3/2)",
        ],
        &d.join("f"),
    );
    let text = texts(&els);
    for want in
        ["clusters", "linear L_c ∼ A_c", "Hertzian L_c ∼ A_c^(3/2)", "± 1 s.e. of the group's mean"]
    {
        assert!(text.iter().any(|t| t == want), "no legend entry '{want}': {text:?}");
    }
    let lines = |colour: &str| -> Vec<&Vec<(f64, f64)>> {
        els.iter()
            .filter_map(|e| match e {
                El::Line { points, stroke } if stroke == colour => Some(points),
                _ => None,
            })
            .collect()
    };
    // The first guide is black, the second grey; each is one polyline on the panel (solid)
    // or many dashes, and one sample line or two dashes in the legend (the last drawn).
    let (solid, dashed) = (lines("#000000"), lines("#5A5A5A"));
    let guide: Vec<_> = solid.iter().copied().filter(|l| l.len() > 2).collect();
    assert_eq!(guide.len(), 1, "one solid polyline");
    // Dashes of 8 pixels (a dash bends where it crosses a sample of the line: three points).
    let length = |l: &Vec<(f64, f64)>| {
        l.windows(2).map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1)).sum::<f64>()
    };
    assert!(dashed.len() > 10, "{} dashes", dashed.len());
    assert!(dashed.iter().all(|l| l.len() <= 3 && length(l) < 9.5), "{dashed:?}");
    let (a, b) = (dashed[dashed.len() - 2], dashed[dashed.len() - 1]);
    assert!(a[1].0 < b[0].0 && (a[1].0 - a[0].0 - 8.0).abs() < 0.5, "legend dashes {a:?} {b:?}");
    // Through the rightmost (largest) and the lowest (smallest) marker, within 2 pixels.
    let circles: Vec<(f64, f64)> = els
        .iter()
        .filter_map(|e| match e {
            El::Circle { x, y } => Some((*x, *y)),
            _ => None,
        })
        .collect();
    let right = circles.iter().copied().max_by(|p, q| p.0.total_cmp(&q.0)).unwrap();
    let low = circles.iter().copied().max_by(|p, q| p.1.total_cmp(&q.1)).unwrap();
    assert!((line_at(&guide, right.0) - right.1).abs() < 2.0, "linear guide misses {right:?}");
    let panel_dashes = &dashed[..dashed.len() - 2];
    assert!((line_at(panel_dashes, low.0) - low.1).abs() < 2.0, "Hertzian guide misses {low:?}");
}

/// plot-figure's elements for a named series of three points, the last a mean over one seed,
/// with error bars, beside an unnamed series of one point; drawn into `d` as f.svg and f.csv.
fn seeds_plot(d: &Path) -> Vec<El> {
    let (t, u) = (d.join("t.csv"), d.join("u.csv"));
    std::fs::write(&t, "x,seeds,a,a_se,a_seeds\n2,8,1.0,0.1,8\n4,8,0.8,0.1,8\n8,1,0.7,,1\n")
        .unwrap();
    std::fs::write(&u, "x,a\n2,0.5\n").unwrap();
    plot(
        &[
            "--input",
            &format!("GFMD, H = 0.3={}", t.display()),
            "--input",
            &format!("={}", u.display()),
            "--x",
            "x",
            "--y",
            "a",
            "--err",
            "a=a_se",
            "--err-label",
            "± 1 s.e. over the seeds",
            "--log-x",
        ],
        &d.join("f"),
    )
}

/// A point that is a mean over one seed (its quantity's own `Y_seeds`, else `seeds`) is a
/// hollow square with a legend entry saying so; the others stay filled circles; the plotted
/// data carries the per-quantity count.
#[test]
fn single_seed_points_are_marked() {
    let d = tmp("seeds");
    let els = seeds_plot(&d);
    let text = texts(&els);
    assert_eq!(text.iter().filter(|t| *t == "1 seed (no error bar)").count(), 1, "{text:?}");
    // The hollow square: a white one under a coloured outline, 10 pixels a side, on the
    // panel and one black outline in the legend.
    let squares = els
        .iter()
        .filter(|e| matches!(e, El::Rect { w, h, stroke: Some(_) } if *w == 10.0 && *h == 10.0))
        .count();
    assert_eq!(squares, 2, "one marked point and its legend sample");
    let data = std::fs::read_to_string(d.join("f.csv")).unwrap();
    assert!(data.starts_with("series,kind,x,a,a_err,a_seeds,seeds\n"), "{data}");
    assert!(data.contains("\"GFMD, H = 0.3\",points,8e0,7e-1,,1,1\n"), "{data}");
}

/// A series without a name has no legend entry: the legend names the named series and the
/// error bars once each, and only they have a sample circle.
#[test]
fn unnamed_series_have_no_legend_entry() {
    let els = seeds_plot(&tmp("unnamed"));
    let text = texts(&els);
    for want in ["GFMD, H = 0.3", "± 1 s.e. over the seeds"] {
        assert_eq!(text.iter().filter(|t| *t == want).count(), 1, "'{want}': {text:?}");
    }
    let circles = els.iter().filter(|e| matches!(e, El::Circle { .. })).count();
    // Three filled points (two of the first series, one of the second) and two legend samples
    // (the first series, the error bar); the unnamed series has none.
    assert_eq!(circles, 5);
}

/// The Makefile's figure recipes at the tiny scale, as `make -n` prints them: every
/// plot-figure command.
fn figure_commands() -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let d = tmp("make");
    let o = Command::new("make")
        .current_dir(&root)
        .args(["-n", "SCALE=tiny", "SEEDS=1 2"])
        .arg(format!("FIG={}", d.join("fig").display()))
        .arg(format!("BUILD={}", d.join("build").display()))
        .args(["BIN=bin", "figures", "convergence", "decades"])
        .output()
        .expect("make runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // A recipe's lines continued with a backslash are one command.
    String::from_utf8_lossy(&o.stdout)
        .replace("\\\n", " ")
        .lines()
        .flat_map(|l| l.split(" && "))
        .map(str::trim)
        .filter(|c| c.starts_with("bin/plot-figure lines"))
        .map(String::from)
        .collect()
}

/// The value of every `--flag "VALUE"` in a command.
fn values(cmd: &str, flag: &str) -> Vec<String> {
    cmd.split(&format!("{flag} \""))
        .skip(1)
        .filter_map(|rest| rest.split('"').next().map(String::from))
        .collect()
}

/// The figure recipes' commands, read once for the tests below.
fn recipes() -> &'static [String] {
    static COMMANDS: std::sync::OnceLock<Vec<String>> = std::sync::OnceLock::new();
    COMMANDS.get_or_init(|| {
        let cmds = figure_commands();
        assert!(cmds.len() >= 18, "{cmds:?}");
        cmds
    })
}

/// The axis labels of a figure command.
fn labels(cmd: &str) -> Vec<String> {
    [values(cmd, "--x-label"), values(cmd, "--y-label")].concat()
}

/// Every pressure axis states its unit: lattice units, or units of p_c.
#[test]
fn every_pressure_axis_states_its_unit() {
    for l in recipes().iter().flat_map(|c| labels(c)) {
        if l.starts_with("p ") || l.starts_with("p\u{304} (") {
            assert!(l.contains("lattice units") || l.contains("p_c"), "no unit: {l}");
        }
    }
}

/// Every distribution is labelled as a density per unit of its variable.
#[test]
fn every_distribution_axis_is_a_density() {
    for l in recipes().iter().flat_map(|c| labels(c)) {
        if l.starts_with("P(") {
            assert!(l.contains("per unit"), "not said to be a density: {l}");
        }
    }
}

/// Every figure with error bars says what they are, in an --err-label or its title.
#[test]
fn every_error_bar_says_what_it_is() {
    for c in recipes() {
        let titles = values(c, "--title");
        let said =
            !values(c, "--err-label").is_empty() || titles.iter().any(|t| t.contains("± s.e."));
        assert!(!c.contains("--err ") || said, "error bars unexplained: {c}");
    }
}

/// Series grouped by q_a/q_s are labelled with it as written.
#[test]
fn groups_by_the_discretisation_ratio_read_q_a_over_q_s() {
    for c in recipes() {
        if c.contains("--group qa_over_qs") {
            assert!(c.contains("--group-label q_a/q_s"), "{c}");
        }
    }
}

/// Fig. 11's series are named.
#[test]
fn fig11_names_its_series() {
    let fig11: Vec<&String> =
        recipes().iter().filter(|c| c.contains("-o ") && c.contains("/fig11 ")).collect();
    assert!(!fig11.is_empty(), "no recipe draws fig11");
    for c in fig11 {
        assert!(values(c, "--input").iter().all(|i| !i.starts_with('=')), "{c}");
    }
}

/// --group-label names a group's column as a reader writes it: "q_a/q_s = 2", not
/// "qa_over_qs=2"; without it the column's name stays.
#[test]
fn a_group_label_names_the_column_as_written() {
    let d = tmp("group");
    let t = d.join("t.csv");
    std::fs::write(&t, "qa_over_qs,p,density\n2,0.1,1\n2,0.3,2\n4,0.1,1.5\n").unwrap();
    let input = format!("={}", t.display());
    let base = ["--input", &input, "--group", "qa_over_qs", "--x", "p", "--y", "density"];
    let named = texts(&plot(&[&base[..], &["--group-label", "q_a/q_s"]].concat(), &d.join("f")));
    assert!(named.iter().any(|t| t == "q_a/q_s = 2") && named.iter().any(|t| t == "q_a/q_s = 4"));
    let plain = texts(&plot(&base, &d.join("g")));
    assert!(plain.iter().any(|t| t == "qa_over_qs=2"), "{plain:?}");
}
