//! Line charts as SVG or PNG (by the file extension), with a font bundled in the binary
//! (DejaVu Sans through the `dejavu` crate, rendered by `ab_glyph`): no system font
//! libraries are needed to build or to draw.

use super::AnalysisError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;
use std::sync::Once;

const FONT: &str = "sans-serif";

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bundled font is valid TrueType; should registering fail, text falls back
        // to nothing rather than the program failing.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
    });
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineStyle {
    Solid,
    Dashed,
    /// Filled circles, no line.
    Markers,
    /// Hollow circles, no line.
    OpenMarkers,
    /// Small filled dots, no line.
    Dots,
    /// A thin solid line (dense signals such as time histories).
    Thin,
}

#[derive(Debug, Clone)]
pub struct Series {
    /// Legend entry; empty for none.
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub style: LineStyle,
    /// Index into the palette.
    pub color: usize,
}

/// A second x axis on top: value = offset + x · scale.
#[derive(Debug, Clone)]
pub struct TopAxis {
    pub label: String,
    pub scale: f64,
    pub offset: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LegendAt {
    UpperLeft,
    UpperRight,
    LowerRight,
    LowerLeft,
}

#[derive(Debug, Clone)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub top_axis: Option<TopAxis>,
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    pub legend: LegendAt,
    /// Reserve room at the top for the legend (it is placed at the top).
    pub legend_above_data: bool,
}

impl Panel {
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            top_axis: None,
            x_range: None,
            y_range: None,
            legend: LegendAt::UpperLeft,
            legend_above_data: false,
        }
    }

    pub fn add(&mut self, label: &str, points: Vec<(f64, f64)>, style: LineStyle, color: usize) {
        self.series.push(Series {
            label: label.into(),
            points,
            style,
            color,
        });
    }
}

/// Colour-blind-safe palette (Okabe–Ito).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(240, 228, 66),
];

fn bounds(panel: &Panel) -> Option<((f64, f64), (f64, f64))> {
    let pts = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| p.0.is_finite() && p.1.is_finite());
    let mut b: Option<(f64, f64, f64, f64)> = None;
    for &(x, y) in pts {
        b = Some(match b {
            None => (x, x, y, y),
            Some((a, c, d, e)) => (a.min(x), c.max(x), d.min(y), e.max(y)),
        });
    }
    let (x0, x1, y0, y1) = b?;
    let pad = |lo: f64, hi: f64, frac: f64| {
        let span = if hi > lo { hi - lo } else { lo.abs().max(1.0) };
        (lo - frac * span, hi + frac * span)
    };
    let xr = panel.x_range.unwrap_or_else(|| pad(x0, x1, 0.02));
    let yr = panel.y_range.unwrap_or_else(|| {
        let (lo, hi) = pad(y0, y1, 0.06);
        // Headroom for the legend above the data, so that it never hides a curve.
        let entries = panel
            .series
            .iter()
            .filter(|s| !s.label.is_empty() && !s.points.is_empty())
            .map(|s| s.label.as_str())
            .collect::<std::collections::HashSet<_>>()
            .len();
        let reserve = if panel.legend_above_data {
            (0.075 * entries as f64 + 0.05).min(0.6)
        } else {
            0.0
        };
        let lo = if y0 >= 0.0 { 0.0 } else { lo };
        (lo, lo + (hi - lo) / (1.0 - reserve))
    });
    Some((xr, yr))
}

