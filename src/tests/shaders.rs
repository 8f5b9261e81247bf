//! Guards the WGSL against crates/kernel/src/layout.rs, which declares everything the two sides share: naga
//! parses and validates the whole shader module, every shared struct has the size and field
//! offsets of its Rust twin, every WGSL constant has the value of the Rust table
//! `SHADER_CONSTANTS` (and every entry of it is in the WGSL), and every binding has the group,
//! index and kind of the table `BINDINGS`. Each failure names the item.

use amnav_engine::gpu::{shader_source, SHADER_FILES};
use amnav_kernel::layout::{
    BindingKind, Counts, Dispatch, Edge, FixedParams, Instance, Move, Mover, Obstacle, Sight,
    State, Status, TraceEntry, TrialRecord, Waypoint, WorldHeader, BINDINGS, SHADER_CONSTANTS,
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

/// (size, field name -> offset) of each named struct of the module. The fields of State's
/// `core` (a wrapper the shader alone has) are listed as State's own; those of any other nested
/// struct as `outer.inner`, at their offsets in the outer one.
fn wgsl_layouts() -> HashMap<String, (u32, HashMap<String, u32>)> {
    let module = module();
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    fn flatten(
        module: &naga::Module,
        ty: naga::Handle<naga::Type>,
        prefix: &str,
        base: u32,
        out: &mut HashMap<String, u32>,
    ) {
        if let naga::TypeInner::Struct { members, .. } = &module.types[ty].inner {
            for m in members {
                let name = m.name.clone().unwrap_or_default();
                if matches!(module.types[m.ty].inner, naga::TypeInner::Struct { .. }) {
                    let inner = if name == "core" {
                        prefix.to_string()
                    } else {
                        format!("{prefix}{name}.")
                    };
                    flatten(module, m.ty, &inner, base + m.offset, out);
                } else {
                    out.insert(format!("{prefix}{name}"), base + m.offset);
                }
            }
        }
    }
    let mut out = HashMap::new();
    for (handle, ty) in module.types.iter() {
        if let (Some(name), naga::TypeInner::Struct { .. }) = (&ty.name, &ty.inner) {
            let mut fields = HashMap::new();
            flatten(&module, handle, "", 0, &mut fields);
            out.insert(name.clone(), (layouter[handle].size, fields));
        }
    }
    out
}

macro_rules! check_layout {
    ($layouts:expr, $ty:ident { $($($field:ident).+),* $(,)? }) => {{
        let (size, fields) = $layouts.get(stringify!($ty)).expect(concat!("WGSL has no struct ", stringify!($ty)));
        assert_eq!(*size as usize, size_of::<$ty>(), concat!("size of ", stringify!($ty)));
        let mut rust = HashMap::new();
        $( rust.insert(stringify!($($field).+).replace(' ', ""), offset_of!($ty, $($field).+) as u32); )*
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
            noise_scale,
            dropout,
            action_turn,
            action_half_turn,
            action_distance,
            action_path,
            sensor_angle,
            ray_angle,
            dt,
            _pad0,
            _pad1,
            _pad2,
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
            first_mover,
            mover_count,
            _pad0,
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
            mover,
            _pad0,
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
        Mover {
            motion,
            first_point,
            point_count,
            speed,
            phase,
            cycle,
            length,
            wrap,
            min_x,
            min_y,
            max_x,
            max_y
        }
    );
    check_layout!(
        l,
        Waypoint {
            x,
            y,
            along,
            ux,
            uy,
            _pad0,
            _pad1,
            _pad2
        }
    );
    check_layout!(
        l,
        Instance {
            seed,
            world,
            params,
            trace_slot,
            robot,
            robots,
            _pad0,
            _pad1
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
            counts.obstacle_punishments,
            counts.target_punishments,
            counts.stall_punishments,
            counts.rewards,
            counts.collisions,
            counts.retreats,
            counts.path_lo,
            counts.path_hi,
            counts.first_punishment,
            w,
            pending,
            pending_d0,
            pending_rd0,
            pending_x,
            pending_y,
            pending_heading,
            contacts,
            log,
        }
    );
    check_layout!(
        l,
        TrialRecord {
            outcome,
            decisions,
            counts.obstacle_punishments,
            counts.target_punishments,
            counts.stall_punishments,
            counts.rewards,
            counts.collisions,
            counts.retreats,
            counts.path_lo,
            counts.path_hi,
            final_distance,
            counts.first_punishment,
            memory_code,
            contacts,
            _pad,
        }
    );
    check_layout!(
        l,
        Counts {
            obstacle_punishments,
            target_punishments,
            stall_punishments,
            rewards,
            collisions,
            retreats,
            path_lo,
            path_hi,
            first_punishment,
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
            situation,
        }
    );
    check_layout!(
        l,
        Move {
            turn,
            half_turn,
            distance,
            path,
        }
    );
    check_layout!(
        l,
        Sight {
            readings,
            distance,
            rd,
            flags,
            decision,
            contacts,
            obstacle_punishments,
            target_punishments,
            stall_punishments,
            rewards,
            collisions,
            retreats,
            path_lo,
            path_hi,
        }
    );
    check_layout!(l, Status { unfinished, _pad });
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
            swarm_offset,
            swarm_first_seed,
            swarm_count,
            swarm_every,
            swarm_frames,
            turns,
            _pad1,
            _pad2,
        }
    );
}

