//! The 2×2 dashboard, the solve-latency histogram, the task-space figure and a log–log
//! scaling chart, as PNG or SVG (by file extension).
//!
//! Every function refuses a file name ending neither in `.png` nor `.svg` (any case) before
//! drawing, and reports a drawing or writing failure, as [`ReportError::Plot`] naming the file;
//! missing parent folders are created. A run's lines are decimated to about one point per
//! pixel column (min and max per bucket of cycles), so drawing is O(cycles) and the line data
//! in an SVG does not grow with the run (the dashboard's markers of non-optimal cycles do).
//!
//! Each figure is drawn once with plotters' SVG backend; a `.png` is that SVG rasterised by
//! resvg. Text uses DejaVu Sans embedded in the binary (for plotters' layout metrics and for
//! resvg's rendering), so PNGs have labels on a machine without any system font.

use std::path::{Path, PathBuf};
use std::sync::Once;

use mpc_diagnostics::DiagnosticsLayout;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::ReportError;
use crate::metrics::{percentile, PositionIndices};
use crate::run::RunData;

mod style;
mod task;
use style::{color, darker, line_key, title_font, ALERT, FONT};
pub use task::{task_plot, write_task_plots};

/// What the plots show and how they are labelled.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotOptions {
    /// Which state indices are positions (default: even indices).
    pub positions: PositionIndices,
    /// Names of the positions, in the order of `positions` (default `joint1`, `joint2`, …).
    pub position_names: Vec<String>,
    /// Unit of the positions (default `rad`).
    pub position_unit: String,
    /// Names of the inputs (default `u1`, `u2`, …).
    pub input_names: Vec<String>,
    /// Unit of the inputs (default `N·m`).
    pub input_unit: String,
    /// Input limits `(lower, upper)`, one per input, drawn as dashed lines; empty: none drawn.
    pub input_limits: Vec<(f64, f64)>,
    /// Title above the dashboard (default: the run's name).
    pub title: Option<String>,
    /// Dashboard size in pixels (default 1600 × 1000).
    pub dashboard_size: (u32, u32),
    /// Histogram size in pixels (default 1000 × 600).
    pub histogram_size: (u32, u32),
}

impl Default for PlotOptions {
    fn default() -> Self {
        Self {
            positions: PositionIndices::Even,
            position_names: Vec::new(),
            position_unit: "rad".to_string(),
            input_names: Vec::new(),
            input_unit: "N·m".to_string(),
            input_limits: Vec::new(),
            title: None,
            dashboard_size: (1600, 1000),
            histogram_size: (1000, 600),
        }
    }
}

fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The embedded fonts are valid TrueType files; a failure would only mean no text.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
        let _ = plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold());
    });
}

/// Keeps at most ~`2·buckets` points: per bucket of consecutive samples its min and max, in
/// time order, so spikes stay visible while SVGs stay small.
fn decimate(t: &[f64], y: &[f64], buckets: usize) -> Vec<(f64, f64)> {
    let n = t.len().min(y.len());
    if n <= 2 * buckets {
        return t.iter().copied().zip(y.iter().copied()).take(n).collect();
    }
    let per = n.div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    for start in (0..n).step_by(per) {
        let end = (start + per).min(n);
        let (mut lo, mut hi) = (start, start);
        for k in start..end {
            if y[k] < y[lo] {
                lo = k;
            }
            if y[k] > y[hi] {
                hi = k;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push((t[a], y[a]));
        if b != a {
            out.push((t[b], y[b]));
        }
    }
    out
}

/// Range covering all values with a 5 % margin (a flat series gets a unit-wide range).
fn padded_range<'a>(values: impl IntoIterator<Item = &'a f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .into_iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(*v), hi.max(*v))
        });
    if !lo.is_finite() || !hi.is_finite() {
        return 0.0..1.0;
    }
    let span = hi - lo;
    let pad = if span > 0.0 {
        0.05 * span
    } else {
        0.5 * lo.abs().max(1e-3)
    };
    (lo - pad)..(hi + pad)
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

struct Series {
    label: String,
    color: RGBColor,
    points: Vec<(f64, f64)>,
    dashed: bool,
}

