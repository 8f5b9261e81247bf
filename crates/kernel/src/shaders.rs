//! The WGSL stages of `shaders/`, the twins of [`crate::cpu`], as the text the GPU driver
//! compiles.

/// The shader stages, in the order they are joined into one module.
pub const SHADER_FILES: [(&str, &str); 16] = [
    (
        "features.wgsl",
        include_str!("../../../shaders/features.wgsl"),
    ),
    ("layout.wgsl", include_str!("../../../shaders/layout.wgsl")),
    (
        "bindings.wgsl",
        include_str!("../../../shaders/bindings.wgsl"),
    ),
    ("fixed.wgsl", include_str!("../../../shaders/fixed.wgsl")),
    ("rng.wgsl", include_str!("../../../shaders/rng.wgsl")),
    (
        "situation.wgsl",
        include_str!("../../../shaders/situation.wgsl"),
    ),
    ("memory.wgsl", include_str!("../../../shaders/memory.wgsl")),
    ("sets.wgsl", include_str!("../../../shaders/sets.wgsl")),
    ("movers.wgsl", include_str!("../../../shaders/movers.wgsl")),
    (
        "kinematics.wgsl",
        include_str!("../../../shaders/kinematics.wgsl"),
    ),
    ("sonar.wgsl", include_str!("../../../shaders/sonar.wgsl")),
    (
        "learning.wgsl",
        include_str!("../../../shaders/learning.wgsl"),
    ),
    ("heat.wgsl", include_str!("../../../shaders/heat.wgsl")),
    ("trial.wgsl", include_str!("../../../shaders/trial.wgsl")),
    ("robots.wgsl", include_str!("../../../shaders/robots.wgsl")),
    ("sight.wgsl", include_str!("../../../shaders/sight.wgsl")),
];

/// The whole shader module's source.
pub fn shader_source() -> String {
    SHADER_FILES
        .iter()
        .map(|(name, text)| format!("// ---- {name} ----\n{text}\n"))
        .collect()
}
