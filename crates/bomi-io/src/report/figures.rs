//! The report's figures, drawn with plotters' SVG backend (no system fonts: plotters
//! writes `<text>` elements and the viewer's sans-serif font renders them).
//!
//! Every figure type has one approach: bar charts (figures 1, 2, 3 and 5) go through
//! [`bar_chart`], the heatmap (figure 4) and the dot plot (figure 6) draw plotters
//! rectangles and circles on a plotters chart. Values outside an axis are clamped to it
//! before drawing, since plotters does not clip.

use std::iter::once;

use bomi_core::analysis::{
    mean_abs_coefficients, mean_segments_used, relevant_segments, segment_of, synergy_deviation,
    MethodScore,
};
use bomi_core::eval::MeanSd;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{fmt_dec, ReportError, View};

/// A drawn figure, ready to be written and embedded.
pub(crate) struct Figure {
    /// The figure's number in the report (fixed per figure, whichever others are drawn).
    pub number: usize,
    /// File name in the report folder.
    pub file: &'static str,
    /// Title (also drawn at the figure's top).
    pub title: String,
    /// Caption for the HTML.
    pub caption: String,
    /// The SVG document.
    pub svg: String,
}

pub(super) type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
pub(super) type DrawResult = Result<(), DrawingAreaErrorKind<std::io::Error>>;

/// A linear f64 axis with ticks exactly where asked (category centres, round numbers).
pub(super) struct Keyed {
    lo: f64,
    hi: f64,
    keys: Vec<f64>,
}

pub(super) fn keyed(lo: f64, hi: f64, keys: Vec<f64>) -> Keyed {
    Keyed { lo, hi, keys }
}

impl Ranged for Keyed {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let span = self.hi - self.lo;
        if span == 0.0 {
            return (limit.0 + limit.1) / 2;
        }
        let t = (value - self.lo) / span;
        limit.0 + (t * (limit.1 - limit.0) as f64).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            vec![]
        } else {
            self.keys.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// Figure width in pixels.
pub(super) const W: u32 = 960;
pub(super) const INK: RGBColor = RGBColor(34, 34, 34);
pub(super) const MUTED: RGBColor = RGBColor(100, 100, 100);
pub(super) const GRID: RGBColor = RGBColor(228, 228, 228);
pub(super) const AXIS: RGBColor = RGBColor(120, 120, 120);
const CLEAN: RGBColor = RGBColor(0x00, 0x72, 0xB2);
const NOISY: RGBColor = RGBColor(0x9C, 0xC7, 0xE6);
/// Okabe–Ito, for robots.
const ROBOTS: [RGBColor; 8] = [
    RGBColor(0x00, 0x72, 0xB2),
    RGBColor(0xE6, 0x9F, 0x00),
    RGBColor(0x00, 0x9E, 0x73),
    RGBColor(0xCC, 0x79, 0xA7),
    RGBColor(0x56, 0xB4, 0xE9),
    RGBColor(0xD5, 0x5E, 0x00),
    RGBColor(0xF0, 0xE4, 0x42),
    RGBColor(0x00, 0x00, 0x00),
];
/// For representations.
const REPS: [RGBColor; 4] = [
    RGBColor(0xD5, 0x5E, 0x00),
    RGBColor(0x00, 0x9E, 0x73),
    RGBColor(0xCC, 0x79, 0xA7),
    RGBColor(0x56, 0xB4, 0xE9),
];

pub(super) fn robot_colour(i: usize) -> RGBColor {
    ROBOTS[i % ROBOTS.len()]
}

fn rep_colour(i: usize) -> RGBColor {
    REPS[i % REPS.len()]
}

/// A sans-serif text style of `px` pixels as the SVG shows it (plotters divides by 1.24).
pub(super) fn font(px: f64) -> TextStyle<'static> {
    TextStyle::from(FontDesc::new(
        FontFamily::SansSerif,
        px * 1.24,
        FontStyle::Normal,
    ))
    .color(&INK)
}

pub(super) fn bold(px: f64) -> TextStyle<'static> {
    TextStyle::from(FontDesc::new(
        FontFamily::SansSerif,
        px * 1.24,
        FontStyle::Bold,
    ))
    .color(&INK)
}

pub(super) fn anchored(style: TextStyle<'static>, h: HPos, v: VPos) -> TextStyle<'static> {
    style.pos(Pos::new(h, v))
}

/// A rough width of `s` in pixels at `px` (sans-serif averages about 0.56 em).
pub(super) fn text_width(s: &str, px: f64) -> i32 {
    (s.chars().count() as f64 * px * 0.56).ceil() as i32
}

/// Draws into a `w × h` SVG document with a white background.
pub(super) fn render(
    file: &str,
    (w, h): (u32, u32),
    draw: impl FnOnce(&Area<'_>) -> DrawResult,
) -> Result<String, ReportError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE)
            .and_then(|_| draw(&root))
            .and_then(|_| root.present())
            .map_err(|e| ReportError::Figure {
                figure: file.into(),
                message: e.to_string(),
            })?;
    }
    Ok(svg)
}

/// The figure's title at its top left.
pub(super) fn draw_title(area: &Area, text: &str) -> DrawResult {
    area.draw(&Text::new(
        text.to_string(),
        (12, 16),
        anchored(bold(14.0), HPos::Left, VPos::Center),
    ))
}

