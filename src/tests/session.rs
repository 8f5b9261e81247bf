//! Guards the stepping session: driven by the memory's recall a few steps at a time it gives
//! the records of a whole run; under an agent, an episode is a function of (seed, episode)
//! alone, whatever the number of environments or the order of resets; bad input is refused
//! with the field named. `drive` is the one driver the GPU suite also runs on each API.

use amnav_engine::backend::Cpu;
use amnav_engine::batch::Batch;
use amnav_engine::batch::{Engine, RunOptions};
use amnav_engine::model::params::{Params, Preset};
use amnav_engine::model::world::World;
use amnav_engine::session::{Observations, Session, SessionBackend, OBSERVATION_SIZE};
use amnav_kernel::layout::NO_ACTION;
use amnav_kernel::rng::draw;

/// A small arena whose target a greedy agent reaches in a few hundred decisions, past one
/// circle and one box (`tests/worlds/near.toml`, which the Python tests read too).
pub(crate) fn near_world() -> World {
    World::parse(
        include_str!("../../tests/worlds/near.toml"),
        "tests/worlds/near.toml",
        "near",
    )
    .unwrap()
}

/// The parameters of the driven sessions: short episodes, so that both ends happen.
pub(crate) fn short_params() -> Params {
    Params {
        max_decisions: 700,
        ..Params::preset(Preset::Default)
    }
}

/// An agent of the test's: for an even `env`, a seeded random sequence, `H(seed, step, env)`;
/// for an odd one, away from a firing sensor, otherwise towards the target (by the
/// observation's RD), and one time in eight a random action.
fn action(obs: &[f32], seed: u32, step: u32, env: u32) -> u32 {
    let r = draw(seed, step, env);
    let (left, front, right, rd) = (obs[7] > 0.0, obs[8] > 0.0, obs[9] > 0.0, obs[4]);
    if env.is_multiple_of(2) || r.is_multiple_of(8) {
        (r >> 8) % 4
    } else if left || (front && !right) {
        1
    } else if right || rd > 0.3 {
        2
    } else if rd < -0.3 {
        1
    } else {
        0
    }
}

/// Appends every byte of what a call gave back to `log`.
fn record(log: &mut Vec<u8>, out: &Observations) {
    log.extend(out.values.iter().flat_map(|v| v.to_bits().to_le_bytes()));
    log.extend(out.rewards.iter().flat_map(|v| v.to_bits().to_le_bytes()));
    log.extend(out.terminated.iter().map(|&b| b as u8));
    log.extend(out.truncated.iter().map(|&b| b as u8));
    log.extend(out.done.iter().map(|&b| b as u8));
    log.extend(out.reached.iter().map(|&b| b as u8));
    for s in &out.signals {
        log.extend(s.as_array());
    }
}

/// Steps a session of `seeds.len()` environments `steps` times under the test's agent,
/// resetting each environment whose episode ended and, now and then, one in mid-episode;
/// every byte it saw, and the episodes that ended (terminated, truncated).
pub(crate) fn drive(
    backend: SessionBackend,
    worlds: Vec<World>,
    seeds: &[u32],
    steps: u32,
    retreat: bool,
) -> (Vec<u8>, usize, usize) {
    drive_with(backend, worlds, &short_params(), seeds, steps, retreat)
}

/// [`drive`] under `params`. In worlds of several robots a world's robots are reset together
/// (now and then in mid-episode, as a robot alone is).
pub(crate) fn drive_with(
    backend: SessionBackend,
    worlds: Vec<World>,
    params: &Params,
    seeds: &[u32],
    steps: u32,
    retreat: bool,
) -> (Vec<u8>, usize, usize) {
    let n = seeds.len();
    let mut session = Session::agent(worlds, params, seeds, retreat, backend).unwrap();
    let robots = session.robots();
    let mut log = Vec::new();
    let mut obs = session.reset(None, Some(seeds)).unwrap().values.clone();
    let (mut terminated, mut truncated) = (0, 0);
    for step in 0..steps {
        let actions: Vec<u32> = (0..n)
            .map(|i| {
                let o = &obs[i * OBSERVATION_SIZE..(i + 1) * OBSERVATION_SIZE];
                action(o, 7, step, i as u32)
            })
            .collect();
        let out = session.step(&actions).unwrap();
        record(&mut log, out);
        terminated += out.terminated.iter().filter(|&&t| t).count();
        truncated += out.truncated.iter().filter(|&&t| t).count();
        let mask: Vec<bool> = (0..n)
            .map(|i| {
                out.terminated[i]
                    || out.truncated[i]
                    || draw(9, step, (i / robots) as u32).is_multiple_of(1999)
            })
            .collect();
        obs = out.values.clone();
        if mask.iter().any(|&m| m) {
            let out = session.reset(Some(&mask), None).unwrap();
            record(&mut log, out);
            obs = out.values.clone();
        }
    }
    (log, terminated, truncated)
}

