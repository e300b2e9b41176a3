//! `report.html`: one page with inline CSS and inline SVG figures.

use std::fmt::Write;

use bomi_core::analysis::{
    mean_segments_used, preference_counts, relevant_segments, synergy_deviation, tlx_scores,
    Design, MethodScore,
};
use bomi_core::eval::MeanSd;
use bomi_core::stats::format_p;

use super::figures::{median, Figure};
use super::statistics::{self, StatsTable};
use super::{fmt3, fmt_dec, ReportInput, View};

const CSS: &str = "\
:root{--ink:#222;--muted:#5b5b5b;--line:#e3e3e3;--head:#f5f6f8;--accent:#0072b2}
*{box-sizing:border-box}
body{margin:0;background:#fff;color:var(--ink);font:15px/1.55 system-ui,-apple-system,\
'Segoe UI',Roboto,Helvetica,Arial,sans-serif}
main{max-width:1000px;margin:0 auto;padding:28px 20px 64px}
h1{font-size:1.75em;margin:0 0 2px;line-height:1.25}
.subtitle{color:var(--muted);margin:0 0 20px;font-size:1.05em}
h2{font-size:1.25em;margin:40px 0 10px;padding-bottom:4px;border-bottom:2px solid var(--line)}
h3{font-size:1.02em;margin:22px 0 6px}
p{margin:8px 0}
nav ol{margin:4px 0 0;padding-left:22px;columns:2}
table{border-collapse:collapse;margin:8px 0 18px;font-size:.9em}
td:first-child{white-space:nowrap}
th,td{padding:4px 10px;border-bottom:1px solid var(--line);text-align:left;vertical-align:top}
thead th{background:var(--head);font-weight:600;border-bottom:1px solid #cfd3d8}
td.num,th.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
tr.block th{background:#fff;color:var(--muted);font-weight:600;font-style:italic;\
padding-top:10px}
.wide{overflow-x:auto}
figure{margin:22px 0 30px}
figure svg{display:block;max-width:100%;height:auto;border:1px solid var(--line)}
figcaption{font-size:.9em;color:#3a3a3a;margin-top:8px;max-width:960px}
figcaption a{color:var(--accent)}
.empty{padding:14px 16px;background:#fff8e1;border:1px solid #f0d98c;border-radius:4px}
.muted{color:var(--muted)}
.problems li{margin:4px 0}
.ok{padding:10px 14px;background:#eef8f0;border:1px solid #b9dcc2;border-radius:4px}
details summary{cursor:pointer;color:var(--accent);margin:6px 0}
footer{margin-top:48px;padding-top:10px;border-top:1px solid var(--line);color:var(--muted);\
font-size:.85em}
";

/// `s` escaped for HTML text (`&`, `<`, `>`).
pub(crate) fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            _ => out.push(c),
        }
    }
    out
}

/// `s` escaped for a double-quoted HTML attribute.
fn attr(s: &str) -> String {
    esc(s).replace('"', "&quot;")
}

fn num(x: f64) -> String {
    format!("<td class=\"num\">{}</td>", fmt3(x, "−"))
}

fn mean_sd_cell(m: Option<bomi_core::eval::MeanSd>) -> String {
    match m {
        Some(m) => format!(
            "<td class=\"num\">{} ± {}</td>",
            fmt3(m.mean, "−"),
            fmt3(m.sd, "−")
        ),
        None => "<td class=\"num muted\">–</td>".into(),
    }
}

/// The whole page.
pub(crate) fn page(input: &ReportInput, view: &View, figures: &[Figure]) -> String {
    let mut s = String::new();
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}</title>\n<style>\n{CSS}</style>\n</head>\n<body>\n<main>\n",
        esc(&input.title)
    );
    let _ = writeln!(s, "<header>\n<h1>{}</h1>", esc(&input.title));
    if !input.subtitle.is_empty() {
        let _ = writeln!(s, "<p class=\"subtitle\">{}</p>", esc(&input.subtitle));
    }
    s.push_str("</header>\n");

    if view.is_blank() {
        s.push_str(
            "<p class=\"empty\"><strong>Nothing to show:</strong> the report was given no \
             dataset records, trials or questionnaires, so there are no scores, tables or \
             figures.</p>\n",
        );
        settings(&mut s, input);
        problems(&mut s, input);
        notes(&mut s, input);
        footer(&mut s, figures);
        return s;
    }
    let has_records = !view.is_empty();
    let problems_shown = input.study.from_study || !input.study.problems.is_empty();

    s.push_str(
        "<nav><strong>Contents</strong><ol><li><a href=\"#settings\">Settings and data</a></li>",
    );
    if problems_shown {
        s.push_str("<li><a href=\"#problems\">Problems</a></li>");
    }
    if has_records {
        s.push_str(
            "<li><a href=\"#quality\">Interface quality (R²)</a></li>\
             <li><a href=\"#representations\">Representations and gimbal lock</a></li>\
             <li><a href=\"#synergies\">Synergies and body segments</a></li>",
        );
    }
    if !view.trials.is_empty() {
        s.push_str("<li><a href=\"#teleoperation\">Teleoperation</a></li>");
    }
    if view.imitation.is_some() {
        s.push_str("<li><a href=\"#imitation\">Imitation recording</a></li>");
    }
    if !view.questionnaires.is_empty() {
        s.push_str("<li><a href=\"#questionnaires\">Questionnaires</a></li>");
    }
    if !input.notes.is_empty() {
        s.push_str("<li><a href=\"#notes\">Notes</a></li>");
    }
    s.push_str("<li><a href=\"#files\">Files</a></li></ol></nav>\n");

    settings(&mut s, input);
    problems(&mut s, input);
    if has_records {
        records_sections(&mut s, view, figures);
    }

    if !view.trials.is_empty() {
        s.push_str("<section id=\"teleoperation\">\n<h2>Teleoperation</h2>\n");
        s.push_str(
            "<p>The closed loop: each participant drives the robot through its course in \
             each condition, through the BoMI with each mapping or with the remote \
             controller. Lower scores are better.</p>\n",
        );
        trial_table(&mut s, view);
        figure(&mut s, figures, 7);
        stats_table(&mut s, &statistics::trials(view));
        s.push_str("</section>\n");
    }

    if let Some(t) = view.imitation {
        s.push_str("<section id=\"imitation\">\n<h2>Imitation recording</h2>\n");
        figure(&mut s, figures, 8);
        imitation_table(&mut s, t);
        s.push_str("</section>\n");
    }

    if !view.questionnaires.is_empty() {
        s.push_str("<section id=\"questionnaires\">\n<h2>Questionnaires</h2>\n");
        figure(&mut s, figures, 9);
        questionnaire_tables(&mut s, view);
        stats_table(&mut s, &statistics::questionnaires(view));
        s.push_str("</section>\n");
    }

    notes(&mut s, input);
    footer(&mut s, figures);
    s
}