/// A row of colour swatches with labels, starting at `(x, y)`.
pub(super) fn legend(area: &Area, items: &[(String, RGBColor)], (x, y): (i32, i32)) -> DrawResult {
    let mut x = x;
    for (label, colour) in items {
        area.draw(&Rectangle::new(
            [(x, y - 6), (x + 12, y + 6)],
            colour.filled(),
        ))?;
        area.draw(&Text::new(
            label.clone(),
            (x + 18, y),
            anchored(font(12.0), HPos::Left, VPos::Center),
        ))?;
        x += 18 + text_width(label, 12.0) + 24;
    }
    Ok(())
}

/// A "nothing to draw" message in the middle of `area`.
pub(super) fn no_data(area: &Area, message: &str) -> DrawResult {
    let (w, h) = area.dim_in_pixel();
    area.draw(&Text::new(
        message.to_string(),
        (w as i32 / 2, h as i32 / 2),
        anchored(font(13.0), HPos::Center, VPos::Center).color(&MUTED),
    ))
}

/// Integer ticks from 0 to `max` (at most about 8).
pub(super) fn int_ticks(max: usize) -> Vec<f64> {
    let step = max.div_ceil(8).max(1);
    (0..=max).step_by(step).map(|v| v as f64).collect()
}

/// Ticks every `step` within `[lo, hi]`.
pub(super) fn ticks(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

fn minus(s: String) -> String {
    s.replace('-', "−")
}

/// The y axis of an R² chart: from 0, or lower when a bar or whisker goes negative, to 1,
/// cut at −1.
struct R2Axis {
    lo: f64,
    /// Some bar's mean is below −1.
    bars_cut: bool,
    /// Some whisker goes below −1.
    whiskers_cut: bool,
}

impl R2Axis {
    fn of(values: impl Iterator<Item = MeanSd>) -> R2Axis {
        let (mut lowest, mut bars_cut, mut whiskers_cut) = (0.0f64, false, false);
        for m in values.filter(|m| m.mean.is_finite()) {
            let sd = if m.sd.is_finite() { m.sd } else { 0.0 };
            lowest = lowest.min(m.mean - sd);
            bars_cut |= m.mean < -1.0;
            whiskers_cut |= m.mean - sd < -1.0;
        }
        let lo = if lowest < -1.0 {
            -1.0
        } else {
            (lowest * 10.0).floor() / 10.0
        };
        R2Axis {
            lo: lo.min(0.0),
            bars_cut,
            whiskers_cut,
        }
    }

    fn step(&self) -> f64 {
        if self.lo < -0.5 {
            0.25
        } else {
            0.2
        }
    }

    fn ticks(&self) -> Vec<f64> {
        ticks(self.lo, 1.0, self.step())
    }

    /// A tick label with as many decimals as the step needs.
    fn label(&self, v: f64) -> String {
        // Quarter steps need two decimals (0.25, 0.75), fifths one.
        let decimals = if self.lo < -0.5 { 2 } else { 1 };
        fmt_dec(v, decimals, "−")
    }

    /// The caption's sentence about the cut, if any.
    fn note(&self) -> String {
        if self.bars_cut {
            " The R² axis is cut at −1: bars that reach its bottom edge have a lower mean, \
             printed on the bar, and whiskers are cut at the axis limits (the tables give \
             every value)."
                .into()
        } else if self.whiskers_cut {
            " The R² axis is cut at −1: whiskers that reach its bottom edge go further \
             (the tables give every value)."
                .into()
        } else {
            String::new()
        }
    }
}

fn r2_label(v: f64) -> String {
    minus(format!("{v:.2}"))
}

/// One bar of a bar chart.
pub(super) struct Bar {
    pub value: f64,
    /// Half-length of the whisker (a standard deviation).
    pub sd: Option<f64>,
    pub colour: RGBColor,
    /// Text above the bar.
    pub label: Option<String>,
}

/// A grouped bar chart: groups along x, `series` bars per group.
pub(super) struct BarChart<'t> {
    pub title: String,
    pub y_desc: &'t str,
    pub y: (f64, f64),
    pub y_ticks: Vec<f64>,
    pub y_fmt: &'t dyn Fn(f64) -> String,
    pub groups: Vec<(String, Vec<Option<Bar>>)>,
    pub series: usize,
    pub label_px: f64,
}

