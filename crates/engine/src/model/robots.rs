//! Several robots in one world: the `[[robots]]` tables of a world file, `--robots R`, and the
//! checks of their starts and targets.
//!
//! The world's `start` and `target` are robot 0's. Each `[[robots]]` table adds one robot,
//! with its `start` (and heading) and, optionally, its own `target` (the world's otherwise):
//!
//! ```toml
//! [[robots]]
//! start = { x = 9.0, y = 5.0, heading = 180.0 }
//! target = { x = 1.0, y = 5.0 }
//! ```
//!
//! `--robots R` (and `robots=` in Python) gives a world that lists none R robots: robot `k`
//! starts and ends [`ROBOT_SPACING`] times its lane to the side of robot 0's start and target
//! (lanes 1, -1, 2, -2, ...; the side is to the left of the way from the start to the target),
//! with its heading. A world's own list wins.

use super::world::{PointSpec, StartSpec, World};
use crate::error::{Error, Result};
use amnav_kernel::fixed::{degrees_to_turn, metres_to_len};
use amnav_kernel::layout::{WorldHeader, MAX_ROBOTS};
use serde::Deserialize;
use toml::Spanned;

/// The most robots a world may hold.
pub const MAX_ROBOTS_PER_WORLD: usize = MAX_ROBOTS;

/// How far apart (m) `--robots` sets the robots it adds, lane from lane.
pub const ROBOT_SPACING: f64 = 0.5;

/// A `[[robots]]` table.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RobotSpec {
    pub(crate) start: Spanned<StartSpec>,
    #[serde(default)]
    pub(crate) target: Option<Spanned<PointSpec>>,
}

/// A robot of a world after its first.
#[derive(Clone, Debug, PartialEq)]
pub struct Robot {
    /// The start (m, m, degrees).
    pub start: (f64, f64, f64),
    /// The target (m).
    pub target: (f64, f64),
    /// The line of its table in the world file (0 for one `--robots` added).
    pub line: usize,
}

/// The lane of the `k`-th robot `--robots` adds (from 1): 1, -1, 2, -2, ...
pub(crate) fn lane(k: usize) -> f64 {
    let n = k.div_ceil(2) as f64;
    if k % 2 == 1 {
        n
    } else {
        -n
    }
}

impl World {
    /// The robots of the world: 1 and those its `[[robots]]` tables (or `--robots`) add.
    pub fn robot_count(&self) -> usize {
        1 + self.robots.len()
    }

    /// Robot `r`'s start (m, m, degrees) and target (m).
    pub fn robot_ends(&self, r: usize) -> ((f64, f64, f64), (f64, f64)) {
        match r {
            0 => (self.start, self.target),
            _ => (self.robots[r - 1].start, self.robots[r - 1].target),
        }
    }

    /// The header robot `r` reads: the world's, with its own start and target.
    pub fn robot_header(&self, r: usize) -> WorldHeader {
        let (start, target) = self.robot_ends(r);
        WorldHeader {
            start_x: metres_to_len(start.0),
            start_y: metres_to_len(start.1),
            start_heading: degrees_to_turn(start.2),
            target_x: metres_to_len(target.0),
            target_y: metres_to_len(target.1),
            ..self.header
        }
    }

    /// The world as robot `r` alone sees it, without the other robots: for its shortest path.
    pub fn as_robot(&self, r: usize) -> World {
        let mut w = self.clone();
        let (start, target) = self.robot_ends(r);
        w.start = start;
        w.target = target;
        w.header = self.robot_header(r);
        w.robots.clear();
        w.forget_path();
        w
    }

    /// The world with `robots` robots: as it is when it lists its own (or `robots` is 1),
    /// otherwise with robots 1.. added in lanes beside robot 0 (see the module).
    pub fn with_robots(&self, robots: usize) -> Result<World> {
        if !self.robots.is_empty() || robots <= 1 {
            return Ok(self.clone());
        }
        let mut w = self.clone();
        let (sx, sy, heading) = self.start;
        let (tx, ty) = self.target;
        let length = ((tx - sx).powi(2) + (ty - sy).powi(2))
            .sqrt()
            .max(f64::MIN_POSITIVE);
        let (nx, ny) = (-(ty - sy) / length, (tx - sx) / length);
        for k in 1..robots {
            let d = lane(k) * ROBOT_SPACING;
            w.robots.push(Robot {
                start: (sx + d * nx, sy + d * ny, heading),
                target: (tx + d * nx, ty + d * ny),
                line: 0,
            });
        }
        w.check_robot_places()?;
        Ok(w)
    }

