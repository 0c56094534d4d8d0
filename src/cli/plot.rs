//! `tact plot …`: PNG line plots of signals from a log written by `tact run --log DIR`.
//!
//! # Command
//!
//! ```text
//! tact plot LOG --signal NAME [--signal NAME …] --out FIG.png
//!           [--from S] [--to S] [--events NAME …] [--title T] [--ylabel L]
//!           [--width W] [--height H]
//! tact plot LOG --figure NAME [--joint J …] [--robot R] [--task T] --out FIG.png
//!           [--from S] [--to S] [--title T] [--width W] [--height H]
//! tact plot LOG --list
//! ```
//!
//! * `LOG` is a log directory (`log.csv` + `header.json`) or a CSV file; a CSV from
//!   another tool works too (first column = time in s).
//! * `--signal` (repeatable) is an exact column name or a glob (`pepper.q.*`,
//!   `*.tau_d.HeadYaw`); each matching numeric column is one line with a legend entry.
//! * `--events` (repeatable) draws string columns: a *state* column (e.g. `fsm.state`)
//!   as shaded spans, one colour per value with the value written in the span and in the
//!   legend; an *event* column (e.g. `event.speech`) as labelled vertical lines.
//! * `--from`/`--to` crop the time axis (seconds, inclusive).
//! * The x axis is "time (s)"; the y label is `--ylabel`, else the signals' unit (`rad`),
//!   else `value (mixed units: rad, N·m)` and then each legend entry names its unit.
//! * `--width`/`--height` in pixels (default 1200 × 700, each 200 … 8000; a figure of
//!   several stacked panels defaults to 250 px of height per panel).
//! * `--figure` draws a thesis figure preset instead of `--signal`s (see [`figures`]):
//!   `contact`, `pbvs`, `tablet-angle`, `contact-residuals`; `--joint`, `--robot` and
//!   `--task` only apply to presets.
//! * `--list` prints the columns (name, kind, unit) and the time span, and draws nothing.
//!
//! The text is drawn with DejaVu Sans, shipped in `assets/fonts/` and built into the
//! binary, so no system font library is needed.
//!
//! Errors are one line on stderr with exit status 1: an unknown signal (with the closest
//! names), a string column given to `--signal` or a numeric one to `--events`, an empty
//! time range (with the span the log covers), an output path that is not a `.png` or
//! cannot be written.

use anyhow::{anyhow, bail, Context, Result};
use clap::Args;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Once;
use tact_framework::log::{ColumnData, ColumnInfo, ColumnKind, LogReader};

mod figures;

/// DejaVu Sans (Bitstream Vera licence, see assets/fonts/DejaVuSans-LICENSE.txt).
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// The family name the font is registered under and every text style asks for.
const FAMILY: &str = "sans-serif";

/// matplotlib's "tab10" palette: distinct on white and familiar from other figures.
const PALETTE: [RGBColor; 10] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0x8c, 0x56, 0x4b),
    RGBColor(0xe3, 0x77, 0xc2),
    RGBColor(0x7f, 0x7f, 0x7f),
    RGBColor(0xbc, 0xbd, 0x22),
    RGBColor(0x17, 0xbe, 0xcf),
];

/// Labels (legend entries, span values, event texts) longer than this are cut.
const MAX_LEGEND_LABEL_CHARS: usize = 48;

/// An event column with more markers than this in the window is drawn without labels.
const MAX_MARKER_LABELS: usize = 40;

