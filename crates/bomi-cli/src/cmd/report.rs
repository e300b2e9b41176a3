//! `bomi report STUDY --out DIR`: the study's report — HTML with SVG figures and their
//! statistics — recomputing the evaluations whose files are missing from their
//! recordings. `bomi demo` writes its report through [`write`] too.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use bomi_core::analysis::{RecordSettings, DEFAULT_REDUCED_K};
use bomi_core::body::Representation;
use bomi_core::eval::{CvScheme, EvalConfig, NoiseSpec};
use bomi_core::gimbal::GimbalParams;
use bomi_core::method::{MethodOptions, MethodSpec};
use bomi_io::report::{summary_table, write_study_report, ReportFiles, ReportText};
use bomi_io::study::{Recompute, Study, StudyData};
use clap::Args;

use crate::exit::BadInput;

/// Arguments of `bomi report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// The study folder (`bomi study init`).
    pub study: PathBuf,
    /// Report folder (report.html, SVG figures, summary.json).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Methods compared when an evaluation is recomputed from its recording.
    #[arg(
        long,
        default_value = "synergy,synergy-reduced,least-squares,ridge,lasso,pcr,ranked"
    )]
    pub methods: String,
    /// Noise of a recomputed evaluation (`1cm,1deg`, `none`).
    #[arg(long, default_value = "1cm,1deg")]
    pub noise: String,
    /// Seed of a recomputed evaluation's noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Do not recompute missing evaluations (recordings without one are left out).
    #[arg(long)]
    pub no_recompute: bool,
    /// Do not store recomputed evaluations in the study folder.
    #[arg(long)]
    pub no_store: bool,
}

/// Loads the study (recomputing per `recompute`), writes the report into `out` and
/// prints the terminal table, the problems and where the report is.
pub fn write(
    study: &Study,
    out: &Path,
    recompute: Option<&Recompute>,
    text: ReportText,
) -> Result<(ReportFiles, StudyData)> {
    let data = StudyData::load(study, recompute)?;
    let trials: Vec<_> = data.trials.iter().map(|t| t.trial.clone()).collect();
    print!("{}", summary_table(&data.records, &trials));
    if !data.recomputed.is_empty() {
        println!(
            "{} evaluation(s) recomputed from their recordings",
            data.recomputed.len()
        );
    }
    for p in &data.problems {
        eprintln!("problem: {p}");
    }
    let files = write_study_report(out, &data, text)?;
    println!(
        "{} dataset(s), {} trial(s), {} questionnaire answer(s), {} problem(s); report: {}",
        data.records.len(),
        data.trials.len(),
        data.questionnaires.len(),
        data.problems.len(),
        files.html.display()
    );
    Ok((files, data))
}

/// Runs `bomi report`.
pub fn run(args: ReportArgs) -> Result<()> {
    let study = Study::open(&args.study).map_err(|e| BadInput(e.to_string()))?;
    let recompute = if args.no_recompute {
        None
    } else {
        Some(Recompute {
            settings: RecordSettings {
                methods: MethodSpec::parse_list(&args.methods, MethodOptions::default())
                    .context("--methods")?,
                eval: EvalConfig {
                    scheme: CvScheme::Auto,
                    noise: NoiseSpec::parse(&args.noise).context("--noise")?,
                    seed: args.seed,
                },
                gimbal: GimbalParams::default(),
                reduced_k: DEFAULT_REDUCED_K,
            },
            representations: Representation::ALL.to_vec(),
            write: !args.no_store,
        })
    };
    let name = args
        .study
        .canonicalize()
        .ok()
        .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_else(|| args.study.display().to_string());
    let text = ReportText {
        title: format!("bomi study report: {name}"),
        subtitle: format!("study folder {}", args.study.display()),
        settings: vec![
            ("study".into(), args.study.display().to_string()),
            (
                "recomputed evaluations".into(),
                if args.no_recompute {
                    "none (--no-recompute)".into()
                } else {
                    format!(
                        "methods {}, noise {}, seed {}, leave-one-repetition-out",
                        args.methods, args.noise, args.seed
                    )
                },
            ),
            ("bomi version".into(), env!("CARGO_PKG_VERSION").into()),
        ],
        notes: vec![],
    };
    write(&study, &args.out, recompute.as_ref(), text)?;
    Ok(())
}