/// Steps a session of `seeds.len()` environments `steps` times under wheel speeds of the
/// agent's own, `denominator` levels past the slowest (a seeded random pair, or for odd
/// environments the greedy agent's action as its wheels' grid corners), the ended episodes
/// beginning again in the next step's call; every byte it saw, and the episodes that ended.
pub(crate) fn drive_wheels(
    backend: SessionBackend,
    worlds: Vec<World>,
    seeds: &[u32],
    steps: u32,
    denominator: u32,
) -> (Vec<u8>, usize, usize) {
    let n = seeds.len();
    let mut session = Session::agent(worlds, &short_params(), seeds, false, backend).unwrap();
    let robots = session.robots();
    let mut out = Observations::default();
    session.reset_into(None, None, &mut out.rows(n)).unwrap();
    let (mut log, mut terminated, mut truncated) = (Vec::new(), 0, 0);
    let mut reset = vec![false; n];
    for step in 0..steps {
        let grid: Vec<[u32; 2]> = (0..n)
            .map(|i| {
                let o = &out.values[i * OBSERVATION_SIZE..(i + 1) * OBSERVATION_SIZE];
                let r = draw(11, step, i as u32);
                if i % 2 == 0 {
                    [r % (denominator + 1), (r >> 16) % (denominator + 1)]
                } else {
                    // Action a's wheels: the left slow when bit 1 is set, the right when bit 0.
                    let a = action(o, 7, step, i as u32);
                    let level = |slow: bool| if slow { 0 } else { denominator };
                    [level(a & 2 != 0), level(a & 1 != 0)]
                }
            })
            .collect();
        session
            .step_wheels_into(&grid, denominator, Some(&reset), &mut out.rows(n))
            .unwrap();
        record(&mut log, &out);
        terminated += out.terminated.iter().filter(|&&t| t).count();
        truncated += out.truncated.iter().filter(|&&t| t).count();
        for (i, r) in reset.iter_mut().enumerate() {
            let world = (i / robots) as u32;
            *r = out.terminated[i] || out.truncated[i] || draw(9, step, world).is_multiple_of(1999);
        }
        // A world's robots are reset together.
        for g in 0..n / robots {
            let any = reset[g * robots..(g + 1) * robots].iter().any(|&r| r);
            reset[g * robots..(g + 1) * robots].fill(any);
        }
    }
    (log, terminated, truncated)
}

/// An agent's own wheel speeds: the episodes end, the observation shows the wheels given
/// (the greedy agent's corners are the four actions' speeds), and bad input is refused with
/// the field named.
#[test]
fn an_agent_drives_its_own_wheel_speeds() {
    let seeds: Vec<u32> = (0..24).collect();
    let (log, terminated, truncated) =
        drive_wheels(SessionBackend::Cpu, vec![near_world()], &seeds, 900, 4);
    assert!(terminated > 0 && truncated > 0, "{terminated} {truncated}");
    assert!(!log.is_empty());
    let params = short_params();
    let mut session = Session::agent(
        vec![near_world()],
        &params,
        &[1, 2],
        false,
        SessionBackend::Cpu,
    )
    .unwrap();
    let mut out = Observations::default();
    session
        .step_wheels_into(&[[4, 0], [2, 2]], 4, None, &mut out.rows(2))
        .unwrap();
    let (lo, hi) = params.wheel_range();
    assert_eq!(out.values[5..7], [hi as f32, lo as f32]);
    let mid = (lo + (hi - lo) / 2.0) as f32;
    assert_eq!(
        out.values[OBSERVATION_SIZE + 5..OBSERVATION_SIZE + 7],
        [mid, mid]
    );
    let err = |r: crate::Result<()>| r.err().map(|e| e.to_string()).unwrap_or_default();
    let bad = err(session.step_wheels_into(&[[5, 0], [0, 0]], 4, None, &mut out.rows(2)));
    assert!(bad.contains("actions") && bad.contains("[5, 0]"), "{bad}");
    let mut retreating =
        Session::agent(vec![near_world()], &params, &[1], true, SessionBackend::Cpu).unwrap();
    let bad = err(retreating.step_wheels_into(&[[0, 0]], 4, None, &mut out.rows(1)));
    assert!(bad.contains("retreat"), "{bad}");
}