/// The sections drawn from the dataset records (figures 1–6).
fn records_sections(s: &mut String, view: &View, figures: &[Figure]) {
    data_table(s, view);
    s.push_str("<section id=\"quality\">\n<h2>Interface quality (R²)</h2>\n");
    let _ = writeln!(
        s,
        "<p>Cross-validated R² of every method, as mean ± sd over participants \
         ({n} datasets in all). The first table is the {rep} representation, the one the \
         figures use.</p>",
        n = view.records.len(),
        rep = esc(view.primary)
    );
    let mut reps: Vec<&str> = vec![view.primary];
    reps.extend(view.representations.iter().filter(|r| **r != view.primary));
    for rep in reps {
        score_table(s, view, rep);
    }
    figure(s, figures, 1);
    stats_table(s, &statistics::methods(view));
    s.push_str("</section>\n");

    s.push_str("<section id=\"representations\">\n<h2>Representations and gimbal lock</h2>\n");
    figure(s, figures, 2);
    gimbal_table(s, view);
    s.push_str(
        "<p class=\"muted\">Statistics: counts of datasets, described rather than tested \
         (each dataset is near lock or not; there is no sample of values to compare).</p>\n",
    );
    figure(s, figures, 3);
    if view.representations.len() > 1 {
        stats_table(s, &statistics::representations(view));
    }
    s.push_str("</section>\n");

    s.push_str("<section id=\"synergies\">\n<h2>Synergies and body segments</h2>\n");
    figure(s, figures, 4);
    synergy_table(s, view);
    figure(s, figures, 5);
    segments_table(s, view);
    figure(s, figures, 6);
    variability_table(s, view);
    if view.robots.len() > 1 {
        stats_table(s, &statistics::variability(view));
    }
    s.push_str("</section>\n");
}

