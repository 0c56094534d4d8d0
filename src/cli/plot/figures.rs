//! `tact plot LOG --figure NAME`: the thesis figures, drawn from a run log in one command.
//!
//! * `contact --joint J [--robot R]` (Fig. 1.4/1.5): three stacked panels, in degrees:
//!   `R.q_d.J` and `R.q.J`; the tracking error ε (`contact.R.J.error`) and the expected
//!   error ε_exp (`contact.R.J.expected`); the filtered residual r (`contact.R.J.residual`)
//!   with ±δ dashed. The robot's scripted touches (`[[simulation.touches]]`, from `start`
//!   for `duration`) are shaded in every panel.
//! * `pbvs [--task T]` (Fig. 4.5): the PBVS task's error `task.T.error.0…5` (linear first):
//!   translation x, y, z (m) over rotation θu x, y, z (rad), components that are zero on
//!   every row left out (a planar base masks z, rx, ry), with the FSM states shaded. The
//!   task defaults to the manifest's first `[[tasks]]` of type `pbvs`, else the first one
//!   declared with that type in a state's `tasks` table.
//! * `tablet-angle` (Fig. 4.7): `intent.head_to_tablet_angle` (rad, drawn in degrees) with
//!   the FSM states.
//! * `contact-residuals [--joint J …] [--robot R]` (Fig. 4.8–4.9): the filtered residuals
//!   `contact.R.J.residual` (degrees) of the given joints, by default every residual column
//!   of the log (of robot R if given), with ±δ dashed and the FSM states.
//!
//! δ comes from the manifest saved in `header.json`: the robot's `ContactObserver`
//! `threshold_deg`, or `threshold` (rad); 2.5° when there is none. The robot defaults to
//! the contact observer's `robot`, else the log's first robot.
//!
//! A missing column is an error naming the column and the manifest setting that logs it
//! (datastore values need `[log] datastore` or `datastore_prefixes`).

use super::{
    axis_range, events_of, finite_runs, shorten, time_axis, Panel, Plot, PlotArgs, Series, Span,
    Swatch, PALETTE,
};
use anyhow::{anyhow, bail, Result};
use plotters::style::RGBColor;
use std::ops::Range;
use tact_framework::log::LogReader;
use toml::{Table, Value};

/// The presets `--figure` accepts.
pub(super) const NAMES: [&str; 7] = [
    "contact",
    "pbvs",
    "tablet-angle",
    "contact-residuals",
    assistance::NAMES[0],
    assistance::NAMES[1],
    assistance::NAMES[2],
];

#[path = "assistance.rs"]
mod assistance;

/// The contact observer's default threshold (degrees), as in its module.
const DEFAULT_THRESHOLD_DEG: f64 = 2.5;

/// Threshold lines are red; data lines skip that colour so they cannot be confused.
const THRESHOLD_COLOR: RGBColor = PALETTE[3];

/// Touch windows are shaded grey, apart from the FSM state colours.
const TOUCH_COLOR: RGBColor = RGBColor(0x60, 0x60, 0x60);

/// The datastore key of the head-to-tablet angle (rad).
const TABLET_ANGLE: &str = "intent.head_to_tablet_angle";

/// Builds the figure `name` over the window `rows`.
pub(super) fn build(
    name: &str,
    log: &LogReader,
    rows: Range<usize>,
    args: &PlotArgs,
    width: u32,
) -> Result<Plot> {
    let ctx = Context::new(log, rows, args, width);
    let panels = match name {
        "contact" => ctx.contact()?,
        "pbvs" => ctx.pbvs()?,
        "tablet-angle" => ctx.tablet_angle()?,
        "contact-residuals" => ctx.contact_residuals()?,
        n if assistance::NAMES.contains(&n) => ctx.assistance(n)?,
        other => bail!("unknown figure '{other}'; figures: {}", NAMES.join(", ")),
    };
    Ok(Plot {
        panels,
        x: ctx.x.clone(),
        title: args.title.clone(),
    })
}

/// What every preset reads: the log window, the manifest saved with it, the options.
struct Context<'a> {
    log: &'a LogReader,
    rows: Range<usize>,
    t: &'a [f64],
    x: Range<f64>,
    budget: usize,
    manifest: Option<Table>,
    args: &'a PlotArgs,
}

