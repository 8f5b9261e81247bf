//! Guards the WGSL: naga parses and validates the whole shader module, and every struct shared
//! with the host has the size and field offsets of its twin in src/layout.rs.

use amnav::gpu::{shader_source, SHADER_FILES};
use amnav::layout::{
    Dispatch, Edge, FixedParams, Instance, Obstacle, State, Status, TraceEntry, TrialRecord,
    WorldHeader,
};
use std::collections::HashMap;
use std::mem::{offset_of, size_of};

fn module() -> naga::Module {
    naga::front::wgsl::parse_str(&shader_source())
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&shader_source())))
}

#[test]
fn the_shaders_parse_and_validate() {
    let module = module();
    let mut validator = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    );
    if let Err(e) = validator.validate(&module) {
        panic!("{}", e.emit_to_string(&shader_source()));
    }
    assert!(module.entry_points.iter().any(|e| e.name == "advance"));
    assert_eq!(
        SHADER_FILES.len(),
        std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders"))
            .unwrap()
            .filter(|e| e
                .as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "wgsl"))
            .count(),
        "every .wgsl file is part of the module"
    );
}

/// (size, field name -> offset) of each named struct of the module; the fields of a nested
/// struct (State's `core`) are listed as its own, at their offsets in the outer one.
fn wgsl_layouts() -> HashMap<String, (u32, HashMap<String, u32>)> {
    let module = module();
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    fn flatten(
        module: &naga::Module,
        ty: naga::Handle<naga::Type>,
        base: u32,
        out: &mut HashMap<String, u32>,
    ) {
        if let naga::TypeInner::Struct { members, .. } = &module.types[ty].inner {
            for m in members {
                if matches!(module.types[m.ty].inner, naga::TypeInner::Struct { .. }) {
                    flatten(module, m.ty, base + m.offset, out);
                } else {
                    out.insert(m.name.clone().unwrap_or_default(), base + m.offset);
                }
            }
        }
    }
    let mut out = HashMap::new();
    for (handle, ty) in module.types.iter() {
        if let (Some(name), naga::TypeInner::Struct { .. }) = (&ty.name, &ty.inner) {
            let mut fields = HashMap::new();
            flatten(&module, handle, 0, &mut fields);
            out.insert(name.clone(), (layouter[handle].size, fields));
        }
    }
    out
}

macro_rules! check_layout {
    ($layouts:expr, $ty:ident { $($field:ident),* $(,)? }) => {{
        let (size, fields) = $layouts.get(stringify!($ty)).expect(concat!("WGSL has no struct ", stringify!($ty)));
        assert_eq!(*size as usize, size_of::<$ty>(), concat!("size of ", stringify!($ty)));
        let mut rust = HashMap::new();
        $( rust.insert(stringify!($field).to_string(), offset_of!($ty, $field) as u32); )*
        assert_eq!(fields, &rust, concat!("fields of ", stringify!($ty)));
    }};
}

#[test]
fn shared_structs_match_src_layout() {
    let l = wgsl_layouts();
    check_layout!(
        l,
        FixedParams {
            radius,
            sensor_range,
            punish_distance,
            target_radius,
            progress_threshold,
            k_dir,
            stall_decisions,
            stall_progress,
            retreat_distance,
            retreat_steps,
            max_decisions,
            trials,
            flags,
            memory_rule,
            tie_rule,
            init_rule,
            init_code,
            rays,
            _pad,
            action_turn,
            action_half_turn,
            action_distance,
            action_path,
            sensor_angle,
            ray_angle,
        }
    );
    check_layout!(
        l,
        WorldHeader {
            width,
            height,
            start_x,
            start_y,
            start_heading,
            target_x,
            target_y,
            first_obstacle,
            obstacle_count,
            _pad0,
            _pad1,
            _pad2,
        }
    );
    check_layout!(
        l,
        Obstacle {
            kind,
            first_edge,
            edge_count,
            radius,
            cx,
            cy,
            _pad0,
            _pad1,
            min_x,
            min_y,
            max_x,
            max_y
        }
    );
    check_layout!(
        l,
        Edge {
            nx,
            ny,
            ax,
            ay,
            ex,
            ey,
            _pad0,
            _pad1
        }
    );
    check_layout!(
        l,
        Instance {
            seed,
            world,
            params,
            trace_slot
        }
    );
    check_layout!(
        l,
        State {
            x,
            y,
            heading,
            trial,
            decision,
            flags,
            rng_counter,
            distance,
            rd,
            log_head,
            log_len,
            best_distance,
            last_improvement,
            slots,
            readings,
            obstacle_punishments,
            target_punishments,
            stall_punishments,
            rewards,
            collisions,
            retreats,
            path_lo,
            path_hi,
            first_punishment,
            w,
            pending,
            pending_d0,
            pending_rd0,
            pending_x,
            pending_y,
            pending_heading,
            log,
        }
    );
    check_layout!(
        l,
        TrialRecord {
            outcome,
            decisions,
            obstacle_punishments,
            target_punishments,
            stall_punishments,
            rewards,
            collisions,
            retreats,
            path_lo,
            path_hi,
            final_distance,
            first_punishment,
            memory_code,
            _pad,
        }
    );
    check_layout!(
        l,
        TraceEntry {
            trial,
            decision,
            x,
            y,
            heading,
            action,
            distance,
            rd,
            kind,
            collided,
            target_known,
            _pad,
        }
    );
    check_layout!(
        l,
        Status {
            unfinished,
            steps,
            _pad
        }
    );
    check_layout!(
        l,
        Dispatch {
            count,
            budget,
            stride,
            trace_capacity,
            heat_width,
            heat_height,
            heat_sx,
            heat_sy,
            contact_first_seed,
            contact_count,
            contact_columns,
            contact_tile_width,
            contact_tile_height,
            contact_sx,
            contact_sy,
            contact_offset,
        }
    );
}

/// A `u32` constant of the module, by name.
fn constant(module: &naga::Module, name: &str) -> u32 {
    let (_, c) = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("WGSL has no constant {name}"));
    match module.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::U32(v)) => v,
        ref other => panic!("{name} is not a u32 literal: {other:?}"),
    }
}

#[test]
fn the_sizes_the_shaders_assume_are_the_hosts() {
    let m = module();
    assert_eq!(
        constant(&m, "MAX_OBSTACLES") as usize,
        amnav::layout::MAX_OBSTACLES
    );
    assert_eq!(
        constant(&m, "MAX_WORLD_EDGES") as usize,
        amnav::layout::MAX_WORLD_EDGES
    );
    assert_eq!(
        constant(&m, "TABLE_VEC4S") as usize,
        amnav::gpu::TABLE_VEC4S
    );
    assert_eq!(constant(&m, "LOG_MOVES"), amnav::layout::LOG_MOVES);
    // The obstacle sets are two words.
    assert_eq!(
        constant(&m, "SET_WORDS") as usize * 32,
        amnav::layout::MAX_OBSTACLES
    );
}
