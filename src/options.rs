//! The options of `amnav run` and `amnav sweep`, declared once: each option's name, help,
//! default and what it takes. The command line builds its flags from here (`--image-size`), the
//! Python package its keywords (`image_size=`); each front end hands what it was given to the
//! library as [`Given`], and one function reads it into the command's request
//! ([`crate::RunRequest::from_options`]), so the two front ends cannot drift. A test checks that
//! both carry every option with the same default.

use amnav_engine::backend::BackendChoice;
use amnav_engine::choice::Choice;
use amnav_engine::error::{Error, Result};
use amnav_engine::gpu::GpuApi;
use amnav_engine::model::params::Preset;
use amnav_engine::model::robots::Arrived;
use std::collections::BTreeMap;

/// How an option takes its value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FieldKind {
    /// On or off: `--render`, `render=True`.
    Flag,
    /// One value.
    Value,
    /// Any number of values: `--set` repeated, `set=[...]` in Python.
    Many,
    /// The command's argument: `amnav sweep FILE`, `sweep(file)`.
    Positional,
}

/// What an option's value is, as both front ends check it.
#[derive(Clone, Copy, Debug)]
pub enum Takes {
    /// Text the command reads itself (a world, a range, a setting).
    Text,
    /// A whole number.
    Count,
    /// A count of seeds (0..N-1), or, from Python, the seeds themselves.
    Seeds,
    /// One of a [`Choice`]'s names: each name with its help, as `--help` lists them.
    Choice(fn() -> Vec<(&'static str, &'static str)>),
}

/// A [`Choice`]'s names, each with its help.
fn names<T: Choice>() -> Vec<(&'static str, &'static str)> {
    T::CHOICES
        .iter()
        .map(|(_, name, help)| (*name, *help))
        .collect()
}

/// One option of a command.
#[derive(Clone, Copy, Debug)]
pub struct Field {
    /// Its name: Python's keyword, and the flag with `-` for `_` (`gpu_api`, `--gpu-api`).
    pub name: &'static str,
    /// What it does, as both front ends' help shows it.
    pub help: &'static str,
    /// Its default as text (`"1000"`, `"auto"`), or `None` when it has none: a flag is off,
    /// an unset value takes what the command works out (the preset's trials, say).
    pub default: Option<&'static str>,
    /// How it takes its value.
    pub kind: FieldKind,
    /// What its value is.
    pub takes: Takes,
    /// How help names its value (`A..B`), when not by its name.
    pub value_name: Option<&'static str>,
    /// The option it needs beside it (`frozen` needs `train_worlds`), or `pictures`: `render`
    /// or `animate`.
    pub requires: Option<&'static str>,
    /// The option it cannot be given with (`seeds` and `seed`).
    pub conflicts: Option<&'static str>,
    /// Whether it must be given (`run`'s world, `render`'s folder).
    pub required: bool,
    /// How Python's call takes it.
    pub python: Keyword,
}

