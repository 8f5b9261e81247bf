//! Parameters, their ranges and defaults (SPEC section 11), the presets (section 10), and the
//! one-time conversion to [`FixedParams`], rounded the same way for both paths.

use crate::error::{Error, Result};
use amnav_kernel::fixed::{degrees_to_turn, metres_to_len, radians_to_turn};
use amnav_kernel::layout::{
    FixedParams, INIT_CODE, INIT_RANDOM, MEMORY_CORRECTIVE, MEMORY_HEBBIAN,
    MEMORY_HEBBIAN_VERIFIED, PARAM_ARRIVED_LEAVE, PARAM_LEARN, PARAM_OBSTACLE_PRIORITY,
    PARAM_REVEAL_FIRST_PUNISHMENT, PARAM_SHARED_MEMORY, TIE_NEGATIVE, TIE_POSITIVE, TIE_STORED,
};
use std::fmt;
use std::str::FromStr;

/// When the target becomes known (`reveal`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reveal {
    /// From the start of every trial.
    Start,
    /// From the first punishment of trial 1 on (the paper's reading).
    FirstPunishment,
}

/// The initial memory (`init`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Init {
    /// Random slot actions, drawn from the instance's seed.
    Random,
    /// The paper's Table 2.
    Table2,
    /// The paper's Table 3, the expert memory.
    Table3,
    /// A slot table by its 16-bit code.
    Code(u16),
}

/// The memorisation rule (`memory`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MemoryRule {
    /// Corrective: W is changed until the punished situation recalls another action.
    Corrective,
    /// The paper's Hebbian rule over the slot table.
    Hebbian,
    /// Hebbian, keeping only changes that make the punished situation recall another action.
    HebbianVerified,
}

/// The sign of a zero recall sum (`tie`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tie {
    /// +1.
    Positive,
    /// -1.
    Negative,
    /// The stored slot's bit (slot-based rules only).
    Stored,
}

/// A named set of parameter values, applied before every `--set`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    /// The defaults of the parameter table.
    Default,
    /// The literal reading of the paper.
    Paper,
    /// The paper's Table 3 with learning off.
    Expert,
}

/// The words of an enum parameter, each with its value: `FromStr` and `Display` read them.
trait Words: Sized + Copy + PartialEq + 'static {
    const WORDS: &'static [(&'static str, Self)];
}

impl Words for Reveal {
    const WORDS: &'static [(&'static str, Self)] = &[
        ("start", Reveal::Start),
        ("first_punishment", Reveal::FirstPunishment),
    ];
}

impl Words for MemoryRule {
    const WORDS: &'static [(&'static str, Self)] = &[
        ("corrective", MemoryRule::Corrective),
        ("hebbian", MemoryRule::Hebbian),
        ("hebbian-verified", MemoryRule::HebbianVerified),
    ];
}

impl Words for Tie {
    const WORDS: &'static [(&'static str, Self)] = &[
        ("positive", Tie::Positive),
        ("negative", Tie::Negative),
        ("stored", Tie::Stored),
    ];
}

impl Words for Preset {
    const WORDS: &'static [(&'static str, Self)] = &[
        ("default", Preset::Default),
        ("paper", Preset::Paper),
        ("expert", Preset::Expert),
    ];
}

/// "a, b or c".
fn either(words: &[&str]) -> String {
    match words {
        [] => String::new(),
        [one] => one.to_string(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

fn word_of<T: Words>(value: T) -> &'static str {
    T::WORDS
        .iter()
        .find(|(_, v)| *v == value)
        .map_or("", |(w, _)| w)
}

fn parse_word<T: Words>(text: &str) -> std::result::Result<T, String> {
    let t = text.trim();
    T::WORDS
        .iter()
        .find(|(w, _)| *w == t)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            let words: Vec<&str> = T::WORDS.iter().map(|(w, _)| *w).collect();
            format!("`{text}` is not {}", either(&words))
        })
}