/// The study's problems, or that there are none.
fn problems(s: &mut String, input: &ReportInput) {
    let list = input.study.problems;
    if !input.study.from_study && list.is_empty() {
        return;
    }
    s.push_str("<section id=\"problems\">\n<h2>Problems</h2>\n");
    if list.is_empty() {
        s.push_str("<p class=\"ok\">No problems: every file the study refers to is there and consistent.</p>\n");
    } else {
        let _ = writeln!(
            s,
            "<p class=\"empty\"><strong>{} problem(s)</strong> in the study folder; the report \
             leaves out what they affect. Each says what to do (<code>bomi study check</code> \
             lists them too).</p>\n<ul class=\"problems\">",
            list.len()
        );
        for p in list {
            let place = match p.line {
                Some(l) => format!("{}:{l}", p.file.display()),
                None => p.file.display().to_string(),
            };
            let _ = writeln!(
                s,
                "<li><code>{}</code>: {} — <em>{}</em></li>",
                esc(&place),
                esc(&p.what),
                esc(&p.fix)
            );
        }
        s.push_str("</ul>\n");
    }
    s.push_str("</section>\n");
}

/// A statistics table: one row per comparison, the primary test and its parametric check.
fn stats_table(s: &mut String, t: &StatsTable) {
    let _ = writeln!(
        s,
        "<h3 id=\"stats{}\">Statistics for figure {}: {}</h3>\n<p class=\"muted\">{}</p>",
        t.figure,
        t.figure,
        esc(&t.title),
        esc(&t.what)
    );
    if t.rows.is_empty() {
        s.push_str("<p class=\"muted\">No comparison: fewer than two groups.</p>\n");
        return;
    }
    s.push_str(
        "<div class=\"wide\"><table class=\"stats\">\n<thead><tr><th>group</th><th>comparison</th>\
         <th>design</th><th>test</th><th class=\"num\">statistic</th><th class=\"num\">p</th>\
         <th class=\"num\">p (Holm)</th><th>effect size</th><th>parametric check</th></tr></thead>\n<tbody>\n",
    );
    let mut whys: Vec<String> = vec![];
    for row in &t.rows {
        match &row.result {
            Ok(c) => {
                let p = c.primary();
                let design = match c.design {
                    Design::Paired => "paired",
                    Design::Independent => "independent",
                };
                let n: Vec<String> = p.n.iter().map(|v| v.to_string()).collect();
                let check = c.tests.get(1).map_or(String::new(), |q| {
                    format!(
                        "{} = {}, {}, {} = {}",
                        q.test,
                        fmt_dec(q.statistic, 2, "−"),
                        format_p(q.p_value),
                        q.effect_size_name,
                        fmt_dec(q.effect_size, 2, "−")
                    )
                });
                let _ = writeln!(
                    s,
                    "<tr><td>{}</td><td>{} vs {}</td><td>{design} (n = {})</td><td>{}</td>\
                     <td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>\
                     <td>{} = {}</td><td>{}</td></tr>",
                    esc(&row.block),
                    esc(&c.a),
                    esc(&c.b),
                    n.join(", "),
                    esc(&p.test),
                    fmt_dec(p.statistic, 2, "−"),
                    esc(&format_p(p.p_value)),
                    esc(&format_p(c.p_holm)),
                    esc(&p.effect_size_name),
                    fmt_dec(p.effect_size, 2, "−"),
                    esc(&check)
                );
                if !whys.contains(&c.why) {
                    whys.push(c.why.clone());
                }
            }
            Err(e) => {
                let _ = writeln!(
                    s,
                    "<tr><td>{}</td><td>{}</td><td colspan=\"7\" class=\"muted\">no test: {}</td></tr>",
                    esc(&row.block),
                    esc(&row.label),
                    esc(e)
                );
            }
        }
    }
    s.push_str("</tbody>\n</table></div>\n<p class=\"muted\">Test chosen: ");
    let whys: Vec<String> = whys.iter().map(|w| esc(w)).collect();
    s.push_str(&whys.join("; "));
    s.push_str(
        ". Two-sided tests; p (Holm): Holm's adjustment over the comparisons of this table. \
         Effect sizes: rank-biserial r (−1 to 1, positive when the first group is larger) \
         for the rank tests, Cohen's d or d_z for the t-tests.</p>\n",
    );
}