pub(super) fn bar_chart(area: &Area, c: &BarChart) -> DrawResult {
    let n = c.groups.len().max(1);
    let (lo, hi) = c.y;
    let centres: Vec<f64> = (0..n).map(|i| i as f64 + 0.5).collect();
    let labels: Vec<&str> = c.groups.iter().map(|g| g.0.as_str()).collect();
    let x_fmt = |v: &f64| -> String {
        let i = v.floor().max(0.0) as usize;
        labels.get(i).map(|s| s.to_string()).unwrap_or_default()
    };
    let y_fmt = |v: &f64| (c.y_fmt)(*v);
    let mut builder = ChartBuilder::on(area);
    builder.margin_top(6).margin_right(16).margin_left(6);
    if !c.title.is_empty() {
        builder.caption(&c.title, anchored(bold(13.0), HPos::Center, VPos::Top));
    }
    let mut chart = builder
        .x_label_area_size(26)
        .y_label_area_size(62)
        .build_cartesian_2d(
            keyed(0.0, n as f64, centres),
            keyed(lo, hi, c.y_ticks.clone()),
        )?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .bold_line_style(GRID)
        .axis_style(AXIS)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .x_label_style(font(c.label_px))
        .y_label_style(font(11.5))
        .y_desc(c.y_desc)
        .axis_desc_style(font(12.0))
        .draw()?;
    if lo < 0.0 && hi > 0.0 {
        chart.draw_series(once(PathElement::new(
            vec![(0.0, 0.0), (n as f64, 0.0)],
            AXIS.stroke_width(1),
        )))?;
    }
    let slot = 0.76 / c.series.max(1) as f64;
    let cap = (slot * 0.22).min(0.04);
    for (i, (_, bars)) in c.groups.iter().enumerate() {
        for (k, bar) in bars.iter().enumerate() {
            let Some(b) = bar else { continue };
            if !b.value.is_finite() {
                continue;
            }
            let x0 = i as f64 + 0.12 + k as f64 * slot;
            let x1 = x0 + slot * 0.88;
            let xm = 0.5 * (x0 + x1);
            let base = 0f64.clamp(lo, hi);
            let top = b.value.clamp(lo, hi);
            chart.draw_series(once(Rectangle::new(
                [(x0, base), (x1, top)],
                b.colour.filled(),
            )))?;
            if let Some(sd) = b.sd.filter(|s| s.is_finite() && *s > 0.0) {
                let (a, z) = (b.value - sd, b.value + sd);
                let (ca, cz) = (a.clamp(lo, hi), z.clamp(lo, hi));
                let style = INK.stroke_width(1);
                chart.draw_series(once(PathElement::new(vec![(xm, ca), (xm, cz)], style)))?;
                for (end, clamped) in [(ca, a < lo), (cz, z > hi)] {
                    if !clamped {
                        chart.draw_series(once(PathElement::new(
                            vec![(xm - cap, end), (xm + cap, end)],
                            style,
                        )))?;
                    }
                }
            }
            if b.value < lo {
                let text = r2_label(b.value);
                let half = text_width(&text, 10.0) / 2 + 2;
                chart.draw_series(once(
                    EmptyElement::at((xm, lo))
                        + Rectangle::new([(-half, -17), (half, -3)], WHITE.filled())
                        + Text::new(
                            text,
                            (0, -10),
                            anchored(font(10.0), HPos::Center, VPos::Center),
                        ),
                ))?;
            }
            if let Some(label) = &b.label {
                let y = if b.value >= 0.0 { top } else { base };
                chart.draw_series(once(
                    EmptyElement::at((xm, y))
                        + Text::new(
                            label.clone(),
                            (0, -3),
                            anchored(font(10.5), HPos::Center, VPos::Bottom),
                        ),
                ))?;
            }
        }
    }
    Ok(())
}

/// Every figure there is data for, in order: figures 1–6 with dataset records, 7 with
/// trials, 8 with an imitation trace, 9 with questionnaire answers.
pub(crate) fn all(view: &View) -> Result<Vec<Figure>, ReportError> {
    let mut out = vec![];
    if !view.is_empty() {
        out.extend([
            fig1(view)?,
            fig2(view)?,
            fig3(view)?,
            fig4(view)?,
            fig5(view)?,
            fig6(view)?,
        ]);
    }
    if !view.trials.is_empty() {
        out.push(fig7(view)?);
    }
    if let Some(trace) = view.imitation {
        out.push(super::study_figures::imitation(trace)?);
    }
    if !view.questionnaires.is_empty() {
        out.push(super::study_figures::questionnaires(view)?);
    }
    Ok(out)
}

pub(super) fn participants_range(counts: &[usize]) -> String {
    let lo = counts.iter().copied().min().unwrap_or(0);
    let hi = counts.iter().copied().max().unwrap_or(0);
    if lo == hi {
        format!("{lo}")
    } else {
        format!("{lo}–{hi}")
    }
}

const R2_HOW: &str = "R² is scikit-learn's r2_score, averaged uniformly over the robot's \
DoFs on each held-out fold, then over folds (the split is given in the settings)";

/// Figure 1: R² per method, clean and noisy, per robot, primary representation.
fn fig1(view: &View) -> Result<Figure, ReportError> {
    let file = "fig1-r2-methods.svg";
    let rep = view.primary;
    let robots: Vec<(&str, Vec<MethodScore>, usize)> = view
        .robots
        .iter()
        .filter_map(|r| {
            let recs = view.select(Some(r), rep);
            (!recs.is_empty()).then(|| (*r, view.scores(Some(r), rep), recs.len()))
        })
        .collect();
    let noisy = view.has_noisy();
    let axis = R2Axis::of(
        robots
            .iter()
            .flat_map(|(_, s, _)| s.iter().flat_map(|m| once(m.clean).chain(m.noisy))),
    );
    let title = format!("R² per method and robot, clean and noisy ({rep})");
    let counts: Vec<usize> = robots.iter().map(|r| r.2).collect();
    let mut caption = format!(
        "One panel per robot. Bars: mean over participants (n = {} per robot) of the \
         cross-validated R² of each method in the {rep} representation; whiskers: ± one \
         sample standard deviation (ddof = 1) over participants. {R2_HOW}.",
        participants_range(&counts)
    );
    if noisy {
        caption.push_str(
            " Clean: evaluated on the recorded data; noisy: the same folds with Gaussian \
             noise added to the evaluation data (see the settings).",
        );
    }
    caption.push_str(&axis.note());
    let panel_h = 230u32;
    let head = 44u32;
    let h = head + panel_h * robots.len().max(1) as u32;
    let svg = render(file, (W, h), |root| {
        draw_title(root, &title)?;
        let mut items = vec![("clean".to_string(), CLEAN)];
        if noisy {
            items.push(("noisy".to_string(), NOISY));
        }
        legend(root, &items, (W as i32 - 190, 16))?;
        let (_, body) = root.split_vertically(head);
        if robots.is_empty() || view.methods.is_empty() {
            return no_data(&body, "no method scores");
        }
        let panels = body.split_evenly((robots.len(), 1));
        let y_fmt = |v: f64| axis.label(v);
        for ((robot, scores, n), area) in robots.iter().zip(&panels) {
            let groups = view
                .methods
                .iter()
                .map(|m| {
                    let s = scores.iter().find(|s| s.method == *m);
                    let clean = s.map(|s| Bar {
                        value: s.clean.mean,
                        sd: Some(s.clean.sd),
                        colour: CLEAN,
                        label: None,
                    });
                    let mut bars = vec![clean];
                    if noisy {
                        bars.push(s.and_then(|s| s.noisy).map(|m| Bar {
                            value: m.mean,
                            sd: Some(m.sd),
                            colour: NOISY,
                            label: None,
                        }));
                    }
                    (m.to_string(), bars)
                })
                .collect();
            bar_chart(
                area,
                &BarChart {
                    title: format!("{robot} (n = {n})"),
                    y_desc: "R²",
                    y: (axis.lo, 1.0),
                    y_ticks: axis.ticks(),
                    y_fmt: &y_fmt,
                    groups,
                    series: if noisy { 2 } else { 1 },
                    label_px: 11.5,
                },
            )?;
        }
        Ok(())
    })?;
    Ok(Figure {
        number: 1,
        file,
        title,
        caption,
        svg,
    })
}

