//! `teleop completions SHELL` and `teleop man [COMMAND]`: the shell completion scripts
//! (`clap_complete`) and the manual pages in roff (`clap_mangen`), made from the same argument
//! declarations as `--help`, so they cannot drift from it.

use crate::cli::Cli;
use crate::error::InputError;
use clap::CommandFactory;

/// The completion script of `teleop` for `shell`.
pub fn completions(shell: clap_complete::Shell) -> String {
    let mut cmd = Cli::command();
    let mut out = Vec::new();
    clap_complete::generate(shell, &mut cmd, "teleop", &mut out);
    String::from_utf8_lossy(&out).into_owned()
}

/// The roff manual page of `teleop` (empty `path`) or of the subcommand `path`
/// (e.g. `["lti", "norm"]`); an unknown command is bad input naming the ones that exist.
pub fn man(path: &[String]) -> Result<String, InputError> {
    let mut cmd = Cli::command();
    cmd.build();
    let mut name = String::from("teleop");
    for part in path {
        let known: Vec<String> = cmd
            .get_subcommands()
            .filter(|c| !c.is_hide_set())
            .map(|c| c.get_name().to_string())
            .collect();
        let Some(sub) = cmd.find_subcommand(part).cloned() else {
            let allowed = if known.is_empty() {
                format!("`{name}` has no subcommands")
            } else {
                format!("the commands of `{name}` are {}", known.join(", "))
            };
            return Err(InputError::new(
                "COMMAND",
                format!(
                    "unknown command {:?} ({allowed})",
                    teleop_lti::message::key(part)
                ),
            ));
        };
        name = format!("{name}-{}", sub.get_name());
        // clap names are &'static str; one page is printed and the process ends
        let page: &'static str = name.clone().leak();
        cmd = sub.name(page);
    }
    let mut out = Vec::new();
    clap_mangen::Man::new(cmd)
        .render(&mut out)
        .map_err(|e| InputError::new("COMMAND", format!("cannot render the page: {e}")))?;
    Ok(String::from_utf8_lossy(&out).into_owned())
}
