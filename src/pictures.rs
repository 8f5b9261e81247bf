//! What a run samples and counts for its pictures, decided before it runs: the heat map's
//! grid, the contact sheet's tiles and the animations' swarm. The pictures themselves are
//! drawn by the `amnav-render` crate, from the folder the run has written and committed, as
//! `amnav render` draws them.

use amnav_engine::batch::{HeatSpec, SwarmSpec};
use amnav_engine::error::{Error, Result};
use amnav_engine::model::params::Params;
use amnav_engine::model::world::World;

/// The long side of every picture, unless `--image-size` says otherwise.
pub const DEFAULT_IMAGE_SIZE: u32 = 1600;

/// The smallest and largest ⟨image_size⟩.
pub const IMAGE_SIZES: std::ops::RangeInclusive<u32> = 200..=8000;

/// Refuses a picture size outside [`IMAGE_SIZES`], naming ⟨image_size⟩.
pub fn check_image_size<N>(size: N) -> Result<u32>
where
    N: TryInto<u32> + std::fmt::Display + Copy,
{
    match size.try_into() {
        Ok(s) if IMAGE_SIZES.contains(&s) => Ok(s),
        _ => Err(Error::Option {
            name: "image_size".into(),
            reason: format!(
                "{size} is outside {} to {} pixels",
                IMAGE_SIZES.start(),
                IMAGE_SIZES.end()
            ),
        }),
    }
}

/// The instances a contact sheet shows: the first seeds of a run.
pub const CONTACT_TILES: usize = 64;

/// Pixels between a heat map's panels.
pub const PANEL_GAP: usize = 12;
/// Pixels above a heat map's panels, for their captions.
pub const PANEL_CAPTION: usize = 40;

/// The trials a heat map shows: every one up to four, otherwise the first and the last.
pub fn shown_trials(trials: u32) -> Vec<u32> {
    if trials <= 4 {
        (0..trials).collect()
    } else {
        vec![0, trials - 1]
    }
}

/// The grid to count for a run of `trials` trials in `world`, for a picture `long` pixels wide
/// with its panels side by side.
pub fn spec_for(world: &World, trials: u32, long: u32) -> HeatSpec {
    let shown = shown_trials(trials).len().max(1) as u32;
    // The panel's long side L, so that the panels side by side fit `long` across and a panel
    // and its caption fit `long` down.
    let across = long.saturating_sub(PANEL_GAP as u32 * (shown - 1)) / shown;
    let down = long.saturating_sub(PANEL_CAPTION as u32);
    let aspect = world.height / world.width;
    let panel = if aspect <= 1.0 {
        across.min((down as f64 / aspect) as u32)
    } else {
        down.min((across as f64 * aspect) as u32)
    };
    HeatSpec::new(&world.header, panel.max(16), trials)
}

/// What `--animate` draws, and at what size and rate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Animation {
    /// Pixels on the long side of a frame.
    pub frame_size: u32,
    /// Frames per second.
    pub fps: u32,
    /// The first instances the swarm shows.
    pub swarm: u32,
}

impl Default for Animation {
    fn default() -> Self {
        Animation {
            frame_size: 400,
            fps: 20,
            swarm: 1000,
        }
    }
}

impl Animation {
    /// Refuses a frame size, rate or swarm outside what the options allow, naming the option.
    pub fn check(&self) -> Result<()> {
        let bad = |name: &str, reason: String| Error::Option {
            name: name.into(),
            reason,
        };
        if !(160..=2000).contains(&self.frame_size) {
            return Err(bad(
                "frame_size",
                format!("{} is outside 160 to 2000 pixels", self.frame_size),
            ));
        }
        if !(1..=60).contains(&self.fps) {
            return Err(bad(
                "fps",
                format!("{} is outside 1 to 60 frames a second", self.fps),
            ));
        }
        if !(1..=100_000).contains(&self.swarm) {
            return Err(bad(
                "swarm",
                format!("{} is outside 1 to 100,000 instances", self.swarm),
            ));
        }
        Ok(())
    }

    /// The swarm a run of `seeds` (from `first_seed`) samples, over `trials` trials.
    pub fn swarm_spec(&self, first_seed: u32, seeds: usize, params: &Params) -> SwarmSpec {
        SwarmSpec::new(
            first_seed,
            (seeds as u32).min(self.swarm),
            params.trials,
            params.max_decisions,
        )
    }
}

/// What `amnav render` and `amnav.render` are asked: the folder, the pictures' size, and the
/// animations (their frame size and rate; the swarm is the one the run sampled).
#[derive(Clone, Debug, PartialEq)]
pub struct RenderRequest {
    /// The run or sweep folder.
    pub dir: std::path::PathBuf,
    /// Pixels on the long side of each picture.
    pub image_size: u32,
    /// The animations too, with ⟨animate⟩.
    pub animation: Option<Animation>,
}

impl RenderRequest {
    /// The render the options `given` ask for, each checked: a ⟨swarm⟩ is refused, since the
    /// swarm was sampled by the run.
    pub fn from_options(given: &crate::options::Given) -> Result<RenderRequest> {
        let image_size = check_image_size(given.count::<u64>("image_size")?.unwrap_or(0))?;
        if let Some(n) = given.count::<u32>("swarm")? {
            return Err(Error::Option {
                name: "swarm".into(),
                reason: format!(
                    "render draws the swarm the run sampled, so {n} cannot change it: rerun the run with ⟨animate⟩ and ⟨swarm {n}⟩"
                ),
            });
        }
        let animation = match given.flag("animate") {
            true => Some(Animation {
                frame_size: given.count("frame_size")?.unwrap_or(0),
                fps: given.count("fps")?.unwrap_or(0),
                ..Animation::default()
            }),
            false => None,
        };
        if let Some(a) = &animation {
            a.check()?;
        }
        Ok(RenderRequest {
            dir: given.text("dir").unwrap_or_default().into(),
            image_size,
            animation,
        })
    }
}