/// Every constant of the module with its value, by name.
fn wgsl_constants(module: &naga::Module) -> HashMap<String, i64> {
    module
        .constants
        .iter()
        .map(|(_, c)| {
            let name = c.name.clone().unwrap_or_default();
            let value = match module.global_expressions[c.init] {
                naga::Expression::Literal(naga::Literal::U32(v)) => v as i64,
                naga::Expression::Literal(naga::Literal::I32(v)) => v as i64,
                ref other => panic!("WGSL constant {name} is not an integer literal: {other:?}"),
            };
            (name, value)
        })
        .collect()
}

#[test]
fn every_constant_has_the_value_src_layout_declares() {
    let wgsl = wgsl_constants(&module());
    let rust: HashMap<&str, i64> = SHADER_CONSTANTS.iter().copied().collect();
    assert_eq!(
        rust.len(),
        SHADER_CONSTANTS.len(),
        "a name twice in SHADER_CONSTANTS"
    );
    for (name, value) in &wgsl {
        match rust.get(name.as_str()) {
            None => {
                panic!("WGSL constant {name} is not declared in crates/kernel/src/layout.rs SHADER_CONSTANTS")
            }
            Some(v) => assert_eq!(value, v, "WGSL constant {name}: {value}, the host's {v}"),
        }
    }
    for name in rust.keys() {
        assert!(
            wgsl.contains_key(*name),
            "{name} of SHADER_CONSTANTS is not in the WGSL"
        );
    }
}

#[test]
fn every_binding_has_the_group_index_and_kind_src_layout_declares() {
    let module = module();
    let mut seen = 0;
    for (_, var) in module.global_variables.iter() {
        let Some(binding) = &var.binding else {
            continue;
        };
        let name = var.name.clone().unwrap_or_default();
        let index = BINDINGS
            .iter()
            .position(|b| b.name == name)
            .unwrap_or_else(|| {
                panic!("WGSL binding {name} is not in crates/kernel/src/layout.rs BINDINGS")
            });
        assert_eq!(binding.group, 0, "group of binding {name}");
        assert_eq!(binding.binding as usize, index, "index of binding {name}");
        let kind = match var.space {
            naga::AddressSpace::Uniform => BindingKind::Uniform,
            naga::AddressSpace::Storage { access }
                if access.contains(naga::StorageAccess::STORE) =>
            {
                BindingKind::ReadWrite
            }
            naga::AddressSpace::Storage { .. } => BindingKind::ReadOnly,
            other => panic!("binding {name} is in address space {other:?}"),
        };
        assert_eq!(kind, BINDINGS[index].kind, "kind of binding {name}");
        seen += 1;
    }
    assert_eq!(
        seen,
        BINDINGS.len(),
        "every binding of BINDINGS is in the WGSL"
    );
}

#[test]
fn the_obstacle_sets_hold_every_obstacle() {
    assert!(amnav_kernel::layout::SET_WORDS as usize * 32 >= amnav_kernel::layout::MAX_OBSTACLES);
}
