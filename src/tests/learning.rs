//! Guards the learning rules in motion: a retreat lands on an exact earlier pose (by distance,
//! by steps, past a full log), the target stays hidden until the first punishment, and every
//! punishment with learning on walks back.

use super::{run_cpu, Setup};
use amnav_engine::batch::Batch;
use amnav_engine::model::params::{Params, Preset};
use amnav_engine::model::world::embedded;
use amnav_engine::progress::Progress;
use amnav_kernel::cpu::kinematics::{step, Pose};
use amnav_kernel::cpu::learning::{log_push, retreat};
use amnav_kernel::cpu::Scene;
use amnav_kernel::fixed::Tables;
use amnav_kernel::layout::{State, WorldHeader, KIND_OBSTACLE, KIND_STALL, KIND_TARGET, LOG_MOVES};

/// Applies `moves` from a start pose, logging them; returns every pose on the way.
fn walk(scene: &Scene, state: &mut State, moves: &[u32]) -> Vec<Pose> {
    let mut pose = Pose {
        x: 5 << 16,
        y: 5 << 16,
        heading: 0x1234_5678,
    };
    let mut poses = vec![pose];
    for &a in moves {
        pose = step(scene, pose, a);
        log_push(state, a);
        poses.push(pose);
    }
    state.x = pose.x;
    state.y = pose.y;
    state.heading = pose.heading;
    poses
}

fn with_scene<T>(params: &Params, f: impl FnOnce(&Scene) -> T) -> T {
    let tables = Tables::build();
    let fixed = params.to_fixed();
    let world: WorldHeader = bytemuck::Zeroable::zeroed();
    let scene = Scene {
        world: &world,
        obstacles: &[],
        edges: &[],
        movers: &[],
        waypoints: &[],
        params: &fixed,
        sin: &tables.sin,
        atan: &tables.atan,
    };
    f(&scene)
}

fn here(state: &State) -> Pose {
    Pose {
        x: state.x,
        y: state.y,
        heading: state.heading,
    }
}

#[test]
fn retreat_by_distance_restores_an_exact_earlier_pose() {
    // (+,+) moves 0.3 m/s * 0.02 s = 6 mm = 393 units; 0.2 m = 13107 units needs 34 of them.
    with_scene(&Params::default(), |scene| {
        let mut state: State = bytemuck::Zeroable::zeroed();
        let poses = walk(scene, &mut state, &[0; 50]);
        assert_eq!(retreat(scene, &mut state), 34);
        assert_eq!(here(&state), poses[16]);
        assert_eq!(state.log_len, 16);
    });
    // Mixed actions: the walk stops once the nominal distances reach 0.2 m.
    with_scene(&Params::default(), |scene| {
        let moves: Vec<u32> = (0..80).map(|i| (i * 7 % 4) as u32).collect();
        let fixed = scene.params;
        let mut state: State = bytemuck::Zeroable::zeroed();
        let poses = walk(scene, &mut state, &moves);
        let mut walked = 0;
        let mut expect = 0;
        while walked < fixed.retreat_distance {
            walked += fixed.action_path[moves[moves.len() - 1 - expect] as usize];
            expect += 1;
        }
        assert_eq!(retreat(scene, &mut state) as usize, expect);
        assert_eq!(here(&state), poses[moves.len() - expect]);
    });
}

#[test]
fn retreat_by_steps_undoes_exactly_that_many_moves() {
    let mut params = Params::preset(Preset::Paper);
    assert_eq!(params.retreat_steps, 1);
    with_scene(&params, |scene| {
        let mut state: State = bytemuck::Zeroable::zeroed();
        let poses = walk(scene, &mut state, &[0, 1, 2, 3, 1, 2]);
        assert_eq!(retreat(scene, &mut state), 1);
        assert_eq!(here(&state), poses[5]);
    });
    params.retreat_steps = 2048;
    with_scene(&params, |scene| {
        // A log that dropped its oldest 52 moves walks back only to the oldest pose it holds.
        let moves: Vec<u32> = (0..LOG_MOVES as usize + 52)
            .map(|i| (i % 3) as u32)
            .collect();
        let mut state: State = bytemuck::Zeroable::zeroed();
        let poses = walk(scene, &mut state, &moves);
        assert_eq!(state.log_len, LOG_MOVES);
        assert_eq!(retreat(scene, &mut state), LOG_MOVES);
        assert_eq!(here(&state), poses[52]);
        assert_eq!(retreat(scene, &mut state), 0, "an empty log undoes nothing");
        assert_eq!(here(&state), poses[52]);
    });
}