fn draw_panels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: Option<&str>,
    panels: &[Panel],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("{e:?}");
    root.fill(&WHITE).map_err(err)?;
    let body = match title {
        Some(t) => root.titled(t, (FONT, 26).into_font()).map_err(err)?,
        None => root.clone(),
    };
    let areas = body.split_evenly((panels.len(), 1));
    for (area, panel) in areas.iter().zip(panels) {
        let Some((xr, yr)) = bounds(panel) else {
            return Err(format!("panel '{}' has no data", panel.title));
        };
        let mut builder = ChartBuilder::on(area);
        if panel.top_axis.is_none() {
            builder.caption(&panel.title, (FONT, 21));
        }
        builder
            .margin(12)
            .x_label_area_size(50)
            .y_label_area_size(80);
        if panel.top_axis.is_some() {
            // Room for the hand-drawn top axis (an automatic one would repeat x).
            builder.margin_top(100);
        }
        let mut chart = builder
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(&panel.x_label)
            .y_desc(&panel.y_label)
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .x_label_formatter(&|v| format_tick(*v))
            .y_label_formatter(&|v| format_tick(*v))
            .light_line_style(WHITE)
            .bold_line_style(RGBColor(205, 205, 205))
            .draw()
            .map_err(err)?;
        let mut legend_seen = std::collections::HashSet::new();
        for s in &panel.series {
            if s.points.is_empty() {
                continue;
            }
            let color = PALETTE[s.color % PALETTE.len()];
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            let style = color.stroke_width(3);
            let anno = match s.style {
                LineStyle::Solid => chart
                    .draw_series(LineSeries::new(pts, style))
                    .map_err(err)?,
                LineStyle::Dashed => chart
                    .draw_series(DashedLineSeries::new(pts, 10, 7, style))
                    .map_err(err)?,
                LineStyle::Markers => chart
                    .draw_series(pts.into_iter().map(|p| Circle::new(p, 6, color.filled())))
                    .map_err(err)?,
                LineStyle::OpenMarkers => chart
                    .draw_series(
                        pts.into_iter()
                            .map(|p| Circle::new(p, 6, color.stroke_width(2))),
                    )
                    .map_err(err)?,
                LineStyle::Thin => chart
                    .draw_series(LineSeries::new(pts, color.stroke_width(1)))
                    .map_err(err)?,
                LineStyle::Dots => chart
                    .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, color.filled())))
                    .map_err(err)?,
            };
            if !s.label.is_empty() && legend_seen.insert(s.label.clone()) {
                // One element type for every style: two segments and a circle, the
                // unused parts transparent.
                let kind = s.style;
                let none = TRANSPARENT.stroke_width(0);
                let (seg1, seg2, circle, radius) = match kind {
                    LineStyle::Solid | LineStyle::Thin => {
                        (((0, 0), (28, 0)), ((0, 0), (0, 0)), none, 0)
                    }
                    LineStyle::Dashed => (((0, 0), (11, 0)), ((17, 0), (28, 0)), none, 0),
                    LineStyle::Markers => (((0, 0), (0, 0)), ((0, 0), (0, 0)), color.filled(), 6),
                    LineStyle::OpenMarkers => {
                        (((0, 0), (0, 0)), ((0, 0), (0, 0)), color.stroke_width(2), 6)
                    }
                    LineStyle::Dots => (((0, 0), (0, 0)), ((0, 0), (0, 0)), color.filled(), 3),
                };
                let line = if matches!(kind, LineStyle::Solid | LineStyle::Dashed | LineStyle::Thin)
                {
                    style
                } else {
                    none
                };
                anno.label(s.label.clone()).legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![seg1.0, seg1.1], line)
                        + PathElement::new(vec![seg2.0, seg2.1], line)
                        + Circle::new((14, 0), radius, circle)
                });
            }
        }
        if !legend_seen.is_empty() {
            let pos = match panel.legend {
                LegendAt::UpperLeft => SeriesLabelPosition::UpperLeft,
                LegendAt::UpperRight => SeriesLabelPosition::UpperRight,
                LegendAt::LowerRight => SeriesLabelPosition::LowerRight,
                LegendAt::LowerLeft => SeriesLabelPosition::LowerLeft,
            };
            chart
                .configure_series_labels()
                .position(pos)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font((FONT, 16))
                .draw()
                .map_err(err)?;
        }
        if let Some(top) = &panel.top_axis {
            let (t0, t1) = (top.offset + xr.0 * top.scale, top.offset + xr.1 * top.scale);
            let ticks = nice_ticks(t0.min(t1), t0.max(t1), 6);
            let style = (FONT, 16)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Center, VPos::Bottom));
            for t in ticks {
                let x = (t - top.offset) / top.scale;
                let (px, py) = chart.backend_coord(&(x, yr.1));
                root.draw(&PathElement::new(vec![(px, py), (px, py - 6)], BLACK))
                    .map_err(err)?;
                root.draw(&Text::new(format_tick(t), (px, py - 8), style.clone()))
                    .map_err(err)?;
            }
            let (pl, py) = chart.backend_coord(&(xr.0, yr.1));
            let (pr, _) = chart.backend_coord(&(xr.1, yr.1));
            root.draw(&Text::new(
                top.label.clone(),
                ((pl + pr) / 2, py - 28),
                (FONT, 18)
                    .into_font()
                    .color(&BLACK)
                    .pos(Pos::new(HPos::Center, VPos::Bottom)),
            ))
            .map_err(err)?;
            root.draw(&Text::new(
                panel.title.clone(),
                ((pl + pr) / 2, py - 62),
                (FONT, 21)
                    .into_font()
                    .color(&BLACK)
                    .pos(Pos::new(HPos::Center, VPos::Bottom)),
            ))
            .map_err(err)?;
        }
    }
    root.present().map_err(err)?;
    Ok(())
}