/// Arguments of `tact plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// The log directory (holding log.csv and header.json) or a CSV file.
    pub log: PathBuf,
    /// A signal to draw: an exact column name or a glob such as `pepper.q.*`.
    #[arg(
        long = "signal",
        short = 's',
        value_name = "NAME",
        required_unless_present_any = ["list", "figure"],
        conflicts_with = "figure"
    )]
    pub signals: Vec<String>,
    /// A string column to draw as shaded spans (states) or vertical markers (events).
    #[arg(
        long = "events",
        short = 'e',
        value_name = "NAME",
        conflicts_with = "figure"
    )]
    pub events: Vec<String>,
    /// A thesis figure preset: contact (Fig. 1.4/1.5), pbvs (Fig. 4.5), tablet-angle
    /// (Fig. 4.7), contact-residuals (Fig. 4.8–4.9), assistance-positions,
    /// assistance-torques, assistance-force (Ch. 5).
    #[arg(long, value_name = "NAME", value_parser = figures::NAMES)]
    pub figure: Option<String>,
    /// The joint of a contact figure (repeatable for contact-residuals).
    #[arg(long = "joint", short = 'j', value_name = "J")]
    pub joints: Vec<String>,
    /// The robot of a contact figure (default: the contact observer's, else the first).
    #[arg(long, value_name = "R")]
    pub robot: Option<String>,
    /// The PBVS task of the pbvs figure (default: the manifest's first task of type pbvs).
    #[arg(long, value_name = "T")]
    pub task: Option<String>,
    /// Start of the time window, in seconds.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub from: Option<f64>,
    /// End of the time window, in seconds.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub to: Option<f64>,
    /// A title above the plot.
    #[arg(long, value_name = "T")]
    pub title: Option<String>,
    /// The y-axis label (default: from the signals' units).
    #[arg(long, value_name = "L", conflicts_with = "figure")]
    pub ylabel: Option<String>,
    /// The PNG file to write.
    #[arg(
        long,
        short = 'o',
        value_name = "FIG.png",
        required_unless_present = "list"
    )]
    pub out: Option<PathBuf>,
    /// Image width in pixels [default: 1200].
    #[arg(long, value_name = "W")]
    pub width: Option<u32>,
    /// Image height in pixels [default: 700; 250 per panel for a figure of several].
    #[arg(long, value_name = "H")]
    pub height: Option<u32>,
    /// Print the log's columns (name, kind, unit) and time span instead of plotting.
    #[arg(long)]
    pub list: bool,
}

/// Runs `tact plot`.
pub fn run(args: PlotArgs) -> Result<()> {
    let log = LogReader::open(&args.log)
        .with_context(|| format!("cannot read log {}", args.log.display()))?;
    if args.list {
        print_list(&log);
        return Ok(());
    }
    let out = args
        .out
        .as_deref()
        .ok_or_else(|| anyhow!("--out FIG.png is required"))?;
    check_output(out)?;
    for (what, v) in [("--width", args.width), ("--height", args.height)] {
        if let Some(v) = v.filter(|v| !(200..=8000).contains(v)) {
            bail!("{what} {v} is out of range (200 … 8000 pixels)");
        }
    }
    let width = args.width.unwrap_or(1200);
    let rows = time_window(&log, args.from, args.to)?;
    let plot = match &args.figure {
        Some(name) => figures::build(name, &log, rows, &args, width)?,
        None => {
            let preset_only = [
                ("--joint", !args.joints.is_empty()),
                ("--robot", args.robot.is_some()),
                ("--task", args.task.is_some()),
            ];
            if let Some((flag, _)) = preset_only.iter().find(|(_, given)| *given) {
                bail!("{flag} only applies to a --figure preset");
            }
            if args.signals.is_empty() {
                bail!("no --signal given");
            }
            let signals = resolve(&log, &args.signals, false)?;
            let events = resolve(&log, &args.events, true)?;
            Plot::new(&log, &signals, &events, rows, &args, width)?
        }
    };
    // Several stacked panels need more height than one to stay readable.
    let height = args.height.unwrap_or(if plot.panels.len() > 1 {
        (250 * plot.panels.len() as u32).max(700)
    } else {
        700
    });
    register_font()?;
    plot.draw(out, (width, height))
        .with_context(|| format!("cannot write {}", out.display()))
}

/// `--list`: one line per column, then the time span.
fn print_list(log: &LogReader) {
    for c in log.columns() {
        let unit = if c.unit.is_empty() {
            String::new()
        } else {
            format!(" [{}]", c.unit)
        };
        println!("{}\t{}{}", c.name, c.kind.as_str(), unit);
    }
    match (log.time().first(), log.time().last()) {
        (Some(a), Some(b)) => println!("# {} rows, t from {a} to {b} s", log.len()),
        _ => println!("# no rows"),
    }
}

