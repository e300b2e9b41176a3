//! The figures a study folder adds: the imitation recording (figure 8, the paper's
//! Fig. 3A–B), the questionnaires (figure 9, Fig. 5) and the training-run curves drawn
//! beside figure 7's bars (Fig. 4). Line charts go through [`line_chart`]; bars through
//! the shared [`bar_chart`].

use std::iter::once;

use bomi_core::analysis::{preference_counts, tlx_scores, ImitationTrace, TRIAL_CONDITIONS};
use bomi_core::eval::MeanSd;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::figures::{
    anchored, bar_chart, draw_title, font, keyed, legend, nice_step, no_data, render, robot_colour,
    ticks, Area, Bar, BarChart, DrawResult, Figure, AXIS, GRID, MUTED, W,
};
use super::statistics::Groups;
use super::{fmt_dec, ReportError, View};

/// A light fill for the manoeuvre bands.
const BAND: RGBColor = RGBColor(236, 238, 242);

/// One line of a line chart.
struct Line {
    colour: RGBColor,
    points: Vec<(f64, f64)>,
    /// Draw a dot at every point (few points: runs).
    dots: bool,
}

/// A line chart over a numeric x axis, with optional labelled bands.
struct LineChart<'t> {
    title: String,
    x: (f64, f64),
    x_ticks: Vec<f64>,
    x_fmt: &'t dyn Fn(f64) -> String,
    x_desc: &'t str,
    y: (f64, f64),
    y_ticks: Vec<f64>,
    y_desc: &'t str,
    lines: Vec<Line>,
    /// Shaded x intervals with a label at their top.
    bands: Vec<(f64, f64, String)>,
}

fn line_chart(area: &Area, c: &LineChart) -> DrawResult {
    let (lo, hi) = c.y;
    let mut builder = ChartBuilder::on(area);
    builder.margin_top(6).margin_right(16).margin_left(6);
    if !c.title.is_empty() {
        builder.caption(&c.title, anchored(font(13.0), HPos::Center, VPos::Top));
    }
    let mut chart = builder
        .x_label_area_size(34)
        .y_label_area_size(62)
        .build_cartesian_2d(
            keyed(c.x.0, c.x.1, c.x_ticks.clone()),
            keyed(lo, hi, c.y_ticks.clone()),
        )?;
    let x_fmt = |v: &f64| (c.x_fmt)(*v);
    let decimals =
        if (c.y_ticks.get(1).unwrap_or(&1.0) - c.y_ticks.first().unwrap_or(&0.0)).abs() < 1.0 {
            1
        } else {
            0
        };
    let y_fmt = |v: &f64| fmt_dec(*v, decimals, "−");
    for (a, b, label) in &c.bands {
        chart.draw_series(once(Rectangle::new([(*a, lo), (*b, hi)], BAND.filled())))?;
        chart.draw_series(once(
            EmptyElement::at((0.5 * (a + b), hi))
                + Text::new(
                    label.clone(),
                    (0, 3),
                    anchored(font(9.5), HPos::Center, VPos::Top).color(&MUTED),
                ),
        ))?;
    }
    chart
        .configure_mesh()
        .disable_x_mesh()
        .bold_line_style(GRID)
        .axis_style(AXIS)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .x_label_style(font(11.0))
        .y_label_style(font(11.0))
        .x_desc(c.x_desc)
        .y_desc(c.y_desc)
        .axis_desc_style(font(12.0))
        .draw()?;
    if lo < 0.0 && hi > 0.0 {
        chart.draw_series(once(PathElement::new(
            vec![(c.x.0, 0.0), (c.x.1, 0.0)],
            AXIS.stroke_width(1),
        )))?;
    }
    for line in &c.lines {
        let pts: Vec<(f64, f64)> = line
            .points
            .iter()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|&(x, y)| (x, y.clamp(lo, hi)))
            .collect();
        chart.draw_series(once(PathElement::new(
            pts.clone(),
            line.colour.stroke_width(2),
        )))?;
        if line.dots {
            for p in pts {
                chart.draw_series(once(Circle::new(p, 4, line.colour.filled())))?;
            }
        }
    }
    Ok(())
}

