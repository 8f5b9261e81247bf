//! Guards the GPU path: its records (and traces) are byte-identical to the CPU path's for every
//! shipped world and preset, for random parameters, and when a batch is split into several
//! chunks and short dispatches. Every test runs once through Vulkan and once through OpenGL
//! (`tests::gpu::vulkan::NAME`, `tests::gpu::gl::NAME`): two compiler chains, naga's SPIR-V
//! and naga's GLSL, must give the same bits. Without an adapter for an API these tests say
//! they were skipped; with AMNAV_REQUIRE_GPU=1 (as in CI) they fail instead.

use super::{run_cpu, run_gpu, Setup};
use amnav_engine::batch::{Batch, HeatGrids, Job};
use amnav_engine::gpu::{Gpu, GpuApi};
use amnav_engine::model::params::{Init, MemoryRule, Params, Preset, Reveal, Tie};
use amnav_engine::model::world::{embedded, EMBEDDED_WORLDS};
use amnav_engine::progress::Progress;
use proptest::prelude::*;
use std::cell::Cell;
use std::sync::OnceLock;

thread_local! {
    /// The API the running test reaches the GPU through.
    static API: Cell<GpuApi> = const { Cell::new(GpuApi::Vulkan) };
}

/// The adapter of the running test's API, opened once per API for all tests.
fn gpu() -> Option<&'static Gpu> {
    static VULKAN: OnceLock<Option<Gpu>> = OnceLock::new();
    static GL: OnceLock<Option<Gpu>> = OnceLock::new();
    let api = API.with(Cell::get);
    let cell = if api == GpuApi::Gl { &GL } else { &VULKAN };
    let gpu = cell
        .get_or_init(|| Gpu::open_api(api).expect("the GPU opens"))
        .as_ref();
    if gpu.is_none() {
        if std::env::var("AMNAV_REQUIRE_GPU").as_deref() == Ok("1") {
            panic!(
                "AMNAV_REQUIRE_GPU=1 but no {} adapter was found",
                api.name()
            );
        }
        eprintln!("skipped: no {} adapter", api.name());
    }
    gpu
}

/// Runs `test` with its GPU reached through `api`. The OpenGL tests run one at a time: wgpu's
/// GL backend serialises every call on one context behind a lock that gives up after 6 s, so
/// a test waiting behind another's long dispatch on a busy machine would fail for nothing.
fn on(api: GpuApi, test: fn()) {
    static GL_TURN: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _turn = (api == GpuApi::Gl).then(|| GL_TURN.lock().unwrap_or_else(|e| e.into_inner()));
    API.with(|a| a.set(api));
    test();
}