/// Refuses an output that is not a PNG or whose directory does not exist, before any
/// drawing work.
fn check_output(out: &Path) -> Result<()> {
    let is_png = out
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png {
        bail!(
            "{}: only PNG output is supported (use a .png name)",
            out.display()
        );
    }
    if out.is_dir() {
        bail!("{} is a directory, not a file name", out.display());
    }
    let parent = out.parent().filter(|p| !p.as_os_str().is_empty());
    if let Some(dir) = parent {
        if !dir.is_dir() {
            bail!(
                "cannot write {}: directory {} does not exist",
                out.display(),
                dir.display()
            );
        }
    }
    Ok(())
}

/// The column indices the patterns select, in order, without duplicates. Numeric
/// columns for `--signal`, string columns for `--events`; a glob silently skips the
/// other kind, an exact name of the other kind is an error.
fn resolve(log: &LogReader, patterns: &[String], text: bool) -> Result<Vec<usize>> {
    let mut chosen = Vec::new();
    for pattern in patterns {
        let hits = log.select(pattern)?;
        let fitting: Vec<usize> = hits
            .iter()
            .copied()
            .filter(|&i| log.columns()[i].kind.is_text() == text)
            .collect();
        if fitting.is_empty() {
            let c = &log.columns()[hits[0]];
            if text {
                bail!(
                    "{:?} is a numeric column: draw it with --signal, not --events",
                    c.name
                );
            }
            bail!(
                "{:?} is a string ({}) column: draw it with --events, not --signal",
                c.name,
                c.kind.as_str()
            );
        }
        for i in fitting {
            if !chosen.contains(&i) {
                chosen.push(i);
            }
        }
    }
    Ok(chosen)
}

/// The rows inside `[from, to]`, with errors that say what the log does cover.
fn time_window(log: &LogReader, from: Option<f64>, to: Option<f64>) -> Result<Range<usize>> {
    let t = log.time();
    let (Some(&first), Some(&last)) = (t.first(), t.last()) else {
        bail!("the log has no rows");
    };
    for (name, v) in [("--from", from), ("--to", to)] {
        if v.is_some_and(|v| !v.is_finite()) {
            bail!("{name} must be a finite number of seconds");
        }
    }
    let lo = from.unwrap_or(first);
    let hi = to.unwrap_or(last);
    if lo > hi {
        bail!("empty time range: --from {lo} is after --to {hi}");
    }
    // Times never decrease in a log, so the window is one run of rows.
    let start = t.partition_point(|&x| x < lo);
    let end = t.partition_point(|&x| x <= hi);
    if start >= end {
        bail!("empty time range: no samples between {lo} s and {hi} s (the log covers {first} s to {last} s)");
    }
    Ok(start..end)
}

/// Registers the bundled font once per process.
fn register_font() -> Result<()> {
    static ONCE: Once = Once::new();
    let mut ok = true;
    ONCE.call_once(|| {
        ok = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok();
    });
    if ok {
        Ok(())
    } else {
        Err(anyhow!("the bundled font could not be loaded"))
    }
}

/// One line of the plot: its colour, dash and the finite runs of points.
struct Series {
    color: RGBColor,
    dashed: bool,
    runs: Vec<Vec<(f64, f64)>>,
}

/// A shaded span of a state column.
struct Span {
    start: f64,
    end: f64,
    value: String,
    color: RGBColor,
}

/// A vertical marker of an event column.
struct Marker {
    t: f64,
    label: String,
    color: RGBColor,
}

/// A legend line: a line sample, a dashed line sample, or a filled box for a span.
enum Swatch {
    Line(RGBColor),
    Dashed(RGBColor),
    Fill(RGBColor),
}

/// One chart of a figure: lines, shaded spans and markers over the shared time axis, with
/// its own y axis and legend.
struct Panel {
    series: Vec<Series>,
    spans: Vec<Span>,
    markers: Vec<Marker>,
    legend: Vec<(Swatch, String)>,
    y: Range<f64>,
    ylabel: String,
}