#[allow(clippy::too_many_arguments)]
fn line_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
    y_desc: &str,
    x_range: std::ops::Range<f64>,
    series: &[Series],
    hlines: &[(f64, RGBColor, Option<String>)],
    legend_pos: SeriesLabelPosition,
) -> DrawResult<DB> {
    let y_range = padded_range(
        series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| &p.1))
            .chain(hlines.iter().map(|h| &h.0)),
    );
    let mut chart = ChartBuilder::on(area)
        .caption(caption, title_font(22))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(80)
        .build_cartesian_2d(x_range.clone(), y_range)?;
    style::mesh(&mut chart.configure_mesh())
        .x_desc("time [s]")
        .y_desc(y_desc)
        .draw()?;
    for (y, c, label) in hlines {
        let style = ShapeStyle::from(c).stroke_width(2);
        let pts = vec![(x_range.start, *y), (x_range.end, *y)];
        let drawn = chart.draw_series(DashedLineSeries::new(pts, 10, 6, style))?;
        if let Some(label) = label {
            drawn.label(label.clone()).legend(line_key(style));
        }
    }
    for s in series {
        let style = ShapeStyle::from(&s.color).stroke_width(2);
        let drawn = if s.dashed {
            chart.draw_series(DashedLineSeries::new(s.points.clone(), 8, 5, style))?
        } else {
            chart.draw_series(LineSeries::new(s.points.clone(), style))?
        };
        drawn.label(s.label.clone()).legend(line_key(style));
    }
    style::legend(&mut chart.configure_series_labels(), legend_pos).draw()?;
    Ok(())
}

fn solver_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    run: &RunData,
    x_range: std::ops::Range<f64>,
    buckets: usize,
) -> DrawResult<DB> {
    let t = run.times_s();
    let solve: Vec<f64> = run.column(DiagnosticsLayout::SOLVE_TIME_US).collect();
    let iters: Vec<f64> = run.column(DiagnosticsLayout::ITERATIONS).collect();
    let solved: Vec<f64> = run.column(DiagnosticsLayout::SOLVED).collect();
    let y_max = solve.iter().copied().fold(0.0f64, f64::max).max(1.0) * 1.08;
    let it_max = iters.iter().copied().fold(0.0f64, f64::max).max(1.0) * 1.08;
    let mut chart = ChartBuilder::on(area)
        .caption("Solver", title_font(22))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(80)
        .right_y_label_area_size(70)
        .build_cartesian_2d(x_range.clone(), 0.0..y_max)?
        .set_secondary_coord(x_range, 0.0..it_max);
    style::mesh(&mut chart.configure_mesh())
        .x_desc("time [s]")
        .y_desc("solve time [µs]")
        .draw()?;
    chart
        .configure_secondary_axes()
        .y_desc("iterations")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .draw()?;
    let it_style = ShapeStyle::from(&color(1).mix(0.8)).stroke_width(1);
    chart
        .draw_secondary_series(LineSeries::new(decimate(t, &iters, buckets), it_style))?
        .label("iterations (right axis)")
        .legend(line_key(it_style));
    let st_style = ShapeStyle::from(&color(0)).stroke_width(2);
    chart
        .draw_series(LineSeries::new(decimate(t, &solve, buckets), st_style))?
        .label("solve time")
        .legend(line_key(st_style));
    let failed: Vec<(f64, f64)> = (0..run.cycles())
        .filter(|&k| solved[k] != 1.0)
        .map(|k| (t[k], solve[k]))
        .collect();
    if !failed.is_empty() {
        let n = failed.len();
        chart
            .draw_series(
                failed
                    .into_iter()
                    .map(|p| Cross::new(p, 5, ShapeStyle::from(&ALERT).stroke_width(2))),
            )?
            .label(format!("not optimal ({n} cycles)"))
            .legend(|(x, y)| Cross::new((x + 12, y), 5, ShapeStyle::from(&ALERT).stroke_width(2)));
    }
    style::legend(
        &mut chart.configure_series_labels(),
        SeriesLabelPosition::UpperRight,
    )
    .draw()?;
    Ok(())
}

fn names(given: &[String], n: usize, prefix: &str) -> Vec<String> {
    (0..n)
        .map(|i| {
            given
                .get(i)
                .cloned()
                .unwrap_or_else(|| format!("{prefix}{}", i + 1))
        })
        .collect()
}