macro_rules! words_traits {
    ($($t:ty),*) => {$(
        impl fmt::Display for $t {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(word_of(*self))
            }
        }
        impl FromStr for $t {
            type Err = String;
            fn from_str(s: &str) -> std::result::Result<Self, String> {
                parse_word(s)
            }
        }
    )*};
}
words_traits!(Reveal, MemoryRule, Tie, Preset);

impl fmt::Display for Init {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Init::Random => f.write_str("random"),
            Init::Table2 => f.write_str("table2"),
            Init::Table3 => f.write_str("table3"),
            Init::Code(c) => write!(f, "code:{c}"),
        }
    }
}

impl FromStr for Init {
    type Err = String;
    fn from_str(text: &str) -> std::result::Result<Init, String> {
        let v = text.trim();
        match v {
            "random" => Ok(Init::Random),
            "table2" => Ok(Init::Table2),
            "table3" => Ok(Init::Table3),
            _ => match v.strip_prefix("code:") {
                Some(n) => Ok(Init::Code(parse_whole(n, 0, 65535)? as u16)),
                None => Err(format!("`{text}` is not random, table2, table3 or code:N")),
            },
        }
    }
}

impl Preset {
    /// Every preset, in the order of SPEC section 10.
    pub const ALL: [Preset; 3] = [Preset::Default, Preset::Paper, Preset::Expert];

    /// Reads a preset's name; the error names the key `preset`.
    pub fn parse(s: &str) -> Result<Preset> {
        s.parse().map_err(|_| Error::Param {
            key: "preset".into(),
            reason: format!("unknown preset `{s}` (default, paper, expert)"),
        })
    }

    /// The preset's name.
    pub fn name(self) -> &'static str {
        word_of(self)
    }
}

/// LWV and RWV of Table 3 over X1..X8.
const TABLE3_LWV: [i32; 8] = [1, -1, -1, 1, -1, -1, -1, 1];
const TABLE3_RWV: [i32; 8] = [-1, 1, -1, -1, 1, 1, -1, -1];

fn slot_code(lwv: impl Fn(usize) -> i32, rwv: impl Fn(usize) -> i32) -> u32 {
    (0..8).fold(0u32, |code, n| {
        code | ((lwv(n) > 0) as u32) << (2 * n) | ((rwv(n) > 0) as u32) << (2 * n + 1)
    })
}

impl Init {
    /// The 16-bit slot table of a fixed initial memory.
    pub fn code(self) -> Option<u32> {
        match self {
            Init::Random => None,
            Init::Table2 => Some(slot_code(
                |n| if n < 4 { 1 } else { -1 },
                |n| if n < 4 { -1 } else { 1 },
            )),
            Init::Table3 => Some(slot_code(|n| TABLE3_LWV[n], |n| TABLE3_RWV[n])),
            Init::Code(c) => Some(c as u32),
        }
    }
}

/// Every parameter of the model, in user units (metres, seconds, degrees).
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    /// Robot disc radius (m).
    pub radius: f64,
    /// Distance between the wheels (m).
    pub wheel_base: f64,
    /// Wheel speed of an output bit +1 (m/s).
    pub v_high: f64,
    /// Wheel speed of an output bit -1 (m/s).
    pub v_low: f64,
    /// Length of one decision (s).
    pub dt: f64,
    /// Sonar range (m).
    pub sensor_range: f64,
    /// Sonar cone (degrees).
    pub cone: f64,
    /// Rays per cone.
    pub rays: u32,
    /// Obstacle punishment below this reading (m).
    pub punish_distance: f64,
    /// The target is reached within this distance (m).
    pub target_radius: f64,
    /// Skip target punishment when a sensor fired.
    pub obstacle_priority: bool,
    /// Weight of heading progress (m per radian).
    pub k_dir: f64,
    /// Target punishment when progress is below `eta * v_high * dt`.
    pub eta: f64,
    /// Stall punishment after this many decisions without progress; 0 is off.
    pub stall_decisions: u32,
    /// What counts as progress for the stall rule (m).
    pub stall_progress: f64,
    /// Path walked back on a punishment (m).
    pub retreat_distance: f64,
    /// Undo exactly this many moves instead (0: use `retreat_distance`).
    pub retreat_steps: u32,
    /// The reading noise's standard deviation (m).
    pub noise: f64,
    /// The probability that a ray returns nothing.
    pub dropout: f64,
    /// When the target becomes known.
    pub reveal: Reveal,
    /// The initial memory.
    pub init: Init,
    /// The memorisation rule.
    pub memory: MemoryRule,
    /// The sign of a zero recall sum.
    pub tie: Tie,
    /// Memorise and retreat on punishment.
    pub learn: bool,
    /// Decisions before a trial times out.
    pub max_decisions: u32,
    /// Trials per instance, carrying the memory forward.
    pub trials: u32,
    /// In a world of several robots, a robot that has reached its target leaves the world; it
    /// stays as an obstacle otherwise. A run's option (`--arrived`), not one of [`PARAMS`].
    pub arrived_leave: bool,
    /// In a world of several robots, they share one memory, taught in robot order. A run's
    /// option (`--shared-memory`), not one of [`PARAMS`].
    pub shared_memory: bool,
}

