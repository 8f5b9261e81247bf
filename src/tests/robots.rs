//! Guards several robots in one world: a robot alone stepped by the lockstep machine gives the
//! records and trace of the machine of one robot, bit for bit; a world's results do not depend
//! on its place in the batch, the batch or the threads; two robots set head-on in a corridor
//! sense each other, are punished and retreat; the moves are resolved in robot order; a shared
//! memory is one memory; bad robots are refused in one line naming the file and the robot.
//! The GPU suite runs the batches built here on each API (`tests::gpu`).

use super::{run_cpu, Setup};
use amnav_engine::batch::{Batch, Job};
use amnav_engine::model::params::{Params, Preset};
use amnav_engine::model::robots::with_robots;
use amnav_engine::model::world::{embedded, World};
use amnav_engine::progress::Progress;
use amnav_kernel::cpu::robots::{accepted, advance_group, Bodies, Group, Moves, NOBODY};
use amnav_kernel::cpu::trial::{advance, build_memory, Policy};
use amnav_kernel::fixed::metres_to_len;
use amnav_kernel::layout::{
    State, TraceEntry, TrialRecord, KIND_OBSTACLE, MAX_ROBOTS, X_OF, X_OL, X_OR,
};
use bytemuck::Zeroable;

/// Two robots head-on in a corridor 10 m long and 2 m wide, its walls out of the sonar's
/// reach: robot 0 from (2, 1) east to (8, 1), robot 1 from (8, 1) west to (2, 1).
pub(crate) fn corridor() -> World {
    World::parse(
        include_str!("../../tests/worlds/corridor.toml"),
        "tests/worlds/corridor.toml",
        "corridor",
    )
    .unwrap()
}

/// The corridor's two robots, traced, for `seeds` seeds of the default preset.
pub(crate) fn corridor_batch(seeds: u32) -> Batch {
    let params = Params {
        trials: 2,
        ..Params::default()
    };
    Batch::seeds(corridor(), params, 0..seeds)
}

/// An open arena 12 m square with a few trees, robot 0 from (2, 6) east to (10, 6): room for
/// 16 robots side by side.
pub(crate) fn open() -> World {
    World::parse(
        "name = \"open\"\narena = { width = 12.0, height = 12.0 }\nstart = { x = 2.0, y = 6.0 }\n\
         target = { x = 10.0, y = 6.0 }\ncircles = [\n  { x = 6.0, y = 6.3, r = 0.4 },\n  \
         { x = 5.0, y = 3.2, r = 0.3 },\n  { x = 7.0, y = 8.7, r = 0.5 },\n]\n",
        "open.toml",
        "open",
    )
    .unwrap()
}

/// Worlds of 2, 4, 8 and 16 robots (worlds given robots side by side, movers in one, and the
/// corridor), under the presets, own and shared memories, staying and leaving: the batch both
/// paths must agree on.
pub(crate) fn robot_batch(seeds: u32) -> Batch {
    let mut worlds = with_robots(vec![embedded("sparse6").unwrap()], Some(2)).unwrap();
    worlds.extend(with_robots(vec![open()], Some(8)).unwrap());
    worlds.extend(with_robots(vec![open()], Some(MAX_ROBOTS as u32)).unwrap());
    worlds.extend(with_robots(vec![embedded("crossing").unwrap()], Some(4)).unwrap());
    worlds.push(corridor());
    let mut params: Vec<Params> = Preset::ALL
        .iter()
        .map(|&p| Params {
            trials: 2,
            max_decisions: 1500,
            ..Params::preset(p)
        })
        .collect();
    params.push(Params {
        shared_memory: true,
        trials: 3,
        max_decisions: 1500,
        ..Params::default()
    });
    params.push(Params {
        arrived_leave: true,
        noise: 0.02,
        dropout: 0.05,
        trials: 2,
        max_decisions: 1500,
        ..Params::default()
    });
    Batch::grid(worlds, params, seeds)
}

