//! `bomi evaluate`: cross-validated comparison of methods on one or more datasets.

use anyhow::{Context, Result};
use bomi_core::eval::{compare, CvScheme, EvalConfig, NoiseSpec};
use bomi_core::method::{MethodOptions, MethodSpec};
use rayon::prelude::*;

use super::write_file;
use crate::args::EvaluateArgs;
use crate::report;

/// Reads every table, compares the methods, prints the table and writes the JSON.
pub fn run(args: EvaluateArgs) -> Result<()> {
    let methods = MethodSpec::parse_list(
        &args.methods,
        MethodOptions {
            k: args.k,
            alpha: args.alpha,
        },
    )?;
    let mut noise = NoiseSpec::parse(&args.noise).context("--noise")?;
    if let Some(n) = noise.as_mut() {
        n.on_training = args.noise_training;
    }
    let config = EvalConfig {
        scheme: CvScheme::parse(&args.cv).context("--cv")?,
        noise,
        seed: args.seed,
    };
    let representation = args
        .representation
        .as_deref()
        .map(bomi_core::body::Representation::parse)
        .transpose()?;
    // Feature tables, or recordings (.mcap) whose features are computed here; read in
    // parallel, the first unreadable input in the order given reported.
    let read: Vec<Result<_>> = args
        .inputs
        .par_iter()
        .map(|path| {
            Ok((
                path.display().to_string(),
                super::export::dataset_from_input(path, representation)?,
            ))
        })
        .collect();
    let datasets = read.into_iter().collect::<Result<Vec<_>>>()?;
    let comparison = compare(&datasets, &methods, &config)?;
    print!("{}", report::comparison_table(&comparison, args.per_dof));
    if let Some(path) = &args.json {
        let json = serde_json::to_string_pretty(&comparison).context("serialising scores")?;
        write_file(path, &json)?;
        println!("scores written to {}", path.display());
    }
    Ok(())
}