/// How a parameter's text is read: its kind and allowed range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// A real number in `min..=max`.
    /// The least allowed value.
    Real {
        /// The least allowed value.
        min: f64,
        /// The greatest.
        max: f64,
    },
    /// A whole number in `min..=max`.
    Whole {
        /// The least allowed value.
        min: u32,
        /// The greatest.
        max: u32,
    },
    /// `true` or `false`.
    Flag,
    /// One of a list of words (or `code:N` for `init`).
    /// The words, as the parameter reference (docs/parameters.md) lists them.
    Word {
        /// The words, as the parameter reference (docs/parameters.md) lists them.
        words: &'static str,
    },
}

/// One parameter, declared once: its name, what it means, its kind and range, its default,
/// and how it is read into [`Params`] and written back. Parsing, validation, presets, `--set`,
/// the summary's `parameters` and the parameter reference's table all come from [`PARAMS`].
pub struct ParamDef {
    /// The key, as `--set KEY=VALUE` and the summary name it.
    pub name: &'static str,
    /// What it means, as the parameter reference's table says it.
    pub doc: &'static str,
    /// Its kind and range.
    pub kind: Kind,
    /// The allowed values as the parameter reference's table says them, when the range alone does not.
    pub allowed: Option<&'static str>,
    init: fn(&mut Params),
    set: fn(&mut Params, &str) -> std::result::Result<(), String>,
    get: fn(&Params) -> String,
}

fn parse_real(text: &str, min: f64, max: f64) -> std::result::Result<f64, String> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a number"))?;
    if !v.is_finite() || v < min || v > max {
        return Err(format!("{text} is outside {min} to {max}"));
    }
    Ok(v)
}

fn parse_whole(text: &str, min: u32, max: u32) -> std::result::Result<u32, String> {
    let v: u64 = text
        .trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a whole number"))?;
    if v < min as u64 || v > max as u64 {
        return Err(format!("{text} is outside {min} to {max}"));
    }
    Ok(v as u32)
}

fn parse_flag(text: &str) -> std::result::Result<bool, String> {
    match text.trim() {
        "true" => Ok(true),
        "false" => Ok(false),
        _ => Err(format!("`{text}` is not true or false")),
    }
}

macro_rules! real {
    ($name:ident, $default:expr, $min:expr, $max:expr, $doc:expr) => {
        real!($name, $default, $min, $max, None, $doc)
    };
    ($name:ident, $default:expr, $min:expr, $max:expr, $allowed:expr, $doc:expr) => {
        ParamDef {
            name: stringify!($name),
            doc: $doc,
            kind: Kind::Real {
                min: $min,
                max: $max,
            },
            allowed: $allowed,
            init: |p| p.$name = $default,
            set: |p, t| {
                p.$name = parse_real(t, $min, $max)?;
                Ok(())
            },
            get: |p| p.$name.to_string(),
        }
    };
}

