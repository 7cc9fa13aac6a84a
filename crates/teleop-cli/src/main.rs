//! `teleop`: parse the command line, run, print, and map errors to exit codes
//! (0 success, 1 a computation failed, 2 bad input). Errors are one line on stderr.

use clap::Parser;
use std::io::Write;
use std::process::ExitCode;
use teleop_cli::cli::Cli;
use teleop_cli::error::InputError;

/// One line: the lines of a multi-line message joined by "; " (by a space after a colon).
fn one_line(s: &str) -> String {
    let mut out = String::new();
    for line in s.lines().map(str::trim).filter(|l| !l.is_empty()) {
        if !out.is_empty() {
            out.push_str(if out.ends_with(':') { " " } else { "; " });
        }
        out.push_str(line);
    }
    out
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion)
                || e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            {
                let code = if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                    2
                } else {
                    0
                };
                let _ = e.print();
                return ExitCode::from(code);
            }
            // usage errors on one line, without the usage block
            let text = e.render().to_string();
            let kept: Vec<&str> = text
                .lines()
                .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
                .collect();
            eprintln!("{} (see --help)", one_line(&kept.join("\n")));
            return ExitCode::from(2);
        }
    };
    teleop_cli::interrupt::install();
    match teleop_cli::run(&cli) {
        Ok(out) => {
            let mut stdout = std::io::stdout().lock();
            // a closed pipe (e.g. `| head`) is not an error worth reporting
            match stdout
                .write_all(out.as_bytes())
                .and_then(|_| stdout.flush())
            {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: cannot write the output: {e}");
                    ExitCode::from(1)
                }
            }
        }
        Err(e) => {
            let code = if e.downcast_ref::<InputError>().is_some() {
                2
            } else {
                1
            };
            eprintln!("error: {}", one_line(&format!("{e:#}")));
            ExitCode::from(code)
        }
    }
}
