//! The task-space figure of a run: the tool's path against its reference, its pose error,
//! and the distance to the obstacle or the height above the table when the run has them.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::style::{color, darker, ALERT};
use super::{decimate, format_of, line_panel, render_svg, save, DrawResult, Series};
use crate::error::ReportError;
use crate::task::TaskData;

/// Points per series after decimation.
const POINTS: usize = 800;

/// Draws a task-space run to `path` (`.png` or `.svg`): the tool's position against its
/// reference (each axis, mm from the reference's first position; the reference dashed), the
/// position error (mm) and orientation error (mrad), and, when the run has them, the distance
/// to the obstacle and the smallest distance between the arm's links, each with `safety` (m)
/// marked, and the height above the table with the plane marked (mm).
///
/// # Errors
///
/// [`ReportError::Plot`] naming the file: an extension other than `.png`/`.svg`, or drawing
/// or writing failed.
pub fn task_plot(
    task: &TaskData,
    title: &str,
    safety: Option<f64>,
    path: &Path,
) -> Result<(), ReportError> {
    format_of(path)?;
    save(&task_svg(task, title, safety, path)?, &[path])
}

/// Writes [`task_plot`]'s figure as `<stem>_task.png` and `<stem>_task.svg` into `dir`
/// (created if needed); returns the two paths. Errors as [`task_plot`].
pub fn write_task_plots(
    task: &TaskData,
    title: &str,
    safety: Option<f64>,
    dir: &Path,
    stem: &str,
) -> Result<Vec<PathBuf>, ReportError> {
    let (png, svg) = (
        dir.join(format!("{stem}_task.png")),
        dir.join(format!("{stem}_task.svg")),
    );
    save(&task_svg(task, title, safety, &svg)?, &[&svg, &png])?;
    Ok(vec![png, svg])
}

fn task_svg(
    task: &TaskData,
    title: &str,
    safety: Option<f64>,
    path: &Path,
) -> Result<String, ReportError> {
    let panels = 2
        + usize::from(!task.obstacle_distance.is_empty())
        + usize::from(!task.self_distance.is_empty())
        + usize::from(!task.table_clearance.is_empty());
    render_svg((1600, 420 * panels as u32 + 60), path, |root| {
        draw_task(root, task, title, safety, panels)
    })
}

/// The series of one value, scaled by `k`.
fn series(label: &str, c: usize, t: &[f64], v: &[f64], k: f64, dashed: bool) -> Series {
    let scaled: Vec<f64> = v.iter().map(|e| e * k).collect();
    Series {
        label: label.into(),
        color: color(c),
        points: decimate(t, &scaled, POINTS),
        dashed,
    }
}

/// The tool's and the reference's axes, mm from the reference's first position.
fn path_series(task: &TaskData) -> Vec<Series> {
    let origin = task.reference_position.first().copied().unwrap_or_default();
    let axis =
        |v: &[[f64; 3]], i: usize| -> Vec<f64> { v.iter().map(|p| p[i] - origin[i]).collect() };
    let mut out = Vec::with_capacity(6);
    for (i, name) in ["x", "y", "z"].iter().enumerate() {
        let tool = axis(&task.tool_position, i);
        let reference = axis(&task.reference_position, i);
        out.push(series(
            &format!("tool {name} [mm]"),
            i,
            &task.times_s,
            &tool,
            1e3,
            false,
        ));
        out.push(series(
            &format!("reference {name} [mm]"),
            i,
            &task.times_s,
            &reference,
            1e3,
            true,
        ));
    }
    out
}

fn draw_task<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    task: &TaskData,
    title: &str,
    safety: Option<f64>,
    panels: usize,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let root = root.titled(title, super::style::title_font(28))?;
    let areas = root.split_evenly((panels, 1));
    let t = &task.times_s;
    let end = t
        .last()
        .copied()
        .into_iter()
        .chain(task.obstacle_distance.last().map(|p| p.0))
        .chain(task.self_distance.last().map(|p| p.0))
        .chain(task.table_clearance.last().map(|p| p.0))
        .fold(1e-3, f64::max);
    let x = 0.0..end;
    let upper = || SeriesLabelPosition::UpperRight;
    line_panel(
        &areas[0],
        "Tool path against its reference (from the reference's start)",
        "position [mm]",
        x.clone(),
        &path_series(task),
        &[],
        upper(),
    )?;
    let errors = [
        series(
            "position error [mm]",
            0,
            t,
            &task.position_error,
            1e3,
            false,
        ),
        series(
            "orientation error [mrad]",
            1,
            t,
            &task.orientation_error,
            1e3,
            false,
        ),
    ];
    let caption = "Task-space error: tool pose against its reference";
    line_panel(
        &areas[1],
        caption,
        "mm, mrad",
        x.clone(),
        &errors,
        &[],
        upper(),
    )?;
    let mut next = 2;
    let mm = |v: &[(f64, f64)]| -> (Vec<f64>, Vec<f64>) {
        (
            v.iter().map(|p| p.0).collect(),
            v.iter().map(|p| p.1).collect(),
        )
    };
    let distances = [
        (
            &task.obstacle_distance,
            "smallest link–obstacle distance",
            "Distance to the obstacle",
        ),
        (
            &task.self_distance,
            "smallest distance of a self-collision pair",
            "Distance between the arm's links",
        ),
    ];
    for (distance, label, caption) in distances {
        if distance.is_empty() {
            continue;
        }
        let (ts, ds) = mm(distance);
        let s = [series(label, 2, &ts, &ds, 1e3, false)];
        let mut lines = vec![(0.0, ALERT, Some("contact".to_string()))];
        if let Some(d) = safety {
            lines.push((d * 1e3, darker(color(3)), Some("d_safe".to_string())));
        }
        line_panel(
            &areas[next],
            caption,
            "distance [mm]",
            x.clone(),
            &s,
            &lines,
            upper(),
        )?;
        next += 1;
    }
    if !task.table_clearance.is_empty() {
        let (ts, hs) = mm(&task.table_clearance);
        let s = [series(
            "tool height above the table",
            4,
            &ts,
            &hs,
            1e3,
            false,
        )];
        let lines = [(0.0, ALERT, Some("table".to_string()))];
        let lower = SeriesLabelPosition::LowerRight;
        line_panel(
            &areas[next],
            "Height above the table",
            "height [mm]",
            x,
            &s,
            &lines,
            lower,
        )?;
    }
    Ok(())
}
