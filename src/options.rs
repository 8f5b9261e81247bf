//! The options of `amnav run` and `amnav sweep`, declared once: each option's name, help and
//! default. The command line takes its flags' help and defaults from here (`--image-size`), and
//! the Python package its keywords' defaults (`image_size=`), so the two cannot drift; a test
//! checks that both carry every option with the same default.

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
}

const fn field(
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
);
const GPU_API: Field = field("gpu_api", Value, Some("auto"), "The graphics API to reach the GPU through: auto (WGPU_BACKEND when set, otherwise Vulkan, Metal or DX12, then OpenGL), vulkan, gl, metal, dx12");
const THREADS: Field = field(
    "threads",
    Value,
    None,
    "Worker threads of the CPU path (default: all cores)",
);
const IMAGE_SIZE: Field = field(
    "image_size",
    Value,
    Some(IMAGE_SIZE_TEXT),
    "Pixels on the long side of each picture",
);

/// The options of `amnav run` and `amnav.run`.
pub const RUN: [Field; 22] = [
    field("world", Value, None, "A world file or shipped world name, or a family file or shipped family name (with ⟨worlds⟩)"),
    field("worlds", Value, None, "Worlds A..B (A to B-1) of the family, each with the ⟨seeds⟩"),
    field("train_worlds", Value, None, "Train first: trial k of every seed in world k of A..B of the family, the memory carried on; then ⟨trials⟩ trials in each of ⟨worlds⟩, the held-out worlds"),
    field("frozen", Flag, None, "Evaluate on the held-out worlds with learning off (with ⟨train_worlds⟩)"),
    field("preset", Value, Some("default"), "The preset, applied before every ⟨set⟩"),
    field("set", Many, None, "Set a parameter, as KEY=VALUE (repeatable)"),
    field("seeds", Value, None, "Run seeds 0..N-1 (default: 1000; 100 for a curriculum)"),
    field("seed", Value, None, "Run the single seed S instead"),
    field("trials", Value, None, "Trials per instance (the same as ⟨set trials=N⟩; default: the preset's)"),
    field("trace", Value, Some("0"), "Write the trajectories of the first K instances to OUT/traces/"),
    ROBOTS,
    ARRIVED,
    SHARED_MEMORY,
    BACKEND,
    GPU_API,
    THREADS,
    field("render", Flag, None, "Draw the run's pictures into OUT/ (tracing the first instance for them)"),
    IMAGE_SIZE,
    field("animate", Flag, None, "Also draw trajectory.png and swarm.png, animated PNGs of the traced instance and of the first ⟨swarm⟩ instances (with `run`, implies ⟨render⟩)"),
    field("frame_size", Value, Some("400"), "Pixels on the long side of an animation's frame (the swarm's, of each trial's panel)"),
    field("fps", Value, Some("20"), "Frames per second"),
    field("swarm", Value, None, "The first instances the swarm shows, with `run` [default: 1000]; `render` draws the swarm the run sampled"),
];

/// `robots`: the robots of each world (docs/robots.md).
pub const ROBOTS: Field = field(
    "robots",
    Value,
    None,
    "R robots in each world that lists none, side by side (a world's own [[robots]] win; 1 to 16)",
);
/// `arrived`: what a robot that has reached its target does among others.
pub const ARRIVED: Field = field("arrived", Value, Some("stay"), "What a robot that reached its target does in a world of several: stay (an obstacle to the others) or leave");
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
    field("worlds", Value, None, "Worlds A..B of each family: every cell runs its seeds in each, and sums over them all"),
    field("preset", Value, None, "The preset of every cell, applied before every ⟨set⟩ (default: the file's, or default)"),
    field("grid", Many, None, "A swept key: KEY=a,b,c (a list, or words), or KEY=LO:HI:STEP (inclusive); any parameter, `world` or `preset` (repeatable; one replaces the file's of the same key)"),
    field("set", Many, None, "Set a parameter in every cell, as KEY=VALUE (repeatable)"),
    field("seeds", Value, None, "Seeds 0..N-1 in every cell (default: the file's, or 100)"),
    field("trials", Value, None, "Trials per instance (the same as ⟨set trials=N⟩)"),
    field("robots", Value, None, "R robots in each world of every cell, as ⟨grid robots=R⟩ (a world's own [[robots]] win; 1 to 16)"),
    BACKEND,
    GPU_API,
    field("out", Value, Some("out/sweep"), "The output folder; a rerun into it skips the finished cells"),
    field("shard", Value, None, "Run only the cells whose index is I modulo N, into OUT/shard-I-of-N/"),
    field("chunk", Value, None, "Instances per part, each part's results written as it completes (default: the GPU's memory budget, or 1,024 on the CPU)"),
    THREADS,
    field("render", Flag, None, "Draw the cells' pictures (cells_success.png, cells_decisions.png) into the folder"),
    IMAGE_SIZE,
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