/// A padded range around the finite values of `v` (−1..1 for none).
fn range_of<'v>(v: impl Iterator<Item = &'v f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.filter(|x| x.is_finite()) {
        lo = lo.min(*x);
        hi = hi.max(*x);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-6);
    (lo - pad, hi + pad)
}

/// Ticks on a 1-2-5 step inside `(lo, hi)`.
fn nice_ticks((lo, hi): (f64, f64)) -> Vec<f64> {
    ticks(lo, hi, nice_step((hi - lo) / 6.0))
}

/// Figure 8: the commands and the body variables of one recording over time.
pub(crate) fn imitation(t: &ImitationTrace) -> Result<Figure, ReportError> {
    let file = "fig8-imitation.svg";
    let title = format!(
        "Imitation: robot commands and body variables ({}, {})",
        t.participant, t.robot
    );
    let pairs: Vec<String> = t
        .variables
        .iter()
        .zip(&t.correlations)
        .map(|((v, dof, _), r)| {
            let of = if dof.is_empty() {
                String::new()
            } else {
                format!(" ({dof})")
            };
            format!("{v}{of}, r = {}", fmt_dec(*r, 2, "−"))
        })
        .collect();
    let caption = format!(
        "Participant {} imitating the {} robot, {} representation. Top (A): the robot's \
         command per DoF during the imitation protocol, in DoF units. Bottom (B): for each \
         DoF, the body variable its full synergy weighs most, as a z-score over the \
         recording, in the DoF's colour; grey bands: the manoeuvres (label: DoF and \
         direction). Pearson r between each variable and its DoF's command over the whole \
         recording: {}. Every {}-th sample is drawn.",
        t.participant,
        t.robot,
        t.representation,
        if pairs.is_empty() {
            "none".to_string()
        } else {
            pairs.join("; ")
        },
        t.stride.max(1)
    );
    let bands = t.maneuvers.clone();
    let x = (
        t.time.first().copied().unwrap_or(0.0),
        t.time.last().copied().unwrap_or(1.0).max(1e-6),
    );
    let x_fmt = |v: f64| format!("{v:.0}");
    let x_ticks = nice_ticks(x);
    let svg = render(file, (W, 600), |root| {
        draw_title(root, &title)?;
        let items: Vec<(String, RGBColor)> = t
            .commands
            .iter()
            .enumerate()
            .map(|(j, (d, _))| (d.clone(), robot_colour(j)))
            .collect();
        legend(root, &items, (74, 38))?;
        let (_, body) = root.split_vertically(50);
        if t.time.is_empty() {
            return no_data(&body, "the recording has no samples");
        }
        let (top, bottom) = body.split_vertically(270);
        let y = range_of(t.commands.iter().flat_map(|(_, v)| v.iter()));
        let lines = t
            .commands
            .iter()
            .enumerate()
            .map(|(j, (_, v))| Line {
                colour: robot_colour(j),
                points: t.time.iter().copied().zip(v.iter().copied()).collect(),
                dots: false,
            })
            .collect();
        line_chart(
            &top,
            &LineChart {
                title: "A. robot commands".into(),
                x,
                x_ticks: x_ticks.clone(),
                x_fmt: &x_fmt,
                x_desc: "",
                y,
                y_ticks: nice_ticks(y),
                y_desc: "command",
                lines,
                bands: bands.clone(),
            },
        )?;
        let dof_index = |dof: &str| t.commands.iter().position(|(d, _)| d == dof);
        let y = range_of(t.variables.iter().flat_map(|(_, _, v)| v.iter()));
        let lines = t
            .variables
            .iter()
            .enumerate()
            .map(|(k, (_, dof, v))| Line {
                colour: robot_colour(dof_index(dof).unwrap_or(k)),
                points: t.time.iter().copied().zip(v.iter().copied()).collect(),
                dots: false,
            })
            .collect();
        line_chart(
            &bottom,
            &LineChart {
                title: "B. body variables (z-score)".into(),
                x,
                x_ticks,
                x_fmt: &x_fmt,
                x_desc: "time (s)",
                y,
                y_ticks: nice_ticks(y),
                y_desc: "z",
                lines,
                bands,
            },
        )
    })?;
    Ok(Figure {
        number: 8,
        file,
        title,
        caption,
        svg,
    })
}