    /// Refuses a robot whose start or target lies outside the arena or whose target lies
    /// inside an obstacle that stands still, naming the robot.
    pub(crate) fn check_robot_places(&self) -> Result<()> {
        if self.robot_count() > MAX_ROBOTS {
            return Err(self.robot_error(
                self.robots[MAX_ROBOTS - 1].line,
                format!(
                    "{} robots, more than the {MAX_ROBOTS} a world may hold",
                    self.robot_count()
                ),
            ));
        }
        for r in 1..self.robot_count() {
            let (start, target) = self.robot_ends(r);
            let line = self.robots[r - 1].line;
            let inside = |x: f64, y: f64| x > 0.0 && y > 0.0 && x < self.width && y < self.height;
            if !inside(start.0, start.1) {
                return Err(
                    self.robot_error(line, format!("robot {r}: its start lies outside the arena"))
                );
            }
            if !inside(target.0, target.1) {
                return Err(self.robot_error(
                    line,
                    format!("robot {r}: its target lies outside the arena"),
                ));
            }
            let h = self.robot_header(r);
            if let Some(i) = self.standing_at(h.target_x, h.target_y) {
                return Err(self.robot_error(
                    line,
                    format!(
                        "robot {r}: its target lies inside {}",
                        super::world::label(&self.shapes, i)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Refuses a robot after the first whose start is closer than `radius` (m) to an obstacle
    /// or a wall, or whose disc overlaps another robot's at the start, naming it.
    pub(crate) fn check_robot_starts(&self, radius: f64) -> Result<()> {
        for r in 1..self.robot_count() {
            let line = self.robots[r - 1].line;
            let h = self.robot_header(r);
            if self.start_collides(&h, radius) {
                return Err(self.robot_error(
                    line,
                    format!("robot {r}: its start lies closer than the robot's radius ({radius} m) to an obstacle or a wall"),
                ));
            }
            for q in 0..r {
                let (a, _) = self.robot_ends(r);
                let (b, _) = self.robot_ends(q);
                let apart = ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt();
                if apart < 2.0 * radius {
                    return Err(self.robot_error(
                        line,
                        format!(
                            "robot {r}: its start overlaps robot {q}'s ({} m apart, less than twice the robot's radius, {radius} m)",
                            super::number((apart * 1e4).round() / 1e4)
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    fn robot_error(&self, line: usize, reason: String) -> Error {
        Error::World {
            file: self.source.clone(),
            line: if line == 0 { self.start_line() } else { line },
            reason,
        }
    }
}

/// Reads the `[[robots]]` tables of a world file, checking each start and target is finite.
pub(crate) fn robots_of(
    specs: Vec<Spanned<RobotSpec>>,
    target: (f64, f64),
    text: &str,
    file: &str,
) -> Result<Vec<Robot>> {
    let mut robots = Vec::new();
    for (k, spec) in specs.into_iter().enumerate() {
        let line = super::world::line_of(text, spec.span());
        let spec = spec.into_inner();
        let start = spec.start.into_inner();
        let target = spec
            .target
            .map(|t| {
                let t = t.into_inner();
                (t.x, t.y)
            })
            .unwrap_or(target);
        let values = [start.x, start.y, start.heading, target.0, target.1];
        if !values.iter().all(|v| v.is_finite()) {
            return Err(Error::World {
                file: file.to_string(),
                line,
                reason: format!("robot {}: a number is not finite", k + 1),
            });
        }
        robots.push(Robot {
            start: (start.x, start.y, start.heading),
            target,
            line,
        });
    }
    Ok(robots)
}

/// Refuses `robots` of 0, or more than [`MAX_ROBOTS`], naming the option `robots`.
pub fn check_robots(robots: u32) -> Result<()> {
    if robots == 0 || robots as usize > MAX_ROBOTS {
        return Err(Error::Option {
            name: "robots".into(),
            reason: format!(
                "{robots} robots: a world holds 1 to {MAX_ROBOTS} (the robots of a world are lanes of one GPU workgroup)"
            ),
        });
    }
    Ok(())
}

/// Each world with `robots` robots ([`World::with_robots`]): `None` leaves them as they are.
pub fn with_robots(worlds: Vec<World>, robots: Option<u32>) -> Result<Vec<World>> {
    let Some(robots) = robots else {
        return Ok(worlds);
    };
    check_robots(robots)?;
    worlds
        .iter()
        .map(|w| w.with_robots(robots as usize))
        .collect()
}

/// What a robot that has reached its target does in a world of several (`--arrived`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Arrived {
    /// It stays where it arrived, an obstacle to the others (as JaxNav's robots do).
    #[default]
    Stay,
    /// It leaves the world: the others no longer meet it.
    Leave,
}

/// The robots of a run: `--robots`, `--arrived` and `--shared-memory` (`robots=`, `arrived=`
/// and `shared_memory=` in Python).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RobotChoice {
    /// Robots in each world that lists none; `None` leaves each world as it is.
    pub robots: Option<u32>,
    /// What an arrived robot does.
    pub arrived: Arrived,
    /// Whether a world's robots share one memory.
    pub shared_memory: bool,
}

impl RobotChoice {
    /// The worlds with their robots, and the parameters with the run's robot rules.
    pub fn apply(
        &self,
        worlds: Vec<World>,
        params: &mut crate::model::params::Params,
    ) -> Result<Vec<World>> {
        self.rules(params);
        with_robots(worlds, self.robots)
    }

    /// Sets the run's robot rules in `params`: `arrived` and `shared_memory`.
    pub fn rules(&self, params: &mut crate::model::params::Params) {
        params.arrived_leave = self.arrived == Arrived::Leave;
        params.shared_memory = self.shared_memory;
    }

    /// What a run's definition records of it: nothing for the defaults, so that a robot alone
    /// is defined as before worlds held several.
    pub fn definition(&self) -> Option<serde_json::Value> {
        (*self != RobotChoice::default()).then(|| {
            serde_json::json!({
                "robots": self.robots,
                "arrived": self.arrived.to_string(),
                "shared_memory": self.shared_memory,
            })
        })
    }
}