/// The dashboard's position panels: per joint, state and (dashed) reference, and the
/// tracking error r − q.
fn position_series(
    run: &RunData,
    opts: &PlotOptions,
    positions: &[usize],
    buckets: usize,
) -> (Vec<Series>, Vec<Series>) {
    let l = run.layout();
    let t = run.times_s();
    let col = |i: usize| run.column(i).collect::<Vec<f64>>();
    let pos_names = names(&opts.position_names, positions.len(), "joint");
    let mut tracking = Vec::new();
    let mut errors = Vec::new();
    for (j, &i) in positions.iter().enumerate() {
        tracking.push(Series {
            label: format!("{} state", pos_names[j]),
            color: color(j),
            points: decimate(t, &col(l.state().start + i), buckets),
            dashed: false,
        });
        tracking.push(Series {
            label: format!("{} reference", pos_names[j]),
            color: darker(color(j)),
            points: decimate(t, &col(l.reference().start + i), buckets),
            dashed: true,
        });
        errors.push(Series {
            label: format!("{} r − q", pos_names[j]),
            color: color(j),
            points: decimate(t, &col(l.tracking_error().start + i), buckets),
            dashed: false,
        });
    }
    (tracking, errors)
}

/// Horizontal lines at the input limits: one labelled pair in the alert colour when every
/// input shares the same limits, otherwise one labelled pair per input in its own colour.
fn input_limit_lines(
    opts: &PlotOptions,
    in_names: &[String],
) -> Vec<(f64, RGBColor, Option<String>)> {
    let mut limits = Vec::new();
    let shared = opts.input_limits.windows(2).all(|w| w[0] == w[1]);
    for (j, (lo, hi)) in opts.input_limits.iter().enumerate() {
        let (c, label) = if shared {
            (
                ALERT,
                (j == 0).then(|| format!("limits [{lo}, {hi}] {}", opts.input_unit)),
            )
        } else {
            (
                color(j),
                Some(format!(
                    "{} limits [{lo}, {hi}]",
                    in_names.get(j).cloned().unwrap_or_default()
                )),
            )
        };
        limits.push((*lo, c, label));
        limits.push((*hi, c, None));
    }
    limits
}

fn draw_dashboard<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    run: &RunData,
    opts: &PlotOptions,
    positions: &[usize],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let title = opts.title.clone().unwrap_or_else(|| run.name().to_string());
    let root = root.titled(
        &format!("{title} — {} cycles", run.cycles()),
        title_font(28),
    )?;
    let panels = root.split_evenly((2, 2));
    let l = run.layout();
    let t = run.times_s();
    let x_range = 0.0..t.last().copied().unwrap_or(0.0).max(1e-3);
    let buckets = (opts.dashboard_size.0 as usize / 2).max(100);
    let unit = &opts.position_unit;
    let (tracking, errors) = position_series(run, opts, positions, buckets);
    line_panel(
        &panels[0],
        "Joint positions: state vs reference",
        &format!("position [{unit}]"),
        x_range.clone(),
        &tracking,
        &[],
        SeriesLabelPosition::UpperRight,
    )?;
    line_panel(
        &panels[1],
        "Tracking error (reference − state)",
        &format!("error [{unit}]"),
        x_range.clone(),
        &errors,
        &[(0.0, RGBColor(120, 120, 120), None)],
        SeriesLabelPosition::UpperRight,
    )?;
    solver_panel(&panels[2], run, x_range.clone(), buckets)?;

    let in_names = names(&opts.input_names, l.nu(), "u");
    let inputs: Vec<Series> = (0..l.nu())
        .map(|j| Series {
            label: in_names[j].clone(),
            color: color(j),
            points: decimate(
                t,
                &run.column(l.control().start + j).collect::<Vec<f64>>(),
                buckets,
            ),
            dashed: false,
        })
        .collect();
    let limits = input_limit_lines(opts, &in_names);
    line_panel(
        &panels[3],
        "Control input",
        &format!("input [{}]", opts.input_unit),
        x_range,
        &inputs,
        &limits,
        SeriesLabelPosition::UpperRight,
    )?;
    root.present()?;
    Ok(())
}