/// How Python's call takes an option.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Keyword {
    /// As a keyword of its name (`seeds=`).
    Same,
    /// As a keyword of another name (`check`'s `presets=`).
    As(&'static str),
    /// Not as a keyword: how it takes it instead, or `—`.
    Not(&'static str),
}

/// An option named `name`, taking its value as `kind` says, with its default and its help
/// (text unless a builder below says otherwise).
pub const fn field(
    name: &'static str,
    kind: FieldKind,
    default: Option<&'static str>,
    help: &'static str,
) -> Field {
    Field {
        name,
        help,
        default,
        kind,
        takes: Takes::Text,
        value_name: None,
        requires: None,
        conflicts: None,
        required: false,
        python: Keyword::Same,
    }
}

impl Field {
    /// The option takes a whole number.
    pub const fn count(mut self) -> Field {
        self.takes = Takes::Count;
        self
    }

    /// The option takes one of `T`'s names.
    pub const fn choice<T: Choice>(mut self) -> Field {
        self.takes = Takes::Choice(names::<T>);
        self
    }

    /// Help names the option's value `name`.
    pub const fn shown(mut self, name: &'static str) -> Field {
        self.value_name = Some(name);
        self
    }

    /// The option needs `other` beside it.
    pub const fn requires(mut self, other: &'static str) -> Field {
        self.requires = Some(other);
        self
    }

    /// Python's call takes the option as `python` says.
    pub const fn python(mut self, python: Keyword) -> Field {
        self.python = python;
        self
    }

    /// The option must be given.
    pub const fn required(mut self) -> Field {
        self.required = true;
        self
    }
}

use FieldKind::{Flag, Many, Positional, Value};

/// The image size every picture is drawn at unless asked otherwise, as text: it is
/// [`crate::DEFAULT_IMAGE_SIZE`] (a test checks it).
const IMAGE_SIZE_TEXT: &str = "1600";

// The options run and sweep share, word for word.
const BACKEND: Field = field(
    "backend",
    Value,
    Some("auto"),
    "Where to run: a GPU adapter if there is one (auto), the CPU path, or the GPU",
)
.choice::<BackendChoice>();
/// `gpu_api`, on every command that reaches a GPU.
pub const GPU_API: Field = field("gpu_api", Value, Some("auto"), "The graphics API to reach the GPU through: auto (WGPU_BACKEND when set, otherwise Vulkan, Metal or DX12, then OpenGL), vulkan, gl, metal, dx12").choice::<GpuApi>();
/// `threads`, on every command that runs on the CPU path.
pub const THREADS: Field = field(
    "threads",
    Value,
    None,
    "Worker threads of the CPU path (default: all cores)",
)
.count();
const IMAGE_SIZE: Field = field(
    "image_size",
    Value,
    Some(IMAGE_SIZE_TEXT),
    "Pixels on the long side of each picture",
)
.count()
.requires("pictures");

/// The options of `amnav run` and `amnav.run`.
pub const RUN: [Field; 22] = [
    field("world", Value, None, "A world file or shipped world name, or a family file or shipped family name (with ⟨worlds⟩)").required(),
    field("worlds", Value, None, "Worlds A..B (A to B-1) of the family, each with the ⟨seeds⟩").shown("A..B"),
    field("train_worlds", Value, None, "Train first: trial k of every seed in world k of A..B of the family, the memory carried on; then ⟨trials⟩ trials in each of ⟨worlds⟩, the held-out worlds").shown("A..B"),
    field("frozen", Flag, None, "Evaluate on the held-out worlds with learning off (with ⟨train_worlds⟩)").requires("train_worlds"),
    field("preset", Value, Some("default"), "The preset, applied before every ⟨set⟩").choice::<Preset>(),
    field("set", Many, None, "Set a parameter, as KEY=VALUE (repeatable)").shown("KEY=VALUE"),
    Field { takes: Takes::Seeds, conflicts: Some("seed"), ..field("seeds", Value, None, "Run seeds 0..N-1 (default: 1000; 100 for a curriculum)") },
    field("seed", Value, None, "Run the single seed S instead").count(),
    field("trials", Value, None, "Trials per instance (the same as ⟨set trials=N⟩; default: the preset's)").count(),
    field("trace", Value, Some("0"), "Write the trajectories of the first K instances to OUT/traces/").count().shown("K"),
    ROBOTS,
    ARRIVED,
    SHARED_MEMORY,
    BACKEND,
    GPU_API,
    THREADS,
    field("render", Flag, None, "Draw the run's pictures into OUT/ (tracing the first instance for them)"),
    IMAGE_SIZE,
    ANIMATE,
    FRAME_SIZE,
    FPS,
    SWARM,
];

// The animation's options, on `run` and `render`.
const ANIMATE: Field = field("animate", Flag, None, "Also draw trajectory.png and swarm.png, animated PNGs of the traced instance and of the first ⟨swarm⟩ instances (with `run`, implies ⟨render⟩)");
const FRAME_SIZE: Field = field(
    "frame_size",
    Value,
    Some("400"),
    "Pixels on the long side of an animation's frame (the swarm's, of each trial's panel)",
)
.count()
.requires("animate");
const FPS: Field = field("fps", Value, Some("20"), "Frames per second")
    .count()
    .requires("animate");
const SWARM: Field = field("swarm", Value, None, "The first instances the swarm shows, with `run` [default: 1000]; `render` draws the swarm the run sampled").count().requires("animate");

/// The options of `amnav check` (Python's `amnav.check` takes its worlds as its first
/// argument and its presets as `presets=`).
pub const CHECK: [Field; 11] = [
    field("world", Many, None, "World files, shipped world names or family files (repeatable; default: every shipped world)").python(Keyword::Not("the first argument")),
    field("worlds", Value, None, "Worlds A..B (A to B-1) of each family file").shown("A..B").python(Keyword::Not("—")),
    field("seeds", Value, Some("100"), "Seeds 0..N-1 for each world and preset").count(),
    field("preset", Many, None, "Presets (repeatable; default: all three)").choice::<Preset>().python(Keyword::As("presets")),
    field("trials", Value, None, "Trials per instance").count(),
    field("set", Many, None, "Set a parameter for every preset, as KEY=VALUE (repeatable)").shown("KEY=VALUE"),
    GPU_API,
    Field { conflicts: Some("gpu_api"), ..field("every_api", Flag, None, "Compare the CPU path with every graphics API that has an adapter, a line each").python(Keyword::Not("—")) },
    ROBOTS,
    ARRIVED,
    SHARED_MEMORY,
];

/// The options of `amnav render` (Python's `amnav.render` takes ⟨image_size⟩ and an
/// `animate` of its own shape).
pub const RENDER: [Field; 6] = [
    field(
        "dir",
        Positional,
        None,
        "The run folder (holding summary.json) or sweep folder (holding manifest.json)",
    )
    .required(),
    Field {
        requires: None,
        ..IMAGE_SIZE
    },
    ANIMATE,
    FRAME_SIZE.python(IN_ANIMATE),
    FPS.python(IN_ANIMATE),
    SWARM.python(IN_ANIMATE),
];

/// How Python's `render` takes the animation's settings: in `animate=`'s tuple.
const IN_ANIMATE: Keyword = Keyword::Not("— (`animate=`'s tuple)");

/// `robots`: the robots of each world (docs/robots.md).
pub const ROBOTS: Field = field(
    "robots",
    Value,
    None,
    "R robots in each world that lists none, side by side (a world's own [[robots]] win; 1 to 16)",
)
.count()
.shown("R");
/// `arrived`: what a robot that has reached its target does among others.
pub const ARRIVED: Field = field("arrived", Value, Some("stay"), "What a robot that reached its target does in a world of several: stay (an obstacle to the others) or leave").choice::<Arrived>();
/// `shared_memory`: the robots of a world share one memory.
pub const SHARED_MEMORY: Field = field(
    "shared_memory",
    Flag,
    None,
    "The robots of a world share one memory, taught in robot order within each decision",
);

/// The options of `amnav sweep` and `amnav.sweep`.
pub const SWEEP: [Field; 18] = [
    field("file", Positional, None, "The sweep file (TOML: world, preset, grid, set, seeds, trials); the flags override it"),
    field("world", Many, None, "A world file or shipped world name, or a family file or shipped family name with ⟨worlds⟩ (repeatable: several make a `world` axis)"),
    field("worlds", Value, None, "Worlds A..B of each family: every cell runs its seeds in each, and sums over them all").shown("A..B"),
    field("preset", Value, None, "The preset of every cell, applied before every ⟨set⟩ (default: the file's, or default)"),
    field("grid", Many, None, "A swept key: KEY=a,b,c (a list, or words), or KEY=LO:HI:STEP (inclusive); any parameter, `world` or `preset` (repeatable; one replaces the file's of the same key)").shown("KEY=SPEC"),
    field("set", Many, None, "Set a parameter in every cell, as KEY=VALUE (repeatable)").shown("KEY=VALUE"),
    field("seeds", Value, None, "Seeds 0..N-1 in every cell (default: the file's, or 100)").count(),
    field("trials", Value, None, "Trials per instance (the same as ⟨set trials=N⟩)").count(),
    field("robots", Value, None, "R robots in each world of every cell, as ⟨grid robots=R⟩ (a world's own [[robots]] win; 1 to 16)").count().shown("R"),
    BACKEND,
    GPU_API,
    field("out", Value, Some("out/sweep"), "The output folder; a rerun into it skips the finished cells"),
    field("shard", Value, None, "Run only the cells whose index is I modulo N, into OUT/shard-I-of-N/").shown("I/N"),
    field("chunk", Value, None, "Instances per part, each part's results written as it completes (default: the GPU's memory budget, or 1,024 on the CPU)").count().shown("N"),
    THREADS,
    field("render", Flag, None, "Draw the cells' pictures (cells_success.png, cells_decisions.png) into the folder"),
    IMAGE_SIZE.requires("render"),
    field("force", Flag, None, "Replace an output folder amnav made for another command, definition or shard (its files only)"),
];

/// The option `name` of a command's `fields`.
pub fn get(fields: &'static [Field], name: &str) -> Option<&'static Field> {
    fields.iter().find(|f| f.name == name)
}

/// The help of option `name` (empty for a name that is not one).
pub fn help(fields: &'static [Field], name: &str) -> &'static str {
    get(fields, name).map_or("", |f| f.help)
}

/// The default of option `name`, as text.
pub fn default(fields: &'static [Field], name: &str) -> Option<&'static str> {
    get(fields, name).and_then(|f| f.default)
}

/// A type an option's whole number is read as, with the largest it holds.
pub trait Whole: TryFrom<u64> {
    /// The largest.
    const MAX: u64;
}

impl Whole for u32 {
    const MAX: u64 = u32::MAX as u64;
}

impl Whole for u64 {
    const MAX: u64 = u64::MAX;
}

impl Whole for usize {
    const MAX: u64 = usize::MAX as u64;
}

/// The choice `text` names for option `name`, or why it names none.
fn chosen<T: Choice>(name: &str, text: &str) -> Result<T> {
    T::from_choice(text).ok_or_else(|| Error::Option {
        name: name.into(),
        reason: format!(
            "`{text}` is not one of {}",
            T::CHOICES
                .iter()
                .map(|(_, n, _)| *n)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    })
}

/// The seeds a request names: 0..N-1, or these.
#[derive(Clone, Debug)]
pub enum SeedChoice {
    /// Seeds 0..N-1 (listed only once the memory is checked).
    Count(u64),
    /// These seeds.
    List(Vec<u32>),
}

/// One option's argument, as a front end was given it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Arg {
    /// An option that is on or off.
    Flag(bool),
    /// One value, as text (a number in decimal).
    One(String),
    /// Several values: a repeated option (`--set`), or Python's list (`seeds=[3, 5]`).
    Many(Vec<String>),
}

/// What a front end was given for a command's options, by name: the command line's flags, or
/// Python's keywords. The command's request is read from it by the library, the same way for
/// both; an option not given takes the table's default.
#[derive(Clone, Debug)]
pub struct Given {
    fields: &'static [Field],
    values: BTreeMap<&'static str, Arg>,
}

impl Given {
    /// Nothing given yet for the options `fields`.
    pub fn new(fields: &'static [Field]) -> Given {
        Given {
            fields,
            values: BTreeMap::new(),
        }
    }

    /// Gives option `name` its value, refusing a name the command does not have and a value of
    /// the wrong shape (a list for a flag).
    pub fn set(&mut self, name: &str, value: Arg) -> Result<()> {
        let bad = |reason: &str| Error::Option {
            name: name.into(),
            reason: reason.into(),
        };
        let field =
            get(self.fields, name).ok_or_else(|| bad("is not an option of this command"))?;
        let value = match (field.kind, value) {
            (FieldKind::Flag, v @ Arg::Flag(_)) => v,
            (FieldKind::Flag, _) => return Err(bad("is on or off, and takes no value")),
            (FieldKind::Many, Arg::One(one)) => Arg::Many(vec![one]),
            (FieldKind::Many, v @ Arg::Many(_)) => v,
            (FieldKind::Value | FieldKind::Positional, v @ Arg::One(_)) => v,
            (FieldKind::Value, v @ Arg::Many(_)) if matches!(field.takes, Takes::Seeds) => v,
            (_, _) => return Err(bad("takes one value")),
        };
        self.values.insert(field.name, value);
        Ok(())
    }

    /// Whether option `name` was given something other than its default (a flag on).
    pub fn given(&self, name: &str) -> bool {
        match self.values.get(name) {
            None | Some(Arg::Flag(false)) => false,
            Some(Arg::One(text)) => Some(text.as_str()) != default(self.fields, name),
            Some(_) => true,
        }
    }

    /// Whether flag `name` is on.
    pub fn flag(&self, name: &str) -> bool {
        self.values.get(name) == Some(&Arg::Flag(true))
    }

    /// The text of option `name`: what was given, or its default.
    pub fn text(&self, name: &str) -> Option<&str> {
        match self.values.get(name) {
            Some(Arg::One(text)) => Some(text),
            _ => default(self.fields, name),
        }
    }

    /// The values of a repeated option `name` (none when not given).
    pub fn many(&self, name: &str) -> &[String] {
        match self.values.get(name) {
            Some(Arg::Many(values)) => values,
            _ => &[],
        }
    }

    /// The whole number option `name` holds (given or its default), if any.
    pub fn count<T: Whole>(&self, name: &str) -> Result<Option<T>> {
        let Some(text) = self.text(name) else {
            return Ok(None);
        };
        let bad = |reason: String| Error::Option {
            name: name.into(),
            reason,
        };
        let n: u64 = text
            .trim()
            .parse()
            .map_err(|_| bad(format!("`{text}` is not a whole number")))?;
        T::try_from(n)
            .map(Some)
            .map_err(|_| bad(format!("{n} is more than {}", T::MAX)))
    }

    /// The choice option `name` holds (given or its default).
    pub fn choice<T: Choice>(&self, name: &str) -> Result<T> {
        chosen(name, self.text(name).unwrap_or(""))
    }

    /// The choices repeated option `name` holds (none when not given).
    pub fn choices<T: Choice>(&self, name: &str) -> Result<Vec<T>> {
        self.many(name)
            .iter()
            .map(|text| chosen(name, text))
            .collect()
    }

    /// The seeds option `name` asks for: a count, or the seeds listed; `None` when not given.
    pub fn seeds(&self, name: &str) -> Result<Option<SeedChoice>> {
        if let Some(Arg::Many(list)) = self.values.get(name) {
            let seeds = list
                .iter()
                .map(|s| {
                    s.parse::<u32>().map_err(|_| Error::Option {
                        name: name.into(),
                        reason: format!("`{s}` is not a seed, a whole number below 2^32"),
                    })
                })
                .collect::<Result<Vec<u32>>>()?;
            return Ok(Some(SeedChoice::List(seeds)));
        }
        Ok(self.count::<u64>(name)?.map(SeedChoice::Count))
    }
}

/// The options of `run`, `sweep`, `render` and `check` as `docs/options.md` lists them: a table each, of the
/// command line's flag, Python's keyword, what it takes, its default and its help (a test
/// checks the file against this, so a new option reaches the docs from its declaration).
pub fn reference(
    spell_flag: amnav_engine::error::Spell<'_>,
    spell_keyword: amnav_engine::error::Spell<'_>,
) -> String {
    let mut out = String::from(
        "# The options of `amnav run`, `amnav sweep`, `amnav render` and `amnav check`\n\n\
         Both front ends take the same options, declared once in `src/options.rs`: the command\n\
         line as flags, `amnav.run` and `amnav.sweep` as keywords, with the same defaults, and\n\
         the library reads either into the command's request (`amnav.render` takes\n\
         `image_size=` and an `animate=` of its own: True, or `(frame_size, fps, swarm)`). This page is generated from that\n\
         declaration (`AMNAV_BLESS=1 cargo test --release -p amnav --lib options` rewrites it;\n\
         the test fails when it differs).\n",
    );
    for (command, fields) in [
        ("run", &RUN[..]),
        ("sweep", &SWEEP[..]),
        ("render", &RENDER[..]),
        ("check", &CHECK[..]),
    ] {
        out.push_str(&format!(
            "\n## `amnav {command}`, `amnav.{command}`\n\n| flag | keyword | takes | default | what it does |\n|---|---|---|---|---|\n"
        ));
        for field in fields {
            let flag = match field.kind {
                FieldKind::Positional => field.name.to_uppercase(),
                _ => format!("`{}`", spell_flag(field.name, None)),
            };
            let takes = match (field.kind, field.takes) {
                (FieldKind::Flag, _) => "on or off".to_owned(),
                (_, Takes::Choice(names)) => names()
                    .iter()
                    .map(|(n, _)| format!("`{n}`"))
                    .collect::<Vec<_>>()
                    .join(", "),
                (_, Takes::Count) => "a whole number".to_owned(),
                (_, Takes::Seeds) => "a count (in Python, or the seeds)".to_owned(),
                (FieldKind::Many, Takes::Text) => "text, repeatable (a list)".to_owned(),
                (_, Takes::Text) => "text".to_owned(),
            };
            let help = amnav_engine::error::word(field.help, spell_flag).replace('|', "\\|");
            let keyword = match field.python {
                Keyword::Same => format!("`{}`", spell_keyword(field.name, None)),
                Keyword::As(name) => format!("`{}`", spell_keyword(name, None)),
                Keyword::Not(how) => how.to_owned(),
            };
            out.push_str(&format!(
                "| {flag} | {keyword} | {takes} | {} | {help} |\n",
                field.default.map_or("—".to_owned(), |d| format!("`{d}`")),
            ));
        }
    }
    out
}
