//! The enums a user picks by name: `--backend`, `--gpu-api` and `--preset` on the command line,
//! `backend=`, `gpu_api=` and `preset=` in Python. Each lists its values once, with a name and a
//! line of help, so that every front end offers and explains the same words.

use crate::backend::BackendChoice;
use crate::gpu::GpuApi;
use crate::model::params::Preset;
use crate::model::robots::Arrived;
use std::fmt;

/// An enum a user picks by name.
pub trait Choice: Sized + Copy + PartialEq + Send + Sync + 'static {
    /// Every value with its name and a line of help, in the order help lists them.
    const CHOICES: &'static [(Self, &'static str, &'static str)];

    /// The value's name, as a user types it.
    fn choice_name(self) -> &'static str {
        Self::CHOICES
            .iter()
            .find(|(v, _, _)| *v == self)
            .map_or("", |(_, name, _)| name)
    }

    /// The value a name stands for, if it is one of [`Choice::CHOICES`]'s.
    fn from_choice(name: &str) -> Option<Self> {
        Self::CHOICES
            .iter()
            .find(|(_, n, _)| *n == name)
            .map(|(v, _, _)| *v)
    }
}

impl Choice for BackendChoice {
    const CHOICES: &'static [(Self, &'static str, &'static str)] = &[
        (
            BackendChoice::Auto,
            "auto",
            "A hardware GPU when there is one, otherwise the CPU path",
        ),
        (BackendChoice::Cpu, "cpu", "The CPU path"),
        (
            BackendChoice::Gpu,
            "gpu",
            "The best GPU adapter, software ones included; an error without one",
        ),
    ];
}

impl Choice for GpuApi {
    const CHOICES: &'static [(Self, &'static str, &'static str)] = &[
        (
            GpuApi::Auto,
            "auto",
            "`WGPU_BACKEND` when set; otherwise the primary APIs, then OpenGL",
        ),
        (
            GpuApi::Vulkan,
            "vulkan",
            "Vulkan (lavapipe on a machine without a GPU)",
        ),
        (
            GpuApi::Gl,
            "gl",
            "OpenGL through EGL (llvmpipe on a machine without a GPU): naga translates the shaders to GLSL, a second compiler chain",
        ),
        (GpuApi::Metal, "metal", "Metal (macOS)"),
        (GpuApi::Dx12, "dx12", "Direct3D 12 (Windows)"),
    ];
}

impl Choice for Preset {
    const CHOICES: &'static [(Self, &'static str, &'static str)] = &[
        (
            Preset::Default,
            "default",
            "The defaults of the parameter table",
        ),
        (Preset::Paper, "paper", "The literal reading of the paper"),
        (
            Preset::Expert,
            "expert",
            "The paper's Table 3 with learning off",
        ),
    ];
}

impl Choice for Arrived {
    const CHOICES: &'static [(Self, &'static str, &'static str)] = &[
        (
            Arrived::Stay,
            "stay",
            "It stays where it arrived, an obstacle to the others",
        ),
        (Arrived::Leave, "leave", "It leaves the world"),
    ];
}

impl fmt::Display for Arrived {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.choice_name())
    }
}

impl fmt::Display for BackendChoice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.choice_name())
    }
}

impl fmt::Display for GpuApi {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.choice_name())
    }
}