impl<'a> Context<'a> {
    fn new(log: &'a LogReader, rows: Range<usize>, args: &'a PlotArgs, width: u32) -> Self {
        let t = &log.time()[rows.clone()];
        // A log written by another tool may have no manifest; presets then use defaults.
        let manifest = log
            .metadata()
            .and_then(|m| m.get("manifest"))
            .and_then(|m| m.as_str())
            .and_then(|text| toml::from_str::<Table>(text).ok());
        Context {
            log,
            x: time_axis(t, args),
            t,
            rows,
            budget: (width as usize).saturating_mul(4),
            manifest,
            args,
        }
    }

    /// The window of numeric column `name`, or an error saying how to get it logged.
    fn column(&self, name: &str, hint: &str) -> Result<&'a [f64]> {
        match self.log.numbers(name) {
            Some(v) => Ok(&v[self.rows.clone()]),
            None => bail!("the log has no numeric column `{name}`: {hint}"),
        }
    }

    fn array(&self, key: &str) -> &[Value] {
        self.manifest
            .as_ref()
            .and_then(|m| m.get(key))
            .and_then(Value::as_array)
            .map_or(&[], Vec::as_slice)
    }

    /// The manifest's contact observer tables that observe `robot` (or any robot when
    /// `robot` is `None`).
    fn contact_observers(&self, robot: Option<&str>) -> Vec<&Table> {
        self.array("observers")
            .iter()
            .filter_map(Value::as_table)
            .filter(|o| o.get("type").and_then(Value::as_str) == Some("ContactObserver"))
            .filter(|o| {
                robot.is_none_or(|r| {
                    o.get("robot")
                        .and_then(Value::as_str)
                        .is_none_or(|x| x == r)
                })
            })
            .collect()
    }

    /// `--robot`, else the contact observer's robot, else the log's first robot.
    fn robot(&self) -> Result<String> {
        if let Some(r) = &self.args.robot {
            return Ok(r.clone());
        }
        let observed = self
            .contact_observers(None)
            .first()
            .and_then(|o| o.get("robot"))
            .and_then(Value::as_str)
            .map(str::to_string);
        let first = self
            .log
            .metadata()
            .and_then(|m| m.get("robots"))
            .and_then(|r| r.get(0))
            .and_then(|r| r.get("name"))
            .and_then(|n| n.as_str())
            .map(str::to_string);
        observed
            .or(first)
            .ok_or_else(|| anyhow!("the log names no robot: give --robot R"))
    }

    /// δ for `robot` in degrees, and where it came from.
    fn threshold_deg(&self, robot: &str) -> Result<(f64, &'static str)> {
        let Some(o) = self.contact_observers(Some(robot)).into_iter().next() else {
            return Ok((DEFAULT_THRESHOLD_DEG, "default"));
        };
        let number = |key: &str| -> Result<Option<f64>> {
            match o.get(key) {
                None => Ok(None),
                Some(Value::Float(f)) => Ok(Some(*f)),
                Some(Value::Integer(i)) => Ok(Some(*i as f64)),
                Some(other) => {
                    bail!("the manifest's ContactObserver has `{key}` = {other}, not a number")
                }
            }
        };
        Ok(match (number("threshold_deg")?, number("threshold")?) {
            (Some(d), _) => (d, "manifest threshold_deg"),
            (None, Some(r)) => (r.to_degrees(), "manifest threshold"),
            (None, None) => (DEFAULT_THRESHOLD_DEG, "default"),
        })
    }

    /// The `[[simulation.touches]]` windows on `robot`: (start, end, frame).
    fn touches(&self, robot: &str) -> Vec<(f64, f64, String)> {
        let Some(sim) = self
            .manifest
            .as_ref()
            .and_then(|m| m.get("simulation"))
            .and_then(Value::as_table)
        else {
            return Vec::new();
        };
        let num = |t: &Table, k: &str| match t.get(k) {
            Some(Value::Float(f)) => Some(*f),
            Some(Value::Integer(i)) => Some(*i as f64),
            _ => None,
        };
        sim.get("touches")
            .and_then(Value::as_array)
            .map_or(&[][..], Vec::as_slice)
            .iter()
            .filter_map(Value::as_table)
            .filter(|t| t.get("robot").and_then(Value::as_str) == Some(robot))
            .filter_map(|t| {
                let start = num(t, "start")?;
                let duration = num(t, "duration")?;
                let frame = t.get("frame").and_then(Value::as_str).unwrap_or("?");
                Some((start, start + duration, frame.to_string()))
            })
            .collect()
    }

    /// A panel builder over this window.
    fn panel(&self, ylabel: &str) -> PanelBuilder<'_, 'a> {
        PanelBuilder {
            ctx: self,
            panel: Panel {
                series: Vec::new(),
                spans: Vec::new(),
                markers: Vec::new(),
                legend: Vec::new(),
                y: 0.0..1.0,
                ylabel: ylabel.to_string(),
            },
            colors: 0,
            range: (f64::INFINITY, f64::NEG_INFINITY),
            empty: Vec::new(),
        }
    }

    fn datastore_hint(key: &str, producer: &str) -> String {
        format!("add \"{key}\" to `[log] datastore` in the manifest ({producer})")
    }

    /// Fig. 1.4/1.5: joint trajectories, ε and ε_exp, the residual with ±δ.
    fn contact(&self) -> Result<Vec<Panel>> {
        let joint = match self.args.joints.as_slice() {
            [j] => j.as_str(),
            [] => bail!("--figure contact needs --joint J (the joint to show)"),
            _ => bail!("--figure contact shows one joint: give a single --joint"),
        };
        let robot = self.robot()?;
        let joint_hint = || {
            let prefix = format!("{robot}.q.");
            let joints: Vec<&str> = self
                .log
                .columns()
                .iter()
                .filter_map(|c| c.name.strip_prefix(&prefix))
                .collect();
            if joints.is_empty() {
                format!("the log has no joints of robot '{robot}' (give --robot R)")
            } else {
                format!(
                    "robot '{robot}' has no logged joint '{joint}'; joints: {}",
                    joints.join(", ")
                )
            }
        };
        let q_d = self.column(&format!("{robot}.q_d.{joint}"), &joint_hint())?;
        let q = self.column(&format!("{robot}.q.{joint}"), &joint_hint())?;
        let observer = format!(
            "or `datastore_prefixes = [\"contact.{robot}.\"]`; a ContactObserver on robot \
             '{robot}' observing '{joint}' publishes it"
        );
        let key = |what: &str| format!("contact.{robot}.{joint}.{what}");
        let error = self.column(
            &key("error"),
            &Self::datastore_hint(&key("error"), &observer),
        )?;
        let expected = self.column(
            &key("expected"),
            &Self::datastore_hint(&key("expected"), &observer),
        )?;
        let residual = self.column(
            &key("residual"),
            &Self::datastore_hint(&key("residual"), &observer),
        )?;
        let (delta, source) = self.threshold_deg(&robot)?;
        let touches = self.touches(&robot);

        let mut top = self.panel("joint angle (deg)");
        top.line(
            &format!("q_d {joint}"),
            &format!("{robot}.q_d.{joint}"),
            q_d,
            true,
        );
        top.line(
            &format!("q {joint}"),
            &format!("{robot}.q.{joint}"),
            q,
            true,
        );
        let mut middle = self.panel("tracking error (deg)");
        middle.line("ε = q_d − q", &key("error"), error, true);
        middle.line("ε_exp (model)", &key("expected"), expected, true);
        let mut bottom = self.panel("residual r (deg)");
        bottom.line(
            &format!("r {joint} (filtered)"),
            &key("residual"),
            residual,
            true,
        );
        bottom.thresholds(delta, &format!("±δ = {}° ({source})", short(delta)));
        let mut panels = Vec::new();
        for mut p in [top, middle, bottom] {
            p.touches(&touches);
            panels.push(p.finish()?);
        }
        Ok(panels)
    }

    /// The PBVS task to plot: `--task`, else the manifest's first of type pbvs.
    fn pbvs_task(&self) -> Result<String> {
        if let Some(t) = &self.args.task {
            return Ok(t.clone());
        }
        let is_pbvs = |t: &Table| t.get("type").and_then(Value::as_str) == Some("pbvs");
        let default = self
            .array("tasks")
            .iter()
            .filter_map(Value::as_table)
            .find(|t| is_pbvs(t))
            .and_then(|t| t.get("name"))
            .and_then(Value::as_str)
            .map(str::to_string);
        if let Some(name) = default {
            return Ok(name);
        }
        let states = self
            .manifest
            .as_ref()
            .and_then(|m| m.get("states"))
            .and_then(Value::as_table);
        for state in states.into_iter().flat_map(|s| s.values()) {
            let tasks = state.get("tasks").and_then(Value::as_table);
            for (name, t) in tasks.into_iter().flatten() {
                if t.as_table().is_some_and(is_pbvs) {
                    return Ok(name.clone());
                }
            }
        }
        bail!(
            "the log's manifest has no task of type pbvs (in [[tasks]] or a state's `tasks`): \
             give --task T"
        )
    }

    /// Fig. 4.5: PBVS translation and rotation errors with the FSM states.
    fn pbvs(&self) -> Result<Vec<Panel>> {
        let task = self.pbvs_task()?;
        let hint = format!(
            "the run logs `task.{task}.error.0…5` for a task of at most 6 rows present at the \
             start ([[tasks]]) or declared in a state's `tasks` table"
        );
        let names = ["x", "y", "z", "θu x", "θu y", "θu z"];
        let mut columns = Vec::new();
        for i in 0..6 {
            columns.push(self.column(&format!("task.{task}.error.{i}"), &hint)?);
        }
        if self.log.index_of(&format!("task.{task}.error.6")).is_some() {
            bail!("task '{task}' has more than 6 error rows: not a PBVS task");
        }
        let mut panels = Vec::new();
        for (range, ylabel) in [
            (0..3, "translation error (m)"),
            (3..6, "rotation error (rad)"),
        ] {
            let mut p = self.panel(ylabel);
            // A masked component (zero on every row) only adds a flat line at 0.
            let shown: Vec<usize> = range
                .clone()
                .filter(|&i| columns[i].iter().any(|v| v.is_finite() && *v != 0.0))
                .collect();
            let shown = if shown.is_empty() {
                range.collect()
            } else {
                shown
            };
            for i in shown {
                let column = format!("task.{task}.error.{i}");
                p.line(&format!("{task} {}", names[i]), &column, columns[i], false);
            }
            p.fsm_states();
            panels.push(p.finish()?);
        }
        Ok(panels)
    }

    /// Fig. 4.7: the head-to-tablet angle with the FSM states.
    fn tablet_angle(&self) -> Result<Vec<Panel>> {
        let angle = self.column(
            TABLET_ANGLE,
            &Self::datastore_hint(TABLET_ANGLE, "the face-to-tablet angle in rad"),
        )?;
        let mut p = self.panel("head to tablet angle (deg)");
        p.line("head to tablet angle", TABLET_ANGLE, angle, true);
        p.fsm_states();
        Ok(vec![p.finish()?])
    }

    /// Fig. 4.8–4.9: residuals of the chosen joints with ±δ and the FSM states.
    fn contact_residuals(&self) -> Result<Vec<Panel>> {
        // (robot, joint, values)
        let mut chosen: Vec<(String, String, &[f64])> = Vec::new();
        if self.args.joints.is_empty() {
            for c in self.log.columns() {
                let Some(rest) = c.name.strip_prefix("contact.") else {
                    continue;
                };
                let Some(rest) = rest.strip_suffix(".residual") else {
                    continue;
                };
                let Some((robot, joint)) = rest.split_once('.') else {
                    continue;
                };
                if self.args.robot.as_deref().is_some_and(|r| r != robot) {
                    continue;
                }
                let values = self.column(&c.name, "")?;
                chosen.push((robot.to_string(), joint.to_string(), values));
            }
            if chosen.is_empty() {
                let robot = self.robot().unwrap_or_else(|_| "<robot>".into());
                bail!(
                    "the log has no `contact.{robot}.<joint>.residual` column: add the keys to \
                     `[log] datastore` in the manifest, or `datastore_prefixes = \
                     [\"contact.{robot}.\"]` (published by a ContactObserver)"
                );
            }
        } else {
            let robot = self.robot()?;
            for joint in &self.args.joints {
                let key = format!("contact.{robot}.{joint}.residual");
                let hint = Self::datastore_hint(
                    &key,
                    &format!("or `datastore_prefixes = [\"contact.{robot}.\"]`; a ContactObserver on robot '{robot}' publishes it"),
                );
                let values = self.column(&key, &hint)?;
                chosen.push((robot.clone(), joint.clone(), values));
            }
        }
        let several_robots = chosen.iter().any(|(r, _, _)| *r != chosen[0].0);
        let mut p = self.panel("residual r (deg)");
        for (robot, joint, values) in &chosen {
            let label = if several_robots {
                format!("{robot} {joint}")
            } else {
                joint.clone()
            };
            let column = format!("contact.{robot}.{joint}.residual");
            p.line(&label, &column, values, true);
        }
        // One pair of lines per distinct threshold among the robots shown.
        let mut robots: Vec<&str> = chosen.iter().map(|(r, _, _)| r.as_str()).collect();
        robots.dedup();
        let mut drawn: Vec<f64> = Vec::new();
        for robot in robots {
            let (delta, source) = self.threshold_deg(robot)?;
            if !drawn.contains(&delta) {
                drawn.push(delta);
                p.thresholds(delta, &format!("±δ = {}° ({source})", short(delta)));
            }
        }
        p.fsm_states();
        Ok(vec![p.finish()?])
    }
}