/// Figure 2: datasets near gimbal lock per Euler-triple label and representation.
fn fig2(view: &View) -> Result<Figure, ReportError> {
    let file = "fig2-gimbal-lock.svg";
    let per_rep = view.gimbal();
    let labels = View::gimbal_labels(&per_rep);
    let max = per_rep.iter().map(|r| r.datasets).max().unwrap_or(1).max(1);
    let title = "Datasets near gimbal lock per segment and representation".to_string();
    let caption = "Bars: number of datasets (one participant imitating one robot) in which \
        the segment's Euler triple comes near gimbal lock, that is, its middle (pitch) angle \
        stays within the margin of ±90° for at least the minimum duration (DESIGN.md §3: \
        10° and 50 ms by default; see the settings), per representation; the number is \
        printed on each bar. The legend gives, per representation, the datasets near lock \
        in any triple out of all its datasets (gimbal_counts)."
        .to_string();
    let svg = render(file, (W, 380), |root| {
        title_and_legend(
            root,
            &title,
            &per_rep
                .iter()
                .enumerate()
                .map(|(i, g)| {
                    let (rep, near, n) = (g.representation, g.near, g.datasets);
                    (format!("{rep}: {near} of {n} near lock"), rep_colour(i))
                })
                .collect::<Vec<_>>(),
        )?;
        let (_, body) = root.split_vertically(50);
        if labels.is_empty() {
            return no_data(&body, "no Euler triples in the records");
        }
        let groups = labels
            .iter()
            .map(|l| {
                let bars = per_rep
                    .iter()
                    .enumerate()
                    .map(|(i, g)| {
                        g.per_label.iter().find(|(x, _)| x == l).map(|(_, c)| Bar {
                            value: *c as f64,
                            sd: None,
                            colour: rep_colour(i),
                            label: Some(c.to_string()),
                        })
                    })
                    .collect();
                (l.to_string(), bars)
            })
            .collect();
        let y_fmt = |v: f64| format!("{v:.0}");
        bar_chart(
            &body,
            &BarChart {
                title: String::new(),
                y_desc: "datasets near lock",
                y: (0.0, max as f64 * 1.08),
                y_ticks: int_ticks(max),
                y_fmt: &y_fmt,
                groups,
                series: per_rep.len(),
                label_px: if labels.len() > 7 { 10.5 } else { 11.5 },
            },
        )
    })?;
    Ok(Figure {
        number: 2,
        file,
        title,
        caption,
        svg,
    })
}

/// The title, with the legend on the line below it.
pub(super) fn title_and_legend(
    root: &Area,
    text: &str,
    items: &[(String, RGBColor)],
) -> DrawResult {
    draw_title(root, text)?;
    legend(root, items, (74, 38))
}

/// Figure 3: R² of each representation per robot, synergy method.
fn fig3(view: &View) -> Result<Figure, ReportError> {
    let file = "fig3-representations.svg";
    let method = view.synergy;
    let cells: Vec<(&str, Vec<Option<MeanSd>>)> = view
        .robots
        .iter()
        .map(|r| {
            let per = view
                .representations
                .iter()
                .map(|rep| {
                    view.scores(Some(r), rep)
                        .into_iter()
                        .find(|s| s.method == method)
                        .map(|s| s.clean)
                })
                .collect();
            (*r, per)
        })
        .collect();
    let axis = R2Axis::of(cells.iter().flat_map(|(_, v)| v.iter().flatten().copied()));
    let reps = view.representations.join(" and ");
    let title = format!("R² per representation and robot ({method} method)");
    let caption = format!(
        "Bars: mean over participants of the clean cross-validated R² of the {method} \
         method on the same recordings in each representation ({reps}); whiskers: ± one \
         sample standard deviation over participants. {R2_HOW}. The gap between the bars \
         is the regression cost (or gain) of the compact representation.{}",
        axis.note()
    );
    let svg = render(file, (W, 360), |root| {
        let items: Vec<(String, RGBColor)> = view
            .representations
            .iter()
            .enumerate()
            .map(|(i, r)| (r.to_string(), rep_colour(i)))
            .collect();
        title_and_legend(root, &title, &items)?;
        let (_, body) = root.split_vertically(50);
        if method.is_empty() {
            return no_data(&body, "no method scores");
        }
        let groups = cells
            .iter()
            .map(|(robot, per)| {
                let bars = per
                    .iter()
                    .enumerate()
                    .map(|(i, m)| {
                        m.map(|m| Bar {
                            value: m.mean,
                            sd: Some(m.sd),
                            colour: rep_colour(i),
                            label: None,
                        })
                    })
                    .collect();
                (robot.to_string(), bars)
            })
            .collect();
        let y_fmt = |v: f64| axis.label(v);
        bar_chart(
            &body,
            &BarChart {
                title: String::new(),
                y_desc: "R²",
                y: (axis.lo, 1.0),
                y_ticks: axis.ticks(),
                y_fmt: &y_fmt,
                groups,
                series: view.representations.len(),
                label_px: 11.5,
            },
        )
    })?;
    Ok(Figure {
        number: 3,
        file,
        title,
        caption,
        svg,
    })
}