/// Each test below, once per API: `vulkan::NAME` and `gl::NAME`.
macro_rules! on_each_api {
    ($($name:ident),* $(,)?) => {
        mod vulkan {
            $( #[test] fn $name() { super::on(amnav_engine::gpu::GpuApi::Vulkan, super::$name) } )*
        }
        mod gl {
            $( #[test] fn $name() { super::on(amnav_engine::gpu::GpuApi::Gl, super::$name) } )*
        }
    };
}

on_each_api!(
    a_schedule_of_settings_agrees,
    heat_maps_agree,
    swarm_samples_agree,
    every_world_and_preset_agrees,
    several_chunks_and_short_dispatches_agree,
    the_heat_map_matches_its_golden_picture,
    many_worlds_in_one_chunk_agree,
    a_large_world_beside_many_small_ones_agrees,
    a_curriculum_across_worlds_agrees,
    reading_noise_and_dropout_agree,
    random_parameters_agree,
    sessions_under_an_agent_agree,
    sessions_of_robots_agree,
    a_session_of_the_memory_agrees,
    a_sessions_step_reads_its_sights_alone,
    sessions_of_wheel_speeds_agree,
    moving_worlds_agree,
    a_thousand_worlds_of_traffic_agree,
    movers_are_placed_as_by_hand,
    the_crossing_trace_agrees,
    robots_agree,
    a_thousand_worlds_of_robots_agree,
    the_head_on_trace_agrees,
);

/// Worlds of 2, 4, 8 and 16 robots (the most), movers among them, under every preset, own and
/// shared memories, staying and leaving, with noise; traced; then in chunks of 20 instances
/// and dispatches of 3 steps, so that a world's lockstep is taken up again from its states.
fn robots_agree() {
    let batch = super::robots::robot_batch(2);
    let traced = [0, 1, 30, 31, 200, 201, 215];
    assert!(batch.jobs.len() > 215);
    agree(&batch, &traced, Setup::default());
    let short = Setup {
        max_chunk: Some(20),
        steps_per_dispatch: Some(3),
        keep_states: true,
        ..Setup::default()
    };
    let mut few = super::robots::robot_batch(1);
    few.jobs.retain(|j| j.params >= 3);
    agree(&few, &[0, 5], short);
}

/// 1,000 worlds of the swarm family, 2 robots each (and 8 in the first 100), in one batch.
fn a_thousand_worlds_of_robots_agree() {
    let family = amnav_engine::model::family::Family::parse(
        include_str!("../../worlds/families/swarm.toml"),
        "worlds/families/swarm.toml",
    )
    .unwrap();
    let draw =
        |robots: u32, range: std::ops::Range<u32>| -> Vec<amnav_engine::model::world::World> {
            let f = family.clone().with_robots(robots).unwrap();
            f.worlds(range, &|| {})
                .unwrap()
                .into_iter()
                .map(|g| g.world)
                .collect()
        };
    let mut worlds = draw(8, 0..100);
    worlds.extend(draw(2, 100..1000));
    assert_eq!(worlds.len(), 1000);
    let params = vec![Params {
        trials: 2,
        max_decisions: 400,
        shared_memory: true,
        ..Params::default()
    }];
    let batch = Batch::grid(worlds, params, 1);
    assert_eq!(batch.jobs.len(), 100 * 8 + 900 * 2);
    agree(&batch, &[0, 7, 801, 2599], Setup::default());
}

/// Two robots head-on in a corridor: the traces both paths give are the same.
fn the_head_on_trace_agrees() {
    agree(
        &super::robots::corridor_batch(2),
        &[0, 1, 2, 3],
        Setup::default(),
    );
}

/// The robot of crossing meets the mover, is punished and retreats
/// (src/tests/movers.rs): the same trace, decision for decision, on the GPU.
fn the_crossing_trace_agrees() {
    agree(&super::movers::crossing_batch(), &[0], Setup::default());
}

/// Every shape kind moving, in both path modes and from several phases, and crossing: under
/// every preset and under noise and dropout, traced; then in chunks of 7 and dispatches of 3
/// steps, so that a mover's place is taken up again from the state alone.
fn moving_worlds_agree() {
    let movers = amnav_engine::model::world::World::parse(
        include_str!("../../tests/worlds/movers.toml"),
        "tests/worlds/movers.toml",
        "movers",
    )
    .unwrap();
    let worlds = vec![movers, embedded("crossing").unwrap()];
    let mut params: Vec<Params> = Preset::ALL
        .iter()
        .map(|&p| Params {
            trials: 3,
            max_decisions: 6000,
            ..Params::preset(p)
        })
        .collect();
    params.push(Params {
        noise: 0.03,
        dropout: 0.1,
        trials: 2,
        max_decisions: 6000,
        ..Params::default()
    });
    let batch = Batch::grid(worlds.clone(), params, 8);
    agree(&batch, &[0, 5, 17, 40], Setup::default());
    let short = Setup {
        max_chunk: Some(7),
        steps_per_dispatch: Some(3),
        ..Setup::default()
    };
    let params = vec![Params {
        trials: 2,
        max_decisions: 1500,
        ..Params::default()
    }];
    agree(&Batch::grid(worlds, params, 6), &[1, 8], short);
}

/// 1,000 worlds of the shipped family `traffic` in one batch: many worlds' movers read from
/// the tables.
fn a_thousand_worlds_of_traffic_agree() {
    let family = amnav_engine::model::family::Family::parse(
        include_str!("../../worlds/families/traffic.toml"),
        "worlds/families/traffic.toml",
    )
    .unwrap();
    let worlds: Vec<_> = family
        .worlds(0..1000, &|| {})
        .unwrap()
        .into_iter()
        .map(|g| g.world)
        .collect();
    assert!(worlds.iter().all(|w| (2..=4).contains(&w.movers.len())));
    let params = vec![Params {
        trials: 2,
        max_decisions: 1500,
        ..Params::default()
    }];
    agree(&Batch::grid(worlds, params, 1), &[0, 999], Setup::default());
}

/// The GPU places the probe's movers where the hand puts them (src/tests/movers.rs).
fn movers_are_placed_as_by_hand() {
    use amnav_engine::session::SessionBackend;
    let Some(gpu) = gpu() else { return };
    let seen = super::movers::probe(SessionBackend::Gpu(gpu.into()));
    assert_eq!(seen.len(), 22);
    for (m, t, offset) in seen {
        assert_eq!(
            offset,
            super::movers::by_hand(m, t),
            "motion {m} at decision {t}"
        );
    }
}

/// Under the test's agent, with resets after every end and in mid-episode, the CPU and GPU
/// sessions give the same bytes at every step: in one world (uniforms) and in several (tables),
/// with and without the retreat.
fn sessions_under_an_agent_agree() {
    use super::session::{drive, near_world};
    use amnav_engine::session::SessionBackend;
    let Some(gpu) = gpu() else { return };
    let seeds: Vec<u32> = (0..80).map(|i| i * 3 + 1).collect();
    let dense = embedded("dense12").unwrap();
    for (worlds, retreat) in [
        (vec![near_world()], false),
        (vec![near_world(), dense.clone()], false),
        (vec![dense, near_world()], true),
        (vec![embedded("crossing").unwrap(), near_world()], true),
    ] {
        let cpu = drive(SessionBackend::Cpu, worlds.clone(), &seeds, 900, retreat);
        let on_gpu = drive(
            SessionBackend::Gpu(gpu.into()),
            worlds,
            &seeds,
            900,
            retreat,
        );
        assert!(cpu.1 + cpu.2 > 10, "episodes ended: {:?}", (cpu.1, cpu.2));
        assert_eq!((cpu.1, cpu.2), (on_gpu.1, on_gpu.2));
        if let Some(at) = cpu.0.iter().zip(&on_gpu.0).position(|(a, b)| a != b) {
            panic!("the sessions differ at byte {at} of {}", cpu.0.len());
        }
        assert_eq!(cpu.0.len(), on_gpu.0.len());
    }
}

/// The built-in controller stepped 29 steps at a time on the GPU gives the CPU run's records.
/// Under the test's agent, sessions of worlds of 2, 8 and 16 robots (the most), own and shared
/// memories, staying and leaving, one world and several (movers among them), give the same
/// bytes on the CPU and the GPU at every step.
fn sessions_of_robots_agree() {
    use super::robots::{corridor, open};
    use super::session::{drive_with, robot_params};
    use amnav_engine::session::SessionBackend;
    let Some(gpu) = gpu() else { return };
    let seeds: Vec<u32> = (0..96).map(|i| i * 5 + 2).collect();
    use amnav_engine::model::world::World;
    use amnav_kernel::layout::MAX_ROBOTS;
    let robots = |w: &World, r| w.with_robots(r).unwrap();
    let crossing = embedded("crossing").unwrap();
    for (worlds, params, retreat) in [
        (vec![corridor()], robot_params(false, false), false),
        (
            vec![robots(&open(), 8), robots(&crossing, 8)],
            robot_params(true, false),
            true,
        ),
        (
            vec![robots(&open(), MAX_ROBOTS), robots(&crossing, MAX_ROBOTS)],
            robot_params(false, true),
            false,
        ),
    ] {
        let cpu = drive_with(
            SessionBackend::Cpu,
            worlds.clone(),
            &params,
            &seeds,
            700,
            retreat,
        );
        let on_gpu = drive_with(
            SessionBackend::Gpu(gpu.into()),
            worlds,
            &params,
            &seeds,
            700,
            retreat,
        );
        assert!(cpu.1 + cpu.2 > 10, "episodes ended: {:?}", (cpu.1, cpu.2));
        assert_eq!((cpu.1, cpu.2), (on_gpu.1, on_gpu.2));
        if let Some(at) = cpu.0.iter().zip(&on_gpu.0).position(|(a, b)| a != b) {
            panic!(
                "the sessions of robots differ at byte {at} of {}",
                cpu.0.len()
            );
        }
        assert_eq!(cpu.0.len(), on_gpu.0.len());
    }
}

fn a_session_of_the_memory_agrees() {
    use amnav_engine::session::{Session, SessionBackend};
    let Some(gpu) = gpu() else { return };
    let params = Params {
        max_decisions: 2500,
        ..Params::preset(Preset::Default)
    };
    let batch = Batch::seeds(embedded("dense12").unwrap(), params, 0..50);
    let cpu = run_cpu(
        &batch.compile().unwrap(),
        &[],
        &Progress::silent(),
        Setup::default(),
    );
    let mut session = Session::memory(batch, SessionBackend::Gpu(gpu.into())).unwrap();
    while !session.advance(29).unwrap() {}
    assert_eq!(session.outcome().unwrap().records, cpu.records);
}

/// Under an agent's own wheel speeds, graded (5 levels a wheel) and fine (1,025), the CPU
/// and GPU sessions give the same bytes at every step: in one world, in several, and in a
/// world of 4 robots.
fn sessions_of_wheel_speeds_agree() {
    use super::robots::open;
    use super::session::{drive_wheels, near_world};
    use amnav_engine::session::SessionBackend;
    let Some(gpu) = gpu() else { return };
    let seeds: Vec<u32> = (0..32).map(|i| i * 7 + 3).collect();
    let dense = embedded("dense12").unwrap();
    for (worlds, denominator) in [
        (vec![near_world()], 4),
        (vec![near_world(), dense], 1024),
        (vec![open().with_robots(4).unwrap()], 4),
    ] {
        let cpu = drive_wheels(
            SessionBackend::Cpu,
            worlds.clone(),
            &seeds,
            900,
            denominator,
        );
        let backend = SessionBackend::Gpu(gpu.into());
        let on_gpu = drive_wheels(backend, worlds, &seeds, 900, denominator);
        assert!(cpu.1 + cpu.2 > 5, "episodes ended: {:?}", (cpu.1, cpu.2));
        assert_eq!((cpu.1, cpu.2), (on_gpu.1, on_gpu.2));
        if let Some(at) = cpu.0.iter().zip(&on_gpu.0).position(|(a, b)| a != b) {
            panic!("the sessions differ at byte {at} of {}", cpu.0.len());
        }
        assert_eq!(cpu.0.len(), on_gpu.0.len());
    }
}

/// An agent's step makes no buffer on the device and reads back 64 bytes an environment (its
/// sight), whatever the robots of a world; the whole states only when asked for.
fn a_sessions_step_reads_its_sights_alone() {
    use super::robots::open;
    use super::session::short_params;
    use amnav_engine::session::{Session, SessionBackend};
    if gpu().is_none() {
        return;
    }
    // An adapter of its own: the other tests make buffers on the shared one meanwhile.
    let api = API.with(Cell::get);
    let gpu = std::sync::Arc::new(Gpu::open_api(api).unwrap().unwrap());
    let seeds: Vec<u32> = (0..64).collect();
    for worlds in [
        vec![embedded("dense12").unwrap()],
        vec![open().with_robots(4).unwrap()],
    ] {
        let backend = SessionBackend::Gpu(gpu.clone().into());
        let mut session = Session::agent(worlds, &short_params(), &seeds, true, backend).unwrap();
        let (made, read) = (gpu.buffers_made(), session.bytes_read());
        let mut reset = vec![false; seeds.len()];
        for step in 0..40u32 {
            let actions: Vec<u32> = (0..64)
                .map(|i| amnav_kernel::rng::draw(5, step, i) % 4)
                .collect();
            let out = session.step_resetting(&actions, &reset).unwrap();
            for (i, r) in reset.iter_mut().enumerate() {
                *r = out.terminated[i] || out.truncated[i];
            }
        }
        assert_eq!(gpu.buffers_made(), made, "the steps made buffers");
        assert_eq!(session.bytes_read() - read, 40 * 64 * 64);
        let states = session.states().unwrap();
        assert_eq!(states.len(), 64);
        assert_eq!(session.bytes_read() - read, 40 * 64 * 64 + 64 * 728);
    }
}

/// Runs `batch` on both paths and asserts identical records, traces and heat maps.
fn agree(batch: &Batch, trace: &[usize], split: Setup) {
    let Some(gpu) = gpu() else { return };
    let compiled = batch.compile().unwrap();
    let cpu = run_cpu(&compiled, trace, &Progress::silent(), split);
    let out = run_gpu(gpu, &compiled, trace, split).unwrap();
    for (i, (a, b)) in cpu
        .records
        .chunks(cpu.stride)
        .zip(out.records.chunks(out.stride))
        .enumerate()
    {
        assert_eq!(a, b, "instance {i}: {:?}", batch.jobs[i]);
    }
    assert_eq!(
        bytemuck::cast_slice::<_, u8>(&cpu.records),
        bytemuck::cast_slice::<_, u8>(&out.records)
    );
    for i in trace {
        assert_eq!(cpu.traces[i], out.traces[i], "trace of instance {i}");
    }
    assert!(cpu.states == out.states, "the final states differ");
    assert!(cpu.heat == out.heat, "the heat maps differ");
    if let Some(HeatGrids {
        heat: h, contact, ..
    }) = split.heat
    {
        let sum = |c: &[u32]| c.iter().map(|&c| c as u64).sum::<u64>();
        let moves =
            |r: &amnav_kernel::layout::TrialRecord| (r.decisions - r.counts.collisions) as u64;
        assert_eq!(
            sum(&cpu.heat[..h.len()]),
            cpu.records.iter().map(moves).sum::<u64>(),
            "one count per applied move"
        );
        if let Some(c) = contact {
            let swarm = split.heat.and_then(|g| g.swarm).map_or(0, |s| s.len());
            assert_eq!(cpu.heat.len(), h.len() + c.len() + swarm);
            // The last trial's moves of the first seeds.
            let shown: u64 = batch
                .jobs
                .iter()
                .enumerate()
                .filter(|(_, j)| j.seed.wrapping_sub(c.first_seed) < c.count)
                .map(|(i, _)| moves(&cpu.records[i * cpu.stride + cpu.stride - 1]))
                .sum();
            assert_eq!(
                sum(&cpu.heat[h.len()..h.len() + c.len()]),
                shown,
                "the contact sheet's moves"
            );
        }
    }
}

fn a_schedule_of_settings_agrees() {
    // Trials 1-2 at the defaults, trial 3 with a longer retreat, trial 4 with a shorter one:
    // each run goes on from the states the one before ended with, on both paths.
    let Some(gpu) = gpu() else { return };
    let keep = Setup {
        keep_states: true,
        ..Setup::default()
    };
    let mut cpu_states: Option<Vec<amnav_kernel::layout::State>> = None;
    let mut gpu_states: Option<Vec<amnav_kernel::layout::State>> = None;
    for (trials, retreat) in [(2, 0.2), (3, 0.4), (4, 0.1)] {
        let params = Params {
            trials,
            retreat_distance: retreat,
            max_decisions: 3000,
            ..Params::default()
        };
        let batch = batch_of(&["sparse6", "dense12"], vec![params], 24);
        let mut compiled = batch.compile().unwrap();
        if let Some(s) = &cpu_states {
            compiled.resume(s);
        }
        let cpu = run_cpu(&compiled, &[0, 30], &Progress::silent(), keep);
        if let Some(s) = &gpu_states {
            compiled.resume(s);
        }
        let out = run_gpu(gpu, &compiled, &[0, 30], keep).unwrap();
        assert_eq!(cpu.records, out.records, "{trials} trials");
        assert_eq!(cpu.traces, out.traces, "{trials} trials");
        assert!(
            cpu.states == out.states,
            "the final states after {trials} trials"
        );
        let last = trials as usize - 1;
        assert!(cpu
            .records
            .iter()
            .skip(last)
            .step_by(cpu.stride)
            .all(|r| r.outcome != 0));
        cpu_states = Some(cpu.states);
        gpu_states = Some(out.states);
    }
}

fn heat_maps_agree() {
    // Two chunks, so that both add into one grid.
    for world in ["sparse6", "rooms"] {
        let params = Params {
            trials: 2,
            max_decisions: 3000,
            ..Params::default()
        };
        let batch = batch_of(&[world], vec![params], 40);
        let header = batch.worlds[0].header;
        let heat = amnav_engine::batch::HeatSpec::new(&header, 300, 2);
        let contact = amnav_engine::batch::ContactSpec::new(&header, 3, 9, 300);
        agree(
            &batch,
            &[],
            Setup {
                max_chunk: Some(25),
                heat: Some(HeatGrids {
                    heat,
                    contact: Some(contact),
                    swarm: None,
                }),
                ..Setup::default()
            },
        );
    }
}

fn swarm_samples_agree() {
    // The first 30 seeds of 40 sampled every few decisions, over two chunks and short
    // dispatches, with the heat map and the contact sheet before them in the buffer.
    let params = Params {
        trials: 3,
        max_decisions: 2500,
        ..Params::default()
    };
    let batch = batch_of(&["sparse6"], vec![params], 40);
    let header = batch.worlds[0].header;
    let swarm = amnav_engine::batch::SwarmSpec::new(0, 30, 3, 2500);
    assert_eq!((swarm.every, swarm.frames), (13, 193));
    let grids = HeatGrids {
        heat: amnav_engine::batch::HeatSpec::new(&header, 200, 3),
        contact: Some(amnav_engine::batch::ContactSpec::new(&header, 0, 4, 200)),
        swarm: Some(swarm),
    };
    let setup = Setup {
        max_chunk: Some(25),
        steps_per_dispatch: Some(700),
        heat: Some(grids),
        ..Setup::default()
    };
    agree(&batch, &[0], setup);
    let cpu = run_cpu(&batch.compile().unwrap(), &[0], &Progress::silent(), setup);
    let samples = &cpu.heat[grids.counted()..];
    assert_eq!(samples.len(), 30 * 3 * 193 * 4);
    // Every trial's first sample is written, at the start; an instance of the 10 beyond the
    // swarm wrote none (the buffer ends with the 30th).
    for k in 0..30 {
        for t in 0..3 {
            let at = swarm.index(k, t, 0);
            assert_eq!(samples[at + 3], 1, "instance {k}, trial {t}");
            assert_eq!(
                samples[at + 2],
                0,
                "no punishment before the first decision"
            );
        }
    }
    let written = samples.chunks(4).filter(|s| s[3] == 1).count();
    let decisions: u32 = cpu.records[..30 * 3].iter().map(|r| r.decisions).sum();
    assert_eq!(
        written as u32,
        (0..30 * 3)
            .map(|i| cpu.records[i].decisions.div_ceil(13))
            .sum::<u32>()
    );
    assert!(decisions > 0);
}

fn batch_of(worlds: &[&str], params: Vec<Params>, seeds: u32) -> Batch {
    Batch::grid(
        worlds.iter().map(|w| embedded(w).unwrap()).collect(),
        params,
        seeds,
    )
}

fn every_world_and_preset_agrees() {
    let names: Vec<&str> = EMBEDDED_WORLDS.iter().map(|(n, _)| *n).collect();
    let params: Vec<Params> = Preset::ALL
        .iter()
        .map(|&p| Params {
            trials: 2,
            max_decisions: 4000,
            ..Params::preset(p)
        })
        .collect();
    agree(&batch_of(&names, params, 6), &[0, 9, 20], Setup::default());
}

fn several_chunks_and_short_dispatches_agree() {
    // Mixed worlds (each chunk holds one), chunks of 7 instances and 3 steps per dispatch, and
    // a dense 48-obstacle world with 15 rays a cone, whose long trials stress the loop budget.
    let mut batch = batch_of(
        &["sparse6", "rooms", "trap"],
        vec![Params {
            trials: 2,
            max_decisions: 1500,
            ..Params::default()
        }],
        5,
    );
    batch.worlds.push(crate::bench::generated_world(48));
    batch.params.push(Params {
        rays: 15,
        cone: 90.0,
        trials: 1,
        max_decisions: 2500,
        ..Params::default()
    });
    for seed in 0..4 {
        batch.jobs.push(Job {
            robot: 0,
            world: 3,
            params: 1,
            seed,
        });
    }
    // Interleave the worlds, so chunks gather their instances from across the batch.
    batch.jobs.sort_by_key(|j| (j.seed, j.world));
    agree(
        &batch,
        &[1, 17],
        Setup {
            max_chunk: Some(7),
            steps_per_dispatch: Some(40),
            ..Setup::default()
        },
    );
    agree(&batch, &[], Setup::default());
}

fn arbitrary_params() -> impl Strategy<Value = Params> {
    (
        (
            0.05f64..0.3,
            0.1f64..0.6,
            -0.5f64..0.8,
            -0.5f64..0.8,
            0.005f64..0.1,
        ),
        (
            0.1f64..1.0,
            5.0f64..120.0,
            1u32..9,
            0.0f64..1.0,
            0.0f64..1.0,
        ),
        (
            any::<bool>(),
            0.0f64..1.0,
            -0.5f64..0.5,
            0u32..500,
            0.0f64..0.6,
        ),
        (0u32..5, any::<bool>(), 0u32..4, 0u32..3, 0u32..3),
        (any::<bool>(), 200u32..1500, 1u32..4),
    )
        .prop_map(|(a, b, c, d, e)| {
            let (radius, wheel_base, v_high, v_low, dt) = a;
            let (sensor_range, cone, rays, punish_share, target_share) = b;
            let (obstacle_priority, k_dir, eta, stall_decisions, retreat_distance) = c;
            let (retreat_steps, first_punishment, init, memory, tie) = d;
            let (learn, max_decisions, trials) = e;
            let memory = [
                MemoryRule::Corrective,
                MemoryRule::Hebbian,
                MemoryRule::HebbianVerified,
            ][memory as usize];
            let tie = match (memory, tie) {
                (MemoryRule::Corrective, 2) => Tie::Positive,
                (_, t) => [Tie::Positive, Tie::Negative, Tie::Stored][t as usize],
            };
            Params {
                radius,
                wheel_base,
                v_high,
                v_low,
                dt,
                sensor_range,
                cone,
                rays,
                punish_distance: punish_share * sensor_range,
                target_radius: 0.05 + target_share * 0.3,
                obstacle_priority,
                k_dir,
                eta,
                stall_decisions,
                retreat_distance,
                retreat_steps: [0, 0, 1, 3, 40][retreat_steps as usize],
                reveal: if first_punishment {
                    Reveal::FirstPunishment
                } else {
                    Reveal::Start
                },
                init: [Init::Random, Init::Table2, Init::Table3, Init::Code(0x2d4b)][init as usize],
                memory,
                tie,
                learn,
                max_decisions,
                trials,
                ..Params::default()
            }
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4, ..ProptestConfig::default() })]

    /// Random parameters, seeds and worlds, as one mixed batch per case.
    fn random_parameters_agree(
        params in proptest::collection::vec(arbitrary_params(), 6),
        seeds in proptest::collection::vec(any::<u32>(), 4),
    ) {
        let names: Vec<&str> = EMBEDDED_WORLDS.iter().map(|(n, _)| *n).collect();
        let worlds: Vec<_> = names.iter().map(|w| embedded(w).unwrap()).collect();
        let mut jobs = Vec::new();
        for (p, params_k) in params.iter().enumerate() {
            for (w, world) in worlds.iter().enumerate() {
                // A robot too wide for a world's start is refused there; leave it out.
                if world.check_start(params_k.radius).is_err() {
                    continue;
                }
                for &seed in &seeds {
                    jobs.push(Job { robot: 0, world: w, params: p, seed });
                }
            }
        }
        agree(&Batch { worlds, params, jobs }, &[0, 5], Setup::default());
    }
}

/// The heat map's counts of a small fixed batch: the GPU's are the CPU's, cell for cell (the
/// render crate draws the CPU's against `tests/golden/heatmap_sparse6.png`, so the picture of
/// either is that picture).
fn the_heat_map_matches_its_golden_picture() {
    use amnav_engine::batch::HeatSpec;
    let params = Params {
        trials: 2,
        max_decisions: 2000,
        ..Params::default()
    };
    let batch = batch_of(&["sparse6"], vec![params], 20);
    let world = &batch.worlds[0];
    let spec = HeatSpec::new(&world.header, 240, 2);
    let compiled = batch.compile().unwrap();
    let grids = || {
        Some(HeatGrids {
            heat: spec,
            contact: None,
            swarm: None,
        })
    };
    let cpu = run_cpu(
        &compiled,
        &[],
        &Progress::silent(),
        Setup {
            heat: grids(),
            ..Setup::default()
        },
    )
    .heat;
    assert!(cpu.iter().any(|&c| c > 0), "the paths were counted");
    if let Some(gpu) = gpu() {
        let split = Setup {
            heat: grids(),
            ..Setup::default()
        };
        let out = run_gpu(gpu, &compiled, &[], split).unwrap();
        assert!(
            out.heat == cpu,
            "the GPU's heat counts differ from the CPU's"
        );
    }
}

/// Worlds `range` of a shipped family.
fn family_worlds(
    name: &str,
    range: std::ops::Range<u32>,
) -> Vec<amnav_engine::model::world::World> {
    let path = format!("{}/worlds/families/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    amnav_engine::model::family::Family::load(std::path::Path::new(&path))
        .unwrap()
        .worlds(range, &|| ())
        .unwrap()
        .into_iter()
        .map(|g| g.world)
        .collect()
}

fn many_worlds_in_one_chunk_agree() {
    // 200 worlds of circles, boxes and polygons, 2 seeds each under two presets: chunks of
    // many worlds, read from the world tables; traced instances in several worlds.
    let worlds = family_worlds("mixed", 0..200);
    let params: Vec<Params> = [Preset::Default, Preset::Paper]
        .iter()
        .map(|&p| Params {
            trials: 2,
            max_decisions: 1500,
            ..Params::preset(p)
        })
        .collect();
    let mut jobs = Vec::new();
    for world in 0..worlds.len() {
        for p in 0..params.len() {
            jobs.extend((0..2).map(|seed| Job {
                robot: 0,
                world,
                params: p,
                seed,
            }));
        }
    }
    let batch = Batch {
        worlds,
        params,
        jobs,
    };
    let keep = Setup {
        keep_states: true,
        ..Setup::default()
    };
    agree(&batch, &[0, 5, 401, 799], keep);
    // Chunks capped at 96 instances: a world's instances may straddle two chunks.
    agree(
        &batch,
        &[3],
        Setup {
            max_chunk: Some(96),
            steps_per_dispatch: Some(37),
            ..keep
        },
    );
}

fn a_large_world_beside_many_small_ones_agrees() {
    // sparse6 with 600 seeds gets chunks of its own; 150 forest worlds of 2 seeds share
    // chunks of many worlds.
    let mut worlds = vec![embedded("sparse6").unwrap()];
    worlds.extend(family_worlds("forest", 0..150));
    let params = vec![Params {
        trials: 2,
        max_decisions: 1200,
        ..Params::default()
    }];
    let mut jobs: Vec<Job> = (0..600)
        .map(|seed| Job {
            robot: 0,
            world: 0,
            params: 0,
            seed,
        })
        .collect();
    for world in 1..worlds.len() {
        jobs.extend((0..2).map(|seed| Job {
            robot: 0,
            world,
            params: 0,
            seed,
        }));
    }
    agree(
        &Batch {
            worlds,
            params,
            jobs,
        },
        &[1, 650],
        Setup::default(),
    );
}

fn a_curriculum_across_worlds_agrees() {
    // Training in forest worlds 0..3, a trial each, then two trials in held-out worlds 50..56,
    // frozen and still learning: the memory goes from world to world on both paths alike.
    let Some(gpu) = gpu() else { return };
    for frozen in [false, true] {
        let curriculum = crate::curriculum::Curriculum {
            train: family_worlds("forest", 0..3),
            eval: family_worlds("forest", 50..56),
            params: Params {
                max_decisions: 2500,
                ..Params::default()
            },
            seeds: (0..12).collect(),
            eval_trials: 2,
            frozen,
            paired: false,
        };
        let options = amnav_engine::batch::RunOptions::default();
        let cpu =
            crate::curriculum::run(&amnav_engine::backend::Cpu, &curriculum, &options).unwrap();
        let out = crate::curriculum::run(gpu, &curriculum, &options).unwrap();
        assert_eq!(cpu.train, out.train, "training, frozen {frozen}");
        assert_eq!(cpu.eval, out.eval, "evaluation, frozen {frozen}");
        assert_eq!(cpu.eval.len(), 6 * 12 * 2);
        assert!(cpu.train.iter().all(|r| r.outcome != 0));
        assert!(cpu.eval.iter().all(|r| r.outcome != 0));
    }
}

fn reading_noise_and_dropout_agree() {
    // Noise and dropout on every world, under two presets, with long trials: each ray's
    // reading is drawn on the noise's own stream, the same on both paths.
    let names: Vec<&str> = EMBEDDED_WORLDS.iter().map(|(n, _)| *n).collect();
    let params: Vec<Params> = [(0.02, 0.0), (0.0, 0.3), (0.05, 0.1)]
        .iter()
        .flat_map(|&(noise, dropout)| {
            [Preset::Default, Preset::Paper].map(|p| Params {
                noise,
                dropout,
                trials: 2,
                max_decisions: 3000,
                ..Params::preset(p)
            })
        })
        .collect();
    agree(&batch_of(&names, params, 4), &[0, 7, 33], Setup::default());
}