/// Histogram bins `(lower edge, upper edge, count)` over `[0, upper)`; values ≥ `upper` are
/// not binned (the caller reports them).
fn bins(values: &[f64], upper: f64, n_bins: usize) -> Vec<(f64, f64, u32)> {
    let w = upper / n_bins as f64;
    let mut counts = vec![0u32; n_bins];
    for &v in values {
        if v >= 0.0 && v < upper {
            counts[((v / w) as usize).min(n_bins - 1)] += 1;
        }
    }
    counts
        .into_iter()
        .enumerate()
        .map(|(i, c)| (i as f64 * w, (i + 1) as f64 * w, c))
        .collect()
}

/// What the latency histogram shows of the solve times (µs).
struct LatencyStats {
    mean: f64,
    p95: f64,
    max: f64,
    /// Upper end of the x axis.
    upper: f64,
    /// Cycles at or beyond `upper`, not drawn.
    beyond: usize,
}

impl LatencyStats {
    fn of(solve: &[f64]) -> Self {
        let mean = solve.iter().sum::<f64>() / solve.len().max(1) as f64;
        let p95 = percentile(solve, 0.95);
        let max = solve.iter().copied().fold(0.0f64, f64::max);
        // A few extreme outliers would squash the distribution into one bar: cut the axis at
        // 1.5 × P99.5 and say how many cycles lie beyond.
        let p995 = percentile(solve, 0.995);
        let upper = if max <= 2.0 * p995 {
            max * 1.02
        } else {
            (1.5 * p995).max(1.1 * p95)
        }
        .max(1e-3);
        let beyond = solve.iter().filter(|v| **v >= upper).count();
        Self {
            mean,
            p95,
            max,
            upper,
            beyond,
        }
    }
}

fn draw_histogram<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    run: &RunData,
    opts: &PlotOptions,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let solve: Vec<f64> = run.column(DiagnosticsLayout::SOLVE_TIME_US).collect();
    let LatencyStats {
        mean,
        p95,
        max,
        upper,
        beyond,
    } = LatencyStats::of(&solve);
    let bins = bins(&solve, upper, 100);
    let bin_width = upper / 100.0;
    let y_max = bins.iter().map(|b| b.2).max().unwrap_or(1).max(1) as f64 * 1.12;
    let title = opts.title.clone().unwrap_or_else(|| run.name().to_string());
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Solve latency — {title} ({} cycles)", run.cycles()),
            title_font(24),
        )
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..upper, 0.0..y_max)?;
    style::mesh(&mut chart.configure_mesh())
        .x_desc("solve time [µs]")
        .y_desc("cycles")
        .y_label_formatter(&|v| format!("{v:.0}"))
        .draw()?;
    let bar = color(0).mix(0.75).filled();
    chart
        .draw_series(
            bins.iter()
                .map(|&(a, b, c)| Rectangle::new([(a, 0.0), (b, c as f64)], bar)),
        )?
        .label(format!("cycles per {bin_width:.1} µs bin"))
        .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], bar));
    let mean_style = ShapeStyle::from(&BLACK).stroke_width(3);
    chart
        .draw_series(DashedLineSeries::new(
            vec![(mean, 0.0), (mean, y_max)],
            10,
            6,
            mean_style,
        ))?
        .label(format!("mean {mean:.1} µs"))
        .legend(line_key(mean_style));
    let p95_style = ShapeStyle::from(&ALERT).stroke_width(3);
    chart
        .draw_series(LineSeries::new(vec![(p95, 0.0), (p95, y_max)], p95_style))?
        .label(format!("P95 {p95:.1} µs"))
        .legend(line_key(p95_style));
    if beyond > 0 {
        let note = format!("{beyond} cycles ≥ {upper:.0} µs not shown (max {max:.0} µs)");
        chart
            .draw_series(std::iter::once(PathElement::new(
                Vec::<(f64, f64)>::new(),
                WHITE,
            )))?
            .label(note)
            .legend(|(x, y)| PathElement::new(vec![(x, y)], WHITE));
    }
    style::legend(
        &mut chart.configure_series_labels(),
        SeriesLabelPosition::UpperRight,
    )
    .label_font((FONT, 16))
    .draw()?;
    root.present()?;
    Ok(())
}