/// Sequential blues for the heatmap, `t` in [0, 1].
fn blues(t: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 3] = [
        (0.0, [247.0, 251.0, 255.0]),
        (0.5, [107.0, 174.0, 214.0]),
        (1.0, [8.0, 48.0, 107.0]),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (a, b) = if t <= 0.5 {
        (STOPS[0], STOPS[1])
    } else {
        (STOPS[1], STOPS[2])
    };
    let u = (t - a.0) / (b.0 - a.0);
    let c = |k: usize| (a.1[k] + u * (b.1[k] - a.1[k])).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

/// Figure 4: mean |synergy coefficient| per robot DoF and body variable.
fn fig4(view: &View) -> Result<Figure, ReportError> {
    let file = "fig4-synergy-coefficients.svg";
    let rep = view.primary;
    let features: Vec<&str> = view
        .select(None, rep)
        .first()
        .map(|r| r.features.iter().map(String::as_str).collect())
        .unwrap_or_default();
    // (robot index, label, values)
    let mut rows: Vec<(usize, String, Vec<f64>)> = vec![];
    for (i, robot) in view.robots.iter().enumerate() {
        for (dof, values) in mean_abs_coefficients(&view.select(Some(robot), rep)) {
            rows.push((i, format!("{robot} · {dof}"), values));
        }
    }
    let vmax = rows
        .iter()
        .flat_map(|r| r.2.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    let vmax = if vmax > 0.0 { vmax } else { 1.0 };
    let title = format!("Synergy coefficients per robot DoF and body variable ({rep})");
    let caption = format!(
        "Rows: robot DoFs; columns: the {rep} variables. Each cell is the mean over the \
         robot's participants of the absolute coefficient of the DoF's full synergy on the \
         variable (the synergy is the first principal component of the standardised \
         variables over that DoF's manoeuvres, unit norm; mean_abs_coefficients). Colour \
         scale from 0 to {}, the largest cell; the value is printed in each cell. Dark \
         cells are the body variables that drive the DoF across participants.",
        fmt_dec(vmax, 2, "−")
    );
    let n_rows = rows.len().max(1);
    let p = features.len().max(1);
    let label_h = features
        .iter()
        .map(|f| text_width(f, 11.0))
        .max()
        .unwrap_or(20)
        + 16;
    let row_h = 24u32;
    let head = 34u32;
    let h = head + row_h * n_rows as u32 + label_h as u32 + 16;
    let y_label_w = rows
        .iter()
        .map(|r| text_width(&r.1, 11.5))
        .max()
        .unwrap_or(40)
        + 18;
    let svg = render(file, (W, h), |root| {
        draw_title(root, &title)?;
        let (_, body) = root.split_vertically(head);
        if rows.is_empty() || features.is_empty() {
            return no_data(&body, "no synergies in the records");
        }
        let centres_x: Vec<f64> = vec![];
        let centres_y: Vec<f64> = (0..n_rows).map(|i| i as f64 + 0.5).collect();
        let labels: Vec<&str> = rows.iter().map(|r| r.1.as_str()).collect();
        // Row 0 at the top: row r spans y in [n_rows - r - 1, n_rows - r].
        let y_fmt = |v: &f64| -> String {
            let k = v.floor().max(0.0) as usize;
            n_rows
                .checked_sub(k + 1)
                .and_then(|r| labels.get(r))
                .map(|s| s.to_string())
                .unwrap_or_default()
        };
        let mut chart = ChartBuilder::on(&body)
            .margin_right(110)
            .margin_left(6)
            .x_label_area_size(label_h)
            .y_label_area_size(y_label_w)
            .build_cartesian_2d(
                keyed(0.0, p as f64, centres_x),
                keyed(0.0, n_rows as f64, centres_y),
            )?;
        chart
            .configure_mesh()
            .disable_mesh()
            .axis_style(AXIS)
            .y_label_formatter(&y_fmt)
            .y_label_style(font(11.5))
            .draw()?;
        let cell_px = {
            let a = chart.backend_coord(&(0.0, 0.0));
            let b = chart.backend_coord(&(1.0, 0.0));
            b.0 - a.0
        };
        for (r, (_, _, values)) in rows.iter().enumerate() {
            let y1 = (n_rows - r) as f64;
            let y0 = y1 - 1.0;
            for (j, v) in values.iter().take(p).enumerate() {
                let t = v / vmax;
                let x0 = j as f64;
                chart.draw_series(once(Rectangle::new(
                    [(x0, y0), (x0 + 1.0, y1)],
                    blues(t).filled(),
                )))?;
                if cell_px >= 26 && v.is_finite() {
                    let colour = if t > 0.55 { &WHITE } else { &INK };
                    chart.draw_series(once(Text::new(
                        fmt_dec(*v, 2, "−"),
                        (x0 + 0.5, y0 + 0.5),
                        anchored(font(9.5), HPos::Center, VPos::Center).color(colour),
                    )))?;
                }
            }
        }
        // White gaps between robots.
        for r in 1..rows.len() {
            if rows[r].0 != rows[r - 1].0 {
                let y = (n_rows - r) as f64;
                chart.draw_series(once(PathElement::new(
                    vec![(0.0, y), (p as f64, y)],
                    WHITE.stroke_width(3),
                )))?;
            }
        }
        // Feature labels, rotated, under the columns.
        for (j, f) in features.iter().enumerate() {
            let (x, y) = chart.backend_coord(&(j as f64 + 0.5, 0.0));
            root.draw(&Text::new(
                f.to_string(),
                (x, y + 6),
                anchored(font(11.0), HPos::Right, VPos::Center).transform(FontTransform::Rotate270),
            ))?;
        }
        // Colour bar.
        let (top_x, top_y) = chart.backend_coord(&(p as f64, n_rows as f64));
        let (_, bottom_y) = chart.backend_coord(&(p as f64, 0.0));
        let x = top_x + 24;
        let steps = 40;
        let span = (bottom_y - top_y).max(1);
        for k in 0..steps {
            let ya = top_y + span * k / steps;
            let yb = top_y + span * (k + 1) / steps;
            let t = 1.0 - (k as f64 + 0.5) / steps as f64;
            // One pixel of overlap hides the seams between the bands.
            let yb = (yb + 1).min(bottom_y);
            root.draw(&Rectangle::new([(x, ya), (x + 14, yb)], blues(t).filled()))?;
        }
        root.draw(&Rectangle::new(
            [(x, top_y), (x + 14, bottom_y)],
            AXIS.stroke_width(1),
        ))?;
        for (t, y) in [(1.0, top_y), (0.5, (top_y + bottom_y) / 2), (0.0, bottom_y)] {
            root.draw(&Text::new(
                fmt_dec(t * vmax, 2, "−"),
                (x + 20, y),
                anchored(font(10.5), HPos::Left, VPos::Center),
            ))?;
        }
        root.draw(&Text::new(
            "mean |w|".to_string(),
            (x - 4, top_y - 14),
            anchored(font(10.5), HPos::Left, VPos::Center),
        ))?;
        Ok(())
    })?;
    Ok(Figure {
        number: 4,
        file,
        title,
        caption,
        svg,
    })
}

/// The segments of `features` in the order they first appear.
fn segments_in_order<'f>(features: impl Iterator<Item = &'f str>) -> Vec<&'f str> {
    let mut out: Vec<&str> = vec![];
    for f in features {
        let s = segment_of(f);
        if !out.contains(&s) {
            out.push(s);
        }
    }
    out
}