/// The records and traces of one robot alone, stepped by `advance` and by `advance_group`.
fn alone_both_ways(
    world: &World,
    params: &Params,
    seed: u32,
) -> [(Vec<TrialRecord>, Vec<TraceEntry>); 2] {
    let compiled = Batch::seeds(world.clone(), params.clone(), [seed])
        .compile()
        .unwrap();
    let bindings = compiled.bindings();
    let instance = compiled.instances[0];
    let scene = bindings.scene(&instance);
    let stride = compiled.stride;
    let fresh = || {
        let mut s = State::zeroed();
        build_memory(&scene, &instance, &mut s);
        s
    };
    let mut one = (vec![TrialRecord::default(); stride], Vec::new());
    let mut state = fresh();
    advance(
        &scene,
        &instance,
        &mut state,
        u32::MAX,
        &mut one.0,
        Some(&mut one.1),
        None,
        Policy::Recall,
    );
    let mut states = [fresh()];
    let mut records = vec![TrialRecord::default(); stride];
    let mut traces = [Some(Vec::new())];
    let mut group = Group {
        scenes: &[scene],
        instances: &[instance],
        states: &mut states,
        records: &mut records,
        stride,
        traces: &mut traces,
        heat: None,
        policies: &[Policy::Recall],
    };
    advance_group(&mut group, u32::MAX);
    let trace = traces[0].take().unwrap();
    [one, (records, trace)]
}

#[test]
fn a_robot_alone_steps_in_lockstep_as_alone() {
    for name in ["sparse6", "dense12", "crossing", "trap"] {
        let world = embedded(name).unwrap();
        for preset in Preset::ALL {
            let params = Params {
                trials: 2,
                max_decisions: 4000,
                ..Params::preset(preset)
            };
            for seed in [0, 7] {
                let [one, group] = alone_both_ways(&world, &params, seed);
                assert!(
                    one.1.len() > 100,
                    "{name}: a trace of {} decisions",
                    one.1.len()
                );
                assert_eq!(one, group, "{name}, {preset:?}, seed {seed}");
            }
        }
    }
}

/// A world's records, as the batch `batch` gives them for its first world's jobs.
fn first_world_records(batch: &Batch, threads: usize) -> Vec<TrialRecord> {
    let compiled = batch.compile().unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let out = pool.install(|| run_cpu(&compiled, &[], &Progress::silent(), Setup::default()));
    let n = batch
        .jobs
        .iter()
        .take_while(|j| j.world == batch.jobs[0].world)
        .count();
    out.records[..n * out.stride].to_vec()
}

#[test]
fn a_world_s_robots_do_not_depend_on_the_batch_or_the_threads() {
    let worlds = with_robots(vec![embedded("sparse6").unwrap()], Some(4)).unwrap();
    let params = Params {
        trials: 2,
        ..Params::default()
    };
    let alone = Batch::grid(worlds.clone(), vec![params.clone()], 3);
    let expect = first_world_records(&alone, 2);
    assert_eq!(expect.len(), 4 * 3 * 2);
    // The same world after others, of one robot and of several, in a larger batch.
    let mut crowd = with_robots(vec![embedded("dense12").unwrap()], Some(3)).unwrap();
    crowd.push(embedded("trap").unwrap());
    crowd.extend(worlds);
    let mut batch = Batch::grid(crowd, vec![params], 3);
    let at = batch.jobs.iter().position(|j| j.world == 2).unwrap();
    let moved: Vec<Job> = batch.jobs.drain(at..).collect();
    batch.jobs.splice(0..0, moved);
    for threads in [1, 2, 3] {
        assert_eq!(
            first_world_records(&batch, threads),
            expect,
            "{threads} threads"
        );
    }
}

/// Each robot's trace in the corridor, seed 0.
pub(crate) fn corridor_traces() -> Vec<Vec<TraceEntry>> {
    let compiled = corridor_batch(1).compile().unwrap();
    let out = run_cpu(&compiled, &[0, 1], &Progress::silent(), Setup::default());
    vec![out.traces[&0].clone(), out.traces[&1].clone()]
}