enum Format {
    Png,
    Svg,
}

fn format_of(path: &Path) -> Result<Format, ReportError> {
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("png") => Ok(Format::Png),
        Some(e) if e.eq_ignore_ascii_case("svg") => Ok(Format::Svg),
        _ => Err(ReportError::Plot {
            path: path.to_path_buf(),
            message: "unknown image format: the file name must end in .png or .svg".to_string(),
        }),
    }
}

fn plot_err(path: &Path, e: impl std::fmt::Display) -> ReportError {
    ReportError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Draws with plotters' SVG backend into a string.
fn render_svg<F>(size: (u32, u32), path: &Path, draw: F) -> Result<String, ReportError>
where
    F: FnOnce(DrawingArea<SVGBackend<'_>, Shift>) -> DrawResult<SVGBackend<'_>>,
{
    register_fonts();
    let mut svg = String::new();
    draw(SVGBackend::with_string(&mut svg, size).into_drawing_area())
        .map_err(|e| plot_err(path, e))?;
    Ok(svg)
}

/// Rasterises an SVG to PNG bytes with resvg, using only the embedded DejaVu Sans.
fn svg_to_png(svg: &str, path: &Path) -> Result<Vec<u8>, ReportError> {
    use resvg::{tiny_skia, usvg};
    let mut opt = usvg::Options {
        font_family: "DejaVu Sans".to_string(),
        ..Default::default()
    };
    let db = opt.fontdb_mut();
    db.load_font_data(dejavu::sans::regular().to_vec());
    db.load_font_data(dejavu::sans::bold().to_vec());
    db.set_sans_serif_family("DejaVu Sans");
    let tree = usvg::Tree::from_str(svg, &opt).map_err(|e| plot_err(path, e))?;
    let size = tree.size().to_int_size();
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| plot_err(path, "image has zero size"))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(&tree, tiny_skia::Transform::default(), &mut pixmap.as_mut());
    pixmap.encode_png().map_err(|e| plot_err(path, e))
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| plot_err(path, e))?;
    }
    std::fs::write(path, bytes).map_err(|e| plot_err(path, e))
}

/// Writes one drawing to `paths`, each `.svg` (as drawn) or `.png` (rasterised).
fn save(svg: &str, paths: &[&Path]) -> Result<(), ReportError> {
    for path in paths {
        match format_of(path)? {
            Format::Svg => write_file(path, svg.as_bytes())?,
            Format::Png => write_file(path, &svg_to_png(svg, path)?)?,
        }
    }
    Ok(())
}

fn dashboard_svg(run: &RunData, opts: &PlotOptions, path: &Path) -> Result<String, ReportError> {
    let positions = opts.positions.resolve(run.layout().nx())?;
    render_svg(opts.dashboard_size, path, |root| {
        draw_dashboard(root, run, opts, &positions)
    })
}

fn histogram_svg(run: &RunData, opts: &PlotOptions, path: &Path) -> Result<String, ReportError> {
    render_svg(opts.histogram_size, path, |root| {
        draw_histogram(root, run, opts)
    })
}

/// Draws the 2×2 dashboard of a run to `path` (`.png` or `.svg`): positions vs reference,
/// tracking error, solve time with iterations (non-optimal cycles marked), control input with
/// its limits.
///
/// # Errors
///
/// [`ReportError::Plot`] (module docs), or as [`PositionIndices::resolve`] for
/// `opts.positions`.
pub fn dashboard(run: &RunData, opts: &PlotOptions, path: &Path) -> Result<(), ReportError> {
    format_of(path)?;
    save(&dashboard_svg(run, opts, path)?, &[path])
}

/// Draws the solve-latency histogram of a run to `path` (`.png` or `.svg`), mean and P95
/// marked; 100 bins. When the largest solve time exceeds 2 × P99.5 the axis is cut (at
/// 1.5 × P99.5 or 1.1 × P95, whichever is larger) and the legend counts the cycles beyond.
/// Errors: [`ReportError::Plot`] (module docs).
pub fn latency_histogram(
    run: &RunData,
    opts: &PlotOptions,
    path: &Path,
) -> Result<(), ReportError> {
    format_of(path)?;
    save(&histogram_svg(run, opts, path)?, &[path])
}