/// One robot's segment analysis for figure 5.
struct RobotSegments<'a> {
    /// The robot's index in the view (its colour).
    index: usize,
    robot: &'a str,
    relevant: Vec<(String, f64)>,
    mean: f64,
}

/// Figure 5: relevant segments per robot and mean segments used.
fn fig5(view: &View) -> Result<Figure, ReportError> {
    let file = "fig5-relevant-segments.svg";
    let rep = view.segment_rep;
    let per_robot: Vec<RobotSegments> = view
        .robots
        .iter()
        .enumerate()
        .filter_map(|(i, r)| {
            let recs = view.select(Some(r), rep);
            (!recs.is_empty()).then(|| RobotSegments {
                index: i,
                robot: r,
                relevant: relevant_segments(&recs),
                mean: mean_segments_used(&recs),
            })
        })
        .collect();
    let all_segments = view
        .select(None, rep)
        .first()
        .map(|r| segments_in_order(r.features.iter().map(String::as_str)))
        .unwrap_or_default();
    let mut shown: Vec<&str> = all_segments
        .iter()
        .copied()
        .filter(|s| {
            per_robot
                .iter()
                .any(|r| r.relevant.iter().any(|(x, _)| x == s))
        })
        .collect();
    for r in &per_robot {
        for (s, _) in &r.relevant {
            if !shown.contains(&s.as_str()) {
                shown.push(s);
            }
        }
    }
    let max_segments = all_segments.len().max(1);
    let title = format!("Body segments the reduced synergies use, per robot ({rep})");
    let caption = format!(
        "Top: for each body segment of the {rep} representation, the share of the robot's \
         participants whose reduced synergies (coefficients below k times the largest \
         dropped, DESIGN.md §5; see the settings) keep at least one of the segment's \
         variables for some DoF (relevant_segments); segments no robot uses are left out. \
         Bottom: mean over participants of the number of distinct segments the reduced \
         synergies use (mean_segments_used), out of the {max_segments} segments of the \
         representation."
    );
    let svg = render(file, (W, 560), |root| {
        let items: Vec<(String, RGBColor)> = per_robot
            .iter()
            .map(|r| (r.robot.to_string(), robot_colour(r.index)))
            .collect();
        title_and_legend(root, &title, &items)?;
        let (_, body) = root.split_vertically(50);
        if per_robot.is_empty() || shown.is_empty() {
            return no_data(&body, "no reduced synergies in the records");
        }
        let (top, bottom) = body.split_vertically(310);
        let groups = shown
            .iter()
            .map(|s| {
                let bars = per_robot
                    .iter()
                    .map(|r| {
                        let share = r
                            .relevant
                            .iter()
                            .find(|(x, _)| x == s)
                            .map_or(0.0, |(_, v)| *v);
                        Some(Bar {
                            value: share,
                            sd: None,
                            colour: robot_colour(r.index),
                            label: None,
                        })
                    })
                    .collect();
                (s.to_string(), bars)
            })
            .collect();
        let pct = |v: f64| format!("{:.0}%", 100.0 * v);
        bar_chart(
            &top,
            &BarChart {
                title: "share of participants using the segment".into(),
                y_desc: "participants",
                y: (0.0, 1.04),
                y_ticks: ticks(0.0, 1.0, 0.25),
                y_fmt: &pct,
                groups,
                series: per_robot.len(),
                label_px: if shown.len() > 7 { 10.5 } else { 11.5 },
            },
        )?;
        let groups = per_robot
            .iter()
            .map(|r| {
                (
                    r.robot.to_string(),
                    vec![Some(Bar {
                        value: r.mean,
                        sd: None,
                        colour: robot_colour(r.index),
                        label: Some(fmt_dec(r.mean, 2, "−")),
                    })],
                )
            })
            .collect();
        let int = |v: f64| format!("{v:.0}");
        bar_chart(
            &bottom,
            &BarChart {
                title: "mean number of segments used".into(),
                y_desc: "segments",
                y: (0.0, max_segments as f64 * 1.1),
                y_ticks: int_ticks(max_segments),
                y_fmt: &int,
                groups,
                series: 1,
                label_px: 11.5,
            },
        )
    })?;
    Ok(Figure {
        number: 5,
        file,
        title,
        caption,
        svg,
    })
}

