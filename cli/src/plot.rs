//! The one place the CLI draws: a figure is panels stacked vertically, each with lines
//! (solid or dashed), dots and an optional legend, on a linear or logarithmic y axis,
//! written as SVG. `gendyn track`, `gendyn topp` and `gendyn compare` describe their plots
//! as data and call [`write_svg`].

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

pub use plotters::prelude::RGBColor;
use plotters::prelude::{Palette, Palette99};
pub use plotters::style::colors::{BLACK, BLUE, GREEN, MAGENTA, RED};

/// At most this many points of a series are drawn (the rest are skipped evenly).
const MAX_POINTS: usize = 2000;

/// How a line is drawn.
#[derive(Clone, Copy, Debug)]
pub enum Stroke {
    /// Solid, this many pixels wide.
    Solid(u32),
    /// Dashes of `dash` pixels with gaps of `gap`, `width` pixels wide.
    Dashed { dash: u32, gap: u32, width: u32 },
}

/// One series of a panel.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend entry (`None`: not in the legend).
    pub label: Option<String>,
    /// The points, in order.
    pub points: Vec<(f64, f64)>,
    /// Colour and opacity.
    pub colour: RGBAColor,
    /// A line or dots.
    pub mark: Mark,
}

/// How a series' points are drawn.
#[derive(Clone, Copy, Debug)]
pub enum Mark {
    /// Joined by a line.
    Line(Stroke),
    /// Filled dots of this radius (pixels).
    Dots(u32),
}

impl Series {
    /// A solid line one pixel wide.
    pub fn line(label: Option<String>, points: Vec<(f64, f64)>, colour: RGBColor) -> Self {
        Series {
            label,
            points,
            colour: colour.to_rgba(),
            mark: Mark::Line(Stroke::Solid(1)),
        }
    }
    /// Filled dots of radius `radius`.
    pub fn dots(
        label: Option<String>,
        points: Vec<(f64, f64)>,
        colour: RGBColor,
        radius: u32,
    ) -> Self {
        Series {
            label,
            points,
            colour: colour.to_rgba(),
            mark: Mark::Dots(radius),
        }
    }
    /// The same series drawn with `stroke`.
    pub fn stroke(mut self, stroke: Stroke) -> Self {
        self.mark = Mark::Line(stroke);
        self
    }
    /// The same series with opacity `alpha`.
    pub fn alpha(mut self, alpha: f64) -> Self {
        self.colour = self.colour.mix(alpha);
        self
    }
}

/// The y axis of a panel.
#[derive(Clone, Copy, Debug)]
pub enum Axis {
    /// Linear from `.0` to `.1`.
    Linear(f64, f64),
    /// Logarithmic from `.0 > 0` to `.1`.
    Log(f64, f64),
}

/// One chart of a figure.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Caption.
    pub title: String,
    /// Height in pixels.
    pub height: u32,
    /// The x range.
    pub x: (f64, f64),
    /// The x axis description.
    pub x_label: &'static str,
    /// The y axis.
    pub y: Axis,
    /// The y axis description, if any.
    pub y_label: Option<&'static str>,
    /// Series, drawn in order.
    pub series: Vec<Series>,
    /// Draw the legend, in the upper right corner (give the y axis headroom for it).
    pub legend: bool,
}

/// The `i`-th colour of the standard palette (joints, actuators).
pub fn palette(i: usize) -> RGBColor {
    let (r, g, b) = Palette99::COLORS[i % Palette99::COLORS.len()];
    RGBColor(r, g, b)
}

/// Every `k`-th of `n` samples so that at most [`MAX_POINTS`] are drawn.
pub fn stride(n: usize) -> usize {
    (n / MAX_POINTS).max(1)
}

/// Write `panels`, stacked top to bottom, `width` pixels wide, as an SVG at `path`.
pub fn write_svg(path: &Path, width: u32, panels: &[Panel]) -> Result<(), String> {
    let fail = |e: &dyn std::fmt::Display| format!("{}: cannot plot: {e}", path.display());
    let height = panels.iter().map(|p| p.height).sum();
    let root = SVGBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let mut rest = root.clone();
    for panel in panels {
        let (area, below) = rest.split_vertically(panel.height);
        match panel.y {
            Axis::Linear(lo, hi) => draw(&area, panel, lo..hi, false),
            Axis::Log(lo, hi) => draw(&area, panel, (lo..hi).log_scale(), true),
        }
        .map_err(|e| fail(&e))?;
        rest = below;
    }
    root.present().map_err(|e| fail(&e))
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

fn draw<DB, Y>(area: &DrawingArea<DB, Shift>, panel: &Panel, y: Y, log: bool) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d(panel.x.0..panel.x.1, y)?;
    let exponent = |v: &f64| format!("{v:.0e}");
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(panel.x_label);
    if let Some(label) = panel.y_label {
        mesh.y_desc(label);
    }
    // Linear ticks: as many decimals as a tenth of the span needs, and no `-0.0` (a tick at
    // zero computed as a tiny negative number).
    let span = match panel.y {
        Axis::Linear(lo, hi) => (hi - lo).abs().max(f64::MIN_POSITIVE),
        Axis::Log(..) => 1.0,
    };
    let decimals = (-(span / 10.0).log10()).ceil().max(0.0) as usize;
    let plain = |v: &f64| {
        let v = if v.abs() < 1e-9 * span { 0.0 } else { *v };
        format!("{v:.decimals$}")
    };
    if log {
        mesh.y_label_formatter(&exponent);
    } else {
        mesh.y_label_formatter(&plain);
    }
    mesh.draw()?;
    for s in &panel.series {
        let every = stride(s.points.len());
        let points = s.points.iter().step_by(every).copied();
        let colour = s.colour;
        let drawn = match s.mark {
            Mark::Line(Stroke::Solid(width)) => {
                chart.draw_series(LineSeries::new(points, colour.stroke_width(width)))?
            }
            Mark::Line(Stroke::Dashed { dash, gap, width }) => chart.draw_series(
                DashedLineSeries::new(points, dash, gap, colour.stroke_width(width)),
            )?,
            Mark::Dots(r) => {
                chart.draw_series(points.map(|p| Circle::new(p, r, colour.filled())))?
            }
        };
        match (&s.label, s.mark) {
            (Some(label), Mark::Dots(_)) => {
                drawn
                    .label(label)
                    .legend(move |(x, y)| Circle::new((x + 10, y), 4, colour.filled()));
            }
            (Some(label), Mark::Line(stroke)) => {
                let width = match stroke {
                    Stroke::Solid(w) | Stroke::Dashed { width: w, .. } => w,
                };
                drawn.label(label).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(width))
                });
            }
            (None, _) => {}
        }
    }
    if panel.legend {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    Ok(())
}