/// Conditions in the reports' order ([`TRIAL_CONDITIONS`] first, then as met).
fn ordered<'c>(names: impl Iterator<Item = &'c str>) -> Vec<&'c str> {
    let mut met: Vec<&str> = vec![];
    for n in names {
        if !met.contains(&n) {
            met.push(n);
        }
    }
    let mut out: Vec<&str> = TRIAL_CONDITIONS
        .iter()
        .copied()
        .filter(|c| met.contains(c))
        .map(|c| *met.iter().find(|m| **m == c).expect("filtered"))
        .collect();
    out.extend(met.into_iter().filter(|m| !TRIAL_CONDITIONS.contains(m)));
    out
}

/// Figure 9: NASA-TLX per condition and robot, and the preferred interfaces.
pub(crate) fn questionnaires(view: &View) -> Result<Figure, ReportError> {
    let file = "fig9-questionnaires.svg";
    let robots = view.questionnaire_robots();
    let tlx: Vec<(&str, Groups)> = robots
        .iter()
        .map(|r| (*r, tlx_scores(view.questionnaires, r)))
        .collect();
    let prefs: Vec<(&str, Vec<(String, usize)>)> = robots
        .iter()
        .map(|r| (*r, preference_counts(view.questionnaires, r)))
        .collect();
    let conditions = ordered(
        tlx.iter()
            .flat_map(|(_, g)| g.iter().map(|(c, _)| c.as_str()))
            .chain(
                prefs
                    .iter()
                    .flat_map(|(_, g)| g.iter().map(|(c, _)| c.as_str())),
            ),
    );
    let title = "Questionnaires: NASA-TLX workload and preferred interface".to_string();
    let caption = "Top: NASA-TLX workload (Hart & Staveland 1988; 0–100, lower is less \
        workload) per robot and condition, mean over participants ± one sample standard \
        deviation; a participant's score is the weighted TLX (Σ weight × rating / 15, the \
        weights from the 15 pairwise comparisons) when the answer has the weights, else the \
        raw TLX (the mean of the six ratings; Hart 2006). Bottom: how many participants \
        preferred each interface for the robot (the last answer counts)."
        .to_string();
    let colour = |c: &str| robot_colour(conditions.iter().position(|x| *x == c).unwrap_or(0));
    let svg = render(file, (W, 600), |root| {
        draw_title(root, &title)?;
        let items: Vec<(String, RGBColor)> = conditions
            .iter()
            .map(|c| (c.to_string(), colour(c)))
            .collect();
        legend(root, &items, (74, 38))?;
        let (_, body) = root.split_vertically(50);
        let (top, bottom) = body.split_vertically(290);
        let groups = tlx
            .iter()
            .map(|(robot, per)| {
                let bars = conditions
                    .iter()
                    .map(|c| {
                        per.iter().find(|(x, _)| x == c).map(|(_, v)| {
                            let values: Vec<f64> = v.iter().map(|p| p.1).collect();
                            let m = MeanSd::of(&values);
                            Bar {
                                value: m.mean,
                                sd: Some(m.sd),
                                colour: colour(c),
                                label: None,
                            }
                        })
                    })
                    .collect();
                (robot.to_string(), bars)
            })
            .collect();
        let int = |v: f64| format!("{v:.0}");
        bar_chart(
            &top,
            &BarChart {
                title: "NASA-TLX (lower is less workload)".into(),
                y_desc: "TLX",
                y: (0.0, 105.0),
                y_ticks: ticks(0.0, 100.0, 20.0),
                y_fmt: &int,
                groups,
                series: conditions.len().max(1),
                label_px: 11.5,
            },
        )?;
        let most = prefs
            .iter()
            .flat_map(|(_, c)| c.iter().map(|x| x.1))
            .max()
            .unwrap_or(0);
        if most == 0 {
            return no_data(&bottom, "no preference answers");
        }
        let groups = prefs
            .iter()
            .map(|(robot, counts)| {
                let bars = conditions
                    .iter()
                    .map(|c| {
                        let n = counts.iter().find(|(x, _)| x == c).map_or(0, |x| x.1);
                        Some(Bar {
                            value: n as f64,
                            sd: None,
                            colour: colour(c),
                            label: Some(n.to_string()),
                        })
                    })
                    .collect();
                (robot.to_string(), bars)
            })
            .collect();
        bar_chart(
            &bottom,
            &BarChart {
                title: "preferred interface (participants)".into(),
                y_desc: "participants",
                y: (0.0, most as f64 * 1.15),
                y_ticks: super::figures::int_ticks(most),
                y_fmt: &int,
                groups,
                series: conditions.len().max(1),
                label_px: 11.5,
            },
        )
    })?;
    Ok(Figure {
        number: 9,
        file,
        title,
        caption,
        svg,
    })
}