/// About `n` round tick values covering [lo, hi].
pub fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return vec![lo];
    }
    let raw = (hi - lo) / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * step {
        out.push(t);
        t += step;
    }
    out
}

/// A tick label: at most three decimals, trailing zeros dropped, scientific outside
/// [10⁻³, 10⁵).
pub(crate) fn format_tick(v: f64) -> String {
    // Tick positions are computed in floating point: a rounding residue is zero.
    if v.abs() < 1e-9 {
        return "0".into();
    }
    if v.abs() >= 1e5 || v.abs() < 1e-3 {
        let s = format!("{v:.3e}");
        // 1.500e6 -> 1.5e6
        if let Some((m, e)) = s.split_once('e') {
            let m = m.trim_end_matches('0').trim_end_matches('.');
            return format!("{m}e{e}");
        }
        return s;
    }
    // |v| >= 1e-3 here, so three decimals never round it to "-0".
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Writes the panels (stacked vertically) to `path`: SVG or PNG by its extension.
pub fn save(
    path: &Path,
    title: Option<&str>,
    panels: &[Panel],
    width: u32,
    panel_height: u32,
) -> Result<(), AnalysisError> {
    register_font();
    if panels.is_empty() {
        return Err(AnalysisError::Invalid("nothing to plot".into()));
    }
    for p in panels {
        if p.series.iter().all(|s| s.points.is_empty()) {
            return Err(AnalysisError::Invalid(format!(
                "refusing to write an empty plot: panel '{}' has no data",
                p.title
            )));
        }
    }
    let extra = if title.is_some() { 40 } else { 0 };
    let size = (width, panel_height * panels.len() as u32 + extra);
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default();
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir)
                .map_err(|e| AnalysisError::Io(format!("cannot create {}: {e}", dir.display())))?;
        }
    }
    let result = match ext.as_str() {
        "svg" => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            draw_panels(&root, title, panels)
        }
        "png" => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            draw_panels(&root, title, panels)
        }
        _ => {
            return Err(AnalysisError::Invalid(format!(
                "plot file '{}' must end in .svg or .png",
                path.display()
            )))
        }
    };
    result.map_err(|e| AnalysisError::Io(format!("cannot draw {}: {e}", path.display())))
}

#[cfg(test)]
mod tests {
    use super::format_tick;

    #[test]
    fn tick_labels_follow_their_rules() {
        for (v, text) in [
            (0.0, "0"),
            (-0.0, "0"),
            (3e-10, "0"),
            (0.5, "0.5"),
            (12.345, "12.345"),
            (12.3456, "12.346"),
            (-2.5, "-2.5"),
            (-0.001, "-0.001"),
            (0.0005, "5e-4"),
            (-0.00025, "-2.5e-4"),
            (1e5, "1e5"),
            (150_000.0, "1.5e5"),
            (99_999.0, "99999"),
        ] {
            assert_eq!(format_tick(v), text, "{v}");
        }
    }
}