/// Everything to draw, computed before touching the image: panels stacked top to bottom
/// over one time axis.
struct Plot {
    panels: Vec<Panel>,
    x: Range<f64>,
    title: Option<String>,
}

/// The time axis of the window: `--from`/`--to` when given, else the rows' span.
fn time_axis(t: &[f64], args: &PlotArgs) -> Range<f64> {
    axis_range(
        args.from.unwrap_or(t[0]),
        args.to.unwrap_or(t[t.len() - 1]),
        false,
    )
}

impl Plot {
    fn new(
        log: &LogReader,
        signals: &[usize],
        events: &[usize],
        rows: Range<usize>,
        args: &PlotArgs,
        width: u32,
    ) -> Result<Self> {
        let t = &log.time()[rows.clone()];
        let x = time_axis(t, args);
        let infos: Vec<&ColumnInfo> = signals.iter().map(|&i| &log.columns()[i]).collect();
        // Units in order of first appearance, so the label follows the --signal order.
        let mut units: Vec<&str> = Vec::new();
        for c in &infos {
            if !c.unit.is_empty() && !units.contains(&c.unit.as_str()) {
                units.push(&c.unit);
            }
        }
        let mixed = units.len() > 1;
        let ylabel = match (&args.ylabel, units.len()) {
            (Some(l), _) => l.clone(),
            (None, 0) => "value".to_string(),
            (None, 1) => units[0].to_string(),
            (None, _) => format!("value (mixed units: {})", units.join(", ")),
        };

        // About four points per pixel column is as much as a line plot can show.
        let budget = (width as usize).saturating_mul(4);
        let mut series = Vec::new();
        let mut legend = Vec::new();
        let (mut ymin, mut ymax) = (f64::INFINITY, f64::NEG_INFINITY);
        for (k, &index) in signals.iter().enumerate() {
            let Some((info, ColumnData::Number(values))) = log.column_at(index) else {
                continue;
            };
            let values = &values[rows.clone()];
            let runs = finite_runs(t, values, budget);
            for &(_, v) in runs.iter().flatten() {
                ymin = ymin.min(v);
                ymax = ymax.max(v);
            }
            let mut label = shorten(&info.name);
            if mixed && !info.unit.is_empty() {
                label = format!("{label} [{}]", info.unit);
            }
            if runs.is_empty() {
                label.push_str(" (no data)");
            }
            let color = PALETTE[k % PALETTE.len()];
            // Past ten series the colours repeat, so the repeats are dashed.
            let dashed = (k / PALETTE.len()) % 2 == 1;
            legend.push((
                if dashed {
                    Swatch::Dashed(color)
                } else {
                    Swatch::Line(color)
                },
                label,
            ));
            series.push(Series {
                color,
                dashed,
                runs,
            });
        }
        if !ymin.is_finite() {
            bail!("the selected signals have no finite value in the time range");
        }
        let y = axis_range(ymin, ymax, true);

        let (spans, markers) = events_of(log, events, t, rows.clone(), &x, &mut legend);
        let panel = Panel {
            series,
            spans,
            markers,
            legend,
            y,
            ylabel,
        };
        Ok(Self {
            panels: vec![panel],
            x,
            title: args.title.clone(),
        })
    }

    fn draw(&self, out: &Path, size: (u32, u32)) -> Result<()> {
        let root = BitMapBackend::new(out, size).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        // Text and margins grow with the image (sizes below are for 700 px), but not
        // below 60 %, where text would become unreadable.
        let scale = (f64::from(size.1.min(size.0)) / 700.0).max(0.6);
        let font = |pt: f64| (FAMILY, (pt * scale).round()).into_font();

        let root = match &self.title {
            Some(title) => root
                .titled(title, font(22.0).color(&BLACK))
                .map_err(draw_error)?,
            None => root,
        };
        // One legend width for all panels, so that their time axes line up.
        let legend_width = self
            .panels
            .iter()
            .map(|p| p.legend_width(&font(14.0), size.0))
            .max()
            .unwrap_or(0);
        let areas = root.split_evenly((self.panels.len().max(1), 1));
        for (k, (panel, area)) in self.panels.iter().zip(&areas).enumerate() {
            let bottom = k + 1 == self.panels.len();
            panel.draw(area, &self.x, legend_width, scale, bottom)?;
        }
        root.present().map_err(draw_error)?;
        Ok(())
    }
}