macro_rules! whole {
    ($name:ident, $default:expr, $min:expr, $max:expr, $doc:expr) => {
        ParamDef {
            name: stringify!($name),
            doc: $doc,
            kind: Kind::Whole {
                min: $min,
                max: $max,
            },
            allowed: None,
            init: |p| p.$name = $default,
            set: |p, t| {
                p.$name = parse_whole(t, $min, $max)?;
                Ok(())
            },
            get: |p| p.$name.to_string(),
        }
    };
}

macro_rules! flag {
    ($name:ident, $default:expr, $doc:expr) => {
        ParamDef {
            name: stringify!($name),
            doc: $doc,
            kind: Kind::Flag,
            allowed: None,
            init: |p| p.$name = $default,
            set: |p, t| {
                p.$name = parse_flag(t)?;
                Ok(())
            },
            get: |p| p.$name.to_string(),
        }
    };
}

macro_rules! word {
    ($name:ident, $default:expr, $words:expr, $doc:expr) => {
        ParamDef {
            name: stringify!($name),
            doc: $doc,
            kind: Kind::Word { words: $words },
            allowed: None,
            init: |p| p.$name = $default,
            set: |p, t| {
                p.$name = t.parse()?;
                Ok(())
            },
            get: |p| p.$name.to_string(),
        }
    };
}

/// Every parameter, in the order of SPEC section 11.
pub static PARAMS: [ParamDef; 26] = [
    real!(radius, 0.15, 0.01, 1.0, "robot disc radius (m)"),
    real!(
        wheel_base,
        0.30,
        0.02,
        2.0,
        "distance between the wheels (m)"
    ),
    real!(
        v_high,
        0.30,
        -2.0,
        2.0,
        "wheel speed of an output bit +1 (m/s)"
    ),
    real!(
        v_low,
        0.05,
        -2.0,
        2.0,
        "wheel speed of an output bit -1 (m/s); negative is reverse"
    ),
    real!(dt, 0.02, 0.001, 0.5, "length of one decision (s)"),
    real!(
        sensor_range,
        0.4,
        0.01,
        5.0,
        "sonar range (m); a sensor fires below it"
    ),
    real!(cone, 60.0, 1.0, 120.0, "sonar cone (degrees)"),
    whole!(rays, 5, 1, 15, "rays per cone"),
    real!(
        punish_distance,
        0.15,
        0.0,
        5.0,
        Some("0 to `sensor_range`"),
        "obstacle punishment below this reading (m)"
    ),
    real!(
        target_radius,
        0.15,
        0.01,
        2.0,
        "the target is reached within this distance (m)"
    ),
    flag!(
        obstacle_priority,
        true,
        "skip target punishment when a sensor fired"
    ),
    real!(
        k_dir,
        0.15,
        0.0,
        10.0,
        "weight of heading progress (m per radian)"
    ),
    real!(
        eta,
        0.2,
        -1.0,
        1.0,
        "target punishment when progress < `eta * v_high * dt`"
    ),
    whole!(
        stall_decisions,
        300,
        0,
        100_000,
        "stall punishment after this many decisions without progress; 0 is off"
    ),
    real!(
        stall_progress,
        0.05,
        0.001,
        1.0,
        "what counts as progress for the stall rule (m)"
    ),
    real!(
        retreat_distance,
        0.2,
        0.0,
        5.0,
        "path walked back on a punishment (m): the punishment sensitivity"
    ),
    whole!(
        retreat_steps,
        0,
        0,
        2048,
        "undo exactly this many moves instead (0: use `retreat_distance`)"
    ),
    real!(
        noise,
        0.0,
        0.0,
        0.25,
        "reading noise: the standard deviation added to each ray's reading (m); 0 is none"
    ),
    real!(
        dropout,
        0.0,
        0.0,
        1.0,
        "the probability that a ray returns nothing (reads the range); 0 is none"
    ),
    word!(
        reveal,
        Reveal::Start,
        "start, first_punishment",
        "when the target becomes known"
    ),
    word!(
        init,
        Init::Random,
        "random, table2, table3, code:N",
        "initial memory"
    ),
    word!(
        memory,
        MemoryRule::Corrective,
        "corrective, hebbian, hebbian-verified",
        "memorisation rule"
    ),
    word!(
        tie,
        Tie::Positive,
        "positive, negative, stored",
        "sign of a zero recall sum"
    ),
    flag!(learn, true, "memorise and retreat on punishment"),
    whole!(
        max_decisions,
        20_000,
        1,
        10_000_000,
        "decisions before a trial times out"
    ),
    whole!(
        trials,
        3,
        1,
        100,
        "trials per instance, carrying the memory forward"
    ),
];

