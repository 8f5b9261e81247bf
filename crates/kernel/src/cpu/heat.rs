//! The heat map: the end point of every applied move counted in a grid of pixels over the
//! arena, one panel per trial (twin of `shaders/heat.wgsl`). Counts are added with integer
//! atomics, which commute, so the grid does not depend on the order of instances, threads,
//! chunks or backends.

use crate::layout::WorldHeader;
use std::sync::atomic::{AtomicU32, Ordering};

/// The grid: its size in pixels, the fixed-point scales from lengths to pixels, and one panel
/// per trial. Keep `width`, `height`, `sx`, `sy` in sync with `Dispatch` in
/// shaders/layout.wgsl.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct HeatSpec {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Pixel column of x: `(x * sx) >> 32`, with `sx = floor(width * 2^32 / arena width)`.
    pub sx: u32,
    /// Pixel row of y, from the bottom: `(y * sy) >> 32`.
    pub sy: u32,
    /// Panels: one per trial.
    pub panels: u32,
}

impl HeatSpec {
    /// A grid of `long` pixels on the arena's long side, `panels` trials deep.
    pub fn new(world: &WorldHeader, long: u32, panels: u32) -> HeatSpec {
        let (w, h) = (world.width.max(1) as u64, world.height.max(1) as u64);
        let (width, height) = if w >= h {
            (long, ((long as u64 * h).div_ceil(w)).max(1) as u32)
        } else {
            (((long as u64 * w).div_ceil(h)).max(1) as u32, long)
        };
        let scale =
            |pixels: u32, len: u64| (((pixels as u64) << 32) / len).min(u32::MAX as u64) as u32;
        HeatSpec {
            width,
            height,
            sx: scale(width, w),
            sy: scale(height, h),
            panels,
        }
    }

    /// Counts in the whole grid.
    pub fn len(&self) -> usize {
        self.width as usize * self.height as usize * self.panels as usize
    }

    /// Whether the grid holds no pixel.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The index in the grid of the pixel holding `(x, y)` in trial `trial` (rows from the top).
    #[inline(always)]
    pub fn index(&self, trial: u32, x: i32, y: i32) -> usize {
        let px = (((x as u32 as u64) * self.sx as u64) >> 32).min(self.width as u64 - 1);
        let py = (((y as u32 as u64) * self.sy as u64) >> 32).min(self.height as u64 - 1);
        ((trial as u64 * self.height as u64 + (self.height as u64 - 1 - py)) * self.width as u64
            + px) as usize
    }
}

/// The contact sheet: the last trial's moves of the first `count` seeds of a run, each in a
/// tile of its own, `columns` tiles across. Its counts follow the heat map's in one buffer.
/// Keep in sync with `Dispatch` in shaders/layout.wgsl.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ContactSpec {
    /// The seed of the first tile.
    pub first_seed: u32,
    /// Tiles: seeds from `first_seed`.
    pub count: u32,
    /// Tiles across.
    pub columns: u32,
    /// One tile's grid (`panels` is 1, and goes unsaid in summary.json).
    #[cfg_attr(feature = "serde", serde(with = "tile_grid"))]
    pub tile: HeatSpec,
}

/// A contact sheet's tile as summary.json holds it: its grid without the panels (one).
#[cfg(feature = "serde")]
mod tile_grid {
    use super::HeatSpec;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// A tile's grid: [`HeatSpec`] but for the panels.
    #[derive(Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Tile {
        width: u32,
        height: u32,
        sx: u32,
        sy: u32,
    }

    pub fn serialize<S: Serializer>(t: &HeatSpec, s: S) -> Result<S::Ok, S::Error> {
        let HeatSpec {
            width,
            height,
            sx,
            sy,
            ..
        } = *t;
        Tile {
            width,
            height,
            sx,
            sy,
        }
        .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<HeatSpec, D::Error> {
        let Tile {
            width,
            height,
            sx,
            sy,
        } = Tile::deserialize(d)?;
        Ok(HeatSpec {
            width,
            height,
            sx,
            sy,
            panels: 1,
        })
    }
}

impl ContactSpec {
    /// `count` tiles in a sheet `long` pixels across.
    pub fn new(world: &WorldHeader, first_seed: u32, count: u32, long: u32) -> ContactSpec {
        let count = count.max(1);
        let columns = (count as f64).sqrt().ceil() as u32;
        ContactSpec {
            first_seed,
            count,
            columns,
            tile: HeatSpec::new(world, (long / columns).max(8), 1),
        }
    }

    /// Tiles down.
    pub fn rows(&self) -> u32 {
        self.count.div_ceil(self.columns)
    }

    /// The sheet's size in pixels.
    pub fn size(&self) -> (u32, u32) {
        (
            self.columns * self.tile.width,
            self.rows() * self.tile.height,
        )
    }

    /// Pixels in the sheet.
    pub fn len(&self) -> usize {
        let (w, h) = self.size();
        w as usize * h as usize
    }