impl Panel {
    /// Draws the panel into `area`; only the bottom panel names the time axis.
    fn draw(
        &self,
        area: &DrawingArea<BitMapBackend<'_>, Shift>,
        x: &Range<f64>,
        legend_width: u32,
        scale: f64,
        bottom: bool,
    ) -> Result<()> {
        let font = |pt: f64| (FAMILY, (pt * scale).round()).into_font();
        let (width, _) = area.dim_in_pixel();
        let (chart_area, legend_area) = area.split_horizontally(width.saturating_sub(legend_width));

        let mut chart = ChartBuilder::on(&chart_area)
            .margin((12.0 * scale) as u32)
            .x_label_area_size((if bottom { 50.0 } else { 30.0 } * scale) as u32)
            .y_label_area_size((80.0 * scale) as u32)
            .build_cartesian_2d(x.clone(), self.y.clone())
            .map_err(draw_error)?;
        // About one tick label per 70 px across and 50 px up: plotters' default of ten
        // crowds small images.
        let (plot_w, plot_h) = chart.plotting_area().dim_in_pixel();
        let ticks = |px: u32, per: f64| ((f64::from(px) / (per * scale)) as usize).clamp(3, 12);
        chart
            .configure_mesh()
            .x_labels(ticks(plot_w, 70.0))
            .y_labels(ticks(plot_h, 40.0))
            .x_desc(if bottom { "time (s)" } else { "" })
            .y_desc(self.ylabel.as_str())
            .axis_desc_style(font(17.0))
            .label_style(font(14.0))
            // Major grid lines only: minor ones would hatch the shaded spans.
            .light_line_style(TRANSPARENT)
            .bold_line_style(RGBColor(0xd8, 0xd8, 0xd8))
            .draw()
            .map_err(draw_error)?;

        // Spans first, so the lines are drawn over them.
        let (y0, y1) = (self.y.start, self.y.end);
        for span in &self.spans {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(span.start, y0), (span.end, y1)],
                    span.color.mix(0.18).filled(),
                )))
                .map_err(draw_error)?;
            // The value is written in the span when it fits.
            let label_style = font(12.0).color(&span.color.mix(0.9));
            let (px0, _) = chart.backend_coord(&(span.start, y1));
            let (px1, _) = chart.backend_coord(&(span.end, y1));
            let fits = label_style
                .font
                .box_size(&span.value)
                .is_ok_and(|(w, _)| i64::from(w) + 8 < i64::from(px1 - px0));
            if fits {
                let y_text = y1 - (y1 - y0) * 0.01;
                chart
                    .draw_series(std::iter::once(Text::new(
                        span.value.clone(),
                        (span.start, y_text),
                        label_style.pos(Pos::new(HPos::Left, VPos::Top)),
                    )))
                    .map_err(draw_error)?;
            }
        }
        for marker in &self.markers {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(marker.t, y0), (marker.t, y1)],
                    marker.color.stroke_width(1),
                )))
                .map_err(draw_error)?;
            if !marker.label.is_empty() {
                // Read bottom to top, ending just below the top edge, right of the line;
                // rotated text starts at its anchor, so the anchor sits one text length
                // below the top.
                let label_font = font(12.0);
                let (length, thickness) = label_font.box_size(&marker.label).unwrap_or((0, 0));
                let style = label_font
                    .transform(FontTransform::Rotate270)
                    .color(&marker.color);
                let offset = (thickness as i32 / 2 + 3, length as i32 + 6);
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at((marker.t, y1))
                            + Text::new(marker.label.clone(), offset, style),
                    ))
                    .map_err(draw_error)?;
            }
        }
        for s in &self.series {
            let width = (2.0 * scale).round().max(1.0) as u32;
            let style = s.color.stroke_width(width);
            for run in &s.runs {
                if s.dashed {
                    chart
                        .draw_series(DashedLineSeries::new(run.iter().copied(), 8, 5, style))
                        .map_err(draw_error)?;
                } else {
                    chart
                        .draw_series(LineSeries::new(run.iter().copied(), style))
                        .map_err(draw_error)?;
                }
                // A single point is no line; a dot shows it.
                if run.len() == 1 {
                    chart
                        .draw_series(std::iter::once(Circle::new(run[0], 3, s.color.filled())))
                        .map_err(draw_error)?;
                }
            }
        }
        self.draw_legend(&legend_area, &font(14.0), scale)?;
        Ok(())
    }

    /// Pixels to reserve right of the chart for the legend.
    fn legend_width(&self, font: &FontDesc<'_>, image_width: u32) -> u32 {
        let widest = self
            .legend
            .iter()
            .filter_map(|(_, l)| font.box_size(l).ok())
            .map(|(w, _)| w)
            .max()
            .unwrap_or(0);
        (widest + 70).min(image_width * 2 / 5)
    }

    fn draw_legend(
        &self,
        area: &DrawingArea<BitMapBackend<'_>, Shift>,
        font: &FontDesc<'_>,
        scale: f64,
    ) -> Result<()> {
        let (_, height) = area.dim_in_pixel();
        let row = (22.0 * scale).max(14.0) as i32;
        let top = (20.0 * scale) as i32;
        let fits = ((height as i32 - top) / row).max(1) as usize;
        let (shown, more) = if self.legend.len() > fits {
            (fits - 1, self.legend.len() - (fits - 1))
        } else {
            (self.legend.len(), 0)
        };
        let text = font.color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center));
        for (i, (swatch, label)) in self.legend.iter().take(shown).enumerate() {
            let y = top + i as i32 * row + row / 2;
            let (x0, x1) = (8, 38);
            match swatch {
                Swatch::Line(c) => area
                    .draw(&PathElement::new(vec![(x0, y), (x1, y)], c.stroke_width(3)))
                    .map_err(draw_error)?,
                Swatch::Dashed(c) => area
                    .draw(&DashedPathElement::new(
                        vec![(x0, y), (x1, y)],
                        6,
                        4,
                        c.stroke_width(3),
                    ))
                    .map_err(draw_error)?,
                Swatch::Fill(c) => area
                    .draw(&Rectangle::new(
                        [(x0, y - row / 3), (x1, y + row / 3)],
                        c.mix(0.3).filled(),
                    ))
                    .map_err(draw_error)?,
            }
            area.draw(&Text::new(label.as_str(), (x1 + 8, y), text.clone()))
                .map_err(draw_error)?;
        }
        if more > 0 {
            let y = top + shown as i32 * row + row / 2;
            area.draw(&Text::new(format!("… and {more} more"), (8, y), text))
                .map_err(draw_error)?;
        }
        Ok(())
    }
}