#[test]
fn robots_head_on_sense_each_other_are_punished_and_retreat() {
    let compiled = corridor_batch(1).compile().unwrap();
    let out = run_cpu(&compiled, &[0, 1], &Progress::silent(), Setup::default());
    let obstacle = X_OL | X_OF | X_OR;
    for robot in 0..2 {
        let trace = &out.traces[&robot];
        // Nothing else is in reach of the sonar: the first obstacle it senses is the other
        // robot, on their way towards each other, and the move it meets is punished.
        let first = trace
            .iter()
            .position(|e| e.situation & obstacle != 0)
            .unwrap_or_else(|| panic!("robot {robot} never senses the other"));
        let e = &trace[first];
        assert_eq!(
            e.trial, 0,
            "robot {robot} senses the other in the first trial"
        );
        let other = &out.traces[&(1 - robot)];
        let them = other
            .iter()
            .find(|o| o.decision == e.decision && o.trial == 0)
            .unwrap();
        let apart = (((e.x - them.x) as f64).powi(2) + ((e.y - them.y) as f64).powi(2)).sqrt();
        assert!(
            apart < metres_to_len(0.4 + 0.3) as f64,
            "robot {robot}: {apart} apart"
        );
        // An obstacle punishment far from the walls (more than the radius and the sonar's
        // range from each): the other robot is near, and it was what the sonar met.
        let clear = metres_to_len(0.15 + 0.4);
        let wall = metres_to_len(2.0) - clear;
        let punished = trace
            .iter()
            .find(|e| e.kind == KIND_OBSTACLE && e.y > clear && e.y < wall)
            .unwrap_or_else(|| panic!("robot {robot} is never punished away from the walls"));
        let them = other
            .iter()
            .find(|o| o.decision == punished.decision && o.trial == punished.trial)
            .unwrap();
        let apart = (((punished.x - them.x) as f64).powi(2)
            + ((punished.y - them.y) as f64).powi(2))
        .sqrt();
        assert!(
            apart < metres_to_len(2.0 * 0.15 + 0.4 + 0.2) as f64,
            "robot {robot}: punished {apart} apart"
        );
        let r = out.record(robot, 0);
        assert!(r.counts.retreats > 0, "robot {robot} retreats");
        assert_eq!(r.counts.collisions, 0, "no wall or obstacle is in the way");
    }
    assert_eq!(
        corridor_traces(),
        vec![out.traces[&0].clone(), out.traces[&1].clone()]
    );
}

/// Four robots of radius 0.15 m in a row along x, 1 m apart, at x = 1, 2, 3, 4 m.
fn row() -> Bodies {
    let mut b = Bodies {
        count: 4,
        present: 0b1111,
        ..NOBODY
    };
    for j in 0..4 {
        b.x[j] = metres_to_len(1.0 + j as f64);
        b.y[j] = metres_to_len(1.0);
    }
    b
}

#[test]
fn moves_are_resolved_in_robot_order() {
    let r = metres_to_len(0.15);
    let at = row();
    let to = |moves: &mut Moves, j: usize, x: f64| {
        moves.x[j] = metres_to_len(x);
        moves.y[j] = metres_to_len(1.0);
        moves.moving |= 1 << j;
    };
    // Robots 0 and 1 both move to x = 1.5: robot 0 first, so robot 1 is refused.
    let mut moves = Moves {
        x: [0; MAX_ROBOTS],
        y: [0; MAX_ROBOTS],
        moving: 0,
    };
    to(&mut moves, 0, 1.5);
    to(&mut moves, 1, 1.55);
    assert!(accepted(&at, &moves, 0, r));
    assert!(!accepted(&at, &moves, 1, r));
    // Robot 2 moves to where robot 3 stands (which moves away): refused, for robot 3 stood
    // there before the moves; robot 3 is free.
    let mut moves = Moves {
        x: [0; MAX_ROBOTS],
        y: [0; MAX_ROBOTS],
        moving: 0,
    };
    to(&mut moves, 2, 3.8);
    to(&mut moves, 3, 4.5);
    assert!(!accepted(&at, &moves, 2, r));
    assert!(accepted(&at, &moves, 3, r));
    // A robot that has left the world is no longer met.
    let gone = Bodies {
        present: 0b0111,
        ..at
    };
    assert!(accepted(&gone, &moves, 2, r));
    // Touching is not overlapping: centres exactly 2 r apart.
    let mut moves = Moves {
        x: [0; MAX_ROBOTS],
        y: [0; MAX_ROBOTS],
        moving: 0,
    };
    moves.x[0] = at.x[1] - 2 * r;
    moves.y[0] = at.y[1];
    moves.moving = 1;
    assert!(accepted(&at, &moves, 0, r));
    moves.x[0] += 1;
    assert!(!accepted(&at, &moves, 0, r));
}

#[test]
fn a_shared_memory_is_one_memory() {
    let worlds = with_robots(vec![embedded("sparse6").unwrap()], Some(4)).unwrap();
    let shared = Params {
        shared_memory: true,
        trials: 3,
        ..Params::default()
    };
    let own = Params {
        shared_memory: false,
        ..shared.clone()
    };
    let batch = Batch::grid(worlds, vec![own, shared], 4);
    let compiled = batch.compile().unwrap();
    let setup = Setup {
        keep_states: true,
        ..Setup::default()
    };
    let out = run_cpu(&compiled, &[], &Progress::silent(), setup);
    let memories = |params: usize, seed: u32| -> Vec<([i32; 21], u32)> {
        (0..batch.jobs.len())
            .filter(|&i| batch.jobs[i].params == params && batch.jobs[i].seed == seed)
            .map(|i| (out.states[i].w, out.states[i].slots))
            .collect()
    };
    for seed in 0..4 {
        let shared = memories(1, seed);
        assert_eq!(shared.len(), 4);
        assert!(
            shared.iter().all(|m| *m == shared[0]),
            "seed {seed}: one memory"
        );
        let own = memories(0, seed);
        assert!(
            own.iter().any(|m| *m != own[0]),
            "seed {seed}: own memories part"
        );
        // A robot's record is written with the memory as it stands when its trial ends.
        assert!(out.record(4 * 4 + 4 * seed as usize, 2).memory_code != 0);
    }
}

