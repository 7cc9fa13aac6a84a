//! # teleop-cli — the `teleop` command-line program
//!
//! A thin layer over the libraries: [`cli`] declares the arguments,
//! [`sysfile`] reads and writes system files, [`commands`] turns arguments into library calls and
//! lays out results as JSON or text ([`render`]). `main.rs` maps errors to exit codes: 2 for
//! [`error::InputError`] (bad input), 1 for anything else (a failed computation).
#![deny(missing_docs)]

pub mod cli;
pub mod commands;
pub mod error;
pub mod grid;
pub mod heatmap;
pub mod interrupt;
pub mod manual;
pub mod outdir;
pub mod progress;
pub mod render;
pub mod svg;
pub mod sysfile;

use cli::{Cli, Command, LtiCommand};

/// What a command produced: the JSON document of the contract and the text for a person.
#[derive(Debug, Clone)]
pub struct Output {
    /// The `--json` form.
    pub json: serde_json::Value,
    /// The text form.
    pub text: String,
}

/// The system file a command reads, for error messages.
fn source_of(cli: &Cli) -> Option<&str> {
    let path = match &cli.command {
        Command::Analyze(a) => a.file.as_deref()?,
        Command::Simulate(a) => &a.file,
        Command::Lti(LtiCommand::Poles(a) | LtiCommand::Zeros(a)) => &a.sys,
        Command::Lti(LtiCommand::Freqresp(a)) => &a.common.sys,
        Command::Lti(LtiCommand::Norm(a)) => &a.common.sys,
        Command::Lti(LtiCommand::C2d(a)) => &a.common.sys,
        Command::Lti(LtiCommand::Hinfsyn(a)) => &a.plant,
        Command::Lti(LtiCommand::Musyn(a)) => &a.plant,
        Command::Register(a) => &a.pairs,
        Command::Fpaa(a) => &a.design,
        Command::Identify(commands::identify::IdentifyCommand::Hybrid(a)) => &a.log,
        Command::Identify(commands::identify::IdentifyCommand::Greybox(a)) => &a.log,
        Command::Mu(a) => &a.matrix,
        Command::Qc(a) => a.scenario.as_deref()?,
        Command::Experiment(_) | Command::Completions(_) | Command::Man(_) => return None,
        Command::Robust(a) => &a.file,
    };
    Some(if path == "-" {
        sysfile::STDIN_NAME
    } else {
        path
    })
}

/// Run a parsed command line; returns the text to print on stdout. A failed computation's error
/// is prefixed with the file name (input errors name their file or option already).
pub fn run(cli: &Cli) -> anyhow::Result<String> {
    run_command(cli).map_err(|e| match source_of(cli) {
        Some(src) if e.downcast_ref::<error::InputError>().is_none() => e.context(src.to_string()),
        _ => e,
    })
}

fn run_command(cli: &Cli) -> anyhow::Result<String> {
    let (out, json) = match &cli.command {
        Command::Analyze(a) => (commands::analyze::analyze(a)?, a.json),
        Command::Simulate(a) => (commands::simulate::simulate(a)?, a.json),
        Command::Lti(LtiCommand::Poles(a)) => (commands::lti::poles(a)?, a.json),
        Command::Lti(LtiCommand::Zeros(a)) => (commands::lti::zeros(a)?, a.json),
        Command::Lti(LtiCommand::Freqresp(a)) => (commands::lti::freqresp(a)?, a.common.json),
        Command::Lti(LtiCommand::Norm(a)) => (commands::lti::norm(a)?, a.common.json),
        Command::Lti(LtiCommand::C2d(a)) => (commands::lti::c2d(a)?, a.common.json),
        Command::Lti(LtiCommand::Hinfsyn(a)) => (commands::hinfsyn::hinfsyn(a)?, a.json),
        Command::Lti(LtiCommand::Musyn(a)) => (commands::musyn::musyn(a)?, a.json),
        Command::Register(a) => (commands::register::register(a)?, a.json),
        Command::Fpaa(a) => (commands::fpaa::fpaa(a)?, a.json),
        Command::Identify(commands::identify::IdentifyCommand::Hybrid(a)) => {
            (commands::identify::hybrid(a)?, a.json)
        }
        Command::Identify(commands::identify::IdentifyCommand::Greybox(a)) => {
            (commands::identify::greybox(a)?, a.json)
        }
        Command::Mu(a) => (commands::mu::mu(a)?, a.json),
        Command::Qc(a) => (commands::qc::qc(a)?, a.json),
        Command::Experiment(a) => (commands::experiment::run(a)?, a.json),
        Command::Robust(a) => (commands::robust::robust(a)?, a.json),
        Command::Completions(a) => return Ok(manual::completions(a.shell)),
        Command::Man(a) => return Ok(manual::man(&a.command)?),
    };
    Ok(if json {
        // one place for every command: no -0.0 in the JSON contract
        let mut s = serde_json::to_string(&render::clean_json(out.json))?;
        s.push('\n');
        s
    } else {
        out.text
    })
}
