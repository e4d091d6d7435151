//! `geonav`: the command line. Thin: it parses arguments, builds a config, and calls the
//! libraries. Every error ends in one line on stderr and a non-zero exit, never a panic.

mod cli;
mod commands;

use std::process::ExitCode;

fn main() -> ExitCode {
    let args = cli::Cli::parse_keeping_every_layer(std::env::args_os());
    init_logging(args.global.verbose);
    if let Some((dropped, level)) = geonav_common::config::load::dropped_by_a_later_level(&args.global.overrides) {
        eprintln!(
            "error: --set {dropped} comes before --set {level}, which starts the level's sources afresh and would drop it: put it after the level"
        );
        return ExitCode::from(2);
    }
    let result = match args.command {
        cli::Command::Field(a) => commands::field::run(&args.global, a),
        cli::Command::Config(a) => commands::config::run(&args.global, a),
        cli::Command::Eval(a) => commands::eval::run(&args.global, a),
        cli::Command::Observe(a) => commands::observe::run(&args.global, a),
        cli::Command::Train(a) => commands::train::run(&args.global, a),
        cli::Command::Plot(a) => commands::plot::run(a),
        cli::Command::Bench(a) => commands::bench::run(&args.global, a),
        cli::Command::Run(a) => commands::run::run(&args.global, a),
        cli::Command::Up(a) => commands::up::run(&args.global, a),
        cli::Command::Chaos(a) => commands::chaos::run(a),
        cli::Command::Router(a) => commands::roles::router(&args.global, a),
        cli::Command::Credentials(a) => commands::credentials::run(&args.global, a),
        cli::Command::Actor(a) => commands::roles::actor(&args.global, a),
        cli::Command::Learner(a) => commands::roles::learner(&args.global, a),
        cli::Command::Distill(a) => commands::distill::run(&args.global, a),
        cli::Command::Report(a) => commands::report::run(&args.global, a),
        cli::Command::Assess(a) => commands::assess::run(&args.global, a),
        cli::Command::Export(a) => commands::export::run(&args.global, a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.downcast_ref::<geonav_system::signals::Interrupted>().is_some() => {
            eprintln!("{}", one_line(&e));
            ExitCode::from(geonav_system::signals::EXIT_INTERRUPTED)
        }
        Err(e) => {
            eprintln!("error: {}", one_line(&e));
            ExitCode::from(2)
        }
    }
}

/// An error and its causes on one line, `outer: cause: cause`, each cause once: an error whose
/// message already quotes its source (`checkpoint PATH: No space left on device`) does not
/// print it twice.
fn one_line(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if !out.contains(&text) {
            if !out.is_empty() {
                out.push_str(": ");
            }
            out.push_str(&text);
        }
    }
    out.replace('\n', " ")
}

fn init_logging(verbose: bool) {
    // zenoh's own info and warnings (session open/close, "gossip is disabled") are noise here;
    // RUST_LOG brings them back.
    let default = if verbose { "debug" } else { "info,zenoh=error,zenoh_transport=error" };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default));
    use std::io::IsTerminal;
    // Colours only on a terminal: role processes log into files.
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_target(false)
        .init();
}
