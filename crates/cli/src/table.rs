//! The command line's flags, built from the options table (`amnav::options`): each option's
//! flag, help, default, value and relations come from its one declaration, and what was given
//! goes back to the library as [`Given`], which reads it into the command's request as it reads
//! Python's keywords.

use amnav::options::{Arg as OptionArg, Field, FieldKind, Given, Takes, CHECK, RENDER, RUN, SWEEP};
use clap::builder::{PossibleValue, PossibleValuesParser};
use clap::{Arg, ArgAction, ArgGroup, ArgMatches, Command};
use std::path::PathBuf;

/// Option `name`'s help, as the table declares it, in the command line's words.
fn opt(fields: &'static [Field], name: &str) -> String {
    amnav::word(amnav::options::help(fields, name), &crate::cli::flag)
}

/// The clap argument of one option of `fields`.
fn arg(fields: &'static [Field], field: &Field) -> Arg {
    let mut arg = Arg::new(field.name).help(opt(fields, field.name));
    if field.kind != FieldKind::Positional {
        arg = arg.long(field.name.replace('_', "-"));
    }
    arg = match field.kind {
        FieldKind::Flag => return relations(arg.action(ArgAction::SetTrue), field),
        FieldKind::Many => arg.action(ArgAction::Append),
        FieldKind::Value | FieldKind::Positional => arg.action(ArgAction::Set),
    };
    // Named as clap's derive names a field's value: its name in capitals.
    let shown = field
        .value_name
        .map_or_else(|| field.name.to_uppercase(), std::borrow::ToOwned::to_owned);
    arg = arg.value_name(shown);
    arg = match field.takes {
        Takes::Text => arg,
        Takes::Count | Takes::Seeds => arg.value_parser(|text: &str| {
            text.parse::<u64>()
                .map(|_| text.to_owned())
                .map_err(|e| e.to_string())
        }),
        Takes::Choice(names) => {
            let values = names()
                .into_iter()
                .map(|(name, help)| PossibleValue::new(name).help(help));
            arg.value_parser(PossibleValuesParser::new(values))
        }
    };
    if let Some(default) = field.default {
        arg = arg.default_value(default);
    }
    relations(arg, field)
}

/// `arg` with the options its field needs beside it, or cannot be given with.
fn relations(mut arg: Arg, field: &Field) -> Arg {
    if let Some(other) = field.requires {
        arg = arg.requires(other);
    }
    if let Some(other) = field.conflicts {
        arg = arg.conflicts_with(other);
    }
    arg
}

/// `cmd` with a flag for each option of `fields`, in the table's order, and, with `render` and
/// `animate`, the `pictures` group (either) the picture options need.
fn table_args(cmd: Command, fields: &'static [Field]) -> Command {
    let cmd = fields.iter().fold(cmd, |cmd, field| {
        cmd.arg(arg(fields, field).required(field.required))
    });
    let has = |name| amnav::options::get(fields, name).is_some();
    match has("render") && has("animate") {
        true => cmd.group(
            ArgGroup::new("pictures")
                .args(["render", "animate"])
                .multiple(true),
        ),
        false => cmd,
    }
}

/// What was given for the options of `fields`, read back from clap's matches.
fn given(m: &ArgMatches, fields: &'static [Field]) -> Result<Given, clap::Error> {
    let mut given = Given::new(fields);
    for field in fields {
        let value = match field.kind {
            FieldKind::Flag => OptionArg::Flag(m.get_flag(field.name)),
            FieldKind::Many => OptionArg::Many(
                m.get_many::<String>(field.name)
                    .map(|v| v.cloned().collect())
                    .unwrap_or_default(),
            ),
            FieldKind::Value | FieldKind::Positional => match m.get_one::<String>(field.name) {
                Some(text) => OptionArg::One(text.clone()),
                None => continue,
            },
        };
        given.set(field.name, value).map_err(|e| {
            clap::Error::raw(
                clap::error::ErrorKind::InvalidValue,
                amnav::word(&e.to_string(), &crate::cli::flag),
            )
        })?;
    }
    Ok(given)
}

/// `amnav run`'s flags: the table's [`RUN`] options, and the command line's own `--out` and
/// `--force` (Python's `Run.save(out, force=)`).
#[derive(Debug, Clone)]
pub struct RunArgs {
    /// The options given.
    pub given: Given,
    /// The output folder.
    pub out: PathBuf,
    /// Replace an output folder amnav made for another command or definition.
    pub force: bool,
}

impl clap::FromArgMatches for RunArgs {
    fn from_arg_matches(m: &ArgMatches) -> Result<Self, clap::Error> {
        Ok(RunArgs {
            given: given(m, &RUN)?,
            out: m.get_one::<PathBuf>("out").cloned().unwrap_or_default(),
            force: m.get_flag("force"),
        })
    }

    fn update_from_arg_matches(&mut self, m: &ArgMatches) -> Result<(), clap::Error> {
        *self = Self::from_arg_matches(m)?;
        Ok(())
    }
}

impl clap::Args for RunArgs {
    fn augment_args(cmd: Command) -> Command {
        table_args(cmd, &RUN)
            .arg(
                Arg::new("out")
                    .long("out")
                    .help("The output folder")
                    .value_name("OUT")
                    .value_parser(clap::value_parser!(PathBuf))
                    .default_value("out/run"),
            )
            .arg(
                Arg::new("force")
                    .long("force")
                    .action(ArgAction::SetTrue)
                    .help("Replace an output folder amnav made for another command or definition (its files only)"),
            )
    }

    fn augment_args_for_update(cmd: Command) -> Command {
        Self::augment_args(cmd)
    }
}

/// A command whose flags are the table's options `$fields` alone: what was given.
macro_rules! table_command {
    ($(#[$doc:meta])* $name:ident, $fields:expr) => {
        $(#[$doc])*
        #[derive(Debug, Clone)]
        pub struct $name {
            /// The options given.
            pub given: Given,
        }

        impl clap::FromArgMatches for $name {
            fn from_arg_matches(m: &ArgMatches) -> Result<Self, clap::Error> {
                Ok($name {
                    given: given(m, &$fields)?,
                })
            }

            fn update_from_arg_matches(&mut self, m: &ArgMatches) -> Result<(), clap::Error> {
                *self = Self::from_arg_matches(m)?;
                Ok(())
            }
        }

        impl clap::Args for $name {
            fn augment_args(cmd: Command) -> Command {
                table_args(cmd, &$fields)
            }

            fn augment_args_for_update(cmd: Command) -> Command {
                Self::augment_args(cmd)
            }
        }
    };
}

table_command!(
    /// `amnav sweep`'s flags: the table's [`SWEEP`] options.
    SweepArgs,
    SWEEP
);

table_command!(
    /// `amnav bench`'s flags: the table's [`BENCH`](amnav::BENCH) options.
    BenchArgs,
    amnav::BENCH
);

table_command!(
    /// `amnav check`'s flags: the table's [`CHECK`] options.
    CheckArgs,
    CHECK
);

table_command!(
    /// `amnav render`'s flags: the table's [`RENDER`] options.
    RenderArgs,
    RENDER
);