/// The median of `v` (NaN for none).
pub(crate) fn median(v: &[f64]) -> f64 {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return f64::NAN;
    }
    s.sort_by(f64::total_cmp);
    let m = s.len();
    if m % 2 == 1 {
        s[m / 2]
    } else {
        0.5 * (s[m / 2 - 1] + s[m / 2])
    }
}

/// One robot's inter-subject variability for figure 6.
struct RobotDeviation<'a> {
    /// The robot's index in the view (its colour).
    index: usize,
    robot: &'a str,
    deviation: Vec<(String, f64)>,
}

/// Figure 6: each participant's distance to the robot's median synergy.
fn fig6(view: &View) -> Result<Figure, ReportError> {
    let file = "fig6-inter-subject-variability.svg";
    let rep = view.primary;
    let per_robot: Vec<RobotDeviation> = view
        .robots
        .iter()
        .enumerate()
        .filter_map(|(i, r)| {
            let recs = view.select(Some(r), rep);
            let any = recs.iter().any(|r| !r.synergies.is_empty());
            any.then(|| RobotDeviation {
                index: i,
                robot: r,
                deviation: synergy_deviation(&recs),
            })
        })
        .collect();
    let vmax = per_robot
        .iter()
        .flat_map(|r| r.deviation.iter().map(|d| d.1))
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    let hi = if vmax > 0.0 { vmax * 1.15 } else { 1.0 };
    let step = nice_step(hi / 6.0);
    let title = format!("Inter-subject variability of the synergies per robot ({rep})");
    let caption = format!(
        "One dot per participant: the Euclidean distance between the participant's \
         full-synergy coefficients in the {rep} representation (all DoFs concatenated, each \
         synergy oriented to rise with its command) and the element-wise median over the \
         robot's participants (synergy_deviation). Black line and number: the median of \
         these distances. A wider spread means the participants imitate the robot more \
         differently."
    );
    let svg = render(file, (W, 380), |root| {
        draw_title(root, &title)?;
        let (_, body) = root.split_vertically(34);
        if per_robot.is_empty() {
            return no_data(&body, "no synergies in the records");
        }
        let n = per_robot.len();
        let labels: Vec<&str> = per_robot.iter().map(|r| r.robot).collect();
        let x_fmt = |v: &f64| -> String {
            labels
                .get(v.floor().max(0.0) as usize)
                .map(|s| s.to_string())
                .unwrap_or_default()
        };
        let y_fmt = |v: &f64| fmt_dec(*v, if step < 0.1 { 2 } else { 1 }, "−");
        let mut chart = ChartBuilder::on(&body)
            .margin_top(8)
            .margin_right(16)
            .margin_left(6)
            .x_label_area_size(26)
            .y_label_area_size(62)
            .build_cartesian_2d(
                keyed(0.0, n as f64, (0..n).map(|i| i as f64 + 0.5).collect()),
                keyed(0.0, hi, ticks(0.0, hi, step)),
            )?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .bold_line_style(GRID)
            .axis_style(AXIS)
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .x_label_style(font(11.5))
            .y_label_style(font(11.5))
            .y_desc("distance to median synergy")
            .axis_desc_style(font(12.0))
            .draw()?;
        for (k, r) in per_robot.iter().enumerate() {
            let colour = robot_colour(r.index);
            let devs = &r.deviation;
            let m = devs.len();
            for (q, (_, d)) in devs.iter().enumerate() {
                if !d.is_finite() {
                    continue;
                }
                let off = if m > 1 {
                    -0.22 + 0.44 * q as f64 / (m - 1) as f64
                } else {
                    0.0
                };
                let at = (k as f64 + 0.5 + off, d.clamp(0.0, hi));
                chart.draw_series(once(Circle::new(at, 5, colour.mix(0.35).filled())))?;
                chart.draw_series(once(Circle::new(at, 5, colour.stroke_width(1))))?;
            }
            let values: Vec<f64> = devs.iter().map(|d| d.1).collect();
            let med = median(&values);
            if med.is_finite() {
                let x0 = k as f64 + 0.22;
                let x1 = k as f64 + 0.78;
                chart.draw_series(once(PathElement::new(
                    vec![(x0, med), (x1, med)],
                    INK.stroke_width(2),
                )))?;
                chart.draw_series(once(
                    EmptyElement::at((x1, med))
                        + Text::new(
                            fmt_dec(med, 2, "−"),
                            (4, 0),
                            anchored(font(10.5), HPos::Left, VPos::Center),
                        ),
                ))?;
            }
        }
        Ok(())
    })?;
    Ok(Figure {
        number: 6,
        file,
        title,
        caption,
        svg,
    })
}