/// Figure 4's table: per robot, DoF and participant, the reduced synergy's kept
/// variables and the share of variance PC1 explains.
fn synergy_table(s: &mut String, view: &View) {
    let rep = view.primary;
    let _ = writeln!(
        s,
        "<details><summary>Synergies per DoF and participant ({})</summary>\n<div class=\"wide\"><table>\n\
         <thead><tr><th>robot</th><th>DoF</th><th>participant</th><th class=\"num\">PC1 variance</th>\
         <th class=\"num\">corr(s, u)</th><th>kept variables (reduced synergy)</th></tr></thead>\n<tbody>",
        esc(rep)
    );
    for robot in &view.robots {
        let recs = view.select(Some(robot), rep);
        for dof in view.dofs(robot) {
            for r in &recs {
                let full = r.synergies.iter().find(|x| x.dof == dof);
                let reduced = r.reduced.iter().find(|x| x.dof == dof);
                let Some(f) = full else { continue };
                let _ = writeln!(
                    s,
                    "<tr><td>{}</td><td>{}</td><td>{}</td><td class=\"num\">{}%</td>{}<td>{}</td></tr>",
                    esc(robot),
                    esc(dof),
                    esc(&r.participant),
                    fmt_dec(100.0 * f.explained_variance, 1, "−"),
                    num(f.correlation),
                    esc(&reduced.map_or(String::new(), |x| x.kept_names.join(", ")))
                );
            }
        }
    }
    s.push_str(
        "</tbody>\n</table></div></details>\n<p class=\"muted\">Statistics: descriptive. \
         PC1 variance: share of the DoF's manoeuvre variance the synergy explains; corr(s, u): \
         correlation of the synergy's activation with the command there (DESIGN.md §5).</p>\n",
    );
}

/// Figure 8's table: the variables drawn and their correlation with their command.
fn imitation_table(s: &mut String, t: &bomi_core::analysis::ImitationTrace) {
    s.push_str(
        "<h3>Body variables of the imitation</h3>\n<table>\n<thead><tr><th>DoF</th><th>body variable</th>\
         <th class=\"num\">Pearson r with the command</th></tr></thead>\n<tbody>\n",
    );
    for ((v, dof, _), r) in t.variables.iter().zip(&t.correlations) {
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td>{}</td>{}</tr>",
            esc(dof),
            esc(v),
            num(*r)
        );
    }
    s.push_str(
        "</tbody>\n</table>\n<p class=\"muted\">Statistics: descriptive (one recording, its \
         samples are not independent, so no test).</p>\n",
    );
}