#[test]
fn a_session_of_the_memory_gives_the_records_of_a_run() {
    let world = World::shipped("sparse6").unwrap();
    let params = Params {
        max_decisions: 3000,
        ..Params::preset(Preset::Default)
    };
    let batch = Batch::seeds(world, params, 0..40);
    let run = Cpu
        .run(&batch.compile().unwrap(), &RunOptions::default())
        .unwrap();
    let mut session = Session::memory(batch.clone(), SessionBackend::Cpu).unwrap();
    let mut calls = 0;
    while !session.advance(37).unwrap() {
        calls += 1;
    }
    assert!(calls > 100, "the batch took {calls} calls of 37 steps");
    let stepped = session.outcome().unwrap();
    assert_eq!(stepped.records, run.records);
    assert_eq!(
        crate::report::trials_csv(&batch, &stepped).unwrap(),
        crate::report::trials_csv(&batch, &run).unwrap()
    );
}

/// How a test resets the environments whose episodes ended at a step.
#[derive(Clone, Copy, PartialEq)]
enum Resets {
    OneByOne,
    OneByOneReversed,
    Together,
}

/// Environment `env`'s observations and rewards over `steps` steps of a session of `seeds`,
/// each ended episode reset after the step that ended it; and the episodes it ended.
fn episode_of(seeds: &[u32], env: usize, steps: u32, resets: Resets) -> (Vec<u32>, usize) {
    let n = seeds.len();
    let mut session = Session::agent(
        vec![near_world(), World::shipped("sparse6").unwrap()],
        &short_params(),
        seeds,
        false,
        SessionBackend::Cpu,
    )
    .unwrap();
    let mut seen = Vec::new();
    let mut ended_here = 0;
    let mut obs = session.reset(None, Some(seeds)).unwrap().values.clone();
    for step in 0..steps {
        // The agent's action depends on the environment's seed, not on its place.
        let actions: Vec<u32> = (0..n)
            .map(|i| {
                let o = &obs[i * OBSERVATION_SIZE..(i + 1) * OBSERVATION_SIZE];
                action(o, 7, step, seeds[i])
            })
            .collect();
        let out = session.step(&actions).unwrap();
        let o = &out.values[env * OBSERVATION_SIZE..(env + 1) * OBSERVATION_SIZE];
        seen.extend(o.iter().map(|v| v.to_bits()));
        seen.push(out.rewards[env].to_bits());
        let ended: Vec<usize> = (0..n)
            .filter(|&i| out.terminated[i] || out.truncated[i])
            .collect();
        ended_here += ended.contains(&env) as usize;
        obs = out.values.clone();
        if resets == Resets::Together {
            if !ended.is_empty() {
                let mask: Vec<bool> = (0..n).map(|i| ended.contains(&i)).collect();
                obs = session.reset(Some(&mask), None).unwrap().values.clone();
            }
            continue;
        }
        let mut order = ended;
        if resets == Resets::OneByOneReversed {
            order.reverse();
        }
        for i in order {
            let mut mask = vec![false; n];
            mask[i] = true;
            obs = session.reset(Some(&mask), None).unwrap().values.clone();
        }
    }
    (seen, ended_here)
}

#[test]
fn an_episode_is_the_same_in_any_number_of_environments_and_any_order_of_resets() {
    let steps = 2000;
    let (alone, ended) = episode_of(&[5], 0, steps, Resets::OneByOne);
    assert!(ended >= 2, "the episode of seed 5 ended {ended} times");
    let seven: Vec<u32> = vec![11, 3, 5, 8, 13, 2, 1];
    assert_eq!(episode_of(&seven, 2, steps, Resets::OneByOne).0, alone);
    assert_eq!(
        episode_of(&seven, 2, steps, Resets::OneByOneReversed).0,
        alone
    );
    assert_eq!(episode_of(&seven, 2, steps, Resets::Together).0, alone);
    let many: Vec<u32> = (0..4096).map(|i| (i * 7919 + 5) % 10007).collect();
    let at = many.iter().position(|&s| s == 5).unwrap();
    assert_ne!(at, 2);
    assert_eq!(episode_of(&many, at, steps, Resets::Together).0, alone);
}

