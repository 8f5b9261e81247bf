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
pub struct HeatSpec {
    pub width: u32,
    pub height: u32,
    /// Pixel column of x: `(x * sx) >> 32`, with `sx = floor(width * 2^32 / arena width)`.
    pub sx: u32,
    pub sy: u32,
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

/// A grid being counted into.
pub struct Heat<'a> {
    pub spec: HeatSpec,
    pub counts: &'a [AtomicU32],
}

impl Heat<'_> {
    /// Counts the robot at `(x, y)` in trial `trial`.
    #[inline(always)]
    pub fn splat(&self, trial: u32, x: i32, y: i32) {
        if trial < self.spec.panels {
            self.counts[self.spec.index(trial, x, y)].fetch_add(1, Ordering::Relaxed);
        }
    }
}