/// The spans of state columns and markers of event columns inside the window, adding
/// their legend entries.
fn events_of(
    log: &LogReader,
    events: &[usize],
    t: &[f64],
    rows: Range<usize>,
    x: &Range<f64>,
    legend: &mut Vec<(Swatch, String)>,
) -> (Vec<Span>, Vec<Marker>) {
    let mut spans = Vec::new();
    let mut markers = Vec::new();
    // One colour counter across all state columns, so two columns' spans differ.
    let mut next_color = 0usize;
    for &index in events {
        let Some((info, ColumnData::Text(values))) = log.column_at(index) else {
            continue;
        };
        let values = &values[rows.clone()];
        if info.kind == ColumnKind::Event {
            let color = RGBColor(0x44, 0x44, 0x44);
            let first = markers.len();
            for (&ti, v) in t.iter().zip(values) {
                if !v.is_empty() {
                    markers.push(Marker {
                        t: ti,
                        label: shorten(v),
                        color,
                    });
                }
            }
            // Past a few dozen, labels only pile up on each other: keep just the lines.
            if markers.len() - first > MAX_MARKER_LABELS {
                markers[first..].iter_mut().for_each(|m| m.label.clear());
            }
            if markers.len() > first {
                legend.push((Swatch::Line(color), shorten(&info.name)));
            }
            continue;
        }
        // A state: one span per run of equal non-empty values, ending where the next
        // value starts (or at the window's end).
        let mut seen: Vec<(String, RGBColor)> = Vec::new();
        let mut i = 0;
        while i < values.len() {
            let value = &values[i];
            let mut j = i + 1;
            while j < values.len() && values[j] == *value {
                j += 1;
            }
            if !value.is_empty() {
                let color = match seen.iter().find(|(v, _)| v == value) {
                    Some((_, c)) => *c,
                    None => {
                        let c = PALETTE[next_color % PALETTE.len()];
                        next_color += 1;
                        seen.push((value.clone(), c));
                        c
                    }
                };
                let end = if j < values.len() { t[j] } else { x.end };
                spans.push(Span {
                    start: t[i].max(x.start),
                    end,
                    value: shorten(value),
                    color,
                });
            }
            i = j;
        }
        for (value, color) in seen {
            legend.push((
                Swatch::Fill(color),
                shorten(&format!("{} = {value}", info.name)),
            ));
        }
    }
    (spans, markers)
}