#[test]
fn driven_sessions_end_episodes_both_ways() {
    let seeds: Vec<u32> = (0..64).collect();
    let worlds = vec![near_world(), World::shipped("dense12").unwrap()];
    let (_, terminated, truncated) = drive(SessionBackend::Cpu, worlds, &seeds, 1500, false);
    assert!(terminated > 20, "{terminated} episodes reached the target");
    assert!(truncated > 20, "{truncated} episodes ran out of decisions");
}

#[test]
fn bad_input_is_refused_with_the_field_named() {
    let mut s = Session::agent(
        vec![near_world()],
        &short_params(),
        &[1, 2, 3],
        false,
        SessionBackend::Cpu,
    )
    .unwrap();
    let err = |r: crate::Result<&Observations>| r.err().map(|e| e.to_string()).unwrap_or_default();
    assert!(err(s.step(&[0, 1])).contains("has 2 entries for 3 environments"));
    assert!(err(s.step(&[0, 4, 1])).contains("action 4 of environment 1 is not one of 0, 1, 2, 3"));
    assert!(err(s.reset(Some(&[true]), None)).contains("reset_mask"));
    assert!(err(s.reset(None, Some(&[1]))).contains("has 1 seeds for 3 environments"));
    assert!(s.step(&[0, NO_ACTION, 3]).is_ok());
    assert!(s.advance(5).is_err());
    let none = Session::agent(vec![], &short_params(), &[1], false, SessionBackend::Cpu);
    assert!(none.err().unwrap().to_string().contains("world"));
}

#[test]
fn a_step_that_resets_is_a_reset_then_a_step() {
    // Gymnasium's next-step autoreset in one call gives the bytes of the two calls.
    let seeds: Vec<u32> = (0..24).collect();
    let open = || {
        Session::agent(
            vec![near_world()],
            &short_params(),
            &seeds,
            false,
            SessionBackend::Cpu,
        )
        .unwrap()
    };
    let (mut one, mut two) = (open(), open());
    let mut ended = vec![false; seeds.len()];
    let mut resets = 0;
    for step in 0..1500u32 {
        let actions: Vec<u32> = (0..seeds.len() as u32)
            .map(|i| draw(3, step, i) % 4)
            .collect();
        let mut log_one = Vec::new();
        record(&mut log_one, one.step_resetting(&actions, &ended).unwrap());
        two.reset(Some(&ended), None).unwrap();
        let waiting: Vec<u32> = (0..actions.len())
            .map(|i| if ended[i] { NO_ACTION } else { actions[i] })
            .collect();
        let mut log_two = Vec::new();
        record(&mut log_two, two.step(&waiting).unwrap());
        assert_eq!(log_one, log_two, "step {step}");
        resets += ended.iter().filter(|&&e| e).count();
        let out = one.observations();
        ended = (0..seeds.len())
            .map(|i| out.terminated[i] || out.truncated[i])
            .collect();
    }
    assert!(resets > 10, "{resets} resets");
}

#[test]
fn the_rotational_difference_is_in_minus_pi_to_pi() {
    use amnav_kernel::fixed::{turn_to_radians_signed, HALF_TURN};
    assert_eq!(turn_to_radians_signed(HALF_TURN), std::f64::consts::PI);
    assert_eq!(turn_to_radians_signed(0), 0.0);
    assert!(turn_to_radians_signed(HALF_TURN + 1) > -std::f64::consts::PI);
    assert!(turn_to_radians_signed(u32::MAX) < 0.0);
}

/// The session's parameters for worlds of several robots: `shared` memories or own, arrived
/// robots leaving or staying.
pub(crate) fn robot_params(shared: bool, leave: bool) -> Params {
    Params {
        shared_memory: shared,
        arrived_leave: leave,
        ..short_params()
    }
}