/// The definition of key `key`.
pub fn param(key: &str) -> Option<&'static ParamDef> {
    PARAMS.iter().find(|d| d.name == key)
}

/// Every key, in the order of [`PARAMS`].
pub fn keys() -> impl Iterator<Item = &'static str> {
    PARAMS.iter().map(|d| d.name)
}

/// A whole number with thousands separators, as the parameter reference writes them.
fn grouped(n: u32) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

impl ParamDef {
    /// The allowed values in words.
    pub fn allowed(&self) -> String {
        if let Some(a) = self.allowed {
            return a.to_string();
        }
        match self.kind {
            Kind::Real { min, max } => format!("{min} to {max}"),
            Kind::Whole { min, max } => format!("{} to {}", grouped(min), grouped(max)),
            Kind::Flag => "true, false".into(),
            Kind::Word { words } => words.into(),
        }
    }

    /// The default value as text, as the parameter reference's table writes it.
    pub fn default_text(&self) -> String {
        let text = (self.get)(&Params::default());
        match self.kind {
            Kind::Whole { .. } => text.parse().map_or(text, grouped),
            _ => text,
        }
    }

    /// The value in `params` as JSON: numbers and booleans as such, words as strings.
    pub fn json(&self, params: &Params) -> serde_json::Value {
        let text = (self.get)(params);
        match self.kind {
            Kind::Real { .. } | Kind::Whole { .. } | Kind::Flag => {
                serde_json::from_str(&text).unwrap_or(serde_json::Value::String(text))
            }
            Kind::Word { .. } => serde_json::Value::String(text),
        }
    }
}

/// The parameter table of docs/parameters.md, made from [`PARAMS`] (a test checks the page holds it).
pub fn markdown_table() -> String {
    let mut s = String::from("| key | default | allowed | meaning |\n|---|---|---|---|\n");
    for d in &PARAMS {
        s.push_str(&format!(
            "| `{}` | {} | {} | {} |\n",
            d.name,
            d.default_text(),
            d.allowed(),
            d.doc
        ));
    }
    s
}

fn bad(key: &str, reason: impl Into<String>) -> Error {
    Error::Param {
        key: key.to_string(),
        reason: reason.into(),
    }
}

impl Default for Params {
    /// The defaults of [`PARAMS`].
    fn default() -> Self {
        let mut p = Params {
            radius: 0.0,
            wheel_base: 0.0,
            v_high: 0.0,
            v_low: 0.0,
            dt: 0.0,
            sensor_range: 0.0,
            cone: 0.0,
            rays: 0,
            punish_distance: 0.0,
            target_radius: 0.0,
            obstacle_priority: false,
            k_dir: 0.0,
            eta: 0.0,
            stall_decisions: 0,
            stall_progress: 0.0,
            retreat_distance: 0.0,
            retreat_steps: 0,
            noise: 0.0,
            dropout: 0.0,
            reveal: Reveal::Start,
            init: Init::Random,
            memory: MemoryRule::Corrective,
            tie: Tie::Positive,
            learn: false,
            max_decisions: 0,
            trials: 0,
            arrived_leave: false,
            shared_memory: false,
        };
        for d in &PARAMS {
            (d.init)(&mut p);
        }
        p
    }
}