/// Writes `<run>_dashboard.{png,svg}` and `<run>_latency.{png,svg}` into `dir` (created if
/// needed; `<run>` is the run's name with every character but letters, digits, `-` and `_`
/// replaced by `_`); returns the four paths, PNGs first. Errors as [`dashboard()`].
pub fn write_plots(
    run: &RunData,
    opts: &PlotOptions,
    dir: &Path,
) -> Result<Vec<PathBuf>, ReportError> {
    let stem: String = run
        .name()
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let file = |kind: &str, ext: &str| dir.join(format!("{stem}_{kind}.{ext}"));
    let (d_png, d_svg) = (file("dashboard", "png"), file("dashboard", "svg"));
    let (h_png, h_svg) = (file("latency", "png"), file("latency", "svg"));
    save(&dashboard_svg(run, opts, &d_svg)?, &[&d_svg, &d_png])?;
    save(&histogram_svg(run, opts, &h_svg)?, &[&h_svg, &h_png])?;
    Ok(vec![d_png, h_png, d_svg, h_svg])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_extremes_and_order() {
        let t: Vec<f64> = (0..10_000).map(|k| k as f64).collect();
        let mut y = vec![0.0; 10_000];
        y[4321] = 5.0;
        y[7000] = -3.0;
        let d = decimate(&t, &y, 100);
        assert!(d.len() <= 202);
        assert!(d.contains(&(4321.0, 5.0)) && d.contains(&(7000.0, -3.0)));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn bins_count_everything_below_the_cut() {
        let b = bins(&[0.0, 0.5, 1.0, 9.99, 10.0, 50.0], 10.0, 10);
        assert_eq!(b.iter().map(|b| b.2).sum::<u32>(), 4);
        assert_eq!(b[0].2, 2);
        assert_eq!(b[9].2, 1);
    }
}

/// One line of a [`scaling_chart`]: a label and its `(x, y)` points (both > 0).
#[derive(Debug, Clone, PartialEq)]
pub struct ScalingSeries {
    /// Legend text.
    pub label: String,
    /// The points, in order of `x`.
    pub points: Vec<(f64, f64)>,
}

/// Draws how a cost grows with a size (e.g. cycle time against the horizon `N`), one line per
/// method, on log–log axes so that a power law is a straight line, to `path` (`.png` or
/// `.svg`), 900 × 600 px. Non-positive values are left out.
///
/// # Errors
///
/// [`ReportError::Plot`] (module docs), also when no point is positive.
pub fn scaling_chart(
    series: &[ScalingSeries],
    title: &str,
    (x_desc, y_desc): (&str, &str),
    path: &Path,
) -> Result<(), ReportError> {
    format_of(path)?;
    let pts = || {
        series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| p.0 > 0.0 && p.1 > 0.0)
    };
    let span = |f: fn(&(f64, f64)) -> f64| {
        pts().map(f).fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
    };
    let (x0, x1) = span(|p| p.0);
    let (y0, y1) = span(|p| p.1);
    if !(x0.is_finite() && y0.is_finite()) {
        return Err(plot_err(path, "no positive point to draw"));
    }
    let svg = render_svg((900, 600), path, |root| {
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, title_font(22))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(
                (x0 / 1.2..x1 * 1.2).log_scale(),
                (y0 / 1.5..y1 * 1.5).log_scale(),
            )?;
        style::mesh(&mut chart.configure_mesh())
            .x_desc(x_desc)
            .y_desc(y_desc)
            .draw()?;
        for (i, s) in series.iter().enumerate() {
            let style = ShapeStyle::from(&color(i)).stroke_width(3);
            let line: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|p| p.0 > 0.0 && p.1 > 0.0)
                .collect();
            chart.draw_series(line.iter().map(|&p| Circle::new(p, 4, style.filled())))?;
            chart
                .draw_series(LineSeries::new(line, style))?
                .label(s.label.clone())
                .legend(line_key(style));
        }
        style::legend(
            &mut chart.configure_series_labels(),
            SeriesLabelPosition::UpperLeft,
        )
        .background_style(WHITE.mix(0.9))
        .draw()?;
        root.present()
    })?;
    save(&svg, &[path])
}
