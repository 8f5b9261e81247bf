//! The CPU path: one Rust twin per WGSL stage, shaped like the shader so the two read side by
//! side (`sonar.rs` ~ `shaders/sonar.wgsl`, and so on). Each function works on the shared
//! structs of [`crate::layout`] and on the flat world arrays the GPU binds.

// Each twin's fields and arguments are named as in its WGSL stage.
#![allow(missing_docs)]

pub mod heat;
pub mod kinematics;
pub mod learning;
pub mod memory;
pub mod movers;
pub mod robots;
pub mod sets;
pub mod sight;
pub mod situation;
pub mod sonar;
pub mod trial;

use crate::fixed::Tables;
use crate::layout::{Edge, FixedParams, Instance, Mover, Obstacle, Waypoint, WorldHeader};

/// The read-only data a decision reads: what the GPU binds as storage buffers.
#[derive(Clone, Copy)]
pub struct Bindings<'a> {
    pub worlds: &'a [WorldHeader],
    pub obstacles: &'a [Obstacle],
    pub edges: &'a [Edge],
    pub movers: &'a [Mover],
    pub waypoints: &'a [Waypoint],
    pub params: &'a [FixedParams],
    pub tables: &'a Tables,
}

/// What one instance sees: its world, its parameters, the tables.
#[derive(Clone, Copy)]
pub struct Scene<'a> {
    pub world: &'a WorldHeader,
    pub obstacles: &'a [Obstacle],
    pub edges: &'a [Edge],
    /// Its movers (`Obstacle::mover` numbering, less 1), and every waypoint they index.
    pub movers: &'a [Mover],
    pub waypoints: &'a [Waypoint],
    pub params: &'a FixedParams,
    pub sin: &'a [i32],
    pub atan: &'a [u32],
}

impl<'a> Bindings<'a> {
    #[inline]
    pub fn scene(&self, instance: &Instance) -> Scene<'a> {
        let world = &self.worlds[instance.world as usize];
        let first = world.first_obstacle as usize;
        let first_mover = world.first_mover as usize;
        Scene {
            world,
            obstacles: &self.obstacles[first..first + world.obstacle_count as usize],
            edges: self.edges,
            movers: &self.movers[first_mover..first_mover + world.mover_count as usize],
            waypoints: self.waypoints,
            params: &self.params[instance.params as usize],
            sin: &self.tables.sin,
            atan: &self.tables.atan,
        }
    }
}