/// Figure 9's tables: NASA-TLX per robot and condition, and the preference counts.
fn questionnaire_tables(s: &mut String, view: &View) {
    s.push_str(
        "<h3>NASA-TLX per condition</h3>\n<div class=\"wide\"><table>\n<thead><tr><th>robot</th>\
         <th>condition</th><th class=\"num\">answers</th><th class=\"num\">TLX (mean ± sd)</th>\
         <th class=\"num\">median</th></tr></thead>\n<tbody>\n",
    );
    for robot in view.questionnaire_robots() {
        for (c, values) in tlx_scores(view.questionnaires, robot) {
            let v: Vec<f64> = values.iter().map(|x| x.1).collect();
            let _ = writeln!(
                s,
                "<tr><td>{}</td><td>{}</td><td class=\"num\">{}</td>{}{}</tr>",
                esc(robot),
                esc(&c),
                v.len(),
                mean_sd_cell(Some(MeanSd::of(&v))),
                num(median(&v))
            );
        }
    }
    s.push_str("</tbody>\n</table></div>\n");
    s.push_str(
        "<h3>Preferred interface</h3>\n<table>\n<thead><tr><th>robot</th><th>preferred \
         (participants)</th></tr></thead>\n<tbody>\n",
    );
    for robot in view.questionnaire_robots() {
        let counts: Vec<String> = preference_counts(view.questionnaires, robot)
            .iter()
            .map(|(c, n)| format!("{} {n}", esc(c)))
            .collect();
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td>{}</td></tr>",
            esc(robot),
            if counts.is_empty() {
                "–".to_string()
            } else {
                counts.join(", ")
            }
        );
    }
    s.push_str(
        "</tbody>\n</table>\n<p class=\"muted\">Statistics for the preferences: counts, \
         described rather than tested.</p>\n",
    );
}

fn settings(s: &mut String, input: &ReportInput) {
    s.push_str("<section id=\"settings\">\n<h2>Settings and data</h2>\n");
    if input.settings.is_empty() {
        s.push_str("<p class=\"muted\">No settings were recorded.</p>\n");
    } else {
        s.push_str("<table>\n<thead><tr><th>setting</th><th>value</th></tr></thead>\n<tbody>\n");
        for (k, v) in &input.settings {
            let _ = writeln!(s, "<tr><td>{}</td><td>{}</td></tr>", esc(k), esc(v));
        }
        s.push_str("</tbody>\n</table>\n");
    }
    s.push_str("</section>\n");
}

fn data_table(s: &mut String, view: &View) {
    s.push_str(
        "<h3>Datasets</h3>\n<div class=\"wide\"><table>\n<thead><tr><th>robot</th><th>DoFs</th>",
    );
    for rep in &view.representations {
        let _ = write!(s, "<th class=\"num\">{}</th>", esc(rep));
    }
    s.push_str("</tr></thead>\n<tbody>\n");
    for robot in &view.robots {
        let _ = write!(
            s,
            "<tr><td>{}</td><td>{}</td>",
            esc(robot),
            esc(&view.dofs(robot).join(", "))
        );
        for rep in &view.representations {
            let _ = write!(
                s,
                "<td class=\"num\">{}</td>",
                view.select(Some(robot), rep).len()
            );
        }
        s.push_str("</tr>\n");
    }
    s.push_str("</tbody>\n</table></div>\n<p class=\"muted\">Participants per robot and representation.</p>\n");
}