/// Collects one panel's lines, threshold lines and shaded spans.
struct PanelBuilder<'c, 'a> {
    ctx: &'c Context<'a>,
    panel: Panel,
    colors: usize,
    range: (f64, f64),
    /// Columns drawn without a single finite value in the window.
    empty: Vec<String>,
}

impl PanelBuilder<'_, '_> {
    /// The next data colour, never the threshold red.
    fn next_color(&mut self) -> RGBColor {
        let mut c = PALETTE[self.colors % PALETTE.len()];
        if c == THRESHOLD_COLOR {
            self.colors += 1;
            c = PALETTE[self.colors % PALETTE.len()];
        }
        self.colors += 1;
        c
    }

    /// A line of column `column`'s window `values` (rad drawn in degrees when `degrees`).
    fn line(&mut self, label: &str, column: &str, values: &[f64], degrees: bool) {
        let scaled: Vec<f64> = if degrees {
            values.iter().map(|v| v.to_degrees()).collect()
        } else {
            values.to_vec()
        };
        let runs = finite_runs(self.ctx.t, &scaled, self.ctx.budget);
        for &(_, v) in runs.iter().flatten() {
            self.range = (self.range.0.min(v), self.range.1.max(v));
        }
        let color = self.next_color();
        let mut label = shorten(label);
        if runs.is_empty() {
            label.push_str(" (no data)");
            self.empty.push(column.to_string());
        }
        self.panel.legend.push((Swatch::Line(color), label));
        self.panel.series.push(Series {
            color,
            dashed: false,
            runs,
        });
    }