/// Figure 7: the closed loop per robot — each condition's score, mean ± sd over
/// participants, with the share of trials completed printed above the bar (Fig. 4).
fn fig7(view: &View) -> Result<Figure, ReportError> {
    let file = "fig7-teleoperation.svg";
    let rows = view.trial_rows();
    let title = "Teleoperation: task score per condition and robot".to_string();
    let metrics: Vec<String> = rows
        .iter()
        .map(|r| format!("{}: {}", r.robot, r.score_name))
        .collect();
    let counts: Vec<usize> = rows.iter().map(|r| r.participants).collect();
    let by_run = view.max_run() > 1;
    let mut caption = format!(
        "One panel per robot (n = {} participants): the closed-loop trials of each \
         condition — the BoMI with each mapping, or the remote controller. Bars: mean score \
         over the trials that have one (every run and session counts); whiskers: ± one \
         sample standard deviation (ddof = 1); the share of trials that completed the task \
         is printed above each bar. Lower is better: {}. A time score of an uncompleted \
         trial is the time it ran (a lower bound); a fixed-wing trial that crossed no gate \
         has no score.",
        participants_range(&counts),
        metrics.join("; ")
    );
    if by_run {
        caption.push_str(
            " Right: the mean score of each condition per training run (run k is every \
             participant's k-th trial of the condition in a session), a learning curve.",
        );
    }
    let panel_h = 220u32;
    let head = 44u32;
    let h = head + panel_h * rows.len().max(1) as u32;
    let svg = render(file, (W, h), |root| {
        draw_title(root, &title)?;
        let (_, body) = root.split_vertically(head);
        let panels = body.split_evenly((rows.len().max(1), 1));
        for (row, area) in rows.iter().zip(&panels) {
            let (area, runs_area) = if by_run {
                let (l, r) = area.split_horizontally(W * 56 / 100);
                (l, Some(r))
            } else {
                (area.clone(), None)
            };
            if let Some(r) = &runs_area {
                super::study_figures::runs_panel(r, view, row.robot, row.score_name)?;
            }
            let top = row
                .scores
                .iter()
                .filter_map(|t| t.score)
                .map(|m| m.mean + if m.sd.is_finite() { m.sd } else { 0.0 })
                .filter(|v| v.is_finite())
                .fold(0.0f64, f64::max);
            let step = nice_step(top.max(1e-9) / 5.0);
            let hi = ((top / step).ceil() + 1.0) * step;
            let decimals = if step < 1.0 { 2 } else { 0 };
            let y_fmt = move |v: f64| fmt_dec(v, decimals, "−");
            let groups = row
                .scores
                .iter()
                .enumerate()
                .map(|(i, t)| {
                    let bar = Bar {
                        value: t.score.map_or(f64::NAN, |m| m.mean),
                        sd: t.score.map(|m| m.sd),
                        colour: robot_colour(i),
                        label: Some(format!("{:.0}% done", t.completion * 100.0)),
                    };
                    (t.condition.clone(), vec![Some(bar)])
                })
                .collect();
            bar_chart(
                &area,
                &BarChart {
                    title: format!("{} (n = {})", row.robot, row.participants),
                    y_desc: row.score_name,
                    y: (0.0, hi),
                    y_ticks: ticks(0.0, hi, step),
                    y_fmt: &y_fmt,
                    groups,
                    series: 1,
                    label_px: 11.5,
                },
            )?;
        }
        Ok(())
    })?;
    Ok(Figure {
        number: 7,
        file,
        title,
        caption,
        svg,
    })
}

/// A 1-2-5 step of at least `raw`.
pub(super) fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let mag = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_cut_and_ticks() {
        let a = R2Axis::of([MeanSd { mean: 0.5, sd: 0.1 }].into_iter());
        assert_eq!(a.lo, 0.0);
        assert!(a.note().is_empty());
        let a = R2Axis::of(
            [MeanSd {
                mean: -0.33,
                sd: 0.1,
            }]
            .into_iter(),
        );
        assert!((a.lo + 0.5).abs() < 1e-12);
        let a = R2Axis::of(
            [MeanSd {
                mean: -4.0,
                sd: 1.0,
            }]
            .into_iter(),
        );
        assert_eq!(a.lo, -1.0);
        assert!(a.bars_cut && a.note().contains("−1"));
        assert_eq!(ticks(-1.0, 1.0, 0.25).len(), 9);
        assert_eq!(int_ticks(6), vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(nice_step(0.13), 0.2);
        assert_eq!(median(&[3.0, 1.0, 2.0, 10.0]), 2.5);
        assert_eq!(blues(0.0), RGBColor(247, 251, 255));
        assert_eq!(blues(1.0), RGBColor(8, 48, 107));
    }
}