/// The mean score per run of each condition of `robot` (`(condition, [(run, mean)])`).
pub(crate) fn run_means<'a>(view: &View<'a>, robot: &str) -> Vec<(&'a str, Vec<(u32, f64)>)> {
    let conditions = ordered(
        view.trials
            .iter()
            .filter(|t| t.robot == robot)
            .map(|t| t.condition.as_str()),
    );
    conditions
        .into_iter()
        .map(|c| {
            let per: Vec<(u32, f64)> = (1..=view.max_run())
                .filter_map(|run| {
                    let v: Vec<f64> = view
                        .trials
                        .iter()
                        .enumerate()
                        .filter(|(i, t)| {
                            t.robot == robot && t.condition == c && view.run(*i) == run
                        })
                        .filter_map(|(_, t)| t.score)
                        .collect();
                    (!v.is_empty()).then(|| (run, v.iter().sum::<f64>() / v.len() as f64))
                })
                .collect();
            (c, per)
        })
        .collect()
}

/// Figure 7's right panel: the mean score of each condition per training run.
pub(crate) fn runs_panel(area: &Area, view: &View, robot: &str, score_name: &str) -> DrawResult {
    let per = run_means(view, robot);
    let conditions = ordered(per.iter().map(|(c, _)| *c));
    let runs = view.max_run().max(1) as f64;
    let y = range_of(per.iter().flat_map(|(_, v)| v.iter().map(|p| &p.1)));
    // Scores are distances and times: the axis starts at 0.
    let y = (0.0, y.1);
    let lines = per
        .iter()
        .map(|(c, v)| Line {
            colour: robot_colour(conditions.iter().position(|x| x == c).unwrap_or(0)),
            points: v.iter().map(|(r, m)| (f64::from(*r), *m)).collect(),
            dots: true,
        })
        .collect();
    let x_fmt = |v: f64| format!("{v:.0}");
    line_chart(
        area,
        &LineChart {
            title: format!("{robot}: mean score per run"),
            x: (0.6, runs + 0.4),
            x_ticks: (1..=view.max_run()).map(f64::from).collect(),
            x_fmt: &x_fmt,
            x_desc: "training run",
            y,
            y_ticks: nice_ticks(y),
            y_desc: score_name,
            lines,
            bands: vec![],
        },
    )
}