    /// Dashed red lines at ±`delta` across the window, with one legend entry.
    fn thresholds(&mut self, delta: f64, label: &str) {
        let x = &self.ctx.x;
        for y in [delta, -delta] {
            self.range = (self.range.0.min(y), self.range.1.max(y));
            self.panel.series.push(Series {
                color: THRESHOLD_COLOR,
                dashed: true,
                runs: vec![vec![(x.start, y), (x.end, y)]],
            });
        }
        self.panel
            .legend
            .push((Swatch::Dashed(THRESHOLD_COLOR), shorten(label)));
    }

    /// Shades the touch windows that overlap the time axis.
    fn touches(&mut self, touches: &[(f64, f64, String)]) {
        let x = &self.ctx.x;
        let mut any = false;
        for (start, end, frame) in touches {
            if *end < x.start || *start > x.end {
                continue;
            }
            any = true;
            self.panel.spans.push(Span {
                start: start.max(x.start),
                end: end.min(x.end),
                value: format!("touch {frame}"),
                color: TOUCH_COLOR,
            });
        }
        if any {
            self.panel.legend.push((
                Swatch::Fill(TOUCH_COLOR),
                "touches ([[simulation.touches]])".into(),
            ));
        }
    }

    /// Shades the FSM states (`fsm.state`), when the log has them.
    fn fsm_states(&mut self) {
        let Some(index) = self.ctx.log.index_of("fsm.state") else {
            return;
        };
        let (spans, markers) = events_of(
            self.ctx.log,
            &[index],
            self.ctx.t,
            self.ctx.rows.clone(),
            &self.ctx.x,
            &mut self.panel.legend,
        );
        self.panel.spans.extend(spans);
        self.panel.markers.extend(markers);
    }

    /// The panel with its y range, or an error when nothing in it has a value.
    fn finish(mut self) -> Result<Panel> {
        let (lo, hi) = self.range;
        if !lo.is_finite() {
            bail!(
                "no finite value of {} in the time range (a datastore column is NaN while its \
                 entry is absent or not an f64/bool)",
                self.empty.join(", ")
            );
        }
        self.panel.y = axis_range(lo, hi, true);
        Ok(self.panel)
    }
}

/// `x` with at most 3 decimals and no trailing zeros (0.859, 2.5), for legends.
fn short(x: f64) -> String {
    let s = format!("{x:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}