fn score_table(s: &mut String, view: &View, rep: &str) {
    let mut columns: Vec<(String, Vec<MethodScore>, usize)> = view
        .robots
        .iter()
        .map(|r| {
            (
                r.to_string(),
                view.scores(Some(r), rep),
                view.select(Some(r), rep).len(),
            )
        })
        .collect();
    if view.robots.len() > 1 {
        columns.push((
            "all robots".into(),
            view.scores(None, rep),
            view.select(None, rep).len(),
        ));
    }
    let _ = writeln!(
        s,
        "<h3>R² per method, {} representation (mean ± sd over participants)</h3>",
        esc(rep)
    );
    s.push_str("<div class=\"wide\"><table>\n<thead><tr><th>method</th>");
    for (name, _, n) in &columns {
        let _ = write!(
            s,
            "<th class=\"num\">{}<br><span class=\"muted\">n = {n}</span></th>",
            esc(name)
        );
    }
    s.push_str("</tr></thead>\n<tbody>\n");
    let mut blocks = vec![("clean", false)];
    if view.has_noisy() {
        blocks.push(("noisy", true));
    }
    for (block, noisy) in blocks {
        let _ = writeln!(
            s,
            "<tr class=\"block\"><th colspan=\"{}\">{block}</th></tr>",
            columns.len() + 1
        );
        for m in &view.methods {
            let _ = write!(s, "<tr><td>{}</td>", esc(m));
            for (_, scores, _) in &columns {
                let found = scores.iter().find(|x| x.method == *m);
                let cell = match (found, noisy) {
                    (Some(x), false) => Some(x.clean),
                    (Some(x), true) => x.noisy,
                    (None, _) => None,
                };
                s.push_str(&mean_sd_cell(cell));
            }
            s.push_str("</tr>\n");
        }
    }
    s.push_str("</tbody>\n</table></div>\n");
}

fn gimbal_table(s: &mut String, view: &View) {
    let per = view.gimbal();
    let labels = View::gimbal_labels(&per);
    s.push_str("<h3>Datasets near gimbal lock</h3>\n<div class=\"wide\"><table>\n<thead><tr><th>Euler triple</th>");
    for g in &per {
        let _ = write!(s, "<th class=\"num\">{}</th>", esc(g.representation));
    }
    s.push_str("</tr></thead>\n<tbody>\n");
    for l in &labels {
        let _ = write!(s, "<tr><td>{}</td>", esc(l));
        for g in &per {
            match g.per_label.iter().find(|(x, _)| x == l) {
                Some((_, c)) => {
                    let _ = write!(s, "<td class=\"num\">{c}</td>");
                }
                None => s.push_str("<td class=\"num muted\">–</td>"),
            }
        }
        s.push_str("</tr>\n");
    }
    s.push_str("<tr><th>any triple</th>");
    for g in &per {
        let (near, n) = (g.near, g.datasets);
        let _ = write!(s, "<th class=\"num\">{near} of {n}</th>");
    }
    s.push_str("</tr>\n</tbody>\n</table></div>\n");
}

fn segments_table(s: &mut String, view: &View) {
    let rep = view.segment_rep;
    let _ = writeln!(
        s,
        "<h3>Body segments per robot ({})</h3>\n<div class=\"wide\"><table>\n<thead><tr>\
         <th>robot</th><th class=\"num\">participants</th>\
         <th class=\"num\">mean segments used</th><th>relevant segments (share of \
         participants)</th></tr></thead>\n<tbody>",
        esc(rep)
    );
    for robot in &view.robots {
        let recs = view.select(Some(robot), rep);
        if recs.is_empty() {
            continue;
        }
        let segs: Vec<String> = relevant_segments(&recs)
            .iter()
            .map(|(seg, share)| format!("{} {}%", esc(seg), fmt_dec(100.0 * share, 0, "−")))
            .collect();
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td class=\"num\">{}</td>{}<td>{}</td></tr>",
            esc(robot),
            recs.len(),
            num(mean_segments_used(&recs)),
            segs.join(", ")
        );
    }
    s.push_str("</tbody>\n</table></div>\n");
}

