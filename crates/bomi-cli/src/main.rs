//! `bomi` — personalised body-machine interfaces from motion capture.
//!
//! The binary only parses arguments, reports progress and prints; the work is done by the
//! library crates (`bomi-core`, `bomi-io`, `bomi-sim`, …).

mod args;
mod cmd;
mod exit;
mod report;

use clap::Parser;

/// Restores the default action of SIGPIPE, which the Rust runtime ignores, so that
/// `bomi … | head` ends quietly when the reader closes the pipe instead of panicking in
/// `println!`.
#[cfg(unix)]
fn restore_sigpipe() {
    // SAFETY: called first thing in `main`, before any other thread exists; setting a
    // signal's disposition to its default has no other effect on the process.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() {
    #[cfg(unix)]
    restore_sigpipe();
    let cli = args::Cli::parse();
    let result = match cli.command {
        args::Command::Demo(a) => cmd::demo::run(a),
        args::Command::Protocol(a) => cmd::protocol::run(a),
        args::Command::Synth(a) => cmd::synth::run(a),
        args::Command::Import(a) => cmd::import::run(a),
        args::Command::Inspect(a) => cmd::inspect::run(a),
        args::Command::Export(a) => cmd::export::run(a),
        args::Command::Recover(a) => cmd::recover::run(a),
        args::Command::Robots(a) => cmd::robots::run(a),
        args::Command::Fit(a) => cmd::fit::run(a),
        args::Command::Evaluate(a) => cmd::evaluate::run(a),
        args::Command::Apply(a) => cmd::apply::run(a),
        args::Command::Simulate(a) => cmd::simulate::run(a),
        args::Command::Run(a) => cmd::run::run(a),
        args::Command::Studio(a) => cmd::studio::run(a),
        args::Command::Study(a) => cmd::study::run(a),
        args::Command::Report(a) => cmd::report::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(exit::code_for(&e));
    }
}