#[test]
fn a_session_of_robots_under_the_memory_gives_the_records_of_a_run() {
    let world = super::robots::open().with_robots(4).unwrap();
    for shared in [false, true] {
        let params = Params {
            trials: 2,
            max_decisions: 1500,
            ..robot_params(shared, false)
        };
        let batch = Batch::seeds(world.clone(), params, 0..12);
        assert_eq!(batch.jobs.len(), 48);
        let run = Cpu
            .run(&batch.compile().unwrap(), &RunOptions::default())
            .unwrap();
        let mut session = Session::memory(batch, SessionBackend::Cpu).unwrap();
        assert_eq!(session.robots(), 4);
        let mut calls = 0;
        while !session.advance(41).unwrap() {
            calls += 1;
        }
        assert!(calls > 10, "the batch took {calls} calls of 41 steps");
        let stepped = session.outcome().unwrap();
        assert_eq!(stepped.records, run.records, "shared memory: {shared}");
        assert!(run.records.iter().any(|r| r.contacts > 0));
    }
}

/// A batch is its backend's stepper run to the end, a run of worlds of one number of robots at
/// a time: worlds of two robots and of one, interleaved, each give the records and traces they
/// give alone.
#[test]
fn a_batch_of_worlds_of_mixed_robots_runs_each_as_alone() {
    let worlds = vec![super::robots::corridor(), near_world()];
    let job = |world, seed| amnav_engine::batch::Job {
        robot: 0,
        world,
        params: 0,
        seed,
    };
    let order = [(0, 3), (1, 4), (1, 5), (0, 6), (1, 7), (0, 8)];
    let mixed = Batch {
        worlds: worlds.clone(),
        params: vec![short_params()],
        jobs: Batch::robot_jobs(&worlds, order.map(|(w, s)| job(w, s))),
    };
    assert_eq!(mixed.jobs.len(), 9);
    let traced = RunOptions {
        trace: (0..9).collect(),
        ..RunOptions::default()
    };
    let together = Cpu.run(&mixed.compile().unwrap(), &traced).unwrap();
    let mut at = 0;
    for (w, seed) in order {
        let alone = Batch {
            worlds: vec![worlds[w].clone()],
            params: vec![short_params()],
            jobs: Batch::robot_jobs(&worlds[w..=w], [job(0, seed)]),
        };
        let robots = alone.jobs.len();
        let trace = RunOptions {
            trace: (0..robots).collect(),
            ..RunOptions::default()
        };
        let run = Cpu.run(&alone.compile().unwrap(), &trace).unwrap();
        for r in 0..robots {
            assert_eq!(
                together.instance(at + r),
                run.instance(r),
                "world {w} seed {seed}"
            );
            assert_eq!(together.traces[&(at + r)], run.traces[&r]);
        }
        at += robots;
    }
    assert_eq!(at, 9);
    assert!(together.traces.values().all(|t| !t.is_empty()));
}