    /// Whether the sheet holds no pixel.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The index in the sheet of `(x, y)` in tile `tile`.
    #[inline(always)]
    pub fn index(&self, tile: u32, x: i32, y: i32) -> usize {
        let t = &self.tile;
        let in_tile = t.index(0, x, y);
        let (row, col) = (in_tile / t.width as usize, in_tile % t.width as usize);
        let (tile_row, tile_col) = (
            (tile / self.columns) as usize,
            (tile % self.columns) as usize,
        );
        let sheet_width = (self.columns * t.width) as usize;
        (tile_row * t.height as usize + row) * sheet_width + tile_col * t.width as usize + col
    }
}

/// The swarm: every `every` decisions, the position of each of the first `count` seeds of a
/// run, and its trial's punishments so far, for the animation of the whole run. Its samples
/// follow the contact sheet's counts in the same buffer, four words each (x, y, punishments,
/// 1 once written), instance-major, then trial, then frame. Keep in sync with `Dispatch` in
/// shaders/layout.wgsl.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SwarmSpec {
    /// The seed of the first sampled instance.
    pub first_seed: u32,
    /// Instances sampled: seeds from `first_seed`.
    pub count: u32,
    /// Decisions between two samples.
    pub every: u32,
    /// Samples per trial: decisions 0, `every`, 2 `every`, ... below `frames * every`.
    pub frames: u32,
    /// Trials sampled: every trial of the run.
    pub trials: u32,
}

/// Words of one swarm sample.
pub const SWARM_WORDS: usize = 4;

impl SwarmSpec {
    /// The most samples a trial keeps: the animation's frames per trial at most.
    pub const MAX_FRAMES: u32 = 200;

    /// Samples of `count` seeds from `first_seed`, over `trials` trials of at most
    /// `max_decisions` decisions, at most [`SwarmSpec::MAX_FRAMES`] a trial.
    pub fn new(first_seed: u32, count: u32, trials: u32, max_decisions: u32) -> SwarmSpec {
        let every = max_decisions.div_ceil(Self::MAX_FRAMES).max(1);
        SwarmSpec {
            first_seed,
            count,
            every,
            frames: max_decisions.div_ceil(every).max(1),
            trials,
        }
    }

    /// Words in the whole buffer.
    pub fn len(&self) -> usize {
        self.count as usize * self.trials as usize * self.frames as usize * SWARM_WORDS
    }

    /// Whether it holds no sample.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Where the sample of instance `k` (from the first seed) in `trial` at `frame` starts.
    pub fn index(&self, k: u32, trial: u32, frame: u32) -> usize {
        ((k as usize * self.trials as usize + trial as usize) * self.frames as usize
            + frame as usize)
            * SWARM_WORDS
    }
}

/// A grid being counted into: the heat map's panels, then the contact sheet (if any), then the
/// swarm's samples (if any).
pub struct Heat<'a> {
    pub spec: HeatSpec,
    pub contact: Option<ContactSpec>,
    pub swarm: Option<SwarmSpec>,
    pub counts: &'a [AtomicU32],
}

impl Heat<'_> {
    /// Where the swarm's samples start: after the heat map's and the contact sheet's counts.
    pub fn swarm_offset(&self) -> usize {
        self.spec.len() + self.contact.map_or(0, |c| c.len())
    }

    /// Samples the robot of seed `seed` as a decision starts, if it is one of the swarm's and
    /// the decision one of its frames. Kept out of line: only a run that animates calls it.
    #[inline(never)]
    pub fn sample(&self, seed: u32, state: &crate::layout::State) {
        let Some(s) = &self.swarm else { return };
        let k = seed.wrapping_sub(s.first_seed);
        if k >= s.count || !state.decision.is_multiple_of(s.every) {
            return;
        }
        let frame = state.decision / s.every;
        if frame >= s.frames || state.trial >= s.trials {
            return;
        }
        let at = self.swarm_offset() + s.index(k, state.trial, frame);
        let c = &state.counts;
        let words = [
            state.x as u32,
            state.y as u32,
            c.obstacle_punishments + c.target_punishments + c.stall_punishments,
            1,
        ];
        for (slot, word) in self.counts[at..at + SWARM_WORDS].iter().zip(words) {
            slot.store(word, Ordering::Relaxed);
        }
    }

    /// Counts the robot of seed `seed` at `(x, y)` in trial `trial` of `trials`.
    #[inline(always)]
    pub fn splat(&self, seed: u32, trial: u32, trials: u32, x: i32, y: i32) {
        if trial < self.spec.panels {
            self.counts[self.spec.index(trial, x, y)].fetch_add(1, Ordering::Relaxed);
        }
        if let Some(c) = &self.contact {
            let tile = seed.wrapping_sub(c.first_seed);
            if trial + 1 == trials && tile < c.count {
                self.counts[self.spec.len() + c.index(tile, x, y)].fetch_add(1, Ordering::Relaxed);
            }
        }
    }
}