/// The points of a column as runs of finite values (a `NaN` breaks the line), each
/// thinned to about `budget` points over the whole window.
fn finite_runs(t: &[f64], v: &[f64], budget: usize) -> Vec<Vec<(f64, f64)>> {
    let total = v.iter().filter(|x| x.is_finite()).count();
    let mut runs = Vec::new();
    let mut i = 0;
    while i < v.len() {
        if !v[i].is_finite() {
            i += 1;
            continue;
        }
        let start = i;
        while i < v.len() && v[i].is_finite() {
            i += 1;
        }
        let share = if total > budget {
            (budget * (i - start)).div_ceil(total).max(2)
        } else {
            i - start
        };
        runs.push(thin(&t[start..i], &v[start..i], share));
    }
    runs
}

/// Keeps at most about `target` points of a run: the run is cut into buckets and each
/// keeps its first, lowest, highest and last point in time order, so spikes survive.
fn thin(t: &[f64], v: &[f64], target: usize) -> Vec<(f64, f64)> {
    if t.len() <= target {
        return t.iter().copied().zip(v.iter().copied()).collect();
    }
    let buckets = (target / 4).max(1);
    let mut out = Vec::with_capacity(buckets * 4);
    let len = t.len();
    for b in 0..buckets {
        let (lo, hi) = (b * len / buckets, ((b + 1) * len / buckets).min(len));
        if lo >= hi {
            continue;
        }
        let slice = &v[lo..hi];
        let arg = |better: fn(f64, f64) -> bool| {
            (0..slice.len()).fold(0, |best, k| {
                if better(slice[k], slice[best]) {
                    k
                } else {
                    best
                }
            })
        };
        let mut keep = [0, arg(|a, b| a < b), arg(|a, b| a > b), slice.len() - 1];
        keep.sort_unstable();
        let mut last = usize::MAX;
        for k in keep {
            if k != last {
                out.push((t[lo + k], v[lo + k]));
                last = k;
            }
        }
    }
    out
}

/// A range with a margin; a degenerate one (all values equal) is widened so the axis
/// has ticks.
fn axis_range(lo: f64, hi: f64, margin: bool) -> Range<f64> {
    let span = hi - lo;
    if span <= 0.0 || !span.is_finite() {
        let pad = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        return (lo - pad)..(hi + pad);
    }
    if margin {
        (lo - span * 0.05)..(hi + span * 0.05)
    } else {
        lo..hi
    }
}

/// Cuts a legend or span label to a readable length.
fn shorten(s: &str) -> String {
    // Line breaks would break the one-line layout of labels.
    let one_line: String = s
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    if one_line.chars().count() <= MAX_LEGEND_LABEL_CHARS {
        one_line
    } else {
        let cut: String = one_line.chars().take(MAX_LEGEND_LABEL_CHARS - 1).collect();
        format!("{cut}…")
    }
}

/// plotters' drawing errors carry the backend's error; the message is what matters.
fn draw_error<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> anyhow::Error {
    anyhow!("{e}")
}