/// The error of a world file's text with two robots, `robots` the second's table.
fn world_error(robots: &str) -> String {
    let text = format!(
        "arena = {{ width = 10.0, height = 4.0 }}\nstart = {{ x = 2.0, y = 2.0 }}\n\
         target = {{ x = 8.0, y = 2.0 }}\ncircles = [ {{ x = 5.0, y = 3.0, r = 0.5 }} ]\n\n\
         [[robots]]\n{robots}\n"
    );
    match World::parse(&text, "two.toml", "two").and_then(|w| w.check_start(0.15)) {
        Ok(_) => panic!("{robots}: accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_robots_are_refused_naming_the_file_and_the_robot() {
    assert_eq!(
        world_error("start = { x = 2.2, y = 2.0 }"),
        "two.toml:6: robot 1: its start overlaps robot 0's (0.2 m apart, less than twice the robot's radius, 0.15 m)"
    );
    assert_eq!(
        world_error("start = { x = 6.0, y = 2.0 }\ntarget = { x = 5.0, y = 3.2 }"),
        "two.toml:6: robot 1: its target lies inside circle 1"
    );
    assert_eq!(
        world_error("start = { x = 5.0, y = 2.6 }"),
        "two.toml:6: robot 1: its start lies closer than the robot's radius (0.15 m) to an obstacle or a wall"
    );
    assert_eq!(
        world_error("start = { x = 12.0, y = 2.0 }"),
        "two.toml:6: robot 1: its start lies outside the arena"
    );
    let sparse = || vec![embedded("sparse6").unwrap()];
    for bad in [0, MAX_ROBOTS as u32 + 1] {
        let e = with_robots(sparse(), Some(bad)).unwrap_err().to_string();
        assert_eq!(
            e,
            format!("⟨robots⟩: {bad} robots: a world holds 1 to 16 (the robots of a world are lanes of one GPU workgroup)")
        );
    }
    // Side by side, the robots of lanes 2 and -2 (1 m aside) leave a corridor 2 m wide.
    let narrow = World::parse(
        "arena = { width = 4.0, height = 2.0 }\nstart = { x = 1.0, y = 1.0 }\ntarget = { x = 3.0, y = 1.0 }\n",
        "narrow.toml",
        "narrow",
    )
    .unwrap();
    assert_eq!(
        with_robots(vec![narrow], Some(6)).unwrap_err().to_string(),
        "narrow.toml:2: robot 3: its start lies outside the arena"
    );
}

#[test]
fn robots_side_by_side_keep_their_lanes() {
    let w = &with_robots(vec![embedded("sparse6").unwrap()], Some(5)).unwrap()[0];
    assert_eq!(w.robot_count(), 5);
    let (s0, t0) = w.robot_ends(0);
    for r in 1..5 {
        let (s, t) = w.robot_ends(r);
        // The same way, shifted sideways: the lanes 1, -1, 2, -2 of 0.5 m.
        let lane: f64 = [1.0, -1.0, 2.0, -2.0][r - 1] * 0.5;
        let apart = ((s.0 - s0.0).powi(2) + (s.1 - s0.1).powi(2)).sqrt();
        assert!((apart - lane.abs()).abs() < 1e-12, "robot {r}: {apart}");
        assert!(((t.0 - s.0) - (t0.0 - s0.0)).abs() < 1e-12);
        assert!(((t.1 - s.1) - (t0.1 - s0.1)).abs() < 1e-12);
        assert_eq!(s.2, s0.2);
    }
    // A robot alone is the world as it was: the same fingerprint.
    let one = &with_robots(vec![embedded("sparse6").unwrap()], Some(1)).unwrap()[0];
    assert_eq!(
        one.fingerprint(),
        embedded("sparse6").unwrap().fingerprint()
    );
    assert_ne!(w.fingerprint(), one.fingerprint());
}