fn variability_table(s: &mut String, view: &View) {
    let rep = view.primary;
    let rows: Vec<(&str, Vec<(String, f64)>)> = view
        .robots
        .iter()
        .map(|r| (*r, synergy_deviation(&view.select(Some(r), rep))))
        .collect();
    let mut participants: Vec<&str> = vec![];
    for (_, devs) in &rows {
        for (p, _) in devs {
            if !participants.contains(&p.as_str()) {
                participants.push(p);
            }
        }
    }
    let _ = writeln!(
        s,
        "<h3>Distance to the median synergy ({})</h3>\n<div class=\"wide\"><table>\n\
         <thead><tr><th>robot</th>",
        esc(rep)
    );
    for p in &participants {
        let _ = write!(s, "<th class=\"num\">{}</th>", esc(p));
    }
    s.push_str("<th class=\"num\">median</th></tr></thead>\n<tbody>\n");
    for (robot, devs) in &rows {
        let _ = write!(s, "<tr><td>{}</td>", esc(robot));
        for p in &participants {
            match devs.iter().find(|(x, _)| x == p) {
                Some((_, d)) => s.push_str(&num(*d)),
                None => s.push_str("<td class=\"num muted\">–</td>"),
            }
        }
        let values: Vec<f64> = devs.iter().map(|d| d.1).collect();
        let _ = writeln!(s, "{}</tr>", num(median(&values)));
    }
    s.push_str(
        "</tbody>\n</table></div>\n<p class=\"muted\">Euclidean distance between each \
         participant's full-synergy coefficients and the element-wise median over the \
         robot's participants (synergy_deviation); the median column is the line of \
         figure 6.</p>\n",
    );
}

fn trial_table(s: &mut String, view: &View) {
    s.push_str(
        "<h3>Task score per condition (mean ± sd over participants)</h3>\n<div class=\"wide\"><table>\n\
         <thead><tr><th>robot</th><th>score (lower is better)</th><th>condition</th>\
         <th class=\"num\">trials</th><th class=\"num\">score</th>\
         <th class=\"num\">completed</th><th class=\"num\">mean hits</th></tr></thead>\n<tbody>\n",
    );
    for row in view.trial_rows() {
        for t in &row.scores {
            let _ = writeln!(
                s,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td class=\"num\">{}</td>{}\
                 <td class=\"num\">{:.0}%</td>{}</tr>",
                esc(row.robot),
                esc(row.score_name),
                esc(&t.condition),
                t.trials,
                mean_sd_cell(t.score),
                t.completion * 100.0,
                num(t.mean_hits)
            );
        }
    }
    s.push_str(
        "</tbody>\n</table></div>\n<p class=\"muted\">Score: the task's main metric over \
         the trials that have one; completed: share of trials that finished the course in \
         time; mean hits: gates hit or holes done per trial. Figure 7.</p>\n",
    );
}

/// Figure number `n`, when it was drawn.
fn figure(s: &mut String, figures: &[Figure], n: usize) {
    let Some(f) = figures.iter().find(|f| f.number == n) else {
        return;
    };
    let _ = write!(
        s,
        "<figure id=\"fig{n}\">\n{}\n<figcaption><strong>Figure {n}. {}.</strong> {} \
         <a href=\"{}\">SVG</a></figcaption>\n</figure>\n",
        f.svg.trim_end(),
        esc(&f.title),
        esc(&f.caption),
        attr(f.file)
    );
}

fn notes(s: &mut String, input: &ReportInput) {
    if input.notes.is_empty() {
        return;
    }
    s.push_str("<section id=\"notes\">\n<h2>Notes</h2>\n");
    for n in &input.notes {
        let _ = writeln!(s, "<p>{}</p>", esc(n));
    }
    s.push_str("</section>\n");
}

fn footer(s: &mut String, figures: &[Figure]) {
    s.push_str("<section id=\"files\">\n<h2>Files</h2>\n<ul>\n");
    s.push_str(
        "<li><a href=\"summary.json\">summary.json</a> — every number of this report, the \
         settings and the records</li>\n",
    );
    for f in figures {
        let _ = writeln!(
            s,
            "<li><a href=\"{}\">{}</a> — figure {}</li>",
            attr(f.file),
            esc(f.file),
            f.number
        );
    }
    s.push_str("</ul>\n</section>\n");
    let _ = write!(
        s,
        "<footer>Written by bomi-io {}.</footer>\n</main>\n</body>\n</html>\n",
        env!("CARGO_PKG_VERSION")
    );
}
