//! Parameters, their ranges and defaults (SPEC section 11), the presets (section 10), and the
//! one-time conversion to [`FixedParams`], rounded the same way for both paths.

use crate::error::{Error, Result};
use crate::fixed::{degrees_to_turn, metres_to_len, radians_to_turn};
use crate::layout::{
    FixedParams, INIT_CODE, INIT_RANDOM, MEMORY_CORRECTIVE, MEMORY_HEBBIAN,
    MEMORY_HEBBIAN_VERIFIED, PARAM_LEARN, PARAM_OBSTACLE_PRIORITY, PARAM_REVEAL_FIRST_PUNISHMENT,
    TIE_NEGATIVE, TIE_POSITIVE, TIE_STORED,
};
use std::fmt;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reveal {
    Start,
    FirstPunishment,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Init {
    Random,
    Table2,
    Table3,
    Code(u16),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MemoryRule {
    Corrective,
    Hebbian,
    HebbianVerified,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tie {
    Positive,
    Negative,
    Stored,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    Default,
    Paper,
    Expert,
}

impl Preset {
    pub const ALL: [Preset; 3] = [Preset::Default, Preset::Paper, Preset::Expert];

    pub fn parse(s: &str) -> Result<Preset> {
        match s {
            "default" => Ok(Preset::Default),
            "paper" => Ok(Preset::Paper),
            "expert" => Ok(Preset::Expert),
            _ => Err(Error::Param {
                key: "preset".into(),
                reason: format!("unknown preset `{s}` (default, paper, expert)"),
            }),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Preset::Default => "default",
            Preset::Paper => "paper",
            Preset::Expert => "expert",
        }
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
    pub radius: f64,
    pub wheel_base: f64,
    pub v_high: f64,
    pub v_low: f64,
    pub dt: f64,
    pub sensor_range: f64,
    pub cone: f64,
    pub rays: u32,
    pub punish_distance: f64,
    pub target_radius: f64,
    pub obstacle_priority: bool,
    pub k_dir: f64,
    pub eta: f64,
    pub stall_decisions: u32,
    pub stall_progress: f64,
    pub retreat_distance: f64,
    pub retreat_steps: u32,
    pub reveal: Reveal,
    pub init: Init,
    pub memory: MemoryRule,
    pub tie: Tie,
    pub learn: bool,
    pub max_decisions: u32,
    pub trials: u32,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            radius: 0.15,
            wheel_base: 0.30,
            v_high: 0.30,
            v_low: 0.05,
            dt: 0.02,
            sensor_range: 0.4,
            cone: 60.0,
            rays: 5,
            punish_distance: 0.15,
            target_radius: 0.15,
            obstacle_priority: true,
            k_dir: 0.15,
            eta: 0.2,
            stall_decisions: 300,
            stall_progress: 0.05,
            retreat_distance: 0.2,
            retreat_steps: 0,
            reveal: Reveal::Start,
            init: Init::Random,
            memory: MemoryRule::Corrective,
            tie: Tie::Positive,
            learn: true,
            max_decisions: 20_000,
            trials: 3,
        }
    }
}

/// Every key, in the order of SPEC section 11.
pub const KEYS: [&str; 24] = [
    "radius",
    "wheel_base",
    "v_high",
    "v_low",
    "dt",
    "sensor_range",
    "cone",
    "rays",
    "punish_distance",
    "target_radius",
    "obstacle_priority",
    "k_dir",
    "eta",
    "stall_decisions",
    "stall_progress",
    "retreat_distance",
    "retreat_steps",
    "reveal",
    "init",
    "memory",
    "tie",
    "learn",
    "max_decisions",
    "trials",
];

fn bad(key: &str, reason: impl Into<String>) -> Error {
    Error::Param {
        key: key.to_string(),
        reason: reason.into(),
    }
}

fn real(key: &str, value: &str, min: f64, max: f64) -> Result<f64> {
    let v: f64 = value
        .trim()
        .parse()
        .map_err(|_| bad(key, format!("`{value}` is not a number")))?;
    if !v.is_finite() || v < min || v > max {
        return Err(bad(key, format!("{value} is outside {min} to {max}")));
    }
    Ok(v)
}

fn whole(key: &str, value: &str, min: u32, max: u32) -> Result<u32> {
    let v: u64 = value
        .trim()
        .parse()
        .map_err(|_| bad(key, format!("`{value}` is not a whole number")))?;
    if v < min as u64 || v > max as u64 {
        return Err(bad(key, format!("{value} is outside {min} to {max}")));
    }
    Ok(v as u32)
}

fn flag(key: &str, value: &str) -> Result<bool> {
    match value.trim() {
        "true" => Ok(true),
        "false" => Ok(false),
        _ => Err(bad(key, format!("`{value}` is not true or false"))),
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

    /// Sets one key from its text form, checking its range.
    pub fn set(&mut self, key: &str, value: &str) -> Result<()> {
        match key {
            "radius" => self.radius = real(key, value, 0.01, 1.0)?,
            "wheel_base" => self.wheel_base = real(key, value, 0.02, 2.0)?,
            "v_high" => self.v_high = real(key, value, -2.0, 2.0)?,
            "v_low" => self.v_low = real(key, value, -2.0, 2.0)?,
            "dt" => self.dt = real(key, value, 0.001, 0.5)?,
            "sensor_range" => self.sensor_range = real(key, value, 0.01, 5.0)?,
            "cone" => self.cone = real(key, value, 1.0, 120.0)?,
            "rays" => self.rays = whole(key, value, 1, 15)?,
            "punish_distance" => self.punish_distance = real(key, value, 0.0, 5.0)?,
            "target_radius" => self.target_radius = real(key, value, 0.01, 2.0)?,
            "obstacle_priority" => self.obstacle_priority = flag(key, value)?,
            "k_dir" => self.k_dir = real(key, value, 0.0, 10.0)?,
            "eta" => self.eta = real(key, value, -1.0, 1.0)?,
            "stall_decisions" => self.stall_decisions = whole(key, value, 0, 100_000)?,
            "stall_progress" => self.stall_progress = real(key, value, 0.001, 1.0)?,
            "retreat_distance" => self.retreat_distance = real(key, value, 0.0, 5.0)?,
            "retreat_steps" => self.retreat_steps = whole(key, value, 0, 2048)?,
            "reveal" => {
                self.reveal = match value.trim() {
                    "start" => Reveal::Start,
                    "first_punishment" => Reveal::FirstPunishment,
                    _ => {
                        return Err(bad(
                            key,
                            format!("`{value}` is not start or first_punishment"),
                        ))
                    }
                }
            }
            "init" => {
                let v = value.trim();
                self.init = match v {
                    "random" => Init::Random,
                    "table2" => Init::Table2,
                    "table3" => Init::Table3,
                    _ => match v.strip_prefix("code:") {
                        Some(n) => Init::Code(whole(key, n, 0, 65535)? as u16),
                        None => {
                            return Err(bad(
                                key,
                                format!("`{value}` is not random, table2, table3 or code:N"),
                            ))
                        }
                    },
                }
            }
            "memory" => {
                self.memory = match value.trim() {
                    "corrective" => MemoryRule::Corrective,
                    "hebbian" => MemoryRule::Hebbian,
                    "hebbian-verified" => MemoryRule::HebbianVerified,
                    _ => {
                        return Err(bad(
                            key,
                            format!("`{value}` is not corrective, hebbian or hebbian-verified"),
                        ))
                    }
                }
            }
            "tie" => {
                self.tie = match value.trim() {
                    "positive" => Tie::Positive,
                    "negative" => Tie::Negative,
                    "stored" => Tie::Stored,
                    _ => {
                        return Err(bad(
                            key,
                            format!("`{value}` is not positive, negative or stored"),
                        ))
                    }
                }
            }
            "learn" => self.learn = flag(key, value)?,
            "max_decisions" => self.max_decisions = whole(key, value, 1, 10_000_000)?,
            "trials" => self.trials = whole(key, value, 1, 100)?,
            _ => return Err(bad(key, "unknown key")),
        }
        Ok(())
    }

    /// Sets `KEY=VALUE`.
    pub fn set_pair(&mut self, pair: &str) -> Result<()> {
        let (key, value) = pair.split_once('=').ok_or_else(|| Error::Flag {
            flag: "--set".into(),
            reason: format!("`{pair}` is not KEY=VALUE"),
        })?;
        self.set(key.trim(), value)
    }

    /// The text form of a key's value, as `set` reads it.
    pub fn get(&self, key: &str) -> Option<String> {
        Some(match key {
            "radius" => self.radius.to_string(),
            "wheel_base" => self.wheel_base.to_string(),
            "v_high" => self.v_high.to_string(),
            "v_low" => self.v_low.to_string(),
            "dt" => self.dt.to_string(),
            "sensor_range" => self.sensor_range.to_string(),
            "cone" => self.cone.to_string(),
            "rays" => self.rays.to_string(),
            "punish_distance" => self.punish_distance.to_string(),
            "target_radius" => self.target_radius.to_string(),
            "obstacle_priority" => self.obstacle_priority.to_string(),
            "k_dir" => self.k_dir.to_string(),
            "eta" => self.eta.to_string(),
            "stall_decisions" => self.stall_decisions.to_string(),
            "stall_progress" => self.stall_progress.to_string(),
            "retreat_distance" => self.retreat_distance.to_string(),
            "retreat_steps" => self.retreat_steps.to_string(),
            "reveal" => match self.reveal {
                Reveal::Start => "start".into(),
                Reveal::FirstPunishment => "first_punishment".into(),
            },
            "init" => match self.init {
                Init::Random => "random".into(),
                Init::Table2 => "table2".into(),
                Init::Table3 => "table3".into(),
                Init::Code(c) => format!("code:{c}"),
            },
            "memory" => match self.memory {
                MemoryRule::Corrective => "corrective".into(),
                MemoryRule::Hebbian => "hebbian".into(),
                MemoryRule::HebbianVerified => "hebbian-verified".into(),
            },
            "tie" => match self.tie {
                Tie::Positive => "positive".into(),
                Tie::Negative => "negative".into(),
                Tie::Stored => "stored".into(),
            },
            "learn" => self.learn.to_string(),
            "max_decisions" => self.max_decisions.to_string(),
            "trials" => self.trials.to_string(),
            _ => return None,
        })
    }

    /// The keys whose values differ from the defaults, as `key=value`.
    pub fn differences(&self) -> Vec<String> {
        let d = Params::default();
        KEYS.iter()
            .filter(|k| self.get(k) != d.get(k))
            .map(|k| format!("{k}={}", self.get(k).unwrap_or_default()))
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
            | ((self.reveal == Reveal::FirstPunishment) as u32 * PARAM_REVEAL_FIRST_PUNISHMENT);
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
        for a in 0..4u32 {
            let (vl, vr) = self.wheel_speeds(a);
            let v = (vl + vr) / 2.0;
            let turn = (vr - vl) / self.wheel_base * self.dt;
            let i = a as usize;
            f.action_turn[i] = radians_to_turn(turn);
            f.action_half_turn[i] = radians_to_turn(turn / 2.0);
            f.action_distance[i] = metres_to_len(v * self.dt);
            f.action_path[i] = metres_to_len(v.abs() * self.dt);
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
        f
    }
}

impl fmt::Display for Params {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = KEYS
            .iter()
            .map(|k| format!("{k}={}", self.get(k).unwrap_or_default()))
            .collect();
        write!(f, "{}", parts.join(" "))
    }
}