fn traced(
    world: &str,
    params: Params,
    seed: u32,
) -> (
    Vec<amnav_kernel::layout::TrialRecord>,
    Vec<amnav_kernel::layout::TraceEntry>,
) {
    let batch = Batch::seeds(embedded(world).unwrap(), params, [seed]);
    let out = run_cpu(
        &batch.compile().unwrap(),
        &[0],
        &Progress::silent(),
        Setup::default(),
    );
    (out.records, out.traces[&0].clone())
}

#[test]
fn the_target_stays_hidden_until_the_first_punishment() {
    let mut params = Params::preset(Preset::Paper);
    params.trials = 2;
    params.max_decisions = 3000;
    let (records, trace) = traced("sparse6", params, 3);
    let first = records[0].counts.first_punishment;
    assert!(first > 0, "trial 1 was punished");
    for e in trace.iter().filter(|e| e.trial == 0) {
        assert_eq!(
            e.target_known,
            (e.decision > first) as u32,
            "decision {}",
            e.decision
        );
        if e.decision < first {
            assert_eq!(
                e.kind,
                amnav_kernel::layout::KIND_NONE,
                "no reward while the target is hidden"
            );
        }
    }
    assert!(
        trace
            .iter()
            .filter(|e| e.trial == 1)
            .all(|e| e.target_known == 1),
        "trial 2 knows it"
    );
}

#[test]
fn every_punishment_walks_back_and_the_records_count_them() {
    let params = Params {
        trials: 2,
        ..Params::default()
    };
    let (records, trace) = traced("dense12", params, 11);
    for (t, r) in records.iter().enumerate() {
        let mine: Vec<_> = trace.iter().filter(|e| e.trial == t as u32).collect();
        assert_eq!(r.decisions as usize, mine.len());
        let count = |k| mine.iter().filter(|e| e.kind == k).count() as u32;
        assert_eq!(r.counts.obstacle_punishments, count(KIND_OBSTACLE));
        assert_eq!(r.counts.target_punishments, count(KIND_TARGET));
        assert_eq!(r.counts.stall_punishments, count(KIND_STALL));
        assert_eq!(
            r.counts.collisions,
            mine.iter().filter(|e| e.collided == 1).count() as u32
        );
        let punished = mine
            .iter()
            .filter(|e| matches!(e.kind, KIND_OBSTACLE | KIND_TARGET | KIND_STALL));
        assert_eq!(
            mine.iter()
                .position(|e| matches!(e.kind, KIND_OBSTACLE | KIND_TARGET | KIND_STALL))
                .map(|p| p as u32 + 1),
            (r.counts.first_punishment > 0).then_some(r.counts.first_punishment)
        );
        assert!(r.counts.retreats <= punished.count() as u32);
        assert!(r.counts.retreats > 0);
        // A punished decision that moved is followed by a decision from an earlier pose.
        for pair in mine.windows(2) {
            if matches!(pair[0].kind, KIND_OBSTACLE | KIND_TARGET | KIND_STALL)
                && pair[0].collided == 0
            {
                assert_ne!((pair[1].x, pair[1].y), (pair[0].x, pair[0].y));
            }
        }
    }
}

#[test]
fn learning_off_only_counts_punishments() {
    let expert = Params::preset(Preset::Expert);
    let fixed = expert.to_fixed();
    let mut table3: State = bytemuck::Zeroable::zeroed();
    table3.w = amnav_kernel::cpu::memory::build_weights(19017);
    let code = amnav_kernel::cpu::memory::memory_code(&table3, &fixed);
    let (records, _) = traced("sparse6", expert, 0);
    for r in &records {
        assert_eq!(r.counts.retreats, 0);
        assert!(
            r.counts.obstacle_punishments + r.counts.target_punishments > 0,
            "punishments are still counted"
        );
        assert_eq!(r.memory_code, code, "Table 3's W stays as it was");
    }
    assert_eq!(
        records[0], records[1],
        "a fixed memory repeats its trial exactly"
    );
}
