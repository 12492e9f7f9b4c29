//! PNG figures in the manner of the paper's Figs. 5–11, drawn with plotters.
//!
//! Text needs a TrueType font: DejaVu Sans from Debian's `fonts-dejavu-core`
//! (installed by `.ci/run`), or any file named by `HITL_FONT`.

use core::error::Error;
use std::path::Path;

use plotters::prelude::*;

type Res = Result<(), Box<dyn Error>>;

const FONT_PATHS: [&str; 2] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

/// Registers the font plotters draws text with. Call once before plotting.
pub fn init_font() -> Res {
    let path = std::env::var("HITL_FONT")
        .ok()
        .or_else(|| {
            FONT_PATHS
                .iter()
                .find(|p| Path::new(p).exists())
                .map(|p| p.to_string())
        })
        .ok_or("no TrueType font found: install fonts-dejavu-core or set HITL_FONT")?;
    let bytes = std::fs::read(&path).map_err(|e| format!("cannot read font {path}: {e}"))?;
    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
    plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
        .map_err(|_| format!("{path} is not a usable TrueType font"))?;
    Ok(())
}

const AXES: [&str; 3] = ["x", "y", "z"];

fn range(series: &[&[f64]]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for &v in s.iter().filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-3);
    (lo - pad, hi + pad)
}

/// One panel: several labelled series against time.
fn panel(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    caption: &str,
    y_label: &str,
    t: &[f64],
    series: &[(&str, &[f64], RGBColor)],
) -> Res {
    let data: Vec<&[f64]> = series.iter().map(|s| s.1).collect();
    let (lo, hi) = range(&data);
    let t_end = t.last().copied().unwrap_or(1.0);
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..t_end, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(y_label)
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    for &(label, ys, color) in series {
        chart
            .draw_series(LineSeries::new(
                t.iter().copied().zip(ys.iter().copied()),
                color.stroke_width(2),
            ))?
            .label(label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .border_style(BLACK)
        .background_style(WHITE.mix(0.85))
        .label_font(("sans-serif", 14))
        .draw()?;
    Ok(())
}

/// Desired (red) against actual (blue) position per axis, in mm, as in
/// Figs. 5, 6, 8 and 9.
pub fn tracking_figure(
    path: &Path,
    title: &str,
    t: &[f64],
    desired: &[[f64; 3]],
    actual: &[[f64; 3]],
) -> Res {
    let root = BitMapBackend::new(path, (900, 900)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 22))?;
    let panels = root.split_evenly((3, 1));
    for (axis, area) in panels.iter().enumerate() {
        let d: Vec<f64> = desired.iter().map(|p| p[axis] * 1e3).collect();
        let a: Vec<f64> = actual.iter().map(|p| p[axis] * 1e3).collect();
        panel(
            area,
            &format!("{} coordinate", AXES[axis]),
            &format!("{} [mm]", AXES[axis]),
            t,
            &[("desired", &d, RED), ("actual", &a, BLUE)],
        )?;
    }
    root.present()?;
    Ok(())
}

/// Error per axis for each follower, in mm, x red, y blue, z green, as in
/// Figs. 7, 10 and 11.
pub fn error_figure(path: &Path, title: &str, t: &[f64], followers: &[(&str, &[[f64; 3]])]) -> Res {
    let root = BitMapBackend::new(path, (900, 300 * followers.len().max(1) as u32 + 40))
        .into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 22))?;
    let panels = root.split_evenly((followers.len().max(1), 1));
    for ((name, errs), area) in followers.iter().zip(panels.iter()) {
        let axis: Vec<Vec<f64>> = (0..3)
            .map(|a| errs.iter().map(|e| e[a] * 1e3).collect())
            .collect();
        panel(
            area,
            name,
            "error [mm]",
            t,
            &[
                ("x", &axis[0], RED),
                ("y", &axis[1], BLUE),
                ("z", &axis[2], GREEN),
            ],
        )?;
    }
    root.present()?;
    Ok(())
}

/// Any set of labelled series in one panel (forces, distance errors).
pub fn series_figure(
    path: &Path,
    title: &str,
    y_label: &str,
    t: &[f64],
    series: &[(&str, &[f64], RGBColor)],
) -> Res {
    let root = BitMapBackend::new(path, (900, 420)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 22))?;
    panel(&root, "", y_label, t, series)?;
    root.present()?;
    Ok(())
}