/// Steps copies of `world`'s two robots from `seeds` (one per copy), each robot driven by the
/// test's agent, a copy reset when its episode ends; checks the ends of every step and gives
/// copy `watch`'s rows (each step's observations and rewards), the steps a done robot waited
/// for its world and the robots' contacts.
fn pair_rows(world: &World, seeds: &[u32], watch: usize, steps: u32) -> (Vec<u32>, usize, usize) {
    let world = world.clone();
    let rows: Vec<u32> = seeds.iter().flat_map(|&s| [s, s]).collect();
    let mut session = Session::agent(
        vec![world],
        &robot_params(false, false),
        &rows,
        false,
        SessionBackend::Cpu,
    )
    .unwrap();
    assert_eq!((session.robots(), session.len()), (2, 2 * seeds.len()));
    let mut seen = Vec::new();
    let (mut waited, mut contacts) = (0, 0);
    let mut obs = session.reset(None, Some(&rows)).unwrap().values.clone();
    let mut before = session.observations().clone();
    for step in 0..steps {
        let actions: Vec<u32> = (0..rows.len())
            .map(|i| {
                let o = &obs[i * OBSERVATION_SIZE..(i + 1) * OBSERVATION_SIZE];
                action(o, seeds[i / 2], step, (2 * (i % 2) + 1) as u32)
            })
            .collect();
        let out = session.step(&actions).unwrap().clone();
        for (g, pair) in out.done.chunks(2).enumerate() {
            let (a, b) = (2 * g, 2 * g + 1);
            let ended = [a, b].map(|i| out.terminated[i] || out.truncated[i]);
            // A world's episode ends for both its robots at once, when both are done.
            assert_eq!(ended[0], ended[1], "step {step}, world {g}");
            if ended[0] {
                assert!(pair[0] && pair[1]);
                assert!(!(before.done[a] && before.done[b]));
            }
            for i in [a, b] {
                assert_eq!(out.terminated[i], ended[0] && out.reached[i]);
                contacts += out.signals[i].contact as usize;
                // A robot done before its world waits: its observation stays, its reward is 0.
                if before.done[i] && !ended[0] {
                    waited += 1;
                    let o = i * OBSERVATION_SIZE..(i + 1) * OBSERVATION_SIZE;
                    assert_eq!(out.values[o.clone()], before.values[o]);
                    assert_eq!(out.rewards[i], 0.0);
                }
            }
        }
        let o = &out.values[2 * watch * OBSERVATION_SIZE..(2 * watch + 2) * OBSERVATION_SIZE];
        seen.extend(o.iter().map(|v| v.to_bits()));
        seen.extend([
            out.rewards[2 * watch].to_bits(),
            out.rewards[2 * watch + 1].to_bits(),
        ]);
        obs = out.values.clone();
        let mask: Vec<bool> = (0..rows.len())
            .map(|i| out.terminated[i] || out.truncated[i])
            .collect();
        before = out;
        if mask.iter().any(|&m| m) {
            obs = session.reset(Some(&mask), None).unwrap().values.clone();
            before = session.observations().clone();
        }
    }
    (seen, waited, contacts)
}

#[test]
fn a_world_of_robots_ends_its_episode_when_all_its_robots_are_done() {
    let near = near_world().with_robots(2).unwrap();
    let (alone, waited, _) = pair_rows(&near, &[5], 0, 2500);
    assert!(waited > 10, "robots waited for their world {waited} times");
    // Copy 2 of five, with the same seed, gives the same rows.
    let (among, _, _) = pair_rows(&near, &[8, 1, 5, 13, 2], 2, 2500);
    assert_eq!(among, alone);
    // Head-on in the corridor, the robots meet.
    let (_, _, contacts) = pair_rows(&super::robots::corridor(), &[5, 6], 0, 800);
    assert!(contacts > 2, "the corridor's robots met {contacts} times");
}

#[test]
fn robots_in_a_session_are_refused_with_the_field_named() {
    let err = |worlds: Vec<World>, seeds: &[u32]| {
        Session::agent(worlds, &short_params(), seeds, false, SessionBackend::Cpu)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default()
    };
    let corridor = super::robots::corridor();
    let parted = err(vec![corridor.clone()], &[1, 2, 3]);
    assert!(
        parted.contains("num_envs") && parted.contains("whole worlds of 2 robots"),
        "{parted}"
    );
    let mixed = err(vec![corridor.clone(), near_world()], &[1, 2]);
    assert!(
        mixed.contains("world 1 (`near`) holds 1 robots and world 0 2"),
        "{mixed}"
    );
    let mut s = Session::agent(
        vec![corridor],
        &short_params(),
        &[1, 1, 2, 2],
        false,
        SessionBackend::Cpu,
    )
    .unwrap();
    // The memory's session of a batch whose worlds hold different numbers of robots.
    let mixed = Batch {
        worlds: vec![super::robots::corridor(), near_world()],
        params: vec![short_params()],
        jobs: Batch::robot_jobs(
            &[super::robots::corridor(), near_world()],
            [0, 1].map(|world| amnav_engine::batch::Job {
                robot: 0,
                world,
                params: 0,
                seed: 3,
            }),
        ),
    };
    let refused = Session::memory(mixed, SessionBackend::Cpu)
        .err()
        .unwrap()
        .to_string();
    assert!(
        refused.contains("`near` holds 1 robots and the batch's first world 2"),
        "{refused}"
    );
    let half = s
        .reset(Some(&[false, false, true, false]), None)
        .err()
        .unwrap()
        .to_string();
    assert!(
        half.contains("reset_mask") && half.contains("environments 2 to 3"),
        "{half}"
    );
}