impl Params {
    /// The parameters of a preset: SPEC section 10.
    pub fn preset(preset: Preset) -> Params {
        let mut p = Params::default();
        match preset {
            Preset::Default => {}
            Preset::Paper => {
                p.memory = MemoryRule::Hebbian;
                p.tie = Tie::Positive;
                p.retreat_steps = 1;
                p.reveal = Reveal::FirstPunishment;
                p.eta = 0.0;
                p.stall_decisions = 0;
                p.obstacle_priority = true;
            }
            Preset::Expert => {
                p.init = Init::Table3;
                p.learn = false;
            }
        }
        p
    }

    /// The parameters of a run, a sweep's cell or a report's batch, built one way everywhere:
    /// the preset, then `trials`, then each `KEY=VALUE` of `sets` in order, then the rules that
    /// tie keys together.
    pub fn build<S: AsRef<str>>(preset: Preset, trials: Option<u32>, sets: &[S]) -> Result<Params> {
        let mut params = Params::preset(preset);
        if let Some(t) = trials {
            params.trials = match param("trials").map(|d| d.kind) {
                Some(Kind::Whole { min, max }) if !(min..=max).contains(&t) => {
                    return Err(bad("trials", format!("{t} is outside {min} to {max}")))
                }
                _ => t,
            };
        }
        for pair in sets {
            params.set_pair(pair.as_ref())?;
        }
        params.validate()?;
        Ok(params)
    }

    /// Sets one key from its text form, checking its range.
    pub fn set(&mut self, key: &str, value: &str) -> Result<()> {
        let def = param(key).ok_or_else(|| bad(key, "unknown key"))?;
        (def.set)(self, value).map_err(|reason| bad(key, reason))
    }

    /// Sets `KEY=VALUE`.
    pub fn set_pair(&mut self, pair: &str) -> Result<()> {
        let (key, value) = pair.split_once('=').ok_or_else(|| Error::Option {
            name: "set".into(),
            reason: format!("`{pair}` is not KEY=VALUE"),
        })?;
        self.set(key.trim(), value)
    }

    /// The text form of a key's value, as `set` reads it.
    pub fn get(&self, key: &str) -> Option<String> {
        param(key).map(|d| (d.get)(self))
    }

    /// Every parameter as JSON, in the order of [`PARAMS`].
    pub fn to_json(&self) -> serde_json::Map<String, serde_json::Value> {
        PARAMS
            .iter()
            .map(|d| (d.name.to_string(), d.json(self)))
            .collect()
    }

    /// The keys whose values differ from the defaults, as `key=value`.
    pub fn differences(&self) -> Vec<String> {
        let d = Params::default();
        PARAMS
            .iter()
            .filter(|p| (p.get)(self) != (p.get)(&d))
            .map(|p| format!("{}={}", p.name, (p.get)(self)))
            .collect()
    }

    /// Checks the rules that tie keys together.
    pub fn validate(&self) -> Result<()> {
        if self.punish_distance > self.sensor_range {
            return Err(bad(
                "punish_distance",
                format!(
                    "{} is larger than sensor_range ({})",
                    self.punish_distance, self.sensor_range
                ),
            ));
        }
        if self.tie == Tie::Stored && self.memory == MemoryRule::Corrective {
            return Err(bad(
                "tie",
                "`stored` works only with the slot-based memory rules (hebbian, hebbian-verified), not corrective",
            ));
        }
        Ok(())
    }

    /// The wheel speeds (left, right) of action `a`, in m/s.
    pub fn wheel_speeds(&self, a: u32) -> (f64, f64) {
        let left = if a & 2 == 0 { self.v_high } else { self.v_low };
        let right = if a & 1 == 0 { self.v_high } else { self.v_low };
        (left, right)
    }

    /// The move of wheel speeds `vl`, `vr` (m/s) over one decision, in fixed point: what each
    /// of the four actions is, and what an agent's own wheel speeds are.
    pub fn move_of(&self, vl: f64, vr: f64) -> amnav_kernel::layout::Move {
        let v = (vl + vr) / 2.0;
        let turn = (vr - vl) / self.wheel_base * self.dt;
        amnav_kernel::layout::Move {
            turn: radians_to_turn(turn),
            half_turn: radians_to_turn(turn / 2.0),
            distance: metres_to_len(v * self.dt),
            path: metres_to_len(v.abs() * self.dt),
        }
    }

    /// The wheel speeds an agent may give (m/s): from the slower of `v_low` and `v_high` to
    /// the faster.
    pub fn wheel_range(&self) -> (f64, f64) {
        (self.v_low.min(self.v_high), self.v_low.max(self.v_high))
    }

    /// Converts to fixed point, once, on the host.
    pub fn to_fixed(&self) -> FixedParams {
        let mut f: FixedParams = bytemuck::Zeroable::zeroed();
        f.radius = metres_to_len(self.radius);
        f.sensor_range = metres_to_len(self.sensor_range);
        f.punish_distance = metres_to_len(self.punish_distance);
        f.target_radius = metres_to_len(self.target_radius);
        f.progress_threshold = metres_to_len(self.eta * self.v_high * self.dt);
        f.k_dir = metres_to_len(self.k_dir * std::f64::consts::TAU);
        f.stall_decisions = self.stall_decisions;
        f.stall_progress = metres_to_len(self.stall_progress);
        f.retreat_distance = metres_to_len(self.retreat_distance);
        f.retreat_steps = self.retreat_steps;
        f.max_decisions = self.max_decisions;
        f.trials = self.trials;
        f.flags = (self.obstacle_priority as u32 * PARAM_OBSTACLE_PRIORITY)
            | (self.learn as u32 * PARAM_LEARN)
            | ((self.reveal == Reveal::FirstPunishment) as u32 * PARAM_REVEAL_FIRST_PUNISHMENT)
            | (self.arrived_leave as u32 * PARAM_ARRIVED_LEAVE)
            | (self.shared_memory as u32 * PARAM_SHARED_MEMORY);
        f.memory_rule = match self.memory {
            MemoryRule::Corrective => MEMORY_CORRECTIVE,
            MemoryRule::Hebbian => MEMORY_HEBBIAN,
            MemoryRule::HebbianVerified => MEMORY_HEBBIAN_VERIFIED,
        };
        f.tie_rule = match self.tie {
            Tie::Positive => TIE_POSITIVE,
            Tie::Negative => TIE_NEGATIVE,
            Tie::Stored => TIE_STORED,
        };
        match self.init.code() {
            None => f.init_rule = INIT_RANDOM,
            Some(code) => {
                f.init_rule = INIT_CODE;
                f.init_code = code;
            }
        }
        f.rays = self.rays;
        f.noise_scale = (metres_to_len(self.noise) as f64 * 4_294_967_296.0
            / amnav_kernel::layout::NOISE_Z_STD as f64)
            .round() as i32;
        f.dropout = (self.dropout * 4_294_967_296.0)
            .round()
            .min(u32::MAX as f64) as u32;
        for a in 0..4u32 {
            let (vl, vr) = self.wheel_speeds(a);
            let m = self.move_of(vl, vr);
            let i = a as usize;
            f.action_turn[i] = m.turn;
            f.action_half_turn[i] = m.half_turn;
            f.action_distance[i] = m.distance;
            f.action_path[i] = m.path;
        }
        f.sensor_angle = [
            degrees_to_turn(60.0),
            degrees_to_turn(0.0),
            degrees_to_turn(-60.0),
            0,
        ];
        for r in 0..self.rays as usize {
            let offset = if self.rays == 1 {
                0.0
            } else {
                -self.cone / 2.0 + self.cone * r as f64 / (self.rays - 1) as f64
            };
            f.ray_angle[r] = degrees_to_turn(offset);
        }
        f.dt = dt_to_fixed(self.dt);
        f
    }
}

/// A decision's length `dt` (s) in units of 2^-30 s, as the movers' stage reads it: at most
/// 0.5 s, so below 2^29.
pub fn dt_to_fixed(dt: f64) -> u32 {
    (dt * (1u64 << 30) as f64).round() as u32
}

impl fmt::Display for Params {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = PARAMS
            .iter()
            .map(|d| format!("{}={}", d.name, (d.get)(self)))
            .collect();
        write!(f, "{}", parts.join(" "))
    }
}
